//! `echelon fidelity` end to end (short horizons): every file is written, the point-mass
//! column is exactly what `echelon run` gives, the fixed-wing column is what `echelon run
//! --plant fixed_wing` gives and differs from it, a diverging plant exits 3 with its data, and
//! bad command lines exit 2 before writing anything.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::*;
use serde_json::Value;
use std::fs;
use std::path::Path;

/// The fidelity figures, by file stem.
const FIGURES: [&str; 5] = [
    "fidelity_trajectories",
    "fidelity_x_error",
    "fidelity_y_error",
    "fidelity_events",
    "fidelity_speed_yaw_rate",
];

/// `echelon run` with `extra` arguments into `out`; its summary.json.
fn run_summary(out: &Path, extra: &[&str]) -> Value {
    let mut args = vec!["run", "-q", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = echelon(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    json(&out.join("summary.json"))
}

/// The row `metric` of follower `id` in fidelity.json.
fn row<'a>(report: &'a Value, id: u64, metric: &str) -> &'a Value {
    report["followers"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["id"] == id)
        .unwrap_or_else(|| panic!("no follower {id}"))["metrics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["metric"] == metric)
        .unwrap_or_else(|| panic!("no metric {metric}"))
}

#[test]
fn fidelity_writes_every_file_and_its_columns_are_the_runs_of_echelon_run() {
    let dir = scratch("fidelity", "files");
    let out = dir.join("fid");
    let o = echelon(&["fidelity", "--horizon", "5", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let printed = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "point mass",
        "fixed wing",
        "IAE x [m·s]",
        "largest |r| [rad/s]",
    ] {
        assert!(
            printed.contains(needle),
            "stdout lacks `{needle}`:\n{printed}"
        );
    }
    for f in ["fidelity.md", "fidelity.csv", "fidelity.json"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    for plant in ["point_mass", "fixed_wing"] {
        for f in ["scenario.toml", "summary.json", "timeseries.csv"] {
            assert!(out.join(plant).join(f).is_file(), "{plant}/{f} missing");
        }
    }
    for stem in FIGURES {
        let png = fs::read(out.join("figures").join(format!("{stem}.png"))).unwrap();
        assert!(
            png.starts_with(b"\x89PNG") && png.len() > 10_000,
            "{stem}.png"
        );
        let svg = fs::read_to_string(out.join("figures").join(format!("{stem}.svg"))).unwrap();
        assert!(svg.starts_with("<svg"), "{stem}.svg");
        assert!(
            svg.contains("point mass") && svg.contains("fixed wing"),
            "{stem}.svg labels"
        );
    }

    let report = json(&out.join("fidelity.json"));
    assert_eq!(report["plants"][0]["name"], "point_mass");
    assert_eq!(report["plants"][1]["name"], "fixed_wing");
    // Cross-check: the point-mass column is `echelon run` on the same scenario, to the bit.
    let pm = run_summary(&dir.join("run_pm"), &["--horizon", "5"]);
    assert_eq!(report["plants"][0]["summary"], pm);
    for (k, a) in pm["agents"].as_array().unwrap().iter().enumerate() {
        let id = a["id"].as_u64().unwrap();
        assert_eq!(id, k as u64 + 1);
        assert_eq!(
            row(&report, id, "heading_events")["point_mass"].as_f64(),
            a["events"]["heading"]["count"].as_f64()
        );
        assert_eq!(
            row(&report, id, "velocity_events")["point_mass"].as_f64(),
            a["events"]["velocity"]["count"].as_f64()
        );
        assert_eq!(
            row(&report, id, "iae_x")["point_mass"],
            a["tracking"]["iae_x"]
        );
        assert_eq!(
            row(&report, id, "iae_y")["point_mass"],
            a["tracking"]["iae_y"]
        );
        assert_eq!(
            row(&report, id, "max_ratio_y")["point_mass"],
            a["bound"]["max_ratio_y"]
        );
    }
    // The run directory is the one `echelon run` writes, byte for byte.
    for f in ["scenario.toml", "timeseries.csv", "summary.json"] {
        assert_eq!(
            fs::read(out.join("point_mass").join(f)).unwrap(),
            fs::read(dir.join("run_pm").join(f)).unwrap(),
            "point_mass/{f} differs from echelon run's"
        );
    }
    // The fixed-wing column is `echelon run --plant fixed_wing`, and it differs.
    let fw = run_summary(
        &dir.join("run_fw"),
        &["--horizon", "5", "--plant", "fixed_wing"],
    );
    assert_eq!(report["plants"][1]["summary"], fw);
    assert_ne!(fw, pm);
    let fw_toml = fs::read_to_string(out.join("fixed_wing/scenario.toml")).unwrap();
    assert!(fw_toml.contains("type = \"fixed_wing\""), "{fw_toml}");
    for id in 1..=3 {
        let iae = row(&report, id, "iae_x");
        let (p, f) = (
            iae["point_mass"].as_f64().unwrap(),
            iae["fixed_wing"].as_f64().unwrap(),
        );
        assert_ne!(p, f, "UAV{id}: IAE x equal on both plants");
        assert_eq!(iae["difference"].as_f64().unwrap(), f - p);
        // The aircraft never flies as slowly as the point mass starts (1 m/s).
        let u_min = row(&report, id, "u_min");
        assert!(u_min["point_mass"].as_f64().unwrap() < 2.0);
        assert!(u_min["fixed_wing"].as_f64().unwrap() > 15.0);
    }
    // Fleet totals are the sums over the followers.
    let fleet = report["fleet"].as_array().unwrap();
    let events = fleet
        .iter()
        .find(|m| m["metric"] == "heading_events")
        .unwrap();
    assert_eq!(events["aggregation"], "sum");
    let total: f64 = pm["agents"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["events"]["heading"]["count"].as_f64().unwrap())
        .sum();
    assert_eq!(events["point_mass"].as_f64().unwrap(), total);

    // The CSV carries the same cells; the Markdown names both plants for every follower.
    let csv = fs::read_to_string(out.join("fidelity.csv")).unwrap();
    let line = csv
        .lines()
        .find(|l| l.starts_with("follower,2,iae_y,"))
        .unwrap();
    let cells: Vec<&str> = line.split(',').collect();
    assert_eq!(
        cells[4].parse::<f64>().unwrap(),
        pm["agents"][1]["tracking"]["iae_y"].as_f64().unwrap()
    );
    assert_eq!(
        cells[5].parse::<f64>().unwrap(),
        fw["agents"][1]["tracking"]["iae_y"].as_f64().unwrap()
    );
    let md = fs::read_to_string(out.join("fidelity.md")).unwrap();
    for needle in [
        "## Fleet totals",
        "## UAV1",
        "## UAV3",
        "| metric | point mass | fixed wing | fixed wing − point mass | fixed wing / point mass |",
        "point mass: completed after 500 of 500 steps",
        "fixed wing: completed after 500 of 500 steps",
        "figures/fidelity_speed_yaw_rate.png",
    ] {
        assert!(md.contains(needle), "fidelity.md lacks `{needle}`");
    }
}

#[test]
fn a_plant_that_diverges_exits_3_and_keeps_what_was_recorded() {
    let dir = scratch("fidelity", "diverge");
    // The point mass stays within 65 m of its slots; the aircraft drifts past 80 m by t ≈ 2 s.
    let scenario = dir.join("tight.toml");
    fs::write(&scenario, "[divergence]\nmax_position_error = 80.0\n").unwrap();
    let out = dir.join("out");
    let o = echelon(&[
        "fidelity",
        scenario.to_str().unwrap(),
        "--horizon",
        "4",
        "-q",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("run diverged for: fixed_wing"),
        "{}",
        stderr(&o)
    );
    let report = json(&out.join("fidelity.json"));
    assert_eq!(report["plants"][0]["status"], "completed");
    assert_eq!(report["plants"][1]["status"], "diverged");
    let d = &report["plants"][1]["divergence"];
    let t = d["t"].as_f64().unwrap();
    assert!(t > 0.0 && t < 4.0, "{d}");
    let summary = json(&out.join("fixed_wing/summary.json"));
    assert_eq!(summary["status"], "diverged");
    assert_eq!(report["plants"][1]["summary"], summary);
    let md = fs::read_to_string(out.join("fidelity.md")).unwrap();
    assert!(
        md.contains(&format!("fixed wing: diverged at t = {t} s")),
        "fidelity.md does not say where the aircraft stopped"
    );
    assert!(md.contains("recorded up to the stop"));
    for stem in FIGURES {
        assert!(out.join("figures").join(format!("{stem}.png")).is_file());
    }
    let rows = fs::read_to_string(out.join("fixed_wing/timeseries.csv"))
        .unwrap()
        .lines()
        .count();
    assert!(rows > 100, "the time series up to the divergence is kept");
}

#[test]
fn bad_command_lines_exit_2_before_writing() {
    let dir = scratch("fidelity", "bad");
    let out = dir.join("out");
    let o = echelon(&[
        "fidelity",
        "--plant",
        "fixed_wing",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--plant"));
    // A step the point mass accepts but the aircraft's autopilot does not.
    let coarse = dir.join("coarse.toml");
    fs::write(&coarse, "[time]\nh = 0.05\nhorizon = 1.0\n").unwrap();
    let o = echelon(&[
        "fidelity",
        coarse.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("fixed_wing"), "{}", stderr(&o));
    let o = echelon(&[
        "fidelity",
        "--preset",
        "nope",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!out.exists(), "nothing is written for a bad command line");
}
