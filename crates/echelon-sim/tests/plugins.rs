//! Plants and laws are plug-ins (issue #11): a new plant is one file (`plugins/unicycle.rs`,
//! a toy Euler unicycle) and a new law one file (`plugins/pursuit.rs`, a toy pursuit law),
//! each made known by one registration line; both are then flown through the ordinary
//! scenario pipeline, engine and observers, named in scenario files, checked with located
//! errors, changed by `--set`, written back and compared like the built-in ones.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "plugins/pursuit.rs"]
mod pursuit;
#[path = "plugins/unicycle.rs"]
mod unicycle;

use echelon_model::plant::PointMassState;
use echelon_scenario::comparison::{entries, scenario_variant};
use echelon_scenario::load::{ScenarioRequest, ScenarioSource};
use echelon_scenario::registry::{self, LawEntry, PlantEntry};
use echelon_scenario::scenario::Scenario;
use echelon_scenario::settings::Setting;
use echelon_sim::engine::{Frame, Observer, Parallelism, RunStatus};
use echelon_sim::session::run_in_memory;
use pursuit::{Pursuit, PursuitParams};
use unicycle::{Unicycle, UnicycleParams};

const SCENARIO: &str = r#"
name = "plug-ins"
[time]
h = 0.01
horizon = 40.0
[leader]
trajectory = { type = "straight", x0 = 0.0, y0 = 0.0, heading = 0.0, speed = 15.0 }
[formation]
source = "generated"
count = 3
pattern = "line"
[controller]
type = "pursuit"
k_heading = 1.5
[controller.guidance]
mode = "robust"
[plant]
type = "unicycle"
speed_max = 30.0
[fault]
thrust = { enabled = false }
torque = { enabled = false }
[disturbance]
enabled = false
"#;

fn request(text: &str, settings: &[&str]) -> ScenarioRequest {
    ScenarioRequest {
        source: ScenarioSource::Text {
            text: text.to_string(),
            origin: "plug-ins.toml".into(),
            base_dir: None,
        },
        settings: settings
            .iter()
            .map(|s| Setting::parse(s).unwrap())
            .collect(),
        ..ScenarioRequest::default()
    }
}

/// Every agent's planar state at every step.
#[derive(Default)]
struct States(Vec<Vec<PointMassState>>);

impl Observer for States {
    fn observe(&mut self, frame: &Frame<'_>) {
        self.0.push(frame.agents.iter().map(|a| a.state).collect());
    }
}

#[test]
fn a_plugin_plant_and_a_plugin_law_fly_through_the_ordinary_pipeline() {
    // The two registration lines.
    registry::register_plant(PlantEntry::of::<Unicycle>()).unwrap();
    registry::register_law(LawEntry::of::<Pursuit>()).unwrap();
    // Names are taken once.
    assert!(registry::register_law(LawEntry::of::<Pursuit>()).is_err());
    assert!(registry::plant_names().contains(&"unicycle"));
    assert!(entries().contains(&"pursuit"));

    // Parsed, checked and validated by the pipeline; the law and the plant are reached by type.
    let s = request(SCENARIO, &["controller.k_speed=2"]).load().unwrap();
    assert_eq!(s.controller.name(), "pursuit");
    assert_eq!(
        s.controller.params::<PursuitParams>(),
        Some(&PursuitParams {
            k_heading: 1.5,
            k_speed: 2.0,
            ..PursuitParams::default()
        })
    );
    assert_eq!(
        s.plant.params::<UnicycleParams>(),
        Some(&UnicycleParams { speed_max: 30.0 })
    );
    assert!(s.plant.description().contains("toy Euler unicycle"));

    // Flown by the engine: every step of every agent is the unicycle's Euler step of the
    // applied inputs (no disturbances here), and the law brings the followers to their slots.
    let mut states = States::default();
    let run = echelon_sim::session::run_recorded(
        &s,
        Parallelism::Serial,
        std::io::sink(),
        echelon_scenario::scenario::RecordParams::default(),
        &mut [&mut states],
    )
    .unwrap();
    assert_eq!(run.status, RunStatus::Completed);
    assert_eq!(run.summary.controller, "pursuit");
    let h = s.time.h;
    for k in 0..states.0.len() - 1 {
        for (a, b) in states.0[k].iter().zip(&states.0[k + 1]) {
            let (sin, cos) = a.psi.sin_cos();
            assert_eq!(b.x, a.x + h * a.u * cos, "step {k}");
            assert_eq!(b.y, a.y + h * a.u * sin, "step {k}");
            assert!(b.u <= 30.0);
        }
    }
    for a in &run.summary.agents {
        let tail = a.tail.max_abs_e_x.max(a.tail.max_abs_e_y);
        assert!(tail < 0.5, "follower {} ends {tail} m from its slot", a.id);
    }

    // Written back with its type and options, and read again to the same scenario.
    let text = s.to_toml();
    assert!(text.contains("type = \"pursuit\"") && text.contains("type = \"unicycle\""));
    assert_eq!(Scenario::from_toml(&text).unwrap(), s.resolved());

    // Misspelt keys in either section are located and get a suggestion.
    let e = request(&SCENARIO.replace("k_heading", "k_headng"), &[])
        .load()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`controller.k_headng` at line 14") && e.contains("did you mean `k_heading`?"),
        "{e}"
    );
    let e = request(
        &SCENARIO.replace("speed_max = 30.0", "speed_max = -1.0"),
        &[],
    )
    .load()
    .unwrap_err()
    .to_string();
    assert!(e.contains("`plant.speed_max` at line 19"), "{e}");

    // Compared like any law: the proposed law on the same scenario keeps the cascade block
    // and flies the same plant; the pursuit law derived from the proposed one is the default.
    let proposed = scenario_variant(&s, "proposed").unwrap();
    assert_eq!(proposed.controller.guidance(), s.controller.guidance());
    assert_eq!(proposed.plant, s.plant);
    let (status, _, _) = run_in_memory(&proposed, Parallelism::Serial).unwrap();
    assert_eq!(status, RunStatus::Completed);
    let back = scenario_variant(&Scenario::paper(), "pursuit").unwrap();
    assert_eq!(
        back.controller.params::<PursuitParams>(),
        Some(&PursuitParams::default())
    );

    // A law without a lane version is refused by the fast arithmetic, named; a law with
    // one flies the plug-in plant in it.
    let e = request(SCENARIO, &["engine.arithmetic=fast"])
        .load()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("engine.arithmetic") && e.contains("\"pursuit\""),
        "{e}"
    );
    let mut fast = proposed.resolved();
    fast.engine.arithmetic = echelon_scenario::scenario::Arithmetic::Fast;
    let (status, _, _) = run_in_memory(&fast.validated().unwrap(), Parallelism::Serial).unwrap();
    assert_eq!(status, RunStatus::Completed);
}
