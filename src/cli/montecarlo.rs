//! `adcs montecarlo plan|run|status|merge|rerun`: Monte Carlo campaigns of the in-process
//! engine, run locally on threads or as a Slurm job array. The logic lives in the
//! `adcs-montecarlo` crate; this module reads flags and files and prints.

use super::Failure;
use adcs_montecarlo::campaign::{Campaign, Executed, McError, PlanRequest};
use adcs_montecarlo::results::{RunState, write_atomic};
use adcs_recording::Recorder;
use clap::{Args, Subcommand};
use std::path::{Path, PathBuf};

/// Environment variable of the fault-injection hook: a comma-separated list of run indices
/// that fail on purpose in this invocation (to test status, resubmission and merge).
pub const FAIL_RUNS_ENV: &str = "ADCS_MC_FAIL_RUNS";

const VERSION: &str = env!("CARGO_PKG_VERSION");

#[derive(Debug, Subcommand)]
pub enum MonteCarloCommand {
    /// Plan a campaign: validate every run's dispersed scenario and write C/manifest.json
    /// (and, with --sbatch, a ready Slurm array script C/campaign.sbatch).
    Plan(PlanArgs),
    /// Run a shard of a campaign (default: shard $SLURM_ARRAY_TASK_ID; without it, every
    /// shard), skipping runs already done; exits 1 if any run failed.
    Run(RunArgs),
    /// Name the missing and failed runs and the shards to resubmit (from the result files
    /// alone); exits 1 while the campaign is incomplete.
    Status(StatusArgs),
    /// Build C/campaign.csv and C/report.md from the result files.
    Merge(MergeArgs),
    /// Run one run again, bit for bit, with its recording (run.mcap, timeseries.csv).
    Rerun(RerunArgs),
}

#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Nominal scenario (TOML); its `[montecarlo]` section is the campaign unless --campaign-file.
    #[arg(long)]
    scenario: PathBuf,
    /// Campaign file (dispersions, metrics, requirements), instead of a `[montecarlo]` section.
    #[arg(long)]
    campaign_file: Option<PathBuf>,
    /// Number of runs N.
    #[arg(long)]
    runs: u64,
    /// Campaign seed S0.
    #[arg(long)]
    seed: u64,
    /// Number of shards K (Slurm array tasks).
    #[arg(long, default_value_t = 1)]
    shards: u64,
    /// Campaign directory (on a shared filesystem for a cluster).
    #[arg(long)]
    out: PathBuf,
    /// Also write C/campaign.sbatch, an array job of K tasks.
    #[arg(long)]
    sbatch: bool,
    /// sbatch: at most P tasks at once (`--array=0-(K-1)%P`).
    #[arg(long)]
    max_parallel: Option<u64>,
    /// sbatch: time limit per task in minutes.
    #[arg(long, default_value_t = 30)]
    time_min: u64,
    /// sbatch: memory per task in MB.
    #[arg(long, default_value_t = 1024)]
    mem_mb: u64,
    /// sbatch: CPUs per task (the task runs that many runs in parallel).
    #[arg(long, default_value_t = 1)]
    cpus_per_task: u64,
    /// sbatch: partition.
    #[arg(long)]
    partition: Option<String>,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// Campaign directory.
    #[arg(long)]
    campaign: PathBuf,
    /// Shard `i` or `i/K` (K must be the manifest's). Default: $SLURM_ARRAY_TASK_ID, else all.
    #[arg(long)]
    shard: Option<String>,
    /// Runs in parallel (threads). Default: $SLURM_CPUS_PER_TASK, else 1.
    #[arg(long)]
    jobs: Option<usize>,
}

#[derive(Debug, Args)]
pub struct StatusArgs {
    /// Campaign directory.
    #[arg(long)]
    campaign: PathBuf,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Campaign directory.
    #[arg(long)]
    campaign: PathBuf,
    /// Merge even with runs missing (they are listed in the report).
    #[arg(long)]
    allow_incomplete: bool,
}

#[derive(Debug, Args)]
pub struct RerunArgs {
    /// Campaign directory.
    #[arg(long)]
    campaign: PathBuf,
    /// Run index.
    #[arg(long)]
    run: u64,
    /// Output directory (default: C/rerun/run-NNNNNN).
    #[arg(long)]
    out: Option<PathBuf>,
}

fn failure(e: McError) -> Failure {
    match e {
        McError::Input(m) => Failure::Input(m),
        McError::Run(m) => Failure::Run(m),
    }
}

fn read(path: &Path) -> Result<String, Failure> {
    std::fs::read_to_string(path).map_err(|e| Failure::Input(format!("{}: {e}", path.display())))
}

/// Runs `adcs montecarlo …`.
pub fn run(cmd: &MonteCarloCommand) -> Result<(), Failure> {
    match cmd {
        MonteCarloCommand::Plan(a) => plan(a),
        MonteCarloCommand::Run(a) => run_shard(a),
        MonteCarloCommand::Status(a) => status(a),
        MonteCarloCommand::Merge(a) => merge(a),
        MonteCarloCommand::Rerun(a) => rerun(a),
    }
}

fn plan(a: &PlanArgs) -> Result<(), Failure> {
    let scenario_name = a.scenario.display().to_string();
    let scenario_text = read(&a.scenario)?;
    let campaign = match &a.campaign_file {
        Some(p) => Some((p.display().to_string(), read(p)?)),
        None => None,
    };
    let req = PlanRequest {
        scenario_name: &scenario_name,
        scenario_text: &scenario_text,
        campaign: campaign.as_ref().map(|(n, t)| (n.as_str(), t.as_str())),
        runs: a.runs,
        seed: a.seed,
        shards: a.shards,
        version: VERSION,
    };
    let c = Campaign::plan(&req, &a.out).map_err(failure)?;
    println!(
        "campaign {}: {} runs in {} shards, {} dispersed values, {} metric columns → {}",
        c.manifest.campaign_id,
        c.manifest.runs,
        c.manifest.shards,
        c.dispersions
            .iter()
            .map(|d| d.target.components())
            .sum::<usize>(),
        c.manifest.columns.len()
            - c.dispersions
                .iter()
                .map(|d| d.target.components())
                .sum::<usize>(),
        a.out.join("manifest.json").display()
    );
    if a.sbatch {
        // Slurm opens the task's output file before the script starts: the directory must exist.
        let logs = a.out.join("slurm");
        std::fs::create_dir_all(&logs)
            .map_err(|e| Failure::Run(format!("{}: {e}", logs.display())))?;
        let script = sbatch_script(a, &c)?;
        let path = a.out.join("campaign.sbatch");
        write_atomic(&path, script.as_bytes()).map_err(Failure::Run)?;
        println!("submit with: sbatch {}", path.display());
    }
    Ok(())
}

fn sbatch_script(a: &PlanArgs, c: &Campaign) -> Result<String, Failure> {
    let exe = std::env::current_exe()
        .and_then(|p| p.canonicalize())
        .map_err(|e| Failure::Run(format!("locating the adcs binary: {e}")))?;
    let dir = a
        .out
        .canonicalize()
        .map_err(|e| Failure::Run(format!("{}: {e}", a.out.display())))?;
    let k = c.manifest.shards;
    let throttle = a.max_parallel.map_or(String::new(), |p| format!("%{p}"));
    let partition = a
        .partition
        .as_ref()
        .map_or(String::new(), |p| format!("#SBATCH --partition={p}\n"));
    Ok(format!(
        "#!/bin/bash\n\
         # Slurm array job of campaign {id}: one task per shard, written by `adcs montecarlo plan`.\n\
         # The campaign directory and the binary must be on a filesystem every node sees.\n\
         # Resubmit only some shards with `sbatch --array=LIST {dir}/campaign.sbatch`.\n\
         #SBATCH --job-name=adcs-mc-{id}\n\
         #SBATCH --array=0-{last}{throttle}\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task={cpus}\n\
         #SBATCH --time={time}\n\
         #SBATCH --mem={mem}M\n\
         #SBATCH --output={dir}/slurm/%A_%a.out\n\
         {partition}\
         exec {exe} montecarlo run --campaign {dir} --shard \"$SLURM_ARRAY_TASK_ID/{k}\" --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\"\n",
        id = c.manifest.campaign_id,
        last = k - 1,
        cpus = a.cpus_per_task,
        time = a.time_min,
        mem = a.mem_mb,
        dir = shell_quote(&dir),
        exe = shell_quote(&exe),
    ))
}

fn shell_quote(p: &Path) -> String {
    let s = p.display().to_string();
    if s.chars()
        .all(|c| c.is_ascii_alphanumeric() || "/._-+".contains(c))
    {
        s
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

fn parse_shard(text: &str, shards: u64, from: &str) -> Result<u64, Failure> {
    let bad = |why: String| Failure::Input(format!("{from} is `{text}`: {why}"));
    let (i, k) = match text.split_once('/') {
        Some((i, k)) => (i, Some(k)),
        None => (text, None),
    };
    let i: u64 = i
        .trim()
        .parse()
        .map_err(|_| bad("expected a shard number `i` or `i/K`".into()))?;
    if let Some(k) = k {
        let k: u64 = k
            .trim()
            .parse()
            .map_err(|_| bad("expected `i/K` with a whole K".into()))?;
        if k != shards {
            return Err(bad(format!(
                "the campaign has {shards} shards; K comes from the manifest"
            )));
        }
    }
    if i >= shards {
        return Err(bad(format!("expected a shard in 0..{shards}")));
    }
    Ok(i)
}

fn injected_failures() -> Result<Vec<u64>, Failure> {
    match std::env::var(FAIL_RUNS_ENV) {
        Err(_) => Ok(Vec::new()),
        Ok(v) if v.trim().is_empty() => Ok(Vec::new()),
        Ok(v) => v
            .split(',')
            .map(|s| {
                s.trim().parse::<u64>().map_err(|_| {
                    Failure::Input(format!(
                        "{FAIL_RUNS_ENV} is `{v}`; expected comma-separated run indices"
                    ))
                })
            })
            .collect(),
    }
}

fn run_shard(a: &RunArgs) -> Result<(), Failure> {
    let c = Campaign::open(&a.campaign, VERSION).map_err(failure)?;
    let shards = c.manifest.shards;
    let shard = match (&a.shard, std::env::var("SLURM_ARRAY_TASK_ID")) {
        (Some(s), _) => Some(parse_shard(s, shards, "--shard")?),
        (None, Ok(s)) => Some(parse_shard(&s, shards, "SLURM_ARRAY_TASK_ID")?),
        (None, Err(_)) => None,
    };
    let jobs = match (a.jobs, std::env::var("SLURM_CPUS_PER_TASK")) {
        (Some(j), _) => j,
        (None, Ok(s)) => s.trim().parse().map_err(|_| {
            Failure::Input(format!(
                "SLURM_CPUS_PER_TASK is `{s}`; expected a whole number"
            ))
        })?,
        (None, Err(_)) => 1,
    };
    if jobs == 0 {
        return Err(Failure::Input("--jobs is 0; expected at least 1".into()));
    }
    let indices: Vec<u64> = match shard {
        Some(s) => c.shard_runs(s).collect(),
        None => (0..c.manifest.runs).collect(),
    };
    let inject = injected_failures()?;
    let outcome = c.run_many(&indices, jobs, &inject).map_err(failure)?;
    let mut ran = 0;
    let mut skipped = 0;
    let mut failed = Vec::new();
    let mut wall_s = 0.0;
    for (i, e) in &outcome {
        match e {
            Executed::Skipped => skipped += 1,
            Executed::Done(r) => {
                ran += 1;
                wall_s += r.wall_s;
                if let Some(err) = &r.error {
                    failed.push(format!("run {i} (seed {}): {err}", r.seed));
                }
            }
        }
    }
    let which = shard.map_or("all shards".to_string(), |s| format!("shard {s}/{shards}"));
    println!(
        "campaign {} {which}: {ran} run, {skipped} already done, {} failed ({:.3} s of run time)",
        c.manifest.campaign_id,
        failed.len(),
        wall_s
    );
    if failed.is_empty() {
        Ok(())
    } else {
        for f in &failed {
            eprintln!("failed: {f}");
        }
        Err(Failure::Run(format!(
            "{} of {} runs of {which} failed",
            failed.len(),
            indices.len()
        )))
    }
}

fn status(a: &StatusArgs) -> Result<(), Failure> {
    let c = Campaign::open(&a.campaign, VERSION).map_err(failure)?;
    let states = c.states();
    let count = |f: fn(&RunState) -> bool| states.iter().filter(|s| f(s)).count();
    let ok = count(|s| matches!(s, RunState::Ok(_)));
    let failed = count(|s| matches!(s, RunState::Failed(_)));
    let missing = count(|s| matches!(s, RunState::Missing));
    let corrupt = count(|s| matches!(s, RunState::Corrupt(_)));
    println!(
        "campaign {}: {} runs in {} shards: {ok} ok, {failed} failed, {missing} missing, {corrupt} corrupt",
        c.manifest.campaign_id, c.manifest.runs, c.manifest.shards
    );
    for (i, s) in states.iter().enumerate() {
        let shard = c.shard_of(i as u64);
        match s {
            RunState::Failed(r) => println!(
                "failed: run {i} (seed {}, shard {shard}): {}",
                r.seed,
                r.error.as_deref().unwrap_or("")
            ),
            RunState::Missing => println!("missing: run {i} (shard {shard})"),
            RunState::Corrupt(m) => println!("corrupt: run {i} (shard {shard}): {m}"),
            RunState::Ok(_) => {}
        }
    }
    let shards = c.shards_to_resubmit(&states);
    if shards.is_empty() {
        println!(
            "complete: merge with `adcs montecarlo merge --campaign {}`",
            a.campaign.display()
        );
        return Ok(());
    }
    let list = shards
        .iter()
        .map(u64::to_string)
        .collect::<Vec<_>>()
        .join(",");
    println!("resubmit shards: {list}");
    println!(
        "  sbatch --array={list} {}",
        a.campaign.join("campaign.sbatch").display()
    );
    println!(
        "  or locally: adcs montecarlo run --campaign {} --shard I",
        a.campaign.display()
    );
    Err(Failure::Run(format!(
        "campaign incomplete: {} of {} runs need running (shards {list})",
        failed + missing + corrupt,
        c.manifest.runs
    )))
}

fn merge(a: &MergeArgs) -> Result<(), Failure> {
    let c = Campaign::open(&a.campaign, VERSION).map_err(failure)?;
    let table = adcs_montecarlo::merge::merge(&c, a.allow_incomplete).map_err(failure)?;
    let failed = table.rows.iter().filter(|r| !r.ok).count();
    let figures = merge_figures(&c, &table, &a.campaign)?;
    println!(
        "campaign {}: {} rows ({failed} failed, {} without result) → {}, {}{figures}",
        c.manifest.campaign_id,
        table.rows.len(),
        table.missing.len(),
        a.campaign.join("campaign.csv").display(),
        a.campaign.join("report.md").display()
    );
    Ok(())
}

/// The finite values of column `i`, sorted.
fn column_values(table: &adcs_montecarlo::merge::Table, i: usize) -> Vec<f64> {
    let mut v: Vec<f64> = table
        .rows
        .iter()
        .filter_map(|r| r.values.get(i).copied().flatten())
        .filter(|v| v.is_finite())
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

/// Draws the report's histograms (`histograms.png|svg`, one panel per column that is not
/// constant, the text's 10 equal bins) and the empirical CDF of every metric with a requirement, its bound as a line
/// (`cdf.png|svg`), beside `report.md`. Returns what to add to the summary line.
fn merge_figures(
    c: &Campaign,
    table: &adcs_montecarlo::merge::Table,
    dir: &Path,
) -> Result<String, Failure> {
    use super::{plot_failure, save_figure};
    use adcs_plot::{Axis, Figure, LegendPos, RefLine, Rgb, Series};
    let mut written = Vec::new();
    let mut panels = Vec::new();
    for (i, name) in table.columns.iter().enumerate() {
        let vals = column_values(table, i);
        // A constant column (a fixed step count, a success flag) has nothing to draw.
        if vals.first() == vals.last() {
            continue;
        }
        let Some((edges, counts)) = adcs_montecarlo::stats::histogram(&vals, 10) else {
            continue;
        };
        // Bars as a closed step outline.
        let mut x = vec![edges[0]];
        let mut y = vec![0.0];
        for (k, n) in counts.iter().enumerate() {
            x.extend([edges[k], edges[k + 1]]);
            y.extend([*n as f64, *n as f64]);
        }
        x.push(edges[counts.len()]);
        y.push(0.0);
        let series = Series::new("", x.clone(), y.clone())
            .map_err(plot_failure)?
            .band(vec![0.0; y.len()], y)
            .map_err(plot_failure)?
            .width_px(1.5)
            .map_err(plot_failure)?;
        panels.push(
            adcs_plot::Panel::new(Axis::linear(name.as_str()), Axis::linear("runs"))
                .series(series)
                .legend(LegendPos::None),
        );
    }
    if !panels.is_empty() {
        let cols = 2.min(panels.len());
        let rows = panels.len().div_ceil(cols);
        let mut fig = Figure::new(
            1200,
            (260 * rows as u32).clamp(350, adcs_plot::MAX_DIMENSION_PX),
            format!(
                "{}: histograms ({} runs)",
                c.manifest.campaign_id,
                table.rows.len()
            ),
        )
        .map_err(plot_failure)?
        .grid(rows, cols)
        .map_err(plot_failure)?;
        for p in panels {
            fig = fig.panel(p);
        }
        for ext in ["png", "svg"] {
            let path = dir.join(format!("histograms.{ext}"));
            save_figure(&fig, &path)?;
        }
        written.push("histograms.png");
    }
    let mut cdfs = Vec::new();
    for r in &c.spec.requirements {
        let Some(i) = table.columns.iter().position(|c| *c == r.metric) else {
            continue;
        };
        let vals = column_values(table, i);
        if vals.is_empty() {
            continue;
        }
        let n = vals.len() as f64;
        let p: Vec<f64> = (1..=vals.len()).map(|k| k as f64 / n).collect();
        let mut panel = adcs_plot::Panel::new(
            Axis::linear(r.metric.as_str()),
            Axis::linear("fraction of runs ≤ x")
                .with_range(0.0, 1.02)
                .map_err(plot_failure)?,
        )
        .series(
            Series::new("empirical CDF", vals, p)
                .map_err(plot_failure)?
                .step()
                .width_px(2.0)
                .map_err(plot_failure)?,
        )
        .legend(LegendPos::BottomRight);
        for (bound, what) in [(r.max, "max"), (r.min, "min")] {
            if let Some(b) = bound {
                panel = panel.ref_line(
                    RefLine::vertical(b)
                        .map_err(plot_failure)?
                        .label(format!("requirement: {what} {b}"))
                        .color(Rgb::VERMILLION),
                );
            }
        }
        cdfs.push(panel);
    }
    if !cdfs.is_empty() {
        let rows = cdfs.len().div_ceil(2);
        let cols = 2.min(cdfs.len());
        let mut fig = Figure::new(
            1100,
            (380 * rows as u32).clamp(420, adcs_plot::MAX_DIMENSION_PX),
            format!(
                "{}: requirement metrics, empirical CDF",
                c.manifest.campaign_id
            ),
        )
        .map_err(plot_failure)?
        .grid(rows, cols)
        .map_err(plot_failure)?;
        for p in cdfs {
            fig = fig.panel(p);
        }
        for ext in ["png", "svg"] {
            save_figure(&fig, &dir.join(format!("cdf.{ext}")))?;
        }
        written.push("cdf.png");
    }
    Ok(if written.is_empty() {
        String::new()
    } else {
        format!(", figures {} (and .svg)", written.join(", "))
    })
}

fn rerun(a: &RerunArgs) -> Result<(), Failure> {
    let c = Campaign::open(&a.campaign, VERSION).map_err(failure)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| a.campaign.join("rerun").join(format!("run-{:06}", a.run)));
    std::fs::create_dir_all(&out).map_err(|e| Failure::Run(format!("{}: {e}", out.display())))?;
    let (scenario, _) = c
        .run_scenario(a.run)
        .map_err(|e| Failure::Input(format!("--run {}: {e}", a.run)))?;
    let name = format!(
        "{} (campaign {} run {})",
        c.manifest.scenario_name, c.manifest.campaign_id, a.run
    );
    let mcap = out.join("run.mcap");
    // The recording carries the nominal scenario text: the dispersed scenario exists only as
    // a parsed value (a replay must re-apply the run's dispersions).
    let mut recorder = Recorder::create_for_run(&mcap, &scenario, &name, &c.manifest.scenario_text)
        .map_err(Failure::Run)?;
    let (result, metrics) = c.execute(a.run, Some(&mut recorder), false);
    recorder
        .finish()
        .map_err(|e| Failure::Run(format!("{}: {e}", mcap.display())))?;
    let json = serde_json::to_string_pretty(&result).map_err(|e| Failure::Run(e.to_string()))?;
    write_atomic(&out.join("result.json"), json.as_bytes()).map_err(Failure::Run)?;
    write_atomic(&out.join("timeseries.csv"), metrics.to_csv().as_bytes()).map_err(Failure::Run)?;
    let stored = adcs_montecarlo::results::read_state(&c.dir, &c.manifest.campaign_id, a.run);
    let same = |r: &adcs_montecarlo::RunResult| {
        r.status == result.status && r.values == result.values && r.error == result.error
    };
    let verdict = match &stored {
        RunState::Ok(r) | RunState::Failed(r) if same(r) => {
            "bit-identical to the campaign's result"
        }
        RunState::Ok(_) | RunState::Failed(_) => "DIFFERENT from the campaign's result",
        RunState::Missing => "no campaign result to compare with",
        RunState::Corrupt(_) => "the campaign's result file is corrupt",
    };
    println!(
        "run {} (seed {}): {} → {}: {verdict}",
        a.run,
        result.seed,
        match result.status {
            adcs_montecarlo::RunStatus::Ok => "ok",
            adcs_montecarlo::RunStatus::Failed => "failed",
        },
        out.display()
    );
    match &stored {
        RunState::Ok(r) | RunState::Failed(r) if !same(r) => Err(Failure::Run(format!(
            "run {} did not reproduce: {} vs {}",
            a.run,
            out.join("result.json").display(),
            adcs_montecarlo::results::result_path(&c.dir, a.run).display()
        ))),
        _ => match &result.error {
            Some(e) => Err(Failure::Run(format!("run {} failed: {e}", a.run))),
            None => Ok(()),
        },
    }
}
