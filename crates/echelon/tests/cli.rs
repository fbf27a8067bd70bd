//! End-to-end tests of the `echelon` binary: outputs, reproducibility, exit codes, errors.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::*;
use std::fs;

#[test]
fn default_run_writes_outputs_that_reproduce_exactly() {
    let dir = scratch("cli", "default");
    let first = dir.join("first");
    let o = echelon(&["run", "--out", first.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(
        table.contains("(0.124)") && table.contains("(8.2)"),
        "paper values shown:\n{table}"
    );
    for f in ["scenario.toml", "timeseries.csv", "summary.json"] {
        assert!(first.join(f).is_file(), "{f} missing");
        assert!(!first.join(format!("{f}.partial")).exists());
    }
    let summary = json(&first.join("summary.json"));
    assert_eq!(summary["status"], "completed");
    assert_eq!(summary["steps"], 10_000);
    assert_eq!(summary["h"], 0.01);
    let agents = summary["agents"].as_array().unwrap();
    assert_eq!(agents.len(), 3);
    for a in agents {
        for key in [
            "max_ratio_x",
            "max_ratio_y",
            "violation_steps",
            "first_violation_t",
        ] {
            assert!(a["bound"].get(key).is_some(), "bound.{key}");
        }
        for key in ["x", "y", "speed", "heading"] {
            assert!(a["settle"].get(key).is_some(), "settle.{key}");
        }
        for ch in ["heading", "velocity"] {
            for key in ["count", "ratio", "min", "mean", "max"] {
                assert!(a["events"][ch].get(key).is_some(), "events.{ch}.{key}");
            }
        }
        assert!(a["trigger_ratio_mean"].is_number());
    }
    // Re-running the written scenario reproduces the run byte for byte.
    let second = dir.join("second");
    let o = echelon(&[
        "run",
        first.join("scenario.toml").to_str().unwrap(),
        "--out",
        second.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["timeseries.csv", "summary.json", "scenario.toml"] {
        assert_eq!(
            fs::read(first.join(f)).unwrap(),
            fs::read(second.join(f)).unwrap(),
            "{f} differs"
        );
    }
}

#[test]
fn require_bounds_fails_in_paper_mode_and_passes_when_bounds_hold() {
    let dir = scratch("cli", "bounds");
    // Paper mode: UAV1 leaves its bound (spec §19 E2).
    let o = echelon(&[
        "run",
        "--require-bounds",
        "-q",
        "--out",
        dir.join("a").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    assert!(stderr(&o).contains("bound"));
    // A single follower starting on its slot never leaves it.
    let scenario = dir.join("on_slot.toml");
    fs::write(
        &scenario,
        r#"
[time]
horizon = 20.0
[formation]
source = "explicit"
[[formation.followers]]
offset = [-40.0, 40.0]
initial = { x = -20.0, y = 40.0, psi = 1.4711276743037347, u = 20.09975124224178, r = 0.0 }
[controller]
type = "proposed"
"#,
    )
    .unwrap();
    let o = echelon(&[
        "run",
        scenario.to_str().unwrap(),
        "--require-bounds",
        "-q",
        "--out",
        dir.join("b").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn bad_scenarios_name_the_field_and_never_panic() {
    let dir = scratch("cli", "bad");
    let cases: &[(&str, &str)] = &[
        ("[time]\nh = -0.01\n", "time.h"),
        ("[time]\nhorizon = 100.005\n", "time.horizon"),
        ("[time]\nstep = 0.01\n", "unknown field `step`"),
        ("[controller]\ntype = \"proposed\"\n[controller.guidance]\nk_y = 0.2\n", "controller.guidance.k_y"),
        ("[controller]\ntype = \"proposed\"\n[controller.yaw_rate]\nrobust_gain = 0.1\n", "controller.yaw_rate.robust_gain"),
        ("[controller]\ntype = \"pid\"\n", "pid"),
        ("[fault.thrust]\neffectiveness = 1.5\n", "fault.thrust.effectiveness"),
        ("[trigger.yaw]\ngamma = 0.1\nphi = 0.0\n", "trigger.yaw.phi"),
        ("[time]\nh = \"fast\"\n", "h"),
        (
            "[formation]\nsource = \"explicit\"\n[[formation.followers]]\noffset = [0.0, 0.0]\nneighbour = 1\ninitial = { x = 0.0, y = 0.0, psi = 0.0, u = 1.0, r = 0.0 }\n",
            "formation.followers[0].neighbour",
        ),
        ("[formation]\nsource = \"explicit\"\nfollowers = []\n", "formation.followers"),
        ("this is not toml", "TOML"),
    ];
    for (k, (text, needle)) in cases.iter().enumerate() {
        let path = dir.join(format!("bad{k}.toml"));
        fs::write(&path, text).unwrap();
        let o = echelon(&[
            "run",
            path.to_str().unwrap(),
            "--out",
            dir.join(format!("out{k}")).to_str().unwrap(),
        ]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "case {k}: {err}");
        assert!(
            err.contains(needle) || err.to_lowercase().contains(&needle.to_lowercase()),
            "case {k}: `{needle}` not in: {err}"
        );
        assert!(!err.contains("panicked"), "case {k}: {err}");
        assert!(
            !dir.join(format!("out{k}")).join("summary.json").exists(),
            "no outputs for a bad scenario"
        );
    }
    let o = echelon(&[
        "run",
        "--preset",
        "no_such_preset",
        "--out",
        dir.join("p").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("robust"),
        "lists the known presets: {}",
        stderr(&o)
    );
}

#[test]
fn a_diverging_run_exits_3_and_keeps_its_data() {
    let dir = scratch("cli", "diverge");
    let scenario = dir.join("runaway.toml");
    fs::write(&scenario, "[divergence]\nmax_speed = 5.0\n").unwrap();
    let out = dir.join("out");
    let o = echelon(&[
        "run",
        scenario.to_str().unwrap(),
        "-q",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("diverged"));
    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["status"], "diverged");
    assert_eq!(summary["divergence"]["signal"], "u");
    let rows = fs::read_to_string(out.join("timeseries.csv"))
        .unwrap()
        .lines()
        .count();
    assert!(
        rows > 10,
        "the time series up to the divergence is kept ({rows} lines)"
    );
}

/// Every example scenario in `scenarios/` is valid and flies (5 s, no warning, exit 0), and its
/// saved scenario.toml is what ran (an in-process run of it gives the same time series). The
/// aircraft examples fly the 6-DOF plant with the options their comments describe, and those
/// options take effect: the 8 m/s crosswind from the north (w_n = −8) changes the run; the
/// light low-altitude Dryden turbulence (σ_u = σ_v = 1.06, σ_w = 0.7 m/s) is seeded (seed 0:
/// the run repeats in another process, another seed gives other gusts) and changes the run,
/// as does the measured ground speed; the Table 1 example flies in calm air with the recover
/// guidance.
#[test]
fn the_example_scenarios_run() {
    use echelon_control::guidance::GuidanceMode;
    use echelon_control::proposed::{GainMap, ProposedParams};
    use echelon_model::plant::fixed_wing::{
        DrydenParams, FixedWingModel, FixedWingParams, RateFeedback,
    };
    use echelon_scenario::plant::PlantSpec;
    use echelon_scenario::scenario::{FormationSpec, Scenario};
    use echelon_sim::engine::Parallelism;
    use echelon_sim::session::run_in_memory;

    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut files: Vec<_> = fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 4, "{files:?}");
    let dir = scratch("cli", "examples");
    let csv_of = |s: &Scenario| {
        run_in_memory(&s.clone().validated().unwrap(), Parallelism::Serial)
            .unwrap()
            .2
    };
    let mut aircraft = Vec::new();
    for file in &files {
        let name = file.file_stem().unwrap().to_string_lossy().into_owned();
        let out = dir.join(&name);
        let o = echelon(&[
            "run",
            file.to_str().unwrap(),
            "--horizon",
            "5",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        assert!(!stderr(&o).contains("warning"), "{name}: {}", stderr(&o));
        let saved = fs::read_to_string(out.join("scenario.toml")).unwrap();
        let scenario =
            Scenario::from_toml(&saved).unwrap_or_else(|e| panic!("{name}: {}", e.explain(&saved)));
        let ran = fs::read(out.join("timeseries.csv")).unwrap();
        assert!(
            csv_of(&scenario) == ran,
            "{name}: scenario.toml does not give the run's time series"
        );
        if !name.starts_with("aircraft_") {
            continue;
        }
        aircraft.push(name.clone());
        assert!(saved.contains("type = \"fixed_wing\""), "{name}");
        assert!(
            String::from_utf8_lossy(&o.stdout).contains("6-DOF Aerosonde"),
            "{name}"
        );
        let Some(plant) = scenario.plant.params::<FixedWingParams>().cloned() else {
            panic!("{name}: {:?}", scenario.plant)
        };
        let Some(law) = scenario.controller.params::<ProposedParams>() else {
            panic!("{name}: {:?}", scenario.controller)
        };
        assert_eq!(law.gain_map, GainMap::B, "{name}: gain map B");
        // The same scenario with the plant changed by `change`, run for the same 5 s.
        let variant = |change: &dyn Fn(&mut FixedWingParams)| {
            let mut p = plant.clone();
            change(&mut p);
            csv_of(&Scenario {
                plant: PlantSpec::of::<FixedWingModel>(p),
                ..scenario.clone()
            })
        };
        match name.as_str() {
            "aircraft_crosswind" => {
                assert_eq!(plant.wind, [-8.0, 0.0, 0.0], "{name}: 8 m/s from the north");
                assert_eq!(plant.turbulence, None, "{name}");
                assert_eq!(plant.rate_feedback, RateFeedback::ReferenceModel, "{name}");
                assert_eq!(
                    scenario.controller.guidance().mode,
                    GuidanceMode::Robust,
                    "{name}"
                );
                // The saved scenario keeps the generator (a V of three), not its followers.
                match &scenario.formation {
                    FormationSpec::Generated(g) => {
                        assert_eq!(
                            (g.count, g.pattern),
                            (3, echelon_model::formation::FormationPattern::V),
                            "{name}: a V of three"
                        );
                    }
                    other => panic!("{name}: the generator was not kept: {other:?}"),
                }
                assert_eq!(scenario.followers().len(), 3, "{name}: a V of three");
                assert!(
                    variant(&|p| p.wind = [0.0; 3]) != ran,
                    "{name}: the wind changes nothing"
                );
            }
            "aircraft_turbulence" => {
                let light = DrydenParams::LIGHT_LOW_ALTITUDE;
                assert_eq!(plant.turbulence, Some(light), "{name}");
                assert_eq!(
                    (light.sigma_u, light.sigma_v, light.sigma_w),
                    (1.06, 1.06, 0.7)
                );
                assert_eq!(plant.turbulence_seed, 0, "{name}");
                assert_eq!(plant.rate_feedback, RateFeedback::MeasuredSpeed, "{name}");
                assert_eq!(plant.wind, [0.0; 3], "{name}");
                assert_eq!(
                    scenario.controller.guidance().mode,
                    GuidanceMode::Robust,
                    "{name}"
                );
                assert!(
                    variant(&|p| p.turbulence = None) != ran,
                    "{name}: the turbulence changes nothing"
                );
                assert!(
                    variant(&|p| p.turbulence_seed = 1) != ran,
                    "{name}: the seed changes nothing"
                );
                assert!(
                    variant(&|p| p.rate_feedback = RateFeedback::ReferenceModel) != ran,
                    "{name}: the measured ground speed changes nothing"
                );
            }
            "aircraft_table1_recover" => {
                assert_eq!(plant.wind, [0.0; 3], "{name}");
                assert_eq!(plant.turbulence, None, "{name}");
                assert_eq!(plant.rate_feedback, RateFeedback::ReferenceModel, "{name}");
                assert_eq!(
                    scenario.controller.guidance().mode,
                    GuidanceMode::Recover,
                    "{name}"
                );
            }
            _ => panic!("{name}: an aircraft example whose comments this test does not check"),
        }
    }
    assert_eq!(
        aircraft,
        [
            "aircraft_crosswind",
            "aircraft_table1_recover",
            "aircraft_turbulence"
        ]
    );
}

/// The paper's values are printed beside ours only in its setting (Table 1 on the point mass,
/// its reference, 100 s, the proposed law): not beside a shorter run, a swarm-like generated
/// formation or the aircraft.
#[test]
fn the_papers_values_are_shown_only_where_they_apply() {
    let dir = scratch("cli", "paper-values");
    for (k, extra) in [
        &["--horizon", "20"][..],
        &["--agents", "3", "--horizon", "100"][..],
        &["--plant", "fixed_wing", "--horizon", "1"][..],
    ]
    .iter()
    .enumerate()
    {
        let out = dir.join(k.to_string());
        let mut args = vec!["run", "--out", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = echelon(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            !text.contains("(0.124)") && !text.contains("(28)") && !text.contains("(8.2)"),
            "paper values beside {extra:?}:\n{text}"
        );
        assert!(text.contains("not the paper's setting"), "{text}");
    }
}

/// A closed stdout (`echelon run | head -1`) is no panic: the command finishes its files and
/// exits 0, with nothing about a panic on stderr.
#[test]
fn a_closed_stdout_is_not_a_panic() {
    let dir = scratch("cli", "closed-stdout");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_echelon"))
        .args(["run", "--horizon", "1", "--out"])
        .arg(dir.join("out"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    assert!(dir.join("out/summary.json").is_file());
}

/// On a pipe (not a terminal) progress is plain lines on stderr, one per interval, for the
/// set-up of the agents and for the flight, each ending with how long it took;
/// `ECHELON_PROGRESS=off` and `--quiet` silence them; stdout is the same either way.
#[test]
fn progress_on_a_pipe_is_plain_lines() {
    let dir = scratch("cli", "progress-lines");
    let run = |vars: &[(&str, &str)], quiet: bool| {
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_echelon"));
        cmd.args([
            "run",
            "--agents",
            "20000",
            "--horizon",
            "0.05",
            "--record-every",
            "5",
        ]);
        cmd.args(["--record-agents", "1", "--force", "--out"]);
        cmd.arg(dir.join("out"));
        if quiet {
            cmd.arg("-q");
        }
        cmd.env_remove("ECHELON_PROGRESS");
        for (k, v) in vars {
            cmd.env(k, v);
        }
        let o = cmd.output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        o
    };
    let o = run(&[("ECHELON_PROGRESS_EVERY", "0")], false);
    let err = stderr(&o);
    for needle in [
        "setting up 20000 followers: ",
        "setting up 20000 followers: done in ",
        "flying: ",
        "flying: done in ",
    ] {
        assert!(err.contains(needle), "no `{needle}` in:\n{err}");
    }
    assert!(
        !err.contains('\r') && !err.contains('\u{1b}'),
        "terminal codes on a pipe:\n{err}"
    );
    let quiet_stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    for (vars, quiet) in [(&[("ECHELON_PROGRESS", "off")][..], false), (&[][..], true)] {
        let o = run(vars, quiet);
        let err = stderr(&o);
        assert!(
            !err.contains("flying") && !err.contains("setting up"),
            "{err}"
        );
        if !quiet {
            let a = quiet_stdout.lines().filter(|l| !l.starts_with("wall time"));
            let b = String::from_utf8_lossy(&o.stdout).into_owned();
            let b: Vec<&str> = b.lines().filter(|l| !l.starts_with("wall time")).collect();
            assert_eq!(a.collect::<Vec<_>>(), b, "progress changed stdout");
        }
    }
}

/// A misspelt name on the command line gets a suggestion and exit 2: controllers, presets,
/// plants and formation patterns alike.
#[test]
fn misspelt_names_get_a_suggestion() {
    for (args, meant) in [
        (&["compare", "--controllers", "propsed"][..], "proposed"),
        (&["run", "--preset", "robst"][..], "robust"),
        (&["run", "--plant", "fixed_wnig"][..], "fixed_wing"),
        (&["run", "--formation", "gird"][..], "grid"),
        (&["reproduce", "--plant", "point_mas"][..], "point_mass"),
    ] {
        let o = echelon(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(&format!("'{meant}'")),
            "{args:?}: no suggestion of {meant}: {}",
            stderr(&o)
        );
    }
}

/// `--timeseries parquet` writes timeseries.parquet instead of the CSV, keeps the choice in
/// scenario.toml (`[record] format`), and a replay of that file writes the same bytes.
#[test]
fn a_parquet_time_series_is_kept_by_the_scenario_and_replays() {
    let dir = scratch("cli", "parquet");
    let (first, second) = (dir.join("first"), dir.join("second"));
    let o = echelon(&[
        "run",
        "-q",
        "--horizon",
        "5",
        "--timeseries",
        "parquet",
        "--out",
        first.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(first.join("timeseries.parquet").is_file());
    assert!(!first.join("timeseries.csv").exists());
    let toml = fs::read_to_string(first.join("scenario.toml")).unwrap();
    assert!(toml.contains("format = \"parquet\""), "{toml}");
    let o = echelon(&[
        "run",
        "-q",
        first.join("scenario.toml").to_str().unwrap(),
        "--out",
        second.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        fs::read(first.join("timeseries.parquet")).unwrap()
            == fs::read(second.join("timeseries.parquet")).unwrap(),
        "the replay wrote other bytes"
    );
    // Without the option nothing of it is written into scenario.toml.
    let third = dir.join("third");
    let o = echelon(&[
        "run",
        "-q",
        "--horizon",
        "1",
        "--out",
        third.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let toml = fs::read_to_string(third.join("scenario.toml")).unwrap();
    assert!(!toml.contains("format ="), "{toml}");
}

/// `--fast` runs the fast arithmetic, says so in the scenario's name and keeps it in
/// scenario.toml (`[engine] arithmetic`), whose replay writes the same bytes; `--exact` over
/// that file runs the exact arithmetic again (other bytes, no `[engine]` written); `compare
/// --fast` flies every law so; `--fast --exact` is refused.
#[test]
fn the_fast_arithmetic_is_kept_by_the_scenario_and_replays() {
    let dir = scratch("cli", "fast");
    let [first, second, third] = ["first", "second", "third"].map(|n| dir.join(n));
    let run = |args: &[&str], out: &std::path::Path| {
        let mut all = vec!["run", "-q"];
        all.extend_from_slice(args);
        all.extend(["--out", out.to_str().unwrap()]);
        echelon(&all)
    };
    let o = run(&["--horizon", "3", "--fast"], &first);
    assert!(o.status.success(), "{}", stderr(&o));
    let toml = fs::read_to_string(first.join("scenario.toml")).unwrap();
    assert!(toml.contains("[engine]\narithmetic = \"fast\""), "{toml}");
    assert!(toml.contains("arithmetic=fast"), "named: {toml}");
    let saved = first.join("scenario.toml");
    let o = run(&[saved.to_str().unwrap()], &second);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = |d: &std::path::Path| fs::read(d.join("timeseries.csv")).unwrap();
    assert!(csv(&first) == csv(&second), "the replay wrote other bytes");
    let o = run(&[saved.to_str().unwrap(), "--exact"], &third);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        csv(&first) != csv(&third),
        "--exact computed with the fast functions"
    );
    let toml = fs::read_to_string(third.join("scenario.toml")).unwrap();
    assert!(!toml.contains("[engine]"), "{toml}");

    // `compare --fast` flies every law in the fast arithmetic (each has a lane version).
    let cmp = dir.join("compare");
    let o = echelon(&[
        "compare",
        "-q",
        "--fast",
        "--horizon",
        "3",
        "--out",
        cmp.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut laws = 0;
    for entry in fs::read_dir(&cmp).unwrap() {
        let saved = entry.unwrap().path().join("scenario.toml");
        if let Ok(toml) = fs::read_to_string(&saved) {
            assert!(
                toml.contains("arithmetic = \"fast\""),
                "{}",
                saved.display()
            );
            laws += 1;
        }
    }
    assert!(laws >= 3, "{laws} controllers flown");
    let o = run(&["--fast", "--exact"], &dir.join("both"));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("cannot be used with"), "{}", stderr(&o));
}
