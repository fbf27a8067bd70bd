//! §16.4 (3): no Zeno behaviour — events are at least one step apart (0.010 s in Table 2).

use super::text::{num, NO_FOLLOWERS};
use super::{Claim, ClaimInputs, Verdict};
use echelon_scenario::paper;

/// Relative slack on h: step counts × h carry rounding.
const ROUNDING: f64 = 1e-9;

fn rule() -> String {
    format!(
        "For every loop of every follower with at least two events, the shortest inter-event \
         time (summary.json `events.*.min`) must be at least one step h (to a relative {ROUNDING:e} \
         for rounding); a loop with fewer than two events has no interval and does not \
         contradict the claim. Reproduced when no loop is shorter, not reproduced when one is \
         (there is no partly); not assessed without followers. The trigger is sampled once per \
         step (§11.3), so this checks the discrete-time implementation, not the \
         continuous-time bound φ/Γ of §13."
    )
}

/// The shortest interval of one loop.
struct Loop {
    id: usize,
    name: &'static str,
    min: Option<f64>,
}

/// The claim.
pub(super) fn evaluate(inputs: &ClaimInputs<'_>) -> Claim {
    let s = inputs.summary;
    let h = s.h;
    let loops: Vec<Loop> = s
        .agents
        .iter()
        .flat_map(|a| {
            [
                Loop {
                    id: a.id,
                    name: "heading",
                    min: a.events.heading.min,
                },
                Loop {
                    id: a.id,
                    name: "velocity",
                    min: a.events.velocity.min,
                },
            ]
        })
        .collect();
    let ok = |v: f64| v >= h * (1.0 - ROUNDING);
    let with: Vec<(&Loop, f64)> = loops.iter().filter_map(|l| l.min.map(|m| (l, m))).collect();
    let short: Vec<String> = with
        .iter()
        .filter(|(_, m)| !ok(*m))
        .map(|(l, m)| format!("UAV{} {} {} s", l.id, l.name, num(*m)))
        .collect();
    let without: Vec<String> = loops
        .iter()
        .filter(|l| l.min.is_none())
        .map(|l| format!("UAV{} {}", l.id, l.name))
        .collect();
    let overall = with.iter().map(|w| w.1).fold(f64::INFINITY, f64::min);
    let mut measured = if with.is_empty() {
        "no loop had two events".to_string()
    } else {
        format!(
            "minimum inter-event time over all loops: {} s (h = {} s); {}",
            num(overall),
            num(h),
            with.iter()
                .map(|(l, m)| format!("UAV{} {} {m:.3} s", l.id, l.name))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    if !without.is_empty() {
        measured.push_str(&format!("; fewer than two events: {}", without.join(", ")));
    }
    let (verdict, why) = if s.agents.is_empty() {
        (Verdict::NotAssessed, NO_FOLLOWERS.to_string())
    } else if !short.is_empty() {
        (
            Verdict::NotReproduced,
            format!(
                "shorter than one step h = {} s: {}",
                num(h),
                short.join(", ")
            ),
        )
    } else {
        let at_h = with
            .iter()
            .filter(|(_, m)| *m < h * (1.0 + ROUNDING))
            .count();
        let mut w = if with.is_empty() {
            "no loop had two events, so none fired more than once per step".to_string()
        } else {
            format!(
                "the shortest interval of every loop with two or more events ({} of {}) is at \
                 least h = {} s, so no loop fired more than once per step; it equals h in {} of \
                 them",
                with.len(),
                loops.len(),
                num(h),
                at_h
            )
        };
        if !without.is_empty() && !with.is_empty() {
            w.push_str(&format!(
                "; {} had fewer than two events (no interval)",
                without.join(", ")
            ));
        }
        (Verdict::Reproduced, w)
    };
    let table_min = paper::TABLE2
        .iter()
        .flat_map(|r| [r.heading[0], r.velocity[0]])
        .fold(f64::INFINITY, f64::min);
    let every = paper::TABLE2
        .iter()
        .all(|r| r.heading[0] == table_min && r.velocity[0] == table_min);
    Claim {
        key: "zeno",
        section: "§16.4 (3)",
        statement: format!(
            "No Zeno behaviour: events are at least one step apart (shortest inter-event time \
             {table_min:.3} s {} of Table 2).",
            if every {
                "in every loop"
            } else {
                "over the loops"
            }
        ),
        measured,
        verdict,
        why,
        rule: rule(),
    }
}
