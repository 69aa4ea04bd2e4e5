//! The attitude determination process of `adcs run --transport ipc` (binary `adcs-ads`): a thin
//! adapter around `adcs_runtime::roles::AdsRole` (MEKF, target and gains; thesis ch. 8, 10).
//! Inputs of step k: `SensorFrame(k)`, `Truth(k)` with perfect navigation, `ModeState(k−1)` and
//! `DipoleCommand(k−1)`; output `AttitudeBus(k)`.

use adcs_bus::BusNode;
use adcs_messages::contract::NodeKind;
use adcs_messages::{AttitudeBus, DipoleCommand, ModeState, SensorFrame, Service, Truth};
use adcs_node_common::{self as common, ADS, NodeArgs, NodeError, barrier};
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
    // One wake-up per step: the sensor frame is the plant's last message of a step, and the
    // previous step's modes and dipole came before the plant could start it, so the other
    // inputs are read from polled subscribers (see adcs_node_common, "Wake-ups").
    let mut sensors = common::input::<SensorFrame>(&node, NodeKind::Ads, Service::Sensors, None)?;
    let mut modes = common::input::<ModeState>(&node, NodeKind::Ads, Service::Modes, None)?;
    let mut dipole = common::input::<DipoleCommand>(&node, NodeKind::Ads, Service::Dipole, None)?;
    let mut truth = if role.needs_truth() {
        Some(common::input::<Truth>(
            &node,
            NodeKind::Ads,
            Service::Truth,
            None,
        )?)
    } else {
        None
    };
    let attitude = node.publisher::<AttitudeBus>(Service::Attitude, None)?;
    barrier(&attitude, Service::Attitude, &scenario)?;
    let (mut last_modes, mut last_dipole) = (None, None);
    for k in 0..scenario.steps() {
        let frame = sensors.wait_for_step(k, &common::step_policy())?;
        let t = match truth.as_mut() {
            Some(sub) => Some(sub.wait_for_step(k, &common::step_policy())?),
            None => None,
        };
        if k > 0 {
            last_modes = Some(modes.wait_for_step(k - 1, &common::step_policy())?);
            last_dipole = Some(dipole.wait_for_step(k - 1, &common::step_policy())?);
        }
        let bus = role.step(
            k,
            &frame,
            t.as_ref(),
            last_modes.as_ref(),
            last_dipole.as_ref(),
        )?;
        attitude.send(&bus)?;
    }
    common::wait_for_recorder_exit(&node)
}
