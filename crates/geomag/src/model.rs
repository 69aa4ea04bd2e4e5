//! Models (coefficients + validity) and their evaluation in geodetic NED and ECEF.

use crate::error::{GeomagError, ParseError};
use crate::frames::{Geodetic, ecef_to_geodetic, geodetic_to_meridian};
use crate::parse::{Coeffs, MAX_DEGREE, N_COEFFS, idx, parse_cof, parse_shc};
use crate::synthesis::Basis;
use adcs_attitude::wgs84;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;
use std::sync::OnceLock;

/// Nanotesla per tesla.
pub const NT_PER_T: f64 = 1e9;

/// WMM height range: −1 km to 850 km above the WGS84 ellipsoid (WMM2025 technical report §1.1).
pub const WMM_HEIGHT_MIN_M: f64 = -1_000.0;
/// See [`WMM_HEIGHT_MIN_M`].
pub const WMM_HEIGHT_MAX_M: f64 = 850_000.0;
/// IGRF height range chosen here: −1 km to 6000 km. IGRF describes the internal (core) field
/// and has no published upper bound; above a few thousand kilometres the magnetospheric
/// (external) fields that IGRF omits become a sizeable fraction of the total, so 6000 km is a
/// deliberately conservative limit that covers LEO and the lower MEO shells.
pub const IGRF_HEIGHT_MIN_M: f64 = -1_000.0;
/// See [`IGRF_HEIGHT_MIN_M`].
pub const IGRF_HEIGHT_MAX_M: f64 = 6_000_000.0;
/// Life span of a WMM release, years after its epoch.
pub const WMM_LIFESPAN_YEARS: f64 = 5.0;

/// Source of the built-in model to use when [`ModelKind::Dipole`] is requested by name.
pub const DIPOLE_DEFAULT_SOURCE: ModelKind = ModelKind::Igrf14;

/// The models a scenario can choose by name (`"wmm2015"`, `"wmm2015v2"`, `"wmm2025"`,
/// `"igrf14"`, `"dipole"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// WMM2015, original release (2014-12-15), valid 2015.0–2020.0.
    Wmm2015,
    /// WMM2015 out-of-cycle update (2018-09-18), valid 2015.0–2020.0.
    Wmm2015v2,
    /// WMM2025 (2024-11-13), valid 2025.0–2030.0.
    Wmm2025,
    /// IGRF-14, degree 13, valid 1900.0–2030.0.
    Igrf14,
    /// Tilted dipole: degree-1 terms of a source model frozen at an epoch
    /// (by name: [`DIPOLE_DEFAULT_SOURCE`]; see [`Model::tilted_dipole`]).
    Dipole,
}

impl ModelKind {
    /// All kinds, in declaration order.
    pub const ALL: [ModelKind; 5] = [
        Self::Wmm2015,
        Self::Wmm2015v2,
        Self::Wmm2025,
        Self::Igrf14,
        Self::Dipole,
    ];

    /// The lowercase name accepted by [`FromStr`] and serde.
    pub fn name(self) -> &'static str {
        match self {
            Self::Wmm2015 => "wmm2015",
            Self::Wmm2015v2 => "wmm2015v2",
            Self::Wmm2025 => "wmm2025",
            Self::Igrf14 => "igrf14",
            Self::Dipole => "dipole",
        }
    }
}

impl fmt::Display for ModelKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ModelKind {
    type Err = GeomagError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| GeomagError::UnknownModel { name: s.to_owned() })
    }
}

/// Where a model may be evaluated. Both bounds are inclusive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Validity {
    /// First valid epoch, decimal year.
    pub epoch_min_year: f64,
    /// Last valid epoch, decimal year.
    pub epoch_max_year: f64,
    /// Lowest height above the WGS84 ellipsoid, metres.
    pub height_min_m: f64,
    /// Highest height above the WGS84 ellipsoid, metres.
    pub height_max_m: f64,
}

/// Magnetic field in the geodetic NED frame, tesla.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldNed {
    /// North component X, tesla.
    pub north_t: f64,
    /// East component Y, tesla.
    pub east_t: f64,
    /// Down component Z, tesla.
    pub down_t: f64,
}

impl FieldNed {
    /// North component X in nT.
    pub fn x_nt(&self) -> f64 {
        self.north_t * NT_PER_T
    }
    /// East component Y in nT.
    pub fn y_nt(&self) -> f64 {
        self.east_t * NT_PER_T
    }
    /// Down component Z in nT.
    pub fn z_nt(&self) -> f64 {
        self.down_t * NT_PER_T
    }
    /// `[north, east, down]` in tesla.
    pub fn as_vector_t(&self) -> Vector3<f64> {
        Vector3::new(self.north_t, self.east_t, self.down_t)
    }
    /// Horizontal intensity H, tesla.
    pub fn horizontal_t(&self) -> f64 {
        self.north_t.hypot(self.east_t)
    }
    /// Total intensity F, tesla.
    pub fn total_t(&self) -> f64 {
        self.as_vector_t().norm()
    }
    /// Inclination I (positive down), radians.
    pub fn inclination_rad(&self) -> f64 {
        self.down_t.atan2(self.horizontal_t())
    }
    /// Declination D (positive east of true north), radians.
    pub fn declination_rad(&self) -> f64 {
        self.east_t.atan2(self.north_t)
    }
}

/// Secular variation (time derivative) of the field in the geodetic NED frame, tesla per year.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldRateNed {
    /// dX/dt, tesla per year.
    pub north_t_per_year: f64,
    /// dY/dt, tesla per year.
    pub east_t_per_year: f64,
    /// dZ/dt, tesla per year.
    pub down_t_per_year: f64,
}

impl FieldRateNed {
    /// dX/dt in nT/yr.
    pub fn x_nt_per_year(&self) -> f64 {
        self.north_t_per_year * NT_PER_T
    }
    /// dY/dt in nT/yr.
    pub fn y_nt_per_year(&self) -> f64 {
        self.east_t_per_year * NT_PER_T
    }
    /// dZ/dt in nT/yr.
    pub fn z_nt_per_year(&self) -> f64 {
        self.down_t_per_year * NT_PER_T
    }
}

/// Time dependence of the coefficients.
#[derive(Debug, Clone, PartialEq)]
enum Coefficients {
    /// `c(t) = c0 + (t − epoch) ċ` (WMM; also the frozen dipole with `ċ = 0`).
    Secular {
        epoch_year: f64,
        g: Box<Coeffs>,
        h: Box<Coeffs>,
        g_dot: Box<Coeffs>,
        h_dot: Box<Coeffs>,
    },
    /// Piecewise-linear between snapshots (IGRF). The rate on `[t_i, t_{i+1}]` is the
    /// difference quotient; the last interval's is the final secular variation.
    Snapshots {
        epochs_year: Vec<f64>,
        g: Vec<Coeffs>,
        h: Vec<Coeffs>,
    },
}

/// Coefficients and their rates at one epoch (stack only).
struct Evaluated {
    g: Coeffs,
    h: Coeffs,
    g_dot: Coeffs,
    h_dot: Coeffs,
}

/// A geomagnetic main-field model: coefficients, the degree used, and where it is valid.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    kind: ModelKind,
    name: String,
    degree: usize,
    validity: Validity,
    coefficients: Coefficients,
}

const WMM2015_COF: &str = include_str!("../data/WMM2015.COF");
const WMM2015V2_COF: &str = include_str!("../data/WMM2015v2.COF");
const WMM2025_COF: &str = include_str!("../data/WMM2025.COF");
const IGRF14_SHC: &str = include_str!("../data/IGRF14.shc");

fn cached(
    cell: &'static OnceLock<Result<Model, ParseError>>,
    make: impl FnOnce() -> Result<Model, ParseError>,
) -> Result<&'static Model, GeomagError> {
    cell.get_or_init(make)
        .as_ref()
        .map_err(|e| GeomagError::Parse(e.clone()))
}

impl Model {
    /// WMM2015 (original release), parsed once from the embedded `data/WMM2015.COF`.
    pub fn wmm2015() -> Result<&'static Model, GeomagError> {
        static CELL: OnceLock<Result<Model, ParseError>> = OnceLock::new();
        cached(&CELL, || {
            Self::from_cof(ModelKind::Wmm2015, "WMM2015.COF", WMM2015_COF)
        })
    }

    /// WMM2015v2 (2018 out-of-cycle update), parsed once from `data/WMM2015v2.COF`.
    pub fn wmm2015v2() -> Result<&'static Model, GeomagError> {
        static CELL: OnceLock<Result<Model, ParseError>> = OnceLock::new();
        cached(&CELL, || {
            Self::from_cof(ModelKind::Wmm2015v2, "WMM2015v2.COF", WMM2015V2_COF)
        })
    }

    /// WMM2025, parsed once from `data/WMM2025.COF`.
    pub fn wmm2025() -> Result<&'static Model, GeomagError> {
        static CELL: OnceLock<Result<Model, ParseError>> = OnceLock::new();
        cached(&CELL, || {
            Self::from_cof(ModelKind::Wmm2025, "WMM2025.COF", WMM2025_COF)
        })
    }

    /// IGRF-14, parsed once from `data/IGRF14.shc`.
    pub fn igrf14() -> Result<&'static Model, GeomagError> {
        static CELL: OnceLock<Result<Model, ParseError>> = OnceLock::new();
        cached(&CELL, || {
            Self::from_shc(ModelKind::Igrf14, "IGRF-14", "IGRF14.shc", IGRF14_SHC)
        })
    }

    /// A built-in model by kind. For [`ModelKind::Dipole`] this is the tilted dipole of
    /// [`DIPOLE_DEFAULT_SOURCE`] frozen at `epoch_year`; for the others `epoch_year` is checked
    /// against the validity interval so that a scenario fails at set-up, not mid-run.
    pub fn from_kind(kind: ModelKind, epoch_year: f64) -> Result<Model, GeomagError> {
        let model = match kind {
            ModelKind::Wmm2015 => Self::wmm2015()?.clone(),
            ModelKind::Wmm2015v2 => Self::wmm2015v2()?.clone(),
            ModelKind::Wmm2025 => Self::wmm2025()?.clone(),
            ModelKind::Igrf14 => Self::igrf14()?.clone(),
            ModelKind::Dipole => {
                let source = Self::from_kind(DIPOLE_DEFAULT_SOURCE, epoch_year)?;
                return Self::tilted_dipole(&source, epoch_year);
            }
        };
        model.check_epoch(epoch_year)?;
        Ok(model)
    }

    /// Parses a WMM `.COF` text (validity: epoch to epoch + 5 yr, −1 km to 850 km).
    /// `file` labels error messages.
    pub fn from_cof(kind: ModelKind, file: &str, text: &str) -> Result<Model, ParseError> {
        let d = parse_cof(file, text)?;
        Ok(Model {
            kind,
            name: d.name,
            degree: d.degree,
            validity: Validity {
                epoch_min_year: d.epoch_year,
                epoch_max_year: d.epoch_year + WMM_LIFESPAN_YEARS,
                height_min_m: WMM_HEIGHT_MIN_M,
                height_max_m: WMM_HEIGHT_MAX_M,
            },
            coefficients: Coefficients::Secular {
                epoch_year: d.epoch_year,
                g: Box::new(d.g),
                h: Box::new(d.h),
                g_dot: Box::new(d.g_dot),
                h_dot: Box::new(d.h_dot),
            },
        })
    }

    /// Parses an IAGA `.shc` text (validity: first to last snapshot epoch, heights
    /// [`IGRF_HEIGHT_MIN_M`]..=[`IGRF_HEIGHT_MAX_M`]).
    pub fn from_shc(
        kind: ModelKind,
        name: &str,
        file: &str,
        text: &str,
    ) -> Result<Model, ParseError> {
        let d = parse_shc(file, text)?;
        let (first, last) = match (d.epochs_year.first(), d.epochs_year.last()) {
            (Some(&a), Some(&b)) => (a, b),
            _ => {
                return Err(ParseError::Unexpected {
                    file: file.to_owned(),
                    line: 0,
                    expected: "at least two snapshot epochs",
                    found: String::new(),
                });
            }
        };
        Ok(Model {
            kind,
            name: name.to_owned(),
            degree: d.degree,
            validity: Validity {
                epoch_min_year: first,
                epoch_max_year: last,
                height_min_m: IGRF_HEIGHT_MIN_M,
                height_max_m: IGRF_HEIGHT_MAX_M,
            },
            coefficients: Coefficients::Snapshots {
                epochs_year: d.epochs_year,
                g: d.g,
                h: d.h,
            },
        })
    }

    /// Tilted (centred, inclined) dipole: the degree-1 coefficients `g₁⁰, g₁¹, h₁¹` of `source`
    /// evaluated at `epoch_year` and then **frozen** (no secular variation). The field is that
    /// of a point dipole at the Earth's centre with moment `m = (4π/μ₀) a³ (g₁¹, h₁¹, g₁⁰)` in
    /// ECEF. It keeps the source's validity interval and height range so that a scenario using
    /// it still refuses epochs the source does not cover. It is a coarse approximation:
    /// against full WMM2015v2 at 2019.5 on a 1° × 5° grid it is off by up to 24 000 nT (90 % of
    /// |B|, 39° in direction) at the surface and 17 000 nT (72 %, 35°) at 500 km, worst over
    /// the South Atlantic Anomaly.
    pub fn tilted_dipole(source: &Model, epoch_year: f64) -> Result<Model, GeomagError> {
        source.check_epoch(epoch_year)?;
        let full = source.evaluate_coefficients(epoch_year);
        let mut g = [0.0; N_COEFFS];
        let mut h = [0.0; N_COEFFS];
        for k in [idx(1, 0), idx(1, 1)] {
            g[k] = full.g[k];
            h[k] = full.h[k];
        }
        Ok(Model {
            kind: ModelKind::Dipole,
            name: format!("dipole({} @ {epoch_year})", source.name),
            degree: 1,
            validity: source.validity,
            coefficients: Coefficients::Secular {
                epoch_year,
                g: Box::new(g),
                h: Box::new(h),
                g_dot: Box::new([0.0; N_COEFFS]),
                h_dot: Box::new([0.0; N_COEFFS]),
            },
        })
    }

    /// The same model summed only up to `max_degree` (1 ≤ `max_degree` ≤ [`Model::degree`]).
    pub fn truncated(&self, max_degree: usize) -> Result<Model, GeomagError> {
        if max_degree == 0 || max_degree > self.degree {
            return Err(GeomagError::InvalidDegree {
                model: self.name.clone(),
                requested: max_degree,
                available: self.degree,
            });
        }
        let mut m = self.clone();
        m.degree = max_degree;
        m.name = format!("{} (n <= {max_degree})", self.name);
        Ok(m)
    }

    /// Which kind of model this is.
    pub fn kind(&self) -> ModelKind {
        self.kind
    }
    /// Model name (`WMM-2025`, `IGRF-14`, `dipole(IGRF-14 @ 2019.5)`, …).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Highest spherical-harmonic degree summed.
    pub fn degree(&self) -> usize {
        self.degree
    }
    /// Validity interval and height range.
    pub fn validity(&self) -> Validity {
        self.validity
    }

    /// Degree-1 Gauss coefficients `(g₁⁰, g₁¹, h₁¹)` at `epoch_year`, tesla.
    pub fn dipole_coefficients_t(&self, epoch_year: f64) -> Result<(f64, f64, f64), GeomagError> {
        self.check_epoch(epoch_year)?;
        let c = self.evaluate_coefficients(epoch_year);
        Ok((
            c.g[idx(1, 0)] / NT_PER_T,
            c.g[idx(1, 1)] / NT_PER_T,
            c.h[idx(1, 1)] / NT_PER_T,
        ))
    }

    fn check_epoch(&self, epoch_year: f64) -> Result<(), GeomagError> {
        if !epoch_year.is_finite() {
            return Err(GeomagError::NonFinite {
                field: "epoch_year",
                value: epoch_year,
            });
        }
        let v = &self.validity;
        if epoch_year < v.epoch_min_year || epoch_year > v.epoch_max_year {
            return Err(GeomagError::EpochOutOfRange {
                model: self.name.clone(),
                epoch_year,
                min_year: v.epoch_min_year,
                max_year: v.epoch_max_year,
            });
        }
        Ok(())
    }

    fn check_height(&self, height_m: f64) -> Result<(), GeomagError> {
        let v = &self.validity;
        if !(v.height_min_m..=v.height_max_m).contains(&height_m) {
            return Err(GeomagError::HeightOutOfRange {
                model: self.name.clone(),
                height_m,
                min_m: v.height_min_m,
                max_m: v.height_max_m,
            });
        }
        Ok(())
    }

    /// Coefficients and rates at an epoch already checked to be valid.
    fn evaluate_coefficients(&self, epoch_year: f64) -> Evaluated {
        self.evaluate_coefficients_with(epoch_year, true)
    }

    /// [`Model::evaluate_coefficients`]; the rates are left at zero unless `with_rate` (the
    /// field alone, the simulator's every-step case, needs only `g` and `h`).
    fn evaluate_coefficients_with(&self, epoch_year: f64, with_rate: bool) -> Evaluated {
        let mut out = Evaluated {
            g: [0.0; N_COEFFS],
            h: [0.0; N_COEFFS],
            g_dot: [0.0; N_COEFFS],
            h_dot: [0.0; N_COEFFS],
        };
        let last = idx(self.degree, self.degree);
        match &self.coefficients {
            Coefficients::Secular {
                epoch_year: t0,
                g,
                h,
                g_dot,
                h_dot,
            } => {
                let dt = epoch_year - t0;
                for (((og, oh), (g, h)), (gd, hd)) in out.g[..=last]
                    .iter_mut()
                    .zip(&mut out.h[..=last])
                    .zip(g[..=last].iter().zip(&h[..=last]))
                    .zip(g_dot[..=last].iter().zip(&h_dot[..=last]))
                {
                    *og = g + dt * gd;
                    *oh = h + dt * hd;
                }
                if with_rate {
                    out.g_dot[..=last].copy_from_slice(&g_dot[..=last]);
                    out.h_dot[..=last].copy_from_slice(&h_dot[..=last]);
                }
            }
            Coefficients::Snapshots { epochs_year, g, h } => {
                // Interval i with epochs[i] <= t < epochs[i+1]; t = last epoch uses the final
                // interval. At a snapshot epoch the rate is that of the interval that starts there.
                let i = epochs_year
                    .partition_point(|&e| e <= epoch_year)
                    .saturating_sub(1)
                    .min(epochs_year.len().saturating_sub(2));
                let (t0, t1) = (epochs_year[i], epochs_year[i + 1]);
                let span = t1 - t0;
                let w = (epoch_year - t0) / span;
                for k in 0..=last {
                    let dg = g[i + 1][k] - g[i][k];
                    let dh = h[i + 1][k] - h[i][k];
                    out.g[k] = g[i][k] + w * dg;
                    out.h[k] = h[i][k] + w * dh;
                    if with_rate {
                        out.g_dot[k] = dg / span;
                        out.h_dot[k] = dh / span;
                    }
                }
            }
        }
        out
    }

    /// Geocentric spherical components (nT) and optionally their rates (nT/yr).
    fn spherical(
        &self,
        r_m: f64,
        sin_lat_c: f64,
        cos_lat_c: f64,
        lon_rad: f64,
        epoch_year: f64,
        with_rate: bool,
    ) -> ([f64; 3], [f64; 3]) {
        let basis = Basis::new(r_m, sin_lat_c, cos_lat_c, lon_rad, self.degree);
        if !with_rate {
            let (g, h) = self.field_coefficients(epoch_year);
            return (basis.components(&g, &h, self.degree), [0.0; 3]);
        }
        let c = self.evaluate_coefficients_with(epoch_year, true);
        let b = basis.components(&c.g, &c.h, self.degree);
        let db = basis.components(&c.g_dot, &c.h_dot, self.degree);
        (b, db)
    }

    /// `g` and `h` at `epoch_year`, as [`Model::evaluate_coefficients_with`] computes them, for
    /// the field alone (the simulator's every-step case): a secular model writes each slot once
    /// (no zeroing of four arrays first, no rates).
    fn field_coefficients(&self, epoch_year: f64) -> (Coeffs, Coeffs) {
        let last = idx(self.degree, self.degree);
        match &self.coefficients {
            Coefficients::Secular {
                epoch_year: t0,
                g,
                h,
                g_dot,
                h_dot,
            } => {
                let dt = epoch_year - t0;
                let at = |c: &Coeffs, c_dot: &Coeffs| -> Coeffs {
                    std::array::from_fn(|k| if k <= last { c[k] + dt * c_dot[k] } else { 0.0 })
                };
                (at(g, g_dot), at(h, h_dot))
            }
            Coefficients::Snapshots { .. } => {
                let c = self.evaluate_coefficients_with(epoch_year, false);
                (c.g, c.h)
            }
        }
    }

    /// Field (nT) and rate (nT/yr) in geodetic NED, after all checks.
    fn geodetic_nt(
        &self,
        pos: &Geodetic,
        epoch_year: f64,
        with_rate: bool,
    ) -> Result<([f64; 3], [f64; 3]), GeomagError> {
        pos.validate()?;
        self.check_epoch(epoch_year)?;
        self.check_height(pos.height_m)?;
        let (p, z) = geodetic_to_meridian(pos.lat_rad, pos.height_m);
        let r = p.hypot(z);
        let (sin_c, cos_c) = (z / r, p / r);
        let (b, db) = self.spherical(r, sin_c, cos_c, pos.lon_rad, epoch_year, with_rate);
        // Rotate by ψ = φ' − φ from geocentric to geodetic NED (WMM2025 report eq. 17).
        let (sin_g, cos_g) = pos.lat_rad.sin_cos();
        let sin_psi = sin_c * cos_g - cos_c * sin_g;
        let cos_psi = cos_c * cos_g + sin_c * sin_g;
        let rot = |v: [f64; 3]| {
            [
                v[0] * cos_psi - v[2] * sin_psi,
                v[1],
                v[0] * sin_psi + v[2] * cos_psi,
            ]
        };
        Ok((rot(b), rot(db)))
    }

    /// Field at a geodetic position (latitude/longitude in radians, height above the WGS84
    /// ellipsoid in metres) and epoch (decimal year, see [`crate::decimal_year`]), in the
    /// geodetic NED frame, tesla.
    pub fn field_ned(&self, pos: &Geodetic, epoch_year: f64) -> Result<FieldNed, GeomagError> {
        let (b, _) = self.geodetic_nt(pos, epoch_year, false)?;
        Ok(ned_from_nt(b))
    }

    /// Field and its secular variation (analytic time derivative of the coefficients) in the
    /// geodetic NED frame.
    pub fn field_and_rate_ned(
        &self,
        pos: &Geodetic,
        epoch_year: f64,
    ) -> Result<(FieldNed, FieldRateNed), GeomagError> {
        let (b, db) = self.geodetic_nt(pos, epoch_year, true)?;
        let rate = FieldRateNed {
            north_t_per_year: db[0] / NT_PER_T,
            east_t_per_year: db[1] / NT_PER_T,
            down_t_per_year: db[2] / NT_PER_T,
        };
        Ok((ned_from_nt(b), rate))
    }

    /// Field at an ECEF position (metres) and epoch, returned in ECEF components, tesla.
    ///
    /// The synthesis uses the geocentric spherical coordinates of `r_ecef_m` directly and
    /// rotates the spherical components straight to ECEF, so no geodetic round trip enters
    /// the field. The geodetic height is still computed, only for the validity check.
    pub fn field_ecef(
        &self,
        r_ecef_m: &Vector3<f64>,
        epoch_year: f64,
    ) -> Result<Vector3<f64>, GeomagError> {
        for (field, value) in [
            ("r_ecef_m.x", r_ecef_m.x),
            ("r_ecef_m.y", r_ecef_m.y),
            ("r_ecef_m.z", r_ecef_m.z),
        ] {
            if !value.is_finite() {
                return Err(GeomagError::NonFinite { field, value });
            }
        }
        self.check_epoch(epoch_year)?;
        let p = r_ecef_m.x.hypot(r_ecef_m.y);
        let r = p.hypot(r_ecef_m.z);
        // The ellipsoid lies between the spheres of radii b and a, so the geodetic height is
        // within [r − a, r − b]: when that whole interval (with a 1 m margin, far above the
        // height's rounding) is inside the valid range, the iterative geodetic conversion
        // cannot change the verdict and is skipped.
        let v = &self.validity;
        let surely_valid =
            r - wgs84::A_M >= v.height_min_m + 1.0 && r - wgs84::B_M <= v.height_max_m - 1.0;
        if !surely_valid {
            self.check_height(ecef_to_geodetic(r_ecef_m).height_m)?;
        }
        // At the pole (p = 0) the longitude is 0 by convention, for both the basis and the frame.
        let lon = if p > 0.0 {
            r_ecef_m.y.atan2(r_ecef_m.x)
        } else {
            0.0
        };
        let (sin_c, cos_c) = (r_ecef_m.z / r, p / r);
        let (b, _) = self.spherical(r, sin_c, cos_c, lon, epoch_year, false);
        // Geocentric north, east and down unit vectors in ECEF (the columns of `ned_to_ecef` at
        // the geocentric latitude).
        let (sin_l, cos_l) = if p > 0.0 {
            (r_ecef_m.y / p, r_ecef_m.x / p)
        } else {
            (0.0, 1.0)
        };
        let north = Vector3::new(-sin_c * cos_l, -sin_c * sin_l, cos_c);
        let east = Vector3::new(-sin_l, cos_l, 0.0);
        let down = Vector3::new(-cos_c * cos_l, -cos_c * sin_l, -sin_c);
        Ok((north * b[0] + east * b[1] + down * b[2]) / NT_PER_T)
    }
}

fn ned_from_nt(b: [f64; 3]) -> FieldNed {
    FieldNed {
        north_t: b[0] / NT_PER_T,
        east_t: b[1] / NT_PER_T,
        down_t: b[2] / NT_PER_T,
    }
}

// Compile-time guard: the fixed arrays cover every supported model.
const _: () = assert!(MAX_DEGREE >= 13);
