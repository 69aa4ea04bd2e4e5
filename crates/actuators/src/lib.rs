//! Actuator models of the thesis, chapter 7, for the Infante ADCS simulator.
//!
//! Infante carries (thesis §3) four reaction wheels in a pyramid and three magnetorquers for
//! detumbling and momentum dumping.
//!
//! | module | what | thesis |
//! |---|---|---|
//! | [`magnetorquer`] | dipole limits, `L = m × B`, the magnetometer / torquer / dither duty cycle, decaying dither | §3, §7.5 eq. 92, §10.3 |
//! | [`wheel`] | brushless DC motor, friction, torque PID with anti-windup, limits, failure modes | §7.6 eq. 93–97, table 7, figs 35–37 |
//! | [`assembly`] | wheel axis layouts: triad, 4-wheel pyramid, 6-wheel pyramid, two pyramids, any list | §7.6.1 eq. 98–101, §9 eq. 133–140 |
//!
//! Sign convention, end to end (docs/design-notes.md §2): a wheel torque is the torque the motor applies to its
//! rotor about the rotor's spin axis; positive accelerates the rotor positively; the body feels
//! the opposite (eq. 21, `L − L^w`).
//!
//! Parameters are plain public structs with serde (`deny_unknown_fields`), SI units, the unit in
//! the field name, and the datasheet values as named constructors.

pub mod assembly;
mod error;
pub mod magnetorquer;
pub mod wheel;

pub use error::ActuatorError;

/// Revolutions per minute to radians per second.
pub const RAD_S_PER_RPM: f64 = std::f64::consts::TAU / 60.0;

/// Checks a parameter that must be finite and `> 0`.
pub(crate) fn check_positive(field: &'static str, value: f64) -> Result<(), ActuatorError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ActuatorError::Invalid {
            field,
            value,
            expected: "a finite value > 0",
        })
    }
}

/// Checks a parameter that must be finite and `>= 0`.
pub(crate) fn check_non_negative(field: &'static str, value: f64) -> Result<(), ActuatorError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ActuatorError::Invalid {
            field,
            value,
            expected: "a finite value >= 0",
        })
    }
}

/// Checks a value that must be finite.
pub(crate) fn check_finite(field: &'static str, value: f64) -> Result<(), ActuatorError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ActuatorError::Invalid {
            field,
            value,
            expected: "a finite number",
        })
    }
}
