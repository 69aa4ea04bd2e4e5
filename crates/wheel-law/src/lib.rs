//! A C ABI (`libadcs_wheel_law.so`) of what a wheel node written outside Rust needs to compute
//! bit for bit what `adcs-wheel` computes: the PD control torque of eq. 146 from the attitude bus
//! and the wheel's configuration as the scenario defines it.
//!
//! # Why a C ABI rather than a specification of the operation order
//! Eq. 146 goes through a quaternion product, a 3×3 gain matrix built from the inertia estimate
//! and a cross-checked inertia (eq. 145, 153–154); its last bits depend on nalgebra's order of
//! operations (e.g. a 4-vector norm² is summed as (x0²+x2²)+(x1²+x3²)). Written down as prose, a
//! nalgebra upgrade or a refactor of the control crate would silently break every foreign node;
//! through this ABI a foreign node calls the very code `adcs-wheel` runs. What a user writes
//! themself is the law of ch. 10 on top of it: the hold rules, the dot share `u = w·L` (eq. 132,
//! three products summed left to right, as nalgebra does for a 3-vector) and the limits, which
//! round nothing beyond that sum. The library is loaded with `ctypes` by `python/adcs_bus`.
//!
//! # Floating-point mode
//! [`adcs_flush_subnormals_to_zero`] sets the calling thread's flush-to-zero mode, as every
//! Rust process of a run does (`adcs_fsw::fp`): a foreign node must call it once at start
//! (the Python arithmetic of the same thread then follows the same mode).
//!
//! # Safety contract of every function
//! Pointers must be valid for the documented type and length, strings NUL-terminated UTF-8.
//! Null pointers are refused with an error code, never dereferenced.

use adcs_fsw::wheel::{DistributionLaw, WheelNode};
use adcs_messages::{AnnounceAction, AttitudeBus, WheelAnnounce};
use adcs_scenario::Scenario;
use adcs_scenario::nodes::{
    live_wheel_spec, wheel_announce, wheel_config, wheel_node_span, wheel_spec,
};
use std::ffi::{CStr, c_char};

/// Version of this ABI: bumped when a structure or a signature changes.
pub const ABI_VERSION: u32 = 1;

/// `ModeState::flags` bit with which the mode manager requests attitude regulation
/// (`adcs_fsw::modes::FLAG_REGULATION`; re-exported for code generators).
pub const MODE_FLAG_REGULATION: u32 = adcs_fsw::modes::FLAG_REGULATION;

/// Success.
pub const OK: i32 = 0;
/// The bus data are flagged valid but unusable (the node holds: `BadAttitudeData`).
pub const ERR_UNUSABLE: i32 = 1;
/// A bad argument (null pointer, unreadable scenario, unknown wheel); the text says which.
pub const ERR_ARGUMENT: i32 = 2;

/// Distribution laws as `WheelLawConfig::distribution`.
pub const DISTRIBUTION_DOT: u32 = 0;
/// The central pseudo-inverse of the design assembly.
pub const DISTRIBUTION_PSEUDO_INVERSE: u32 = 1;
/// The registry of present wheels.
pub const DISTRIBUTION_REGISTRY: u32 = 2;
/// The blind adaptive row.
pub const DISTRIBUTION_BLIND: u32 = 3;

/// What a wheel node knows about its own wheel, as `adcs-wheel` derives it from the scenario.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WheelLawConfig {
    /// Wheel id on the bus.
    pub id: u32,
    /// `DISTRIBUTION_*` law the scenario asks for.
    pub distribution: u32,
    /// Unit spin axis in body axes, normalised exactly as the Rust node does.
    pub axis_b: [f64; 3],
    /// Motor torque limit \[N m\].
    pub max_torque_nm: f64,
    /// Momentum capacity \[N m s\].
    pub max_momentum_nms: f64,
    /// 1 when the scenario enables the blind momentum management of eq. 179.
    pub momentum_management: u32,
    /// 1 for a hot-plugged wheel (not in the scenario): it must announce itself and join.
    pub live: u32,
    /// First step the node computes (0, or its `add_wheel` step; a live wheel learns its own
    /// from the membership list).
    pub start_step: u64,
    /// First step it no longer computes (its `remove_wheel`, else `steps`).
    pub end_step: u64,
    /// Steps of the scenario.
    pub steps: u64,
    /// The `WheelAnnounce` `Join` a live wheel sends (`step` and `requested_step` 0).
    pub announce: WheelAnnounce,
}

/// The ABI version ([`ABI_VERSION`]).
#[unsafe(no_mangle)]
pub extern "C" fn adcs_wheel_law_abi_version() -> u32 {
    ABI_VERSION
}

/// `size_of::<WheelLawConfig>()`, so a foreign mirror can check its layout.
#[unsafe(no_mangle)]
pub extern "C" fn adcs_wheel_law_config_size() -> usize {
    core::mem::size_of::<WheelLawConfig>()
}

/// Sets flush-to-zero for the calling thread (`adcs_fsw::fp::flush_subnormals_to_zero`).
#[unsafe(no_mangle)]
pub extern "C" fn adcs_flush_subnormals_to_zero() {
    adcs_fsw::fp::flush_subnormals_to_zero();
}

/// The control torque `L` of eq. 146 from `bus` into `out_l_nm[0..3]`
/// (`adcs_fsw::wheel::bus_control_torque`): [`OK`], [`ERR_UNUSABLE`] (then `out` is zeroed) or
/// [`ERR_ARGUMENT`] for a null pointer. The validity bits are the caller's to check.
///
/// # Safety
/// `bus` points to an `AttitudeBus`, `out_l_nm` to three writable `f64`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn adcs_control_torque(bus: *const AttitudeBus, out_l_nm: *mut f64) -> i32 {
    if bus.is_null() || out_l_nm.is_null() {
        return ERR_ARGUMENT;
    }
    // SAFETY: non-null and, by the contract, valid for these types.
    let (bus, out) = unsafe { (&*bus, std::slice::from_raw_parts_mut(out_l_nm, 3)) };
    match adcs_fsw::wheel::bus_control_torque(bus) {
        Some(l) => {
            out.copy_from_slice(l.as_slice());
            OK
        }
        None => {
            out.fill(0.0);
            ERR_UNUSABLE
        }
    }
}

/// The configuration of wheel `name` of the scenario file `scenario_path` (or, with a non-null
/// `live_axis` of three `f64`, of the hot-plugged table 7 wheel `name` with id `live_id`),
/// exactly as `adcs-wheel --wheel NAME [--axis --id]` derives it. On error returns
/// [`ERR_ARGUMENT`] and writes the reason (NUL-terminated, truncated) into `err[0..err_len]`.
///
/// # Safety
/// `scenario_path` and `name` are NUL-terminated strings, `live_axis` null or three `f64`,
/// `out` a writable `WheelLawConfig`, `err` null or `err_len` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn adcs_wheel_config(
    scenario_path: *const c_char,
    name: *const c_char,
    live_axis: *const f64,
    live_id: u32,
    out: *mut WheelLawConfig,
    err: *mut c_char,
    err_len: usize,
) -> i32 {
    let write_err = |text: &str| {
        if err.is_null() || err_len == 0 {
            return;
        }
        let n = text.len().min(err_len - 1);
        // SAFETY: `err` holds `err_len` writable bytes by the contract; n + 1 <= err_len.
        unsafe {
            std::ptr::copy_nonoverlapping(text.as_ptr().cast::<c_char>(), err, n);
            *err.add(n) = 0;
        }
    };
    if scenario_path.is_null() || name.is_null() || out.is_null() {
        write_err("adcs_wheel_config: null scenario path, wheel name or output");
        return ERR_ARGUMENT;
    }
    // SAFETY: non-null NUL-terminated strings by the contract.
    let (path, name) = unsafe { (CStr::from_ptr(scenario_path), CStr::from_ptr(name)) };
    let live = if live_axis.is_null() {
        None
    } else {
        // SAFETY: three readable f64 by the contract.
        let a = unsafe { std::slice::from_raw_parts(live_axis, 3) };
        Some([a[0], a[1], a[2]])
    };
    match config_of(
        &path.to_string_lossy(),
        &name.to_string_lossy(),
        live,
        live_id,
    ) {
        Ok(c) => {
            // SAFETY: `out` is a writable WheelLawConfig by the contract.
            unsafe { out.write(c) };
            OK
        }
        Err(text) => {
            write_err(&text);
            ERR_ARGUMENT
        }
    }
}

/// [`adcs_wheel_config`] in Rust.
///
/// # Errors
/// An unreadable or invalid scenario, an unknown wheel, a live wheel whose name the scenario
/// already has, or a configuration the wheel node refuses; the text names the file and field.
pub fn config_of(
    scenario_path: &str,
    name: &str,
    live_axis: Option<[f64; 3]>,
    live_id: u32,
) -> Result<WheelLawConfig, String> {
    let text =
        std::fs::read_to_string(scenario_path).map_err(|e| format!("{scenario_path}: {e}"))?;
    let scenario = Scenario::parse(scenario_path, &text).map_err(|e| e.to_string())?;
    let (spec, span) = match live_axis {
        Some(axis) => {
            if wheel_spec(&scenario, name).is_some() {
                return Err(format!(
                    "{scenario_path}: the scenario already has a wheel named {name:?}"
                ));
            }
            let spec = live_wheel_spec(name, live_id, axis)?;
            (spec, (0, scenario.steps()))
        }
        None => {
            let unknown = || format!("{scenario_path}: devices.wheels has no wheel named {name:?}");
            let spec = wheel_spec(&scenario, name).ok_or_else(unknown)?.clone();
            let span = wheel_node_span(&scenario, name).ok_or_else(unknown)?;
            (spec, (span.start_step, span.end_step))
        }
    };
    let config = wheel_config(&spec, &scenario);
    let node = WheelNode::new(&config).map_err(|e| format!("wheel {name}: {e}"))?;
    let axis = node.axis_b();
    Ok(WheelLawConfig {
        id: spec.id,
        distribution: match config.distribution {
            DistributionLaw::Dot => DISTRIBUTION_DOT,
            DistributionLaw::PseudoInverse => DISTRIBUTION_PSEUDO_INVERSE,
            DistributionLaw::Registry => DISTRIBUTION_REGISTRY,
            DistributionLaw::Blind => DISTRIBUTION_BLIND,
        },
        axis_b: [axis.x, axis.y, axis.z],
        max_torque_nm: config.max_torque_nm,
        max_momentum_nms: config.max_momentum_nms,
        momentum_management: u32::from(config.momentum_management.enabled),
        live: u32::from(live_axis.is_some()),
        start_step: span.0,
        end_step: span.1,
        steps: scenario.steps(),
        announce: wheel_announce(&spec, &scenario, AnnounceAction::Join),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROLL30: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/roll30.toml");

    #[test]
    fn the_config_is_the_rust_nodes_and_bad_input_is_named() {
        let c = config_of(ROLL30, "rw4", None, 0).unwrap();
        assert_eq!((c.id, c.distribution, c.live), (4, DISTRIBUTION_DOT, 0));
        assert_eq!((c.start_step, c.end_step, c.steps), (0, 1200, 1200));
        let text = std::fs::read_to_string(ROLL30).unwrap();
        let s = Scenario::parse("roll30", &text).unwrap();
        let node = WheelNode::new(&wheel_config(wheel_spec(&s, "rw4").unwrap(), &s)).unwrap();
        assert_eq!(
            c.axis_b.map(f64::to_bits),
            [node.axis_b().x, node.axis_b().y, node.axis_b().z].map(f64::to_bits)
        );
        assert_eq!(c.announce.wheel_id, 4);
        let err = config_of(ROLL30, "rw9", None, 0).unwrap_err();
        assert!(err.contains("roll30.toml") && err.contains("rw9"), "{err}");
        assert!(config_of(ROLL30, "rw4", Some([0.0, 0.0, 1.0]), 9).is_err());
        let live = config_of(ROLL30, "rw9", Some([0.0, 0.0, 2.0]), 9).unwrap();
        assert_eq!((live.id, live.live, live.axis_b), (9, 1, [0.0, 0.0, 1.0]));
    }

    #[test]
    fn the_c_entry_points_refuse_null_and_report_errors() {
        let mut l = [9.0; 3];
        // SAFETY: null bus on purpose; `l` is three f64.
        assert_eq!(
            unsafe { adcs_control_torque(std::ptr::null(), l.as_mut_ptr()) },
            ERR_ARGUMENT
        );
        let bus = AttitudeBus::default();
        // SAFETY: valid pointers.
        assert_eq!(
            unsafe { adcs_control_torque(&bus, l.as_mut_ptr()) },
            ERR_UNUSABLE
        );
        assert_eq!(l, [0.0; 3]);
        let mut out = WheelLawConfig::default();
        let mut err = [0 as c_char; 64];
        let path = c"/nonexistent/scenario.toml";
        // SAFETY: valid NUL-terminated strings and buffers.
        let rc = unsafe {
            adcs_wheel_config(
                path.as_ptr(),
                c"rw1".as_ptr(),
                std::ptr::null(),
                0,
                &mut out,
                err.as_mut_ptr(),
                err.len(),
            )
        };
        assert_eq!(rc, ERR_ARGUMENT);
        // SAFETY: the function NUL-terminated the buffer.
        let text = unsafe { CStr::from_ptr(err.as_ptr()) }.to_string_lossy();
        assert!(text.starts_with("/nonexistent/scenario.toml"), "{text}");
        assert_eq!(
            adcs_wheel_law_config_size(),
            core::mem::size_of::<WheelLawConfig>()
        );
    }
}
