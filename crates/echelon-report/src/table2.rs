//! Table 2 (inter-event times) and the trigger ratios, ours beside the paper's (§16.1–16.2).
//!
//! The CSV carries every number with full precision (the shortest text that reads back to the
//! same f64, as in summary.json); the Markdown rounds to milliseconds and tenths of a percent.

use echelon_scenario::paper;
use echelon_sim::metrics::{AgentSummary, ChannelEvents, Summary};
use std::fmt::Write as _;

/// One run to tabulate: its configuration name and its summary.
#[derive(Debug, Clone, Copy)]
pub struct Run<'a> {
    /// Configuration name (e.g. `paper`, `robust`).
    pub name: &'a str,
    /// What the configuration is, for people.
    pub description: &'a str,
    /// The run's summary (the same values as its summary.json).
    pub summary: &'a Summary,
}

/// The two loops, as Table 2 names them.
pub const LOOPS: [&str; 2] = ["heading", "velocity"];

/// The events of `loop_name` ("heading" or "velocity") of an agent.
pub fn loop_events<'a>(a: &'a AgentSummary, loop_name: &str) -> &'a ChannelEvents {
    if loop_name == "heading" {
        &a.events.heading
    } else {
        &a.events.velocity
    }
}

/// The paper's (min, max, avg) of follower `id`'s loop, if it reports one.
pub fn paper_row(id: usize, loop_name: &str) -> Option<[f64; 3]> {
    paper::TABLE2.get(id.wrapping_sub(1)).map(|r| {
        if loop_name == "heading" {
            r.heading
        } else {
            r.velocity
        }
    })
}

/// Event counts the paper's averages imply, N ≈ T_end / avg (§16.2): per UAV \[heading, velocity\].
pub fn paper_implied_counts(horizon: f64) -> Vec<[f64; 2]> {
    paper::TABLE2
        .iter()
        .map(|r| {
            [
                (horizon / r.heading[2]).round(),
                (horizon / r.velocity[2]).round(),
            ]
        })
        .collect()
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

fn ms(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.3}")).unwrap_or_else(|| "–".into())
}

/// Markdown rendering of an inter-event time \[s\] (3 decimals, `–` when undefined).
pub fn fmt_seconds(v: Option<f64>) -> String {
    ms(v)
}

/// Markdown rendering of a ratio as a percentage with one decimal.
pub fn fmt_percent(r: f64) -> String {
    format!("{:.1} %", 100.0 * r)
}

/// CSV header of [`csv`].
pub const CSV_HEADER: &str = "configuration,uav,loop,events,event_ratio,min_s,mean_s,max_s,paper_min_s,paper_mean_s,paper_max_s,trigger_ratio_mean,paper_trigger_ratio";

/// table2.csv: one row per configuration, follower and loop.
pub fn csv(runs: &[Run<'_>]) -> String {
    let mut s = String::from(CSV_HEADER);
    s.push('\n');
    for run in runs {
        for a in &run.summary.agents {
            for l in LOOPS {
                let e = loop_events(a, l);
                let p = paper_row(a.id, l);
                let _ = writeln!(
                    s,
                    "{},{},{},{},{},{},{},{},{},{},{},{},{}",
                    run.name,
                    a.id,
                    l,
                    e.count,
                    e.ratio,
                    opt(e.min),
                    opt(e.mean),
                    opt(e.max),
                    opt(p.map(|p| p[0])),
                    opt(p.map(|p| p[2])),
                    opt(p.map(|p| p[1])),
                    a.trigger_ratio_mean,
                    opt(paper::TRIGGER_RATIO.get(a.id.wrapping_sub(1)).copied()),
                );
            }
        }
    }
    s
}

/// Rows of the paper-layout Table 2 for one run: per follower a row of ours and a row of the
/// paper's. Columns: UAV, source, heading min/max/avg, velocity min/max/avg, events, ratio.
pub fn paper_layout_rows(summary: &Summary) -> (Vec<String>, Vec<Vec<String>>) {
    let header = [
        "UAV",
        "source",
        "heading min [s]",
        "heading max [s]",
        "heading avg [s]",
        "velocity min [s]",
        "velocity max [s]",
        "velocity avg [s]",
        "events heading / velocity",
        "trigger ratio (mean of loops)",
    ]
    .map(String::from)
    .to_vec();
    let implied = paper_implied_counts(summary.horizon);
    let mut rows = Vec::new();
    for a in &summary.agents {
        let (h, v) = (&a.events.heading, &a.events.velocity);
        rows.push(vec![
            a.id.to_string(),
            "ours".into(),
            ms(h.min),
            ms(h.max),
            ms(h.mean),
            ms(v.min),
            ms(v.max),
            ms(v.mean),
            format!("{} / {}", h.count, v.count),
            fmt_percent(a.trigger_ratio_mean),
        ]);
        if let (Some(p), Some(r)) = (
            paper::TABLE2.get(a.id.wrapping_sub(1)),
            paper::TRIGGER_RATIO.get(a.id.wrapping_sub(1)),
        ) {
            let n = implied[a.id - 1];
            rows.push(vec![
                a.id.to_string(),
                "paper".into(),
                ms(Some(p.heading[0])),
                ms(Some(p.heading[1])),
                ms(Some(p.heading[2])),
                ms(Some(p.velocity[0])),
                ms(Some(p.velocity[1])),
                ms(Some(p.velocity[2])),
                format!("≈{:.0} / {:.0} (implied)", n[0], n[1]),
                fmt_percent(*r),
            ]);
        }
    }
    (header, rows)
}

/// Rows of the per-configuration comparison: configuration, then per follower the heading and
/// velocity averages and the trigger ratio.
pub fn configuration_rows(runs: &[Run<'_>]) -> (Vec<String>, Vec<Vec<String>>) {
    let n = runs
        .iter()
        .map(|r| r.summary.agents.len())
        .max()
        .unwrap_or(0);
    let mut header = vec!["configuration".to_string()];
    for k in 1..=n {
        header.push(format!("UAV{k} heading / velocity avg [s]"));
        header.push(format!("UAV{k} ratio"));
    }
    let mut rows = Vec::new();
    let mut paper = vec!["**paper (Table 2)**".to_string()];
    for k in 0..n {
        match (paper::TABLE2.get(k), paper::TRIGGER_RATIO.get(k)) {
            (Some(p), Some(r)) => {
                paper.push(format!("{:.3} / {:.3}", p.heading[2], p.velocity[2]));
                paper.push(fmt_percent(*r));
            }
            _ => {
                paper.push("–".into());
                paper.push("–".into());
            }
        }
    }
    rows.push(paper);
    for run in runs {
        let mut row = vec![format!("`{}`", run.name)];
        for k in 0..n {
            match run.summary.agents.get(k) {
                Some(a) => {
                    row.push(format!(
                        "{} / {}",
                        ms(a.events.heading.mean),
                        ms(a.events.velocity.mean)
                    ));
                    row.push(fmt_percent(a.trigger_ratio_mean));
                }
                None => {
                    row.push("–".into());
                    row.push("–".into());
                }
            }
        }
        rows.push(row);
    }
    (header, rows)
}

/// A Markdown table.
pub fn md_table(header: &[String], rows: &[Vec<String>]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "| {} |", header.join(" | "));
    let _ = writeln!(s, "|{}", "---|".repeat(header.len()));
    for r in rows {
        let _ = writeln!(s, "| {} |", r.join(" | "));
    }
    s
}

/// table2.md: the primary run in the paper's layout, then every configuration's averages and
/// ratios beside the paper's.
pub fn markdown(primary: &Run<'_>, runs: &[Run<'_>]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Table 2 — inter-event times, ours beside the paper's\n"
    );
    let _ = writeln!(
        s,
        "Configuration `{}`: {}. Inter-event times in seconds over the {} steps of h = {} s; \
         ratio = (heading events + velocity events) / (2 N), the paper's reading (§16.2). \
         The paper's event counts are implied by its averages (N ≈ T_end / avg).\n",
        primary.name, primary.description, primary.summary.steps, primary.summary.h
    );
    let (h, rows) = paper_layout_rows(primary.summary);
    s.push_str(&md_table(&h, &rows));
    let _ = writeln!(
        s,
        "\n## Every configuration\n\nMean inter-event times (heading / velocity) and trigger \
         ratios; the paper reports 8.2 / 8.6 / 9.2 %.\n"
    );
    let (h, rows) = configuration_rows(runs);
    s.push_str(&md_table(&h, &rows));
    s.push('\n');
    for run in runs {
        let _ = writeln!(s, "- `{}`: {}", run.name, run.description);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_scenario::scenario::Scenario;
    use echelon_sim::engine::Simulation;
    use echelon_sim::metrics::MetricsObserver;

    fn summary(horizon: f64) -> Summary {
        let mut s = Scenario::paper();
        s.time.horizon = horizon;
        let mut sim = Simulation::new(&s.clone().validated().unwrap()).unwrap();
        let mut m = MetricsObserver::new(&s);
        let status = sim.run(&mut [&mut m]);
        m.summary(&s, &status, &sim.trigger_stats())
    }

    /// table2.csv of a 6 s paper run: one row per follower and loop (heading, then velocity,
    /// followers in order), every one of our columns the summary's value read back exactly,
    /// and the paper's columns the values of `echelon_scenario::paper` (Table 2 as min, mean, max
    /// and the §16.2 trigger ratio), looked up here independently of `paper_row`.
    #[test]
    fn csv_reads_back_to_the_summary_values() {
        let sum = summary(6.0);
        let run = Run {
            name: "x",
            description: "test",
            summary: &sum,
        };
        let text = csv(&[run]);
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some(CSV_HEADER));
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        assert_eq!(rows.len(), 2 * sum.agents.len());
        assert_eq!(sum.agents.len(), paper::TABLE2.len());
        let number = |cell: &str| -> Option<f64> {
            (!cell.is_empty()).then(|| cell.parse().expect("a number or nothing"))
        };
        for (row, (a, l)) in rows.iter().zip(
            sum.agents
                .iter()
                .flat_map(|a| [(a, "heading"), (a, "velocity")]),
        ) {
            assert_eq!(row.len(), CSV_HEADER.split(',').count());
            assert_eq!(row[0], "x");
            assert_eq!(row[1], a.id.to_string());
            assert_eq!(row[2], l);
            let e = if l == "heading" {
                &a.events.heading
            } else {
                &a.events.velocity
            };
            assert_eq!(row[3].parse::<u64>().unwrap(), e.count);
            assert_eq!(number(row[4]), Some(e.ratio));
            assert_eq!(number(row[5]), e.min);
            assert_eq!(number(row[6]), e.mean);
            assert_eq!(number(row[7]), e.max);
            assert_eq!(number(row[11]), Some(a.trigger_ratio_mean));
            // The paper's Table 2 cells: [min, max, avg] of this follower's loop.
            let t = &paper::TABLE2[a.id - 1];
            let [min, max, avg] = if l == "heading" {
                t.heading
            } else {
                t.velocity
            };
            assert_eq!(
                (number(row[8]), number(row[9]), number(row[10])),
                (Some(min), Some(avg), Some(max)),
                "UAV{} {l}",
                a.id
            );
            assert_eq!(number(row[12]), Some(paper::TRIGGER_RATIO[a.id - 1]));
        }
        // The run has events and inter-event statistics to compare, not only empty cells.
        assert!(rows.iter().all(|r| !r[5].is_empty() && !r[7].is_empty()));
    }

    #[test]
    fn implied_counts_agree_with_the_reported_ratios() {
        // §16.2: 100 s / avg gives 806/847, 833/885, 826/1031 and mean ratios ≈ 8.2/8.6/9.2 %.
        let n = paper_implied_counts(100.0);
        assert_eq!(n[0], [806.0, 847.0]);
        assert_eq!(n[2], [826.0, 1031.0]);
        for (k, c) in n.iter().enumerate() {
            let ratio = (c[0] + c[1]) / 20_000.0;
            assert!(
                (ratio - paper::TRIGGER_RATIO[k]).abs() < 0.0015,
                "UAV{}",
                k + 1
            );
        }
    }

    #[test]
    fn markdown_shows_ours_beside_the_paper() {
        let sum = summary(6.0);
        let run = Run {
            name: "x",
            description: "test",
            summary: &sum,
        };
        let md = markdown(&run, &[run]);
        for a in &sum.agents {
            assert!(md.contains(&ms(a.events.heading.mean)));
            assert!(md.contains(&fmt_percent(a.trigger_ratio_mean)));
        }
        for r in paper::TRIGGER_RATIO {
            assert!(md.contains(&fmt_percent(r)));
        }
        assert!(md.contains("0.124") && md.contains("3.780"));
    }
}
