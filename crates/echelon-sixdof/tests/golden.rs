//! Golden trajectories flown by JSBSim 1.3.3 with the same airframe (README §4–§6):
//! the open-loop doublet run (model fidelity) and the closed-loop autopilot run.
//!
//! Data in `tests/data/` are the kit's files, unchanged (SHA-256 in README §9).

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use echelon_sixdof::airframe::Airframe;
use echelon_sixdof::autopilot::{Autopilot, AutopilotParams, Setpoints};
use echelon_sixdof::model::Aircraft;
use echelon_sixdof::state::{Controls, Observation, State, Wind};
use echelon_sixdof::trim::aerosonde_published_trim;
use std::f64::consts::PI;

const TS: f64 = 0.01;

/// Parses a kit CSV file: header, then rows of numbers.
fn load(name: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .filter(|l| !l.is_empty())
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

fn inputs(name: &str) -> Vec<Controls> {
    let (header, rows) = load(name);
    assert_eq!(header, ["t", "delta_e", "delta_a", "delta_r", "delta_t"]);
    rows.iter()
        .enumerate()
        .map(|(k, r)| {
            assert!(
                (r[0] - k as f64 * TS).abs() < 1e-9,
                "input time grid, row {k}"
            );
            Controls {
                elevator: r[1],
                aileron: r[2],
                rudder: r[3],
                throttle: r[4],
            }
        })
        .collect()
}

/// Golden state columns (README §5.2) after `t`.
const CHANNELS: [&str; 13] = [
    "north", "east", "h", "Va", "alpha", "beta", "phi", "theta", "psi", "p", "q", "r", "chi",
];

fn channels(o: &Observation) -> [f64; 13] {
    [
        o.north, o.east, o.h, o.va, o.alpha, o.beta, o.phi, o.theta, o.psi, o.p, o.q, o.r, o.chi,
    ]
}

fn golden_states(name: &str) -> Vec<[f64; 13]> {
    let (header, rows) = load(name);
    assert_eq!(header[0], "t");
    assert_eq!(&header[1..], CHANNELS);
    rows.iter()
        .enumerate()
        .map(|(k, r)| {
            assert!(
                (r[0] - k as f64 * TS).abs() < 1e-9,
                "state time grid, row {k}"
            );
            std::array::from_fn(|i| r[i + 1])
        })
        .collect()
}

/// Difference wrapped into (−π, π] (README §6, for psi and chi).
fn wrapped(d: f64) -> f64 {
    let w = d.rem_euclid(2.0 * PI);
    if w > PI {
        w - 2.0 * PI
    } else {
        w
    }
}

/// Maximum absolute error per channel over the run, with the row where it occurs.
fn compare(ours: &[[f64; 13]], golden: &[[f64; 13]]) -> [(f64, usize); 13] {
    assert_eq!(ours.len(), golden.len());
    let mut max = [(0.0f64, 0usize); 13];
    for (k, (a, b)) in ours.iter().zip(golden).enumerate() {
        for i in 0..13 {
            let d = if CHANNELS[i] == "psi" || CHANNELS[i] == "chi" {
                wrapped(a[i] - b[i])
            } else {
                a[i] - b[i]
            }
            .abs();
            assert!(d.is_finite(), "{} not finite at row {k}", CHANNELS[i]);
            if d > max[i].0 {
                max[i] = (d, k);
            }
        }
    }
    max
}

/// Prints the table (visible with `--nocapture`) and asserts every channel; returns the ratios.
fn report_and_check(
    title: &str,
    max: &[(f64, usize); 13],
    tolerance: &[f64; 13],
    reference: &[f64; 13],
) -> [f64; 13] {
    eprintln!(
        "{title}: channel, max |error|, at t, tolerance, error/tolerance, README reference impl."
    );
    let mut failed = Vec::new();
    let ratios = std::array::from_fn(|i| {
        let (e, k) = max[i];
        let ratio = e / tolerance[i];
        eprintln!(
            "  {:>5}  {:>10.3e}  {:>6.2}  {:>7.0e}  {:>6.4}  {:>8.1e}",
            CHANNELS[i],
            e,
            k as f64 * TS,
            tolerance[i],
            ratio,
            reference[i]
        );
        if e > tolerance[i] {
            failed.push(CHANNELS[i]);
        }
        ratio
    });
    assert!(
        failed.is_empty(),
        "{title}: channels out of tolerance: {failed:?}"
    );
    // Sharper than the tolerances: the README's independent implementation of the same
    // equations got the maxima `reference` (to 2 digits); an implementation of the same model
    // and integrator must land next to them. A frozen-force RK4, one-step-late inputs or a
    // wrong constant moves at least one channel by far more than 25 %.
    for i in 0..13 {
        assert!(
            max[i].0 <= 1.25 * reference[i],
            "{title} {}: {:e} is not within 25 % of the reference implementation's {:e}",
            CHANNELS[i],
            max[i].0,
            reference[i]
        );
    }
    ratios
}

/// Runs N steps from the published trim (README §4.1): record row k, compute u_k from
/// (k, observation of x_k), integrate; finally record row N.
fn fly(n: usize, control: impl FnMut(usize, &Observation) -> Controls) -> Vec<[f64; 13]> {
    let ac = Aircraft::default();
    fly_with(n, control, |x, u| ac.step(x, u, TS))
}

/// [`fly`] with a given one-step map (for the deliberate-mistake checks).
fn fly_with(
    n: usize,
    mut control: impl FnMut(usize, &Observation) -> Controls,
    step: impl Fn(&State, &Controls) -> State,
) -> Vec<[f64; 13]> {
    let (mut x, _) = aerosonde_published_trim();
    let mut rows = Vec::with_capacity(n + 1);
    for k in 0..n {
        let obs = x.observe(&Wind::CALM);
        rows.push(channels(&obs));
        let u = control(k, &obs);
        x = step(&x, &u);
    }
    rows.push(channels(&x.observe(&Wind::CALM)));
    rows
}

/// README §4.2 doublet: δ_trim + 0.05 sin(π (t_k − t_i)) on [t_i, t_i + 2).
fn doublet_inputs(k: usize) -> Controls {
    let (_, trim) = aerosonde_published_trim();
    let t = k as f64 * TS;
    let doublet = |t_i: f64| {
        if t >= t_i && t < t_i + 2.0 {
            0.05 * (PI * (t - t_i)).sin()
        } else {
            0.0
        }
    };
    Controls {
        elevator: trim.elevator + doublet(5.0),
        aileron: trim.aileron + doublet(20.0),
        rudder: trim.rudder + doublet(35.0),
        throttle: trim.throttle,
    }
}

/// The golden's first row is the published trim of README §3.3/§4.1 (to printing precision).
#[test]
fn initial_rows_match_the_published_trim() {
    let (x, _) = aerosonde_published_trim();
    let ours = channels(&x.observe(&Wind::CALM));
    for name in ["aerosonde_open.csv", "aerosonde_closed.csv"] {
        let g = golden_states(name);
        for i in 0..13 {
            // h starts at 100.000000036 m in the goldens (ft/m round trip, README §5.2).
            assert!(
                (ours[i] - g[0][i]).abs() < 5e-8,
                "{name} {}: {} vs {}",
                CHANNELS[i],
                ours[i],
                g[0][i]
            );
        }
    }
}

/// README §4.2 and §6: open-loop doublets, 60 s, driven by aerosonde_open_inputs.csv.
#[test]
fn open_loop_golden() {
    let u = inputs("aerosonde_open_inputs.csv");
    assert_eq!(u.len(), 6000);
    // The scenario definition reproduces the input file bit for bit (README §4.2).
    for (k, uk) in u.iter().enumerate() {
        assert_eq!(doublet_inputs(k), *uk, "doublet input row {k}");
    }
    let golden = golden_states("aerosonde_open.csv");
    let ours = fly(6000, |k, _| u[k]);
    let max = compare(&ours, &golden);
    let tolerance = OPEN_TOLERANCE;
    let reference = [
        6.0e-3, 3.8e-3, 5.8e-4, 1.8e-4, 2.4e-5, 1.4e-4, 2.2e-4, 4.5e-5, 1.2e-4, 7.1e-4, 1.8e-4,
        4.3e-4, 4.9e-5,
    ];
    report_and_check("open loop", &max, &tolerance, &reference);
    // What the golden shows at 60 s (README §4.2), as a sanity check of the run itself.
    let end = ours[6000];
    assert!((end[6] - 0.848).abs() < 1e-3 && (end[7] + 0.175).abs() < 1e-3);
    assert!((end[2] - 57.63).abs() < 0.01 && (end[3] - 30.89).abs() < 0.01);
    assert!((end[0] - 874.9).abs() < 0.1 && (end[1] - 445.9).abs() < 0.1);
}

const OPEN_TOLERANCE: [f64; 13] = [
    0.5, 0.5, 0.2, 0.02, 3e-3, 3e-3, 0.01, 5e-3, 0.01, 0.05, 0.03, 0.02, 0.01,
];

/// README §7: the open-loop test rejects the listed mistakes, by the margins the README
/// measured (largest position error and worst error/tolerance ratio, within 2 %).
#[test]
fn open_loop_golden_rejects_known_mistakes() {
    let u = inputs("aerosonde_open_inputs.csv");
    let golden = golden_states("aerosonde_open.csv");
    let worst = |rows: &[[f64; 13]]| {
        let max = compare(rows, &golden);
        let pos = max[0].0.max(max[1].0);
        let ratio = (0..13)
            .map(|i| max[i].0 / OPEN_TOLERANCE[i])
            .fold(0.0, f64::max);
        (pos, ratio)
    };
    // Frozen-force RK4: forces and moments from the first stage held for all four.
    let ac = Aircraft::default();
    let frozen = fly_with(
        6000,
        |k, _| u[k],
        |x, c| {
            let fm = ac.forces_moments(x, c, &Wind::CALM);
            let f = |s: &State| ac.rigid_body_derivative(s, fm.force, fm.moment);
            let k1 = f(x);
            let k2 = f(&x.add_scaled(&k1, 0.5 * TS));
            let k3 = f(&x.add_scaled(&k2, 0.5 * TS));
            let k4 = f(&x.add_scaled(&k3, TS));
            let mut n = x
                .add_scaled(&k1, TS / 6.0)
                .add_scaled(&k2, TS / 3.0)
                .add_scaled(&k3, TS / 3.0)
                .add_scaled(&k4, TS / 6.0);
            n.normalize_quaternion();
            n
        },
    );
    let variant = |edit: fn(&mut Airframe)| {
        let mut a = Airframe::aerosonde();
        edit(&mut a);
        let ac = Aircraft::new(a).unwrap();
        fly_with(6000, |k, _| u[k], |x, c| ac.step(x, c, TS))
    };
    let cases = [
        ("frozen-force RK4", frozen, 0.668, 1.34),
        (
            "J_xz sign flipped",
            variant(|a| a.mass.jxz = -a.mass.jxz),
            19.2,
            38.4,
        ),
        (
            "g = 9.80",
            variant(|a| a.environment.gravity = 9.80),
            133.0,
            266.0,
        ),
        (
            "C_m_q 10 % low",
            variant(|a| a.pitch.c_q = -34.389),
            1.12,
            6.81,
        ),
    ];
    for (name, rows, readme_pos, readme_ratio) in cases {
        let (pos, ratio) = worst(&rows);
        eprintln!("{name}: max position error {pos:.3} m (README {readme_pos}), worst ratio {ratio:.3} (README {readme_ratio})");
        assert!(ratio > 1.0, "{name} must fail the open-loop tolerances");
        assert!(
            (pos / readme_pos - 1.0).abs() < 0.02,
            "{name}: position error {pos} vs {readme_pos}"
        );
        assert!(
            (ratio / readme_ratio - 1.0).abs() < 0.02,
            "{name}: ratio {ratio} vs {readme_ratio}"
        );
    }
}

/// Commands of the closed-loop scenario (README §4.3) at t_k = k·T_s.
fn closed_loop_setpoints(k: usize) -> Setpoints {
    let t = k as f64 * TS;
    Setpoints {
        airspeed: if t < 40.0 { 25.0 } else { 30.0 },
        course: if t < 20.0 {
            0.0
        } else if t < 60.0 {
            PI / 2.0
        } else {
            -PI / 4.0
        },
        altitude: if t < 5.0 { 100.0 } else { 150.0 },
        roll_feedforward: 0.0,
    }
}

/// README §4.3 and §6: closed-loop autopilot run, 100 s, flown by our autopilot on our model.
#[test]
fn closed_loop_golden() {
    let golden_u = inputs("aerosonde_closed_inputs.csv");
    assert_eq!(golden_u.len(), 10000);
    let golden = golden_states("aerosonde_closed.csv");
    let mut ap = Autopilot::new(&AutopilotParams::default(), TS).unwrap();
    let mut ours_u = Vec::with_capacity(10000);
    let ours = fly(10000, |k, obs| {
        let u = ap.step(&closed_loop_setpoints(k), obs).controls;
        ours_u.push(u);
        u
    });
    let max = compare(&ours, &golden);
    let tolerance = [
        0.5, 0.5, 0.2, 0.05, 0.02, 5e-3, 0.05, 0.02, 0.01, 0.5, 0.2, 0.05, 0.01,
    ];
    let reference = [
        3.4e-3, 8.2e-3, 5.11e-3, 2.0e-3, 6.2e-4, 1.0e-4, 2.4e-3, 8.7e-4, 1.1e-4, 5.7e-2, 1.3e-2,
        2.7e-3, 7.2e-5,
    ];
    report_and_check("closed loop", &max, &tolerance, &reference);

    // Our surface commands against the ones the autopilot produced from JSBSim's states.
    // They differ because the states differ slightly (high-gain inner loops amplify it).
    let mut worst = [(0.0f64, 0usize); 4];
    for (k, (a, b)) in ours_u.iter().zip(&golden_u).enumerate() {
        let d = [
            a.elevator - b.elevator,
            a.aileron - b.aileron,
            a.rudder - b.rudder,
            a.throttle - b.throttle,
        ];
        for i in 0..4 {
            if d[i].abs() > worst[i].0 {
                worst[i] = (d[i].abs(), k);
            }
        }
    }
    eprintln!("closed loop: our u_k vs aerosonde_closed_inputs.csv (max |diff|, at t):");
    for (name, (e, k)) in ["delta_e", "delta_a", "delta_r", "delta_t"]
        .iter()
        .zip(worst)
    {
        eprintln!("  {name:>7}  {e:>10.3e}  {:>6.2}", k as f64 * TS);
    }
    // Saturated steps (README §4.3: δe 25 steps at 5.00–5.24 s, δa 16 steps just after 20 s
    // and 60 s, δt = 1 for 725 steps): ours must saturate at the same steps as JSBSim's run.
    const LIMIT: f64 = std::f64::consts::FRAC_PI_4;
    let steps = |u: &[Controls], f: fn(&Controls) -> bool| -> Vec<usize> {
        u.iter()
            .enumerate()
            .filter(|(_, c)| f(c))
            .map(|(k, _)| k)
            .collect()
    };
    type Saturated = fn(&Controls) -> bool;
    let checks: [(&str, Saturated, usize); 3] = [
        ("delta_e", |c| c.elevator.abs() == LIMIT, 25),
        ("delta_a", |c| c.aileron.abs() == LIMIT, 16),
        ("delta_t", |c| c.throttle == 1.0, 725),
    ];
    for (name, f, readme_count) in checks {
        let (ours_k, golden_k) = (steps(&ours_u, f), steps(&golden_u, f));
        eprintln!(
            "  {name} saturated: ours {} steps, golden {} steps",
            ours_k.len(),
            golden_k.len()
        );
        assert_eq!(golden_k.len(), readme_count, "{name}: golden count");
        assert_eq!(ours_k, golden_k, "{name}: saturated steps differ");
    }
    // Our commands agree with the golden inputs except right after saturating steps.
    assert!(worst[0].0 < 0.05 && worst[1].0 < 0.05 && worst[2].0 < 5e-3 && worst[3].0 < 0.01);
}

/// README §4.3 "Replaying the inputs": golden states in, autopilot out, against
/// aerosonde_closed_inputs.csv (the README's reference gave 7.1e-10 at most).
#[test]
fn autopilot_replay_reproduces_closed_loop_inputs() {
    let golden_u = inputs("aerosonde_closed_inputs.csv");
    let golden = golden_states("aerosonde_closed.csv");
    let mut ap = Autopilot::new(&AutopilotParams::default(), TS).unwrap();
    let mut worst = [0.0f64; 4];
    for (k, u_ref) in golden_u.iter().enumerate() {
        let g = &golden[k];
        let obs = Observation {
            north: g[0],
            east: g[1],
            h: g[2],
            va: g[3],
            alpha: g[4],
            beta: g[5],
            phi: g[6],
            theta: g[7],
            psi: g[8],
            p: g[9],
            q: g[10],
            r: g[11],
            chi: g[12],
            // Not a golden column; the autopilot does not read it (NaN would show if it did).
            vg: f64::NAN,
        };
        let u = ap.step(&closed_loop_setpoints(k), &obs).controls;
        for (w, d) in worst.iter_mut().zip([
            u.elevator - u_ref.elevator,
            u.aileron - u_ref.aileron,
            u.rudder - u_ref.rudder,
            u.throttle - u_ref.throttle,
        ]) {
            *w = w.max(d.abs());
        }
    }
    eprintln!(
        "replay: max |Δu| δe {:.2e} δa {:.2e} δr {:.2e} δt {:.2e}",
        worst[0], worst[1], worst[2], worst[3]
    );
    for (name, w) in ["delta_e", "delta_a", "delta_r", "delta_t"]
        .iter()
        .zip(worst)
    {
        assert!(w < 5e-9, "{name}: {w:e}");
    }
}
