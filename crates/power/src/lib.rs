//! Electrical power of the spacecraft: a battery with a capacity, solar generation that depends on
//! sunlight, panel deployment and the Sun angle on each panel, and the loads of the powered
//! devices.
//!
//! # What is modelled
//! - **Generation** `P = Σ_p η_p A_p S max(0, n̂_p · ŝ)`, zero in eclipse: the cosine law on every
//!   flat panel `p` (area `A_p`, outward normal `n̂_p` in body axes, cell efficiency times packing
//!   factor `η_p`), `S` the solar irradiance at the spacecraft (1361 W/m² at 1 AU, scaled by the
//!   inverse square of the Sun distance by the caller). The panel set is the stowed one until the
//!   solar panels deploy, then the deployed one.
//! - **Battery**: an energy store `0 ≤ E ≤ C` integrated with the held powers of a step,
//!   `E_{k+1} = clamp(E_k + (P_gen − P_load) Δt, 0, C)`; what the clamp removes is reported as
//!   spilled (battery full: the array is shunted) or unmet (battery empty), so the energy balance
//!   `E_{k+1} − E_k = (P_gen − P_load) Δt − spilled + unmet` closes exactly.
//! - **Loads** are plain numbers the caller sums over the powered devices in a fixed order.
//!
//! The thesis (§11, fig. 74–79) uses only the battery level and two thresholds, 0.1 and 0.2;
//! it gives no capacity, no array and no loads (docs/design-notes.md §3): the scenario chooses them and says why.
//!
//! # Assumptions and limitations
//! - No charge/discharge efficiency, no voltage or temperature model, no cell degradation.
//! - No self-shadowing between panels and the body, no albedo or Earth-infrared generation.
//! - Powers are held over a step (the caller's bus step).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Solar irradiance at 1 AU \[W/m²\] (total solar irradiance, Kopp & Lean 2011: 1360.8 ± 0.5).
pub const SOLAR_CONSTANT_W_M2: f64 = 1361.0;

/// Joules per watt-hour.
pub const J_PER_WH: f64 = 3600.0;

/// A refused parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct PowerError {
    /// The parameter, as a dotted scenario path.
    pub field: String,
    /// What was expected.
    pub message: String,
}

fn bad(field: &str, message: &str) -> PowerError {
    PowerError {
        field: field.into(),
        message: message.into(),
    }
}

/// One flat solar panel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolarPanel {
    /// Outward normal of the cells, body axes (normalised on use).
    pub normal_b: [f64; 3],
    /// Cell area \[m²\].
    pub area_m2: f64,
    /// Cell efficiency times packing factor \[-\].
    pub efficiency: f64,
}

/// Solar generation of a panel set \[W\]: the cosine law, zero in eclipse.
///
/// `sun_b` is the Sun direction in body axes (any length; a zero vector gives zero),
/// `irradiance_w_m2` the irradiance at the spacecraft.
pub fn generation_w(
    panels: &[SolarPanel],
    sun_b: &Vector3<f64>,
    irradiance_w_m2: f64,
    in_eclipse: bool,
) -> f64 {
    let n = sun_b.norm();
    if in_eclipse || n.is_nan() || n <= 0.0 {
        return 0.0;
    }
    let s = sun_b / n;
    panels
        .iter()
        .map(|p| {
            let normal = Vector3::from(p.normal_b);
            let len = normal.norm();
            if len > 0.0 {
                p.efficiency * p.area_m2 * irradiance_w_m2 * (normal.dot(&s) / len).max(0.0)
            } else {
                0.0
            }
        })
        .sum()
}

/// Energy flows of one battery step \[J\].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepFlow {
    /// Generated energy `P_gen Δt`.
    pub generated_j: f64,
    /// Consumed energy `P_load Δt`.
    pub consumed_j: f64,
    /// Generation that did not fit in the full battery.
    pub spilled_j: f64,
    /// Load the empty battery could not supply.
    pub unmet_j: f64,
}

/// The battery: stored energy and capacity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Battery {
    capacity_j: f64,
    energy_j: f64,
}

impl Battery {
    /// A battery of `capacity_wh` at state of charge `level` (0…1).
    ///
    /// # Errors
    /// A capacity that is not finite and positive, or a level outside 0…1.
    pub fn new(capacity_wh: f64, level: f64) -> Result<Self, PowerError> {
        if !(capacity_wh.is_finite() && capacity_wh > 0.0) {
            return Err(bad(
                "power.capacity_wh",
                "expected a finite capacity > 0 [Wh]",
            ));
        }
        if !(0.0..=1.0).contains(&level) {
            return Err(bad(
                "power.initial_level",
                "expected a state of charge in [0, 1]",
            ));
        }
        let capacity_j = capacity_wh * J_PER_WH;
        Ok(Self {
            capacity_j,
            energy_j: level * capacity_j,
        })
    }

    /// State of charge, 0…1.
    pub fn level(&self) -> f64 {
        self.energy_j / self.capacity_j
    }

    /// Stored energy \[J\].
    pub fn energy_j(&self) -> f64 {
        self.energy_j
    }

    /// Capacity \[J\].
    pub fn capacity_j(&self) -> f64 {
        self.capacity_j
    }

    /// Sets the state of charge (a scripted low-power event), clamped to 0…1.
    pub fn set_level(&mut self, level: f64) {
        let l = if level.is_nan() {
            0.0
        } else {
            level.clamp(0.0, 1.0)
        };
        self.energy_j = l * self.capacity_j;
    }

    /// Integrates one step of `dt_s` under held generation and load powers \[W\].
    pub fn step(&mut self, dt_s: f64, generation_w: f64, load_w: f64) -> StepFlow {
        let generated_j = generation_w * dt_s;
        let consumed_j = load_w * dt_s;
        let raw = self.energy_j + (generated_j - consumed_j);
        let (energy, spilled_j, unmet_j) = if raw > self.capacity_j {
            (self.capacity_j, raw - self.capacity_j, 0.0)
        } else if raw < 0.0 {
            (0.0, 0.0, -raw)
        } else {
            (raw, 0.0, 0.0)
        };
        self.energy_j = energy;
        StepFlow {
            generated_j,
            consumed_j,
            spilled_j,
            unmet_j,
        }
    }
}

fn default_solar() -> f64 {
    SOLAR_CONSTANT_W_M2
}

/// Power loads of the devices \[W\], summed by the plant over what is powered.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Loads {
    /// Always-on consumers (computers, radio, heaters) \[W\].
    pub base_w: f64,
    /// The always-on consumers once the platform has shed to survival at the ADCS' request
    /// (the OBC in its low-power mode, the receiver only, the battery heater) \[W\]; absent:
    /// `base_w` (nothing is shed).
    #[serde(default)]
    pub survival_base_w: Option<f64>,
    /// Coarse gyro \[W\].
    pub gyro_coarse_w: f64,
    /// Precise gyro \[W\].
    pub gyro_precise_w: f64,
    /// Sun sensor \[W\].
    pub sun_sensor_w: f64,
    /// Inner magnetometer \[W\].
    pub mag_inner_w: f64,
    /// Outer magnetometer \[W\].
    pub mag_outer_w: f64,
    /// Star tracker \[W\].
    pub star_tracker_w: f64,
    /// Magnetorquers while driven \[W\].
    pub magnetorquers_w: f64,
    /// Each powered reaction wheel \[W\].
    pub wheel_w: f64,
}

/// `[power]` of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PowerParams {
    /// Battery capacity \[Wh\].
    pub capacity_wh: f64,
    /// State of charge at the start, 0…1.
    pub initial_level: f64,
    /// Irradiance at 1 AU \[W/m²\] (default 1361).
    #[serde(default = "default_solar")]
    pub solar_constant_w_m2: f64,
    /// Panels generating while the solar panels are stowed.
    pub panels_stowed: Vec<SolarPanel>,
    /// Panels generating once deployed.
    pub panels_deployed: Vec<SolarPanel>,
    /// Device loads.
    pub loads: Loads,
}

impl PowerParams {
    /// Checks every number.
    ///
    /// # Errors
    /// The first refused field, by its scenario path.
    pub fn validate(&self) -> Result<(), PowerError> {
        Battery::new(self.capacity_wh, self.initial_level)?;
        if !(self.solar_constant_w_m2.is_finite() && self.solar_constant_w_m2 >= 0.0) {
            return Err(bad(
                "power.solar_constant_w_m2",
                "expected a finite irradiance >= 0 [W/m^2]",
            ));
        }
        for (name, set) in [
            ("power.panels_stowed", &self.panels_stowed),
            ("power.panels_deployed", &self.panels_deployed),
        ] {
            for p in set.iter() {
                let n = Vector3::from(p.normal_b);
                if !(n.iter().all(|c| c.is_finite()) && n.norm() > 0.0) {
                    return Err(bad(name, "normal_b: expected a finite, non-zero vector"));
                }
                if !(p.area_m2.is_finite() && p.area_m2 >= 0.0) {
                    return Err(bad(name, "area_m2: expected a finite area >= 0 [m^2]"));
                }
                if !(p.efficiency.is_finite() && (0.0..=1.0).contains(&p.efficiency)) {
                    return Err(bad(name, "efficiency: expected a value in [0, 1]"));
                }
            }
        }
        let l = &self.loads;
        for (name, v) in [
            ("power.loads.base_w", l.base_w),
            ("power.loads.gyro_coarse_w", l.gyro_coarse_w),
            ("power.loads.gyro_precise_w", l.gyro_precise_w),
            ("power.loads.sun_sensor_w", l.sun_sensor_w),
            ("power.loads.mag_inner_w", l.mag_inner_w),
            ("power.loads.mag_outer_w", l.mag_outer_w),
            ("power.loads.star_tracker_w", l.star_tracker_w),
            ("power.loads.magnetorquers_w", l.magnetorquers_w),
            ("power.loads.wheel_w", l.wheel_w),
            (
                "power.loads.survival_base_w",
                l.survival_base_w.unwrap_or(l.base_w),
            ),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(name, "expected a finite power >= 0 [W]"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
