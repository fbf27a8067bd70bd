//! Reconstructed \[48\]-type baseline "FxT-SMC-ET" (§17.2): fixed-time sliding-mode inner loops
//! behind the same guidance (§7), command filters (§8.2, §9.1, §10) and event trigger (§11) as
//! the proposed law, with **no RBF network and no adaptive estimates**:
//!
//! ```text
//! r_d = X₂ − c₁ sig^{a₁}(e_ψ) − c₂ sig^{a₂}(e_ψ)
//! τ_d = Y₂ − k₁ sig^{a₁}(e_r) − k₂ sig^{a₂}(e_r) − η_r sat(e_r/ε_r) − γ̄_r tanh(γ̄_r e_r/ξ_r)
//! T_d = Z₂ − k₁ sig^{a₁}(e_u) − k₂ sig^{a₂}(e_u) − η_u sat(e_u/ε_u) − γ̄_u tanh(γ̄_u e_u/ξ_u)
//! ```
//!
//! The paper's reference \[48\] is not identified (§17.1); this law is a reconstruction from the
//! paper's one-line description and is attributed to no paper. Reports label it
//! "reconstructed \[48\]-type baseline".
//!
//! For ė = −k₁ sig^{a₁}(e) − k₂ sig^{a₂}(e) with 0 < a₁ < 1 < a₂ every initial error reaches 0
//! before T_max = 1/(k₁(1 − a₁)) + 1/(k₂(a₂ − 1)) (4 s with the defaults), see
//! [`fixed_time_bound`].

use crate::cascade::{robust_term, CascadeParams, CommandChain};
use crate::config::{require_non_negative, require_positive, ConfigError};
use crate::controller::{ControlInput, ControlOutput, FormationController, InnerLoopOutput};
use crate::lanes::LaneController;
use crate::lanes::{LaneLaw, LaneVector, LANES};
use crate::law::{Law, RobustTerm, RobustTerms};
use crate::math::{sat, sig_pow};
use echelon_lanes::Real;
use serde::{Deserialize, Deserializer, Serialize};

/// Fixed-time settling bound T_max = 1/(k₁(1 − a₁)) + 1/(k₂(a₂ − 1)) \[s\] of
/// ė = −k₁ sig^{a₁}(e) − k₂ sig^{a₂}(e) (§17.2); requires k₁, k₂ > 0 and 0 < a₁ < 1 < a₂.
pub fn fixed_time_bound(k1: f64, k2: f64, a1: f64, a2: f64) -> f64 {
    1.0 / (k1 * (1.0 - a1)) + 1.0 / (k2 * (a2 - 1.0))
}

/// Heading-loop gains (§17.2): r_d = X₂ − c₁ sig^{a₁}(e_ψ) − c₂ sig^{a₂}(e_ψ).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HeadingSmcGains {
    /// Gain c₁ of the sig^{a₁} term \[rad^{1−a₁}/s\]. Default 1.
    pub c1: f64,
    /// Gain c₂ of the sig^{a₂} term \[rad^{1−a₂}/s\]. Default 1.
    pub c2: f64,
}

impl Default for HeadingSmcGains {
    fn default() -> Self {
        Self { c1: 1.0, c2: 1.0 }
    }
}

impl HeadingSmcGains {
    /// Desired yaw rate X₂ − c₁ sig^{a₁}(e_ψ) − c₂ sig^{a₂}(e_ψ) for heading error `e_psi`
    /// and filter derivative `heading_rate` (X₂).
    #[inline(always)]
    pub fn yaw_rate_demand<T: Real>(&self, a1: f64, a2: f64, e_psi: T, heading_rate: T) -> T {
        heading_rate
            - T::splat(self.c1) * sig_pow(e_psi, a1)
            - T::splat(self.c2) * sig_pow(e_psi, a2)
    }

    /// Checks c₁, c₂ > 0.
    pub fn validate(&self) -> Result<(), ConfigError> {
        require_positive("c1", self.c1)?;
        require_positive("c2", self.c2)
    }
}

/// Gains of one sliding-mode inner loop (yaw rate → τ_d or speed → T_d, §17.2).
///
/// `SlidingLoopGains::default()` is the yaw-rate loop's; inside [`FixedTimeSmcParams`] the
/// fields missing from the speed table take [`SlidingLoopGains::speed_default`] instead.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SlidingLoopGains {
    /// Gain k₁ of the sig^{a₁} term. Default 1.
    pub k1: f64,
    /// Gain k₂ of the sig^{a₂} term. Default 1.
    pub k2: f64,
    /// Switching gain η of η·sat(e/ε) \[input units\]; 0 turns it off. Default 0.3 (yaw), 0.5 (speed).
    pub switching_gain: f64,
    /// Boundary layer ε of sat(e/ε) \[error units\]. Default 0.05.
    pub boundary_layer: f64,
    /// Robust-term gain γ̄ (as the proposed law's, §11.4); must exceed γ + φ of its trigger.
    /// Default 0.15 (yaw), 0.7 (speed).
    pub robust_gain: f64,
    /// Robust-term smoothing ξ. Default 0.1.
    pub robust_xi: f64,
}

impl Default for SlidingLoopGains {
    fn default() -> Self {
        Self::yaw_default()
    }
}

impl SlidingLoopGains {
    /// The yaw-rate loop's §17.2 values: k₁ = k₂ = 1, η_r = 0.3, ε_r = 0.05; γ̄_r = 0.15, ξ_r = 0.1.
    pub fn yaw_default() -> Self {
        Self {
            k1: 1.0,
            k2: 1.0,
            switching_gain: 0.3,
            boundary_layer: 0.05,
            robust_gain: 0.15,
            robust_xi: 0.1,
        }
    }

    /// The speed loop's §17.2 values: k₁ = k₂ = 1, η_u = 0.5, ε_u = 0.05; γ̄_u = 0.7, ξ_u = 0.1.
    pub fn speed_default() -> Self {
        Self {
            switching_gain: 0.5,
            robust_gain: 0.7,
            ..Self::yaw_default()
        }
    }

    /// Command v_d = ẋ̂_d − k₁ sig^{a₁}(e) − k₂ sig^{a₂}(e) − η sat(e/ε) − γ̄ tanh(γ̄e/ξ) for the
    /// tracking error `e` and the filter derivative `reference_rate` (Y₂ or Z₂).
    #[inline(always)]
    pub fn command<T: Real>(&self, a1: f64, a2: f64, error: T, reference_rate: T) -> T {
        reference_rate
            - T::splat(self.k1) * sig_pow(error, a1)
            - T::splat(self.k2) * sig_pow(error, a2)
            - T::splat(self.switching_gain) * sat(error / T::splat(self.boundary_layer))
            - robust_term(self.robust_gain, self.robust_xi, error)
    }

    /// The loop's law for measured value `x`, reference `x_d` and filter derivative
    /// `reference_rate`, with its diagnostics (no estimate, no network).
    #[inline(always)]
    pub fn evaluate<T: Real>(
        &self,
        a1: f64,
        a2: f64,
        x: T,
        x_d: T,
        reference_rate: T,
    ) -> InnerLoopOutput<T> {
        let error = x - x_d;
        InnerLoopOutput {
            error,
            command: self.command(a1, a2, error, reference_rate),
            reference_rate,
            disturbance_estimate: T::splat(0.0),
            network_output: T::splat(0.0),
        }
    }

    /// Checks k₁, k₂, ε, γ̄, ξ > 0 and η ≥ 0.
    pub fn validate(&self) -> Result<(), ConfigError> {
        require_positive("k1", self.k1)?;
        require_positive("k2", self.k2)?;
        require_non_negative("switching_gain", self.switching_gain)?;
        require_positive("boundary_layer", self.boundary_layer)?;
        require_positive("robust_gain", self.robust_gain)?;
        require_positive("robust_xi", self.robust_xi)
    }
}

/// Parameters of the reconstructed \[48\]-type baseline (§17.2), beside the shared
/// [`CascadeParams`] (guidance, command filters, envelope); defaults are the §17.2 suggested
/// values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FixedTimeSmcParams {
    /// Exponent a₁ of the finite-time terms, 0 < a₁ < 1. Default 0.5.
    pub a1: f64,
    /// Exponent a₂ of the fixed-time terms, a₂ > 1. Default 1.5.
    pub a2: f64,
    /// Heading loop gains c₁, c₂.
    pub heading: HeadingSmcGains,
    /// Yaw-rate loop (τ_d). Default [`SlidingLoopGains::yaw_default`].
    #[serde(deserialize_with = "deserialize_yaw_loop")]
    pub yaw_rate: SlidingLoopGains,
    /// Speed loop (T_d). Default [`SlidingLoopGains::speed_default`].
    #[serde(deserialize_with = "deserialize_speed_loop")]
    pub speed: SlidingLoopGains,
}

impl Default for FixedTimeSmcParams {
    fn default() -> Self {
        Self {
            a1: 0.5,
            a2: 1.5,
            heading: HeadingSmcGains::default(),
            yaw_rate: SlidingLoopGains::yaw_default(),
            speed: SlidingLoopGains::speed_default(),
        }
    }
}

impl FixedTimeSmcParams {
    /// Fixed-time bounds T_max \[s\] of the heading, yaw-rate and speed error systems with their
    /// sig terms alone (§17.2).
    pub fn settling_bounds(&self) -> [f64; 3] {
        let (a1, a2) = (self.a1, self.a2);
        [
            fixed_time_bound(self.heading.c1, self.heading.c2, a1, a2),
            fixed_time_bound(self.yaw_rate.k1, self.yaw_rate.k2, a1, a2),
            fixed_time_bound(self.speed.k1, self.speed.k2, a1, a2),
        ]
    }

    /// Checks 0 < a₁ < 1 < a₂ and every gain (the cascade block is checked on its own,
    /// [`CascadeParams`]).
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(self.a1.is_finite() && self.a1 > 0.0 && self.a1 < 1.0) {
            return Err(ConfigError::new(
                "a1",
                format!("must satisfy 0 < a1 < 1 (got {})", self.a1),
            ));
        }
        if !(self.a2.is_finite() && self.a2 > 1.0) {
            return Err(ConfigError::new(
                "a2",
                format!("must be a finite number > 1 (got {})", self.a2),
            ));
        }
        self.heading.validate().map_err(|e| e.within("heading"))?;
        self.yaw_rate.validate().map_err(|e| e.within("yaw_rate"))?;
        self.speed.validate().map_err(|e| e.within("speed"))
    }
}

/// A loop table with every field optional, filled in from that loop's default.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SlidingLoopPatch {
    k1: Option<f64>,
    k2: Option<f64>,
    switching_gain: Option<f64>,
    boundary_layer: Option<f64>,
    robust_gain: Option<f64>,
    robust_xi: Option<f64>,
}

impl SlidingLoopPatch {
    fn over(self, base: SlidingLoopGains) -> SlidingLoopGains {
        SlidingLoopGains {
            k1: self.k1.unwrap_or(base.k1),
            k2: self.k2.unwrap_or(base.k2),
            switching_gain: self.switching_gain.unwrap_or(base.switching_gain),
            boundary_layer: self.boundary_layer.unwrap_or(base.boundary_layer),
            robust_gain: self.robust_gain.unwrap_or(base.robust_gain),
            robust_xi: self.robust_xi.unwrap_or(base.robust_xi),
        }
    }
}

fn deserialize_yaw_loop<'de, D: Deserializer<'de>>(d: D) -> Result<SlidingLoopGains, D::Error> {
    SlidingLoopPatch::deserialize(d).map(|p| p.over(SlidingLoopGains::yaw_default()))
}

fn deserialize_speed_loop<'de, D: Deserializer<'de>>(d: D) -> Result<SlidingLoopGains, D::Error> {
    SlidingLoopPatch::deserialize(d).map(|p| p.over(SlidingLoopGains::speed_default()))
}

/// The reconstructed \[48\]-type baseline controller of one follower (§17.2), or of one
/// follower per lane (`T` SIMD lanes, the fast arithmetic).
#[derive(Debug, Clone)]
pub struct FixedTimeSmcController<T: Real = f64> {
    params: FixedTimeSmcParams,
    cascade: CascadeParams,
    chain: CommandChain<T>,
}

impl<T: Real> FixedTimeSmcController<T> {
    /// Controllers at rest, one per lane of `T`; filters start on the first step's references
    /// (A11). `params` and `cascade` must have passed `validate`.
    pub fn for_lanes(cascade: &CascadeParams, params: &FixedTimeSmcParams) -> Self {
        Self {
            params: *params,
            cascade: *cascade,
            chain: CommandChain::default(),
        }
    }

    /// The parameters this controller runs with.
    pub fn params(&self) -> &FixedTimeSmcParams {
        &self.params
    }

    /// Computes the commands at t_k and advances the internal state to t_k + h, for every
    /// lane's agent at once ([`FormationController::step`] for one). Computed in lane type
    /// `L`, the state's own or another of the same width ([`crate::relane`]).
    #[inline(always)]
    pub fn step_as<L: Real<Array = T::Array>>(
        &mut self,
        input: &ControlInput<L>,
        h: f64,
    ) -> ControlOutput<L> {
        let p = &self.params;
        let c = &self.cascade;
        let (a1, a2) = (p.a1, p.a2);
        let mut chain = self.chain.relane::<L>();
        let refs = chain.references(&c.guidance, &c.envelope, input, |hr| {
            p.heading
                .yaw_rate_demand(a1, a2, hr.heading_error, hr.heading_rate)
        });
        let yaw = p.yaw_rate.evaluate(
            a1,
            a2,
            input.yaw_rate,
            refs.yaw_rate_demand,
            refs.yaw_rate_rate,
        );
        let speed = p.speed.evaluate(
            a1,
            a2,
            input.pose.u,
            refs.heading.guidance.u_d,
            refs.speed_rate,
        );
        chain.advance(c.filters(), &refs, h);
        self.chain = chain.relane();
        refs.output(L::splat(0.0), yaw, speed)
    }
}

impl FixedTimeSmcController {
    /// A controller at rest; filters start on the first step's references (A11).
    /// `params` and `cascade` must have passed `validate`.
    pub fn new(cascade: &CascadeParams, params: &FixedTimeSmcParams) -> Self {
        Self::for_lanes(cascade, params)
    }
}

impl FormationController for FixedTimeSmcController {
    #[inline]
    fn step(&mut self, input: &ControlInput, h: f64) -> ControlOutput {
        self.step_as(input, h)
    }
}

/// No working memory: the whole state is in the controller.
impl LaneLaw for FixedTimeSmcController<LaneVector> {
    #[inline(always)]
    fn step_inlined<L: Real<Array = [f64; LANES]>>(
        &mut self,
        _memory: &mut [f64],
        input: &ControlInput<L>,
        h: f64,
    ) -> ControlOutput<L> {
        FixedTimeSmcController::step_as(self, input, h)
    }
}

impl Law for FixedTimeSmcController {
    const NAME: &'static str = "fixed_time_smc";
    type Params = FixedTimeSmcParams;

    fn new(cascade: &CascadeParams, params: &FixedTimeSmcParams) -> Self {
        FixedTimeSmcController::new(cascade, params)
    }

    fn validate(params: &FixedTimeSmcParams, _h: f64) -> Result<(), ConfigError> {
        params.validate()
    }

    fn description(_: &FixedTimeSmcParams) -> &'static str {
        super::FIXED_TIME_SMC_DESCRIPTION
    }

    fn robust_terms(params: &FixedTimeSmcParams) -> Option<RobustTerms> {
        Some(RobustTerms {
            yaw: RobustTerm {
                gain: params.yaw_rate.robust_gain,
                xi: params.yaw_rate.robust_xi,
            },
            thrust: RobustTerm {
                gain: params.speed.robust_gain,
                xi: params.speed.robust_xi,
            },
        })
    }

    fn with_robust_terms(params: &FixedTimeSmcParams, terms: RobustTerms) -> FixedTimeSmcParams {
        let mut p = *params;
        p.yaw_rate.robust_gain = terms.yaw.gain;
        p.yaw_rate.robust_xi = terms.yaw.xi;
        p.speed.robust_gain = terms.thrust.gain;
        p.speed.robust_xi = terms.thrust.xi;
        p
    }

    fn lanes(
        cascade: &CascadeParams,
        params: &FixedTimeSmcParams,
    ) -> Option<Box<dyn LaneController>> {
        Some(Box::new(FixedTimeSmcController::<LaneVector>::for_lanes(
            cascade, params,
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::guidance::{PlanarPose, TargetPoint};
    use crate::math::wrap_angle;

    /// Closed-form settling time of ė = −k₁ sig^{1/2}(e) − k₂ sig^{3/2}(e) from |e₀|:
    /// with s = √|e|, ṡ = −(k₁ + k₂ s²)/2, so T = 2/√(k₁k₂) · atan(√(|e₀| k₂/k₁)).
    fn closed_form_settle(k1: f64, k2: f64, e0: f64) -> f64 {
        2.0 / (k1 * k2).sqrt() * (e0.abs() * k2 / k1).sqrt().atan()
    }

    /// Integrates an ideal plant ẋ = v (the command acts without lag) tracking the reference
    /// x_d(t) = 0.3 sin 2t + 0.1t, whose exact derivative is fed as the filter derivative, and
    /// returns the first time |x − x_d| < `tol` (None if not within `horizon`).
    fn settle_time(
        law: impl Fn(f64, f64) -> f64,
        wrap: bool,
        e0: f64,
        tol: f64,
        horizon: f64,
    ) -> Option<f64> {
        let x_d = |t: f64| 0.3 * (2.0 * t).sin() + 0.1 * t;
        let x_d_dot = |t: f64| 0.6 * (2.0 * t).cos() + 0.1;
        let error = |x: f64, t: f64| {
            let e = x - x_d(t);
            if wrap {
                wrap_angle(e)
            } else {
                e
            }
        };
        let f = |x: f64, t: f64| law(error(x, t), x_d_dot(t));
        let h = 1e-4;
        let mut x = x_d(0.0) + e0;
        let steps = (horizon / h).round() as u64;
        for k in 0..steps {
            let t = k as f64 * h;
            if error(x, t).abs() < tol {
                return Some(t);
            }
            // RK4 with the law evaluated continuously.
            let k1 = f(x, t);
            let k2 = f(x + 0.5 * h * k1, t + 0.5 * h);
            let k3 = f(x + 0.5 * h * k2, t + 0.5 * h);
            let k4 = f(x + h * k3, t + h);
            x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        None
    }

    #[test]
    fn default_bound_is_four_seconds() {
        let p = FixedTimeSmcParams::default();
        for b in p.settling_bounds() {
            assert!((b - 4.0).abs() < 1e-12, "{b}");
        }
    }

    #[test]
    fn inner_loop_settles_as_the_closed_form_and_within_the_fixed_time_bound() {
        let p = FixedTimeSmcParams::default();
        for base in [
            SlidingLoopGains::yaw_default(),
            SlidingLoopGains::speed_default(),
        ] {
            let t_max = fixed_time_bound(base.k1, base.k2, p.a1, p.a2);
            // The sig terms alone: switching and robust terms off.
            let pure = SlidingLoopGains {
                switching_gain: 0.0,
                robust_gain: 0.0,
                ..base
            };
            let tol = 1e-3;
            for e0 in [-1e4, -30.0, -0.7, 0.05, 2.0, 400.0, 1e4] {
                let t_pure = settle_time(
                    |e, rate| pure.command(p.a1, p.a2, e, rate),
                    false,
                    e0,
                    tol,
                    t_max,
                )
                .unwrap_or_else(|| panic!("e0 = {e0}: not settled by T_max = {t_max}"));
                let expected = closed_form_settle(pure.k1, pure.k2, e0)
                    - closed_form_settle(pure.k1, pure.k2, tol);
                assert!(
                    (t_pure - expected).abs() < 2e-3,
                    "e0 = {e0}: settled at {t_pure}, closed form {expected}"
                );
                // The full law adds terms that only remove energy: it settles no later.
                let t_full = settle_time(
                    |e, rate| base.command(p.a1, p.a2, e, rate),
                    false,
                    e0,
                    tol,
                    t_max,
                )
                .unwrap_or_else(|| panic!("e0 = {e0}: full law not settled by {t_max}"));
                assert!(t_full <= t_pure + 1e-4, "e0 = {e0}: {t_full} > {t_pure}");
            }
            // Fixed time: the settling time stays below T_max however large e₀ is (its
            // supremum for a₁ = ½, a₂ = 3/2 is π/√(k₁k₂) < T_max).
            let sup = std::f64::consts::PI / (base.k1 * base.k2).sqrt();
            assert!(sup < t_max);
            assert!(closed_form_settle(base.k1, base.k2, 1e12) < sup);
        }
    }

    #[test]
    fn heading_loop_settles_within_the_fixed_time_bound() {
        let p = FixedTimeSmcParams::default();
        let t_max = p.settling_bounds()[0];
        let tol = 1e-3;
        for e0 in [-3.0, -0.5, 0.01, 1.0, 3.1] {
            // Ideal inner loop: ψ̇ = r = r_d.
            let t = settle_time(
                |e, rate| p.heading.yaw_rate_demand(p.a1, p.a2, e, rate),
                true,
                e0,
                tol,
                t_max,
            )
            .unwrap_or_else(|| panic!("e0 = {e0}: not settled by {t_max}"));
            let expected = closed_form_settle(p.heading.c1, p.heading.c2, e0)
                - closed_form_settle(p.heading.c1, p.heading.c2, tol);
            assert!((t - expected).abs() < 2e-3, "e0 = {e0}: {t} vs {expected}");
        }
    }

    #[test]
    fn commands_vanish_on_the_slot_and_oppose_errors() {
        let params = FixedTimeSmcParams::default();
        let mut c = FixedTimeSmcController::new(&CascadeParams::default(), &params);
        let course = 1.2;
        let speed = 20.0;
        let on_slot = ControlInput {
            t: 0.0,
            pose: PlanarPose {
                x: 5.0,
                y: -3.0,
                psi: course,
                u: speed,
            },
            yaw_rate: 0.0,
            target: TargetPoint {
                x: 5.0,
                y: -3.0,
                course,
                course_rate: 0.0,
                speed,
            },
            hints: Default::default(),
        };
        let out = c.step(&on_slot, 0.01);
        assert!(out.heading_error.abs() < 1e-12);
        assert!(out.yaw.command.abs() < 1e-12 && out.speed.command.abs() < 1e-12);
        assert_eq!(out.yaw.disturbance_estimate, 0.0);
        assert_eq!(out.speed.network_output, 0.0);
        assert_eq!(
            <FixedTimeSmcController as Law>::label(&params),
            "fixed_time_smc"
        );

        // Too fast and turning left too fast: both commands push back.
        let mut c = FixedTimeSmcController::new(&CascadeParams::default(), &params);
        let mut off = on_slot;
        off.pose.u = speed + 2.0;
        off.yaw_rate = 0.5;
        let out = c.step(&off, 0.01);
        assert!(out.speed.error > 0.0 && out.speed.command < 0.0);
        assert!(out.yaw.error > 0.0 && out.yaw.command < 0.0);
        let expected = -(2.0_f64.sqrt() + 2.0_f64.powf(1.5)) - 0.5 - robust_term(0.7, 0.1, 2.0);
        // u_d = U on the slot with ψ = course, so e_u = 2 exactly and Z₂ = 0 at rest.
        assert!(
            (out.speed.command - expected).abs() < 1e-12,
            "{}",
            out.speed.command
        );
    }

    #[test]
    fn validation_names_the_field() {
        let ok = FixedTimeSmcParams::default();
        assert!(ok.validate().is_ok());
        let field = |p: FixedTimeSmcParams| p.validate().unwrap_err().field;
        assert_eq!(field(FixedTimeSmcParams { a1: 1.0, ..ok }), "a1");
        assert_eq!(field(FixedTimeSmcParams { a1: 0.0, ..ok }), "a1");
        assert_eq!(field(FixedTimeSmcParams { a2: 1.0, ..ok }), "a2");
        assert_eq!(field(FixedTimeSmcParams { a2: f64::NAN, ..ok }), "a2");
        let mut p = ok;
        p.heading.c2 = 0.0;
        assert_eq!(field(p), "heading.c2");
        let mut p = ok;
        p.yaw_rate.k1 = -1.0;
        assert_eq!(field(p), "yaw_rate.k1");
        let mut p = ok;
        p.speed.switching_gain = -0.1;
        assert_eq!(field(p), "speed.switching_gain");
        let mut p = ok;
        p.speed.switching_gain = 0.0;
        assert!(p.validate().is_ok(), "η = 0 switches the term off");
        let mut p = ok;
        p.speed.boundary_layer = 0.0;
        assert_eq!(field(p), "speed.boundary_layer");
        let mut cascade = CascadeParams::default();
        cascade.speed_filter.omega_n = 500.0;
        assert_eq!(
            cascade
                .validate_filters_and_envelope(0.01)
                .unwrap_err()
                .field,
            "speed_filter.omega_n"
        );
    }
}
