//! Fast decimal text of an `f64`, character for character what `format!("{x}")` writes.
//!
//! Formatting floats was most of the time of a fully recorded swarm run (core's `{}` for
//! `f64` runs Grisu with a Dragon fallback, then `fmt` machinery): `zmij` finds the same
//! shortest round-trip digits several times faster, but writes them in its own layout
//! (`1e-7`, `5.0`). No crate writes zmij's digits in core's layout (plain decimal, no
//! exponent, no `.0` on whole numbers), so this module does it by hand: the outputs stay
//! byte-identical (tested against `format!` over every binary exponent).

/// Appends the text of `x` that `format!("{x}")` gives: `NaN`, `inf`, `-inf`, `0`, `-0`, or
/// the shortest digits that read back to `x`, in plain decimal notation.
pub fn push_f64(out: &mut String, x: f64) {
    if !x.is_finite() {
        out.push_str(if x.is_nan() {
            "NaN"
        } else if x > 0.0 {
            "inf"
        } else {
            "-inf"
        });
        return;
    }
    if x == 0.0 {
        out.push_str(if x.is_sign_negative() { "-0" } else { "0" });
        return;
    }
    if may_tie(x) {
        // Core breaks a tie between two shortest candidates another way than zmij; the few
        // values where one can arise get core's own text.
        use std::fmt::Write as _;
        let _ = write!(out, "{x}");
        return;
    }
    let mut buffer = zmij::Buffer::new();
    let text = buffer.format_finite(x);
    match text.find('e') {
        // zmij writes plain decimals for exponents -5 to 15 exactly as core does, except that
        // it ends a whole number in ".0".
        None => out.push_str(text.strip_suffix(".0").unwrap_or(text)),
        Some(e) => push_scientific(out, &text[..e], &text[e + 1..]),
    }
}

/// Zeros to pad with: the most a double needs is 323 after the point (5e-324).
const ZEROS: &str = concat!(
    "0000000000000000000000000000000000000000000000000000000000000000",
    "0000000000000000000000000000000000000000000000000000000000000000",
    "0000000000000000000000000000000000000000000000000000000000000000",
    "0000000000000000000000000000000000000000000000000000000000000000",
    "0000000000000000000000000000000000000000000000000000000000000000",
    "0000000000000000000000000000000000000000000000000000000000000000",
);

/// Appends `ZEROS` `n` times (at most its length).
fn push_zeros(out: &mut String, n: usize) {
    out.push_str(&ZEROS[..n.min(ZEROS.len())]);
}

/// Appends zmij's `d.ddd` × 10^`exponent` (|x| below 1e-5 or from 1e16) in core's plain
/// decimal: `0.00000ddd` or `ddd000…`.
fn push_scientific(out: &mut String, mantissa: &str, exponent: &str) {
    let exponent: i32 = exponent.parse().unwrap_or(0);
    let (sign, mantissa) = match mantissa.strip_prefix('-') {
        Some(m) => ("-", m),
        None => ("", mantissa),
    };
    let (first, rest) = mantissa.split_once('.').unwrap_or((mantissa, ""));
    out.push_str(sign);
    if exponent < 0 {
        out.push_str("0.");
        push_zeros(out, (-exponent - 1) as usize);
        out.push_str(first);
        out.push_str(rest);
    } else {
        out.push_str(first);
        out.push_str(rest);
        push_zeros(out, (exponent as usize).saturating_sub(rest.len()));
    }
}

/// Whether the exact decimal value of `x` (finite, non-zero) has at most 18 significant digits,
/// or `x` is too large to tell cheaply: only then can two shortest round-trip candidates be
/// equally near (a tie needs the exact value to end one digit after them, in a 5), and only
/// there may core and zmij choose differently. A double with a full mantissa, as computed
/// values are, has a long exact expansion and takes the fast path.
fn may_tie(x: f64) -> bool {
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1u64 << 52) - 1);
    let (mut m, mut q) = if biased == 0 {
        (fraction, -1074)
    } else {
        (fraction | (1u64 << 52), biased - 1075)
    };
    let zeros = m.trailing_zeros();
    m >>= zeros;
    q += zeros as i32;
    if q >= 0 {
        // An integer m·2^q: its digits without trailing zeros, when it fits in 64 bits.
        if 64 - m.leading_zeros() as i32 + q > 63 {
            return true;
        }
        let mut v = m << q;
        while v % 10 == 0 {
            v /= 10;
        }
        return v < 1_000_000_000_000_000_000;
    }
    // m·2^-k = m·5^k / 10^k, and m·5^k is odd: its digits are all significant.
    let k = -q;
    if k > 26 {
        return false;
    }
    u128::from(m) * 5u128.pow(k as u32) < 1_000_000_000_000_000_000
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(x: f64) -> String {
        let mut s = String::new();
        push_f64(&mut s, x);
        s
    }

    /// A tie: 8 + 2^-16 = 8.0000152587890625 is as near to …062 as to …063 (both read back).
    #[test]
    fn ties_are_seen() {
        let tie = 8.0 + 2f64.powi(-16);
        assert!(may_tie(tie));
        assert!(may_tie(f64::from_bits(0x4317_9085_685d_83c9))); // 1658206780088562.25
        assert!(!may_tie(0.1) && !may_tie(123.456) && !may_tie(-1e-9));
        assert!(may_tie(2f64.powi(70)), "too large to tell: core's text");
    }

    #[test]
    fn special_values_and_edges_are_cores() {
        for x in [
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1.0,
            -1.0,
            5.0,
            0.1,
            0.3,
            1e-7,
            1e16,
            1e21,
            1e22,
            1e23,
            123456789012345680.0,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            f64::EPSILON,
            5e-324,
            -5e-324,
            f64::from_bits(0x000f_ffff_ffff_ffff), // the largest subnormal
            0.01,
            100.0,
            1234.5,
            9007199254740993.0,
            8.0 + 2f64.powi(-16),
            f64::from_bits(0x4317_9085_685d_83c9),
            0.5,
            0.125,
            3.0517578125e-5,
        ] {
            assert_eq!(text(x), format!("{x}"), "{x:e}");
        }
    }

    /// Random bit patterns cover every binary exponent and sign; values like a simulation's
    /// (steps of a time grid, states of a few hundred metres, tiny errors) are checked too.
    #[test]
    fn random_doubles_read_as_core_writes_them() {
        let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        for _ in 0..200_000 {
            let x = f64::from_bits(next());
            assert_eq!(text(x), format!("{x}"), "bits {:#x}", x.to_bits());
        }
        // Few significant bits at every scale: where ties are, and the slow path is taken.
        for _ in 0..100_000 {
            let r = next();
            let m = (r >> 40) | 1;
            let e = (r & 0xff) as i32 - 128;
            let x = m as f64 * 2f64.powi(e);
            assert_eq!(text(x), format!("{x}"), "bits {:#x}", x.to_bits());
            assert_eq!(text(-x), format!("{}", -x));
        }
        for k in 0..20_000u32 {
            let t = f64::from(k) * 0.01;
            assert_eq!(text(t), format!("{t}"));
            let r = (next() >> 11) as f64 / (1u64 << 53) as f64;
            for x in [r * 500.0 - 250.0, r * 1e-9, -r * 3e-14, r * 20.0] {
                assert_eq!(text(x), format!("{x}"), "{x:e}");
            }
        }
    }
}
