//! Magnetic detumbling (thesis §10.3, eq. 163–171, table 8).
//!
//! # What is modelled
//! Five dipole laws for three magnetorquers on the body axes (`L_mag = m × B` acts on the body):
//! - **Gyro feedback** (eq. 163): `m = (k/‖B‖²) ω × B`, giving `L = −k (I − b bᵀ) ω`
//!   (eq. 164 with `b = B/‖B‖`, docs/design-notes.md §3), so `ω · L ≤ 0` (Lyapunov).
//! - **Gyro feedback, dynamic gain** (eq. 170–171): the same with `k** = k/(φ p + ε)`,
//!   `p = ‖ω̂‖/(√3 ω_max)` clamped to `[0, 1]` (a gyro saturating at `ω_max` per axis cannot
//!   report more).
//! - **B-dot** (eq. 166): implemented as `m = −(k/‖B‖) ḃ` with `ḃ` the backward difference
//!   (eq. 168) of the **unit** field direction `b = B/‖B‖`. Correction: with `Ḃ` of the raw field
//!   as printed, `m × B ≈ −k‖B‖ (I − bbᵀ) ω`, i.e. the gain would be `k‖B‖ ≈ 3e-5 k` and the
//!   same `k*` could not give table 8's detumbling times; with `ḃ ≈ −ω × b` (eq. 165 on the unit
//!   vector) the law equals the gyro law, which is what table 8 compares (Markley & Crassidis
//!   write the B-dot law with `ḃ`).
//! - **B-dot, dynamic gain**: as B-dot with `k** = k/(φ p + ε)` and `p = ‖ḃ‖/(√3 ω_max)`; `‖ḃ‖`
//!   is the rate component perpendicular to `B`, a lower bound of `‖ω‖` (no gyro in this law).
//! - **Bang-bang** (eq. 167): `m_i = −m_i^max sign(u_i · Ḃ)` with `sign(0) = 0`, `u_i` the body axes.
//!
//! `k*` of eq. 169: `k* = 2 ω₀ (1 + sin i) J_min` \[N m s\]. Table 8's chosen gains are the
//! presets of [`DetumbleLaw::table8`].
//!
//! Dipole saturation (Infante: 0.52, 0.52, 1.0 A m² per axis) is **direction-preserving**: if
//! any component exceeds its limit the whole vector is scaled by the largest ratio, so the
//! torque `m × B` keeps its direction (and stays dissipative) and only its size shrinks.
//! Clipping each axis separately rotates the torque but keeps it dissipative for the gyro law
//! (`ω·L = −m·(ω×B)` and every clipped `mᵢ` keeps the sign of `(ω×B)ᵢ`), and it gives more
//! torque while saturated: table 8's ranking needs it (`adcs study detumble --saturation`,
//! docs/DIFFERENCES.md). Callers that want it pass limits no command reaches and clamp per axis.
//!
//! The magnetometer / torquer / dither cycle (2 s / 2 s / 1 s, §10.3) is applied by the caller;
//! [`DutyCycle`] (re-exported from `adcs_actuators::magnetorquer`) says which phase a time is in.
//!
//! # Limitations
//! - The thesis' eq. 170 makes the gain *smaller* at high rates (`k**` decreases with `p`) while
//!   its text says "stronger if the tumbling rate is higher"; the formula is implemented as
//!   printed (it is what table 8 was computed with).
//! - The orbital variation of the field (`Ṙ` in eq. 165) is not compensated: B-dot leaves a
//!   residual rate of the order of the field's rotation rate (≈ 2 ω₀).

use crate::{ControlError, check_finite_vec, check_non_negative, check_positive};
use nalgebra::Vector3;

/// Smallest field magnitude accepted for a dipole command \[T\]: Earth's field at LEO is
/// 2e-5–6e-5 T, so 1e-9 T only rejects a missing or zeroed measurement.
pub const MIN_FIELD_T: f64 = 1e-9;

/// Optimal detumbling gain of eq. 169, `k* = 2 ω₀ (1 + sin i) J_min` \[N m s\].
///
/// # Errors
/// A non-positive orbit rate or inertia, or a non-finite inclination.
pub fn k_star_nms(
    orbit_rate_rad_s: f64,
    inclination_rad: f64,
    j_min_kg_m2: f64,
) -> Result<f64, ControlError> {
    check_positive("orbit_rate_rad_s", orbit_rate_rad_s)?;
    check_positive("j_min_kg_m2", j_min_kg_m2)?;
    if !inclination_rad.is_finite() {
        return Err(ControlError::Invalid {
            field: "inclination_rad",
            value: inclination_rad,
            expected: "a finite angle",
        });
    }
    Ok(2.0 * orbit_rate_rad_s * (1.0 + inclination_rad.sin()) * j_min_kg_m2)
}

/// Parameters of the dynamic gain of eq. 170–171.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicGain {
    /// Rate factor `φ` (dimensionless; table 8: 12).
    pub rate_factor: f64,
    /// Tuning parameter `ε` (dimensionless; §10.3: 1).
    pub epsilon: f64,
    /// Largest rate the attitude sensors report per axis, `|ω_max|` \[rad/s\].
    pub omega_max_rad_s: f64,
}

impl DynamicGain {
    /// `k** = k/(φ p + ε)` with `p = rate_norm/(√3 ω_max)` clamped to `[0, 1]`.
    pub fn gain(&self, k_nms: f64, rate_norm_rad_s: f64) -> f64 {
        let p = (rate_norm_rad_s / (3f64.sqrt() * self.omega_max_rad_s)).clamp(0.0, 1.0);
        k_nms / (self.rate_factor * p + self.epsilon)
    }

    fn check(&self) -> Result<(), ControlError> {
        check_non_negative("rate_factor", self.rate_factor)?;
        check_positive("epsilon", self.epsilon)?;
        check_positive("omega_max_rad_s", self.omega_max_rad_s)
    }
}

/// Per-axis dipole limits of the magnetorquers \[A m²\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DipoleLimits {
    /// Largest dipole magnitude along body x, y, z \[A m²\].
    pub max_a_m2: Vector3<f64>,
}

impl DipoleLimits {
    /// Infante's torquers: 0.52, 0.52 and 1.0 A m² (thesis §3), as the actuator model has them.
    pub fn infante() -> Self {
        Self {
            max_a_m2: Vector3::from(
                adcs_actuators::magnetorquer::MagnetorquerParams::infante().max_dipole_am2,
            ),
        }
    }

    /// Direction-preserving saturation: `m` scaled by `min(1, min_i m_i^max/|m_i|)`.
    pub fn saturate(&self, m_a_m2: &Vector3<f64>) -> Vector3<f64> {
        let ratio = m_a_m2
            .iter()
            .zip(self.max_a_m2.iter())
            .map(|(m, lim)| m.abs() / lim)
            .fold(0.0_f64, f64::max);
        if ratio > 1.0 { m_a_m2 / ratio } else { *m_a_m2 }
    }

    fn check(&self) -> Result<(), ControlError> {
        for v in self.max_a_m2.iter() {
            check_positive("max_a_m2", *v)?;
        }
        Ok(())
    }
}

fn field_norm(field: &'static str, b_t: &Vector3<f64>) -> Result<f64, ControlError> {
    check_finite_vec(field, b_t)?;
    let n = b_t.norm();
    if n < MIN_FIELD_T {
        return Err(ControlError::WeakField {
            field,
            norm_t: n,
            min_t: MIN_FIELD_T,
        });
    }
    Ok(n)
}

/// Gyro feedback dipole of eq. 163, `m = (k/‖B‖²) ω × B` \[A m²\], unsaturated.
///
/// # Errors
/// A field weaker than [`MIN_FIELD_T`] or non-finite inputs.
pub fn gyro_feedback_dipole(
    k_nms: f64,
    omega_b_rad_s: &Vector3<f64>,
    b_field_b_t: &Vector3<f64>,
) -> Result<Vector3<f64>, ControlError> {
    check_finite_vec("omega_b_rad_s", omega_b_rad_s)?;
    let n = field_norm("b_field_b_t", b_field_b_t)?;
    Ok(omega_b_rad_s.cross(b_field_b_t) * (k_nms / (n * n)))
}

/// Backward difference of the unit field direction (eq. 168 on `b = B/‖B‖`) \[1/s\].
///
/// # Errors
/// A non-positive `dt_s`, or a field weaker than [`MIN_FIELD_T`].
pub fn unit_field_rate(
    b_now_t: &Vector3<f64>,
    b_prev_t: &Vector3<f64>,
    dt_s: f64,
) -> Result<Vector3<f64>, ControlError> {
    check_positive("dt_s", dt_s)?;
    let n1 = field_norm("b_now_t", b_now_t)?;
    let n0 = field_norm("b_prev_t", b_prev_t)?;
    Ok((b_now_t / n1 - b_prev_t / n0) / dt_s)
}

/// B-dot dipole (eq. 166 with the unit-vector rate, see the module doc),
/// `m = −(k/‖B‖) ḃ` \[A m²\], unsaturated.
///
/// # Errors
/// As [`unit_field_rate`].
pub fn bdot_dipole(
    k_nms: f64,
    b_now_t: &Vector3<f64>,
    b_prev_t: &Vector3<f64>,
    dt_s: f64,
) -> Result<Vector3<f64>, ControlError> {
    let b_dot = unit_field_rate(b_now_t, b_prev_t, dt_s)?;
    Ok(-b_dot * (k_nms / b_now_t.norm()))
}

/// Bang-bang dipole of eq. 167, `m_i = −m_i^max sign(Ḃ_i)` \[A m²\] (already at the limits).
///
/// # Errors
/// A non-positive `dt_s` or non-finite fields.
pub fn bang_bang_dipole(
    limits: &DipoleLimits,
    b_now_t: &Vector3<f64>,
    b_prev_t: &Vector3<f64>,
    dt_s: f64,
) -> Result<Vector3<f64>, ControlError> {
    check_positive("dt_s", dt_s)?;
    check_finite_vec("b_now_t", b_now_t)?;
    check_finite_vec("b_prev_t", b_prev_t)?;
    let b_dot = (b_now_t - b_prev_t) / dt_s;
    Ok(Vector3::from_fn(|i, _| {
        let s = if b_dot[i] > 0.0 {
            1.0
        } else if b_dot[i] < 0.0 {
            -1.0
        } else {
            0.0
        };
        -limits.max_a_m2[i] * s
    }))
}

/// One of the five detumbling laws of §10.3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DetumbleLaw {
    /// Gyro feedback with a static gain `k` \[N m s\] (eq. 163).
    GyroStatic {
        /// Gain \[N m s\].
        k_nms: f64,
    },
    /// Gyro feedback with the dynamic gain of eq. 170–171.
    GyroDynamic {
        /// Base gain \[N m s\].
        k_nms: f64,
        /// `φ`, `ε`, `ω_max`.
        dynamic: DynamicGain,
    },
    /// B-dot with a static gain (eq. 166).
    BdotStatic {
        /// Gain \[N m s\].
        k_nms: f64,
    },
    /// B-dot with the dynamic gain, `p` from `‖ḃ‖`.
    BdotDynamic {
        /// Base gain \[N m s\].
        k_nms: f64,
        /// `φ`, `ε`, `ω_max`.
        dynamic: DynamicGain,
    },
    /// Bang-bang (eq. 167).
    BangBang,
}

/// Which row of table 8.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Table8Row {
    /// Gyro feedback, static gain `0.75 k*`.
    GyroStatic,
    /// Gyro feedback, dynamic gain `k*`, `φ = 12`, `ε = 1`.
    GyroDynamic,
    /// B-dot, static gain `k*`.
    BdotStatic,
    /// B-dot, dynamic gain `1.5 k*`, `φ = 12`, `ε = 1`.
    BdotDynamic,
    /// Bang-bang (gain ∞).
    BangBang,
}

/// Rate factor `φ` of table 8's dynamic-gain rows.
pub const TABLE8_RATE_FACTOR: f64 = 12.0;
/// Tuning parameter `ε` of table 8's dynamic-gain rows (§10.3).
pub const TABLE8_EPSILON: f64 = 1.0;

impl DetumbleLaw {
    /// The gains chosen in table 8 for a given `k*` ([`k_star_nms`]) and gyro range `ω_max`.
    pub fn table8(row: Table8Row, k_star_nms: f64, omega_max_rad_s: f64) -> Self {
        let dynamic = DynamicGain {
            rate_factor: TABLE8_RATE_FACTOR,
            epsilon: TABLE8_EPSILON,
            omega_max_rad_s,
        };
        match row {
            Table8Row::GyroStatic => Self::GyroStatic {
                k_nms: 0.75 * k_star_nms,
            },
            Table8Row::GyroDynamic => Self::GyroDynamic {
                k_nms: k_star_nms,
                dynamic,
            },
            Table8Row::BdotStatic => Self::BdotStatic { k_nms: k_star_nms },
            Table8Row::BdotDynamic => Self::BdotDynamic {
                k_nms: 1.5 * k_star_nms,
                dynamic,
            },
            Table8Row::BangBang => Self::BangBang,
        }
    }

    /// The saturated dipole command \[A m²\] from the measurements:
    /// `omega_b_rad_s` (gyro, needed by the gyro laws), the field now and one step earlier
    /// (needed by B-dot and bang-bang; `b_prev_t` may be absent for the gyro laws) and the
    /// sample spacing `dt_s`.
    ///
    /// # Errors
    /// A missing input the law needs, invalid parameters, a field weaker than
    /// [`MIN_FIELD_T`], or non-finite inputs.
    pub fn dipole(
        &self,
        omega_b_rad_s: Option<&Vector3<f64>>,
        b_now_t: &Vector3<f64>,
        b_prev_t: Option<&Vector3<f64>>,
        dt_s: f64,
        limits: &DipoleLimits,
    ) -> Result<Vector3<f64>, ControlError> {
        limits.check()?;
        let need_gyro = |law| {
            omega_b_rad_s.ok_or(ControlError::MissingInput {
                field: "omega_b_rad_s",
                law,
            })
        };
        let need_prev = |law| {
            b_prev_t.ok_or(ControlError::MissingInput {
                field: "b_prev_t",
                law,
            })
        };
        let m = match *self {
            Self::GyroStatic { k_nms } => {
                check_non_negative("k_nms", k_nms)?;
                gyro_feedback_dipole(k_nms, need_gyro("gyro feedback")?, b_now_t)?
            }
            Self::GyroDynamic { k_nms, dynamic } => {
                check_non_negative("k_nms", k_nms)?;
                dynamic.check()?;
                let w = need_gyro("gyro feedback (dynamic gain)")?;
                gyro_feedback_dipole(dynamic.gain(k_nms, w.norm()), w, b_now_t)?
            }
            Self::BdotStatic { k_nms } => {
                check_non_negative("k_nms", k_nms)?;
                bdot_dipole(k_nms, b_now_t, need_prev("B-dot")?, dt_s)?
            }
            Self::BdotDynamic { k_nms, dynamic } => {
                check_non_negative("k_nms", k_nms)?;
                dynamic.check()?;
                let prev = need_prev("B-dot (dynamic gain)")?;
                let rate = unit_field_rate(b_now_t, prev, dt_s)?.norm();
                bdot_dipole(dynamic.gain(k_nms, rate), b_now_t, prev, dt_s)?
            }
            Self::BangBang => bang_bang_dipole(limits, b_now_t, need_prev("bang-bang")?, dt_s)?,
        };
        Ok(limits.saturate(&m))
    }
}

/// The magnetometer / magnetorquer duty cycle (§10.3) and its phases: the one scheduler, kept with
/// the magnetorquer hardware in `adcs_actuators::magnetorquer` and re-exported here for the
/// detumbling and desaturation callers.
pub use adcs_actuators::magnetorquer::{DutyCycle, DutyPhase};
