//! The event triggers alone: 1 000 agents' yaw triggers sampled once per iteration, one
//! agent at a time (`EventTrigger::sample`, what the exact arithmetic runs) against eight
//! agents per call (`TriggerLanes::sample_lanes`, the fast arithmetic's groups), on commands
//! that move from step to step and fire on about one step in nine (the paper scenario's yaw
//! triggers fire on 5-12 % of the steps; the ratio is printed at the end). Both give the same
//! decisions (a unit test checks it); this measures what the vector test saves. Each event
//! costs a libm tanh (the new threshold) either way, so the more events, the less it saves.
//!
//! `cargo bench -p echelon-control --bench triggers`
// criterion's macros generate undocumented items.
#![allow(missing_docs)]
use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use echelon_control::lanes::{LaneVector, LANES};
use echelon_control::trigger::{EventTrigger, TriggerLanes, TriggerParams};
use echelon_lanes::Lane;

const AGENTS: usize = 1000;
/// Steps of commands cycled through (then the triggers see the same commands again, from
/// where they hold).
const STEPS: usize = 256;

/// Agent i's torque command at step k: a slow swing, each agent at its own phase and rate.
fn command(i: usize, k: usize) -> f64 {
    let t = k as f64 * 0.01;
    let phase = i as f64 * 0.37;
    (1.0 + 0.3 * (i % 5) as f64) * (phase + 0.8 * t).sin()
}

fn triggers(c: &mut Criterion) {
    let params = TriggerParams::yaw_default();
    let commands: Vec<Vec<f64>> = (0..STEPS)
        .map(|k| (0..AGENTS).map(|i| command(i, k)).collect())
        .collect();
    let lanes: Vec<Vec<LaneVector>> = commands
        .iter()
        .map(|step| {
            step.chunks_exact(LANES)
                .map(|c| LaneVector::from_lanes(core::array::from_fn(|l| c[l])))
                .collect()
        })
        .collect();
    let mut g = c.benchmark_group("triggers_1000_agents");
    g.throughput(Throughput::Elements(AGENTS as u64));
    let mut one = vec![EventTrigger::default(); AGENTS];
    let mut k = 0u64;
    g.bench_function("one_by_one", |b| {
        b.iter(|| {
            let step = &commands[k as usize % STEPS];
            let mut fired = 0u32;
            for (trigger, &v) in one.iter_mut().zip(step) {
                fired += u32::from(trigger.sample(&params, k, black_box(v)).fired);
            }
            k += 1;
            fired
        })
    });
    let mut groups = vec![TriggerLanes::default(); AGENTS / LANES];
    let mut k = 0u64;
    g.bench_function("eight_per_call", |b| {
        b.iter(|| {
            let step = &lanes[k as usize % STEPS];
            let mut fired = 0u32;
            for (group, &v) in groups.iter_mut().zip(step) {
                let d = group.sample_lanes(&params, k, black_box(v));
                fired += d.iter().map(|d| u32::from(d.fired)).sum::<u32>();
            }
            k += 1;
            fired
        })
    });
    g.finish();
    // About one event in eight steps, as the commands were made for.
    let (events, steps) = (0..AGENTS).fold((0, 0), |(e, s), i| {
        let stats = groups[i / LANES].stats(i % LANES);
        (e + stats.events, s + stats.steps)
    });
    println!("event ratio {:.3}", events as f64 / steps as f64);
}

criterion_group!(benches, triggers);
criterion_main!(benches);
