//! The WGS 84 ellipsoid: geodetic ↔ ECEF conversions and the local north-east-down (NED) frame.
//!
//! One implementation shared by `adcs-environment` (orbit frames) and `adcs-geomag` (field
//! synthesis). It lives in this dependency-free base crate because `adcs-geomag` must not depend
//! on `adcs-environment` (the environment is to depend on the field model); `adcs-environment`
//! re-exports the constants in its `constants` module, the single public source of the Earth's
//! constants.
//!
//! # What is modelled
//! - **Ellipsoid**: the WGS 84 defining constants `a` and `f` (NIMA TR8350.2, 3rd ed., Table 3.1)
//!   and the derived `b = a (1 − f)`, `e² = f (2 − f)` (Table 3.3).
//! - **Geodetic → ECEF**: the closed form with the prime-vertical radius
//!   `N = a / √(1 − e² sin² φ)` (TR8350.2 eq. 4-14; WMM2025 technical report eq. 7–8).
//! - **ECEF → geodetic**: Bowring's (1976) iteration on the reduced latitude, iterated to
//!   convergence (2–3 passes anywhere from the surface to GEO), then the height from the
//!   closest-approach formula `h = p cos φ + z sin φ − a √(1 − e² sin² φ)`, well conditioned at all
//!   latitudes including the poles. Own implementation, checked against SOFA and pyerfa.
//! - **NED → ECEF** (thesis eq. 22, **corrected**, docs/design-notes.md §3): row 1, column 3 is `−cos φ cos λ`
//!   (printed `−cos φ sin λ`); "North-East-Up" in §4.4.5 means North-East-Down. The columns are
//!   the north, east and down unit vectors in ECEF.
//!
//! # Assumptions and limitations
//! - Geodetic conversion is not defined at the Earth's centre: it returns latitude 0 and height
//!   `−a` there. On the polar axis (`x = y = 0`) the longitude is returned as 0.
//! - Angles in radians, lengths in metres; no input validation (callers validate their own
//!   typed coordinates).

use nalgebra::{Matrix3, Vector3};

/// WGS 84 semi-major axis (equatorial radius) `a` \[m\] (NIMA TR8350.2, Table 3.1, defining).
pub const A_M: f64 = 6_378_137.0;

/// WGS 84 flattening `f = 1/298.257223563` \[-\] (NIMA TR8350.2, Table 3.1, defining).
pub const F: f64 = 1.0 / 298.257_223_563;

/// WGS 84 semi-minor (polar) axis `b = a (1 − f)` \[m\] (≈ 6 356 752.314 245 m, TR8350.2 Table 3.3).
pub const B_M: f64 = A_M * (1.0 - F);

/// WGS 84 first eccentricity squared `e² = f (2 − f)` \[-\] (≈ 6.694 379 990 14e-3, TR8350.2
/// Table 3.3).
pub const E2: f64 = F * (2.0 - F);

/// Cylindrical ECEF coordinates `(p, z)` of a geodetic point, `p = √(x² + y²)` \[m\]: the
/// meridian-plane part of [`geodetic_to_ecef`] (the field synthesis needs only these).
#[inline]
#[must_use]
pub fn geodetic_to_meridian(lat_rad: f64, height_m: f64) -> (f64, f64) {
    let (s, c) = lat_rad.sin_cos();
    let n = A_M / (1.0 - E2 * s * s).sqrt(); // prime-vertical radius of curvature N
    ((n + height_m) * c, (n * (1.0 - E2) + height_m) * s)
}

/// ECEF position \[m\] of the geodetic latitude `lat_rad`, longitude `lon_rad` and height above the
/// ellipsoid `height_m`.
#[must_use]
pub fn geodetic_to_ecef(lat_rad: f64, lon_rad: f64, height_m: f64) -> Vector3<f64> {
    let (p, z) = geodetic_to_meridian(lat_rad, height_m);
    let (sl, cl) = lon_rad.sin_cos();
    Vector3::new(p * cl, p * sl, z)
}

/// Geodetic `(lat_rad, lon_rad, height_m)` of an ECEF position \[m\]: latitude in `[−π/2, π/2]`,
/// longitude in `(−π, π]` (0 on the polar axis), height above the ellipsoid.
#[must_use]
pub fn ecef_to_geodetic(r_ecef_m: &Vector3<f64>) -> (f64, f64, f64) {
    let (a, b, e2) = (A_M, B_M, E2);
    let one_minus_f = 1.0 - F;
    let ep2 = e2 / (1.0 - e2); // second eccentricity squared
    let (x, y, z) = (r_ecef_m.x, r_ecef_m.y, r_ecef_m.z);
    let p = x.hypot(y);
    if p == 0.0 {
        // On the polar axis: latitude ±90° (0 at the centre), height along the axis.
        let lat_rad = if z > 0.0 {
            core::f64::consts::FRAC_PI_2
        } else if z < 0.0 {
            -core::f64::consts::FRAC_PI_2
        } else {
            0.0
        };
        let height_m = if z == 0.0 { -a } else { z.abs() - b };
        return (lat_rad, 0.0, height_m);
    }
    let lon_rad = y.atan2(x);
    // Bowring: start from the reduced latitude of the point's geocentric direction.
    let mut beta = z.atan2(one_minus_f * p);
    let mut lat = 0.0;
    // Converges quadratically-to-cubically; 2–3 passes suffice from LEO to GEO. The cap only
    // guards against pathological input near the centre.
    const MAX_ITER: usize = 10;
    const LAT_CONVERGED_RAD: f64 = 1e-15;
    for _ in 0..MAX_ITER {
        let (sb, cb) = beta.sin_cos();
        let new_lat = (z + ep2 * b * sb * sb * sb).atan2(p - e2 * a * cb * cb * cb);
        let (sl, cl) = new_lat.sin_cos();
        let new_beta = (one_minus_f * sl).atan2(cl);
        let converged = (new_lat - lat).abs() < LAT_CONVERGED_RAD;
        lat = new_lat;
        beta = new_beta;
        if converged {
            break;
        }
    }
    let (sl, cl) = lat.sin_cos();
    let height_m = p * cl + z * sl - a * (1.0 - e2 * sl * sl).sqrt();
    (lat, lon_rad, height_m)
}

/// Rotation taking NED components to ECEF components at geodetic `lat_rad`, `lon_rad` (thesis
/// eq. 22, corrected): `v_ecef = A · v_ned`; the columns are north, east and down in ECEF.
#[must_use]
pub fn ned_to_ecef(lat_rad: f64, lon_rad: f64) -> Matrix3<f64> {
    let (sp, cp) = lat_rad.sin_cos();
    let (sl, cl) = lon_rad.sin_cos();
    Matrix3::new(
        -sp * cl,
        -sl,
        -cp * cl, // eq. 22 prints −cos φ sin λ here (docs/design-notes.md §3)
        -sp * sl,
        cl,
        -cp * sl,
        cp,
        0.0,
        -sp,
    )
}

/// Rotation taking ECEF components to NED components (transpose of [`ned_to_ecef`]).
#[must_use]
pub fn ecef_to_ned(lat_rad: f64, lon_rad: f64) -> Matrix3<f64> {
    ned_to_ecef(lat_rad, lon_rad).transpose()
}

#[cfg(test)]
// Reference literals are kept exactly as published (SOFA prints more digits than f64 holds).
#[allow(clippy::excessive_precision)]
mod tests;
