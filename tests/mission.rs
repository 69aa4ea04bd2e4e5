//! The 36-hour mission of thesis chapter 12 (`scenarios/infante_mission.toml`), flown by the real
//! `adcs` binary with every node in one process, and checked against the thesis' success
//! criteria from its `summary.json`:
//! - detumbled (thesis §12: "in the first eight hours … stabilizes around this time"): within
//!   [`DETUMBLE_BOUND_H`];
//! - the solar panels and the outer magnetometer deployed;
//! - both SAR scans performed, rolled to 30°, with the pointing error within the 0.25°
//!   requirement of thesis §3 during the scan;
//! - the power system recovers from both low-power events;
//! - every failure's transient is reported (the thesis: 5–15°, §12).
//!
//! A one-hour variant ([`one_hour_variant`]) flies the first SAR pass from a detumbled,
//! deployed start with the two failures right after the scan: the same machines and checks in a
//! few seconds.

mod common;

use common::{describe, out_dir, scenario};

/// Thesis §12 gives "about 8 h" for the detumbling; a different seed, inertia model and
/// magnetometer noise move it by hours, so the bound is the time of the first SAR preparation
/// (14.3 h): a later detumbling would lose the first scan.
const DETUMBLE_BOUND_H: f64 = 14.3;

/// Thesis §3: 0.25° (3σ) during SAR.
const SAR_REQUIREMENT_DEG: f64 = 0.25;

/// Tolerance on the mean roll during a scan against the commanded 30° \[deg\]: the pointing
/// requirement itself.
const ROLL_TOL_DEG: f64 = SAR_REQUIREMENT_DEG;

#[test]
fn the_36_hour_mission_flies_autonomously() {
    let dir = out_dir("mission");
    let d = dir.to_string_lossy().to_string();
    let file = scenario("infante_mission.toml");
    let args = ["run", file.as_str(), "--out", d.as_str()];
    let out = common::adcs(&args);
    let what = describe(&args, &out);
    assert!(out.status.success(), "{what}");
    // The terminal summary of the README's main command reports the scans.
    let stdout = String::from_utf8_lossy(&out.stdout);
    for utc in ["2019-07-11T12:49:50Z", "2019-07-12T06:15:00Z"] {
        assert!(
            stdout.contains(&format!("SAR scan {utc}: performed")),
            "{what}"
        );
    }
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    let s: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    assert_eq!(s["completed"], true, "{what}");
    assert_eq!(s["steps"], 129_600);
    let m = &s["mission"];
    let detumbled_h = m["detumbled_h"].as_f64().expect("detumbled");
    assert!(
        detumbled_h < DETUMBLE_BOUND_H,
        "detumbled at {detumbled_h} h"
    );
    let panels = m["panels_deployed_t_s"].as_f64().expect("panels deployed");
    let outer = m["outer_mag_deployed_t_s"]
        .as_f64()
        .expect("outer magnetometer");
    assert!(panels >= detumbled_h * 3600.0 && outer >= detumbled_h * 3600.0);
    assert!(m["ready_t_s"].as_f64().is_some());
    let scans = m["scans"].as_array().expect("scans");
    assert_eq!(scans.len(), 2);
    for scan in scans {
        assert_eq!(scan["performed"], true, "{scan}");
        let e = scan["max_pointing_error_deg"].as_f64().expect("error");
        assert!(e <= SAR_REQUIREMENT_DEG, "{scan}");
        let roll = scan["mean_roll_deg"].as_f64().expect("roll");
        assert!((roll - 30.0).abs() <= ROLL_TOL_DEG, "{scan}");
    }
    for lp in m["low_power"].as_array().expect("low power") {
        assert!(lp["recovered_t_s"].as_f64().is_some(), "{lp}");
    }
    let failures = m["failures"].as_array().expect("failures");
    assert_eq!(failures.len(), 2);
    for f in failures {
        assert!(f["max_pointing_error_deg"].as_f64().is_some(), "{f}");
    }
    // Every machine fired (each left its stand-by state at least).
    let transitions = m["transitions"].as_array().expect("transitions");
    for name in ["a", "b", "c", "d", "e", "f", "g", "h"] {
        assert!(
            transitions.iter().any(|t| t["machine"] == name),
            "machine {name} never fired"
        );
    }
    eprintln!(
        "{}",
        serde_json::to_string_pretty(&m["scans"]).unwrap_or_default()
    );
    eprintln!(
        "{}",
        serde_json::to_string_pretty(&m["failures"]).unwrap_or_default()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The mission scenario cut to one hour around the first pass (over Portugal, 12:49:50 UTC):
/// deployed and at rest in LVLH at 12:20 UTC, the precise gyro failing at 12:55 and wheel 4 at
/// 13:00. Built from the mission file by replacing its lines, so both share every other value.
fn one_hour_variant() -> String {
    let full = std::fs::read_to_string(scenario("infante_mission.toml")).expect("mission file");
    let head = full
        .split("# Thesis §12: low power")
        .next()
        .expect("timeline marker");
    let mut text = head.to_string();
    for (from, to) in [
        ("\"2019-07-10T22:15:00Z\"", "\"2019-07-11T12:20:00Z\""),
        ("duration_s = 129600.0", "duration_s = 3600.0"),
        ("deployed = false", "deployed = true"),
        (
            "initial_rate_deg_s = [1.72, 2.29, 2.29]",
            "initial_rate_deg_s = [0.0, 0.0, 0.0]",
        ),
        (
            "initial_attitude_q_bi = [0.0, 0.0, 0.0, 1.0]",
            "initial_attitude_lvlh_euler123_deg = [0.0, 0.0, 0.0]",
        ),
        // The second pass (over Asia, the next day) is after this hour: a pass outside the run
        // is refused (issue 17).
        (
            "    { utc = \"2019-07-12T06:15:00Z\", scan_duration_s = 60.0 },   # over Asia (thesis §12)\n",
            "",
        ),
    ] {
        assert!(text.contains(from), "mission file changed: {from}");
        text = text.replacen(from, to, 1);
    }
    text.push_str(
        "[[timeline]]\nt_s = 2100.0\nevent = \"fail_device\"\ndevice = \"gyro_precise\"\n\n\
         [[timeline]]\nt_s = 2400.0\nevent = \"fail_wheel\"\nwheel = \"rw4\"\nmode = \"stuck\"\n",
    );
    text
}

#[test]
fn a_one_hour_variant_scans_over_portugal_and_reports_the_failures() {
    let dir = out_dir("mission-1h");
    std::fs::create_dir_all(&dir).expect("out dir");
    let file = dir.join("infante_mission_1h.toml");
    std::fs::write(&file, one_hour_variant()).expect("variant");
    let f = file.to_string_lossy().to_string();
    let out_path = dir.join("out");
    let d = out_path.to_string_lossy().to_string();
    let args = ["run", f.as_str(), "--out", d.as_str()];
    let out = common::adcs(&args);
    let what = describe(&args, &out);
    assert!(out.status.success(), "{what}");
    let text = std::fs::read_to_string(out_path.join("summary.json")).expect("summary.json");
    let s: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let m = &s["mission"];
    assert!(m["ready_t_s"].as_f64().is_some(), "{m}");
    let scan = &m["scans"][0];
    assert_eq!(scan["performed"], true, "{scan}");
    assert!(
        scan["max_pointing_error_deg"].as_f64().expect("error") <= SAR_REQUIREMENT_DEG,
        "{scan}"
    );
    let roll = scan["mean_roll_deg"].as_f64().expect("roll");
    assert!((roll - 30.0).abs() <= ROLL_TOL_DEG, "{scan}");
    assert_eq!(
        m["scans"].as_array().map(Vec::len),
        Some(1),
        "one pass in the hour: {m}"
    );
    let failures = m["failures"].as_array().expect("failures");
    assert_eq!(failures.len(), 2, "{m}");
    eprintln!(
        "{}",
        serde_json::to_string_pretty(&m["failures"]).unwrap_or_default()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_one_hour_variant_over_ipc_is_bit_identical_to_inproc() {
    // Every node its own process (the eight mode machines in adcs-modes, the plant waiting for
    // their commands) against the in-process engine: the scan, both failures and every
    // transition must come out byte for byte the same.
    let dir = out_dir("mission-1h-ipc");
    std::fs::create_dir_all(&dir).expect("out dir");
    let file = dir.join("infante_mission_1h.toml");
    std::fs::write(&file, one_hour_variant()).expect("variant");
    let f = file.to_string_lossy().to_string();
    let mut outs = Vec::new();
    for transport in ["inproc", "ipc"] {
        let out_path = dir.join(transport);
        let d = out_path.to_string_lossy().to_string();
        let args = [
            "run",
            f.as_str(),
            "--out",
            d.as_str(),
            "--transport",
            transport,
        ];
        let out = common::adcs(&args);
        assert!(out.status.success(), "{}", describe(&args, &out));
        outs.push(out_path);
    }
    for name in ["run.mcap", "timeseries.csv"] {
        let a = std::fs::read(outs[0].join(name)).expect("inproc file");
        let b = std::fs::read(outs[1].join(name)).expect("ipc file");
        assert!(
            !a.is_empty() && a == b,
            "{name} differs between inproc and ipc"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Seeds whose satellite ran its battery flat while tumbling stowed and never recovered,
/// before the survival mode and the power budget of `docs/power.md` (issue 16).
const SEEDS_THAT_USED_TO_DIE: [u64; 9] = [4, 7, 8, 10, 12, 13, 14, 15, 19];

#[test]
fn the_mission_passes_its_requirements_for_the_seeds_that_used_to_die() {
    let file = scenario("infante_mission.toml");
    // Two at a time: the default test run has two cores.
    for pair in SEEDS_THAT_USED_TO_DIE.chunks(2) {
        let children: Vec<_> = pair
            .iter()
            .map(|seed| {
                let dir = out_dir(&format!("mission-seed{seed}"));
                let child = std::process::Command::new(env!("CARGO_BIN_EXE_adcs"))
                    .args(["run", &file, "--seed", &seed.to_string(), "--out"])
                    .arg(&dir)
                    .stdout(std::process::Stdio::piped())
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .expect("adcs starts");
                (seed, dir, child)
            })
            .collect();
        for (seed, dir, out) in children {
            let out = out.wait_with_output().expect("adcs runs");
            let what = format!("seed {seed}: {}", describe(&["run", "--seed"], &out));
            assert_eq!(out.status.code(), Some(0), "{what}");
            let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
            let s: serde_json::Value = serde_json::from_str(&text).expect("JSON");
            assert_eq!(s["verdict"], "pass", "{what}");
            let reqs = s["requirements"].as_array().expect("requirements");
            assert_eq!(reqs.len(), 7, "{what}");
            assert!(reqs.iter().all(|r| r["pass"] == true), "{what}");
            let _ = std::fs::remove_dir_all(&dir);
        }
    }
}
