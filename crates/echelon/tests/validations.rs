//! Every command validates each scenario it runs exactly once (issue #11): the pipeline
//! validates the loaded scenario, derived scenarios (a comparison's controllers, fidelity's
//! plants, reproduce's configurations) are validated once each, and nothing downstream (the
//! engine, the recorder, the report) validates again. Counted in-process over every thread, so
//! this file holds one test, which runs the commands one after the other.

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use clap::Parser;
use echelon::cli::{dispatch, Cli};
use echelon_scenario::scenario::validations_so_far;

mod common;
use common::scratch;

/// Runs `args` in-process; returns (exit status, scenarios validated meanwhile).
fn validations_of(args: &[&str]) -> (u8, u64) {
    let cli = Cli::try_parse_from(std::iter::once("echelon").chain(args.iter().copied()))
        .unwrap_or_else(|e| panic!("{args:?}: {e}"));
    let before = validations_so_far();
    let status = dispatch(&cli.command);
    (status, validations_so_far() - before)
}

#[test]
fn every_command_validates_each_scenario_once() {
    let dir = scratch("validations", "commands");
    let out = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let (run, compare, fidelity, reproduce) = (
        out("run"),
        out("compare"),
        out("fidelity"),
        out("reproduce"),
    );
    let cases: [(&[&str], u64, &str); 4] = [
        (
            &[
                "run",
                "--quiet",
                "--preset",
                "robust",
                "--set",
                "controller.heading.k1=5",
                "--agents",
                "4",
                "--horizon",
                "0.5",
                "--out",
                &run,
            ],
            1,
            "run: the loaded scenario",
        ),
        (
            &[
                "compare",
                "--quiet",
                "--controllers",
                "proposed,fixed_time_smc,proposed_no_nn",
                "--horizon",
                "0.5",
                "--out",
                &compare,
            ],
            1 + 3,
            "compare: the base and three controllers",
        ),
        (
            &[
                "fidelity",
                "--quiet",
                "--preset",
                "recover",
                "--horizon",
                "0.5",
                "--out",
                &fidelity,
            ],
            1 + 2,
            "fidelity: the base and two plants",
        ),
        (
            &[
                "reproduce",
                "--quiet",
                "--primary-only",
                "--out",
                &reproduce,
            ],
            1,
            "reproduce: its configuration (run on a worker thread, which validates nothing)",
        ),
    ];
    for (args, expected, what) in cases {
        let (status, n) = validations_of(args);
        assert_eq!(status, 0, "{what}");
        assert_eq!(
            n, expected,
            "{what}: validated {n} times, expected {expected}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
