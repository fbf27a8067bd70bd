//! Six-degree-of-freedom fixed-wing aircraft for Echelon (issue #7): the Beard & McLain
//! Aerosonde model, trim, finite-difference linearisation with transfer functions and modes,
//! and the successive-loop-closure autopilot, validated against JSBSim goldens.
//!
//! Section references "README §n" are to the Aerosonde validation kit's README
//! (`shared/sixdof/README.md`), which specifies the model, the check numbers and the goldens.
//!
//! * [`airframe`]: the parameter set (one TOML file per aircraft; Aerosonde embedded).
//! * [`state`]: quaternion and Euler states, controls, wind, air data, observations.
//! * [`model`]: forces and moments, equations of motion, RK4 step.
//! * [`mod@trim`]: trim at airspeed, flight-path angle and turn radius.
//! * [`linear`]: Jacobians, transfer-function coefficients, linear modes.
//! * [`autopilot`]: roll/course, pitch/altitude, airspeed/throttle loops and yaw damper.
//! * [`turbulence`]: Dryden gusts from caller-supplied white noise.

#![warn(missing_docs)]

pub mod airframe;
pub mod autopilot;
pub mod linalg;
pub mod linear;
pub mod model;
pub mod state;
pub mod trim;
pub mod turbulence;

pub use airframe::Airframe;
pub use autopilot::{Autopilot, AutopilotParams, Setpoints};
pub use model::{Aircraft, ForcesMoments};
pub use state::{Controls, EulerState, Observation, State, Wind};
pub use trim::{trim, Trim, TrimRequest};
pub use turbulence::{DrydenGust, DrydenParams};
