//! The attitude determination process of `adcs run --transport ipc` (binary `adcs-ads`): a thin
//! adapter around `adcs_runtime::roles::AdsRole` (MEKF, target and gains; thesis ch. 8, 10).
//! Inputs of step k: `SensorFrame(k)`, `Truth(k)` with perfect navigation, `ModeState(k−1)` and
//! `DipoleCommand(k−1)`; output `AttitudeBus(k)`.

use adcs_bus::BusNode;
use adcs_fsw::node::Node;
use adcs_messages::contract::When;
use adcs_messages::{AttitudeBus, Service};
use adcs_node_common::{self as common, ADS, BusSource, NodeArgs, NodeError, barrier};
use adcs_runtime::roles::AdsRole;
use clap::Parser;
use std::process::ExitCode;

/// Command line of `adcs-ads`.
#[derive(Debug, Parser)]
#[command(
    name = "adcs-ads",
    version,
    about = "ADCS attitude determination process (started by `adcs run --transport ipc`)"
)]
pub struct Args {
    #[command(flatten)]
    node: NodeArgs,
}

/// Entry point of `adcs-ads`.
pub fn main() -> ExitCode {
    let args = Args::parse();
    common::exit_code("adcs-ads", run(&args))
}

/// Runs the ads node of one run.
///
/// # Errors
/// Bus, node or scenario failures.
pub fn run(args: &Args) -> Result<(), NodeError> {
    let (run, scenario) = common::open(&args.node)?;
    let mut role = AdsRole::new(&scenario)?;
    let node = BusNode::new(&run, ADS)?;
    // The inputs of the node contract (the truth under perfect navigation only). One wake-up
    // per step: the sensor frame is the plant's last message of a step, and the previous
    // step's modes and dipole came before the plant could start it, so the other inputs are
    // polled (see adcs_node_common, "Wake-ups").
    let perfect = role.needs_truth();
    let mut inputs = BusSource::open(&node, AdsRole::KIND, None, |when| {
        when != When::PerfectNavigation || perfect
    })?;
    let attitude = node.publisher::<AttitudeBus>(Service::Attitude, None)?;
    barrier(&attitude, Service::Attitude, &scenario)?;
    for k in 0..scenario.steps() {
        inputs.wake(k)?;
        attitude.send(&role.step_from(k, &mut inputs)?)?;
    }
    common::wait_for_recorder_exit(&node)
}
