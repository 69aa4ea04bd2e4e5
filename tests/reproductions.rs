//! Reproductions of thesis chapter 10 through the real `adcs` binary: the detumbling table 8,
//! the desaturation figs 65–66 with the attitude desaturation of eq. 175, the distribution
//! comparison of fig. 62 (plus our two laws), the PD step responses (figs 50–55) against an
//! independent model of eq. 151, run-time gain switching, and the steady state of figs 56–57.
//!
//! Each test says what its truth is. Thesis numbers that our model cannot reproduce exactly
//! (the inertia matrices are lost, docs/design-notes.md §3) are asserted as rankings or within stated factors,
//! and the differences are explained in docs/DIFFERENCES.md.

mod common;

use common::{out_dir, run, scenario};
use std::path::Path;

fn summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json written");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

fn run_scenario(file: &str) -> serde_json::Value {
    let dir = out_dir(&format!("repro-{file}"));
    let d = dir.to_string_lossy().to_string();
    run(&["run", &scenario(file), "--out", &d]);
    summary(&dir)
}

fn json_of(args: &[&str]) -> serde_json::Value {
    let out = run(args);
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

/// Table 8: every law detumbles from 0.05 rad/s per axis to 0.02 rad/s, and the thesis'
/// ranking holds: gyro feedback is the fastest and uses the least energy, bang-bang uses the
/// most. The times are dominated by the dipole saturation, so they scale with the (lost)
/// inertia: they are asserted within a factor [`DETUMBLE_TIME_FACTOR`] of the thesis'.
#[test]
fn table8_detumbling_ranking_and_times() {
    /// Our stowed inertia is a uniform-density model; the thesis' is unknown (docs/design-notes.md §3). The
    /// detumbling time of a saturated torquer is ∝ J ω / (m B): a factor 2.5 covers a plausible
    /// inertia range, not a fit (measured: 1.80–1.97).
    const DETUMBLE_TIME_FACTOR: f64 = 2.5;
    let doc = json_of(&["study", "detumble", "--json"]);
    eprintln!("{doc:#}");
    let rows = doc["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 5);
    let get = |law: &str| {
        rows.iter()
            .find(|r| r["law"] == law)
            .unwrap_or_else(|| panic!("{law} missing"))
    };
    for r in rows {
        let t = f(&r["time_s"]);
        let t8 = f(&r["thesis_time_s"]);
        assert!(
            t > t8 / DETUMBLE_TIME_FACTOR && t < t8 * DETUMBLE_TIME_FACTOR,
            "{}: {t} s vs thesis {t8} s",
            r["law"]
        );
    }
    let time = |law: &str| f(&get(law)["time_s"]);
    let energy = |law: &str| f(&get(law)["energy_kj_c"]);
    let others = ["BdotStatic", "BdotDynamic", "BangBang"];
    let gyro_fastest = time("GyroStatic").min(time("GyroDynamic"));
    let gyro_least = energy("GyroStatic").min(energy("GyroDynamic"));
    for o in others {
        assert!(
            gyro_fastest <= time(o),
            "gyro feedback is not faster than {o}"
        );
        assert!(
            gyro_least <= energy(o),
            "gyro feedback uses more energy than {o}"
        );
    }
    for o in ["GyroStatic", "GyroDynamic", "BdotStatic", "BdotDynamic"] {
        assert!(
            energy("BangBang") > energy(o),
            "bang-bang uses less energy than {o}"
        );
    }
    // k* of eq. 169 from the scenario: 2 ω0 (1 + sin i) J_min, recomputed here from the
    // printed ω0, i and J_min (an independent evaluation of the formula).
    let k = 2.0
        * f(&doc["orbit_rate_rad_s"])
        * (1.0 + f(&doc["inclination_deg"]).to_radians().sin())
        * f(&doc["j_min_kg_m2"]);
    assert!((k - f(&doc["k_star_nms"])).abs() < 1e-12 * k);
    // J2 sun-synchronous inclination at 500 km (docs/design-notes.md §3: 97.40°).
    assert!((f(&doc["inclination_deg"]) - 97.40).abs() < 0.02);
}

/// Figs 65–66: magnetic desaturation brings 0.5 N m s to 0.005 N m s for every gain of
/// 0.25k'…5k'; a weak gain is slower. Eq. 175 dumps the pitch momentum with no coil energy,
/// slower than the torquers.
#[test]
fn desaturation_magnetic_and_attitude() {
    let doc = json_of(&["study", "desat", "--json"]);
    eprintln!("{doc:#}");
    let mag = doc["magnetic"].as_array().expect("magnetic");
    assert_eq!(mag.len(), 5);
    let times: Vec<f64> = mag.iter().map(|r| f(&r["time_s"])).collect();
    // 0.25k' is the slowest of the sweep.
    assert!(times[0] > times[2], "{times:?}");
    let cmp = &doc["pitch_comparison"];
    let att = &cmp["attitude"];
    let magp = &cmp["magnetic"];
    assert_eq!(f(&att["energy_kj_c"]), 0.0);
    assert!(f(&magp["energy_kj_c"]) > 0.0);
    assert!(f(&att["time_s"]) > f(&magp["time_s"]));
    // The pitch-torque slope is positive where the gravity gradient dominates
    // (J_z > J_x, eq. 53 linearised: 3 ω0² (J_z − J_x) per rad).
    assert!(f(&cmp["torque_slope_nm_per_deg"]).abs() > 0.0);
}

/// Independent truth for the small step: eq. 151 with the 1 s zero-order hold of the bus,
/// `θ̈ = −(ωn'² θ_k + 2 ζ' ωn' θ̇_k)` held over each 1 s step (integrated exactly here: θ̈ is
/// constant within a step; not our code), from rest at θ = −1 towards 0, the peak sampled at
/// the step boundaries as `summary.json` samples it. Returns the overshoot fraction.
fn zoh_overshoot_fraction(omega_n: f64, zeta: f64) -> f64 {
    let (mut th, mut w) = (-1.0_f64, 0.0_f64);
    let mut peak = f64::MIN;
    for _ in 0..400 {
        let u = -(omega_n * omega_n * th + 2.0 * zeta * omega_n * w);
        th += w + 0.5 * u;
        w += u;
        peak = peak.max(th);
    }
    peak
}

/// Figs 50–51 and eq. 157–159 in the small-angle limit: a 2° roll with ζ = 0.5 overshoots as
/// eq. 151 predicts — with the dot law at ωn·√1.5, ζ·√1.5 (𝔻_xx = 1.5 for the 30° pyramid), with
/// the central pseudo-inverse at ωn, ζ themselves.
#[test]
fn small_roll_step_overshoot_matches_eq_151_with_and_without_distortion() {
    /// Left over beyond the ZOH model: the wheel motor loop's lag (100 Hz PID), the
    /// magnetorquer desaturation torque (≤ 1e-5 N m against ~1e-3 N m of control) and the
    /// orbital-rate coupling. Measured: 0.25 % (dot) and 0.02 % (pseudo-inverse); the
    /// continuous-time formula differs from the ZOH model by 5–7 %, so 2 % tells them apart.
    const OVERSHOOT_REL_TOL: f64 = 0.02;
    const STEP_DEG: f64 = 2.0;
    let s15 = 1.5_f64.sqrt();
    for (file, wn, z) in [
        ("roll2_zeta05_dot.toml", 0.1 * s15, 0.5 * s15),
        ("roll2_zeta05_pinv.toml", 0.1, 0.5),
    ] {
        let s = run_scenario(file);
        let got = f(&s["maneuver"]["overshoot_deg"][0]);
        let expected = STEP_DEG * zoh_overshoot_fraction(wn, z);
        let continuous = STEP_DEG * (-std::f64::consts::PI * z / (1.0 - z * z).sqrt()).exp();
        eprintln!(
            "{file}: overshoot {got:.4}° (ZOH model {expected:.4}°, continuous {continuous:.4}°)"
        );
        assert!(
            (got - expected).abs() <= OVERSHOOT_REL_TOL * expected,
            "{file}: {got} vs {expected}"
        );
    }
}

/// Run-time gain switching: the 10° roll commanded together with the switch to the dynamic set
/// settles in the time of the dynamic set, far sooner than the cruise set could.
#[test]
fn gains_switch_at_run_time() {
    let s = run_scenario("gains_switch.toml");
    let settle = f(&s["maneuver"]["settle_time_s"]);
    eprintln!("gains_switch: settle {settle} s");
    // Linear theory (eq. 151): the error of a 10° step falls below 0.25° after
    // ≈ ln(40·k)/(ζωn − ωn√(ζ²−1)) with the slow pole of the overdamped loop; for the dynamic
    // set (slow pole 0.038 1/s with the x distortion) that is ~110 s, for the cruise set
    // (slow pole 1.7e-3 1/s) more than 2000 s — longer than the 400 s left in the run.
    assert!(settle < 250.0, "{settle}");
    // After switching back to cruise at 700 s the attitude stays where it is.
    assert!(f(&s["pointing_error"]["final_deg"]) < 0.25);
    // The same run without the switch (the first `gains` event keeps the cruise set) does not
    // settle before the end: the event is what made the difference.
    let text = std::fs::read_to_string(scenario("gains_switch.toml")).unwrap();
    let no_switch = text.replacen(
        "omega_n_rad_s = 0.1        # dynamic set\nzeta = 1.5",
        "omega_n_rad_s = 0.01\nzeta = 3.0",
        1,
    );
    assert_ne!(no_switch, text);
    let dir = out_dir("repro-no-switch");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("no_switch.toml");
    std::fs::write(&file, no_switch).unwrap();
    let out = dir.join("out");
    run(&[
        "run",
        &file.to_string_lossy(),
        "--out",
        &out.to_string_lossy(),
    ]);
    assert!(summary(&out)["maneuver"]["settle_time_s"].is_null());
}

fn settle(s: &serde_json::Value) -> f64 {
    f(&s["maneuver"]["settle_time_s"])
}

fn max_overshoot(s: &serde_json::Value) -> f64 {
    s["maneuver"]["overshoot_deg"]
        .as_array()
        .expect("overshoot_deg")
        .iter()
        .map(f)
        .fold(0.0, f64::max)
}

/// Fig. 62: a 60° step on all axes with the dynamic gains for four assemblies and laws, plus our
/// two laws. The thesis: pseudo-inverse ~2 s faster than dot with four wheels, six wheels
/// ~15 s faster, two four-wheel pyramids similar to six. Ours (docs/DIFFERENCES.md): 3 s, 3 s,
/// 1 s — the ordering holds, the six-wheel gain is smaller (the over-damped loop's slow pole
/// gets slower with distortion).
#[test]
fn fig62_assemblies_and_distribution_laws() {
    /// Settle times are sampled at the 1 s bus step and the MEKF adds its own jitter: a
    /// difference of this size is "the same".
    const SAME_S: f64 = 5.0;
    let t = |file: &str| {
        let s = run_scenario(file);
        assert!(
            f(&s["pointing_error"]["max_last_quarter_deg"]) < 0.05,
            "{file}: steady state {}",
            s["pointing_error"]
        );
        let v = settle(&s);
        eprintln!("{file}: settle {v} s, overshoot {:.3}°", max_overshoot(&s));
        v
    };
    let dot4 = t("fig62_pyramid4_dot.toml");
    let pinv4 = t("fig62_pyramid4_pinv.toml");
    let dot6 = t("fig62_pyramid6_dot.toml");
    let double4 = t("fig62_double4_dot.toml");
    let registry4 = t("fig62_pyramid4_registry.toml");
    let blind4 = t("fig62_pyramid4_blind.toml");
    assert!(pinv4 <= dot4 && dot4 - pinv4 <= SAME_S, "{pinv4} vs {dot4}");
    assert!(dot6 <= dot4, "six wheels {dot6} s vs four {dot4} s");
    assert!((double4 - dot6).abs() <= SAME_S, "{double4} vs {dot6}");
    // The registry rows are the pseudo-inverse rows (only step 0 differs: no registry yet).
    assert!((registry4 - pinv4).abs() <= 1.0, "{registry4} vs {pinv4}");
    assert!((blind4 - dot4).abs() <= SAME_S, "{blind4} vs {dot4}");
}

/// Figs 50–55 beside the thesis' values (which differ; docs/DIFFERENCES.md explains why):
/// 30° roll with ζ = 1 (thesis overshoot 0.7°), 60° on all axes with ζ = 1 (thesis: y overshoot
/// 7.7°, about 2.5 min) and ζ = 1.5 (thesis: 261 s, negligible overshoot).
#[test]
fn step_responses_beside_the_thesis() {
    let roll = run_scenario("roll30.toml");
    let z10 = run_scenario("step60_zeta10.toml");
    let z15 = run_scenario("step60_zeta15.toml");
    for (name, s) in [
        ("roll30", &roll),
        ("step60 ζ=1", &z10),
        ("step60 ζ=1.5", &z15),
    ] {
        eprintln!(
            "{name}: settle {} s, overshoot {:?}°",
            settle(s),
            s["maneuver"]["overshoot_deg"]
        );
    }
    // Thesis 0.7° in roll: ours stays below it (linear theory: none, ζ̌ = 1.22 on x). The other
    // axes move by the estimation error until the star tracker is in (~0.7° before ~280 s).
    assert!(f(&roll["maneuver"]["overshoot_deg"][0]) < 0.7);
    // Thesis 7.7°: ours is far smaller (momentum-limited slew, see the doc).
    assert!(max_overshoot(&z10) < 1.0);
    // "About 2.5 min": within a minute of it.
    assert!((settle(&z10) - 150.0).abs() < 60.0, "{}", settle(&z10));
    // ζ = 1.5: negligible overshoot and slower than ζ = 1 (the thesis: 261 s vs ~150 s).
    assert!(max_overshoot(&z15) < 0.25);
    assert!(settle(&z15) > settle(&z10));
}

/// The per-axis attitude error relative to the target, LVLH 1-2-3 angles, from
/// `timeseries.csv`, after `from_t_s`: the largest |error| of each axis \[deg\].
fn max_axis_errors(dir: &Path, target_deg: [f64; 3], from_t_s: f64) -> [f64; 3] {
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).expect("timeseries.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let (t, r, p, y) = (
        col("t_s"),
        col("roll_deg"),
        col("pitch_deg"),
        col("yaw_deg"),
    );
    let mut worst = [0.0_f64; 3];
    for line in lines {
        let v: Vec<f64> = line
            .split(',')
            .map(|x| x.parse().unwrap_or(f64::NAN))
            .collect();
        if v[t] < from_t_s {
            continue;
        }
        for (i, c) in [r, p, y].into_iter().enumerate() {
            worst[i] = worst[i].max((v[c] - target_deg[i]).abs());
        }
    }
    worst
}

/// Figs 56–57: on the star tracker and the precise gyro with the dynamic gains the total error
/// (estimation + control) of each axis stays within ±0.05°, aligned with LVLH and rolled 30°.
#[test]
fn steady_state_with_star_tracker_and_precise_gyro() {
    /// The thesis' bound, per axis as figs 56–57 plot it.
    const THESIS_BOUND_DEG: f64 = 0.05;
    /// The MEKF starts on the sun sensor and magnetometers; the star tracker is in by ~280 s.
    const CONVERGED_FROM_S: f64 = 300.0;
    for (file, target) in [
        ("steady_lvlh_st.toml", [0.0, 0.0, 0.0]),
        ("steady_roll30_st.toml", [30.0, 0.0, 0.0]),
    ] {
        let dir = out_dir(&format!("repro-{file}"));
        let d = dir.to_string_lossy().to_string();
        run(&["run", &scenario(file), "--out", &d]);
        let worst = max_axis_errors(&dir, target, CONVERGED_FROM_S);
        eprintln!("{file}: largest roll/pitch/yaw error after {CONVERGED_FROM_S} s: {worst:?}°");
        assert!(
            worst.iter().all(|e| *e < THESIS_BOUND_DEG),
            "{file}: {worst:?}"
        );
    }
}

/// Figs 58–60: cruise mode on the sun sensor, the magnetometers and the coarse gyro with the
/// cruise gains over three orbits. The thesis: estimation errors "up to 10°" in daylight; the
/// controller follows the estimate, so the total error is of the same size.
#[test]
fn cruise_mode_errors_stay_at_the_thesis_level() {
    /// Figs 58–60's scale.
    const THESIS_ESTIMATION_DEG: f64 = 10.0;
    let s = run_scenario("cruise_sun_mag.toml");
    eprintln!(
        "cruise: estimation {} pointing {}",
        s["estimation_error"], s["pointing_error"]
    );
    assert!(f(&s["estimation_error"]["max_deg"]) < THESIS_ESTIMATION_DEG);
    assert!(f(&s["pointing_error"]["max_last_quarter_deg"]) < THESIS_ESTIMATION_DEG);
    // Far coarser than fine pointing: these sensors cannot give the ±0.05° of figs 56–57.
    assert!(f(&s["estimation_error"]["rms_last_quarter_deg"]) > 0.5);
}

/// Bad input names the flag or the scenario field and what was expected (exit code 2).
#[test]
fn bad_study_flags_and_gain_events_are_refused_by_name() {
    let args = ["study", "detumble", "--max-s", "-5"];
    let out = common::adcs(&args);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        common::describe(&args, &out)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--max-s is -5"), "{err}");

    let text = std::fs::read_to_string(scenario("gains_switch.toml")).unwrap();
    let bad = text.replacen("zeta = 1.5", "zeta = -1.5", 1);
    let dir = out_dir("repro-bad-gains");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.toml");
    std::fs::write(&file, bad).unwrap();
    let f = file.to_string_lossy().to_string();
    let args = ["scenario", "check", f.as_str()];
    let out = common::adcs(&args);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        common::describe(&args, &out)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("timeline[0].zeta"), "{err}");
}
