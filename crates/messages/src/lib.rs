//! Attitude-bus message types and the one service table of the ADCS simulator.
//!
//! # What is modelled
//! The decentralized architecture of thesis chapter 9 (fig. 45): independent processes (plant,
//! attitude determination `ads`, one `wheel` process per reaction wheel, magnetorquer `mtq`, mode
//! manager `modes`, `recorder`) exchange fixed-layout messages over zero-copy shared memory
//! (iceoryx2, crate `adcs-bus`) or, in one process, by direct calls. This crate is the
//! machine-readable contract between them: the message structs and [`SERVICES`], the table that
//! says which type flows on which named connection and with which limits.
//!
//! # Conventions
//! - Every message is `#[repr(C)]` plain old data (`u64`, `i64`, `u32`, `f64`, fixed arrays), `Copy`,
//!   with explicit zeroed `_pad` fields so there are no implicit padding bytes (a test checks
//!   `size_of` equals the sum of the field sizes, so the bytes on the bus are fully defined).
//! - Every message starts with `step: u64`, the lockstep step it belongs to; consumers match inputs
//!   by step, never "latest sample" (docs/design-notes.md §4).
//! - Every message has a `valid: u32` bit set: absent data is a cleared bit, never zeros that look
//!   like data. The bits of each message are constants in the message's `impl` block.
//! - Enumerations travel as `u32`; [`WheelHealth`], [`AnnounceAction`] and [`MembershipChange`]
//!   convert with `TryFrom<u32>`, which fails on unknown values.
//! - SI units with unit suffixes; quaternions are the thesis scalar-last `[q1, q2, q3, q4]`
//!   (eq. 7, attitude matrix eq. 9, body ← inertial for `_bi`). Simulated time is integer
//!   nanoseconds since the scenario start (`t_ns`), never an accumulated float.
//! - Each type has a versioned name (`"adcs::AttitudeBus::v1"`) and a layout hash: FNV-1a 64 of
//!   the text of its field list (name and type of every field, in order). iceoryx2 checks only the
//!   type name, size and alignment of a payload; `adcs-bus` also checks the layout hash when a
//!   service is opened, so a reordered or retyped field is refused even at equal size.
//!
//! # Limitations
//! - The hash covers field names and type *spellings*: renaming a field changes the hash (on
//!   purpose), but an alias type with another spelling would too.
//! - `main_mode` and the sub-machine states of [`ModeState`] are raw `u32`: their transitions belong
//!   to the mode-manager crate (thesis chapter 11, tables 9–11); [`main_mode`] names the main
//!   machine's states and [`mode_flags`] the flags.
//! - At most [`MAX_WHEELS`] = 16 wheels (fixed arrays in [`Truth`]).
//!
//! # Example
//! ```
//! use adcs_messages::{BusMessage, Service, WheelCommand, service_name};
//! let cmd = WheelCommand {
//!     step: 7,
//!     wheel_id: 3,
//!     valid: WheelCommand::VALID_TORQUE,
//!     torque_cmd_nm: 1.0e-3,
//! };
//! assert_eq!(cmd.step(), 7);
//! assert_eq!(WheelCommand::TYPE_NAME, "adcs::WheelCommand::v1");
//! assert_eq!(service_name(Service::WheelCommand, Some(3)).unwrap(), "adcs/wheel/3/command");
//! ```

use core::fmt;

pub mod cdr;
pub mod contract;

/// The bits of [`ModeState::flags`]: what the mode manager (thesis ch. 11, tables 9–11) asks
/// of the other nodes and of the platform, and the on-board states it echoes.
pub mod mode_flags {
    /// [`ModeState::flags`](crate::ModeState::flags): the magnetorquers shall detumble.
    pub const FLAG_DETUMBLING: u32 = 1 << 0;
    /// [`ModeState::flags`](crate::ModeState::flags): the wheels shall regulate the attitude.
    pub const FLAG_REGULATION: u32 = 1 << 1;
    /// [`ModeState::flags`](crate::ModeState::flags): the magnetorquers may desaturate the wheels.
    pub const FLAG_DESATURATION: u32 = 1 << 2;
    /// `solar_panels_flag`: deploy the solar panels.
    pub const FLAG_SOLAR_PANELS: u32 = 1 << 3;
    /// `outer_mag_deploy_flag`: deploy the outer magnetometer.
    pub const FLAG_OUTER_MAG_DEPLOY: u32 = 1 << 4;
    /// `dynamic_control_flag`: dynamic gains (ωn 0.1 rad/s, ζ 1.5) instead of cruise (0.01, 3).
    pub const FLAG_DYNAMIC_CONTROL: u32 = 1 << 5;
    /// `sun_sensor_flag`.
    pub const FLAG_SUN_SENSOR: u32 = 1 << 6;
    /// `star_tracker_flag`.
    pub const FLAG_STAR_TRACKER: u32 = 1 << 7;
    /// `coarse_gyro_flag`.
    pub const FLAG_COARSE_GYRO: u32 = 1 << 8;
    /// `precise_gyro_flag`.
    pub const FLAG_PRECISE_GYRO: u32 = 1 << 9;
    /// `inner_magnetometer_flag` (table 9 prints `inner_magnetorquer_flag`).
    pub const FLAG_INNER_MAG: u32 = 1 << 10;
    /// `outer_magnetometer_flag`.
    pub const FLAG_OUTER_MAG: u32 = 1 << 11;
    /// The magnetorquers are powered (machine f in its loop state).
    pub const FLAG_MAGNETORQUERS: u32 = 1 << 12;
    /// The reaction wheels are powered (cleared in low power).
    pub const FLAG_WHEELS: u32 = 1 << 13;
    /// `sar_ready_flag`.
    pub const FLAG_SAR_READY: u32 = 1 << 14;
    /// `ready_flag`.
    pub const FLAG_READY: u32 = 1 << 15;
    /// `mission_mode`.
    pub const FLAG_MISSION_MODE: u32 = 1 << 16;
    /// `sar_status` (the OBC's input, echoed for the record).
    pub const FLAG_SAR_STATUS: u32 = 1 << 17;
    /// `eclipse_status` (on-board, echoed for the record).
    pub const FLAG_ECLIPSE: u32 = 1 << 18;
    /// `pre_eclipse_status` (on-board, echoed for the record).
    pub const FLAG_PRE_ECLIPSE: u32 = 1 << 19;
    /// Survival: the ADCS is in a "no power" state (machine a in
    /// `adcs_fsw::modes::machines::SURVIVAL_STATES`) and asks the platform to shed to its survival load
    /// (`[power] loads.survival_base_w`).
    pub const FLAG_SURVIVAL: u32 = 1 << 20;

    /// Every flag, in bit order, with what it means in words (a report's or a log's label).
    pub const NAMES: [(u32, &str); 21] = [
        (FLAG_DETUMBLING, "detumbling (B-dot, magnetorquers)"),
        (FLAG_REGULATION, "PD regulation (wheels)"),
        (FLAG_DESATURATION, "desaturation (magnetorquers)"),
        (FLAG_SOLAR_PANELS, "deploy the solar panels"),
        (FLAG_OUTER_MAG_DEPLOY, "deploy the outer magnetometer"),
        (FLAG_DYNAMIC_CONTROL, "dynamic control gains"),
        (FLAG_SUN_SENSOR, "sun sensor"),
        (FLAG_STAR_TRACKER, "star tracker"),
        (FLAG_COARSE_GYRO, "coarse gyroscope"),
        (FLAG_PRECISE_GYRO, "precise gyroscope"),
        (FLAG_INNER_MAG, "inner magnetometer"),
        (FLAG_OUTER_MAG, "outer magnetometer"),
        (FLAG_MAGNETORQUERS, "magnetorquers powered"),
        (FLAG_WHEELS, "wheels powered"),
        (FLAG_SAR_READY, "SAR ready"),
        (FLAG_READY, "ready"),
        (FLAG_MISSION_MODE, "mission mode"),
        (FLAG_SAR_STATUS, "SAR status"),
        (FLAG_ECLIPSE, "eclipse"),
        (FLAG_PRE_ECLIPSE, "pre-eclipse"),
        (FLAG_SURVIVAL, "survival"),
    ];

    /// The flags that choose the control law in force (thesis table 10), in that order.
    pub const CONTROL_LAWS: [u32; 3] = [FLAG_DETUMBLING, FLAG_REGULATION, FLAG_DESATURATION];

    /// The label of flag `bit` ([`NAMES`]); `None` for a value that is not one flag.
    pub fn name(bit: u32) -> Option<&'static str> {
        NAMES.iter().find(|(b, _)| *b == bit).map(|(_, n)| *n)
    }
}

/// The states of the main attitude machine in [`ModeState::main_mode`] as thesis figs 69–70
/// label them: `a` and a code whose tens are the parent state (fig. 69) and whose units are the
/// child state inside the regulating parents 2x–4x (fig. 70). Both mode managers use this
/// coding (the minimal one its states 0, 10 and 20).
pub mod main_mode {
    /// The parent states (the code's tens) and their names.
    pub const PARENTS: [(u32, &str); 5] = [
        (0, "stand-by"),
        (1, "detumbling"),
        (2, "regulation possible"),
        (3, "deploying"),
        (4, "ready"),
    ];

    /// The child states of the regulating parents 2x–4x (the code's units) and their names.
    pub const CHILDREN: [(u32, &str); 3] =
        [(0, "regulation off"), (1, "regulation on"), (2, "no power")];

    /// The first parent whose states have children ([`CHILDREN`]).
    pub const FIRST_REGULATING_PARENT: u32 = 2;

    /// The state's label, `a20 regulation possible, regulation off`; `a<code>` alone for a code
    /// the machine does not have, `?` for a child it does not have.
    pub fn name(code: u32) -> String {
        let (parent, child) = (code / 10, code % 10);
        let Some((_, parent_name)) = PARENTS.iter().find(|(p, _)| *p == parent) else {
            return format!("a{code}");
        };
        if parent < FIRST_REGULATING_PARENT {
            return format!("a{code} {parent_name}");
        }
        let child_name = CHILDREN
            .iter()
            .find(|(c, _)| *c == child)
            .map_or("?", |(_, n)| *n);
        format!("a{code} {parent_name}, {child_name}")
    }
}
pub use cdr::{CdrError, CdrMessage};

use serde::{Deserialize, Serialize};
use thiserror::Error;

#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;

/// Largest number of reaction wheels the bus supports (fixed array length in [`Truth`], and the
/// sizing of every service limit in [`SERVICES`]).
pub const MAX_WHEELS: usize = 16;

/// Length of a device name on the bus, in bytes (zero-padded ASCII).
pub const NAME_LEN: usize = 24;

/// FNV-1a 64-bit offset basis (Fowler, Noll, Vo; `http://www.isthe.com/chongo/tech/comp/fnv/`).
const FNV_OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
/// FNV-1a 64-bit prime.
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// FNV-1a 64 hash of `bytes`, usable in constants.
pub const fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut hash = FNV_OFFSET_BASIS;
    let mut i = 0;
    while i < bytes.len() {
        hash ^= bytes[i] as u64;
        hash = hash.wrapping_mul(FNV_PRIME);
        i += 1;
    }
    hash
}

/// A message that travels on the attitude bus.
pub trait BusMessage: Copy + fmt::Debug + Send + 'static {
    /// Versioned type name, e.g. `"adcs::AttitudeBus::v1"` (also the iceoryx2 type name).
    const TYPE_NAME: &'static str;
    /// ROS 2 type name of the recorded schema, `adcs/msg/<Type>` (`package/msg/Type`, what
    /// ROS 2 tools such as `mcap-ros2-support` accept); the version lives in the channel
    /// metadata (`type_name` = [`BusMessage::TYPE_NAME`]) and in the schema text itself.
    const SCHEMA_NAME: &'static str;
    /// The text the layout hash is computed from: type name and every field name and type, in order.
    const LAYOUT: &'static str;
    /// FNV-1a 64 of [`BusMessage::LAYOUT`].
    const LAYOUT_HASH: u64;
    /// The lockstep step this message belongs to.
    fn step(&self) -> u64;
}

/// Defines a bus message: the `#[repr(C)]` struct, its derives, its layout text and hash, and its
/// [`BusMessage`] implementation. Every message must have a `step: u64` field.
macro_rules! bus_message {
    (
        $(#[$meta:meta])*
        pub struct $name:ident = $type_name:literal {
            $( $(#[$fmeta:meta])* pub $field:ident : $ty:ty ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[repr(C)]
        // `Deserialize`: recordings are read back for replay (`adcs replay`).
        #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
        #[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name($type_name))]
        pub struct $name {
            $( $(#[$fmeta])* pub $field: $ty ),*
        }

        impl $name {
            /// Sum of the sizes of all fields; equals `size_of::<Self>()` when there is no implicit
            /// padding.
            #[allow(dead_code)]
            pub const FIELD_SIZE_SUM: usize = 0 $( + core::mem::size_of::<$ty>() )*;
        }

        impl BusMessage for $name {
            const TYPE_NAME: &'static str = $type_name;
            const SCHEMA_NAME: &'static str = concat!("adcs/msg/", stringify!($name));
            const LAYOUT: &'static str =
                concat!($type_name, "{", $( stringify!($field), ":", stringify!($ty), ";", )* "}");
            const LAYOUT_HASH: u64 = fnv1a64(Self::LAYOUT.as_bytes());
            fn step(&self) -> u64 {
                self.step
            }
        }

        impl $crate::cdr::CdrMessage for $name {
            const CDR_SIZE: usize = 0 $( + <$ty as $crate::cdr::CdrField>::SIZE )*;
            fn encode_cdr(&self, out: &mut Vec<u8>) {
                let mut w = $crate::cdr::CdrWriter::new(out);
                $( $crate::cdr::CdrField::write(&self.$field, &mut w); )*
            }
            fn decode_cdr(stream: &[u8]) -> Result<Self, $crate::cdr::CdrError> {
                let mut r = $crate::cdr::CdrReader::new(stream, $type_name, Self::CDR_SIZE)?;
                Ok(Self { $( $field: <$ty as $crate::cdr::CdrField>::read(&mut r)? ),* })
            }
            fn ros2msg() -> String {
                let mut s = String::new();
                $(
                    s.push_str(&<$ty as $crate::cdr::CdrField>::ros_type());
                    s.push(' ');
                    s.push_str($crate::cdr::ros_field_name(stringify!($field)));
                    s.push('\n');
                )*
                s
            }
        }
    };
}

bus_message! {
    /// Sensor readings of one step (plant → ads, mtq, modes). Thesis chapter 7 sensors.
    pub struct SensorFrame = "adcs::SensorFrame::v2" {
        /// Lockstep step.
        pub step: u64,
        /// Simulated time since the scenario start \[ns\].
        pub t_ns: i64,
        /// On-board orbit knowledge (GPS stand-in): position in GCI \[m\].
        pub r_gci_m: [f64; 3],
        /// On-board orbit knowledge: velocity in GCI \[m/s\].
        pub v_gci_m_s: [f64; 3],
        /// Coarse gyro rate, body axes \[rad/s\].
        pub gyro_coarse_rad_s: [f64; 3],
        /// Precise gyro rate, body axes \[rad/s\].
        pub gyro_precise_rad_s: [f64; 3],
        /// Sun direction, body axes (unit vector).
        pub sun_b: [f64; 3],
        /// Inner magnetometer, body axes \[T\].
        pub mag_inner_t: [f64; 3],
        /// Outer magnetometer, body axes \[T\].
        pub mag_outer_t: [f64; 3],
        /// Star tracker attitude body ← inertial, scalar-last `[q1, q2, q3, q4]`.
        pub star_tracker_q: [f64; 4],
        /// Bit set of the `VALID_*` constants.
        pub valid: u32,
        /// Zeroed padding.
        pub _pad: u32,
        /// Battery state of charge, 0…1 (the power system's telemetry, thesis table 11
        /// `battery_level`) \[-\].
        pub battery_level: f64,
        /// Device availability, bit set of the `STATUS_*` constants (thesis table 11 `*_status`:
        /// the device has not failed and, for a deployable, has deployed).
        pub status: u32,
        /// Zeroed padding.
        pub _pad2: u32,
    }
}

impl SensorFrame {
    /// `r_gci_m` and `v_gci_m_s` carry a fix.
    pub const VALID_ORBIT: u32 = 1 << 0;
    /// `gyro_coarse_rad_s` carries a measurement.
    pub const VALID_GYRO_COARSE: u32 = 1 << 1;
    /// `gyro_precise_rad_s` carries a measurement.
    pub const VALID_GYRO_PRECISE: u32 = 1 << 2;
    /// `sun_b` carries a measurement (not in eclipse, sensor healthy).
    pub const VALID_SUN: u32 = 1 << 3;
    /// `mag_inner_t` carries a measurement.
    pub const VALID_MAG_INNER: u32 = 1 << 4;
    /// `mag_outer_t` carries a measurement.
    pub const VALID_MAG_OUTER: u32 = 1 << 5;
    /// `star_tracker_q` carries a measurement.
    pub const VALID_STAR_TRACKER: u32 = 1 << 6;
    /// `battery_level` carries the power system's telemetry.
    pub const VALID_POWER: u32 = 1 << 7;
    /// `status` carries the device availability bits.
    pub const VALID_STATUS: u32 = 1 << 8;

    /// `status`: the coarse gyro is available (fitted, not failed).
    pub const STATUS_GYRO_COARSE: u32 = 1 << 0;
    /// `status`: the precise gyro is available.
    pub const STATUS_GYRO_PRECISE: u32 = 1 << 1;
    /// `status`: the sun sensor is available.
    pub const STATUS_SUN_SENSOR: u32 = 1 << 2;
    /// `status`: the inner magnetometer is available.
    pub const STATUS_MAG_INNER: u32 = 1 << 3;
    /// `status`: the outer magnetometer is available (fitted, not failed, deployed).
    pub const STATUS_MAG_OUTER: u32 = 1 << 4;
    /// `status`: the star tracker is available.
    pub const STATUS_STAR_TRACKER: u32 = 1 << 5;
    /// `status`: the magnetorquers are available.
    pub const STATUS_MAGNETORQUERS: u32 = 1 << 6;
    /// `status`: the outer magnetometer's boom is deployed (`outer_mag_deploy_status`).
    pub const STATUS_OUTER_MAG_DEPLOYED: u32 = 1 << 7;
    /// `status`: the solar panels are deployed (`solar_panels_status`).
    pub const STATUS_SOLAR_PANELS_DEPLOYED: u32 = 1 << 8;
}

bus_message! {
    /// Attitude estimate and reference of one step (ads → wheels, mtq, modes, recorder).
    /// Thesis chapters 8 (MEKF) and 10 (PD law, gains from ωn and ζ).
    pub struct AttitudeBus = "adcs::AttitudeBus::v1" {
        /// Lockstep step.
        pub step: u64,
        /// Simulated time since the scenario start \[ns\].
        pub t_ns: i64,
        /// Estimated attitude body ← inertial, scalar-last.
        pub q_est_bi: [f64; 4],
        /// Estimated body rate, body axes \[rad/s\].
        pub omega_est_b_rad_s: [f64; 3],
        /// Desired attitude body ← inertial, scalar-last.
        pub q_desired_bi: [f64; 4],
        /// Reference rate (LVLH rotation) in body axes \[rad/s\].
        pub omega_ref_b_rad_s: [f64; 3],
        /// Inertia estimate, body axes, row-major \[kg·m²\].
        pub inertia_est_kg_m2: [f64; 9],
        /// Closed-loop natural frequency ωn \[rad/s\].
        pub omega_n_rad_s: f64,
        /// Closed-loop damping ratio ζ \[-\].
        pub zeta: f64,
        /// Estimation quality ε = 1000·trace(P) (thesis chapter 11) \[-\].
        pub epsilon: f64,
        /// Bit set of the `VALID_*` and `FLAG_*` constants.
        pub valid: u32,
        /// Zeroed padding.
        pub _pad: u32,
    }
}

impl AttitudeBus {
    /// The estimate (`q_est_bi`, `omega_est_b_rad_s`, `epsilon`) is valid.
    pub const VALID_ESTIMATE: u32 = 1 << 0;
    /// The reference (`q_desired_bi`, `omega_ref_b_rad_s`) is valid.
    pub const VALID_REFERENCE: u32 = 1 << 1;
    /// `inertia_est_kg_m2`, `omega_n_rad_s`, `zeta` are valid.
    pub const VALID_GAINS: u32 = 1 << 2;
    /// Attitude regulation is on: wheels shall track the reference.
    pub const FLAG_REGULATION_ON: u32 = 1 << 8;
}

bus_message! {
    /// Rotor telemetry of one wheel (plant → that wheel's node).
    pub struct WheelTelemetry = "adcs::WheelTelemetry::v1" {
        /// Lockstep step.
        pub step: u64,
        /// Wheel identifier.
        pub wheel_id: u32,
        /// [`WheelHealth`] as `u32`.
        pub status: u32,
        /// Bit set of the `VALID_*` constants.
        pub valid: u32,
        /// Zeroed padding.
        pub _pad: u32,
        /// Rotor speed relative to the body \[rad/s\].
        pub speed_rad_s: f64,
        /// Rotor angular momentum about its axis \[N·m·s\].
        pub momentum_nms: f64,
    }
}

impl WheelTelemetry {
    /// `speed_rad_s` and `momentum_nms` carry a measurement.
    pub const VALID_SPEED: u32 = 1 << 0;
}

bus_message! {
    /// Motor torque command of one wheel (wheel → plant). The torque is the one the motor applies to
    /// the wheel; the body feels the opposite (thesis eq. 21, docs/design-notes.md §2).
    pub struct WheelCommand = "adcs::WheelCommand::v1" {
        /// Lockstep step.
        pub step: u64,
        /// Wheel identifier.
        pub wheel_id: u32,
        /// Bit set of the `VALID_*` constants.
        pub valid: u32,
        /// Commanded motor torque on the wheel \[N·m\].
        pub torque_cmd_nm: f64,
    }
}

impl WheelCommand {
    /// `torque_cmd_nm` is a command (cleared: no command, motor unpowered this step).
    pub const VALID_TORQUE: u32 = 1 << 0;
}

bus_message! {
    /// Momentum report of one wheel (wheel → mtq, recorder), for momentum management.
    pub struct WheelStatus = "adcs::WheelStatus::v1" {
        /// Lockstep step.
        pub step: u64,
        /// Wheel identifier.
        pub wheel_id: u32,
        /// Bit set of the `VALID_*` constants.
        pub valid: u32,
        /// Rotor angular momentum about its axis \[N·m·s\].
        pub momentum_nms: f64,
        /// Spin axis in body axes (unit vector).
        pub axis_b: [f64; 3],
    }
}

impl WheelStatus {
    /// `momentum_nms` and `axis_b` are valid.
    pub const VALID_MOMENTUM: u32 = 1 << 0;
}

bus_message! {
    /// A wheel joins or leaves the bus (wheel → plant), for hot-plug (thesis chapter 9).
    pub struct WheelAnnounce = "adcs::WheelAnnounce::v1" {
        /// Step at which the announcement was sent.
        pub step: u64,
        /// Step from which the join/leave shall take effect (a step boundary).
        pub requested_step: u64,
        /// Wheel identifier.
        pub wheel_id: u32,
        /// [`AnnounceAction`] as `u32`.
        pub action: u32,
        /// Device name, zero-padded ASCII (see [`encode_name`]).
        pub name: [u8; 24],
        /// Spin axis in body axes (unit vector).
        pub axis_b: [f64; 3],
        /// Rotor spin inertia \[kg·m²\].
        pub spin_inertia_kg_m2: f64,
        /// Motor torque limit \[N·m\].
        pub max_torque_nm: f64,
        /// Momentum capacity \[N·m·s\].
        pub max_momentum_nms: f64,
        /// Bit set of the `VALID_*` constants.
        pub valid: u32,
        /// Zeroed padding.
        pub _pad: u32,
    }
}

impl WheelAnnounce {
    /// All fields are filled in.
    pub const VALID_ANNOUNCE: u32 = 1 << 0;

    /// The device name as text (see [`decode_name`]).
    pub fn name_str(&self) -> Result<&str, NameError> {
        decode_name(&self.name)
    }
}

bus_message! {
    /// Magnetorquer dipole command (mtq → plant). Thesis chapter 7 magnetorquers, chapter 10
    /// detumbling and desaturation.
    pub struct DipoleCommand = "adcs::DipoleCommand::v1" {
        /// Lockstep step.
        pub step: u64,
        /// Commanded magnetic dipole, body axes \[A·m²\].
        pub dipole_am2: [f64; 3],
        /// 1 while the magnetorquers are driven (the magnetometers are then unusable), else 0.
        pub active: u32,
        /// Bit set of the `VALID_*` constants.
        pub valid: u32,
    }
}

impl DipoleCommand {
    /// `dipole_am2` is a command.
    pub const VALID_DIPOLE: u32 = 1 << 0;
}

bus_message! {
    /// State of the mode manager (modes → ads, mtq, wheels, recorder). Thesis chapter 11: a main
    /// mode and the states of the parallel sub-machines.
    pub struct ModeState = "adcs::ModeState::v2" {
        /// Lockstep step.
        pub step: u64,
        /// Main mode (enumeration defined by the mode manager).
        pub main_mode: u32,
        /// Mode flags: the bits of [`mode_flags`].
        pub flags: u32,
        /// States of up to eight parallel sub-machines (thesis: eight).
        pub sub_states: [u32; 8],
        /// Transitions fired since the start, all machines (a recorder sees every one: the
        /// count steps by the number fired at this step).
        pub transitions: u32,
        /// Bit `i` set: sub-machine `i` took a transition at this step.
        pub fired: u32,
        /// Bit set of the `VALID_*` constants.
        pub valid: u32,
        /// Zeroed padding.
        pub _pad: u32,
        /// Commanded attitude in LVLH, 1-2-3 Euler angles (thesis table 9 `roll_command`,
        /// `pitch_command`, `yaw_command`) \[rad\].
        pub attitude_command_rad: [f64; 3],
    }
}

impl ModeState {
    /// `main_mode`, `flags` and `sub_states` are valid.
    pub const VALID_MODES: u32 = 1 << 0;
    /// `attitude_command_rad` is a command and the flags carry device requests (the full mode
    /// manager of thesis ch. 11; the minimal manager leaves it clear).
    pub const VALID_COMMANDS: u32 = 1 << 1;
}

bus_message! {
    /// Ground truth of one step (plant → recorder).
    pub struct Truth = "adcs::Truth::v1" {
        /// Lockstep step.
        pub step: u64,
        /// Simulated time since the scenario start \[ns\].
        pub t_ns: i64,
        /// True attitude body ← inertial, scalar-last.
        pub q_true_bi: [f64; 4],
        /// True body rate, body axes \[rad/s\].
        pub omega_true_b_rad_s: [f64; 3],
        /// Position in GCI \[m\].
        pub r_gci_m: [f64; 3],
        /// Velocity in GCI \[m/s\].
        pub v_gci_m_s: [f64; 3],
        /// True magnetic field, body axes \[T\].
        pub b_true_b_t: [f64; 3],
        /// True Sun direction, body axes (unit vector).
        pub sun_true_b: [f64; 3],
        /// Gravity-gradient torque, body axes \[N·m\].
        pub torque_gg_b_nm: [f64; 3],
        /// Aerodynamic torque, body axes \[N·m\].
        pub torque_aero_b_nm: [f64; 3],
        /// Magnetorquer torque, body axes \[N·m\].
        pub torque_mtq_b_nm: [f64; 3],
        /// Total angular momentum (body + rotors), inertial axes \[N·m·s\].
        pub h_total_i_nms: [f64; 3],
        /// Rotor speeds in the order of `wheel_ids`; entries past `n_wheels` are zero \[rad/s\].
        pub wheel_speeds_rad_s: [f64; 16],
        /// Wheel identifiers, ascending; entries past `n_wheels` are zero.
        pub wheel_ids: [u32; 16],
        /// 1 in eclipse, else 0.
        pub eclipse: u32,
        /// Number of rotors present in the plant (≤ [`MAX_WHEELS`]).
        pub n_wheels: u32,
        /// Bit set of the `VALID_*` constants.
        pub valid: u32,
        /// Zeroed padding.
        pub _pad: u32,
    }
}

impl Truth {
    /// All fields are filled in.
    pub const VALID_TRUTH: u32 = 1 << 0;
}

bus_message! {
    /// A change of the wheel set that took effect (plant → recorder).
    pub struct Membership = "adcs::Membership::v1" {
        /// Step at which the change took effect.
        pub step: u64,
        /// Wheel identifier.
        pub wheel_id: u32,
        /// [`MembershipChange`] as `u32`.
        pub change: u32,
        /// Device name, zero-padded ASCII.
        pub name: [u8; 24],
        /// Bit set of the `VALID_*` constants.
        pub valid: u32,
        /// Zeroed padding.
        pub _pad: u32,
    }
}

impl Membership {
    /// All fields are filled in.
    pub const VALID_MEMBERSHIP: u32 = 1 << 0;

    /// The device name as text (see [`decode_name`]).
    pub fn name_str(&self) -> Result<&str, NameError> {
        decode_name(&self.name)
    }
}

// ---------------------------------------------------------------------------------------------
// Bit constants as data (for code generators: `adcs bus schema --python`).

/// Every bit constant of the messages' `impl` blocks: `(message type, constant name, value)`,
/// in source order. A test checks that it lists every `pub const …: u32` of those blocks.
pub const BIT_CONSTANTS: &[(&str, &str, u32)] = &[
    ("SensorFrame", "VALID_ORBIT", SensorFrame::VALID_ORBIT),
    (
        "SensorFrame",
        "VALID_GYRO_COARSE",
        SensorFrame::VALID_GYRO_COARSE,
    ),
    (
        "SensorFrame",
        "VALID_GYRO_PRECISE",
        SensorFrame::VALID_GYRO_PRECISE,
    ),
    ("SensorFrame", "VALID_SUN", SensorFrame::VALID_SUN),
    (
        "SensorFrame",
        "VALID_MAG_INNER",
        SensorFrame::VALID_MAG_INNER,
    ),
    (
        "SensorFrame",
        "VALID_MAG_OUTER",
        SensorFrame::VALID_MAG_OUTER,
    ),
    (
        "SensorFrame",
        "VALID_STAR_TRACKER",
        SensorFrame::VALID_STAR_TRACKER,
    ),
    ("SensorFrame", "VALID_POWER", SensorFrame::VALID_POWER),
    ("SensorFrame", "VALID_STATUS", SensorFrame::VALID_STATUS),
    (
        "SensorFrame",
        "STATUS_GYRO_COARSE",
        SensorFrame::STATUS_GYRO_COARSE,
    ),
    (
        "SensorFrame",
        "STATUS_GYRO_PRECISE",
        SensorFrame::STATUS_GYRO_PRECISE,
    ),
    (
        "SensorFrame",
        "STATUS_SUN_SENSOR",
        SensorFrame::STATUS_SUN_SENSOR,
    ),
    (
        "SensorFrame",
        "STATUS_MAG_INNER",
        SensorFrame::STATUS_MAG_INNER,
    ),
    (
        "SensorFrame",
        "STATUS_MAG_OUTER",
        SensorFrame::STATUS_MAG_OUTER,
    ),
    (
        "SensorFrame",
        "STATUS_STAR_TRACKER",
        SensorFrame::STATUS_STAR_TRACKER,
    ),
    (
        "SensorFrame",
        "STATUS_MAGNETORQUERS",
        SensorFrame::STATUS_MAGNETORQUERS,
    ),
    (
        "SensorFrame",
        "STATUS_OUTER_MAG_DEPLOYED",
        SensorFrame::STATUS_OUTER_MAG_DEPLOYED,
    ),
    (
        "SensorFrame",
        "STATUS_SOLAR_PANELS_DEPLOYED",
        SensorFrame::STATUS_SOLAR_PANELS_DEPLOYED,
    ),
    ("AttitudeBus", "VALID_ESTIMATE", AttitudeBus::VALID_ESTIMATE),
    (
        "AttitudeBus",
        "VALID_REFERENCE",
        AttitudeBus::VALID_REFERENCE,
    ),
    ("AttitudeBus", "VALID_GAINS", AttitudeBus::VALID_GAINS),
    (
        "AttitudeBus",
        "FLAG_REGULATION_ON",
        AttitudeBus::FLAG_REGULATION_ON,
    ),
    ("WheelTelemetry", "VALID_SPEED", WheelTelemetry::VALID_SPEED),
    ("WheelCommand", "VALID_TORQUE", WheelCommand::VALID_TORQUE),
    ("WheelStatus", "VALID_MOMENTUM", WheelStatus::VALID_MOMENTUM),
    (
        "WheelAnnounce",
        "VALID_ANNOUNCE",
        WheelAnnounce::VALID_ANNOUNCE,
    ),
    ("DipoleCommand", "VALID_DIPOLE", DipoleCommand::VALID_DIPOLE),
    ("ModeState", "VALID_MODES", ModeState::VALID_MODES),
    ("ModeState", "VALID_COMMANDS", ModeState::VALID_COMMANDS),
    ("Truth", "VALID_TRUTH", Truth::VALID_TRUTH),
    (
        "Membership",
        "VALID_MEMBERSHIP",
        Membership::VALID_MEMBERSHIP,
    ),
];

// ---------------------------------------------------------------------------------------------
// Enumerations carried as u32.

/// An unknown enumeration value arrived on the bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("unknown {enum_name} value {value} (expected one of {expected})")]
pub struct UnknownEnumValue {
    /// Enumeration name.
    pub enum_name: &'static str,
    /// The value received.
    pub value: u32,
    /// The accepted values, as text.
    pub expected: &'static str,
}

macro_rules! u32_enum {
    (
        $(#[$meta:meta])*
        pub enum $name:ident { $( $(#[$vmeta:meta])* $variant:ident = $value:literal ),* $(,)? }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
        #[repr(u32)]
        pub enum $name { $( $(#[$vmeta])* $variant = $value ),* }

        impl From<$name> for u32 {
            fn from(value: $name) -> u32 {
                value as u32
            }
        }

        impl TryFrom<u32> for $name {
            type Error = UnknownEnumValue;
            fn try_from(value: u32) -> Result<Self, Self::Error> {
                match value {
                    $( $value => Ok($name::$variant), )*
                    _ => Err(UnknownEnumValue {
                        enum_name: stringify!($name),
                        value,
                        expected: concat!($( stringify!($value), "=", stringify!($variant), " " ),*),
                    }),
                }
            }
        }
    };
}

u32_enum! {
    /// Health of a rotor as the plant reports it in [`WheelTelemetry::status`].
    pub enum WheelHealth {
        /// Powered and turning freely.
        Ok = 0,
        /// Motor unpowered (no torque applied, rotor coasts down by friction).
        Unpowered = 1,
        /// Rotor stuck (thesis chapter 12 wheel failure).
        Stuck = 2,
    }
}

u32_enum! {
    /// What a [`WheelAnnounce`] asks for.
    pub enum AnnounceAction {
        /// Join the wheel set at `requested_step`.
        Join = 0,
        /// Leave the wheel set at `requested_step`.
        Leave = 1,
    }
}

u32_enum! {
    /// A change of the wheel set recorded in [`Membership`].
    pub enum MembershipChange {
        /// The wheel joined.
        Joined = 0,
        /// The wheel left in an orderly way.
        Left = 1,
        /// The wheel's process vanished (watchdog / dead node).
        Lost = 2,
        /// The wheel failed (e.g. stuck rotor).
        Failed = 3,
    }
}

// ---------------------------------------------------------------------------------------------
// Names.

/// A device name does not fit the bus encoding.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum NameError {
    /// Longer than [`NAME_LEN`] bytes.
    #[error("name {name:?} is {len} bytes long, expected at most {max} ASCII bytes")]
    TooLong {
        /// The offending name.
        name: String,
        /// Its length in bytes.
        len: usize,
        /// [`NAME_LEN`].
        max: usize,
    },
    /// Contains a byte that is not printable ASCII (0x20..=0x7e).
    #[error("name {name:?} contains a character that is not printable ASCII at byte {index}")]
    NotAscii {
        /// The offending name (lossy).
        name: String,
        /// Byte index of the first bad byte.
        index: usize,
    },
    /// A non-zero byte follows the terminating zero.
    #[error("name field has data after the terminating zero at byte {index}")]
    GarbageAfterZero {
        /// Byte index of the first non-zero byte after the terminator.
        index: usize,
    },
}

fn is_printable_ascii(byte: u8) -> bool {
    (0x20..=0x7e).contains(&byte)
}

/// Encodes `name` as zero-padded printable ASCII of [`NAME_LEN`] bytes.
pub fn encode_name(name: &str) -> Result<[u8; NAME_LEN], NameError> {
    if let Some(index) = name.bytes().position(|b| !is_printable_ascii(b)) {
        return Err(NameError::NotAscii {
            name: name.to_owned(),
            index,
        });
    }
    if name.len() > NAME_LEN {
        return Err(NameError::TooLong {
            name: name.to_owned(),
            len: name.len(),
            max: NAME_LEN,
        });
    }
    let mut out = [0u8; NAME_LEN];
    out[..name.len()].copy_from_slice(name.as_bytes());
    Ok(out)
}

/// Decodes a zero-padded ASCII name written by [`encode_name`].
pub fn decode_name(bytes: &[u8; NAME_LEN]) -> Result<&str, NameError> {
    let len = bytes.iter().position(|&b| b == 0).unwrap_or(NAME_LEN);
    if let Some(offset) = bytes[len..].iter().position(|&b| b != 0) {
        return Err(NameError::GarbageAfterZero {
            index: len + offset,
        });
    }
    let text = &bytes[..len];
    if let Some(index) = text.iter().position(|&b| !is_printable_ascii(b)) {
        return Err(NameError::NotAscii {
            name: String::from_utf8_lossy(text).into_owned(),
            index,
        });
    }
    // Printable ASCII is valid UTF-8.
    core::str::from_utf8(text).map_err(|e| NameError::NotAscii {
        name: String::from_utf8_lossy(text).into_owned(),
        index: e.valid_up_to(),
    })
}

// ---------------------------------------------------------------------------------------------
// Service table.

/// A logical connection of the attitude bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum Service {
    /// [`SensorFrame`], plant → ads, mtq, modes, recorder.
    Sensors,
    /// [`AttitudeBus`], ads → wheels, mtq, modes, recorder.
    Attitude,
    /// [`WheelTelemetry`], plant → one wheel (one service per wheel).
    WheelTelemetry,
    /// [`WheelCommand`], one wheel → plant (one service per wheel).
    WheelCommand,
    /// [`WheelStatus`], every wheel → mtq, recorder.
    WheelStatus,
    /// [`WheelAnnounce`], every wheel → plant.
    WheelAnnounce,
    /// [`DipoleCommand`], mtq → plant.
    Dipole,
    /// [`ModeState`], modes → ads, mtq, wheels, recorder.
    Modes,
    /// [`Truth`], plant → recorder.
    Truth,
    /// [`Membership`], plant → recorder.
    Membership,
}

/// Explicit iceoryx2 limits of one service (the first creator fixes them; a later opener asking for
/// more fails, so every process takes them from this one table).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ServiceLimits {
    /// Publishers on the pub/sub service.
    pub max_publishers: usize,
    /// Subscribers on the pub/sub service.
    pub max_subscribers: usize,
    /// Nodes that may open the pub/sub and the event service.
    pub max_nodes: usize,
    /// Samples a late subscriber receives on connection (0: none; lockstep needs none).
    pub history_size: usize,
    /// Samples a subscriber can hold before the publisher is back-pressured. It bounds how many
    /// steps a consumer outside the lockstep chain (the recorder) may lag.
    pub subscriber_buffer_size: usize,
    /// Notifiers on the companion event service (one per publisher).
    pub max_notifiers: usize,
    /// Listeners on the companion event service (one per subscriber).
    pub max_listeners: usize,
    /// A full subscriber buffer drops its oldest sample instead of holding the publisher back:
    /// `false` on the lockstep services (nothing may be lost), `true` on the monitor taps
    /// ([`TAPS`]: a monitor that stops reading must not stall the run).
    pub safe_overflow: bool,
}

/// One row of the service table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ServiceSpec {
    /// Which connection.
    pub service: Service,
    /// Name, with `{id}` standing for the wheel id in per-wheel services.
    pub name_pattern: &'static str,
    /// `true` when the name contains `{id}` (one service per wheel).
    pub per_wheel: bool,
    /// [`BusMessage::TYPE_NAME`] of the payload.
    pub type_name: &'static str,
    /// [`BusMessage::LAYOUT_HASH`] of the payload.
    pub layout_hash: u64,
    /// iceoryx2 limits.
    pub limits: ServiceLimits,
}

/// Nodes a service may see: every process of a run (plant, ads, mtq, modes, recorder, up to 16
/// wheels, a launcher/monitor) plus room for a restarted wheel while its dead predecessor is
/// being cleaned up.
const MAX_NODES_PER_SERVICE: usize = 2 * MAX_WHEELS + 8;

/// Lag (in steps) a non-lockstep consumer such as the recorder may accumulate before the publisher
/// waits for it: large enough to absorb a slow MCAP write, small enough to keep shared memory small.
const RECORDER_LAG_STEPS: usize = 64;

const fn limits(publishers: usize, subscribers: usize) -> ServiceLimits {
    ServiceLimits {
        max_publishers: publishers,
        max_subscribers: subscribers,
        max_nodes: MAX_NODES_PER_SERVICE,
        history_size: 0,
        subscriber_buffer_size: RECORDER_LAG_STEPS,
        max_notifiers: publishers,
        max_listeners: subscribers,
        safe_overflow: false,
    }
}

/// Monitors a tap accepts at once.
pub const MAX_TAP_SUBSCRIBERS: usize = 8;

/// Limits of a monitor tap: one publisher (the recorder, a spare for its restart), up to
/// [`MAX_TAP_SUBSCRIBERS`] monitors, the last sample kept for a monitor that connects late
/// (history 1), a small buffer that overflows safely.
const TAP_LIMITS: ServiceLimits = ServiceLimits {
    max_publishers: 2,
    max_subscribers: MAX_TAP_SUBSCRIBERS,
    max_nodes: MAX_NODES_PER_SERVICE,
    history_size: 1,
    subscriber_buffer_size: 16,
    max_notifiers: 2,
    max_listeners: MAX_TAP_SUBSCRIBERS,
    safe_overflow: true,
};

const fn spec<T: BusMessage>(
    service: Service,
    name_pattern: &'static str,
    per_wheel: bool,
    limits: ServiceLimits,
) -> ServiceSpec {
    ServiceSpec {
        service,
        name_pattern,
        per_wheel,
        type_name: T::TYPE_NAME,
        layout_hash: T::LAYOUT_HASH,
        limits,
    }
}

/// Subscribers of a service every unit listens to: 16 wheels + ads + mtq + modes + recorder + spare.
const ALL_UNITS: usize = MAX_WHEELS + 8;

/// The one service table of the attitude bus. Publisher counts leave one spare so a restarted
/// process can open its port while the dead one is cleaned up.
pub const SERVICES: &[ServiceSpec] = &[
    spec::<SensorFrame>(Service::Sensors, "adcs/sensors", false, limits(2, 8)),
    spec::<AttitudeBus>(
        Service::Attitude,
        "adcs/attitude",
        false,
        limits(2, ALL_UNITS),
    ),
    spec::<WheelTelemetry>(
        Service::WheelTelemetry,
        "adcs/wheel/{id}/telemetry",
        true,
        limits(2, 4),
    ),
    spec::<WheelCommand>(
        Service::WheelCommand,
        "adcs/wheel/{id}/command",
        true,
        limits(2, 4),
    ),
    // Subscribers: mtq, recorder, a spare and every wheel (the `registry` law reads the others'
    // axes from their status).
    spec::<WheelStatus>(
        Service::WheelStatus,
        "adcs/wheel_status",
        false,
        limits(MAX_WHEELS + 2, MAX_WHEELS + 4),
    ),
    spec::<WheelAnnounce>(
        Service::WheelAnnounce,
        "adcs/wheel_announce",
        false,
        limits(MAX_WHEELS + 2, 4),
    ),
    spec::<DipoleCommand>(Service::Dipole, "adcs/dipole", false, limits(2, 4)),
    spec::<ModeState>(Service::Modes, "adcs/modes", false, limits(2, ALL_UNITS)),
    spec::<Truth>(Service::Truth, "adcs/truth", false, limits(2, 4)),
    // Recorder, mtq, launcher and every wheel node (a wheel reads the list to learn its live
    // join step and its live removal).
    spec::<Membership>(
        Service::Membership,
        "adcs/membership",
        false,
        limits(2, ALL_UNITS),
    ),
];

/// The monitor taps: read-only copies of the bus services that are not per wheel, published by
/// the recorder once it has recorded a step, on `adcs/tap/...` with safe overflow. A monitor, a
/// plotter or a ground-station bridge subscribes here and can never hold the lockstep back
/// (the lockstep services have no safe overflow and count their subscribers at start-up). The
/// tap lags the run by what the recorder lags (up to the services' buffer) and skips samples a
/// slow monitor did not read in time.
pub const TAPS: &[ServiceSpec] = &[
    spec::<SensorFrame>(Service::Sensors, "adcs/tap/sensors", false, TAP_LIMITS),
    spec::<Truth>(Service::Truth, "adcs/tap/truth", false, TAP_LIMITS),
    spec::<AttitudeBus>(Service::Attitude, "adcs/tap/attitude", false, TAP_LIMITS),
    spec::<ModeState>(Service::Modes, "adcs/tap/modes", false, TAP_LIMITS),
    spec::<WheelStatus>(
        Service::WheelStatus,
        "adcs/tap/wheel_status",
        false,
        TAP_LIMITS,
    ),
    spec::<DipoleCommand>(Service::Dipole, "adcs/tap/dipole", false, TAP_LIMITS),
    spec::<Membership>(
        Service::Membership,
        "adcs/tap/membership",
        false,
        TAP_LIMITS,
    ),
];

/// The tap of `service`, if it has one (see [`TAPS`]).
pub fn tap_spec(service: Service) -> Option<&'static ServiceSpec> {
    TAPS.iter().find(|s| s.service == service)
}

/// A service name could not be formed or parsed.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ServiceNameError {
    /// A per-wheel service was asked for without a wheel id.
    #[error("service {service:?} is per wheel: a wheel id is required")]
    MissingWheelId {
        /// The service.
        service: Service,
    },
    /// A wheel id was given for a service that is not per wheel.
    #[error("service {service:?} is not per wheel, but wheel id {wheel_id} was given")]
    UnexpectedWheelId {
        /// The service.
        service: Service,
        /// The id given.
        wheel_id: u32,
    },
    /// The name does not match any row of [`SERVICES`].
    #[error("{name:?} is not a service name of the attitude bus")]
    Unknown {
        /// The name.
        name: String,
    },
}

/// The table row of `service`.
pub fn spec_of(service: Service) -> &'static ServiceSpec {
    // Every variant has exactly one row (checked by the test `every_service_has_one_row`).
    SERVICES
        .iter()
        .find(|s| s.service == service)
        .unwrap_or(&SERVICES[0])
}

/// The iceoryx2 service name of `service` (for per-wheel services with `wheel_id`).
pub fn service_name(service: Service, wheel_id: Option<u32>) -> Result<String, ServiceNameError> {
    let spec = spec_of(service);
    match (spec.per_wheel, wheel_id) {
        (true, Some(id)) => Ok(spec.name_pattern.replace("{id}", &id.to_string())),
        (true, None) => Err(ServiceNameError::MissingWheelId { service }),
        (false, Some(id)) => Err(ServiceNameError::UnexpectedWheelId {
            service,
            wheel_id: id,
        }),
        (false, None) => Ok(spec.name_pattern.to_owned()),
    }
}

/// Parses a service name back into its service and wheel id.
pub fn parse_service_name(name: &str) -> Result<(Service, Option<u32>), ServiceNameError> {
    let unknown = || ServiceNameError::Unknown {
        name: name.to_owned(),
    };
    for spec in SERVICES {
        if !spec.per_wheel {
            if spec.name_pattern == name {
                return Ok((spec.service, None));
            }
            continue;
        }
        let Some((head, tail)) = spec.name_pattern.split_once("{id}") else {
            continue;
        };
        if let Some(middle) = name
            .strip_prefix(head)
            .and_then(|rest| rest.strip_suffix(tail))
        {
            // Only canonical decimal ids (what `service_name` writes) round-trip.
            let id: u32 = middle.parse().map_err(|_| unknown())?;
            if id.to_string() != middle {
                return Err(unknown());
            }
            return Ok((spec.service, Some(id)));
        }
    }
    Err(unknown())
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::mem::{align_of, size_of};

    #[test]
    fn every_mode_flag_is_one_bit_named_once_in_bit_order() {
        for (i, (bit, name)) in mode_flags::NAMES.iter().enumerate() {
            assert_eq!(*bit, 1 << i, "{name}");
            assert_eq!(mode_flags::name(*bit), Some(*name));
        }
        // Bit 21 is no flag; nor is a combination of two.
        assert_eq!(mode_flags::name(1 << mode_flags::NAMES.len()), None);
        assert_eq!(
            mode_flags::name(mode_flags::FLAG_DETUMBLING | mode_flags::FLAG_REGULATION),
            None
        );
        for law in mode_flags::CONTROL_LAWS {
            assert!(mode_flags::name(law).is_some());
        }
    }

    #[test]
    fn main_mode_names_follow_the_thesis_labels() {
        assert_eq!(main_mode::name(0), "a0 stand-by");
        assert_eq!(main_mode::name(10), "a10 detumbling");
        // a12 is detumbling in survival: the child digit is not shown below the regulating
        // parents.
        assert_eq!(main_mode::name(12), "a12 detumbling");
        assert_eq!(
            main_mode::name(20),
            "a20 regulation possible, regulation off"
        );
        assert_eq!(main_mode::name(31), "a31 deploying, regulation on");
        assert_eq!(main_mode::name(42), "a42 ready, no power");
        assert_eq!(main_mode::name(47), "a47 ready, ?");
        assert_eq!(main_mode::name(50), "a50");
    }

    /// Official FNV-1a 64 test vectors (FNV reference test suite, `test_fnv.c`, also reproduced
    /// with `python3 -c` from the algorithm text): "", "a", "foobar".
    #[test]
    fn fnv1a64_matches_reference_vectors() {
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    fn check_layout<T: BusMessage>(field_size_sum: usize) {
        assert_eq!(
            size_of::<T>(),
            field_size_sum,
            "{} has implicit padding",
            T::TYPE_NAME
        );
        assert_eq!(align_of::<T>(), 8, "{} alignment", T::TYPE_NAME);
        assert_eq!(size_of::<T>() % 8, 0, "{} size", T::TYPE_NAME);
    }

    #[test]
    fn no_message_has_implicit_padding() {
        check_layout::<SensorFrame>(SensorFrame::FIELD_SIZE_SUM);
        check_layout::<AttitudeBus>(AttitudeBus::FIELD_SIZE_SUM);
        check_layout::<WheelTelemetry>(WheelTelemetry::FIELD_SIZE_SUM);
        check_layout::<WheelCommand>(WheelCommand::FIELD_SIZE_SUM);
        check_layout::<WheelStatus>(WheelStatus::FIELD_SIZE_SUM);
        check_layout::<WheelAnnounce>(WheelAnnounce::FIELD_SIZE_SUM);
        check_layout::<DipoleCommand>(DipoleCommand::FIELD_SIZE_SUM);
        check_layout::<ModeState>(ModeState::FIELD_SIZE_SUM);
        check_layout::<Truth>(Truth::FIELD_SIZE_SUM);
        check_layout::<Membership>(Membership::FIELD_SIZE_SUM);
    }

    /// The field-size sum is itself checked against an independent hand count for one message,
    /// so a bug in `FIELD_SIZE_SUM` cannot hide padding.
    #[test]
    fn field_size_sum_matches_hand_count() {
        // step 8 + wheel_id 4 + valid 4 + torque 8
        assert_eq!(WheelCommand::FIELD_SIZE_SUM, 24);
        // step 8 + requested 8 + id 4 + action 4 + name 24 + axis 24 + 3×8 + valid 4 + pad 4
        assert_eq!(WheelAnnounce::FIELD_SIZE_SUM, 104);
    }

    #[test]
    fn layout_hash_changes_when_a_field_changes() {
        bus_message! {
            /// Reference layout.
            pub struct LayoutA = "adcs::test::Layout::v1" {
                /// step
                pub step: u64,
                /// a
                pub a_m: f64,
                /// b
                pub b_m: f64,
            }
        }
        bus_message! {
            /// Same size, same name, two fields swapped.
            pub struct LayoutSwapped = "adcs::test::Layout::v1" {
                /// step
                pub step: u64,
                /// b
                pub b_m: f64,
                /// a
                pub a_m: f64,
            }
        }
        bus_message! {
            /// Same size, same name, one field retyped.
            pub struct LayoutRetyped = "adcs::test::Layout::v1" {
                /// step
                pub step: u64,
                /// a
                pub a_m: f64,
                /// b
                pub b_m: i64,
            }
        }
        bus_message! {
            /// Identical to `LayoutA` under another Rust name.
            pub struct LayoutSame = "adcs::test::Layout::v1" {
                /// step
                pub step: u64,
                /// a
                pub a_m: f64,
                /// b
                pub b_m: f64,
            }
        }
        assert_eq!(size_of::<LayoutA>(), size_of::<LayoutSwapped>());
        assert_eq!(size_of::<LayoutA>(), size_of::<LayoutRetyped>());
        assert_ne!(LayoutA::LAYOUT_HASH, LayoutSwapped::LAYOUT_HASH);
        assert_ne!(LayoutA::LAYOUT_HASH, LayoutRetyped::LAYOUT_HASH);
        assert_eq!(LayoutA::LAYOUT_HASH, LayoutSame::LAYOUT_HASH);
        assert_eq!(LayoutA::LAYOUT_HASH, fnv1a64(LayoutA::LAYOUT.as_bytes()));
        assert_eq!(
            LayoutA::LAYOUT,
            "adcs::test::Layout::v1{step:u64;a_m:f64;b_m:f64;}"
        );
    }

    #[test]
    fn layout_hashes_and_type_names_are_distinct() {
        for (i, a) in SERVICES.iter().enumerate() {
            for b in &SERVICES[i + 1..] {
                assert_ne!(a.type_name, b.type_name);
                assert_ne!(a.layout_hash, b.layout_hash);
                assert_ne!(a.name_pattern, b.name_pattern);
            }
            assert!(a.type_name.starts_with("adcs::"));
            let version = a.type_name.rsplit("::v").next().unwrap_or("");
            assert!(version.parse::<u32>().is_ok(), "{}", a.type_name);
        }
    }

    /// `BIT_CONSTANTS` lists every bit constant of this file's message `impl` blocks (counted
    /// from the source text, so a constant added without a table row fails here).
    #[test]
    fn bit_constant_table_is_complete() {
        let src = include_str!("lib.rs");
        let mut in_message_impl = false;
        let mut found = Vec::new();
        for line in src.lines() {
            if let Some(rest) = line.strip_prefix("impl ") {
                let ty = rest.trim_end_matches(" {");
                in_message_impl = SERVICES
                    .iter()
                    .any(|s| s.type_name.split("::").nth(1) == Some(ty));
                continue;
            }
            if line.starts_with('}') {
                in_message_impl = false;
            }
            if in_message_impl
                && let Some(rest) = line.trim().strip_prefix("pub const ")
                && let Some((name, _)) = rest.split_once(": u32")
            {
                found.push(name.to_owned());
            }
        }
        let listed: Vec<String> = BIT_CONSTANTS
            .iter()
            .map(|(_, c, _)| c.to_string())
            .collect();
        assert_eq!(found, listed);
        assert!(BIT_CONSTANTS.iter().any(|&(t, c, v)| (t, c, v)
            == (
                "AttitudeBus",
                "FLAG_REGULATION_ON",
                AttitudeBus::FLAG_REGULATION_ON
            )));
    }

    #[test]
    fn every_tap_mirrors_a_lockstep_service_and_cannot_hold_it_back() {
        for tap in TAPS {
            let tapped = spec_of(tap.service);
            assert_eq!(
                (tap.type_name, tap.layout_hash, tap.per_wheel),
                (tapped.type_name, tapped.layout_hash, false)
            );
            assert!(tap.name_pattern.starts_with("adcs/tap/"));
            assert!(parse_service_name(tap.name_pattern).is_err());
            assert!(tap.limits.safe_overflow && tap.limits.history_size == 1);
            assert!(!tapped.limits.safe_overflow);
        }
        assert!(tap_spec(Service::WheelCommand).is_none());
        assert_eq!(
            tap_spec(Service::Truth).map(|s| s.name_pattern),
            Some("adcs/tap/truth")
        );
    }

    #[test]
    fn every_service_has_one_row() {
        let all = [
            Service::Sensors,
            Service::Attitude,
            Service::WheelTelemetry,
            Service::WheelCommand,
            Service::WheelStatus,
            Service::WheelAnnounce,
            Service::Dipole,
            Service::Modes,
            Service::Truth,
            Service::Membership,
        ];
        assert_eq!(SERVICES.len(), all.len());
        for s in all {
            assert_eq!(SERVICES.iter().filter(|r| r.service == s).count(), 1);
            assert_eq!(spec_of(s).service, s);
            let row = spec_of(s);
            assert_eq!(row.per_wheel, row.name_pattern.contains("{id}"));
        }
    }

    #[test]
    fn limits_accommodate_sixteen_wheels() {
        let status = spec_of(Service::WheelStatus).limits;
        assert!(status.max_publishers >= MAX_WHEELS);
        // mtq + recorder + 16 wheels (the `registry` law)
        assert!(status.max_subscribers >= MAX_WHEELS + 2);
        let att = spec_of(Service::Attitude).limits;
        // 16 wheels + mtq + modes + recorder
        assert!(att.max_subscribers >= MAX_WHEELS + 3);
        assert!(spec_of(Service::Modes).limits.max_subscribers >= MAX_WHEELS + 3);
        // recorder + mtq + launcher + 16 wheels (hot-plug: wheels read the membership list)
        assert!(spec_of(Service::Membership).limits.max_subscribers >= MAX_WHEELS + 3);
        // 16 wheels + the launcher (live removals) announce
        assert!(spec_of(Service::WheelAnnounce).limits.max_publishers > MAX_WHEELS);
        for row in SERVICES {
            let l = row.limits;
            assert!(l.max_nodes >= l.max_publishers + l.max_subscribers);
            assert_eq!(l.max_notifiers, l.max_publishers);
            assert_eq!(l.max_listeners, l.max_subscribers);
        }
    }

    #[test]
    fn service_names_round_trip() {
        for row in SERVICES {
            let ids: &[Option<u32>] = if row.per_wheel {
                &[Some(0), Some(3), Some(15), Some(u32::MAX)]
            } else {
                &[None]
            };
            for &id in ids {
                let name = service_name(row.service, id).unwrap();
                assert_eq!(parse_service_name(&name).unwrap(), (row.service, id));
            }
        }
        assert_eq!(
            service_name(Service::WheelTelemetry, Some(4)).unwrap(),
            "adcs/wheel/4/telemetry"
        );
        assert_eq!(
            service_name(Service::WheelCommand, None),
            Err(ServiceNameError::MissingWheelId {
                service: Service::WheelCommand
            })
        );
        assert!(matches!(
            service_name(Service::Attitude, Some(1)),
            Err(ServiceNameError::UnexpectedWheelId { .. })
        ));
        for bad in [
            "adcs/wheel/x/command",
            "adcs/wheel/01/command",
            "adcs/nothing",
            "",
        ] {
            assert!(parse_service_name(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn enum_conversion_round_trips_and_rejects_unknown() {
        for v in [WheelHealth::Ok, WheelHealth::Unpowered, WheelHealth::Stuck] {
            assert_eq!(WheelHealth::try_from(u32::from(v)), Ok(v));
        }
        for v in [AnnounceAction::Join, AnnounceAction::Leave] {
            assert_eq!(AnnounceAction::try_from(u32::from(v)), Ok(v));
        }
        for v in [
            MembershipChange::Joined,
            MembershipChange::Left,
            MembershipChange::Lost,
            MembershipChange::Failed,
        ] {
            assert_eq!(MembershipChange::try_from(u32::from(v)), Ok(v));
        }
        let err = WheelHealth::try_from(3).unwrap_err();
        assert_eq!(err.value, 3);
        assert_eq!(err.enum_name, "WheelHealth");
        assert!(err.to_string().contains("2=Stuck"), "{err}");
        assert!(AnnounceAction::try_from(2).is_err());
        assert!(MembershipChange::try_from(u32::MAX).is_err());
    }

    #[test]
    fn names_encode_decode_and_reject_bad_input() {
        let n = encode_name("wheel-4").unwrap();
        assert_eq!(&n[..7], b"wheel-4");
        assert!(n[7..].iter().all(|&b| b == 0));
        assert_eq!(decode_name(&n).unwrap(), "wheel-4");
        let full = "x".repeat(NAME_LEN);
        assert_eq!(decode_name(&encode_name(&full).unwrap()).unwrap(), full);
        assert!(matches!(
            encode_name(&"x".repeat(NAME_LEN + 1)),
            Err(NameError::TooLong { len: 25, .. })
        ));
        assert!(matches!(
            encode_name("rueda-ñ"),
            Err(NameError::NotAscii { index: 6, .. })
        ));
        assert!(matches!(
            encode_name("a\0b"),
            Err(NameError::NotAscii { index: 1, .. })
        ));
        let mut garbage = encode_name("ab").unwrap();
        garbage[5] = b'c';
        assert_eq!(
            decode_name(&garbage),
            Err(NameError::GarbageAfterZero { index: 5 })
        );
        let mut ctrl = [0u8; NAME_LEN];
        ctrl[0] = 0x07;
        assert!(matches!(
            decode_name(&ctrl),
            Err(NameError::NotAscii { .. })
        ));
    }

    #[test]
    fn default_message_is_all_zero_and_invalid() {
        let m = SensorFrame::default();
        assert_eq!(m.valid, 0);
        assert_eq!(m.step(), 0);
        let t = Truth::default();
        assert_eq!(t.valid, 0);
    }

    #[test]
    fn messages_serialize_to_json_with_their_fields() {
        let m = WheelCommand {
            step: 5,
            wheel_id: 2,
            valid: WheelCommand::VALID_TORQUE,
            torque_cmd_nm: -0.5,
        };
        let json = serde_json::to_value(m).unwrap();
        assert_eq!(json["step"], 5);
        assert_eq!(json["wheel_id"], 2);
        assert_eq!(json["torque_cmd_nm"], -0.5);
        let t = serde_json::to_value(Truth::default()).unwrap();
        assert_eq!(
            t["wheel_speeds_rad_s"].as_array().unwrap().len(),
            MAX_WHEELS
        );
    }

    #[cfg(feature = "ipc")]
    #[test]
    fn iceoryx2_type_name_is_the_versioned_name() {
        use iceoryx2::prelude::ZeroCopySend;
        // SAFETY: `type_name` is only marked unsafe because a wrong name breaks layout checks.
        assert_eq!(unsafe { AttitudeBus::type_name() }, AttitudeBus::TYPE_NAME);
        assert_eq!(unsafe { Truth::type_name() }, Truth::TYPE_NAME);
    }
}
