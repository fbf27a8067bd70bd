//! The random draws of a run: each `[[draws]]` variable, expanded over `[*]`, drawn from its
//! own stream keyed by (campaign seed, run index, key), so a run's draws depend on neither the
//! campaign's size nor the order or threads its runs are done in.

use crate::spec::{Distribution, DrawSpec};
use echelon_model::random::SplitMix64;
use echelon_scenario::settings::KeyPath;
use echelon_scenario::ConfigError;

/// One variable of a run: a concrete key (no `[*]`) and how to draw it.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// The key, `[*]` replaced by an index.
    pub key: String,
    /// Its path.
    pub path: KeyPath,
    /// The distribution and its parameters.
    pub spec: DrawSpec,
    /// The base scenario's value, added to the draw when `relative`.
    pub base: f64,
    /// Whether the base scenario's value is an integer (the draw is then rounded).
    pub integer: bool,
    /// The key's hash, the third part of its stream's key.
    pub stream: u64,
}

/// The campaign's variables: each draw expanded over `[*]` (one variable per element of the
/// base scenario's array) and checked against the base scenario (`table`, its TOML form).
/// An error names `draws[i].key`.
pub fn variables(draws: &[DrawSpec], table: &toml::Table) -> Result<Vec<Variable>, ConfigError> {
    let mut out = Vec::new();
    for (i, d) in draws.iter().enumerate() {
        let field = format!("draws[{i}].key");
        let keys = expand(&d.key, table).map_err(|e| ConfigError::new(&field, e))?;
        for key in keys {
            let path = KeyPath::parse(&key).map_err(|e| ConfigError::new(&field, e))?;
            let (base, integer) = match path.get(table) {
                Some(toml::Value::Float(x)) => (*x, false),
                Some(toml::Value::Integer(n)) => (*n as f64, true),
                Some(other) => {
                    return Err(ConfigError::new(
                        &field,
                        format!("`{key}` is {} in the base scenario, not a number", other.type_str()),
                    ))
                }
                None => {
                    return Err(ConfigError::new(
                        &field,
                        format!("the base scenario has no `{key}` (the key must name a number the scenario writes out, as `echelon run` saves it in scenario.toml)"),
                    ))
                }
            };
            out.push(Variable {
                stream: fnv1a(&key),
                key,
                path,
                spec: d.clone(),
                base,
                integer,
            });
        }
    }
    Ok(out)
}

/// `key` with its one `[*]` replaced by every index of the array it stands for in `table`.
fn expand(key: &str, table: &toml::Table) -> Result<Vec<String>, String> {
    let Some((head, tail)) = key.split_once("[*]") else {
        return Ok(vec![key.to_string()]);
    };
    if tail.contains("[*]") {
        return Err(format!("`{key}`: only one `[*]` per key"));
    }
    let path = KeyPath::parse(head)?;
    match path.get(table) {
        Some(toml::Value::Array(a)) => {
            Ok((0..a.len()).map(|i| format!("{head}[{i}]{tail}")).collect())
        }
        Some(other) => Err(format!(
            "`{head}` is {} in the base scenario, not an array",
            other.type_str()
        )),
        None => Err(format!("the base scenario has no `{head}`")),
    }
}

/// FNV-1a, 64 bits: a stable hash of a key (its stream must not change between versions, so
/// not `std`'s hasher, whose output is unspecified).
pub fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

impl Variable {
    /// The value of this variable in run `run` of a campaign seeded `seed`.
    pub fn draw(&self, seed: u64, run: u64) -> toml::Value {
        let mut g = SplitMix64::stream(seed, run, self.stream);
        let s = &self.spec;
        let x = match s.distribution {
            Distribution::Uniform => {
                let (lo, hi) = (s.low.unwrap_or(0.0), s.high.unwrap_or(1.0));
                lo + (hi - lo) * g.next_unit()
            }
            Distribution::Normal => {
                s.mean.unwrap_or(0.0) + s.std.unwrap_or(1.0) * g.next_gaussian()
            }
            Distribution::LogUniform => {
                let (lo, hi) = (s.low.unwrap_or(1.0).ln(), s.high.unwrap_or(1.0).ln());
                (lo + (hi - lo) * g.next_unit()).exp()
            }
        };
        let x = if s.relative { self.base + x } else { x };
        if self.integer {
            toml::Value::Integer(x.round() as i64)
        } else {
            toml::Value::Float(x)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_scenario::scenario::Scenario;

    fn table() -> toml::Table {
        toml::Table::try_from(Scenario::paper().resolved()).unwrap()
    }

    fn draw(
        key: &str,
        distribution: Distribution,
        p: [Option<f64>; 4],
        relative: bool,
    ) -> DrawSpec {
        DrawSpec {
            key: key.into(),
            distribution,
            low: p[0],
            high: p[1],
            mean: p[2],
            std: p[3],
            relative,
        }
    }

    /// `[*]` gives one variable per follower, each with its own base value and stream.
    #[test]
    fn a_star_expands_over_the_array() {
        let t = table();
        let d = draw(
            "formation.followers[*].initial.x",
            Distribution::Uniform,
            [Some(-1.0), Some(1.0), None, None],
            true,
        );
        let v = variables(&[d], &t).unwrap();
        let xs: Vec<f64> = Scenario::paper()
            .followers()
            .iter()
            .map(|f| f.initial.x)
            .collect();
        assert_eq!(v.len(), xs.len());
        for (k, (var, x)) in v.iter().zip(&xs).enumerate() {
            assert_eq!(var.key, format!("formation.followers[{k}].initial.x"));
            assert_eq!(var.base, *x);
            let drawn = var.draw(7, 3).as_float().unwrap();
            assert!((drawn - x).abs() < 1.0, "relative draw out of its range");
        }
        assert_ne!(v[0].draw(7, 3), v[1].draw(7, 3), "followers share a stream");
    }

    /// A draw depends on (seed, run, key) only; the distributions keep their ranges and
    /// moments.
    #[test]
    fn draws_are_keyed_and_distributed_as_asked() {
        let t = table();
        let u = &variables(
            &[draw(
                "time.h",
                Distribution::Uniform,
                [Some(2.0), Some(3.0), None, None],
                false,
            )],
            &t,
        )
        .unwrap()[0];
        assert_eq!(u.draw(1, 10), u.draw(1, 10));
        assert_ne!(u.draw(1, 10), u.draw(1, 11));
        assert_ne!(u.draw(1, 10), u.draw(2, 10));
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|r| u.draw(5, r).as_float().unwrap()).collect();
        assert!(xs.iter().all(|x| (2.0..3.0).contains(x)));
        let mean = xs.iter().sum::<f64>() / n as f64;
        // Uniform on [2, 3): mean 2.5, standard error sqrt(1/12 / n) ≈ 0.002.
        assert!((mean - 2.5).abs() < 0.01, "{mean}");
        let g = &variables(
            &[draw(
                "time.h",
                Distribution::Normal,
                [None, None, Some(1.0), Some(0.5)],
                false,
            )],
            &t,
        )
        .unwrap()[0];
        let ys: Vec<f64> = (0..n).map(|r| g.draw(5, r).as_float().unwrap()).collect();
        let m = ys.iter().sum::<f64>() / n as f64;
        let sd = (ys.iter().map(|y| (y - m).powi(2)).sum::<f64>() / (n as f64 - 1.0)).sqrt();
        assert!(
            (m - 1.0).abs() < 0.02 && (sd - 0.5).abs() < 0.02,
            "{m} {sd}"
        );
        let l = &variables(
            &[draw(
                "time.h",
                Distribution::LogUniform,
                [Some(0.01), Some(100.0), None, None],
                false,
            )],
            &t,
        )
        .unwrap()[0];
        let below_one = (0..n)
            .filter(|&r| l.draw(5, r).as_float().unwrap() < 1.0)
            .count();
        // Log-uniform over four decades: half the draws below 1.
        assert!((below_one as f64 / n as f64 - 0.5).abs() < 0.02);
    }

    #[test]
    fn keys_the_base_scenario_lacks_are_named() {
        let t = table();
        for key in [
            "formation.followers[*].nope",
            "time.nope",
            "controller.type",
            "formation.followers[*].initial[*]",
        ] {
            let d = draw(
                key,
                Distribution::Uniform,
                [Some(0.0), Some(1.0), None, None],
                false,
            );
            let e = variables(&[d], &t).unwrap_err();
            assert_eq!(e.field, "draws[0].key", "{key}");
        }
    }
}
