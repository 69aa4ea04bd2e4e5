//! Plant checks against physics that does not come from the plant: conservation of angular
//! momentum, friction spin-down direction, determinism, and sensor availability rules.

use super::*;
use adcs_actuators::assembly::WheelAssembly;
use adcs_environment::{PropagationOptions, SunSynchronousSpec, parse_utc};

fn setup(disturbances: DisturbanceSwitches, seed: u64) -> PlantSetup {
    let start = parse_utc("2019-07-10T22:15:00Z").unwrap();
    let orbit = Orbit::sun_synchronous(
        &SunSynchronousSpec::thesis_default(),
        start,
        PropagationOptions::default(),
    )
    .unwrap();
    let wheels = WheelAssembly::pyramid4(30f64.to_radians())
        .wheels()
        .iter()
        .map(|w| WheelHardware {
            id: w.id,
            name: format!("rw{}", w.id),
            axis_b: w.axis_b,
            params: WheelParams::tekever_ec20(),
            transverse_inertia_kg_m2: 4.3e-5,
            initial_speed_rad_s: 100.0,
        })
        .collect();
    PlantSetup {
        start,
        dt_s: 1.0,
        rotor_substeps: 10,
        seed,
        orbit,
        inertia_stowed_b: Matrix3::from_diagonal(&Vector3::new(0.93, 5.10, 5.29)),
        inertia_deployed_b: Matrix3::from_diagonal(&Vector3::new(2.51, 5.14, 6.83)),
        geometry: Geometry::infante(0.007),
        deployed: false,
        q0_bi: UnitQuaternion::from_euler_angles(0.2, -0.1, 0.4),
        omega0_b: Vector3::new(0.01, -0.02, 0.015),
        wheels,
        sensors: SensorSuite::infante(),
        magnetorquers: MagnetorquerParams::infante(),
        magnetic_model: ModelKind::Wmm2015v2,
        space_weather: SpaceWeather::default(),
        disturbances,
        aero: AeroParams::default(),
        resolution: Resolution::default(),
        albedo: AlbedoParams::default(),
        eclipse: EclipseParams::default(),
        power: None,
        environment_update_period_s: DEFAULT_ENVIRONMENT_UPDATE_PERIOD_S,
    }
}

const NO_DISTURBANCES: DisturbanceSwitches = DisturbanceSwitches {
    gravity_gradient: false,
    aerodynamic: false,
    solar_radiation: false,
};

fn commands(plant: &Plant, torque_nm: f64) -> Vec<WheelCommand> {
    plant
        .wheel_ids()
        .into_iter()
        .map(|id| WheelCommand {
            step: plant.step_number(),
            wheel_id: id,
            valid: WheelCommand::VALID_TORQUE,
            torque_cmd_nm: torque_nm * if id % 2 == 0 { 1.0 } else { -1.0 },
        })
        .collect()
}

#[test]
fn wheel_torques_and_friction_conserve_total_momentum() {
    // Motor torques and bearing friction are internal: with every disturbance off and the coils
    // off, the inertial angular momentum of body + rotors is constant up to the integrator's
    // error, which must shrink at RK4's fourth order when the sub-step halves.
    let drift_at = |substeps| {
        let mut s = setup(NO_DISTURBANCES, 1);
        s.rotor_substeps = substeps;
        let mut plant = Plant::new(s).unwrap();
        let h0 = plant.spacecraft().angular_momentum_inertial();
        for k in 0..300 {
            plant.sense().unwrap();
            let torque = if k < 150 { 2e-3 } else { -3e-3 };
            let cmds = commands(&plant, torque);
            plant.advance(&cmds, None).unwrap();
        }
        // the wheels really did exchange momentum with the body
        assert!((plant.spacecraft().body_rate() - Vector3::new(0.01, -0.02, 0.015)).norm() > 1e-3);
        (plant.spacecraft().angular_momentum_inertial() - h0).norm() / h0.norm()
    };
    let (d10, d20) = (drift_at(10), drift_at(20));
    eprintln!("momentum drift: {d10:e} at 10 sub-steps, {d20:e} at 20");
    assert!(d10 < 1e-7 && d20 < 2e-9, "{d10:e} {d20:e}");
    assert!(d10 / d20 > 10.0, "order: ratio {}", d10 / d20);
}

#[test]
fn uncommanded_wheels_spin_down_by_friction() {
    let mut plant = Plant::new(setup(NO_DISTURBANCES, 1)).unwrap();
    for _ in 0..60 {
        plant.sense().unwrap();
        plant.advance(&[], None).unwrap();
    }
    for r in plant.spacecraft().rotors() {
        assert!(
            r.speed_rad_s > 0.0 && r.speed_rad_s < 100.0,
            "{}",
            r.speed_rad_s
        );
    }
}

#[test]
fn same_seed_same_truth_bit_for_bit_and_devices_keep_their_streams() {
    let run = |seed, precise_on| {
        let mut plant = Plant::new(setup(DisturbanceSwitches::default(), seed)).unwrap();
        plant.set_power(Device::GyroPrecise, precise_on);
        let mut out = Vec::new();
        for _ in 0..30 {
            let (frame, _, truth) = plant.sense().unwrap();
            out.push((frame, truth));
            let cmds = commands(&plant, 1e-3);
            plant
                .advance(&cmds, Some(Vector3::new(0.1, -0.2, 0.3)))
                .unwrap();
        }
        out
    };
    let a = run(7, true);
    let b = run(7, true);
    assert_eq!(a, b);
    let c = run(8, true);
    assert_ne!(a[5].0.gyro_coarse_rad_s, c[5].0.gyro_coarse_rad_s);
    // Switching the precise gyro off leaves the coarse gyro's samples untouched.
    let d = run(7, false);
    assert_eq!(a[5].0.gyro_coarse_rad_s, d[5].0.gyro_coarse_rad_s);
    assert_eq!(d[5].0.valid & SensorFrame::VALID_GYRO_PRECISE, 0);
}

#[test]
fn magnetometers_follow_torquers_and_deployment() {
    let mut plant = Plant::new(setup(NO_DISTURBANCES, 3)).unwrap();
    let (frame, _, _) = plant.sense().unwrap();
    assert_ne!(frame.valid & SensorFrame::VALID_MAG_INNER, 0);
    assert_eq!(
        frame.valid & SensorFrame::VALID_MAG_OUTER,
        0,
        "outer only once deployed"
    );
    plant
        .advance(&[], Some(Vector3::new(0.5, 0.0, 0.0)))
        .unwrap();
    let (frame, _, _) = plant.sense().unwrap();
    assert_eq!(
        frame.valid & SensorFrame::VALID_MAG_INNER,
        0,
        "unusable while the coils are on"
    );
    plant.advance(&[], None).unwrap();
    plant.deploy().unwrap();
    let (frame, _, _) = plant.sense().unwrap();
    assert_ne!(frame.valid & SensorFrame::VALID_MAG_OUTER, 0);
}

#[test]
fn deployment_conserves_angular_momentum() {
    let mut plant = Plant::new(setup(NO_DISTURBANCES, 1)).unwrap();
    plant.sense().unwrap();
    let h0 = plant.spacecraft().angular_momentum_inertial();
    let rate0 = plant.spacecraft().body_rate().norm();
    plant.deploy().unwrap();
    let h1 = plant.spacecraft().angular_momentum_inertial();
    // exact up to the rotor axial term J∥ w·Δω ≈ 1e-4 × 1e-2 relative to |H| ≈ 0.05
    assert!(
        (h1 - h0).norm() / h0.norm() < 1e-4,
        "{:e}",
        (h1 - h0).norm() / h0.norm()
    );
    assert!(
        plant.spacecraft().body_rate().norm() < rate0,
        "bigger inertia, slower body"
    );
}

#[test]
fn magnetic_torque_is_m_cross_b_and_changes_momentum() {
    let mut plant = Plant::new(setup(NO_DISTURBANCES, 1)).unwrap();
    let (_, _, truth) = plant.sense().unwrap();
    let h0 = plant.spacecraft().angular_momentum_inertial();
    let m = Vector3::new(0.3, 0.2, -0.5);
    plant.advance(&[], Some(m)).unwrap();
    let b = Vector3::from(truth.b_true_b_t);
    let (_, _, truth1) = plant.sense().unwrap();
    let l = Vector3::from(truth1.torque_mtq_b_nm);
    assert!((l - m.cross(&b)).norm() < 1e-15, "{l} vs {}", m.cross(&b));
    assert!((plant.spacecraft().angular_momentum_inertial() - h0).norm() > 0.0);
}

#[test]
fn stuck_wheel_is_held_at_zero() {
    let mut plant = Plant::new(setup(NO_DISTURBANCES, 1)).unwrap();
    plant.sense().unwrap();
    let h0 = plant.spacecraft().angular_momentum_inertial();
    plant.set_wheel_health(4, WheelHealth::Stuck).unwrap();
    for _ in 0..20 {
        plant.sense().unwrap();
        let cmds = commands(&plant, 2e-3);
        plant.advance(&cmds, None).unwrap();
    }
    let idx = plant.spacecraft().rotor_index(RotorId(4)).unwrap();
    assert_eq!(plant.spacecraft().rotors()[idx].speed_rad_s, 0.0);
    let drift = (plant.spacecraft().angular_momentum_inertial() - h0).norm() / h0.norm();
    assert!(drift < 1e-9, "{drift:e}");
}

fn power() -> adcs_power::PowerParams {
    adcs_power::PowerParams {
        capacity_wh: 50.0,
        initial_level: 0.5,
        solar_constant_w_m2: adcs_power::SOLAR_CONSTANT_W_M2,
        panels_stowed: vec![adcs_power::SolarPanel {
            normal_b: [0.0, 0.0, -1.0],
            area_m2: 0.2,
            efficiency: 0.15,
        }],
        panels_deployed: vec![adcs_power::SolarPanel {
            normal_b: [0.0, 0.0, -1.0],
            area_m2: 1.0,
            efficiency: 0.15,
        }],
        loads: adcs_power::Loads {
            base_w: 10.0,
            gyro_coarse_w: 0.0,
            gyro_precise_w: 2.0,
            sun_sensor_w: 0.0,
            mag_inner_w: 0.0,
            mag_outer_w: 0.0,
            star_tracker_w: 0.0,
            magnetorquers_w: 0.0,
            wheel_w: 1.0,
            survival_base_w: Some(3.0),
        },
    }
}

#[test]
fn the_battery_integrates_generation_minus_the_powered_loads() {
    // Energy closes step by step: ΔE = (P_gen − P_load) Δt with the plant's own figures, the
    // load being the sum of what is powered (base 10 + precise gyro 2 + 4 wheels × 1 = 16 W).
    let mut s = setup(NO_DISTURBANCES, 1);
    s.power = Some(power());
    let mut plant = Plant::new(s).unwrap();
    let capacity_j = 50.0 * 3600.0;
    let mut e = plant.battery_level().unwrap() * capacity_j;
    for _ in 0..50 {
        let (frame, _, truth) = plant.sense().unwrap();
        assert_ne!(frame.valid & SensorFrame::VALID_POWER, 0);
        let cmds = commands(&plant, 0.0);
        plant.advance(&cmds, None).unwrap();
        let p = plant.last_power();
        assert_eq!(p.load_w, 16.0);
        if truth.eclipse == 1 {
            assert_eq!(p.generation_w, 0.0);
        }
        e += (p.generation_w - p.load_w) * 1.0;
        let now = plant.battery_level().unwrap() * capacity_j;
        assert!((now - e).abs() < 1e-9 * capacity_j, "{now} vs {e}");
    }
    plant.set_power(Device::GyroPrecise, false);
    plant.sense().unwrap();
    plant.advance(&[], None).unwrap();
    // Precise gyro off: base 10 + 4 powered wheels × 1 = 14 W.
    assert_eq!(plant.last_power().load_w, 14.0);
    // Survival requested: the base sheds to 3 W and the wheels go unpowered, 3 W in all; back
    // to 14 W once it ends.
    let survival = DeviceRequests {
        gyro_coarse: true,
        mag_inner: true,
        mag_outer: true,
        magnetorquers: true,
        wheels: false,
        survival: true,
        ..DeviceRequests::default()
    };
    plant.apply_requests(&survival).unwrap();
    plant.sense().unwrap();
    plant.advance(&[], None).unwrap();
    assert_eq!(plant.last_power().load_w, 3.0);
    plant
        .apply_requests(&DeviceRequests {
            survival: false,
            wheels: true,
            ..survival
        })
        .unwrap();
    plant.sense().unwrap();
    plant.advance(&[], None).unwrap();
    assert_eq!(plant.last_power().load_w, 14.0);
}

#[test]
fn failed_devices_give_nothing_and_deployment_faults_hold() {
    let mut plant = Plant::new(setup(NO_DISTURBANCES, 1)).unwrap();
    plant.fail_device(Device::StarTracker);
    plant.set_deploy_fault(Deployable::OuterMagnetometer);
    let (frame, _, _) = plant.sense().unwrap();
    assert_eq!(frame.valid & SensorFrame::VALID_STAR_TRACKER, 0);
    assert_eq!(frame.status & SensorFrame::STATUS_STAR_TRACKER, 0);
    assert_ne!(frame.status & SensorFrame::STATUS_GYRO_PRECISE, 0);
    plant.advance(&[], None).unwrap();
    plant.deploy().unwrap();
    let (frame, _, _) = plant.sense().unwrap();
    // Panels out, boom stuck: no outer magnetometer, and its availability bit stays clear.
    assert_ne!(frame.status & SensorFrame::STATUS_SOLAR_PANELS_DEPLOYED, 0);
    assert_eq!(frame.status & SensorFrame::STATUS_OUTER_MAG_DEPLOYED, 0);
    assert_eq!(frame.valid & SensorFrame::VALID_MAG_OUTER, 0);
    assert_eq!(frame.status & SensorFrame::STATUS_MAG_OUTER, 0);
    plant.recover_device(Device::StarTracker);
    plant.advance(&[], None).unwrap();
    let (frame, _, _) = plant.sense().unwrap();
    assert_ne!(frame.status & SensorFrame::STATUS_STAR_TRACKER, 0);
}

/// Largest errors of the interpolated slow models against the full-rate models at every step
/// of three orbits of the 36-h mission (its first, one 12 h and one 27 h later):
/// (|ΔB| \[T\], |Δρ|/ρ, Sun direction \[rad\]).
fn slow_environment_errors(period_s: f64) -> (f64, f64, f64) {
    let mut s = setup(DisturbanceSwitches::default(), 1);
    s.environment_update_period_s = period_s;
    let mut slow = Plant::new(s.clone()).unwrap();
    s.environment_update_period_s = 1.0;
    let mut full = Plant::new(s).unwrap();
    assert_eq!(
        (slow.slow_period_steps, full.slow_period_steps),
        (period_s as u64, 1)
    );
    let steps = slow.setup.orbit.period_s().ceil() as u64;
    let (mut db, mut drho, mut dsun) = (0.0_f64, 0.0_f64, 0.0_f64);
    for k in [0, 43_200, 97_200]
        .into_iter()
        .flat_map(|k0| k0..=k0 + steps)
    {
        let a = slow.slow_at(k).unwrap();
        let b = full.slow_sample(k).unwrap();
        db = db.max((a.b_gci_t - b.b_gci_t).norm());
        drho = drho.max(((a.density_kg_m3 - b.density_kg_m3) / b.density_kg_m3).abs());
        dsun = dsun.max(a.sun_gci.cross(&b.sun_gci).norm());
        if k % slow.slow_period_steps == 0 {
            // At a node the sample is the full-rate sample, bit for bit.
            assert_eq!(a.b_gci_t, b.b_gci_t);
            assert_eq!(a.density_kg_m3, b.density_kg_m3);
        }
    }
    (db, drho, dsun)
}

#[test]
fn slow_environment_at_10_s_stays_within_its_stated_error() {
    // The bounds of the crate documentation at the default period.
    let (db, drho, dsun) = slow_environment_errors(DEFAULT_ENVIRONMENT_UPDATE_PERIOD_S);
    eprintln!(
        "P = 10 s: |ΔB| = {:.3} nT, Δρ/ρ = {drho:.2e}, Sun {dsun:.2e} rad",
        db * 1e9
    );
    assert!(db <= 5e-9, "|ΔB| = {db} T");
    assert!(drho <= 1e-4, "Δρ/ρ = {drho}");
    assert!(dsun <= 1e-12, "Sun direction {dsun} rad");
    // The error is the interpolation's, P²/8 |f''|: a period three times longer gives about
    // nine times the field error (the check that the comparison sees the interpolation at all).
    let (db30, _, _) = slow_environment_errors(30.0);
    eprintln!("P = 30 s: |ΔB| = {:.3} nT", db30 * 1e9);
    assert!(db30 > 5.0 * db && db30 < 13.0 * db, "{db30} vs {db}");
}

#[test]
fn the_environment_period_must_be_whole_steps() {
    let mut s = setup(NO_DISTURBANCES, 1);
    s.environment_update_period_s = 2.5;
    assert!(Plant::new(s.clone()).is_err());
    s.environment_update_period_s = f64::NAN;
    assert!(Plant::new(s.clone()).is_err());
    s.environment_update_period_s = 0.0;
    assert_eq!(Plant::new(s).unwrap().slow_period_steps, 1);
}
