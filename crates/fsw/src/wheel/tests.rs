//! Wheel node against hand calculations: eq. 146 with `K_p = 2Jω_n²`, `K_d = 2Jζω_n` written out
//! per axis here (not through `pd_torque`), the thesis product eq. 7 written out by hand, the dot
//! share eq. 132, the pyramid distortion eq. 137, and eq. 179.

use super::*;
use adcs_messages::WheelHealth;

/// Relative agreement between the node and a hand calculation of the same formula in f64:
/// a few dozen roundings of numbers of order 1e-2 N m.
const HAND_REL_TOL: f64 = 1e-12;

const J_DIAG_KG_M2: [f64; 3] = [1.9, 5.6, 5.3];
const OMEGA_N_RAD_S: f64 = 0.1;
const ZETA: f64 = 1.5;

/// Thesis eq. 7 written out: `q ⊗ p = [q4 p_v + p4 q_v − q_v × p_v ; q4 p4 − q_v·p_v]`.
fn thesis_product_by_hand(q: [f64; 4], p: [f64; 4]) -> [f64; 4] {
    let (qv, q4) = (Vector3::new(q[0], q[1], q[2]), q[3]);
    let (pv, p4) = (Vector3::new(p[0], p[1], p[2]), p[3]);
    let v = pv * q4 + qv * p4 - qv.cross(&pv);
    [v.x, v.y, v.z, q4 * p4 - qv.dot(&pv)]
}

/// `[e sin(θ/2), cos(θ/2)]`, eq. 142.
fn axis_angle(axis: [f64; 3], angle_rad: f64) -> [f64; 4] {
    let e = vec3(&axis).normalize();
    let (s, c) = (angle_rad / 2.0).sin_cos();
    [e.x * s, e.y * s, e.z * s, c]
}

fn config(axis_b: [f64; 3], max_torque_nm: f64) -> WheelConfig {
    WheelConfig {
        id: 3,
        name: "rw3".into(),
        axis_b,
        spin_inertia_kg_m2: 8.6137e-5,
        max_torque_nm,
        max_momentum_nms: 83.9e-3,
        distribution: DistributionLaw::Dot,
        design_assembly: Vec::new(),
        momentum_management: MomentumManagementConfig::default(),
        blind_max_rate_rad_s: BLIND_MAX_RATE_RAD_S,
    }
}

const DQ_AXIS: [f64; 3] = [1.0, 2.0, -1.0];
const DQ_ANGLE_RAD: f64 = 0.174_532_925_199_432_95; // 10°
const OMEGA_EST: [f64; 3] = [1.0e-3, -2.0e-3, 0.5e-3];
const OMEGA_REF: [f64; 3] = [0.0, -1.1e-3, 0.2e-3];

/// A bus with known `δq` (10° about (1, 2, −1)), desired 40° about (0.3, −0.5, 0.8), rates,
/// inertia and gains.
fn bus() -> AttitudeBus {
    let dq = axis_angle(DQ_AXIS, DQ_ANGLE_RAD);
    let q_des = axis_angle([0.3, -0.5, 0.8], 0.698_131_700_797_731_8);
    let q_est = thesis_product_by_hand(dq, q_des);
    let mut j = [0.0; 9];
    j[0] = J_DIAG_KG_M2[0];
    j[4] = J_DIAG_KG_M2[1];
    j[8] = J_DIAG_KG_M2[2];
    AttitudeBus {
        step: 7,
        t_ns: 7_000_000_000,
        q_est_bi: q_est,
        omega_est_b_rad_s: OMEGA_EST,
        q_desired_bi: q_des,
        omega_ref_b_rad_s: OMEGA_REF,
        inertia_est_kg_m2: j,
        omega_n_rad_s: OMEGA_N_RAD_S,
        zeta: ZETA,
        epsilon: 1e-3,
        valid: AttitudeBus::VALID_ESTIMATE
            | AttitudeBus::VALID_REFERENCE
            | AttitudeBus::VALID_GAINS
            | AttitudeBus::FLAG_REGULATION_ON,
        _pad: 0,
    }
}

/// Eq. 146 by hand for the bus above, per axis (diagonal J).
fn hand_torque() -> Vector3<f64> {
    let dq = axis_angle(DQ_AXIS, DQ_ANGLE_RAD);
    let v = Vector3::new(dq[0], dq[1], dq[2]);
    let sign = if dq[3] < 0.0 { -1.0 } else { 1.0 };
    let w_local = vec3(&OMEGA_EST) - vec3(&OMEGA_REF);
    Vector3::from_fn(|i, _| {
        let kp = 2.0 * J_DIAG_KG_M2[i] * OMEGA_N_RAD_S * OMEGA_N_RAD_S;
        let kd = 2.0 * J_DIAG_KG_M2[i] * ZETA * OMEGA_N_RAD_S;
        kp * sign * v[i] + kd * (1.0 + v.norm_squared()) * w_local[i]
    })
}

fn telemetry(h_nms: f64, status: WheelHealth) -> WheelTelemetry {
    WheelTelemetry {
        step: 7,
        wheel_id: 3,
        status: u32::from(status),
        valid: WheelTelemetry::VALID_SPEED,
        _pad: 0,
        speed_rad_s: h_nms / 8.6137e-5,
        momentum_nms: h_nms,
    }
}

fn run(
    node: &mut WheelNode,
    bus: Option<&AttitudeBus>,
    tm: Option<&WheelTelemetry>,
) -> WheelOutputs {
    node.step(
        7,
        &WheelInputs {
            attitude: bus,
            telemetry: tm,
            modes: None,
            registry: None,
        },
    )
}

#[test]
fn command_is_the_hand_computed_dot_share_of_eq_146() {
    let axis = [0.866_025_403_784_438_6, 0.0, 0.5];
    let mut node = WheelNode::new(&config(axis, 1.0)).unwrap();
    let b = bus();
    let out = run(&mut node, Some(&b), Some(&telemetry(0.0, WheelHealth::Ok)));
    let l = hand_torque();
    let expected = vec3(&axis).normalize().dot(&l);
    assert!(out.report.hold.is_none(), "{:?}", out.report);
    assert_eq!(out.command.valid, WheelCommand::VALID_TORQUE);
    assert_eq!(out.command.step, 7);
    assert_eq!(out.command.wheel_id, 3);
    assert!(
        (out.command.torque_cmd_nm - expected).abs() <= HAND_REL_TOL * expected.abs(),
        "{} vs {expected}",
        out.command.torque_cmd_nm
    );
    assert!((out.report.control_torque_nm - l).norm() <= HAND_REL_TOL * l.norm());
    assert_eq!(out.status.valid, WheelStatus::VALID_MOMENTUM);
}

#[test]
fn opposite_quaternions_give_the_same_command() {
    let axis = [0.0, -0.866_025_403_784_438_6, 0.5];
    let mut node = WheelNode::new(&config(axis, 1.0)).unwrap();
    let b = bus();
    let mut flipped = b;
    flipped.q_est_bi = b.q_est_bi.map(|x| -x);
    let mut both_flipped = flipped;
    both_flipped.q_desired_bi = b.q_desired_bi.map(|x| -x);
    let u = run(&mut node, Some(&b), None).command.torque_cmd_nm;
    for other in [flipped, both_flipped] {
        let v = run(&mut node, Some(&other), None).command.torque_cmd_nm;
        assert!((u - v).abs() <= 1e-15 * u.abs(), "{u} vs {v}");
    }
}

#[test]
fn command_saturates_at_max_torque() {
    let axis = [1.0, 0.0, 0.0];
    let max = 7.59e-3;
    let mut node = WheelNode::new(&config(axis, max)).unwrap();
    let mut b = bus();
    // 120° error about +x: L_x = Kp sin(60°) ≈ 0.033 N m > max.
    b.q_est_bi = thesis_product_by_hand(axis_angle([1.0, 0.0, 0.0], 2.094), b.q_desired_bi);
    b.omega_est_b_rad_s = OMEGA_REF;
    let out = run(&mut node, Some(&b), None);
    assert_eq!(out.command.torque_cmd_nm, max);
    assert!(out.report.torque_saturated);
    b.q_est_bi = thesis_product_by_hand(axis_angle([1.0, 0.0, 0.0], -2.094), b.q_desired_bi);
    assert_eq!(run(&mut node, Some(&b), None).command.torque_cmd_nm, -max);
}

#[test]
fn momentum_limit_blocks_only_further_acceleration() {
    let axis = [1.0, 0.0, 0.0];
    let mut node = WheelNode::new(&config(axis, 1.0)).unwrap();
    let b = bus();
    let u = run(&mut node, Some(&b), None).command.torque_cmd_nm;
    assert!(u != 0.0);
    let same_sign = telemetry(83.9e-3 * u.signum(), WheelHealth::Ok);
    let out = run(&mut node, Some(&b), Some(&same_sign));
    assert_eq!(out.command.torque_cmd_nm, 0.0);
    assert!(out.report.momentum_limited);
    let opposite = telemetry(-83.9e-3 * u.signum(), WheelHealth::Ok);
    let out = run(&mut node, Some(&b), Some(&opposite));
    assert_eq!(out.command.torque_cmd_nm, u);
    assert!(!out.report.momentum_limited);
}

#[test]
fn momentum_management_drives_towards_the_nearer_desired_momentum() {
    let mut cfg = config([1.0, 0.0, 0.0], 1.0);
    cfg.momentum_management.enabled = true;
    let mut node = WheelNode::new(&cfg).unwrap();
    // Zero attitude error and rate error: L = 0, only eq. 179 remains.
    let mut b = bus();
    b.q_est_bi = b.q_desired_bi;
    b.omega_est_b_rad_s = b.omega_ref_b_rad_s;
    // (H, k [sign(H) H_des − H]) with k = 1e-6 1/s, H_des = 0.01 N m s, by hand.
    for (h, expected) in [
        (0.002, 8e-9),
        (-0.002, -8e-9),
        (0.05, -4e-8),
        (-0.05, 4e-8),
        (0.01, 0.0),
    ] {
        let out = run(&mut node, Some(&b), Some(&telemetry(h, WheelHealth::Ok)));
        let u = out.command.torque_cmd_nm;
        assert!((u - expected).abs() <= 1e-20, "H = {h}: {u} vs {expected}");
        assert_eq!(out.status.momentum_nms, h);
    }
}

#[test]
fn invalid_or_absent_inputs_hold_with_zero_torque() {
    let mut node = WheelNode::new(&config([0.0, 0.0, 1.0], 1.0)).unwrap();
    let good = bus();
    let mut cases: Vec<(Option<AttitudeBus>, HoldReason)> = vec![(None, HoldReason::NoAttitude)];
    for bit in [
        AttitudeBus::VALID_ESTIMATE,
        AttitudeBus::VALID_REFERENCE,
        AttitudeBus::VALID_GAINS,
    ] {
        let mut b = good;
        b.valid &= !bit;
        cases.push((Some(b), HoldReason::AttitudeInvalid));
    }
    let mut off = good;
    off.valid &= !AttitudeBus::FLAG_REGULATION_ON;
    cases.push((Some(off), HoldReason::RegulationOff));
    let mut nan = good;
    nan.omega_est_b_rad_s[1] = f64::NAN;
    cases.push((Some(nan), HoldReason::BadAttitudeData));
    let mut zero_q = good;
    zero_q.q_est_bi = [0.0; 4];
    cases.push((Some(zero_q), HoldReason::BadAttitudeData));
    let mut bad_j = good;
    bad_j.inertia_est_kg_m2[0] = -1.0;
    cases.push((Some(bad_j), HoldReason::BadAttitudeData));
    let mut bad_zeta = good;
    bad_zeta.zeta = 0.0;
    cases.push((Some(bad_zeta), HoldReason::BadAttitudeData));
    for (b, reason) in cases {
        let out = run(&mut node, b.as_ref(), None);
        assert_eq!(out.command.torque_cmd_nm, 0.0);
        assert_eq!(out.command.valid, WheelCommand::VALID_TORQUE);
        assert_eq!(out.report.hold, Some(reason));
        assert_eq!(out.status.valid, 0, "no telemetry: momentum absent");
    }
}

#[test]
fn mode_state_without_regulation_holds() {
    let mut node = WheelNode::new(&config([0.0, 0.0, 1.0], 1.0)).unwrap();
    let b = bus();
    let mut modes = ModeState {
        valid: ModeState::VALID_MODES,
        flags: adcs_messages::mode_flags::FLAG_DETUMBLING,
        ..ModeState::default()
    };
    fn inputs<'a>(b: &'a AttitudeBus, m: &'a ModeState) -> WheelInputs<'a> {
        WheelInputs {
            attitude: Some(b),
            telemetry: None,
            modes: Some(m),
            registry: None,
        }
    }
    let out = node.step(1, &inputs(&b, &modes));
    assert_eq!(out.report.hold, Some(HoldReason::ModeNotRegulating));
    assert_eq!(out.command.torque_cmd_nm, 0.0);
    modes.flags = adcs_messages::mode_flags::FLAG_REGULATION;
    assert!(node.step(1, &inputs(&b, &modes)).command.torque_cmd_nm != 0.0);
}

#[test]
fn stuck_or_unpowered_wheel_is_reported_and_commands_zero() {
    let mut node = WheelNode::new(&config([0.0, 0.0, 1.0], 1.0)).unwrap();
    let b = bus();
    for (health, reason) in [
        (WheelHealth::Stuck, HoldReason::WheelStuck),
        (WheelHealth::Unpowered, HoldReason::WheelUnpowered),
    ] {
        let out = run(&mut node, Some(&b), Some(&telemetry(0.02, health)));
        assert_eq!(out.command.torque_cmd_nm, 0.0);
        assert_eq!(out.report.health, Some(health));
        assert_eq!(out.report.hold, Some(reason));
        assert_eq!(out.status.momentum_nms, 0.02);
    }
    let mut unknown = telemetry(0.0, WheelHealth::Ok);
    unknown.status = 9;
    let out = run(&mut node, Some(&b), Some(&unknown));
    assert_eq!(out.report.unknown_health_value, Some(9));
    let mut foreign = telemetry(0.0, WheelHealth::Stuck);
    foreign.wheel_id = 4;
    let out = run(&mut node, Some(&b), Some(&foreign));
    assert_eq!(out.report.foreign_telemetry_id, Some(4));
    assert!(
        out.report.hold.is_none(),
        "another wheel's status is ignored"
    );
    assert_eq!(out.status.valid, 0);
}

fn pyramid30() -> [[f64; 3]; 4] {
    let (s, c) = (0.5, 0.866_025_403_784_438_6);
    [[c, 0.0, s], [-c, 0.0, s], [0.0, c, s], [0.0, -c, s]]
}

/// Four independent nodes: with the dot law the delivered motor-on-wheel torque is
/// `diag(1.5, 1.5, 1) L` (eq. 137); with the registry law it is `L` (pseudo-inverse: `D P = I`).
#[test]
fn four_nodes_deliver_distorted_or_exact_torque() {
    let b = bus();
    let l = hand_torque();
    let registry: Vec<RegistryEntry> = pyramid30()
        .iter()
        .enumerate()
        .map(|(i, a)| (10 + i as u32, *a))
        .collect();
    for law in [
        DistributionLaw::Dot,
        DistributionLaw::Registry,
        DistributionLaw::PseudoInverse,
    ] {
        let mut delivered = Vector3::zeros();
        for (id, axis) in &registry {
            let mut cfg = config(*axis, 1.0);
            cfg.id = *id;
            cfg.distribution = law;
            cfg.design_assembly = registry.clone();
            let mut node = WheelNode::new(&cfg).unwrap();
            let out = node.step(
                1,
                &WheelInputs {
                    attitude: Some(&b),
                    telemetry: None,
                    modes: None,
                    registry: Some(&registry),
                },
            );
            assert_eq!(out.report.distribution_used, law);
            delivered += vec3(axis) * out.command.torque_cmd_nm;
        }
        let expected = match law {
            DistributionLaw::Dot => Vector3::new(1.5 * l.x, 1.5 * l.y, l.z),
            DistributionLaw::Registry | DistributionLaw::PseudoInverse => l,
            DistributionLaw::Blind => unreachable!(),
        };
        assert!(
            (delivered - expected).norm() <= HAND_REL_TOL * l.norm(),
            "{law:?}: {delivered} vs {expected}"
        );
    }
}

#[test]
fn registry_without_own_wheel_falls_back_to_dot() {
    let mut cfg = config(pyramid30()[0], 1.0);
    cfg.distribution = DistributionLaw::Registry;
    let mut node = WheelNode::new(&cfg).unwrap();
    let b = bus();
    let others: Vec<RegistryEntry> = vec![(20, [1.0, 0.0, 0.0]), (21, [0.0, 1.0, 0.0])];
    let out = node.step(
        1,
        &WheelInputs {
            attitude: Some(&b),
            telemetry: None,
            modes: None,
            registry: Some(&others),
        },
    );
    assert_eq!(out.report.distribution_used, DistributionLaw::Dot);
    assert!(matches!(
        out.report.registry_error,
        Some(ControlError::OwnWheelMissing { id: 3 })
    ));
    let expected = vec3(&pyramid30()[0]).dot(&hand_torque());
    assert!((out.command.torque_cmd_nm - expected).abs() <= HAND_REL_TOL * expected.abs());
}

#[test]
fn config_parses_from_toml_and_rejects_bad_values() {
    let text = r#"
        id = 2
        name = "rw-2"
        axis_b = [0.0, 0.866, 0.5]
        spin_inertia_kg_m2 = 8.6137e-5
        max_torque_nm = 7.59e-3
        max_momentum_nms = 83.9e-3
        distribution = "registry"
        momentum_management = { enabled = true }
    "#;
    let cfg: WheelConfig = toml::from_str(text).unwrap();
    assert_eq!(cfg.distribution, DistributionLaw::Registry);
    assert!(cfg.momentum_management.enabled);
    assert_eq!(cfg.momentum_management.gain_per_s, 1e-6);
    let node = WheelNode::new(&cfg).unwrap();
    assert!((node.axis_b().norm() - 1.0).abs() < 1e-15);
    let ann = node.announce(5, 6, AnnounceAction::Join);
    assert_eq!(ann.name_str().unwrap(), "rw-2");
    assert_eq!(ann.valid, WheelAnnounce::VALID_ANNOUNCE);

    let unknown = format!("{text}\nmax_speed_rpm = 9000\n");
    assert!(toml::from_str::<WheelConfig>(&unknown).is_err());

    let mut bad = cfg.clone();
    bad.axis_b = [0.0; 3];
    assert!(matches!(
        WheelNode::new(&bad),
        Err(FswError::InvalidVector {
            field: "wheel.axis_b",
            ..
        })
    ));
    let mut bad = cfg.clone();
    bad.max_torque_nm = -1.0;
    assert!(matches!(
        WheelNode::new(&bad),
        Err(FswError::Invalid {
            field: "wheel.max_torque_nm",
            ..
        })
    ));
    let mut bad = cfg;
    bad.name = "a-name-much-longer-than-24-bytes".into();
    assert!(matches!(WheelNode::new(&bad), Err(FswError::Name { .. })));
}

#[test]
fn pseudo_inverse_refuses_a_design_assembly_without_the_own_wheel() {
    let mut cfg = config(pyramid30()[0], 1.0);
    cfg.distribution = DistributionLaw::PseudoInverse;
    cfg.design_assembly = vec![(20, [1.0, 0.0, 0.0]), (21, [0.0, 1.0, 0.0])];
    let err = WheelNode::new(&cfg).unwrap_err().to_string();
    assert!(err.contains("wheel.design_assembly"), "{err}");
}

/// Four blind nodes on an isotropic rigid body (`J = 5 I`, so `ω × Jω = 0` and the body obeys
/// `J Δω = −D u Δt` exactly) under commands that excite every direction: each row converges to
/// its row of `Dᵀ(DDᵀ)⁻¹`, written out by hand for the 30° pyramid (`𝔻 = diag(1.5, 1.5, 1)`,
/// so `r_l = (w_x/1.5, w_y/1.5, w_z)`), and the delivered torque to the command.
#[test]
fn blind_nodes_adapt_to_the_pseudo_inverse_rows_without_knowing_each_other() {
    const J_ISO_KG_M2: f64 = 5.0;
    const STEPS: u64 = 3000;
    // Contraction (1 − μλ/3) per step with μ = 0.02, λ ∈ [1, 1.5]: after 3000 steps ~1e-8.
    const ROW_TOL: f64 = 1e-4;
    let axes = pyramid30();
    let mut nodes: Vec<WheelNode> = axes
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let mut cfg = config(*a, 1.0);
            cfg.id = 10 + i as u32;
            cfg.distribution = DistributionLaw::Blind;
            // No wheel momentum in this plant, so no gyroscopic term to gate against.
            cfg.blind_max_rate_rad_s = 1e3;
            WheelNode::new(&cfg).unwrap()
        })
        .collect();
    let mut omega = Vector3::zeros();
    let q_des = [0.0, 0.0, 0.0, 1.0];
    let mut last_err = f64::NAN;
    for k in 1..=STEPS {
        let kf = k as f64;
        let axis = [(kf * 1.3).sin(), (kf * 0.7).cos(), (kf * 2.9).sin()];
        let mut b = bus();
        b.step = k;
        b.t_ns = k as i64 * 1_000_000_000;
        b.q_desired_bi = q_des;
        b.q_est_bi = axis_angle(axis, 0.05);
        b.omega_est_b_rad_s = arr3(&omega);
        b.omega_ref_b_rad_s = [0.0; 3];
        b.inertia_est_kg_m2 = [
            J_ISO_KG_M2,
            0.0,
            0.0,
            0.0,
            J_ISO_KG_M2,
            0.0,
            0.0,
            0.0,
            J_ISO_KG_M2,
        ];
        let mut delivered = Vector3::zeros();
        let mut l = Vector3::zeros();
        for (node, a) in nodes.iter_mut().zip(&axes) {
            let out = node.step(
                k,
                &WheelInputs {
                    attitude: Some(&b),
                    telemetry: None,
                    modes: None,
                    registry: None,
                },
            );
            assert_eq!(out.report.distribution_used, DistributionLaw::Blind);
            assert!(!out.report.torque_saturated);
            delivered += vec3(a) * out.command.torque_cmd_nm;
            l = out.report.control_torque_nm;
        }
        last_err = (delivered - l).norm() / l.norm();
        // The body feels −D u.
        omega -= delivered / J_ISO_KG_M2;
    }
    assert!(last_err < ROW_TOL, "relative torque error {last_err}");
    for (node, a) in nodes.iter().zip(&axes) {
        let expected = Vector3::new(a[0] / 1.5, a[1] / 1.5, a[2]);
        let row = node.blind_row().unwrap();
        assert!((row - expected).norm() < ROW_TOL, "{row} vs {expected}");
    }
}

/// Eq. 146 by hand as [`hand_torque`], for another diagonal inertia and gain set.
fn hand_torque_with(j_diag: [f64; 3], omega_n: f64, zeta: f64) -> Vector3<f64> {
    let dq = axis_angle(DQ_AXIS, DQ_ANGLE_RAD);
    let v = Vector3::new(dq[0], dq[1], dq[2]);
    let w_local = vec3(&OMEGA_EST) - vec3(&OMEGA_REF);
    Vector3::from_fn(|i, _| {
        let kp = 2.0 * j_diag[i] * omega_n * omega_n;
        let kd = 2.0 * j_diag[i] * zeta * omega_n;
        kp * v[i] + kd * (1.0 + v.norm_squared()) * w_local[i]
    })
}

/// The node remembers its gains between steps: a new inertia estimate, `ω_n` or `ζ` on the bus
/// takes effect at once, a refused inertia holds, and a valid one afterwards regulates again.
#[test]
fn gains_follow_every_change_of_the_bus_inertia_and_gain_set() {
    let axis = [0.866_025_403_784_438_6, 0.0, 0.5];
    let mut node = WheelNode::new(&config(axis, 1.0)).unwrap();
    let tm = telemetry(0.0, WheelHealth::Ok);
    let w = vec3(&axis).normalize();
    let deployed = [2.5, 6.1, 5.0];
    let cases = [
        (J_DIAG_KG_M2, OMEGA_N_RAD_S, ZETA),
        (J_DIAG_KG_M2, OMEGA_N_RAD_S, ZETA),
        (deployed, OMEGA_N_RAD_S, ZETA),
        (deployed, 0.01, ZETA),
        (deployed, 0.01, 3.0),
        (J_DIAG_KG_M2, OMEGA_N_RAD_S, ZETA),
    ];
    for (k, (j_diag, wn, zeta)) in cases.into_iter().enumerate() {
        let mut b = bus();
        b.inertia_est_kg_m2 = [0.0; 9];
        (0..3).for_each(|i| b.inertia_est_kg_m2[4 * i] = j_diag[i]);
        b.omega_n_rad_s = wn;
        b.zeta = zeta;
        let out = run(&mut node, Some(&b), Some(&tm));
        let expected = w.dot(&hand_torque_with(j_diag, wn, zeta));
        assert!(
            (out.command.torque_cmd_nm - expected).abs() <= HAND_REL_TOL * expected.abs(),
            "case {k}: {} vs {expected}",
            out.command.torque_cmd_nm
        );
        // A refused (indefinite) inertia in between: hold, remember nothing.
        let mut bad = b;
        bad.inertia_est_kg_m2[8] = -1.0;
        let out = run(&mut node, Some(&bad), Some(&tm));
        assert_eq!(
            out.report.hold,
            Some(HoldReason::BadAttitudeData),
            "case {k}"
        );
        assert_eq!(out.command.torque_cmd_nm, 0.0);
    }
}

/// `bus_control_torque` (the C ABI's law) is the node's `L` bit for bit, on steps where the
/// node's cached gains are reused and where they change, and refuses what the node refuses.
#[test]
fn bus_control_torque_is_the_nodes_torque_bit_for_bit() {
    let mut node = WheelNode::new(&config([0.0, 0.6, 0.8], 1.0)).unwrap();
    let mut b = bus();
    for k in 0..4u32 {
        b.step = u64::from(k);
        b.omega_est_b_rad_s[0] += 1.0e-4 * f64::from(k);
        if k == 2 {
            b.zeta = 0.7;
        }
        let out = node.step(
            b.step,
            &WheelInputs {
                attitude: Some(&b),
                ..Default::default()
            },
        );
        let l = bus_control_torque(&b).unwrap();
        assert_eq!(out.report.hold, None);
        for (a, b) in l.iter().zip(out.report.control_torque_nm.iter()) {
            assert_eq!(a.to_bits(), b.to_bits(), "step {k}");
        }
    }
    b.inertia_est_kg_m2 = [0.0; 9];
    assert!(bus_control_torque(&b).is_none());
    let mut nan = bus();
    nan.omega_ref_b_rad_s[1] = f64::NAN;
    assert!(bus_control_torque(&nan).is_none());
}
