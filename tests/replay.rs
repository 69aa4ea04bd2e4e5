//! Recordings people can use: bit-exact replay of the fixtures in `tests/fixtures/`, the
//! readable diff a changed node produces, export, and a recorder killed mid-run.
//!
//! The fixtures are recorded by `adcs fixtures regen` from the `tests/fixtures/*.toml`
//! scenarios. When a node's behaviour or a bus message changes on purpose, regenerate them with
//! `cargo run --release -- fixtures regen --force` and commit the new `.mcap` files.

mod common;

use common::{adcs, describe, out_dir, run};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const REGEN_HINT: &str = "if a node's behaviour or a bus message changed on purpose, regenerate \
                          the fixtures: `cargo run --release -- fixtures regen --force`";

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

/// The wheel names of a fixture's scenario (initial ones, then those its timeline adds).
fn wheel_names(toml: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(toml).unwrap();
    let s = adcs_scenario::Scenario::parse(&toml.display().to_string(), &text).unwrap();
    let mut names: Vec<String> = s.devices.wheels.iter().map(|w| w.name.clone()).collect();
    for e in &s.timeline {
        if let adcs_scenario::TimelineEvent::AddWheel { wheel, .. } = e {
            names.push(wheel.name.clone());
        }
    }
    names
}

#[test]
fn every_fixture_replays_bit_for_bit_for_every_node() {
    let mut fixtures: Vec<PathBuf> = std::fs::read_dir(fixture(""))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .collect();
    fixtures.sort();
    let names: Vec<String> = fixtures
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().to_string())
        .collect();
    for wanted in ["detumble", "roll30", "wheel_removal"] {
        assert!(
            names.iter().any(|n| n == wanted),
            "missing fixture {wanted}: {REGEN_HINT}"
        );
    }
    for mcap in &fixtures {
        let size = std::fs::metadata(mcap).unwrap().len();
        assert!(size < 2 * 1024 * 1024, "{}: {size} bytes", mcap.display());
        let mut nodes = vec!["ads".to_string(), "modes".into(), "mtq".into()];
        nodes.extend(
            wheel_names(&mcap.with_extension("toml"))
                .iter()
                .map(|n| format!("wheel:{n}")),
        );
        for node in &nodes {
            let path = mcap.to_string_lossy().to_string();
            let args = ["replay", path.as_str(), "--node", node.as_str(), "--check"];
            let out = adcs(&args);
            assert!(
                out.status.success(),
                "{}\n{REGEN_HINT}",
                describe(&args, &out)
            );
            let text = String::from_utf8_lossy(&out.stdout);
            assert!(text.contains("bit-identical"), "{text}");
            assert!(
                !text.contains(" 0 output messages"),
                "nothing compared: {text}"
            );
        }
    }
}

/// A deliberate change of a node's behaviour: the replay is given a scenario in which the
/// node is configured differently, and must fail naming the step, channel and field.
#[test]
fn a_changed_node_fails_the_replay_with_a_readable_diff() {
    let dir = out_dir("replay-diff");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(fixture("roll30.toml")).unwrap();
    let mcap = fixture("roll30.mcap").to_string_lossy().to_string();

    // Wheel rw1 tilted: its dot product (eq. 132) with the same commanded torque changes.
    let tilted = text.replacen(
        "axis = [0.8660254037844387, 0.0, 0.5]",
        "axis = [0.8191520442889918, 0.0, 0.573576436351046]",
        1,
    );
    assert_ne!(tilted, text);
    let changed = dir.join("tilted.toml");
    std::fs::write(&changed, tilted).unwrap();
    let changed = changed.to_string_lossy().to_string();
    let args = [
        "replay",
        &mcap,
        "--node",
        "wheel:rw1",
        "--check",
        "--scenario",
        &changed,
    ];
    let out = adcs(&args);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&args, &out));
    assert!(
        stdout.contains("first difference: step ") && stdout.contains("/wheel/1/"),
        "{}",
        describe(&args, &out)
    );
    assert!(
        stdout.contains("recorded ") && stdout.contains(", replayed "),
        "{stdout}"
    );
    assert!(
        stderr.contains("differs from the recording at step"),
        "{stderr}"
    );

    // The ads with another damping ratio: the gains it publishes differ from step 0.
    let damped = text.replacen("zeta = 1.0", "zeta = 1.25", 1);
    assert_ne!(damped, text);
    let changed = dir.join("damped.toml");
    std::fs::write(&changed, damped).unwrap();
    let changed = changed.to_string_lossy().to_string();
    let args = [
        "replay",
        &mcap,
        "--node",
        "ads",
        "--check",
        "--scenario",
        &changed,
    ];
    let out = adcs(&args);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&args, &out));
    assert!(
        stdout.contains("first difference: step 0: /attitude field zeta: recorded 1.0"),
        "{}",
        describe(&args, &out)
    );
    assert!(stdout.contains("replayed 1.25"), "{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Recordings made before the schemas were named the ROS 2 way (`adcs::AttitudeBus::v1`, no
/// `type_name` channel metadata) still read: `tests/fixtures/legacy/` holds roll30 as recorded
/// then, and every channel exports the same values as the current fixture's.
#[test]
fn recordings_with_the_older_schema_names_still_read() {
    let legacy = fixture("legacy/roll30-versioned-schema-names.mcap");
    let legacy = legacy.to_string_lossy().to_string();
    let current = fixture("roll30.mcap").to_string_lossy().to_string();
    let list = run(&["export", &legacy]);
    let list = String::from_utf8_lossy(&list.stdout).to_string();
    assert!(
        list.contains("/attitude,adcs::AttitudeBus::v1,400\n"),
        "{list}"
    );
    let topics: Vec<&str> = list
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').next())
        .collect();
    assert!(topics.len() > 10, "{list}");
    for topic in topics {
        let old = run(&["export", &legacy, "--topic", topic]).stdout;
        let new = run(&["export", &current, "--topic", topic]).stdout;
        assert!(!old.is_empty(), "{topic}: nothing exported");
        assert!(
            old == new,
            "{topic}: the older recording exports other values"
        );
    }
}

#[test]
fn export_lists_channels_and_writes_flattened_csv() {
    let mcap = fixture("roll30.mcap").to_string_lossy().to_string();
    let list = run(&["export", &mcap]);
    let list = String::from_utf8_lossy(&list.stdout);
    assert!(list.starts_with("topic,schema,messages\n"), "{list}");
    assert!(
        list.contains("/attitude,adcs/msg/AttitudeBus,400\n"),
        "{list}"
    );
    for view in [
        "/views/tf,foxglove.FrameTransforms,",
        "/views/scene,foxglove.SceneUpdate,",
        "/views/ground_track,foxglove.LocationFix,",
        "/views/plot,adcs.PlotValues,",
    ] {
        assert!(list.contains(view), "{view} missing from\n{list}");
    }

    let dir = out_dir("export");
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("attitude.csv").to_string_lossy().to_string();
    run(&["export", &mcap, "--topic", "/attitude", "--csv", &csv]);
    let lines = run(&["export", &mcap, "--topic", "/attitude"]);
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&lines.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 400);
    let mut reader = csv::Reader::from_path(&csv).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header[0], "log_time_ns");
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (q2, step) = (col("q_est_bi.2"), col("step"));
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 400);
    // The CSV carries the same numbers as the JSON lines, to the bit.
    for (row, json) in rows.iter().zip(&lines) {
        assert_eq!(
            row[step].parse::<u64>().unwrap(),
            json["step"].as_u64().unwrap()
        );
        let x: f64 = row[q2].parse().unwrap();
        assert_eq!(x.to_bits(), json["q_est_bi"][2].as_f64().unwrap().to_bits());
    }
    let bad = adcs(&["export", &mcap, "--topic", "/nope"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--topic /nope: no such channel"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fixtures_regen_refuses_to_overwrite_without_force() {
    let dir = out_dir("regen");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(fixture("roll30.toml"))
        .unwrap()
        .replacen("duration_s = 400.0", "duration_s = 120.0", 1);
    std::fs::write(dir.join("short.toml"), text).unwrap();
    let d = dir.to_string_lossy().to_string();
    run(&["fixtures", "regen", "--dir", &d]);
    let first = std::fs::read(dir.join("short.mcap")).unwrap();
    let again = adcs(&["fixtures", "regen", "--dir", &d]);
    assert_eq!(
        again.status.code(),
        Some(2),
        "{}",
        describe(&["fixtures"], &again)
    );
    assert!(String::from_utf8_lossy(&again.stderr).contains("pass --force"));
    run(&["fixtures", "regen", "--dir", &d, "--force"]);
    // Same scenario, same bytes.
    assert_eq!(std::fs::read(dir.join("short.mcap")).unwrap(), first);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A recorder killed with SIGKILL mid-run (here the in-process run's own process, which holds
/// the recorder) leaves a file that reads up to its last complete chunk, and the nodes replay
/// bit for bit over what it holds.
#[test]
fn a_killed_recorder_leaves_a_file_readable_to_its_last_chunk() {
    let dir = out_dir("killed");
    std::fs::create_dir_all(&dir).unwrap();
    // A day-long run records at 0.1 Hz by default: ask for every step, which replay needs.
    let text = std::fs::read_to_string(fixture("roll30.toml"))
        .unwrap()
        .replacen("duration_s = 400.0", "duration_s = 86400.0", 1)
        + "\n[recording]\nbus_period_s = 1.0\n";
    let scenario = dir.join("long.toml");
    std::fs::write(&scenario, text).unwrap();
    let out = dir.join("run");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_adcs"))
        .args([
            "run",
            &scenario.to_string_lossy(),
            "--out",
            &out.to_string_lossy(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mcap = out.join("run.mcap");
    // Many closed chunks (one every `CHUNK_STEPS` = 30 recorded steps, about 30 kB on disk).
    let enough = 2 * 400 * 1024;
    let start = Instant::now();
    while std::fs::metadata(&mcap).map_or(0, |m| m.len()) < enough {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it was killed"
        );
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "no chunk written"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let path = mcap.to_string_lossy().to_string();
    let list = run(&["export", &path]);
    let stderr = String::from_utf8_lossy(&list.stderr);
    assert!(stderr.contains("ends early"), "{stderr}");
    let list = String::from_utf8_lossy(&list.stdout);
    let sensors: u64 = list
        .lines()
        .find(|l| l.starts_with("/sensors,"))
        .and_then(|l| l.rsplit(',').next())
        .unwrap()
        .parse()
        .unwrap();
    assert!(sensors >= 200, "only {sensors} steps readable:\n{list}");
    for node in ["ads", "wheel:rw2"] {
        let out = run(&["replay", &path, "--node", node, "--check"]);
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains("bit-identical"), "{text}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The report grows with the recording: the control-law timeline and the body-space wheel
/// momentum are drawn, and a recording without wheels still gets every figure ("no data").
#[test]
fn the_report_draws_the_new_figures_and_survives_absent_channels() {
    let dir = out_dir("report-fixture");
    std::fs::create_dir_all(&dir).unwrap();
    let mcap = dir.join("run.mcap");
    std::fs::copy(fixture("detumble.mcap"), &mcap).unwrap();
    run(&["report", &dir.to_string_lossy()]);
    let png_size = |p: &Path| {
        let png = std::fs::read(p).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let w = u32::from_be_bytes([png[16], png[17], png[18], png[19]]);
        let h = u32::from_be_bytes([png[20], png[21], png[22], png[23]]);
        (w, h, png.len())
    };
    for stem in ["control_laws", "wheels"] {
        let (w, h, bytes) = png_size(&dir.join(format!("report/{stem}.png")));
        assert_eq!((w, h), (1100, 800), "{stem}");
        // A blank 1100×800 image deflates to a few kB; drawn curves and labels do not.
        assert!(bytes > 12_000, "{stem} looks blank: {bytes} bytes");
    }
    let svg = std::fs::read_to_string(dir.join("report/control_laws.svg")).unwrap();
    assert!(svg.contains("detumbling"), "law legend missing");

    // No wheels at all: the wheel figure says so instead of failing.
    let text = std::fs::read_to_string(fixture("detumble.toml")).unwrap();
    let start = text.find("[[devices.wheels]]").unwrap();
    let end = text.find("[control]").unwrap();
    let bare = format!(
        "{}[devices]\nwheels = []\n\n{}",
        &text[..start],
        &text[end..]
    )
    .replacen("duration_s = 600.0", "duration_s = 30.0", 1);
    let scenario = dir.join("bare.toml");
    std::fs::write(&scenario, bare).unwrap();
    let out = dir.join("bare");
    run(&[
        "run",
        &scenario.to_string_lossy(),
        "--out",
        &out.to_string_lossy(),
    ]);
    run(&["report", &out.to_string_lossy()]);
    let svg = std::fs::read_to_string(out.join("report/wheels.svg")).unwrap();
    assert!(
        svg.contains("no data in this recording"),
        "no-data title missing"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every channel the shipped Foxglove layout plots or shows exists in a recording (the SAR
/// target only appears during a SAR scan), so a renamed topic or field breaks this test.
#[test]
fn the_foxglove_layout_names_recorded_channels_and_fields() {
    let layout: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("foxglove/adcs.json"))
            .unwrap(),
    )
    .unwrap();
    let mcap = fixture("roll30.mcap").to_string_lossy().to_string();
    let mut paths = Vec::new();
    for panel in layout["configById"].as_object().unwrap().values() {
        for p in panel["paths"].as_array().into_iter().flatten() {
            paths.push(p["value"].as_str().unwrap().to_string());
        }
        if let Some(t) = panel["topicPath"].as_str() {
            paths.push(t.to_string());
        }
        for key in ["topics", "topicColors"] {
            for t in panel[key].as_object().into_iter().flat_map(|o| o.keys()) {
                paths.push(t.clone());
            }
        }
    }
    assert!(paths.len() >= 15, "{paths:?}");
    for path in &paths {
        // `/topic.field[i].sub` → topic and the field path.
        let (topic, field) = path.split_once('.').unwrap_or((path.as_str(), ""));
        if topic == "/views/sar_target" {
            continue;
        }
        let out = run(&["export", &mcap, "--topic", topic]);
        let first: serde_json::Value =
            serde_json::from_str(String::from_utf8_lossy(&out.stdout).lines().next().unwrap())
                .unwrap();
        let mut v = &first;
        for part in field.split('.').filter(|p| !p.is_empty()) {
            let (name, index) = match part.split_once('[') {
                Some((n, i)) => (n, Some(i.trim_end_matches(']').parse::<usize>().unwrap())),
                None => (part, None),
            };
            v = &v[name];
            if let Some(i) = index {
                v = &v[i];
            }
            assert!(!v.is_null(), "{path}: no field {part} in {first}");
        }
    }
}
