//! Control laws of the thesis, chapters 9–10, for the Infante ADCS simulator: the decentralized
//! reaction-wheel architecture and everything a wheel node, the magnetorquer node or the mode
//! manager computes from the attitude bus.
//!
//! This is a pure library: plain functions and small structs, SI units, no I/O, no clock reads.
//!
//! | module | what | thesis |
//! |---|---|---|
//! | [`assembly`] | `𝔻 = D Dᵀ`, pseudo-inverse and registry of an assembly's axes (the layouts are `adcs_actuators::assembly`, re-exported) | eq. 99–101, 133 |
//! | [`target`] | target attitude from 1-2-3 Euler commands in LVLH, error quaternion, reference rate | eq. 141–145 |
//! | [`pd`] | non-linear PD quaternion law with anti-unwinding, gains from `(ωn, ζ)` | eq. 146–154 |
//! | [`distribution`] | dot (eq. 132), central pseudo-inverse (eq. 101–102), registry minimum-norm, blind adaptive row | eq. 101–102, 132 |
//! | [`distortion`] | `𝔻` principal directions, effective `ωn`/`ζ`, linearised closed-loop eigenvalues, angle sweeps (figs 47, 49) | eq. 133–140, 155–162 |
//! | [`detumble`] | gyro feedback, B-dot and bang-bang detumbling, `k*`, dipole saturation, duty cycle (re-exported from `adcs_actuators::magnetorquer`) | eq. 163–171, table 8 |
//! | [`momentum`] | magnetic desaturation, attitude (pitch) desaturation, blind null-space momentum management | eq. 172–179 |
//!
//! # Sign convention, end to end (docs/design-notes.md §2)
//!
//! The control torque `L_control` of eq. 146/154 is the torque **the motor applies to the wheel**;
//! the body feels `−L_control` (eq. 21: `L − L^w`). That is why eq. 146 carries no minus sign.
//! Every distribution law here returns motor-on-wheel torques `u_l` with `Σ_l w_l u_l` the
//! motor-on-wheel torque vector, so the body torque from the wheels is `−Σ_l w_l u_l`.
//! Magnetic dipoles (detumbling, desaturation) are the opposite case: `L_mag = m × B` acts on
//! the body directly.
//!
//! Quaternions follow `adcs-attitude`: an nalgebra [`nalgebra::UnitQuaternion`] holds the thesis'
//! scalar-last `q̄`, the thesis product `q ⊗ p` is [`adcs_attitude::thesis_product`], and
//! `A(q)` (reference → body) is [`adcs_attitude::attitude_matrix`].

pub mod assembly;
pub mod detumble;
pub mod distortion;
pub mod distribution;
pub mod momentum;
pub mod pd;
pub mod target;

use nalgebra::Vector3;

/// Why a control computation was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// A scalar parameter or input is outside its valid range.
    #[error("{field} is {value}; expected {expected}")]
    Invalid {
        /// Name of the offending field, with its unit.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A vector or matrix input has a NaN or infinite component.
    #[error("{field} has a non-finite component; expected finite numbers")]
    NonFinite {
        /// Name of the offending field.
        field: &'static str,
    },
    /// A wheel axis is too short to be normalised.
    #[error("wheel axis {index} has norm {norm:e}; expected a non-zero direction")]
    ZeroAxis {
        /// Zero-based position of the axis in the list.
        index: usize,
        /// Norm of the rejected axis.
        norm: f64,
    },
    /// The assembly has no wheel.
    #[error("the assembly has no wheel; expected at least one axis")]
    EmptyAssembly,
    /// The axes do not span the three body directions, so `D Dᵀ` is not invertible.
    #[error("the wheel axes span only {rank} body direction(s); expected 3 for an invertible D·Dᵀ")]
    SingularAssembly {
        /// Numerical rank of `D Dᵀ`.
        rank: usize,
    },
    /// The wheel registry is not strictly sorted by wheel id.
    #[error(
        "wheel registry entry {index} (id {id}) is not strictly after the previous id; expected a list sorted by id without duplicates"
    )]
    RegistryNotSorted {
        /// Zero-based position of the offending entry.
        index: usize,
        /// Its wheel id.
        id: u32,
    },
    /// The wheel registry does not list the wheel that reads it.
    #[error("wheel {id} is not in the registry; expected the reading wheel to be listed")]
    OwnWheelMissing {
        /// The reading wheel's id.
        id: u32,
    },
    /// The magnetic field is too weak to build a dipole command.
    #[error("{field} has norm {norm_t:e} T; expected a measured field above {min_t:e} T")]
    WeakField {
        /// Name of the offending field.
        field: &'static str,
        /// Its norm \[T\].
        norm_t: f64,
        /// The smallest accepted norm \[T\].
        min_t: f64,
    },
    /// A law needs an input the caller did not supply.
    #[error("{field} is absent; the {law} law needs it")]
    MissingInput {
        /// Name of the missing input.
        field: &'static str,
        /// The law that needs it.
        law: &'static str,
    },
}

/// Checks a scalar that must be finite and `> 0`.
pub(crate) fn check_positive(field: &'static str, value: f64) -> Result<(), ControlError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ControlError::Invalid {
            field,
            value,
            expected: "a finite value > 0",
        })
    }
}

/// Checks a scalar that must be finite and `>= 0`.
pub(crate) fn check_non_negative(field: &'static str, value: f64) -> Result<(), ControlError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ControlError::Invalid {
            field,
            value,
            expected: "a finite value >= 0",
        })
    }
}

/// Checks a vector whose components must all be finite.
pub(crate) fn check_finite_vec(field: &'static str, v: &Vector3<f64>) -> Result<(), ControlError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(ControlError::NonFinite { field })
    }
}

/// `sign(x)` with `sign(0) = +1`: the convention of the anti-unwinding term (eq. 146) and of the
/// blind momentum management (eq. 179), where a zero must still pick one of the two branches.
pub(crate) fn sign_nonzero(x: f64) -> f64 {
    if x < 0.0 { -1.0 } else { 1.0 }
}
