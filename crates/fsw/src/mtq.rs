//! The magnetorquer node: detumbling and magnetic desaturation of the wheels (thesis §10.3–10.4,
//! eq. 163–174) on the magnetometer–torquer duty cycle.
//!
//! # What is computed
//! - **Duty cycle** ([`DutyCycle`], thesis §10.3: 2 s magnetometer, 2 s torquers, 1 s dither),
//!   phased on the simulated time since the scenario start (cycle `k` spans
//!   `[k·T, (k+1)·T)`, `T` = 5 s by default). With 1 s bus steps a cycle is two measure steps,
//!   two actuate steps and one dither step.
//!   - *Measure*: dipole 0 and `active = 0`, so the magnetometers read the Earth's field; the
//!     node stores the field samples of this window (outer magnetometer when valid, else inner).
//!   - *Actuate*: at the first actuate step of a cycle the command is computed once from the
//!     stored samples and held for the window (`active = 1` while it is non-zero).
//!   - *Dither*: **dipole 0 with `active = 1`** (our choice, documented): the demagnetising
//!     dither is a waveform of 50 ms levels (`adcs-actuators` `DitherParams`), far below the 1 s
//!     bus step, so the bus carries no value for it; the plant may model it, and the
//!     magnetometers stay flagged unusable until the next measure window.
//! - **Detumbling** while the [`ModeState`] carries [`crate::modes::FLAG_DETUMBLING`]: one of the
//!   five laws of [`DetumbleLaw`] (default B-dot on the magnetometer, eq. 166 with the unit field
//!   direction; gyro feedback eq. 163 with the estimate or the coarse gyro). B-dot differences
//!   the two samples of the measure window (eq. 168, `Δt` = their spacing).
//! - **Desaturation** while the mode carries [`crate::modes::FLAG_DESATURATION`] and it is
//!   enabled: `m = (k'/‖B‖²) H^w × B` (eq. 172 in the unit-consistent form of
//!   [`adcs_control::momentum`]) with `H^w = Σ h_l w_l` from the wheels' [`WheelStatus`] summed in
//!   wheel-id order, only while `‖H^w‖` exceeds `min_momentum_nms`. `k'` is configured or, by
//!   default, eq. 174 `k' = ω₀ (1 + sin i)` from the on-board orbit (`ω₀ = |r×v|/r²`,
//!   `cos i = ĥ·ẑ_GCI`).
//! - Dipoles are saturated per axis preserving their direction ([`DipoleLimits::saturate`]).
//!
//! # Assumptions and limitations
//! - Without a valid [`ModeState`] the node is idle (dipole 0, `active = 0`).
//! - A law that lacks an input (no field samples, no rate) commands zero this cycle and reports
//!   why ([`MtqReport::error`]).
//! - The residual rate of B-dot (field rotation along the orbit, ≈ 2ω₀) is not compensated.

use adcs_actuators::magnetorquer::{DutyCycleParams, MagnetorquerParams};
use adcs_control::ControlError;
use adcs_control::detumble::{DetumbleLaw, DipoleLimits, DutyCycle, DutyPhase, DynamicGain};
use adcs_control::momentum::{k_prime_per_s, magnetic_desaturation_dipole};
use adcs_messages::{AttitudeBus, DipoleCommand, ModeState, SensorFrame, WheelStatus};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::error::{FswError, check_non_negative, check_positive};
use crate::modes::{FLAG_DESATURATION, FLAG_DETUMBLING};
use crate::{arr3, finite, vec3};

/// Which detumbling law (thesis §10.3, table 8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DetumbleLawKind {
    /// B-dot, static gain (eq. 166).
    #[default]
    Bdot,
    /// B-dot with the dynamic gain of eq. 170–171.
    BdotDynamic,
    /// Gyro feedback, static gain (eq. 163).
    Gyro,
    /// Gyro feedback with the dynamic gain of eq. 170–171.
    GyroDynamic,
    /// Bang-bang (eq. 167), always at the dipole limits.
    BangBang,
}

/// Which rate the gyro-feedback laws use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RateInput {
    /// The attitude-bus estimate when valid, else the coarse gyro.
    #[default]
    Estimate,
    /// The coarse gyro only.
    CoarseGyro,
}

fn default_rate_factor() -> f64 {
    adcs_control::detumble::TABLE8_RATE_FACTOR
}
fn default_epsilon() -> f64 {
    adcs_control::detumble::TABLE8_EPSILON
}
fn default_omega_max() -> f64 {
    // BMG250 range, 2000 °/s (thesis table 3).
    2000f64.to_radians()
}

/// Detumbling law and gain.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DetumbleConfig {
    /// Law (default B-dot).
    #[serde(default)]
    pub law: DetumbleLawKind,
    /// Gain `k` \[N m s\]; table 8 uses multiples of `k* = 2ω₀(1 + sin i)J_min` (eq. 169),
    /// ≈ 8.4e-3 N m s for 500 km, 97.4° and `J_min` = 1.9 kg m². Not used by bang-bang.
    pub k_nms: f64,
    /// Rate factor `φ` of the dynamic laws (table 8: 12).
    #[serde(default = "default_rate_factor")]
    pub rate_factor: f64,
    /// Tuning parameter `ε` of the dynamic laws (§10.3: 1).
    #[serde(default = "default_epsilon")]
    pub epsilon: f64,
    /// `|ω_max|` of eq. 171 \[rad/s\] (default the coarse gyro range, 2000 °/s).
    #[serde(default = "default_omega_max")]
    pub omega_max_rad_s: f64,
    /// Rate used by the gyro laws.
    #[serde(default)]
    pub rate_input: RateInput,
}

fn default_true() -> bool {
    true
}
fn default_min_momentum() -> f64 {
    // Thesis §10.4.1, figs 65–66: desaturation runs down to ‖H^w‖ = 0.005 N m s.
    0.005
}

/// Magnetic desaturation of the wheels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesaturationConfig {
    /// Desaturate during pointing (default on: the thesis keeps it always on, §10.4.1).
    #[serde(default = "default_true")]
    pub enabled: bool,
    /// `k'` \[1/s\]; absent: eq. 174 from the on-board orbit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gain_per_s: Option<f64>,
    /// No desaturation while `‖H^w‖` is at or below this \[N m s\] (default 0.005, fig. 65).
    #[serde(default = "default_min_momentum")]
    pub min_momentum_nms: f64,
}

impl Default for DesaturationConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            gain_per_s: None,
            min_momentum_nms: default_min_momentum(),
        }
    }
}

fn default_max_dipole() -> [f64; 3] {
    // Infante's torquers (thesis §3), as the actuator model has them.
    MagnetorquerParams::infante().max_dipole_am2
}

/// Configuration of the magnetorquer node.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MtqConfig {
    /// Detumbling law.
    pub detumble: DetumbleConfig,
    /// Desaturation.
    #[serde(default)]
    pub desaturation: DesaturationConfig,
    /// Per-axis dipole limits \[A m²\] (default 0.52, 0.52, 1.0).
    #[serde(default = "default_max_dipole")]
    pub max_dipole_am2: [f64; 3],
    /// The magnetometer / torquer / dither windows \[s\] (default the thesis' 2 s / 2 s / 1 s).
    #[serde(default)]
    pub duty_cycle: DutyCycleParams,
}

/// Inputs of one step.
#[derive(Debug, Clone, Copy, Default)]
pub struct MtqInputs<'a> {
    /// The sensor frame of this step.
    pub sensors: Option<&'a SensorFrame>,
    /// The attitude bus of this step.
    pub attitude: Option<&'a AttitudeBus>,
    /// The wheels' momentum reports of this step (sorted by id; resorted defensively).
    pub wheels: &'a [WheelStatus],
    /// The mode manager's state.
    pub modes: Option<&'a ModeState>,
}

/// What the node is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MtqActivity {
    /// No detumbling or desaturation requested (or nothing to desaturate).
    Idle,
    /// Detumbling.
    Detumble,
    /// Desaturating the wheels.
    Desaturate,
}

/// Diagnostics of one step.
#[derive(Debug, Clone, PartialEq)]
pub struct MtqReport {
    /// Phase of the duty cycle.
    pub phase: DutyPhase,
    /// Activity of the current cycle.
    pub activity: MtqActivity,
    /// Why the command of this cycle is zero, if a law failed.
    pub error: Option<ControlError>,
    /// The wheels' momentum in body axes used by the desaturation \[N m s\].
    pub h_wheels_b_nms: Option<Vector3<f64>>,
}

/// What the node publishes.
#[derive(Debug, Clone, PartialEq)]
pub struct MtqOutputs {
    /// The dipole command (mtq → plant).
    pub command: DipoleCommand,
    /// Diagnostics.
    pub report: MtqReport,
}

/// The magnetorquer node.
#[derive(Debug, Clone, PartialEq)]
pub struct MtqNode {
    law: DetumbleLaw,
    rate_input: RateInput,
    desaturation: DesaturationConfig,
    limits: DipoleLimits,
    duty: DutyCycle,
    /// Cycle index of the stored field samples.
    samples_cycle: Option<i64>,
    /// The last two field samples of the measure window: (t_ns, B \[T\]), older first.
    samples: [Option<(i64, Vector3<f64>)>; 2],
    /// Cycle index, command and activity of the held command.
    held: Option<(i64, Vector3<f64>, MtqActivity, Option<ControlError>)>,
    /// Last wheel momentum used.
    h_wheels_b_nms: Option<Vector3<f64>>,
}

/// Seconds to whole nanoseconds, checked.
fn window_ns(field: &'static str, s: f64) -> Result<u64, FswError> {
    check_non_negative(field, s)?;
    if s > 1e6 {
        return Err(FswError::Invalid {
            field,
            value: s,
            expected: "a window below 1e6 s",
        });
    }
    // Bounded above, so the cast is exact to the nanosecond.
    Ok((s * 1e9).round() as u64)
}

impl MtqNode {
    /// Builds the node.
    ///
    /// # Errors
    /// A negative or non-finite gain or law parameter, non-positive dipole limits, negative
    /// windows or a zero-length cycle, or a desaturation gain or threshold out of range.
    pub fn new(config: &MtqConfig) -> Result<Self, FswError> {
        let d = &config.detumble;
        let k = check_non_negative("mtq.detumble.k_nms", d.k_nms)?;
        let dynamic = DynamicGain {
            rate_factor: check_non_negative("mtq.detumble.rate_factor", d.rate_factor)?,
            epsilon: check_positive("mtq.detumble.epsilon", d.epsilon)?,
            omega_max_rad_s: check_positive("mtq.detumble.omega_max_rad_s", d.omega_max_rad_s)?,
        };
        let law = match d.law {
            DetumbleLawKind::Bdot => DetumbleLaw::BdotStatic { k_nms: k },
            DetumbleLawKind::BdotDynamic => DetumbleLaw::BdotDynamic { k_nms: k, dynamic },
            DetumbleLawKind::Gyro => DetumbleLaw::GyroStatic { k_nms: k },
            DetumbleLawKind::GyroDynamic => DetumbleLaw::GyroDynamic { k_nms: k, dynamic },
            DetumbleLawKind::BangBang => DetumbleLaw::BangBang,
        };
        for &m in &config.max_dipole_am2 {
            check_positive("mtq.max_dipole_am2", m)?;
        }
        if let Some(g) = config.desaturation.gain_per_s {
            check_non_negative("mtq.desaturation.gain_per_s", g)?;
        }
        check_non_negative(
            "mtq.desaturation.min_momentum_nms",
            config.desaturation.min_momentum_nms,
        )?;
        let duty = DutyCycle {
            measure_ns: window_ns(
                "duty_cycle.magnetometer_s",
                config.duty_cycle.magnetometer_s,
            )?,
            actuate_ns: window_ns("duty_cycle.torquer_s", config.duty_cycle.torquer_s)?,
            dither_ns: window_ns("duty_cycle.dither_s", config.duty_cycle.dither_s)?,
        };
        if duty.period_ns() == 0 {
            return Err(FswError::Invalid {
                field: "duty_cycle.magnetometer_s",
                value: 0.0,
                expected: "a duty cycle longer than zero",
            });
        }
        Ok(Self {
            law,
            rate_input: d.rate_input,
            desaturation: config.desaturation,
            limits: DipoleLimits {
                max_a_m2: vec3(&config.max_dipole_am2),
            },
            duty,
            samples_cycle: None,
            samples: [None, None],
            held: None,
            h_wheels_b_nms: None,
        })
    }

    /// One step at simulated time `t_ns` since the scenario start.
    pub fn step(&mut self, step: u64, t_ns: i64, inputs: &MtqInputs<'_>) -> MtqOutputs {
        // `period_ns` is checked > 0 and ≤ 3e15 in `new`, so it fits in i64.
        let period = i64::try_from(self.duty.period_ns()).unwrap_or(i64::MAX);
        let cycle = t_ns.div_euclid(period);
        let in_cycle = t_ns.rem_euclid(period);
        let phase = self
            .duty
            .phase_at(u64::try_from(in_cycle).unwrap_or(0))
            .unwrap_or(DutyPhase::Measure);
        let (dipole, active, activity, error) = match phase {
            DutyPhase::Measure => {
                if self.samples_cycle != Some(cycle) {
                    self.samples = [None, None];
                    self.samples_cycle = Some(cycle);
                }
                if let Some(b) = inputs.sensors.and_then(field_sample) {
                    self.samples = [self.samples[1], Some((t_ns, b))];
                }
                (Vector3::zeros(), 0, MtqActivity::Idle, None)
            }
            DutyPhase::Actuate | DutyPhase::Dither => {
                let held = match &self.held {
                    Some(h) if h.0 == cycle => h.clone(),
                    _ => {
                        let (m, act, err) = self.command(cycle, inputs);
                        let h = (cycle, m, act, err);
                        self.held = Some(h.clone());
                        h
                    }
                };
                let (_, m, act, err) = held;
                let on = u32::from(m != Vector3::zeros());
                if phase == DutyPhase::Actuate {
                    (m, on, act, err)
                } else {
                    (Vector3::zeros(), on, act, err)
                }
            }
        };
        MtqOutputs {
            command: DipoleCommand {
                step,
                dipole_am2: arr3(&dipole),
                active,
                valid: DipoleCommand::VALID_DIPOLE,
            },
            report: MtqReport {
                phase,
                activity,
                error,
                h_wheels_b_nms: self.h_wheels_b_nms,
            },
        }
    }

    /// The command of a cycle, computed once at the start of its actuation.
    fn command(
        &mut self,
        cycle: i64,
        inputs: &MtqInputs<'_>,
    ) -> (Vector3<f64>, MtqActivity, Option<ControlError>) {
        let flags = match inputs.modes {
            Some(m) if m.valid & ModeState::VALID_MODES != 0 => m.flags,
            _ => 0,
        };
        let samples = if self.samples_cycle == Some(cycle) {
            self.samples
        } else {
            [None, None]
        };
        let zero = Vector3::zeros();
        if flags & FLAG_DETUMBLING != 0 {
            return match self.detumble(&samples, inputs) {
                Ok(m) => (m, MtqActivity::Detumble, None),
                Err(e) => (zero, MtqActivity::Detumble, Some(e)),
            };
        }
        if flags & FLAG_DESATURATION != 0 && self.desaturation.enabled {
            let h = match wheel_momentum_b(inputs.wheels) {
                Ok(h) => h,
                Err(e) => return (zero, MtqActivity::Desaturate, Some(e)),
            };
            self.h_wheels_b_nms = Some(h);
            if h.norm() <= self.desaturation.min_momentum_nms {
                return (zero, MtqActivity::Idle, None);
            }
            return match self.desaturate(&h, &samples, inputs) {
                Ok(m) => (m, MtqActivity::Desaturate, None),
                Err(e) => (zero, MtqActivity::Desaturate, Some(e)),
            };
        }
        (zero, MtqActivity::Idle, None)
    }

    fn detumble(
        &self,
        samples: &[Option<(i64, Vector3<f64>)>; 2],
        inputs: &MtqInputs<'_>,
    ) -> Result<Vector3<f64>, ControlError> {
        let (t_now, b_now) = samples[1].ok_or(ControlError::MissingInput {
            field: "magnetometer sample of the measure window",
            law: "detumbling",
        })?;
        let (prev, dt_s) = match samples[0] {
            Some((t0, b0)) if t_now > t0 => (Some(b0), (t_now - t0) as f64 * 1e-9),
            _ => (None, 1.0),
        };
        let rate = self.rate(inputs);
        self.law
            .dipole(rate.as_ref(), &b_now, prev.as_ref(), dt_s, &self.limits)
    }

    fn rate(&self, inputs: &MtqInputs<'_>) -> Option<Vector3<f64>> {
        if self.rate_input == RateInput::Estimate
            && let Some(b) = inputs.attitude
            && b.valid & AttitudeBus::VALID_ESTIMATE != 0
            && finite(&b.omega_est_b_rad_s)
        {
            return Some(vec3(&b.omega_est_b_rad_s));
        }
        let s = inputs.sensors?;
        (s.valid & SensorFrame::VALID_GYRO_COARSE != 0 && finite(&s.gyro_coarse_rad_s))
            .then(|| vec3(&s.gyro_coarse_rad_s))
    }

    fn desaturate(
        &self,
        h_b_nms: &Vector3<f64>,
        samples: &[Option<(i64, Vector3<f64>)>; 2],
        inputs: &MtqInputs<'_>,
    ) -> Result<Vector3<f64>, ControlError> {
        let (_, b) = samples[1].ok_or(ControlError::MissingInput {
            field: "magnetometer sample of the measure window",
            law: "desaturation",
        })?;
        let k = match self.desaturation.gain_per_s {
            Some(k) => k,
            None => {
                let s = inputs
                    .sensors
                    .filter(|s| s.valid & SensorFrame::VALID_ORBIT != 0)
                    .ok_or(ControlError::MissingInput {
                        field: "on-board orbit (for k' of eq. 174)",
                        law: "desaturation",
                    })?;
                let (rate, incl) =
                    orbit_rate_and_inclination(&vec3(&s.r_gci_m), &vec3(&s.v_gci_m_s));
                k_prime_per_s(rate, incl)?
            }
        };
        let m = magnetic_desaturation_dipole(k, h_b_nms, &b)?;
        Ok(self.limits.saturate(&m))
    }
}

/// The field sample of a frame: outer magnetometer when valid, else inner.
fn field_sample(s: &SensorFrame) -> Option<Vector3<f64>> {
    if s.valid & SensorFrame::VALID_MAG_OUTER != 0 && finite(&s.mag_outer_t) {
        Some(vec3(&s.mag_outer_t))
    } else if s.valid & SensorFrame::VALID_MAG_INNER != 0 && finite(&s.mag_inner_t) {
        Some(vec3(&s.mag_inner_t))
    } else {
        None
    }
}

/// `H^w = Σ h_l w_l` over the valid reports, summed in wheel-id order \[N m s\].
///
/// # Errors
/// Two reports with the same wheel id.
pub fn wheel_momentum_b(wheels: &[WheelStatus]) -> Result<Vector3<f64>, ControlError> {
    let mut sorted: Vec<&WheelStatus> = wheels.iter().collect();
    sorted.sort_by_key(|w| w.wheel_id);
    if let Some((index, pair)) = sorted
        .windows(2)
        .enumerate()
        .find(|(_, p)| p[0].wheel_id == p[1].wheel_id)
    {
        return Err(ControlError::RegistryNotSorted {
            index: index + 1,
            id: pair[1].wheel_id,
        });
    }
    Ok(sorted
        .iter()
        .filter(|w| {
            w.valid & WheelStatus::VALID_MOMENTUM != 0
                && w.momentum_nms.is_finite()
                && finite(&w.axis_b)
        })
        .fold(Vector3::zeros(), |acc, w| {
            acc + vec3(&w.axis_b) * w.momentum_nms
        }))
}

/// Orbit rate `|r × v|/r²` \[rad/s\] and inclination `acos(ĥ·ẑ)` \[rad\] of a GCI state.
fn orbit_rate_and_inclination(r_m: &Vector3<f64>, v_m_s: &Vector3<f64>) -> (f64, f64) {
    let h = r_m.cross(v_m_s);
    let hn = h.norm();
    let r2 = r_m.norm_squared();
    if hn == 0.0 || r2 == 0.0 {
        return (0.0, 0.0);
    }
    (hn / r2, (h.z / hn).clamp(-1.0, 1.0).acos())
}

#[cfg(test)]
mod tests;
