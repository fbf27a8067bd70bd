//! Robustness (issue 6): random valid scenarios always end with a status, random text as a
//! scenario is always an error and never a panic, and engineered NaN/∞ paths end the run as
//! `diverged` at the right time, agent and signal. Property tests use few cases and horizons
//! of at most 2 s so the suite stays fast in debug builds.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use echelon_control::baseline::FixedTimeSmcParams;
use echelon_control::proposed::{InnerLoopGains, ProposedParams};
use echelon_control::trigger::TriggerParams;
use echelon_model::disturbance::Sinusoid;
use echelon_model::fault::{ChannelFault, FaultParams};
use echelon_model::formation::FollowerSpec;
use echelon_model::plant::PointMassState;
use echelon_scenario::diagnostics::config_error;
use echelon_scenario::parse::parse_error;
use echelon_scenario::scenario::{
    ActuatorLimits, ControllerSpec, FormationSpec, LeaderMode, Scenario, ScenarioError,
};
use echelon_sim::engine::Parallelism;
use echelon_sim::engine::{RunStatus, Simulation};
use echelon_sim::session::run_in_memory;
use proptest::prelude::*;
use std::f64::consts::PI;

/// Runs a scenario with the recorder and the metrics attached; returns the status, the CSV and
/// the summary as JSON.
fn run(s: &Scenario) -> (RunStatus, Vec<u8>, String) {
    let (status, summary, csv) = run_in_memory(&s.clone().validated().unwrap(), Parallelism::Auto)
        .expect("a valid scenario builds");
    let json = serde_json::to_string(&summary).expect("a summary always serialises");
    (status, csv, json)
}

fn channel_fault() -> impl Strategy<Value = ChannelFault> {
    (
        0.05..=1.0f64,
        -1.0..1.0f64,
        0.0..3.0f64,
        0.1..10.0f64,
        any::<bool>(),
    )
        .prop_map(
            |(effectiveness, bias, onset, growth_rate, enabled)| ChannelFault {
                effectiveness,
                bias,
                onset,
                growth_rate,
                enabled,
            },
        )
}

fn fault() -> impl Strategy<Value = FaultParams> {
    (channel_fault(), channel_fault()).prop_map(|(thrust, torque)| FaultParams { thrust, torque })
}

fn trigger() -> impl Strategy<Value = TriggerParams> {
    (0.01..1.0f64, 0.001..0.5f64, any::<bool>()).prop_map(|(gamma, phi, current)| {
        let mut t = TriggerParams::yaw_default();
        t.gamma = gamma;
        t.phi = phi;
        if current {
            t.tanh_arg = echelon_control::trigger::TanhArgument::Current;
        }
        t
    })
}

/// Follower k (0-based) tracks an earlier vertex, so the graph is always a tree.
fn followers() -> impl Strategy<Value = Vec<FollowerSpec>> {
    prop::collection::vec(
        (
            (-80.0..80.0f64, -80.0..80.0f64),
            (
                -60.0..100.0f64,
                -60.0..60.0f64,
                -PI..PI,
                0.0..30.0f64,
                -1.0..1.0f64,
            ),
            any::<prop::sample::Index>(),
            prop::option::of(fault()),
        ),
        1..=4,
    )
    .prop_map(|rows| {
        rows.into_iter()
            .enumerate()
            .map(|(k, (offset, (x, y, psi, u, r), nb, fault))| FollowerSpec {
                initial: PointMassState { x, y, psi, u, r },
                offset: [offset.0, offset.1],
                neighbour: nb.index(k + 1),
                fault,
            })
            .collect()
    })
}

/// Loop gains within their valid ranges; γ̄ is set later from the trigger.
fn inner_loop() -> impl Strategy<Value = InnerLoopGains> {
    (
        0.1..50.0f64,
        0.001..1.0f64,
        0.1..10.0f64,
        0.001..1.0f64,
        0.1..20.0f64,
        0.01..1.0f64,
    )
        .prop_map(
            |(nn_learn, nn_leak, est_gain, est_leak, feedback, robust_xi)| InnerLoopGains {
                nn_learn: Some(nn_learn),
                nn_leak: Some(nn_leak),
                est_gain: Some(est_gain),
                est_leak: Some(est_leak),
                feedback: Some(feedback),
                robust_gain: None,
                robust_xi: Some(robust_xi),
            },
        )
}

prop_compose! {
    fn valid_scenario()(
        kind in 0..3usize,
        horizon_steps in 1u64..=200,
        h in prop::sample::select(vec![0.005, 0.01, 0.02]),
        k_y in 0.5..5.0f64,
        k_v in 0.5..5.0f64,
        heading in (0.1..50.0f64, 0.001..1.0f64, 0.1..10.0f64),
        yaw_loop in inner_loop(),
        speed_loop in inner_loop(),
        margins in (1.01..5.0f64, 1.01..5.0f64),
        network in (1usize..=301, 0.05..1.0f64, 1.0..15.0f64),
        smc in (0.1..0.95f64, 1.05..2.5f64, 0.1..5.0f64),
        triggers in (trigger(), trigger()),
        fault in fault(),
        followers in followers(),
        controlled in any::<bool>(),
        disturbance in (0.0..2.0f64, 0.0..2.0f64, any::<bool>()),
        limits in prop::option::of((0.5..50.0f64, 0.1..10.0f64)),
    ) -> Scenario {
        let mut s = Scenario {
            name: "random".into(),
            ..Scenario::default()
        };
        s.time.h = h;
        s.time.horizon = horizon_steps as f64 * h;
        s.trigger.yaw = triggers.0;
        s.trigger.thrust = triggers.1;
        let yaw_gain = margins.0 * (triggers.0.gamma + triggers.0.phi);
        let thrust_gain = margins.1 * (triggers.1.gamma + triggers.1.phi);
        let mut cascade = echelon_control::CascadeParams::default();
        cascade.guidance.k_y = k_y;
        cascade.guidance.k_v = k_v;
        s.controller = match kind {
            0 | 1 => {
                let mut p = ProposedParams::default();
                (p.heading.k1, p.heading.k2, p.heading.k3) = heading;
                p.yaw_rate = InnerLoopGains { robust_gain: Some(yaw_gain), ..yaw_loop };
                p.speed = InnerLoopGains { robust_gain: Some(thrust_gain), ..speed_loop };
                p.network.nodes = network.0;
                p.network.width = network.1;
                p.network.center_min = -network.2;
                p.network.center_max = network.2;
                if kind == 0 {
                    ControllerSpec::with_cascade::<echelon_control::ProposedController>(cascade, p)
                } else {
                    ControllerSpec::with_cascade::<echelon_control::TimeTriggeredController>(
                        cascade, p,
                    )
                }
            }
            _ => {
                let mut b = FixedTimeSmcParams::default();
                (b.a1, b.a2) = (smc.0, smc.1);
                b.speed.k1 = smc.2;
                b.yaw_rate.robust_gain = yaw_gain;
                b.speed.robust_gain = thrust_gain;
                ControllerSpec::with_cascade::<echelon_control::baseline::FixedTimeSmcController>(
                    cascade, b,
                )
            }
        };
        s.fault = fault;
        s.formation = FormationSpec::Explicit { followers };
        s.leader.mode = if controlled { LeaderMode::Controlled } else { LeaderMode::Virtual };
        s.disturbance.d_u = vec![Sinusoid::new(disturbance.0, 0.3, 0.1)];
        s.disturbance.d_r = vec![Sinusoid::new(disturbance.1, 0.7, 0.2)];
        s.disturbance.enabled = disturbance.2;
        s.actuator = match limits {
            Some((thrust_max, torque_max)) => ActuatorLimits {
                thrust_max: Some(thrust_max),
                torque_max: Some(torque_max),
            },
            None => ActuatorLimits::default(),
        };
        s.metrics.tail_window = s.time.horizon;
        s
    }
}

/// TOML-looking text: real and misspelt sections and keys, odd values, stray characters.
fn tomlish() -> impl Strategy<Value = String> {
    let sections = prop::sample::select(vec![
        "[time]",
        "[leader]",
        "[formation]",
        "[[formation.followers]]",
        "[controller]",
        "[controller.guidance]",
        "[controller.yaw_rate]",
        "[controller.network]",
        "[controller.heading_filter]",
        "[trigger.yaw]",
        "[fault.thrust]",
        "[formation.followers.fault.torque]",
        "[disturbance]",
        "[divergence]",
        "[metrics]",
        "[actuator]",
        "[controler]",
        "[time.h]",
        "[[disturbance.d_u]]",
        "",
    ]);
    let keys = prop::sample::select(vec![
        "h",
        "horizon",
        "stepp",
        "type",
        "source",
        "preset",
        "mode",
        "trajectory",
        "offset",
        "initial",
        "neighbour",
        "k_y",
        "k_v",
        "bound_x",
        "nodes",
        "width",
        "center_min",
        "center_max",
        "gamma",
        "phi",
        "effectiveness",
        "bias",
        "onset",
        "growth_rate",
        "d_u",
        "robust_gain",
        "feedback",
        "est_leak",
        "zeta",
        "omega_n",
        "max_speed",
        "iae_from",
        "thrust_max",
        "a1",
        "name",
        "followers",
        "x",
        "\"quoted key\"",
        "a.b",
    ]);
    let values = prop::sample::select(vec![
        "0.01",
        "-0.01",
        "0",
        "1",
        "-3",
        "1e308",
        "-1e308",
        "1e-320",
        "nan",
        "inf",
        "-inf",
        "-0.0",
        "100.005",
        "18446744073709551615",
        "9223372036854775807",
        "\"proposed\"",
        "\"fixed_time_smc\"",
        "\"time_triggered\"",
        "\"explicit\"",
        "\"table1\"",
        "\"diamond\"",
        "\"straight\"",
        "\"\"",
        "true",
        "[]",
        "[1.0]",
        "[1.0, 2.0]",
        "[1.0, \"a\"]",
        "{ }",
        "{ type = \"straight\", x0 = 0.0 }",
        "{ type = \"paper\" }",
        "{ x = 0.0, y = 0.0, psi = 0.0, u = 1.0, r = 0.0 }",
        "{ initial = 1.0, terminal = 2.0, decay = 0.2 }",
        "1979-05-27",
        "'literal'",
        "[{ amplitude = 1e308, omega = 1e308 }]",
    ]);
    let line = prop_oneof![
        3 => (keys.clone(), values).prop_map(|(k, v)| format!("{k} = {v}")),
        1 => sections.prop_map(str::to_string),
        1 => "[ -~]{0,12}",
    ];
    prop::collection::vec(line, 0..14).prop_map(|lines| lines.join("\n"))
}

/// Odd values for a mutated scenario.
const ODD_VALUES: &[&str] = &[
    "0",
    "-1",
    "0.0",
    "-0.01",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "inf",
    "-inf",
    "2",
    "1000001",
    "\"x\"",
    "\"robust\"",
    "true",
    "[]",
    "[0.0]",
    "[1.0, 2.0, 3.0]",
    "{ }",
    "{ amplitude = nan }",
    "1.5",
    "0.999999",
    "100.005",
    "-40.0",
];

/// The paper's scenario with up to four lines changed: a value replaced by an odd one, a line
/// dropped or doubled, a key misspelt. Most of these parse and reach the range checks.
fn mutated_paper() -> impl Strategy<Value = String> {
    let lines: Vec<String> = echelon_scenario::scenario::PAPER_SCENARIO_TOML
        .lines()
        .map(str::to_string)
        .collect();
    let n = lines.len();
    prop::collection::vec((0..n, 0..4u8, prop::sample::select(ODD_VALUES)), 1..=4).prop_map(
        move |edits| {
            let mut out = lines.clone();
            for (i, op, value) in edits {
                let i = i.min(out.len().saturating_sub(1));
                let Some(line) = out.get(i).cloned() else {
                    continue;
                };
                match (op, line.split_once(" = ")) {
                    (0, Some((key, rest))) => {
                        // Keep a trailing comment out of the new value's way.
                        let comment = rest.find('#').map(|c| &rest[c..]).unwrap_or("");
                        out[i] = format!("{key} = {value}  {comment}");
                    }
                    (1, _) => {
                        out.remove(i);
                    }
                    (2, _) => out.insert(i, line),
                    (_, Some((key, rest))) => out[i] = format!("{key}x = {rest}"),
                    _ => {}
                }
            }
            out.join("\n")
        },
    )
}

/// Every line number a diagnostic quotes lies inside the text.
fn check_error(text: &str, err: &ScenarioError) {
    let shown = err.explain(text);
    assert!(!shown.is_empty());
    assert!(!shown.contains("panicked"));
    let lines = text.split('\n').count();
    match err {
        ScenarioError::Parse(_) => {
            let e = toml::from_str::<Scenario>(text).expect_err("the same text fails again");
            let d = parse_error(text, &e);
            if let Some(loc) = d.location {
                assert!(
                    loc.line >= 1 && loc.line <= lines,
                    "{loc:?} in {lines} lines"
                );
            }
        }
        ScenarioError::Invalid(e) => {
            assert!(!e.field.is_empty(), "an unnamed field: {e}");
            let d = config_error(Some(text), e);
            if let Some(loc) = d.location {
                assert!(
                    loc.line >= 1 && loc.line <= lines,
                    "{loc:?} in {lines} lines"
                );
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn random_valid_scenarios_end_with_a_status(s in valid_scenario()) {
        prop_assert!(s.validate().is_ok(), "{:?}", s.validate());
        // The resolved file gives back the same scenario: a run can always be repeated.
        let back = Scenario::from_toml(&s.to_toml()).expect("the resolved scenario parses");
        prop_assert_eq!(&back, &s.resolved());
        runs_to_a_status(&s)?;
    }
}

/// Runs a valid scenario and checks that it ended with a status the outputs agree with: a
/// completed run recorded every step of every agent and says `completed`; a diverged one
/// names a time within the horizon, an existing agent, a signal and a reason, recorded at
/// least its first step and no more than all, and says `diverged`.
fn runs_to_a_status(s: &Scenario) -> Result<(), TestCaseError> {
    let (status, csv, json) = run(s);
    let steps = s.time.steps();
    let agents =
        s.formation.followers().len() + usize::from(s.leader.mode == LeaderMode::Controlled);
    let rows = csv.iter().filter(|&&b| b == b'\n').count() - 1;
    match &status {
        RunStatus::Completed => {
            prop_assert_eq!(rows as u64, (steps + 1) * agents as u64);
            prop_assert!(json.contains("\"status\":\"completed\""));
        }
        RunStatus::Diverged(d) => {
            prop_assert!(d.t >= 0.0 && d.t <= s.time.horizon + 1e-9, "{:?}", d);
            prop_assert!(d.agent <= s.formation.followers().len());
            prop_assert!(!d.signal.is_empty() && !d.reason.is_empty());
            prop_assert!(rows >= agents && rows as u64 <= (steps + 1) * agents as u64);
            prop_assert!(json.contains("\"status\":\"diverged\""));
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_are_an_error_not_a_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        match Scenario::parse_toml(&text) {
            Ok(s) => {
                if let Err(e) = s.validate() {
                    check_error(&text, &ScenarioError::Invalid(e));
                }
            }
            Err(e) => check_error(&text, &e),
        }
    }

    /// The paper scenario's file with up to four lines changed (a key given an odd value,
    /// removed, repeated or misspelt): refused with a located field (or as not TOML), or
    /// accepted, and then its resolved file reads back to the same scenario and a short run
    /// of it ends with a status its outputs agree with.
    #[test]
    fn mutated_scenarios_are_refused_with_a_located_field_or_run(text in mutated_paper()) {
        match Scenario::from_toml(&text) {
            Ok(mut s) => {
                // What was accepted can be written out and read back: the run repeats.
                let back = Scenario::from_toml(&s.to_toml());
                prop_assert!(back.is_ok(), "the resolved file is refused: {:?}", back.err());
                prop_assert_eq!(&back.unwrap(), &s.resolved());
                // A mutation that is still valid runs (briefly) to a status.
                s.time.horizon = 20.0 * s.time.h;
                s.metrics.iae_from = 0.0;
                if s.validate().is_ok() {
                    runs_to_a_status(&s)?;
                }
            }
            Err(e) => {
                check_error(&text, &e);
                // Whatever is refused names a field (or says the text is not TOML).
                let shown = e.explain(&text);
                prop_assert!(
                    shown.starts_with("invalid scenario field `") || shown.starts_with("invalid TOML"),
                    "{}", shown
                );
            }
        }
    }

    #[test]
    fn random_toml_is_an_error_not_a_panic(text in tomlish()) {
        match Scenario::parse_toml(&text) {
            Ok(s) => match s.validate() {
                // Whatever validates also builds and round-trips.
                Ok(()) => {
                    prop_assert!(Simulation::new(&s.clone().validated().unwrap()).is_ok());
                    prop_assert!(Scenario::from_toml(&s.to_toml()).is_ok());
                }
                Err(e) => check_error(&text, &ScenarioError::Invalid(e)),
            },
            Err(e) => check_error(&text, &e),
        }
    }
}

/// A follower starting at `x`, tracking the leader, for a short run.
fn one_follower(extra: &str, x: &str) -> Scenario {
    let text = format!(
        "[time]\nhorizon = 2.0\n{extra}\n[formation]\nsource = \"explicit\"\n\
         [[formation.followers]]\noffset = [-40.0, 40.0]\n\
         initial = {{ x = {x}, y = 0.0, psi = 1.0, u = 1.0, r = 0.0 }}\n"
    );
    Scenario::from_toml(&text).unwrap_or_else(|e| panic!("{}", e.explain(&text)))
}

#[test]
fn absurd_gains_overflow_to_infinity_and_end_the_run_at_once() {
    // γ̄ and k_5 near f64::MAX: −k_5·e_r − γ̄·tanh(…) overflows to −∞ at the first step.
    let s = one_follower(
        "[controller]\ntype = \"proposed\"\n[controller.yaw_rate]\nfeedback = 1.5e308\nrobust_gain = 1.5e308\n",
        "-20.0",
    );
    let (status, csv, json) = run(&s);
    let RunStatus::Diverged(d) = status else {
        panic!("expected a divergence, got {status:?}")
    };
    assert_eq!((d.t, d.step, d.agent), (0.0, 0, 1));
    assert_eq!(d.signal, "tau_d");
    assert!(d.value.is_infinite(), "{d:?}");
    assert!(
        d.reason.contains("not finite") && d.reason.contains("inf"),
        "{}",
        d.reason
    );
    // The step that produced it is recorded (header + one row) and the summary says so.
    let text = String::from_utf8(csv).unwrap();
    assert_eq!(text.lines().count(), 2, "{text}");
    assert!(text.lines().nth(1).unwrap().contains("inf"), "{text}");
    assert!(json.contains("\"status\":\"diverged\"") && json.contains("\"signal\":\"tau_d\""));
    // Stopped at t = 0: the tail window observed is the single sample at 0, not the 2 s a
    // completed run would have covered.
    assert!(json.contains("\"window\":0.0"), "{json}");
}

#[test]
fn a_nan_in_the_guidance_is_reported_as_the_guidance_output() {
    // 10^300 m from the slot: e² overflows, sin(π e²/b²) is NaN and so is ψ_d. The report
    // names ψ_d, the first non-finite signal, not the commands it spoiled.
    let s = one_follower("", "1e300");
    let (status, _, _) = run(&s);
    let RunStatus::Diverged(d) = status else {
        panic!("expected a divergence, got {status:?}")
    };
    assert_eq!((d.step, d.agent), (0, 1));
    assert_eq!(d.signal, "psi_d");
    assert!(d.value.is_nan());
    assert!(d.reason.contains("guidance"), "{}", d.reason);
}

#[test]
fn large_but_finite_gains_run_away_and_are_caught_by_the_limits() {
    let s = one_follower(
        "[controller]\ntype = \"proposed\"\n[controller.speed]\nfeedback = 1e6\n",
        "-20.0",
    );
    let (status, csv, _) = run(&s);
    let RunStatus::Diverged(d) = status else {
        panic!("expected a divergence, got {status:?}")
    };
    assert_eq!(d.signal, "u");
    assert!(d.value.abs() > s.divergence.max_speed);
    assert!(d.t > 0.0 && d.t <= 0.05, "{d:?}");
    // Every step before the divergence is in the time series.
    let rows = String::from_utf8(csv).unwrap().lines().count() - 1;
    assert_eq!(rows as u64, d.step, "rows up to the divergence");
}

#[test]
fn validation_rejects_what_would_break_the_numbers() {
    let err = |text: &str| match Scenario::from_toml(text) {
        Err(ScenarioError::Invalid(e)) => e.field,
        other => panic!("expected a range error for {text:?}, got {other:?}"),
    };
    let explicit = |rows: &str| format!("[formation]\nsource = \"explicit\"\n{rows}");
    let follower = |offset: &str, extra: &str| {
        format!(
            "[[formation.followers]]\noffset = {offset}\n\
             initial = {{ x = 0.0, y = 0.0, psi = 1.0, u = 1.0, r = 0.0 }}\n{extra}"
        )
    };
    // Two followers on one slot, directly or through the graph (s_2 = Δ_2 + s_1).
    let same = explicit(&(follower("[1.0, 2.0]", "") + &follower("[1.0, 2.0]", "")));
    assert_eq!(err(&same), "formation.followers[1].offset");
    let via = explicit(
        &(follower("[1.0, 2.0]", "")
            + &follower("[0.5, 1.0]", "")
            + &follower("[0.5, 1.0]", "neighbour = 2\n")),
    );
    assert_eq!(err(&via), "formation.followers[2].offset");
    // A follower on a controlled leader's own point; on a virtual leader's it is allowed.
    let on_leader = explicit(&follower("[0.0, 0.0]", ""));
    assert!(Scenario::from_toml(&on_leader).is_ok());
    assert_eq!(
        err(&format!("[leader]\nmode = \"controlled\"\n{on_leader}")),
        "formation.followers[0].offset"
    );
    // Initial states beyond the divergence limits.
    let fast = explicit(&follower("[1.0, 2.0]", "").replace("u = 1.0", "u = 5.0"));
    assert!(Scenario::from_toml(&fast).is_ok());
    assert_eq!(
        err(&format!("[divergence]\nmax_speed = 4.0\n{fast}")),
        "formation.followers[0].initial.u"
    );
    // Heading-estimator leakage too strong for the Euler step; RBF layouts that overflow.
    let c = "[controller]\ntype = \"proposed\"\n";
    assert_eq!(
        err(&format!("{c}[controller.heading]\nk2 = 100.0\n")),
        "controller.heading.k2"
    );
    assert!(Scenario::from_toml(&format!("{c}[controller.heading]\nk2 = 99.0\n")).is_ok());
    assert_eq!(
        err(&format!("{c}[controller.network]\nwidth = 1e-160\n")),
        "controller.network.width"
    );
    assert_eq!(
        err(&format!(
            "{c}[controller.network]\ncenter_min = -1e308\ncenter_max = 1e308\n"
        )),
        "controller.network.center_max"
    );
    // Disturbances whose argument ω·t or amplitude sum overflows within the run.
    assert_eq!(
        err("[time]\nhorizon = 10.0\n[disturbance]\nd_r = [{ amplitude = 0.1, omega = 1e308 }]\n"),
        "disturbance.d_r[0].omega"
    );
    assert!(Scenario::from_toml(
        "[time]\nhorizon = 10.0\n[disturbance]\nd_r = [{ amplitude = 0.1, omega = 1e306 }]\n"
    )
    .is_ok());
    assert_eq!(
        err("[disturbance]\nd_u = [{ amplitude = 1e308 }, { amplitude = -1e308 }]\n"),
        "disturbance.d_u[1].amplitude"
    );
    // A reference that leaves the finite numbers before the horizon.
    assert_eq!(
        err("[time]\nhorizon = 10.0\n[leader]\ntrajectory = { type = \"straight\", x0 = 0.0, y0 = 0.0, heading = 0.0, speed = 1e308 }\n"),
        "leader.trajectory"
    );
}
