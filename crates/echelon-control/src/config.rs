//! Parameter validation errors shared by every block and scenario section.

use thiserror::Error;

/// A scenario value that is not allowed: names the field (dotted path) and what is allowed.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("invalid scenario field `{field}`: {reason}")]
pub struct ConfigError {
    /// Dotted path of the offending field, e.g. `guidance.k_y` or `followers\[2\].offset`.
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

/// The value called `name` in `known` (name, value pairs, as in scenario files); an unknown
/// name is an error at `field` listing the known ones (`what`: the kind, e.g. `pattern`).
pub fn named<T: Copy>(
    known: &[(&str, T)],
    name: &str,
    field: &str,
    what: &str,
) -> Result<T, ConfigError> {
    known
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let names: Vec<&str> = known.iter().map(|(n, _)| *n).collect();
            ConfigError::new(
                field,
                format!("unknown {what} `{name}`; known: {}", names.join(", ")),
            )
        })
}

/// Checks that `value` is finite and strictly positive.
pub fn require_positive(field: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            format!("must be a finite number > 0 (got {})", show(value)),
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
            format!("must be a finite number >= 0 (got {})", show(value)),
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
            format!("must be a finite number (got {})", show(value)),
        ))
    }
}

/// A number for an error message: shortest round-trip form, in exponent notation when it
/// would otherwise run to many digits (1e308 rather than 309 of them).
pub fn show(value: f64) -> String {
    let a = value.abs();
    if a.is_finite() && a != 0.0 && !(1e-5..1e16).contains(&a) {
        format!("{value:e}")
    } else {
        format!("{value}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_messages_stay_short_and_exact() {
        assert_eq!(show(0.01), "0.01");
        assert_eq!(show(-40.0), "-40");
        assert_eq!(show(1e308), "1e308");
        assert_eq!(show(-1.5e-320), "-1.5e-320");
        assert_eq!(show(f64::NAN), "NaN");
        assert_eq!(show(f64::NEG_INFINITY), "-inf");
        assert_eq!(show(0.0), "0");
        let e = require_positive("h", -1e300).unwrap_err();
        assert_eq!(e.reason, "must be a finite number > 0 (got -1e300)");
    }

    /// A known name gives its value, whichever its place; an unknown one (a near miss, a
    /// different case, the empty name) names the field and lists every known name in order.
    #[test]
    fn names_are_looked_up_exactly_and_unknown_ones_list_the_known() {
        let known = [("star", 1), ("chain", 2), ("tree", 3)];
        for (name, value) in known {
            assert_eq!(named(&known, name, "f", "graph"), Ok(value));
        }
        for name in ["Star", "stars", "", " tree"] {
            let e = named(&known, name, "formation.graph", "graph").unwrap_err();
            assert_eq!(e.field, "formation.graph");
            assert_eq!(
                e.reason,
                format!("unknown graph `{name}`; known: star, chain, tree")
            );
        }
    }
}
