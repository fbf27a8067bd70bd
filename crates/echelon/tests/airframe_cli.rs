//! `echelon run` with `\[plant\] airframe = "FILE"`: the file is found next to the scenario
//! whatever the working directory, and the saved scenario.toml repeats the run without it.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::*;
use std::fs;
use std::process::Command;

#[test]
fn an_airframe_file_beside_the_scenario_is_flown_and_the_saved_run_repeats_without_it() {
    let dir = scratch("airframe", "beside");
    let frames = dir.join("scenarios/frames");
    fs::create_dir_all(&frames).unwrap();
    let heavy = echelon_sixdof_aerosonde().replace("mass = 11.0 ", "mass = 15.5 ");
    fs::write(frames.join("heavy.toml"), heavy).unwrap();
    let scenario = dir.join("scenarios/heavy.toml");
    fs::write(
        &scenario,
        "[time]\nhorizon = 1.0\n[plant]\ntype = \"fixed_wing\"\nairframe = \"frames/heavy.toml\"\n",
    )
    .unwrap();
    // The same scenario on the built-in Aerosonde flies differently.
    let default_scenario = dir.join("scenarios/default.toml");
    fs::write(
        &default_scenario,
        "[time]\nhorizon = 1.0\n[plant]\ntype = \"fixed_wing\"\n",
    )
    .unwrap();
    let default = dir.join("default");
    let o = echelon(&[
        "run",
        default_scenario.to_str().unwrap(),
        "-q",
        "--out",
        default.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let first = dir.join("first");
    // Run from the directory above the scenario's, naming it relatively: the airframe path is
    // relative to the scenario file's directory (`scenarios/`), not to the working directory.
    assert!(scenario.is_file());
    let o = Command::new(env!("CARGO_BIN_EXE_echelon"))
        .current_dir(&dir)
        .args(["run", "scenarios/heavy.toml", "-q", "--out"])
        .arg(&first)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let saved = fs::read_to_string(first.join("scenario.toml")).unwrap();
    assert!(
        saved.contains("[plant.airframe.mass]\nmass = 15.5\n"),
        "the saved scenario holds the airframe inline:\n{saved}"
    );
    assert!(
        fs::read(first.join("timeseries.csv")).unwrap()
            != fs::read(default.join("timeseries.csv")).unwrap(),
        "the heavier aircraft flies the default's trajectory"
    );
    // The saved scenario needs neither the file nor the directory it was in.
    fs::remove_dir_all(dir.join("scenarios")).unwrap();
    let second = dir.join("second");
    let o = echelon(&[
        "run",
        first.join("scenario.toml").to_str().unwrap(),
        "-q",
        "--out",
        second.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["scenario.toml", "timeseries.csv", "summary.json"] {
        assert!(
            fs::read(first.join(f)).unwrap() == fs::read(second.join(f)).unwrap(),
            "{f} differs on the re-run"
        );
    }
    let _ = fs::remove_dir_all(&dir);
}

/// The Aerosonde airframe file of `echelon-sixdof`.
fn echelon_sixdof_aerosonde() -> String {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../echelon-sixdof/airframes/aerosonde.toml"
    );
    fs::read_to_string(path).unwrap()
}
