//! Design points of a campaign: the levels of a range, the full grid of several axes, and the
//! sampled designs over the unit cube (independent uniform draws, Latin hypercubes, Sobol').
//!
//! Sampled points live in [0, 1)^d and are mapped onto each axis's range by [`map_unit`].
//! Random choices come from `SplitMix64` streams keyed by (seed, point, dimension), so a point
//! does not depend on how many points are asked for, nor on the order they are used in.

use echelon_model::random::SplitMix64;
use serde::{Deserialize, Serialize};

/// How a range is spaced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// Evenly.
    #[default]
    Linear,
    /// Evenly in the logarithm (both ends positive).
    Log,
}

/// A numeric range `from` → `to` (either order).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Range {
    /// One end.
    pub from: f64,
    /// The other end.
    pub to: f64,
    /// Spacing. Default linear.
    #[serde(default)]
    pub scale: Scale,
}

/// Why a design cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct DesignError(pub String);

/// Most points a design may have.
pub const MAX_POINTS: usize = 10_000_000;

impl Range {
    /// Finite ends; positive ends for a log range.
    pub fn check(&self) -> Result<(), DesignError> {
        if !self.from.is_finite() || !self.to.is_finite() {
            return Err(DesignError("the ends must be finite".into()));
        }
        if self.scale == Scale::Log && (self.from <= 0.0 || self.to <= 0.0) {
            return Err(DesignError("a log range needs positive ends".into()));
        }
        Ok(())
    }
}

/// The point of `range` at fraction `u` ∈ [0, 1] of the way: linear, or linear in the
/// logarithm (log-uniform when `u` is uniform). `u = 1` gives `to` exactly.
pub fn map_unit(range: &Range, u: f64) -> f64 {
    if u >= 1.0 {
        return range.to;
    }
    match range.scale {
        Scale::Linear => range.from + (range.to - range.from) * u,
        Scale::Log => {
            let (a, b) = (range.from.ln(), range.to.ln());
            (a + (b - a) * u).exp()
        }
    }
}

/// `count` levels of `range`, both ends included (exactly): evenly spaced, or geometrically
/// for a log range; one level is `from`.
pub fn range_values(range: &Range, count: usize) -> Result<Vec<f64>, DesignError> {
    range.check()?;
    if count == 0 {
        return Err(DesignError("a range needs at least one level".into()));
    }
    if count > MAX_POINTS {
        return Err(DesignError(format!(
            "{count} levels, more than {MAX_POINTS}"
        )));
    }
    if count == 1 {
        return Ok(vec![range.from]);
    }
    let last = (count - 1) as f64;
    Ok((0..count)
        .map(|k| match k {
            0 => range.from,
            k if k == count - 1 => range.to,
            k => map_unit(range, k as f64 / last),
        })
        .collect())
}

/// Every combination of level indices, `levels[i]` levels on axis `i`, in row-major order
/// (the last axis varies fastest). No axes: one empty point; an axis with no level: none.
pub fn grid(levels: &[usize]) -> Result<Vec<Vec<usize>>, DesignError> {
    let total = levels
        .iter()
        .try_fold(1usize, |n, &l| n.checked_mul(l))
        .filter(|&n| n <= MAX_POINTS)
        .ok_or_else(|| {
            DesignError(format!(
                "the grid {levels:?} has more than {MAX_POINTS} points"
            ))
        })?;
    let mut points = Vec::with_capacity(total);
    for mut k in 0..total {
        let mut p = vec![0; levels.len()];
        for (i, &l) in levels.iter().enumerate().rev() {
            p[i] = k % l;
            k /= l;
        }
        points.push(p);
    }
    Ok(points)
}

/// `samples` points of independent uniform draws in [0, 1)^`dims`; coordinate d of point i
/// comes from the stream (seed, i, d).
pub fn random_unit(samples: usize, dims: usize, seed: u64) -> Vec<Vec<f64>> {
    (0..samples)
        .map(|i| {
            (0..dims)
                .map(|d| SplitMix64::stream(seed, i as u64, d as u64).next_unit())
                .collect()
        })
        .collect()
}

/// A Latin hypercube of `samples` points in [0, 1)^`dims`: on every axis each of the
/// `samples` strata [k/n, (k+1)/n) holds exactly one point, at a uniform place inside it. The
/// strata are matched by one random permutation per axis (Fisher–Yates on the stream
/// (seed, n, d)); the places come from the streams (seed, i, d).
pub fn latin_hypercube(samples: usize, dims: usize, seed: u64) -> Vec<Vec<f64>> {
    let n = samples as f64;
    let mut points = vec![vec![0.0; dims]; samples];
    for d in 0..dims {
        let mut strata: Vec<usize> = (0..samples).collect();
        // A purpose no point's stream uses: u64::MAX - d.
        let mut g = SplitMix64::stream(seed, samples as u64, u64::MAX - d as u64);
        for k in (1..samples).rev() {
            let j = (g.next_u64() % (k as u64 + 1)) as usize;
            strata.swap(k, j);
        }
        for (i, p) in points.iter_mut().enumerate() {
            let u = SplitMix64::stream(seed, i as u64, d as u64).next_unit();
            p[d] = (strata[i] as f64 + u) / n;
        }
    }
    points
}

/// Joe & Kuo's direction numbers for dimensions 2, 3, … of the Sobol' sequence: (degree s of
/// the primitive polynomial, its coefficients a, the initial m_1 … m_s), from their file
/// `new-joe-kuo-6.21201` (S. Joe and F. Y. Kuo, "Constructing Sobol sequences with better
/// two-dimensional projections", SIAM J. Sci. Comput. 30, 2635–2654, 2008), as SciPy ships
/// it. Written out here rather than taken from a crate: no maintained Rust crate offers an
/// unscrambled Joe–Kuo Sobol' generator, and the table is the only data it needs.
const JOE_KUO: [(u32, u32, &[u32]); 31] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
    (4, 4, &[1, 3, 5, 13]),
    (5, 2, &[1, 1, 5, 5, 17]),
    (5, 4, &[1, 1, 5, 5, 5]),
    (5, 7, &[1, 1, 7, 11, 19]),
    (5, 11, &[1, 1, 5, 1, 1]),
    (5, 13, &[1, 1, 1, 3, 11]),
    (5, 14, &[1, 3, 5, 5, 31]),
    (6, 1, &[1, 3, 3, 9, 7, 49]),
    (6, 13, &[1, 1, 1, 15, 21, 21]),
    (6, 16, &[1, 3, 1, 13, 27, 49]),
    (6, 19, &[1, 1, 1, 15, 7, 5]),
    (6, 22, &[1, 3, 1, 15, 13, 25]),
    (6, 25, &[1, 1, 5, 5, 19, 61]),
    (7, 1, &[1, 3, 7, 11, 23, 15, 103]),
    (7, 4, &[1, 3, 7, 13, 13, 15, 69]),
    (7, 7, &[1, 1, 3, 13, 7, 35, 63]),
    (7, 8, &[1, 3, 5, 9, 1, 25, 53]),
    (7, 14, &[1, 3, 1, 13, 9, 35, 107]),
    (7, 19, &[1, 3, 1, 5, 27, 61, 31]),
    (7, 21, &[1, 1, 5, 11, 19, 41, 61]),
    (7, 28, &[1, 3, 5, 3, 3, 13, 69]),
    (7, 31, &[1, 1, 7, 13, 1, 19, 1]),
    (7, 32, &[1, 3, 7, 5, 13, 19, 59]),
    (7, 37, &[1, 1, 3, 9, 25, 29, 41]),
    (7, 41, &[1, 3, 5, 13, 23, 1, 55]),
    (7, 42, &[1, 3, 7, 3, 13, 59, 17]),
];

/// Dimensions [`sobol`] supports.
pub const SOBOL_DIMS: usize = JOE_KUO.len() + 1;

/// Bits of every Sobol' coordinate.
const BITS: usize = 32;

/// The first `samples` points of the unscrambled Sobol' sequence in [0, 1)^`dims`, the first
/// point being the origin (as `scipy.stats.qmc.Sobol(d, scramble=False)` gives them):
/// Gray-code order, 32-bit coordinates.
pub fn sobol(samples: usize, dims: usize) -> Result<Vec<Vec<f64>>, DesignError> {
    if dims > SOBOL_DIMS {
        return Err(DesignError(format!(
            "a Sobol' design supports at most {SOBOL_DIMS} sampled axes, not {dims}"
        )));
    }
    if samples > MAX_POINTS {
        return Err(DesignError(format!(
            "{samples} points, more than {MAX_POINTS}"
        )));
    }
    // Direction numbers V_k (scaled by 2^32) of every dimension.
    let directions: Vec<[u32; BITS]> = (0..dims)
        .map(|d| {
            let mut v = [0u32; BITS];
            if d == 0 {
                for (k, x) in v.iter_mut().enumerate() {
                    *x = 1 << (BITS - 1 - k);
                }
                return v;
            }
            let (s, a, m) = JOE_KUO[d - 1];
            let s = s as usize;
            for k in 0..BITS {
                v[k] = if k < s {
                    m[k] << (BITS - 1 - k)
                } else {
                    let mut x = v[k - s] ^ (v[k - s] >> s);
                    for i in 1..s {
                        if (a >> (s - 1 - i)) & 1 == 1 {
                            x ^= v[k - i];
                        }
                    }
                    x
                };
            }
            v
        })
        .collect();
    let mut x = vec![0u32; dims];
    let scale = 1.0 / (1u64 << BITS) as f64;
    let mut points = Vec::with_capacity(samples);
    for i in 0..samples {
        if i > 0 {
            // The lowest zero bit of i − 1 says which direction number changes.
            let c = (i - 1).trailing_ones() as usize;
            if c >= BITS {
                return Err(DesignError(format!("more than 2^{BITS} Sobol' points")));
            }
            for (xd, v) in x.iter_mut().zip(&directions) {
                *xd ^= v[c];
            }
        }
        points.push(x.iter().map(|&b| f64::from(b) * scale).collect());
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_levels_keep_their_ends_and_spacing() {
        let lin = Range {
            from: 2.0,
            to: -1.0,
            scale: Scale::Linear,
        };
        let v = range_values(&lin, 4).unwrap();
        assert_eq!(v, [2.0, 1.0, 0.0, -1.0]);
        let log = Range {
            from: 0.1,
            to: 1000.0,
            scale: Scale::Log,
        };
        let v = range_values(&log, 5).unwrap();
        assert_eq!((v[0], v[4]), (0.1, 1000.0), "ends are exact");
        for w in v.windows(2) {
            assert!((w[1] / w[0] - 10.0).abs() < 1e-12, "{v:?}");
        }
        assert_eq!(range_values(&log, 1).unwrap(), [0.1]);
        assert!(range_values(&log, 0).is_err());
        let bad = Range {
            from: -1.0,
            to: 1.0,
            scale: Scale::Log,
        };
        assert!(range_values(&bad, 3).is_err());
        // Half way in the logarithm: the geometric mean, 10.
        assert!((map_unit(&log, 0.5) - 10.0).abs() < 1e-12);
        assert_eq!(map_unit(&log, 1.0), 1000.0);
    }

    #[test]
    fn a_grid_is_every_combination_once_last_axis_fastest() {
        let g = grid(&[2, 3, 4]).unwrap();
        assert_eq!(g.len(), 24);
        assert_eq!(g[0], [0, 0, 0]);
        assert_eq!(g[1], [0, 0, 1]);
        assert_eq!(g[4], [0, 1, 0]);
        assert_eq!(g[23], [1, 2, 3]);
        let distinct: std::collections::BTreeSet<_> = g.iter().collect();
        assert_eq!(distinct.len(), 24);
        assert_eq!(grid(&[]).unwrap(), vec![Vec::<usize>::new()]);
        assert!(grid(&[3, 0]).unwrap().is_empty());
        assert!(grid(&[100_000, 100_000, 100_000]).is_err());
    }

    #[test]
    fn random_points_are_uniform_and_do_not_depend_on_the_count() {
        let a = random_unit(10, 3, 5);
        let b = random_unit(4000, 3, 5);
        assert_eq!(a[..], b[..10], "a point moved with the sample count");
        assert_ne!(random_unit(10, 3, 6), a);
        for d in 0..3 {
            let mean = b.iter().map(|p| p[d]).sum::<f64>() / b.len() as f64;
            // Standard error sqrt(1/12/4000) ≈ 0.0046.
            assert!((mean - 0.5).abs() < 0.02, "{mean}");
        }
        assert!(b.iter().flatten().all(|u| (0.0..1.0).contains(u)));
    }

    /// Each axis's strata hold exactly one point each; the same seed gives the same design.
    #[test]
    fn a_latin_hypercube_fills_every_stratum_once() {
        for (n, dims) in [(1, 2), (7, 3), (100, 4)] {
            let h = latin_hypercube(n, dims, 42);
            assert_eq!(h.len(), n);
            for d in 0..dims {
                let mut strata: Vec<usize> = h.iter().map(|p| (p[d] * n as f64) as usize).collect();
                strata.sort_unstable();
                assert_eq!(strata, (0..n).collect::<Vec<_>>(), "axis {d} of {n}");
            }
            assert_eq!(h, latin_hypercube(n, dims, 42));
        }
        assert_ne!(latin_hypercube(50, 2, 1), latin_hypercube(50, 2, 2));
    }

    /// The first 16 points in dimensions 1, 2, 3, 10, 21 and 32, as
    /// `scipy.stats.qmc.Sobol(d=32, scramble=False).random_base2(4)` (SciPy 1.17) gives them.
    #[test]
    fn sobol_points_match_the_published_sequence() {
        let expected: [[f64; 6]; 16] = [
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.5, 0.5, 0.5, 0.5, 0.5, 0.5],
            [0.75, 0.25, 0.25, 0.75, 0.25, 0.25],
            [0.25, 0.75, 0.75, 0.25, 0.75, 0.75],
            [0.375, 0.375, 0.625, 0.625, 0.125, 0.125],
            [0.875, 0.875, 0.125, 0.125, 0.625, 0.625],
            [0.625, 0.125, 0.875, 0.375, 0.375, 0.375],
            [0.125, 0.625, 0.375, 0.875, 0.875, 0.875],
            [0.1875, 0.3125, 0.9375, 0.3125, 0.1875, 0.8125],
            [0.6875, 0.8125, 0.4375, 0.8125, 0.6875, 0.3125],
            [0.9375, 0.0625, 0.6875, 0.5625, 0.4375, 0.5625],
            [0.4375, 0.5625, 0.1875, 0.0625, 0.9375, 0.0625],
            [0.3125, 0.1875, 0.3125, 0.9375, 0.0625, 0.9375],
            [0.8125, 0.6875, 0.8125, 0.4375, 0.5625, 0.4375],
            [0.5625, 0.4375, 0.0625, 0.1875, 0.3125, 0.6875],
            [0.0625, 0.9375, 0.5625, 0.6875, 0.8125, 0.1875],
        ];
        let s = sobol(16, 32).unwrap();
        for (i, row) in expected.iter().enumerate() {
            for (j, &d) in [0, 1, 2, 9, 20, 31].iter().enumerate() {
                assert_eq!(s[i][d], row[j], "point {i}, dimension {}", d + 1);
            }
        }
        assert!(sobol(4, SOBOL_DIMS + 1).is_err());
    }

    /// The first 2^m points put exactly one point in each of the 2^m dyadic intervals of every
    /// coordinate (a (0, m, 1)-net per coordinate), and in 1-D they are exactly k/2^m.
    #[test]
    fn sobol_coordinates_are_dyadic_nets() {
        let m = 10;
        let n = 1usize << m;
        let s = sobol(n, SOBOL_DIMS).unwrap();
        for d in 0..SOBOL_DIMS {
            let mut cells: Vec<usize> = s.iter().map(|p| (p[d] * n as f64) as usize).collect();
            cells.sort_unstable();
            assert_eq!(cells, (0..n).collect::<Vec<_>>(), "dimension {}", d + 1);
        }
        let mut first: Vec<f64> = s.iter().map(|p| p[0]).collect();
        first.sort_by(f64::total_cmp);
        for (k, x) in first.iter().enumerate() {
            assert_eq!(*x, k as f64 / n as f64);
        }
    }
}
