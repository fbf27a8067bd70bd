//! The formation flown on 6-DOF Aerosonde followers (`\[plant\] type = "fixed_wing"`): it
//! settles with the robust preset, the run is deterministic for any thread count, and the
//! plant choice round-trips through scenario files.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use echelon_model::formation::{GeneratedFormation, GraphPattern};
use echelon_model::plant::fixed_wing::{FixedWingModel, FixedWingParams, RateFeedback};
use echelon_scenario::plant::PlantSpec;
use echelon_scenario::presets::apply_preset;
use echelon_scenario::scenario::{FormationSpec, Scenario};
use echelon_sim::engine::{Parallelism, RunStatus};
use echelon_sim::metrics::Summary;
use echelon_sixdof::DrydenParams;

/// The paper scenario with the robust preset, `count` generated followers (pattern `v`, star,
/// each within ±1 m, ±0.05 rad and ±0.5 m/s of its slot's motion) on the fixed-wing plant.
fn fixed_wing_scenario(count: usize, horizon: f64) -> Scenario {
    let mut s = Scenario::paper();
    apply_preset(&mut s, "robust").unwrap();
    s.formation = FormationSpec::Generated(GeneratedFormation {
        count,
        ..GeneratedFormation::default()
    });
    s.time.horizon = horizon;
    s.plant = PlantSpec::of::<FixedWingModel>(FixedWingParams::default());
    s.validate().unwrap();
    s
}

fn run(scenario: &Scenario, mode: Parallelism) -> (RunStatus, Summary, Vec<u8>) {
    run_in_memory(&scenario.clone().validated().unwrap(), mode).unwrap()
}

use echelon_sim::session::run_in_memory;

/// Three aircraft with the robust preset for 100 s: every bound held, the tails within
/// [`TAIL_TOLERANCE`], every follower settled within 5 s.
#[test]
fn the_formation_settles_on_six_dof_followers_with_the_robust_preset() {
    let s = fixed_wing_scenario(3, 100.0);
    let (status, summary, _) = run(&s, Parallelism::Serial);
    assert_eq!(status, RunStatus::Completed);
    assert!(summary.bounds_held, "a follower left its bound");
    for a in &summary.agents {
        eprintln!(
            "UAV {}: max|e|/b = {:.4}, {:.4}; tail max |e_x| = {:.4} m, |e_y| = {:.4} m; settle {:?}; ratio {:.4}",
            a.id, a.bound.max_ratio_x, a.bound.max_ratio_y, a.tail.max_abs_e_x, a.tail.max_abs_e_y,
            a.settle, a.trigger_ratio_mean
        );
        assert!(
            a.bound.max_ratio_x < 0.1 && a.bound.max_ratio_y < 0.1,
            "UAV {}",
            a.id
        );
        assert_tail_settled(a);
        assert!(a.settle.x.is_some_and(|t| t < 5.0) && a.settle.y.is_some_and(|t| t < 5.0));
    }
}

/// Tail tolerance on |e_x|, |e_y| over the last 20 s \[m\]: a tenth of the terminal bound
/// b_∞ = 2 m (the run measures up to 0.076 m with the embedded scenario's calibrated triggers,
/// 0.027–0.061 m with the spec's §11.4 ones; docs/results.md, "6-DOF fixed-wing plant").
const TAIL_TOLERANCE: f64 = 0.2;

/// Asserts a follower's tail max |e_x| and |e_y| are below [`TAIL_TOLERANCE`].
fn assert_tail_settled(a: &echelon_sim::metrics::AgentSummary) {
    assert!(
        a.tail.max_abs_e_x < TAIL_TOLERANCE && a.tail.max_abs_e_y < TAIL_TOLERANCE,
        "UAV {}: tail {:?}",
        a.id,
        a.tail
    );
}

/// Swarm size and pools of the thread-count tests. `step_all` in engine.rs cuts the agents
/// into chunks of `max(agents / (4·threads), 16)`: 256 agents on pools of 1, 2, 3 and 4 threads
/// give chunks of 64, 32, 21 and 16 (4, 8, 13 and 16 chunks), so every pool partitions the
/// swarm differently, and differently from the serial loop (one chunk). (With 20 agents, 2
/// and 4 threads both gave chunks of 16 and 4.) The runs are 0.1 s (10 steps) to stay fast.
const SPLIT_AGENTS: usize = 256;
/// The pool sizes of the thread-count tests (see [`SPLIT_AGENTS`]).
const SPLIT_THREADS: [usize; 4] = [1, 2, 3, 4];

/// [`SPLIT_AGENTS`] aircraft of a V wired by nearest neighbours for 0.1 s, so that most track
/// another aircraft, often one of another chunk (another thread): they read its planar view
/// of the previous step.
fn split_scenario(turbulence: Option<u64>) -> Scenario {
    let mut s = match turbulence {
        Some(seed) => turbulent_scenario(SPLIT_AGENTS, 0.1, seed, RateFeedback::MeasuredSpeed),
        None => fixed_wing_scenario(SPLIT_AGENTS, 0.1),
    };
    s.formation = FormationSpec::Generated(GeneratedFormation {
        count: SPLIT_AGENTS,
        graph: GraphPattern::Nearest,
        ..GeneratedFormation::default()
    });
    s.validate().unwrap();
    assert!(s.graph().unwrap().max_depth() >= 3);
    s
}

/// Runs `s` on a rayon pool of `threads` threads, every step on the pool.
fn run_on_pool(s: &Scenario, threads: usize) -> (RunStatus, Summary, Vec<u8>) {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| run(s, Parallelism::Parallel))
}

/// 256 aircraft tracking each other for 0.1 s ([`split_scenario`]): a repeated serial run is
/// identical, and pools of 1–4 threads, each cutting the swarm into other chunks, give the
/// serial status, summary and time series.
#[test]
fn a_fixed_wing_run_is_deterministic_for_any_thread_count() {
    let s = split_scenario(None);
    let (status, summary, csv) = run(&s, Parallelism::Serial);
    assert_eq!(status, RunStatus::Completed);
    assert_eq!(summary.agents.len(), SPLIT_AGENTS);
    let (_, _, again) = run(&s, Parallelism::Serial);
    assert!(csv == again, "a repeated run differs");
    for threads in SPLIT_THREADS {
        let (st, su, bytes) = run_on_pool(&s, threads);
        assert_eq!(st, status);
        assert!(bytes == csv, "{threads} threads change the time series");
        assert_eq!(
            serde_json::to_string(&su).unwrap(),
            serde_json::to_string(&summary).unwrap(),
            "{threads} threads change the summary"
        );
    }
}

/// The plant is written to and read from scenario files (by name, options checked and
/// located), and the aircraft flies differently from the point mass.
#[test]
fn the_fixed_wing_plant_differs_from_the_point_mass_and_round_trips() {
    let fw = fixed_wing_scenario(3, 2.0);
    let mut pm = fw.clone();
    pm.plant = PlantSpec::default();
    // The point-mass scenario file is unchanged by the plant field; the fixed-wing one names it.
    assert!(!pm.to_toml().contains("[plant]"));
    let text = fw.to_toml();
    assert!(text.contains("[plant]") && text.contains("type = \"fixed_wing\""));
    assert_eq!(Scenario::from_toml(&text).unwrap().plant, fw.plant);
    // The plants fly differently (the aircraft's speed is not the commanded one).
    assert!(run(&fw, Parallelism::Serial).2 != run(&pm, Parallelism::Serial).2);
    // Options are checked by name, with the section.
    let bad = Scenario::from_toml("[plant]\ntype = \"fixed_wing\"\nspeed_min = -1.0\n");
    assert!(bad.unwrap_err().to_string().contains("plant.speed_min"));
    // A misspelt option is located (field, line) and a spelling suggested.
    let typo = Scenario::from_toml("[plant]\ntype = \"fixed_wing\"\naltitud = 5.0\n")
        .unwrap_err()
        .to_string();
    assert!(
        typo.contains("`plant.altitud` at line 3") && typo.contains("did you mean `altitude`"),
        "{typo}"
    );
    // The point mass takes no options: a fixed-wing key beside it is an error, not ignored.
    assert!(Scenario::from_toml("[plant]\ntype = \"point_mass\"\naltitude = 5.0\n").is_err());
    assert_eq!(
        Scenario::from_toml("[plant]\ntype = \"point_mass\"\n").unwrap(),
        Scenario::from_toml("").unwrap()
    );
    let coarse = Scenario::from_toml("[time]\nh = 0.05\n[plant]\ntype = \"fixed_wing\"\n");
    assert!(coarse.unwrap_err().to_string().contains("plant.type"));
}

/// The paper's Table 1 start on the aircraft with the `recover` preset, with or without the
/// aircraft's command envelope.
fn table1_on_fixed_wing(command_envelope: bool) -> Summary {
    let mut s = Scenario::paper();
    apply_preset(&mut s, "recover").unwrap();
    s.plant = PlantSpec::of::<FixedWingModel>(FixedWingParams {
        command_envelope,
        ..FixedWingParams::default()
    });
    let (status, summary, _) = run(&s, Parallelism::Serial);
    assert_eq!(status, RunStatus::Completed);
    summary
}

/// Table 1 asks for turns no aircraft can fly (the point mass turns at up to 10 rad/s, the
/// Aerosonde at ≤ 0.32 rad/s): the followers leave the shrinking bound, but with the envelope
/// held (clamped r_d and u_d, no d̂_ψ wind-up) and the `recover` pull capped by the turn rate
/// every follower rejoins its slot; without the envelope the heading estimates wind up and the
/// aircraft circle.
#[test]
fn the_table1_start_flies_on_the_aircraft_only_with_its_envelope_held() {
    let held = table1_on_fixed_wing(true);
    for a in &held.agents {
        eprintln!(
            "envelope held, UAV {}: tail |e| = {:.4}, {:.4} m; settle {:?}; outside {:.2} s",
            a.id, a.tail.max_abs_e_x, a.tail.max_abs_e_y, a.settle, a.bound.violation_time
        );
        assert_tail_settled(a);
        assert!(a.settle.y.is_some_and(|t| t < 60.0), "UAV {}", a.id);
    }
    // The physics does not allow the paper's bound: UAV1 starts facing 84° away from its
    // path and needs a turn radius of 70–216 m against 37 m to its slot.
    assert!(!held.bounds_held);
    let unlimited = table1_on_fixed_wing(false);
    let worst = unlimited
        .agents
        .iter()
        .map(|a| a.tail.max_abs_e_x.max(a.tail.max_abs_e_y))
        .fold(0.0, f64::max);
    assert!(worst > 10.0, "without the envelope the tail is {worst} m");
}

/// Every loop closed on the aircraft (`rate_feedback = "measured"`, V formation, robust
/// preset): with the paper's heading adaptation gain k_ψ1 = 10 the heading loop oscillates
/// against the autopilot's course lag and the followers leave their bounds; with k_ψ1 = 1
/// (estimator natural frequency √k_ψ1 = 1 rad/s instead of 3.2) they hold them and settle.
#[test]
fn closing_every_loop_on_the_aircraft_needs_a_slower_heading_estimator() {
    let run_with = |k1: f64| {
        let mut s = fixed_wing_scenario(3, 100.0);
        s.plant = PlantSpec::of::<FixedWingModel>(FixedWingParams {
            rate_feedback: RateFeedback::Measured,
            ..FixedWingParams::default()
        });
        s.controller
            .params_mut::<echelon_control::ProposedParams>()
            .unwrap()
            .heading
            .k1 = k1;
        let (status, summary, _) = run(&s, Parallelism::Serial);
        assert_eq!(status, RunStatus::Completed);
        summary
    };
    let slow = run_with(1.0);
    assert!(slow.bounds_held, "k_ψ1 = 1: a follower left its bound");
    for a in &slow.agents {
        assert_tail_settled(a);
    }
    let paper = run_with(10.0);
    assert!(
        !paper.bounds_held,
        "k_ψ1 = 10 held every bound on the aircraft's own rates"
    );
}

/// A 10 m/s wind with the air moving east, a headwind for the formation (its path heads
/// 75–105° from north towards the west) and 8 m/s from the north, a crosswind: the autopilot
/// holds the course over ground and the wind triangle turns the reference model's ground speed
/// into an airspeed set-point, so the V formation holds its bounds and settles.
#[test]
fn the_formation_holds_its_bounds_in_a_steady_wind() {
    for wind in [[0.0, 10.0, 0.0], [-8.0, 0.0, 0.0]] {
        let mut s = fixed_wing_scenario(3, 100.0);
        s.plant = PlantSpec::of::<FixedWingModel>(FixedWingParams {
            wind,
            ..FixedWingParams::default()
        });
        let (status, summary, _) = run(&s, Parallelism::Serial);
        assert_eq!(status, RunStatus::Completed);
        assert!(summary.bounds_held, "{wind:?}: a follower left its bound");
        for a in &summary.agents {
            assert_tail_settled(a);
            assert!(
                a.settle.y.is_some_and(|t| t < 10.0),
                "{wind:?}, UAV {}",
                a.id
            );
        }
    }
}

/// The V formation in light Dryden turbulence (σ_u = σ_v = 1.06, σ_w = 0.7 m/s, low altitude).
fn turbulent_scenario(count: usize, horizon: f64, seed: u64, feedback: RateFeedback) -> Scenario {
    let mut s = fixed_wing_scenario(count, horizon);
    s.plant = PlantSpec::of::<FixedWingModel>(FixedWingParams {
        turbulence: Some(DrydenParams::LIGHT_LOW_ALTITUDE),
        turbulence_seed: seed,
        rate_feedback: feedback,
        ..FixedWingParams::default()
    });
    s
}

/// Gusts change the ground speed while the autopilot holds airspeed, and the barrier guidance
/// can correct at most ≈ 0.5 m/s near b_∞ = 2 m. Measuring the aircraft's ground speed
/// (`measured_speed`) lets the speed loop reject the gusts and every follower holds its bound;
/// with the reference model's speed (`reference_model`, the default) they are pushed out.
#[test]
fn in_light_turbulence_the_formation_needs_the_measured_ground_speed() {
    let (status, held, _) = run(
        &turbulent_scenario(3, 100.0, 0, RateFeedback::MeasuredSpeed),
        Parallelism::Serial,
    );
    assert_eq!(status, RunStatus::Completed);
    assert!(
        held.bounds_held,
        "measured_speed: a follower left its bound"
    );
    for a in &held.agents {
        assert_tail_settled(a);
    }
    let (_, blind, _) = run(
        &turbulent_scenario(3, 100.0, 0, RateFeedback::ReferenceModel),
        Parallelism::Serial,
    );
    assert!(
        !blind.bounds_held,
        "reference_model held every bound in turbulence"
    );
}

/// Each aircraft draws its own noise stream from (seed, agent): a turbulent run of 256
/// aircraft tracking each other (0.1 s, [`split_scenario`]) repeats bit for bit on pools of
/// 1–4 threads (each partitioning the swarm differently, see [`SPLIT_AGENTS`]), another seed
/// gives other gusts, and calm air another run.
#[test]
fn turbulence_is_deterministic_for_any_thread_count_and_follows_its_seed() {
    let s = split_scenario(Some(7));
    let (status, _, csv) = run(&s, Parallelism::Serial);
    assert_eq!(status, RunStatus::Completed);
    for threads in SPLIT_THREADS {
        let (_, _, bytes) = run_on_pool(&s, threads);
        assert!(bytes == csv, "{threads} threads change a turbulent run");
    }
    let other = split_scenario(Some(8));
    assert!(
        run(&other, Parallelism::Serial).2 != csv,
        "the seed changes nothing"
    );
    let mut calm = s.clone();
    if let Some(p) = calm.plant.params_mut::<FixedWingParams>() {
        p.turbulence = None;
    }
    assert!(
        run(&calm, Parallelism::Serial).2 != csv,
        "turbulence changes nothing"
    );
}
