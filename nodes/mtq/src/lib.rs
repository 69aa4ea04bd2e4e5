//! The magnetorquer process of `adcs run --transport ipc` (binary `adcs-mtq`): a thin adapter
//! around `adcs_runtime::roles::MtqRole` (detumbling and desaturation, thesis ch. 10). Inputs of
//! step k: the membership list (to know the wheel nodes on the bus), `SensorFrame(k)`,
//! `AttitudeBus(k)`, `ModeState(k)` and the `WheelStatus(k)` of every wheel node, in id order;
//! output `DipoleCommand(k)`. A wheel node whose process died is dropped from the wheels it waits
//! for (see "Dead wheels" in `adcs_node_common`).

use adcs_bus::BusNode;
use adcs_fsw::node::Node;
use adcs_messages::contract::NodeKind;
use adcs_messages::{DipoleCommand, Membership, MembershipChange, Service, WheelStatus};
use adcs_node_common::{
    self as common, BusSource, MTQ, NodeArgs, NodeError, StatusCollector, barrier,
};
use adcs_runtime::roles::MtqRole;
use clap::Parser;
use std::collections::{BTreeMap, BTreeSet};
use std::process::ExitCode;

/// Command line of `adcs-mtq`.
#[derive(Debug, Parser)]
#[command(
    name = "adcs-mtq",
    version,
    about = "ADCS magnetorquer process (started by `adcs run --transport ipc`)"
)]
pub struct Args {
    #[command(flatten)]
    node: NodeArgs,
}

/// Entry point of `adcs-mtq`.
pub fn main() -> ExitCode {
    let args = Args::parse();
    common::exit_code("adcs-mtq", run(&args))
}

/// Applies a membership list to the set of wheel nodes on the bus (`joined` adds, `left` and
/// `lost` remove; `failed` keeps the node: its rotor failed, not its computer).
pub fn apply_membership(nodes: &mut BTreeSet<u32>, changes: &[Membership]) {
    for c in changes {
        match MembershipChange::try_from(c.change) {
            Ok(MembershipChange::Joined) => {
                nodes.insert(c.wheel_id);
            }
            Ok(MembershipChange::Left | MembershipChange::Lost) => {
                nodes.remove(&c.wheel_id);
            }
            _ => {}
        }
    }
}

/// Runs the magnetorquer node of one run.
///
/// # Errors
/// Bus, node or scenario failures.
pub fn run(args: &Args) -> Result<(), NodeError> {
    let (run, scenario) = common::open(&args.node)?;
    let mut role = MtqRole::new(&scenario)?;
    let node = BusNode::new(&run, MTQ)?;
    // Woken by ModeState and the wheels' status only: the membership list, the sensor frame and
    // the attitude of a step come before its ModeState (see adcs_node_common, "Wake-ups").
    let mut membership =
        common::input::<Membership>(&node, NodeKind::Mtq, Service::Membership, None)?;
    let mut status =
        common::input::<WheelStatus>(&node, NodeKind::Mtq, Service::WheelStatus, None)?;
    let mut inputs = BusSource::open(&node, MtqRole::KIND, None, |_| true)?;
    let dipole = node.publisher::<DipoleCommand>(Service::Dipole, None)?;
    barrier(&dipole, Service::Dipole, &scenario)?;
    let mut nodes: BTreeSet<u32> = scenario.devices.wheels.iter().map(|w| w.id).collect();
    // Names of the wheel nodes, to tell a dead one (scenario wheels, then every joined one).
    let mut names: BTreeMap<u32, String> = scenario
        .devices
        .wheels
        .iter()
        .map(|w| (w.id, w.name.clone()))
        .collect();
    let mut collector = StatusCollector::default();
    for k in 0..scenario.steps() {
        inputs.wake(k)?;
        let changes = common::read_membership(&mut membership, k, &common::step_policy())?;
        for c in &changes {
            if let Ok(name) = c.name_str() {
                names.entry(c.wheel_id).or_insert_with(|| name.to_string());
            }
        }
        apply_membership(&mut nodes, &changes);
        let ids: Vec<u32> = nodes.iter().copied().collect();
        let mut gone = |id: u32| names.get(&id).is_some_and(|n| common::wheel_gone(&node, n));
        let (wheels, dead) =
            collector.collect_live(&mut status, k, &ids, &common::step_policy(), &mut gone)?;
        // A dead wheel's node is off the bus from now on (the plant records it lost).
        for id in dead {
            nodes.remove(&id);
        }
        inputs.statuses = wheels;
        dipole.send(&role.step_from(k, &mut inputs)?)?;
    }
    common::wait_for_recorder_exit(&node)
}
