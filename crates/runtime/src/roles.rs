//! The step logic of each unit of the decentralized architecture (thesis ch. 9, fig. 45), shared
//! by the in-process [`Engine`](crate::Engine) and the node processes of `adcs run --transport
//! ipc` (crates `nodes/*`), so both transports run the very same code.
//!
//! Each role wraps one node of `adcs-fsw` (or the plant) together with what the scenario says
//! about it: its configuration (built from the scenario by the functions here, once) and the
//! timeline events that concern it. A role has a `step` that takes the role's inputs of step `k`
//! as plain values and returns its outputs; how the inputs arrive (a direct call, or a shared-memory
//! sample matched by step number) is the transport's business. The causal order of a step is
//! documented in [`crate::engine`].
//!
//! # Timeline ownership
//! The plant role owns the physical and membership events (wheel failures, recoveries,
//! removal and addition of wheel nodes, power, deployment) and reports every membership change as
//! a [`Membership`] record; the ads role applies the flight-software events (new target attitude,
//! inertia estimate after deployment). Both read the same timeline with the same
//! [`Scenario::event_step`], so an event takes effect at the same step boundary in both.
//!
//! # Limitations
//! - A wheel name is added or removed at most once per run ([`wheel_node_span`] uses the first
//!   `add_wheel` and the first `remove_wheel` of a name).

use crate::engine::RunError;
use crate::scenario::{FailureMode, Navigation, Scenario, TimelineEvent, WheelSpec};
use adcs_actuators::wheel::WheelHealth;
use adcs_fsw::ads::{AdsInputs, GainsConfig, Navigation as FswNavigation, TargetConfig};
use adcs_fsw::modes::ModesInputs;
use adcs_fsw::mtq::{DetumbleConfig, MtqInputs};
pub use adcs_fsw::wheel::WheelNodeConfig;
use adcs_fsw::{
    AdsConfig, AdsNode, MainMode, ModesConfig, ModesNode, MtqConfig, MtqNode, WheelConfig,
};
use adcs_messages::{
    AttitudeBus, DipoleCommand, Membership, MembershipChange, ModeState, SensorFrame, Truth,
    WheelCommand, WheelStatus, WheelTelemetry, encode_name,
};
use adcs_plant::Plant;
use nalgebra::{Matrix3, Vector3};

/// The ads configuration of a scenario: start epoch, navigation, estimator, the inertia estimate
/// of the initial (stowed or deployed) configuration, LVLH target and PD gains.
pub fn ads_config(scenario: &Scenario) -> AdsConfig {
    // What the flight software believes ([knowledge]), not the plant's truth.
    let inertia = scenario.believed_inertia_kg_m2(scenario.spacecraft.deployed);
    let [roll, pitch, yaw] = scenario.control.target_euler123_deg.map(f64::to_radians);
    AdsConfig {
        start_epoch_utc: scenario.simulation.start_utc.clone(),
        navigation: match scenario.control.navigation {
            Navigation::Mekf => FswNavigation::Mekf,
            Navigation::Perfect => FswNavigation::Perfect,
        },
        estimator: adcs_fsw::ads::EstimatorConfig {
            magnetic_model: scenario.environment.magnetic_model,
            albedo_reflectance: scenario.environment.albedo_reflectance,
            ..Default::default()
        },
        inertia_estimate_kg_m2: inertia,
        target: match scenario.control.target_q_bi {
            Some(q_bi) => TargetConfig::Inertial { q_bi },
            None => TargetConfig::Lvlh {
                roll_rad: roll,
                pitch_rad: pitch,
                yaw_rad: yaw,
            },
        },
        gains: GainsConfig::Explicit {
            omega_n_rad_s: scenario.control.omega_n_rad_s,
            zeta: scenario.control.zeta,
        },
        regulation_on: true,
        max_epsilon_for_regulation: None,
    }
}

/// The mode manager's configuration: the run starts in pointing mode.
pub fn modes_config() -> ModesConfig {
    ModesConfig {
        initial_mode: MainMode::Pointing,
        ..ModesConfig::default()
    }
}

/// The magnetorquer node's configuration: the detumbling law and gain of `[control.detumble]`
/// and the coil limits of `[devices.magnetorquers]` (defaults: B-dot, k = 8.3765e-3 N m s, the
/// Infante coils 0.52, 0.52, 1.0 A·m²), on the 2 s / 2 s / 1 s duty cycle of thesis §10.3.
pub fn mtq_config(scenario: &Scenario) -> MtqConfig {
    let d = &scenario.control.detumble;
    MtqConfig {
        detumble: DetumbleConfig {
            law: d.law,
            k_nms: d.k_nms,
            rate_factor: d.rate_factor,
            epsilon: d.epsilon,
            omega_max_rad_s: d.omega_max_deg_s.to_radians(),
            rate_input: d.rate_input,
        },
        desaturation: Default::default(),
        max_dipole_am2: scenario.devices.magnetorquers.max_dipole_am2,
        measure_s: 2.0,
        actuate_s: 2.0,
        dither_s: 1.0,
    }
}

/// The wheel node's configuration of one wheel: its own axis and limits only (docs/design-notes.md §4).
pub fn wheel_config(spec: &WheelSpec, scenario: &Scenario) -> WheelConfig {
    let hw = Scenario::wheel_hardware(spec);
    WheelConfig {
        id: spec.id,
        name: spec.name.clone(),
        axis_b: scenario.believed_wheel_axis(spec).into_inner().into(),
        spin_inertia_kg_m2: hw.params.rotor_inertia_kg_m2,
        max_torque_nm: hw.params.current_limit_a * hw.params.torque_constant_nm_per_a,
        max_momentum_nms: hw.params.max_momentum_nms(),
        distribution: spec.distribution,
        // What a central allocator designed for the scenario's initial wheels would know (used
        // by the `pseudo_inverse` law only).
        design_assembly: {
            let mut list: Vec<(u32, [f64; 3])> = scenario
                .devices
                .wheels
                .iter()
                .map(|w| (w.id, scenario.believed_wheel_axis(w).into_inner().into()))
                .collect();
            list.sort_by_key(|(id, _)| *id);
            list
        },
        momentum_management: adcs_fsw::wheel::MomentumManagementConfig {
            enabled: scenario.control.momentum_management,
            ..Default::default()
        },
        blind_max_rate_rad_s: adcs_fsw::wheel::BLIND_MAX_RATE_RAD_S,
    }
}

/// Every wheel the scenario mentions (initial ones, then added ones in timeline order).
fn all_wheel_specs(scenario: &Scenario) -> impl Iterator<Item = &WheelSpec> {
    scenario
        .devices
        .wheels
        .iter()
        .chain(scenario.timeline.iter().filter_map(|e| match e {
            TimelineEvent::AddWheel { wheel, .. } => Some(wheel),
            _ => None,
        }))
}

/// The spec of the wheel named `name` (initial or added by the timeline).
pub fn wheel_spec<'a>(scenario: &'a Scenario, name: &str) -> Option<&'a WheelSpec> {
    all_wheel_specs(scenario).find(|w| w.name == name)
}

/// The spec of the wheel with id `id` (initial or added by the timeline).
pub fn wheel_spec_by_id(scenario: &Scenario, id: u32) -> Option<&WheelSpec> {
    all_wheel_specs(scenario).find(|w| w.id == id)
}

/// Relative tolerance of the announced hardware against the table 7 wheel: the figures are the
/// same `f64` computations on both sides, so only a different wheel fails it.
const ANNOUNCE_REL_TOL: f64 = 1e-9;

/// The spec of a wheel added live (`adcs wheel add`): the table 7 wheel (default parameters), at
/// rest, on `axis` (normalised).
///
/// # Errors
/// A name that does not fit the bus encoding, or an axis that is not finite and non-zero.
pub fn live_wheel_spec(name: &str, id: u32, axis: [f64; 3]) -> Result<WheelSpec, String> {
    // It names the wheel's node process and its log lines: printable, not blank.
    if name.trim().is_empty() || name.chars().any(char::is_control) {
        return Err(format!(
            "wheel name {name:?}: expected a non-blank name without control characters"
        ));
    }
    encode_name(name).map_err(|e| format!("wheel name {name:?}: {e}"))?;
    let v = Vector3::from(axis);
    // The norm must be finite too: 1e308 components overflow it and normalise to a zero axis.
    if !(v.iter().all(|c| c.is_finite()) && v.norm().is_finite() && v.norm() > 0.0) {
        return Err(format!(
            "wheel axis {axis:?}: expected a finite, non-zero vector"
        ));
    }
    let u = v.normalize();
    Ok(WheelSpec {
        name: name.to_string(),
        id,
        axis: [u.x, u.y, u.z],
        initial_speed_rpm: 0.0,
        params: None,
        distribution: Default::default(),
    })
}

/// The `WheelAnnounce` of a joining (`Join`) or leaving (`Leave`) wheel: its hardware as its node
/// knows it ([`wheel_config`]). `requested_step` 0 means "the next step boundary".
pub fn wheel_announce(
    spec: &WheelSpec,
    scenario: &Scenario,
    action: adcs_messages::AnnounceAction,
) -> adcs_messages::WheelAnnounce {
    adcs_fsw::wheel::config_announce(&wheel_config(spec, scenario), action)
}

/// The spec of a wheel from its `Join` announcement (the inverse of [`wheel_announce`] for a
/// [`live_wheel_spec`]).
///
/// # Errors
/// An invalid announcement or name, or hardware other than the table 7 wheel (the announcement
/// does not carry a full motor model: only the table 7 wheel can be hot-plugged).
pub fn spec_from_announce(
    a: &adcs_messages::WheelAnnounce,
    scenario: &Scenario,
) -> Result<WheelSpec, String> {
    if a.valid & adcs_messages::WheelAnnounce::VALID_ANNOUNCE == 0 {
        return Err("announcement without VALID_ANNOUNCE".into());
    }
    let name = a.name_str().map_err(|e| format!("announced name: {e}"))?;
    let spec = live_wheel_spec(name, a.wheel_id, a.axis_b)?;
    let expected = wheel_config(&spec, scenario);
    let close = |x: f64, y: f64| (x - y).abs() <= ANNOUNCE_REL_TOL * y.abs().max(f64::MIN_POSITIVE);
    if !(close(a.spin_inertia_kg_m2, expected.spin_inertia_kg_m2)
        && close(a.max_torque_nm, expected.max_torque_nm)
        && close(a.max_momentum_nms, expected.max_momentum_nms))
    {
        return Err(format!(
            "wheel {name:?}: announced J = {} kg·m², τmax = {} N·m, hmax = {} N·m·s; only the \
             table 7 wheel (J = {} kg·m², τmax = {} N·m, hmax = {} N·m·s) can be hot-plugged",
            a.spin_inertia_kg_m2,
            a.max_torque_nm,
            a.max_momentum_nms,
            expected.spin_inertia_kg_m2,
            expected.max_torque_nm,
            expected.max_momentum_nms
        ));
    }
    Ok(spec)
}

/// The steps during which a wheel's node is on the bus: `start_step..end_step`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WheelSpan {
    /// First step the node computes (0, or the step of its `add_wheel`).
    pub start_step: u64,
    /// First step it no longer computes (its `remove_wheel`, else the scenario's step count).
    pub end_step: u64,
}

/// When the node of wheel `name` is on the bus (`None`: the scenario has no such wheel).
pub fn wheel_node_span(scenario: &Scenario, name: &str) -> Option<WheelSpan> {
    let initial = scenario.devices.wheels.iter().any(|w| w.name == name);
    let added = scenario.timeline.iter().find_map(|e| match e {
        TimelineEvent::AddWheel { t_s, wheel } if wheel.name == name => Some(*t_s),
        _ => None,
    });
    let start_step = if initial {
        0
    } else {
        scenario.event_step(added?)
    };
    let end_step = scenario
        .timeline
        .iter()
        .find_map(|e| match e {
            TimelineEvent::RemoveWheel { t_s, wheel } if wheel == name => {
                Some(scenario.event_step(*t_s))
            }
            _ => None,
        })
        .unwrap_or(scenario.steps())
        .min(scenario.steps());
    Some(WheelSpan {
        start_step,
        end_step: end_step.max(start_step),
    })
}

/// Walks the timeline: the events due at a step, each exactly once.
#[derive(Debug, Clone, Default)]
struct TimelineCursor {
    next: usize,
}

impl TimelineCursor {
    fn due(&mut self, scenario: &Scenario, k: u64) -> Vec<TimelineEvent> {
        let mut out = Vec::new();
        while let Some(event) = scenario.timeline.get(self.next) {
            if scenario.event_step(event.t_s()) > k {
                break;
            }
            self.next += 1;
            out.push(event.clone());
        }
        out
    }
}

fn step_err(k: u64, e: &dyn std::fmt::Display) -> RunError {
    RunError::Step(format!("step {k}: {e}"))
}

/// What the timeline changed at the start of a step (plant side).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlantEvents {
    /// Membership changes that took effect, in timeline order (plant → recorder).
    pub membership: Vec<Membership>,
    /// Wheels whose node joins the bus at this step (rotor already mounted).
    pub joined: Vec<WheelSpec>,
    /// Ids of wheels whose node left the bus at this step (rotor stays mounted).
    pub left: Vec<u32>,
}

/// The plant and the timeline: owns all physics and the wheel set.
pub struct PlantRole {
    scenario: Scenario,
    plant: Plant,
    /// Wheel nodes on the bus, `(id, name)` ascending by id.
    nodes: Vec<(u32, String)>,
    /// Names of the wheels added live ([`Self::apply_live`]), never reused in a run.
    live_names: Vec<String>,
    cursor: TimelineCursor,
}

/// A membership change requested while the run goes (hot-plug), applied by
/// [`PlantRole::apply_live`] at the next step boundary.
#[derive(Debug, Clone, PartialEq)]
pub enum LiveChange {
    /// A new wheel node announced itself: mount its rotor and put its node on the bus.
    Join(WheelSpec),
    /// The node of wheel id leaves gracefully (rotor stays mounted, unpowered).
    Leave(u32),
    /// The node of wheel id died: as `Leave`, recorded as lost.
    Lost(u32),
}

impl PlantRole {
    /// Builds the plant of a scenario (devices listed in `off_at_start` switched off).
    ///
    /// # Errors
    /// A model that refuses its configuration.
    pub fn new(scenario: &Scenario) -> Result<Self, RunError> {
        let setup = scenario.plant_setup().map_err(RunError::Setup)?;
        let mut plant = Plant::new(setup).map_err(|e| RunError::Setup(e.to_string()))?;
        for d in &scenario.devices.off_at_start {
            plant.set_power(*d, false);
        }
        let mut nodes: Vec<(u32, String)> = scenario
            .devices
            .wheels
            .iter()
            .map(|w| (w.id, w.name.clone()))
            .collect();
        nodes.sort();
        Ok(Self {
            scenario: scenario.clone(),
            plant,
            nodes,
            live_names: Vec::new(),
            cursor: TimelineCursor::default(),
        })
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The plant, for interactive commands.
    pub fn plant_mut(&mut self) -> &mut Plant {
        &mut self.plant
    }

    /// The current step `k` (the next one to run).
    pub fn step_number(&self) -> u64 {
        self.plant.step_number()
    }

    /// Ids of the wheel nodes on the bus, ascending.
    pub fn live_wheels(&self) -> Vec<u32> {
        self.nodes.iter().map(|(id, _)| *id).collect()
    }

    fn wheel_id(&self, name: &str) -> Option<u32> {
        wheel_spec(&self.scenario, name).map(|w| w.id)
    }

    /// Step 1 of the causal order: applies the plant-side timeline events due at the current
    /// step and reports what changed.
    ///
    /// # Errors
    /// An event naming an unknown wheel, or a model refusing the change.
    pub fn apply_events(&mut self) -> Result<PlantEvents, RunError> {
        let k = self.plant.step_number();
        let mut out = PlantEvents::default();
        let mut record = |id: u32, name: &str, change: MembershipChange| {
            out.membership.push(Membership {
                step: k,
                wheel_id: id,
                change: change.into(),
                name: encode_name(name).unwrap_or([0; 24]),
                valid: Membership::VALID_MEMBERSHIP,
                _pad: 0,
            });
        };
        let mut joined = Vec::new();
        let mut left = Vec::new();
        for event in self.cursor.due(&self.scenario, k) {
            match &event {
                TimelineEvent::FailWheel { wheel, mode, .. } => {
                    let id = self
                        .wheel_id(wheel)
                        .ok_or_else(|| step_err(k, &format!("no wheel {wheel}")))?;
                    let health = match mode {
                        FailureMode::Unpowered => WheelHealth::Unpowered,
                        FailureMode::Stuck => WheelHealth::Stuck,
                    };
                    self.plant
                        .set_wheel_health(id, health)
                        .map_err(|e| step_err(k, &e))?;
                    record(id, wheel, MembershipChange::Failed);
                }
                TimelineEvent::RecoverWheel { wheel, .. } => {
                    let id = self
                        .wheel_id(wheel)
                        .ok_or_else(|| step_err(k, &format!("no wheel {wheel}")))?;
                    self.plant
                        .set_wheel_health(id, WheelHealth::Nominal)
                        .map_err(|e| step_err(k, &e))?;
                    record(id, wheel, MembershipChange::Joined);
                }
                TimelineEvent::RemoveWheel { wheel, .. } => {
                    // "Remove" takes the wheel's node off the bus; the rotor stays mounted,
                    // unpowered, and spins down by friction with its momentum accounted for.
                    if let Some(i) = self.nodes.iter().position(|(_, n)| n == wheel) {
                        let (id, _) = self.nodes.remove(i);
                        record(id, wheel, MembershipChange::Left);
                        left.push(id);
                    }
                }
                TimelineEvent::AddWheel { wheel, .. } => {
                    self.plant
                        .mount_wheel(Scenario::wheel_hardware(wheel))
                        .map_err(|e| step_err(k, &e))?;
                    let pos = self.nodes.partition_point(|(id, _)| *id < wheel.id);
                    self.nodes.insert(pos, (wheel.id, wheel.name.clone()));
                    record(wheel.id, &wheel.name, MembershipChange::Joined);
                    joined.push(wheel.clone());
                }
                TimelineEvent::Power { device, on, .. } => self.plant.set_power(*device, *on),
                TimelineEvent::Deploy { .. } => {
                    self.plant.deploy().map_err(|e| step_err(k, &e))?;
                }
                TimelineEvent::FailDevice { device, .. } => self.plant.fail_device(*device),
                TimelineEvent::RecoverDevice { device, .. } => self.plant.recover_device(*device),
                TimelineEvent::DeployFault { part, .. } => self.plant.set_deploy_fault(*part),
                TimelineEvent::LowPower { battery_level, .. } => {
                    self.plant.set_battery_level(*battery_level);
                }
                TimelineEvent::Attitude { .. } | TimelineEvent::Gains { .. } => {}
            }
        }
        out.joined = joined;
        out.left = left;
        Ok(out)
    }

    /// Step 1b (hot-plug, `adcs wheel add/remove`, after [`Self::apply_events`]): applies the
    /// live changes received since the last step boundary, in order, and reports them as the
    /// timeline's changes are reported. A join mounts the rotor and puts the node on the bus; a
    /// leave takes the node off the bus with the rotor mounted and unpowered (the meaning of the
    /// timeline's `remove_wheel`); a loss (the node's process died) is a leave recorded as
    /// [`MembershipChange::Lost`]. Returns the changes made and, separately, every refused change
    /// with the reason (duplicate name or id, unknown or already gone wheel, a model refusing the
    /// rotor); a refusal changes nothing.
    ///
    /// Never called without live commands, so runs without them are unchanged.
    pub fn apply_live(&mut self, changes: &[LiveChange]) -> (PlantEvents, Vec<String>) {
        let k = self.plant.step_number();
        let mut out = PlantEvents::default();
        let mut refused = Vec::new();
        let record = |out: &mut PlantEvents, id: u32, name: &str, change: MembershipChange| {
            out.membership.push(Membership {
                step: k,
                wheel_id: id,
                change: change.into(),
                name: encode_name(name).unwrap_or([0; 24]),
                valid: Membership::VALID_MEMBERSHIP,
                _pad: 0,
            });
        };
        for change in changes {
            match change {
                LiveChange::Join(spec) => {
                    let planned = wheel_spec(&self.scenario, &spec.name).map(|w| w.id);
                    let mounted = self.plant.wheel_ids().contains(&spec.id);
                    let named = self.nodes.iter().any(|(_, n)| *n == spec.name)
                        || self.live_names.contains(&spec.name);
                    if mounted
                        || named
                        || planned.is_some()
                        || wheel_spec_by_id(&self.scenario, spec.id).is_some()
                    {
                        refused.push(format!(
                            "step {k}: join of wheel {:?} (id {}) refused: name or id already in use",
                            spec.name, spec.id
                        ));
                        continue;
                    }
                    if let Err(e) = self.plant.mount_wheel(Scenario::wheel_hardware(spec)) {
                        refused.push(format!(
                            "step {k}: join of wheel {:?} refused: {e}",
                            spec.name
                        ));
                        continue;
                    }
                    let pos = self.nodes.partition_point(|(id, _)| *id < spec.id);
                    self.nodes.insert(pos, (spec.id, spec.name.clone()));
                    self.live_names.push(spec.name.clone());
                    record(&mut out, spec.id, &spec.name, MembershipChange::Joined);
                    out.joined.push(spec.clone());
                }
                LiveChange::Leave(id) | LiveChange::Lost(id) => {
                    let Some(i) = self.nodes.iter().position(|(n, _)| n == id) else {
                        refused.push(format!("step {k}: wheel id {id} is not on the bus"));
                        continue;
                    };
                    let (id, name) = self.nodes.remove(i);
                    let what = if matches!(change, LiveChange::Lost(_)) {
                        MembershipChange::Lost
                    } else {
                        MembershipChange::Left
                    };
                    record(&mut out, id, &name, what);
                    out.left.push(id);
                }
            }
        }
        (out, refused)
    }

    /// Step 2: the sensor frame, every rotor's telemetry (ascending id) and the truth of the
    /// current step.
    ///
    /// # Errors
    /// A model that refuses its state.
    pub fn sense(&mut self) -> Result<(SensorFrame, Vec<WheelTelemetry>, Truth), RunError> {
        self.plant
            .sense()
            .map_err(|e| RunError::Step(e.to_string()))
    }

    /// Step 6b: the mode manager's device requests of `ModeState(k)` (sensor and actuator power,
    /// deployment), when it carries them ([`ModeState::VALID_COMMANDS`], the full manager of
    /// thesis ch. 11); the minimal manager's state changes nothing here.
    ///
    /// # Errors
    /// A deployment the plant refuses (invalid deployed inertia or geometry).
    pub fn apply_modes(&mut self, modes: &ModeState) -> Result<(), RunError> {
        use adcs_fsw::modes::{
            FLAG_COARSE_GYRO, FLAG_INNER_MAG, FLAG_MAGNETORQUERS, FLAG_OUTER_MAG,
            FLAG_OUTER_MAG_DEPLOY, FLAG_PRECISE_GYRO, FLAG_SOLAR_PANELS, FLAG_STAR_TRACKER,
            FLAG_SUN_SENSOR, FLAG_SURVIVAL, FLAG_WHEELS,
        };
        let need = ModeState::VALID_MODES | ModeState::VALID_COMMANDS;
        if modes.valid & need != need {
            return Ok(());
        }
        let f = |bit: u32| modes.flags & bit != 0;
        let k = self.plant.step_number();
        self.plant
            .apply_requests(&adcs_plant::DeviceRequests {
                gyro_coarse: f(FLAG_COARSE_GYRO),
                gyro_precise: f(FLAG_PRECISE_GYRO),
                sun_sensor: f(FLAG_SUN_SENSOR),
                mag_inner: f(FLAG_INNER_MAG),
                mag_outer: f(FLAG_OUTER_MAG),
                star_tracker: f(FLAG_STAR_TRACKER),
                magnetorquers: f(FLAG_MAGNETORQUERS),
                wheels: f(FLAG_WHEELS),
                deploy_panels: f(FLAG_SOLAR_PANELS),
                deploy_outer_mag: f(FLAG_OUTER_MAG_DEPLOY),
                survival: f(FLAG_SURVIVAL),
            })
            .map_err(|e| step_err(k, &e))
    }

    /// Step 7: integrates `k → k+1` under the wheel commands (ascending id) and the dipole command
    /// (ignored unless `VALID_DIPOLE`).
    ///
    /// # Errors
    /// A model that refuses its state or a non-finite command.
    pub fn advance(
        &mut self,
        commands: &[WheelCommand],
        dipole: &DipoleCommand,
    ) -> Result<(), RunError> {
        let m = (dipole.valid & DipoleCommand::VALID_DIPOLE != 0)
            .then(|| Vector3::from(dipole.dipole_am2));
        self.plant
            .advance(commands, m)
            .map_err(|e| RunError::Step(e.to_string()))
    }
}

/// The attitude determination node and its timeline events (target, inertia estimate), and
/// what the full mode manager commands (target, dynamic or cruise gains) and the plant reports
/// (deployed panels: the inertia estimate switches to the deployed one).
pub struct AdsRole {
    scenario: Scenario,
    ads: AdsNode,
    cursor: TimelineCursor,
    /// The inertia estimate in use is the deployed one.
    deployed_inertia: bool,
    /// Last applied mode-manager command: LVLH Euler angles and the dynamic-control flag.
    applied: Option<([f64; 3], bool)>,
}

impl AdsRole {
    /// Builds the ads node of a scenario.
    ///
    /// # Errors
    /// The node refuses its configuration.
    pub fn new(scenario: &Scenario) -> Result<Self, RunError> {
        let ads = AdsNode::new(&ads_config(scenario))
            .map_err(|e| RunError::Setup(format!("ads: {e}")))?;
        Ok(Self {
            scenario: scenario.clone(),
            ads,
            cursor: TimelineCursor::default(),
            deployed_inertia: scenario.spacecraft.deployed,
            applied: None,
        })
    }

    /// The full mode manager's commands of `ModeState(k−1)`: the LVLH target (table 9 roll,
    /// pitch, yaw commands) and the gains (`dynamic_control_flag`: ωn 0.1 rad/s, ζ 1.5; else
    /// cruise 0.01 rad/s, 3), applied when they change; and the deployed inertia estimate once
    /// the sensor frame reports the panels deployed.
    fn follow(
        &mut self,
        k: u64,
        sensors: &SensorFrame,
        modes: Option<&ModeState>,
    ) -> Result<(), RunError> {
        if !self.deployed_inertia
            && sensors.valid & SensorFrame::VALID_STATUS != 0
            && sensors.status & SensorFrame::STATUS_SOLAR_PANELS_DEPLOYED != 0
        {
            let j = self.scenario.believed_inertia_kg_m2(true);
            self.ads
                .set_inertia_estimate(&Matrix3::from_fn(|i, c| j[i][c]))
                .map_err(|e| step_err(k, &e))?;
            self.deployed_inertia = true;
        }
        let need = ModeState::VALID_MODES | ModeState::VALID_COMMANDS;
        let Some(m) = modes.filter(|m| m.valid & need == need) else {
            return Ok(());
        };
        let command = (
            m.attitude_command_rad,
            m.flags & adcs_fsw::modes::FLAG_DYNAMIC_CONTROL != 0,
        );
        if self.applied == Some(command) {
            return Ok(());
        }
        let [r, p, y] = command.0;
        self.ads
            .set_target_euler123(r, p, y)
            .map_err(|e| step_err(k, &e))?;
        self.ads
            .set_gains(if command.1 {
                GainsConfig::Dynamic
            } else {
                GainsConfig::Cruise
            })
            .map_err(|e| step_err(k, &e))?;
        self.applied = Some(command);
        Ok(())
    }

    /// Whether the node reads the truth (perfect navigation).
    pub fn needs_truth(&self) -> bool {
        self.scenario.control.navigation == Navigation::Perfect
    }

    /// Step 3: applies the ads-side events due at `k`, then computes `AttitudeBus(k)` from
    /// `SensorFrame(k)`, `ModeState(k−1)` and `DipoleCommand(k−1)` (`None` at step 0); `truth`
    /// is used only with perfect navigation.
    ///
    /// # Errors
    /// The node refuses a new target or inertia.
    pub fn step(
        &mut self,
        k: u64,
        sensors: &SensorFrame,
        truth: Option<&Truth>,
        last_modes: Option<&ModeState>,
        last_dipole: Option<&DipoleCommand>,
    ) -> Result<AttitudeBus, RunError> {
        for event in self.cursor.due(&self.scenario, k) {
            match event {
                TimelineEvent::Deploy { .. } => {
                    let j = self.scenario.believed_inertia_kg_m2(true);
                    let m = Matrix3::from_fn(|i, c| j[i][c]);
                    self.ads
                        .set_inertia_estimate(&m)
                        .map_err(|e| step_err(k, &e))?;
                    self.deployed_inertia = true;
                }
                TimelineEvent::Gains {
                    omega_n_rad_s,
                    zeta,
                    ..
                } => {
                    self.ads
                        .set_gains(GainsConfig::Explicit {
                            omega_n_rad_s,
                            zeta,
                        })
                        .map_err(|e| step_err(k, &e))?;
                }
                TimelineEvent::Attitude { euler123_deg, .. } => {
                    let [r, p, y] = euler123_deg.map(f64::to_radians);
                    self.ads
                        .set_target_euler123(r, p, y)
                        .map_err(|e| step_err(k, &e))?;
                }
                _ => {}
            }
        }
        self.follow(k, sensors, last_modes)?;
        let perfect = self.needs_truth();
        Ok(self
            .ads
            .step(
                k,
                sensors.t_ns,
                &AdsInputs {
                    sensors: Some(sensors),
                    modes: last_modes,
                    dipole: last_dipole,
                    truth: if perfect { truth } else { None },
                },
            )
            .bus)
    }
}

/// The mode manager.
pub struct ModesRole {
    modes: ModesNode,
}

impl ModesRole {
    /// Builds the mode manager ([`modes_config`]).
    ///
    /// # Errors
    /// The node refuses its configuration.
    pub fn new() -> Result<Self, RunError> {
        let modes =
            ModesNode::new(&modes_config()).map_err(|e| RunError::Setup(format!("modes: {e}")))?;
        Ok(Self { modes })
    }

    /// Builds the mode manager of a scenario: the eight machines of thesis ch. 11 when it has a
    /// `[modes]` section, else [`ModesRole::new`].
    ///
    /// # Errors
    /// The node refuses its configuration.
    pub fn for_scenario(scenario: &Scenario) -> Result<Self, RunError> {
        match &scenario.modes {
            Some(m) => Ok(Self {
                modes: ModesNode::with_machines(m, &scenario.simulation.start_utc)
                    .map_err(|e| RunError::Setup(format!("modes: {e}")))?,
            }),
            None => Self::new(),
        }
    }

    /// The mode manager.
    pub fn node(&self) -> &ModesNode {
        &self.modes
    }

    /// Step 4: `ModeState(k)` from `AttitudeBus(k)` and `SensorFrame(k)`.
    pub fn step(&mut self, k: u64, sensors: &SensorFrame, attitude: &AttitudeBus) -> ModeState {
        self.modes
            .step(
                k,
                sensors.t_ns,
                &ModesInputs {
                    attitude: Some(attitude),
                    sensors: Some(sensors),
                },
            )
            .state
    }
}

/// One wheel's node (the flight software's own type: a wheel process builds it without the
/// scenario, from its [`WheelNodeConfig`]).
pub use adcs_fsw::wheel::WheelRole;

/// Builds the node of one wheel of the scenario ([`wheel_config`]).
///
/// # Errors
/// The node refuses its configuration.
pub fn wheel_role(spec: &WheelSpec, scenario: &Scenario) -> Result<WheelRole, RunError> {
    WheelRole::new(&wheel_config(spec, scenario))
        .map_err(|e| RunError::Setup(format!("wheel {}: {e}", spec.name)))
}

/// What the process of wheel `spec` is given (`adcs-wheel --config`): its node configuration,
/// its steps on the bus ([`wheel_node_span`]; `live`: a hot-plugged wheel, which joins when the
/// plant takes it) and the run's deployment.
pub fn wheel_node_config(spec: &WheelSpec, scenario: &Scenario, live: bool) -> WheelNodeConfig {
    let span = wheel_node_span(scenario, &spec.name);
    WheelNodeConfig {
        wheel: wheel_config(spec, scenario),
        start_step: if live {
            None
        } else {
            Some(span.map_or(0, |s| s.start_step))
        },
        end_step: if live {
            scenario.steps()
        } else {
            span.map_or(scenario.steps(), |s| s.end_step)
        },
        run_steps: scenario.steps(),
        deployment: scenario.deployment(),
    }
}

/// The magnetorquer node.
pub struct MtqRole {
    mtq: MtqNode,
}

impl MtqRole {
    /// Builds the magnetorquer node of a scenario ([`mtq_config`]).
    ///
    /// # Errors
    /// The node refuses its configuration.
    pub fn new(scenario: &Scenario) -> Result<Self, RunError> {
        let mtq = MtqNode::new(&mtq_config(scenario))
            .map_err(|e| RunError::Setup(format!("mtq: {e}")))?;
        Ok(Self { mtq })
    }

    /// Step 6: `DipoleCommand(k)` from `SensorFrame(k)`, `AttitudeBus(k)`, every present wheel's
    /// `WheelStatus(k)` (ascending id) and `ModeState(k)`.
    pub fn step(
        &mut self,
        k: u64,
        sensors: &SensorFrame,
        attitude: &AttitudeBus,
        wheels: &[WheelStatus],
        modes: &ModeState,
    ) -> DipoleCommand {
        self.mtq
            .step(
                k,
                sensors.t_ns,
                &MtqInputs {
                    sensors: Some(sensors),
                    attitude: Some(attitude),
                    wheels,
                    modes: Some(modes),
                },
            )
            .command
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::ROLL30_SCENARIO;

    const SWAP: &str = include_str!("../../../scenarios/wheel_swap.toml");

    /// `[knowledge]` configures the flight software, never the plant: the ads's inertia
    /// estimate and a wheel node's axis come from it, the plant flies the truth.
    #[test]
    fn the_flight_software_is_configured_from_its_belief_and_the_plant_from_the_truth() {
        let truth = Scenario::parse("roll30", ROLL30_SCENARIO).unwrap();
        let text = format!(
            "{ROLL30_SCENARIO}\n[knowledge]\ninertia_stowed_kg_m2 = [[1.0, 0.0, 0.0], [0.0, 5.0, \
             0.0], [0.0, 0.0, 5.5]]\ninertia_deployed_kg_m2 = [[2.6, 0.0, 0.0], [0.0, 5.2, 0.0], \
             [0.0, 0.0, 6.9]]\n[[knowledge.wheels]]\nname = \"rw1\"\naxis = [0.0, 0.0, 2.0]\n"
        );
        let s = Scenario::parse("roll30-belief", &text).unwrap();
        let rw1 = &s.devices.wheels[0];
        assert_eq!(wheel_config(rw1, &s).axis_b, [0.0, 0.0, 1.0]);
        assert_eq!(wheel_config(rw1, &truth).axis_b, {
            let a = Vector3::from(rw1.axis).normalize();
            [a.x, a.y, a.z]
        });
        // The other wheels and the design assembly of the central law follow the belief too.
        let rw2 = wheel_config(&s.devices.wheels[1], &s);
        assert_eq!(
            rw2.axis_b,
            wheel_config(&truth.devices.wheels[1], &truth).axis_b
        );
        assert_eq!(rw2.design_assembly[0], (1, [0.0, 0.0, 1.0]));
        let ads = ads_config(&s);
        let expected = if s.spacecraft.deployed { 2.6 } else { 1.0 };
        assert_eq!(ads.inertia_estimate_kg_m2[0][0], expected);
        // The plant mounts the true axis and flies the true inertia.
        let plant = PlantRole::new(&s).unwrap();
        let truth_plant = PlantRole::new(&truth).unwrap();
        assert_eq!(
            s.plant_setup().unwrap().inertia_stowed_b,
            truth.plant_setup().unwrap().inertia_stowed_b
        );
        assert_eq!(plant.plant().wheel_ids(), truth_plant.plant().wheel_ids());
        // A belief about a wheel the scenario does not have is refused, naming the field.
        let bad = text.replace(
            "[[knowledge.wheels]]\nname = \"rw1\"",
            "[[knowledge.wheels]]\nname = \"rw9\"",
        );
        let e = Scenario::parse("bad", &bad).unwrap_err().to_string();
        assert!(e.contains("knowledge.wheels[0].name"), "{e}");
    }

    #[test]
    fn wheel_spans_follow_the_timeline_at_step_boundaries() {
        let s = Scenario::parse("wheel_swap.toml", SWAP).unwrap();
        // remove_wheel rw3 at 400 s, add_wheel rw5 at 800 s, dt 1 s, 2400 steps.
        assert_eq!(
            wheel_node_span(&s, "rw3"),
            Some(WheelSpan {
                start_step: 0,
                end_step: 400
            })
        );
        assert_eq!(
            wheel_node_span(&s, "rw5"),
            Some(WheelSpan {
                start_step: 800,
                end_step: 2400
            })
        );
        // A failed wheel's node stays on the bus.
        assert_eq!(wheel_node_span(&s, "rw1").map(|w| w.end_step), Some(2400));
        assert_eq!(wheel_node_span(&s, "rw9"), None);
        assert_eq!(
            wheel_spec_by_id(&s, 5).map(|w| w.name.as_str()),
            Some("rw5")
        );
    }

    #[test]
    fn the_plant_role_reports_membership_at_the_event_step() {
        let mut s = Scenario::parse("wheel_swap.toml", SWAP).unwrap();
        // Shorten so the test is fast: keep the remove (400 s) and the add (800 s) only.
        s.simulation.duration_s = 801.0;
        let mut plant = PlantRole::new(&s).unwrap();
        let none = DipoleCommand::default();
        let mut seen = Vec::new();
        while plant.step_number() < s.steps() {
            let k = plant.step_number();
            let ev = plant.apply_events().unwrap();
            for m in &ev.membership {
                seen.push((k, m.wheel_id, MembershipChange::try_from(m.change).unwrap()));
            }
            if k == 400 {
                assert_eq!(ev.left, [3]);
                assert_eq!(plant.live_wheels(), [1, 2, 4]);
            }
            if k == 800 {
                assert_eq!(ev.joined.len(), 1);
                assert_eq!(plant.live_wheels(), [1, 2, 4, 5]);
                // The removed wheel's rotor is still mounted.
                assert_eq!(plant.plant().wheel_ids(), [1, 2, 3, 4, 5]);
            }
            plant.sense().unwrap();
            plant.advance(&[], &none).unwrap();
        }
        assert_eq!(
            seen,
            [
                (400, 3, MembershipChange::Left),
                (800, 5, MembershipChange::Joined)
            ]
        );
        let d = Scenario::parse("roll30", ROLL30_SCENARIO).unwrap();
        assert_eq!(PlantRole::new(&d).unwrap().live_wheels(), [1, 2, 3, 4]);
    }

    #[test]
    fn live_changes_apply_at_the_next_boundary_and_refuse_duplicates() {
        let mut s = Scenario::parse("roll30", ROLL30_SCENARIO).unwrap();
        s.simulation.duration_s = 5.0;
        let mut plant = PlantRole::new(&s).unwrap();
        let none = DipoleCommand::default();
        // The announcement round trip of a new wheel on +z.
        let rw5 = live_wheel_spec("rw5", 5, [0.0, 0.0, 2.0]).unwrap();
        assert_eq!(rw5.axis, [0.0, 0.0, 1.0]);
        let a = wheel_announce(&rw5, &s, adcs_messages::AnnounceAction::Join);
        assert_eq!(spec_from_announce(&a, &s).unwrap(), rw5);
        let mut other = a;
        other.max_torque_nm *= 2.0;
        assert!(spec_from_announce(&other, &s).is_err());
        assert!(live_wheel_spec("rw6", 6, [0.0; 3]).is_err());
        assert!(live_wheel_spec("rw6", 6, [f64::NAN, 0.0, 1.0]).is_err());
        // Issue 17: an axis whose norm overflows, and an empty name, are refused up front.
        assert!(live_wheel_spec("rw6", 6, [1e308, 1e308, 0.0]).is_err());
        assert!(live_wheel_spec("", 6, [0.0, 0.0, 1.0]).is_err());
        assert!(live_wheel_spec(" ", 6, [0.0, 0.0, 1.0]).is_err());

        let mut seen = Vec::new();
        while plant.step_number() < s.steps() {
            let k = plant.step_number();
            assert!(plant.apply_events().unwrap().membership.is_empty());
            let live = match k {
                1 => vec![
                    LiveChange::Join(rw5.clone()),
                    // Duplicates: an initial wheel's name, then the id just joined.
                    LiveChange::Join(live_wheel_spec("rw1", 9, [1.0, 0.0, 0.0]).unwrap()),
                    LiveChange::Join(live_wheel_spec("rw9", 5, [1.0, 0.0, 0.0]).unwrap()),
                ],
                2 => vec![LiveChange::Leave(2), LiveChange::Leave(2)],
                3 => vec![LiveChange::Lost(3)],
                _ => vec![],
            };
            let (ev, refused) = plant.apply_live(&live);
            for m in &ev.membership {
                assert_eq!(m.step, k);
                seen.push((k, m.wheel_id, MembershipChange::try_from(m.change).unwrap()));
            }
            match k {
                1 => {
                    assert_eq!(refused.len(), 2, "{refused:?}");
                    assert_eq!(ev.joined, std::slice::from_ref(&rw5));
                }
                2 => assert_eq!((ev.left.as_slice(), refused.len()), (&[2][..], 1)),
                _ => assert!(refused.is_empty()),
            }
            plant.sense().unwrap();
            plant.advance(&[], &none).unwrap();
        }
        assert_eq!(
            seen,
            [
                (1, 5, MembershipChange::Joined),
                (2, 2, MembershipChange::Left),
                (3, 3, MembershipChange::Lost)
            ]
        );
        assert_eq!(plant.live_wheels(), [1, 4, 5]);
        // Left and lost wheels keep their rotors mounted.
        assert_eq!(plant.plant().wheel_ids(), [1, 2, 3, 4, 5]);
    }
}
