//! Benchmarks of the closed loop: one paper-scenario run, its parts, and baselines measured in
//! the same run so figures can be quoted as ratios.
//!
//! `cargo bench -p echelon-sim --bench closed_loop`
//!
//! The `swarm` group flies generated formations of N = 4 … 10 000 followers on short horizons,
//! serial and on rayon's pool, with the online metrics observing (as `echelon run` does, minus
//! the files); criterion reports agent-steps per second. `record_csv` measures the CSV
//! formatting of a 1 000-agent swarm, serial and parallel.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]
// `criterion_main!` writes an undocumented `main`.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use echelon_control::controller::{ControlInput, FormationController};
use echelon_control::guidance::{PlanarPose, TargetPoint};
use echelon_control::proposed::ProposedController;
use echelon_control::rbf::{RbfGains, RbfLayout, RbfNetwork};
use echelon_model::formation::{FormationPattern, GeneratedFormation, GraphPattern};
use echelon_model::plant::{rk4_step, ChannelDisturbance, PlantInput, PointMassState};
use echelon_scenario::scenario::RecordParams;
use echelon_scenario::scenario::{FormationSpec, Scenario};
use echelon_sim::engine::{AgentFrame, Frame, Observer, Parallelism, Simulation};
use echelon_sim::metrics::MetricsObserver;
use echelon_sim::record::CsvRecorder;

/// The paper's scenario with `count` followers in a V (star graph) over `steps` steps.
fn swarm_scenario(count: usize, steps: u64) -> Scenario {
    let mut s = Scenario::paper();
    s.formation = FormationSpec::Generated(GeneratedFormation {
        pattern: FormationPattern::V,
        graph: GraphPattern::Star,
        count,
        ..GeneratedFormation::default()
    });
    s.time.horizon = steps as f64 * s.time.h;
    s.validate().expect("valid swarm scenario");
    s
}

fn swarm(c: &mut Criterion) {
    let mut g = c.benchmark_group("swarm");
    g.sample_size(10);
    for count in [4usize, 100, 1_000, 10_000] {
        // About 2 million agent-steps per iteration (at least 200 steps, so that the first
        // touches of freshly allocated memory do not dominate).
        let steps = (2_000_000 / count as u64).max(200);
        let scenario = swarm_scenario(count, steps);
        g.throughput(Throughput::Elements(steps * count as u64));
        for (name, mode) in [
            ("serial", Parallelism::Serial),
            ("parallel", Parallelism::Parallel),
        ] {
            g.bench_function(format!("{name}/{count}"), |b| {
                b.iter_batched(
                    || {
                        let sim = Simulation::new(&scenario.clone().validated().unwrap())
                            .unwrap()
                            .with_parallelism(mode);
                        (sim, MetricsObserver::new(&scenario))
                    },
                    |(mut sim, mut metrics)| {
                        let mut obs: [&mut dyn Observer; 1] = [&mut metrics];
                        black_box(sim.run(&mut obs))
                    },
                    BatchSize::LargeInput,
                )
            });
        }
    }
    g.finish();
}

/// Keeps the agents of the last frame seen.
#[derive(Default)]
struct LastFrame(Vec<AgentFrame>);

impl Observer for LastFrame {
    fn observe(&mut self, frame: &Frame<'_>) {
        self.0.clear();
        self.0.extend_from_slice(frame.agents);
    }
}

/// CSV formatting alone: one captured frame of a 1 000-agent swarm written 20 times to a sink.
fn record_csv(c: &mut Criterion) {
    let count = 1_000;
    let scenario = swarm_scenario(count, 20);
    let mut last = LastFrame::default();
    Simulation::new(&scenario.clone().validated().unwrap())
        .unwrap()
        .run(&mut [&mut last]);
    let reference = scenario.leader.trajectory.at(0.2);
    let repeats = 20u64;
    let mut g = c.benchmark_group("record_csv");
    g.sample_size(10);
    g.throughput(Throughput::Elements(repeats * count as u64));
    for (name, threads) in [("serial", 1), ("parallel", 0)] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        g.bench_function(format!("{name}/{count}"), |b| {
            b.iter(|| {
                pool.install(|| {
                    let mut csv = CsvRecorder::new(
                        std::io::sink(),
                        RecordParams {
                            every: 1,
                            agents: vec![],
                            ..RecordParams::default()
                        },
                    );
                    for step in 0..repeats {
                        csv.observe(&Frame {
                            step,
                            t: step as f64 * 0.01,
                            h: 0.01,
                            is_final: false,
                            reference,
                            agents: &last.0,
                            spread: echelon_sim::engine::Spread::SERIAL,
                        });
                    }
                    black_box(csv.rows())
                })
            })
        });
    }
    g.finish();
}

fn paper_run(c: &mut Criterion) {
    let scenario = Scenario::paper();
    let agent_steps = scenario.time.steps() * scenario.formation.followers().len() as u64;
    let mut g = c.benchmark_group("paper_run");
    g.throughput(Throughput::Elements(agent_steps));
    g.sample_size(20);
    g.bench_function("engine_only", |b| {
        b.iter(|| {
            let mut sim = Simulation::new(&scenario.clone().validated().unwrap()).unwrap();
            black_box(sim.run(&mut []))
        })
    });
    g.bench_function("with_metrics", |b| {
        b.iter(|| {
            let mut sim = Simulation::new(&scenario.clone().validated().unwrap()).unwrap();
            let mut m = MetricsObserver::new(&scenario);
            let mut obs: [&mut dyn Observer; 1] = [&mut m];
            black_box(sim.run(&mut obs))
        })
    });
    g.finish();
}

fn parts(c: &mut Criterion) {
    let scenario = Scenario::paper();
    let params = *scenario
        .controller
        .params::<echelon_control::ProposedParams>()
        .expect("the paper scenario uses the proposed controller");
    let cascade = scenario.controller.cascade;
    let mut g = c.benchmark_group("parts");
    g.throughput(Throughput::Elements(1000));
    // Baseline: the plant alone, 1000 RK4 steps.
    g.bench_function("rk4_plant_x1000", |b| {
        let input = PlantInput {
            thrust: 0.3,
            torque: 0.01,
        };
        let d = [ChannelDisturbance::default(); 3];
        b.iter(|| {
            let mut s = PointMassState {
                x: 0.0,
                y: 0.0,
                psi: 0.3,
                u: 20.0,
                r: 0.01,
            };
            for _ in 0..1000 {
                s = rk4_step(&s, &input, &d, 0.01);
            }
            black_box(s)
        })
    });
    g.bench_function("proposed_controller_x1000", |b| {
        b.iter(|| {
            let mut ctl = ProposedController::new(&cascade, &params);
            let mut acc = 0.0;
            for k in 0..1000 {
                let t = k as f64 * 0.01;
                let input = ControlInput {
                    t,
                    pose: PlanarPose {
                        x: 1.0 + 0.01 * t,
                        y: 20.0 * t - 3.0,
                        psi: 1.4,
                        u: 19.0,
                    },
                    yaw_rate: 0.01 * (t).sin(),
                    target: TargetPoint {
                        x: 0.0,
                        y: 20.0 * t,
                        course: 1.47,
                        course_rate: 0.0,
                        speed: 20.1,
                    },
                    hints: Default::default(),
                };
                acc += ctl.step(&input, 0.01).yaw.command;
            }
            black_box(acc)
        })
    });
    // The RBF network sparse (as used) against the dense textbook evaluation.
    let layout = RbfLayout::default();
    let gains = RbfGains {
        learn: 8.0,
        leak: 0.01,
    };
    g.bench_function("rbf_sparse_x1000", |b| {
        b.iter(|| {
            let mut net = RbfNetwork::new(layout);
            let mut acc = 0.0;
            for k in 0..1000 {
                let x = 3.0 * (k as f64 * 0.01).sin();
                acc += net.step(&gains, x, 0.1 * x, 0.01);
            }
            black_box(acc)
        })
    });
    g.bench_function("rbf_dense_x1000", |b| {
        let centres: Vec<f64> = (0..layout.nodes).map(|j| layout.center(j)).collect();
        let inv = 1.0 / (2.0 * layout.width * layout.width);
        b.iter(|| {
            let mut w = vec![0.0; layout.nodes];
            let mut acc = 0.0;
            for k in 0..1000 {
                let x = 3.0 * (k as f64 * 0.01).sin();
                let e = 0.1 * x;
                let mut out = 0.0;
                for (wj, c) in w.iter_mut().zip(&centres) {
                    let s = (-(x - c) * (x - c) * inv).exp();
                    out += *wj * s;
                    *wj += 0.01 * (gains.learn * s * e - gains.leak * *wj);
                }
                acc += out;
            }
            black_box(acc)
        })
    });
    g.finish();
}

criterion_group!(benches, paper_run, parts, swarm, record_csv);
criterion_main!(benches);
