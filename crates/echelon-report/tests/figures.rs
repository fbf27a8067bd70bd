//! The figures of one paper-faithful 100 s run: every one renders to a non-blank PNG and an
//! SVG with drawn elements, and the plotted data are the run's data (the ±b envelope is b(t)).

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use echelon_control::bound::PerformanceBound;
use echelon_report::collect::{Collected, SeriesCollector};
use echelon_report::figures::{self, Axis, Channel};
use echelon_report::plot::{self, Figure, Style};
use echelon_report::table2::paper_implied_counts;
use echelon_scenario::presets::apply_preset;
use echelon_scenario::scenario::Scenario;
use echelon_sim::engine::Simulation;
use echelon_sim::metrics::{MetricsObserver, Summary};
use std::sync::OnceLock;

struct Run {
    scenario: Scenario,
    data: Collected,
    summary: Summary,
}

fn run() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| {
        let mut scenario = Scenario::paper();
        apply_preset(&mut scenario, "paper_faithful").unwrap();
        apply_preset(&mut scenario, "calibrated_triggers").unwrap();
        scenario.validate().unwrap();
        let mut sim = Simulation::new(&scenario.clone().validated().unwrap()).unwrap();
        let mut collector = SeriesCollector::new(1);
        let mut metrics = MetricsObserver::new(&scenario);
        let status = sim.run(&mut [&mut collector, &mut metrics]);
        let summary = metrics.summary(&scenario, &status, &sim.trigger_stats());
        Run {
            scenario,
            data: collector.into_data(),
            summary,
        }
    })
}

fn bounds(s: &Scenario) -> (PerformanceBound, PerformanceBound) {
    let g = s.controller.guidance();
    (g.bound_x, g.bound_y)
}

/// Decodes a PNG and returns (width, height, RGB bytes).
fn decode(png_bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::Cursor::new(png_bytes));
    let mut reader = decoder.read_info().expect("a valid PNG header");
    let mut buf = vec![0; reader.output_buffer_size().expect("a sized image")];
    let info = reader.next_frame(&mut buf).expect("a decodable frame");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

#[test]
fn every_figure_renders_to_a_non_blank_png_and_a_drawn_svg() {
    let r = run();
    let options = figures::FigureOptions {
        config: "paper".into(),
        trap: true,
        fault_onset: Some(30.0),
        paper_counts: paper_implied_counts(100.0),
    };
    let figs = figures::paper_figures(&r.data, &options);
    // The fault-onset marker is on every time axis of Figs. 5–14, at t = 30 s.
    for f in figs
        .iter()
        .filter(|f| f.name != "fig03_trajectories" && f.name != "fig15_event_counts")
    {
        for p in &f.panels {
            if p.x_range.0 <= 30.0 {
                assert!(
                    p.labels
                        .iter()
                        .any(|l| l.x == 30.0 && l.text.contains("fault onset")),
                    "{}",
                    f.name
                );
            }
        }
    }
    let names: Vec<&str> = figs.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, echelon_report::figures::PAPER_FIGURES);
    for f in &figs {
        let out = plot::render(f).unwrap();
        let (w, h, rgb) = decode(&out.png);
        assert_eq!((w, h), f.size, "{}", f.name);
        // Not blank: a real share of the pixels is ink, there are several distinct colours
        // (lines, text anti-aliasing, bands), coloured (not grey) ink from the data series,
        // and the background still dominates. One pass over the pixels.
        let (mut ink, mut coloured) = (0usize, 0usize);
        let mut bins = vec![false; 4096];
        for p in rgb.chunks_exact(3) {
            let (r, g, b) = (p[0], p[1], p[2]);
            let (mx, mn) = (r.max(g).max(b), r.min(g).min(b));
            ink += usize::from(mn < 200);
            coloured += usize::from(mx - mn > 60);
            bins[(usize::from(r >> 4) << 8) | (usize::from(g >> 4) << 4) | usize::from(b >> 4)] =
                true;
        }
        let share = ink as f64 / (rgb.len() / 3) as f64;
        assert!(share > 0.01 && share < 0.6, "{}: ink share {share}", f.name);
        let colours = bins.iter().filter(|&&b| b).count();
        assert!(colours > 15, "{}: {colours} colour bins", f.name);
        assert!(coloured > 500, "{}: {coloured} coloured pixels", f.name);
        // The SVG draws the same figure: an svg root, lines or shapes, and text.
        assert!(out.svg.starts_with("<svg"), "{}", f.name);
        let shapes = out.svg.matches("<polyline").count()
            + out.svg.matches("<path").count()
            + out.svg.matches("<rect").count()
            + out.svg.matches("<polygon").count()
            + out.svg.matches("<circle").count();
        assert!(shapes > 20, "{}: {shapes} shapes", f.name);
        assert!(out.svg.matches("<text").count() > 10, "{}", f.name);
        assert!(
            out.svg.contains("time t [s]")
                || f.name == "fig03_trajectories"
                || f.name == "fig15_event_counts"
        );
    }
}

fn panel_series<'a>(f: &'a Figure, panel: usize, label_prefix: &str) -> &'a [(f64, f64)] {
    &f.panels[panel]
        .series
        .iter()
        .find(|s| {
            s.label
                .as_deref()
                .is_some_and(|l| l.starts_with(label_prefix))
        })
        .unwrap_or_else(|| panic!("{}: no series `{label_prefix}…` in panel {panel}", f.name))
        .points
}

#[test]
fn the_plotted_envelope_is_the_performance_bound() {
    let r = run();
    let (bx, by) = bounds(&r.scenario);
    for (axis, bound, sym) in [(Axis::X, bx, "e_x"), (Axis::Y, by, "e_y")] {
        let f = figures::fig_error(&r.data, axis, true, "paper");
        assert_eq!(f.panels.len(), 2 * r.data.followers().count());
        for (k, a) in r.data.followers().enumerate() {
            let left = 2 * k;
            let upper = panel_series(&f, left, "predefined bound ±");
            assert!(upper.len() > 100);
            for &(t, b) in upper {
                let want = bound.at(t).b;
                assert!(
                    (b - want).abs() <= 1e-12 * want,
                    "{sym} UAV{} t={t}: {b} vs {want}",
                    a.id
                );
            }
            // The lower dashed line is −b at the same instants, and the shaded band spans ±b.
            let p = &f.panels[left];
            let lower = &p
                .series
                .iter()
                .filter(|s| s.style == Style::Dashed(2))
                .nth(1)
                .unwrap()
                .points;
            for &(t, v) in lower {
                assert!((v + bound.at(t).b).abs() <= 1e-12 * bound.at(t).b);
            }
            let band = p
                .series
                .iter()
                .find(|s| matches!(s.style, Style::Band(_)))
                .unwrap();
            let Style::Band(up) = &band.style else {
                unreachable!()
            };
            for (&(t, lo), &hi) in band.points.iter().zip(up) {
                let b = bound.at(t).b;
                assert!((lo + b).abs() <= 1e-12 * b && (hi - b).abs() <= 1e-12 * b);
            }
            // The zoomed panel starts at 20 s and shows the same bound.
            let zoom = &f.panels[left + 1];
            assert_eq!(zoom.x_range.0, figures::ERROR_ZOOM_FROM);
            // The error line is the run's error at the plotted instants.
            let e = panel_series(&f, left, sym);
            let truth = if axis == Axis::X { &a.e_x } else { &a.e_y };
            for &(t, v) in e {
                let i = (t / r.data.h).round() as usize;
                assert_eq!(v, truth[i], "{sym} UAV{} at t = {t}", a.id);
            }
            // The trap lines are ±√2·b.
            let trap = panel_series(&f, left, "±√2");
            for &(t, v) in trap {
                let want = std::f64::consts::SQRT_2 * bound.at(t).b;
                assert!((v - want).abs() <= 1e-12 * want);
            }
        }
    }
}

#[test]
fn event_figures_show_every_event_of_the_summary() {
    let r = run();
    for (channel, fig) in [(Channel::Heading, 13), (Channel::Velocity, 14)] {
        let f = figures::fig_events(&r.data, channel, "paper");
        assert!(f.name.starts_with(&format!("fig{fig}")));
        for (panel, a) in f.panels.iter().zip(&r.summary.agents) {
            let ch = match channel {
                Channel::Heading => &a.events.heading,
                Channel::Velocity => &a.events.velocity,
            };
            let stems = &panel.series[0].points;
            // One stem per event after the first, with heights the inter-event times.
            assert_eq!(stems.len() as u64 + 1, ch.count);
            let mean = stems.iter().map(|p| p.1).sum::<f64>() / stems.len() as f64;
            assert!((mean - ch.mean.unwrap()).abs() < 1e-9);
            let max = stems.iter().map(|p| p.1).fold(0.0, f64::max);
            assert!((max - ch.max.unwrap()).abs() < 1e-9);
        }
    }
    let f = figures::fig15_event_counts(&r.data, &paper_implied_counts(100.0), "paper");
    let bars = &f.panels[0].series;
    for (k, a) in r.summary.agents.iter().enumerate() {
        assert_eq!(bars[0].points[k].1, a.events.heading.count as f64);
        assert_eq!(bars[1].points[k].1, a.events.velocity.count as f64);
        assert_eq!(bars[4].points[k].1, r.summary.steps as f64);
    }
}
