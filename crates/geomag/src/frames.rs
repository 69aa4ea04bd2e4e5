//! WGS84 geodetic coordinates, ECEF, the local NED frame, and the WMM decimal-year convention.
//!
//! The ellipsoid and its conversions are the workspace's one implementation in
//! `adcs_attitude::wgs84` (shared with `adcs-environment`, which this crate must not depend on);
//! this module types them with [`Geodetic`] (validated latitude, height above the ellipsoid):
//! * Geodetic → ECEF is the closed form (WMM2025 technical report, eq. 7–8; NIMA TR8350.2).
//! * ECEF → geodetic is Bowring's iteration on the reduced latitude, converged to ~1e-15 rad,
//!   with the height `h = p cos φ + z sin φ − a √(1 − e² sin² φ)`, which is well conditioned at
//!   all latitudes including the poles (checked there against SOFA and pyerfa).
//! * NED → ECEF is thesis eq. 22 **with the printing error fixed** (docs/design-notes.md §3): row 1, column 3 is
//!   `−cos φ cos λ` (printed `−cos φ sin λ`). The columns are the north, east and down unit
//!   vectors expressed in ECEF.

use crate::error::GeomagError;
use adcs_attitude::wgs84;
use nalgebra::Vector3;

pub use adcs_attitude::wgs84::{
    A_M as WGS84_A_M, E2 as WGS84_E2, F as WGS84_F, ecef_to_ned, geodetic_to_meridian, ned_to_ecef,
};

/// A point given by WGS84 geodetic coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geodetic {
    /// Geodetic latitude, radians, north positive, in `[-π/2, π/2]`.
    pub lat_rad: f64,
    /// Longitude, radians, east positive (any finite value).
    pub lon_rad: f64,
    /// Height above the WGS84 ellipsoid, metres.
    pub height_m: f64,
}

impl Geodetic {
    /// From radians and metres.
    pub fn new(lat_rad: f64, lon_rad: f64, height_m: f64) -> Self {
        Self {
            lat_rad,
            lon_rad,
            height_m,
        }
    }

    /// From degrees (latitude, longitude) and metres.
    pub fn from_degrees(lat_deg: f64, lon_deg: f64, height_m: f64) -> Self {
        Self::new(lat_deg.to_radians(), lon_deg.to_radians(), height_m)
    }

    /// Checks finiteness and the latitude range.
    pub(crate) fn validate(&self) -> Result<(), GeomagError> {
        for (field, value) in [
            ("lat_rad", self.lat_rad),
            ("lon_rad", self.lon_rad),
            ("height_m", self.height_m),
        ] {
            if !value.is_finite() {
                return Err(GeomagError::NonFinite { field, value });
            }
        }
        if self.lat_rad.abs() > std::f64::consts::FRAC_PI_2 {
            return Err(GeomagError::LatitudeOutOfRange {
                lat_rad: self.lat_rad,
            });
        }
        Ok(())
    }
}

/// WGS84 geodetic → ECEF position, metres.
pub fn geodetic_to_ecef(pos: &Geodetic) -> Vector3<f64> {
    wgs84::geodetic_to_ecef(pos.lat_rad, pos.lon_rad, pos.height_m)
}

/// ECEF position (metres) → WGS84 geodetic latitude, longitude in `(-π, π]`, height.
///
/// Defined everywhere except the Earth's centre. At the poles (`x = y = 0`) the longitude is 0.
pub fn ecef_to_geodetic(r_ecef_m: &Vector3<f64>) -> Geodetic {
    let (lat_rad, lon_rad, height_m) = wgs84::ecef_to_geodetic(r_ecef_m);
    Geodetic {
        lat_rad,
        lon_rad,
        height_m,
    }
}

fn is_leap_year(year: i32) -> bool {
    (year % 4 == 0 && year % 100 != 0) || year % 400 == 0
}

/// Decimal year in the WMM convention: `year + (day_of_year − 1 + seconds_of_day/86400) / days_in_year`,
/// with `day_of_year` 1 on 1 January and `days_in_year` 365 or 366.
///
/// With `seconds_of_day = 0` this is exactly WMM's `MAG_DateToYear`
/// (`year + (day_of_year − 1)/days_in_year`); the seconds term continues the same linear scale
/// inside the day. The time scale (UTC, TT, …) is irrelevant at the models' precision: one
/// minute is 2e-6 yr, i.e. < 0.001 nT of secular change.
pub fn decimal_year(
    year: i32,
    month: u32,
    day: u32,
    seconds_of_day: f64,
) -> Result<f64, GeomagError> {
    const DAYS_IN_MONTH: [u32; 12] = [31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31];
    let bad = |reason| GeomagError::InvalidDate {
        year,
        month,
        day,
        reason,
    };
    if !(1..=12).contains(&month) {
        return Err(bad("month must be 1..=12"));
    }
    let leap = is_leap_year(year);
    let month_len = DAYS_IN_MONTH[(month - 1) as usize] + u32::from(leap && month == 2);
    if day == 0 || day > month_len {
        return Err(bad("day does not exist in this month"));
    }
    if !(0.0..=86_400.0).contains(&seconds_of_day) {
        return Err(GeomagError::InvalidSecondsOfDay { seconds_of_day });
    }
    let day_of_year: u32 = DAYS_IN_MONTH[..(month - 1) as usize].iter().sum::<u32>()
        + u32::from(leap && month > 2)
        + day;
    let days_in_year = if leap { 366.0 } else { 365.0 };
    Ok(f64::from(year) + (f64::from(day_of_year - 1) + seconds_of_day / 86_400.0) / days_in_year)
}

#[cfg(test)]
mod tests {
    use super::*;

    // SOFA/ERFA published test values (t_sofa_c.c, `iauGc2gd` / `iauGd2gc` with WGS84), copied
    // from /work/shared/refs/sofa_erfa_published_test_values.csv, with SOFA's own tolerances.
    const SOFA_LAT_TOL_RAD: f64 = 1e-14;
    const SOFA_HEIGHT_TOL_M: f64 = 1e-8;
    const SOFA_XYZ_TOL_M: f64 = 1e-7;

    #[test]
    #[allow(clippy::excessive_precision)] // SOFA's literals, copied verbatim
    fn ecef_to_geodetic_matches_sofa_gc2gd() {
        let g = ecef_to_geodetic(&Vector3::new(2e6, 3e6, 5.244e6));
        assert!((g.lon_rad - 0.982_793_723_247_329_068_0).abs() < SOFA_LAT_TOL_RAD);
        assert!((g.lat_rad - 0.971_601_848_190_754_59).abs() < SOFA_LAT_TOL_RAD);
        assert!(
            (g.height_m - 331.417_246_142_605_989_2).abs() < SOFA_HEIGHT_TOL_M,
            "{}",
            g.height_m
        );
    }

    #[test]
    #[allow(clippy::excessive_precision)] // SOFA's literals, copied verbatim
    fn geodetic_to_ecef_matches_sofa_gd2gc() {
        let r = geodetic_to_ecef(&Geodetic::new(-0.5, 3.1, 2500.0));
        assert!((r.x - -5_599_000.557_704_994_7).abs() < SOFA_XYZ_TOL_M);
        assert!((r.y - 233_011.672_234_792_03).abs() < SOFA_XYZ_TOL_M);
        assert!((r.z - -3_040_909.470_698_336_3).abs() < SOFA_XYZ_TOL_M);
    }

    #[test]
    fn decimal_year_follows_wmm_convention() {
        assert_eq!(decimal_year(2025, 1, 1, 0.0).unwrap(), 2025.0);
        // 2 July 2027 is day 183 of a common year.
        assert_eq!(
            decimal_year(2027, 7, 2, 0.0).unwrap(),
            2027.0 + 182.0 / 365.0
        );
        assert_eq!(
            decimal_year(2020, 12, 31, 0.0).unwrap(),
            2020.0 + 365.0 / 366.0
        );
        assert_eq!(
            decimal_year(2019, 3, 1, 43_200.0).unwrap(),
            2019.0 + 59.5 / 365.0
        );
        assert_eq!(
            decimal_year(2020, 3, 1, 0.0).unwrap(),
            2020.0 + 60.0 / 366.0
        );
        assert!(decimal_year(2019, 2, 29, 0.0).is_err());
        assert!(decimal_year(2000, 2, 29, 0.0).is_ok());
        assert!(decimal_year(1900, 2, 29, 0.0).is_err());
        assert!(decimal_year(2019, 13, 1, 0.0).is_err());
        assert!(decimal_year(2019, 1, 1, -1.0).is_err());
        assert!(decimal_year(2019, 1, 1, f64::NAN).is_err());
    }
}
