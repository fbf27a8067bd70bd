//! The reproduction report: one document model rendered to Markdown (figures by file name)
//! and to a self-contained HTML page (figures inline as base64 data URIs, inline CSS, no
//! network access, no external scripts or fonts).

use crate::base64;
use crate::claims::{Claim, Verdict};
use echelon_scenario::paper;
use echelon_sim::metrics::Summary;
use std::fmt::Write as _;

/// A piece of the report.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    /// A heading of level 1–3.
    Heading(u8, String),
    /// A paragraph; `code` spans in backticks.
    Para(String),
    /// A bulleted list.
    List(Vec<String>),
    /// A table with a header row.
    Table(Vec<String>, Vec<Vec<String>>),
    /// A figure: the PNG's file name (relative to the report), a caption and its bytes.
    Figure {
        /// File name, e.g. `fig05_x_error.png` or `runs/robust/fig05_x_error.png`.
        file: String,
        /// Caption.
        caption: String,
        /// PNG bytes (inlined in the HTML).
        png: Vec<u8>,
    },
}

/// A figure to show in the report.
#[derive(Debug, Clone)]
pub struct FigureRef {
    /// PNG path relative to the report.
    pub file: String,
    /// Caption.
    pub caption: String,
    /// PNG bytes.
    pub png: Vec<u8>,
}

/// Everything the report says about one configuration.
#[derive(Debug, Clone)]
pub struct ConfigReport<'a> {
    /// Name (directory under `runs/`).
    pub name: String,
    /// What it is.
    pub description: String,
    /// The presets applied, in order.
    pub presets: Vec<String>,
    /// Its summary (identical to runs/NAME/summary.json).
    pub summary: &'a Summary,
    /// Whether it ran the printed (paper-mode) guidance, whose √2·b trap can hold a follower.
    pub trap_mode: bool,
    /// The followers it ends with held at |e_y| = √2·b (`claims::trapped`).
    pub trapped: Vec<usize>,
    /// Its claims.
    pub claims: Vec<Claim>,
    /// Figures to show for it.
    pub figures: Vec<FigureRef>,
}

/// The calibrated trigger values, as used by every configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationNote {
    /// Yaw channel (γ, φ, γ̄, ξ).
    pub yaw: [f64; 4],
    /// Thrust channel (γ, φ, γ̄, ξ).
    pub thrust: [f64; 4],
}

/// Input of [`build`].
#[derive(Debug, Clone)]
pub struct ReportInput<'a> {
    /// The command line that produced the report.
    pub command: String,
    /// Echelon's version.
    pub version: String,
    /// What every configuration flew: `point_mass` (the paper's model) or `fixed_wing`.
    pub plant: String,
    /// That plant for people, e.g. "the 6-DOF Aerosonde behind its autopilot".
    pub plant_description: String,
    /// Configurations; the first is the primary (paper-faithful) one.
    pub configs: Vec<ConfigReport<'a>>,
    /// The calibration used.
    pub calibration: CalibrationNote,
    /// Table 2 in Markdown, as written to table2.md.
    pub table2_md: String,
}

/// Short names of the claims for the configuration matrix, with the paper's numbers.
fn claim_label(key: &str) -> String {
    match key {
        "bounds" => "errors stay within ±b(t)".into(),
        "settle_x" => format!("x error settles ≈ {} s", paper::SETTLE_X),
        "settle_y" => format!("y error settles ≈ {} s", paper::SETTLE_Y),
        "settle_speed" => format!("speed settles ≈ {} s", paper::SETTLE_SPEED),
        "uav2_fastest" => "UAV2 fastest at first (furthest)".into(),
        "settle_heading" => format!("heading settles ≈ {} s", paper::SETTLE_HEADING),
        "actuators_stable" => format!("actuators stable within {} s", paper::ACTUATORS_STABLE),
        "event_density" => format!(
            "events thin out after {} s / {} s",
            paper::DENSITY_DROP_VELOCITY,
            paper::DENSITY_DROP_HEADING
        ),
        "table2_avg" => "Table 2 averages".into(),
        "trigger_ratio" => format!(
            "trigger ratios {} %",
            paper::TRIGGER_RATIO
                .iter()
                .map(|r| format!("{:.1}", 100.0 * r))
                .collect::<Vec<_>>()
                .join("/")
        ),
        "zeno" => "no Zeno behaviour".into(),
        "final_match" => "final speed and heading match".into(),
        "estimation" => "disturbance estimated (Figs. 9–10)".into(),
        "baseline" => "beats the [48] baseline".into(),
        _ => "claim".into(),
    }
}

/// The paper's fleet averages of Table 2 (heading, velocity) \[s\].
fn paper_fleet_means() -> [f64; 2] {
    let n = paper::TABLE2.len() as f64;
    [
        paper::TABLE2.iter().map(|r| r.heading[2]).sum::<f64>() / n,
        paper::TABLE2.iter().map(|r| r.velocity[2]).sum::<f64>() / n,
    ]
}

fn count(claims: &[Claim], v: Verdict) -> usize {
    claims.iter().filter(|c| c.verdict == v).count()
}

/// Whether the report is about the paper's own plant (the point mass).
fn on_point_mass(input: &ReportInput<'_>) -> bool {
    input.plant.is_empty() || input.plant == "point_mass"
}

/// The report's title (the HTML page's too); names the plant when it is not the paper's.
pub fn title(input: &ReportInput<'_>) -> String {
    if on_point_mass(input) {
        "Echelon — reproduction of Ma, Gong & Wang (Drones 2024)".into()
    } else {
        format!(
            "Echelon — reproduction of Ma, Gong & Wang (Drones 2024) on the plant `{}`",
            input.plant
        )
    }
}

/// Builds the report's blocks.
pub fn build(input: &ReportInput<'_>) -> Vec<Block> {
    let mut b = Vec::new();
    let Some(primary) = input.configs.first() else {
        b.push(Block::Heading(1, "Reproduction report".into()));
        b.push(Block::Para("No configuration was run.".into()));
        return b;
    };
    b.push(Block::Heading(
        1,
        if on_point_mass(input) {
            "Does it reproduce the paper? — Ma, Gong & Wang, Drones 2024".into()
        } else {
            format!(
                "Does it reproduce the paper on the plant `{}`? — Ma, Gong & Wang, Drones 2024",
                input.plant
            )
        },
    ));
    b.push(Block::Para(format!(
        "Generated by `{}` (Echelon {}). Every number below was measured in this run; the \
         paper's values are those recorded in the implementation spec (§16). Figures are our \
         simulation, numbered after the paper's.",
        input.command, input.version
    )));
    let plant = if input.plant.is_empty() {
        "point_mass"
    } else {
        input.plant.as_str()
    };
    b.push(Block::Para(if on_point_mass(input) {
        format!(
            "Plant: `{plant}` — {}; every configuration flies it.",
            input.plant_description
        )
    } else {
        format!(
            "Plant: `{plant}` — {}; every configuration flies it. The paper's claims, Table 2 \
             and its figures are for its point-mass model, so every verdict here says how far \
             the law carries over to this plant, not whether the paper's own simulation is \
             reproduced (`echelon fidelity` puts both plants side by side).",
            input.plant_description
        )
    }));
    let stopped: Vec<String> = input
        .configs
        .iter()
        .filter_map(|c| {
            c.summary.divergence.as_ref().map(|d| {
                format!(
                    "`{}` stopped at t = {} s after {} of {} steps: agent {}, signal `{}` ({}{}).",
                    c.name,
                    d.t,
                    c.summary.steps_completed,
                    c.summary.steps,
                    d.agent,
                    d.signal,
                    d.reason,
                    d.value.map(|v| format!("; value {v}")).unwrap_or_default()
                )
            })
        })
        .collect();
    if !stopped.is_empty() {
        b.push(Block::Heading(2, "Runs that diverged".into()));
        b.push(Block::Para(
            "These runs diverged numerically and were stopped; their claims, tables and \
             figures below use what was recorded up to the stop (runs/NAME/ holds the time \
             series and summary up to there)."
                .into(),
        ));
        b.push(Block::List(stopped));
    }
    let assessed = primary.claims.len() - count(&primary.claims, Verdict::NotAssessed);
    b.push(Block::Heading(2, "Verdict at a glance".into()));
    b.push(Block::Para(format!(
        "Primary configuration `{}` ({}): of {} claims checked, {} reproduced, {} partly, {} not \
         reproduced ({} not assessed here).",
        primary.name,
        primary.description,
        assessed,
        count(&primary.claims, Verdict::Reproduced),
        count(&primary.claims, Verdict::Partly),
        count(&primary.claims, Verdict::NotReproduced),
        count(&primary.claims, Verdict::NotAssessed)
    )));
    for c in input.configs.iter().skip(1) {
        let what = match c.name.as_str() {
            "robust" => "the robust out-of-bound guidance and gain map B",
            "recover" => {
                "the recover guidance (robust plus a distance-proportional pull) and gain map B"
            }
            _ => continue,
        };
        b.push(Block::Para(format!(
            "With {what} (`{}`): {} reproduced, {} partly, {} not reproduced.",
            c.name,
            count(&c.claims, Verdict::Reproduced),
            count(&c.claims, Verdict::Partly),
            count(&c.claims, Verdict::NotReproduced)
        )));
    }
    b.push(Block::Table(
        ["claim", "spec", "paper says", "we measured", "verdict"]
            .map(String::from)
            .to_vec(),
        primary
            .claims
            .iter()
            .map(|c| {
                vec![
                    claim_label(c.key),
                    c.section.to_string(),
                    c.statement.to_string(),
                    c.measured.clone(),
                    c.verdict.label().to_string(),
                ]
            })
            .collect(),
    ));
    if let Some(ab) = input.configs.iter().find(|c| c.name == "no_adaptation") {
        let tail = |c: &ConfigReport<'_>| {
            c.summary
                .agents
                .iter()
                .map(|a| {
                    format!(
                        "UAV{} {:.2} / {:.2} m",
                        a.id, a.tail.max_abs_e_x, a.tail.max_abs_e_y
                    )
                })
                .collect::<Vec<_>>()
                .join(", ")
        };
        let window = primary
            .summary
            .agents
            .first()
            .map(|a| a.tail.window)
            .unwrap_or(0.0);
        b.push(Block::Para(format!(
            "Does the compensation matter? With the RBF networks and adaptive estimates switched \
             off (`{}`), the largest |e_x| / |e_y| over the last {window:.0} s are {}, against {} \
             with them (`{}`).",
            ab.name,
            tail(ab),
            tail(primary),
            primary.name
        )));
    }
    // The √2·b trap (§7.6): which paper-mode runs end with a follower held there.
    let paper_mode: Vec<&ConfigReport<'_>> = input.configs.iter().filter(|c| c.trap_mode).collect();
    if !paper_mode.is_empty() {
        let trapped = paper_mode
            .iter()
            .filter(|c| !c.trapped.is_empty())
            .map(|c| {
                format!(
                    "`{}` ({})",
                    c.name,
                    c.trapped
                        .iter()
                        .map(|id| format!("UAV{id}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
            .collect::<Vec<_>>()
            .join(", ");
        let free = paper_mode
            .iter()
            .filter(|c| c.trapped.is_empty())
            .map(|c| format!("`{}`", c.name))
            .collect::<Vec<_>>()
            .join(", ");
        let trap_tolerance = format!("{:.0} %", 100.0 * crate::claims::TRAP_TOLERANCE);
        let or_none = |s: String| if s.is_empty() { "none".to_string() } else { s };
        b.push(Block::Para(format!(
            "The √2·b trap of the printed guidance law (§7.6, E2; the feasibility check of §20 \
             predicted it). Paper-mode runs that end with a follower held there (never settled \
             in y, |e_y| within ±{trap_tolerance} of √2·b_y at the end): {}. Paper-mode runs \
             that do not: {}.",
            or_none(trapped),
            or_none(free)
        )));
    }
    let readings: Vec<&ConfigReport<'_>> = input
        .configs
        .iter()
        .filter(|c| c.name.starts_with("table1_"))
        .collect();
    if !readings.is_empty() {
        let text = readings
            .iter()
            .map(|c| {
                format!(
                    "`{}` {} reproduced, {} partly",
                    c.name,
                    count(&c.claims, Verdict::Reproduced),
                    count(&c.claims, Verdict::Partly)
                )
            })
            .collect::<Vec<_>>()
            .join("; ");
        let held: Vec<String> = readings
            .iter()
            .filter(|c| c.summary.bounds_held)
            .map(|c| format!("`{}`", c.name))
            .collect();
        let bounds = if held.is_empty() {
            "none keeps every follower inside its bound, so none matches the paper's text in full"
                .to_string()
        } else {
            format!(
                "every follower stays inside its bound only with {}",
                held.join(", ")
            )
        };
        b.push(Block::Para(format!(
            "Table 1 readings (§15.3, A19): {text}; {bounds}."
        )));
    }
    b.push(Block::Heading(2, "Why not, where not".into()));
    b.push(Block::List(
        primary
            .claims
            .iter()
            .filter(|c| c.verdict != Verdict::Reproduced)
            .map(|c| format!("{} ({}): {}.", claim_label(c.key), c.verdict.label(), c.why))
            .collect(),
    ));

    b.push(Block::Heading(2, "Across configurations".into()));
    b.push(Block::Para(
        "✓ reproduced · ◐ partly · ✗ not reproduced · – not assessed. Every configuration but \
         `uncalibrated` uses the calibrated triggers."
            .into(),
    ));
    let mut header = vec!["claim".to_string()];
    header.extend(input.configs.iter().map(|c| format!("`{}`", c.name)));
    let rows = primary
        .claims
        .iter()
        .map(|pc| {
            let mut row = vec![claim_label(pc.key)];
            for c in &input.configs {
                let mark = c
                    .claims
                    .iter()
                    .find(|x| x.key == pc.key)
                    .map(|x| x.verdict.mark())
                    .unwrap_or("–");
                row.push(mark.to_string());
            }
            row
        })
        .collect();
    b.push(Block::Table(header, rows));
    b.push(Block::List(
        input
            .configs
            .iter()
            .map(|c| {
                format!(
                    "`{}`: {} (presets {}; bounds held: {}; status {})",
                    c.name,
                    c.description,
                    c.presets
                        .iter()
                        .map(|p| format!("`{p}`"))
                        .collect::<Vec<_>>()
                        .join(" + "),
                    if c.summary.bounds_held { "yes" } else { "no" },
                    c.summary.status
                )
            })
            .collect(),
    ));
    // Details of the non-primary configurations where they differ from the primary.
    for c in input.configs.iter().skip(1) {
        let changed: Vec<String> = c
            .claims
            .iter()
            .filter(|x| {
                primary
                    .claims
                    .iter()
                    .find(|p| p.key == x.key)
                    .is_some_and(|p| p.verdict != x.verdict)
            })
            .map(|x| {
                format!(
                    "{} → {}: {}",
                    claim_label(x.key),
                    x.verdict.label(),
                    x.measured
                )
            })
            .collect();
        if !changed.is_empty() {
            b.push(Block::Heading(
                3,
                format!("`{}`: where it differs from `{}`", c.name, primary.name),
            ));
            b.push(Block::List(changed));
        }
    }

    b.push(Block::Heading(2, "Table 2 and the trigger ratios".into()));
    b.push(Block::Para(
        "Also written as table2.md and table2.csv (full precision).".into(),
    ));
    for block in markdown_tables(&input.table2_md) {
        b.push(block);
    }

    b.push(Block::Heading(2, "Calibration of the triggers".into()));
    let (y, t) = (input.calibration.yaw, input.calibration.thrust);
    let [fleet_heading, fleet_velocity] = paper_fleet_means();
    b.push(Block::Para(format!(
        "The paper gives no trigger parameters (A12). `echelon calibrate` picks γ and φ of each \
         channel once, on the paper-faithful default scenario, to match the paper's fleet \
         averages of Table 2 ({fleet_heading:.4} s heading, {fleet_velocity:.4} s velocity); \
         γ̄ = max(γ̄₀, c·(γ + φ)) keeps the design condition γ̄ > γ + φ and ξ = ξ₀·(γ̄/γ̄₀)² keeps \
         the robust term's slope at e = 0. The values are the preset `calibrated_triggers`; \
         nothing is tuned per figure or per configuration."
    )));
    b.push(Block::Table(
        ["channel", "γ", "φ", "γ̄", "ξ", "§11.4 default (γ, φ, γ̄, ξ)"]
            .map(String::from)
            .to_vec(),
        vec![
            vec![
                "yaw moment τ (heading loop)".into(),
                y[0].to_string(),
                y[1].to_string(),
                format!("{:.4}", y[2]),
                format!("{:.4}", y[3]),
                "0.1, 0.02, 0.15, 0.1".into(),
            ],
            vec![
                "thrust T (velocity loop)".into(),
                t[0].to_string(),
                t[1].to_string(),
                format!("{:.4}", t[2]),
                format!("{:.4}", t[3]),
                "0.5, 0.1, 0.7, 0.1".into(),
            ],
        ],
    ));

    b.push(Block::Heading(2, "Figures".into()));
    for c in &input.configs {
        if c.figures.is_empty() {
            continue;
        }
        b.push(Block::Heading(3, format!("Configuration `{}`", c.name)));
        for f in &c.figures {
            b.push(Block::Figure {
                file: f.file.clone(),
                caption: f.caption.clone(),
                png: f.png.clone(),
            });
        }
    }

    b.push(Block::Heading(2, "How the verdicts are decided".into()));
    b.push(Block::List(
        primary
            .claims
            .iter()
            .map(|c| format!("{} ({}): {}", claim_label(c.key), c.section, c.rule))
            .collect(),
    ));
    b.push(Block::Para(
        "Departures from the paper and the spec, and why, are listed in docs/deviations.md \
         (section \"Reproduction and calibration\" for this report)."
            .into(),
    ));
    b
}

/// Parses the pipe tables and paragraphs of a small Markdown text back into blocks (used to
/// embed table2.md in the report without formatting its numbers twice).
pub fn markdown_tables(md: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut lines = md.lines().peekable();
    while let Some(line) = lines.next() {
        let l = line.trim();
        if l.starts_with('|') {
            let cells = |s: &str| -> Vec<String> {
                s.trim()
                    .trim_matches('|')
                    .split('|')
                    .map(|c| c.trim().to_string())
                    .collect()
            };
            let header = cells(l);
            let _separator = lines.next();
            let mut rows = Vec::new();
            while let Some(next) = lines.peek() {
                if next.trim().starts_with('|') {
                    rows.push(cells(next));
                    lines.next();
                } else {
                    break;
                }
            }
            out.push(Block::Table(header, rows));
        } else if let Some(h) = l.strip_prefix("## ") {
            out.push(Block::Heading(3, h.to_string()));
        } else if l.starts_with("# ") || l.is_empty() {
            continue;
        } else if let Some(item) = l.strip_prefix("- ") {
            match out.last_mut() {
                Some(Block::List(items)) => items.push(item.to_string()),
                _ => out.push(Block::List(vec![item.to_string()])),
            }
        } else {
            out.push(Block::Para(l.to_string()));
        }
    }
    out
}

/// Markdown of the blocks; figures refer to their PNG files.
pub fn to_markdown(blocks: &[Block]) -> String {
    let mut s = String::new();
    for b in blocks {
        match b {
            Block::Heading(level, text) => {
                let _ = writeln!(
                    s,
                    "{} {text}\n",
                    "#".repeat(usize::from(*level).clamp(1, 6))
                );
            }
            Block::Para(text) => {
                let _ = writeln!(s, "{text}\n");
            }
            Block::List(items) => {
                for i in items {
                    let _ = writeln!(s, "- {i}");
                }
                s.push('\n');
            }
            Block::Table(header, rows) => {
                let esc = |c: &String| c.replace('|', "\\|");
                let _ = writeln!(
                    s,
                    "| {} |",
                    header.iter().map(esc).collect::<Vec<_>>().join(" | ")
                );
                let _ = writeln!(s, "|{}", "---|".repeat(header.len()));
                for r in rows {
                    let _ = writeln!(
                        s,
                        "| {} |",
                        r.iter().map(esc).collect::<Vec<_>>().join(" | ")
                    );
                }
                s.push('\n');
            }
            Block::Figure { file, caption, .. } => {
                let _ = writeln!(
                    s,
                    "![{caption}]({file})\n\n*{caption}* (`{file}`, and `.svg`)\n"
                );
            }
        }
    }
    s
}

/// Escapes text for HTML.
pub fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&#39;"),
            _ => s.push(c),
        }
    }
    s
}

/// Escapes text and turns `code` spans and **bold** into HTML.
fn inline(text: &str) -> String {
    let mut out = String::new();
    let mut code = false;
    for (i, part) in text.split('`').enumerate() {
        if i > 0 {
            out.push_str(if code { "</code>" } else { "<code>" });
            code = !code;
        }
        let esc = escape(part);
        if code {
            out.push_str(&esc);
        } else {
            let mut bold = false;
            for (j, p) in esc.split("**").enumerate() {
                if j > 0 {
                    out.push_str(if bold { "</strong>" } else { "<strong>" });
                    bold = !bold;
                }
                out.push_str(p);
            }
            if bold {
                out.push_str("</strong>");
            }
        }
    }
    if code {
        out.push_str("</code>");
    }
    out
}

const CSS: &str =
    "body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,'DejaVu Sans',sans-serif;\
max-width:1180px;margin:2em auto;padding:0 1.2em;color:#1b1b1b;line-height:1.45}\
h1{font-size:1.7em;border-bottom:2px solid #333;padding-bottom:.2em}h2{margin-top:1.8em;\
border-bottom:1px solid #bbb}table{border-collapse:collapse;margin:.8em 0;font-size:.9em}\
th,td{border:1px solid #c8c8c8;padding:.3em .55em;vertical-align:top;text-align:left}\
th{background:#f0f0f0}tr:nth-child(even) td{background:#fafafa}code{background:#f2f2f2;\
padding:0 .2em;border-radius:3px}figure{margin:1.2em 0}figure img{max-width:100%;\
border:1px solid #ddd}figcaption{font-size:.9em;color:#444}\
td.v-reproduced{background:#e3f4e1!important}td.v-partly{background:#fff4d6!important}\
td.v-not-reproduced{background:#fbe0e0!important}";

/// A guard run in the page: records script errors and image decoding on the document
/// (`data-error`, `data-images`) and logs `report check: N images, M broken` to the console,
/// so a headless browser can check the page.
const CHECK_SCRIPT: &str = "<script>window.onerror=function(m){document.documentElement.setAttribute('data-error',String(m));};\
window.addEventListener('load',function(){var im=document.images,bad=0;for(var i=0;i<im.length;i++){\
if(!im[i].complete||im[i].naturalWidth===0){bad++;}}var r=im.length+' images, '+bad+' broken';\
document.body.setAttribute('data-images',r);console.log('report check: '+r);});</script>";

/// Self-contained HTML of the blocks: figures inline as PNG data URIs.
pub fn to_html(blocks: &[Block], title: &str) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n{CHECK_SCRIPT}\n<style>{CSS}</style>\n</head>\n<body>\n",
        escape(title)
    );
    for b in blocks {
        match b {
            Block::Heading(level, text) => {
                let l = level.clamp(&1, &6);
                let _ = writeln!(s, "<h{l}>{}</h{l}>", inline(text));
            }
            Block::Para(text) => {
                let _ = writeln!(s, "<p>{}</p>", inline(text));
            }
            Block::List(items) => {
                s.push_str("<ul>\n");
                for i in items {
                    let _ = writeln!(s, "<li>{}</li>", inline(i));
                }
                s.push_str("</ul>\n");
            }
            Block::Table(header, rows) => {
                s.push_str("<table>\n<thead><tr>");
                for h in header {
                    let _ = write!(s, "<th>{}</th>", inline(h));
                }
                s.push_str("</tr></thead>\n<tbody>\n");
                for r in rows {
                    s.push_str("<tr>");
                    for c in r {
                        let class = match c.as_str() {
                            "reproduced" | "✓" => " class=\"v-reproduced\"",
                            "partly" | "◐" => " class=\"v-partly\"",
                            "not reproduced" | "✗" => " class=\"v-not-reproduced\"",
                            _ => "",
                        };
                        let _ = write!(s, "<td{class}>{}</td>", inline(c));
                    }
                    s.push_str("</tr>\n");
                }
                s.push_str("</tbody>\n</table>\n");
            }
            Block::Figure { file, caption, png } => {
                let _ = writeln!(
                    s,
                    "<figure><img alt=\"{}\" src=\"{}\"><figcaption>{} <code>{}</code></figcaption></figure>",
                    escape(caption),
                    base64::data_uri("image/png", png),
                    inline(caption),
                    escape(file)
                );
            }
        }
    }
    s.push_str("</body>\n</html>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn html_escapes_and_inlines() {
        let blocks = vec![
            Block::Heading(1, "a <b> & c".into()),
            Block::Para("use `x<y` and **bold**".into()),
            Block::Table(
                vec!["v".into()],
                vec![vec!["reproduced".into()], vec!["✗".into()]],
            ),
            Block::Figure {
                file: "f.png".into(),
                caption: "cap \"q\"".into(),
                png: vec![1, 2, 3],
            },
        ];
        let html = to_html(&blocks, "t");
        assert!(html.contains("<h1>a &lt;b&gt; &amp; c</h1>"));
        assert!(html.contains("<code>x&lt;y</code>"));
        assert!(html.contains("<strong>bold</strong>"));
        assert!(html.contains("class=\"v-reproduced\""));
        assert!(html.contains("class=\"v-not-reproduced\""));
        assert!(html.contains("src=\"data:image/png;base64,AQID\""));
        assert!(!html.contains("http"));
        let md = to_markdown(&blocks);
        assert!(md.contains("![cap \"q\"](f.png)"));
        assert!(md.contains("| reproduced |"));
    }

    /// The summary of a 1 s paper run, marked as stopped at t = 0.5 s.
    fn diverged_summary() -> Summary {
        use echelon_sim::engine::Simulation;
        use echelon_sim::metrics::{DivergenceSummary, MetricsObserver};
        let mut s = echelon_scenario::scenario::Scenario::paper();
        s.time.horizon = 1.0;
        let mut sim = Simulation::new(&s.clone().validated().unwrap()).unwrap();
        let mut m = MetricsObserver::new(&s);
        let status = sim.run(&mut [&mut m]);
        let mut summary = m.summary(&s, &status, &sim.trigger_stats());
        summary.status = "diverged".into();
        summary.divergence = Some(DivergenceSummary {
            t: 0.5,
            agent: 2,
            signal: "aircraft.pn".into(),
            value: None,
            reason: "not finite".into(),
        });
        summary
    }

    #[test]
    fn the_report_names_the_plant_and_where_a_run_stopped() {
        let summary = diverged_summary();
        let input = |plant: &str| ReportInput {
            command: "echelon reproduce".into(),
            version: "0".into(),
            plant: plant.into(),
            plant_description: format!("the {plant} plant"),
            configs: vec![ConfigReport {
                name: "paper".into(),
                description: "d".into(),
                presets: vec![],
                summary: &summary,
                trap_mode: true,
                trapped: vec![],
                claims: vec![],
                figures: vec![],
            }],
            calibration: CalibrationNote {
                yaw: [0.0; 4],
                thrust: [0.0; 4],
            },
            table2_md: String::new(),
        };
        let fw = input("fixed_wing");
        let md = to_markdown(&build(&fw));
        assert!(md.starts_with("# Does it reproduce the paper on the plant `fixed_wing`?"));
        assert!(md.contains("Plant: `fixed_wing` — the fixed_wing plant"));
        assert!(md.contains("## Runs that diverged"));
        assert!(md.contains(
            "`paper` stopped at t = 0.5 s after 100 of 100 steps: agent 2, signal `aircraft.pn` (not finite)."
        ));
        assert!(title(&fw).contains("on the plant `fixed_wing`"));
        let pm = input("point_mass");
        let md = to_markdown(&build(&pm));
        assert!(md.starts_with("# Does it reproduce the paper? —"));
        assert!(md.contains("Plant: `point_mass`"));
        assert!(!title(&pm).contains("plant"));
    }

    /// The trap paragraph names the paper-mode runs that end with a follower held at √2·b, and
    /// which followers, from `ConfigReport::trapped` (not from the wording of a claim).
    #[test]
    fn the_trap_paragraph_names_the_held_followers_of_each_paper_mode_run() {
        let summary = diverged_summary();
        let config = |name: &str, trap_mode: bool, trapped: Vec<usize>| ConfigReport {
            name: name.into(),
            description: "d".into(),
            presets: vec![],
            summary: &summary,
            trap_mode,
            trapped,
            claims: vec![],
            figures: vec![],
        };
        let input = ReportInput {
            command: "echelon reproduce".into(),
            version: "0".into(),
            plant: "point_mass".into(),
            plant_description: "the point mass".into(),
            configs: vec![
                config("paper", true, vec![]),
                config("robust", false, vec![]),
                config("uncalibrated", true, vec![1, 3]),
            ],
            calibration: CalibrationNote {
                yaw: [0.0; 4],
                thrust: [0.0; 4],
            },
            table2_md: String::new(),
        };
        let md = to_markdown(&build(&input));
        assert!(
            md.contains(
                "Paper-mode runs that end with a follower held there (never settled in y, |e_y| \
             within ±5 % of √2·b_y at the end): `uncalibrated` (UAV1, UAV3). Paper-mode runs \
             that do not: `paper`."
            ),
            "{md}"
        );
    }

    #[test]
    fn markdown_tables_round_trip() {
        let md = "# T\n\nintro `x`\n\n| a | b |\n|---|---|\n| 1 | 2 |\n| 3 | 4 |\n\n## Sub\n\n- one\n- two\n";
        let blocks = markdown_tables(md);
        assert_eq!(blocks[0], Block::Para("intro `x`".into()));
        assert_eq!(
            blocks[1],
            Block::Table(
                vec!["a".into(), "b".into()],
                vec![vec!["1".into(), "2".into()], vec!["3".into(), "4".into()]]
            )
        );
        assert_eq!(blocks[2], Block::Heading(3, "Sub".into()));
        assert_eq!(blocks[3], Block::List(vec!["one".into(), "two".into()]));
    }
}
