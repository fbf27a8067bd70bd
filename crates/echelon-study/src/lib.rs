//! Studies over many runs of Echelon's scenarios: the one calibration of the trigger
//! parameters against the paper's Table 2 ([`calibration`]).

pub mod calibration;
