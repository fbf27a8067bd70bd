//! The network between the agents, which the paper assumes perfect (its conclusion names
//! delays as the next problem): one channel per directed edge j → i of the formation graph
//! (the reference's edges to the followers that track it included), each with a delay and a
//! loss model, what the sender broadcasts (every step, periodically, or when its receivers'
//! prediction of it drifts past a threshold), and how the receiver estimates the sender from
//! the latest message (zero-order hold or dead reckoning); and the actuator channel between
//! the event trigger's held commands and the actuators (the paper's "input delay").
//!
//! Conventions (docs/network.md):
//! - a message sent at step k with delay d is delivered at the first step k' with
//!   t_k' ≥ t_k + d (so a delay of m·h delivers at k + m; zero delay at k itself);
//! - a message older than the one the receiver already has is dropped (`out_of_order =
//!   "drop"`, default) or replaces it (`"keep"`);
//! - before the first delivery a receiver knows the sender's state at t = 0 (the mission's
//!   start is shared before take-off), which is not counted as a message;
//! - a broadcast is one decision of the sender for all its receivers (the event-triggered
//!   rule compares the sender's true state with the prediction from its last broadcast), but
//!   each edge loses and delays it on its own;
//! - every random draw comes from a stream keyed by (seed, edge, purpose), the edge being the
//!   receiver's vertex id (each agent tracks one vertex), so the network is bit-identical for
//!   any thread count.
//!
//! Nothing here allocates once a channel's queue has grown to the number of messages in
//! flight.

use crate::random::SplitMix64;
use crate::ConfigError;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Bytes of one state message: a 4-byte header (sender id and sequence number, 16 bits
/// each) and six 32-bit floats (time stamp, x, y, heading, speed, yaw rate).
pub const MESSAGE_BYTES: u64 = 4 + 6 * 4;

/// Bytes of one actuator update (one channel, τ or T): a 4-byte header and one 32-bit float.
pub const COMMAND_BYTES: u64 = 4 + 4;

/// Stream purpose: the delay of each message on an edge.
pub const STREAM_DELAY: u64 = 101;
/// Stream purpose: the loss of each message on an edge.
pub const STREAM_LOSS: u64 = 102;
/// Stream purpose: the loss of each actuator update of an agent.
pub const STREAM_ACTUATOR_LOSS: u64 = 103;

/// What a sender's message carries: its planar state at time `t`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Snapshot {
    /// Time stamp \[s\].
    pub t: f64,
    /// Position x \[m\].
    pub x: f64,
    /// Position y \[m\].
    pub y: f64,
    /// Heading ψ \[rad\] (from +x, counter-clockwise).
    pub psi: f64,
    /// Speed u \[m/s\].
    pub u: f64,
    /// Yaw rate r = ψ̇ \[rad/s\].
    pub r: f64,
}

impl Snapshot {
    /// Dead reckoning: the state at time `t` of a vehicle that keeps this snapshot's speed and
    /// yaw rate (ẋ = u cos ψ, ẏ = u sin ψ, ψ̇ = r): a straight line when r = 0, else the
    /// exact circular arc of radius u/r.
    pub fn at(&self, t: f64) -> Snapshot {
        let dt = t - self.t;
        let turn = self.r * dt;
        let (x, y) = if turn.abs() < 1e-9 {
            // Straight, or so little turn that the arc's formula would lose its digits: the
            // second-order expansion of the arc.
            let (s, c) = (self.psi + 0.5 * turn).sin_cos();
            (self.x + self.u * dt * c, self.y + self.u * dt * s)
        } else {
            let (s0, c0) = self.psi.sin_cos();
            let (s1, c1) = (self.psi + turn).sin_cos();
            let radius = self.u / self.r;
            (self.x + radius * (s1 - s0), self.y + radius * (c0 - c1))
        };
        Snapshot {
            t,
            x,
            y,
            psi: self.psi + turn,
            u: self.u,
            r: self.r,
        }
    }
}

/// How long a message takes.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Delay {
    /// None: delivered in the step it is sent.
    #[default]
    None,
    /// Always `seconds`.
    Constant {
        /// The delay \[s\], ≥ 0.
        seconds: f64,
    },
    /// Uniform on [`low`, `high`].
    Uniform {
        /// Shortest delay \[s\], ≥ 0.
        low: f64,
        /// Longest delay \[s\], ≥ `low`.
        high: f64,
    },
    /// Exponential with mean `mean`.
    Exponential {
        /// Mean delay \[s\], > 0.
        mean: f64,
    },
    /// Normal jitter, truncated at 0.
    Normal {
        /// Mean delay \[s\], ≥ 0.
        mean: f64,
        /// Standard deviation \[s\], ≥ 0.
        std: f64,
    },
}

impl Delay {
    fn validate(&self) -> Result<(), ConfigError> {
        let at_least_0 = |field: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(ConfigError::new(
                    field,
                    format!("must be a finite number ≥ 0 s (got {v})"),
                ))
            }
        };
        match *self {
            Delay::None => Ok(()),
            Delay::Constant { seconds } => at_least_0("seconds", seconds),
            Delay::Uniform { low, high } => {
                at_least_0("low", low)?;
                at_least_0("high", high)?;
                if high < low {
                    return Err(ConfigError::new(
                        "high",
                        format!("must be ≥ low = {low} (got {high})"),
                    ));
                }
                Ok(())
            }
            Delay::Exponential { mean } => {
                at_least_0("mean", mean)?;
                if mean == 0.0 {
                    return Err(ConfigError::new(
                        "mean",
                        "must be > 0 (use type = \"none\" for no delay)",
                    ));
                }
                Ok(())
            }
            Delay::Normal { mean, std } => {
                at_least_0("mean", mean)?;
                at_least_0("std", std)
            }
        }
    }

    /// One message's delay \[s\] from `g`.
    fn draw(&self, g: &mut SplitMix64) -> f64 {
        match *self {
            Delay::None => 0.0,
            Delay::Constant { seconds } => seconds,
            Delay::Uniform { low, high } => low + (high - low) * g.next_unit(),
            Delay::Exponential { mean } => -mean * (1.0 - g.next_unit()).ln(),
            Delay::Normal { mean, std } => (mean + std * g.next_gaussian()).max(0.0),
        }
    }
}

/// Whether a message is lost.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Loss {
    /// Never.
    #[default]
    None,
    /// Each message independently with probability `p`.
    Bernoulli {
        /// Loss probability, in [0, 1].
        p: f64,
    },
    /// Gilbert–Elliott: a good and a bad state, switched before each message with
    /// probabilities `p_good_bad` and `p_bad_good`, losing a message with `loss_good` or
    /// `loss_bad`. Stationary loss rate (p_bg·loss_good + p_gb·loss_bad)/(p_gb + p_bg); a bad
    /// spell lasts 1/p_bad_good messages on average.
    GilbertElliott {
        /// Probability of going from good to bad, in [0, 1].
        p_good_bad: f64,
        /// Probability of going from bad to good, in (0, 1].
        p_bad_good: f64,
        /// Loss probability in the good state, in [0, 1]. Default 0.
        #[serde(default)]
        loss_good: f64,
        /// Loss probability in the bad state, in [0, 1]. Default 1.
        #[serde(default = "one")]
        loss_bad: f64,
    },
}

fn one() -> f64 {
    1.0
}

impl Loss {
    fn validate(&self) -> Result<(), ConfigError> {
        let probability = |field: &str, v: f64| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(ConfigError::new(
                    field,
                    format!("must be a probability in [0, 1] (got {v})"),
                ))
            }
        };
        match *self {
            Loss::None => Ok(()),
            Loss::Bernoulli { p } => probability("p", p),
            Loss::GilbertElliott {
                p_good_bad,
                p_bad_good,
                loss_good,
                loss_bad,
            } => {
                probability("p_good_bad", p_good_bad)?;
                probability("p_bad_good", p_bad_good)?;
                if p_bad_good == 0.0 {
                    return Err(ConfigError::new(
                        "p_bad_good",
                        "must be > 0, or the bad state never ends",
                    ));
                }
                probability("loss_good", loss_good)?;
                probability("loss_bad", loss_bad)
            }
        }
    }

    /// The long-run share of messages lost.
    pub fn stationary_rate(&self) -> f64 {
        match *self {
            Loss::None => 0.0,
            Loss::Bernoulli { p } => p,
            Loss::GilbertElliott {
                p_good_bad,
                p_bad_good,
                loss_good,
                loss_bad,
            } => {
                let total = p_good_bad + p_bad_good;
                if total == 0.0 {
                    loss_good
                } else {
                    (p_bad_good * loss_good + p_good_bad * loss_bad) / total
                }
            }
        }
    }
}

/// A loss process with its state (Gilbert–Elliott's good or bad) and its stream.
#[derive(Debug, Clone)]
struct Loser {
    model: Loss,
    bad: bool,
    g: SplitMix64,
}

impl Loser {
    fn new(model: Loss, g: SplitMix64) -> Self {
        Self {
            model,
            bad: false,
            g,
        }
    }

    /// Whether the next message is lost.
    fn lose(&mut self) -> bool {
        match self.model {
            Loss::None => false,
            Loss::Bernoulli { p } => self.g.next_unit() < p,
            Loss::GilbertElliott {
                p_good_bad,
                p_bad_good,
                loss_good,
                loss_bad,
            } => {
                let switch = if self.bad { p_bad_good } else { p_good_bad };
                if self.g.next_unit() < switch {
                    self.bad = !self.bad;
                }
                let p = if self.bad { loss_bad } else { loss_good };
                self.g.next_unit() < p
            }
        }
    }
}

/// The delay and loss of one edge.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Link {
    /// How long a message takes.
    pub delay: Delay,
    /// Whether it arrives.
    pub loss: Loss,
}

impl Link {
    fn validate(&self) -> Result<(), ConfigError> {
        self.delay.validate().map_err(|e| e.within("delay"))?;
        self.loss.validate().map_err(|e| e.within("loss"))
    }

    /// Whether it delivers every message at once.
    pub fn is_ideal(&self) -> bool {
        self.delay == Delay::None && self.loss == Loss::None
    }
}

/// When a sender broadcasts its state.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "mode", rename_all = "snake_case", deny_unknown_fields)]
pub enum Sending {
    /// At every step (what the paper assumes).
    #[default]
    EveryStep,
    /// Every `period` seconds (from t = 0).
    Periodic {
        /// The period \[s\], ≥ the step h.
        period: f64,
    },
    /// When the distance between the sender's true position and its receivers' prediction
    /// from its last broadcast exceeds `threshold`, no sooner than `min_interval` after it.
    EventTriggered {
        /// Position error that triggers a broadcast \[m\], > 0.
        threshold: f64,
        /// Shortest time between broadcasts \[s\], ≥ 0.
        #[serde(default)]
        min_interval: f64,
        /// Longest time between broadcasts \[s\] (a heartbeat: a receiver that lost the last
        /// broadcast hears again within it); none by default.
        #[serde(default)]
        max_interval: Option<f64>,
    },
}

/// How a receiver estimates its sender from the latest message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Estimate {
    /// The message as it is (zero-order hold).
    #[default]
    Hold,
    /// The message propagated over its age with its speed, heading and yaw rate.
    DeadReckoning,
}

impl Estimate {
    /// The estimate at `t` from `message`.
    pub fn of(self, message: &Snapshot, t: f64) -> Snapshot {
        self.predict(message, message.psi.sin_cos(), t).0
    }

    /// [`Estimate::of`] from `message` and its heading's `(sin, cos)`, with the estimate's
    /// heading's `(sin, cos)`: one `sin_cos` per call for dead reckoning (the arc by angle
    /// addition, within rounding of [`Snapshot::at`]) and none for hold, for a receiver that
    /// keeps its message's.
    pub fn predict(
        self,
        message: &Snapshot,
        sin_cos: (f64, f64),
        t: f64,
    ) -> (Snapshot, (f64, f64)) {
        match self {
            Estimate::Hold => (Snapshot { t, ..*message }, sin_cos),
            Estimate::DeadReckoning => {
                let m = message;
                let dt = t - m.t;
                let turn = m.r * dt;
                let (s0, c0) = sin_cos;
                let (st, ct) = turn.sin_cos();
                // sin and cos of ψ + turn.
                let (s1, c1) = (s0 * ct + c0 * st, c0 * ct - s0 * st);
                let (x, y) = if turn.abs() < 1e-9 {
                    // cos and sin of ψ + turn/2, to second order.
                    let (sh, ch) = (s0 + 0.5 * turn * c0, c0 - 0.5 * turn * s0);
                    (m.x + m.u * dt * ch, m.y + m.u * dt * sh)
                } else {
                    let radius = m.u / m.r;
                    (m.x + radius * (s1 - s0), m.y + radius * (c0 - c1))
                };
                (
                    Snapshot {
                        t,
                        x,
                        y,
                        psi: m.psi + turn,
                        u: m.u,
                        r: m.r,
                    },
                    (s1, c1),
                )
            }
        }
    }
}

/// What a receiver does with a message older than the one it has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutOfOrder {
    /// Drop it (counted as stale).
    #[default]
    Drop,
    /// Take it: the latest arrival is the one used.
    Keep,
}

/// A per-edge override of the link.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EdgeLink {
    /// The receiving vertex (the edge into it from the vertex it tracks).
    pub to: usize,
    /// Its delay (default: the network's).
    #[serde(default)]
    pub delay: Option<Delay>,
    /// Its loss (default: the network's).
    #[serde(default)]
    pub loss: Option<Loss>,
}

/// The actuator channel: from the held commands to the actuators.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActuatorLink {
    /// Delay \[s\], ≥ 0, rounded up to whole steps.
    pub delay: f64,
    /// Loss of each update (a lost update leaves the actuator on its previous command).
    pub loss: Loss,
}

impl ActuatorLink {
    /// Whether updates reach the actuators at once and always.
    pub fn is_ideal(&self) -> bool {
        self.delay == 0.0 && self.loss == Loss::None
    }
}

/// The `[network]` section.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetworkParams {
    /// Seed of every edge's streams.
    pub seed: u64,
    /// When senders broadcast.
    pub sending: Sending,
    /// How receivers estimate their senders.
    pub estimate: Estimate,
    /// What happens to a message older than the receiver's.
    pub out_of_order: OutOfOrder,
    /// The delay of every edge (unless overridden).
    pub delay: Delay,
    /// The loss of every edge (unless overridden).
    pub loss: Loss,
    /// Per-edge overrides.
    pub edges: Vec<EdgeLink>,
    /// The actuator channel of every agent.
    pub actuator: ActuatorLink,
}

impl NetworkParams {
    /// Checks every setting against the step `h` and the vertex ids the graph has (`vertex`
    /// says whether an id receives an edge). Errors name the field (within `network`).
    pub fn validate(&self, h: f64, vertex: &dyn Fn(usize) -> bool) -> Result<(), ConfigError> {
        self.link_default().validate()?;
        match self.sending {
            Sending::EveryStep => {}
            Sending::Periodic { period } => {
                if !(period.is_finite() && period >= h * (1.0 - 1e-9)) {
                    return Err(ConfigError::new(
                        "sending.period",
                        format!("must be at least the step h = {h} s (got {period})"),
                    ));
                }
            }
            Sending::EventTriggered {
                threshold,
                min_interval,
                max_interval,
            } => {
                if let Some(max) = max_interval {
                    if !(max.is_finite() && max >= min_interval.max(h * (1.0 - 1e-9))) {
                        return Err(ConfigError::new(
                            "sending.max_interval",
                            format!("must be at least min_interval = {min_interval} s and the step h = {h} s (got {max})"),
                        ));
                    }
                }
                if !(threshold.is_finite() && threshold > 0.0) {
                    return Err(ConfigError::new(
                        "sending.threshold",
                        format!("must be a distance > 0 m (got {threshold})"),
                    ));
                }
                if !(min_interval.is_finite() && min_interval >= 0.0) {
                    return Err(ConfigError::new(
                        "sending.min_interval",
                        format!("must be ≥ 0 s (got {min_interval})"),
                    ));
                }
            }
        }
        let mut seen = Vec::new();
        for (i, e) in self.edges.iter().enumerate() {
            let at = format!("edges[{i}]");
            if !vertex(e.to) {
                return Err(ConfigError::new(
                    format!("{at}.to"),
                    format!("no edge of the graph ends at vertex {}: name a follower (1 … n) or the controlled leader 0", e.to),
                ));
            }
            if seen.contains(&e.to) {
                return Err(ConfigError::new(
                    format!("{at}.to"),
                    format!("vertex {} is overridden twice", e.to),
                ));
            }
            seen.push(e.to);
            self.link(e.to).validate().map_err(|err| err.within(&at))?;
        }
        if !(self.actuator.delay.is_finite() && self.actuator.delay >= 0.0) {
            return Err(ConfigError::new(
                "actuator.delay",
                format!(
                    "must be a finite number ≥ 0 s (got {})",
                    self.actuator.delay
                ),
            ));
        }
        self.actuator
            .loss
            .validate()
            .map_err(|e| e.within("actuator.loss"))
    }

    fn link_default(&self) -> Link {
        Link {
            delay: self.delay,
            loss: self.loss,
        }
    }

    /// The link of the edge into vertex `to`.
    pub fn link(&self, to: usize) -> Link {
        let mut link = self.link_default();
        if let Some(e) = self.edges.iter().find(|e| e.to == to) {
            if let Some(d) = e.delay {
                link.delay = d;
            }
            if let Some(l) = e.loss {
                link.loss = l;
            }
        }
        link
    }

    /// Whether the network is the paper's: every edge ideal, a broadcast every step, hold
    /// estimates (then an agent sees exactly the states of today's engine).
    pub fn is_ideal(&self) -> bool {
        self.sending == Sending::EveryStep
            && self.link_default().is_ideal()
            && self.edges.iter().all(|e| self.link(e.to).is_ideal())
    }
}

/// What an edge counted over a run.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LinkStats {
    /// Messages sent (broadcasts by the sender).
    pub sent: u64,
    /// Messages delivered and used.
    pub delivered: u64,
    /// Messages lost.
    pub lost: u64,
    /// Messages delivered out of order and dropped.
    pub stale: u64,
    /// Sum of the age of information over the steps (for its mean).
    pub age_sum: f64,
    /// Largest age of information \[s\].
    pub age_max: f64,
    /// Steps counted.
    pub steps: u64,
}

impl LinkStats {
    /// Mean age of information over the run \[s\].
    pub fn age_mean(&self) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            self.age_sum / self.steps as f64
        }
    }

    /// Bytes sent.
    pub fn bytes(&self) -> u64 {
        self.sent * MESSAGE_BYTES
    }
}

/// One edge: the sender's broadcast rule, the link, and the receiver's latest message.
#[derive(Debug, Clone)]
pub struct Channel {
    sending: Sending,
    estimate: Estimate,
    out_of_order: OutOfOrder,
    delay: Delay,
    loss: Loser,
    delays: SplitMix64,
    h: f64,
    /// The sender's last broadcast (what its receivers predict from).
    last_sent: Option<Snapshot>,
    /// Messages in flight: (delivery step, arrival time, message, its heading's (sin, cos)),
    /// in arrival order.
    in_flight: VecDeque<(u64, f64, Snapshot, (f64, f64))>,
    /// The receiver's latest message, and its heading's (sin, cos).
    latest: Snapshot,
    latest_sin_cos: (f64, f64),
    /// The heading's (sin, cos) of the last broadcast.
    last_sent_sin_cos: (f64, f64),
    stats: LinkStats,
}

impl Channel {
    /// The channel into vertex `to` of a network, for steps of `h`; `initial` is the sender's
    /// state at t = 0, which the receiver knows before the start.
    pub fn new(params: &NetworkParams, to: usize, h: f64, initial: Snapshot) -> Self {
        let link = params.link(to);
        let edge = to as u64;
        // Room for the messages a delay keeps in flight (more only for a long random tail).
        let expected = match link.delay {
            Delay::None => 1.0,
            Delay::Constant { seconds } => seconds / h + 2.0,
            Delay::Uniform { high, .. } => high / h + 2.0,
            Delay::Exponential { mean } => 4.0 * mean / h + 2.0,
            Delay::Normal { mean, std } => (mean + 4.0 * std) / h + 2.0,
        };
        Self {
            sending: params.sending,
            estimate: params.estimate,
            out_of_order: params.out_of_order,
            delay: link.delay,
            loss: Loser::new(
                link.loss,
                SplitMix64::stream(params.seed, edge, STREAM_LOSS),
            ),
            delays: SplitMix64::stream(params.seed, edge, STREAM_DELAY),
            h,
            last_sent: None,
            in_flight: VecDeque::with_capacity(expected.clamp(1.0, 1e6) as usize),
            latest: initial,
            latest_sin_cos: initial.psi.sin_cos(),
            last_sent_sin_cos: initial.psi.sin_cos(),
            stats: LinkStats::default(),
        }
    }

    /// Whether the sender broadcasts at time `t` with true state `now`.
    fn broadcasts(&self, t: f64, now: &Snapshot) -> bool {
        let eps = 1e-9 * self.h;
        match self.sending {
            Sending::EveryStep => true,
            Sending::Periodic { period } => match self.last_sent {
                None => true,
                Some(m) => t - m.t >= period - eps,
            },
            Sending::EventTriggered {
                threshold,
                min_interval,
                max_interval,
            } => {
                // Until its first broadcast the receivers predict from the shared start, which
                // is then still their latest message (nothing has been sent to replace it).
                let (reference, sin_cos) = match self.last_sent {
                    Some(m) => (m, self.last_sent_sin_cos),
                    None => (self.latest, self.latest_sin_cos),
                };
                if let Some(m) = self.last_sent {
                    if t - m.t < min_interval - eps {
                        return false;
                    }
                }
                let since = t - self.last_sent.map_or(0.0, |m| m.t);
                if max_interval.is_some_and(|max| since >= max - eps) {
                    return true;
                }
                let (p, _) = self.estimate.predict(&reference, sin_cos, t);
                (p.x - now.x).hypot(p.y - now.y) > threshold
            }
        }
    }

    /// Step `k` at time `t`: the sender (whose true state is `sender`, heading's (sin, cos)
    /// `sender_sin_cos`) broadcasts or not, the link loses or delays it, what is due is
    /// delivered, and the receiver's estimate of the sender at `t` is returned with its
    /// heading's (sin, cos) and the age of the message it rests on.
    pub fn step(
        &mut self,
        k: u64,
        t: f64,
        sender: &Snapshot,
        sender_sin_cos: (f64, f64),
    ) -> (Snapshot, (f64, f64), f64) {
        let now = Snapshot { t, ..*sender };
        if self.broadcasts(t, &now) {
            self.last_sent = Some(now);
            self.last_sent_sin_cos = sender_sin_cos;
            self.stats.sent += 1;
            if self.loss.lose() {
                self.stats.lost += 1;
            } else {
                let d = self.delay.draw(&mut self.delays);
                // The first step at or after t + d (a multiple of h arrives exactly).
                let steps = (d / self.h - 1e-9).ceil().max(0.0) as u64;
                let arrival = t + d;
                // In arrival order (random delays reorder messages; equal arrivals keep
                // their sending order).
                // A new message most often arrives after those in flight: look from the back.
                let mut at = self.in_flight.len();
                while at > 0 && self.in_flight[at - 1].1 > arrival {
                    at -= 1;
                }
                let entry = (k + steps, arrival, now, sender_sin_cos);
                if at == self.in_flight.len() {
                    self.in_flight.push_back(entry);
                } else {
                    self.in_flight.insert(at, entry);
                }
            }
        }
        // Deliver everything due, in arrival order.
        while let Some(&(due, _, m, sin_cos)) = self.in_flight.front() {
            if due > k {
                break;
            }
            self.in_flight.pop_front();
            if m.t < self.latest.t && self.out_of_order == OutOfOrder::Drop {
                self.stats.stale += 1;
            } else {
                self.latest = m;
                self.latest_sin_cos = sin_cos;
                self.stats.delivered += 1;
            }
        }
        let age = t - self.latest.t;
        self.stats.age_sum += age;
        self.stats.age_max = self.stats.age_max.max(age);
        self.stats.steps += 1;
        let (estimate, sin_cos) = self.estimate.predict(&self.latest, self.latest_sin_cos, t);
        (estimate, sin_cos, age)
    }

    /// What the edge counted so far.
    pub fn stats(&self) -> &LinkStats {
        &self.stats
    }
}

/// The actuator channel of one agent: the held commands (τ, T) reach the actuators after a
/// delay of whole steps, or not at all when an update is lost.
#[derive(Debug, Clone)]
pub struct CommandLine {
    steps: u64,
    loss: Loser,
    queue: VecDeque<(u64, [f64; 2])>,
    applied: [f64; 2],
    updates: [u64; 2],
    last_sent: [f64; 2],
    /// Updates lost, per channel (τ, T).
    pub lost: u64,
}

impl CommandLine {
    /// The actuator channel of vertex `id`, for steps of `h`.
    pub fn new(link: &ActuatorLink, seed: u64, id: usize, h: f64) -> Self {
        let steps = (link.delay / h - 1e-9).ceil().max(0.0) as u64;
        Self {
            steps,
            loss: Loser::new(
                link.loss,
                SplitMix64::stream(seed, id as u64, STREAM_ACTUATOR_LOSS),
            ),
            queue: VecDeque::with_capacity(steps as usize + 2),
            applied: [0.0; 2],
            updates: [0; 2],
            last_sent: [f64::NAN; 2],
            lost: 0,
        }
    }

    /// Step `k`: the held commands `[τ, T]` enter the channel when they changed (an update of
    /// that actuator), and what is due leaves it; returns the commands at the actuators.
    pub fn step(&mut self, k: u64, held: [f64; 2]) -> [f64; 2] {
        let changed = [0, 1].map(|c| held[c].to_bits() != self.last_sent[c].to_bits());
        if changed[0] || changed[1] {
            for (updates, changed) in self.updates.iter_mut().zip(changed) {
                *updates += u64::from(changed);
            }
            self.last_sent = held;
            if self.loss.lose() {
                self.lost += 1;
            } else {
                self.queue.push_back((k + self.steps, held));
            }
        }
        while let Some(&(due, commands)) = self.queue.front() {
            if due > k {
                break;
            }
            self.applied = commands;
            self.queue.pop_front();
        }
        self.applied
    }

    /// Updates sent per actuator (τ, T), and their bytes.
    pub fn updates(&self) -> ([u64; 2], u64) {
        (
            self.updates,
            (self.updates[0] + self.updates[1]) * COMMAND_BYTES,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snapshot(t: f64) -> Snapshot {
        // A sender moving along x at 10 m/s with y = t² (so every step's state differs).
        Snapshot {
            t,
            x: 10.0 * t,
            y: t * t,
            psi: 0.3,
            u: 10.0,
            r: 0.0,
        }
    }

    fn network(delay: Delay, loss: Loss) -> NetworkParams {
        NetworkParams {
            delay,
            loss,
            ..NetworkParams::default()
        }
    }

    /// A constant delay of m·h delivers exactly the state of m steps before (and the state at
    /// t = 0 until then); the age is m·h.
    #[test]
    fn a_constant_delay_of_m_steps_delivers_the_state_m_steps_back() {
        let h = 0.01;
        for m in [0u64, 1, 7] {
            let mut c = Channel::new(
                &network(
                    Delay::Constant {
                        seconds: m as f64 * h,
                    },
                    Loss::None,
                ),
                1,
                h,
                snapshot(0.0),
            );
            for k in 0..200u64 {
                let t = k as f64 * h;
                let snap = snapshot(t);
                let (est, _, age) = c.step(k, t, &snap, snap.psi.sin_cos());
                let back = k.saturating_sub(m) as f64 * h;
                assert_eq!(
                    (est.x, est.y),
                    (snapshot(back).x, snapshot(back).y),
                    "m = {m}, k = {k}"
                );
                assert!((age - (t - back)).abs() < 1e-12);
            }
            assert_eq!(c.stats().sent, 200);
            assert_eq!(c.stats().delivered, 200 - m);
        }
    }

    /// Bernoulli loss: the share lost is within a 99.9 % binomial interval of p.
    #[test]
    fn bernoulli_loss_matches_its_rate() {
        let p = 0.2;
        let mut c = Channel::new(
            &network(Delay::None, Loss::Bernoulli { p }),
            3,
            0.01,
            snapshot(0.0),
        );
        let n = 100_000u64;
        for k in 0..n {
            let snap = snapshot(k as f64 * 0.01);
            c.step(k, snap.t, &snap, snap.psi.sin_cos());
        }
        let rate = c.stats().lost as f64 / n as f64;
        let band = 3.29 * (p * (1.0 - p) / n as f64).sqrt();
        assert!((rate - p).abs() < band, "{rate}");
    }

    /// Gilbert–Elliott: the stationary loss rate and the mean burst of consecutive losses
    /// (with loss_bad = 1, loss_good = 0: 1/p_bad_good) match theory.
    #[test]
    fn gilbert_elliott_matches_its_stationary_rate_and_burst_length() {
        let model = Loss::GilbertElliott {
            p_good_bad: 0.02,
            p_bad_good: 0.25,
            loss_good: 0.0,
            loss_bad: 1.0,
        };
        let mut l = Loser::new(model, SplitMix64::stream(5, 1, STREAM_LOSS));
        let n = 400_000;
        let (mut lost, mut bursts, mut run) = (0u64, 0u64, 0u64);
        for _ in 0..n {
            if l.lose() {
                lost += 1;
                run += 1;
            } else if run > 0 {
                bursts += 1;
                run = 0;
            }
        }
        let rate = lost as f64 / n as f64;
        let expected = model.stationary_rate();
        assert!((expected - 0.02 / 0.27).abs() < 1e-15);
        // Losses are correlated: allow 5 % of the rate.
        assert!(
            (rate - expected).abs() < 0.05 * expected,
            "{rate} vs {expected}"
        );
        let mean_burst = lost as f64 / bursts as f64;
        assert!((mean_burst - 4.0).abs() < 0.2, "{mean_burst}");
    }

    /// Dead reckoning is exact for straight flight at constant speed and for a turn at a
    /// constant rate (the arc's closed form, checked against many small steps).
    #[test]
    fn dead_reckoning_is_exact_for_lines_and_arcs() {
        let s = Snapshot {
            t: 1.0,
            x: 3.0,
            y: -2.0,
            psi: 0.4,
            u: 12.0,
            r: 0.0,
        };
        let p = s.at(3.5);
        assert!((p.x - (3.0 + 12.0 * 2.5 * 0.4f64.cos())).abs() < 1e-12);
        assert!((p.y - (-2.0 + 12.0 * 2.5 * 0.4f64.sin())).abs() < 1e-12);
        let turn = Snapshot { r: 0.3, ..s };
        let q = turn.at(3.5);
        // Integrate ẋ = u cos ψ, ẏ = u sin ψ, ψ̇ = r finely (midpoint rule, exact ψ).
        let (mut x, mut y) = (s.x, s.y);
        let n = 200_000;
        let dt = 2.5 / n as f64;
        for i in 0..n {
            let psi = 0.4 + 0.3 * (i as f64 + 0.5) * dt;
            x += 12.0 * psi.cos() * dt;
            y += 12.0 * psi.sin() * dt;
        }
        assert!(
            (q.x - x).abs() < 1e-8 && (q.y - y).abs() < 1e-8,
            "{q:?} vs {x}, {y}"
        );
        assert!((q.psi - (0.4 + 0.75)).abs() < 1e-15);
        // On the circle: the distance to the turn's centre stays u/r.
        let (cx, cy) = (s.x - 40.0 * 0.4f64.sin(), s.y + 40.0 * 0.4f64.cos());
        assert!(((q.x - cx).hypot(q.y - cy) - 40.0).abs() < 1e-9);
        // A tiny turn agrees with both forms.
        let tiny = Snapshot { r: 1e-12, ..s }.at(3.5);
        assert!((tiny.x - p.x).abs() < 1e-9 && (tiny.y - p.y).abs() < 1e-9);
    }

    /// The receiver's cheap prediction (one sin_cos, angle addition) is the exact arc within
    /// rounding, and carries the estimate's heading's sin and cos.
    #[test]
    fn the_prediction_is_the_arc_within_rounding() {
        for r in [0.0, 1e-12, 0.02, -0.3, 1.5] {
            let m = Snapshot {
                t: 2.0,
                x: 100.0,
                y: -40.0,
                psi: 2.5,
                u: 21.0,
                r,
            };
            for t in [2.0, 2.01, 2.5, 4.0] {
                let exact = m.at(t);
                let (p, (s, c)) = Estimate::DeadReckoning.predict(&m, m.psi.sin_cos(), t);
                assert!(
                    (p.x - exact.x).abs() < 1e-9 && (p.y - exact.y).abs() < 1e-9,
                    "r {r} t {t}"
                );
                assert_eq!(p.psi, exact.psi);
                let (se, ce) = exact.psi.sin_cos();
                assert!((s - se).abs() < 1e-14 && (c - ce).abs() < 1e-14);
            }
        }
    }

    /// Event-triggered broadcasting: never two broadcasts closer than the minimum interval,
    /// and between broadcasts the receivers' prediction is within the threshold, except while
    /// the minimum interval holds a broadcast back.
    #[test]
    fn event_triggered_broadcasts_keep_the_prediction_within_its_threshold() {
        let h = 0.01;
        for estimate in [Estimate::Hold, Estimate::DeadReckoning] {
            let params = NetworkParams {
                sending: Sending::EventTriggered {
                    threshold: 0.5,
                    min_interval: 0.05,
                    max_interval: None,
                },
                estimate,
                ..NetworkParams::default()
            };
            // A weaving sender: turns at a varying rate.
            let truth = |t: f64| Snapshot {
                t,
                x: 20.0 * t,
                y: 5.0 * (0.7 * t).sin(),
                psi: (3.5 * (0.7 * t).cos() / 20.0).atan(),
                u: 20.0,
                r: -0.1 * (0.7 * t).sin(),
            };
            let mut c = Channel::new(&params, 1, h, truth(0.0));
            let mut last: Option<f64> = None;
            for k in 0..3000u64 {
                let t = k as f64 * h;
                let before = c.stats().sent;
                let now = truth(t);
                let (est, _, _) = c.step(k, t, &now, now.psi.sin_cos());
                let now = truth(t);
                if c.stats().sent > before {
                    if let Some(l) = last {
                        assert!(t - l >= 0.05 - 1e-9, "{estimate:?}: broadcasts {l} and {t}");
                    }
                    last = Some(t);
                } else {
                    let err = (est.x - now.x).hypot(est.y - now.y);
                    let held_back = last.is_some_and(|l| t - l < 0.05 - 1e-9);
                    assert!(err <= 0.5 || held_back, "{estimate:?}: error {err} at {t}");
                }
            }
            let sent = c.stats().sent;
            assert!(sent > 10 && sent < 3000, "{estimate:?}: {sent} broadcasts");
        }
    }

    /// The ideal network (every step, no delay, no loss, hold) hands the receiver the
    /// sender's state of the step itself.
    #[test]
    fn the_ideal_network_is_transparent() {
        let p = NetworkParams::default();
        assert!(p.is_ideal());
        let mut c = Channel::new(&p, 2, 0.01, snapshot(0.0));
        for k in 0..50u64 {
            let t = k as f64 * 0.01;
            let snap = snapshot(t);
            let (est, _, age) = c.step(k, t, &snap, snap.psi.sin_cos());
            assert_eq!(est, snapshot(t));
            assert_eq!(age, 0.0);
        }
    }

    /// Random delays reorder messages: `drop` never goes back to an older one, `keep` may.
    #[test]
    fn out_of_order_messages_are_dropped_or_kept() {
        let h = 0.01;
        for policy in [OutOfOrder::Drop, OutOfOrder::Keep] {
            let params = NetworkParams {
                delay: Delay::Uniform {
                    low: 0.0,
                    high: 0.2,
                },
                out_of_order: policy,
                ..NetworkParams::default()
            };
            let mut c = Channel::new(&params, 1, h, snapshot(0.0));
            let mut newest = 0.0f64;
            let mut went_back = false;
            for k in 0..2000u64 {
                let t = k as f64 * h;
                let snap = snapshot(t);
                let (_, _, age) = c.step(k, t, &snap, snap.psi.sin_cos());
                let stamp = t - age;
                went_back |= stamp < newest - 1e-12;
                newest = newest.max(stamp);
            }
            match policy {
                OutOfOrder::Drop => {
                    assert!(!went_back);
                    assert!(c.stats().stale > 0);
                }
                OutOfOrder::Keep => {
                    assert!(went_back);
                    assert_eq!(c.stats().stale, 0);
                }
            }
            let s = c.stats();
            assert_eq!(
                s.sent,
                s.delivered + s.stale + s.lost + c.in_flight.len() as u64
            );
        }
    }

    /// The actuator channel delays updates by whole steps, counts an update per changed
    /// command, and a lost update leaves the previous command in place.
    #[test]
    fn the_actuator_channel_delays_and_counts_updates() {
        let h = 0.01;
        let mut line = CommandLine::new(
            &ActuatorLink {
                delay: 0.03,
                loss: Loss::None,
            },
            0,
            1,
            h,
        );
        let held = |k: u64| [(k / 10) as f64, 1.0];
        for k in 0..100u64 {
            let applied = line.step(k, held(k));
            let expected = if k < 3 { [0.0, 0.0] } else { held(k - 3) };
            assert_eq!(applied, expected, "k = {k}");
        }
        // τ changed 10 times (0 … 9), T once.
        assert_eq!(line.updates(), ([10, 1], 11 * COMMAND_BYTES));
        let mut lossy = CommandLine::new(
            &ActuatorLink {
                delay: 0.0,
                loss: Loss::Bernoulli { p: 1.0 },
            },
            0,
            1,
            h,
        );
        assert_eq!(lossy.step(0, [5.0, 5.0]), [0.0, 0.0]);
        assert_eq!(lossy.lost, 1);
    }

    #[test]
    fn bad_settings_are_named() {
        let vertex = |v: usize| (1..=3).contains(&v);
        let cases: [(NetworkParams, &str); 6] = [
            (
                network(Delay::Constant { seconds: -0.1 }, Loss::None),
                "delay.seconds",
            ),
            (network(Delay::None, Loss::Bernoulli { p: 1.5 }), "loss.p"),
            (
                NetworkParams {
                    edges: vec![EdgeLink {
                        to: 9,
                        delay: None,
                        loss: None,
                    }],
                    ..NetworkParams::default()
                },
                "edges[0].to",
            ),
            (
                NetworkParams {
                    edges: vec![EdgeLink {
                        to: 2,
                        delay: Some(Delay::Uniform {
                            low: 0.2,
                            high: 0.1,
                        }),
                        loss: None,
                    }],
                    ..NetworkParams::default()
                },
                "edges[0].delay.high",
            ),
            (
                NetworkParams {
                    sending: Sending::Periodic { period: 0.001 },
                    ..NetworkParams::default()
                },
                "sending.period",
            ),
            (
                NetworkParams {
                    actuator: ActuatorLink {
                        delay: -1.0,
                        loss: Loss::None,
                    },
                    ..NetworkParams::default()
                },
                "actuator.delay",
            ),
        ];
        for (p, field) in cases {
            let e = p.validate(0.01, &vertex).unwrap_err();
            assert_eq!(e.field, field, "{}", e.reason);
        }
    }
}
