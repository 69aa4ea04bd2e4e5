//! A campaign on disk: the manifest, its shards, and running its runs.
//!
//! # Directory layout
//! ```text
//! C/manifest.json        the campaign (scenario and campaign text embedded, seeds, shards)
//! C/campaign.sbatch      optional ready Slurm array script
//! C/results/run-NNNNNN.json   one atomic result file per run (see crate::results)
//! C/campaign.csv, C/report.md written by merge
//! ```
//!
//! # Shards
//! Shard `s` of `K` holds the runs `⌊s·N/K⌋ ≤ i < ⌊(s+1)·N/K⌋` (contiguous, sizes differing by at
//! most one). A run depends only on the embedded scenario, the campaign specification, the
//! campaign seed and its index, so the shard count, the shard that ran it, the number of
//! threads and the order of execution never change its result. Threads take run indices from
//! a shared counter; results are written per run and merged in index order.

use crate::disperse::{self, Dispersion};
use crate::metrics::{WheelFigures, all_metric_columns, evaluate, metric_columns};
use crate::results::{
    RESULT_FORMAT, RunResult, RunState, RunStatus, read_state, result_path, write_atomic,
};
use crate::seed::{campaign_id, run_seed};
use crate::spec::CampaignSpec;
use adcs_metrics::Metrics;
use adcs_recording::Fanout;
use adcs_runtime::{Engine, Observer};
use adcs_scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// Format tag of a manifest.
pub const MANIFEST_FORMAT: &str = "adcs-montecarlo-manifest/1";

/// The seed derivation, stated in every manifest.
pub const SEED_DERIVATION: &str =
    "seed_i = splitmix64 output i+1 from state S0: mix(S0 + (i+1)*0x9E3779B97F4A7C15)";

/// Whose fault a failure is.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum McError {
    /// Bad input: a file, a flag or a value (exit code 2).
    #[error("{0}")]
    Input(String),
    /// Something failed while working (exit code 1).
    #[error("{0}")]
    Run(String),
}

/// `manifest.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`MANIFEST_FORMAT`].
    pub format: String,
    /// FNV-1a of the scenario, the campaign text, the binary version and the seed.
    pub campaign_id: String,
    /// Version of the binary that planned it; runs refuse another version.
    pub binary_version: String,
    /// Campaign seed `S0`.
    pub seed: u64,
    /// Number of runs `N`.
    pub runs: u64,
    /// Number of shards `K`.
    pub shards: u64,
    /// How run seeds derive from `S0` and the index.
    pub seed_derivation: String,
    /// Scenario file name (for messages).
    pub scenario_name: String,
    /// The scenario text, embedded so runs do not depend on the file staying in place.
    pub scenario_text: String,
    /// Campaign file name, when the specification is not the scenario's `[montecarlo]`.
    pub campaign_name: Option<String>,
    /// Campaign file text.
    pub campaign_text: Option<String>,
    /// Table columns after `run,seed,status`.
    pub columns: Vec<String>,
    /// Every run's seed, for inspection (checked against the derivation on load).
    pub run_seeds: Vec<u64>,
}

/// What `plan` needs.
#[derive(Debug, Clone)]
pub struct PlanRequest<'a> {
    /// Scenario file name.
    pub scenario_name: &'a str,
    /// Scenario text.
    pub scenario_text: &'a str,
    /// A campaign file `(name, text)`, or `None` to use the scenario's `[montecarlo]` section.
    pub campaign: Option<(&'a str, &'a str)>,
    /// Number of runs.
    pub runs: u64,
    /// Campaign seed.
    pub seed: u64,
    /// Number of shards.
    pub shards: u64,
    /// Binary version.
    pub version: &'a str,
}

/// A loaded campaign.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// Campaign directory.
    pub dir: PathBuf,
    /// The manifest.
    pub manifest: Manifest,
    /// The nominal scenario.
    pub scenario: Scenario,
    /// The campaign specification.
    pub spec: CampaignSpec,
    /// The resolved dispersions.
    pub dispersions: Vec<Dispersion>,
}

/// What happened to one run executed now.
#[derive(Debug, Clone, PartialEq)]
pub enum Executed {
    /// Already done: skipped.
    Skipped,
    /// Run now; the result (ok or failed) is written.
    Done(RunResult),
}

fn load_parts(
    scenario_name: &str,
    scenario_text: &str,
    campaign: Option<(&str, &str)>,
) -> Result<(Scenario, CampaignSpec, Vec<Dispersion>), McError> {
    let scenario =
        Scenario::parse(scenario_name, scenario_text).map_err(|e| McError::Input(e.to_string()))?;
    let section = CampaignSpec::from_scenario(scenario_name, scenario_text)
        .map_err(|e| McError::Input(e.to_string()))?;
    let (spec, spec_file, prefix) = match (campaign, section) {
        (Some(_), Some(_)) => {
            return Err(McError::Input(format!(
                "{scenario_name}: has a [montecarlo] section and a campaign file was given too; expected one of them"
            )));
        }
        (Some((name, text)), None) => (
            CampaignSpec::parse(name, text).map_err(|e| McError::Input(e.to_string()))?,
            name,
            "",
        ),
        (None, Some(spec)) => (spec, scenario_name, "montecarlo."),
        // Only the seeds vary: every sensor noise stream and nothing else.
        (None, None) => (CampaignSpec::default(), scenario_name, ""),
    };
    let dispersions = disperse::resolve(&spec.dispersions, &scenario).map_err(|(i, m)| {
        McError::Input(format!("{spec_file}: {prefix}dispersions[{i}].target: {m}"))
    })?;
    let mut columns = metric_columns(&spec.metrics);
    columns.extend(adcs_scenario::requirements::metric_names(&scenario));
    for (i, m) in spec.metrics.run_metrics.iter().enumerate() {
        if !columns.contains(m) {
            return Err(McError::Input(format!(
                "{spec_file}: {prefix}metrics.run_metrics[{i}]: `{m}` is not a run metric of the scenario; expected one of {}",
                adcs_scenario::requirements::metric_names(&scenario).join(", ")
            )));
        }
    }
    for (i, r) in spec.requirements.iter().enumerate() {
        let field = format!("{spec_file}: {prefix}requirements[{i}]");
        if !columns.contains(&r.metric) {
            return Err(McError::Input(format!(
                "{field}.metric: `{}` is not a metric column or run metric; expected one of {}",
                r.metric,
                columns.join(", ")
            )));
        }
        r.check_bounds()
            .map_err(|m| McError::Input(format!("{field}: {m}")))?;
    }
    // The scenario's own `[[requirements]]` hold in every run of the campaign too (declared
    // once, in the scenario; already checked by `Scenario::parse`).
    let mut spec = spec;
    spec.requirements
        .splice(0..0, scenario.requirements.iter().cloned());
    Ok((scenario, spec, dispersions))
}

fn table_columns(dispersions: &[Dispersion], spec: &CampaignSpec) -> Vec<String> {
    let mut c: Vec<String> = dispersions.iter().flat_map(Dispersion::columns).collect();
    c.extend(all_metric_columns(spec));
    c
}

impl Campaign {
    /// Plans a campaign: validates the scenario, the specification and the dispersed scenario
    /// of every run, and writes `manifest.json` into `dir`. Re-planning an existing campaign
    /// directory with the same campaign id and run count (for another shard count) keeps its
    /// results; anything else there is refused.
    ///
    /// # Errors
    /// [`McError::Input`] for a bad scenario, specification, count or a run whose dispersed
    /// scenario is refused (named with its index and seed); [`McError::Run`] for I/O.
    pub fn plan(req: &PlanRequest<'_>, dir: &Path) -> Result<Self, McError> {
        if req.runs == 0 {
            return Err(McError::Input("--runs is 0; expected at least 1".into()));
        }
        if req.shards == 0 || req.shards > req.runs {
            return Err(McError::Input(format!(
                "--shards is {}; expected 1 to --runs ({})",
                req.shards, req.runs
            )));
        }
        let (scenario, spec, dispersions) =
            load_parts(req.scenario_name, req.scenario_text, req.campaign)?;
        let id = campaign_id(
            req.scenario_text,
            req.campaign.map_or("", |(_, t)| t),
            req.version,
            req.seed,
        );
        let run_seeds: Vec<u64> = (0..req.runs).map(|i| run_seed(req.seed, i)).collect();
        for (i, s) in run_seeds.iter().enumerate() {
            disperse::dispersed_scenario(&scenario, &dispersions, *s).map_err(|e| {
                McError::Input(format!(
                    "run {i} (seed {s}): {e}; narrow the distribution or change the seed"
                ))
            })?;
        }
        let manifest = Manifest {
            format: MANIFEST_FORMAT.into(),
            campaign_id: id,
            binary_version: req.version.into(),
            seed: req.seed,
            runs: req.runs,
            shards: req.shards,
            seed_derivation: SEED_DERIVATION.into(),
            scenario_name: req.scenario_name.into(),
            scenario_text: req.scenario_text.into(),
            campaign_name: req.campaign.map(|(n, _)| n.to_string()),
            campaign_text: req.campaign.map(|(_, t)| t.to_string()),
            columns: table_columns(&dispersions, &spec),
            run_seeds,
        };
        let manifest_path = dir.join("manifest.json");
        if manifest_path.exists() {
            let old = read_manifest(dir)?;
            if old.campaign_id != manifest.campaign_id || old.runs != manifest.runs {
                return Err(McError::Input(format!(
                    "{}: holds campaign {} with {} runs; refusing to overwrite it with campaign {} ({} runs); use another --out",
                    dir.display(),
                    old.campaign_id,
                    old.runs,
                    manifest.campaign_id,
                    manifest.runs
                )));
            }
        }
        std::fs::create_dir_all(dir.join("results"))
            .map_err(|e| McError::Run(format!("{}: {e}", dir.display())))?;
        let json = serde_json::to_string_pretty(&manifest)
            .map_err(|e| McError::Run(format!("manifest: {e}")))?;
        write_atomic(&manifest_path, json.as_bytes()).map_err(McError::Run)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            manifest,
            scenario,
            spec,
            dispersions,
        })
    }

    /// Opens a planned campaign.
    ///
    /// # Errors
    /// A missing or malformed manifest, a manifest written by another binary version, or
    /// embedded texts that no longer parse.
    pub fn open(dir: &Path, version: &str) -> Result<Self, McError> {
        let manifest = read_manifest(dir)?;
        let where_ = dir.join("manifest.json").display().to_string();
        if manifest.binary_version != version {
            return Err(McError::Input(format!(
                "{where_}: planned by adcs {}; this is adcs {version}, whose results may differ; plan the campaign again",
                manifest.binary_version
            )));
        }
        let campaign = match (&manifest.campaign_name, &manifest.campaign_text) {
            (Some(n), Some(t)) => Some((n.as_str(), t.as_str())),
            _ => None,
        };
        let (scenario, spec, dispersions) =
            load_parts(&manifest.scenario_name, &manifest.scenario_text, campaign)?;
        let id = campaign_id(
            &manifest.scenario_text,
            campaign.map_or("", |(_, t)| t),
            &manifest.binary_version,
            manifest.seed,
        );
        let seeds_ok = manifest.run_seeds.len() as u64 == manifest.runs
            && manifest
                .run_seeds
                .iter()
                .enumerate()
                .all(|(i, s)| *s == run_seed(manifest.seed, i as u64));
        let columns_ok = manifest.columns == table_columns(&dispersions, &spec);
        if id != manifest.campaign_id || !seeds_ok || !columns_ok || manifest.shards == 0 {
            return Err(McError::Input(format!(
                "{where_}: the campaign id, run seeds, columns or shard count do not match its contents; the manifest was edited"
            )));
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            manifest,
            scenario,
            spec,
            dispersions,
        })
    }

    /// The runs of shard `s` (see the module header).
    pub fn shard_runs(&self, shard: u64) -> std::ops::Range<u64> {
        shard_range(self.manifest.runs, self.manifest.shards, shard)
    }

    /// The shard holding run `index`.
    pub fn shard_of(&self, index: u64) -> u64 {
        (0..self.manifest.shards)
            .find(|s| self.shard_runs(*s).contains(&index))
            .unwrap_or(0)
    }

    /// The scenario of run `index` and its dispersion samples.
    ///
    /// # Errors
    /// An index out of range, or a dispersed value the scenario refuses.
    pub fn run_scenario(&self, index: u64) -> Result<(Scenario, Vec<f64>), String> {
        let seed = *self.manifest.run_seeds.get(index as usize).ok_or_else(|| {
            format!(
                "run {index}: the campaign has runs 0 to {}",
                self.manifest.runs - 1
            )
        })?;
        disperse::dispersed_scenario(&self.scenario, &self.dispersions, seed)
    }

    /// Runs run `index` with the in-process engine and returns its result (not written).
    /// `extra` observes every step too (a recorder for `rerun`); the runtime metrics of the run
    /// come back for its time series. `inject_failure` makes the run fail on purpose (tests of
    /// the recovery path).
    pub fn execute(
        &self,
        index: u64,
        extra: Option<&mut dyn Observer>,
        inject_failure: bool,
    ) -> (RunResult, Metrics) {
        let start = Instant::now();
        let seed = self
            .manifest
            .run_seeds
            .get(index as usize)
            .copied()
            .unwrap_or(0);
        let mut metrics = Metrics::default();
        let mut result = RunResult {
            format: RESULT_FORMAT.into(),
            campaign_id: self.manifest.campaign_id.clone(),
            run: index,
            seed,
            status: RunStatus::Failed,
            error: None,
            values: Vec::new(),
            wall_s: 0.0,
        };
        let outcome = (|| -> Result<Vec<Option<f64>>, String> {
            if inject_failure {
                return Err("injected failure (ADCS_MC_FAIL_RUNS)".into());
            }
            let (scenario, drawn) = self.run_scenario(index)?;
            let mut engine = Engine::new(&scenario).map_err(|e| e.to_string())?;
            let mut wheels = WheelFigures {
                dt_s: scenario.simulation.dt_s,
                ..WheelFigures::default()
            };
            let stop = AtomicBool::new(false);
            let steps = {
                let mut observers: Vec<&mut dyn Observer> = vec![&mut metrics, &mut wheels];
                if let Some(x) = extra {
                    observers.push(x);
                }
                engine
                    .run(&mut Fanout(observers), &stop)
                    .map_err(|e| e.to_string())?
            };
            let completed = steps == scenario.steps();
            let mut values: Vec<Option<f64>> = drawn.into_iter().map(Some).collect();
            values.extend(evaluate(
                &self.spec, &scenario, &metrics, &wheels, completed,
            ));
            Ok(values)
        })();
        match outcome {
            Ok(values) => {
                result.status = RunStatus::Ok;
                result.values = RunResult::values_from(&self.manifest.columns, &values);
            }
            Err(e) => result.error = Some(e),
        }
        result.wall_s = start.elapsed().as_secs_f64();
        (result, metrics)
    }

    /// Runs the given runs on `jobs` threads, skipping those already done, writing each result
    /// atomically as it finishes. Returns what happened to each, in index order.
    ///
    /// # Errors
    /// A result file that cannot be written (the run's outcome is then lost: stop).
    pub fn run_many(
        &self,
        indices: &[u64],
        jobs: usize,
        inject_failures: &[u64],
    ) -> Result<Vec<(u64, Executed)>, McError> {
        let next = AtomicUsize::new(0);
        let out: Mutex<Vec<(u64, Executed)>> = Mutex::new(Vec::new());
        let write_error: Mutex<Option<String>> = Mutex::new(None);
        std::thread::scope(|scope| {
            for _ in 0..jobs.clamp(1, indices.len().max(1)) {
                scope.spawn(|| {
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        let Some(&index) = indices.get(k) else { break };
                        if write_error.lock().map(|e| e.is_some()).unwrap_or(true) {
                            break;
                        }
                        let state = read_state(&self.dir, &self.manifest.campaign_id, index);
                        let executed = if state.needs_run() {
                            let (r, _) =
                                self.execute(index, None, inject_failures.contains(&index));
                            let written = serde_json::to_string_pretty(&r)
                                .map_err(|e| e.to_string())
                                .and_then(|j| {
                                    write_atomic(&result_path(&self.dir, index), j.as_bytes())
                                });
                            if let Err(e) = written {
                                if let Ok(mut w) = write_error.lock() {
                                    *w = Some(e);
                                }
                                break;
                            }
                            Executed::Done(r)
                        } else {
                            Executed::Skipped
                        };
                        if let Ok(mut o) = out.lock() {
                            o.push((index, executed));
                        }
                    }
                });
            }
        });
        if let Some(e) = write_error.into_inner().ok().flatten() {
            return Err(McError::Run(e));
        }
        let mut out = out
            .into_inner()
            .map_err(|_| McError::Run("a worker thread panicked".into()))?;
        out.sort_by_key(|(i, _)| *i);
        Ok(out)
    }

    /// The state of every run, in index order, read from the result files alone.
    pub fn states(&self) -> Vec<RunState> {
        (0..self.manifest.runs)
            .map(|i| read_state(&self.dir, &self.manifest.campaign_id, i))
            .collect()
    }

    /// The shards holding a run that is missing, failed or corrupt.
    pub fn shards_to_resubmit(&self, states: &[RunState]) -> Vec<u64> {
        let mut shards: Vec<u64> = states
            .iter()
            .enumerate()
            .filter(|(_, s)| s.needs_run())
            .map(|(i, _)| self.shard_of(i as u64))
            .collect();
        shards.dedup();
        shards
    }
}

/// Runs `⌊s·N/K⌋ ≤ i < ⌊(s+1)·N/K⌋`.
pub fn shard_range(runs: u64, shards: u64, shard: u64) -> std::ops::Range<u64> {
    let edge = |s: u64| (u128::from(s) * u128::from(runs) / u128::from(shards.max(1))) as u64;
    edge(shard.min(shards))..edge((shard + 1).min(shards))
}

/// Reads `dir/manifest.json`.
///
/// # Errors
/// A missing or malformed manifest, naming the file.
pub fn read_manifest(dir: &Path) -> Result<Manifest, McError> {
    let path = dir.join("manifest.json");
    let text = std::fs::read_to_string(&path).map_err(|e| {
        McError::Input(format!(
            "{}: {e}; expected a campaign directory written by `adcs montecarlo plan`",
            path.display()
        ))
    })?;
    let m: Manifest = serde_json::from_str(&text)
        .map_err(|e| McError::Input(format!("{}: {e}", path.display())))?;
    if m.format != MANIFEST_FORMAT {
        return Err(McError::Input(format!(
            "{}: format `{}`; expected `{MANIFEST_FORMAT}`",
            path.display(),
            m.format
        )));
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_runs_contiguously() {
        for (n, k) in [(20, 4), (20, 3), (7, 7), (1001, 10), (5, 1)] {
            let mut all = Vec::new();
            let mut sizes = Vec::new();
            for s in 0..k {
                let r = shard_range(n, k, s);
                sizes.push(r.end - r.start);
                all.extend(r);
            }
            assert_eq!(all, (0..n).collect::<Vec<_>>(), "N={n} K={k}");
            let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
            assert!(hi - lo <= 1, "N={n} K={k}: {sizes:?}");
        }
    }
}
