//! What observers see: the metrics folded inside the step summarise exactly as the metrics
//! observing the frames, and frames nobody watches are not stored while the watched ones are
//! those of a run that stores every frame.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::in_pool;

use echelon_model::formation::{FormationPattern, GeneratedFormation, GraphPattern};
use echelon_model::network::{Delay, Loss, NetworkParams};
use echelon_scenario::scenario::{Arithmetic, FormationSpec, Scenario};
use echelon_sim::engine::{
    AgentFrame, Frame, Observer, Parallelism, RunStatus, Simulation, Watched,
};
use echelon_sim::metrics::MetricsObserver;

/// A generated swarm of `count` followers of the paper's scenario, `horizon` seconds long.
fn swarm(count: usize, horizon: f64, arithmetic: Arithmetic) -> Scenario {
    let mut s = Scenario::paper();
    s.formation = FormationSpec::Generated(GeneratedFormation {
        pattern: FormationPattern::Random,
        graph: GraphPattern::Nearest,
        count,
        seed: 5,
        ..GeneratedFormation::default()
    });
    s.time.horizon = horizon;
    s.engine.arithmetic = arithmetic;
    s.validate().unwrap();
    s
}

/// The paper's scenario with a speed loop so stiff that its speed runs away; the divergence
/// limits are lifted so that what stops the run is a command, not a state: follower 1's
/// desired heading turns NaN at step 40, which makes that step final unannounced.
fn runaway(arithmetic: Arithmetic) -> Scenario {
    let text = "[time]\nhorizon = 2.0\n[controller]\ntype = \"proposed\"\n\
                [controller.speed]\nfeedback = 1e6\n[divergence]\nmax_speed = 1e300\n\
                max_yaw_rate = 1e300\nmax_position_error = 1e300\n";
    let mut s = Scenario::from_toml(text).unwrap();
    s.engine.arithmetic = arithmetic;
    s.validate().unwrap();
    s
}

/// The summary (as JSON: a NaN is not equal to itself) and the status of `s` with the metrics
/// observing the frames, and the same with the metrics folded into the step and no observer.
fn both_ways(s: &Scenario, mode: Parallelism) -> [(String, String); 2] {
    let v = s.clone().validated().unwrap();
    let observed = {
        let mut sim = Simulation::new(&v).unwrap().with_parallelism(mode);
        let mut m = MetricsObserver::new(s);
        let status = sim.run(&mut [&mut m]);
        let summary =
            m.summary_with_network(s, &status, &sim.trigger_stats(), &sim.network_stats());
        (
            format!("{status:?}"),
            serde_json::to_string(&summary).unwrap(),
        )
    };
    let folded = {
        let mut sim = Simulation::new(&v).unwrap().with_parallelism(mode);
        let mut m = MetricsObserver::new(s);
        let status = sim.run_folded(&mut [], &mut m);
        let summary =
            m.summary_with_network(s, &status, &sim.trigger_stats(), &sim.network_stats());
        (
            format!("{status:?}"),
            serde_json::to_string(&summary).unwrap(),
        )
    };
    [observed, folded]
}

/// Inside the step or over the frames, serially or on three threads, in both arithmetics:
/// the same summary, bit for bit, for a swarm that completes (over a lossy, delayed network,
/// whose summary carries the formation errors too) and for a run a bad command ends early
/// (whose last step must not count as driving the plant).
#[test]
fn metrics_inside_the_step_summarise_as_metrics_over_the_frames() {
    for arithmetic in [Arithmetic::Exact, Arithmetic::Fast] {
        let mut completed = swarm(150, 0.5, arithmetic);
        completed.network = Some(NetworkParams {
            delay: Delay::Constant { seconds: 0.02 },
            loss: Loss::Bernoulli { p: 0.2 },
            ..NetworkParams::default()
        });
        completed.validate().unwrap();
        let [observed, folded] = both_ways(&completed, Parallelism::Serial);
        assert!(observed.0.contains("Completed"), "{}", observed.0);
        assert!(
            observed.1.contains("formation_error_max"),
            "the summary has the network"
        );
        assert_eq!(observed, folded, "{arithmetic:?}");
        let parallel = in_pool(3, || both_ways(&completed, Parallelism::Parallel));
        assert_eq!(
            parallel,
            [observed.clone(), observed],
            "{arithmetic:?}, 3 threads"
        );
        let stopped = runaway(arithmetic);
        let [observed, folded] = both_ways(&stopped, Parallelism::Serial);
        assert!(
            observed.0.contains("step: 40") && observed.0.contains("psi_d"),
            "a command stops the run at step 40: {}",
            observed.0
        );
        assert_eq!(observed, folded, "{arithmetic:?}, stopped by a command");
    }
}

/// Records the frames of the agents it watches (`None`: all), step by step.
struct Watcher {
    ids: Option<Vec<usize>>,
    frames: Vec<Vec<AgentFrame>>,
    /// Every frame's id, each step (the agents nobody watches included).
    all_ids: Vec<Vec<usize>>,
    /// Follower 10's frame's desired x, each step, whoever watches it.
    target_x_of_10: Vec<f64>,
}

impl Watcher {
    fn new(ids: Option<Vec<usize>>) -> Self {
        Self {
            ids,
            frames: Vec::new(),
            all_ids: Vec::new(),
            target_x_of_10: Vec::new(),
        }
    }
}

impl Observer for Watcher {
    fn observe(&mut self, frame: &Frame<'_>) {
        let watched = frame
            .agents
            .iter()
            .filter(|a| self.ids.as_ref().is_none_or(|ids| ids.contains(&a.id)))
            .copied()
            .collect();
        self.frames.push(watched);
        self.all_ids
            .push(frame.agents.iter().map(|a| a.id).collect());
        let ten = frame.agents.iter().find(|a| a.id == 10);
        self.target_x_of_10
            .push(ten.map_or(f64::NAN, |a| a.target.x));
    }

    fn watch(&self) -> Watched {
        self.ids.clone().map_or(Watched::All, Watched::Ids)
    }
}

/// An observer watching four followers (first and later ones of their groups of eight) sees,
/// at every step, their frames exactly as an observer watching every agent sees them,
/// serially and on three threads, in both arithmetics (the fast one's groups are then partly
/// stored); every frame keeps its agent's id; and the frames of agents nobody watches are not
/// stored at all (a stored desired point moves with the leader).
#[test]
fn watched_frames_are_those_of_a_run_that_stores_every_frame() {
    for arithmetic in [Arithmetic::Exact, Arithmetic::Fast] {
        let s = swarm(90, 0.3, arithmetic);
        let v = s.clone().validated().unwrap();
        let run = |ids: Option<Vec<usize>>, mode: Parallelism| {
            let mut sim = Simulation::new(&v).unwrap().with_parallelism(mode);
            let mut w = Watcher::new(ids);
            assert_eq!(sim.run(&mut [&mut w]), RunStatus::Completed);
            (w, sim.agent_ids())
        };
        let (all, ids) = run(None, Parallelism::Serial);
        let picked = vec![1, 17, 42, 90];
        for mode in [Parallelism::Serial, Parallelism::Parallel] {
            let (some, _) = in_pool(3, || run(Some(picked.clone()), mode));
            assert_eq!(some.frames.len(), all.frames.len());
            for (k, (mine, every)) in some.frames.iter().zip(&all.frames).enumerate() {
                let expected: Vec<AgentFrame> = every
                    .iter()
                    .filter(|a| picked.contains(&a.id))
                    .copied()
                    .collect();
                // As text: a frame holds NaN thresholds, never equal to themselves.
                assert_eq!(
                    format!("{mine:?}"),
                    format!("{expected:?}"),
                    "step {k}, {mode:?}, {arithmetic:?}"
                );
            }
            assert!(some.all_ids.iter().all(|step| step == &ids));
            // Follower 10's frame, which nobody watches, is never stored: its desired x stays
            // the empty frame's, where a stored one moves with the leader.
            assert!(some.target_x_of_10.iter().all(|&x| x == 0.0), "{mode:?}");
            let moved = all
                .target_x_of_10
                .windows(2)
                .filter(|w| w[0] != w[1])
                .count();
            assert!(moved > 20, "the stored desired x moves: {moved}");
        }
        let (none, _) = run(Some(Vec::new()), Parallelism::Serial);
        assert!(none.frames.iter().all(Vec::is_empty));
    }
}
