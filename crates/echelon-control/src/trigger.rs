//! Relative-threshold event trigger on one actuator channel (§11), with its statistics.
//!
//! At step k the command v_d is sent to the actuator (an *event*) when k = 0 or
//! |v_d − v̄| ≥ γ·tanh|a| + φ, where a is the held value v̄ (default, A13) or the current
//! command; otherwise the actuator keeps the held value v̄ (§11.3).

use crate::config::{require_positive, ConfigError};
use crate::lanes::LANES;
use echelon_lanes::Lane;
use serde::{Deserialize, Serialize};

/// Which value enters tanh in the threshold (A13).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TanhArgument {
    /// tanh|v̄| of the held value (the paper's bound).
    #[default]
    Held,
    /// tanh|v_d| of the current command.
    Current,
}

/// When the actuator is updated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UpdatePolicy {
    /// Event-triggered by the relative threshold (§11).
    #[default]
    Event,
    /// Every step (time-triggered reference, Fig. 15).
    EveryStep,
}

/// Parameters of one channel's trigger (§11.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TriggerParams {
    /// Relative part γ of the threshold \[input units\].
    pub gamma: f64,
    /// Absolute part φ of the threshold \[input units\]; φ/Γ bounds the inter-event time below.
    pub phi: f64,
    /// Argument of tanh (A13). Default `held`.
    #[serde(default)]
    pub tanh_arg: TanhArgument,
    /// Event-triggered (default) or updated every step.
    #[serde(default)]
    pub policy: UpdatePolicy,
}

impl TriggerParams {
    /// The §11.4 yaw-moment channel: γ = 0.1, φ = 0.02.
    pub fn yaw_default() -> Self {
        Self {
            gamma: 0.1,
            phi: 0.02,
            tanh_arg: TanhArgument::Held,
            policy: UpdatePolicy::Event,
        }
    }

    /// The §11.4 thrust channel: γ = 0.5, φ = 0.1.
    pub fn thrust_default() -> Self {
        Self {
            gamma: 0.5,
            phi: 0.1,
            tanh_arg: TanhArgument::Held,
            policy: UpdatePolicy::Event,
        }
    }

    /// Checks γ > 0 and φ > 0 (§11.1); φ > 0 is what rules out Zeno behaviour (§13).
    pub fn validate(&self) -> Result<(), ConfigError> {
        require_positive("gamma", self.gamma)?;
        require_positive("phi", self.phi)
    }

    /// Threshold γ·tanh|a| + φ for the given held and current values.
    pub fn threshold(&self, held: f64, current: f64) -> f64 {
        let a = match self.tanh_arg {
            TanhArgument::Held => held,
            TanhArgument::Current => current,
        };
        self.gamma * a.abs().tanh() + self.phi
    }
}

/// Event counts and inter-event times of one channel, kept in whole steps so they are exact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TriggerStats {
    /// Number of events (the first step counts).
    pub events: u64,
    /// Number of steps seen.
    pub steps: u64,
    /// Step of the latest event.
    pub last_event_step: u64,
    /// Smallest gap between consecutive events \[steps\] (0 while fewer than two events).
    pub min_gap: u64,
    /// Largest gap between consecutive events \[steps\].
    pub max_gap: u64,
    /// Sum of gaps \[steps\], = last_event_step − first event step.
    pub gap_sum: u64,
}

impl TriggerStats {
    /// Fraction of steps with an event.
    pub fn ratio(&self) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            self.events as f64 / self.steps as f64
        }
    }

    /// Mean inter-event time in steps, or None with fewer than two events.
    pub fn mean_gap(&self) -> Option<f64> {
        (self.events >= 2).then(|| self.gap_sum as f64 / (self.events - 1) as f64)
    }

    /// Counts one step; [`TriggerStats::record_event`] then counts it as an event too.
    #[inline(always)]
    fn count_step(&mut self) {
        self.steps += 1;
    }

    /// Counts an event at `step` (after [`TriggerStats::count_step`] of that step).
    #[inline(always)]
    fn record_event(&mut self, step: u64) {
        if self.events > 0 {
            let gap = step - self.last_event_step;
            self.min_gap = if self.events == 1 {
                gap
            } else {
                self.min_gap.min(gap)
            };
            self.max_gap = self.max_gap.max(gap);
            self.gap_sum += gap;
        }
        self.events += 1;
        self.last_event_step = step;
    }
}

/// What the trigger decided at one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TriggerDecision {
    /// Value the actuator holds from this step on, v̄.
    pub held: f64,
    /// Whether this step was an event (a transmission to the actuator).
    pub fired: bool,
    /// Threshold γ·tanh|a| + φ tested at this step (∞ at the first step).
    pub threshold: f64,
}

/// The trigger state of one channel: the held value and the statistics.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventTrigger {
    held: f64,
    /// γ·tanh|v̄| + φ for the held value, refreshed at each event (the threshold of
    /// `TanhArgument::Held` changes only when v̄ does).
    held_threshold: f64,
    stats: TriggerStats,
}

/// One trigger's step (§11.3), whatever holds its state: an [`EventTrigger`], or a lane of
/// [`TriggerLanes`]. It has not started (k = 0 is an event) while it has counted no event.
#[inline(always)]
fn sample_one(
    (held, held_threshold, stats): (&mut f64, &mut f64, &mut TriggerStats),
    params: &TriggerParams,
    step: u64,
    command: f64,
) -> TriggerDecision {
    let (fired, threshold) = if stats.events == 0 {
        (true, f64::INFINITY)
    } else {
        let threshold = match params.tanh_arg {
            TanhArgument::Held => *held_threshold,
            TanhArgument::Current => params.threshold(*held, command),
        };
        let fire = match params.policy {
            UpdatePolicy::EveryStep => true,
            UpdatePolicy::Event => fires(*held, command, threshold),
        };
        (fire, threshold)
    };
    stats.count_step();
    if fired {
        fire_at((held, held_threshold, stats), params, step, command);
    }
    TriggerDecision {
        held: *held,
        fired,
        threshold,
    }
}

/// The event test |v_d − v̄| ≥ threshold, for one trigger or a group's in lanes (false where a
/// value is NaN, either way).
#[inline(always)]
fn fires<L: Lane>(held: L, command: L, threshold: L) -> L::Mask {
    threshold.le((command - held).abs())
}

/// An event at `step`: the actuator takes `command`, and its threshold is refreshed.
#[inline(always)]
fn fire_at(
    (held, held_threshold, stats): (&mut f64, &mut f64, &mut TriggerStats),
    params: &TriggerParams,
    step: u64,
    command: f64,
) {
    *held = command;
    *held_threshold = params.threshold(command, command);
    stats.record_event(step);
}

impl EventTrigger {
    /// Tests the command `command` at step index `step` (steps must be consecutive from 0).
    #[inline]
    pub fn sample(&mut self, params: &TriggerParams, step: u64, command: f64) -> TriggerDecision {
        let state = (&mut self.held, &mut self.held_threshold, &mut self.stats);
        sample_one(state, params, step, command)
    }

    /// The value the actuator currently holds.
    pub fn held(&self) -> f64 {
        self.held
    }

    /// Statistics so far.
    pub fn stats(&self) -> &TriggerStats {
        &self.stats
    }
}

/// The triggers of one channel for [`LANES`] agents side by side (lane l: the group's agent l),
/// the held values and thresholds each an array over the group, so that the group's events
/// are decided in one vector pass ([`TriggerLanes::sample_lanes`]). Lane l behaves exactly as
/// an [`EventTrigger`] fed lane l's commands.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TriggerLanes {
    held: [f64; LANES],
    held_threshold: [f64; LANES],
    stats: [TriggerStats; LANES],
}

impl TriggerLanes {
    /// [`EventTrigger::sample`] of lane `lane` alone (`lane` < [`LANES`], as for every method
    /// that takes a lane).
    #[inline]
    pub fn sample(
        &mut self,
        lane: usize,
        params: &TriggerParams,
        step: u64,
        command: f64,
    ) -> TriggerDecision {
        let state = (
            &mut self.held[lane],
            &mut self.held_threshold[lane],
            &mut self.stats[lane],
        );
        sample_one(state, params, step, command)
    }

    /// [`TriggerLanes::sample`] of every lane, lane l testing `command`'s lane l: the tests in
    /// one vector pass, then the events lane by lane. The same decisions and state, bit for bit.
    #[inline(always)]
    pub fn sample_lanes<L: Lane<Array = [f64; LANES]>>(
        &mut self,
        params: &TriggerParams,
        step: u64,
        command: L,
    ) -> [TriggerDecision; LANES] {
        let commands = command.to_lanes();
        let started = self.stats.iter().all(|s| s.events > 0);
        if !started || params.policy == UpdatePolicy::EveryStep {
            // The first step (and the time-triggered reference): every lane fires.
            return core::array::from_fn(|l| self.sample(l, params, step, commands[l]));
        }
        let threshold = match params.tanh_arg {
            TanhArgument::Held => self.held_threshold,
            TanhArgument::Current => {
                core::array::from_fn(|l| params.threshold(self.held[l], commands[l]))
            }
        };
        let fired = L::select(
            fires(L::from_lanes(self.held), command, L::from_lanes(threshold)),
            L::splat(1.0),
            L::splat(0.0),
        )
        .to_lanes();
        for (l, stats) in self.stats.iter_mut().enumerate() {
            stats.count_step();
            if fired[l] != 0.0 {
                let state = (&mut self.held[l], &mut self.held_threshold[l], &mut *stats);
                fire_at(state, params, step, commands[l]);
            }
        }
        core::array::from_fn(|l| TriggerDecision {
            held: self.held[l],
            fired: fired[l] != 0.0,
            threshold: threshold[l],
        })
    }

    /// The value lane `lane`'s actuator currently holds.
    pub fn held(&self, lane: usize) -> f64 {
        self.held[lane]
    }

    /// Lane `lane`'s statistics so far.
    pub fn stats(&self, lane: usize) -> &TriggerStats {
        &self.stats[lane]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn command(k: u64) -> f64 {
        let t = k as f64 * 0.01;
        3.0 * (0.7 * t).sin() + 0.5 * (3.1 * t).cos() + 0.2 * t
    }

    #[test]
    fn fires_first_and_holds_within_threshold_between_events() {
        for tanh_arg in [TanhArgument::Held, TanhArgument::Current] {
            let p = TriggerParams {
                tanh_arg,
                ..TriggerParams::yaw_default()
            };
            let mut trig = EventTrigger::default();
            let first = trig.sample(&p, 0, command(0));
            assert!(first.fired);
            assert_eq!(first.held, command(0));
            let mut held = first.held;
            for k in 1..5000 {
                let v = command(k);
                let d = trig.sample(&p, k, v);
                if d.fired {
                    assert_eq!(d.held, v);
                    held = v;
                } else {
                    assert_eq!(d.held, held, "held value must not move between events");
                    // §11.2: between events |v_d − v̄| < γ tanh|a| + φ ≤ γ + φ.
                    let a = if tanh_arg == TanhArgument::Held {
                        held
                    } else {
                        v
                    };
                    assert!((v - held).abs() < p.gamma * a.abs().tanh() + p.phi);
                    assert!((v - held).abs() < p.gamma + p.phi);
                }
            }
            let s = trig.stats();
            assert!(s.events > 10 && s.events < 5000);
            assert!(s.min_gap >= 1);
        }
    }

    #[test]
    fn stats_match_a_recount() {
        let p = TriggerParams::thrust_default();
        let mut trig = EventTrigger::default();
        let mut events = Vec::new();
        for k in 0..3000u64 {
            if trig.sample(&p, k, command(k)).fired {
                events.push(k);
            }
        }
        let gaps: Vec<u64> = events.windows(2).map(|w| w[1] - w[0]).collect();
        let s = trig.stats();
        assert_eq!(s.events as usize, events.len());
        assert_eq!(s.steps, 3000);
        assert_eq!(s.min_gap, *gaps.iter().min().unwrap());
        assert_eq!(s.max_gap, *gaps.iter().max().unwrap());
        assert_eq!(s.gap_sum, gaps.iter().sum::<u64>());
        assert_eq!(s.mean_gap().unwrap(), s.gap_sum as f64 / gaps.len() as f64);
    }

    #[test]
    fn every_step_policy_fires_every_step() {
        let p = TriggerParams {
            policy: UpdatePolicy::EveryStep,
            ..TriggerParams::yaw_default()
        };
        let mut trig = EventTrigger::default();
        for k in 0..100 {
            assert!(trig.sample(&p, k, 1.0).fired);
        }
        assert_eq!(trig.stats().ratio(), 1.0);
        assert_eq!(trig.stats().max_gap, 1);
    }

    #[test]
    fn constant_command_fires_once() {
        let p = TriggerParams::yaw_default();
        let mut trig = EventTrigger::default();
        for k in 0..100 {
            trig.sample(&p, k, 2.5);
        }
        assert_eq!(trig.stats().events, 1);
        assert_eq!(trig.stats().mean_gap(), None);
    }

    #[test]
    fn lanes_decide_as_one_trigger_per_lane() {
        use echelon_lanes::Lanes8;
        // Each lane its own command signal (phase and scale), ending in a NaN (which no test
        // passes, so it is never taken): the group's vector pass and the lanes sampled one by
        // one against independent triggers.
        let signal = |l: usize, k: u64| {
            if k > 1500 && (k + l as u64).is_multiple_of(97) {
                f64::NAN
            } else {
                (1.0 + l as f64 * 0.3) * command(k + 37 * l as u64)
            }
        };
        for tanh_arg in [TanhArgument::Held, TanhArgument::Current] {
            for policy in [UpdatePolicy::Event, UpdatePolicy::EveryStep] {
                let p = TriggerParams {
                    tanh_arg,
                    policy,
                    ..TriggerParams::thrust_default()
                };
                let mut group = TriggerLanes::default();
                let mut by_lane = TriggerLanes::default();
                let mut alone = [EventTrigger::default(); LANES];
                for k in 0..2000u64 {
                    let c: [f64; LANES] = core::array::from_fn(|l| signal(l, k));
                    let lanes = group.sample_lanes(&p, k, Lanes8::from_lanes(c));
                    let same = |a: TriggerDecision, b: TriggerDecision| {
                        a.held.to_bits() == b.held.to_bits()
                            && a.threshold.to_bits() == b.threshold.to_bits()
                            && a.fired == b.fired
                    };
                    for l in 0..LANES {
                        let one = alone[l].sample(&p, k, c[l]);
                        assert!(same(by_lane.sample(l, &p, k, c[l]), one));
                        assert!(same(lanes[l], one), "lane {l}, step {k}");
                    }
                }
                for (l, trig) in alone.iter().enumerate() {
                    assert_eq!(group.stats(l), trig.stats());
                    assert_eq!(group.held(l).to_bits(), trig.held().to_bits());
                    assert!(trig.stats().events > 1);
                }
                for l in 0..LANES {
                    assert_eq!(group.stats(l), by_lane.stats(l));
                    assert_eq!(group.held(l).to_bits(), by_lane.held(l).to_bits());
                }
            }
        }
    }

    #[test]
    fn validation_names_fields() {
        let p = TriggerParams {
            phi: 0.0,
            ..TriggerParams::yaw_default()
        };
        assert_eq!(p.validate().unwrap_err().field, "phi");
    }
}
