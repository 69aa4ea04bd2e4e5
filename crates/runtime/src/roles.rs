//! The step logic of each unit of the decentralized architecture (thesis ch. 9, fig. 45), shared
//! by the in-process [`Engine`](crate::Engine) and the node processes of `adcs run --transport
//! ipc` (crates `nodes/*`), so both transports run the very same code.
//!
//! Each role wraps one node of `adcs-fsw` (or the plant) together with what the scenario says
//! about it: its configuration (built from the scenario once, by [`adcs_scenario::nodes`]) and the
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

use crate::RunError;
use adcs_actuators::wheel::WheelHealth;
use adcs_fsw::ads::{AdsInputs, GainsConfig};
use adcs_fsw::modes::ModesInputs;
use adcs_fsw::mtq::MtqInputs;
use adcs_fsw::node::{Node, StepFailed, StepSource};
use adcs_fsw::{AdsNode, ModesNode, MtqNode};
use adcs_messages::contract::NodeKind;
use adcs_messages::{
    AttitudeBus, DipoleCommand, Membership, MembershipChange, ModeState, SensorFrame, Truth,
    WheelCommand, WheelStatus, WheelTelemetry, encode_name,
};
use adcs_plant::Plant;
use adcs_scenario::nodes::{
    ads_config, modes_config, mtq_config, wheel_config, wheel_spec, wheel_spec_by_id,
};
use adcs_scenario::{FailureMode, Navigation, Scenario, TimelineEvent, WheelSpec};
use nalgebra::{Matrix3, Vector3};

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
/// scenario, from its [`WheelNodeConfig`](adcs_fsw::wheel::WheelNodeConfig)).
pub use adcs_fsw::wheel::WheelRole;

/// Builds the node of one wheel of the scenario ([`wheel_config`]).
///
/// # Errors
/// The node refuses its configuration.
pub fn wheel_role(spec: &WheelSpec, scenario: &Scenario) -> Result<WheelRole, RunError> {
    WheelRole::new(&wheel_config(spec, scenario))
        .map_err(|e| RunError::Setup(format!("wheel {}: {e}", spec.name)))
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

impl Node for AdsRole {
    const KIND: NodeKind = NodeKind::Ads;
    type Outputs = AttitudeBus;

    /// `SensorFrame(k)`, `Truth(k)` under perfect navigation, `ModeState(k−1)` and
    /// `DipoleCommand(k−1)` (none at step 0).
    fn step_from<S: StepSource>(
        &mut self,
        k: u64,
        source: &mut S,
    ) -> Result<AttitudeBus, S::Error> {
        let sensors = source.sensors(k)?;
        let truth = if self.needs_truth() {
            Some(source.truth(k)?)
        } else {
            None
        };
        let (last_modes, last_dipole) = match k.checked_sub(1) {
            Some(p) => (Some(source.modes(p)?), Some(source.dipole(p)?)),
            None => (None, None),
        };
        self.step(
            k,
            &sensors,
            truth.as_ref(),
            last_modes.as_ref(),
            last_dipole.as_ref(),
        )
        .map_err(|e| StepFailed(e.to_string()).into())
    }
}

impl Node for ModesRole {
    const KIND: NodeKind = NodeKind::Modes;
    type Outputs = ModeState;

    /// `SensorFrame(k)` and `AttitudeBus(k)`.
    fn step_from<S: StepSource>(&mut self, k: u64, source: &mut S) -> Result<ModeState, S::Error> {
        let sensors = source.sensors(k)?;
        let attitude = source.attitude(k)?;
        Ok(self.step(k, &sensors, &attitude))
    }
}

impl Node for MtqRole {
    const KIND: NodeKind = NodeKind::Mtq;
    type Outputs = DipoleCommand;

    /// `SensorFrame(k)`, `AttitudeBus(k)`, `ModeState(k)` and every wheel node's `WheelStatus(k)`.
    fn step_from<S: StepSource>(
        &mut self,
        k: u64,
        source: &mut S,
    ) -> Result<DipoleCommand, S::Error> {
        let sensors = source.sensors(k)?;
        let attitude = source.attitude(k)?;
        let modes = source.modes(k)?;
        let wheels = source.wheel_statuses(k)?;
        Ok(self.step(k, &sensors, &attitude, wheels, &modes))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use adcs_scenario::ROLL30_SCENARIO;
    use adcs_scenario::nodes::{live_wheel_spec, spec_from_announce, wheel_announce};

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
