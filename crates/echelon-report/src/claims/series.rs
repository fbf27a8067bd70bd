//! What the time series of a run say about each follower, beyond summary.json: the inputs of
//! the claims that summary.json cannot decide (actuator stability, event density, estimation,
//! start-up distances and speeds).

use crate::collect::{AgentSeries, Collected};
use echelon_control::math::wrap_angle;
use serde::Serialize;

/// Start of the window of the estimation check \[s\].
pub const ESTIMATE_FROM: f64 = 20.0;

/// Length of the start-up window of the peak speed \[s\] (`peak_speed_first_10s`).
pub const PEAK_SPEED_WINDOW: f64 = 10.0;

/// An applied input is stable from the last time its magnitude exceeds this multiple of its
/// largest magnitude over the second half of the run.
pub const STABLE_FACTOR: f64 = 2.0;

/// Length of the sliding window of the event-density rule \[s\].
pub const DENSITY_WINDOW: f64 = 4.0;

/// Step by which the event-density window slides \[s\].
pub const DENSITY_STEP: f64 = 0.5;

/// The dense start ends at the first window whose event rate is at most this multiple of the
/// mean rate of the second half of the run.
pub const DENSITY_FACTOR: f64 = 2.0;

/// Span of the early event rate of `*_early_late` \[s\] (from t = 0).
pub const EARLY_SPAN: f64 = 5.0;

/// What the time series say about one follower, beyond summary.json.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FollowerSeriesMetrics {
    /// Vertex id.
    pub id: usize,
    /// Distance to the slot at t = 0 \[m\].
    pub initial_distance: f64,
    /// Speed u at t = 0 \[m/s\].
    pub initial_speed: f64,
    /// Speed of the desired point at t = 0 (the leader's, for a follower of the leader) \[m/s\].
    pub initial_target_speed: f64,
    /// Heading at t = 0 against the desired point's course, wrap(ψ − ψ_ij,d) \[rad\].
    pub initial_course_offset: f64,
    /// max(|e_x|/b_x, |e_y|/b_y) at t = 0: at least 1 when the follower starts outside its bound.
    pub initial_bound_ratio: f64,
    /// Largest speed over the first 10 s ([`PEAK_SPEED_WINDOW`]) \[m/s\].
    pub peak_speed_first_10s: f64,
    /// Time from which the applied thrust is stable \[s\] ([`STABLE_FACTOR`]).
    pub thrust_stable: f64,
    /// Time from which the applied yaw moment is stable \[s\].
    pub torque_stable: f64,
    /// Time the heading-loop event density drops \[s\] (the end of the dense start,
    /// [`DENSITY_WINDOW`], [`DENSITY_STEP`], [`DENSITY_FACTOR`]).
    pub heading_density_drop: f64,
    /// Time the velocity-loop event density drops \[s\].
    pub velocity_density_drop: f64,
    /// Event rate over the first 5 s ([`EARLY_SPAN`]) / over the second half, heading loop.
    pub heading_early_late: f64,
    /// Same, velocity loop.
    pub velocity_early_late: f64,
    /// R² of the thrust-channel estimate over t ≥ 20 s.
    pub thrust_estimate_r2: f64,
    /// R² of the yaw-channel estimate over t ≥ 20 s.
    pub torque_estimate_r2: f64,
    /// b_x at the last sample \[m\].
    pub final_b_x: f64,
    /// b_y at the last sample \[m\].
    pub final_b_y: f64,
}

fn stable_from(t: &[f64], v: &[f64]) -> f64 {
    let Some(&end) = t.last() else { return 0.0 };
    let band = t
        .iter()
        .zip(v)
        .filter(|(&ti, _)| ti >= end / 2.0)
        .map(|(_, x)| x.abs())
        .fold(0.0, f64::max);
    let mut last = None;
    for (i, x) in v.iter().enumerate() {
        if x.abs() > STABLE_FACTOR * band {
            last = Some(i);
        }
    }
    match last {
        Some(i) => t.get(i + 1).copied().unwrap_or(end),
        None => 0.0,
    }
}

/// (drop time, early/late rate ratio) of an event list over a run of length `end`: the drop
/// time is the start of the first 4 s window (sliding by 0.5 s) whose event rate is at most
/// twice the mean rate of the second half, i.e. the end of the dense start; later bursts do not
/// count. The run's end if the rate never falls so low. The ratio is the event rate over the
/// first 5 s over that of the second half.
fn density_drop(events: &[f64], end: f64) -> (f64, f64) {
    if end <= 0.0 {
        return (0.0, f64::NAN);
    }
    let late_n = events.iter().filter(|&&t| t >= end / 2.0).count() as f64;
    let late_rate = late_n / (end / 2.0);
    let early_span = end.min(EARLY_SPAN);
    let early_rate = events.iter().filter(|&&t| t < early_span).count() as f64 / early_span;
    let w = DENSITY_WINDOW.min(end);
    let mut drop = end;
    let mut k = 0usize;
    loop {
        let start = DENSITY_STEP * k as f64;
        if start + w > end + 1e-9 {
            break;
        }
        let n = events
            .iter()
            .filter(|&&t| t >= start && t < start + w)
            .count() as f64;
        if n / w <= DENSITY_FACTOR * late_rate {
            drop = start;
            break;
        }
        k += 1;
    }
    let ratio = if late_rate > 0.0 {
        early_rate / late_rate
    } else {
        f64::INFINITY
    };
    (drop, ratio)
}

/// R² of `estimate` against `truth` over t ≥ `from`.
pub fn r_squared(t: &[f64], truth: &[f64], estimate: &[f64], from: f64) -> f64 {
    let pairs: Vec<(f64, f64)> = t
        .iter()
        .zip(truth.iter().zip(estimate))
        .filter(|(&ti, _)| ti >= from)
        .map(|(_, (&a, &b))| (a, b))
        .collect();
    if pairs.is_empty() {
        return f64::NAN;
    }
    let mean = pairs.iter().map(|p| p.0).sum::<f64>() / pairs.len() as f64;
    let ss_res: f64 = pairs.iter().map(|p| (p.0 - p.1).powi(2)).sum();
    let ss_tot: f64 = pairs.iter().map(|p| (p.0 - mean).powi(2)).sum();
    if ss_tot == 0.0 {
        return if ss_res == 0.0 {
            1.0
        } else {
            f64::NEG_INFINITY
        };
    }
    1.0 - ss_res / ss_tot
}

fn follower_metrics(a: &AgentSeries, end: f64) -> FollowerSeriesMetrics {
    let initial_distance = match (a.x.first(), a.x_d.first(), a.y.first(), a.y_d.first()) {
        (Some(x), Some(xd), Some(y), Some(yd)) => (x - xd).hypot(y - yd),
        _ => f64::NAN,
    };
    let peak_speed_first_10s =
        a.t.iter()
            .zip(&a.u)
            .filter(|(&t, _)| t <= PEAK_SPEED_WINDOW)
            .map(|(_, &u)| u)
            .fold(f64::NEG_INFINITY, f64::max);
    let first = |v: &[f64]| v.first().copied().unwrap_or(f64::NAN);
    let initial_bound_ratio =
        (first(&a.e_x).abs() / first(&a.b_x)).max(first(&a.e_y).abs() / first(&a.b_y));
    let (hd, he) = density_drop(&a.yaw_event_times, end);
    let (vd, ve) = density_drop(&a.thrust_event_times, end);
    FollowerSeriesMetrics {
        id: a.id,
        initial_distance,
        initial_speed: first(&a.u),
        initial_target_speed: first(&a.speed_d),
        initial_course_offset: wrap_angle(first(&a.psi) - first(&a.course)),
        initial_bound_ratio,
        peak_speed_first_10s,
        thrust_stable: stable_from(&a.t, &a.thrust),
        torque_stable: stable_from(&a.t, &a.torque),
        heading_density_drop: hd,
        velocity_density_drop: vd,
        heading_early_late: he,
        velocity_early_late: ve,
        thrust_estimate_r2: r_squared(&a.t, &a.lumped_thrust, &a.thrust_estimate(), ESTIMATE_FROM),
        torque_estimate_r2: r_squared(&a.t, &a.lumped_torque, &a.torque_estimate(), ESTIMATE_FROM),
        final_b_x: a.b_x.last().copied().unwrap_or(f64::NAN),
        final_b_y: a.b_y.last().copied().unwrap_or(f64::NAN),
    }
}

/// Series metrics of every follower of a run.
pub fn series_metrics(d: &Collected) -> Vec<FollowerSeriesMetrics> {
    let end = d.driving_steps as f64 * d.h;
    d.followers().map(|a| follower_metrics(a, end)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collect::SeriesCollector;
    use echelon_scenario::scenario::Scenario;
    use echelon_sim::engine::Simulation;

    /// The start-up fields come from the first sample of the follower's own series: speed,
    /// the desired point's speed, the heading against the desired point's course (wrapped) and
    /// the larger |e|/b of the two axes.
    #[test]
    fn start_up_fields_are_the_first_sample_of_each_follower() {
        let mut s = Scenario::paper();
        s.time.horizon = 1.0;
        let mut c = SeriesCollector::new(1);
        Simulation::new(&s.clone().validated().unwrap())
            .unwrap()
            .run(&mut [&mut c]);
        let d = c.into_data();
        let metrics = series_metrics(&d);
        assert_eq!(metrics.len(), d.followers().count());
        for (m, a) in metrics.iter().zip(d.followers()) {
            assert_eq!(m.id, a.id);
            assert_eq!(m.initial_speed, a.u[0]);
            assert_eq!(m.initial_target_speed, a.speed_d[0]);
            let offset = wrap_angle(a.psi[0] - a.course[0]);
            assert_eq!(m.initial_course_offset, offset);
            assert!(offset.abs() <= std::f64::consts::PI);
            let ratio = (a.e_x[0].abs() / a.b_x[0]).max(a.e_y[0].abs() / a.b_y[0]);
            assert_eq!(m.initial_bound_ratio, ratio);
        }
        // Table 1: every follower starts at 1 m/s behind a desired point moving at ≈ 20 m/s,
        // UAV1 with heading 0 against a course of about 84°.
        assert!(metrics.iter().all(|m| m.initial_speed == 1.0));
        assert!(metrics
            .iter()
            .all(|m| (m.initial_target_speed - 20.0).abs() < 0.5));
        let uav1 = metrics.iter().find(|m| m.id == 1).unwrap();
        assert!((uav1.initial_course_offset.to_degrees().abs() - 84.0).abs() < 1.0);
    }

    #[test]
    fn density_drop_finds_the_end_of_the_dense_start() {
        // 20 events/s for 8 s, then 2 events/s until 100 s.
        let mut ev: Vec<f64> = (0..160).map(|k| k as f64 * 0.05).collect();
        ev.extend((0..184).map(|k| 8.0 + k as f64 * 0.5));
        let (drop, ratio) = density_drop(&ev, 100.0);
        assert_eq!(drop, 8.0);
        assert!((ratio - 10.0).abs() < 1e-9, "{ratio}");
        // A 1 s burst after the dense start (before the reference half) does not move it.
        let mut burst = ev.clone();
        burst.extend((0..20).map(|k| 30.0 + k as f64 * 0.05));
        burst.sort_by(f64::total_cmp);
        assert_eq!(density_drop(&burst, 100.0).0, drop);
        // A uniform event train has no dense start.
        let flat: Vec<f64> = (0..1000).map(|k| k as f64 * 0.1).collect();
        assert_eq!(density_drop(&flat, 100.0).0, 0.0);
    }

    #[test]
    fn stability_time_is_the_last_large_excursion() {
        let t: Vec<f64> = (0..1000).map(|k| k as f64 * 0.1).collect();
        let v: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t < 7.0 {
                    50.0 * (t * 3.0).sin()
                } else {
                    0.3 * t.sin()
                }
            })
            .collect();
        let s = stable_from(&t, &v);
        assert!(s > 6.0 && s <= 7.0, "{s}");
        let flat = vec![0.1; t.len()];
        assert_eq!(stable_from(&t, &flat), 0.0);
    }

    #[test]
    fn r_squared_rewards_tracking_and_punishes_zero() {
        let t: Vec<f64> = (0..400).map(|k| k as f64 * 0.1).collect();
        let truth: Vec<f64> = t.iter().map(|t| t.sin()).collect();
        assert!((r_squared(&t, &truth, &truth, 0.0) - 1.0).abs() < 1e-12);
        let zero = vec![0.0; t.len()];
        assert!(r_squared(&t, &truth, &zero, 0.0) < 0.1);
        let noisy: Vec<f64> = truth
            .iter()
            .enumerate()
            .map(|(i, v)| v + 0.1 * ((i % 3) as f64 - 1.0))
            .collect();
        let r2 = r_squared(&t, &truth, &noisy, 0.0);
        assert!(r2 > 0.9 && r2 < 1.0);
    }
}
