//! §16.3: UAV2 flies faster than the others at first, because it starts furthest from its slot.

use super::text::{num, sig3, uav_list};
use super::{Claim, ClaimInputs, Verdict, PEAK_SPEED_WINDOW};

/// The follower the claim is about.
const UAV: usize = 2;

fn rule() -> String {
    format!(
        "Reproduced when UAV{UAV} has both the largest peak speed over the first {} s and the \
         largest distance to its slot at t = 0, partly when it has one of the two, not \
         reproduced when it has neither. Equal largest values give no single fastest (or \
         furthest) follower; values that are not finite numbers are left out. Not assessed \
         without UAV{UAV} and at least one other follower.",
        num(PEAK_SPEED_WINDOW)
    )
}

/// The largest of some followers' values.
#[derive(Debug, PartialEq)]
enum Top {
    /// One follower has it, ahead of the next (if any) by a margin.
    One {
        id: usize,
        value: f64,
        next: Option<(usize, f64)>,
    },
    /// Several share it exactly.
    Tie { ids: Vec<usize>, value: f64 },
    /// No finite value.
    Nothing,
}

/// The largest finite value of (id, value) pairs; ties and ids in ascending id order, so the
/// result does not depend on the order of the input.
fn top(values: &[(usize, f64)]) -> Top {
    let mut finite: Vec<(usize, f64)> =
        values.iter().copied().filter(|v| v.1.is_finite()).collect();
    finite.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let Some(&(id, value)) = finite.first() else {
        return Top::Nothing;
    };
    let ids: Vec<usize> = finite
        .iter()
        .filter(|v| v.1 == value)
        .map(|v| v.0)
        .collect();
    if ids.len() > 1 {
        return Top::Tie { ids, value };
    }
    Top::One {
        id,
        value,
        next: finite.get(1).copied(),
    }
}

impl Top {
    fn id(&self) -> Option<usize> {
        match self {
            Top::One { id, .. } => Some(*id),
            _ => None,
        }
    }

    /// "UAV1 (105.5 m/s, 16.5 m/s more than UAV2)".
    fn describe(&self, unit: &str) -> String {
        match self {
            Top::One { id, value, next } => match next {
                Some((n, v)) => format!(
                    "UAV{id} ({value:.1} {unit}, {} {unit} more than UAV{n})",
                    sig3(value - v)
                ),
                None => format!("UAV{id} ({value:.1} {unit})"),
            },
            Top::Tie { ids, value } => {
                format!("none ({} tie at {value:.1} {unit})", uav_list(ids))
            }
            Top::Nothing => "none (no finite value)".into(),
        }
    }
}

/// Followers whose value is left out, "; no finite peak speed: UAV3".
fn left_out(values: &[(usize, f64)], what: &str) -> String {
    let ids: Vec<usize> = values
        .iter()
        .filter(|v| !v.1.is_finite())
        .map(|v| v.0)
        .collect();
    if ids.is_empty() {
        String::new()
    } else {
        format!("; no finite {what}: {}", uav_list(&ids))
    }
}

/// The claim.
pub(super) fn evaluate(inputs: &ClaimInputs<'_>) -> Claim {
    let m = inputs.metrics_by_id();
    let speeds: Vec<(usize, f64)> = m.iter().map(|m| (m.id, m.peak_speed_first_10s)).collect();
    let distances: Vec<(usize, f64)> = m.iter().map(|m| (m.id, m.initial_distance)).collect();
    let measured = m
        .iter()
        .map(|m| {
            format!(
                "UAV{}: peak speed {:.1} m/s in the first {} s, {:.1} m from its slot at t = 0",
                m.id,
                m.peak_speed_first_10s,
                num(PEAK_SPEED_WINDOW),
                m.initial_distance
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let (verdict, why) = if m.len() < 2 || inputs.series(UAV).is_none() {
        let ids: Vec<usize> = m.iter().map(|m| m.id).collect();
        (
            Verdict::NotAssessed,
            format!(
                "needs UAV{UAV} and at least one other follower; the run has {}",
                if ids.is_empty() {
                    "no followers".to_string()
                } else {
                    uav_list(&ids)
                }
            ),
        )
    } else {
        let fastest = top(&speeds);
        let furthest = top(&distances);
        let (f, d) = (fastest.id() == Some(UAV), furthest.id() == Some(UAV));
        let verdict = match (f, d) {
            (true, true) => Verdict::Reproduced,
            (false, false) => Verdict::NotReproduced,
            _ => Verdict::Partly,
        };
        (
            verdict,
            format!(
                "fastest at first: {}; furthest at t = 0: {}{}{}",
                fastest.describe("m/s"),
                furthest.describe("m"),
                left_out(&speeds, "peak speed"),
                left_out(&distances, "initial distance")
            ),
        )
    };
    Claim {
        key: "uav2_fastest",
        section: "§16.3",
        statement: format!(
            "UAV{UAV} flies faster than the others at first, because it starts furthest from its \
             slot."
        ),
        measured,
        verdict,
        why,
        rule: rule(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn top_is_deterministic_with_ties_and_nan() {
        let a = [(1, 3.0), (2, f64::NAN), (3, 2.0)];
        assert_eq!(
            top(&a),
            Top::One {
                id: 1,
                value: 3.0,
                next: Some((3, 2.0))
            }
        );
        let tie = [(3, 5.0), (1, 5.0), (2, 4.0)];
        assert_eq!(
            top(&tie),
            Top::Tie {
                ids: vec![1, 3],
                value: 5.0
            }
        );
        assert_eq!(top(&[(1, f64::NAN), (2, f64::NEG_INFINITY)]), Top::Nothing);
        // The order of the input does not matter.
        let mut rev = a;
        rev.reverse();
        assert_eq!(top(&rev), top(&a));
    }
}
