//! §16.4 (2): the RBF networks and adaptive laws estimate and compensate the disturbance and
//! fault effects (Figs. 9–10).

use super::text::{num, share, NO_FOLLOWERS};
use super::{Claim, ClaimInputs, ESTIMATE_FROM};

/// Least R² of each channel's estimate.
const R2_MIN: f64 = 0.5;

fn rule() -> String {
    format!(
        "Over t ≥ {} s, R² = 1 − Σ(ϑ − ϑ̂)² / Σ(ϑ − mean ϑ)², where ϑ̂ = d̂ + ÂᵀS is the sum the \
         control law subtracts and ϑ the true lumped disturbance (applied input − held command + \
         external disturbance, from the engine); reproduced when R² ≥ {} in both channels of \
         every follower, partly when in both channels of some, not reproduced when of none. R² \
         judges the sum, not its two parts.",
        num(ESTIMATE_FROM),
        num(R2_MIN)
    )
}

/// The claim.
pub(super) fn evaluate(inputs: &ClaimInputs<'_>) -> Claim {
    let m = inputs.metrics_by_id();
    let channels = |m: &super::FollowerSeriesMetrics| {
        [
            ("thrust", m.thrust_estimate_r2),
            ("yaw", m.torque_estimate_r2),
        ]
    };
    let good = |r: f64| r >= R2_MIN;
    let pass: Vec<bool> = m
        .iter()
        .map(|m| channels(m).iter().all(|(_, r)| good(*r)))
        .collect();
    let low: Vec<String> = m
        .iter()
        .flat_map(|m| {
            channels(m)
                .into_iter()
                .filter(|(_, r)| !good(*r))
                .map(move |(c, r)| {
                    if r.is_nan() {
                        format!(
                            "UAV{} {c} channel none (no samples over t ≥ {} s)",
                            m.id,
                            num(ESTIMATE_FROM)
                        )
                    } else {
                        format!("UAV{} {c} channel {r:.2}", m.id)
                    }
                })
        })
        .collect();
    let why = if m.is_empty() {
        NO_FOLLOWERS.to_string()
    } else if low.is_empty() {
        let (id, c, r) = m
            .iter()
            .flat_map(|m| channels(m).map(|(c, r)| (m.id, c, r)))
            .fold(
                (0, "", f64::INFINITY),
                |acc, x| if x.2 < acc.2 { x } else { acc },
            );
        format!(
            "R² ≥ {} in both channels of every follower (least: UAV{id} {c} channel, {r:.2})",
            num(R2_MIN)
        )
    } else {
        format!("R² below {}: {}", num(R2_MIN), low.join(", "))
    };
    Claim {
        key: "estimation",
        section: "§16.4 (2)",
        statement: "The RBF networks and adaptive laws estimate and compensate the disturbance \
                    and fault effects (Figs. 9–10)."
            .into(),
        measured: m
            .iter()
            .map(|m| {
                format!(
                    "UAV{}: R² = {:.2} (thrust channel), {:.2} (yaw channel) over t ≥ {} s",
                    m.id,
                    m.thrust_estimate_r2,
                    m.torque_estimate_r2,
                    num(ESTIMATE_FROM)
                )
            })
            .collect::<Vec<_>>()
            .join("; "),
        verdict: share(&pass),
        why,
        rule: rule(),
    }
}
