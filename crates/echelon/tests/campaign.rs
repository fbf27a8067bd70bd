//! `echelon campaign` end to end: a campaign killed (SIGKILL) at random moments and resumed
//! ends with a store whose metric rows are bit-identical to an uninterrupted campaign's, for
//! any job count; a changed campaign is refused; a diverging run is stored with its reason and
//! the campaign goes on; the example campaigns plan.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::*;
use echelon_campaign::store::{RunOutcome, Store};
use std::fs;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A small campaign: 2 controllers × 3 trigger factors × 4 replicates of a 3 s run, with
/// random starts; one factor (the smallest divergence limit) makes some runs diverge.
const CAMPAIGN: &str = r#"
name = "small"
seed = 11
replicates = 4

[base]
set = ["time.horizon=3"]

[[axes]]
key = "controller"
values = ["proposed", "time_triggered"]

[[axes]]
key = ["trigger.yaw.gamma", "trigger.thrust.gamma", "controller.yaw_rate.robust_gain", "controller.speed.robust_gain"]
multiply = true
values = [0.5, 1.0, 2.0]

[[axes]]
key = "divergence.max_position_error"
values = [1000.0, 45.0]

[[draws]]
key = "formation.followers[*].initial.x"
distribution = "uniform"
low = -1.0
high = 1.0
relative = true
"#;

fn write_campaign(dir: &Path, text: &str) -> std::path::PathBuf {
    let path = dir.join("c.toml");
    fs::write(&path, text).unwrap();
    path
}

/// A metric row: run, agent, metric and the value's bits.
type Row = (u64, usize, String, Option<u64>);

/// Every metric row of a store, values as bits, and every run's identity and outcome.
fn contents(dir: &Path) -> (Vec<Row>, Vec<String>) {
    let s = Store::open(&dir.join("campaign.sqlite")).unwrap();
    let m = s
        .metrics()
        .unwrap()
        .into_iter()
        .map(|(run, r)| (run, r.agent, r.metric, r.value.map(f64::to_bits)))
        .collect();
    let runs = s
        .runs()
        .unwrap()
        .into_iter()
        .map(|r| {
            format!(
                "{} {} {} {} {} {:?} {:?} {:?} {}",
                r.run,
                r.point,
                r.replicate,
                r.seed,
                r.scenario_hash,
                r.outcome,
                r.reason,
                r.divergence,
                r.values
            )
        })
        .collect();
    (m, runs)
}

fn campaign(file: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "campaign",
        "run",
        file.to_str().unwrap(),
        "-q",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    echelon(&args)
}

/// `echelon campaign run FILE -q --jobs 2 --out OUT` started in the background (killed when
/// dropped), its output discarded.
fn spawn_campaign(file: &Path, out: &Path) -> ChildGuard {
    ChildGuard::spawn(
        Command::new(env!("CARGO_BIN_EXE_echelon"))
            .args([
                "campaign",
                "run",
                file.to_str().unwrap(),
                "-q",
                "--jobs",
                "2",
                "--out",
            ])
            .arg(out)
            .stdout(Stdio::null())
            .stderr(Stdio::null()),
    )
}

/// The runs stored in the campaign directory `dir` (0 while it has no store), read beside a
/// running campaign.
fn stored_runs(dir: &Path) -> usize {
    let flags = rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY;
    rusqlite::Connection::open_with_flags(dir.join("campaign.sqlite"), flags)
        .and_then(|c| c.query_row("SELECT count(*) FROM runs", [], |r| r.get(0)))
        .unwrap_or(0)
}

#[test]
fn a_killed_campaign_resumes_to_the_uninterrupted_store() {
    let dir = scratch("campaign", "kill");
    let file = write_campaign(&dir, CAMPAIGN);
    let whole = dir.join("whole");
    let o = campaign(&file, &whole, &["--jobs", "1"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let reference = contents(&whole);
    assert_eq!(reference.1.len(), 48, "2 × 3 × 2 points × 4 replicates");
    // Some runs diverged (the 45 m limit) and are data with their reason.
    let s = Store::open(&whole.join("campaign.sqlite")).unwrap();
    let runs = s.runs().unwrap();
    let diverged: Vec<_> = runs
        .iter()
        .filter(|r| r.outcome == RunOutcome::Diverged)
        .collect();
    assert!(
        !diverged.is_empty() && diverged.len() < runs.len(),
        "{} diverged",
        diverged.len()
    );
    assert!(diverged
        .iter()
        .all(|r| r.reason.is_some() && r.divergence.is_some()));

    // Killed (SIGKILL) as its store reaches given counts of runs, then resumed, with two
    // jobs: the kill lands while runs are in flight, whatever the machine's speed.
    let killed = dir.join("killed");
    let mut targets = [3usize, 11, 20, 29, 40].into_iter();
    let mut kills = 0;
    loop {
        let mut child = spawn_campaign(&file, &killed);
        let Some(target) = targets.next() else {
            let status = child.child().wait().unwrap();
            assert!(status.success(), "the last resume failed: {status}");
            break;
        };
        let start = Instant::now();
        while stored_runs(&killed) < target && start.elapsed() < Duration::from_secs(60) {
            if child.child().try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        if child.child().try_wait().unwrap().is_none() {
            kills += 1;
        }
        child.kill_and_wait();
    }
    assert!(
        kills >= 3,
        "the campaign was killed mid-way only {kills} times"
    );
    let resumed = contents(&killed);
    assert_eq!(
        resumed.1, reference.1,
        "runs differ after kills and resumes"
    );
    assert!(
        resumed.0 == reference.0,
        "metric rows differ after kills and resumes"
    );
}

#[test]
fn a_changed_campaign_is_refused_unless_forced_new() {
    let dir = scratch("campaign", "changed");
    let file = write_campaign(&dir, &CAMPAIGN.replace("replicates = 4", "replicates = 1"));
    let out = dir.join("out");
    assert_eq!(campaign(&file, &out, &[]).status.code(), Some(0));
    // The same campaign again: nothing to do, the store untouched.
    let before = contents(&out);
    let o = campaign(&file, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(contents(&out), before);
    // A changed one: refused, naming the directory and --force-new.
    write_campaign(
        &dir,
        &CAMPAIGN
            .replace("replicates = 4", "replicates = 1")
            .replace("low = -1.0", "low = -2.0"),
    );
    let o = campaign(&file, &out, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--force-new") && stderr(&o).contains(out.to_str().unwrap()),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        contents(&out),
        before,
        "a refused campaign touched the store"
    );
    let o = campaign(&file, &out, &["--force-new"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_ne!(contents(&out).1, before.1);
}

#[test]
fn a_bad_campaign_names_its_field_line_and_column() {
    let dir = scratch("campaign", "bad");
    let text = CAMPAIGN.replace("\"time_triggered\"", "\"time_trigered\"");
    let line = 1 + text
        .lines()
        .position(|l| l.contains("time_trigered"))
        .unwrap();
    let file = write_campaign(&dir, &text);
    let o = campaign(&file, &dir.join("out"), &[]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("`axes[0].values[1]`") && e.contains(&format!("line {line},")),
        "{e}"
    );
    assert!(e.contains("did you mean `time_triggered`"), "{e}");
    assert!(!dir.join("out").exists(), "a refused campaign wrote");
}

/// Every example campaign plans with at least 100 runs, and runs and reports on a reduced
/// size (one replicate, 2 s runs).
#[test]
fn the_example_campaigns_plan_run_and_report() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../campaigns");
    let dir = scratch("campaign", "examples");
    let mut n = 0;
    for entry in fs::read_dir(&root).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let plan = echelon_campaign::plan::Plan::load(&path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            plan.run_count() >= 100,
            "{}: {} runs",
            path.display(),
            plan.run_count()
        );
        // Reduced: one replicate of 2 s runs (the file's own horizon setting, if any, goes).
        let text = fs::read_to_string(&path).unwrap();
        let mut small: String = text
            .lines()
            .map(|l| {
                if l.starts_with("replicates") {
                    "replicates = 1".to_string()
                } else {
                    l.replace("\"time.horizon=60\", ", "")
                        .replace("[\"time.horizon=60\"]", "[]")
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        small = small.replace("set = [", "set = [\"time.horizon=2\", ");
        if !small.contains("[base]") {
            small.push_str("\n[base]\nset = [\"time.horizon=2\"]\n");
        }
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let file = dir.join(format!("{name}.toml"));
        fs::write(&file, small.replace(", ]", "]")).unwrap();
        let out = dir.join(&name);
        let o = campaign(&file, &out, &[]);
        assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
        let o = echelon(&["campaign", "report", out.to_str().unwrap(), "-q"]);
        assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
        assert!(out.join("report/report.html").is_file(), "{name}");
        n += 1;
    }
    assert!(n >= 3, "{n} example campaigns");
}

/// Ctrl-C (SIGINT) lets the runs in flight finish and be stored and exits 130; the same
/// command then resumes to the uninterrupted campaign's rows.
#[test]
fn ctrl_c_stores_the_runs_in_flight_and_exits_130() {
    let dir = scratch("campaign", "sigint");
    let text = CAMPAIGN
        .replace("replicates = 4", "replicates = 40")
        .replace("time.horizon=3", "time.horizon=10");
    let file = write_campaign(&dir, &text);
    let whole = dir.join("whole");
    assert_eq!(
        campaign(&file, &whole, &["--jobs", "2"]).status.code(),
        Some(0)
    );
    let out = dir.join("out");
    let mut child = spawn_campaign(&file, &out);
    // Wait until some runs are stored, then interrupt.
    let start = Instant::now();
    let store = out.join("campaign.sqlite");
    while stored_runs(&out) < 5 && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(10));
    }
    let pid = child.child().id().to_string();
    let sent = Command::new("kill").args(["-INT", &pid]).status().unwrap();
    assert!(sent.success());
    let status = child.child().wait().unwrap();
    if status.code() == Some(0) {
        // It finished before the signal arrived: nothing to check about stopping.
        return;
    }
    assert_eq!(status.code(), Some(130), "{status}");
    let stored = Store::open(&store).unwrap().finished().unwrap().len();
    assert!((5..480).contains(&stored), "{stored} runs stored");
    let o = campaign(&file, &out, &["--jobs", "2"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let (a, b) = (contents(&whole), contents(&out));
    assert_eq!(a.1, b.1, "runs differ after Ctrl-C and a resume");
    assert!(a.0 == b.0, "metric rows differ after Ctrl-C and a resume");
}

/// `campaign export` writes one row per run and agent, as CSV and as Parquet, with the
/// store's own values.
#[test]
fn export_writes_the_stores_rows() {
    let dir = scratch("campaign", "export");
    let file = write_campaign(&dir, &CAMPAIGN.replace("replicates = 4", "replicates = 1"));
    let out = dir.join("out");
    assert_eq!(campaign(&file, &out, &[]).status.code(), Some(0));
    let s = Store::open(&out.join("campaign.sqlite")).unwrap();
    let runs = s.runs().unwrap();
    let metrics = s.metrics().unwrap();
    let o = echelon(&[
        "campaign",
        "export",
        out.to_str().unwrap(),
        "--format",
        "csv",
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let csv = fs::read_to_string(out.join("export/results.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // 3 followers and the fleet per run (no run here is invalid).
    assert_eq!(rows.len(), runs.len() * 4);
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (run, agent, iae) = (col("run"), col("agent"), col("tracking.iae_y"));
    for (r, m) in metrics.iter().filter(|(_, m)| m.metric == "tracking.iae_y") {
        let row = rows
            .iter()
            .find(|row| row[run] == r.to_string() && row[agent] == m.agent.to_string())
            .unwrap();
        let cell: Option<f64> = row[iae].parse().ok();
        assert_eq!(cell, m.value, "run {r} agent {}", m.agent);
    }
    let pq = dir.join("pq");
    let o = echelon(&[
        "campaign",
        "export",
        out.to_str().unwrap(),
        "-q",
        "--out",
        pq.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let bytes = fs::read(pq.join("results.parquet")).unwrap();
    assert_eq!(&bytes[..4], b"PAR1");
    assert_eq!(&bytes[bytes.len() - 4..], b"PAR1");
}

/// `campaign report` describes each point by the store's own rows (a mean and a rate
/// recomputed here from the store agree with points.csv and points.json), draws its figures,
/// and its report.html opens in a real browser with every figure decoded.
#[test]
fn the_report_carries_the_stores_statistics_and_opens_in_a_browser() {
    let dir = scratch("campaign", "report");
    let file = write_campaign(&dir, CAMPAIGN);
    let out = dir.join("out");
    assert_eq!(campaign(&file, &out, &[]).status.code(), Some(0));
    let o = echelon(&["campaign", "report", out.to_str().unwrap(), "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let report = out.join("report");
    let s = Store::open(&out.join("campaign.sqlite")).unwrap();
    let runs = s.runs().unwrap();
    let metrics = s.metrics().unwrap();
    let points: serde_json::Value = json(&report.join("points.json"));
    let points = points.as_array().unwrap();
    assert_eq!(points.len(), 12);
    for p in points {
        let point = p["point"].as_u64().unwrap();
        let of: Vec<u64> = runs
            .iter()
            .filter(|r| r.point == point)
            .map(|r| r.run)
            .collect();
        // The fleet's IAE: its mean over the point's runs, recomputed from the rows.
        let values: Vec<f64> = metrics
            .iter()
            .filter(|(run, m)| of.contains(run) && m.agent == 0 && m.metric == "tracking.iae_y")
            .filter_map(|(_, m)| m.value)
            .collect();
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let stats = p["metrics"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["metric"] == "tracking.iae_y" && m["agent"] == 0)
            .unwrap();
        assert_eq!(stats["n"].as_u64().unwrap() as usize, values.len());
        let got = stats["stats"]["mean"].as_f64().unwrap();
        assert!(
            (got - mean).abs() <= 1e-9 * mean.abs(),
            "point {point}: {got} vs {mean}"
        );
        let held = metrics
            .iter()
            .filter(|(run, m)| of.contains(run) && m.agent == 0 && m.metric == "bounds_held")
            .filter(|(_, m)| m.value == Some(1.0))
            .count() as u64;
        assert_eq!(
            p["bounds_held"]["successes"].as_u64().unwrap(),
            held,
            "point {point}"
        );
        let diverged = runs
            .iter()
            .filter(|r| r.point == point && r.outcome == RunOutcome::Diverged)
            .count() as u64;
        assert_eq!(p["diverged"].as_u64().unwrap(), diverged);
    }
    let csv = fs::read_to_string(report.join("points.csv")).unwrap();
    assert_eq!(
        csv.lines().count() - 1,
        points
            .iter()
            .map(|p| p["metrics"].as_array().unwrap().len())
            .sum::<usize>()
    );
    let figures = [
        "campaign_tradeoff",
        "campaign_effects",
        "campaign_heatmap",
        "campaign_bounds_held",
    ];
    for f in figures {
        for ext in ["png", "svg"] {
            assert!(report.join(format!("{f}.{ext}")).is_file(), "{f}.{ext}");
        }
    }
    common::browser::check_page(
        &report.join("report.html"),
        figures.len(),
        "the_report_carries_the_stores_statistics_and_opens_in_a_browser",
        &dir,
    );
}

/// `campaign replay` flies a stored run again with every output: its metrics equal the
/// store's bit for bit (checked by the command, and here against its summary.json), a diverged
/// run diverges again, a run the store holds differently is reported (exit 5), and a run
/// outside the campaign is refused.
#[test]
fn a_replay_reproduces_its_stored_run_with_its_time_series() {
    let dir = scratch("campaign", "replay");
    let file = write_campaign(&dir, &CAMPAIGN.replace("replicates = 4", "replicates = 1"));
    let out = dir.join("out");
    assert_eq!(campaign(&file, &out, &[]).status.code(), Some(0));
    let store = Store::open(&out.join("campaign.sqlite")).unwrap();
    let runs = store.runs().unwrap();
    let completed = runs
        .iter()
        .find(|r| r.outcome == RunOutcome::Completed)
        .unwrap();
    let diverged = runs
        .iter()
        .find(|r| r.outcome == RunOutcome::Diverged)
        .expect("the 45 m divergence limit makes a run diverge");
    let replay = |run: u64, extra: &[&str]| {
        let run = run.to_string();
        let mut args = vec![
            "campaign",
            "replay",
            file.to_str().unwrap(),
            &run,
            "--dir",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        echelon(&args)
    };

    let o = replay(completed.run, &["--record-every", "10"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("reproduces the stored run"), "{text}");
    let run_dir = out.join("runs").join(completed.run.to_string());
    let series = fs::read_to_string(run_dir.join("timeseries.csv")).unwrap();
    // 3 s at h = 0.01 s, every 10th step and the last, for 3 followers.
    assert_eq!(series.lines().count(), 1 + 3 * 31);
    // The replay's own summary.json against the store: UAV1's IAE of e_y.
    let summary = json(&run_dir.join("summary.json"));
    let iae = summary["agents"][0]["tracking"]["iae_y"].as_f64().unwrap();
    let stored = store
        .run_metrics(completed.run)
        .unwrap()
        .into_iter()
        .find(|m| m.agent == 1 && m.metric == "tracking.iae_y")
        .unwrap();
    assert_eq!(stored.value.map(f64::to_bits), Some(iae.to_bits()));

    let o = replay(diverged.run, &["--timeseries", "parquet"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("reproduces the stored run"));
    assert!(out
        .join("runs")
        .join(diverged.run.to_string())
        .join("timeseries.parquet")
        .is_file());

    // A store that holds the run differently.
    drop(store);
    let db = rusqlite::Connection::open(out.join("campaign.sqlite")).unwrap();
    db.execute(
        "UPDATE metrics SET value = value * 2 WHERE run = ?1 AND metric = 'tracking.iae_y'",
        [completed.run as i64],
    )
    .unwrap();
    drop(db);
    let o = replay(completed.run, &[]);
    assert_eq!(o.status.code(), Some(5), "{}", stderr(&o));
    assert!(stderr(&o).contains("tracking.iae_y"), "{}", stderr(&o));

    let o = replay(runs.len() as u64, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains(&format!("has runs 0 to {}", runs.len() - 1)));
}

/// With common draws the report compares every point with the first run by run: two points
/// with the same value of their axis (the same runs twice) give differences of exactly 0
/// in every pair, in `paired.csv` and in the report's section; without common draws there is
/// no such section.
#[test]
fn a_common_draws_report_pairs_the_points_run_by_run() {
    let dir = scratch("campaign", "paired");
    let text = r#"
name = "paired"
seed = 5
replicates = 6
common_draws = true

[base]
set = ["time.horizon=2"]

[[axes]]
key = "metrics.iae_from"
values = [0.0, 0.0]

[[draws]]
key = "formation.followers[*].initial.psi"
distribution = "uniform"
low = -0.05
high = 0.05
relative = true
"#;
    for (name, text) in [
        ("common", text.to_string()),
        ("own", text.replace("common_draws = true\n", "")),
    ] {
        let file = dir.join(format!("{name}.toml"));
        fs::write(&file, &text).unwrap();
        let out = dir.join(name);
        let o = campaign(&file, &out, &[]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let o = echelon(&["campaign", "report", out.to_str().unwrap(), "-q"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let report = fs::read_to_string(out.join("report/report.md")).unwrap();
        let paired = out.join("report/paired.csv");
        if name == "own" {
            assert!(!paired.exists() && !report.contains("Paired against"));
            continue;
        }
        assert!(report.contains("## Paired against point 0"), "{report}");
        let csv = fs::read_to_string(paired).unwrap();
        let mut rows = 0;
        for line in csv.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            assert_eq!(f[0], "1", "{line}");
            // pairs == identical: every replicate flew the same run at both points.
            assert_eq!(f[3], f[4], "{line}");
            if f[3] != "0" {
                assert_eq!(f[5].parse::<f64>().unwrap(), 0.0, "{line}");
            }
            rows += 1;
        }
        assert!(rows > 10, "{csv}");
    }
}
