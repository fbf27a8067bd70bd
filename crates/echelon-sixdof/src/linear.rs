//! Linearisation by finite differences, transfer-function coefficients and linear modes
//! (README §3.3, B&M ch. 5).

use crate::linalg::{eigenvalues, Complex};
use crate::model::Aircraft;
use crate::state::{Controls, EulerState, Wind};
use crate::trim::Trim;
use serde::{Deserialize, Serialize};

/// A finite-difference scheme with its step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Difference {
    /// (f(x + h) − f(x))/h: the published A, B, ∂T_p/∂V_a and ∂T_p/∂δt use h = 0.01 (README §3.3).
    Forward(f64),
    /// (f(x + h) − f(x − h))/(2h): the "exact Jacobian" of README §3.3 uses h = 1e-6.
    Central(f64),
}

impl Difference {
    fn apply<const N: usize>(self, x: f64, f: impl Fn(f64) -> [f64; N]) -> [f64; N] {
        match self {
            Difference::Forward(h) => {
                let (a, b) = (f(x + h), f(x));
                std::array::from_fn(|i| (a[i] - b[i]) / h)
            }
            Difference::Central(h) => {
                let (a, b) = (f(x + h), f(x - h));
                std::array::from_fn(|i| (a[i] - b[i]) / (2.0 * h))
            }
        }
    }
}

/// Indices of the longitudinal states (u, w, q, θ, h) in the Euler state; h = −p_d.
const LON: [usize; 5] = [3, 5, 10, 7, 2];
/// Indices of the lateral states (v, p, r, φ, ψ) in the Euler state.
const LAT: [usize; 5] = [4, 9, 11, 6, 8];

/// Jacobians of the Euler-state model (README §2.2) about an operating point (README §3.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearization {
    /// ∂ẋ/∂x for x = (p_n, p_e, p_d, u, v, w, φ, θ, ψ, p, q, r).
    pub a: [[f64; 12]; 12],
    /// ∂ẋ/∂u, input-major: `b[k]\[i\]` = ∂ẋ_i/∂u_k for u = (δe, δa, δr, δt).
    pub b: [[f64; 12]; 4],
    /// Longitudinal A for states (u, w, q, θ, h), h = −p_d.
    pub a_lon: [[f64; 5]; 5],
    /// Longitudinal B for inputs (δe, δt).
    pub b_lon: [[f64; 2]; 5],
    /// Lateral A for states (v, p, r, φ, ψ).
    pub a_lat: [[f64; 5]; 5],
    /// Lateral B for inputs (δa, δr).
    pub b_lat: [[f64; 2]; 5],
}

/// Linearises the Euler-state model at (`x`, `u`) in calm air by finite differences.
/// `b` is stored input-major: `b[k]\[i\]` = ∂ẋ_i/∂u_k.
pub fn linearize(ac: &Aircraft, x: &EulerState, u: &Controls, diff: Difference) -> Linearization {
    let xa = x.to_array();
    let f = |xs: [f64; 12], us: [f64; 4]| {
        let c = Controls {
            elevator: us[0],
            aileron: us[1],
            rudder: us[2],
            throttle: us[3],
        };
        ac.euler_derivative(&EulerState::from_array(xs), &c, &Wind::CALM)
            .to_array()
    };
    let ua = [u.elevator, u.aileron, u.rudder, u.throttle];
    let mut a = [[0.0; 12]; 12];
    for j in 0..12 {
        let col = diff.apply(xa[j], |v| {
            let mut xs = xa;
            xs[j] = v;
            f(xs, ua)
        });
        for i in 0..12 {
            a[i][j] = col[i];
        }
    }
    let b: [[f64; 12]; 4] = std::array::from_fn(|k| {
        diff.apply(ua[k], |v| {
            let mut us = ua;
            us[k] = v;
            f(xa, us)
        })
    });
    // h = −p_d flips the sign of its row and its column.
    let sgn = |idx: usize| if idx == 2 { -1.0 } else { 1.0 };
    let a_lon = std::array::from_fn(|i| {
        std::array::from_fn(|j| sgn(LON[i]) * sgn(LON[j]) * a[LON[i]][LON[j]])
    });
    let b_lon = std::array::from_fn(|i| [sgn(LON[i]) * b[0][LON[i]], sgn(LON[i]) * b[3][LON[i]]]);
    let a_lat = std::array::from_fn(|i| std::array::from_fn(|j| a[LAT[i]][LAT[j]]));
    let b_lat = std::array::from_fn(|i| [b[1][LAT[i]], b[2][LAT[i]]]);
    Linearization {
        a,
        b,
        a_lon,
        b_lon,
        a_lat,
        b_lat,
    }
}

/// One linear mode: eigenvalue λ, natural frequency ω_n = |λ| and damping ζ = −Re λ/|λ|
/// (ζ = 1 for a stable real pole, −1 for an unstable one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// The eigenvalue (for a pair, the one with Im λ > 0).
    pub eigenvalue: Complex,
    /// ω_n = |λ| \[rad/s\].
    pub natural_frequency: f64,
    /// ζ = −Re λ / |λ|.
    pub damping: f64,
}

impl Mode {
    fn of(eigenvalue: Complex) -> Self {
        let wn = eigenvalue.abs();
        Self {
            eigenvalue,
            natural_frequency: wn,
            damping: if wn > 0.0 { -eigenvalue.re / wn } else { 0.0 },
        }
    }
}

/// Longitudinal modes (README §3.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LongitudinalModes {
    /// The faster oscillatory pair.
    pub short_period: Mode,
    /// The slower oscillatory pair.
    pub phugoid: Mode,
}

/// Lateral-directional modes (README §3.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LateralModes {
    /// The oscillatory pair.
    pub dutch_roll: Mode,
    /// The fastest real pole.
    pub roll_subsidence: Mode,
    /// The real pole between roll and the heading integrator (unstable on the Aerosonde).
    pub spiral: Mode,
}

impl Linearization {
    /// Eigenvalues of `a_lon` (sorted by real part).
    pub fn longitudinal_eigenvalues(&self) -> [Complex; 5] {
        eigenvalues(&self.a_lon)
    }

    /// Eigenvalues of `a_lat` (sorted by real part).
    pub fn lateral_eigenvalues(&self) -> [Complex; 5] {
        eigenvalues(&self.a_lat)
    }

    /// Short period and phugoid; `None` unless `a_lon` has exactly two oscillatory pairs.
    pub fn longitudinal_modes(&self) -> Option<LongitudinalModes> {
        let ev = self.longitudinal_eigenvalues();
        let mut pairs = ev.iter().filter(|z| z.im > 0.0);
        let (a, b) = (*pairs.next()?, *pairs.next()?);
        if pairs.next().is_some() {
            return None;
        }
        let (sp, ph) = if a.abs() > b.abs() { (a, b) } else { (b, a) };
        Some(LongitudinalModes {
            short_period: Mode::of(sp),
            phugoid: Mode::of(ph),
        })
    }

    /// Dutch roll, roll subsidence and spiral; `None` unless `a_lat` has one oscillatory pair
    /// and three real poles (the one nearest zero is the heading integrator and is dropped).
    pub fn lateral_modes(&self) -> Option<LateralModes> {
        let ev = self.lateral_eigenvalues();
        let mut pairs = ev.iter().filter(|z| z.im > 0.0);
        let dr = *pairs.next()?;
        if pairs.next().is_some() {
            return None;
        }
        let mut real = [0.0f64; 3];
        let mut n = 0;
        for z in ev.iter().filter(|z| z.im == 0.0) {
            if n == 3 {
                return None;
            }
            real[n] = z.re;
            n += 1;
        }
        if n != 3 {
            return None;
        }
        real.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
        Some(LateralModes {
            dutch_roll: Mode::of(dr),
            roll_subsidence: Mode::of(Complex::new(real[2], 0.0)),
            spiral: Mode::of(Complex::new(real[1], 0.0)),
        })
    }
}

/// The operating point of the transfer functions (README §3.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatingPoint {
    /// Airspeed V_a* \[m/s\].
    pub airspeed: f64,
    /// Angle of attack α* \[rad\].
    pub alpha: f64,
    /// Pitch θ* \[rad\].
    pub theta: f64,
    /// Elevator δe*.
    pub elevator: f64,
    /// Throttle δt*.
    pub throttle: f64,
}

impl OperatingPoint {
    /// The operating point of a computed trim (calm air: V_a = |(u, v, w)|).
    pub fn from_trim(t: &Trim) -> Self {
        let x = &t.euler;
        Self {
            airspeed: (x.u * x.u + x.v * x.v + x.w * x.w).sqrt(),
            alpha: t.alpha,
            theta: x.theta,
            elevator: t.controls.elevator,
            throttle: t.controls.throttle,
        }
    }

    /// The published trim of README §3.3: V_a*, α*, θ* as published, δe*, δt*.
    pub const AEROSONDE_PUBLISHED: OperatingPoint = OperatingPoint {
        airspeed: 25.000000291201477,
        alpha: 0.05001104395214544,
        theta: 0.05001119284259128,
        elevator: -0.124778,
        throttle: 0.676752,
    };
}

/// Transfer-function coefficients of B&M ch. 5 (README §3.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransferFunctions {
    /// a_φ1 = −½ρV²Sb · C_p_p · b/(2V) \[1/s\].
    pub a_phi1: f64,
    /// a_φ2 = ½ρV²Sb · C_p_δa \[rad/s² per rad\].
    pub a_phi2: f64,
    /// a_θ1 = −(ρV²cS/(2J_y)) · C_m_q · c/(2V) \[1/s\].
    pub a_theta1: f64,
    /// a_θ2 = −(ρV²cS/(2J_y)) · C_m_α \[1/s²\].
    pub a_theta2: f64,
    /// a_θ3 = (ρV²cS/(2J_y)) · C_m_δe \[1/s²\].
    pub a_theta3: f64,
    /// a_V1 = (ρVS/m)(C_D_0 + C_D_α α + C_D_δe δe) − (1/m) ∂T_p/∂V_a \[1/s\].
    pub a_v1: f64,
    /// a_V2 = (1/m) ∂T_p/∂δt \[m/s²\].
    pub a_v2: f64,
    /// a_V3 = g cos(θ − α) \[m/s²\].
    pub a_v3: f64,
}

impl TransferFunctions {
    /// The published Aerosonde values of README §3.3 (used for the gains of §4.3).
    pub const AEROSONDE_PUBLISHED: TransferFunctions = TransferFunctions {
        a_phi1: 22.62885095683996,
        a_phi2: 130.88368124853207,
        a_theta1: 5.294738359662443,
        a_theta2: 99.94742395724161,
        a_theta3: -36.11239040790846,
        a_v1: 0.2817100013494505,
        a_v2: 8.20722086381344,
        a_v3: 9.809999999999892,
    };

    /// Computes the coefficients at `op`; the thrust slopes ∂T_p/∂V_a and ∂T_p/∂δt use `slope`
    /// (the published values use `Difference::Forward(0.01)`).
    pub fn compute(ac: &Aircraft, op: &OperatingPoint, slope: Difference) -> Self {
        let pa = ac.airframe();
        let g = pa.gammas();
        let rho = pa.environment.rho;
        let (s, b, c) = (pa.geometry.wing_area, pa.geometry.span, pa.geometry.chord);
        let va = op.airspeed;
        let m = pa.mass.mass;
        let c_p_p = g[2] * pa.roll.c_p + g[3] * pa.yaw.c_p;
        let c_p_da = g[2] * pa.roll.c_delta_a + g[3] * pa.yaw.c_delta_a;
        let qsb = 0.5 * rho * va * va * s * b;
        let pitch = rho * va * va * c * s / (2.0 * pa.mass.jy);
        let dt_dva = slope.apply(va, |v| [ac.propeller(v, op.throttle).1])[0];
        let dt_ddt = slope.apply(op.throttle, |d| [ac.propeller(va, d).1])[0];
        Self {
            a_phi1: -qsb * c_p_p * b / (2.0 * va),
            a_phi2: qsb * c_p_da,
            a_theta1: -pitch * pa.pitch.c_q * c / (2.0 * va),
            a_theta2: -pitch * pa.pitch.c_alpha,
            a_theta3: pitch * pa.pitch.c_delta_e,
            a_v1: (rho * va * s / m)
                * (pa.drag.c_0 + pa.drag.c_alpha * op.alpha + pa.drag.c_delta_e * op.elevator)
                - dt_dva / m,
            a_v2: dt_ddt / m,
            a_v3: pa.environment.gravity * (op.theta - op.alpha).cos(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trim::aerosonde_published_trim;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    #[test]
    fn published_transfer_functions() {
        let ac = Aircraft::default();
        let op = OperatingPoint::AEROSONDE_PUBLISHED;
        let tf = TransferFunctions::compute(&ac, &op, Difference::Forward(0.01));
        let p = TransferFunctions::AEROSONDE_PUBLISHED;
        for (name, got, want, tol) in [
            ("a_phi1", tf.a_phi1, p.a_phi1, 1e-13),
            ("a_phi2", tf.a_phi2, p.a_phi2, 1e-13),
            ("a_theta1", tf.a_theta1, p.a_theta1, 1e-13),
            ("a_theta2", tf.a_theta2, p.a_theta2, 1e-13),
            ("a_theta3", tf.a_theta3, p.a_theta3, 1e-13),
            ("a_v1", tf.a_v1, p.a_v1, 1e-10),
            ("a_v2", tf.a_v2, p.a_v2, 1e-10),
            ("a_v3", tf.a_v3, p.a_v3, 1e-13),
        ] {
            assert!(
                rel(got, want) <= tol,
                "{name}: {got} vs {want} (rel {:e})",
                rel(got, want)
            );
        }
        // The published thrust slopes themselves (forward differences, step 0.01).
        let dv = (ac.propeller(op.airspeed + 0.01, op.throttle).1
            - ac.propeller(op.airspeed, op.throttle).1)
            / 0.01;
        assert!(rel(dv, -2.3521982958853327) < 1e-10, "{dv}");
        let dd = (ac.propeller(op.airspeed, op.throttle + 0.01).1
            - ac.propeller(op.airspeed, op.throttle).1)
            / 0.01;
        assert!(rel(dd, 90.27942950194785) < 1e-10, "{dd}");
        // Exact slopes (README: −2.3518661 and 89.508595).
        let h = 1e-5;
        let exact_dv = (ac.propeller(op.airspeed + h, op.throttle).1
            - ac.propeller(op.airspeed - h, op.throttle).1)
            / (2.0 * h);
        let exact_dd = (ac.propeller(op.airspeed, op.throttle + h).1
            - ac.propeller(op.airspeed, op.throttle - h).1)
            / (2.0 * h);
        assert!(rel(exact_dv, -2.3518661) < 5e-8, "{exact_dv}");
        assert!(rel(exact_dd, 89.508595) < 5e-8, "{exact_dd}");
        // With them a_V1 and a_V2 are 0.2816798 and 8.137145. (The README prints 0.2816801 and
        // 8.137146, which do not follow from its own slopes beyond the 6th digit.)
        let exact = TransferFunctions::compute(&ac, &op, Difference::Central(h));
        let drag_part = tf.a_v1 + dv / 11.0;
        assert!(rel(exact.a_v1, drag_part - exact_dv / 11.0) < 1e-13);
        assert!(rel(exact.a_v1, 0.2816801) < 2e-6, "{}", exact.a_v1);
        assert!(rel(exact.a_v2, 8.137146) < 2e-7, "{}", exact.a_v2);
    }

    fn published_point() -> (EulerState, Controls) {
        let (_, u) = aerosonde_published_trim();
        (
            EulerState {
                pd: -100.0,
                u: 24.968743,
                w: 1.249755,
                theta: 0.05001119284259128,
                ..EulerState::default()
            },
            u,
        )
    }

    /// README §3.3: eigenvalues of the exact Jacobian (central differences, step 1e-6), rel 1e-4.
    #[test]
    fn exact_jacobian_modes() {
        let ac = Aircraft::default();
        let (x, u) = published_point();
        let lin = linearize(&ac, &x, &u, Difference::Central(1e-6));
        let lon = lin.longitudinal_modes().unwrap();
        let lat = lin.lateral_modes().unwrap();
        let check = |name: &str, got: Complex, re: f64, im: f64| {
            let want = Complex::new(re, im);
            let err = (got - want).abs() / want.abs();
            assert!(err <= 1e-4, "{name}: {got:?} vs {want:?} (rel {err:e})");
        };
        check(
            "short period",
            lon.short_period.eigenvalue,
            -4.877708,
            9.869003,
        );
        check("phugoid", lon.phugoid.eigenvalue, -0.104931, 0.489017);
        check("dutch roll", lat.dutch_roll.eigenvalue, -1.140512, 4.655114);
        check("roll", lat.roll_subsidence.eigenvalue, -22.441615, 0.0);
        check("spiral", lat.spiral.eigenvalue, 0.089360, 0.0);
        assert!((lon.short_period.natural_frequency - 11.00860).abs() < 1e-4 * 11.0);
        assert!((lon.short_period.damping - 0.44308).abs() < 1e-4);
        assert!((lon.phugoid.damping - 0.20980).abs() < 1e-4);
        assert!((lat.dutch_roll.damping - 0.23796).abs() < 1e-4);
        assert!(lat.spiral.damping < 0.0, "the spiral is unstable");
        // The remaining poles (h, ψ) are zero.
        let min_lon = lin
            .longitudinal_eigenvalues()
            .iter()
            .map(|z| z.abs())
            .fold(f64::MAX, f64::min);
        let min_lat = lin
            .lateral_eigenvalues()
            .iter()
            .map(|z| z.abs())
            .fold(f64::MAX, f64::min);
        assert!(min_lon < 1e-8 && min_lat < 1e-8, "{min_lon} {min_lat}");
    }

    /// README §3.3: the published matrices are forward differences with step 0.01; their
    /// eigenvalues and the θ-independent B entries are reproduced.
    #[test]
    fn published_forward_difference_model() {
        let ac = Aircraft::default();
        let (x, u) = published_point();
        let lin = linearize(&ac, &x, &u, Difference::Forward(0.01));
        let lon = lin.longitudinal_modes().unwrap();
        let lat = lin.lateral_modes().unwrap();
        for (name, got, re, im) in [
            (
                "short period",
                lon.short_period.eigenvalue,
                -4.878594,
                9.869560,
            ),
            ("phugoid", lon.phugoid.eigenvalue, -0.104126, 0.488830),
            ("dutch roll", lat.dutch_roll.eigenvalue, -1.140512, 4.655114),
            ("roll", lat.roll_subsidence.eigenvalue, -22.441615, 0.0),
            ("spiral", lat.spiral.eigenvalue, 0.089360, 0.0),
        ] {
            let want = Complex::new(re, im);
            let err = (got - want).abs() / want.abs();
            // The published matrices are reproduced to 3e-5 absolute, not exactly.
            assert!(err <= 1e-3, "{name}: {got:?} vs {want:?} (rel {err:e})");
        }
        let b_lon = [
            [-0.13840016, 8.20722086],
            [-2.58618345, 0.0],
            [-36.11239041, 0.0],
        ];
        let b_lat = [
            [1.48617191, 3.76496884],
            [130.88368125, -1.79637441],
            [5.01173513, -24.88134191],
        ];
        for i in 0..3 {
            for k in 0..2 {
                assert!(
                    (lin.b_lon[i][k] - b_lon[i][k]).abs() < 1e-7,
                    "B_lon[{i}][{k}] {}",
                    lin.b_lon[i][k]
                );
                assert!(
                    (lin.b_lat[i][k] - b_lat[i][k]).abs() < 1e-7,
                    "B_lat[{i}][{k}] {}",
                    lin.b_lat[i][k]
                );
            }
        }
        for i in 3..5 {
            assert!(lin.b_lon[i]
                .iter()
                .chain(&lin.b_lat[i])
                .all(|v| v.abs() < 1e-9));
        }
        // θ-dependent entry: ∂u̇/∂θ = −g cos θ (exact −9.7977 here; published −9.79511927).
        assert!(
            (lin.a_lon[0][3] - -9.79511927).abs() < 3e-5,
            "{}",
            lin.a_lon[0][3]
        );
    }

    /// Finite-difference cross-check: the Jacobian is the first-order term. For a combined
    /// perturbation s·(dx, du) the remainder f(x + s dx) − f(x) − s (A dx + B du) must shrink
    /// like s²; a wrong Jacobian column leaves a remainder that shrinks like s.
    #[test]
    fn jacobian_predicts_small_perturbations() {
        let ac = Aircraft::default();
        let (x, u) = published_point();
        let lin = linearize(&ac, &x, &u, Difference::Central(1e-6));
        let dx = [
            0.0, 0.0, 0.1, 0.2, -0.1, 0.15, 1e-2, -2e-2, 5e-2, 1e-2, -2e-2, 1.5e-2,
        ];
        let du = [1e-2, -1e-2, 2e-2, 5e-2];
        let xa = x.to_array();
        let f0 = ac.euler_derivative(&x, &u, &Wind::CALM).to_array();
        let remainder = |s: f64| {
            let xp = EulerState::from_array(std::array::from_fn(|i| xa[i] + s * dx[i]));
            let up = Controls {
                elevator: u.elevator + s * du[0],
                aileron: u.aileron + s * du[1],
                rudder: u.rudder + s * du[2],
                throttle: u.throttle + s * du[3],
            };
            let f1 = ac.euler_derivative(&xp, &up, &Wind::CALM).to_array();
            (0..12)
                .map(|i| {
                    let pred: f64 = (0..12).map(|j| lin.a[i][j] * dx[j]).sum::<f64>()
                        + (0..4).map(|k| lin.b[k][i] * du[k]).sum::<f64>();
                    (f1[i] - f0[i] - s * pred).abs()
                })
                .fold(0.0f64, f64::max)
        };
        let (r1, r2, r4) = (remainder(0.4), remainder(0.2), remainder(0.1));
        assert!(r1 / r2 > 3.5 && r1 / r2 < 4.5, "ratio {}", r1 / r2);
        assert!(r2 / r4 > 3.5 && r2 / r4 < 4.5, "ratio {}", r2 / r4);
    }
}
