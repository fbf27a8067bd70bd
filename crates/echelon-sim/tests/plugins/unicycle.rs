//! A toy plant (test only): a kinematic unicycle integrated by explicit Euler, its speed held
//! in [0, `speed_max`]. One file, registered by one line in `plugins.rs`.

use echelon_model::plant::{
    ChannelDisturbance, Plant, PlantFleet, PlantInput, PlantModel, PointMassState,
};
use echelon_model::ConfigError;
use serde::{Deserialize, Serialize};

/// The unicycle kind: `[plant] type = "unicycle"`.
pub struct Unicycle;

/// Its options.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UnicycleParams {
    /// Highest speed [m/s].
    pub speed_max: f64,
}

impl Default for UnicycleParams {
    fn default() -> Self {
        Self { speed_max: 40.0 }
    }
}

/// One agent's unicycle.
struct Agent {
    speed_max: f64,
}

impl Plant for Agent {
    fn measure(&self, planar: &PointMassState) -> PointMassState {
        *planar
    }

    fn step(
        &mut self,
        s: &PointMassState,
        (sin_psi, cos_psi): (f64, f64),
        applied: &PlantInput,
        d: &[ChannelDisturbance; 3],
        h: f64,
    ) -> PointMassState {
        PointMassState {
            x: s.x + h * s.u * cos_psi,
            y: s.y + h * s.u * sin_psi,
            psi: s.psi + h * (s.r + d[0].psi),
            u: (s.u + h * (applied.thrust + d[0].u)).clamp(0.0, self.speed_max),
            r: s.r + h * (applied.torque + d[0].r),
        }
    }
}

impl PlantFleet for UnicycleParams {
    fn agent(
        &self,
        initial: &PointMassState,
        _id: usize,
    ) -> Result<(Box<dyn Plant>, PointMassState), ConfigError> {
        let start = PointMassState {
            u: initial.u.clamp(0.0, self.speed_max),
            ..*initial
        };
        Ok((
            Box::new(Agent {
                speed_max: self.speed_max,
            }),
            start,
        ))
    }
}

impl PlantModel for Unicycle {
    const NAME: &'static str = "unicycle";
    type Params = UnicycleParams;

    fn description(p: &UnicycleParams) -> String {
        format!("a toy Euler unicycle (speed ≤ {} m/s)", p.speed_max)
    }

    fn validate(p: &UnicycleParams, _h: f64) -> Result<(), ConfigError> {
        if p.speed_max.is_finite() && p.speed_max > 0.0 {
            Ok(())
        } else {
            Err(ConfigError::new(
                "speed_max",
                format!("must be a finite number > 0 (got {})", p.speed_max),
            ))
        }
    }

    fn fleet(p: &UnicycleParams, _h: f64) -> Result<Box<dyn PlantFleet>, ConfigError> {
        Ok(Box::new(p.clone()))
    }
}
