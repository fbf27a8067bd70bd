//! The virtual leader's reference trajectory (spec §15.2, leader model §5.3).
//!
//! The paper's trajectory is x_d = 20 sin(t/10) + 20 cos(t/5), y_d = 20 t. The virtual
//! leader (vertex 0) sits exactly on it, with course ψ_0 = atan2(ẏ_d, ẋ_d) and speed
//! V_0 = ‖ṗ_d‖. A straight constant-speed line is provided for tests and simple scenarios.

use echelon_control::config::{require_finite, require_non_negative, ConfigError};
use serde::{Deserialize, Serialize};

/// Reference trajectory of the virtual leader (§15.2). Default: [`Trajectory::Paper`].
///
/// Serialised with a `type` tag, e.g. `{ type = "paper" }` or
/// `{ type = "straight", x0 = 0.0, y0 = 0.0, heading = 1.57, speed = 20.0 }`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(
    tag = "type",
    rename_all = "snake_case",
    deny_unknown_fields,
    from = "TrajectoryRepr"
)]
pub enum Trajectory {
    /// §15.2: x_d = 20 sin(t/10) + 20 cos(t/5) \[m\], y_d = 20 t \[m\].
    #[default]
    Paper,
    /// Straight line p(t) = p0 + speed·t·(cos heading, sin heading). All fields are required.
    Straight {
        /// Start x \[m\].
        x0: f64,
        /// Start y \[m\].
        y0: f64,
        /// Direction of travel from the +x axis \[rad\].
        heading: f64,
        /// Constant speed \[m/s\], ≥ 0.
        speed: f64,
    },
}

/// Deserialisation form of [`Trajectory`]: `Paper {}` (not a unit variant) so that unknown
/// keys next to `type = "paper"` are rejected too.
#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
enum TrajectoryRepr {
    Paper {},
    Straight {
        x0: f64,
        y0: f64,
        heading: f64,
        speed: f64,
    },
}

impl From<TrajectoryRepr> for Trajectory {
    fn from(repr: TrajectoryRepr) -> Self {
        match repr {
            TrajectoryRepr::Paper {} => Trajectory::Paper,
            TrajectoryRepr::Straight {
                x0,
                y0,
                heading,
                speed,
            } => Trajectory::Straight {
                x0,
                y0,
                heading,
                speed,
            },
        }
    }
}

/// Reference state at one instant (§15.2): position, velocity, acceleration, course and speed.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ReferenceState {
    /// x_d \[m\].
    pub x: f64,
    /// y_d \[m\].
    pub y: f64,
    /// ẋ_d (paper V_xd) \[m/s\].
    pub vx: f64,
    /// ẏ_d (paper V_yd) \[m/s\].
    pub vy: f64,
    /// ẍ_d \[m/s²\].
    pub ax: f64,
    /// ÿ_d \[m/s²\].
    pub ay: f64,
    /// ψ_0 = atan2(vy, vx) ∈ (−π, π] \[rad\] (paper ψ_d).
    pub course: f64,
    /// V_0 = hypot(vx, vy) \[m/s\] (paper V_d).
    pub speed: f64,
    /// ψ̇_0 = (vx·ay − vy·ax)/(vx² + vy²) \[rad/s\]; 0 when the speed is 0.
    pub course_rate: f64,
    /// V̇_0 = (vx·ax + vy·ay)/V_0 \[m/s²\]; 0 when the speed is 0.
    pub speed_rate: f64,
}

impl ReferenceState {
    /// Builds the state from position, velocity and acceleration, deriving course and speed (§15.2).
    /// `course` is atan2(vy, vx) (0 when the velocity is zero).
    fn from_kinematics(x: f64, y: f64, vx: f64, vy: f64, ax: f64, ay: f64) -> Self {
        let speed = vx.hypot(vy);
        let speed_sq = vx * vx + vy * vy;
        let (course_rate, speed_rate) = if speed > 0.0 {
            ((vx * ay - vy * ax) / speed_sq, (vx * ax + vy * ay) / speed)
        } else {
            (0.0, 0.0)
        };
        Self {
            x,
            y,
            vx,
            vy,
            ax,
            ay,
            course: vy.atan2(vx),
            speed,
            course_rate,
            speed_rate,
        }
    }
}

impl Trajectory {
    /// Evaluates the reference at time `t` \[s\] (§15.2). Does not allocate.
    ///
    /// For `Straight`, `course` is the wrapped `heading` even when `speed` is 0
    /// (equal to atan2(vy, vx) whenever the speed is positive).
    pub fn at(&self, t: f64) -> ReferenceState {
        match *self {
            Trajectory::Paper => {
                let (s10, c10) = (t / 10.0).sin_cos();
                let (s5, c5) = (t / 5.0).sin_cos();
                ReferenceState::from_kinematics(
                    20.0 * s10 + 20.0 * c5,
                    20.0 * t,
                    2.0 * c10 - 4.0 * s5,
                    20.0,
                    -0.2 * s10 - 0.8 * c5,
                    0.0,
                )
            }
            Trajectory::Straight {
                x0,
                y0,
                heading,
                speed,
            } => {
                let (s, c) = heading.sin_cos();
                let mut state = ReferenceState::from_kinematics(
                    x0 + speed * t * c,
                    y0 + speed * t * s,
                    speed * c,
                    speed * s,
                    0.0,
                    0.0,
                );
                state.course = s.atan2(c);
                state
            }
        }
    }

    /// Third derivative (jerk) \[x⃛_d, y⃛_d\] at `t` \[m/s³\] (§15.2: x⃛_d = −0.02 cos(t/10) + 0.16 sin(t/5)).
    pub fn jerk(&self, t: f64) -> [f64; 2] {
        match self {
            Trajectory::Paper => [-0.02 * (t / 10.0).cos() + 0.16 * (t / 5.0).sin(), 0.0],
            Trajectory::Straight { .. } => [0.0, 0.0],
        }
    }

    /// Checks the parameters: `Straight` needs finite `x0`, `y0`, `heading` and a finite `speed` ≥ 0.
    ///
    /// Field names are relative (`x0`, `speed`, …); the caller prefixes its section with
    /// [`ConfigError::within`].
    pub fn validate(&self) -> Result<(), ConfigError> {
        match *self {
            Trajectory::Paper => Ok(()),
            Trajectory::Straight {
                x0,
                y0,
                heading,
                speed,
            } => {
                require_finite("x0", x0)?;
                require_finite("y0", y0)?;
                require_finite("heading", heading)?;
                require_non_negative("speed", speed)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_to(v: f64, decimals: i32) -> f64 {
        let p = 10f64.powi(decimals);
        (v * p).round() / p
    }

    #[test]
    fn paper_initial_state() {
        let s = Trajectory::Paper.at(0.0);
        assert_eq!((s.x, s.y), (20.0, 0.0));
        assert_eq!(round_to(s.course, 4), 1.4711);
        assert_eq!(round_to(s.speed, 3), 20.100);
        assert_eq!((s.vx, s.vy), (2.0, 20.0));
        assert_eq!((s.ax, s.ay), (-0.8, 0.0));
    }

    #[test]
    fn paper_final_state() {
        let s = Trajectory::Paper.at(100.0);
        assert_eq!(round_to(s.course, 4), 1.8312);
        assert_eq!(round_to(s.speed, 3), 20.698);
    }

    #[test]
    fn paper_ranges_over_horizon() {
        let traj = Trajectory::Paper;
        let (mut cmin, mut cmax) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut vmin, mut vmax) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut rmax, mut t_rmax) = (0.0_f64, 0.0);
        for k in 0..=100_000 {
            let t = k as f64 * 1e-3;
            let s = traj.at(t);
            cmin = cmin.min(s.course);
            cmax = cmax.max(s.course);
            vmin = vmin.min(s.speed);
            vmax = vmax.max(s.speed);
            if s.course_rate.abs() > rmax {
                rmax = s.course_rate.abs();
                t_rmax = t;
            }
        }
        assert_eq!(round_to(cmin, 4), 1.3037);
        assert_eq!(round_to(cmax, 4), 1.8378);
        assert_eq!(round_to(vmin, 3), 20.000);
        assert_eq!(round_to(vmax, 3), 20.735);
        assert_eq!(round_to(rmax, 4), 0.0500);
        assert!(rmax <= 0.05 + 1e-12);
        // Peak at t = 15π: ẋ_d = 0 and ẍ_d = 1, so ψ̇_0 = −20/400.
        assert!(
            (t_rmax - 15.0 * std::f64::consts::PI).abs() < 0.05,
            "t_rmax {t_rmax}"
        );
        let peak = traj.at(15.0 * std::f64::consts::PI);
        assert!((peak.course_rate + 0.05).abs() < 1e-12);
    }

    #[test]
    fn paper_course_rate_closed_form() {
        // §15.2: ψ̇_0 = −20 ẍ_d/(ẋ_d² + 400) and V̇_0 = ẋ_d ẍ_d / V_0.
        for k in 0..50 {
            let s = Trajectory::Paper.at(k as f64 * 2.1);
            let expect = -20.0 * s.ax / (s.vx * s.vx + 400.0);
            assert!((s.course_rate - expect).abs() < 1e-15);
            assert!((s.speed_rate - s.vx * s.ax / s.speed).abs() < 1e-15);
        }
    }

    fn check_finite_differences(traj: &Trajectory) {
        let h = 1e-4;
        for k in 0..40 {
            let t = 0.37 + k as f64 * 2.5;
            let (m, c, p) = (traj.at(t - h), traj.at(t), traj.at(t + h));
            let fd = |a: f64, b: f64| (b - a) / (2.0 * h);
            assert!((fd(m.x, p.x) - c.vx).abs() < 1e-6, "vx at {t}");
            assert!((fd(m.y, p.y) - c.vy).abs() < 1e-6, "vy at {t}");
            assert!((fd(m.vx, p.vx) - c.ax).abs() < 1e-6, "ax at {t}");
            assert!((fd(m.vy, p.vy) - c.ay).abs() < 1e-6, "ay at {t}");
            assert!((fd(m.course, p.course) - c.course_rate).abs() < 1e-6);
            assert!((fd(m.speed, p.speed) - c.speed_rate).abs() < 1e-6);
            let jerk = traj.jerk(t);
            assert!((fd(m.ax, p.ax) - jerk[0]).abs() < 1e-6, "jerk at {t}");
            assert!((fd(m.ay, p.ay) - jerk[1]).abs() < 1e-6);
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        check_finite_differences(&Trajectory::Paper);
        check_finite_differences(&Trajectory::Straight {
            x0: 1.0,
            y0: -2.0,
            heading: 0.8,
            speed: 15.0,
        });
    }

    #[test]
    fn straight_line_kinematics() {
        let traj = Trajectory::Straight {
            x0: 1.0,
            y0: 2.0,
            heading: 3.0 * std::f64::consts::PI,
            speed: 4.0,
        };
        let s = traj.at(2.5);
        assert!((s.x - (1.0 - 10.0)).abs() < 1e-12);
        assert!((s.y - 2.0).abs() < 1e-12);
        assert!((s.speed - 4.0).abs() < 1e-12);
        assert!((s.course.abs() - std::f64::consts::PI).abs() < 1e-12);
        assert_eq!((s.course_rate, s.speed_rate), (0.0, 0.0));
        let hover = Trajectory::Straight {
            x0: 0.0,
            y0: 0.0,
            heading: 0.5,
            speed: 0.0,
        }
        .at(10.0);
        assert_eq!(hover.course, 0.5);
        assert_eq!(
            (hover.speed, hover.course_rate, hover.speed_rate),
            (0.0, 0.0, 0.0)
        );
    }

    #[test]
    fn validation() {
        assert!(Trajectory::Paper.validate().is_ok());
        let good = Trajectory::Straight {
            x0: 0.0,
            y0: 0.0,
            heading: 1.0,
            speed: 0.0,
        };
        assert!(good.validate().is_ok());
        let neg = Trajectory::Straight {
            x0: 0.0,
            y0: 0.0,
            heading: 1.0,
            speed: -1.0,
        };
        assert_eq!(neg.validate().unwrap_err().field, "speed");
        let nan = Trajectory::Straight {
            x0: 0.0,
            y0: f64::NAN,
            heading: 1.0,
            speed: 1.0,
        };
        let err = nan.validate().unwrap_err().within("reference");
        assert_eq!(err.field, "reference.y0");
    }

    #[test]
    fn serde_tagged_representation() {
        #[derive(Deserialize)]
        struct Wrap {
            reference: Trajectory,
        }
        let w: Wrap = toml::from_str("[reference]\ntype = \"paper\"\n").unwrap();
        assert_eq!(w.reference, Trajectory::Paper);
        let w: Wrap = toml::from_str(
            "[reference]\ntype = \"straight\"\nx0 = 1.0\ny0 = 2.0\nheading = 0.5\nspeed = 20.0\n",
        )
        .unwrap();
        assert_eq!(
            w.reference,
            Trajectory::Straight {
                x0: 1.0,
                y0: 2.0,
                heading: 0.5,
                speed: 20.0
            }
        );
        assert!(toml::from_str::<Wrap>(
            "[reference]\ntype = \"straight\"\nx0 = 1.0\ny0 = 2.0\nheading = 0.5\nspeed = 20.0\nfoo = 1\n"
        )
        .is_err());
        assert!(toml::from_str::<Wrap>("[reference]\ntype = \"circle\"\n").is_err());
        assert!(toml::from_str::<Wrap>("[reference]\ntype = \"paper\"\nspeed = 3.0\n").is_err());
        assert!(toml::from_str::<Wrap>("[reference]\ntype = \"straight\"\nx0 = 1.0\n").is_err());
        let json = serde_json::to_string(&Trajectory::Paper).unwrap();
        assert_eq!(json, r#"{"type":"paper"}"#);
    }
}
