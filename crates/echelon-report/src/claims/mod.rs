//! The paper's claims (spec §16.1–16.4), each checked against what a run measured, with a
//! verdict, the reason for it and the rule applied.
//!
//! There is one small evaluator per claim (one file each, run in order by [`evaluate`]). Each
//! reads only [`ClaimInputs`] — the run's summary, its per-follower series metrics and a
//! [`RunContext`] (guidance mode, where the trigger values come from, the settling
//! tolerances) — and returns a [`Claim`] whose `rule` is built from the same constants as its
//! verdict, and whose `measured` and `why` state only numbers and facts computed from those
//! inputs in that run. The report prints the rules, so a reader can disagree with a verdict
//! but not be misled about what it means.

mod actuators;
mod baseline;
mod bounds;
mod density;
mod estimation;
mod fastest;
mod final_match;
mod series;
mod settle;
mod table2;
mod text;
mod trap;
mod trigger_ratio;
mod zeno;

pub use series::{
    r_squared, series_metrics, FollowerSeriesMetrics, DENSITY_FACTOR, DENSITY_STEP, DENSITY_WINDOW,
    EARLY_SPAN, ESTIMATE_FROM, PEAK_SPEED_WINDOW, STABLE_FACTOR,
};
pub use trap::{trapped, TRAP_TOLERANCE};

use echelon_control::guidance::GuidanceMode;
use echelon_scenario::presets;
use echelon_scenario::scenario::{MetricsParams, Scenario};
use echelon_sim::metrics::Summary;
use serde::{Deserialize, Serialize};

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
    /// Not checked by this command, or nothing in the run to check it on.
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
    /// The paper's claim, in our words, with the paper's numbers (`echelon_scenario::paper`).
    pub statement: String,
    /// What we measured.
    pub measured: String,
    /// The verdict.
    pub verdict: Verdict,
    /// Why this verdict: the measured values that decided it, naming the followers that failed.
    pub why: String,
    /// The rule that turns the measured values into the verdict.
    pub rule: String,
}

/// Where the trigger values of a run come from, against the preset `calibrated_triggers`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TriggerOrigin {
    /// The calibrated values on the very scenario `echelon calibrate` fitted them on
    /// ([`presets::calibration_scenario`]): its Table 2 fleet averages are a fit.
    FittedHere,
    /// The calibrated values on another scenario: its Table 2 is a prediction.
    Calibrated,
    /// Other values (for instance the §11.4 starting values): not fitted to Table 2.
    Uncalibrated,
}

impl TriggerOrigin {
    /// Where the trigger values of `scenario` come from: γ and φ of both channels compared
    /// with the preset ([`presets::has_calibrated_triggers`]), and the resolved scenario, its
    /// name and `[record]` aside, with the calibration's own scenario under that preset.
    pub fn of(scenario: &Scenario) -> Self {
        if !presets::has_calibrated_triggers(&scenario.trigger) {
            return TriggerOrigin::Uncalibrated;
        }
        let mut fitted = presets::calibration_scenario();
        presets::Preset::CalibratedTriggers.apply(&mut fitted);
        // The name and what is recorded change nothing of the run.
        let anonymous = |s: &Scenario| {
            let mut r = s.resolved();
            r.name.clear();
            r.record = Default::default();
            r
        };
        if anonymous(scenario) == anonymous(&fitted) {
            TriggerOrigin::FittedHere
        } else {
            TriggerOrigin::Calibrated
        }
    }

    /// What it means for the Table 2 claims, as a clause.
    fn describe(self) -> &'static str {
        match self {
            TriggerOrigin::FittedHere => {
                "the trigger values are those of `calibrated_triggers`, which `echelon calibrate` \
                 fitted to the paper's Table 2 fleet averages on this very scenario"
            }
            TriggerOrigin::Calibrated => {
                "the trigger values are those of `calibrated_triggers`, fitted to the paper's \
                 Table 2 fleet averages on the paper-faithful default scenario, not on this one, \
                 so these values are a prediction"
            }
            TriggerOrigin::Uncalibrated => {
                "the trigger values are not the calibrated ones (`calibrated_triggers`): they \
                 were not fitted to Table 2"
            }
        }
    }
}

/// What the claims need to know about a run beyond its summary and series metrics (recorded
/// in claims.json beside them).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RunContext {
    /// Whether the run flew the printed (paper-mode) guidance, whose √2·b trap (§7.6) can hold
    /// a follower outside its bound.
    pub trap_mode: bool,
    /// Where the trigger values come from.
    pub triggers: TriggerOrigin,
    /// The run's `[metrics]`: its settling tolerances, also the final-match tolerances.
    pub tolerances: MetricsParams,
}

impl RunContext {
    /// The context of a run of `scenario`.
    pub fn of(scenario: &Scenario) -> Self {
        Self {
            trap_mode: scenario.controller.guidance().mode == GuidanceMode::Paper,
            triggers: TriggerOrigin::of(scenario),
            tolerances: scenario.metrics,
        }
    }
}

/// Everything the evaluators read.
#[derive(Debug, Clone, Copy)]
pub struct ClaimInputs<'a> {
    /// The run's summary (summary.json).
    pub summary: &'a Summary,
    /// Series metrics of its followers ([`series_metrics`]), matched to `summary` by id.
    pub metrics: &'a [FollowerSeriesMetrics],
    /// Guidance mode, trigger origin and tolerances.
    pub context: RunContext,
}

impl<'a> ClaimInputs<'a> {
    /// The inputs of a run of `scenario` that produced `summary` and `metrics`.
    pub fn of_run(
        scenario: &Scenario,
        summary: &'a Summary,
        metrics: &'a [FollowerSeriesMetrics],
    ) -> Self {
        Self {
            summary,
            metrics,
            context: RunContext::of(scenario),
        }
    }

    /// The series metrics of follower `id`.
    pub fn series(&self, id: usize) -> Option<&'a FollowerSeriesMetrics> {
        self.metrics.iter().find(|m| m.id == id)
    }

    /// The series metrics in ascending id order, whatever the order of `metrics`.
    pub fn metrics_by_id(&self) -> Vec<&'a FollowerSeriesMetrics> {
        let mut m: Vec<&FollowerSeriesMetrics> = self.metrics.iter().collect();
        m.sort_by_key(|m| m.id);
        m
    }
}

/// The evaluators, in the order of the report.
const EVALUATORS: [fn(&ClaimInputs<'_>) -> Claim; 14] = [
    bounds::evaluate,
    settle::settle_x,
    settle::settle_y,
    settle::settle_speed,
    fastest::evaluate,
    settle::settle_heading,
    actuators::evaluate,
    density::evaluate,
    table2::evaluate,
    trigger_ratio::evaluate,
    zeno::evaluate,
    final_match::evaluate,
    estimation::evaluate,
    baseline::evaluate,
];

/// Checks every claim of §16.1–16.4 against one run, in the order of the report.
pub fn evaluate(inputs: &ClaimInputs<'_>) -> Vec<Claim> {
    EVALUATORS.iter().map(|e| e(inputs)).collect()
}
