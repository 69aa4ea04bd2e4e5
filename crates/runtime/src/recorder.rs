//! MCAP recording of every bus message, every membership change and the run's metadata.
//!
//! Each message type is one channel per instance (`/wheel/3/command`, …) with a `jsonschema`
//! schema derived from the message's fields and `json` messages, so Foxglove and the `mcap`
//! CLI can open and plot the file. Chunks are zstd-compressed; a chunk is closed every
//! [`CHUNK_BYTES`], so a recorder killed mid-run leaves a file readable up to its last complete
//! chunk.
//!
//! Message times are the simulated time (scenario start epoch + step·dt) in Unix nanoseconds:
//! the same scenario and seed give the same bytes, run after run.
//!
//! A recording made for a run ([`Recorder::create_for_run`]) also carries the scenario text it
//! ran (metadata `run`, key `scenario_toml`, read back by [`crate::replay`]) and the Foxglove
//! views of [`crate::views`] (`/views/*`), written every [`crate::views::VIEW_PERIOD_S`], and the
//! node lifecycle log of [`crate::lifecycle`] (`/nodes`: which node started, stopped or was lost
//! at which step).
//!
//! # Size
//! The bus messages are full-precision `f64`s of noisy signals at every step: they are what
//! bit-exact replay needs, and they set the size (about 4 MB per simulated hour with four wheels
//! at 1 s; see `docs/recordings.md`). Message index records are kept (16 bytes per message, a
//! fifth of the file): indexed readers (Foxglove, the Python `mcap` reader) find messages
//! through them and see none without.

use crate::engine::{Observer, StepMessages};
use crate::lifecycle::{NodeEvent, NodeLog};
use crate::replay::{META_SCENARIO, META_SCENARIO_TOML, META_SEED};
use crate::scenario::Scenario;
use crate::views::{self, ViewContext};
use adcs_environment::Epoch;
use adcs_messages::BusMessage;
use serde::Serialize;
use serde_json::{Map, Value, json};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

/// Uncompressed bytes per chunk.
pub const CHUNK_BYTES: u64 = 1 << 20;

/// What a scene shows: wings deployed, and `(id, axis, node on the bus)` of every wheel seen.
type SceneState = (bool, Vec<(u32, [f64; 3], bool)>);

/// Writes a run to MCAP.
pub struct Recorder {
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
    /// What the last scene showed: `(deployed, axes)`.
    last_scene: Option<SceneState>,
    /// Step of the last scene written.
    last_scene_step: u64,
    /// The node lifecycle log written to `/nodes` (see [`crate::lifecycle`]).
    nodes: NodeLog,
    /// Simulation time of the last step recorded \[ns\].
    last_t_ns: i64,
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

/// A JSON schema for a message: every field typed from the serialised zero value.
fn schema_of<T: Serialize + Default>(title: &str) -> Value {
    fn type_of(v: &Value) -> Value {
        match v {
            Value::Array(items) => json!({
                "type": "array",
                "items": items.first().map_or(json!({}), type_of),
            }),
            Value::Number(n) if n.is_f64() => json!({"type": "number"}),
            Value::Number(_) => json!({"type": "integer"}),
            Value::Bool(_) => json!({"type": "boolean"}),
            Value::String(_) => json!({"type": "string"}),
            Value::Object(fields) => json!({
                "type": "object",
                "properties": fields.iter().map(|(k, v)| (k.clone(), type_of(v))).collect::<Map<_, _>>(),
            }),
            Value::Null => json!({}),
        }
    }
    let mut schema = serde_json::to_value(T::default()).map_or(json!({}), |v| type_of(&v));
    if let Value::Object(o) = &mut schema {
        o.insert("title".into(), Value::String(title.into()));
    }
    schema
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
            .compression(Some(mcap::Compression::Zstd))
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
            writer,
            channels: BTreeMap::new(),
            schemas: BTreeMap::new(),
            start_unix_ns,
            views: None,
            axes: BTreeMap::new(),
            last_scene: None,
            last_scene_step: 0,
            nodes: NodeLog::new(&[]),
            last_t_ns: 0,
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
        let start_unix_ns = u64::try_from(unix_ns).unwrap_or(0);
        let mut recorder = Self::create(path, start_unix_ns, &meta)?;
        let dt_s = scenario.simulation.dt_s;
        let every = |period_s: f64| ((period_s / dt_s).round() as u64).max(1);
        let mut wheel_names: Vec<(u32, String)> = scenario
            .devices
            .wheels
            .iter()
            .map(|w| (w.id, w.name.clone()))
            .collect();
        let mut deploy_steps = Vec::new();
        for e in &scenario.timeline {
            match e {
                crate::scenario::TimelineEvent::AddWheel { wheel, .. } => {
                    wheel_names.push((wheel.id, wheel.name.clone()));
                }
                crate::scenario::TimelineEvent::Deploy { t_s } => {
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
            every_steps: every(views::VIEW_PERIOD_S),
            scene_every_steps: every(views::SCENE_PERIOD_S),
            deployed_at_start: scenario.spacecraft.deployed,
            deploy_steps,
            wheel_names,
        });
        Ok(recorder)
    }

    /// Writes a JSON view message on `topic` with the schema `schema_name` (a Foxglove
    /// well-known type or an `adcs.*` one).
    fn write_view(
        &mut self,
        topic: &str,
        schema_name: &'static str,
        schema: impl FnOnce() -> Value,
        t_ns: i64,
        msg: &Value,
    ) -> Result<(), String> {
        let mut msg = msg.clone();
        views::round_view(&mut msg);
        self.write_json(topic, schema_name, schema, t_ns, &msg)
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
        self.write_encoded(topic, schema_name, schema, BTreeMap::new, t_ns, &data)
    }

    /// Writes encoded JSON `data` on `topic`, registering the schema `schema_name` and the
    /// channel (with `channel_meta`) on first use. Every channel of the file goes through here.
    fn write_encoded(
        &mut self,
        topic: &str,
        schema_name: &'static str,
        schema: impl FnOnce() -> Value,
        channel_meta: impl FnOnce() -> BTreeMap<String, String>,
        t_ns: i64,
        data: &[u8],
    ) -> Result<(), String> {
        let schema_id = match self.schemas.get(schema_name) {
            Some(id) => *id,
            None => {
                let id = self
                    .writer
                    .add_schema(schema_name, "jsonschema", schema().to_string().as_bytes())
                    .map_err(|e| e.to_string())?;
                self.schemas.insert(schema_name, id);
                id
            }
        };
        let (channel_id, sequence) = match self.channels.get_mut(topic) {
            Some((id, seq)) => {
                *seq += 1;
                (*id, *seq)
            }
            None => {
                let id = self
                    .writer
                    .add_channel(schema_id, topic, "json", &channel_meta())
                    .map_err(|e| e.to_string())?;
                self.channels.insert(topic.to_string(), (id, 0));
                (id, 0)
            }
        };
        let time = self.start_unix_ns.saturating_add_signed(t_ns);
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
        let Some(ctx) = self.views.clone() else {
            return Ok(());
        };
        let t = m.sensors.t_ns;
        let unix_ns = self.start_unix_ns.saturating_add_signed(t);
        // Scene: on every change of deployment or wheel membership, and periodically.
        for a in self.axes.values_mut() {
            a.1 = false;
        }
        for s in m.wheel_status {
            self.axes.insert(s.wheel_id, (s.axis_b, true));
        }
        let axes: Vec<(u32, [f64; 3], bool)> = self
            .axes
            .iter()
            .map(|(id, (a, on))| (*id, *a, *on))
            .collect();
        let shown = (ctx.deployed(m.step), axes);
        let periodic = m.step >= self.last_scene_step + ctx.scene_every_steps;
        if self.last_scene.as_ref() != Some(&shown) || periodic {
            let scene = views::scene(&ctx, m.step, unix_ns, &shown.1);
            self.write_view(
                "/views/scene",
                "foxglove.SceneUpdate",
                || views::foxglove_schema("foxglove.SceneUpdate"),
                t,
                &scene,
            )?;
            self.last_scene = Some(shown);
            self.last_scene_step = m.step;
        }
        if !m.step.is_multiple_of(ctx.every_steps) {
            return Ok(());
        }
        if let Some(tf) = views::frame_transforms(m, unix_ns) {
            self.write_view(
                "/views/tf",
                "foxglove.FrameTransforms",
                || views::foxglove_schema("foxglove.FrameTransforms"),
                t,
                &tf,
            )?;
        }
        let r = nalgebra::Vector3::from(m.truth.r_gci_m);
        let fix = views::ground_track(&r, unix_ns);
        self.write_view(
            "/views/ground_track",
            "foxglove.LocationFix",
            || views::foxglove_schema("foxglove.LocationFix"),
            t,
            &fix,
        )?;
        let scanning = m.modes.valid & adcs_messages::ModeState::VALID_MODES != 0
            && m.modes.sub_states.get(views::MISSION_MACHINE) == Some(&views::SAR_SCAN_STATE);
        if scanning
            && let Ok(q) = adcs_attitude::from_thesis(m.truth.q_true_bi)
            && let Some(target) = views::sar_target(&r, &q, unix_ns)
        {
            self.write_view(
                "/views/sar_target",
                "foxglove.LocationFix",
                || views::foxglove_schema("foxglove.LocationFix"),
                t,
                &target,
            )?;
        }
        let plot = views::plot_values(&ctx, m);
        self.write_view(
            "/views/plot",
            "adcs.PlotValues",
            views::plot_values_schema,
            t,
            &plot,
        )
    }

    fn write<T: BusMessage + Serialize + Default>(
        &mut self,
        topic: &str,
        t_ns: i64,
        msg: &T,
    ) -> Result<(), String> {
        let data = serde_json::to_vec(msg).map_err(|e| e.to_string())?;
        self.write_encoded(
            topic,
            T::TYPE_NAME,
            || schema_of::<T>(T::TYPE_NAME),
            || {
                let mut meta = BTreeMap::new();
                meta.insert("layout_hash".into(), format!("{:016x}", T::LAYOUT_HASH));
                meta
            },
            t_ns,
            &data,
        )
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
        self.write("/sensors", t, m.sensors)?;
        self.write("/truth", t, m.truth)?;
        self.write("/attitude", t, m.attitude)?;
        self.write("/modes", t, m.modes)?;
        for w in m.wheel_telemetry {
            self.write(&format!("/wheel/{}/telemetry", w.wheel_id), t, w)?;
        }
        for w in m.wheel_commands {
            self.write(&format!("/wheel/{}/command", w.wheel_id), t, w)?;
        }
        for w in m.wheel_status {
            self.write(&format!("/wheel/{}/status", w.wheel_id), t, w)?;
        }
        self.write("/dipole", t, m.dipole)?;
        self.write_views(m)
    }
}

/// Sends each step to several observers in order.
pub struct Fanout<'a>(pub Vec<&'a mut dyn Observer>);

impl Observer for Fanout<'_> {
    fn on_step(&mut self, m: &StepMessages<'_>) -> Result<(), String> {
        self.0.iter_mut().try_for_each(|o| o.on_step(m))
    }
}
