//! Helpers shared by the evaluators: the verdict of a set of per-follower results, lists of
//! followers, and the formatting of times, deviations and the paper's rows.

use super::Verdict;
use echelon_scenario::paper;
use echelon_scenario::paper::Table2Row;

/// Claimed times may be late by this factor (+25 %).
pub(super) const LATE: f64 = 1.25;

/// What the why of a per-follower claim says when the run has no follower.
pub(super) const NO_FOLLOWERS: &str = "the run has no followers";

/// Verdict of a set of per-follower pass/fail results: reproduced when all pass, partly when
/// some do, not reproduced when none does, not assessed when there are none.
pub(super) fn share(pass: &[bool]) -> Verdict {
    let n = pass.iter().filter(|&&p| p).count();
    if pass.is_empty() {
        Verdict::NotAssessed
    } else if n == pass.len() {
        Verdict::Reproduced
    } else if n == 0 {
        Verdict::NotReproduced
    } else {
        Verdict::Partly
    }
}

/// "UAV1, UAV3".
pub(super) fn uav_list(ids: &[usize]) -> String {
    ids.iter()
        .map(|i| format!("UAV{i}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A settle time, "12.3 s", or "never".
pub(super) fn settle_time(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.1} s"))
        .unwrap_or_else(|| "never".into())
}

/// A number the paper states, as short as it round-trips (28, 22.5, 0.124).
pub(super) fn num(x: f64) -> String {
    format!("{x}")
}

/// A tolerance as a share, "20 %".
pub(super) fn percent(tol: f64) -> String {
    format!("{} %", num((tol * 100.0 * 1e6).round() / 1e6))
}

/// The allowance on claimed times, "+25 %".
pub(super) fn late_margin() -> String {
    format!("+{}", percent(LATE - 1.0))
}

/// Whether `ours` is within the relative tolerance `tol` of `theirs`.
pub(super) fn within(ours: f64, theirs: f64, tol: f64) -> bool {
    (ours / theirs - 1.0).abs() <= tol
}

/// Relative deviation of `ours` from `theirs`, "+77 %" or "-30 %".
pub(super) fn deviation(ours: f64, theirs: f64) -> String {
    format!("{:+.0} %", 100.0 * (ours / theirs - 1.0))
}

/// Relative deviation with one decimal, "-2.8 %" (for fleet averages, which are close).
pub(super) fn deviation1(ours: f64, theirs: f64) -> String {
    format!("{:+.1} %", 100.0 * (ours / theirs - 1.0))
}

/// A positive margin with three significant digits (scientific below 0.001).
pub(super) fn sig3(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{x}");
    }
    if x.abs() < 1e-3 {
        return format!("{x:.2e}");
    }
    let decimals = (2 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.decimals$}")
}

/// The paper's Table 2 row of follower `id` (UAV1–3), if it has one.
pub(super) fn table2_row(id: usize) -> Option<&'static Table2Row> {
    id.checked_sub(1).and_then(|k| paper::TABLE2.get(k))
}

/// The paper's trigger ratio of follower `id` (§16.2), if it has one.
pub(super) fn paper_ratio(id: usize) -> Option<f64> {
    id.checked_sub(1)
        .and_then(|k| paper::TRIGGER_RATIO.get(k))
        .copied()
}

/// "UAV1–3": the followers a table of the paper with `n` rows covers.
pub(super) fn paper_uavs(n: usize) -> String {
    match n {
        0 => "no UAV".into(),
        1 => "UAV1".into(),
        n => format!("UAV1–{n}"),
    }
}

/// "a, b and c".
pub(super) fn and_list(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn share_of_passes() {
        assert_eq!(share(&[true, true]), Verdict::Reproduced);
        assert_eq!(share(&[true, false]), Verdict::Partly);
        assert_eq!(share(&[false, false]), Verdict::NotReproduced);
        assert_eq!(share(&[]), Verdict::NotAssessed);
    }

    #[test]
    fn numbers_are_formatted_without_rounding_away_what_matters() {
        assert_eq!(num(28.0), "28");
        assert_eq!(num(22.5), "22.5");
        assert_eq!(percent(0.2), "20 %");
        assert_eq!(percent(0.05), "5 %");
        assert_eq!(late_margin(), "+25 %");
        assert_eq!(deviation(0.057, 0.118), "-52 %");
        assert_eq!(deviation(0.145, 0.082), "+77 %");
        assert_eq!(deviation1(0.1183, 0.1217), "-2.8 %");
        assert_eq!(sig3(16.54), "16.5");
        assert_eq!(sig3(2.9011), "2.90");
        assert_eq!(sig3(0.005153), "0.00515");
        assert_eq!(sig3(1e-9), "1.00e-9");
        assert_eq!(paper_uavs(3), "UAV1–3");
        assert_eq!(
            and_list(&["a".into(), "b".into(), "c".into()]),
            "a, b and c"
        );
    }

    #[test]
    fn paper_rows_by_id() {
        assert!(table2_row(0).is_none());
        assert_eq!(table2_row(1), Some(&paper::TABLE2[0]));
        assert!(table2_row(4).is_none());
        assert_eq!(paper_ratio(3), Some(paper::TRIGGER_RATIO[2]));
        assert_eq!(paper_ratio(4), None);
    }
}
