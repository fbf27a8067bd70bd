//! [`Avx2x8`]: eight f64 lanes in two AVX registers, every operation one AVX2 instruction per
//! register, for kernels that [`Isa::run_lanes`](crate::Isa::run_lanes) runs on a processor with
//! AVX2.
//!
//! [`Lanes8`](crate::Lanes8) leaves vectorising to the compiler, which in long kernels keeps a
//! part of the lanes in scalar registers (measured in the point-mass RK4: more scalar
//! arithmetic instructions than vector ones, docs/performance.md). Here every operation is
//! the intrinsic itself. Each is exactly rounded IEEE-754 (no fused multiply–add), so every
//! lane keeps the bits of the `f64` arithmetic and of `Lanes8`.
//!
//! The type is private to the crate: a value exists only inside a kernel that `run_lanes`
//! started after finding AVX2 on the processor, which is what makes its intrinsics sound.

#![allow(unsafe_code)]

use crate::lane::{impl_through_array, Lane};
use core::arch::x86_64::{
    __m256d, _mm256_add_pd, _mm256_and_pd, _mm256_andnot_pd, _mm256_blendv_pd, _mm256_castpd_si256,
    _mm256_castsi256_pd, _mm256_cmp_pd, _mm256_div_pd, _mm256_loadu_pd, _mm256_movemask_pd,
    _mm256_mul_pd, _mm256_or_pd, _mm256_set1_pd, _mm256_setzero_pd, _mm256_slli_epi64,
    _mm256_sqrt_pd, _mm256_storeu_pd, _mm256_sub_pd, _mm256_xor_pd, _CMP_EQ_OQ, _CMP_LE_OQ,
    _CMP_LT_OQ,
};
use core::ops::{Add, Div, Mul, Neg, Sub};

/// Eight f64 lanes: `lanes[0..4]` in the first register, `lanes[4..8]` in the second.
#[derive(Clone, Copy)]
pub(crate) struct Avx2x8([__m256d; 2]);

/// A per-lane condition of [`Avx2x8`]: all bits set where it holds, none where it does not.
#[derive(Clone, Copy)]
pub(crate) struct Avx2Mask([__m256d; 2]);

// Every intrinsic below needs AVX or AVX2. SAFETY (for each `unsafe` block of this module): an
// `Avx2x8` or `Avx2Mask` is made only inside `Isa::run_lanes`'s AVX2 arm, which runs only on a
// processor with AVX2 (see the module docs); loads and stores go through arrays of the right
// length.

impl Avx2x8 {
    /// Both registers through `f`.
    #[inline(always)]
    fn map(self, f: impl Fn(__m256d) -> __m256d) -> Self {
        Self([f(self.0[0]), f(self.0[1])])
    }

    /// Register by register through `f`.
    #[inline(always)]
    fn zip(self, other: Self, f: impl Fn(__m256d, __m256d) -> __m256d) -> Self {
        Self([f(self.0[0], other.0[0]), f(self.0[1], other.0[1])])
    }

    /// The lanes, first to last.
    #[inline(always)]
    pub(crate) fn to_array(self) -> [f64; 8] {
        let mut out = [0.0; 8];
        let (lo, hi) = out.split_at_mut(4);
        unsafe {
            _mm256_storeu_pd(lo.as_mut_ptr(), self.0[0]);
            _mm256_storeu_pd(hi.as_mut_ptr(), self.0[1]);
        }
        out
    }

    /// The lanes `lanes`.
    #[inline(always)]
    pub(crate) fn from_array(lanes: [f64; 8]) -> Self {
        unsafe {
            Self([
                _mm256_loadu_pd(lanes.as_ptr()),
                _mm256_loadu_pd(lanes[4..].as_ptr()),
            ])
        }
    }

    #[inline(always)]
    fn compare<const OP: i32>(self, other: Self) -> Avx2Mask {
        unsafe {
            Avx2Mask([
                _mm256_cmp_pd::<OP>(self.0[0], other.0[0]),
                _mm256_cmp_pd::<OP>(self.0[1], other.0[1]),
            ])
        }
    }
}

impl Avx2Mask {
    #[inline(always)]
    fn zip(self, other: Self, f: impl Fn(__m256d, __m256d) -> __m256d) -> Self {
        Self([f(self.0[0], other.0[0]), f(self.0[1], other.0[1])])
    }

    /// One bit per lane, lane 0 the lowest.
    #[inline(always)]
    fn bits(self) -> i32 {
        unsafe { _mm256_movemask_pd(self.0[0]) | (_mm256_movemask_pd(self.0[1]) << 4) }
    }
}

impl Default for Avx2x8 {
    #[inline(always)]
    fn default() -> Self {
        unsafe { Self([_mm256_setzero_pd(); 2]) }
    }
}

impl Default for Avx2Mask {
    #[inline(always)]
    fn default() -> Self {
        unsafe { Self([_mm256_setzero_pd(); 2]) }
    }
}

impl_through_array!(Avx2x8, "Avx2x8");

impl core::fmt::Debug for Avx2Mask {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "Avx2Mask({:08b})", self.bits())
    }
}

impl PartialEq for Avx2Mask {
    fn eq(&self, other: &Self) -> bool {
        self.bits() == other.bits()
    }
}

macro_rules! avx2_op {
    ($trait:ident, $method:ident, $intrinsic:ident) => {
        impl $trait for Avx2x8 {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                self.zip(other, |a, b| unsafe { $intrinsic(a, b) })
            }
        }
    };
}

avx2_op!(Add, add, _mm256_add_pd);
avx2_op!(Sub, sub, _mm256_sub_pd);
avx2_op!(Mul, mul, _mm256_mul_pd);
avx2_op!(Div, div, _mm256_div_pd);

impl Neg for Avx2x8 {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        // The sign bit flipped, as f64's negation does (NaN payloads included).
        self.map(|a| unsafe { _mm256_xor_pd(a, _mm256_set1_pd(-0.0)) })
    }
}

/// 2⁵² + 1023: see [`Lane::pow2i`].
const POW2_BIAS: f64 = 4_503_599_627_371_519.0;

impl Lane for Avx2x8 {
    type Mask = Avx2Mask;
    type Array = [f64; 8];

    #[inline(always)]
    fn splat(v: f64) -> Self {
        unsafe { Self([_mm256_set1_pd(v); 2]) }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(|a| unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), a) })
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(|a| unsafe { _mm256_sqrt_pd(a) })
    }
    #[inline(always)]
    fn lt(self, other: Self) -> Avx2Mask {
        self.compare::<_CMP_LT_OQ>(other)
    }
    #[inline(always)]
    fn le(self, other: Self) -> Avx2Mask {
        self.compare::<_CMP_LE_OQ>(other)
    }
    #[inline(always)]
    fn eq(self, other: Self) -> Avx2Mask {
        self.compare::<_CMP_EQ_OQ>(other)
    }
    #[inline(always)]
    fn or(a: Avx2Mask, b: Avx2Mask) -> Avx2Mask {
        a.zip(b, |x, y| unsafe { _mm256_or_pd(x, y) })
    }
    #[inline(always)]
    fn and(a: Avx2Mask, b: Avx2Mask) -> Avx2Mask {
        a.zip(b, |x, y| unsafe { _mm256_and_pd(x, y) })
    }
    #[inline(always)]
    fn to_lanes(self) -> [f64; 8] {
        self.to_array()
    }
    #[inline(always)]
    fn from_lanes(lanes: [f64; 8]) -> Self {
        Self::from_array(lanes)
    }
    #[inline(always)]
    fn none(mask: Avx2Mask) -> bool {
        mask.bits() == 0
    }
    #[inline(always)]
    fn all(mask: Avx2Mask) -> bool {
        mask.bits() == 0xff
    }
    #[inline(always)]
    fn select(mask: Avx2Mask, if_true: Self, if_false: Self) -> Self {
        unsafe {
            Self([
                _mm256_blendv_pd(if_false.0[0], if_true.0[0], mask.0[0]),
                _mm256_blendv_pd(if_false.0[1], if_true.0[1], mask.0[1]),
            ])
        }
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        self.zip(sign, |m, s| unsafe {
            let bit = _mm256_set1_pd(-0.0);
            _mm256_or_pd(_mm256_andnot_pd(bit, m), _mm256_and_pd(bit, s))
        })
    }
    #[inline(always)]
    fn pow2i(k: Self) -> Self {
        // As the f64 impl: k + 1023 sits in the low mantissa bits of (k + 2⁵² + 1023);
        // shifting it into the exponent field leaves the bits of 2^k.
        (k + Self::splat(POW2_BIAS)).map(|a| unsafe {
            _mm256_castsi256_pd(_mm256_slli_epi64::<52>(_mm256_castpd_si256(a)))
        })
    }
}
