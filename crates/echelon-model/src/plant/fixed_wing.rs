//! The 6-DOF fixed-wing plant (issue #7): any formation controller flies the Aerosonde of
//! `echelon-sixdof` through its successive-loop-closure autopilot.
//!
//! Frames (docs/architecture.md, "6-DOF plant"). The aircraft lives in NED (x north, y east,
//! h up) with the course χ clockwise from north. The formation loop is planar with ψ
//! counter-clockwise from +x (ẋ = u cos ψ, ẏ = u sin ψ). The planar view of an aircraft is
//!
//! ```text
//! x = p_north,  y = −p_east,  ψ = −χ (unwrapped),  u = V_g,  r = −ψ̇_e
//! ```
//!
//! with χ the course over ground, V_g the horizontal ground speed (so ẋ = u cos ψ, ẏ = u sin ψ
//! hold for the aircraft too, in any wind) and ψ̇_e = (q sin φ + r cos φ)/cos θ the Euler yaw
//! rate (in calm air and coordinated flight the course rate). So the planar frame is x north, y west, and a right (clockwise) turn of the
//! aircraft is a negative planar yaw rate.
//!
//! Commands. The held, faulted applied inputs T, τ and the matched disturbances d_u, d_r, d_ψ
//! drive a *virtual point mass* exactly as the point-mass plant would receive them (the same
//! RK4 with the same samples); its speed, yaw rate and heading become the autopilot's
//! set-points:
//!
//! ```text
//! V_c ← V_c + ∫(T + d_u),   clamped to [speed_min, speed_max]  (a ground speed)
//! V_a,c = |V_c (cos χ_c, sin χ_c) − w_h|, clamped likewise       → Setpoints.airspeed
//! r_c ← r_c + ∫(τ + d_r),   r̄_c = r_c clamped to |r̄_c| ≤ g tan(bank_limit)/V_c
//! ψ_c ← ψ_c + ∫(r̄_c + d_ψ), χ_c = −ψ_c                                → Setpoints.course
//! φ_ff = atan(V_a (−r̄_c) / g)                                         → Setpoints.roll_feedforward
//! h_c  = altitude (constant)                                         → Setpoints.altitude
//! ```
//!
//! r_c itself is not clamped (the controller's rate loop must not wind up); the course moves
//! at the clamped rate and the feed-forward uses the clamped rate.
//!
//! The event trigger and the actuator fault therefore act where they act on the point-mass
//! model (on T and τ, before the plant). By default ([`RateFeedback::ReferenceModel`]) the
//! controller measures the aircraft's position and the virtual point mass's u, ψ, r: its inner
//! loops run on the reference model the autopilot follows and the formation loop closes on the
//! aircraft; in turbulence `measured_speed` closes the speed loop on the aircraft's ground
//! speed as well (docs/deviations.md, "6-DOF plant").

use crate::plant::{ChannelDisturbance, Plant, PlantFleet, PlantInput, PlantModel, PointMassState};
use crate::random::{SplitMix64, STREAM_TURBULENCE};
use crate::reference::Trajectory;
use echelon_control::config::require_positive;
use echelon_control::config::ConfigError;
use echelon_control::envelope::Envelope;
use echelon_control::math::wrap_angle_half_open;
use echelon_sixdof::autopilot::AutopilotOutput;
use echelon_sixdof::state::Observation;
pub use echelon_sixdof::DrydenParams;
use echelon_sixdof::{trim, Aircraft, Airframe, Autopilot, AutopilotParams, Setpoints, State};
use echelon_sixdof::{DrydenGust, TrimRequest, Wind};
use serde::{Deserialize, Serialize};

/// Where the formation controller's speed and yaw-rate measurements come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RateFeedback {
    /// u = V_c and r = r_c of the virtual point mass: the speed and yaw-rate loops close on
    /// the integrators they command, the guidance and heading loop on the aircraft's position
    /// and course. Flies as well as the default once the envelope is held (docs/results.md).
    Commanded,
    /// u, ψ and r of the virtual point mass, the position of the aircraft (default): the
    /// controller's inner loops run on the reference model the autopilot follows, and the
    /// formation (guidance) loop closes on where the aircraft really is. Fewest events and
    /// least effort in calm air and steady wind, but blind to what gusts do to the ground
    /// speed: light turbulence pushes the followers out of their bounds.
    #[default]
    ReferenceModel,
    /// u = V_g of the aircraft, ψ and r of the virtual point mass: the speed loop closes on
    /// the aircraft's ground speed (and so rejects what gusts do to it), the heading and
    /// yaw-rate loops on the reference model (the autopilot's course lag would destabilise
    /// them, see `Measured`). The choice for turbulence; in calm air it costs about three
    /// times the thrust events of `reference_model` (docs/results.md).
    MeasuredSpeed,
    /// u = V_g and r = −ψ̇_e of the aircraft: every loop closes on the aircraft. With the
    /// paper's heading adaptation gain k_ψ1 = 10 the heading loop oscillates against the
    /// autopilot's course lag; k_ψ1 = 1 flies a formation started near its slots.
    Measured,
}

/// Options of the fixed-wing plant (`\[plant\] type = "fixed_wing"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FixedWingParams {
    /// Constant altitude command h_c \[m\] (default 100); every aircraft starts level there.
    pub altitude: f64,
    /// Lowest speed \[m/s\] (default 18): of the reference model's ground speed V_c, of the
    /// airspeed set-point, and of the law's u_d. With wind the ground speeds the aircraft can
    /// really fly depend on the course: the reference model and the law's envelope use the
    /// ground speeds this airspeed range gives along it ([`Envelope::ground_speed_range`]).
    pub speed_min: f64,
    /// Highest speed \[m/s\] (default 35), applied as `speed_min` is.
    pub speed_max: f64,
    /// Lowest initial speed \[m/s\] (default 20): an aircraft starts at its follower's ground
    /// speed clamped to \[initial_speed_min, speed_max\] (Table 1's 1 m/s is far below the
    /// Aerosonde's stall speed), trimmed at the airspeed the wind triangle gives for it,
    /// clamped to the same range.
    pub initial_speed_min: f64,
    /// Bank limit of the yaw-rate set-point, |r_c| ≤ g tan(bank_limit)/V_c \[rad\]
    /// (default 30°, the autopilot's roll limit).
    pub bank_limit: f64,
    /// Speed, heading and yaw-rate measurements of the controller: `reference_model`
    /// (default), `measured_speed` (for turbulence), `commanded` or `measured` (see
    /// [`RateFeedback`]).
    pub rate_feedback: RateFeedback,
    /// Steady wind w_s in NED \[m/s\] (the velocity of the air; default calm). The autopilot
    /// holds airspeed and course over ground, so a wind is a disturbance of the formation loop
    /// the guidance has to reject; its horizontal part must stay below `speed_min`.
    pub wind: [f64; 3],
    /// Dryden turbulence (`[plant.turbulence]`; absent: none). Every field left out takes
    /// the light low-altitude value of [`DrydenParams::LIGHT_LOW_ALTITUDE`]; the gusts add to
    /// `wind` in body axes.
    pub turbulence: Option<DrydenParams>,
    /// Seed of the turbulence noise (default 0): agent k draws from its own stream of
    /// (seed, k), so results do not depend on the thread count or on the other agents.
    pub turbulence_seed: u64,
    /// Hold the controller's virtual commands inside this aircraft's envelope (default true):
    /// `[controller.envelope]` is tightened to [`FixedWingParams::envelope`]
    /// (`echelon_scenario::scenario::Scenario::flown_controller`). `false` flies the law with
    /// `[controller.envelope]` alone, unlimited when that is empty (its heading estimate then
    /// winds up on the paper's start; docs/results.md).
    pub command_envelope: bool,
    /// The aircraft every agent flies: `airframe = "aerosonde"` (the built-in, default), the
    /// path of an airframe file (relative to the scenario file's directory), or the parameters
    /// inline as `\[plant.airframe\]` ([`AirframeChoice`]). Loading a scenario loads a named
    /// airframe, and a saved scenario holds the parameters inline, so it repeats its run even
    /// if the file changes. The engine builds the aircraft from it ([`aircraft`]).
    pub airframe: AirframeChoice,
}

impl Default for FixedWingParams {
    fn default() -> Self {
        Self {
            altitude: 100.0,
            speed_min: 18.0,
            speed_max: 35.0,
            initial_speed_min: 20.0,
            bank_limit: 30f64.to_radians(),
            rate_feedback: RateFeedback::ReferenceModel,
            wind: [0.0; 3],
            turbulence: None,
            turbulence_seed: 0,
            command_envelope: true,
            airframe: AirframeChoice::Loaded(Airframe::aerosonde()),
        }
    }
}

/// The airframe of a fixed-wing plant as a scenario gives it (`\[plant\] airframe`).
///
/// Deserialised as written: a string is the name of a built-in airframe or the path of an
/// airframe file, held [`AirframeChoice::Named`] until the scenario loader reads it
/// (`echelon_scenario::airframe`, relative to the scenario file's directory); a table is the
/// parameter set itself. A loaded airframe is written back inline, every parameter, so a saved
/// scenario repeats its run even if the file is later edited, moved or deleted.
// One per scenario: the size difference of the variants costs nothing worth a box.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum AirframeChoice {
    /// A built-in name or a file path, not yet read.
    Named(String),
    /// The parameters.
    Loaded(Airframe),
}

impl AirframeChoice {
    /// The parameters, once loaded; a name that was never loaded is an error at `airframe`.
    pub fn loaded(&self) -> Result<&Airframe, ConfigError> {
        match self {
            AirframeChoice::Loaded(a) => Ok(a),
            AirframeChoice::Named(name) => Err(ConfigError::new(
                "airframe",
                format!("the airframe `{name}` was named but never loaded (load scenarios through echelon_scenario)"),
            )),
        }
    }
}

impl Serialize for AirframeChoice {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            AirframeChoice::Named(name) => serializer.serialize_str(name),
            AirframeChoice::Loaded(a) => a.serialize(serializer),
        }
    }
}

impl<'de> Deserialize<'de> for AirframeChoice {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct ChoiceVisitor;
        impl<'de> serde::de::Visitor<'de> for ChoiceVisitor {
            type Value = AirframeChoice;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(
                    "the name of a built-in airframe (`aerosonde`), the path of an airframe file, or a table of airframe parameters",
                )
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<AirframeChoice, E> {
                Ok(AirframeChoice::Named(v.to_string()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<AirframeChoice, A::Error> {
                Airframe::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(AirframeChoice::Loaded)
            }
        }
        deserializer.deserialize_any(ChoiceVisitor)
    }
}

/// Largest scenario step the fixed-wing plant accepts \[s\]: the autopilot runs once per step
/// and was designed for T_s = 0.01 s (roll bandwidth 20 rad/s).
pub const MAX_STEP: f64 = 0.02;

impl FixedWingParams {
    /// What the aircraft can fly, as limits on the controller's virtual commands: lateral
    /// acceleration g·tan(bank_limit) (the course-rate limit of [`FixedWing::step`]) and
    /// speeds \[speed_min, speed_max\] (the airspeed set-point's clamp), for gravity `g`.
    pub fn envelope(&self, g: f64) -> Envelope {
        Envelope {
            lateral_accel_max: Some(g * self.bank_limit.tan()),
            yaw_rate_max: None,
            speed_min: Some(self.speed_min),
            speed_max: Some(self.speed_max),
            // Planar x = north, y = west.
            wind: (self.wind[0] != 0.0 || self.wind[1] != 0.0)
                .then_some([self.wind[0], -self.wind[1]]),
        }
    }

    /// [`FixedWingParams::envelope`] under the airframe's own gravity; an error if the
    /// airframe is only named, not loaded.
    pub fn airframe_envelope(&self) -> Result<Envelope, ConfigError> {
        Ok(self.envelope(self.airframe.loaded()?.environment.gravity))
    }

    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.turbulence_seed > i64::MAX as u64 {
            return Err(ConfigError::new(
                "turbulence_seed",
                format!(
                    "must be at most {} (a TOML integer), so that the scenario can be saved (got {})",
                    i64::MAX,
                    self.turbulence_seed
                ),
            ));
        }
        require_positive("altitude", self.altitude)?;
        require_positive("speed_min", self.speed_min)?;
        require_positive("speed_max", self.speed_max)?;
        require_positive("initial_speed_min", self.initial_speed_min)?;
        require_positive("bank_limit", self.bank_limit)?;
        if self.speed_max <= self.speed_min {
            return Err(ConfigError::new(
                "speed_max",
                format!(
                    "must exceed speed_min = {} (got {})",
                    self.speed_min, self.speed_max
                ),
            ));
        }
        if self.initial_speed_min > self.speed_max {
            return Err(ConfigError::new(
                "initial_speed_min",
                format!(
                    "must not exceed speed_max = {} (got {})",
                    self.speed_max, self.initial_speed_min
                ),
            ));
        }
        let airframe = self.airframe.loaded()?;
        require_positive("airframe.environment.gravity", airframe.environment.gravity)?;
        if let Some(t) = &self.turbulence {
            t.validate().map_err(|e| e.within("turbulence"))?;
        }
        if let Some(i) = self.wind.iter().position(|w| !w.is_finite()) {
            return Err(ConfigError::new(
                "wind",
                format!("component {i} must be finite (got {})", self.wind[i]),
            ));
        }
        let horizontal = self.wind[0].hypot(self.wind[1]);
        if horizontal >= self.speed_min {
            return Err(ConfigError::new(
                "wind",
                format!(
                    "its horizontal speed {horizontal} m/s must be below speed_min = {} m/s, or the aircraft cannot make headway against it",
                    self.speed_min
                ),
            ));
        }
        if self.bank_limit >= std::f64::consts::FRAC_PI_2 {
            return Err(ConfigError::new(
                "bank_limit",
                format!("must be below π/2 rad (got {})", self.bank_limit),
            ));
        }
        airframe.validate().map_err(|e| e.within("airframe"))?;
        Ok(())
    }
}

/// Names of the aircraft's 13 states in divergence reports (`echelon_sixdof::state::STATE_NAMES`
/// with a prefix, so that the body velocity `u` is not taken for the planar speed).
pub const AIRCRAFT_STATE_NAMES: [&str; 13] = [
    "aircraft.pn",
    "aircraft.pe",
    "aircraft.pd",
    "aircraft.u",
    "aircraft.v",
    "aircraft.w",
    "aircraft.e0",
    "aircraft.e1",
    "aircraft.e2",
    "aircraft.e3",
    "aircraft.p",
    "aircraft.q",
    "aircraft.r",
];

/// Euler yaw rate ψ̇ = (q sin φ + r cos φ)/cos θ of an observation \[rad/s\].
pub fn euler_yaw_rate(y: &Observation) -> f64 {
    (y.q * y.phi.sin() + y.r * y.phi.cos()) / y.theta.cos()
}

/// The planar view of an aircraft: x = p_n, y = −p_e, ψ = −χ on the branch nearest
/// `psi_previous`, u = V_g, r = −ψ̇_e (in calm air the course rate; [`FixedWing::step`]
/// rescales it to the course rate in a steady wind).
pub fn planar_view(y: &Observation, psi_previous: f64) -> PointMassState {
    PointMassState {
        x: y.north,
        y: -y.east,
        psi: psi_previous + wrap_angle_half_open(-y.chi - psi_previous),
        u: y.vg,
        r: -euler_yaw_rate(y),
    }
}

/// One Aerosonde with its autopilot and the virtual point mass that turns the formation
/// controller's applied inputs into set-points.
#[derive(Debug, Clone)]
pub struct FixedWing {
    params: FixedWingParams,
    gravity: f64,
    aircraft: Aircraft,
    autopilot: Autopilot,
    state: State,
    /// Virtual point mass: u = V_c, r = r_c, ψ = −χ_c (its x, y are not used).
    command: PointMassState,
    /// Planar view of `state`.
    planar: PointMassState,
    /// The steady wind of `params`, with the current gust in `gust_body`.
    wind: Wind,
    /// The aircraft's envelope ([`FixedWingParams::envelope`]): the reference model's speed
    /// range along its course.
    envelope: Envelope,
    /// The Dryden filters' state (used only with turbulence).
    gust: DrydenGust,
    /// The turbulence noise stream of this agent.
    noise: SplitMix64,
    last: AutopilotOutput,
}

impl FixedWing {
    /// An aircraft starting at `initial`'s position and heading, trimmed for level straight
    /// flight at `initial.u` clamped to \[initial_speed_min, speed_max\], at `params.altitude`;
    /// the autopilot runs with T_s = `h`.
    pub fn new(
        aircraft: &Aircraft,
        params: &FixedWingParams,
        initial: &PointMassState,
        h: f64,
    ) -> Result<Self, ConfigError> {
        params.validate()?;
        // The follower's speed and heading are over ground; the aircraft is trimmed relative
        // to the air, so the wind triangle gives its airspeed and heading (its crab angle).
        let ground_speed = initial.u.clamp(params.initial_speed_min, params.speed_max);
        let course = -initial.psi;
        let [w_n, w_e, _] = params.wind;
        let (air_n, air_e) = (
            ground_speed * course.cos() - w_n,
            ground_speed * course.sin() - w_e,
        );
        let airspeed = air_n
            .hypot(air_e)
            .clamp(params.initial_speed_min, params.speed_max);
        let heading = if params.wind[0] == 0.0 && params.wind[1] == 0.0 {
            course
        } else {
            air_e.atan2(air_n)
        };
        let t = trim(
            aircraft,
            &TrimRequest {
                airspeed,
                flight_path_angle: 0.0,
                turn_radius: None,
            },
        )
        .map_err(|e| {
            ConfigError::new(
                "initial_speed_min",
                format!("no trim at {airspeed} m/s: {e}"),
            )
        })?;
        let mut euler = t.euler;
        euler.pn = initial.x;
        euler.pe = -initial.y;
        euler.pd = -params.altitude;
        euler.psi = heading;
        let mut state = State::from_euler(&euler);
        // Trimmed relative to the air: the body velocity over ground adds the wind, Rᵀ w_s.
        let wind = Wind {
            steady_ned: params.wind,
            gust_body: [0.0; 3],
        };
        if !wind.is_calm() {
            let r = state.rotation();
            let w = params.wind;
            let body = |i: usize| r[0][i] * w[0] + r[1][i] * w[1] + r[2][i] * w[2];
            state.u += body(0);
            state.v += body(1);
            state.w += body(2);
        }
        // The autopilot's roll limit is the plant's bank limit, the one the envelope assumes.
        let autopilot = Autopilot::new(
            &AutopilotParams {
                roll_limit: params.bank_limit,
                ..AutopilotParams::default()
            },
            h,
        )?;
        let mut planar = planar_view(&state.observe(&wind), initial.psi);
        // The level trim has ψ̇ = 0 exactly up to rounding; start the view on the given branch.
        planar.psi = initial.psi + wrap_angle_half_open(planar.psi - initial.psi);
        let mut fw = Self {
            params: params.clone(),
            gravity: aircraft.airframe().environment.gravity,
            aircraft: *aircraft,
            autopilot,
            state,
            command: PointMassState {
                x: 0.0,
                y: 0.0,
                psi: initial.psi,
                // In wind the trim may have clamped the airspeed: start at the ground speed
                // actually flown.
                u: if wind.is_calm() {
                    ground_speed
                } else {
                    planar.u
                },
                r: 0.0,
            },
            planar,
            wind,
            envelope: params.envelope(aircraft.airframe().environment.gravity),
            gust: DrydenGust::default(),
            noise: SplitMix64::stream(params.turbulence_seed, 0, STREAM_TURBULENCE),
            last: AutopilotOutput {
                controls: t.controls,
                ..AutopilotOutput::default()
            },
        };
        fw.start_turbulence();
        Ok(fw)
    }

    /// Draws the turbulence filters from their stationary distribution (so the gusts have
    /// their full variance from t = 0) from the start of the noise stream; nothing without
    /// turbulence.
    fn start_turbulence(&mut self) {
        if let Some(turbulence) = &self.params.turbulence {
            let noise = std::array::from_fn(|_| self.noise.next_gaussian());
            let va = self.state.observe(&self.wind).va;
            self.gust = DrydenGust::stationary(turbulence, va, noise);
            self.wind.gust_body = self.gust.gust(turbulence, va);
        }
    }

    /// The same aircraft drawing its turbulence noise from the stream of agent `id`.
    pub fn for_agent(mut self, id: usize) -> Self {
        self.noise = SplitMix64::stream(self.params.turbulence_seed, id as u64, STREAM_TURBULENCE);
        self.wind.gust_body = [0.0; 3];
        self.start_turbulence();
        self
    }

    /// The planar view of the aircraft (recorded, and what followers tracking it see).
    pub fn planar(&self) -> PointMassState {
        self.planar
    }

    /// What the formation controller measures: the planar view, with u, r (and ψ) of the
    /// virtual point mass as [`FixedWingParams::rate_feedback`] says.
    pub fn measurement(&self) -> PointMassState {
        match self.params.rate_feedback {
            RateFeedback::Measured => self.planar,
            RateFeedback::Commanded => PointMassState {
                u: self.command.u,
                r: self.command.r,
                ..self.planar
            },
            RateFeedback::MeasuredSpeed => PointMassState {
                psi: self.command.psi,
                r: self.command.r,
                ..self.planar
            },
            RateFeedback::ReferenceModel => PointMassState {
                u: self.command.u,
                psi: self.command.psi,
                r: self.command.r,
                ..self.planar
            },
        }
    }

    /// The 13-state aircraft state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Name of the first non-finite aircraft state (`aircraft.pn`, …, `aircraft.r`), if any.
    pub fn first_non_finite(&self) -> Option<&'static str> {
        self.state
            .to_array()
            .iter()
            .position(|v| !v.is_finite())
            .map(|i| AIRCRAFT_STATE_NAMES[i])
    }

    /// The virtual point mass: u = V_c, r = r_c, ψ = −χ_c.
    pub fn command(&self) -> PointMassState {
        self.command
    }

    /// What the autopilot computed at the last step (trim controls before the first).
    pub fn autopilot_output(&self) -> &AutopilotOutput {
        &self.last
    }

    /// The airspeed that flies ground speed `ground_speed` along course `course` in the
    /// steady wind (the wind triangle; the horizontal wind only), clamped to
    /// \[speed_min, speed_max\]. In calm air it is `ground_speed` itself.
    pub fn airspeed_for(&self, ground_speed: f64, course: f64) -> f64 {
        let [w_n, w_e, _] = self.wind.steady_ned;
        if w_n == 0.0 && w_e == 0.0 {
            return ground_speed;
        }
        let (sin_c, cos_c) = course.sin_cos();
        (ground_speed * cos_c - w_n)
            .hypot(ground_speed * sin_c - w_e)
            .clamp(self.params.speed_min, self.params.speed_max)
    }

    /// Bank of a coordinated turn at course rate `course_rate` (NED, clockwise positive):
    /// atan(V_a χ̇/g) in calm air; in wind the exact atan(V_g χ̇/(g cos(χ − ψ))), since the
    /// heading rate g tan φ/V_a turns the ground track at V_a cos(χ − ψ)/V_g of it.
    fn roll_feedforward(&self, y: &Observation, course_rate: f64) -> f64 {
        let [w_n, w_e, _] = self.wind.steady_ned;
        if w_n == 0.0 && w_e == 0.0 {
            (y.va * course_rate / self.gravity).atan()
        } else {
            let crab = (y.chi - y.psi).cos().max(0.1);
            (y.vg * course_rate / (self.gravity * crab)).atan()
        }
    }

    /// One step of length `h`: the virtual point mass integrates `applied` and the
    /// disturbance samples `d` (t, t + h/2, t + h) as the point-mass plant would, the autopilot
    /// turns it into surface and throttle commands from the measurements at t_k, and the
    /// aircraft is integrated over h. Returns the new planar view. Does not allocate.
    pub fn step(
        &mut self,
        applied: &PlantInput,
        d: &[ChannelDisturbance; 3],
        h: f64,
    ) -> PointMassState {
        let p = &self.params;
        let g = self.gravity;
        // Simpson's rule on the disturbance samples is what RK4 gives for a time-only term.
        let simpson =
            |f: fn(&ChannelDisturbance) -> f64| (f(&d[0]) + 4.0 * f(&d[1]) + f(&d[2])) / 6.0;
        let c0 = self.command;
        let mut c = c0;
        // V_c is a ground speed: in wind its range follows the course (the airspeed range
        // through the wind triangle).
        let (lo, hi) = self.envelope.ground_speed_range(c0.psi);
        c.u = (c0.u + h * (applied.thrust + simpson(|d| d.u))).clamp(lo, hi);
        c.r = c0.r + h * (applied.torque + simpson(|d| d.r));
        // The course moves at most at the bank-limited rate (trapezoid in r, as RK4 for a
        // linear r); r_c itself is not clamped, so the controller's rate loop does not wind up.
        let r_max = g * p.bank_limit.tan() / c.u;
        let rate = (0.5 * (c0.r + c.r)).clamp(-r_max, r_max);
        c.psi = c0.psi + h * (rate + simpson(|d| d.psi));
        self.command = c;
        let r_c = c.r.clamp(-r_max, r_max);
        let y = self.state.observe(&self.wind);
        let setpoints = Setpoints {
            airspeed: self.airspeed_for(c.u, -c.psi),
            course: -c.psi,
            altitude: p.altitude,
            roll_feedforward: self.roll_feedforward(&y, -r_c),
        };
        self.last = self.autopilot.step(&setpoints, &y);
        self.state = self
            .aircraft
            .step_in_wind(&self.state, &self.last.controls, &self.wind, h);
        // The gust held over the next step, from the filters driven at this step's airspeed.
        if let Some(turbulence) = &p.turbulence {
            let n = [
                self.noise.next_gaussian(),
                self.noise.next_gaussian(),
                self.noise.next_gaussian(),
            ];
            self.wind.gust_body = self.gust.step(turbulence, y.va, n, h);
        }
        let y = self.state.observe(&self.wind);
        self.planar = planar_view(&y, self.planar.psi);
        let [w_n, w_e, _] = self.wind.steady_ned;
        if w_n != 0.0 || w_e != 0.0 {
            // ψ is the course: in a steady wind a coordinated turn moves it at
            // ψ̇_e·V_a cos(χ − ψ_e)/V_g, not at the heading rate ψ̇_e.
            self.planar.r *= y.va * (y.chi - y.psi).cos() / y.vg.max(1.0);
        }
        self.planar
    }
}

impl Plant for FixedWing {
    #[inline]
    fn measure(&self, _planar: &PointMassState) -> PointMassState {
        self.measurement()
    }

    #[inline]
    fn step(
        &mut self,
        _planar: &PointMassState,
        _sin_cos_psi: (f64, f64),
        applied: &PlantInput,
        disturbance: &[ChannelDisturbance; 3],
        h: f64,
    ) -> PointMassState {
        FixedWing::step(self, applied, disturbance, h)
    }

    fn first_non_finite(&self) -> Option<&'static str> {
        FixedWing::first_non_finite(self)
    }
}

/// What the aircraft of one run share: the airframe's model, the options and the step.
struct FixedWingFleet {
    aircraft: Aircraft,
    params: FixedWingParams,
    h: f64,
}

impl PlantFleet for FixedWingFleet {
    fn agent(
        &self,
        initial: &PointMassState,
        id: usize,
    ) -> Result<(Box<dyn Plant>, PointMassState), ConfigError> {
        let fw = FixedWing::new(&self.aircraft, &self.params, initial, self.h)?.for_agent(id);
        let planar = fw.planar();
        Ok((Box::new(fw), planar))
    }
}

/// The fixed-wing plant kind (`\[plant\] type = "fixed_wing"`): every agent flies the
/// scenario's airframe behind its autopilot ([`FixedWing`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct FixedWingModel;

impl PlantModel for FixedWingModel {
    const NAME: &'static str = "fixed_wing";
    type Params = FixedWingParams;

    /// The 6-DOF aircraft, named when it is the built-in Aerosonde, behind its autopilot.
    fn description(params: &FixedWingParams) -> String {
        let aircraft = if params.airframe == AirframeChoice::Loaded(Airframe::aerosonde()) {
            "Aerosonde"
        } else {
            "aircraft of the scenario's airframe parameters"
        };
        format!("the 6-DOF {aircraft} behind its autopilot (docs/architecture.md, \"6-DOF plant\")")
    }

    /// The options, and a step short enough for the autopilot (h ≤ [`MAX_STEP`], named
    /// `type`).
    fn validate(params: &FixedWingParams, h: f64) -> Result<(), ConfigError> {
        params.validate()?;
        if h > MAX_STEP {
            return Err(ConfigError::new(
                "type",
                format!(
                    "the fixed-wing plant needs time.h ≤ {MAX_STEP} s (the autopilot runs once per step; got h = {h})"
                ),
            ));
        }
        Ok(())
    }

    fn flight_envelope(params: &FixedWingParams) -> Result<Option<Envelope>, ConfigError> {
        params.airframe_envelope().map(Some)
    }

    fn holds_commands(params: &FixedWingParams) -> bool {
        params.command_envelope
    }

    fn warnings(params: &FixedWingParams, reference: &Trajectory, horizon: f64) -> Vec<String> {
        [
            turbulence_warning(params),
            wind_feasibility_warning(params, reference, horizon),
        ]
        .into_iter()
        .flatten()
        .collect()
    }

    fn fleet(params: &FixedWingParams, h: f64) -> Result<Box<dyn PlantFleet>, ConfigError> {
        Ok(Box::new(FixedWingFleet {
            aircraft: aircraft(params)?,
            params: params.clone(),
            h,
        }))
    }
}

/// A warning when the aircraft fly in turbulence while the speed loop measures the reference
/// model (`rate_feedback = "reference_model"` or `"commanded"`): gusts then move the ground
/// speed unseen and push the followers out of their bounds (docs/results.md, "6-DOF
/// fixed-wing plant").
fn turbulence_warning(p: &FixedWingParams) -> Option<String> {
    (p.turbulence.is_some()
        && matches!(
            p.rate_feedback,
            RateFeedback::ReferenceModel | RateFeedback::Commanded
        ))
    .then(|| {
        "warning: [plant.turbulence] is set but the speed loop measures the reference \
         model's speed (rate_feedback = \"reference_model\" or \"commanded\"); gusts \
         change the ground speed unseen and push followers out of their bounds. \
         rate_feedback = \"measured_speed\" rejects light turbulence (docs/results.md)"
            .to_string()
    })
}

/// A warning when, in the steady wind, the aircraft cannot fly the reference's ground speed
/// along its course at some time (sampled every second up to `horizon`): with airspeeds of
/// \[speed_min, speed_max\] a tailwind above V_0 − speed_min leaves no way to fly as slowly as
/// the slots move, a headwind above speed_max − V_0 none to fly as fast.
fn wind_feasibility_warning(
    p: &FixedWingParams,
    reference: &Trajectory,
    horizon: f64,
) -> Option<String> {
    if p.wind[0] == 0.0 && p.wind[1] == 0.0 {
        return None;
    }
    let envelope = p.airframe_envelope().ok()?;
    let seconds = horizon.floor() as usize;
    (0..=seconds).find_map(|k| {
        let r = reference.at(k as f64);
        let speed = r.speed;
        let (lo, hi) = envelope.ground_speed_range(r.course);
        (speed < lo || speed > hi).then(|| {
            format!(
                "warning: in the [plant] wind the aircraft cannot fly the reference's ground \
                 speed: at t = {k} s the reference flies {speed:.2} m/s along its course, where \
                 airspeeds of [{}, {}] m/s give {lo:.2}–{hi:.2} m/s over ground; the followers \
                 cannot hold their slots",
                p.speed_min, p.speed_max
            )
        })
    })
}

/// The built-in Aerosonde of `echelon-sixdof` (`airframe = "aerosonde"`, the default).
pub fn aerosonde() -> Result<Aircraft, ConfigError> {
    Aircraft::new(Airframe::aerosonde())
}

/// The aircraft of `params.airframe`, built once per run and flown by every agent; an invalid
/// parameter is named as `airframe.group.field`.
pub fn aircraft(params: &FixedWingParams) -> Result<Aircraft, ConfigError> {
    Aircraft::new(*params.airframe.loaded()?).map_err(|e| e.within("airframe"))
}

#[cfg(test)]
mod tests {
    use super::*;

    const ZERO_D: [ChannelDisturbance; 3] = [ChannelDisturbance {
        u: 0.0,
        r: 0.0,
        psi: 0.0,
    }; 3];

    fn aircraft() -> Aircraft {
        aerosonde().unwrap()
    }

    /// Straight level flight north at trim: ψ_pm = 0, u = V_g, r = 0, and the planar position
    /// moves along +x (north) only.
    #[test]
    fn straight_level_flight_north_is_planar_heading_zero() {
        let start = PointMassState {
            x: 10.0,
            y: -5.0,
            psi: 0.0,
            u: 25.0,
            r: 0.0,
        };
        let mut fw =
            FixedWing::new(&aircraft(), &FixedWingParams::default(), &start, 0.01).unwrap();
        let v0 = fw.planar();
        assert_eq!((v0.x, v0.y), (10.0, -5.0));
        // The trim banks by 1e-4 rad against the propeller torque, so χ is 8e-6 rad, not 0.
        assert!(v0.psi.abs() < 1e-4 && (v0.u - 25.0).abs() < 1e-6 && v0.r.abs() < 1e-9);
        let mut s = v0;
        for _ in 0..200 {
            s = fw.step(&PlantInput::default(), &ZERO_D, 0.01);
        }
        // 2 s at 25 m/s: 50 m north, no drift west or east, heading and speed held.
        assert!((s.x - 60.0).abs() < 0.5, "x = {}", s.x);
        assert!((s.y + 5.0).abs() < 0.05, "y = {}", s.y);
        assert!(
            s.psi.abs() < 1e-3 && (s.u - 25.0).abs() < 0.1 && s.r.abs() < 2e-3,
            "{s:?}"
        );
        // The altitude PI starts at zero (θ_c = 0 against the trim's θ = 0.05 rad): the first
        // 2 s lose 0.58 m before the integrator takes over.
        assert!(
            (fw.state().pd + 100.0).abs() < 1.0,
            "h = {}",
            -fw.state().pd
        );
    }

    /// Heading east (χ = +90°) is planar ψ = −90°, and the aircraft moves along −y.
    #[test]
    fn east_is_minus_y() {
        let start = PointMassState {
            x: 0.0,
            y: 0.0,
            psi: -std::f64::consts::FRAC_PI_2,
            u: 22.0,
            r: 0.0,
        };
        let mut fw =
            FixedWing::new(&aircraft(), &FixedWingParams::default(), &start, 0.01).unwrap();
        assert!((fw.state().observe(&Wind::CALM).chi - std::f64::consts::FRAC_PI_2).abs() < 1e-4);
        let mut s = fw.planar();
        for _ in 0..100 {
            s = fw.step(&PlantInput::default(), &ZERO_D, 0.01);
        }
        assert!(s.y < -21.0 && s.x.abs() < 0.1, "{s:?}");
    }

    /// A positive planar yaw-acceleration demand (counter-clockwise, a left turn in NED) makes
    /// the aircraft bank left (φ < 0), its course decrease, and the planar yaw rate positive.
    #[test]
    fn a_left_turn_demand_gives_positive_planar_yaw_rate() {
        let start = PointMassState {
            x: 0.0,
            y: 0.0,
            psi: 0.0,
            u: 25.0,
            r: 0.0,
        };
        let mut fw =
            FixedWing::new(&aircraft(), &FixedWingParams::default(), &start, 0.01).unwrap();
        let turn = PlantInput {
            thrust: 0.0,
            torque: 0.2,
        };
        let mut s = fw.planar();
        for _ in 0..300 {
            s = fw.step(&turn, &ZERO_D, 0.01);
        }
        let y = fw.state().observe(&Wind::CALM);
        // r_c integrates τ without a clamp (0.2·3 s); the course moves at the bank-limited
        // rate g tan 30°/V_c = 0.2265 rad/s once r_c exceeds it (at t = 1.13 s).
        assert!((fw.command().r - 0.6).abs() < 1e-12);
        let r_max = 9.81 * 30f64.to_radians().tan() / 25.0;
        let t_sat = r_max / 0.2;
        let psi_c = 0.1 * t_sat * t_sat + r_max * (3.0 - t_sat);
        assert!(
            (fw.command().psi - psi_c).abs() < 1e-3,
            "{}",
            fw.command().psi
        );
        assert!(y.phi < -0.3, "bank {}", y.phi);
        assert!(y.chi < -0.2, "course {}", y.chi);
        assert!(s.r > 0.15 && s.psi > 0.2, "{s:?}");
        // The planar view is the mapping of the observation.
        assert!((s.psi + y.chi).abs() < 1e-15);
        assert!((s.r + euler_yaw_rate(&y)).abs() < 1e-15);
        // Nearly coordinated turn: ψ̇ within 15 % of g tan φ / V_a (same sign).
        let coordinated = 9.81 * y.phi.tan() / y.va;
        assert!(
            (-s.r - coordinated).abs() < 0.15 * coordinated.abs(),
            "{s:?} {y:?}"
        );
    }

    /// The virtual point mass integrates T exactly as the point-mass plant and clamps V_c.
    #[test]
    fn speed_command_integrates_thrust_and_clamps() {
        let start = PointMassState {
            u: 25.0,
            ..PointMassState::default()
        };
        let mut fw =
            FixedWing::new(&aircraft(), &FixedWingParams::default(), &start, 0.01).unwrap();
        let push = PlantInput {
            thrust: 1.0,
            torque: 0.0,
        };
        for _ in 0..100 {
            fw.step(&push, &ZERO_D, 0.01);
        }
        assert!((fw.command().u - 26.0).abs() < 1e-9);
        for _ in 0..2000 {
            fw.step(&push, &ZERO_D, 0.01);
        }
        assert_eq!(fw.command().u, 35.0);
        let s = fw.planar();
        assert!(s.u > 30.0, "airspeed follows the command: {}", s.u);
    }

    /// Flying north in a 5 m/s wind from the west (air moving east): the aircraft starts
    /// trimmed in the air mass and crabbed into the wind, at the follower's 25 m/s and course
    /// over ground, and keeps both, with an airspeed of √(25² + 5²).
    #[test]
    fn a_crosswind_is_flown_at_the_commanded_ground_speed_and_course() {
        let params = FixedWingParams {
            wind: [0.0, 5.0, 0.0],
            ..FixedWingParams::default()
        };
        let start = PointMassState {
            u: 25.0,
            ..PointMassState::default()
        };
        let mut fw = FixedWing::new(&aircraft(), &params, &start, 0.01).unwrap();
        let wind = Wind {
            steady_ned: params.wind,
            gust_body: [0.0; 3],
        };
        let expected_airspeed = 650f64.sqrt();
        let y0 = fw.state().observe(&wind);
        assert!(
            (y0.va - expected_airspeed).abs() < 1e-9,
            "airspeed {}",
            y0.va
        );
        assert!((y0.vg - 25.0).abs() < 1e-3 && y0.chi.abs() < 1e-3, "{y0:?}");
        assert!((fw.command().u - 25.0).abs() < 1e-3, "{}", fw.command().u);
        assert!((fw.airspeed_for(25.0, 0.0) - expected_airspeed).abs() < 1e-12);
        for _ in 0..3000 {
            fw.step(&PlantInput::default(), &ZERO_D, 0.01);
        }
        let y = fw.state().observe(&wind);
        let s = fw.planar();
        assert!(y.chi.abs() < 0.01, "course {}", y.chi);
        assert!((s.u - 25.0).abs() < 0.2, "ground speed {}", s.u);
        assert!((y.va - expected_airspeed).abs() < 0.2, "airspeed {}", y.va);
        // Crabbed into the wind: heading west of north by atan(5/25).
        assert!(
            (y.psi + (5.0f64 / 25.0).atan()).abs() < 0.005,
            "heading {}",
            y.psi
        );
    }

    /// Turning in an 8 m/s wind, the planar r is the rate of the planar ψ (the course), not
    /// the heading rate: over the last second of a 6 s turn r matches the finite difference of
    /// ψ to 5 %, while the heading rate differs from it by more.
    #[test]
    fn in_wind_the_planar_yaw_rate_is_the_course_rate() {
        let params = FixedWingParams {
            wind: [0.0, 8.0, 0.0],
            ..FixedWingParams::default()
        };
        let start = PointMassState {
            u: 25.0,
            ..PointMassState::default()
        };
        let mut fw = FixedWing::new(&aircraft(), &params, &start, 0.01).unwrap();
        let turn = PlantInput {
            thrust: 0.0,
            torque: 0.05,
        };
        let (mut worst_r, mut worst_heading) = (0.0f64, 0.0f64);
        let mut previous = fw.planar();
        for k in 0..600 {
            let s = fw.step(&turn, &ZERO_D, 0.01);
            if k >= 500 {
                let course_rate = (s.psi - previous.psi) / 0.01;
                let heading_rate = -euler_yaw_rate(&fw.state().observe(&fw.wind));
                worst_r = worst_r.max((s.r - course_rate).abs() / course_rate.abs());
                worst_heading =
                    worst_heading.max((heading_rate - course_rate).abs() / course_rate.abs());
            }
            previous = s;
        }
        assert!(worst_r < 0.05, "planar r off the course rate by {worst_r}");
        assert!(
            worst_heading > 2.0 * worst_r,
            "{worst_heading} vs {worst_r}"
        );
    }

    #[test]
    fn the_wind_triangle_is_the_identity_in_calm_air_and_clamped_to_the_speed_range() {
        let start = PointMassState {
            u: 25.0,
            ..PointMassState::default()
        };
        let calm = FixedWing::new(&aircraft(), &FixedWingParams::default(), &start, 0.01).unwrap();
        for v in [1.0, 20.0, 80.0] {
            assert_eq!(calm.airspeed_for(v, 0.7), v);
        }
        let head = FixedWingParams {
            wind: [-10.0, 0.0, 0.0],
            ..FixedWingParams::default()
        };
        let fw = FixedWing::new(&aircraft(), &head, &start, 0.01).unwrap();
        // Into a 10 m/s headwind 20 m/s over ground takes 30 m/s of airspeed; downwind 10,
        // clamped up to speed_min = 18.
        assert!((fw.airspeed_for(20.0, 0.0) - 30.0).abs() < 1e-12);
        assert_eq!(fw.airspeed_for(20.0, std::f64::consts::PI), 18.0);
        let strong = FixedWingParams {
            wind: [0.0, 18.0, 0.0],
            ..FixedWingParams::default()
        };
        assert_eq!(strong.validate().unwrap_err().field, "wind");
        let nan = FixedWingParams {
            wind: [0.0, 0.0, f64::NAN],
            ..FixedWingParams::default()
        };
        assert_eq!(nan.validate().unwrap_err().field, "wind");
    }

    #[test]
    fn a_non_finite_aircraft_state_is_named() {
        let mut fw = FixedWing::new(
            &aircraft(),
            &FixedWingParams::default(),
            &PointMassState {
                u: 25.0,
                ..PointMassState::default()
            },
            0.01,
        )
        .unwrap();
        assert_eq!(fw.first_non_finite(), None);
        fw.state.q = f64::NAN;
        assert_eq!(fw.first_non_finite(), Some("aircraft.q"));
        // (A NaN input does not reach the aircraft: the autopilot's saturations clamp it, and
        // the engine stops on the non-finite applied input before integrating.)
    }

    #[test]
    fn heading_view_stays_on_its_branch() {
        let y = Observation {
            chi: -3.1,
            ..Observation::default()
        };
        // −χ = 3.1; previous ψ near −π − 0.05 + 2π·(−1): stays continuous.
        let v = planar_view(&y, -3.2);
        assert!((v.psi - (3.1 - 2.0 * std::f64::consts::PI)).abs() < 1e-12);
        let v = planar_view(&y, 3.0);
        assert!((v.psi - 3.1).abs() < 1e-12);
    }

    #[test]
    fn options_are_checked_by_name() {
        let bad = FixedWingParams {
            speed_max: 10.0,
            ..FixedWingParams::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "speed_max");
        let bad = FixedWingParams {
            bank_limit: 2.0,
            ..FixedWingParams::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "bank_limit");
        let mut weightless = FixedWingParams::default();
        if let AirframeChoice::Loaded(a) = &mut weightless.airframe {
            a.environment.gravity = 0.0;
        }
        assert_eq!(
            weightless.validate().unwrap_err().field,
            "airframe.environment.gravity"
        );
    }

    /// The plant's warnings: turbulence with a speed loop on the reference model, and a wind
    /// in which the aircraft cannot fly the reference's ground speed.
    #[test]
    fn warnings_name_turbulence_and_infeasible_winds() {
        let reference = Trajectory::Paper;
        let warn = |p: FixedWingParams| FixedWingModel::warnings(&p, &reference, 100.0);
        assert!(warn(FixedWingParams::default()).is_empty());
        let turbulent = FixedWingParams {
            turbulence: Some(DrydenParams::default()),
            ..FixedWingParams::default()
        };
        let w = warn(turbulent.clone());
        assert!(w.len() == 1 && w[0].contains("measured_speed"), "{w:?}");
        for feedback in [RateFeedback::MeasuredSpeed, RateFeedback::Measured] {
            assert!(warn(FixedWingParams {
                rate_feedback: feedback,
                ..turbulent.clone()
            })
            .is_empty());
        }
        // The path heads west at about 20 m/s: a 5 m/s tailwind (air moving west) leaves a
        // slowest ground speed of 23 m/s; a 10 m/s headwind is fine.
        let tail = warn(FixedWingParams {
            wind: [0.0, -5.0, 0.0],
            ..FixedWingParams::default()
        });
        assert!(
            tail.len() == 1 && tail[0].contains("cannot fly the reference"),
            "{tail:?}"
        );
        assert!(warn(FixedWingParams {
            wind: [0.0, 10.0, 0.0],
            ..FixedWingParams::default()
        })
        .is_empty());
    }
}
