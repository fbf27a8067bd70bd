//! Actuator fault model (spec §12.1–§12.2): loss of effectiveness plus bias, developing
//! exponentially from the onset time.
//!
//! For one channel with held command v̄ (what the actuator receives, A29):
//!
//! ```text
//! v_applied = v̄ + p(t − t_f) · [ (l − 1) v̄ + bias ],   p(s) = 0 (s < 0),  1 − e^{−a s} (s ≥ 0)
//! ```
//!
//! Once developed, v_applied = l·v̄ + bias. The defaults are the \[PROPOSED\] values of §12.2
//! (A14): l = 0.8, thrust bias 0.5 m/s², torque bias 0.05 rad/s², a = 1 1/s, t_f = 0 s.

use echelon_control::config::{
    require_finite, require_non_negative, require_positive, ConfigError,
};
use serde::{Deserialize, Deserializer, Serialize};

/// Fault of one actuator channel (§12.1, parameters §12.2).
///
/// `ChannelFault::default()` is a loss-of-effectiveness-only fault (bias 0); inside
/// [`FaultParams`] each channel's missing fields default to [`ChannelFault::thrust_default`]
/// or [`ChannelFault::torque_default`] instead.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ChannelFault {
    /// Effectiveness l, 0 < l ≤ 1 (1 = no loss; the paper requires 0 < l < 1 for a fault) \[-\]. Default 0.8.
    pub effectiveness: f64,
    /// Additive bias (T̄_c or τ̄_c) in the channel's input units \[m/s² or rad/s²\].
    /// Default 0 here; 0.5 for thrust and 0.05 for torque in [`FaultParams`].
    pub bias: f64,
    /// Onset time t_f \[s\], ≥ 0. Default 0.
    pub onset: f64,
    /// Growth rate a of p(s) = 1 − e^{−a s} \[1/s\], > 0. Default 1.0.
    pub growth_rate: f64,
    /// Whether the fault acts at all; a disabled channel passes the command through. Default true.
    pub enabled: bool,
}

impl Default for ChannelFault {
    fn default() -> Self {
        Self {
            effectiveness: 0.8,
            bias: 0.0,
            onset: 0.0,
            growth_rate: 1.0,
            enabled: true,
        }
    }
}

impl ChannelFault {
    /// §12.2 default for the thrust channel: l_u = 0.8, T̄_c = 0.5 m/s², a = 1 1/s, t_f = 0 s.
    pub fn thrust_default() -> Self {
        Self {
            bias: 0.5,
            ..Self::default()
        }
    }

    /// §12.2 default for the yaw-moment channel: l_r = 0.8, τ̄_c = 0.05 rad/s², a = 1 1/s, t_f = 0 s.
    pub fn torque_default() -> Self {
        Self {
            bias: 0.05,
            ..Self::default()
        }
    }

    /// Onset profile p(t − t_f) of §12.1: 0 before the onset, 1 − e^{−a(t − t_f)} after.
    ///
    /// Pure profile: it does not look at `enabled` (see [`ChannelFault::apply`]).
    pub fn onset_profile(&self, t: f64) -> f64 {
        let s = t - self.onset;
        if s < 0.0 {
            0.0
        } else {
            -(-self.growth_rate * s).exp_m1()
        }
    }

    /// Fault deviation Δ = p(t − t_f)·\[(l − 1)·held + bias\] (§12.1); 0 when disabled.
    pub fn deviation(&self, held: f64, t: f64) -> f64 {
        if !self.enabled {
            return 0.0;
        }
        self.deviation_with_profile(held, self.onset_profile(t))
    }

    /// Δ = p·\[(l − 1)·held + bias\] for an onset profile value `p` computed elsewhere (once per
    /// step for every agent sharing this fault); bit-identical to [`ChannelFault::deviation`]
    /// with p = `onset_profile(t)`. Ignores `enabled`.
    pub fn deviation_with_profile(&self, held: f64, p: f64) -> f64 {
        p * ((self.effectiveness - 1.0) * held + self.bias)
    }

    /// Applied output held + p·\[(l − 1)·held + bias\] for a precomputed profile `p`; `held` when
    /// disabled. Bit-identical to [`ChannelFault::apply`] with p = `onset_profile(t)`.
    pub fn apply_with_profile(&self, held: f64, p: f64) -> f64 {
        let deviation = if self.enabled {
            self.deviation_with_profile(held, p)
        } else {
            0.0
        };
        held + deviation
    }

    /// Applied actuator output held + p·\[(l − 1)·held + bias\] (§12.1); `held` when disabled.
    pub fn apply(&self, held: f64, t: f64) -> f64 {
        held + self.deviation(held, t)
    }

    /// Checks 0 < l ≤ 1, finite bias, finite onset ≥ 0 and finite a > 0 (also when disabled).
    ///
    /// Field names are relative (`effectiveness`, …); wrap with [`ConfigError::within`].
    pub fn validate(&self) -> Result<(), ConfigError> {
        let l = self.effectiveness;
        if !(l.is_finite() && l > 0.0 && l <= 1.0) {
            return Err(ConfigError::new(
                "effectiveness",
                format!(
                    "must be a finite number with 0 < l <= 1 (1 = no loss of effectiveness; got {l})"
                ),
            ));
        }
        require_finite("bias", self.bias)?;
        require_non_negative("onset", self.onset)?;
        require_positive("growth_rate", self.growth_rate)
    }
}

/// Faults of both actuator channels (§12.2). Default: [`ChannelFault::thrust_default`] and
/// [`ChannelFault::torque_default`]; fields missing from a channel's table take that channel's default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FaultParams {
    /// Thrust-channel fault (l_u, T̄_c). Default [`ChannelFault::thrust_default`].
    #[serde(deserialize_with = "deserialize_thrust")]
    pub thrust: ChannelFault,
    /// Yaw-moment-channel fault (l_r, τ̄_c). Default [`ChannelFault::torque_default`].
    #[serde(deserialize_with = "deserialize_torque")]
    pub torque: ChannelFault,
}

impl Default for FaultParams {
    fn default() -> Self {
        Self {
            thrust: ChannelFault::thrust_default(),
            torque: ChannelFault::torque_default(),
        }
    }
}

impl FaultParams {
    /// Validates both channels; errors are named `thrust.<field>` or `torque.<field>`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.thrust.validate().map_err(|e| e.within("thrust"))?;
        self.torque.validate().map_err(|e| e.within("torque"))
    }
}

/// A channel table with every field optional, filled in from a per-channel default.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ChannelFaultPatch {
    effectiveness: Option<f64>,
    bias: Option<f64>,
    onset: Option<f64>,
    growth_rate: Option<f64>,
    enabled: Option<bool>,
}

impl ChannelFaultPatch {
    fn over(self, base: ChannelFault) -> ChannelFault {
        ChannelFault {
            effectiveness: self.effectiveness.unwrap_or(base.effectiveness),
            bias: self.bias.unwrap_or(base.bias),
            onset: self.onset.unwrap_or(base.onset),
            growth_rate: self.growth_rate.unwrap_or(base.growth_rate),
            enabled: self.enabled.unwrap_or(base.enabled),
        }
    }
}

fn deserialize_thrust<'de, D: Deserializer<'de>>(d: D) -> Result<ChannelFault, D::Error> {
    ChannelFaultPatch::deserialize(d).map(|p| p.over(ChannelFault::thrust_default()))
}

fn deserialize_torque<'de, D: Deserializer<'de>>(d: D) -> Result<ChannelFault, D::Error> {
    ChannelFaultPatch::deserialize(d).map(|p| p.over(ChannelFault::torque_default()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_is_zero_before_onset_and_exponential_after() {
        let f = ChannelFault {
            onset: 30.0,
            growth_rate: 0.5,
            ..ChannelFault::thrust_default()
        };
        for t in [0.0, 10.0, 29.999] {
            assert_eq!(f.onset_profile(t), 0.0);
        }
        assert_eq!(f.onset_profile(30.0), 0.0);
        for t in [30.1_f64, 31.0, 35.0, 60.0] {
            let expected = 1.0 - (-0.5 * (t - 30.0)).exp();
            assert!((f.onset_profile(t) - expected).abs() < 1e-15, "t = {t}");
        }
        // Monotone and bounded by 1.
        let mut prev = 0.0;
        for k in 0..1000 {
            let p = f.onset_profile(30.0 + k as f64 * 0.05);
            assert!((prev..=1.0).contains(&p));
            prev = p;
        }
    }

    #[test]
    fn apply_matches_formula_and_reaches_steady_state() {
        let f = ChannelFault::thrust_default();
        let held = 2.0;
        let t = 1.5;
        let p = 1.0 - (-1.5_f64).exp();
        let expected = held + p * ((0.8 - 1.0) * held + 0.5);
        assert!((f.apply(held, t) - expected).abs() < 1e-14);
        assert!((f.deviation(held, t) - (expected - held)).abs() < 1e-14);
        // Fully developed: l·v + bias.
        for v in [-3.0, 0.0, 1.0, 7.5] {
            assert!((f.apply(v, 100.0) - (0.8 * v + 0.5)).abs() < 1e-12);
        }
        let tau = ChannelFault::torque_default();
        assert!((tau.apply(0.4, 200.0) - (0.8 * 0.4 + 0.05)).abs() < 1e-12);
        // Before onset the command passes through unchanged.
        let late = ChannelFault { onset: 30.0, ..f };
        assert_eq!(late.apply(2.0, 10.0), 2.0);
    }

    #[test]
    fn disabled_is_identity() {
        let f = ChannelFault {
            enabled: false,
            ..ChannelFault::thrust_default()
        };
        for (v, t) in [(1.0, 0.0), (-2.0, 5.0), (3.3, 1e3)] {
            assert_eq!(f.apply(v, t), v);
            assert_eq!(f.deviation(v, t), 0.0);
        }
    }

    #[test]
    fn defaults_match_spec() {
        let p = FaultParams::default();
        assert_eq!(p.thrust.effectiveness, 0.8);
        assert_eq!(p.thrust.bias, 0.5);
        assert_eq!(p.torque.effectiveness, 0.8);
        assert_eq!(p.torque.bias, 0.05);
        for c in [p.thrust, p.torque] {
            assert_eq!((c.onset, c.growth_rate, c.enabled), (0.0, 1.0, true));
        }
        assert!(p.validate().is_ok());
    }

    #[derive(Deserialize)]
    struct Wrap {
        #[serde(default)]
        fault: FaultParams,
    }

    #[test]
    fn serde_defaults_per_channel() {
        let w: Wrap = toml::from_str("").unwrap();
        assert_eq!(w.fault, FaultParams::default());
        let w: Wrap = toml::from_str("[fault]\n").unwrap();
        assert_eq!(w.fault, FaultParams::default());
        let w: Wrap = toml::from_str("[fault.thrust]\nonset = 30.0\n").unwrap();
        assert_eq!(w.fault.thrust.onset, 30.0);
        assert_eq!(w.fault.thrust.bias, 0.5);
        assert_eq!(w.fault.thrust.effectiveness, 0.8);
        assert_eq!(w.fault.torque, ChannelFault::torque_default());
        let w: Wrap = toml::from_str("[fault.torque]\neffectiveness = 0.6\n").unwrap();
        assert_eq!(w.fault.torque.bias, 0.05);
        assert_eq!(w.fault.torque.effectiveness, 0.6);
        assert_eq!(w.fault.thrust, ChannelFault::thrust_default());
        // Round trip.
        let original = FaultParams {
            thrust: ChannelFault {
                onset: 30.0,
                enabled: false,
                ..ChannelFault::thrust_default()
            },
            ..FaultParams::default()
        };
        let json = serde_json::to_string(&original).unwrap();
        assert_eq!(
            serde_json::from_str::<FaultParams>(&json).unwrap(),
            original
        );
    }

    #[test]
    fn serde_rejects_unknown_fields() {
        assert!(toml::from_str::<Wrap>("[fault.thrust]\nbais = 1.0\n").is_err());
        assert!(toml::from_str::<Wrap>("[fault]\nrudder = {}\n").is_err());
        assert!(serde_json::from_str::<ChannelFault>(r#"{"gain": 1.0}"#).is_err());
    }

    #[test]
    fn validation_names_fields() {
        let base = ChannelFault::thrust_default();
        let field = |f: ChannelFault| f.validate().unwrap_err().field;
        assert!(ChannelFault {
            effectiveness: 1.0,
            ..base
        }
        .validate()
        .is_ok());
        for l in [0.0, -0.1, 1.01, f64::NAN] {
            assert_eq!(
                field(ChannelFault {
                    effectiveness: l,
                    ..base
                }),
                "effectiveness"
            );
        }
        assert_eq!(
            field(ChannelFault {
                bias: f64::INFINITY,
                ..base
            }),
            "bias"
        );
        assert_eq!(
            field(ChannelFault {
                onset: -1.0,
                ..base
            }),
            "onset"
        );
        assert_eq!(
            field(ChannelFault {
                onset: f64::NAN,
                ..base
            }),
            "onset"
        );
        for a in [0.0, -1.0, f64::INFINITY] {
            assert_eq!(
                field(ChannelFault {
                    growth_rate: a,
                    ..base
                }),
                "growth_rate"
            );
        }
        let params = FaultParams {
            torque: ChannelFault {
                growth_rate: 0.0,
                ..ChannelFault::torque_default()
            },
            ..FaultParams::default()
        };
        let err = params.validate().unwrap_err().within("fault");
        assert_eq!(err.field, "fault.torque.growth_rate");
    }
}
