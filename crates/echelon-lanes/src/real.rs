//! [`Real`]: a [`Lane`] with the functions a control law needs, so that the law can be written
//! once for one agent (`f64`, exact) and for several at a time ([`F64x4`], [`Lanes8`]: fast).

use crate::array::Lanes8;
use crate::fast;
use crate::lane::{round_half_even, F64x4, Lane};

/// The numbers a law is written over. For `f64` every function is Rust's (the platform's
/// libm, and `f64::max`/`min`/`clamp`), so a law instantiated for `f64` gives exactly the bits
/// it gave before it was generic: the exact arithmetic. For [`F64x4`] and [`Lanes8`] they are the
/// [`crate::fast`] functions and lane-wise selects with `f64`'s semantics (a NaN operand of
/// `max`/`min` gives the other one): the fast arithmetic, several agents per call.
pub trait Real: Lane {
    /// sin x.
    fn sin(self) -> Self;
    /// cos x.
    fn cos(self) -> Self;
    /// (sin x, cos x).
    fn sin_cos(self) -> (Self, Self);
    /// asin x.
    fn asin(self) -> Self;
    /// e^x.
    fn exp(self) -> Self;
    /// tanh x.
    fn tanh(self) -> Self;
    /// The larger of the two; the other one where one is NaN.
    fn max(self, other: Self) -> Self;
    /// The smaller of the two; the other one where one is NaN.
    fn min(self, other: Self) -> Self;
    /// `self` limited to [lo, hi] (lo ≤ hi); NaN stays NaN.
    fn clamp(self, lo: Self, hi: Self) -> Self;
    /// The nearest integer, ties away from zero (`f64::round`); for lanes exact for
    /// |x| < 2⁵¹, which every angle the law rounds is.
    fn round(self) -> Self;
    /// x^a for x ≥ 0. libm's `pow` for `f64` and, lane by lane, for lanes too (there is no fast
    /// version yet): the same bits either way, deterministic, but as fast as one call per lane.
    fn powf(self, a: f64) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn sin(self) -> Self {
        f64::sin(self)
    }
    #[inline(always)]
    fn cos(self) -> Self {
        f64::cos(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn asin(self) -> Self {
        f64::asin(self)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline(always)]
    fn tanh(self) -> Self {
        f64::tanh(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        f64::min(self, other)
    }
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        f64::clamp(self, lo, hi)
    }
    #[inline(always)]
    fn round(self) -> Self {
        f64::round(self)
    }
    #[inline(always)]
    fn powf(self, a: f64) -> Self {
        f64::powf(self, a)
    }
}

/// The [`Real`] impl of a `wide` vector: the fast functions, and `f64`'s semantics for the
/// selects.
macro_rules! vector_real {
    ($t:ty) => {
        impl Real for $t {
            #[inline(always)]
            fn sin(self) -> Self {
                fast::sin(self)
            }
            #[inline(always)]
            fn cos(self) -> Self {
                fast::cos(self)
            }
            #[inline(always)]
            fn sin_cos(self) -> (Self, Self) {
                fast::sin_cos(self)
            }
            #[inline(always)]
            fn asin(self) -> Self {
                fast::asin(self)
            }
            #[inline(always)]
            fn exp(self) -> Self {
                fast::exp(self)
            }
            #[inline(always)]
            fn tanh(self) -> Self {
                fast::tanh(self)
            }
            #[inline(always)]
            fn max(self, other: Self) -> Self {
                let larger = Self::select(self.lt(other), other, self);
                Self::select(self.eq(self), larger, other)
            }
            #[inline(always)]
            fn min(self, other: Self) -> Self {
                let smaller = Self::select(other.lt(self), other, self);
                Self::select(self.eq(self), smaller, other)
            }
            #[inline(always)]
            fn clamp(self, lo: Self, hi: Self) -> Self {
                let x = Self::select(self.lt(lo), lo, self);
                Self::select(hi.lt(x), hi, x)
            }
            #[inline(always)]
            fn round(self) -> Self {
                // Ties to even, then a tie that went towards zero moves one away from it: exact
                // operations only, so every instruction set gives f64::round's bits.
                let magnitude = self.abs();
                let even = round_half_even(magnitude);
                let half = Self::splat(0.5);
                let tie_down = Self::and((magnitude - even).eq(half), even.lt(magnitude));
                let away = Self::select(tie_down, even + Self::splat(1.0), even);
                away.copysign(self)
            }
            #[inline]
            fn powf(self, a: f64) -> Self {
                <$t>::from_array(self.to_array().map(|x| x.powf(a)))
            }
        }
    };
}

vector_real!(F64x4);
vector_real!(Lanes8);
#[cfg(target_arch = "x86_64")]
vector_real!(crate::avx2::Avx2x8);
#[cfg(target_arch = "x86_64")]
vector_real!(crate::avx512::Avx512x8);

#[cfg(test)]
mod tests {
    use super::*;

    /// The four-lane max, min and clamp agree with f64's lane by lane, NaN operands included
    /// (signed zeros aside, which f64's leave unspecified).
    #[test]
    fn lane_max_min_and_clamp_follow_f64() {
        let values = [
            -3.0,
            -0.5,
            0.25,
            1.0,
            7.5,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let same = |a: f64, b: f64| a == b || (a.is_nan() && b.is_nan());
        for &a in &values {
            for &b in &values {
                let (va, vb) = (F64x4::splat(a), F64x4::splat(b));
                assert!(
                    same(Real::max(va, vb).to_array()[0], a.max(b)),
                    "max {a} {b}"
                );
                assert!(
                    same(Real::min(va, vb).to_array()[0], a.min(b)),
                    "min {a} {b}"
                );
            }
            let c = Real::clamp(F64x4::splat(a), F64x4::splat(-1.0), F64x4::splat(2.0));
            assert!(same(c.to_array()[0], a.clamp(-1.0, 2.0)), "clamp {a}");
        }
    }

    /// The four-lane round is f64::round, ties and signed zeros included.
    #[test]
    fn lane_round_is_f64_round() {
        let mut values = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            2.5,
            -2.5,
            0.49999999999999994,
            1e15 + 0.5,
        ];
        for i in -400..400 {
            values.push(f64::from(i) * 0.25 + 1e-3 * f64::from(i % 7));
        }
        for x in values {
            let r = Real::round(F64x4::splat(x)).to_array()[3];
            assert_eq!(r.to_bits(), x.round().to_bits(), "{x}");
        }
    }

    /// f64's functions are Rust's own, bit for bit; vector lanes use the fast ones.
    #[test]
    fn f64_is_libm_and_lanes_are_the_fast_functions() {
        for i in 0..500 {
            let x = -5.0 + 0.02 * f64::from(i);
            assert_eq!(Real::sin_cos(x), x.sin_cos());
            assert_eq!(Real::tanh(x).to_bits(), x.tanh().to_bits());
            assert_eq!(Real::asin(x / 5.0).to_bits(), (x / 5.0).asin().to_bits());
            let v = F64x4::splat(x);
            assert_eq!(Real::exp(v).to_array()[2].to_bits(), fast::exp(x).to_bits());
            assert_eq!(Real::cos(v).to_array()[1].to_bits(), fast::cos(x).to_bits());
        }
    }
}
