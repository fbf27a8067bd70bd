//! The models of Echelon's simulated world, each a pure function of its parameters: the
//! plants the agents fly ([`plant`]: the §4.1 point mass and the 6-DOF aircraft behind its
//! autopilot), the reference trajectory ([`mod@reference`], §5.3), actuator faults
//! ([`fault`], §12.1–12.2), external disturbances ([`disturbance`], §12.3), formations and
//! their graphs ([`formation`], [`graph`], §5), the network between the agents ([`network`],
//! beyond the paper) and the seeded random streams they draw from ([`random`]). No I/O: scenario files are `echelon-scenario`'s job, stepping `echelon-sim`'s.
//!
//! Section numbers (§N) refer to the project's implementation specification of the paper.

pub use echelon_control::config::ConfigError;
pub mod disturbance;
pub mod fault;
pub mod formation;
pub mod graph;
pub mod network;
pub mod plant;
pub mod random;
pub mod reference;
