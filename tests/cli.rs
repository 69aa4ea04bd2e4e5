//! End-to-end tests of the `adcs` binary: the real executable, its CSV and its exit codes.

mod common;

use common::{adcs, describe};
use std::path::PathBuf;
use std::process::Output;

fn temp_file(name: &str, contents: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("adcs-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join(name);
    std::fs::write(&path, contents).expect("write temp file");
    path
}

fn csv_rows(out: &Output) -> (Vec<String>, Vec<Vec<String>>) {
    let text = String::from_utf8_lossy(&out.stdout);
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

fn col(header: &[String], row: &[String], name: &str) -> f64 {
    let i = header.iter().position(|h| h == name).expect("column");
    row[i].parse().expect("number")
}

#[test]
fn orbit_csv_is_a_two_body_circle() {
    // 500 km circular, two-body: |r| = a and |v| = √(μ/a) at every row (vis-viva), and the
    // first columns are exactly the documented ones.
    let args = [
        "orbit",
        "--a-km",
        "6878.137",
        "--e",
        "0",
        "--i-deg",
        "97.4",
        "--raan-deg",
        "30",
        "--argp-deg",
        "0",
        "--m0-deg",
        "-20",
        "--epoch",
        "2019-07-10T22:15:00Z",
        "--step-s",
        "100",
        "--duration-s",
        "6000",
        "--no-raan-drift",
    ];
    let out = adcs(&args);
    assert!(out.status.success(), "{}", describe(&args, &out));
    let (header, rows) = csv_rows(&out);
    assert_eq!(
        header[..7],
        ["t_s", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s"],
        "{}",
        describe(&args, &out)
    );
    assert_eq!(rows.len(), 61);
    let mu = 3.986004418e14;
    let a = 6878.137e3;
    for row in &rows {
        let r = (col(&header, row, "x_m").powi(2)
            + col(&header, row, "y_m").powi(2)
            + col(&header, row, "z_m").powi(2))
        .sqrt();
        let v = (col(&header, row, "vx_m_s").powi(2)
            + col(&header, row, "vy_m_s").powi(2)
            + col(&header, row, "vz_m_s").powi(2))
        .sqrt();
        // printed to 1 mm and 1 µm/s
        assert!((r - a).abs() < 2e-3, "r = {r}");
        assert!((v - (mu / a).sqrt()).abs() < 1e-5, "v = {v}");
    }
}

#[test]
fn orbit_bad_input_exits_2_with_one_line() {
    for args in [
        &["orbit", "--e", "1.2"][..],
        &["orbit", "--a-km", "seven"],
        &["orbit", "--step-s", "0"],
        &["orbit", "--epoch", "yesterday"],
        &["orbit", "--no-such-flag"],
    ] {
        let out = adcs(args);
        assert_eq!(out.status.code(), Some(2), "{}", describe(args, &out));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.starts_with("error:"), "{}", describe(args, &out));
        assert!(!err.contains("panicked"), "{}", describe(args, &out));
    }
}

#[test]
fn env_eval_reproduces_official_wmm2025_values() {
    // Four of NOAA's WMM2025 test points (WMM2025_TEST_VALUES.txt): X, Y, Z in nT, h = 0 and
    // 100 km, rounded to 0.1 nT by NOAA; the CLI prints 0.001 nT.
    let points = "utc,lat_deg,lon_deg,alt_km\n\
        2025-01-01T00:00:00Z,80,0,0\n\
        2025-01-01T00:00:00Z,0,120,0\n\
        2025-01-01T00:00:00Z,-80,240,100\n\
        2027-07-02T12:00:00Z,0,120,100\n";
    let official = [
        [6521.6, 145.9, 54791.5],
        [39677.8, -109.6, -10580.2],
        [5907.6, 14780.3, -49540.7],
        [37711.5, -148.7, -9969.8],
    ];
    let path = temp_file("wmm.csv", points);
    let p = path.to_string_lossy().to_string();
    let args = ["env", "eval", "--input", &p, "--magnetic", "wmm2025"];
    let out = adcs(&args);
    assert!(out.status.success(), "{}", describe(&args, &out));
    let (header, rows) = csv_rows(&out);
    assert_eq!(rows.len(), 4, "{}", describe(&args, &out));
    for (row, want) in rows.iter().zip(official) {
        let got = [
            col(&header, row, "b_north_nT"),
            col(&header, row, "b_east_nT"),
            col(&header, row, "b_down_nT"),
        ];
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() <= 0.1, "got {got:?} want {want:?}");
        }
        // Sun direction is a unit vector; density positive.
        let s = (col(&header, row, "sun_x").powi(2)
            + col(&header, row, "sun_y").powi(2)
            + col(&header, row, "sun_z").powi(2))
        .sqrt();
        assert!((s - 1.0).abs() < 1e-8);
        assert!(col(&header, row, "rho_kg_m3") > 0.0);
    }
}

#[test]
fn env_eval_names_the_missing_column_and_the_bad_line() {
    let path = temp_file("bad.csv", "utc,lat,lon_deg,alt_km\n");
    let p = path.to_string_lossy().to_string();
    let args = ["env", "eval", "--input", &p];
    let out = adcs(&args);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&args, &out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("missing column `lat_deg`"),
        "{}",
        describe(&args, &out)
    );

    let path = temp_file(
        "bad2.csv",
        "utc,lat_deg,lon_deg,alt_km\n2019-07-10T22:15:00Z,10,20,500\n2019-07-10T22:15:00Z,1O,20,500\n",
    );
    let p = path.to_string_lossy().to_string();
    let args = ["env", "eval", "--input", &p];
    let out = adcs(&args);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&args, &out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("line 3: column `lat_deg` is `1O`"),
        "{}",
        describe(&args, &out)
    );
    assert_eq!(err.lines().count(), 1, "{}", describe(&args, &out));
}

#[test]
fn env_eval_without_a_magnetic_model_gives_the_sun_past_every_model() {
    // 2030.5 is beyond every model's validity: with `--magnetic none` the Sun and GMST still come
    // out (the same as with a model for an epoch a model covers) and the field columns are empty.
    let path = temp_file(
        "late.csv",
        "utc,lat_deg,lon_deg,alt_km\n2030-07-02T12:00:00Z,10,20,500\n",
    );
    let p = path.to_string_lossy().to_string();
    let args = ["env", "eval", "--input", &p, "--magnetic", "none"];
    let out = adcs(&args);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&args, &out));
    let (header, rows) = csv_rows(&out);
    assert_eq!(rows.len(), 1, "{}", describe(&args, &out));
    let sun = [
        col(&header, &rows[0], "sun_x"),
        col(&header, &rows[0], "sun_y"),
        col(&header, &rows[0], "sun_z"),
    ];
    let norm = sun.iter().map(|c| c * c).sum::<f64>().sqrt();
    assert!((norm - 1.0).abs() < 1e-6, "{sun:?}");
    // Early July: the Sun is north of the equator, near its +23.4° declination.
    assert!((sun[2].asin().to_degrees() - 23.1).abs() < 0.5, "{sun:?}");
    let b = header
        .iter()
        .position(|h| h == "b_north_nT")
        .expect("column");
    assert_eq!(rows[0][b], "", "{}", describe(&args, &out));
    let args = ["env", "eval", "--input", &p, "--magnetic", "nothing"];
    let out = adcs(&args);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&args, &out));
}

#[test]
fn scenarios_are_listed_shown_and_found_by_name() {
    let args = ["scenario", "list"];
    let out = adcs(&args);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&args, &out));
    let list = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(list.lines().any(|l| l.starts_with("roll30 ")), "{list}");
    assert!(
        list.lines().any(|l| l.starts_with("infante_mission ")),
        "{list}"
    );

    let args = ["scenario", "show", "roll30"];
    let out = adcs(&args);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&args, &out));
    let on_disk = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/roll30.toml"),
    )
    .expect("roll30.toml");
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim_end(),
        on_disk.trim_end()
    );

    let args = ["scenario", "check", "roll30"];
    let out = adcs(&args);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&args, &out));
    let args = ["scenario", "check", "no_such_scenario"];
    let out = adcs(&args);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&args, &out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("roll30"),
        "{}",
        describe(&args, &out)
    );
}

#[test]
fn one_overridden_sensor_field_keeps_the_other_defaults() {
    let roll30 = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/roll30.toml"),
    )
    .expect("roll30.toml");
    let path = temp_file(
        "partial.toml",
        &format!("{roll30}\n[devices.sensors.gyro_precise]\narw_rad_per_sqrt_s = 1e-6\n"),
    );
    let p = path.to_string_lossy().to_string();
    let args = ["scenario", "show", "--resolved", &p];
    let out = adcs(&args);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&args, &out));
    let resolved = String::from_utf8_lossy(&out.stdout).to_string();
    let table = resolved
        .split("[devices.sensors.gyro_precise]")
        .nth(1)
        .expect("the resolved scenario has the precise gyro");
    let value = |key: &str| -> f64 {
        table
            .lines()
            .find_map(|l| l.strip_prefix(&format!("{key} = ")))
            .and_then(|v| v.trim().parse().ok())
            .unwrap_or_else(|| panic!("no {key} in {resolved}"))
    };
    assert_eq!(value("arw_rad_per_sqrt_s"), 1e-6);
    // The STIM210's 900 s bias correlation time (thesis table 4) is kept.
    assert_eq!(value("bias_correlation_time_s"), 900.0);
    // A misspelt key inside the merged table is still refused, with its line.
    let path = temp_file(
        "misspelt.toml",
        &format!("{roll30}\n[devices.sensors.gyro_precise]\narw_rad_per_sqrt = 1e-6\n"),
    );
    let p = path.to_string_lossy().to_string();
    let args = ["scenario", "check", &p];
    let out = adcs(&args);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&args, &out));
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(
        err.contains("arw_rad_per_sqrt") && err.contains("line"),
        "{err}"
    );
}

#[test]
fn env_eval_refuses_an_epoch_outside_the_model() {
    let path = temp_file(
        "old.csv",
        "utc,lat_deg,lon_deg,alt_km\n2019-07-10T22:15:00Z,10,20,500\n",
    );
    let p = path.to_string_lossy().to_string();
    let args = ["env", "eval", "--input", &p, "--magnetic", "wmm2025"];
    let out = adcs(&args);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&args, &out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("validity"),
        "{}",
        describe(&args, &out)
    );
}

#[test]
fn sensor_allan_matches_the_analytic_curve_and_draws_it() {
    let plot = std::env::temp_dir().join(format!("adcs-allan-{}.png", std::process::id()));
    let p = plot.to_string_lossy().to_string();
    let args = [
        "sensor",
        "allan",
        "--gyro",
        "stim210",
        "--samples",
        "200000",
        "--seed",
        "7",
        "--plot",
        &p,
    ];
    let out = adcs(&args);
    assert!(out.status.success(), "{}", describe(&args, &out));
    let (header, rows) = csv_rows(&out);
    assert_eq!(
        header[..2],
        ["tau_s", "adev_deg_s"],
        "{}",
        describe(&args, &out)
    );
    let mut checked = 0;
    for row in &rows {
        let tau = col(&header, row, "tau_s");
        if [1.0, 10.0, 100.0, 1000.0].contains(&tau) {
            let sim = col(&header, row, "adev_deg_s");
            let model = col(&header, row, "analytic_deg_s");
            let unc = col(&header, row, "relative_uncertainty");
            // 4σ of the estimator's own sampling uncertainty
            assert!(
                (sim / model - 1.0).abs() < 4.0 * unc,
                "τ {tau}: {sim} vs {model}"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 4, "{}", describe(&args, &out));
    // datasheet ARW of the STIM210: 0.15 °/√h = 0.0025 °/√s, met by the −½ line at τ = 1 s
    let first = &rows[0];
    assert!((col(&header, first, "analytic_deg_s") / 0.0025 - 1.0).abs() < 0.01);
    let png = std::fs::read(&plot).expect("plot written");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn analyze_disturbances_finds_a_small_negative_optimal_pitch() {
    let args = [
        "analyze",
        "disturbances",
        "--alt-km",
        "500",
        "--dx-mm",
        "11",
    ];
    let out = adcs(&args);
    assert!(out.status.success(), "{}", describe(&args, &out));
    let (header, rows) = csv_rows(&out);
    assert_eq!(header[0], "pitch_deg");
    assert!(rows.len() > 50);
    let err = String::from_utf8_lossy(&out.stderr);
    let optimum: f64 = err
        .lines()
        .find_map(|l| l.strip_prefix("optimal pitch: "))
        .and_then(|v| v.trim_end_matches('°').parse().ok())
        .expect("optimal pitch printed");
    // Total torque crosses zero there: negative just below it, positive above.
    assert!(optimum < 0.0 && optimum > -1.0, "{optimum}");
    for row in &rows {
        let p = col(&header, row, "pitch_deg");
        let total = col(&header, row, "total_torque_y_nm");
        if p < optimum - 0.05 {
            assert!(total < 0.0, "{p}: {total}");
        } else if p > optimum + 0.05 {
            assert!(total > 0.0, "{p}: {total}");
        }
    }
}

#[test]
fn distortion_of_the_thesis_pyramids_is_exact() {
    let matrix_of = |args: &[&str]| -> serde_json::Value {
        let out = adcs(args);
        assert!(out.status.success(), "{}", describe(args, &out));
        serde_json::from_slice(&out.stdout).expect("JSON")
    };
    // eq. 136: 4 wheels at 30° → diag(1.5, 1.5, 1); eq. 140: 6 wheels at 30° → diag(2.25, 2.25, 1.5).
    for (args, diag) in [
        (
            vec![
                "distortion",
                "--assembly",
                "pyramid4",
                "--angle-deg",
                "30",
                "--json",
            ],
            [1.5, 1.5, 1.0],
        ),
        (
            vec![
                "distortion",
                "--assembly",
                "pyramid6",
                "--angle-deg",
                "30",
                "--json",
            ],
            [2.25, 2.25, 1.5],
        ),
    ] {
        let v = matrix_of(&args);
        for i in 0..3 {
            for j in 0..3 {
                let want = if i == j { diag[i] } else { 0.0 };
                let got = v["matrix"][i][j].as_f64().unwrap();
                assert!((got - want).abs() < 1e-12, "{args:?} [{i}][{j}] = {got}");
            }
        }
    }
    let v = matrix_of(&["distortion", "--json", "--omega-n", "0.1", "--zeta", "1"]);
    let scales: Vec<f64> = v["principal"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["scale"].as_f64().unwrap())
        .collect();
    assert!((scales[0] - 1.5f64.sqrt()).abs() < 1e-12 && (scales[0] - 1.2247).abs() < 1e-4);
    assert_eq!(v["underdamped"], false);
    // Losing a wheel of the 4-pyramid with ζ = 1.5: one direction drops below critical damping.
    let v = matrix_of(&["distortion", "--remove", "3", "--zeta", "1.5", "--json"]);
    assert_eq!(v["underdamped"], true);
    assert!(
        v["matrix"][1][2].as_f64().unwrap().abs() > 0.1,
        "non-diagonal after a wheel loss"
    );
    assert_eq!(v["closed_loop"]["stable"], true);
}
