//! The node lifecycle log: which node started, stopped or was lost at which step, the same for
//! both transports.
//!
//! # Why derived, not reported
//! Over `ipc` the launcher sees a process start or end at a wall-clock instant that falls
//! between steps at random; recording that instant would make two runs of one scenario differ.
//! So the log is derived from what the lockstep already fixes, at step boundaries:
//! - every node present at the start (plant, ads, modes, mtq, recorder and the initial wheels)
//!   starts at step 0: the lockstep cannot pass step 0 without all of them;
//! - a wheel node starts at the step its `Joined` membership record took effect, stops at its
//!   `Left` and is lost at its `Lost` (a killed or hung process, detected by the plant's
//!   watchdog); a `Failed` wheel's node still runs (its rotor failed), so it is no node event;
//! - at the end of the recording every node still running stops at the last step;
//! - a non-wheel node lost over `ipc` ends the run: the recorder notes it with [`NodeLog::lost`]
//!   at the step it was waiting for when the bus names the dead node; when the loss reaches it
//!   second-hand (the first node to notice cleans the dead one up and stops, and the others
//!   follow) it cannot tell who failed, and [`NodeLog::abandon`] writes no orderly stops: the
//!   launcher's error names the node.
//!
//! The records go to the recording's `/nodes` channel beside `/membership`.

use crate::engine::StepMessages;
use adcs_messages::{Membership, MembershipChange};
use serde::Serialize;

/// What happened to a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NodeEventKind {
    /// The node is on the bus from this step.
    Started,
    /// The node left in an orderly way after this step.
    Stopped,
    /// The node vanished (killed, crashed or hung) at this step.
    Lost,
}

/// One entry of the lifecycle log.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct NodeEvent {
    /// Step at which the change took effect.
    pub step: u64,
    /// Node name as on the bus (`plant`, `ads`, `modes`, `mtq`, `recorder`, `wheel-<name>`).
    pub node: String,
    /// What happened.
    pub event: NodeEventKind,
}

/// The fixed nodes of every run, in the order they are logged.
pub const FIXED_NODES: [&str; 5] = ["plant", "ads", "modes", "mtq", "recorder"];

/// The bus name of a wheel's node (`adcs_node_common::wheel_node_name` uses the same form).
pub fn wheel_node(name: &str) -> String {
    format!("wheel-{name}")
}

/// Derives the lifecycle log from the steps a recorder sees.
#[derive(Debug, Default)]
pub struct NodeLog {
    /// The wheel nodes of the scenario's initial wheel set, started with the fixed nodes.
    initial_wheels: Vec<String>,
    /// Nodes on the bus now, in the order they started.
    running: Vec<String>,
    /// Last step seen.
    last_step: Option<u64>,
}

impl NodeLog {
    /// A log with nothing seen yet, for a run whose initial wheels are named `initial_wheels`
    /// (scenario order).
    pub fn new(initial_wheels: &[String]) -> Self {
        Self {
            initial_wheels: initial_wheels.iter().map(|n| wheel_node(n)).collect(),
            ..Self::default()
        }
    }

    /// The events of one step, in a fixed order: at step 0 the fixed nodes, then the wheels'
    /// membership records in the order the plant published them.
    pub fn on_step(&mut self, m: &StepMessages<'_>) -> Vec<NodeEvent> {
        let mut out = Vec::new();
        if self.last_step.is_none() {
            let initial = FIXED_NODES.iter().map(|n| n.to_string());
            for node in initial.chain(self.initial_wheels.clone()) {
                out.push(NodeEvent {
                    step: m.step,
                    node: node.clone(),
                    event: NodeEventKind::Started,
                });
                self.running.push(node);
            }
        }
        self.last_step = Some(m.step);
        for change in m.membership {
            if let Some(e) = self.on_membership(change) {
                out.push(e);
            }
        }
        out
    }

    fn on_membership(&mut self, m: &Membership) -> Option<NodeEvent> {
        let name = m.name_str().ok()?;
        let node = wheel_node(name);
        let event = match MembershipChange::try_from(m.change).ok()? {
            MembershipChange::Joined => {
                if self.running.contains(&node) {
                    return None;
                }
                self.running.push(node.clone());
                NodeEventKind::Started
            }
            MembershipChange::Left | MembershipChange::Lost => {
                let i = self.running.iter().position(|n| *n == node)?;
                self.running.remove(i);
                if MembershipChange::try_from(m.change).ok()? == MembershipChange::Left {
                    NodeEventKind::Stopped
                } else {
                    NodeEventKind::Lost
                }
            }
            MembershipChange::Failed => return None,
        };
        Some(NodeEvent {
            step: m.step,
            node,
            event,
        })
    }

    /// A node (not a wheel: those go through the membership) vanished while the recorder waited
    /// for `step`.
    pub fn lost(&mut self, step: u64, node: &str) -> Option<NodeEvent> {
        let i = self.running.iter().position(|n| n == node)?;
        self.running.remove(i);
        Some(NodeEvent {
            step,
            node: node.to_string(),
            event: NodeEventKind::Lost,
        })
    }

    /// The run ended on a failure the recorder cannot attribute (a node vanished and the others
    /// stopped in a cascade): no node is said to have stopped in an orderly way; the launcher's
    /// error names the node that failed.
    pub fn abandon(&mut self) {
        self.running.clear();
    }

    /// The end of the recording: every node still running stops at the last step seen.
    pub fn finish(&mut self) -> Vec<NodeEvent> {
        let Some(step) = self.last_step else {
            return Vec::new();
        };
        self.running
            .drain(..)
            .map(|node| NodeEvent {
                step,
                node,
                event: NodeEventKind::Stopped,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use adcs_messages::{AttitudeBus, DipoleCommand, ModeState, SensorFrame, Truth, encode_name};

    fn membership(step: u64, name: &str, change: MembershipChange) -> Membership {
        Membership {
            step,
            wheel_id: 1,
            change: change as u32,
            name: encode_name(name).unwrap(),
            valid: Membership::VALID_MEMBERSHIP,
            ..Default::default()
        }
    }

    fn step(log: &mut NodeLog, k: u64, membership: &[Membership]) -> Vec<NodeEvent> {
        let (s, t, a, mo, d) = (
            SensorFrame::default(),
            Truth::default(),
            AttitudeBus::default(),
            ModeState::default(),
            DipoleCommand::default(),
        );
        log.on_step(&StepMessages {
            step: k,
            sensors: &s,
            truth: &t,
            attitude: &a,
            modes: &mo,
            wheel_telemetry: &[],
            wheel_commands: &[],
            wheel_status: &[],
            dipole: &d,
            membership,
        })
    }

    fn short(events: &[NodeEvent]) -> Vec<(u64, &str, NodeEventKind)> {
        events
            .iter()
            .map(|e| (e.step, e.node.as_str(), e.event))
            .collect()
    }

    #[test]
    fn every_node_starts_once_and_stops_or_is_lost_once() {
        use MembershipChange::{Failed, Joined, Left};
        use NodeEventKind::{Lost, Started, Stopped};
        let mut log = NodeLog::new(&["rw1".to_string()]);
        // The initial wheels start with the fixed nodes; a Joined record of one is no second
        // start.
        let first = step(&mut log, 0, &[membership(0, "rw1", Joined)]);
        assert_eq!(
            short(&first),
            [
                (0, "plant", Started),
                (0, "ads", Started),
                (0, "modes", Started),
                (0, "mtq", Started),
                (0, "recorder", Started),
                (0, "wheel-rw1", Started),
            ]
        );
        assert!(step(&mut log, 1, &[]).is_empty());
        let later = step(
            &mut log,
            7,
            &[
                membership(7, "rw1", Failed),
                membership(7, "rw2", Joined),
                membership(7, "rw1", MembershipChange::Lost),
            ],
        );
        assert_eq!(
            short(&later),
            [(7, "wheel-rw2", Started), (7, "wheel-rw1", Lost)]
        );
        // A second loss of the same node is not a second event.
        assert_eq!(log.lost(8, "mtq").map(|e| e.event), Some(Lost));
        assert_eq!(log.lost(8, "mtq"), None);
        step(&mut log, 9, &[membership(9, "rw2", Left)]);
        assert_eq!(
            short(&log.finish()),
            [
                (9, "plant", Stopped),
                (9, "ads", Stopped),
                (9, "modes", Stopped),
                (9, "recorder", Stopped),
            ]
        );
        assert!(log.finish().is_empty());
    }

    #[test]
    fn an_abandoned_log_claims_no_orderly_stop() {
        let mut log = NodeLog::new(&[]);
        assert_eq!(step(&mut log, 0, &[]).len(), FIXED_NODES.len());
        log.abandon();
        assert!(log.finish().is_empty());
    }
}
