//! `echelon reproduce` end to end (primary configuration, the full 100 s run): every figure is
//! written and not blank, Table 2 and the report carry exactly the numbers of summary.json,
//! and the HTML report is self-contained and opens in a real browser without errors.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use echelon_sim::metrics::Summary;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use echelon_report::figures::PAPER_FIGURES as FIGURES;

mod common;
use common::browser::{self, decode_png, find_browser, grey_std, is_ci};

/// Runs the reproduction once for all tests of this file.
fn out_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("reproduce-test");
        let _ = std::fs::remove_dir_all(&dir);
        let status = Command::new(env!("CARGO_BIN_EXE_echelon"))
            .args(["reproduce", "--primary-only", "--quiet", "--out"])
            .arg(&dir)
            .status()
            .expect("the echelon binary runs");
        assert!(status.success(), "echelon reproduce failed: {status}");
        dir
    })
}

fn read(name: &str) -> String {
    std::fs::read_to_string(out_dir().join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn summary() -> Summary {
    serde_json::from_str(&read("runs/paper/summary.json")).expect("summary.json parses")
}

#[test]
fn every_figure_is_written_as_png_and_svg_and_is_not_blank() {
    for name in FIGURES {
        let png = std::fs::read(out_dir().join(format!("{name}.png"))).unwrap();
        let (w, h, rgb) = decode_png(&png);
        assert!(w >= 1000 && h >= 700, "{name}: {w}×{h}");
        assert!(grey_std(&rgb) > 10.0, "{name}: blank-looking PNG");
        let svg = read(&format!("{name}.svg"));
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{name}"
        );
        assert!(
            svg.matches("<polyline").count()
                + svg.matches("<path").count()
                + svg.matches("<rect").count()
                > 20
        );
    }
    for f in [
        "table2.md",
        "table2.csv",
        "report.md",
        "report.html",
        "claims.json",
        "runs/paper/scenario.toml",
        "runs/paper/timeseries.csv",
    ] {
        assert!(out_dir().join(f).is_file(), "{f} missing");
    }
}

#[test]
fn table2_carries_the_numbers_of_summary_json() {
    let s = summary();
    let csv = read("table2.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let mut seen = 0;
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f[col("configuration")], "paper");
        let id: usize = f[col("uav")].parse().unwrap();
        let a = s.agents.iter().find(|a| a.id == id).unwrap();
        let e = match f[col("loop")] {
            "heading" => &a.events.heading,
            "velocity" => &a.events.velocity,
            other => panic!("loop {other}"),
        };
        // Exact: both files hold the shortest round-trip text of the same f64 (serde_json is
        // built with `float_roundtrip` for this test).
        let same = |text: &str, v: Option<f64>| text.parse::<f64>().ok() == v;
        assert_eq!(f[col("events")].parse::<u64>().unwrap(), e.count);
        for (name, v) in [
            ("event_ratio", Some(e.ratio)),
            ("min_s", e.min),
            ("mean_s", e.mean),
            ("max_s", e.max),
            ("trigger_ratio_mean", Some(a.trigger_ratio_mean)),
        ] {
            assert!(
                same(f[col(name)], v),
                "UAV{id} {name}: {} vs {v:?}",
                f[col(name)]
            );
        }
        seen += 1;
    }
    assert_eq!(seen, 2 * s.agents.len());
    let md = read("table2.md");
    for a in &s.agents {
        let row = format!(
            "| {} | ours | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {} / {} | {:.1} % |",
            a.id,
            a.events.heading.min.unwrap(),
            a.events.heading.max.unwrap(),
            a.events.heading.mean.unwrap(),
            a.events.velocity.min.unwrap(),
            a.events.velocity.max.unwrap(),
            a.events.velocity.mean.unwrap(),
            a.events.heading.count,
            a.events.velocity.count,
            100.0 * a.trigger_ratio_mean
        );
        assert!(md.contains(&row), "table2.md lacks `{row}`");
    }
    // The paper's Table 2 and ratios are beside ours.
    for needle in [
        "| 1 | paper | 0.010 | 0.970 | 0.124 |",
        "8.2 %",
        "8.6 %",
        "9.2 %",
    ] {
        assert!(md.contains(needle), "table2.md lacks `{needle}`");
    }
}

/// report.md and report.html print summary.json's numbers (bound margins, settle times,
/// trigger ratios, final speed errors), and the bound claim's verdict is the one summary.json
/// implies, with its reason when the bounds were left.
#[test]
fn the_report_carries_the_numbers_of_summary_json() {
    let s = summary();
    for file in ["report.md", "report.html"] {
        let text = read(file);
        for a in &s.agents {
            let settle = |v: Option<f64>| {
                v.map(|x| format!("{x:.1} s"))
                    .unwrap_or_else(|| "never".into())
            };
            for needle in [
                format!(
                    "max |e_x|/b_x = {:.2}, max |e_y|/b_y = {:.2}, outside {:.2} s",
                    a.bound.max_ratio_x, a.bound.max_ratio_y, a.bound.violation_time
                ),
                format!("UAV{} {}", a.id, settle(a.settle.y)),
                format!("UAV{} {}", a.id, settle(a.settle.speed)),
                format!("UAV{} {:.1} %", a.id, 100.0 * a.trigger_ratio_mean),
                format!("Δu = {:+.3} m/s", a.final_errors.speed_error),
            ] {
                // Markdown tables escape `|` as `\|`.
                let escaped = needle.replace('|', "\\|");
                assert!(
                    text.contains(&needle) || text.contains(&escaped),
                    "{file} lacks `{needle}`"
                );
            }
        }
    }
    // The bound claim's verdict follows summary.json in both outcomes: "reproduced" when every
    // follower stayed inside, otherwise "partly" / "not reproduced" (some / none stayed) with
    // the reason (§19 E2) and the √2·b trap of the printed law named.
    let md = read("report.md");
    let bounds_line = md
        .lines()
        .find(|l| l.starts_with("| errors stay within"))
        .expect("report.md has the bound claim's row");
    let inside = s
        .agents
        .iter()
        .filter(|a| a.bound.violation_steps == 0)
        .count();
    assert_eq!(s.bounds_held, inside == s.agents.len());
    if s.bounds_held {
        assert!(bounds_line.ends_with("| reproduced |"), "{bounds_line}");
        assert!(
            !md.contains("leave their bounds"),
            "held, yet a reason is given"
        );
    } else {
        let verdict = if inside == 0 {
            "| not reproduced |"
        } else {
            "| partly |"
        };
        assert!(bounds_line.ends_with(verdict), "{bounds_line}");
        assert!(md.contains("leave their bounds") && md.contains("(E2)") && md.contains("√2·b"));
    }
    // Which outcome it is today: in paper mode the followers that start far from their slots
    // leave their bounds at start-up (README, "What the reproduction shows"), so the branch
    // with the reason is the one exercised.
    assert!(!s.bounds_held, "the paper-mode run kept every bound");
}

/// claims.json parses, holds the primary configuration with one claim per key (each verdict
/// one of the four the report knows), records the context the run's scenario.toml implies
/// (paper-mode guidance, the calibrated triggers on the calibration's own scenario, its
/// `[metrics]`), agrees exactly with the claim rules applied to the run's summary.json, its own
/// series metrics and that context (`echelon_report::claims::evaluate`), and the report's claim
/// table prints the same verdict for each claim and its rules print each claim's rule.
#[test]
fn claims_json_agrees_with_the_claim_rules_and_with_the_report() {
    use echelon_report::claims::{
        evaluate, ClaimInputs, FollowerSeriesMetrics, RunContext, TriggerOrigin, Verdict,
    };
    let claims: serde_json::Value =
        serde_json::from_str(&read("claims.json")).expect("claims.json parses");
    let configs = claims.as_array().expect("claims.json is an array");
    assert_eq!(configs.len(), 1, "--primary-only runs one configuration");
    assert_eq!(configs[0]["configuration"], "paper");
    let listed = configs[0]["claims"].as_array().expect("claims");
    // Verdicts from the known set, keys unique.
    let known: Vec<serde_json::Value> = [
        Verdict::Reproduced,
        Verdict::Partly,
        Verdict::NotReproduced,
        Verdict::NotAssessed,
    ]
    .iter()
    .map(|v| serde_json::to_value(v).unwrap())
    .collect();
    let mut keys = std::collections::HashSet::new();
    for c in listed {
        assert!(known.contains(&c["verdict"]), "unknown verdict in {c}");
        assert!(keys.insert(c["key"].as_str().expect("a key")), "{c}");
    }
    // The same rules applied again give the same claims (keys, verdicts, texts), from
    // summary.json and the series metrics the file records.
    let metrics: Vec<FollowerSeriesMetrics> = configs[0]["series_metrics"]
        .as_array()
        .expect("series_metrics")
        .iter()
        .map(|m| {
            // JSON has no NaN: a null is one.
            let f = |k: &str| {
                let v = m.get(k).unwrap_or_else(|| panic!("{k} missing in {m}"));
                v.as_f64().unwrap_or_else(|| {
                    assert!(v.is_null(), "{k}: {v}");
                    f64::NAN
                })
            };
            let back = FollowerSeriesMetrics {
                id: m["id"].as_u64().unwrap() as usize,
                initial_distance: f("initial_distance"),
                initial_speed: f("initial_speed"),
                initial_target_speed: f("initial_target_speed"),
                initial_course_offset: f("initial_course_offset"),
                initial_bound_ratio: f("initial_bound_ratio"),
                peak_speed_first_10s: f("peak_speed_first_10s"),
                thrust_stable: f("thrust_stable"),
                torque_stable: f("torque_stable"),
                heading_density_drop: f("heading_density_drop"),
                velocity_density_drop: f("velocity_density_drop"),
                heading_early_late: f("heading_early_late"),
                velocity_early_late: f("velocity_early_late"),
                thrust_estimate_r2: f("thrust_estimate_r2"),
                torque_estimate_r2: f("torque_estimate_r2"),
                final_b_x: f("final_b_x"),
                final_b_y: f("final_b_y"),
            };
            // Every field read, none left over.
            assert_eq!(&serde_json::to_value(&back).unwrap(), m);
            back
        })
        .collect();
    let scenario =
        echelon_scenario::scenario::Scenario::from_toml(&read("runs/paper/scenario.toml")).unwrap();
    let trap =
        scenario.controller.guidance().mode == echelon_control::guidance::GuidanceMode::Paper;
    assert!(
        trap,
        "the primary configuration flies the printed (paper-mode) guidance"
    );
    let context: RunContext =
        serde_json::from_value(configs[0]["context"].clone()).expect("claims.json has a context");
    assert_eq!(context, RunContext::of(&scenario));
    assert_eq!(
        context,
        RunContext {
            trap_mode: true,
            triggers: TriggerOrigin::FittedHere,
            tolerances: scenario.metrics,
        },
        "the primary configuration is the calibration's own scenario with its triggers"
    );
    let summary = summary();
    let inputs = ClaimInputs {
        summary: &summary,
        metrics: &metrics,
        context,
    };
    let expected = evaluate(&inputs);
    assert_eq!(
        configs[0]["claims"],
        serde_json::to_value(&expected).unwrap(),
        "claims.json is not what the claim rules give for this run"
    );
    // The report's table row of each claim (found by the paper's statement) ends with the
    // same verdict, and the summary line counts them.
    let md = read("report.md");
    for c in &expected {
        let row = md
            .lines()
            .find(|l| l.starts_with('|') && l.contains(&format!("| {} |", c.statement)))
            .unwrap_or_else(|| panic!("report.md has no row for `{}`", c.key));
        assert!(
            row.ends_with(&format!("| {} |", c.verdict.label())),
            "{}: claims.json says {:?}, report.md `{row}`",
            c.key,
            c.verdict
        );
    }
    let count = |v: Verdict| expected.iter().filter(|c| c.verdict == v).count();
    let line = format!(
        "of {} claims checked, {} reproduced, {} partly, {} not reproduced ({} not assessed here)",
        expected.len() - count(Verdict::NotAssessed),
        count(Verdict::Reproduced),
        count(Verdict::Partly),
        count(Verdict::NotReproduced),
        count(Verdict::NotAssessed)
    );
    assert!(md.contains(&line), "report.md lacks `{line}`");
    let rules = md
        .split("## How the verdicts are decided")
        .nth(1)
        .expect("report.md has the rules");
    for c in &expected {
        assert!(
            rules.contains(&format!("({}): {}", c.section, c.rule)),
            "report.md does not state the rule of `{}`",
            c.key
        );
    }
}

#[test]
fn the_html_report_is_self_contained() {
    let html = read("report.html");
    assert!(html.starts_with("<!DOCTYPE html>"));
    // The inlined PNGs' base64 may spell anything (`//CDn` has happened): check the markup
    // around them.
    let mut markup = String::new();
    for (i, part) in html.split("data:image/png;base64,").enumerate() {
        markup.push_str(if i == 0 {
            part
        } else {
            part.split_once('"').map_or("", |(_, rest)| rest)
        });
    }
    let lower = markup.to_lowercase();
    for forbidden in [
        "http:", "https:", "<link", "@import", "url(", "//cdn", "<iframe",
    ] {
        assert!(
            !lower.contains(forbidden),
            "report.html contains `{forbidden}`"
        );
    }
    let srcs: Vec<&str> = html.split("src=\"").skip(1).collect();
    assert!(!srcs.is_empty());
    for s in &srcs {
        assert!(
            s.starts_with("data:image/png;base64,"),
            "external src: {}",
            &s[..s.len().min(60)]
        );
    }
    // Every figure of the primary run is inlined.
    assert_eq!(html.matches("<img ").count(), FIGURES.len());
    for name in FIGURES {
        assert!(
            html.contains(&format!("{name}.png")),
            "{name} not in the report"
        );
    }
    // Scripts are inline only.
    assert!(!html.contains("<script src"));
}

#[test]
fn the_report_names_the_point_mass_plant() {
    let md = read("report.md");
    assert!(
        md.starts_with("# Does it reproduce the paper? —"),
        "{}",
        &md[..80]
    );
    assert!(md.contains("Plant: `point_mass` — the planar point mass of §4.1"));
    let svg = read("fig05_x_error.svg");
    assert!(
        svg.contains("plant point_mass"),
        "the figure note names the plant"
    );
}

/// `reproduce --plant fixed_wing` writes the same layout with the plant named in the report,
/// the figure notes and the scenario, exits with the status its summaries imply (and today
/// completes), and its run differs from the point mass's.
#[test]
fn reproduce_on_the_fixed_wing_writes_a_report_that_names_the_plant() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("reproduce-fixed-wing");
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_echelon"))
        .args([
            "reproduce",
            "--primary-only",
            "--quiet",
            "--plant",
            "fixed_wing",
            "--out",
        ])
        .arg(&dir)
        .output()
        .expect("the echelon binary runs");
    let file = |name: &str| {
        std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    let summary: Summary = serde_json::from_str(&file("runs/paper/summary.json")).unwrap();
    // The exit status follows the summaries: 3 exactly when some configuration's summary.json
    // says "diverged" (the report is still written), 0 otherwise.
    let mut statuses = Vec::new();
    for entry in std::fs::read_dir(dir.join("runs")).unwrap() {
        let run = entry.unwrap().path();
        let s: Summary =
            serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(s.status == "diverged", s.divergence.is_some(), "{run:?}");
        statuses.push(s.status);
    }
    assert_eq!(statuses.len(), 1, "--primary-only runs one configuration");
    let diverged = statuses.iter().any(|s| s == "diverged");
    let expected = if diverged { 3 } else { 0 };
    assert_eq!(
        out.status.code(),
        Some(expected),
        "statuses {statuses:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Today the aircraft completes the 100 s (exit 0): its command envelope (the default since
    // issue #7) keeps r_d and u_d inside its turn and speed limits, so no signal goes
    // non-finite and no follower drifts past `divergence.max_position_error`, although the
    // far-out followers never get back inside their bounds (docs/results.md, "6-DOF
    // fixed-wing plant"). A divergence here would be a regression of the aircraft or autopilot.
    assert_eq!(
        statuses,
        ["completed"],
        "the fixed-wing paper run no longer completes"
    );
    let md = file("report.md");
    assert!(
        md.starts_with("# Does it reproduce the paper on the plant `fixed_wing`?"),
        "{}",
        &md[..100]
    );
    assert!(md.contains("Plant: `fixed_wing` — the 6-DOF Aerosonde behind its autopilot"));
    assert!(
        md.contains("--plant fixed_wing"),
        "the command line is in the report"
    );
    assert_eq!(md.contains("## Runs that diverged"), expected == 3);
    let html = file("report.html");
    assert!(html.contains("<title>Echelon — reproduction of Ma, Gong &amp; Wang (Drones 2024) on the plant `fixed_wing`</title>"));
    assert!(file("runs/paper/scenario.toml").contains("type = \"fixed_wing\""));
    // Same layout as on the point mass, and the figure notes name the plant.
    for name in FIGURES {
        assert!(
            dir.join(format!("{name}.png")).is_file(),
            "{name}.png missing"
        );
        assert!(
            file(&format!("{name}.svg")).contains("plant fixed_wing"),
            "{name}.svg does not name the plant"
        );
    }
    for f in [
        "table2.md",
        "table2.csv",
        "claims.json",
        "runs/paper/timeseries.csv",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    // The aircraft's run is not the point mass's.
    assert_ne!(summary, self::summary());
}

/// One paper result (issue #12): `echelon run` on the embedded scenario is the `paper`
/// configuration of `reproduce`, the same scenario (name included) and the same run, byte for
/// byte, when it records the same steps.
#[test]
fn the_default_run_is_the_paper_configuration_of_reproduce() {
    let dir =
        std::env::temp_dir().join(format!("echelon-reproduce-default-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_echelon"))
        .args(["run", "--quiet", "--record-every", "10", "--out"])
        .arg(&dir)
        .output()
        .expect("the echelon binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let paper = out_dir().join("runs/paper");
    for f in ["scenario.toml", "summary.json", "timeseries.csv"] {
        let (ours, theirs) = (
            fs::read_to_string(dir.join(f)).unwrap(),
            fs::read_to_string(paper.join(f)).unwrap(),
        );
        if let Some((k, (a, b))) = ours
            .lines()
            .zip(theirs.lines())
            .enumerate()
            .find(|(_, (a, b))| a != b)
        {
            panic!(
                "{f} of `echelon run` differs from reproduce's `paper` at line {}: {a} | {b}",
                k + 1
            );
        }
        assert_eq!(ours.len(), theirs.len(), "{f}: lengths differ");
    }
    let _ = fs::remove_dir_all(&dir);
}

/// One verdict vocabulary (issue #12): the README's table of the `paper` configuration's
/// verdicts (between its two `<!-- … verdicts … -->` markers; first cell the claim's key in
/// backticks, third its verdict) lists every claim once, with the verdict the report gives.
#[test]
fn the_readme_quotes_the_reports_verdicts() {
    let readme = fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md"))
        .expect("README.md is readable");
    let rows: Vec<(String, String)> = readme
        .lines()
        .skip_while(|l| !l.starts_with("<!-- verdicts of the paper configuration"))
        .take_while(|l| !l.starts_with("<!-- end of verdicts"))
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            (cells[1].trim_matches('`').to_string(), cells[3].to_string())
        })
        .collect();
    let claims: serde_json::Value = serde_json::from_str(&read("claims.json")).unwrap();
    let paper = claims
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["configuration"] == "paper")
        .expect("claims.json has the paper configuration");
    let report: Vec<(String, String)> = paper["claims"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["key"].as_str().unwrap().to_string(),
                // claims.json spells the label `not_reproduced`; the report and README with a space.
                c["verdict"].as_str().unwrap().replace('_', " "),
            )
        })
        .collect();
    assert_eq!(
        rows, report,
        "README.md's verdict table (claim, verdict) is not the report's, in order; \
         re-measure it with `echelon reproduce`"
    );
}

/// `reproduce` lists every file it writes in its manifest (the output policy,
/// docs/outputs.md), and nothing else is in its directory.
#[test]
fn every_file_reproduce_writes_is_in_its_manifest() {
    fn walk(root: &Path, dir: &Path, out: &mut std::collections::BTreeSet<String>) {
        for e in fs::read_dir(dir).unwrap() {
            let path = e.unwrap().path();
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                let rel = path.strip_prefix(root).unwrap().to_string_lossy();
                out.insert(rel.replace('\\', "/"));
            }
        }
    }
    let mut present = std::collections::BTreeSet::new();
    walk(out_dir(), out_dir(), &mut present);
    let manifest: serde_json::Value = serde_json::from_str(&read("manifest.json")).unwrap();
    assert_eq!(manifest["command"], "reproduce");
    let mut listed: std::collections::BTreeSet<String> = manifest["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect();
    listed.insert("manifest.json".into());
    assert_eq!(present, listed);
    for f in ["report.html", "table2.csv", "runs/paper/summary.json"] {
        assert!(listed.contains(f), "{f}");
    }
}

#[test]
fn reproduce_refuses_an_unknown_plant() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("reproduce-bad-plant");
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_echelon"))
        .args([
            "reproduce",
            "--primary-only",
            "--plant",
            "helicopter",
            "--out",
        ])
        .arg(&dir)
        .output()
        .expect("the echelon binary runs");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("invalid value 'helicopter' for '--plant <NAME>'")
            && err.contains("point_mass")
            && err.contains("fixed_wing"),
        "{err}"
    );
    assert!(!dir.exists());
}

/// The browser lookup: `ECHELON_CHROMIUM` wins (as a path or a name on `PATH`), then
/// chromium, chromium-browser, google-chrome on `PATH` in that order (executables only); a
/// missing browser is an error naming what was looked for; and `CI` counts as set unless
/// empty, "0" or "false", so a CI run cannot skip the browser test.
#[test]
fn the_browser_is_found_by_env_var_or_on_path_and_ci_is_recognised() {
    use std::ffi::OsStr;
    use std::os::unix::fs::PermissionsExt;
    let root = Path::new(env!("CARGO_TARGET_TMPDIR")).join("browser-lookup");
    let _ = std::fs::remove_dir_all(&root);
    let (a, b) = (root.join("a"), root.join("b"));
    for d in [&a, &b] {
        std::fs::create_dir_all(d).unwrap();
    }
    let make = |p: &Path, mode: u32| {
        std::fs::write(p, "#!/bin/sh\n").unwrap();
        std::fs::set_permissions(p, std::fs::Permissions::from_mode(mode)).unwrap();
    };
    make(&a.join("chromium"), 0o644); // not executable: ignored
    make(&a.join("google-chrome"), 0o755);
    make(&b.join("chromium-browser"), 0o755);
    make(&b.join("my-browser"), 0o755);
    let path = std::env::join_paths([&a, &b]).unwrap();
    let path = Some(path.as_os_str());
    // chromium-browser comes before google-chrome, wherever each is on PATH.
    assert_eq!(find_browser(None, path), Ok(b.join("chromium-browser")));
    std::fs::remove_file(b.join("chromium-browser")).unwrap();
    assert_eq!(find_browser(None, path), Ok(a.join("google-chrome")));
    assert_eq!(
        find_browser(Some(OsStr::new("")), path),
        Ok(a.join("google-chrome"))
    );
    assert_eq!(
        find_browser(Some(OsStr::new("my-browser")), path),
        Ok(b.join("my-browser"))
    );
    let explicit = b.join("my-browser");
    assert_eq!(find_browser(Some(explicit.as_os_str()), None), Ok(explicit));
    let missing = find_browser(None, Some(OsStr::new(""))).unwrap_err();
    assert!(
        missing.contains("chromium, chromium-browser, google-chrome"),
        "{missing}"
    );
    assert!(find_browser(Some(OsStr::new("/nonexistent/chromium")), path).is_err());
    assert!(find_browser(Some(OsStr::new("chromium")), path).is_err());
    for (v, ci) in [
        (None, false),
        (Some(""), false),
        (Some("0"), false),
        (Some("false"), false),
        (Some("FALSE"), false),
        (Some("1"), true),
        (Some("true"), true),
        (Some("yes"), true),
    ] {
        assert_eq!(is_ci(v), ci, "CI={v:?}");
    }
    let _ = std::fs::remove_dir_all(&root);
}

/// report.html loads in headless Chromium with every image decoded (the page's own check),
/// no script or resource error, and a screenshot that is not blank (`common::browser`).
#[test]
fn the_html_report_opens_in_a_real_browser_without_errors() {
    let scratch = Path::new(env!("CARGO_TARGET_TMPDIR")).join("reproduce-browser");
    let _ = std::fs::create_dir_all(&scratch);
    browser::check_page(
        &out_dir().join("report.html"),
        FIGURES.len(),
        "the_html_report_opens_in_a_real_browser_without_errors",
        &scratch,
    );
}
