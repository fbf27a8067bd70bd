//! §16.2: UAV1–3 use 8.2 %, 8.6 % and 9.2 % of the time-triggered updates.

use super::text::{
    and_list, deviation, paper_ratio, paper_uavs, percent, share, uav_list, within, NO_FOLLOWERS,
};
use super::{Claim, ClaimInputs, Verdict};
use echelon_scenario::paper;

/// A follower passes within this relative tolerance of the paper's ratio (±20 %).
const TOLERANCE: f64 = 0.2;

fn rule() -> String {
    format!(
        "Each follower's trigger_ratio_mean = (heading + velocity events) / (2 N) is compared \
         with the paper's ratio for the same UAV (§16.2): reproduced when every follower is \
         within ±{}, partly when some are, not reproduced when none is. The paper gives ratios \
         for {}: other followers are not assessed, and the claim is not assessed when no \
         follower has one.",
        percent(TOLERANCE),
        paper_uavs(paper::TRIGGER_RATIO.len())
    )
}

fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

/// Smallest, largest and their ratio.
fn range(v: &[f64]) -> Option<(f64, f64, f64)> {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (v.len() >= 2 && lo > 0.0).then(|| (lo, hi, hi / lo))
}

/// The claim.
pub(super) fn evaluate(inputs: &ClaimInputs<'_>) -> Claim {
    let agents = &inputs.summary.agents;
    let rows: Vec<(usize, f64, f64)> = agents
        .iter()
        .filter_map(|a| paper_ratio(a.id).map(|p| (a.id, a.trigger_ratio_mean, p)))
        .collect();
    let unassessed: Vec<usize> = agents
        .iter()
        .filter(|a| paper_ratio(a.id).is_none())
        .map(|a| a.id)
        .collect();
    let pass: Vec<bool> = rows
        .iter()
        .map(|&(_, o, p)| within(o, p, TOLERANCE))
        .collect();
    let verdict = share(&pass);
    let why = if agents.is_empty() {
        NO_FOLLOWERS.to_string()
    } else if verdict == Verdict::NotAssessed {
        format!(
            "the paper gives ratios for {}, and the run has {}",
            paper_uavs(paper::TRIGGER_RATIO.len()),
            uav_list(&unassessed)
        )
    } else {
        let outside: Vec<String> = rows
            .iter()
            .zip(&pass)
            .filter(|(_, p)| !**p)
            .map(|(&(id, o, p), _)| {
                format!("UAV{id} {} ({} of {})", pct(o), deviation(o, p), pct(p))
            })
            .collect();
        let mut parts = vec![if outside.is_empty() {
            format!(
                "ratio = (heading + velocity events) / (2 N); every follower within ±{} of the \
                 paper's",
                percent(TOLERANCE)
            )
        } else {
            format!(
                "ratio = (heading + velocity events) / (2 N); outside ±{} of the paper's: {}",
                percent(TOLERANCE),
                outside.join(", ")
            )
        }];
        let ours: Vec<f64> = rows.iter().map(|r| r.1).collect();
        let theirs: Vec<f64> = rows.iter().map(|r| r.2).collect();
        if let (Some(o), Some(p)) = (range(&ours), range(&theirs)) {
            parts.push(format!(
                "ours range over {}–{} (largest over smallest {:.2}×), the paper's over {}–{} \
                 ({:.2}×)",
                pct(o.0),
                pct(o.1),
                o.2,
                pct(p.0),
                pct(p.1),
                p.2
            ));
        }
        if !unassessed.is_empty() {
            parts.push(format!(
                "{} not assessed (the paper gives ratios for {})",
                uav_list(&unassessed),
                paper_uavs(paper::TRIGGER_RATIO.len())
            ));
        }
        parts.push(inputs.context.triggers.describe().to_string());
        parts.join("; ")
    };
    let claimed: Vec<String> = paper::TRIGGER_RATIO.iter().map(|&r| pct(r)).collect();
    Claim {
        key: "trigger_ratio",
        section: "§16.2",
        statement: format!(
            "{} use {} of the time-triggered updates.",
            paper_uavs(paper::TRIGGER_RATIO.len()),
            and_list(&claimed)
        ),
        measured: agents
            .iter()
            .map(|a| format!("UAV{} {}", a.id, pct(a.trigger_ratio_mean)))
            .collect::<Vec<_>>()
            .join(", "),
        verdict,
        why,
        rule: rule(),
    }
}
