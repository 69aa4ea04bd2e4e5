//! Sensor models of the thesis, chapter 7, for the Infante ADCS simulator.
//!
//! Infante carries (thesis §3) a coarse sun sensor of six photodiodes, two magnetometers (an inner
//! low-precision one for detumbling and an outer one deployed after detumbling), a star tracker, a
//! coarse low-power gyroscope that runs all mission long and a precise gyroscope switched on when
//! needed. Each lives in its own module:
//!
//! | module | device | thesis |
//! |---|---|---|
//! | [`gyro`] | Bosch BMG250 (coarse), Safran STIM210 (precise) | §7.1, tables 3–4, eq. 83–85 |
//! | [`allan`] | overlapping Allan deviation, analytic Allan deviation of the gyro model | §7.1, eq. 88, figs 28–30 |
//! | [`sun_sensor`] | six-face coarse sun sensor, Earth albedo sources and on-board compensation | §6.6, §7.2, eq. 79–82, fig. 31 |
//! | [`magnetometer`] | ST IIS2MDC (inner), Bosch BMM150 (outer) | §7.3, table 5 |
//! | [`star_tracker`] | KU Leuven CubeSat star tracker | §7.4, table 6, eq. 90–91 |
//! | [`noise`] | reproducible noise streams, Gauss–Markov processes | docs/design-notes.md §4 (determinism) |
//!
//! Every random number comes from a [`noise::NoiseStream`] seeded from the pair
//! (scenario seed, device id), so adding or removing a device never changes the samples of
//! another. Every model draws the same count of random numbers per step whatever its inputs
//! (eclipse, torquers on, sun in the field of view), so a stream's alignment never depends on the
//! scenario's history.
//!
//! All parameters are plain public structs that deserialise with serde (`deny_unknown_fields`),
//! SI units with the unit in the field name, with the datasheet values as named constructors.
//! Absent measurements are `None`, never zeros.

pub mod allan;
mod error;
pub mod gyro;
pub mod magnetometer;
pub mod noise;
pub mod star_tracker;
pub mod sun_sensor;

pub use error::SensorError;

/// Arc-seconds to radians.
pub const RAD_PER_ARCSEC: f64 = std::f64::consts::PI / (180.0 * 3600.0);
/// Degrees to radians.
pub const RAD_PER_DEG: f64 = std::f64::consts::PI / 180.0;
/// Micro-tesla to tesla.
pub const T_PER_UT: f64 = 1e-6;

/// Checks that a step is finite and strictly positive.
pub(crate) fn check_dt(dt_s: f64) -> Result<(), SensorError> {
    if dt_s.is_finite() && dt_s > 0.0 {
        Ok(())
    } else {
        Err(SensorError::Invalid {
            field: "dt_s",
            value: dt_s,
            expected: "a finite step > 0 s",
        })
    }
}

/// Checks a parameter that must be finite and `>= 0`.
pub(crate) fn check_non_negative(field: &'static str, value: f64) -> Result<(), SensorError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(SensorError::Invalid {
            field,
            value,
            expected: "a finite value >= 0",
        })
    }
}

/// Checks a parameter that must be finite and `> 0`.
pub(crate) fn check_positive(field: &'static str, value: f64) -> Result<(), SensorError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SensorError::Invalid {
            field,
            value,
            expected: "a finite value > 0",
        })
    }
}

/// Checks that every component of an input vector is finite.
pub(crate) fn check_vector(
    field: &'static str,
    v: &nalgebra::Vector3<f64>,
) -> Result<(), SensorError> {
    match v.iter().find(|c| !c.is_finite()) {
        Some(&value) => Err(SensorError::Invalid {
            field,
            value,
            expected: "finite components",
        }),
        None => Ok(()),
    }
}

/// Rounds `x` to the nearest multiple of `step` (`step > 0`).
pub(crate) fn quantise(x: f64, step: f64) -> f64 {
    (x / step).round() * step
}
