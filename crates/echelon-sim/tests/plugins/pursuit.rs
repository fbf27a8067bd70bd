//! A toy law (test only): the shared guidance gives ψ_d and u_d, and proportional loops
//! follow them: r_d = −k_ψ·e_ψ, τ = −k_r·(r − r_d), T = −k_u·(u − u_d). No robust term, no
//! filters. One file, registered by one line in `plugins.rs`.

use echelon_control::config::ConfigError;
use echelon_control::controller::{
    ControlInput, ControlOutput, FormationController, InnerLoopOutput,
};
use echelon_control::guidance;
use echelon_control::law::Law;
use echelon_control::math::wrap_angle;
use echelon_control::CascadeParams;
use serde::{Deserialize, Serialize};

/// The pursuit law: `[controller] type = "pursuit"`.
#[derive(Debug, Clone)]
pub struct Pursuit {
    params: PursuitParams,
    cascade: CascadeParams,
}

/// Its gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PursuitParams {
    /// Heading gain k_ψ [1/s].
    pub k_heading: f64,
    /// Yaw-rate gain k_r [1/s].
    pub k_rate: f64,
    /// Speed gain k_u [1/s].
    pub k_speed: f64,
}

impl Default for PursuitParams {
    fn default() -> Self {
        Self {
            k_heading: 1.0,
            k_rate: 4.0,
            k_speed: 1.0,
        }
    }
}

impl FormationController for Pursuit {
    fn step(&mut self, input: &ControlInput, _h: f64) -> ControlOutput {
        let p = &self.params;
        let g = guidance::compute_with(
            &self.cascade.guidance,
            input.t,
            &input.pose,
            &input.target,
            &input.hints,
        );
        let heading_error = wrap_angle(input.pose.psi - g.psi_d);
        let r_d = -p.k_heading * heading_error;
        let yaw_error = input.yaw_rate - r_d;
        let speed_error = input.pose.u - g.u_d;
        ControlOutput {
            guidance: g,
            psi_d: g.psi_d,
            heading_error,
            yaw_rate_demand: r_d,
            yaw: InnerLoopOutput {
                error: yaw_error,
                command: -p.k_rate * yaw_error,
                ..InnerLoopOutput::default()
            },
            speed: InnerLoopOutput {
                error: speed_error,
                command: -p.k_speed * speed_error,
                ..InnerLoopOutput::default()
            },
            ..ControlOutput::default()
        }
    }
}

impl Law for Pursuit {
    const NAME: &'static str = "pursuit";
    type Params = PursuitParams;

    fn new(cascade: &CascadeParams, params: &PursuitParams) -> Self {
        Self {
            params: *params,
            cascade: *cascade,
        }
    }

    fn validate(p: &PursuitParams, _h: f64) -> Result<(), ConfigError> {
        for (name, v) in [
            ("k_heading", p.k_heading),
            ("k_rate", p.k_rate),
            ("k_speed", p.k_speed),
        ] {
            echelon_control::config::require_positive(name, v)?;
        }
        Ok(())
    }

    fn description(_: &PursuitParams) -> &'static str {
        "a toy pursuit law (proportional heading, yaw-rate and speed loops)"
    }
}
