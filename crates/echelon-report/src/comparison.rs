//! Overlaid figures of labelled runs of one scenario on shared axes — the controllers of
//! `echelon compare` or the plants of `echelon fidelity`: trajectories as in the paper's
//! Figs. 3/4, path-frame errors against ±b(t), and event counts against time-triggered updates
//! as in Fig. 15. [`Overlay`] says what differs between the runs, for titles and notes.

use crate::collect::Collected;
use crate::figures::{fig03_trajectories, thin, MAX_POINTS};
use crate::plot::{Figure, LegendAt, Panel, Rgb, Style};

/// Colour of the k-th run (controller or plant) in comparison figures.
pub fn controller_color(k: usize) -> Rgb {
    const PALETTE: [Rgb; 8] = [
        Rgb(31, 119, 180),
        Rgb(110, 110, 110),
        Rgb(214, 39, 40),
        Rgb(44, 160, 44),
        Rgb(148, 103, 189),
        Rgb(255, 127, 14),
        Rgb(23, 190, 207),
        Rgb(140, 86, 75),
    ];
    PALETTE[k % PALETTE.len()]
}

/// About four significant digits, for people (tables of `compare` and `fidelity`).
pub fn num(x: f64) -> String {
    let a = x.abs();
    if !x.is_finite() {
        format!("{x}")
    } else if a >= 1000.0 {
        format!("{x:.0}")
    } else if a >= 100.0 {
        format!("{x:.1}")
    } else if a >= 10.0 {
        format!("{x:.2}")
    } else {
        format!("{x:.3}")
    }
}

/// What differs between the overlaid runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunKind {
    /// Several controllers on the identical scenario (`echelon compare`).
    Controller,
    /// The identical scenario and controller on several plants (`echelon fidelity`).
    Plant,
}

impl RunKind {
    /// The noun for one run: `controller` or `plant`.
    pub fn noun(self) -> &'static str {
        match self {
            RunKind::Controller => "controller",
            RunKind::Plant => "plant",
        }
    }
}

/// The context of an overlay: which scenario and what the runs vary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Overlay<'a> {
    /// Scenario name shown in the notes.
    pub scenario: &'a str,
    /// What differs between the runs.
    pub kind: RunKind,
}

impl<'a> Overlay<'a> {
    /// Controllers of `echelon compare` on `scenario`.
    pub fn controllers(scenario: &'a str) -> Self {
        Self {
            scenario,
            kind: RunKind::Controller,
        }
    }

    /// Plants of `echelon fidelity` flying `scenario`.
    pub fn plants(scenario: &'a str) -> Self {
        Self {
            scenario,
            kind: RunKind::Plant,
        }
    }

    /// The file stem of a figure: `controller` for a comparison of controllers (the names
    /// `echelon compare` has always written), `fidelity_<plant>` for one of plants.
    fn stem(&self, controller: &str, plant: &str) -> String {
        match self.kind {
            RunKind::Controller => controller.to_string(),
            RunKind::Plant => format!("fidelity_{plant}"),
        }
    }

    /// The line under every figure of the overlay.
    pub fn note(&self) -> Option<String> {
        let scenario = self.scenario;
        Some(match self.kind {
            RunKind::Controller => format!(
                "Echelon comparison, scenario `{scenario}`: every controller on the identical scenario; fixed_time_smc is the reconstructed [48]-type baseline (spec §17.2)."
            ),
            RunKind::Plant => format!(
                "Echelon fidelity gap, scenario `{scenario}`: the identical scenario and controller on each plant (point mass: §4.1; fixed wing: the 6-DOF aircraft behind its autopilot)."
            ),
        })
    }
}

/// Fig. 3/4 analogue: one trajectory panel per run (the whole run).
pub fn trajectories(runs: &[(&str, &Collected)], overlay: &Overlay<'_>) -> Figure {
    let panels: Vec<Panel> = runs
        .iter()
        .map(|(name, d)| {
            let mut p = fig03_trajectories(d, name).panels.swap_remove(0);
            p.title = name.to_string();
            p
        })
        .collect();
    let cols = if panels.len() > 1 { 2 } else { 1 };
    let rows = panels.len().div_ceil(cols).max(1);
    Figure {
        name: overlay.stem("fig04_trajectories", "trajectories"),
        title: format!(
            "Figs. 3/4 — formation trajectories per {}",
            overlay.kind.noun()
        ),
        size: (700 * cols as u32, 520 * rows as u32 + 80),
        grid: (rows, cols),
        panels,
        note: overlay.note(),
    }
}

/// Which path-frame error to overlay.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorAxis {
    /// Along-track e_x against b_x.
    X,
    /// Cross-track e_y against b_y.
    Y,
}

/// e_x or e_y of every run, one panel per follower, with the bound ±b(t) of the first.
pub fn errors(runs: &[(&str, &Collected)], axis: ErrorAxis, overlay: &Overlay<'_>) -> Figure {
    let (sym, stem) = match axis {
        ErrorAxis::X => ("e_x", overlay.stem("compare_x_error", "x_error")),
        ErrorAxis::Y => ("e_y", overlay.stem("compare_y_error", "y_error")),
    };
    let ids: Vec<usize> = runs
        .first()
        .map(|(_, d)| d.followers().map(|a| a.id).collect())
        .unwrap_or_default();
    let mut panels = Vec::new();
    for id in ids {
        let mut lim: f64 = 1.0;
        let mut t_end: f64 = 0.0;
        let mut p = Panel::new(
            format!("UAV{id}"),
            "time t [s]",
            format!("{sym} [m]"),
            (0.0, 1.0),
            (-1.0, 1.0),
        );
        for (k, (name, d)) in runs.iter().enumerate() {
            let Some(a) = d.followers().find(|a| a.id == id) else {
                continue;
            };
            let (e, b) = match axis {
                ErrorAxis::X => (&a.e_x, &a.b_x),
                ErrorAxis::Y => (&a.e_y, &a.b_y),
            };
            if k == 0 {
                p = p
                    .with(
                        Some("±b(t)"),
                        Rgb(0, 0, 0),
                        Style::Dashed(2),
                        thin(&a.t, b, MAX_POINTS),
                    )
                    .with(
                        None,
                        Rgb(0, 0, 0),
                        Style::Dashed(2),
                        thin(&a.t, &b.iter().map(|v| -v).collect::<Vec<_>>(), MAX_POINTS),
                    );
                lim = lim.max(b.first().copied().unwrap_or(1.0));
            }
            lim = lim.max(
                e.iter()
                    .fold(0.0, |m: f64, v| m.max(v.abs()))
                    .min(4.0 * lim),
            );
            t_end = t_end.max(a.t.last().copied().unwrap_or(0.0));
            p = p.with(
                Some(name),
                controller_color(k),
                Style::Line(2),
                thin(&a.t, e, MAX_POINTS),
            );
        }
        p.x_range = (0.0, t_end.max(1e-9));
        p.y_range = (-1.05 * lim, 1.05 * lim);
        p.legend = LegendAt::UpperRight;
        panels.push(p);
    }
    let rows = panels.len().max(1);
    Figure {
        name: stem,
        title: format!(
            "{sym} of each follower {} every {}, with ±b(t)",
            match overlay.kind {
                RunKind::Controller => "under",
                RunKind::Plant => "on",
            },
            overlay.kind.noun()
        ),
        size: (1400, 380 * rows as u32 + 80),
        grid: (rows, 1),
        panels,
        note: overlay.note(),
    }
}

/// Fig. 15 analogue: events of both channels (summed over followers) per run, beside the
/// time-triggered update count.
pub fn event_counts(runs: &[(&str, &Collected)], overlay: &Overlay<'_>) -> Figure {
    let w = 0.25;
    let mut heading = Vec::new();
    let mut velocity = Vec::new();
    let mut every = Vec::new();
    let mut top: f64 = 1.0;
    let mut p = Panel::new(
        "actuator updates summed over the followers",
        overlay.kind.noun(),
        "number of actuator updates",
        (0.4, runs.len() as f64 + 0.6),
        (0.0, 1.0),
    );
    for (k, (name, d)) in runs.iter().enumerate() {
        let x = k as f64 + 1.0;
        let (h, v, n) = d.followers().fold((0.0, 0.0, 0.0), |(h, v, n), a| {
            (
                h + a.yaw_event_times.len() as f64,
                v + a.thrust_event_times.len() as f64,
                n + d.driving_steps as f64,
            )
        });
        heading.push((x - w, h));
        velocity.push((x, v));
        every.push((x + w, n));
        top = top.max(n).max(h).max(v);
        p.categories.push((x, (*name).to_string()));
    }
    p = p
        .with(
            Some("heading loop (τ)"),
            Rgb(31, 119, 180),
            Style::Bars(w * 0.9),
            heading,
        )
        .with(
            Some("velocity loop (T)"),
            Rgb(230, 115, 0),
            Style::Bars(w * 0.9),
            velocity,
        )
        .with(
            Some("time-triggered: every step"),
            Rgb(150, 150, 150),
            Style::Bars(w * 0.9),
            every,
        );
    p.y_range = (0.0, 1.3 * top);
    p.legend = LegendAt::UpperLeft;
    Figure {
        name: overlay.stem("fig15_compare_events", "events"),
        title: format!("Fig. 15 — actuator updates per {}", overlay.kind.noun()),
        size: (1400, 700),
        grid: (1, 1),
        panels: vec![p],
        note: overlay.note(),
    }
}

/// Every comparison figure: trajectories, e_x and e_y against ±b, event counts.
pub fn comparison_figures(runs: &[(&str, &Collected)], overlay: &Overlay<'_>) -> Vec<Figure> {
    vec![
        trajectories(runs, overlay),
        errors(runs, ErrorAxis::X, overlay),
        errors(runs, ErrorAxis::Y, overlay),
        event_counts(runs, overlay),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collect::SeriesCollector;
    use crate::plot::render;
    use echelon_scenario::scenario::Scenario;
    use echelon_sim::engine::{Observer, Simulation};

    fn collect(s: &Scenario) -> Collected {
        let mut sim = Simulation::new(&s.clone().validated().unwrap()).unwrap();
        let mut c = SeriesCollector::new(5);
        let mut obs: [&mut dyn Observer; 1] = [&mut c];
        sim.run(&mut obs);
        c.into_data()
    }

    /// Two runs of the paper scenario (event-triggered and every-step updates) overlaid per
    /// controller and per plant: titles, stems and notes name the overlay, the e_y panel
    /// holds each run's own samples, the event bars count each run's updates, and every
    /// figure renders to a drawn PNG of its size and an SVG with lines.
    #[test]
    fn overlays_carry_each_runs_own_data_and_render() {
        let mut a = Scenario::paper();
        a.time.horizon = 5.0;
        let mut b = a.clone();
        b.trigger.yaw.policy = echelon_control::trigger::UpdatePolicy::EveryStep;
        b.trigger.thrust.policy = echelon_control::trigger::UpdatePolicy::EveryStep;
        let (da, db) = (collect(&a), collect(&b));
        let runs = [("event", &da), ("every", &db)];
        let figs = comparison_figures(&runs, &Overlay::controllers("test"));
        assert_eq!(figs.len(), 4);
        assert!(figs[0].title.ends_with("per controller"));
        assert!(figs[3]
            .note
            .as_deref()
            .unwrap()
            .contains("[48]-type baseline"));
        // The same overlay of plants says so, and keeps the data.
        let plants = comparison_figures(&runs, &Overlay::plants("test"));
        assert!(plants[0].title.ends_with("per plant"));
        let stems: Vec<&str> = plants.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(
            stems,
            [
                "fidelity_trajectories",
                "fidelity_x_error",
                "fidelity_y_error",
                "fidelity_events"
            ]
        );
        assert_eq!(figs[1].name, "compare_x_error");
        assert_eq!(plants[3].panels[0].x_label, "plant");
        assert!(plants[2].title.contains("on every plant"));
        assert!(plants[1].note.as_deref().unwrap().contains("fidelity gap"));
        assert_eq!(plants[2].panels, figs[2].panels);
        // The e_y overlay of UAV1 holds both runs' samples, labelled by run.
        let ey = &figs[2].panels[0];
        let ua = da.followers().next().unwrap();
        let line = ey.series_labelled("event").unwrap();
        assert_eq!(line.points, thin(&ua.t, &ua.e_y, MAX_POINTS));
        assert!(ey.series_labelled("every").is_some());
        // Event bars: the every-step run has exactly one update per step and follower.
        let bars = &figs[3].panels[0];
        let velocity = bars.series_labelled("velocity loop (T)").unwrap();
        let n = 3.0 * db.driving_steps as f64;
        assert_eq!(velocity.points[1].1, n);
        assert!(velocity.points[0].1 < n);
        // Each figure renders: a PNG that decodes to the figure's size with more than the
        // background in it, and an SVG with drawn lines. (Checked separately: the former
        // `png && path || polyline` passed on any SVG with a polyline, PNG or not.)
        for f in &figs {
            let r = render(f).unwrap();
            let mut reader = png::Decoder::new(std::io::Cursor::new(&r.png))
                .read_info()
                .unwrap_or_else(|e| panic!("{}: not a PNG ({e})", f.name));
            let mut rgb = vec![0; reader.output_buffer_size().unwrap()];
            let info = reader.next_frame(&mut rgb).unwrap();
            assert_eq!((info.width, info.height), f.size, "{}", f.name);
            rgb.truncate(info.buffer_size());
            let background = &rgb[..3];
            let drawn = rgb.chunks(3).filter(|px| *px != background).count();
            assert!(
                drawn > rgb.len() / 3 / 100,
                "{}: {drawn} pixels drawn",
                f.name
            );
            assert!(
                r.svg.contains("<path") || r.svg.contains("<polyline"),
                "{}: no line in the SVG",
                f.name
            );
        }
    }
}
