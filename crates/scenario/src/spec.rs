//! Scenario files (TOML): what to simulate, parsed strictly.
//!
//! Sections: `[simulation]` (start epoch, duration, step, seed), `[orbit]`, `[spacecraft]` (mass
//! properties stowed and deployed, geometry), `[environment]`, `[[devices.wheels]]`,
//! `[control]` and a `[[timeline]]` of events. Unknown keys are rejected; every error names the
//! file, the line and column, the field and what was expected. Units are in the key names
//! (`altitude_km`, `initial_rate_deg_s`) and converted to SI once, here.

use adcs_actuators::magnetorquer::MagnetorquerParams;
use adcs_actuators::wheel::WheelParams;
use adcs_disturbances::{AeroParams, AlbedoParams, Geometry, Resolution};
use adcs_environment::{
    EclipseParams, Epoch, KeplerElements, NodePass, Orbit, PropagationOptions, SunSynchronousSpec,
    parse_utc,
};
use adcs_fsw::modes::machines::MachinesConfig;
use adcs_geomag::ModelKind;
use adcs_plant::{
    Deployable, Device, DisturbanceSwitches, PlantSetup, SensorSuite, SpaceWeather, WheelHardware,
};
use adcs_power::PowerParams;
use nalgebra::{Matrix3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// A scenario file could not be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The TOML does not parse into a scenario (syntax, unknown key, wrong type, missing key).
    #[error("{file}: line {line}, column {column}: {message}")]
    Parse {
        /// File name.
        file: String,
        /// One-based line.
        line: usize,
        /// One-based column.
        column: usize,
        /// What was wrong and what was expected.
        message: String,
    },
    /// A value parses but is not acceptable.
    #[error("{file}: {field}: {message}")]
    Invalid {
        /// File name.
        file: String,
        /// Dotted key path.
        field: String,
        /// What was wrong and what was expected.
        message: String,
    },
}

/// `[simulation]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Simulation {
    /// Start epoch, ISO 8601 UTC.
    pub start_utc: String,
    /// Duration \[s\].
    pub duration_s: f64,
    /// Bus step \[s\].
    #[serde(default = "one")]
    pub dt_s: f64,
    /// Rotor and motor-driver sub-steps per bus step.
    #[serde(default = "ten")]
    pub rotor_substeps: u32,
    /// Seed of every random stream (each device derives its own from it and its id).
    #[serde(default)]
    pub seed: u64,
}

fn one() -> f64 {
    1.0
}
fn ten() -> u32 {
    10
}

/// `[orbit]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum OrbitSpec {
    /// Sun-synchronous: inclination from J2, node from the local time of the ascending node.
    SunSynchronous {
        /// Altitude above the equatorial radius \[km\].
        altitude_km: f64,
        /// Local time of the ascending node \[h\] (12 = noon/midnight orbit).
        ltan_h: f64,
        /// Geocentric latitude at the start \[deg\].
        start_latitude_deg: f64,
        /// `ascending` or `descending` pass at the start.
        pass: Pass,
        /// Eccentricity.
        #[serde(default)]
        eccentricity: f64,
    },
    /// Classical elements at the start epoch.
    Elements {
        /// Semi-major axis \[km\].
        a_km: f64,
        /// Eccentricity.
        e: f64,
        /// Inclination \[deg\].
        i_deg: f64,
        /// Right ascension of the ascending node \[deg\].
        raan_deg: f64,
        /// Argument of perigee \[deg\].
        argp_deg: f64,
        /// Mean anomaly \[deg\].
        m0_deg: f64,
    },
}

/// Direction of the pass at the start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Pass {
    /// Northbound.
    Ascending,
    /// Southbound.
    Descending,
}

/// `[spacecraft]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpacecraftSpec {
    /// Hub inertia with the panels stowed, rows \[kg m²\].
    pub inertia_stowed_kg_m2: [[f64; 3]; 3],
    /// Hub inertia with the panels deployed, rows \[kg m²\].
    pub inertia_deployed_kg_m2: [[f64; 3]; 3],
    /// Panels deployed at the start.
    #[serde(default)]
    pub deployed: bool,
    /// Initial body rate \[deg/s\]: with respect to the inertial frame, or to LVLH when the
    /// initial attitude is given in LVLH.
    #[serde(default)]
    pub initial_rate_deg_s: [f64; 3],
    /// Initial attitude `q̄_BI`, scalar last (ignored when `initial_attitude_lvlh_euler123_deg`
    /// is given).
    #[serde(default = "identity_q")]
    pub initial_attitude_q_bi: [f64; 4],
    /// Initial attitude relative to LVLH as 1-2-3 Euler angles (roll, pitch, yaw) \[deg\].
    #[serde(default)]
    pub initial_attitude_lvlh_euler123_deg: Option<[f64; 3]>,
    /// Outer geometry and centre of mass; default: Infante (thesis §3).
    #[serde(default, deserialize_with = "crate::defaults::geometry")]
    pub geometry: Option<Geometry>,
}

fn identity_q() -> [f64; 4] {
    [0.0, 0.0, 0.0, 1.0]
}

/// `[environment]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvironmentSpec {
    /// Geomagnetic model: `wmm2015`, `wmm2015v2`, `wmm2025`, `igrf14` or `dipole`.
    pub magnetic_model: ModelKind,
    /// Space weather for NRLMSISE-00.
    #[serde(deserialize_with = "crate::defaults::space_weather")]
    pub space_weather: SpaceWeather,
    /// Which disturbances act.
    pub disturbances: DisturbanceSwitches,
    /// Mean Earth reflectance for the albedo seen by the sun sensor.
    pub albedo_reflectance: f64,
    /// Period \[s\] at which the plant evaluates the slow models (geomagnetic field,
    /// NRLMSISE-00 density, Sun ephemeris), interpolating between (a whole number of steps;
    /// `dt_s` or less: every step). Error bounds in `adcs_plant`'s documentation.
    pub update_period_s: f64,
}

impl Default for EnvironmentSpec {
    fn default() -> Self {
        Self {
            magnetic_model: ModelKind::Igrf14,
            space_weather: SpaceWeather::default(),
            disturbances: DisturbanceSwitches::default(),
            albedo_reflectance: AlbedoParams::default().mean_reflectance,
            update_period_s: adcs_plant::DEFAULT_ENVIRONMENT_UPDATE_PERIOD_S,
        }
    }
}

/// `[knowledge]`: the flight software's belief about the spacecraft, where it differs from the
/// truth of `[spacecraft]` and `[devices]` (every field absent: the flight software knows the
/// truth). The plant always flies the truth; the ads and the wheel nodes are configured from
/// the belief, so an inertia or alignment error is modelled by declaring both.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Knowledge {
    /// The ads's inertia estimate with the panels stowed (absent: the truth).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia_stowed_kg_m2: Option<[[f64; 3]; 3]>,
    /// The ads's inertia estimate with the panels deployed (absent: the truth).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia_deployed_kg_m2: Option<[[f64; 3]; 3]>,
    /// Wheels whose node believes another spin axis than the one mounted.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub wheels: Vec<WheelBelief>,
}

impl Knowledge {
    /// Whether nothing differs from the truth.
    pub fn is_truth(&self) -> bool {
        *self == Self::default()
    }
}

/// One wheel's believed axis in `[[knowledge.wheels]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelBelief {
    /// The wheel (of `[[devices.wheels]]` or an `add_wheel` event).
    pub name: String,
    /// The spin axis its node believes, body frame (normalised on reading).
    pub axis: [f64; 3],
}

/// One reaction wheel in `[[devices.wheels]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelSpec {
    /// Unique name.
    pub name: String,
    /// Unique id.
    pub id: u32,
    /// Spin axis, body frame (normalised on reading).
    pub axis: [f64; 3],
    /// Initial rotor speed \[rpm\].
    #[serde(default)]
    pub initial_speed_rpm: f64,
    /// Motor and rotor parameters; default: the table 7 wheel (a partial table keeps the other
    /// values of it).
    #[serde(default, deserialize_with = "crate::defaults::wheel_params")]
    pub params: Option<WheelParams>,
    /// How this wheel's node shares the control torque: `dot` (default, eq. 132),
    /// `pseudo_inverse` (its row of the central eq. 101–102 for the scenario's initial wheels),
    /// `registry` (minimum-norm row from the wheels present) or `blind` (adaptive row).
    #[serde(default)]
    pub distribution: adcs_fsw::wheel::DistributionLaw,
}

/// A sensor of the suite, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorName {
    /// Coarse gyro.
    GyroCoarse,
    /// Precise gyro.
    GyroPrecise,
    /// Sun sensor.
    SunSensor,
    /// Inner magnetometer.
    MagInner,
    /// Outer magnetometer.
    MagOuter,
    /// Star tracker.
    StarTracker,
}

/// `[devices.sensors]`: the suite of thesis §3 with datasheet defaults (BMG250, STIM210, six-face
/// sun sensor, IIS2MDC, BMM150, KU Leuven star tracker). A device's table merges over its datasheet
/// values (the keys it leaves out keep them); `not_fitted` removes devices.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorsSpec {
    /// Coarse gyro parameters.
    #[serde(default, deserialize_with = "crate::defaults::gyro_coarse")]
    pub gyro_coarse: Option<adcs_sensors::gyro::GyroParams>,
    /// Precise gyro parameters.
    #[serde(default, deserialize_with = "crate::defaults::gyro_precise")]
    pub gyro_precise: Option<adcs_sensors::gyro::GyroParams>,
    /// Sun sensor parameters.
    #[serde(default, deserialize_with = "crate::defaults::sun_sensor")]
    pub sun_sensor: Option<adcs_sensors::sun_sensor::SunSensorParams>,
    /// Inner magnetometer parameters.
    #[serde(default, deserialize_with = "crate::defaults::mag_inner")]
    pub mag_inner: Option<adcs_sensors::magnetometer::MagnetometerParams>,
    /// Outer magnetometer parameters.
    #[serde(default, deserialize_with = "crate::defaults::mag_outer")]
    pub mag_outer: Option<adcs_sensors::magnetometer::MagnetometerParams>,
    /// Star tracker parameters.
    #[serde(default, deserialize_with = "crate::defaults::star_tracker")]
    pub star_tracker: Option<adcs_sensors::star_tracker::StarTrackerParams>,
    /// Devices not carried at all.
    #[serde(default)]
    pub not_fitted: Vec<SensorName>,
}

impl SensorsSpec {
    /// The suite: datasheet defaults, then the overrides, then the removals.
    pub fn suite(&self) -> SensorSuite {
        fn pick<T: Clone>(over: &Option<T>, default: Option<T>) -> Option<T> {
            over.clone().or(default)
        }
        let mut s = SensorSuite::infante();
        s.gyro_coarse = pick(&self.gyro_coarse, s.gyro_coarse);
        s.gyro_precise = pick(&self.gyro_precise, s.gyro_precise);
        s.sun_sensor = pick(&self.sun_sensor, s.sun_sensor);
        s.mag_inner = pick(&self.mag_inner, s.mag_inner);
        s.mag_outer = pick(&self.mag_outer, s.mag_outer);
        s.star_tracker = pick(&self.star_tracker, s.star_tracker);
        for n in &self.not_fitted {
            match n {
                SensorName::GyroCoarse => s.gyro_coarse = None,
                SensorName::GyroPrecise => s.gyro_precise = None,
                SensorName::SunSensor => s.sun_sensor = None,
                SensorName::MagInner => s.mag_inner = None,
                SensorName::MagOuter => s.mag_outer = None,
                SensorName::StarTracker => s.star_tracker = None,
            }
        }
        s
    }
}

/// `[devices]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Devices {
    /// Reaction wheels.
    pub wheels: Vec<WheelSpec>,
    /// Sensor suite (datasheet defaults when absent).
    #[serde(default)]
    pub sensors: SensorsSpec,
    /// Devices switched off at the start.
    #[serde(default)]
    pub off_at_start: Vec<Device>,
    /// `[devices.magnetorquers]`: the coils' per-axis dipole limits, seen by the plant (the
    /// hardware) and by the magnetorquer node (its saturation); default Infante's 0.52, 0.52,
    /// 1.0 A m² (thesis §3).
    #[serde(default = "MagnetorquerParams::infante")]
    pub magnetorquers: MagnetorquerParams,
}

/// One `[[timeline]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case", deny_unknown_fields)]
pub enum TimelineEvent {
    /// A wheel stops: `mode` is `unpowered` (friction spin-down) or `stuck` (seized).
    FailWheel {
        /// Time \[s\] from the start.
        t_s: f64,
        /// Wheel name.
        wheel: String,
        /// Failure mode.
        mode: FailureMode,
    },
    /// A failed wheel works again.
    RecoverWheel {
        /// Time \[s\].
        t_s: f64,
        /// Wheel name.
        wheel: String,
    },
    /// A wheel's node leaves gracefully: the rotor stays mounted and unpowered.
    RemoveWheel {
        /// Time \[s\].
        t_s: f64,
        /// Wheel name.
        wheel: String,
    },
    /// A new wheel (rotor and node) joins.
    AddWheel {
        /// Time \[s\].
        t_s: f64,
        /// The wheel.
        wheel: WheelSpec,
    },
    /// A device is switched on or off.
    Power {
        /// Time \[s\].
        t_s: f64,
        /// The device.
        device: Device,
        /// On or off.
        on: bool,
    },
    /// The solar panels deploy.
    Deploy {
        /// Time \[s\].
        t_s: f64,
    },
    /// New target attitude: 1-2-3 Euler angles in LVLH (eq. 141–145).
    Attitude {
        /// Time \[s\].
        t_s: f64,
        /// Roll, pitch, yaw \[deg\].
        euler123_deg: [f64; 3],
    },
    /// New PD gains (§10.1, eq. 152–153), switched at run time: the thesis' dynamic set is
    /// `omega_n_rad_s = 0.1, zeta = 1.5`, its cruise set `0.01, 3`.
    Gains {
        /// Time \[s\].
        t_s: f64,
        /// Natural frequency ωn \[rad/s\].
        omega_n_rad_s: f64,
        /// Damping ζ.
        zeta: f64,
    },
    /// A sensor or the magnetorquers fail: no measurement (no torque), status bit cleared.
    FailDevice {
        /// Time \[s\].
        t_s: f64,
        /// The device.
        device: Device,
    },
    /// A failed device works again.
    RecoverDevice {
        /// Time \[s\].
        t_s: f64,
        /// The device.
        device: Device,
    },
    /// The deployment of a part will fail: later deployment requests do nothing.
    DeployFault {
        /// Time \[s\].
        t_s: f64,
        /// `solar_panels` or `outer_magnetometer`.
        part: Deployable,
    },
    /// Scripted low power: the battery's state of charge drops to `battery_level` (needs `[power]`).
    LowPower {
        /// Time \[s\].
        t_s: f64,
        /// State of charge after the event, 0…1.
        battery_level: f64,
    },
}

impl TimelineEvent {
    /// Time of the event \[s\].
    pub fn t_s(&self) -> f64 {
        match self {
            TimelineEvent::FailWheel { t_s, .. }
            | TimelineEvent::RecoverWheel { t_s, .. }
            | TimelineEvent::RemoveWheel { t_s, .. }
            | TimelineEvent::AddWheel { t_s, .. }
            | TimelineEvent::Power { t_s, .. }
            | TimelineEvent::Deploy { t_s }
            | TimelineEvent::Attitude { t_s, .. }
            | TimelineEvent::Gains { t_s, .. }
            | TimelineEvent::FailDevice { t_s, .. }
            | TimelineEvent::RecoverDevice { t_s, .. }
            | TimelineEvent::DeployFault { t_s, .. }
            | TimelineEvent::LowPower { t_s, .. } => *t_s,
        }
    }
}

/// How a wheel fails.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureMode {
    /// Motor unpowered: friction spin-down.
    Unpowered,
    /// Bearing seized.
    Stuck,
}

/// `[control]`: the flight-software settings of the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlSpec {
    /// `mekf` (the estimator on the sensors) or `perfect` (truth passed through).
    pub navigation: Navigation,
    /// Target attitude at the start: 1-2-3 Euler angles in LVLH \[deg\].
    pub target_euler123_deg: [f64; 3],
    /// Closed-loop natural frequency ωn \[rad/s\] (eq. 152).
    pub omega_n_rad_s: f64,
    /// Closed-loop damping ζ (eq. 153).
    pub zeta: f64,
    /// Blind null-space momentum management in every wheel (eq. 179).
    pub momentum_management: bool,
    /// Inertially fixed target `q̄_BI` (scalar last) instead of the LVLH one; the benchmark
    /// scenario's inertial pointing. `None`: `target_euler123_deg` in LVLH.
    pub target_q_bi: Option<[f64; 4]>,
    /// `[control.detumble]`: the magnetorquer node's detumbling law and gain.
    pub detumble: DetumbleSpec,
    /// `[control.desaturation]`: the magnetorquer node's magnetic desaturation of the wheels
    /// (thesis §10.4.1, eq. 172–174).
    pub desaturation: adcs_fsw::mtq::DesaturationConfig,
    /// `[control.duty_cycle]`: the magnetorquer node's magnetometer / torquer / dither windows
    /// (thesis §10.3: 2 s / 2 s / 1 s).
    pub duty_cycle: adcs_actuators::magnetorquer::DutyCycleParams,
}

/// Gain `k` of every scenario before `[control.detumble]` existed \[N m s\]: eq. 169's
/// `k* = 2ω₀(1 + sin i)J_min` for 500 km, 97.4° and `J_min` = 1.9 kg m².
pub const DEFAULT_DETUMBLE_K_NMS: f64 = 8.3765e-3;

/// `[control.detumble]`: the detumbling law of the magnetorquer node (thesis §10.3, table 8).
/// Every field has today's default, so a scenario without the section flies as before.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetumbleSpec {
    /// `bdot` (default), `bdot_dynamic`, `gyro`, `gyro_dynamic` or `bang_bang`.
    pub law: adcs_fsw::mtq::DetumbleLawKind,
    /// Gain `k` \[N m s\] (default [`DEFAULT_DETUMBLE_K_NMS`]).
    pub k_nms: f64,
    /// Rate factor `φ` of the dynamic laws (table 8: 12).
    pub rate_factor: f64,
    /// Tuning parameter `ε` of the dynamic laws (§10.3: 1).
    pub epsilon: f64,
    /// `|ω_max|` of eq. 171 \[deg/s\] (default 2000, the BMG250 range).
    pub omega_max_deg_s: f64,
    /// Rate of the gyro laws: `estimate` (default) or `coarse_gyro`.
    pub rate_input: adcs_fsw::mtq::RateInput,
}

impl Default for DetumbleSpec {
    fn default() -> Self {
        Self {
            law: Default::default(),
            k_nms: DEFAULT_DETUMBLE_K_NMS,
            rate_factor: adcs_control::detumble::TABLE8_RATE_FACTOR,
            epsilon: adcs_control::detumble::TABLE8_EPSILON,
            omega_max_deg_s: 2000.0,
            rate_input: Default::default(),
        }
    }
}

impl Default for ControlSpec {
    fn default() -> Self {
        Self {
            navigation: Navigation::Mekf,
            target_euler123_deg: [0.0; 3],
            omega_n_rad_s: 0.1,
            zeta: 1.5,
            momentum_management: false,
            target_q_bi: None,
            detumble: DetumbleSpec::default(),
            desaturation: Default::default(),
            duty_cycle: Default::default(),
        }
    }
}

/// Where the attitude estimate comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Navigation {
    /// The MEKF on the simulated sensors.
    Mekf,
    /// Truth passed through (benchmarks and control-law studies).
    Perfect,
}

/// A whole scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// `[simulation]`.
    pub simulation: Simulation,
    /// `[orbit]`.
    pub orbit: OrbitSpec,
    /// `[spacecraft]`.
    pub spacecraft: SpacecraftSpec,
    /// `[environment]`.
    #[serde(default)]
    pub environment: EnvironmentSpec,
    /// `[devices]`.
    pub devices: Devices,
    /// `[knowledge]`: what the flight software believes of the spacecraft where it differs from
    /// the truth above (absent: it knows the truth).
    #[serde(default, skip_serializing_if = "Knowledge::is_truth")]
    pub knowledge: Knowledge,
    /// `[control]`.
    #[serde(default)]
    pub control: ControlSpec,
    /// `[power]`: battery, solar panels and device loads (absent: no power model).
    #[serde(default)]
    pub power: Option<PowerParams>,
    /// `[modes]`: the eight state machines of thesis ch. 11 fly the run (absent: the minimal
    /// DETUMBLE ⇄ POINTING manager, starting in pointing).
    #[serde(default)]
    pub modes: Option<MachinesConfig>,
    /// `[[timeline]]`.
    #[serde(default)]
    pub timeline: Vec<TimelineEvent>,
    /// `[montecarlo]`: a campaign's dispersions, metrics and requirements, read and checked by
    /// `adcs-montecarlo`; a single run ignores it.
    #[serde(default)]
    pub montecarlo: Option<toml::Table>,
    /// `[recording]`: how often the recorder writes the bus messages and the views (absent:
    /// the defaults of [`crate::recording::RecordingSpec`]).
    #[serde(default)]
    pub recording: crate::recording::RecordingSpec,
    /// `[[requirements]]`: what must hold at the end of the run (a run metric of
    /// [`crate::requirements`] and a `max` and/or `min`); `adcs run` exits 3 when one fails.
    #[serde(default)]
    pub requirements: Vec<crate::requirements::Requirement>,
}

/// The 30° roll of thesis figs 50–51 (`scenarios/roll30.toml`), embedded for tests and examples.
pub const ROLL30_SCENARIO: &str = include_str!("../../../scenarios/roll30.toml");
/// Its name, for messages.
pub const ROLL30_SCENARIO_NAME: &str = "scenarios/roll30.toml (embedded)";
/// The 36-hour autonomous mission of thesis ch. 12 (`scenarios/infante_mission.toml`), embedded:
/// what `adcs run` flies when no scenario is given (the README's main command).
pub const MISSION_SCENARIO: &str = include_str!("../../../scenarios/infante_mission.toml");
/// Its name, for messages.
pub const MISSION_SCENARIO_NAME: &str = "scenarios/infante_mission.toml (embedded)";

impl ScenarioError {
    /// A TOML parse error of `text` (the contents of `file`) with its line and column: the one
    /// way every TOML input of the project (scenarios, campaign files) reports a parse error.
    pub fn from_toml(file: &str, text: &str, e: &toml::de::Error) -> Self {
        let (line, column) = e.span().map_or((0, 0), |s| line_column(text, s.start));
        ScenarioError::Parse {
            file: file.into(),
            line,
            column,
            message: e.message().trim().to_string(),
        }
    }
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before
        .rfind('\n')
        .map_or(before.len(), |i| before.len() - i - 1)
        + 1;
    (line, column)
}

impl Scenario {
    /// Parses and validates a scenario. `file` names it in errors.
    ///
    /// # Errors
    /// A [`ScenarioError`] naming the file, line, field and what was expected.
    pub fn parse(file: &str, text: &str) -> Result<Self, ScenarioError> {
        let scenario: Scenario =
            toml::from_str(text).map_err(|e| ScenarioError::from_toml(file, text, &e))?;
        scenario.validate(file)?;
        Ok(scenario)
    }

    /// Every check [`Scenario::parse`] runs, on a scenario changed after parsing (a Monte Carlo
    /// run's dispersed values); errors name `file` and the field.
    ///
    /// # Errors
    /// As [`Scenario::parse`].
    pub fn check(&self, file: &str) -> Result<(), ScenarioError> {
        self.validate(file)
    }

    fn validate(&self, file: &str) -> Result<(), ScenarioError> {
        let bad = |field: &str, message: String| ScenarioError::Invalid {
            file: file.into(),
            field: field.into(),
            message,
        };
        let sim = &self.simulation;
        parse_utc(&sim.start_utc).map_err(|e| bad("simulation.start_utc", e.to_string()))?;
        if !(sim.dt_s.is_finite() && sim.dt_s > 0.0 && (sim.dt_s * 1e9).fract() == 0.0) {
            return Err(bad(
                "simulation.dt_s",
                format!(
                    "is {}; expected a positive whole number of nanoseconds",
                    sim.dt_s
                ),
            ));
        }
        if !(sim.duration_s.is_finite() && sim.duration_s >= sim.dt_s) {
            return Err(bad(
                "simulation.duration_s",
                format!(
                    "is {}; expected at least one step (>= dt_s)",
                    sim.duration_s
                ),
            ));
        }
        if sim.rotor_substeps == 0 {
            return Err(bad(
                "simulation.rotor_substeps",
                "is 0; expected >= 1".into(),
            ));
        }
        // `adcs scenario check` refuses what the recorder would (RecordingSpec::every_steps).
        for (field, period_s) in [
            ("recording.bus_period_s", self.recording.bus_period_s),
            ("recording.view_period_s", self.recording.view_period_s),
        ] {
            if let Some(p) = period_s
                && !(p.is_finite() && p > 0.0)
            {
                return Err(bad(
                    field,
                    format!("is {p}; expected a positive number of seconds"),
                ));
            }
        }
        if !self.requirements.is_empty() {
            let known = crate::requirements::metric_names(self);
            for (i, r) in self.requirements.iter().enumerate() {
                let field = format!("requirements[{i}]");
                if !known.contains(&r.metric) {
                    return Err(bad(
                        &format!("{field}.metric"),
                        format!(
                            "`{}` is not a run metric of this scenario; expected one of {}",
                            r.metric,
                            known.join(", ")
                        ),
                    ));
                }
                r.check_bounds().map_err(|m| bad(&field, m))?;
            }
        }
        let mut names: Vec<&str> = Vec::new();
        let mut ids: Vec<u32> = Vec::new();
        let mut all_wheels: Vec<&WheelSpec> = self.devices.wheels.iter().collect();
        for e in &self.timeline {
            if let TimelineEvent::AddWheel { wheel, .. } = e {
                all_wheels.push(wheel);
            }
        }
        for (i, w) in all_wheels.iter().enumerate() {
            let field = format!("devices.wheels[{i}] ({})", w.name);
            if names.contains(&w.name.as_str()) {
                return Err(bad(&field, format!("duplicate wheel name `{}`", w.name)));
            }
            if ids.contains(&w.id) {
                return Err(bad(&field, format!("duplicate wheel id {}", w.id)));
            }
            let n = Vector3::from(w.axis).norm();
            if !(n.is_finite() && n > 1e-9) {
                return Err(bad(
                    &format!("{field}.axis"),
                    "expected a non-zero finite vector".into(),
                ));
            }
            names.push(&w.name);
            ids.push(w.id);
        }
        let mut last = 0.0;
        for (i, e) in self.timeline.iter().enumerate() {
            let t = e.t_s();
            if !(t.is_finite() && t >= 0.0 && t <= sim.duration_s) {
                return Err(bad(
                    &format!("timeline[{i}].t_s"),
                    format!("is {t}; expected a time within [0, {}] s", sim.duration_s),
                ));
            }
            if t < last {
                return Err(bad(
                    &format!("timeline[{i}].t_s"),
                    format!("is {t}; events must be in time order (previous {last})"),
                ));
            }
            last = t;
            if let TimelineEvent::Gains {
                omega_n_rad_s,
                zeta,
                ..
            } = e
            {
                for (key, v) in [("omega_n_rad_s", omega_n_rad_s), ("zeta", zeta)] {
                    if !(v.is_finite() && *v > 0.0) {
                        return Err(bad(
                            &format!("timeline[{i}].{key}"),
                            format!("is {v}; expected a finite value > 0"),
                        ));
                    }
                }
            }
            if let TimelineEvent::LowPower { battery_level, .. } = e {
                if self.power.is_none() {
                    return Err(bad(
                        &format!("timeline[{i}]"),
                        "a low_power event needs a [power] section".into(),
                    ));
                }
                if !(0.0..=1.0).contains(battery_level) {
                    return Err(bad(
                        &format!("timeline[{i}].battery_level"),
                        format!("is {battery_level}; expected a state of charge in [0, 1]"),
                    ));
                }
            }
            let wheel_name = match e {
                TimelineEvent::FailWheel { wheel, .. }
                | TimelineEvent::RecoverWheel { wheel, .. }
                | TimelineEvent::RemoveWheel { wheel, .. } => Some(wheel),
                _ => None,
            };
            if let Some(name) = wheel_name
                && !names.contains(&name.as_str())
            {
                return Err(bad(
                    &format!("timeline[{i}].wheel"),
                    format!(
                        "`{name}` is not a wheel of this scenario (have: {})",
                        names.join(", ")
                    ),
                ));
            }
        }
        if let Some(q) = self.control.target_q_bi {
            adcs_attitude::from_thesis(q).map_err(|e| {
                bad(
                    "control.target_q_bi",
                    format!("{e}; expected a finite, non-zero [q1, q2, q3, q4] (scalar last)"),
                )
            })?;
        }
        if let Some(p) = &self.power {
            p.validate().map_err(|e| bad(&e.field, e.message))?;
        }
        self.devices.magnetorquers.validate().map_err(|e| {
            bad(
                "devices.magnetorquers.max_dipole_am2",
                format!("{e}; expected three finite limits > 0 [A m^2]"),
            )
        })?;
        adcs_fsw::MtqNode::new(&crate::nodes::mtq_config(self))
            .map_err(|e| bad("control (the magnetorquer node)", e.to_string()))?;
        if let Some(m) = &self.modes {
            adcs_fsw::modes::machines::Machines::new(m, &sim.start_utc)
                .map_err(|e| bad("modes", e.to_string()))?;
        }
        // Ranges, sizes and the timeline's consistency (crate::validate).
        crate::validate::check(self, file)?;
        self.plant_setup()
            .map(|_| ())
            .map_err(|e| bad("scenario", e))
    }

    /// What the run puts on the bus at step 0, in the terms of the node contract
    /// ([`adcs_messages::contract`]): wheel nodes and the options that change what nodes read.
    pub fn deployment(&self) -> adcs_messages::contract::Deployment {
        let wheels = &self.devices.wheels;
        adcs_messages::contract::Deployment {
            wheels: wheels.len(),
            registry_wheels: wheels
                .iter()
                .filter(|w| w.distribution == adcs_fsw::wheel::DistributionLaw::Registry)
                .count(),
            perfect_navigation: self.control.navigation == Navigation::Perfect,
            mode_manager: self.modes.is_some(),
        }
    }

    /// Number of bus steps.
    pub fn steps(&self) -> u64 {
        (self.simulation.duration_s / self.simulation.dt_s).floor() as u64
    }

    /// The step at which an event at `t_s` takes effect: the first step boundary at or after it.
    pub fn event_step(&self, t_s: f64) -> u64 {
        (t_s / self.simulation.dt_s).ceil() as u64
    }

    /// Start epoch.
    ///
    /// # Errors
    /// Unparsable `start_utc` (already checked by [`Scenario::parse`]).
    pub fn start(&self) -> Result<Epoch, String> {
        parse_utc(&self.simulation.start_utc).map_err(|e| e.to_string())
    }

    /// The inertia the flight software believes (`[knowledge]`, else the truth) \[kg m²\].
    pub fn believed_inertia_kg_m2(&self, deployed: bool) -> [[f64; 3]; 3] {
        if deployed {
            self.knowledge
                .inertia_deployed_kg_m2
                .unwrap_or(self.spacecraft.inertia_deployed_kg_m2)
        } else {
            self.knowledge
                .inertia_stowed_kg_m2
                .unwrap_or(self.spacecraft.inertia_stowed_kg_m2)
        }
    }

    /// The unit spin axis the node of wheel `spec` believes (`[[knowledge.wheels]]`, else the
    /// mounted one).
    pub fn believed_wheel_axis(&self, spec: &WheelSpec) -> Unit<Vector3<f64>> {
        match self.knowledge.wheels.iter().find(|b| b.name == spec.name) {
            Some(b) => Unit::new_normalize(Vector3::from(b.axis)),
            None => Self::wheel_hardware(spec).axis_b,
        }
    }

    /// Hardware of one wheel spec.
    pub fn wheel_hardware(spec: &WheelSpec) -> WheelHardware {
        WheelHardware {
            id: spec.id,
            name: spec.name.clone(),
            axis_b: Unit::new_normalize(Vector3::from(spec.axis)),
            params: spec
                .params
                .clone()
                .unwrap_or_else(WheelParams::tekever_ec20),
            // A thin disc: J⊥ = J∥ / 2.
            transverse_inertia_kg_m2: 0.5
                * spec
                    .params
                    .as_ref()
                    .map_or(WheelParams::tekever_ec20().rotor_inertia_kg_m2, |p| {
                        p.rotor_inertia_kg_m2
                    }),
            initial_speed_rad_s: spec.initial_speed_rpm * std::f64::consts::TAU / 60.0,
        }
    }

    /// The plant's set-up.
    ///
    /// # Errors
    /// A value a model refuses, as text naming the field.
    pub fn plant_setup(&self) -> Result<PlantSetup, String> {
        let start = self.start()?;
        let orbit = match &self.orbit {
            OrbitSpec::SunSynchronous {
                altitude_km,
                ltan_h,
                start_latitude_deg,
                pass,
                eccentricity,
            } => {
                let spec = SunSynchronousSpec {
                    altitude_m: altitude_km * 1e3,
                    eccentricity: *eccentricity,
                    arg_perigee_rad: 0.0,
                    ltan_h: *ltan_h,
                    start_latitude_rad: start_latitude_deg.to_radians(),
                    pass: match pass {
                        Pass::Ascending => NodePass::Ascending,
                        Pass::Descending => NodePass::Descending,
                    },
                };
                Orbit::sun_synchronous(&spec, start, PropagationOptions::default())
            }
            OrbitSpec::Elements {
                a_km,
                e,
                i_deg,
                raan_deg,
                argp_deg,
                m0_deg,
            } => Orbit::new(
                KeplerElements {
                    semi_major_axis_m: a_km * 1e3,
                    eccentricity: *e,
                    inclination_rad: i_deg.to_radians(),
                    raan_rad: raan_deg.to_radians(),
                    arg_perigee_rad: argp_deg.to_radians(),
                    mean_anomaly_rad: m0_deg.to_radians(),
                },
                start,
                PropagationOptions::default(),
            ),
        }
        .map_err(|e| format!("orbit: {e}"))?;
        let sc = &self.spacecraft;
        let mut rate = Vector3::from(sc.initial_rate_deg_s).map(f64::to_radians);
        let q0 = match sc.initial_attitude_lvlh_euler123_deg {
            Some(angles) => {
                // A_BI = A_BL A_LI; the body rate is the LVLH rate seen in body axes plus the
                // given rate relative to LVLH.
                let s0 = orbit.state_at(adcs_environment::SimTime::ZERO);
                let a_li = adcs_environment::frames::gci_to_lvlh(&s0.r_gci_m, &s0.v_gci_m_s)
                    .ok_or("orbit: degenerate initial state")?;
                let w_li_l = adcs_environment::frames::lvlh_angular_velocity_lvlh(
                    &s0.r_gci_m,
                    &s0.v_gci_m_s,
                )
                .ok_or("orbit: degenerate initial state")?;
                let a_bl = adcs_attitude::euler_to_matrix(
                    adcs_attitude::EulerSequence::S123,
                    angles.map(f64::to_radians),
                );
                rate += a_bl * w_li_l;
                adcs_attitude::quaternion_from_matrix(&(a_bl * a_li))
            }
            None => adcs_attitude::from_thesis(sc.initial_attitude_q_bi)
                .map_err(|e| format!("spacecraft.initial_attitude_q_bi: {e}"))?,
        };
        let geometry = sc
            .geometry
            .unwrap_or_else(|| Geometry::infante(crate::defaults::INFANTE_COM_OFFSET_X_M));
        Ok(PlantSetup {
            start,
            dt_s: self.simulation.dt_s,
            rotor_substeps: self.simulation.rotor_substeps,
            seed: self.simulation.seed,
            orbit,
            inertia_stowed_b: Matrix3::from_fn(|i, j| sc.inertia_stowed_kg_m2[i][j]),
            inertia_deployed_b: Matrix3::from_fn(|i, j| sc.inertia_deployed_kg_m2[i][j]),
            geometry,
            deployed: sc.deployed,
            q0_bi: UnitQuaternion::new_normalize(*q0.as_ref()),
            omega0_b: rate,
            wheels: self
                .devices
                .wheels
                .iter()
                .map(Self::wheel_hardware)
                .collect(),
            sensors: self.devices.sensors.suite(),
            magnetorquers: self.devices.magnetorquers.clone(),
            magnetic_model: self.environment.magnetic_model,
            space_weather: self.environment.space_weather,
            disturbances: self.environment.disturbances,
            aero: AeroParams::default(),
            resolution: Resolution::default(),
            albedo: AlbedoParams {
                mean_reflectance: self.environment.albedo_reflectance,
                ..AlbedoParams::default()
            },
            eclipse: EclipseParams::default(),
            power: self.power.clone(),
            environment_update_period_s: self.environment.update_period_s,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_default_parses() {
        let s = Scenario::parse(ROLL30_SCENARIO_NAME, ROLL30_SCENARIO).unwrap();
        assert!(s.steps() > 0);
        assert!(adcs_plant::Plant::new(s.plant_setup().unwrap()).is_ok());
    }

    #[test]
    fn the_embedded_mission_parses_with_its_thesis_figures() {
        let s = Scenario::parse(MISSION_SCENARIO_NAME, MISSION_SCENARIO).unwrap();
        // Thesis §12: 36 h from 2019-07-10 22:15 UTC, two passes, four timeline faults.
        assert_eq!(s.steps(), 36 * 3600);
        assert_eq!(s.simulation.start_utc, "2019-07-10T22:15:00Z");
        assert_eq!(s.modes.as_ref().map(|m| m.sar.len()), Some(2));
        assert_eq!(s.spacecraft.initial_rate_deg_s, [1.72, 2.29, 2.29]);
        let at: Vec<f64> = s.timeline.iter().map(TimelineEvent::t_s).collect();
        assert_eq!(
            at,
            [20.0 * 3600.0, 22.0 * 3600.0, 25.0 * 3600.0, 27.0 * 3600.0]
        );
        // A low-power level outside 0…1 is refused by name.
        let text = MISSION_SCENARIO.replace("battery_level = 0.05", "battery_level = 1.5");
        let e = Scenario::parse("m.toml", &text).unwrap_err().to_string();
        assert!(e.contains("timeline[0].battery_level"), "{e}");
    }

    #[test]
    fn unknown_key_names_file_line_and_expected_fields() {
        let text = ROLL30_SCENARIO.replacen("[simulation]\n", "[simulation]\nspeed = 3\n", 1);
        let e = Scenario::parse("s.toml", &text).unwrap_err().to_string();
        let line = text.lines().position(|l| l == "speed = 3").unwrap() + 1;
        assert!(
            e.starts_with(&format!(
                "s.toml: line {line}, column 1: unknown field `speed`"
            )),
            "{e}"
        );
        assert!(e.contains("expected one of"), "{e}");
    }

    #[test]
    fn wrong_type_and_bad_values_are_named() {
        let text = ROLL30_SCENARIO.replacen("seed = 1", "seed = \"one\"", 1);
        let e = Scenario::parse("s.toml", &text).unwrap_err().to_string();
        assert!(
            e.contains("s.toml: line") && e.contains("invalid type"),
            "{e}"
        );
        let text = ROLL30_SCENARIO.replacen("dt_s = 1.0", "dt_s = -1.0", 1);
        let e = Scenario::parse("s.toml", &text).unwrap_err().to_string();
        assert!(e.starts_with("s.toml: simulation.dt_s: is -1"), "{e}");
    }

    #[test]
    fn sensors_can_be_overridden_or_removed() {
        let base = Scenario::parse("s.toml", ROLL30_SCENARIO).unwrap();
        let suite = base.plant_setup().unwrap().sensors;
        assert_eq!(
            suite.star_tracker,
            Some(adcs_sensors::star_tracker::StarTrackerParams::ku_leuven())
        );
        let text = format!(
            "{ROLL30_SCENARIO}\n[devices.sensors]\nnot_fitted = [\"star_tracker\", \"mag_outer\"]\n"
        );
        let s = Scenario::parse("s.toml", &text).unwrap();
        let suite = s.plant_setup().unwrap().sensors;
        assert!(suite.star_tracker.is_none() && suite.mag_outer.is_none());
        assert!(suite.gyro_precise.is_some());
        let text = format!("{ROLL30_SCENARIO}\n[devices.sensors]\nnot_fitted = [\"sextant\"]\n");
        let e = Scenario::parse("s.toml", &text).unwrap_err().to_string();
        assert!(e.contains("unknown variant `sextant`"), "{e}");
    }

    #[test]
    fn a_degenerate_inertial_target_is_named() {
        let text = ROLL30_SCENARIO.replacen(
            "[control]\n",
            "[control]\ntarget_q_bi = [0.0, 0.0, 0.0, 0.0]\n",
            1,
        );
        let e = Scenario::parse("s.toml", &text).unwrap_err().to_string();
        assert!(e.starts_with("s.toml: control.target_q_bi: "), "{e}");
    }

    #[test]
    fn recording_periods_must_be_positive() {
        for bad_period in ["0.0", "-10.0", "nan"] {
            let text = format!("{ROLL30_SCENARIO}\n[recording]\nview_period_s = {bad_period}\n");
            let e = Scenario::parse("s.toml", &text).unwrap_err().to_string();
            assert!(
                e.starts_with("s.toml: recording.view_period_s: "),
                "{bad_period}: {e}"
            );
        }
        let text = format!("{ROLL30_SCENARIO}\n[recording]\nbus_period_s = 10.0\n");
        let s = Scenario::parse("s.toml", &text).unwrap();
        assert_eq!(s.recording.bus_period_s, Some(10.0));
    }

    #[test]
    fn duplicate_wheel_names_are_refused() {
        let text = format!(
            "{ROLL30_SCENARIO}\n[[devices.wheels]]\nname = \"rw1\"\nid = 99\naxis = [1.0, 0.0, 0.0]\n"
        );
        let e = Scenario::parse("s.toml", &text).unwrap_err().to_string();
        assert!(e.contains("duplicate wheel name `rw1`"), "{e}");
    }
}
