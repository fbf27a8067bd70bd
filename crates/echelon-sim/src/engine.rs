//! The fixed-step engine (§15.5): reference → controllers → triggers → faults → plants, with
//! observers watching every step. It knows nothing about files.
//!
//! Every agent reads the swarm's states at t_k and writes only its own frame and next state,
//! so the result does not depend on the order in which agents are stepped.

use crate::disturbance::DisturbanceParams;
use crate::fault::FaultParams;
use crate::plant::{rk4_step, ChannelDisturbance, PlantInput, PointMassState};
use crate::reference::{ReferenceState, Trajectory};
use crate::scenario::{ActuatorLimits, ControllerSpec, DivergenceLimits, LeaderMode, Scenario};
use crate::ConfigError;
use echelon_control::baseline::FixedTimeSmcController;
use echelon_control::controller::{ControlInput, ControlOutput, FormationController};
use echelon_control::guidance::{PlanarPose, TargetPoint};
use echelon_control::proposed::ProposedController;
use echelon_control::trigger::{EventTrigger, TriggerDecision, TriggerParams, TriggerStats};
use serde::Serialize;

/// The true lumped disturbance ϑ = (applied − held) + d acting on each input channel (§4.1).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LumpedDisturbance {
    /// ϑ_T = ΔT + d_u (+ v_id) [m/s²].
    pub thrust: f64,
    /// ϑ_τ = Δτ + d_r (+ ψ_id) [rad/s²].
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
}

/// The swarm at one step, as observers see it.
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// Step index k.
    pub step: u64,
    /// Time t_k = k·h [s].
    pub t: f64,
    /// Step length h [s].
    pub h: f64,
    /// Whether this is the final step k = N (recorded, not integrated).
    pub is_final: bool,
    /// The reference at t_k.
    pub reference: ReferenceState,
    /// Every simulated agent, leader first when it is simulated, then followers by id.
    pub agents: &'a [AgentFrame],
}

/// Something that watches the run: a recorder, metrics, a progress bar. It changes nothing.
pub trait Observer {
    /// Called once per step, after all agents have computed their inputs and before the
    /// plants are integrated.
    fn observe(&mut self, frame: &Frame<'_>);
}

/// Where and why a run stopped early.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Divergence {
    /// Time of the offending value [s].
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

/// Disturbance samples of one step for the RK4 stages (t, t + h/2, t + h).
struct StepDisturbances {
    follower: [ChannelDisturbance; 3],
    leader: [ChannelDisturbance; 3],
}

impl StepDisturbances {
    fn for_agent(&self, is_follower: bool) -> &[ChannelDisturbance; 3] {
        if is_follower {
            &self.follower
        } else {
            &self.leader
        }
    }
}

/// Whose state gives an agent's desired point.
#[derive(Debug, Clone, Copy, PartialEq)]
enum TargetSource {
    /// The reference trajectory itself (virtual leader, or the controlled leader's own target).
    Reference,
    /// Another simulated agent, by index into `agents`.
    Agent(usize),
}

struct Agent {
    id: usize,
    is_follower: bool,
    state: PointMassState,
    controller: Box<dyn FormationController>,
    yaw_trigger: EventTrigger,
    thrust_trigger: EventTrigger,
    fault: Option<FaultParams>,
    source: TargetSource,
    offset: [f64; 2],
}

/// One run of a scenario.
pub struct Simulation {
    h: f64,
    n_steps: u64,
    trajectory: Trajectory,
    yaw_params: TriggerParams,
    thrust_params: TriggerParams,
    disturbance: DisturbanceParams,
    actuator: ActuatorLimits,
    limits: DivergenceLimits,
    agents: Vec<Agent>,
    frames: Vec<AgentFrame>,
}

fn build_controller(spec: &ControllerSpec) -> Box<dyn FormationController> {
    match spec {
        // Time triggering is the proposed law with every-step actuator updates: the policy is
        // applied to the triggers (`Scenario::effective_trigger`), not to the law.
        ControllerSpec::Proposed(p) | ControllerSpec::TimeTriggered(p) => {
            Box::new(ProposedController::new(p))
        }
        ControllerSpec::FixedTimeSmc(b) => Box::new(FixedTimeSmcController::new(b)),
    }
}

fn saturate(v: f64, limit: Option<f64>) -> f64 {
    match limit {
        Some(m) => v.clamp(-m, m),
        None => v,
    }
}

/// Desired point from the tracked vertex's motion and the offset (§7.1).
fn target_from_reference(r: &ReferenceState, offset: [f64; 2]) -> TargetPoint {
    TargetPoint {
        x: r.x + offset[0],
        y: r.y + offset[1],
        course: r.course,
        course_rate: r.course_rate,
        speed: r.speed,
    }
}

fn target_from_agent(s: &PointMassState, offset: [f64; 2]) -> TargetPoint {
    TargetPoint {
        x: s.x + offset[0],
        y: s.y + offset[1],
        course: s.psi,
        course_rate: s.r,
        speed: s.u,
    }
}

impl Simulation {
    /// Builds the agents of a scenario; the scenario is validated first.
    pub fn new(scenario: &Scenario) -> Result<Self, ConfigError> {
        scenario.validate()?;
        let followers = scenario.formation.followers();
        let controlled_leader = scenario.leader.mode == LeaderMode::Controlled;
        let mut agents = Vec::with_capacity(followers.len() + 1);
        if controlled_leader {
            let r0 = scenario.leader.trajectory.at(0.0);
            agents.push(Agent {
                id: 0,
                is_follower: false,
                state: PointMassState {
                    x: r0.x,
                    y: r0.y,
                    psi: r0.course,
                    u: r0.speed,
                    r: 0.0,
                },
                controller: build_controller(&scenario.controller),
                yaw_trigger: EventTrigger::default(),
                thrust_trigger: EventTrigger::default(),
                fault: None,
                source: TargetSource::Reference,
                offset: [0.0, 0.0],
            });
        }
        let index_of_vertex = |v: usize| if controlled_leader { v } else { v - 1 };
        for (k, f) in followers.iter().enumerate() {
            let source = if f.neighbour == 0 && !controlled_leader {
                TargetSource::Reference
            } else {
                TargetSource::Agent(index_of_vertex(f.neighbour))
            };
            agents.push(Agent {
                id: k + 1,
                is_follower: true,
                state: f.initial,
                controller: build_controller(&scenario.controller),
                yaw_trigger: EventTrigger::default(),
                thrust_trigger: EventTrigger::default(),
                fault: Some(f.fault.clone().unwrap_or_else(|| scenario.fault.clone())),
                source,
                offset: f.offset,
            });
        }
        let frames = vec![AgentFrame::default(); agents.len()];
        Ok(Self {
            h: scenario.time.h,
            n_steps: scenario.time.steps(),
            trajectory: scenario.leader.trajectory.clone(),
            yaw_params: scenario.effective_trigger().yaw,
            thrust_params: scenario.effective_trigger().thrust,
            disturbance: scenario.disturbance.clone(),
            actuator: scenario.actuator,
            limits: scenario.divergence,
            agents,
            frames,
        })
    }

    /// Number of steps N.
    pub fn steps(&self) -> u64 {
        self.n_steps
    }

    /// Step length h [s].
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Vertex ids of the simulated agents, in frame order.
    pub fn agent_ids(&self) -> Vec<usize> {
        self.agents.iter().map(|a| a.id).collect()
    }

    /// Trigger statistics (yaw, thrust) of each simulated agent, in frame order.
    pub fn trigger_stats(&self) -> Vec<(usize, TriggerStats, TriggerStats)> {
        self.agents
            .iter()
            .map(|a| (a.id, *a.yaw_trigger.stats(), *a.thrust_trigger.stats()))
            .collect()
    }

    /// Computes every agent's inputs at step k (§15.5 step 2, 4) into `frames`.
    /// Returns a divergence if a command is not finite.
    fn compute_inputs(
        &mut self,
        k: u64,
        t: f64,
        reference: &ReferenceState,
        disturbances: &StepDisturbances,
    ) -> Option<Divergence> {
        let h = self.h;
        let is_final = k == self.n_steps;
        let mut diverged = None;
        for idx in 0..self.agents.len() {
            let target = {
                let agent = &self.agents[idx];
                match agent.source {
                    TargetSource::Reference => target_from_reference(reference, agent.offset),
                    TargetSource::Agent(j) => {
                        target_from_agent(&self.agents[j].state, agent.offset)
                    }
                }
            };
            let agent = &mut self.agents[idx];
            let s = agent.state;
            let input = ControlInput {
                t,
                pose: PlanarPose {
                    x: s.x,
                    y: s.y,
                    psi: s.psi,
                    u: s.u,
                },
                yaw_rate: s.r,
                target,
            };
            let control = agent.controller.step(&input, h);
            for (signal, value) in [
                ("tau_d", control.yaw.command),
                ("thrust_d", control.speed.command),
            ] {
                if !value.is_finite() && diverged.is_none() {
                    diverged = Some(Divergence {
                        t,
                        step: k,
                        agent: agent.id,
                        signal: signal.into(),
                        value,
                        reason: format!("the controller's {signal} is not finite"),
                    });
                }
            }
            // The final step is recorded but drives nothing: no trigger sample (§11.5, N samples).
            let (yaw, thrust) = if is_final {
                let hold = |trig: &EventTrigger| TriggerDecision {
                    held: trig.held(),
                    fired: false,
                    threshold: f64::NAN,
                };
                (hold(&agent.yaw_trigger), hold(&agent.thrust_trigger))
            } else {
                (
                    agent
                        .yaw_trigger
                        .sample(&self.yaw_params, k, control.yaw.command),
                    agent
                        .thrust_trigger
                        .sample(&self.thrust_params, k, control.speed.command),
                )
            };
            let (thrust_out, torque_out) = match &agent.fault {
                Some(f) => (f.thrust.apply(thrust.held, t), f.torque.apply(yaw.held, t)),
                None => (thrust.held, yaw.held),
            };
            let applied = PlantInput {
                thrust: saturate(thrust_out, self.actuator.thrust_max),
                torque: saturate(torque_out, self.actuator.torque_max),
            };
            let disturbance = disturbances.for_agent(agent.is_follower)[0];
            let lumped = LumpedDisturbance {
                thrust: applied.thrust - thrust.held + disturbance.u,
                torque: applied.torque - yaw.held + disturbance.r,
            };
            self.frames[idx] = AgentFrame {
                id: agent.id,
                state: s,
                target,
                control,
                yaw,
                thrust,
                applied,
                disturbance,
                lumped,
            };
        }
        diverged
    }

    /// Integrates every plant over [t_k, t_k + h] (§15.5 step 5) and checks for runaway.
    fn integrate(&mut self, k: u64, disturbances: &StepDisturbances) -> Option<Divergence> {
        let h = self.h;
        let mut diverged = None;
        for (agent, frame) in self.agents.iter_mut().zip(&self.frames) {
            let samples = disturbances.for_agent(agent.is_follower);
            agent.state = rk4_step(&agent.state, &frame.applied, samples, h);
            if diverged.is_some() {
                continue;
            }
            let s = &agent.state;
            let e = frame.control.guidance;
            let check = if let Some(name) = s.first_non_finite() {
                Some((name, f64::NAN, "is not finite".to_string()))
            } else if s.u.abs() > self.limits.max_speed {
                Some((
                    "u",
                    s.u,
                    format!("exceeds divergence.max_speed = {}", self.limits.max_speed),
                ))
            } else if s.r.abs() > self.limits.max_yaw_rate {
                Some((
                    "r",
                    s.r,
                    format!(
                        "exceeds divergence.max_yaw_rate = {}",
                        self.limits.max_yaw_rate
                    ),
                ))
            } else if e.e_x.abs().max(e.e_y.abs()) > self.limits.max_position_error {
                Some((
                    "position_error",
                    e.e_x.abs().max(e.e_y.abs()),
                    format!(
                        "exceeds divergence.max_position_error = {}",
                        self.limits.max_position_error
                    ),
                ))
            } else {
                None
            };
            if let Some((signal, value, why)) = check {
                diverged = Some(Divergence {
                    t: (k + 1) as f64 * h,
                    step: k + 1,
                    agent: agent.id,
                    signal: signal.into(),
                    value,
                    reason: format!("{signal} {why}"),
                });
            }
        }
        diverged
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

    /// Runs the scenario to the horizon (or to divergence), calling every observer each step.
    pub fn run(&mut self, observers: &mut [&mut dyn Observer]) -> RunStatus {
        for k in 0..=self.n_steps {
            let t = k as f64 * self.h;
            let reference = self.trajectory.at(t);
            let disturbances = self.step_disturbances(t);
            let bad_command = self.compute_inputs(k, t, &reference, &disturbances);
            let frame = Frame {
                step: k,
                t,
                h: self.h,
                is_final: k == self.n_steps || bad_command.is_some(),
                reference,
                agents: &self.frames,
            };
            for o in observers.iter_mut() {
                o.observe(&frame);
            }
            if let Some(d) = bad_command {
                return RunStatus::Diverged(d);
            }
            if k == self.n_steps {
                break;
            }
            if let Some(d) = self.integrate(k, &disturbances) {
                return RunStatus::Diverged(d);
            }
        }
        RunStatus::Completed
    }
}
