//! Swarm-scale contracts: results independent of the thread count, multi-hop chains that
//! converge, and generated formations that satisfy the graph rules.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::in_pool;

use echelon_control::baseline::FixedTimeSmcController;
use echelon_control::proposed::ProposedController;
use echelon_model::formation::{
    DesiredMotion, FormationPattern, GeneratedFormation, GraphPattern, TrackingParams,
};
use echelon_model::graph::CommGraph;
use echelon_scenario::presets::apply_preset;
use echelon_scenario::scenario::{FormationSpec, Scenario};
use echelon_sim::engine::{Parallelism, RunStatus, Simulation};
use echelon_sim::metrics::Summary;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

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
    run_in_memory(&scenario.clone().validated().unwrap(), mode).unwrap()
}

use echelon_sim::session::run_in_memory;

/// Swarm size of the thread-count tests. `step_all` in engine/mod.rs cuts the agents into
/// chunks of `max(agents / (16·threads), ⌈agents / MAX_PARTS⌉, 16)` agents rounded up to a
/// multiple of `LANES` (eight): 16 here for pools of 1 to 4 threads, sixteen chunks claimed by whichever
/// thread is free (from both ends of the swarm, workers.rs), so which thread
/// steps which agents differs from pool to pool and from step to step, and from the serial
/// loop (one chunk of 256).
const SPLIT_AGENTS: usize = 256;

/// The chunk size of [`SPLIT_AGENTS`] agents on pools of 1, 2, 3 and 4 threads (see there).
const SPLIT_CHUNKS: [(usize, usize); 4] = [(1, 16), (2, 16), (3, 16), (4, 16)];

/// 256 followers on random slots wired by nearest neighbours, for 0.2 s (20 steps): status,
/// summary and every byte of the time series are the serial loop's for pools of 1, 2, 3 and
/// 4 threads, although the chunks go to whichever thread is free and many followers track a
/// follower that another chunk (possibly another thread) steps.
/// How many threads step: `Parallel` the pool's size whatever the processors (the thread-count
/// tests rely on it), `Auto` the pool's size up to the processors the process may run on, and
/// one below `PARALLEL_MIN_AGENTS` agents or under `Serial`.
#[test]
fn auto_steps_on_no_more_threads_than_processors() {
    let processors = std::thread::available_parallelism().unwrap().get();
    let build = |agents| {
        let s = swarm(agents, FormationPattern::Grid, GraphPattern::Star, 0.1);
        Simulation::new(&s.validated().unwrap()).unwrap()
    };
    let (mut large, mut small) = (build(256), build(8));
    for threads in [1, 2, processors, processors + 1, 2 * processors + 3] {
        let counts = in_pool(threads, || {
            [
                Parallelism::Auto,
                Parallelism::Parallel,
                Parallelism::Serial,
            ]
            .map(|mode| {
                large.set_parallelism(mode);
                large.step_threads()
            })
        });
        assert_eq!(
            counts,
            [threads.min(processors), threads, 1],
            "pool of {threads}"
        );
        let auto_small = in_pool(threads, || {
            small.set_parallelism(Parallelism::Auto);
            small.step_threads()
        });
        assert_eq!(auto_small, 1, "8 agents, pool of {threads}");
    }
}

#[test]
fn the_thread_count_changes_no_byte() {
    let s = swarm(
        SPLIT_AGENTS,
        FormationPattern::Random,
        GraphPattern::Nearest,
        0.2,
    );
    let g = s.graph().unwrap();
    let depth = g.max_depth();
    assert!(depth >= 3, "a multi-hop graph (depth {depth})");
    // For every partition, followers whose tracked follower lies in another chunk (the
    // leader is virtual: follower i is agent i − 1).
    for (threads, chunk) in SPLIT_CHUNKS {
        let across = (1..=SPLIT_AGENTS)
            .filter(|&i| {
                let j = g.neighbour_of(i);
                j != 0 && (j - 1) / chunk != (i - 1) / chunk
            })
            .count();
        assert!(
            across >= 16,
            "{threads} threads: only {across} followers track one in another chunk"
        );
    }
    let (status, summary, csv) = run(&s, Parallelism::Serial);
    assert_eq!(status, RunStatus::Completed);
    assert_eq!(summary.agents.len(), SPLIT_AGENTS);
    assert_eq!(summary.steps, 20);
    // Some events fired, so the triggers' held values enter the comparison.
    assert!(summary.agents.iter().any(|a| a.events.heading.count > 1));
    let summary_json = serde_json::to_string(&summary).unwrap();
    for (threads, _) in SPLIT_CHUNKS {
        let (st, su, bytes) = in_pool(threads, || run(&s, Parallelism::Parallel));
        assert_eq!(st, status, "{threads} threads");
        assert!(bytes == csv, "CSV differs with {threads} threads");
        assert_eq!(
            serde_json::to_string(&su).unwrap(),
            summary_json,
            "summary differs with {threads} threads"
        );
    }
}

/// Start errors are uniform in ±1 m per axis: many of 64 followers exceed a 0.9 m limit at
/// the first check, and the run names the first of them in frame order, found here from the
/// path-frame start errors, on pools of 2 and 4 threads as serially.
#[test]
fn a_divergence_names_the_first_follower_outside_the_limit() {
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

/// [`SPLIT_AGENTS`] followers of a grid tracking the leader, every one starting exactly on its
/// slot, except that followers `off` start 5 m from it on both axes (2 m divergence limit) and
/// followers `far` 10³⁰⁰ m (which makes their guidance ψ_d NaN).
fn diverging_swarm(off: &[usize], far: &[usize]) -> Scenario {
    let mut s = Scenario::paper();
    s.formation = FormationSpec::Generated(GeneratedFormation {
        pattern: FormationPattern::Grid,
        graph: GraphPattern::Star,
        count: SPLIT_AGENTS,
        position_spread: 0.0,
        ..GeneratedFormation::default()
    });
    s.time.horizon = 1.0;
    s.divergence.max_position_error = 2.0;
    let mut followers = s.followers();
    for &i in off {
        followers[i - 1].initial.x += 5.0;
        followers[i - 1].initial.y += 5.0;
    }
    for &i in far {
        followers[i - 1].initial.x += 1e300;
    }
    s.formation = FormationSpec::Explicit { followers };
    s.validate().unwrap();
    s
}

/// Runs `s` serially and on pools of 1–4 threads (partitions of [`SPLIT_CHUNKS`]): the same
/// status (compared as text: a NaN value is not equal to itself) and time series every time;
/// returns the divergence.
fn diverged_alike(s: &Scenario) -> echelon_sim::engine::Divergence {
    let (serial, _, csv) = run(s, Parallelism::Serial);
    for (threads, _) in SPLIT_CHUNKS {
        let (status, _, bytes) = in_pool(threads, || run(s, Parallelism::Parallel));
        assert_eq!(
            format!("{status:?}"),
            format!("{serial:?}"),
            "{threads} threads"
        );
        assert!(bytes == csv, "CSV differs with {threads} threads");
    }
    match serial {
        RunStatus::Diverged(d) => d,
        other => panic!("expected a divergence, got {other:?}"),
    }
}

/// The divergence report names the first problem in (kind, agent) order whatever the chunks.
/// Followers 101, 102, 150 and 230 start outside the 2 m limit, so the run stops at the first
/// check naming follower 101 — in the second chunk of 64 (position 36), the fourth of 32
/// (position 4), the fifth of 21 (position 16) and the seventh of 16 (position 4), never the
/// first chunk — and the others, in other chunks, must not be named instead. Then a NaN
/// desired heading (a command-level problem, kind 0) of follower 201 outranks the runaway of
/// follower 101 found in the same step.
#[test]
fn a_divergence_is_reported_alike_whatever_the_threads() {
    let d = diverged_alike(&diverging_swarm(&[101, 102, 150, 230], &[]));
    assert_eq!(
        (d.agent, d.signal.as_str(), d.step),
        (101, "position_error", 1),
        "{d:?}"
    );
    assert!(d.value >= 5.0, "{d:?}");
    // No follower in the first chunk of any partition diverges.
    assert!(SPLIT_CHUNKS.iter().all(|&(_, chunk)| d.agent > chunk));
    let d = diverged_alike(&diverging_swarm(&[101, 150], &[201, 240]));
    assert_eq!(
        (d.agent, d.signal.as_str(), d.step),
        (201, "psi_d", 0),
        "{d:?}"
    );
    assert!(d.value.is_nan());
}

/// A generated chain of ten (depth 10) with robust guidance and relayed desired-point motion
/// holds every bound and settles every follower to centimetres.
#[test]
fn a_generated_chain_of_ten_converges_with_relayed_motion() {
    // Ten followers in a V, each tracking the previous one (depth 10), robust guidance, the
    // desired points moving with the relayed reference motion. Measured (release, this
    // commit): max |e|/b = 0.046, final-window max |e| = 0.053 m, every follower settled
    // within 1.5 s. With `desired_motion = "neighbour"` the same chain leaves its bounds from
    // follower 6 on (docs/architecture.md, "Multi-hop formations").
    // The spec's §11.4 triggers (finer than the calibrated ones) keep the tail in centimetres.
    let mut s = swarm(10, FormationPattern::V, GraphPattern::Chain, 40.0);
    apply_preset(&mut s, "robust").unwrap();
    apply_preset(&mut s, "spec_triggers").unwrap();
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

/// For a star the two desired-motion rules give the same time series, byte for byte.
#[test]
fn relayed_motion_changes_nothing_for_a_star() {
    // Followers tracking the leader get the reference's motion under either rule.
    let s = swarm(8, FormationPattern::Circle, GraphPattern::Star, 1.0);
    let mut relayed = s.clone();
    relayed.tracking.desired_motion = DesiredMotion::Relayed;
    assert!(run(&s, Parallelism::Serial).2 == run(&relayed, Parallelism::Serial).2);
}

/// Every generated pattern × graph of 37 followers is a spanning tree rooted at the leader:
/// every follower is one hop deeper than the vertex it tracks.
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

/// The controllers and the simulation are `Send` (a compile-time check).
#[test]
fn controllers_and_simulations_can_move_between_threads() {
    fn is_send<T: Send>() {}
    is_send::<ProposedController>();
    is_send::<FixedTimeSmcController>();
    is_send::<Simulation>();
}

/// Runs `f` on a thread of its own and returns its result; fails the test if `f` takes longer
/// than `limit` (rather than letting it hang the suite); a panic of `f` is re-raised.
fn within<R: Send + 'static>(limit: Duration, f: impl FnOnce() -> R + Send + 'static) -> R {
    let (tx, rx) = mpsc::channel();
    let worker = std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(limit) {
        Ok(r) => r,
        Err(RecvTimeoutError::Disconnected) => match worker.join() {
            Err(panic) => std::panic::resume_unwind(panic),
            Ok(()) => unreachable!("the worker sends before it ends"),
        },
        // The worker is left running; the test process ends with the suite.
        Err(RecvTimeoutError::Timeout) => panic!("not done within {limit:?}: not linear"),
    }
}

/// The graph checks on a 200 000-follower chain (validation, depths, evaluation order, and
/// the rejection of the chain closed into a cycle) run on another thread under a 10 s limit.
/// Linear they take ~0.1 s in a debug build; a check that walks every follower to the leader
/// without remembering the walks done (or finds a cycle by searching the path walked so far)
/// needs Σ i ≈ 2·10¹⁰ steps, over a minute in debug and well over 10 s in release, so it
/// fails here instead of hanging. A time limit with a margin of ~100 on either side, rather
/// than a ratio of timings of two sizes, which a loaded machine (parallel tests) makes noisy.
#[test]
fn graph_checks_are_linear_in_the_number_of_followers() {
    const N: usize = 200_000;
    within(Duration::from_secs(10), || {
        let chain: Vec<usize> = (0..N).collect();
        let g = CommGraph::from_neighbours(&chain).unwrap();
        assert_eq!(g.max_depth(), N);
        let depths = g.depths();
        assert!(depths.iter().enumerate().all(|(i, &d)| d == i));
        let order = g.evaluation_order();
        assert!(order.iter().copied().eq(1..=N));
        // The same chain closed into a cycle at its far end is rejected, naming the first
        // follower whose walk never reaches the leader.
        let mut cyclic = chain;
        cyclic[0] = N; // follower 1 tracks follower N, which tracks N − 1, …, back to 1
        let err = CommGraph::from_neighbours(&cyclic).unwrap_err();
        assert_eq!(err.field, "graph.neighbours[0]");
        assert!(
            err.reason.contains("never reaches the leader")
                && err.reason.contains(&format!("{N} followers")),
            "{}",
            err.reason
        );
    });
}
