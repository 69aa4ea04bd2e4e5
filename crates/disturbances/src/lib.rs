//! Disturbance torques and Earth albedo of the thesis, chapter 6 (text lines ~736–996) with the
//! spacecraft geometry of §3.
//!
//! | module | what | thesis |
//! |---|---|---|
//! | [`geometry`] | body box, wings (stowed/deployed), centre-of-mass offset, the flat panels | §3, table 2, fig. 17, eq. 72 |
//! | [`mass`] | inertia of a uniform box plus two thin wing plates (the thesis lost its inertia matrices) | §3 |
//! | [`raytrace`] | which part of each panel sees the flow (or the Sun): grid sampling and ray–plate tests | eq. 66–73 (RTP method) |
//! | [`gravity_gradient`] | `L = 3μ/r³ n × J n` | eq. 53 (with its printing error fixed) |
//! | [`aero`] | free-molecular panel forces (Schamberg, diffuse re-emission), drag coefficient | eq. 54–78 |
//! | [`srp`] | solar radiation pressure on the same panels, and the torque budget at 500 km | neglected in §6, future work §13.2 |
//! | [`mod@albedo`] | Earth-reflected sunlight for the coarse sun sensor | eq. 79–82 (sign fixed) |
//! | [`study`] | optimal pitch where gravity-gradient and aerodynamic pitch torques cancel | §6.4, figs. 21–24 |
//!
//! # Frames and units
//! - Body frame as the thesis (§4.4.1): x ahead, y right, z down (nadir when aligned with LVLH);
//!   origin at the centre of mass. Every `_b` vector is in body components.
//! - SI inside: metres, kilograms, seconds, newtons, radians. Degrees appear only in the study's
//!   report rows (`pitch_deg`).
//! - Attitude conventions are those of `adcs-attitude` (scalar-last thesis quaternions mapped onto
//!   nalgebra; `A(q)` body ← reference). The models here take body-frame vectors, so the caller
//!   turns reference vectors into body vectors once with `adcs_attitude::to_body`.
//!
//! # Thesis errors met here (the code implements the corrected physics)
//! - eq. 53, second row: the pitch torque is `(J₃ − J₁) cos θ sin θ cos φ` (expand `n × J n` with
//!   `n = A₃₂₁ ẑ`), printed `(J₃ − J₂)`; the angle the thesis calls ψ in eq. 53 is the roll angle.
//! - eq. 65 contradicts eq. 59: eq. 59 adds the re-emitted normal momentum to the incident one
//!   (both push the plate inwards), eq. 65 subtracts it. See [`aero`].
//! - eq. 82 prints `a (s·n) n` with `n` the nadir vector; `s·n` is negative over the sunlit
//!   hemisphere, so the printed form points the albedo away from the Earth. See [`mod@albedo`].
//! - Table 2 prints the wing width as 4×292 mm; the text says 4×219 mm. We use 4×219 mm: a
//!   219 mm segment folds flat against the 250 mm high side face, a 292 mm one would not.

pub mod aero;
pub mod albedo;
pub mod geometry;
pub mod gravity_gradient;
pub mod mass;
pub mod raytrace;
pub mod srp;
pub mod study;

pub use aero::{AeroParams, ForceTorque, GasSurfaceModel, aero_force_torque, drag_coefficient};
pub use albedo::{Albedo, AlbedoParams, albedo, light_vector_over_solar_constant};
pub use geometry::{
    BodyBox, Geometry, Panel, PanelId, SurfaceOptics, SurfaceOpticsSet, WingState, Wings,
};
pub use gravity_gradient::{gravity_gradient_torque, gravity_gradient_torque_from_position};
pub use mass::MassModel;
pub use raytrace::{Exposure, Resolution, exposures, exposures_sampled};
pub use srp::{TorqueBudget, srp_force_torque, torque_budget};
pub use study::{PitchRow, PitchStudy, PitchStudyInput, pitch_study, pitch_torques};

/// Earth's gravitational parameter μ \[m³/s²\], equatorial radius \[m\] (to turn an altitude into
/// an orbit radius) and rotation rate ω_E \[rad/s\] (for the co-rotating atmosphere `ω_E × r`):
/// the workspace's one source, `adcs_environment::constants`, re-exported.
pub use adcs_environment::constants::{MU_EARTH_M3_S2, OMEGA_EARTH_RAD_S, R_EARTH_EQUATORIAL_M};

/// Why a disturbance model refused its inputs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DisturbanceError {
    /// A scalar parameter is outside its physical range.
    #[error("{field} is {value}; expected {expected}")]
    InvalidParameter {
        /// Which field or argument (key path for configuration structs).
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// What would have been accepted, with the unit.
        expected: &'static str,
    },
    /// A direction was requested from a vector that is zero or not finite.
    #[error("{field} is {norm} long; expected a finite non-zero vector")]
    BadVector {
        /// Which argument.
        field: &'static str,
        /// Its norm.
        norm: f64,
    },
    /// A count (grid resolution, fold count) is out of range.
    #[error("{field} is {value}; expected {expected}")]
    InvalidCount {
        /// Which field.
        field: &'static str,
        /// The rejected value.
        value: usize,
        /// What would have been accepted.
        expected: &'static str,
    },
}

/// Checks that `value` is finite and inside `[lo, hi]`.
pub(crate) fn check_range(
    field: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    expected: &'static str,
) -> Result<f64, DisturbanceError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(DisturbanceError::InvalidParameter {
            field,
            value,
            expected,
        })
    }
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn check_positive(
    field: &'static str,
    value: f64,
    expected: &'static str,
) -> Result<f64, DisturbanceError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(DisturbanceError::InvalidParameter {
            field,
            value,
            expected,
        })
    }
}

/// Unit vector of a finite non-zero vector.
pub(crate) fn unit(
    field: &'static str,
    v: &nalgebra::Vector3<f64>,
) -> Result<nalgebra::Unit<nalgebra::Vector3<f64>>, DisturbanceError> {
    let norm = v.norm();
    if norm.is_finite() && norm > 0.0 {
        Ok(nalgebra::Unit::new_unchecked(v / norm))
    } else {
        Err(DisturbanceError::BadVector { field, norm })
    }
}

#[cfg(test)]
mod tests;
