//! `\[plant\] airframe`: the built-in name, an airframe file (relative to the scenario's
//! directory) or an inline table; what it loads is flown, and the saved scenario repeats it.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use echelon_model::plant::fixed_wing::FixedWingParams;
use echelon_scenario::presets::apply_preset;
use echelon_scenario::scenario::{Scenario, ScenarioError};
use echelon_sim::engine::{Parallelism, RunStatus};
use echelon_sim::session::run_in_memory;
use echelon_sixdof::airframe::AEROSONDE_TOML;
use echelon_sixdof::Airframe;
use std::fs;
use std::path::{Path, PathBuf};

/// A fresh directory unique to this process and `name`.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "echelon-sim-airframe-file-{}-{name}",
        std::process::id()
    ));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// A 2 s fixed-wing scenario (Table 1, robust preset) whose `[plant]` section ends with
/// `airframe_line` (empty: no `airframe` key).
fn scenario_text(airframe_line: &str) -> String {
    format!("name = \"airframe\"\n[time]\nh = 0.01\nhorizon = 2.0\n\n[plant]\ntype = \"fixed_wing\"\n{airframe_line}\n")
}

/// Parses `text` as a scenario file in `dir`, applies the robust preset and validates.
fn load(text: &str, dir: &Path) -> Scenario {
    let mut s =
        Scenario::parse_toml_in(text, dir).unwrap_or_else(|e| panic!("{}", e.explain(text)));
    apply_preset(&mut s, "robust").unwrap();
    s.validate().unwrap();
    s
}

fn airframe_of(s: &Scenario) -> Airframe {
    match s.plant.params::<FixedWingParams>() {
        Some(p) => *p.airframe.loaded().unwrap(),
        None => panic!("not a fixed-wing scenario"),
    }
}

fn csv(s: &Scenario) -> Vec<u8> {
    let (status, _, csv) =
        run_in_memory(&s.clone().validated().unwrap(), Parallelism::Serial).unwrap();
    assert_eq!(status, RunStatus::Completed);
    csv
}

/// The Aerosonde file with its mass set to `mass` (the file's other values unchanged).
fn aerosonde_with_mass(mass: &str) -> String {
    let text = AEROSONDE_TOML.replace("mass = 11.0 ", &format!("mass = {mass} "));
    assert_ne!(text, AEROSONDE_TOML);
    text
}

#[test]
fn naming_the_built_in_aerosonde_is_the_default_bit_for_bit() {
    let dir = Path::new("/nonexistent-echelon-dir");
    let default = load(&scenario_text(""), dir);
    let named = load(&scenario_text("airframe = \"aerosonde\""), dir);
    assert_eq!(airframe_of(&default), Airframe::aerosonde());
    assert_eq!(default, named);
    assert!(csv(&default) == csv(&named), "the time series differ");
}

#[test]
fn an_airframe_file_is_loaded_and_flown() {
    let dir = scratch("heavier");
    let path = dir.join("heavy.toml");
    fs::write(&path, aerosonde_with_mass("14.0")).unwrap();
    // An absolute path, and the scenario file somewhere else entirely.
    let line = format!("airframe = {:?}", path.to_str().unwrap());
    let heavy = load(&scenario_text(&line), Path::new("/nonexistent-echelon-dir"));
    let a = airframe_of(&heavy);
    assert_eq!(a.mass.mass, 14.0);
    assert_eq!(
        Airframe {
            mass: Airframe::aerosonde().mass,
            ..a
        },
        Airframe::aerosonde(),
        "only the mass changed"
    );
    let default = load(&scenario_text(""), &dir);
    assert!(
        csv(&heavy) != csv(&default),
        "a 27 % heavier aircraft flies the same trajectory"
    );
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn a_relative_path_is_resolved_against_the_scenario_directory() {
    let dir = scratch("relative");
    fs::create_dir_all(dir.join("frames")).unwrap();
    fs::write(dir.join("frames/heavy.toml"), aerosonde_with_mass("12.5")).unwrap();
    let text = scenario_text("airframe = \"frames/heavy.toml\"");
    assert_eq!(airframe_of(&load(&text, &dir)).mass.mass, 12.5);
    // Resolved against the scenario's directory, not the current one: elsewhere it is missing.
    let elsewhere = dir.join("frames");
    let Err(ScenarioError::Parse(message)) = Scenario::parse_toml_in(&text, &elsewhere) else {
        panic!(
            "the file should be missing relative to {}",
            elsewhere.display()
        )
    };
    let missing = elsewhere.join("frames/heavy.toml");
    assert!(
        message.contains("`plant.airframe` at line 8, column 12")
            && message.contains(&format!("`{}`", missing.display()))
            && message.contains("resolved against the scenario file's directory"),
        "{message}"
    );
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn the_saved_scenario_holds_the_airframe_inline_and_round_trips() {
    let dir = scratch("round-trip");
    fs::write(dir.join("heavy.toml"), aerosonde_with_mass("13.25")).unwrap();
    let loaded = load(&scenario_text("airframe = \"heavy.toml\""), &dir);
    let saved = loaded.to_toml();
    assert!(
        saved.contains("[plant.airframe.mass]") && saved.contains("mass = 13.25"),
        "{saved}"
    );
    assert!(
        !saved.contains("heavy.toml"),
        "the path is not kept: {saved}"
    );
    // The saved text needs no file: it loads anywhere, even after the file is gone.
    fs::remove_file(dir.join("heavy.toml")).unwrap();
    let back = Scenario::from_toml_in(&saved, Path::new("/nonexistent-echelon-dir")).unwrap();
    assert_eq!(airframe_of(&back), airframe_of(&loaded));
    assert_eq!(back, loaded.resolved());
    assert_eq!(back.to_toml(), saved);
    // The default airframe is written out in full too.
    let default = load(&scenario_text(""), &dir).to_toml();
    let back = Scenario::from_toml(&default).unwrap();
    assert_eq!(airframe_of(&back), Airframe::aerosonde());
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn inline_parameters_are_checked_and_located_in_the_scenario() {
    let heavy = load(&scenario_text(""), Path::new("."));
    let text = heavy.to_toml().replace(
        "[plant.airframe.motor]\n",
        "[plant.airframe.motor]\nk_v = -1.0\n#",
    );
    let Err(ScenarioError::Invalid(e)) = Scenario::from_toml(&text) else {
        panic!("a negative K_V is invalid")
    };
    assert_eq!(e.field, "plant.airframe.motor.k_v");
    let shown = ScenarioError::Invalid(e).explain(&text);
    assert!(
        shown.contains("`plant.airframe.motor.k_v` at line"),
        "{shown}"
    );
    // An unknown inline parameter is located and a spelling suggested.
    let text = heavy.to_toml().replace(
        "[plant.airframe.mass]\n",
        "[plant.airframe.mass]\njyy = 1.0\n",
    );
    let Err(e) = Scenario::from_toml(&text) else {
        panic!("jyy is not a parameter")
    };
    let shown = e.to_string();
    assert!(
        shown.contains("`plant.airframe.mass.jyy` at line") && shown.contains("did you mean `jy`?"),
        "{shown}"
    );
    // Neither a name, a path nor a table.
    let e = Scenario::from_toml(&scenario_text("airframe = 5"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`plant.airframe` at line 8") && e.contains("the name of a built-in airframe"),
        "{e}"
    );
}

#[test]
fn bad_airframe_files_are_parse_errors_at_plant_airframe() {
    let dir = scratch("bad-files");
    fs::write(dir.join("negative.toml"), aerosonde_with_mass("-1.0")).unwrap();
    fs::write(
        dir.join("unknown.toml"),
        AEROSONDE_TOML.replace("[motor]\n", "[motor]\nkv = 1.0\n"),
    )
    .unwrap();
    fs::write(dir.join("garbage.toml"), [0xffu8, 0xfe, 0x00]).unwrap();
    for (file, needles) in [
        (
            "negative.toml",
            &["`mass.mass` at line 11, column 8", "> 0 (got -1)"][..],
        ),
        (
            "unknown.toml",
            &[
                "unknown field `kv`",
                "`motor.kv` at line",
                "did you mean `k_v`?",
            ][..],
        ),
        ("garbage.toml", &["cannot read airframe file", "UTF-8"][..]),
        ("missing.toml", &["cannot read airframe file"][..]),
        ("aerosond", &["did you mean the built-in `aerosonde`?"][..]),
    ] {
        let text = scenario_text(&format!("airframe = \"{file}\""));
        let Err(ScenarioError::Parse(message)) = Scenario::parse_toml_in(&text, &dir) else {
            panic!("{file}: not refused")
        };
        assert!(
            message.starts_with("invalid scenario field `plant.airframe` at line 8, column 12: "),
            "{file}: {message}"
        );
        for needle in needles {
            assert!(
                message.contains(needle),
                "{file}: no `{needle}` in {message}"
            );
        }
    }
    let _ = fs::remove_dir_all(&dir);
}
