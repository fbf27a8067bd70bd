//! §16.4 (5): the followers' final speed and heading match the leader's.

use super::text::{num, share, NO_FOLLOWERS};
use super::{Claim, ClaimInputs};
use echelon_scenario::scenario::MetricsParams;

/// "|Δu| ≤ 0.5 m/s and |Δψ| ≤ 0.05 rad" from the run's tolerances.
fn tolerances(p: &MetricsParams) -> String {
    format!(
        "|Δu| ≤ {} m/s and |Δψ| ≤ {} rad",
        num(p.speed_tolerance),
        num(p.heading_tolerance)
    )
}

fn rule(p: &MetricsParams) -> String {
    format!(
        "At the last recorded step, Δu = u − U_d and Δψ = wrap(ψ − ψ_d) against the desired \
         point's speed and course must satisfy {} (the run's settling tolerances, `[metrics]`); \
         reproduced when every follower does, partly when some do, not reproduced when none does.",
        tolerances(p)
    )
}

/// The claim.
pub(super) fn evaluate(inputs: &ClaimInputs<'_>) -> Claim {
    let agents = &inputs.summary.agents;
    let p = &inputs.context.tolerances;
    let pass: Vec<bool> = agents
        .iter()
        .map(|a| {
            a.final_errors.speed_error.abs() <= p.speed_tolerance
                && a.final_errors.heading_error.abs() <= p.heading_tolerance
        })
        .collect();
    let why = if agents.is_empty() {
        NO_FOLLOWERS.to_string()
    } else {
        let t_end = agents
            .iter()
            .map(|a| a.final_errors.t)
            .fold(f64::NEG_INFINITY, f64::max);
        let outside: Vec<String> = agents
            .iter()
            .zip(&pass)
            .filter(|(_, p)| !**p)
            .map(|(a, _)| {
                format!(
                    "UAV{} Δu = {:+.3} m/s, Δψ = {:+.4} rad",
                    a.id, a.final_errors.speed_error, a.final_errors.heading_error
                )
            })
            .collect();
        if outside.is_empty() {
            let du = agents
                .iter()
                .map(|a| a.final_errors.speed_error.abs())
                .fold(0.0, f64::max);
            let dpsi = agents
                .iter()
                .map(|a| a.final_errors.heading_error.abs())
                .fold(0.0, f64::max);
            format!(
                "every follower within {} at t_end = {} s (largest |Δu| = {du:.3} m/s, |Δψ| = \
                 {dpsi:.4} rad)",
                tolerances(p),
                num(t_end)
            )
        } else {
            format!(
                "outside {} at t_end = {} s: {}",
                tolerances(p),
                num(t_end),
                outside.join("; ")
            )
        }
    };
    Claim {
        key: "final_match",
        section: "§16.4 (5)",
        statement: "The followers' final speed and heading match the leader's.".into(),
        measured: agents
            .iter()
            .map(|a| {
                format!(
                    "UAV{}: Δu = {:+.3} m/s, Δψ = {:+.4} rad",
                    a.id, a.final_errors.speed_error, a.final_errors.heading_error
                )
            })
            .collect::<Vec<_>>()
            .join("; "),
        verdict: share(&pass),
        why,
        rule: rule(p),
    }
}
