//! The interface every formation controller implements (proposed, time-triggered, baselines),
//! so that the engine, the comparison harness and plant adapters treat them alike.

use crate::guidance::{GuidanceOutput, PlanarPose, StepHints, TargetPoint};

/// What a controller receives at one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlInput {
    /// Time t_k \[s\].
    pub t: f64,
    /// Measured position, heading and speed of the follower.
    pub pose: PlanarPose,
    /// Measured yaw rate r \[rad/s\].
    pub yaw_rate: f64,
    /// The follower's desired point and its motion (§7.1).
    pub target: TargetPoint,
    /// Values the caller already computed for this step (none by default); they change no
    /// result, only the work.
    pub hints: StepHints,
}

/// Diagnostics of one inner loop (yaw rate → τ_d, or speed → T_d).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InnerLoopOutput {
    /// Tracking error e_r = r − r_d or e_u = u − u_d.
    pub error: f64,
    /// Continuous command τ_d or T_d (before the event trigger).
    pub command: f64,
    /// Command-filter derivative estimate (Y₂ or Z₂).
    pub reference_rate: f64,
    /// Adaptive lumped-disturbance estimate d̂_r or d̂_u (0 where the law has none).
    pub disturbance_estimate: f64,
    /// Network output ÂᵀS (0 where the law has none).
    pub network_output: f64,
}

/// Everything a controller computed at one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlOutput {
    /// Guidance errors, bounds and desired heading and speed (§7).
    pub guidance: GuidanceOutput,
    /// Desired heading fed to the filter, unwrapped (continuous across ±π).
    pub psi_d: f64,
    /// Heading error e_ψ = wrap(ψ − ψ_d) (§8.1); up to ±3π/2 while a turn-limited vehicle
    /// finishes a turn ([`crate::cascade::TURN_COMMIT_MARGIN`]).
    pub heading_error: f64,
    /// Desired yaw rate r_d (§8.4), clamped to the law's envelope ([`crate::envelope`]).
    pub yaw_rate_demand: f64,
    /// Heading-filter derivative X₂.
    pub heading_rate_estimate: f64,
    /// Heading-loop estimate d̂_ψ (0 where the law has none).
    pub heading_estimate: f64,
    /// Yaw-rate loop (§9).
    pub yaw: InnerLoopOutput,
    /// Speed loop (§10).
    pub speed: InnerLoopOutput,
}

/// A formation controller: maps a measurement and a target to continuous τ_d and T_d.
///
/// `step` evaluates the law with the current internal state, then advances that state by one
/// step of length `h` using only values at t_k (§15.5 steps 2 and 6). It must not allocate.
pub trait FormationController: Send {
    /// Computes the commands at t_k and advances the internal state to t_k + h.
    fn step(&mut self, input: &ControlInput, h: f64) -> ControlOutput;

    /// A hint that `step` is about to run (a few agents ahead): the controller may ask the
    /// processor to bring its working memory into cache. Changes no result; nothing by default.
    #[inline]
    fn prefetch(&self) {}
}
