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

use crate::array::Lanes8;
use crate::lane::Lane;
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

impl core::fmt::Debug for Avx2x8 {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        Lanes8(self.to_array()).fmt(f)
    }
}

impl core::fmt::Debug for Avx2Mask {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "Avx2Mask({:08b})", self.bits())
    }
}

impl PartialEq for Avx2x8 {
    fn eq(&self, other: &Self) -> bool {
        self.to_array() == other.to_array()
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
    #[inline]
    fn map2(self, f: impl Fn(f64) -> (f64, f64)) -> (Self, Self) {
        let pairs = self.to_array().map(f);
        (
            Self::from_array(pairs.map(|p| p.0)),
            Self::from_array(pairs.map(|p| p.1)),
        )
    }
}

#[cfg(test)]
mod tests {
    use crate::{relane, relane_mask, Isa, Lane, LaneKernel, Lanes8, Real};

    /// Inputs with the awkward cases beside ordinary values: signed zeros, infinities, NaN,
    /// subnormals, ties for rounding, huge and tiny magnitudes.
    fn inputs() -> Vec<[f64; 8]> {
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.5,
            2.5,
            -2.5,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MIN_POSITIVE / 4.0,
            1e300,
            -1e-300,
            0.5,
            3.0,
            -7.25,
            1e7,
        ];
        let mut state = 7u64;
        let mut ordinary = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 40.0
        };
        let mut all: Vec<f64> = special.to_vec();
        all.extend((0..4000).map(|_| ordinary()));
        // Every special value against every other: both orders, in every lane position.
        for (i, &a) in special.iter().enumerate() {
            for &b in &special[i..] {
                all.extend([a, b, b, a, a, b, ordinary(), b]);
            }
        }
        all.chunks_exact(8)
            .map(|c| core::array::from_fn(|i| c[i]))
            .collect()
    }

    /// Every [`crate::Lane`] operation and [`Real`] function of the kernels, on pairs of
    /// inputs, as bits.
    struct EveryOperation<'a>(&'a [[f64; 8]]);

    impl LaneKernel for EveryOperation<'_> {
        type Output = Vec<[u64; 8]>;
        fn compute<L: Real<Array = [f64; 8]>>(self) -> Vec<[u64; 8]> {
            let mut out = Vec::new();
            let mut keep = |v: L| out.push(v.to_lanes().map(f64::to_bits));
            for pair in self.0.windows(2) {
                let (a, b) = (L::from_lanes(pair[0]), L::from_lanes(pair[1]));
                let one = L::splat(1.0);
                for v in [a + b, a - b, a * b, a / b, -a, a.abs(), a.sqrt()] {
                    keep(v);
                }
                for mask in [a.lt(b), a.le(b), a.eq(b), L::or(a.lt(b), a.eq(b))] {
                    keep(L::select(mask, one, -one));
                    keep(L::select(L::and(mask, b.lt(a)), a, b));
                    keep(L::splat(f64::from(u8::from(L::none(mask)))));
                    keep(L::splat(f64::from(u8::from(L::all(mask)))));
                }
                keep(a.copysign(b));
                keep(L::pow2i(crate::lane::round_half_even(
                    (a * L::splat(25.0)).clamp(L::splat(-1022.0), L::splat(1023.0)),
                )));
                for v in [
                    a.max(b),
                    a.min(b),
                    a.clamp(-one, one),
                    a.round(),
                    a.powf(2.5),
                ] {
                    keep(v);
                }
                let (s, c) = a.sin_cos();
                for v in [s, c, a.exp(), a.tanh(), (a * L::splat(0.05)).asin()] {
                    keep(v);
                }
                let (ms, mc) = a.map2(f64::sin_cos);
                keep(ms);
                keep(mc);
                // Values and masks moved in from `Lanes8` and back out to it.
                let (a8, b8) = (Lanes8(pair[0]), Lanes8(pair[1]));
                let moved = relane_mask::<Lanes8, L>(a8.lt(b8));
                let own = L::select(a.lt(b), one, -one).to_lanes();
                assert_eq!(L::select(moved, one, -one).to_lanes(), own, "{pair:?}");
                let back = relane_mask::<L, Lanes8>(a.le(b));
                let own = L::select(a.le(b), a, b).to_lanes().map(f64::to_bits);
                let there = Lanes8::select(back, a8, relane(b)).0.map(f64::to_bits);
                assert_eq!(there, own, "{pair:?}");
            }
            out
        }
    }

    /// Every operation gives the same bits on every instruction set this processor has (AVX2
    /// through `Avx2x8`, the others through `Lanes8`), special values included.
    #[test]
    fn every_operation_gives_the_same_bits_on_every_instruction_set() {
        let inputs = inputs();
        let baseline = Isa::Baseline.run_lanes(EveryOperation(&inputs));
        assert!(baseline.len() > 20_000);
        for isa in Isa::available() {
            let got = isa.run_lanes(EveryOperation(&inputs));
            assert_eq!(got.len(), baseline.len());
            for (i, (g, b)) in got.iter().zip(&baseline).enumerate() {
                // NaN's payload may differ between instruction sets; every other bit may not.
                let same = g.iter().zip(b).all(|(&x, &y)| {
                    x == y || (f64::from_bits(x).is_nan() && f64::from_bits(y).is_nan())
                });
                assert!(same, "{isa:?}, result {i}: {g:x?} against {b:x?}");
            }
        }
    }
}
