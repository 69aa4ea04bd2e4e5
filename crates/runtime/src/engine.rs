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
//!    `WheelStatus(k−1)` (empty at a node's first step).
//! 6. mtq computes `DipoleCommand(k)` from `SensorFrame(k)`, `AttitudeBus(k)`, every
//!    `WheelStatus(k)` and `ModeState(k)`.
//! 7. plant applies the device requests of `ModeState(k)` (powers, deployment; the full mode
//!    manager only) and integrates `k → k+1` under `WheelCommand(k)` and `DipoleCommand(k)`.
//!
//! Inputs are matched by step number; nothing reads "the latest sample". Sums over wheels run
//! in id order. Randomness lives only in the plant, seeded from (scenario seed, device id).
//!
//! Each flight-software node reads its inputs through [`Node::step_from`] from an
//! `EngineSource` of the step: what it reads is declared once, beside the node
//! (`adcs_fsw::node`), and the node processes and `adcs replay` read the same through their own
//! sources. A node asking for an input the causal order has not computed yet is an error, not a
//! stale value.

use crate::roles::{AdsRole, ModesRole, MtqRole, PlantEvents, PlantRole, WheelRole};
use adcs_fsw::node::{Node, StepFailed, StepSource};
use adcs_fsw::wheel::RegistryEntry;
use adcs_messages::contract::{self, NodeKind};
use adcs_messages::{
    AttitudeBus, DipoleCommand, Membership, ModeState, SensorFrame, Truth, WheelCommand,
    WheelStatus, WheelTelemetry,
};
use adcs_plant::{Device, Plant};
use adcs_scenario::Scenario;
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
    registry: Vec<RegistryEntry>,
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

    fn start_wheel_node(&mut self, spec: &adcs_scenario::WheelSpec) -> Result<(), RunError> {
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
        // What the nodes before one computed at this step, and what was kept from the last:
        // each node reads from it what the contract declares (`Node::step_from`).
        macro_rules! source {
            ($kind:expr, $statuses:expr, $registry:expr) => {
                EngineSource {
                    k,
                    kind: $kind,
                    sensed: sensed.as_ref(),
                    attitude: attitude.as_ref(),
                    modes: modes.as_ref(),
                    last_modes: self.last_modes.as_ref(),
                    last_dipole: self.last_dipole.as_ref(),
                    statuses: $statuses,
                    registry: $registry,
                }
            };
        }
        // This step's statuses exist once every wheel stepped (the buffer holds older ones before).
        let mut wheels_done = false;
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
                    attitude = Some(self.ads.step_from(k, &mut source!(kind, None, &[]))?);
                }
                NodeKind::Modes => {
                    modes = Some(self.modes.step_from(k, &mut source!(kind, None, &[]))?);
                }
                NodeKind::Wheel => {
                    self.registry.clear();
                    self.registry
                        .extend(self.last_status.iter().map(|s| (s.wheel_id, s.axis_b)));
                    self.commands.clear();
                    self.status.clear();
                    let mut source = source!(kind, None, &self.registry);
                    for wheel in &mut self.wheels {
                        let (command, report) = wheel.step_from(k, &mut source)?;
                        self.commands.push(command);
                        self.status.push(report);
                    }
                    wheels_done = true;
                }
                NodeKind::Mtq => {
                    let mut source = source!(kind, wheels_done.then_some(&self.status[..]), &[]);
                    dipole = Some(self.mtq.step_from(k, &mut source)?);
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

/// The engine's messages of one step, as a node reads them ([`StepSource`]): those computed
/// earlier in the step (in the contract's causal order) and those kept from the previous one.
struct EngineSource<'a> {
    k: u64,
    /// The node being stepped (named when it asks for an input not yet computed).
    kind: NodeKind,
    sensed: Option<&'a (SensorFrame, Vec<WheelTelemetry>, Truth)>,
    attitude: Option<&'a AttitudeBus>,
    modes: Option<&'a ModeState>,
    last_modes: Option<&'a ModeState>,
    last_dipole: Option<&'a DipoleCommand>,
    /// This step's `WheelStatus`, once every wheel has stepped.
    statuses: Option<&'a [WheelStatus]>,
    /// The registry of this step (the `(id, axis)` of every `WheelStatus(k−1)`).
    registry: &'a [RegistryEntry],
}

impl EngineSource<'_> {
    /// The input `what` of step `step`: this step's `current`, or the previous step's `last`.
    fn pick<T: Clone>(
        &self,
        what: &str,
        step: u64,
        current: Option<&T>,
        last: Option<&T>,
    ) -> Result<T, RunError> {
        let found = if step == self.k {
            current
        } else if step + 1 == self.k {
            last
        } else {
            None
        };
        found.cloned().ok_or_else(|| {
            RunError::Step(format!(
                "step {}: {:?} needs {what} of step {step}, which the node contract orders after it",
                self.k, self.kind
            ))
        })
    }
}

impl StepSource for EngineSource<'_> {
    type Error = RunError;

    fn sensors(&mut self, step: u64) -> Result<SensorFrame, RunError> {
        self.pick("SensorFrame", step, self.sensed.map(|s| &s.0), None)
    }

    fn truth(&mut self, step: u64) -> Result<Truth, RunError> {
        self.pick("Truth", step, self.sensed.map(|s| &s.2), None)
    }

    fn attitude(&mut self, step: u64) -> Result<AttitudeBus, RunError> {
        self.pick("AttitudeBus", step, self.attitude, None)
    }

    fn modes(&mut self, step: u64) -> Result<ModeState, RunError> {
        self.pick("ModeState", step, self.modes, self.last_modes)
    }

    fn dipole(&mut self, step: u64) -> Result<DipoleCommand, RunError> {
        self.pick("DipoleCommand", step, None, self.last_dipole)
    }

    fn wheel_telemetry(
        &mut self,
        wheel_id: u32,
        step: u64,
    ) -> Result<Option<WheelTelemetry>, RunError> {
        match self.sensed {
            Some((_, telemetry, _)) if step == self.k => {
                Ok(telemetry.iter().find(|t| t.wheel_id == wheel_id).cloned())
            }
            _ => Err(RunError::Step(format!(
                "step {}: {:?} needs WheelTelemetry of step {step}, which the node contract \
                 orders after it",
                self.k, self.kind
            ))),
        }
    }

    fn wheel_statuses(&mut self, step: u64) -> Result<&[WheelStatus], RunError> {
        match self.statuses {
            Some(s) if step == self.k => Ok(s),
            _ => Err(RunError::Step(format!(
                "step {}: {:?} needs WheelStatus of step {step}, which the node contract orders \
                 after it",
                self.k, self.kind
            ))),
        }
    }

    fn wheel_registry(&mut self, step: u64) -> Result<&[RegistryEntry], RunError> {
        if step == self.k {
            Ok(self.registry)
        } else {
            Err(RunError::Step(format!(
                "step {}: the registry of step {step} asked at step {}",
                self.k, self.k
            )))
        }
    }
}

impl From<StepFailed> for RunError {
    fn from(e: StepFailed) -> Self {
        RunError::Step(e.0)
    }
}

/// Switches a device: re-exported for the launcher's interactive commands.
pub fn set_power(engine: &mut Engine, device: Device, on: bool) {
    engine.plant.plant_mut().set_power(device, on);
}
