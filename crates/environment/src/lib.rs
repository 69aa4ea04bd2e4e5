//! Orbit, time, reference frames, Sun position and eclipse models for the `adcs` simulator
//! (thesis chapter 5 and §4.4).
//!
//! | module | models | thesis |
//! |---|---|---|
//! | [`constants`] | μ, WGS 84, J2, ω_E, AU, Sun mean motion | — |
//! | [`time`] | [`Epoch`] (hifitime), [`SimTime`], Julian date, day of year, GMST | eq. 35–37, 47–49 |
//! | [`frames`] | GCI ↔ ECEF, WGS 84 geodetic, NED, LVLH | eq. 22, 50, §4.4 |
//! | [`orbit`] | Kepler propagation, J2 secular drift, sun-synchronous design | eq. 23–34 |
//! | [`sun`] | Sun direction and distance in GCI | eq. 38–46 |
//! | [`mod@eclipse`] | cylindrical shadow with atmospheric / pre-eclipse margins | eq. 51–52, §11 |
//!
//! All quantities are SI inside (m, s, rad); the thesis' printing errors are corrected where
//! noted in each module (see docs/design-notes.md §3 of the design notes).
//!
//! Typical use (one simulation step):
//! ```
//! use adcs_environment::{
//!     eclipse, eclipse::EclipseParams, frames, gmst_rad, parse_utc, sun_gci, Orbit,
//!     PropagationOptions, SimTime, SunSynchronousSpec,
//! };
//! let start = parse_utc("2019-03-20T12:00:00Z")?;
//! let orbit = Orbit::sun_synchronous(
//!     &SunSynchronousSpec::thesis_default(),
//!     start,
//!     PropagationOptions::default(),
//! )?;
//! let t = SimTime::from_secs(600).expect("in range");
//! let state = orbit.state_at(t);
//! let epoch = orbit.epoch_at(t);
//! let r_ecef = frames::gci_to_ecef_position(&state.r_gci_m, gmst_rad(&epoch));
//! let geo = frames::ecef_to_geodetic(&r_ecef);
//! let shadow = eclipse(&state.r_gci_m, &sun_gci(&epoch), &EclipseParams::default());
//! assert!(geo.alt_m > 480e3 && geo.alt_m < 520e3);
//! assert!(!shadow.eclipse); // ten minutes after a noon node crossing: sunlit
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod constants;
pub mod eclipse;
pub mod frames;
pub mod orbit;
pub mod sun;
pub mod time;

pub use eclipse::{EclipseParams, EclipseState, eclipse};
pub use frames::Geodetic;
pub use orbit::{
    KeplerElements, NodePass, Orbit, OrbitError, PropagationOptions, StateVector,
    SunSynchronousSpec,
};
pub use sun::{SunPosition, sun_gci, sun_unit_and_distance_from_jd};
pub use time::{Epoch, JulianDate, SimTime, TimeError, gmst_rad, julian_date, parse_utc};
