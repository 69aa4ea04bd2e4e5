//! Earth-shadow (eclipse) conditions with atmospheric margins (thesis §5.6, eq. 51–52; mode
//! logic §11, table 10 and the precision-gyro / sun-sensor state machines, figs. 75–76).
//!
//! # What is modelled
//! The Sun is a point at infinite distance, so the Earth's shadow is a **cylinder** of radius R
//! along −ŝ (thesis fig. 13; Brown, *Elements of Spacecraft Design*, 2002). With
//! `α = arccos(ŝ · r̂)` the Sun–Earth–satellite angle (eq. 51), the satellite is in the shadow of a
//! sphere of radius R when
//!
//! `α > α_eclipse = π − arcsin(R / |r|)`   (eq. 52, **corrected**: the thesis prints R/(R − h);
//! with |r| = R + h it is `π − arcsin(R/(R + h))`, docs/design-notes.md §3).
//!
//! This is exactly the cylinder condition (behind the terminator plane and within R of the
//! shadow axis). |r| is used directly, so no separate altitude is needed.
//!
//! Three conditions are returned ([`EclipseState`]):
//! - `in_shadow`: the geometric cylinder of radius R (no atmosphere);
//! - `eclipse`: thesis `eclipse_status`, "in eclipse, small margin": radius R + `eclipse_margin_m`,
//!   the atmosphere treated as opaque up to that height (§5.6, α′_eclipse with R′ = R + h_atm).
//!   It powers the sun sensor off (fig. 76);
//! - `pre_eclipse`: thesis `pre_eclipse_status`, "in eclipse, large margin": radius
//!   R + `pre_eclipse_margin_m`. It becomes true *before* the eclipse and false *after* it (the
//!   shadow cylinder is symmetric), so the precision gyro is on before the sun sensor is switched
//!   off and until after it is back (§11, fig. 75).
//!
//! A larger radius R′ gives a smaller α′ = π − arcsin(R′/|r|), i.e. the condition starts earlier.
//! The lead time over the geometric shadow is about (α_eclipse − α′)/n for mean motion n (see
//! [`EclipseParams::lead_time_s`]).
//!
//! # Assumptions and limitations
//! - Cylinder, not cone: no penumbra (crossing it takes ≈ 8 s in LEO) and no umbra taper (≈ 12 km
//!   at LEO distances behind the Earth). The shadowing body is a sphere of radius
//!   `earth_radius_m`; the thesis uses the polar radius (≈ 6357 km) for its near-polar orbit,
//!   which is the default here. The ellipsoid is not modelled.
//! - The thesis gives no values for the margins. Defaults: 50 km for `eclipse` (the height below
//!   which the atmosphere absorbs and refracts most sunlight grazing the limb) and 200 km for
//!   `pre_eclipse` (≈ 60 s of lead at 500 km). Both are scenario parameters.
//! - If R′ ≥ |r| (margin above the satellite), α′ is taken as π/2: the whole night hemisphere.

use nalgebra::Vector3;
use thiserror::Error;

use crate::constants::{MU_EARTH_M3_S2, R_EARTH_POLAR_M};
use crate::sun::SunPosition;

/// Errors of the eclipse module.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EclipseError {
    /// A parameter is out of range.
    #[error("eclipse parameter `{field}` = {value} is invalid: expected {expected}")]
    InvalidParameter {
        /// Field name.
        field: &'static str,
        /// Given value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
}

/// Parameters of the shadow model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EclipseParams {
    /// Radius of the shadowing sphere R \[m\]. Default: WGS 84 polar radius (thesis §5.6).
    pub earth_radius_m: f64,
    /// Atmospheric margin h_atm of `eclipse_status` (small margin) \[m\]. Default 50 km.
    pub eclipse_margin_m: f64,
    /// Margin of `pre_eclipse_status` (large margin) \[m\]. Default 200 km. Must be ≥
    /// `eclipse_margin_m` so that pre-eclipse brackets the eclipse.
    pub pre_eclipse_margin_m: f64,
}

impl Default for EclipseParams {
    fn default() -> Self {
        Self {
            earth_radius_m: R_EARTH_POLAR_M,
            eclipse_margin_m: 50e3,
            pre_eclipse_margin_m: 200e3,
        }
    }
}

impl EclipseParams {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`EclipseError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), EclipseError> {
        let bad = |field, value, expected| EclipseError::InvalidParameter {
            field,
            value,
            expected,
        };
        if !(self.earth_radius_m.is_finite() && self.earth_radius_m > 0.0) {
            return Err(bad(
                "earth_radius_m",
                self.earth_radius_m,
                "a finite radius > 0 m",
            ));
        }
        if !(self.eclipse_margin_m.is_finite() && self.eclipse_margin_m >= 0.0) {
            return Err(bad(
                "eclipse_margin_m",
                self.eclipse_margin_m,
                "a finite height >= 0 m",
            ));
        }
        if !(self.pre_eclipse_margin_m.is_finite()
            && self.pre_eclipse_margin_m >= self.eclipse_margin_m)
        {
            return Err(bad(
                "pre_eclipse_margin_m",
                self.pre_eclipse_margin_m,
                "a finite height >= eclipse_margin_m",
            ));
        }
        Ok(())
    }

    /// Approximate time by which `pre_eclipse` leads `eclipse` for a circular orbit of radius
    /// `orbit_radius_m` \[s\]: (α_eclipse − α_pre) / n.
    #[must_use]
    pub fn lead_time_s(&self, orbit_radius_m: f64) -> f64 {
        let n = (MU_EARTH_M3_S2 / orbit_radius_m.powi(3)).sqrt();
        let a_ecl = shadow_angle_rad(self.earth_radius_m + self.eclipse_margin_m, orbit_radius_m);
        let a_pre = shadow_angle_rad(
            self.earth_radius_m + self.pre_eclipse_margin_m,
            orbit_radius_m,
        );
        (a_ecl - a_pre) / n
    }
}

/// The three shadow conditions and the angles behind them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EclipseState {
    /// Sun–Earth–satellite angle α (eq. 51) \[rad\], 0 at the sub-solar point, π behind the Earth.
    pub alpha_rad: f64,
    /// Threshold of the geometric shadow, π − arcsin(R/|r|) \[rad\].
    pub alpha_shadow_rad: f64,
    /// Threshold of `eclipse` (R + eclipse margin) \[rad\].
    pub alpha_eclipse_rad: f64,
    /// Threshold of `pre_eclipse` (R + pre-eclipse margin) \[rad\].
    pub alpha_pre_eclipse_rad: f64,
    /// In the geometric cylindrical shadow of radius R.
    pub in_shadow: bool,
    /// Thesis `eclipse_status` (small margin).
    pub eclipse: bool,
    /// Thesis `pre_eclipse_status` (large margin).
    pub pre_eclipse: bool,
}

/// α threshold π − arcsin(R′/|r|) (eq. 52 corrected), π/2 if R′ ≥ |r|.
fn shadow_angle_rad(radius_m: f64, r_norm_m: f64) -> f64 {
    let ratio = radius_m / r_norm_m;
    if ratio >= 1.0 {
        core::f64::consts::FRAC_PI_2
    } else {
        core::f64::consts::PI - ratio.asin()
    }
}

/// Shadow conditions of a satellite at `r_gci_m` for the Sun at `sun` (eq. 51–52 corrected).
#[must_use]
pub fn eclipse(r_gci_m: &Vector3<f64>, sun: &SunPosition, params: &EclipseParams) -> EclipseState {
    let r_n = r_gci_m.norm();
    // atan2 form of eq. 51: accurate near 0 and π, where arccos loses precision.
    let alpha_rad = r_gci_m
        .cross(&sun.unit_gci)
        .norm()
        .atan2(r_gci_m.dot(&sun.unit_gci));
    let alpha_shadow_rad = shadow_angle_rad(params.earth_radius_m, r_n);
    let alpha_eclipse_rad = shadow_angle_rad(params.earth_radius_m + params.eclipse_margin_m, r_n);
    let alpha_pre_eclipse_rad =
        shadow_angle_rad(params.earth_radius_m + params.pre_eclipse_margin_m, r_n);
    EclipseState {
        alpha_rad,
        alpha_shadow_rad,
        alpha_eclipse_rad,
        alpha_pre_eclipse_rad,
        in_shadow: alpha_rad > alpha_shadow_rad,
        eclipse: alpha_rad > alpha_eclipse_rad,
        pre_eclipse: alpha_rad > alpha_pre_eclipse_rad,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::constants::R_EARTH_EQUATORIAL_M;
    use crate::orbit::{Orbit, PropagationOptions, SunSynchronousSpec};
    use crate::sun::sun_gci;
    use crate::time::{SimTime, parse_utc};

    fn sun_along_x() -> SunPosition {
        SunPosition {
            unit_gci: Vector3::x(),
            distance_m: crate::constants::AU_M,
            ecliptic_longitude_rad: 0.0,
            right_ascension_rad: 0.0,
            declination_rad: 0.0,
        }
    }

    #[test]
    fn behind_earth_is_eclipsed_and_sunward_is_not() {
        let p = EclipseParams::default();
        let sun = sun_along_x();
        let r = 6_878_137.0;
        let behind = eclipse(&Vector3::new(-r, 0.0, 0.0), &sun, &p);
        assert!(behind.in_shadow && behind.eclipse && behind.pre_eclipse);
        assert!((behind.alpha_rad - core::f64::consts::PI).abs() < 1e-15);
        let sunward = eclipse(&Vector3::new(r, 0.0, 0.0), &sun, &p);
        assert!(!sunward.in_shadow && !sunward.eclipse && !sunward.pre_eclipse);
        // Beside the Earth (terminator plane): lit.
        let side = eclipse(&Vector3::new(0.0, r, 0.0), &sun, &p);
        assert!(!side.pre_eclipse);
        // Cylinder geometry, independent of eq. 52: behind the Earth at a distance ρ from the
        // shadow axis, shadowed iff ρ < R (checked 1 m either side of each radius).
        for (radius, pick) in [
            (p.earth_radius_m, 0usize),
            (p.earth_radius_m + p.eclipse_margin_m, 1),
            (p.earth_radius_m + p.pre_eclipse_margin_m, 2),
        ] {
            for (rho, expect) in [(radius - 1.0, true), (radius + 1.0, false)] {
                let x = -(r * r - rho * rho).sqrt();
                let s = eclipse(&Vector3::new(x, rho * 0.6, rho * 0.8), &sun, &p);
                let got = [s.in_shadow, s.eclipse, s.pre_eclipse][pick];
                assert_eq!(got, expect, "radius {radius}, rho {rho}");
            }
        }
    }

    #[test]
    fn params_validate_and_lead_time() {
        assert!(EclipseParams::default().validate().is_ok());
        let bad = EclipseParams {
            pre_eclipse_margin_m: 10e3,
            ..EclipseParams::default()
        };
        assert!(matches!(
            bad.validate(),
            Err(EclipseError::InvalidParameter {
                field: "pre_eclipse_margin_m",
                ..
            })
        ));
        let bad = EclipseParams {
            earth_radius_m: f64::NAN,
            ..EclipseParams::default()
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("earth_radius_m")
        );
        // Default lead at 500 km: (arcsin(6556.75/6878.137) − arcsin(6406.75/6878.137)) / n.
        let lead = EclipseParams::default().lead_time_s(R_EARTH_EQUATORIAL_M + 500e3);
        assert!((40.0..90.0).contains(&lead), "{lead}");
        // A margin above the satellite covers the whole night side.
        let s = eclipse(
            &Vector3::new(-1.0, 7e6, 0.0),
            &sun_along_x(),
            &EclipseParams {
                pre_eclipse_margin_m: 1e6,
                ..EclipseParams::default()
            },
        );
        assert!(s.pre_eclipse && !s.eclipse);
    }

    /// Eclipse fraction of a 500 km noon/midnight SSO at the March equinox over one orbit,
    /// sampled every second, against the analytic cylinder value
    /// `f = arccos(√(r² − R²) / (r cos β)) / π` with β the Sun's angle to the orbit plane
    /// (computed here from the geometry, not from the code under test).
    #[test]
    fn eclipse_fraction_of_noon_sso_matches_geometry() {
        /// One 1 s sample at each of the two shadow boundaries (2 / 5677) plus the Sun's motion
        /// over one orbit (0.065°, which moves β by < 0.01°).
        const FRACTION_TOL: f64 = 1e-3;
        let epoch = parse_utc("2019-03-20T12:00:00Z").unwrap();
        let orbit = Orbit::sun_synchronous(
            &SunSynchronousSpec::thesis_default(),
            epoch,
            PropagationOptions::default(),
        )
        .unwrap();
        let sun = sun_gci(&epoch);
        let period = orbit.period_s();
        let n_samples = period.floor() as i64;
        for params in [
            EclipseParams {
                earth_radius_m: R_EARTH_EQUATORIAL_M,
                eclipse_margin_m: 0.0,
                pre_eclipse_margin_m: 0.0,
            },
            EclipseParams::default(),
        ] {
            let mut counts = [0u32; 3];
            for k in 0..n_samples {
                let s = orbit.state_at(SimTime::from_secs(k).unwrap());
                let e = eclipse(&s.r_gci_m, &sun, &params);
                counts[0] += u32::from(e.in_shadow);
                counts[1] += u32::from(e.eclipse);
                counts[2] += u32::from(e.pre_eclipse);
            }
            let s0 = orbit.state_at(SimTime::ZERO);
            let r = s0.r_gci_m.norm();
            let h_hat = s0.r_gci_m.cross(&s0.v_gci_m_s).normalize();
            let beta = sun.unit_gci.dot(&h_hat).asin();
            let analytic = |radius: f64| {
                ((r * r - radius * radius).sqrt() / (r * beta.cos())).acos() / core::f64::consts::PI
            };
            let radii = [
                params.earth_radius_m,
                params.earth_radius_m + params.eclipse_margin_m,
                params.earth_radius_m + params.pre_eclipse_margin_m,
            ];
            for (count, radius) in counts.iter().zip(radii) {
                let frac = f64::from(*count) / n_samples as f64;
                let want = analytic(radius);
                eprintln!(
                    "eclipse fraction R'={:.1} km: sampled {frac:.5}, analytic {want:.5} (beta {:.3}°)",
                    radius / 1e3,
                    beta.to_degrees()
                );
                assert!((frac - want).abs() < FRACTION_TOL);
            }
        }
    }
}
