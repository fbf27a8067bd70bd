//! [`Avx512x8`]: eight f64 lanes in one AVX-512 register, every operation one AVX-512F
//! instruction, for kernels that [`Isa::run_lanes`](crate::Isa::run_lanes) runs on a processor
//! with AVX-512F (the counterpart of `crate::avx2`, whose notes apply: exactly rounded
//! operations, no fused multiply–add, so every lane keeps the bits of the `f64` arithmetic).
//!
//! The type is private to the crate: a value exists only inside a kernel that `run_lanes`
//! started after finding AVX-512F on the processor, which is what makes its intrinsics sound.

#![allow(unsafe_code)]

use crate::lane::{impl_through_array, Lane};
use core::arch::x86_64::{
    __m512d, __mmask8, _mm512_abs_pd, _mm512_add_pd, _mm512_and_si512, _mm512_andnot_si512,
    _mm512_castpd_si512, _mm512_castsi512_pd, _mm512_cmp_pd_mask, _mm512_div_pd, _mm512_loadu_pd,
    _mm512_mask_blend_pd, _mm512_mul_pd, _mm512_or_si512, _mm512_set1_epi64, _mm512_set1_pd,
    _mm512_setzero_pd, _mm512_slli_epi64, _mm512_sqrt_pd, _mm512_storeu_pd, _mm512_sub_pd,
    _mm512_xor_si512, _CMP_EQ_OQ, _CMP_LE_OQ, _CMP_LT_OQ,
};
use core::ops::{Add, Div, Mul, Neg, Sub};

/// Eight f64 lanes in one register.
#[derive(Clone, Copy)]
pub(crate) struct Avx512x8(__m512d);

/// A per-lane condition of [`Avx512x8`]: bit l set where it holds in lane l.
#[derive(Clone, Copy, Default, PartialEq)]
pub(crate) struct Avx512Mask(__mmask8);

// Every intrinsic below needs AVX-512F. SAFETY (for each `unsafe` block of this module): an
// `Avx512x8` is made only inside `Isa::run_lanes`'s AVX-512 arm, which runs only on a
// processor with AVX-512F (see the module docs); loads and stores go through arrays of eight.

/// The sign bit of every lane.
const SIGN: i64 = i64::MIN;

impl Avx512x8 {
    /// The lanes, first to last.
    #[inline(always)]
    pub(crate) fn to_array(self) -> [f64; 8] {
        let mut out = [0.0; 8];
        unsafe { _mm512_storeu_pd(out.as_mut_ptr(), self.0) };
        out
    }

    /// The lanes `lanes`.
    #[inline(always)]
    pub(crate) fn from_array(lanes: [f64; 8]) -> Self {
        unsafe { Self(_mm512_loadu_pd(lanes.as_ptr())) }
    }

    /// The lanes' bits through the integer operation `f` with every lane's sign bit.
    #[inline(always)]
    fn with_sign_bits(
        self,
        f: impl Fn(
            core::arch::x86_64::__m512i,
            core::arch::x86_64::__m512i,
        ) -> core::arch::x86_64::__m512i,
    ) -> Self {
        unsafe {
            Self(_mm512_castsi512_pd(f(
                _mm512_set1_epi64(SIGN),
                _mm512_castpd_si512(self.0),
            )))
        }
    }
}

impl Default for Avx512x8 {
    #[inline(always)]
    fn default() -> Self {
        unsafe { Self(_mm512_setzero_pd()) }
    }
}

impl_through_array!(Avx512x8, "Avx512x8");

impl core::fmt::Debug for Avx512Mask {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "Avx512Mask({:08b})", self.0)
    }
}

macro_rules! avx512_op {
    ($trait:ident, $method:ident, $intrinsic:ident) => {
        impl $trait for Avx512x8 {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                unsafe { Self($intrinsic(self.0, other.0)) }
            }
        }
    };
}

avx512_op!(Add, add, _mm512_add_pd);
avx512_op!(Sub, sub, _mm512_sub_pd);
avx512_op!(Mul, mul, _mm512_mul_pd);
avx512_op!(Div, div, _mm512_div_pd);

impl Neg for Avx512x8 {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        // The sign bit flipped, as f64's negation does (NaN payloads included).
        self.with_sign_bits(|sign, bits| unsafe { _mm512_xor_si512(sign, bits) })
    }
}

/// 2⁵² + 1023: see [`Lane::pow2i`].
const POW2_BIAS: f64 = 4_503_599_627_371_519.0;

impl Lane for Avx512x8 {
    type Mask = Avx512Mask;
    type Array = [f64; 8];

    #[inline(always)]
    fn splat(v: f64) -> Self {
        unsafe { Self(_mm512_set1_pd(v)) }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        unsafe { Self(_mm512_abs_pd(self.0)) }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        unsafe { Self(_mm512_sqrt_pd(self.0)) }
    }
    #[inline(always)]
    fn lt(self, other: Self) -> Avx512Mask {
        unsafe { Avx512Mask(_mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, other.0)) }
    }
    #[inline(always)]
    fn le(self, other: Self) -> Avx512Mask {
        unsafe { Avx512Mask(_mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.0, other.0)) }
    }
    #[inline(always)]
    fn eq(self, other: Self) -> Avx512Mask {
        unsafe { Avx512Mask(_mm512_cmp_pd_mask::<_CMP_EQ_OQ>(self.0, other.0)) }
    }
    #[inline(always)]
    fn or(a: Avx512Mask, b: Avx512Mask) -> Avx512Mask {
        Avx512Mask(a.0 | b.0)
    }
    #[inline(always)]
    fn and(a: Avx512Mask, b: Avx512Mask) -> Avx512Mask {
        Avx512Mask(a.0 & b.0)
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
    fn none(mask: Avx512Mask) -> bool {
        mask.0 == 0
    }
    #[inline(always)]
    fn all(mask: Avx512Mask) -> bool {
        mask.0 == 0xff
    }
    #[inline(always)]
    fn select(mask: Avx512Mask, if_true: Self, if_false: Self) -> Self {
        unsafe { Self(_mm512_mask_blend_pd(mask.0, if_false.0, if_true.0)) }
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        unsafe {
            let bit = _mm512_set1_epi64(SIGN);
            let magnitude = _mm512_andnot_si512(bit, _mm512_castpd_si512(self.0));
            let sign = _mm512_and_si512(bit, _mm512_castpd_si512(sign.0));
            Self(_mm512_castsi512_pd(_mm512_or_si512(magnitude, sign)))
        }
    }
    #[inline(always)]
    fn pow2i(k: Self) -> Self {
        // As the f64 impl: k + 1023 sits in the low mantissa bits of (k + 2⁵² + 1023);
        // shifting it into the exponent field leaves the bits of 2^k.
        let biased = k + Self::splat(POW2_BIAS);
        unsafe {
            Self(_mm512_castsi512_pd(_mm512_slli_epi64::<52>(
                _mm512_castpd_si512(biased.0),
            )))
        }
    }
}
