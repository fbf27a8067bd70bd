//! Throughput of the 6-DOF aircraft: RK4 steps per second, its parts, and the closed loop
//! with the autopilot; the point-mass plant of echelon-sim as a baseline measured in the same
//! run, so figures can be quoted as ratios.
//!
//! `cargo bench -p echelon-model --bench plants`

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]
// `criterion_main!` writes an undocumented `main`.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use echelon_model::plant::{rk4_step, ChannelDisturbance, PlantInput, PointMassState};
use echelon_sixdof::autopilot::{Autopilot, AutopilotParams, Setpoints};
use echelon_sixdof::model::Aircraft;
use echelon_sixdof::state::Wind;
use echelon_sixdof::trim::aerosonde_published_trim;

const N: u64 = 1000;
const TS: f64 = 0.01;

fn steps(c: &mut Criterion) {
    let ac = Aircraft::default();
    let (x0, u0) = aerosonde_published_trim();
    let mut g = c.benchmark_group("sixdof");
    g.throughput(Throughput::Elements(N));

    // 1000 RK4 steps (4 force/moment evaluations each) from the trim, doublet-free.
    g.bench_function("rk4_step_x1000", |b| {
        b.iter(|| {
            let ac = black_box(&ac);
            let u = black_box(u0);
            let mut x = black_box(x0);
            for _ in 0..N {
                x = ac.step(&x, &u, TS);
            }
            x
        })
    });

    // One part of a step: forces and moments (air data, aerodynamics, propeller, gravity).
    g.bench_function("forces_moments_x1000", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for k in 0..N {
                let mut x = black_box(x0);
                x.q += 1e-6 * k as f64;
                acc += ac.forces_moments(&x, &u0, &Wind::CALM).force[0];
            }
            acc
        })
    });

    // The propeller alone (one square root).
    g.bench_function("propeller_x1000", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for k in 0..N {
                acc += ac.propeller(black_box(25.0 + 1e-6 * k as f64), 0.676752).1;
            }
            acc
        })
    });

    // Autopilot alone on recorded observations.
    g.bench_function("autopilot_x1000", |b| {
        let obs = x0.observe(&Wind::CALM);
        let sp = Setpoints {
            airspeed: 27.0,
            course: 0.5,
            altitude: 120.0,
            roll_feedforward: 0.0,
        };
        b.iter(|| {
            let mut ap = Autopilot::new(&AutopilotParams::default(), TS).unwrap();
            let mut acc = 0.0;
            for k in 0..N {
                let mut o = black_box(obs);
                o.h += 1e-3 * k as f64;
                acc += ap.step(&sp, &o).controls.elevator;
            }
            acc
        })
    });

    // Closed loop: observe, autopilot, RK4 step (what a fixed-wing agent costs per step).
    g.bench_function("closed_loop_step_x1000", |b| {
        let sp = Setpoints {
            airspeed: 27.0,
            course: 0.5,
            altitude: 120.0,
            roll_feedforward: 0.0,
        };
        b.iter(|| {
            let mut ap = Autopilot::new(&AutopilotParams::default(), TS).unwrap();
            let mut x = black_box(x0);
            for _ in 0..N {
                let u = ap.step(&sp, &x.observe(&Wind::CALM)).controls;
                x = ac.step(&x, &u, TS);
            }
            x
        })
    });

    // Baseline: the formation-level point-mass plant, 1000 RK4 steps.
    g.bench_function("baseline_point_mass_rk4_x1000", |b| {
        let input = PlantInput {
            thrust: 0.3,
            torque: 0.01,
        };
        let d = [ChannelDisturbance::default(); 3];
        b.iter(|| {
            let mut s = black_box(PointMassState {
                x: 0.0,
                y: 0.0,
                psi: 0.3,
                u: 20.0,
                r: 0.01,
            });
            for _ in 0..N {
                s = rk4_step(&s, &input, &d, TS);
            }
            s
        })
    });
    g.finish();
}

criterion_group!(benches, steps);
criterion_main!(benches);
