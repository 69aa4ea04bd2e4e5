//! The machines against the thesis' printed guards (figs 74, 76, 78, eq. 180–181), driven by
//! hand-built bus messages.

use super::*;
use adcs_environment::sun_gci;

const START: &str = "2019-07-10T22:15:00Z";
const STEP_NS: i64 = 1_000_000_000;
const J: [f64; 9] = [1.0, 0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0, 5.0];

/// Sensor frame at `t_ns`: in daylight (`dark = false`) or in the Earth's shadow, with a battery
/// level and the availability bits.
fn frame(t_ns: i64, dark: bool, battery: f64, status: u32) -> SensorFrame {
    let start = parse_utc(START).unwrap();
    let sun = sun_gci(&epoch_at(&start, SimTime::from_nanos(t_ns))).unit_gci;
    let r = if dark { -sun * 6.9e6 } else { sun * 6.9e6 };
    SensorFrame {
        t_ns,
        r_gci_m: [r.x, r.y, r.z],
        v_gci_m_s: [0.0, 7.6e3, 0.0],
        battery_level: battery,
        status,
        valid: SensorFrame::VALID_ORBIT | SensorFrame::VALID_POWER | SensorFrame::VALID_STATUS,
        ..SensorFrame::default()
    }
}

/// Attitude bus with a body rate about x (momentum `J_x ω` in the local frame) and ε.
fn bus(t_ns: i64, omega_x_rad_s: f64, epsilon: f64) -> AttitudeBus {
    AttitudeBus {
        t_ns,
        omega_est_b_rad_s: [omega_x_rad_s, 0.0, 0.0],
        inertia_est_kg_m2: J,
        epsilon,
        valid: AttitudeBus::VALID_ESTIMATE
            | AttitudeBus::VALID_REFERENCE
            | AttitudeBus::VALID_GAINS,
        ..AttitudeBus::default()
    }
}

const ALL_STOWED: u32 = SensorFrame::STATUS_GYRO_COARSE
    | SensorFrame::STATUS_GYRO_PRECISE
    | SensorFrame::STATUS_SUN_SENSOR
    | SensorFrame::STATUS_MAG_INNER
    | SensorFrame::STATUS_STAR_TRACKER
    | SensorFrame::STATUS_MAGNETORQUERS;
const ALL_DEPLOYED: u32 = ALL_STOWED
    | SensorFrame::STATUS_MAG_OUTER
    | SensorFrame::STATUS_OUTER_MAG_DEPLOYED
    | SensorFrame::STATUS_SOLAR_PANELS_DEPLOYED;

struct Rig {
    m: Machines,
    k: u64,
}

impl Rig {
    fn new(c: &MachinesConfig) -> Self {
        Self {
            m: Machines::new(c, START).unwrap(),
            k: 0,
        }
    }
    fn step(&mut self, s: &SensorFrame, a: &AttitudeBus) -> ModeState {
        let out = self.m.step(
            self.k,
            s.t_ns,
            &ModesInputs {
                attitude: Some(a),
                sensors: Some(s),
            },
        );
        self.k += 1;
        out
    }
    fn t(&self) -> i64 {
        self.k as i64 * STEP_NS
    }
    /// Runs `n` steps with the same conditions; returns the last state.
    fn run(
        &mut self,
        n: u64,
        dark: bool,
        battery: f64,
        status: u32,
        w: f64,
        eps: f64,
    ) -> ModeState {
        let mut last = ModeState::default();
        for _ in 0..n {
            let t = self.t();
            last = self.step(&frame(t, dark, battery, status), &bus(t, w, eps));
        }
        last
    }
}

fn has(m: &ModeState, flag: u32) -> bool {
    m.flags & flag != 0
}

#[test]
fn the_main_machine_detumbles_deploys_and_becomes_ready() {
    let c = MachinesConfig::default();
    let mut r = Rig::new(&c);
    // H = 1 kg m² × 0.3 rad/s = 0.3 N m s > h_detumble: detumbling, torquers on.
    let m = r.run(5, false, 0.9, ALL_STOWED, 0.3, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 10);
    assert!(has(&m, FLAG_DETUMBLING) && has(&m, FLAG_MAGNETORQUERS));
    assert!(
        !has(&m, FLAG_STAR_TRACKER),
        "fig. 74: never while detumbling"
    );
    // H = 0.04 < 0.05: a20 only after the 60 s dwell.
    let m = r.run(59, false, 0.9, ALL_STOWED, 0.04, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 10);
    let m = r.run(2, false, 0.9, ALL_STOWED, 0.04, 1.0);
    assert_eq!(m.sub_states[idx::MAIN] / 10, 2, "{m:?}");
    // H = 0.01 < 0.02: deploy requests (a30) after the dwell, with regulation on (ε low).
    let m = r.run(70, false, 0.9, ALL_STOWED, 0.01, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 31);
    assert!(has(&m, FLAG_SOLAR_PANELS) && has(&m, FLAG_OUTER_MAG_DEPLOY));
    assert!(has(&m, FLAG_REGULATION) && !has(&m, FLAG_READY));
    // Deployment confirmed: a41, ready, the outer magnetometer replaces the inner one (fig. 78).
    let m = r.run(3, false, 0.9, ALL_DEPLOYED, 0.01, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 41);
    assert!(has(&m, FLAG_READY) && !has(&m, FLAG_SOLAR_PANELS));
    assert!(has(&m, FLAG_OUTER_MAG) && !has(&m, FLAG_INNER_MAG));
    // Too much momentum: back to detumbling (fig. 69).
    let m = r.run(1, false, 0.9, ALL_DEPLOYED, 0.3, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 10);
    // Every transition was counted and marked at its step.
    assert!(m.transitions >= 6 && m.fired & 1 != 0);
}

#[test]
fn epsilon_gates_regulation_with_hysteresis() {
    // Eq. 180 gating (figs 70–72): off above 10, back on below 5, unchanged in between.
    let c = MachinesConfig::default();
    let mut r = Rig::new(&c);
    r.run(5, false, 0.9, ALL_DEPLOYED, 0.3, 1.0);
    let m = r.run(70, false, 0.9, ALL_DEPLOYED, 0.01, 1.0);
    assert!(has(&m, FLAG_REGULATION));
    let m = r.run(1, false, 0.9, ALL_DEPLOYED, 0.01, 7.0);
    assert!(has(&m, FLAG_REGULATION), "7 is inside the hysteresis band");
    let m = r.run(1, false, 0.9, ALL_DEPLOYED, 0.01, 11.0);
    assert!(!has(&m, FLAG_REGULATION));
    let m = r.run(1, false, 0.9, ALL_DEPLOYED, 0.01, 7.0);
    assert!(!has(&m, FLAG_REGULATION));
    let m = r.run(1, false, 0.9, ALL_DEPLOYED, 0.01, 4.0);
    assert!(has(&m, FLAG_REGULATION));
    // Low battery (< 0.1): survival (a42) sheds the platform but keeps the wheels pointing
    // the cells (ours; the thesis turns them off); survival ends at 0.2.
    let m = r.run(1, false, 0.05, ALL_DEPLOYED, 0.01, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 42);
    assert!(has(&m, FLAG_SURVIVAL) && has(&m, FLAG_REGULATION) && has(&m, FLAG_WHEELS));
    let m = r.run(1, false, 0.15, ALL_DEPLOYED, 0.01, 1.0);
    assert!(has(&m, FLAG_SURVIVAL), "hysteresis: 0.15 is not enough");
    let m = r.run(2, false, 0.25, ALL_DEPLOYED, 0.01, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 41);
    assert!(!has(&m, FLAG_SURVIVAL) && has(&m, FLAG_REGULATION) && has(&m, FLAG_WHEELS));
}

#[test]
fn magnetometer_choice_follows_the_conditions_of_fig_78() {
    let c = MachinesConfig::default();
    let mut r = Rig::new(&c);
    let chosen = |m: &ModeState| (has(m, FLAG_INNER_MAG), has(m, FLAG_OUTER_MAG));
    // Stowed: (1) holds, the inner one.
    let m = r.run(3, false, 0.9, ALL_STOWED, 0.3, 1.0);
    assert_eq!(chosen(&m), (true, false));
    // Deployed and healthy: (2), the outer one.
    let m = r.run(2, false, 0.9, ALL_DEPLOYED, 0.3, 1.0);
    assert_eq!(chosen(&m), (false, true));
    // Outer failed: (1) again.
    let m = r.run(
        2,
        false,
        0.9,
        ALL_DEPLOYED & !SensorFrame::STATUS_MAG_OUTER,
        0.3,
        1.0,
    );
    assert_eq!(chosen(&m), (true, false));
    // Inner failed, outer not deployed (so unavailable): (3), none.
    let none = ALL_STOWED & !SensorFrame::STATUS_MAG_INNER;
    let m = r.run(2, false, 0.9, none, 0.3, 1.0);
    assert_eq!(chosen(&m), (false, false));
    // Battery below 0.1 while detumbling: survival (a12) keeps the magnetometer of (2).
    let m = r.run(2, false, 0.05, ALL_DEPLOYED, 0.3, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 12);
    assert_eq!(chosen(&m), (false, true));
    // Detumbled on the low battery (a22 after the dwell, then a32 and a42 at once since H is
    // also below h_deploy and the panels are out): survival keeps the 10 mW magnetometer.
    let m = r.run(63, false, 0.05, ALL_DEPLOYED, 0.01, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 42);
    assert_eq!(chosen(&m), (false, true));
}

/// The survival loads: what every survival state keeps (coarse gyro, sun sensor in daylight)
/// and sheds (star tracker, precise gyro, the platform's load).
fn survival_kept(m: &ModeState) -> bool {
    has(m, FLAG_SURVIVAL)
        && has(m, FLAG_COARSE_GYRO)
        && has(m, FLAG_SUN_SENSOR)
        && !has(m, FLAG_STAR_TRACKER)
        && !has(m, FLAG_PRECISE_GYRO)
}

#[test]
fn survival_keeps_detumbling_on_a_low_battery_and_ends_at_the_high_threshold() {
    let c = MachinesConfig::default();
    let mut r = Rig::new(&c);
    // Tumbling stowed (H = 0.3 N m s) on a good battery: a10, wheels powered, no survival.
    let m = r.run(5, false, 0.9, ALL_STOWED, 0.3, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 10);
    assert!(has(&m, FLAG_WHEELS) && !has(&m, FLAG_SURVIVAL));
    // battery_level < battery_low: a10 → a12 at the next step; loads shed, but the
    // magnetometer and the torquer loop stay on and the detumbling goes on.
    let m = r.run(1, false, 0.09, ALL_STOWED, 0.3, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 12);
    assert!(survival_kept(&m), "{m:?}");
    // Detumbling: the wheels have nothing to do and are unpowered.
    assert!(!has(&m, FLAG_WHEELS) && !has(&m, FLAG_REGULATION));
    assert!(has(&m, FLAG_DETUMBLING) && has(&m, FLAG_MAGNETORQUERS));
    assert!(has(&m, FLAG_INNER_MAG));
    assert_eq!(m.sub_states[idx::MAGNETIC], 20);
    // Hysteresis: 0.1 ≤ level < 0.2 stays in survival (the thesis' 0.1 / 0.2).
    let m = r.run(10, false, 0.15, ALL_STOWED, 0.3, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 12);
    assert!(survival_kept(&m));
    // An empty battery is no dead end either: still detumbling.
    let m = r.run(10, false, 0.0, ALL_STOWED, 0.3, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 12);
    assert!(has(&m, FLAG_DETUMBLING) && has(&m, FLAG_MAGNETORQUERS));
    // battery_level ≥ battery_high: back to a10, wheels powered, survival over.
    let m = r.run(1, false, 0.2, ALL_STOWED, 0.3, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 10);
    assert!(!has(&m, FLAG_SURVIVAL) && has(&m, FLAG_WHEELS) && has(&m, FLAG_DETUMBLING));
}

#[test]
fn survival_detumbles_to_a22_with_one_dwell_and_a_tumble_from_a42_returns_to_a12() {
    let c = MachinesConfig::default();
    let mut r = Rig::new(&c);
    r.run(5, false, 0.9, ALL_STOWED, 0.3, 1.0);
    // H = 0.04 < h_regulation from step 5; half the dwell in a10, then the battery drops: a12.
    let m = r.run(30, false, 0.9, ALL_STOWED, 0.04, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 10);
    let m = r.run(1, false, 0.05, ALL_STOWED, 0.04, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 12);
    // The dwell started in a10 goes on in a12 (a change of power, not of parent state): the
    // 60 s are up at step 65, and a12 → a22 fires there, not 60 s after entering a12.
    let m = r.run(28, false, 0.05, ALL_STOWED, 0.04, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 12, "step {}", r.k - 1);
    let m = r.run(2, false, 0.05, ALL_STOWED, 0.04, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 22, "step {}", r.k - 1);
    // Detumbled on a low battery: the torquer loop is shed (fig. 77's 0.1, f20 → f10), the
    // magnetometer stays, and the wheels regulate again to point the cells.
    let m = r.run(2, false, 0.05, ALL_STOWED, 0.04, 1.0);
    assert!(survival_kept(&m) && !has(&m, FLAG_MAGNETORQUERS) && !has(&m, FLAG_DETUMBLING));
    assert_eq!(m.sub_states[idx::MAGNETIC], 10);
    assert!(has(&m, FLAG_INNER_MAG) && has(&m, FLAG_WHEELS) && has(&m, FLAG_REGULATION));
    // Deployed and ready (a42 after the dwell below h_deploy, panels out), still low.
    let m = r.run(62, false, 0.05, ALL_STOWED, 0.01, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 32);
    assert!(has(&m, FLAG_SOLAR_PANELS) && has(&m, FLAG_SURVIVAL));
    let m = r.run(1, false, 0.05, ALL_DEPLOYED, 0.01, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 42);
    // A tumble (H > h_detumble): a10, then a12 since the battery is low, and the torquers
    // come back on: detumbling resumes.
    let m = r.run(1, false, 0.05, ALL_DEPLOYED, 0.3, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 10);
    let m = r.run(3, false, 0.05, ALL_DEPLOYED, 0.3, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 12);
    assert!(has(&m, FLAG_DETUMBLING) && has(&m, FLAG_MAGNETORQUERS) && has(&m, FLAG_OUTER_MAG));
    // Recharged: a10 without survival.
    let m = r.run(1, false, 0.25, ALL_DEPLOYED, 0.3, 1.0);
    assert_eq!(m.sub_states[idx::MAIN], 10);
    assert!(!has(&m, FLAG_SURVIVAL));
}

#[test]
fn sun_sensor_and_precise_gyro_follow_the_eclipse_and_the_star_tracker_times_out() {
    let c = MachinesConfig::default();
    let mut r = Rig::new(&c);
    r.run(5, false, 0.9, ALL_DEPLOYED, 0.3, 1.0);
    // Regulating (not detumbling), day: sun sensor on, precise gyro off (fig. 75–76).
    let m = r.run(70, false, 0.9, ALL_DEPLOYED, 0.01, 1.0);
    assert!(has(&m, FLAG_SUN_SENSOR) && !has(&m, FLAG_PRECISE_GYRO));
    assert!(!has(&m, FLAG_STAR_TRACKER), "ε = 1 < 5 and no mission");
    // Night: sun sensor off (eclipse_status), precise gyro on (pre_eclipse_status).
    let m = r.run(2, true, 0.9, ALL_DEPLOYED, 0.01, 1.0);
    assert!(!has(&m, FLAG_SUN_SENSOR) && has(&m, FLAG_PRECISE_GYRO));
    assert!(has(&m, FLAG_ECLIPSE) && has(&m, FLAG_PRE_ECLIPSE));
    // Precise gyro failed: off, whatever the night; the coarse gyro stays.
    let m = r.run(
        1,
        true,
        0.9,
        ALL_DEPLOYED & !SensorFrame::STATUS_GYRO_PRECISE,
        0.01,
        1.0,
    );
    assert!(!has(&m, FLAG_PRECISE_GYRO) && has(&m, FLAG_COARSE_GYRO));
    // ε high: the star tracker comes on, and goes off after 200 s without a mission (fig. 74)
    // even though ε stays high... then on again at the next step, the guard being true.
    let m = r.run(1, false, 0.9, ALL_DEPLOYED, 0.01, 6.0);
    let on_step = r.k - 1;
    assert!(has(&m, FLAG_STAR_TRACKER));
    let m = r.run(199, false, 0.9, ALL_DEPLOYED, 0.01, 6.0);
    assert!(has(&m, FLAG_STAR_TRACKER));
    let m = r.run(1, false, 0.9, ALL_DEPLOYED, 0.01, 6.0);
    assert!(
        !has(&m, FLAG_STAR_TRACKER),
        "off {} s after on",
        r.k - 1 - on_step
    );
    // Battery below 0.2: the star tracker may not come on.
    let m = r.run(3, false, 0.15, ALL_DEPLOYED, 0.01, 6.0);
    assert!(!has(&m, FLAG_STAR_TRACKER));
}

#[test]
fn the_mission_machine_rolls_for_the_scan_and_back() {
    // A pass 30 min after the start; eq. 181 gives delta_t; sensors at 15 min, roll at 7 min,
    // ready after the 240 s manoeuvre, scan of 60 s centred on JD_mission, roll back 240 s.
    let c = MachinesConfig {
        sar: vec![SarPass {
            utc: "2019-07-10T22:45:00Z".into(),
            scan_duration_s: 60.0,
        }],
        ..MachinesConfig::default()
    };
    let mut r = Rig::new(&c);
    r.run(5, false, 0.9, ALL_DEPLOYED, 0.3, 1.0);
    r.run(70, false, 0.9, ALL_DEPLOYED, 0.01, 1.0);
    let mut entered = [None::<u64>; 7];
    let mut roll_during_scan = Vec::new();
    while r.k < 3600 {
        let m = r.run(1, false, 0.9, ALL_DEPLOYED, 0.01, 1.0);
        let b = m.sub_states[idx::MISSION] as usize / 10;
        if entered[b].is_none() {
            entered[b] = Some(r.k - 1);
        }
        if has(&m, FLAG_SAR_STATUS) {
            roll_during_scan.push(m.attitude_command_rad[0]);
            assert!(
                !has(&m, FLAG_DYNAMIC_CONTROL),
                "§11: dynamic control off during SAR"
            );
            assert!(
                !has(&m, FLAG_DESATURATION),
                "fig. 79: no desaturation in a mission"
            );
        }
    }
    // Hand values from the pass time (1800 s after the start): Δt = 15 min at 900 s, 7 min at
    // 1380 s, ready 240 s later, scan from 1770 s to 1830 s, roll back at 1831 s, stand-by 240 s
    // after.
    assert_eq!(entered[2], Some(900));
    assert_eq!(entered[3], Some(1380));
    assert_eq!(entered[4], Some(1620));
    assert_eq!(entered[5], Some(1770));
    assert_eq!(entered[6], Some(1831));
    assert_eq!(roll_during_scan.len(), 61);
    assert!(
        roll_during_scan
            .iter()
            .all(|r| (r - 30f64.to_radians()).abs() < 1e-15)
    );
    let m = r.run(1, false, 0.9, ALL_DEPLOYED, 0.01, 1.0);
    assert_eq!(m.sub_states[idx::MISSION], 10);
    assert_eq!(m.attitude_command_rad, [0.0; 3]);
}

#[test]
fn dynamic_control_in_scan_keeps_the_dynamic_gains_through_the_scan_only() {
    // The pass of the test above, with `[modes] dynamic_control_in_scan = true`: the flag is
    // then raised in every state of the mission (b20–b60, the scan included) and nowhere else.
    let c = MachinesConfig {
        sar: vec![SarPass {
            utc: "2019-07-10T22:45:00Z".into(),
            scan_duration_s: 60.0,
        }],
        dynamic_control_in_scan: true,
        ..MachinesConfig::default()
    };
    let mut r = Rig::new(&c);
    r.run(5, false, 0.9, ALL_DEPLOYED, 0.3, 1.0);
    r.run(70, false, 0.9, ALL_DEPLOYED, 0.01, 1.0);
    let mut scan_steps = 0;
    while r.k < 3600 {
        let m = r.run(1, false, 0.9, ALL_DEPLOYED, 0.01, 1.0);
        let b = m.sub_states[idx::MISSION];
        assert_eq!(
            has(&m, FLAG_DYNAMIC_CONTROL),
            (20..=60).contains(&b),
            "step {}: b{b}",
            r.k - 1
        );
        if b == 50 {
            scan_steps += 1;
        }
    }
    assert_eq!(scan_steps, 61);
}

#[test]
fn bad_thresholds_are_refused_by_name() {
    let c = MachinesConfig {
        h_regulation_nms: 0.5,
        ..MachinesConfig::default()
    };
    let e = Machines::new(&c, START).unwrap_err().to_string();
    assert!(e.contains("modes.h_detumble_nms"), "{e}");
    let c = MachinesConfig {
        sar: vec![SarPass {
            utc: "yesterday".into(),
            scan_duration_s: 60.0,
        }],
        ..MachinesConfig::default()
    };
    let e = Machines::new(&c, START).unwrap_err().to_string();
    assert!(e.contains("modes.sar.utc"), "{e}");
}

/// The report names the main machine's states from the message crate's table
/// (`adcs_messages::main_mode`): every state this machine can be in has a name there.
#[test]
fn every_state_of_the_main_machine_has_its_thesis_name() {
    for r in MAIN.rows {
        for code in [r.from, r.to] {
            let name = adcs_messages::main_mode::name(code);
            assert!(
                name.len() > format!("a{code}").len() && !name.ends_with('?'),
                "state {code}: {name}"
            );
        }
    }
    // The minimal mode manager's states too.
    use crate::modes::MainMode;
    for mode in [MainMode::Standby, MainMode::Detumble, MainMode::Pointing] {
        let code = u32::from(mode);
        assert_ne!(adcs_messages::main_mode::name(code), format!("a{code}"));
    }
}
