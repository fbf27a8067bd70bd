//! The network in the engine: the ideal network is bit-identical to the paper's perfect one
//! for every preset; a constant delay of m steps makes every desired point the one of m
//! steps before; the accounting adds up; and a random network gives the same bytes for any
//! thread count.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use echelon_model::formation::{FormationPattern, GeneratedFormation, GraphPattern};
use echelon_model::network::{Delay, Estimate, Loss, NetworkParams, Sending};
use echelon_scenario::presets::Preset;
use echelon_scenario::scenario::{FormationSpec, Scenario};
use echelon_sim::engine::{Frame, Observer, Parallelism};
use echelon_sim::session::run_in_memory;

fn short(mut s: Scenario, horizon: f64) -> Scenario {
    s.time.horizon = horizon;
    s
}

/// With `[network]` at its defaults (every step, no delay, no loss, hold) every preset's run
/// is the run without a network, byte for byte: the time series and the summary (but for the
/// network's own accounting, which only the networked run has).
#[test]
fn the_ideal_network_changes_nothing_for_any_preset() {
    for preset in Preset::ALL {
        // 40 s: past fault_late's onset at 30 s.
        let mut s = short(Scenario::paper(), 40.0);
        preset.apply(&mut s);
        let plain = run_in_memory(&s.clone().validated().unwrap(), Parallelism::Serial).unwrap();
        s.network = Some(NetworkParams::default());
        let net = run_in_memory(&s.validated().unwrap(), Parallelism::Serial).unwrap();
        assert_eq!(plain.0, net.0, "{preset}: status");
        // The networked series has one more column, the age of information: all zero here.
        let text = String::from_utf8(net.2).unwrap();
        let mut stripped = String::new();
        for line in text.lines() {
            let (rest, _formation_error) = line.rsplit_once(',').unwrap();
            let (rest, age) = rest.rsplit_once(',').unwrap();
            assert!(age == "age" || age == "0", "{preset}: age {age}");
            stripped.push_str(rest);
            stripped.push('\n');
        }
        assert!(
            plain.2 == stripped.as_bytes(),
            "{preset}: the time series differs"
        );
        let mut summary = net.1.clone();
        for a in &mut summary.agents {
            let n = a
                .network
                .take()
                .expect("a networked run accounts for its network");
            assert_eq!((n.sent, n.delivered, n.lost), (4001, 4001, 0), "{preset}");
            assert_eq!(n.age_max, 0.0);
        }
        assert_eq!(plain.1, summary, "{preset}: the summary differs");
    }
}

/// One step: its time, every agent's desired point, the reference's position, and every
/// agent's position and formation error.
type TargetStep = (f64, Vec<(f64, f64)>, (f64, f64), Vec<(f64, f64, f64)>);

/// Collects, per step, every agent's desired point and the reference.
#[derive(Default)]
struct Targets {
    steps: Vec<TargetStep>,
}

impl Observer for Targets {
    fn observe(&mut self, f: &Frame<'_>) {
        self.steps.push((
            f.t,
            f.agents.iter().map(|a| (a.target.x, a.target.y)).collect(),
            (f.reference.x, f.reference.y),
            f.agents
                .iter()
                .map(|a| (a.state.x, a.state.y, a.formation_error))
                .collect(),
        ));
    }
}

/// A constant delay of m·h: every follower's desired point at step k is its offset from the
/// reference at step k − m (the start's before step m), exactly, with hold estimates; and the
/// recorded age of information is m·h.
#[test]
fn a_constant_delay_of_m_steps_shifts_the_desired_points_by_m_steps() {
    let m = 7u64;
    let mut s = short(Scenario::paper(), 5.0);
    let h = s.time.h;
    s.network = Some(NetworkParams {
        delay: Delay::Constant {
            seconds: m as f64 * h,
        },
        ..NetworkParams::default()
    });
    let offsets: Vec<[f64; 2]> = s.followers().iter().map(|f| f.offset).collect();
    let v = s.validated().unwrap();
    let mut targets = Targets::default();
    let (_, summary) =
        echelon_sim::session::run_summary(&v, Parallelism::Serial, &mut [&mut targets]).unwrap();
    let mut lag = 0.0f64;
    for (k, (_, points, now, agents)) in targets.steps.iter().enumerate() {
        let source = k.saturating_sub(m as usize);
        let r = targets.steps[source].2;
        for ((p, o), a) in points.iter().zip(&offsets).zip(agents) {
            assert_eq!(*p, (r.0 + o[0], r.1 + o[1]), "step {k}");
            // The formation error is measured against the true desired point, of step k.
            let truth = (now.0 + o[0], now.1 + o[1]);
            assert_eq!(a.2, (a.0 - truth.0).hypot(a.1 - truth.1), "step {k}");
            lag = lag.max(a.2);
        }
    }
    for a in &summary.agents {
        let n = a.network.unwrap();
        assert!(n.formation_error_max <= lag && n.formation_error_max > 0.0);
        assert!((n.age_max - m as f64 * h).abs() < 1e-12, "{}", n.age_max);
        assert_eq!(n.delivered, n.sent - m, "the last {m} are still in flight");
    }
}

/// A swarm over a random, lossy, delayed network with event-triggered broadcasting and dead
/// reckoning: the same bytes on one thread and on two, and accounts that add up.
#[test]
fn a_random_network_is_the_same_for_any_thread_count() {
    let mut s = short(Scenario::paper(), 4.0);
    s.formation = FormationSpec::Generated(GeneratedFormation {
        count: 300,
        pattern: FormationPattern::Grid,
        graph: GraphPattern::Nearest,
        ..GeneratedFormation::default()
    });
    s.network = Some(NetworkParams {
        seed: 3,
        estimate: Estimate::DeadReckoning,
        sending: Sending::EventTriggered {
            threshold: 0.2,
            min_interval: 0.03,
            max_interval: Some(0.5),
        },
        delay: Delay::Exponential { mean: 0.04 },
        loss: Loss::GilbertElliott {
            p_good_bad: 0.05,
            p_bad_good: 0.3,
            loss_good: 0.01,
            loss_bad: 0.8,
        },
        ..NetworkParams::default()
    });
    let v = s.validated().unwrap();
    let serial = run_in_memory(&v, Parallelism::Serial).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let parallel = pool.install(|| run_in_memory(&v, Parallelism::Parallel).unwrap());
    assert!(
        serial.2 == parallel.2,
        "the time series depends on the threads"
    );
    assert_eq!(serial.1, parallel.1);
    let mut lost = 0;
    for a in &serial.1.agents {
        let n = a.network.unwrap();
        assert!(n.delivered + n.lost + n.stale <= n.sent);
        assert!(n.sent < 401 && n.sent >= 8, "{} broadcasts", n.sent);
        assert!((n.saved - (1.0 - n.sent as f64 / 401.0)).abs() < 1e-12);
        lost += n.lost;
    }
    assert!(lost > 0, "the lossy links lost nothing");
}
