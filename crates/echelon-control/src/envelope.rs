//! The vehicle's flight envelope, imposed on the virtual commands of a cascade law: the desired
//! yaw rate r_d (§8.4) and the desired speed u_d (§7.5, guarded as in §7.7) are clamped to what the vehicle can fly
//! (A26 extended to the virtual commands; issue #7).
//!
//! The paper's vehicle has no such limits and the default envelope is unlimited, which leaves
//! every law exactly as the paper states it. A fixed-wing aircraft turns at most at
//! g·tan(φ_max)/V and flies between its stall and top speeds; a law that asks for more winds
//! its heading estimate up (d̂_ψ integrates an error the vehicle cannot remove) and then circles.
//! The clamp plus conditional integration of d̂_ψ ([`Saturation::blocks`]) prevent that.

use crate::config::{require_positive, ConfigError};
use echelon_lanes::Real;
use serde::{Deserialize, Serialize};

/// Limits on the virtual commands (`[controller.envelope]`); every field absent means no limit.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Envelope {
    /// Largest lateral acceleration |u·r_d| \[m/s²\]: |r_d| ≤ a_max / u at the measured speed
    /// u. For a coordinated turn a_max = g·tan(φ_max).
    pub lateral_accel_max: Option<f64>,
    /// Largest yaw-rate command |r_d| \[rad/s\].
    pub yaw_rate_max: Option<f64>,
    /// Lowest speed command u_d \[m/s\].
    pub speed_min: Option<f64>,
    /// Highest speed command u_d \[m/s\].
    pub speed_max: Option<f64>,
    /// Steady wind in the planar frame (x, y) \[m/s\], known to the law: `speed_min` and
    /// `speed_max` are then limits of the speed through the air, and u_d, a speed over
    /// ground along the vehicle's heading, is clamped to what those give along it
    /// ([`Envelope::ground_speed_range`]). Absent: no wind (ground and air speed are one).
    pub wind: Option<[f64; 2]>,
}

/// Which side of its limit a clamped command was on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Saturation {
    /// Inside the envelope: the command passed unchanged.
    #[default]
    None,
    /// Above the upper limit: clamped down.
    Upper,
    /// Below the lower limit: clamped up.
    Lower,
}

impl Saturation {
    /// Whether an integrator whose growth raises the raw command at `rate` (> 0: raises it)
    /// would drive it further into this saturation: the conditional-integration test
    /// (clamping anti-windup).
    pub fn blocks(self, rate: f64) -> bool {
        match self {
            Saturation::None => false,
            Saturation::Upper => rate > 0.0,
            Saturation::Lower => rate < 0.0,
        }
    }
}

/// Which side of its limit a command was clamped on, as two conditions (one per lane for SIMD
/// lanes): the form of [`Saturation`] that lane-generic code computes with. A command is never
/// clamped on both sides (the limits are ordered).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Clamped<M = bool> {
    /// Above the upper limit: clamped down.
    pub upper: M,
    /// Below the lower limit: clamped up.
    pub lower: M,
}

impl<M: Copy> Clamped<M> {
    /// Either side clamped.
    #[inline(always)]
    pub fn any<T: Real<Mask = M>>(self) -> M {
        T::or(self.upper, self.lower)
    }

    /// [`Saturation::blocks`] per lane.
    #[inline(always)]
    pub fn blocks<T: Real<Mask = M>>(self, rate: T) -> M {
        let zero = T::splat(0.0);
        T::or(
            T::and(self.upper, zero.lt(rate)),
            T::and(self.lower, rate.lt(zero)),
        )
    }
}

impl Clamped<bool> {
    /// The side as a [`Saturation`].
    pub fn saturation(self) -> Saturation {
        if self.upper {
            Saturation::Upper
        } else if self.lower {
            Saturation::Lower
        } else {
            Saturation::None
        }
    }
}

/// Speed below which the lateral-acceleration limit is evaluated at this floor \[m/s\], so that
/// a vehicle at rest gets a finite (if large) yaw-rate limit.
pub const LATERAL_LIMIT_SPEED_FLOOR: f64 = 0.1;

impl Envelope {
    /// The unlimited envelope (the paper's vehicle).
    pub const UNLIMITED: Envelope = Envelope {
        lateral_accel_max: None,
        yaw_rate_max: None,
        speed_min: None,
        speed_max: None,
        wind: None,
    };

    /// Whether no limit is set.
    pub fn is_unlimited(&self) -> bool {
        *self == Self::UNLIMITED
    }

    /// The tighter of `self` and `outer` on every limit (absent = unlimited): what a law may
    /// ask of a vehicle whose own limits are `outer`.
    pub fn within(&self, outer: &Envelope) -> Envelope {
        let tighter = |a: Option<f64>, b: Option<f64>, pick: fn(f64, f64) -> f64| match (a, b) {
            (Some(x), Some(y)) => Some(pick(x, y)),
            (x, None) => x,
            (None, y) => y,
        };
        Envelope {
            lateral_accel_max: tighter(self.lateral_accel_max, outer.lateral_accel_max, f64::min),
            yaw_rate_max: tighter(self.yaw_rate_max, outer.yaw_rate_max, f64::min),
            speed_min: tighter(self.speed_min, outer.speed_min, f64::max),
            speed_max: tighter(self.speed_max, outer.speed_max, f64::min),
            wind: self.wind.or(outer.wind),
        }
    }

    /// Checks every set limit is finite and positive and that speed_min < speed_max.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (name, value) in [
            ("lateral_accel_max", self.lateral_accel_max),
            ("yaw_rate_max", self.yaw_rate_max),
            ("speed_min", self.speed_min),
            ("speed_max", self.speed_max),
        ] {
            if let Some(v) = value {
                require_positive(name, v)?;
            }
        }
        if let Some(w) = self.wind {
            if !(w[0].is_finite() && w[1].is_finite()) {
                return Err(ConfigError::new(
                    "wind",
                    format!("must be finite (got {w:?})"),
                ));
            }
            let speed = w[0].hypot(w[1]);
            if self.speed_min.is_some_and(|lo| speed >= lo) {
                return Err(ConfigError::new(
                    "wind",
                    format!(
                        "its speed {speed} m/s must be below speed_min = {} m/s",
                        self.speed_min.unwrap_or_default()
                    ),
                ));
            }
        }
        if let (Some(lo), Some(hi)) = (self.speed_min, self.speed_max) {
            if hi <= lo {
                return Err(ConfigError::new(
                    "speed_max",
                    format!("must exceed speed_min = {lo} (got {hi})"),
                ));
            }
        }
        Ok(())
    }

    /// Largest |r_d| at speed `u` \[rad/s\] (∞ without a limit).
    pub fn yaw_rate_limit(&self, u: f64) -> f64 {
        self.yaw_rate_limit_of(u)
    }

    /// [`Envelope::yaw_rate_limit`] of each lane's speed.
    #[inline(always)]
    pub fn yaw_rate_limit_of<T: Real>(&self, u: T) -> T {
        // A match rather than `map_or`'s closure: all of it inlined (`echelon_lanes::Isa`).
        let lateral = match self.lateral_accel_max {
            Some(a) => T::splat(a) / u.abs().max(T::splat(LATERAL_LIMIT_SPEED_FLOOR)),
            None => T::splat(f64::INFINITY),
        };
        lateral.min(T::splat(self.yaw_rate_max.unwrap_or(f64::INFINITY)))
    }

    /// r_d clamped to ±[`Self::yaw_rate_limit`] at speed `u`, and which side it was clamped on.
    /// A NaN demand passes through (the engine's guards name it).
    pub fn clamp_yaw_rate(&self, r_d: f64, u: f64) -> (f64, Saturation) {
        let (r, side) = self.clamp_yaw_rate_of(r_d, u);
        (r, side.saturation())
    }

    /// [`Envelope::clamp_yaw_rate`] per lane.
    #[inline(always)]
    pub fn clamp_yaw_rate_of<T: Real>(&self, r_d: T, u: T) -> (T, Clamped<T::Mask>) {
        let limit = self.yaw_rate_limit_of(u);
        clamp_with(r_d, -limit, limit)
    }

    /// The ground speeds along `heading` \[rad, planar\] that airspeeds in
    /// \[speed_min, speed_max\] give in the wind: V_g(V_a) = w_∥ + √(V_a² − w_⊥²), with w_∥,
    /// w_⊥ the wind along and across the heading. Without wind, \[speed_min, speed_max\].
    pub fn ground_speed_range(&self, heading: f64) -> (f64, f64) {
        self.ground_speed_range_of(heading)
    }

    /// [`Envelope::ground_speed_range`] along each lane's heading.
    #[inline(always)]
    pub fn ground_speed_range_of<T: Real>(&self, heading: T) -> (T, T) {
        let lo = self.speed_min.unwrap_or(f64::NEG_INFINITY);
        let hi = self.speed_max.unwrap_or(f64::INFINITY);
        match self.wind {
            Some([wx, wy]) if wx != 0.0 || wy != 0.0 => {
                let (s, c) = heading.sin_cos();
                let (wx, wy) = (T::splat(wx), T::splat(wy));
                let along = wx * c + wy * s;
                let across = -wx * s + wy * c;
                // A function rather than a closure: all of it inlined (`echelon_lanes::Isa`).
                #[inline(always)]
                fn ground<T: Real>(air: f64, along: T, across: T) -> T {
                    if air.is_finite() {
                        along
                            + (T::splat(air * air) - across * across)
                                .max(T::splat(0.0))
                                .sqrt()
                    } else {
                        T::splat(air)
                    }
                }
                (ground(lo, along, across), ground(hi, along, across))
            }
            _ => (T::splat(lo), T::splat(hi)),
        }
    }

    /// u_d clamped to [`Envelope::ground_speed_range`] along `heading`, and which side it was
    /// clamped on.
    pub fn clamp_speed(&self, u_d: f64, heading: f64) -> (f64, Saturation) {
        let (u, side) = self.clamp_speed_of(u_d, heading);
        (u, side.saturation())
    }

    /// [`Envelope::clamp_speed`] per lane.
    #[inline(always)]
    pub fn clamp_speed_of<T: Real>(&self, u_d: T, heading: T) -> (T, Clamped<T::Mask>) {
        let (lo, hi) = self.ground_speed_range_of(heading);
        clamp_with(u_d, lo, hi)
    }
}

/// `value` limited to [lo, hi] and the side it was clamped on (NaN passes through unclamped).
#[inline(always)]
fn clamp_with<T: Real>(value: T, lo: T, hi: T) -> (T, Clamped<T::Mask>) {
    let side = Clamped {
        upper: hi.lt(value),
        lower: value.lt(lo),
    };
    let clamped = T::select(side.upper, hi, T::select(side.lower, lo, value));
    (clamped, side)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn limit() -> impl Strategy<Value = Option<f64>> {
        prop::option::of(0.01f64..100.0)
    }

    fn envelope() -> impl Strategy<Value = Envelope> {
        (limit(), limit(), limit(), limit()).prop_map(|(a, r, lo, hi)| Envelope {
            wind: None,
            lateral_accel_max: a,
            yaw_rate_max: r,
            speed_min: lo,
            speed_max: hi,
        })
    }

    proptest! {
        /// A clamped yaw rate keeps its sign, never exceeds the limit, and is the demand
        /// itself exactly when the envelope says it was not clamped.
        #[test]
        fn clamped_yaw_rates_stay_inside_and_keep_their_sign(
            e in envelope(), r_d in -1e3f64..1e3, u in 0.0f64..80.0,
        ) {
            let (r, sat) = e.clamp_yaw_rate(r_d, u);
            let limit = e.yaw_rate_limit(u);
            prop_assert!(r.abs() <= limit);
            prop_assert!(r == 0.0 || r.signum() == r_d.signum());
            prop_assert_eq!(sat == Saturation::None, r == r_d);
        }

        /// `within` is the intersection: commutative, idempotent, and never looser than
        /// either side.
        #[test]
        fn within_is_an_intersection(a in envelope(), b in envelope(), u in 0.1f64..80.0) {
            prop_assert_eq!(a.within(&b), b.within(&a));
            prop_assert_eq!(a.within(&a), a);
            let m = a.within(&b);
            prop_assert!(m.yaw_rate_limit(u) <= a.yaw_rate_limit(u));
            prop_assert!(m.yaw_rate_limit(u) <= b.yaw_rate_limit(u));
            for v in [0.0, 10.0, 25.0, 50.0] {
                let (clamped, _) = m.clamp_speed(v, 0.3);
                let (lo, hi) = (a.clamp_speed(v, 0.3).0, b.clamp_speed(v, 0.3).0);
                // Whenever both sides agree a speed is fine, so does the intersection.
                if lo == v && hi == v {
                    prop_assert_eq!(clamped, v);
                }
            }
        }
    }

    #[test]
    fn the_unlimited_envelope_passes_every_command_unchanged() {
        let e = Envelope::default();
        assert!(e.is_unlimited());
        for v in [-1e300, -3.0, 0.0, 2.5, 1e300] {
            assert_eq!(e.clamp_yaw_rate(v, 20.0), (v, Saturation::None));
            assert_eq!(e.clamp_speed(v, 1.0), (v, Saturation::None));
        }
    }

    /// A coordinated turn at 30° bank and 25 m/s: |r| ≤ g tan 30° / 25 = 0.2265 rad/s.
    #[test]
    fn the_lateral_limit_is_the_coordinated_turn_rate() {
        let a = 9.81 * 30f64.to_radians().tan();
        let e = Envelope {
            lateral_accel_max: Some(a),
            ..Envelope::default()
        };
        let limit = 9.81 * 30f64.to_radians().tan() / 25.0;
        assert!((e.yaw_rate_limit(25.0) - limit).abs() < 1e-15);
        assert_eq!(e.clamp_yaw_rate(1.0, 25.0), (limit, Saturation::Upper));
        assert_eq!(e.clamp_yaw_rate(-1.0, 25.0), (-limit, Saturation::Lower));
        assert_eq!(e.clamp_yaw_rate(0.1, 25.0), (0.1, Saturation::None));
        // The tighter of the two limits wins; the speed floor keeps it finite at rest.
        let both = Envelope {
            yaw_rate_max: Some(0.1),
            ..e
        };
        assert_eq!(both.yaw_rate_limit(25.0), 0.1);
        assert!((e.yaw_rate_limit(0.0) - a / LATERAL_LIMIT_SPEED_FLOOR).abs() < 1e-12);
    }

    #[test]
    fn speed_commands_are_held_between_the_limits() {
        let e = Envelope {
            speed_min: Some(18.0),
            speed_max: Some(35.0),
            ..Envelope::default()
        };
        assert_eq!(e.clamp_speed(60.0, 0.0), (35.0, Saturation::Upper));
        assert_eq!(e.clamp_speed(1.0, 0.0), (18.0, Saturation::Lower));
        assert_eq!(e.clamp_speed(20.0, 0.0), (20.0, Saturation::None));
        // A 5 m/s wind along +x: heading +x (tailwind) flies 23–40 m/s over ground, heading −x
        // (headwind) 13–30; across the wind √(18² − 5²) to √(35² − 5²).
        let windy = Envelope {
            wind: Some([5.0, 0.0]),
            ..e
        };
        assert_eq!(windy.ground_speed_range(0.0), (23.0, 40.0));
        let (lo, hi) = windy.ground_speed_range(std::f64::consts::PI);
        assert!((lo - 13.0).abs() < 1e-12 && (hi - 30.0).abs() < 1e-12);
        let (lo, hi) = windy.ground_speed_range(std::f64::consts::FRAC_PI_2);
        assert!((lo - 299f64.sqrt()).abs() < 1e-9 && (hi - 1200f64.sqrt()).abs() < 1e-9);
        assert_eq!(windy.clamp_speed(20.0, 0.0), (23.0, Saturation::Lower));
        let bad = Envelope {
            wind: Some([18.0, 1.0]),
            ..e
        };
        assert_eq!(bad.validate().unwrap_err().field, "wind");
    }

    #[test]
    fn conditional_integration_blocks_only_the_winding_direction() {
        assert!(Saturation::Upper.blocks(1.0) && !Saturation::Upper.blocks(-1.0));
        assert!(Saturation::Lower.blocks(-1.0) && !Saturation::Lower.blocks(1.0));
        assert!(!Saturation::None.blocks(1.0) && !Saturation::None.blocks(-1.0));
    }

    #[test]
    fn within_takes_the_tighter_limit_and_validation_names_the_field() {
        let own = Envelope {
            speed_min: Some(10.0),
            speed_max: Some(30.0),
            lateral_accel_max: Some(9.0),
            ..Envelope::default()
        };
        let plant = Envelope {
            lateral_accel_max: Some(5.0),
            speed_min: Some(18.0),
            speed_max: Some(35.0),
            ..Envelope::default()
        };
        let merged = own.within(&plant);
        assert_eq!(merged.speed_max, Some(30.0));
        assert_eq!(merged.speed_min, Some(18.0));
        assert_eq!(merged.lateral_accel_max, Some(5.0));
        assert_eq!(merged.yaw_rate_max, None);
        assert!(merged.validate().is_ok());
        assert_eq!(Envelope::UNLIMITED.within(&plant), plant);
        assert_eq!(plant.within(&Envelope::UNLIMITED), plant);
        // Limits that cross once combined are refused.
        let low = Envelope {
            speed_max: Some(15.0),
            ..Envelope::default()
        };
        assert_eq!(
            low.within(&plant).validate().unwrap_err().field,
            "speed_max"
        );
        let bad = Envelope {
            speed_min: Some(40.0),
            ..merged
        };
        assert_eq!(bad.validate().unwrap_err().field, "speed_max");
        let bad = Envelope {
            yaw_rate_max: Some(-1.0),
            ..Envelope::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "yaw_rate_max");
    }
}
