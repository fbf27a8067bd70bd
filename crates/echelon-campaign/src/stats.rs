//! Statistics of a campaign's runs: a summary of one metric over a design point's runs
//! ([`describe`]), sample quantiles ([`quantile`]), Student-t quantiles for confidence
//! intervals ([`student_t_quantile`]), the Wilson interval of a success rate ([`wilson`]) and
//! the Pareto front of two objectives ([`pareto_front`]).
//!
//! Everything here is a pure function of its input slice in its order: the same values give
//! the same bits on any machine and any thread count (sums run left to right, sorts use
//! [`f64::total_cmp`]).
//!
//! The Student-t distribution is written here rather than taken from a crate. `statrs` 0.19
//! (light with `default-features = false`: approx and num-traits) was tried first, and its
//! `StudentsT::inverse_cdf` is not accurate for many degrees of freedom: at p = 0.975 it
//! returns 1.95998 for 10⁵ dof (scipy: 1.959988, a relative error of 3·10⁻⁶), 1.95985 for 10⁶,
//! 1.8266 for 10⁷ (true 1.959964), and did not return within minutes for 10⁸; the pooled runs
//! of a large campaign reach 10⁵ dof. What is needed is small: the regularised incomplete beta
//! function by its continued fraction (Lentz), a log-gamma by Stirling's series, and a
//! bracketed Newton iteration; they are below, each with the reason for its form.

use serde::Serialize;

/// Summary of one metric over runs: sample size, moments, a 95 % confidence interval of the
/// mean, and order statistics.
///
/// Only finite values are summarised; `skipped` counts the NaN and infinite ones left out
/// (a diverged run whose metric is +∞ is counted there, not averaged in).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Describe {
    /// Number of finite values summarised (≥ 1).
    pub n: usize,
    /// Number of non-finite values (NaN, ±∞) that were left out.
    pub skipped: usize,
    /// Sample mean.
    pub mean: f64,
    /// Sample standard deviation with the n − 1 denominator; 0 when n = 1.
    pub std: f64,
    /// Lower end of the 95 % Student-t interval of the mean, mean − t₀.₉₇₅,ₙ₋₁·s/√n; equal
    /// to the mean when n = 1 (one run gives no spread, so the interval is degenerate rather
    /// than NaN or infinite).
    pub ci95_low: f64,
    /// Upper end of the 95 % Student-t interval of the mean (see `ci95_low`).
    pub ci95_high: f64,
    /// Median (type-7 quantile at 0.5).
    pub median: f64,
    /// 5 % quantile (type 7).
    pub q05: f64,
    /// 95 % quantile (type 7).
    pub q95: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

/// Summarises the finite entries of `values` ([`Describe`]); `None` when there is none.
///
/// Mean and variance are computed in two passes (the mean, corrected by the mean residual,
/// then the sum of squared deviations), which keeps the variance exact to rounding when the
/// values share a large offset, where the one-pass Σx² − n·mean² cancels catastrophically.
pub fn describe(values: &[f64]) -> Option<Describe> {
    let mut finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    let n = finite.len();
    if n == 0 {
        return None;
    }
    let skipped = values.len() - n;
    let nf = n as f64;
    let rough = finite.iter().sum::<f64>() / nf;
    let mean = rough + finite.iter().map(|v| v - rough).sum::<f64>() / nf;
    let (std, half_width) = if n > 1 {
        let var = finite.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (nf - 1.0);
        let std = var.sqrt();
        (std, student_t_quantile(0.975, nf - 1.0) * std / nf.sqrt())
    } else {
        (0.0, 0.0)
    };
    finite.sort_by(f64::total_cmp);
    Some(Describe {
        n,
        skipped,
        mean,
        std,
        ci95_low: mean - half_width,
        ci95_high: mean + half_width,
        median: quantile(&finite, 0.5),
        q05: quantile(&finite, 0.05),
        q95: quantile(&finite, 0.95),
        min: finite[0],
        max: finite[n - 1],
    })
}

/// The type-7 sample quantile of `sorted` (ascending) at probability `p` ∈ \[0, 1\]: linear
/// interpolation between the order statistics at h = (n − 1)·p, the default of numpy and R.
///
/// NaN when `sorted` is empty or `p` is outside \[0, 1\] (or NaN). The slice is trusted to be
/// sorted; an unsorted one gives a value between two of its entries, not a panic.
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    if n == 0 || !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    let h = (n - 1) as f64 * p;
    let lo = h.floor();
    let i = lo as usize; // h ∈ [0, n − 1], so the cast is exact and in range
    let (Some(&a), b) = (sorted.get(i), sorted.get(i + 1)) else {
        return f64::NAN;
    };
    match b {
        Some(&b) => lerp(a, b, h - lo),
        None => a,
    }
}

/// a + t·(b − a), computed from the nearer end so that t = 0 gives a and t = 1 gives b
/// exactly (numpy's quantile uses the same form).
pub(crate) fn lerp(a: f64, b: f64, t: f64) -> f64 {
    let diff = b - a;
    if t < 0.5 {
        a + diff * t
    } else {
        b - diff * (1.0 - t)
    }
}

/// Degrees of freedom above which the Student-t is computed at this value: there
/// t_ν(p) − z(p) ≈ z·(z² + 1)/(4ν) is below half an ulp of z for every |z| < 38 (all p a
/// double can hold), so the normal limit (ν = ∞ included) is reached without a separate
/// normal-distribution code path.
const DOF_CAP: f64 = 1e20;

/// The quantile t with P(T ≤ t) = `p` of Student's t distribution with `dof` degrees of
/// freedom (any real dof > 0; +∞ gives the standard normal).
///
/// −∞ for p = 0, +∞ for p = 1 (and for a p so far in a tail of a small dof that |t| exceeds
/// the largest double), NaN for p outside \[0, 1\] or dof ≤ 0 or NaN. It solves
/// P(T > t) = min(p, 1 − p) by a bracketed Newton iteration on the logarithm of the tail.
/// The tests hold it to 10⁻¹² relative against scipy, closed forms and its own CDF; against
/// 60-digit mpmath it was measured within 4·10⁻¹⁴ for dof from 0.05 to 10²⁰ and p from
/// 10⁻³⁰⁰ to 1 − 10⁻⁶.
pub fn student_t_quantile(p: f64, dof: f64) -> f64 {
    if !(0.0..=1.0).contains(&p) || dof.is_nan() || dof <= 0.0 {
        return f64::NAN;
    }
    let nu = dof.min(DOF_CAP);
    // 1 − p is exact for p ≥ 0.5 (Sterbenz), so the upper half loses nothing.
    let (q, sign) = if p < 0.5 { (p, -1.0) } else { (1.0 - p, 1.0) };
    if q == 0.5 {
        return 0.0;
    }
    if q == 0.0 {
        return sign * f64::INFINITY;
    }
    sign * upper_tail_inverse(q, nu)
}

/// P(T ≤ `t`) for Student's t with `dof` degrees of freedom (dof > 0; +∞ gives the normal).
/// NaN for NaN input or dof ≤ 0.
pub fn student_t_cdf(t: f64, dof: f64) -> f64 {
    if t.is_nan() || dof.is_nan() || dof <= 0.0 {
        return f64::NAN;
    }
    let nu = dof.min(DOF_CAP);
    if t < 0.0 {
        t_upper_tail(-t, nu)
    } else {
        1.0 - t_upper_tail(t, nu)
    }
}

/// P(T > t) for t ≥ 0: ½·I_x(ν/2, ½) with x = ν/(ν + t²).
fn t_upper_tail(t: f64, nu: f64) -> f64 {
    ln_t_upper_tail(t, nu).exp()
}

/// ln P(T > t) for t ≥ 0, formed in logarithms so that it stays finite where the tail
/// itself underflows (the Newton iteration of [`upper_tail_inverse`] needs it there).
///
/// Written through r = √ν/t so that nothing overflows for huge t or ν: x = r²/(1 + r²),
/// 1 − x = 1/(1 + r²), and their logarithms are formed directly.
fn ln_t_upper_tail(t: f64, nu: f64) -> f64 {
    if t == 0.0 {
        return -std::f64::consts::LN_2;
    }
    if t == f64::INFINITY {
        return f64::NEG_INFINITY;
    }
    let (x, y, ln_x, ln_y) = beta_arguments(nu.sqrt() / t);
    ln_beta_regularized(0.5 * nu, 0.5, x, y, ln_x, ln_y) - std::f64::consts::LN_2
}

/// ln of the density of Student's t at t ≥ 0, from the same r = √ν/t as
/// [`ln_t_upper_tail`]: f(t) = (1 + t²/ν)^(−(ν+1)/2) / (√ν·B(ν/2, ½)).
fn ln_t_density(t: f64, nu: f64) -> f64 {
    let ln_base = if t == 0.0 {
        0.0
    } else {
        // ln(1 + t²/ν) = −ln x
        -beta_arguments(nu.sqrt() / t).2
    };
    -0.5 * (nu + 1.0) * ln_base - 0.5 * nu.ln() - ln_beta(0.5 * nu, 0.5)
}

/// For r = √ν/t > 0: (x, 1 − x, ln x, ln(1 − x)) with x = r²/(1 + r²), each formed without
/// overflow or cancellation.
fn beta_arguments(r: f64) -> (f64, f64, f64, f64) {
    if r <= 1.0 {
        let r2 = r * r;
        let l = r2.ln_1p(); // ln(1 + r²)
        (r2 / (1.0 + r2), 1.0 / (1.0 + r2), 2.0 * r.ln() - l, -l)
    } else {
        let s2 = (1.0 / r) * (1.0 / r); // 1/r², may underflow to 0 for huge r: then x = 1
        let l = s2.ln_1p(); // ln(1 + 1/r²)
        (
            1.0 / (1.0 + s2),
            s2 / (1.0 + s2),
            -l,
            2.0 * (1.0 / r).ln() - l,
        )
    }
}

/// Solves P(T > t) = q for t > 0, 0 < q < ½.
///
/// Newton's method on g = ln P(T > t) − ln q as a function of ln t (both logarithms keep
/// the step well scaled from the centre to q = 10⁻³⁰⁰, where the tail and the density
/// underflow but their logarithms do not), safeguarded by a bracket [lo, hi] that always
/// holds the root: a step leaving it is replaced by a bisection (geometric while the bracket
/// spans decades). Every iterate is a deterministic function of (q, ν).
fn upper_tail_inverse(q: f64, nu: f64) -> f64 {
    let ln_q = q.ln();
    if ln_t_upper_tail(f64::MAX, nu) > ln_q {
        return f64::INFINITY; // a far tail of a small ν: the quantile is beyond any double
    }
    let mut t = initial_guess(q, nu);
    if !(t.is_finite() && t > 0.0) {
        t = 1.0;
    }
    let (mut lo, mut hi) = (0.0_f64, f64::INFINITY);
    for _ in 0..400 {
        let ln_tail = ln_t_upper_tail(t, nu);
        if ln_tail == ln_q {
            return t;
        }
        if ln_tail > ln_q {
            lo = t;
        } else {
            hi = t;
        }
        // Newton in ln t: dg/d(ln t) = −t·f(t)/P(T > t). In ln t the power-law tail of a
        // small ν is a straight line, so far-tail steps are as good as central ones.
        let ratio = (ln_tail - t.ln() - ln_t_density(t, nu)).exp(); // P(T > t)/(t·f(t))
        let mut next = t * ((ln_tail - ln_q) * ratio).exp();
        if (next - t).abs() <= 4.0 * f64::EPSILON * t {
            return next.clamp(lo, hi); // converged: the step is rounding noise
        }
        if !(next > lo && next < hi) {
            next = if hi == f64::INFINITY {
                // No upper end yet: grow fast (the tail of a small ν is a power law); the
                // root is below f64::MAX, checked above.
                (t * t.max(16.0)).min(f64::MAX)
            } else if lo > 0.0 && hi > 4.0 * lo {
                (lo.sqrt() * hi.sqrt()).min(hi)
            } else {
                0.5 * (lo + hi)
            };
        }
        if next == lo || next == hi {
            return next; // the bracket is down to adjacent doubles
        }
        t = next;
    }
    t
}

/// A starting point for [`upper_tail_inverse`]: the Cornish–Fisher expansion of t in 1/ν
/// around an approximate normal quantile (Abramowitz & Stegun 26.2.23 and 26.7.5), or, in a
/// far tail of a small ν, the leading term of the tail, P(T > t) ≈ x^(ν/2)/(ν·B(ν/2, ½)).
fn initial_guess(q: f64, nu: f64) -> f64 {
    let w = (-2.0 * q.ln()).sqrt();
    let z = w
        - (2.515_517 + 0.802_853 * w + 0.010_328 * w * w)
            / (1.0 + 1.432_788 * w + 0.189_269 * w * w + 0.001_308 * w * w * w);
    let z2 = z * z;
    let cornish_fisher =
        z + z * (z2 + 1.0) / (4.0 * nu) + z * ((5.0 * z2 + 16.0) * z2 + 3.0) / (96.0 * nu * nu);
    // ln x = (2/ν)·ln(q·ν·B(ν/2, ½)); t = √(ν·(1 − x)/x)
    let ln_x = 2.0 / nu * (q.ln() + nu.ln() + ln_beta(0.5 * nu, 0.5));
    // √(ν·(1/x − 1)) = √ν·x^(−½)·√(1 − x), which overflows only when t itself does
    let tail = if ln_x < 0.0 {
        nu.sqrt() * (-0.5 * ln_x).exp() * (-ln_x.exp_m1()).sqrt()
    } else {
        f64::NAN
    };
    if nu < 4.0 && tail.is_finite() && tail > cornish_fisher {
        tail
    } else {
        cornish_fisher
    }
}

/// ln I_x(a, b), the logarithm of the regularised incomplete beta function, given x,
/// y = 1 − x and their logarithms (computed by the caller without cancellation).
///
/// The continued fraction (Numerical Recipes §6.4, evaluated by the modified Lentz method)
/// converges fast for x < (a + 1)/(a + b + 2); beyond it the symmetry
/// I_x(a, b) = 1 − I_y(b, a) is used. For the t distribution (b = ½) it converges within 81
/// steps (measured for ν from 0.01 to 10²⁰ and t from 10⁻³ to 10⁶).
fn ln_beta_regularized(a: f64, b: f64, x: f64, y: f64, ln_x: f64, ln_y: f64) -> f64 {
    // x or y may have underflowed to 0 while their logarithms are finite: the front factor
    // is formed from the logarithms, and the fraction at x = 0 is exactly 1.
    if ln_x == f64::NEG_INFINITY {
        return f64::NEG_INFINITY;
    }
    if ln_y == f64::NEG_INFINITY {
        return 0.0;
    }
    let ln_front = a * ln_x + b * ln_y - ln_beta(a, b);
    // x < (a + 1)/(a + b + 2), tested on y when x is near 1 (x may have rounded to 1).
    let direct = if x <= 0.5 {
        x < (a + 1.0) / (a + b + 2.0)
    } else {
        y > (b + 1.0) / (a + b + 2.0)
    };
    if direct {
        ln_front + (beta_continued_fraction(a, b, x, y) / a).ln()
    } else {
        // 1 − I_y(b, a): I_x(a, b) is past its mean here, so the difference keeps its digits
        let complement = ln_front.exp() * beta_continued_fraction(b, a, y, x) / b;
        (-complement.min(1.0)).ln_1p()
    }
}

/// The continued fraction of I_x(a, b) (Numerical Recipes `betacf`, modified Lentz), with
/// y = 1 − x passed in.
///
/// Its odd partial numerators d₂ₘ₊₁ = −(a + m)(a + b + m)·x/((a + 2m)(a + 2m + 1)) tend to −1
/// when x → 1 with a large (the t distribution at many degrees of freedom), and the textbook
/// recurrence then forms 1 + d₂ₘ₊₁·D as a difference of nearly equal numbers, losing about
/// log₁₀(a) digits (a relative error of ~10⁻¹¹ at a million dof, 10⁻² at 10¹⁵). Here
/// 1 + d₂ₘ₊₁ is written through y, as
/// ((2m + 1 − b)·a + m(3m + 2 − b) + (a + m)(a + b + m)·y) / ((a + 2m)(a + 2m + 1)),
/// and Lentz's D and C carry their distance from 1 after each even step, so that the odd step
/// adds small quantities instead of cancelling large ones.
fn beta_continued_fraction(a: f64, b: f64, x: f64, y: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let guard = |v: f64| if v.abs() < TINY { TINY } else { v };
    // 1 + d₂ₘ₊₁ and d₂ₘ₊₁ itself
    let odd = |m: f64| {
        let m2 = 2.0 * m;
        let denominator = (a + m2) * (a + m2 + 1.0);
        let d = -(a + m) * (a + b + m) * x / denominator;
        let one_plus = if x > 0.5 {
            ((m2 + 1.0 - b) * a + m * (3.0 * m + 2.0 - b) + (a + m) * (a + b + m) * y) / denominator
        } else {
            1.0 + d
        };
        (one_plus, d)
    };
    let (s0, _) = odd(0.0);
    let mut d = 1.0 / guard(s0);
    let mut c = 1.0;
    let mut h = d;
    for m in 1..=10_000 {
        let m = f64::from(m);
        // even step: d₂ₘ = m(b − m)·x/((a + 2m − 1)(a + 2m))
        let even = m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m));
        let d_prev = d;
        d = 1.0 / guard(1.0 + even * d_prev);
        let d_minus_1 = -even * d_prev * d;
        let c_minus_1 = even / c;
        c = guard(1.0 + c_minus_1);
        h *= d * c;
        // odd step, from the distances to 1
        let (one_plus, dk) = odd(m);
        d = 1.0 / guard(one_plus + dk * d_minus_1);
        c = guard((one_plus + c_minus_1) / c);
        let step = d * c;
        h *= step;
        if (step - 1.0).abs() <= f64::EPSILON {
            break;
        }
    }
    h
}

/// ln B(a, b) = ln Γ(a) + ln Γ(b) − ln Γ(a + b) for a, b > 0.
///
/// When the larger argument is big, ln Γ(big) − ln Γ(big + small) is formed from Stirling's
/// series term by term instead of as a difference of two huge numbers: for the t
/// distribution's B(ν/2, ½) at ν = 10¹² the plain difference would lose 12 digits.
fn ln_beta(a: f64, b: f64) -> f64 {
    let (small, big) = if a < b { (a, b) } else { (b, a) };
    if big < STIRLING_FROM {
        return ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b);
    }
    // ln Γ(z) = (z − ½)·ln z − z + ½·ln 2π + δ(z), so
    // ln Γ(big) − ln Γ(big + small)
    //   = −small·ln(big + small) − (big − ½)·ln(1 + small/big) + small + δ(big) − δ(big + small)
    let sum = big + small;
    ln_gamma(small) - small * sum.ln() - (big - 0.5) * (small / big).ln_1p()
        + small
        + stirling_remainder(big)
        - stirling_remainder(sum)
}

/// Arguments from which Stirling's series (7 terms) is accurate to rounding.
const STIRLING_FROM: f64 = 10.0;

/// ln Γ(z) for z > 0: Stirling's series for z ≥ 10, below that shifted up by
/// Γ(z) = Γ(z + k)/(z·(z + 1)···(z + k − 1)).
fn ln_gamma(z: f64) -> f64 {
    if z >= STIRLING_FROM {
        return (z - 0.5) * z.ln() - z
            + 0.5 * (2.0 * std::f64::consts::PI).ln()
            + stirling_remainder(z);
    }
    let mut product = 1.0;
    let mut shifted = z;
    while shifted < STIRLING_FROM {
        product *= shifted;
        shifted += 1.0;
    }
    ln_gamma(shifted) - product.ln()
}

/// δ(z) = ln Γ(z) − [(z − ½)·ln z − z + ½·ln 2π] for z ≥ 10, by Stirling's series
/// Σ B₂ₖ/(2k(2k − 1)·z^(2k−1)), k = 1…7 (Bernoulli numbers 1/6, −1/30, 1/42, −1/30, 5/66,
/// −691/2730, 7/6); the first omitted term is below 10⁻¹⁷ at z = 10.
fn stirling_remainder(z: f64) -> f64 {
    let w = 1.0 / (z * z);
    let series = 1.0 / 12.0
        + w * (-1.0 / 360.0
            + w * (1.0 / 1260.0
                + w * (-1.0 / 1680.0
                    + w * (1.0 / 1188.0 + w * (-691.0 / 360_360.0 + w * (1.0 / 156.0))))));
    series / z
}

/// The Wilson score interval (Wilson 1927) of a success probability from `successes` out of
/// `n` trials at normal quantile `z` (1.959964 for 95 %): the p with
/// (p̂ − p)² = z²·p(1 − p)/n, i.e.
/// (p̂ + z²/2n ± z·√(p̂(1 − p̂)/n + z²/4n²)) / (1 + z²/n).
///
/// Always inside \[0, 1\] and containing p̂; its lower end is exactly 0 for no success and its
/// upper end exactly 1 for all successes. `None` when n = 0, `successes > n` or `z` is
/// negative or not finite.
pub fn wilson(successes: u64, n: u64, z: f64) -> Option<(f64, f64)> {
    if n == 0 || successes > n || !z.is_finite() || z < 0.0 {
        return None;
    }
    let nf = n as f64;
    let p = successes as f64 / nf;
    let z2n = z * z / nf;
    let denominator = 1.0 + z2n;
    let centre = (p + 0.5 * z2n) / denominator;
    let half = z * (p * (1.0 - p) / nf + 0.25 * z2n / nf).sqrt() / denominator;
    let low = if successes == 0 {
        0.0
    } else {
        (centre - half).clamp(0.0, p)
    };
    let high = if successes == n {
        1.0
    } else {
        (centre + half).clamp(p, 1.0)
    };
    Some((low, high))
}

/// Indices of the points of `points` on the Pareto front when both coordinates are
/// minimised: those no other point dominates (is ≤ in both coordinates and < in one).
///
/// Equal points do not dominate each other, so all copies of a front point are returned.
/// Points with a non-finite coordinate are left out (a diverged run has no place on a front).
/// The result is sorted by the first coordinate, then the second, then the index; −0.0 and
/// +0.0 count as equal. O(n log n): a sweep in that order keeps the least second coordinate
/// seen at a strictly smaller first one.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    // + 0.0 turns −0.0 into +0.0, so that the total order below agrees with `<` and `==`.
    let mut order: Vec<(f64, f64, usize)> = points
        .iter()
        .enumerate()
        .filter(|(_, (x, y))| x.is_finite() && y.is_finite())
        .map(|(i, &(x, y))| (x + 0.0, y + 0.0, i))
        .collect();
    order.sort_by(|a, b| {
        a.0.total_cmp(&b.0)
            .then(a.1.total_cmp(&b.1))
            .then(a.2.cmp(&b.2))
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY; // least second coordinate among smaller first coordinates
    let mut start = 0;
    while start < order.len() {
        let x = order[start].0;
        let least = order[start].1; // the group of equal x is sorted by y
        let mut end = start;
        while end < order.len() && order[end].0 == x {
            end += 1;
        }
        if least < best {
            front.extend(
                order[start..end]
                    .iter()
                    .take_while(|e| e.1 == least)
                    .map(|e| e.2),
            );
            best = least;
        }
        start = end;
    }
    front
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_model::random::SplitMix64;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs()
    }

    /// The classic data set 2, 4, 4, 4, 5, 5, 7, 9: mean 5, Σ(x − 5)² = 32, so s = √(32/7);
    /// type-7 quantiles at h = 7p; t₀.₉₇₅,₇ = 2.3646243 (published tables).
    #[test]
    fn describe_matches_closed_forms() {
        let d = describe(&[5.0, 2.0, 4.0, 9.0, 4.0, 7.0, 4.0, 5.0]).unwrap();
        assert_eq!((d.n, d.skipped), (8, 0));
        assert_eq!(d.mean, 5.0);
        assert!(close(d.std, (32.0f64 / 7.0).sqrt(), 1e-15));
        let half = 2.364_624_3 * d.std / 8f64.sqrt();
        assert!(close(d.ci95_high - d.mean, half, 1e-7));
        assert!(close(d.mean - d.ci95_low, half, 1e-7));
        assert_eq!((d.min, d.max, d.median), (2.0, 9.0, 4.5));
        // 2 + 0.35·(4 − 2) and 7 + 0.65·(9 − 7); numpy gives 2.7 and 8.299999999999999
        assert!(close(d.q05, 2.7, 1e-15));
        assert!(close(d.q95, 8.3, 1e-15));
    }

    #[test]
    fn describe_skips_non_finite_values() {
        let d = describe(&[1.0, f64::NAN, 3.0, f64::INFINITY, f64::NEG_INFINITY]).unwrap();
        assert_eq!((d.n, d.skipped), (2, 3));
        assert_eq!((d.mean, d.min, d.max), (2.0, 1.0, 3.0));
        assert!(close(d.std, 2f64.sqrt(), 1e-15));
        assert_eq!(describe(&[]), None);
        assert_eq!(describe(&[f64::NAN, f64::INFINITY]), None);
    }

    #[test]
    fn describe_of_one_value_is_degenerate() {
        let d = describe(&[7.5, f64::NAN]).unwrap();
        assert_eq!((d.n, d.skipped, d.std), (1, 1, 0.0));
        for v in [
            d.mean,
            d.ci95_low,
            d.ci95_high,
            d.median,
            d.q05,
            d.q95,
            d.min,
            d.max,
        ] {
            assert_eq!(v, 7.5);
        }
    }

    /// 10⁹ + {4, 7, 13, 16} has variance exactly 30; Σx² − n·mean² would lose it to
    /// cancellation (the squares are ~10¹⁸, past 2⁵³).
    #[test]
    fn describe_variance_survives_a_large_offset() {
        let values: Vec<f64> = [4.0, 7.0, 13.0, 16.0].iter().map(|v| 1e9 + v).collect();
        let d = describe(&values).unwrap();
        assert_eq!(d.mean, 1e9 + 10.0);
        assert!(close(d.std * d.std, 30.0, 1e-12), "{}", d.std);
    }

    #[test]
    fn describe_serializes_every_field() {
        let d = describe(&[1.0, 2.0, 4.0]).unwrap();
        let json = serde_json::to_value(d).unwrap();
        for key in [
            "n",
            "skipped",
            "mean",
            "std",
            "ci95_low",
            "ci95_high",
            "median",
            "q05",
            "q95",
            "min",
            "max",
        ] {
            assert!(json.get(key).is_some(), "{key}");
        }
        assert_eq!(json["n"], 3);
    }

    /// numpy.quantile([1, 3, 3, 6, 8, 10, 14], [0, .1, .25, .5, .9, 1]) =
    /// [1, 2.2, 3, 6, 11.600000000000001, 14] (its default method is type 7).
    #[test]
    fn quantile_is_type_7() {
        let x = [1.0, 3.0, 3.0, 6.0, 8.0, 10.0, 14.0];
        let want = [
            (0.0, 1.0),
            (0.1, 2.2),
            (0.25, 3.0),
            (0.5, 6.0),
            (0.9, 11.6),
            (1.0, 14.0),
        ];
        for (p, q) in want {
            assert!(close(quantile(&x, p), q, 1e-15), "{p}: {}", quantile(&x, p));
        }
        // monotone in p, between min and max
        let mut last = f64::NEG_INFINITY;
        for k in 0..=1000 {
            let q = quantile(&x, f64::from(k) / 1000.0);
            assert!(q >= last && (1.0..=14.0).contains(&q));
            last = q;
        }
        assert_eq!(quantile(&[4.0], 0.3), 4.0);
        assert!(quantile(&[], 0.5).is_nan());
        assert!(quantile(&x, 1.5).is_nan() && quantile(&x, -0.1).is_nan());
        assert!(quantile(&x, f64::NAN).is_nan());
    }

    /// t₀.₉₇₅ from published tables (Abramowitz & Stegun table 26.10 and the usual t tables),
    /// and for ν = ∞ the normal quantiles z₀.₉₇₅ = 1.959963984540054, z₀.₉₉₅ = 2.5758293035489004.
    #[test]
    fn student_t_quantile_matches_published_tables() {
        let table = [
            (1.0, 12.706_204_7),
            (2.0, 4.302_652_7),
            (5.0, 2.570_581_8),
            (10.0, 2.228_138_9),
            (30.0, 2.042_272_5),
            (1000.0, 1.962_339_1),
        ];
        for (dof, t) in table {
            let got = student_t_quantile(0.975, dof);
            assert!(close(got, t, 1e-6), "dof {dof}: {got}");
        }
        assert!(close(
            student_t_quantile(0.975, f64::INFINITY),
            1.959_963_984_540_054,
            1e-14
        ));
        assert!(close(
            student_t_quantile(0.995, f64::INFINITY),
            2.575_829_303_548_900_4,
            1e-14
        ));
    }

    /// Values of scipy.stats.t.ppf (scipy 1.17.1; mpmath at 60 digits agrees) where a
    /// continued fraction written naively in x loses digits: many degrees of freedom, and a far
    /// tail.
    #[test]
    fn student_t_quantile_matches_scipy_at_many_dof_and_in_far_tails() {
        let cases = [
            (0.975, 1e5, 1.959_987_707_534_609_5),
            (0.975, 1e7, 1.959_964_221_767_205),
            (1e-12, 10.0, -40.532_096_178_662_6),
            (1e-6, 2.0, -707.105_720_525_933_9),
        ];
        for (p, dof, t) in cases {
            let got = student_t_quantile(p, dof);
            assert!(close(got, t, 1e-12), "p {p}, dof {dof}: {got}");
        }
    }

    /// Closed forms: ν = 1 is the Cauchy, t = tan(π(p − ½)); ν = 2 gives
    /// t = (2p − 1)/√(2p(1 − p)); ν = 4 gives t = sign(p − ½)·2√(q − 1) with
    /// q = cos(arccos(√α)/3)/√α, α = 4p(1 − p).
    #[test]
    fn student_t_quantile_matches_closed_forms() {
        for p in [1e-10, 1e-4, 0.01, 0.2, 0.4, 0.55, 0.9, 0.975, 0.999] {
            // tan(π(p − ½)) = −cot(πp), written so as not to round p − ½ near a pole
            let cauchy = if p < 0.5 {
                -1.0 / (std::f64::consts::PI * p).tan()
            } else {
                1.0 / (std::f64::consts::PI * (1.0 - p)).tan()
            };
            assert!(close(student_t_quantile(p, 1.0), cauchy, 1e-12), "{p}");
            let two = (2.0 * p - 1.0) / (2.0 * p * (1.0 - p)).sqrt();
            assert!(close(student_t_quantile(p, 2.0), two, 1e-12), "{p}");
            let alpha = 4.0 * p * (1.0 - p);
            let q = (alpha.sqrt().acos() / 3.0).cos() / alpha.sqrt();
            let four = (p - 0.5).signum() * 2.0 * (q - 1.0).sqrt();
            assert!(close(student_t_quantile(p, 4.0), four, 1e-10), "{p}");
        }
    }

    /// Closed forms of the CDF: ν = 1: ½ + atan(t)/π; ν = 2: ½ + t/(2√(2 + t²));
    /// ν = 3: ½ + (atan(u) + u/(1 + u²))/π with u = t/√3.
    #[test]
    fn student_t_cdf_matches_closed_forms() {
        let pi = std::f64::consts::PI;
        for t in [-8.0, -2.5, -1.0, -0.3, 0.0, 0.7, 1.9, 4.0, 12.0] {
            let one = 0.5 + f64::atan(t) / pi;
            let two = 0.5 + t / (2.0 * (2.0 + t * t).sqrt());
            let u = t / 3f64.sqrt();
            let three = 0.5 + (u.atan() + u / (1.0 + u * u)) / pi;
            for (dof, want) in [(1.0, one), (2.0, two), (3.0, three)] {
                let got = student_t_cdf(t, dof);
                assert!(close(got, want, 1e-14), "dof {dof}, t {t}: {got} {want}");
            }
        }
        // the normal limit: Φ(−1.959963984540054) = 0.025
        assert!(close(
            student_t_cdf(-1.959_963_984_540_054, f64::INFINITY),
            0.025,
            1e-13
        ));
    }

    /// cdf(quantile(p)) = p over dof from 0.5 to 10¹², checked on the tail probability q so
    /// that it holds to relative accuracy far into the tails (1 − q would round to 1 there).
    #[test]
    fn student_t_quantile_inverts_the_cdf() {
        for dof in [0.5, 1.0, 2.5, 7.0, 30.0, 1e3, 1e6, 1e12] {
            for q in [1e-100, 1e-12, 1e-6, 1e-3, 0.025, 0.2, 0.4999] {
                let t = -student_t_quantile(q, dof);
                assert!(t > 0.0 && t.is_finite(), "dof {dof}, q {q}: {t}");
                assert!(
                    close(t_upper_tail(t, dof), q, 1e-12),
                    "dof {dof}, q {q}: t {t}"
                );
                assert!(close(student_t_cdf(-t, dof), q, 1e-12), "dof {dof}, q {q}");
                // the upper quantile of 1 − q, to the rounding of 1 − q itself
                let p = 1.0 - q;
                let back = student_t_cdf(student_t_quantile(p, dof), dof);
                assert!(
                    (back - p).abs() <= 8.0 * f64::EPSILON,
                    "dof {dof}, p {p}: {back}"
                );
            }
        }
    }

    #[test]
    fn student_t_quantile_is_antisymmetric_and_handles_the_edges() {
        for dof in [0.7, 3.0, 40.0, 1e9] {
            // dyadic p: 1 − p is exact, so the symmetry is exact
            for p in [0.5f64.powi(20), 0.125, 0.25, 0.375] {
                assert_eq!(
                    student_t_quantile(1.0 - p, dof),
                    -student_t_quantile(p, dof)
                );
            }
            for p in [0.01, 0.3, 0.45] {
                let (a, b) = (student_t_quantile(1.0 - p, dof), student_t_quantile(p, dof));
                assert!(close(a, -b, 1e-14), "{a} {b}");
            }
            assert_eq!(student_t_quantile(0.5, dof), 0.0);
            assert_eq!(student_t_quantile(0.0, dof), f64::NEG_INFINITY);
            assert_eq!(student_t_quantile(1.0, dof), f64::INFINITY);
        }
        // tails of power 1/ν: at ν = 0.05 the 10⁻¹² quantile is −1.0876044676001634·10²³³
        // (mpmath, 60 digits) and the 10⁻¹⁰⁰ one about −10¹⁹⁹³, beyond any double
        assert!(close(
            student_t_quantile(1e-12, 0.05),
            -1.087_604_467_600_163_4e233,
            1e-12
        ));
        assert_eq!(student_t_quantile(1e-100, 0.05), f64::NEG_INFINITY);
        for (p, dof) in [
            (1.2, 3.0),
            (-0.1, 3.0),
            (f64::NAN, 3.0),
            (0.5, 0.0),
            (0.5, -1.0),
            (0.5, f64::NAN),
        ] {
            assert!(student_t_quantile(p, dof).is_nan(), "{p} {dof}");
        }
        assert!(student_t_cdf(f64::NAN, 2.0).is_nan() && student_t_cdf(1.0, 0.0).is_nan());
    }

    /// ln Γ(n) = ln (n − 1)!, ln Γ(½) = ½ ln π, and the large-argument form of ln B agrees
    /// with the plain difference of log-gammas where the latter is still accurate.
    #[test]
    fn log_gamma_and_log_beta_match_closed_forms() {
        let mut factorial = 1.0f64;
        for n in 1..=40 {
            // absolute: ln Γ(1) = ln Γ(2) = 0
            assert!(
                (ln_gamma(f64::from(n)) - factorial.ln()).abs() < 1e-14 * factorial.ln().max(1.0),
                "{n}"
            );
            factorial *= f64::from(n);
        }
        assert!(close(ln_gamma(0.5), 0.5 * std::f64::consts::PI.ln(), 1e-14));
        // B(a, ½) = Γ(a)Γ(½)/Γ(a + ½); at a = 1, B = 2
        assert!(close(ln_beta(1.0, 0.5), 2f64.ln(), 1e-14));
        for a in [10.0, 17.5, 60.0, 150.0] {
            let plain = ln_gamma(a) + ln_gamma(0.5) - ln_gamma(a + 0.5);
            assert!((ln_beta(a, 0.5) - plain).abs() < 1e-13, "{a}");
        }
    }

    /// 2000 samples of size 10 from N(3, 2²): the 95 % Student-t interval covers 3 in a
    /// fraction within the 99.9 % binomial band around 0.95 (±3.29·√(0.95·0.05/2000)).
    #[test]
    fn t_interval_covers_the_mean_95_percent_of_the_time() {
        let trials = 2000;
        let mut covered = 0;
        for trial in 0..trials {
            let mut g = SplitMix64::stream(2024, trial, 1);
            let sample: Vec<f64> = (0..10).map(|_| 3.0 + 2.0 * g.next_gaussian()).collect();
            let d = describe(&sample).unwrap();
            if d.ci95_low <= 3.0 && 3.0 <= d.ci95_high {
                covered += 1;
            }
        }
        let coverage = f64::from(covered) / trials as f64;
        let band = 3.29 * (0.95 * 0.05 / trials as f64).sqrt();
        assert!((coverage - 0.95).abs() < band, "{coverage}");
    }

    /// The exact coverage of the Wilson interval for Bernoulli(0.3) at n = 50, summed over
    /// the binomial distribution, is 0.9567; 2000 simulated trials match it within the
    /// 99.9 % binomial band.
    #[test]
    fn wilson_interval_covers_the_rate() {
        let (n, p, z) = (50u64, 0.3, 1.959_964);
        let mut exact = 0.0;
        let mut log_choose = 0.0f64; // ln C(n, k)
        for k in 0..=n {
            if k > 0 {
                log_choose += ((n - k + 1) as f64).ln() - (k as f64).ln();
            }
            let (low, high) = wilson(k, n, z).unwrap();
            if low <= p && p <= high {
                exact += (log_choose + k as f64 * p.ln() + (n - k) as f64 * (1.0 - p).ln()).exp();
            }
        }
        assert!((exact - 0.956_66).abs() < 1e-4, "{exact}");
        let trials = 2000;
        let mut covered = 0;
        for trial in 0..trials {
            let mut g = SplitMix64::stream(77, trial, 2);
            let k = (0..n).filter(|_| g.next_unit() < p).count() as u64;
            let (low, high) = wilson(k, n, z).unwrap();
            if low <= p && p <= high {
                covered += 1;
            }
        }
        let coverage = f64::from(covered) / trials as f64;
        let band = 3.29 * (exact * (1.0 - exact) / trials as f64).sqrt();
        assert!((coverage - exact).abs() < band, "{coverage} vs {exact}");
        assert!(coverage >= 0.93, "{coverage}");
    }

    #[test]
    fn wilson_matches_closed_forms() {
        let z = 1.959_964;
        let (low, high) = wilson(5, 10, z).unwrap();
        assert!(
            (low - 0.2366).abs() < 1e-4 && (high - 0.7634).abs() < 1e-4,
            "{low} {high}"
        );
        assert!(close(low + high, 1.0, 1e-15), "symmetric about ½");
        for n in [1u64, 7, 50, 1000] {
            let nf = n as f64;
            // none of n: [0, z²/(n + z²)]; all of n: [n/(n + z²), 1]
            let (low, high) = wilson(0, n, z).unwrap();
            assert_eq!(low, 0.0);
            assert!(close(high, z * z / (nf + z * z), 1e-14));
            let (low, high) = wilson(n, n, z).unwrap();
            assert_eq!(high, 1.0);
            assert!(close(low, nf / (nf + z * z), 1e-14));
        }
    }

    /// The ends are the roots of (p̂ − p)² = z²·p(1 − p)/n, contain p̂, lie in [0, 1], and
    /// k of n mirrors n − k of n.
    #[test]
    fn wilson_ends_solve_the_score_equation() {
        for n in [1u64, 2, 9, 40, 333] {
            for k in 0..=n {
                for z in [1.0, 1.959_964, 3.29] {
                    let (low, high) = wilson(k, n, z).unwrap();
                    let phat = k as f64 / n as f64;
                    assert!(0.0 <= low && low <= phat && phat <= high && high <= 1.0);
                    for p in [low, high] {
                        let residual = (phat - p).powi(2) - z * z * p * (1.0 - p) / n as f64;
                        assert!(residual.abs() < 1e-14, "{k}/{n} z {z}: {residual}");
                    }
                    let (mlow, mhigh) = wilson(n - k, n, z).unwrap();
                    assert!(
                        (low - (1.0 - mhigh)).abs() < 1e-15 && (high - (1.0 - mlow)).abs() < 1e-15
                    );
                }
            }
        }
        assert_eq!(wilson(0, 0, 1.96), None);
        assert_eq!(wilson(4, 3, 1.96), None);
        assert_eq!(wilson(1, 3, f64::NAN), None);
        assert_eq!(wilson(1, 3, -1.0), None);
        assert_eq!(wilson(1, 4, 0.0), Some((0.25, 0.25)));
    }

    /// Front by definition: i is on it when no j is ≤ in both coordinates and < in one;
    /// sorted by (x, y, index).
    fn brute_force_front(points: &[(f64, f64)]) -> Vec<usize> {
        let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
        let mut front: Vec<usize> = (0..points.len())
            .filter(|&i| finite(&points[i]))
            .filter(|&i| {
                let (xi, yi) = points[i];
                !points
                    .iter()
                    .filter(|p| finite(p))
                    .any(|&(xj, yj)| xj <= xi && yj <= yi && (xj < xi || yj < yi))
            })
            .collect();
        front.sort_by(|&a, &b| {
            let (pa, pb) = (points[a], points[b]);
            pa.0.partial_cmp(&pb.0)
                .unwrap()
                .then(pa.1.partial_cmp(&pb.1).unwrap())
                .then(a.cmp(&b))
        });
        front
    }

    #[test]
    fn pareto_front_matches_brute_force() {
        for seed in 0..40u64 {
            let mut g = SplitMix64::stream(seed, 0, 9);
            let n = 1 + (seed as usize * 7) % 120;
            let points: Vec<(f64, f64)> = (0..n)
                .map(|_| {
                    let r = g.next_unit();
                    if r < 0.05 {
                        (f64::NAN, g.next_unit())
                    } else if r < 0.1 {
                        (g.next_unit(), f64::INFINITY)
                    } else if seed % 2 == 0 {
                        // a coarse grid: ties and duplicates
                        ((g.next_unit() * 6.0).floor(), (g.next_unit() * 6.0).floor())
                    } else {
                        (g.next_unit(), g.next_unit())
                    }
                })
                .collect();
            assert_eq!(
                pareto_front(&points),
                brute_force_front(&points),
                "seed {seed}"
            );
        }
    }

    #[test]
    fn pareto_front_keeps_ties_and_drops_non_finite_points() {
        let points = [
            (1.0, 5.0),
            (2.0, 3.0),
            (3.0, 4.0), // dominated by (2, 3)
            (2.0, 3.0), // a copy: neither copy dominates the other
            (4.0, 1.0),
            (f64::NAN, 0.0),
            (0.0, 9.0),
            (-0.0, 9.0), // equal to (0, 9)
            (1.0, 6.0),  // dominated by (1, 5)
            (4.0, 3.0),  // dominated by (2, 3) and (4, 1)
            (5.0, 1.0),  // dominated by (4, 1)
        ];
        assert_eq!(pareto_front(&points), vec![6, 7, 0, 1, 3, 4]);
        assert!(pareto_front(&[]).is_empty());
    }
}
