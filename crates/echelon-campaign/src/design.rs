//! Design points of a campaign: where in parameter space its runs are placed.
//!
//! An axis is a [`Range`] (linear or logarithmic), sampled at evenly spaced values
//! ([`range_values`]) or at mapped unit coordinates ([`map_unit`]). A design is a list of
//! points, each a list of coordinates: level indices of a full factorial [`grid`], or unit
//! coordinates in \[0, 1) from independent draws ([`random_unit`]), a Latin hypercube
//! ([`latin_hypercube`]) or the Sobol' sequence ([`sobol`]).
//!
//! Every design is a pure function of its arguments. The random ones draw from
//! [`SplitMix64::stream`] keyed by the seed, the point index and the dimension, so a point's
//! coordinates depend neither on the thread count nor on the order in which points are made.

use echelon_model::random::SplitMix64;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The most points one design may have: a bound that turns a typo (levels of 1000 on six
/// axes) into an error instead of an allocation that takes the machine down.
pub const MAX_POINTS: usize = 10_000_000;

/// The most coordinates (points × dimensions) one design may hold, 800 MB of `f64`.
pub const MAX_COORDINATES: usize = 100_000_000;

/// The most dimensions [`sobol`] supports: the direction numbers embedded below.
pub const SOBOL_MAX_DIMENSIONS: usize = JOE_KUO.len() + 1;

/// Stream purpose of [`random_unit`]'s draws (the high bits; the dimension is added).
pub const STREAM_RANDOM_DESIGN: u64 = 0xD5_0001 << 32;
/// Stream purpose of [`latin_hypercube`]'s jitter inside a stratum (plus the dimension).
pub const STREAM_LHS_JITTER: u64 = 0xD5_0002 << 32;
/// Stream purpose of [`latin_hypercube`]'s permutation of the strata of one dimension.
pub const STREAM_LHS_PERMUTATION: u64 = 0xD5_0003 << 32;

/// Why a design or an axis cannot be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DesignError {
    /// An end of a range is NaN or infinite.
    #[error("range `{field}` is {value}, not a finite number")]
    NonFinite {
        /// `from` or `to`.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// Both ends of a range are equal.
    #[error(
        "range from = to = {value}: an axis needs two different ends (a constant is not an axis)"
    )]
    Degenerate {
        /// The common value.
        value: f64,
    },
    /// `to − from` is not representable.
    #[error("range from {from} to {to}: the span overflows a double")]
    SpanOverflow {
        /// The start.
        from: f64,
        /// The end.
        to: f64,
    },
    /// A logarithmic range with an end ≤ 0.
    #[error("a log range needs both ends > 0, got from = {from}, to = {to}")]
    LogNotPositive {
        /// The start.
        from: f64,
        /// The end.
        to: f64,
    },
    /// [`range_values`] was asked for no value.
    #[error("an axis needs at least one value (count = 0)")]
    NoValues,
    /// The design would have more than [`MAX_POINTS`] points.
    #[error("the design would have {points} points, more than the {max} allowed")]
    TooManyPoints {
        /// The number of points asked for (saturated at `u128::MAX`).
        points: u128,
        /// [`MAX_POINTS`].
        max: usize,
    },
    /// The design would hold more than [`MAX_COORDINATES`] coordinates.
    #[error("the design would hold {points} points × {dims} dimensions, more than the {max} coordinates allowed")]
    TooManyCoordinates {
        /// Points asked for.
        points: usize,
        /// Dimensions asked for.
        dims: usize,
        /// [`MAX_COORDINATES`].
        max: usize,
    },
    /// [`sobol`] was asked for more dimensions than its direction numbers cover.
    #[error("Sobol' points are available in up to {max} dimensions, {dims} were asked for")]
    SobolDimensions {
        /// Dimensions asked for.
        dims: usize,
        /// [`SOBOL_MAX_DIMENSIONS`].
        max: usize,
    },
}

/// How an axis is spaced between its ends.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// Evenly spaced values (`"linear"`, the default).
    #[default]
    Linear,
    /// Evenly spaced logarithms: a constant ratio between neighbours (`"log"`).
    Log,
}

/// One axis of a campaign: from `from` to `to` (either may be the larger), spaced by `scale`.
/// Check it with [`Range::validate`]; [`range_values`] does.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Range {
    /// The value at the start of the axis (unit coordinate 0).
    pub from: f64,
    /// The value at the end of the axis (unit coordinate 1).
    pub to: f64,
    /// Linear or logarithmic spacing; linear when left out.
    #[serde(default)]
    pub scale: Scale,
}

impl Range {
    /// Checks that both ends are finite and different, that their difference is a finite
    /// double, and for a log scale that both are > 0.
    pub fn validate(&self) -> Result<(), DesignError> {
        for (field, value) in [("from", self.from), ("to", self.to)] {
            if !value.is_finite() {
                return Err(DesignError::NonFinite { field, value });
            }
        }
        if self.from == self.to {
            return Err(DesignError::Degenerate { value: self.from });
        }
        if !(self.to - self.from).is_finite() {
            return Err(DesignError::SpanOverflow {
                from: self.from,
                to: self.to,
            });
        }
        if self.scale == Scale::Log && !(self.from > 0.0 && self.to > 0.0) {
            return Err(DesignError::LogNotPositive {
                from: self.from,
                to: self.to,
            });
        }
        Ok(())
    }
}

/// The value at unit coordinate `u` of a valid `range`: linear interpolation between its
/// ends, or for a log scale exp of the linear interpolation of their logarithms (a
/// log-uniform draw when `u` is uniform).
///
/// `u` is clamped to \[0, 1\] (NaN stays NaN); u = 0 gives `from` and u = 1 gives `to`
/// exactly. On a range that fails [`Range::validate`] the value is unspecified (possibly
/// NaN) but nothing panics.
pub fn map_unit(range: &Range, u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    if u == 0.0 {
        return range.from;
    }
    if u == 1.0 {
        return range.to;
    }
    match range.scale {
        Scale::Linear => crate::stats::lerp(range.from, range.to, u),
        Scale::Log => crate::stats::lerp(range.from.ln(), range.to.ln(), u).exp(),
    }
}

/// `count` values along `range`, both ends included and exact: `from`, then evenly spaced
/// values (evenly spaced logarithms for a log scale), then exactly `to`. One value is
/// `from` alone.
pub fn range_values(range: &Range, count: usize) -> Result<Vec<f64>, DesignError> {
    range.validate()?;
    if count == 0 {
        return Err(DesignError::NoValues);
    }
    check_size(count as u128, 1)?;
    if count == 1 {
        return Ok(vec![range.from]);
    }
    let last = (count - 1) as f64;
    Ok((0..count)
        .map(|i| map_unit(range, i as f64 / last))
        .collect())
}

/// The full factorial design of axes with `levels[k]` levels each: every combination of
/// level indices exactly once, in row-major order (the last axis varies fastest, as in
/// nested loops with the first axis outermost).
///
/// There are ∏ levels points; no axis gives one empty point, an axis with 0 levels gives no
/// point. More than [`MAX_POINTS`] points (or [`MAX_COORDINATES`] indices) is an error.
pub fn grid(levels: &[usize]) -> Result<Vec<Vec<usize>>, DesignError> {
    if levels.contains(&0) {
        return Ok(Vec::new());
    }
    let points = levels
        .iter()
        .fold(1u128, |acc, &l| acc.saturating_mul(l as u128));
    let points = check_size(points, levels.len())?;
    let mut out = Vec::with_capacity(points);
    let mut index = vec![0usize; levels.len()];
    for _ in 0..points {
        out.push(index.clone());
        // odometer: advance the last axis, carrying into the ones before it
        for (i, &l) in index.iter_mut().zip(levels).rev() {
            *i += 1;
            if *i < l {
                break;
            }
            *i = 0;
        }
    }
    Ok(out)
}

/// `samples` points of independent uniform coordinates in \[0, 1): coordinate d of point i
/// is the first draw of the stream (`seed`, i, [`STREAM_RANDOM_DESIGN`] + d), so a point
/// does not depend on how many points are asked for.
pub fn random_unit(samples: usize, dims: usize, seed: u64) -> Result<Vec<Vec<f64>>, DesignError> {
    check_size(samples as u128, dims)?;
    Ok((0..samples)
        .map(|i| {
            (0..dims)
                .map(|d| {
                    SplitMix64::stream(seed, i as u64, STREAM_RANDOM_DESIGN + d as u64).next_unit()
                })
                .collect()
        })
        .collect())
}

/// A Latin hypercube of `samples` points in \[0, 1)^dims: each dimension is cut into
/// `samples` equal strata \[k/n, (k + 1)/n) and holds exactly one point in each.
///
/// Dimension d assigns strata to points by a uniform random permutation (Fisher–Yates on the
/// stream (`seed`, d, [`STREAM_LHS_PERMUTATION`])); point i is placed uniformly inside its
/// stratum by the stream (`seed`, i, [`STREAM_LHS_JITTER`] + d). The same seed gives the same
/// bits; a point depends on `samples` (the strata do), not on any order of evaluation.
pub fn latin_hypercube(
    samples: usize,
    dims: usize,
    seed: u64,
) -> Result<Vec<Vec<f64>>, DesignError> {
    check_size(samples as u128, dims)?;
    if samples == 0 {
        return Ok(Vec::new()); // and no permutation to draw, however many dimensions
    }
    let n = samples as f64;
    let strata: Vec<Vec<usize>> = (0..dims)
        .map(|d| {
            let mut g = SplitMix64::stream(seed, d as u64, STREAM_LHS_PERMUTATION);
            let mut perm: Vec<usize> = (0..samples).collect();
            for i in (1..samples).rev() {
                let j = below(&mut g, i as u64 + 1) as usize;
                perm.swap(i, j);
            }
            perm
        })
        .collect();
    Ok((0..samples)
        .map(|i| {
            strata
                .iter()
                .enumerate()
                .map(|(d, perm)| {
                    let k = perm[i] as f64;
                    let (lo, hi) = (k / n, (k + 1.0) / n);
                    let u = SplitMix64::stream(seed, i as u64, STREAM_LHS_JITTER + d as u64)
                        .next_unit();
                    // lo + u·(hi − lo) can round up to hi; keep the point inside its stratum
                    let x = lo + u * (hi - lo);
                    if x < hi {
                        x.max(lo)
                    } else {
                        hi.next_down()
                    }
                })
                .collect()
        })
        .collect())
}

/// A uniform integer in [0, n) for n ≥ 1, without modulo bias (Lemire 2019, "Fast random
/// integer generation in an interval": multiply, and reject the few low products that
/// would favour some values).
fn below(g: &mut SplitMix64, n: u64) -> u64 {
    let mut product = u128::from(g.next_u64()) * u128::from(n);
    if (product as u64) < n {
        let threshold = n.wrapping_neg() % n; // 2⁶⁴ mod n
        while (product as u64) < threshold {
            product = u128::from(g.next_u64()) * u128::from(n);
        }
    }
    (product >> 64) as u64
}

/// The first `samples` points of the unscrambled Sobol' sequence in `dims` dimensions
/// (at most [`SOBOL_MAX_DIMENSIONS`]), with Joe & Kuo's direction numbers
/// (new-joe-kuo-6.21201), in Gray-code order.
///
/// As in `scipy.stats.qmc.Sobol(d, scramble=False)`, the first point is the origin (all
/// zeros) and the points equal scipy's. Coordinates have 52 bits, so every value is exact:
/// the first 2^m points are multiples of 2^−m and, per coordinate, put one point in each of
/// the 2^m dyadic intervals \[k/2^m, (k + 1)/2^m). Those balance properties hold for
/// power-of-two sample counts; other counts are allowed but less even.
pub fn sobol(samples: usize, dims: usize) -> Result<Vec<Vec<f64>>, DesignError> {
    if dims > SOBOL_MAX_DIMENSIONS {
        return Err(DesignError::SobolDimensions {
            dims,
            max: SOBOL_MAX_DIMENSIONS,
        });
    }
    check_size(samples as u128, dims)?;
    let directions: Vec<[u64; SOBOL_BITS]> = (0..dims).map(direction_numbers).collect();
    let scale = 1.0 / (1u64 << SOBOL_BITS) as f64;
    let mut x = vec![0u64; dims];
    let mut out = Vec::with_capacity(samples);
    for i in 0..samples {
        if i > 0 {
            // Gray code: point i differs from point i − 1 by the direction number of the
            // lowest zero bit of i − 1 (i < MAX_POINTS < 2⁵², so c < 52).
            let c = (i - 1).trailing_ones() as usize;
            for (xd, v) in x.iter_mut().zip(&directions) {
                *xd ^= v[c];
            }
        }
        out.push(x.iter().map(|&xd| xd as f64 * scale).collect());
    }
    Ok(out)
}

/// Bits of a Sobol' coordinate: all of them are exact in an `f64`.
const SOBOL_BITS: usize = 52;

/// The direction numbers V₁…V₅₂ of dimension `dim` (0-based), scaled by 2⁵²: V_k = m_k·2^(52−k)
/// for the k ≤ s given, then Sobol's recurrence
/// V_k = V_(k−s) ⊕ (V_(k−s) >> s) ⊕ ⊕_(j=1..s−1) a_j·V_(k−j), with a_j the bits of `a`
/// from the highest. Dimension 0 has every m_k = 1 (van der Corput's sequence in base 2).
fn direction_numbers(dim: usize) -> [u64; SOBOL_BITS] {
    let mut v = [0u64; SOBOL_BITS];
    let (s, a, m): (usize, u64, &[u64]) = match dim.checked_sub(1).and_then(|i| JOE_KUO.get(i)) {
        Some(&(s, a, m)) => (s, a, m),
        None => (SOBOL_BITS, 0, &[]),
    };
    for k in 0..SOBOL_BITS {
        // k is 0-based here: v[k] is V_(k+1)
        v[k] = if k < s {
            m.get(k).copied().unwrap_or(1) << (SOBOL_BITS - 1 - k)
        } else {
            let mut value = v[k - s] ^ (v[k - s] >> s);
            for j in 1..s {
                if (a >> (s - 1 - j)) & 1 == 1 {
                    value ^= v[k - j];
                }
            }
            value
        };
    }
    v
}

/// Joe & Kuo's direction numbers for the Sobol' sequence, dimensions 2 to 100: the rows
/// `s a m_1 … m_s` of their file new-joe-kuo-6.21201 (S. Joe and F. Y. Kuo, "Constructing
/// Sobol sequences with better two-dimensional projections", SIAM J. Sci. Comput. 30 (2008)
/// 2635–2654), where s is the degree of the primitive polynomial, a its inner coefficients
/// as bits, and m_k the initial direction integers. Taken from the copy of that table that
/// scipy ships (`scipy/stats/_sobol_direction_numbers.npz`) and checked row by row against
/// the published text for dimensions 2 to 31. Dimension 1 (all m = 1) is not listed.
#[rustfmt::skip]
const JOE_KUO: [(usize, u64, &[u64]); 99] = [
    (1, 0, &[1]), // d = 2
    (2, 1, &[1, 3]), // d = 3
    (3, 1, &[1, 3, 1]), // d = 4
    (3, 2, &[1, 1, 1]), // d = 5
    (4, 1, &[1, 1, 3, 3]), // d = 6
    (4, 4, &[1, 3, 5, 13]), // d = 7
    (5, 2, &[1, 1, 5, 5, 17]), // d = 8
    (5, 4, &[1, 1, 5, 5, 5]), // d = 9
    (5, 7, &[1, 1, 7, 11, 19]), // d = 10
    (5, 11, &[1, 1, 5, 1, 1]), // d = 11
    (5, 13, &[1, 1, 1, 3, 11]), // d = 12
    (5, 14, &[1, 3, 5, 5, 31]), // d = 13
    (6, 1, &[1, 3, 3, 9, 7, 49]), // d = 14
    (6, 13, &[1, 1, 1, 15, 21, 21]), // d = 15
    (6, 16, &[1, 3, 1, 13, 27, 49]), // d = 16
    (6, 19, &[1, 1, 1, 15, 7, 5]), // d = 17
    (6, 22, &[1, 3, 1, 15, 13, 25]), // d = 18
    (6, 25, &[1, 1, 5, 5, 19, 61]), // d = 19
    (7, 1, &[1, 3, 7, 11, 23, 15, 103]), // d = 20
    (7, 4, &[1, 3, 7, 13, 13, 15, 69]), // d = 21
    (7, 7, &[1, 1, 3, 13, 7, 35, 63]), // d = 22
    (7, 8, &[1, 3, 5, 9, 1, 25, 53]), // d = 23
    (7, 14, &[1, 3, 1, 13, 9, 35, 107]), // d = 24
    (7, 19, &[1, 3, 1, 5, 27, 61, 31]), // d = 25
    (7, 21, &[1, 1, 5, 11, 19, 41, 61]), // d = 26
    (7, 28, &[1, 3, 5, 3, 3, 13, 69]), // d = 27
    (7, 31, &[1, 1, 7, 13, 1, 19, 1]), // d = 28
    (7, 32, &[1, 3, 7, 5, 13, 19, 59]), // d = 29
    (7, 37, &[1, 1, 3, 9, 25, 29, 41]), // d = 30
    (7, 41, &[1, 3, 5, 13, 23, 1, 55]), // d = 31
    (7, 42, &[1, 3, 7, 3, 13, 59, 17]), // d = 32
    (7, 50, &[1, 3, 1, 3, 5, 53, 69]), // d = 33
    (7, 55, &[1, 1, 5, 5, 23, 33, 13]), // d = 34
    (7, 56, &[1, 1, 7, 7, 1, 61, 123]), // d = 35
    (7, 59, &[1, 1, 7, 9, 13, 61, 49]), // d = 36
    (7, 62, &[1, 3, 3, 5, 3, 55, 33]), // d = 37
    (8, 14, &[1, 3, 1, 15, 31, 13, 49, 245]), // d = 38
    (8, 21, &[1, 3, 5, 15, 31, 59, 63, 97]), // d = 39
    (8, 22, &[1, 3, 1, 11, 11, 11, 77, 249]), // d = 40
    (8, 38, &[1, 3, 1, 11, 27, 43, 71, 9]), // d = 41
    (8, 47, &[1, 1, 7, 15, 21, 11, 81, 45]), // d = 42
    (8, 49, &[1, 3, 7, 3, 25, 31, 65, 79]), // d = 43
    (8, 50, &[1, 3, 1, 1, 19, 11, 3, 205]), // d = 44
    (8, 52, &[1, 1, 5, 9, 19, 21, 29, 157]), // d = 45
    (8, 56, &[1, 3, 7, 11, 1, 33, 89, 185]), // d = 46
    (8, 67, &[1, 3, 3, 3, 15, 9, 79, 71]), // d = 47
    (8, 70, &[1, 3, 7, 11, 15, 39, 119, 27]), // d = 48
    (8, 84, &[1, 1, 3, 1, 11, 31, 97, 225]), // d = 49
    (8, 97, &[1, 1, 1, 3, 23, 43, 57, 177]), // d = 50
    (8, 103, &[1, 3, 7, 7, 17, 17, 37, 71]), // d = 51
    (8, 115, &[1, 3, 1, 5, 27, 63, 123, 213]), // d = 52
    (8, 122, &[1, 1, 3, 5, 11, 43, 53, 133]), // d = 53
    (9, 8, &[1, 3, 5, 5, 29, 17, 47, 173, 479]), // d = 54
    (9, 13, &[1, 3, 3, 11, 3, 1, 109, 9, 69]), // d = 55
    (9, 16, &[1, 1, 1, 5, 17, 39, 23, 5, 343]), // d = 56
    (9, 22, &[1, 3, 1, 5, 25, 15, 31, 103, 499]), // d = 57
    (9, 25, &[1, 1, 1, 11, 11, 17, 63, 105, 183]), // d = 58
    (9, 44, &[1, 1, 5, 11, 9, 29, 97, 231, 363]), // d = 59
    (9, 47, &[1, 1, 5, 15, 19, 45, 41, 7, 383]), // d = 60
    (9, 52, &[1, 3, 7, 7, 31, 19, 83, 137, 221]), // d = 61
    (9, 55, &[1, 1, 1, 3, 23, 15, 111, 223, 83]), // d = 62
    (9, 59, &[1, 1, 5, 13, 31, 15, 55, 25, 161]), // d = 63
    (9, 62, &[1, 1, 3, 13, 25, 47, 39, 87, 257]), // d = 64
    (9, 67, &[1, 1, 1, 11, 21, 53, 125, 249, 293]), // d = 65
    (9, 74, &[1, 1, 7, 11, 11, 7, 57, 79, 323]), // d = 66
    (9, 81, &[1, 1, 5, 5, 17, 13, 81, 3, 131]), // d = 67
    (9, 82, &[1, 1, 7, 13, 23, 7, 65, 251, 475]), // d = 68
    (9, 87, &[1, 3, 5, 1, 9, 43, 3, 149, 11]), // d = 69
    (9, 91, &[1, 1, 3, 13, 31, 13, 13, 255, 487]), // d = 70
    (9, 94, &[1, 3, 3, 1, 5, 63, 89, 91, 127]), // d = 71
    (9, 103, &[1, 1, 3, 3, 1, 19, 123, 127, 237]), // d = 72
    (9, 104, &[1, 1, 5, 7, 23, 31, 37, 243, 289]), // d = 73
    (9, 109, &[1, 1, 5, 11, 17, 53, 117, 183, 491]), // d = 74
    (9, 122, &[1, 1, 1, 5, 1, 13, 13, 209, 345]), // d = 75
    (9, 124, &[1, 1, 3, 15, 1, 57, 115, 7, 33]), // d = 76
    (9, 137, &[1, 3, 1, 11, 7, 43, 81, 207, 175]), // d = 77
    (9, 138, &[1, 3, 1, 1, 15, 27, 63, 255, 49]), // d = 78
    (9, 143, &[1, 3, 5, 3, 27, 61, 105, 171, 305]), // d = 79
    (9, 145, &[1, 1, 5, 3, 1, 3, 57, 249, 149]), // d = 80
    (9, 152, &[1, 1, 3, 5, 5, 57, 15, 13, 159]), // d = 81
    (9, 157, &[1, 1, 1, 11, 7, 11, 105, 141, 225]), // d = 82
    (9, 167, &[1, 3, 3, 5, 27, 59, 121, 101, 271]), // d = 83
    (9, 173, &[1, 3, 5, 9, 11, 49, 51, 59, 115]), // d = 84
    (9, 176, &[1, 1, 7, 1, 23, 45, 125, 71, 419]), // d = 85
    (9, 181, &[1, 1, 3, 5, 23, 5, 105, 109, 75]), // d = 86
    (9, 182, &[1, 1, 7, 15, 7, 11, 67, 121, 453]), // d = 87
    (9, 185, &[1, 3, 7, 3, 9, 13, 31, 27, 449]), // d = 88
    (9, 191, &[1, 3, 1, 15, 19, 39, 39, 89, 15]), // d = 89
    (9, 194, &[1, 1, 1, 1, 1, 33, 73, 145, 379]), // d = 90
    (9, 199, &[1, 3, 1, 15, 15, 43, 29, 13, 483]), // d = 91
    (9, 218, &[1, 1, 7, 3, 19, 27, 85, 131, 431]), // d = 92
    (9, 220, &[1, 3, 3, 3, 5, 35, 23, 195, 349]), // d = 93
    (9, 227, &[1, 3, 3, 7, 9, 27, 39, 59, 297]), // d = 94
    (9, 229, &[1, 1, 3, 9, 11, 17, 13, 241, 157]), // d = 95
    (9, 230, &[1, 3, 7, 15, 25, 57, 33, 189, 213]), // d = 96
    (9, 234, &[1, 1, 7, 1, 9, 55, 73, 83, 217]), // d = 97
    (9, 236, &[1, 3, 3, 13, 19, 27, 23, 113, 249]), // d = 98
    (9, 241, &[1, 3, 5, 3, 23, 43, 3, 253, 479]), // d = 99
    (9, 244, &[1, 1, 5, 5, 11, 5, 45, 117, 217]), // d = 100
];

/// Checks a design's size: at most [`MAX_POINTS`] points and [`MAX_COORDINATES`]
/// coordinates. Returns the point count.
fn check_size(points: u128, dims: usize) -> Result<usize, DesignError> {
    if points > MAX_POINTS as u128 {
        return Err(DesignError::TooManyPoints {
            points,
            max: MAX_POINTS,
        });
    }
    let points = points as usize; // ≤ MAX_POINTS, so it fits
    if points.saturating_mul(dims) > MAX_COORDINATES {
        return Err(DesignError::TooManyCoordinates {
            points,
            dims,
            max: MAX_COORDINATES,
        });
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn linear(from: f64, to: f64) -> Range {
        Range {
            from,
            to,
            scale: Scale::Linear,
        }
    }

    fn log(from: f64, to: f64) -> Range {
        Range {
            from,
            to,
            scale: Scale::Log,
        }
    }

    /// Point k of a row-major grid is k written in the mixed radix of the levels, the last
    /// axis the least significant digit; so every combination appears once, in
    /// lexicographic order.
    #[test]
    fn grid_lists_every_combination_once_in_row_major_order() {
        let levels = [3, 1, 4, 2];
        let points = grid(&levels).unwrap();
        assert_eq!(points.len(), 3 * 4 * 2);
        for (k, p) in points.iter().enumerate() {
            let mut rest = k;
            let mut digits = vec![0; levels.len()];
            for (digit, &l) in digits.iter_mut().zip(&levels).rev() {
                *digit = rest % l;
                rest /= l;
            }
            assert_eq!(p, &digits, "point {k}");
        }
        // strictly increasing lexicographically: no combination twice
        assert!(points.windows(2).all(|w| w[0] < w[1]));
        // coverage: every combination of the levels is among them
        let mut seen = std::collections::HashSet::new();
        for a in 0..3 {
            for b in 0..1 {
                for c in 0..4 {
                    for d in 0..2 {
                        seen.insert(vec![a, b, c, d]);
                    }
                }
            }
        }
        assert_eq!(seen, points.into_iter().collect());
    }

    #[test]
    fn grid_edge_cases() {
        assert_eq!(grid(&[]).unwrap(), vec![Vec::<usize>::new()]);
        assert_eq!(
            grid(&[5]).unwrap(),
            (0..5).map(|i| vec![i]).collect::<Vec<_>>()
        );
        assert!(grid(&[3, 0, 2]).unwrap().is_empty());
        // a zero level wins over a product that would overflow
        assert!(grid(&[0, usize::MAX, usize::MAX]).unwrap().is_empty());
        assert!(matches!(
            grid(&[usize::MAX, usize::MAX]),
            Err(DesignError::TooManyPoints { .. })
        ));
        // 10⁸ points, over the bound
        assert_eq!(
            grid(&[10; 8]),
            Err(DesignError::TooManyPoints {
                points: 100_000_000,
                max: MAX_POINTS
            })
        );
    }

    #[test]
    fn linear_range_values_have_exact_ends_and_even_steps() {
        for (from, to, count) in [(0.1, 0.7, 7), (-3.0, 5.0, 33), (2.5, -1.25, 6)] {
            let v = range_values(&linear(from, to), count).unwrap();
            assert_eq!(v.len(), count);
            assert_eq!(v[0].to_bits(), from.to_bits());
            assert_eq!(v[count - 1].to_bits(), to.to_bits());
            let step = (to - from) / (count - 1) as f64;
            for (i, x) in v.iter().enumerate() {
                let want = from + step * i as f64;
                assert!(
                    (x - want).abs() <= 1e-14 * (from.abs() + to.abs()),
                    "{i}: {x} {want}"
                );
            }
            let rising = to > from;
            assert!(v.windows(2).all(|w| (w[1] > w[0]) == rising), "{v:?}");
        }
        assert_eq!(range_values(&linear(4.0, 9.0), 1).unwrap(), vec![4.0]);
        assert_eq!(
            range_values(&linear(4.0, 9.0), 0),
            Err(DesignError::NoValues)
        );
    }

    #[test]
    fn log_range_values_are_geometric() {
        for (from, to, count) in [(1e-3, 10.0, 9), (250.0, 2.0, 12)] {
            let v = range_values(&log(from, to), count).unwrap();
            assert_eq!(v[0].to_bits(), from.to_bits());
            assert_eq!(v[count - 1].to_bits(), to.to_bits());
            let ratio = (to / from).powf(1.0 / (count - 1) as f64);
            for w in v.windows(2) {
                assert!((w[1] / w[0] / ratio - 1.0).abs() < 1e-13, "{w:?} {ratio}");
            }
            assert!(v.windows(2).all(|w| (w[1] > w[0]) == (to > from)));
        }
        // 1e-3 to 10 in 9 values: the decades 1e-3, 1e-2, … fall on every other value
        let v = range_values(&log(1e-3, 10.0), 9).unwrap();
        for (k, want) in [(2, 1e-2), (4, 1e-1), (6, 1.0)] {
            assert!((v[k] / want - 1.0).abs() < 1e-14, "{} {want}", v[k]);
        }
    }

    #[test]
    fn invalid_ranges_are_named() {
        let cases = [
            (linear(f64::NAN, 1.0), "`from`"),
            (linear(0.0, f64::INFINITY), "`to`"),
            (linear(2.0, 2.0), "from = to"),
            (linear(-1e308, 1e308), "overflows"),
            (log(0.0, 1.0), "> 0"),
            (log(-2.0, -1.0), "> 0"),
        ];
        for (range, needle) in cases {
            let err = range.validate().unwrap_err();
            assert!(err.to_string().contains(needle), "{err}");
            // NaN ≠ NaN, so compare the messages
            assert_eq!(
                range_values(&range, 3).unwrap_err().to_string(),
                err.to_string()
            );
        }
        assert_eq!(linear(3.0, -3.0).validate(), Ok(()));
        assert_eq!(log(3.0, 1e-9).validate(), Ok(()));
    }

    #[test]
    fn ranges_deserialize_in_snake_case() {
        let r: Range = serde_json::from_str(r#"{"from": 1, "to": 100, "scale": "log"}"#).unwrap();
        assert_eq!(r, log(1.0, 100.0));
        let r: Range = serde_json::from_str(r#"{"from": 0.5, "to": -2}"#).unwrap();
        assert_eq!(r, linear(0.5, -2.0), "the scale defaults to linear");
        assert!(serde_json::from_str::<Range>(r#"{"from": 1, "to": 2, "scale": "Log"}"#).is_err());
        assert!(serde_json::from_str::<Range>(r#"{"from": 1, "to": 2, "step": 1}"#).is_err());
    }

    #[test]
    fn map_unit_is_affine_or_log_affine() {
        let r = linear(-2.0, 6.0);
        assert_eq!(map_unit(&r, 0.25), 0.0);
        assert_eq!(map_unit(&r, 0.75), 4.0);
        assert_eq!(map_unit(&r, -1.0), -2.0, "clamped");
        assert_eq!(map_unit(&r, 7.0), 6.0, "clamped");
        assert!(map_unit(&r, f64::NAN).is_nan());
        let r = log(1e-2, 1e4);
        // the midpoint of a log axis is the geometric mean of its ends (to the rounding of
        // exp of a logarithm near 9, a few 10⁻¹⁵)
        assert!((map_unit(&r, 0.5) / 10.0 - 1.0).abs() < 1e-14);
        for u in [0.1, 0.37, 0.8] {
            let want = 10f64.powf(-2.0 + 6.0 * u);
            assert!((map_unit(&r, u) / want - 1.0).abs() < 1e-14);
        }
        assert_eq!(map_unit(&r, 1.0), 1e4);
    }

    /// 200 000 coordinates of two dimensions: means 1/2 and variances 1/12 within 4.5 standard
    /// errors, no correlation between the dimensions or between neighbouring points.
    #[test]
    fn random_coordinates_are_uniform_and_independent() {
        let n = 100_000;
        let pts = random_unit(n, 2, 42).unwrap();
        let nf = n as f64;
        for d in 0..2 {
            assert!(pts.iter().all(|p| (0.0..1.0).contains(&p[d])));
            let mean = pts.iter().map(|p| p[d]).sum::<f64>() / nf;
            // sd of a uniform is 1/√12; of its square (x − ½)² it is 1/√180
            assert!((mean - 0.5).abs() < 4.5 / (12.0 * nf).sqrt(), "{mean}");
            let var = pts.iter().map(|p| (p[d] - 0.5).powi(2)).sum::<f64>() / nf;
            assert!(
                (var - 1.0 / 12.0).abs() < 4.5 / (180.0 * nf).sqrt(),
                "{var}"
            );
        }
        // correlation of independent uniforms: sd 1/√n
        let corr = |f: &dyn Fn(usize) -> (f64, f64), m: usize| {
            12.0 * (0..m)
                .map(|i| {
                    let (a, b) = f(i);
                    (a - 0.5) * (b - 0.5)
                })
                .sum::<f64>()
                / m as f64
        };
        let across = corr(&|i| (pts[i][0], pts[i][1]), n);
        let serial = corr(&|i| (pts[i][0], pts[i + 1][0]), n - 1);
        for c in [across, serial] {
            assert!(c.abs() < 4.5 / nf.sqrt(), "{c}");
        }
    }

    #[test]
    fn random_points_do_not_depend_on_the_sample_count_or_other_dimensions() {
        let few = random_unit(10, 3, 7).unwrap();
        let many = random_unit(1000, 5, 7).unwrap();
        for (a, b) in few.iter().zip(&many) {
            assert_eq!(a[..], b[..3]);
        }
        assert_eq!(few, random_unit(10, 3, 7).unwrap());
        let other = random_unit(10, 3, 8).unwrap();
        assert!(few
            .iter()
            .flatten()
            .zip(other.iter().flatten())
            .all(|(a, b)| a != b));
    }

    /// Sorted, the values of one dimension must fall one in each stratum [j/n, (j + 1)/n).
    fn assert_one_per_stratum(points: &[Vec<f64>], dims: usize) {
        let n = points.len();
        for d in 0..dims {
            let mut column: Vec<f64> = points.iter().map(|p| p[d]).collect();
            column.sort_by(f64::total_cmp);
            for (j, x) in column.iter().enumerate() {
                let (lo, hi) = (j as f64 / n as f64, (j as f64 + 1.0) / n as f64);
                assert!(lo <= *x && *x < hi, "dim {d}, stratum {j}: {x}");
            }
        }
    }

    #[test]
    fn latin_hypercube_puts_one_point_in_each_stratum() {
        for (n, dims, seed) in [(1, 3, 0), (2, 1, 5), (37, 5, 1), (1000, 4, 99)] {
            let pts = latin_hypercube(n, dims, seed).unwrap();
            assert_eq!(pts.len(), n);
            assert!(pts.iter().all(|p| p.len() == dims));
            assert_one_per_stratum(&pts, dims);
        }
        assert!(latin_hypercube(0, 3, 1).unwrap().is_empty());
    }

    #[test]
    fn latin_hypercube_is_reproducible_and_seeded() {
        let a = latin_hypercube(50, 4, 11).unwrap();
        let bits =
            |pts: &[Vec<f64>]| -> Vec<u64> { pts.iter().flatten().map(|x| x.to_bits()).collect() };
        // the same design built on two threads at once has the same bits
        let (b, c) = std::thread::scope(|s| {
            let b = s.spawn(|| latin_hypercube(50, 4, 11).unwrap());
            let c = s.spawn(|| latin_hypercube(50, 4, 11).unwrap());
            (b.join().unwrap(), c.join().unwrap())
        });
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(bits(&a), bits(&c));
        // a dimension does not depend on the others
        let fewer = latin_hypercube(50, 2, 11).unwrap();
        for (p, q) in a.iter().zip(&fewer) {
            assert_eq!(p[..2], q[..]);
        }
        let other = latin_hypercube(50, 4, 12).unwrap();
        assert_ne!(bits(&a), bits(&other));
        // the strata of the two seeds are ordered differently, not only jittered
        let strata = |pts: &[Vec<f64>]| -> Vec<usize> {
            pts.iter().map(|p| (p[0] * 50.0) as usize).collect()
        };
        assert_ne!(strata(&a), strata(&other));
    }

    /// The strata of a dimension are a uniform random permutation: over 24 000 seeds, each of
    /// the 24 orders of 4 strata appears about 1000 times (chi-square with 23 degrees of
    /// freedom below its 99.9 % point, 49.73). A biased shuffle (say, swapping with any of
    /// the n positions) fails this by far.
    #[test]
    fn latin_hypercube_permutations_are_uniform() {
        let mut counts = std::collections::HashMap::new();
        let trials = 24_000u64;
        for seed in 0..trials {
            let pts = latin_hypercube(4, 1, seed).unwrap();
            let order: Vec<usize> = pts.iter().map(|p| (p[0] * 4.0) as usize).collect();
            *counts.entry(order).or_insert(0u64) += 1;
        }
        assert_eq!(counts.len(), 24);
        let expected = trials as f64 / 24.0;
        let chi2: f64 = counts
            .values()
            .map(|&c| (c as f64 - expected).powi(2) / expected)
            .sum();
        assert!(chi2 < 49.73, "{chi2}");
    }

    /// Lemire's bounded integers are uniform also for a bound that does not divide 2⁶⁴.
    #[test]
    fn bounded_integers_are_uniform() {
        let mut g = SplitMix64::new(3);
        let n = 7u64;
        let draws = 70_000;
        let mut counts = [0u64; 7];
        for _ in 0..draws {
            let k = below(&mut g, n);
            assert!(k < n);
            counts[k as usize] += 1;
        }
        let expected = draws as f64 / n as f64;
        let chi2: f64 = counts
            .iter()
            .map(|&c| (c as f64 - expected).powi(2) / expected)
            .sum();
        assert!(chi2 < 22.46, "{chi2} {counts:?}"); // 99.9 % point of chi-square with 6 dof
        assert_eq!(below(&mut g, 1), 0);
    }

    /// The first 8 points in dimensions 1 to 21, times 8, from
    /// `scipy.stats.qmc.Sobol(d=21, scramble=False).random_base2(3)` (scipy 1.17.1).
    const SCIPY_FIRST_8_TIMES_8: [[u8; 21]; 8] = [
        [0; 21],
        [4; 21],
        [
            6, 2, 2, 2, 6, 6, 2, 6, 6, 6, 6, 6, 2, 2, 6, 2, 6, 2, 6, 2, 2,
        ],
        [
            2, 6, 6, 6, 2, 2, 6, 2, 2, 2, 2, 2, 6, 6, 2, 6, 2, 6, 2, 6, 6,
        ],
        [
            3, 3, 5, 7, 3, 1, 3, 7, 7, 5, 7, 3, 3, 5, 3, 7, 3, 7, 7, 1, 1,
        ],
        [
            7, 7, 1, 3, 7, 5, 7, 3, 3, 1, 3, 7, 7, 1, 7, 3, 7, 3, 3, 5, 5,
        ],
        [
            5, 1, 7, 5, 5, 7, 1, 1, 1, 3, 1, 5, 1, 7, 5, 5, 5, 5, 1, 3, 3,
        ],
        [
            1, 5, 3, 1, 1, 3, 5, 5, 5, 7, 5, 1, 5, 3, 1, 1, 1, 1, 5, 7, 7,
        ],
    ];

    /// Points 5, 100, 511, 777, 1000 and 1023 in dimensions 1, 2, 3, 7, 10, 21, 22, 50, 64,
    /// 99 and 100, times 1024, from `scipy.stats.qmc.Sobol(d=100, scramble=False)
    /// .random_base2(10)` (scipy 1.17.1). Dimension 100 (s = 9) at points ≥ 512 uses a
    /// direction number made by the recurrence.
    const SCIPY_DIMS: [usize; 11] = [1, 2, 3, 7, 10, 21, 22, 50, 64, 99, 100];
    const SCIPY_LATER_TIMES_1024: [(usize, [u16; 11]); 6] = [
        (5, [896, 896, 128, 896, 128, 640, 640, 896, 640, 896, 384]),
        (100, [424, 264, 792, 24, 712, 776, 408, 680, 664, 888, 904]),
        (511, [2, 514, 418, 762, 206, 678, 802, 14, 514, 958, 434]),
        (777, [709, 959, 167, 195, 331, 243, 279, 975, 437, 87, 523]),
        (1000, [225, 99, 531, 47, 71, 535, 563, 491, 457, 835, 191]),
        (1023, [1, 771, 627, 143, 871, 887, 19, 843, 41, 995, 543]),
    ];

    #[test]
    fn sobol_points_equal_scipys() {
        let pts = sobol(8, 21).unwrap();
        for (p, want) in pts.iter().zip(&SCIPY_FIRST_8_TIMES_8) {
            let got: Vec<f64> = p.iter().map(|x| x * 8.0).collect();
            let want: Vec<f64> = want.iter().map(|&w| f64::from(w)).collect();
            assert_eq!(got, want);
        }
        let pts = sobol(1024, 100).unwrap();
        for (i, row) in SCIPY_LATER_TIMES_1024 {
            for (&d, &want) in SCIPY_DIMS.iter().zip(&row) {
                assert_eq!(
                    pts[i][d - 1] * 1024.0,
                    f64::from(want),
                    "point {i}, dimension {d}"
                );
            }
        }
    }

    /// In one dimension the first 2^m points are exactly the multiples of 2^−m, each once.
    #[test]
    fn sobol_first_dimension_is_a_permutation_of_the_dyadic_grid() {
        let pts = sobol(1 << 12, 1).unwrap();
        for m in 0..=12 {
            let n = 1usize << m;
            let mut k: Vec<usize> = pts[..n]
                .iter()
                .map(|p| {
                    let scaled = p[0] * n as f64;
                    assert_eq!(scaled.fract(), 0.0, "{} is not a multiple of 2^-{m}", p[0]);
                    scaled as usize
                })
                .collect();
            k.sort_unstable();
            assert_eq!(k, (0..n).collect::<Vec<_>>(), "m = {m}");
        }
    }

    /// Every coordinate of Sobol's sequence is a (0, 1)-sequence: each block of 2^m points
    /// starting at a multiple of 2^m puts exactly one point in each dyadic interval
    /// [k/2^m, (k + 1)/2^m), in every one of the embedded dimensions.
    #[test]
    fn sobol_coordinates_are_nets_in_every_dimension() {
        let dims = SOBOL_MAX_DIMENSIONS;
        let pts = sobol(1 << 10, dims).unwrap();
        for m in [1, 3, 5, 10] {
            let n = 1usize << m;
            for block in pts.chunks(n) {
                for d in 0..dims {
                    let mut seen = vec![false; n];
                    for p in block {
                        let k = (p[d] * n as f64) as usize;
                        assert!(
                            !seen[k],
                            "m = {m}, dimension {}: two points in interval {k}",
                            d + 1
                        );
                        seen[k] = true;
                    }
                }
            }
        }
    }

    /// Dimensions 1 and 2 together form a (0, m, 2)-net: for every split m = m₁ + m₂, each
    /// box [a/2^m₁, (a + 1)/2^m₁) × [b/2^m₂, (b + 1)/2^m₂) holds exactly one of the first 2^m
    /// points.
    #[test]
    fn sobol_first_two_dimensions_form_a_two_dimensional_net() {
        let m = 8;
        let pts = sobol(1 << m, 2).unwrap();
        for m1 in 0..=m {
            let m2 = m - m1;
            let mut seen = vec![false; 1 << m];
            for p in &pts {
                let a = (p[0] * (1u64 << m1) as f64) as usize;
                let b = (p[1] * (1u64 << m2) as f64) as usize;
                let cell = (a << m2) | b;
                assert!(!seen[cell], "m1 = {m1}: box ({a}, {b}) twice");
                seen[cell] = true;
            }
        }
    }

    #[test]
    fn sobol_size_limits() {
        assert_eq!(
            sobol(4, SOBOL_MAX_DIMENSIONS + 1),
            Err(DesignError::SobolDimensions {
                dims: SOBOL_MAX_DIMENSIONS + 1,
                max: SOBOL_MAX_DIMENSIONS
            })
        );
        const { assert!(SOBOL_MAX_DIMENSIONS >= 21) };
        assert!(sobol(0, 5).unwrap().is_empty());
        assert_eq!(sobol(3, 0).unwrap(), vec![Vec::<f64>::new(); 3]);
        assert!(matches!(
            random_unit(MAX_POINTS + 1, 1, 0),
            Err(DesignError::TooManyPoints { .. })
        ));
        assert!(matches!(
            latin_hypercube(MAX_POINTS, 20, 0),
            Err(DesignError::TooManyCoordinates { .. })
        ));
    }
}
