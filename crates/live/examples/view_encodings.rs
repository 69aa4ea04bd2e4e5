//! Measures what the Foxglove SDK's typed (protobuf) schemas would make of a recording's views
//! (`cargo run --release -p adcs-live --example view_encodings -- run.mcap`).
//!
//! Rewrites the recording twice with the recorder's writer options and chunking (a chunk every
//! [`adcs_recording::format::CHUNK_STEPS`] recorded `/sensors` steps): once as it is (views in
//! JSON), once with `/views/tf`, `/views/scene`, `/views/ground_track` and `/views/sar_target`
//! decoded into the SDK's `FrameTransforms`, `SceneUpdate` and `LocationFix` and encoded in
//! protobuf. Prints the sizes of both files, the views' encoded bytes before compression and the
//! time to write each file. Both files hold the same messages; only the views' encoding differs.

use adcs_recording::format::{CHUNK_BYTES, CHUNK_STEPS, COMPRESSION, COMPRESSION_LEVEL};
use foxglove::Encode;
use foxglove::messages::{FrameTransforms, LocationFix, SceneUpdate};
use std::collections::BTreeMap;
use std::io::Cursor;
use std::time::Instant;

/// The protobuf encoding of a JSON view, with its schema, or `None` for a channel kept as is.
fn typed(schema: &str, json: &[u8]) -> Result<Option<(Vec<u8>, foxglove::Schema)>, String> {
    fn enc<T: Encode + serde::de::DeserializeOwned>(
        json: &[u8],
    ) -> Result<Option<(Vec<u8>, foxglove::Schema)>, String> {
        let mut v: serde_json::Value = serde_json::from_slice(json).map_err(|e| e.to_string())?;
        // Foxglove's JSON gives the covariance type as a number (0 here), the SDK's serde by
        // name; `metadata` is optional for Foxglove, required by the SDK's serde.
        if v.get("position_covariance_type").is_some() {
            v["position_covariance_type"] = "UNKNOWN".into();
            if v.get("metadata").is_none() {
                v["metadata"] = serde_json::Value::Array(Vec::new());
            }
        }
        let msg: T = serde_json::from_value(v).map_err(|e| e.to_string())?;
        let mut buf = Vec::new();
        msg.encode(&mut buf).map_err(|e| e.to_string())?;
        Ok(Some((buf, T::get_schema().ok_or("no schema")?)))
    }
    match schema {
        "foxglove.FrameTransforms" => enc::<FrameTransforms>(json),
        "foxglove.SceneUpdate" => enc::<SceneUpdate>(json),
        "foxglove.LocationFix" => enc::<LocationFix>(json),
        _ => Ok(None),
    }
}

struct Written {
    bytes: usize,
    view_bytes: usize,
    seconds: f64,
}

fn rewrite(input: &[u8], protobuf: bool) -> Result<Written, String> {
    let start = Instant::now();
    let mut out = Cursor::new(Vec::new());
    let mut w = mcap::WriteOptions::new()
        .compression(Some(COMPRESSION))
        .compression_level(COMPRESSION_LEVEL)
        .compression_threads(0)
        .chunk_size(Some(CHUNK_BYTES))
        .profile("adcs")
        .create(&mut out)
        .map_err(|e| e.to_string())?;
    let mut channels: BTreeMap<u16, u16> = BTreeMap::new();
    let mut schemas: BTreeMap<String, u16> = BTreeMap::new();
    let (mut view_bytes, mut steps) = (0usize, 0u64);
    for m in mcap::MessageStream::new(input).map_err(|e| e.to_string())? {
        let m = m.map_err(|e| e.to_string())?;
        let schema = m.channel.schema.as_ref().ok_or("channel without schema")?;
        let converted = if protobuf && m.channel.topic.starts_with("/views/") {
            typed(&schema.name, &m.data).map_err(|e| format!("{}: {e}", m.channel.topic))?
        } else {
            None
        };
        let (data, enc, name, sch_enc, sch_data) = match &converted {
            Some((buf, s)) => (
                &buf[..],
                "protobuf",
                s.name.clone(),
                s.encoding.clone(),
                s.data.to_vec(),
            ),
            None => (
                &m.data[..],
                m.channel.message_encoding.as_str(),
                schema.name.clone(),
                schema.encoding.clone(),
                schema.data.to_vec(),
            ),
        };
        if m.channel.topic.starts_with("/views/") {
            view_bytes += data.len();
        }
        let channel = match channels.get(&m.channel.id) {
            Some(c) => *c,
            None => {
                let s = match schemas.get(&name) {
                    Some(s) => *s,
                    None => {
                        let s = w
                            .add_schema(&name, &sch_enc, &sch_data)
                            .map_err(|e| e.to_string())?;
                        schemas.insert(name.clone(), s);
                        s
                    }
                };
                let c = w
                    .add_channel(s, &m.channel.topic, enc, &m.channel.metadata)
                    .map_err(|e| e.to_string())?;
                channels.insert(m.channel.id, c);
                c
            }
        };
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: channel,
                sequence: m.sequence,
                log_time: m.log_time,
                publish_time: m.publish_time,
            },
            data,
        )
        .map_err(|e| e.to_string())?;
        if m.channel.topic == "/dipole" {
            // The causally last bus message of a step: the recorder's chunking.
            steps += 1;
            if steps.is_multiple_of(CHUNK_STEPS) {
                w.flush().map_err(|e| e.to_string())?;
            }
        }
    }
    w.finish().map_err(|e| e.to_string())?;
    drop(w);
    Ok(Written {
        bytes: out.into_inner().len(),
        view_bytes,
        seconds: start.elapsed().as_secs_f64(),
    })
}

fn main() -> std::process::ExitCode {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: view_encodings RUN.mcap");
        return std::process::ExitCode::from(2);
    };
    let input = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("{path}: {e}");
            return std::process::ExitCode::from(2);
        }
    };
    for protobuf in [false, true] {
        match rewrite(&input, protobuf) {
            Ok(w) => println!(
                "{:9} file {:>12} bytes, views {:>11} bytes before compression, written in {:.2} s",
                if protobuf { "protobuf" } else { "json" },
                w.bytes,
                w.view_bytes,
                w.seconds
            ),
            Err(e) => {
                eprintln!("{path}: {e}");
                return std::process::ExitCode::from(1);
            }
        }
    }
    std::process::ExitCode::SUCCESS
}
