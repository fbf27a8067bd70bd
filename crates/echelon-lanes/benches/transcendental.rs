//! Throughput of the fast functions against the platform's libm, per value: libm (scalar),
//! the fast functions on one lane, and on four lanes.
//!
//! `cargo bench -p echelon-lanes --bench transcendental`
// criterion's macros generate undocumented items.
#![allow(missing_docs)]
use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use echelon_lanes::{fast, F64x4};

const N: usize = 4096;

fn inputs(lo: f64, hi: f64) -> Vec<f64> {
    (0..N)
        .map(|i| lo + (hi - lo) * ((i * 2_654_435_761 % N) as f64 / N as f64))
        .collect()
}

fn lanes(xs: &[f64]) -> Vec<F64x4> {
    xs.chunks_exact(4)
        .map(|c| F64x4::from_array([c[0], c[1], c[2], c[3]]))
        .collect()
}

macro_rules! bench_fn {
    ($c:expr, $name:literal, $lo:expr, $hi:expr, $libm:expr, $fast:path) => {{
        let xs = inputs($lo, $hi);
        let vs = lanes(&xs);
        let mut g = $c.benchmark_group($name);
        g.throughput(Throughput::Elements(N as u64));
        g.bench_function("libm", |b| {
            b.iter(|| xs.iter().fold(0.0, |acc, &x| acc + $libm(black_box(x))))
        });
        g.bench_function("fast_1", |b| {
            b.iter(|| xs.iter().fold(0.0, |acc, &x| acc + $fast(black_box(x))))
        });
        g.bench_function("fast_4", |b| {
            b.iter(|| {
                vs.iter()
                    .fold(F64x4::splat(0.0), |acc, &v| acc + $fast(black_box(v)))
            })
        });
        g.finish();
    }};
}

fn transcendental(c: &mut Criterion) {
    bench_fn!(c, "sin", -40.0, 40.0, f64::sin, fast::sin);
    bench_fn!(c, "exp", -30.0, 5.0, f64::exp, fast::exp);
    bench_fn!(c, "tanh", -3.0, 3.0, f64::tanh, fast::tanh);
    bench_fn!(c, "asin", -0.99, 0.99, f64::asin, fast::asin);
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = transcendental
}
criterion_main!(benches);
