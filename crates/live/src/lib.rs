//! The live view of a run: `adcs run … --foxglove [ADDR]` serves what the recorder writes to
//! the Foxglove app over the Foxglove WebSocket protocol, through the Foxglove SDK's server.
//!
//! # What is served
//! Every channel of the run's recording, with its topic, schema, encoding and bytes: the views
//! (`/views/*`, JSON with Foxglove's well-known schemas and `adcs.PlotValues`), the bus channels
//! (`/truth`, `/sensors`, `/wheel/ID/telemetry`, …, CDR with `ros2msg` schemas), `/membership`
//! and `/nodes`. A client sees the same topics as a reader of the file, so the layout
//! `foxglove/adcs.json` works with either. Message times are the simulated time, as in the file.
//! The live view is fed by the [`adcs_recording::Recorder`] ([`LiveSink`]), so it shows what is
//! recorded: on runs whose bus messages are decimated (`[recording] bus_period_s`, the default
//! beyond 6 h) the bus channels come at that period, the views at theirs.
//!
//! # Cost, and slow clients
//! Every channel is advertised, but the SDK sends a channel's messages only to the clients
//! subscribed to it: a message of a channel nobody subscribed to costs one vector index and one
//! atomic load (`RawChannel::log` finds no sink) on the recording thread, and no copy. A
//! subscribed message is copied into each subscribed client's bounded queue
//! ([`CLIENT_BACKLOG_MESSAGES`]) and written to the socket by the SDK's own threads; when a
//! client reads slower than the run writes, the SDK drops the oldest queued messages of that
//! client (it logs "outbox for client … full") and never blocks the sender. So a live view can
//! neither slow a run down by more than that copy nor fail it: a port that cannot be bound is a
//! warning and the run goes on without a live view. It reads what the recorder wrote and
//! changes nothing in the file.
//!
//! # Late clients
//! The scene (`/views/scene`) is written seldom (on changes, and every
//! [`adcs_recording::views::SCENE_PERIOD_S`]); its last message is sent again, with its original
//! time, after a client subscribes to it ([`LATCHED_TOPICS`]), so the 3D panel of a client that
//! connects mid-run shows the spacecraft at once.

use adcs_recording::recorder::LiveSink;
use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{Context, PartialMetadata, RawChannel, Schema, WebSocketServerHandle};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// Where `--foxglove` without an address listens: the Foxglove app's default for a local
/// WebSocket connection.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// Messages queued per client before the oldest are dropped (the SDK's default).
pub const CLIENT_BACKLOG_MESSAGES: usize = 1024;

/// Topics whose last message is sent again when a client subscribes (see "Late clients").
pub const LATCHED_TOPICS: &[&str] = &["/views/scene"];

/// `HOST:PORT` of `--foxglove` (port 0: one the system chooses).
///
/// # Errors
/// Not `HOST:PORT` with a port number.
pub fn parse_addr(addr: &str) -> Result<(String, u16), String> {
    let expected = "expected HOST:PORT (e.g. 127.0.0.1:8765; port 0 lets the system choose one)";
    let (host, port) = addr
        .rsplit_once(':')
        .ok_or_else(|| format!("--foxglove {addr:?}: {expected}"))?;
    let port = port
        .parse::<u16>()
        .map_err(|_| format!("--foxglove {addr:?}: port {port:?} is not a number; {expected}"))?;
    // `[::1]:8765`: the brackets belong to the URL, not to the host name.
    let host = host.trim_start_matches('[').trim_end_matches(']');
    if host.is_empty() {
        return Err(format!("--foxglove {addr:?}: no host; {expected}"));
    }
    Ok((host.to_string(), port))
}

/// The SDK channel ids of the latched topics, shared with the listener (added on the recording
/// thread, read on the SDK's).
#[derive(Clone, Default)]
struct LatchedIds(Arc<Mutex<Vec<u64>>>);

impl LatchedIds {
    fn add(&self, id: u64) {
        if let Ok(mut ids) = self.0.lock() {
            ids.push(id);
        }
    }
    fn contains(&self, id: u64) -> bool {
        self.0.lock().map(|ids| ids.contains(&id)).unwrap_or(false)
    }
}

/// Raises a flag when a client subscribes to a latched channel.
struct Listener {
    latched_ids: LatchedIds,
    resend: Arc<AtomicBool>,
}

impl ServerListener for Listener {
    fn on_subscribe(&self, _client: Client, channel: ChannelView) {
        if self.latched_ids.contains(u64::from(channel.id())) {
            self.resend.store(true, Ordering::Release);
        }
    }
}

/// The last message of a latched channel.
struct Latched {
    channel: Arc<RawChannel>,
    data: Vec<u8>,
    log_time_ns: u64,
}

/// A Foxglove WebSocket server fed by a recorder.
pub struct LiveServer {
    context: Arc<Context>,
    handle: Option<WebSocketServerHandle>,
    url: String,
    /// Schemas by MCAP schema id.
    schemas: BTreeMap<u16, Schema>,
    /// Channels by MCAP channel id (`None`: not served).
    channels: Vec<Option<Arc<RawChannel>>>,
    /// MCAP channel id → last message, for [`LATCHED_TOPICS`].
    latched: BTreeMap<u16, Latched>,
    latched_ids: LatchedIds,
    /// A client subscribed to a latched channel since the last message.
    resend: Arc<AtomicBool>,
}

impl LiveServer {
    /// Starts a server listening on `host:port` (its own threads).
    ///
    /// # Errors
    /// The address cannot be bound (in use, not local, …).
    pub fn start(host: &str, port: u16) -> Result<Self, String> {
        let context = Context::new();
        let resend = Arc::new(AtomicBool::new(false));
        let latched_ids = LatchedIds::default();
        let handle = context
            .websocket_server()
            .name(format!("adcs {}", env!("CARGO_PKG_VERSION")))
            .bind(host, port)
            .message_backlog_size(CLIENT_BACKLOG_MESSAGES)
            .listener(Arc::new(Listener {
                latched_ids: latched_ids.clone(),
                resend: Arc::clone(&resend),
            }))
            .start_blocking()
            .map_err(|e| format!("--foxglove {host}:{port}: {e}"))?;
        let shown = if host.contains(':') {
            format!("[{host}]")
        } else {
            host.to_string()
        };
        Ok(Self {
            context,
            url: format!("ws://{shown}:{}", handle.port()),
            handle: Some(handle),
            schemas: BTreeMap::new(),
            channels: Vec::new(),
            latched: BTreeMap::new(),
            latched_ids,
            resend,
        })
    }

    /// Starts a server on `addr` (`HOST:PORT`), or says why not on stderr as a warning of
    /// `program` (a live view never fails a run); prints where the Foxglove app connects.
    pub fn start_or_warn(program: &str, addr: &str) -> Option<Self> {
        let started = parse_addr(addr).and_then(|(host, port)| Self::start(&host, port));
        match started {
            Ok(server) => {
                eprintln!(
                    "{program}: live view on {} (Foxglove: Open connection → Foxglove WebSocket)",
                    server.url()
                );
                Some(server)
            }
            Err(e) => {
                eprintln!("{program}: warning: no live view: {e}");
                None
            }
        }
    }

    /// The address a client connects to, `ws://HOST:PORT` (the port bound, also when 0 was
    /// asked).
    pub fn url(&self) -> &str {
        &self.url
    }

    fn resend_latched(&self) {
        for l in self.latched.values() {
            l.channel
                .log_with_meta(&l.data, PartialMetadata::with_log_time(l.log_time_ns));
        }
    }
}

impl LiveSink for LiveServer {
    fn add_schema(&mut self, id: u16, name: &str, encoding: &str, data: &[u8]) {
        self.schemas
            .insert(id, Schema::new(name, encoding, data.to_vec()));
    }

    fn add_channel(
        &mut self,
        id: u16,
        schema_id: u16,
        topic: &str,
        message_encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) {
        let built = self
            .context
            .channel_builder(topic)
            .message_encoding(message_encoding)
            .schema(self.schemas.get(&schema_id).cloned())
            .metadata(metadata.clone())
            .build_raw();
        let channel = match built {
            Ok(c) => c,
            Err(e) => {
                eprintln!("adcs: warning: live view: channel {topic} not served: {e}");
                return;
            }
        };
        if LATCHED_TOPICS.contains(&topic) {
            self.latched_ids.add(u64::from(channel.id()));
            self.latched.insert(
                id,
                Latched {
                    channel: Arc::clone(&channel),
                    data: Vec::new(),
                    log_time_ns: 0,
                },
            );
        }
        let index = usize::from(id);
        if self.channels.len() <= index {
            self.channels.resize(index + 1, None);
        }
        self.channels[index] = Some(channel);
    }

    fn publish(&mut self, channel_id: u16, log_time_ns: u64, data: &[u8]) {
        if let Some(l) = self.latched.get_mut(&channel_id) {
            l.data.clear();
            l.data.extend_from_slice(data);
            l.log_time_ns = log_time_ns;
        }
        if self.resend.swap(false, Ordering::Acquire) {
            self.resend_latched();
        }
        if let Some(Some(channel)) = self.channels.get(usize::from(channel_id)) {
            // No subscriber: `log` returns after one atomic load.
            channel.log_with_meta(data, PartialMetadata::with_log_time(log_time_ns));
        }
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        // Clients are told the server stops; waits for the SDK's tasks to end.
        if let Some(handle) = self.handle.take() {
            handle.stop().wait_blocking();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addresses_are_host_and_port() {
        assert_eq!(parse_addr("127.0.0.1:8765"), Ok(("127.0.0.1".into(), 8765)));
        assert_eq!(parse_addr("localhost:0"), Ok(("localhost".into(), 0)));
        assert_eq!(parse_addr("[::1]:9000"), Ok(("::1".into(), 9000)));
        for bad in ["roll30", "127.0.0.1:x", ":8765", "h:70000"] {
            let e = parse_addr(bad).unwrap_err();
            assert!(e.contains("expected HOST:PORT"), "{bad}: {e}");
        }
    }

    /// A port in use is an error of `start`, a warning of `start_or_warn`.
    #[test]
    fn a_port_in_use_is_refused_with_its_address() {
        let first = LiveServer::start("127.0.0.1", 0).unwrap();
        let port: u16 = first.url().rsplit(':').next().unwrap().parse().unwrap();
        assert_ne!(port, 0);
        let e = LiveServer::start("127.0.0.1", port).err().unwrap();
        assert!(e.contains(&format!("127.0.0.1:{port}")), "{e}");
        assert!(LiveServer::start_or_warn("test", &format!("127.0.0.1:{port}")).is_none());
    }
}
