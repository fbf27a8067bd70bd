//! The network examples end to end: every `scenarios/network_*.toml` runs without a warning,
//! keeps every bound, accounts for every follower's edge, and prints the network's totals.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::*;
use std::fs;
use std::path::Path;

#[test]
fn the_network_examples_run_without_warnings_and_hold_their_bounds() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let dir = scratch("network", "examples");
    let mut names = Vec::new();
    for entry in fs::read_dir(&root).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        if !name.starts_with("network_") {
            continue;
        }
        let out = dir.join(&name);
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_echelon"))
            .args([
                "run",
                path.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .env("ECHELON_PROGRESS", "off")
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
        assert_eq!(stderr(&o), "", "{name} warned");
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            stdout.contains("network: "),
            "{name}: no network line\n{stdout}"
        );
        let summary = json(&out.join("summary.json"));
        assert_eq!(summary["bounds_held"], true, "{name}");
        for a in summary["agents"].as_array().unwrap() {
            let n = &a["network"];
            let sent = n["sent"].as_u64().unwrap();
            let used = n["delivered"].as_u64().unwrap()
                + n["lost"].as_u64().unwrap()
                + n["stale"].as_u64().unwrap();
            assert!(used <= sent && sent > 0, "{name}: {n}");
            assert_eq!(n["bytes"].as_u64().unwrap(), 28 * sent, "{name}");
        }
        let header = fs::read_to_string(out.join("timeseries.csv")).unwrap();
        assert!(
            header
                .lines()
                .next()
                .unwrap()
                .ends_with(",age,formation_error"),
            "{name}"
        );
        names.push(name);
    }
    names.sort();
    assert_eq!(names, ["network_delay_loss", "network_event_broadcast"]);
}
