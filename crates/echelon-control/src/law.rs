//! What makes a formation controller a *law* a scenario can name: its `[controller] type`, its
//! own parameters (beside the shared [`CascadeParams`]), how it is built, checked and
//! described, and the robust terms that must dominate its triggers (§11.1).
//!
//! A new law is one file implementing [`Law`] (and [`FormationController`] for its controller)
//! plus one line in the scenario crate's registry (`echelon_scenario::registry`), which turns
//! the static description here into the type-erased entry a scenario file selects.

use crate::cascade::CascadeParams;
use crate::config::ConfigError;
use crate::controller::FormationController;
use crate::lanes::LaneController;
use crate::trigger::UpdatePolicy;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::fmt::Debug;

/// The robust term γ̄·tanh(γ̄·e/ξ) of one inner loop (§9.5, §11.2): its gain γ̄ must exceed the
/// loop's trigger γ + φ (§11.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustTerm {
    /// Gain γ̄.
    pub gain: f64,
    /// Smoothing ξ.
    pub xi: f64,
}

/// The robust terms of the two actuator channels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustTerms {
    /// Yaw-moment (τ) channel, `[controller.yaw_rate]`.
    pub yaw: RobustTerm,
    /// Thrust (T) channel, `[controller.speed]`.
    pub thrust: RobustTerm,
}

/// A named variant of a law for comparisons (an ablation): a label, what it is, and the
/// change it makes to the law's parameters.
#[derive(Debug, Clone, Copy)]
pub struct LawVariant<P: 'static> {
    /// Its name in `echelon compare --controllers` (and the label of its runs).
    pub name: &'static str,
    /// The parameter change.
    pub apply: fn(&mut P),
}

/// A formation-control law a scenario can select with `[controller] type = NAME`.
pub trait Law: FormationController + Clone + 'static {
    /// The `type` that selects it.
    const NAME: &'static str;

    /// Its own parameters: the keys of `[controller]` beside the cascade block (serde
    /// defaults from the spec, unknown keys refused).
    type Params: Clone + PartialEq + Debug + Default + Serialize + DeserializeOwned + Send + Sync;

    /// A controller at rest for parameters that passed [`Law::validate`].
    fn new(cascade: &CascadeParams, params: &Self::Params) -> Self;

    /// Checks the law's own parameters for step `h`; fields are named relative to
    /// `[controller]`.
    fn validate(params: &Self::Params, h: f64) -> Result<(), ConfigError>;

    /// The label of these parameters in reports (a law whose flags switch parts off may
    /// label its ablations); [`Law::NAME`] by default.
    fn label(params: &Self::Params) -> &'static str {
        let _ = params;
        Self::NAME
    }

    /// One line for people: what the law (under [`Law::label`]) is.
    fn description(params: &Self::Params) -> &'static str;

    /// The same parameters with every optional value written out, so a saved scenario is
    /// explicit.
    fn explicit(params: &Self::Params) -> Self::Params {
        params.clone()
    }

    /// The robust terms of its two inner loops, which must dominate the triggers' sampling
    /// error (γ̄ > γ + φ, §11.1); `None` for a law without them (the condition then does not
    /// apply). `None` by default.
    fn robust_terms(params: &Self::Params) -> Option<RobustTerms> {
        let _ = params;
        None
    }

    /// `params` with the robust terms replaced (a comparison carries them from one law to
    /// another, so every law meets the same trigger condition); unchanged by default.
    fn with_robust_terms(params: &Self::Params, terms: RobustTerms) -> Self::Params {
        let _ = terms;
        params.clone()
    }

    /// The update policy the law imposes on both actuator channels, if any (a time-triggered
    /// law updates every step).
    fn forced_update_policy() -> Option<UpdatePolicy> {
        None
    }

    /// The parameters of the law itself when `params` may be one of its variants (an ablation
    /// switched back on); `params` unchanged by default.
    fn base(params: &Self::Params) -> Self::Params {
        params.clone()
    }

    /// Its variants for comparisons (none by default).
    fn variants() -> &'static [LawVariant<Self::Params>] {
        &[]
    }

    /// Controllers at rest for [`crate::lanes::LANES`] agents at once, the same law in the fast
    /// arithmetic (`[engine] arithmetic = "fast"`), when the law has them; none by default.
    fn lanes(cascade: &CascadeParams, params: &Self::Params) -> Option<Box<dyn LaneController>> {
        let _ = (cascade, params);
        None
    }
}

/// A controller the engine owns behind a box: one is built per run and cloned for every
/// agent, so clones may share what is common (parameters, RBF basis).
pub trait AgentController: FormationController {
    /// A copy with its own state.
    fn clone_box(&self) -> Box<dyn AgentController>;
}

impl<T: FormationController + Clone + 'static> AgentController for T {
    fn clone_box(&self) -> Box<dyn AgentController> {
        Box::new(self.clone())
    }
}
