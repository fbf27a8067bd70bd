//! The interface every formation controller implements (proposed, time-triggered, baselines),
//! so that the engine, the comparison harness and plant adapters treat them alike.

use crate::guidance::{GuidanceOutput, PlanarPose, StepHints, TargetPoint};

/// What a controller receives at one step.
///
/// `T` is `f64` for one agent, or SIMD lanes for one agent per lane (the time is shared).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlInput<T = f64> {
    /// Time t_k \[s\].
    pub t: f64,
    /// Measured position, heading and speed of the follower.
    pub pose: PlanarPose<T>,
    /// Measured yaw rate r \[rad/s\].
    pub yaw_rate: T,
    /// The follower's desired point and its motion (§7.1).
    pub target: TargetPoint<T>,
    /// Values the caller already computed for this step (none by default); they change no
    /// result, only the work.
    pub hints: StepHints<T>,
}

/// Diagnostics of one inner loop (yaw rate → τ_d, or speed → T_d).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InnerLoopOutput<T = f64> {
    /// Tracking error e_r = r − r_d or e_u = u − u_d.
    pub error: T,
    /// Continuous command τ_d or T_d (before the event trigger).
    pub command: T,
    /// Command-filter derivative estimate (Y₂ or Z₂).
    pub reference_rate: T,
    /// Adaptive lumped-disturbance estimate d̂_r or d̂_u (0 where the law has none).
    pub disturbance_estimate: T,
    /// Network output ÂᵀS (0 where the law has none).
    pub network_output: T,
}

/// Everything a controller computed at one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlOutput<T = f64> {
    /// Guidance errors, bounds and desired heading and speed (§7).
    pub guidance: GuidanceOutput<T>,
    /// Desired heading fed to the filter, unwrapped (continuous across ±π).
    pub psi_d: T,
    /// Heading error e_ψ = wrap(ψ − ψ_d) (§8.1); up to ±3π/2 while a turn-limited vehicle
    /// finishes a turn ([`crate::cascade::TURN_COMMIT_MARGIN`]).
    pub heading_error: T,
    /// Desired yaw rate r_d (§8.4), clamped to the law's envelope ([`crate::envelope`]).
    pub yaw_rate_demand: T,
    /// Heading-filter derivative X₂.
    pub heading_rate_estimate: T,
    /// Heading-loop estimate d̂_ψ (0 where the law has none).
    pub heading_estimate: T,
    /// Yaw-rate loop (§9).
    pub yaw: InnerLoopOutput<T>,
    /// Speed loop (§10).
    pub speed: InnerLoopOutput<T>,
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
