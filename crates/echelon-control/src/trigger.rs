//! Relative-threshold event trigger on one actuator channel (§11), with its statistics.
//!
//! At step k the command v_d is sent to the actuator (an *event*) when k = 0 or
//! |v_d − v̄| ≥ γ·tanh|a| + φ, where a is the held value v̄ (default, A13) or the current
//! command; otherwise the actuator keeps the held value v̄ (§11.3).

use crate::config::{require_positive, ConfigError};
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

    #[inline]
    fn record(&mut self, step: u64, fired: bool) {
        self.steps += 1;
        if !fired {
            return;
        }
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
    started: bool,
    stats: TriggerStats,
}

impl EventTrigger {
    /// Tests the command `command` at step index `step` (steps must be consecutive from 0).
    #[inline]
    pub fn sample(&mut self, params: &TriggerParams, step: u64, command: f64) -> TriggerDecision {
        let (fired, threshold) = if !self.started {
            (true, f64::INFINITY)
        } else {
            let threshold = match params.tanh_arg {
                TanhArgument::Held => self.held_threshold,
                TanhArgument::Current => params.threshold(self.held, command),
            };
            let fire = match params.policy {
                UpdatePolicy::EveryStep => true,
                UpdatePolicy::Event => (command - self.held).abs() >= threshold,
            };
            (fire, threshold)
        };
        if fired {
            self.held = command;
            self.held_threshold = params.threshold(command, command);
            self.started = true;
        }
        self.stats.record(step, fired);
        TriggerDecision {
            held: self.held,
            fired,
            threshold,
        }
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
    fn validation_names_fields() {
        let p = TriggerParams {
            phi: 0.0,
            ..TriggerParams::yaw_default()
        };
        assert_eq!(p.validate().unwrap_err().field, "phi");
    }
}
