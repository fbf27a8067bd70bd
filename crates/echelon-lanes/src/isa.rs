//! The instruction set chosen at run time: [`Isa`], and the computations it runs compiled for
//! it ([`Kernel`], over [`Lanes8`]; [`LaneKernel`], over the lane type, which for AVX2 and
//! AVX-512 is one made of intrinsics, `crate::avx2` and `crate::avx512`).

use crate::array::Lanes8;

/// Lanes of a [`LaneKernel`].
const N: usize = 8;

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
    /// The instruction set to use on this processor: the widest it has (AVX-512, else AVX2,
    /// else the baseline). Measured on the 2-core machine of docs/performance.md ("Checks in
    /// lanes, shared gains and the widest instruction set"): AVX-512 took 0.94–0.96× the time of AVX2 for point-mass
    /// and 6-DOF swarms of the current engine (an earlier engine there: 1.05–1.06×).
    /// `ECHELON_ISA=baseline|avx2|avx512` asks for one (for measuring and testing one against
    /// another, or where another is faster); one the processor lacks falls back to the
    /// default.
    pub fn detect() -> Self {
        let asked = match std::env::var("ECHELON_ISA").as_deref() {
            Ok("baseline") => Some(Self::Baseline),
            Ok("avx2") => Some(Self::Avx2),
            Ok("avx512") => Some(Self::Avx512),
            _ => None,
        };
        match asked {
            Some(isa) if isa.is_available() => isa,
            // The widest: `available` lists them narrowest first.
            _ => Self::available().last().copied().unwrap_or(Self::Baseline),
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

#[cfg(test)]
mod tests {
    use super::Isa;

    /// Without `ECHELON_ISA` the choice is the widest instruction set the processor has; with
    /// it, the one asked for where the processor has it, else that same widest one.
    #[test]
    fn the_default_is_the_widest_and_an_ask_is_honoured_where_possible() {
        let widest = *Isa::available()
            .last()
            .expect("the baseline is always there");
        let asked = match std::env::var("ECHELON_ISA").as_deref() {
            Ok("baseline") => Some(Isa::Baseline),
            Ok("avx2") => Some(Isa::Avx2),
            Ok("avx512") => Some(Isa::Avx512),
            _ => None,
        };
        let expected = asked.filter(|isa| isa.is_available()).unwrap_or(widest);
        assert_eq!(Isa::detect(), expected);
        assert_eq!(Isa::current(), expected);
        if Isa::Avx512.is_available() && asked.is_none() {
            assert_eq!(expected, Isa::Avx512);
        }
    }
}
