//! Small scalar helpers used across the control law.

use core::f64::consts::PI;
use echelon_lanes::Real;

/// Wraps an angle to (−π, π] (§2.1): `atan2(sin a, cos a)` without the two trigonometric calls.
/// The control law's convention; see [`wrap_angle_half_open`] for the aircraft's. For SIMD
/// lanes each lane is wrapped alike (the work is skipped when every lane is in range).
#[inline(always)]
pub fn wrap_angle<T: Real>(a: T) -> T {
    let (pi, two_pi) = (T::splat(PI), T::splat(2.0 * PI));
    let in_range = T::and((-pi).lt(a), a.le(pi));
    echelon_lanes::choose!(T, in_range, a, {
        let w = a - two_pi * (a / two_pi).round();
        // `round` leaves w in [−π, π]; move the lower end to the upper one.
        let raised = T::select(w.le(-pi), w + two_pi, w);
        T::select(pi.lt(w), w - two_pi, raised)
    })
}

/// Returns the angle equal to `a` modulo 2π that is closest to `reference` (for unwrapping).
#[inline(always)]
pub fn unwrap_near<T: Real>(a: T, reference: T) -> T {
    reference + wrap_angle(a - reference)
}

/// Signed power sig^a(x) = |x|^a sign(x) (§17.2).
#[inline(always)]
pub fn sig_pow<T: Real>(x: T, a: f64) -> T {
    x.abs().powf(a).copysign(x)
}

/// Unit saturation sat(x) = clamp(x, −1, 1) (§17.2).
#[inline(always)]
pub fn sat<T: Real>(x: T) -> T {
    x.clamp(T::splat(-1.0), T::splat(1.0))
}

/// Lemma 2 constant κ in 0 ≤ |ϱ| − ϱ tanh(ϱ/ξ) ≤ κ ξ (§6.2, A23).
pub const TANH_LEMMA_KAPPA: f64 = 0.2785;

/// Wraps an angle to [−π, π) as ((x + π) mod 2π) − π with a Euclidean remainder: the
/// convention of the 6-DOF validation kit (`shared/sixdof/README.md` §4.3), used by the
/// autopilot and the fixed-wing plant's planar view, whose trajectories are validated against
/// JSBSim with it. Inside (−π, π) it may differ from [`wrap_angle`] in the last bit, so the two
/// are not interchangeable without moving those outputs.
#[inline]
pub fn wrap_angle_half_open(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_matches_atan2_form_and_range() {
        for k in -2000..=2000 {
            let a = k as f64 * 0.0137 - 1.3;
            let w = wrap_angle(a);
            assert!(w > -PI && w <= PI, "{a} -> {w}");
            let reference = a.sin().atan2(a.cos());
            assert!((w - reference).abs() < 1e-12, "{a}: {w} vs {reference}");
        }
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
    }

    #[test]
    fn unwrap_stays_continuous() {
        let mut prev = 0.0;
        for k in 0..1000 {
            let true_angle = k as f64 * 0.05; // runs to 50 rad
            let seen = wrap_angle(true_angle);
            let un = unwrap_near(seen, prev);
            assert!((un - true_angle).abs() < 1e-9);
            prev = un;
        }
    }

    #[test]
    fn sig_pow_is_odd_and_matches_power() {
        assert_eq!(sig_pow(4.0, 0.5), 2.0);
        assert_eq!(sig_pow(-4.0, 0.5), -2.0);
        assert_eq!(sig_pow(0.0, 1.5), 0.0);
        assert_eq!(sat(3.0), 1.0);
        assert_eq!(sat(-0.25), -0.25);
    }

    #[test]
    fn tanh_lemma_holds_with_kappa() {
        for &xi in &[0.01, 0.1, 1.0, 7.0] {
            let mut worst: f64 = 0.0;
            for k in -4000..=4000 {
                let rho = k as f64 * xi / 400.0;
                let gap = rho.abs() - rho * (rho / xi).tanh();
                assert!(gap >= -1e-15);
                worst = worst.max(gap / xi);
            }
            assert!(worst <= TANH_LEMMA_KAPPA, "{worst}");
            assert!(worst > 0.27, "bound should be nearly tight: {worst}");
        }
    }

    /// The aircraft's convention is [−π, π): π maps to −π, and it agrees with
    /// [`wrap_angle`] away from the ends, to rounding.
    #[test]
    fn the_half_open_wrap_is_euclidean() {
        assert!((wrap_angle_half_open(1.5 * PI) + 0.5 * PI).abs() < 1e-15);
        assert!((wrap_angle_half_open(-1.5 * PI) - 0.5 * PI).abs() < 1e-15);
        assert_eq!(wrap_angle_half_open(PI), -PI);
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle_half_open(0.25) - 0.25).abs() < 1e-16);
        for k in -50..50 {
            let a = 0.37 * k as f64;
            assert!(
                (wrap_angle_half_open(a) - wrap_angle(a)).abs() < 1e-12,
                "{a}"
            );
        }
    }
}
