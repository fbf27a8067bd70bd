//! §16.1: the average inter-event times of Table 2, 0.120–0.124 s heading and 0.097–0.118 s
//! velocity.

use super::text::{
    deviation, deviation1, paper_uavs, percent, table2_row, uav_list, within, NO_FOLLOWERS,
};
use super::{Claim, ClaimInputs, Verdict};
use echelon_scenario::paper;
use echelon_scenario::paper::Table2Row;
use echelon_sim::metrics::AgentSummary;

/// A cell passes within this relative tolerance of the paper's (±20 %).
const CELL_TOLERANCE: f64 = 0.2;

/// The fallback to partly needs each loop's fleet average within this relative tolerance of
/// the paper's (±10 %).
const FLEET_TOLERANCE: f64 = 0.1;

/// One loop of Table 2.
struct Loop {
    name: &'static str,
    ours: fn(&AgentSummary) -> Option<f64>,
    paper: fn(&Table2Row) -> f64,
}

const LOOPS: [Loop; 2] = [
    Loop {
        name: "heading",
        ours: |a| a.events.heading.mean,
        paper: |r| r.heading[2],
    },
    Loop {
        name: "velocity",
        ours: |a| a.events.velocity.mean,
        paper: |r| r.velocity[2],
    },
];

fn rule() -> String {
    format!(
        "Each follower's mean inter-event time in each loop (summary.json `events.*.mean`) is \
         compared with the paper's Table 2 average for the same UAV: reproduced when every cell \
         is within ±{}; otherwise partly when the fleet average of each loop (over the followers \
         with a mean, against the paper's over the same UAVs) is within ±{}; otherwise not \
         reproduced. A follower with fewer than two events in a loop has no mean and fails that \
         cell. Table 2 covers {}: other followers are not assessed, and the claim is not assessed \
         when no follower has a row.",
        percent(CELL_TOLERANCE),
        percent(FLEET_TOLERANCE),
        paper_uavs(paper::TABLE2.len())
    )
}

/// The range of a column of Table 2 \[s\].
fn paper_range(l: &Loop) -> (f64, f64) {
    paper::TABLE2
        .iter()
        .map(l.paper)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

/// Largest over smallest of positive values.
fn spread(values: &[f64]) -> Option<f64> {
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    (values.len() >= 2 && lo > 0.0).then(|| hi / lo)
}

/// A loop's fleet averages (ours, the paper's over the same UAVs) and the followers without a
/// mean.
struct Fleet {
    ours: Option<f64>,
    paper: Option<f64>,
    missing: Vec<usize>,
    /// (ours, paper) of every follower with a mean.
    pairs: Vec<(f64, f64)>,
}

fn fleet(rows: &[(&AgentSummary, &Table2Row)], l: &Loop) -> Fleet {
    let mut pairs = Vec::new();
    let mut missing = Vec::new();
    for (a, r) in rows {
        match (l.ours)(a) {
            Some(v) => pairs.push((v, (l.paper)(r))),
            None => missing.push(a.id),
        }
    }
    let n = pairs.len() as f64;
    let mean = |f: fn(&(f64, f64)) -> f64| {
        (!pairs.is_empty()).then(|| pairs.iter().map(f).sum::<f64>() / n)
    };
    Fleet {
        ours: mean(|p| p.0),
        paper: mean(|p| p.1),
        missing,
        pairs,
    }
}

/// The claim.
pub(super) fn evaluate(inputs: &ClaimInputs<'_>) -> Claim {
    let agents = &inputs.summary.agents;
    let rows: Vec<(&AgentSummary, &Table2Row)> = agents
        .iter()
        .filter_map(|a| table2_row(a.id).map(|r| (a, r)))
        .collect();
    let unassessed: Vec<usize> = agents
        .iter()
        .filter(|a| table2_row(a.id).is_none())
        .map(|a| a.id)
        .collect();
    let mut cells = Vec::new();
    let mut outside = Vec::new();
    for (a, r) in &rows {
        for l in &LOOPS {
            let theirs = (l.paper)(r);
            let pass = (l.ours)(a).is_some_and(|o| within(o, theirs, CELL_TOLERANCE));
            cells.push(pass);
            if !pass {
                outside.push(match (l.ours)(a) {
                    Some(o) => format!(
                        "UAV{} {} {o:.3} s ({} of {theirs:.3} s)",
                        a.id,
                        l.name,
                        deviation(o, theirs)
                    ),
                    None => format!("UAV{} {} no mean (fewer than two events)", a.id, l.name),
                });
            }
        }
    }
    let fleets: Vec<Fleet> = LOOPS.iter().map(|l| fleet(&rows, l)).collect();
    let fleet_ok = fleets.iter().all(|f| match (f.ours, f.paper) {
        (Some(o), Some(p)) => within(o, p, FLEET_TOLERANCE),
        _ => false,
    });
    let verdict = if rows.is_empty() {
        Verdict::NotAssessed
    } else if cells.iter().all(|&p| p) {
        Verdict::Reproduced
    } else if fleet_ok {
        Verdict::Partly
    } else {
        Verdict::NotReproduced
    };
    let fmt =
        |v: Option<f64>, d: usize| v.map(|v| format!("{v:.d$}")).unwrap_or_else(|| "–".into());
    let mut measured: Vec<String> = rows
        .iter()
        .map(|(a, r)| {
            format!(
                "UAV{}: {} / {} s (paper {:.3} / {:.3})",
                a.id,
                fmt(a.events.heading.mean, 3),
                fmt(a.events.velocity.mean, 3),
                r.heading[2],
                r.velocity[2]
            )
        })
        .collect();
    if !rows.is_empty() {
        measured.push(format!(
            "fleet averages {} / {} s (paper {} / {})",
            fmt(fleets[0].ours, 4),
            fmt(fleets[1].ours, 4),
            fmt(fleets[0].paper, 4),
            fmt(fleets[1].paper, 4)
        ));
    }
    let why = if agents.is_empty() {
        NO_FOLLOWERS.to_string()
    } else if rows.is_empty() {
        format!(
            "Table 2 covers {}, and the run has {}",
            paper_uavs(paper::TABLE2.len()),
            uav_list(&unassessed)
        )
    } else {
        let mut parts = vec![if outside.is_empty() {
            format!(
                "every cell within ±{} of the paper's",
                percent(CELL_TOLERANCE)
            )
        } else {
            format!(
                "cells outside ±{} of the paper's: {}",
                percent(CELL_TOLERANCE),
                outside.join(", ")
            )
        }];
        let fleet_text: Vec<String> = LOOPS
            .iter()
            .zip(&fleets)
            .map(|(l, f)| match (f.ours, f.paper) {
                (Some(o), Some(p)) => format!("{} {}", l.name, deviation1(o, p)),
                _ => format!("{} none (no follower has a mean)", l.name),
            })
            .collect();
        parts.push(format!(
            "fleet averages against the paper's: {} (±{} for partly)",
            fleet_text.join(", "),
            percent(FLEET_TOLERANCE)
        ));
        for (l, f) in LOOPS.iter().zip(&fleets) {
            if !f.missing.is_empty() && f.ours.is_some() {
                let with: Vec<usize> = rows
                    .iter()
                    .map(|(a, _)| a.id)
                    .filter(|id| !f.missing.contains(id))
                    .collect();
                parts.push(format!(
                    "the {} fleet averages are over {} only: {} {} no {} mean",
                    l.name,
                    uav_list(&with),
                    uav_list(&f.missing),
                    if f.missing.len() == 1 { "has" } else { "have" },
                    l.name
                ));
            }
        }
        let spreads: Vec<String> = LOOPS
            .iter()
            .zip(&fleets)
            .filter_map(|(l, f)| {
                let ours: Vec<f64> = f.pairs.iter().map(|p| p.0).collect();
                let theirs: Vec<f64> = f.pairs.iter().map(|p| p.1).collect();
                Some(format!(
                    "{} {:.2}× (paper {:.2}×)",
                    l.name,
                    spread(&ours)?,
                    spread(&theirs)?
                ))
            })
            .collect();
        if !spreads.is_empty() {
            parts.push(format!(
                "largest over smallest per-UAV average: {}",
                spreads.join(", ")
            ));
        }
        if !unassessed.is_empty() {
            parts.push(format!(
                "{} not assessed (Table 2 covers {})",
                uav_list(&unassessed),
                paper_uavs(paper::TABLE2.len())
            ));
        }
        parts.push(inputs.context.triggers.describe().to_string());
        parts.join("; ")
    };
    let ranges: Vec<String> = LOOPS
        .iter()
        .map(|l| {
            let (lo, hi) = paper_range(l);
            format!("{lo:.3}–{hi:.3} s {}", l.name)
        })
        .collect();
    Claim {
        key: "table2_avg",
        section: "§16.1",
        statement: format!(
            "Average inter-event times (Table 2): {}.",
            ranges.join(", ")
        ),
        measured: measured.join("; "),
        verdict,
        why,
        rule: rule(),
    }
}
