//! The decentralized loop closes: four independent `WheelNode`s (each knowing only its own axis
//! and the attitude bus) and an `AdsNode` in perfect-navigation mode drive a rigid body with four
//! wheels on the 30° pyramid (`adcs-dynamics` `Spacecraft`, exact wheel coupling, RK4) on a
//! circular polar orbit to a 30° roll in LVLH.
//!
//! Truth for the success criterion is built here by hand: the LVLH triad (o3 = −r̂,
//! o2 = −ĥ, o1 = o2 × o3, thesis §4.4.4), the roll as the passive rotation `A₁(30°)` (eq. 3),
//! and the pointing error as the angle of `A_true A_desiredᵀ`.
//!
//! Criterion (brief): error below 0.1° after 600 s. Inertia `J̃ = diag(1.9, 5.6, 5.3) kg m²`
//! (the workspace's reference value for Infante with wings deployed); wheels of thesis table 7
//! (8.6137e-5 kg m², 7.59 mN m, 83.9 mN m s).

use adcs_attitude::{
    attitude_matrix, from_thesis, quaternion_from_matrix, rotation_angle, to_thesis,
};
use adcs_dynamics::{Rotor, RotorId, Spacecraft, Torques, WheelCoupling};
use adcs_fsw::ads::{AdsInputs, Navigation, TargetConfig};
use adcs_fsw::wheel::{DistributionLaw, MomentumManagementConfig, RegistryEntry};
use adcs_fsw::{AdsConfig, AdsNode, WheelConfig, WheelInputs, WheelNode};
use adcs_messages::{SensorFrame, Truth, WheelHealth, WheelTelemetry};
use nalgebra::{Matrix3, Unit, Vector3};

const A_M: f64 = 6_878_137.0;
const MU_M3_S2: f64 = 3.986_004_418e14;
const SPIN_INERTIA_KG_M2: f64 = 8.6137e-5;
const TRANSVERSE_INERTIA_KG_M2: f64 = 5.0e-5;
const ROLL_RAD: f64 = std::f64::consts::FRAC_PI_6; // 30°
const DT_S: f64 = 1.0;
const SUBSTEPS: u32 = 10;
const DURATION_S: i64 = 600;
/// Brief: the attitude converges to better than 0.1° after 600 s.
const FINAL_ERROR_TOL_RAD: f64 = 0.1 * std::f64::consts::PI / 180.0;

fn orbit(t_s: f64) -> (Vector3<f64>, Vector3<f64>) {
    let n = (MU_M3_S2 / A_M.powi(3)).sqrt();
    let (s, c) = (n * t_s).sin_cos();
    (
        Vector3::new(A_M * c, 0.0, A_M * s),
        Vector3::new(-A_M * n * s, 0.0, A_M * n * c),
    )
}

/// `A_LVLH←GCI` by hand.
fn lvlh(t_s: f64) -> Matrix3<f64> {
    let (r, v) = orbit(t_s);
    let o3 = -r.normalize();
    let o2 = -r.cross(&v).normalize();
    let o1 = o2.cross(&o3);
    Matrix3::from_rows(&[o1.transpose(), o2.transpose(), o3.transpose()])
}

fn a_roll() -> Matrix3<f64> {
    let (s, c) = ROLL_RAD.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, s, 0.0, -s, c)
}

fn pointing_error_rad(sc: &Spacecraft, t_s: f64) -> f64 {
    // Angle of the error rotation, from its quaternion (well conditioned near zero, unlike
    // acos of the trace).
    let e = attitude_matrix(sc.attitude()) * (a_roll() * lvlh(t_s)).transpose();
    rotation_angle(&quaternion_from_matrix(&e))
}

fn pyramid() -> [[f64; 3]; 4] {
    let (s, c) = (0.5, 0.866_025_403_784_438_6);
    [[c, 0.0, s], [-c, 0.0, s], [0.0, c, s], [0.0, -c, s]]
}

struct Run {
    errors_rad: Vec<f64>,
    final_q: [f64; 4],
    peak_torque_nm: f64,
}

fn run(law: DistributionLaw) -> Run {
    let hub = Matrix3::from_diagonal(&Vector3::new(1.9, 5.6, 5.3));
    let mut sc = Spacecraft::new(hub, WheelCoupling::Exact).unwrap();
    let mut wheels = Vec::new();
    let registry: Vec<RegistryEntry> = pyramid()
        .iter()
        .enumerate()
        .map(|(i, a)| (i as u32 + 1, *a))
        .collect();
    for (id, axis) in &registry {
        let w = Unit::new_normalize(Vector3::from(*axis));
        sc.add_rotor(Rotor::new(
            RotorId(*id),
            w,
            SPIN_INERTIA_KG_M2,
            TRANSVERSE_INERTIA_KG_M2,
        ))
        .unwrap();
        wheels.push(
            WheelNode::new(&WheelConfig {
                id: *id,
                name: format!("rw{id}"),
                axis_b: *axis,
                spin_inertia_kg_m2: SPIN_INERTIA_KG_M2,
                max_torque_nm: 7.59e-3,
                max_momentum_nms: 83.9e-3,
                distribution: law,
                design_assembly: registry.clone(),
                momentum_management: MomentumManagementConfig::default(),
                blind_max_rate_rad_s: adcs_fsw::wheel::BLIND_MAX_RATE_RAD_S,
            })
            .unwrap(),
        );
    }
    // Start aligned with LVLH, co-rotating with it: ω = (0, −n, 0) in body axes.
    let n = (MU_M3_S2 / A_M.powi(3)).sqrt();
    sc.set_state(
        quaternion_from_matrix(&lvlh(0.0)),
        Vector3::new(0.0, -n, 0.0),
    );
    let j = sc.inertia();
    let mut ads = AdsNode::new(&AdsConfig {
        start_epoch_utc: "2019-03-20T12:00:00Z".into(),
        navigation: Navigation::Perfect,
        estimator: Default::default(),
        inertia_estimate_kg_m2: [
            [j[(0, 0)], j[(0, 1)], j[(0, 2)]],
            [j[(1, 0)], j[(1, 1)], j[(1, 2)]],
            [j[(2, 0)], j[(2, 1)], j[(2, 2)]],
        ],
        target: TargetConfig::default(),
        gains: Default::default(),
        regulation_on: true,
        max_epsilon_for_regulation: None,
    })
    .unwrap();
    ads.set_target_euler123(ROLL_RAD, 0.0, 0.0).unwrap();

    let mut errors = Vec::new();
    let mut peak: f64 = 0.0;
    for k in 0..=DURATION_S {
        let t_s = k as f64 * DT_S;
        let t_ns = k * 1_000_000_000;
        errors.push(pointing_error_rad(&sc, t_s));
        if k == DURATION_S {
            break;
        }
        let (r, v) = orbit(t_s);
        let frame = SensorFrame {
            step: k as u64,
            t_ns,
            r_gci_m: [r.x, r.y, r.z],
            v_gci_m_s: [v.x, v.y, v.z],
            valid: SensorFrame::VALID_ORBIT,
            ..SensorFrame::default()
        };
        let w = sc.body_rate();
        let truth = Truth {
            step: k as u64,
            t_ns,
            q_true_bi: to_thesis(sc.attitude()),
            omega_true_b_rad_s: [w.x, w.y, w.z],
            valid: Truth::VALID_TRUTH,
            ..Truth::default()
        };
        let bus = ads
            .step(
                k as u64,
                t_ns,
                &AdsInputs {
                    sensors: Some(&frame),
                    truth: Some(&truth),
                    ..AdsInputs::default()
                },
            )
            .bus;
        let mut motor_nm = Vec::new();
        for (node, rotor) in wheels.iter_mut().zip(sc.rotors()) {
            let h = rotor.axial_momentum_nms(sc.body_rate(), WheelCoupling::Exact);
            let tm = WheelTelemetry {
                step: k as u64,
                wheel_id: rotor.id.0,
                status: u32::from(WheelHealth::Ok),
                valid: WheelTelemetry::VALID_SPEED,
                _pad: 0,
                speed_rad_s: rotor.speed_rad_s,
                momentum_nms: h,
            };
            let out = node.step(
                k as u64,
                &WheelInputs {
                    attitude: Some(&bus),
                    telemetry: Some(&tm),
                    modes: None,
                    registry: Some(&registry),
                },
            );
            assert_eq!(out.command.wheel_id, rotor.id.0);
            peak = peak.max(out.command.torque_cmd_nm.abs());
            motor_nm.push(out.command.torque_cmd_nm);
        }
        sc.step(
            DT_S,
            SUBSTEPS,
            &Torques {
                external_b: Vector3::zeros(),
                motor_nm,
            },
        )
        .unwrap();
    }
    Run {
        errors_rad: errors,
        final_q: to_thesis(sc.attitude()),
        peak_torque_nm: peak,
    }
}

#[test]
fn four_independent_wheel_nodes_close_the_loop_on_a_30_deg_roll() {
    for law in [
        DistributionLaw::Dot,
        DistributionLaw::Registry,
        DistributionLaw::PseudoInverse,
        DistributionLaw::Blind,
    ] {
        let r = run(law);
        let start = r.errors_rad[0];
        let end = *r.errors_rad.last().unwrap();
        let worst_last_minute = r.errors_rad[r.errors_rad.len() - 60..]
            .iter()
            .fold(0.0_f64, |a, &b| a.max(b));
        println!(
            "{law:?}: initial error {:.3}°, final {:.2e}°, worst in the last 60 s {:.2e}°, peak |u| {:.2e} N m",
            start.to_degrees(),
            end.to_degrees(),
            worst_last_minute.to_degrees(),
            r.peak_torque_nm
        );
        // The manoeuvre is real: the start is 30° off the target.
        assert!((start - ROLL_RAD).abs() < 1e-9, "{start}");
        assert!(end < FINAL_ERROR_TOL_RAD, "{law:?}: {end} rad");
        assert!(worst_last_minute < FINAL_ERROR_TOL_RAD);
        // The limit was reached at the start (saturated manoeuvre), never exceeded.
        assert!(r.peak_torque_nm <= 7.59e-3);
        assert!(from_thesis(r.final_q).is_ok());
    }
}

/// Same inputs, same outputs, bit for bit (docs/design-notes.md §4).
#[test]
fn closed_loop_is_bit_identical_across_runs() {
    let a = run(DistributionLaw::Dot);
    let b = run(DistributionLaw::Dot);
    assert_eq!(a.final_q.map(f64::to_bits), b.final_q.map(f64::to_bits));
    assert!(
        a.errors_rad
            .iter()
            .zip(&b.errors_rad)
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
}
