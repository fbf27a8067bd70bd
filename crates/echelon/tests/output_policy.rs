//! The output policy end to end (docs/outputs.md, "Output directories"): every command lists
//! what it wrote in `manifest.json`; a rerun into a used directory leaves no stale file; a
//! directory holding anything else is refused (exit 2) unless `--force`, which never removes it.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::*;
use std::collections::BTreeSet;
use std::fs;
use std::path::Path;

/// Every file under `dir`, relative and `/`-separated.
fn files(dir: &Path) -> BTreeSet<String> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeSet<String>) {
        for e in fs::read_dir(dir).unwrap() {
            let path = e.unwrap().path();
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                let rel = path.strip_prefix(root).unwrap();
                out.insert(rel.to_string_lossy().replace('\\', "/"));
            }
        }
    }
    let mut out = BTreeSet::new();
    walk(dir, dir, &mut out);
    out
}

/// The files `dir`'s manifest lists, after checking it names `command`.
fn listed(dir: &Path, command: &str) -> BTreeSet<String> {
    let m = json(&dir.join("manifest.json"));
    assert_eq!(m["tool"], "echelon");
    assert_eq!(m["command"], command);
    m["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect()
}

/// The directory holds exactly the manifest and what it lists.
fn assert_exactly_listed(dir: &Path, command: &str) {
    let mut expected = listed(dir, command);
    expected.insert("manifest.json".into());
    assert_eq!(
        files(dir),
        expected,
        "{} holds unlisted files",
        dir.display()
    );
}

/// The case: a `compare` of every controller, then one of two into the same directory.
/// The second leaves no file of the first (the other controllers' directories are gone), and
/// the manifest lists exactly what is there.
#[test]
fn a_compare_rerun_leaves_no_stale_controller() {
    let dir = scratch("policy", "compare");
    let out = dir.join("out");
    let compare = |controllers: Option<&str>| {
        let mut args = vec!["compare", "-q", "--horizon", "0.5", "--out"];
        args.push(out.to_str().unwrap());
        if let Some(c) = controllers {
            args.extend(["--controllers", c]);
        }
        let o = echelon(&args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    };
    compare(None);
    assert_exactly_listed(&out, "compare");
    let all = files(&out);
    assert!(all.contains("time_triggered/summary.json"), "{all:?}");
    compare(Some("proposed,fixed_time_smc"));
    assert_exactly_listed(&out, "compare");
    let after = files(&out);
    let dirs: BTreeSet<&str> = after
        .iter()
        .filter_map(|f| f.split_once('/').map(|(d, _)| d))
        .collect();
    assert_eq!(
        dirs,
        ["figures", "fixed_time_smc", "proposed"]
            .into_iter()
            .collect()
    );
    let csv = fs::read_to_string(out.join("compare.csv")).unwrap();
    assert!(!csv.contains("time_triggered"), "{csv}");
}

/// A different command into a used directory replaces the earlier one's files whole: `run`
/// after `fidelity` leaves only `run`'s files, and `fidelity` after `run` only its own.
#[test]
fn another_command_replaces_the_earlier_ones_files() {
    let dir = scratch("policy", "switch");
    let out = dir.join("out");
    let o = echelon(&[
        "fidelity",
        "-q",
        "--horizon",
        "0.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_exactly_listed(&out, "fidelity");
    assert!(files(&out).contains("fixed_wing/timeseries.csv"));
    let o = echelon(&["run", "--horizon", "0.5", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("removed the") && stderr(&o).contains("earlier `fidelity`"),
        "the replacement is not said: {}",
        stderr(&o)
    );
    assert_exactly_listed(&out, "run");
    assert_eq!(
        files(&out),
        [
            "manifest.json",
            "scenario.toml",
            "summary.json",
            "timeseries.csv"
        ]
        .into_iter()
        .map(String::from)
        .collect()
    );
}

/// A directory holding a user's file is refused with exit 2, naming the directory, the file and
/// `--force`, and nothing is written; with `--force` the command runs and the file survives
/// this run and the next.
#[test]
fn a_directory_with_foreign_files_is_refused_unless_forced() {
    let dir = scratch("policy", "foreign");
    let out = dir.join("out");
    fs::create_dir_all(&out).unwrap();
    fs::write(out.join("thesis.tex"), "mine").unwrap();
    let run = |force: bool| {
        let mut args = vec![
            "run",
            "-q",
            "--horizon",
            "0.2",
            "--out",
            out.to_str().unwrap(),
        ];
        if force {
            args.push("--force");
        }
        echelon(&args)
    };
    let o = run(false);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains(out.to_str().unwrap()) && e.contains("thesis.tex") && e.contains("--force"),
        "{e}"
    );
    assert_eq!(
        files(&out),
        ["thesis.tex".to_string()].into_iter().collect()
    );
    for _ in 0..2 {
        let o = run(true);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert_eq!(fs::read_to_string(out.join("thesis.tex")).unwrap(), "mine");
        let mut expected = listed(&out, "run");
        expected.extend(["manifest.json".to_string(), "thesis.tex".to_string()]);
        assert_eq!(files(&out), expected);
    }
}

/// An output directory that cannot be made is an I/O error (exit 1) that names it.
#[test]
fn an_unwritable_out_is_an_io_error_naming_the_path() {
    let dir = scratch("policy", "unwritable");
    let file = dir.join("a-file");
    fs::write(&file, "").unwrap();
    let out = file.join("out");
    let o = echelon(&[
        "run",
        "-q",
        "--horizon",
        "0.1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains(out.to_str().unwrap()), "{}", stderr(&o));
}
