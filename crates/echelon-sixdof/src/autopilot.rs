//! Successive-loop-closure autopilot (README §4.3, B&M ch. 6): course → roll → aileron,
//! yaw damper → rudder, altitude → pitch → elevator, airspeed → throttle.
//!
//! Runs once per step of fixed length T_s. PI loops integrate trapezoidally with the
//! course-software anti-windup rule (the integrator gives back T_s/k_i of the excess per step);
//! the yaw damper is a Tustin-discretised washout. No trim offsets on the surfaces; only the
//! throttle carries its trim value.

use crate::linear::TransferFunctions;
use crate::state::{Controls, Observation};
use echelon_control::config::{
    require_finite, require_non_negative, require_positive, ConfigError,
};
use echelon_control::math::wrap_angle_half_open;
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_4;

/// Gains and limits of the autopilot (README §4.3). Defaults are the README's values
/// (the chapter-6 rules applied to the published coefficients, see [`LoopDesign`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AutopilotParams {
    /// Roll proportional gain k_p,φ \[rad/rad\] (default 3.0561487588391483).
    pub roll_kp: f64,
    /// Roll-rate gain k_d,φ \[rad/(rad/s)\] (default 0.043176880335671484).
    pub roll_kd: f64,
    /// Course PI proportional gain \[rad/rad\] (default 5.09683995922528).
    pub course_kp: f64,
    /// Course PI integral gain \[1/s\] (default 2.54841997961264).
    pub course_ki: f64,
    /// Bank-command limit: course PI limit and final clamp of φ_c \[rad\] (default 30°).
    pub roll_limit: f64,
    /// Aileron limit \[rad\] (default π/4).
    pub aileron_limit: f64,
    /// Yaw-damper gain k_r (default 0.2).
    pub yaw_damper_kr: f64,
    /// Yaw-damper washout pole p_wo \[rad/s\] (default 0.45).
    pub yaw_damper_p_wo: f64,
    /// Pitch proportional gain k_p,θ (default −13.182527400304826).
    pub pitch_kp: f64,
    /// Pitch-rate gain k_d,θ (default −0.7931145326249366).
    pub pitch_kd: f64,
    /// Elevator limit \[rad\] (default π/4).
    pub elevator_limit: f64,
    /// Altitude PI proportional gain \[rad/m\] (default 0.07743682495415995).
    pub altitude_kp: f64,
    /// Altitude PI integral gain \[rad/(m·s)\] (default 0.030974729981663986).
    pub altitude_ki: f64,
    /// Pitch-command limit of the altitude PI \[rad\] (default 30°).
    pub pitch_limit: f64,
    /// Altitude zone: h_c is clamped to h ± this \[m\] (default 10).
    pub altitude_zone: f64,
    /// Airspeed PI proportional gain \[1/(m/s)\] (default 0.6967388953626352).
    pub airspeed_kp: f64,
    /// Airspeed PI integral gain \[1/m\] (default 0.27414883032093157).
    pub airspeed_ki: f64,
    /// Throttle trim added to the airspeed PI output (default 0.676752).
    pub throttle_trim: f64,
    /// Limit of the airspeed PI output before the trim is added (default 1.0).
    pub throttle_pi_limit: f64,
}

impl Default for AutopilotParams {
    fn default() -> Self {
        Self {
            roll_kp: 3.0561487588391483,
            roll_kd: 0.043176880335671484,
            course_kp: 5.09683995922528,
            course_ki: 2.54841997961264,
            roll_limit: 0.5235987755982988,
            aileron_limit: FRAC_PI_4,
            yaw_damper_kr: 0.2,
            yaw_damper_p_wo: 0.45,
            pitch_kp: -13.182527400304826,
            pitch_kd: -0.7931145326249366,
            elevator_limit: FRAC_PI_4,
            altitude_kp: 0.07743682495415995,
            altitude_ki: 0.030974729981663986,
            pitch_limit: 0.5235987755982988,
            altitude_zone: 10.0,
            airspeed_kp: 0.6967388953626352,
            airspeed_ki: 0.27414883032093157,
            throttle_trim: 0.676752,
            throttle_pi_limit: 1.0,
        }
    }
}

impl AutopilotParams {
    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (f, v) in [
            ("roll_kp", self.roll_kp),
            ("roll_kd", self.roll_kd),
            ("course_kp", self.course_kp),
            ("course_ki", self.course_ki),
            ("yaw_damper_kr", self.yaw_damper_kr),
            ("pitch_kp", self.pitch_kp),
            ("pitch_kd", self.pitch_kd),
            ("altitude_kp", self.altitude_kp),
            ("altitude_ki", self.altitude_ki),
            ("airspeed_kp", self.airspeed_kp),
            ("airspeed_ki", self.airspeed_ki),
        ] {
            require_finite(f, v)?;
        }
        for (f, v) in [
            ("roll_limit", self.roll_limit),
            ("aileron_limit", self.aileron_limit),
            ("elevator_limit", self.elevator_limit),
            ("pitch_limit", self.pitch_limit),
            ("altitude_zone", self.altitude_zone),
            ("throttle_pi_limit", self.throttle_pi_limit),
        ] {
            require_positive(f, v)?;
        }
        require_non_negative("yaw_damper_p_wo", self.yaw_damper_p_wo)?;
        if !(0.0..=1.0).contains(&self.throttle_trim) {
            return Err(ConfigError::new(
                "throttle_trim",
                format!("must lie in [0, 1] (got {})", self.throttle_trim),
            ));
        }
        Ok(())
    }

    /// Gains by the chapter-6 design rules (README §4.3 "Gains") from transfer-function
    /// coefficients; limits and the throttle trim are taken from `self`.
    pub fn designed(&self, tf: &TransferFunctions, d: &LoopDesign, gravity: f64) -> Self {
        let w_phi = d.roll_bandwidth;
        let w_chi = w_phi / d.course_separation;
        let w_theta = d.pitch_bandwidth;
        let w_h = w_theta / d.altitude_separation;
        let w_v = d.airspeed_bandwidth;
        let pitch_kp = (w_theta * w_theta - tf.a_theta2) / tf.a_theta3;
        let k_theta_dc = pitch_kp * tf.a_theta3 / (tf.a_theta2 + pitch_kp * tf.a_theta3);
        Self {
            roll_kp: w_phi * w_phi / tf.a_phi2,
            roll_kd: (2.0 * d.roll_damping * w_phi - tf.a_phi1) / tf.a_phi2,
            course_kp: 2.0 * d.course_damping * w_chi * d.airspeed / gravity,
            course_ki: w_chi * w_chi * d.airspeed / gravity,
            yaw_damper_kr: d.yaw_damper_kr,
            yaw_damper_p_wo: d.yaw_damper_p_wo,
            pitch_kp,
            pitch_kd: (2.0 * d.pitch_damping * w_theta - tf.a_theta1) / tf.a_theta3,
            altitude_kp: 2.0 * d.altitude_damping * w_h / (k_theta_dc * d.airspeed),
            altitude_ki: w_h * w_h / (k_theta_dc * d.airspeed),
            airspeed_kp: (2.0 * d.airspeed_damping * w_v - tf.a_v1) / tf.a_v2,
            airspeed_ki: w_v * w_v / tf.a_v2,
            ..*self
        }
    }
}

/// Design targets of the chapter-6 rules (README §4.3). Defaults are the README's choices.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LoopDesign {
    /// Design airspeed V_a0 \[m/s\] (default 25).
    pub airspeed: f64,
    /// Roll bandwidth ω_φ \[rad/s\] (default 20).
    pub roll_bandwidth: f64,
    /// Roll damping ζ_φ (default 0.707).
    pub roll_damping: f64,
    /// Bandwidth separation ω_φ/ω_χ (default 20).
    pub course_separation: f64,
    /// Course damping ζ_χ (default 1).
    pub course_damping: f64,
    /// Pitch bandwidth ω_θ \[rad/s\] (default 24).
    pub pitch_bandwidth: f64,
    /// Pitch damping ζ_θ (default 0.707).
    pub pitch_damping: f64,
    /// Bandwidth separation ω_θ/ω_h (default 30).
    pub altitude_separation: f64,
    /// Altitude damping ζ_h (default 1).
    pub altitude_damping: f64,
    /// Airspeed bandwidth ω_V \[rad/s\] (default 1.5).
    pub airspeed_bandwidth: f64,
    /// Airspeed damping ζ_V (default 2).
    pub airspeed_damping: f64,
    /// Yaw-damper gain k_r (chosen, default 0.2).
    pub yaw_damper_kr: f64,
    /// Washout pole p_wo \[rad/s\] (chosen, default 0.45).
    pub yaw_damper_p_wo: f64,
}

impl Default for LoopDesign {
    fn default() -> Self {
        Self {
            airspeed: 25.0,
            roll_bandwidth: 20.0,
            roll_damping: 0.707,
            course_separation: 20.0,
            course_damping: 1.0,
            pitch_bandwidth: 24.0,
            pitch_damping: 0.707,
            altitude_separation: 30.0,
            altitude_damping: 1.0,
            airspeed_bandwidth: 1.5,
            airspeed_damping: 2.0,
            yaw_damper_kr: 0.2,
            yaw_damper_p_wo: 0.45,
        }
    }
}

/// sat(x, lo, hi) = min(max(x, lo), hi) (README §4.3).
#[inline]
fn sat(x: f64, lo: f64, hi: f64) -> f64 {
    x.max(lo).min(hi)
}

/// PI controller with trapezoidal integration and the course-software anti-windup (README §4.3).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PiController {
    kp: f64,
    ki: f64,
    limit: f64,
    integrator: f64,
    error_prev: f64,
}

impl PiController {
    /// A PI with gains `kp`, `ki` and output limit ±`limit`, integrator and previous error 0.
    pub fn new(kp: f64, ki: f64, limit: f64) -> Self {
        Self {
            kp,
            ki,
            limit,
            integrator: 0.0,
            error_prev: 0.0,
        }
    }

    /// One call with reference `yr` and measurement `y`, step `ts`; returns the saturated output.
    #[inline]
    pub fn update(&mut self, yr: f64, y: f64, ts: f64) -> f64 {
        let e = yr - y;
        self.integrator += 0.5 * ts * (e + self.error_prev);
        let u = self.kp * e + self.ki * self.integrator;
        let u_sat = sat(u, -self.limit, self.limit);
        if self.ki.abs() > 1e-4 {
            self.integrator += ts / self.ki * (u_sat - u);
        }
        self.error_prev = e;
        u_sat
    }

    /// The integrator state I.
    pub fn integrator(&self) -> f64 {
        self.integrator
    }
}

/// Yaw-damper washout k_r s/(s + p_wo), Tustin-discretised (README §4.3).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Washout {
    b0: f64,
    a1: f64,
    x_prev: f64,
    y_prev: f64,
}

impl Washout {
    /// Coefficients for gain `kr`, pole `p_wo` and step `ts` (a = 2/T_s); state zero.
    pub fn new(kr: f64, p_wo: f64, ts: f64) -> Self {
        let a = 2.0 / ts;
        Self {
            b0: kr * a / (a + p_wo),
            a1: (p_wo - a) / (a + p_wo),
            x_prev: 0.0,
            y_prev: 0.0,
        }
    }

    /// y_k = b0 x_k − b0 x_{k−1} − a1 y_{k−1}.
    #[inline]
    pub fn update(&mut self, x: f64) -> f64 {
        let y = self.b0 * x - self.b0 * self.x_prev - self.a1 * self.y_prev;
        self.x_prev = x;
        self.y_prev = y;
        y
    }

    /// (b0, a1) of the difference equation.
    pub fn coefficients(&self) -> (f64, f64) {
        (self.b0, self.a1)
    }
}

/// Commands to the autopilot at one step (README §4.3 "Commands").
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Setpoints {
    /// Airspeed command V_a,c \[m/s\].
    pub airspeed: f64,
    /// Course command χ_c \[rad\] (any branch; the loop wraps the error).
    pub course: f64,
    /// Altitude command h_c \[m\].
    pub altitude: f64,
    /// Bank feed-forward φ_ff \[rad\] added to the course PI output before the final clamp
    /// (0 in the golden scenario; a coordinated turn would use atan(V_a χ̇_c / g)).
    pub roll_feedforward: f64,
}

/// What the autopilot computed at one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AutopilotOutput {
    /// Surface and throttle commands u_k.
    pub controls: Controls,
    /// Bank command φ_c \[rad\] after its clamp.
    pub roll_command: f64,
    /// Pitch command θ_c \[rad\].
    pub pitch_command: f64,
    /// Altitude reference after the altitude zone, h_c′ \[m\].
    pub altitude_reference: f64,
}

/// The autopilot of README §4.3 with its loop states, for a fixed step T_s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Autopilot {
    params: AutopilotParams,
    ts: f64,
    course: PiController,
    altitude: PiController,
    airspeed: PiController,
    yaw_damper: Washout,
}

impl Autopilot {
    /// Validates `params` and builds the loops for step `ts` \[s\] (all states zero).
    pub fn new(params: &AutopilotParams, ts: f64) -> Result<Self, ConfigError> {
        params.validate()?;
        require_positive("ts", ts)?;
        let p = *params;
        Ok(Self {
            params: p,
            ts,
            course: PiController::new(p.course_kp, p.course_ki, p.roll_limit),
            altitude: PiController::new(p.altitude_kp, p.altitude_ki, p.pitch_limit),
            airspeed: PiController::new(p.airspeed_kp, p.airspeed_ki, p.throttle_pi_limit),
            yaw_damper: Washout::new(p.yaw_damper_kr, p.yaw_damper_p_wo, ts),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &AutopilotParams {
        &self.params
    }

    /// The step T_s \[s\].
    pub fn step_size(&self) -> f64 {
        self.ts
    }

    /// Clears all loop states (as at t = 0).
    pub fn reset(&mut self) {
        if let Ok(fresh) = Self::new(&self.params, self.ts) {
            *self = fresh;
        }
    }

    /// Computes u_k from the setpoints and the measurements of x_k (χ, φ, θ, p, q, r, h, V_a
    /// of `y`), advancing the loop states by one step. Does not allocate.
    #[inline]
    pub fn step(&mut self, sp: &Setpoints, y: &Observation) -> AutopilotOutput {
        let p = &self.params;
        let ts = self.ts;
        // Course → roll command.
        let chi_c = y.chi + wrap_angle_half_open(sp.course - y.chi);
        let roll_command = sat(
            sp.roll_feedforward + self.course.update(chi_c, y.chi, ts),
            -p.roll_limit,
            p.roll_limit,
        );
        // Roll → aileron.
        let aileron = sat(
            p.roll_kp * (roll_command - y.phi) - p.roll_kd * y.p,
            -p.aileron_limit,
            p.aileron_limit,
        );
        // Yaw damper → rudder.
        let rudder = self.yaw_damper.update(y.r);
        // Altitude → pitch command.
        let altitude_reference = sat(sp.altitude, y.h - p.altitude_zone, y.h + p.altitude_zone);
        let pitch_command = self.altitude.update(altitude_reference, y.h, ts);
        // Pitch → elevator.
        let elevator = sat(
            p.pitch_kp * (pitch_command - y.theta) - p.pitch_kd * y.q,
            -p.elevator_limit,
            p.elevator_limit,
        );
        // Airspeed → throttle.
        let throttle = sat(
            p.throttle_trim + self.airspeed.update(sp.airspeed, y.va, ts),
            0.0,
            1.0,
        );
        AutopilotOutput {
            controls: Controls {
                elevator,
                aileron,
                rudder,
                throttle,
            },
            roll_command,
            pitch_command,
            altitude_reference,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// README §4.3 "Gains": the design rules applied to the published coefficients give the
    /// tabulated gains (binary64, order as written).
    #[test]
    fn design_rules_reproduce_readme_gains() {
        let base = AutopilotParams::default();
        let got = base.designed(
            &TransferFunctions::AEROSONDE_PUBLISHED,
            &LoopDesign::default(),
            9.81,
        );
        let want = AutopilotParams::default();
        for (name, g, w) in [
            ("roll_kp", got.roll_kp, want.roll_kp),
            ("roll_kd", got.roll_kd, want.roll_kd),
            ("course_kp", got.course_kp, want.course_kp),
            ("course_ki", got.course_ki, want.course_ki),
            ("pitch_kp", got.pitch_kp, want.pitch_kp),
            ("pitch_kd", got.pitch_kd, want.pitch_kd),
            ("altitude_kp", got.altitude_kp, want.altitude_kp),
            ("altitude_ki", got.altitude_ki, want.altitude_ki),
            ("airspeed_kp", got.airspeed_kp, want.airspeed_kp),
            ("airspeed_ki", got.airspeed_ki, want.airspeed_ki),
        ] {
            assert!((g - w).abs() <= 2e-16 * w.abs(), "{name}: {g} vs {w}");
        }
        // K_θDC of the README table.
        let tf = TransferFunctions::AEROSONDE_PUBLISHED;
        let k = got.pitch_kp * tf.a_theta3 / (tf.a_theta2 + got.pitch_kp * tf.a_theta3);
        assert!((k - 0.8264801667409).abs() < 1e-13);
    }

    #[test]
    fn washout_coefficients_match_readme() {
        let w = Washout::new(0.2, 0.45, 0.01);
        let (b0, a1) = w.coefficients();
        assert!((b0 - 0.1995510102269893).abs() < 1e-16);
        assert!((a1 + 0.9955101022698929).abs() < 1e-16);
        // A washout passes a step at first and then forgets it: y → 0 for constant input.
        let mut w = w;
        let first = w.update(1.0);
        let mut last = first;
        for _ in 0..2000 {
            last = w.update(1.0);
        }
        assert!((first - b0).abs() < 1e-16 && last.abs() < 1e-3 * first);
    }

    /// The PI's anti-windup gives back exactly T_s/k_i of the excess per call (not a clamp):
    /// hand-computed sequence for a saturated loop.
    #[test]
    fn pi_anti_windup_is_the_course_software_rule() {
        let (kp, ki, lim, ts) = (2.0, 0.5, 1.0, 0.1);
        let mut pi = PiController::new(kp, ki, lim);
        let (mut i, mut ep) = (0.0f64, 0.0f64);
        for _ in 0..50 {
            let out = pi.update(3.0, 0.0, ts);
            let e = 3.0;
            i += 0.5 * ts * (e + ep);
            let u = kp * e + ki * i;
            let us = u.clamp(-lim, lim);
            i += ts / ki * (us - u);
            ep = e;
            assert_eq!(out, us);
            assert!((pi.integrator() - i).abs() < 1e-15);
        }
        // The integrator keeps winding (slowly) because only T_s of the excess is removed.
        assert!(
            pi.integrator() < 0.0 && pi.integrator() > -20.0,
            "{}",
            pi.integrator()
        );
        // With k_i ≈ 0 there is no anti-windup step.
        let mut p0 = PiController::new(1.0, 0.0, 0.5);
        assert_eq!(p0.update(2.0, 0.0, 0.01), 0.5);
        assert!((p0.integrator() - 0.01).abs() < 1e-16);
    }

    /// README §4.3: at t = 0 from the trim the pitch loop commands δe = +0.6593 rad.
    #[test]
    fn first_command_from_trim() {
        let mut ap = Autopilot::new(&AutopilotParams::default(), 0.01).unwrap();
        let (x, _) = crate::trim::aerosonde_published_trim();
        let y = x.observe(&crate::state::Wind::CALM);
        let sp = Setpoints {
            airspeed: 25.0,
            course: 0.0,
            altitude: 100.0,
            roll_feedforward: 0.0,
        };
        let out = ap.step(&sp, &y);
        // First row of aerosonde_closed_inputs.csv. JSBSim's h starts at 100.000000036 m
        // (ft/m round trip), which moves δe by k_p,θ·k_p,h·3.6e-8 ≈ 3.7e-8.
        assert!(
            (out.controls.elevator - 0.6592744532398813).abs() < 5e-8,
            "{}",
            out.controls.elevator
        );
        assert_eq!(out.controls.aileron, 0.0);
        assert_eq!(out.controls.rudder, 0.0);
        assert!((out.controls.throttle - 0.6767517967094443).abs() < 1e-9);
    }

    #[test]
    fn invalid_parameters_are_named() {
        let p = AutopilotParams {
            aileron_limit: 0.0,
            ..AutopilotParams::default()
        };
        assert_eq!(Autopilot::new(&p, 0.01).unwrap_err().field, "aileron_limit");
        let p = AutopilotParams {
            throttle_trim: 1.5,
            ..AutopilotParams::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "throttle_trim");
        assert_eq!(
            Autopilot::new(&AutopilotParams::default(), 0.0)
                .unwrap_err()
                .field,
            "ts"
        );
        let from_toml: AutopilotParams = toml::from_str("altitude_zone = 5.0").unwrap();
        assert_eq!(from_toml.altitude_zone, 5.0);
        assert_eq!(from_toml.roll_kp, AutopilotParams::default().roll_kp);
        assert!(toml::from_str::<AutopilotParams>("altitude_zon = 5.0").is_err());
    }
}
