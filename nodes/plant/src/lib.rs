//! The plant process of `adcs run --transport ipc` (binary `adcs-plant`): owns all physics and
//! the scenario timeline through `adcs_runtime::roles::PlantRole`, publishes each step's
//! membership list, sensor frame, rotor telemetry and truth, and integrates under the wheel and
//! dipole commands of the step (lockstep table in `adcs_node_common`).
//!
//! # Hot-plug
//! At every step boundary, after the scenario timeline, the plant applies the `WheelAnnounce`s
//! received since the last boundary (`Join` from a wheel started by `adcs wheel add`, `Leave`
//! from the launcher for `adcs wheel remove`) and the wheels whose process died during the last
//! step (`Lost`), through `PlantRole::apply_live`, and publishes them in the step's membership
//! list like the timeline's changes. Without live commands nothing differs from a run without
//! them (the announcement subscriber stays empty).

use adcs_bus::{BusNode, Publisher, Subscriber};
use adcs_messages::contract::NodeKind;
use adcs_messages::{
    AnnounceAction, DipoleCommand, Membership, ModeState, SensorFrame, Service, Truth,
    WheelAnnounce, WheelCommand, WheelTelemetry,
};
use adcs_node_common::{
    self as common, NodeArgs, NodeError, PLANT, STARTUP_POLICY, barrier, expected_subscribers,
};
use adcs_runtime::roles::{LiveChange, PlantRole};
use adcs_scenario::Scenario;
use adcs_scenario::nodes::spec_from_announce;
use clap::Parser;
use std::collections::BTreeMap;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Command line of `adcs-plant`.
#[derive(Debug, Parser)]
#[command(
    name = "adcs-plant",
    version,
    about = "ADCS plant process (started by `adcs run --transport ipc`)"
)]
pub struct Args {
    #[command(flatten)]
    node: NodeArgs,
    /// Pace the run at this factor of real time (default: as fast as possible).
    #[arg(long)]
    speed: Option<f64>,
}

/// Entry point of `adcs-plant`.
pub fn main() -> ExitCode {
    let args = Args::parse();
    common::exit_code("adcs-plant", run(&args))
}

/// The live change a `WheelAnnounce` asks for (`Join`: the announced table 7 wheel; `Leave`: the
/// node of the announced id).
///
/// # Errors
/// An unknown action, or a join whose hardware or name is refused by
/// `adcs_scenario::nodes::spec_from_announce`.
pub fn live_change(a: &WheelAnnounce, scenario: &Scenario) -> Result<LiveChange, String> {
    match AnnounceAction::try_from(a.action) {
        Ok(AnnounceAction::Join) => spec_from_announce(a, scenario).map(LiveChange::Join),
        Ok(AnnounceAction::Leave) => Ok(LiveChange::Leave(a.wheel_id)),
        Err(_) => Err(format!("unknown announce action {}", a.action)),
    }
}

/// Runs the plant of one run.
///
/// # Errors
/// Bus, model or scenario failures.
pub fn run(args: &Args) -> Result<(), NodeError> {
    if let Some(f) = args.speed
        && !(f.is_finite() && f > 0.0)
    {
        return Err(NodeError::Argument {
            arg: "--speed",
            detail: format!("{f}: expected a factor > 0"),
        });
    }
    let (run, scenario) = common::open(&args.node)?;
    let mut role = PlantRole::new(&scenario)?;
    let node = BusNode::new(&run, PLANT)?;
    // Subscribers first, then publishers, then the barriers (see adcs_node_common).
    let mut dipole = common::input::<DipoleCommand>(&node, NodeKind::Plant, Service::Dipole, None)?;
    // The full mode manager's device requests (thesis ch. 11); a run without `[modes]` does not
    // wait for them.
    let mut modes = if scenario.modes.is_some() {
        Some(common::input::<ModeState>(
            &node,
            NodeKind::Plant,
            Service::Modes,
            None,
        )?)
    } else {
        None
    };
    let mut announce =
        common::input::<WheelAnnounce>(&node, NodeKind::Plant, Service::WheelAnnounce, None)?;
    let mut commands: BTreeMap<u32, Subscriber<'_, WheelCommand>> = BTreeMap::new();
    for id in role.live_wheels() {
        commands.insert(
            id,
            common::input(&node, NodeKind::Plant, Service::WheelCommand, Some(id))?,
        );
    }
    let membership = node.publisher::<Membership>(Service::Membership, None)?;
    let sensors = node.publisher::<SensorFrame>(Service::Sensors, None)?;
    let truth = node.publisher::<Truth>(Service::Truth, None)?;
    let mut telemetry: BTreeMap<u32, Publisher<WheelTelemetry>> = BTreeMap::new();
    for id in role.plant().wheel_ids() {
        telemetry.insert(id, node.publisher(Service::WheelTelemetry, Some(id))?);
    }
    barrier(&membership, Service::Membership, &scenario)?;
    barrier(&sensors, Service::Sensors, &scenario)?;
    barrier(&truth, Service::Truth, &scenario)?;
    for p in telemetry.values() {
        barrier(p, Service::WheelTelemetry, &scenario)?;
    }
    dipole.wait_for_publishers(1, &STARTUP_POLICY)?;
    for c in commands.values() {
        c.wait_for_publishers(1, &STARTUP_POLICY)?;
    }

    let start = Instant::now();
    let dt_s = scenario.simulation.dt_s;
    // Wheel nodes found dead during a step, recorded lost at the next boundary.
    let mut lost: Vec<u32> = Vec::new();
    for k in 0..scenario.steps() {
        let mut events = role.apply_events()?;
        // Hot-plug: the live changes since the last boundary, after the timeline's.
        let mut live: Vec<LiveChange> = lost.drain(..).map(LiveChange::Lost).collect();
        while let Some(a) = announce.receive()? {
            match live_change(&a, &scenario) {
                Ok(c) => live.push(c),
                Err(e) => eprintln!("adcs-plant: step {k}: wheel announcement refused: {e}"),
            }
        }
        if !live.is_empty() {
            let (more, refused) = role.apply_live(&live);
            for r in refused {
                eprintln!("adcs-plant: {r}");
            }
            events.membership.extend(more.membership);
            events.joined.extend(more.joined);
            events.left.extend(more.left);
        }
        for id in &events.left {
            commands.remove(id);
        }
        for spec in &events.joined {
            commands.insert(
                spec.id,
                common::input(&node, NodeKind::Plant, Service::WheelCommand, Some(spec.id))?,
            );
            telemetry.insert(
                spec.id,
                node.publisher(Service::WheelTelemetry, Some(spec.id))?,
            );
        }
        for m in &events.membership {
            membership.send(m)?;
        }
        membership.send(&common::membership_marker(k))?;
        // A joining wheel (started by the launcher on the list just sent) and the recorder must
        // be subscribed before anything of this step is published.
        for spec in &events.joined {
            telemetry[&spec.id].wait_for_subscribers(
                expected_subscribers(Service::WheelTelemetry, &scenario),
                &STARTUP_POLICY,
            )?;
            commands[&spec.id].wait_for_publishers(1, &STARTUP_POLICY)?;
        }
        let (frame, rotors, t) = role.sense()?;
        // The sensor frame last: it is what ads (and the recorder) wake on, so every other
        // message of the step is queued when it arrives (see adcs_node_common, "Wake-ups").
        for r in &rotors {
            match telemetry.get(&r.wheel_id) {
                Some(p) => p.send(r)?,
                None => {
                    return Err(NodeError::Output(format!(
                        "step {k}: no telemetry service for rotor {}",
                        r.wheel_id
                    )));
                }
            }
        }
        truth.send(&t)?;
        sensors.send(&frame)?;
        // The dipole is the causally last input (the mtq sends it after every wheel's status,
        // which each wheel sends after its command, and after ModeState): the one wake-up.
        let d = dipole.wait_for_step(k, &common::step_policy())?;
        let mut cmds = Vec::with_capacity(commands.len());
        for (id, sub) in commands.iter_mut() {
            match common::wait_wheel_step(&node, sub, k, &common::step_policy())? {
                Some(c) => cmds.push(c),
                // The wheel's process died: its rotor is unpowered from this step on.
                None => {
                    eprintln!("adcs-plant: step {k}: wheel {id} lost (its node died)");
                    lost.push(*id);
                }
            }
        }
        for id in &lost {
            commands.remove(id);
        }
        if let Some(sub) = &mut modes {
            let m = sub.wait_for_step(k, &common::step_policy())?;
            role.apply_modes(&m)?;
        }
        role.advance(&cmds, &d)?;
        if let Some(factor) = args.speed {
            let due = Duration::from_secs_f64((k + 1) as f64 * dt_s / factor);
            let elapsed = start.elapsed();
            if due > elapsed {
                std::thread::sleep(due - elapsed);
            }
        }
    }
    common::wait_for_recorder_exit(&node)
}
