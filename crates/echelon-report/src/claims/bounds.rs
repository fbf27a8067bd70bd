//! §16.4 (1): the x and y errors always stay within the predefined bounds.

use super::text::{share, uav_list, NO_FOLLOWERS};
use super::{trap, Claim, ClaimInputs};
use echelon_sim::metrics::AgentSummary;

fn rule() -> String {
    format!(
        "Reproduced when no follower has a step with |e_x| ≥ b_x or |e_y| ≥ b_y (summary.json \
         `bound.violation_steps`); partly when some followers have none; not reproduced when \
         every follower has one. {}",
        trap::rule()
    )
}

/// How each violator started, from its series: speed, heading against its desired point's
/// course, that point's speed, and |e(0)|/b(0).
fn start_conditions(inputs: &ClaimInputs<'_>, violators: &[&AgentSummary]) -> String {
    let starts: Vec<String> = violators
        .iter()
        .filter_map(|a| {
            let m = inputs.series(a.id)?;
            Some(format!(
                "UAV{} at {:.1} m/s, {:.0}° off its desired point's course, the point moving at \
                 {:.1} m/s",
                a.id,
                m.initial_speed,
                m.initial_course_offset.to_degrees().abs(),
                m.initial_target_speed
            ))
        })
        .collect();
    if starts.is_empty() {
        return String::new();
    }
    let ratios: Vec<(usize, f64)> = violators
        .iter()
        .filter_map(|a| inputs.series(a.id).map(|m| (a.id, m.initial_bound_ratio)))
        .filter(|(_, r)| r.is_finite())
        .collect();
    let outside: Vec<(usize, f64)> = ratios.iter().copied().filter(|(_, r)| *r >= 1.0).collect();
    let list = |v: &[(usize, f64)]| {
        v.iter()
            .map(|(id, r)| format!("UAV{id} {r:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let initial = if ratios.is_empty() {
        "|e(0)| < b(0)".to_string()
    } else if outside.is_empty() {
        format!("|e(0)| < b(0), which held (|e(0)|/b(0): {})", list(&ratios))
    } else {
        format!(
            "|e(0)| < b(0), which did not hold (|e(0)|/b(0): {})",
            list(&outside)
        )
    };
    format!(
        ". At t = 0: {}. The guarantee of §7.6 needs {initial}, and inner loops that track ψ_d \
         and u_d exactly, which the paper does not state (E2)",
        starts.join("; ")
    )
}

/// The claim.
pub(super) fn evaluate(inputs: &ClaimInputs<'_>) -> Claim {
    let agents = &inputs.summary.agents;
    let violators: Vec<&AgentSummary> = agents
        .iter()
        .filter(|a| a.bound.violation_steps > 0)
        .collect();
    let measured = agents
        .iter()
        .map(|a| {
            format!(
                "UAV{}: max |e_x|/b_x = {:.2}, max |e_y|/b_y = {:.2}, outside {:.2} s",
                a.id, a.bound.max_ratio_x, a.bound.max_ratio_y, a.bound.violation_time
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let why = if agents.is_empty() {
        NO_FOLLOWERS.to_string()
    } else if violators.is_empty() {
        "no follower left its bound".to_string()
    } else {
        let mut w = format!(
            "{} leave their bounds (first at t = {})",
            uav_list(&violators.iter().map(|a| a.id).collect::<Vec<_>>()),
            violators
                .iter()
                .filter_map(|a| a.bound.first_violation_t)
                .map(|t| format!("{t:.2} s"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        w.push_str(&start_conditions(inputs, &violators));
        let held: Vec<usize> = trap::trapped(inputs)
            .into_iter()
            .filter(|id| violators.iter().any(|a| a.id == *id))
            .collect();
        if !held.is_empty() {
            w.push_str(&format!(
                "; in paper mode {}, {}",
                trap::held_at(inputs, &held),
                trap::EQUILIBRIUM
            ));
        }
        w
    };
    Claim {
        key: "bounds",
        section: "§16.4 (1)",
        statement: "The x and y errors always stay within the predefined bounds.".into(),
        measured,
        verdict: share(
            &agents
                .iter()
                .map(|a| a.bound.violation_steps == 0)
                .collect::<Vec<_>>(),
        ),
        why,
        rule: rule(),
    }
}
