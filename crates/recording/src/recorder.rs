//! MCAP recording of every bus message, every membership change and the run's metadata.
//!
//! Each message type is one channel per instance (`/wheel/3/command`, …). Bus messages are ROS 2
//! CDR (`message_encoding = "cdr"`, see [`adcs_messages::cdr`]) with a `ros2msg` schema
//! generated from the message's field list, so Foxglove decodes and plots every field; the
//! encoding is a copy of the `#[repr(C)]` struct behind a 4-byte header, and every `f64` keeps its
//! bits. The schema name is the message's versioned type name and the channel metadata holds its
//! layout hash, which readers check. The views and the node log are JSON (Foxglove's well-known
//! JSON schemas). Chunks are compressed ([`COMPRESSION`]); a chunk is closed, and the file
//! flushed to the OS, every [`CHUNK_STEPS`] recorded steps (or [`CHUNK_BYTES`], whichever comes
//! first), so a recorder killed mid-run leaves a file readable up to its last complete chunk:
//! at most [`CHUNK_STEPS`] recorded steps are lost.
//!
//! Message times are the simulated time (scenario start epoch + step·dt) in Unix nanoseconds:
//! the same scenario and seed give the same bytes, run after run.
//!
//! A recording made for a run ([`Recorder::create_for_run`]) also carries the scenario text it
//! ran (metadata `run`, key `scenario_toml`, read back by [`crate::replay`]) and the Foxglove
//! views of [`crate::views`] (`/views/*`), written every [`adcs_scenario::recording::VIEW_PERIOD_S`], and the
//! node lifecycle log of [`adcs_runtime::lifecycle`] (`/nodes`: which node started, stopped or was lost
//! at which step).
//!
//! # Size
//! The bus messages are full-precision `f64`s of noisy signals at every step: they are what
//! bit-exact replay needs, and they set the size (see `docs/recordings.md` for the figures).
//! Message index records are kept (16 bytes per message, outside the compressed chunks):
//! indexed readers (Foxglove, the Python `mcap` reader) find messages through them and see none
//! without.
//!
//! # Memory
//! The writer holds one chunk (at most [`CHUNK_BYTES`] before compression), its message index,
//! and one chunk index entry per closed chunk (about 70 bytes and 10 per channel: ≈ 300 bytes
//! per [`CHUNK_STEPS`] recorded steps, 15 MB for 1.5 million steps); the encoding reuses one
//! buffer. Closing a chunk every [`CHUNK_STEPS`] rather than every [`CHUNK_BYTES`] costs about
//! 4.5 % in file size (chunk headers, message indexes, chunk index entries and compression that
//! restarts per chunk: `docs/reliability.md`). Compression runs on the recording thread
//! ([`COMPRESSION_THREADS`] = 0): a zstd worker pool would hold several MB of job buffers.

use crate::format::*;
use crate::views::{self, ViewContext};
use adcs_environment::Epoch;
use adcs_messages::CdrMessage;
use adcs_runtime::lifecycle::{NodeEvent, NodeLog};
use adcs_runtime::{Observer, StepMessages};
use adcs_scenario::Scenario;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

/// Where a recorder also sends what it writes, as it writes it: the live view of
/// `adcs run --foxglove` (crate `adcs-live`). It sees every schema, channel and message of the
/// file, with the same bytes and times, so a live client sees what a reader of the file sees.
///
/// It must not block nor fail: the recording and the run go on whatever a live client does.
/// Nothing it does can change the file (it only reads what the recorder wrote).
pub trait LiveSink: Send {
    /// A schema of the file, registered once before any channel using it.
    fn add_schema(&mut self, id: u16, name: &str, encoding: &str, data: &[u8]);
    /// A channel of the file (its MCAP id), on schema `schema_id`, registered once before its
    /// first message.
    fn add_channel(
        &mut self,
        id: u16,
        schema_id: u16,
        topic: &str,
        message_encoding: &str,
        metadata: &BTreeMap<String, String>,
    );
    /// One message of channel `channel_id` at `log_time_ns` (Unix nanoseconds, simulated time).
    fn publish(&mut self, channel_id: u16, log_time_ns: u64, data: &[u8]);
}

/// Writes a run to MCAP.
pub struct Recorder {
    /// The live view, if any: fed everything written (see [`LiveSink`]).
    live: Option<Box<dyn LiveSink>>,
    writer: mcap::Writer<BufWriter<File>>,
    /// Topic → (channel id, sequence counter), in topic order.
    channels: BTreeMap<String, (u16, u32)>,
    /// Message type name → schema id.
    schemas: BTreeMap<&'static str, u16>,
    start_unix_ns: u64,
    /// The views' context (`None`: raw messages only).
    views: Option<ViewContext>,
    /// Wheel axes seen, `id → (axis, node on the bus)`, for the scene.
    axes: BTreeMap<u32, ([f64; 3], bool)>,
    /// Whether the last scene showed the wings deployed (`None`: no scene yet).
    scene_deployed: Option<bool>,
    /// Step of the last scene written.
    last_scene_step: u64,
    /// The node lifecycle log written to `/nodes` (see [`adcs_runtime::lifecycle`]).
    nodes: NodeLog,
    /// Simulation time of the last step recorded \[ns\].
    last_t_ns: i64,
    /// Bus messages are written at the steps that are multiples of this.
    bus_every_steps: u64,
    /// Encoding buffer, reused for every message.
    buf: Vec<u8>,
    /// Topic buffer for the per-wheel channels, reused.
    topic: String,
    /// View buffer, reused.
    view: Vec<u8>,
    /// Recorded bus-message steps in the open chunk (see [`CHUNK_STEPS`]).
    steps_in_chunk: u64,
}

/// The JSON schema of a `/nodes` record ([`NodeEvent`]).
fn node_event_schema() -> Value {
    json!({
        "title": "adcs.NodeEvent",
        "type": "object",
        "properties": {
            "step": {"type": "integer"},
            "node": {"type": "string"},
            "event": {"type": "string", "enum": ["started", "stopped", "lost"]}
        }
    })
}

impl Recorder {
    /// Creates `path` and writes the header. `start_unix_ns` is the scenario start in Unix
    /// nanoseconds; `metadata` goes into a metadata record (scenario name, seed, …).
    ///
    /// # Errors
    /// The file cannot be created or written.
    pub fn create(
        path: &Path,
        start_unix_ns: u64,
        metadata: &BTreeMap<String, String>,
    ) -> Result<Self, String> {
        let file = File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let options = mcap::WriteOptions::new()
            .compression(Some(COMPRESSION))
            .compression_level(COMPRESSION_LEVEL)
            .compression_threads(COMPRESSION_THREADS)
            .chunk_size(Some(CHUNK_BYTES))
            .profile("adcs");
        let mut writer = options
            .create(BufWriter::new(file))
            .map_err(|e| format!("{}: {e}", path.display()))?;
        writer
            .write_metadata(&mcap::records::Metadata {
                name: "run".into(),
                metadata: metadata.clone(),
            })
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(Self {
            live: None,
            writer,
            channels: BTreeMap::new(),
            schemas: BTreeMap::new(),
            start_unix_ns,
            views: None,
            axes: BTreeMap::new(),
            scene_deployed: None,
            last_scene_step: 0,
            nodes: NodeLog::new(&[]),
            last_t_ns: 0,
            bus_every_steps: 1,
            buf: Vec::with_capacity(1024),
            topic: String::with_capacity(32),
            view: Vec::with_capacity(4096),
            steps_in_chunk: 0,
        })
    }

    /// Creates the recording of a run of `scenario` at `path`, with the metadata both transports
    /// write: the scenario's `label`, the scenario text `scenario_toml` it was parsed from (so
    /// `adcs replay` can rebuild the nodes), the effective seed and the adcs version; message
    /// times start at the scenario's start epoch.
    ///
    /// # Errors
    /// The start epoch is invalid, or the file cannot be created or written.
    pub fn create_for_run(
        path: &Path,
        scenario: &Scenario,
        label: &str,
        scenario_toml: &str,
    ) -> Result<Self, String> {
        let epoch = scenario.start()?;
        let unix_ns = (epoch - Epoch::from_unix_seconds(0.0)).total_nanoseconds();
        let mut meta = BTreeMap::new();
        meta.insert(META_SCENARIO.to_string(), label.to_string());
        meta.insert(META_SCENARIO_TOML.to_string(), scenario_toml.to_string());
        meta.insert(META_SEED.to_string(), scenario.simulation.seed.to_string());
        meta.insert(
            "adcs_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        );
        let dt_s = scenario.simulation.dt_s;
        let every = |period_s: f64| ((period_s / dt_s).round() as u64).max(1);
        let (bus_every_steps, view_every_steps) = scenario
            .recording
            .every_steps(scenario.simulation.duration_s, dt_s)?;
        meta.insert(
            META_BUS_EVERY_STEPS.to_string(),
            bus_every_steps.to_string(),
        );
        let start_unix_ns = u64::try_from(unix_ns).unwrap_or(0);
        let mut recorder = Self::create(path, start_unix_ns, &meta)?;
        recorder.bus_every_steps = bus_every_steps;
        let mut wheel_names: Vec<(u32, String)> = scenario
            .devices
            .wheels
            .iter()
            .map(|w| (w.id, w.name.clone()))
            .collect();
        let mut deploy_steps = Vec::new();
        for e in &scenario.timeline {
            match e {
                adcs_scenario::TimelineEvent::AddWheel { wheel, .. } => {
                    wheel_names.push((wheel.id, wheel.name.clone()));
                }
                adcs_scenario::TimelineEvent::Deploy { t_s } => {
                    deploy_steps.push(scenario.event_step(*t_s));
                }
                _ => {}
            }
        }
        let initial_wheels: Vec<String> = scenario
            .devices
            .wheels
            .iter()
            .map(|w| w.name.clone())
            .collect();
        recorder.nodes = NodeLog::new(&initial_wheels);
        recorder.views = Some(ViewContext {
            start_unix_ns,
            every_steps: view_every_steps,
            scene_every_steps: every(views::SCENE_PERIOD_S),
            deployed_at_start: scenario.spacecraft.deployed,
            deploy_steps,
            wheel_names,
        });
        Ok(recorder)
    }

    /// Sends everything written from now on to `live` as well (see [`LiveSink`]). Set it before
    /// the first step: the channels written before are not announced to it.
    pub fn set_live(&mut self, live: Box<dyn LiveSink>) {
        self.live = Some(live);
    }

    /// Writes the JSON view in `self.view` on `topic` with the schema `schema_name` (a Foxglove
    /// well-known type or an `adcs.*` one).
    fn write_view(
        &mut self,
        topic: &str,
        schema_name: &'static str,
        schema: impl FnOnce() -> Value,
        t_ns: i64,
    ) -> Result<(), String> {
        let view = std::mem::take(&mut self.view);
        let schema = || schema().to_string().into_bytes();
        let result = self.write_encoded(
            topic,
            (schema_name, "jsonschema", "json"),
            schema,
            BTreeMap::new,
            t_ns,
            &view,
        );
        self.view = view;
        result
    }

    /// Writes a JSON message on `topic` with the schema `schema_name`, exactly as given.
    fn write_json(
        &mut self,
        topic: &str,
        schema_name: &'static str,
        schema: impl FnOnce() -> Value,
        t_ns: i64,
        msg: &Value,
    ) -> Result<(), String> {
        let data = serde_json::to_vec(msg).map_err(|e| e.to_string())?;
        let schema = || schema().to_string().into_bytes();
        self.write_encoded(
            topic,
            (schema_name, "jsonschema", "json"),
            schema,
            BTreeMap::new,
            t_ns,
            &data,
        )
    }

    /// Writes encoded `data` on `topic`, registering the schema `schema_name` (with
    /// `schema_encoding` and the text `schema`) and the channel (with `message_encoding` and
    /// `channel_meta`) on first use. Every channel of the file goes through here.
    fn write_encoded(
        &mut self,
        topic: &str,
        (schema_name, schema_encoding, message_encoding): (&'static str, &str, &str),
        schema: impl FnOnce() -> Vec<u8>,
        channel_meta: impl FnOnce() -> BTreeMap<String, String>,
        t_ns: i64,
        data: &[u8],
    ) -> Result<(), String> {
        let schema_id = match self.schemas.get(schema_name) {
            Some(id) => *id,
            None => {
                let schema = schema();
                let id = self
                    .writer
                    .add_schema(schema_name, schema_encoding, &schema)
                    .map_err(|e| e.to_string())?;
                self.schemas.insert(schema_name, id);
                if let Some(live) = &mut self.live {
                    live.add_schema(id, schema_name, schema_encoding, &schema);
                }
                id
            }
        };
        let (channel_id, sequence) = match self.channels.get_mut(topic) {
            Some((id, seq)) => {
                *seq += 1;
                (*id, *seq)
            }
            None => {
                let meta = channel_meta();
                let id = self
                    .writer
                    .add_channel(schema_id, topic, message_encoding, &meta)
                    .map_err(|e| e.to_string())?;
                self.channels.insert(topic.to_string(), (id, 0));
                if let Some(live) = &mut self.live {
                    live.add_channel(id, schema_id, topic, message_encoding, &meta);
                }
                (id, 0)
            }
        };
        let time = self.start_unix_ns.saturating_add_signed(t_ns);
        if let Some(live) = &mut self.live {
            live.publish(channel_id, time, data);
        }
        self.writer
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id,
                    sequence,
                    log_time: time,
                    publish_time: time,
                },
                data,
            )
            .map_err(|e| e.to_string())
    }

    /// The views of one step (see [`crate::views`]).
    fn write_views(&mut self, m: &StepMessages<'_>) -> Result<(), String> {
        // Taken out (not cloned) for the step, put back below whatever happens.
        let Some(ctx) = self.views.take() else {
            return Ok(());
        };
        let result = self.write_views_with(&ctx, m);
        self.views = Some(ctx);
        result
    }

    fn write_views_with(&mut self, ctx: &ViewContext, m: &StepMessages<'_>) -> Result<(), String> {
        let t = m.sensors.t_ns;
        let unix_ns = self.start_unix_ns.saturating_add_signed(t);
        // Scene: on every change of deployment or wheel membership, and periodically. The wheels
        // seen so far keep their axis; those not reporting this step are shown off the bus.
        let deployed = ctx.deployed(m.step);
        let mut changed = self.scene_deployed != Some(deployed);
        for (id, (axis, on)) in &mut self.axes {
            let now = m.wheel_status.iter().find(|s| s.wheel_id == *id);
            let (new_axis, new_on) = now.map_or((*axis, false), |s| (s.axis_b, true));
            if new_axis != *axis || new_on != *on {
                (*axis, *on) = (new_axis, new_on);
                changed = true;
            }
        }
        for s in m.wheel_status {
            if let std::collections::btree_map::Entry::Vacant(e) = self.axes.entry(s.wheel_id) {
                e.insert((s.axis_b, true));
                changed = true;
            }
        }
        let periodic = m.step >= self.last_scene_step + ctx.scene_every_steps;
        if changed || periodic {
            let axes: Vec<(u32, [f64; 3], bool)> = self
                .axes
                .iter()
                .map(|(id, (a, on))| (*id, *a, *on))
                .collect();
            self.view.clear();
            views::scene(&mut self.view, ctx, m.step, unix_ns, &axes);
            self.write_view(
                "/views/scene",
                "foxglove.SceneUpdate",
                || views::foxglove_schema("foxglove.SceneUpdate"),
                t,
            )?;
            self.scene_deployed = Some(deployed);
            self.last_scene_step = m.step;
        }
        if !m.step.is_multiple_of(ctx.every_steps) {
            return Ok(());
        }
        self.view.clear();
        if views::frame_transforms(&mut self.view, m, unix_ns) {
            self.write_view(
                "/views/tf",
                "foxglove.FrameTransforms",
                || views::foxglove_schema("foxglove.FrameTransforms"),
                t,
            )?;
        }
        let r = nalgebra::Vector3::from(m.truth.r_gci_m);
        self.view.clear();
        views::ground_track(&mut self.view, &r, unix_ns);
        self.write_view(
            "/views/ground_track",
            "foxglove.LocationFix",
            || views::foxglove_schema("foxglove.LocationFix"),
            t,
        )?;
        let scanning = m.modes.valid & adcs_messages::ModeState::VALID_MODES != 0
            && m.modes.sub_states.get(views::MISSION_MACHINE) == Some(&views::SAR_SCAN_STATE);
        if scanning && let Ok(q) = adcs_attitude::from_thesis(m.truth.q_true_bi) {
            self.view.clear();
            if views::sar_target(&mut self.view, &r, &q, unix_ns) {
                self.write_view(
                    "/views/sar_target",
                    "foxglove.LocationFix",
                    || views::foxglove_schema("foxglove.LocationFix"),
                    t,
                )?;
            }
        }
        self.view.clear();
        views::plot_values(&mut self.view, ctx, m);
        self.write_view(
            "/views/plot",
            "adcs.PlotValues",
            views::plot_values_schema,
            t,
        )
    }

    /// Writes a bus message on `topic` in CDR.
    fn write<T: CdrMessage>(&mut self, topic: &str, t_ns: i64, msg: &T) -> Result<(), String> {
        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        msg.encode_cdr(&mut buf);
        let result = self.write_encoded(
            topic,
            (T::SCHEMA_NAME, "ros2msg", "cdr"),
            || T::ros2msg().into_bytes(),
            || {
                let mut meta = BTreeMap::new();
                meta.insert(LAYOUT_HASH_KEY.into(), format!("{:016x}", T::LAYOUT_HASH));
                meta.insert(TYPE_NAME_KEY.into(), T::TYPE_NAME.into());
                meta
            },
            t_ns,
            &buf,
        );
        self.buf = buf;
        result
    }

    /// Writes the message of wheel `id` on `/wheel/ID/KIND`.
    fn write_wheel<T: CdrMessage>(
        &mut self,
        id: u32,
        kind: &str,
        t_ns: i64,
        msg: &T,
    ) -> Result<(), String> {
        use std::fmt::Write as _;
        let mut topic = std::mem::take(&mut self.topic);
        topic.clear();
        // Writing into a String cannot fail.
        let _ = write!(topic, "/wheel/{id}/{kind}");
        let result = self.write(&topic, t_ns, msg);
        self.topic = topic;
        result
    }

    /// Writes the summary index and closes the file.
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn finish(mut self) -> Result<(), String> {
        for e in self.nodes.finish() {
            self.write_node_event(self.last_t_ns, &e)?;
        }
        self.writer.finish().map(|_| ()).map_err(|e| e.to_string())
    }

    /// Notes that `node` (not a wheel: those are in the membership) vanished while the recorder
    /// waited for `step`; the run ends there.
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn node_lost(&mut self, step: u64, node: &str) -> Result<(), String> {
        match self.nodes.lost(step, node) {
            Some(e) => self.write_node_event(self.last_t_ns, &e),
            None => Ok(()),
        }
    }

    /// The run failed in a way the recorder cannot attribute: see [`NodeLog::abandon`].
    pub fn abandon_node_log(&mut self) {
        self.nodes.abandon();
    }

    fn write_node_event(&mut self, t_ns: i64, e: &NodeEvent) -> Result<(), String> {
        let msg = serde_json::to_value(e).map_err(|e| e.to_string())?;
        self.write_json("/nodes", "adcs.NodeEvent", node_event_schema, t_ns, &msg)
    }
}

impl Observer for Recorder {
    fn on_step(&mut self, m: &StepMessages<'_>) -> Result<(), String> {
        let t = m.sensors.t_ns;
        for c in m.membership {
            self.write("/membership", t, c)?;
        }
        self.last_t_ns = t;
        for e in self.nodes.on_step(m) {
            self.write_node_event(t, &e)?;
        }
        if m.step.is_multiple_of(self.bus_every_steps) {
            self.write("/sensors", t, m.sensors)?;
            self.write("/truth", t, m.truth)?;
            self.write("/attitude", t, m.attitude)?;
            self.write("/modes", t, m.modes)?;
            for w in m.wheel_telemetry {
                self.write_wheel(w.wheel_id, "telemetry", t, w)?;
            }
            for w in m.wheel_commands {
                self.write_wheel(w.wheel_id, "command", t, w)?;
            }
            for w in m.wheel_status {
                self.write_wheel(w.wheel_id, "status", t, w)?;
            }
            self.write("/dipole", t, m.dipole)?;
            self.steps_in_chunk += 1;
        }
        self.write_views(m)?;
        if self.steps_in_chunk >= CHUNK_STEPS {
            // Closes the chunk (its header is patched in place) and writes it, its message
            // indexes and everything before them to the OS: readable after a `kill -9`.
            self.writer.flush().map_err(|e| e.to_string())?;
            self.steps_in_chunk = 0;
        }
        Ok(())
    }
}

/// Steps handed to the recording thread at once (one channel message per batch).
pub const THREAD_BATCH_STEPS: usize = 64;
/// Batches queued for the recording thread at most: the engine waits (back-pressure) when the
/// thread falls this far behind, so memory stays bounded.
pub const THREAD_BATCHES_IN_FLIGHT: usize = 4;
/// A partly filled batch is handed over once it is this old, so a run paced at real time
/// (`--speed`) reaches the file within this delay rather than after a whole batch.
pub const THREAD_BATCH_MAX_AGE: std::time::Duration = std::time::Duration::from_millis(100);

/// The messages of one step, owned (the wheel messages are ranges of the batch's vectors).
#[derive(Clone, Copy)]
struct OwnedStep {
    step: u64,
    sensors: adcs_messages::SensorFrame,
    truth: adcs_messages::Truth,
    attitude: adcs_messages::AttitudeBus,
    modes: adcs_messages::ModeState,
    dipole: adcs_messages::DipoleCommand,
    /// `(start, end)` in [`StepBatch::telemetry`], [`StepBatch::commands`], [`StepBatch::status`].
    wheels: [(usize, usize); 3],
    /// `(start, end)` in [`StepBatch::membership`].
    membership: (usize, usize),
}

/// Consecutive steps, copied out of the engine's buffers; reused once recorded.
#[derive(Default)]
struct StepBatch {
    steps: Vec<OwnedStep>,
    telemetry: Vec<adcs_messages::WheelTelemetry>,
    commands: Vec<adcs_messages::WheelCommand>,
    status: Vec<adcs_messages::WheelStatus>,
    membership: Vec<adcs_messages::Membership>,
}

impl StepBatch {
    fn push(&mut self, m: &StepMessages<'_>) {
        fn append<T: Copy>(v: &mut Vec<T>, xs: &[T]) -> (usize, usize) {
            let start = v.len();
            v.extend_from_slice(xs);
            (start, v.len())
        }
        let wheels = [
            append(&mut self.telemetry, m.wheel_telemetry),
            append(&mut self.commands, m.wheel_commands),
            append(&mut self.status, m.wheel_status),
        ];
        let membership = append(&mut self.membership, m.membership);
        self.steps.push(OwnedStep {
            step: m.step,
            sensors: *m.sensors,
            truth: *m.truth,
            attitude: *m.attitude,
            modes: *m.modes,
            dipole: *m.dipole,
            wheels,
            membership,
        });
    }

    /// The messages of step `i` of the batch, as the engine handed them over.
    fn messages(&self, i: usize) -> StepMessages<'_> {
        let s = &self.steps[i];
        let [t, c, w] = s.wheels;
        StepMessages {
            step: s.step,
            sensors: &s.sensors,
            truth: &s.truth,
            attitude: &s.attitude,
            modes: &s.modes,
            wheel_telemetry: &self.telemetry[t.0..t.1],
            wheel_commands: &self.commands[c.0..c.1],
            wheel_status: &self.status[w.0..w.1],
            dipole: &s.dipole,
            membership: &self.membership[s.membership.0..s.membership.1],
        }
    }

    fn clear(&mut self) {
        self.steps.clear();
        self.telemetry.clear();
        self.commands.clear();
        self.status.clear();
        self.membership.clear();
    }
}

/// A [`Recorder`] on a thread of its own: the engine's thread only copies each step's messages
/// (a few hundred bytes) into a batch and hands full batches over; encoding, the views and the
/// compression run beside it. The recorder sees exactly the steps, in the same order, as when
/// called in line, so the file is the same byte for byte (and the recording thread sets the same
/// floating-point mode, [`adcs_fsw::fp`], as the engine's).
///
/// A recording that fails (a full disk) stops the run at the engine's next hand-over, so up to
/// [`THREAD_BATCH_STEPS`] × ([`THREAD_BATCHES_IN_FLIGHT`] + 1) steps later than in line.
pub struct RecorderThread {
    batch: StepBatch,
    batch_started: std::time::Instant,
    to_thread: Option<std::sync::mpsc::SyncSender<StepBatch>>,
    spare: std::sync::mpsc::Receiver<StepBatch>,
    thread: Option<std::thread::JoinHandle<Result<(), String>>>,
}

impl RecorderThread {
    /// Moves `recorder` onto a new thread.
    ///
    /// # Errors
    /// The thread cannot be started.
    pub fn spawn(mut recorder: Recorder) -> Result<Self, String> {
        let (to_thread, from_engine) =
            std::sync::mpsc::sync_channel::<StepBatch>(THREAD_BATCHES_IN_FLIGHT);
        let (to_engine, spare) = std::sync::mpsc::channel::<StepBatch>();
        let thread = std::thread::Builder::new()
            .name("recorder".into())
            .spawn(move || {
                adcs_fsw::fp::flush_subnormals_to_zero();
                let mut result = Ok(());
                for mut batch in from_engine {
                    result = (0..batch.steps.len())
                        .try_for_each(|i| recorder.on_step(&batch.messages(i)));
                    if result.is_err() {
                        break;
                    }
                    batch.clear();
                    // The engine may have stopped handing batches over: nothing to reuse then.
                    let _ = to_engine.send(batch);
                }
                // Finalised whatever happened, so the file reads up to the last step recorded.
                let finished = recorder.finish();
                result.and(finished)
            })
            .map_err(|e| format!("starting the recording thread: {e}"))?;
        Ok(Self {
            batch: StepBatch::default(),
            batch_started: std::time::Instant::now(),
            to_thread: Some(to_thread),
            spare,
            thread: Some(thread),
        })
    }

    /// Hands the current batch over; a thread that has stopped reports why.
    fn hand_over(&mut self) -> Result<(), String> {
        let next = self.spare.try_recv().unwrap_or_default();
        let batch = std::mem::replace(&mut self.batch, next);
        let sent = self.to_thread.as_ref().map(|tx| tx.send(batch));
        self.batch_started = std::time::Instant::now();
        match sent {
            Some(Ok(())) => Ok(()),
            // The thread ended early: its error says why.
            _ => Err(self
                .join()
                .err()
                .unwrap_or_else(|| "the recording thread stopped".to_string())),
        }
    }

    fn join(&mut self) -> Result<(), String> {
        self.to_thread = None;
        match self.thread.take() {
            Some(t) => t
                .join()
                .unwrap_or_else(|_| Err("the recording thread panicked".to_string())),
            None => Ok(()),
        }
    }

    /// Records the steps still in hand, writes the summary index and closes the file.
    ///
    /// # Errors
    /// The file cannot be written (or an earlier step could not be).
    pub fn finish(mut self) -> Result<(), String> {
        let handed = if self.batch.steps.is_empty() {
            Ok(())
        } else {
            self.hand_over()
        };
        handed.and(self.join())
    }
}

impl Observer for RecorderThread {
    fn on_step(&mut self, m: &StepMessages<'_>) -> Result<(), String> {
        self.batch.push(m);
        if self.batch.steps.len() >= THREAD_BATCH_STEPS
            || self.batch_started.elapsed() >= THREAD_BATCH_MAX_AGE
        {
            self.hand_over()?;
        }
        Ok(())
    }
}

/// Sends each step to several observers in order.
pub struct Fanout<'a>(pub Vec<&'a mut dyn Observer>);

impl Observer for Fanout<'_> {
    fn on_step(&mut self, m: &StepMessages<'_>) -> Result<(), String> {
        self.0.iter_mut().try_for_each(|o| o.on_step(m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::replay::Recording;
    use adcs_messages::{
        AttitudeBus, BusMessage, DipoleCommand, ModeState, SensorFrame, Truth, WheelCommand,
        WheelStatus, WheelTelemetry,
    };
    use adcs_scenario::recording::RecordingSpec;

    fn path(name: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(format!("adcs-recorder-{}-{name}.mcap", std::process::id()))
    }

    /// What goes in comes out: every bus message of every step, bit for bit (awkward floats
    /// included), on `cdr` channels with `ros2msg` schemas and the layout hash.
    #[test]
    fn bus_messages_come_back_bit_for_bit_from_cdr() {
        let p = path("roundtrip");
        let mut rec = Recorder::create(&p, 1_000, &BTreeMap::new()).unwrap();
        let mut sent = Vec::new();
        for k in 0..3u64 {
            let x = f64::from_bits(0x3ff0_0000_0000_0001 + k);
            let sensors = SensorFrame {
                step: k,
                t_ns: k as i64 * 1_000_000_000,
                gyro_precise_rad_s: [x, -0.0, 1e-310],
                valid: 7,
                ..Default::default()
            };
            let truth = Truth {
                step: k,
                q_true_bi: [0.0, 0.0, x.sin(), x.cos()],
                wheel_ids: [3; 16],
                ..Default::default()
            };
            let attitude = AttitudeBus {
                step: k,
                epsilon: 1.0 / 3.0,
                ..Default::default()
            };
            let modes = ModeState {
                step: k,
                sub_states: [k as u32; 8],
                ..Default::default()
            };
            let telemetry = [WheelTelemetry {
                step: k,
                wheel_id: 3,
                speed_rad_s: -x,
                ..Default::default()
            }];
            let commands = [WheelCommand {
                step: k,
                wheel_id: 3,
                torque_cmd_nm: x * 1e-3,
                ..Default::default()
            }];
            let status = [WheelStatus {
                step: k,
                wheel_id: 3,
                axis_b: [0.0, 0.0, 1.0],
                ..Default::default()
            }];
            let dipole = DipoleCommand {
                step: k,
                dipole_am2: [x; 3],
                ..Default::default()
            };
            let m = StepMessages {
                step: k,
                sensors: &sensors,
                truth: &truth,
                attitude: &attitude,
                modes: &modes,
                wheel_telemetry: &telemetry,
                wheel_commands: &commands,
                wheel_status: &status,
                dipole: &dipole,
                membership: &[],
            };
            rec.on_step(&m).unwrap();
            sent.push((sensors, truth, commands[0]));
        }
        rec.finish().unwrap();
        let back = Recording::read(&p).unwrap();
        let _ = std::fs::remove_file(&p);
        assert!(back.truncated.is_none());
        let info = &back.topics["/wheel/3/command"];
        assert_eq!(
            (
                info.message_encoding.as_str(),
                info.schema_encoding.as_str()
            ),
            ("cdr", "ros2msg")
        );
        assert_eq!(info.schema, WheelCommand::SCHEMA_NAME);
        assert_eq!(info.schema, "adcs/msg/WheelCommand");
        assert_eq!(info.count, 3);
        let steps = back.by_step();
        for (k, (sensors, truth, command)) in sent.iter().enumerate() {
            let k = k as u64;
            let s: SensorFrame = serde_json::from_value(steps["/sensors"][&k].clone()).unwrap();
            assert_eq!(
                s.gyro_precise_rad_s.map(f64::to_bits),
                sensors.gyro_precise_rad_s.map(f64::to_bits)
            );
            assert_eq!(s, *sensors);
            let t: Truth = serde_json::from_value(steps["/truth"][&k].clone()).unwrap();
            assert_eq!(t, *truth);
            let c: WheelCommand =
                serde_json::from_value(steps["/wheel/3/command"][&k].clone()).unwrap();
            assert_eq!(c.torque_cmd_nm.to_bits(), command.torque_cmd_nm.to_bits());
        }
    }

    /// The defaults of `[recording]`, and a recording decimated by `bus_period_s`: the bus
    /// messages of every third step only, said so in the metadata, and refused by replay.
    #[test]
    fn long_runs_and_bus_period_s_decimate_the_bus_messages() {
        let spec = RecordingSpec::default();
        assert_eq!(spec.every_steps(3600.0, 1.0), Ok((1, 5)));
        assert_eq!(spec.every_steps(36.0 * 3600.0, 1.0), Ok((10, 10)));
        assert_eq!(spec.every_steps(36.0 * 3600.0, 0.5), Ok((20, 20)));
        let full = RecordingSpec {
            bus_period_s: Some(1.0),
            view_period_s: Some(60.0),
        };
        assert_eq!(full.every_steps(36.0 * 3600.0, 1.0), Ok((1, 60)));
        let bad = RecordingSpec {
            bus_period_s: Some(-1.0),
            view_period_s: None,
        };
        assert!(
            bad.every_steps(10.0, 1.0)
                .unwrap_err()
                .contains("bus_period_s")
        );

        let text = format!(
            "{}\n[recording]\nbus_period_s = 3.0\n",
            adcs_scenario::ROLL30_SCENARIO
        );
        let scenario = Scenario::parse("roll30+recording", &text).unwrap();
        let p = path("decimated");
        let mut rec = Recorder::create_for_run(&p, &scenario, "roll30", &text).unwrap();
        let (sensors, truth) = (SensorFrame::default(), Truth::default());
        let (attitude, modes) = (AttitudeBus::default(), ModeState::default());
        for k in 0..7u64 {
            let sensors = SensorFrame { step: k, ..sensors };
            let m = StepMessages {
                step: k,
                sensors: &sensors,
                truth: &truth,
                attitude: &attitude,
                modes: &modes,
                wheel_telemetry: &[],
                wheel_commands: &[],
                wheel_status: &[],
                dipole: &DipoleCommand::default(),
                membership: &[],
            };
            rec.on_step(&m).unwrap();
        }
        rec.finish().unwrap();
        let back = Recording::read(&p).unwrap();
        let _ = std::fs::remove_file(&p);
        assert_eq!(back.metadata[META_BUS_EVERY_STEPS], "3");
        let steps: Vec<u64> = back.by_step()["/sensors"].keys().copied().collect();
        assert_eq!(steps, [0, 3, 6]);
        let err = crate::replay::replay(&back, &scenario, &crate::replay::NodeSel::Ads, true)
            .unwrap_err();
        assert!(err.contains("every 3 steps"), "{err}");
    }

    /// What a `kill -9` leaves: the file as it is on disk mid-run (no summary, the open chunk
    /// partly written or not at all) reads up to its last closed chunk, every CHUNK_STEPS
    /// recorded steps, and says where it stops.
    #[test]
    fn a_recording_cut_mid_run_reads_up_to_its_last_closed_chunk() {
        let p = path("cut");
        let cut = path("cut-copy");
        let mut rec = Recorder::create(&p, 0, &BTreeMap::new()).unwrap();
        let steps = 3 * CHUNK_STEPS + CHUNK_STEPS / 2;
        let (truth, attitude) = (Truth::default(), AttitudeBus::default());
        let (modes, dipole) = (ModeState::default(), DipoleCommand::default());
        for k in 0..steps {
            let sensors = SensorFrame {
                step: k,
                t_ns: k as i64 * 1_000_000_000,
                ..Default::default()
            };
            let m = StepMessages {
                step: k,
                sensors: &sensors,
                truth: &truth,
                attitude: &attitude,
                modes: &modes,
                wheel_telemetry: &[],
                wheel_commands: &[],
                wheel_status: &[],
                dipole: &dipole,
                membership: &[],
            };
            rec.on_step(&m).unwrap();
        }
        // The bytes the OS holds now are what a killed recorder leaves.
        std::fs::copy(&p, &cut).unwrap();
        rec.finish().unwrap();
        let back = Recording::read(&cut).unwrap();
        let full = Recording::read(&p).unwrap();
        let _ = std::fs::remove_file(&p);
        let _ = std::fs::remove_file(&cut);
        let why = back.truncated.clone().unwrap();
        assert!(why.contains("readable up to byte "), "{why}");
        assert_eq!(back.topics["/sensors"].count, 3 * CHUNK_STEPS, "{why}");
        assert_eq!(full.topics["/sensors"].count, steps);
        // The prefix is the full recording's first messages, value for value.
        let (a, b) = (back.by_step(), full.by_step());
        for (k, v) in &a["/sensors"] {
            assert_eq!(v, &b["/sensors"][k], "step {k}");
        }
    }

    /// The steps of a small run with wheels, a membership change and awkward floats: what the
    /// recorder tests below feed in.
    fn synthetic_steps(n: u64) -> Vec<(u64, SensorFrame, Truth, AttitudeBus, ModeState)> {
        (0..n)
            .map(|k| {
                let x = f64::from_bits(0x3ff0_0000_0000_0001 + k);
                (
                    k,
                    SensorFrame {
                        step: k,
                        t_ns: k as i64 * 1_000_000_000,
                        gyro_precise_rad_s: [x, -0.0, 1e-310],
                        ..Default::default()
                    },
                    Truth {
                        step: k,
                        t_ns: k as i64 * 1_000_000_000,
                        q_true_bi: [0.0, 0.0, x.sin(), x.cos()],
                        r_gci_m: [7.0e6, 1.0e3 * x, 0.0],
                        v_gci_m_s: [0.0, 7.5e3, 1.0],
                        ..Default::default()
                    },
                    AttitudeBus {
                        step: k,
                        epsilon: x / 3.0,
                        ..Default::default()
                    },
                    ModeState {
                        step: k,
                        ..Default::default()
                    },
                )
            })
            .collect()
    }

    /// Feeds the synthetic steps to `observer` (wheel 1 always, wheel 2 from step 5 on).
    fn feed(observer: &mut dyn Observer, n: u64) {
        for (k, sensors, truth, attitude, modes) in synthetic_steps(n) {
            let ids: &[u32] = if k < 5 { &[1] } else { &[1, 2] };
            let x = attitude.epsilon;
            let telemetry: Vec<WheelTelemetry> = ids
                .iter()
                .map(|&id| WheelTelemetry {
                    step: k,
                    wheel_id: id,
                    speed_rad_s: x * f64::from(id),
                    ..Default::default()
                })
                .collect();
            let commands: Vec<WheelCommand> = ids
                .iter()
                .map(|&id| WheelCommand {
                    step: k,
                    wheel_id: id,
                    torque_cmd_nm: -x,
                    ..Default::default()
                })
                .collect();
            let status: Vec<WheelStatus> = ids
                .iter()
                .map(|&id| WheelStatus {
                    step: k,
                    wheel_id: id,
                    axis_b: [0.0, f64::from(id).sqrt() / 2.0, 0.5],
                    ..Default::default()
                })
                .collect();
            let membership = if k == 5 {
                vec![adcs_messages::Membership {
                    step: k,
                    ..Default::default()
                }]
            } else {
                Vec::new()
            };
            let dipole = DipoleCommand {
                step: k,
                dipole_am2: [x; 3],
                ..Default::default()
            };
            observer
                .on_step(&StepMessages {
                    step: k,
                    sensors: &sensors,
                    truth: &truth,
                    attitude: &attitude,
                    modes: &modes,
                    wheel_telemetry: &telemetry,
                    wheel_commands: &commands,
                    wheel_status: &status,
                    dipole: &dipole,
                    membership: &membership,
                })
                .unwrap();
        }
    }

    /// The recorder on its own thread writes the file the recorder in line writes, byte for
    /// byte: more steps than several batches, a partial last batch, wheels that join, views.
    #[test]
    fn the_recording_thread_writes_the_same_bytes_as_the_recorder_in_line() {
        let scenario = Scenario::parse("roll30", adcs_scenario::ROLL30_SCENARIO).unwrap();
        let steps = 3 * THREAD_BATCH_STEPS as u64 + 17;
        let (inline, threaded) = (path("inline"), path("threaded"));
        let mut rec =
            Recorder::create_for_run(&inline, &scenario, "roll30", adcs_scenario::ROLL30_SCENARIO)
                .unwrap();
        feed(&mut rec, steps);
        rec.finish().unwrap();
        let rec = Recorder::create_for_run(
            &threaded,
            &scenario,
            "roll30",
            adcs_scenario::ROLL30_SCENARIO,
        )
        .unwrap();
        let mut thread = RecorderThread::spawn(rec).unwrap();
        feed(&mut thread, steps);
        thread.finish().unwrap();
        let (a, b) = (
            std::fs::read(&inline).unwrap(),
            std::fs::read(&threaded).unwrap(),
        );
        let back = Recording::read(&threaded).unwrap();
        let _ = std::fs::remove_file(&inline);
        let _ = std::fs::remove_file(&threaded);
        assert_eq!(back.topics["/sensors"].count, steps);
        assert_eq!(back.topics["/wheel/2/command"].count, steps - 5);
        assert!(a == b, "{} and {} bytes differ", a.len(), b.len());
    }

    /// A message record in a chunk is laid out as the MCAP specification says (opcode 0x05, u64
    /// record length, u16 channel id, u32 sequence, u64 log time, u64 publish time, the data),
    /// with the patched writer (vendor/mcap: one write per record): written uncompressed, the
    /// record bytes built here from the specification appear in the file.
    #[test]
    fn message_records_have_the_mcap_spec_layout() {
        let p = path("spec-layout");
        let file = File::create(&p).unwrap();
        let mut w = mcap::WriteOptions::new()
            .compression(None)
            .create(BufWriter::new(file))
            .unwrap();
        let schema = w.add_schema("s", "jsonschema", b"{}").unwrap();
        let channel = w
            .add_channel(schema, "/t", "json", &BTreeMap::new())
            .unwrap();
        let messages: Vec<(u32, u64, Vec<u8>)> = (0..5u32)
            .map(|i| {
                (
                    i,
                    1_000 + u64::from(i) * 7,
                    format!("{{\"i\":{i}}}").into_bytes(),
                )
            })
            .collect();
        for (sequence, time, data) in &messages {
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: channel,
                    sequence: *sequence,
                    log_time: *time,
                    publish_time: time + 1,
                },
                data,
            )
            .unwrap();
        }
        w.finish().unwrap();
        drop(w);
        let bytes = std::fs::read(&p).unwrap();
        let _ = std::fs::remove_file(&p);
        for (sequence, time, data) in &messages {
            let mut record = vec![0x05u8];
            record.extend_from_slice(&(2u64 + 4 + 8 + 8 + data.len() as u64).to_le_bytes());
            record.extend_from_slice(&channel.to_le_bytes());
            record.extend_from_slice(&sequence.to_le_bytes());
            record.extend_from_slice(&time.to_le_bytes());
            record.extend_from_slice(&(time + 1).to_le_bytes());
            record.extend_from_slice(data);
            assert!(
                bytes.windows(record.len()).any(|w| w == record.as_slice()),
                "message {sequence} not found in the spec's layout"
            );
        }
        let read: Vec<_> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| m.unwrap())
            .map(|m| (m.sequence, m.log_time, m.data.into_owned()))
            .collect();
        assert_eq!(read, messages);
    }

    /// A CDR channel whose layout hash is not this build's is refused, not misread.
    #[test]
    fn a_foreign_layout_hash_is_refused() {
        let schema = mcap::Schema {
            id: 1,
            name: WheelCommand::TYPE_NAME.into(),
            encoding: "ros2msg".into(),
            data: std::borrow::Cow::Owned(WheelCommand::ros2msg().into_bytes()),
        };
        let mut channel = mcap::Channel {
            id: 1,
            topic: "/wheel/1/command".into(),
            schema: Some(std::sync::Arc::new(schema)),
            message_encoding: "cdr".into(),
            metadata: BTreeMap::new(),
        };
        let mut data = Vec::new();
        WheelCommand::default().encode_cdr(&mut data);
        assert!(
            crate::replay::message_value(&channel, &data)
                .unwrap()
                .is_some()
        );
        channel
            .metadata
            .insert("layout_hash".into(), "0123456789abcdef".into());
        let err = crate::replay::message_value(&channel, &data).unwrap_err();
        assert!(err.contains("layout hash"), "{err}");
    }
}
