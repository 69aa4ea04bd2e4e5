//! The multiplicative extended Kalman filter (MEKF) of thesis chapter 8.
//!
//! # What is modelled
//! - **Error state** (eq. 103–106, 111): `x = [a_g; Δb]`, six components, with `a_g = 2g` twice
//!   the Gibbs vector of the body-frame error rotation `δq̄`, `q̄_true = δq̄(a_g) ⊗ q̂̄`
//!   (nalgebra: `q_true = q̂ * δq`), and `Δb = b_true − b̂` the gyro bias error. The reference
//!   quaternion `q̂` and the bias `b̂` are kept outside the state; the filter stores only the 6×6
//!   covariance `P`. `a_g` is zero between updates (reset, eq. 131).
//! - **Gyro model** (eq. 109–110 in the standard Markley & Crassidis form, docs/design-notes.md §3: the thesis
//!   swaps the names): `ω̃ = ω + b + η_v`, `ḃ = η_u`, with `σ_v` the rate white noise (ARW,
//!   rad/√s) and `σ_u` the bias random walk (rad/s^{3/2}).
//! - **Propagation** (eq. 112–122): `ω̂ = ω̃ − b̂`; `q̂ ← q̂ ⊗ exp(ω̂ Δt)` with the closed-form
//!   rotation of eq. 114–116 for a rate of constant direction over the step (nalgebra:
//!   `q̂ * UnitQuaternion::from_scaled_axis(ω̂ Δt)`); `P ← Φ P Φᵀ + Q` with the closed-form `Φ` of
//!   eq. 118–121 and `Q` of eq. 122 (σ names corrected):
//!   `Q₁₁ = (σ_v²Δt + σ_u²Δt³/3) I`, `Q₁₂ = −(σ_u²Δt²/2) I`, `Q₂₂ = σ_u²Δt I`. Any `Δt ≥ 0`; the
//!   trigonometric coefficients switch to their Taylor series for `‖ω̂‖Δt < 10⁻²`.
//! - **Quaternion update** (eq. 123–124): `δq̄ = q̄_star ⊗ q̂̄⁻¹` (nalgebra `q̂⁻¹ * q_star`),
//!   `z = 2 δq̄₁:₃ / δq̄₄`, `H = [I₃ 0₃]`, `R = diag(σ²)` per body axis.
//! - **Vector update** (eq. 125–127): `b̂ = A(q̂) r`, `Δz = b̃ − b̂`, `H = [[b̂×] 0₃]`,
//!   `R = σ² I₃` (σ in rad: the measured unit vector is the true one turned by a small random
//!   rotation). The component of `Δz` along `b̂` carries no attitude information; because
//!   `[b̂×] b̂ = 0` it has no effect on the gain, and the innovation χ² (NIS) has in effect two
//!   degrees of freedom.
//! - **Gain, Joseph update, multiplicative update, reset** (eq. 128–131, 107–108):
//!   `K = P Hᵀ (H P Hᵀ + R)⁻¹`, `P⁺ = (I − KH) P (I − KH)ᵀ + K R Kᵀ`, then `P⁺` is symmetrised;
//!   `δx = K z`; `ρ = [a_g; 2] ⊗ q̂⁻` (nalgebra `q̂ * (2, a_g)`), `q̂⁺ = ρ/|ρ|`; `b̂ ← b̂ + Δb`;
//!   `a_g ← 0`. No reset Jacobian is applied to `P` (as in the thesis; it is `I + O(a_g)`).
//! - **Sequential processing**: every measurement is its own update (and reset), so
//!   measurements may arrive in any subset at any step. [`Mekf::update_all`] processes a step's
//!   measurements in the fixed order star tracker, sun sensor, magnetometer: most precise first,
//!   so that the coarse vectors are linearised about (and gated against) the best attitude. For
//!   a linear measurement model this equals the batch update of eq. 127.
//! - **Gyro switching** (§8.0.5): every gyro has its own bias estimate and bias covariance,
//!   stored in a table sorted by [`GyroId`]. [`Mekf::select_gyro`] stores the active gyro's
//!   `b̂` and bias block `P_bb`, and loads those of the new gyro. The attitude block `P_aa` stays
//!   (the attitude estimate does not depend on the gyro); the attitude–bias cross-covariance is
//!   set to zero (the stored bias error is taken as independent of the attitude error built up
//!   since). While a gyro is not in use its stored bias covariance grows by `σ_u² Δt I` each
//!   propagation, so that it is honest when the gyro returns.
//! - **Uncertainty measure** (eq. 180): [`Mekf::epsilon`] `= 1000 · trace(P)`, the whole 6×6
//!   trace as the thesis writes it (rad² plus (rad/s)²; the bias part is many orders of
//!   magnitude smaller for any realistic gyro). [`Mekf::epsilon_attitude`] gives the attitude
//!   block only.
//!
//! # Beyond the thesis
//! - Non-finite inputs (NaN, ±∞), zero-length vectors and non-positive σ are rejected with an
//!   [`UpdateStatus`] and leave the state bit for bit unchanged; so does a numerically failed
//!   update (non-positive-definite innovation covariance, an error rotation near 180°).
//! - Innovation χ² gating: an update whose NIS `zᵀ S⁻¹ z` exceeds the configured threshold is
//!   rejected as an outlier ([`GateConfig`]; defaults at the 99.9 % χ² quantile, three degrees of
//!   freedom for quaternions, two for vectors).
//!
//! # Assumptions and limitations
//! - The body rate direction is constant over a step (eq. 113); `Q` neglects the rotation over a
//!   step (eq. 122, "sampling faster than Nyquist").
//! - The gyro bias is a random walk. A datasheet Gauss–Markov bias is mapped with
//!   [`GyroNoise::from_gauss_markov`].
//! - Star tracker errors are white and uncorrelated between body axes; no misalignment, scale
//!   factor or sensor bias is estimated.

use adcs_attitude::to_body;
use nalgebra::{Matrix3, Quaternion, SMatrix, SVector, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::MekfError;

/// 6×6 matrix (error-state covariance, transition matrix).
pub type Matrix6 = SMatrix<f64, 6, 6>;
/// Six-component error state `[a_g; Δb]`.
pub type Vector6 = SVector<f64, 6>;
/// 3×6 measurement sensitivity matrix.
pub type Matrix3x6 = SMatrix<f64, 3, 6>;

/// χ² quantile at 99.9 % for three degrees of freedom: `scipy.stats.chi2.ppf(0.999, 3)`
/// = 16.26623619623813 (scipy 1.14.1).
pub const CHI2_3DOF_999: f64 = 16.266_236_196_238_13;
/// χ² quantile at 99.9 % for two degrees of freedom, `−2 ln(0.001)` = 13.815510557964274
/// (`scipy.stats.chi2.ppf(0.999, 2)`, scipy 1.14.1).
pub const CHI2_2DOF_999: f64 = 13.815_510_557_964_274;

/// Below this rotation angle over a step \[rad\] the coefficients of Φ (eq. 119–120) are taken
/// from their Taylor series: at 10⁻² the series truncated after the θ⁴ term is exact to
/// ~10⁻¹⁷ relative, while the closed form of `(θ − sin θ)/θ³` has lost only ~10⁻¹¹ to cancellation.
const SERIES_ANGLE_RAD: f64 = 1e-2;

/// Error rotations whose quaternion scalar part is below this are treated as 180° (the Gibbs
/// vector of eq. 123 is infinite there): beyond ~179.99°, never a valid star tracker update.
const MIN_ERROR_QUATERNION_SCALAR: f64 = 1e-8;

/// Identifier of a gyro (e.g. 0 coarse, 1 precise). Ordered; the filter keeps its gyro table
/// sorted by id.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct GyroId(pub u8);

/// Noise of a gyro in the form the filter uses (eq. 109–110, standard names).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GyroNoise {
    /// `σ_v`: rate white noise, the angular random walk coefficient \[rad/√s\].
    pub sigma_v_rad_per_sqrt_s: f64,
    /// `σ_u`: bias random walk \[rad/s^{3/2}\], i.e. the bias changes by `σ_u √Δt` in `Δt`.
    pub sigma_u_rad_per_s_per_sqrt_s: f64,
}

impl GyroNoise {
    /// Maps a datasheet gyro (ARW `N`, Gauss–Markov bias instability `σ_BI` with correlation
    /// time `τ`, as thesis §7.1 models it) onto the filter's random walk: `σ_v = N`,
    /// `σ_u = σ_BI √(2/τ)`, the driving noise of the Gauss–Markov process
    /// (`ḃ = −b/τ + w`, `E[w²] = 2σ_BI²/τ`). Exact for times short against `τ`, conservative
    /// (unbounded) for longer ones.
    ///
    /// # Errors
    /// A non-finite or negative ARW or bias instability, or a correlation time that is not
    /// finite and positive.
    pub fn from_gauss_markov(
        arw_rad_per_sqrt_s: f64,
        bias_instability_rad_per_s: f64,
        correlation_time_s: f64,
    ) -> Result<Self, MekfError> {
        check_non_negative("arw_rad_per_sqrt_s", arw_rad_per_sqrt_s)?;
        check_non_negative("bias_instability_rad_per_s", bias_instability_rad_per_s)?;
        check_positive("correlation_time_s", correlation_time_s)?;
        Ok(Self {
            sigma_v_rad_per_sqrt_s: arw_rad_per_sqrt_s,
            sigma_u_rad_per_s_per_sqrt_s: bias_instability_rad_per_s
                * (2.0 / correlation_time_s).sqrt(),
        })
    }

    /// Safran STIM210, the precise gyro, thesis table 4: ARW 0.0025 °/√s (0.15 °/√h), bias
    /// instability 0.3 °/h, correlation time 900 s; `σ_u = 6.86·10⁻⁸ rad/s^{3/2}`.
    pub fn stim210() -> Self {
        Self {
            sigma_v_rad_per_sqrt_s: 0.0025 * RAD_PER_DEG,
            sigma_u_rad_per_s_per_sqrt_s: 0.3 / 3600.0 * RAD_PER_DEG * (2.0_f64 / 900.0).sqrt(),
        }
    }

    /// Bosch BMG250, the coarse gyro, thesis table 3: ARW 0.007 °/√s, bias instability 10 °/h,
    /// correlation time `(ARW/BI)² = 6.35 s` (eq. 89); `σ_u = 2.72·10⁻⁵ rad/s^{3/2}`. The short
    /// correlation time makes this random walk pessimistic over minutes (see the crate-level notes).
    pub fn bmg250() -> Self {
        let arw = 0.007 * RAD_PER_DEG;
        let bi = 10.0 / 3600.0 * RAD_PER_DEG;
        let tau_s = (arw / bi).powi(2);
        Self {
            sigma_v_rad_per_sqrt_s: arw,
            sigma_u_rad_per_s_per_sqrt_s: bi * (2.0 / tau_s).sqrt(),
        }
    }

    fn validate(&self, gyro: GyroId) -> Result<(), MekfError> {
        for (field, value) in [
            ("sigma_v_rad_per_sqrt_s", self.sigma_v_rad_per_sqrt_s),
            (
                "sigma_u_rad_per_s_per_sqrt_s",
                self.sigma_u_rad_per_s_per_sqrt_s,
            ),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(MekfError::InvalidGyroNoise {
                    gyro: gyro.0,
                    field,
                    value,
                });
            }
        }
        Ok(())
    }
}

/// Radians per degree.
pub const RAD_PER_DEG: f64 = std::f64::consts::PI / 180.0;
/// Radians per arcsecond.
pub const RAD_PER_ARCSEC: f64 = RAD_PER_DEG / 3600.0;

/// One gyro the filter can use.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GyroConfig {
    /// Identifier, unique in the configuration.
    pub id: GyroId,
    /// Noise model.
    pub noise: GyroNoise,
    /// Initial bias estimate, body axes \[rad/s\].
    pub initial_bias_rad_per_s: Vector3<f64>,
    /// Initial bias standard deviation per axis \[rad/s\] (> 0).
    pub initial_bias_sigma_rad_per_s: f64,
}

/// Innovation χ² gates. `None` disables a gate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GateConfig {
    /// Largest accepted NIS of a quaternion update (3 degrees of freedom).
    pub quaternion_chi2: Option<f64>,
    /// Largest accepted NIS of a vector update (in effect 2 degrees of freedom).
    pub vector_chi2: Option<f64>,
}

impl Default for GateConfig {
    /// The 99.9 % quantiles: 16.27 (3 dof) and 13.82 (2 dof); a consistent filter rejects one
    /// good measurement in a thousand.
    fn default() -> Self {
        Self {
            quaternion_chi2: Some(CHI2_3DOF_999),
            vector_chi2: Some(CHI2_2DOF_999),
        }
    }
}

/// Filter configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MekfConfig {
    /// The gyros (at least one, unique ids, any order).
    pub gyros: Vec<GyroConfig>,
    /// The gyro in use at start.
    pub active_gyro: GyroId,
    /// Initial attitude standard deviation per body axis \[rad\] (> 0), used by [`Mekf::new`].
    pub initial_attitude_sigma_rad: f64,
    /// Outlier gates.
    #[serde(default)]
    pub gate: GateConfig,
}

/// Outcome of one measurement update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UpdateStatus {
    /// The measurement was used; `nis` is its normalised innovation squared `zᵀ S⁻¹ z`.
    Accepted {
        /// Normalised innovation squared.
        nis: f64,
    },
    /// A measurement, reference or σ component was NaN or infinite; nothing changed.
    RejectedNonFinite,
    /// A zero-length vector or a σ that is not positive; nothing changed.
    RejectedInvalidInput,
    /// The innovation failed the χ² gate; nothing changed.
    RejectedOutlier {
        /// Normalised innovation squared.
        nis: f64,
        /// The gate it exceeded.
        threshold: f64,
    },
    /// The update could not be computed (innovation covariance not positive definite, error
    /// rotation near 180°, or a non-finite result); nothing changed.
    RejectedNumerical,
}

impl UpdateStatus {
    /// Whether the measurement was used.
    pub fn is_accepted(&self) -> bool {
        matches!(self, UpdateStatus::Accepted { .. })
    }
}

/// A star tracker attitude measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuaternionMeasurement {
    /// Measured attitude, nalgebra body → reference (thesis `q̄_BI`).
    pub q_meas_bi: UnitQuaternion<f64>,
    /// Error standard deviation about each body axis \[rad\].
    pub sigma_rad: Vector3<f64>,
}

/// A unit-vector measurement (sun sensor, magnetometer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VectorMeasurement {
    /// Measured direction, body frame (normalised by the filter).
    pub b_meas_b: Vector3<f64>,
    /// The same direction in the reference frame from the on-board model (normalised).
    pub r_ref: Vector3<f64>,
    /// Angular standard deviation per axis perpendicular to the direction \[rad\].
    pub sigma_rad: f64,
}

/// The measurements of one step; absent sensors are `None`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepMeasurements {
    /// Star tracker quaternion.
    pub star_tracker: Option<QuaternionMeasurement>,
    /// Sun direction.
    pub sun: Option<VectorMeasurement>,
    /// Magnetic field direction.
    pub magnetometer: Option<VectorMeasurement>,
}

/// Outcome of [`Mekf::update_all`], one entry per measurement offered.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepStatus {
    /// Star tracker update, if a measurement was offered.
    pub star_tracker: Option<UpdateStatus>,
    /// Sun sensor update, if a measurement was offered.
    pub sun: Option<UpdateStatus>,
    /// Magnetometer update, if a measurement was offered.
    pub magnetometer: Option<UpdateStatus>,
}

#[derive(Debug, Clone, PartialEq)]
struct GyroSlot {
    id: GyroId,
    noise: GyroNoise,
    /// Stored bias estimate (stale while the gyro is active: the live one is `Mekf::bias`).
    bias_rad_per_s: Vector3<f64>,
    /// Stored bias covariance (stale while active).
    p_bias: Matrix3<f64>,
}

/// The multiplicative extended Kalman filter (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Mekf {
    q_bi: UnitQuaternion<f64>,
    bias_rad_per_s: Vector3<f64>,
    p: Matrix6,
    gyros: Vec<GyroSlot>,
    active: usize,
    gate: GateConfig,
    omega_b: Vector3<f64>,
}

impl Mekf {
    /// A filter at attitude `q_init_bi` (nalgebra body → reference, e.g. a star tracker
    /// quaternion) with the configured isotropic initial attitude σ.
    ///
    /// # Errors
    /// An invalid configuration (see [`MekfError`]) or a non-finite quaternion.
    pub fn new(config: &MekfConfig, q_init_bi: UnitQuaternion<f64>) -> Result<Self, MekfError> {
        check_positive(
            "initial_attitude_sigma_rad",
            config.initial_attitude_sigma_rad,
        )?;
        let p_att = Matrix3::from_diagonal_element(config.initial_attitude_sigma_rad.powi(2));
        Self::with_attitude_covariance(config, q_init_bi, &p_att)
    }

    /// Initialisation from a star tracker quaternion with its per-axis σ \[rad\]
    /// (`P_aa = diag(σ²)`).
    ///
    /// # Errors
    /// As [`Mekf::with_attitude_covariance`], or a σ that is not finite and positive.
    pub fn from_star_tracker(
        config: &MekfConfig,
        q_meas_bi: UnitQuaternion<f64>,
        sigma_rad: &Vector3<f64>,
    ) -> Result<Self, MekfError> {
        for &s in sigma_rad.iter() {
            check_positive("sigma_rad", s)?;
        }
        Self::with_attitude_covariance(
            config,
            q_meas_bi,
            &Matrix3::from_diagonal(&sigma_rad.component_mul(sigma_rad)),
        )
    }

    /// Initialisation from two vector observations through [`crate::triad::triad`].
    ///
    /// # Errors
    /// As [`Mekf::with_attitude_covariance`].
    pub fn from_triad(config: &MekfConfig, triad: &crate::triad::Triad) -> Result<Self, MekfError> {
        Self::with_attitude_covariance(config, triad.q_bi, &triad.covariance)
    }

    /// A filter at attitude `q_init_bi` with initial attitude covariance `p_att` (body axes,
    /// rad²), e.g. from [`crate::triad::Triad`]. `initial_attitude_sigma_rad` is not used.
    ///
    /// # Errors
    /// An invalid configuration, a non-finite quaternion, or a `p_att` that is not symmetric
    /// positive definite.
    pub fn with_attitude_covariance(
        config: &MekfConfig,
        q_init_bi: UnitQuaternion<f64>,
        p_att: &Matrix3<f64>,
    ) -> Result<Self, MekfError> {
        let q_bi = checked_quaternion("q_init_bi", &q_init_bi)?;
        check_spd("p_att", p_att)?;
        if config.gyros.is_empty() {
            return Err(MekfError::NoGyro);
        }
        let mut gyros = Vec::with_capacity(config.gyros.len());
        for g in &config.gyros {
            g.noise.validate(g.id)?;
            if !g.initial_bias_rad_per_s.iter().all(|v| v.is_finite()) {
                return Err(MekfError::NonFinite {
                    field: "initial_bias_rad_per_s",
                });
            }
            check_positive(
                "initial_bias_sigma_rad_per_s",
                g.initial_bias_sigma_rad_per_s,
            )?;
            gyros.push(GyroSlot {
                id: g.id,
                noise: g.noise,
                bias_rad_per_s: g.initial_bias_rad_per_s,
                p_bias: Matrix3::from_diagonal_element(g.initial_bias_sigma_rad_per_s.powi(2)),
            });
        }
        gyros.sort_by_key(|g| g.id);
        if let Some(w) = gyros.windows(2).find(|w| w[0].id == w[1].id) {
            return Err(MekfError::DuplicateGyro { gyro: w[0].id.0 });
        }
        let active = gyros
            .binary_search_by_key(&config.active_gyro, |g| g.id)
            .map_err(|_| MekfError::UnknownGyro {
                gyro: config.active_gyro.0,
            })?;
        for (field, gate) in [
            ("gate.quaternion_chi2", config.gate.quaternion_chi2),
            ("gate.vector_chi2", config.gate.vector_chi2),
        ] {
            if let Some(v) = gate {
                check_positive(field, v)?;
            }
        }
        let mut p = Matrix6::zeros();
        p.fixed_view_mut::<3, 3>(0, 0).copy_from(p_att);
        p.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&gyros[active].p_bias);
        Ok(Self {
            q_bi,
            bias_rad_per_s: gyros[active].bias_rad_per_s,
            p,
            gyros,
            active,
            gate: config.gate,
            omega_b: Vector3::zeros(),
        })
    }

    /// Attitude estimate `q̂`: nalgebra body → reference (thesis `q̄_BI`, `A(q̂) = to_body`).
    pub fn attitude(&self) -> UnitQuaternion<f64> {
        self.q_bi
    }

    /// Bias estimate of the gyro in use, body axes \[rad/s\].
    pub fn bias(&self) -> Vector3<f64> {
        self.bias_rad_per_s
    }

    /// Bias-corrected body rate of the last propagation, `ω̃ − b̂` \[rad/s\] (zero before the first).
    pub fn angular_rate_b(&self) -> Vector3<f64> {
        self.omega_b
    }

    /// Error-state covariance `P`, ordered `[a_g (rad), Δb (rad/s)]`, body axes.
    pub fn covariance(&self) -> &Matrix6 {
        &self.p
    }

    /// Standard deviation of the attitude error about each body axis \[rad\].
    pub fn attitude_sigma_rad(&self) -> Vector3<f64> {
        Vector3::new(
            self.p[(0, 0)].sqrt(),
            self.p[(1, 1)].sqrt(),
            self.p[(2, 2)].sqrt(),
        )
    }

    /// Thesis eq. 180: `ε = 1000 · trace(P)` over the whole 6×6 covariance, as printed.
    pub fn epsilon(&self) -> f64 {
        1000.0 * self.p.trace()
    }

    /// `1000 · trace(P_aa)`, the attitude block only \[rad²·1000\].
    pub fn epsilon_attitude(&self) -> f64 {
        1000.0 * self.p.fixed_view::<3, 3>(0, 0).trace()
    }

    /// The gyro in use.
    pub fn active_gyro(&self) -> GyroId {
        self.gyros[self.active].id
    }

    /// Stored bias estimate and bias covariance of a gyro (the live ones for the active gyro).
    pub fn gyro_state(&self, id: GyroId) -> Option<(Vector3<f64>, Matrix3<f64>)> {
        let i = self.gyros.binary_search_by_key(&id, |g| g.id).ok()?;
        if i == self.active {
            Some((
                self.bias_rad_per_s,
                self.p.fixed_view::<3, 3>(3, 3).into_owned(),
            ))
        } else {
            Some((self.gyros[i].bias_rad_per_s, self.gyros[i].p_bias))
        }
    }

    /// Switches to gyro `id` (§8.0.5): stores the active gyro's bias and bias covariance and
    /// loads those of `id`; the attitude covariance stays and the cross-covariance is zeroed.
    /// Selecting the active gyro does nothing.
    ///
    /// # Errors
    /// `id` is not in the configuration.
    pub fn select_gyro(&mut self, id: GyroId) -> Result<(), MekfError> {
        let next = self
            .gyros
            .binary_search_by_key(&id, |g| g.id)
            .map_err(|_| MekfError::UnknownGyro { gyro: id.0 })?;
        if next == self.active {
            return Ok(());
        }
        let p_bb = self.p.fixed_view::<3, 3>(3, 3).into_owned();
        let old = &mut self.gyros[self.active];
        old.bias_rad_per_s = self.bias_rad_per_s;
        old.p_bias = p_bb;
        let new = &self.gyros[next];
        self.bias_rad_per_s = new.bias_rad_per_s;
        self.p.fixed_view_mut::<3, 3>(3, 3).copy_from(&new.p_bias);
        self.p.fixed_view_mut::<3, 3>(0, 3).fill(0.0);
        self.p.fixed_view_mut::<3, 3>(3, 0).fill(0.0);
        self.active = next;
        Ok(())
    }

    /// Re-initialises the attitude (e.g. after a lost-in-space star tracker fix): `q̂ = q_bi`,
    /// attitude block `p_att`, cross-covariance zero; the bias estimates are kept.
    ///
    /// # Errors
    /// A non-finite quaternion or a `p_att` that is not symmetric positive definite.
    pub fn reinitialise_attitude(
        &mut self,
        q_bi: UnitQuaternion<f64>,
        p_att: &Matrix3<f64>,
    ) -> Result<(), MekfError> {
        let q = checked_quaternion("q_bi", &q_bi)?;
        check_spd("p_att", p_att)?;
        self.q_bi = q;
        self.p.fixed_view_mut::<3, 3>(0, 0).copy_from(p_att);
        self.p.fixed_view_mut::<3, 3>(0, 3).fill(0.0);
        self.p.fixed_view_mut::<3, 3>(3, 0).fill(0.0);
        Ok(())
    }

    /// Propagation over `dt_s` with the gyro output `omega_meas_b` \[rad/s\] of the gyro in use
    /// (eq. 112–122). `dt_s = 0` does nothing.
    ///
    /// # Errors
    /// A non-finite rate or a negative or non-finite step; the state is unchanged.
    pub fn propagate(&mut self, omega_meas_b: &Vector3<f64>, dt_s: f64) -> Result<(), MekfError> {
        if !omega_meas_b.iter().all(|v| v.is_finite()) {
            return Err(MekfError::NonFinite {
                field: "omega_meas_b",
            });
        }
        check_non_negative("dt_s", dt_s)?;
        let omega = omega_meas_b - self.bias_rad_per_s;
        self.omega_b = omega;
        if dt_s == 0.0 {
            return Ok(());
        }
        let noise = self.gyros[self.active].noise;
        let phi = transition_matrix(&omega, dt_s);
        let q = process_noise(&noise, dt_s);
        let p = phi * self.p * phi.transpose() + q;
        self.p = symmetrised(&p);
        let dq = UnitQuaternion::from_scaled_axis(omega * dt_s);
        let mut q_bi = self.q_bi * dq;
        q_bi.renormalize_fast();
        self.q_bi = q_bi;
        let active = self.active;
        for (i, g) in self.gyros.iter_mut().enumerate() {
            if i != active {
                let s2 = g.noise.sigma_u_rad_per_s_per_sqrt_s.powi(2) * dt_s;
                for k in 0..3 {
                    g.p_bias[(k, k)] += s2;
                }
            }
        }
        Ok(())
    }

    /// Star tracker update (eq. 123–124, 128–131).
    pub fn update_quaternion(
        &mut self,
        q_meas_bi: &UnitQuaternion<f64>,
        sigma_rad: &Vector3<f64>,
    ) -> UpdateStatus {
        let coords = q_meas_bi.as_ref().coords;
        if !coords.iter().all(|v| v.is_finite()) || !sigma_rad.iter().all(|v| v.is_finite()) {
            return UpdateStatus::RejectedNonFinite;
        }
        let norm = coords.norm();
        if !(0.5..=2.0).contains(&norm) || sigma_rad.iter().any(|&s| s <= 0.0) {
            return UpdateStatus::RejectedInvalidInput;
        }
        let q_meas = UnitQuaternion::new_normalize(*q_meas_bi.as_ref());
        // Thesis δq̄ = q̄_star ⊗ q̂̄⁻¹ is nalgebra q̂⁻¹ * q_star; its Gibbs vector does not depend
        // on the sign of the quaternion.
        let dq = self.q_bi.inverse() * q_meas;
        if dq.w.abs() < MIN_ERROR_QUATERNION_SCALAR {
            return UpdateStatus::RejectedNumerical;
        }
        let z = dq.imag() * (2.0 / dq.w);
        let r_diag = sigma_rad.component_mul(sigma_rad);
        self.update(&z, &Matrix3::identity(), &r_diag, self.gate.quaternion_chi2)
    }

    /// Unit-vector update (eq. 125–131): `b_meas_b` measured in the body frame, `r_ref` the
    /// modelled reference-frame direction, `sigma_rad` the angular noise per axis.
    pub fn update_vector(
        &mut self,
        b_meas_b: &Vector3<f64>,
        r_ref: &Vector3<f64>,
        sigma_rad: f64,
    ) -> UpdateStatus {
        if !b_meas_b.iter().chain(r_ref.iter()).all(|v| v.is_finite()) || !sigma_rad.is_finite() {
            return UpdateStatus::RejectedNonFinite;
        }
        let (nb, nr) = (b_meas_b.norm(), r_ref.norm());
        if nb < f64::MIN_POSITIVE.sqrt() || nr < f64::MIN_POSITIVE.sqrt() || sigma_rad <= 0.0 {
            return UpdateStatus::RejectedInvalidInput;
        }
        let b_pred = to_body(&self.q_bi, &(r_ref / nr));
        let z = b_meas_b / nb - b_pred;
        let r_diag = Vector3::repeat(sigma_rad * sigma_rad);
        self.update(&z, &b_pred.cross_matrix(), &r_diag, self.gate.vector_chi2)
    }

    /// The step's measurements in the fixed order star tracker, sun sensor, magnetometer.
    pub fn update_all(&mut self, m: &StepMeasurements) -> StepStatus {
        StepStatus {
            star_tracker: m
                .star_tracker
                .map(|s| self.update_quaternion(&s.q_meas_bi, &s.sigma_rad)),
            sun: m
                .sun
                .map(|v| self.update_vector(&v.b_meas_b, &v.r_ref, v.sigma_rad)),
            magnetometer: m
                .magnetometer
                .map(|v| self.update_vector(&v.b_meas_b, &v.r_ref, v.sigma_rad)),
        }
    }

    /// Kalman update with residual `z`, attitude sensitivity `h_att` (`H = [h_att 0]`) and
    /// diagonal noise `r_diag`. Computes everything before it changes anything.
    fn update(
        &mut self,
        z: &Vector3<f64>,
        h_att: &Matrix3<f64>,
        r_diag: &Vector3<f64>,
        gate: Option<f64>,
    ) -> UpdateStatus {
        let mut h = Matrix3x6::zeros();
        h.fixed_view_mut::<3, 3>(0, 0).copy_from(h_att);
        let r = Matrix3::from_diagonal(r_diag);
        let pht = self.p * h.transpose();
        let s = h * pht + r;
        let Some(chol) = s.cholesky() else {
            return UpdateStatus::RejectedNumerical;
        };
        let s_inv_z = chol.solve(z);
        let nis = z.dot(&s_inv_z);
        if !nis.is_finite() {
            return UpdateStatus::RejectedNumerical;
        }
        if let Some(threshold) = gate
            && nis > threshold
        {
            return UpdateStatus::RejectedOutlier { nis, threshold };
        }
        // K = P Hᵀ S⁻¹ = (S⁻¹ H P)ᵀ, S symmetric.
        let k: SMatrix<f64, 6, 3> = chol.solve(&pht.transpose()).transpose();
        let i_kh = Matrix6::identity() - k * h;
        let p = symmetrised(&(i_kh * self.p * i_kh.transpose() + k * r * k.transpose()));
        let dx: Vector6 = k * z;
        let a_g = dx.fixed_rows::<3>(0);
        // eq. 107–108: ρ = [a_g; 2] ⊗ q̂⁻ (nalgebra q̂ * (2, a_g)), normalised.
        let rho = self.q_bi.as_ref() * Quaternion::new(2.0, a_g[0], a_g[1], a_g[2]);
        let q_new = UnitQuaternion::new_normalize(rho);
        let b_new = self.bias_rad_per_s + dx.fixed_rows::<3>(3);
        if !(p.iter().all(|v| v.is_finite())
            && q_new.as_ref().coords.iter().all(|v| v.is_finite())
            && b_new.iter().all(|v| v.is_finite()))
        {
            return UpdateStatus::RejectedNumerical;
        }
        self.p = p;
        self.q_bi = q_new;
        self.bias_rad_per_s = b_new;
        UpdateStatus::Accepted { nis }
    }
}

/// Closed-form state transition matrix `Φ` of eq. 118–121 for the bias-corrected rate
/// `omega_b` held over `dt_s`.
pub fn transition_matrix(omega_b: &Vector3<f64>, dt_s: f64) -> Matrix6 {
    let w = omega_b.norm();
    let th = w * dt_s;
    // c0 = sin(wΔt)/w, c1 = (1 − cos(wΔt))/w², c2 = (wΔt − sin(wΔt))/w³.
    let (c0, c1, c2) = if th < SERIES_ANGLE_RAD {
        let t2 = th * th;
        let t4 = t2 * t2;
        (
            dt_s * (1.0 - t2 / 6.0 + t4 / 120.0),
            dt_s * dt_s * (0.5 - t2 / 24.0 + t4 / 720.0),
            dt_s * dt_s * dt_s * (1.0 / 6.0 - t2 / 120.0 + t4 / 5040.0),
        )
    } else {
        let (s, c) = th.sin_cos();
        (s / w, (1.0 - c) / (w * w), (th - s) / (w * w * w))
    };
    let wx = omega_b.cross_matrix();
    let wx2 = wx * wx;
    let i3 = Matrix3::identity();
    let phi11 = i3 - wx * c0 + wx2 * c1;
    let phi12 = wx * c1 - i3 * dt_s - wx2 * c2;
    let mut phi = Matrix6::identity();
    phi.fixed_view_mut::<3, 3>(0, 0).copy_from(&phi11);
    phi.fixed_view_mut::<3, 3>(0, 3).copy_from(&phi12);
    phi
}

/// Discrete process noise `Q` of eq. 122 (standard σ names, docs/design-notes.md §3).
pub fn process_noise(noise: &GyroNoise, dt_s: f64) -> Matrix6 {
    let sv2 = noise.sigma_v_rad_per_sqrt_s.powi(2);
    let su2 = noise.sigma_u_rad_per_s_per_sqrt_s.powi(2);
    let q11 = sv2 * dt_s + su2 * dt_s.powi(3) / 3.0;
    let q12 = -su2 * dt_s * dt_s / 2.0;
    let q22 = su2 * dt_s;
    let mut q = Matrix6::zeros();
    for k in 0..3 {
        q[(k, k)] = q11;
        q[(k, k + 3)] = q12;
        q[(k + 3, k)] = q12;
        q[(k + 3, k + 3)] = q22;
    }
    q
}

fn symmetrised(p: &Matrix6) -> Matrix6 {
    (p + p.transpose()) * 0.5
}

fn checked_quaternion(
    field: &'static str,
    q: &UnitQuaternion<f64>,
) -> Result<UnitQuaternion<f64>, MekfError> {
    let c = q.as_ref().coords;
    if !c.iter().all(|v| v.is_finite()) {
        return Err(MekfError::NonFinite { field });
    }
    let n = c.norm();
    if !(0.5..=2.0).contains(&n) {
        return Err(MekfError::NotUnitQuaternion { field, norm: n });
    }
    Ok(UnitQuaternion::new_normalize(*q.as_ref()))
}

fn check_spd(field: &'static str, m: &Matrix3<f64>) -> Result<(), MekfError> {
    let symmetric = (m - m.transpose()).amax() <= 1e-12 * m.amax();
    if !(m.iter().all(|v| v.is_finite()) && symmetric && m.cholesky().is_some()) {
        return Err(MekfError::NotPositiveDefinite { field });
    }
    Ok(())
}

pub(crate) fn check_positive(field: &'static str, value: f64) -> Result<(), MekfError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(MekfError::NotPositive { field, value })
    }
}

pub(crate) fn check_non_negative(field: &'static str, value: f64) -> Result<(), MekfError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(MekfError::Negative { field, value })
    }
}
