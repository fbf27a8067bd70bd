//! Prints one hash of about 1.2·10⁷ results of the fast functions (one lane and four), to show
//! that builds for different instruction sets give the same bits:
//!
//! ```text
//! cargo run --release -p echelon-lanes --example digest
//! RUSTFLAGS="-C target-cpu=x86-64-v3" cargo run --release -p echelon-lanes --example digest
//! RUSTFLAGS="-C target-cpu=native" cargo run --release -p echelon-lanes --example digest
//! ```
use echelon_lanes::{fast, F64x4};

fn main() {
    // FNV-1a over the results' bits.
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut mix = |x: f64| {
        hash ^= x.to_bits();
        hash = hash.wrapping_mul(0x0100_0000_01b3);
    };
    let n = 400_000u32;
    for i in 0..n {
        let x = -50.0 + 100.0 * (f64::from(i) / f64::from(n)) + 1e-7 * f64::from(i % 7);
        let v = F64x4::from_array([x, -x, x * 0.5, x * 0.01]);
        let (s, c) = fast::sin_cos(v);
        let lanes = [
            s,
            c,
            fast::exp(v),
            fast::tanh(v),
            fast::asin(v * F64x4::splat(0.0199)),
        ];
        for y in lanes.iter().flat_map(|l| l.to_array()) {
            mix(y);
        }
        let (s, c) = fast::sin_cos(x);
        for y in [s, c, fast::exp(x), fast::tanh(x), fast::asin(x * 0.0199)] {
            mix(y);
        }
    }
    println!("{hash:016x}");
}
