//! Dryden turbulence: body-frame gusts (u_g, v_g, w_g) as white noise shaped by the Dryden
//! transfer functions (MIL-F-8785C; Beard & McLain, *Small Unmanned Aircraft*, 2012, §4.4):
//!
//! ```text
//! H_u(s) = K_u / (s + a_u),                      a_u = V_a / L_u
//! H_v(s) = K_v (s + a_v/√3) / (s + a_v)²,        a_v = V_a / L_v
//! H_w(s) = K_w (s + a_w/√3) / (s + a_w)²,        a_w = V_a / L_w
//! ```
//!
//! Normalisation: the filters are driven by white noise of unit intensity (E[n(t) n(t')] =
//! δ(t − t')), and K_u = σ_u √(2 a_u), K_v = σ_v √(3 a_v), K_w = σ_w √(3 a_w), so that each gust
//! component has variance σ² (the meaning σ has in MIL-F-8785C). Beard & McLain write the gains
//! as σ √(2V/(πL)) and σ √(3V/(πL)), which is the same filter for noise of intensity π.
//!
//! The caller supplies the noise: one standard normal sample per component and step, held
//! over the step (so this crate needs no random-number generator and stays deterministic).

use echelon_control::config::{require_non_negative, require_positive, ConfigError};
use serde::{Deserialize, Serialize};

/// Turbulence intensities σ and scale lengths L of the three body axes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DrydenParams {
    /// σ_u \[m/s\] (default 1.06: light turbulence at low altitude).
    pub sigma_u: f64,
    /// σ_v \[m/s\] (default 1.06).
    pub sigma_v: f64,
    /// σ_w \[m/s\] (default 0.7).
    pub sigma_w: f64,
    /// L_u \[m\] (default 200).
    pub length_u: f64,
    /// L_v \[m\] (default 200).
    pub length_v: f64,
    /// L_w \[m\] (default 50).
    pub length_w: f64,
}

impl DrydenParams {
    /// Light turbulence at low altitude (50 m), Beard & McLain Table 4.1.
    pub const LIGHT_LOW_ALTITUDE: DrydenParams = DrydenParams {
        sigma_u: 1.06,
        sigma_v: 1.06,
        sigma_w: 0.7,
        length_u: 200.0,
        length_v: 200.0,
        length_w: 50.0,
    };

    /// Moderate turbulence at low altitude (50 m), Beard & McLain Table 4.1.
    pub const MODERATE_LOW_ALTITUDE: DrydenParams = DrydenParams {
        sigma_u: 2.12,
        sigma_v: 2.12,
        sigma_w: 1.4,
        length_u: 200.0,
        length_v: 200.0,
        length_w: 50.0,
    };

    /// Checks every σ is finite and ≥ 0 and every L finite and > 0; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (name, sigma) in [
            ("sigma_u", self.sigma_u),
            ("sigma_v", self.sigma_v),
            ("sigma_w", self.sigma_w),
        ] {
            require_non_negative(name, sigma)?;
        }
        for (name, length) in [
            ("length_u", self.length_u),
            ("length_v", self.length_v),
            ("length_w", self.length_w),
        ] {
            require_positive(name, length)?;
        }
        Ok(())
    }
}

impl Default for DrydenParams {
    fn default() -> Self {
        Self::LIGHT_LOW_ALTITUDE
    }
}

/// Airspeed below which the filters' bandwidths a = V_a/L are evaluated at this floor \[m/s\].
pub const DRYDEN_SPEED_FLOOR: f64 = 1.0;

/// State of the three Dryden filters of one aircraft (zero at rest).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DrydenGust {
    u: f64,
    v: [f64; 2],
    w: [f64; 2],
}

/// One RK4 step of ẋ₁ = x₂, ẋ₂ = −a² x₁ − 2a x₂ + n (noise `n` held).
fn second_order_step(x: [f64; 2], a: f64, n: f64, h: f64) -> [f64; 2] {
    let f = |x: [f64; 2]| [x[1], -a * a * x[0] - 2.0 * a * x[1] + n];
    let add = |x: [f64; 2], k: [f64; 2], s: f64| [x[0] + s * k[0], x[1] + s * k[1]];
    let k1 = f(x);
    let k2 = f(add(x, k1, 0.5 * h));
    let k3 = f(add(x, k2, 0.5 * h));
    let k4 = f(add(x, k3, h));
    [
        x[0] + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
        x[1] + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
    ]
}

impl DrydenGust {
    /// Filters drawn from their stationary distribution at airspeed `va`, from five standard
    /// normal samples: x_u ~ N(0, 1/(2a_u)); each second-order filter x₁ ~ N(0, 1/(4a³)),
    /// x₂ ~ N(0, 1/(4a)) (the solution of the Lyapunov equation of ẋ₁ = x₂,
    /// ẋ₂ = −a²x₁ − 2a x₂ + n), so the gust has variance σ² from the first step on.
    pub fn stationary(p: &DrydenParams, va: f64, noise: [f64; 5]) -> Self {
        let speed = va.max(DRYDEN_SPEED_FLOOR);
        let pair =
            |a: f64, n1: f64, n2: f64| [n1 / (4.0 * a * a * a).sqrt(), n2 / (4.0 * a).sqrt()];
        Self {
            u: noise[0] / (2.0 * speed / p.length_u).sqrt(),
            v: pair(speed / p.length_v, noise[1], noise[2]),
            w: pair(speed / p.length_w, noise[3], noise[4]),
        }
    }

    /// The gust (u_g, v_g, w_g) \[m/s\] in body axes at airspeed `va`.
    pub fn gust(&self, p: &DrydenParams, va: f64) -> [f64; 3] {
        let speed = va.max(DRYDEN_SPEED_FLOOR);
        let (a_v, a_w) = (speed / p.length_v, speed / p.length_w);
        let b = 1.0 / 3f64.sqrt();
        [
            p.sigma_u * (2.0 * speed / p.length_u).sqrt() * self.u,
            p.sigma_v * (3.0 * a_v).sqrt() * (b * a_v * self.v[0] + self.v[1]),
            p.sigma_w * (3.0 * a_w).sqrt() * (b * a_w * self.w[0] + self.w[1]),
        ]
    }

    /// Advances the filters by `h` at airspeed `va`, driven by `noise` (three standard normal
    /// samples, one per axis, held over the step as unit-intensity white noise n/√h); returns
    /// the gust at the end of the step. Does not allocate.
    pub fn step(&mut self, p: &DrydenParams, va: f64, noise: [f64; 3], h: f64) -> [f64; 3] {
        let speed = va.max(DRYDEN_SPEED_FLOOR);
        let scale = 1.0 / h.sqrt();
        // First order: the exact solution with the noise held.
        let a_u = speed / p.length_u;
        let decay = (-a_u * h).exp();
        self.u = decay * self.u + (1.0 - decay) / a_u * noise[0] * scale;
        self.v = second_order_step(self.v, speed / p.length_v, noise[1] * scale, h);
        self.w = second_order_step(self.w, speed / p.length_w, noise[2] * scale, h);
        self.gust(p, va)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Standard normal samples from a fixed SplitMix64 stream (Box–Muller), so the statistics
    /// below are the same on every run.
    struct Normal(u64);

    impl Normal {
        fn unit(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
        }
        fn next(&mut self) -> f64 {
            let u1 = 1.0 - self.unit();
            let u2 = self.unit();
            (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
        }
    }

    /// 20 000 s at 25 m/s (about 2 500 correlation times of the u filter): every component's
    /// variance is σ² to within 10 %, and the u gust's autocorrelation at lag L_u/V_a is e⁻¹
    /// (a first-order Gauss–Markov process) to within 0.05.
    #[test]
    fn gust_variances_are_sigma_squared_and_u_decorrelates_over_l_over_v() {
        let p = DrydenParams::MODERATE_LOW_ALTITUDE;
        let (va, h) = (25.0, 0.01);
        let n = 2_000_000;
        let mut g = DrydenGust::default();
        let mut rng = Normal(42);
        let lag = (p.length_u / va / h).round() as usize;
        let mut history = vec![0.0; lag];
        let (mut sum, mut sq) = ([0.0f64; 3], [0.0f64; 3]);
        let (mut cross, mut count) = (0.0, 0usize);
        for k in 0..n {
            let s = g.step(&p, va, [rng.next(), rng.next(), rng.next()], h);
            for i in 0..3 {
                sum[i] += s[i];
                sq[i] += s[i] * s[i];
            }
            if k >= lag {
                cross += s[0] * history[k % lag];
                count += 1;
            }
            history[k % lag] = s[0];
        }
        let sigma = [p.sigma_u, p.sigma_v, p.sigma_w];
        let mut var = [0.0; 3];
        for i in 0..3 {
            let mean = sum[i] / n as f64;
            var[i] = sq[i] / n as f64 - mean * mean;
            let ratio = var[i] / (sigma[i] * sigma[i]);
            assert!(
                (ratio - 1.0).abs() < 0.1,
                "axis {i}: variance / σ² = {ratio}"
            );
        }
        let rho = cross / count as f64 / var[0];
        assert!((rho - (-1f64).exp()).abs() < 0.05, "ρ(L/V) = {rho}");
    }

    /// Over 40 000 independent starts the first gust already has variance σ² on every axis
    /// (to 5 %): the filters start stationary, not at rest.
    #[test]
    fn a_stationary_start_has_the_gust_variance_from_the_first_step() {
        let p = DrydenParams::LIGHT_LOW_ALTITUDE;
        let mut rng = Normal(7);
        let n = 40_000;
        let mut sq = [0.0f64; 3];
        for _ in 0..n {
            let noise = [rng.next(), rng.next(), rng.next(), rng.next(), rng.next()];
            let g = DrydenGust::stationary(&p, 25.0, noise).gust(&p, 25.0);
            for i in 0..3 {
                sq[i] += g[i] * g[i];
            }
        }
        for (i, sigma) in [p.sigma_u, p.sigma_v, p.sigma_w].into_iter().enumerate() {
            let ratio = sq[i] / n as f64 / (sigma * sigma);
            assert!((ratio - 1.0).abs() < 0.05, "axis {i}: {ratio}");
        }
        assert_eq!(DrydenGust::default().gust(&p, 25.0), [0.0; 3]);
    }

    #[test]
    fn zero_intensity_gives_no_gust_and_bad_values_are_named() {
        let p = DrydenParams {
            sigma_u: 0.0,
            sigma_v: 0.0,
            sigma_w: 0.0,
            ..DrydenParams::default()
        };
        let mut g = DrydenGust::default();
        assert_eq!(g.step(&p, 25.0, [1.0, -2.0, 0.5], 0.01), [0.0; 3]);
        let bad = DrydenParams {
            length_w: 0.0,
            ..DrydenParams::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "length_w");
        let bad = DrydenParams {
            sigma_v: f64::NAN,
            ..DrydenParams::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "sigma_v");
    }
}
