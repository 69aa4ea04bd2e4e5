//! The eight parallel state machines of thesis chapter 11 (figs 69–79, tables 9–11), written as
//! data: each machine is a table of rows `from --[guard]--> to`, guards are expressions over the
//! named variables of tables 10–11 ([`Var`]) and "time in state" timers ([`Cond::After`]), and
//! each machine's outputs are a table of `(states, flag)` pairs ([`OUTPUTS`]). A reader can hold
//! one table beside its figure.
//!
//! # Semantics
//! - Every machine starts in its stand-by state `0` and leaves it when `adcs_start` is set (the
//!   ADCS starts after ejection, §11; here from the first step).
//! - Each step, every machine in the order a, b, c, d, e, f, g, h takes at most one transition:
//!   the first row from its current state whose guard is true. All guards of a step read the
//!   same snapshot (the states of the previous step and this step's inputs), so the order of the
//!   machines never matters (Stateflow's parallel states run in a fixed order instead; with
//!   one-step snapshots the result does not depend on it).
//! - `After(timer)` is true once the machine has been in its current state for the timer's time.
//! - Every transition is counted ([`ModeState::transitions`]) and marked in
//!   [`ModeState::fired`] at the step it fired; the recorder keeps every `ModeState`.
//!
//! # The machines (state codes as the thesis labels them)
//! | idx | machine | figure | states |
//! |---|---|---|---|
//! | 0 | a: main attitude modes | 69 (parent), 70 (child) | 0 stand-by, 10 detumbling, 12 detumbling in survival (ours), 2x regulation possible, 3x deploying, 4x ready; child x = 0 regulation off (ε), 1 regulation on, 2 no power |
//! | 1 | b: mission handling | 73 | 0, 10 stand-by, 20 precise sensors, 30 manoeuvre, 40 SAR ready, 50 SAR scan, 60 roll back |
//! | 2 | c: star tracker | 74 | 0, 10 off, 20 on |
//! | 3 | d: precise gyro | 75 | 0, 10 off, 20 on |
//! | 4 | e: sun sensor | 76 | 0, 10 off, 20 on |
//! | 5 | f: magnetometers and magnetorquers | 77 | 0 off, 10 magnetometers, 20 magnetorquer loop |
//! | 6 | g: desaturation | 79 | 0, 10 off, 20 on |
//! | 7 | h: magnetometer choice | 78 | 0 none, 10 inner, 20 outer |
//!
//! The coarse gyro has no machine (§11: on after start until it fails or the battery is
//! critical), so its flag is a plain output.
//!
//! # Where the thesis is silent (the figures were images and are lost; our choices)
//! - The momentum thresholds of machine a (`H` in the local frame, `J_est (ω̂ − ω_ref)` from
//!   the attitude bus) and the dwell before a threshold counts, the ε thresholds, sensor_time,
//!   maneuver_time, t_min and the manoeuvre and roll-back durations are configuration
//!   ([`MachinesConfig`], defaults documented there; the mission scenario states its values).
//! - Battery hysteresis: a device or function that goes off below a threshold comes back only at
//!   `battery_high` (0.2): the guards of figs 74–79 use 0.1 and 0.2; "enough battery" to switch
//!   on is read as ≥ 0.2, so nothing chatters around 0.1.
//! - **Survival** (our extension, docs/DIFFERENCES.md and docs/power.md): below `battery_low` the
//!   "no power" children of fig. 70 (a22, a32, a42, and a12, ours, for detumbling) are the survival
//!   mode ([`SURVIVAL_STATES`], [`FLAG_SURVIVAL`]): the star tracker and the precise gyro are shed
//!   (their `battery_high` guards), desaturation too, and the platform is asked to shed to its
//!   survival load. Kept: the coarse gyro, the sun sensor and the magnetometers (≈ 0.1 W, the
//!   attitude estimate); while detumbling (a12) the magnetorquers at their normal duty (B-dot is
//!   what brings the wings out) with the wheels unpowered; once detumbled (a22–a42) the wheels
//!   regulating, since pointing the zenith cells is what charges the battery. Survival ends at
//!   `battery_high` (the thesis' 0.1 / 0.2 hysteresis). The thesis instead turns the actuators
//!   and attitude sensors off below 0.1 whatever the mode, which leaves a tumbling, stowed
//!   satellite with no way to recover.
//! - Fig. 76's caption prints the off-guard as `eclipse_status == false OR …`; a sun sensor that
//!   turns off in daylight contradicts the text ("used to power the sensor off during the night"),
//!   so the off-guard here is `eclipse_status == true OR …`.
//! - The `H_wheels > min` guard of fig. 79 is evaluated by the magnetorquer node, which alone
//!   receives every wheel's momentum (`min_momentum_nms` of its desaturation); machine g grants
//!   or withholds desaturation on the mission, battery and main state.
//! - Fig. 77's actuation and dither states (f20, f30) are one state here: the 2 s / 2 s / 1 s
//!   measure–actuate–dither cycle runs inside the magnetorquer node, phased on simulated time.
//! - The OBC is stood in for by the scenario: `JD_mission` of each SAR pass, and `sar_status`
//!   true from `scan_duration_s / 2` before to `scan_duration_s / 2` after `JD_mission` while
//!   the ADCS reports `sar_ready_flag`.
//! - `eclipse_status` and `pre_eclipse_status` are computed on board from the GPS position and
//!   the on-board Sun model with the margins of `adcs_environment::EclipseParams` (50 km and
//!   200 km), as §11 describes the OBC doing.
//! - Table 9's `inner_magnetorquer_flag` is read as `inner_magnetometer_flag` (a misprint: the
//!   satellite has one set of magnetorquers and two magnetometers).

use adcs_environment::time::epoch_at;
use adcs_environment::{EclipseParams, Epoch, SimTime, eclipse, parse_utc, sun_gci};
use adcs_messages::{AttitudeBus, ModeState, SensorFrame};
use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

use crate::error::{FswError, check_non_negative, check_positive};
use crate::{finite, inertia_from_bus, vec3};

use super::*;

/// A named variable of tables 10–11, evaluated once per step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Var {
    /// `adcs_start`.
    AdcsStart,
    /// Machine a is detumbling (a10, or a12 in survival): `detumbling_flag`.
    Detumbling,
    /// `H` has stayed below `h_regulation_nms` for `dwell_s`.
    HBelowRegulation,
    /// `H` has stayed below `h_deploy_nms` for `dwell_s`.
    HBelowDeploy,
    /// `H` is above `h_detumble_nms`.
    HAboveDetumble,
    /// `solar_panels_status`.
    PanelsDeployed,
    /// `battery_level >= battery_high`.
    BatteryHigh,
    /// `battery_level < battery_low`.
    BatteryBelowLow,
    /// `battery_level < battery_high`.
    BatteryBelowHigh,
    /// ε above `eps_regulation_off` (or no estimate).
    EpsHigh,
    /// ε below `eps_regulation_on` (and an estimate).
    EpsLow,
    /// ε above `eps_star_tracker_on` (or no estimate): accurate determination is needed.
    EpsStarTracker,
    /// `mission_mode` (machine b in 20–50).
    MissionMode,
    /// `ready_flag` (machine a in a4x).
    Ready,
    /// `t_min <= delta_t <= sensor_time` for the next SAR pass.
    SensorWindow,
    /// `delta_t <= maneuver_time`.
    ManeuverWindow,
    /// `sar_status` from the OBC.
    SarStatus,
    /// The pass's scan window is over (missed or done).
    MissionOver,
    /// `star_tracker_status`.
    StarTrackerStatus,
    /// `precise_gyro_status`.
    PreciseGyroStatus,
    /// `sun_sensor_status`.
    SunSensorStatus,
    /// `inner_magnetometer_status`.
    InnerMagStatus,
    /// `outer_magnetometer_status`.
    OuterMagStatus,
    /// `outer_mag_deploy_status`.
    OuterMagDeployed,
    /// `magnetorquer_status`.
    MagnetorquerStatus,
    /// `pre_eclipse_status`.
    PreEclipse,
    /// `eclipse_status`.
    Eclipse,
    /// `magnetometer_flag` (machine f in 10–20).
    MagnetometerFlag,
    /// Desaturation granted (machine g in 20).
    Desaturating,
    /// Machine a in a2x–a4x: regulation is possible.
    RegulationPossible,
}

/// A timer of [`Cond::After`], resolved from the configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timer {
    /// `star_tracker_min_on_s` (fig. 74: `after(200, sec)`).
    StarTrackerMinOn,
    /// `maneuver_s`: time allowed for the SAR roll.
    Maneuver,
    /// `roll_back_s`: time allowed to roll back after the scan.
    RollBack,
}

/// A guard expression.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cond {
    /// A variable.
    V(Var),
    /// Negation.
    Not(&'static Cond),
    /// Conjunction.
    All(&'static [Cond]),
    /// Disjunction.
    Any(&'static [Cond]),
    /// Time in the current state has reached the timer.
    After(Timer),
}

/// One row of a machine's table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Row {
    /// Source state.
    pub from: u32,
    /// Guard.
    pub guard: Cond,
    /// Target state.
    pub to: u32,
}

/// One machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Machine {
    /// Thesis label.
    pub name: &'static str,
    /// Thesis figure.
    pub figure: &'static str,
    /// Rows, tried in order.
    pub rows: &'static [Row],
}

const fn row(from: u32, guard: Cond, to: u32) -> Row {
    Row { from, guard, to }
}

use Cond::{All, Any, Not, V};
use Var::*;

const START: Cond = V(AdcsStart);

/// Machine a, figs 69 (parent: 10 detumbling → 20 → 30 deploy → 40 ready, back to 10 on large
/// momentum) and 70 (child inside 20/30/40: 0 regulation off while ε is too large, 1 regulation
/// on, 2 no power for regulation).
pub const MAIN: Machine = Machine {
    name: "a",
    figure: "69-70",
    rows: &[
        row(0, START, 10),
        // Survival (ours, docs/DIFFERENCES.md): detumbling on a low battery is a12, the child
        // "no power" of fig. 70 applied to a10; it keeps detumbling and comes back at
        // `battery_high`, or goes on to a22 once detumbled.
        row(10, V(BatteryBelowLow), 12),
        row(10, V(HBelowRegulation), 20),
        row(12, V(BatteryHigh), 10),
        row(12, V(HBelowRegulation), 22),
        // Parent rows (the child digit is kept).
        row(20, V(HAboveDetumble), 10),
        row(21, V(HAboveDetumble), 10),
        row(22, V(HAboveDetumble), 10),
        row(20, V(HBelowDeploy), 30),
        row(21, V(HBelowDeploy), 31),
        row(22, V(HBelowDeploy), 32),
        row(30, V(HAboveDetumble), 10),
        row(31, V(HAboveDetumble), 10),
        row(32, V(HAboveDetumble), 10),
        row(30, V(PanelsDeployed), 40),
        row(31, V(PanelsDeployed), 41),
        row(32, V(PanelsDeployed), 42),
        row(40, V(HAboveDetumble), 10),
        row(41, V(HAboveDetumble), 10),
        row(42, V(HAboveDetumble), 10),
        // Child rows of fig. 70 (eq. 180 gating and battery).
        row(20, V(BatteryBelowLow), 22),
        row(21, V(BatteryBelowLow), 22),
        row(22, V(BatteryHigh), 20),
        row(20, V(EpsLow), 21),
        row(21, V(EpsHigh), 20),
        row(30, V(BatteryBelowLow), 32),
        row(31, V(BatteryBelowLow), 32),
        row(32, V(BatteryHigh), 30),
        row(30, V(EpsLow), 31),
        row(31, V(EpsHigh), 30),
        row(40, V(BatteryBelowLow), 42),
        row(41, V(BatteryBelowLow), 42),
        row(42, V(BatteryHigh), 40),
        row(40, V(EpsLow), 41),
        row(41, V(EpsHigh), 40),
    ],
};

/// Machine b, fig. 73: SAR mission handling.
pub const MISSION: Machine = Machine {
    name: "b",
    figure: "73",
    rows: &[
        row(0, START, 10),
        row(10, All(&[V(SensorWindow), V(Ready), V(BatteryHigh)]), 20),
        row(20, Any(&[V(BatteryBelowLow), V(MissionOver)]), 60),
        row(20, V(ManeuverWindow), 30),
        row(30, Any(&[V(BatteryBelowLow), V(MissionOver)]), 60),
        row(30, Cond::After(Timer::Maneuver), 40),
        row(40, Any(&[V(BatteryBelowLow), V(MissionOver)]), 60),
        row(40, V(SarStatus), 50),
        row(50, Not(&V(SarStatus)), 60),
        row(60, Cond::After(Timer::RollBack), 10),
    ],
};

/// Machine c, fig. 74: the star tracker (off-guard as printed under the figure).
pub const STAR_TRACKER: Machine = Machine {
    name: "c",
    figure: "74",
    rows: &[
        row(0, START, 10),
        row(
            10,
            All(&[
                Any(&[V(EpsStarTracker), V(MissionMode)]),
                V(BatteryHigh),
                V(StarTrackerStatus),
                Not(&V(Detumbling)),
            ]),
            20,
        ),
        row(
            20,
            Any(&[
                All(&[Not(&V(MissionMode)), Cond::After(Timer::StarTrackerMinOn)]),
                Not(&V(StarTrackerStatus)),
                V(BatteryBelowHigh),
                V(Detumbling),
            ]),
            10,
        ),
    ],
};

/// Machine d, fig. 75: the precise gyro, on for the night (`pre_eclipse_status`) and missions.
pub const PRECISE_GYRO: Machine = Machine {
    name: "d",
    figure: "75",
    rows: &[
        row(0, START, 10),
        row(
            10,
            All(&[
                Any(&[V(PreEclipse), V(MissionMode)]),
                V(BatteryHigh),
                V(PreciseGyroStatus),
                Not(&V(Detumbling)),
            ]),
            20,
        ),
        row(
            20,
            Any(&[
                All(&[Not(&V(PreEclipse)), Not(&V(MissionMode))]),
                Not(&V(PreciseGyroStatus)),
                V(BatteryBelowHigh),
                V(Detumbling),
            ]),
            10,
        ),
    ],
};

/// Machine e, fig. 76: the sun sensor, off at night (`eclipse_status`).
pub const SUN_SENSOR: Machine = Machine {
    name: "e",
    figure: "76",
    rows: &[
        row(0, START, 10),
        row(10, All(&[Not(&V(Eclipse)), V(SunSensorStatus)]), 20),
        row(20, Any(&[V(Eclipse), Not(&V(SunSensorStatus))]), 10),
    ],
};

/// Fig. 77's "enough battery" for the torquer loop: `battery_high`, or any level while
/// detumbling (survival keeps the magnetic detumbling on, our extension).
const MAGNETIC_POWER: Cond = Any(&[V(BatteryHigh), V(Detumbling)]);
/// Fig. 77's low-battery shut-down of the loop, which survival suspends while detumbling; the
/// 10 mW magnetometers themselves stay on (survival keeps the attitude estimate).
const MAGNETIC_SHED: Cond = All(&[V(BatteryBelowLow), Not(&V(Detumbling))]);

/// Machine f, fig. 77: magnetometers, and the magnetorquer loop while detumbling or desaturating.
pub const MAGNETIC: Machine = Machine {
    name: "f",
    figure: "77",
    rows: &[
        row(0, START, 10),
        row(
            10,
            All(&[
                Any(&[V(Detumbling), V(Desaturating)]),
                V(MagnetorquerStatus),
                MAGNETIC_POWER,
            ]),
            20,
        ),
        row(
            20,
            Any(&[
                Not(&Any(&[V(Detumbling), V(Desaturating)])),
                Not(&V(MagnetorquerStatus)),
                MAGNETIC_SHED,
            ]),
            10,
        ),
    ],
};

/// Machine g, fig. 79: desaturation of the wheels (not during a mission, not in low power).
pub const DESATURATION: Machine = Machine {
    name: "g",
    figure: "79",
    rows: &[
        row(0, START, 10),
        row(
            10,
            All(&[V(RegulationPossible), Not(&V(MissionMode)), V(BatteryHigh)]),
            20,
        ),
        row(
            20,
            Any(&[
                Not(&V(RegulationPossible)),
                V(MissionMode),
                V(BatteryBelowLow),
            ]),
            10,
        ),
    ],
};

/// Fig. 78 condition (3): no magnetometer.
const MAG_NONE: Cond = Any(&[
    All(&[Not(&V(OuterMagStatus)), Not(&V(InnerMagStatus))]),
    Not(&V(AdcsStart)),
    Not(&V(MagnetometerFlag)),
]);
/// Fig. 78 condition (1): the inner magnetometer.
const MAG_INNER: Cond = All(&[
    Any(&[Not(&V(OuterMagDeployed)), Not(&V(OuterMagStatus))]),
    V(InnerMagStatus),
]);
/// Fig. 78 condition (2): the outer magnetometer.
const MAG_OUTER: Cond = All(&[
    V(OuterMagStatus),
    Any(&[V(OuterMagDeployed), Not(&V(InnerMagStatus))]),
]);

/// Machine h, fig. 78: the choice of magnetometer (conditions (1)–(3) printed under it).
pub const MAG_CHOICE: Machine = Machine {
    name: "h",
    figure: "78",
    rows: &[
        row(0, All(&[Not(&MAG_NONE), MAG_OUTER]), 20),
        row(0, All(&[Not(&MAG_NONE), MAG_INNER]), 10),
        row(10, MAG_NONE, 0),
        row(10, MAG_OUTER, 20),
        row(20, MAG_NONE, 0),
        row(20, MAG_INNER, 10),
    ],
};

/// The eight machines, in the order of [`ModeState::sub_states`].
pub const MACHINES: [Machine; 8] = [
    MAIN,
    MISSION,
    STAR_TRACKER,
    PRECISE_GYRO,
    SUN_SENSOR,
    MAGNETIC,
    DESATURATION,
    MAG_CHOICE,
];

/// Index of each machine in [`MACHINES`] and [`ModeState::sub_states`].
pub mod idx {
    /// a.
    pub const MAIN: usize = 0;
    /// b.
    pub const MISSION: usize = 1;
    /// c.
    pub const STAR_TRACKER: usize = 2;
    /// d.
    pub const PRECISE_GYRO: usize = 3;
    /// e.
    pub const SUN_SENSOR: usize = 4;
    /// f.
    pub const MAGNETIC: usize = 5;
    /// g.
    pub const DESATURATION: usize = 6;
    /// h.
    pub const MAG_CHOICE: usize = 7;
}

/// Table 9 outputs as flags: `(machine, states, flag)`: the flag is set while the machine is in
/// one of the states.
pub const OUTPUTS: &[(usize, &[u32], u32)] = &[
    (idx::MAIN, &[21, 31, 41, 22, 32, 42], FLAG_REGULATION),
    (idx::MAIN, &[30, 31, 32], FLAG_SOLAR_PANELS),
    (idx::MAIN, &[30, 31, 32, 40, 41, 42], FLAG_OUTER_MAG_DEPLOY),
    (idx::MAIN, &[40, 41, 42], FLAG_READY),
    (idx::MAIN, SURVIVAL_STATES, FLAG_SURVIVAL),
    (idx::MISSION, &[20, 30, 40, 60], FLAG_DYNAMIC_CONTROL),
    (idx::MISSION, &[20, 30, 40, 50], FLAG_MISSION_MODE),
    (idx::MISSION, &[40, 50], FLAG_SAR_READY),
    (idx::STAR_TRACKER, &[20], FLAG_STAR_TRACKER),
    (idx::PRECISE_GYRO, &[20], FLAG_PRECISE_GYRO),
    (idx::SUN_SENSOR, &[20], FLAG_SUN_SENSOR),
    (idx::MAGNETIC, &[20], FLAG_MAGNETORQUERS),
    (idx::MAG_CHOICE, &[10], FLAG_INNER_MAG),
    (idx::MAG_CHOICE, &[20], FLAG_OUTER_MAG),
];

/// States of machine a in survival: every "no power" child (fig. 70's x2, and a12 of ours). The
/// wheels are unpowered and the platform is asked to shed to its survival load.
pub const SURVIVAL_STATES: &[u32] = &[12, 22, 32, 42];

/// States of machine b in which the SAR roll is commanded.
const ROLLED: &[u32] = &[30, 40, 50];

fn d_h_reg() -> f64 {
    0.05
}
fn d_h_deploy() -> f64 {
    0.02
}
fn d_h_detumble() -> f64 {
    0.2
}
fn d_dwell() -> f64 {
    60.0
}
fn d_eps_off() -> f64 {
    10.0
}
fn d_eps_on() -> f64 {
    5.0
}
fn d_eps_st() -> f64 {
    5.0
}
fn d_st_min_on() -> f64 {
    200.0
}
fn d_low() -> f64 {
    0.1
}
fn d_high() -> f64 {
    0.2
}
fn d_sensor_time() -> f64 {
    15.0
}
fn d_maneuver_time() -> f64 {
    7.0
}
fn d_t_min() -> f64 {
    5.0
}
fn d_maneuver_s() -> f64 {
    240.0
}
fn d_roll_deg() -> f64 {
    30.0
}

/// One SAR pass the OBC asks for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SarPass {
    /// `JD_mission` as a UTC epoch (ISO 8601): the time over the target.
    pub utc: String,
    /// Length of the scan, centred on `utc` \[s\].
    pub scan_duration_s: f64,
}

/// `[modes]` of a scenario: the thresholds and timers of the eight machines.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MachinesConfig {
    /// a10 → a20 below this `H` \[N m s\] (default 0.05: below the 4-wheel pyramid's ≈ 0.1 N m s
    /// capacity on any axis, §11 "somewhat below the maximum momentum").
    #[serde(default = "d_h_reg")]
    pub h_regulation_nms: f64,
    /// a20 → a30 (deploy) below this `H` \[N m s\] (default 0.02, "very small").
    #[serde(default = "d_h_deploy")]
    pub h_deploy_nms: f64,
    /// Back to a10 above this `H` \[N m s\] (default 0.2: above any SAR roll, §11).
    #[serde(default = "d_h_detumble")]
    pub h_detumble_nms: f64,
    /// Time a momentum threshold must hold before it counts \[s\] (default 60).
    #[serde(default = "d_dwell")]
    pub dwell_s: f64,
    /// Regulation off above this ε (eq. 180) (default 10).
    #[serde(default = "d_eps_off")]
    pub eps_regulation_off: f64,
    /// Regulation back on below this ε (default 5).
    #[serde(default = "d_eps_on")]
    pub eps_regulation_on: f64,
    /// Star tracker on above this ε (default 5).
    #[serde(default = "d_eps_st")]
    pub eps_star_tracker_on: f64,
    /// Fig. 74 `after(200, sec)` \[s\].
    #[serde(default = "d_st_min_on")]
    pub star_tracker_min_on_s: f64,
    /// Critical battery level (thesis 0.1).
    #[serde(default = "d_low")]
    pub battery_low: f64,
    /// Battery level for precise sensors and to come back on (thesis 0.2).
    #[serde(default = "d_high")]
    pub battery_high: f64,
    /// `sensor_time` \[min\] (default 15).
    #[serde(default = "d_sensor_time")]
    pub sensor_time_min: f64,
    /// `maneuver_time` \[min\] (default 7, §11 "something like seven minutes").
    #[serde(default = "d_maneuver_time")]
    pub maneuver_time_min: f64,
    /// `t_min`: a pass closer than this when first seen is skipped \[min\] (default 5).
    #[serde(default = "d_t_min")]
    pub t_min_min: f64,
    /// Time allowed for the roll before `sar_ready` \[s\] (default 240: §11 "approximately four
    /// minutes to perform any maneuver").
    #[serde(default = "d_maneuver_s")]
    pub maneuver_s: f64,
    /// Time allowed for the roll back \[s\] (default 240).
    #[serde(default = "d_maneuver_s")]
    pub roll_back_s: f64,
    /// SAR roll about the LVLH x axis \[deg\] (thesis §3: 30).
    #[serde(default = "d_roll_deg")]
    pub sar_roll_deg: f64,
    /// Keep the dynamic gains (`dynamic_control_flag`) through the SAR scan (b50). Default
    /// false, as §11 ("the dynamic control is deactivated to avoid … blurring the image"); the
    /// cruise gains (ωn 0.01 rad/s) cannot hold the 30° roll against the gravity-gradient
    /// torque (steady-state error ≈ 0.6° for Infante deployed, docs/DIFFERENCES.md), so the
    /// mission scenario keeps them dynamic.
    #[serde(default)]
    pub dynamic_control_in_scan: bool,
    /// The passes, in time order.
    #[serde(default)]
    pub sar: Vec<SarPass>,
}

impl Default for MachinesConfig {
    fn default() -> Self {
        Self {
            h_regulation_nms: d_h_reg(),
            h_deploy_nms: d_h_deploy(),
            h_detumble_nms: d_h_detumble(),
            dwell_s: d_dwell(),
            eps_regulation_off: d_eps_off(),
            eps_regulation_on: d_eps_on(),
            eps_star_tracker_on: d_eps_st(),
            star_tracker_min_on_s: d_st_min_on(),
            battery_low: d_low(),
            battery_high: d_high(),
            sensor_time_min: d_sensor_time(),
            maneuver_time_min: d_maneuver_time(),
            t_min_min: d_t_min(),
            maneuver_s: d_maneuver_s(),
            roll_back_s: d_maneuver_s(),
            sar_roll_deg: d_roll_deg(),
            dynamic_control_in_scan: false,
            sar: Vec::new(),
        }
    }
}

/// A pass with its epoch resolved.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pass {
    /// `JD_mission` as an epoch: differences of epochs are exact integer nanoseconds, so eq. 181
    /// is evaluated as `(epoch_mission − epoch) / 60 s`, the same quantity without the
    /// round-off of two large Julian dates.
    epoch: Epoch,
    half_scan_min: f64,
}

fn ns(field: &'static str, s: f64) -> Result<i64, FswError> {
    let s = check_non_negative(field, s)?;
    if s > 1e9 {
        return Err(FswError::Invalid {
            field,
            value: s,
            expected: "a duration below 1e9 s",
        });
    }
    Ok((s * 1e9).round() as i64)
}

/// One step's variables (tables 10–11), for the report and the tests.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Variables {
    /// `H`, total momentum in the local frame \[N m s\], if known.
    pub h_nms: Option<f64>,
    /// `delta_t` to the next pass \[min\] (eq. 181), if any.
    pub delta_t_min: Option<f64>,
    /// `battery_level`, if published.
    pub battery_level: Option<f64>,
    /// `eclipse_status`.
    pub eclipse: bool,
    /// `pre_eclipse_status`.
    pub pre_eclipse: bool,
    /// `sar_status`.
    pub sar_status: bool,
}

/// The eight machines and their state.
#[derive(Debug, Clone, PartialEq)]
pub struct Machines {
    c: MachinesConfig,
    start: Epoch,
    passes: Vec<Pass>,
    eclipse: EclipseParams,
    dwell_ns: i64,
    timers_ns: [i64; 3],
    states: [u32; 8],
    entered_ns: [i64; 8],
    transitions: u32,
    below_regulation_since: Option<i64>,
    below_deploy_since: Option<i64>,
    last_sar_ready: bool,
    last: Variables,
}

impl Machines {
    /// Builds the machines.
    ///
    /// # Errors
    /// A threshold that is not positive, thresholds in the wrong order, or a pass whose epoch
    /// does not parse.
    pub fn new(c: &MachinesConfig, start_epoch_utc: &str) -> Result<Self, FswError> {
        let start = parse_utc(start_epoch_utc).map_err(|source| FswError::Time {
            field: "modes.start_epoch_utc",
            source,
        })?;
        check_positive("modes.h_regulation_nms", c.h_regulation_nms)?;
        check_positive("modes.h_deploy_nms", c.h_deploy_nms)?;
        check_positive("modes.h_detumble_nms", c.h_detumble_nms)?;
        if !(c.h_deploy_nms <= c.h_regulation_nms && c.h_regulation_nms < c.h_detumble_nms) {
            return Err(FswError::Invalid {
                field: "modes.h_detumble_nms",
                value: c.h_detumble_nms,
                expected: "h_deploy_nms <= h_regulation_nms < h_detumble_nms",
            });
        }
        check_positive("modes.eps_regulation_off", c.eps_regulation_off)?;
        check_positive("modes.eps_regulation_on", c.eps_regulation_on)?;
        if c.eps_regulation_on > c.eps_regulation_off {
            return Err(FswError::Invalid {
                field: "modes.eps_regulation_on",
                value: c.eps_regulation_on,
                expected: "a value <= eps_regulation_off (hysteresis)",
            });
        }
        check_positive("modes.eps_star_tracker_on", c.eps_star_tracker_on)?;
        check_positive("modes.battery_low", c.battery_low)?;
        check_positive("modes.battery_high", c.battery_high)?;
        if !(c.battery_low <= c.battery_high && c.battery_high <= 1.0) {
            return Err(FswError::Invalid {
                field: "modes.battery_high",
                value: c.battery_high,
                expected: "battery_low <= battery_high <= 1",
            });
        }
        check_positive("modes.sensor_time_min", c.sensor_time_min)?;
        check_positive("modes.maneuver_time_min", c.maneuver_time_min)?;
        check_non_negative("modes.t_min_min", c.t_min_min)?;
        if !(c.t_min_min <= c.maneuver_time_min && c.maneuver_time_min <= c.sensor_time_min) {
            return Err(FswError::Invalid {
                field: "modes.maneuver_time_min",
                value: c.maneuver_time_min,
                expected: "t_min_min <= maneuver_time_min <= sensor_time_min",
            });
        }
        if !c.sar_roll_deg.is_finite() {
            return Err(FswError::Invalid {
                field: "modes.sar_roll_deg",
                value: c.sar_roll_deg,
                expected: "a finite angle [deg]",
            });
        }
        let mut passes = Vec::with_capacity(c.sar.len());
        for p in &c.sar {
            let epoch = parse_utc(&p.utc).map_err(|source| FswError::Time {
                field: "modes.sar.utc",
                source,
            })?;
            check_positive("modes.sar.scan_duration_s", p.scan_duration_s)?;
            passes.push(Pass {
                epoch,
                half_scan_min: p.scan_duration_s / 120.0,
            });
        }
        Ok(Self {
            start,
            passes,
            eclipse: EclipseParams::default(),
            dwell_ns: ns("modes.dwell_s", c.dwell_s)?,
            timers_ns: [
                ns("modes.star_tracker_min_on_s", c.star_tracker_min_on_s)?,
                ns("modes.maneuver_s", c.maneuver_s)?,
                ns("modes.roll_back_s", c.roll_back_s)?,
            ],
            states: [0; 8],
            entered_ns: [0; 8],
            transitions: 0,
            below_regulation_since: None,
            below_deploy_since: None,
            last_sar_ready: false,
            last: Variables::default(),
            c: c.clone(),
        })
    }

    /// The states, in the order of [`MACHINES`].
    pub fn states(&self) -> [u32; 8] {
        self.states
    }

    /// The variables of the last step.
    pub fn variables(&self) -> Variables {
        self.last
    }

    /// `H = J_est (ω̂ − ω_ref)` in the local frame from the attitude bus; the coarse gyro when
    /// there is no estimate.
    fn momentum_nms(attitude: Option<&AttitudeBus>, sensors: Option<&SensorFrame>) -> Option<f64> {
        let a = attitude?;
        let j: Matrix3<f64> = inertia_from_bus(&a.inertia_est_kg_m2);
        if a.valid & AttitudeBus::VALID_GAINS == 0 || !finite(&a.inertia_est_kg_m2) {
            return None;
        }
        let needed = AttitudeBus::VALID_ESTIMATE | AttitudeBus::VALID_REFERENCE;
        if a.valid & needed == needed
            && finite(&a.omega_est_b_rad_s)
            && finite(&a.omega_ref_b_rad_s)
        {
            let w = vec3(&a.omega_est_b_rad_s) - vec3(&a.omega_ref_b_rad_s);
            return Some((j * w).norm());
        }
        let s = sensors?;
        (s.valid & SensorFrame::VALID_GYRO_COARSE != 0 && finite(&s.gyro_coarse_rad_s))
            .then(|| (j * vec3(&s.gyro_coarse_rad_s)).norm())
    }

    /// The next pass whose scan is not over, and `delta_t` to it \[min\] (eq. 181).
    fn next_pass(&self, epoch: &Epoch) -> Option<(f64, f64)> {
        self.passes.iter().find_map(|p| {
            let dt_min = (p.epoch - *epoch).to_seconds() / 60.0;
            (dt_min >= -p.half_scan_min).then_some((dt_min, p.half_scan_min))
        })
    }

    fn holds(&self, cond: &Cond, vars: &dyn Fn(Var) -> bool, m: usize, t_ns: i64) -> bool {
        match cond {
            Cond::V(v) => vars(*v),
            Cond::Not(c) => !self.holds(c, vars, m, t_ns),
            Cond::All(cs) => cs.iter().all(|c| self.holds(c, vars, m, t_ns)),
            Cond::Any(cs) => cs.iter().any(|c| self.holds(c, vars, m, t_ns)),
            Cond::After(timer) => {
                let i = match timer {
                    Timer::StarTrackerMinOn => 0,
                    Timer::Maneuver => 1,
                    Timer::RollBack => 2,
                };
                t_ns.saturating_sub(self.entered_ns[m]) >= self.timers_ns[i]
            }
        }
    }

    /// One step: evaluates every machine and returns the mode state.
    pub fn step(&mut self, step: u64, t_ns: i64, inputs: &ModesInputs<'_>) -> ModeState {
        let c = &self.c;
        let s = inputs.sensors;
        let epoch = epoch_at(&self.start, SimTime::from_nanos(t_ns));
        let h = Self::momentum_nms(inputs.attitude, s);
        let debounce = |since: &mut Option<i64>, below: bool| -> bool {
            if below {
                let t0 = *since.get_or_insert(t_ns);
                t_ns.saturating_sub(t0) >= self.dwell_ns
            } else {
                *since = None;
                false
            }
        };
        let mut since_reg = self.below_regulation_since;
        let mut since_dep = self.below_deploy_since;
        let below_reg = debounce(&mut since_reg, h.is_some_and(|h| h < c.h_regulation_nms));
        let below_dep = debounce(&mut since_dep, h.is_some_and(|h| h < c.h_deploy_nms));
        let battery = s
            .filter(|s| s.valid & SensorFrame::VALID_POWER != 0 && s.battery_level.is_finite())
            .map(|s| s.battery_level);
        // Without a power model the battery is taken as full.
        let level = battery.unwrap_or(1.0);
        let status = s
            .filter(|s| s.valid & SensorFrame::VALID_STATUS != 0)
            .map_or(u32::MAX, |s| s.status);
        let st = |bit: u32| status & bit != 0;
        let eps = inputs
            .attitude
            .filter(|a| a.valid & AttitudeBus::VALID_ESTIMATE != 0 && a.epsilon.is_finite())
            .map(|a| a.epsilon);
        let (eclipse_status, pre_eclipse_status) = match s {
            Some(f) if f.valid & SensorFrame::VALID_ORBIT != 0 && finite(&f.r_gci_m) => {
                let e = eclipse(&vec3(&f.r_gci_m), &sun_gci(&epoch), &self.eclipse);
                (e.eclipse, e.pre_eclipse)
            }
            _ => (false, false),
        };
        let pass = self.next_pass(&epoch);
        let sar_status = self.last_sar_ready && pass.is_some_and(|(dt, half)| dt.abs() <= half);
        let states = self.states;
        let in_states = |m: usize, set: &[u32]| set.contains(&states[m]);
        let vars = |v: Var| -> bool {
            match v {
                AdcsStart => true,
                Detumbling => in_states(idx::MAIN, &[10, 12]),
                HBelowRegulation => below_reg,
                HBelowDeploy => below_dep,
                HAboveDetumble => h.is_some_and(|h| h > c.h_detumble_nms),
                PanelsDeployed => st(SensorFrame::STATUS_SOLAR_PANELS_DEPLOYED),
                BatteryHigh => level >= c.battery_high,
                BatteryBelowLow => level < c.battery_low,
                BatteryBelowHigh => level < c.battery_high,
                EpsHigh => eps.is_none_or(|e| e > c.eps_regulation_off),
                EpsLow => eps.is_some_and(|e| e < c.eps_regulation_on),
                EpsStarTracker => eps.is_none_or(|e| e > c.eps_star_tracker_on),
                MissionMode => in_states(idx::MISSION, &[20, 30, 40, 50]),
                Ready => in_states(idx::MAIN, &[40, 41, 42]),
                SensorWindow => {
                    pass.is_some_and(|(dt, _)| (c.t_min_min..=c.sensor_time_min).contains(&dt))
                }
                ManeuverWindow => pass.is_some_and(|(dt, _)| dt <= c.maneuver_time_min),
                SarStatus => sar_status,
                // The pass being prepared is over once the next pass is another one or none:
                // `next_pass` skips passes whose scan has ended, so a pass still ahead of its
                // scan window counts as not over.
                MissionOver => pass.is_none_or(|(dt, _)| dt > c.sensor_time_min),
                StarTrackerStatus => st(SensorFrame::STATUS_STAR_TRACKER),
                PreciseGyroStatus => st(SensorFrame::STATUS_GYRO_PRECISE),
                SunSensorStatus => st(SensorFrame::STATUS_SUN_SENSOR),
                InnerMagStatus => st(SensorFrame::STATUS_MAG_INNER),
                OuterMagStatus => st(SensorFrame::STATUS_MAG_OUTER),
                OuterMagDeployed => st(SensorFrame::STATUS_OUTER_MAG_DEPLOYED),
                MagnetorquerStatus => st(SensorFrame::STATUS_MAGNETORQUERS),
                PreEclipse => pre_eclipse_status,
                Eclipse => eclipse_status,
                MagnetometerFlag => in_states(idx::MAGNETIC, &[10, 20]),
                Desaturating => states[idx::DESATURATION] == 20,
                RegulationPossible => in_states(idx::MAIN, &[20, 21, 22, 30, 31, 32, 40, 41, 42]),
            }
        };
        let mut next = states;
        let mut fired = 0u32;
        for (m, machine) in MACHINES.iter().enumerate() {
            if let Some(r) = machine
                .rows
                .iter()
                .find(|r| r.from == states[m] && self.holds(&r.guard, &vars, m, t_ns))
            {
                next[m] = r.to;
                fired |= 1 << m;
            }
        }
        for (m, &to) in next.iter().enumerate() {
            if fired & (1 << m) != 0 {
                self.entered_ns[m] = t_ns;
                self.transitions = self.transitions.wrapping_add(1);
                // A state left and re-entered restarts its dwell: a momentum threshold counts
                // from the entry into a10/a2x.
                if m == idx::MAIN && !(20..30).contains(&to) {
                    since_dep = None;
                }
                // a10 ⇄ a12 is a change of power only: the dwell below h_regulation goes on.
                if m == idx::MAIN && !matches!(to, 10 | 12) {
                    since_reg = None;
                }
            }
        }
        self.states = next;
        self.below_regulation_since = since_reg;
        self.below_deploy_since = since_dep;
        let mut flags = FLAG_WHEELS;
        for (m, set, flag) in OUTPUTS {
            if set.contains(&next[*m]) {
                flags |= flag;
            }
        }
        // Detumbling and desaturation reach the magnetorquer node only through machine f's
        // loop state, which checks battery and magnetorquer status (fig. 77).
        if next[idx::MAGNETIC] == 20 {
            if matches!(next[idx::MAIN], 10 | 12) {
                flags |= FLAG_DETUMBLING;
            }
            if next[idx::DESATURATION] == 20 {
                flags |= FLAG_DESATURATION;
            }
        }
        // Coarse gyro (no machine, §11): on unless failed. The thesis also switches it off when
        // the battery is critical; survival keeps its 5 mW on, as the momentum guards of a12
        // and a2x–a4x read it when there is no estimate (docs/DIFFERENCES.md).
        if st(SensorFrame::STATUS_GYRO_COARSE) {
            flags |= FLAG_COARSE_GYRO;
        }
        // §12 turns the actuators and attitude sensors off in low power; survival keeps the
        // wheels regulating in a22–a42 (pointing the zenith cells is what charges the
        // battery, docs/power.md) and takes them off only while detumbling (a12).
        if next[idx::MAIN] == 12 {
            flags &= !FLAG_WHEELS;
        }
        if sar_status {
            flags |= FLAG_SAR_STATUS;
        }
        if c.dynamic_control_in_scan && next[idx::MISSION] == 50 {
            flags |= FLAG_DYNAMIC_CONTROL;
        }
        if eclipse_status {
            flags |= FLAG_ECLIPSE;
        }
        if pre_eclipse_status {
            flags |= FLAG_PRE_ECLIPSE;
        }
        self.last_sar_ready = flags & FLAG_SAR_READY != 0;
        let roll = if ROLLED.contains(&next[idx::MISSION]) {
            c.sar_roll_deg.to_radians()
        } else {
            0.0
        };
        self.last = Variables {
            h_nms: h,
            delta_t_min: pass.map(|(dt, _)| dt),
            battery_level: battery,
            eclipse: eclipse_status,
            pre_eclipse: pre_eclipse_status,
            sar_status,
        };
        ModeState {
            step,
            main_mode: next[idx::MAIN],
            flags,
            sub_states: next,
            transitions: self.transitions,
            fired,
            valid: ModeState::VALID_MODES | ModeState::VALID_COMMANDS,
            _pad: 0,
            attitude_command_rad: [roll, 0.0, 0.0],
        }
    }
}

#[cfg(test)]
mod tests;
