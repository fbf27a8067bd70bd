//! `echelon reproduce` end to end (primary configuration, the full 100 s run): every figure is
//! written and not blank, Table 2 and the report carry exactly the numbers of summary.json,
//! and the HTML report is self-contained and opens in a real browser without errors.

use echelon_sim::metrics::Summary;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use echelon_report::figures::PAPER_FIGURES as FIGURES;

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

fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .expect("PNG header");
    let mut buf = vec![0; reader.output_buffer_size().expect("sized")];
    let info = reader.next_frame(&mut buf).expect("PNG frame");
    buf.truncate(info.buffer_size());
    let channels = info.color_type.samples();
    if channels == 3 {
        return (info.width, info.height, buf);
    }
    // Normalise to RGB.
    let rgb = buf
        .chunks(channels)
        .flat_map(|p| {
            if channels >= 3 {
                [p[0], p[1], p[2]]
            } else {
                [p[0], p[0], p[0]]
            }
        })
        .collect();
    (info.width, info.height, rgb)
}

/// Standard deviation of the grey level of an RGB image (every 7th pixel: this runs in debug).
fn grey_std(rgb: &[u8]) -> f64 {
    let (mut n, mut s, mut s2) = (0.0, 0.0, 0.0);
    for p in rgb.chunks_exact(3).step_by(7) {
        n += 1.0;
        let g = (f64::from(p[0]) + f64::from(p[1]) + f64::from(p[2])) / 3.0;
        s += g;
        s2 += g * g;
    }
    (s2 / n - (s / n).powi(2)).max(0.0).sqrt()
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
    // The bound claim is honestly reported as not holding in paper mode, with the reason
    // (§19 E2) and the √2·b trap of the printed law named.
    let md = read("report.md");
    let bounds_line = md
        .lines()
        .find(|l| l.starts_with("| errors stay within"))
        .unwrap();
    if !s.bounds_held {
        assert!(!bounds_line.ends_with("| reproduced |"), "{bounds_line}");
        assert!(md.contains("(E2)") && md.contains("√2·b"));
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
    // Completed (0) or, should the aircraft ever diverge, 3 with the report still written.
    let expected = if summary.divergence.is_some() { 3 } else { 0 };
    assert_eq!(
        out.status.code(),
        Some(expected),
        "{}",
        String::from_utf8_lossy(&out.stderr)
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
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown plant `helicopter`"));
    assert!(!dir.exists());
}

/// The Chromium executable, if installed.
fn chromium() -> Option<PathBuf> {
    ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .into_iter()
        .map(PathBuf::from)
        .find(|p| p.is_file())
}

fn headless(profile: &Path) -> Command {
    let mut c = Command::new(chromium().unwrap());
    c.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--enable-logging=stderr",
        "--v=0",
    ])
    .arg(format!("--user-data-dir={}", profile.display()));
    c
}

#[test]
fn the_html_report_opens_in_a_real_browser_without_errors() {
    if chromium().is_none() {
        println!(
            "SKIPPED the_html_report_opens_in_a_real_browser_without_errors: chromium is not \
             installed (apt-get install chromium; .ci/run installs it)"
        );
        return;
    }
    let dir = out_dir();
    let url = format!(
        "file://{}",
        dir.join("report.html").canonicalize().unwrap().display()
    );
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let profile = tmp.join("chromium-profile");
    let _ = std::fs::remove_dir_all(&profile);
    let shot = tmp.join("report-screenshot.png");
    let _ = std::fs::remove_file(&shot);
    // One load: the screenshot is taken after the load event, when the page's own check script
    // has logged how many images decoded; script errors are logged as "Uncaught …".
    let out = headless(&profile)
        .arg("--window-size=1280,1600")
        .arg(format!("--screenshot={}", shot.display()))
        .arg(&url)
        .output()
        .expect("chromium runs");
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "chromium failed:\n{log}");
    let images = FIGURES.len();
    assert!(
        log.contains(&format!("report check: {images} images, 0 broken")),
        "the page's check did not report {images} decoded images:\n{log}"
    );
    for bad in [
        "Uncaught",
        "ERROR:CONSOLE",
        "Failed to load resource",
        "net::ERR",
    ] {
        assert!(!log.contains(bad), "browser log has `{bad}`:\n{log}");
    }
    // The screenshot of the top of the page is not blank.
    let (w, h, rgb) = decode_png(&std::fs::read(&shot).expect("screenshot written"));
    assert_eq!((w, h), (1280, 1600));
    assert!(grey_std(&rgb) > 15.0, "the screenshot looks blank");
}
