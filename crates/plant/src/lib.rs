//! The plant: every piece of physics truth in a run, and nothing of the flight software.
//!
//! # What it owns
//! Orbit and time, the environment at the spacecraft (Sun, eclipse, geomagnetic field,
//! NRLMSISE-00 density, albedo), the disturbance torques (gravity gradient, ray-traced
//! aerodynamics, optionally solar radiation pressure), the rigid body with every rotor
//! (thesis eq. 15–21) and each rotor's motor driver (eq. 93–97), and the sensors that turn truth
//! into measurements (chapter 7). A rotor belongs to the plant whether or not a wheel node is
//! alive to command it: an uncommanded rotor is unpowered and spins down by friction (docs/design-notes.md §4).
//!
//! # One step
//! [`Plant::sense`] samples the truth at step `k` and returns the measurements of step `k`
//! (a [`SensorFrame`], one [`WheelTelemetry`] per rotor) and the [`Truth`] record.
//! [`Plant::advance`] then integrates `k → k+1` under the commands of step `k`:
//! - external torques (gravity gradient, aerodynamics, SRP, magnetorquer `m × B`) are evaluated
//!   once at `t_k` and held over the step (zero-order hold at the bus rate);
//! - each rotor's motor driver runs at the sub-step rate inside the step, coupled to the rotor
//!   speed through [`adcs_dynamics::Spacecraft::step_with`].
//!
//! # Assumptions and limitations
//! - Orbit knowledge is perfect (the sensor frame's position is the truth: a GPS stand-in).
//! - The environment is sampled once per bus step; sub-steps see it held.
//! - The slow environment models (below) run at a lower rate and are interpolated.
//! - Magnetometers see the magnetorquers' field only as "unusable while active" (thesis §3).
//!
//! # The slow environment models at a lower rate
//! The geomagnetic field in GCI (spherical harmonic model, degree 12–13), the NRLMSISE-00
//! density and the Sun ephemeris depend only on time and the orbit position (never on the
//! attitude or on anything the flight software does), and they vary on the orbit's time scale
//! (period ≈ 5700 s). With `environment_update_period_s` = `P` = `K dt` (`K` ≥ 2) they are
//! evaluated only at the *nodes*, steps `k = mK` (the orbit is analytic, so the node ahead is
//! known), and step `k` gets the linear interpolation between nodes `m = ⌊k/K⌋` and `m + 1`
//! (the Sun direction renormalised). The schedule depends on the step index only, so every
//! transport computes the same bits; at a node the sample is the full-rate sample exactly.
//! Eclipse, orbit state, albedo and everything attitude-dependent stay at the bus rate.
//!
//! Stated error of linear interpolation, `≤ P²/8 · max|f''|`: for the 500 km orbit, the field
//! rotates at about twice the orbital rate `n` (|B''| ≈ 4n²|B| ≈ 2e-10 T/s²) and the density
//! varies by the day–night bulge and the oblateness-driven altitude swing at `n` and `2n`. At the
//! default `P` = 10 s: |ΔB| ≤ 5 nT (magnetometer noise: hundreds of nT), |Δρ|/ρ ≤ 1e-4,
//! Sun direction ≤ 1e-12 rad (measured: 4.3 nT, 8.9e-5, 3e-14 rad). The unit test
//! `slow_environment_at_10_s_stays_within_its_stated_error` checks these bounds against the
//! full-rate models at every step of three orbits of the mission (start, +12 h, +27 h).
//! A chaotic trajectory (a tumbling spacecraft) amplifies even these errors: see the comment
//! on `update_period_s` in `scenarios/infante_mission.toml`.
//!
//! # Power, faults and deployment (thesis ch. 11–12)
//! - With a `[power]` set-up the plant steps an `adcs-power` battery each step: solar generation
//!   by the cosine law on the stowed or deployed panel set (zero in eclipse, irradiance scaled by
//!   the Sun distance) minus the loads of what is powered (fixed order: base, gyros, sun sensor,
//!   magnetometers, star tracker, magnetorquers while driven, each powered healthy wheel). The
//!   state of charge travels in [`SensorFrame::battery_level`].
//! - A failed device ([`Plant::fail_device`]) gives no measurement (magnetorquers: no torque)
//!   and its availability bit in [`SensorFrame::status`] is cleared until it recovers.
//! - The solar panels and the outer magnetometer's boom deploy separately, on request
//!   ([`DeviceRequests`] from the mode manager) or by the timeline; a scripted deployment fault
//!   makes the request do nothing. The outer magnetometer measures only once its boom is out.

use adcs_actuators::magnetorquer::{MagnetorquerParams, magnetic_torque};
use adcs_actuators::wheel::{TorqueLoopParams, WheelDriver, WheelHealth, WheelParams};
use adcs_attitude::{to_body, to_thesis};
use adcs_disturbances::{
    AeroParams, AlbedoParams, Geometry, Panel, Resolution, aero_force_torque, albedo,
    gravity_gradient_torque_from_position, srp_force_torque,
};
use adcs_dynamics::{Rotor, RotorId, Spacecraft, WheelCoupling};
use adcs_environment::{
    EclipseParams, Epoch, Orbit, SimTime, SunPosition, eclipse, frames, julian_date,
    sun_unit_and_distance_from_jd,
    time::{day_of_year, decimal_year, gmst82_rad, ut_seconds_of_day},
};
use adcs_geomag::{Model, ModelKind};
use adcs_messages::{MAX_WHEELS, SensorFrame, Truth, WheelCommand, WheelTelemetry};
use adcs_nrlmsise00::{Evaluator, Input, Switches, local_solar_time_h};
use adcs_power::{Battery, PowerParams, generation_w};
use adcs_sensors::gyro::{Gyro, GyroParams};
use adcs_sensors::magnetometer::{Magnetometer, MagnetometerConditions, MagnetometerParams};
use adcs_sensors::star_tracker::{StarTracker, StarTrackerParams};
use adcs_sensors::sun_sensor::{LightSource, SunSensor, SunSensorInputs, SunSensorParams};
use nalgebra::{Matrix3, Unit, UnitQuaternion, Vector3};
use serde::Deserialize;

/// Why the plant refused a set-up or a step.
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    /// A configuration value is not acceptable.
    #[error("{field}: {message}")]
    Config {
        /// Dotted path of the field.
        field: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A model refused its input during the run.
    #[error("step {step}: {model}: {message}")]
    Model {
        /// Step at which it happened.
        step: u64,
        /// Model name.
        model: &'static str,
        /// The model's own message.
        message: String,
    },
}

fn model_err(step: u64, model: &'static str) -> impl Fn(&dyn std::fmt::Display) -> PlantError {
    move |e| PlantError::Model {
        step,
        model,
        message: e.to_string(),
    }
}

/// Space weather for NRLMSISE-00 (thesis defaults 150 / 150 / 4).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpaceWeather {
    /// F10.7 of the previous day \[sfu\].
    pub f107_sfu: f64,
    /// 81-day mean F10.7 \[sfu\].
    pub f107a_sfu: f64,
    /// Daily Ap.
    pub ap: f64,
}

impl Default for SpaceWeather {
    fn default() -> Self {
        Self {
            f107_sfu: 150.0,
            f107a_sfu: 150.0,
            ap: 4.0,
        }
    }
}

/// Which disturbances act on the body.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DisturbanceSwitches {
    /// Gravity-gradient torque.
    pub gravity_gradient: bool,
    /// Aerodynamic torque (ray-traced panels, NRLMSISE-00 density).
    pub aerodynamic: bool,
    /// Solar radiation pressure torque (neglected by the thesis).
    pub solar_radiation: bool,
}

impl Default for DisturbanceSwitches {
    fn default() -> Self {
        Self {
            gravity_gradient: true,
            aerodynamic: true,
            solar_radiation: false,
        }
    }
}

/// One rotor with its motor.
#[derive(Debug, Clone)]
pub struct WheelHardware {
    /// Unique id (also the rotor id).
    pub id: u32,
    /// Name, for logs and recordings.
    pub name: String,
    /// Spin axis, body frame.
    pub axis_b: Unit<Vector3<f64>>,
    /// Motor and rotor parameters (table 7).
    pub params: WheelParams,
    /// Rotor inertia perpendicular to the spin axis \[kg m²\] (eq. 15).
    pub transverse_inertia_kg_m2: f64,
    /// Initial rotor speed \[rad/s\].
    pub initial_speed_rad_s: f64,
}

/// The sensors carried (thesis §3); `None` means not fitted.
#[derive(Debug, Clone)]
pub struct SensorSuite {
    /// Coarse gyro (BMG250), always on.
    pub gyro_coarse: Option<GyroParams>,
    /// Precise gyro (STIM210), switched by the flight software.
    pub gyro_precise: Option<GyroParams>,
    /// Six-face coarse sun sensor.
    pub sun_sensor: Option<SunSensorParams>,
    /// Inner magnetometer (IIS2MDC).
    pub mag_inner: Option<MagnetometerParams>,
    /// Outer magnetometer (BMM150), usable once deployed.
    pub mag_outer: Option<MagnetometerParams>,
    /// Star tracker.
    pub star_tracker: Option<StarTrackerParams>,
}

impl SensorSuite {
    /// Infante's suite with datasheet parameters.
    pub fn infante() -> Self {
        Self {
            gyro_coarse: Some(GyroParams::bmg250()),
            gyro_precise: Some(GyroParams::stim210()),
            sun_sensor: Some(SunSensorParams::infante()),
            mag_inner: Some(MagnetometerParams::iis2mdc()),
            mag_outer: Some(MagnetometerParams::bmm150()),
            star_tracker: Some(StarTrackerParams::ku_leuven()),
        }
    }
}

/// A switchable device.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Device {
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
    /// The magnetorquers.
    Magnetorquers,
}

/// Everything the plant needs to start.
#[derive(Debug, Clone)]
pub struct PlantSetup {
    /// Scenario start.
    pub start: Epoch,
    /// Bus step \[s\].
    pub dt_s: f64,
    /// Rotor and motor-driver sub-steps per bus step.
    pub rotor_substeps: u32,
    /// Scenario seed: every noise stream derives from (seed, device id).
    pub seed: u64,
    /// The orbit.
    pub orbit: Orbit,
    /// Hub inertia with the panels stowed \[kg m²\].
    pub inertia_stowed_b: Matrix3<f64>,
    /// Hub inertia with the panels deployed \[kg m²\].
    pub inertia_deployed_b: Matrix3<f64>,
    /// Geometry (its wing state is overridden by `deployed`).
    pub geometry: Geometry,
    /// Panels deployed at the start.
    pub deployed: bool,
    /// Initial attitude `q̄_BI`.
    pub q0_bi: UnitQuaternion<f64>,
    /// Initial body rate \[rad/s\].
    pub omega0_b: Vector3<f64>,
    /// Rotors.
    pub wheels: Vec<WheelHardware>,
    /// Sensors.
    pub sensors: SensorSuite,
    /// Magnetorquer limits.
    pub magnetorquers: MagnetorquerParams,
    /// Geomagnetic model.
    pub magnetic_model: ModelKind,
    /// Space weather for the atmosphere.
    pub space_weather: SpaceWeather,
    /// Which disturbances act.
    pub disturbances: DisturbanceSwitches,
    /// Gas–surface model.
    pub aero: AeroParams,
    /// Ray-tracing resolution of the panel model.
    pub resolution: Resolution,
    /// Albedo for the sun sensor.
    pub albedo: AlbedoParams,
    /// Eclipse margins.
    pub eclipse: EclipseParams,
    /// Battery, panels and loads (`None`: no power model, `battery_level` not published).
    pub power: Option<PowerParams>,
    /// Period of the slow environment models (field, density, Sun) \[s\]: a whole number of
    /// steps; a period at or below `dt_s` evaluates them every step (default
    /// [`DEFAULT_ENVIRONMENT_UPDATE_PERIOD_S`]). See the crate documentation for the
    /// interpolation and its error.
    pub environment_update_period_s: f64,
}

/// Default period of the slow environment models \[s\] (crate documentation: |ΔB| ≤ 5 nT,
/// |Δρ|/ρ ≤ 1e-4 at this period).
pub const DEFAULT_ENVIRONMENT_UPDATE_PERIOD_S: f64 = 10.0;

/// What the flight software asks of the hardware at the end of a step (thesis table 9: sensor
/// flags, magnetometer choice, deployment flags; actuators off in low power). Applied by
/// [`Plant::apply_requests`] and taking effect from the next step on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DeviceRequests {
    /// Coarse gyro powered.
    pub gyro_coarse: bool,
    /// Precise gyro powered.
    pub gyro_precise: bool,
    /// Sun sensor powered.
    pub sun_sensor: bool,
    /// Inner magnetometer powered.
    pub mag_inner: bool,
    /// Outer magnetometer powered.
    pub mag_outer: bool,
    /// Star tracker powered.
    pub star_tracker: bool,
    /// Magnetorquers powered.
    pub magnetorquers: bool,
    /// Reaction wheels powered (cleared: every rotor unpowered, friction spin-down).
    pub wheels: bool,
    /// Deploy the solar panels (`solar_panels_flag`).
    pub deploy_panels: bool,
    /// Deploy the outer magnetometer (`outer_mag_deploy_flag`).
    pub deploy_outer_mag: bool,
    /// The platform sheds to its survival load (`[power] loads.survival_base_w`).
    pub survival: bool,
}

/// A deployable part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Deployable {
    /// The two solar wings.
    SolarPanels,
    /// The outer magnetometer's boom.
    OuterMagnetometer,
}

/// Power figures of the last step \[W\].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PowerSample {
    /// Solar generation.
    pub generation_w: f64,
    /// Total load.
    pub load_w: f64,
}

/// The environment at the spacecraft at one instant (all GCI unless named).
#[derive(Debug, Clone, Copy)]
struct EnvironmentSample {
    r_gci_m: Vector3<f64>,
    v_gci_m_s: Vector3<f64>,
    sun_gci: Vector3<f64>,
    sun_distance_m: f64,
    in_eclipse: bool,
    b_gci_t: Vector3<f64>,
    density_kg_m3: f64,
}

/// The slow part of the environment (time and orbit position only), evaluated at the nodes.
#[derive(Debug, Clone, Copy)]
struct SlowSample {
    /// Unit vector to the Sun, GCI.
    sun_gci: Vector3<f64>,
    sun_distance_m: f64,
    b_gci_t: Vector3<f64>,
    density_kg_m3: f64,
}

impl SlowSample {
    /// `self + (next − self) w`, the Sun direction renormalised; `self` exactly at `w = 0`.
    fn lerp(&self, next: &SlowSample, w: f64) -> SlowSample {
        if w == 0.0 {
            return *self;
        }
        let sun = self.sun_gci + (next.sun_gci - self.sun_gci) * w;
        SlowSample {
            sun_gci: sun / sun.norm(),
            sun_distance_m: self.sun_distance_m + (next.sun_distance_m - self.sun_distance_m) * w,
            b_gci_t: self.b_gci_t + (next.b_gci_t - self.b_gci_t) * w,
            density_kg_m3: self.density_kg_m3 + (next.density_kg_m3 - self.density_kg_m3) * w,
        }
    }
}

struct MountedWheel {
    hardware: WheelHardware,
    driver: WheelDriver,
    health: WheelHealth,
}

/// The plant. See the crate documentation.
pub struct Plant {
    setup: PlantSetup,
    step: u64,
    spacecraft: Spacecraft,
    wheels: Vec<MountedWheel>,
    magnetic: Model,
    /// NRLMSISE-00, keeping the terms that change once a day between steps (same bits).
    atmosphere: Evaluator,
    panels: Vec<Panel>,
    deployed: bool,
    gyro_coarse: Option<Gyro>,
    gyro_precise: Option<Gyro>,
    sun_sensor: Option<SunSensor>,
    mag_inner: Option<Magnetometer>,
    mag_outer: Option<Magnetometer>,
    star_tracker: Option<StarTracker>,
    /// Devices switched off, sorted.
    off: Vec<Device>,
    /// Magnetorquer state of the last step: magnetometers are unusable while it is active.
    torquers_active: bool,
    /// Torques of the last `advance`, for the truth record: gg, aero, srp, mtq.
    last_torques: [Vector3<f64>; 4],
    env: Option<(u64, EnvironmentSample)>,
    /// Steps between two nodes of the slow models (1: every step).
    slow_period_steps: u64,
    /// Nodes `m` and `m + 1` of the slow models, with `m`.
    slow_nodes: Option<(u64, SlowSample, SlowSample)>,
    battery: Option<Battery>,
    /// Failed devices, sorted.
    failed: Vec<Device>,
    outer_mag_deployed: bool,
    /// Deployables whose deployment is scripted to fail, sorted.
    deploy_faults: Vec<Deployable>,
    wheels_powered: bool,
    /// The platform is shed to its survival base load.
    survival: bool,
    last_power: PowerSample,
}

/// Steps per node of the slow environment models: `period_s / dt_s`, a whole number ≥ 1
/// (a period at or below one step means every step).
fn slow_period_steps(period_s: f64, dt_s: f64) -> Result<u64, PlantError> {
    const FIELD: &str = "environment.update_period_s";
    if !(period_s.is_finite() && period_s >= 0.0) {
        return Err(config(FIELD, "expected a finite period >= 0 s"));
    }
    if period_s <= dt_s {
        return Ok(1);
    }
    let ratio = period_s / dt_s;
    let steps = ratio.round();
    if (ratio - steps).abs() > 1e-9 * ratio || steps > 1e9 {
        return Err(config(
            FIELD,
            format!("{period_s} s is not a whole number of {dt_s} s steps"),
        ));
    }
    Ok(steps as u64)
}

fn config(field: &str, message: impl std::fmt::Display) -> PlantError {
    PlantError::Config {
        field: field.into(),
        message: message.to_string(),
    }
}

impl Plant {
    /// Builds the plant.
    ///
    /// # Errors
    /// Any model that refuses its configuration, named by field; an epoch outside the magnetic
    /// model's validity; duplicate wheel ids.
    pub fn new(setup: PlantSetup) -> Result<Self, PlantError> {
        if !(setup.dt_s.is_finite() && setup.dt_s > 0.0) {
            return Err(config("simulation.dt_s", "expected a finite step > 0"));
        }
        if setup.rotor_substeps == 0 {
            return Err(config("simulation.rotor_substeps", "expected >= 1"));
        }
        let inertia = if setup.deployed {
            setup.inertia_deployed_b
        } else {
            setup.inertia_stowed_b
        };
        let mut spacecraft = Spacecraft::new(inertia, WheelCoupling::Exact)
            .map_err(|e| config("spacecraft.inertia", e))?;
        spacecraft.set_state(setup.q0_bi, setup.omega0_b);
        let magnetic = Model::from_kind(setup.magnetic_model, decimal_year(&setup.start))
            .map_err(|e| config("environment.magnetic_model", e))?;
        let seed = setup.seed;
        let build = |field: &str, e: adcs_sensors::SensorError| config(field, e);
        let sensors = &setup.sensors;
        let gyro_coarse = sensors
            .gyro_coarse
            .clone()
            .map(|p| Gyro::new(p, seed, "gyro_coarse"))
            .transpose()
            .map_err(|e| build("sensors.gyro_coarse", e))?;
        let gyro_precise = sensors
            .gyro_precise
            .clone()
            .map(|p| Gyro::new(p, seed, "gyro_precise"))
            .transpose()
            .map_err(|e| build("sensors.gyro_precise", e))?;
        let sun_sensor = sensors
            .sun_sensor
            .clone()
            .map(|p| SunSensor::new(p, seed, "sun_sensor"))
            .transpose()
            .map_err(|e| build("sensors.sun_sensor", e))?;
        let mag_inner = sensors
            .mag_inner
            .clone()
            .map(|p| Magnetometer::new(p, seed, "mag_inner"))
            .transpose()
            .map_err(|e| build("sensors.mag_inner", e))?;
        let mag_outer = sensors
            .mag_outer
            .clone()
            .map(|p| Magnetometer::new(p, seed, "mag_outer"))
            .transpose()
            .map_err(|e| build("sensors.mag_outer", e))?;
        let star_tracker = sensors
            .star_tracker
            .clone()
            .map(|p| StarTracker::new(p, seed, "star_tracker"))
            .transpose()
            .map_err(|e| build("sensors.star_tracker", e))?;
        let slow_period_steps = slow_period_steps(setup.environment_update_period_s, setup.dt_s)?;
        let deployed = setup.deployed;
        let mut plant = Self {
            step: 0,
            spacecraft,
            wheels: Vec::new(),
            magnetic,
            panels: Vec::new(),
            deployed,
            gyro_coarse,
            gyro_precise,
            sun_sensor,
            mag_inner,
            mag_outer,
            star_tracker,
            off: Vec::new(),
            torquers_active: false,
            last_torques: [Vector3::zeros(); 4],
            env: None,
            slow_period_steps,
            slow_nodes: None,
            battery: None,
            failed: Vec::new(),
            outer_mag_deployed: deployed,
            deploy_faults: Vec::new(),
            wheels_powered: true,
            survival: false,
            last_power: PowerSample::default(),
            atmosphere: Evaluator::new(),
            setup,
        };
        if let Some(p) = &plant.setup.power {
            p.validate().map_err(|e| config(&e.field, e.message))?;
            plant.battery = Some(
                Battery::new(p.capacity_wh, p.initial_level)
                    .map_err(|e| config(&e.field, e.message))?,
            );
        }
        plant.rebuild_panels()?;
        for hw in plant.setup.wheels.clone() {
            plant.mount_wheel(hw)?;
        }
        Ok(plant)
    }

    fn rebuild_panels(&mut self) -> Result<(), PlantError> {
        let mut geometry = self.setup.geometry;
        geometry.wings.state = if self.deployed {
            adcs_disturbances::WingState::Deployed
        } else {
            adcs_disturbances::WingState::Stowed
        };
        self.panels = geometry
            .panels()
            .map_err(|e| config("spacecraft.geometry", e))?;
        Ok(())
    }

    /// Current step number.
    pub fn step_number(&self) -> u64 {
        self.step
    }

    /// Simulated time of the current step.
    pub fn sim_time(&self) -> SimTime {
        SimTime::from_nanos(self.step_nanos(self.step))
    }

    fn step_nanos(&self, step: u64) -> i64 {
        // dt is validated finite and positive; steps are counted, never accumulated.
        (self.setup.dt_s * 1e9).round() as i64 * step as i64
    }

    /// The rigid body and its rotors.
    pub fn spacecraft(&self) -> &Spacecraft {
        &self.spacecraft
    }

    /// Ids of the mounted rotors, ascending.
    pub fn wheel_ids(&self) -> Vec<u32> {
        self.wheels.iter().map(|w| w.hardware.id).collect()
    }

    /// Hardware of a mounted rotor.
    pub fn wheel(&self, id: u32) -> Option<&WheelHardware> {
        self.wheels
            .iter()
            .find(|w| w.hardware.id == id)
            .map(|w| &w.hardware)
    }

    /// Mounts a rotor (at a step boundary).
    ///
    /// # Errors
    /// Duplicate id, more than [`MAX_WHEELS`] rotors, or invalid parameters.
    pub fn mount_wheel(&mut self, hw: WheelHardware) -> Result<(), PlantError> {
        if self.wheels.len() >= MAX_WHEELS {
            return Err(config(
                "devices.wheels",
                format!("at most {MAX_WHEELS} wheels are supported"),
            ));
        }
        let field = format!("devices.wheels.{}", hw.name);
        let driver = WheelDriver::new(hw.params.clone(), TorqueLoopParams::default_for(&hw.params))
            .map_err(|e| config(&field, e))?;
        let mut rotor = Rotor::new(
            RotorId(hw.id),
            hw.axis_b,
            hw.params.rotor_inertia_kg_m2,
            hw.transverse_inertia_kg_m2,
        );
        rotor.speed_rad_s = hw.initial_speed_rad_s;
        self.spacecraft
            .add_rotor(rotor)
            .map_err(|e| config(&field, e))?;
        let pos = self.wheels.partition_point(|w| w.hardware.id < hw.id);
        self.wheels.insert(
            pos,
            MountedWheel {
                hardware: hw,
                driver,
                health: WheelHealth::Nominal,
            },
        );
        Ok(())
    }

    /// Unmounts a rotor and returns its hardware; its momentum leaves the system (see
    /// `adcs_dynamics::Spacecraft::remove_rotor`).
    ///
    /// # Errors
    /// No such rotor.
    pub fn unmount_wheel(&mut self, id: u32) -> Result<WheelHardware, PlantError> {
        let idx = self
            .wheels
            .iter()
            .position(|w| w.hardware.id == id)
            .ok_or_else(|| config("wheel", format!("no wheel {id} is mounted")))?;
        self.spacecraft
            .remove_rotor(RotorId(id))
            .map_err(|e| config("wheel", e))?;
        Ok(self.wheels.remove(idx).hardware)
    }

    /// Sets a rotor's health (unpowered: friction spin-down; stuck: bearing seized).
    ///
    /// # Errors
    /// No such rotor.
    pub fn set_wheel_health(&mut self, id: u32, health: WheelHealth) -> Result<(), PlantError> {
        let w = self
            .wheels
            .iter_mut()
            .find(|w| w.hardware.id == id)
            .ok_or_else(|| config("wheel", format!("no wheel {id} is mounted")))?;
        w.health = health;
        w.driver.set_health(health);
        self.spacecraft
            .set_stuck(RotorId(id), health == WheelHealth::Stuck)
            .map_err(|e| config("wheel", e))?;
        Ok(())
    }

    /// Switches a device on or off.
    pub fn set_power(&mut self, device: Device, on: bool) {
        match (self.off.binary_search(&device), on) {
            (Ok(i), true) => {
                self.off.remove(i);
            }
            (Err(i), false) => self.off.insert(i, device),
            _ => {}
        }
    }

    fn is_on(&self, device: Device) -> bool {
        self.off.binary_search(&device).is_err() && self.failed.binary_search(&device).is_err()
    }

    /// A device fails (timeline fault): no measurement, no torque, availability bit cleared.
    pub fn fail_device(&mut self, device: Device) {
        if let Err(i) = self.failed.binary_search(&device) {
            self.failed.insert(i, device);
        }
    }

    /// A failed device works again.
    pub fn recover_device(&mut self, device: Device) {
        if let Ok(i) = self.failed.binary_search(&device) {
            self.failed.remove(i);
        }
    }

    /// Scripts the failure of a deployment: later requests to deploy `part` do nothing.
    pub fn set_deploy_fault(&mut self, part: Deployable) {
        if let Err(i) = self.deploy_faults.binary_search(&part) {
            self.deploy_faults.insert(i, part);
        }
    }

    /// Sets the battery's state of charge (scripted low-power event); no effect without a power
    /// model.
    pub fn set_battery_level(&mut self, level: f64) {
        if let Some(b) = &mut self.battery {
            b.set_level(level);
        }
    }

    /// The battery's state of charge, if modelled.
    pub fn battery_level(&self) -> Option<f64> {
        self.battery.as_ref().map(Battery::level)
    }

    /// Generation and load of the last step.
    pub fn last_power(&self) -> PowerSample {
        self.last_power
    }

    /// Whether the outer magnetometer's boom is deployed.
    pub fn outer_mag_deployed(&self) -> bool {
        self.outer_mag_deployed
    }

    /// Applies the flight software's device requests (powers, deployments) at the end of a step.
    ///
    /// # Errors
    /// Invalid deployed inertia or geometry.
    pub fn apply_requests(&mut self, r: &DeviceRequests) -> Result<(), PlantError> {
        for (device, on) in [
            (Device::GyroCoarse, r.gyro_coarse),
            (Device::GyroPrecise, r.gyro_precise),
            (Device::SunSensor, r.sun_sensor),
            (Device::MagInner, r.mag_inner),
            (Device::MagOuter, r.mag_outer),
            (Device::StarTracker, r.star_tracker),
            (Device::Magnetorquers, r.magnetorquers),
        ] {
            self.set_power(device, on);
        }
        self.wheels_powered = r.wheels;
        self.survival = r.survival;
        if r.deploy_panels {
            self.deploy_part(Deployable::SolarPanels)?;
        }
        if r.deploy_outer_mag {
            self.deploy_part(Deployable::OuterMagnetometer)?;
        }
        Ok(())
    }

    /// Deploys one part unless its deployment is scripted to fail; returns whether it is out.
    ///
    /// # Errors
    /// Invalid deployed inertia or geometry.
    pub fn deploy_part(&mut self, part: Deployable) -> Result<bool, PlantError> {
        if self.deploy_faults.binary_search(&part).is_ok() {
            return Ok(match part {
                Deployable::SolarPanels => self.deployed,
                Deployable::OuterMagnetometer => self.outer_mag_deployed,
            });
        }
        match part {
            Deployable::SolarPanels => self.deploy_panels()?,
            Deployable::OuterMagnetometer => self.outer_mag_deployed = true,
        }
        Ok(true)
    }

    /// Deploys the solar panels and the outer magnetometer (each unless scripted to fail): see
    /// [`Plant::deploy_part`].
    ///
    /// # Errors
    /// Invalid deployed inertia or geometry.
    pub fn deploy(&mut self) -> Result<(), PlantError> {
        self.deploy_part(Deployable::SolarPanels)?;
        self.deploy_part(Deployable::OuterMagnetometer)?;
        Ok(())
    }

    /// Deploys the solar panels: inertia and geometry switch to the deployed values. The body
    /// rate is set so that angular momentum is conserved.
    fn deploy_panels(&mut self) -> Result<(), PlantError> {
        if self.deployed {
            return Ok(());
        }
        let h_b = self.spacecraft.angular_momentum_b();
        let h_w = self.spacecraft.wheel_momentum_b();
        self.spacecraft
            .set_hub_inertia(self.setup.inertia_deployed_b)
            .map_err(|e| config("spacecraft.inertia_deployed_kg_m2", e))?;
        // J ω + H_w = H: the body slows as its inertia grows (exact for stuck-free rotors up to
        // the tiny axial term J∥ w·ω, which the next step's dynamics carries on).
        if let Some(inv) = self.spacecraft.inertia().try_inverse() {
            let q = *self.spacecraft.attitude();
            self.spacecraft.set_state(q, inv * (h_b - h_w));
        }
        self.deployed = true;
        self.rebuild_panels()
    }

    /// Whether the panels are deployed.
    pub fn deployed(&self) -> bool {
        self.deployed
    }

    /// The slow models evaluated at step `k` (full rate: no interpolation).
    fn slow_sample(&mut self, k: u64) -> Result<SlowSample, PlantError> {
        let t = SimTime::from_nanos(self.step_nanos(k));
        let state = self.setup.orbit.state_at(t);
        let epoch = self.setup.orbit.epoch_at(t);
        // One Julian date for GMST and the Sun (what `gmst_rad` and `sun_gci` compute each).
        let jd = julian_date(&epoch);
        let gmst = gmst82_rad(jd.jd0_days, jd.day_fraction);
        let (sun_unit_gci, sun_distance_m) = sun_unit_and_distance_from_jd(&jd);
        let r_ecef = frames::gci_to_ecef_position(&state.r_gci_m, gmst);
        let b_ecef = self
            .magnetic
            .field_ecef(&r_ecef, decimal_year(&epoch))
            .map_err(|e| model_err(k, "geomagnetic field")(&e))?;
        let b_gci = frames::gci_to_ecef_matrix(gmst).transpose() * b_ecef;
        let density_kg_m3 = if self.setup.disturbances.aerodynamic {
            let geo = frames::ecef_to_geodetic(&r_ecef);
            let (lat, lon) = (geo.lat_rad.to_degrees(), geo.lon_rad.to_degrees());
            let ut = ut_seconds_of_day(&epoch);
            let doy = day_of_year(&epoch).floor() as u16;
            let w = self.setup.space_weather;
            let mut input = Input::new(
                doy,
                ut,
                geo.alt_m / 1e3,
                lat,
                lon,
                w.f107a_sfu,
                w.f107_sfu,
                w.ap,
            );
            input.lst_h = local_solar_time_h(ut, lon);
            self.atmosphere
                .evaluate(&input, &Switches::default())
                .map_err(|e| model_err(k, "NRLMSISE-00")(&e))?
                .rho_kg_m3()
        } else {
            0.0
        };
        Ok(SlowSample {
            sun_gci: sun_unit_gci,
            sun_distance_m,
            b_gci_t: b_gci,
            density_kg_m3,
        })
    }

    /// The slow models at step `k`: evaluated (period of one step) or interpolated between the
    /// nodes around `k` (see the crate documentation).
    fn slow_at(&mut self, k: u64) -> Result<SlowSample, PlantError> {
        let period = self.slow_period_steps;
        if period <= 1 {
            return self.slow_sample(k);
        }
        let m = k / period;
        let nodes = match self.slow_nodes {
            Some(n) if n.0 == m => n,
            Some((prev, _, next)) if prev + 1 == m => {
                (m, next, self.slow_sample((m + 1) * period)?)
            }
            _ => (
                m,
                self.slow_sample(m * period)?,
                self.slow_sample((m + 1) * period)?,
            ),
        };
        self.slow_nodes = Some(nodes);
        let w = (k - m * period) as f64 / period as f64;
        Ok(nodes.1.lerp(&nodes.2, w))
    }

    fn environment(&mut self) -> Result<EnvironmentSample, PlantError> {
        if let Some((step, env)) = self.env
            && step == self.step
        {
            return Ok(env);
        }
        let k = self.step;
        let state = self.setup.orbit.state_at(self.sim_time());
        let slow = self.slow_at(k)?;
        let sun = SunPosition {
            unit_gci: slow.sun_gci,
            distance_m: slow.sun_distance_m,
            // Not read by the eclipse test.
            ecliptic_longitude_rad: f64::NAN,
            right_ascension_rad: f64::NAN,
            declination_rad: f64::NAN,
        };
        let shadow = eclipse(&state.r_gci_m, &sun, &self.setup.eclipse);
        let env = EnvironmentSample {
            r_gci_m: state.r_gci_m,
            v_gci_m_s: state.v_gci_m_s,
            sun_gci: slow.sun_gci,
            sun_distance_m: slow.sun_distance_m,
            in_eclipse: shadow.eclipse,
            b_gci_t: slow.b_gci_t,
            density_kg_m3: slow.density_kg_m3,
        };
        self.env = Some((k, env));
        Ok(env)
    }

    /// The measurements and truth of the current step `k`.
    ///
    /// # Errors
    /// A model that refuses its state (for example the magnetic model past its validity).
    pub fn sense(&mut self) -> Result<(SensorFrame, Vec<WheelTelemetry>, Truth), PlantError> {
        let k = self.step;
        let env = self.environment()?;
        let dt = self.setup.dt_s;
        let q = *self.spacecraft.attitude();
        let omega = *self.spacecraft.body_rate();
        let sun_b = to_body(&q, &env.sun_gci);
        let b_b = to_body(&q, &env.b_gci_t);
        let t_ns = self.step_nanos(k);

        let mut frame = SensorFrame {
            step: k,
            t_ns,
            r_gci_m: env.r_gci_m.into(),
            v_gci_m_s: env.v_gci_m_s.into(),
            valid: SensorFrame::VALID_ORBIT,
            ..SensorFrame::default()
        };
        let sensor_err = |name| model_err(k, name);
        // Every sensor is sampled every step, on or off, so that its noise stream stays aligned
        // whatever the power schedule (a device never shifts another's noise either).
        if let Some(g) = &mut self.gyro_coarse {
            let m = g
                .measure(dt, &omega)
                .map_err(|e| sensor_err("gyro_coarse")(&e))?;
            if self.is_on(Device::GyroCoarse) {
                frame.gyro_coarse_rad_s = m.into();
                frame.valid |= SensorFrame::VALID_GYRO_COARSE;
            }
        }
        if let Some(g) = &mut self.gyro_precise {
            let m = g
                .measure(dt, &omega)
                .map_err(|e| sensor_err("gyro_precise")(&e))?;
            if self.is_on(Device::GyroPrecise) {
                frame.gyro_precise_rad_s = m.into();
                frame.valid |= SensorFrame::VALID_GYRO_PRECISE;
            }
        }
        if let Some(s) = &mut self.sun_sensor {
            let a = albedo(&env.r_gci_m, &env.sun_gci, &self.setup.albedo)
                .map_err(|e| sensor_err("albedo")(&e))?;
            // At most one source (the Earth's albedo), on the stack: no allocation per step.
            let albedo_source = (a.irradiance_ratio > 0.0).then(|| LightSource {
                direction_b: Unit::new_normalize(to_body(&q, &a.direction_to_source)),
                irradiance_rel: a.irradiance_ratio,
            });
            let sources = albedo_source.as_slice();
            let au = adcs_environment::constants::AU_M / env.sun_distance_m;
            let reading = s
                .measure(&SunSensorInputs {
                    sun_dir_b: sun_b,
                    sun_irradiance_rel: au * au,
                    in_eclipse: env.in_eclipse,
                    albedo: sources,
                })
                .map_err(|e| sensor_err("sun_sensor")(&e))?;
            if let Some(r) = reading
                && self.is_on(Device::SunSensor)
            {
                frame.sun_b = r.sun_dir_b.into_inner().into();
                frame.valid |= SensorFrame::VALID_SUN;
            }
        }
        let conditions = MagnetometerConditions {
            torquers_active: self.torquers_active,
            deployed: self.outer_mag_deployed,
        };
        if let Some(m) = &mut self.mag_inner {
            let r = m
                .measure(dt, &b_b, conditions)
                .map_err(|e| sensor_err("mag_inner")(&e))?;
            if let Some(b) = r
                && self.is_on(Device::MagInner)
            {
                frame.mag_inner_t = b.into();
                frame.valid |= SensorFrame::VALID_MAG_INNER;
            }
        }
        if let Some(m) = &mut self.mag_outer {
            let r = m
                .measure(dt, &b_b, conditions)
                .map_err(|e| sensor_err("mag_outer")(&e))?;
            if let Some(b) = r
                && self.is_on(Device::MagOuter)
            {
                frame.mag_outer_t = b.into();
                frame.valid |= SensorFrame::VALID_MAG_OUTER;
            }
        }
        if let Some(st) = &mut self.star_tracker {
            let r = st
                .measure(dt, &q, Some(&sun_b), &omega)
                .map_err(|e| sensor_err("star_tracker")(&e))?;
            if let Some(qm) = r
                && self.is_on(Device::StarTracker)
            {
                frame.star_tracker_q = to_thesis(&qm);
                frame.valid |= SensorFrame::VALID_STAR_TRACKER;
            }
        }

        if let Some(b) = &self.battery {
            frame.battery_level = b.level();
            frame.valid |= SensorFrame::VALID_POWER;
        }
        frame.status = self.status_bits();
        frame.valid |= SensorFrame::VALID_STATUS;

        let telemetry = self
            .spacecraft
            .rotors()
            .iter()
            .zip(&self.wheels)
            .map(|(r, w)| WheelTelemetry {
                step: k,
                wheel_id: w.hardware.id,
                status: health_code(w.health),
                valid: WheelTelemetry::VALID_SPEED,
                _pad: 0,
                speed_rad_s: r.speed_rad_s,
                momentum_nms: r.axial_momentum_nms(&omega, WheelCoupling::Exact),
            })
            .collect();

        let mut truth = Truth {
            step: k,
            t_ns,
            q_true_bi: to_thesis(&q),
            omega_true_b_rad_s: omega.into(),
            r_gci_m: env.r_gci_m.into(),
            v_gci_m_s: env.v_gci_m_s.into(),
            b_true_b_t: b_b.into(),
            sun_true_b: sun_b.into(),
            torque_gg_b_nm: self.last_torques[0].into(),
            torque_aero_b_nm: self.last_torques[1].into(),
            torque_mtq_b_nm: self.last_torques[3].into(),
            h_total_i_nms: self.spacecraft.angular_momentum_inertial().into(),
            eclipse: u32::from(env.in_eclipse),
            n_wheels: self.wheels.len() as u32,
            valid: Truth::VALID_TRUTH,
            ..Truth::default()
        };
        for (i, r) in self.spacecraft.rotors().iter().enumerate() {
            truth.wheel_ids[i] = r.id.0;
            truth.wheel_speeds_rad_s[i] = r.speed_rad_s;
        }
        Ok((frame, telemetry, truth))
    }

    /// Availability bits of [`SensorFrame::status`].
    fn status_bits(&self) -> u32 {
        let s = &self.setup.sensors;
        let ok = |fitted: bool, d: Device| fitted && self.failed.binary_search(&d).is_err();
        let mut bits = 0;
        for (fitted, device, bit) in [
            (
                s.gyro_coarse.is_some(),
                Device::GyroCoarse,
                SensorFrame::STATUS_GYRO_COARSE,
            ),
            (
                s.gyro_precise.is_some(),
                Device::GyroPrecise,
                SensorFrame::STATUS_GYRO_PRECISE,
            ),
            (
                s.sun_sensor.is_some(),
                Device::SunSensor,
                SensorFrame::STATUS_SUN_SENSOR,
            ),
            (
                s.mag_inner.is_some(),
                Device::MagInner,
                SensorFrame::STATUS_MAG_INNER,
            ),
            (
                s.mag_outer.is_some() && self.outer_mag_deployed,
                Device::MagOuter,
                SensorFrame::STATUS_MAG_OUTER,
            ),
            (
                s.star_tracker.is_some(),
                Device::StarTracker,
                SensorFrame::STATUS_STAR_TRACKER,
            ),
            (
                true,
                Device::Magnetorquers,
                SensorFrame::STATUS_MAGNETORQUERS,
            ),
        ] {
            if ok(fitted, device) {
                bits |= bit;
            }
        }
        if self.outer_mag_deployed {
            bits |= SensorFrame::STATUS_OUTER_MAG_DEPLOYED;
        }
        if self.deployed {
            bits |= SensorFrame::STATUS_SOLAR_PANELS_DEPLOYED;
        }
        bits
    }

    /// The load of what is powered \[W\], summed in a fixed order.
    fn load_w(&self, p: &PowerParams) -> f64 {
        let l = &p.loads;
        let s = &self.setup.sensors;
        let mut load = if self.survival {
            l.survival_base_w.unwrap_or(l.base_w)
        } else {
            l.base_w
        };
        for (fitted, device, w) in [
            (s.gyro_coarse.is_some(), Device::GyroCoarse, l.gyro_coarse_w),
            (
                s.gyro_precise.is_some(),
                Device::GyroPrecise,
                l.gyro_precise_w,
            ),
            (s.sun_sensor.is_some(), Device::SunSensor, l.sun_sensor_w),
            (s.mag_inner.is_some(), Device::MagInner, l.mag_inner_w),
            (s.mag_outer.is_some(), Device::MagOuter, l.mag_outer_w),
            (
                s.star_tracker.is_some(),
                Device::StarTracker,
                l.star_tracker_w,
            ),
        ] {
            if fitted && self.is_on(device) {
                load += w;
            }
        }
        if self.torquers_active {
            load += l.magnetorquers_w;
        }
        if self.wheels_powered {
            for w in &self.wheels {
                if w.health == WheelHealth::Nominal {
                    load += l.wheel_w;
                }
            }
        }
        load
    }

    /// Integrates from step `k` to `k+1` under the commands of step `k`.
    ///
    /// `wheel_commands` may be in any order and need not name every rotor: a rotor without a
    /// valid command this step is unpowered for the step (its node is absent or silent).
    /// `dipole_am2` is the magnetorquer dipole (`None`: coils off).
    ///
    /// # Errors
    /// A model that refuses its state, or a non-finite command.
    pub fn advance(
        &mut self,
        wheel_commands: &[WheelCommand],
        dipole_am2: Option<Vector3<f64>>,
    ) -> Result<(), PlantError> {
        let k = self.step;
        let env = self.environment()?;
        let q = *self.spacecraft.attitude();
        let r_b = to_body(&q, &env.r_gci_m);
        let mut gg = Vector3::zeros();
        if self.setup.disturbances.gravity_gradient {
            gg = gravity_gradient_torque_from_position(self.spacecraft.hub_inertia(), &r_b)
                .map_err(|e| model_err(k, "gravity gradient")(&e))?;
        }
        let mut aero = Vector3::zeros();
        if self.setup.disturbances.aerodynamic && env.density_kg_m3 > 0.0 {
            let v_rel_gci =
                adcs_disturbances::aero::relative_velocity(&env.r_gci_m, &env.v_gci_m_s);
            let v_rel_b = to_body(&q, &v_rel_gci);
            aero = aero_force_torque(
                &self.panels,
                &v_rel_b,
                env.density_kg_m3,
                &self.setup.aero,
                self.setup.resolution,
            )
            .map_err(|e| model_err(k, "aerodynamics")(&e))?
            .torque_b_nm;
        }
        let mut srp = Vector3::zeros();
        if self.setup.disturbances.solar_radiation && !env.in_eclipse {
            let sun_b_m = to_body(&q, &(env.sun_gci * env.sun_distance_m));
            srp = srp_force_torque(&self.panels, &sun_b_m, false, self.setup.resolution)
                .map_err(|e| model_err(k, "solar radiation pressure")(&e))?
                .torque_b_nm;
        }
        let mut mtq = Vector3::zeros();
        self.torquers_active = false;
        if let Some(m) = dipole_am2
            && self.is_on(Device::Magnetorquers)
        {
            if m.iter().any(|v| !v.is_finite()) {
                return Err(model_err(k, "magnetorquers")(&"non-finite dipole command"));
            }
            let m = self.setup.magnetorquers.saturate_per_axis(&m);
            mtq = magnetic_torque(&m, &to_body(&q, &env.b_gci_t));
            self.torquers_active = m.norm() > 0.0;
        }
        let external = gg + aero + srp + mtq;
        self.last_torques = [gg, aero, srp, mtq];
        if let (Some(p), Some(_)) = (&self.setup.power, &self.battery) {
            let panels = if self.deployed {
                &p.panels_deployed
            } else {
                &p.panels_stowed
            };
            let au = adcs_environment::constants::AU_M / env.sun_distance_m;
            let generation = generation_w(
                panels,
                &to_body(&q, &env.sun_gci),
                p.solar_constant_w_m2 * au * au,
                env.in_eclipse,
            );
            let load = self.load_w(p);
            if let Some(b) = &mut self.battery {
                b.step(self.setup.dt_s, generation, load);
            }
            self.last_power = PowerSample {
                generation_w: generation,
                load_w: load,
            };
        }

        // Commands by rotor index; a missing command means unpowered for this step.
        let mut commanded: [Option<f64>; MAX_WHEELS] = [None; MAX_WHEELS];
        for c in wheel_commands {
            // Wheels switched off (low power): every rotor unpowered, whatever its node says.
            if !self.wheels_powered || c.valid & WheelCommand::VALID_TORQUE == 0 {
                continue;
            }
            if !c.torque_cmd_nm.is_finite() {
                return Err(model_err(k, "wheel command")(&format!(
                    "wheel {}: torque {} is not finite",
                    c.wheel_id, c.torque_cmd_nm
                )));
            }
            if let Some(i) = self.wheels.iter().position(|w| w.hardware.id == c.wheel_id) {
                commanded[i] = Some(c.torque_cmd_nm);
            }
        }
        let h = self.setup.dt_s / f64::from(self.setup.rotor_substeps);
        let wheels = &mut self.wheels;
        let mut driver_error = None;
        self.spacecraft
            .step_with(self.setup.dt_s, self.setup.rotor_substeps, |_, sc, out| {
                out.external_b = external;
                for (i, ((u, r), w)) in out
                    .motor_nm
                    .iter_mut()
                    .zip(sc.rotors())
                    .zip(wheels.iter_mut())
                    .enumerate()
                {
                    let cmd = match (w.health, commanded[i]) {
                        (WheelHealth::Nominal, Some(c)) => c,
                        _ => 0.0,
                    };
                    // An uncommanded healthy wheel is unpowered this step: friction only.
                    let unpowered = w.health == WheelHealth::Nominal && commanded[i].is_none();
                    if unpowered {
                        w.driver.set_health(WheelHealth::Unpowered);
                    } else {
                        w.driver.set_health(w.health);
                    }
                    *u = match w.driver.step(h, cmd, r.speed_rad_s) {
                        Ok(o) => o.motor_torque_nm,
                        Err(e) => {
                            driver_error.get_or_insert(e.to_string());
                            0.0
                        }
                    };
                }
            })
            .map_err(|e| model_err(k, "dynamics")(&e))?;
        if let Some(e) = driver_error {
            return Err(model_err(k, "wheel driver")(&e));
        }
        self.step += 1;
        Ok(())
    }
}

/// The telemetry's health code of a rotor, as the bus enum [`adcs_messages::WheelHealth`]
/// defines it (`Removed` has no bus value of its own and reads `Ok`).
fn health_code(h: WheelHealth) -> u32 {
    use adcs_messages::WheelHealth as Bus;
    u32::from(match h {
        WheelHealth::Nominal | WheelHealth::Removed => Bus::Ok,
        WheelHealth::Unpowered => Bus::Unpowered,
        WheelHealth::Stuck => Bus::Stuck,
    })
}

#[cfg(test)]
mod tests;
