//! Every lane operation and function gives the same bits on every instruction set this
//! processor has: through `Isa::run_lanes`, AVX2 and AVX-512 compute on the crate's
//! intrinsics-backed lane types, the baseline on `Lanes8`.

use echelon_lanes::{relane, relane_mask, Isa, Lane, LaneKernel, Lanes8, Real};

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

/// Every [`Lane`] operation and [`Real`] function of the kernels, on pairs of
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
            keep(L::pow2i(echelon_lanes::lane::round_half_even(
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
