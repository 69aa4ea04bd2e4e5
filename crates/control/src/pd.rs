//! Non-linear PD quaternion regulation (thesis §10.1, eq. 146–154).
//!
//! # What is modelled
//! Eq. 146 (from Markley & Crassidis):
//! `L_control = K_p sign(δq̄₄) δq̄₁:₃ + K_d (1 + δq̄₁:₃ᵀ δq̄₁:₃) ω_local`,
//! with the gains of eq. 153 generalised to three axes as in eq. 154,
//! `K_p = 2 J ω_n²`, `K_d = 2 J ζ ω_n`, `J` the inertia estimate (full 3×3 matrix; for a
//! diagonal `J` these are the per-axis gains `2 J_ii ω_n²`, `2 J_ii ζ ω_n`).
//!
//! - `L_control` is the torque the motors apply to the wheels; the body feels `−L_control`
//!   (docs/design-notes.md §2, "no minus sign" in the thesis). For small errors the body obeys
//!   `J δθ̈ = −K_p δθ/2 − K_d δθ̇`, i.e. `δθ̈ + 2ζω_n δθ̇ + ω_n² δθ = 0` (eq. 151–152) — exactly
//!   decoupled even for a non-diagonal `J`, because the gains carry the full `J`.
//! - `sign(δq̄₄)` (anti-unwinding) uses `sign(0) = +1`.
//! - `ω_local` is the body rate relative to the desired frame (which is fixed in LVLH), in
//!   **estimated-body components**: `ω_local = ω_BI − A(δq̄) ω_ref_d`, where `ω_ref_d` is the
//!   rate of the desired frame w.r.t. GCI in desired-body components
//!   ([`crate::target::TargetAttitude`]). Derivation: the relative rate of two frames is the
//!   difference of their rates w.r.t. GCI expressed in one frame; `A(δq̄)` carries desired-body
//!   components to body components; and the desired frame co-rotates with LVLH, so its GCI rate
//!   is the LVLH rate, `ω_ref_d = A(q̄_attitude) ω_LI^L`. Equivalently `A(q̂) A(q̄_LVLH-GCI)ᵀ ω_LI^L`.
//!   When the body is at rest in LVLH, `ω_local = 0`.
//!
//! # Assumptions and limitations
//! - No integral action (the thesis' choice: disturbances are small).
//! - No feed-forward of the orbital-rate gyroscopic torque or of commanded-angle rates.
//! - The distortion of the distribution (eq. 155–159) is not compensated here; see
//!   [`crate::distortion`].

use crate::target::TargetAttitude;
use crate::{ControlError, check_finite_vec, check_positive, sign_nonzero};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// Natural frequency of the thesis' dynamic (fine pointing) set \[rad/s\] (§10.1).
pub const DYNAMIC_OMEGA_N_RAD_S: f64 = 0.1;
/// Damping ratio of the thesis' dynamic set (§10.1: no overshoot in most manoeuvres).
pub const DYNAMIC_ZETA: f64 = 1.5;
/// Natural frequency of the thesis' cruise (stand-by) set \[rad/s\] (§10.1).
pub const CRUISE_OMEGA_N_RAD_S: f64 = 0.01;
/// Damping ratio of the thesis' cruise set (§10.1).
pub const CRUISE_ZETA: f64 = 3.0;

/// Proportional and derivative gain matrices of eq. 146.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PdGains {
    /// `K_p` \[N m\] (per unit of quaternion vector part).
    pub kp_nm: Matrix3<f64>,
    /// `K_d` \[N m s\].
    pub kd_nms: Matrix3<f64>,
}

impl PdGains {
    /// Gains from the desired response, eq. 153/154: `K_p = 2 J ω_n²`, `K_d = 2 J ζ ω_n`.
    ///
    /// # Errors
    /// A non-positive or non-finite `omega_n_rad_s` or `zeta`, or an inertia estimate that is
    /// not finite, symmetric and positive definite.
    pub fn from_response(
        inertia_kg_m2: &Matrix3<f64>,
        omega_n_rad_s: f64,
        zeta: f64,
    ) -> Result<Self, ControlError> {
        check_positive("omega_n_rad_s", omega_n_rad_s)?;
        check_positive("zeta", zeta)?;
        check_inertia(inertia_kg_m2)?;
        Ok(Self {
            kp_nm: inertia_kg_m2 * (2.0 * omega_n_rad_s * omega_n_rad_s),
            kd_nms: inertia_kg_m2 * (2.0 * zeta * omega_n_rad_s),
        })
    }

    /// The thesis' dynamic set, `ω_n = 0.1 rad/s`, `ζ = 1.5`.
    ///
    /// # Errors
    /// As [`PdGains::from_response`].
    pub fn dynamic(inertia_kg_m2: &Matrix3<f64>) -> Result<Self, ControlError> {
        Self::from_response(inertia_kg_m2, DYNAMIC_OMEGA_N_RAD_S, DYNAMIC_ZETA)
    }

    /// The thesis' cruise set, `ω_n = 0.01 rad/s`, `ζ = 3`.
    ///
    /// # Errors
    /// As [`PdGains::from_response`].
    pub fn cruise(inertia_kg_m2: &Matrix3<f64>) -> Result<Self, ControlError> {
        Self::from_response(inertia_kg_m2, CRUISE_OMEGA_N_RAD_S, CRUISE_ZETA)
    }
}

/// Checks that an inertia estimate is finite, symmetric and positive definite.
pub(crate) fn check_inertia(j: &Matrix3<f64>) -> Result<(), ControlError> {
    if !j.iter().all(|x| x.is_finite()) {
        return Err(ControlError::NonFinite {
            field: "inertia_kg_m2",
        });
    }
    let asym = (j - j.transpose()).abs().max();
    if asym > 1e-9 * j.abs().max() {
        return Err(ControlError::Invalid {
            field: "inertia_kg_m2 asymmetry",
            value: asym,
            expected: "a symmetric matrix",
        });
    }
    // Fast path (this runs every step in every wheel node): Sylvester's criterion on the lower
    // triangle, which the eigenvalue solver also reads. Leading minors above 1e-12 of their
    // scale are positive beyond any rounding, and then so is every eigenvalue; anything closer
    // to singular is decided by the eigenvalues as before.
    let (a, b, c) = (j[(0, 0)], j[(1, 0)], j[(2, 0)]);
    let (d, e, f) = (j[(1, 1)], j[(2, 1)], j[(2, 2)]);
    let m2 = a * d - b * b;
    let m3 = a * (d * f - e * e) - b * (b * f - e * c) + c * (b * e - d * c);
    let scale = j.abs().max();
    if a > 1e-12 * scale && m2 > 1e-12 * scale * scale && m3 > 1e-12 * scale * scale * scale {
        return Ok(());
    }
    let lmin = j.symmetric_eigenvalues().min();
    if lmin <= 0.0 {
        return Err(ControlError::Invalid {
            field: "inertia_kg_m2 smallest eigenvalue",
            value: lmin,
            expected: "a positive definite matrix",
        });
    }
    Ok(())
}

/// Eq. 146 on a given error quaternion and relative rate: the motor-on-wheel torque \[N m\].
pub fn pd_torque(
    gains: &PdGains,
    dq: &UnitQuaternion<f64>,
    omega_local_b_rad_s: &Vector3<f64>,
) -> Vector3<f64> {
    let v = dq.imag();
    gains.kp_nm * (v * sign_nonzero(dq.w))
        + gains.kd_nms * (omega_local_b_rad_s * (1.0 + v.norm_squared()))
}

/// What the PD law computed in one evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PdOutput {
    /// `L_control`, the torque the motors should apply to the wheels, body components \[N m\];
    /// the body feels its opposite.
    pub torque_nm: Vector3<f64>,
    /// The error quaternion `δq̄` of eq. 145.
    pub dq: UnitQuaternion<f64>,
    /// `ω_local`, the body rate relative to the desired frame, body components \[rad/s\].
    pub omega_local_b_rad_s: Vector3<f64>,
}

/// One evaluation of eq. 146 from the attitude bus: estimate `q_est_bi`, body rate w.r.t. GCI
/// `omega_bi_b_rad_s` (body components) and the target.
///
/// # Errors
/// A non-finite rate.
pub fn pd_control(
    gains: &PdGains,
    q_est_bi: &UnitQuaternion<f64>,
    omega_bi_b_rad_s: &Vector3<f64>,
    target: &TargetAttitude,
) -> Result<PdOutput, ControlError> {
    check_finite_vec("omega_bi_b_rad_s", omega_bi_b_rad_s)?;
    let dq = target.error(q_est_bi);
    let omega_local = omega_bi_b_rad_s - target.reference_rate_b(&dq);
    Ok(PdOutput {
        torque_nm: pd_torque(gains, &dq, &omega_local),
        dq,
        omega_local_b_rad_s: omega_local,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Sylvester fast path accepts exactly what the eigenvalue test accepts, over positive
    /// definite, indefinite, singular and nearly singular inertias (rotated, so that the
    /// off-diagonal terms matter).
    #[test]
    fn the_inertia_check_agrees_with_the_smallest_eigenvalue() {
        let r = nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1).into_inner();
        let cases = [
            [1.9, 5.6, 5.3],
            [1e-3, 2e-3, 3e-3],
            [4.0, 1e-6, 4.0],
            [4.0, 1e-13, 4.0],
            [4.0, 0.0, 4.0],
            [4.0, -1e-6, 4.0],
            [-1.0, 2.0, 3.0],
            [1.0, 1.0, -1e-3],
        ];
        for diag in cases {
            let j = r * Matrix3::from_diagonal(&Vector3::from(diag)) * r.transpose();
            let want = j.symmetric_eigenvalues().min() > 0.0;
            assert_eq!(check_inertia(&j).is_ok(), want, "{diag:?}");
        }
        // A zero matrix and a non-finite one are refused.
        assert!(check_inertia(&Matrix3::zeros()).is_err());
        assert!(check_inertia(&Matrix3::from_element(f64::NAN)).is_err());
    }
}
