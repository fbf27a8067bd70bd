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
    #[inline]
    fn map2(self, f: impl Fn(f64) -> (f64, f64)) -> (Self, Self) {
        let pairs = self.0.map(f);
        (Self(pairs.map(|p| p.0)), Self(pairs.map(|p| p.1)))
    }
}

/// The widest instruction set [`Lanes8`] code can be compiled for on this processor, chosen
/// once at run time ([`Isa::detect`]); [`Isa::run`] runs a computation compiled for it. Every
/// choice gives the same bits (the operations are exactly rounded, and no fused multiply–add
/// is enabled), so the choice changes only the speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// The x86-64 baseline (SSE2), or any other architecture.
    Baseline,
    /// AVX2 (four f64 per register).
    Avx2,
    /// AVX-512F (eight f64 per register).
    Avx512,
}

impl Isa {
    /// The instruction set to use on this processor: AVX2 where it has it (on the 2-core
    /// machine of docs/performance.md AVX-512 was 1.05–1.06× slower for the swarm), else the
    /// baseline. `ECHELON_ISA=baseline|avx2|avx512` asks for one (for measuring and testing one
    /// against another); one the processor lacks falls back to the default.
    pub fn detect() -> Self {
        let asked = match std::env::var("ECHELON_ISA").as_deref() {
            Ok("baseline") => Some(Self::Baseline),
            Ok("avx2") => Some(Self::Avx2),
            Ok("avx512") => Some(Self::Avx512),
            _ => None,
        };
        match asked {
            Some(isa) if isa.is_available() => isa,
            _ if Self::Avx2.is_available() => Self::Avx2,
            _ => Self::Baseline,
        }
    }

    /// [`Isa::detect`], once per process.
    pub fn current() -> Self {
        static CURRENT: std::sync::OnceLock<Isa> = std::sync::OnceLock::new();
        *CURRENT.get_or_init(Self::detect)
    }

    /// Whether this processor has the instruction set (the baseline always).
    pub fn is_available(self) -> bool {
        match self {
            Self::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Self::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Self::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// Every instruction set this processor has, the baseline first.
    pub fn available() -> Vec<Self> {
        [Self::Baseline, Self::Avx2, Self::Avx512]
            .into_iter()
            .filter(|isa| isa.is_available())
            .collect()
    }

    /// `kernel.compute()`, compiled for this instruction set (the baseline where the processor
    /// lacks it): the code inlined into it (its `compute` must be `#[inline(always)]`, and so
    /// must what it calls on the hot path) uses the instruction set's registers; what it calls
    /// without inlining runs as built.
    #[inline(always)]
    #[allow(unsafe_code)]
    pub fn run<K: Kernel>(self, kernel: K) -> K::Output {
        match self {
            // SAFETY: each arm runs only where the processor has the feature (a cached check).
            #[cfg(target_arch = "x86_64")]
            Self::Avx512 if std::arch::is_x86_feature_detected!("avx512f") => unsafe {
                with_avx512(kernel)
            },
            #[cfg(target_arch = "x86_64")]
            Self::Avx2 if std::arch::is_x86_feature_detected!("avx2") => unsafe {
                with_avx2(kernel)
            },
            _ => kernel.compute(),
        }
    }
}

/// A computation over eight lanes that [`Isa::run_lanes`] compiles once per instruction set,
/// written once over the lane type: with AVX2 it computes on two AVX registers per value with
/// one intrinsic per operation (the crate's own type), elsewhere on [`Lanes8`]. Every choice
/// gives the same bits. The lane type is known only inside `compute`: values of it are made
/// from arrays (`Lane::from_lanes`) and leave as arrays (`Lane::to_lanes`).
pub trait LaneKernel {
    /// What it computes.
    type Output;
    /// Computes it over lanes of type `L` (implement it `#[inline(always)]`, and inline what
    /// it calls on the hot path).
    fn compute<L: crate::Real<Array = [f64; N]>>(self) -> Self::Output;
}

/// A [`LaneKernel`] over [`Lanes8`], as a [`Kernel`].
struct OnLanes8<K>(K);

impl<K: LaneKernel> Kernel for OnLanes8<K> {
    type Output = K::Output;
    #[inline(always)]
    fn compute(self) -> K::Output {
        self.0.compute::<Lanes8>()
    }
}

impl Isa {
    /// `kernel.compute()` for this instruction set (the baseline where the processor lacks
    /// it): on AVX2's registers with one intrinsic per operation, on [`Lanes8`] compiled for
    /// AVX-512 or for the baseline otherwise.
    #[inline(always)]
    #[allow(unsafe_code)]
    pub fn run_lanes<K: LaneKernel>(self, kernel: K) -> K::Output {
        match self {
            // SAFETY: the AVX2 arm runs only where the processor has AVX2 (a cached check);
            // it is the only place an `Avx2x8` is made (crate::avx2).
            #[cfg(target_arch = "x86_64")]
            Self::Avx2 if std::arch::is_x86_feature_detected!("avx2") => unsafe {
                with_avx2_lanes(kernel)
            },
            // SAFETY: as above, for AVX-512F and `Avx512x8` (crate::avx512).
            #[cfg(target_arch = "x86_64")]
            Self::Avx512 if std::arch::is_x86_feature_detected!("avx512f") => unsafe {
                with_avx512_lanes(kernel)
            },
            other => other.run(OnLanes8(kernel)),
        }
    }
}

/// `kernel.compute()` over [`crate::avx2::Avx2x8`], compiled with AVX2. Safety: the processor
/// must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(unsafe_code)]
unsafe fn with_avx2_lanes<K: LaneKernel>(kernel: K) -> K::Output {
    kernel.compute::<crate::avx2::Avx2x8>()
}

/// `kernel.compute()` over [`crate::avx512::Avx512x8`], compiled with AVX-512F. Safety: the
/// processor must have AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[allow(unsafe_code)]
unsafe fn with_avx512_lanes<K: LaneKernel>(kernel: K) -> K::Output {
    kernel.compute::<crate::avx512::Avx512x8>()
}

/// A computation [`Isa::run`] compiles once per instruction set. A trait rather than a closure
/// because a closure's body cannot be marked `#[inline(always)]` on stable Rust, and only an
/// inlined body is compiled for the caller's instruction set.
pub trait Kernel {
    /// What it computes.
    type Output;
    /// Computes it (implement it `#[inline(always)]`).
    fn compute(self) -> Self::Output;
}

/// `kernel.compute()` compiled with AVX2. Safety: the processor must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(unsafe_code)]
unsafe fn with_avx2<K: Kernel>(kernel: K) -> K::Output {
    kernel.compute()
}

/// `kernel.compute()` compiled with AVX-512F. Safety: the processor must have AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[allow(unsafe_code)]
unsafe fn with_avx512<K: Kernel>(kernel: K) -> K::Output {
    kernel.compute()
}
