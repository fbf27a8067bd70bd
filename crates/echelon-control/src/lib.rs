//! Echelon's control law: the blocks of Ma, Gong & Wang (Drones 2024) and the controllers
//! built from them. Pure computation: no I/O, and step functions do not allocate.
//!
//! Section numbers (§N) refer to the project's implementation specification of the paper.
pub mod adaptive;
pub mod baseline;
pub mod bound;
pub mod cascade;
pub mod config;
pub mod controller;
pub mod envelope;
pub mod filter;
pub mod guidance;
pub mod hint;
pub mod lanes;
pub mod law;
pub mod math;
pub mod proposed;
pub mod rbf;
pub mod relane;
pub mod trigger;

#[cfg(test)]
mod test_support;

pub use baseline::{FixedTimeSmcController, FixedTimeSmcParams};
pub use cascade::CascadeParams;
pub use controller::{ControlInput, ControlOutput, FormationController, InnerLoopOutput};
pub use envelope::Envelope;
pub use law::{AgentController, Law, LawVariant, RobustTerm, RobustTerms};
pub use proposed::{ProposedController, ProposedParams, TimeTriggeredController};
