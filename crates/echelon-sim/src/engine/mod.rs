//! The fixed-step engine (§15.5): reference → controllers → triggers → faults → plants, with
//! observers watching every step. It knows nothing about files.
//!
//! Every agent reads the swarm's states at t_k (a read-only snapshot) and writes only its own
//! controller, triggers, frame and state at t_k+1, so the result does not depend on the order
//! in which agents are stepped: in parallel ([`Parallelism`]) they are stepped by persistent
//! workers (`workers.rs`), as many threads as rayon's current pool has, bit-identically to the
//! serial loop for any number of threads.
//! Values shared by every agent (reference, disturbances, the scenario fault's onset profile)
//! are evaluated once per step.

mod issue;
mod step;
mod workers;

use crate::ConfigError;
use echelon_control::controller::ControlOutput;
use echelon_control::guidance::{GuidanceParams, StepHints, TargetPoint};
use echelon_control::lanes::{LaneController, LANES};
use echelon_control::law::AgentController;
use echelon_control::trigger::{EventTrigger, TriggerDecision, TriggerParams, TriggerStats};
use echelon_model::disturbance::DisturbanceParams;
use echelon_model::fault::FaultParams;
use echelon_model::formation::DesiredMotion;
use echelon_model::network::{Channel, CommandLine, LinkStats};
use echelon_model::plant::{ChannelDisturbance, PlantInput, PointMassState};
use echelon_model::reference::{ReferenceState, Trajectory};
use echelon_scenario::scenario::{
    ActuatorLimits, Arithmetic, DivergenceLimits, LeaderMode, ValidatedScenario,
};
use issue::Issue;
use serde::Serialize;
use step::{
    Agent, Chunk, FaultSlot, GroupTriggers, SharedFault, StepContext, StepDisturbances,
    TargetSource,
};
use workers::StepWorkers;
pub use workers::{Spread, MAX_PARTS};

/// The true lumped disturbance ϑ = (applied − held) + d acting on each input channel (§4.1).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LumpedDisturbance {
    /// ϑ_T = ΔT + d_u (+ v_id) \[m/s²\].
    pub thrust: f64,
    /// ϑ_τ = Δτ + d_r (+ ψ_id) \[rad/s²\].
    pub torque: f64,
}

/// What one agent did at one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AgentFrame {
    /// Vertex id: 0 is the leader, 1..=n the followers.
    pub id: usize,
    /// State at t_k.
    pub state: PointMassState,
    /// Desired point at t_k.
    pub target: TargetPoint,
    /// Everything the controller computed.
    pub control: ControlOutput,
    /// Yaw-moment channel trigger (held τ̄ and whether it fired).
    pub yaw: TriggerDecision,
    /// Thrust channel trigger (held T̄ and whether it fired).
    pub thrust: TriggerDecision,
    /// Inputs applied to the plant over [t_k, t_k+1) after fault and saturation.
    pub applied: PlantInput,
    /// External disturbance at t_k.
    pub disturbance: ChannelDisturbance,
    /// True lumped disturbance at t_k.
    pub lumped: LumpedDisturbance,
    /// Age of the message the desired point rests on \[s\] (0 without a `[network]`).
    pub network_age: f64,
    /// Distance from the agent to its true desired point, the one its source's true state
    /// gives \[m\] (on a perfect network the distance to `target`).
    pub formation_error: f64,
}

/// What the network counted for one agent over a run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NetworkStats {
    /// Its incoming edge.
    pub link: LinkStats,
    /// Updates sent to its actuators (τ, T).
    pub actuator_updates: [u64; 2],
    /// Their bytes.
    pub actuator_bytes: u64,
    /// Actuator updates lost.
    pub actuator_lost: u64,
}

/// The swarm at one step, as observers see it.
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// Step index k.
    pub step: u64,
    /// Time t_k = k·h \[s\].
    pub t: f64,
    /// Step length h \[s\].
    pub h: f64,
    /// Whether this is the final step k = N (recorded, not integrated).
    pub is_final: bool,
    /// The reference at t_k.
    pub reference: ReferenceState,
    /// Every simulated agent, leader first when it is simulated, then followers by id. Only
    /// the entries of agents some observer watches ([`Observer::watch`]) are this step's;
    /// the others keep their vertex id and otherwise what they last held.
    pub agents: &'a [AgentFrame],
    /// Spreads an observer's per-agent work over the run's threads.
    pub spread: Spread<'a>,
}

impl Frame<'_> {
    /// The step's time, final as observed (a bad command's step included).
    pub fn clock(&self) -> StepClock {
        StepClock {
            step: self.step,
            t: self.t,
            h: self.h,
            is_final: self.is_final,
        }
    }
}

/// Something that watches the run: a recorder, metrics, a progress bar. It changes nothing.
pub trait Observer {
    /// Called once per step, after all agents have computed their inputs and before the
    /// plants are integrated.
    fn observe(&mut self, frame: &Frame<'_>);

    /// The agents whose frames it reads, asked once before the run: all of them unless it
    /// says otherwise. Frames no observer watches are not stored (each one is written to
    /// scratch memory, handed to the run's [`AgentFold`] and dropped): at 1 000 agents a frame
    /// written and read back per agent-step was a fifth of the fast arithmetic's memory
    /// traffic (docs/performance.md, "Observers inside the step").
    fn watch(&self) -> Watched {
        Watched::All
    }
}

/// Whose frames an observer reads ([`Observer::watch`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Watched {
    /// Every agent's.
    All,
    /// Those of these vertex ids (none: it reads only the step's time and reference).
    Ids(Vec<usize>),
}

impl Watched {
    /// Which of the agents (vertex `ids`, in frame order) some of `observers` watch: `None`
    /// when all are.
    fn kept(observers: &[&mut dyn Observer], ids: &[usize]) -> Option<Vec<bool>> {
        let mut wanted = Vec::new();
        for o in observers {
            match o.watch() {
                Watched::All => return None,
                Watched::Ids(v) => wanted.extend(v),
            }
        }
        wanted.sort_unstable();
        let kept: Vec<bool> = ids
            .iter()
            .map(|id| wanted.binary_search(id).is_ok())
            .collect();
        (!kept.iter().all(|&k| k)).then_some(kept)
    }
}

/// The time of one step, as an [`AgentFold`] sees it before the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepClock {
    /// Step index k.
    pub step: u64,
    /// Time t_k = k·h \[s\].
    pub t: f64,
    /// Step length h \[s\].
    pub h: f64,
    /// Whether this is the horizon's final step k = N. A bad command makes an earlier step
    /// final too, unannounced: the fold learns it from [`AgentFold::end`]'s frame.
    pub is_final: bool,
}

/// Per-agent work an observer does inside the step (§15.5 step 4): each agent's frame is
/// handed to its slot as soon as it is written, while it is still in cache, on the thread that
/// stepped the agent. No second pass over the frames, and in a parallel run no second hand-off
/// to the workers (measured in docs/performance.md, "Observers inside the step"). Each slot
/// reads only its own agent's frame, so the result does not depend on the threads.
pub trait AgentFold {
    /// What the fold keeps for one agent.
    type Slot: Send;
    /// What every slot's update of one step reads.
    type Step: Sync;
    /// Before step `clock`: what its updates share, and the slots, one per agent in frame
    /// order (`agents` of them), or none for a fold with no per-agent work.
    fn begin(&mut self, clock: &StepClock, agents: usize) -> (Self::Step, &mut [Self::Slot]);
    /// One agent's update from its frame of the step.
    fn fold(step: &Self::Step, slot: &mut Self::Slot, frame: &AgentFrame);
    /// After the step's observers: the whole frame (whether the step was final).
    fn end(&mut self, frame: &Frame<'_>);
}

/// No per-agent work in the step ([`Simulation::run`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoFold;

impl AgentFold for NoFold {
    type Slot = ();
    type Step = ();
    fn begin(&mut self, _: &StepClock, _: usize) -> ((), &mut [()]) {
        ((), &mut [])
    }
    fn fold(_: &(), _: &mut (), _: &AgentFrame) {}
    fn end(&mut self, _: &Frame<'_>) {}
}

/// Where and why a run stopped early.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Divergence {
    /// Time of the offending value \[s\].
    pub t: f64,
    /// Step index of the offending value.
    pub step: u64,
    /// Vertex id of the agent.
    pub agent: usize,
    /// Name of the signal (e.g. `u`, `tau_d`, `position_error`).
    pub signal: String,
    /// Its value.
    pub value: f64,
    /// A sentence for people.
    pub reason: String,
}

/// How a run ended. A numerical outcome, not an error.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum RunStatus {
    /// All N steps were taken.
    Completed,
    /// A state or command became non-finite or ran away.
    Diverged(Divergence),
}

/// How the agents of a step are distributed over threads. Every choice gives bit-identical
/// results; only the speed differs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Parallelism {
    /// Parallel, on as many threads as rayon's current pool has (at most one per processor
    /// the process may run on), when that is more than one and the swarm has at least
    /// [`PARALLEL_MIN_AGENTS`] agents; serial otherwise (default).
    /// Even then a step runs on the calling thread alone when timing shows that to be faster
    /// (another process holding a core).
    #[default]
    Auto,
    /// One thread, the agents in order.
    Serial,
    /// On as many threads as rayon's current pool has, whatever the swarm's size and the
    /// processors (serial without the `parallel` feature): what the thread-count tests use.
    Parallel,
}

/// The processors this process may run on (`available_parallelism`, read once). More step
/// threads than that step no faster: one descheduled in the middle of its chunk holds the step
/// up (measured on 2 cores, `--threads 4`: about the speed of one thread, where two give 1.7×).
#[cfg(feature = "parallel")]
fn processors() -> usize {
    static PROCESSORS: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *PROCESSORS.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// Below this many agents [`Parallelism::Auto`] steps serially: the per-step cost of handing
/// work to other threads (a few µs) exceeds the work itself.
pub const PARALLEL_MIN_AGENTS: usize = 64;

/// One run of a scenario.
pub struct Simulation {
    h: f64,
    n_steps: u64,
    trajectory: Trajectory,
    yaw_params: TriggerParams,
    thrust_params: TriggerParams,
    disturbance: DisturbanceParams,
    fault: FaultParams,
    actuator: ActuatorLimits,
    limits: DivergenceLimits,
    parallelism: Parallelism,
    agents: Vec<Agent>,
    /// The fast arithmetic's event triggers, `LANES` agents a group in frame order (empty in
    /// the exact arithmetic, where each agent holds its own).
    triggers: Vec<GroupTriggers>,
    /// The exact arithmetic's controllers, one per agent in frame order (empty in the fast
    /// arithmetic).
    controllers: Vec<Box<dyn AgentController>>,
    /// The fast arithmetic's controllers, one per `LANES` (eight) agents in frame order (empty in the
    /// exact arithmetic).
    lanes: Vec<Box<dyn LaneController>>,
    /// The working memory of the fast arithmetic's controllers (the proposed law's RBF
    /// weights), one arena: group g's [`LaneController::memory_len`] f64s (the same for every
    /// group, clones of one controller) from g times that.
    lane_memory: Vec<f64>,
    /// Whether every agent flies the bare point mass, whose RK4 the fast arithmetic then runs
    /// `LANES` agents at a time (`echelon_model::plant::Plant::is_point_mass`).
    point_masses: bool,
    /// States at t_k, in frame order.
    states: Vec<PointMassState>,
    /// States at t_k+1 being written during a step; swapped with `states` after it.
    next: Vec<PointMassState>,
    /// (sin ψ, cos ψ) of `states` and of `next` (computed once per agent and step, used by the
    /// agent's RK4 and by the guidance of whoever tracks it).
    trig: Vec<(f64, f64)>,
    next_trig: Vec<(f64, f64)>,
    /// Guidance parameters shared by every controller (for the bounds b(t) of each step).
    guidance: GuidanceParams,
    desired_motion: DesiredMotion,
    frames: Vec<AgentFrame>,
    /// Whether each agent's frame is stored in `frames` this run (`None`: all are).
    kept: Option<Vec<bool>>,
}

impl Simulation {
    /// Builds the agents of a validated scenario. An error here is one only building can
    /// find (an aircraft that cannot be trimmed), named like a validation error.
    pub fn new(scenario: &ValidatedScenario) -> Result<Self, ConfigError> {
        Self::new_with_progress(scenario, &mut |_, _| {})
    }

    /// How many agents [`Simulation::new_with_progress`] builds between two progress calls.
    pub const SETUP_PROGRESS_EVERY: usize = 1 << 14;

    /// [`Simulation::new`], telling `progress(built, total)` how many followers are set up:
    /// every [`Simulation::SETUP_PROGRESS_EVERY`] and once at the end (a 10⁶-agent set-up
    /// takes seconds).
    pub fn new_with_progress(
        scenario: &ValidatedScenario,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Self, ConfigError> {
        let followers = scenario.followers();
        let total = followers.len();
        let controlled_leader = scenario.leader.mode == LeaderMode::Controlled;
        // One controller built, then cloned: every agent has its own state and all share the
        // parameters (and the proposed law's RBF basis). A plant that limits what its vehicle
        // can fly holds the law's virtual commands inside that envelope.
        let flown = scenario.flown_controller()?;
        let fleet = scenario
            .plant
            .fleet(scenario.time.h)
            .map_err(|e| e.within("plant"))?;
        // Every simulated agent flies the scenario's plant; its initial planar state is the
        // plant's (an aircraft starts at a speed it can fly).
        let plant_for = |initial: &PointMassState, id: usize| {
            fleet.agent(initial, id).map_err(|e| e.within("plant"))
        };
        let mut agents = Vec::with_capacity(followers.len() + 1);
        let mut states = Vec::with_capacity(followers.len() + 1);
        if controlled_leader {
            let r0 = scenario.leader.trajectory.at(0.0);
            let start = PointMassState {
                x: r0.x,
                y: r0.y,
                psi: r0.course,
                u: r0.speed,
                r: 0.0,
            };
            let (plant, start) = plant_for(&start, 0)?;
            states.push(start);
            agents.push(Agent {
                id: 0,
                is_follower: false,
                plant,
                yaw_trigger: EventTrigger::default(),
                thrust_trigger: EventTrigger::default(),
                fault: FaultSlot::None,
                source: TargetSource::Reference,
                offset: [0.0, 0.0],
                link: None,
                command_line: None,
            });
        }
        let index_of_vertex = |v: usize| if controlled_leader { v } else { v - 1 };
        for (k, f) in followers.into_iter().enumerate() {
            let source = if f.neighbour == 0 && !controlled_leader {
                TargetSource::Reference
            } else {
                TargetSource::Agent(index_of_vertex(f.neighbour))
            };
            let fault = match f.fault {
                Some(own) if own != scenario.fault => FaultSlot::Own(Box::new(own)),
                _ => FaultSlot::Shared,
            };
            let (plant, start) = plant_for(&f.initial, k + 1)?;
            states.push(start);
            agents.push(Agent {
                id: k + 1,
                is_follower: true,
                plant,
                yaw_trigger: EventTrigger::default(),
                thrust_trigger: EventTrigger::default(),
                fault,
                source,
                offset: f.offset,
                link: None,
                command_line: None,
            });
            if (k + 1) % Self::SETUP_PROGRESS_EVERY == 0 {
                progress(k + 1, total);
            }
        }
        // The network: an edge into every agent from the vertex it tracks, and its actuator
        // channel; what each receiver knows at the start is its source's state at t = 0.
        if let Some(net) = &scenario.network {
            let r0 = scenario.leader.trajectory.at(0.0);
            let h = scenario.time.h;
            for a in &mut agents {
                let initial = match a.source {
                    TargetSource::Reference => step::reference_snapshot(&r0, 0.0),
                    TargetSource::Agent(j) => step::state_snapshot(&states[j], 0.0),
                };
                a.link = Some(Box::new(Channel::new(net, a.id, h, initial)));
                // An ideal actuator channel passes the commands through: no need to step it
                // (its accounting is the triggers' events).
                a.command_line = (!net.actuator.is_ideal())
                    .then(|| Box::new(CommandLine::new(&net.actuator, net.seed, a.id, h)));
            }
        }
        let (controllers, lanes) = match scenario.engine.arithmetic {
            Arithmetic::Exact => {
                let prototype = flown.build();
                let controllers = (0..agents.len()).map(|_| prototype.clone_box()).collect();
                (controllers, Vec::new())
            }
            Arithmetic::Fast => {
                let lanes = flown.build_lanes().ok_or_else(|| {
                    ConfigError::new(
                        "engine.arithmetic",
                        "the controller has no lane version (eight agents per call); use \"exact\"",
                    )
                })?;
                let groups = (0..agents.len().div_ceil(LANES))
                    .map(|_| lanes.clone_box())
                    .collect();
                (Vec::new(), groups)
            }
        };
        let lane_memory = vec![0.0; lanes.len() * lanes.first().map_or(0, |l| l.memory_len())];
        progress(total, total);
        // A frame's id never changes: set once, so that the frames of agents nobody watches
        // still say whose they are.
        let frames = agents
            .iter()
            .map(|a| AgentFrame {
                id: a.id,
                ..AgentFrame::default()
            })
            .collect();
        let triggers = if lanes.is_empty() {
            Vec::new()
        } else {
            vec![GroupTriggers::default(); lanes.len()]
        };
        let next = states.clone();
        let trig: Vec<(f64, f64)> = states.iter().map(|s| s.psi.sin_cos()).collect();
        let next_trig = trig.clone();
        let trigger = scenario.effective_trigger();
        let point_masses = agents.iter().all(|a| a.plant.is_point_mass());
        Ok(Self {
            h: scenario.time.h,
            n_steps: scenario.time.steps(),
            trajectory: scenario.leader.trajectory.clone(),
            yaw_params: trigger.yaw,
            thrust_params: trigger.thrust,
            disturbance: scenario.disturbance.clone(),
            fault: scenario.fault.clone(),
            actuator: scenario.actuator,
            limits: scenario.divergence,
            parallelism: Parallelism::Auto,
            agents,
            triggers,
            controllers,
            lanes,
            lane_memory,
            point_masses,
            states,
            next,
            trig,
            next_trig,
            guidance: *scenario.controller.guidance(),
            desired_motion: scenario.tracking.desired_motion,
            frames,
            kept: None,
        })
    }

    /// Chooses how agents are distributed over threads (default [`Parallelism::Auto`]). Results
    /// are bit-identical whatever the choice.
    pub fn set_parallelism(&mut self, parallelism: Parallelism) {
        self.parallelism = parallelism;
    }

    /// [`Simulation::set_parallelism`], by value.
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }

    /// Number of steps N.
    pub fn steps(&self) -> u64 {
        self.n_steps
    }

    /// Step length h \[s\].
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Number of simulated agents (followers, plus the leader when it is controlled).
    pub fn agent_count(&self) -> usize {
        self.agents.len()
    }

    /// Vertex ids of the simulated agents, in frame order.
    pub fn agent_ids(&self) -> Vec<usize> {
        self.agents.iter().map(|a| a.id).collect()
    }

    /// What the network counted for each agent (its incoming edge and its actuator
    /// channel), by vertex id; empty without a `[network]`.
    pub fn network_stats(&self) -> Vec<(usize, NetworkStats)> {
        self.agents
            .iter()
            .enumerate()
            .filter_map(|(i, a)| {
                let link = a.link.as_ref()?;
                // Without an actuator channel every trigger event is an update.
                let (updates, bytes) =
                    a.command_line
                        .as_ref()
                        .map(|c| c.updates())
                        .unwrap_or_else(|| {
                            let (yaw, thrust) = self.trigger_stats_of(i);
                            let events = [yaw.events, thrust.events];
                            (
                                events,
                                (events[0] + events[1]) * echelon_model::network::COMMAND_BYTES,
                            )
                        });
                Some((
                    a.id,
                    NetworkStats {
                        link: *link.stats(),
                        actuator_updates: updates,
                        actuator_bytes: bytes,
                        actuator_lost: a.command_line.as_ref().map_or(0, |c| c.lost),
                    },
                ))
            })
            .collect()
    }

    /// Trigger statistics (yaw, thrust) of each simulated agent, in frame order.
    pub fn trigger_stats(&self) -> Vec<(usize, TriggerStats, TriggerStats)> {
        self.agents
            .iter()
            .enumerate()
            .map(|(i, a)| {
                let (yaw, thrust) = self.trigger_stats_of(i);
                (a.id, yaw, thrust)
            })
            .collect()
    }

    /// Trigger statistics (yaw, thrust) of the agent at frame index `i`.
    fn trigger_stats_of(&self, i: usize) -> (TriggerStats, TriggerStats) {
        match self.triggers.get(i / LANES) {
            Some(group) => (*group.yaw.stats(i % LANES), *group.thrust.stats(i % LANES)),
            None => {
                let a = &self.agents[i];
                (*a.yaw_trigger.stats(), *a.thrust_trigger.stats())
            }
        }
    }

    /// Disturbances at t, t + h/2 and t + h: the same for every follower (and for every
    /// leader), so they are evaluated once per step rather than once per agent.
    fn step_disturbances(&self, t: f64) -> StepDisturbances {
        let has_leader = self.agents.first().is_some_and(|a| !a.is_follower);
        StepDisturbances {
            follower: self.disturbance.rk4_samples(t, self.h, true),
            leader: if has_leader {
                self.disturbance.rk4_samples(t, self.h, false)
            } else {
                [ChannelDisturbance::default(); 3]
            },
        }
    }

    /// The threads a run steps the agents on: rayon's current pool's size when stepping in
    /// parallel ([`Parallelism`]), at most the processors the process may run on under
    /// [`Parallelism::Auto`]; else 1.
    pub fn step_threads(&self) -> usize {
        #[cfg(feature = "parallel")]
        {
            // rayon's pool is asked (and made, the first time) only when it may be used.
            match self.parallelism {
                Parallelism::Serial => 1,
                Parallelism::Parallel => rayon::current_num_threads(),
                Parallelism::Auto if self.agents.len() >= PARALLEL_MIN_AGENTS => {
                    rayon::current_num_threads().min(processors())
                }
                Parallelism::Auto => 1,
            }
        }
        #[cfg(not(feature = "parallel"))]
        {
            1
        }
    }

    /// Steps every agent at t_k (commands, triggers, faults into `frames`; states at t_k+1
    /// into `next`). Returns the first issue in (kind, frame index) order, so the outcome is
    /// the serial loop's whatever the thread count.
    fn step_all<F: AgentFold>(
        &mut self,
        clock: &StepClock,
        reference: ReferenceState,
        workers: Option<&mut StepWorkers<'_>>,
        (fold, slots): (&F::Step, &mut [F::Slot]),
    ) -> Option<(usize, Issue)> {
        let t = clock.t;
        let disturbances = self.step_disturbances(t);
        let fault = SharedFault {
            params: &self.fault,
            thrust: self.fault.thrust.onset_profile(t),
            torque: self.fault.torque.onset_profile(t),
        };
        let ctx = StepContext {
            k: clock.step,
            t,
            h: clock.h,
            is_final: clock.is_final,
            reference,
            disturbances,
            fault,
            states: &self.states,
            trig: &self.trig,
            desired_motion: self.desired_motion,
            reference_hints: StepHints {
                course_sin_cos: Some(reference.course.sin_cos()),
                bounds: Some(StepHints::bounds_of(&self.guidance, t)),
            },
            yaw_params: &self.yaw_params,
            thrust_params: &self.thrust_params,
            actuator: &self.actuator,
            limits: &self.limits,
            fast: !self.lanes.is_empty(),
            lane_plants: !self.lanes.is_empty() && self.point_masses,
            kept: self.kept.as_deref(),
        };
        let agents = &mut self.agents;
        let triggers = &mut self.triggers;
        let controllers = &mut self.controllers;
        let memory_len = self.lanes.first().map_or(0, |l| l.memory_len());
        let lanes = &mut self.lanes;
        let lane_memory = &mut self.lane_memory;
        let frames = &mut self.frames;
        let next = &mut self.next;
        let next_trig = &mut self.next_trig;
        let Some(workers) = workers.filter(|w| w.adaptive.parallel()) else {
            let all = Chunk {
                base: 0,
                agents,
                triggers,
                controllers,
                lanes,
                memory: lane_memory,
                memory_len,
                frames,
                next,
                next_trig,
                slots,
            };
            return step::step_chunk::<F>(&ctx, fold, all);
        };
        // Chunks claimed by whichever thread is free: several per thread, so that a thread
        // slowed by another process leaves its share to the others. A multiple of `LANES` agents,
        // so that the fast arithmetic's groups do not straddle two chunks. Eight per thread:
        // against sixteen, 0.97x the time on two threads at 1 000 agents and 0.98x at 10 000
        // in the fast arithmetic, 0.99x beside a busy core, 1.00x in the exact one (21-31
        // pairs; docs/performance.md), each claim being an atomic operation on a line the
        // threads share.
        let chunk = (agents.len() / (8 * workers.threads()))
            .max(agents.len().div_ceil(MAX_PARTS))
            .max(16)
            .next_multiple_of(LANES);
        // Each chunk's first issue in (kind, index) order.
        let mut issues: [Option<(usize, Issue)>; MAX_PARTS] = [None; MAX_PARTS];
        // The arithmetic not in use has no controllers: an empty slice for every chunk.
        let parts = agents
            .chunks_mut(chunk)
            .zip(chunks_or_empty(triggers, chunk / LANES))
            .zip(frames.chunks_mut(chunk))
            .zip(next.chunks_mut(chunk))
            .zip(next_trig.chunks_mut(chunk))
            .zip(chunks_or_empty(controllers, chunk))
            .zip(chunks_or_empty(lanes, chunk / LANES))
            .zip(chunks_or_empty(lane_memory, chunk / LANES * memory_len))
            .zip(chunks_or_empty(slots, chunk))
            .zip(issues.iter_mut())
            .map(|(((((((((a, t), f), n), nt), e), l), m), s), i)| {
                ((a, t), e, (l, m), f, n, nt, s, i)
            });
        Spread::on(workers).parts(parts, |c, ((a, t), e, (l, m), f, n, nt, s, issue)| {
            let part = Chunk {
                base: c * chunk,
                agents: a,
                triggers: t,
                controllers: e,
                lanes: l,
                memory: m,
                memory_len,
                frames: f,
                next: n,
                next_trig: nt,
                slots: s,
            };
            **issue = step::step_chunk::<F>(&ctx, fold, part);
        });
        issues
            .into_iter()
            .flatten()
            .min_by_key(|(i, x)| (x.kind, *i))
    }

    /// The divergence report of an issue found at step k.
    fn divergence(&self, k: u64, idx: usize, issue: Issue) -> Divergence {
        issue.report(k, self.h, self.agents[idx].id, &self.limits)
    }

    /// Runs the scenario to the horizon (or to divergence), calling every observer each step.
    /// In parallel ([`Parallelism`]) the agents are stepped by persistent workers that live for
    /// the run (`workers.rs`).
    pub fn run(&mut self, observers: &mut [&mut dyn Observer]) -> RunStatus {
        self.run_folded(observers, &mut NoFold)
    }

    /// [`Simulation::run`], with `fold`'s per-agent work done inside each step, on each
    /// agent's frame as soon as it is written; its [`AgentFold::end`] is called after the
    /// observers.
    pub fn run_folded<F: AgentFold>(
        &mut self,
        observers: &mut [&mut dyn Observer],
        fold: &mut F,
    ) -> RunStatus {
        self.kept = Watched::kept(observers, &self.agent_ids());
        let threads = self.step_threads();
        if threads > 1 {
            StepWorkers::with(threads, |w| self.run_steps(observers, fold, Some(w)))
        } else {
            self.run_steps(observers, fold, None)
        }
    }

    fn run_steps<F: AgentFold>(
        &mut self,
        observers: &mut [&mut dyn Observer],
        fold: &mut F,
        mut workers: Option<&mut StepWorkers<'_>>,
    ) -> RunStatus {
        for k in 0..=self.n_steps {
            let t = k as f64 * self.h;
            let reference = self.trajectory.at(t);
            // Timed with its observers: the choice of one thread or all holds for both.
            let started = workers.is_some().then(std::time::Instant::now);
            let parallel = workers.as_ref().is_some_and(|w| w.adaptive.parallel());
            let clock = StepClock {
                step: k,
                t,
                h: self.h,
                is_final: k == self.n_steps,
            };
            let (shared, slots) = fold.begin(&clock, self.agents.len());
            debug_assert!(
                slots.is_empty() || slots.len() == self.agents.len(),
                "a fold has one slot per agent or none"
            );
            let issue =
                self.step_all::<F>(&clock, reference, workers.as_deref_mut(), (&shared, slots));
            let bad_command = issue.filter(|(_, x)| x.kind == issue::IssueKind::Command);
            let frame = Frame {
                step: k,
                t,
                h: self.h,
                is_final: clock.is_final || bad_command.is_some(),
                reference,
                agents: &self.frames,
                spread: match workers.as_deref() {
                    Some(w) if parallel => Spread::on(w),
                    _ => Spread::SERIAL,
                },
            };
            for o in observers.iter_mut() {
                o.observe(&frame);
            }
            fold.end(&frame);
            if let (Some(w), Some(started)) = (workers.as_deref_mut(), started) {
                w.adaptive.record(parallel, started.elapsed().as_secs_f64());
            }
            if let Some((idx, x)) = issue {
                return RunStatus::Diverged(self.divergence(k, idx, x));
            }
            if k == self.n_steps {
                break;
            }
            std::mem::swap(&mut self.states, &mut self.next);
            std::mem::swap(&mut self.trig, &mut self.next_trig);
        }
        RunStatus::Completed
    }
}

/// `v` in chunks of `size`, then empty slices for ever (the controllers of the arithmetic not
/// in use, zipped with the agents' chunks).
fn chunks_or_empty<T>(v: &mut [T], size: usize) -> impl Iterator<Item = &mut [T]> {
    v.chunks_mut(size.max(1))
        .map(Some)
        .chain(core::iter::repeat_with(|| None))
        .map(Option::unwrap_or_default)
}
