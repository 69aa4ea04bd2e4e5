//! The node contract as data: which bus services each kind of node reads (and at which step),
//! which input wakes it, and what it publishes.
//!
//! This table is the one statement of the attitude bus's topology. From it come:
//! - the causal order of a step ([`causal_order`]), which the in-process engine follows;
//! - the subscriber counts a publisher waits for at start-up ([`startup_subscribers`]), which
//!   every node process's barrier uses;
//! - which input of a node process is woken and which is polled ([`NodeSpec::input`]);
//! - the recorded inputs and outputs a replay of a node needs ([`NodeSpec::recorded_inputs`]).
//!
//! A node of step `k` reads the inputs of step `k` ([`Lag::Same`]) or of step `k − 1`
//! ([`Lag::Previous`]). The plant reads the commands of step `k − 1` to integrate to `k`, so
//! within a step the dependencies run one way, plant → ads → modes → wheels → mtq
//! (thesis ch. 9, fig. 45; the full order, with the timeline, in `adcs_runtime::engine`).

use crate::Service;

/// A kind of node on the attitude bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum NodeKind {
    /// The simulated spacecraft and its environment (owns the timeline and membership).
    Plant,
    /// Attitude determination: the MEKF, the reference and the gains.
    Ads,
    /// The mode manager (thesis ch. 11).
    Modes,
    /// One reaction wheel's decentralized controller (one node per wheel).
    Wheel,
    /// The magnetorquer node: detumbling and desaturation.
    Mtq,
    /// The recorder: reads everything, publishes nothing on the lockstep services.
    Recorder,
    /// The launcher of a multi-process run: follows the membership list to start joining wheels.
    Launcher,
}

/// Which step of an input a node reads at step `k`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lag {
    /// Step `k`: the input is computed earlier in the same step.
    Same,
    /// Step `k − 1` (absent at the node's first step).
    Previous,
}

/// When a node reads an input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum When {
    /// Always.
    Always,
    /// With perfect navigation only (the ads reads the truth).
    PerfectNavigation,
    /// With the `registry` distribution law only (the wheel reads every wheel's status).
    RegistryLaw,
    /// With the full mode manager (`[modes]`) only (the plant applies its device requests).
    ModeManager,
}

/// Which wheels' samples a node reads from a per-wheel (or per-wheel-keyed) service.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wheels {
    /// The service is not about wheels.
    None,
    /// Only its own wheel's (a wheel node).
    Own,
    /// Every wheel on the bus, in id order.
    All,
}

/// One input of a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Input {
    /// The service read.
    pub service: Service,
    /// Which step of it.
    pub lag: Lag,
    /// Whether its arrival wakes the node (its causally last input of the step); the others are
    /// polled once it has arrived.
    pub wakes: bool,
    /// When the node reads it.
    pub when: When,
    /// Which wheels' samples.
    pub wheels: Wheels,
    /// Whether the publisher's start-up barrier waits for this subscriber. Not needed when the
    /// node cannot miss the first sample it uses: it reads it from its second step on (a wheel's
    /// membership list, the registry), or it subscribes before it publishes what the sample
    /// causally follows (the plant's `ModeState`).
    pub barrier: bool,
}

const fn input(service: Service, lag: Lag, wakes: bool) -> Input {
    Input {
        service,
        lag,
        wakes,
        when: When::Always,
        wheels: Wheels::None,
        barrier: true,
    }
}

const fn when(mut i: Input, when: When) -> Input {
    i.when = when;
    i
}

const fn wheels(mut i: Input, wheels: Wheels) -> Input {
    i.wheels = wheels;
    i
}

const fn no_barrier(mut i: Input) -> Input {
    i.barrier = false;
    i
}

/// The contract of one kind of node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NodeSpec {
    /// The kind.
    pub kind: NodeKind,
    /// What it reads, in the order it reads them.
    pub inputs: &'static [Input],
    /// What it publishes on the lockstep services, in publication order.
    pub outputs: &'static [Service],
}

use Lag::{Previous, Same};
use Service as S;

/// The plant: the commands of step `k − 1` (woken by the dipole, which the mtq sends after every
/// wheel status, so every command is in), then it publishes step `k`.
const PLANT: NodeSpec = NodeSpec {
    kind: NodeKind::Plant,
    inputs: &[
        input(S::Dipole, Previous, true),
        wheels(input(S::WheelCommand, Previous, false), Wheels::All),
        no_barrier(when(input(S::Modes, Previous, false), When::ModeManager)),
        // Hot-plug announcements, polled at each step boundary (outside the lockstep: nobody
        // publishes them at a given step).
        no_barrier(input(S::WheelAnnounce, Previous, false)),
    ],
    outputs: &[S::Membership, S::WheelTelemetry, S::Truth, S::Sensors],
};

const ADS: NodeSpec = NodeSpec {
    kind: NodeKind::Ads,
    inputs: &[
        input(S::Sensors, Same, true),
        when(input(S::Truth, Same, false), When::PerfectNavigation),
        input(S::Modes, Previous, false),
        input(S::Dipole, Previous, false),
    ],
    outputs: &[S::Attitude],
};

const MODES: NodeSpec = NodeSpec {
    kind: NodeKind::Modes,
    inputs: &[
        input(S::Attitude, Same, true),
        input(S::Sensors, Same, false),
    ],
    outputs: &[S::Modes],
};

const WHEEL: NodeSpec = NodeSpec {
    kind: NodeKind::Wheel,
    inputs: &[
        input(S::Modes, Same, true),
        no_barrier(input(S::Membership, Same, false)),
        input(S::Attitude, Same, false),
        wheels(input(S::WheelTelemetry, Same, false), Wheels::Own),
        no_barrier(when(
            wheels(input(S::WheelStatus, Previous, false), Wheels::All),
            When::RegistryLaw,
        )),
    ],
    outputs: &[S::WheelCommand, S::WheelStatus],
};

const MTQ: NodeSpec = NodeSpec {
    kind: NodeKind::Mtq,
    inputs: &[
        input(S::Modes, Same, true),
        input(S::Membership, Same, false),
        input(S::Sensors, Same, false),
        input(S::Attitude, Same, false),
        wheels(input(S::WheelStatus, Same, true), Wheels::All),
    ],
    outputs: &[S::Dipole],
};

/// The recorder reads every lockstep output of a step; woken by the membership list (the first
/// thing the plant publishes) and the dipole (the last thing of the step).
const RECORDER: NodeSpec = NodeSpec {
    kind: NodeKind::Recorder,
    inputs: &[
        input(S::Membership, Same, true),
        input(S::Sensors, Same, false),
        input(S::Truth, Same, false),
        input(S::Attitude, Same, false),
        input(S::Modes, Same, false),
        wheels(input(S::WheelStatus, Same, false), Wheels::All),
        input(S::Dipole, Same, true),
        wheels(input(S::WheelTelemetry, Same, false), Wheels::All),
        wheels(input(S::WheelCommand, Same, false), Wheels::All),
    ],
    outputs: &[],
};

const LAUNCHER: NodeSpec = NodeSpec {
    kind: NodeKind::Launcher,
    inputs: &[input(S::Membership, Same, true)],
    outputs: &[],
};

/// Every kind of node, in the order of [`NodeKind`].
pub const NODES: &[NodeSpec] = &[PLANT, ADS, MODES, WHEEL, MTQ, RECORDER, LAUNCHER];

/// The contract of `kind`.
pub fn spec(kind: NodeKind) -> &'static NodeSpec {
    // NODES lists every kind, in the enum's order (a unit test checks it).
    &NODES[kind as usize]
}

/// What a run puts on the bus: how many wheel nodes and which options change the inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Deployment {
    /// Wheel nodes on the bus at step 0.
    pub wheels: usize,
    /// Wheel nodes with the `registry` distribution law at step 0.
    pub registry_wheels: usize,
    /// Perfect navigation (the ads reads the truth).
    pub perfect_navigation: bool,
    /// The full mode manager (`[modes]`).
    pub mode_manager: bool,
}

impl Deployment {
    /// Whether a node of this deployment reads `input`, and how many such nodes of `kind` there
    /// are.
    fn readers(&self, kind: NodeKind, input: &Input) -> usize {
        let instances = match kind {
            NodeKind::Wheel => match input.when {
                When::RegistryLaw => self.registry_wheels,
                _ => self.wheels,
            },
            _ => 1,
        };
        let reads = match input.when {
            When::Always | When::RegistryLaw => true,
            When::PerfectNavigation => self.perfect_navigation,
            When::ModeManager => self.mode_manager,
        };
        if reads { instances } else { 0 }
    }
}

impl NodeSpec {
    /// The input of this node on `service`, if it reads it.
    pub fn input(&self, service: Service) -> Option<&'static Input> {
        // `self` is one of the 'static NODES rows.
        spec(self.kind).inputs.iter().find(|i| i.service == service)
    }

    /// Whether this node publishes on `service`.
    pub fn publishes(&self, service: Service) -> bool {
        self.outputs.contains(&service)
    }

    /// The inputs a replay of this node needs at a step, under `deployment`'s options.
    pub fn recorded_inputs(&self, deployment: &Deployment) -> impl Iterator<Item = &'static Input> {
        let d = *deployment;
        let kind = self.kind;
        spec(kind)
            .inputs
            .iter()
            .filter(move |i| i.service != Service::Membership && d.readers(kind, i) > 0)
    }
}

/// The channel of a recording (`run.mcap`) that holds `service`'s messages, for the services that
/// are not per wheel (a wheel's are `/wheel/ID/telemetry`, `/wheel/ID/command`,
/// `/wheel/ID/status`); `None` for the hot-plug announcements, which are not recorded.
pub fn recorded_topic(service: Service) -> Option<&'static str> {
    Some(match service {
        Service::Sensors => "/sensors",
        Service::Attitude => "/attitude",
        Service::Modes => "/modes",
        Service::Dipole => "/dipole",
        Service::Truth => "/truth",
        Service::Membership => "/membership",
        Service::WheelTelemetry
        | Service::WheelCommand
        | Service::WheelStatus
        | Service::WheelAnnounce => return None,
    })
}

/// Subscribers a publisher of `service` waits for before its first sample: every node instance
/// of `deployment` that reads it with a barrier (for a per-wheel service, the readers of one
/// wheel's service).
pub fn startup_subscribers(service: Service, deployment: &Deployment) -> usize {
    NODES
        .iter()
        .flat_map(|n| n.inputs.iter().map(move |i| (n.kind, i)))
        .filter(|(_, i)| i.service == service && i.barrier)
        .map(|(kind, i)| match (kind, i.wheels) {
            // One wheel's own service has one reader of its kind.
            (NodeKind::Wheel, Wheels::Own) => 1,
            _ => deployment.readers(kind, i),
        })
        .sum()
}

/// The order in which the nodes compute a step: a topological order of the same-step
/// dependencies (an input of [`Lag::Same`] is computed before its reader), ties broken by
/// [`NodeKind`] order. Only the nodes that compute (not the recorder or the launcher).
///
/// # Panics
/// Never with [`NODES`] (a unit test checks it is acyclic).
pub fn causal_order() -> Vec<NodeKind> {
    let computing: Vec<&NodeSpec> = NODES.iter().filter(|n| !n.outputs.is_empty()).collect();
    let producer = |s: Service| computing.iter().find(|n| n.publishes(s)).map(|n| n.kind);
    let mut order: Vec<NodeKind> = Vec::new();
    while order.len() < computing.len() {
        let next = computing
            .iter()
            .filter(|n| !order.contains(&n.kind))
            .find(|n| {
                n.inputs
                    .iter()
                    .filter(|i| i.lag == Same)
                    .all(|i| producer(i.service).is_none_or(|p| p == n.kind || order.contains(&p)))
            })
            .expect("the node contract has a same-step cycle");
        order.push(next.kind);
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SERVICES;

    #[test]
    fn the_table_lists_every_kind_in_order() {
        for (i, n) in NODES.iter().enumerate() {
            assert_eq!(n.kind as usize, i, "{:?}", n.kind);
        }
    }

    #[test]
    fn the_causal_order_is_the_thesis_chain() {
        // Fig. 45: sensors → determination → modes → wheels → magnetorquers (→ plant).
        assert_eq!(
            causal_order(),
            [
                NodeKind::Plant,
                NodeKind::Ads,
                NodeKind::Modes,
                NodeKind::Wheel,
                NodeKind::Mtq
            ]
        );
    }

    #[test]
    fn every_service_has_one_producer_and_a_reader() {
        for s in SERVICES {
            let producers = NODES.iter().filter(|n| n.publishes(s.service)).count();
            let readers = NODES
                .iter()
                .filter(|n| n.input(s.service).is_some())
                .count();
            if s.service == Service::WheelAnnounce {
                // Hot-plug announcements: read by the plant outside the lockstep.
                continue;
            }
            assert_eq!(producers, 1, "{:?}", s.service);
            assert!(readers >= 1, "{:?}", s.service);
        }
        // Exactly one waking input per node, but the recorder and the mtq (woken twice: first and
        // last input of the step).
        for n in NODES {
            let woken = n.inputs.iter().filter(|i| i.wakes).count();
            let expected = if matches!(n.kind, NodeKind::Recorder | NodeKind::Mtq) {
                2
            } else {
                1
            };
            assert_eq!(woken, expected, "{:?}", n.kind);
        }
    }

    #[test]
    fn startup_barriers_count_the_readers_of_the_deployment() {
        let four = Deployment {
            wheels: 4,
            ..Deployment::default()
        };
        // ads, modes, mtq, recorder.
        assert_eq!(startup_subscribers(Service::Sensors, &four), 4);
        // modes, mtq, recorder and the four wheels.
        assert_eq!(startup_subscribers(Service::Attitude, &four), 7);
        assert_eq!(startup_subscribers(Service::Truth, &four), 1);
        let perfect = Deployment {
            perfect_navigation: true,
            ..four
        };
        assert_eq!(startup_subscribers(Service::Truth, &perfect), 2);
        // One wheel's telemetry: its wheel and the recorder.
        assert_eq!(startup_subscribers(Service::WheelTelemetry, &four), 2);
        // Every count fits the service table's limits, with the largest deployment.
        let most = Deployment {
            wheels: crate::MAX_WHEELS,
            registry_wheels: crate::MAX_WHEELS,
            perfect_navigation: true,
            mode_manager: true,
        };
        for s in SERVICES {
            assert!(startup_subscribers(s.service, &most) <= s.limits.max_subscribers);
        }
    }
}
