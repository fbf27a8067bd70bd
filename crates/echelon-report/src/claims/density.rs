//! §16.3: events are dense at first and thin out after about 8 s (velocity loop) and 14 s
//! (heading loop) (Figs. 13–14).

use super::text::{num, percent, share, NO_FOLLOWERS};
use super::{
    Claim, ClaimInputs, FollowerSeriesMetrics, Verdict, DENSITY_FACTOR, DENSITY_STEP,
    DENSITY_WINDOW, EARLY_SPAN,
};
use echelon_scenario::paper;

/// A drop time passes within this relative tolerance of the claimed one (±50 %).
const DROP_TOLERANCE: f64 = 0.5;

/// The fallback to partly needs the first 5 s to be more than this many times as dense as the
/// second half, in both loops of every follower.
const DENSER: f64 = 2.0;

/// One loop: name, claimed drop time, the follower's drop time and early/late ratio.
struct Loop {
    name: &'static str,
    claimed: f64,
    drop: fn(&FollowerSeriesMetrics) -> f64,
    early_late: fn(&FollowerSeriesMetrics) -> f64,
}

const LOOPS: [Loop; 2] = [
    Loop {
        name: "velocity",
        claimed: paper::DENSITY_DROP_VELOCITY,
        drop: |m| m.velocity_density_drop,
        early_late: |m| m.velocity_early_late,
    },
    Loop {
        name: "heading",
        claimed: paper::DENSITY_DROP_HEADING,
        drop: |m| m.heading_density_drop,
        early_late: |m| m.heading_early_late,
    },
];

impl Loop {
    fn lo(&self) -> f64 {
        (1.0 - DROP_TOLERANCE) * self.claimed
    }

    fn hi(&self) -> f64 {
        (1.0 + DROP_TOLERANCE) * self.claimed
    }

    fn passes(&self, m: &FollowerSeriesMetrics) -> bool {
        let t = (self.drop)(m);
        t >= self.lo() && t <= self.hi()
    }
}

fn rule() -> String {
    format!(
        "Per loop the drop time is the start of the first {} s window (sliding by {} s from \
         t = 0) whose event rate is at most {}× the mean rate of the second half of the run (the \
         end of the dense start; later bursts do not count), or the end of the run if none is. \
         Reproduced when the drop times of both loops of every follower are within ±{} of the \
         claimed ones ({} s velocity, {} s heading); partly when they are for some followers, \
         or, when they are for none, if in both loops of every follower the event rate over the \
         first {} s is more than {}× that of the second half; not reproduced otherwise.",
        num(DENSITY_WINDOW),
        num(DENSITY_STEP),
        num(DENSITY_FACTOR),
        percent(DROP_TOLERANCE),
        num(LOOPS[0].claimed),
        num(LOOPS[1].claimed),
        num(EARLY_SPAN),
        num(DENSER)
    )
}

/// The claim.
pub(super) fn evaluate(inputs: &ClaimInputs<'_>) -> Claim {
    let m = inputs.metrics_by_id();
    let pass: Vec<bool> = m
        .iter()
        .map(|m| LOOPS.iter().all(|l| l.passes(m)))
        .collect();
    let dense = |r: f64| r > DENSER;
    let denser = |m: &FollowerSeriesMetrics| LOOPS.iter().all(|l| dense((l.early_late)(m)));
    let mut verdict = share(&pass);
    let fallback = verdict == Verdict::NotReproduced && m.iter().all(|m| denser(m));
    if fallback {
        verdict = Verdict::Partly;
    }
    let windows = LOOPS
        .iter()
        .map(|l| format!("{} {}–{} s", l.name, num(l.lo()), num(l.hi())))
        .collect::<Vec<_>>()
        .join(", ");
    let outside: Vec<String> = m
        .iter()
        .flat_map(|m| {
            LOOPS
                .iter()
                .filter(|l| !l.passes(m))
                .map(move |l| format!("UAV{} {} at {} s", m.id, l.name, num((l.drop)(m))))
        })
        .collect();
    let why = if m.is_empty() {
        NO_FOLLOWERS.to_string()
    } else if outside.is_empty() {
        format!(
            "every drop time within ±{} of the claimed one ({windows})",
            percent(DROP_TOLERANCE)
        )
    } else {
        let mut w = format!(
            "drop times outside ±{} of the claimed ones ({windows}): {}",
            percent(DROP_TOLERANCE),
            outside.join(", ")
        );
        let ratios = m
            .iter()
            .flat_map(|m| LOOPS.iter().map(move |l| (m.id, l.name, (l.early_late)(m))));
        if fallback {
            let (id, name, r) =
                ratios.fold(
                    (0, "", f64::INFINITY),
                    |acc, x| if x.2 < acc.2 { x } else { acc },
                );
            w.push_str(&format!(
                "; partly because every loop of every follower is more than {}× as dense in the \
                 first {} s as in the second half (least: UAV{id} {name}, {r:.1}×)",
                num(DENSER),
                num(EARLY_SPAN)
            ));
        } else if verdict == Verdict::NotReproduced {
            let sparse: Vec<String> = ratios
                .filter(|(_, _, r)| !dense(*r))
                .map(|(id, name, r)| format!("UAV{id} {name} {r:.1}×"))
                .collect();
            w.push_str(&format!(
                "; not more than {}× as dense in the first {} s as in the second half: {}",
                num(DENSER),
                num(EARLY_SPAN),
                sparse.join(", ")
            ));
        }
        w
    };
    Claim {
        key: "event_density",
        section: "§16.3",
        statement: format!(
            "Events are dense at first and thin out after about {} s (velocity loop) and {} s \
             (heading loop) (Figs. 13–14).",
            num(LOOPS[0].claimed),
            num(LOOPS[1].claimed)
        ),
        measured: m
            .iter()
            .map(|m| {
                format!(
                    "UAV{}: velocity drops at {:.0} s (first {} s {:.1}× the late rate), heading \
                     at {:.0} s ({:.1}×)",
                    m.id,
                    m.velocity_density_drop,
                    num(EARLY_SPAN),
                    m.velocity_early_late,
                    m.heading_density_drop,
                    m.heading_early_late
                )
            })
            .collect::<Vec<_>>()
            .join("; "),
        verdict,
        why,
        rule: rule(),
    }
}
