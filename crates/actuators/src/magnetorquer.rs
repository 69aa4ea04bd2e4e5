//! Magnetorquers: dipole limits, magnetic torque, and the duty cycle with a decaying dither.
//!
//! # Model (thesis §7.5, eq. 92; §3; §10.3)
//! Three coils along the body axes produce a dipole `m` [A m²], limited per axis to
//! 0.52 / 0.52 / 1.0 A m² (Tekever's figures, §7.5); the torque is `L = m × B` (eq. 92), coils
//! completely controllable and linear, no residual dipole (thesis §6: removed by the dither).
//! Two saturation rules are offered: per axis ([`MagnetorquerParams::saturate_per_axis`], each
//! coil clamps independently, changing the direction) and uniform scaling
//! ([`MagnetorquerParams::saturate_scaled`], keeps the commanded direction).
//!
//! # Duty cycle (§10.3)
//! The magnetometer cannot read while the coils are driven, so the torquer node cycles
//! magnetometer (2 s) → torquer (2 s) → dither (1 s), period 5 s, starting with the magnetometer
//! phase at `t = 0`. [`DutyCycle::phase_at`] answers, for a simulated time in integer
//! nanoseconds, which phase it is, and [`DutyCycle::phase_info_at`] also how long it has lasted
//! and how long it has left. This is the workspace's one duty-cycle scheduler: the flight
//! software reaches it as `adcs_control::detumble::DutyCycle` (a re-export).
//!
//! # Dither (our choice; the thesis names the signal, §3 and §6, but gives no shape)
//! A degaussing sequence: starting from the last torquer dipole `m₀`, the dipole reverses
//! polarity every `half_period_s` with amplitude shrinking by `decay_ratio` each time:
//! `m(t) = m₀ (−r)^{k+1}`, `k = ⌊t / half_period⌋`, for `t` in the dither phase, zero after it.
//! Defaults: half-period 50 ms (20 reversals in the 1 s phase) and `r = 0.7`, so the last level
//! is `0.7²⁰ ≈ 8e-4 m₀`. The mean dipole over the phase is `−m₀ r (1 − (−r)ⁿ)/((1 + r) n)`
//! (≈ −2 % of `m₀` for the defaults): a small, modelled disturbance, not zero.
//!
//! Limitations: no coil inductance or current dynamics, no hysteresis or residual dipole model,
//! no coupling into the magnetometer beyond "invalid while driven".

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::{ActuatorError, check_positive};

/// Magnetorquer limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MagnetorquerParams {
    /// Maximum dipole magnitude per body axis x, y, z [A m²].
    pub max_dipole_am2: [f64; 3],
}

impl MagnetorquerParams {
    /// Infante's Tekever magnetorquers (§7.5): 0.52, 0.52, 1.0 A m².
    pub fn infante() -> Self {
        Self {
            max_dipole_am2: [0.52, 0.52, 1.0],
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// A limit that is not finite and `> 0`.
    pub fn validate(&self) -> Result<(), ActuatorError> {
        for &m in &self.max_dipole_am2 {
            check_positive("max_dipole_am2", m)?;
        }
        Ok(())
    }

    /// Each axis clamped to its limit independently.
    pub fn saturate_per_axis(&self, m_cmd_am2: &Vector3<f64>) -> Vector3<f64> {
        Vector3::from_fn(|i, _| m_cmd_am2[i].clamp(-self.max_dipole_am2[i], self.max_dipole_am2[i]))
    }

    /// The command scaled down uniformly until every axis is within its limit (direction kept).
    pub fn saturate_scaled(&self, m_cmd_am2: &Vector3<f64>) -> Vector3<f64> {
        let worst = (0..3)
            .map(|i| m_cmd_am2[i].abs() / self.max_dipole_am2[i])
            .fold(0.0, f64::max);
        if worst > 1.0 {
            m_cmd_am2 / worst
        } else {
            *m_cmd_am2
        }
    }
}

/// Magnetic torque `L = m × B` (eq. 92) [N m] of a dipole `m_am2` [A m²] in the field `b_t` \[T\],
/// both in the body frame.
pub fn magnetic_torque(m_am2: &Vector3<f64>, b_t: &Vector3<f64>) -> Vector3<f64> {
    m_am2.cross(b_t)
}

/// Durations of the duty cycle phases in seconds (§10.3), for configuration files; turned into
/// the integer-nanosecond [`DutyCycle`] by [`DutyCycle::new`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DutyCycleParams {
    /// Magnetometer reading phase \[s\].
    pub magnetometer_s: f64,
    /// Torquer actuation phase \[s\].
    pub torquer_s: f64,
    /// Dither phase \[s\].
    pub dither_s: f64,
}

impl Default for DutyCycleParams {
    fn default() -> Self {
        Self::thesis()
    }
}

impl DutyCycleParams {
    /// The thesis' cycle: 2 s magnetometer (a finite difference needs two readings), 2 s
    /// actuation, 1 s dither.
    pub fn thesis() -> Self {
        Self {
            magnetometer_s: 2.0,
            torquer_s: 2.0,
            dither_s: 1.0,
        }
    }
}

/// Phase of the magnetometer / magnetorquer cycle (§10.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DutyPhase {
    /// Torquers off, magnetometer sampling (the field is clean).
    Measure,
    /// Torquers on with the last command; magnetometer readings are corrupted.
    Actuate,
    /// Torquers running the dither / demagnetisation signal before the next measurement.
    Dither,
}

impl DutyPhase {
    /// Whether the coils carry current (the magnetometer is then unusable).
    pub fn coils_active(self) -> bool {
        !matches!(self, Self::Measure)
    }
}

/// Where in the duty cycle a given time falls.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PhaseInfo {
    /// The phase.
    pub phase: DutyPhase,
    /// Index of the cycle since `t = 0`.
    pub cycle: u64,
    /// Time since the phase began \[ns\].
    pub elapsed_ns: u64,
    /// Time until the phase ends \[ns\].
    pub remaining_ns: u64,
}

/// The repeating measure / actuate / dither cycle, in integer nanoseconds from the cycle start
/// (the one duty-cycle scheduler of the workspace; `adcs_control::detumble` re-exports it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DutyCycle {
    /// Magnetometer window \[ns\].
    pub measure_ns: u64,
    /// Torquer actuation window \[ns\].
    pub actuate_ns: u64,
    /// Dither window \[ns\].
    pub dither_ns: u64,
}

fn to_ns(field: &'static str, s: f64) -> Result<u64, ActuatorError> {
    // Up to ~ 1 year per phase; zero-length torquer and dither phases are allowed.
    if !(s.is_finite() && (0.0..=3.2e7).contains(&s)) {
        return Err(ActuatorError::Invalid {
            field,
            value: s,
            expected: "a duration in [0, 3.2e7] s",
        });
    }
    Ok((s * 1e9).round() as u64)
}

impl DutyCycle {
    /// The thesis' cycle: 2 s magnetometer, 2 s torquers, 1 s dither (§10.3).
    pub fn thesis() -> Self {
        Self {
            measure_ns: 2_000_000_000,
            actuate_ns: 2_000_000_000,
            dither_ns: 1_000_000_000,
        }
    }

    /// The scheduler for durations in seconds.
    ///
    /// # Errors
    /// A negative or non-finite duration, or a magnetometer phase of zero length.
    pub fn new(params: &DutyCycleParams) -> Result<Self, ActuatorError> {
        let measure_ns = to_ns("magnetometer_s", params.magnetometer_s)?;
        if measure_ns == 0 {
            return Err(ActuatorError::Invalid {
                field: "magnetometer_s",
                value: params.magnetometer_s,
                expected: "a magnetometer phase > 0 s",
            });
        }
        Ok(Self {
            measure_ns,
            actuate_ns: to_ns("torquer_s", params.torquer_s)?,
            dither_ns: to_ns("dither_s", params.dither_s)?,
        })
    }

    /// Length of one cycle \[ns\] (saturating at `u64::MAX`).
    pub fn period_ns(&self) -> u64 {
        self.measure_ns
            .saturating_add(self.actuate_ns)
            .saturating_add(self.dither_ns)
    }

    /// The phase at `t_ns` after the cycle start; phase windows are half-open `[start, end)`.
    ///
    /// # Errors
    /// A cycle of zero length.
    pub fn phase_at(&self, t_ns: u64) -> Result<DutyPhase, ActuatorError> {
        self.phase_info_at(t_ns).map(|p| p.phase)
    }

    /// The phase at `t_ns` with the cycle index and the time elapsed in and left of the phase.
    ///
    /// # Errors
    /// A cycle of zero length.
    pub fn phase_info_at(&self, t_ns: u64) -> Result<PhaseInfo, ActuatorError> {
        let period = self.period_ns();
        if period == 0 {
            return Err(ActuatorError::Invalid {
                field: "DutyCycle period_ns",
                value: 0.0,
                expected: "a cycle longer than zero",
            });
        }
        let cycle = t_ns / period;
        let t = t_ns % period;
        let measure_end = self.measure_ns;
        let actuate_end = self.measure_ns.saturating_add(self.actuate_ns);
        let (phase, elapsed_ns, len) = if t < measure_end {
            (DutyPhase::Measure, t, self.measure_ns)
        } else if t < actuate_end {
            (DutyPhase::Actuate, t - measure_end, self.actuate_ns)
        } else {
            (DutyPhase::Dither, t - actuate_end, self.dither_ns)
        };
        Ok(PhaseInfo {
            phase,
            cycle,
            elapsed_ns,
            remaining_ns: len.saturating_sub(elapsed_ns),
        })
    }
}

/// Shape of the decaying dither (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DitherParams {
    /// Time between polarity reversals \[s\].
    pub half_period_s: f64,
    /// Amplitude ratio between consecutive levels, in `[0, 1)`.
    pub decay_ratio: f64,
}

impl DitherParams {
    /// 50 ms levels, ratio 0.7 (our choice; module docs).
    pub fn default_infante() -> Self {
        Self {
            half_period_s: 0.05,
            decay_ratio: 0.7,
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// A half-period that is not `> 0`, or a ratio outside `[0, 1)`.
    pub fn validate(&self) -> Result<(), ActuatorError> {
        check_positive("half_period_s", self.half_period_s)?;
        if !(0.0..1.0).contains(&self.decay_ratio) {
            return Err(ActuatorError::Invalid {
                field: "decay_ratio",
                value: self.decay_ratio,
                expected: "a ratio in [0, 1)",
            });
        }
        Ok(())
    }

    /// Dither dipole `m₀ (−r)^{k+1}` at `t_in_dither_s` into a dither phase of `dither_s`,
    /// starting from the last actuation dipole `m0_am2`; zero outside `[0, dither_s)`.
    pub fn dipole(&self, m0_am2: &Vector3<f64>, t_in_dither_s: f64, dither_s: f64) -> Vector3<f64> {
        if !(t_in_dither_s >= 0.0 && t_in_dither_s < dither_s) {
            return Vector3::zeros();
        }
        let k = (t_in_dither_s / self.half_period_s).floor();
        m0_am2 * (-self.decay_ratio).powi(k as i32 + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NS: u64 = 1_000_000_000;

    /// §10.3: 2 s magnetometer, 2 s torquers, 1 s dither, repeating every 5 s (merged from the
    /// former copies in this crate and in `adcs-control`).
    #[test]
    fn duty_cycle_phases_follow_section_10_3() {
        let d = DutyCycle::new(&DutyCycleParams::thesis()).unwrap();
        assert_eq!(d, DutyCycle::thesis());
        assert_eq!(d.period_ns(), 5 * NS);
        let expect = [
            (0, DutyPhase::Measure),
            (NS, DutyPhase::Measure),
            (2 * NS - 1, DutyPhase::Measure),
            (2 * NS, DutyPhase::Actuate),
            (4 * NS - 1, DutyPhase::Actuate),
            (4 * NS, DutyPhase::Dither),
            (5 * NS - 1, DutyPhase::Dither),
            (5 * NS, DutyPhase::Measure),
            (1_000 * 5 * NS + 3 * NS, DutyPhase::Actuate),
            (1_000_000 * NS + 3 * NS, DutyPhase::Actuate),
        ];
        for (t, phase) in expect {
            assert_eq!(d.phase_at(t).unwrap(), phase, "t = {t} ns");
        }
        let p = d.phase_info_at(7 * NS + 500).unwrap();
        assert_eq!(p.phase, DutyPhase::Actuate);
        assert_eq!(
            (p.cycle, p.elapsed_ns, p.remaining_ns),
            (1, 500, 2 * NS - 500)
        );
        // Over whole cycles, the coils are off 40 % of the time (2 s of 5 s).
        let off = (0..500u64)
            .filter(|k| !d.phase_at(k * NS / 10).unwrap().coils_active())
            .count();
        assert_eq!(off, 200);
        assert!(
            DutyCycle::new(&DutyCycleParams {
                magnetometer_s: 0.0,
                ..DutyCycleParams::thesis()
            })
            .is_err()
        );
        assert!(
            DutyCycle::new(&DutyCycleParams {
                torquer_s: -1.0,
                ..DutyCycleParams::thesis()
            })
            .is_err()
        );
        assert!(
            DutyCycle {
                measure_ns: 0,
                actuate_ns: 0,
                dither_ns: 0
            }
            .phase_at(0)
            .is_err()
        );
    }

    #[test]
    fn saturation_rules() {
        let p = MagnetorquerParams::infante();
        let m = Vector3::new(1.04, -0.26, 0.5);
        assert_eq!(p.saturate_per_axis(&m), Vector3::new(0.52, -0.26, 0.5));
        let s = p.saturate_scaled(&m);
        assert!((s - m / 2.0).norm() < 1e-15);
        let small = Vector3::new(0.1, 0.1, 0.1);
        assert_eq!(p.saturate_scaled(&small), small);
    }

    /// `m × B` is perpendicular to B (no torque along the field, §7.5) with magnitude
    /// |m||B| sin θ.
    #[test]
    fn torque_is_m_cross_b() {
        let m = Vector3::new(0.52, 0.0, 0.0);
        let b = Vector3::new(0.0, 30e-6, 0.0);
        assert_eq!(
            magnetic_torque(&m, &b),
            Vector3::new(0.0, 0.0, 0.52 * 30e-6)
        );
        let b2 = Vector3::new(1e-5, -2e-5, 3e-5);
        let l = magnetic_torque(&Vector3::new(0.3, 0.4, -1.0), &b2);
        assert!(l.dot(&b2).abs() < 1e-20);
    }

    /// The dither's time-average over the phase equals the geometric-series closed form, it
    /// alternates sign, and it has decayed to r^n by the end.
    #[test]
    fn dither_mean_and_decay_match_closed_form() {
        let d = DitherParams::default_infante();
        let m0 = Vector3::new(0.5, -0.2, 1.0);
        let dither_s = 1.0;
        let n = 20; // levels in the phase
        let steps = 100_000; // midpoint rule, exact for a piecewise-constant signal aligned to levels
        let h = dither_s / steps as f64;
        let mean = (0..steps).fold(Vector3::zeros(), |acc, i| {
            acc + d.dipole(&m0, (i as f64 + 0.5) * h, dither_s)
        }) / steps as f64;
        let r = d.decay_ratio;
        let closed = -m0 * r * (1.0 - (-r).powi(n)) / ((1.0 + r) * n as f64);
        assert!((mean - closed).norm() < 1e-12, "{mean:?} vs {closed:?}");
        assert!(d.dipole(&m0, 0.01, dither_s).dot(&m0) < 0.0);
        assert!(d.dipole(&m0, 0.06, dither_s).dot(&m0) > 0.0);
        let last = d.dipole(&m0, 0.999, dither_s);
        assert!((last.norm() / m0.norm() - r.powi(n)).abs() < 1e-12);
        assert_eq!(d.dipole(&m0, 1.0, dither_s), Vector3::zeros());
    }
}
