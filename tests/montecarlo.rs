//! End-to-end tests of `adcs montecarlo` without a scheduler: a campaign's table does not
//! depend on the shard count, the shard order or `--jobs`; runs already done are skipped; a
//! failed run is named with its shard and rerun; a result file that is missing (whatever a
//! scheduler claimed) is found; `rerun` reproduces a run bit for bit; bad input is refused.
//!
//! Budget: about 25 runs of the one-minute `scenarios/mc_pointing60.toml`.

mod common;

use common::{adcs, describe, run, scenario};
use std::path::{Path, PathBuf};

fn campaign_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("adcs-mc-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn s(p: &Path) -> String {
    p.to_string_lossy().to_string()
}

fn plan(dir: &Path, runs: u32, shards: u32) {
    run(&[
        "montecarlo",
        "plan",
        "--scenario",
        &scenario("mc_pointing60.toml"),
        "--runs",
        &runs.to_string(),
        "--seed",
        "2019",
        "--shards",
        &shards.to_string(),
        "--out",
        &s(dir),
    ]);
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn the_table_is_the_same_for_any_shard_count_order_and_jobs() {
    let a = campaign_dir("jobs2");
    plan(&a, 8, 1);
    run(&["montecarlo", "run", "--campaign", &s(&a), "--jobs", "2"]);
    run(&["montecarlo", "merge", "--campaign", &s(&a)]);

    let b = campaign_dir("shards3");
    plan(&b, 8, 3);
    for shard in ["2/3", "0", "1/3"] {
        run(&["montecarlo", "run", "--campaign", &s(&b), "--shard", shard]);
    }
    run(&["montecarlo", "merge", "--campaign", &s(&b)]);

    let (csv_a, csv_b) = (read(&a.join("campaign.csv")), read(&b.join("campaign.csv")));
    assert_eq!(csv_a, csv_b, "tables differ between --jobs 2 and 3 shards");
    assert_eq!(read(&a.join("report.md")), read(&b.join("report.md")));
    // The figures beside the report are as reproducible as the text.
    for f in ["histograms.svg", "cdf.svg"] {
        let svg = read(&a.join(f));
        assert!(svg.contains("<svg"), "{f}");
        assert_eq!(
            svg,
            read(&b.join(f)),
            "{f} differs between --jobs 2 and 3 shards"
        );
    }
    // 8 rows, every one ok, seeds all different (derived per index).
    let rows: Vec<&str> = csv_a.lines().skip(1).collect();
    assert_eq!(rows.len(), 8);
    assert!(
        rows.iter().all(|r| r.split(',').nth(2) == Some("ok")),
        "{csv_a}"
    );
    let mut seeds: Vec<&str> = rows.iter().map(|r| r.split(',').nth(1).unwrap()).collect();
    seeds.sort_unstable();
    seeds.dedup();
    assert_eq!(seeds.len(), 8);
    // The dispersions really vary the runs: no two rows share their sampled initial attitude.
    let header: Vec<&str> = csv_a.lines().next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "spacecraft.initial_attitude_lvlh_euler123_deg[0]")
        .expect("the dispersion column");
    let mut firsts: Vec<&str> = rows
        .iter()
        .map(|r| r.split(',').nth(col).unwrap())
        .collect();
    firsts.dedup();
    assert_eq!(firsts.len(), 8);

    // Running again is idempotent: nothing runs, no result file changes.
    let before = read(&a.join("results/run-000003.json"));
    let out = run(&["montecarlo", "run", "--campaign", &s(&a), "--jobs", "2"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("0 run, 8 already done"), "{text}");
    assert_eq!(before, read(&a.join("results/run-000003.json")));

    // One run, reproduced on its own with its recording, is bit-identical.
    let out = run(&["montecarlo", "rerun", "--campaign", &s(&a), "--run", "3"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("bit-identical"), "{text}");
    let rerun_dir = a.join("rerun/run-000003");
    assert!(std::fs::metadata(rerun_dir.join("run.mcap")).unwrap().len() > 0);
    assert_eq!(read(&rerun_dir.join("timeseries.csv")).lines().count(), 61);

    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn failed_and_missing_runs_are_named_with_their_shards_and_rerun() {
    let c = campaign_dir("recover");
    plan(&c, 6, 3);
    // Run 3 (shard 1 of 3: runs 2 and 3) fails on purpose; the others run on.
    let args = ["montecarlo", "run", "--campaign", &s(&c), "--jobs", "2"];
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_adcs"))
        .args(args)
        .env("ADCS_MC_FAIL_RUNS", "3")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", describe(&args, &out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("failed: run 3"));
    // A shard "COMPLETED" by a scheduler that never wrote its result: remove run 5's file.
    std::fs::remove_file(c.join("results/run-000005.json")).unwrap();

    let args = ["montecarlo", "status", "--campaign", &s(&c)];
    let out = adcs(&args);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&args, &out));
    assert!(text.contains("4 ok, 1 failed, 1 missing"), "{text}");
    assert!(text.contains("failed: run 3 (seed "), "{text}");
    assert!(text.contains("injected failure"), "{text}");
    assert!(text.contains("missing: run 5 (shard 2)"), "{text}");
    assert!(text.contains("resubmit shards: 1,2"), "{text}");

    // Merge refuses a table with a run missing and says which shards to resubmit.
    let args = ["montecarlo", "merge", "--campaign", &s(&c)];
    let out = adcs(&args);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&args, &out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("resubmit shards 1,2"),
        "{}",
        describe(&args, &out)
    );

    for shard in ["1", "2"] {
        run(&["montecarlo", "run", "--campaign", &s(&c), "--shard", shard]);
    }
    let out = run(&["montecarlo", "status", "--campaign", &s(&c)]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("6 ok, 0 failed, 0 missing"));
    run(&["montecarlo", "merge", "--campaign", &s(&c)]);
    let _ = std::fs::remove_dir_all(&c);
}

#[test]
fn bad_input_names_the_file_the_field_and_what_was_expected() {
    let dir = campaign_dir("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let spec = dir.join("c.toml");
    std::fs::write(
        &spec,
        "[[dispersions]]\ntarget = \"spacecraft.mass_kg\"\ndistribution = \"normal\"\nsigma = 1.0\n",
    )
    .unwrap();
    let base = scenario("roll30.toml");
    let args = [
        "montecarlo",
        "plan",
        "--scenario",
        &base,
        "--campaign-file",
        &s(&spec),
        "--runs",
        "4",
        "--seed",
        "1",
        "--out",
        &s(&dir.join("c")),
    ];
    let out = adcs(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&args, &out));
    assert!(
        err.contains(
            "c.toml: dispersions[0].target: unknown target `spacecraft.mass_kg`; expected one of"
        ),
        "{err}"
    );
    // A dispersion that can make the damping ratio negative (issue 17): refused at planning,
    // not planned and then failed in every run that draws one.
    for (dist, expected) in [
        (
            "distribution = \"uniform\"\nlow = -2.0\nhigh = 0.5\napply = \"add\"\n",
            "its range reaches -1",
        ),
        (
            "distribution = \"normal\"\nmean = 0.0\nsigma = 0.5\napply = \"add\"\n",
            "its mean − 5σ gives -1.5",
        ),
    ] {
        std::fs::write(
            &spec,
            format!("[[dispersions]]\ntarget = \"control.zeta\"\n{dist}"),
        )
        .unwrap();
        let out = adcs(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{}", describe(&args, &out));
        assert!(
            err.contains(
                "c.toml: dispersions[0].target: `control.zeta` is a damping ratio and must stay > 0"
            ) && err.contains(expected)
                && err.contains("expected a distribution whose values stay > 0"),
            "{err}"
        );
        assert!(!dir.join("c/manifest.json").exists(), "planned anyway");
    }
    // A safe one is planned.
    std::fs::write(
        &spec,
        "[[dispersions]]\ntarget = \"control.zeta\"\ndistribution = \"uniform\"\nlow = 0.8\nhigh = 1.2\napply = \"scale\"\n",
    )
    .unwrap();
    let out = adcs(&args);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&args, &out));
    // A shard count that is not the manifest's.
    let c = dir.join("ok");
    plan(&c, 2, 2);
    let args = ["montecarlo", "run", "--campaign", &s(&c), "--shard", "0/4"];
    let out = adcs(&args);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&args, &out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("the campaign has 2 shards"));
    let _ = std::fs::remove_dir_all(&dir);
}
