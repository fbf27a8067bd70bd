//! The verdict rules of `claims::evaluate` (spec §16.1–16.4, each claim's `rule`), pinned
//! through the public API only, on small synthetic summaries.
//!
//! Every test starts from a fixture in which every claim holds, perturbs one input, and checks
//! the verdict and the key part of the reason (`why`) at the rule's threshold and on either side
//! of it. The claimed values come from `echelon_scenario::paper`; the thresholds below are the
//! rules as stated in the claims' own rule texts, not outputs of `evaluate`.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use echelon_report::claims::{
    evaluate, trapped, Claim, ClaimInputs, FollowerSeriesMetrics, RunContext, TriggerOrigin,
    Verdict, ESTIMATE_FROM,
};
use echelon_scenario::paper;
use echelon_scenario::scenario::MetricsParams;
use echelon_sim::metrics::{
    AgentSummary, BoundSummary, ChannelEvents, EffortSummary, EventsSummary, FinalErrors,
    SettleSummary, Summary, TailSummary, TrackingIntegrals,
};
use std::f64::consts::SQRT_2;

/// Step of the fixtures \[s\] (the paper's).
const H: f64 = 0.01;
/// Convergence times may be late by 25 % (the settle rules); also the margin on the 10 s
/// actuator claim.
const LATE: f64 = 1.25;
/// The actuator outputs are claimed stable within this time \[s\] (§16.3, Figs. 11–12).
const ACTUATORS_CLAIMED: f64 = 10.0;
/// Claimed end of the dense start of the velocity-loop events \[s\] (§16.3, Fig. 14).
const DENSITY_VELOCITY_CLAIMED: f64 = 8.0;
/// Claimed end of the dense start of the heading-loop events \[s\] (§16.3, Fig. 13).
const DENSITY_HEADING_CLAIMED: f64 = 14.0;
/// Table 2 cells and trigger ratios: ±20 % (their rules).
const CELL_TOL: f64 = 0.2;
/// Table 2 fleet averages: ±10 % (the table2_avg rule).
const FLEET_TOL: f64 = 0.1;
/// Minimum R² of the disturbance estimate (the estimation rule).
const R2_MIN: f64 = 0.5;
/// Final speed tolerance \[m/s\] and heading tolerance \[rad\] (the `final_match` rule).
const FINAL_SPEED_TOL: f64 = 0.5;
const FINAL_HEADING_TOL: f64 = 0.05;
/// A follower is held by the √2·b trap when |e_y| is within 5 % of √2·b (§7.6).
const TRAP_TOL: f64 = 0.05;

/// Every key `evaluate` returns (the configuration matrix relies on them).
const KEYS: [&str; 14] = [
    "bounds",
    "settle_x",
    "settle_y",
    "settle_speed",
    "uav2_fastest",
    "settle_heading",
    "actuators_stable",
    "event_density",
    "table2_avg",
    "trigger_ratio",
    "zeno",
    "final_match",
    "estimation",
    "baseline",
];

/// The four convergence-time claims: key, claimed time, and the settle time they read.
type SettleField = fn(&mut SettleSummary) -> &mut Option<f64>;
const SETTLES: [(&str, f64, SettleField); 4] = [
    ("settle_x", paper::SETTLE_X, |s| &mut s.x),
    ("settle_y", paper::SETTLE_Y, |s| &mut s.y),
    ("settle_speed", paper::SETTLE_SPEED, |s| &mut s.speed),
    ("settle_heading", paper::SETTLE_HEADING, |s| &mut s.heading),
];

/// A run's summary, series metrics (followers 1–3 in the same order in both) and context
/// (trap mode aside, which each check chooses).
#[derive(Clone)]
struct Run {
    summary: Summary,
    metrics: Vec<FollowerSeriesMetrics>,
    triggers: TriggerOrigin,
    tolerances: MetricsParams,
}

fn channel(mean: f64, max: f64) -> ChannelEvents {
    ChannelEvents {
        count: 500,
        ratio: H / mean,
        min: Some(H),
        mean: Some(mean),
        max: Some(max),
    }
}

/// Follower `id` (1–3) exactly as the paper reports it: settled at the claimed times, Table 2's
/// averages and ratios, no bound left, final errors zero.
fn agent(id: usize) -> AgentSummary {
    let row = &paper::TABLE2[id - 1];
    AgentSummary {
        id,
        bound: BoundSummary {
            max_ratio_x: 0.5,
            max_ratio_y: 0.5,
            violation_steps: 0,
            violation_steps_x: 0,
            violation_steps_y: 0,
            violation_time: 0.0,
            first_violation_t: None,
        },
        settle: SettleSummary {
            x: Some(paper::SETTLE_X),
            y: Some(paper::SETTLE_Y),
            speed: Some(paper::SETTLE_SPEED),
            heading: Some(paper::SETTLE_HEADING),
        },
        events: EventsSummary {
            heading: channel(row.heading[2], row.heading[1]),
            velocity: channel(row.velocity[2], row.velocity[1]),
        },
        trigger_ratio_mean: paper::TRIGGER_RATIO[id - 1],
        effort: EffortSummary {
            thrust: 100.0,
            torque: 1.0,
            peak_thrust: 10.0,
            peak_torque: 1.0,
        },
        tail: TailSummary {
            window: 10.0,
            max_abs_e_x: 0.01,
            max_abs_e_y: 0.01,
        },
        tracking: TrackingIntegrals::default(),
        final_errors: FinalErrors {
            t: 100.0,
            e_x: 0.01,
            e_y: -0.01,
            speed_error: 0.0,
            heading_error: 0.0,
        },
        network: None,
    }
}

/// Series metrics of follower `id` in which every claim holds: UAV2 starts furthest and flies
/// fastest, inputs stable at 5–6 s, densities drop at the claimed times, R² = 0.9.
fn series(id: usize) -> FollowerSeriesMetrics {
    FollowerSeriesMetrics {
        id,
        initial_distance: [10.0, 30.0, 20.0][id - 1],
        initial_speed: 20.0,
        initial_target_speed: 20.0,
        initial_course_offset: 0.0,
        initial_bound_ratio: 0.5,
        peak_speed_first_10s: [22.0, 30.0, 25.0][id - 1],
        thrust_stable: 5.0,
        torque_stable: 6.0,
        heading_density_drop: DENSITY_HEADING_CLAIMED,
        velocity_density_drop: DENSITY_VELOCITY_CLAIMED,
        heading_early_late: 5.0,
        velocity_early_late: 5.0,
        thrust_estimate_r2: 0.9,
        torque_estimate_r2: 0.9,
        final_b_x: 1.0,
        final_b_y: 1.0,
    }
}

/// The "everything reproduced" fixture.
fn reproduced() -> Run {
    let agents: Vec<AgentSummary> = (1..=3).map(agent).collect();
    let fleet = agents.iter().map(|a| a.trigger_ratio_mean).sum::<f64>() / 3.0;
    Run {
        summary: Summary {
            echelon_version: "test".into(),
            scenario: "claims fixture".into(),
            controller: "proposed".into(),
            controller_description: String::new(),
            status: "completed".into(),
            divergence: None,
            steps: 10_000,
            steps_completed: 10_000,
            h: H,
            horizon: 100.0,
            agents,
            fleet_trigger_ratio_mean: fleet,
            bounds_held: true,
        },
        metrics: (1..=3).map(series).collect(),
        triggers: TriggerOrigin::FittedHere,
        tolerances: MetricsParams::default(),
    }
}

impl Run {
    fn agent(&mut self, id: usize) -> &mut AgentSummary {
        self.summary
            .agents
            .iter_mut()
            .find(|a| a.id == id)
            .expect("follower in the fixture")
    }

    fn series(&mut self, id: usize) -> &mut FollowerSeriesMetrics {
        self.metrics
            .iter_mut()
            .find(|m| m.id == id)
            .expect("follower in the fixture")
    }

    /// Marks follower `id` as having left its bound for `steps` steps from `t0`.
    fn violate(&mut self, id: usize, steps: u64, t0: f64) {
        let a = self.agent(id);
        a.bound.violation_steps = steps;
        a.bound.violation_steps_y = steps;
        a.bound.violation_time = steps as f64 * H;
        a.bound.first_violation_t = Some(t0);
        a.bound.max_ratio_y = 1.5;
        self.summary.bounds_held = false;
    }

    /// Follower `id` ends with its y error at `factor`·√2·b_y and never settles in y.
    fn end_near_trap(&mut self, id: usize, factor: f64) {
        let b = self.series(id).final_b_y;
        let a = self.agent(id);
        a.settle.y = None;
        a.final_errors.e_y = factor * SQRT_2 * b;
    }

    fn inputs(&self, trap_mode: bool) -> ClaimInputs<'_> {
        ClaimInputs {
            summary: &self.summary,
            metrics: &self.metrics,
            context: RunContext {
                trap_mode,
                triggers: self.triggers,
                tolerances: self.tolerances,
            },
        }
    }

    fn claims(&self, trap_mode: bool) -> Vec<Claim> {
        evaluate(&self.inputs(trap_mode))
    }

    fn claim(&self, key: &str, trap_mode: bool) -> Claim {
        self.claims(trap_mode)
            .into_iter()
            .find(|c| c.key == key)
            .unwrap_or_else(|| panic!("no claim `{key}`"))
    }
}

/// Asserts the verdict of `key` (in both trap modes unless `trap_mode` is given) and that its
/// `why` contains every one of `parts`; returns the claim (of trap mode `false` if unspecified).
#[track_caller]
fn check(run: &Run, key: &str, trap_mode: Option<bool>, verdict: Verdict, parts: &[&str]) -> Claim {
    let modes: &[bool] = match trap_mode {
        Some(true) => &[true],
        Some(false) => &[false],
        None => &[true, false],
    };
    let mut last = None;
    for &m in modes {
        let c = run.claim(key, m);
        assert_eq!(c.verdict, verdict, "`{key}` (trap_mode {m}): {c:#?}");
        for p in parts {
            assert!(
                c.why.contains(p),
                "`{key}` (trap_mode {m}): why lacks {p:?}: {}",
                c.why
            );
        }
        last = Some(c);
    }
    last.expect("at least one mode")
}

#[track_caller]
fn lacks(c: &Claim, part: &str) {
    assert!(
        !c.why.contains(part),
        "`{}`: why should not contain {part:?}: {}",
        c.key,
        c.why
    );
}

/// The fixture itself: every claim is reproduced (the baseline is never assessed), in both trap
/// modes, with the same output, and the 14 stable keys are there once each.
#[test]
fn the_reproduced_fixture_reproduces_every_claim() {
    let run = reproduced();
    let claims = run.claims(false);
    let mut keys: Vec<&str> = claims.iter().map(|c| c.key).collect();
    keys.sort_unstable();
    let mut expected = KEYS.to_vec();
    expected.sort_unstable();
    assert_eq!(keys, expected, "one claim per key");
    for c in &claims {
        let want = if c.key == "baseline" {
            Verdict::NotAssessed
        } else {
            Verdict::Reproduced
        };
        assert_eq!(c.verdict, want, "{c:#?}");
        assert!(!c.why.is_empty() && !c.measured.is_empty(), "{c:#?}");
    }
    // Nothing is trapped, so paper mode changes nothing.
    assert_eq!(claims, run.claims(true));
}

/// `bounds` (§16.4 (1)): reproduced when no follower has a violation step; one violation step
/// makes it partly; every follower violating makes it not reproduced; the why names the
/// violators and their first violation times.
#[test]
fn bounds_verdict_counts_the_followers_with_a_violation_step() {
    let mut run = reproduced();
    check(
        &run,
        "bounds",
        None,
        Verdict::Reproduced,
        &["no follower left its bound"],
    );
    run.violate(3, 1, 0.37);
    check(
        &run,
        "bounds",
        None,
        Verdict::Partly,
        &["UAV3 leave their bounds", "first at t = 0.37 s"],
    );
    run.violate(1, 250, 0.12);
    run.violate(2, 10, 1.5);
    let c = check(
        &run,
        "bounds",
        None,
        Verdict::NotReproduced,
        &["UAV1, UAV2, UAV3", "0.12 s, 1.50 s, 0.37 s"],
    );
    lacks(&c, "no follower left its bound");
}

/// `bounds` in paper mode: a violator that never settles in y and ends at |e_y| = √2·b is
/// explained by the trap — only when `trap_mode` is true; the verdict does not change.
#[test]
fn bounds_why_names_the_trap_only_in_paper_mode() {
    let mut run = reproduced();
    run.violate(1, 100, 0.2);
    run.end_near_trap(1, 1.0);
    let paper_mode = check(
        &run,
        "bounds",
        Some(true),
        Verdict::Partly,
        &[
            "UAV1 leave their bounds",
            "in paper mode UAV1 ends at |e_y| = √2·b",
            "√2·b",
        ],
    );
    let robust = check(
        &run,
        "bounds",
        Some(false),
        Verdict::Partly,
        &["UAV1 leave their bounds"],
    );
    lacks(&robust, "in paper mode");
    assert!(paper_mode.why.starts_with(&robust.why));
    // A follower that did settle in y is not trapped, whatever its final error says.
    run.agent(1).settle.y = Some(paper::SETTLE_Y);
    let c = check(&run, "bounds", Some(true), Verdict::Partly, &["UAV1"]);
    lacks(&c, "in paper mode");
}

/// The trap test (§7.6): |e_y| within 5 % of √2·b_y, either side, either sign of e_y. At 4.9 %
/// the follower is trapped (bounds and settle_y say so), at 5.1 % it is not (settle_y then says
/// it ends outside its bound instead).
#[test]
fn trap_detection_is_within_five_percent_of_sqrt2_b() {
    for sign in [1.0, -1.0] {
        for (offset, trapped) in [
            (TRAP_TOL - 0.001, true),
            (-(TRAP_TOL - 0.001), true),
            (TRAP_TOL + 0.001, false),
            (-(TRAP_TOL + 0.001), false),
        ] {
            let mut run = reproduced();
            run.violate(2, 100, 0.2);
            run.end_near_trap(2, sign * (1.0 + offset));
            let bounds = run.claim("bounds", true);
            let settle = run.claim("settle_y", true);
            let ctx = format!("offset {offset:+}, sign {sign}");
            assert_eq!(
                bounds.why.contains("in paper mode UAV2"),
                trapped,
                "{ctx}: {}",
                bounds.why
            );
            assert_eq!(
                settle.why.contains("UAV2 ends at |e_y| = √2·b"),
                trapped,
                "{ctx}: {}",
                settle.why
            );
            assert_eq!(
                settle.why.contains("UAV2 ends outside its bound"),
                !trapped,
                "{ctx}: {}",
                settle.why
            );
            assert_eq!(settle.verdict, Verdict::Partly, "{ctx}");
        }
    }
}

/// Convergence times (the settle rules): a follower settled exactly at claimed × 1.25 (or just before)
/// passes, for each of the four claims; the why states the claimed time and the +25 % margin.
#[test]
fn settle_times_up_to_the_late_limit_are_reproduced() {
    for (key, claimed, field) in SETTLES {
        let limit = claimed * LATE;
        for t in [limit, limit.next_down(), 0.0] {
            let mut run = reproduced();
            for id in 1..=3 {
                *field(&mut run.agent(id).settle) = Some(t);
            }
            check(
                &run,
                key,
                None,
                Verdict::Reproduced,
                &[
                    "every follower settled",
                    &format!("claimed {claimed:.0} s"),
                    "+25 %",
                ],
            );
        }
    }
}

/// Convergence times (the settle rules): settled just after claimed × 1.25 fails; one late follower of
/// three makes the claim partly, all three not reproduced; the why names the late followers and
/// the limit.
#[test]
fn settle_times_past_the_late_limit_are_partly_then_not_reproduced() {
    for (key, claimed, field) in SETTLES {
        let limit = claimed * LATE;
        let late = limit.next_up();
        let by = format!("not settled by {limit:.1} s");
        let mut run = reproduced();
        *field(&mut run.agent(2).settle) = Some(late);
        let c = check(&run, key, None, Verdict::Partly, &["UAV2 ", &by]);
        lacks(&c, "UAV1");
        lacks(&c, "every follower settled");
        *field(&mut run.agent(1).settle) = Some(limit + H);
        *field(&mut run.agent(3).settle) = Some(2.0 * limit);
        check(
            &run,
            key,
            None,
            Verdict::NotReproduced,
            &[&format!("UAV1, UAV2, UAV3 {by}")],
        );
    }
}

/// Convergence times: a follower that never settles (null settle time) counts as late, and the
/// measured text says "never".
#[test]
fn never_settling_counts_as_late() {
    for (key, _, field) in SETTLES {
        let mut run = reproduced();
        *field(&mut run.agent(1).settle) = None;
        let c = check(&run, key, None, Verdict::Partly, &["UAV1 not settled"]);
        assert!(c.measured.contains("UAV1 never"), "{key}: {}", c.measured);
        for id in 2..=3 {
            *field(&mut run.agent(id).settle) = None;
        }
        check(
            &run,
            key,
            None,
            Verdict::NotReproduced,
            &["UAV1, UAV2, UAV3"],
        );
    }
}

/// settle_x / settle_y: a late follower whose final |e| ≥ b (at b exactly, either sign) is said
/// to end outside its bound, with e and b; just inside b, or settled in time, it is not; the
/// speed and heading claims never say so.
#[test]
fn settle_xy_why_names_late_followers_ending_outside_their_bound() {
    for (key, axis) in [("settle_x", "e_x"), ("settle_y", "e_y")] {
        let set_e = |run: &mut Run, id: usize, e: f64| {
            let f = &mut run.agent(id).final_errors;
            if axis == "e_x" {
                f.e_x = e;
            } else {
                f.e_y = e;
            }
        };
        let late = |run: &mut Run, id: usize| {
            let s = &mut run.agent(id).settle;
            if axis == "e_x" {
                s.x = None;
            } else {
                s.y = None;
            }
        };
        let b = 0.4; // below the 0.5 m settling tolerance, so a settled follower can be outside
        let mut run = reproduced();
        for m in &mut run.metrics {
            m.final_b_x = b;
            m.final_b_y = b;
        }
        // Settled in time but outside b at the end: not the settle claim's business.
        set_e(&mut run, 1, 0.45);
        late(&mut run, 3);
        for e in [b, -b] {
            set_e(&mut run, 3, e);
            check(
                &run,
                key,
                Some(false),
                Verdict::Partly,
                &[&format!(
                    "UAV3 ends outside its bound ({axis} = {e:.2} m, b = {b:.2} m)"
                )],
            );
        }
        set_e(&mut run, 3, b.next_down());
        let c = check(
            &run,
            key,
            Some(false),
            Verdict::Partly,
            &["UAV3 not settled"],
        );
        lacks(&c, "ends outside its bound");
        set_e(&mut run, 3, 2.0 * b);
        check(
            &run,
            key,
            Some(false),
            Verdict::Partly,
            &["UAV3 ends outside"],
        );
        let c = check(&run, key, Some(false), Verdict::Partly, &[]);
        lacks(&c, "UAV1 ends outside");
    }
    // Speed and heading have no bound to end outside of.
    let mut run = reproduced();
    run.agent(2).settle.speed = None;
    run.agent(2).settle.heading = None;
    run.agent(2).final_errors.e_x = 5.0;
    run.agent(2).final_errors.e_y = 5.0;
    for key in ["settle_speed", "settle_heading"] {
        let c = check(&run, key, None, Verdict::Partly, &["UAV2 not settled"]);
        lacks(&c, "ends outside its bound");
    }
}

/// settle_y in paper mode: a follower not settled in y and held at √2·b is explained by the
/// trap (with √2·b), not as "ends outside its bound"; outside paper mode the same follower is
/// reported as ending outside its bound. settle_x is unaffected by trap mode.
#[test]
fn settle_y_explains_trapped_followers_only_in_paper_mode() {
    let mut run = reproduced();
    run.end_near_trap(1, 1.0);
    let b = run.series(1).final_b_y;
    let trap = SQRT_2 * b;
    let paper_mode = check(
        &run,
        "settle_y",
        Some(true),
        Verdict::Partly,
        &[
            "UAV1 not settled",
            &format!("UAV1 ends at |e_y| = √2·b(t_end) = {trap:.2} m"),
            "stable equilibrium",
        ],
    );
    lacks(&paper_mode, "ends outside its bound");
    let robust = check(
        &run,
        "settle_y",
        Some(false),
        Verdict::Partly,
        &[&format!(
            "UAV1 ends outside its bound (e_y = {trap:.2} m, b = {b:.2} m)"
        )],
    );
    lacks(&robust, "√2·b");
    // Only settle_y knows the trap.
    run.agent(1).settle.x = None;
    run.agent(1).final_errors.e_x = 3.0;
    assert_eq!(run.claim("settle_x", true), run.claim("settle_x", false));
}

/// Convergence times: the note that late followers left their bounds needs both a late
/// follower and a bound violation.
#[test]
fn slow_follower_note_needs_a_late_follower_and_a_violation() {
    const NOTE: &str = "left their bounds";
    for (key, _, field) in SETTLES {
        let mut run = reproduced();
        *field(&mut run.agent(2).settle) = None;
        let c = check(
            &run,
            key,
            Some(false),
            Verdict::Partly,
            &["UAV2 not settled"],
        );
        lacks(&c, NOTE);
        run.violate(2, 40, 0.1);
        check(&run, key, Some(false), Verdict::Partly, &[NOTE]);
        // Violation but nobody late: no note.
        *field(&mut run.agent(2).settle) = Some(0.0);
        let c = check(&run, key, Some(false), Verdict::Reproduced, &[]);
        lacks(&c, NOTE);
    }
}

/// uav2_fastest (§16.3): reproduced when UAV2 has both the largest peak speed over the first
/// 10 s and the largest initial distance; partly with one of the two; not reproduced with
/// neither. The why names the fastest and the furthest follower.
#[test]
fn uav2_fastest_needs_uav2_fastest_and_furthest() {
    let mut run = reproduced();
    let v2 = run.series(2).peak_speed_first_10s;
    let d2 = run.series(2).initial_distance;
    // UAV3 just below UAV2 on both: still UAV2.
    run.series(3).peak_speed_first_10s = v2 - 1e-9;
    run.series(3).initial_distance = d2 - 1e-9;
    check(
        &run,
        "uav2_fastest",
        None,
        Verdict::Reproduced,
        &["fastest at first: UAV2", "furthest at t = 0: UAV2"],
    );
    // UAV3 just above on speed only.
    run.series(3).peak_speed_first_10s = v2 + 1e-9;
    check(
        &run,
        "uav2_fastest",
        None,
        Verdict::Partly,
        &["fastest at first: UAV3", "furthest at t = 0: UAV2"],
    );
    // ... and on distance too.
    run.series(3).initial_distance = d2 + 1e-9;
    check(
        &run,
        "uav2_fastest",
        None,
        Verdict::NotReproduced,
        &["fastest at first: UAV3", "furthest at t = 0: UAV3"],
    );
    // Furthest but not fastest.
    run.series(3).peak_speed_first_10s = v2 - 1e-9;
    run.series(1).peak_speed_first_10s = v2 + 1.0;
    run.series(3).initial_distance = d2 - 1e-9;
    check(
        &run,
        "uav2_fastest",
        None,
        Verdict::Partly,
        &["fastest at first: UAV1", "furthest at t = 0: UAV2"],
    );
}

/// actuators_stable (its rule): the later of the thrust and torque stability times must be
/// within 10 s + 25 % = 12.5 s for every follower; exactly at the limit passes, just after it
/// fails (partly for one follower, not reproduced for all); the why states the limit.
#[test]
fn actuators_stable_within_ten_seconds_plus_25_percent() {
    let limit = ACTUATORS_CLAIMED * LATE;
    let why = format!("limit {limit:.1} s");
    let mut run = reproduced();
    for m in &mut run.metrics {
        m.thrust_stable = limit;
        m.torque_stable = limit;
    }
    check(&run, "actuators_stable", None, Verdict::Reproduced, &[&why]);
    run.series(1).thrust_stable = limit.next_up();
    check(&run, "actuators_stable", None, Verdict::Partly, &[&why]);
    run.series(1).thrust_stable = limit;
    run.series(2).torque_stable = limit.next_up();
    check(&run, "actuators_stable", None, Verdict::Partly, &[&why]);
    for m in &mut run.metrics {
        m.torque_stable = limit + 5.0;
    }
    check(
        &run,
        "actuators_stable",
        None,
        Verdict::NotReproduced,
        &[&why],
    );
}

/// event_density (its rule): each loop's drop time must lie in [0.5, 1.5] × its claimed time
/// (8 s velocity, 14 s heading) for every follower; the interval is closed; one follower outside
/// makes it partly (its early events are still denser).
#[test]
fn event_density_drop_within_half_to_one_and_a_half_times_the_claim() {
    type DropField = fn(&mut FollowerSeriesMetrics) -> &mut f64;
    let loops: [(f64, DropField); 2] = [
        (DENSITY_VELOCITY_CLAIMED, |m| &mut m.velocity_density_drop),
        (DENSITY_HEADING_CLAIMED, |m| &mut m.heading_density_drop),
    ];
    for (claimed, field) in loops {
        let (lo, hi) = (0.5 * claimed, 1.5 * claimed);
        for (t, pass) in [
            (lo, true),
            (hi, true),
            (lo.next_down(), false),
            (hi.next_up(), false),
        ] {
            let mut run = reproduced();
            *field(run.series(3)) = t;
            let want = if pass {
                Verdict::Reproduced
            } else {
                Verdict::Partly
            };
            check(&run, "event_density", None, want, &["±50 %"]);
        }
    }
}

/// event_density: when no follower's drop time is within ±50 %, the claim is still partly if
/// both loops of every follower have more than twice the late event rate in the first 5 s; a
/// ratio of exactly 2 in one loop of one follower makes it not reproduced.
#[test]
fn event_density_is_partly_when_events_are_more_than_twice_as_dense_at_first() {
    let mut run = reproduced();
    for m in &mut run.metrics {
        m.velocity_density_drop = 60.0;
        m.heading_density_drop = 60.0;
    }
    check(
        &run,
        "event_density",
        None,
        Verdict::Partly,
        &["more than 2× as dense"],
    );
    type RatioField = fn(&mut FollowerSeriesMetrics) -> &mut f64;
    let ratios: [RatioField; 2] = [
        |m| &mut m.velocity_early_late,
        |m| &mut m.heading_early_late,
    ];
    for field in ratios {
        let mut r = run.clone();
        *field(r.series(2)) = 2.0;
        check(
            &r,
            "event_density",
            None,
            Verdict::NotReproduced,
            &["±50 %"],
        );
        *field(r.series(2)) = 2.0_f64.next_up();
        check(&r, "event_density", None, Verdict::Partly, &["±50 %"]);
    }
    // The fallback never upgrades beyond partly, nor downgrades a partly.
    let mut r = run.clone();
    r.series(1).velocity_density_drop = DENSITY_VELOCITY_CLAIMED;
    r.series(1).heading_density_drop = DENSITY_HEADING_CLAIMED;
    r.series(3).velocity_early_late = 1.0;
    check(&r, "event_density", None, Verdict::Partly, &["±50 %"]);
}

/// The paper's fleet averages of Table 2 (heading, velocity) \[s\].
fn paper_fleet() -> [f64; 2] {
    let n = paper::TABLE2.len() as f64;
    [
        paper::TABLE2.iter().map(|r| r.heading[2]).sum::<f64>() / n,
        paper::TABLE2.iter().map(|r| r.velocity[2]).sum::<f64>() / n,
    ]
}

fn mean_mut(a: &mut AgentSummary, velocity: bool) -> &mut Option<f64> {
    if velocity {
        &mut a.events.velocity.mean
    } else {
        &mut a.events.heading.mean
    }
}

fn paper_mean(id: usize, velocity: bool) -> f64 {
    let r = &paper::TABLE2[id - 1];
    if velocity {
        r.velocity[2]
    } else {
        r.heading[2]
    }
}

/// table2_avg (its rule): every cell within ±20 % of the paper's average → reproduced; a cell at
/// ±20.1 % → not reproduced cell-wise (here partly, the fleet average staying within ±10 %).
/// Checked for each loop and each side; the measured text carries the paper's fleet averages.
#[test]
fn table2_cells_within_20_percent_are_reproduced() {
    for velocity in [false, true] {
        for side in [1.0, -1.0] {
            let mut run = reproduced();
            let p = paper_mean(2, velocity);
            *mean_mut(run.agent(2), velocity) = Some(p * (1.0 + side * (CELL_TOL - 0.001)));
            let c = check(&run, "table2_avg", None, Verdict::Reproduced, &["calibrat"]);
            let pf = paper_fleet();
            assert!(
                c.measured
                    .contains(&format!("(paper {:.4} / {:.4})", pf[0], pf[1])),
                "{}",
                c.measured
            );
            *mean_mut(run.agent(2), velocity) = Some(p * (1.0 + side * (CELL_TOL + 0.001)));
            check(&run, "table2_avg", None, Verdict::Partly, &["calibrat"]);
        }
    }
    // A follower without a mean (fewer than two events) cannot pass its cell.
    let mut run = reproduced();
    *mean_mut(run.agent(1), false) = None;
    let c = run.claim("table2_avg", false);
    assert_ne!(c.verdict, Verdict::Reproduced, "{c:#?}");
}

/// table2_avg (its rule): with one cell outside ±20 % (UAV1 at +25 %), the claim is partly when
/// the fleet average of each loop is within ±10 % of the paper's (±9.9 %) and not reproduced at
/// ±10.1 %, in either loop, the other loop staying at the paper's values.
#[test]
fn table2_fleet_average_within_10_percent_is_partly() {
    for velocity in [false, true] {
        for (delta, want) in [
            (FLEET_TOL - 0.001, Verdict::Partly),
            (-(FLEET_TOL - 0.001), Verdict::Partly),
            (FLEET_TOL + 0.001, Verdict::NotReproduced),
            (-(FLEET_TOL + 0.001), Verdict::NotReproduced),
        ] {
            let mut run = reproduced();
            let fleet = paper_fleet()[usize::from(velocity)] * (1.0 + delta);
            let bad = paper_mean(1, velocity) * (1.0 + CELL_TOL + 0.05);
            // UAV2 and UAV3 scaled alike so the three average to `fleet`.
            let k = (3.0 * fleet - bad) / (paper_mean(2, velocity) + paper_mean(3, velocity));
            *mean_mut(run.agent(1), velocity) = Some(bad);
            for id in 2..=3 {
                *mean_mut(run.agent(id), velocity) = Some(k * paper_mean(id, velocity));
            }
            check(&run, "table2_avg", None, want, &[]);
        }
    }
}

/// trigger_ratio (§16.2): a follower passes when its trigger_ratio_mean is within ±20 % of the
/// paper's for its UAV; ±19.9 % passes, ±20.1 % fails (partly for one follower, not reproduced
/// for all).
#[test]
fn trigger_ratio_within_20_percent_per_follower() {
    for side in [1.0, -1.0] {
        let mut run = reproduced();
        for a in &mut run.summary.agents {
            a.trigger_ratio_mean =
                paper::TRIGGER_RATIO[a.id - 1] * (1.0 + side * (CELL_TOL - 0.001));
        }
        check(&run, "trigger_ratio", None, Verdict::Reproduced, &["(2 N)"]);
        run.agent(2).trigger_ratio_mean =
            paper::TRIGGER_RATIO[1] * (1.0 + side * (CELL_TOL + 0.001));
        check(&run, "trigger_ratio", None, Verdict::Partly, &["(2 N)"]);
        for a in &mut run.summary.agents {
            a.trigger_ratio_mean = paper::TRIGGER_RATIO[a.id - 1] * (1.0 + side * 0.3);
        }
        check(
            &run,
            "trigger_ratio",
            None,
            Verdict::NotReproduced,
            &["(2 N)"],
        );
    }
}

/// zeno (§16.4 (3)): reproduced when the minimum inter-event time of every loop of every
/// follower is at least one step h (up to rounding); a minimum of 0 in a single loop makes it
/// not reproduced (there is no partly).
#[test]
fn zeno_needs_a_positive_minimum_inter_event_time_in_every_loop() {
    let mut run = reproduced();
    let c = check(&run, "zeno", None, Verdict::Reproduced, &["once per step"]);
    assert!(c.measured.contains(&format!("{H} s")), "{}", c.measured);
    run.agent(3).events.velocity.min = Some(2.0 * H);
    run.agent(1).events.heading.min = Some(H * (1.0 - 1e-12));
    check(&run, "zeno", None, Verdict::Reproduced, &[]);
    for heading in [false, true] {
        let mut r = reproduced();
        let e = &mut r.agent(2).events;
        let ch = if heading {
            &mut e.heading
        } else {
            &mut e.velocity
        };
        ch.min = Some(0.0);
        let c = check(&r, "zeno", None, Verdict::NotReproduced, &[]);
        assert!(c.measured.contains(": 0 s"), "{}", c.measured);
    }
}

/// final_match (§16.4 (5)): |Δu| ≤ 0.5 m/s and |Δψ| ≤ 0.05 rad at t_end for every follower;
/// at the tolerance (either sign) passes, just beyond fails (partly for one follower, not
/// reproduced for all); the why states both tolerances.
#[test]
fn final_speed_and_heading_within_their_tolerances() {
    let why = [
        format!("|Δu| ≤ {FINAL_SPEED_TOL} m/s"),
        format!("|Δψ| ≤ {FINAL_HEADING_TOL} rad"),
    ];
    let why: Vec<&str> = why.iter().map(String::as_str).collect();
    type FinalField = fn(&mut FinalErrors) -> &mut f64;
    let fields: [(f64, FinalField); 2] = [
        (FINAL_SPEED_TOL, |f| &mut f.speed_error),
        (FINAL_HEADING_TOL, |f| &mut f.heading_error),
    ];
    for (tol, field) in fields {
        for sign in [1.0, -1.0] {
            let mut run = reproduced();
            for id in 1..=3 {
                *field(&mut run.agent(id).final_errors) = sign * tol;
            }
            check(&run, "final_match", None, Verdict::Reproduced, &why);
            *field(&mut run.agent(1).final_errors) = sign * tol.next_up();
            check(&run, "final_match", None, Verdict::Partly, &why);
            for id in 1..=3 {
                *field(&mut run.agent(id).final_errors) = sign * 2.0 * tol;
            }
            check(&run, "final_match", None, Verdict::NotReproduced, &why);
        }
    }
}

/// estimation (its rule): R² ≥ 0.5 in both channels of every follower; exactly 0.5 passes,
/// just below (or NaN, no samples) fails (partly for one follower, not reproduced for all);
/// the measured text states the window t ≥ 20 s.
#[test]
fn estimation_needs_r2_of_at_least_one_half_in_both_channels() {
    type R2Field = fn(&mut FollowerSeriesMetrics) -> &mut f64;
    let fields: [R2Field; 2] = [|m| &mut m.thrust_estimate_r2, |m| &mut m.torque_estimate_r2];
    for field in fields {
        let mut run = reproduced();
        for m in &mut run.metrics {
            *field(m) = R2_MIN;
        }
        let c = check(&run, "estimation", None, Verdict::Reproduced, &["R²"]);
        assert!(
            c.measured
                .contains(&format!("over t ≥ {ESTIMATE_FROM:.0} s")),
            "{}",
            c.measured
        );
        *field(run.series(2)) = R2_MIN.next_down();
        check(&run, "estimation", None, Verdict::Partly, &["R²"]);
        *field(run.series(2)) = f64::NAN;
        check(&run, "estimation", None, Verdict::Partly, &["R²"]);
        for m in &mut run.metrics {
            *field(m) = 0.0;
        }
        check(&run, "estimation", None, Verdict::NotReproduced, &["R²"]);
    }
}

/// baseline (§16.4 (4)): never assessed by `evaluate`, whatever the run.
#[test]
fn baseline_is_never_assessed() {
    let mut run = reproduced();
    check(&run, "baseline", None, Verdict::NotAssessed, &["§17.1"]);
    run.violate(1, 10, 0.0);
    run.agent(2).settle.x = None;
    run.series(3).thrust_estimate_r2 = 0.0;
    check(&run, "baseline", None, Verdict::NotAssessed, &["§17.1"]);
}

/// A run without followers assesses nothing: every per-follower claim is "not assessed" (the
/// event-density fallback included), not reproduced or failed by default.
#[test]
fn a_run_without_followers_assesses_the_per_follower_claims_as_not_assessed() {
    let mut run = reproduced();
    run.summary.agents.clear();
    run.metrics.clear();
    for key in [
        "bounds",
        "settle_x",
        "settle_y",
        "settle_speed",
        "settle_heading",
        "actuators_stable",
        "event_density",
        "trigger_ratio",
        "final_match",
        "estimation",
    ] {
        check(&run, key, None, Verdict::NotAssessed, &[]);
    }
}

/// claims.json spells verdicts in snake_case (what the report and downstream tools read).
#[test]
fn verdicts_serialise_in_snake_case() {
    for (v, s) in [
        (Verdict::Reproduced, "reproduced"),
        (Verdict::Partly, "partly"),
        (Verdict::NotReproduced, "not_reproduced"),
        (Verdict::NotAssessed, "not_assessed"),
    ] {
        assert_eq!(serde_json::to_value(v).unwrap(), serde_json::json!(s));
    }
}

// --- Defects of the old prose, fixed with the rewrite of issue #11. ---

/// settle_y in paper mode should quote the trapped follower's own √2·b; it quotes the first
/// follower's (`metrics.first()`), so with UAV2 trapped at b = 2 m it says 1.41 m, not 2.83 m.
#[test]
fn settle_y_trap_note_quotes_the_trapped_followers_own_bound() {
    let mut run = reproduced();
    run.series(2).final_b_y = 2.0;
    run.end_near_trap(2, 1.0);
    check(
        &run,
        "settle_y",
        Some(true),
        Verdict::Partly,
        &[&format!("= {:.2} m", SQRT_2 * 2.0)],
    );
}

/// The note "the slow followers are the ones that left their bounds" should need a late
/// follower that left its bound; it is added when any follower left its bound, even one that
/// settled in time.
#[test]
fn slow_follower_note_only_when_a_late_follower_left_its_bound() {
    let mut run = reproduced();
    run.violate(1, 40, 0.1);
    run.agent(3).settle.x = None;
    let c = check(&run, "settle_x", Some(false), Verdict::Partly, &["UAV3"]);
    lacks(&c, "the slow followers are the ones that left their bounds");
    lacks(&c, "left their bounds");
    lacks(&c, "UAV1");
    // A second late follower that did leave its bound is named, the other is not.
    run.agent(1).settle.x = None;
    let c = check(
        &run,
        "settle_x",
        Some(false),
        Verdict::Partly,
        &["late followers that left their bounds: UAV1 (first at t = 0.10 s)"],
    );
    lacks(&c, "exactly");
}

/// The reproduced why of settle_y should state the limit it applied, 18 s × 1.25 = 22.5 s; it
/// formats it with no decimals and says 22 s.
#[test]
fn settle_y_reproduced_why_states_the_exact_limit() {
    let run = reproduced();
    check(
        &run,
        "settle_y",
        None,
        Verdict::Reproduced,
        &[&format!("settled by {:.1} s", paper::SETTLE_Y * LATE)],
    );
}

/// Without followers zeno, table2_avg and uav2_fastest should be "not assessed" like the other
/// per-follower claims; they come out reproduced (an empty `all`), not reproduced (a fleet
/// average of 0) and not reproduced (no fastest follower).
#[test]
fn a_run_without_followers_assesses_no_claim() {
    let mut run = reproduced();
    run.summary.agents.clear();
    run.metrics.clear();
    let got: Vec<(&str, Verdict)> = ["zeno", "table2_avg", "uav2_fastest"]
        .into_iter()
        .map(|k| (k, run.claim(k, false).verdict))
        .collect();
    assert!(
        got.iter().all(|(_, v)| *v == Verdict::NotAssessed),
        "{got:?}"
    );
}

// --- Text built from measured values (issue #11, review). ---

/// bounds: the start of each violator is the run's own (speed, heading against the desired
/// point's course, that point's speed, |e(0)|/b(0)), not a fixed "1 m/s, 84°, 20 m/s"; whether
/// |e(0)| < b(0) held is computed.
#[test]
fn bounds_why_states_the_start_conditions_of_the_run() {
    let mut run = reproduced();
    run.violate(2, 30, 0.4);
    {
        let m = run.series(2);
        m.initial_speed = 3.0;
        m.initial_target_speed = 15.0;
        m.initial_course_offset = -0.5;
        m.initial_bound_ratio = 0.8;
    }
    let c = check(
        &run,
        "bounds",
        None,
        Verdict::Partly,
        &[
            "UAV2 at 3.0 m/s, 29° off its desired point's course, the point moving at 15.0 m/s",
            "|e(0)| < b(0), which held (|e(0)|/b(0): UAV2 0.80)",
            "(E2)",
        ],
    );
    for stale in ["84°", "20 m/s", "1 m/s", "no inner loop can follow"] {
        lacks(&c, stale);
    }
    // Only violators are described.
    lacks(&c, "UAV1");
    run.series(2).initial_bound_ratio = 1.2;
    check(
        &run,
        "bounds",
        None,
        Verdict::Partly,
        &["|e(0)| < b(0), which did not hold (|e(0)|/b(0): UAV2 1.20)"],
    );
}

/// table2_avg and trigger_ratio: where the trigger values come from is an input and the text
/// follows it; it never changes the verdict; the old fixed prose is gone.
#[test]
fn table2_claims_say_where_the_trigger_values_come_from() {
    let mut run = reproduced();
    // UAV1 off in both Table 2 loops and in its ratio.
    *mean_mut(run.agent(1), false) = Some(0.5 * paper_mean(1, false));
    run.agent(1).trigger_ratio_mean = 2.0 * paper::TRIGGER_RATIO[0];
    let mut verdicts = Vec::new();
    for (origin, phrase) in [
        (
            TriggerOrigin::FittedHere,
            "fitted to the paper's Table 2 fleet averages on this very scenario",
        ),
        (
            TriggerOrigin::Calibrated,
            "not on this one, so these values are a prediction",
        ),
        (TriggerOrigin::Uncalibrated, "not the calibrated ones"),
    ] {
        run.triggers = origin;
        for key in ["table2_avg", "trigger_ratio"] {
            let c = run.claim(key, false);
            assert!(c.why.contains(phrase), "{key} {origin:?}: {}", c.why);
            for stale in [
                "by construction",
                "factor 3",
                "a few per cent",
                "the same calibration caveat",
            ] {
                lacks(&c, stale);
            }
            verdicts.push((key, c.verdict));
        }
    }
    assert_eq!(verdicts[0..2], verdicts[2..4]);
    assert_eq!(verdicts[0..2], verdicts[4..6]);
}

/// table2_avg: the cells outside ±20 % are named with their values and deviations, and the
/// spread between UAVs is computed from the measured means and the paper's Table 2.
#[test]
fn table2_why_names_the_cells_outside_and_computes_the_spread() {
    let mut run = reproduced();
    *mean_mut(run.agent(1), false) = Some(0.09);
    *mean_mut(run.agent(3), false) = Some(0.18);
    let paper_spread = paper::TABLE2
        .iter()
        .map(|r| r.heading[2])
        .fold(f64::NEG_INFINITY, f64::max)
        / paper::TABLE2
            .iter()
            .map(|r| r.heading[2])
            .fold(f64::INFINITY, f64::min);
    let c = run.claim("table2_avg", false);
    for part in [
        "UAV1 heading 0.090 s (-27 % of 0.124 s)".to_string(),
        "UAV3 heading 0.180 s (+49 % of 0.121 s)".to_string(),
        format!("heading 2.00× (paper {paper_spread:.2}×)"),
    ] {
        assert!(c.why.contains(&part), "lacks {part:?}: {}", c.why);
    }
    lacks(&c, "UAV2 heading");
    lacks(&c, "velocity 0.");
}

/// trigger_ratio: the followers outside ±20 % are named with their ratio, its deviation and
/// the paper's; the ranges of ours and the paper's are computed.
#[test]
fn trigger_ratio_why_names_the_followers_outside_with_their_values() {
    let mut run = reproduced();
    run.agent(3).trigger_ratio_mean = 0.05;
    let c = check(
        &run,
        "trigger_ratio",
        None,
        Verdict::Partly,
        &[
            "(2 N)",
            "UAV3 5.0 % (-46 % of 9.2 %)",
            "ours range over 5.0 %–8.6 %",
            "the paper's over 8.2 %–9.2 % (1.12×)",
        ],
    );
    lacks(&c, "UAV1 8.2 %");
}

/// uav2_fastest: the furthest follower is the computed one, with its margin; no fixed "UAV3
/// marginally furthest".
#[test]
fn uav2_fastest_names_the_computed_furthest_follower() {
    let mut run = reproduced();
    let c = check(
        &run,
        "uav2_fastest",
        None,
        Verdict::Reproduced,
        &[
            "fastest at first: UAV2 (30.0 m/s, 5.00 m/s more than UAV3)",
            "furthest at t = 0: UAV2 (30.0 m, 10.0 m more than UAV3)",
        ],
    );
    lacks(&c, "UAV3 marginally");
    lacks(&c, "default reading");
    run.series(3).initial_distance = 30.005;
    check(
        &run,
        "uav2_fastest",
        None,
        Verdict::Partly,
        &["furthest at t = 0: UAV3 (30.0 m, 0.00500 m more than UAV2)"],
    );
}

/// uav2_fastest: equal largest values give no single fastest follower, values that are not
/// finite are left out and named, the input order does not matter, and without UAV2 or with a
/// single follower the claim is not assessed.
#[test]
fn uav2_fastest_ties_and_nan_are_explicit_and_deterministic() {
    let mut run = reproduced();
    run.series(1).peak_speed_first_10s = 30.0;
    let c = check(
        &run,
        "uav2_fastest",
        None,
        Verdict::Partly,
        &["fastest at first: none (UAV1, UAV2 tie at 30.0 m/s)"],
    );
    let mut reversed = run.clone();
    reversed.metrics.reverse();
    assert_eq!(reversed.claim("uav2_fastest", false), c);
    // A NaN is neither fastest nor in the way.
    let mut run = reproduced();
    run.series(3).peak_speed_first_10s = f64::NAN;
    check(
        &run,
        "uav2_fastest",
        None,
        Verdict::Reproduced,
        &["fastest at first: UAV2", "no finite peak speed: UAV3"],
    );
    run.series(2).peak_speed_first_10s = f64::NAN;
    check(
        &run,
        "uav2_fastest",
        None,
        Verdict::Partly,
        &["fastest at first: UAV1", "no finite peak speed: UAV2, UAV3"],
    );
    // No UAV2, or UAV2 alone: nothing to compare.
    let mut run = reproduced();
    run.metrics.retain(|m| m.id != 2);
    check(
        &run,
        "uav2_fastest",
        None,
        Verdict::NotAssessed,
        &["needs UAV2"],
    );
    let mut run = reproduced();
    run.metrics.retain(|m| m.id == 2);
    check(
        &run,
        "uav2_fastest",
        None,
        Verdict::NotAssessed,
        &["the run has UAV2"],
    );
}

/// zeno: what was measured — the shortest interval of each loop against h, and in how many
/// loops it equals h — instead of "h by construction".
#[test]
fn zeno_states_the_measured_minimum_of_each_loop_against_h() {
    let mut run = reproduced();
    let c = check(
        &run,
        "zeno",
        None,
        Verdict::Reproduced,
        &["(6 of 6)", "at least h = 0.01 s", "equals h in 6 of them"],
    );
    lacks(&c, "by construction");
    assert!(
        c.measured.contains("UAV3 velocity 0.010 s"),
        "{}",
        c.measured
    );
    run.agent(3).events.velocity.min = Some(2.0 * H);
    let c = check(
        &run,
        "zeno",
        None,
        Verdict::Reproduced,
        &["equals h in 5 of them"],
    );
    assert!(
        c.measured.contains("UAV3 velocity 0.020 s"),
        "{}",
        c.measured
    );
    run.agent(1).events.heading.min = Some(0.5 * H);
    check(
        &run,
        "zeno",
        None,
        Verdict::NotReproduced,
        &["shorter than one step h = 0.01 s: UAV1 heading 0.005 s"],
    );
}

/// zeno: a loop with fewer than two events has no interval and does not contradict the claim;
/// with no interval at all the claim still holds (nothing fired twice in a step).
#[test]
fn zeno_loops_with_fewer_than_two_events_do_not_fail() {
    let mut run = reproduced();
    run.agent(2).events.heading.min = None;
    let c = check(
        &run,
        "zeno",
        None,
        Verdict::Reproduced,
        &["(5 of 6)", "UAV2 heading had fewer than two events"],
    );
    assert!(
        c.measured.contains("fewer than two events: UAV2 heading"),
        "{}",
        c.measured
    );
    for a in &mut run.summary.agents {
        a.events.heading.min = None;
        a.events.velocity.min = None;
    }
    let c = check(
        &run,
        "zeno",
        None,
        Verdict::Reproduced,
        &["no loop had two events"],
    );
    assert!(
        c.measured.starts_with("no loop had two events"),
        "{}",
        c.measured
    );
}

/// actuators, density, estimation, final match: the why names the failing followers with
/// their measured values, and only them.
#[test]
fn whys_name_the_failing_followers_with_their_values() {
    let mut run = reproduced();
    run.series(2).thrust_stable = 14.0;
    let c = check(
        &run,
        "actuators_stable",
        None,
        Verdict::Partly,
        &["UAV2 from 14.0 s (T 14.0 s, τ 6.0 s)"],
    );
    lacks(&c, "UAV1");
    lacks(&c, "UAV3");
    let c = check(
        &reproduced(),
        "actuators_stable",
        None,
        Verdict::Reproduced,
        &["every follower stable by 6.0 s"],
    );
    lacks(&c, "rule:");

    let mut run = reproduced();
    run.series(1).velocity_density_drop = 20.0;
    let c = check(
        &run,
        "event_density",
        None,
        Verdict::Partly,
        &["velocity 4–12 s, heading 7–21 s", "UAV1 velocity at 20 s"],
    );
    lacks(&c, "UAV2");
    // The fallback names the least dense loop; its failure names the loops not dense enough.
    for m in &mut run.metrics {
        m.heading_density_drop = 60.0;
    }
    run.series(3).heading_early_late = 3.5;
    check(
        &run,
        "event_density",
        None,
        Verdict::Partly,
        &["(least: UAV3 heading, 3.5×)"],
    );
    run.series(3).heading_early_late = 1.5;
    check(
        &run,
        "event_density",
        None,
        Verdict::NotReproduced,
        &["not more than 2× as dense in the first 5 s as in the second half: UAV3 heading 1.5×"],
    );

    let mut run = reproduced();
    run.series(3).thrust_estimate_r2 = 0.3;
    run.series(1).torque_estimate_r2 = f64::NAN;
    let c = check(
        &run,
        "estimation",
        None,
        Verdict::Partly,
        &[
            "UAV3 thrust channel 0.30",
            "UAV1 yaw channel none (no samples over t ≥ 20 s)",
        ],
    );
    lacks(&c, "UAV2");
    check(
        &reproduced(),
        "estimation",
        None,
        Verdict::Reproduced,
        &["(least: UAV1 thrust channel, 0.90)"],
    );

    let mut run = reproduced();
    run.agent(2).final_errors.speed_error = 0.7;
    let c = check(
        &run,
        "final_match",
        None,
        Verdict::Partly,
        &["at t_end = 100 s: UAV2 Δu = +0.700 m/s, Δψ = +0.0000 rad"],
    );
    lacks(&c, "UAV1");
}

/// The statements carry the paper's numbers from `echelon_scenario::paper`, formatted, not typed in.
#[test]
fn statements_format_the_papers_numbers() {
    let run = reproduced();
    let statement = |key: &str| run.claim(key, false).statement;
    for (key, claimed, _) in SETTLES {
        assert!(
            statement(key).contains(&format!("around {claimed} s"))
                || statement(key).contains(&format!("about {claimed} s")),
            "{key}: {}",
            statement(key)
        );
    }
    assert!(
        statement("actuators_stable").contains(&format!("within {} s", paper::ACTUATORS_STABLE))
    );
    assert!(statement("event_density").contains(&format!(
        "after about {} s (velocity loop) and {} s (heading loop)",
        paper::DENSITY_DROP_VELOCITY,
        paper::DENSITY_DROP_HEADING
    )));
    let ratios: Vec<String> = paper::TRIGGER_RATIO
        .iter()
        .map(|r| format!("{:.1} %", 100.0 * r))
        .collect();
    assert!(statement("trigger_ratio")
        .contains(&format!("{}, {} and {}", ratios[0], ratios[1], ratios[2])));
    let range = |col: fn(&paper::Table2Row) -> f64| {
        let v: Vec<f64> = paper::TABLE2.iter().map(col).collect();
        format!(
            "{:.3}–{:.3} s",
            v.iter().copied().fold(f64::INFINITY, f64::min),
            v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        )
    };
    let t2 = statement("table2_avg");
    assert!(
        t2.contains(&format!("{} heading", range(|r| r.heading[2]))),
        "{t2}"
    );
    assert!(
        t2.contains(&format!("{} velocity", range(|r| r.velocity[2]))),
        "{t2}"
    );
    assert!(statement("zeno").contains(&format!("{:.3} s", paper::TABLE2[0].heading[0])));
}

/// final_match and the settle claims take their tolerances from the run's `[metrics]`, and
/// say so in the why and the rule.
#[test]
fn tolerances_come_from_the_run() {
    let mut run = reproduced();
    run.tolerances.speed_tolerance = 0.2;
    run.tolerances.heading_tolerance = 0.01;
    run.agent(1).final_errors.speed_error = 0.3;
    let c = check(
        &run,
        "final_match",
        None,
        Verdict::Partly,
        &["|Δu| ≤ 0.2 m/s and |Δψ| ≤ 0.01 rad", "UAV1 Δu = +0.300 m/s"],
    );
    assert!(
        c.rule.contains("|Δu| ≤ 0.2 m/s and |Δψ| ≤ 0.01 rad"),
        "{}",
        c.rule
    );
    run.agent(1).final_errors.speed_error = 0.2;
    run.agent(2).final_errors.heading_error = -0.01;
    check(&run, "final_match", None, Verdict::Reproduced, &["0.2 m/s"]);
    run.tolerances.position_tolerance = 0.25;
    assert!(run.claim("settle_x", false).rule.contains("|e_x| ≤ 0.25 m"));
    assert!(run.claim("settle_speed", false).rule.contains("≤ 0.2 m/s"));
    assert!(run
        .claim("settle_heading", false)
        .rule
        .contains("≤ 0.01 rad"));
}

/// Every claim carries the rule it applies, stated with the thresholds the code uses; the
/// rules depend on the run only through its tolerances.
#[test]
fn every_claim_carries_the_rule_it_applies() {
    let run = reproduced();
    let claims = run.claims(false);
    assert!(claims.iter().all(|c| !c.rule.is_empty()), "{claims:#?}");
    let rule = |key: &str| claims.iter().find(|c| c.key == key).unwrap().rule.clone();
    let has = |key: &str, parts: &[&str]| {
        let r = rule(key);
        for p in parts {
            assert!(r.contains(p), "{key} rule lacks {p:?}: {r}");
        }
    };
    has(
        "bounds",
        &["|e_x| ≥ b_x or |e_y| ≥ b_y", "±5 % of √2·b_y(t_end)"],
    );
    has(
        "settle_y",
        &["claimed 18 s +25 % = 22.5 s", "|e_y| ≤ 0.5 m", "√2·b"],
    );
    has(
        "uav2_fastest",
        &["first 10 s", "Equal largest values", "not finite"],
    );
    has("actuators_stable", &["2×", "10 s +25 % = 12.5 s"]);
    has(
        "event_density",
        &[
            "4 s window",
            "0.5 s",
            "at most 2×",
            "±50 %",
            "more than 2×",
            "first 5 s",
        ],
    );
    has(
        "table2_avg",
        &["±20 %", "±10 %", "UAV1–3", "fewer than two events"],
    );
    has(
        "trigger_ratio",
        &["within ±20 %", "partly when some are", "UAV1–3"],
    );
    has(
        "zeno",
        &["at least one step h", "fewer than two events", "no partly"],
    );
    has("final_match", &["|Δu| ≤ 0.5 m/s and |Δψ| ≤ 0.05 rad"]);
    has("estimation", &["t ≥ 20 s", "R² ≥ 0.5"]);
    assert!(!rule("event_density").contains("at least twice"));
    assert!(!rule("trigger_ratio").contains("fleet"));
    // A run where every claim fails has the same rules.
    let mut bad = reproduced();
    for id in 1..=3 {
        bad.violate(id, 10, 0.0);
        bad.agent(id).settle = SettleSummary {
            x: None,
            y: None,
            speed: None,
            heading: None,
        };
    }
    for (a, b) in claims.iter().zip(bad.claims(true)) {
        assert_eq!(a.rule, b.rule, "{}", a.key);
    }
}

/// Followers are matched by id, not by position: reversing the series metrics changes no
/// claim, and the trap of UAV2 is found with UAV2's own bound.
#[test]
fn followers_are_matched_by_id_not_by_position() {
    let mut run = reproduced();
    run.violate(2, 100, 0.2);
    run.series(2).final_b_y = 2.0;
    run.end_near_trap(2, 1.0);
    run.series(3).initial_course_offset = 1.0;
    let mut reversed = run.clone();
    reversed.metrics.reverse();
    for trap_mode in [false, true] {
        assert_eq!(run.claims(trap_mode), reversed.claims(trap_mode));
    }
    assert_eq!(trapped(&reversed.inputs(true)), vec![2]);
    assert!(trapped(&reversed.inputs(false)).is_empty());
    check(
        &reversed,
        "settle_y",
        Some(true),
        Verdict::Partly,
        &[&format!(
            "UAV2 ends at |e_y| = √2·b(t_end) = {:.2} m",
            SQRT_2 * 2.0
        )],
    );
}

/// Table 2 and the trigger ratios cover UAV1–3: a follower with a higher id is not assessed
/// (and named), not failed; a run of such followers only is not assessed.
#[test]
fn followers_without_a_paper_row_are_not_assessed_for_table2_claims() {
    let mut run = reproduced();
    let mut extra = run.agent(3).clone();
    extra.id = 4;
    extra.events.heading.mean = Some(10.0);
    extra.trigger_ratio_mean = 0.9;
    run.summary.agents.push(extra);
    let mut m = run.series(3).clone();
    m.id = 4;
    run.metrics.push(m);
    check(
        &run,
        "table2_avg",
        None,
        Verdict::Reproduced,
        &["UAV4 not assessed (Table 2 covers UAV1–3)"],
    );
    check(
        &run,
        "trigger_ratio",
        None,
        Verdict::Reproduced,
        &["UAV4 not assessed (the paper gives ratios for UAV1–3)"],
    );
    run.summary.agents.retain(|a| a.id == 4);
    run.metrics.retain(|m| m.id == 4);
    check(
        &run,
        "table2_avg",
        None,
        Verdict::NotAssessed,
        &["the run has UAV4"],
    );
    check(
        &run,
        "trigger_ratio",
        None,
        Verdict::NotAssessed,
        &["the run has UAV4"],
    );
}

/// table2_avg: a follower without a mean fails its cell, but the fleet average of that loop is
/// formed over the others (against the paper's over the same UAVs), never NaN, and the why
/// says which UAV is missing.
#[test]
fn a_missing_table2_mean_is_named_and_does_not_make_the_fleet_average_nan() {
    let mut run = reproduced();
    *mean_mut(run.agent(1), false) = None;
    let c = check(
        &run,
        "table2_avg",
        None,
        Verdict::Partly,
        &[
            "UAV1 heading no mean (fewer than two events)",
            "the heading fleet averages are over UAV2, UAV3 only: UAV1 has no heading mean",
            "heading +0.0 %",
        ],
    );
    assert!(!c.measured.contains("NaN"), "{}", c.measured);
    let over_two = (paper_mean(2, false) + paper_mean(3, false)) / 2.0;
    assert!(
        c.measured
            .contains(&format!("fleet averages {over_two:.4} / ")),
        "{}",
        c.measured
    );
}
