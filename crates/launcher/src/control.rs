//! The hot-plug control protocol between `adcs wheel add/remove` and the launcher of a run.
//!
//! # On disk
//! A request is a JSON object in `RUNS/<run id>.ctl/<name>.req` (see [`crate::registry`]):
//! `{"version": 1, "op": "add", "axis": [x, y, z], "name": …, "id": …, "exec": …, "external": …}`
//! or `{"version": 1, "op": "remove", "name": …}`. The launcher answers with
//! `<name>.reply`, `{"version": 1, "ok": true|false, "message": "…"}`, and removes the request.
//! Both are written under a temporary name and renamed, so neither side reads half a file.
//!
//! # Versions
//! [`PROTOCOL_VERSION`] is 1. A request without `version` is read as version 1 (the requests of
//! the adcs builds before the protocol had a version); a request of another version, an unknown
//! `op` or a field that is missing, unknown or of the wrong type is refused with a reply that
//! names the request file and the field ([`ProtocolError`]), never ignored.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use thiserror::Error;

use crate::LaunchError;
use crate::registry;

/// The version of the control protocol this build writes and reads.
pub const PROTOCOL_VERSION: u32 = 1;

/// How often the launcher looks for requests (a request is answered within about this, plus
/// one step of a run paced slower than that).
pub const POLL_PERIOD: Duration = Duration::from_millis(50);

/// How long a client waits for the launcher's answer.
pub const REPLY_TIMEOUT: Duration = Duration::from_secs(10);

/// A request to the launcher of a running ipc run.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "op", rename_all = "snake_case")]
pub enum Request {
    /// `adcs wheel add`: hot-plug a new wheel.
    Add(AddWheel),
    /// `adcs wheel remove`: take a wheel's node off the bus.
    Remove(RemoveWheel),
}

/// The fields of [`Request::Add`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AddWheel {
    /// Spin axis in body axes (normalised by the launcher's wheel check).
    pub axis: [f64; 3],
    /// Wheel name (default `rw<id>`); must be new in the run.
    #[serde(default)]
    pub name: Option<String>,
    /// Wheel id (default: one more than the largest of the run); must be new in the run.
    #[serde(default)]
    pub id: Option<u32>,
    /// A command started instead of `adcs-wheel` (through `sh -c`, the node's arguments appended).
    #[serde(default)]
    pub exec: Option<String>,
    /// Start nothing: the caller starts the wheel's process and the launcher accepts its join.
    #[serde(default)]
    pub external: bool,
}

/// The fields of [`Request::Remove`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RemoveWheel {
    /// Wheel name.
    pub name: String,
}

/// The launcher's answer to a [`Request`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reply {
    /// The request was carried out (or, for an add, its wheel joined).
    pub ok: bool,
    /// What happened, or why it was refused.
    pub message: String,
}

/// A request or reply file that is not one of this protocol.
#[derive(Debug, Error)]
pub enum ProtocolError {
    /// The file could not be read.
    #[error("cannot read it: {source}")]
    Read {
        /// The system's answer.
        source: std::io::Error,
    },
    /// Not a JSON object.
    #[error("not a JSON object: {source}")]
    NotJson {
        /// The parser's answer.
        source: serde_json::Error,
    },
    /// Another version of the protocol.
    #[error(
        "field `version`: {found}, expected {PROTOCOL_VERSION} (the control protocol of this \
         adcs build; are the client and the launcher different builds?)"
    )]
    Version {
        /// The version found, as JSON.
        found: String,
    },
    /// A request without `op`.
    #[error("field `op` is missing (expected \"add\" or \"remove\")")]
    MissingOp,
    /// A request this launcher does not know.
    #[error(
        "field `op`: {found} is not a request this launcher knows (expected \"add\" or \"remove\")"
    )]
    UnknownOp {
        /// The `op` found, as JSON.
        found: String,
    },
    /// A field of the wrong type or value.
    #[error("field `{field}`: {source}")]
    Field {
        /// The field's path (`axis`, `axis[1]`, `id`).
        field: String,
        /// What was expected.
        source: serde_json::Error,
    },
    /// A field missing or unknown (the parser's message names it).
    #[error("{source}")]
    Fields {
        /// The parser's message.
        source: serde_json::Error,
    },
}

/// A request file the launcher could not read as a [`Request`].
#[derive(Debug, Error)]
#[error("request {}: {source}", path.display())]
pub struct MalformedRequest {
    /// The request file.
    pub path: PathBuf,
    /// What is wrong with it.
    pub source: ProtocolError,
}

/// A value with the protocol's version, as it is written.
#[derive(Serialize)]
struct Versioned<'a, T: Serialize> {
    version: u32,
    #[serde(flatten)]
    value: &'a T,
}

fn encode<T: Serialize>(value: &T) -> Result<String, serde_json::Error> {
    serde_json::to_string(&Versioned {
        version: PROTOCOL_VERSION,
        value,
    })
}

/// The object of `text` without its `version` (checked: absent means version 1).
fn object_of(text: &str) -> Result<serde_json::Map<String, Value>, ProtocolError> {
    let mut object: serde_json::Map<String, Value> =
        serde_json::from_str(text).map_err(|source| ProtocolError::NotJson { source })?;
    match object.remove("version") {
        // Written before the protocol had a version: version 1.
        None => Ok(object),
        Some(v) if v.as_u64() == Some(u64::from(PROTOCOL_VERSION)) => Ok(object),
        Some(v) => Err(ProtocolError::Version {
            found: v.to_string(),
        }),
    }
}

/// `T` from the fields of `object`, an error naming the field that does not fit.
fn fields<T: DeserializeOwned>(object: serde_json::Map<String, Value>) -> Result<T, ProtocolError> {
    serde_path_to_error::deserialize(Value::Object(object)).map_err(|e| {
        let field = e.path().to_string();
        let source = e.into_inner();
        if field == "." {
            ProtocolError::Fields { source }
        } else {
            ProtocolError::Field { field, source }
        }
    })
}

impl Request {
    /// The request as it is written to its file.
    ///
    /// # Errors
    /// Never for the requests of this type (serde_json refuses only maps with non-text keys);
    /// kept typed rather than unwrapped.
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        encode(self)
    }

    /// Reads a request file's text.
    ///
    /// # Errors
    /// Not a JSON object, another protocol version, an unknown or missing `op`, or a field
    /// missing, unknown or of the wrong type: the error names the field.
    pub fn from_json(text: &str) -> Result<Self, ProtocolError> {
        let mut object = object_of(text)?;
        let op = match object.remove("op") {
            None => return Err(ProtocolError::MissingOp),
            Some(Value::String(op)) => op,
            Some(other) => {
                return Err(ProtocolError::UnknownOp {
                    found: other.to_string(),
                });
            }
        };
        match op.as_str() {
            "add" => fields(object).map(Request::Add),
            "remove" => fields(object).map(Request::Remove),
            _ => Err(ProtocolError::UnknownOp {
                found: Value::String(op).to_string(),
            }),
        }
    }
}

impl Reply {
    /// Carried out, with what happened.
    pub fn done(message: impl Into<String>) -> Self {
        Self {
            ok: true,
            message: message.into(),
        }
    }

    /// Refused, with the reason.
    pub fn refused(reason: impl Into<String>) -> Self {
        Self {
            ok: false,
            message: reason.into(),
        }
    }

    /// The reply as it is written to its file.
    ///
    /// # Errors
    /// Never for this type (see [`Request::to_json`]).
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        encode(self)
    }

    /// Reads a reply file's text.
    ///
    /// # Errors
    /// Not a JSON object, another protocol version, or `ok`/`message` missing or mistyped.
    pub fn from_json(text: &str) -> Result<Self, ProtocolError> {
        fields(object_of(text)?)
    }
}

/// The launcher's side of a run's control directory.
pub(crate) struct ControlDir {
    dir: PathBuf,
}

impl ControlDir {
    /// The control directory `dir` (`RUNS/<run id>.ctl`).
    pub(crate) fn new(dir: PathBuf) -> Self {
        Self { dir }
    }

    /// The waiting requests, oldest name first, each read or refused with the reason.
    pub(crate) fn pending(&self) -> Vec<(PathBuf, Result<Request, MalformedRequest>)> {
        let Ok(entries) = std::fs::read_dir(&self.dir) else {
            return Vec::new();
        };
        let mut paths: Vec<PathBuf> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "req"))
            .collect();
        paths.sort();
        paths
            .into_iter()
            .map(|path| {
                let request = std::fs::read_to_string(&path)
                    .map_err(|source| ProtocolError::Read { source })
                    .and_then(|text| Request::from_json(&text))
                    .map_err(|source| MalformedRequest {
                        path: path.clone(),
                        source,
                    });
                (path, request)
            })
            .collect()
    }

    /// Answers the request at `path` and removes it (best effort: a client that went away
    /// leaves nobody to tell).
    pub(crate) fn reply(&self, path: &Path, reply: &Reply) {
        if let Ok(text) = reply.to_json() {
            let _ = registry::write_atomic(&path.with_extension("reply"), &text);
        }
        let _ = std::fs::remove_file(path);
    }
}

/// Sends `request` to the launcher of run `run_id` and waits for its answer: what it did.
///
/// # Errors
/// A run id that is not one, no such run, a dead launcher or a refusal (the caller's input),
/// or no answer in [`REPLY_TIMEOUT`], an unwritable request or an unreadable reply.
pub fn send(run_id: &str, request: &Request) -> Result<String, LaunchError> {
    if !adcs_bus::is_valid_run_id(run_id) {
        return Err(LaunchError::BadRunId {
            run_id: run_id.to_string(),
        });
    }
    let entry = registry::read_entry(&registry::entry_path(run_id)).ok_or_else(|| {
        LaunchError::NoSuchRun {
            run_id: run_id.to_string(),
            runs_dir: registry::runs_dir(),
        }
    })?;
    if !entry.alive {
        return Err(LaunchError::LauncherDead {
            run_id: run_id.to_string(),
            pid: entry.pid,
        });
    }
    let nanos = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let path =
        registry::control_dir(run_id).join(format!("{nanos:020}-{}.req", std::process::id()));
    let text = request.to_json().map_err(|e| LaunchError::Io {
        path: path.clone(),
        source: std::io::Error::other(e),
    })?;
    registry::write_atomic(&path, &text).map_err(|source| LaunchError::Io {
        path: path.clone(),
        source,
    })?;
    let reply_path = path.with_extension("reply");
    let start = Instant::now();
    loop {
        if let Ok(text) = std::fs::read_to_string(&reply_path) {
            let _ = std::fs::remove_file(&reply_path);
            let reply = Reply::from_json(&text).map_err(|source| LaunchError::BadReply {
                path: reply_path.clone(),
                source,
            })?;
            return if reply.ok {
                Ok(reply.message)
            } else {
                Err(LaunchError::Refused {
                    reason: reply.message,
                })
            };
        }
        if start.elapsed() > REPLY_TIMEOUT {
            let _ = std::fs::remove_file(&path);
            return Err(LaunchError::NoReply {
                run_id: run_id.to_string(),
                timeout_s: REPLY_TIMEOUT.as_secs(),
            });
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn add() -> AddWheel {
        AddWheel {
            axis: [0.0, -0.6, 0.8],
            name: Some("rw5".into()),
            id: Some(5),
            exec: Some("python3 -m wheel".into()),
            external: false,
        }
    }

    #[test]
    fn requests_and_replies_round_trip_with_their_version() {
        for request in [
            Request::Add(add()),
            Request::Add(AddWheel {
                name: None,
                id: None,
                exec: None,
                external: true,
                ..add()
            }),
            Request::Remove(RemoveWheel { name: "rw2".into() }),
        ] {
            let text = request.to_json().unwrap();
            let v: Value = serde_json::from_str(&text).unwrap();
            assert_eq!(v["version"], PROTOCOL_VERSION, "{text}");
            assert_eq!(Request::from_json(&text).unwrap(), request, "{text}");
        }
        for reply in [
            Reply::done("wheel rw5 joined"),
            Reply::refused("already used"),
        ] {
            let text = reply.to_json().unwrap();
            assert_eq!(Reply::from_json(&text).unwrap(), reply, "{text}");
        }
    }

    #[test]
    fn the_files_keep_the_layout_of_the_untyped_protocol() {
        // What `adcs wheel` wrote before the protocol was typed (no version) is still read.
        let old = r#"{"op":"add","axis":[0.0,0.0,1.0],"name":null,"id":null,"exec":null,"external":false}"#;
        assert_eq!(
            Request::from_json(old).unwrap(),
            Request::Add(AddWheel {
                axis: [0.0, 0.0, 1.0],
                name: None,
                id: None,
                exec: None,
                external: false,
            })
        );
        let text = Request::Add(add()).to_json().unwrap();
        let v: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["op"], "add");
        assert_eq!(v["axis"][2], 0.8);
        assert_eq!(v["name"], "rw5");
        let v: Value = serde_json::from_str(&Reply::refused("no").to_json().unwrap()).unwrap();
        assert_eq!(
            (v["ok"].clone(), v["message"].clone()),
            (false.into(), "no".into())
        );
    }

    /// The error of `text` as a request, as text.
    fn refusal(text: &str) -> String {
        match Request::from_json(text) {
            Ok(r) => panic!("{text} was read as {r:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn a_malformed_request_is_refused_naming_the_field() {
        let axis = refusal(r#"{"version":1,"op":"add","axis":[0,1]}"#);
        assert!(
            axis.contains("field `axis`") && axis.contains("length"),
            "{axis}"
        );
        let component = refusal(r#"{"op":"add","axis":[0,"1",0]}"#);
        assert!(component.contains("axis"), "{component}");
        let id = refusal(r#"{"op":"add","axis":[0,0,1],"id":5000000000}"#);
        assert!(id.contains("field `id`") && id.contains("u32"), "{id}");
        let missing = refusal(r#"{"op":"add"}"#);
        assert!(
            missing.contains("`axis`") && missing.contains("missing"),
            "{missing}"
        );
        let unknown = refusal(r#"{"op":"remove","name":"rw1","force":true}"#);
        assert!(unknown.contains("`force`"), "{unknown}");
        let name = refusal(r#"{"op":"remove","name":3}"#);
        assert!(name.contains("field `name`"), "{name}");
        let op = refusal(r#"{"op":"reboot"}"#);
        assert!(
            op.contains("field `op`") && op.contains("\"reboot\""),
            "{op}"
        );
        assert!(refusal(r#"{"axis":[0,0,1]}"#).contains("field `op` is missing"));
        let version = refusal(r#"{"version":2,"op":"remove","name":"rw1"}"#);
        assert!(
            version.contains("field `version`: 2, expected 1"),
            "{version}"
        );
        assert!(refusal("[1, 2]").contains("not a JSON object"));
        assert!(refusal("{\"op\": \"add\", ").contains("not a JSON object"));
    }

    #[test]
    fn the_launcher_refuses_a_malformed_request_file_by_its_name() {
        let dir =
            std::env::temp_dir().join(format!("adcs-launcher-control-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("00000000000000000001-1.req");
        let bad = dir.join("00000000000000000002-1.req");
        std::fs::write(&good, r#"{"op":"remove","name":"rw1"}"#).unwrap();
        std::fs::write(&bad, r#"{"op":"add","axis":"0,0,1"}"#).unwrap();
        let control = ControlDir::new(dir.clone());
        let pending = control.pending();
        assert_eq!(pending.len(), 2);
        assert_eq!(pending[0].0, good);
        assert_eq!(
            pending[0].1.as_ref().unwrap(),
            &Request::Remove(RemoveWheel { name: "rw1".into() })
        );
        let error = pending[1].1.as_ref().unwrap_err().to_string();
        assert!(
            error.contains(&bad.display().to_string()) && error.contains("field `axis`"),
            "{error}"
        );
        // The answer replaces the request.
        control.reply(&bad, &Reply::refused(error.clone()));
        assert!(!bad.exists());
        let reply = std::fs::read_to_string(bad.with_extension("reply")).unwrap();
        assert_eq!(Reply::from_json(&reply).unwrap(), Reply::refused(error));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
