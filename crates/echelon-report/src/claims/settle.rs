//! §16.3: the four convergence times (x error ≈ 28 s, y error ≈ 18 s, speed ≈ 8 s, heading
//! ≈ 14 s), one evaluator each over one shared rule.

use super::text::{late_margin, num, settle_time, share, uav_list, LATE, NO_FOLLOWERS};
use super::{trap, Claim, ClaimInputs};
use echelon_scenario::paper;
use echelon_scenario::scenario::MetricsParams;
use echelon_sim::metrics::AgentSummary;

/// The path-frame axis of a position claim.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Axis {
    X,
    Y,
}

/// One convergence claim.
struct Spec {
    key: &'static str,
    /// The statement, with `{}` for the claimed time.
    statement: fn(&str) -> String,
    /// Claimed time \[s\].
    claimed: f64,
    /// The settle time it reads.
    pick: fn(&AgentSummary) -> Option<f64>,
    /// What "settled" means, from the run's tolerances.
    tolerance: fn(&MetricsParams) -> String,
    /// The bound of a position claim.
    axis: Option<Axis>,
}

/// §16.3, x error.
pub(super) fn settle_x(inputs: &ClaimInputs<'_>) -> Claim {
    settle(
        inputs,
        &Spec {
            key: "settle_x",
            statement: |t| {
                format!(
                    "The followers' x (along-track) errors converge to about 0 at around {t} s."
                )
            },
            claimed: paper::SETTLE_X,
            pick: |a| a.settle.x,
            tolerance: |p| format!("|e_x| ≤ {} m", num(p.position_tolerance)),
            axis: Some(Axis::X),
        },
    )
}

/// §16.3, y error (with the √2·b trap in paper mode).
pub(super) fn settle_y(inputs: &ClaimInputs<'_>) -> Claim {
    settle(
        inputs,
        &Spec {
            key: "settle_y",
            statement: |t| {
                format!(
                    "The followers' y (cross-track) errors converge to about 0 at around {t} s."
                )
            },
            claimed: paper::SETTLE_Y,
            pick: |a| a.settle.y,
            tolerance: |p| format!("|e_y| ≤ {} m", num(p.position_tolerance)),
            axis: Some(Axis::Y),
        },
    )
}

/// §16.3, speed.
pub(super) fn settle_speed(inputs: &ClaimInputs<'_>) -> Claim {
    settle(
        inputs,
        &Spec {
            key: "settle_speed",
            statement: |t| format!("The followers' speeds match the leader's after about {t} s."),
            claimed: paper::SETTLE_SPEED,
            pick: |a| a.settle.speed,
            tolerance: |p| {
                format!(
                    "|u − U_d| ≤ {} m/s of the desired point's speed",
                    num(p.speed_tolerance)
                )
            },
            axis: None,
        },
    )
}

/// §16.3, heading.
pub(super) fn settle_heading(inputs: &ClaimInputs<'_>) -> Claim {
    settle(
        inputs,
        &Spec {
            key: "settle_heading",
            statement: |t| {
                format!("The followers' headings align with the leader's at about {t} s.")
            },
            claimed: paper::SETTLE_HEADING,
            pick: |a| a.settle.heading,
            tolerance: |p| {
                format!(
                    "|wrap(ψ − ψ_d)| ≤ {} rad of the desired point's course",
                    num(p.heading_tolerance)
                )
            },
            axis: None,
        },
    )
}

fn rule(s: &Spec, p: &MetricsParams) -> String {
    let mut r = format!(
        "Settled means staying within {} from the settle time to the end of the run (summary.json \
         `settle`); reproduced when every follower has settled no later than the claimed {} s \
         {} = {:.1} s, partly when some have, not reproduced when none has.",
        (s.tolerance)(p),
        num(s.claimed),
        late_margin(),
        s.claimed * LATE
    );
    if s.axis == Some(Axis::Y) {
        r.push(' ');
        r.push_str(&trap::rule());
    }
    r
}

fn settle(inputs: &ClaimInputs<'_>, s: &Spec) -> Claim {
    let agents = &inputs.summary.agents;
    let limit = s.claimed * LATE;
    let values: Vec<Option<f64>> = agents.iter().map(s.pick).collect();
    let pass: Vec<bool> = values
        .iter()
        .map(|v| v.is_some_and(|t| t <= limit))
        .collect();
    let measured = agents
        .iter()
        .zip(&values)
        .map(|(a, v)| format!("UAV{} {}", a.id, settle_time(*v)))
        .collect::<Vec<_>>()
        .join(", ");
    let late: Vec<(&AgentSummary, Option<f64>)> = agents
        .iter()
        .zip(&values)
        .zip(&pass)
        .filter(|(_, p)| !**p)
        .map(|((a, v), _)| (a, *v))
        .collect();
    let late_ids: Vec<usize> = late.iter().map(|(a, _)| a.id).collect();
    let why = if agents.is_empty() {
        NO_FOLLOWERS.to_string()
    } else if late.is_empty() {
        format!(
            "every follower settled by {limit:.1} s (claimed {} s, {} allowed)",
            num(s.claimed),
            late_margin()
        )
    } else {
        let mut w = format!(
            "{} not settled by {limit:.1} s ({})",
            uav_list(&late_ids),
            late.iter()
                .map(|(a, v)| match v {
                    Some(t) => format!("UAV{} at {t:.1} s", a.id),
                    None => format!("UAV{} never", a.id),
                })
                .collect::<Vec<_>>()
                .join(", ")
        );
        w.push_str(&notes(inputs, s, &late));
        w
    };
    Claim {
        key: s.key,
        section: "§16.3",
        statement: (s.statement)(&num(s.claimed)),
        measured,
        verdict: share(&pass),
        why,
        rule: rule(s, &inputs.context.tolerances),
    }
}

/// What the late followers' ends and bounds say: held by the trap (y, paper mode), outside
/// the bound at the end (x, y), and whether they are the ones that left their bounds.
fn notes(inputs: &ClaimInputs<'_>, s: &Spec, late: &[(&AgentSummary, Option<f64>)]) -> String {
    let mut w = String::new();
    let held: Vec<usize> = if s.axis == Some(Axis::Y) {
        trap::trapped(inputs)
            .into_iter()
            .filter(|id| late.iter().any(|(a, _)| a.id == *id))
            .collect()
    } else {
        Vec::new()
    };
    if !held.is_empty() {
        w.push_str(&format!(
            "; {}, {}",
            trap::held_at(inputs, &held),
            trap::EQUILIBRIUM
        ));
    }
    if let Some(axis) = s.axis {
        for (a, _) in late {
            let Some(m) = inputs.series(a.id) else {
                continue;
            };
            let (e, b, name) = match axis {
                Axis::X => (a.final_errors.e_x, m.final_b_x, "e_x"),
                Axis::Y => (a.final_errors.e_y, m.final_b_y, "e_y"),
            };
            if e.abs() >= b && !held.contains(&a.id) {
                w.push_str(&format!(
                    "; UAV{} ends outside its bound ({name} = {e:.2} m, b = {b:.2} m)",
                    a.id
                ));
            }
        }
    }
    let left: Vec<&AgentSummary> = late
        .iter()
        .map(|(a, _)| *a)
        .filter(|a| a.bound.violation_steps > 0)
        .collect();
    if !left.is_empty() {
        let all_violators: Vec<usize> = inputs
            .summary
            .agents
            .iter()
            .filter(|a| a.bound.violation_steps > 0)
            .map(|a| a.id)
            .collect();
        let ids: Vec<usize> = left.iter().map(|a| a.id).collect();
        let first = left
            .iter()
            .filter_map(|a| a.bound.first_violation_t)
            .map(|t| format!("{t:.2} s"))
            .collect::<Vec<_>>()
            .join(", ");
        if ids.len() == late.len() && ids == all_violators {
            w.push_str(&format!(
                "; the late followers are exactly those that left their bounds ({}, first at t = \
                 {first})",
                uav_list(&ids)
            ));
        } else {
            w.push_str(&format!(
                "; late followers that left their bounds: {} (first at t = {first})",
                uav_list(&ids)
            ));
        }
    }
    w
}
