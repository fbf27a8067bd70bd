//! The √2·b trap of the printed guidance law (§7.6, E2): which followers a paper-mode run ends
//! with held there. Used by the bound and the y-convergence claims, and by the report.

use super::text::percent;
use super::{ClaimInputs, FollowerSeriesMetrics};
use echelon_sim::metrics::AgentSummary;
use std::f64::consts::SQRT_2;

/// A follower is held by the trap when its final |e_y| is within this relative tolerance of
/// √2·b_y(t_end).
pub const TRAP_TOLERANCE: f64 = 0.05;

/// √2·b_y(t_end) of a follower \[m\].
pub(super) fn trap_level(m: &FollowerSeriesMetrics) -> f64 {
    SQRT_2 * m.final_b_y
}

/// Whether follower `a` (with its series `m`) never settles in y and ends with |e_y| within
/// [`TRAP_TOLERANCE`] of √2·b_y(t_end); trap mode aside.
fn held(a: &AgentSummary, m: &FollowerSeriesMetrics) -> bool {
    let trap = trap_level(m);
    a.settle.y.is_none() && (a.final_errors.e_y.abs() - trap).abs() < TRAP_TOLERANCE * trap
}

/// Ids of the followers a run ends with held at |e_y| = √2·b (in summary order): none unless
/// the run flew the printed guidance (`context.trap_mode`); a follower counts when it never
/// settles in y and its final |e_y| is within 5 % of √2·b_y(t_end) of its own series (matched
/// by id).
pub fn trapped(inputs: &ClaimInputs<'_>) -> Vec<usize> {
    if !inputs.context.trap_mode {
        return Vec::new();
    }
    inputs
        .summary
        .agents
        .iter()
        .filter(|a| inputs.series(a.id).is_some_and(|m| held(a, m)))
        .map(|a| a.id)
        .collect()
}

/// The trap rule, for the rules of the claims it explains.
pub(super) fn rule() -> String {
    format!(
        "In paper mode a follower that never settles in y and ends with |e_y| within ±{} of \
         √2·b_y(t_end) is reported as held by the √2·b trap of the printed guidance law (§7.6); \
         this explains the verdict and does not change it.",
        percent(TRAP_TOLERANCE)
    )
}

/// "UAV1 ends at |e_y| = √2·b(t_end) = 2.83 m (e_y = -2.83 m)" for each trapped follower in
/// `ids`, joined by "; ".
pub(super) fn held_at(inputs: &ClaimInputs<'_>, ids: &[usize]) -> String {
    ids.iter()
        .filter_map(|&id| {
            let a = inputs.summary.agents.iter().find(|a| a.id == id)?;
            let m = inputs.series(id)?;
            Some(format!(
                "UAV{id} ends at |e_y| = √2·b(t_end) = {:.2} m (e_y = {:+.2} m)",
                trap_level(m),
                a.final_errors.e_y
            ))
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// What the trap is, as a clause (the spec's analysis; the code only detects the end state).
pub(super) const EQUILIBRIUM: &str =
    "the stable equilibrium of the printed guidance law beyond the bound (§7.6, E2)";
