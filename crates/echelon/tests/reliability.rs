//! Reliability of the `echelon` binary (issue 6): a diverging run keeps its data and says why,
//! a killed run leaves no summary.json that could be taken for a result, and `compare` gives
//! the same files on every run.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::*;
use std::fs;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Files in `dir` whose names end in `.partial`.
fn partial_files(dir: &Path) -> Vec<String> {
    fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".partial"))
                .collect()
        })
        .unwrap_or_default()
}

/// An overflowing controller gain ends the run at t = 0 as diverged (exit 3) naming the agent
/// and signal, with summary.json's divergence record and the recorded step kept.
#[test]
fn an_infinite_command_ends_the_run_as_diverged_with_its_data() {
    let dir = scratch("reliability", "inf");
    let scenario = dir.join("absurd.toml");
    // k_5 and γ̄ near f64::MAX: τ_d = −k_5·e_r − γ̄·tanh(…) overflows to −∞ at t = 0.
    fs::write(
        &scenario,
        "[time]\nhorizon = 2.0\n[controller]\ntype = \"proposed\"\n\
         [controller.yaw_rate]\nfeedback = 1.5e308\nrobust_gain = 1.5e308\n",
    )
    .unwrap();
    let out = dir.join("out");
    let o = echelon(&[
        "run",
        scenario.to_str().unwrap(),
        "-q",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("diverged at t = 0 s: agent 1, tau_d"),
        "{}",
        stderr(&o)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "diverged");
    let d = &summary["divergence"];
    assert_eq!((d["t"].as_f64(), d["agent"].as_u64()), (Some(0.0), Some(1)));
    assert_eq!(d["signal"], "tau_d");
    // JSON has no infinity: the value is null and the reason says which non-finite it was.
    assert!(d["value"].is_null());
    assert!(d["reason"].as_str().unwrap().contains("inf"), "{d}");
    // The three followers' step 0 is flushed to the time series.
    let csv = fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3, "{csv}");
    assert!(partial_files(&out).is_empty(), "{:?}", partial_files(&out));
}

/// A run killed while writing its time series leaves no summary.json (neither a truncated one
/// nor the previous run's) and no timeseries.csv under its real name; what remains is the
/// complete scenario.toml and `.partial` files, which the next run clears.
#[test]
fn a_killed_run_leaves_no_summary_and_its_partial_file_is_not_an_output() {
    let dir = scratch("reliability", "kill");
    let out = dir.join("out");
    // An earlier, finished run into the same directory.
    let short = dir.join("short.toml");
    fs::write(&short, "[time]\nhorizon = 1.0\n").unwrap();
    let run_short = || {
        let o = echelon(&[
            "run",
            short.to_str().unwrap(),
            "-q",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    };
    run_short();
    assert!(out.join("summary.json").exists());
    let scenario = dir.join("long.toml");
    // 10^7 steps: minutes even in release, so the run is surely going when it is killed.
    fs::write(&scenario, "[time]\nhorizon = 100000.0\n").unwrap();
    // Guarded: should an assertion below fail, the 10^7-step run is killed with the test.
    let mut child = ChildGuard::spawn(
        Command::new(env!("CARGO_BIN_EXE_echelon"))
            .args(["run", scenario.to_str().unwrap(), "-q", "--out"])
            .arg(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::null()),
    );
    let partial = out.join("timeseries.csv.partial");
    let start = Instant::now();
    while !partial.exists() && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(partial.exists(), "the run never started writing");
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        child.child().try_wait().unwrap().is_none(),
        "the run ended before it was killed"
    );
    let status = child.kill_and_wait();
    assert!(
        !status.success(),
        "the killed run reports success: {status}"
    );
    // No summary: neither a truncated one nor the earlier run's, which would claim success.
    assert!(
        !out.join("summary.json").exists(),
        "a summary.json survived the kill"
    );
    assert!(
        !out.join("timeseries.csv").exists(),
        "a stale or half-written timeseries.csv is under the output name"
    );
    // What is there is either complete (scenario.toml, renamed into place, and the manifest
    // listing it) or marked partial.
    let scenario_text = fs::read_to_string(out.join("scenario.toml")).unwrap();
    assert!(echelon_parses(&scenario_text), "scenario.toml is complete");
    for entry in fs::read_dir(&out).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            name == "scenario.toml" || name == "manifest.json" || name.ends_with(".partial"),
            "unexpected file {name}"
        );
    }
    let manifest: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["files"], serde_json::json!(["scenario.toml"]));
    // The next run into the directory clears the leftovers and writes complete outputs.
    run_short();
    assert!(partial_files(&out).is_empty(), "{:?}", partial_files(&out));
    let summary: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["steps"], 100);
}

/// Whether `text` is a scenario the binary accepts (checked by running it for one step).
fn echelon_parses(text: &str) -> bool {
    let dir = scratch("reliability", "parses");
    let path = dir.join("s.toml");
    // Same scenario, one step: only whether the file is whole and valid matters here.
    let one_step = format!("{text}\n").replace("horizon = 100000.0", "horizon = 0.01");
    fs::write(&path, one_step).unwrap();
    let o = echelon(&[
        "run",
        path.to_str().unwrap(),
        "-q",
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    o.status.code() == Some(0)
}

/// `ChildGuard` kills and reaps its child when dropped during a panic (a failing test): the
/// process is gone, not running on and not left a zombie.
#[cfg(target_os = "linux")]
#[test]
fn a_child_guard_kills_and_reaps_its_child_when_the_test_fails() {
    let dir = scratch("reliability", "guard");
    let scenario = dir.join("long.toml");
    fs::write(&scenario, "[time]\nhorizon = 100000.0\n").unwrap();
    let mut guard = ChildGuard::spawn(
        Command::new(env!("CARGO_BIN_EXE_echelon"))
            .args(["run", scenario.to_str().unwrap(), "-q", "--out"])
            .arg(dir.join("out"))
            .stdout(Stdio::null())
            .stderr(Stdio::null()),
    );
    let pid = guard.child().id();
    let proc_entry = Path::new("/proc").join(pid.to_string());
    assert!(proc_entry.exists(), "the child is not running");
    let failed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || {
        let _guard = guard;
        panic!("a test fails while its child runs (expected in this test)");
    }));
    assert!(failed.is_err());
    // Killed and waited for: the kernel has released the process entry (a zombie would keep it).
    assert!(
        !proc_entry.exists(),
        "process {pid} outlived its guard: {:?}",
        fs::read_to_string(proc_entry.join("status")).map(|s| s
            .lines()
            .take(3)
            .collect::<Vec<_>>()
            .join("; "))
    );
    let _ = fs::remove_dir_all(&dir);
}

/// `echelon compare` run twice on the same scenario writes byte-identical tables, summaries,
/// time series and figures.
#[test]
fn compare_writes_the_same_files_every_time() {
    let dir = scratch("reliability", "compare");
    let scenario = dir.join("short.toml");
    fs::write(&scenario, "[time]\nhorizon = 1.0\n").unwrap();
    let run = |name: &str| {
        let out = dir.join(name);
        let o = echelon(&[
            "compare",
            scenario.to_str().unwrap(),
            "--controllers",
            "proposed,fixed_time_smc,proposed_no_nn",
            "-q",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        out
    };
    let (a, b) = (run("a"), run("b"));
    let mut compared = 0;
    for rel in [
        "compare.csv",
        "compare.json",
        "compare.md",
        "proposed/summary.json",
        "proposed/timeseries.csv",
        "fixed_time_smc/summary.json",
        "fixed_time_smc/timeseries.csv",
        "proposed_no_nn/scenario.toml",
        "proposed_no_nn/timeseries.csv",
        "figures/compare_y_error.svg",
    ] {
        let (x, y) = (fs::read(a.join(rel)), fs::read(b.join(rel)));
        let (x, y) = (x.unwrap_or_else(|e| panic!("{rel}: {e}")), y.unwrap());
        assert!(!x.is_empty(), "{rel} is empty");
        assert!(x == y, "{rel} differs between two identical runs");
        compared += 1;
    }
    assert_eq!(compared, 10);
    for stem in [
        "fig04_trajectories",
        "compare_x_error",
        "compare_y_error",
        "fig15_compare_events",
    ] {
        for ext in ["png", "svg"] {
            let f = a.join("figures").join(format!("{stem}.{ext}"));
            assert!(
                fs::metadata(&f).map(|m| m.len() > 1000).unwrap_or(false),
                "{} missing or tiny",
                f.display()
            );
        }
    }
}
