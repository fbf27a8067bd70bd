//! `echelon calibrate`: runs the trigger calibration of `echelon_study::calibration` on the
//! paper-faithful default and prints (and optionally writes) what it found.

use crate::common::console::{out, outln};
use crate::common::exit::{CliError, CliResult, EXIT_IO, EXIT_OK};
use crate::common::output_dir::ForceArg;
use crate::common::progress::{Display, Phase};
use clap::Args;
use echelon_study::calibration::{
    base_scenario, markdown, matches_preset, search_with_progress, stages,
};
use std::path::PathBuf;

/// Arguments of `echelon calibrate`.
#[derive(Args, Debug)]
pub struct CalibrateArgs {
    /// Write calibration.json (every evaluated point) and calibration.md into this directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Writing into a directory that holds other files.
    #[command(flatten)]
    pub force: ForceArg,
    /// Exit with status 1 unless the search finds the values of the `calibrated_triggers`
    /// preset (the preset is stale when the numerics of the controller have changed).
    #[arg(long)]
    pub check: bool,
}

/// The `calibrate` subcommand.
pub fn run(args: &CalibrateArgs) -> CliResult {
    let base = base_scenario();
    base.validate()
        .map_err(|e| CliError::Input(e.to_string()))?;
    // Refuse an unusable --out before the search, not after it.
    let out = match &args.out {
        Some(dir) => Some(args.force.open(dir, "calibrate", false)?),
        None => None,
    };
    let started = std::time::Instant::now();
    let c = {
        let rounds = 2;
        let mut phase = Phase::begin(
            &Display::for_stderr(false),
            "calibrating",
            Some(stages(rounds) as u64),
        );
        search_with_progress(&base, rounds, &mut |done, _, stage| {
            phase.update(done as u64, || format!("next: {stage}"));
        })
    };
    let md = markdown(&c);
    out!("{md}");
    outln!(
        "\n({} runs in {:.1} s)",
        c.evaluations.len(),
        started.elapsed().as_secs_f64()
    );
    outln!(
        "\nFor crates/echelon-scenario/src/presets.rs, and scenarios/paper.toml ([trigger.yaw], \
         [trigger.thrust] gamma and phi; [controller.yaw_rate] and [controller.speed] \
         robust_gain and robust_xi):"
    );
    for (name, ch) in [("CALIBRATED_YAW", c.yaw), ("CALIBRATED_THRUST", c.thrust)] {
        outln!(
            "    {name}: gamma: {:?}, phi: {:?}, robust_gain: {:?}, robust_xi: {:?}",
            ch.gamma,
            ch.phi,
            ch.robust_gain,
            ch.robust_xi
        );
    }
    let matches = matches_preset(&c);
    outln!(
        "preset `calibrated_triggers` {} the search result",
        if matches { "matches" } else { "DIFFERS FROM" }
    );
    if let Some(out) = &out {
        let json = serde_json::to_string_pretty(&c)
            .map_err(|e| CliError::Io(format!("cannot serialise the calibration: {e}")))?
            + "\n";
        out.write("calibration.json", json.as_bytes())?;
        out.write("calibration.md", md.as_bytes())?;
    }
    Ok(if args.check && !matches {
        EXIT_IO
    } else {
        EXIT_OK
    })
}
