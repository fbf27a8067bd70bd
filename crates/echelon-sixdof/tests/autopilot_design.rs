//! The design chain for a new airframe: trim → transfer functions → chapter-6 gains →
//! autopilot, flown on the 6-DOF model (README §3.3, §4.3). For the Aerosonde the chain must
//! land next to the README's gains and fly the closed-loop scenario to its commands.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use echelon_control::math::wrap_angle_half_open;
use echelon_sixdof::autopilot::{Autopilot, AutopilotParams, LoopDesign, Setpoints};
use echelon_sixdof::linear::{Difference, OperatingPoint, TransferFunctions};
use echelon_sixdof::model::Aircraft;
use echelon_sixdof::state::Wind;
use echelon_sixdof::trim::{trim, TrimRequest};
use std::f64::consts::PI;

#[test]
fn gains_designed_from_our_trim_fly_the_closed_loop_scenario() {
    let ac = Aircraft::default();
    let t = trim(&ac, &TrimRequest::default()).unwrap();
    let op = OperatingPoint::from_trim(&t);
    let tf = TransferFunctions::compute(&ac, &op, Difference::Central(1e-5));
    let base = AutopilotParams {
        throttle_trim: t.controls.throttle,
        ..AutopilotParams::default()
    };
    let params = base.designed(&tf, &LoopDesign::default(), 9.81);
    let readme = AutopilotParams::default();
    // Our trim differs from the published one by ~1e-4 rad in α and we use the exact thrust
    // slope (0.85 % below the published forward difference): the gains move by < 1 %.
    for (name, g, w) in [
        ("roll_kp", params.roll_kp, readme.roll_kp),
        ("pitch_kp", params.pitch_kp, readme.pitch_kp),
        ("altitude_kp", params.altitude_kp, readme.altitude_kp),
        ("airspeed_kp", params.airspeed_kp, readme.airspeed_kp),
        ("airspeed_ki", params.airspeed_ki, readme.airspeed_ki),
    ] {
        assert!(((g - w) / w).abs() < 0.01, "{name}: {g} vs {w}");
    }

    let mut ap = Autopilot::new(&params, 0.01).unwrap();
    let mut x = t.state;
    x.pd = -100.0;
    let mut max_bank = 0.0f64;
    for k in 0..10000 {
        let tk = k as f64 * 0.01;
        let sp = Setpoints {
            airspeed: if tk < 40.0 { 25.0 } else { 30.0 },
            course: if tk < 20.0 {
                0.0
            } else if tk < 60.0 {
                PI / 2.0
            } else {
                -PI / 4.0
            },
            altitude: if tk < 5.0 { 100.0 } else { 150.0 },
            roll_feedforward: 0.0,
        };
        let out = ap.step(&sp, &x.observe(&Wind::CALM));
        x = ac.step(&x, &out.controls, 0.01);
        max_bank = max_bank.max(x.euler_angles().0.abs());
    }
    let y = x.observe(&Wind::CALM);
    assert!((y.h - 150.0).abs() < 0.2, "h {}", y.h);
    assert!((y.va - 30.0).abs() < 0.05, "V_a {}", y.va);
    assert!(
        wrap_angle_half_open(y.chi + PI / 4.0).abs() < 0.01,
        "χ {}",
        y.chi
    );
    // The bank command is limited to 30°; φ itself overshoots a little (golden: 31.6°).
    assert!(max_bank > 0.5 && max_bank < 0.58, "max |φ| {max_bank}");
}
