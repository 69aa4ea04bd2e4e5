//! The reaction-wheel node: the local ACS of one wheel (thesis chapter 9, fig. 45).
//!
//! # What is computed
//! Each step, from the attitude bus alone (eq. 132, 146–154, 178–179):
//! 1. gains `K_p = 2 J ω_n²`, `K_d = 2 J ζ ω_n` from the bus' inertia estimate, `ω_n` and `ζ`
//!    ([`PdGains::from_response`], eq. 153/154);
//! 2. the error quaternion `δq̄ = q̂ ⊗ q̄_desired⁻¹` ([`attitude_error`], eq. 145);
//! 3. `ω_local = ω̂ − ω_ref,b`. **Assumption**, consistent with the [`AttitudeBus`] field doc
//!    "reference rate in body axes": `omega_ref_b_rad_s` is the rate of the desired frame with
//!    respect to GCI already expressed in *estimated*-body axes, `A(δq̄) ω_ref,d` (the
//!    [`crate::AdsNode`] publishes exactly [`adcs_control::target::TargetAttitude::reference_rate_b`]).
//!    So the wheel subtracts it as it is and the result equals
//!    [`adcs_control::pd::pd_control`] evaluated by the ADS;
//! 4. `L = K_p sign(δq̄₄) δq̄₁:₃ + K_d (1 + δq̄₁:₃ᵀδq̄₁:₃) ω_local` ([`pd_torque`], eq. 146): the
//!    motor-on-wheel torque vector, no minus sign (docs/design-notes.md §2);
//! 5. the own share with the configured [`DistributionLaw`]:
//!    - `dot`: `u = w · L` (eq. 132, the thesis);
//!    - `pseudo_inverse`: the own row of the central pseudo-inverse `Dᵀ(DDᵀ)⁻¹` (eq. 101–102) of
//!      the assembly the allocator was *designed* for ([`WheelConfig::design_assembly`], fixed at
//!      configuration: what a central allocator knows; it does not follow membership changes);
//!    - `registry`: the own row `((DDᵀ)⁺ w) · L` of the minimum-norm pseudo-inverse of the wheels
//!      *present*, when the engine passes the registry (sorted `(id, axis)` list built from the
//!      previous step's [`WheelStatus`] messages: bus data, not another wheel's state);
//!    - `blind`: the own adaptive row of [`BlindAllocator`], started at `w` and adapted from the
//!      body response (the bus' estimated rate and inertia), frozen while this wheel saturated
//!      and while the body turns faster than [`WheelConfig::blind_max_rate_rad_s`] or the
//!      estimator is not converged (ε above [`BLIND_MAX_EPSILON`]);
//! 6. plus the blind momentum management `k [sign(H) H_des − H]` (eq. 179) from the own
//!    telemetry, when enabled;
//! 7. limits: the sum is clamped to `±max_torque_nm`; when the measured rotor momentum is at or
//!    beyond `±max_momentum_nms` a torque that would increase `|H|` further is replaced by zero
//!    (a torque back towards zero passes). The check uses this step's telemetry, so the rotor can
//!    overshoot the limit by at most one step of `max_torque_nm · dt`.
//!
//! # Holding
//! When regulation is off (`FLAG_REGULATION_ON` clear, or a valid [`ModeState`] without
//! [`adcs_messages::mode_flags::FLAG_REGULATION`]), or an input needed by the law is absent or invalid, the
//! node commands **0 N m with `VALID_TORQUE` set**: the motor stays powered and holds the rotor
//! speed (the driver fights friction), so the wheel does not coast down between manoeuvres. A
//! cleared `VALID_TORQUE` would mean "unpowered" and is never sent by a healthy node. When the
//! telemetry reports [`WheelHealth::Stuck`] or [`WheelHealth::Unpowered`] the node also commands
//! zero (torque on a stuck or unpowered rotor does nothing) and reports the health in
//! [`WheelReport`].
//!
//! # Assumptions and limitations
//! - The node knows only its own configuration and what the bus carries (thesis §9); nothing in
//!   its type holds another wheel's data except the registry of axes, which is bus data.
//! - No feed-forward, no integral action (as the thesis).
//! - Telemetry of another wheel id is ignored (treated as absent, reported).

use adcs_attitude::from_thesis;
use adcs_control::ControlError;
use adcs_control::assembly::WheelId;
use adcs_control::distribution::{
    BlindAllocator, BlindConfig, RegistryAllocator, achieved_torque_from_rates, dot_share,
};
use adcs_control::momentum::{MANAGEMENT_DESIRED_NMS, MANAGEMENT_GAIN_PER_S, MomentumManagement};
use adcs_control::pd::{PdGains, pd_torque};
use adcs_control::target::attitude_error;
use adcs_messages::{
    AnnounceAction, AttitudeBus, ModeState, WheelAnnounce, WheelCommand, WheelHealth, WheelStatus,
    WheelTelemetry, encode_name,
};
use nalgebra::{Unit, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{FswError, check_non_negative, check_positive};
use crate::{arr3, finite, inertia_from_bus, unit_axis, vec3};

/// How the wheel turns the control torque into its own share.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DistributionLaw {
    /// Eq. 132, `u = w · L`: needs nothing but the own axis (the thesis' law).
    #[default]
    Dot,
    /// Own row of the central pseudo-inverse of eq. 101–102 for the assembly listed in
    /// [`WheelConfig::design_assembly`] (computed once; the comparison case of fig. 62).
    PseudoInverse,
    /// Own row of the minimum-norm pseudo-inverse from the registry of present axes
    /// ([`RegistryAllocator`]); falls back to [`DistributionLaw::Dot`] while no usable registry
    /// is passed.
    Registry,
    /// The blind adaptive row of [`BlindAllocator`]: knows only its own axis and the body
    /// response.
    Blind,
}

/// Blind momentum management of eq. 179.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MomentumManagementConfig {
    /// Add the management torque to the control share.
    #[serde(default)]
    pub enabled: bool,
    /// `k_management` \[N m/(N m s) = 1/s\] (thesis: 1e-6).
    #[serde(default = "default_management_gain")]
    pub gain_per_s: f64,
    /// `H_desired` \[N m s\] (thesis: 0.01).
    #[serde(default = "default_management_desired")]
    pub desired_nms: f64,
}

fn default_management_gain() -> f64 {
    MANAGEMENT_GAIN_PER_S
}

fn default_management_desired() -> f64 {
    MANAGEMENT_DESIRED_NMS
}

impl Default for MomentumManagementConfig {
    /// Off, with the thesis' gain and desired momentum.
    fn default() -> Self {
        Self {
            enabled: false,
            gain_per_s: MANAGEMENT_GAIN_PER_S,
            desired_nms: MANAGEMENT_DESIRED_NMS,
        }
    }
}

/// Configuration of one wheel node: what the wheel's own computer knows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelConfig {
    /// Wheel identifier (unique on the bus).
    pub id: u32,
    /// Device name, at most 24 printable ASCII bytes.
    pub name: String,
    /// Spin axis in body axes (normalised on use).
    pub axis_b: [f64; 3],
    /// Rotor spin inertia \[kg m²\] (announced; thesis table 7: 8.6137e-5).
    pub spin_inertia_kg_m2: f64,
    /// Motor torque limit \[N m\] (thesis table 7: 7.59e-3).
    pub max_torque_nm: f64,
    /// Momentum capacity \[N m s\] (thesis table 7: 83.9e-3 at 9000 rpm).
    pub max_momentum_nms: f64,
    /// Distribution law.
    #[serde(default)]
    pub distribution: DistributionLaw,
    /// The assembly a central allocator was designed for, sorted by id, this wheel included
    /// (used by [`DistributionLaw::PseudoInverse`] only; empty otherwise).
    #[serde(default)]
    pub design_assembly: Vec<RegistryEntry>,
    /// Blind momentum management.
    #[serde(default)]
    pub momentum_management: MomentumManagementConfig,
    /// [`DistributionLaw::Blind`] adapts only while the estimated body rate is below this
    /// \[rad/s\]: its torque estimate leaves out the gyroscopic torque `ω × H_w` of the wheel
    /// momentum it cannot know, which reaches 40 % of the command in a fast slew (0.03 rad/s ×
    /// 0.145 N m s). Default [`BLIND_MAX_RATE_RAD_S`].
    #[serde(default = "default_blind_max_rate")]
    pub blind_max_rate_rad_s: f64,
}

/// Default rate gate of the blind law \[rad/s\]: at 2e-3 rad/s the neglected `ω × H_w` is at
/// most 2e-3 × 0.17 N m s ≈ 3e-4 N m for a full four-wheel pyramid, a few per cent of a command
/// that passes the 1e-4 N m dead zone by a factor 10 or more.
pub const BLIND_MAX_RATE_RAD_S: f64 = 2e-3;

/// The blind law adapts only while the estimator's `ε = 1000·trace(P)` is at or below this: a
/// filter still converging (ε ≈ 0.1 on the sun sensor and magnetometers, 3e-5 once the star
/// tracker is in, measured on fig62_pyramid4_blind.toml) corrects its rate estimate in jumps
/// that the torque estimate `J Δω̂/Δt` would take for wheel torque.
pub const BLIND_MAX_EPSILON: f64 = 1e-3;

/// Dead zone of the blind law in the node \[N m\]: the MEKF rate estimate on the STIM210 has
/// ~4e-5 rad/s of noise per 1 s sample, so `J Δω̂/Δt` carries ~3e-4 N m of noise on Infante;
/// adapting only on commands ≥ 1e-3 N m keeps that below a third of the signal (the library's
/// default 1e-4 N m assumes a clean rate).
pub const BLIND_MIN_COMMAND_NM: f64 = 1e-3;

fn default_blind_max_rate() -> f64 {
    BLIND_MAX_RATE_RAD_S
}

/// One registry entry: a present wheel's id and spin axis in body axes.
pub type RegistryEntry = (u32, [f64; 3]);

/// The inputs of one step.
#[derive(Debug, Clone, Copy, Default)]
pub struct WheelInputs<'a> {
    /// The attitude bus of this step.
    pub attitude: Option<&'a AttitudeBus>,
    /// This wheel's rotor telemetry of this step.
    pub telemetry: Option<&'a WheelTelemetry>,
    /// The mode manager's state, if a mode manager runs.
    pub modes: Option<&'a ModeState>,
    /// The registry of present wheels sorted by id (only used by [`DistributionLaw::Registry`]).
    pub registry: Option<&'a [RegistryEntry]>,
}

/// Why the node is not regulating.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HoldReason {
    /// No attitude bus this step.
    NoAttitude,
    /// The bus lacks `VALID_ESTIMATE`, `VALID_REFERENCE` or `VALID_GAINS`.
    AttitudeInvalid,
    /// `FLAG_REGULATION_ON` is clear.
    RegulationOff,
    /// A valid [`ModeState`] does not request regulation.
    ModeNotRegulating,
    /// The bus data are flagged valid but unusable (non-finite, zero quaternion, inertia not
    /// positive definite, non-positive `ω_n` or `ζ`).
    BadAttitudeData,
    /// The rotor is stuck.
    WheelStuck,
    /// The motor is unpowered.
    WheelUnpowered,
}

/// What the node did this step (diagnostics for the recorder and the tests).
#[derive(Debug, Clone, PartialEq)]
pub struct WheelReport {
    /// `None` while regulating, else why it holds.
    pub hold: Option<HoldReason>,
    /// Rotor health from the telemetry (`None` without telemetry or for an unknown value).
    pub health: Option<WheelHealth>,
    /// An unknown `status` value received in the telemetry.
    pub unknown_health_value: Option<u32>,
    /// Telemetry of another wheel id was received and ignored.
    pub foreign_telemetry_id: Option<u32>,
    /// The control torque `L` of eq. 146 \[N m\] (zero while holding).
    pub control_torque_nm: Vector3<f64>,
    /// The own share of `L` before management and limits \[N m\].
    pub share_nm: f64,
    /// The management torque of eq. 179 added \[N m\].
    pub management_nm: f64,
    /// The law actually used for the share.
    pub distribution_used: DistributionLaw,
    /// Why the registry could not be used (then the dot law was).
    pub registry_error: Option<ControlError>,
    /// The command was clamped to `±max_torque_nm`.
    pub torque_saturated: bool,
    /// The command was zeroed by the momentum limit.
    pub momentum_limited: bool,
}

/// What the node publishes for one step.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelOutputs {
    /// Motor torque command (wheel → plant).
    pub command: WheelCommand,
    /// Momentum report (wheel → mtq, recorder).
    pub status: WheelStatus,
    /// Diagnostics.
    pub report: WheelReport,
}

/// The local ACS of one reaction wheel.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelNode {
    id: u32,
    name: [u8; adcs_messages::NAME_LEN],
    axis_b: Unit<Vector3<f64>>,
    spin_inertia_kg_m2: f64,
    max_torque_nm: f64,
    max_momentum_nms: f64,
    distribution: DistributionLaw,
    management: Option<MomentumManagement>,
    /// The registry row, cached; rebuilt only when the registry changes.
    registry: Option<RegistryAllocator>,
    /// The central pseudo-inverse row of the design assembly.
    design: Option<RegistryAllocator>,
    /// The blind adaptive row.
    blind: Option<BlindAllocator>,
    /// What the blind law needs from the previous step: the estimated rate, the command `L`
    /// then held and whether this wheel was limited (no adaptation across a limited step).
    blind_last: Option<BlindMemory>,
    blind_max_rate_rad_s: f64,
    /// The PD gains of the last bus inertia estimate, `ω_n` and `ζ` (they change only with the
    /// estimate or the gain set; eq. 153/154 and the inertia check run only then).
    gains: Option<GainsMemory>,
}

/// [`PdGains`] and the bus fields they were computed from (bit patterns).
#[derive(Debug, Clone, Copy, PartialEq)]
struct GainsMemory {
    inertia_bits: [u64; 9],
    omega_n_bits: u64,
    zeta_bits: u64,
    gains: PdGains,
}

/// The previous step as the blind law remembers it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct BlindMemory {
    step: u64,
    t_ns: i64,
    omega_b_rad_s: Vector3<f64>,
    l_nm: Vector3<f64>,
    limited: bool,
}

impl WheelNode {
    /// Builds the node.
    ///
    /// # Errors
    /// A name that is not 1–24 printable ASCII bytes, a zero or non-finite axis, a non-positive
    /// inertia, torque or momentum limit, or a negative or non-finite management gain or
    /// desired momentum.
    pub fn new(config: &WheelConfig) -> Result<Self, FswError> {
        let name = encode_name(&config.name).map_err(|source| FswError::Name {
            field: "wheel.name",
            source,
        })?;
        if config.name.is_empty() {
            return Err(FswError::InvalidVector {
                field: "wheel.name",
                expected: "a non-empty name",
            });
        }
        let axis_b = unit_axis("wheel.axis_b", &config.axis_b)?;
        check_positive("wheel.spin_inertia_kg_m2", config.spin_inertia_kg_m2)?;
        check_positive("wheel.max_torque_nm", config.max_torque_nm)?;
        check_positive("wheel.max_momentum_nms", config.max_momentum_nms)?;
        let mm = &config.momentum_management;
        check_non_negative("wheel.momentum_management.gain_per_s", mm.gain_per_s)?;
        check_non_negative("wheel.momentum_management.desired_nms", mm.desired_nms)?;
        let design = if config.distribution == DistributionLaw::PseudoInverse {
            let mut list = Vec::with_capacity(config.design_assembly.len());
            for (id, axis) in &config.design_assembly {
                list.push((WheelId(*id), unit_axis("wheel.design_assembly axis", axis)?));
            }
            Some(
                RegistryAllocator::new(WheelId(config.id), &list).map_err(|source| {
                    FswError::Control {
                        field: "wheel.design_assembly",
                        source,
                    }
                })?,
            )
        } else {
            None
        };
        let blind = if config.distribution == DistributionLaw::Blind {
            Some(
                BlindAllocator::new(
                    axis_b,
                    BlindConfig {
                        min_command_nm: BLIND_MIN_COMMAND_NM,
                        ..BlindConfig::default()
                    },
                )
                .map_err(|source| FswError::Control {
                    field: "wheel.blind",
                    source,
                })?,
            )
        } else {
            None
        };
        Ok(Self {
            id: config.id,
            name,
            axis_b,
            spin_inertia_kg_m2: config.spin_inertia_kg_m2,
            max_torque_nm: config.max_torque_nm,
            max_momentum_nms: config.max_momentum_nms,
            distribution: config.distribution,
            management: mm.enabled.then_some(MomentumManagement {
                gain_per_s: mm.gain_per_s,
                desired_nms: mm.desired_nms,
            }),
            registry: None,
            design,
            blind,
            blind_last: None,
            blind_max_rate_rad_s: check_positive(
                "wheel.blind_max_rate_rad_s",
                config.blind_max_rate_rad_s,
            )?,
            gains: None,
        })
    }

    /// The blind law's current row (`None` for the other laws).
    pub fn blind_row(&self) -> Option<&Vector3<f64>> {
        self.blind.as_ref().map(BlindAllocator::row)
    }

    /// The wheel id.
    pub fn id(&self) -> u32 {
        self.id
    }

    /// The unit spin axis in body axes.
    pub fn axis_b(&self) -> &Unit<Vector3<f64>> {
        &self.axis_b
    }

    /// The announcement that asks the plant to add (or remove) this wheel at `requested_step`.
    pub fn announce(
        &self,
        step: u64,
        requested_step: u64,
        action: AnnounceAction,
    ) -> WheelAnnounce {
        WheelAnnounce {
            step,
            requested_step,
            wheel_id: self.id,
            action: u32::from(action),
            name: self.name,
            axis_b: arr3(&self.axis_b),
            spin_inertia_kg_m2: self.spin_inertia_kg_m2,
            max_torque_nm: self.max_torque_nm,
            max_momentum_nms: self.max_momentum_nms,
            valid: WheelAnnounce::VALID_ANNOUNCE,
            _pad: 0,
        }
    }

    /// One step: the command and status of step `step` from this step's inputs.
    pub fn step(&mut self, step: u64, inputs: &WheelInputs<'_>) -> WheelOutputs {
        let mut report = WheelReport {
            hold: None,
            health: None,
            unknown_health_value: None,
            foreign_telemetry_id: None,
            control_torque_nm: Vector3::zeros(),
            share_nm: 0.0,
            management_nm: 0.0,
            distribution_used: DistributionLaw::Dot,
            registry_error: None,
            torque_saturated: false,
            momentum_limited: false,
        };

        // Own telemetry only.
        let telemetry = match inputs.telemetry {
            Some(t) if t.wheel_id == self.id => Some(t),
            Some(t) => {
                report.foreign_telemetry_id = Some(t.wheel_id);
                None
            }
            None => None,
        };
        if let Some(t) = telemetry {
            match WheelHealth::try_from(t.status) {
                Ok(h) => report.health = Some(h),
                Err(e) => report.unknown_health_value = Some(e.value),
            }
        }
        let momentum_nms = telemetry
            .filter(|t| t.valid & WheelTelemetry::VALID_SPEED != 0 && t.momentum_nms.is_finite())
            .map(|t| t.momentum_nms);

        let status = WheelStatus {
            step,
            wheel_id: self.id,
            valid: if momentum_nms.is_some() {
                WheelStatus::VALID_MOMENTUM
            } else {
                0
            },
            momentum_nms: momentum_nms.unwrap_or(0.0),
            axis_b: arr3(&self.axis_b),
        };

        let torque_nm = match self.regulate(inputs, momentum_nms, &mut report) {
            Ok(u) => u,
            Err(reason) => {
                report.hold = Some(reason);
                0.0
            }
        };
        WheelOutputs {
            command: WheelCommand {
                step,
                wheel_id: self.id,
                valid: WheelCommand::VALID_TORQUE,
                torque_cmd_nm: torque_nm,
            },
            status,
            report,
        }
    }

    /// The limited torque command, or why the node holds.
    fn regulate(
        &mut self,
        inputs: &WheelInputs<'_>,
        momentum_nms: Option<f64>,
        report: &mut WheelReport,
    ) -> Result<f64, HoldReason> {
        match report.health {
            Some(WheelHealth::Stuck) => return Err(HoldReason::WheelStuck),
            Some(WheelHealth::Unpowered) => return Err(HoldReason::WheelUnpowered),
            _ => {}
        }
        let bus = inputs.attitude.ok_or(HoldReason::NoAttitude)?;
        let needed =
            AttitudeBus::VALID_ESTIMATE | AttitudeBus::VALID_REFERENCE | AttitudeBus::VALID_GAINS;
        if bus.valid & needed != needed {
            return Err(HoldReason::AttitudeInvalid);
        }
        if bus.valid & AttitudeBus::FLAG_REGULATION_ON == 0 {
            return Err(HoldReason::RegulationOff);
        }
        if let Some(m) = inputs.modes
            && m.valid & ModeState::VALID_MODES != 0
            && m.flags & adcs_messages::mode_flags::FLAG_REGULATION == 0
        {
            return Err(HoldReason::ModeNotRegulating);
        }

        let l_nm = self
            .control_torque(bus)
            .ok_or(HoldReason::BadAttitudeData)?;
        report.control_torque_nm = l_nm;
        self.adapt_blind(bus);
        let share = self.share(&l_nm, inputs.registry, report);
        report.share_nm = share;
        let management = match (self.management, momentum_nms) {
            (Some(mm), Some(h)) => mm.torque_nm(h),
            _ => 0.0,
        };
        report.management_nm = management;

        let raw = share + management;
        let mut u = raw.clamp(-self.max_torque_nm, self.max_torque_nm);
        report.torque_saturated = u != raw;
        if let Some(h) = momentum_nms
            && h.abs() >= self.max_momentum_nms
            && u * h > 0.0
        {
            u = 0.0;
            report.momentum_limited = true;
        }
        if self.blind.is_some() {
            self.blind_last = Some(BlindMemory {
                step: bus.step,
                t_ns: bus.t_ns,
                omega_b_rad_s: vec3(&bus.omega_est_b_rad_s),
                l_nm,
                limited: report.torque_saturated || report.momentum_limited,
            });
        }
        Ok(u)
    }

    /// The blind law's update from the body response between the previous regulated step and
    /// this one (only across exactly one bus step, and not when this wheel was limited then:
    /// its own share was not what the row asked for).
    fn adapt_blind(&mut self, bus: &AttitudeBus) {
        let (Some(blind), Some(last)) = (self.blind.as_mut(), self.blind_last.take()) else {
            return;
        };
        if last.limited || bus.step != last.step + 1 || bus.t_ns <= last.t_ns {
            return;
        }
        let omega_now = vec3(&bus.omega_est_b_rad_s);
        // A NaN ε (no covariance) counts as not converged.
        let converged = bus.epsilon.is_finite() && bus.epsilon <= BLIND_MAX_EPSILON;
        if !converged
            || omega_now.norm() > self.blind_max_rate_rad_s
            || last.omega_b_rad_s.norm() > self.blind_max_rate_rad_s
        {
            return;
        }
        let dt_s = (bus.t_ns - last.t_ns) as f64 * 1e-9;
        let j = inertia_from_bus(&bus.inertia_est_kg_m2);
        if let Ok(tau) = achieved_torque_from_rates(&j, &last.omega_b_rad_s, &omega_now, dt_s) {
            blind.adapt(&last.l_nm, &tau);
        }
    }

    /// The own share of `L` with the configured law (dot fallback when the registry is unusable).
    fn share(
        &mut self,
        l_nm: &Vector3<f64>,
        registry: Option<&[RegistryEntry]>,
        report: &mut WheelReport,
    ) -> f64 {
        match self.distribution {
            DistributionLaw::PseudoInverse => {
                if let Some(design) = &self.design {
                    report.distribution_used = DistributionLaw::PseudoInverse;
                    return design.share(l_nm);
                }
            }
            DistributionLaw::Blind => {
                if let Some(blind) = &self.blind {
                    report.distribution_used = DistributionLaw::Blind;
                    return blind.share(l_nm);
                }
            }
            DistributionLaw::Dot | DistributionLaw::Registry => {}
        }
        if self.distribution == DistributionLaw::Registry
            && let Some(entries) = registry
        {
            match self.update_registry(entries) {
                Ok(alloc) => {
                    report.distribution_used = DistributionLaw::Registry;
                    return alloc.share(l_nm);
                }
                Err(e) => report.registry_error = Some(e),
            }
        }
        report.distribution_used = DistributionLaw::Dot;
        dot_share(&self.axis_b, l_nm)
    }

    fn update_registry(
        &mut self,
        entries: &[RegistryEntry],
    ) -> Result<&RegistryAllocator, ControlError> {
        let mut list = Vec::with_capacity(entries.len());
        for (index, (id, axis)) in entries.iter().enumerate() {
            let v = vec3(axis);
            let n = v.norm();
            if !finite(axis) || n < crate::MIN_AXIS_NORM {
                return Err(ControlError::ZeroAxis { index, norm: n });
            }
            list.push((WheelId(*id), Unit::new_normalize(v)));
        }
        match &mut self.registry {
            Some(alloc) => {
                alloc.update(&list)?;
            }
            None => self.registry = Some(RegistryAllocator::new(WheelId(self.id), &list)?),
        }
        // Present in both arms above.
        self.registry.as_ref().ok_or(ControlError::EmptyAssembly)
    }

    /// Eq. 146 from the bus: `None` when the flagged-valid data are not usable.
    fn control_torque(&mut self, bus: &AttitudeBus) -> Option<Vector3<f64>> {
        let (q_est, q_des) = usable_attitude(bus)?;
        let gains = self.gains_for(bus)?;
        Some(pd_torque_of_bus(bus, &q_est, &q_des, &gains))
    }

    /// [`PdGains::from_response`] of the bus fields, recomputed only when they change; `None`
    /// when they are refused (then nothing is remembered: the next step tries again).
    fn gains_for(&mut self, bus: &AttitudeBus) -> Option<PdGains> {
        let inertia_bits = bus.inertia_est_kg_m2.map(f64::to_bits);
        let (omega_n_bits, zeta_bits) = (bus.omega_n_rad_s.to_bits(), bus.zeta.to_bits());
        if let Some(m) = &self.gains
            && m.inertia_bits == inertia_bits
            && m.omega_n_bits == omega_n_bits
            && m.zeta_bits == zeta_bits
        {
            return Some(m.gains);
        }
        let gains = PdGains::from_response(
            &inertia_from_bus(&bus.inertia_est_kg_m2),
            bus.omega_n_rad_s,
            bus.zeta,
        )
        .ok();
        self.gains = gains.map(|gains| GainsMemory {
            inertia_bits,
            omega_n_bits,
            zeta_bits,
            gains,
        });
        gains
    }
}

/// The estimated and desired attitudes of `bus`, when they and both rates are usable.
fn usable_attitude(
    bus: &AttitudeBus,
) -> Option<(nalgebra::UnitQuaternion<f64>, nalgebra::UnitQuaternion<f64>)> {
    let q_est = from_thesis(bus.q_est_bi).ok()?;
    let q_des = from_thesis(bus.q_desired_bi).ok()?;
    if !finite(&bus.omega_est_b_rad_s) || !finite(&bus.omega_ref_b_rad_s) {
        return None;
    }
    Some((q_est, q_des))
}

/// Eq. 145–146 with the given gains.
fn pd_torque_of_bus(
    bus: &AttitudeBus,
    q_est: &nalgebra::UnitQuaternion<f64>,
    q_des: &nalgebra::UnitQuaternion<f64>,
    gains: &PdGains,
) -> Vector3<f64> {
    let dq = attitude_error(q_est, q_des);
    let omega_local = vec3(&bus.omega_est_b_rad_s) - vec3(&bus.omega_ref_b_rad_s);
    pd_torque(gains, &dq, &omega_local)
}

/// The control torque `L` of eq. 146 (motor-on-wheel, body axes \[N m\]) from the bus alone,
/// bit for bit what [`WheelNode`] computes on a regulated step (the node caches the gains of
/// eq. 153/154; recomputing them gives the same bits). `None` when the bus data are unusable
/// (the node then holds with [`HoldReason::BadAttitudeData`]). The validity bits are not checked
/// here: that is the caller's hold logic. For wheel nodes written outside Rust (the C ABI of
/// `adcs-wheel-law`).
pub fn bus_control_torque(bus: &AttitudeBus) -> Option<Vector3<f64>> {
    let (q_est, q_des) = usable_attitude(bus)?;
    let gains = PdGains::from_response(
        &inertia_from_bus(&bus.inertia_est_kg_m2),
        bus.omega_n_rad_s,
        bus.zeta,
    )
    .ok()?;
    Some(pd_torque_of_bus(bus, &q_est, &q_des, &gains))
}

#[cfg(test)]
mod tests;

/// What a wheel's node process is given when it starts: its node configuration (what its own
/// computer knows, derived from the scenario by the launcher), when it is on the bus, and what
/// the run deploys (for its start-up barriers). A wheel process reads this, never the scenario,
/// so it links no physics (`cargo tree -p adcs-node-wheel`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelNodeConfig {
    /// The node's configuration.
    pub wheel: WheelConfig,
    /// First step the node computes; `None` for a hot-plugged wheel, which announces itself and
    /// computes from the step the plant takes it on the bus.
    pub start_step: Option<u64>,
    /// First step it no longer computes (its removal, else the run's end).
    pub end_step: u64,
    /// Steps of the run.
    pub run_steps: u64,
    /// What the run puts on the bus at step 0.
    pub deployment: adcs_messages::contract::Deployment,
}

impl WheelNodeConfig {
    /// The configuration from its JSON text (`adcs-wheel --config`).
    ///
    /// # Errors
    /// Not the JSON of a [`WheelNodeConfig`] (the message names the field), or a node
    /// configuration [`WheelNode::new`] refuses.
    pub fn from_json(text: &str) -> Result<Self, String> {
        let c: Self =
            serde_json::from_str(text).map_err(|e| format!("wheel node configuration: {e}"))?;
        WheelNode::new(&c.wheel).map_err(|e| format!("wheel node configuration: {e}"))?;
        if c.start_step.is_some_and(|s| s > c.end_step) || c.end_step > c.run_steps {
            return Err(format!(
                "wheel node configuration: steps {:?}..{} of a {}-step run; expected \
                 start ≤ end ≤ run steps",
                c.start_step, c.end_step, c.run_steps
            ));
        }
        Ok(c)
    }

    /// The JSON text of the configuration (exact: every `f64` parses back to its bits).
    pub fn to_json(&self) -> String {
        // A struct of plain numbers, strings and lists always serialises.
        serde_json::to_string(self).unwrap_or_default()
    }
}

/// The `WheelAnnounce` of a wheel joining (`Join`) or leaving (`Leave`): its hardware as its
/// node's configuration says, the axis as configured (unlike [`WheelNode::announce`], which
/// announces the axis it normalised). `requested_step` 0 means "the next step boundary".
pub fn config_announce(c: &WheelConfig, action: AnnounceAction) -> WheelAnnounce {
    WheelAnnounce {
        step: 0,
        requested_step: 0,
        wheel_id: c.id,
        action: action.into(),
        name: encode_name(&c.name).unwrap_or([0; 24]),
        axis_b: c.axis_b,
        spin_inertia_kg_m2: c.spin_inertia_kg_m2,
        max_torque_nm: c.max_torque_nm,
        max_momentum_nms: c.max_momentum_nms,
        valid: WheelAnnounce::VALID_ANNOUNCE,
        _pad: 0,
    }
}

/// One wheel's node as it runs on the bus, in process or in its own process: the node and the
/// rule of its first step (see [`WheelRole::step_with_registry`]).
pub struct WheelRole {
    id: u32,
    name: String,
    node: WheelNode,
    /// Whether the law is [`DistributionLaw::Registry`].
    uses_registry: bool,
    /// Whether the node has computed a step (a node's first step hears no registry).
    stepped: bool,
}

impl WheelRole {
    /// Builds the node of one wheel.
    ///
    /// # Errors
    /// The node refuses its configuration.
    pub fn new(config: &WheelConfig) -> Result<Self, FswError> {
        Ok(Self {
            id: config.id,
            name: config.name.clone(),
            node: WheelNode::new(config)?,
            uses_registry: config.distribution == DistributionLaw::Registry,
            stepped: false,
        })
    }

    /// Whether this wheel's law reads the registry of present wheels (the others' `WheelStatus`).
    pub fn uses_registry(&self) -> bool {
        self.uses_registry
    }

    /// Wheel id.
    pub fn id(&self) -> u32 {
        self.id
    }

    /// Wheel name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// `WheelCommand(k)` and `WheelStatus(k)` from `AttitudeBus(k)`, this wheel's own
    /// `WheelTelemetry(k)` and `ModeState(k)`.
    pub fn step(
        &mut self,
        k: u64,
        attitude: &AttitudeBus,
        telemetry: Option<&WheelTelemetry>,
        modes: &ModeState,
    ) -> (WheelCommand, WheelStatus) {
        self.step_with_registry(k, attitude, telemetry, modes, None)
    }

    /// [`Self::step`] with the registry of present wheels, `(id, axis)` sorted by id, read from
    /// the previous step's `WheelStatus` messages (used by the `registry` distribution law only).
    ///
    /// A node's first step (step 0, or the step it joins at) ignores `registry`: it has heard
    /// no status yet. In one process the engine could hand it the previous step's list, but a
    /// wheel process started at its join step subscribes after those statuses were sent, so the
    /// rule is what makes both transports compute the same (it falls back to the dot law for
    /// that one step).
    pub fn step_with_registry(
        &mut self,
        k: u64,
        attitude: &AttitudeBus,
        telemetry: Option<&WheelTelemetry>,
        modes: &ModeState,
        registry: Option<&[RegistryEntry]>,
    ) -> (WheelCommand, WheelStatus) {
        let registry = if self.stepped {
            registry
        } else {
            registry.map(|_| &[][..])
        };
        self.stepped = true;
        let out = self.node.step(
            k,
            &WheelInputs {
                attitude: Some(attitude),
                telemetry,
                modes: Some(modes),
                registry,
            },
        );
        (out.command, out.status)
    }
}
