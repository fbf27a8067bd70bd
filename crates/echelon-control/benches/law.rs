//! The control law alone, exact against fast: 1 000 followers' controllers stepped once per
//! iteration, one agent per call (`ProposedController<f64>`, libm) against `LANES` (eight) per
//! call (`DetachedProposedController<LaneVector>`, the fast functions, their weights in one
//! arena as the engine keeps them), on inputs that move from step to step.
//! No engine around it: what the law's arithmetic costs, the ceiling of what batching the
//! rest of the engine can gain from it (docs/performance.md, "Fast arithmetic"). Twice: agents
//! whose errors differ widely, and a formation at rest (see [`input`]).
//!
//! `cargo bench -p echelon-control --bench law`
// criterion's macros generate undocumented items.
#![allow(missing_docs)]
use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use echelon_control::cascade::CascadeParams;
use echelon_control::controller::{ControlInput, FormationController};
use echelon_control::guidance::{PlanarPose, StepHints, TargetPoint};
use echelon_control::lanes::{pack, LaneController, LaneVector, LANES};
use echelon_control::proposed::{DetachedProposedController, ProposedController, ProposedParams};

const AGENTS: usize = 1000;
const H: f64 = 0.01;

/// Agent i's input at step k: a follower circling near its slot, `spread` the size of its
/// excursions (1: errors that differ from agent to agent by more than the RBF spacing, so four
/// agents' windows rarely share a centre; 0.01: a formation at rest, where they mostly do).
fn input(i: usize, k: u64, spread: f64) -> ControlInput {
    let t = k as f64 * H;
    let phase = i as f64 * 0.37;
    ControlInput {
        t,
        pose: PlanarPose {
            x: 10.0 * t + spread * (phase + t).sin(),
            y: spread * (phase - 0.5 * t).cos(),
            psi: spread * 0.2 * (phase + 0.3 * t).sin(),
            u: 10.0 + spread * 0.5 * (phase + t).cos(),
        },
        yaw_rate: spread * 0.1 * (phase + 2.0 * t).sin(),
        target: TargetPoint {
            x: 10.0 * t,
            y: 0.0,
            course: 0.0,
            course_rate: 0.0,
            speed: 10.0,
        },
        hints: StepHints::default(),
    }
}

/// Exact against fast on inputs of one `spread` ([`input`]).
fn law_on(c: &mut Criterion, group: &str, spread: f64) {
    let cascade = CascadeParams::default();
    let params = ProposedParams::default();
    let inputs: Vec<Vec<ControlInput>> = (0..64)
        .map(|k| (0..AGENTS).map(|i| input(i, k, spread)).collect())
        .collect();
    let packed: Vec<Vec<ControlInput<LaneVector>>> = inputs
        .iter()
        .map(|step| {
            step.chunks_exact(LANES)
                .map(|c| pack(&core::array::from_fn(|l| c[l])))
                .collect()
        })
        .collect();
    let mut g = c.benchmark_group(group);
    g.throughput(Throughput::Elements(AGENTS as u64));
    let mut exact = vec![ProposedController::new(&cascade, &params); AGENTS];
    let mut k = 0;
    g.bench_function("exact", |b| {
        b.iter(|| {
            let step = &inputs[k % inputs.len()];
            k += 1;
            let mut sum = 0.0;
            for (controller, input) in exact.iter_mut().zip(step) {
                sum += controller.step(black_box(input), H).yaw.command;
            }
            sum
        })
    });
    let mut fast = vec![
        DetachedProposedController::<LaneVector>::for_lanes(&cascade, &params);
        AGENTS / LANES
    ];
    let len = LaneController::memory_len(&fast[0]);
    let mut arena = vec![0.0; len * fast.len()];
    let mut k = 0;
    g.bench_function("fast", |b| {
        b.iter(|| {
            let step = &packed[k % packed.len()];
            k += 1;
            let mut sum = LaneVector::splat(0.0);
            let groups = fast.iter_mut().zip(arena.chunks_exact_mut(len));
            for ((controller, memory), input) in groups.zip(step) {
                sum += LaneController::step_lanes(controller, memory, black_box(input), H)
                    .yaw
                    .command;
            }
            sum
        })
    });
    g.finish();
}

fn law(c: &mut Criterion) {
    law_on(c, "law_1000_agents", 1.0);
    law_on(c, "law_1000_agents_at_rest", 0.01);
}

criterion_group!(benches, law);
criterion_main!(benches);
