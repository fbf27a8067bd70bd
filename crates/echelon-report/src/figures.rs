//! The paper's figures (spec §16.5) built from a run's [`Collected`] series: Fig. 3 and
//! Figs. 5–15. Each function returns the figure as data; [`crate::plot::render`] draws it.
//!
//! File stems carry the paper's numbering (`fig05_x_error`); a configuration suffix is added
//! by the caller for runs other than the primary one.

use crate::collect::{AgentSeries, Collected};
use crate::plot::{Figure, Label, LegendAt, Panel, Rgb, Series, Style};

/// Colour of follower `id` (1-based); the leader/reference is black.
pub fn agent_color(id: usize) -> Rgb {
    match id {
        0 => Rgb(0, 0, 0),
        1 => Rgb(31, 119, 180),
        2 => Rgb(230, 115, 0),
        3 => Rgb(44, 160, 44),
        4 => Rgb(148, 103, 189),
        _ => Rgb(140, 86, 75),
    }
}

const BLACK: Rgb = Rgb(0, 0, 0);
const GREY: Rgb = Rgb(110, 110, 110);
const RED: Rgb = Rgb(200, 30, 30);
const PURPLE: Rgb = Rgb(120, 60, 170);
const TEAL: Rgb = Rgb(0, 140, 140);

/// Most points kept per plotted line; longer series are thinned keeping each bucket's
/// first, smallest, largest and last sample, so peaks survive.
pub const MAX_POINTS: usize = 2400;

/// Thins (t, y) to at most about `max` points by min/max bucketing; every returned point is
/// one of the input samples, in time order.
pub fn thin(t: &[f64], y: &[f64], max: usize) -> Vec<(f64, f64)> {
    let n = t.len().min(y.len());
    if n <= max || max < 8 {
        return t.iter().zip(y).map(|(&a, &b)| (a, b)).collect();
    }
    let buckets = max / 4;
    let size = n.div_ceil(buckets);
    let mut out = Vec::with_capacity(max + 4);
    let mut start = 0;
    while start < n {
        let end = (start + size).min(n);
        let (mut lo, mut hi) = (start, start);
        for i in start..end {
            if y[i] < y[lo] {
                lo = i;
            }
            if y[i] > y[hi] {
                hi = i;
            }
        }
        let mut idx = [start, lo, hi, end - 1];
        idx.sort_unstable();
        let mut prev = usize::MAX;
        for i in idx {
            if i != prev {
                out.push((t[i], y[i]));
                prev = i;
            }
        }
        start = end;
    }
    out
}

fn pairs(t: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    thin(t, y, MAX_POINTS)
}

/// Samples of `v` with t in \[t0, t1\].
fn window<'a>(t: &'a [f64], v: &'a [f64], t0: f64, t1: f64) -> impl Iterator<Item = f64> + 'a {
    t.iter()
        .zip(v)
        .filter(move |(&ti, _)| ti >= t0 && ti <= t1)
        .map(|(_, &x)| x)
        .filter(|x| x.is_finite())
}

/// \[min, max\] of the values widened by `pad` of the span (and never empty).
fn span(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    let w = (hi - lo).max(1e-9 * (1.0 + hi.abs()));
    if w < 1e-6 {
        return (lo - 0.5, hi + 0.5);
    }
    (lo - pad * w, hi + pad * w)
}

/// The \[q, 1 − q\] quantile range of the values widened by `pad` of its span.
fn quantile_span(values: impl Iterator<Item = f64>, q: f64, pad: f64) -> (f64, f64) {
    let mut v: Vec<f64> = values.collect();
    if v.is_empty() {
        return (-1.0, 1.0);
    }
    v.sort_by(f64::total_cmp);
    let at = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    span([at(q), at(1.0 - q)].into_iter(), pad)
}

fn symmetric(lim: f64) -> (f64, f64) {
    let l = if lim.is_finite() && lim > 0.0 {
        lim
    } else {
        1.0
    };
    (-l, l)
}

fn time_range(d: &Collected) -> (f64, f64) {
    let end = d.reference.t.last().copied().unwrap_or(1.0);
    (0.0, end.max(d.h))
}

fn uav(id: usize) -> String {
    format!("UAV{id}")
}

fn note(config: &str) -> Option<String> {
    Some(format!(
        "Echelon reproduction, configuration `{config}` — our simulation, not the paper's figure."
    ))
}

/// Fig. 3: trajectories with formation snapshots (leader to followers) at a few instants;
/// a second panel zooms on the first 25 s.
pub fn fig03_trajectories(d: &Collected, config: &str) -> Figure {
    let r = &d.reference;
    let (_, t_end) = time_range(d);
    let make = |title: &str, t1: f64, snaps: &[f64]| {
        let xs = d
            .followers()
            .flat_map(|a| window(&a.t, &a.x, 0.0, t1).collect::<Vec<_>>())
            .chain(window(&r.t, &r.x, 0.0, t1));
        let ys = d
            .followers()
            .flat_map(|a| window(&a.t, &a.y, 0.0, t1).collect::<Vec<_>>())
            .chain(window(&r.t, &r.y, 0.0, t1));
        let mut p = Panel::new(
            title,
            "y [m]  (horizontal: the path runs along +y)",
            "x [m]",
            span(ys, 0.03),
            span(xs, 0.12),
        );
        // Plotted as (y, x): horizontal axis y, vertical axis x.
        let upto = |t: &[f64], v: &[f64]| -> Vec<f64> { window(t, v, 0.0, t1).collect() };
        let ry = upto(&r.t, &r.y);
        let rx = upto(&r.t, &r.x);
        p = p.with(
            Some("leader (reference)"),
            BLACK,
            Style::Line(2),
            pairs(&ry, &rx),
        );
        for a in d.followers() {
            let ay = upto(&a.t, &a.y);
            let ax = upto(&a.t, &a.x);
            p = p.with(
                Some(&uav(a.id)),
                agent_color(a.id),
                Style::Line(2),
                pairs(&ay, &ax),
            );
        }
        for &ts in snaps {
            let Some(k) = r.t.iter().position(|&t| t >= ts - 1e-9) else {
                continue;
            };
            let leader = (r.y[k], r.x[k]);
            for a in d.followers() {
                if let Some(j) = a.t.iter().position(|&t| t >= ts - 1e-9) {
                    p = p.with(None, GREY, Style::Dashed(1), vec![leader, (a.y[j], a.x[j])]);
                    p = p.with(
                        None,
                        agent_color(a.id),
                        Style::Points(5),
                        vec![(a.y[j], a.x[j])],
                    );
                }
            }
            p = p.with(None, BLACK, Style::Points(5), vec![leader]);
            // Text is anchored at its top-left corner: lift it clear of the marker.
            let lift = 0.09 * (p.y_range.1 - p.y_range.0);
            p.labels.push(Label {
                x: leader.0,
                y: leader.1 + lift,
                text: format!("t = {ts:.0} s"),
                color: BLACK,
                centred: false,
            });
        }
        p.legend = LegendAt::LowerRight;
        p
    };
    let full_snaps: Vec<f64> = [0.0, 10.0, 30.0, 60.0, 100.0]
        .into_iter()
        .filter(|&s| s <= t_end + 1e-9)
        .collect();
    let zoom_end = t_end.min(25.0);
    let zoom_snaps: Vec<f64> = [0.0, 5.0, 10.0, 20.0]
        .into_iter()
        .filter(|&s| s <= zoom_end + 1e-9)
        .collect();
    Figure {
        name: "fig03_trajectories".into(),
        title: "Fig. 3 — formation trajectories (dashed: formation at the marked instants)".into(),
        size: (1400, 1100),
        grid: (2, 1),
        panels: vec![
            make(
                &format!("whole run, 0–{t_end:.0} s (axes unequally scaled)"),
                t_end,
                &full_snaps,
            ),
            make(&format!("first {zoom_end:.0} s"), zoom_end, &zoom_snaps),
        ],
        note: note(config),
    }
}

/// Which path-frame axis an error figure shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// Along-track e_x with b_x (Fig. 5).
    X,
    /// Cross-track e_y with b_y (Fig. 6).
    Y,
}

/// Start of the zoomed error panels \[s\].
pub const ERROR_ZOOM_FROM: f64 = 20.0;

/// Figs. 5 and 6: the error of each follower against its ±b(t) envelope, over the whole run
/// (left) and zoomed on t ≥ 20 s (right). With `trap`, the ±√2·b(t) lines where the
/// printed (paper-mode) law holds an error that has left its bound are drawn too.
pub fn fig_error(d: &Collected, axis: Axis, trap: bool, config: &str) -> Figure {
    let (t0, t1) = time_range(d);
    let (name, title, sym) = match axis {
        Axis::X => (
            "fig05_x_error",
            "Fig. 5 — along-track error e_x of each follower with its bound ±b_x(t)",
            "e_x",
        ),
        Axis::Y => (
            "fig06_y_error",
            "Fig. 6 — cross-track error e_y of each follower with its bound ±b_y(t)",
            "e_y",
        ),
    };
    let bsym = if axis == Axis::X { "b_x" } else { "b_y" };
    let mut panels = Vec::new();
    for a in d.followers() {
        let (e, b) = match axis {
            Axis::X => (&a.e_x, &a.b_x),
            Axis::Y => (&a.e_y, &a.b_y),
        };
        let neg: Vec<f64> = b.iter().map(|v| -v).collect();
        let trap_hi: Vec<f64> = b.iter().map(|v| v * std::f64::consts::SQRT_2).collect();
        let trap_lo: Vec<f64> = trap_hi.iter().map(|v| -v).collect();
        let build = |title: String, from: f64, y: (f64, f64), legend: bool| {
            let tt: Vec<f64> = window(&a.t, &a.t, from, t1).collect();
            let ee: Vec<f64> = window(&a.t, e, from, t1).collect();
            let bb: Vec<f64> = window(&a.t, b, from, t1).collect();
            let nn: Vec<f64> = window(&a.t, &neg, from, t1).collect();
            let band_lower = thin(&tt, &nn, MAX_POINTS);
            let band_upper: Vec<f64> = band_lower.iter().map(|p| -p.1).collect();
            let name = |s: String| legend.then_some(s);
            let mut p = Panel::new(title, "time t [s]", format!("{sym} [m]"), (from, t1), y);
            p.series.push(Series {
                label: None,
                color: GREY,
                style: Style::Band(band_upper),
                points: band_lower,
            });
            if trap {
                let th: Vec<f64> = window(&a.t, &trap_hi, from, t1).collect();
                let tl: Vec<f64> = window(&a.t, &trap_lo, from, t1).collect();
                p.series.push(Series {
                    label: name(format!("±√2·{bsym}: trap of the printed law (§7.6)")),
                    color: RED,
                    style: Style::Dashed(1),
                    points: pairs(&tt, &th),
                });
                p.series.push(Series {
                    label: None,
                    color: RED,
                    style: Style::Dashed(1),
                    points: pairs(&tt, &tl),
                });
            }
            p.series.push(Series {
                label: name(format!("predefined bound ±{bsym}(t)")),
                color: BLACK,
                style: Style::Dashed(2),
                points: pairs(&tt, &bb),
            });
            p.series.push(Series {
                label: None,
                color: BLACK,
                style: Style::Dashed(2),
                points: pairs(&tt, &nn),
            });
            p.series.push(Series {
                label: name(format!("{sym} of {}", uav(a.id))),
                color: agent_color(a.id),
                style: Style::Line(2),
                points: pairs(&tt, &ee),
            });
            p.legend = LegendAt::UpperRight;
            p
        };
        let full_lim = window(&a.t, e, t0, t1)
            .map(f64::abs)
            .chain(window(&a.t, b, t0, t1))
            .fold(0.0, f64::max)
            * 1.08;
        let zoom_lim = window(&a.t, e, ERROR_ZOOM_FROM, t1)
            .map(f64::abs)
            .chain(window(&a.t, b, ERROR_ZOOM_FROM, t1))
            .fold(0.0, f64::max)
            * 1.6;
        panels.push(build(
            format!("{} — whole run", uav(a.id)),
            t0,
            symmetric(full_lim),
            true,
        ));
        if t1 > ERROR_ZOOM_FROM {
            panels.push(build(
                format!("{} — zoom, t ≥ {ERROR_ZOOM_FROM:.0} s", uav(a.id)),
                ERROR_ZOOM_FROM,
                symmetric(zoom_lim),
                false,
            ));
        } else {
            panels.push(build(
                format!("{} — (run shorter than the zoom)", uav(a.id)),
                t0,
                symmetric(full_lim),
                false,
            ));
        }
    }
    let rows = panels.len() / 2;
    Figure {
        name: name.into(),
        title: title.into(),
        size: (1400, 330 * rows.max(1) as u32 + 90),
        grid: (rows.max(1), 2),
        panels,
        note: note(config),
    }
}

/// Fig. 7: speed of each follower against the leader's speed; whole run and first 30 s.
pub fn fig07_speed(d: &Collected, config: &str) -> Figure {
    let (t0, t1) = time_range(d);
    let r = &d.reference;
    let build = |title: &str, a: f64, b: f64, y: (f64, f64)| {
        let mut p = Panel::new(title, "time t [s]", "speed u [m/s]", (a, b), y);
        for f in d.followers() {
            let ft: Vec<f64> = window(&f.t, &f.t, a, b).collect();
            let fu: Vec<f64> = window(&f.t, &f.u, a, b).collect();
            p = p.with(
                Some(&uav(f.id)),
                agent_color(f.id),
                Style::Line(2),
                pairs(&ft, &fu),
            );
        }
        // The leader on top, so it stays visible where the followers track it.
        let rt: Vec<f64> = window(&r.t, &r.t, a, b).collect();
        let rv: Vec<f64> = window(&r.t, &r.speed, a, b).collect();
        p.with(
            Some("leader speed V_0"),
            BLACK,
            Style::Dashed(2),
            pairs(&rt, &rv),
        )
    };
    let all = d
        .followers()
        .flat_map(|f| window(&f.t, &f.u, t0, t1).collect::<Vec<_>>())
        .chain(window(&r.t, &r.speed, t0, t1));
    let zoom_end = t1.min(30.0);
    let steady = d
        .followers()
        .flat_map(|f| window(&f.t, &f.u, zoom_end.min(t1 * 0.5), t1).collect::<Vec<_>>())
        .chain(window(&r.t, &r.speed, t0, t1));
    let lim = span(steady, 0.6);
    Figure {
        name: "fig07_speed".into(),
        title: "Fig. 7 — follower speeds and the leader's speed".into(),
        size: (1400, 900),
        grid: (2, 1),
        panels: vec![
            build("whole run", t0, t1, span(all, 0.05)),
            build(
                &format!(
                    "y axis zoomed on the leader's speed band (t ≥ {:.0} s range)",
                    zoom_end.min(t1 * 0.5)
                ),
                t0,
                t1,
                lim,
            ),
        ],
        note: note(config),
    }
}

/// Fig. 8: heading of each follower against the leader's course \[deg\].
pub fn fig08_heading(d: &Collected, config: &str) -> Figure {
    let (t0, t1) = time_range(d);
    let r = &d.reference;
    let deg = |v: &[f64]| -> Vec<f64> { v.iter().map(|x| x.to_degrees()).collect() };
    let rc = deg(&r.course);
    let build = |title: &str, a: f64, b: f64, y: (f64, f64)| {
        let mut p = Panel::new(title, "time t [s]", "heading ψ [deg]", (a, b), y);
        for f in d.followers() {
            let fp = deg(&f.psi);
            let ft: Vec<f64> = window(&f.t, &f.t, a, b).collect();
            let fv: Vec<f64> = window(&f.t, &fp, a, b).collect();
            p = p.with(
                Some(&uav(f.id)),
                agent_color(f.id),
                Style::Line(2),
                pairs(&ft, &fv),
            );
        }
        let rt: Vec<f64> = window(&r.t, &r.t, a, b).collect();
        let rv: Vec<f64> = window(&r.t, &rc, a, b).collect();
        p.with(
            Some("leader course ψ_0"),
            BLACK,
            Style::Dashed(2),
            pairs(&rt, &rv),
        )
    };
    let all: Vec<f64> = d
        .followers()
        .flat_map(|f| {
            window(&f.t, &f.psi, t0, t1)
                .map(f64::to_degrees)
                .collect::<Vec<_>>()
        })
        .chain(rc.iter().copied())
        .collect();
    let lim = span(rc.iter().copied(), 0.5);
    Figure {
        name: "fig08_heading".into(),
        title: "Fig. 8 — follower headings and the leader's course".into(),
        size: (1400, 900),
        grid: (2, 1),
        panels: vec![
            build("whole run", t0, t1, span(all.into_iter(), 0.05)),
            build("y axis zoomed on the leader's course band", t0, t1, lim),
        ],
        note: note(config),
    }
}

/// Which input channel a disturbance, actuator or event figure shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// Thrust T, the paper's "velocity" loop.
    Velocity,
    /// Yaw moment τ, the paper's "heading" loop.
    Heading,
}

/// Start of the window used to choose the zoomed y ranges of Figs. 9–12 \[s\] (after the
/// start-up transient, so the steady behaviour is readable).
pub const INPUT_ZOOM_FROM: f64 = 20.0;

/// Figs. 9 and 10: the controller's total estimate d̂ + ÂᵀS (and its parts) against the true
/// lumped disturbance ϑ of each follower; the y axis is fitted to t ≥ 20 s.
pub fn fig_estimate(d: &Collected, channel: Channel, config: &str) -> Figure {
    let (t0, t1) = time_range(d);
    let (name, title, unit, sym) = match channel {
        Channel::Velocity => (
            "fig09_velocity_estimate",
            "Fig. 9 — velocity loop: the controller's estimate against the true lumped disturbance ϑ_T",
            "m/s²",
            ("ϑ_T", "d-hat_u", "Â_uᵀS_u"),
        ),
        Channel::Heading => (
            "fig10_yaw_estimate",
            "Fig. 10 — yaw loop: the controller's estimate against the true lumped disturbance ϑ_τ",
            "rad/s²",
            ("ϑ_τ", "d-hat_r", "Â_rᵀS_r"),
        ),
    };
    let mut panels = Vec::new();
    for a in d.followers() {
        let (truth, est, dh, nn) = match channel {
            Channel::Velocity => (&a.lumped_thrust, a.thrust_estimate(), &a.d_hat_u, &a.nn_u),
            Channel::Heading => (&a.lumped_torque, a.torque_estimate(), &a.d_hat_r, &a.nn_r),
        };
        let from = INPUT_ZOOM_FROM.min(t1 * 0.5);
        let y = quantile_span(
            window(&a.t, truth, from, t1).chain(window(&a.t, &est, from, t1)),
            0.002,
            0.25,
        );
        // The first panel carries the legend (the others mean the same), with headroom for it.
        let first = panels.is_empty();
        let y = if first {
            (y.0, y.1 + 1.0 * (y.1 - y.0))
        } else {
            y
        };
        let name_if = |s: String| first.then_some(s);
        let mut p = Panel::new(
            format!(
                "{} (y axis fitted to t ≥ {from:.0} s; the start-up transient is off scale)",
                uav(a.id)
            ),
            "time t [s]",
            format!("disturbance [{unit}]"),
            (t0, t1),
            y,
        );
        for (label, color, style, values) in [
            (
                format!("true lumped disturbance {}", sym.0),
                BLACK,
                Style::Line(2),
                truth.as_slice(),
            ),
            (
                format!("total estimate {} + {}", sym.1, sym.2),
                RED,
                Style::Line(2),
                est.as_slice(),
            ),
            (
                format!("adaptive part {}", sym.1),
                TEAL,
                Style::Dashed(1),
                dh.as_slice(),
            ),
            (
                format!("RBF network part {}", sym.2),
                PURPLE,
                Style::Dashed(1),
                nn.as_slice(),
            ),
        ] {
            p.series.push(Series {
                label: name_if(label),
                color,
                style,
                points: pairs(&a.t, values),
            });
        }
        p.legend = LegendAt::UpperRight;
        panels.push(p);
    }
    let rows = panels.len().max(1);
    Figure {
        name: name.into(),
        title: title.into(),
        size: (1400, 300 * rows as u32 + 90),
        grid: (rows, 1),
        panels,
        note: note(config),
    }
}

/// Figs. 11 and 12: applied thrust and yaw moment (held command after the fault) of each
/// follower; whole range (top) and y fitted to t ≥ 20 s (bottom).
pub fn fig_actuator(d: &Collected, channel: Channel, config: &str) -> Figure {
    let (t0, t1) = time_range(d);
    let (name, title, ylab) = match channel {
        Channel::Velocity => (
            "fig11_thrust",
            "Fig. 11 — applied thrust T of the followers (event-held command after the actuator fault)",
            "thrust T [m/s²]",
        ),
        Channel::Heading => (
            "fig12_torque",
            "Fig. 12 — applied yaw moment τ of the followers (event-held command after the actuator fault)",
            "yaw moment τ [rad/s²]",
        ),
    };
    let values = |a: &AgentSeries| -> Vec<f64> {
        match channel {
            Channel::Velocity => a.thrust.clone(),
            Channel::Heading => a.torque.clone(),
        }
    };
    let from = INPUT_ZOOM_FROM.min(t1 * 0.5);
    let build = |title: String, y: (f64, f64)| {
        let mut p = Panel::new(title, "time t [s]", ylab, (t0, t1), y);
        for a in d.followers() {
            p = p.with(
                Some(&uav(a.id)),
                agent_color(a.id),
                Style::Line(1),
                pairs(&a.t, &values(a)),
            );
        }
        p
    };
    let all = d
        .followers()
        .flat_map(|a| window(&a.t, &values(a), t0, t1).collect::<Vec<_>>());
    let late = d
        .followers()
        .flat_map(|a| window(&a.t, &values(a), from, t1).collect::<Vec<_>>());
    Figure {
        name: name.into(),
        title: title.into(),
        size: (1400, 900),
        grid: (2, 1),
        panels: vec![
            build("whole range".into(), span(all, 0.05)),
            build(
                format!("y axis fitted to t ≥ {from:.0} s (0.2–99.8 % quantiles; start-up peaks off scale)"),
                quantile_span(late, 0.002, 0.15),
            ),
        ],
        note: note(config),
    }
}

/// Inter-event times at each event instant (the first event has none): (t_k, t_k − t_{k−1}).
pub fn inter_event_points(times: &[f64]) -> Vec<(f64, f64)> {
    times.windows(2).map(|w| (w[1], w[1] - w[0])).collect()
}

/// Figs. 13 and 14: event instants of each follower's heading or velocity loop, drawn as
/// stems whose height is the interval since the previous event.
pub fn fig_events(d: &Collected, channel: Channel, config: &str) -> Figure {
    let (t0, t1) = time_range(d);
    let (name, title) = match channel {
        Channel::Heading => (
            "fig13_heading_events",
            "Fig. 13 — event instants of the heading (yaw-moment τ) loop; stem height = inter-event time",
        ),
        Channel::Velocity => (
            "fig14_velocity_events",
            "Fig. 14 — event instants of the velocity (thrust T) loop; stem height = inter-event time",
        ),
    };
    let mut panels = Vec::new();
    for a in d.followers() {
        let times = match channel {
            Channel::Heading => &a.yaw_event_times,
            Channel::Velocity => &a.thrust_event_times,
        };
        let pts = inter_event_points(times);
        let top = pts.iter().map(|p| p.1).fold(d.h, f64::max) * 1.12;
        let mean = if times.len() >= 2 {
            (times[times.len() - 1] - times[0]) / (times.len() - 1) as f64
        } else {
            f64::NAN
        };
        let mut p = Panel::new(
            format!(
                "{}: {} events in {} steps, mean interval {:.3} s",
                uav(a.id),
                times.len(),
                d.driving_steps,
                mean
            ),
            "time t [s]",
            "inter-event time [s]",
            (t0, t1),
            (0.0, top),
        )
        .with(None, agent_color(a.id), Style::Stems, pts);
        p.legend = LegendAt::UpperRight;
        panels.push(p);
    }
    let rows = panels.len().max(1);
    Figure {
        name: name.into(),
        title: title.into(),
        size: (1400, 280 * rows as u32 + 90),
        grid: (rows, 1),
        panels,
        note: note(config),
    }
}

/// Fig. 15: event counts of both loops of each follower beside the time-triggered update
/// count, and the counts implied by the paper's Table 2 averages (N ≈ T_end / avg, §16.2).
pub fn fig15_event_counts(d: &Collected, paper_implied: &[[f64; 2]], config: &str) -> Figure {
    let followers: Vec<&AgentSeries> = d.followers().collect();
    let steps = d.driving_steps as f64;
    let w = 0.17;
    let mut p = Panel::new(
        "events per follower and loop (numbers above the bars)",
        "follower",
        "number of actuator updates",
        (0.4, followers.len() as f64 + 0.6),
        (0.0, steps * 1.12),
    );
    let mut heading = Vec::new();
    let mut velocity = Vec::new();
    let mut ph = Vec::new();
    let mut pv = Vec::new();
    let mut time = Vec::new();
    for (i, a) in followers.iter().enumerate() {
        let x = i as f64 + 1.0;
        let (h, v) = (
            a.yaw_event_times.len() as f64,
            a.thrust_event_times.len() as f64,
        );
        heading.push((x - 2.0 * w, h));
        velocity.push((x - w, v));
        if let Some(pi) = paper_implied.get(a.id.wrapping_sub(1)) {
            ph.push((x, pi[0]));
            pv.push((x + w, pi[1]));
        }
        time.push((x + 2.0 * w, steps));
        p.categories.push((x, uav(a.id)));
        for (bx, val) in [(x - 2.0 * w, h), (x - w, v), (x + 2.0 * w, steps)] {
            p.labels.push(Label {
                x: bx - w * 0.45,
                y: val + steps * 0.035,
                text: format!("{val:.0}"),
                color: BLACK,
                centred: false,
            });
        }
        if let Some(pi) = paper_implied.get(a.id.wrapping_sub(1)) {
            for (bx, val) in [(x, pi[0]), (x + w, pi[1])] {
                p.labels.push(Label {
                    x: bx - w * 0.45,
                    y: val + steps * 0.035,
                    text: format!("{val:.0}"),
                    color: GREY,
                    centred: false,
                });
            }
        }
    }
    p = p
        .with(
            Some("heading loop (ours)"),
            Rgb(31, 119, 180),
            Style::Bars(w * 0.9),
            heading,
        )
        .with(
            Some("velocity loop (ours)"),
            Rgb(230, 115, 0),
            Style::Bars(w * 0.9),
            velocity,
        )
        .with(
            Some("heading, paper (T_end / Table 2 avg)"),
            Rgb(150, 190, 225),
            Style::Bars(w * 0.9),
            ph,
        )
        .with(
            Some("velocity, paper (T_end / Table 2 avg)"),
            Rgb(245, 190, 130),
            Style::Bars(w * 0.9),
            pv,
        )
        .with(
            Some("time-triggered: every step"),
            Rgb(150, 150, 150),
            Style::Bars(w * 0.9),
            time,
        );
    p.legend = LegendAt::UpperLeft;
    p.y_range.1 = steps * 1.35;
    Figure {
        name: "fig15_event_counts".into(),
        title: "Fig. 15 — event-triggered actuator updates against time-triggered updates".into(),
        size: (1200, 760),
        grid: (1, 1),
        panels: vec![p],
        note: note(config),
    }
}

/// File stems of the paper-equivalent figures that [`paper_figures`] draws, in order.
pub const PAPER_FIGURES: [&str; 12] = [
    "fig03_trajectories",
    "fig05_x_error",
    "fig06_y_error",
    "fig07_speed",
    "fig08_heading",
    "fig09_velocity_estimate",
    "fig10_yaw_estimate",
    "fig11_thrust",
    "fig12_torque",
    "fig13_heading_events",
    "fig14_velocity_events",
    "fig15_event_counts",
];

/// How a run's figures are drawn.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FigureOptions {
    /// Configuration label shown under every figure.
    pub config: String,
    /// Draw the ±√2·b lines of the paper-mode guidance in Figs. 5–6.
    pub trap: bool,
    /// Mark the actuator-fault onset \[s\] on the time axes (when it is after t = 0).
    pub fault_onset: Option<f64>,
    /// The paper's implied event counts per follower \[heading, velocity\] for Fig. 15.
    pub paper_counts: Vec<[f64; 2]>,
}

/// Adds a dashed vertical line at `t` with `text` to every time-axis panel of `fig`.
pub fn mark_time(fig: &mut Figure, t: f64, text: &str) {
    for p in &mut fig.panels {
        if !p.x_label.starts_with("time") || t < p.x_range.0 || t > p.x_range.1 {
            continue;
        }
        let (y0, y1) = p.y_range;
        p.series.push(Series {
            label: None,
            color: PURPLE,
            style: Style::Dashed(1),
            points: vec![(t, y0), (t, y1)],
        });
        p.labels.push(Label {
            x: t,
            y: y1 - 0.02 * (y1 - y0),
            text: format!(" {text}"),
            color: PURPLE,
            centred: false,
        });
    }
}

/// Every figure of the paper we reproduce (Figs. 3, 5–15), for one run.
pub fn paper_figures(d: &Collected, o: &FigureOptions) -> Vec<Figure> {
    let c = o.config.as_str();
    let mut figs = vec![
        fig03_trajectories(d, c),
        fig_error(d, Axis::X, o.trap, c),
        fig_error(d, Axis::Y, o.trap, c),
        fig07_speed(d, c),
        fig08_heading(d, c),
        fig_estimate(d, Channel::Velocity, c),
        fig_estimate(d, Channel::Heading, c),
        fig_actuator(d, Channel::Velocity, c),
        fig_actuator(d, Channel::Heading, c),
        fig_events(d, Channel::Heading, c),
        fig_events(d, Channel::Velocity, c),
        fig15_event_counts(d, &o.paper_counts, c),
    ];
    if let Some(t) = o.fault_onset.filter(|&t| t > 0.0) {
        for f in figs.iter_mut().filter(|f| f.name != "fig03_trajectories") {
            mark_time(f, t, &format!("fault onset t_f = {t:.0} s"));
        }
    }
    figs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_extremes_and_order() {
        let t: Vec<f64> = (0..10_000).map(|k| k as f64 * 0.01).collect();
        let mut y: Vec<f64> = t.iter().map(|x| x.sin()).collect();
        y[5_000] = 50.0; // a one-sample spike must survive
        y[7_777] = -40.0;
        let p = thin(&t, &y, 1000);
        assert!(p.len() <= 1004, "{} points", p.len());
        assert!(p.iter().any(|q| q.1 == 50.0));
        assert!(p.iter().any(|q| q.1 == -40.0));
        assert!(p.windows(2).all(|w| w[0].0 < w[1].0));
        assert_eq!(p.first().unwrap().0, 0.0);
        assert_eq!(p.last().unwrap().0, t[9_999]);
        // Every point is an input sample.
        for q in &p {
            let k = (q.0 / 0.01).round() as usize;
            assert_eq!(q.1, y[k]);
        }
    }

    #[test]
    fn inter_event_points_are_gaps_at_event_times() {
        let p = inter_event_points(&[0.0, 0.01, 0.05, 1.0]);
        assert_eq!(p.len(), 3);
        assert_eq!(p[1].0, 0.05);
        assert!((p[1].1 - 0.04).abs() < 1e-15);
        assert!((p[2].1 - 0.95).abs() < 1e-15);
    }
}
