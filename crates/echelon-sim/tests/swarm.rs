//! Swarm-scale contracts: results independent of the thread count, multi-hop chains that
//! converge, and generated formations that satisfy the graph rules.

use echelon_control::baseline::FixedTimeSmcController;
use echelon_control::proposed::ProposedController;
use echelon_sim::engine::{Parallelism, RunStatus, Simulation};
use echelon_sim::formation::{
    DesiredMotion, FormationPattern, GeneratedFormation, GraphPattern, TrackingParams,
};
use echelon_sim::graph::CommGraph;
use echelon_sim::metrics::Summary;
use echelon_sim::presets::apply_preset;
use echelon_sim::scenario::{FormationSpec, Scenario};

fn swarm(count: usize, pattern: FormationPattern, graph: GraphPattern, horizon: f64) -> Scenario {
    let mut s = Scenario::paper();
    s.formation = FormationSpec::Generated(GeneratedFormation {
        pattern,
        graph,
        count,
        seed: 11,
        ..GeneratedFormation::default()
    });
    s.time.horizon = horizon;
    s.validate().unwrap();
    s
}

/// Runs `scenario` with `mode` (inside whatever rayon pool is current): status, summary and
/// the CSV bytes of every step.
fn run(scenario: &Scenario, mode: Parallelism) -> (RunStatus, Summary, Vec<u8>) {
    run_in_memory(scenario, mode).unwrap()
}

fn in_pool<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

use echelon_sim::session::run_in_memory;

#[test]
fn the_thread_count_changes_no_byte() {
    // 64 followers on random slots wired by nearest neighbours: most track another follower,
    // so every agent reads states written by other threads in the previous step.
    let s = swarm(64, FormationPattern::Random, GraphPattern::Nearest, 1.5);
    let depth = s.graph().unwrap().max_depth();
    assert!(depth >= 3, "a multi-hop graph (depth {depth})");
    let (status, summary, csv) = run(&s, Parallelism::Serial);
    assert_eq!(status, RunStatus::Completed);
    assert_eq!(summary.agents.len(), 64);
    let summary_json = serde_json::to_string(&summary).unwrap();
    for threads in [1, 2, 4] {
        let (st, su, bytes) = in_pool(threads, || run(&s, Parallelism::Parallel));
        assert_eq!(st, status, "{threads} threads");
        assert!(bytes == csv, "CSV differs with {threads} threads");
        assert_eq!(serde_json::to_string(&su).unwrap(), summary_json);
    }
}

#[test]
fn a_divergence_is_reported_alike_whatever_the_threads() {
    // Start errors are uniform in ±1 m per axis: many followers exceed a 0.9 m limit at the
    // first check, and the run must name the same one (the first in frame order) whatever the
    // thread count.
    let mut s = swarm(64, FormationPattern::Grid, GraphPattern::Star, 1.0);
    s.divergence.max_position_error = 0.9;
    s.validate().unwrap();
    let (serial, _, csv) = run(&s, Parallelism::Serial);
    let RunStatus::Diverged(d) = &serial else {
        panic!("expected a divergence, got {serial:?}")
    };
    assert_eq!((d.signal.as_str(), d.step), ("position_error", 1));
    // The reported follower is the first whose start error exceeds the limit.
    let leader = s.leader.trajectory.at(0.0);
    let (sin_c, cos_c) = leader.course.sin_cos();
    let first = s
        .followers()
        .iter()
        .position(|f| {
            let slot_x = leader.x + f.offset[0];
            let slot_y = leader.y + f.offset[1];
            let (dx, dy) = (f.initial.x - slot_x, f.initial.y - slot_y);
            let (ex, ey) = (cos_c * dx + sin_c * dy, -sin_c * dx + cos_c * dy);
            ex.abs().max(ey.abs()) > 0.9
        })
        .unwrap();
    assert_eq!(d.agent, first + 1);
    for threads in [2, 4] {
        let (status, _, bytes) = in_pool(threads, || run(&s, Parallelism::Parallel));
        assert_eq!(status, serial, "{threads} threads");
        assert!(bytes == csv);
    }
}

#[test]
fn a_generated_chain_of_ten_converges_with_relayed_motion() {
    // Ten followers in a V, each tracking the previous one (depth 10), robust guidance, the
    // desired points moving with the relayed reference motion. Measured (release, this
    // commit): max |e|/b = 0.046, final-window max |e| = 0.053 m, every follower settled
    // within 1.5 s. With `desired_motion = "neighbour"` the same chain leaves its bounds from
    // follower 6 on (docs/architecture.md, "Multi-hop formations").
    let mut s = swarm(10, FormationPattern::V, GraphPattern::Chain, 40.0);
    apply_preset(&mut s, "robust").unwrap();
    s.tracking = TrackingParams {
        desired_motion: DesiredMotion::Relayed,
    };
    s.validate().unwrap();
    assert_eq!(s.graph().unwrap().max_depth(), 10);
    let (status, summary, _) = run(&s, Parallelism::Auto);
    assert_eq!(status, RunStatus::Completed);
    assert!(summary.bounds_held);
    for a in &summary.agents {
        assert!(
            a.bound.max_ratio_x < 0.2 && a.bound.max_ratio_y < 0.2,
            "UAV{}: {:?}",
            a.id,
            a.bound
        );
        assert!(
            a.tail.max_abs_e_x < 0.1 && a.tail.max_abs_e_y < 0.1,
            "UAV{}: {:?}",
            a.id,
            a.tail
        );
        assert!(a.settle.x.is_some_and(|t| t < 5.0) && a.settle.y.is_some_and(|t| t < 5.0));
    }
}

#[test]
fn relayed_motion_changes_nothing_for_a_star() {
    // Followers tracking the leader get the reference's motion under either rule.
    let s = swarm(8, FormationPattern::Circle, GraphPattern::Star, 1.0);
    let mut relayed = s.clone();
    relayed.tracking.desired_motion = DesiredMotion::Relayed;
    assert!(run(&s, Parallelism::Serial).2 == run(&relayed, Parallelism::Serial).2);
}

#[test]
fn every_generated_formation_is_a_spanning_tree_at_its_slots() {
    for (_, pattern) in FormationPattern::ALL {
        for (_, graph) in GraphPattern::ALL {
            let s = swarm(37, pattern, graph, 1.0);
            let g = s.graph().unwrap();
            assert_eq!(g.n_followers(), 37);
            // Every follower reaches the leader and comes after its neighbour in the order.
            let order = g.evaluation_order();
            assert_eq!(order.len(), 37);
            let depths = g.depths();
            for i in 1..=37 {
                assert_eq!(depths[i], depths[g.neighbour_of(i)] + 1);
            }
        }
    }
}

#[test]
fn controllers_and_simulations_can_move_between_threads() {
    fn is_send<T: Send>() {}
    is_send::<ProposedController>();
    is_send::<FixedTimeSmcController>();
    is_send::<Simulation>();
}

#[test]
fn graph_checks_are_linear_in_the_number_of_followers() {
    // A 200 000-follower chain: the walk-to-the-leader check would take ~10¹⁰ steps if it were
    // quadratic; linear it takes milliseconds, even in a debug build.
    let n = 200_000;
    let chain: Vec<usize> = (0..n).collect();
    let g = CommGraph::from_neighbours(&chain).unwrap();
    assert_eq!(g.max_depth(), n);
    // The same chain closed into a cycle at its far end is rejected, naming the first follower
    // whose walk never reaches the leader.
    let mut cyclic = chain.clone();
    cyclic[0] = n; // follower 1 tracks follower n, which tracks n − 1, …, back to 1
    let err = CommGraph::from_neighbours(&cyclic).unwrap_err();
    assert_eq!(err.field, "graph.neighbours[0]");
    assert!(err.reason.contains("never reaches the leader"));
}
