//! Keplerian orbit propagation with J2 secular drift, and sun-synchronous initial conditions
//! (thesis §5.1–5.2, eq. 23–34).
//!
//! # What is modelled
//! - Classical elements [`KeplerElements`] (a, e, i, Ω, ω, M0) at the orbit epoch, validated
//!   (`a > 0`, `0 ≤ e < 1`, `0 ≤ i ≤ π`, all finite; errors name the field).
//! - Mean anomaly `M(t) = M0 + n t` (eq. 24–26), Kepler's equation `M = E − e sin E` (eq. 27)
//!   solved by [`solve_kepler`]: Halley/Newton iteration (eq. 29 is the Newton step) from a
//!   bracketed starter, safeguarded by bisection, to |ΔE| ≤ 1e-15 rad for every 0 ≤ e < 1.
//! - Perifocal position and velocity (eq. 30–32) rotated to GCI by the 3-1-3 sequence (Ω, i, ω)
//!   (eq. 33).
//! - J2 secular rates (Vallado 4th ed. eq. 9-41; Markley & Crassidis §10.2):
//!   `Ω̇ = −(3/2) n J2 (R/p)² cos i`, `ω̇ = (3/4) n J2 (R/p)² (4 − 5 sin² i)`,
//!   `Ṁ − n = (3/4) n J2 (R/p)² √(1−e²) (2 − 3 sin² i)`, with `p = a (1 − e²)` and the
//!   Keplerian `n`. [`PropagationOptions`] says which are applied:
//!   `raan_drift` (default **on**, the thesis eq. 34 effect, here computed from J2 instead of
//!   the fixed 2π/365.25 d rate: for a sun-synchronous orbit both are the Sun's mean motion, to
//!   2e-5 relative) and `j2_apsidal_and_mean_anomaly` (default **off**, as in the thesis).
//! - Sun-synchronous design: [`sun_synchronous_inclination_rad`] solves `Ω̇(a, e, i) = ` Sun's mean
//!   motion (0.985 647 4°/day) for i; [`SunSynchronousSpec`] builds the elements from altitude,
//!   local time of the ascending node and a starting latitude on an ascending or descending pass.
//!
//! # Corrections to the thesis
//! - §5.2 states i = 97.461° for a 500 km circular SSO. J2 gives **97.402°** (with R = 6378.137
//!   km, J2 = 1.082 63e-3); 97.461° belongs to ≈ 515.6 km (docs/design-notes.md §3). The inclination is
//!   computed, never hard-coded.
//! - §5.4 (after eq. 46) sets Ω0 = λ (ecliptic longitude) for a noon orbit; the node must be at
//!   the Sun's **right ascension** α (docs/design-notes.md §3): Ω0 = α + (LTAN − 12 h)·15°/h.
//!
//! # Assumptions and limitations
//! - Two-body motion plus *secular* J2 drift of the angles only; no short-period J2 terms, drag,
//!   third bodies or SRP. The state is the derivative-consistent one: `v = dr/dt` including the
//!   rotation of the orbit plane (Ω̇ ẑ × r, ≈ 1.4 m/s at LEO) and of the apsides. With the drift
//!   off it is exactly the two-body state.
//! - The altitude of [`SunSynchronousSpec`] is `a − R_E` (equatorial radius); the start latitude
//!   is **geocentric** (it differs from geodetic by up to 0.19°) since `sin φ = sin i sin u` holds on
//!   the sphere of directions.
//! - LTAN is measured against the *true* Sun's right ascension (as the brief and docs/design-notes.md ask), not
//!   the mean Sun: the two differ by the equation of time (up to ±16 min, ±4° of node).
//! - Simulated time enters as `t = SimTime::as_secs_f64()`; n·t is reduced modulo 2π before use.

use core::f64::consts::{PI, TAU};

use nalgebra::Vector3;
use thiserror::Error;

use crate::constants::{J2_EARTH, MU_EARTH_M3_S2, R_EARTH_EQUATORIAL_M, SUN_MEAN_MOTION_RAD_S};
use crate::sun::sun_gci;
use crate::time::{Epoch, SimTime, epoch_at};

/// Errors of the orbit module. Each names the offending field and what was expected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OrbitError {
    /// An element or parameter is out of its valid range.
    #[error("orbit parameter `{field}` = {value} is invalid: expected {expected}")]
    InvalidParameter {
        /// Field name.
        field: &'static str,
        /// Given value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// No inclination makes the orbit sun-synchronous (too high: |cos i| would exceed 1).
    #[error(
        "no sun-synchronous inclination for semi_major_axis_m = {semi_major_axis_m} and eccentricity = {eccentricity}: J2 is too weak there (cos i = {cos_i})"
    )]
    NoSunSynchronousInclination {
        /// Semi-major axis \[m\].
        semi_major_axis_m: f64,
        /// Eccentricity.
        eccentricity: f64,
        /// The cos i the condition would need.
        cos_i: f64,
    },
    /// The requested start latitude is beyond the highest latitude the orbit reaches.
    #[error(
        "start_latitude_rad = {start_latitude_rad} ({:.4}°) is not reached by an orbit of inclination {:.4}°: |latitude| must be ≤ {:.4}°",
        start_latitude_rad.to_degrees(), inclination_rad.to_degrees(), max_latitude_rad.to_degrees()
    )]
    LatitudeUnreachable {
        /// Requested geocentric latitude \[rad\].
        start_latitude_rad: f64,
        /// Orbit inclination \[rad\].
        inclination_rad: f64,
        /// Highest latitude reached \[rad\].
        max_latitude_rad: f64,
    },
}

fn invalid(field: &'static str, value: f64, expected: &'static str) -> OrbitError {
    OrbitError::InvalidParameter {
        field,
        value,
        expected,
    }
}

/// Classical (Keplerian) orbital elements. Angles in radians, GCI (mean equator and equinox of
/// date, see [`crate::frames`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeplerElements {
    /// Semi-major axis a \[m\].
    pub semi_major_axis_m: f64,
    /// Eccentricity e \[-\], 0 ≤ e < 1.
    pub eccentricity: f64,
    /// Inclination i \[rad\], 0..π.
    pub inclination_rad: f64,
    /// Right ascension of the ascending node Ω \[rad\].
    pub raan_rad: f64,
    /// Argument of perigee ω \[rad\].
    pub arg_perigee_rad: f64,
    /// Mean anomaly M \[rad\] (M0 at the orbit epoch).
    pub mean_anomaly_rad: f64,
}

impl KeplerElements {
    /// Checks the elements.
    ///
    /// # Errors
    /// [`OrbitError::InvalidParameter`] naming the first bad field.
    pub fn validate(&self) -> Result<(), OrbitError> {
        let a = self.semi_major_axis_m;
        if !(a.is_finite() && a > 0.0) {
            return Err(invalid("semi_major_axis_m", a, "a finite value > 0 m"));
        }
        let e = self.eccentricity;
        if !(e.is_finite() && (0.0..1.0).contains(&e)) {
            return Err(invalid("eccentricity", e, "0 <= e < 1 (closed orbit)"));
        }
        let i = self.inclination_rad;
        if !(i.is_finite() && (0.0..=PI).contains(&i)) {
            return Err(invalid("inclination_rad", i, "0 <= i <= pi rad"));
        }
        for (field, v) in [
            ("raan_rad", self.raan_rad),
            ("arg_perigee_rad", self.arg_perigee_rad),
            ("mean_anomaly_rad", self.mean_anomaly_rad),
        ] {
            if !v.is_finite() {
                return Err(invalid(field, v, "a finite angle in rad"));
            }
        }
        Ok(())
    }

    /// Keplerian mean motion n = √(μ/a³) \[rad/s\] (eq. 26).
    #[must_use]
    pub fn mean_motion_rad_s(&self) -> f64 {
        (MU_EARTH_M3_S2 / self.semi_major_axis_m.powi(3)).sqrt()
    }

    /// Keplerian period T = 2π √(a³/μ) \[s\] (eq. 25–26).
    #[must_use]
    pub fn period_s(&self) -> f64 {
        TAU * (self.semi_major_axis_m.powi(3) / MU_EARTH_M3_S2).sqrt()
    }

    /// Semi-latus rectum p = a (1 − e²) \[m\].
    #[must_use]
    pub fn semi_latus_rectum_m(&self) -> f64 {
        self.semi_major_axis_m * (1.0 - self.eccentricity * self.eccentricity)
    }
}

/// Secular J2 rates of the angular elements \[rad/s\].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SecularRates {
    /// dΩ/dt \[rad/s\].
    pub raan_rad_s: f64,
    /// dω/dt \[rad/s\].
    pub arg_perigee_rad_s: f64,
    /// dM/dt − n (the J2 correction to the mean motion) \[rad/s\].
    pub mean_anomaly_rad_s: f64,
}

/// The full J2 secular rates of a set of elements (see module doc for the formulas).
#[must_use]
pub fn j2_secular_rates(el: &KeplerElements) -> SecularRates {
    let n = el.mean_motion_rad_s();
    let e2 = el.eccentricity * el.eccentricity;
    let k = n * J2_EARTH * (R_EARTH_EQUATORIAL_M / el.semi_latus_rectum_m()).powi(2);
    let (si, ci) = el.inclination_rad.sin_cos();
    SecularRates {
        raan_rad_s: -1.5 * k * ci,
        arg_perigee_rad_s: 0.75 * k * (4.0 - 5.0 * si * si),
        mean_anomaly_rad_s: 0.75 * k * (1.0 - e2).sqrt() * (2.0 - 3.0 * si * si),
    }
}

/// Inclination that makes an orbit sun-synchronous: J2 node rate = Sun's mean motion
/// ([`SUN_MEAN_MOTION_RAD_S`]), i.e. `cos i = −Ω̇☉ / ((3/2) n J2 (R/p)²)` \[rad\].
///
/// # Errors
/// [`OrbitError::InvalidParameter`] for a bad `a` or `e`, and
/// [`OrbitError::NoSunSynchronousInclination`] above ≈ 5970 km altitude (circular), where J2 is
/// too weak.
pub fn sun_synchronous_inclination_rad(
    semi_major_axis_m: f64,
    eccentricity: f64,
) -> Result<f64, OrbitError> {
    let probe = KeplerElements {
        semi_major_axis_m,
        eccentricity,
        inclination_rad: 0.0,
        raan_rad: 0.0,
        arg_perigee_rad: 0.0,
        mean_anomaly_rad: 0.0,
    };
    probe.validate()?;
    let rate_at_equator = j2_secular_rates(&probe).raan_rad_s; // = −(3/2) k, i.e. at cos i = 1
    let cos_i = SUN_MEAN_MOTION_RAD_S / rate_at_equator;
    if !(-1.0..=1.0).contains(&cos_i) {
        return Err(OrbitError::NoSunSynchronousInclination {
            semi_major_axis_m,
            eccentricity,
            cos_i,
        });
    }
    Ok(cos_i.acos())
}

/// Which secular J2 effects the propagator applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PropagationOptions {
    /// Apply the J2 node regression Ω̇ (thesis eq. 34). Default `true`.
    pub raan_drift: bool,
    /// Also apply the J2 apsidal rotation ω̇ and mean-motion correction Ṁ − n (not in the
    /// thesis). Default `false`.
    pub j2_apsidal_and_mean_anomaly: bool,
}

impl Default for PropagationOptions {
    fn default() -> Self {
        Self {
            raan_drift: true,
            j2_apsidal_and_mean_anomaly: false,
        }
    }
}

impl PropagationOptions {
    /// Pure two-body motion (no drift at all).
    pub const TWO_BODY: Self = Self {
        raan_drift: false,
        j2_apsidal_and_mean_anomaly: false,
    };
}

/// Position and velocity in GCI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateVector {
    /// Position \[m\], GCI.
    pub r_gci_m: Vector3<f64>,
    /// Velocity \[m/s\], GCI.
    pub v_gci_m_s: Vector3<f64>,
}

/// Solves Kepler's equation `M = E − e sin E` (eq. 27) for the eccentric anomaly.
///
/// Returns E in (−π, π], for the mean anomaly reduced to (−π, π]. Iterates until the last
/// correction is ≤ [`KEPLER_CONVERGENCE_RAD`] (1e-15 rad) or, where the problem is worse
/// conditioned than that (dE/dM = 1/(1 − e cos E) up to 100 at e = 0.99), until the iteration
/// reaches the rounding floor of Kepler's equation (residual ≈ 1 ulp of M). The tests bound the
/// iteration count and the error against known solutions for e up to 0.999 999.
///
/// # Errors
/// [`OrbitError::InvalidParameter`] if `e` is outside [0, 1) or `M` is not finite.
pub fn solve_kepler(mean_anomaly_rad: f64, eccentricity: f64) -> Result<f64, OrbitError> {
    if !mean_anomaly_rad.is_finite() {
        return Err(invalid(
            "mean_anomaly_rad",
            mean_anomaly_rad,
            "a finite angle in rad",
        ));
    }
    if !(eccentricity.is_finite() && (0.0..1.0).contains(&eccentricity)) {
        return Err(invalid(
            "eccentricity",
            eccentricity,
            "0 <= e < 1 (closed orbit)",
        ));
    }
    Ok(kepler_solve_checked(mean_anomaly_rad, eccentricity).0)
}

/// Reduces an angle to (−π, π].
fn wrap_pi(x: f64) -> f64 {
    if x > -PI && x <= PI {
        return x; // keep full precision: no round trip through 2π
    }
    let y = x.rem_euclid(TAU);
    if y > PI { y - TAU } else { y }
}

/// `E − e sin E` evaluated without cancellation near E = 0 when e → 1:
/// `(1 − e) E + e (E − sin E)`, with a series for `E − sin E` at small |E|.
fn kepler_mean_anomaly(e_anom: f64, e: f64) -> f64 {
    if e_anom.abs() < 0.25 && e > 0.5 {
        let x2 = e_anom * e_anom;
        // E − sin E = E³/3! − E⁵/5! + E⁷/7! − … ; terms to E¹³ leave < 1e-17 relative at |E| < 0.25.
        let mut term = e_anom * x2 / 6.0;
        let mut sum = term;
        let mut k = 3.0;
        for _ in 0..5 {
            term *= -x2 / ((k + 1.0) * (k + 2.0));
            sum += term;
            k += 2.0;
        }
        (1.0 - e) * e_anom + e * sum
    } else {
        e_anom - e * e_anom.sin()
    }
}

/// Convergence criterion of [`solve_kepler`]: the last correction is at most this \[rad\].
pub const KEPLER_CONVERGENCE_RAD: f64 = 1e-15;

/// Solver core for validated input; returns (E, iterations).
fn kepler_solve_checked(mean_anomaly_rad: f64, e: f64) -> (f64, u32) {
    let m_red = wrap_pi(mean_anomaly_rad);
    if e == 0.0 {
        return (m_red, 0);
    }
    let sign = if m_red < 0.0 { -1.0 } else { 1.0 };
    let m = m_red.abs(); // 0..π; the solution lies in [m, min(m + e, π)] since E − M = e sin E ∈ [0, e]
    if m == 0.0 || m == PI {
        return (m_red, 0); // E = M at periapsis and apoapsis
    }
    let mut lo = m;
    let mut hi = (m + e).min(PI);
    // Starter: M + e sin M for moderate e; Danby's M + 0.85 e for high e (both inside the bracket).
    let mut ea = if e < 0.8 {
        m + e * m.sin()
    } else {
        m + 0.85 * e
    };
    ea = ea.clamp(lo, hi);
    let mut iterations = 0;
    // Previous iterate and its residual, to stop a rounding-level 2-cycle.
    let mut prev = (f64::NAN, f64::INFINITY);
    for _ in 0..100 {
        iterations += 1;
        let f = kepler_mean_anomaly(ea, e) - m;
        if f == 0.0 {
            break;
        }
        if f > 0.0 {
            hi = ea;
        } else {
            lo = ea;
        }
        let (s, c) = ea.sin_cos();
        let fp = 1.0 - e * c; // > 0 for e < 1
        let fpp = e * s;
        // Halley step; falls back to Newton (eq. 29) if the Halley denominator degenerates.
        let denom = fp - 0.5 * f * fpp / fp;
        let step = if denom > 0.0 { -f / denom } else { -f / fp };
        if step.abs() <= KEPLER_CONVERGENCE_RAD {
            // Converged: the remaining correction is below the tolerance (at ulp level the
            // bracket may already exclude ea + step by rounding, so clamp instead of bisecting).
            ea = (ea + step).clamp(lo, hi);
            break;
        }
        let mut next = ea + step;
        if !(next >= lo && next <= hi) {
            next = 0.5 * (lo + hi); // bisection safeguard
        }
        if next == prev.0 {
            // The iteration alternates between two floats around the root: the residual is at
            // its rounding floor (|f| ≈ ulp(M)); keep the better of the two.
            if prev.1 < f.abs() {
                ea = prev.0;
            }
            break;
        }
        prev = (ea, f.abs());
        ea = next;
        if hi - lo <= f64::EPSILON * hi {
            break;
        }
    }
    (sign * ea, iterations)
}

/// Perifocal → GCI direction vectors P (to perigee) and Q (90° ahead in the orbit plane):
/// the first two columns of A₃₁₃ᵀ(Ω, i, ω) (eq. 33), plus W = P × Q (orbit normal).
fn pqw(raan: f64, inc: f64, argp: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let (so, co) = raan.sin_cos();
    let (si, ci) = inc.sin_cos();
    let (sw, cw) = argp.sin_cos();
    let p = Vector3::new(co * cw - so * sw * ci, so * cw + co * sw * ci, sw * si);
    let q = Vector3::new(-co * sw - so * cw * ci, -so * sw + co * cw * ci, cw * si);
    let w = Vector3::new(so * si, -co * si, ci);
    (p, q, w)
}

/// Two-body state from elements (eq. 30–33), with `m_dot` the mean-anomaly rate used for the
/// velocity (n for two-body motion).
fn state_from_elements(el: &KeplerElements, m_dot: f64) -> (StateVector, Vector3<f64>) {
    let a = el.semi_major_axis_m;
    let e = el.eccentricity;
    let (ea, _) = kepler_solve_checked(el.mean_anomaly_rad, e);
    let (s, c) = ea.sin_cos();
    let b_over_a = (1.0 - e * e).sqrt();
    let r = a * (1.0 - e * c); // eq. 32
    let (x, y) = (a * (c - e), a * b_over_a * s); // eq. 30
    let k = m_dot * a * a / r;
    let (xd, yd) = (-k * s, k * b_over_a * c); // eq. 31
    let (p, q, w) = pqw(el.raan_rad, el.inclination_rad, el.arg_perigee_rad);
    (
        StateVector {
            r_gci_m: p * x + q * y,
            v_gci_m_s: p * xd + q * yd,
        },
        w,
    )
}

/// Converts a GCI state to classical elements (inverse of the two-body state), for tests and for
/// users who start from a state vector.
///
/// # Errors
/// [`OrbitError::InvalidParameter`] if the state is not a closed, non-degenerate orbit
/// (zero angular momentum, e ≥ 1, or non-finite input).
pub fn elements_from_state(state: &StateVector) -> Result<KeplerElements, OrbitError> {
    let r = state.r_gci_m;
    let v = state.v_gci_m_s;
    let mu = MU_EARTH_M3_S2;
    let r_n = r.norm();
    let h = r.cross(&v);
    let h_n = h.norm();
    if !(r_n.is_finite() && h_n.is_finite() && r_n > 0.0 && h_n > 0.0) {
        return Err(invalid(
            "r_gci_m/v_gci_m_s",
            h_n,
            "finite vectors with non-zero angular momentum r x v",
        ));
    }
    let energy = 0.5 * v.norm_squared() - mu / r_n;
    if energy >= 0.0 {
        return Err(invalid("v_gci_m_s", v.norm(), "a speed below escape speed"));
    }
    let a = -mu / (2.0 * energy);
    let e_vec = v.cross(&h) / mu - r / r_n;
    let e = e_vec.norm();
    let inc = (h.z / h_n).clamp(-1.0, 1.0).acos();
    let node = Vector3::new(-h.y, h.x, 0.0); // ẑ × h
    let node_n = node.norm();
    let raan = if node_n > 1e-12 * h_n {
        node.y.atan2(node.x)
    } else {
        0.0
    };
    let node_hat = if node_n > 1e-12 * h_n {
        node / node_n
    } else {
        Vector3::x()
    };
    let h_hat = h / h_n;
    // Angles measured in the orbit plane from the node, positive along the motion.
    let angle_from_node = |u: &Vector3<f64>| {
        let y = h_hat.cross(&node_hat).dot(u);
        y.atan2(node_hat.dot(u))
    };
    let (argp, nu) = if e > 1e-12 {
        let argp = angle_from_node(&e_vec);
        let e_hat = e_vec / e;
        let nu = h_hat.cross(&e_hat).dot(&r).atan2(e_hat.dot(&r));
        (argp, nu)
    } else {
        (0.0, angle_from_node(&r))
    };
    let ea = ((1.0 - e * e).sqrt() * nu.sin()).atan2(e + nu.cos());
    let el = KeplerElements {
        semi_major_axis_m: a,
        eccentricity: e,
        inclination_rad: inc,
        raan_rad: raan.rem_euclid(TAU),
        arg_perigee_rad: argp.rem_euclid(TAU),
        mean_anomaly_rad: kepler_mean_anomaly(ea, e).rem_euclid(TAU),
    };
    el.validate()?;
    Ok(el)
}

/// A propagated orbit: elements at an epoch, the drift options and precomputed rates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    elements: KeplerElements,
    epoch: Epoch,
    options: PropagationOptions,
    rates: SecularRates,
    mean_motion_rad_s: f64,
}

impl Orbit {
    /// An orbit with `elements` valid at `epoch` (simulated time zero).
    ///
    /// # Errors
    /// [`OrbitError::InvalidParameter`] if the elements do not validate.
    pub fn new(
        elements: KeplerElements,
        epoch: Epoch,
        options: PropagationOptions,
    ) -> Result<Self, OrbitError> {
        elements.validate()?;
        let full = j2_secular_rates(&elements);
        let rates = SecularRates {
            raan_rad_s: if options.raan_drift {
                full.raan_rad_s
            } else {
                0.0
            },
            arg_perigee_rad_s: if options.j2_apsidal_and_mean_anomaly {
                full.arg_perigee_rad_s
            } else {
                0.0
            },
            mean_anomaly_rad_s: if options.j2_apsidal_and_mean_anomaly {
                full.mean_anomaly_rad_s
            } else {
                0.0
            },
        };
        Ok(Self {
            elements,
            epoch,
            options,
            rates,
            mean_motion_rad_s: elements.mean_motion_rad_s(),
        })
    }

    /// A sun-synchronous orbit from a [`SunSynchronousSpec`] at `epoch`.
    ///
    /// # Errors
    /// See [`SunSynchronousSpec::elements`].
    pub fn sun_synchronous(
        spec: &SunSynchronousSpec,
        epoch: Epoch,
        options: PropagationOptions,
    ) -> Result<Self, OrbitError> {
        Self::new(spec.elements(&epoch)?, epoch, options)
    }

    /// Elements at the orbit epoch (simulated time zero).
    #[must_use]
    pub fn initial_elements(&self) -> &KeplerElements {
        &self.elements
    }

    /// The epoch of simulated time zero.
    #[must_use]
    pub fn epoch(&self) -> Epoch {
        self.epoch
    }

    /// The epoch at simulated time `t` (exact).
    #[must_use]
    pub fn epoch_at(&self, t: SimTime) -> Epoch {
        epoch_at(&self.epoch, t)
    }

    /// The options in force.
    #[must_use]
    pub fn options(&self) -> PropagationOptions {
        self.options
    }

    /// The secular rates actually applied (zero for switched-off effects).
    #[must_use]
    pub fn applied_rates(&self) -> SecularRates {
        self.rates
    }

    /// Keplerian period \[s\].
    #[must_use]
    pub fn period_s(&self) -> f64 {
        self.elements.period_s()
    }

    /// Mean elements at simulated time `t` (angles reduced to [0, 2π)).
    #[must_use]
    pub fn elements_at(&self, t: SimTime) -> KeplerElements {
        let t_s = t.as_secs_f64();
        let el = &self.elements;
        // Reduce each product modulo 2π before adding, so long runs keep full precision.
        let m_rate = self.mean_motion_rad_s + self.rates.mean_anomaly_rad_s;
        KeplerElements {
            raan_rad: (el.raan_rad + (self.rates.raan_rad_s * t_s).rem_euclid(TAU)).rem_euclid(TAU),
            arg_perigee_rad: (el.arg_perigee_rad
                + (self.rates.arg_perigee_rad_s * t_s).rem_euclid(TAU))
            .rem_euclid(TAU),
            mean_anomaly_rad: (el.mean_anomaly_rad + (m_rate * t_s).rem_euclid(TAU))
                .rem_euclid(TAU),
            ..*el
        }
    }

    /// Position and velocity in GCI at simulated time `t`.
    ///
    /// `v = dr/dt`: the perifocal velocity (eq. 31, with the applied mean-anomaly rate) plus the
    /// rotation of the orbit plane (Ω̇ ẑ × r) and of the apsides (ω̇ ŵ × r).
    #[must_use]
    pub fn state_at(&self, t: SimTime) -> StateVector {
        let el = self.elements_at(t);
        let m_rate = self.mean_motion_rad_s + self.rates.mean_anomaly_rad_s;
        let (mut s, w_hat) = state_from_elements(&el, m_rate);
        let plane_rate =
            Vector3::z() * self.rates.raan_rad_s + w_hat * self.rates.arg_perigee_rad_s;
        s.v_gci_m_s += plane_rate.cross(&s.r_gci_m);
        s
    }
}

/// Which half of the orbit the start point is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodePass {
    /// Moving north (argument of latitude in −90°..90°).
    Ascending,
    /// Moving south (argument of latitude in 90°..270°).
    Descending,
}

/// Sun-synchronous orbit design: "altitude h, local time of ascending node T, starting at
/// latitude φ on an ascending/descending pass" at an epoch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SunSynchronousSpec {
    /// Mean altitude a − R_E (WGS 84 equatorial radius) \[m\].
    pub altitude_m: f64,
    /// Eccentricity \[-\] (0 for the thesis' circular orbit).
    pub eccentricity: f64,
    /// Argument of perigee ω \[rad\] (irrelevant when e = 0).
    pub arg_perigee_rad: f64,
    /// Local (true solar) time of the ascending node \[h\], 0 ≤ LTAN < 24 (12 = noon orbit).
    pub ltan_h: f64,
    /// Geocentric latitude of the start point \[rad\].
    pub start_latitude_rad: f64,
    /// Ascending or descending pass at the start point.
    pub pass: NodePass,
}

impl SunSynchronousSpec {
    /// The thesis' orbit: 500 km circular, noon ascending node, starting at the ascending equator
    /// crossing.
    #[must_use]
    pub fn thesis_default() -> Self {
        Self {
            altitude_m: 500e3,
            eccentricity: 0.0,
            arg_perigee_rad: 0.0,
            ltan_h: 12.0,
            start_latitude_rad: 0.0,
            pass: NodePass::Ascending,
        }
    }

    /// Classical elements at `epoch`.
    ///
    /// - i from [`sun_synchronous_inclination_rad`];
    /// - Ω0 = α☉(epoch) + (LTAN − 12 h) · 15°/h (Sun's right ascension, docs/design-notes.md §3 on eq. 46);
    /// - argument of latitude u = asin(sin φ / sin i) ascending, π − that descending;
    /// - true anomaly ν = u − ω, then M0 from ν.
    ///
    /// # Errors
    /// [`OrbitError::InvalidParameter`] for a non-finite or out-of-range field,
    /// [`OrbitError::NoSunSynchronousInclination`], or [`OrbitError::LatitudeUnreachable`] if
    /// |φ| exceeds the highest latitude of the orbit (180° − i for retrograde orbits).
    pub fn elements(&self, epoch: &Epoch) -> Result<KeplerElements, OrbitError> {
        if !(self.altitude_m.is_finite() && self.altitude_m > -R_EARTH_EQUATORIAL_M) {
            return Err(invalid(
                "altitude_m",
                self.altitude_m,
                "a finite altitude above -R_E",
            ));
        }
        if !(self.ltan_h.is_finite() && (0.0..24.0).contains(&self.ltan_h)) {
            return Err(invalid("ltan_h", self.ltan_h, "0 <= LTAN < 24 h"));
        }
        if !self.arg_perigee_rad.is_finite() {
            return Err(invalid(
                "arg_perigee_rad",
                self.arg_perigee_rad,
                "a finite angle in rad",
            ));
        }
        let phi = self.start_latitude_rad;
        if !(phi.is_finite() && phi.abs() <= core::f64::consts::FRAC_PI_2) {
            return Err(invalid(
                "start_latitude_rad",
                phi,
                "a latitude within -pi/2..pi/2 rad",
            ));
        }
        let a = R_EARTH_EQUATORIAL_M + self.altitude_m;
        let e = self.eccentricity;
        let inc = sun_synchronous_inclination_rad(a, e)?;
        let sin_i = inc.sin();
        let ratio = phi.sin() / sin_i;
        if ratio.abs() > 1.0 {
            return Err(OrbitError::LatitudeUnreachable {
                start_latitude_rad: phi,
                inclination_rad: inc,
                max_latitude_rad: sin_i.asin(),
            });
        }
        let u_asc = ratio.asin();
        let u = match self.pass {
            NodePass::Ascending => u_asc,
            NodePass::Descending => PI - u_asc,
        };
        let sun = sun_gci(epoch);
        let raan =
            (sun.right_ascension_rad + (self.ltan_h - 12.0) * 15f64.to_radians()).rem_euclid(TAU);
        let nu = u - self.arg_perigee_rad;
        let ea = ((1.0 - e * e).sqrt() * nu.sin()).atan2(e + nu.cos());
        let el = KeplerElements {
            semi_major_axis_m: a,
            eccentricity: e,
            inclination_rad: inc,
            raan_rad: raan,
            arg_perigee_rad: self.arg_perigee_rad.rem_euclid(TAU),
            mean_anomaly_rad: kepler_mean_anomaly(ea, e).rem_euclid(TAU),
        };
        el.validate()?;
        Ok(el)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::time::parse_utc;

    fn epoch() -> Epoch {
        parse_utc("2019-03-20T12:00:00Z").unwrap()
    }

    fn el(a: f64, e: f64) -> KeplerElements {
        KeplerElements {
            semi_major_axis_m: a,
            eccentricity: e,
            inclination_rad: 1.2,
            raan_rad: 0.7,
            arg_perigee_rad: 2.1,
            mean_anomaly_rad: 0.3,
        }
    }

    #[test]
    fn validation_names_the_field() {
        let field = |k: KeplerElements| match k.validate() {
            Err(OrbitError::InvalidParameter { field, .. }) => field,
            other => panic!("expected an error, got {other:?}"),
        };
        assert_eq!(field(el(-1.0, 0.0)), "semi_major_axis_m");
        assert_eq!(field(el(f64::NAN, 0.0)), "semi_major_axis_m");
        assert_eq!(field(el(7e6, 1.0)), "eccentricity");
        assert_eq!(field(el(7e6, -0.1)), "eccentricity");
        assert_eq!(
            field(KeplerElements {
                inclination_rad: 4.0,
                ..el(7e6, 0.0)
            }),
            "inclination_rad"
        );
        assert_eq!(
            field(KeplerElements {
                raan_rad: f64::INFINITY,
                ..el(7e6, 0.0)
            }),
            "raan_rad"
        );
        assert_eq!(
            field(KeplerElements {
                mean_anomaly_rad: f64::NAN,
                ..el(7e6, 0.0)
            }),
            "mean_anomaly_rad"
        );
        assert!(Orbit::new(el(7e6, 1.5), epoch(), PropagationOptions::default()).is_err());
        let msg = el(7e6, 1.0).validate().unwrap_err().to_string();
        assert!(
            msg.contains("eccentricity") && msg.contains("0 <= e < 1"),
            "{msg}"
        );
        assert!(solve_kepler(0.1, 1.0).is_err());
        assert!(solve_kepler(f64::NAN, 0.1).is_err());
    }

    /// Kepler solver: recover a known E from M = E − e sin E over a grid of E and e up to
    /// 0.999 999, and check the residual of Kepler's equation.
    #[test]
    fn kepler_solver_converges_for_all_eccentricities() {
        /// The solution is limited by the rounding of M itself (≈ 1 ulp of |M| ≤ π, 4.4e-16),
        /// amplified by dE/dM = 1/(1 − e cos E), plus the 1e-15 rad convergence criterion.
        const E_TOL_BASE_RAD: f64 = 1e-15;
        const RESIDUAL_TOL_RAD: f64 = 1e-15;
        let mut worst_res = 0.0f64;
        let mut worst_e = 0.0f64;
        let mut max_iter = 0;
        for &ecc in &[0.0, 1e-6, 0.1, 0.5, 0.7, 0.9, 0.97, 0.99, 0.999_999] {
            for k in -500..=500 {
                let e_true = f64::from(k) * (PI / 500.0) * 0.999_999_9;
                let m = kepler_mean_anomaly(e_true, ecc);
                let (ea, it) = kepler_solve_checked(m, ecc);
                if ecc <= 0.99 {
                    max_iter = max_iter.max(it);
                }
                let res = (kepler_mean_anomaly(ea, ecc) - m).abs();
                let cond = 1.0 / (1.0 - ecc * e_true.cos());
                let tol = E_TOL_BASE_RAD + 2.0 * f64::EPSILON * PI * cond;
                let err = (ea - e_true).abs();
                worst_res = worst_res.max(res);
                worst_e = worst_e.max(err / tol);
                assert!(
                    res <= RESIDUAL_TOL_RAD,
                    "e={ecc} E={e_true}: residual {res:e}"
                );
                assert!(err <= tol, "e={ecc} E={e_true}: error {err:e} > {tol:e}");
            }
        }
        // Also the plain-formula residual away from the cancellation region, as an independent
        // check of the accurate evaluation used above.
        for &(ecc, m) in &[(0.99, 0.5), (0.7, 3.0), (0.3, -2.0)] {
            let ea = solve_kepler(m, ecc).unwrap();
            assert!((ea - ecc * ea.sin() - m).abs() < 2e-15);
        }
        eprintln!(
            "kepler: worst residual {worst_res:e} rad, worst error/tol {worst_e:.3}, max iterations (e<=0.99) {max_iter}"
        );
        assert!(max_iter <= 8, "solver took {max_iter} iterations");
    }

    /// Independent truth: integrate r̈ = −μ r / r³ with a classic RK4 at a fine fixed step and
    /// compare positions over one orbit.
    fn rk4_two_body(
        r0: Vector3<f64>,
        v0: Vector3<f64>,
        dt: f64,
        steps: usize,
        every: usize,
    ) -> Vec<Vector3<f64>> {
        let acc = |r: &Vector3<f64>| -r * (MU_EARTH_M3_S2 / r.norm().powi(3));
        let (mut r, mut v) = (r0, v0);
        let mut out = vec![r];
        for k in 1..=steps {
            let a1 = acc(&r);
            let (r2, v2) = (r + v * (dt / 2.0), v + a1 * (dt / 2.0));
            let a2 = acc(&r2);
            let (r3, v3) = (r + v2 * (dt / 2.0), v + a2 * (dt / 2.0));
            let a3 = acc(&r3);
            let (r4, v4) = (r + v3 * dt, v + a3 * dt);
            let a4 = acc(&r4);
            r += (v + v2 * 2.0 + v3 * 2.0 + v4) * (dt / 6.0);
            v += (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (dt / 6.0);
            if k % every == 0 {
                out.push(r);
            }
        }
        out
    }

    #[test]
    fn propagation_matches_numerical_two_body() {
        /// Brief's requirement: 1 m over one orbit. The RK4 truth at the steps below is good to
        /// well under a millimetre (checked by halving the step during development).
        const POSITION_TOL_M: f64 = 1.0;
        for &(a, e, dt) in &[
            (6_878_137.0, 0.0, 2.0),
            (7_500_000.0, 0.1, 2.0),
            (2.4e7, 0.7, 1.0),
        ] {
            let orbit = Orbit::new(el(a, e), epoch(), PropagationOptions::TWO_BODY).unwrap();
            let s0 = orbit.state_at(SimTime::ZERO);
            let period = orbit.period_s();
            let steps = (period / dt).ceil() as usize;
            let every = 50;
            let truth = rk4_two_body(s0.r_gci_m, s0.v_gci_m_s, dt, steps, every);
            let mut worst = 0.0f64;
            for (j, r_true) in truth.iter().enumerate() {
                let t_ns = (j * every) as i64 * (dt * 1e9) as i64;
                let r = orbit.state_at(SimTime::from_nanos(t_ns)).r_gci_m;
                worst = worst.max((r - r_true).norm());
            }
            eprintln!("two-body a={a} e={e}: worst |Δr| over one orbit {worst:.3e} m");
            assert!(worst < POSITION_TOL_M, "e={e}: {worst} m");
        }
    }

    #[test]
    fn energy_and_angular_momentum_are_conserved_and_period_closes() {
        /// Relative rounding level of the element→state conversion (≈ 100 ulp).
        const CONSERVATION_REL_TOL: f64 = 1e-13;
        for &(a, e) in &[
            (6_878_137.0, 0.0),
            (7_500_000.0, 0.1),
            (2.4e7, 0.7),
            (4e7, 0.95),
        ] {
            let orbit = Orbit::new(el(a, e), epoch(), PropagationOptions::TWO_BODY).unwrap();
            let energy = |s: &StateVector| {
                0.5 * s.v_gci_m_s.norm_squared() - MU_EARTH_M3_S2 / s.r_gci_m.norm()
            };
            let s0 = orbit.state_at(SimTime::ZERO);
            let (en0, h0) = (energy(&s0), s0.r_gci_m.cross(&s0.v_gci_m_s));
            // vis-viva: ε = −μ / 2a, and |h| = √(μ a (1 − e²)), both independent of the propagator.
            assert!((en0 / (-MU_EARTH_M3_S2 / (2.0 * a)) - 1.0).abs() < CONSERVATION_REL_TOL);
            assert!(
                (h0.norm() / (MU_EARTH_M3_S2 * a * (1.0 - e * e)).sqrt() - 1.0).abs()
                    < CONSERVATION_REL_TOL
            );
            for k in 1..200 {
                let s = orbit.state_at(SimTime::from_secs(k * 997).unwrap());
                assert!((energy(&s) / en0 - 1.0).abs() < CONSERVATION_REL_TOL);
                let h = s.r_gci_m.cross(&s.v_gci_m_s);
                assert!((h - h0).norm() / h0.norm() < CONSERVATION_REL_TOL);
            }
            // After T = 2π √(a³/μ) (rounded to the ns) the state repeats.
            let period = orbit.period_s();
            assert!((period - TAU * (a.powi(3) / MU_EARTH_M3_S2).sqrt()).abs() < 1e-9 * period);
            let s_t = orbit.state_at(SimTime::from_secs_f64(period).unwrap());
            // Position error: v × 0.5 ns rounding + angle rounding n·T ~ 1e-15·2π·a.
            let tol_m = 1e-5 + 1e-14 * a;
            assert!((s_t.r_gci_m - s0.r_gci_m).norm() < tol_m, "e={e}");
        }
    }

    /// The velocity is the time derivative of the position, also with the J2 drifts on.
    #[test]
    fn velocity_is_derivative_of_position_with_drift() {
        let opts = PropagationOptions {
            raan_drift: true,
            j2_apsidal_and_mean_anomaly: true,
        };
        let orbit = Orbit::new(el(7_000_000.0, 0.05), epoch(), opts).unwrap();
        let dt_ns = 10_000_000; // ±10 ms
        for k in 0..20 {
            let t = SimTime::from_secs(k * 613).unwrap();
            let sp = orbit.state_at(t.checked_add(SimTime::from_nanos(dt_ns)).unwrap());
            let sm = orbit.state_at(SimTime::from_nanos(t.as_nanos() - dt_ns));
            let fd = (sp.r_gci_m - sm.r_gci_m) / (2.0 * dt_ns as f64 * 1e-9);
            let v = orbit.state_at(t).v_gci_m_s;
            // Central difference: truncation a·n³·dt²/6 ≈ 1e-7 m/s, rounding 1e-9 m / 1e-2 s.
            assert!((fd - v).norm() < 1e-5, "k={k}: {}", (fd - v).norm());
        }
    }

    #[test]
    fn sun_synchronous_inclination_at_500_km_and_the_thesis_value() {
        /// Brief: 97.40° ± 0.01° at 500 km.
        const SSO_500_DEG: f64 = 97.40;
        const SSO_TOL_DEG: f64 = 0.01;
        let i500 = sun_synchronous_inclination_rad(R_EARTH_EQUATORIAL_M + 500e3, 0.0)
            .unwrap()
            .to_degrees();
        eprintln!("SSO inclination at 500 km: {i500:.4}°");
        assert!((i500 - SSO_500_DEG).abs() < SSO_TOL_DEG, "{i500}");
        // Which altitude gives the thesis' 97.461°? Bisection on the (monotonic) function.
        let (mut lo, mut hi) = (400e3, 700e3);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            let i = sun_synchronous_inclination_rad(R_EARTH_EQUATORIAL_M + mid, 0.0).unwrap();
            if i.to_degrees() < 97.461 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        eprintln!("97.461° corresponds to {:.2} km", lo / 1e3);
        assert!((515e3..=516e3).contains(&lo), "{lo}");
        // Eccentricity strengthens J2 (p < a), so less tilt from 90° is needed.
        let i_ecc = sun_synchronous_inclination_rad(R_EARTH_EQUATORIAL_M + 500e3, 0.1).unwrap();
        assert!(i_ecc.to_degrees() > 90.0 && i_ecc.to_degrees() < i500);
        assert!(matches!(
            sun_synchronous_inclination_rad(R_EARTH_EQUATORIAL_M + 7000e3, 0.0),
            Err(OrbitError::NoSunSynchronousInclination { .. })
        ));
    }

    /// The node of an SSO advances at the Sun's mean motion 0.9856°/day; checked (a) from the
    /// propagator and (b) independently, by numerically integrating the J2 equations of motion
    /// (RK4) for one day and measuring the node at successive ascending crossings.
    #[test]
    fn sso_node_drift_equals_sun_mean_motion() {
        /// 360° / 365.2422 d; the brief quotes 0.9856°/day.
        const SUN_RATE_DEG_DAY: f64 = 0.985_647;
        const PROPAGATOR_TOL_DEG_DAY: f64 = 1e-5;
        /// Mean vs osculating elements differ at O(J2): the integrated drift (started from the
        /// osculating state) matches the first-order secular rate to ~0.5 %.
        const NUMERICAL_REL_TOL: f64 = 0.01;
        let orbit = Orbit::sun_synchronous(
            &SunSynchronousSpec::thesis_default(),
            epoch(),
            PropagationOptions::default(),
        )
        .unwrap();
        let rate_deg_day = orbit.applied_rates().raan_rad_s.to_degrees() * 86_400.0;
        assert!(
            (rate_deg_day - SUN_RATE_DEG_DAY).abs() < PROPAGATOR_TOL_DEG_DAY,
            "{rate_deg_day}"
        );
        let day = SimTime::from_secs(86_400).unwrap();
        let d_raan = (orbit.elements_at(day).raan_rad - orbit.initial_elements().raan_rad)
            .rem_euclid(TAU)
            .to_degrees();
        assert!((d_raan - SUN_RATE_DEG_DAY).abs() < PROPAGATOR_TOL_DEG_DAY);

        // (b) RK4 with the J2 acceleration.
        let mu = MU_EARTH_M3_S2;
        let re = R_EARTH_EQUATORIAL_M;
        let acc = |r: &Vector3<f64>| {
            let rn = r.norm();
            let zr2 = (r.z / rn).powi(2);
            let k = 1.5 * J2_EARTH * mu * re * re / rn.powi(5);
            -r * (mu / rn.powi(3))
                + Vector3::new(
                    r.x * k * (5.0 * zr2 - 1.0),
                    r.y * k * (5.0 * zr2 - 1.0),
                    r.z * k * (5.0 * zr2 - 3.0),
                )
        };
        let s0 = Orbit::new(
            *orbit.initial_elements(),
            epoch(),
            PropagationOptions::TWO_BODY,
        )
        .unwrap()
        .state_at(SimTime::ZERO);
        let (mut r, mut v) = (s0.r_gci_m, s0.v_gci_m_s);
        let dt = 5.0;
        let mut nodes: Vec<(f64, f64)> = Vec::new(); // (time, RAAN) at ascending crossings
        let mut t = 0.0;
        for _ in 0..(86_400.0 / dt) as usize {
            let z_prev = r.z;
            let a1 = acc(&r);
            let (r2, v2) = (r + v * (dt / 2.0), v + a1 * (dt / 2.0));
            let a2 = acc(&r2);
            let (r3, v3) = (r + v2 * (dt / 2.0), v + a2 * (dt / 2.0));
            let a3 = acc(&r3);
            let (r4, v4) = (r + v3 * dt, v + a3 * dt);
            let a4 = acc(&r4);
            r += (v + v2 * 2.0 + v3 * 2.0 + v4) * (dt / 6.0);
            v += (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (dt / 6.0);
            t += dt;
            if z_prev < 0.0 && r.z >= 0.0 {
                let h = r.cross(&v);
                nodes.push((t, (h.x).atan2(-h.y)));
            }
        }
        assert!(nodes.len() >= 14);
        let (t0, o0) = nodes[0];
        let (t1, o1) = nodes[nodes.len() - 1];
        let num_rate_deg_day = (o1 - o0).to_degrees() / (t1 - t0) * 86_400.0;
        eprintln!(
            "J2-integrated node drift {num_rate_deg_day:.5}°/day vs Sun {SUN_RATE_DEG_DAY}°/day"
        );
        assert!((num_rate_deg_day / SUN_RATE_DEG_DAY - 1.0).abs() < NUMERICAL_REL_TOL);
    }

    #[test]
    fn sso_initial_conditions() {
        let ep = epoch();
        let sun = sun_gci(&ep);
        // Noon orbit from the ascending equator: node at the Sun's RA, satellite on the node,
        // moving north, i.e. under the Sun's meridian.
        let spec = SunSynchronousSpec::thesis_default();
        let orbit = Orbit::sun_synchronous(&spec, ep, PropagationOptions::default()).unwrap();
        let s = orbit.state_at(SimTime::ZERO);
        let r_hat = s.r_gci_m.normalize();
        let sun_eq = Vector3::new(sun.unit_gci.x, sun.unit_gci.y, 0.0).normalize();
        assert!(r_hat.z.abs() < 1e-12);
        assert!((r_hat - sun_eq).norm() < 1e-12);
        assert!(s.v_gci_m_s.z > 0.0);
        // LTAN 18 h: node 90° east of the Sun (dawn–dusk).
        let dd = SunSynchronousSpec {
            ltan_h: 18.0,
            ..spec
        }
        .elements(&ep)
        .unwrap();
        let d = (dd.raan_rad - sun.right_ascension_rad)
            .rem_euclid(TAU)
            .to_degrees();
        assert!((d - 90.0).abs() < 1e-9);
        // Start at 40° N on a descending pass: geocentric latitude 40°, moving south.
        for (pass, sign) in [(NodePass::Ascending, 1.0), (NodePass::Descending, -1.0)] {
            let sp = SunSynchronousSpec {
                start_latitude_rad: 40f64.to_radians(),
                pass,
                ..spec
            };
            let s = Orbit::sun_synchronous(&sp, ep, PropagationOptions::default())
                .unwrap()
                .state_at(SimTime::ZERO);
            let lat = (s.r_gci_m.z / s.r_gci_m.norm()).asin().to_degrees();
            assert!((lat - 40.0).abs() < 1e-9, "{lat}");
            assert!(sign * s.v_gci_m_s.z > 0.0);
        }
        // An eccentric start keeps the requested latitude too.
        let sp = SunSynchronousSpec {
            eccentricity: 0.01,
            arg_perigee_rad: 1.0,
            start_latitude_rad: -0.3,
            ..spec
        };
        let s = Orbit::sun_synchronous(&sp, ep, PropagationOptions::default())
            .unwrap()
            .state_at(SimTime::ZERO);
        assert!(((s.r_gci_m.z / s.r_gci_m.norm()).asin() + 0.3).abs() < 1e-12);
        // Above the highest latitude (180° − 97.4° = 82.6°) → error naming the field.
        let err = SunSynchronousSpec {
            start_latitude_rad: 85f64.to_radians(),
            ..spec
        }
        .elements(&ep)
        .unwrap_err();
        assert!(matches!(err, OrbitError::LatitudeUnreachable { .. }));
        assert!(err.to_string().contains("start_latitude_rad"));
        let bad = SunSynchronousSpec {
            ltan_h: 24.0,
            ..spec
        }
        .elements(&ep)
        .unwrap_err();
        assert!(matches!(
            bad,
            OrbitError::InvalidParameter {
                field: "ltan_h",
                ..
            }
        ));
    }

    #[test]
    fn elements_round_trip_through_state() {
        for &(a, e) in &[(6_878_137.0, 0.0), (7_500_000.0, 0.1), (2.4e7, 0.7)] {
            let k = el(a, e);
            let orbit = Orbit::new(k, epoch(), PropagationOptions::TWO_BODY).unwrap();
            let back = elements_from_state(&orbit.state_at(SimTime::ZERO)).unwrap();
            assert!((back.semi_major_axis_m / a - 1.0).abs() < 1e-12);
            assert!((back.eccentricity - e).abs() < 1e-12);
            assert!((back.inclination_rad - k.inclination_rad).abs() < 1e-12);
            assert!((back.raan_rad - k.raan_rad).abs() < 1e-12);
            if e > 0.0 {
                assert!((back.arg_perigee_rad - k.arg_perigee_rad).abs() < 1e-9);
                assert!((back.mean_anomaly_rad - k.mean_anomaly_rad).abs() < 1e-9);
            } else {
                // Circular: only the argument of latitude is defined.
                let u = back.arg_perigee_rad + back.mean_anomaly_rad;
                let u0 = k.arg_perigee_rad + k.mean_anomaly_rad;
                assert!(wrap_pi(u - u0).abs() < 1e-12);
            }
        }
    }
}
