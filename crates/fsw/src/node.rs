//! One contract for every flight-software node: what it reads at step `k`, read once, wherever
//! the messages are.
//!
//! A node of the attitude bus (ads, modes, one per wheel, mtq) implements [`Node`]: its kind in
//! the node contract ([`adcs_messages::contract::NODES`], which declares its inputs, their step,
//! which one wakes it and what it publishes) and [`Node::step_from`], which reads the node's inputs
//! of step `k` from a [`StepSource`] and computes its outputs. The three places a node runs
//! implement the source, not the node's input logic:
//!
//! - the in-process engine (`adcs_runtime::Engine`): the messages computed earlier in the same
//!   step and those kept from the previous one;
//! - the node processes of `adcs run --transport ipc` (`nodes/*`): the node's subscribers, each
//!   read waiting for the step's sample;
//! - `adcs replay` (`adcs_recording::replay`): the recorded messages of the step.
//!
//! So which inputs a node reads (and when a conditional one is read: the truth under perfect
//! navigation, the registry under the `registry` law) is written once, here, beside the node.

use crate::wheel::RegistryEntry;
use adcs_messages::contract::NodeKind;
use adcs_messages::{
    AttitudeBus, DipoleCommand, ModeState, SensorFrame, Truth, WheelCommand, WheelStatus,
    WheelTelemetry,
};

/// Where a node reads its inputs of one step: the engine's messages, the bus, a recording.
///
/// Each method returns the message of the step it is asked for (`k`, or `k − 1` for an input the
/// contract reads from the previous step), or the source's error: a message the source cannot
/// give (the engine: not computed yet, a violation of the causal order; a recording: not
/// recorded; the bus: not arrived within the step policy, or a dead publisher).
pub trait StepSource {
    /// Why an input could not be read (or, converted from [`StepFailed`], why the node refused
    /// its step).
    type Error: From<StepFailed>;
    /// `SensorFrame(step)`.
    fn sensors(&mut self, step: u64) -> Result<SensorFrame, Self::Error>;
    /// `Truth(step)` (read under perfect navigation only).
    fn truth(&mut self, step: u64) -> Result<Truth, Self::Error>;
    /// `AttitudeBus(step)`.
    fn attitude(&mut self, step: u64) -> Result<AttitudeBus, Self::Error>;
    /// `ModeState(step)`.
    fn modes(&mut self, step: u64) -> Result<ModeState, Self::Error>;
    /// `DipoleCommand(step)`.
    fn dipole(&mut self, step: u64) -> Result<DipoleCommand, Self::Error>;
    /// `WheelTelemetry(step)` of wheel `wheel_id` (`None`: the plant published none for it).
    fn wheel_telemetry(
        &mut self,
        wheel_id: u32,
        step: u64,
    ) -> Result<Option<WheelTelemetry>, Self::Error>;
    /// Every wheel node's `WheelStatus(step)`, in wheel-id order.
    fn wheel_statuses(&mut self, step: u64) -> Result<&[WheelStatus], Self::Error>;
    /// The registry of step `step` (`registry` law): the `(id, axis)` of every
    /// `WheelStatus(step − 1)`, in id order, one per id; empty at step 0.
    fn wheel_registry(&mut self, step: u64) -> Result<&[RegistryEntry], Self::Error>;
}

/// A node of the attitude bus: its kind in the node contract, and its step computed from the
/// inputs the contract declares, read from any [`StepSource`].
pub trait Node {
    /// The node's entry in the node contract.
    const KIND: NodeKind;
    /// What it publishes at one step.
    type Outputs;
    /// Reads the node's inputs of step `k` from `source` and computes its outputs.
    ///
    /// # Errors
    /// An input the source cannot give, or the node refusing its state ([`StepFailed`]).
    fn step_from<S: StepSource>(
        &mut self,
        k: u64,
        source: &mut S,
    ) -> Result<Self::Outputs, S::Error>;
}

/// A node refused its state at a step (its message names the step and the cause).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct StepFailed(pub String);

/// Sources whose errors are plain messages (`adcs replay`) take the node's refusal as its message.
impl From<StepFailed> for String {
    fn from(e: StepFailed) -> Self {
        e.0
    }
}

impl Node for crate::wheel::WheelRole {
    const KIND: NodeKind = NodeKind::Wheel;
    type Outputs = (WheelCommand, WheelStatus);

    /// `AttitudeBus(k)`, the wheel's own `WheelTelemetry(k)`, `ModeState(k)` and, under the
    /// `registry` law, the registry of step `k`.
    fn step_from<S: StepSource>(
        &mut self,
        k: u64,
        source: &mut S,
    ) -> Result<Self::Outputs, S::Error> {
        let attitude = source.attitude(k)?;
        let telemetry = source.wheel_telemetry(self.id(), k)?;
        let modes = source.modes(k)?;
        let registry = if self.uses_registry() {
            Some(source.wheel_registry(k)?)
        } else {
            None
        };
        Ok(self.step_with_registry(k, &attitude, telemetry.as_ref(), &modes, registry))
    }
}
