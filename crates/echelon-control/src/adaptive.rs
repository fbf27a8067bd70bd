//! σ-modified scalar adaptive estimator (§8.3, §9.4): d̂̇ = k_gain·e − k_leak·d̂.

use crate::config::{require_positive, ConfigError};
use echelon_lanes::Real;
use serde::{Deserialize, Serialize};

/// Gains of one σ-modified estimator.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimatorGains {
    /// Adaptation gain (k_1,ψ, k_3,r or k_3,u).
    pub gain: f64,
    /// σ-leakage (k_2,ψ, k_4,r or k_4,u).
    pub leak: f64,
}

impl EstimatorGains {
    /// Checks both gains are finite and positive.
    pub fn validate(&self) -> Result<(), ConfigError> {
        require_positive("gain", self.gain)?;
        require_positive("leak", self.leak)
    }
}

/// One scalar estimate d̂ with explicit-Euler updates (one per lane for SIMD lanes).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SigmaModEstimator<T = f64> {
    /// Current estimate d̂ (starts at 0, §15.4).
    pub value: T,
}

impl<T: Real> SigmaModEstimator<T> {
    /// Time derivative k_gain·e − k_leak·d̂ at the current estimate.
    #[inline(always)]
    pub fn rate(&self, gains: &EstimatorGains, error: T) -> T {
        T::splat(gains.gain) * error - T::splat(gains.leak) * self.value
    }

    /// Advances one explicit-Euler step of length `h`.
    #[inline(always)]
    pub fn step(&mut self, gains: &EstimatorGains, error: T, h: f64) {
        self.value = self.value + T::splat(h) * self.rate(gains, error);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converges_to_gain_over_leak_times_error() {
        let g = EstimatorGains {
            gain: 10.0,
            leak: 0.5,
        };
        let mut d = SigmaModEstimator::default();
        for _ in 0..20_000 {
            d.step(&g, 0.3, 0.01);
        }
        assert!((d.value - 10.0 * 0.3 / 0.5).abs() < 1e-9);
    }

    #[test]
    fn leakage_alone_decays_geometrically() {
        let g = EstimatorGains {
            gain: 1.0,
            leak: 0.01,
        };
        let mut d = SigmaModEstimator { value: 2.0 };
        for _ in 0..100 {
            d.step(&g, 0.0, 0.01);
        }
        assert!((d.value - 2.0 * (1.0f64 - 1e-4).powi(100)).abs() < 1e-14);
    }
}
