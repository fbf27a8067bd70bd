//! Results the paper reports (§16), for putting our numbers beside them.

/// Table 2 row of one follower: inter-event times \[s\] (§16.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table2Row {
    /// Heading (yaw-moment) loop: min, max, average.
    pub heading: [f64; 3],
    /// Velocity (thrust) loop: min, max, average.
    pub velocity: [f64; 3],
}

/// Table 2 of the paper, UAV 1–3 (§16.1).
pub const TABLE2: [Table2Row; 3] = [
    Table2Row {
        heading: [0.010, 0.970, 0.124],
        velocity: [0.010, 2.390, 0.118],
    },
    Table2Row {
        heading: [0.010, 1.850, 0.120],
        velocity: [0.010, 2.040, 0.113],
    },
    Table2Row {
        heading: [0.010, 1.130, 0.121],
        velocity: [0.010, 3.780, 0.097],
    },
];

/// Reported share of time-triggered updates used, UAV 1–3 (§16.2) \[fraction\].
pub const TRIGGER_RATIO: [f64; 3] = [0.082, 0.086, 0.092];

/// x-error convergence time \[s\] (§16.3; with the y error, speed and heading times below).
pub const SETTLE_X: f64 = 28.0;
/// y-error convergence time \[s\].
pub const SETTLE_Y: f64 = 18.0;
/// Speed convergence time \[s\].
pub const SETTLE_SPEED: f64 = 8.0;
/// Heading convergence time \[s\].
pub const SETTLE_HEADING: f64 = 14.0;

/// The actuator outputs (force and torque, Figs. 11–12) are claimed stable within this time
/// \[s\] (§16.3).
pub const ACTUATORS_STABLE: f64 = 10.0;

/// The velocity-loop event density is claimed to drop after about this time \[s\] (§16.3,
/// Fig. 14).
pub const DENSITY_DROP_VELOCITY: f64 = 8.0;

/// The heading-loop event density is claimed to drop after about this time \[s\] (§16.3,
/// Fig. 13).
pub const DENSITY_DROP_HEADING: f64 = 14.0;
