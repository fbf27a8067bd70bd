//! Scenario files: every parameter of a run, with the spec's defaults (§15, §18), read from
//! TOML, checked field by field, and written back fully resolved so a run can be repeated.

pub use crate::controller::ControllerSpec;
use crate::plant::PlantSpec;
use crate::ConfigError;
use echelon_control::config::{require_finite, require_non_negative, require_positive, show};
use echelon_control::law::RobustTerms;
use echelon_control::trigger::TriggerParams;
use echelon_model::disturbance::DisturbanceParams;
use echelon_model::fault::FaultParams;
use echelon_model::formation::{FollowerSpec, GeneratedFormation, TrackingParams};
use echelon_model::graph::CommGraph;
use echelon_model::network::NetworkParams;
use echelon_model::plant::PointMassState;
use echelon_model::reference::Trajectory;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use thiserror::Error;

/// The paper's scenario (§15), embedded so `echelon run` needs no file.
pub const PAPER_SCENARIO_TOML: &str = include_str!("../../../scenarios/paper.toml");

/// Why a scenario could not be used.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// The text is not valid TOML or does not fit the scenario's shape (unknown or mistyped key).
    /// The message names the field with its line and column (see [`crate::diagnostics`]).
    #[error("{0}")]
    Parse(String),
    /// A value is out of range or inconsistent with another.
    #[error(transparent)]
    Invalid(#[from] ConfigError),
}

impl ScenarioError {
    /// The error for people, located in the scenario's source `text`: the field with its line
    /// and column (or a note that it is a default), what is allowed, and an excerpt.
    pub fn explain(&self, text: &str) -> String {
        match self {
            ScenarioError::Parse(message) => message.clone(),
            ScenarioError::Invalid(e) => {
                crate::diagnostics::config_error(Some(text), e).to_string()
            }
        }
    }
}

/// Step and horizon (§15.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TimeParams {
    /// Step h \[s\]: controller, trigger and integrator step. Default 0.01.
    pub h: f64,
    /// Horizon T_end \[s\]. Default 100.
    pub horizon: f64,
}

impl Default for TimeParams {
    fn default() -> Self {
        Self {
            h: 0.01,
            horizon: 100.0,
        }
    }
}

impl TimeParams {
    /// Number of steps N = T_end / h.
    pub fn steps(&self) -> u64 {
        (self.horizon / self.h).round() as u64
    }

    /// Checks h > 0, T_end > h and that T_end is a whole number of steps.
    pub fn validate(&self) -> Result<(), ConfigError> {
        require_positive("h", self.h)?;
        require_positive("horizon", self.horizon)?;
        if self.horizon < self.h {
            return Err(ConfigError::new(
                "horizon",
                format!(
                    "must be at least one step h = {} s (got {})",
                    self.h, self.horizon
                ),
            ));
        }
        let n = self.horizon / self.h;
        if n > 1e9 {
            return Err(ConfigError::new(
                "horizon",
                format!("horizon/h = {n:.3e} steps; at most 1e9 are allowed"),
            ));
        }
        if (n - n.round()).abs() > 1e-6 * n.max(1.0) {
            return Err(ConfigError::new(
                "horizon",
                format!(
                    "must be a whole number of steps h = {} s (horizon/h = {n})",
                    self.h
                ),
            ));
        }
        Ok(())
    }
}

/// How the leader (vertex 0) is realised (A16).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LeaderMode {
    /// The leader's state is exactly the reference trajectory (default).
    #[default]
    Virtual,
    /// The leader is a simulated UAV with the same controller tracking the reference.
    Controlled,
}

/// The leader and its reference (§5.3, §15.2).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LeaderParams {
    /// `virtual` (default) or `controlled`.
    pub mode: LeaderMode,
    /// Reference trajectory. Default: the paper's (§15.2).
    pub trajectory: Trajectory,
}

/// Sign restorations of Table 1 (A19).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Table1Preset {
    /// Minimal restoration keeping every follower inside b(0) (the spec's default).
    #[default]
    Default,
    /// Positions as printed; UAV2 starts outside b(0).
    PrintedPositions,
    /// A symmetric diamond with the leader at a vertex.
    Diamond,
    /// UAV2 clearly furthest from its slot (7 sign restorations).
    Uav2Furthest,
}

/// Reading of Table 1's columns (A18).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Table1Mode {
    /// \[x, y, ψ, r = 0, u = 1 m/s\] (default).
    #[default]
    Interpreted,
    /// Initial speed 0 (the guard u_min makes this runnable).
    Literal,
}

/// Where the followers come from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "source", rename_all = "snake_case", deny_unknown_fields)]
pub enum FormationSpec {
    /// The paper's Table 1 under one of its sign readings (§15.3).
    Table1 {
        /// Sign restoration. Default `default`.
        #[serde(default)]
        preset: Table1Preset,
        /// Column reading. Default `interpreted`.
        #[serde(default)]
        mode: Table1Mode,
    },
    /// An explicit list of followers.
    Explicit {
        /// Followers 1..=n in order.
        followers: Vec<FollowerSpec>,
    },
    /// N followers from a pattern and a graph (`crate::formation`), placed around the
    /// leader's start.
    Generated(GeneratedFormation),
}

impl Default for FormationSpec {
    fn default() -> Self {
        FormationSpec::Table1 {
            preset: Table1Preset::Default,
            mode: Table1Mode::Interpreted,
        }
    }
}

impl FormationSpec {
    /// The followers this spec describes; a generated formation is placed around the start
    /// of the paper's trajectory (use [`Scenario::followers`] for the scenario's own leader).
    pub fn followers(&self) -> Vec<FollowerSpec> {
        self.followers_for(&Trajectory::Paper)
    }

    /// The followers this spec describes, a generated formation placed around the start of
    /// `trajectory`. A generated formation's parameters must have passed `validate`.
    pub fn followers_for(&self, trajectory: &Trajectory) -> Vec<FollowerSpec> {
        match self {
            FormationSpec::Explicit { followers } => followers.clone(),
            FormationSpec::Table1 { preset, mode } => table1_followers(*preset, *mode),
            FormationSpec::Generated(g) => g.followers_for(trajectory),
        }
    }

    /// How many followers [`FormationSpec::followers_for`] gives, without building them.
    pub fn count(&self) -> usize {
        match self {
            FormationSpec::Explicit { followers } => followers.len(),
            FormationSpec::Table1 { .. } => 3,
            FormationSpec::Generated(g) => g.count,
        }
    }
}

/// Table 1 under the sign reading `preset` and column reading `mode` (§15.3).
pub fn table1_followers(preset: Table1Preset, mode: Table1Mode) -> Vec<FollowerSpec> {
    let u0 = match mode {
        Table1Mode::Interpreted => 1.0,
        Table1Mode::Literal => 0.0,
    };
    let rows: [([f64; 2], [f64; 2]); 3] = match preset {
        Table1Preset::Default => [
            ([15.5, 26.9], [-40.0, 40.0]),
            ([16.5, -50.0], [-40.0, -40.0]),
            ([64.5, 20.0], [80.0, 0.0]),
        ],
        Table1Preset::PrintedPositions => [
            ([15.5, 26.9], [-40.0, 40.0]),
            ([16.5, 50.0], [-40.0, -40.0]),
            ([64.5, 20.0], [80.0, 0.0]),
        ],
        Table1Preset::Diamond => [
            ([15.5, 26.9], [-40.0, 40.0]),
            ([16.5, -50.0], [-40.0, -40.0]),
            ([-64.5, 20.0], [-80.0, 0.0]),
        ],
        Table1Preset::Uav2Furthest => [
            ([-15.5, 26.9], [-40.0, 40.0]),
            ([16.5, -50.0], [-40.0, -40.0]),
            ([-64.5, 20.0], [-80.0, 0.0]),
        ],
    };
    let headings = [0.0, PI / 6.0, PI / 3.0];
    rows.iter()
        .zip(headings)
        .map(|(&(p, offset), psi)| FollowerSpec {
            initial: PointMassState {
                x: p[0],
                y: p[1],
                psi,
                u: u0,
                r: 0.0,
            },
            offset,
            neighbour: 0,
            fault: None,
        })
        .collect()
}

/// Event-trigger parameters of the two actuator channels (§11.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TriggerSection {
    /// Yaw-moment (τ, "heading loop") channel. Default γ = 0.1, φ = 0.02.
    pub yaw: TriggerParams,
    /// Thrust (T, "velocity loop") channel. Default γ = 0.5, φ = 0.1.
    pub thrust: TriggerParams,
}

impl Default for TriggerSection {
    fn default() -> Self {
        Self {
            yaw: TriggerParams::yaw_default(),
            thrust: TriggerParams::thrust_default(),
        }
    }
}

/// Optional actuator saturation |T| ≤ T_max, |τ| ≤ τ_max on the applied inputs (A26).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActuatorLimits {
    /// T_max \[m/s²\]; none by default (the paper has no saturation).
    pub thrust_max: Option<f64>,
    /// τ_max \[rad/s²\]; none by default.
    pub torque_max: Option<f64>,
}

/// Tolerances that define settling, and the window of the tail statistics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MetricsParams {
    /// |e_x|, |e_y| below this count as settled \[m\]. Default 0.5.
    pub position_tolerance: f64,
    /// |u − U_d| below this counts as settled \[m/s\]. Default 0.5.
    pub speed_tolerance: f64,
    /// |wrap(ψ − ψ_ij,d)| below this counts as settled \[rad\]. Default 0.05.
    pub heading_tolerance: f64,
    /// Length of the final window for tail statistics \[s\]. Default 20.
    pub tail_window: f64,
    /// Start of the window of `iae_x_after`, `iae_y_after` \[s\], 0 ≤ iae_from ≤ horizon
    /// (e.g. the fault onset, to measure the IAE after the fault). Default 0.
    pub iae_from: f64,
}

impl Default for MetricsParams {
    fn default() -> Self {
        Self {
            position_tolerance: 0.5,
            speed_tolerance: 0.5,
            heading_tolerance: 0.05,
            tail_window: 20.0,
            iae_from: 0.0,
        }
    }
}

/// Which steps and agents a run writes to `timeseries.csv` (`[record]`). Kept in the saved
/// scenario, so a replay writes the same rows.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RecordParams {
    /// Write every k-th step (1 = all, at least 1). The final step is always written.
    pub every: u64,
    /// Only these vertex ids, in any order (empty = all).
    pub agents: Vec<usize>,
    /// The file: `csv` (`timeseries.csv`, default, not written out) or `parquet`
    /// (`timeseries.parquet`, the same columns).
    #[serde(skip_serializing_if = "TimeseriesFormat::is_csv")]
    pub format: TimeseriesFormat,
}

impl Default for RecordParams {
    fn default() -> Self {
        Self {
            every: 1,
            agents: Vec::new(),
            format: TimeseriesFormat::Csv,
        }
    }
}

/// The file format of a run's time series.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeseriesFormat {
    /// Text, one row per line (`timeseries.csv`).
    #[default]
    Csv,
    /// Apache Parquet, columnar and compressed (`timeseries.parquet`).
    Parquet,
}

impl TimeseriesFormat {
    /// Every format, in order.
    pub const ALL: [TimeseriesFormat; 2] = [TimeseriesFormat::Csv, TimeseriesFormat::Parquet];

    /// Whether it is CSV (the default).
    pub fn is_csv(&self) -> bool {
        *self == TimeseriesFormat::Csv
    }

    /// Its name, as in `[record] format`.
    pub fn name(self) -> &'static str {
        match self {
            TimeseriesFormat::Csv => "csv",
            TimeseriesFormat::Parquet => "parquet",
        }
    }

    /// The file it is written to.
    pub fn file_name(self) -> &'static str {
        match self {
            TimeseriesFormat::Csv => "timeseries.csv",
            TimeseriesFormat::Parquet => "timeseries.parquet",
        }
    }
}

/// How the engine computes (`[engine]`). Absent from a saved scenario while it holds its
/// defaults.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EngineParams {
    /// The arithmetic of the control law: `exact` (default) or `fast` (docs/performance.md,
    /// "Fast arithmetic").
    pub arithmetic: Arithmetic,
}

impl EngineParams {
    /// Whether every value is its default (then the section is not written out).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// The arithmetic of the control law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Arithmetic {
    /// One agent at a time in `f64` with the platform's libm: the reference results.
    #[default]
    Exact,
    /// Eight agents per call in SIMD lanes with Echelon's own transcendental functions
    /// (`echelon_lanes::fast`): deterministic, the same bits on every x86-64 instruction set,
    /// within a few units in the last place of `exact` per step.
    Fast,
}

impl Arithmetic {
    /// Its name, as in `[engine] arithmetic`.
    pub fn name(self) -> &'static str {
        match self {
            Arithmetic::Exact => "exact",
            Arithmetic::Fast => "fast",
        }
    }
}

/// Limits past which a run is declared diverged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DivergenceLimits {
    /// Largest |x − x_d|, |y − y_d| allowed \[m\]. Default 1e5.
    pub max_position_error: f64,
    /// Largest |u| \[m/s\]. Default 1e3.
    pub max_speed: f64,
    /// Largest |r| \[rad/s\]. Default 1e3.
    pub max_yaw_rate: f64,
}

impl Default for DivergenceLimits {
    fn default() -> Self {
        Self {
            max_position_error: 1e5,
            max_speed: 1e3,
            max_yaw_rate: 1e3,
        }
    }
}

/// A complete run description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// Name shown in reports.
    pub name: String,
    /// Step and horizon.
    pub time: TimeParams,
    /// Leader and reference trajectory.
    pub leader: LeaderParams,
    /// Followers: Table 1 or an explicit list.
    pub formation: FormationSpec,
    /// Formation controller.
    pub controller: ControllerSpec,
    /// Event triggers.
    pub trigger: TriggerSection,
    /// Actuator fault applied to every follower without its own (§12).
    pub fault: FaultParams,
    /// External disturbances (§12.3).
    pub disturbance: DisturbanceParams,
    /// Optional actuator saturation.
    pub actuator: ActuatorLimits,
    /// Settling tolerances and windows.
    pub metrics: MetricsParams,
    /// Divergence detection.
    pub divergence: DivergenceLimits,
    /// How the desired point of a follower tracking another follower moves (multi-hop graphs).
    pub tracking: TrackingParams,
    /// What the run writes to `timeseries.csv`.
    pub record: RecordParams,
    /// What every simulated agent flies: `\[plant\] type = "point_mass"` (default, not written
    /// out) or `"fixed_wing"` (the 6-DOF aircraft of `crate::fixed_wing`; its `airframe` is
    /// `"aerosonde"` (default), the path of an airframe file or an inline table, written back
    /// inline, see `crate::airframe`).
    #[serde(skip_serializing_if = "PlantSpec::is_point_mass")]
    pub plant: PlantSpec,
    /// The network between the agents (`[network]`, docs/network.md); absent: the paper's
    /// perfect one, every agent seeing its source's state at every step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub network: Option<NetworkParams>,
    /// How the engine computes (`[engine]`).
    #[serde(skip_serializing_if = "EngineParams::is_default")]
    pub engine: EngineParams,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            name: "paper".into(),
            time: TimeParams::default(),
            leader: LeaderParams::default(),
            formation: FormationSpec::default(),
            controller: ControllerSpec::default(),
            trigger: TriggerSection::default(),
            fault: FaultParams::default(),
            disturbance: DisturbanceParams::default(),
            actuator: ActuatorLimits::default(),
            metrics: MetricsParams::default(),
            divergence: DivergenceLimits::default(),
            tracking: TrackingParams::default(),
            record: RecordParams::default(),
            plant: PlantSpec::default(),
            network: None,
            engine: EngineParams::default(),
        }
    }
}

impl Scenario {
    /// The controller as the agents fly it: on a fixed-wing plant with `command_envelope`,
    /// `[controller.envelope]` tightened to the aircraft's own limits
    /// (the plant's flight envelope, e.g. [`echelon_model::plant::fixed_wing::FixedWingParams::envelope`]); otherwise `controller` itself.
    /// Limits that cross once combined are an error naming `controller.envelope`.
    pub fn flown_controller(&self) -> Result<ControllerSpec, ConfigError> {
        let mut controller = self.controller.clone();
        if let Some(vehicle) = self
            .plant
            .command_envelope()
            .map_err(|e| e.within("plant"))?
        {
            let merged = controller.envelope().within(&vehicle);
            merged.validate().map_err(|e| {
                let limits = match (vehicle.speed_min, vehicle.speed_max) {
                    (Some(lo), Some(hi)) => {
                        format!(" ([plant] speed_min = {lo}, speed_max = {hi})")
                    }
                    _ => String::new(),
                };
                ConfigError::new(
                    format!("controller.envelope.{}", e.field),
                    format!("{} once the vehicle's own limits apply{limits}", e.reason),
                )
            })?;
            *controller.envelope_mut() = merged;
        }
        Ok(controller)
    }

    /// The scenario with every default written out: followers explicit, gains resolved.
    ///
    /// A generated formation stays its generator and seed (a few lines for any number of
    /// followers, regenerated bit for bit); Table 1 is written out follower by follower.
    pub fn resolved(&self) -> Self {
        let mut out = self.clone();
        if !matches!(self.formation, FormationSpec::Generated(_)) {
            out.formation = FormationSpec::Explicit {
                followers: self.followers(),
            };
        }
        out.controller = self.controller.explicit();
        out.trigger = self.effective_trigger();
        out
    }

    /// [`Scenario::resolved`] with every formation written out follower by follower.
    pub fn resolved_explicit(&self) -> Self {
        let mut out = self.resolved();
        out.formation = FormationSpec::Explicit {
            followers: self.followers(),
        };
        out
    }

    /// The trigger parameters the run uses: the scenario's, with the controller's forced
    /// update policy (time-triggered: every step) applied to both channels.
    pub fn effective_trigger(&self) -> TriggerSection {
        let mut t = self.trigger;
        if let Some(policy) = self.controller.forced_update_policy() {
            t.yaw.policy = policy;
            t.thrust.policy = policy;
        }
        t
    }

    /// The followers of this scenario, a generated formation placed around the start of the
    /// leader's trajectory.
    pub fn followers(&self) -> Vec<FollowerSpec> {
        self.formation.followers_for(&self.leader.trajectory)
    }

    /// TOML text of the resolved scenario; `from_toml` of it gives the same run.
    pub fn to_toml(&self) -> String {
        // Every value of a scenario has a TOML form: floats (NaN and infinities included),
        // strings, tables; the integers (counts, seeds) that could exceed TOML's i64 are
        // checked by `validate`.
        #[allow(clippy::expect_used)]
        toml::to_string(&self.resolved()).expect("a scenario always serialises")
    }

    /// [`Scenario::to_toml`] with the followers of a generated formation written out.
    pub fn to_toml_explicit(&self) -> String {
        // As `to_toml`: every value has a TOML form.
        #[allow(clippy::expect_used)]
        toml::to_string(&self.resolved_explicit()).expect("a scenario always serialises")
    }

    /// Whether the paper's reported values (Table 2, the trigger ratios, the settle times of
    /// §16) describe a run of this scenario: the proposed controller on the point mass (§4.1),
    /// a Table 1 formation (§15.3, any sign reading), the paper's leader and reference (§15.2)
    /// and its 100 s horizon. Gains, triggers, faults and disturbances may differ: the paper's
    /// values are then what it reports for the same task.
    pub fn in_papers_setting(&self) -> bool {
        self.plant.is_point_mass()
            && matches!(self.formation, FormationSpec::Table1 { .. })
            && self.leader == LeaderParams::default()
            && self.time.horizon == TimeParams::default().horizon
            && self.controller.name() == ControllerSpec::default().name()
    }

    /// The communication graph of the followers (§5).
    pub fn graph(&self) -> Result<CommGraph, ConfigError> {
        let neighbours: Vec<usize> = self.followers().iter().map(|f| f.neighbour).collect();
        CommGraph::from_neighbours(&neighbours).map_err(|mut e| {
            // The graph names `graph.neighbours[k]`; in a scenario that is follower k's field.
            if let Some(rest) = e.field.strip_prefix("graph.neighbours[") {
                if let Some(k) = rest.strip_suffix(']') {
                    e.field = format!("formation.followers[{k}].neighbour");
                }
            } else {
                e.field = "formation.followers".into();
            }
            e
        })
    }

    /// Checks that the disturbance sums stay finite over the run: ω·t + φ up to the horizon and
    /// the sum of each channel's amplitudes (finite terms can still overflow together).
    fn check_disturbance_arithmetic(&self) -> Result<(), ConfigError> {
        let d = &self.disturbance;
        let horizon = self.time.horizon;
        for (name, terms) in [
            ("d_u", &d.d_u),
            ("d_r", &d.d_r),
            ("follower_u", &d.follower_u),
            ("follower_psi", &d.follower_psi),
        ] {
            let mut total = 0.0_f64;
            for (k, s) in terms.iter().enumerate() {
                let argument = s.omega.abs() * horizon + s.phase.abs();
                if !argument.is_finite() {
                    return Err(ConfigError::new(
                        format!("disturbance.{name}[{k}].omega"),
                        format!(
                            "|ω|·horizon + |φ| overflows (ω = {}, horizon = {horizon} s, φ = {})",
                            show(s.omega),
                            show(s.phase)
                        ),
                    ));
                }
                total += s.amplitude.abs();
                if !total.is_finite() {
                    return Err(ConfigError::new(
                        format!("disturbance.{name}[{k}].amplitude"),
                        "the amplitudes of the channel add up to more than the largest finite number",
                    ));
                }
            }
        }
        Ok(())
    }

    /// Checks `[record]`: a step of at least 1, and vertex ids that are simulated (1..=n, and
    /// 0 when the leader is).
    fn check_record(&self, followers: usize) -> Result<(), ConfigError> {
        if self.record.every == 0 {
            return Err(ConfigError::new(
                "record.every",
                "must be at least 1 (every k-th step is written; 1 writes all)",
            ));
        }
        let leader = self.leader.mode == LeaderMode::Controlled;
        if let Some((k, id)) = self
            .record
            .agents
            .iter()
            .enumerate()
            .find(|(_, &id)| id > followers || (id == 0 && !leader))
        {
            let lowest = if leader { 0 } else { 1 };
            return Err(ConfigError::new(
                format!("record.agents[{k}]"),
                format!("agent {id} is not simulated (agents are {lowest}..={followers})"),
            ));
        }
        Ok(())
    }

    /// Checks that each robust term dominates its trigger: γ̄ > γ + φ (§11.1).
    fn check_robust_terms(&self, robust: RobustTerms) -> Result<(), ConfigError> {
        for (field, robust, trig, trigger) in [
            (
                "controller.yaw_rate.robust_gain",
                robust.yaw.gain,
                &self.trigger.yaw,
                "trigger.yaw",
            ),
            (
                "controller.speed.robust_gain",
                robust.thrust.gain,
                &self.trigger.thrust,
                "trigger.thrust",
            ),
        ] {
            let sum = trig.gamma + trig.phi;
            if robust <= sum {
                return Err(ConfigError::new(
                    field,
                    format!(
                        "γ̄ must exceed {trigger}.gamma + {trigger}.phi = {} + {} = {} (§11.1) (got {robust}); raise γ̄ or lower the trigger thresholds",
                        trig.gamma,
                        trig.phi,
                        (sum * 1e9).round() / 1e9
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks every field and the rules between fields (counted, see
    /// [`validations_so_far`]). [`Scenario::validated`] keeps the proof.
    pub fn validate(&self) -> Result<(), ConfigError> {
        VALIDATIONS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.check()
    }

    /// The scenario as a [`ValidatedScenario`], what the engine runs, if it is valid.
    pub fn validated(self) -> Result<ValidatedScenario, ConfigError> {
        self.validate()?;
        Ok(ValidatedScenario(self))
    }

    /// The checks of [`Scenario::validate`].
    fn check(&self) -> Result<(), ConfigError> {
        self.time.validate().map_err(|e| e.within("time"))?;
        let h = self.time.h;
        // The divergence limits first: the initial states are checked against them.
        let d = &self.divergence;
        require_positive("divergence.max_position_error", d.max_position_error)?;
        require_positive("divergence.max_speed", d.max_speed)?;
        require_positive("divergence.max_yaw_rate", d.max_yaw_rate)?;
        self.leader
            .trajectory
            .validate()
            .map_err(|e| e.within("leader.trajectory"))?;
        if let FormationSpec::Generated(g) = &self.formation {
            g.validate().map_err(|e| e.within("formation"))?;
        }
        let followers = self.followers();
        if followers.is_empty() {
            return Err(ConfigError::new(
                "formation.followers",
                "needs at least one follower",
            ));
        }
        for (k, f) in followers.iter().enumerate() {
            let field = |name: &str| format!("formation.followers[{k}].{name}");
            for (name, v) in [
                ("initial.x", f.initial.x),
                ("initial.y", f.initial.y),
                ("initial.psi", f.initial.psi),
                ("initial.u", f.initial.u),
                ("initial.r", f.initial.r),
                ("offset[0]", f.offset[0]),
                ("offset[1]", f.offset[1]),
            ] {
                require_finite(&field(name), v)?;
            }
            if let Some(fault) = &f.fault {
                fault.validate().map_err(|e| e.within(&field("fault")))?;
            }
            // A start beyond the divergence limits would be reported as a divergence at once.
            let d = &self.divergence;
            for (name, v, limit, limit_name) in [
                ("initial.u", f.initial.u, d.max_speed, "max_speed"),
                ("initial.r", f.initial.r, d.max_yaw_rate, "max_yaw_rate"),
            ] {
                if v.abs() > limit {
                    return Err(ConfigError::new(
                        field(name),
                        format!(
                            "|{v}| exceeds divergence.{limit_name} = {limit}: the run would diverge at its first step; start within the limit or raise it"
                        ),
                    ));
                }
            }
        }
        self.graph()?;
        check_distinct_slots(&followers, self.leader.mode == LeaderMode::Controlled)?;
        let end = self.leader.trajectory.at(self.time.horizon);
        if ![end.x, end.y, end.speed, end.course]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(ConfigError::new(
                "leader.trajectory",
                format!(
                    "the reference is not finite at the horizon t = {} s (position ({}, {}), speed {})",
                    self.time.horizon, end.x, end.y, end.speed
                ),
            ));
        }
        self.controller
            .validate(h)
            .map_err(|e| e.within("controller"))?;
        self.plant.validate(h).map_err(|e| e.within("plant"))?;
        self.flown_controller()?;
        if self.engine.arithmetic == Arithmetic::Fast && self.controller.build_lanes().is_none() {
            return Err(ConfigError::new(
                "engine.arithmetic",
                format!(
                    "\"fast\" needs a lane version of the law (eight agents per call, `Law::lanes`), which controller type \"{}\" does not have; use \"exact\"",
                    self.controller.name()
                ),
            ));
        }
        self.trigger
            .yaw
            .validate()
            .map_err(|e| e.within("trigger.yaw"))?;
        self.trigger
            .thrust
            .validate()
            .map_err(|e| e.within("trigger.thrust"))?;
        if let Some(robust) = self.controller.robust_terms() {
            self.check_robust_terms(robust)?;
        }
        self.check_record(followers.len())?;
        if let Some(net) = &self.network {
            // Every follower receives an edge, and the controlled leader one from the
            // reference.
            let controlled = self.leader.mode == LeaderMode::Controlled;
            let n = followers.len();
            let vertex = |v: usize| (1..=n).contains(&v) || (controlled && v == 0);
            net.validate(h, &vertex).map_err(|e| e.within("network"))?;
        }
        self.fault.validate().map_err(|e| e.within("fault"))?;
        self.disturbance
            .validate()
            .map_err(|e| e.within("disturbance"))?;
        self.check_disturbance_arithmetic()?;
        for (name, v) in [
            ("actuator.thrust_max", self.actuator.thrust_max),
            ("actuator.torque_max", self.actuator.torque_max),
        ] {
            if let Some(v) = v {
                require_positive(name, v)?;
            }
        }
        let m = &self.metrics;
        require_positive("metrics.position_tolerance", m.position_tolerance)?;
        require_positive("metrics.speed_tolerance", m.speed_tolerance)?;
        require_positive("metrics.heading_tolerance", m.heading_tolerance)?;
        require_positive("metrics.tail_window", m.tail_window)?;
        require_non_negative("metrics.iae_from", m.iae_from)?;
        if m.iae_from > self.time.horizon {
            return Err(ConfigError::new(
                "metrics.iae_from",
                format!(
                    "must not exceed the horizon {} s (got {})",
                    self.time.horizon, m.iae_from
                ),
            ));
        }
        Ok(())
    }
}

/// Scenarios validated in this process (a diagnostic for tests that count validations).
static VALIDATIONS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// How many times [`Scenario::validate`] ran in this process, on any thread: lets a test check
/// that a command validates each scenario once (run such a test alone in its process).
pub fn validations_so_far() -> u64 {
    VALIDATIONS.load(std::sync::atomic::Ordering::Relaxed)
}

/// A scenario that passed [`Scenario::validate`]: what the engine runs. Read it as a
/// [`Scenario`] (it dereferences to one); change it only by taking it apart
/// ([`ValidatedScenario::into_inner`]) and validating the result again.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidatedScenario(Scenario);

impl ValidatedScenario {
    /// The scenario, to change it (validate the result again to run it).
    pub fn into_inner(self) -> Scenario {
        self.0
    }
}

impl std::ops::Deref for ValidatedScenario {
    type Target = Scenario;
    fn deref(&self) -> &Scenario {
        &self.0
    }
}

impl AsRef<Scenario> for ValidatedScenario {
    fn as_ref(&self) -> &Scenario {
        &self.0
    }
}

/// Checks that no two followers fly to the same point, nor onto a simulated (`controlled`)
/// leader: slot s_k = Δ_k + s_j of the vertex j follower k tracks (s_0 = 0, the leader), for a
/// graph already known to be a tree. (A virtual leader is only a point: a follower may fly it.)
fn check_distinct_slots(followers: &[FollowerSpec], controlled: bool) -> Result<(), ConfigError> {
    use std::collections::HashMap;
    let n = followers.len();
    let mut slots: Vec<Option<[f64; 2]>> = vec![None; n + 1];
    slots[0] = Some([0.0, 0.0]);
    let mut chain = Vec::new();
    for k in 1..=n {
        let mut v = k;
        while slots[v].is_none() && chain.len() <= n {
            chain.push(v);
            v = followers[v - 1].neighbour;
        }
        while let Some(u) = chain.pop() {
            let base = slots[followers[u - 1].neighbour].unwrap_or([0.0, 0.0]);
            let o = followers[u - 1].offset;
            slots[u] = Some([base[0] + o[0], base[1] + o[1]]);
        }
    }
    // +0.0 makes −0 and 0 the same key.
    let mut seen: HashMap<[u64; 2], usize> = HashMap::with_capacity(n);
    for (k, slot) in slots.iter().enumerate().skip(1) {
        let s = slot.unwrap_or([0.0, 0.0]);
        let key = [(s[0] + 0.0).to_bits(), (s[1] + 0.0).to_bits()];
        if let Some(&j) = seen.get(&key) {
            return Err(ConfigError::new(
                format!("formation.followers[{}].offset", k - 1),
                format!(
                    "follower {k} would hold the same slot ({}, {}) relative to the leader as follower {j}; two UAVs cannot fly to one point",
                    s[0], s[1]
                ),
            ));
        }
        if controlled && s == [0.0, 0.0] {
            return Err(ConfigError::new(
                format!("formation.followers[{}].offset", k - 1),
                format!("follower {k} would hold the controlled leader's own slot (0, 0); give it a non-zero offset"),
            ));
        }
        seen.insert(key, k);
    }
    Ok(())
}

#[cfg(test)]
mod formation_count_tests {
    use super::*;

    /// `count` is the length of the list `followers_for` builds, for every kind of formation.
    #[test]
    fn count_is_the_number_of_followers_built() {
        let trajectory = Trajectory::default();
        let mut kinds = vec![
            FormationSpec::default(),
            FormationSpec::Explicit {
                followers: Scenario::paper().followers()[..2].to_vec(),
            },
        ];
        for count in [1, 7, 300] {
            kinds.push(FormationSpec::Generated(GeneratedFormation {
                count,
                ..GeneratedFormation::default()
            }));
        }
        for f in kinds {
            assert_eq!(f.count(), f.followers_for(&trajectory).len(), "{f:?}");
        }
    }
}
