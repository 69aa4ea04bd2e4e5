//! The matrices of a reaction-wheel assembly, computed from its axes (thesis §7.6.1 and §9).
//!
//! The layouts (4- and 6-wheel pyramids of eq. 98/134/138, two 4-wheel pyramids, the
//! orthogonal triad, any list) and the matrices of their axes live in one place,
//! `adcs_actuators::assembly` ([`WheelAssembly`], re-exported here with [`distortion_of`] and
//! [`RANK_TOLERANCE`]). This module adds what the control laws need on a list of unit axes:
//!
//! `D = [w₁ … w_n]` is the 3×n matrix of unit spin axes in body components (eq. 99: the body
//! feels `−D u` for motor-on-wheel torques `u`). From it:
//! - the distortion of the dot distribution, `𝔻 = D Dᵀ` ([`distortion_of`]; docs/design-notes.md §3 on
//!   eq. 133: the general distortion is this full 3×3 matrix, since the dot law commands
//!   `u = Dᵀ L` and the wheels deliver `D Dᵀ L`; it reduces to eq. 136 and 140 for symmetric
//!   pyramids and is non-diagonal after a wheel loss);
//! - the minimum-norm pseudo-inverse `Dᵖ = Dᵀ (D Dᵀ)⁻¹` (eq. 101, [`pseudo_inverse_of`], with
//!   [`ControlError`]);
//! - the registry `(id, axis)` sorted by id that the registry allocator reads ([`registry`]).
//!
//! Typical use: `WheelAssembly::pyramid4(γ).distortion_matrix()` or `distortion_of(&axes)`.
//!
//! # Limitations
//! - Axes only: no wheel inertia, torque or momentum limits (those belong to the actuator model).

use crate::ControlError;
use adcs_actuators::ActuatorError;
use nalgebra::{DMatrix, Unit, Vector3};

pub(crate) use adcs_actuators::assembly::gram_pseudo_inverse;
pub use adcs_actuators::assembly::{RANK_TOLERANCE, WheelAssembly, WheelAxis, distortion_of};

/// Identifier of one reaction wheel; registries are sorted by it (docs/design-notes.md §4: sums in wheel-id order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct WheelId(pub u32);

/// The registry of an assembly: `(id, unit axis)` pairs sorted by id, as
/// [`crate::distribution::RegistryAllocator`] reads it.
pub fn registry(assembly: &WheelAssembly) -> Vec<(WheelId, Unit<Vector3<f64>>)> {
    let mut out: Vec<(WheelId, Unit<Vector3<f64>>)> = assembly
        .wheels()
        .iter()
        .map(|w| (WheelId(w.id), w.axis_b))
        .collect();
    out.sort_by_key(|(id, _)| *id);
    out
}

/// `Dᵀ (D Dᵀ)⁻¹`, n×3, rows in axis order: `adcs_actuators::assembly::pseudo_inverse_of` with the
/// control error type.
///
/// # Errors
/// [`ControlError::EmptyAssembly`], [`ControlError::NonFinite`] for an axis with a NaN or
/// infinite component (e.g. a layout generated from a non-finite angle), or
/// [`ControlError::SingularAssembly`].
pub fn pseudo_inverse_of(axes: &[Unit<Vector3<f64>>]) -> Result<DMatrix<f64>, ControlError> {
    adcs_actuators::assembly::pseudo_inverse_of(axes).map_err(|e| match e {
        ActuatorError::EmptyAssembly => ControlError::EmptyAssembly,
        ActuatorError::RankDeficient { rank, .. } => ControlError::SingularAssembly { rank },
        _ => ControlError::NonFinite {
            field: "wheel axis",
        },
    })
}
