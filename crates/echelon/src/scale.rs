//! Command-line options that scale any scenario (`--agents`, `--horizon`, `--formation`,
//! `--graph`, `--seed`), the worker-thread count, and the fleet summary printed for swarms.

use clap::Args;
use echelon_model::formation::{DesiredMotion, FormationPattern, GraphPattern};
use echelon_scenario::scale::ScaleOverrides;
use echelon_scenario::scenario::Scenario;
use echelon_sim::metrics::Summary;
use std::fmt::Write as _;
use std::path::PathBuf;

/// The scenario of `run`, `compare` and `fidelity`: a file (or the embedded paper scenario)
/// and the presets applied on top of it.
#[derive(Args, Debug, Clone, Default)]
pub struct ScenarioArgs {
    /// Scenario file (TOML). Without it, the embedded paper scenario runs.
    pub scenario: Option<PathBuf>,
    /// Apply a named preset on top of the scenario (repeatable; see `echelon presets`).
    #[arg(long = "preset", value_name = "NAME")]
    pub presets: Vec<String>,
}

/// Options of `run`, `compare` and `fidelity` that scale the scenario and choose the threads.
#[derive(Args, Debug, Clone, Default)]
pub struct ScaleArgs {
    /// Fly N followers: the formation becomes a generated one (pattern `v` and the star graph
    /// unless --formation / --graph say otherwise).
    #[arg(long, value_name = "N")]
    pub agents: Option<usize>,
    /// Horizon T_end \[s\] (a whole number of steps h).
    #[arg(long, value_name = "SECONDS")]
    pub horizon: Option<f64>,
    /// Formation pattern of a generated formation: line, column, v, echelon, grid, circle,
    /// random.
    #[arg(long, value_name = "NAME")]
    pub formation: Option<String>,
    /// Communication graph: star, chain, tree, nearest. An explicit or Table 1 formation is
    /// re-wired onto it, keeping every slot.
    #[arg(long, value_name = "NAME")]
    pub graph: Option<String>,
    /// Seed of a generated formation (the `random` pattern and the start spread).
    #[arg(long, value_name = "SEED")]
    pub seed: Option<u64>,
    /// How a follower tracking another follower sees its desired point move: `neighbour`
    /// (that follower's heading and speed, §7.1) or `relayed` (the reference's, relayed down
    /// the graph; keeps deep chains stable). Sets `\[tracking\] desired_motion`.
    #[arg(long, value_name = "NAME")]
    pub desired_motion: Option<String>,
    /// What the agents fly: `point_mass` (§4.1) or `fixed_wing` (the 6-DOF Aerosonde behind
    /// its autopilot; docs/architecture.md, "6-DOF plant"). Sets `\[plant\] type`.
    #[arg(long, value_name = "NAME")]
    pub plant: Option<String>,
    /// Worker threads (default: one per core). Results are bit-identical for any number.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

impl ScaleArgs {
    /// The overrides these options describe; unknown names are errors listing the known ones.
    pub fn overrides(&self) -> Result<ScaleOverrides, String> {
        let pattern = self
            .formation
            .as_deref()
            .map(FormationPattern::from_name)
            .transpose()
            .map_err(|e| format!("--formation: {}", e.reason))?;
        let graph = self
            .graph
            .as_deref()
            .map(GraphPattern::from_name)
            .transpose()
            .map_err(|e| format!("--graph: {}", e.reason))?;
        Ok(ScaleOverrides {
            count: self.agents,
            pattern,
            graph,
            seed: self.seed,
            horizon: self.horizon,
        })
    }

    /// Applies the overrides to `scenario` and validates the result.
    pub fn apply(&self, scenario: &mut Scenario) -> Result<(), String> {
        let overrides = self.overrides()?;
        let motion = match self.desired_motion.as_deref() {
            None => None,
            Some("neighbour") => Some(DesiredMotion::Neighbour),
            Some("relayed") => Some(DesiredMotion::Relayed),
            Some(other) => {
                return Err(format!(
                    "--desired-motion: unknown `{other}`; known: neighbour, relayed"
                ))
            }
        };
        if let Some(m) = motion {
            scenario.tracking.desired_motion = m;
        }
        if let Some(name) = self.plant.as_deref() {
            set_plant(scenario, name)?;
        }
        if overrides.is_empty() && motion.is_none() && self.plant.is_none() {
            return Ok(());
        }
        overrides
            .apply(scenario)
            .map_err(|e| format!("command-line overrides: {e}"))?;
        scenario
            .validate()
            .map_err(|e| format!("scenario after the command-line overrides: {e}"))
    }

    /// Runs `f` like [`Self::install`] and turns the outcome into the value or the exit status
    /// (a bad `--threads` is a usage error, a failed run an I/O error), printing the error.
    pub fn run_or_exit<T: Send>(
        &self,
        f: impl FnOnce() -> anyhow::Result<T> + Send,
    ) -> Result<T, u8> {
        match self.install(f) {
            Ok(Ok(value)) => Ok(value),
            Ok(Err(e)) => {
                eprintln!("error: {e:#}");
                Err(crate::EXIT_IO)
            }
            Err(e) => {
                eprintln!("error: {e}");
                Err(crate::EXIT_BAD_SCENARIO)
            }
        }
    }

    /// Runs `f` on a pool of `--threads` threads, or on the global pool when not given.
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> Result<R, String> {
        match self.threads {
            None => Ok(f()),
            Some(0) => Err("--threads: must be at least 1".into()),
            Some(n) => rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map(|pool| pool.install(f))
                .map_err(|e| format!("--threads {n}: cannot start the thread pool: {e}")),
        }
    }
}

/// Makes every agent of `scenario` fly the plant `name` (`point_mass` or `fixed_wing`, keeping
/// the scenario's fixed-wing options); an unknown name is a `--plant` error. The caller
/// validates the result (the fixed-wing plant needs a short step).
pub fn set_plant(scenario: &mut Scenario, name: &str) -> Result<(), String> {
    scenario.plant = scenario
        .plant
        .named(name)
        .map_err(|e| format!("--plant: {}", e.reason))?;
    Ok(())
}

/// The `--plant` name of what `scenario`'s agents fly: `point_mass` or `fixed_wing`.
pub fn plant_name(scenario: &Scenario) -> &'static str {
    if scenario.plant.is_point_mass() {
        "point_mass"
    } else {
        "fixed_wing"
    }
}

/// Checks `--record-agents` against the vertices of `scenario` (1..=n, and 0 when the leader
/// is simulated).
pub fn check_record_agents(scenario: &Scenario, ids: &[usize]) -> Result<(), String> {
    let n = scenario.followers().len();
    let leader = scenario.leader.mode == echelon_scenario::scenario::LeaderMode::Controlled;
    for &id in ids {
        if id > n || (id == 0 && !leader) {
            let lowest = if leader { 0 } else { 1 };
            return Err(format!(
                "--record-agents: agent {id} is not simulated (agents are {lowest}..={n})"
            ));
        }
    }
    Ok(())
}

/// Graphs deeper than this, with `desired_motion = "neighbour"`, get a warning: heading
/// transients grow along each hop (docs/architecture.md, "Multi-hop formations").
pub const DEEP_GRAPH: usize = 5;

/// A warning for a deep graph whose desired points move with the neighbours, or None.
pub fn deep_graph_warning(scenario: &Scenario) -> Option<String> {
    if scenario.tracking.desired_motion != DesiredMotion::Neighbour {
        return None;
    }
    let depth = scenario.graph().ok()?.max_depth();
    (depth > DEEP_GRAPH).then(|| {
        format!(
            "warning: the graph is {depth} hops deep and desired points move with their \
             neighbours (tracking.desired_motion = \"neighbour\"); chains deeper than about \
             {DEEP_GRAPH} hops amplify heading transients and leave their bounds. \
             --desired-motion relayed keeps them stable (docs/architecture.md)"
        )
    })
}

/// Every warning `run`, `compare` and `fidelity` print about a valid scenario that is
/// unlikely to do what is meant.
pub fn scenario_warnings(scenario: &Scenario) -> Vec<String> {
    let mut warnings: Vec<String> = deep_graph_warning(scenario).into_iter().collect();
    warnings.extend(
        scenario
            .plant
            .warnings(&scenario.leader.trajectory, scenario.time.horizon),
    );
    warnings
}

/// Above this many followers the report shows fleet figures instead of one row per follower.
pub const FLEET_REPORT_ABOVE: usize = 12;

/// Fleet figures of a swarm run: bounds, errors, events, settle times, in a few lines.
pub fn fleet_report(summary: &Summary) -> String {
    let a = &summary.agents;
    let n = a.len().max(1) as f64;
    let held = a.iter().filter(|x| x.bound.violation_steps == 0).count();
    let worst = a
        .iter()
        .map(|x| x.bound.max_ratio_x.max(x.bound.max_ratio_y))
        .fold(0.0, f64::max);
    let tail = a
        .iter()
        .map(|x| x.tail.max_abs_e_x.max(x.tail.max_abs_e_y))
        .fold(0.0, f64::max);
    let settled = |f: fn(&echelon_sim::metrics::AgentSummary) -> Option<f64>| {
        let times: Vec<f64> = a.iter().filter_map(f).collect();
        let latest = times.iter().copied().fold(0.0, f64::max);
        (times.len(), latest)
    };
    let (sx, tx) = settled(|x| x.settle.x);
    let (sy, ty) = settled(|x| x.settle.y);
    let events: u64 = a
        .iter()
        .map(|x| x.events.heading.count + x.events.velocity.count)
        .sum();
    let iae: f64 = a
        .iter()
        .map(|x| x.tracking.iae_x + x.tracking.iae_y)
        .sum::<f64>();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "scenario {} · controller {} · {} after {} of {} steps (h = {} s) · {} followers",
        summary.scenario,
        summary.controller,
        summary.status,
        summary.steps_completed,
        summary.steps,
        summary.h,
        a.len()
    );
    let _ = writeln!(
        s,
        "bounds held by {held}/{} followers; worst max|e|/b = {worst:.3}; final-window max|e| = {tail:.3} m",
        a.len()
    );
    let _ = writeln!(
        s,
        "settled: x {sx}/{} (latest {tx:.1} s), y {sy}/{} (latest {ty:.1} s); mean IAE x+y {:.2} m·s",
        a.len(),
        a.len(),
        iae / n
    );
    let _ = writeln!(
        s,
        "events {events} ({:.1} per follower); fleet trigger ratio {:.1} % (per-follower figures in summary.json)",
        events as f64 / n,
        100.0 * summary.fleet_trigger_ratio_mean
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fixed-wing warnings: turbulence with a speed loop on the reference model, and a
    /// wind in which the aircraft cannot fly the reference's ground speed.
    #[test]
    fn fixed_wing_warnings_name_turbulence_and_infeasible_winds() {
        use echelon_model::plant::fixed_wing::{
            DrydenParams, FixedWingModel, FixedWingParams, RateFeedback,
        };
        use echelon_scenario::plant::PlantSpec;
        let mut s = Scenario::paper();
        assert!(scenario_warnings(&s).is_empty());
        let with = |params: FixedWingParams| {
            let mut t = s.clone();
            t.plant = PlantSpec::of::<FixedWingModel>(params);
            scenario_warnings(&t)
        };
        assert!(with(FixedWingParams::default()).is_empty());
        let turbulent = FixedWingParams {
            turbulence: Some(DrydenParams::default()),
            ..FixedWingParams::default()
        };
        let w = with(turbulent.clone());
        assert!(w.len() == 1 && w[0].contains("measured_speed"), "{w:?}");
        for feedback in [RateFeedback::MeasuredSpeed, RateFeedback::Measured] {
            assert!(with(FixedWingParams {
                rate_feedback: feedback,
                ..turbulent.clone()
            })
            .is_empty());
        }
        // The path heads west at about 20 m/s: a 5 m/s tailwind (air moving west) leaves a
        // slowest ground speed of 23 m/s; a 10 m/s headwind is fine.
        let tail = with(FixedWingParams {
            wind: [0.0, -5.0, 0.0],
            ..FixedWingParams::default()
        });
        assert!(
            tail.len() == 1 && tail[0].contains("cannot fly the reference"),
            "{tail:?}"
        );
        assert!(with(FixedWingParams {
            wind: [0.0, 10.0, 0.0],
            ..FixedWingParams::default()
        })
        .is_empty());
        s.time.horizon = 1.0;
        assert!(scenario_warnings(&s).is_empty());
    }

    #[test]
    fn plant_is_chosen_by_name_and_validated() {
        use echelon_model::plant::fixed_wing::{FixedWingModel, FixedWingParams};
        use echelon_scenario::plant::PlantSpec;
        let fw = ScaleArgs {
            plant: Some("fixed_wing".into()),
            ..ScaleArgs::default()
        };
        let mut s = Scenario::paper();
        fw.apply(&mut s).unwrap();
        assert_eq!(
            s.plant,
            PlantSpec::of::<FixedWingModel>(FixedWingParams::default())
        );
        // Back to the point mass.
        let pm = ScaleArgs {
            plant: Some("point_mass".into()),
            ..ScaleArgs::default()
        };
        pm.apply(&mut s).unwrap();
        assert_eq!(s.plant, PlantSpec::default());
        let bad = ScaleArgs {
            plant: Some("helicopter".into()),
            ..ScaleArgs::default()
        };
        let err = bad.apply(&mut s).unwrap_err();
        assert!(
            err.starts_with("--plant: unknown plant `helicopter`"),
            "{err}"
        );
        // The fixed-wing plant refuses steps the autopilot was not designed for.
        s.time.h = 0.05;
        s.time.horizon = 1.0;
        let err = fw.apply(&mut s).unwrap_err();
        assert!(err.contains("plant.type"), "{err}");
    }

    #[test]
    fn names_are_checked_and_overrides_validated() {
        let bad = ScaleArgs {
            formation: Some("hexagon".into()),
            ..ScaleArgs::default()
        };
        let err = bad.apply(&mut Scenario::paper()).unwrap_err();
        assert!(
            err.starts_with("--formation: unknown pattern `hexagon`"),
            "{err}"
        );
        let zero = ScaleArgs {
            agents: Some(0),
            ..ScaleArgs::default()
        };
        let err = zero.apply(&mut Scenario::paper()).unwrap_err();
        assert!(err.contains("formation.count"), "{err}");
        let ok = ScaleArgs {
            agents: Some(30),
            graph: Some("tree".into()),
            horizon: Some(2.0),
            ..ScaleArgs::default()
        };
        let mut s = Scenario::paper();
        ok.apply(&mut s).unwrap();
        assert_eq!(s.followers().len(), 30);
        assert_eq!(s.time.steps(), 200);
        assert!(check_record_agents(&s, &[1, 30]).is_ok());
        assert!(check_record_agents(&s, &[31]).is_err());
        assert!(check_record_agents(&s, &[0]).is_err());
        // A 30-follower binary tree is 5 hops deep: no warning; a chain is 30.
        assert!(deep_graph_warning(&s).is_none());
        let chain = ScaleArgs {
            graph: Some("chain".into()),
            ..ScaleArgs::default()
        };
        chain.apply(&mut s).unwrap();
        assert!(deep_graph_warning(&s).unwrap().contains("30 hops deep"));
        let relayed = ScaleArgs {
            desired_motion: Some("relayed".into()),
            ..ScaleArgs::default()
        };
        relayed.apply(&mut s).unwrap();
        assert!(deep_graph_warning(&s).is_none());
        let bad = ScaleArgs {
            desired_motion: Some("leader".into()),
            ..ScaleArgs::default()
        };
        assert!(bad
            .apply(&mut s)
            .unwrap_err()
            .contains("known: neighbour, relayed"));
        assert!(ScaleArgs {
            threads: Some(0),
            ..ScaleArgs::default()
        }
        .install(|| ())
        .is_err());
        assert_eq!(
            ScaleArgs {
                threads: Some(2),
                ..ScaleArgs::default()
            }
            .install(rayon::current_num_threads)
            .unwrap(),
            2
        );
    }
}
