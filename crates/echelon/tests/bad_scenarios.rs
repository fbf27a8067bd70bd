//! The catalogue `tests/bad_scenarios/`: every malformed or out-of-range scenario is refused
//! with exit status 2, a message naming the field (with line and column), no output files and
//! no panic. See `tests/bad_scenarios/README.md` for the file format.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

fn catalogue() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_scenarios")
}

/// Non-empty lines of a sidecar file that are not `#` comments (empty if the file is absent).
fn lines(path: &Path) -> Vec<String> {
    fs::read_to_string(path)
        .map(|t| {
            t.lines()
                .map(str::trim)
                .filter(|l| !l.is_empty() && !l.starts_with('#'))
                .map(str::to_string)
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn every_bad_scenario_is_refused_with_its_message() {
    let mut cases: Vec<PathBuf> = fs::read_dir(catalogue())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    cases.sort();
    assert!(
        cases.len() >= 30,
        "the catalogue holds {} scenarios",
        cases.len()
    );
    let scratch =
        std::env::temp_dir().join(format!("echelon-bad-scenarios-{}", std::process::id()));
    let _ = fs::remove_dir_all(&scratch);
    let mut failures = Vec::new();
    for case in &cases {
        let name = case.file_stem().unwrap().to_string_lossy().into_owned();
        let expected = lines(&case.with_extension("expected"));
        assert!(!expected.is_empty(), "{name}: no {name}.expected");
        let out = scratch.join(&name);
        let o = Command::new(env!("CARGO_BIN_EXE_echelon"))
            .arg("run")
            .arg(case)
            .args(lines(&case.with_extension("args")))
            .arg("--out")
            .arg(&out)
            .output()
            .expect("the binary runs");
        let stderr = String::from_utf8_lossy(&o.stderr);
        let mut problems = Vec::new();
        if o.status.code() != Some(2) {
            problems.push(format!("exit status {:?}, not 2", o.status.code()));
        }
        for needle in &expected {
            if !stderr.contains(needle.as_str()) {
                problems.push(format!("missing `{needle}`"));
            }
        }
        if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") {
            problems.push("panicked".into());
        }
        if out.exists() {
            problems.push(format!("wrote outputs into {}", out.display()));
        }
        if !o.stdout.is_empty() {
            problems.push("printed a report on stdout".into());
        }
        if !problems.is_empty() {
            failures.push(format!(
                "{name}: {}\n--- stderr:\n{stderr}",
                problems.join("; ")
            ));
        }
    }
    let _ = fs::remove_dir_all(&scratch);
    assert!(
        failures.is_empty(),
        "{} of {} bad scenarios misbehaved:\n\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

#[test]
fn every_catalogue_entry_has_its_expectations() {
    for entry in fs::read_dir(catalogue()).unwrap() {
        let path = entry.unwrap().path();
        match path.extension().and_then(|e| e.to_str()) {
            Some("toml") => assert!(
                path.with_extension("expected").is_file(),
                "{} has no .expected file",
                path.display()
            ),
            Some("expected") | Some("args") => assert!(
                path.with_extension("toml").is_file(),
                "{} belongs to no scenario",
                path.display()
            ),
            _ => {}
        }
    }
}
