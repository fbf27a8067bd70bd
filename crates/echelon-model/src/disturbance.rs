//! External disturbances (spec §12.3, channel assignment A15) as sums of sinusoids.
//!
//! Defaults (§12.3): d_u = 0.3 sin(0.1 t + π/6) \[m/s²\], d_r = 0.2 sin(0.2 t + π/4) \[rad/s²\] on
//! every simulated UAV; followers also get v_id = 0.02 sin(t/10) in u̇ and ψ_id = 0.001 sin(t/10)
//! in ṙ (or in ψ̇ with `psi_id_channel = heading`). Evaluate them at the RK4 sub-step times (§12.4).

use crate::plant::ChannelDisturbance;
use echelon_control::config::{require_finite, ConfigError};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// One term A·sin(ω t + φ) (§12.3). Missing fields default to 0.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Sinusoid {
    /// Amplitude A in the channel's units (m/s², rad/s² or rad/s). Default 0.
    pub amplitude: f64,
    /// Angular frequency ω \[rad/s\]. Default 0.
    pub omega: f64,
    /// Phase φ \[rad\]. Default 0.
    pub phase: f64,
}

impl Sinusoid {
    /// A·sin(ω t + φ).
    pub const fn new(amplitude: f64, omega: f64, phase: f64) -> Self {
        Self {
            amplitude,
            omega,
            phase,
        }
    }

    /// Value A·sin(ω t + φ) at time `t` \[s\].
    pub fn value(&self, t: f64) -> f64 {
        self.amplitude * (self.omega * t + self.phase).sin()
    }

    /// Checks that amplitude, omega and phase are finite (field names relative).
    pub fn validate(&self) -> Result<(), ConfigError> {
        require_finite("amplitude", self.amplitude)?;
        require_finite("omega", self.omega)?;
        require_finite("phase", self.phase)
    }
}

/// Where the follower term ψ_id enters (§12.3, A15): ṙ (default) or ψ̇.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PsiIdChannel {
    /// ψ_id is added to ṙ (matched with τ; the paper-faithful default).
    #[default]
    YawRate,
    /// ψ_id is added to ψ̇ (unmatched option `psi_id_channel = heading`).
    Heading,
}

/// Disturbance configuration (§12.3). Each channel is a sum of sinusoids; empty means zero.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DisturbanceParams {
    /// Master switch; `false` gives zero disturbances everywhere. Default true.
    pub enabled: bool,
    /// d_u in u̇, all UAVs \[m/s²\]. Default \[0.3 sin(0.1 t + π/6)\].
    pub d_u: Vec<Sinusoid>,
    /// d_r in ṙ, all UAVs \[rad/s²\]. Default \[0.2 sin(0.2 t + π/4)\].
    pub d_r: Vec<Sinusoid>,
    /// v_id in u̇, followers only \[m/s²\]. Default \[0.02 sin(t/10)\].
    pub follower_u: Vec<Sinusoid>,
    /// ψ_id, followers only, in ṙ \[rad/s²\] or ψ̇ \[rad/s\] per `psi_id_channel`. Default \[0.001 sin(t/10)\].
    pub follower_psi: Vec<Sinusoid>,
    /// Channel of ψ_id (A15). Default `yaw_rate`.
    pub psi_id_channel: PsiIdChannel,
}

impl Default for DisturbanceParams {
    fn default() -> Self {
        Self {
            enabled: true,
            d_u: vec![Sinusoid::new(0.3, 0.1, PI / 6.0)],
            d_r: vec![Sinusoid::new(0.2, 0.2, PI / 4.0)],
            follower_u: vec![Sinusoid::new(0.02, 0.1, 0.0)],
            follower_psi: vec![Sinusoid::new(0.001, 0.1, 0.0)],
            psi_id_channel: PsiIdChannel::YawRate,
        }
    }
}

fn sum(terms: &[Sinusoid], t: f64) -> f64 {
    terms.iter().map(|s| s.value(t)).sum()
}

impl DisturbanceParams {
    /// Disturbance at time `t` \[s\] (§12.3, A15). Leader (`is_follower = false`): u = Σd_u, r = Σd_r,
    /// psi = 0. Followers add Σv_id to u and Σψ_id to r (`yaw_rate`) or psi (`heading`).
    /// Does not allocate.
    pub fn at(&self, t: f64, is_follower: bool) -> ChannelDisturbance {
        if !self.enabled {
            return ChannelDisturbance::default();
        }
        let mut d = ChannelDisturbance {
            u: sum(&self.d_u, t),
            r: sum(&self.d_r, t),
            psi: 0.0,
        };
        if is_follower {
            d.u += sum(&self.follower_u, t);
            let psi_id = sum(&self.follower_psi, t);
            match self.psi_id_channel {
                PsiIdChannel::YawRate => d.r += psi_id,
                PsiIdChannel::Heading => d.psi = psi_id,
            }
        }
        d
    }

    /// The three RK4 samples d(t), d(t + h/2), d(t + h) for [`crate::plant::rk4_step`] (§12.4).
    pub fn rk4_samples(&self, t: f64, h: f64, is_follower: bool) -> [ChannelDisturbance; 3] {
        [
            self.at(t, is_follower),
            self.at(t + 0.5 * h, is_follower),
            self.at(t + h, is_follower),
        ]
    }

    /// Checks every sinusoid is finite; errors are named e.g. `d_u\[0\].amplitude`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let channels: [(&str, &[Sinusoid]); 4] = [
            ("d_u", &self.d_u),
            ("d_r", &self.d_r),
            ("follower_u", &self.follower_u),
            ("follower_psi", &self.follower_psi),
        ];
        for (name, terms) in channels {
            for (k, s) in terms.iter().enumerate() {
                s.validate()
                    .map_err(|e| e.within(&format!("[{k}]")).within(name))?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TIMES: [f64; 5] = [0.0, 1.0, 7.3, 31.4, 100.0];

    #[test]
    fn defaults_match_closed_form() {
        let p = DisturbanceParams::default();
        for t in TIMES {
            let d_u = 0.3 * (0.1 * t + PI / 6.0).sin();
            let d_r = 0.2 * (0.2 * t + PI / 4.0).sin();
            let v_id = 0.02 * (t / 10.0).sin();
            let psi_id = 0.001 * (t / 10.0).sin();
            let f = p.at(t, true);
            assert!((f.u - (d_u + v_id)).abs() < 1e-15, "t = {t}");
            assert!((f.r - (d_r + psi_id)).abs() < 1e-15, "t = {t}");
            assert_eq!(f.psi, 0.0);
            let l = p.at(t, false);
            assert!((l.u - d_u).abs() < 1e-15);
            assert!((l.r - d_r).abs() < 1e-15);
            assert_eq!(l.psi, 0.0);
        }
        // Spot values: d_u(0) = 0.3 sin(π/6) = 0.15, d_r(0) = 0.2 sin(π/4) = 0.1·√2.
        let d0 = p.at(0.0, true);
        assert!((d0.u - 0.15).abs() < 1e-15);
        assert!((d0.r - 0.1 * 2f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn channel_switch_moves_psi_id() {
        let yaw = DisturbanceParams::default();
        let heading = DisturbanceParams {
            psi_id_channel: PsiIdChannel::Heading,
            ..DisturbanceParams::default()
        };
        for t in TIMES.into_iter().skip(1) {
            let psi_id = 0.001 * (t / 10.0).sin();
            let a = yaw.at(t, true);
            let b = heading.at(t, true);
            assert_eq!(a.u, b.u);
            assert!((a.r - b.r - psi_id).abs() < 1e-15);
            assert_eq!(a.psi, 0.0);
            assert!((b.psi - psi_id).abs() < 1e-18);
            assert!(b.psi != 0.0);
            // The leader never gets ψ_id, whatever the channel.
            assert_eq!(heading.at(t, false), yaw.at(t, false));
            assert_eq!(heading.at(t, false).psi, 0.0);
        }
    }

    #[test]
    fn disabled_gives_zero_and_sums_add() {
        let off = DisturbanceParams {
            enabled: false,
            ..DisturbanceParams::default()
        };
        assert_eq!(off.at(12.0, true), ChannelDisturbance::default());
        let two = DisturbanceParams {
            d_u: vec![Sinusoid::new(1.0, 2.0, 0.5), Sinusoid::new(-0.5, 3.0, 0.0)],
            d_r: vec![],
            follower_u: vec![],
            follower_psi: vec![],
            ..DisturbanceParams::default()
        };
        let t = 0.7;
        let expect = (2.0 * t + 0.5_f64).sin() - 0.5 * (3.0 * t).sin();
        let d = two.at(t, true);
        assert!((d.u - expect).abs() < 1e-15);
        assert_eq!((d.r, d.psi), (0.0, 0.0));
    }

    #[test]
    fn rk4_samples_are_at_sub_step_times() {
        let p = DisturbanceParams::default();
        let s = p.rk4_samples(3.0, 0.01, true);
        assert_eq!(s, [p.at(3.0, true), p.at(3.005, true), p.at(3.01, true)]);
    }

    #[test]
    fn validation_names_fields() {
        assert!(DisturbanceParams::default().validate().is_ok());
        let mut p = DisturbanceParams::default();
        p.follower_psi.push(Sinusoid::new(1.0, f64::NAN, 0.0));
        assert_eq!(p.validate().unwrap_err().field, "follower_psi[1].omega");
        let p = DisturbanceParams {
            d_u: vec![Sinusoid::new(f64::INFINITY, 1.0, 0.0)],
            ..DisturbanceParams::default()
        };
        let err = p.validate().unwrap_err().within("disturbance");
        assert_eq!(err.field, "disturbance.d_u[0].amplitude");
    }

    #[test]
    fn serde_defaults_and_channel_names() {
        let p: DisturbanceParams = toml::from_str("psi_id_channel = \"heading\"\n").unwrap();
        assert_eq!(p.psi_id_channel, PsiIdChannel::Heading);
        assert_eq!(p.d_u, DisturbanceParams::default().d_u);
        let p: DisturbanceParams =
            toml::from_str("d_r = [{ amplitude = 0.5, omega = 2.0 }]\n").unwrap();
        assert_eq!(p.d_r, vec![Sinusoid::new(0.5, 2.0, 0.0)]);
        assert!(toml::from_str::<DisturbanceParams>("psi_id_channel = \"yaw\"\n").is_err());
        assert!(toml::from_str::<DisturbanceParams>("d_x = []\n").is_err());
        assert_eq!(
            serde_json::to_string(&PsiIdChannel::YawRate).unwrap(),
            "\"yaw_rate\""
        );
    }
}
