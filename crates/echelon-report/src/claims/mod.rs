//! The paper's claims (spec §16.1–16.4), each checked against what a run measured, with a
//! verdict and, where it is not reproduced, the reason.
//!
//! The rules are stated in [`RULES`] and in the report, so a reader can disagree with a
//! verdict but not be misled about what it means.

mod series;

pub use series::{r_squared, series_metrics, FollowerSeriesMetrics, DENSITY_WINDOW, ESTIMATE_FROM};

use echelon_sim::metrics::{AgentSummary, Summary};
use echelon_sim::paper;
use serde::Serialize;

/// How a claim fared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Holds for every follower by the stated rule.
    Reproduced,
    /// Holds for some followers or in part.
    Partly,
    /// Does not hold.
    NotReproduced,
    /// Not checked by this command.
    NotAssessed,
}

impl Verdict {
    /// Short text for tables.
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::Partly => "partly",
            Verdict::NotReproduced => "not reproduced",
            Verdict::NotAssessed => "not assessed",
        }
    }

    /// A one-character mark for the configuration matrix.
    pub fn mark(self) -> &'static str {
        match self {
            Verdict::Reproduced => "✓",
            Verdict::Partly => "◐",
            Verdict::NotReproduced => "✗",
            Verdict::NotAssessed => "–",
        }
    }
}

/// One claim and what we found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// Stable key (for the configuration matrix).
    pub key: &'static str,
    /// Where the spec records it.
    pub section: &'static str,
    /// The paper's claim, in our words.
    pub statement: &'static str,
    /// What we measured.
    pub measured: String,
    /// The verdict.
    pub verdict: Verdict,
    /// Why, where it is not (or only partly) reproduced; the rule applied otherwise.
    pub why: String,
}

/// The verdict rules, for the report.
pub const RULES: &[&str] = &[
    "A convergence time is reproduced when every follower has settled (stays within the \
     tolerance until the end: 0.5 m, 0.5 m/s, 0.05 rad) no later than the claimed time + 25 %; \
     partly when some have; not reproduced when none has.",
    "Actuator outputs are stable from the last time |T| (|τ|) exceeds twice its largest \
     magnitude over the second half of the run; the claim holds when that is within 10 s + 25 %.",
    "Event density drops at the start of the first 4 s window (sliding by 0.5 s) whose event \
     rate is at most twice the mean rate of the second half of the run (the end of the dense \
     start; later bursts do not count); the claim holds when that time is within ±50 % of the \
     claimed one for both loops of every follower.",
    "The disturbance estimate is judged over t ≥ 20 s by R² = 1 − Σ(ϑ − ϑ̂)² / Σ(ϑ − mean ϑ)²; \
     reproduced when R² ≥ 0.5 in both channels of every follower.",
    "Table 2 averages and trigger ratios are reproduced when every cell is within ±20 % of the \
     paper's, partly when the fleet average of each loop is within ±10 %.",
];

/// Settling tolerance factor on claimed times (+25 %).
const LATE: f64 = 1.25;

fn s1(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.1} s"))
        .unwrap_or_else(|| "never".into())
}

fn uav_list(ids: &[usize]) -> String {
    ids.iter()
        .map(|i| format!("UAV{i}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Verdict of a set of per-follower pass/fail results.
fn share(pass: &[bool]) -> Verdict {
    let n = pass.iter().filter(|&&p| p).count();
    if pass.is_empty() {
        Verdict::NotAssessed
    } else if n == pass.len() {
        Verdict::Reproduced
    } else if n == 0 {
        Verdict::NotReproduced
    } else {
        Verdict::Partly
    }
}

/// Whether follower `a` ends trapped at √2·b on the y axis (§7.6): |e_y| within 5 % of √2·b.
fn trapped_y(a: &AgentSummary, m: &FollowerSeriesMetrics) -> bool {
    let trap = std::f64::consts::SQRT_2 * m.final_b_y;
    (a.final_errors.e_y.abs() - trap).abs() < 0.05 * trap
}

fn settle_claim(
    summary: &Summary,
    metrics: &[FollowerSeriesMetrics],
    key: &'static str,
    statement: &'static str,
    claimed: f64,
    pick: fn(&AgentSummary) -> Option<f64>,
    trap_mode: bool,
) -> Claim {
    let values: Vec<Option<f64>> = summary.agents.iter().map(pick).collect();
    let pass: Vec<bool> = values
        .iter()
        .map(|v| v.is_some_and(|t| t <= claimed * LATE))
        .collect();
    let measured = summary
        .agents
        .iter()
        .zip(&values)
        .map(|(a, v)| format!("UAV{} {}", a.id, s1(*v)))
        .collect::<Vec<_>>()
        .join(", ");
    let verdict = share(&pass);
    let failed: Vec<usize> = summary
        .agents
        .iter()
        .zip(&pass)
        .filter(|(_, p)| !**p)
        .map(|(a, _)| a.id)
        .collect();
    let mut why = if failed.is_empty() {
        format!(
            "every follower settled by {:.0} s (claimed {claimed:.0} s, +25 % allowed)",
            claimed * LATE
        )
    } else {
        format!(
            "{} not settled by {:.1} s",
            uav_list(&failed),
            claimed * LATE
        )
    };
    if key == "settle_y" && trap_mode {
        let trapped: Vec<usize> = summary
            .agents
            .iter()
            .zip(metrics)
            .filter(|(a, m)| a.settle.y.is_none() && trapped_y(a, m))
            .map(|(a, _)| a.id)
            .collect();
        if !trapped.is_empty() {
            why.push_str(&format!(
                "; {} ends at |e_y| = √2·b(t_end) = {:.2} m: the printed guidance law holds an \
                 error that has left its bound at √2·b (a stable equilibrium, §7.6, E2), as the \
                 feasibility check of §20 predicted",
                uav_list(&trapped),
                std::f64::consts::SQRT_2 * metrics.first().map_or(f64::NAN, |m| m.final_b_y)
            ));
        }
    }
    if key == "settle_x" || key == "settle_y" {
        for (a, m) in summary.agents.iter().zip(metrics) {
            let (e, b) = if key == "settle_x" {
                (a.final_errors.e_x, m.final_b_x)
            } else {
                (a.final_errors.e_y, m.final_b_y)
            };
            let trapped = key == "settle_y" && trap_mode && trapped_y(a, m);
            if failed.contains(&a.id) && e.abs() >= b && !trapped {
                why.push_str(&format!(
                    "; UAV{} ends outside its bound ({} = {e:.2} m, b = {b:.2} m)",
                    a.id,
                    if key == "settle_x" { "e_x" } else { "e_y" }
                ));
            }
        }
    }
    if !failed.is_empty() && summary.agents.iter().any(|a| a.bound.violation_steps > 0) {
        why.push_str("; the slow followers are the ones that left their bounds at start-up");
    }
    Claim {
        key,
        section: "§16.3",
        statement,
        measured,
        verdict,
        why,
    }
}

/// Checks every claim of §16.1–16.4 against one run.
///
/// `trap_mode` says whether the run used the printed (paper-mode) guidance, whose √2·b trap
/// explains some failures.
pub fn evaluate(
    summary: &Summary,
    metrics: &[FollowerSeriesMetrics],
    trap_mode: bool,
) -> Vec<Claim> {
    let mut out = Vec::new();

    // §16.4.1: errors always within the bounds.
    let violators: Vec<&AgentSummary> = summary
        .agents
        .iter()
        .filter(|a| a.bound.violation_steps > 0)
        .collect();
    let measured = summary
        .agents
        .iter()
        .map(|a| {
            format!(
                "UAV{}: max |e_x|/b_x = {:.2}, max |e_y|/b_y = {:.2}, outside {:.2} s",
                a.id, a.bound.max_ratio_x, a.bound.max_ratio_y, a.bound.violation_time
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let why = if violators.is_empty() {
        "no follower left its bound".to_string()
    } else {
        let mut w = format!(
            "{} leave their bounds (first at t = {}): they start at 1 m/s with headings up to 84° \
             off a path moving at 20 m/s, which no inner loop can follow inside b(t), and the \
             guarantee also needs |e(0)| < b(0) and perfect inner loops, which the paper does not \
             state (E2)",
            uav_list(&violators.iter().map(|a| a.id).collect::<Vec<_>>()),
            violators
                .iter()
                .filter_map(|a| a.bound.first_violation_t)
                .map(|t| format!("{t:.2} s"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        let trapped: Vec<usize> = summary
            .agents
            .iter()
            .zip(metrics)
            .filter(|(a, m)| trap_mode && a.settle.y.is_none() && trapped_y(a, m))
            .map(|(a, _)| a.id)
            .collect();
        if !trapped.is_empty() {
            w.push_str(&format!(
                "; in paper mode {} then stays outside for good, held at |e_y| → √2·b (§7.6), \
                 the outcome the feasibility check of §20 predicted",
                uav_list(&trapped)
            ));
        }
        w
    };
    out.push(Claim {
        key: "bounds",
        section: "§16.4 (1)",
        statement: "The x and y errors always stay within the predefined bounds.",
        measured,
        verdict: share(
            &summary
                .agents
                .iter()
                .map(|a| a.bound.violation_steps == 0)
                .collect::<Vec<_>>(),
        ),
        why,
    });

    out.push(settle_claim(
        summary,
        metrics,
        "settle_x",
        "The followers' x (along-track) errors converge to about 0 at around 28 s.",
        paper::SETTLE_X,
        |a| a.settle.x,
        trap_mode,
    ));
    out.push(settle_claim(
        summary,
        metrics,
        "settle_y",
        "The followers' y (cross-track) errors converge to about 0 at around 18 s.",
        paper::SETTLE_Y,
        |a| a.settle.y,
        trap_mode,
    ));
    out.push(settle_claim(
        summary,
        metrics,
        "settle_speed",
        "The followers' speeds match the leader's after about 8 s.",
        paper::SETTLE_SPEED,
        |a| a.settle.speed,
        trap_mode,
    ));

    // UAV2 flies faster at first because it starts furthest from its slot.
    let fastest = metrics
        .iter()
        .max_by(|a, b| a.peak_speed_first_10s.total_cmp(&b.peak_speed_first_10s))
        .map(|m| m.id);
    let furthest = metrics
        .iter()
        .max_by(|a, b| a.initial_distance.total_cmp(&b.initial_distance))
        .map(|m| m.id);
    out.push(Claim {
        key: "uav2_fastest",
        section: "§16.3",
        statement:
            "UAV2 flies faster than the others at first, because it starts furthest from its slot.",
        measured: metrics
            .iter()
            .map(|m| {
                format!(
                    "UAV{}: peak speed {:.1} m/s in the first 10 s, {:.1} m from its slot at t = 0",
                    m.id, m.peak_speed_first_10s, m.initial_distance
                )
            })
            .collect::<Vec<_>>()
            .join("; "),
        verdict: if fastest == Some(2) && furthest == Some(2) {
            Verdict::Reproduced
        } else if fastest == Some(2) || furthest == Some(2) {
            Verdict::Partly
        } else {
            Verdict::NotReproduced
        },
        why: format!(
            "fastest at first: UAV{}; furthest at t = 0: UAV{}. Which UAV starts furthest depends \
             on how the lost signs of Table 1 are restored (§15.3, A19): the default reading puts \
             UAV3 marginally furthest; the Table 1 configurations below try the others",
            fastest.unwrap_or(0),
            furthest.unwrap_or(0)
        ),
    });

    out.push(settle_claim(
        summary,
        metrics,
        "settle_heading",
        "The followers' headings align with the leader's at about 14 s.",
        paper::SETTLE_HEADING,
        |a| a.settle.heading,
        trap_mode,
    ));

    // Actuators stable within 10 s.
    let stable: Vec<f64> = metrics
        .iter()
        .map(|m| m.thrust_stable.max(m.torque_stable))
        .collect();
    out.push(Claim {
        key: "actuators_stable",
        section: "§16.3",
        statement:
            "The actuator outputs (force and torque, Figs. 11–12) become stable within 10 s.",
        measured: metrics
            .iter()
            .map(|m| {
                format!(
                    "UAV{}: T from {:.1} s, τ from {:.1} s",
                    m.id, m.thrust_stable, m.torque_stable
                )
            })
            .collect::<Vec<_>>()
            .join("; "),
        verdict: share(&stable.iter().map(|&t| t <= 10.0 * LATE).collect::<Vec<_>>()),
        why: format!(
            "rule: stable from the last time |input| exceeds twice its largest magnitude over the \
             second half; limit {:.1} s",
            10.0 * LATE
        ),
    });

    // Event density high at first, dropping after ≈ 8 s (velocity) and ≈ 14 s (heading).
    let within = |t: f64, claimed: f64| t >= 0.5 * claimed && t <= 1.5 * claimed;
    let pass: Vec<bool> = metrics
        .iter()
        .map(|m| within(m.velocity_density_drop, 8.0) && within(m.heading_density_drop, 14.0))
        .collect();
    let denser: Vec<bool> = metrics
        .iter()
        .map(|m| m.heading_early_late > 2.0 && m.velocity_early_late > 2.0)
        .collect();
    let mut verdict = share(&pass);
    if verdict == Verdict::NotReproduced && denser.iter().all(|&d| d) {
        verdict = Verdict::Partly;
    }
    out.push(Claim {
        key: "event_density",
        section: "§16.3",
        statement: "Events are dense at first and thin out after about 8 s (velocity loop) and 14 s (heading loop) (Figs. 13–14).",
        measured: metrics
            .iter()
            .map(|m| {
                format!(
                    "UAV{}: velocity drops at {:.0} s (first 5 s {:.1}× the late rate), heading at {:.0} s ({:.1}×)",
                    m.id, m.velocity_density_drop, m.velocity_early_late, m.heading_density_drop, m.heading_early_late
                )
            })
            .collect::<Vec<_>>()
            .join("; "),
        verdict,
        why: "rule: drop time within ±50 % of the claimed one for both loops of every follower; \
              partly when the events are at least twice as dense in the first 5 s everywhere"
            .into(),
    });

    // Tables: averages and ratios.
    let table = &paper::TABLE2;
    let mut cell_pass = Vec::new();
    let mut measured_t2 = Vec::new();
    let mut fleet = [0.0f64; 2];
    let mut fleet_n = 0usize;
    for a in &summary.agents {
        if let Some(p) = table.get(a.id.wrapping_sub(1)) {
            for (ours, theirs) in [
                (a.events.heading.mean, p.heading[2]),
                (a.events.velocity.mean, p.velocity[2]),
            ] {
                cell_pass.push(ours.is_some_and(|o| (o / theirs - 1.0).abs() <= 0.2));
            }
            fleet[0] += a.events.heading.mean.unwrap_or(f64::NAN);
            fleet[1] += a.events.velocity.mean.unwrap_or(f64::NAN);
            fleet_n += 1;
            measured_t2.push(format!(
                "UAV{}: {} / {} s (paper {:.3} / {:.3})",
                a.id,
                a.events
                    .heading
                    .mean
                    .map(|v| format!("{v:.3}"))
                    .unwrap_or_else(|| "–".into()),
                a.events
                    .velocity
                    .mean
                    .map(|v| format!("{v:.3}"))
                    .unwrap_or_else(|| "–".into()),
                p.heading[2],
                p.velocity[2]
            ));
        }
    }
    let n = fleet_n.max(1) as f64;
    let paper_fleet = [
        table.iter().map(|r| r.heading[2]).sum::<f64>() / table.len() as f64,
        table.iter().map(|r| r.velocity[2]).sum::<f64>() / table.len() as f64,
    ];
    let fleet = [fleet[0] / n, fleet[1] / n];
    let fleet_ok = fleet
        .iter()
        .zip(paper_fleet)
        .all(|(o, p)| (o / p - 1.0).abs() <= 0.1);
    let mut v = share(&cell_pass);
    if v != Verdict::Reproduced {
        v = if fleet_ok {
            Verdict::Partly
        } else {
            Verdict::NotReproduced
        };
    }
    out.push(Claim {
        key: "table2_avg",
        section: "§16.1",
        statement:
            "Average inter-event times (Table 2): 0.120–0.124 s heading, 0.097–0.118 s velocity.",
        measured: format!(
            "{}; fleet averages {:.4} / {:.4} s (paper {:.4} / {:.4})",
            measured_t2.join("; "),
            fleet[0],
            fleet[1],
            paper_fleet[0],
            paper_fleet[1]
        ),
        verdict: v,
        why: "the trigger parameters were fitted to the fleet averages of the paper-faithful run \
              (`echelon calibrate`), so agreement there is by construction; what the fit cannot \
              change is the spread between UAVs: ours differ by up to a factor 3, the paper's by \
              a few per cent"
            .into(),
    });

    let ratio_pass: Vec<bool> = summary
        .agents
        .iter()
        .map(|a| {
            paper::TRIGGER_RATIO
                .get(a.id.wrapping_sub(1))
                .is_some_and(|p| (a.trigger_ratio_mean / p - 1.0).abs() <= 0.2)
        })
        .collect();
    out.push(Claim {
        key: "trigger_ratio",
        section: "§16.2",
        statement: "UAV1–3 use 8.2 %, 8.6 % and 9.2 % of the time-triggered updates.",
        measured: summary
            .agents
            .iter()
            .map(|a| format!("UAV{} {:.1} %", a.id, 100.0 * a.trigger_ratio_mean))
            .collect::<Vec<_>>()
            .join(", "),
        verdict: share(&ratio_pass),
        why: "ratio = (heading + velocity events) / (2 N); it mirrors the averages above, so the \
              same calibration caveat applies"
            .into(),
    });

    // No Zeno behaviour.
    let mins: Vec<Option<f64>> = summary
        .agents
        .iter()
        .flat_map(|a| [a.events.heading.min, a.events.velocity.min])
        .collect();
    let zeno_ok = mins
        .iter()
        .all(|m| m.is_some_and(|v| v >= summary.h * (1.0 - 1e-9)));
    out.push(Claim {
        key: "zeno",
        section: "§16.4 (3)",
        statement: "No Zeno behaviour: the minimum inter-event time is positive (one step, 0.010 s in Table 2).",
        measured: format!(
            "minimum inter-event time over all loops: {}",
            mins.iter()
                .flatten()
                .fold(f64::INFINITY, |a, &b| a.min(b))
                .to_string()
                + " s"
        ),
        verdict: if zeno_ok { Verdict::Reproduced } else { Verdict::NotReproduced },
        why: "in discrete time an event can come at most once per step, so the minimum is h by \
              construction (§11.3, §13); the continuous-time bound φ/Γ is not what this tests"
            .into(),
    });

    // Final speed and heading.
    let final_pass: Vec<bool> = summary
        .agents
        .iter()
        .map(|a| {
            a.final_errors.speed_error.abs() <= 0.5 && a.final_errors.heading_error.abs() <= 0.05
        })
        .collect();
    out.push(Claim {
        key: "final_match",
        section: "§16.4 (5)",
        statement: "The followers' final speed and heading match the leader's.",
        measured: summary
            .agents
            .iter()
            .map(|a| {
                format!(
                    "UAV{}: Δu = {:+.3} m/s, Δψ = {:+.4} rad",
                    a.id, a.final_errors.speed_error, a.final_errors.heading_error
                )
            })
            .collect::<Vec<_>>()
            .join("; "),
        verdict: share(&final_pass),
        why: "rule: |Δu| ≤ 0.5 m/s and |Δψ| ≤ 0.05 rad at t_end".into(),
    });

    // Estimation.
    let est_pass: Vec<bool> = metrics
        .iter()
        .map(|m| m.thrust_estimate_r2 >= 0.5 && m.torque_estimate_r2 >= 0.5)
        .collect();
    out.push(Claim {
        key: "estimation",
        section: "§16.4 (2)",
        statement: "The RBF networks and adaptive laws estimate and compensate the disturbance and fault effects (Figs. 9–10).",
        measured: metrics
            .iter()
            .map(|m| {
                format!(
                    "UAV{}: R² = {:.2} (thrust channel), {:.2} (yaw channel) over t ≥ {ESTIMATE_FROM:.0} s",
                    m.id, m.thrust_estimate_r2, m.torque_estimate_r2
                )
            })
            .collect::<Vec<_>>()
            .join("; "),
        verdict: share(&est_pass),
        why: "the estimate is the sum d̂ + ÂᵀS the control law subtracts; the true lumped \
              disturbance ϑ is the applied input minus the held command plus the external \
              disturbance. R² measures tracking of ϑ, not of its parts (the adaptive term and the \
              network split it arbitrarily, Fig. 9)"
            .into(),
    });

    out.push(Claim {
        key: "baseline",
        section: "§16.4 (4)",
        statement: "The proposed controller beats the [48] fixed-time sliding-mode baseline, which oscillates when the reference bends.",
        measured: "not run by `echelon reproduce`".into(),
        verdict: Verdict::NotAssessed,
        why: "the paper's reference list, and so the law of [48], is unavailable (§17.1); a \
              reconstructed stand-in is compared by `echelon compare`"
            .into(),
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn share_of_passes() {
        assert_eq!(share(&[true, true]), Verdict::Reproduced);
        assert_eq!(share(&[true, false]), Verdict::Partly);
        assert_eq!(share(&[false, false]), Verdict::NotReproduced);
        assert_eq!(share(&[]), Verdict::NotAssessed);
    }
}
