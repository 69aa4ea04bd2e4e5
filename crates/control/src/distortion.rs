//! How the distribution distorts the control law (thesis §9 eq. 133–140, §10.2 eq. 155–162).
//!
//! # What is modelled
//! With the dot distribution the wheels deliver `𝔻 L` instead of `L`, `𝔻 = D Dᵀ` (docs/design-notes.md §3 on
//! eq. 133). Substituting eq. 154 (eq. 156–157): the loop sees `ω_n² 𝔻` and `ζ ω_n 𝔻` in
//! place of `ω_n²` and `ζ ω_n`. Along a principal direction of `𝔻` with eigenvalue `λ`:
//! `ω̌_n² = λ ω_n²` and `2 ζ̌ ω̌_n = 2 ζ ω_n λ`, so **`ω̌_n = √λ ω_n` and `ζ̌ = √λ ζ`** — the
//! thesis' eq. 158–159 (both scale with `√λ`; eq. 160 gives `√1.5 = 1.2247` for the 30°
//! pyramid). The thesis writes it per body axis, which is the same thing when `𝔻` is diagonal;
//! after a wheel loss `𝔻` is not diagonal and the principal directions are what matter. A
//! principal direction with `ζ̌ < 1` is flagged as under-damped (the thesis' warning about
//! removing wheels, §10.2).
//!
//! The eigenvalue part of this result is exact in the linearised loop for **any** inertia when
//! the gains carry the full `J` (eq. 154 as implemented in [`crate::pd`]): both feedback blocks
//! are then multiples of `J⁻¹ 𝔻 J`, which is similar to `𝔻`, so each eigenvalue `λ` of `𝔻`
//! gives the pair of roots of `s² + 2 ζ ω_n λ s + ω_n² λ = 0`. The mode shapes are the
//! principal directions of `𝔻` only when `J ∝ I` (or `J` commutes with `𝔻`). For gains built
//! otherwise, or for any torque map, use [`closed_loop_modes`], which builds the 6×6 linearised
//! attitude-error dynamics `x = [δθ; δθ̇]`,
//!
//! `J δθ̈ = −M (K_p δθ/2 + K_d δθ̇)`, i.e. `A = [[0, I], [−J⁻¹ M K_p/2, −J⁻¹ M K_d]]`,
//!
//! for any effective torque map `M` (`𝔻` for the dot law, `I` for the pseudo-inverse,
//! `D P` for any allocation `P`), and returns its eigenvalues, the stability margin
//! `−max Re λ` and the smallest modal damping ratio.
//!
//! # Assumptions and limitations
//! - Linearisation about zero error with small rates: `δq̄₁:₃ ≈ δθ/2`, `(1 + δq̄ᵀδq̄) ≈ 1`,
//!   gyroscopic coupling (orbital rate, wheel momentum) and disturbances neglected; with
//!   `ω₀ ≈ 1.1e-3 rad/s ≪ ω_n` this is the thesis' approximation.
//! - Continuous time: the 1 s zero-order hold of the flight software is not modelled (it
//!   costs phase margin when `ω_n Δt` is not small).
//! - Torque saturation is not modelled.

use crate::ControlError;
use crate::assembly::{WheelAssembly, distortion_of, pseudo_inverse_of};
use crate::pd::{PdGains, check_inertia};
use nalgebra::{Complex, Matrix3, Matrix6, SymmetricEigen, Vector3};

/// One principal direction of a symmetric distortion matrix and its effect on the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrincipalDirection {
    /// Eigenvalue `λ` of `𝔻` (dimensionless).
    pub eigenvalue: f64,
    /// Unit eigenvector, body components.
    pub direction_b: Vector3<f64>,
    /// `√λ`, the factor on both `ω_n` and `ζ` (eq. 158–159).
    pub scale: f64,
    /// `√λ ω_n` \[rad/s\].
    pub effective_omega_n_rad_s: f64,
    /// `√λ ζ`.
    pub effective_zeta: f64,
    /// `effective_zeta < 1`.
    pub underdamped: bool,
}

/// The effect of a distortion matrix on a PD design `(ω_n, ζ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DistortionReport {
    /// The (symmetrised) distortion matrix.
    pub matrix: Matrix3<f64>,
    /// Principal directions, largest eigenvalue first.
    pub principal: [PrincipalDirection; 3],
}

impl DistortionReport {
    /// Whether any principal direction is under-damped (`ζ̌ < 1`).
    pub fn any_underdamped(&self) -> bool {
        self.principal.iter().any(|p| p.underdamped)
    }
}

/// Principal directions of `𝔻` and the effective `ω_n`, `ζ` along each (eq. 157–159).
///
/// # Errors
/// Non-positive `omega_n_rad_s` or `zeta`, a non-finite matrix, or an eigenvalue `≤ 0` (a
/// direction the assembly cannot actuate).
pub fn distortion_report(
    distortion: &Matrix3<f64>,
    omega_n_rad_s: f64,
    zeta: f64,
) -> Result<DistortionReport, ControlError> {
    crate::check_positive("omega_n_rad_s", omega_n_rad_s)?;
    crate::check_positive("zeta", zeta)?;
    if !distortion.iter().all(|x| x.is_finite()) {
        return Err(ControlError::NonFinite {
            field: "distortion",
        });
    }
    let sym = (distortion + distortion.transpose()) * 0.5;
    let eig = SymmetricEigen::new(sym);
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let mut principal = [PrincipalDirection {
        eigenvalue: 0.0,
        direction_b: Vector3::zeros(),
        scale: 0.0,
        effective_omega_n_rad_s: 0.0,
        effective_zeta: 0.0,
        underdamped: false,
    }; 3];
    for (slot, &i) in principal.iter_mut().zip(&idx) {
        let lambda = eig.eigenvalues[i];
        if lambda <= 0.0 {
            return Err(ControlError::Invalid {
                field: "distortion eigenvalue",
                value: lambda,
                expected: "a positive eigenvalue (every direction actuated)",
            });
        }
        let scale = lambda.sqrt();
        *slot = PrincipalDirection {
            eigenvalue: lambda,
            direction_b: eig.eigenvectors.column(i).into_owned(),
            scale,
            effective_omega_n_rad_s: scale * omega_n_rad_s,
            effective_zeta: scale * zeta,
            underdamped: scale * zeta < 1.0,
        };
    }
    Ok(DistortionReport {
        matrix: sym,
        principal,
    })
}

/// Linearised closed-loop modes of the PD law with an effective torque map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedLoopModes {
    /// The six eigenvalues of the 6×6 error dynamics \[rad/s\], sorted by real part, then
    /// imaginary part.
    pub eigenvalues: [Complex<f64>; 6],
    /// `−max Re λ` \[rad/s\]: positive iff asymptotically stable; the slowest decay rate.
    pub stability_margin_rad_s: f64,
    /// The smallest modal damping ratio `−Re λ / |λ|` (1 for real eigenvalues of a stable loop).
    pub min_damping_ratio: f64,
}

impl ClosedLoopModes {
    /// Whether every mode decays.
    pub fn is_stable(&self) -> bool {
        self.stability_margin_rad_s > 0.0
    }
}

/// The 6×6 state matrix `A` of the linearised error dynamics for `x = [δθ; δθ̇]`
/// (see the module doc).
///
/// # Errors
/// An inertia estimate that is not symmetric positive definite, or a non-finite map.
pub fn closed_loop_matrix(
    torque_map: &Matrix3<f64>,
    inertia_kg_m2: &Matrix3<f64>,
    gains: &PdGains,
) -> Result<Matrix6<f64>, ControlError> {
    check_inertia(inertia_kg_m2)?;
    if !torque_map.iter().all(|x| x.is_finite()) {
        return Err(ControlError::NonFinite {
            field: "torque_map",
        });
    }
    let j_inv = inertia_kg_m2.try_inverse().ok_or(ControlError::Invalid {
        field: "inertia_kg_m2 determinant",
        value: inertia_kg_m2.determinant(),
        expected: "an invertible matrix",
    })?;
    let stiff = -(j_inv * torque_map * gains.kp_nm) * 0.5;
    let damp = -(j_inv * torque_map * gains.kd_nms);
    let mut a = Matrix6::zeros();
    a.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&Matrix3::identity());
    a.fixed_view_mut::<3, 3>(3, 0).copy_from(&stiff);
    a.fixed_view_mut::<3, 3>(3, 3).copy_from(&damp);
    Ok(a)
}

/// Eigenvalues, stability margin and minimum damping of [`closed_loop_matrix`].
///
/// # Errors
/// As [`closed_loop_matrix`].
pub fn closed_loop_modes(
    torque_map: &Matrix3<f64>,
    inertia_kg_m2: &Matrix3<f64>,
    gains: &PdGains,
) -> Result<ClosedLoopModes, ControlError> {
    let a = closed_loop_matrix(torque_map, inertia_kg_m2, gains)?;
    let ev = a.complex_eigenvalues();
    let mut eigenvalues = [Complex::new(0.0, 0.0); 6];
    for (slot, v) in eigenvalues.iter_mut().zip(ev.iter()) {
        *slot = *v;
    }
    eigenvalues.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    let max_re = eigenvalues
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max);
    let min_damping_ratio = eigenvalues
        .iter()
        .map(|l| {
            let m = l.norm();
            if m > 0.0 { -l.re / m } else { 0.0 }
        })
        .fold(f64::INFINITY, f64::min);
    Ok(ClosedLoopModes {
        eigenvalues,
        stability_margin_rad_s: -max_re,
        min_damping_ratio,
    })
}

/// One row of the distribution-vs-inclination study of figs 47 (4 wheels) and 49 (6 wheels).
///
/// The "xy" entries are those of the first wheel (wheel 1, axis `(cos γ, 0, sin γ)` in every pyramid) along
/// body x, the "z" entries along body z; the distortion is the diagonal of `𝔻`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepRow {
    /// Inclination angle \[rad\].
    pub angle_rad: f64,
    /// Dot distribution coefficient of wheel 0 along x, `D^dot₀ₓ = w₀ₓ` (red curve, xy).
    pub dot_xy: f64,
    /// Pseudo-inverse coefficient of wheel 0 along x, `Dᵖ₀ₓ` (blue curve, xy).
    pub pinv_xy: f64,
    /// Dot coefficient of wheel 0 along z (red curve, z).
    pub dot_z: f64,
    /// Pseudo-inverse coefficient of wheel 0 along z (blue curve, z).
    pub pinv_z: f64,
    /// `𝔻ₓₓ` (= `dot_xy / pinv_xy` for the symmetric pyramids, eq. 133).
    pub distortion_xy: f64,
    /// `𝔻_zz`.
    pub distortion_z: f64,
}

impl SweepRow {
    /// Relative torque distortion in xy, `(𝔻ₓₓ − 1)·100` \[%\] (lower panels of figs 47 and 49).
    pub fn distortion_xy_percent(&self) -> f64 {
        (self.distortion_xy - 1.0) * 100.0
    }

    /// Relative torque distortion in z, `(𝔻_zz − 1)·100` \[%\].
    pub fn distortion_z_percent(&self) -> f64 {
        (self.distortion_z - 1.0) * 100.0
    }
}

/// The study of figs 47/49 for any layout generator (e.g. [`WheelAssembly::pyramid4`],
/// [`WheelAssembly::pyramid6`]) over a list of inclination angles.
///
/// # Errors
/// A non-finite angle, or an angle at which the assembly does not span 3-D (0° and 90° for the
/// pyramids): pass angles strictly inside `(0°, 90°)`.
pub fn distribution_sweep<F>(
    generator: F,
    angles_rad: &[f64],
) -> Result<Vec<SweepRow>, ControlError>
where
    F: Fn(f64) -> WheelAssembly,
{
    angles_rad
        .iter()
        .map(|&angle_rad| {
            if !angle_rad.is_finite() {
                return Err(ControlError::Invalid {
                    field: "angle_rad",
                    value: angle_rad,
                    expected: "a finite angle",
                });
            }
            let axes = generator(angle_rad).axes();
            let p = pseudo_inverse_of(&axes)?;
            let w0 = axes[0];
            let dd = distortion_of(&axes);
            Ok(SweepRow {
                angle_rad,
                dot_xy: w0.x,
                pinv_xy: p[(0, 0)],
                dot_z: w0.z,
                pinv_z: p[(0, 2)],
                distortion_xy: dd[(0, 0)],
                distortion_z: dd[(2, 2)],
            })
        })
        .collect()
}
