//! Command-line scaling of a scenario (`echelon run --agents N --formation P --graph G
//! --seed S --horizon T --desired-motion M --plant P`): the typed overrides that turn any
//! formation into a generated or re-wired one, and choose the horizon, the tracking mode and
//! the plant.

use crate::scenario::{Arithmetic, FormationSpec, Scenario, TimeseriesFormat};
use crate::ConfigError;
use echelon_model::formation::{
    rewire, DesiredMotion, FormationPattern, GeneratedFormation, GraphPattern,
};

/// Changes that scale a scenario from the command line (`echelon run --agents N …`). Every
/// field left `None` keeps the scenario's value.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ScaleOverrides {
    /// Number of followers: the formation becomes (or stays) generated with this count.
    pub count: Option<usize>,
    /// Pattern: the formation becomes (or stays) generated with this pattern.
    pub pattern: Option<FormationPattern>,
    /// Graph: a generated formation gets it; an explicit or Table 1 formation is re-wired
    /// onto it keeping every slot ([`rewire`]).
    pub graph: Option<GraphPattern>,
    /// Seed of a generated formation.
    pub seed: Option<u64>,
    /// Horizon T_end \[s\].
    pub horizon: Option<f64>,
    /// How desired points move in multi-hop graphs (`\[tracking\] desired_motion`).
    pub desired_motion: Option<DesiredMotion>,
    /// The plant every agent flies, by registered name (its options kept when it already is
    /// that plant, else its defaults; [`crate::plant::PlantSpec::named`]).
    pub plant: Option<String>,
    /// Write every k-th step to `timeseries.csv` (`record.every`).
    pub record_every: Option<u64>,
    /// Write only these agents (`record.agents`).
    pub record_agents: Option<Vec<usize>>,
    /// The time series' file format (`record.format`).
    pub timeseries: Option<TimeseriesFormat>,
    /// The control law's arithmetic (`engine.arithmetic`).
    pub arithmetic: Option<Arithmetic>,
}

impl ScaleOverrides {
    /// Whether nothing is overridden.
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }

    /// Applies the overrides to `scenario` (not validated here: validate afterwards) and
    /// returns what changed the run, for the scenario's name (`agents=1000`, `plant=fixed_wing`;
    /// the recording settings change outputs, not the run, and are not named).
    ///
    /// A Table 1 or explicit formation given a count or a pattern becomes a generated one
    /// (pattern `v` and the scenario's follower count unless given; graph `star` unless
    /// given); one given only a graph is re-wired. A seed needs a generated formation.
    pub fn apply(&self, scenario: &mut Scenario) -> Result<Vec<String>, ConfigError> {
        let before = scenario.clone();
        self.apply_options(scenario)?;
        let mut changed = Vec::new();
        let mut note = |differs: bool, what: String| {
            if differs {
                changed.push(what);
            }
        };
        note(
            scenario.time != before.time,
            format!("horizon={}", scenario.time.horizon),
        );
        note(
            scenario.tracking != before.tracking,
            format!("desired_motion={:?}", scenario.tracking.desired_motion).to_lowercase(),
        );
        note(
            scenario.plant != before.plant,
            format!("plant={}", scenario.plant.name()),
        );
        note(
            scenario.engine != before.engine,
            format!("arithmetic={}", scenario.engine.arithmetic.name()),
        );
        if scenario.formation != before.formation {
            changed.extend(
                [
                    self.count.map(|n| format!("agents={n}")),
                    self.pattern
                        .map(|p| format!("formation={p:?}").to_lowercase()),
                    self.graph.map(|g| format!("graph={g:?}").to_lowercase()),
                    self.seed.map(|s| format!("seed={s}")),
                ]
                .into_iter()
                .flatten(),
            );
        }
        Ok(changed)
    }

    fn apply_options(&self, scenario: &mut Scenario) -> Result<(), ConfigError> {
        if let Some(h) = self.horizon {
            scenario.time.horizon = h;
        }
        if let Some(m) = self.desired_motion {
            scenario.tracking.desired_motion = m;
        }
        if let Some(name) = &self.plant {
            scenario.plant = scenario.plant.named(name)?;
        }
        if let Some(every) = self.record_every {
            scenario.record.every = every;
        }
        if let Some(agents) = &self.record_agents {
            scenario.record.agents.clone_from(agents);
        }
        if let Some(format) = self.timeseries {
            scenario.record.format = format;
        }
        if let Some(arithmetic) = self.arithmetic {
            scenario.engine.arithmetic = arithmetic;
        }
        let generate = self.count.is_some() || self.pattern.is_some();
        match &mut scenario.formation {
            FormationSpec::Generated(g) => {
                self.apply_to_generated(g);
            }
            _ if generate => {
                let count = match self.count {
                    Some(n) => n,
                    None => scenario.formation.count(),
                };
                let mut g = GeneratedFormation {
                    count,
                    ..GeneratedFormation::default()
                };
                self.apply_to_generated(&mut g);
                scenario.formation = FormationSpec::Generated(g);
            }
            _ => {
                if self.seed.is_some() {
                    return Err(ConfigError::new(
                        "formation.seed",
                        "only a generated formation has a seed; also give a count or a pattern",
                    ));
                }
                if let Some(graph) = self.graph {
                    let followers = rewire(&scenario.followers(), graph, 2)?;
                    scenario.formation = FormationSpec::Explicit { followers };
                }
            }
        }
        Ok(())
    }

    fn apply_to_generated(&self, g: &mut GeneratedFormation) {
        if let Some(n) = self.count {
            g.count = n;
        }
        if let Some(p) = self.pattern {
            g.pattern = p;
        }
        if let Some(graph) = self.graph {
            g.graph = graph;
        }
        if let Some(seed) = self.seed {
            g.seed = seed;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_scale_any_scenario() {
        // The paper's three followers become 40 in a V, star graph, same horizon.
        let mut s = Scenario::paper();
        ScaleOverrides {
            count: Some(40),
            ..ScaleOverrides::default()
        }
        .apply(&mut s)
        .unwrap();
        s.validate().unwrap();
        let FormationSpec::Generated(g) = &s.formation else {
            panic!("expected a generated formation")
        };
        assert_eq!(
            (g.count, g.pattern, g.graph),
            (40, FormationPattern::V, GraphPattern::Star)
        );
        assert_eq!(s.followers().len(), 40);
        // On a generated formation each field is replaced on its own.
        ScaleOverrides {
            graph: Some(GraphPattern::Chain),
            horizon: Some(5.0),
            seed: Some(3),
            ..ScaleOverrides::default()
        }
        .apply(&mut s)
        .unwrap();
        let FormationSpec::Generated(g) = &s.formation else {
            panic!("expected a generated formation")
        };
        assert_eq!((g.count, g.graph, g.seed), (40, GraphPattern::Chain, 3));
        assert_eq!(s.time.horizon, 5.0);
        // A graph alone re-wires Table 1, keeping its slots; a seed alone is refused.
        let mut paper = Scenario::paper();
        ScaleOverrides {
            graph: Some(GraphPattern::Chain),
            ..ScaleOverrides::default()
        }
        .apply(&mut paper)
        .unwrap();
        paper.validate().unwrap();
        let f = paper.followers();
        assert_eq!(f.iter().map(|f| f.neighbour).collect::<Vec<_>>(), [0, 1, 2]);
        // Table 1 slots (−40, 40), (−40, −40), (80, 0): chained offsets are their differences.
        assert_eq!(f[1].offset, [0.0, -80.0]);
        assert_eq!(f[2].offset, [120.0, 40.0]);
        let err = ScaleOverrides {
            seed: Some(1),
            ..ScaleOverrides::default()
        }
        .apply(&mut Scenario::paper())
        .unwrap_err();
        assert_eq!(err.field, "formation.seed");
        // An invalid count is caught by the scenario's validation, naming the field.
        let mut s = Scenario::paper();
        ScaleOverrides {
            count: Some(0),
            ..ScaleOverrides::default()
        }
        .apply(&mut s)
        .unwrap();
        assert_eq!(s.validate().unwrap_err().field, "formation.count");
    }

    #[test]
    fn scenario_files_describe_generated_formations() {
        let text = r#"
            [time]
            horizon = 1.0
            [formation]
            source = "generated"
            pattern = "circle"
            count = 12
            graph = "nearest"
            seed = 5
        "#;
        let s = Scenario::from_toml(text).unwrap();
        assert_eq!(s.followers().len(), 12);
        // The saved scenario keeps the generator and gives the same followers; the explicit
        // form lists them, and gives the same followers too.
        let saved = Scenario::from_toml(&s.to_toml()).unwrap();
        assert_eq!(saved.formation, s.formation);
        assert_eq!(saved.followers(), s.followers());
        let listed = Scenario::from_toml(&s.to_toml_explicit()).unwrap();
        assert!(matches!(listed.formation, FormationSpec::Explicit { .. }));
        assert_eq!(listed.followers(), s.followers());
        // Unknown keys and bad values are refused, naming the field.
        let typo = text.replace("seed = 5", "sead = 5");
        assert!(Scenario::from_toml(&typo).is_err());
        let bad = text.replace("count = 12", "count = 0");
        let err = Scenario::parse_toml(&bad).unwrap().validate().unwrap_err();
        assert_eq!(err.field, "formation.count");
        // Placed around the scenario's own leader: a straight trajectory moves the formation.
        let straight = format!(
            "{text}\n[leader]\ntrajectory = {{ type = \"straight\", x0 = 1000.0, y0 = 0.0, heading = 0.0, speed = 15.0 }}\n"
        );
        let s2 = Scenario::from_toml(&straight).unwrap();
        let f = &s2.followers()[0];
        assert!((f.initial.x - 1000.0).abs() < 200.0 && (f.initial.u - 15.0).abs() <= 0.5);
    }
}
