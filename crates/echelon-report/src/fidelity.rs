//! The fidelity gap of `echelon fidelity`: one scenario flown on the point-mass plant (§4.1)
//! and on the 6-DOF fixed-wing plant, compared metric by metric.
//!
//! Builders here are pure: [`follower_rows`] and [`fleet_rows`] put the same metrics of both
//! runs side by side with their difference and ratio, [`csv`] and [`markdown_table`] format
//! them, [`FlownRangeObserver`] measures each follower's flight envelope (speed range, largest
//! yaw rate) at every step, and [`speed_and_yaw_rate`] draws u and r of each follower on both
//! plants against the aircraft's limits. The overlaid trajectories, errors and event counts are
//! [`crate::comparison`]'s, with [`crate::comparison::Overlay::plants`].

use crate::collect::Collected;
use crate::comparison::{controller_color, num, Overlay};
use crate::figures::{thin, MAX_POINTS};
use crate::plot::{Figure, LegendAt, Panel, Rgb, Style};
use echelon_sim::engine::{Frame, Observer};
use echelon_sim::metrics::{AgentSummary, Summary};
use serde::Serialize;
use std::fmt::Write as _;

/// The plants compared, in column order: (scenario name, label in tables and figures).
pub const PLANTS: [(&str, &str); 2] = [("point_mass", "point mass"), ("fixed_wing", "fixed wing")];

/// The range of speed and yaw rate one follower flew over a run (every step, not decimated).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FlownRange {
    /// Vertex id.
    pub id: usize,
    /// Lowest speed u \[m/s\].
    pub u_min: f64,
    /// Highest speed u \[m/s\].
    pub u_max: f64,
    /// Largest |r| \[rad/s\].
    pub r_max: f64,
}

/// Observer that keeps every follower's [`FlownRange`] at full rate, in memory fixed by the
/// number of followers. Non-finite samples (a diverging step) are skipped.
#[derive(Debug, Clone, Default)]
pub struct FlownRangeObserver {
    followers: Vec<FlownRange>,
}

impl FlownRangeObserver {
    /// An empty observer.
    pub fn new() -> Self {
        Self::default()
    }

    /// The envelopes, by follower in frame order.
    pub fn into_envelopes(self) -> Vec<FlownRange> {
        self.followers
    }
}

impl Observer for FlownRangeObserver {
    fn observe(&mut self, frame: &Frame<'_>) {
        if self.followers.is_empty() {
            self.followers = frame
                .agents
                .iter()
                .filter(|a| a.id != 0)
                .map(|a| FlownRange {
                    id: a.id,
                    u_min: f64::INFINITY,
                    u_max: f64::NEG_INFINITY,
                    r_max: 0.0,
                })
                .collect();
        }
        for (e, a) in self
            .followers
            .iter_mut()
            .zip(frame.agents.iter().filter(|a| a.id != 0))
        {
            let (u, r) = (a.state.u, a.state.r);
            if u.is_finite() {
                e.u_min = e.u_min.min(u);
                e.u_max = e.u_max.max(u);
            }
            if r.is_finite() {
                e.r_max = e.r_max.max(r.abs());
            }
        }
    }
}

/// One plant's run, as the tables read it.
#[derive(Debug, Clone, Copy)]
pub struct PlantRun<'a> {
    /// Its summary (as its summary.json).
    pub summary: &'a Summary,
    /// Its followers' envelopes (from [`FlownRangeObserver`]).
    pub envelopes: &'a [FlownRange],
}

/// One metric of both plants side by side.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricRow {
    /// Machine name, e.g. `iae_x` (as in summary.json where it has one).
    pub metric: &'static str,
    /// For people, e.g. `IAE x`.
    pub label: &'static str,
    /// Unit (empty: dimensionless).
    pub unit: &'static str,
    /// Value on the point mass (null: never, e.g. a settle time, or not measured).
    pub point_mass: Option<f64>,
    /// Value on the fixed wing.
    pub fixed_wing: Option<f64>,
    /// fixed_wing − point_mass (null when either is null).
    pub difference: Option<f64>,
    /// fixed_wing / point_mass (null when either is null, not finite, or point_mass is 0).
    pub ratio: Option<f64>,
}

impl MetricRow {
    /// The row of `metric` with both values; difference and ratio follow from them.
    pub fn new(
        metric: &'static str,
        label: &'static str,
        unit: &'static str,
        point_mass: Option<f64>,
        fixed_wing: Option<f64>,
    ) -> Self {
        let both = point_mass.zip(fixed_wing);
        Self {
            metric,
            label,
            unit,
            point_mass,
            fixed_wing,
            difference: both.map(|(p, f)| f - p),
            ratio: both
                .filter(|(p, f)| *p != 0.0 && p.is_finite() && f.is_finite())
                .map(|(p, f)| f / p),
        }
    }
}

/// A per-follower metric: machine name, label, unit, how to read it from a summary.
type AgentMetric = (
    &'static str,
    &'static str,
    &'static str,
    fn(&AgentSummary) -> Option<f64>,
);

/// The per-follower metrics of the fidelity report, in table order.
const AGENT_METRICS: &[AgentMetric] = &[
    ("max_ratio_x", "max |e_x|/b", "", |a| {
        Some(a.bound.max_ratio_x)
    }),
    ("max_ratio_y", "max |e_y|/b", "", |a| {
        Some(a.bound.max_ratio_y)
    }),
    ("violation_time", "time outside the bound", "s", |a| {
        Some(a.bound.violation_time)
    }),
    ("settle_x", "settle x", "s", |a| a.settle.x),
    ("settle_y", "settle y", "s", |a| a.settle.y),
    ("settle_speed", "settle u", "s", |a| a.settle.speed),
    ("settle_heading", "settle ψ", "s", |a| a.settle.heading),
    ("heading_events", "yaw-moment (τ) events", "", |a| {
        Some(a.events.heading.count as f64)
    }),
    ("heading_ratio", "τ trigger ratio (events / N)", "", |a| {
        Some(a.events.heading.ratio)
    }),
    ("velocity_events", "thrust (T) events", "", |a| {
        Some(a.events.velocity.count as f64)
    }),
    ("velocity_ratio", "T trigger ratio (events / N)", "", |a| {
        Some(a.events.velocity.ratio)
    }),
    ("trigger_ratio_mean", "mean trigger ratio", "", |a| {
        Some(a.trigger_ratio_mean)
    }),
    ("effort_thrust", "∫T² dt", "m²/s³", |a| {
        Some(a.effort.thrust)
    }),
    ("effort_torque", "∫τ² dt", "rad²/s³", |a| {
        Some(a.effort.torque)
    }),
    ("peak_thrust", "peak |T|", "m/s²", |a| {
        Some(a.effort.peak_thrust)
    }),
    ("peak_torque", "peak |τ|", "rad/s²", |a| {
        Some(a.effort.peak_torque)
    }),
    ("tail_max_e_x", "tail max |e_x|", "m", |a| {
        Some(a.tail.max_abs_e_x)
    }),
    ("tail_max_e_y", "tail max |e_y|", "m", |a| {
        Some(a.tail.max_abs_e_y)
    }),
    ("iae_x", "IAE x", "m·s", |a| Some(a.tracking.iae_x)),
    ("iae_y", "IAE y", "m·s", |a| Some(a.tracking.iae_y)),
];

/// The envelope metrics: machine name, label, unit, how to read them.
type EnvelopeMetric = (
    &'static str,
    &'static str,
    &'static str,
    fn(&FlownRange) -> f64,
);

const ENVELOPE_METRICS: &[EnvelopeMetric] = &[
    ("u_min", "lowest speed u", "m/s", |e| e.u_min),
    ("u_max", "highest speed u", "m/s", |e| e.u_max),
    ("r_max", "largest |r|", "rad/s", |e| e.r_max),
];

/// Every metric of follower `id` on both plants (null where a run has no such follower).
pub fn follower_rows(pm: &PlantRun<'_>, fw: &PlantRun<'_>, id: usize) -> Vec<MetricRow> {
    let agent = |r: &PlantRun<'_>| r.summary.agents.iter().find(|a| a.id == id).cloned();
    let (a, b) = (agent(pm), agent(fw));
    let mut rows: Vec<MetricRow> = AGENT_METRICS
        .iter()
        .map(|(metric, label, unit, read)| {
            MetricRow::new(
                metric,
                label,
                unit,
                a.as_ref().and_then(read),
                b.as_ref().and_then(read),
            )
        })
        .collect();
    let envelope = |r: &PlantRun<'_>| r.envelopes.iter().find(|e| e.id == id).copied();
    let (ea, eb) = (envelope(pm), envelope(fw));
    rows.extend(ENVELOPE_METRICS.iter().map(|(metric, label, unit, read)| {
        MetricRow::new(
            metric,
            label,
            unit,
            ea.as_ref().map(read).filter(|v| v.is_finite()),
            eb.as_ref().map(read).filter(|v| v.is_finite()),
        )
    }));
    rows
}

/// Fleet totals of one run: sums (events, effort, IAE, time outside), maxima (|e|/b, tail,
/// peaks, speed, |r|), the minimum speed, the latest settle time (null if any follower never
/// settles), the mean trigger ratios.
fn fleet_values(r: &PlantRun<'_>) -> Vec<Option<f64>> {
    let a = &r.summary.agents;
    let sum = |f: fn(&AgentSummary) -> f64| Some(a.iter().map(f).sum::<f64>());
    let max = |f: fn(&AgentSummary) -> f64| Some(a.iter().map(f).fold(0.0, f64::max));
    let mean = |f: fn(&AgentSummary) -> f64| {
        (!a.is_empty()).then(|| a.iter().map(f).sum::<f64>() / a.len() as f64)
    };
    let latest = |f: fn(&AgentSummary) -> Option<f64>| {
        a.iter()
            .map(f)
            .try_fold(0.0, |m: f64, v| v.map(|t| m.max(t)))
    };
    let env = r.envelopes.iter().filter(|e| e.u_min.is_finite());
    let u_min = env.clone().map(|e| e.u_min).reduce(f64::min);
    let u_max = env.clone().map(|e| e.u_max).reduce(f64::max);
    let r_max = r.envelopes.iter().map(|e| e.r_max).reduce(f64::max);
    vec![
        max(|a| a.bound.max_ratio_x),
        max(|a| a.bound.max_ratio_y),
        sum(|a| a.bound.violation_time),
        latest(|a| a.settle.x),
        latest(|a| a.settle.y),
        latest(|a| a.settle.speed),
        latest(|a| a.settle.heading),
        sum(|a| a.events.heading.count as f64),
        mean(|a| a.events.heading.ratio),
        sum(|a| a.events.velocity.count as f64),
        mean(|a| a.events.velocity.ratio),
        Some(r.summary.fleet_trigger_ratio_mean),
        sum(|a| a.effort.thrust),
        sum(|a| a.effort.torque),
        max(|a| a.effort.peak_thrust),
        max(|a| a.effort.peak_torque),
        max(|a| a.tail.max_abs_e_x),
        max(|a| a.tail.max_abs_e_y),
        sum(|a| a.tracking.iae_x),
        sum(|a| a.tracking.iae_y),
        u_min,
        u_max,
        r_max,
    ]
}

/// What a fleet row is, beside the follower metric it aggregates.
const FLEET_HOW: [&str; 23] = [
    "max", "max", "sum", "latest", "latest", "latest", "latest", "sum", "mean", "sum", "mean",
    "mean", "sum", "sum", "max", "max", "max", "max", "sum", "sum", "min", "max", "max",
];

/// How each fleet row aggregates the followers (`sum`, `max`, `min`, `mean`, `latest`), in
/// the order of [`fleet_rows`].
pub fn fleet_aggregation() -> &'static [&'static str] {
    &FLEET_HOW
}

/// Fleet totals of both plants side by side (see [`fleet_aggregation`] for how each row sums
/// the followers; a settle time is null when any follower never settles).
pub fn fleet_rows(pm: &PlantRun<'_>, fw: &PlantRun<'_>) -> Vec<MetricRow> {
    let names = AGENT_METRICS
        .iter()
        .map(|(m, l, u, _)| (*m, *l, *u))
        .chain(ENVELOPE_METRICS.iter().map(|(m, l, u, _)| (*m, *l, *u)));
    names
        .zip(fleet_values(pm).into_iter().zip(fleet_values(fw)))
        .map(|((metric, label, unit), (p, f))| MetricRow::new(metric, label, unit, p, f))
        .collect()
}

/// The ids of the followers of either run, in order.
pub fn follower_ids(pm: &Summary, fw: &Summary) -> Vec<usize> {
    let mut ids: Vec<usize> = pm.agents.iter().chain(&fw.agents).map(|a| a.id).collect();
    ids.sort_unstable();
    ids.dedup();
    ids
}

/// fidelity.csv: one line per (scope, agent, metric): scope `fleet` (agent `all`) first, then
/// `follower` rows by id. Values at full precision; empty cells are null (never / undefined).
pub fn csv(pm: &PlantRun<'_>, fw: &PlantRun<'_>) -> String {
    let mut s = String::from("scope,agent,metric,unit,point_mass,fixed_wing,difference,ratio\n");
    let cell = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
    let mut push = |scope: &str, agent: &str, rows: &[MetricRow]| {
        for r in rows {
            let _ = writeln!(
                s,
                "{scope},{agent},{},{},{},{},{},{}",
                r.metric,
                r.unit,
                cell(r.point_mass),
                cell(r.fixed_wing),
                cell(r.difference),
                cell(r.ratio)
            );
        }
    };
    push("fleet", "all", &fleet_rows(pm, fw));
    for id in follower_ids(pm.summary, fw.summary) {
        push("follower", &id.to_string(), &follower_rows(pm, fw, id));
    }
    s
}

/// A value for people: `never` for a null settle time, `–` for another null.
fn cell(v: Option<f64>, metric: &str) -> String {
    match v {
        Some(x) => num(x),
        None if metric.starts_with("settle") => "never".into(),
        None => "–".into(),
    }
}

/// The rows as a Markdown pipe table: metric, point mass, fixed wing, difference, ratio.
pub fn markdown_table(rows: &[MetricRow]) -> String {
    let mut s = String::from(
        "| metric | point mass | fixed wing | fixed wing − point mass | fixed wing / point mass |\n|---|---|---|---|---|\n",
    );
    for r in rows {
        let label = if r.unit.is_empty() {
            r.label.to_string()
        } else {
            format!("{} [{}]", r.label, r.unit)
        };
        let ratio = r
            .ratio
            .map(|x| format!("{}×", num(x)))
            .unwrap_or_else(|| "–".into());
        let diff = r.difference.map(num).unwrap_or_else(|| "–".into());
        let _ = writeln!(
            s,
            "| {} | {} | {} | {diff} | {ratio} |",
            label.replace('|', "\\|"),
            cell(r.point_mass, r.metric),
            cell(r.fixed_wing, r.metric),
        );
    }
    s
}

/// The aircraft's limits drawn in [`speed_and_yaw_rate`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnvelopeLimits {
    /// Airspeed set-point range (speed_min, speed_max) \[m/s\].
    pub speed: Option<(f64, f64)>,
    /// Largest coordinated turn rate, g·tan(bank limit)/speed_min \[rad/s\].
    pub yaw_rate: Option<f64>,
}

const LIMIT: Rgb = Rgb(200, 30, 30);

/// Horizontal dashed lines at `levels` across \[0, t_end\], the first labelled.
fn hlines(mut p: Panel, label: &str, levels: &[f64], t_end: f64) -> Panel {
    for (i, &y) in levels.iter().enumerate() {
        p = p.with(
            (i == 0).then_some(label),
            LIMIT,
            Style::Dashed(2),
            vec![(0.0, y), (t_end, y)],
        );
    }
    p
}

/// \[lo, hi\] of the finite values padded by 5 % (and never empty).
fn padded(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let w = (hi - lo).max(1e-6);
    (lo - 0.05 * w, hi + 0.05 * w)
}

/// The envelope figure: for each follower (one row) its speed u (left, with the leader's
/// speed and the aircraft's speed range) and yaw rate r (right, with ±the aircraft's turn
/// limit), every run overlaid in its colour and labelled by run.
pub fn speed_and_yaw_rate(
    runs: &[(&str, &Collected)],
    limits: &EnvelopeLimits,
    overlay: &Overlay<'_>,
) -> Figure {
    let ids: Vec<usize> = runs
        .first()
        .map(|(_, d)| d.followers().map(|a| a.id).collect())
        .unwrap_or_default();
    let t_end = runs
        .iter()
        .filter_map(|(_, d)| d.reference.t.last().copied())
        .fold(0.0, f64::max)
        .max(1e-9);
    let speed_lines: Vec<f64> = limits.speed.map(|(a, b)| vec![a, b]).unwrap_or_default();
    let rate_lines: Vec<f64> = limits.yaw_rate.map(|r| vec![r, -r]).unwrap_or_default();
    let mut panels = Vec::new();
    for id in ids {
        let series: Vec<(usize, &str, &crate::collect::AgentSeries)> = runs
            .iter()
            .enumerate()
            .filter_map(|(k, (name, d))| d.followers().find(|a| a.id == id).map(|a| (k, *name, a)))
            .collect();
        let mut u = Panel::new(
            format!("UAV{id}: speed"),
            "time t [s]",
            "speed u [m/s]",
            (0.0, t_end),
            padded(
                series
                    .iter()
                    .flat_map(|(_, _, a)| a.u.iter().copied())
                    .chain(speed_lines.iter().copied()),
            ),
        );
        let mut r = Panel::new(
            format!("UAV{id}: yaw rate"),
            "time t [s]",
            "yaw rate r [rad/s]",
            (0.0, t_end),
            padded(
                series
                    .iter()
                    .flat_map(|(_, _, a)| a.r.iter().copied())
                    .chain(rate_lines.iter().copied()),
            ),
        );
        for (k, name, a) in &series {
            u = u.with(
                Some(name),
                controller_color(*k),
                Style::Line(2),
                thin(&a.t, &a.u, MAX_POINTS),
            );
            r = r.with(
                Some(name),
                controller_color(*k),
                Style::Line(2),
                thin(&a.t, &a.r, MAX_POINTS),
            );
        }
        if let Some((_, d)) = runs.first() {
            let rf = &d.reference;
            u = u.with(
                Some("leader speed V_0"),
                Rgb(0, 0, 0),
                Style::Dashed(1),
                thin(&rf.t, &rf.speed, MAX_POINTS),
            );
        }
        u = hlines(u, "aircraft speed range", &speed_lines, t_end);
        r = hlines(r, "aircraft turn-rate limit", &rate_lines, t_end);
        u.legend = LegendAt::UpperRight;
        r.legend = LegendAt::UpperRight;
        panels.push(u);
        panels.push(r);
    }
    let rows = (panels.len() / 2).max(1);
    Figure {
        name: "fidelity_speed_yaw_rate".into(),
        title: format!(
            "Speed u and yaw rate r of each follower on every {}",
            overlay.kind.noun()
        ),
        size: (1600, 380 * rows as u32 + 80),
        grid: (rows, 2),
        panels,
        note: overlay.note(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collect::SeriesCollector;
    use crate::plot::render;
    use echelon_scenario::scenario::Scenario;
    use echelon_sim::engine::Simulation;
    use echelon_sim::metrics::MetricsObserver;

    /// Collected series, envelopes and summary of `s`.
    fn fly(s: &Scenario) -> (Collected, Vec<FlownRange>, Summary) {
        let mut sim = Simulation::new(&s.clone().validated().unwrap()).unwrap();
        let mut c = SeriesCollector::new(5);
        let mut env = FlownRangeObserver::new();
        let mut m = MetricsObserver::new(s);
        let status = sim.run(&mut [&mut c, &mut env, &mut m]);
        let summary = m.summary(s, &status, &sim.trigger_stats());
        (c.into_data(), env.into_envelopes(), summary)
    }

    fn plants(horizon: f64) -> [Scenario; 2] {
        let mut pm = Scenario::paper();
        pm.time.horizon = horizon;
        let mut fw = pm.clone();
        fw.plant = fw.plant.named("fixed_wing").unwrap();
        fw.validate().unwrap();
        [pm, fw]
    }

    #[test]
    fn the_envelope_figure_has_both_plants_series_per_follower() {
        let [pm, fw] = plants(3.0);
        let ((dp, _, _), (df, _, _)) = (fly(&pm), fly(&fw));
        let runs = [("point mass", &dp), ("fixed wing", &df)];
        let limits = EnvelopeLimits {
            speed: Some((18.0, 35.0)),
            yaw_rate: Some(0.3),
        };
        let fig = speed_and_yaw_rate(&runs, &limits, &Overlay::plants("test"));
        let n = dp.followers().count();
        assert_eq!(n, 3);
        assert_eq!(fig.grid, (n, 2));
        assert_eq!(fig.panels.len(), 2 * n);
        for (i, a) in dp.followers().enumerate() {
            let b = df.followers().find(|b| b.id == a.id).unwrap();
            let (u, r) = (&fig.panels[2 * i], &fig.panels[2 * i + 1]);
            assert_eq!(u.title, format!("UAV{}: speed", a.id));
            // Each plant's own samples, labelled by plant.
            assert_eq!(
                u.series_labelled("point mass").unwrap().points,
                thin(&a.t, &a.u, MAX_POINTS)
            );
            assert_eq!(
                u.series_labelled("fixed wing").unwrap().points,
                thin(&b.t, &b.u, MAX_POINTS)
            );
            assert_eq!(
                r.series_labelled("point mass").unwrap().points,
                thin(&a.t, &a.r, MAX_POINTS)
            );
            assert_eq!(
                r.series_labelled("fixed wing").unwrap().points,
                thin(&b.t, &b.r, MAX_POINTS)
            );
            assert!(u.series_labelled("aircraft speed range").is_some());
            let limit = r.series_labelled("aircraft turn-rate limit").unwrap();
            assert_eq!(limit.points[0].1, 0.3);
            // The plants really differ: the aircraft starts at ≥ 20 m/s, the point mass at 1.
            assert!(a.u[0] < 2.0 && b.u[0] >= 20.0, "{} {}", a.u[0], b.u[0]);
        }
        assert!(fig.note.unwrap().contains("fidelity gap"));
        let r = render(&speed_and_yaw_rate(&runs, &limits, &Overlay::plants("t"))).unwrap();
        assert!(r.png.len() > 1000 && r.svg.starts_with("<svg"));
    }

    #[test]
    fn rows_put_each_plants_summary_side_by_side() {
        let [pm, fw] = plants(2.0);
        let ((_, ep, sp), (_, ef, sf)) = (fly(&pm), fly(&fw));
        let (a, b) = (
            PlantRun {
                summary: &sp,
                envelopes: &ep,
            },
            PlantRun {
                summary: &sf,
                envelopes: &ef,
            },
        );
        let rows = follower_rows(&a, &b, 2);
        assert_eq!(rows.len(), AGENT_METRICS.len() + ENVELOPE_METRICS.len());
        let row = |name: &str| rows.iter().find(|r| r.metric == name).unwrap();
        let (p2, f2) = (&sp.agents[1], &sf.agents[1]);
        assert_eq!(row("iae_x").point_mass, Some(p2.tracking.iae_x));
        assert_eq!(row("iae_x").fixed_wing, Some(f2.tracking.iae_x));
        assert_eq!(
            row("iae_x").difference,
            Some(f2.tracking.iae_x - p2.tracking.iae_x)
        );
        assert_eq!(
            row("heading_events").fixed_wing,
            Some(f2.events.heading.count as f64)
        );
        assert_eq!(row("u_min").fixed_wing, Some(ef[1].u_min));
        assert!(ef[1].u_min >= 15.0 && ep[1].u_min < 2.0);
        // A settle time that never happened is null, with no difference or ratio.
        let never = MetricRow::new("settle_x", "settle x", "s", Some(3.0), None);
        assert_eq!((never.difference, never.ratio), (None, None));
        assert_eq!(
            MetricRow::new("x", "x", "", Some(0.0), Some(1.0)).ratio,
            None
        );
        assert_eq!(
            MetricRow::new("x", "x", "", Some(2.0), Some(1.0)).ratio,
            Some(0.5)
        );
        // An id absent from both runs yields nulls, not a panic.
        assert!(follower_rows(&a, &b, 99)
            .iter()
            .all(|r| r.point_mass.is_none() && r.fixed_wing.is_none()));
        // Fleet totals: sums and maxima over the followers.
        let fleet = fleet_rows(&a, &b);
        assert_eq!(fleet.len(), rows.len());
        assert_eq!(fleet_aggregation().len(), fleet.len());
        let f = |name: &str| fleet.iter().find(|r| r.metric == name).unwrap();
        let events: u64 = sf.agents.iter().map(|x| x.events.velocity.count).sum();
        assert_eq!(f("velocity_events").fixed_wing, Some(events as f64));
        let iae: f64 = sp.agents.iter().map(|x| x.tracking.iae_y).sum();
        assert_eq!(f("iae_y").point_mass, Some(iae));
        // The CSV has one line per fleet and follower metric, all the same width.
        let text = csv(&a, &b);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 1 + fleet.len() * (1 + sp.agents.len()));
        assert!(lines.iter().all(|l| l.split(',').count() == 8));
        assert!(lines[1].starts_with("fleet,all,max_ratio_x,,"));
        let md = markdown_table(&rows);
        assert!(md.contains("| IAE x [m·s] |"));
        assert!(md.contains("max \\|e_x\\|/b"));
        assert_eq!(md.lines().count(), 2 + rows.len());
    }
}
