//! What the agents fly. A plant kind ([`PlantModel`]) is what `\[plant\] type = NAME` selects:
//! its options, their checks, the limits it puts on the law's commands, and the per-run
//! [`PlantFleet`] that gives each agent its [`Plant`]. The engine holds every agent's planar
//! state (§4.1: position, heading, speed, yaw rate; what the followers tracking an agent see and
//! what is recorded) and steps each agent's plant from it, without knowing which plant it is.
//!
//! * [`point_mass`]: the paper's planar point mass (§4.1), integrated by RK4 (§15.1).
//! * [`fixed_wing`]: the 6-DOF Aerosonde behind its autopilot, driven through a virtual point
//!   mass (docs/architecture.md, "6-DOF plant").
//!
//! A new plant is one file implementing [`PlantModel`], [`PlantFleet`] and [`Plant`], plus one
//! line in the scenario crate's registry (`echelon_scenario::registry`).

pub mod fixed_wing;
pub mod point_mass;

pub use point_mass::{derivative, rk4_step, rk4_step_with};

use crate::reference::Trajectory;
use crate::ConfigError;
use echelon_control::envelope::Envelope;
use echelon_lanes::Real;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::fmt::Debug;

/// The 5-component state of one UAV (§4.1): position \[m\], heading \[rad\], speed \[m/s\], yaw rate \[rad/s\].
///
/// Also used to hold a time derivative (see [`point_mass::derivative`]). All fields default to 0.
/// When deserialised, every field must be given and unknown fields are rejected. `T` is the
/// number type: `f64` for one agent, SIMD lanes (`echelon_lanes::Real`) for several side by
/// side in the fast arithmetic.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointMassState<T = f64> {
    /// Inertial x position \[m\].
    pub x: T,
    /// Inertial y position \[m\].
    pub y: T,
    /// Heading ψ from the +x axis, counter-clockwise positive \[rad\] (§2.1). Not wrapped.
    pub psi: T,
    /// Airspeed u along the heading \[m/s\].
    pub u: T,
    /// Yaw rate r \[rad/s\].
    pub r: T,
}

impl PointMassState {
    /// Names of the components, in the order reported by [`PointMassState::first_non_finite`].
    const NAMES: [&'static str; 5] = ["x", "y", "psi", "u", "r"];

    /// True if every component is finite (no NaN or ±∞).
    pub fn is_finite(&self) -> bool {
        self.first_non_finite().is_none()
    }

    /// Name (`"x"`, `"y"`, `"psi"`, `"u"` or `"r"`) of the first non-finite component, if any.
    pub fn first_non_finite(&self) -> Option<&'static str> {
        let values = [self.x, self.y, self.psi, self.u, self.r];
        values
            .iter()
            .zip(Self::NAMES)
            .find(|(v, _)| !v.is_finite())
            .map(|(_, name)| name)
    }
}

impl<T: Real> PointMassState<T> {
    /// `self + a·k`, component-wise (RK4 stage helper).
    #[inline(always)]
    fn add_scaled(&self, k: &Self, a: f64) -> Self {
        let a = T::splat(a);
        Self {
            x: self.x + a * k.x,
            y: self.y + a * k.y,
            psi: self.psi + a * k.psi,
            u: self.u + a * k.u,
            r: self.r + a * k.r,
        }
    }
}

/// Applied plant inputs of §4.1, held over one step: already include the fault deviation (§12.1).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PlantInput<T = f64> {
    /// Applied normalised thrust T \[m/s²\] (enters as u̇ = T, A21).
    pub thrust: T,
    /// Applied normalised yaw moment τ \[rad/s²\] (enters as ṙ = τ, A21).
    pub torque: T,
}

/// Additive external disturbances at one instant (§12.3): terms in u̇, ṙ and ψ̇. Default zeros.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ChannelDisturbance<T = f64> {
    /// Term added to u̇ \[m/s²\] (d_u, plus v_id for followers).
    pub u: T,
    /// Term added to ṙ \[rad/s²\] (d_r, plus ψ_id for followers when `psi_id_channel = yaw_rate`).
    pub r: T,
    /// Term added to ψ̇ \[rad/s\] (ψ_id for followers when `psi_id_channel = heading`).
    pub psi: T,
}

/// One agent's vehicle as the engine steps it. The engine owns the agent's planar state and
/// passes it in; a plant with more state (an aircraft) keeps that state itself.
pub trait Plant: Send {
    /// What the formation controller measures at t_k, given the agent's planar state.
    fn measure(&self, planar: &PointMassState) -> PointMassState;

    /// Integrates one step of length `h` from the planar state at t_k under the applied
    /// inputs held over the step (after fault and saturation) and the disturbances at t,
    /// t + h/2 and t + h; returns the planar state at t_k+1. `sin_cos_psi` is
    /// `planar.psi.sin_cos()`, computed once per step by the engine. Must not allocate.
    fn step(
        &mut self,
        planar: &PointMassState,
        sin_cos_psi: (f64, f64),
        applied: &PlantInput,
        disturbance: &[ChannelDisturbance; 3],
        h: f64,
    ) -> PointMassState;

    /// The name of the first internal state (beyond the planar view) that is not finite, for
    /// divergence reports; none by default.
    fn first_non_finite(&self) -> Option<&'static str> {
        None
    }

    /// Whether this is the bare §4.1 point mass ([`point_mass::PointMass`]): no state beyond
    /// the planar one, measured as it is and stepped by [`rk4_step_with`], so that the fast
    /// arithmetic may step several such agents at once in SIMD lanes. False by default.
    fn is_point_mass(&self) -> bool {
        false
    }
}

/// What every agent of one run shares (an aircraft model, say), built once per run.
pub trait PlantFleet: Send + Sync {
    /// The plant of agent `id` (vertex id) starting from `initial`; with the planar state it
    /// really starts in (an aircraft starts at a speed it can fly).
    fn agent(
        &self,
        initial: &PointMassState,
        id: usize,
    ) -> Result<(Box<dyn Plant>, PointMassState), ConfigError>;
}

/// A kind of plant a scenario can select with `\[plant\] type = NAME`.
pub trait PlantModel: 'static {
    /// The `type` that selects it.
    const NAME: &'static str;

    /// Its options: the other keys of `\[plant\]` (serde defaults, unknown keys refused).
    type Params: Clone + PartialEq + Debug + Default + Serialize + DeserializeOwned + Send + Sync;

    /// What the plant is, for reports.
    fn description(params: &Self::Params) -> String;

    /// Checks the options for scenario step `h`; fields are named relative to `\[plant\]`.
    fn validate(params: &Self::Params, h: f64) -> Result<(), ConfigError>;

    /// What the vehicle can fly, as limits on the law's virtual commands (none by default).
    fn flight_envelope(params: &Self::Params) -> Result<Option<Envelope>, ConfigError> {
        let _ = params;
        Ok(None)
    }

    /// Whether the law's virtual commands are held inside [`PlantModel::flight_envelope`]
    /// (`\[controller.envelope\]` tightened to it); true by default.
    fn holds_commands(params: &Self::Params) -> bool {
        let _ = params;
        true
    }

    /// Warnings about valid options that are unlikely to do what is meant, for a run along
    /// `reference` up to `horizon` (none by default).
    fn warnings(params: &Self::Params, reference: &Trajectory, horizon: f64) -> Vec<String> {
        let _ = (params, reference, horizon);
        Vec::new()
    }

    /// What the agents of one run share, for step `h` (options already validated).
    fn fleet(params: &Self::Params, h: f64) -> Result<Box<dyn PlantFleet>, ConfigError>;
}
