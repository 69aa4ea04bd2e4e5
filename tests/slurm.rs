//! The campaign on a real Slurm: a job array of 4 shards runs 20 runs, one run fails once,
//! `status` names its shard from the result files, only that shard is resubmitted, and the
//! merged table equals, byte for byte, a local `--jobs 2` run of the same campaign and a run
//! of it planned with 3 shards.
//!
//! Needs `sinfo`/`sbatch`/`squeue` and a running cluster (`.ci/run` starts one with
//! `.ci/slurm.sh`). Without them the test is skipped with a loud message, unless
//! `ADCS_REQUIRE_SLURM` is set to anything but `0` (CI sets 1), where it fails.
//!
//! Budget: 60 runs of the one-minute `scenarios/mc_pointing60.toml` plus Slurm's scheduling.

mod common;

use common::{describe, run, scenario};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// How long a job may take before the test gives up and prints the cluster's state: a guard
/// against a hung cluster, not a performance assertion.
const JOB_HANG_GUARD: Duration = Duration::from_secs(600);

fn slurm_available() -> bool {
    Command::new("sinfo")
        .args(["-h", "-o", "%T"])
        .output()
        .is_ok_and(|o| o.status.success() && !o.stdout.is_empty())
}

fn tool(cmd: &str, args: &[&str]) -> Output {
    let out = Command::new(cmd)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("{cmd}: {e}"));
    assert!(
        out.status.success(),
        "{cmd} {}\nexit {:?}\n{}\n{}",
        args.join(" "),
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Submits the campaign's array script and waits until no task of it is queued or running.
fn submit_and_wait(script: &Path, extra: &[&str]) -> (String, Duration) {
    let mut args = vec!["--parsable"];
    args.extend_from_slice(extra);
    let script = script.to_string_lossy().to_string();
    args.push(&script);
    let start = Instant::now();
    let out = tool("sbatch", &args);
    let job = String::from_utf8_lossy(&out.stdout)
        .trim()
        .split(';')
        .next()
        .unwrap_or_default()
        .to_string();
    assert!(!job.is_empty(), "sbatch printed no job id");
    loop {
        let q = tool("squeue", &["-h", "-j", &job]);
        if q.stdout.is_empty() {
            break;
        }
        if start.elapsed() > JOB_HANG_GUARD {
            let info = tool("scontrol", &["show", "job", &job]);
            panic!(
                "job {job} still queued after {JOB_HANG_GUARD:?}:\n{}\n{}",
                String::from_utf8_lossy(&q.stdout),
                String::from_utf8_lossy(&info.stdout)
            );
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    (job, start.elapsed())
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("adcs-slurm-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn s(p: &Path) -> String {
    p.to_string_lossy().to_string()
}

fn plan(out: &Path, shards: &str, sbatch: bool) {
    let sc = scenario("mc_pointing60.toml");
    let o = s(out);
    let mut args = vec![
        "montecarlo",
        "plan",
        "--scenario",
        &sc,
        "--runs",
        "20",
        "--seed",
        "11",
        "--shards",
        shards,
        "--out",
        &o,
    ];
    if sbatch {
        args.extend(["--sbatch", "--time-min", "10", "--mem-mb", "500"]);
    }
    run(&args);
}

#[test]
fn a_job_array_with_one_failed_run_recovers_to_the_local_table() {
    if !slurm_available() {
        if std::env::var("ADCS_REQUIRE_SLURM").is_ok_and(|v| !v.is_empty() && v != "0") {
            panic!("ADCS_REQUIRE_SLURM is set but no Slurm cluster answers `sinfo`");
        }
        // Straight to the process' stderr: libtest captures `eprintln!` of passing tests.
        let _ = std::io::Write::write_all(
            &mut std::io::stderr(),
            b"\n\n!!!!! SKIPPED tests/slurm.rs: no Slurm cluster (`sinfo` is absent or has no node).\n\
              !!!!! Run `. .ci/slurm.sh && slurm_up` as root first, or set ADCS_REQUIRE_SLURM=1 to fail.\n\n",
        );
        return;
    }
    let c = dir("array");
    plan(&c, "4", true);
    let script = c.join("campaign.sbatch");
    let text = std::fs::read_to_string(&script).unwrap();
    assert!(text.contains("#SBATCH --array=0-3\n"), "{text}");

    // Run 7 (shard 1: runs 5..10) fails in this submission only.
    let (_, first) = submit_and_wait(&script, &["--export=ALL,ADCS_MC_FAIL_RUNS=7"]);
    let args = ["montecarlo", "status", "--campaign", &s(&c)];
    let out = common::adcs(&args);
    let status = String::from_utf8_lossy(&out.stdout).to_string();
    assert_eq!(out.status.code(), Some(1), "{}", describe(&args, &out));
    assert!(status.contains("19 ok, 1 failed, 0 missing"), "{status}");
    assert!(status.contains("failed: run 7 (seed "), "{status}");
    assert!(status.contains("resubmit shards: 1\n"), "{status}");

    // Resubmit only the failed shard; it skips its four runs already done.
    let (_, second) = submit_and_wait(&script, &["--array=1"]);
    let out = run(&args);
    assert!(String::from_utf8_lossy(&out.stdout).contains("20 ok, 0 failed, 0 missing"));
    let log = std::fs::read_dir(c.join("slurm"))
        .unwrap()
        .filter_map(Result::ok)
        .map(|e| std::fs::read_to_string(e.path()).unwrap_or_default())
        .collect::<Vec<_>>()
        .join("\n");
    assert!(
        log.contains("shard 1/4: 1 run, 4 already done, 0 failed"),
        "{log}"
    );
    run(&["montecarlo", "merge", "--campaign", &s(&c)]);
    let slurm_csv = std::fs::read_to_string(c.join("campaign.csv")).unwrap();
    eprintln!(
        "slurm: 4-task array of 20 runs in {:.2} s, resubmitted shard in {:.2} s",
        first.as_secs_f64(),
        second.as_secs_f64()
    );

    // The same campaign with no scheduler, two threads.
    let local = dir("local");
    plan(&local, "4", false);
    run(&["montecarlo", "run", "--campaign", &s(&local), "--jobs", "2"]);
    run(&["montecarlo", "merge", "--campaign", &s(&local)]);
    let local_csv = std::fs::read_to_string(local.join("campaign.csv")).unwrap();
    assert_eq!(
        slurm_csv, local_csv,
        "Slurm table differs from the local --jobs 2 one"
    );

    // The same campaign planned with 3 shards, run shard by shard.
    let three = dir("three");
    plan(&three, "3", false);
    for shard in ["0/3", "1/3", "2/3"] {
        run(&[
            "montecarlo",
            "run",
            "--campaign",
            &s(&three),
            "--shard",
            shard,
        ]);
    }
    run(&["montecarlo", "merge", "--campaign", &s(&three)]);
    let three_csv = std::fs::read_to_string(three.join("campaign.csv")).unwrap();
    assert_eq!(
        slurm_csv, three_csv,
        "Slurm table differs from the 3-shard one"
    );
    assert_eq!(slurm_csv.lines().count(), 21);

    for d in [&c, &local, &three] {
        let _ = std::fs::remove_dir_all(d);
    }
}
