//! What can go wrong with one agent in one step, and the divergence report made from it.

use super::Divergence;
use echelon_scenario::scenario::DivergenceLimits;

/// When a problem was found: the order of the kinds is the order in which a step meets them,
/// so the first problem of a step is the smallest (kind, agent index).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum IssueKind {
    /// A signal computed at t_k (desired point, guidance, demand, command, applied input) is
    /// not finite: the run stops before integrating.
    Command,
    /// The state at t_k+1 is not finite or beyond a divergence limit.
    State,
}

/// The signal that went wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Signal {
    /// Desired point x_d.
    DesiredX,
    /// Desired point y_d.
    DesiredY,
    /// Desired heading ψ_d.
    DesiredHeading,
    /// Desired speed u_d.
    DesiredSpeed,
    /// Desired yaw rate r_d.
    DesiredYawRate,
    /// Continuous yaw-moment command τ_d.
    TorqueCommand,
    /// Continuous thrust command T_d.
    ThrustCommand,
    /// Applied yaw moment τ.
    AppliedTorque,
    /// Applied thrust T.
    AppliedThrust,
    /// A state that is not finite: a planar component (`x`, …, `r`) or a plant's own state
    /// (e.g. `aircraft.q`).
    NonFiniteState(&'static str),
    /// The speed u beyond `divergence.max_speed`.
    Speed,
    /// The yaw rate r beyond `divergence.max_yaw_rate`.
    YawRate,
    /// max(|e_x|, |e_y|) beyond `divergence.max_position_error`.
    PositionError,
}

impl Signal {
    /// The signal's name in reports (`summary.json`'s `divergence.signal`).
    pub(crate) fn name(self) -> &'static str {
        match self {
            Signal::DesiredX => "x_d",
            Signal::DesiredY => "y_d",
            Signal::DesiredHeading => "psi_d",
            Signal::DesiredSpeed => "u_d",
            Signal::DesiredYawRate => "r_d",
            Signal::TorqueCommand => "tau_d",
            Signal::ThrustCommand => "thrust_d",
            Signal::AppliedTorque => "tau_applied",
            Signal::AppliedThrust => "thrust_applied",
            Signal::NonFiniteState(name) => name,
            Signal::Speed => "u",
            Signal::YawRate => "r",
            Signal::PositionError => "position_error",
        }
    }

    /// Where a command-level signal comes from, for the report's sentence.
    fn source(self) -> &'static str {
        match self {
            Signal::DesiredX | Signal::DesiredY => "the desired point's",
            Signal::DesiredHeading | Signal::DesiredSpeed => "the guidance's",
            Signal::AppliedTorque | Signal::AppliedThrust => "the applied input",
            _ => "the controller's",
        }
    }
}

/// One problem of one agent in one step (turned into a [`Divergence`] on the main thread).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Issue {
    pub(crate) kind: IssueKind,
    pub(crate) signal: Signal,
    pub(crate) value: f64,
}

impl Issue {
    /// The first of the named values that is NaN or infinite, as a command-level issue.
    pub(crate) fn first_non_finite(signals: &[(Signal, f64)]) -> Option<Issue> {
        signals
            .iter()
            .find(|(_, v)| !v.is_finite())
            .map(|&(signal, value)| Issue {
                kind: IssueKind::Command,
                signal,
                value,
            })
    }

    /// The divergence report of this issue, found at step `k` for agent `agent` (vertex id)
    /// with step `h`: a command-level issue is dated t_k, a state issue t_k+1.
    pub(crate) fn report(
        self,
        k: u64,
        h: f64,
        agent: usize,
        limits: &DivergenceLimits,
    ) -> Divergence {
        let name = self.signal.name();
        let (step, reason) = match self.kind {
            IssueKind::Command => (
                k,
                format!(
                    "{} {name} is not finite ({})",
                    self.signal.source(),
                    self.value
                ),
            ),
            IssueKind::State => {
                let why = match self.signal {
                    Signal::Speed => format!("exceeds divergence.max_speed = {}", limits.max_speed),
                    Signal::YawRate => {
                        format!("exceeds divergence.max_yaw_rate = {}", limits.max_yaw_rate)
                    }
                    Signal::PositionError => format!(
                        "exceeds divergence.max_position_error = {}",
                        limits.max_position_error
                    ),
                    _ => "is not finite".to_string(),
                };
                (k + 1, format!("{name} {why}"))
            }
        };
        Divergence {
            t: step as f64 * h,
            step,
            agent,
            signal: name.into(),
            value: self.value,
            reason,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A command problem is dated t_k and names its source; a state problem t_k+1, with the
    /// limit it passed; a non-finite state is "not finite", even when it is the speed.
    #[test]
    fn reports_name_the_signal_its_source_and_the_limit() {
        let limits = DivergenceLimits::default();
        let command = Issue::first_non_finite(&[
            (Signal::DesiredX, 1.0),
            (Signal::DesiredHeading, f64::NAN),
            (Signal::TorqueCommand, f64::INFINITY),
        ])
        .unwrap();
        let d = command.report(7, 0.01, 3, &limits);
        assert_eq!((d.step, d.agent, d.signal.as_str()), (7, 3, "psi_d"));
        assert_eq!(d.t, 7.0 * 0.01);
        assert!(
            d.reason.starts_with("the guidance's psi_d is not finite"),
            "{}",
            d.reason
        );
        let speed = Issue {
            kind: IssueKind::State,
            signal: Signal::Speed,
            value: 2e3,
        };
        let d = speed.report(7, 0.01, 3, &limits);
        assert_eq!(d.step, 8);
        assert_eq!(d.reason, "u exceeds divergence.max_speed = 1000");
        let nan_u = Issue {
            kind: IssueKind::State,
            signal: Signal::NonFiniteState("u"),
            value: f64::NAN,
        };
        assert_eq!(nan_u.report(7, 0.01, 3, &limits).reason, "u is not finite");
        assert!(IssueKind::Command < IssueKind::State);
        assert!(Issue::first_non_finite(&[(Signal::DesiredX, 0.0)]).is_none());
    }
}
