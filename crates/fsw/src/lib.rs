//! Flight-software logic of the ADCS nodes of the decentralized architecture (thesis chapter 9,
//! fig. 45), as plain deterministic code.
//!
//! Each node is a struct built from its configuration, `XNode::new(&XConfig) -> Result<Self,
//! FswError>`, with one `step` method that takes the bus messages of one lockstep step and returns
//! the messages it publishes. There is no I/O, no clock, no thread and no transport here: the
//! lockstep engine (in one process) or a thin iceoryx2 adapter (one process per node) feeds the
//! same code, so both give bit-identical outputs. Identical inputs give identical outputs: no
//! random numbers, no hash-map iteration, sums in wheel-id order.
//!
//! | node | computes | thesis | inputs | outputs |
//! |---|---|---|---|---|
//! | [`WheelNode`] (one per wheel) | PD law, own share (dot or registry row), blind momentum management, limits | eq. 132, 146–154, 178–179 | [`AttitudeBus`], own [`WheelTelemetry`], optional [`ModeState`], optional registry | [`WheelCommand`], [`WheelStatus`] |
//! | [`AdsNode`] | MEKF with gyro switching, TRIAD / star-tracker initialisation, LVLH or inertial target, gains, regulation flag | §8, eq. 141–145, 180 | [`SensorFrame`], optional [`ModeState`], optional [`DipoleCommand`], [`Truth`] in perfect navigation | [`AttitudeBus`] |
//! | [`MtqNode`] | detumbling (B-dot, gyro, bang-bang), magnetic desaturation, 2 s / 2 s / 1 s duty cycle | eq. 163–174 | [`SensorFrame`], [`AttitudeBus`], [`WheelStatus`] slice, [`ModeState`] | [`DipoleCommand`] |
//! | [`ModesNode`] | the eight parallel state machines of ch. 11 as data tables (or the minimal DETUMBLE ⇄ POINTING table) | §11, figs 69–79, tables 9–11, eq. 180–181 | [`AttitudeBus`], [`SensorFrame`] (battery, device status) | [`ModeState`] (table 9 flags, attitude command) |
//!
//! # Conventions
//! - SI units inside and in every configuration field name (`max_torque_nm`, `dwell_s`).
//! - Quaternions on the bus are the thesis' scalar-last `[q1, q2, q3, q4]`; inside they are
//!   nalgebra [`nalgebra::UnitQuaternion`]s mapped by `adcs-attitude`.
//! - Wheel torques are motor-on-wheel (eq. 146 has no minus sign; the body feels the opposite,
//!   docs/design-notes.md §2). Dipoles act on the body directly (`L = m × B`).
//! - Every output message is stamped with the step number passed to `step`. The engine matches
//!   inputs by step (docs/design-notes.md §4); a node uses what it is given and never looks for a "latest" sample.
//! - Absent inputs are `None` or a cleared `valid` bit, never zeros taken as data.
//!
//! # Configuration
//! Every configuration struct derives serde `Deserialize` with `deny_unknown_fields`, so a
//! scenario TOML can embed it; defaults are the thesis' values where the thesis gives one.

#[cfg(feature = "full")]
pub mod ads;
pub mod error;
pub mod fp;
#[cfg(feature = "full")]
pub mod modes;
#[cfg(feature = "full")]
pub mod mtq;
pub mod node;
pub mod wheel;

#[cfg(feature = "full")]
pub use ads::{AdsConfig, AdsNode, AdsOutputs};
pub use error::FswError;
#[cfg(feature = "full")]
pub use modes::{MainMode, ModesConfig, ModesNode};
#[cfg(feature = "full")]
pub use mtq::{MtqConfig, MtqNode, MtqOutputs};
pub use wheel::{WheelConfig, WheelInputs, WheelNode, WheelOutputs};

#[doc(no_inline)]
pub use adcs_messages::{
    AttitudeBus, DipoleCommand, ModeState, SensorFrame, Truth, WheelCommand, WheelStatus,
    WheelTelemetry,
};

use nalgebra::{Matrix3, Unit, Vector3};

/// A bus array as a vector.
pub(crate) fn vec3(a: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

/// A vector as a bus array.
pub(crate) fn arr3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Whether every component is finite.
pub(crate) fn finite(a: &[f64]) -> bool {
    a.iter().all(|x| x.is_finite())
}

/// Smallest accepted norm of a configured direction (wheel axis) before normalisation.
#[cfg_attr(not(feature = "full"), allow(dead_code))]
pub(crate) const MIN_AXIS_NORM: f64 = 1e-9;

/// A configured direction, normalised.
pub(crate) fn unit_axis(field: &'static str, a: &[f64; 3]) -> Result<Unit<Vector3<f64>>, FswError> {
    let v = vec3(a);
    if !finite(a) || v.norm() < MIN_AXIS_NORM {
        return Err(FswError::InvalidVector {
            field,
            expected: "a finite, non-zero direction",
        });
    }
    Ok(Unit::new_normalize(v))
}

/// Checks that a matrix is a physical inertia: finite, symmetric (1e-9 relative) and positive
/// definite (Cholesky succeeds).
#[cfg_attr(not(feature = "full"), allow(dead_code))]
pub(crate) fn check_inertia(field: &'static str, j: &Matrix3<f64>) -> Result<(), FswError> {
    let bad = FswError::InvalidVector {
        field,
        expected: "a finite, symmetric, positive definite inertia matrix [kg m^2]",
    };
    if !finite(j.as_slice()) {
        return Err(bad);
    }
    let asym = (j - j.transpose()).abs().max();
    if asym > 1e-9 * j.abs().max() || j.cholesky().is_none() {
        return Err(bad);
    }
    Ok(())
}

/// A row-major bus inertia `[kg m²]` as a matrix.
#[cfg_attr(not(feature = "full"), allow(dead_code))]
pub(crate) fn inertia_from_bus(a: &[f64; 9]) -> Matrix3<f64> {
    Matrix3::from_row_slice(a)
}

/// A matrix as the row-major bus layout.
#[cfg_attr(not(feature = "full"), allow(dead_code))]
pub(crate) fn inertia_to_bus(j: &Matrix3<f64>) -> [f64; 9] {
    let mut out = [0.0; 9];
    for r in 0..3 {
        for c in 0..3 {
            out[3 * r + c] = j[(r, c)];
        }
    }
    out
}
