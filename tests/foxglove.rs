//! `adcs run --foxglove`: a WebSocket client on loopback, speaking the Foxglove protocol as the
//! Foxglove app does, sees the views and the bus channels advertised while a paced run goes,
//! receives the messages of the channels it subscribed to (the same bytes the recording holds)
//! and nothing else, also the scene written before it connected; and the run's recording and
//! time series are byte-identical to those of the same run without `--foxglove`. Both
//! transports: in process the `adcs` process serves, over ipc the recorder node.

mod common;

use common::{describe, out_dir, run, shortened};
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use tungstenite::Message;
use tungstenite::client::IntoClientRequest;

/// The subprotocol of the Foxglove SDK 0.30 server (the app offers it; the older
/// `foxglove.websocket.v1` of the first servers is not accepted by this one).
const SUBPROTOCOL: &str = "foxglove.sdk.v1";
/// Opcode of a binary `MessageData` frame.
const MESSAGE_DATA: u8 = 1;
/// Long enough to connect and receive on a loaded machine; the run is paced to last this long.
const RUN_S: f64 = 300.0;
const SPEED: &str = "20";

/// An advertised channel.
#[derive(Debug, Clone)]
struct Advertised {
    id: u64,
    encoding: String,
    schema_name: String,
}

/// What the client saw: advertised channels by topic, and the messages received by topic
/// (log time, payload).
#[derive(Default)]
struct Seen {
    channels: BTreeMap<String, Advertised>,
    messages: BTreeMap<String, Vec<(u64, Vec<u8>)>>,
}

/// Starts `adcs run` with `--foxglove 127.0.0.1:0` and returns it with the address it prints.
fn start_live(scenario: &str, out: &Path, transport: &str) -> (std::process::Child, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_adcs"))
        .args([
            "run",
            scenario,
            "--out",
            &out.display().to_string(),
            "--transport",
            transport,
            "--speed",
            SPEED,
            "--foxglove",
            "127.0.0.1:0",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("adcs runs");
    let stderr = child.stderr.take().expect("piped");
    let (tx, rx) = std::sync::mpsc::channel();
    // Drained to the end in its own thread (a full pipe would block the run).
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if let Some(i) = line.find("ws://") {
                let url: String = line[i..]
                    .chars()
                    .take_while(|c| !c.is_whitespace())
                    .collect();
                let _ = tx.send(url);
            }
            eprintln!("[adcs] {line}");
        }
    });
    let url = rx
        .recv_timeout(Duration::from_secs(120))
        .expect("adcs prints the address of the live view");
    (child, url)
}

/// Connects, subscribes to the `wanted` topics once they are advertised and collects until each
/// has its number of messages (or the server closes).
fn watch(url: &str, wanted: &[(&str, usize)]) -> Seen {
    let host_port = url.trim_start_matches("ws://");
    let stream = TcpStream::connect(host_port).expect("connects on loopback");
    stream
        .set_read_timeout(Some(Duration::from_secs(60)))
        .unwrap();
    let mut request = url.into_client_request().unwrap();
    request
        .headers_mut()
        .insert("Sec-WebSocket-Protocol", SUBPROTOCOL.parse().unwrap());
    let (mut ws, response) = tungstenite::client(request, stream).expect("handshake");
    assert_eq!(
        response.headers()["sec-websocket-protocol"],
        SUBPROTOCOL,
        "negotiated subprotocol"
    );
    let mut seen = Seen::default();
    let mut subscriptions: BTreeMap<u32, String> = BTreeMap::new();
    let deadline = Instant::now() + Duration::from_secs(180);
    while Instant::now() < deadline {
        let done = wanted
            .iter()
            .all(|(t, n)| seen.messages.get(*t).is_some_and(|m| m.len() >= *n));
        if done {
            break;
        }
        let msg = match ws.read() {
            Ok(m) => m,
            Err(e) => {
                eprintln!("client: connection ended: {e}");
                break;
            }
        };
        match msg {
            Message::Text(text) => {
                let v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
                if v["op"] != "advertise" {
                    continue;
                }
                let mut new = Vec::new();
                for c in v["channels"].as_array().expect("channels") {
                    let topic = c["topic"].as_str().expect("topic").to_string();
                    let a = Advertised {
                        id: c["id"].as_u64().expect("id"),
                        encoding: c["encoding"].as_str().unwrap_or_default().into(),
                        schema_name: c["schemaName"].as_str().unwrap_or_default().into(),
                    };
                    if wanted.iter().any(|(t, _)| *t == topic) {
                        let sub = subscriptions.len() as u32 + 1;
                        subscriptions.insert(sub, topic.clone());
                        new.push(serde_json::json!({"id": sub, "channelId": a.id}));
                    }
                    seen.channels.insert(topic, a);
                }
                if !new.is_empty() {
                    let subscribe = serde_json::json!({"op": "subscribe", "subscriptions": new});
                    ws.send(Message::text(subscribe.to_string()))
                        .expect("subscribes");
                }
            }
            Message::Binary(data) if data.first() == Some(&MESSAGE_DATA) => {
                assert!(data.len() >= 13, "MessageData header");
                let sub = u32::from_le_bytes(data[1..5].try_into().unwrap());
                let time = u64::from_le_bytes(data[5..13].try_into().unwrap());
                let topic = subscriptions
                    .get(&sub)
                    .unwrap_or_else(|| panic!("a message for subscription {sub}, never made"));
                seen.messages
                    .entry(topic.clone())
                    .or_default()
                    .push((time, data[13..].to_vec()));
            }
            Message::Close(_) => break,
            _ => {}
        }
    }
    let _ = ws.close(None);
    seen
}

/// Every message of `topic` in the recording, by log time.
fn recorded(mcap_path: &Path, topic: &str) -> BTreeMap<u64, Vec<u8>> {
    let bytes = std::fs::read(mcap_path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == topic)
        .map(|m| (m.log_time, m.data.to_vec()))
        .collect()
}

fn live_view_of(transport: &str) {
    let dir = out_dir(&format!("foxglove-{transport}"));
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = shortened("roll30.toml", RUN_S, &dir);
    let live_out = dir.join("live");
    let (mut child, url) = start_live(&scenario, &live_out, transport);
    // The scene is written once in this run (step 0, no membership change): it comes latched.
    let wanted = [("/views/plot", 3), ("/views/scene", 1), ("/truth", 3)];
    let seen = watch(&url, &wanted);
    let status = child.wait().unwrap();
    assert!(status.success(), "adcs run --foxglove: {status}");

    // Advertised: every view and the bus channels, with the file's encodings and schemas.
    let expect = [
        ("/views/tf", "json", "foxglove.FrameTransforms"),
        ("/views/scene", "json", "foxglove.SceneUpdate"),
        ("/views/ground_track", "json", "foxglove.LocationFix"),
        ("/views/plot", "json", "adcs.PlotValues"),
        ("/truth", "cdr", "adcs/msg/Truth"),
        ("/sensors", "cdr", "adcs/msg/SensorFrame"),
        ("/attitude", "cdr", "adcs/msg/AttitudeBus"),
        ("/dipole", "cdr", "adcs/msg/DipoleCommand"),
        ("/wheel/1/telemetry", "cdr", "adcs/msg/WheelTelemetry"),
    ];
    for (topic, encoding, schema) in expect {
        let a = seen
            .channels
            .get(topic)
            .unwrap_or_else(|| panic!("{topic} not advertised: {:?}", seen.channels.keys()));
        assert_eq!(
            (a.encoding.as_str(), a.schema_name.as_str()),
            (encoding, schema)
        );
    }
    // Received: each subscribed channel, the same bytes at the same times as the recording.
    let mcap_path = live_out.join("run.mcap");
    for (topic, n) in wanted {
        let got = seen.messages.get(topic).map_or(&[][..], Vec::as_slice);
        assert!(got.len() >= n, "{topic}: {} messages received", got.len());
        let file = recorded(&mcap_path, topic);
        for (time, data) in got {
            assert_eq!(
                file.get(time),
                Some(data),
                "{topic} at {time}: not the recorded bytes"
            );
        }
    }
    let plot: serde_json::Value =
        serde_json::from_slice(&seen.messages["/views/plot"][0].1).unwrap();
    assert!(plot["t_s"].as_f64().is_some(), "{plot}");
    // The scene is written at step 0, before any client can subscribe: it came latched.
    let first_scene = *recorded(&mcap_path, "/views/scene").keys().next().unwrap();
    assert!(
        seen.messages["/views/scene"]
            .iter()
            .any(|(t, _)| *t == first_scene),
        "the scene of step 0 is sent to a client that subscribes later"
    );
    // Unsubscribed channels were not sent (a message of one would have failed above).
    assert!(!seen.messages.contains_key("/sensors"));

    // The same run without a live view: the same recording and time series, byte for byte.
    let plain_out = dir.join("plain");
    let args = [
        "run",
        &scenario,
        "--out",
        &plain_out.display().to_string(),
        "--transport",
        transport,
    ];
    let out = run(&args);
    for file in ["run.mcap", "timeseries.csv"] {
        let a = std::fs::read(live_out.join(file)).unwrap();
        let b = std::fs::read(plain_out.join(file)).unwrap();
        assert!(!a.is_empty());
        assert!(
            a == b,
            "{file} differs with --foxglove\n{}",
            describe(&args, &out)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_live_client_sees_views_and_subscribed_bus_channels_in_process() {
    live_view_of("inproc");
}

#[test]
fn a_live_client_sees_views_and_subscribed_bus_channels_over_ipc() {
    live_view_of("ipc");
}

/// A bad address is bad input (exit 2), named with the way to write it; a port in use is only
/// a warning: the run goes on without a live view.
#[test]
fn a_bad_address_is_refused_and_a_busy_port_does_not_fail_the_run() {
    let dir = out_dir("foxglove-addr");
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = shortened("roll30.toml", 20.0, &dir);
    let args = ["run", "--foxglove", "roll30"];
    let out = common::adcs(&args);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&args, &out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("expected HOST:PORT") && err.contains("--foxglove="),
        "{err}"
    );

    let busy = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = busy.local_addr().unwrap().to_string();
    let out_path = dir.join("busy").display().to_string();
    let args = ["run", &scenario, "--out", &out_path, "--foxglove", &addr];
    let out = run(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("warning: no live view") && err.contains(&addr),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
