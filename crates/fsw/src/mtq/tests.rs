//! Magnetorquer node: duty-cycle phasing by hand, the desaturation dipole against eq. 172 written
//! out, and the sign of the resulting torque (it must oppose the wheels' momentum).

use super::*;

const S: i64 = 1_000_000_000;

fn config() -> MtqConfig {
    toml::from_str("detumble = { law = \"bdot\", k_nms = 8.4e-3 }").unwrap()
}

fn modes(flags: u32) -> ModeState {
    ModeState {
        flags,
        valid: ModeState::VALID_MODES,
        ..ModeState::default()
    }
}

fn frame(b_t: [f64; 3]) -> SensorFrame {
    SensorFrame {
        mag_inner_t: b_t,
        r_gci_m: [6_878_137.0, 0.0, 0.0],
        v_gci_m_s: [0.0, 0.0, 7_612.6],
        valid: SensorFrame::VALID_MAG_INNER | SensorFrame::VALID_ORBIT,
        ..SensorFrame::default()
    }
}

#[test]
fn duty_cycle_measures_then_actuates_then_dithers() {
    let mut node = MtqNode::new(&config()).unwrap();
    let m = modes(FLAG_DETUMBLING);
    // The field turns between the two measure samples, so B-dot commands a dipole.
    let fields = [[2e-5, 0.0, 0.0], [2e-5, 1e-6, 0.0]];
    let mut out = Vec::new();
    for t in 0..10 {
        let f = frame(fields[usize::from(t % 5 == 1)]);
        out.push(node.step(
            t as u64,
            t * S,
            &MtqInputs {
                sensors: Some(&f),
                attitude: None,
                wheels: &[],
                modes: Some(&m),
            },
        ));
    }
    let phases: Vec<DutyPhase> = out.iter().map(|o| o.report.phase).collect();
    use DutyPhase::*;
    assert_eq!(
        phases,
        [
            Measure, Measure, Actuate, Actuate, Dither, Measure, Measure, Actuate, Actuate, Dither
        ]
    );
    for (i, o) in out.iter().enumerate() {
        let m = vec3(&o.command.dipole_am2);
        assert_eq!(o.command.valid, DipoleCommand::VALID_DIPOLE);
        match o.report.phase {
            Measure => assert!(m == Vector3::zeros() && o.command.active == 0, "{i}"),
            Actuate => assert!(m != Vector3::zeros() && o.command.active == 1, "{i}"),
            Dither => assert!(m == Vector3::zeros() && o.command.active == 1, "{i}"),
        }
    }
    // Held over the actuation window.
    assert_eq!(out[2].command.dipole_am2, out[3].command.dipole_am2);
    // B-dot by hand (eq. 166 on the unit field, Δt = 1 s): m = −(k/‖B₁‖)(b₁ − b₀).
    let b0 = Vector3::new(2e-5, 0.0, 0.0);
    let b1 = Vector3::new(2e-5, 1e-6, 0.0);
    let m = -(b1.normalize() - b0.normalize()) * (8.4e-3 / b1.norm());
    let m = DipoleLimits::infante().saturate(&m);
    assert!((vec3(&out[2].command.dipole_am2) - m).norm() <= 1e-12 * m.norm());
}

#[test]
fn desaturation_torque_opposes_the_wheel_momentum() {
    let mut node = MtqNode::new(&config()).unwrap();
    let m = modes(FLAG_REGULATION_FOR_TEST | FLAG_DESATURATION);
    let b = [1.0e-5, -2.0e-5, 3.0e-5];
    let f = frame(b);
    let wheels = [
        WheelStatus {
            wheel_id: 2,
            valid: WheelStatus::VALID_MOMENTUM,
            momentum_nms: 0.02,
            axis_b: [0.0, 1.0, 0.0],
            ..WheelStatus::default()
        },
        WheelStatus {
            wheel_id: 1,
            valid: WheelStatus::VALID_MOMENTUM,
            momentum_nms: 0.03,
            axis_b: [1.0, 0.0, 0.0],
            ..WheelStatus::default()
        },
        WheelStatus {
            wheel_id: 5,
            valid: 0,
            momentum_nms: 9.0,
            axis_b: [0.0, 0.0, 1.0],
            ..WheelStatus::default()
        },
    ];
    let mut last = None;
    for t in 0..3 {
        last = Some(node.step(
            t as u64,
            t * S,
            &MtqInputs {
                sensors: Some(&f),
                attitude: None,
                wheels: &wheels,
                modes: Some(&m),
            },
        ));
    }
    let out = last.unwrap();
    assert_eq!(out.report.activity, MtqActivity::Desaturate);
    // H^w = 0.03 x + 0.02 y (the invalid report is ignored).
    let h = Vector3::new(0.03, 0.02, 0.0);
    assert_eq!(out.report.h_wheels_b_nms, Some(h));
    // k' = ω₀ (1 + sin i) for the polar orbit of the frame: ω₀ = |r × v|/r², i = 90°.
    let k = 7_612.6 / 6_878_137.0 * 2.0;
    let bv = vec3(&b);
    let expected = DipoleLimits::infante().saturate(&(h.cross(&bv) * (k / bv.norm_squared())));
    let got = vec3(&out.command.dipole_am2);
    assert!(
        (got - expected).norm() <= 1e-12 * expected.norm(),
        "{got} vs {expected}"
    );
    // The torque on the body, m × B, removes momentum: (m × B) · H < 0.
    assert!(got.cross(&bv).dot(&h) < 0.0);
}

/// Any flag that is neither detumbling nor desaturation (the node ignores it).
const FLAG_REGULATION_FOR_TEST: u32 = crate::modes::FLAG_REGULATION;

#[test]
fn idle_without_modes_and_errors_without_field() {
    let mut node = MtqNode::new(&config()).unwrap();
    let f = SensorFrame::default();
    for t in 0..5 {
        let out = node.step(
            t as u64,
            t * S,
            &MtqInputs {
                sensors: Some(&f),
                ..MtqInputs::default()
            },
        );
        assert_eq!(out.command.dipole_am2, [0.0; 3]);
        assert_eq!(out.command.active, 0);
        assert_eq!(out.report.activity, MtqActivity::Idle);
    }
    let m = modes(FLAG_DETUMBLING);
    let out = (0..3)
        .map(|t| {
            node.step(
                t as u64,
                (10 + t) * S,
                &MtqInputs {
                    sensors: Some(&f),
                    modes: Some(&m),
                    ..MtqInputs::default()
                },
            )
        })
        .last()
        .unwrap();
    assert_eq!(out.report.phase, DutyPhase::Actuate);
    assert!(matches!(
        out.report.error,
        Some(ControlError::MissingInput { .. })
    ));
    assert_eq!(out.command.active, 0);
}

#[test]
fn config_rejects_unknown_fields_and_bad_values() {
    assert!(
        toml::from_str::<MtqConfig>("detumble = { law = \"bdot\", k_nms = 1.0, gain = 2 }")
            .is_err()
    );
    let mut c = config();
    c.max_dipole_am2[2] = 0.0;
    assert!(matches!(
        MtqNode::new(&c),
        Err(FswError::Invalid {
            field: "mtq.max_dipole_am2",
            ..
        })
    ));
    let mut c = config();
    c.duty_cycle.magnetometer_s = 0.0;
    c.duty_cycle.torquer_s = 0.0;
    c.duty_cycle.dither_s = 0.0;
    assert!(MtqNode::new(&c).is_err());
    let dup = [WheelStatus::default(), WheelStatus::default()];
    assert!(wheel_momentum_b(&dup).is_err());
}
