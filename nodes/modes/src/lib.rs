//! The mode manager process of `adcs run --transport ipc` (binary `adcs-modes`): a thin adapter
//! around `adcs_runtime::roles::ModesRole` (thesis ch. 11). Inputs of step k: `AttitudeBus(k)`,
//! `SensorFrame(k)`; output `ModeState(k)`.

use adcs_bus::BusNode;
use adcs_fsw::node::Node;
use adcs_messages::{ModeState, Service};
use adcs_node_common::{self as common, BusSource, MODES, NodeArgs, NodeError, barrier};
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
    let mut inputs = BusSource::open(&node, ModesRole::KIND, None, |_| true)?;
    let modes = node.publisher::<ModeState>(Service::Modes, None)?;
    barrier(&modes, Service::Modes, &scenario)?;
    for k in 0..scenario.steps() {
        inputs.wake(k)?;
        modes.send(&role.step_from(k, &mut inputs)?)?;
    }
    common::wait_for_recorder_exit(&node)
}
