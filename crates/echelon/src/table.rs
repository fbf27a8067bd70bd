//! The short text report printed after a run: our metrics beside the paper's (§16).

use echelon_scenario::paper;
use echelon_sim::metrics::Summary;
use std::fmt::Write;

fn opt(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) => format!("{x:.digits$}"),
        None => "never".into(),
    }
}

/// Formats the key metrics of `summary`, with the paper's values where it reports them.
pub fn report(summary: &Summary) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "scenario {} · controller {}: {} · {} after {} of {} steps (h = {} s)",
        summary.scenario,
        summary.controller,
        summary.controller_description,
        summary.status,
        summary.steps_completed,
        summary.steps,
        summary.h
    );
    let _ = writeln!(
        s,
        "{:<5} {:>17} {:>17} {:>15} {:>11} {:>11} {:>11} {:>11} {:>13} {:>9}",
        "UAV",
        "heading avg [s]",
        "velocity avg [s]",
        "ratio [%]",
        "settle x",
        "settle y",
        "settle u",
        "settle ψ",
        "max|e|/b x,y",
        "outside"
    );
    for a in &summary.agents {
        let row = paper::TABLE2.get(a.id.wrapping_sub(1));
        let ratio = paper::TRIGGER_RATIO.get(a.id.wrapping_sub(1));
        let paired = |ours: Option<f64>, theirs: Option<f64>| match theirs {
            Some(p) => format!("{} ({p:.3})", opt(ours, 3)),
            None => opt(ours, 3),
        };
        let _ = writeln!(
            s,
            "{:<5} {:>17} {:>17} {:>15} {:>11} {:>11} {:>11} {:>11} {:>13} {:>8.2}s",
            a.id,
            paired(a.events.heading.mean, row.map(|r| r.heading[2])),
            paired(a.events.velocity.mean, row.map(|r| r.velocity[2])),
            match ratio {
                Some(p) => format!("{:.1} ({:.1})", 100.0 * a.trigger_ratio_mean, 100.0 * p),
                None => format!("{:.1}", 100.0 * a.trigger_ratio_mean),
            },
            format!("{} ({})", opt(a.settle.x, 1), paper::SETTLE_X),
            format!("{} ({})", opt(a.settle.y, 1), paper::SETTLE_Y),
            format!("{} ({})", opt(a.settle.speed, 1), paper::SETTLE_SPEED),
            format!("{} ({})", opt(a.settle.heading, 1), paper::SETTLE_HEADING),
            format!("{:.2},{:.2}", a.bound.max_ratio_x, a.bound.max_ratio_y),
            a.bound.violation_time,
        );
    }
    let _ = writeln!(
        s,
        "(paper's values in parentheses; settle times in s; see docs/metrics.md for definitions)"
    );
    s
}
