//! Echelon's numeric base layer.
//!
//! - [`Lane`]: the arithmetic the fast functions need, implemented for `f64` (one agent) and for
//!   [`F64x4`] (four agents side by side in `wide`'s SIMD registers) and [`Lanes8`] (eight,
//!   compiled for the caller's instruction set); inside a [`LaneKernel`] run on a processor
//!   with AVX2, eight lanes in two AVX registers with one intrinsic per operation (the crate's
//!   private `Avx2x8`), which the compiler cannot leave partly scalar as it does `Lanes8` in
//!   long kernels.
//! - [`fast`]: sin, cos, sin_cos, exp, tanh and asin written once over any [`Lane`]. Every lane
//!   type gives the same bits for the same input (a test checks it), and the functions use only
//!   IEEE-754 operations that are exactly rounded (+ − × ÷ √, no fused multiply–add), so their
//!   results do not depend on whether the machine runs SSE2, AVX2 or AVX-512.
//! - [`Real`]: a lane with the functions a law needs: Rust's own for `f64` (exact arithmetic,
//!   the bits of code written for `f64`), the fast ones for the vectors (and libm's `pow` lane
//!   by lane, which has no fast version).
//!
//! This is the numeric base of the batched engine (the issue "Batch the agents"): the laws of
//! `echelon-control` are written over [`Real`], and the simulator's fast arithmetic
//! (`[engine] arithmetic = "fast"`) evaluates them eight agents per call with these functions.
//! Their accuracy and speed are measured here (docs/performance.md, "Lane-generic
//! transcendental functions").
//!
//! No I/O and no allocation.
pub mod array;
#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
pub mod fast;
pub mod isa;
pub mod lane;
pub mod real;

pub use array::Lanes8;
pub use isa::{Isa, Kernel, LaneKernel};
pub use lane::{relane, relane_mask, F64x4, Lane};
pub use real::Real;
