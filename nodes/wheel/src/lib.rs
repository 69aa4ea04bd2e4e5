//! The process of one reaction wheel's node in `adcs run --transport ipc` (binary `adcs-wheel
//! --wheel NAME --config JSON`): a thin adapter around `adcs_fsw::wheel::WheelRole`
//! (decentralized PD and distribution law, thesis ch. 9–10). It knows only its own wheel: it
//! reads no scenario, only the configuration the launcher derived for it
//! (`adcs_fsw::wheel::WheelNodeConfig`: axis, limits, law, its steps on the bus and the run's
//! deployment), so it links no physics (`cargo tree -p adcs-node-wheel`). Inputs of step k:
//! `AttitudeBus(k)`, its `WheelTelemetry(k)`, `ModeState(k)`; outputs `WheelCommand(k)` and
//! `WheelStatus(k)`.
//!
//! # Scenario wheels
//! A wheel of the scenario computes the steps of its configuration (from
//! `adcs_scenario::nodes::wheel_node_span`): from 0 (or its `add_wheel` step, when the launcher
//! starts it) up to its `remove_wheel` step, where it leaves the bus gracefully.
//!
//! # Hot-plugged wheels (`adcs wheel add`)
//! A wheel that is not in the scenario has no start step in its configuration: the table 7
//! wheel at rest on the axis the user gave (`adcs_scenario::nodes::live_wheel_spec`). It opens its ports, announces itself
//! (`WheelAnnounce` `Join` with its hardware: axis, spin inertia, limits) and waits for the
//! plant's membership list to report it `Joined` at a step boundary `k₀`; it computes from `k₀`.
//! If the list goes [`JOIN_WINDOW_STEPS`] steps past the announcement without it, the plant
//! refused the join (the plant says why on its stderr) and the wheel fails.
//!
//! # The registry of present wheels (`distribution = "registry"`)
//! A wheel with the `registry` law also reads every wheel's `WheelStatus` (its own included) on
//! a polled subscriber (no wake-ups: the others' status would otherwise wake it once each). The
//! registry of step k is the `(id, axis)` of the statuses of step k−1, in id order, as the
//! in-process engine builds it. No membership bookkeeping is needed to know when that list is
//! complete: the mtq waits for the status of step k−1 of every wheel on the bus before it sends
//! `DipoleCommand(k−1)`, the plant waits for that before it publishes step k, and
//! `ModeState(k)` follows from that, so once this node holds `ModeState(k)` every status of
//! step k−1 is in its queue. A node's first step hears no registry (see
//! `WheelRole::step_with_registry`).
//!
//! # One wake-up per step
//! Only the `ModeState` subscriber wakes the node: it is the causally last input (the plant
//! publishes the membership list and the telemetry of step k before `SensorFrame(k)`, from which
//! `AttitudeBus(k)` and then `ModeState(k)` follow). The other inputs are read from polled
//! subscribers once it has arrived (see `adcs_bus::BusNode::polled_subscriber`).
//!
//! # Live removal (`adcs wheel remove`)
//! Every wheel reads the membership list of each step after its first: a `Left` (or `Lost`) of
//! its own id at step k means the plant took its node off the bus at k (rotor mounted and
//! unpowered); it stops before computing step k and leaves gracefully.

use adcs_bus::BusNode;
use adcs_fsw::node::Node;
use adcs_fsw::wheel::RegistryEntry;
use adcs_fsw::wheel::{WheelNodeConfig, WheelRole};
use adcs_messages::contract::NodeKind;
use adcs_messages::{
    AnnounceAction, Membership, MembershipChange, Service, WheelAnnounce, WheelCommand, WheelStatus,
};
use adcs_node_common::{self as common, BusSource, NodeError, RunArgs, STARTUP_POLICY};
use clap::Parser;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Membership steps that may pass after a join announcement before the join counts as refused:
/// the plant applies an announcement at its first step boundary after it, which can be at most
/// the second list after the last one this node had read when it announced.
pub const JOIN_WINDOW_STEPS: u64 = 3;

/// Command line of `adcs-wheel`.
#[derive(Debug, Parser)]
#[command(
    name = "adcs-wheel",
    version,
    about = "ADCS reaction-wheel node process (started by `adcs run --transport ipc`)"
)]
pub struct Args {
    #[command(flatten)]
    run: RunArgs,
    /// Name of the wheel (names its node on the bus; the configuration's wheel).
    #[arg(long)]
    wheel: String,
    /// The wheel node's configuration, JSON (`adcs_fsw::wheel::WheelNodeConfig`): what this
    /// wheel's computer knows, written by the launcher from the scenario.
    #[arg(long)]
    config: String,
}

/// Entry point of `adcs-wheel`.
pub fn main() -> ExitCode {
    let args = Args::parse();
    common::exit_code("adcs-wheel", run(&args))
}

/// Whether the membership list `changes` takes wheel `id`'s node off the bus.
pub fn removes(changes: &[Membership], id: u32) -> bool {
    changes.iter().any(|c| {
        c.wheel_id == id
            && matches!(
                MembershipChange::try_from(c.change),
                Ok(MembershipChange::Left | MembershipChange::Lost)
            )
    })
}

/// Runs the node of one wheel.
///
/// # Errors
/// A refused configuration, bus or node failures; a refused hot-plug join.
pub fn run(args: &Args) -> Result<(), NodeError> {
    let run = common::open_run(&args.run)?;
    let config = WheelNodeConfig::from_json(&args.config).map_err(NodeError::Config)?;
    if config.wheel.name != args.wheel {
        return Err(NodeError::Argument {
            arg: "--wheel",
            detail: format!(
                "{:?}, but the configuration is wheel {:?}'s",
                args.wheel, config.wheel.name
            ),
        });
    }
    let id = config.wheel.id;
    let mut role = WheelRole::new(&config.wheel).map_err(|e| NodeError::Config(e.to_string()))?;
    let node = BusNode::new(&run, &common::wheel_node_name(&args.wheel))?;
    // First of all ports: it must exist before any status it needs is sent (the other wheels
    // send theirs only after `AttitudeBus`, which waits for this node's attitude subscriber; the
    // plant waits for a joining node's telemetry subscriber).
    let mut statuses = if role.uses_registry() {
        Some(common::input::<WheelStatus>(
            &node,
            NodeKind::Wheel,
            Service::WheelStatus,
            None,
        )?)
    } else {
        None
    };
    let mut registry = Registry::default();
    let mut membership =
        common::input::<Membership>(&node, NodeKind::Wheel, Service::Membership, None)?;
    // The step inputs of the node contract (the statuses of the registry are read above).
    let mut inputs = BusSource::open(&node, WheelRole::KIND, Some(id), |_| true)?;
    let command = node.publisher::<WheelCommand>(Service::WheelCommand, Some(id))?;
    let status = node.publisher::<WheelStatus>(Service::WheelStatus, None)?;
    let (start_step, end_step) = match config.start_step {
        Some(start) => (start, config.end_step),
        None => {
            let announce = node.publisher::<WheelAnnounce>(Service::WheelAnnounce, None)?;
            let k0 = join(
                &mut membership,
                &announce,
                &config,
                statuses.as_mut().map(|s| (s, &mut registry)),
            )?;
            (k0, config.end_step)
        }
    };
    let deployment = config.deployment;
    common::startup_barrier(&command, Service::WheelCommand, &deployment)?;
    common::startup_barrier(&status, Service::WheelStatus, &deployment)?;
    let mut removed = end_step < config.run_steps;
    for k in start_step..end_step {
        // Wake on the causally last input; the others are then queued.
        inputs.wake(k)?;
        if k > start_step {
            let changes = common::read_membership(&mut membership, k, &common::step_policy())?;
            if removes(&changes, id) {
                removed = true;
                break;
            }
        }
        if let Some(sub) = &mut statuses {
            let entries = registry.of_step(sub, k)?;
            inputs.registry.clear();
            inputs.registry.extend_from_slice(entries);
        }
        let (c, s) = role.step_from(k, &mut inputs)?;
        // Command before status: the mtq's dipole then follows every command of the step, so
        // the plant needs to wake on the dipole only.
        command.send(&c)?;
        status.send(&s)?;
    }
    if removed {
        // Off the bus: leave once the plant and the recorder are past our last step.
        common::wait_unsubscribed(&command)
    } else {
        common::wait_for_recorder_exit(&node)
    }
}

/// The statuses of the previous step, read for the `registry` law.
#[derive(Debug, Default)]
pub struct Registry {
    /// Received statuses of steps not yet used (at most the previous and the current step).
    stash: Vec<WheelStatus>,
    /// The registry handed out last, reused.
    entries: Vec<RegistryEntry>,
}

impl Registry {
    /// Keeps what arrived, dropping steps older than `k − 1`.
    fn take(&mut self, received: impl IntoIterator<Item = WheelStatus>, k: u64) {
        self.stash.extend(received);
        self.stash.retain(|m| m.step + 1 >= k);
    }

    /// The registry of step `k` from the statuses in `stash` and those `received` now: the
    /// `(id, axis)` of every status of step `k − 1`, in id order, one per id (a duplicate, as a
    /// restarted node could send, keeps the first). Empty at step 0.
    pub fn entries_of_step(
        &mut self,
        received: impl IntoIterator<Item = WheelStatus>,
        k: u64,
    ) -> &[RegistryEntry] {
        self.take(received, k);
        self.entries.clear();
        self.entries.extend(
            self.stash
                .iter()
                .filter(|m| m.step + 1 == k)
                .map(|m| (m.wheel_id, m.axis_b)),
        );
        self.entries.sort_by_key(|e| e.0);
        self.entries.dedup_by_key(|e| e.0);
        &self.entries
    }

    /// Drains `sub` and returns the registry of step `k` (call it once `ModeState(k)` is in).
    fn of_step(
        &mut self,
        sub: &mut adcs_bus::Subscriber<'_, WheelStatus>,
        k: u64,
    ) -> Result<&[RegistryEntry], NodeError> {
        self.receive_from(sub)?;
        Ok(self.entries_of_step([], k))
    }

    /// Moves every status waiting on `sub` into the stash (no allocation once it has grown).
    fn receive_from(
        &mut self,
        sub: &mut adcs_bus::Subscriber<'_, WheelStatus>,
    ) -> Result<(), NodeError> {
        while let Some(m) = sub.receive()? {
            self.stash.push(m);
        }
        Ok(())
    }
}

/// Announces a hot-plugged wheel and returns the step at which the plant put it on the bus.
/// A `registry` wheel keeps draining the status service meanwhile (the services do not drop
/// samples: a full queue would hold the other wheels back).
fn join(
    membership: &mut adcs_bus::Subscriber<'_, Membership>,
    announce: &adcs_bus::Publisher<WheelAnnounce>,
    config: &WheelNodeConfig,
    mut statuses: Option<(&mut adcs_bus::Subscriber<'_, WheelStatus>, &mut Registry)>,
) -> Result<u64, NodeError> {
    // The plant is the announcement's one subscriber.
    announce.wait_for_subscribers(1, &STARTUP_POLICY)?;
    let mut last_seen = None;
    while let Some(m) = membership.receive()? {
        last_seen = Some(m.step);
    }
    announce.send(&adcs_fsw::wheel::config_announce(
        &config.wheel,
        AnnounceAction::Join,
    ))?;
    let spec = &config.wheel;
    let start = Instant::now();
    let mut first_after = None;
    loop {
        if let Some((sub, registry)) = &mut statuses {
            registry.receive_from(sub)?;
            let newest = registry.stash.iter().map(|m| m.step).max().unwrap_or(0);
            registry.take([], newest);
        }
        match membership.receive()? {
            Some(m) if m.valid & Membership::VALID_MEMBERSHIP != 0 => {
                if m.wheel_id == spec.id
                    && MembershipChange::try_from(m.change) == Ok(MembershipChange::Joined)
                {
                    return Ok(m.step);
                }
            }
            Some(marker) => {
                let base = *first_after.get_or_insert(last_seen.unwrap_or(marker.step));
                if marker.step >= base + JOIN_WINDOW_STEPS {
                    return Err(NodeError::Output(format!(
                        "the plant did not take wheel {:?} (id {}) on the bus (refused: see the \
                         plant's message)",
                        spec.name, spec.id
                    )));
                }
            }
            None => {
                if start.elapsed() > STARTUP_POLICY.timeout {
                    return Err(NodeError::Output(format!(
                        "no membership list within {} s of the join announcement",
                        STARTUP_POLICY.timeout.as_secs()
                    )));
                }
                std::thread::sleep(Duration::from_millis(1));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn removals_are_found() {
        let m = |id, change: MembershipChange| Membership {
            wheel_id: id,
            change: change.into(),
            valid: Membership::VALID_MEMBERSHIP,
            ..Membership::default()
        };
        assert!(removes(&[m(2, MembershipChange::Left)], 2));
        assert!(removes(&[m(2, MembershipChange::Lost)], 2));
        assert!(!removes(&[m(2, MembershipChange::Joined)], 2));
        assert!(!removes(&[m(3, MembershipChange::Left)], 2));
    }

    #[test]
    fn the_registry_is_the_previous_steps_statuses_in_id_order() {
        let st = |step, id, x: f64| WheelStatus {
            step,
            wheel_id: id,
            valid: WheelStatus::VALID_MOMENTUM,
            axis_b: [x, 0.0, 1.0],
            ..WheelStatus::default()
        };
        let mut r = Registry::default();
        assert!(r.entries_of_step([], 0).is_empty());
        // Step 1: the statuses of step 0 arrived out of id order, one wheel already sent step 1.
        let got = r.entries_of_step([st(0, 4, 0.4), st(0, 2, 0.2), st(1, 4, 0.4)], 1);
        assert_eq!(got, [(2, [0.2, 0.0, 1.0]), (4, [0.4, 0.0, 1.0])]);
        // Step 2: the early status of step 1 was kept; a duplicate id counts once; a late
        // status of step 0 is dropped.
        let got = r
            .entries_of_step([st(1, 2, 0.2), st(1, 2, 9.0), st(0, 7, 0.7)], 2)
            .to_vec();
        assert_eq!(got, [(2, [0.2, 0.0, 1.0]), (4, [0.4, 0.0, 1.0])]);
        // Step 3: nobody sent step 2 (every wheel left): an empty registry, nothing stale.
        assert!(r.entries_of_step([], 3).is_empty());
    }
}
