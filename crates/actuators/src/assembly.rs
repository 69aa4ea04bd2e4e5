//! Reaction wheel assemblies: the body-frame spin axes of the wheels, in a fixed order with ids.
//!
//! # Layouts (thesis §7.6.1 and §9)
//! - Orthogonal triad: wheels 1, 2, 3 along body x, y, z.
//! - Four-wheel pyramid (eq. 98, eq. 134): each wheel at elevation `φ` above the body x–y plane
//!   ("each wheel making a 30° angle with the baseline"), pairs in the x–z and y–z planes:
//!   `w₁ = [cos φ, 0, sin φ]`, `w₂ = [−cos φ, 0, sin φ]`, `w₃ = [0, cos γ, sin γ]`,
//!   `w₄ = [0, −cos γ, sin γ]` (eq. 134 with `a = cos φ, b = sin φ, c = cos γ, d = sin γ`);
//!   the symmetric pyramid has `φ = γ`, Infante's is 30° (eq. 98). `D Dᵀ =
//!   diag(2cos²γ, 2cos²γ, 4sin²γ)` (eq. 136), `diag(1.5, 1.5, 1)` at 30° (eq. 137).
//! - Six-wheel pyramid around body z (eq. 138): wheel `k = 1…6` at azimuth `60°(k − 1)` and
//!   elevation `β`, `w_k = [cos β cos ψ_k, cos β sin ψ_k, sin β]`. Eq. 138 prints five `b`s in
//!   the third row; six are meant. `D Dᵀ = diag(3cos²β, 3cos²β, 6sin²β)` (eq. 140),
//!   `diag(2.25, 2.25, 1.5)` at 30° (eq. 161).
//! - Two four-wheel pyramids: "two equal sets of the four wheel pyramid assembly" (§10.2,
//!   fig. 62): wheels 1–4 and 5–8 with the same axes, optionally turned about body z. The layout
//!   is not printed; a 45° turn keeps any two wheels off a common axis. For any turn the z entry
//!   of `D Dᵀ` and its x–y trace are those of two coincident copies, and at 0° or 45° the whole
//!   `D Dᵀ = 2 D Dᵀ(pyramid4)` (the `cos²` sums over eight azimuths 45° apart equal twice those
//!   over four), which is the thesis' "for n = 8 the distortion is twice the one in fig. 47".
//! - Any list of axes with ids ([`WheelAssembly::from_axes`]).
//!
//! This module is the one home of the wheel layouts and of the matrices of their axes: `D`
//! (eq. 99), the distortion `𝔻 = D Dᵀ` ([`distortion_of`]) and the minimum-norm pseudo-inverse
//! `Dᵀ(D Dᵀ)⁻¹` (eq. 101, [`pseudo_inverse_of`], by eigen-decomposition with a relative rank
//! test). `adcs_control::assembly` re-exports them (with its own error type) and
//! `adcs_control::distribution` builds the distribution laws on them.
//!
//! Sums over wheels always run in the stored order (ascending construction order), never over a
//! hash map.
//!
//! # Limitations
//! - The generators take any angle: a non-finite one gives non-finite axes, which the control
//!   pseudo-inverse refuses ([`pseudo_inverse_of`]). [`WheelAssembly::from_axes`] validates its
//!   input.

use nalgebra::{DMatrix, Matrix3, SymmetricEigen, Unit, Vector3};
use serde::{Deserialize, Serialize};

use crate::{ActuatorError, check_finite};

/// One wheel of an assembly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WheelAxis {
    /// Wheel id (unique within the assembly).
    pub id: u32,
    /// Spin axis, unit vector, body frame.
    pub axis_b: Unit<Vector3<f64>>,
}

/// A set of wheel axes in a fixed order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WheelAssembly {
    wheels: Vec<WheelAxis>,
}

fn unit(v: Vector3<f64>) -> Unit<Vector3<f64>> {
    Unit::new_normalize(v)
}

impl WheelAssembly {
    /// Wheels 1, 2, 3 along body x, y, z.
    pub fn orthogonal_triad() -> Self {
        Self {
            wheels: vec![
                WheelAxis {
                    id: 1,
                    axis_b: Vector3::x_axis(),
                },
                WheelAxis {
                    id: 2,
                    axis_b: Vector3::y_axis(),
                },
                WheelAxis {
                    id: 3,
                    axis_b: Vector3::z_axis(),
                },
            ],
        }
    }

    /// Symmetric four-wheel pyramid at elevation `elevation_rad` (eq. 98; 30° for Infante).
    pub fn pyramid4(elevation_rad: f64) -> Self {
        Self::pyramid4_asymmetric(elevation_rad, elevation_rad)
    }

    /// Four-wheel pyramid of eq. 134: wheels 1–2 at elevation `phi_rad` in the x–z plane,
    /// wheels 3–4 at elevation `gamma_rad` in the y–z plane.
    pub fn pyramid4_asymmetric(phi_rad: f64, gamma_rad: f64) -> Self {
        let (a, b) = (phi_rad.cos(), phi_rad.sin());
        let (c, d) = (gamma_rad.cos(), gamma_rad.sin());
        let axes = [
            Vector3::new(a, 0.0, b),
            Vector3::new(-a, 0.0, b),
            Vector3::new(0.0, c, d),
            Vector3::new(0.0, -c, d),
        ];
        Self {
            wheels: axes
                .into_iter()
                .zip(1u32..)
                .map(|(v, id)| WheelAxis {
                    id,
                    axis_b: unit(v),
                })
                .collect(),
        }
    }

    /// Six-wheel pyramid around body z at elevation `beta_rad` (eq. 138).
    pub fn pyramid6(beta_rad: f64) -> Self {
        let (a, b) = (beta_rad.cos(), beta_rad.sin());
        Self {
            wheels: (0..6u32)
                .map(|k| {
                    let psi = std::f64::consts::FRAC_PI_3 * f64::from(k);
                    WheelAxis {
                        id: k + 1,
                        axis_b: unit(Vector3::new(a * psi.cos(), a * psi.sin(), b)),
                    }
                })
                .collect(),
        }
    }

    /// Two four-wheel pyramids at elevation `elevation_rad`: wheels 1–4 as [`Self::pyramid4`],
    /// wheels 5–8 the same turned by `second_azimuth_rad` about body z (0 for the thesis' two
    /// equal sets).
    pub fn double_pyramid4(elevation_rad: f64, second_azimuth_rad: f64) -> Self {
        let first = Self::pyramid4(elevation_rad);
        let rot = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), second_azimuth_rad);
        let mut wheels = first.wheels.clone();
        wheels.extend(first.wheels.iter().map(|w| WheelAxis {
            id: w.id + 4,
            axis_b: unit(rot * w.axis_b.into_inner()),
        }));
        Self { wheels }
    }

    /// Any list of `(id, axis)` pairs, axes normalised, order kept.
    ///
    /// # Errors
    /// An empty list, a non-finite or near-zero axis, or a repeated id.
    pub fn from_axes(axes: &[(u32, Vector3<f64>)]) -> Result<Self, ActuatorError> {
        if axes.is_empty() {
            return Err(ActuatorError::EmptyAssembly);
        }
        let mut wheels: Vec<WheelAxis> = Vec::with_capacity(axes.len());
        for &(id, v) in axes {
            for &c in v.iter() {
                check_finite("axis_b", c)?;
            }
            let axis_b = Unit::try_new(v, 1e-9).ok_or(ActuatorError::Invalid {
                field: "axis_b",
                value: v.norm(),
                expected: "a non-zero axis",
            })?;
            if wheels.iter().any(|w| w.id == id) {
                return Err(ActuatorError::DuplicateWheelId { id });
            }
            wheels.push(WheelAxis { id, axis_b });
        }
        Ok(Self { wheels })
    }

    /// The wheels in their fixed order.
    pub fn wheels(&self) -> &[WheelAxis] {
        &self.wheels
    }

    /// The unit axes in order.
    pub fn axes(&self) -> Vec<Unit<Vector3<f64>>> {
        self.wheels.iter().map(|w| w.axis_b).collect()
    }

    /// The same assembly without the wheel `id` (a failed or removed wheel); unchanged if `id`
    /// is absent.
    pub fn without(&self, id: u32) -> Self {
        Self {
            wheels: self.wheels.iter().copied().filter(|w| w.id != id).collect(),
        }
    }

    /// Number of wheels.
    pub fn len(&self) -> usize {
        self.wheels.len()
    }

    /// Whether the assembly has no wheel.
    pub fn is_empty(&self) -> bool {
        self.wheels.is_empty()
    }

    /// The 3×n wheel frame matrix `D = [w₁ … w_n]` (eq. 99).
    pub fn distribution_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_fn(3, self.wheels.len(), |r, c| self.wheels[c].axis_b[r])
    }

    /// The distortion matrix of the dot distribution, `𝔻 = D Dᵀ` (eq. 133 in its general form,
    /// docs/design-notes.md §3), summed in wheel order ([`distortion_of`]).
    pub fn distortion_matrix(&self) -> Matrix3<f64> {
        distortion_of(&self.axes())
    }

    /// Pseudo-inverse `D⁺ = Dᵀ(D Dᵀ)⁻¹` (eq. 101), n×3 ([`pseudo_inverse_of`]).
    ///
    /// # Errors
    /// As [`pseudo_inverse_of`].
    pub fn pseudo_inverse(&self) -> Result<DMatrix<f64>, ActuatorError> {
        pseudo_inverse_of(&self.axes())
    }
}

/// Relative eigenvalue threshold below which `D Dᵀ` counts as rank-deficient: `1e-9` of the
/// largest eigenvalue is far below any physical assembly (a 4-wheel pyramid inclined 1° still
/// has `λ_min/λ_max ≈ 6e-4`) and far above round-off (`~1e-16`).
pub const RANK_TOLERANCE: f64 = 1e-9;

/// `𝔻 = D Dᵀ = Σ w_l w_lᵀ` of a list of unit axes, summed in list order.
pub fn distortion_of(axes: &[Unit<Vector3<f64>>]) -> Matrix3<f64> {
    axes.iter().fold(Matrix3::zeros(), |acc, w| {
        acc + w.into_inner() * w.transpose()
    })
}

/// `(D Dᵀ)⁺` of a finite symmetric positive semi-definite `D Dᵀ` by eigen-decomposition, with
/// the numerical rank. Eigenvalues below [`RANK_TOLERANCE`]·λ_max are treated as zero and left
/// out (a Moore–Penrose inverse); the caller decides whether a rank below 3 is acceptable.
pub fn gram_pseudo_inverse(dd: &Matrix3<f64>) -> (Matrix3<f64>, usize) {
    let eig = SymmetricEigen::new(*dd);
    let lmax = eig.eigenvalues.iter().fold(0.0_f64, |m, &l| m.max(l));
    let mut inv = Matrix3::zeros();
    let mut rank = 0;
    for i in 0..3 {
        let l = eig.eigenvalues[i];
        if lmax > 0.0 && l > RANK_TOLERANCE * lmax {
            let v = eig.eigenvectors.column(i);
            inv += v * v.transpose() / l;
            rank += 1;
        }
    }
    (inv, rank)
}

/// The minimum-norm pseudo-inverse `Dᵀ (D Dᵀ)⁻¹` (eq. 101) of a list of unit axes, n×3, rows in
/// axis order.
///
/// # Errors
/// [`ActuatorError::EmptyAssembly`], [`ActuatorError::Invalid`] for an axis with a NaN or
/// infinite component (e.g. a layout generated from a non-finite angle), or
/// [`ActuatorError::RankDeficient`] if the axes do not span three dimensions.
pub fn pseudo_inverse_of(axes: &[Unit<Vector3<f64>>]) -> Result<DMatrix<f64>, ActuatorError> {
    if axes.is_empty() {
        return Err(ActuatorError::EmptyAssembly);
    }
    for w in axes {
        for &c in w.iter() {
            check_finite("axis_b", c)?;
        }
    }
    let (inv, rank) = gram_pseudo_inverse(&distortion_of(axes));
    if rank < 3 {
        return Err(ActuatorError::RankDeficient {
            wheels: axes.len(),
            rank,
        });
    }
    let mut p = DMatrix::zeros(axes.len(), 3);
    for (l, w) in axes.iter().enumerate() {
        let row = inv * w.into_inner();
        for c in 0..3 {
            p[(l, c)] = row[c];
        }
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    //! Layout checks. The closed-form checks of the distortion and pseudo-inverse of these
    //! layouts (eq. 100–101, 134–140, 161) are in `adcs-control`'s `tests/laws.rs`, next to the
    //! laws that use them.
    use super::*;
    use approx::assert_relative_eq;

    /// Exact arithmetic of sin/cos at 30°: the only error is rounding.
    const TOL: f64 = 1e-14;

    #[test]
    fn pyramid_30_deg_axes_as_eq_98() {
        let a = WheelAssembly::pyramid4(30f64.to_radians());
        let h = 3f64.sqrt() / 2.0;
        let printed = [[h, 0.0, 0.5], [-h, 0.0, 0.5], [0.0, h, 0.5], [0.0, -h, 0.5]];
        for (w, (p, id)) in a.wheels().iter().zip(printed.iter().zip(1u32..)) {
            assert_eq!(w.id, id);
            assert_relative_eq!(w.axis_b.into_inner(), Vector3::from(*p), epsilon = TOL);
        }
        // D has the axes as columns (eq. 99).
        let d = a.distribution_matrix();
        assert_eq!(d.shape(), (3, 4));
        for (c, w) in a.wheels().iter().enumerate() {
            assert_eq!(
                d.column(c).into_owned(),
                DMatrix::from_column_slice(3, 1, w.axis_b.as_slice())
            );
        }
    }

    /// The second pyramid turned by 45° about z: wheel 5 is wheel 1 at azimuth 45°, and the
    /// turn keeps the elevation.
    #[test]
    fn double_pyramid_turns_the_second_set() {
        let g = 30f64.to_radians();
        let a = WheelAssembly::double_pyramid4(g, 45f64.to_radians());
        assert_eq!(a.len(), 8);
        assert_eq!(
            a.wheels().iter().map(|w| w.id).collect::<Vec<_>>(),
            (1..=8).collect::<Vec<_>>()
        );
        let h = g.cos() * std::f64::consts::FRAC_1_SQRT_2;
        let want = [[h, h], [-h, -h], [-h, h], [h, -h]];
        for (w, xy) in a.wheels()[4..].iter().zip(want) {
            assert_relative_eq!(
                w.axis_b.into_inner(),
                Vector3::new(xy[0], xy[1], g.sin()),
                epsilon = TOL
            );
        }
    }

    #[test]
    fn lists_losses_and_errors() {
        let a = WheelAssembly::pyramid4(30f64.to_radians()).without(4);
        assert_eq!(
            a.wheels().iter().map(|w| w.id).collect::<Vec<_>>(),
            [1, 2, 3]
        );
        // After a wheel loss the distortion is no longer diagonal (docs/design-notes.md §3).
        assert!(a.distortion_matrix()[(1, 2)].abs() > 0.1);
        let tri = WheelAssembly::orthogonal_triad();
        assert_eq!(tri.without(9), tri);
        let custom = WheelAssembly::from_axes(&[
            (7, Vector3::new(0.0, 0.0, 2.0)),
            (3, Vector3::new(1.0, 1.0, 0.0)),
        ])
        .unwrap();
        assert_eq!(custom.wheels()[0].id, 7);
        assert_relative_eq!(custom.wheels()[1].axis_b.norm(), 1.0, epsilon = TOL);
        assert!(matches!(
            custom.pseudo_inverse(),
            Err(ActuatorError::RankDeficient { rank: 2, .. })
        ));
        assert!(matches!(
            WheelAssembly::from_axes(&[(1, Vector3::x()), (1, Vector3::y())]),
            Err(ActuatorError::DuplicateWheelId { id: 1 })
        ));
        assert!(WheelAssembly::from_axes(&[(1, Vector3::zeros())]).is_err());
        assert!(WheelAssembly::from_axes(&[(1, Vector3::new(f64::NAN, 0.0, 1.0))]).is_err());
        assert_eq!(
            WheelAssembly::from_axes(&[]),
            Err(ActuatorError::EmptyAssembly)
        );
        let tri = WheelAssembly::orthogonal_triad();
        assert_eq!(tri.distribution_matrix(), DMatrix::<f64>::identity(3, 3));
    }
}
