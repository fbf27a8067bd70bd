//! Predefined performance bound b(t) = b∞ + (b₀ − b∞) e^{−λ t} and its derivative (§7.4).

use crate::config::{require_positive, ConfigError};
use serde::{Deserialize, Serialize};

/// Exponentially shrinking performance bound (§7.4). Paper: b(t) = 2 + 40 e^{−0.2 t} m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PerformanceBound {
    /// Initial bound b(0) \[m\]. Default 42.
    pub initial: f64,
    /// Final bound b(∞) \[m\]. Default 2.
    pub terminal: f64,
    /// Decay rate λ \[1/s\]. Default 0.2.
    pub decay: f64,
}

impl Default for PerformanceBound {
    fn default() -> Self {
        Self {
            initial: 42.0,
            terminal: 2.0,
            decay: 0.2,
        }
    }
}

/// Value and time derivative of the bound at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundValue {
    /// b(t) \[m\].
    pub b: f64,
    /// ḃ(t) \[m/s\].
    pub b_dot: f64,
}

impl PerformanceBound {
    /// Evaluates b(t) and ḃ(t) (§7.4).
    pub fn at(&self, t: f64) -> BoundValue {
        let amplitude = self.initial - self.terminal;
        let e = (-self.decay * t).exp();
        BoundValue {
            b: self.terminal + amplitude * e,
            b_dot: -self.decay * amplitude * e,
        }
    }

    /// sup_t |ḃ/b| (the k_b, k_c of §7.6); the guidance gains must exceed twice this.
    pub fn max_relative_rate(&self) -> f64 {
        let amplitude = self.initial - self.terminal;
        // |ḃ/b| = λ A e / (b∞ + A e) is largest at t = 0 when b∞ ≥ 0.
        self.decay * amplitude.abs() / self.initial
    }

    /// Checks 0 < b∞ ≤ b₀ and λ > 0.
    pub fn validate(&self) -> Result<(), ConfigError> {
        require_positive("initial", self.initial)?;
        require_positive("terminal", self.terminal)?;
        require_positive("decay", self.decay)?;
        if self.terminal > self.initial {
            return Err(ConfigError::new(
                "terminal",
                format!(
                    "must not exceed `initial` ({}): the bound shrinks (got {})",
                    self.initial, self.terminal
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_values() {
        let b = PerformanceBound::default();
        assert_eq!(b.at(0.0).b, 42.0);
        assert!((b.at(10.0).b - 7.41).abs() < 5e-3);
        assert!((b.at(18.0).b - 3.09).abs() < 5e-3);
        assert!((b.at(28.0).b - 2.15).abs() < 5e-3);
        assert!((b.at(0.0).b_dot + 8.0).abs() < 1e-12);
        assert!((b.max_relative_rate() - 8.0 / 42.0).abs() < 1e-12);
    }

    #[test]
    fn derivative_matches_finite_difference() {
        let b = PerformanceBound::default();
        for k in 0..100 {
            let t = k as f64 * 0.7;
            let d = 1e-5;
            let fd = (b.at(t + d).b - b.at(t - d).b) / (2.0 * d);
            assert!((fd - b.at(t).b_dot).abs() < 1e-7, "t={t}");
        }
    }

    #[test]
    fn validation_names_field() {
        let bad = PerformanceBound {
            terminal: 50.0,
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "terminal");
        let bad = PerformanceBound {
            decay: f64::NAN,
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "decay");
    }
}
