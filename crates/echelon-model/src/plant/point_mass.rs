//! Formation-level point-mass plant (spec §4.1) and its fixed-step RK4 integrator (§15.1).
//!
//! Each UAV is a planar unicycle with first-order speed and yaw-rate dynamics:
//!
//! ```text
//! ẋ = u cos ψ,  ẏ = u sin ψ,  ψ̇ = r + d_ψ,  u̇ = T + d_u,  ṙ = τ + d_r
//! ```
//!
//! `T` and `τ` are the *applied* normalised inputs (after the fault model of §12.1),
//! held constant over a step (zero-order hold, A27). The disturbances `d_*` are the
//! external terms of §12.3, evaluated at the RK4 sub-step times (§12.4).

use super::{ChannelDisturbance, Plant, PlantFleet, PlantInput, PlantModel, PointMassState};
use crate::ConfigError;
use echelon_lanes::Real;
use serde::{Deserialize, Serialize};

/// Time derivative of the §4.1 model, packed in a [`PointMassState`]:
/// ẋ = u cos ψ, ẏ = u sin ψ, ψ̇ = r + d.psi, u̇ = T + d.u, ṙ = τ + d.r.
pub fn derivative(
    s: &PointMassState,
    input: &PlantInput,
    d: &ChannelDisturbance,
) -> PointMassState {
    derivative_with(s, s.psi.sin_cos(), input, d)
}

/// [`derivative`] with `(sin ψ, cos ψ)` of `s` given, for any number type.
#[inline(always)]
fn derivative_with<T: Real>(
    s: &PointMassState<T>,
    (sin_psi, cos_psi): (T, T),
    input: &PlantInput<T>,
    d: &ChannelDisturbance<T>,
) -> PointMassState<T> {
    PointMassState {
        x: s.u * cos_psi,
        y: s.u * sin_psi,
        psi: s.r + d.psi,
        u: input.thrust + d.u,
        r: input.torque + d.r,
    }
}

/// One classic RK4 step of length `h` \[s\] (§15.1) with `input` held (zero-order hold).
///
/// `d` holds the disturbances at t, t + h/2 and t + h (§12.4): stage k1 uses `d\[0\]`,
/// k2 and k3 use `d\[1\]`, k4 uses `d\[2\]`. Does not allocate. `h` is not checked here;
/// the scenario validates it.
pub fn rk4_step(
    s: &PointMassState,
    input: &PlantInput,
    d: &[ChannelDisturbance; 3],
    h: f64,
) -> PointMassState {
    rk4_step_with(s, s.psi.sin_cos(), input, d, h)
}

/// [`rk4_step`] with `(sin ψ, cos ψ)` of `s` given (computed once per step and shared with the
/// guidance of the followers tracking this agent); bit-identical to [`rk4_step`] when
/// `sin_cos_psi` is `s.psi.sin_cos()`. Written once over the number type: `f64` (libm's
/// sin and cos, the exact arithmetic) or SIMD lanes of several agents (the fast functions), each
/// lane getting the operations of the one-agent step.
#[inline(always)]
pub fn rk4_step_with<T: Real>(
    s: &PointMassState<T>,
    sin_cos_psi: (T, T),
    input: &PlantInput<T>,
    d: &[ChannelDisturbance<T>; 3],
    h: f64,
) -> PointMassState<T> {
    let half = 0.5 * h;
    let stage = |s: &PointMassState<T>, d| derivative_with(s, s.psi.sin_cos(), input, d);
    let k1 = derivative_with(s, sin_cos_psi, input, &d[0]);
    let k2 = stage(&s.add_scaled(&k1, half), &d[1]);
    let k3 = stage(&s.add_scaled(&k2, half), &d[1]);
    let k4 = stage(&s.add_scaled(&k3, h), &d[2]);
    let (w, two) = (T::splat(h / 6.0), T::splat(2.0));
    PointMassState {
        x: s.x + w * (k1.x + two * k2.x + two * k3.x + k4.x),
        y: s.y + w * (k1.y + two * k2.y + two * k3.y + k4.y),
        psi: s.psi + w * (k1.psi + two * k2.psi + two * k3.psi + k4.psi),
        u: s.u + w * (k1.u + two * k2.u + two * k3.u + k4.u),
        r: s.r + w * (k1.r + two * k2.r + two * k3.r + k4.r),
    }
}

/// The §4.1 point mass as an agent's plant: no state of its own beyond the planar state the
/// engine holds, integrated by [`rk4_step_with`]; the controller measures that state.
#[derive(Debug, Clone, Copy, Default)]
pub struct PointMass;

impl Plant for PointMass {
    #[inline]
    fn measure(&self, planar: &PointMassState) -> PointMassState {
        *planar
    }

    #[inline]
    fn step(
        &mut self,
        planar: &PointMassState,
        sin_cos_psi: (f64, f64),
        applied: &PlantInput,
        disturbance: &[ChannelDisturbance; 3],
        h: f64,
    ) -> PointMassState {
        rk4_step_with(planar, sin_cos_psi, applied, disturbance, h)
    }

    fn is_point_mass(&self) -> bool {
        true
    }
}

/// Options of the point-mass plant: none (`\[plant\] type = "point_mass"` takes no other key).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointMassParams {}

/// The point-mass plant kind (`\[plant\] type = "point_mass"`, the default).
#[derive(Debug, Clone, Copy, Default)]
pub struct PointMassModel;

impl PlantFleet for PointMassModel {
    fn agent(
        &self,
        initial: &PointMassState,
        _id: usize,
    ) -> Result<(Box<dyn Plant>, PointMassState), ConfigError> {
        Ok((Box::new(PointMass), *initial))
    }
}

impl PlantModel for PointMassModel {
    const NAME: &'static str = "point_mass";
    type Params = PointMassParams;

    fn description(_: &PointMassParams) -> String {
        "the planar point mass of §4.1 (the paper's model)".into()
    }

    fn validate(_: &PointMassParams, _h: f64) -> Result<(), ConfigError> {
        Ok(())
    }

    fn fleet(_: &PointMassParams, _h: f64) -> Result<Box<dyn PlantFleet>, ConfigError> {
        Ok(Box::new(PointMassModel))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ZERO_D: [ChannelDisturbance; 3] = [ChannelDisturbance {
        u: 0.0,
        r: 0.0,
        psi: 0.0,
    }; 3];

    fn integrate(
        s0: PointMassState,
        input: PlantInput,
        h: f64,
        steps: usize,
        dist: impl Fn(f64) -> ChannelDisturbance,
    ) -> PointMassState {
        let mut s = s0;
        for k in 0..steps {
            let t = k as f64 * h;
            let d = [dist(t), dist(t + 0.5 * h), dist(t + h)];
            s = rk4_step(&s, &input, &d, h);
        }
        s
    }

    #[test]
    fn derivative_matches_model() {
        let s = PointMassState {
            x: 1.0,
            y: 2.0,
            psi: 0.3,
            u: 4.0,
            r: -0.2,
        };
        let input = PlantInput {
            thrust: 0.7,
            torque: -0.05,
        };
        let d = ChannelDisturbance {
            u: 0.1,
            r: 0.02,
            psi: 0.003,
        };
        let ds = derivative(&s, &input, &d);
        assert_eq!(ds.x, 4.0 * 0.3_f64.cos());
        assert_eq!(ds.y, 4.0 * 0.3_f64.sin());
        assert_eq!(ds.psi, -0.2 + 0.003);
        assert_eq!(ds.u, 0.7 + 0.1);
        assert_eq!(ds.r, -0.05 + 0.02);
    }

    #[test]
    fn straight_line_constant_speed_is_exact() {
        let s0 = PointMassState {
            x: 3.0,
            y: -4.0,
            psi: 0.7,
            u: 12.0,
            r: 0.0,
        };
        let (h, n) = (0.01, 1000);
        let s = integrate(s0, PlantInput::default(), h, n, |_| ZERO_D[0]);
        let t = h * n as f64;
        assert!((s.x - (3.0 + 12.0 * t * 0.7_f64.cos())).abs() < 1e-10);
        assert!((s.y - (-4.0 + 12.0 * t * 0.7_f64.sin())).abs() < 1e-10);
        assert_eq!(s.psi, 0.7);
        assert_eq!(s.u, 12.0);
        assert_eq!(s.r, 0.0);
    }

    #[test]
    fn constant_turn_stays_on_circle() {
        let (u, r, psi0, x0, y0) = (5.0, 0.5, 0.4, 1.0, 2.0);
        let s0 = PointMassState {
            x: x0,
            y: y0,
            psi: psi0,
            u,
            r,
        };
        let (h, n) = (0.01, 1000);
        let s = integrate(s0, PlantInput::default(), h, n, |_| ZERO_D[0]);
        let t = h * n as f64;
        let radius = u / r;
        let (xc, yc) = (x0 - radius * psi0.sin(), y0 + radius * psi0.cos());
        let psi = psi0 + r * t;
        let x_exact = xc + radius * psi.sin();
        let y_exact = yc - radius * psi.cos();
        assert!((s.x - x_exact).abs() < 1e-9, "x error {}", s.x - x_exact);
        assert!((s.y - y_exact).abs() < 1e-9, "y error {}", s.y - y_exact);
        assert!((s.psi - psi).abs() < 1e-12);
        let dist = ((s.x - xc).powi(2) + (s.y - yc).powi(2)).sqrt();
        assert!((dist - radius).abs() < 1e-9);
    }

    #[test]
    fn constant_thrust_gives_linear_speed_and_quadratic_distance() {
        let s0 = PointMassState {
            x: 0.0,
            y: 0.0,
            psi: 0.25,
            u: 2.0,
            r: 0.0,
        };
        let input = PlantInput {
            thrust: 0.5,
            torque: 0.0,
        };
        let (h, n) = (0.01, 1000);
        let s = integrate(s0, input, h, n, |_| ZERO_D[0]);
        let t = h * n as f64;
        assert!((s.u - (2.0 + 0.5 * t)).abs() < 1e-11);
        // RK4 is exact for polynomials of degree ≤ 4, so the travelled distance is exact too.
        let dist = 2.0 * t + 0.25 * t * t;
        assert!((s.x - dist * 0.25_f64.cos()).abs() < 1e-9);
        assert!((s.y - dist * 0.25_f64.sin()).abs() < 1e-9);
    }

    #[test]
    fn sub_step_disturbance_samples_are_used() {
        // Disturbance d.u(t) = t on a single step from rest: u(h) = ∫₀ʰ t dt = h²/2 exactly
        // only if k2/k3 see t + h/2 and k4 sees t + h.
        let h = 0.1;
        let d = [
            ChannelDisturbance {
                u: 0.0,
                ..Default::default()
            },
            ChannelDisturbance {
                u: 0.5 * h,
                ..Default::default()
            },
            ChannelDisturbance {
                u: h,
                ..Default::default()
            },
        ];
        let s = rk4_step(&PointMassState::default(), &PlantInput::default(), &d, h);
        assert!((s.u - 0.5 * h * h).abs() < 1e-15);
        // x = ∫ u = h³/6, also exact for RK4.
        assert!((s.x - h * h * h / 6.0).abs() < 1e-15);
    }

    #[test]
    fn rk4_is_fourth_order_with_sinusoidal_disturbance() {
        let s0 = PointMassState {
            x: 0.0,
            y: 0.0,
            psi: 0.3,
            u: 10.0,
            r: 0.3,
        };
        let input = PlantInput {
            thrust: 0.5,
            torque: -0.05,
        };
        let dist = |t: f64| ChannelDisturbance {
            u: 0.5 * (1.3 * t).sin(),
            r: 0.2 * (0.7 * t).cos(),
            psi: 0.1 * (0.9 * t).sin(),
        };
        let t_end = 10.0;
        let run = |h: f64| integrate(s0, input, h, (t_end / h).round() as usize, dist);
        let reference = run(0.001);
        let err =
            |s: PointMassState| ((s.x - reference.x).powi(2) + (s.y - reference.y).powi(2)).sqrt();
        let e1 = err(run(0.2));
        let e2 = err(run(0.1));
        let ratio = e1 / e2;
        assert!(e2 > 1e-9, "error too small to measure the order: {e2}");
        assert!((13.0..19.0).contains(&ratio), "error ratio {ratio}");
    }

    #[test]
    fn finiteness_reports_first_bad_component() {
        let mut s = PointMassState {
            x: 1.0,
            y: 2.0,
            psi: 3.0,
            u: 4.0,
            r: 5.0,
        };
        assert!(s.is_finite());
        assert_eq!(s.first_non_finite(), None);
        s.r = f64::NAN;
        assert!(!s.is_finite());
        assert_eq!(s.first_non_finite(), Some("r"));
        s.psi = f64::INFINITY;
        assert_eq!(s.first_non_finite(), Some("psi"));
        s.x = f64::NEG_INFINITY;
        assert_eq!(s.first_non_finite(), Some("x"));
    }

    #[test]
    fn state_serde_rejects_unknown_fields() {
        let ok: PointMassState =
            serde_json::from_str(r#"{"x":1,"y":2,"psi":0.5,"u":1,"r":0}"#).unwrap();
        assert_eq!(ok.psi, 0.5);
        assert!(serde_json::from_str::<PointMassState>(
            r#"{"x":1,"y":2,"psi":0,"u":1,"r":0,"z":3}"#
        )
        .is_err());
    }

    /// RK4 steps of eight states side by side, with the new heading's sin and cos, as bits.
    struct EightSteps<'a>(&'a [[f64; 8]; 8]);

    impl echelon_lanes::LaneKernel for EightSteps<'_> {
        type Output = [[u64; 8]; 7];
        fn compute<L: Real<Array = [f64; 8]>>(self) -> [[u64; 8]; 7] {
            let v = |i: usize| L::from_lanes(self.0[i]);
            let mut s = PointMassState {
                x: v(0),
                y: v(1),
                psi: v(2),
                u: v(3),
                r: v(4),
            };
            let input = PlantInput {
                thrust: v(5),
                torque: v(6),
            };
            let d = |k: f64| ChannelDisturbance {
                u: v(7) * L::splat(k),
                r: L::splat(0.01 * k),
                psi: L::splat(-0.02),
            };
            let disturbance = [d(1.0), d(0.5), d(-1.0)];
            for _ in 0..50 {
                s = rk4_step_with(&s, s.psi.sin_cos(), &input, &disturbance, 0.01);
            }
            let (sin, cos) = s.psi.sin_cos();
            [s.x, s.y, s.psi, s.u, s.r, sin, cos].map(|l| l.to_lanes().map(f64::to_bits))
        }
    }

    /// The point mass integrated eight agents at a time gives the same bits on every
    /// instruction set this processor has (what the fast arithmetic's lane plants rely on).
    #[test]
    fn lane_steps_give_the_same_bits_on_every_instruction_set() {
        let inputs: [[f64; 8]; 8] = core::array::from_fn(|i| {
            core::array::from_fn(|l| ((i * 8 + l) as f64 * 0.731).sin() * (1.0 + i as f64))
        });
        let baseline = echelon_lanes::Isa::Baseline.run_lanes(EightSteps(&inputs));
        assert!(baseline
            .iter()
            .flatten()
            .all(|&b| f64::from_bits(b).is_finite()));
        for isa in echelon_lanes::Isa::available() {
            assert_eq!(isa.run_lanes(EightSteps(&inputs)), baseline, "{isa:?}");
        }
    }
}
