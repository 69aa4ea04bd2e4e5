//! The benchmark scenario and `adcs bench` (issue 10).
//!
//! - `scenarios/bench_rw_pd.toml` must carry the numbers of Basilisk's reference script
//!   (`../shared/bench/basilisk/rw_pd_scenario.py` and its README): checked against those
//!   published values, not against our own output.
//! - Its physics: with every disturbance off, nothing but the wheels acts on the body, so the
//!   inertial angular momentum of body plus rotors must stay at its initial value (zero) through
//!   the 78° slew (a conservation law, independent of the control law).
//! - `adcs bench` runs every contender of one round and reports them (end to end, short).
//!
//! Budget: about 5 s at the test profile.

mod common;

use adcs_attitude::{EulerSequence, euler_to_matrix, from_thesis, quaternion_from_matrix};
use adcs_runtime::{Engine, Observer, StepMessages};
use adcs_scenario::Scenario;
use nalgebra::Vector3;
use std::sync::atomic::AtomicBool;

fn bench_scenario() -> Scenario {
    let path = common::scenario("bench_rw_pd.toml");
    let text = std::fs::read_to_string(&path).expect("scenario file");
    Scenario::parse(&path, &text).expect("valid scenario")
}

/// Tolerance on values written out in decimal in the scenario file (17 significant digits).
const DECIMAL_TOL: f64 = 1e-15;

#[test]
fn the_benchmark_scenario_carries_basilisks_numbers() {
    let s = bench_scenario();
    // rw_pd_scenario.py defaults: --hours 36 --dt 1.0, RK4 one step per dt.
    assert_eq!(s.steps(), 129_600);
    assert_eq!(s.simulation.dt_s, 1.0);
    assert_eq!(s.simulation.rotor_substeps, 1);
    // --inertia 1.9 5.6 5.3.
    let j = [[1.9, 0.0, 0.0], [0.0, 5.6, 0.0], [0.0, 0.0, 5.3]];
    assert_eq!(s.spacecraft.inertia_deployed_kg_m2, j);
    assert_eq!(s.spacecraft.inertia_stowed_kg_m2, j);
    // Spin axes [+c,0,s], [-c,0,s], [0,+c,s], [0,-c,s], c = cos 30°, s = sin 30°.
    let (c, sn) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let axes = [[c, 0.0, sn], [-c, 0.0, sn], [0.0, c, sn], [0.0, -c, sn]];
    assert_eq!(s.devices.wheels.len(), 4);
    for (w, want) in s.devices.wheels.iter().zip(axes) {
        for (a, b) in w.axis.iter().zip(want) {
            assert!((a - b).abs() < DECIMAL_TOL, "{}: {:?}", w.name, w.axis);
        }
        let p = w.params.as_ref().expect("explicit wheel parameters");
        // Js 8.6137e-5 kg m², u_max 7.59e-3 N m, h_max 0.0839 N m s, no friction.
        assert_eq!(p.rotor_inertia_kg_m2, 8.6137e-5);
        let u_max = p.torque_constant_nm_per_a * p.current_limit_a;
        assert!((u_max - 7.59e-3).abs() < 1e-15, "u_max {u_max}");
        let h_max = p.rotor_inertia_kg_m2 * p.max_speed_rad_s;
        assert!((h_max - 0.0839).abs() < 1e-15, "h_max {h_max}");
        assert_eq!(p.coulomb_friction_nm, 0.0);
        assert_eq!(p.viscous_friction_nm_s_per_rad, 0.0);
        assert_eq!(w.initial_speed_rpm, 0.0);
    }
    // Initial error: 3-2-1 Euler (60, 60, 60)° from an inertial target at identity.
    let q0 = from_thesis(s.spacecraft.initial_attitude_q_bi).unwrap();
    let a = euler_to_matrix(EulerSequence::S321, [60f64.to_radians(); 3]);
    let want = quaternion_from_matrix(&a);
    assert!(q0.angle_to(&want) < 1e-12, "{q0:?} vs {want:?}");
    // The README's MRP of that attitude, σ = q/(1 + q4), and its principal angle 78.48°.
    let q = s.spacecraft.initial_attitude_q_bi;
    let sigma = Vector3::new(q[0], q[1], q[2]) / (1.0 + q[3]);
    assert!(
        (sigma - Vector3::new(0.0893, 0.3333, 0.0893)).amax() < 5e-5,
        "{sigma}"
    );
    assert!((q0.angle().to_degrees() - 78.48).abs() < 5e-3);
    assert_eq!(s.control.target_q_bi, Some([0.0, 0.0, 0.0, 1.0]));
    assert_eq!(s.spacecraft.initial_rate_deg_s, [0.0; 3]);
    // Perfect navigation, no disturbance, no sensor, no magnetorquer.
    assert_eq!(s.control.navigation, adcs_scenario::Navigation::Perfect);
    let d = s.environment.disturbances;
    assert!(!d.gravity_gradient && !d.aerodynamic && !d.solar_radiation);
    let suite = s.devices.sensors.suite();
    assert!(suite.gyro_coarse.is_none() && suite.gyro_precise.is_none());
    assert!(suite.sun_sensor.is_none() && suite.star_tracker.is_none());
    assert!(suite.mag_inner.is_none() && suite.mag_outer.is_none());
    assert_eq!(format!("{:?}", s.devices.off_at_start), "[Magnetorquers]");
}

struct Track {
    h_max_nms: f64,
    max_torque_body_nm: f64,
    last_error_deg: f64,
    error_at_600_s_deg: f64,
}

impl Observer for Track {
    fn on_step(&mut self, m: &StepMessages<'_>) -> Result<(), String> {
        self.h_max_nms = self
            .h_max_nms
            .max(Vector3::from(m.truth.h_total_i_nms).norm());
        let q = from_thesis(m.truth.q_true_bi).map_err(|e| e.to_string())?;
        self.last_error_deg = q.angle().to_degrees();
        if m.step == 600 {
            self.error_at_600_s_deg = self.last_error_deg;
        }
        let ext = Vector3::from(m.truth.torque_gg_b_nm)
            + Vector3::from(m.truth.torque_aero_b_nm)
            + Vector3::from(m.truth.torque_mtq_b_nm);
        self.max_torque_body_nm = self.max_torque_body_nm.max(ext.norm());
        Ok(())
    }
}

/// Total momentum stays zero to RK4 round-off over the slew: body and rotors start at rest.
/// The peak body + rotor momentum of the slew is ≈ 5.6 kg m² × 2e-3 rad/s ≈ 1e-2 N m s; the
/// exact-coupling RK4 conserves it to ≈ 1e-12 N m s (crates/dynamics tests), so 1e-9 N m s is
/// three orders of margin and still six below the momentum moved.
const MOMENTUM_TOL_NMS: f64 = 1e-9;

#[test]
fn the_benchmark_scenario_conserves_momentum_and_converges() {
    let mut s = bench_scenario();
    s.simulation.duration_s = 1800.0;
    let mut engine = Engine::new(&s).expect("engine");
    let mut track = Track {
        h_max_nms: 0.0,
        max_torque_body_nm: 0.0,
        last_error_deg: f64::NAN,
        error_at_600_s_deg: f64::NAN,
    };
    let steps = engine.run(&mut track, &AtomicBool::new(false)).unwrap();
    assert_eq!(steps, 1800);
    assert_eq!(track.max_torque_body_nm, 0.0, "an external torque acted");
    assert!(
        track.h_max_nms < MOMENTUM_TOL_NMS,
        "inertial momentum drifted to {:e} N m s",
        track.h_max_nms
    );
    // Basilisk's README: ~2° at 600 s and < 2e-3° at 1800 s for its MRP law. Ours is the
    // thesis' per-wheel PD with ωn, ζ matched on the largest inertia: the same kind of slow,
    // overdamped slew, so the same orders of magnitude (not the same digits).
    assert!(
        track.error_at_600_s_deg > 0.2 && track.error_at_600_s_deg < 20.0,
        "{}",
        track.error_at_600_s_deg
    );
    assert!(track.last_error_deg < 0.02, "{}", track.last_error_deg);
}

#[test]
fn adcs_bench_reports_every_contender_of_a_round() {
    let scenario = common::scenario("bench_rw_pd.toml");
    let args = [
        "bench",
        scenario.as_str(),
        "--duration-s",
        "60",
        "--repeat",
        "1",
        "--no-basilisk",
        "--chain-rounds",
        "100",
    ];
    let out = common::run(&args);
    let text = String::from_utf8_lossy(&out.stdout);
    let rows: Vec<Vec<&str>> = text
        .lines()
        .filter(|l| l.contains("bench_rw_pd.toml,0,"))
        .map(|l| l.split(',').collect())
        .collect();
    let find = |runner: &str| {
        rows.iter()
            .find(|r| r[2] == runner)
            .unwrap_or_else(|| panic!("no {runner} row\n{}", common::describe(&args, &out)))
    };
    for runner in ["engine", "inproc", "ipc"] {
        assert_eq!(find(runner)[3], "60", "{runner} ran 60 steps");
    }
    // One process per node: plant, ads, modes, mtq, recorder and the four wheels at least; the
    // raw chain runs with as many.
    let procs: usize = find("ipc")[7].parse().unwrap();
    assert!(procs >= 9, "{procs} processes\n{text}");
    assert_eq!(find("chain_raw")[7].parse::<usize>().unwrap(), procs);
    assert_eq!(find("chain_raw")[3], "100");
    // Every node process has its peak RSS listed.
    let wheel = text
        .lines()
        .find(|l| l.starts_with("adcs-wheel,"))
        .unwrap_or_else(|| panic!("no wheel RSS row\n{text}"));
    let cols: Vec<&str> = wheel.split(',').collect();
    assert_eq!(cols[1], "4", "{wheel}");
    assert!(cols[2].parse::<f64>().unwrap() > 0.0, "{wheel}");
}

#[test]
fn adcs_bench_refuses_a_bad_duration() {
    let args = ["bench", "--duration-s=-3"];
    let out = common::adcs(&args);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        common::describe(&args, &out)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("--duration-s is -3"));
}
