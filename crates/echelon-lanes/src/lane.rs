//! The [`Lane`] trait: what the fast functions compute with, for one value or several at once.

use core::ops::{Add, Div, Mul, Neg, Sub};

/// Four f64 lanes (`wide::f64x4`: two SSE2 registers, or one AVX register when the build
/// enables AVX).
pub type F64x4 = wide::f64x4;

/// A number type the fast functions are written over: `f64`, or SIMD lanes of f64 where every
/// operation acts on each lane independently.
///
/// Every operation is exactly rounded IEEE-754 arithmetic (or exact, like `abs` and the
/// selects), so the same function gives the same bits on each lane of any implementation.
pub trait Lane:
    Copy
    + Default
    + core::fmt::Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// A per-lane condition: `bool` for `f64`, a lane mask for vectors.
    type Mask: Copy + Default + core::fmt::Debug + PartialEq;
    /// The lanes as an array of f64 (`[f64; 1]` for `f64`).
    type Array: Copy + Default + AsRef<[f64]> + AsMut<[f64]>;

    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// |x| per lane.
    fn abs(self) -> Self;
    /// √x per lane (exactly rounded).
    fn sqrt(self) -> Self;
    /// `self < other` per lane (false where either is NaN).
    fn lt(self, other: Self) -> Self::Mask;
    /// `self <= other` per lane (false where either is NaN).
    fn le(self, other: Self) -> Self::Mask;
    /// `self == other` per lane.
    fn eq(self, other: Self) -> Self::Mask;
    /// Either condition, per lane.
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Both conditions, per lane.
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// The lanes, first to last.
    fn to_lanes(self) -> Self::Array;
    /// The number whose lanes are `lanes`.
    fn from_lanes(lanes: Self::Array) -> Self;
    /// Neither condition holds in any lane (`!any(mask)`).
    fn none(mask: Self::Mask) -> bool;
    /// The condition holds in every lane.
    fn all(mask: Self::Mask) -> bool;
    /// `if mask { if_true } else { if_false }` per lane.
    fn select(mask: Self::Mask, if_true: Self, if_false: Self) -> Self;
    /// [`Lane::select`] computing only the side that some lane needs: for `f64` an ordinary
    /// `if`, for vectors both sides only when the lanes disagree.
    #[inline(always)]
    fn choose(
        mask: Self::Mask,
        if_true: impl FnOnce() -> Self,
        if_false: impl FnOnce() -> Self,
    ) -> Self {
        // Each side evaluated at one place only, so the compiler inlines it (and so compiles
        // it for the caller's instruction set, see `Isa::run`).
        let (all, none) = (Self::all(mask), Self::none(mask));
        let when_true = (!none).then(if_true);
        let when_false = (!all).then(if_false);
        match (when_true, when_false) {
            (Some(t), Some(f)) => Self::select(mask, t, f),
            (one, other) => one.or(other).unwrap_or_default(),
        }
    }
    /// The magnitude of `self` with the sign bit of `sign`, per lane.
    fn copysign(self, sign: Self) -> Self;
    /// 2^k per lane, for integral k in [−1022, 1023] (built from the exponent bits).
    fn pow2i(k: Self) -> Self;
    /// `f`, a function of two results, applied to every lane: the scalar fallback for inputs
    /// outside a fast path's range.
    #[inline]
    fn map2(self, f: impl Fn(f64) -> (f64, f64)) -> (Self, Self) {
        let (mut first, mut second) = (Self::Array::default(), Self::Array::default());
        let lanes = self.to_lanes();
        for (i, &x) in lanes.as_ref().iter().enumerate() {
            (first.as_mut()[i], second.as_mut()[i]) = f(x);
        }
        (Self::from_lanes(first), Self::from_lanes(second))
    }
}

/// [`Lane::choose`] with both sides written in place instead of passed as closures:
/// `choose!(L, mask, if_true, if_false)`. The same result, but the compiler always inlines the
/// sides (a closure used at several places may stay a call, compiled for the baseline
/// instruction set even where its caller was compiled for AVX2, see `Isa::run`). Each side may
/// be expanded twice; use it on the hot path.
#[macro_export]
macro_rules! choose {
    ($lane:ty, $mask:expr, $if_true:expr, $if_false:expr $(,)?) => {{
        let mask = $mask;
        if <$lane as $crate::Lane>::all(mask) {
            $if_true
        } else if <$lane as $crate::Lane>::none(mask) {
            $if_false
        } else {
            <$lane as $crate::Lane>::select(mask, $if_true, $if_false)
        }
    }};
}

/// The same lanes as another lane type of the same width: the value moves, no arithmetic (a
/// law's state kept in one lane type and computed on in another, e.g. inside a
/// [`crate::LaneKernel`]).
#[inline(always)]
pub fn relane<T: Lane, U: Lane<Array = T::Array>>(v: T) -> U {
    U::from_lanes(v.to_lanes())
}

/// The same per-lane condition as a mask of another lane type of the same width.
#[inline(always)]
pub fn relane_mask<T: Lane, U: Lane<Array = T::Array>>(mask: T::Mask) -> U::Mask {
    U::splat(0.0).lt(relane(T::select(mask, T::splat(1.0), T::splat(0.0))))
}

/// 1.5 · 2⁵²: adding and subtracting it rounds |x| < 2⁵¹ to the nearest integer (ties to
/// even) with two exactly rounded additions; see [`round_half_even`].
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// x rounded to the nearest integer, ties to even, for |x| < 2⁵¹: the same two additions on
/// every lane type (no rounding instruction whose availability depends on the SIMD level).
#[inline(always)]
pub fn round_half_even<L: Lane>(x: L) -> L {
    let r = L::splat(ROUNDER);
    (x + r) - r
}

impl Lane for f64 {
    type Mask = bool;
    type Array = [f64; 1];

    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn lt(self, other: Self) -> bool {
        self < other
    }
    #[inline(always)]
    fn le(self, other: Self) -> bool {
        self <= other
    }
    #[inline(always)]
    fn eq(self, other: Self) -> bool {
        self == other
    }
    #[inline(always)]
    fn or(a: bool, b: bool) -> bool {
        a | b
    }
    #[inline(always)]
    fn and(a: bool, b: bool) -> bool {
        a & b
    }
    #[inline(always)]
    fn to_lanes(self) -> [f64; 1] {
        [self]
    }
    #[inline(always)]
    fn from_lanes(lanes: [f64; 1]) -> Self {
        lanes[0]
    }
    #[inline(always)]
    fn none(mask: bool) -> bool {
        !mask
    }
    #[inline(always)]
    fn all(mask: bool) -> bool {
        mask
    }
    #[inline(always)]
    fn select(mask: bool, if_true: Self, if_false: Self) -> Self {
        if mask {
            if_true
        } else {
            if_false
        }
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        f64::copysign(self, sign)
    }
    #[inline(always)]
    fn pow2i(k: Self) -> Self {
        // k + 1023 sits in the low mantissa bits of (k + 2⁵² + 1023); shifting it into the
        // exponent field leaves the bits of 2^k.
        f64::from_bits((k + POW2_BIAS).to_bits() << 52)
    }
}

/// `Debug` and `PartialEq` of a lane type through its lanes as an array (its `to_array`), for
/// the types made of intrinsics, whose registers have neither.
macro_rules! impl_through_array {
    ($t:ty, $name:literal) => {
        impl core::fmt::Debug for $t {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.debug_tuple($name).field(&self.to_array()).finish()
            }
        }

        impl PartialEq for $t {
            fn eq(&self, other: &Self) -> bool {
                self.to_array() == other.to_array()
            }
        }
    };
}
#[cfg(target_arch = "x86_64")]
pub(crate) use impl_through_array;

/// 2⁵² + 1023: see [`Lane::pow2i`].
const POW2_BIAS: f64 = 4_503_599_627_371_519.0;

/// The [`Lane`] impl of a `wide` vector of `$n` f64 (every operation lane-wise, exactly
/// rounded, so each lane gives the bits of the `f64` impl).
macro_rules! vector_lane {
    ($t:ty, $n:literal) => {
        impl Lane for $t {
            type Mask = $t;
            type Array = [f64; $n];

            #[inline(always)]
            fn splat(v: f64) -> Self {
                <$t>::splat(v)
            }
            #[inline(always)]
            fn abs(self) -> Self {
                <$t>::abs(self)
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                <$t>::sqrt(self)
            }
            #[inline(always)]
            fn lt(self, other: Self) -> Self {
                self.simd_lt(other)
            }
            #[inline(always)]
            fn le(self, other: Self) -> Self {
                self.simd_le(other)
            }
            #[inline(always)]
            fn eq(self, other: Self) -> Self {
                self.simd_eq(other)
            }
            #[inline(always)]
            fn or(a: Self, b: Self) -> Self {
                a | b
            }
            #[inline(always)]
            fn and(a: Self, b: Self) -> Self {
                a & b
            }
            #[inline(always)]
            fn to_lanes(self) -> [f64; $n] {
                self.to_array()
            }
            #[inline(always)]
            fn from_lanes(lanes: [f64; $n]) -> Self {
                <$t>::from_array(lanes)
            }
            #[inline(always)]
            fn none(mask: Self) -> bool {
                mask.none()
            }
            #[inline(always)]
            fn all(mask: Self) -> bool {
                mask.all()
            }
            #[inline(always)]
            fn select(mask: Self, if_true: Self, if_false: Self) -> Self {
                mask.select(if_true, if_false)
            }
            #[inline(always)]
            fn copysign(self, sign: Self) -> Self {
                <$t>::copysign(self, sign)
            }
            #[inline(always)]
            fn pow2i(k: Self) -> Self {
                <$t>::from_bits((k + <$t>::splat(POW2_BIAS)).to_bits() << 52)
            }
        }
    };
}

vector_lane!(F64x4, 4);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_is_to_the_nearest_integer_with_ties_to_even() {
        for (x, r) in [
            (0.4, 0.0),
            (0.5, 0.0),
            (1.5, 2.0),
            (2.5, 2.0),
            (-2.5, -2.0),
            (-0.6, -1.0),
            (1e15 + 0.5, 1e15),
            (123456.7, 123457.0),
        ] {
            assert_eq!(round_half_even(x), r, "{x}");
            let v = round_half_even(F64x4::splat(x)).to_array();
            assert!(v.iter().all(|&y| y == r), "{x}: {v:?}");
        }
    }

    #[test]
    fn powers_of_two_are_exact_over_the_normal_range() {
        for k in -1022..=1023 {
            let expected = 2f64.powi(k);
            assert_eq!(f64::pow2i(k as f64), expected, "2^{k}");
            let v = F64x4::pow2i(F64x4::splat(k as f64)).to_array();
            assert!(v.iter().all(|&y| y == expected), "2^{k}: {v:?}");
        }
    }

    #[test]
    fn masks_select_per_lane() {
        let a = F64x4::from_array([1.0, -2.0, f64::NAN, 4.0]);
        let zero = F64x4::splat(0.0);
        let picked = F64x4::select(a.lt(zero), F64x4::splat(10.0), a).to_array();
        assert_eq!(picked[0], 1.0);
        assert_eq!(picked[1], 10.0);
        assert!(picked[2].is_nan(), "NaN < 0 is false");
        assert_eq!(picked[3], 4.0);
        assert!(!F64x4::none(a.lt(zero)));
        assert!(F64x4::none(a.lt(F64x4::splat(-5.0))));
        assert_eq!(
            F64x4::splat(3.0).copysign(a).to_array()[1],
            -3.0,
            "the sign comes from the second argument"
        );
    }
}
