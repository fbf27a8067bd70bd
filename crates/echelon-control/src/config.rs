//! Parameter validation errors shared by every block and scenario section.

use thiserror::Error;

/// A scenario value that is not allowed: names the field (dotted path) and what is allowed.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("invalid scenario field `{field}`: {reason}")]
pub struct ConfigError {
    /// Dotted path of the offending field, e.g. `guidance.k_y` or `followers[2].offset`.
    pub field: String,
    /// What is wrong and what is allowed.
    pub reason: String,
}

impl ConfigError {
    /// Builds an error for `field` with the given reason.
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// Prefixes the field path with `parent` (`k_y` inside `guidance` becomes `guidance.k_y`).
    pub fn within(mut self, parent: &str) -> Self {
        self.field = if self.field.starts_with('[') {
            format!("{parent}{}", self.field)
        } else {
            format!("{parent}.{}", self.field)
        };
        self
    }
}

/// Checks that `value` is finite and strictly positive.
pub fn require_positive(field: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            format!("must be a finite number > 0 (got {value})"),
        ))
    }
}

/// Checks that `value` is finite and not negative.
pub fn require_non_negative(field: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            format!("must be a finite number >= 0 (got {value})"),
        ))
    }
}

/// Checks that `value` is finite.
pub fn require_finite(field: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            format!("must be a finite number (got {value})"),
        ))
    }
}
