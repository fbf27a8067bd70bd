//! Run metrics computed online (§11.5, §16): bound margins and violations, settle times,
//! event statistics, trigger ratios, actuator effort; gathered into a serialisable summary.
//!
//! Definitions (also in docs/metrics.md):
//! - a follower *violates* its bound on an axis at step k when |e(t_k)| ≥ b(t_k);
//! - the *settle time* of a signal is the first sample time after which it stays within its
//!   tolerance until the end of the run (0 if it never leaves it, null if it ends outside);
//! - the *event ratio* of a channel is events / N over the N steps that drive the plant, and
//!   `trigger_ratio_mean` is (heading events + velocity events) / (2N) (§16.2);
//! - IAE = Σ|e(t_k)|·h and ISE = Σe(t_k)²·h, rectangle rule over the N steps that drive the
//!   plant (k = 0 … N−1); the `_after` IAEs sum only the steps with t_k ≥ `metrics.iae_from`.

use crate::engine::{
    AgentFold, AgentFrame, Divergence, Frame, NetworkStats, Observer, RunStatus, StepClock,
    MAX_PARTS,
};
use echelon_control::math::wrap_angle;
use echelon_control::trigger::TriggerStats;
use echelon_scenario::scenario::{MetricsParams, Scenario};
use serde::{Deserialize, Serialize};

/// Settling tracker: the last step at which the signal was outside its tolerance
/// (`u64::MAX`: none yet; half the bytes of an `Option`, and the accumulators are read and
/// written every agent-step).
#[derive(Debug, Clone, Copy)]
struct Settle {
    last_outside: u64,
}

impl Default for Settle {
    fn default() -> Self {
        Self {
            last_outside: Self::NEVER,
        }
    }
}

impl Settle {
    const NEVER: u64 = u64::MAX;

    fn update(&mut self, step: u64, outside: bool) {
        if outside {
            self.last_outside = step;
        }
    }

    fn time(&self, last_step: u64, h: f64) -> Option<f64> {
        match self.last_outside {
            Self::NEVER => Some(0.0),
            s if s >= last_step => None,
            s => Some((s + 1) as f64 * h),
        }
    }
}

/// The time of a first occurrence, NaN until there is one (half the bytes of an `Option`).
#[derive(Debug, Clone, Copy)]
struct FirstTime(f64);

impl Default for FirstTime {
    fn default() -> Self {
        Self(f64::NAN)
    }
}

impl FirstTime {
    fn note(&mut self, t: f64) {
        if self.0.is_nan() {
            self.0 = t;
        }
    }

    fn get(self) -> Option<f64> {
        (!self.0.is_nan()).then_some(self.0)
    }
}

/// Bound tracker of one axis.
#[derive(Debug, Clone, Copy, Default)]
struct BoundAxis {
    max_ratio: f64,
    violation_steps: u64,
}

impl BoundAxis {
    fn update(&mut self, e: f64, b: f64) -> bool {
        let ratio = e.abs() / b;
        self.max_ratio = self.max_ratio.max(ratio);
        let outside = ratio >= 1.0;
        if outside {
            self.violation_steps += 1;
        }
        outside
    }
}

/// What a step that drives the plant adds to the effort and the error integrals, kept until
/// the next step shows the step was not final (a bad command makes a step final unannounced:
/// its frame is recorded but drives nothing).
#[derive(Debug, Clone, Copy, Default)]
struct Driving {
    thrust: f64,
    torque: f64,
    e_x: f64,
    e_y: f64,
    /// Whether t_k ≥ `metrics.iae_from`.
    after: bool,
}

/// Every metric of one agent, as the run goes ([`MetricsObserver`]'s [`AgentFold`] slot). The
/// leader's (id 0) stays empty.
#[derive(Debug, Clone, Copy, Default)]
pub struct FollowerAccumulator {
    id: usize,
    bound_x: BoundAxis,
    bound_y: BoundAxis,
    violation_steps: u64,
    first_violation: FirstTime,
    settle: [Settle; 4],
    thrust_effort: f64,
    torque_effort: f64,
    peak_thrust: f64,
    peak_torque: f64,
    tail_max_ex: f64,
    tail_max_ey: f64,
    formation_max: f64,
    formation_tail_max: f64,
    integrals: TrackingIntegrals,
    last: FinalErrors,
    /// The latest step's driving part, until the next step (or the summary) adds it.
    pending: Option<Driving>,
}

/// Errors at the last recorded step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct FinalErrors {
    /// Time of the last recorded step \[s\].
    pub t: f64,
    /// e_x \[m\].
    pub e_x: f64,
    /// e_y \[m\].
    pub e_y: f64,
    /// u − U_ij,d \[m/s\].
    pub speed_error: f64,
    /// wrap(ψ − ψ_ij,d) \[rad\].
    pub heading_error: f64,
}

/// Observer that accumulates every metric of the followers as the run goes.
///
/// Its memory is fixed by the number of followers (one accumulator each), whatever the
/// horizon. In a parallel run large swarms are updated on the run's step workers
/// (`Frame::spread`); each accumulator reads only its own follower, so the result does not
/// depend on the threads.
#[derive(Debug, Clone)]
pub struct MetricsObserver {
    params: MetricsParams,
    tail_start: f64,
    /// The tail window clipped to the horizon \[s\].
    tail_window: f64,
    iae_from: f64,
    /// One per agent in frame order (the leader's unused).
    agents: Vec<FollowerAccumulator>,
    h: f64,
    last_step: u64,
    /// Whether the latest step observed was final (its driving parts then drive nothing).
    last_final: bool,
}

impl MetricsObserver {
    /// A fresh accumulator for `scenario`.
    pub fn new(scenario: &Scenario) -> Self {
        Self {
            params: scenario.metrics,
            tail_start: scenario.time.horizon - scenario.metrics.tail_window,
            tail_window: scenario.metrics.tail_window.min(scenario.time.horizon),
            iae_from: scenario.metrics.iae_from,
            agents: Vec::new(),
            h: scenario.time.h,
            last_step: 0,
            last_final: false,
        }
    }

    /// What every update of step `clock` reads; one accumulator per agent from now on.
    fn step_info(&mut self, clock: &StepClock, agents: usize) -> StepInfo {
        if self.agents.len() != agents {
            self.agents.resize(agents, FollowerAccumulator::default());
        }
        StepInfo {
            params: self.params,
            clock: *clock,
            iae_from: self.iae_from,
            tail_start: self.tail_start,
        }
    }

    /// Notes the step just observed: its index, and whether it was final.
    fn close_step(&mut self, frame: &Frame<'_>) {
        self.last_step = frame.step;
        self.last_final = frame.is_final;
    }
}

/// What every follower's update needs from the frame.
#[derive(Clone, Copy)]
pub struct StepInfo {
    params: MetricsParams,
    /// The step; in the fold, final only when announced (a bad command's step is settled by
    /// the summary).
    clock: StepClock,
    iae_from: f64,
    tail_start: f64,
}

impl FollowerAccumulator {
    /// Adds a driving step's effort and error integrals.
    #[inline]
    fn drive(&mut self, d: Driving, h: f64) {
        let (th, tq) = (d.thrust, d.torque);
        self.thrust_effort += th * th * h;
        self.torque_effort += tq * tq * h;
        self.peak_thrust = self.peak_thrust.max(th.abs());
        self.peak_torque = self.peak_torque.max(tq.abs());
        let i = &mut self.integrals;
        i.iae_x += d.e_x.abs() * h;
        i.iae_y += d.e_y.abs() * h;
        i.ise_x += d.e_x * d.e_x * h;
        i.ise_y += d.e_y * d.e_y * h;
        if d.after {
            i.iae_x_after += d.e_x.abs() * h;
            i.iae_y_after += d.e_y.abs() * h;
        }
    }

    /// The accumulator as the summary reads it: the latest step's driving part added unless
    /// that step was final.
    fn settled(&self, last_final: bool, h: f64) -> Self {
        let mut m = *self;
        if let Some(d) = m.pending.take() {
            if !last_final {
                m.drive(d, h);
            }
        }
        m
    }

    /// One step of agent `a`: nothing for the leader (id 0). The previous step's driving part
    /// is added first (this step shows it was not final), this step's is held back.
    #[inline]
    fn update(&mut self, s: &StepInfo, a: &AgentFrame) {
        if a.id == 0 {
            return;
        }
        let (p, k, t, h) = (&s.params, s.clock.step, s.clock.t, s.clock.h);
        let m = self;
        m.id = a.id;
        if let Some(d) = m.pending.take() {
            m.drive(d, h);
        }
        let g = &a.control.guidance;
        let out_x = m.bound_x.update(g.e_x, g.b_x);
        let out_y = m.bound_y.update(g.e_y, g.b_y);
        if out_x || out_y {
            m.violation_steps += 1;
            m.first_violation.note(t);
        }
        let speed_error = a.state.u - a.target.speed;
        let heading_error = wrap_angle(a.state.psi - a.target.course);
        m.settle[0].update(k, g.e_x.abs() > p.position_tolerance);
        m.settle[1].update(k, g.e_y.abs() > p.position_tolerance);
        m.settle[2].update(k, speed_error.abs() > p.speed_tolerance);
        m.settle[3].update(k, heading_error.abs() > p.heading_tolerance);
        if !s.clock.is_final {
            m.pending = Some(Driving {
                thrust: a.applied.thrust,
                torque: a.applied.torque,
                e_x: g.e_x,
                e_y: g.e_y,
                after: t >= s.iae_from - 1e-9 * h,
            });
        }
        m.formation_max = m.formation_max.max(a.formation_error);
        if t >= s.tail_start - 1e-9 * h {
            m.tail_max_ex = m.tail_max_ex.max(g.e_x.abs());
            m.tail_max_ey = m.tail_max_ey.max(g.e_y.abs());
            m.formation_tail_max = m.formation_tail_max.max(a.formation_error);
        }
        m.last = FinalErrors {
            t,
            e_x: g.e_x,
            e_y: g.e_y,
            speed_error,
            heading_error,
        };
    }
}

/// Below this many followers the update runs on the calling thread: at about 50 ns a
/// follower, handing fewer to other threads costs more than it saves.
const SPREAD_MIN_FOLLOWERS: usize = 256;

/// The metrics inside the step ([`crate::engine::Simulation::run_folded`]): each agent's
/// accumulator updated from its frame as soon as it is written. The same summary as observing
/// the frames ([`Observer`]), bit for bit.
impl AgentFold for MetricsObserver {
    type Slot = FollowerAccumulator;
    type Step = StepInfo;
    fn begin(
        &mut self,
        clock: &StepClock,
        agents: usize,
    ) -> (StepInfo, &mut [FollowerAccumulator]) {
        (self.step_info(clock, agents), &mut self.agents)
    }
    fn fold(step: &StepInfo, slot: &mut FollowerAccumulator, frame: &AgentFrame) {
        slot.update(step, frame);
    }
    fn end(&mut self, frame: &Frame<'_>) {
        self.close_step(frame);
    }
}

impl Observer for MetricsObserver {
    fn observe(&mut self, frame: &Frame<'_>) {
        let info = self.step_info(&frame.clock(), frame.agents.len());
        let agents = frame.agents;
        let spread = frame.spread;
        if agents.len() >= SPREAD_MIN_FOLLOWERS && spread.threads() > 1 {
            // Each agent's accumulator is its own: the parts may be updated anywhere.
            let chunk =
                (agents.len() / (4 * spread.threads())).max(agents.len().div_ceil(MAX_PARTS));
            let parts = self.agents.chunks_mut(chunk).zip(agents.chunks(chunk));
            spread.parts(parts, |_, (accumulators, frames)| {
                for (m, a) in accumulators.iter_mut().zip(frames.iter()) {
                    m.update(&info, a);
                }
            });
        } else {
            for (m, a) in self.agents.iter_mut().zip(agents) {
                m.update(&info, a);
            }
        }
        self.close_step(frame);
    }
}

/// Bound margins of one follower (§7.4, §16.4 claim 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoundSummary {
    /// max_t |e_x|/b_x.
    pub max_ratio_x: f64,
    /// max_t |e_y|/b_y.
    pub max_ratio_y: f64,
    /// Steps with |e_x| ≥ b_x or |e_y| ≥ b_y.
    pub violation_steps: u64,
    /// Steps with |e_x| ≥ b_x.
    pub violation_steps_x: u64,
    /// Steps with |e_y| ≥ b_y.
    pub violation_steps_y: u64,
    /// Time spent outside the bound \[s\] (violation_steps · h).
    pub violation_time: f64,
    /// First time either axis was outside \[s\], or null.
    pub first_violation_t: Option<f64>,
}

/// Settle times \[s\] (null: not settled by the end).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SettleSummary {
    /// Along-track error within the position tolerance.
    pub x: Option<f64>,
    /// Cross-track error within the position tolerance.
    pub y: Option<f64>,
    /// Speed within the speed tolerance of the desired point's speed.
    pub speed: Option<f64>,
    /// Heading within the heading tolerance of the desired point's course.
    pub heading: Option<f64>,
}

/// Event statistics of one channel (Table 2): times in seconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelEvents {
    /// Number of events.
    pub count: u64,
    /// count / N.
    pub ratio: f64,
    /// Shortest inter-event time \[s\] (null with fewer than two events).
    pub min: Option<f64>,
    /// Mean inter-event time \[s\].
    pub mean: Option<f64>,
    /// Longest inter-event time \[s\].
    pub max: Option<f64>,
}

impl ChannelEvents {
    /// Converts step-exact trigger statistics to seconds.
    pub fn from_stats(s: &TriggerStats, h: f64) -> Self {
        let two = s.events >= 2;
        Self {
            count: s.events,
            ratio: s.ratio(),
            min: two.then_some(s.min_gap as f64 * h),
            mean: s.mean_gap().map(|g| g * h),
            max: two.then_some(s.max_gap as f64 * h),
        }
    }
}

/// Events of both channels: `heading` is the yaw-moment (τ) channel, `velocity` the thrust one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EventsSummary {
    /// Yaw-moment channel (the paper's "heading controller").
    pub heading: ChannelEvents,
    /// Thrust channel (the paper's "velocity controller").
    pub velocity: ChannelEvents,
}

/// Actuator effort ∫T² dt and ∫τ² dt and peaks of the applied inputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EffortSummary {
    /// ∫T² dt \[m²/s³\].
    pub thrust: f64,
    /// ∫τ² dt \[rad²/s³\].
    pub torque: f64,
    /// max |T| \[m/s²\].
    pub peak_thrust: f64,
    /// max |τ| \[rad/s²\].
    pub peak_torque: f64,
}

/// Largest errors over the final window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TailSummary {
    /// Length of the window observed \[s\]: `metrics.tail_window` clipped to the horizon, and
    /// shorter (down to 0) when the run stopped before the horizon; the maxima are over the
    /// samples of that window.
    pub window: f64,
    /// max |e_x| over the window \[m\].
    pub max_abs_e_x: f64,
    /// max |e_y| over the window \[m\].
    pub max_abs_e_y: f64,
}

/// Integrals of the path-frame errors (rectangle rule over the N driving steps).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct TrackingIntegrals {
    /// IAE of e_x, Σ|e_x|·h \[m·s\].
    pub iae_x: f64,
    /// IAE of e_y \[m·s\].
    pub iae_y: f64,
    /// ISE of e_x, Σe_x²·h \[m²·s\].
    pub ise_x: f64,
    /// ISE of e_y \[m²·s\].
    pub ise_y: f64,
    /// Start of the `_after` window, `metrics.iae_from` \[s\].
    pub iae_from: f64,
    /// IAE of e_x over t_k ≥ iae_from \[m·s\].
    pub iae_x_after: f64,
    /// IAE of e_y over t_k ≥ iae_from \[m·s\].
    pub iae_y_after: f64,
}

/// Every metric of one follower.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentSummary {
    /// Vertex id.
    pub id: usize,
    /// Bound margins and violations.
    pub bound: BoundSummary,
    /// Settle times.
    pub settle: SettleSummary,
    /// Event statistics.
    pub events: EventsSummary,
    /// (heading + velocity events) / (2N) (§16.2).
    pub trigger_ratio_mean: f64,
    /// Actuator effort.
    pub effort: EffortSummary,
    /// Final-window errors.
    pub tail: TailSummary,
    /// IAE and ISE of e_x and e_y (absent from summaries written before they existed).
    #[serde(default)]
    pub tracking: TrackingIntegrals,
    /// Errors at the last recorded step.
    #[serde(rename = "final")]
    pub final_errors: FinalErrors,
    /// What the network carried for this follower (only with a `[network]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub network: Option<NetworkSummary>,
}

/// The network's accounting for one follower: its incoming edge (from the vertex it tracks)
/// and its actuator channel. Bytes from the documented layouts (`echelon_model::network`:
/// 28 bytes a state message, 8 an actuator update).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NetworkSummary {
    /// Messages the sender broadcast on the edge.
    pub sent: u64,
    /// Messages delivered and used.
    pub delivered: u64,
    /// Messages lost.
    pub lost: u64,
    /// Messages that arrived after a newer one and were dropped.
    pub stale: u64,
    /// Bytes sent on the edge.
    pub bytes: u64,
    /// Share of the every-step broadcasts (one per step) not sent, 1 − sent / steps.
    pub saved: f64,
    /// Mean age of information over the steps \[s\].
    pub age_mean: f64,
    /// Largest age of information \[s\].
    pub age_max: f64,
    /// Updates sent to the yaw-moment actuator.
    pub actuator_updates_torque: u64,
    /// Updates sent to the thrust actuator.
    pub actuator_updates_thrust: u64,
    /// Bytes sent to the actuators.
    pub actuator_bytes: u64,
    /// Actuator updates lost.
    pub actuator_lost: u64,
    /// Largest distance between the follower and its true desired point (the one the true
    /// state of its source gives, not the one it estimates from messages) \[m\].
    pub formation_error_max: f64,
    /// The same over the tail window (`metrics.tail_window`) \[m\].
    pub formation_error_tail: f64,
}

impl NetworkSummary {
    /// The summary of what an agent's network counted.
    pub fn of(stats: &NetworkStats, formation: (f64, f64)) -> Self {
        let l = &stats.link;
        Self {
            sent: l.sent,
            delivered: l.delivered,
            lost: l.lost,
            stale: l.stale,
            bytes: l.bytes(),
            saved: if l.steps == 0 {
                0.0
            } else {
                1.0 - l.sent as f64 / l.steps as f64
            },
            age_mean: l.age_mean(),
            age_max: l.age_max,
            actuator_updates_torque: stats.actuator_updates[0],
            actuator_updates_thrust: stats.actuator_updates[1],
            actuator_bytes: stats.actuator_bytes,
            actuator_lost: stats.actuator_lost,
            formation_error_max: formation.0,
            formation_error_tail: formation.1,
        }
    }
}

/// The machine-readable outcome of a run (summary.json).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Version of Echelon that produced it.
    pub echelon_version: String,
    /// Scenario name.
    pub scenario: String,
    /// Controller label.
    pub controller: String,
    /// What the controller is, e.g. "reconstructed \[48\]-type baseline (…)" for `fixed_time_smc`.
    #[serde(default)]
    pub controller_description: String,
    /// `completed` or `diverged`.
    pub status: String,
    /// Where and why the run stopped early (null when completed).
    pub divergence: Option<DivergenceSummary>,
    /// Steps N of the horizon.
    pub steps: u64,
    /// Steps actually taken.
    pub steps_completed: u64,
    /// Step h \[s\].
    pub h: f64,
    /// Horizon \[s\].
    pub horizon: f64,
    /// Per follower.
    pub agents: Vec<AgentSummary>,
    /// Mean of the followers' trigger_ratio_mean.
    pub fleet_trigger_ratio_mean: f64,
    /// Whether every follower stayed inside its bounds at every step.
    pub bounds_held: bool,
}

/// Serialisable copy of a divergence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DivergenceSummary {
    /// Time \[s\].
    pub t: f64,
    /// Agent vertex id.
    pub agent: usize,
    /// Signal name.
    pub signal: String,
    /// Offending value (null if NaN).
    pub value: Option<f64>,
    /// Explanation.
    pub reason: String,
}

impl From<&Divergence> for DivergenceSummary {
    fn from(d: &Divergence) -> Self {
        Self {
            t: d.t,
            agent: d.agent,
            signal: d.signal.clone(),
            value: d.value.is_finite().then_some(d.value),
            reason: d.reason.clone(),
        }
    }
}

impl MetricsObserver {
    /// Gathers the summary; `stats` are the engine's (id, yaw, thrust) trigger statistics.
    pub fn summary(
        &self,
        scenario: &Scenario,
        status: &RunStatus,
        stats: &[(usize, TriggerStats, TriggerStats)],
    ) -> Summary {
        self.summary_with_network(scenario, status, stats, &[])
    }

    /// [`MetricsObserver::summary`] with what the network counted for each agent (by id).
    pub fn summary_with_network(
        &self,
        scenario: &Scenario,
        status: &RunStatus,
        stats: &[(usize, TriggerStats, TriggerStats)],
        network: &[(usize, NetworkStats)],
    ) -> Summary {
        let h = self.h;
        // The tail actually observed: a run that stopped before the window began has none.
        let observed_tail =
            (self.last_step as f64 * h - self.tail_start.max(0.0)).clamp(0.0, self.tail_window);
        let by_id: std::collections::HashMap<usize, (TriggerStats, TriggerStats)> =
            stats.iter().map(|(id, y, t)| (*id, (*y, *t))).collect();
        let network_of: std::collections::HashMap<usize, &NetworkStats> =
            network.iter().map(|(id, n)| (*id, n)).collect();
        let agents: Vec<AgentSummary> = self
            .agents
            .iter()
            .filter(|m| m.id != 0)
            .map(|m| {
                let m = &m.settled(self.last_final, h);
                let (yaw, thrust) = by_id.get(&m.id).copied().unwrap_or_default();
                let heading = ChannelEvents::from_stats(&yaw, h);
                let velocity = ChannelEvents::from_stats(&thrust, h);
                let n = yaw.steps.max(1) as f64;
                let trigger_ratio_mean = (yaw.events + thrust.events) as f64 / (2.0 * n);
                AgentSummary {
                    id: m.id,
                    bound: BoundSummary {
                        max_ratio_x: m.bound_x.max_ratio,
                        max_ratio_y: m.bound_y.max_ratio,
                        violation_steps: m.violation_steps,
                        violation_steps_x: m.bound_x.violation_steps,
                        violation_steps_y: m.bound_y.violation_steps,
                        violation_time: m.violation_steps as f64 * h,
                        first_violation_t: m.first_violation.get(),
                    },
                    settle: SettleSummary {
                        x: m.settle[0].time(self.last_step, h),
                        y: m.settle[1].time(self.last_step, h),
                        speed: m.settle[2].time(self.last_step, h),
                        heading: m.settle[3].time(self.last_step, h),
                    },
                    events: EventsSummary { heading, velocity },
                    trigger_ratio_mean,
                    effort: EffortSummary {
                        thrust: m.thrust_effort,
                        torque: m.torque_effort,
                        peak_thrust: m.peak_thrust,
                        peak_torque: m.peak_torque,
                    },
                    tail: TailSummary {
                        window: observed_tail,
                        max_abs_e_x: m.tail_max_ex,
                        max_abs_e_y: m.tail_max_ey,
                    },
                    tracking: TrackingIntegrals {
                        iae_from: self.iae_from,
                        ..m.integrals
                    },
                    final_errors: m.last,
                    network: network_of
                        .get(&m.id)
                        .map(|n| NetworkSummary::of(n, (m.formation_max, m.formation_tail_max))),
                }
            })
            .collect();
        let fleet = if agents.is_empty() {
            0.0
        } else {
            agents.iter().map(|a| a.trigger_ratio_mean).sum::<f64>() / agents.len() as f64
        };
        let (status_name, divergence) = match status {
            RunStatus::Completed => ("completed", None),
            RunStatus::Diverged(d) => ("diverged", Some(DivergenceSummary::from(d))),
        };
        Summary {
            echelon_version: env!("CARGO_PKG_VERSION").into(),
            scenario: scenario.name.clone(),
            controller: scenario.controller.label().into(),
            controller_description: scenario.controller.description().into(),
            status: status_name.into(),
            divergence,
            steps: scenario.time.steps(),
            steps_completed: self.last_step,
            h,
            horizon: scenario.time.horizon,
            bounds_held: agents.iter().all(|a| a.bound.violation_steps == 0),
            agents,
            fleet_trigger_ratio_mean: fleet,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_model::reference::ReferenceState;
    use echelon_scenario::scenario::TimeParams;

    /// 5000 followers (and a leader) updated on 1 and on 3 threads give the same summary, each
    /// follower's accumulator fed by its own agent only.
    #[test]
    fn parallel_updates_match_serial_ones() {
        let scenario = Scenario {
            time: TimeParams {
                h: 0.01,
                horizon: 0.5,
            },
            ..Scenario::default()
        };
        let n = scenario.time.steps();
        let frames: Vec<Vec<AgentFrame>> = (0..=n)
            .map(|k| {
                (0..=5000)
                    .map(|i| {
                        let mut a = AgentFrame {
                            id: i,
                            ..AgentFrame::default()
                        };
                        let g = &mut a.control.guidance;
                        g.e_x = ((i * 7 + k as usize) as f64 * 0.013).sin() * 3.0;
                        g.e_y = i as f64 * 0.01 - k as f64 * 0.02;
                        g.b_x = 2.5;
                        g.b_y = 2.5;
                        a.applied.thrust = i as f64 * 0.001;
                        a
                    })
                    .collect()
            })
            .collect();
        let summarise = |threads: usize| {
            crate::engine::Spread::with_threads(threads, |spread| {
                let mut obs = MetricsObserver::new(&scenario);
                for (k, agents) in frames.iter().enumerate() {
                    obs.observe(&Frame {
                        step: k as u64,
                        t: k as f64 * 0.01,
                        h: 0.01,
                        is_final: k as u64 == n,
                        reference: ReferenceState::default(),
                        agents,
                        spread,
                    });
                }
                obs.summary(&scenario, &RunStatus::Completed, &[])
            })
        };
        let one = summarise(1);
        assert_eq!(
            one.agents.len(),
            5000,
            "the leader (id 0) is not a follower"
        );
        assert_eq!(one, summarise(3));
        // Follower 300 starts with e_y = 3 − 0.02k ≥ b = 2.5 for k = 0..=25: its own 26 steps.
        let f = &one.agents[299];
        assert_eq!(f.id, 300);
        assert_eq!(f.bound.violation_steps_y, 26);
        assert_eq!(f.bound.first_violation_t, Some(0.0));
    }

    /// The metrics inside the step ([`AgentFold`], told of a final step only after it) and
    /// over the frames ([`Observer`], told with the frame) give the same summary, bit for bit:
    /// for a run that completes, and for one that a bad command ends at step 40, unannounced,
    /// whose driving part (effort, integrals, peaks) must not count. A fold that counted it
    /// would show the step's large thrust in the peak.
    #[test]
    fn the_fold_sums_as_the_observer_does_even_when_a_step_turns_out_final() {
        let h = 0.01;
        let scenario = Scenario {
            time: TimeParams { h, horizon: 1.0 },
            ..Scenario::default()
        };
        let n = scenario.time.steps();
        let frame_of = |k: u64, i: usize| {
            let mut a = AgentFrame {
                id: i,
                ..AgentFrame::default()
            };
            let g = &mut a.control.guidance;
            g.e_x = ((i * 5 + k as usize) as f64 * 0.07).cos() * 2.0;
            g.e_y = 1.0 - k as f64 * 0.01;
            g.b_x = 2.2;
            g.b_y = 2.2;
            a.state.u = 1.0 + i as f64 * 0.1;
            a.target.speed = 1.0;
            a.formation_error = k as f64 * 0.001 + i as f64;
            // The thrust of step 40 is the run's largest.
            a.applied.thrust = if k == 40 {
                100.0
            } else {
                (k as f64 * 0.1).sin()
            };
            a.applied.torque = i as f64 * 0.01;
            a
        };
        for last in [n, 40] {
            let frames: Vec<Vec<AgentFrame>> = (0..=last)
                .map(|k| (0..4).map(|i| frame_of(k, i)).collect())
                .collect();
            let frame = |k: usize| Frame {
                step: k as u64,
                t: k as f64 * h,
                h,
                is_final: k as u64 == last,
                reference: ReferenceState::default(),
                agents: &frames[k],
                spread: crate::engine::Spread::SERIAL,
            };
            let mut observed = MetricsObserver::new(&scenario);
            let mut folded = MetricsObserver::new(&scenario);
            for (k, agents) in frames.iter().enumerate() {
                observed.observe(&frame(k));
                let clock = StepClock {
                    step: k as u64,
                    t: k as f64 * h,
                    h,
                    is_final: k as u64 == n,
                };
                let (info, slots) = folded.begin(&clock, 4);
                for (slot, a) in slots.iter_mut().zip(agents) {
                    <MetricsObserver as AgentFold>::fold(&info, slot, a);
                }
                folded.end(&frame(k));
            }
            let status = RunStatus::Completed;
            let one = observed.summary(&scenario, &status, &[]);
            assert_eq!(
                one,
                folded.summary(&scenario, &status, &[]),
                "to step {last}"
            );
            let peak = one.agents[0].effort.peak_thrust;
            assert_eq!(
                peak == 100.0,
                last == n,
                "step 40 drives only when not final"
            );
        }
    }

    /// Feeds N + 1 synthetic frames (e_x = 2, e_y = t − 0.5) and checks the integrals against
    /// their closed-form rectangle sums over the N driving steps.
    #[test]
    fn error_integrals_are_rectangle_sums_over_the_driving_steps() {
        let h = 0.01;
        let scenario = Scenario {
            time: TimeParams { h, horizon: 1.0 },
            metrics: MetricsParams {
                iae_from: 0.3,
                ..MetricsParams::default()
            },
            ..Scenario::default()
        };
        let n = scenario.time.steps();
        assert_eq!(n, 100);
        let mut obs = MetricsObserver::new(&scenario);
        for k in 0..=n {
            let t = k as f64 * h;
            let mut leader = AgentFrame::default();
            leader.control.guidance.e_x = 1e6; // not a follower: ignored
            let mut follower = AgentFrame {
                id: 1,
                ..AgentFrame::default()
            };
            let g = &mut follower.control.guidance;
            g.e_x = 2.0;
            g.e_y = t - 0.5;
            g.b_x = 10.0;
            g.b_y = 10.0;
            let agents = [leader, follower];
            obs.observe(&Frame {
                step: k,
                t,
                h,
                is_final: k == n,
                reference: ReferenceState::default(),
                agents: &agents,
                spread: crate::engine::Spread::SERIAL,
            });
        }
        let summary = obs.summary(&scenario, &RunStatus::Completed, &[]);
        assert_eq!(summary.agents.len(), 1);
        let i = summary.agents[0].tracking;
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        // Σ_{k<N} 2h = 2; the final sample k = N is not a driving step.
        assert!(close(i.iae_x, 2.0), "{}", i.iae_x);
        assert!(close(i.ise_x, 4.0), "{}", i.ise_x);
        // h²·Σ_{k<100}|k − 50| = 2500 h², h³·Σ(k − 50)² = 83350 h³.
        assert!(close(i.iae_y, 2500.0 * h * h), "{}", i.iae_y);
        assert!(close(i.ise_y, 83350.0 * h * h * h), "{}", i.ise_y);
        // From t = 0.3 s (k ≥ 30): 70 steps of 2h; h²·(Σ_{1..20} j + Σ_{0..49} j) = 1435 h².
        assert_eq!(i.iae_from, 0.3);
        assert!(close(i.iae_x_after, 1.4), "{}", i.iae_x_after);
        assert!(close(i.iae_y_after, 1435.0 * h * h), "{}", i.iae_y_after);
    }
}
