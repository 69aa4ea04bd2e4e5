//! Position of the Sun in GCI (thesis §5.4, eq. 38–46; The Astronomical Almanac low-precision
//! formula).
//!
//! # What is modelled
//! With `n = JD − 2 451 545.0` (days from J2000.0, eq. 36):
//! - mean longitude `L = 280.460° + 0.985 647 4° n` (eq. 38, corrected for aberration),
//! - mean anomaly `g = 357.528° + 0.985 600 3° n` (eq. 39),
//! - ecliptic longitude `λ = L + 1.915° sin g + 0.020° sin 2g` (eq. 41), ecliptic latitude ≈ 0,
//! - distance `R = 1.000 14 − 0.016 71 cos g − 0.000 14 cos 2g` AU (eq. 42, **corrected**: the
//!   thesis prints 0.016171),
//! - obliquity `ε = 23.439° − 0.000 000 4° n` (eq. 43),
//! - right ascension `α = atan2(cos ε sin λ, cos λ)`, declination `δ = asin(sin ε sin λ)`
//!   (eq. 44–45, written as proper two-argument functions),
//! - GCI unit vector `(cos λ, cos ε sin λ, sin ε sin λ)` (eq. 46, **corrected**: the thesis prints
//!   `x = R cos ε cos λ, y = R cos ε sin λ, z = sin ε`).
//!
//! # Assumptions and limitations
//! - The frame is the mean equator and equinox of date (the Almanac's frame), the same frame the
//!   GMST rotation of [`crate::frames`] assumes. Coordinates are apparent (aberration included in
//!   L), geocentric.
//! - Accuracy: the Almanac quotes 0.01° for 1950–2050; the tests measure ≤ 0.01° against astropy.
//!   The thesis' "better than 1°" is very conservative.
//! - `n` is taken from the UTC Julian date; the Almanac asks for TT. The ≈69 s difference moves
//!   the Sun by 0.0008°, well inside the model's accuracy.
//! - The Sun is a point; its 0.27° angular radius is not modelled by [`mod@crate::eclipse`] (cylindrical
//!   shadow, no penumbra).

use core::f64::consts::TAU;

use nalgebra::Vector3;

use crate::constants::AU_M;
use crate::time::{Epoch, JulianDate, julian_date};

/// Sun direction and distance in GCI (mean equator and equinox of date).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SunPosition {
    /// Unit vector from the Earth's centre to the Sun, GCI \[-\].
    pub unit_gci: Vector3<f64>,
    /// Earth–Sun distance \[m\].
    pub distance_m: f64,
    /// Ecliptic longitude λ \[rad, 0..2π\].
    pub ecliptic_longitude_rad: f64,
    /// Right ascension α \[rad, 0..2π\].
    pub right_ascension_rad: f64,
    /// Declination δ \[rad\].
    pub declination_rad: f64,
}

impl SunPosition {
    /// Earth-to-Sun position vector in GCI \[m\].
    #[must_use]
    pub fn position_gci_m(&self) -> Vector3<f64> {
        self.unit_gci * self.distance_m
    }
}

/// Sun position at an epoch (eq. 38–46, corrected).
#[must_use]
pub fn sun_gci(epoch: &Epoch) -> SunPosition {
    sun_gci_from_jd(&julian_date(epoch))
}

/// Sun position at a two-part Julian date (eq. 38–46, corrected).
#[must_use]
pub fn sun_gci_from_jd(jd: &JulianDate) -> SunPosition {
    let e = ecliptic_position(jd);
    let (sl, cl) = (e.sin_lambda, e.cos_lambda);
    let (se, ce) = (e.sin_eps, e.cos_eps);
    SunPosition {
        unit_gci: e.unit_gci(),
        distance_m: e.r_au * AU_M,
        ecliptic_longitude_rad: e.lambda_rad,
        right_ascension_rad: (ce * sl).atan2(cl).rem_euclid(TAU),
        declination_rad: (se * sl).asin(),
    }
}

/// The Sun's unit vector in GCI and its distance \[m\] at a two-part Julian date: exactly the
/// `unit_gci` and `distance_m` of [`sun_gci_from_jd`], without its right ascension and
/// declination (an `atan2` and an `asin` the plant's every-step environment does not read).
#[must_use]
pub fn sun_unit_and_distance_from_jd(jd: &JulianDate) -> (Vector3<f64>, f64) {
    let e = ecliptic_position(jd);
    (e.unit_gci(), e.r_au * AU_M)
}

/// Eq. 38–46 up to the rotation into GCI.
struct Ecliptic {
    lambda_rad: f64,
    r_au: f64,
    sin_lambda: f64,
    cos_lambda: f64,
    sin_eps: f64,
    cos_eps: f64,
}

impl Ecliptic {
    /// eq. 46 corrected: rotate the ecliptic direction (cos λ, sin λ, 0) about x by −ε.
    fn unit_gci(&self) -> Vector3<f64> {
        Vector3::new(
            self.cos_lambda,
            self.cos_eps * self.sin_lambda,
            self.sin_eps * self.sin_lambda,
        )
    }
}

fn ecliptic_position(jd: &JulianDate) -> Ecliptic {
    let n = jd.days_since_j2000();
    let l_deg = (280.460 + 0.985_647_4 * n).rem_euclid(360.0);
    let g_rad = (357.528 + 0.985_600_3 * n).rem_euclid(360.0).to_radians();
    let lambda_rad = (l_deg + 1.915 * g_rad.sin() + 0.020 * (2.0 * g_rad).sin())
        .to_radians()
        .rem_euclid(TAU);
    // eq. 42 with the corrected coefficient 0.01671.
    let r_au = 1.000_14 - 0.016_71 * g_rad.cos() - 0.000_14 * (2.0 * g_rad).cos();
    let eps_rad = (23.439 - 0.000_000_4 * n).to_radians();
    let (sin_lambda, cos_lambda) = lambda_rad.sin_cos();
    let (sin_eps, cos_eps) = eps_rad.sin_cos();
    Ecliptic {
        lambda_rad,
        r_au,
        sin_lambda,
        cos_lambda,
        sin_eps,
        cos_eps,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plant's every-step call gives `sun_gci_from_jd`'s direction and distance bit for bit
    /// (one shared computation), over 40 years at irregular instants.
    #[test]
    fn unit_and_distance_are_those_of_the_full_position() {
        for k in 0..20_000u32 {
            let jd = JulianDate {
                jd0_days: 2_451_544.5 + f64::from(k) * 0.73,
                day_fraction: f64::from(k % 997) / 997.0,
            };
            let full = sun_gci_from_jd(&jd);
            let (unit, distance) = sun_unit_and_distance_from_jd(&jd);
            for (a, b) in unit.iter().zip(full.unit_gci.iter()) {
                assert_eq!(a.to_bits(), b.to_bits(), "{jd:?}");
            }
            assert_eq!(distance.to_bits(), full.distance_m.to_bits(), "{jd:?}");
        }
    }

    /// Reference directions from astropy, mean equator and equinox of date, geocentric, apparent.
    ///
    /// Generated with CPython 3.11.7, `pip install astropy==6.1.7 numpy==2.1.3` (pyerfa 2.0.1.5,
    /// astropy-iers-data 0.2026.12.7.0.34.41, `iers.conf.auto_download = False`):
    /// ```python
    /// from astropy.utils import iers
    /// iers.conf.auto_download = False
    /// from astropy.time import Time
    /// from astropy.coordinates import get_sun, PrecessedGeocentric
    /// import astropy.units as u
    /// dates = ["2000-01-01T12:00:00Z","2006-01-01T00:00:00Z","2019-03-20T12:00:00Z","2019-06-21T06:00:00Z",
    ///          "2019-09-23T18:30:00Z","2019-12-22T04:19:00Z","2021-02-14T09:45:30Z","2024-07-04T23:00:00Z",
    ///          "2025-11-05T03:10:00Z","2030-05-17T16:00:00Z","2040-10-01T00:00:00Z"]
    /// for s in dates:
    ///     t = Time(s.rstrip("Z"), scale="utc")
    ///     c = get_sun(t).transform_to(PrecessedGeocentric(equinox=t, obstime=t))
    ///     print(f'    ("{s}", {c.ra.deg:.9f}, {c.dec.deg:.9f}, {c.distance.to(u.au).value:.9f}),')
    /// ```
    /// (`get_sun` uses ERFA's epv00 ephemeris with light-time and aberration; PrecessedGeocentric
    /// applies precession only, i.e. the mean equator and equinox of date.)
    /// Columns: UTC, RA \[deg\], Dec \[deg\], distance \[AU\].
    /// (Dates after 2025 print ERFA "dubious year" warnings: no future leap seconds are known.)
    const ASTROPY_SUN: &[(&str, f64, f64, f64)] = &[
        (
            "2000-01-01T12:00:00Z",
            281.282715364,
            -23.033700161,
            0.983327666,
        ),
        (
            "2006-01-01T00:00:00Z",
            281.335827189,
            -23.029502965,
            0.983353729,
        ),
        (
            "2019-03-20T12:00:00Z",
            359.625180311,
            -0.162285388,
            0.995756980,
        ),
        (
            "2019-06-21T06:00:00Z",
            89.575816803,
            23.436022424,
            1.016213036,
        ),
        (
            "2019-09-23T18:30:00Z",
            180.403295604,
            -0.174901917,
            1.003477701,
        ),
        (
            "2019-12-22T04:19:00Z",
            270.004895251,
            -23.436518241,
            0.983706448,
        ),
        (
            "2021-02-14T09:45:30Z",
            328.174735579,
            -12.876456129,
            0.987598439,
        ),
        (
            "2024-07-04T23:00:00Z",
            104.596076758,
            22.758018486,
            1.016725295,
        ),
        (
            "2025-11-05T03:10:00Z",
            220.507120556,
            -15.725240799,
            0.991541515,
        ),
        (
            "2030-05-17T16:00:00Z",
            54.502462895,
            19.438179634,
            1.011275420,
        ),
        (
            "2040-10-01T00:00:00Z",
            187.744913450,
            -3.342687692,
            1.001220309,
        ),
    ];

    /// Tolerance on the direction: twice the Almanac's quoted 0.01° accuracy.
    const SUN_DIRECTION_TOL_DEG: f64 = 0.02;
    /// Tolerance on the distance: the Almanac formula is good to ≈ 1e-4 AU; 3e-4 AU keeps margin.
    const SUN_DISTANCE_TOL_AU: f64 = 3e-4;

    #[test]
    fn sun_direction_matches_astropy() {
        let mut worst_deg = 0.0f64;
        let mut worst_au = 0.0f64;
        for &(utc, ra_deg, dec_deg, dist_au) in ASTROPY_SUN {
            let e = crate::time::parse_utc(utc).unwrap();
            let s = sun_gci(&e);
            let (ra, dec) = (ra_deg.to_radians(), dec_deg.to_radians());
            let truth = Vector3::new(dec.cos() * ra.cos(), dec.cos() * ra.sin(), dec.sin());
            let ang_deg = s
                .unit_gci
                .cross(&truth)
                .norm()
                .atan2(s.unit_gci.dot(&truth))
                .to_degrees();
            let d_au = (s.distance_m / AU_M - dist_au).abs();
            worst_deg = worst_deg.max(ang_deg);
            worst_au = worst_au.max(d_au);
            assert!(ang_deg < SUN_DIRECTION_TOL_DEG, "{utc}: {ang_deg}°");
            assert!(d_au < SUN_DISTANCE_TOL_AU, "{utc}: {d_au} AU");
            // RA/Dec fields agree with the unit vector.
            let (a, d) = (s.right_ascension_rad, s.declination_rad);
            let u = Vector3::new(d.cos() * a.cos(), d.cos() * a.sin(), d.sin());
            assert!((u - s.unit_gci).amax() < 1e-14);
        }
        eprintln!(
            "sun vs astropy: worst direction {worst_deg:.5}°, worst distance {worst_au:.2e} AU"
        );
    }

    /// Physical landmarks independent of any tool: the Sun is at the vernal equinox direction
    /// (RA ≈ 0, Dec ≈ 0) near 2019-03-20 21:58 UTC and at Dec ≈ +23.44° at the June solstice;
    /// the unit vector has unit norm and its Dec never exceeds the obliquity.
    #[test]
    fn sun_landmarks() {
        let eq = sun_gci(&crate::time::parse_utc("2019-03-20T21:58:00Z").unwrap());
        assert!(eq.declination_rad.to_degrees().abs() < SUN_DIRECTION_TOL_DEG);
        let sol = sun_gci(&crate::time::parse_utc("2019-06-21T15:54:00Z").unwrap());
        assert!((sol.declination_rad.to_degrees() - 23.436).abs() < SUN_DIRECTION_TOL_DEG);
        for k in 0..400 {
            let e = crate::time::parse_utc("2019-01-01T00:00:00Z").unwrap()
                + hifitime::Duration::from_days(f64::from(k));
            let s = sun_gci(&e);
            assert!((s.unit_gci.norm() - 1.0).abs() < 1e-15);
            assert!(s.declination_rad.to_degrees().abs() <= 23.44);
            assert!((0.983..=1.0168).contains(&(s.distance_m / AU_M)));
        }
    }
}
