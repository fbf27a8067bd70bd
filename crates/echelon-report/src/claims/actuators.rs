//! §16.3: the actuator outputs (force and torque, Figs. 11–12) become stable within 10 s.

use super::text::{late_margin, num, share, LATE, NO_FOLLOWERS};
use super::{Claim, ClaimInputs, FollowerSeriesMetrics, STABLE_FACTOR};
use echelon_scenario::paper;

fn limit() -> f64 {
    paper::ACTUATORS_STABLE * LATE
}

fn rule() -> String {
    format!(
        "An applied input (T, τ) is stable from the last time its magnitude exceeds {}× its \
         largest magnitude over the second half of the run; a follower passes when the later of \
         its two times is within the claimed {} s {} = {:.1} s. Reproduced when every follower \
         passes, partly when some do, not reproduced when none does.",
        num(STABLE_FACTOR),
        num(paper::ACTUATORS_STABLE),
        late_margin(),
        limit()
    )
}

/// The later of a follower's two stability times \[s\].
fn stable(m: &FollowerSeriesMetrics) -> f64 {
    m.thrust_stable.max(m.torque_stable)
}

/// The claim.
pub(super) fn evaluate(inputs: &ClaimInputs<'_>) -> Claim {
    let m = inputs.metrics_by_id();
    let limit = limit();
    let pass: Vec<bool> = m.iter().map(|m| stable(m) <= limit).collect();
    let late: Vec<String> = m
        .iter()
        .zip(&pass)
        .filter(|(_, p)| !**p)
        .map(|(m, _)| {
            format!(
                "UAV{} from {:.1} s (T {:.1} s, τ {:.1} s)",
                m.id,
                stable(m),
                m.thrust_stable,
                m.torque_stable
            )
        })
        .collect();
    let bound = format!(
        "limit {limit:.1} s (claimed {} s, {})",
        num(paper::ACTUATORS_STABLE),
        late_margin()
    );
    let why = if m.is_empty() {
        NO_FOLLOWERS.to_string()
    } else if late.is_empty() {
        let (id, t) = m
            .iter()
            .map(|m| (m.id, stable(m)))
            .fold(
                (0, f64::NEG_INFINITY),
                |acc, x| if x.1 > acc.1 { x } else { acc },
            );
        format!("every follower stable by {t:.1} s (the latest, UAV{id}); {bound}")
    } else {
        format!("stable only later: {}; {bound}", late.join(", "))
    };
    Claim {
        key: "actuators_stable",
        section: "§16.3",
        statement: format!(
            "The actuator outputs (force and torque, Figs. 11–12) become stable within {} s.",
            num(paper::ACTUATORS_STABLE)
        ),
        measured: m
            .iter()
            .map(|m| {
                format!(
                    "UAV{}: T from {:.1} s, τ from {:.1} s",
                    m.id, m.thrust_stable, m.torque_stable
                )
            })
            .collect::<Vec<_>>()
            .join("; "),
        verdict: share(&pass),
        why,
        rule: rule(),
    }
}
