//! The mode manager process of `adcs run --transport ipc` (binary `adcs-modes`): a thin adapter
//! around `adcs_runtime::roles::ModesRole` (thesis ch. 11). Inputs of step k: `AttitudeBus(k)`,
//! `SensorFrame(k)`; output `ModeState(k)`.

use adcs_bus::BusNode;
use adcs_messages::contract::NodeKind;
use adcs_messages::{AttitudeBus, ModeState, SensorFrame, Service};
use adcs_node_common::{self as common, MODES, NodeArgs, NodeError, barrier};
use adcs_runtime::roles::ModesRole;
use clap::Parser;
use std::process::ExitCode;

/// Command line of `adcs-modes`.
#[derive(Debug, Parser)]
#[command(
    name = "adcs-modes",
    version,
    about = "ADCS mode manager process (started by `adcs run --transport ipc`)"
)]
pub struct Args {
    #[command(flatten)]
    node: NodeArgs,
}

/// Entry point of `adcs-modes`.
pub fn main() -> ExitCode {
    let args = Args::parse();
    common::exit_code("adcs-modes", run(&args))
}

/// Runs the mode manager of one run.
///
/// # Errors
/// Bus, node or scenario failures.
pub fn run(args: &Args) -> Result<(), NodeError> {
    let (run, scenario) = common::open(&args.node)?;
    let mut role = ModesRole::for_scenario(&scenario)?;
    let node = BusNode::new(&run, MODES)?;
    // One wake-up per step: the attitude follows the sensor frame (see adcs_node_common).
    let mut attitude =
        common::input::<AttitudeBus>(&node, NodeKind::Modes, Service::Attitude, None)?;
    let mut sensors = common::input::<SensorFrame>(&node, NodeKind::Modes, Service::Sensors, None)?;
    let modes = node.publisher::<ModeState>(Service::Modes, None)?;
    barrier(&modes, Service::Modes, &scenario)?;
    for k in 0..scenario.steps() {
        let att = attitude.wait_for_step(k, &common::step_policy())?;
        let frame = sensors.wait_for_step(k, &common::step_policy())?;
        modes.send(&role.step(k, &frame, &att))?;
    }
    common::wait_for_recorder_exit(&node)
}
