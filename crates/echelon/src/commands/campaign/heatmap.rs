//! The heat map of `echelon campaign report`, for a grid with two varied axes (besides the
//! facet axis, the controller by default): one cell per pair of values, coloured by a fleet
//! metric's mean (or the share of runs holding every bound) and labelled with it, a column of
//! panels per facet value. The axes are those of the effects figure: x its `along` axis, y
//! the one its curves would be drawn for.

use super::effects::{figure_width, rows, ticks, value_label, EffectsRequest, Layout, Row};
use echelon_campaign::summary::PointStats;
use echelon_report::comparison::num;
use echelon_report::plot::{Figure, Label, Panel, Rgb, Style};

/// The colour map, low to high: viridis at five stops (perceptually uniform, legible in grey
/// and to most colour-blind readers), interpolated linearly between them.
const VIRIDIS: [(u8, u8, u8); 5] = [
    (68, 1, 84),
    (59, 82, 139),
    (33, 145, 140),
    (94, 201, 98),
    (253, 231, 37),
];

/// The colour of `t` in [0, 1] (clamped; NaN is the lowest).
fn colour(t: f64) -> Rgb {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let f = t * (VIRIDIS.len() - 1) as f64;
    let i = (f.floor() as usize).min(VIRIDIS.len() - 2);
    let w = f - i as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + w * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    Rgb(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The heat map, or `None` unless exactly two axes with two values or more vary besides the
/// facet axis.
pub fn heatmap(points: &[PointStats], name: &str, request: &EffectsRequest) -> Option<Figure> {
    let layout = Layout::new(points, request)?;
    let [other] = layout.others[..] else {
        return None;
    };
    // The first metric and the bounds: one colour scale per row.
    let mut rows = rows(points, request);
    if rows.len() > 2 {
        rows.drain(1..rows.len() - 1);
    }
    let facets = layout.facets();
    let cols = facets.len();
    let (x_ticks, numbered) = ticks(&layout, cols);
    let along = layout.along();
    let y_axis = &layout.axes[other];
    let y_ticks: Vec<(f64, String)> = y_axis
        .values
        .iter()
        .enumerate()
        .map(|(i, v)| (i as f64, value_label(v)))
        .collect();
    let mut panels = Vec::new();
    let mut logs = false;
    for row in &rows {
        // (facet column, x, y, value) of every cell.
        let cells: Vec<(usize, usize, usize, f64)> = points
            .iter()
            .filter_map(|p| {
                let col = match layout.facet {
                    Some(f) => facets
                        .iter()
                        .position(|v| *v == p.values.get(&layout.axes[f].name))?,
                    None => 0,
                };
                let x = along.index(p.values.get(&along.name)?)?;
                let y = y_axis.index(p.values.get(&y_axis.name)?)?;
                Some((col, x, y, row.of(p)?.0))
            })
            .collect();
        let (lo, hi) = match row {
            Row::BoundsHeld => (0.0, 100.0),
            Row::Metric(_) => cells
                .iter()
                .map(|c| c.3)
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                }),
        };
        // Positive values over more than two decades are coloured by their logarithm, so that
        // the small ones are told apart beside a few large ones.
        let log = lo > 0.0 && hi / lo > 100.0;
        logs |= log;
        let scale = |v: f64| if log { v.ln() } else { v };
        let (lo_s, hi_s) = (scale(lo), scale(hi));
        let span = if hi_s > lo_s { hi_s - lo_s } else { 1.0 };
        for (col, facet) in facets.iter().enumerate() {
            let title = layout.panel_title(*facet, || match row {
                Row::Metric(m) => format!("fleet {m} (mean)"),
                Row::BoundsHeld => "runs holding every bound [%]".into(),
            });
            let mut panel = Panel::new(
                title,
                along.name.clone(),
                format!("{} · {}", y_axis.name, short(row)),
                (-0.5, along.values.len() as f64 - 0.5),
                (-0.5, y_axis.values.len() as f64 - 0.5),
            );
            panel.categories = x_ticks.clone();
            panel.y_categories = y_ticks.clone();
            for &(_, x, y, v) in cells.iter().filter(|c| c.0 == col) {
                let t = (scale(v) - lo_s) / span;
                let (x, y) = (x as f64, y as f64);
                panel = panel.with(None, colour(t), Style::Cells(1.0, 1.0), vec![(x, y)]);
                panel.labels.push(Label {
                    x,
                    y,
                    text: match row {
                        Row::BoundsHeld => format!("{v:.0} %"),
                        Row::Metric(_) => num(v),
                    },
                    // Light text on the dark end of the map, dark on the light end.
                    color: if t < 0.6 {
                        Rgb(255, 255, 255)
                    } else {
                        Rgb(20, 20, 20)
                    },
                    centred: true,
                });
            }
            panels.push(panel);
        }
    }
    if panels.iter().all(|p| p.series.is_empty()) {
        return None;
    }
    let mut note = format!(
        "Each cell a design point's mean over its runs (the share of runs holding every bound in \
         the last row), coloured from dark (lowest of the row) to yellow (highest; 0 to 100 % \
         for the bounds){}; x {}, y {}",
        if logs {
            ", on a logarithmic scale where positive values span more than two decades"
        } else {
            ""
        },
        along.name,
        y_axis.name
    );
    if numbered {
        note.push_str(&format!("; {}: ", along.name));
        note.push_str(
            &x_ticks
                .iter()
                .zip(&along.values)
                .map(|((_, n), v)| format!("{n} = {}", value_label(v)))
                .collect::<Vec<_>>()
                .join(", "),
        );
    }
    note.push('.');
    Some(Figure {
        name: "campaign_heatmap".into(),
        title: format!("Campaign {name}: {} × {}", along.name, y_axis.name),
        size: (figure_width(cols), 420 * rows.len() as u32 + 80),
        grid: (rows.len(), cols),
        panels,
        note: Some(note),
    })
}

/// A row's short name for the y axis's description.
fn short(row: &Row) -> String {
    match row {
        Row::Metric(m) => m.clone(),
        Row::BoundsHeld => "bounds held".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_campaign::metrics::FLEET;
    use echelon_campaign::summary::{MetricStats, Rate};
    use serde_json::{json, Value};

    fn point(i: u64, values: Value, ratio: f64, held: u64) -> PointStats {
        let stats = echelon_campaign::stats::describe(&[ratio, ratio]);
        PointStats {
            point: i,
            values: values.as_object().unwrap().clone(),
            runs: 4,
            diverged: 0,
            invalid: 0,
            bounds_held: Rate::of(held, 4),
            completed: None,
            metrics: vec![MetricStats {
                metric: "bound.max_ratio_y".into(),
                agent: FLEET,
                n: 2,
                missing: 0,
                stats,
            }],
        }
    }

    #[test]
    fn the_colour_map_runs_from_its_first_stop_to_its_last() {
        let rgb = |(r, g, b): (u8, u8, u8)| Rgb(r, g, b);
        assert_eq!(colour(0.0), rgb(VIRIDIS[0]));
        assert_eq!(colour(1.0), rgb(VIRIDIS[4]));
        assert_eq!(colour(0.5), rgb(VIRIDIS[2]));
        assert_eq!(colour(-3.0), colour(0.0));
        assert_eq!(colour(f64::NAN), colour(0.0));
        assert_eq!(colour(7.0), colour(1.0));
    }

    /// 2 controllers × 3 effectiveness × 2 bias: a column per controller, a row for the metric
    /// and one for the bounds; every cell where its point is, labelled with its value, the
    /// row's lowest value darkest and its highest yellow.
    #[test]
    fn two_varied_axes_make_a_labelled_cell_per_point() {
        let mut points = Vec::new();
        let mut i = 0;
        for c in ["proposed", "time_triggered"] {
            for l in [1.0, 0.4, 0.1] {
                for b in [0.0, 2.0] {
                    let ratio = (1.0 - l) * 10.0 + b + if c == "proposed" { 0.0 } else { 0.5 };
                    points.push(point(
                        i,
                        json!({"controller": c, "effectiveness": l, "bias": b}),
                        ratio,
                        if l > 0.2 { 4 } else { 1 },
                    ));
                    i += 1;
                }
            }
        }
        let f = heatmap(&points, "t", &EffectsRequest::default()).unwrap();
        assert_eq!(f.grid, (2, 2));
        let p = &f.panels[0];
        assert_eq!(p.title, "controller = proposed");
        assert_eq!(p.series.len(), 6);
        let x: Vec<&str> = p.categories.iter().map(|c| c.1.as_str()).collect();
        assert_eq!(x, ["0.1", "0.4", "1"]);
        let y: Vec<&str> = p.y_categories.iter().map(|c| c.1.as_str()).collect();
        assert_eq!(y, ["0", "2"]);
        // The cell at effectiveness 0.1 (x 0), bias 2 (y 1): ratio 11; the row's highest is
        // time_triggered's 11.5 (yellow), its lowest proposed's 0 (dark), one scale per row.
        let label = p.labels.iter().find(|l| (l.x, l.y) == (0.0, 1.0)).unwrap();
        assert_eq!(label.text, "11.00");
        let top = f.panels[1]
            .series
            .iter()
            .zip(&f.panels[1].labels)
            .find(|(_, l)| l.text == "11.50")
            .unwrap();
        assert_eq!(top.0.color, colour(1.0));
        let bottom = p
            .series
            .iter()
            .zip(&p.labels)
            .find(|(_, l)| l.text == "0.000");
        assert_eq!(bottom.unwrap().0.color, colour(0.0));
        // The bounds row: 25 % at effectiveness 0.1, 100 % elsewhere.
        let bounds = &f.panels[2];
        let texts: Vec<&str> = bounds.labels.iter().map(|l| l.text.as_str()).collect();
        assert_eq!(texts.iter().filter(|t| **t == "25 %").count(), 2);
        assert_eq!(texts.iter().filter(|t| **t == "100 %").count(), 4);
        // Values from 0 (not positive): a linear scale, said nowhere in the note.
        assert!(!f.note.as_ref().unwrap().contains("logarithmic"));
        // Over four decades, all positive: the geometric middle is the middle colour.
        let spread: Vec<PointStats> = [0.01, 1.0, 100.0]
            .iter()
            .enumerate()
            .map(|(i, &r)| point(i as u64, json!({"gain": i, "delay": 0.0}), r, 4))
            .chain(
                [0.01, 1.0, 100.0]
                    .iter()
                    .enumerate()
                    .map(|(i, &r)| point(3 + i as u64, json!({"gain": i, "delay": 1.0}), r, 4)),
            )
            .collect();
        let g = heatmap(&spread, "t", &EffectsRequest::default()).unwrap();
        assert!(g.note.as_ref().unwrap().contains("logarithmic"));
        let middle = g.panels[0]
            .labels
            .iter()
            .position(|l| l.text == "1.000")
            .unwrap();
        assert_eq!(g.panels[0].series[middle].color, colour(0.5));
        // With a third varied axis there is no heat map.
        for p in &mut points {
            let seed = p.point % 2;
            p.values.insert("seed".into(), json!(seed));
        }
        assert!(heatmap(&points, "t", &EffectsRequest::default()).is_none());
    }
}
