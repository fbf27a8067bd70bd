//! `echelon run` at swarm scale: generated formations from the command line, agent subsets
//! and strides in the time series, thread counts that change no byte, and clear refusals.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::*;
use std::fs;

#[test]
fn a_generated_swarm_runs_records_a_subset_and_reproduces() {
    let dir = scratch("swarm", "subset");
    let out = dir.join("run");
    let o = echelon(&[
        "run",
        "--agents",
        "40",
        "--formation",
        "grid",
        "--graph",
        "nearest",
        "--horizon",
        "1",
        "--record-every",
        "10",
        "--record-agents",
        "1,5,9",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("40 followers"), "fleet report:\n{stdout}");
    // Steps 0, 10, …, 100 for agents 1, 5 and 9 only.
    let csv = fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let rows: Vec<(f64, usize)> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let mut f = l.split(',');
            (
                f.next().unwrap().parse().unwrap(),
                f.next().unwrap().parse().unwrap(),
            )
        })
        .collect();
    assert_eq!(rows.len(), 11 * 3);
    for (k, (t, id)) in rows.iter().enumerate() {
        assert!((t - (k / 3) as f64 * 0.1).abs() < 1e-9, "row {k}: t = {t}");
        assert_eq!(*id, [1, 5, 9][k % 3]);
    }
    // The metrics cover every follower. The saved scenario keeps the generator and the
    // recording settings, not 40 followers.
    let summary = fs::read(out.join("summary.json")).unwrap();
    let parsed: serde_json::Value = serde_json::from_slice(&summary).unwrap();
    assert_eq!(parsed["agents"].as_array().unwrap().len(), 40);
    let saved = fs::read_to_string(out.join("scenario.toml")).unwrap();
    assert_eq!(saved.matches("[[formation.followers]]").count(), 0);
    assert!(saved.contains("source = \"generated\"") && saved.contains("count = 40"));
    assert!(
        saved.contains("[record]\nevery = 10\nagents = [1, 5, 9]"),
        "{saved}"
    );
    // Replaying the saved scenario, with no option, writes the same files byte for byte.
    let replay = |scenario: &std::path::Path, name: &str| {
        let to = dir.join(name);
        let o = echelon(&[
            "run",
            scenario.to_str().unwrap(),
            "--quiet",
            "--out",
            to.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        to
    };
    let again = replay(&out.join("scenario.toml"), "again");
    for file in ["timeseries.csv", "summary.json", "scenario.toml"] {
        assert_eq!(
            fs::read(again.join(file)).unwrap(),
            fs::read(out.join(file)).unwrap(),
            "{file} of the replay differs"
        );
    }
    // `--explicit` writes the followers out; that scenario replays to the same rows too.
    let explicit = dir.join("explicit");
    let o = echelon(&[
        "run",
        out.join("scenario.toml").to_str().unwrap(),
        "--quiet",
        "--explicit",
        "--out",
        explicit.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let listed = fs::read_to_string(explicit.join("scenario.toml")).unwrap();
    assert_eq!(listed.matches("[[formation.followers]]").count(), 40);
    let replayed = replay(&explicit.join("scenario.toml"), "explicit_again");
    assert_eq!(
        fs::read(replayed.join("timeseries.csv")).unwrap(),
        csv.as_bytes()
    );
    assert_eq!(fs::read(replayed.join("summary.json")).unwrap(), summary);
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn the_thread_count_changes_no_byte() {
    let dir = scratch("swarm", "threads");
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.join(threads);
        let o = echelon(&[
            "run",
            "--agents",
            "70",
            "--formation",
            "random",
            "--graph",
            "tree",
            "--horizon",
            "0.5",
            "--threads",
            threads,
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        outputs.push((
            fs::read(out.join("timeseries.csv")).unwrap(),
            fs::read(out.join("summary.json")).unwrap(),
        ));
    }
    assert!(outputs[0] == outputs[1]);
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn scaling_options_are_checked_before_running() {
    let dir = scratch("swarm", "refusals");
    let out = dir.join("run");
    let cases: [(&[&str], &str); 7] = [
        (
            &["--formation", "hexagon"],
            "invalid value 'hexagon' for '--formation <NAME>'",
        ),
        (
            &["--graph", "mesh"],
            "invalid value 'mesh' for '--graph <NAME>'",
        ),
        (&["--agents", "0"], "formation.count"),
        (&["--record-agents", "4"], "agent 4 is not simulated"),
        (&["--record-every", "0"], "`record.every`"),
        (&["--seed", "3"], "formation.seed"),
        (&["--threads", "0"], "--threads"),
    ];
    for (extra, expected) in cases {
        let mut args = vec!["run", "--horizon", "0.1", "--out", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = echelon(&args);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(expected), "{extra:?}: {}", stderr(&o));
    }
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn a_deep_chain_is_warned_about_unless_motion_is_relayed() {
    let dir = scratch("swarm", "deep");
    let out = dir.join("run");
    let base = [
        "run",
        "--agents",
        "8",
        "--graph",
        "chain",
        "--horizon",
        "0.1",
        "--out",
        out.to_str().unwrap(),
    ];
    let o = echelon(&base);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("8 hops deep"), "{}", stderr(&o));
    let mut relayed = base.to_vec();
    relayed.extend(["--desired-motion", "relayed"]);
    let o = echelon(&relayed);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("hops deep"), "{}", stderr(&o));
    let saved = fs::read_to_string(out.join("scenario.toml")).unwrap();
    assert!(saved.contains("desired_motion = \"relayed\""), "{saved}");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn compare_scales_too() {
    let dir = scratch("swarm", "compare");
    let o = echelon(&[
        "compare",
        "--controllers",
        "proposed,fixed_time_smc",
        "--agents",
        "20",
        "--horizon",
        "0.2",
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = fs::read_to_string(dir.join("compare.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 20);
    let _ = fs::remove_dir_all(&dir);
}
