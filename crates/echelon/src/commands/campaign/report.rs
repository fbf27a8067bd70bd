//! `echelon campaign report DIR`: the statistics of a campaign's store per design point
//! (`points.csv`, `points.json`), figures (trade-off with confidence intervals and the Pareto
//! front, success rates with Wilson intervals, distributions), and `report.md` /
//! self-contained `report.html`, into `DIR/report/`.

use super::{effects, heatmap};
use crate::common::console::outln;
use crate::common::exit::{CliError, CliResult, EXIT_OK};
use crate::common::output_dir::ForceArg;
use clap::Args;
use echelon_campaign::metrics::FLEET;
use echelon_campaign::stats::pareto_front;
use echelon_campaign::store::Store;
use echelon_campaign::summary::{self, PairedStats, PointStats};
use echelon_report::comparison::{controller_color, num};
use echelon_report::plot::{self, Figure, LegendAt, Panel, Rgb, Style};
use echelon_report::report::{to_html, to_markdown, Block};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `echelon campaign report`.
#[derive(Args, Debug)]
pub struct ReportArgs {
    /// The campaign's directory (holding campaign.sqlite).
    pub dir: PathBuf,
    /// Output directory; default DIR/report.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Writing into a directory that holds other files.
    #[command(flatten)]
    pub force: ForceArg,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// The error measures a trade-off figure plots against the trigger ratio, the first two kept:
/// the steady-state error first (what the triggers move), then the whole run's.
const TRADEOFF_Y: [&str; 4] = [
    "tail.max_abs_e_y",
    "tracking.iae_y",
    "bound.max_ratio_y",
    "tracking.iae_x",
];

/// Distributions shown per metric (the first kept metrics of a one-point campaign).
const DISTRIBUTIONS: usize = 4;

/// Bins of a distribution's histogram.
const BINS: usize = 20;

/// The `campaign report` subcommand.
pub fn run(args: &ReportArgs) -> CliResult {
    let store = super::open_store(&args.dir)?;
    let io = |e: echelon_campaign::store::StoreError| CliError::Io(e.to_string());
    let points = summary::points(&store).map_err(io)?;
    let spec: serde_json::Value =
        serde_json::from_str(&store.meta().map_err(io)?.spec).unwrap_or_default();
    let name = spec["campaign"]["name"]
        .as_str()
        .unwrap_or("campaign")
        .to_string();
    let kept: Vec<String> = spec["campaign"]["metrics"]["keys"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|k| k.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_else(|| {
            echelon_campaign::spec::DEFAULT_METRICS
                .iter()
                .map(|s| s.to_string())
                .collect()
        });
    let dir = args.out.clone().unwrap_or_else(|| args.dir.join("report"));
    let out = args.force.open(&dir, "campaign report", args.quiet)?;
    out.write("points.csv", points_csv(&points).as_bytes())?;
    let json = serde_json::to_string_pretty(&points)
        .map_err(|e| CliError::Io(format!("cannot serialise the statistics: {e}")))?;
    out.write("points.json", (json + "\n").as_bytes())?;
    let mut figures = Vec::new();
    let plot_x = spec["campaign"]["report"]["x"]
        .as_str()
        .unwrap_or("fleet_trigger_ratio_mean")
        .to_string();
    let plot_y: Vec<String> = spec["campaign"]["report"]["y"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|k| k.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    if let Some(f) = tradeoff(&points, &name, &plot_x, &plot_y) {
        figures.push(f);
    }
    let effects_request = effects::EffectsRequest {
        along: spec["campaign"]["report"]["along"]
            .as_str()
            .map(String::from),
        facet: spec["campaign"]["report"]["facet"]
            .as_str()
            .map(String::from),
        y: plot_y.clone(),
    };
    if let Some(f) = effects::effects(&points, &name, &effects_request) {
        figures.push(f);
    }
    if let Some(f) = heatmap::heatmap(&points, &name, &effects_request) {
        figures.push(f);
    }
    if points.len() > 1 {
        if let Some(f) = rates(&points, &name) {
            figures.push(f);
        }
    }
    if points.len() == 1 {
        if let Some(f) = distributions(&store, &kept, &name).map_err(io)? {
            figures.push(f);
        }
    }
    let mut blocks = blocks(&name, &points, &kept, &store.meta().map_err(io)?.code);
    // With common random numbers every point flew the same starts: compare them run by run.
    if spec["campaign"]["common_draws"].as_bool() == Some(true) && points.len() > 1 {
        let pairs = summary::paired(&store).map_err(io)?;
        out.write("paired.csv", paired_csv(&pairs).as_bytes())?;
        blocks.extend(paired_blocks(&points, &pairs, &kept));
    }
    for fig in &figures {
        let r = plot::render(fig).map_err(|e| CliError::Io(e.to_string()))?;
        out.write(&format!("{}.png", r.name), &r.png)?;
        out.write(&format!("{}.svg", r.name), r.svg.as_bytes())?;
        blocks.push(Block::Figure {
            file: format!("{}.png", r.name),
            caption: fig.note.clone().unwrap_or_else(|| fig.title.clone()),
            png: r.png,
        });
    }
    out.write("report.md", to_markdown(&blocks).as_bytes())?;
    out.write(
        "report.html",
        to_html(&blocks, &format!("Echelon — campaign {name}")).as_bytes(),
    )?;
    if !args.quiet {
        outln!(
            "campaign {name}: {} points, {} runs; report: {}",
            points.len(),
            points.iter().map(|p| p.runs).sum::<u64>(),
            dir.join("report.html").display()
        );
    }
    Ok(EXIT_OK)
}

/// One row per point, metric and agent: the statistics of points.json, flat.
fn points_csv(points: &[PointStats]) -> String {
    let mut keys: Vec<&String> = Vec::new();
    for p in points {
        for k in p.values.keys() {
            if !keys.contains(&k) {
                keys.push(k);
            }
        }
    }
    let mut s = String::from("point");
    for k in &keys {
        let _ = write!(s, ",value.{k}");
    }
    s.push_str(",metric,agent,n,missing,mean,std,ci95_low,ci95_high,median,q05,q95,min,max\n");
    for p in points {
        let values: String = keys
            .iter()
            .map(|k| match p.values.get(*k) {
                Some(serde_json::Value::String(v)) => format!(",{v}"),
                Some(v) => format!(",{v}"),
                None => ",".into(),
            })
            .collect();
        for m in &p.metrics {
            let _ = write!(
                s,
                "{}{values},{},{},{},{}",
                p.point, m.metric, m.agent, m.n, m.missing
            );
            match &m.stats {
                Some(d) => {
                    for x in [
                        d.mean,
                        d.std,
                        d.ci95_low,
                        d.ci95_high,
                        d.median,
                        d.q05,
                        d.q95,
                        d.min,
                        d.max,
                    ] {
                        let _ = write!(s, ",{x}");
                    }
                }
                None => s.push_str(",,,,,,,,,"),
            }
            s.push('\n');
        }
    }
    s
}

/// `value` with `low`–`high` for people.
/// `paired.csv`: one row per (point, metric, agent) against the first point.
fn paired_csv(pairs: &[PairedStats]) -> String {
    let mut s = String::from(
        "point,metric,agent,pairs,identical,mean_difference,std,ci95_low,ci95_high,min,max\n",
    );
    for p in pairs {
        let _ = write!(
            s,
            "{},{},{},{},{}",
            p.point, p.metric, p.agent, p.pairs, p.identical
        );
        match &p.difference {
            Some(d) => {
                for x in [d.mean, d.std, d.ci95_low, d.ci95_high, d.min, d.max] {
                    let _ = write!(s, ",{x}");
                }
            }
            None => s.push_str(",,,,,,"),
        }
        s.push('\n');
    }
    s
}

/// The report's section on paired differences (fleet values of the kept metrics), one table
/// per point after the first.
fn paired_blocks(points: &[PointStats], pairs: &[PairedStats], kept: &[String]) -> Vec<Block> {
    let Some(first) = points.first() else {
        return Vec::new();
    };
    let mut b = vec![
        Block::Heading(2, format!("Paired against point {}", first.point)),
        Block::Para(format!(
            "The campaign draws in common (`common_draws = true`): replicate r of every point \
             flew the same start, so each point is compared with point {} ({}) run by run. \
             A difference's interval excludes 0 where the points differ beyond chance. Every \
             follower's in `paired.csv`.",
            first.point,
            first.label()
        )),
    ];
    for p in &points[1..] {
        let rows: Vec<Vec<String>> = kept
            .iter()
            .filter_map(|metric| {
                let x = pairs
                    .iter()
                    .find(|x| x.point == p.point && x.agent == FLEET && &x.metric == metric)?;
                let d = x.difference?;
                let widest = d.min.abs().max(d.max.abs());
                Some(vec![
                    format!("`{metric}`"),
                    format!("{} of {}", x.identical, x.pairs),
                    format!(
                        "{} [{}, {}]",
                        small(d.mean),
                        small(d.ci95_low),
                        small(d.ci95_high)
                    ),
                    small(widest),
                ])
            })
            .collect();
        b.push(Block::Heading(
            3,
            format!("Point {}: {}", p.point, p.label()),
        ));
        b.push(Block::Table(
            [
                "fleet metric",
                "identical runs",
                "mean difference [95 %]",
                "largest |difference|",
            ]
            .map(String::from)
            .to_vec(),
            rows,
        ));
    }
    b
}

/// A number that may be tiny (a difference of rounding): [`num`], or three significant digits
/// in scientific notation below 10⁻³; 0 as `0`.
fn small(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.abs() < 1e-3 {
        format!("{x:.2e}")
    } else {
        num(x)
    }
}

fn with_interval(value: f64, low: f64, high: f64) -> String {
    format!("{} [{}, {}]", num(value), num(low), num(high))
}

/// The report's text: what was run, the points with their outcomes, and each point's fleet
/// statistics (every follower's too, for a one-point campaign).
fn blocks(name: &str, points: &[PointStats], kept: &[String], code: &str) -> Vec<Block> {
    let runs: u64 = points.iter().map(|p| p.runs).sum();
    let mut b = vec![
        Block::Heading(1, format!("Campaign `{name}`")),
        Block::Para(format!(
            "{} design points, {runs} runs stored, run by {code}. Intervals are 95 %: \
             Student-t for means, Wilson for rates. A fleet value aggregates the followers' \
             (maxima for ratios, peaks and settle times, sums for counts, efforts and \
             integrals, means otherwise; docs/campaigns.md). Full statistics per follower in \
             `points.csv` and `points.json`.",
            points.len()
        )),
        Block::Heading(2, "Points".into()),
    ];
    let rows = points
        .iter()
        .map(|p| {
            let rate = |r: Option<summary::Rate>| {
                r.map(|r| {
                    format!(
                        "{:.0} % [{:.0}, {:.0}]",
                        100.0 * r.rate,
                        100.0 * r.low,
                        100.0 * r.high
                    )
                })
                .unwrap_or_else(|| "–".into())
            };
            vec![
                p.point.to_string(),
                p.label(),
                p.runs.to_string(),
                p.diverged.to_string(),
                p.invalid.to_string(),
                rate(p.bounds_held),
            ]
        })
        .collect();
    b.push(Block::Table(
        [
            "point",
            "values",
            "runs",
            "diverged",
            "invalid",
            "bounds held",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    ));
    let agents: Vec<usize> = if points.len() == 1 {
        let mut a: Vec<usize> = points[0].metrics.iter().map(|m| m.agent).collect();
        a.sort_unstable();
        a.dedup();
        a
    } else {
        vec![FLEET]
    };
    for p in points {
        b.push(Block::Heading(
            2,
            format!("Point {}: {}", p.point, p.label()),
        ));
        let header: Vec<String> = ["metric"]
            .into_iter()
            .map(String::from)
            .chain(agents.iter().map(|&a| {
                if a == FLEET {
                    "fleet".to_string()
                } else {
                    format!("UAV{a}")
                }
            }))
            .collect();
        let rows = kept
            .iter()
            .chain(["fleet_trigger_ratio_mean".to_string()].iter())
            .filter_map(|metric| {
                let cells: Vec<String> = agents
                    .iter()
                    .map(|&a| match p.get(metric, a) {
                        Some(m) => match &m.stats {
                            Some(d) if m.missing == 0 => {
                                with_interval(d.mean, d.ci95_low, d.ci95_high)
                            }
                            Some(d) => format!(
                                "{} ({} missing)",
                                with_interval(d.mean, d.ci95_low, d.ci95_high),
                                m.missing
                            ),
                            None => format!("never ({} runs)", m.missing),
                        },
                        None => "–".into(),
                    })
                    .collect();
                (cells.iter().any(|c| c != "–")).then(|| {
                    std::iter::once(format!("`{metric}`"))
                        .chain(cells)
                        .collect()
                })
            })
            .collect();
        b.push(Block::Table(header, rows));
    }
    b
}

/// The padded range of `values` (a unit range around a single value).
fn range(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.06 * (hi - lo)
    } else {
        lo.abs().max(1.0) * 0.1
    };
    (lo - pad, hi + pad)
}

/// A short name of a point for a figure: its one numeric axis value, else its index.
fn short_label(p: &PointStats) -> String {
    let numeric: Vec<f64> = p.values.values().filter_map(|v| v.as_f64()).collect();
    match numeric.as_slice() {
        [x] if p.values.len() <= 2 => num(*x),
        _ => format!("#{}", p.point),
    }
}

/// The trade-off: the fleet's mean trigger ratio against error measures (one panel each),
/// each point with its 95 % interval of the error, coloured by controller when there is a
/// `controller` axis, and the Pareto front (fewest updates, least error) joined.
fn tradeoff(points: &[PointStats], name: &str, x: &str, y: &[String]) -> Option<Figure> {
    if points.len() < 2 {
        return None;
    }
    let metrics: Vec<&str> = if y.is_empty() {
        TRADEOFF_Y
            .into_iter()
            .filter(|m| points.iter().any(|p| p.get(m, FLEET).is_some()))
            .take(2)
            .collect()
    } else {
        y.iter().map(String::as_str).collect()
    };
    let panels: Vec<Panel> = metrics
        .iter()
        .filter_map(|m| tradeoff_panel(points, x, m))
        .collect();
    if panels.is_empty() {
        return None;
    }
    Some(Figure {
        name: "campaign_tradeoff".into(),
        title: if x == "fleet_trigger_ratio_mean" {
            format!("Campaign {name}: actuator updates against tracking error")
        } else {
            format!("Campaign {name}: fleet {x} against tracking error")
        },
        size: (1500, 750),
        grid: (1, panels.len()),
        panels,
        note: Some(
            "Dots: a design point's mean over its runs; bars: 95 % Student-t intervals of the \
             mean error; dashed: the points no other beats in both (fewer updates, less error)."
                .into(),
        ),
    })
}

/// One panel of [`tradeoff`]: the fleet's `y_metric` against its `x_metric` (the trigger
/// ratio in per cent).
fn tradeoff_panel(points: &[PointStats], x_metric: &str, y_metric: &str) -> Option<Panel> {
    let percent = x_metric == "fleet_trigger_ratio_mean";
    let scale = if percent { 100.0 } else { 1.0 };
    // (x, y, y_low, y_high, group, label) per point with both.
    let data: Vec<(f64, f64, f64, f64, String, String)> = points
        .iter()
        .filter_map(|p| {
            let x = p.get(x_metric, FLEET)?.stats?;
            let y = p.get(y_metric, FLEET)?.stats?;
            let group = p
                .values
                .get("controller")
                .and_then(|v| v.as_str())
                .unwrap_or("")
                .to_string();
            Some((
                scale * x.mean,
                y.mean,
                y.ci95_low,
                y.ci95_high,
                group,
                short_label(p),
            ))
        })
        .collect();
    if data.len() < 2 {
        return None;
    }
    let x_range = range(data.iter().map(|d| d.0));
    let y_range = range(data.iter().flat_map(|d| [d.2, d.3]));
    let mut panel = Panel::new(
        format!("fleet {y_metric}"),
        if percent {
            "fleet mean trigger ratio [% of time-triggered updates]".to_string()
        } else {
            format!("fleet {x_metric} (mean)")
        },
        format!("{y_metric} (mean, 95 % CI)"),
        x_range,
        y_range,
    );
    panel.legend = LegendAt::UpperRight;
    let mut groups: Vec<&str> = Vec::new();
    for d in &data {
        if !groups.contains(&d.4.as_str()) {
            groups.push(&d.4);
        }
    }
    for (k, g) in groups.iter().enumerate() {
        let of: Vec<_> = data.iter().filter(|d| d.4 == *g).collect();
        let color = controller_color(k);
        let label = if g.is_empty() {
            "design points".to_string()
        } else {
            g.to_string()
        };
        panel = panel
            .with(
                None,
                color,
                Style::ErrorBars(of.iter().map(|d| d.3).collect()),
                of.iter().map(|d| (d.0, d.2)).collect(),
            )
            .with(
                Some(&label),
                color,
                Style::Points(5),
                of.iter().map(|d| (d.0, d.1)).collect(),
            );
    }
    let dx = (x_range.1 - x_range.0) / 80.0;
    for d in &data {
        panel.labels.push(plot::Label {
            x: d.0 + dx,
            y: d.1,
            text: d.5.clone(),
            color: Rgb(60, 60, 60),
            centred: false,
        });
    }
    let front: Vec<(f64, f64)> = pareto_front(&data.iter().map(|d| (d.0, d.1)).collect::<Vec<_>>())
        .into_iter()
        .map(|i| (data[i].0, data[i].1))
        .collect();
    if front.len() > 1 {
        panel = panel.with(
            Some("Pareto front"),
            Rgb(30, 30, 30),
            Style::Dashed(2),
            front,
        );
    }
    Some(panel)
}

/// The share of runs that held every bound, per point, with 95 % Wilson intervals.
fn rates(points: &[PointStats], name: &str) -> Option<Figure> {
    let data: Vec<(f64, summary::Rate)> = points
        .iter()
        .enumerate()
        .filter_map(|(i, p)| Some((i as f64, p.bounds_held?)))
        .collect();
    if data.is_empty() {
        return None;
    }
    let n = points.len() as f64;
    let mut panel = Panel::new(
        "runs in which every follower stayed inside its bound".to_string(),
        if points.len() <= 12 {
            "design point"
        } else {
            "design point (index)"
        },
        "share of runs [%]",
        (-0.6, n - 0.4),
        (0.0, 105.0),
    );
    if points.len() <= 12 {
        panel.categories = points
            .iter()
            .enumerate()
            .map(|(i, p)| (i as f64, p.point.to_string()))
            .collect();
    }
    let color = controller_color(0);
    panel = panel
        .with(
            None,
            Rgb(158, 202, 225),
            Style::Bars(0.6),
            data.iter().map(|(x, r)| (*x, 100.0 * r.rate)).collect(),
        )
        .with(
            Some("95 % Wilson interval"),
            color,
            Style::ErrorBars(data.iter().map(|(_, r)| 100.0 * r.high).collect()),
            data.iter().map(|(x, r)| (*x, 100.0 * r.low)).collect(),
        );
    let key: String = points
        .iter()
        .take(12)
        .map(|p| format!("{}: {}", p.point, p.label()))
        .collect::<Vec<_>>()
        .join("; ");
    Some(Figure {
        name: "campaign_bounds_held".into(),
        title: format!("Campaign {name}: probability that the bounds hold"),
        size: (1200, 700),
        grid: (1, 1),
        panels: vec![panel],
        note: Some(if points.len() <= 12 {
            key
        } else {
            "Points in the order of points.csv.".into()
        }),
    })
}

/// Histograms of the first kept metrics over the runs of a one-point campaign, one colour
/// per follower (and the fleet's for a swarm).
fn distributions(
    store: &Store,
    kept: &[String],
    name: &str,
) -> Result<Option<Figure>, echelon_campaign::store::StoreError> {
    let rows = store.metrics()?;
    let followers: usize = rows.iter().map(|(_, r)| r.agent).max().unwrap_or(0);
    let agents: Vec<usize> = if (1..=summary::FOLLOWER_STATS_UP_TO).contains(&followers) {
        (1..=followers).collect()
    } else {
        vec![FLEET]
    };
    let mut by: BTreeMap<(&str, usize), Vec<f64>> = BTreeMap::new();
    for (_, r) in &rows {
        if let Some(v) = r.value {
            by.entry((r.metric.as_str(), r.agent)).or_default().push(v);
        }
    }
    let mut panels = Vec::new();
    for metric in kept.iter().take(DISTRIBUTIONS) {
        let all: Vec<f64> = agents
            .iter()
            .flat_map(|&a| by.get(&(metric.as_str(), a)).cloned().unwrap_or_default())
            .collect();
        if all.is_empty() {
            continue;
        }
        let (lo, hi) = range(all.iter().copied());
        let width = (hi - lo) / BINS as f64;
        let mut panel = Panel::new(metric.clone(), metric.clone(), "runs", (lo, hi), (0.0, 1.0));
        let mut top: f64 = 1.0;
        for (k, &a) in agents.iter().enumerate() {
            let values = by.get(&(metric.as_str(), a)).cloned().unwrap_or_default();
            let mut counts = [0u32; BINS];
            for v in &values {
                let bin = (((v - lo) / width) as usize).min(BINS - 1);
                counts[bin] += 1;
            }
            top = top.max(counts.iter().copied().max().unwrap_or(0) as f64);
            let label = if a == FLEET {
                "fleet".to_string()
            } else {
                format!("UAV{a}")
            };
            panel = panel.with(
                Some(&label),
                controller_color(k),
                Style::Line(2),
                // A step outline: each bin's count across its width.
                counts
                    .iter()
                    .enumerate()
                    .flat_map(|(b, &c)| {
                        let x = lo + b as f64 * width;
                        [(x, f64::from(c)), (x + width, f64::from(c))]
                    })
                    .collect(),
            );
        }
        panel.y_range = (0.0, top * 1.1);
        panels.push(panel);
    }
    if panels.is_empty() {
        return Ok(None);
    }
    let n = panels.len();
    let runs = store.runs()?.len();
    Ok(Some(Figure {
        name: "campaign_distributions".into(),
        title: format!("Campaign {name}: distributions over {runs} runs"),
        size: (1200, 450 * n.div_ceil(2) as u32 + 60),
        grid: (n.div_ceil(2), 2.min(n)),
        panels,
        note: Some(format!(
            "Histograms ({BINS} bins) of each follower's value over the campaign's runs."
        )),
    }))
}
