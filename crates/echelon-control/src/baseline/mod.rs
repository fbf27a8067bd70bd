//! Comparison laws for the proposed controller (§16.4 claim 4, Figs. 4 and 15).
//!
//! - [`fixed_time_smc`]: the reconstructed \[48\]-type baseline "FxT-SMC-ET" of §17.2. The
//!   paper's reference \[48\] is not identified (§17.1); this law is our stand-in for it and is
//!   attributed to no paper.
//! - The time-triggered reference of Fig. 15 is *not* a separate law: it is the proposed
//!   controller with both actuator channels updated every step
//!   ([`crate::trigger::UpdatePolicy::EveryStep`]), which the simulation selects from the
//!   scenario. One trigger mechanism serves both.
//! - The ablations of the proposed law (no network, no estimates, neither) are the flags
//!   `use_network` and `use_estimates` of [`crate::proposed::ProposedParams`].

pub mod fixed_time_smc;

pub use fixed_time_smc::{
    FixedTimeSmcController, FixedTimeSmcParams, HeadingSmcGains, SlidingLoopGains,
};

/// How every report names the fixed-time sliding-mode baseline (§17.2).
pub const FIXED_TIME_SMC_DESCRIPTION: &str =
    "reconstructed [48]-type baseline: fixed-time sliding mode, event-triggered (§17.2)";
