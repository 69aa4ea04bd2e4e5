//! The run registry of the ipc launcher (what `adcs ps` lists) and the files it keeps there.
//!
//! # Design
//! Every `adcs run --transport ipc` registers itself as `RUNS/<run id>.json` (launcher
//! pid, scenario, output directory, start time), removed when it exits; `RUNS` is the per-user
//! `/tmp/adcs-<uid>/runs.d` ([`runs_dir`], mode 0700, files 0600), so `adcs ps` lists and cleans
//! only the caller's runs. The run's scenario copy is `RUNS/<run id>.toml`. Control requests are
//! files in `RUNS/<run id>.ctl/` ([`crate::control`]): the client writes `<request>.req` (written
//! under a temporary name and renamed, so the launcher never reads half a request); the launcher
//! polls the directory every [`POLL_PERIOD`](crate::control::POLL_PERIOD) while it follows the
//! run, answers with `<request>.reply` (same atomic rename) and removes the request. Files rather
//! than an iceoryx2 service because the launcher must reply (refusing duplicates with a reason),
//! the bus has publish/subscribe only and history 0 (a late subscriber misses the answer), and a
//! file request needs no shared-memory resources in the client, works while the run is starting
//! and leaves a readable trace when something hangs. The launcher validates a request against
//! every wheel name and id of the run (scenario, timeline and hot-plugged; never reused), starts
//! a hot-plugged wheel process itself (so it supervises and reaps it), and sends a removal to the
//! plant as a `WheelAnnounce` `Leave`; the plant applies both at its next step boundary
//! (`adcs_runtime::roles::PlantRole::apply_live`).
//!
//! A registry entry whose launcher pid is gone is a dead run's: `adcs ps` reports it as dead and
//! removes it with the run's iceoryx2 resources (a new ipc run removes them silently). Run ids
//! are checked (`adcs_bus::is_valid_run_id`, and equal to the entry's file name) before any
//! path is built from them: an entry naming `../x` is reported and left alone.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use crate::LaunchError;

/// Directory of the run registry and control requests: `runs.d` in the per-user
/// `adcs_bus::user_dir` (a name no run id can have, so it is never taken for a run root).
pub fn runs_dir() -> PathBuf {
    adcs_bus::user_dir().join("runs.d")
}

/// [`runs_dir`], created private (0700) if needed.
///
/// # Errors
/// It cannot be made, or it exists with other owners or permissions.
pub fn private_runs_dir() -> Result<PathBuf, LaunchError> {
    let dir = runs_dir();
    adcs_bus::ensure_private_dir(&dir)?;
    Ok(dir)
}

/// Where the launcher of run `run_id` keeps its copy of the scenario for the nodes.
pub(crate) fn scenario_copy_path(run_id: &str) -> Result<PathBuf, LaunchError> {
    Ok(private_runs_dir()?.join(format!("{run_id}.toml")))
}

/// Writes `text` to a new file readable by this user only (0600).
pub(crate) fn write_private(path: &Path, text: &str) -> std::io::Result<()> {
    use std::io::Write;
    use std::os::unix::fs::OpenOptionsExt;
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .mode(0o600)
        .open(path)?;
    f.write_all(text.as_bytes())
}

/// Writes `text` under a temporary name, then renames it to `path`: a reader sees all or nothing.
pub(crate) fn write_atomic(path: &Path, text: &str) -> std::io::Result<()> {
    let tmp = path.with_extension("tmp");
    write_private(&tmp, text)?;
    std::fs::rename(&tmp, path)
}

/// Registry paths are only ever built from a checked run id (never `/`, never `..`).
pub(crate) fn entry_path(run_id: &str) -> PathBuf {
    debug_assert!(adcs_bus::is_valid_run_id(run_id));
    runs_dir().join(format!("{run_id}.json"))
}

/// The control directory of run `run_id`.
pub(crate) fn control_dir(run_id: &str) -> PathBuf {
    debug_assert!(adcs_bus::is_valid_run_id(run_id));
    runs_dir().join(format!("{run_id}.ctl"))
}

/// Removes the registry entry, control directory and scenario copy of run `run_id`.
fn remove_entry(run_id: &str) {
    let _ = std::fs::remove_file(entry_path(run_id));
    let _ = std::fs::remove_dir_all(control_dir(run_id));
    let _ = std::fs::remove_file(runs_dir().join(format!("{run_id}.toml")));
}

fn now_unix_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// A registry entry's file (read by `examples/python/monitor.py` too: `run_id`, `out`,
/// `scenario`).
#[derive(Debug, Serialize, Deserialize)]
struct EntryFile {
    #[serde(default)]
    out: String,
    pid: u32,
    run_id: String,
    #[serde(default)]
    scenario: String,
    #[serde(default)]
    start_unix_s: f64,
}

/// A registered run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunEntry {
    /// The run id (the iceoryx2 namespace of the run).
    pub run_id: String,
    /// The launcher's process id.
    pub pid: u32,
    /// The scenario's name.
    pub scenario: String,
    /// When the launcher started \[Unix s\].
    pub start_unix_s: f64,
    /// The launcher is alive (else the run is dead and its entry stale).
    pub alive: bool,
}

impl RunEntry {
    /// How long ago the run started \[s\] (0 for an entry from the future).
    pub fn age_s(&self) -> f64 {
        (now_unix_s() - self.start_unix_s).max(0.0)
    }

    /// The nodes attached to the run's bus (none when it has no resources left).
    pub fn nodes(&self) -> Vec<adcs_bus::PeerInfo> {
        adcs_bus::RunConfig::new(&self.run_id)
            .and_then(|r| adcs_bus::run_peers(&r))
            .unwrap_or_default()
    }

    /// Removes a dead run's iceoryx2 resources and its entry, control directory and scenario
    /// copy (best effort).
    pub fn remove(&self) {
        if let Ok(r) = adcs_bus::RunConfig::new(&self.run_id) {
            let _ = adcs_bus::cleanup_stale_run(&r);
        }
        remove_entry(&self.run_id);
    }
}

/// Whether process `pid` runs (not gone, not a zombie).
fn pid_alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|stat| {
        stat.rfind(')')
            .and_then(|i| stat[i + 1..].split_whitespace().next())
            .is_some_and(|state| state != "Z" && state != "X")
    })
}

/// The entry at `path`, if it is one: its run id must be valid and equal to the file's name
/// (an id is never trusted to build a path).
pub(crate) fn read_entry(path: &Path) -> Option<RunEntry> {
    let file: EntryFile = serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()?;
    let stem = path.file_stem()?.to_str()?;
    if !adcs_bus::is_valid_run_id(&file.run_id) || file.run_id != stem {
        return None;
    }
    Some(RunEntry {
        alive: pid_alive(file.pid),
        run_id: file.run_id,
        pid: file.pid,
        scenario: file.scenario,
        start_unix_s: file.start_unix_s,
    })
}

/// Every readable registry entry with a valid run id, sorted by id, and the files that were
/// skipped with the reason.
pub fn list_runs() -> (Vec<RunEntry>, Vec<String>) {
    let mut entries = Vec::new();
    let mut skipped = Vec::new();
    let Ok(dir) = std::fs::read_dir(runs_dir()) else {
        return (entries, skipped);
    };
    for path in dir.flatten().map(|e| e.path()) {
        if path.extension().is_none_or(|x| x != "json") {
            continue;
        }
        match read_entry(&path) {
            Some(e) => entries.push(e),
            None => skipped.push(format!(
                "{}: not a registry entry of a valid run id (ignored, nothing removed)",
                path.display()
            )),
        }
    }
    entries.sort_by(|a, b| a.run_id.cmp(&b.run_id));
    (entries, skipped)
}

/// Removes the entries (and iceoryx2 resources) of registered runs whose launcher is gone.
pub(crate) fn collect_dead_entries() {
    for e in list_runs().0 {
        if !e.alive {
            e.remove();
        }
    }
}

/// The launcher's registry entry and control directory; removed on drop.
pub(crate) struct Registration {
    run_id: String,
}

impl Registration {
    /// Registers a run. Best effort: a run without a registry entry still runs, it just cannot
    /// be listed or controlled; the error says why.
    pub(crate) fn new(run_id: &str, scenario: &str, out: &Path) -> (Self, Option<String>) {
        let entry = EntryFile {
            run_id: run_id.to_string(),
            pid: std::process::id(),
            scenario: scenario.to_string(),
            out: out.display().to_string(),
            start_unix_s: now_unix_s(),
        };
        let made = private_runs_dir().map_err(|e| e.to_string()).and_then(|_| {
            let text = serde_json::to_string(&entry).map_err(|e| e.to_string())?;
            std::fs::create_dir_all(control_dir(run_id))
                .and_then(|()| write_atomic(&entry_path(run_id), &text))
                .map_err(|e| e.to_string())
        });
        let warning = made.err().map(|e| {
            format!(
                "cannot register run {run_id} in {}: {e}",
                runs_dir().display()
            )
        });
        (
            Self {
                run_id: run_id.to_string(),
            },
            warning,
        )
    }
}

impl Drop for Registration {
    fn drop(&mut self) {
        remove_entry(&self.run_id);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_entry_is_read_only_under_its_own_run_id() {
        let dir =
            std::env::temp_dir().join(format!("adcs-launcher-registry-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let pid = std::process::id();
        let good = dir.join("a1-00000001.json");
        std::fs::write(
            &good,
            format!(r#"{{"run_id":"a1-00000001","pid":{pid},"scenario":"x.toml","out":"/tmp","start_unix_s":1.5}}"#),
        )
        .unwrap();
        let entry = read_entry(&good).expect("a valid entry");
        assert_eq!(
            entry,
            RunEntry {
                run_id: "a1-00000001".into(),
                pid,
                scenario: "x.toml".into(),
                start_unix_s: 1.5,
                alive: true,
            }
        );
        // A run id that is not the file's name, or not a run id, is never trusted.
        let elsewhere = dir.join("evil.json");
        std::fs::write(
            &elsewhere,
            format!(r#"{{"run_id":"../victim","pid":{pid}}}"#),
        )
        .unwrap();
        assert_eq!(read_entry(&elsewhere), None);
        let renamed = dir.join("other.json");
        std::fs::write(
            &renamed,
            format!(r#"{{"run_id":"a1-00000001","pid":{pid}}}"#),
        )
        .unwrap();
        assert_eq!(read_entry(&renamed), None);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
