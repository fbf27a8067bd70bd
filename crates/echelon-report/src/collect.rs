//! An in-memory observer that keeps the time series the figures and the claim checks need.
//!
//! Continuous signals are kept every `every`-th step (the final step always); event instants
//! are kept at every step whatever the decimation, so event statistics stay exact.

use echelon_sim::engine::{AgentFrame, Frame, Observer};

/// Time series of one simulated agent.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AgentSeries {
    /// Vertex id: 0 is the leader, 1..=n the followers.
    pub id: usize,
    /// Sample times \[s\].
    pub t: Vec<f64>,
    /// Position x \[m\].
    pub x: Vec<f64>,
    /// Position y \[m\].
    pub y: Vec<f64>,
    /// Desired point x_d \[m\].
    pub x_d: Vec<f64>,
    /// Desired point y_d \[m\].
    pub y_d: Vec<f64>,
    /// Along-track error e_x \[m\].
    pub e_x: Vec<f64>,
    /// Cross-track error e_y \[m\].
    pub e_y: Vec<f64>,
    /// Bound b_x(t) the controller used \[m\].
    pub b_x: Vec<f64>,
    /// Bound b_y(t) the controller used \[m\].
    pub b_y: Vec<f64>,
    /// Speed u \[m/s\].
    pub u: Vec<f64>,
    /// Yaw rate r \[rad/s\] (for a fixed-wing agent the aircraft's planar yaw rate −ψ̇_e).
    pub r: Vec<f64>,
    /// Desired speed u_d from the guidance \[m/s\].
    pub u_d: Vec<f64>,
    /// Speed of the desired point U_ij,d (the leader's speed) \[m/s\].
    pub speed_d: Vec<f64>,
    /// Heading ψ \[rad\].
    pub psi: Vec<f64>,
    /// Desired heading ψ_d from the guidance \[rad\].
    pub psi_d: Vec<f64>,
    /// Course of the desired point ψ_ij,d (the leader's course) \[rad\].
    pub course: Vec<f64>,
    /// Yaw-rate loop disturbance estimate d̂_r \[rad/s²\].
    pub d_hat_r: Vec<f64>,
    /// Yaw-rate loop network output Â_rᵀS_r \[rad/s²\].
    pub nn_r: Vec<f64>,
    /// Speed loop disturbance estimate d̂_u \[m/s²\].
    pub d_hat_u: Vec<f64>,
    /// Speed loop network output Â_uᵀS_u \[m/s²\].
    pub nn_u: Vec<f64>,
    /// True lumped disturbance ϑ_τ on ṙ \[rad/s²\].
    pub lumped_torque: Vec<f64>,
    /// True lumped disturbance ϑ_T on u̇ \[m/s²\].
    pub lumped_thrust: Vec<f64>,
    /// Applied thrust T (after trigger hold and fault) \[m/s²\].
    pub thrust: Vec<f64>,
    /// Applied yaw moment τ (after trigger hold and fault) \[rad/s²\].
    pub torque: Vec<f64>,
    /// Continuous thrust command T_d \[m/s²\].
    pub thrust_d: Vec<f64>,
    /// Continuous yaw-moment command τ_d \[rad/s²\].
    pub torque_d: Vec<f64>,
    /// Whether the yaw-moment ("heading") channel fired at the sample step.
    pub yaw_event: Vec<bool>,
    /// Whether the thrust ("velocity") channel fired at the sample step.
    pub thrust_event: Vec<bool>,
    /// Every yaw-moment event instant \[s\], at full rate.
    pub yaw_event_times: Vec<f64>,
    /// Every thrust event instant \[s\], at full rate.
    pub thrust_event_times: Vec<f64>,
}

impl AgentSeries {
    fn push(&mut self, t: f64, a: &AgentFrame) {
        let g = &a.control.guidance;
        self.t.push(t);
        self.x.push(a.state.x);
        self.y.push(a.state.y);
        self.x_d.push(a.target.x);
        self.y_d.push(a.target.y);
        self.e_x.push(g.e_x);
        self.e_y.push(g.e_y);
        self.b_x.push(g.b_x);
        self.b_y.push(g.b_y);
        self.u.push(a.state.u);
        self.r.push(a.state.r);
        self.u_d.push(g.u_d);
        self.speed_d.push(a.target.speed);
        self.psi.push(a.state.psi);
        self.psi_d.push(a.control.psi_d);
        self.course.push(a.target.course);
        self.d_hat_r.push(a.control.yaw.disturbance_estimate);
        self.nn_r.push(a.control.yaw.network_output);
        self.d_hat_u.push(a.control.speed.disturbance_estimate);
        self.nn_u.push(a.control.speed.network_output);
        self.lumped_torque.push(a.lumped.torque);
        self.lumped_thrust.push(a.lumped.thrust);
        self.thrust.push(a.applied.thrust);
        self.torque.push(a.applied.torque);
        self.thrust_d.push(a.control.speed.command);
        self.torque_d.push(a.control.yaw.command);
        self.yaw_event.push(a.yaw.fired);
        self.thrust_event.push(a.thrust.fired);
    }

    /// Number of kept samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether no sample was kept.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Total estimate of the yaw channel's lumped disturbance, d̂_r + Â_rᵀS_r.
    pub fn torque_estimate(&self) -> Vec<f64> {
        self.d_hat_r
            .iter()
            .zip(&self.nn_r)
            .map(|(a, b)| a + b)
            .collect()
    }

    /// Total estimate of the thrust channel's lumped disturbance, d̂_u + Â_uᵀS_u.
    pub fn thrust_estimate(&self) -> Vec<f64> {
        self.d_hat_u
            .iter()
            .zip(&self.nn_u)
            .map(|(a, b)| a + b)
            .collect()
    }
}

/// The reference (virtual leader) at the kept samples.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReferenceSeries {
    /// Sample times \[s\].
    pub t: Vec<f64>,
    /// x_0 \[m\].
    pub x: Vec<f64>,
    /// y_0 \[m\].
    pub y: Vec<f64>,
    /// Course ψ_0 \[rad\].
    pub course: Vec<f64>,
    /// Speed V_0 \[m/s\].
    pub speed: Vec<f64>,
}

/// Everything a run showed the collector.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Collected {
    /// Step h \[s\].
    pub h: f64,
    /// Steps that drove the plant (the final, record-only step excluded).
    pub driving_steps: u64,
    /// The reference trajectory.
    pub reference: ReferenceSeries,
    /// Every simulated agent, in frame order (leader first when it is simulated).
    pub agents: Vec<AgentSeries>,
}

impl Collected {
    /// The followers (vertex id ≥ 1).
    pub fn followers(&self) -> impl Iterator<Item = &AgentSeries> {
        self.agents.iter().filter(|a| a.id != 0)
    }
}

/// Observer that keeps [`Collected`] in memory.
#[derive(Debug, Clone)]
pub struct SeriesCollector {
    every: u64,
    data: Collected,
}

impl SeriesCollector {
    /// Keeps every `every`-th step (0 is read as 1); the final step is always kept.
    pub fn new(every: u64) -> Self {
        Self {
            every: every.max(1),
            data: Collected::default(),
        }
    }

    /// What has been collected so far.
    pub fn data(&self) -> &Collected {
        &self.data
    }

    /// Ends collection and returns the data.
    pub fn into_data(self) -> Collected {
        self.data
    }
}

impl Observer for SeriesCollector {
    fn observe(&mut self, frame: &Frame<'_>) {
        let d = &mut self.data;
        if d.agents.is_empty() {
            d.h = frame.h;
            d.agents = frame
                .agents
                .iter()
                .map(|a| AgentSeries {
                    id: a.id,
                    ..Default::default()
                })
                .collect();
        }
        if !frame.is_final {
            d.driving_steps += 1;
            for (series, a) in d.agents.iter_mut().zip(frame.agents) {
                if a.yaw.fired {
                    series.yaw_event_times.push(frame.t);
                }
                if a.thrust.fired {
                    series.thrust_event_times.push(frame.t);
                }
            }
        }
        if !frame.step.is_multiple_of(self.every) && !frame.is_final {
            return;
        }
        let r = &frame.reference;
        d.reference.t.push(frame.t);
        d.reference.x.push(r.x);
        d.reference.y.push(r.y);
        d.reference.course.push(r.course);
        d.reference.speed.push(r.speed);
        for (series, a) in d.agents.iter_mut().zip(frame.agents) {
            series.push(frame.t, a);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_scenario::scenario::Scenario;
    use echelon_sim::engine::Simulation;
    use echelon_sim::metrics::MetricsObserver;

    fn short_paper(horizon: f64) -> Scenario {
        let mut s = Scenario::paper();
        s.time.horizon = horizon;
        s
    }

    #[test]
    fn decimation_keeps_exact_events_and_the_final_step() {
        let scenario = short_paper(5.0);
        let mut full = SeriesCollector::new(1);
        let mut thin = SeriesCollector::new(7);
        let mut metrics = MetricsObserver::new(&scenario);
        let mut sim = Simulation::new(&scenario.clone().validated().unwrap()).unwrap();
        let status = sim.run(&mut [&mut full, &mut thin, &mut metrics]);
        let summary = metrics.summary(&scenario, &status, &sim.trigger_stats());
        let (full, thin) = (full.into_data(), thin.into_data());
        assert_eq!(full.driving_steps, 500);
        assert_eq!(full.reference.t.len(), 501);
        // Steps 0, 7, …, 497 and the final step 500.
        assert_eq!(thin.reference.t.len(), 72 + 1);
        assert!((thin.reference.t.last().unwrap() - 5.0).abs() < 1e-12);
        for (f, th) in full.followers().zip(thin.followers()) {
            assert_eq!(f.yaw_event_times, th.yaw_event_times);
            assert_eq!(f.thrust_event_times, th.thrust_event_times);
            let n_flags = f.yaw_event.iter().filter(|&&e| e).count();
            assert_eq!(n_flags, f.yaw_event_times.len());
            // Decimated samples are the full-rate samples at the kept steps.
            for (i, &t) in th.t.iter().enumerate() {
                let k = (t / full.h).round() as usize;
                assert_eq!(th.e_y[i], f.e_y[k]);
                assert_eq!(th.thrust[i], f.thrust[k]);
            }
            let s = summary.agents.iter().find(|a| a.id == f.id).unwrap();
            assert_eq!(s.events.heading.count as usize, f.yaw_event_times.len());
            assert_eq!(s.events.velocity.count as usize, f.thrust_event_times.len());
        }
    }

    #[test]
    fn estimates_are_the_sum_of_estimator_and_network() {
        let scenario = short_paper(2.0);
        let mut c = SeriesCollector::new(1);
        Simulation::new(&scenario.clone().validated().unwrap())
            .unwrap()
            .run(&mut [&mut c]);
        let d = c.into_data();
        let a = d.followers().next().unwrap();
        let est = a.torque_estimate();
        assert_eq!(est.len(), a.len());
        for ((e, d), n) in est.iter().zip(&a.d_hat_r).zip(&a.nn_r) {
            assert_eq!(*e, d + n);
        }
        // The network learns during the transient, so its output is not identically zero.
        assert!(a.nn_r.iter().any(|v| v.abs() > 1e-6));
    }
}
