//! The in-process lockstep engine: the plant and every flight-software node in one process,
//! called in one documented causal order. The multi-process transport runs the same node code
//! in the same order (the roles of [`crate::roles`]); only the hand-over of messages differs.
//!
//! # Causal order of step `k` (bus step `dt`, time `t_k = k·dt`)
//!
//! The order of steps 2–6 is the node contract's ([`adcs_messages::contract::causal_order`]:
//! a topological order of what each node reads from the others in the same step).
//!
//! 1. Timeline events due at `k` take effect (the first step boundary at or after their time):
//!    membership changes, failures, power, deployment, new targets. They are recorded with `k`.
//! 2. plant publishes `SensorFrame(k)`, `WheelTelemetry_l(k)` for every rotor, `Truth(k)`.
//! 3. ads computes `AttitudeBus(k)` from `SensorFrame(k)`, `ModeState(k−1)` and
//!    `DipoleCommand(k−1)` (one-step latency on the mode and the coil state).
//! 4. modes computes `ModeState(k)` from `AttitudeBus(k)` and `SensorFrame(k)`.
//! 5. each wheel node `l`, in id order, computes `WheelCommand_l(k)` and `WheelStatus_l(k)` from
//!    `AttitudeBus(k)`, its own `WheelTelemetry_l(k)` and `ModeState(k)`. No wheel sees another's
//!    state; the `registry` distribution law also reads the `(id, axis)` of every
//!    `WheelStatus(k−1)` (empty at step 0; the in-process engine only).
//! 6. mtq computes `DipoleCommand(k)` from `SensorFrame(k)`, `AttitudeBus(k)`, every
//!    `WheelStatus(k)` and `ModeState(k)`.
//! 7. plant applies the device requests of `ModeState(k)` (powers, deployment; the full mode
//!    manager only) and integrates `k → k+1` under `WheelCommand(k)` and `DipoleCommand(k)`.
//!
//! Inputs are matched by step number; nothing reads "the latest sample". Sums over wheels run
//! in id order. Randomness lives only in the plant, seeded from (scenario seed, device id).

use crate::roles::{AdsRole, ModesRole, MtqRole, PlantEvents, PlantRole, WheelRole};
use crate::scenario::Scenario;
use adcs_messages::contract::{self, NodeKind};
use adcs_messages::{
    AttitudeBus, DipoleCommand, Membership, ModeState, SensorFrame, Truth, WheelCommand,
    WheelStatus, WheelTelemetry,
};
use adcs_plant::{Device, Plant};
use std::sync::atomic::{AtomicBool, Ordering};

/// The order in which the nodes compute a step, from the node contract (computed once).
static CAUSAL_ORDER: std::sync::LazyLock<Vec<NodeKind>> =
    std::sync::LazyLock::new(contract::causal_order);

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Building the plant or a node failed.
    #[error("set-up: {0}")]
    Setup(String),
    /// A model or node refused its state during the run.
    #[error("{0}")]
    Step(String),
}

/// Everything that crossed the bus in one step, handed to observers (recorder, metrics).
#[derive(Debug, Clone, Copy)]
pub struct StepMessages<'a> {
    /// Step number.
    pub step: u64,
    /// Plant → ads, mtq, modes.
    pub sensors: &'a SensorFrame,
    /// Plant → recorder.
    pub truth: &'a Truth,
    /// ads → wheels, mtq, modes.
    pub attitude: &'a AttitudeBus,
    /// modes → everyone.
    pub modes: &'a ModeState,
    /// Plant → each wheel, id order.
    pub wheel_telemetry: &'a [WheelTelemetry],
    /// Each wheel → plant, id order.
    pub wheel_commands: &'a [WheelCommand],
    /// Each wheel → mtq, id order.
    pub wheel_status: &'a [WheelStatus],
    /// mtq → plant.
    pub dipole: &'a DipoleCommand,
    /// Membership changes that took effect at this step.
    pub membership: &'a [Membership],
}

/// Receives every step's messages.
pub trait Observer {
    /// Called once per step after the plant integrated.
    ///
    /// # Errors
    /// A failure (for example a full disk) stops the run with this message.
    fn on_step(&mut self, messages: &StepMessages<'_>) -> Result<(), String>;
}

/// The plant and the nodes of one run (the roles of [`crate::roles`], called directly).
pub struct Engine {
    scenario: Scenario,
    plant: PlantRole,
    ads: AdsRole,
    modes: ModesRole,
    mtq: MtqRole,
    /// Wheel nodes on the bus, ascending id.
    wheels: Vec<WheelRole>,
    last_modes: Option<ModeState>,
    last_dipole: Option<DipoleCommand>,
    /// `WheelStatus(k−1)`, id order: the registry of present wheels for the `registry` law.
    last_status: Vec<WheelStatus>,
    /// Buffers reused every step (no allocation in the step loop): this step's commands and
    /// status, and the registry read from `last_status`.
    commands: Vec<WheelCommand>,
    status: Vec<WheelStatus>,
    registry: Vec<(u32, [f64; 3])>,
}

impl Engine {
    /// Builds the plant and the nodes of a scenario.
    ///
    /// # Errors
    /// A model or node that refuses its configuration.
    pub fn new(scenario: &Scenario) -> Result<Self, RunError> {
        let plant = PlantRole::new(scenario)?;
        let ads = AdsRole::new(scenario)?;
        let modes = ModesRole::for_scenario(scenario)?;
        let mtq = MtqRole::new(scenario)?;
        let mut engine = Self {
            scenario: scenario.clone(),
            plant,
            ads,
            modes,
            mtq,
            wheels: Vec::new(),
            last_modes: None,
            last_dipole: None,
            last_status: Vec::new(),
            commands: Vec::new(),
            status: Vec::new(),
            registry: Vec::new(),
        };
        for spec in &scenario.devices.wheels {
            engine.start_wheel_node(spec)?;
        }
        Ok(engine)
    }

    fn start_wheel_node(&mut self, spec: &crate::scenario::WheelSpec) -> Result<(), RunError> {
        let node = crate::roles::wheel_role(spec, &self.scenario)?;
        let pos = self.wheels.partition_point(|w| w.id() < spec.id);
        self.wheels.insert(pos, node);
        Ok(())
    }

    /// The plant (for inspection in tests).
    pub fn plant(&self) -> &Plant {
        self.plant.plant()
    }

    /// Runs one step `k` (see the causal order in the module documentation): each node computes
    /// in the order of the node contract ([`contract::causal_order`]), from what the nodes
    /// before it published this step and what was kept from the last.
    ///
    /// # Errors
    /// A model or node that refuses its state, or the observer's failure.
    pub fn step(&mut self, observer: &mut dyn Observer) -> Result<(), RunError> {
        let k = self.plant.step_number();
        let mut sensed = None;
        let mut events = PlantEvents::default();
        let mut attitude = None;
        let mut modes = None;
        let mut dipole = None;
        let missing = |what: &str, kind: NodeKind| {
            RunError::Step(format!(
                "step {k}: {kind:?} needs {what}, which the node contract orders after it"
            ))
        };
        for &kind in CAUSAL_ORDER.iter() {
            match kind {
                NodeKind::Plant => {
                    events = self.plant.apply_events()?;
                    self.wheels.retain(|w| !events.left.contains(&w.id()));
                    for spec in &events.joined {
                        self.start_wheel_node(spec)?;
                    }
                    sensed = Some(self.plant.sense()?);
                }
                NodeKind::Ads => {
                    let (sensors, _, truth) = sensed
                        .as_ref()
                        .ok_or_else(|| missing("SensorFrame", kind))?;
                    attitude = Some(self.ads.step(
                        k,
                        sensors,
                        Some(truth),
                        self.last_modes.as_ref(),
                        self.last_dipole.as_ref(),
                    )?);
                }
                NodeKind::Modes => {
                    let (sensors, _, _) = sensed
                        .as_ref()
                        .ok_or_else(|| missing("SensorFrame", kind))?;
                    let attitude = attitude
                        .as_ref()
                        .ok_or_else(|| missing("AttitudeBus", kind))?;
                    modes = Some(self.modes.step(k, sensors, attitude));
                }
                NodeKind::Wheel => {
                    let (_, telemetry, _) = sensed
                        .as_ref()
                        .ok_or_else(|| missing("WheelTelemetry", kind))?;
                    let attitude = attitude
                        .as_ref()
                        .ok_or_else(|| missing("AttitudeBus", kind))?;
                    let modes = modes.as_ref().ok_or_else(|| missing("ModeState", kind))?;
                    self.commands.clear();
                    self.status.clear();
                    self.registry.clear();
                    self.registry
                        .extend(self.last_status.iter().map(|s| (s.wheel_id, s.axis_b)));
                    for wheel in &mut self.wheels {
                        let own = telemetry.iter().find(|t| t.wheel_id == wheel.id());
                        let (command, report) =
                            wheel.step_with_registry(k, attitude, own, modes, Some(&self.registry));
                        self.commands.push(command);
                        self.status.push(report);
                    }
                }
                NodeKind::Mtq => {
                    let (sensors, _, _) = sensed
                        .as_ref()
                        .ok_or_else(|| missing("SensorFrame", kind))?;
                    let attitude = attitude
                        .as_ref()
                        .ok_or_else(|| missing("AttitudeBus", kind))?;
                    let modes = modes.as_ref().ok_or_else(|| missing("ModeState", kind))?;
                    dipole = Some(self.mtq.step(k, sensors, attitude, &self.status, modes));
                }
                // They compute nothing (observers).
                NodeKind::Recorder | NodeKind::Launcher => {}
            }
        }
        let (Some((sensors, telemetry, truth)), Some(attitude), Some(modes), Some(dipole)) =
            (sensed, attitude, modes, dipole)
        else {
            return Err(RunError::Step(format!(
                "step {k}: the node contract's causal order left an output uncomputed"
            )));
        };
        // The plant reads this step's commands to integrate to k + 1 (its inputs of
        // `Lag::Previous` for the next step).
        self.plant.apply_modes(&modes)?;
        self.plant.advance(&self.commands, &dipole)?;
        observer
            .on_step(&StepMessages {
                step: k,
                sensors: &sensors,
                truth: &truth,
                attitude: &attitude,
                modes: &modes,
                wheel_telemetry: &telemetry,
                wheel_commands: &self.commands,
                wheel_status: &self.status,
                dipole: &dipole,
                membership: &events.membership,
            })
            .map_err(RunError::Step)?;
        self.last_modes = Some(modes);
        self.last_dipole = Some(dipole);
        // This step's status is the next step's registry; the old buffer is reused.
        std::mem::swap(&mut self.last_status, &mut self.status);
        Ok(())
    }

    /// Runs every step of the scenario, or until `stop` is set (Ctrl-C); returns the number of
    /// steps run.
    ///
    /// # Errors
    /// As [`Engine::step`].
    pub fn run(&mut self, observer: &mut dyn Observer, stop: &AtomicBool) -> Result<u64, RunError> {
        let steps = self.scenario.steps();
        while self.plant.step_number() < steps {
            if stop.load(Ordering::Relaxed) {
                break;
            }
            self.step(observer)?;
        }
        Ok(self.plant.step_number())
    }
}

/// Switches a device: re-exported for the launcher's interactive commands.
pub fn set_power(engine: &mut Engine, device: Device, on: bool) {
    engine.plant.plant_mut().set_power(device, on);
}
