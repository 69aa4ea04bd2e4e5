//! Recordings read back, and one node replayed from them bit for bit (`adcs replay`).
//!
//! # What is checked
//! A recording ([`crate::Recorder`]) holds every bus message of every step, and the
//! scenario text it ran (metadata `scenario_toml`, with the effective `seed`). [`replay`] rebuilds
//! one flight-software node from that scenario with the same role code the engine and the node
//! processes run ([`crate::roles`]), feeds it the recorded inputs of each step in the causal order
//! of [`crate::engine`], and compares each output with the recorded one field by field, `f64`s by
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
//!   the default of runs longer than [`crate::recorder::LONG_RUN_S`]) cannot be replayed: the
//!   nodes' state needs every step. [`replay`] refuses it, saying so.
//! - A recording cut short (killed recorder) is replayed up to the last step whose inputs and
//!   outputs are all present.
//! - The wheel registry is read from the recorded statuses of step k−1, as the in-process engine
//!   passes it.

use crate::roles::{self, AdsRole, ModesRole, MtqRole, WheelRole};
use crate::scenario::Scenario;
use adcs_messages::{
    AttitudeBus, BusMessage, CdrMessage, DipoleCommand, Membership, MembershipChange, ModeState,
    SensorFrame, Truth, WheelAnnounce, WheelCommand, WheelStatus, WheelTelemetry,
};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// Metadata key holding the scenario text of the run.
pub const META_SCENARIO_TOML: &str = "scenario_toml";
/// Metadata key holding the scenario's file name (label).
pub const META_SCENARIO: &str = "scenario";
/// Metadata key holding the effective seed.
pub const META_SEED: &str = "seed";

/// One channel of a recording.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TopicInfo {
    /// Schema name (e.g. `adcs::AttitudeBus::v1`).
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
    /// Reads an MCAP recording. A file cut short is read up to its last complete chunk and the
    /// reason is kept in [`Recording::truncated`].
    ///
    /// # Errors
    /// The file cannot be read, is not MCAP, or a message is not JSON.
    pub fn read(path: &Path) -> Result<Self, String> {
        Self::read_filtered(path, &|_| true)
    }

    /// [`Recording::read`], keeping (parsing) only the messages of the topics `keep` accepts;
    /// every channel is still listed and counted. Long recordings hold millions of messages:
    /// read only what is needed.
    ///
    /// # Errors
    /// As [`Recording::read`].
    pub fn read_filtered(path: &Path, keep: &dyn Fn(&str) -> bool) -> Result<Self, String> {
        let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
        Self::from_bytes_filtered(&bytes, keep).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// [`Recording::read`] from memory.
    ///
    /// # Errors
    /// Not MCAP, or a message that is not JSON.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, String> {
        Self::from_bytes_filtered(bytes, &|_| true)
    }

    /// [`Recording::read_filtered`] from memory.
    ///
    /// # Errors
    /// Not MCAP, or a kept message that is not JSON.
    pub fn from_bytes_filtered(bytes: &[u8], keep: &dyn Fn(&str) -> bool) -> Result<Self, String> {
        let mut rec = Recording::default();
        // Metadata records sit outside chunks, near the start: a linear scan finds them even in
        // a file without a summary section.
        let linear =
            mcap::read::LinearReader::new(bytes).map_err(|e| format!("not an MCAP file: {e}"))?;
        for record in linear {
            match record {
                Ok(mcap::records::Record::Metadata(m)) if m.name == "run" => {
                    rec.metadata = m.metadata;
                }
                Ok(_) => {}
                Err(_) => break,
            }
        }
        let stream =
            mcap::MessageStream::new(bytes).map_err(|e| format!("not an MCAP file: {e}"))?;
        for message in stream {
            let message = match message {
                Ok(m) => m,
                Err(e) => {
                    rec.truncated = Some(e.to_string());
                    break;
                }
            };
            let topic = message.channel.topic.clone();
            let info = rec
                .topics
                .entry(topic.clone())
                .or_insert_with(|| TopicInfo {
                    schema: message
                        .channel
                        .schema
                        .as_ref()
                        .map(|s| s.name.clone())
                        .unwrap_or_default(),
                    schema_encoding: message
                        .channel
                        .schema
                        .as_ref()
                        .map(|s| s.encoding.clone())
                        .unwrap_or_default(),
                    message_encoding: message.channel.message_encoding.clone(),
                    count: 0,
                });
            info.count += 1;
            if !keep(&topic) {
                continue;
            }
            let value = message_value(&message.channel, &message.data)
                .map_err(|e| format!("{topic}: message {}: {e}", info.count.saturating_sub(1)))?;
            if let Some(value) = value {
                rec.messages.push((topic, message.log_time, value));
            }
        }
        Ok(rec)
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

/// A CDR message of type `T` as the JSON value of its fields, after checking the channel's
/// layout hash (when it has one) against `T`'s.
fn cdr_value<T: CdrMessage + Serialize>(
    channel: &mcap::Channel<'_>,
    data: &[u8],
) -> Result<Value, String> {
    if let Some(hash) = channel.metadata.get("layout_hash")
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

/// A recorded message as the JSON value of its fields: `json` messages parsed (the views, the
/// node log, and the bus messages of recordings made before CDR), `cdr` bus messages decoded by
/// their schema name (the message's versioned type name). `Ok(None)`: an encoding or a CDR
/// schema this build does not know, skipped.
///
/// # Errors
/// A message that does not decode, or a CDR channel whose layout hash differs from this build's.
pub fn message_value(channel: &mcap::Channel<'_>, data: &[u8]) -> Result<Option<Value>, String> {
    match channel.message_encoding.as_str() {
        "json" => serde_json::from_slice(data)
            .map(Some)
            .map_err(|e| format!("not JSON: {e}")),
        "cdr" => {
            let name = channel.schema.as_ref().map_or("", |s| s.name.as_str());
            let value = match name {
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

/// The recorded messages of one step, typed.
struct Steps<'a> {
    by_step: BTreeMap<&'a str, BTreeMap<u64, &'a Value>>,
}

impl<'a> Steps<'a> {
    fn get<T: DeserializeOwned>(&self, topic: &str, k: u64) -> Result<Option<T>, String> {
        let Some(v) = self.by_step.get(topic).and_then(|m| m.get(&k)) else {
            return Ok(None);
        };
        serde_json::from_value((*v).clone()).map(Some).map_err(|e| {
            format!(
                "step {k}: {topic}: {e} (a null is a NaN or infinity when recorded: such an \
                     input cannot be replayed)"
            )
        })
    }

    fn raw(&self, topic: &str, k: u64) -> Option<&'a Value> {
        self.by_step.get(topic).and_then(|m| m.get(&k)).copied()
    }

    /// Number of steps `0..n` for which `topic` is present at every step.
    fn contiguous(&self, topic: &str) -> u64 {
        let Some(m) = self.by_step.get(topic) else {
            return 0;
        };
        let mut n = 0;
        while m.contains_key(&n) {
            n += 1;
        }
        n
    }

    /// Wheel statuses of step `k`, ascending id (topic order is lexicographic, so sort by id).
    fn statuses(&self, k: u64) -> Result<Vec<WheelStatus>, String> {
        let mut out: Vec<WheelStatus> = Vec::new();
        let topics: Vec<&str> = self
            .by_step
            .keys()
            .copied()
            .filter(|t| t.starts_with("/wheel/") && t.ends_with("/status"))
            .collect();
        for t in topics {
            if let Some(s) = self.get::<WheelStatus>(t, k)? {
                out.push(s);
            }
        }
        out.sort_by_key(|s| s.wheel_id);
        Ok(out)
    }
}

/// Compares the replayed outputs of one step with the recorded ones.
struct Comparer {
    report: ReplayReport,
    stop_at_first: bool,
}

impl Comparer {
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

/// The id of wheel `name`: from the scenario (initial or added by the timeline), else from a
/// recorded membership change (hot-plugged live).
fn wheel_id(scenario: &Scenario, rec_steps: &Steps<'_>, name: &str) -> Option<(u32, bool)> {
    if let Some(spec) = roles::wheel_spec(scenario, name) {
        return Some((spec.id, true));
    }
    let m = rec_steps.by_step.get("/membership")?;
    m.values().find_map(|v| {
        let c: Membership = serde_json::from_value((*v).clone()).ok()?;
        let joined = MembershipChange::try_from(c.change).ok()? == MembershipChange::Joined;
        (joined && c.name_str().ok()? == name).then_some((c.wheel_id, false))
    })
}

/// Replays `node` over the recording (see the module documentation). With `stop_at_first`, the
/// replay ends at the first differing message.
///
/// # Errors
/// The node is unknown to the recording, refuses its configuration, or an input cannot be read.
pub fn replay(
    rec: &Recording,
    scenario: &Scenario,
    node: &NodeSel,
    stop_at_first: bool,
) -> Result<ReplayReport, String> {
    if let Some(every) = rec.metadata.get(crate::recorder::META_BUS_EVERY_STEPS)
        && every != "1"
    {
        return Err(format!(
            "the bus messages were recorded every {every} steps ([recording] bus_period_s; runs \
             longer than {} h default to {} s): replay needs every step; run again with \
             `[recording] bus_period_s = {}` (the step)",
            crate::recorder::LONG_RUN_S / 3600.0,
            crate::recorder::LONG_RUN_BUS_PERIOD_S,
            scenario.simulation.dt_s
        ));
    }
    let steps = Steps {
        by_step: rec.by_step(),
    };
    let mut cmp = Comparer {
        report: ReplayReport::default(),
        stop_at_first,
    };
    let err = |e: crate::RunError| e.to_string();
    let need = |topics: &[&str]| {
        topics
            .iter()
            .map(|t| steps.contiguous(t))
            .min()
            .unwrap_or(0)
    };
    let total = need(&["/sensors"]);
    match node {
        NodeSel::Ads => {
            let n = need(&["/sensors", "/truth", "/attitude", "/modes", "/dipole"]);
            let mut ads = AdsRole::new(scenario).map_err(err)?;
            for k in 0..n {
                let sensors: SensorFrame = steps.get("/sensors", k)?.unwrap_or_default();
                let truth: Option<Truth> = steps.get("/truth", k)?;
                let (last_modes, last_dipole): (Option<ModeState>, Option<DipoleCommand>) =
                    if k == 0 {
                        (None, None)
                    } else {
                        (steps.get("/modes", k - 1)?, steps.get("/dipole", k - 1)?)
                    };
                let out = ads
                    .step(
                        k,
                        &sensors,
                        truth.as_ref(),
                        last_modes.as_ref(),
                        last_dipole.as_ref(),
                    )
                    .map_err(err)?;
                cmp.report.steps += 1;
                if cmp.compare(k, "/attitude", steps.raw("/attitude", k), &out)? {
                    break;
                }
            }
            finish(&mut cmp.report, n, total);
        }
        NodeSel::Modes => {
            let n = need(&["/sensors", "/attitude", "/modes"]);
            let mut modes = ModesRole::for_scenario(scenario).map_err(err)?;
            for k in 0..n {
                let sensors: SensorFrame = steps.get("/sensors", k)?.unwrap_or_default();
                let attitude: AttitudeBus = steps.get("/attitude", k)?.unwrap_or_default();
                let out = modes.step(k, &sensors, &attitude);
                cmp.report.steps += 1;
                if cmp.compare(k, "/modes", steps.raw("/modes", k), &out)? {
                    break;
                }
            }
            finish(&mut cmp.report, n, total);
        }
        NodeSel::Mtq => {
            let n = need(&["/sensors", "/attitude", "/modes", "/dipole"]);
            let mut mtq = MtqRole::new(scenario).map_err(err)?;
            for k in 0..n {
                let sensors: SensorFrame = steps.get("/sensors", k)?.unwrap_or_default();
                let attitude: AttitudeBus = steps.get("/attitude", k)?.unwrap_or_default();
                let modes: ModeState = steps.get("/modes", k)?.unwrap_or_default();
                let status = steps.statuses(k)?;
                let out = mtq.step(k, &sensors, &attitude, &status, &modes);
                cmp.report.steps += 1;
                if cmp.compare(k, "/dipole", steps.raw("/dipole", k), &out)? {
                    break;
                }
            }
            finish(&mut cmp.report, n, total);
        }
        NodeSel::Wheel(name) => {
            let (id, planned) = wheel_id(scenario, &steps, name).ok_or_else(|| {
                format!(
                    "--node wheel:{name}: no wheel named {name:?} in the scenario or the recording"
                )
            })?;
            let command_topic = format!("/wheel/{id}/command");
            let status_topic = format!("/wheel/{id}/status");
            let telemetry_topic = format!("/wheel/{id}/telemetry");
            let commanded = steps.by_step.get(command_topic.as_str()).ok_or_else(|| {
                format!("wheel {name} (id {id}): no {command_topic} in the recording")
            })?;
            let first = commanded.keys().next().copied().unwrap_or(0);
            // The node is on the bus for a contiguous span of steps (it never rejoins).
            let mut last = first;
            while commanded.contains_key(&last) {
                last += 1;
            }
            // A file cut short may end between this wheel's command and its status.
            let statuses = steps.by_step.get(status_topic.as_str());
            let mut complete = first;
            while complete < last && statuses.is_some_and(|m| m.contains_key(&complete)) {
                complete += 1;
            }
            let last = complete.min(need(&["/attitude", "/modes"]));
            let spec = if planned {
                roles::wheel_spec(scenario, name).cloned()
            } else {
                let s: Option<WheelStatus> = steps.get(&status_topic, first)?;
                s.map(|s| roles::live_wheel_spec(name, id, s.axis_b))
                    .transpose()?
            }
            .ok_or_else(|| format!("wheel {name}: no specification"))?;
            let mut wheel = WheelRole::new(&spec, scenario).map_err(err)?;
            cmp.report.first_step = first;
            for k in first..last {
                let attitude: AttitudeBus = steps.get("/attitude", k)?.unwrap_or_default();
                let modes: ModeState = steps.get("/modes", k)?.unwrap_or_default();
                let telemetry: Option<WheelTelemetry> = steps.get(&telemetry_topic, k)?;
                let registry: Vec<(u32, [f64; 3])> = if k == 0 {
                    Vec::new()
                } else {
                    steps
                        .statuses(k - 1)?
                        .iter()
                        .map(|s| (s.wheel_id, s.axis_b))
                        .collect()
                };
                let (command, status) = wheel.step_with_registry(
                    k,
                    &attitude,
                    telemetry.as_ref(),
                    &modes,
                    Some(&registry),
                );
                cmp.report.steps += 1;
                if cmp.compare(k, &command_topic, steps.raw(&command_topic, k), &command)?
                    || cmp.compare(k, &status_topic, steps.raw(&status_topic, k), &status)?
                {
                    break;
                }
            }
        }
    }
    Ok(cmp.report)
}

fn finish(report: &mut ReplayReport, n: u64, total: u64) {
    if n < total && report.first.is_none() {
        report.stopped = Some(format!(
            "inputs or outputs missing from step {n} on (the recording has {total} sensor frames)"
        ));
    }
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
