//! Result files: one JSON file per run, written atomically, and the campaign status read from
//! them alone (never from what a scheduler reports: Slurm can mark a task COMPLETED that never
//! wrote its results, for example after a node lost its shared filesystem).
//!
//! A result file is `results/run-NNNNNN.json`. It is written to a temporary file in the same
//! directory, `fsync`ed, renamed over the final name (atomic on POSIX filesystems, including
//! NFS and Lustre for a rename within one directory), and the directory is `fsync`ed so that
//! the rename itself survives a crash. A reader therefore sees either no file or a whole one.
//! Every `f64` is stored both readable and as the 16 hex digits of its IEEE-754 bits; readers
//! use the bits, so a merged table reproduces every value exactly.

use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Format tag of a result file.
pub const RESULT_FORMAT: &str = "adcs-montecarlo-result/1";

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// Every step ran and the metrics were extracted.
    Ok,
    /// The run could not be built or stopped on an error.
    Failed,
}

/// One value of a result file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResultValue {
    /// Column name.
    pub name: String,
    /// The value, for people (`null` when absent or not finite).
    pub value: Option<f64>,
    /// IEEE-754 bits as 16 hex digits (`null` when absent): what readers use.
    pub bits: Option<String>,
}

/// The result file of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// [`RESULT_FORMAT`].
    pub format: String,
    /// Campaign id.
    pub campaign_id: String,
    /// Run index.
    pub run: u64,
    /// Run seed.
    pub seed: u64,
    /// How it ended.
    pub status: RunStatus,
    /// Why it failed.
    pub error: Option<String>,
    /// Dispersion samples then metrics, in table order.
    pub values: Vec<ResultValue>,
    /// Wall-clock time of the run \[s\] (not part of the campaign table).
    pub wall_s: f64,
}

impl RunResult {
    /// Builds the values from columns and numbers.
    pub fn values_from(columns: &[String], values: &[Option<f64>]) -> Vec<ResultValue> {
        columns
            .iter()
            .zip(values)
            .map(|(name, v)| ResultValue {
                name: name.clone(),
                value: v.filter(|x| x.is_finite()),
                bits: v.map(|x| format!("{:016x}", x.to_bits())),
            })
            .collect()
    }

    /// The exact values (from the bits).
    ///
    /// # Errors
    /// A malformed bit string, naming the column.
    pub fn exact_values(&self) -> Result<Vec<Option<f64>>, String> {
        self.values
            .iter()
            .map(|v| match &v.bits {
                None => Ok(None),
                Some(b) => u64::from_str_radix(b, 16)
                    .map(|u| Some(f64::from_bits(u)))
                    .map_err(|_| format!("`{}`: bits `{b}` are not 16 hex digits", v.name)),
            })
            .collect()
    }
}

/// Path of the result file of run `index` in a campaign directory.
pub fn result_path(campaign_dir: &Path, index: u64) -> PathBuf {
    campaign_dir
        .join("results")
        .join(format!("run-{index:06}.json"))
}

static TMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `bytes` to `path` atomically: temporary file in the same directory, fsync, rename,
/// fsync of the directory.
///
/// # Errors
/// Any I/O error, with the path.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let ctx = |e: std::io::Error| format!("{}: {e}", path.display());
    let dir = path
        .parent()
        .ok_or_else(|| format!("{}: no parent directory", path.display()))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let tmp = dir.join(format!(
        ".{name}.tmp-{}-{}",
        std::process::id(),
        TMP_COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)?;
        // The rename is durable only once the directory entry is on disk.
        std::fs::File::open(dir)?.sync_all()
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(ctx)
}

/// What the result file of one run says.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    /// A complete, successful run.
    Ok(RunResult),
    /// A run that failed, with its error.
    Failed(RunResult),
    /// No result file.
    Missing,
    /// A file that does not parse or belongs to another campaign or run.
    Corrupt(String),
}

impl RunState {
    /// Whether the run needs to be (re)run.
    pub fn needs_run(&self) -> bool {
        !matches!(self, RunState::Ok(_))
    }
}

/// Reads the state of run `index` of campaign `campaign_id`.
pub fn read_state(campaign_dir: &Path, campaign_id: &str, index: u64) -> RunState {
    let path = result_path(campaign_dir, index);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return RunState::Missing,
        Err(e) => return RunState::Corrupt(format!("{}: {e}", path.display())),
    };
    let r: RunResult = match serde_json::from_str(&text) {
        Ok(r) => r,
        Err(e) => return RunState::Corrupt(format!("{}: {e}", path.display())),
    };
    if r.format != RESULT_FORMAT {
        return RunState::Corrupt(format!(
            "{}: format `{}`; expected `{RESULT_FORMAT}`",
            path.display(),
            r.format
        ));
    }
    if r.campaign_id != campaign_id || r.run != index {
        return RunState::Corrupt(format!(
            "{}: holds run {} of campaign {}; expected run {index} of campaign {campaign_id}",
            path.display(),
            r.run,
            r.campaign_id
        ));
    }
    if let Err(e) = r.exact_values() {
        return RunState::Corrupt(format!("{}: {e}", path.display()));
    }
    match r.status {
        RunStatus::Ok => RunState::Ok(r),
        RunStatus::Failed => RunState::Failed(r),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("adcs-mc-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(d.join("results")).unwrap();
        d
    }

    #[test]
    fn a_result_round_trips_every_bit_and_leaves_no_temporary_file() {
        let dir = tmp_dir("roundtrip");
        let cols: Vec<String> = ["a", "b", "c", "d"].map(String::from).to_vec();
        let vals = [Some(0.1 + 0.2), None, Some(f64::NAN), Some(-0.0)];
        let r = RunResult {
            format: RESULT_FORMAT.into(),
            campaign_id: "abc".into(),
            run: 3,
            seed: 42,
            status: RunStatus::Ok,
            error: None,
            values: RunResult::values_from(&cols, &vals),
            wall_s: 0.5,
        };
        let path = result_path(&dir, 3);
        write_atomic(&path, serde_json::to_string(&r).unwrap().as_bytes()).unwrap();
        let RunState::Ok(back) = read_state(&dir, "abc", 3) else {
            panic!("not ok")
        };
        let exact = back.exact_values().unwrap();
        assert_eq!(exact[0].unwrap().to_bits(), (0.1f64 + 0.2).to_bits());
        assert_eq!(exact[1], None);
        assert!(exact[2].unwrap().is_nan());
        assert_eq!(exact[3].unwrap().to_bits(), (-0.0f64).to_bits());
        let names: Vec<_> = std::fs::read_dir(dir.join("results"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .collect();
        assert_eq!(names, vec!["run-000003.json".to_string()]);
        // Another campaign's file, a truncated file and no file are told apart.
        assert!(
            matches!(read_state(&dir, "other", 3), RunState::Corrupt(m) if m.contains("campaign abc"))
        );
        assert_eq!(read_state(&dir, "abc", 4), RunState::Missing);
        std::fs::write(result_path(&dir, 5), "{\"format\":").unwrap();
        assert!(matches!(read_state(&dir, "abc", 5), RunState::Corrupt(_)));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
