//! Errors of the flight-software nodes: every variant names the configuration field (as its
//! path in the scenario file, e.g. `wheel.axis_b`) and what was expected.

use adcs_control::ControlError;
#[cfg(feature = "full")]
use adcs_environment::TimeError;
#[cfg(feature = "full")]
use adcs_estimation::MekfError;
#[cfg(feature = "full")]
use adcs_geomag::GeomagError;
use adcs_messages::NameError;

/// Why a node could not be built or a run-time setting was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FswError {
    /// A scalar is outside its valid range.
    #[error("{field} is {value}; expected {expected}")]
    Invalid {
        /// Field path, with its unit suffix.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A vector, quaternion or matrix is not acceptable (non-finite, zero, not symmetric …).
    #[error("{field} is not valid: expected {expected}")]
    InvalidVector {
        /// Field path.
        field: &'static str,
        /// What was expected.
        expected: &'static str,
    },
    /// A device name cannot travel on the bus.
    #[error("{field}: {source}")]
    Name {
        /// Field path.
        field: &'static str,
        /// Why the name was refused.
        source: NameError,
    },
    /// A control-law parameter was refused by `adcs-control`.
    #[error("{field}: {source}")]
    Control {
        /// Field path of the parameter group.
        field: &'static str,
        /// The control crate's reason (it names the parameter).
        source: ControlError,
    },
    #[cfg(feature = "full")]
    /// The attitude filter configuration was refused by `adcs-estimation`.
    #[error("{field}: {source}")]
    Estimation {
        /// Field path of the parameter group.
        field: &'static str,
        /// The estimation crate's reason.
        source: MekfError,
    },
    #[cfg(feature = "full")]
    /// The on-board magnetic model cannot be built for the configured epoch.
    #[error("{field}: {source}")]
    MagneticModel {
        /// Field path.
        field: &'static str,
        /// The geomag crate's reason.
        source: GeomagError,
    },
    #[cfg(feature = "full")]
    /// An epoch could not be parsed.
    #[error("{field}: {source}")]
    Time {
        /// Field path.
        field: &'static str,
        /// The parser's reason.
        source: TimeError,
    },
    /// A transition table refers to a mode that has no output row.
    #[error("{field}: mode {mode} has no row; expected every mode of the table to be listed")]
    UnknownMode {
        /// Field path.
        field: &'static str,
        /// The mode value.
        mode: u32,
    },
}

/// Checks a scalar that must be finite and `> 0`.
pub(crate) fn check_positive(field: &'static str, value: f64) -> Result<f64, FswError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(FswError::Invalid {
            field,
            value,
            expected: "a finite value > 0",
        })
    }
}

/// Checks a scalar that must be finite and `>= 0`.
pub(crate) fn check_non_negative(field: &'static str, value: f64) -> Result<f64, FswError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(FswError::Invalid {
            field,
            value,
            expected: "a finite value >= 0",
        })
    }
}
