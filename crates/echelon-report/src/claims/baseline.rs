//! §16.4 (4): the proposed controller beats the [48] baseline — not assessed here.

use super::{Claim, ClaimInputs, Verdict};

/// The claim: never assessed by `echelon reproduce`, whatever the run.
pub(super) fn evaluate(_inputs: &ClaimInputs<'_>) -> Claim {
    Claim {
        key: "baseline",
        section: "§16.4 (4)",
        statement: "The proposed controller beats the [48] fixed-time sliding-mode baseline, \
                    which oscillates when the reference bends."
            .into(),
        measured: "not run by `echelon reproduce`".into(),
        verdict: Verdict::NotAssessed,
        why: "the paper's reference list, and so the law of [48], is unavailable (§17.1); a \
              reconstructed stand-in is compared by `echelon compare`"
            .into(),
        rule: "Not assessed: `echelon reproduce` runs no baseline controller.".into(),
    }
}
