//! Trim at a given airspeed, flight-path angle and turn radius (README §3.3, B&M ch. 5).
//!
//! The trim is coordinated (β = 0) and steady: the six unknowns (α, φ, δe, δa, δr, δt) are
//! found by Newton's method (finite-difference Jacobian, backtracking line search) so that
//! u̇ = v̇ = ẇ = ṗ = q̇ = ṙ = 0, with θ fixed by γ and the body rates by the turn rate
//! ψ̇ = V_a cos γ / R. Calm air is assumed (the trim is air-relative).

use crate::linalg::solve;
use crate::model::Aircraft;
use crate::state::{Controls, EulerState, State, Wind};
use echelon_control::config::{require_finite, require_positive, ConfigError};
use serde::{Deserialize, Serialize};

/// What to trim for. Default: 25 m/s, level, straight (the published case of README §3.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrimRequest {
    /// Airspeed V_a \[m/s\] (default 25).
    pub airspeed: f64,
    /// Flight-path angle γ \[rad\], climb positive (default 0); |γ| < π/2.
    pub flight_path_angle: f64,
    /// Turn radius R \[m\]: positive for a right (clockwise) turn, negative for a left one,
    /// absent for straight flight (default).
    pub turn_radius: Option<f64>,
}

impl Default for TrimRequest {
    fn default() -> Self {
        Self {
            airspeed: 25.0,
            flight_path_angle: 0.0,
            turn_radius: None,
        }
    }
}

impl TrimRequest {
    /// Checks the request; names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        require_positive("airspeed", self.airspeed)?;
        require_finite("flight_path_angle", self.flight_path_angle)?;
        if self.flight_path_angle.abs() >= 1.5 {
            return Err(ConfigError::new(
                "flight_path_angle",
                format!(
                    "must satisfy |γ| < 1.5 rad (got {})",
                    self.flight_path_angle
                ),
            ));
        }
        if let Some(r) = self.turn_radius {
            if !r.is_finite() || r == 0.0 {
                return Err(ConfigError::new(
                    "turn_radius",
                    format!("must be a finite non-zero radius in m, or absent (got {r})"),
                ));
            }
        }
        Ok(())
    }

    /// Turn rate ψ̇ = V_a cos γ / R \[rad/s\] (0 for straight flight).
    pub fn turn_rate(&self) -> f64 {
        match self.turn_radius {
            Some(r) => self.airspeed * self.flight_path_angle.cos() / r,
            None => 0.0,
        }
    }
}

/// A trimmed flight condition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trim {
    /// Quaternion state at the trim (position zero; set p_d for the altitude you want).
    pub state: State,
    /// The same in Euler angles (ψ = 0).
    pub euler: EulerState,
    /// Trim inputs.
    pub controls: Controls,
    /// Angle of attack α \[rad\].
    pub alpha: f64,
    /// Largest |u̇|, |v̇|, |ẇ|, |ṗ|, |q̇|, |ṙ| left at the solution (m/s², rad/s²).
    pub residual: f64,
    /// Newton iterations used.
    pub iterations: usize,
}

/// Why a trim failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrimError {
    /// The request is invalid.
    #[error(transparent)]
    Invalid(#[from] ConfigError),
    /// Newton's method stopped without reaching the residual tolerance (the condition may be
    /// beyond the aircraft's envelope, e.g. more thrust than δt = 1 gives).
    #[error("trim did not converge: residual {residual:e} after {iterations} iterations")]
    NotConverged {
        /// Largest remaining derivative.
        residual: f64,
        /// Iterations used.
        iterations: usize,
    },
}

/// Residual tolerance of [`trim`] (m/s², rad/s²).
pub const TRIM_TOLERANCE: f64 = 1e-10;

fn build(req: &TrimRequest, z: &[f64; 6]) -> (EulerState, Controls) {
    let [alpha, phi, de, da, dr, dt] = *z;
    let va = req.airspeed;
    let gamma = req.flight_path_angle;
    let (sa, ca) = alpha.sin_cos();
    let (sf, cf) = phi.sin_cos();
    // sin γ = cos α sin θ − sin α cos φ cos θ for β = 0.
    let (a, b) = (ca, sa * cf);
    let theta = b.atan2(a) + (gamma.sin() / a.hypot(b)).clamp(-1.0, 1.0).asin();
    let (st, ct) = theta.sin_cos();
    let psi_dot = req.turn_rate();
    let x = EulerState {
        u: va * ca,
        v: 0.0,
        w: va * sa,
        phi,
        theta,
        p: -psi_dot * st,
        q: psi_dot * sf * ct,
        r: psi_dot * cf * ct,
        ..EulerState::default()
    };
    let u = Controls {
        elevator: de,
        aileron: da,
        rudder: dr,
        throttle: dt,
    };
    (x, u)
}

fn residual(ac: &Aircraft, req: &TrimRequest, z: &[f64; 6]) -> [f64; 6] {
    let (x, u) = build(req, z);
    let d = ac.euler_derivative(&x, &u, &Wind::CALM);
    [d.u, d.v, d.w, d.p, d.q, d.r]
}

fn norm(r: &[f64; 6]) -> f64 {
    r.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Trims `ac` for `req` (coordinated, β = 0). Does not allocate.
pub fn trim(ac: &Aircraft, req: &TrimRequest) -> Result<Trim, TrimError> {
    req.validate()?;
    let pa = ac.airframe();
    let va = req.airspeed;
    let g = pa.environment.gravity;
    // Initial guess: bank of the coordinated turn, α from the lift balance, δe from C_m = 0.
    let phi0 = (va * req.turn_rate() / g).atan();
    let qbar_s = 0.5 * pa.environment.rho * va * va * pa.geometry.wing_area;
    let cl_needed = pa.mass.mass * g * req.flight_path_angle.cos() / (qbar_s * phi0.cos());
    let alpha0 = ((cl_needed - pa.lift.c_0) / pa.lift.c_alpha).clamp(-0.3, 0.3);
    let de0 = (-(pa.pitch.c_0 + pa.pitch.c_alpha * alpha0) / pa.pitch.c_delta_e).clamp(-0.5, 0.5);
    let mut z = [alpha0, phi0, de0, 0.0, 0.0, 0.5];
    let mut r = residual(ac, req, &z);
    let mut iterations = 0;
    while norm(&r) > TRIM_TOLERANCE && iterations < 100 {
        iterations += 1;
        let mut jac = [[0.0; 6]; 6];
        for j in 0..6 {
            let h = 1e-6;
            let (mut zp, mut zm) = (z, z);
            zp[j] += h;
            zm[j] -= h;
            let (rp, rm) = (residual(ac, req, &zp), residual(ac, req, &zm));
            for i in 0..6 {
                jac[i][j] = (rp[i] - rm[i]) / (2.0 * h);
            }
        }
        let Some(dz) = solve(jac, r.map(|x| -x)) else {
            break;
        };
        let mut lambda = 1.0;
        let mut improved = false;
        for _ in 0..30 {
            let cand: [f64; 6] = std::array::from_fn(|i| z[i] + lambda * dz[i]);
            let rc = residual(ac, req, &cand);
            if norm(&rc).is_finite() && norm(&rc) < norm(&r) {
                z = cand;
                r = rc;
                improved = true;
                break;
            }
            lambda *= 0.5;
        }
        if !improved {
            break;
        }
    }
    let res = norm(&r);
    if res.is_nan() || res > TRIM_TOLERANCE {
        return Err(TrimError::NotConverged {
            residual: res,
            iterations,
        });
    }
    let (euler, controls) = build(req, &z);
    Ok(Trim {
        state: State::from_euler(&euler),
        euler,
        controls,
        alpha: z[0],
        residual: res,
        iterations,
    })
}

/// The published Aerosonde trim of README §3.3 as the goldens use it (README §4.1): state with
/// the quaternion normalised, p_d = −100 m, and the trim inputs.
pub fn aerosonde_published_trim() -> (State, Controls) {
    let mut x = State {
        pd: -100.0,
        u: 24.968743,
        w: 1.249755,
        e0: 0.999687,
        e2: 0.025003,
        ..State::default()
    };
    x.normalize_quaternion();
    (
        x,
        Controls {
            elevator: -0.124778,
            aileron: 0.001836,
            rudder: -0.000303,
            throttle: 0.676752,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// README §3.3 "Derivatives at trim": the published state with θ = θ* as published,
    /// Euler-state form, abs 2e-8.
    #[test]
    fn derivatives_at_published_trim() {
        let ac = Aircraft::default();
        let (_, u) = aerosonde_published_trim();
        let x = EulerState {
            pd: -100.0,
            u: 24.968743,
            w: 1.249755,
            theta: 0.05001119284259128,
            ..EulerState::default()
        };
        let d = ac.euler_derivative(&x, &u, &Wind::CALM).to_array();
        let want = [
            25.0000003,
            0.0,
            -3.72226119e-06,
            -5.12768098e-04,
            1.58782607e-03,
            9.98742522e-03,
            0.0,
            0.0,
            0.0,
            -4.98388573e-05,
            -1.47473075e-06,
            2.51707628e-04,
        ];
        for i in 0..12 {
            assert!(
                (d[i] - want[i]).abs() < 2e-8,
                "x[{i}]: {} vs {}",
                d[i],
                want[i]
            );
        }
    }

    /// Our trim at 25 m/s level lands next to the published one (which is only approximate:
    /// ẇ ≈ 0.01 m/s² there, README §3.3) and is exact to TRIM_TOLERANCE.
    #[test]
    fn level_trim_matches_published_trim() {
        let ac = Aircraft::default();
        let t = trim(&ac, &TrimRequest::default()).unwrap();
        assert!(t.residual <= TRIM_TOLERANCE);
        let (x, u) = aerosonde_published_trim();
        // The published trim leaves ẇ = 0.00999 m/s²; ∂ẇ/∂w ≈ −4.46 /s, so w moves by ~2 mm/s.
        assert!((t.state.u - x.u).abs() < 2e-4, "u {}", t.state.u);
        assert!((t.state.w - x.w).abs() < 5e-3, "w {}", t.state.w);
        assert_eq!(t.state.v, 0.0);
        assert!(
            (t.controls.elevator - u.elevator).abs() < 2e-3,
            "{:?}",
            t.controls
        );
        assert!(
            (t.controls.aileron - u.aileron).abs() < 2e-5,
            "{:?}",
            t.controls
        );
        assert!(
            (t.controls.rudder - u.rudder).abs() < 2e-5,
            "{:?}",
            t.controls
        );
        assert!(
            (t.controls.throttle - u.throttle).abs() < 2e-3,
            "{:?}",
            t.controls
        );
        // With β = 0 the side force of the trim δa, δr (needed against the propeller torque)
        // is balanced by a tiny bank; the published trim sets φ = 0 and leaves v̇ = 1.6e-3.
        let e = t.euler;
        assert!(e.phi < 0.0 && e.phi > -5e-4, "φ {}", e.phi);
        assert!((e.theta - t.alpha).abs() < 1e-7);
        // Independent check: level flight at 25 m/s (the bank turns the ground track by
        // φ·w/V ≈ 8e-6 rad off the heading), and every other derivative vanishes.
        let d = ac.euler_derivative(&e, &t.controls, &Wind::CALM).to_array();
        assert!((d[0].hypot(d[1]) - 25.0).abs() < 1e-9 && d[2].abs() < 1e-9);
        for (i, di) in d.iter().enumerate().skip(3) {
            assert!(di.abs() < 1e-9, "derivative {i} = {di}");
        }
    }

    /// A climbing right turn: the residual vanishes, the climb rate is V sin γ, the heading
    /// rate is V cos γ / R, the bank is close to the coordinated-turn bank atan(V ψ̇/g).
    #[test]
    fn climbing_turn_trim() {
        let ac = Aircraft::default();
        let req = TrimRequest {
            airspeed: 28.0,
            flight_path_angle: 0.05,
            turn_radius: Some(150.0),
        };
        let t = trim(&ac, &req).unwrap();
        let d = ac.euler_derivative(&t.euler, &t.controls, &Wind::CALM);
        for (name, v) in [
            ("u", d.u),
            ("v", d.v),
            ("w", d.w),
            ("p", d.p),
            ("q", d.q),
            ("r", d.r),
        ] {
            assert!(v.abs() < 1e-9, "{name}dot = {v}");
        }
        assert!(
            (-d.pd - 28.0 * 0.05f64.sin()).abs() < 1e-9,
            "climb rate {}",
            -d.pd
        );
        assert!((d.psi - req.turn_rate()).abs() < 1e-12);
        assert!(d.phi.abs() < 1e-12 && d.theta.abs() < 1e-12);
        let coordinated = (28.0 * req.turn_rate() / 9.81).atan();
        assert!(
            t.euler.phi > 0.0 && (t.euler.phi - coordinated).abs() < 0.02,
            "φ {}",
            t.euler.phi
        );
        let left = trim(
            &ac,
            &TrimRequest {
                turn_radius: Some(-150.0),
                ..req
            },
        )
        .unwrap();
        assert!(left.euler.phi < 0.0);
    }

    /// Trims `req` and checks the result is an equilibrium: the residual is within
    /// [`TRIM_TOLERANCE`] and the model's own derivatives at the returned state and inputs
    /// vanish.
    fn assert_trimmed(ac: &Aircraft, req: &TrimRequest) -> Trim {
        let t = trim(ac, req).unwrap_or_else(|e| panic!("{req:?}: {e}"));
        assert!(
            t.residual <= TRIM_TOLERANCE,
            "{req:?}: residual {}",
            t.residual
        );
        let d = ac.euler_derivative(&t.euler, &t.controls, &Wind::CALM);
        for v in [d.u, d.v, d.w, d.p, d.q, d.r] {
            assert!(v.abs() < 1e-9, "{req:?}: derivative {v}");
        }
        t
    }

    /// Requests outside the documented ranges are refused before any iteration, with
    /// `TrimError::Invalid` naming exactly the offending field and quoting the value; the
    /// valid requests next to each of them trim. A climb the propeller cannot sustain at
    /// full throttle (15 m/s at γ = 1.2 rad: the thrust at δt = 1 is below m·g·sin γ alone,
    /// checked here) is not an error — trim leaves the inputs unbounded — but an equilibrium
    /// that says so, δt > 1.
    #[test]
    fn impossible_requests_fail_cleanly() {
        let ac = Aircraft::default();
        let base = TrimRequest::default();
        let refused = |req: TrimRequest, field: &str, value: &str| match trim(&ac, &req) {
            Err(TrimError::Invalid(e)) => {
                assert_eq!(e.field, field, "{req:?}");
                assert!(e.reason.contains(&format!("(got {value})")), "{}", e.reason);
            }
            other => panic!("{req:?}: expected `{field}` refused, got {other:?}"),
        };
        for (v, shown) in [
            (-1.0, "-1"),
            (0.0, "0"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
        ] {
            refused(
                TrimRequest {
                    airspeed: v,
                    ..base
                },
                "airspeed",
                shown,
            );
        }
        for (g, shown) in [(1.5, "1.5"), (-1.5, "-1.5"), (2.0, "2"), (f64::NAN, "NaN")] {
            let req = TrimRequest {
                flight_path_angle: g,
                ..base
            };
            refused(req, "flight_path_angle", shown);
        }
        for (r, shown) in [
            (0.0, "0"),
            (-0.0, "-0"),
            (f64::INFINITY, "inf"),
            (f64::NAN, "NaN"),
        ] {
            let req = TrimRequest {
                turn_radius: Some(r),
                ..base
            };
            refused(req, "turn_radius", shown);
        }
        // The neighbours inside the ranges trim: a slow 12 m/s, a climb at γ = 1.49 just
        // inside |γ| < 1.5, a shallow descent, tight turns either way, and straight flight.
        for req in [
            TrimRequest {
                airspeed: 12.0,
                ..base
            },
            TrimRequest {
                flight_path_angle: 1.49,
                ..base
            },
            TrimRequest {
                flight_path_angle: -0.05,
                ..base
            },
            TrimRequest {
                turn_radius: Some(20.0),
                ..base
            },
            TrimRequest {
                turn_radius: Some(-20.0),
                ..base
            },
            base,
        ] {
            assert_trimmed(&ac, &req);
        }
        // Beyond full throttle: thrust(δt = 1) < m g sin γ, so no δt ≤ 1 can hold the climb.
        let steep = TrimRequest {
            airspeed: 15.0,
            flight_path_angle: 1.2,
            turn_radius: None,
        };
        let pa = ac.airframe();
        let (_, full_thrust, _) = ac.propeller(steep.airspeed, 1.0);
        let weight_along_path =
            pa.mass.mass * pa.environment.gravity * steep.flight_path_angle.sin();
        assert!(full_thrust < weight_along_path, "{full_thrust} N at δt = 1");
        let t = assert_trimmed(&ac, &steep);
        assert!(t.controls.throttle > 1.0, "{:?}", t.controls);
    }
}
