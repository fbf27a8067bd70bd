//! Second-order command filter (§8.2): Ẋ₁ = X₂, Ẋ₂ = −2ζω_n X₂ − ω_n²(X₁ − v), with X₂ the
//! estimate of v̇. Used for ψ_d (X), r_d (Y) and u_d (Z).

use crate::config::{require_positive, ConfigError};
use echelon_lanes::Real;
use serde::{Deserialize, Serialize};

/// Damping and natural frequency of a command filter (A11).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FilterParams {
    /// Damping ratio ζ \[-\]. Default 0.8.
    pub zeta: f64,
    /// Natural frequency ω_n \[rad/s\]. Default 20.
    pub omega_n: f64,
}

impl Default for FilterParams {
    fn default() -> Self {
        Self {
            zeta: 0.8,
            omega_n: 20.0,
        }
    }
}

impl FilterParams {
    /// Checks ζ, ω_n > 0 and that explicit Euler at step `h` is stable (|1 + hλ| < 1).
    pub fn validate(&self, h: f64) -> Result<(), ConfigError> {
        require_positive("zeta", self.zeta)?;
        require_positive("omega_n", self.omega_n)?;
        let radius = self.euler_spectral_radius(h);
        if radius >= 1.0 {
            return Err(ConfigError::new(
                "omega_n",
                format!(
                    "explicit Euler at h = {h} s is unstable for ζ = {}, ω_n = {} (|1 + hλ| = {radius:.3}); lower ω_n or h",
                    self.zeta, self.omega_n
                ),
            ));
        }
        Ok(())
    }

    /// Spectral radius of the explicit-Euler update matrix at step `h`.
    pub fn euler_spectral_radius(&self, h: f64) -> f64 {
        // Update matrix [[1, h], [−hω², 1 − 2ζωh]]: eigenvalues from trace and determinant.
        let w = self.omega_n;
        let trace = 2.0 - 2.0 * self.zeta * w * h;
        let det = 1.0 - 2.0 * self.zeta * w * h + h * h * w * w;
        let disc = trace * trace - 4.0 * det;
        if disc < 0.0 {
            det.sqrt()
        } else {
            let s = disc.sqrt();
            ((trace + s) / 2.0).abs().max(((trace - s) / 2.0).abs())
        }
    }
}

/// State (X₁, X₂) of one command filter (of one agent for `f64`, of one per lane for SIMD
/// lanes).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CommandFilter<T = f64> {
    /// Filtered command X₁.
    pub value: T,
    /// Filtered derivative X₂ (the estimate of v̇).
    pub rate: T,
}

impl<T: Real> CommandFilter<T> {
    /// A filter at rest on `v`: X₁ = v, X₂ = 0 (A11).
    pub fn at_rest(v: T) -> Self {
        Self {
            value: v,
            rate: T::splat(0.0),
        }
    }

    /// Advances one explicit-Euler step of length `h` with input `v` held (§15.1).
    #[inline(always)]
    pub fn step(&mut self, params: &FilterParams, v: T, h: f64) {
        let w = params.omega_n;
        let accel =
            T::splat(-2.0 * params.zeta * w) * self.rate - T::splat(w * w) * (self.value - v);
        self.value = self.value + T::splat(h) * self.rate;
        self.rate = self.rate + T::splat(h) * accel;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tracks_a_ramp_with_vanishing_derivative_error() {
        let p = FilterParams::default();
        let h = 0.01;
        let slope = 0.7;
        let mut f = CommandFilter::at_rest(0.0);
        for k in 0..2000 {
            f.step(&p, slope * k as f64 * h, h);
        }
        assert!((f.rate - slope).abs() < 1e-9, "rate {}", f.rate);
        // Lag of a type-1 loop on a ramp: 2ζ/ω_n · slope.
        let t = 2000.0 * h;
        let lag = slope * t - f.value;
        assert!(
            (lag - 2.0 * p.zeta / p.omega_n * slope).abs() < 0.01 * slope,
            "lag {lag}"
        );
    }

    #[test]
    fn step_response_settles_to_input() {
        let p = FilterParams::default();
        let mut f = CommandFilter::at_rest(0.0);
        for _ in 0..500 {
            f.step(&p, 2.0, 0.01);
        }
        assert!((f.value - 2.0).abs() < 1e-9 && f.rate.abs() < 1e-8);
    }

    #[test]
    fn spectral_radius_matches_spec_and_validation() {
        let p = FilterParams::default();
        // §18 A11: |1 + hλ| = 0.85 at h = 0.01.
        assert!((p.euler_spectral_radius(0.01) - 0.8485).abs() < 1e-3);
        assert!(p.validate(0.01).is_ok());
        let fast = FilterParams {
            zeta: 0.8,
            omega_n: 200.0,
        };
        assert_eq!(fast.validate(0.01).unwrap_err().field, "omega_n");
    }
}
