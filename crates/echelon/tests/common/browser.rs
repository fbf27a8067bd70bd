//! The headless browser of the HTML reports' tests: found through `ECHELON_CHROMIUM` or
//! `PATH`, required under CI, and a page check that loads a report and reads its own check
//! script's verdict, the browser log and a screenshot.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Browser executables looked up on `PATH`, in this order.
pub const BROWSERS: [&str; 3] = ["chromium", "chromium-browser", "google-chrome"];

/// Whether `CI` (as returned by `var`) marks a CI run: set, non-empty and not "false" or "0".
pub fn is_ci(var: Option<&str>) -> bool {
    var.is_some_and(|v| !v.is_empty() && v != "0" && !v.eq_ignore_ascii_case("false"))
}

/// Whether `p` is a file with an execute bit.
pub fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

/// The browser to use, given the values of `ECHELON_CHROMIUM` and `PATH`: the former if set
/// (a path, or a name looked up on `PATH`), else the first of [`BROWSERS`] on `PATH`.
/// `Err` says what was looked for.
pub fn find_browser(
    explicit: Option<&std::ffi::OsStr>,
    path: Option<&std::ffi::OsStr>,
) -> Result<PathBuf, String> {
    let on_path = |name: &std::ffi::OsStr| {
        path.into_iter()
            .flat_map(std::env::split_paths)
            .map(|d| d.join(name))
            .find(|p| is_executable(p))
    };
    match explicit.filter(|e| !e.is_empty()) {
        Some(e) if Path::new(e).components().count() > 1 => {
            let p = PathBuf::from(e);
            if is_executable(&p) {
                Ok(p)
            } else {
                Err(format!(
                    "ECHELON_CHROMIUM={} is not an executable file",
                    p.display()
                ))
            }
        }
        Some(e) => on_path(e)
            .ok_or_else(|| format!("ECHELON_CHROMIUM={} is not on PATH", e.to_string_lossy())),
        None => BROWSERS
            .iter()
            .find_map(|b| on_path(b.as_ref()))
            .ok_or_else(|| {
                format!(
                    "none of {} is on PATH and ECHELON_CHROMIUM is not set",
                    BROWSERS.join(", ")
                )
            }),
    }
}

/// The browser of this environment (`ECHELON_CHROMIUM`, else `PATH`).
pub fn chromium() -> Result<PathBuf, String> {
    find_browser(
        std::env::var_os("ECHELON_CHROMIUM").as_deref(),
        std::env::var_os("PATH").as_deref(),
    )
}

/// A headless browser with a fresh profile and its log on stderr.
pub fn headless(profile: &Path) -> Command {
    let mut c = Command::new(chromium().expect("a browser"));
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

/// A PNG decoded to RGB: width, height and pixels.
pub fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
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
pub fn grey_std(rgb: &[u8]) -> f64 {
    let (mut n, mut s, mut s2) = (0.0, 0.0, 0.0);
    for p in rgb.chunks_exact(3).step_by(7) {
        n += 1.0;
        let g = (f64::from(p[0]) + f64::from(p[1]) + f64::from(p[2])) / 3.0;
        s += g;
        s2 += g * g;
    }
    (s2 / n - (s / n).powi(2)).max(0.0).sqrt()
}

/// Loads `html` in headless Chromium and checks that its own check script decoded `images`
/// images, that the browser logged no script or resource error, and that a screenshot of
/// the top of the page is not blank. Without a browser: fails under CI or when
/// `ECHELON_CHROMIUM` names a browser that is not there, else says SKIPPED on stderr and
/// returns false. `test` names the calling test in messages; `scratch` is its directory.
pub fn check_page(html: &Path, images: usize, test: &str, scratch: &Path) -> bool {
    if let Err(why) = chromium() {
        let ci = std::env::var("CI").ok();
        assert!(
            !is_ci(ci.as_deref()),
            "no browser for {test}: {why}; CI={} is set, so this test may not be skipped: \
             install chromium (.ci/run does: apt-get install chromium) or set \
             ECHELON_CHROMIUM to the browser",
            ci.as_deref().unwrap_or_default()
        );
        assert!(
            std::env::var_os("ECHELON_CHROMIUM").is_none_or(|v| v.is_empty()),
            "no browser for {test}: {why}"
        );
        // Straight to the process's stderr, past the test harness's capture: a skip is seen.
        use std::io::Write as _;
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED {test}: {why} (install chromium or set ECHELON_CHROMIUM; under CI this fails)"
        );
        return false;
    }
    let url = format!("file://{}", html.canonicalize().unwrap().display());
    let profile = scratch.join("chromium-profile");
    let _ = std::fs::remove_dir_all(&profile);
    let shot = scratch.join("report-screenshot.png");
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
    let (w, h, rgb) = decode_png(&std::fs::read(&shot).expect("screenshot written"));
    assert_eq!((w, h), (1280, 1600));
    assert!(grey_std(&rgb) > 15.0, "the screenshot looks blank");
    true
}
