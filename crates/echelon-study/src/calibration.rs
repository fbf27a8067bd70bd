//! The one, open calibration of the trigger parameters (A12), run by `echelon calibrate`.
//!
//! The paper gives no γ, φ (nor γ̄, ξ) for its triggers. This command picks γ and φ of each
//! channel, once, on the paper-faithful default scenario, so that the fleet averages of the
//! mean inter-event times match the paper's Table 2 (0.1217 s heading, 0.1093 s velocity:
//! the means over UAVs of its averages). Procedure (deterministic, a few hundred 100 s runs):
//!
//! 1. Parametrise a channel by φ = s·φ₀ and γ = ρ·φ, with (γ₀, φ₀, γ̄₀) the §11.4 defaults
//!    (0.1, 0.02, 0.15) yaw and (0.5, 0.1, 0.7) thrust; ρ = 5, s = 1 is the default.
//! 2. The robust term follows the thresholds: γ̄ = max(γ̄₀, c·(γ + φ)), c = γ̄₀ / (γ₀ + φ₀),
//!    so γ̄ > γ + φ (§11.1) always holds, and ξ = ξ₀·(γ̄/γ̄₀)², so its slope γ̄²/ξ at e = 0
//!    stays at the default. (Without the ξ rule a larger γ̄ makes the loop chatter and the
//!    events come *more* often; the heading average then cannot reach the paper's.)
//! 3. For each ρ in {1.25, 2.5, 5, 10, 20}: evaluate s = 2^(k/2), k = −2…10, take the first
//!    interval where the channel's fleet average crosses the paper's, bisect ln s six times,
//!    keep the closest point.
//! 4. Among the ρ whose fleet average is matched within 2 %, keep the one with the smallest
//!    cell-by-cell objective J (RMS over the six Table 2 cells of ln(ours/paper)).
//! 5. Do 3–4 for the yaw channel, then the thrust channel (the other held), twice. Every
//!    γ, φ is rounded to three significant digits before it is run.
//! 6. The result is the evaluated point whose worse loop is closest to the paper's fleet
//!    average (ties: smaller J): the loops interact, so the last stage alone may leave the
//!    other loop off.
//!
//! The result is recorded as the preset `calibrated_triggers` (echelon-scenario presets.rs);
//! `echelon calibrate --check` reruns the search and says whether the preset still matches.

use echelon_scenario::paper;
use echelon_scenario::presets::calibrated_triggers;
use echelon_scenario::scenario::Scenario;
use echelon_sim::engine::Simulation;
use echelon_sim::metrics::{MetricsObserver, Summary};
use serde::Serialize;
use std::fmt::Write as _;

/// Trigger thresholds of one channel, with the robust gain that goes with them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ChannelChoice {
    /// Relative part γ.
    pub gamma: f64,
    /// Absolute part φ.
    pub phi: f64,
    /// Robust-term gain γ̄ = max(γ̄₀, c·(γ + φ)).
    pub robust_gain: f64,
    /// Robust-term smoothing ξ = ξ₀·(γ̄/γ̄₀)², so the term's slope γ̄²/ξ at e = 0 stays at
    /// its default.
    pub robust_xi: f64,
}

/// Default robust-term smoothing ξ₀ of both channels (§11.4).
pub const ROBUST_XI_DEFAULT: f64 = 0.1;

/// Defaults (γ₀, φ₀, γ̄₀) of the yaw channel (§11.4).
pub const YAW_DEFAULT: (f64, f64, f64) = (0.1, 0.02, 0.15);
/// Defaults (γ₀, φ₀, γ̄₀) of the thrust channel (§11.4).
pub const THRUST_DEFAULT: (f64, f64, f64) = (0.5, 0.1, 0.7);

impl ChannelChoice {
    /// γ, φ with the robust gain scaled from `default` (γ₀, φ₀, γ̄₀) by rule 2.
    pub fn new(gamma: f64, phi: f64, default: (f64, f64, f64)) -> Self {
        let c = default.2 / (default.0 + default.1);
        let robust_gain = default.2.max(c * (gamma + phi));
        let scale = robust_gain / default.2;
        Self {
            gamma,
            phi,
            robust_gain,
            robust_xi: ROBUST_XI_DEFAULT * scale * scale,
        }
    }
}

/// One evaluated point of the search.
#[derive(Debug, Clone, Serialize)]
pub struct Evaluation {
    /// Yaw-moment ("heading") channel.
    pub yaw: ChannelChoice,
    /// Thrust ("velocity") channel.
    pub thrust: ChannelChoice,
    /// Mean inter-event times \[s\]: per UAV, \[heading, velocity\] (NaN: fewer than 2 events).
    pub means: Vec<[f64; 2]>,
    /// Objective J (RMS log ratio against Table 2).
    pub objective: f64,
    /// Search stage that evaluated it.
    pub stage: String,
}

/// The scenario the calibration runs on: the paper-faithful default.
pub fn base_scenario() -> Scenario {
    echelon_scenario::presets::calibration_scenario()
}

/// The scenario with the given trigger choice applied.
pub fn with_choice(base: &Scenario, yaw: ChannelChoice, thrust: ChannelChoice) -> Scenario {
    let mut s = base.clone();
    s.trigger.yaw.gamma = yaw.gamma;
    s.trigger.yaw.phi = yaw.phi;
    s.trigger.thrust.gamma = thrust.gamma;
    s.trigger.thrust.phi = thrust.phi;
    if let Some(p) = s.controller.params_mut::<echelon_control::ProposedParams>() {
        p.yaw_rate.robust_gain = Some(yaw.robust_gain);
        p.speed.robust_gain = Some(thrust.robust_gain);
        p.yaw_rate.robust_xi = Some(yaw.robust_xi);
        p.speed.robust_xi = Some(thrust.robust_xi);
    }
    s
}

/// Runs `scenario` (validated here) without writing anything and returns its summary.
pub fn summarise(scenario: &Scenario) -> Result<Summary, String> {
    let scenario = scenario.clone().validated().map_err(|e| e.to_string())?;
    let mut sim = Simulation::new(&scenario).map_err(|e| e.to_string())?;
    let mut metrics = MetricsObserver::new(&scenario);
    let status = sim.run_folded(&mut [], &mut metrics);
    Ok(metrics.summary(&scenario, &status, &sim.trigger_stats()))
}

/// Objective J of a summary and the per-UAV means it used.
pub fn objective(summary: &Summary) -> (f64, Vec<[f64; 2]>) {
    let mut sum = 0.0;
    let mut n = 0usize;
    let mut means = Vec::new();
    for (k, row) in paper::TABLE2.iter().enumerate() {
        let agent = summary.agents.iter().find(|a| a.id == k + 1);
        let m = [
            agent
                .and_then(|a| a.events.heading.mean)
                .unwrap_or(f64::NAN),
            agent
                .and_then(|a| a.events.velocity.mean)
                .unwrap_or(f64::NAN),
        ];
        for (ours, theirs) in m.iter().zip([row.heading[2], row.velocity[2]]) {
            // A missing mean (no events, or a diverged run) counts as a factor-e^3 miss.
            let l = if ours.is_finite() && *ours > 0.0 {
                (ours / theirs).ln()
            } else {
                3.0
            };
            sum += l * l;
            n += 1;
        }
        means.push(m);
    }
    ((sum / n as f64).sqrt(), means)
}

fn evaluate_all(
    base: &Scenario,
    points: &[(ChannelChoice, ChannelChoice)],
    stage: &str,
) -> Vec<Evaluation> {
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .clamp(1, 8);
    let mut results: Vec<Option<Evaluation>> = vec![None; points.len()];
    std::thread::scope(|scope| {
        let chunks: Vec<_> = results
            .chunks_mut(points.len().div_ceil(threads).max(1))
            .zip(points.chunks(points.len().div_ceil(threads).max(1)))
            .collect();
        for (out, pts) in chunks {
            scope.spawn(move || {
                for (slot, &(yaw, thrust)) in out.iter_mut().zip(pts) {
                    let scenario = with_choice(base, yaw, thrust);
                    let (objective, means) = match summarise(&scenario) {
                        Ok(s) => objective(&s),
                        Err(_) => (f64::INFINITY, Vec::new()),
                    };
                    *slot = Some(Evaluation {
                        yaw,
                        thrust,
                        means,
                        objective,
                        stage: stage.to_string(),
                    });
                }
            });
        }
    });
    results.into_iter().flatten().collect()
}

/// Which channel a search stage varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Which {
    Yaw,
    Thrust,
}

impl Which {
    fn default(self) -> (f64, f64, f64) {
        match self {
            Which::Yaw => YAW_DEFAULT,
            Which::Thrust => THRUST_DEFAULT,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Which::Yaw => "yaw",
            Which::Thrust => "thrust",
        }
    }

    /// Column of the per-UAV means (0 heading, 1 velocity).
    fn column(self) -> usize {
        match self {
            Which::Yaw => 0,
            Which::Thrust => 1,
        }
    }
}

/// The paper's fleet averages \[s\] of (heading, velocity) mean inter-event times: the mean
/// over UAVs of Table 2's averages (0.1217, 0.1093).
pub fn paper_fleet_means() -> [f64; 2] {
    let n = paper::TABLE2.len() as f64;
    [
        paper::TABLE2.iter().map(|r| r.heading[2]).sum::<f64>() / n,
        paper::TABLE2.iter().map(|r| r.velocity[2]).sum::<f64>() / n,
    ]
}

impl Evaluation {
    /// Our fleet average of one column (0 heading, 1 velocity; NaN if a UAV has no mean).
    pub fn fleet_mean(&self, column: usize) -> f64 {
        if self.means.is_empty() {
            return f64::NAN;
        }
        self.means.iter().map(|m| m[column]).sum::<f64>() / self.means.len() as f64
    }

    /// |ln(our fleet average / the paper's)| of one column (∞ when undefined).
    pub fn miss(&self, column: usize) -> f64 {
        let m = self.fleet_mean(column);
        if m.is_finite() && m > 0.0 {
            (m / paper_fleet_means()[column]).ln().abs()
        } else {
            f64::INFINITY
        }
    }
}

/// The outcome of the search.
#[derive(Debug, Clone, Serialize)]
pub struct Calibration {
    /// The chosen yaw channel.
    pub yaw: ChannelChoice,
    /// The chosen thrust channel.
    pub thrust: ChannelChoice,
    /// The evaluation of the chosen point.
    pub chosen: Evaluation,
    /// The §11.4 defaults' evaluation, for comparison.
    pub start: Evaluation,
    /// Every point evaluated, in order.
    pub evaluations: Vec<Evaluation>,
}

/// Split ratios ρ = γ/φ tried per channel (5 is the §11.4 default of both channels).
pub const RATIOS: [f64; 5] = [1.25, 2.5, 5.0, 10.0, 20.0];
/// Scale grid of φ relative to φ₀: 2^(k/2), k = −2 … 10 (0.5 … 32).
const SCALE_STEPS: std::ops::RangeInclusive<i32> = -2..=10;
/// Bisection steps on ln(scale) inside the bracketing grid interval.
const BISECTIONS: usize = 6;
/// A fleet average within this log distance of the paper's counts as matched (≈ 2 %).
pub const MATCHED: f64 = 0.02;

/// Searches the scale of one channel at split ratio `rho`, the other channel fixed; returns
/// every evaluation and the index of the one whose fleet average is closest to the paper's.
fn scale_search(
    base: &Scenario,
    which: Which,
    rho: f64,
    other: ChannelChoice,
    stage: &str,
) -> (Vec<Evaluation>, usize) {
    let d = which.default();
    let col = which.column();
    // Three significant digits, so every evaluated point is one people can quote exactly.
    let choice = |scale: f64| ChannelChoice::new(round3(rho * d.1 * scale), round3(d.1 * scale), d);
    let point = |c: ChannelChoice| match which {
        Which::Yaw => (c, other),
        Which::Thrust => (other, c),
    };
    let scales: Vec<f64> = SCALE_STEPS.map(|k| 2f64.powf(k as f64 / 2.0)).collect();
    let grid: Vec<_> = scales.iter().map(|&s| point(choice(s))).collect();
    let mut evals = evaluate_all(base, &grid, stage);
    // Bracket: the first grid interval whose fleet averages straddle the paper's.
    let target = paper_fleet_means()[col];
    let bracket = (0..evals.len().saturating_sub(1)).find(|&i| {
        let (a, b) = (evals[i].fleet_mean(col), evals[i + 1].fleet_mean(col));
        a.is_finite() && b.is_finite() && (a - target) * (b - target) <= 0.0
    });
    if let Some(i) = bracket {
        let (mut lo, mut hi) = (scales[i].ln(), scales[i + 1].ln());
        let mut lo_below = evals[i].fleet_mean(col) < target;
        for _ in 0..BISECTIONS {
            let mid = 0.5 * (lo + hi);
            let e = evaluate_all(base, &[point(choice(mid.exp()))], stage).remove(0);
            let below = e.fleet_mean(col) < target;
            if below == lo_below {
                lo = mid;
                lo_below = below;
            } else {
                hi = mid;
            }
            evals.push(e);
        }
    }
    let mut best = 0;
    for (i, e) in evals.iter().enumerate() {
        if e.miss(col) < evals[best].miss(col) {
            best = i;
        }
    }
    (evals, best)
}

/// Runs the calibration of the module documentation on `base`, with `rounds` rounds of
/// (yaw, thrust) (2 for the recorded calibration).
pub fn search(base: &Scenario, rounds: usize) -> Calibration {
    search_with_progress(base, rounds, &mut |_, _, _| {})
}

/// How many stages a search of `rounds` rounds has (for [`search_with_progress`]).
pub fn stages(rounds: usize) -> usize {
    1 + rounds * 2 * RATIOS.len()
}

/// [`search`], telling `progress(stages_done, stages, next_stage)` before each of its stages
/// (the start, then one per round, channel and ratio of [`RATIOS`]) and once at the end (with
/// an empty stage name): a search takes seconds.
pub fn search_with_progress(
    base: &Scenario,
    rounds: usize,
    progress: &mut dyn FnMut(usize, usize, &str),
) -> Calibration {
    let stages = stages(rounds);
    let mut done = 0;
    progress(done, stages, "start");
    let mut yaw = ChannelChoice::new(YAW_DEFAULT.0, YAW_DEFAULT.1, YAW_DEFAULT);
    let mut thrust = ChannelChoice::new(THRUST_DEFAULT.0, THRUST_DEFAULT.1, THRUST_DEFAULT);
    let mut all = evaluate_all(base, &[(yaw, thrust)], "start");
    done += 1;
    let start = all[0].clone();
    for round in 1..=rounds {
        for which in [Which::Yaw, Which::Thrust] {
            let other = match which {
                Which::Yaw => thrust,
                Which::Thrust => yaw,
            };
            // For each split ratio, the scale that matches this channel's fleet average.
            let mut candidates: Vec<Evaluation> = Vec::new();
            for rho in RATIOS {
                let stage = format!("round {round} {} ρ={rho}", which.name());
                progress(done, stages, &stage);
                let (evals, best) = scale_search(base, which, rho, other, &stage);
                done += 1;
                candidates.push(evals[best].clone());
                all.extend(evals);
            }
            // Among the matched candidates, the one closest to the paper cell by cell;
            // if none matched, the closest fleet average.
            let col = which.column();
            let matched: Vec<&Evaluation> = candidates
                .iter()
                .filter(|e| e.miss(col) <= MATCHED)
                .collect();
            let pick = if matched.is_empty() {
                candidates
                    .iter()
                    .min_by(|a, b| a.miss(col).total_cmp(&b.miss(col)))
            } else {
                matched
                    .into_iter()
                    .min_by(|a, b| a.objective.total_cmp(&b.objective))
            };
            if let Some(p) = pick {
                yaw = p.yaw;
                thrust = p.thrust;
            }
        }
    }
    progress(done, stages, "");
    // Step 6: of every point evaluated, the one whose worse loop is closest to the paper's
    // fleet average (the coordinate stages above leave the other loop slightly off).
    let key = |e: &Evaluation| (e.miss(0).max(e.miss(1)), e.objective);
    let mut chosen = all[0].clone();
    for e in &all {
        let (a, b) = (key(e), key(&chosen));
        if a.0 < b.0 || (a.0 == b.0 && a.1 < b.1) {
            chosen = e.clone();
        }
    }
    Calibration {
        yaw: chosen.yaw,
        thrust: chosen.thrust,
        chosen,
        start,
        evaluations: all,
    }
}

/// `v` rounded to three significant digits.
pub fn round3(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let digits = 2 - v.abs().log10().floor() as i32;
    let f = 10f64.powi(digits);
    (v * f).round() / f
}

fn fmt_means(e: &Evaluation) -> String {
    let mut s = String::new();
    for (k, m) in e.means.iter().enumerate() {
        let p = &paper::TABLE2[k];
        let _ = writeln!(
            s,
            "| UAV{} | {:.3} | {:.3} | {:.3} | {:.3} |",
            k + 1,
            m[0],
            p.heading[2],
            m[1],
            p.velocity[2]
        );
    }
    s
}

/// Markdown account of a calibration.
pub fn markdown(c: &Calibration) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Trigger calibration (`echelon calibrate`)\n");
    let _ = writeln!(
        s,
        "Scenario: paper-faithful default. Target: the paper's fleet averages per loop; \
         tie-break J = RMS of ln(ours/paper) over the six Table 2 cells. {} runs evaluated.\n",
        c.evaluations.len()
    );
    let _ = writeln!(
        s,
        "| channel | γ | φ | γ̄ (robust gain) | ξ (robust smoothing) |\n|---|---|---|---|---|"
    );
    let _ = writeln!(
        s,
        "| yaw moment τ (heading loop) | {} | {} | {:.6} | {:.6} |",
        c.yaw.gamma, c.yaw.phi, c.yaw.robust_gain, c.yaw.robust_xi
    );
    let _ = writeln!(
        s,
        "| thrust T (velocity loop) | {} | {} | {:.6} | {:.6} |\n",
        c.thrust.gamma, c.thrust.phi, c.thrust.robust_gain, c.thrust.robust_xi
    );
    let _ = writeln!(
        s,
        "Cell objective J: {:.4} at the §11.4 defaults, {:.4} after calibration.\n",
        c.start.objective, c.chosen.objective
    );
    let fleet = paper_fleet_means();
    let _ = writeln!(
        s,
        "Fleet averages of the mean inter-event times [s]: heading {:.4} (paper {:.4}), \
         velocity {:.4} (paper {:.4}); at the §11.4 defaults {:.4} and {:.4}.\n",
        c.chosen.fleet_mean(0),
        fleet[0],
        c.chosen.fleet_mean(1),
        fleet[1],
        c.start.fleet_mean(0),
        c.start.fleet_mean(1)
    );
    let _ = writeln!(
        s,
        "Mean inter-event times [s], ours (calibrated) beside the paper's:\n\n\
         | UAV | heading ours | heading paper | velocity ours | velocity paper |\n|---|---|---|---|---|"
    );
    s.push_str(&fmt_means(&c.chosen));
    s
}

/// Whether the search result equals the recorded preset (to 1e-12 relative).
pub fn matches_preset(c: &Calibration) -> bool {
    let (yaw, thrust) = calibrated_triggers();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0);
    close(c.yaw.gamma, yaw.gamma)
        && close(c.yaw.phi, yaw.phi)
        && close(c.yaw.robust_gain, yaw.robust_gain)
        && close(c.thrust.gamma, thrust.gamma)
        && close(c.thrust.phi, thrust.phi)
        && close(c.thrust.robust_gain, thrust.robust_gain)
        && close(c.yaw.robust_xi, yaw.robust_xi)
        && close(c.thrust.robust_xi, thrust.robust_xi)
}

/// The evaluation of one trigger choice on `base` (a 100 s run for the recorded calibration).
pub fn evaluate(base: &Scenario, yaw: ChannelChoice, thrust: ChannelChoice) -> Evaluation {
    evaluate_all(base, &[(yaw, thrust)], "evaluate").remove(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_scenario::presets::apply_preset;

    #[test]
    fn robust_gain_rule_keeps_the_design_condition() {
        for (g, p) in [(0.01, 0.01), (0.1, 0.02), (1.6, 0.32), (5.0, 0.001)] {
            for d in [YAW_DEFAULT, THRUST_DEFAULT] {
                let c = ChannelChoice::new(g, p, d);
                assert!(c.robust_gain > c.gamma + c.phi, "{c:?}");
                assert!(c.robust_gain >= d.2);
            }
        }
        // At the defaults the rule returns the default γ̄.
        let c = ChannelChoice::new(YAW_DEFAULT.0, YAW_DEFAULT.1, YAW_DEFAULT);
        assert!((c.robust_gain - YAW_DEFAULT.2).abs() < 1e-15);
    }

    #[test]
    fn objective_is_zero_only_at_the_paper_values() {
        let mut s = summarise(&{
            let mut b = base_scenario();
            b.time.horizon = 3.0;
            b
        })
        .unwrap();
        for (a, row) in s.agents.iter_mut().zip(paper::TABLE2) {
            a.events.heading.mean = Some(row.heading[2]);
            a.events.velocity.mean = Some(row.velocity[2]);
        }
        assert!(objective(&s).0.abs() < 1e-12);
        s.agents[0].events.heading.mean = Some(paper::TABLE2[0].heading[2] * 2.0);
        let j = objective(&s).0;
        assert!((j - (2f64.ln().powi(2) / 6.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn round3_keeps_three_significant_digits() {
        assert_eq!(round3(1.0717340192426428), 1.07);
        assert_eq!(round3(0.05358670096213214), 0.0536);
        assert_eq!(round3(0.25), 0.25);
        assert_eq!(round3(250.4), 250.0);
        assert_eq!(round3(0.0), 0.0);
    }

    /// A yaw scale search at ρ = 20 on an 8 s run (on 3 s, as before, no grid point comes
    /// near the paper's 0.12 s and the bisection was never reached): the grid is φ₀·2^(k/2),
    /// k = −2…10, in order; the fleet heading average crosses the paper's inside the grid
    /// (found from the grid's own evaluations, not assumed), so exactly six bisections follow,
    /// inside the first crossing interval, each at the midpoint in ln s of the interval left
    /// by the previous one, keeping the half that brackets the crossing. The result is the
    /// first closest evaluated point.
    #[test]
    fn scale_search_bisects_inside_one_grid_interval_and_keeps_the_closest() {
        let mut base = base_scenario();
        base.time.horizon = 8.0;
        let thrust = ChannelChoice::new(THRUST_DEFAULT.0, THRUST_DEFAULT.1, THRUST_DEFAULT);
        let rho = 20.0;
        let (evals, best) = scale_search(&base, Which::Yaw, rho, thrust, "test");
        let phi0 = YAW_DEFAULT.1;
        let scales: Vec<f64> = SCALE_STEPS.map(|k| 2f64.powf(k as f64 / 2.0)).collect();
        let grid = scales.len();
        // The point evaluated at scale s: φ = φ₀·s and γ = ρ·φ₀·s, to three digits.
        let at = |s: f64| ChannelChoice::new(round3(rho * phi0 * s), round3(phi0 * s), YAW_DEFAULT);
        for (e, &s) in evals.iter().zip(&scales) {
            assert_eq!(e.yaw, at(s), "grid point at scale {s}");
        }
        for e in &evals {
            assert_eq!(e.thrust, thrust, "the other channel is held");
            assert!(e.miss(0).is_finite(), "every point has a heading average");
        }
        // The first grid interval whose ends straddle the paper's fleet average.
        let target = paper_fleet_means()[0];
        let side = |e: &Evaluation| e.fleet_mean(0) < target;
        let i = (0..grid - 1)
            .find(|&i| side(&evals[i]) != side(&evals[i + 1]))
            .expect("the grid brackets the paper's heading average");
        assert_eq!(evals.len(), grid + BISECTIONS, "six bisections");
        // Replay: each bisection point is the midpoint of the current interval; the half
        // whose ends lie on either side of the paper's value is kept.
        let (mut lo, mut hi) = (scales[i].ln(), scales[i + 1].ln());
        let lo_side = side(&evals[i]);
        for (b, e) in evals[grid..].iter().enumerate() {
            let mid = 0.5 * (lo + hi);
            assert_eq!(e.yaw, at(mid.exp()), "bisection {b} is not the midpoint");
            if side(e) == lo_side {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        // After six halvings the interval is 1/64 of a grid step (ln √2) wide and still
        // brackets the crossing: its ends are evaluated points on either side of the target.
        assert!((hi - lo - std::f64::consts::SQRT_2.ln() / 64.0).abs() < 1e-12);
        let end_point = |l: f64| {
            let c = at(l.exp());
            evals
                .iter()
                .find(|e| e.yaw == c)
                .expect("the interval ends were evaluated")
        };
        assert_ne!(
            side(end_point(lo)),
            side(end_point(hi)),
            "the crossing was lost"
        );
        // The kept point is the first of the smallest misses.
        let min = evals
            .iter()
            .map(|e| e.miss(0))
            .fold(f64::INFINITY, f64::min);
        assert_eq!(best, evals.iter().position(|e| e.miss(0) == min).unwrap());
        assert!(evals[best].miss(0) <= evals[i].miss(0).min(evals[i + 1].miss(0)));
    }

    #[test]
    fn a_short_search_is_repeatable_valid_and_rounded() {
        let mut base = base_scenario();
        base.time.horizon = 1.0;
        let a = search(&base, 1);
        let mut calls: Vec<(usize, usize, String)> = Vec::new();
        let b = search_with_progress(&base, 1, &mut |done, of, stage| {
            calls.push((done, of, stage.to_string()))
        });
        // Progress: once before each of the 1 + 2·|RATIOS| stages, counting up, then at the end.
        let stages = stages(1);
        assert_eq!(stages, 1 + 2 * RATIOS.len());
        assert_eq!(calls.len(), stages + 1);
        for (k, (done, of, stage)) in calls.iter().enumerate() {
            assert_eq!((*done, *of), (k, stages), "{calls:?}");
            assert_eq!(stage.is_empty(), k == stages, "{calls:?}");
        }
        assert_eq!(calls[0].2, "start");
        assert_eq!(a.yaw, b.yaw);
        assert_eq!(a.thrust, b.thrust);
        assert_eq!(a.evaluations.len(), b.evaluations.len());
        for c in [a.yaw, a.thrust] {
            assert_eq!(round3(c.gamma), c.gamma);
            assert_eq!(round3(c.phi), c.phi);
            assert!(c.robust_gain > c.gamma + c.phi);
        }
        // The result is an evaluated point, the best by the step-6 rule.
        let worst = |e: &Evaluation| e.miss(0).max(e.miss(1));
        assert!(a
            .evaluations
            .iter()
            .any(|e| (e.yaw, e.thrust) == (a.yaw, a.thrust)));
        for e in &a.evaluations {
            assert!(worst(&a.chosen) <= worst(e));
        }
        with_choice(&base, a.yaw, a.thrust).validate().unwrap();
    }

    #[test]
    fn the_recorded_preset_satisfies_the_rules_of_the_procedure() {
        let (yaw, thrust) = calibrated_triggers();
        for (ch, d) in [(yaw, YAW_DEFAULT), (thrust, THRUST_DEFAULT)] {
            let rule = ChannelChoice::new(ch.gamma, ch.phi, d);
            assert!((rule.robust_gain - ch.robust_gain).abs() < 1e-12);
            assert!((rule.robust_xi - ch.robust_xi).abs() < 1e-12);
            assert_eq!(round3(ch.gamma), ch.gamma);
            assert_eq!(round3(ch.phi), ch.phi);
            assert!(
                RATIOS
                    .iter()
                    .any(|r| (ch.gamma / ch.phi - r).abs() < 0.01 * r),
                "ρ = γ/φ is on the grid"
            );
        }
        let mut s = base_scenario();
        apply_preset(&mut s, "calibrated_triggers").unwrap();
        s.validate().unwrap();
        assert_eq!(
            s,
            with_choice(
                &base_scenario_with_name(&s.name),
                ChannelChoice::new(yaw.gamma, yaw.phi, YAW_DEFAULT),
                ChannelChoice::new(thrust.gamma, thrust.phi, THRUST_DEFAULT)
            )
        );
    }

    fn base_scenario_with_name(name: &str) -> Scenario {
        let mut b = base_scenario();
        b.name = name.to_string();
        b
    }
}
