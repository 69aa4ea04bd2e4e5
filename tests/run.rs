//! End-to-end runs of `adcs run`: the closed loop flies, results are bit-identical run after run
//! and at any pacing, and membership changes are recorded at the step they took effect.

mod common;

use common::{adcs, describe, out_dir, run, scenario};
use std::path::{Path, PathBuf};

fn summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json written");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

fn column(dir: &Path, name: &str) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).expect("timeseries.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let i = header.iter().position(|h| *h == name).expect("column");
    lines
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Some((f[0].parse().ok()?, f[i].parse().ok()?))
        })
        .collect()
}

/// Thesis figs 56–57: with the star tracker and the precise gyro the steady-state error stays
/// within ±0.05°; our bound adds margin for the seed.
const STEADY_STATE_BOUND_DEG: f64 = 0.1;

#[test]
fn roll30_rolls_30_degrees_and_holds_it() {
    let dir = out_dir("roll30");
    let d = dir.to_string_lossy().to_string();
    run(&["run", &scenario("roll30.toml"), "--out", &d]);
    let s = summary(&dir);
    assert_eq!(s["completed"], true);
    assert_eq!(s["steps"], 1200);
    let p = &s["pointing_error"];
    assert!(
        p["max_last_quarter_deg"].as_f64().unwrap() < STEADY_STATE_BOUND_DEG,
        "{p}"
    );
    let e = &s["estimation_error"];
    assert!(
        e["max_last_quarter_deg"].as_f64().unwrap() < STEADY_STATE_BOUND_DEG,
        "{e}"
    );
    // The roll in LVLH reaches and holds the commanded 30° (figs 50–51).
    let roll = column(&dir, "roll_deg");
    let settled: Vec<f64> = roll
        .iter()
        .filter(|(t, _)| *t >= 600.0)
        .map(|r| r.1)
        .collect();
    assert!(
        settled
            .iter()
            .all(|r| (r - 30.0).abs() < STEADY_STATE_BOUND_DEG)
    );
    let overshoot = roll.iter().map(|r| r.1).fold(f64::MIN, f64::max) - 30.0;
    eprintln!("30° roll overshoot: {overshoot:.3}° (thesis fig. 50: 0.7°)");
    assert!(overshoot < 1.0);
    assert!(dir.join("run.mcap").exists());
}

#[test]
fn same_scenario_and_seed_give_identical_bytes_at_any_pace() {
    // Five repeated runs at full speed and one paced run: every file byte for byte the same.
    let dirs: Vec<PathBuf> = (0..6).map(|i| out_dir(&format!("det-{i}"))).collect();
    for (i, dir) in dirs.iter().enumerate() {
        let d = dir.to_string_lossy().to_string();
        let speed = if i == 5 { "2000" } else { "max" };
        run(&[
            "run",
            &scenario("roll30.toml"),
            "--out",
            &d,
            "--speed",
            speed,
        ]);
    }
    for file in ["timeseries.csv", "run.mcap"] {
        let first = std::fs::read(dirs[0].join(file)).unwrap();
        for (i, dir) in dirs.iter().enumerate().skip(1) {
            assert_eq!(
                first,
                std::fs::read(dir.join(file)).unwrap(),
                "{file} differs in run {i}"
            );
        }
    }
    // and a different seed gives a different run
    let other = out_dir("det-seed");
    let d = other.to_string_lossy().to_string();
    run(&["run", &scenario("roll30.toml"), "--out", &d, "--seed", "2"]);
    assert_ne!(
        std::fs::read(dirs[0].join("timeseries.csv")).unwrap(),
        std::fs::read(other.join("timeseries.csv")).unwrap()
    );
}

#[test]
fn wheels_leave_join_and_fail_and_the_spacecraft_stays_controlled() {
    let dir = out_dir("swap");
    let d = dir.to_string_lossy().to_string();
    let file = scenario("wheel_swap.toml");
    run(&["run", &file, "--out", &d]);
    let s = summary(&dir);
    let changes: Vec<(u64, String, String)> = s["membership"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            (
                m["step"].as_u64().unwrap(),
                m["name"].as_str().unwrap().to_string(),
                m["change"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    assert_eq!(
        changes,
        [
            (400, "rw3".to_string(), "left".to_string()),
            (800, "rw5".to_string(), "joined".to_string()),
            (1200, "rw1".to_string(), "failed".to_string()),
        ]
    );
    // Controlled throughout: after the initial 7° correction (settled by 300 s) no change of the
    // wheel set pushes the pointing error past this bound, and the final 10° roll command settles.
    const AFTER_CHANGE_BOUND_DEG: f64 = 0.5;
    let err = column(&dir, "pointing_error_deg");
    let worst = err
        .iter()
        .filter(|(t, _)| (300.0..1600.0).contains(t))
        .map(|e| e.1)
        .fold(0.0, f64::max);
    eprintln!("worst pointing error through the wheel changes: {worst:.4}°");
    assert!(worst < AFTER_CHANGE_BOUND_DEG, "{worst}");
    assert!(err.last().unwrap().1 < 0.01);

    // The recording shows each change at the step it took effect.
    let bytes = std::fs::read(dir.join("run.mcap")).unwrap();
    let mut recorded = Vec::new();
    for msg in mcap::MessageStream::new(&bytes).unwrap() {
        let msg = msg.unwrap();
        if msg.channel.topic == "/membership" {
            let v = adcs_recording::replay::message_value(&msg.channel, &msg.data)
                .unwrap()
                .unwrap();
            recorded.push(v["step"].as_u64().unwrap());
        }
    }
    assert_eq!(recorded, [400, 800, 1200]);
}

#[test]
fn a_bad_scenario_is_refused_with_file_line_and_field() {
    let dir = out_dir("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(scenario("roll30.toml"))
        .unwrap()
        .replacen("seed = 1", "seed = 1\nsped = 3", 1);
    let path = dir.join("bad.toml");
    std::fs::write(&path, &text).unwrap();
    let p = path.to_string_lossy().to_string();
    for args in [vec!["scenario", "check", &p], vec!["run", &p]] {
        let out = adcs(&args);
        assert_eq!(out.status.code(), Some(2), "{}", describe(&args, &out));
        let err = String::from_utf8_lossy(&out.stderr);
        let line = text.lines().position(|l| l == "sped = 3").unwrap() + 1;
        assert!(
            err.contains(&format!(
                "bad.toml: line {line}, column 1: unknown field `sped`"
            )),
            "{}",
            describe(&args, &out)
        );
    }
    let good = scenario("wheel_swap.toml");
    let args = ["scenario", "check", &good];
    let out = adcs(&args);
    assert!(out.status.success(), "{}", describe(&args, &out));
}

#[test]
fn report_writes_every_figure_and_an_html_page() {
    let dir = out_dir("report");
    let d = dir.to_string_lossy().to_string();
    let file = scenario("wheel_swap.toml");
    run(&["run", &file, "--out", &d]);
    run(&["report", &d]);
    let report = dir.join("report");
    let html = std::fs::read_to_string(report.join("index.html")).expect("index.html");
    for stem in [
        "euler_lvlh",
        "errors",
        "control_laws",
        "sensors",
        "battery",
        "rates_eclipse",
        "wheels",
        "ground_track",
    ] {
        let png = std::fs::read(report.join(format!("{stem}.png"))).expect("png written");
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}");
        // IHDR: width and height, big-endian, at bytes 16..24.
        let width = u32::from_be_bytes([png[16], png[17], png[18], png[19]]);
        let height = u32::from_be_bytes([png[20], png[21], png[22], png[23]]);
        assert_eq!(width, 1100, "{stem}");
        assert!((500..=800).contains(&height), "{stem}: {height}");
        // A blank 1100×500 RGB image deflates to well under 5 kB; a drawn one does not.
        assert!(png.len() > 8_000, "{stem} looks blank: {} bytes", png.len());
        let svg = std::fs::read_to_string(report.join(format!("{stem}.svg"))).expect("svg");
        assert!(
            svg.starts_with("<?xml") || svg.starts_with("<svg"),
            "{stem}"
        );
        assert!(
            html.contains(&format!("{stem}.png")),
            "{stem} missing from index.html"
        );
    }
    // The figures name what they show: sensors on the timeline's axis, the main state, and
    // the scenario's wheel events as markers on the time plots.
    let svg = |stem: &str| std::fs::read_to_string(report.join(format!("{stem}.svg"))).unwrap();
    assert!(svg("sensors").contains("star tracker"), "sensor names");
    assert!(
        svg("euler_lvlh").contains("a20 regulation possible"),
        "state names"
    );
    for stem in ["wheels", "errors", "sensors"] {
        assert!(
            svg(stem).contains("rw5 joins") && svg(stem).contains("rw3 leaves"),
            "{stem}: wheel events"
        );
    }
    // The summary is tables a person reads, not summary.json: the errors and the run's steps.
    assert!(
        html.contains("pointing (control) error") && html.contains("<td>steps</td>"),
        "summary metrics in the page"
    );
    assert!(
        !html.contains("\"max_deg\""),
        "summary.json dumped into the page"
    );
}

/// The roll30 scenario with `[[requirements]]` appended.
fn roll30_with(requirements: &str) -> String {
    let text = std::fs::read_to_string(scenario("roll30.toml")).unwrap();
    format!("{text}\n{requirements}")
}

#[test]
fn a_failed_requirement_exits_3_and_the_verdict_is_written() {
    let dir = out_dir("requirements");
    std::fs::create_dir_all(&dir).unwrap();
    // One requirement the 30° roll meets (it settles) and one it cannot (a zero error).
    let path = dir.join("roll30_req.toml");
    std::fs::write(
        &path,
        roll30_with(
            "[[requirements]]\nmetric = \"pointing_last_quarter_max_deg\"\nmax = 0.1\n\n\
             [[requirements]]\nmetric = \"pointing_max_deg\"\nmax = 0.0\n",
        ),
    )
    .unwrap();
    let (p, d) = (path.to_string_lossy(), dir.join("out"));
    let d = d.to_string_lossy();
    let args = ["run", &p, "--out", &d];
    let out = adcs(&args);
    let what = describe(&args, &out);
    assert_eq!(out.status.code(), Some(3), "{what}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("requirement pointing_last_quarter_max_deg <= 0.1: ")
            && stdout.contains("requirement pointing_max_deg <= 0: "),
        "{what}"
    );
    assert!(
        stdout.contains("verdict: FAIL (1 of 2 requirements held)"),
        "{what}"
    );
    assert!(
        String::from_utf8_lossy(&out.stderr)
            .contains("1 of 2 requirements failed: pointing_max_deg"),
        "{what}"
    );
    let s = summary(&dir.join("out"));
    assert_eq!(s["verdict"], "fail");
    let r = s["requirements"].as_array().expect("requirements");
    assert_eq!(
        (r[0]["pass"].clone(), r[1]["pass"].clone()),
        (true.into(), false.into())
    );
    // The value written is the summary's own figure.
    assert_eq!(r[1]["value"], s["pointing_error"]["max_deg"]);

    // Without the impossible one the run passes and exits 0.
    std::fs::write(
        &path,
        roll30_with("[[requirements]]\nmetric = \"pointing_last_quarter_max_deg\"\nmax = 0.1\n"),
    )
    .unwrap();
    let out = adcs(&args);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&args, &out));
    assert_eq!(summary(&dir.join("out"))["verdict"], "pass");
}

#[test]
fn a_bad_requirement_is_refused_by_check_and_run_with_the_field() {
    let dir = out_dir("bad-requirements");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    let p = path.to_string_lossy().to_string();
    for (req, expected) in [
        (
            "[[requirements]]\nmetric = \"sar1_max_pointing_error_deg\"\nmax = 0.25\n",
            "requirements[0].metric: `sar1_max_pointing_error_deg` is not a run metric of this scenario",
        ),
        (
            "[[requirements]]\nmetric = \"pointing_max_deg\"\nmin = 2.0\nmax = 1.0\n",
            "requirements[0]: `min` (2) is above `max` (1); expected min <= max",
        ),
        (
            "[[requirements]]\nmetric = \"pointing_max_deg\"\n",
            "requirements[0]: has neither `max` nor `min`",
        ),
        (
            "[[requirements]]\nmetric = \"pointing_max_deg\"\nmax = nan\n",
            "requirements[0]: `max` is NaN; expected a finite number",
        ),
    ] {
        std::fs::write(&path, roll30_with(req)).unwrap();
        for args in [vec!["scenario", "check", &p], vec!["run", &p, "--out", &p]] {
            let out = adcs(&args);
            let what = describe(&args, &out);
            assert_eq!(out.status.code(), Some(2), "{what}");
            assert!(
                String::from_utf8_lossy(&out.stderr).contains(&format!("bad.toml: {expected}")),
                "{what}"
            );
        }
    }
}

/// A SAR pass outside the run is never flown: `scenario check` and `run` refuse it with the
/// field (issue 17), and so do passes out of time order.
#[test]
fn a_sar_pass_outside_the_run_is_refused_with_the_field() {
    let dir = out_dir("sar-outside");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    let p = path.to_string_lossy().to_string();
    let mission = std::fs::read_to_string(scenario("infante_mission.toml")).unwrap();
    let portugal = "{ utc = \"2019-07-11T12:49:50Z\", scan_duration_s = 60.0 }";
    assert!(mission.contains(portugal), "mission file changed");
    for (pass, expected) in [
        (
            "{ utc = \"2019-07-10T20:00:00Z\", scan_duration_s = 60.0 }",
            "modes.sar[0].utc: is 2019-07-10T20:00:00Z, 8100 s before the start of the run",
        ),
        (
            "{ utc = \"2019-07-13T00:00:00Z\", scan_duration_s = 60.0 }",
            "modes.sar[0].utc: is 2019-07-13T00:00:00Z, 179100 s after the start, 49500 s past \
             the end of the run",
        ),
        (
            "{ utc = \"2019-07-12T06:30:00Z\", scan_duration_s = 60.0 }",
            "modes.sar[1].utc: is 2019-07-12T06:15:00Z, before the previous pass",
        ),
    ] {
        std::fs::write(&path, mission.replacen(portugal, pass, 1)).unwrap();
        for args in [vec!["scenario", "check", &p], vec!["run", &p, "--out", &p]] {
            let out = adcs(&args);
            let what = describe(&args, &out);
            assert_eq!(out.status.code(), Some(2), "{what}");
            assert!(
                String::from_utf8_lossy(&out.stderr).contains(&format!("bad.toml: {expected}")),
                "{what}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// What the long scenario fuzz run found (issue 17): a NaN target attitude passed the check and
/// failed at set-up, a huge natural frequency passed it and made the first wheel command NaN.
/// Both are refused with the field, by `scenario check` and `run` alike.
#[test]
fn bad_control_gains_and_targets_are_refused_with_the_field() {
    let dir = out_dir("bad-control");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    let p = path.to_string_lossy().to_string();
    let text = std::fs::read_to_string(scenario("roll30.toml")).unwrap();
    for (from, to, expected) in [
        (
            "zeta = 1.0",
            "zeta = -1.0",
            "control.zeta: is -1; expected a finite value > 0 and at most 100",
        ),
        (
            "omega_n_rad_s = 0.1",
            "omega_n_rad_s = 1e300",
            "control.omega_n_rad_s: is 1000000",
        ),
        (
            "target_euler123_deg = [0.0, 0.0, 0.0]",
            "target_euler123_deg = [nan, 0.0, 0.0]",
            "control.target_euler123_deg[0]: is NaN; expected a finite value in [-3600, 3600] deg",
        ),
    ] {
        assert!(text.contains(from), "roll30.toml changed: {from}");
        std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
        for args in [vec!["scenario", "check", &p], vec!["run", &p, "--out", &p]] {
            let out = adcs(&args);
            let what = describe(&args, &out);
            assert_eq!(out.status.code(), Some(2), "{what}");
            assert!(
                String::from_utf8_lossy(&out.stderr).contains(&format!("bad.toml: {expected}")),
                "{what}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
