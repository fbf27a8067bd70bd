//! The aircraft parameter set (README §1): one validated struct, loaded from a TOML file.
//!
//! The Aerosonde set of Beard & McLain (`mavsim_python` variant) ships as
//! `airframes/aerosonde.toml` and is embedded with `include_str!`; it is what
//! [`Airframe::default`] returns. Another airframe is another file with the same fields; a
//! scenario flies it with `\[plant\] airframe = "path/to/file.toml"` (`echelon_scenario::airframe`).
//!
//! Unlike most Echelon parameter structs, an airframe file must give **every** field
//! (`deny_unknown_fields`, no `serde(default)`): an airframe that silently inherits
//! Aerosonde coefficients for a forgotten field would be a wrong aircraft, not a convenience.

use echelon_control::config::{
    require_finite, require_non_negative, require_positive, ConfigError,
};
use serde::{Deserialize, Serialize};

/// The Aerosonde parameter file (README §1), embedded at compile time.
pub const AEROSONDE_TOML: &str = include_str!("../airframes/aerosonde.toml");

/// Mass and inertia (README §1, "mass, inertia"). Units kg and kg·m².
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassProperties {
    /// Mass m \[kg\].
    pub mass: f64,
    /// Roll inertia J_x \[kg·m²\].
    pub jx: f64,
    /// Pitch inertia J_y \[kg·m²\].
    pub jy: f64,
    /// Yaw inertia J_z \[kg·m²\].
    pub jz: f64,
    /// Product of inertia J_xz = ∫xz dm \[kg·m²\]; the tensor is `[\[J_x, 0, −J_xz\], \[0, J_y, 0\], \[−J_xz, 0, J_z\]]`.
    pub jxz: f64,
}

/// Wing geometry (README §1, "geometry").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Geometry {
    /// Wing area S \[m²\].
    pub wing_area: f64,
    /// Span b \[m\].
    pub span: f64,
    /// Mean aerodynamic chord c \[m\].
    pub chord: f64,
    /// Oswald efficiency e \[-\] of the drag polar (README §2.5).
    pub oswald: f64,
}

/// Constant atmosphere and uniform gravity (README §2.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Environment {
    /// Air density ρ \[kg/m³\], the same at every altitude.
    pub rho: f64,
    /// Gravitational acceleration g \[m/s²\] along +down.
    pub gravity: f64,
}

/// Lift coefficients and the stall blending function (README §2.5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiftCoefficients {
    /// C_L_0.
    pub c_0: f64,
    /// C_L_α \[1/rad\].
    pub c_alpha: f64,
    /// C_L_q (per non-dimensional pitch rate c q/(2V_a)).
    pub c_q: f64,
    /// C_L_δe \[1/rad\].
    pub c_delta_e: f64,
    /// Transition rate M of the blending function σ(α).
    pub blend_rate: f64,
    /// Stall angle α_0 \[rad\] of the blending function σ(α).
    pub blend_alpha0: f64,
}

/// Drag coefficients (README §2.5). The force model uses the polar
/// C_D = C_D_p + (C_L_0 + C_L_α α)²/(π e AR); `c_0` and `c_alpha` enter only a_V1 (README §3.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DragCoefficients {
    /// Parasitic drag C_D_p of the polar.
    pub c_p: f64,
    /// C_D_q (per c q/(2V_a)).
    pub c_q: f64,
    /// C_D_δe \[1/rad\].
    pub c_delta_e: f64,
    /// C_D_0: used only by the transfer-function coefficient a_V1 (README §1, §3.3).
    pub c_0: f64,
    /// C_D_α \[1/rad\]: used only by a_V1 (README §1, §3.3).
    pub c_alpha: f64,
}

/// Pitching-moment coefficients (README §2.5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PitchCoefficients {
    /// C_m_0.
    pub c_0: f64,
    /// C_m_α \[1/rad\].
    pub c_alpha: f64,
    /// C_m_q (per c q/(2V_a)).
    pub c_q: f64,
    /// C_m_δe \[1/rad\]; negative: positive δe pitches nose down (README §2.1).
    pub c_delta_e: f64,
}

/// One lateral-directional coefficient set (side force C_Y, roll C_ℓ or yaw C_n; README §2.5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LateralCoefficients {
    /// Constant term C_*_0.
    pub c_0: f64,
    /// Sideslip derivative C_*_β \[1/rad\].
    pub c_beta: f64,
    /// Roll-rate derivative C_*_p (per b p/(2V_a)).
    pub c_p: f64,
    /// Yaw-rate derivative C_*_r (per b r/(2V_a)).
    pub c_r: f64,
    /// Aileron derivative C_*_δa \[1/rad\].
    pub c_delta_a: f64,
    /// Rudder derivative C_*_δr \[1/rad\].
    pub c_delta_r: f64,
}

/// Propeller: diameter and the thrust/torque coefficient polynomials in the advance ratio J (README §2.6).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Propeller {
    /// Diameter D \[m\].
    pub diameter: f64,
    /// C_T2 (coefficient of J² in C_T).
    pub c_t2: f64,
    /// C_T1 (coefficient of J in C_T).
    pub c_t1: f64,
    /// C_T0 (constant of C_T).
    pub c_t0: f64,
    /// C_Q2 (coefficient of J² in C_Q).
    pub c_q2: f64,
    /// C_Q1 (coefficient of J in C_Q).
    pub c_q1: f64,
    /// C_Q0 (constant of C_Q); must be > 0 so that the motor/propeller balance has a + root.
    pub c_q0: f64,
}

/// DC motor driving the propeller (README §2.6).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Motor {
    /// Back-EMF constant K_V \[V·s/rad\].
    pub k_v: f64,
    /// Torque constant K_Q \[N·m/A\].
    pub k_q: f64,
    /// Winding resistance R_motor \[Ω\].
    pub resistance: f64,
    /// No-load current i_0 \[A\].
    pub no_load_current: f64,
    /// Voltage at full throttle V_max \[V\]; V_in = V_max δt.
    pub max_voltage: f64,
}

/// A complete fixed-wing parameter set (README §1). Load with [`Airframe::from_toml_str`];
/// [`Airframe::default`] is the embedded Aerosonde file [`AEROSONDE_TOML`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Airframe {
    /// Mass and inertia.
    pub mass: MassProperties,
    /// Wing geometry.
    pub geometry: Geometry,
    /// Density and gravity.
    pub environment: Environment,
    /// Lift and stall blending.
    pub lift: LiftCoefficients,
    /// Drag.
    pub drag: DragCoefficients,
    /// Pitching moment.
    pub pitch: PitchCoefficients,
    /// Side force C_Y.
    pub side_force: LateralCoefficients,
    /// Rolling moment C_ℓ.
    pub roll: LateralCoefficients,
    /// Yawing moment C_n.
    pub yaw: LateralCoefficients,
    /// Propeller.
    pub propeller: Propeller,
    /// Motor.
    pub motor: Motor,
}

/// Why an airframe file could not be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AirframeError {
    /// The text is not TOML of the expected shape (missing or unknown field, wrong type).
    #[error("airframe file does not parse: {0}")]
    Parse(String),
    /// A value is out of range; names the field.
    #[error(transparent)]
    Invalid(#[from] ConfigError),
}

impl Default for Airframe {
    /// The Aerosonde set of README §1, parsed from the embedded [`AEROSONDE_TOML`].
    fn default() -> Self {
        Self::aerosonde()
    }
}

impl Airframe {
    /// The Aerosonde set of README §1 (the embedded `airframes/aerosonde.toml`).
    pub fn aerosonde() -> Self {
        match Self::from_toml_str(AEROSONDE_TOML) {
            Ok(a) => a,
            // The embedded file is a compile-time constant checked by the unit tests.
            Err(e) => unreachable!("embedded aerosonde.toml is invalid: {e}"),
        }
    }

    /// Parses and validates an airframe file (every field required, unknown fields rejected).
    pub fn from_toml_str(text: &str) -> Result<Self, AirframeError> {
        let a: Airframe = toml::from_str(text).map_err(|e| AirframeError::Parse(e.to_string()))?;
        a.validate()?;
        Ok(a)
    }

    /// Checks every value; the error names the field as `group.field` (e.g. `mass.jxz`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let m = &self.mass;
        for (f, v) in [("mass", m.mass), ("jx", m.jx), ("jy", m.jy), ("jz", m.jz)] {
            require_positive(f, v).map_err(|e| e.within("mass"))?;
        }
        require_finite("jxz", m.jxz).map_err(|e| e.within("mass"))?;
        if m.jx * m.jz - m.jxz * m.jxz <= 0.0 {
            return Err(ConfigError::new(
                "mass.jxz",
                format!(
                    "inertia tensor is not positive definite: need J_x J_z − J_xz² > 0 (J_xz = {})",
                    m.jxz
                ),
            ));
        }
        let g = &self.geometry;
        for (f, v) in [
            ("wing_area", g.wing_area),
            ("span", g.span),
            ("chord", g.chord),
            ("oswald", g.oswald),
        ] {
            require_positive(f, v).map_err(|e| e.within("geometry"))?;
        }
        require_positive("rho", self.environment.rho).map_err(|e| e.within("environment"))?;
        require_non_negative("gravity", self.environment.gravity)
            .map_err(|e| e.within("environment"))?;
        let l = &self.lift;
        for (f, v) in [
            ("c_0", l.c_0),
            ("c_alpha", l.c_alpha),
            ("c_q", l.c_q),
            ("c_delta_e", l.c_delta_e),
        ] {
            require_finite(f, v).map_err(|e| e.within("lift"))?;
        }
        require_positive("blend_rate", l.blend_rate).map_err(|e| e.within("lift"))?;
        require_positive("blend_alpha0", l.blend_alpha0).map_err(|e| e.within("lift"))?;
        let d = &self.drag;
        for (f, v) in [
            ("c_p", d.c_p),
            ("c_q", d.c_q),
            ("c_delta_e", d.c_delta_e),
            ("c_0", d.c_0),
            ("c_alpha", d.c_alpha),
        ] {
            require_finite(f, v).map_err(|e| e.within("drag"))?;
        }
        let p = &self.pitch;
        for (f, v) in [
            ("c_0", p.c_0),
            ("c_alpha", p.c_alpha),
            ("c_q", p.c_q),
            ("c_delta_e", p.c_delta_e),
        ] {
            require_finite(f, v).map_err(|e| e.within("pitch"))?;
        }
        for (group, c) in [
            ("side_force", &self.side_force),
            ("roll", &self.roll),
            ("yaw", &self.yaw),
        ] {
            for (f, v) in [
                ("c_0", c.c_0),
                ("c_beta", c.c_beta),
                ("c_p", c.c_p),
                ("c_r", c.c_r),
                ("c_delta_a", c.c_delta_a),
                ("c_delta_r", c.c_delta_r),
            ] {
                require_finite(f, v).map_err(|e| e.within(group))?;
            }
        }
        let pr = &self.propeller;
        require_positive("diameter", pr.diameter).map_err(|e| e.within("propeller"))?;
        for (f, v) in [
            ("c_t2", pr.c_t2),
            ("c_t1", pr.c_t1),
            ("c_t0", pr.c_t0),
            ("c_q2", pr.c_q2),
            ("c_q1", pr.c_q1),
        ] {
            require_finite(f, v).map_err(|e| e.within("propeller"))?;
        }
        require_positive("c_q0", pr.c_q0).map_err(|e| e.within("propeller"))?;
        let mo = &self.motor;
        for (f, v) in [
            ("k_v", mo.k_v),
            ("k_q", mo.k_q),
            ("resistance", mo.resistance),
            ("max_voltage", mo.max_voltage),
        ] {
            require_positive(f, v).map_err(|e| e.within("motor"))?;
        }
        require_non_negative("no_load_current", mo.no_load_current)
            .map_err(|e| e.within("motor"))?;
        Ok(())
    }

    /// Aspect ratio AR = b²/S (README §1).
    pub fn aspect_ratio(&self) -> f64 {
        self.geometry.span * self.geometry.span / self.geometry.wing_area
    }

    /// The inertia constants Γ1…Γ8 of README §1 (B&M ch. 3), index 0 = Γ1.
    pub fn gammas(&self) -> [f64; 8] {
        let MassProperties {
            jx, jy, jz, jxz, ..
        } = self.mass;
        let gamma = jx * jz - jxz * jxz;
        [
            jxz * (jx - jy + jz) / gamma,
            (jz * (jz - jy) + jxz * jxz) / gamma,
            jz / gamma,
            jxz / gamma,
            (jz - jx) / jy,
            jxz / jy,
            ((jx - jy) * jx + jxz * jxz) / gamma,
            jx / gamma,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_file_is_the_readme_set() {
        let a = Airframe::aerosonde();
        assert_eq!(a.mass.mass, 11.0);
        assert_eq!(a.mass.jxz, 0.1204);
        assert_eq!(a.geometry.span, 2.8956);
        assert_eq!(a.environment.rho, 1.2682);
        assert_eq!(a.environment.gravity, 9.81);
        // The mavsim_python values, not the MATLAB variant (README §1).
        assert_eq!(a.side_force.c_beta, -0.98);
        assert_eq!(a.roll.c_r, 0.25);
        assert_eq!(a.yaw.c_p, 0.069);
        assert_eq!(
            a.motor.k_v,
            (1.0 / 145.0) * 60.0 / (2.0 * std::f64::consts::PI)
        );
        assert_eq!(a, Airframe::default());
    }

    #[test]
    fn derived_constants_match_readme() {
        let a = Airframe::aerosonde();
        assert!((a.aspect_ratio() - 15.244544290909088).abs() < 1e-13);
        let pi_e_ar = std::f64::consts::PI * a.geometry.oswald * a.aspect_ratio();
        assert!((pi_e_ar - 43.102933516479794).abs() < 1e-12);
        let published = [
            0.12147151902172897,
            0.7746545013224356,
            1.2252516579138606,
            0.0838660031909203,
            0.8234361233480175,
            0.10607929515418502,
            -0.16826312058543708,
            0.5742452909517832,
        ];
        for (i, (g, p)) in a.gammas().iter().zip(published).enumerate() {
            assert!((g - p).abs() <= 1e-15 * p.abs(), "Γ{}: {g} vs {p}", i + 1);
        }
    }

    #[test]
    fn round_trips_through_toml() {
        let a = Airframe::aerosonde();
        let text = toml::to_string(&a).unwrap();
        assert_eq!(Airframe::from_toml_str(&text).unwrap(), a);
    }

    #[test]
    fn missing_and_unknown_fields_are_rejected() {
        let missing = AEROSONDE_TOML.replace("jxz = 0.1204", "");
        assert!(matches!(
            Airframe::from_toml_str(&missing),
            Err(AirframeError::Parse(m)) if m.contains("jxz")
        ));
        let unknown = AEROSONDE_TOML.replace("jxz = 0.1204", "jxz = 0.1204\njyz = 0.0");
        assert!(matches!(
            Airframe::from_toml_str(&unknown),
            Err(AirframeError::Parse(m)) if m.contains("jyz")
        ));
    }

    #[test]
    fn invalid_values_name_the_field() {
        let cases = [
            ("jxz = 0.1204", "jxz = 2.0", "mass.jxz"),
            ("rho = 1.2682", "rho = -1.0", "environment.rho"),
            ("c_q0 = 0.005230", "c_q0 = 0.0", "propeller.c_q0"),
            ("c_r = 0.25", "c_r = nan", "roll.c_r"),
            ("resistance = 0.042", "resistance = 0.0", "motor.resistance"),
        ];
        for (from, to, field) in cases {
            let text = AEROSONDE_TOML.replace(from, to);
            match Airframe::from_toml_str(&text) {
                Err(AirframeError::Invalid(e)) => assert_eq!(e.field, field, "{to}"),
                other => panic!("{to}: expected an invalid-field error, got {other:?}"),
            }
        }
    }
}
