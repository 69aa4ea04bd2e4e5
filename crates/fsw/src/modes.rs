//! The mode manager: either the eight parallel state machines of thesis chapter 11
//! ([`machines`], figs 69–79, built with [`ModesNode::with_machines`]), or the minimal
//! DETUMBLE ⇄ POINTING machine below ([`ModesNode::new`]), kept for scenarios without a
//! `[modes]` section.
//!
//! # Flags
//! [`ModeState::flags`] carries the boolean outputs of thesis table 9 (`FLAG_*`). The full
//! manager also sets [`ModeState::VALID_COMMANDS`]: then the device flags are power requests the
//! plant honours, and `attitude_command_rad` the target the ADS flies.
//!
//! # The minimal machine
//!
//! # What is modelled
//! The main machine "a" of thesis §11 (figs 69–70) reduced to its first two effective states:
//! - [`MainMode::Detumble`] (thesis state a10): the magnetorquers detumble, the wheels hold.
//! - [`MainMode::Pointing`] (a20, with a30/a40 folded in): the wheels regulate, the magnetorquers
//!   desaturate.
//! - [`MainMode::Standby`] (the machines' common start state) leaves at once for DETUMBLE, as the
//!   thesis assumes the ADCS starts after ejection.
//!
//! Transitions (the default [`DEFAULT_TRANSITIONS`]):
//! - DETUMBLE → POINTING once the rate norm has stayed below `pointing_below_rad_s` for
//!   `dwell_s`. The thesis ends detumbling when `‖ω‖` reaches 0.02 rad/s (§10.3, the runs of
//!   table 8), the default threshold here; the dwell (default 60 s, our choice: twelve 5 s
//!   magnetometer–torquer cycles) keeps one low noisy sample from switching.
//! - POINTING → DETUMBLE as soon as the rate norm exceeds `detumble_above_rad_s` (default
//!   0.04 rad/s, our choice). The thesis asks for this threshold to be above anything a manoeuvre
//!   produces: a 30° roll step with the dynamic gains peaks near 0.02 rad/s, and 0.04 rad/s is
//!   about the rate a 4-wheel pyramid of 83.9 mN m s wheels can still absorb on Infante's
//!   largest axis (thesis table 7).
//!
//! The rate is the estimate on the attitude bus when it is valid, else the coarse gyro, else the
//! precise gyro; with no rate at all the dwell timer restarts and no transition fires.
//!
//! # Limitations
//! - The thesis' guards use the total momentum in the local frame, battery level and ε
//!   (§11, tables 9–11); this minimal version uses the rate norm only, as the brief asks.
//! - Only the main machine; `sub_states[0]` carries its state, the other seven are zero.

use adcs_messages::{AttitudeBus, ModeState, SensorFrame};
use serde::Deserialize;

use crate::error::{FswError, check_non_negative, check_positive};
use crate::{finite, vec3};

// The meaning of `ModeState::flags` sits beside the message (`adcs_messages::mode_flags`);
// re-exported here, where the mode manager sets them.
pub use adcs_messages::mode_flags::*;

pub mod machines;

/// The main mode, carried as `u32` in [`ModeState::main_mode`]; the values follow the thesis'
/// state labels (a10, a20).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u32)]
pub enum MainMode {
    /// Start state: nothing is actuated.
    Standby = 0,
    /// Magnetic detumbling (thesis a10).
    Detumble = 10,
    /// Attitude regulation with the wheels (thesis a20–a40).
    Pointing = 20,
}

impl From<MainMode> for u32 {
    fn from(m: MainMode) -> u32 {
        m as u32
    }
}

impl TryFrom<u32> for MainMode {
    type Error = FswError;
    fn try_from(v: u32) -> Result<Self, FswError> {
        match v {
            0 => Ok(Self::Standby),
            10 => Ok(Self::Detumble),
            20 => Ok(Self::Pointing),
            mode => Err(FswError::UnknownMode {
                field: "main_mode",
                mode,
            }),
        }
    }
}

/// A condition evaluated each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Guard {
    /// Always true.
    Always,
    /// The rate norm has been below `pointing_below_rad_s` for at least `dwell_s`.
    RateBelowForDwell,
    /// The rate norm is above `detumble_above_rad_s`.
    RateAbove,
}

/// One row of the transition table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Transition {
    /// State the row applies in.
    pub from: MainMode,
    /// Condition.
    pub guard: Guard,
    /// Next state.
    pub to: MainMode,
}

/// The default table (module doc). Rows are tried in order; the first true guard fires; at
/// most one transition per step.
pub const DEFAULT_TRANSITIONS: &[Transition] = &[
    Transition {
        from: MainMode::Standby,
        guard: Guard::Always,
        to: MainMode::Detumble,
    },
    Transition {
        from: MainMode::Detumble,
        guard: Guard::RateBelowForDwell,
        to: MainMode::Pointing,
    },
    Transition {
        from: MainMode::Pointing,
        guard: Guard::RateAbove,
        to: MainMode::Detumble,
    },
];

/// The flags each mode publishes.
pub const MODE_FLAGS: &[(MainMode, u32)] = &[
    (MainMode::Standby, 0),
    (MainMode::Detumble, FLAG_DETUMBLING),
    (MainMode::Pointing, FLAG_REGULATION | FLAG_DESATURATION),
];

fn flags_of(mode: MainMode) -> u32 {
    MODE_FLAGS
        .iter()
        .find(|(m, _)| *m == mode)
        .map_or(0, |(_, f)| *f)
}

fn default_initial_mode() -> MainMode {
    MainMode::Standby
}
fn default_pointing_below() -> f64 {
    0.02
}
fn default_detumble_above() -> f64 {
    0.04
}
fn default_dwell() -> f64 {
    60.0
}

/// Thresholds of the mode manager.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModesConfig {
    /// State at start (default standby, which leaves for detumble at the first step).
    #[serde(default = "default_initial_mode")]
    pub initial_mode: MainMode,
    /// DETUMBLE ends below this rate norm \[rad/s\] (thesis §10.3: 0.02).
    #[serde(default = "default_pointing_below")]
    pub pointing_below_rad_s: f64,
    /// POINTING falls back to DETUMBLE above this rate norm \[rad/s\] (default 0.04).
    #[serde(default = "default_detumble_above")]
    pub detumble_above_rad_s: f64,
    /// Time the rate must stay below `pointing_below_rad_s` \[s\] (default 60).
    #[serde(default = "default_dwell")]
    pub dwell_s: f64,
}

impl Default for ModesConfig {
    fn default() -> Self {
        Self {
            initial_mode: default_initial_mode(),
            pointing_below_rad_s: default_pointing_below(),
            detumble_above_rad_s: default_detumble_above(),
            dwell_s: default_dwell(),
        }
    }
}

/// Where the rate norm came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RateSource {
    /// The attitude estimate.
    Estimate,
    /// The coarse gyro.
    CoarseGyro,
    /// The precise gyro.
    PreciseGyro,
}

/// Inputs of one step.
#[derive(Debug, Clone, Copy, Default)]
pub struct ModesInputs<'a> {
    /// The attitude bus of this step.
    pub attitude: Option<&'a AttitudeBus>,
    /// The sensor frame of this step.
    pub sensors: Option<&'a SensorFrame>,
}

/// What the mode manager publishes.
#[derive(Debug, Clone, PartialEq)]
pub struct ModesOutputs {
    /// The mode state (modes → ads, mtq, wheels, recorder).
    pub state: ModeState,
    /// The rate norm used \[rad/s\] and its source, if any.
    pub rate: Option<(f64, RateSource)>,
    /// The transition that fired this step.
    pub transition: Option<Transition>,
}

/// The mode manager: the eight machines or the minimal one.
#[derive(Debug, Clone, PartialEq)]
pub struct ModesNode {
    kind: Kind,
}

#[derive(Debug, Clone, PartialEq)]
enum Kind {
    Minimal(MinimalNode),
    Machines(Box<machines::Machines>),
}

impl ModesNode {
    /// The minimal manager with the default table.
    ///
    /// # Errors
    /// As [`ModesNode::with_table`].
    pub fn new(config: &ModesConfig) -> Result<Self, FswError> {
        Self::with_table(config, DEFAULT_TRANSITIONS)
    }

    /// The minimal manager with a custom transition table.
    ///
    /// # Errors
    /// A non-positive threshold, `detumble_above_rad_s <= pointing_below_rad_s` (no
    /// hysteresis), a negative or non-finite dwell, or a table row whose mode has no entry in
    /// [`MODE_FLAGS`].
    pub fn with_table(config: &ModesConfig, table: &[Transition]) -> Result<Self, FswError> {
        Ok(Self {
            kind: Kind::Minimal(MinimalNode::with_table(config, table)?),
        })
    }

    /// The eight machines of chapter 11 ([`machines`]).
    ///
    /// # Errors
    /// As [`machines::Machines::new`].
    pub fn with_machines(
        config: &machines::MachinesConfig,
        start_epoch_utc: &str,
    ) -> Result<Self, FswError> {
        Ok(Self {
            kind: Kind::Machines(Box::new(machines::Machines::new(config, start_epoch_utc)?)),
        })
    }

    /// The eight machines, if this is the full manager.
    pub fn machines(&self) -> Option<&machines::Machines> {
        match &self.kind {
            Kind::Machines(m) => Some(m),
            Kind::Minimal(_) => None,
        }
    }

    /// The main mode code (`ModeState::main_mode`).
    pub fn main_mode(&self) -> u32 {
        match &self.kind {
            Kind::Minimal(m) => u32::from(m.mode),
            Kind::Machines(m) => m.states()[machines::idx::MAIN],
        }
    }

    /// The minimal machine's mode (`Standby` for the full manager before it starts).
    pub fn mode(&self) -> MainMode {
        MainMode::try_from(self.main_mode()).unwrap_or(MainMode::Standby)
    }

    /// One step at simulated time `t_ns` (since the scenario start).
    pub fn step(&mut self, step: u64, t_ns: i64, inputs: &ModesInputs<'_>) -> ModesOutputs {
        match &mut self.kind {
            Kind::Minimal(m) => m.step(step, t_ns, inputs),
            Kind::Machines(m) => ModesOutputs {
                state: m.step(step, t_ns, inputs),
                rate: rate_norm(inputs),
                transition: None,
            },
        }
    }
}

/// The minimal manager.
#[derive(Debug, Clone, PartialEq)]
struct MinimalNode {
    table: Vec<Transition>,
    mode: MainMode,
    pointing_below_rad_s: f64,
    detumble_above_rad_s: f64,
    dwell_ns: i64,
    /// Time since which the rate has been continuously below `pointing_below_rad_s`.
    below_since_ns: Option<i64>,
}

impl MinimalNode {
    fn with_table(config: &ModesConfig, table: &[Transition]) -> Result<Self, FswError> {
        check_positive("modes.pointing_below_rad_s", config.pointing_below_rad_s)?;
        check_positive("modes.detumble_above_rad_s", config.detumble_above_rad_s)?;
        if config.detumble_above_rad_s <= config.pointing_below_rad_s {
            return Err(FswError::Invalid {
                field: "modes.detumble_above_rad_s",
                value: config.detumble_above_rad_s,
                expected: "a rate above modes.pointing_below_rad_s (hysteresis)",
            });
        }
        let dwell_s = check_non_negative("modes.dwell_s", config.dwell_s)?;
        if dwell_s > 1e9 {
            return Err(FswError::Invalid {
                field: "modes.dwell_s",
                value: dwell_s,
                expected: "a dwell below 1e9 s",
            });
        }
        for row in table {
            for m in [row.from, row.to] {
                if !MODE_FLAGS.iter().any(|(k, _)| *k == m) {
                    return Err(FswError::UnknownMode {
                        field: "modes.table",
                        mode: u32::from(m),
                    });
                }
            }
        }
        Ok(Self {
            table: table.to_vec(),
            mode: config.initial_mode,
            pointing_below_rad_s: config.pointing_below_rad_s,
            detumble_above_rad_s: config.detumble_above_rad_s,
            // Whole nanoseconds; the bound above keeps the product inside i64.
            dwell_ns: (dwell_s * 1e9).round() as i64,
            below_since_ns: None,
        })
    }

    fn step(&mut self, step: u64, t_ns: i64, inputs: &ModesInputs<'_>) -> ModesOutputs {
        let rate = rate_norm(inputs);
        match rate {
            Some((r, _)) if r < self.pointing_below_rad_s => {
                self.below_since_ns.get_or_insert(t_ns);
            }
            _ => self.below_since_ns = None,
        }
        let mut fired = None;
        for row in &self.table {
            if row.from != self.mode {
                continue;
            }
            let open = match row.guard {
                Guard::Always => true,
                Guard::RateBelowForDwell => self
                    .below_since_ns
                    .is_some_and(|since| t_ns.saturating_sub(since) >= self.dwell_ns),
                Guard::RateAbove => rate.is_some_and(|(r, _)| r > self.detumble_above_rad_s),
            };
            if open {
                fired = Some(*row);
                break;
            }
        }
        if let Some(row) = fired {
            self.mode = row.to;
            self.below_since_ns = None;
        }
        let mut sub_states = [0; 8];
        sub_states[0] = u32::from(self.mode);
        ModesOutputs {
            state: ModeState {
                step,
                main_mode: u32::from(self.mode),
                flags: flags_of(self.mode),
                sub_states,
                transitions: 0,
                fired: u32::from(fired.is_some()),
                valid: ModeState::VALID_MODES,
                _pad: 0,
                attitude_command_rad: [0.0; 3],
            },
            rate,
            transition: fired,
        }
    }
}

/// The rate norm from the best available source.
fn rate_norm(inputs: &ModesInputs<'_>) -> Option<(f64, RateSource)> {
    if let Some(b) = inputs.attitude
        && b.valid & AttitudeBus::VALID_ESTIMATE != 0
        && finite(&b.omega_est_b_rad_s)
    {
        return Some((vec3(&b.omega_est_b_rad_s).norm(), RateSource::Estimate));
    }
    let s = inputs.sensors?;
    if s.valid & SensorFrame::VALID_GYRO_COARSE != 0 && finite(&s.gyro_coarse_rad_s) {
        return Some((vec3(&s.gyro_coarse_rad_s).norm(), RateSource::CoarseGyro));
    }
    if s.valid & SensorFrame::VALID_GYRO_PRECISE != 0 && finite(&s.gyro_precise_rad_s) {
        return Some((vec3(&s.gyro_precise_rad_s).norm(), RateSource::PreciseGyro));
    }
    None
}

#[cfg(test)]
mod tests;
