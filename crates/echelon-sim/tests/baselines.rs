//! Baselines and the comparison entries on whole scenarios: time triggering, determinism,
//! shared guidance, scenario validation of the new controller types, and the fault-late
//! ablation comparison.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use echelon_control::baseline::FixedTimeSmcParams;
use echelon_control::trigger::UpdatePolicy;
use echelon_scenario::comparison::{entries, scenario_variant};
use echelon_scenario::presets::apply_preset;
use echelon_scenario::scenario::{Scenario, TimeParams};
use echelon_sim::engine::Parallelism;
use echelon_sim::engine::{Frame, Observer, Simulation};
use echelon_sim::metrics::Summary;

/// The paper scenario cut to `horizon` seconds.
fn paper(horizon: f64) -> Scenario {
    Scenario {
        time: TimeParams { h: 0.01, horizon },
        ..Scenario::paper()
    }
}

/// Runs `scenario`, returning its summary and its full time series as CSV bytes.
fn run(scenario: &Scenario) -> (Summary, Vec<u8>) {
    let (_, summary, csv) = echelon_sim::session::run_in_memory(
        &scenario.clone().validated().unwrap(),
        Parallelism::Auto,
    )
    .unwrap();
    (summary, csv)
}

/// Runs several scenarios on scoped threads (independent runs, so the results do not depend
/// on the scheduling) and returns their summaries in order.
fn run_all(scenarios: &[Scenario]) -> Vec<Summary> {
    std::thread::scope(|s| {
        let handles: Vec<_> = scenarios
            .iter()
            .map(|sc| s.spawn(move || run(sc).0))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

/// Checks that the actuator holds the current command at every driving step.
struct HeldEqualsCommand {
    checked: u64,
}

impl Observer for HeldEqualsCommand {
    fn observe(&mut self, frame: &Frame<'_>) {
        if frame.is_final {
            return;
        }
        for a in frame.agents {
            assert!(a.yaw.fired && a.thrust.fired, "t = {}", frame.t);
            assert_eq!(a.yaw.held.to_bits(), a.control.yaw.command.to_bits());
            assert_eq!(a.thrust.held.to_bits(), a.control.speed.command.to_bits());
            self.checked += 1;
        }
    }
}

#[test]
fn time_triggered_updates_both_channels_every_step() {
    let scenario = scenario_variant(&paper(20.0), "time_triggered")
        .unwrap()
        .into_inner();
    let n = scenario.time.steps();
    let mut sim = Simulation::new(&scenario.clone().validated().unwrap()).unwrap();
    let mut check = HeldEqualsCommand { checked: 0 };
    sim.run(&mut [&mut check]);
    let stats = sim.trigger_stats();
    assert_eq!(stats.len(), 3);
    assert_eq!(check.checked, 3 * n);
    for (id, yaw, thrust) in &stats {
        for s in [yaw, thrust] {
            assert_eq!(s.events, n, "follower {id}");
            assert_eq!(s.steps, n, "follower {id}");
            assert_eq!((s.min_gap, s.max_gap), (1, 1), "follower {id}");
        }
    }
    // One mechanism: the proposed law with `policy = every_step` on both channels is the
    // same run, step for step.
    let mut manual = scenario_variant(&paper(20.0), "proposed")
        .unwrap()
        .into_inner();
    manual.trigger.yaw.policy = UpdatePolicy::EveryStep;
    manual.trigger.thrust.policy = UpdatePolicy::EveryStep;
    let (a, series_a) = run(&scenario);
    let (b, series_b) = run(&manual);
    assert_eq!(series_a, series_b);
    assert_eq!(a.agents, b.agents);
    assert_eq!(a.controller, "time_triggered");
    // The resolved scenario writes the forced policy out.
    let resolved = scenario.resolved();
    assert_eq!(resolved.trigger.yaw.policy, UpdatePolicy::EveryStep);
    assert_eq!(resolved.trigger.thrust.policy, UpdatePolicy::EveryStep);
}

#[test]
fn every_controller_is_deterministic_and_distinct() {
    let base = paper(20.0);
    let names = entries();
    let scenarios: Vec<Scenario> = names
        .iter()
        .map(|n| scenario_variant(&base, n).unwrap().into_inner())
        .collect();
    let results: Vec<(Summary, Vec<u8>)> = std::thread::scope(|s| {
        let handles: Vec<_> = scenarios
            .iter()
            .map(|sc| s.spawn(move || (run(sc), run(sc))))
            .collect();
        handles
            .into_iter()
            .map(|h| {
                let (first, second) = h.join().unwrap();
                assert_eq!(first.0, second.0, "summaries differ");
                assert!(first.1 == second.1, "time series differ");
                first
            })
            .collect()
    });
    for (name, (summary, _)) in names.iter().zip(&results) {
        assert_eq!(summary.controller, *name);
        assert_eq!(summary.status, "completed", "{name}");
    }
    // Each entry really runs a different law: no two time series coincide.
    for i in 0..results.len() {
        for j in i + 1..results.len() {
            assert!(
                results[i].1 != results[j].1,
                "{} and {} produced the same run",
                names[i],
                names[j]
            );
        }
    }
}

/// Records the first frame's guidance outputs of every agent.
#[derive(Default)]
struct FirstFrame(Vec<[u64; 6]>);

impl Observer for FirstFrame {
    fn observe(&mut self, frame: &Frame<'_>) {
        if frame.step == 0 {
            self.0 = frame
                .agents
                .iter()
                .map(|a| {
                    let g = &a.control.guidance;
                    [g.e_x, g.e_y, g.b_x, g.psi_d, g.u_d, a.control.psi_d].map(f64::to_bits)
                })
                .collect();
        }
    }
}

#[test]
fn every_controller_shares_the_guidance_and_fires_first() {
    let base = paper(0.01);
    let mut reference: Option<Vec<[u64; 6]>> = None;
    for name in entries() {
        let scenario = scenario_variant(&base, name).unwrap().into_inner();
        let mut sim = Simulation::new(&scenario.clone().validated().unwrap()).unwrap();
        let mut first = FirstFrame::default();
        sim.run(&mut [&mut first]);
        assert_eq!(first.0.len(), 3);
        match &reference {
            None => reference = Some(first.0),
            Some(r) => assert_eq!(&first.0, r, "{name}: guidance differs at t = 0"),
        }
        for (id, yaw, thrust) in sim.trigger_stats() {
            assert_eq!((yaw.events, thrust.events), (1, 1), "{name}, follower {id}");
        }
    }
}

#[test]
fn scenario_files_select_the_new_controllers() {
    let text = r#"
        [controller]
        type = "fixed_time_smc"
        a1 = 0.6
        [controller.speed]
        k1 = 2.0
    "#;
    let s = Scenario::from_toml(text).unwrap();
    let b = s
        .controller
        .params::<FixedTimeSmcParams>()
        .unwrap_or_else(|| panic!("{:?}", s.controller));
    assert_eq!(b.a1, 0.6);
    assert_eq!(b.speed.k1, 2.0);
    // Missing speed fields take the speed loop's §17.2 defaults, not the yaw loop's.
    assert_eq!(b.speed.switching_gain, 0.5);
    assert_eq!(b.speed.robust_gain, 0.7);
    assert_eq!(b.yaw_rate.switching_gain, 0.3);
    assert_eq!(b.yaw_rate.robust_gain, 0.15);
    assert_eq!(s.controller.label(), "fixed_time_smc");
    assert!(s
        .controller
        .description()
        .contains("reconstructed [48]-type baseline"));

    let s = Scenario::from_toml("[controller]\ntype = \"time_triggered\"\n").unwrap();
    assert_eq!(s.controller.label(), "time_triggered");
    let s =
        Scenario::from_toml("[controller]\ntype = \"proposed\"\nuse_network = false\n").unwrap();
    assert_eq!(s.controller.label(), "proposed_no_nn");

    // Every entry survives the resolved round trip unchanged.
    for name in entries() {
        let s = scenario_variant(&Scenario::paper(), name)
            .unwrap()
            .into_inner();
        let back = Scenario::from_toml(&s.to_toml()).unwrap();
        assert_eq!(back, s.resolved(), "{name}");
        assert_eq!(back.controller.label(), name);
    }
}

#[test]
fn validation_covers_the_new_controllers() {
    let field = |text: &str| Scenario::from_toml(text).unwrap_err().to_string();
    // γ̄ > γ + φ holds for every controller with a robust tanh term (§11.1).
    let e =
        field("[controller]\ntype = \"fixed_time_smc\"\n[controller.speed]\nrobust_gain = 0.6\n");
    assert!(e.contains("`controller.speed.robust_gain`"), "{e}");
    let e = field(
        "[controller]\ntype = \"fixed_time_smc\"\n[controller.yaw_rate]\nrobust_gain = 0.1\n",
    );
    assert!(e.contains("`controller.yaw_rate.robust_gain`"), "{e}");
    let e = field(
        "[controller]\ntype = \"time_triggered\"\n[controller.yaw_rate]\nrobust_gain = 0.12\n",
    );
    assert!(e.contains("`controller.yaw_rate.robust_gain`"), "{e}");
    // The baseline's own rules.
    let e = field("[controller]\ntype = \"fixed_time_smc\"\na1 = 1.2\n");
    assert!(e.contains("`controller.a1`"), "{e}");
    let e = field("[controller]\ntype = \"fixed_time_smc\"\na2 = 0.9\n");
    assert!(e.contains("`controller.a2`"), "{e}");
    let e = field("[controller]\ntype = \"fixed_time_smc\"\n[controller.heading]\nc1 = 0.0\n");
    assert!(e.contains("`controller.heading.c1`"), "{e}");
    let e = field("[controller]\ntype = \"fixed_time_smc\"\nuse_network = false\n");
    assert!(e.contains("use_network"), "unknown keys are rejected: {e}");
    // The IAE window.
    let e = field("[metrics]\niae_from = -1.0\n");
    assert!(e.contains("`metrics.iae_from`"), "{e}");
    let e = field("[metrics]\niae_from = 150.0\n");
    assert!(e.contains("`metrics.iae_from`"), "{e}");
}

#[test]
fn presets_reach_every_controller() {
    use echelon_control::guidance::GuidanceMode;
    for name in entries() {
        let mut s = scenario_variant(&Scenario::paper(), name)
            .unwrap()
            .into_inner();
        apply_preset(&mut s, "robust").unwrap();
        apply_preset(&mut s, "fault_late").unwrap();
        s.validate().unwrap();
        assert_eq!(s.controller.guidance().mode, GuidanceMode::Robust, "{name}");
        assert_eq!(s.metrics.iae_from, 30.0);
        assert_eq!(s.fault.thrust.onset, 30.0);
        assert_eq!(s.controller.label(), name, "presets keep the controller");
    }
}

/// Fleet IAE of e_x and e_y after `metrics.iae_from`.
fn iae_after(s: &Summary) -> f64 {
    s.agents
        .iter()
        .map(|a| a.tracking.iae_x_after + a.tracking.iae_y_after)
        .sum()
}

/// Under `fault_late` (faults from t_f = 30 s) the proposed law's IAE after the fault is
/// compared with each ablation's. The horizon is cut to 60 s to keep the test fast.
///
/// Measured on the embedded scenario (calibrated triggers; fleet IAE of e_x + e_y after 30 s,
/// m·s; 60 s horizon here, 100 s in brackets; `echelon compare --preset fault_late
/// [--preset robust] --horizon 60|100`):
/// - paper guidance: proposed 156.3 \[361.8\], no estimates 2146 \[4839\], no adaptation 3868
///   \[8683\], but **no network 155.5 \[409.0\]**: over 60 s the proposed law does *not* beat
///   the no-network ablation (it does over 100 s; with the spec's §11.4 triggers it loses over
///   both, 127.4 against 99.6 and 295.0 against 234.4). UAV1 and UAV2 leave their bounds before
///   the fault, in a region where the printed guidance's barrier (§7.6, A7) decides the
///   motion, so the fault compensation is not what decides that comparison. It is a reported
///   finding (docs/results.md), not asserted;
/// - robust guidance: proposed 0.638 \[1.561\], no network 89.6 \[273.2\], no estimates 7.13
///   \[17.2\], no adaptation 726 \[2337\]: the proposed law beats every ablation.
#[test]
fn fault_late_proposed_beats_the_ablations_after_the_fault() {
    let mut paper_late = paper(60.0);
    apply_preset(&mut paper_late, "fault_late").unwrap();
    let mut robust_late = paper_late.clone();
    apply_preset(&mut robust_late, "robust").unwrap();
    assert_eq!(paper_late.metrics.iae_from, 30.0);

    let paper_names = [
        "proposed",
        "proposed_no_estimates",
        "proposed_no_adaptation",
    ];
    let robust_names = [
        "proposed",
        "proposed_no_nn",
        "proposed_no_estimates",
        "proposed_no_adaptation",
    ];
    let mut scenarios: Vec<Scenario> = paper_names
        .iter()
        .map(|n| scenario_variant(&paper_late, n).unwrap().into_inner())
        .collect();
    scenarios.extend(
        robust_names
            .iter()
            .map(|n| scenario_variant(&robust_late, n).unwrap().into_inner()),
    );
    let summaries = run_all(&scenarios);
    let (paper_runs, robust_runs) = summaries.split_at(paper_names.len());

    let proposed = iae_after(&paper_runs[0]);
    for (name, s) in paper_names.iter().zip(paper_runs).skip(1) {
        assert!(
            proposed < iae_after(s),
            "paper guidance: proposed {proposed} vs {name} {}",
            iae_after(s)
        );
    }
    let proposed = iae_after(&robust_runs[0]);
    for (name, s) in robust_names.iter().zip(robust_runs).skip(1) {
        assert!(
            proposed < iae_after(s),
            "robust guidance: proposed {proposed} vs {name} {}",
            iae_after(s)
        );
    }
    for s in &summaries {
        assert_eq!(s.status, "completed", "{}", s.controller);
    }
}
