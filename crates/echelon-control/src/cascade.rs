//! The reference chain shared by every cascade law (proposed §8–10, reconstructed baseline
//! §17.2): guidance (§7), the unwrapped desired heading, and the three command filters
//! X (on ψ_d, §8.2), Y (on r_d, §9.1) and Z (on u_d, §10).
//!
//! A law uses it in three moves per step, in the normative order of §15.5:
//! 1. [`CommandChain::references`] evaluates the guidance and the heading error, asks the law
//!    for its desired yaw rate r_d, and returns the filter derivatives X₂, Y₂, Z₂ at t_k;
//! 2. the law computes τ_d and T_d from those references;
//! 3. [`CommandChain::advance`] steps the three filters to t_k + h with the inputs at t_k.
//!
//! On the first step every filter starts at rest on its first input (A11).
//!
//! The chain also imposes the vehicle's [`Envelope`] on the virtual commands: u_d after the
//! guidance and r_d after the law's heading loop are clamped, and [`References`] says on which
//! side, so that the law can stop its heading estimate winding up (the default envelope has no
//! limits and changes nothing).

use crate::config::ConfigError;
use crate::controller::{ControlInput, ControlOutput, InnerLoopOutput};
use crate::envelope::{Clamped, Envelope};
use crate::filter::{CommandFilter, FilterParams};
use crate::guidance::{self, GuidanceMode, GuidanceOutput, GuidanceParams};
use crate::math::{unwrap_near, wrap_angle};
use core::f64::consts::TAU;
use echelon_lanes::Real;
use serde::{Deserialize, Serialize};

/// The parameters every cascade law shares, whatever its inner loops: the guidance (§7), the
/// three command filters X, Y, Z (§8.2, §9.1, §10) and the envelope of the virtual commands.
/// In a scenario they sit in `\[controller\]` beside the law's own keys
/// (`\[controller.guidance\]`, `\[controller.heading_filter\]`, …), so switching the law keeps
/// them.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CascadeParams {
    /// Guidance law (§7).
    pub guidance: GuidanceParams,
    /// Command filter on ψ_d (X).
    pub heading_filter: FilterParams,
    /// Command filter on r_d (Y).
    pub yaw_rate_filter: FilterParams,
    /// Command filter on u_d (Z).
    pub speed_filter: FilterParams,
    /// Limits of the vehicle on r_d and u_d (none by default; a fixed-wing plant supplies its
    /// own, docs/architecture.md "6-DOF plant").
    pub envelope: Envelope,
}

impl CascadeParams {
    /// The keys of the block in a `\[controller\]` table.
    pub const KEYS: [&'static str; 5] = [
        "guidance",
        "heading_filter",
        "yaw_rate_filter",
        "speed_filter",
        "envelope",
    ];

    /// Checks the guidance (named `guidance.…`).
    pub fn validate_guidance(&self) -> Result<(), ConfigError> {
        self.guidance.validate().map_err(|e| e.within("guidance"))
    }

    /// Checks the filters at step `h` and the envelope (named `heading_filter.…`, …,
    /// `envelope.…`).
    pub fn validate_filters_and_envelope(&self, h: f64) -> Result<(), ConfigError> {
        validate_filters(self.filters(), h)?;
        self.envelope.validate().map_err(|e| e.within("envelope"))
    }

    /// The three filters X, Y, Z in that order.
    pub fn filters(&self) -> [&FilterParams; 3] {
        [
            &self.heading_filter,
            &self.yaw_rate_filter,
            &self.speed_filter,
        ]
    }
}

/// Guidance and heading reference at t_k, handed to the law's heading loop (of one agent, or
/// of one per lane).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HeadingReference<T = f64> {
    /// Guidance errors, bounds and desired heading and speed (§7).
    pub guidance: GuidanceOutput<T>,
    /// Desired heading ψ_d, unwrapped so that the filter never sees a 2π jump.
    pub psi_d: T,
    /// Heading error e_ψ = wrap(ψ − ψ_d) (§8.1); while the vehicle turns at its envelope's
    /// limit it may reach ±(π + [`TURN_COMMIT_MARGIN`]) so that a turn once begun is finished.
    pub heading_error: T,
    /// Heading-filter derivative X₂, the estimate of ψ̇_d.
    pub heading_rate: T,
}

/// Every reference of one step: the heading reference, the law's r_d and the inner filters'
/// derivatives Y₂ (of r_d) and Z₂ (of u_d).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct References<T: Real = f64> {
    /// Guidance and heading.
    pub heading: HeadingReference<T>,
    /// Desired yaw rate r_d returned by the law's heading loop, clamped to the envelope.
    pub yaw_rate_demand: T,
    /// Whether (and on which side) the envelope clamped r_d.
    pub yaw_rate_saturation: Clamped<T::Mask>,
    /// Yaw-rate filter derivative Y₂, the estimate of ṙ_d.
    pub yaw_rate_rate: T,
    /// Speed filter derivative Z₂, the estimate of u̇_d.
    pub speed_rate: T,
}

impl<T: Real> References<T> {
    /// Assembles the controller output from these references, the heading-loop estimate
    /// (0 where the law has none) and the two inner loops.
    pub fn output(
        &self,
        heading_estimate: T,
        yaw: InnerLoopOutput<T>,
        speed: InnerLoopOutput<T>,
    ) -> ControlOutput<T> {
        ControlOutput {
            guidance: self.heading.guidance,
            psi_d: self.heading.psi_d,
            heading_error: self.heading.heading_error,
            yaw_rate_demand: self.yaw_rate_demand,
            heading_rate_estimate: self.heading.heading_rate,
            heading_estimate,
            yaw,
            speed,
        }
    }
}

/// State of the reference chain of one follower (or of one per lane): the filters X, Y, Z and
/// the unwrapping memory.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CommandChain<T: Real = f64> {
    heading: CommandFilter<T>,
    yaw_rate: CommandFilter<T>,
    speed: CommandFilter<T>,
    last_psi_d: T,
    last_heading_error: T,
    /// Whether r_d was clamped at the last step (the turn commitment is active).
    turning_at_limit: T::Mask,
    /// Whether the first step was taken (every lane starts on the same step).
    started: bool,
}

/// How far past ±π a turn-limited vehicle keeps turning the way it started before the heading
/// error is wrapped to the short way round \[rad\] (see [`CommandChain::references`]).
pub const TURN_COMMIT_MARGIN: f64 = core::f64::consts::FRAC_PI_2;

impl<T: Real> CommandChain<T> {
    /// The same chain state in lane type `U` (see [`crate::relane`]).
    #[inline(always)]
    pub fn relane<U: Real<Array = T::Array>>(&self) -> CommandChain<U> {
        CommandChain {
            heading: self.heading.relane(),
            yaw_rate: self.yaw_rate.relane(),
            speed: self.speed.relane(),
            last_psi_d: echelon_lanes::relane(self.last_psi_d),
            last_heading_error: echelon_lanes::relane(self.last_heading_error),
            turning_at_limit: echelon_lanes::relane_mask::<T, U>(self.turning_at_limit),
            started: self.started,
        }
    }

    /// Evaluates the guidance at `input`, the heading error and, through `yaw_rate_law`, the
    /// law's desired yaw rate r_d; clamps u_d and r_d to `envelope` (r_d's limit at the
    /// measured speed) and returns every reference at t_k. Does not advance the filters.
    #[inline(always)]
    pub fn references(
        &mut self,
        guidance_params: &GuidanceParams,
        envelope: &Envelope,
        input: &ControlInput<T>,
        yaw_rate_law: impl FnOnce(&HeadingReference<T>) -> T,
    ) -> References<T> {
        // In `recover` mode the cross-track pull is capped at half the envelope's yaw-rate
        // limit (unless the scenario sets it): a vehicle cannot steer onto its line faster
        // than it turns, and a faster pull overshoots the line by a turn radius each pass.
        let (pull_x, pull_y) = guidance_params.recover_gains();
        let mut pull_y = T::splat(pull_y);
        if guidance_params.mode == GuidanceMode::Recover && guidance_params.recover_gain_y.is_none()
        {
            let turn = envelope.yaw_rate_limit_of(input.pose.u);
            let finite = turn.lt(T::splat(f64::INFINITY));
            pull_y = T::select(finite, pull_y.min(T::splat(0.5) * turn), pull_y);
        }
        let mut g = guidance::compute_with_pulls(
            guidance_params,
            input.t,
            &input.pose,
            &input.target,
            &input.hints,
            (T::splat(pull_x), pull_y),
        );
        g.u_d = envelope.clamp_speed_of(g.u_d, input.pose.psi).0;
        let psi_d = if self.started {
            unwrap_near(g.psi_d, self.last_psi_d)
        } else {
            self.heading = CommandFilter::at_rest(g.psi_d);
            g.psi_d
        };
        self.last_psi_d = psi_d;
        // A turn-limited vehicle facing away from ψ_d needs seconds to turn; if ψ_d sweeps
        // past the opposite direction meanwhile, the wrapped error flips sign and the vehicle
        // reverses into the long way round. So while it turns at its limit (r_d clamped at the
        // previous step), e_ψ stays on its previous branch up to π + TURN_COMMIT_MARGIN
        // (hysteresis). The branch is changed by an exact multiple of 2π, so an unchanged
        // branch leaves e_ψ bit for bit as wrapped.
        let wrapped = wrap_angle(input.pose.psi - psi_d);
        let heading_error = echelon_lanes::choose!(
            T,
            self.turning_at_limit,
            {
                let turns = ((self.last_heading_error - wrapped) / T::splat(TAU)).round();
                let committed = wrapped + T::splat(TAU) * turns;
                let within = committed
                    .abs()
                    .le(T::splat(core::f64::consts::PI + TURN_COMMIT_MARGIN));
                T::select(within, committed, wrapped)
            },
            wrapped,
        );
        self.last_heading_error = heading_error;
        let heading = HeadingReference {
            guidance: g,
            psi_d,
            heading_error,
            heading_rate: self.heading.rate,
        };
        let (r_d, yaw_rate_saturation) =
            envelope.clamp_yaw_rate_of(yaw_rate_law(&heading), input.pose.u);
        self.turning_at_limit = yaw_rate_saturation.any::<T>();
        if !self.started {
            self.yaw_rate = CommandFilter::at_rest(r_d);
            self.speed = CommandFilter::at_rest(g.u_d);
            self.started = true;
        }
        References {
            heading,
            yaw_rate_demand: r_d,
            yaw_rate_saturation,
            yaw_rate_rate: self.yaw_rate.rate,
            speed_rate: self.speed.rate,
        }
    }

    /// Advances the filters X ← ψ_d, Y ← r_d, Z ← u_d by one step `h` (§15.5 step 6).
    #[inline(always)]
    pub fn advance(&mut self, filters: [&FilterParams; 3], references: &References<T>, h: f64) {
        let [heading, yaw_rate, speed] = filters;
        self.heading.step(heading, references.heading.psi_d, h);
        self.yaw_rate.step(yaw_rate, references.yaw_rate_demand, h);
        self.speed.step(speed, references.heading.guidance.u_d, h);
    }
}

/// Validates the three command filters X, Y, Z of a cascade law at step `h`, naming them
/// `heading_filter`, `yaw_rate_filter` and `speed_filter`.
pub fn validate_filters(filters: [&FilterParams; 3], h: f64) -> Result<(), ConfigError> {
    for (name, f) in ["heading_filter", "yaw_rate_filter", "speed_filter"]
        .into_iter()
        .zip(filters)
    {
        f.validate(h).map_err(|e| e.within(name))?;
    }
    Ok(())
}

/// The robust term γ̄·tanh(γ̄·e/ξ) that dominates the event-sampling error (§9.5, §11.2).
#[inline(always)]
pub fn robust_term<T: Real>(gain: f64, xi: f64, error: T) -> T {
    T::splat(gain) * (T::splat(gain) * error / T::splat(xi)).tanh()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::guidance::{PlanarPose, TargetPoint};

    fn input(t: f64, psi: f64) -> ControlInput {
        ControlInput {
            t,
            pose: PlanarPose {
                x: 0.0,
                y: 0.0,
                psi,
                u: 10.0,
            },
            yaw_rate: 0.0,
            target: TargetPoint {
                x: 1.0,
                y: 2.0,
                course: 3.0,
                course_rate: 0.0,
                speed: 10.0,
            },
            hints: Default::default(),
        }
    }

    #[test]
    fn filters_start_at_rest_and_follow_their_inputs() {
        let gp = GuidanceParams::default();
        let fp = FilterParams::default();
        let mut chain = CommandChain::default();
        let first = chain.references(&gp, &Envelope::UNLIMITED, &input(0.0, 0.5), |_| 0.25);
        assert_eq!(first.heading.heading_rate, 0.0);
        assert_eq!(first.yaw_rate_rate, 0.0);
        assert_eq!(first.speed_rate, 0.0);
        assert_eq!(first.yaw_rate_demand, 0.25);
        // Filters at rest on their inputs stay there; a step in r_d moves only Y.
        chain.advance([&fp, &fp, &fp], &first, 0.01);
        let second = chain.references(&gp, &Envelope::UNLIMITED, &input(0.0, 0.5), |_| 1.25);
        assert_eq!(second.heading.heading_rate, 0.0);
        assert_eq!(second.speed_rate, 0.0);
        chain.advance([&fp, &fp, &fp], &second, 0.01);
        let third = chain.references(&gp, &Envelope::UNLIMITED, &input(0.0, 0.5), |_| 1.25);
        // One Euler step of Ẏ₂ = −ω²(Y₁ − r_d) from rest with Y₁ − r_d = −1.
        let expected = 0.01 * fp.omega_n * fp.omega_n;
        assert!((third.yaw_rate_rate - expected).abs() < 1e-12);
    }

    #[test]
    fn desired_heading_is_unwrapped_across_pi() {
        let gp = GuidanceParams::default();
        let fp = FilterParams::default();
        let mut chain = CommandChain::default();
        // A course just below +π, then just above it (wrapped to near −π): ψ_d must stay near π.
        let mut inp = input(0.0, 3.1);
        inp.target.course = core::f64::consts::PI - 0.01;
        let a = chain.references(&gp, &Envelope::UNLIMITED, &inp, |_| 0.0);
        chain.advance([&fp, &fp, &fp], &a, 0.01);
        inp.target.course = -core::f64::consts::PI + 0.01;
        let b = chain.references(&gp, &Envelope::UNLIMITED, &inp, |_| 0.0);
        assert!(
            (b.heading.psi_d - a.heading.psi_d).abs() < 0.5,
            "{a:?} {b:?}"
        );
        assert!(b.heading.heading_error.abs() <= core::f64::consts::PI);
    }

    #[test]
    fn robust_term_is_odd_and_saturates_at_its_gain() {
        assert_eq!(robust_term(0.7, 0.1, 0.0), 0.0);
        assert_eq!(robust_term(0.7, 0.1, -2.0), -robust_term(0.7, 0.1, 2.0));
        assert!((robust_term(0.7, 0.1, 50.0) - 0.7).abs() < 1e-12);
        // Small-e slope γ̄²/ξ.
        let slope = robust_term(0.7, 0.1, 1e-7) / 1e-7;
        assert!((slope - 0.49 / 0.1).abs() < 1e-6);
    }
}
