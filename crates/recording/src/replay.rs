//! Recordings read back, and one node replayed from them bit for bit (`adcs replay`).
//!
//! # What is checked
//! A recording ([`crate::Recorder`]) holds every bus message of every step, and the
//! scenario text it ran (metadata `scenario_toml`, with the effective `seed`). [`replay`] rebuilds
//! one flight-software node from that scenario with the same role code the engine and the node
//! processes run ([`adcs_runtime::roles`]), feeds it the recorded inputs of each step in the causal order
//! of [`adcs_runtime::engine`], and compares each output with the recorded one field by field, `f64`s by
//! their bits. The first difference is reported with its step, channel, field and both values.
//!
//! | node | inputs of step `k` | outputs compared |
//! |---|---|---|
//! | `ads` | `/sensors`(k), `/truth`(k) (perfect navigation only), `/modes`(k−1), `/dipole`(k−1) | `/attitude`(k) |
//! | `modes` | `/sensors`(k), `/attitude`(k) | `/modes`(k) |
//! | `wheel:NAME` | `/attitude`(k), `/wheel/ID/telemetry`(k), `/modes`(k), every `/wheel/*/status`(k−1) (registry) | `/wheel/ID/command`(k), `/wheel/ID/status`(k) |
//! | `mtq` | `/sensors`(k), `/attitude`(k), every `/wheel/*/status`(k) in id order, `/modes`(k) | `/dipole`(k) |
//!
//! Nodes with internal state (the MEKF of `ads`, the wheel's momentum manager, the mode
//! machines) are replayed from the first step of the recording (a wheel from the first step its
//! node was on the bus), so their state is rebuilt exactly.
//!
//! # Encodings read
//! Bus messages are ROS 2 CDR ([`adcs_messages::cdr`]): decoding is a length-checked copy into
//! the message struct, exact by construction, after checking the channel's layout hash against
//! the struct's. Recordings made before CDR hold JSON bus messages; they are still read (below).
//! Either way a message becomes a `serde_json::Value` of its fields ([`message_value`]), which
//! the comparisons below walk.
//!
//! # Why JSON is exact
//! `serde_json` writes an `f64` in the shortest form that parses back to the same bits (ryu), and
//! this crate enables its `float_roundtrip` feature so that parsing is correctly rounded (without
//! it about 40 % of random `f64`s come back one ulp off; measured with 10⁷ values). A test below
//! checks the round trip on values of every magnitude. Non-finite values are written as `null`:
//! such an input cannot be replayed and is reported as such.
//!
//! # Limitations
//! - A recording whose bus messages were written every n-th step (`[recording] bus_period_s`,
//!   the default of runs longer than [`adcs_scenario::recording::LONG_RUN_S`]) cannot be replayed: the
//!   nodes' state needs every step. [`replay`] refuses it, saying so.
//! - A recording cut short (killed recorder) is replayed up to the last step whose inputs and
//!   outputs are all present.
//! - The wheel registry is read from the recorded statuses of step k−1, as the in-process engine
//!   passes it.

use crate::format::{META_SCENARIO, META_SCENARIO_TOML, META_SEED};
use adcs_fsw::node::{Node, StepSource};
use adcs_fsw::wheel::RegistryEntry;
use adcs_messages::contract::{self, Lag, NodeKind};
use adcs_messages::{
    AttitudeBus, BusMessage, CdrMessage, DipoleCommand, Membership, MembershipChange, ModeState,
    SensorFrame, Truth, WheelAnnounce, WheelCommand, WheelStatus, WheelTelemetry,
};
use adcs_runtime::roles::{AdsRole, ModesRole, MtqRole, WheelRole};
use adcs_scenario::Scenario;
use adcs_scenario::nodes;
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// One channel of a recording.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TopicInfo {
    /// Schema name (e.g. `adcs/msg/AttitudeBus`; `adcs::AttitudeBus::v1` in older recordings).
    pub schema: String,
    /// Schema encoding (`jsonschema`).
    pub schema_encoding: String,
    /// Message encoding (`json`).
    pub message_encoding: String,
    /// Messages read.
    pub count: u64,
}

/// A recording read back: metadata, channels and every message, in file order.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    /// The `run` metadata record (scenario, seed, scenario text, version).
    pub metadata: BTreeMap<String, String>,
    /// Channels by topic.
    pub topics: BTreeMap<String, TopicInfo>,
    /// `(topic, log time in Unix ns, message)` in file order.
    pub messages: Vec<(String, u64, Value)>,
    /// Why reading stopped before the end of the file (a recording cut short), if it did.
    pub truncated: Option<String>,
}

impl Recording {
    /// Reads an MCAP recording with [`crate::mcap_read`] (every CRC checked). A file cut short
    /// is read up to its last complete chunk and the reason is kept in
    /// [`Recording::truncated`].
    ///
    /// # Errors
    /// The file cannot be read, is not MCAP, is damaged (the error names the byte range), or a
    /// message does not decode.
    pub fn read(path: &Path) -> Result<Self, String> {
        Self::read_filtered(path, &|_| true)
    }

    /// [`Recording::read`], keeping (parsing) only the messages of the topics `keep` accepts;
    /// every channel is still listed and counted. Long recordings hold millions of messages:
    /// read only what is needed (or stream them with [`for_each_message`]).
    ///
    /// # Errors
    /// As [`Recording::read`].
    pub fn read_filtered(path: &Path, keep: &dyn Fn(&str) -> bool) -> Result<Self, String> {
        let mut messages = Vec::new();
        let (metadata, topics, truncated) =
            for_each_message(path, keep, &mut |topic, log_time, value| {
                messages.push((topic.to_string(), log_time, value));
                Ok(())
            })?;
        Ok(Recording {
            metadata,
            topics,
            messages,
            truncated,
        })
    }

    /// The scenario the run used: the recorded text with the recorded seed, or `over` (file name,
    /// text) with the recorded seed.
    ///
    /// # Errors
    /// The recording has no scenario text (made before it was recorded), or it does not parse.
    pub fn scenario(&self, over: Option<(&str, &str)>) -> Result<Scenario, String> {
        let label = self
            .metadata
            .get(META_SCENARIO)
            .map_or("recorded scenario", String::as_str);
        let (file, text) = match over {
            Some(o) => o,
            None => (
                label,
                self.metadata
                    .get(META_SCENARIO_TOML)
                    .map(String::as_str)
                    .ok_or_else(|| {
                        format!(
                            "metadata `run` has no `{META_SCENARIO_TOML}` (the recording predates \
                             replay): pass the scenario with --scenario FILE"
                        )
                    })?,
            ),
        };
        let mut scenario = Scenario::parse(file, text).map_err(|e| e.to_string())?;
        if let Some(seed) = self.metadata.get(META_SEED) {
            scenario.simulation.seed = seed.parse().map_err(|_| {
                format!("metadata `run`: {META_SEED} = {seed:?}: expected an unsigned integer")
            })?;
        }
        Ok(scenario)
    }

    /// The messages of every topic by step (`step` field); a later message of the same step
    /// replaces an earlier one (there is one per step on every channel except `/membership`).
    pub fn by_step(&self) -> BTreeMap<&str, BTreeMap<u64, &Value>> {
        let mut out: BTreeMap<&str, BTreeMap<u64, &Value>> = BTreeMap::new();
        for (topic, _, v) in &self.messages {
            if let Some(step) = v.get("step").and_then(Value::as_u64) {
                out.entry(topic.as_str()).or_default().insert(step, v);
            }
        }
        out
    }
}

/// What [`for_each_message`] returns besides the messages: the `run` metadata, the channels
/// (with every message counted) and why the file ended early, if it did.
pub type RecordingHeader = (
    BTreeMap<String, String>,
    BTreeMap<String, TopicInfo>,
    Option<String>,
);

/// Streams a recording ([`crate::mcap_read`]: one chunk in memory, every CRC checked), passing
/// `on` the decoded messages of the topics `keep` accepts, in file order, as `(topic, log time
/// in Unix ns, value)`. Memory does not grow with the recording's length.
///
/// # Errors
/// As [`Recording::read`], or `on` failed (its error is returned as it is).
pub fn for_each_message(
    path: &Path,
    keep: &dyn Fn(&str) -> bool,
    on: &mut dyn FnMut(&str, u64, Value) -> Result<(), String>,
) -> Result<RecordingHeader, String> {
    let mut metadata = BTreeMap::new();
    let mut topics: BTreeMap<String, TopicInfo> = BTreeMap::new();
    let end = crate::mcap_read::read_mcap(path, &mut |event| {
        match event {
            crate::mcap_read::Event::Metadata(name, map) => {
                if name == "run" {
                    metadata = map.clone();
                }
            }
            crate::mcap_read::Event::Message(channel, log_time, data) => {
                let info = match topics.get_mut(&channel.topic) {
                    Some(info) => info,
                    None => topics
                        .entry(channel.topic.clone())
                        .or_insert_with(|| TopicInfo {
                            schema: channel
                                .schema
                                .as_ref()
                                .map(|s| s.name.clone())
                                .unwrap_or_default(),
                            schema_encoding: channel
                                .schema
                                .as_ref()
                                .map(|s| s.encoding.clone())
                                .unwrap_or_default(),
                            message_encoding: channel.message_encoding.clone(),
                            count: 0,
                        }),
                };
                info.count += 1;
                if !keep(&channel.topic) {
                    return Ok(());
                }
                let value = message_value(channel, data).map_err(|e| {
                    format!(
                        "{}: {}: message {}: {e}",
                        path.display(),
                        channel.topic,
                        info.count - 1
                    )
                })?;
                if let Some(value) = value {
                    on(&channel.topic, log_time, value)?;
                }
            }
        }
        Ok(())
    })?;
    Ok((metadata, topics, end.truncated))
}

/// A CDR message of type `T` as the JSON value of its fields, after checking the channel's
/// layout hash (when it has one) against `T`'s.
fn cdr_value<T: CdrMessage + Serialize>(
    channel: &mcap::Channel<'_>,
    data: &[u8],
) -> Result<Value, String> {
    if let Some(hash) = channel.metadata.get(crate::format::LAYOUT_HASH_KEY)
        && *hash != format!("{:016x}", T::LAYOUT_HASH)
    {
        return Err(format!(
            "{} recorded with layout hash {hash}, this build has {:016x} (another field list)",
            T::TYPE_NAME,
            T::LAYOUT_HASH
        ));
    }
    let msg = T::decode_cdr(data).map_err(|e| e.to_string())?;
    serde_json::to_value(msg).map_err(|e| e.to_string())
}

/// The versioned type name of a recorded bus channel (`adcs::Truth::v1`): the channel metadata's
/// [`crate::format::TYPE_NAME_KEY`], or, in recordings made before it, the schema name.
pub fn bus_type_name<'a>(channel: &'a mcap::Channel<'_>) -> &'a str {
    match channel.metadata.get(crate::format::TYPE_NAME_KEY) {
        Some(name) => name.as_str(),
        None => channel.schema.as_ref().map_or("", |s| s.name.as_str()),
    }
}

/// A recorded message as the JSON value of its fields: `json` messages parsed (the views, the
/// node log, and the bus messages of recordings made before CDR), `cdr` bus messages decoded by
/// their versioned type name ([`bus_type_name`]). `Ok(None)`: an encoding or a CDR type this
/// build does not know, skipped.
///
/// # Errors
/// A message that does not decode, or a CDR channel whose layout hash differs from this build's.
pub fn message_value(channel: &mcap::Channel<'_>, data: &[u8]) -> Result<Option<Value>, String> {
    match channel.message_encoding.as_str() {
        "json" => serde_json::from_slice(data)
            .map(Some)
            .map_err(|e| format!("not JSON: {e}")),
        "cdr" => {
            let value = match bus_type_name(channel) {
                SensorFrame::TYPE_NAME => cdr_value::<SensorFrame>(channel, data),
                AttitudeBus::TYPE_NAME => cdr_value::<AttitudeBus>(channel, data),
                WheelTelemetry::TYPE_NAME => cdr_value::<WheelTelemetry>(channel, data),
                WheelCommand::TYPE_NAME => cdr_value::<WheelCommand>(channel, data),
                WheelStatus::TYPE_NAME => cdr_value::<WheelStatus>(channel, data),
                WheelAnnounce::TYPE_NAME => cdr_value::<WheelAnnounce>(channel, data),
                DipoleCommand::TYPE_NAME => cdr_value::<DipoleCommand>(channel, data),
                ModeState::TYPE_NAME => cdr_value::<ModeState>(channel, data),
                Truth::TYPE_NAME => cdr_value::<Truth>(channel, data),
                Membership::TYPE_NAME => cdr_value::<Membership>(channel, data),
                _ => return Ok(None),
            };
            value.map(Some)
        }
        _ => Ok(None),
    }
}

/// The node to replay.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NodeSel {
    /// Attitude determination (MEKF, reference, gains).
    Ads,
    /// Mode manager.
    Modes,
    /// Magnetorquer node.
    Mtq,
    /// One reaction-wheel node, by name.
    Wheel(String),
}

impl std::str::FromStr for NodeSel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "ads" => Ok(Self::Ads),
            "modes" => Ok(Self::Modes),
            "mtq" => Ok(Self::Mtq),
            _ => match s.strip_prefix("wheel:") {
                Some(name) if !name.is_empty() => Ok(Self::Wheel(name.to_string())),
                _ => Err(format!(
                    "--node {s:?}: expected ads, modes, mtq or wheel:NAME"
                )),
            },
        }
    }
}

impl std::fmt::Display for NodeSel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Ads => f.write_str("ads"),
            Self::Modes => f.write_str("modes"),
            Self::Mtq => f.write_str("mtq"),
            Self::Wheel(n) => write!(f, "wheel:{n}"),
        }
    }
}

/// The first difference between a replayed output and the recorded one.
#[derive(Debug, Clone, PartialEq)]
pub struct Mismatch {
    /// Step.
    pub step: u64,
    /// Channel.
    pub topic: String,
    /// Field path (`q_est_bi[2]`), empty for a whole missing message.
    pub field: String,
    /// The recorded value (JSON text; floats also as bits).
    pub recorded: String,
    /// The replayed value.
    pub replayed: String,
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "step {}: {} field {}: recorded {}, replayed {}",
            self.step,
            self.topic,
            if self.field.is_empty() {
                "(message)"
            } else {
                &self.field
            },
            self.recorded,
            self.replayed
        )
    }
}

/// What a replay found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReplayReport {
    /// Steps replayed (the node computed one output set per step).
    pub steps: u64,
    /// First step replayed.
    pub first_step: u64,
    /// Output messages compared.
    pub messages: u64,
    /// Output messages that differ.
    pub differing_messages: u64,
    /// The first difference.
    pub first: Option<Mismatch>,
    /// Why the replay stopped before the recording's last step, if it did (an input missing at
    /// the end of a truncated file).
    pub stopped: Option<String>,
}

fn render(v: &Value) -> String {
    match v {
        Value::Number(n) if n.is_f64() => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            format!("{x:?} (bits {:#018x})", x.to_bits())
        }
        other => other.to_string(),
    }
}

/// The first field where `replayed` differs from `recorded` (numbers: `f64` bits when either
/// is a float, else integer equality).
pub fn first_difference(recorded: &Value, replayed: &Value) -> Option<(String, String, String)> {
    fn walk(path: &str, a: &Value, b: &Value) -> Option<(String, String, String)> {
        match (a, b) {
            (Value::Object(x), Value::Object(y)) => {
                // Field order of the recorded message first, then fields only the replay has.
                for (k, va) in x {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    match y.get(k) {
                        Some(vb) => {
                            if let Some(d) = walk(&p, va, vb) {
                                return Some(d);
                            }
                        }
                        None => return Some((p, render(va), "(absent)".into())),
                    }
                }
                y.iter().find(|(k, _)| !x.contains_key(*k)).map(|(k, vb)| {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    (p, "(absent)".into(), render(vb))
                })
            }
            (Value::Array(x), Value::Array(y)) => {
                for (i, (va, vb)) in x.iter().zip(y).enumerate() {
                    if let Some(d) = walk(&format!("{path}[{i}]"), va, vb) {
                        return Some(d);
                    }
                }
                (x.len() != y.len()).then(|| {
                    (
                        format!("{path}.len()"),
                        x.len().to_string(),
                        y.len().to_string(),
                    )
                })
            }
            (Value::Number(x), Value::Number(y)) => {
                let same = if x.is_f64() || y.is_f64() {
                    match (x.as_f64(), y.as_f64()) {
                        (Some(p), Some(q)) => p.to_bits() == q.to_bits(),
                        _ => false,
                    }
                } else {
                    x == y
                };
                (!same).then(|| (path.to_string(), render(a), render(b)))
            }
            _ => (a != b).then(|| (path.to_string(), render(a), render(b))),
        }
    }
    walk("", recorded, replayed)
}

/// The recorded messages of the few steps a replayed step reads (`k−1` and `k`), typed. The
/// replay streams: steps older than `k−1` are dropped as it goes.
#[derive(Default)]
struct Window {
    steps: BTreeMap<u64, BTreeMap<String, Value>>,
}

impl Window {
    fn raw(&self, topic: &str, k: u64) -> Option<&Value> {
        self.steps.get(&k).and_then(|m| m.get(topic))
    }

    fn has(&self, topic: &str, k: u64) -> bool {
        self.raw(topic, k).is_some()
    }

    fn get<T: DeserializeOwned>(&self, topic: &str, k: u64) -> Result<Option<T>, String> {
        let Some(v) = self.raw(topic, k) else {
            return Ok(None);
        };
        serde_json::from_value(v.clone()).map(Some).map_err(|e| {
            format!(
                "step {k}: {topic}: {e} (a null is a NaN or infinity when recorded: such an \
                     input cannot be replayed)"
            )
        })
    }

    /// Wheel statuses of step `k`, ascending id (topic order is lexicographic, so sort by id).
    fn statuses(&self, k: u64) -> Result<Vec<WheelStatus>, String> {
        let mut out: Vec<WheelStatus> = Vec::new();
        let Some(m) = self.steps.get(&k) else {
            return Ok(out);
        };
        for (t, v) in m {
            if t.starts_with("/wheel/") && t.ends_with("/status") {
                out.push(serde_json::from_value(v.clone()).map_err(|e| {
                    format!("step {k}: {t}: {e} (a NaN or infinity cannot be replayed)")
                })?);
            }
        }
        out.sort_by_key(|s| s.wheel_id);
        Ok(out)
    }
}

/// The recorded messages of a step as a replayed node reads them ([`StepSource`]). The replay
/// checks first that the recording holds every input the contract lists for the node
/// (`complete`), so a message absent here was not recorded at all: it reads as its default.
struct ReplaySource<'w> {
    window: &'w Window,
    statuses: Vec<WheelStatus>,
    registry: Vec<RegistryEntry>,
}

impl<'w> ReplaySource<'w> {
    fn new(window: &'w Window) -> Self {
        Self {
            window,
            statuses: Vec::new(),
            registry: Vec::new(),
        }
    }

    fn message<T: DeserializeOwned + Default>(&self, topic: &str, step: u64) -> Result<T, String> {
        Ok(self.window.get(topic, step)?.unwrap_or_default())
    }
}

impl StepSource for ReplaySource<'_> {
    type Error = String;

    fn sensors(&mut self, step: u64) -> Result<SensorFrame, String> {
        self.message("/sensors", step)
    }

    fn truth(&mut self, step: u64) -> Result<Truth, String> {
        self.message("/truth", step)
    }

    fn attitude(&mut self, step: u64) -> Result<AttitudeBus, String> {
        self.message("/attitude", step)
    }

    fn modes(&mut self, step: u64) -> Result<ModeState, String> {
        self.message("/modes", step)
    }

    fn dipole(&mut self, step: u64) -> Result<DipoleCommand, String> {
        self.message("/dipole", step)
    }

    fn wheel_telemetry(
        &mut self,
        wheel_id: u32,
        step: u64,
    ) -> Result<Option<WheelTelemetry>, String> {
        self.window
            .get(&format!("/wheel/{wheel_id}/telemetry"), step)
    }

    fn wheel_statuses(&mut self, step: u64) -> Result<&[WheelStatus], String> {
        self.statuses = self.window.statuses(step)?;
        Ok(&self.statuses)
    }

    fn wheel_registry(&mut self, step: u64) -> Result<&[RegistryEntry], String> {
        self.registry = match step.checked_sub(1) {
            Some(p) => self
                .window
                .statuses(p)?
                .iter()
                .map(|s| (s.wheel_id, s.axis_b))
                .collect(),
            None => Vec::new(),
        };
        Ok(&self.registry)
    }
}

/// Compares the replayed outputs of one step with the recorded ones.
struct Comparer {
    report: ReplayReport,
    stop_at_first: bool,
}

impl Comparer {
    /// Replays step `k` of a node with one recorded output (ads, modes, mtq): `None` when the
    /// recording lacks an input or the output of the step (`complete`), else whether it
    /// differed.
    fn replay_step<N: Node>(
        &mut self,
        node: &mut N,
        k: u64,
        w: &Window,
        complete: impl Fn(NodeKind) -> bool,
    ) -> Result<Option<bool>, String>
    where
        N::Outputs: Serialize,
    {
        if !complete(N::KIND) {
            return Ok(None);
        }
        let out = node.step_from(k, &mut ReplaySource::new(w))?;
        let topic = contract::spec(N::KIND)
            .outputs
            .first()
            .and_then(|s| contract::recorded_topic(*s))
            .ok_or_else(|| format!("{:?}: no recorded output in the node contract", N::KIND))?;
        self.report.steps += 1;
        Ok(Some(self.compare(k, topic, w.raw(topic, k), &out)?))
    }

    fn compare<T: Serialize>(
        &mut self,
        k: u64,
        topic: &str,
        recorded: Option<&Value>,
        replayed: &T,
    ) -> Result<bool, String> {
        let replayed = serde_json::to_value(replayed).map_err(|e| e.to_string())?;
        self.report.messages += 1;
        let diff = match recorded {
            None => Some((String::new(), "(no message)".into(), replayed.to_string())),
            Some(r) => first_difference(r, &replayed),
        };
        if let Some((field, recorded, replayed)) = diff {
            self.report.differing_messages += 1;
            if self.report.first.is_none() {
                self.report.first = Some(Mismatch {
                    step: k,
                    topic: topic.to_string(),
                    field,
                    recorded,
                    replayed,
                });
            }
            return Ok(self.stop_at_first);
        }
        Ok(false)
    }
}

/// A wheel node being replayed: found by name, started at the first step its node was on the
/// bus (it never rejoins).
struct WheelReplay {
    name: String,
    /// `(id, planned by the scenario)`, once known (a hot-plugged wheel's from `/membership`).
    id: Option<(u32, bool)>,
    role: Option<WheelRole>,
}

enum NodeState {
    Ads(Box<AdsRole>),
    Modes(ModesRole),
    Mtq(Box<MtqRole>),
    Wheel(Box<WheelReplay>),
}

/// One node replayed step by step as the recording streams by.
struct Replayer<'s> {
    scenario: &'s Scenario,
    /// The scenario's deployment (what the node contract's conditional inputs depend on).
    deployment: contract::Deployment,
    node: NodeState,
    cmp: Comparer,
    window: Window,
    /// The next step to replay.
    next: u64,
    /// Highest step seen.
    last_seen: Option<u64>,
    /// `/sensors` frames seen.
    sensor_frames: u64,
    /// The replay is over (a difference with stop-at-first, or an input missing).
    done: bool,
    /// The step at which an input or output was missing, if one was.
    missing_at: Option<u64>,
}

impl<'s> Replayer<'s> {
    fn new(scenario: &'s Scenario, node: &NodeSel, stop_at_first: bool) -> Result<Self, String> {
        let err = |e: adcs_runtime::RunError| e.to_string();
        let node = match node {
            NodeSel::Ads => NodeState::Ads(Box::new(AdsRole::new(scenario).map_err(err)?)),
            NodeSel::Modes => NodeState::Modes(ModesRole::for_scenario(scenario).map_err(err)?),
            NodeSel::Mtq => NodeState::Mtq(Box::new(MtqRole::new(scenario).map_err(err)?)),
            NodeSel::Wheel(name) => NodeState::Wheel(Box::new(WheelReplay {
                name: name.clone(),
                id: nodes::wheel_spec(scenario, name).map(|s| (s.id, true)),
                role: None,
            })),
        };
        Ok(Self {
            scenario,
            deployment: scenario.deployment(),
            node,
            cmp: Comparer {
                report: ReplayReport::default(),
                stop_at_first,
            },
            window: Window::default(),
            next: 0,
            last_seen: None,
            sensor_frames: 0,
            done: false,
            missing_at: None,
        })
    }

    /// Takes one recorded message; replays the steps that are complete (a step is complete when
    /// a message two steps later has arrived: the recorder writes steps in order).
    fn push(&mut self, topic: &str, value: Value) -> Result<(), String> {
        if topic == "/membership" {
            self.membership(&value);
            return Ok(());
        }
        let Some(step) = value.get("step").and_then(Value::as_u64) else {
            return Ok(());
        };
        if topic == "/sensors" {
            self.sensor_frames += 1;
        }
        self.last_seen = Some(self.last_seen.map_or(step, |s| s.max(step)));
        if self.done || step + 1 < self.next {
            return Ok(());
        }
        // A later message of the same step replaces an earlier one.
        self.window
            .steps
            .entry(step)
            .or_default()
            .insert(topic.to_string(), value);
        while !self.done && step >= self.next + 2 {
            self.step()?;
        }
        Ok(())
    }

    /// A hot-plugged wheel's id, from its `Joined` membership change.
    fn membership(&mut self, value: &Value) {
        let NodeState::Wheel(w) = &mut self.node else {
            return;
        };
        if w.id.is_some() {
            return;
        }
        let Ok(c) = serde_json::from_value::<Membership>(value.clone()) else {
            return;
        };
        let joined = MembershipChange::try_from(c.change).ok() == Some(MembershipChange::Joined);
        if joined && c.name_str().ok() == Some(w.name.as_str()) {
            w.id = Some((c.wheel_id, false));
        }
    }

    /// Replays the steps left at the end of the recording.
    fn finish(mut self) -> Result<ReplayReport, String> {
        while let Some(last) = self.last_seen
            && !self.done
            && self.next <= last
        {
            self.step()?;
        }
        if let NodeState::Wheel(w) = &self.node
            && w.role.is_none()
        {
            return Err(match w.id {
                None => format!(
                    "--node wheel:{0}: no wheel named {0:?} in the scenario or the recording",
                    w.name
                ),
                Some((id, _)) => format!(
                    "wheel {} (id {id}): no /wheel/{id}/command in the recording",
                    w.name
                ),
            });
        }
        if let Some(n) = self.missing_at
            && !matches!(self.node, NodeState::Wheel(_))
            && n < self.sensor_frames
            && self.cmp.report.first.is_none()
        {
            self.cmp.report.stopped = Some(format!(
                "inputs or outputs missing from step {n} on (the recording has {} sensor \
                 frames)",
                self.sensor_frames
            ));
        }
        Ok(self.cmp.report)
    }

    /// Replays step `self.next`, then drops the steps it no longer needs.
    fn step(&mut self) -> Result<(), String> {
        let k = self.next;
        let w = &self.window;
        let err = |e: adcs_runtime::RunError| e.to_string();
        let deployment = self.deployment;
        // Whether the recording holds every input of step `k` the node contract lists for
        // `kind` (of step k or k−1), and its outputs, but for the per-wheel channels (checked
        // by the wheel's own arm).
        let complete = |kind: NodeKind| {
            let spec = contract::spec(kind);
            let inputs = spec.recorded_inputs(&deployment).filter_map(|i| {
                let topic = contract::recorded_topic(i.service)?;
                match i.lag {
                    Lag::Same => Some((topic, k)),
                    Lag::Previous => k.checked_sub(1).map(|p| (topic, p)),
                }
            });
            let outputs = spec
                .outputs
                .iter()
                .filter_map(|s| contract::recorded_topic(*s).map(|t| (t, k)));
            inputs.chain(outputs).all(|(t, step)| w.has(t, step))
        };
        let stop = match &mut self.node {
            NodeState::Ads(ads) => self.cmp.replay_step(&mut **ads, k, w, complete)?,
            NodeState::Modes(modes) => self.cmp.replay_step(modes, k, w, complete)?,
            NodeState::Mtq(mtq) => self.cmp.replay_step(&mut **mtq, k, w, complete)?,
            NodeState::Wheel(wr) => {
                let id = wr.id.map(|(id, _)| id);
                let command_topic = id.map(|id| format!("/wheel/{id}/command"));
                let status_topic = id.map(|id| format!("/wheel/{id}/status"));
                let present = |t: &Option<String>| t.as_ref().is_some_and(|t| w.has(t, k));
                match (id, wr.role.is_some()) {
                    // Not on the bus yet: wait.
                    (None, _) => Some(false),
                    (Some(_), false) if !present(&command_topic) => Some(false),
                    (Some(id), _)
                        if present(&command_topic)
                            && present(&status_topic)
                            && complete(NodeKind::Wheel) =>
                    {
                        let command_topic = format!("/wheel/{id}/command");
                        let status_topic = format!("/wheel/{id}/status");
                        if wr.role.is_none() {
                            let planned = wr.id.is_some_and(|(_, p)| p);
                            let spec = if planned {
                                nodes::wheel_spec(self.scenario, &wr.name).cloned()
                            } else {
                                let s: Option<WheelStatus> = w.get(&status_topic, k)?;
                                s.map(|s| nodes::live_wheel_spec(&wr.name, id, s.axis_b))
                                    .transpose()?
                            }
                            .ok_or_else(|| format!("wheel {}: no specification", wr.name))?;
                            wr.role = Some(
                                adcs_runtime::roles::wheel_role(&spec, self.scenario)
                                    .map_err(err)?,
                            );
                            self.cmp.report.first_step = k;
                        }
                        let Some(role) = wr.role.as_mut() else {
                            return Err(format!("wheel {}: not started", wr.name));
                        };
                        let (command, status) = role.step_from(k, &mut ReplaySource::new(w))?;
                        self.cmp.report.steps += 1;
                        Some(
                            self.cmp.compare(
                                k,
                                &command_topic,
                                w.raw(&command_topic, k),
                                &command,
                            )? || self.cmp.compare(
                                k,
                                &status_topic,
                                w.raw(&status_topic, k),
                                &status,
                            )?,
                        )
                    }
                    // Off the bus (or the file cut short between its command and status).
                    _ => None,
                }
            }
        };
        match stop {
            Some(true) => self.done = true,
            Some(false) => {}
            None => {
                self.done = true;
                self.missing_at = Some(k);
            }
        }
        self.next += 1;
        // Step `next − 1` is read by the next step (the registry, the last modes and dipole).
        let keep_from = self.next.saturating_sub(1);
        while let Some((&s, _)) = self.window.steps.first_key_value() {
            if s >= keep_from {
                break;
            }
            self.window.steps.pop_first();
        }
        Ok(())
    }
}

/// Refuses a recording whose bus messages were not written at every step.
fn check_every_step(
    metadata: &BTreeMap<String, String>,
    scenario: &Scenario,
) -> Result<(), String> {
    if let Some(every) = metadata.get(crate::format::META_BUS_EVERY_STEPS)
        && every != "1"
    {
        return Err(format!(
            "the bus messages were recorded every {every} steps ([recording] bus_period_s; runs \
             longer than {} h default to {} s): replay needs every step; run again with \
             `[recording] bus_period_s = {}` (the step)",
            adcs_scenario::recording::LONG_RUN_S / 3600.0,
            adcs_scenario::recording::LONG_RUN_BUS_PERIOD_S,
            scenario.simulation.dt_s
        ));
    }
    Ok(())
}

/// Replays `node` over a recording read into memory (see the module documentation). With
/// `stop_at_first`, the replay ends at the first differing message.
///
/// # Errors
/// The node is unknown to the recording, refuses its configuration, or an input cannot be read.
pub fn replay(
    rec: &Recording,
    scenario: &Scenario,
    node: &NodeSel,
    stop_at_first: bool,
) -> Result<ReplayReport, String> {
    check_every_step(&rec.metadata, scenario)?;
    let mut replayer = Replayer::new(scenario, node, stop_at_first)?;
    for (topic, _, v) in &rec.messages {
        replayer.push(topic, v.clone())?;
        if replayer.done {
            break;
        }
    }
    replayer.finish()
}

/// [`replay`] streaming the recording from `path` (one chunk and a few steps in memory,
/// whatever the recording's length). `over` replaces the recorded scenario (file name, text;
/// the recorded seed is kept). Returns the report and why the file ended early, if it did.
///
/// # Errors
/// As [`replay`], and as [`Recording::read`] (a damaged file: the error names the byte range).
pub fn replay_file(
    path: &Path,
    over: Option<(&str, &str)>,
    node: &NodeSel,
    stop_at_first: bool,
) -> Result<(ReplayReport, Option<String>), String> {
    let head = Recording {
        metadata: crate::mcap_read::read_metadata(path, "run")?.unwrap_or_default(),
        ..Recording::default()
    };
    let scenario = head
        .scenario(over)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    check_every_step(&head.metadata, &scenario).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut replayer = Replayer::new(&scenario, node, stop_at_first)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    // Ends the read early once the replay is over (stop at the first difference).
    const OVER: &str = "\u{0}replay over";
    let read = for_each_message(path, &|t| !t.starts_with("/views/"), &mut |topic, _, v| {
        replayer
            .push(topic, v)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        if replayer.done {
            return Err(OVER.to_string());
        }
        Ok(())
    });
    let truncated = match read {
        Ok((_, _, truncated)) => truncated,
        Err(e) if e == OVER => None,
        Err(e) => return Err(e),
    };
    let report = replayer
        .finish()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok((report, truncated))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// The exactness this module relies on: every f64 survives the JSON round trip bit for bit
    /// (a xorshift sweep over all bit patterns and over typical magnitudes). Without
    /// `float_roundtrip` this fails on ~40 % of values.
    #[test]
    fn f64_survives_the_json_round_trip_bit_for_bit() {
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let any = f64::from_bits(x);
            let typical = (x as f64 / u64::MAX as f64 - 0.5) * 1e-3;
            for v in [any, typical, -0.0, f64::MIN_POSITIVE, f64::MAX] {
                if !v.is_finite() {
                    continue;
                }
                let text = serde_json::to_string(&v).unwrap();
                let back: Value = serde_json::from_str(&text).unwrap();
                assert_eq!(back.as_f64().unwrap().to_bits(), v.to_bits(), "{text}");
            }
        }
    }

    #[test]
    fn a_message_survives_the_json_round_trip() {
        let a = AttitudeBus {
            step: 3,
            q_est_bi: [0.1, -0.2, 0.3, 0.927_361_849_549_570_3],
            epsilon: 1.0 / 3.0,
            ..Default::default()
        };
        let v: Value = serde_json::from_slice(&serde_json::to_vec(&a).unwrap()).unwrap();
        let back: AttitudeBus = serde_json::from_value(v).unwrap();
        assert_eq!(back, a);
    }

    #[test]
    fn the_first_difference_names_the_field_and_both_values() {
        let a = json!({"step": 1, "q": [1.0, 2.0, 3.0], "valid": 1});
        assert_eq!(first_difference(&a, &a.clone()), None);
        let b = json!({"step": 1, "q": [1.0, 2.000_000_000_000_000_4, 3.0], "valid": 1});
        let (field, rec, rep) = first_difference(&a, &b).unwrap();
        assert_eq!(field, "q[1]");
        assert!(rec.starts_with("2.0 (bits 0x4000000000000000)"), "{rec}");
        assert!(rep.starts_with("2.0000000000000004"), "{rep}");
        let c = json!({"step": 1, "q": [1.0, 2.0, 3.0], "valid": 3});
        assert_eq!(first_difference(&a, &c).unwrap().0, "valid");
        // -0.0 and 0.0 compare equal as numbers but not as bits.
        assert!(first_difference(&json!({"x": 0.0}), &json!({"x": -0.0})).is_some());
    }

    #[test]
    fn node_names_parse() {
        assert_eq!("ads".parse::<NodeSel>(), Ok(NodeSel::Ads));
        assert_eq!(
            "wheel:rw3".parse::<NodeSel>(),
            Ok(NodeSel::Wheel("rw3".into()))
        );
        assert!("wheel:".parse::<NodeSel>().is_err());
        assert!("plant".parse::<NodeSel>().is_err());
    }
}
