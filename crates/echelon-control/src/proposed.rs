//! The paper's controller (§8–10): heading loop → desired yaw rate; yaw-rate loop with RBF
//! network and adaptive estimate → τ_d; speed loop with RBF network and adaptive estimate → T_d.

use crate::adaptive::{EstimatorGains, SigmaModEstimator};
use crate::cascade::{robust_term, CascadeParams, CommandChain};
use crate::config::{require_positive, ConfigError};
use crate::controller::{ControlInput, ControlOutput, FormationController, InnerLoopOutput};
use crate::lanes::LaneController;
use crate::lanes::{LaneLaw, LaneVector, LANES};
use crate::law::{Law, LawVariant, RobustTerm, RobustTerms};
use crate::rbf::{DetachedRbfNetwork, RbfBasis, RbfGains, RbfLayout};
use crate::trigger::UpdatePolicy;
use echelon_lanes::Real;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// How the paper's printed gain names map onto the design gains (A8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum GainMap {
    /// (k_3,u, k_5,u) = (1, 0.1): the literal reading; breaks k_5,u > ½ (E13).
    #[default]
    A,
    /// (k_3,u, k_5,u) = (0.1, 1): satisfies the paper's sufficient condition.
    B,
}

/// What the RBF networks take as input (A10).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NetworkInput {
    /// The loop's own tracking error e_r or e_u (default).
    #[default]
    Error,
    /// The measured state r or u.
    State,
    /// The loop's reference r_d or u_d.
    Command,
}

/// Heading-loop gains (§8.3–8.4): d̂̇_ψ = k₁e_ψ − k₂d̂_ψ, r_d = −k₃e_ψ − d̂_ψ + X₂.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HeadingGains {
    /// Adaptation gain k_1,ψ. Default 10.
    pub k1: f64,
    /// Leakage k_2,ψ. Default 0.01.
    pub k2: f64,
    /// Feedback gain k_3,ψ. Default 1.
    pub k3: f64,
}

impl Default for HeadingGains {
    fn default() -> Self {
        Self {
            k1: 10.0,
            k2: 0.01,
            k3: 1.0,
        }
    }
}

/// Gains of an inner loop (§9.4–9.5 for yaw rate, §10 for speed). Fields left out take the
/// default of their loop (and, for the speed loop's `est_gain` and `feedback`, of `gain_map`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InnerLoopGains {
    /// Network learning gain k_1 (yaw 8, speed 18).
    pub nn_learn: Option<f64>,
    /// Network leakage k_2 (0.01, A30).
    pub nn_leak: Option<f64>,
    /// Disturbance-estimate gain k_3 (yaw 1; speed 1 in map A, 0.1 in map B).
    pub est_gain: Option<f64>,
    /// Disturbance-estimate leakage k_4 (0.01).
    pub est_leak: Option<f64>,
    /// Feedback gain k_5 (yaw 3; speed 0.1 in map A, 1 in map B).
    pub feedback: Option<f64>,
    /// Robust-term gain γ̄ (yaw 0.15, speed 0.7, §11.4); must exceed γ + φ of its trigger.
    pub robust_gain: Option<f64>,
    /// Robust-term smoothing ξ (0.1).
    pub robust_xi: Option<f64>,
}

/// Inner-loop gains with every value fixed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResolvedLoopGains {
    /// Network learning and leakage.
    pub network: RbfGains,
    /// Disturbance-estimate gain and leakage.
    pub estimator: EstimatorGains,
    /// Feedback gain k_5.
    pub feedback: f64,
    /// Robust-term gain γ̄.
    pub robust_gain: f64,
    /// Robust-term smoothing ξ.
    pub robust_xi: f64,
}

impl InnerLoopGains {
    /// Fills every missing value from `defaults`.
    pub fn resolve(&self, defaults: &ResolvedLoopGains) -> ResolvedLoopGains {
        ResolvedLoopGains {
            network: RbfGains {
                learn: self.nn_learn.unwrap_or(defaults.network.learn),
                leak: self.nn_leak.unwrap_or(defaults.network.leak),
            },
            estimator: EstimatorGains {
                gain: self.est_gain.unwrap_or(defaults.estimator.gain),
                leak: self.est_leak.unwrap_or(defaults.estimator.leak),
            },
            feedback: self.feedback.unwrap_or(defaults.feedback),
            robust_gain: self.robust_gain.unwrap_or(defaults.robust_gain),
            robust_xi: self.robust_xi.unwrap_or(defaults.robust_xi),
        }
    }

    /// Writes every value of `r` into the fields, so a saved scenario is explicit.
    pub fn explicit(r: &ResolvedLoopGains) -> Self {
        Self {
            nn_learn: Some(r.network.learn),
            nn_leak: Some(r.network.leak),
            est_gain: Some(r.estimator.gain),
            est_leak: Some(r.estimator.leak),
            feedback: Some(r.feedback),
            robust_gain: Some(r.robust_gain),
            robust_xi: Some(r.robust_xi),
        }
    }
}

impl ResolvedLoopGains {
    /// The yaw-rate loop's defaults (§9.5, §11.4).
    pub fn yaw_default() -> Self {
        Self {
            network: RbfGains {
                learn: 8.0,
                leak: 0.01,
            },
            estimator: EstimatorGains {
                gain: 1.0,
                leak: 0.01,
            },
            feedback: 3.0,
            robust_gain: 0.15,
            robust_xi: 0.1,
        }
    }

    /// The speed loop's defaults under `map` (§10, A8).
    pub fn speed_default(map: GainMap) -> Self {
        let (est_gain, feedback) = match map {
            GainMap::A => (1.0, 0.1),
            GainMap::B => (0.1, 1.0),
        };
        Self {
            network: RbfGains {
                learn: 18.0,
                leak: 0.01,
            },
            estimator: EstimatorGains {
                gain: est_gain,
                leak: 0.01,
            },
            feedback,
            robust_gain: 0.7,
            robust_xi: 0.1,
        }
    }

    /// Checks every gain is positive and that Euler leakage steps stay contractive at `h`.
    pub fn validate(&self, h: f64) -> Result<(), ConfigError> {
        require_positive("nn_learn", self.network.learn)?;
        require_positive("nn_leak", self.network.leak)?;
        self.estimator.validate().map_err(|e| ConfigError {
            field: if e.field == "gain" {
                "est_gain"
            } else {
                "est_leak"
            }
            .into(),
            reason: e.reason,
        })?;
        require_positive("feedback", self.feedback)?;
        require_positive("robust_gain", self.robust_gain)?;
        require_positive("robust_xi", self.robust_xi)?;
        for (name, leak) in [
            ("nn_leak", self.network.leak),
            ("est_leak", self.estimator.leak),
        ] {
            if h * leak >= 1.0 {
                return Err(ConfigError::new(
                    name,
                    format!("h·leak must be < 1 for the Euler update (h = {h}, leak = {leak})"),
                ));
            }
        }
        Ok(())
    }
}

/// Parameters of the proposed controller (§8–10, §15.4), beside the shared
/// [`CascadeParams`] (guidance, command filters, envelope).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProposedParams {
    /// Gain map for the speed loop (A8). Default A.
    pub gain_map: GainMap,
    /// Heading loop (§8).
    pub heading: HeadingGains,
    /// Yaw-rate loop (§9).
    pub yaw_rate: InnerLoopGains,
    /// Speed loop (§10).
    pub speed: InnerLoopGains,
    /// RBF layout shared by both networks (§9.3).
    pub network: RbfLayout,
    /// Input of both networks (A10). Default `error`.
    pub network_input: NetworkInput,
    /// Use the RBF networks (false: ablation without them). Default true.
    pub use_network: Option<bool>,
    /// Use the adaptive estimates d̂_ψ, d̂_r, d̂_u (false: ablation). Default true.
    pub use_estimates: Option<bool>,
    /// \[OPT\] add −e_ψ to τ_d, cancelling the cross-term of the proof (A22). Default false.
    pub backstep_cross_term: bool,
}

impl ProposedParams {
    /// Resolved yaw-rate-loop gains.
    pub fn yaw_gains(&self) -> ResolvedLoopGains {
        self.yaw_rate.resolve(&ResolvedLoopGains::yaw_default())
    }

    /// Resolved speed-loop gains (defaults from the gain map).
    pub fn speed_gains(&self) -> ResolvedLoopGains {
        self.speed
            .resolve(&ResolvedLoopGains::speed_default(self.gain_map))
    }

    /// The same parameters with every optional gain written out.
    pub fn explicit(&self) -> Self {
        Self {
            yaw_rate: InnerLoopGains::explicit(&self.yaw_gains()),
            speed: InnerLoopGains::explicit(&self.speed_gains()),
            use_network: Some(self.use_network.unwrap_or(true)),
            use_estimates: Some(self.use_estimates.unwrap_or(true)),
            ..*self
        }
    }

    /// Checks the law's own parameters for step `h` (the cascade block is checked on its own,
    /// [`CascadeParams`]).
    pub fn validate(&self, h: f64) -> Result<(), ConfigError> {
        require_positive("heading.k1", self.heading.k1)?;
        require_positive("heading.k2", self.heading.k2)?;
        require_positive("heading.k3", self.heading.k3)?;
        if h * self.heading.k2 >= 1.0 {
            return Err(ConfigError::new(
                "heading.k2",
                format!(
                    "h·k2 must be < 1 for the Euler update of d̂_ψ (h = {h}, k2 = {})",
                    self.heading.k2
                ),
            ));
        }
        self.yaw_gains()
            .validate(h)
            .map_err(|e| e.within("yaw_rate"))?;
        self.speed_gains()
            .validate(h)
            .map_err(|e| e.within("speed"))?;
        self.network.validate().map_err(|e| e.within("network"))
    }
}

/// Runtime state of one inner loop: estimate and network, but for the network's weights,
/// which its caller keeps (its command filter lives in the shared [`CommandChain`], its gains
/// in the controller's [`Shared`]).
#[derive(Debug, Clone)]
struct InnerLoop<T: Real> {
    estimate: SigmaModEstimator<T>,
    network: DetachedRbfNetwork<T>,
}

impl<T: Real> InnerLoop<T> {
    fn new(basis: Arc<RbfBasis>) -> Self {
        Self {
            estimate: SigmaModEstimator::default(),
            network: DetachedRbfNetwork::with_basis(basis),
        }
    }

    /// Law of §9.5 / §10 for measured value `x`, reference `x_d` and filter derivative
    /// `reference_rate` (Y₂ or Z₂); `extra` is added to the command (the optional cross-term).
    /// Advances the estimate and the network (its weights `weights`). Computed in lane type `L`
    /// (the state's own, or another of the same width: [`crate::relane`]).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn step<L: Real<Array = T::Array>>(
        &mut self,
        weights: &mut [f64],
        g: &ResolvedLoopGains,
        x: L,
        x_d: L,
        reference_rate: L,
        extra: L,
        input: NetworkInput,
        use_network: bool,
        use_estimate: bool,
        h: f64,
    ) -> InnerLoopOutput<L> {
        let zero = L::splat(0.0);
        let error = x - x_d;
        let network_input = match input {
            NetworkInput::Error => error,
            NetworkInput::State => x,
            NetworkInput::Command => x_d,
        };
        let network_output = if use_network {
            self.network
                .step_as(weights, &g.network, network_input, error, h)
        } else {
            zero
        };
        let mut estimator = self.estimate.relane::<L>();
        let estimate = if use_estimate { estimator.value } else { zero };
        let robust = robust_term(g.robust_gain, g.robust_xi, error);
        let command = L::splat(-g.feedback) * error - estimate - network_output + reference_rate
            - robust
            + extra;
        if use_estimate {
            estimator.step(&g.estimator, error, h);
            self.estimate = estimator.relane();
        }
        InnerLoopOutput {
            error,
            command,
            reference_rate,
            disturbance_estimate: estimate,
            network_output,
        }
    }
}

/// The proposed controller of one follower (`T = f64`, the exact arithmetic), or of one
/// follower per lane (`T` SIMD lanes: several agents per call with the fast functions): a
/// [`DetachedProposedController`] and its networks' weights.
///
/// A clone has its own state (filters, estimates, weights) but shares the parameters and the
/// RBF basis with the original, so cloning one controller per agent keeps one copy of them.
#[derive(Debug, Clone)]
pub struct ProposedController<T: Real = f64> {
    detached: DetachedProposedController<T>,
    /// Both networks' weights ([`DetachedProposedController::weights_len`]).
    weights: Vec<f64>,
}

/// The proposed controller without its networks' weights, which its caller keeps and hands to
/// every call ([`DetachedProposedController::weights_len`] of them, zero at the start: the
/// yaw-rate network's, then the speed network's, each as [`DetachedRbfNetwork`] stores them).
/// The engine's fast arithmetic runs one per group of [`LANES`] agents, their weights in one
/// arena ([`LaneLaw::memory_len`]); [`ProposedController`] keeps its own.
#[derive(Debug, Clone)]
pub struct DetachedProposedController<T: Real = f64> {
    shared: Arc<Shared>,
    chain: CommandChain<T>,
    heading_estimate: SigmaModEstimator<T>,
    yaw: InnerLoop<T>,
    speed: InnerLoop<T>,
}

/// What every clone of a controller reads and none writes: the parameters, and the cascade's
/// and each inner loop's gains as resolved from them. Kept out of the per-agent state (392
/// bytes of the 1 344 of a controller of eight lanes when they were copied into each), which
/// the swarm's step brings into cache for every group of agents every step.
#[derive(Debug)]
struct Shared {
    params: ProposedParams,
    cascade: CascadeParams,
    yaw_gains: ResolvedLoopGains,
    speed_gains: ResolvedLoopGains,
}

impl ProposedController {
    /// A controller at rest; filters start on the first step's references (A11).
    /// `params` and `cascade` must have passed `validate`.
    pub fn new(cascade: &CascadeParams, params: &ProposedParams) -> Self {
        Self::for_lanes(cascade, params)
    }
}

impl<T: Real> ProposedController<T> {
    /// Controllers at rest, one per lane of `T` (as [`ProposedController::new`]).
    pub fn for_lanes(cascade: &CascadeParams, params: &ProposedParams) -> Self {
        let detached = DetachedProposedController::for_lanes(cascade, params);
        Self {
            weights: vec![0.0; detached.weights_len()],
            detached,
        }
    }

    /// The parameters this controller runs with.
    pub fn params(&self) -> &ProposedParams {
        self.detached.params()
    }

    /// Asks the processor to bring the networks' working weights into cache (see
    /// [`DetachedRbfNetwork::prefetch`]). Changes nothing.
    #[inline]
    pub fn prefetch_networks(&self) {
        self.detached.prefetch_networks(&self.weights);
    }

    /// ‖Â_r‖ and ‖Â_u‖ of each lane's agent (diagnostics; touches every weight).
    pub fn network_norms(&self) -> (T, T) {
        self.detached.network_norms(&self.weights)
    }

    /// Computes the commands at t_k and advances the internal state to t_k + h, for every
    /// lane's agent at once ([`FormationController::step`] for one), in lane type `L`
    /// ([`DetachedProposedController::step_as`]).
    #[inline(always)]
    pub fn step_as<L: Real<Array = T::Array>>(
        &mut self,
        input: &ControlInput<L>,
        h: f64,
    ) -> ControlOutput<L> {
        self.detached.step_as(&mut self.weights, input, h)
    }
}

impl<T: Real> DetachedProposedController<T> {
    /// Controllers at rest, one per lane of `T` (as [`ProposedController::new`]), their
    /// weights kept by the caller.
    pub fn for_lanes(cascade: &CascadeParams, params: &ProposedParams) -> Self {
        // Both networks have the same layout: one basis serves them.
        let basis = Arc::new(RbfBasis::new(params.network));
        Self {
            shared: Arc::new(Shared {
                params: *params,
                cascade: *cascade,
                yaw_gains: params.yaw_gains(),
                speed_gains: params.speed_gains(),
            }),
            chain: CommandChain::default(),
            heading_estimate: SigmaModEstimator::default(),
            yaw: InnerLoop::new(Arc::clone(&basis)),
            speed: InnerLoop::new(basis),
        }
    }

    /// How many weights every call takes: both networks' ([`DetachedRbfNetwork::weights_len`]
    /// each).
    pub fn weights_len(&self) -> usize {
        self.yaw.network.weights_len() + self.speed.network.weights_len()
    }

    /// The parameters this controller runs with.
    pub fn params(&self) -> &ProposedParams {
        &self.shared.params
    }

    /// Asks the processor to bring the working part of `weights` into cache (see
    /// [`DetachedRbfNetwork::prefetch`]). Changes nothing.
    #[inline]
    pub fn prefetch_networks(&self, weights: &[f64]) {
        let (yaw, speed) = weights.split_at(weights.len() / 2);
        self.yaw.network.prefetch(yaw);
        self.speed.network.prefetch(speed);
    }

    /// ‖Â_r‖ and ‖Â_u‖ of each lane's agent, of `weights` (diagnostics; touches every one).
    pub fn network_norms(&self, weights: &[f64]) -> (T, T) {
        let (yaw, speed) = weights.split_at(weights.len() / 2);
        (
            self.yaw.network.weight_norms(yaw),
            self.speed.network.weight_norms(speed),
        )
    }

    /// Computes the commands at t_k and advances the internal state and `weights` to t_k + h,
    /// for every lane's agent at once ([`FormationController::step`] for one). Computed in lane
    /// type `L`, the state's own or another of the same width: the state moves into `L` and
    /// back ([`crate::relane`]), so every lane gets the same bits whichever `L` computes it.
    /// Always inlined, so that the fast arithmetic's call compiles it for the instruction set.
    #[inline(always)]
    pub fn step_as<L: Real<Array = T::Array>>(
        &mut self,
        weights: &mut [f64],
        input: &ControlInput<L>,
        h: f64,
    ) -> ControlOutput<L> {
        debug_assert_eq!(weights.len(), self.weights_len());
        let shared = &*self.shared;
        let (p, c) = (&shared.params, &shared.cascade);
        let zero = L::splat(0.0);
        let use_network = p.use_network.unwrap_or(true);
        let use_estimates = p.use_estimates.unwrap_or(true);
        let mut chain = self.chain.relane::<L>();
        let mut heading_estimator = self.heading_estimate.relane::<L>();
        let heading_estimate = if use_estimates {
            heading_estimator.value
        } else {
            zero
        };

        // Heading loop (§8.4): r_d = −k₃e_ψ − d̂_ψ + X₂.
        let refs = chain.references(&c.guidance, &c.envelope, input, |hr| {
            L::splat(-p.heading.k3) * hr.heading_error - heading_estimate + hr.heading_rate
        });
        let heading_error = refs.heading.heading_error;

        let cross = if p.backstep_cross_term {
            -heading_error
        } else {
            zero
        };
        let (yaw_weights, speed_weights) = weights.split_at_mut(weights.len() / 2);
        let yaw = self.yaw.step(
            yaw_weights,
            &shared.yaw_gains,
            input.yaw_rate,
            refs.yaw_rate_demand,
            refs.yaw_rate_rate,
            cross,
            p.network_input,
            use_network,
            use_estimates,
            h,
        );
        let speed = self.speed.step(
            speed_weights,
            &shared.speed_gains,
            input.pose.u,
            refs.heading.guidance.u_d,
            refs.speed_rate,
            zero,
            p.network_input,
            use_network,
            use_estimates,
            h,
        );

        // State updates of the heading loop and the filters (§15.5 step 6), with values at t_k.
        // Conditional integration: while the envelope clamps r_d, d̂_ψ does not move in the
        // direction that pushes the raw r_d = −k₃e_ψ − d̂_ψ + X₂ further past the limit (the
        // vehicle cannot remove that heading error any faster; integrating it winds d̂_ψ up).
        if use_estimates {
            let gains = EstimatorGains {
                gain: p.heading.k1,
                leak: p.heading.k2,
            };
            let d = &mut heading_estimator;
            let rate = d.rate(&gains, heading_error);
            let blocked = refs.yaw_rate_saturation.blocks(-rate);
            d.value = L::select(blocked, d.value, d.value + L::splat(h) * rate);
            self.heading_estimate = heading_estimator.relane();
        }
        chain.advance(c.filters(), &refs, h);
        self.chain = chain.relane();

        refs.output(heading_estimate, yaw, speed)
    }
}

impl FormationController for ProposedController {
    #[inline]
    fn step(&mut self, input: &ControlInput, h: f64) -> ControlOutput {
        self.step_as(input, h)
    }

    /// Asks the processor to bring the networks' working weights into cache (see
    /// [`DetachedRbfNetwork::prefetch`]). Changes nothing.
    #[inline]
    fn prefetch(&self) {
        self.prefetch_networks();
    }
}

impl LaneLaw for DetachedProposedController<LaneVector> {
    /// Both networks' weights, for every lane.
    fn memory_len(&self) -> usize {
        self.weights_len()
    }

    #[inline(always)]
    fn step_inlined<L: Real<Array = [f64; LANES]>>(
        &mut self,
        memory: &mut [f64],
        input: &ControlInput<L>,
        h: f64,
    ) -> ControlOutput<L> {
        DetachedProposedController::step_as(self, memory, input, h)
    }

    #[inline]
    fn prefetch_lanes(&self, memory: &[f64]) {
        self.prefetch_networks(memory);
    }
}

/// The proposed law's description under each of its labels.
fn proposed_description(params: &ProposedParams) -> &'static str {
    match proposed_label(params) {
        "proposed_no_nn" => "ablation: proposed law without the RBF networks",
        "proposed_no_estimates" => {
            "ablation: proposed law without the adaptive estimates d̂_ψ, d̂_r, d̂_u"
        }
        "proposed_no_adaptation" => {
            "ablation: proposed law without RBF networks and adaptive estimates"
        }
        _ => "proposed law (§8–10), event-triggered",
    }
}

/// `proposed`, or the label of the ablation its `use_network` / `use_estimates` flags make.
fn proposed_label(params: &ProposedParams) -> &'static str {
    match (
        params.use_network.unwrap_or(true),
        params.use_estimates.unwrap_or(true),
    ) {
        (true, true) => "proposed",
        (false, true) => "proposed_no_nn",
        (true, false) => "proposed_no_estimates",
        (false, false) => "proposed_no_adaptation",
    }
}

fn robust_terms_of(params: &ProposedParams) -> RobustTerms {
    let (yaw, speed) = (params.yaw_gains(), params.speed_gains());
    RobustTerms {
        yaw: RobustTerm {
            gain: yaw.robust_gain,
            xi: yaw.robust_xi,
        },
        thrust: RobustTerm {
            gain: speed.robust_gain,
            xi: speed.robust_xi,
        },
    }
}

fn with_robust_terms_of(params: &ProposedParams, terms: RobustTerms) -> ProposedParams {
    let mut p = *params;
    p.yaw_rate.robust_gain = Some(terms.yaw.gain);
    p.yaw_rate.robust_xi = Some(terms.yaw.xi);
    p.speed.robust_gain = Some(terms.thrust.gain);
    p.speed.robust_xi = Some(terms.thrust.xi);
    p
}

/// The ablations of the proposed law: its `use_network` / `use_estimates` flags switched off.
const ABLATIONS: &[LawVariant<ProposedParams>] = &[
    LawVariant {
        name: "proposed_no_nn",
        apply: |p| {
            p.use_network = Some(false);
            p.use_estimates = Some(true);
        },
    },
    LawVariant {
        name: "proposed_no_estimates",
        apply: |p| {
            p.use_network = Some(true);
            p.use_estimates = Some(false);
        },
    },
    LawVariant {
        name: "proposed_no_adaptation",
        apply: |p| {
            p.use_network = Some(false);
            p.use_estimates = Some(false);
        },
    },
];

impl Law for ProposedController {
    const NAME: &'static str = "proposed";
    type Params = ProposedParams;

    fn new(cascade: &CascadeParams, params: &ProposedParams) -> Self {
        ProposedController::new(cascade, params)
    }

    fn validate(params: &ProposedParams, h: f64) -> Result<(), ConfigError> {
        params.validate(h)
    }

    fn label(params: &ProposedParams) -> &'static str {
        proposed_label(params)
    }

    fn description(params: &ProposedParams) -> &'static str {
        proposed_description(params)
    }

    fn explicit(params: &ProposedParams) -> ProposedParams {
        params.explicit()
    }

    fn robust_terms(params: &ProposedParams) -> Option<RobustTerms> {
        Some(robust_terms_of(params))
    }

    fn with_robust_terms(params: &ProposedParams, terms: RobustTerms) -> ProposedParams {
        with_robust_terms_of(params, terms)
    }

    fn base(params: &ProposedParams) -> ProposedParams {
        full_law(params)
    }

    fn variants() -> &'static [LawVariant<ProposedParams>] {
        ABLATIONS
    }

    fn lanes(cascade: &CascadeParams, params: &ProposedParams) -> Option<Box<dyn LaneController>> {
        Some(Box::new(
            DetachedProposedController::<LaneVector>::for_lanes(cascade, params),
        ))
    }
}

/// `params` with the networks and the adaptive estimates on.
fn full_law(params: &ProposedParams) -> ProposedParams {
    ProposedParams {
        use_network: Some(true),
        use_estimates: Some(true),
        ..*params
    }
}

/// The proposed law with both actuators updated every step: the time-triggered reference of
/// Fig. 15 (`type = "time_triggered"`). The law is [`ProposedController`]'s; the engine runs both
/// trigger channels with `policy = every_step` ([`Law::forced_update_policy`]).
#[derive(Debug, Clone)]
pub struct TimeTriggeredController(ProposedController);

impl FormationController for TimeTriggeredController {
    fn step(&mut self, input: &ControlInput, h: f64) -> ControlOutput {
        self.0.step(input, h)
    }

    #[inline]
    fn prefetch(&self) {
        self.0.prefetch();
    }
}

impl Law for TimeTriggeredController {
    const NAME: &'static str = "time_triggered";
    type Params = ProposedParams;

    fn new(cascade: &CascadeParams, params: &ProposedParams) -> Self {
        TimeTriggeredController(ProposedController::new(cascade, params))
    }

    fn validate(params: &ProposedParams, h: f64) -> Result<(), ConfigError> {
        params.validate(h)
    }

    fn description(_: &ProposedParams) -> &'static str {
        "proposed law with both actuators updated every step (time-triggered reference, Fig. 15)"
    }

    fn explicit(params: &ProposedParams) -> ProposedParams {
        params.explicit()
    }

    fn robust_terms(params: &ProposedParams) -> Option<RobustTerms> {
        Some(robust_terms_of(params))
    }

    fn with_robust_terms(params: &ProposedParams, terms: RobustTerms) -> ProposedParams {
        with_robust_terms_of(params, terms)
    }

    fn base(params: &ProposedParams) -> ProposedParams {
        full_law(params)
    }

    fn forced_update_policy() -> Option<UpdatePolicy> {
        Some(UpdatePolicy::EveryStep)
    }

    fn lanes(cascade: &CascadeParams, params: &ProposedParams) -> Option<Box<dyn LaneController>> {
        <ProposedController as Law>::lanes(cascade, params)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envelope::Envelope;
    use crate::guidance::{GuidanceMode, PlanarPose, TargetPoint};

    /// Result of [`turn_limited_run`]: largest |d̂_ψ|, final |e_ψ|, final |e_x|, |e_y|.
    struct TurnLimitedRun {
        max_heading_estimate: f64,
        final_heading_error: f64,
        final_errors: (f64, f64),
    }

    /// The proposed law on a vehicle that turns at most at a_max/u (ψ̇ = clamp(r)) and flies
    /// 18–35 m/s, started facing east, 30 m west of a slot that moves north at 20 m/s: the kinematics
    /// of the fixed-wing adapter's virtual point mass. Euler at h = 0.01 s for 60 s.
    fn turn_limited_run(envelope: Envelope) -> TurnLimitedRun {
        turn_limited_run_from(envelope, 0.0, 60.0)
    }

    /// [`turn_limited_run`] from initial heading `psi0` for `seconds`.
    fn turn_limited_run_from(envelope: Envelope, psi0: f64, seconds: f64) -> TurnLimitedRun {
        let a_max = 9.81 * 30f64.to_radians().tan();
        let p = ProposedParams {
            gain_map: GainMap::B,
            ..ProposedParams::default()
        };
        let mut cascade = CascadeParams {
            envelope,
            ..CascadeParams::default()
        };
        cascade.guidance.mode = GuidanceMode::Recover;
        let mut c = ProposedController::new(&cascade, &p);
        let h = 0.01;
        let (mut x, mut y, mut psi, mut u, mut r) = (-30.0, 0.0, psi0, 20.0, 0.0);
        let mut out = TurnLimitedRun {
            max_heading_estimate: 0.0,
            final_heading_error: 0.0,
            final_errors: (0.0, 0.0),
        };
        for k in 0..(seconds / h).round() as usize {
            let t = k as f64 * h;
            let input = ControlInput {
                t,
                pose: PlanarPose { x, y, psi, u },
                yaw_rate: r,
                target: TargetPoint {
                    x: 0.0,
                    y: 20.0 * t,
                    course: std::f64::consts::FRAC_PI_2,
                    course_rate: 0.0,
                    speed: 20.0,
                },
                hints: Default::default(),
            };
            let o = c.step(&input, h);
            out.max_heading_estimate = out.max_heading_estimate.max(o.heading_estimate.abs());
            out.final_heading_error = o.heading_error.abs();
            out.final_errors = (o.guidance.e_x.abs(), o.guidance.e_y.abs());
            let turn = a_max / u;
            x += h * u * psi.cos();
            y += h * u * psi.sin();
            psi += h * r.clamp(-turn, turn);
            u = (u + h * o.speed.command).clamp(18.0, 35.0);
            r += h * o.yaw.command;
        }
        out
    }

    /// Without an envelope the heading estimate integrates an error the vehicle cannot remove
    /// and winds up; with the vehicle's envelope (clamped r_d and u_d, conditional integration
    /// of d̂_ψ) it stays small, the heading converges and the vehicle reaches its slot.
    #[test]
    fn the_envelope_stops_heading_windup_on_a_turn_limited_vehicle() {
        let envelope = Envelope {
            lateral_accel_max: Some(9.81 * 30f64.to_radians().tan()),
            speed_min: Some(18.0),
            speed_max: Some(35.0),
            ..Envelope::default()
        };
        let held = turn_limited_run(envelope);
        assert!(
            held.max_heading_estimate < 2.0,
            "d̂_ψ reached {}",
            held.max_heading_estimate
        );
        assert!(
            held.final_heading_error < 0.01,
            "{}",
            held.final_heading_error
        );
        let (ex, ey) = held.final_errors;
        assert!(ex < 0.05 && ey < 0.05, "e = ({ex}, {ey})");
        let wound = turn_limited_run(Envelope::UNLIMITED);
        assert!(
            wound.max_heading_estimate > 10.0 * held.max_heading_estimate,
            "unlimited d̂_ψ peak {} vs {}",
            wound.max_heading_estimate,
            held.max_heading_estimate
        );
    }

    /// Facing south, away from a slot moving north: ψ_d sweeps past the opposite of the
    /// vehicle's heading while it turns. Committed to its first turn direction the vehicle is
    /// on its slot within 100 s (9.5 m cross-track at 60 s); the wrapped error reversed the turn
    /// half-way (the long way round: 776 m behind at 60 s when measured without the commitment).
    #[test]
    fn a_turn_limited_vehicle_finishes_the_turn_it_began() {
        let envelope = Envelope {
            lateral_accel_max: Some(9.81 * 30f64.to_radians().tan()),
            speed_min: Some(18.0),
            speed_max: Some(35.0),
            ..Envelope::default()
        };
        let run = turn_limited_run_from(envelope, -1.5, 100.0);
        let (ex, ey) = run.final_errors;
        assert!(ex < 0.5 && ey < 0.5, "e = ({ex}, {ey})");
        assert!(
            run.max_heading_estimate < 2.0,
            "{}",
            run.max_heading_estimate
        );
    }

    /// The default (unlimited) envelope changes nothing: bit-identical outputs to a law
    /// whose envelope limits lie far outside every command of the run.
    #[test]
    fn a_slack_envelope_is_bit_identical_to_none() {
        let slack = Envelope {
            lateral_accel_max: Some(1e12),
            yaw_rate_max: Some(1e12),
            speed_min: Some(1e-12),
            speed_max: Some(1e12),
            wind: None,
        };
        let run = |envelope: Envelope| {
            let cascade = CascadeParams {
                envelope,
                ..CascadeParams::default()
            };
            let mut c = ProposedController::new(&cascade, &ProposedParams::default());
            let mut outs = Vec::new();
            for k in 0..300 {
                let t = k as f64 * 0.01;
                let input = ControlInput {
                    t,
                    pose: PlanarPose {
                        x: 1.0 + t,
                        y: -3.0,
                        // Sweeps e_ψ through ±π (ψ_d stays near 1.4).
                        psi: 0.2 + 0.03 * k as f64,
                        u: 5.0,
                    },
                    yaw_rate: 0.1,
                    target: TargetPoint {
                        x: 0.0,
                        y: 20.0 * t,
                        course: 1.4,
                        course_rate: 0.0,
                        speed: 20.0,
                    },
                    hints: Default::default(),
                };
                outs.push(c.step(&input, 0.01));
            }
            outs
        };
        let (free, slack) = (run(Envelope::UNLIMITED), run(slack));
        assert!(
            free.iter().any(|o| o.heading_error > 3.0)
                && free.iter().any(|o| o.heading_error < -3.0)
        );
        assert_eq!(free, slack);
    }

    #[test]
    fn heading_leakage_must_keep_the_euler_update_contractive() {
        let mut p = ProposedParams::default();
        assert!(p.validate(0.01).is_ok());
        // d̂ ← (1 − h·k2)·d̂ + h·k1·e: h·k2 ≥ 1 flips or freezes the estimate each step.
        p.heading.k2 = 100.0;
        assert_eq!(p.validate(0.01).unwrap_err().field, "heading.k2");
        assert!(p.validate(0.009).is_ok());
        p.heading.k2 = 0.0;
        assert_eq!(p.validate(0.01).unwrap_err().field, "heading.k2");
    }
}
