//! The text printed after a run: one row per follower with the paper's values beside ours
//! (§16), or fleet figures for a swarm.

use echelon_scenario::paper;

/// `print!` to stdout that does not panic when stdout is closed early (`echelon run | head`):
/// what no longer fits is dropped, and the command's files and exit status are unaffected.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout().lock(), $($arg)*);
    }};
}
pub(crate) use out;

/// `println!` as [`out!`] is `print!`.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}
use echelon_sim::metrics::Summary;
pub(crate) use outln;
use std::fmt::Write;

fn opt(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) => format!("{x:.digits$}"),
        None => "never".into(),
    }
}

/// Formats the key metrics of `summary`; with `beside_paper` (a run in the paper's setting,
/// `Scenario::in_papers_setting`) the paper's values in parentheses where it reports them.
pub fn report(summary: &Summary, beside_paper: bool) -> String {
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
    let settle = |ours: Option<f64>, theirs: f64| {
        if beside_paper {
            format!("{} ({theirs})", opt(ours, 1))
        } else {
            opt(ours, 1)
        }
    };
    for a in &summary.agents {
        let index = a.id.wrapping_sub(1);
        let row = paper::TABLE2.get(index).filter(|_| beside_paper);
        let ratio = paper::TRIGGER_RATIO.get(index).filter(|_| beside_paper);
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
            settle(a.settle.x, paper::SETTLE_X),
            settle(a.settle.y, paper::SETTLE_Y),
            settle(a.settle.speed, paper::SETTLE_SPEED),
            settle(a.settle.heading, paper::SETTLE_HEADING),
            format!("{:.2},{:.2}", a.bound.max_ratio_x, a.bound.max_ratio_y),
            a.bound.violation_time,
        );
    }
    if let Some(line) = network_line(summary) {
        let _ = writeln!(s, "{line}");
    }
    let _ = writeln!(
        s,
        "({}settle times in s; see docs/metrics.md for definitions)",
        if beside_paper {
            "paper's values in parentheses; "
        } else {
            "not the paper's setting (Table 1 on the point mass, its reference, 100 s, the \
             proposed law), so its values are not shown; "
        }
    );
    s
}

/// The network's totals over the followers' edges and actuator channels, when the run had a
/// `[network]`: one line.
pub fn network_line(summary: &Summary) -> Option<String> {
    let nets: Vec<_> = summary.agents.iter().filter_map(|a| a.network).collect();
    if nets.is_empty() {
        return None;
    }
    let sum = |f: fn(&echelon_sim::metrics::NetworkSummary) -> u64| nets.iter().map(f).sum::<u64>();
    let n = nets.len() as f64;
    let age_mean = nets.iter().map(|x| x.age_mean).sum::<f64>() / n;
    let age_max = nets.iter().map(|x| x.age_max).fold(0.0, f64::max);
    let saved = nets.iter().map(|x| x.saved).sum::<f64>() / n;
    let updates = sum(|x| x.actuator_updates_torque + x.actuator_updates_thrust);
    Some(format!(
        "network: {} messages on {} edges ({} delivered, {} lost, {} stale; {:.1} kB; {:.1} % of \
         every-step broadcasts saved), age of information mean {:.0} ms, max {:.0} ms; \
         actuators {updates} updates ({:.1} kB, {} lost)",
        sum(|x| x.sent),
        nets.len(),
        sum(|x| x.delivered),
        sum(|x| x.lost),
        sum(|x| x.stale),
        sum(|x| x.bytes) as f64 / 1000.0,
        100.0 * saved,
        1000.0 * age_mean,
        1000.0 * age_max,
        sum(|x| x.actuator_bytes) as f64 / 1000.0,
        sum(|x| x.actuator_lost),
    ))
}

/// Above this many followers the report shows fleet figures instead of one row per follower.
pub const FLEET_REPORT_ABOVE: usize = 12;

/// Fleet figures of a swarm run: bounds, errors, events, settle times, in a few lines.
pub fn fleet_report(summary: &Summary) -> String {
    let a = &summary.agents;
    let n = a.len().max(1) as f64;
    let held = a.iter().filter(|x| x.bound.violation_steps == 0).count();
    let worst = a
        .iter()
        .map(|x| x.bound.max_ratio_x.max(x.bound.max_ratio_y))
        .fold(0.0, f64::max);
    let tail = a
        .iter()
        .map(|x| x.tail.max_abs_e_x.max(x.tail.max_abs_e_y))
        .fold(0.0, f64::max);
    let settled = |f: fn(&echelon_sim::metrics::AgentSummary) -> Option<f64>| {
        let times: Vec<f64> = a.iter().filter_map(f).collect();
        let latest = times.iter().copied().fold(0.0, f64::max);
        (times.len(), latest)
    };
    let (sx, tx) = settled(|x| x.settle.x);
    let (sy, ty) = settled(|x| x.settle.y);
    let events: u64 = a
        .iter()
        .map(|x| x.events.heading.count + x.events.velocity.count)
        .sum();
    let iae: f64 = a
        .iter()
        .map(|x| x.tracking.iae_x + x.tracking.iae_y)
        .sum::<f64>();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "scenario {} · controller {} · {} after {} of {} steps (h = {} s) · {} followers",
        summary.scenario,
        summary.controller,
        summary.status,
        summary.steps_completed,
        summary.steps,
        summary.h,
        a.len()
    );
    let _ = writeln!(
        s,
        "bounds held by {held}/{} followers; worst max|e|/b = {worst:.3}; final-window max|e| = {tail:.3} m",
        a.len()
    );
    let _ = writeln!(
        s,
        "settled: x {sx}/{} (latest {tx:.1} s), y {sy}/{} (latest {ty:.1} s); mean IAE x+y {:.2} m·s",
        a.len(),
        a.len(),
        iae / n
    );
    let _ = writeln!(
        s,
        "events {events} ({:.1} per follower); fleet trigger ratio {:.1} % (per-follower figures in summary.json)",
        events as f64 / n,
        100.0 * summary.fleet_trigger_ratio_mean
    );
    if let Some(line) = network_line(summary) {
        let _ = writeln!(s, "{line}");
    }
    s
}
