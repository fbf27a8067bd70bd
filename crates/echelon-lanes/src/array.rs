//! [`Lanes8`]: eight f64 lanes as a plain array, every operation written out lane by lane.
//!
//! `wide`'s vectors pick their instructions when `wide` is compiled (SSE2 pairs in a build for
//! the x86-64 baseline), so code that uses them runs SSE2 even inside a function compiled for
//! AVX2. These operations are vectorised by the compiler for the function they are inlined into:
//! SSE2 in a baseline function, AVX2 or AVX-512 in one compiled with `#[target_feature]`. That
//! lets one build choose the instruction set at run time (`echelon-control`'s lane
//! controllers do), while every lane keeps the bits of the `f64` arithmetic: each operation is
//! exactly rounded IEEE-754 (no fused multiply–add), whatever registers carry it.
//!
//! Written by hand because no crate on stable Rust gives fixed-width vectors whose instruction
//! set follows the caller's target features (`core::simd` is unstable; `wide`, `simba` and
//! `pulp`'s fixed types are bound to a compile-time or explicitly dispatched instruction set).

use crate::lane::Lane;
use core::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

/// Lanes of a [`Lanes8`].
const N: usize = 8;

/// Eight f64, one per lane (aligned to a cache line: one AVX-512 register, two AVX or four SSE2
/// ones).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[repr(C, align(32))]
pub struct Lanes8(pub [f64; N]);

/// A per-lane condition of [`Lanes8`]: all bits set where it holds, none where it does not.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct Mask8([u64; N]);

impl Lanes8 {
    /// Its number of lanes.
    pub const LANES: usize = N;

    /// Every lane `v`.
    #[inline(always)]
    pub fn splat(v: f64) -> Self {
        Self([v; N])
    }

    /// The number whose lanes are `lanes`.
    #[inline(always)]
    pub fn from_array(lanes: [f64; N]) -> Self {
        Self(lanes)
    }

    /// The lanes, first to last.
    #[inline(always)]
    pub fn to_array(self) -> [f64; N] {
        self.0
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Self(each(|i| f(self.0[i])))
    }

    #[inline(always)]
    fn zip(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Self(each(|i| f(self.0[i], other.0[i])))
    }

    #[inline(always)]
    fn compare(self, other: Self, f: impl Fn(f64, f64) -> bool) -> Mask8 {
        Mask8(each(|i| (f(self.0[i], other.0[i]) as u64).wrapping_neg()))
    }
}

/// `[f(0), f(1), …, f(7)]`, written out: straight-line code, which the compiler turns into
/// vector instructions. (With a loop over the array it kept the lanes in memory: sin_cos and
/// exp about 1.5× slower under AVX2, measured in a scratch benchmark.)
#[inline(always)]
fn each<R>(f: impl Fn(usize) -> R) -> [R; N] {
    [f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7)]
}

impl Mask8 {
    #[inline(always)]
    fn zip(self, other: Self, f: impl Fn(u64, u64) -> u64) -> Self {
        Self(each(|i| f(self.0[i], other.0[i])))
    }

    /// The lanes' bits OR-ed (non-zero if the condition holds in some lane) and AND-ed (all
    /// ones if it holds in every lane).
    #[inline(always)]
    fn reduce(self) -> (u64, u64) {
        let m = self.0;
        let any = (m[0] | m[1]) | (m[2] | m[3]) | ((m[4] | m[5]) | (m[6] | m[7]));
        let all = (m[0] & m[1]) & (m[2] & m[3]) & ((m[4] & m[5]) & (m[6] & m[7]));
        (any, all)
    }
}

macro_rules! lanes8_op {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for Lanes8 {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                self.zip(other, |a, b| a $op b)
            }
        }
    };
}

lanes8_op!(Add, add, +);
lanes8_op!(Sub, sub, -);
lanes8_op!(Mul, mul, *);
lanes8_op!(Div, div, /);

impl Neg for Lanes8 {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|x| -x)
    }
}

impl AddAssign for Lanes8 {
    #[inline(always)]
    fn add_assign(&mut self, other: Self) {
        *self = *self + other;
    }
}

impl Lane for Lanes8 {
    type Mask = Mask8;
    type Array = [f64; N];

    #[inline(always)]
    fn splat(v: f64) -> Self {
        Lanes8::splat(v)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(f64::abs)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    #[inline(always)]
    fn lt(self, other: Self) -> Mask8 {
        self.compare(other, |a, b| a < b)
    }
    #[inline(always)]
    fn le(self, other: Self) -> Mask8 {
        self.compare(other, |a, b| a <= b)
    }
    #[inline(always)]
    fn eq(self, other: Self) -> Mask8 {
        self.compare(other, |a, b| a == b)
    }
    #[inline(always)]
    fn or(a: Mask8, b: Mask8) -> Mask8 {
        a.zip(b, |x, y| x | y)
    }
    #[inline(always)]
    fn and(a: Mask8, b: Mask8) -> Mask8 {
        a.zip(b, |x, y| x & y)
    }
    #[inline(always)]
    fn to_lanes(self) -> [f64; N] {
        self.0
    }
    #[inline(always)]
    fn from_lanes(lanes: [f64; N]) -> Self {
        Self(lanes)
    }
    #[inline(always)]
    fn none(mask: Mask8) -> bool {
        mask.reduce().0 == 0
    }
    #[inline(always)]
    fn all(mask: Mask8) -> bool {
        mask.reduce().1 == u64::MAX
    }
    #[inline(always)]
    fn select(mask: Mask8, if_true: Self, if_false: Self) -> Self {
        let (m, t, f) = (mask.0, if_true.0, if_false.0);
        Self(each(|i| {
            f64::from_bits((m[i] & t[i].to_bits()) | (!m[i] & f[i].to_bits()))
        }))
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        self.zip(sign, f64::copysign)
    }
    #[inline(always)]
    fn pow2i(k: Self) -> Self {
        k.map(f64::pow2i)
    }
}
