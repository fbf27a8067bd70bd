//! Transcendental functions written once over any [`Lane`], for the batched engine.
//!
//! Each is a classic argument reduction plus a polynomial or rational kernel. Where a function
//! has two cases, both are computed and one selected per lane only when the lanes disagree
//! ([`Lane::choose`]); otherwise only the case every lane needs is. Four agents cost little
//! more than one, and a lane's result never depends on the other lanes. The kernels' coefficients are the published minimax fits of
//! Sun's fdlibm (sin, cos, exp, asin) and of Cody & Waite (tanh); the code around them is this
//! crate's. Why not a crate: the SIMD crates' own functions (`wide`, `sleef` bindings) either
//! use fused multiply–add where the CPU has it or differ by instruction set, so their results
//! would change from one machine to the next; these use only exactly rounded operations and
//! give the same bits everywhere.
//!
//! Accuracy against the platform's libm (which is itself within 1 ULP of the true value) is
//! measured by this module's tests over the ranges the control law uses and reported in
//! `docs/performance.md`; the bounds the tests hold are on each function.

use crate::lane::{round_half_even, Lane};

/// |x| above which [`sin_cos`] hands the lanes to the platform's libm: the three-part π/2 below
/// keeps the reduction exact while k · π/2₁ is (k < 2²⁰).
pub const SIN_COS_LIMIT: f64 = 524_288.0;

// Range reduction x = k·π/2 + r (fdlibm's __rem_pio2, medium case: 33 + 33 + 53 bits of π/2).
// The fdlibm constants are given by their bits, as fdlibm gives them, with their decimal value.
const INV_PIO2: f64 = f64::from_bits(0x3FE45F30_6DC9C883); // 0.6366197723675814
const PIO2_1: f64 = f64::from_bits(0x3FF921FB_54400000); // 1.5707963267341256
const PIO2_2: f64 = f64::from_bits(0x3DD0B461_1A600000); // 6.077100506303966e-11
const PIO2_2T: f64 = f64::from_bits(0x3BA3198A_2E037073); // 2.0222662487959506e-21

// sin(r) on [−π/4, π/4] (fdlibm __kernel_sin).
const S1: f64 = f64::from_bits(0xBFC55555_55555549); // -0.16666666666666632
const S2: f64 = f64::from_bits(0x3F811111_1110F8A6); // 0.00833333333332249
const S3: f64 = f64::from_bits(0xBF2A01A0_19C161D5); // -0.0001984126982985795
const S4: f64 = f64::from_bits(0x3EC71DE3_57B1FE7D); // 2.7557313707070068e-06
const S5: f64 = f64::from_bits(0xBE5AE5E6_8A2B9CEB); // -2.5050760253406863e-08
const S6: f64 = f64::from_bits(0x3DE5D93A_5ACFD57C); // 1.58969099521155e-10

// cos(r) on [−π/4, π/4] (fdlibm __kernel_cos).
const C1: f64 = f64::from_bits(0x3FA55555_5555554C); // 0.0416666666666666
const C2: f64 = f64::from_bits(0xBF56C16C_16C15177); // -0.001388888888887411
const C3: f64 = f64::from_bits(0x3EFA01A0_19CB1590); // 2.480158728947673e-05
const C4: f64 = f64::from_bits(0xBE927E4F_809C52AD); // -2.7557314351390663e-07
const C5: f64 = f64::from_bits(0x3E21EE9E_BDB4B1C4); // 2.087572321298175e-09
const C6: f64 = f64::from_bits(0xBDA8FAE9_BE8838D4); // -1.1359647557788195e-11

/// (sin x, cos x) per lane. Lanes with |x| > [`SIN_COS_LIMIT`] (or not finite) are computed by
/// the platform's libm instead, so every input has a correct result.
#[inline(always)]
pub fn sin_cos<L: Lane>(x: L) -> (L, L) {
    // Large, infinite or NaN in any lane: the platform's libm for all four.
    if !L::all(L::le(x.abs(), L::splat(SIN_COS_LIMIT))) {
        return x.map2(f64::sin_cos);
    }
    let k = round_half_even(x * L::splat(INV_PIO2));
    // r = x − k·π/2 as r_hi + r_lo (k·PIO2_1 is exact: PIO2_1 has 33 significant bits).
    let t = x - k * L::splat(PIO2_1);
    let w = k * L::splat(PIO2_2);
    let r = t - w;
    let w = k * L::splat(PIO2_2T) - ((t - r) - w);
    let hi = r - w;
    let lo = (r - hi) - w;

    let z = hi * hi;
    let zz = z * z;
    let v = z * hi;
    let ps = L::splat(S2)
        + z * (L::splat(S3) + z * L::splat(S4))
        + z * zz * (L::splat(S5) + z * L::splat(S6));
    let sin_r = hi - ((z * (L::splat(0.5) * lo - v * ps) - lo) - v * L::splat(S1));
    let pc = z * (L::splat(C1) + z * (L::splat(C2) + z * L::splat(C3)))
        + zz * zz * (L::splat(C4) + z * (L::splat(C5) + z * L::splat(C6)));
    let hz = L::splat(0.5) * z;
    let one_minus = L::splat(1.0) - hz;
    let cos_r = one_minus + (((L::splat(1.0) - one_minus) - hz) + (z * pc - hi * lo));

    // The quadrant q = k mod 4: q = 0 (s, c), 1 (c, −s), 2 (−s, −c), 3 (−c, s).
    let quarter = k * L::splat(0.25);
    let m = round_half_even(quarter);
    let m = L::select(L::lt(quarter, m), m - L::splat(1.0), m);
    let q = k - m * L::splat(4.0);
    let (q1, q2, q3) = (
        q.eq(L::splat(1.0)),
        q.eq(L::splat(2.0)),
        q.eq(L::splat(3.0)),
    );
    let swap = L::or(q1, q3);
    let s = L::select(swap, cos_r, sin_r);
    let c = L::select(swap, sin_r, cos_r);
    let s = L::select(L::or(q2, q3), -s, s);
    let c = L::select(L::or(q1, q2), -c, c);
    (s, c)
}

/// sin x per lane; see [`sin_cos`].
#[inline(always)]
pub fn sin<L: Lane>(x: L) -> L {
    sin_cos(x).0
}

/// cos x per lane; see [`sin_cos`].
#[inline(always)]
pub fn cos<L: Lane>(x: L) -> L {
    sin_cos(x).1
}

// exp (fdlibm e_exp.c): x = k·ln2 + r, |r| ≤ ln2/2, and a rational kernel for e^r.
const LN2_HI: f64 = f64::from_bits(0x3FE62E42_FEE00000); // 0.6931471803691238
const LN2_LO: f64 = f64::from_bits(0x3DEA39EF_35793C76); // 1.9082149292705877e-10
const INV_LN2: f64 = f64::from_bits(0x3FF71547_652B82FE); // 1.4426950408889634
const P1: f64 = f64::from_bits(0x3FC55555_5555553E); // 0.16666666666666602
const P2: f64 = f64::from_bits(0xBF66C16C_16BEBD93); // -0.0027777777777015593
const P3: f64 = f64::from_bits(0x3F11566A_AF25DE2C); // 6.613756321437934e-05
const P4: f64 = f64::from_bits(0xBEBBBD41_C5D26BF1); // -1.6533902205465252e-06
const P5: f64 = f64::from_bits(0x3E663769_72BEA4D0); // 4.1381367970572385e-08

/// e^x per lane: overflows to +∞ above about 709.78, underflows to 0 below about −745.13 (with
/// one extra rounding for subnormal results), and keeps NaN.
#[inline(always)]
pub fn exp<L: Lane>(x: L) -> L {
    // Past these every result is ∞ or 0; clamping keeps k in the range 2^k is built for.
    let xc = L::select(L::lt(x, L::splat(-746.0)), L::splat(-746.0), x);
    let xc = L::select(L::lt(L::splat(710.0), xc), L::splat(710.0), xc);
    let k = round_half_even(xc * L::splat(INV_LN2));
    let hi = xc - k * L::splat(LN2_HI);
    let lo = k * L::splat(LN2_LO);
    let r = hi - lo;
    let t = r * r;
    let c = r - t
        * (L::splat(P1)
            + t * (L::splat(P2) + t * (L::splat(P3) + t * (L::splat(P4) + t * L::splat(P5)))));
    let y = L::splat(1.0) - ((lo - (r * c) / (L::splat(2.0) - c)) - hi);
    // 2^k in two factors, each a normal number for k in [−1077, 1025].
    let k1 = round_half_even(k * L::splat(0.5));
    let k2 = k - k1;
    let out = y * L::pow2i(k1) * L::pow2i(k2);
    // NaN in, NaN out (the clamps above replaced it).
    L::select(x.eq(x), out, x)
}

// tanh (Cody & Waite): a rational form below ln(3)/2, 1 − 2/(e^{2|x|} + 1) above. The
// coefficients are written as published, in decimal.
#[allow(clippy::excessive_precision)]
const TANH_SPLIT: f64 = 0.549_306_144_334_054_8;
#[allow(clippy::excessive_precision)]
const TP0: f64 = -1.613_411_902_399_622_8e3;
#[allow(clippy::excessive_precision)]
const TP1: f64 = -9.922_592_967_223_608e1;
#[allow(clippy::excessive_precision)]
const TP2: f64 = -9.643_749_277_722_547e-1;
#[allow(clippy::excessive_precision)]
const TQ0: f64 = 4.840_235_707_198_869e3;
#[allow(clippy::excessive_precision)]
const TQ1: f64 = 2.233_772_071_896_231_3e3;
#[allow(clippy::excessive_precision)]
const TQ2: f64 = 1.127_447_438_053_494_9e2;

/// tanh x per lane: exactly ±1 beyond |x| = 22, odd, and NaN for NaN.
#[inline(always)]
pub fn tanh<L: Lane>(x: L) -> L {
    let f = x.abs();
    // Only the side some lane needs (the law's small errors rarely need the exponential),
    // written in place so that all of it is inlined (`crate::Isa`).
    let magnitude = crate::choose!(
        L,
        L::le(f, L::splat(TANH_SPLIT)),
        {
            let g = f * f;
            f + f * (g * (L::splat(TP0) + g * (L::splat(TP1) + g * L::splat(TP2))))
                / (L::splat(TQ0) + g * (L::splat(TQ1) + g * (L::splat(TQ2) + g)))
        },
        {
            // e^{2|x|} for |x| ≤ 22 (tanh is 1 to double precision beyond).
            let fc = L::select(L::lt(L::splat(22.0), f), L::splat(22.0), f);
            L::splat(2.0) * (L::splat(0.5) - L::splat(1.0) / (exp(fc + fc) + L::splat(1.0)))
        },
    );
    let magnitude = L::select(L::lt(L::splat(22.0), f), L::splat(1.0), magnitude);
    // NaN: both comparisons are false and `large` is NaN, which copysign keeps.
    magnitude.copysign(x)
}

// asin (fdlibm e_asin.c): asin x = x + x·R(x²) on [0, 1/2]; beyond, π/2 − 2·asin(√((1−x)/2)).
const PIO2_HI: f64 = f64::from_bits(0x3FF921FB_54442D18); // 1.5707963267948966
const PIO2_LO: f64 = f64::from_bits(0x3C91A626_33145C07); // 6.123233995736766e-17
const PS0: f64 = f64::from_bits(0x3FC55555_55555555); // 0.16666666666666666
const PS1: f64 = f64::from_bits(0xBFD4D612_03EB6F7D); // -0.3255658186224009
const PS2: f64 = f64::from_bits(0x3FC9C155_0E884455); // 0.20121253213486293
const PS3: f64 = f64::from_bits(0xBFA48228_B5688F3B); // -0.04005553450067941
const PS4: f64 = f64::from_bits(0x3F49EFE0_7501B288); // 0.0007915349942898145
const PS5: f64 = f64::from_bits(0x3F023DE1_0DFDF709); // 3.479331075960212e-05
const QS1: f64 = f64::from_bits(0xC0033A27_1C8A2D4B); // -2.403394911734414
const QS2: f64 = f64::from_bits(0x40002AE5_9C598AC8); // 2.0209457602335057
const QS3: f64 = f64::from_bits(0xBFE6066C_1B8D0159); // -0.6882839716054533
const QS4: f64 = f64::from_bits(0x3FB3B8C5_B12E9282); // 0.07703815055590194

#[inline(always)]
fn asin_ratio<L: Lane>(z: L) -> L {
    let p = z
        * (L::splat(PS0)
            + z * (L::splat(PS1)
                + z * (L::splat(PS2)
                    + z * (L::splat(PS3) + z * (L::splat(PS4) + z * L::splat(PS5))))));
    let q = L::splat(1.0)
        + z * (L::splat(QS1) + z * (L::splat(QS2) + z * (L::splat(QS3) + z * L::splat(QS4))));
    p / q
}

/// asin x per lane for x in [−1, 1]; NaN outside it and for NaN.
#[inline(always)]
pub fn asin<L: Lane>(x: L) -> L {
    let a = x.abs();
    // Only the side some lane needs (the guidance's arguments are mostly below ½), written in
    // place so that all of it is inlined (`crate::Isa`).
    let magnitude = crate::choose!(L, L::lt(a, L::splat(0.5)), a + a * asin_ratio(a * a), {
        let z = (L::splat(1.0) - a) * L::splat(0.5);
        let s = z.sqrt();
        L::splat(PIO2_HI) - (L::splat(2.0) * (s + s * asin_ratio(z)) - L::splat(PIO2_LO))
    });
    // |x| > 1 gives √(negative) = NaN in `outer`; NaN gives NaN in both.
    magnitude.copysign(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lane::F64x4;

    /// How many representable doubles lie between `a` and `b` (0 when equal; both finite).
    fn ulps(a: f64, b: f64) -> u64 {
        // Doubles ordered as integers: negative ones mirrored below zero.
        let key = |x: f64| {
            let bits = x.to_bits() as i64;
            if bits < 0 {
                i64::MIN.wrapping_sub(bits)
            } else {
                bits
            }
        };
        key(a).abs_diff(key(b))
    }

    /// A deterministic pseudo-random stream in [lo, hi) (SplitMix64).
    fn uniform(seed: u64, lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
        let mut state = seed;
        (0..n).map(move |_| {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
        })
    }

    /// The largest distance in ULP from the platform's libm over `xs`, and where.
    fn worst(
        f: impl Fn(f64) -> f64,
        libm: impl Fn(f64) -> f64,
        xs: impl Iterator<Item = f64>,
    ) -> (u64, f64) {
        xs.map(|x| (ulps(f(x), libm(x)), x))
            .fold((0, 0.0), |w, c| if c.0 > w.0 { c } else { w })
    }

    #[test]
    fn ulp_distance_counts_representable_doubles() {
        assert_eq!(ulps(1.0, 1.0), 0);
        assert_eq!(ulps(1.0, f64::from_bits(1.0f64.to_bits() + 3)), 3);
        assert_eq!(ulps(-0.0, 0.0), 0, "the same value");
        assert_eq!(ulps(f64::from_bits(1), -f64::from_bits(1)), 2);
    }

    /// The bounds below are what these functions hold against glibc's libm over the ranges the
    /// law uses (headings of a run, RBF exponents, robust-term arguments, guidance arcsines);
    /// docs/performance.md quotes the measured worst cases.
    #[test]
    fn sin_and_cos_stay_within_their_ulp_bound() {
        let ranges = [
            uniform(1, -4.0, 4.0, 200_000),
            uniform(2, -200.0, 200.0, 200_000),
            uniform(3, -SIN_COS_LIMIT, SIN_COS_LIMIT, 100_000),
        ];
        for xs in ranges {
            let xs: Vec<f64> = xs.collect();
            let (ws, at_s) = worst(sin, f64::sin, xs.iter().copied());
            let (wc, at_c) = worst(cos, f64::cos, xs.iter().copied());
            assert!(ws <= 1, "sin: {ws} ULP at {at_s}");
            assert!(wc <= 1, "cos: {wc} ULP at {at_c}");
        }
        // Near multiples of π/2, where the reduction cancels most bits.
        for k in -2000i32..=2000 {
            let x = f64::from(k) * core::f64::consts::FRAC_PI_2;
            for x in [x, x.next_up(), x.next_down()] {
                let (s, c) = sin_cos(x);
                assert!(
                    (s - x.sin()).abs() <= 2e-16 * x.sin().abs().max(1e-16),
                    "sin {x}"
                );
                assert!(
                    (c - x.cos()).abs() <= 2e-16 * x.cos().abs().max(1e-16),
                    "cos {x}"
                );
            }
        }
    }

    #[test]
    fn exp_stays_within_its_ulp_bound() {
        for xs in [
            uniform(4, -1.0, 1.0, 200_000),
            uniform(5, -60.0, 60.0, 200_000),
            uniform(6, -708.0, 709.0, 200_000),
        ] {
            let (w, at) = worst(exp, f64::exp, xs);
            assert!(w <= 1, "exp: {w} ULP at {at}");
        }
    }

    #[test]
    fn tanh_stays_within_its_ulp_bound() {
        for xs in [
            uniform(7, -1e-6, 1e-6, 100_000),
            uniform(8, -1.0, 1.0, 200_000),
            uniform(9, -25.0, 25.0, 200_000),
        ] {
            let (w, at) = worst(tanh, f64::tanh, xs);
            assert!(w <= 2, "tanh: {w} ULP at {at}");
        }
    }

    #[test]
    fn asin_stays_within_its_ulp_bound() {
        for xs in [
            uniform(10, -1e-6, 1e-6, 100_000),
            uniform(11, -0.5, 0.5, 200_000),
            uniform(12, -1.0, 1.0, 200_000),
        ] {
            let (w, at) = worst(asin, f64::asin, xs);
            assert!(w <= 2, "asin: {w} ULP at {at}");
        }
    }

    #[test]
    fn special_values_are_those_of_libm() {
        use core::f64::consts::FRAC_PI_2;
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp(-800.0), 0.0);
        assert_eq!(exp(f64::INFINITY), f64::INFINITY);
        assert_eq!(exp(710.0), f64::INFINITY);
        assert!(exp(f64::NAN).is_nan());
        let tiny = exp(-740.0);
        assert!(tiny > 0.0 && ((tiny - (-740f64).exp()) / (-740f64).exp()).abs() < 1e-3);

        assert_eq!(tanh(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(tanh(-0.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(tanh(f64::INFINITY), 1.0);
        assert_eq!(tanh(f64::NEG_INFINITY), -1.0);
        assert_eq!(tanh(30.0), 1.0);
        assert!(tanh(f64::NAN).is_nan());

        assert_eq!(asin(1.0), FRAC_PI_2);
        assert_eq!(asin(-1.0), -FRAC_PI_2);
        assert_eq!(asin(-0.0).to_bits(), (-0.0f64).to_bits());
        assert!(asin(1.5).is_nan() && asin(-1.0000001).is_nan() && asin(f64::NAN).is_nan());

        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin(-0.0).to_bits(), (-0.0f64).to_bits());
        let (s, c) = sin_cos(f64::INFINITY);
        assert!(s.is_nan() && c.is_nan());
        assert!(sin(f64::NAN).is_nan());
        assert_eq!(sin_cos(1e9), 1e9f64.sin_cos(), "beyond the limit: libm's");
    }

    #[test]
    fn odd_functions_are_odd_bit_for_bit() {
        for x in uniform(13, -3.0, 3.0, 50_000) {
            assert_eq!(tanh(-x).to_bits(), (-tanh(x)).to_bits());
            assert_eq!(sin(-x).to_bits(), (-sin(x)).to_bits());
            assert_eq!(cos(-x).to_bits(), cos(x).to_bits());
            let a = x / 3.0;
            assert_eq!(asin(-a).to_bits(), (-asin(a)).to_bits());
        }
    }

    /// Four and eight lanes give, lane by lane, the bits one lane gives: results do not depend
    /// on how many agents are evaluated together, nor (the operations being exactly rounded)
    /// on the instruction set. One lane beyond the fast range sends all of them to libm, which
    /// is still the same per-lane result.
    #[test]
    fn vector_lanes_give_the_bits_of_one() {
        fn check<L: Lane>() {
            let width = L::Array::default().as_ref().len();
            let mut xs: Vec<f64> = uniform(14, -30.0, 30.0, 40_000).collect();
            xs.extend([f64::NAN, 1e7, -0.0, f64::INFINITY, 0.75, -0.3, 21.9, -745.5]);
            let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
            let lanes = |v: L| v.to_lanes();
            for chunk in xs.chunks_exact(width) {
                let mut array = L::Array::default();
                array.as_mut().copy_from_slice(chunk);
                let v = L::from_lanes(array);
                let (vs, vc) = sin_cos(v);
                let (vs, vc) = (lanes(vs), lanes(vc));
                let ve = lanes(exp(v));
                let vt = lanes(tanh(v));
                let va = lanes(asin(v * L::splat(1.0 / 30.0)));
                for (i, &x) in chunk.iter().enumerate() {
                    let (s, c) = sin_cos(x);
                    assert!(
                        same(vs.as_ref()[i], s) && same(vc.as_ref()[i], c),
                        "{width} lanes: sin_cos {x}"
                    );
                    assert!(same(ve.as_ref()[i], exp(x)), "{width} lanes: exp {x}");
                    assert!(same(vt.as_ref()[i], tanh(x)), "{width} lanes: tanh {x}");
                    let a = asin(x * (1.0 / 30.0));
                    assert!(same(va.as_ref()[i], a), "{width} lanes: asin {x}");
                }
            }
        }
        check::<F64x4>();
        check::<crate::Lanes8>();
    }
}
