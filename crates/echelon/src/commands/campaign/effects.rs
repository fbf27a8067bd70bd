//! The effects figure of `echelon campaign report`: how the fleet's metrics and the
//! probability that the bounds hold change along one axis of a grid, one curve per
//! combination of the other axes, one column of panels per value of a facet axis (the
//! controller by default). What reads a multi-axis campaign at a glance, where a figure by
//! point index does not.

use echelon_campaign::metrics::FLEET;
use echelon_campaign::summary::PointStats;
use echelon_report::comparison::{controller_color, num};
use echelon_report::plot::{Figure, LegendAt, Panel, Style};
use serde_json::Value;

/// The fleet metrics an effects figure shows by default, the first two a campaign keeps: the
/// worst ratio to the bound of e_y, the steady-state error, the whole run's error.
const EFFECT_Y: [&str; 3] = ["bound.max_ratio_y", "tail.max_abs_e_y", "tracking.iae_y"];

/// At most this many curves per panel (combinations of the axes neither along nor facet).
const MAX_CURVES: usize = 10;

/// At most this many facet columns; a facet axis with more values is not faceted.
const MAX_FACETS: usize = 4;

/// What a report's `[report]` table asks of the effects figure.
#[derive(Debug, Default, Clone)]
pub struct EffectsRequest {
    /// The axis along x (default: the one with the most values, numeric first).
    pub along: Option<String>,
    /// The axis of the panel columns (default: `controller`, when it is an axis).
    pub facet: Option<String>,
    /// The fleet metrics of the panel rows (default: the first two of [`EFFECT_Y`] kept).
    pub y: Vec<String>,
}

/// A short text of an axis value: numbers short, text as it is, a table
/// as `type(key=value, …)` (`bernoulli(p=0.5)`, `none`).
pub fn value_label(v: &Value) -> String {
    match v {
        // The shortest text that reads back to the value (0.1, 2, 0.125), else the report's.
        Value::Number(n) => n.as_f64().map_or_else(
            || n.to_string(),
            |x| {
                Some(x.to_string())
                    .filter(|t| t.len() <= 8)
                    .unwrap_or_else(|| num(x))
            },
        ),
        Value::String(s) => s.clone(),
        Value::Bool(b) => b.to_string(),
        Value::Null => "–".into(),
        Value::Array(a) => a.iter().map(value_label).collect::<Vec<_>>().join(", "),
        Value::Object(m) => {
            let kind = m.get("type").or_else(|| m.get("mode")).map(value_label);
            let rest: Vec<String> = m
                .iter()
                .filter(|(k, _)| !matches!(k.as_str(), "type" | "mode"))
                .map(|(k, v)| format!("{k}={}", value_label(v)))
                .collect();
            match (kind, rest.is_empty()) {
                (Some(k), true) => k,
                (Some(k), false) => format!("{k}({})", rest.join(", ")),
                (None, _) => rest.join(", "),
            }
        }
    }
}

/// An axis: its name and its distinct values in order (numbers ascending, others as they
/// first appear).
pub(super) struct Axis {
    pub(super) name: String,
    pub(super) values: Vec<Value>,
}

impl Axis {
    fn numeric(&self) -> bool {
        self.values.iter().all(Value::is_number)
    }

    pub(super) fn index(&self, v: &Value) -> Option<usize> {
        self.values.iter().position(|x| x == v)
    }
}

fn axes(points: &[PointStats]) -> Vec<Axis> {
    let Some(first) = points.first() else {
        return Vec::new();
    };
    first
        .values
        .keys()
        .map(|name| {
            let mut values: Vec<Value> = Vec::new();
            for p in points {
                if let Some(v) = p.values.get(name) {
                    if !values.contains(v) {
                        values.push(v.clone());
                    }
                }
            }
            let mut axis = Axis {
                name: name.clone(),
                values,
            };
            if axis.numeric() {
                axis.values.sort_by(|a, b| {
                    let (a, b) = (a.as_f64().unwrap_or(0.0), b.as_f64().unwrap_or(0.0));
                    a.total_cmp(&b)
                });
            }
            axis
        })
        .collect()
}

/// A panel row: a fleet metric's mean with its 95 % interval, or the bounds-held rate with its
/// Wilson interval (in per cent).
pub(super) enum Row {
    Metric(String),
    BoundsHeld,
}

impl Row {
    /// (value, low, high) of point `p`.
    pub(super) fn of(&self, p: &PointStats) -> Option<(f64, f64, f64)> {
        match self {
            Row::Metric(m) => {
                let s = p.get(m, FLEET)?.stats?;
                Some((s.mean, s.ci95_low, s.ci95_high))
            }
            Row::BoundsHeld => {
                let r = p.bounds_held?;
                Some((100.0 * r.rate, 100.0 * r.low, 100.0 * r.high))
            }
        }
    }

    pub(super) fn label(&self) -> String {
        match self {
            Row::Metric(m) => format!("fleet {m} (mean, 95 % CI)"),
            Row::BoundsHeld => "runs holding every bound [%]".into(),
        }
    }
}

/// Which axis goes where: along x, across the panel columns, and into the curves.
pub(super) struct Layout<'a> {
    pub(super) axes: Vec<Axis>,
    along: usize,
    pub(super) facet: Option<usize>,
    /// The axes of the curves (those neither along nor facet, with two values or more).
    pub(super) others: Vec<usize>,
    /// Each curve's values of `others`, as some point has them (at most [`MAX_CURVES`]).
    curves: Vec<Vec<&'a Value>>,
    /// How many combinations there were before the cut to [`MAX_CURVES`].
    all_curves: usize,
}

impl<'a> Layout<'a> {
    pub(super) fn new(points: &'a [PointStats], request: &EffectsRequest) -> Option<Self> {
        let axes = axes(points);
        let along = match &request.along {
            Some(a) => axes.iter().position(|x| &x.name == a)?,
            None => (0..axes.len())
                .filter(|&i| axes[i].values.len() >= 2)
                .max_by_key(|&i| (axes[i].numeric(), axes[i].values.len(), usize::MAX - i))?,
        };
        if axes[along].values.len() < 2 {
            return None;
        }
        let facet = match &request.facet {
            Some(f) => Some(axes.iter().position(|x| &x.name == f)?),
            None => axes
                .iter()
                .position(|x| x.name == "controller")
                .filter(|&i| axes[i].values.len() <= MAX_FACETS),
        }
        .filter(|&i| i != along);
        let others: Vec<usize> = (0..axes.len())
            .filter(|&i| i != along && Some(i) != facet && axes[i].values.len() > 1)
            .collect();
        let mut curves: Vec<Vec<&Value>> = Vec::new();
        for p in points {
            let key: Vec<&Value> = others
                .iter()
                .filter_map(|&i| p.values.get(&axes[i].name))
                .collect();
            if !curves.contains(&key) {
                curves.push(key);
            }
        }
        let all_curves = curves.len();
        curves.truncate(MAX_CURVES);
        Some(Self {
            axes,
            along,
            facet,
            others,
            curves,
            all_curves,
        })
    }

    pub(super) fn along(&self) -> &Axis {
        &self.axes[self.along]
    }

    /// The facet values (one `None` without a facet axis).
    pub(super) fn facets(&self) -> Vec<Option<&Value>> {
        match self.facet {
            Some(f) => self.axes[f].values.iter().map(Some).collect(),
            None => vec![None],
        }
    }

    /// A panel's title: its facet value, or `otherwise()` without a facet axis.
    pub(super) fn panel_title(
        &self,
        facet: Option<&Value>,
        otherwise: impl FnOnce() -> String,
    ) -> String {
        match (facet, self.facet) {
            (Some(v), Some(i)) => format!("{} = {}", self.axes[i].name, value_label(v)),
            _ => otherwise(),
        }
    }

    /// Whether point `p` is on curve `k` in the panel of facet value `facet`.
    fn holds(&self, p: &PointStats, facet: Option<&Value>, k: usize) -> bool {
        let in_facet = match (facet, self.facet) {
            (Some(v), Some(i)) => p.values.get(&self.axes[i].name) == Some(v),
            _ => true,
        };
        in_facet
            && self
                .others
                .iter()
                .zip(&self.curves[k])
                .all(|(&i, v)| p.values.get(&self.axes[i].name) == Some(*v))
    }
}

/// A point of a curve: x (the along value's index, dodged), the value and its interval.
#[derive(Debug, Clone, Copy)]
struct Dot {
    x: f64,
    y: f64,
    low: f64,
    high: f64,
}

/// Curve `k`'s dots in one panel, in the order of the along axis; dodged sideways so that
/// the curves' intervals do not hide one another.
fn curve(
    points: &[PointStats],
    layout: &Layout<'_>,
    row: &Row,
    facet: Option<&Value>,
    k: usize,
) -> Vec<Dot> {
    let n = layout.curves.len();
    let dodge = if n > 1 {
        0.25 * (k as f64 / (n - 1) as f64 - 0.5)
    } else {
        0.0
    };
    let along = layout.along();
    let mut dots: Vec<Dot> = points
        .iter()
        .filter(|p| layout.holds(p, facet, k))
        .filter_map(|p| {
            let x = along.index(p.values.get(&along.name)?)?;
            let (y, low, high) = row.of(p)?;
            Some(Dot {
                x: x as f64 + dodge,
                y,
                low,
                high,
            })
        })
        .collect();
    dots.sort_by(|a, b| a.x.total_cmp(&b.x));
    dots
}

/// The y range of a row's panel: 0–105 % for the bounds, else the dots' and intervals' padded.
fn y_range(row: &Row, curves: &[(usize, Vec<Dot>)]) -> (f64, f64) {
    if let Row::BoundsHeld = row {
        return (0.0, 105.0);
    }
    let (lo, hi) = curves
        .iter()
        .flat_map(|(_, d)| d.iter().flat_map(|d| [d.y, d.low, d.high]))
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        (0.0, 1.0)
    } else if hi > lo {
        let pad = 0.06 * (hi - lo);
        (lo - pad, hi + pad)
    } else {
        let pad = lo.abs().max(1.0) * 0.1;
        (lo - pad, lo + pad)
    }
}

/// The x ticks (the along values, or their numbers when too long to sit side by side at
/// about 7 px a character) and whether they were numbered.
pub(super) fn ticks(layout: &Layout<'_>, cols: usize) -> (Vec<(f64, String)>, bool) {
    let labels: Vec<String> = layout.along().values.iter().map(value_label).collect();
    let n = labels.len().max(1);
    let room = (figure_width(cols) / cols as u32).saturating_sub(110) as usize / n / 7;
    let numbered = labels.iter().any(|l| l.chars().count() > room);
    let ticks = labels
        .into_iter()
        .enumerate()
        .map(|(i, l)| (i as f64, if numbered { (i + 1).to_string() } else { l }))
        .collect();
    (ticks, numbered)
}

/// The panel rows: the requested fleet metrics (at most 3; default the first two of
/// [`EFFECT_Y`] kept), then the bounds-held share when the store has it.
pub(super) fn rows(points: &[PointStats], request: &EffectsRequest) -> Vec<Row> {
    let mut rows: Vec<Row> = if request.y.is_empty() {
        EFFECT_Y
            .iter()
            .filter(|m| points.iter().any(|p| p.get(m, FLEET).is_some()))
            .take(2)
            .map(|m| Row::Metric(m.to_string()))
            .collect()
    } else {
        request.y.iter().take(3).cloned().map(Row::Metric).collect()
    };
    if points.iter().any(|p| p.bounds_held.is_some()) {
        rows.push(Row::BoundsHeld);
    }
    rows
}

/// The effects figure, or `None` when there is no axis with two values or nothing to show.
pub fn effects(points: &[PointStats], name: &str, request: &EffectsRequest) -> Option<Figure> {
    let layout = Layout::new(points, request)?;
    let rows = rows(points, request);
    let facets = layout.facets();
    let cols = facets.len();
    let (ticks, numbered) = ticks(&layout, cols);
    let along = layout.along();
    let mut panels = Vec::new();
    for row in &rows {
        for &facet in &facets {
            let curves: Vec<(usize, Vec<Dot>)> = (0..layout.curves.len())
                .map(|k| (k, curve(points, &layout, row, facet, k)))
                .filter(|(_, d)| !d.is_empty())
                .collect();
            let title = layout.panel_title(facet, || match row {
                Row::Metric(m) => format!("fleet {m}"),
                Row::BoundsHeld => "bounds held".into(),
            });
            let mut panel = Panel::new(
                title,
                along.name.clone(),
                row.label(),
                (-0.5, along.values.len() as f64 - 0.5),
                y_range(row, &curves),
            );
            panel.categories = ticks.clone();
            // One legend for the figure, in its first panel.
            let legend = panels.is_empty();
            for (k, dots) in curves {
                let color = controller_color(k);
                let label = curve_label(&layout, k).filter(|_| legend);
                let line: Vec<(f64, f64)> = dots.iter().map(|d| (d.x, d.y)).collect();
                panel = panel
                    .with(
                        None,
                        color,
                        Style::ErrorBars(dots.iter().map(|d| d.high).collect()),
                        dots.iter().map(|d| (d.x, d.low)).collect(),
                    )
                    .with(None, color, Style::Line(2), line.clone())
                    .with(label.as_deref(), color, Style::Points(4), line);
            }
            panel.legend = quietest_corner(&panel);
            panels.push(panel);
        }
    }
    if panels.iter().all(|p| p.series.is_empty()) {
        return None;
    }
    Some(Figure {
        name: "campaign_effects".into(),
        title: format!("Campaign {name}: effect of {}", along.name),
        size: (figure_width(cols), 380 * rows.len() as u32 + 80),
        grid: (rows.len(), cols),
        panels,
        note: Some(note(&layout, numbered)),
    })
}

/// The figure's note: what a dot and a bar are, what the colours mean, and the numbered values.
fn note(layout: &Layout<'_>, numbered: bool) -> String {
    let along = layout.along();
    let mut note = format!(
        "Along {}: each dot a design point's mean over its runs, bars its 95 % interval \
         (Student-t for means, Wilson for the share of runs holding every bound)",
        along.name
    );
    if !layout.others.is_empty() {
        note.push_str("; one colour per combination of ");
        note.push_str(
            &layout
                .others
                .iter()
                .map(|&i| layout.axes[i].name.as_str())
                .collect::<Vec<_>>()
                .join(" and "),
        );
        if layout.all_curves > MAX_CURVES {
            note.push_str(&format!(
                " (the first {MAX_CURVES} of {}; choose [report] along and facet)",
                layout.all_curves
            ));
        }
    }
    if numbered {
        note.push_str(&format!("; {}: ", along.name));
        note.push_str(
            &along
                .values
                .iter()
                .enumerate()
                .map(|(i, v)| format!("{} = {}", i + 1, value_label(v)))
                .collect::<Vec<_>>()
                .join(", "),
        );
    }
    note.push('.');
    note
}

/// The figure's width for `cols` columns of panels \[px\].
pub(super) fn figure_width(cols: usize) -> u32 {
    (520 * cols as u32 + 120).max(1000)
}

/// The corner of a panel with the fewest data points under where its legend would go.
fn quietest_corner(panel: &Panel) -> LegendAt {
    let (x0, x1) = panel.x_range;
    let (y0, y1) = panel.y_range;
    let (w, h) = (
        (x1 - x0).max(f64::MIN_POSITIVE),
        (y1 - y0).max(f64::MIN_POSITIVE),
    );
    let count = |right: bool, upper: bool| {
        panel
            .series
            .iter()
            .flat_map(|s| &s.points)
            .filter(|&&(x, y)| {
                let (u, v) = ((x - x0) / w, (y - y0) / h);
                (if right { u > 0.4 } else { u < 0.6 }) && (if upper { v > 0.6 } else { v < 0.4 })
            })
            .count()
    };
    [
        (LegendAt::UpperRight, count(true, true)),
        (LegendAt::UpperLeft, count(false, true)),
        (LegendAt::LowerRight, count(true, false)),
        (LegendAt::LowerLeft, count(false, false)),
    ]
    .into_iter()
    .min_by_key(|&(_, n)| n)
    .map_or(LegendAt::UpperRight, |(at, _)| at)
}

/// Curve `k`'s legend entry: its values of the other axes (none for a single curve), each
/// axis by the last part of its name.
fn curve_label(layout: &Layout<'_>, k: usize) -> Option<String> {
    (!layout.others.is_empty()).then(|| {
        layout
            .others
            .iter()
            .zip(&layout.curves[k])
            .map(|(&i, v)| {
                let name = &layout.axes[i].name;
                let short = name.rsplit('.').next().unwrap_or(name);
                format!("{short} {}", value_label(v))
            })
            .collect::<Vec<_>>()
            .join(", ")
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_campaign::summary::{MetricStats, Rate};
    use serde_json::json;

    fn point(i: u64, values: Value, ratio: f64, held: f64) -> PointStats {
        let stats = echelon_campaign::stats::describe(&[ratio, ratio]);
        let n = stats.map_or(0, |s| s.n);
        PointStats {
            point: i,
            values: values.as_object().unwrap().clone(),
            runs: 10,
            diverged: 0,
            invalid: 0,
            bounds_held: Rate::of((held * 10.0) as u64, 10),
            completed: None,
            metrics: vec![MetricStats {
                metric: "bound.max_ratio_y".into(),
                agent: FLEET,
                n,
                missing: 0,
                stats,
            }],
        }
    }

    #[test]
    fn values_read_short() {
        assert_eq!(value_label(&json!(0.5)), "0.5");
        assert_eq!(value_label(&json!(2.0)), "2");
        assert_eq!(value_label(&json!(0.125)), "0.125");
        assert_eq!(value_label(&json!("hold")), "hold");
        assert_eq!(value_label(&json!({"type": "none"})), "none");
        assert_eq!(
            value_label(&json!({"type": "bernoulli", "p": 0.5})),
            "bernoulli(p=0.5)"
        );
    }

    /// A 2 controllers × 3 delays × 2 estimates grid: along the numeric axis with the most
    /// values, a column per controller, a curve per estimate, a row per metric and one for the
    /// bounds; each dot where its point's value is, and the curves in the order of delay.
    #[test]
    fn a_grid_is_drawn_along_its_longest_numeric_axis_faceted_by_controller() {
        let mut points = Vec::new();
        let mut i = 0;
        for c in ["proposed", "time_triggered"] {
            for d in [2.0, 0.0, 1.0] {
                for e in ["hold", "dead_reckoning"] {
                    let ratio = d + if e == "hold" { 10.0 } else { 0.0 };
                    points.push(point(
                        i,
                        json!({"controller": c, "delay": d, "estimate": e}),
                        ratio,
                        if d == 0.0 { 1.0 } else { 0.5 },
                    ));
                    i += 1;
                }
            }
        }
        let f = effects(&points, "t", &EffectsRequest::default()).unwrap();
        assert_eq!(f.grid, (2, 2));
        assert!(f.title.ends_with("effect of delay"));
        let p = &f.panels[0];
        assert_eq!(p.title, "controller = proposed");
        let ticks: Vec<&str> = p.categories.iter().map(|c| c.1.as_str()).collect();
        assert_eq!(ticks, ["0", "1", "2"]);
        // Two curves (hold, dead reckoning), each as bars, a line and dots.
        assert_eq!(p.series.len(), 6);
        let dots: Vec<&Vec<(f64, f64)>> = p
            .series
            .iter()
            .filter(|s| s.label.is_some())
            .map(|s| &s.points)
            .collect();
        let legend: Vec<&str> = p.series.iter().filter_map(|s| s.label.as_deref()).collect();
        assert_eq!(legend, ["estimate hold", "estimate dead_reckoning"]);
        // One legend, in the first panel.
        assert!(f.panels[1..]
            .iter()
            .all(|p| p.series.iter().all(|s| s.label.is_none())));
        // hold: ratio = delay + 10 at x = delay's index (dodged left), ascending.
        let ys: Vec<f64> = dots[0].iter().map(|d| d.1).collect();
        assert_eq!(ys, [10.0, 11.0, 12.0]);
        assert!(dots[0]
            .iter()
            .zip(0..)
            .all(|(d, k)| (d.0 - k as f64).abs() <= 0.125));
        // The bounds row in per cent.
        let bounds = &f.panels[2];
        let dots: Vec<f64> = bounds.series[2].points.iter().map(|d| d.1).collect();
        assert_eq!(dots, [100.0, 50.0, 50.0]);
        // Asked for explicitly: along the estimate, no facet named → still the controller.
        let f = effects(
            &points,
            "t",
            &EffectsRequest {
                along: Some("estimate".into()),
                ..EffectsRequest::default()
            },
        )
        .unwrap();
        assert_eq!(f.panels[0].categories.len(), 2);
        assert!(effects(
            &points,
            "t",
            &EffectsRequest {
                along: Some("no such axis".into()),
                ..EffectsRequest::default()
            }
        )
        .is_none());
    }
}
