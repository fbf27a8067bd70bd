//! The fast arithmetic (`[engine] arithmetic = "fast"`): the control law eight agents per call
//! in SIMD lanes. Deterministic whatever the thread count, close to the exact arithmetic
//! before the event-triggered loop amplifies differences (a law without a lane version is
//! refused: tests/plugins.rs).

// Tests unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::in_pool;

use echelon_model::formation::{FormationPattern, GeneratedFormation, GraphPattern};
use echelon_scenario::controller::ControllerSpec;
use echelon_scenario::scenario::{Arithmetic, FormationSpec, Scenario};
use echelon_sim::engine::{AgentFrame, Frame, Observer, Parallelism, RunStatus, Simulation};
use echelon_sim::session::run_in_memory;

fn with_arithmetic(mut s: Scenario, arithmetic: Arithmetic) -> Scenario {
    s.engine.arithmetic = arithmetic;
    s
}

/// The paper's scenario with `count` followers on random slots (seed `seed`) wired by nearest
/// neighbours, `horizon` seconds long.
fn random_swarm(count: usize, seed: u64, horizon: f64) -> Scenario {
    let mut s = Scenario::paper();
    s.formation = FormationSpec::Generated(GeneratedFormation {
        pattern: FormationPattern::Random,
        graph: GraphPattern::Nearest,
        count,
        seed,
        ..GeneratedFormation::default()
    });
    s.time.horizon = horizon;
    s
}

/// 255 followers (31 groups of eight and one of seven, whose spare lane is padding) on random
/// slots wired by nearest neighbours: every byte of the time series and the summary are the
/// serial loop's on pools of 1 to 4 threads, and the fast run is not the exact one.
#[test]
fn the_fast_arithmetic_gives_the_same_bytes_for_any_thread_count() {
    let s = random_swarm(255, 3, 0.3);
    let fast = with_arithmetic(s.clone(), Arithmetic::Fast)
        .validated()
        .unwrap();
    let (status, summary, csv) = run_in_memory(&fast, Parallelism::Serial).unwrap();
    assert_eq!(status, RunStatus::Completed);
    let summary = serde_json::to_string(&summary).unwrap();
    for threads in 1..=4 {
        let (st, su, bytes) =
            in_pool(threads, || run_in_memory(&fast, Parallelism::Parallel)).unwrap();
        assert_eq!(st, status, "{threads} threads");
        assert!(bytes == csv, "CSV differs with {threads} threads");
        assert_eq!(
            serde_json::to_string(&su).unwrap(),
            summary,
            "{threads} threads"
        );
    }
    let exact = s.validated().unwrap();
    let (_, _, exact_csv) = run_in_memory(&exact, Parallelism::Serial).unwrap();
    assert!(
        exact_csv != csv,
        "the fast run computes with other functions"
    );
}

/// Every agent's state and commands at every step.
#[derive(Default)]
struct Tape(Vec<Vec<AgentFrame>>);

impl Observer for Tape {
    fn observe(&mut self, frame: &Frame<'_>) {
        self.0.push(frame.agents.to_vec());
    }
}

fn tape(s: &Scenario) -> Tape {
    let mut sim = Simulation::new(&s.clone().validated().unwrap()).unwrap();
    let mut tape = Tape::default();
    assert_eq!(sim.run(&mut [&mut tape]), RunStatus::Completed);
    tape
}

/// The paper scenario's first second: every follower's state, commands and held commands in
/// the fast arithmetic stay within 1e-9 (relative, or absolute below 1) of the exact
/// arithmetic's, and the triggers fire at the same steps; the fast functions' last-place
/// differences have not yet been amplified by the event-triggered loop. For every registered
/// law.
#[test]
fn the_fast_arithmetic_follows_the_exact_one_over_the_first_second() {
    for law in ["proposed", "time_triggered", "fixed_time_smc"] {
        let mut s = Scenario::paper();
        s.time.horizon = 1.0;
        if law != "proposed" {
            let terms = s.controller.robust_terms().unwrap();
            s.controller = ControllerSpec::named(law, s.controller.cascade).unwrap();
            s.controller.set_robust_terms(terms);
        }
        let exact = tape(&s);
        let fast = tape(&with_arithmetic(s, Arithmetic::Fast));
        assert_eq!(exact.0.len(), fast.0.len());
        let mut worst = 0.0f64;
        let mut events = 0;
        for (k, (a, b)) in exact.0.iter().zip(&fast.0).enumerate() {
            for (x, y) in a.iter().zip(b) {
                assert_eq!(x.yaw.fired, y.yaw.fired, "{law}: step {k} agent {}", x.id);
                assert_eq!(x.thrust.fired, y.thrust.fired, "{law}: step {k}");
                events += usize::from(x.yaw.fired) + usize::from(x.thrust.fired);
                for (p, q) in [
                    (x.state.x, y.state.x),
                    (x.state.y, y.state.y),
                    (x.state.psi, y.state.psi),
                    (x.state.u, y.state.u),
                    (x.state.r, y.state.r),
                    (x.control.yaw.command, y.control.yaw.command),
                    (x.control.speed.command, y.control.speed.command),
                    (x.yaw.held, y.yaw.held),
                    (x.thrust.held, y.thrust.held),
                ] {
                    worst = worst.max((p - q).abs() / p.abs().max(1.0));
                }
            }
        }
        assert!(worst <= 1e-9, "{law}: {worst:e}");
        assert!(worst > 0.0, "{law}: the fast functions were used");
        assert!(events > 20, "{law}: the triggers fired ({events})");
    }
}

/// The divergence limits, checked eight agents at a time, stop a run where the frames say: in
/// a swarm flown in the fast arithmetic with the limits left wide, find the first step at
/// which some agent's yaw rate (or speed) passes a limit set between its starting and its
/// largest value, and the first such agent in the engine's order; a run with that limit stops
/// at that step and names that agent, serially and on two threads.
#[test]
fn the_lanes_stop_a_run_where_the_frames_pass_a_limit() {
    let s = with_arithmetic(random_swarm(61, 7, 1.0), Arithmetic::Fast);
    let free = tape(&s);
    type Pick = fn(&AgentFrame) -> f64;
    let yaw_rate: Pick = |f| f.state.r.abs();
    let speed: Pick = |f| f.state.u.abs();
    for (signal, value) in [("r", yaw_rate), ("u", speed)] {
        let largest = |frames: &[AgentFrame]| frames.iter().map(value).fold(0.0, f64::max);
        let start = largest(&free.0[0]);
        let peak = free.0.iter().map(|f| largest(f)).fold(0.0, f64::max);
        assert!(peak > start, "{signal}: {start} then {peak}");
        let limit = 0.5 * (start + peak);
        let (step, agent) = free
            .0
            .iter()
            .enumerate()
            .find_map(|(k, frames)| frames.iter().find(|f| value(f) > limit).map(|f| (k, f.id)))
            .unwrap();
        assert!(step >= 1);
        let mut limited = s.clone();
        match signal {
            "r" => limited.divergence.max_yaw_rate = limit,
            _ => limited.divergence.max_speed = limit,
        }
        let limited = limited.validated().unwrap();
        for threads in [1, 2] {
            let status = in_pool(threads, || {
                let mut sim = Simulation::new(&limited)
                    .unwrap()
                    .with_parallelism(Parallelism::Parallel);
                sim.run(&mut [])
            });
            let RunStatus::Diverged(d) = status else {
                panic!("{signal}: the run with the limit completed");
            };
            assert_eq!(
                (d.step, d.agent, d.signal.as_str()),
                (step as u64, agent, signal),
                "{signal}, {threads} threads: {}",
                d.reason
            );
        }
    }
}

/// The trigger statistics the engine reports for each agent, recounted from its frames: the
/// steps sampled (all but the final one), the events and the gaps between them. In the fast
/// arithmetic the triggers of eight agents are a group decided in one vector pass; 29
/// followers (three groups and a short one) on one and on two threads, and the exact
/// arithmetic's per-agent triggers, must give every agent its own statistics.
#[test]
fn the_trigger_statistics_are_each_agents_own() {
    use echelon_control::trigger::TriggerStats;
    fn recount(tape: &Tape, agent: usize, fired: impl Fn(&AgentFrame) -> bool) -> TriggerStats {
        let sampled = &tape.0[..tape.0.len() - 1];
        let steps: Vec<u64> = (0..sampled.len() as u64)
            .filter(|&k| fired(&sampled[k as usize][agent]))
            .collect();
        let gaps: Vec<u64> = steps.windows(2).map(|w| w[1] - w[0]).collect();
        TriggerStats {
            events: steps.len() as u64,
            steps: sampled.len() as u64,
            last_event_step: *steps.last().unwrap(),
            min_gap: gaps.iter().copied().min().unwrap_or(0),
            max_gap: gaps.iter().copied().max().unwrap_or(0),
            gap_sum: gaps.iter().sum(),
        }
    }
    for arithmetic in [Arithmetic::Fast, Arithmetic::Exact] {
        let s = with_arithmetic(random_swarm(29, 11, 4.0), arithmetic);
        let scenario = s.validated().unwrap();
        for threads in [1, 2] {
            let (tape, stats) = in_pool(threads, || {
                let mut sim = Simulation::new(&scenario)
                    .unwrap()
                    .with_parallelism(Parallelism::Parallel);
                let mut tape = Tape::default();
                assert_eq!(sim.run(&mut [&mut tape]), RunStatus::Completed);
                (tape, sim.trigger_stats())
            });
            assert_eq!(stats.len(), 29);
            let mut distinct = std::collections::HashSet::new();
            for (i, (id, yaw, thrust)) in stats.into_iter().enumerate() {
                let what = format!("{arithmetic:?}, {threads} threads, agent {id}");
                assert_eq!(tape.0[0][i].id, id, "{what}");
                assert_eq!(yaw, recount(&tape, i, |f| f.yaw.fired), "{what}: yaw");
                assert_eq!(
                    thrust,
                    recount(&tape, i, |f| f.thrust.fired),
                    "{what}: thrust"
                );
                assert!(yaw.events > 1 && thrust.events > 1, "{what}");
                distinct.insert((yaw.events, yaw.gap_sum, thrust.events, thrust.gap_sum));
            }
            // The agents fly different paths: their triggers do not all fire alike.
            assert!(distinct.len() > 5, "{arithmetic:?}: {distinct:?}");
        }
    }
}

/// The fast arithmetic keeps every group's RBF weights in one arena, a slice per group of
/// eight agents: each group must learn from its own agents only. 29 followers (three groups
/// and a short one) on random slots, on one thread and on two (chunks of the arena handed to
/// each), follow the exact arithmetic, where every agent owns its weights, over the first
/// 0.4 s to 1e-9 in every network output, command and state, with networks that have learnt
/// something; one slice shared or misplaced would mix the learning of other agents into them.
#[test]
fn every_group_learns_in_its_own_part_of_the_arena() {
    let s = random_swarm(29, 5, 0.4);
    let exact = tape(&s);
    let fast = with_arithmetic(s, Arithmetic::Fast).validated().unwrap();
    for threads in [1, 2] {
        let fast = in_pool(threads, || {
            let mut sim = Simulation::new(&fast)
                .unwrap()
                .with_parallelism(Parallelism::Parallel);
            let mut tape = Tape::default();
            assert_eq!(sim.run(&mut [&mut tape]), RunStatus::Completed);
            tape
        });
        assert_eq!(exact.0.len(), fast.0.len());
        let (mut worst, mut largest) = (0.0f64, 0.0f64);
        for (k, (a, b)) in exact.0.iter().zip(&fast.0).enumerate() {
            assert_eq!(a.len(), 29);
            for (x, y) in a.iter().zip(b) {
                let what = format!("{threads} threads, step {k}, agent {}", x.id);
                assert_eq!(x.yaw.fired, y.yaw.fired, "{what}");
                assert_eq!(x.thrust.fired, y.thrust.fired, "{what}");
                let (p, q) = (&x.control, &y.control);
                for (u, v) in [
                    (p.yaw.network_output, q.yaw.network_output),
                    (p.speed.network_output, q.speed.network_output),
                    (p.yaw.command, q.yaw.command),
                    (p.speed.command, q.speed.command),
                    (x.state.psi, y.state.psi),
                    (x.state.u, y.state.u),
                ] {
                    worst = worst.max((u - v).abs() / u.abs().max(1.0));
                }
                largest = largest
                    .max(p.yaw.network_output.abs())
                    .max(p.speed.network_output.abs());
            }
        }
        assert!(worst <= 1e-9, "{threads} threads: {worst:e}");
        assert!(largest > 1e-3, "the networks learnt nothing ({largest:e})");
    }
}
