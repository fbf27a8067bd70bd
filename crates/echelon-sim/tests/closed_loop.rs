//! Scenario-level tests of the closed loop (spec §21.3) and of the engine's contracts.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use echelon_control::bound::PerformanceBound;
use echelon_control::math::wrap_angle;
use echelon_model::formation::FollowerSpec;
use echelon_scenario::presets::apply_preset;
use echelon_scenario::scenario::RecordParams;
use echelon_scenario::scenario::{FormationSpec, Scenario};
use echelon_sim::engine::Parallelism;
use echelon_sim::engine::{Frame, Observer, RunStatus};
use echelon_sim::metrics::Summary;
use echelon_sim::session::run_recorded;

/// Keeps a copy of every frame's agents (small runs only).
#[derive(Default)]
struct Tape {
    frames: Vec<(f64, bool, Vec<echelon_sim::engine::AgentFrame>)>,
}

impl Observer for Tape {
    fn observe(&mut self, frame: &Frame<'_>) {
        self.frames
            .push((frame.t, frame.is_final, frame.agents.to_vec()));
    }
}

fn run(scenario: &Scenario) -> (RunStatus, Summary, Tape, Vec<u8>) {
    let mut tape = Tape::default();
    let all = RecordParams {
        every: 1,
        agents: vec![],
        ..RecordParams::default()
    };
    let run = run_recorded(
        &scenario.clone().validated().unwrap(),
        Parallelism::Auto,
        Vec::new(),
        all,
        &mut [&mut tape],
    )
    .expect("valid scenario");
    (
        run.status,
        run.summary,
        tape,
        run.recorder.finish().unwrap(),
    )
}

fn with_presets(names: &[&str]) -> Scenario {
    let mut s = Scenario::paper();
    for n in names {
        apply_preset(&mut s, n).unwrap();
    }
    s.validate().unwrap();
    s
}

/// The embedded file is the built-in defaults (the spec's values, §15.4) with the calibrated
/// triggers (A12): the file spells out what the defaults leave implicit, and `spec_triggers`
/// takes it back to the defaults exactly.
#[test]
fn embedded_paper_file_equals_built_in_defaults_with_calibrated_triggers() {
    let mut calibrated = Scenario::default();
    echelon_scenario::presets::Preset::CalibratedTriggers.apply(&mut calibrated);
    calibrated.name = "paper".into();
    assert_eq!(Scenario::paper().resolved(), calibrated.resolved());
    let mut spec = Scenario::paper();
    echelon_scenario::presets::Preset::SpecTriggers.apply(&mut spec);
    assert_eq!(spec.name, "paper+spec_triggers");
    spec.name = "paper".into();
    assert_eq!(spec.resolved(), Scenario::default().resolved());
}

#[test]
fn resolved_scenario_round_trips() {
    for presets in [
        &[][..],
        &["robust"][..],
        &["fault_late", "table1_diamond"][..],
    ] {
        let s = with_presets(presets);
        let text = s.to_toml();
        let back = Scenario::from_toml(&text).unwrap();
        assert_eq!(back, s.resolved(), "presets {presets:?}");
        assert_eq!(back.to_toml(), text, "resolution is idempotent");
    }
}

#[test]
fn table1_default_initial_errors_match_the_spec() {
    // §15.3 table: e_x(0), e_y(0) per follower, to the printed 0.1 m.
    let mut s = Scenario::paper();
    s.time.horizon = s.time.h;
    let (_, _, tape, _) = run(&s);
    let expected = [(-9.5, -36.6), (-6.3, -37.3), (16.4, 37.3)];
    for (a, (ex, ey)) in tape.frames[0].2.iter().zip(expected) {
        let g = a.control.guidance;
        assert!(
            (g.e_x - ex).abs() < 0.06 && (g.e_y - ey).abs() < 0.06,
            "UAV{}: {g:?}",
            a.id
        );
        assert!(g.e_x.abs() < g.b_x && g.e_y.abs() < g.b_y, "inside b(0)");
    }
}

#[test]
fn robust_preset_converges_as_spec_21_3_requires() {
    let s = with_presets(&["robust"]);
    let (status, summary, tape, _) = run(&s);
    assert_eq!(status, RunStatus::Completed);
    let h = s.time.h;
    for a in &summary.agents {
        assert!(
            a.tail.max_abs_e_x < 0.1 && a.tail.max_abs_e_y < 0.1,
            "UAV{} tail {:?}",
            a.id,
            a.tail
        );
        for ch in [&a.events.heading, &a.events.velocity] {
            assert_eq!(
                ch.min,
                Some(h),
                "UAV{}: min inter-event time must be one step",
                a.id
            );
            assert!(
                (0.03..=0.20).contains(&ch.ratio),
                "UAV{} ratio {}",
                a.id,
                ch.ratio
            );
        }
    }
    // Speed and heading matched at 100 s, measured against the leader reference itself.
    let (t, _, last) = tape.frames.last().unwrap();
    assert!((t - 100.0).abs() < 1e-9);
    let reference = s.leader.trajectory.at(*t);
    for a in last {
        assert!(
            (a.state.u - reference.speed).abs() < 0.1,
            "UAV{} speed {}",
            a.id,
            a.state.u
        );
        assert!(
            wrap_angle(a.state.psi - reference.course).abs() < 0.01,
            "UAV{} heading",
            a.id
        );
    }
}

/// Paper-mode guidance with the spec's §11.4 trigger values (preset `spec_triggers`): UAV1
/// leaves its bound and is caught at |e_y| → √2·b, as the feasibility check of §20 predicts.
/// (With the calibrated triggers of the embedded scenario it happens to escape: the trap is
/// real, which follower falls into it depends on the event-triggered loop; docs/results.md.)
#[test]
fn paper_mode_records_the_predicted_bound_violations() {
    let s = with_presets(&["spec_triggers"]);
    let (status, summary, _, _) = run(&s);
    assert_eq!(status, RunStatus::Completed);
    let uav = |id: usize| summary.agents.iter().find(|a| a.id == id).unwrap();
    // §21.3 item 2: UAV3 of the default preset never violates its bound.
    assert_eq!(uav(3).bound.violation_steps, 0);
    assert!(uav(3).bound.max_ratio_x < 1.0 && uav(3).bound.max_ratio_y < 1.0);
    // UAV1 (heading 0 against an 84° path) leaves the bound and is caught at |e_y| → √2·b (§7.6).
    let u1 = uav(1);
    assert!(u1.bound.violation_steps > 0 && u1.bound.first_violation_t.is_some());
    let b_end = PerformanceBound::default().at(100.0).b;
    let trapped = u1.final_errors.e_y.abs();
    assert!(
        (trapped - std::f64::consts::SQRT_2 * b_end).abs() < 0.05,
        "|e_y(100)| = {trapped}"
    );
    assert_eq!(u1.settle.y, None, "a trapped error never settles");
    assert!(!summary.bounds_held);
}

#[test]
fn same_scenario_gives_identical_bytes() {
    let s = Scenario::paper();
    let (_, a, _, csv_a) = run(&s);
    let (_, b, _, csv_b) = run(&s);
    assert_eq!(csv_a, csv_b);
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
}

#[test]
fn summary_agrees_with_the_recorded_time_series() {
    let s = Scenario::paper();
    let (_, summary, _, csv) = run(&s);
    let text = String::from_utf8(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let (ci, ct, cex, cey, cbx, cby, cye, cte) = (
        col("agent"),
        col("t"),
        col("e_x"),
        col("e_y"),
        col("b_x"),
        col("b_y"),
        col("yaw_event"),
        col("thrust_event"),
    );
    for a in &summary.agents {
        let rows: Vec<Vec<f64>> = text
            .lines()
            .skip(1)
            .map(|l| {
                l.split(',')
                    .map(|v| v.parse().unwrap())
                    .collect::<Vec<f64>>()
            })
            .filter(|r| r[ci] as usize == a.id)
            .collect();
        let yaw_events = rows.iter().filter(|r| r[cye] == 1.0).count() as u64;
        let thrust_events = rows.iter().filter(|r| r[cte] == 1.0).count() as u64;
        assert_eq!(yaw_events, a.events.heading.count);
        assert_eq!(thrust_events, a.events.velocity.count);
        let violations = rows
            .iter()
            .filter(|r| r[cex].abs() >= r[cbx] || r[cey].abs() >= r[cby])
            .count() as u64;
        assert_eq!(violations, a.bound.violation_steps);
        let max_ratio = rows
            .iter()
            .map(|r| r[cex].abs() / r[cbx])
            .fold(0.0, f64::max);
        assert_eq!(max_ratio, a.bound.max_ratio_x);
        // Settle time of x recomputed from the rows.
        let last_out = rows
            .iter()
            .rposition(|r| r[cex].abs() > s.metrics.position_tolerance);
        let settle = last_out.map(|k| rows.get(k + 1).map(|r| r[ct]));
        let expected = match settle {
            None => Some(0.0),
            Some(None) => None,
            Some(Some(t)) => Some(t),
        };
        match (expected, a.settle.x) {
            (Some(e), Some(m)) => assert!((e - m).abs() < 1e-9, "UAV{} settle x {e} vs {m}", a.id),
            (e, m) => assert_eq!(e, m),
        }
    }
}

#[test]
fn trigger_holds_and_faults_act_as_specified_in_the_loop() {
    let s = with_presets(&["fault_late"]);
    let (_, _, tape, _) = run(&s);
    let yaw = s.trigger.yaw;
    let fault = &s.fault;
    let mut held_prev: Vec<Option<f64>> = vec![None; 3];
    for (t, is_final, agents) in &tape.frames {
        if *is_final {
            continue;
        }
        for (k, a) in agents.iter().enumerate() {
            // Between events the held value does not move and the gap stays below threshold.
            if !a.yaw.fired {
                assert_eq!(Some(a.yaw.held), held_prev[k]);
                assert!(
                    (a.control.yaw.command - a.yaw.held).abs() < yaw.threshold(a.yaw.held, 0.0)
                );
            } else {
                assert_eq!(a.yaw.held, a.control.yaw.command);
            }
            held_prev[k] = Some(a.yaw.held);
            // §12.1: no fault before t_f; afterwards the closed form.
            let p = if *t < 30.0 {
                0.0
            } else {
                1.0 - (-(t - 30.0)).exp()
            };
            let expected = a.thrust.held
                + p * ((fault.thrust.effectiveness - 1.0) * a.thrust.held + fault.thrust.bias);
            assert!((a.applied.thrust - expected).abs() < 1e-12, "t={t}");
            if *t < 30.0 {
                assert_eq!(a.applied.thrust, a.thrust.held);
                assert_eq!(a.applied.torque, a.yaw.held);
            }
        }
    }
}

#[test]
fn controlled_leader_flies_and_followers_converge() {
    let mut s = with_presets(&["robust"]);
    s.leader.mode = echelon_scenario::scenario::LeaderMode::Controlled;
    let (status, summary, tape, _) = run(&s);
    assert_eq!(status, RunStatus::Completed);
    assert_eq!(
        tape.frames[0].2[0].id, 0,
        "the simulated leader comes first"
    );
    for a in &summary.agents {
        assert!(
            a.tail.max_abs_e_x < 0.1 && a.tail.max_abs_e_y < 0.1,
            "UAV{}: {:?}",
            a.id,
            a.tail
        );
    }
}

#[test]
fn a_chain_of_followers_converges_in_robust_mode() {
    // Multi-hop: 1 tracks the leader, 2 tracks 1, 3 tracks 2 (§7.1 with j a follower).
    let mut s = with_presets(&["robust"]);
    let mut followers = s.formation.followers();
    for (k, f) in followers.iter_mut().enumerate() {
        f.neighbour = k; // 0, 1, 2
        f.offset = [-15.0, -10.0];
    }
    // Start each follower a few metres off its slot at t = 0 (leader at (20, 0)), slower than
    // the leader and turned away from the path: the chain must absorb its own transients.
    for (k, f) in followers.iter_mut().enumerate() {
        let hops = (k + 1) as f64;
        f.initial.x = 20.0 - 15.0 * hops + 3.0;
        f.initial.y = -10.0 * hops - 4.0;
        f.initial.psi = 1.3;
        f.initial.u = 18.0;
    }
    s.formation = FormationSpec::Explicit {
        followers: followers.clone(),
    };
    let (status, summary, _, _) = run(&s);
    assert_eq!(status, RunStatus::Completed);
    for a in &summary.agents {
        assert!(
            a.tail.max_abs_e_x < 0.1 && a.tail.max_abs_e_y < 0.1,
            "UAV{}: {:?}",
            a.id,
            a.tail
        );
    }
}

#[test]
fn a_runaway_ends_as_diverged_with_the_data_kept() {
    let mut s = Scenario::paper();
    // Followers start at 1 m/s and must speed up to 20 m/s: a 5 m/s limit is crossed early.
    s.divergence.max_speed = 5.0;
    let (status, summary, tape, csv) = run(&s);
    let RunStatus::Diverged(d) = status else {
        panic!("expected divergence")
    };
    assert_eq!(d.signal, "u");
    assert!(d.t > 0.0 && d.t < 10.0);
    assert_eq!(summary.status, "diverged");
    assert_eq!(summary.divergence.as_ref().unwrap().agent, d.agent);
    // Every step before the divergence was observed and recorded.
    let steps_seen = tape.frames.len() as u64;
    assert_eq!(steps_seen, d.step);
    let rows = String::from_utf8(csv).unwrap().lines().count() as u64 - 1;
    assert_eq!(rows, steps_seen * 3);
}

#[test]
fn follower_specific_fault_overrides_the_scenario_fault() {
    let mut s = Scenario::paper();
    let mut followers: Vec<FollowerSpec> = s.formation.followers();
    let mut own = s.fault.clone();
    own.thrust.enabled = false;
    own.torque.enabled = false;
    followers[1].fault = Some(own);
    s.formation = FormationSpec::Explicit { followers };
    s.time.horizon = 5.0;
    let (_, _, tape, _) = run(&s);
    for (_, _, agents) in &tape.frames {
        assert_eq!(agents[1].applied.thrust, agents[1].thrust.held);
        assert_eq!(agents[1].applied.torque, agents[1].yaw.held);
    }
    let (_, _, agents) = tape.frames.last().unwrap();
    assert_ne!(agents[0].applied.thrust, agents[0].thrust.held);
}

/// A horizon shorter than `metrics.tail_window` reports the window it really covered (the whole
/// run), and the tail maxima are then the maxima over every frame, computed here from the tape.
#[test]
fn a_tail_window_longer_than_the_run_is_clipped_to_it() {
    let mut s = Scenario::paper();
    s.time.horizon = 5.0;
    assert!(s.metrics.tail_window > s.time.horizon);
    let (status, summary, tape, _) = run(&s);
    assert_eq!(status, RunStatus::Completed);
    for a in &summary.agents {
        assert_eq!(a.tail.window, 5.0);
        let (mut ex, mut ey) = (0.0f64, 0.0f64);
        for (_, _, agents) in &tape.frames {
            let f = agents.iter().find(|f| f.id == a.id).unwrap();
            ex = ex.max(f.control.guidance.e_x.abs());
            ey = ey.max(f.control.guidance.e_y.abs());
        }
        assert_eq!(
            (a.tail.max_abs_e_x, a.tail.max_abs_e_y),
            (ex, ey),
            "UAV {}",
            a.id
        );
    }
}
