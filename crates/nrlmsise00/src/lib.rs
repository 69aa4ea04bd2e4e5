//! NRLMSISE-00 empirical model of the neutral atmosphere (thesis §6.3), for aerodynamic drag.
//!
//! # What is modelled
//!
//! Number densities of He, O, N₂, O₂, Ar, H, N and "anomalous oxygen" (hot O and O⁺ that
//! contribute to satellite drag above ≈500 km), total mass density, exospheric temperature and
//! temperature at altitude, from the ground to the exosphere, as functions of day of year, UT,
//! position, local solar time, solar flux F10.7 and geomagnetic activity Ap (Picone, Hedin, Drob
//! and Aikin, *J. Geophys. Res.* 107(A12), 1468, 2002).
//!
//! # Source
//!
//! A port of the public-domain C release of D. Brodowski (`nrlmsise-00.c`, release 20041227,
//! itself a port of the NRL FORTRAN). The coefficient tables are generated from
//! `nrlmsise-00_data.c` by `tools/gen_coefficients.py` (see the crate README). The algorithm keeps
//! the reference's f64 evaluation order and constants; the C globals became a per-call context,
//! so [`evaluate`] is pure and thread-safe. See `model.rs` for every deviation from the C code.
//!
//! # Example
//!
//! ```
//! use adcs_nrlmsise00::{Input, Switches, evaluate};
//! // Day 172, 29 000 s UT, 500 km, 60° N, 70° W, F10.7A = F10.7 = 150, Ap = 4; local solar
//! // time follows from UT and longitude.
//! let input = Input::new(172, 29_000.0, 500.0, 60.0, -70.0, 150.0, 150.0, 4.0);
//! let out = evaluate(&input, &Switches::default())?;
//! let rho_drag = out.rho_kg_m3(); // gtd7d: includes anomalous oxygen
//! assert!(rho_drag >= out.rho_without_anomalous_o_kg_m3());
//! assert!(rho_drag > 1e-13 && rho_drag < 1e-11);
//! # Ok::<(), adcs_nrlmsise00::Error>(())
//! ```
//!
//! # Which density to use
//!
//! [`Output::rho_kg_m3`] is the `gtd7d` value: the "effective total mass density for drag",
//! **including** anomalous oxygen. [`Output::rho_without_anomalous_o_kg_m3`] is the `gtd7` value
//! that the published test outputs print. The project notes quote a difference of up to ≈2.75 %
//! at 300–700 km; that holds for moderate conditions but not everywhere. Measured with the
//! reference C code (`nrlmsise00==0.1.2`, `gtd7d/gtd7 − 1` over latitudes −80…80°, local times
//! 0–20 h, four seasons, Ap 4, F10.7 = F10.7A):
//!
//! | altitude | F10.7 70: median / max | F10.7 150 | F10.7 250 |
//! |---|---|---|---|
//! | 300–400 km | < 0.01 % / 0.06 % | < 0.01 % / 0.04 % | < 0.01 % / 0.09 % |
//! | 500 km | 0.25 % / 1.8 % | 0.07 % / 0.73 % | 0.06 % / 1.2 % |
//! | 600 km | 1.4 % / 14 % | 0.32 % / 3.2 % | 0.21 % / 4.0 % |
//! | 700 km | 3.0 % / 43 % | 0.77 % / 9.2 % | 0.59 % / 9.3 % |
//!
//! and ≈23 % at 1000 km in standard test case 3. The largest shares occur at high latitude in
//! local winter with low solar flux, where the ordinary species are thin.
//!
//! # Units
//!
//! The inputs keep the model's own units, named on each field: altitude in km, angles in
//! degrees, local solar time in hours, F10.7 in solar flux units (10⁻²² W m⁻² Hz⁻¹). Outputs are
//! SI: number densities in m⁻³, mass density in kg m⁻³, temperatures in K. Internally the model
//! runs in CGS (C switch 0 = 0) and converts once.
//!
//! # Assumptions and limitations
//!
//! - UT, local solar time and longitude enter the model independently. For physical results they
//!   should be consistent: use [`local_solar_time_h`]. The explicit `lst_h` exists because the
//!   standard test cases use an inconsistent local time.
//! - F10.7 is the flux at the Earth's actual distance (not adjusted to 1 AU), daily value of the
//!   previous day; F10.7A is the 81-day average centred on the day. Below 80 km F10.7 and Ap
//!   effects are small and not well established (the reference suggests 150, 150, 4 there).
//! - O, H, N and anomalous O are zero below 72.5 km. The exospheric temperature is the global
//!   average below 123.4 km (the reference's `za`).
//! - The model is fitted up to ≈1000 km; above that it extrapolates.
//! - Only `gtd7`/`gtd7d` are provided; `ghp7` (output on a pressure level) is not ported.
//! - The C sentinel "longitude ≤ −1000 disables longitude terms" is not supported: turn off
//!   switches 10/11 instead.

mod coefficients;
mod model;

use model::{Flags, ModelInput};

/// Mass of one unit of the model's atomic mass scale, in kg (`1.66E-24` g in the reference).
///
/// The model forms total mass density as Σ Aᵢ·nᵢ·this constant, with Aᵢ the mass numbers (He 4,
/// O 16, N₂ 28, O₂ 32, Ar 40, H 1, N 14, anomalous O 16); it is 0.03 % below the CODATA atomic
/// mass constant 1.66053907e-27 kg.
pub const AMU_MODEL_KG: f64 = model::AMU_MODEL_G * 1.0e-3;

/// Number of seconds accepted in a UT day: 86 400 plus one for a leap second.
const MAX_UT_S: f64 = 86_401.0;

/// Errors: an input field outside what the model accepts.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A field is non-finite or out of range.
    #[error("invalid NRLMSISE-00 input `{field}` = {value}: expected {expected}")]
    InvalidInput {
        /// Name of the field (as in [`Input`] or [`ApHistory`]).
        field: &'static str,
        /// The value given.
        value: f64,
        /// What the model accepts.
        expected: &'static str,
    },
    /// A switch index or value the model does not define.
    #[error("invalid NRLMSISE-00 switch {index} = {value}: expected {expected}")]
    InvalidSwitch {
        /// Switch index (0–23).
        index: usize,
        /// The value given.
        value: i32,
        /// What is accepted.
        expected: &'static str,
    },
    /// Switch 9 is −1 but no 3-hour Ap history was given.
    #[error(
        "NRLMSISE-00 switch 9 = -1 selects the 3-hour Ap history: expected `ap_history` to be Some"
    )]
    MissingApHistory,
}

/// Geomagnetic history for switch 9 = −1 (the C `ap_array`). Ap values are the usual 3-hour
/// (or daily) equivalent amplitudes, dimensionless, ≥ 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApHistory {
    /// Daily Ap (index 0).
    pub daily: f64,
    /// 3-hour ap for the current time (index 1).
    pub current_3h: f64,
    /// 3-hour ap for 3 hours before the current time (index 2).
    pub minus_3h: f64,
    /// 3-hour ap for 6 hours before (index 3).
    pub minus_6h: f64,
    /// 3-hour ap for 9 hours before (index 4).
    pub minus_9h: f64,
    /// Average of the eight 3-hour ap from 12 to 33 hours before (index 5).
    pub mean_12_to_33h: f64,
    /// Average of the eight 3-hour ap from 36 to 57 hours before (index 6).
    pub mean_36_to_57h: f64,
}

impl ApHistory {
    /// Builds the history from the C array order (daily, current, −3 h, −6 h, −9 h, mean
    /// 12–33 h, mean 36–57 h).
    pub const fn from_array(a: [f64; 7]) -> Self {
        Self {
            daily: a[0],
            current_3h: a[1],
            minus_3h: a[2],
            minus_6h: a[3],
            minus_9h: a[4],
            mean_12_to_33h: a[5],
            mean_36_to_57h: a[6],
        }
    }

    /// The history in the C array order.
    pub const fn to_array(&self) -> [f64; 7] {
        [
            self.daily,
            self.current_3h,
            self.minus_3h,
            self.minus_6h,
            self.minus_9h,
            self.mean_12_to_33h,
            self.mean_36_to_57h,
        ]
    }
}

/// Model input, in the model's natural units (named on each field).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Input {
    /// Day of year, 1..=366 (1 = 1 January).
    pub doy: u16,
    /// UT seconds of the day, [0, 86 401).
    pub ut_s: f64,
    /// Geodetic altitude in km, ≥ 0.
    pub alt_km: f64,
    /// Geodetic latitude in degrees, [−90, 90].
    pub lat_gd_deg: f64,
    /// Geodetic longitude in degrees east, [−360, 360].
    pub lon_deg: f64,
    /// Local apparent solar time in hours, [0, 24]. Use [`local_solar_time_h`] unless you
    /// reproduce a case that sets it independently.
    pub lst_h: f64,
    /// 81-day average of F10.7 centred on `doy`, in solar flux units, > 0.
    pub f107a_sfu: f64,
    /// Daily F10.7 of the previous day, in solar flux units, > 0.
    pub f107_sfu: f64,
    /// Daily Ap, ≥ 0. Used when switch 9 ≠ −1.
    pub ap_daily: f64,
    /// 3-hour Ap history; required when switch 9 = −1 and ignored otherwise.
    pub ap_history: Option<ApHistory>,
}

impl Input {
    /// Input whose local solar time follows from UT and longitude ([`local_solar_time_h`]):
    /// the usual, physically consistent call.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        doy: u16,
        ut_s: f64,
        alt_km: f64,
        lat_gd_deg: f64,
        lon_deg: f64,
        f107a_sfu: f64,
        f107_sfu: f64,
        ap_daily: f64,
    ) -> Self {
        Self {
            doy,
            ut_s,
            alt_km,
            lat_gd_deg,
            lon_deg,
            lst_h: local_solar_time_h(ut_s, lon_deg),
            f107a_sfu,
            f107_sfu,
            ap_daily,
            ap_history: None,
        }
    }

    fn validate(&self, switches: &Switches) -> Result<ModelInput, Error> {
        let doy = f64::from(self.doy);
        if !(1..=366).contains(&self.doy) {
            return Err(invalid("doy", doy, "an integer day of year in 1..=366"));
        }
        check(
            "ut_s",
            self.ut_s,
            |v| (0.0..MAX_UT_S).contains(&v),
            "seconds of day in [0, 86401)",
        )?;
        check(
            "alt_km",
            self.alt_km,
            |v| v >= 0.0,
            "a finite altitude >= 0 km",
        )?;
        check(
            "lat_gd_deg",
            self.lat_gd_deg,
            |v| (-90.0..=90.0).contains(&v),
            "a geodetic latitude in [-90, 90] deg",
        )?;
        check(
            "lon_deg",
            self.lon_deg,
            |v| (-360.0..=360.0).contains(&v),
            "a longitude in [-360, 360] deg",
        )?;
        check(
            "lst_h",
            self.lst_h,
            |v| (0.0..=24.0).contains(&v),
            "a local solar time in [0, 24] h",
        )?;
        check(
            "f107a_sfu",
            self.f107a_sfu,
            |v| v > 0.0,
            "a finite F10.7A > 0 sfu",
        )?;
        check(
            "f107_sfu",
            self.f107_sfu,
            |v| v > 0.0,
            "a finite F10.7 > 0 sfu",
        )?;
        check(
            "ap_daily",
            self.ap_daily,
            |v| v >= 0.0,
            "a finite daily Ap >= 0",
        )?;
        let ap_a = match (switches.get(9), self.ap_history) {
            (-1, None) => return Err(Error::MissingApHistory),
            (-1, Some(h)) => {
                const NAMES: [&str; 7] = [
                    "ap_history.daily",
                    "ap_history.current_3h",
                    "ap_history.minus_3h",
                    "ap_history.minus_6h",
                    "ap_history.minus_9h",
                    "ap_history.mean_12_to_33h",
                    "ap_history.mean_36_to_57h",
                ];
                let a = h.to_array();
                for (name, v) in NAMES.iter().zip(a) {
                    check(name, v, |v| v >= 0.0, "a finite Ap >= 0")?;
                }
                a
            }
            _ => [0.0; 7],
        };
        Ok(ModelInput {
            doy,
            sec: self.ut_s,
            alt: self.alt_km,
            g_lat: self.lat_gd_deg,
            g_long: self.lon_deg,
            lst: self.lst_h,
            f107a: self.f107a_sfu,
            f107: self.f107_sfu,
            ap: self.ap_daily,
            ap_a,
        })
    }
}

fn invalid(field: &'static str, value: f64, expected: &'static str) -> Error {
    Error::InvalidInput {
        field,
        value,
        expected,
    }
}

/// Fails unless `value` is finite and satisfies `ok`.
fn check(
    field: &'static str,
    value: f64,
    ok: impl Fn(f64) -> bool,
    expected: &'static str,
) -> Result<(), Error> {
    if value.is_finite() && ok(value) {
        Ok(())
    } else {
        Err(invalid(field, value, expected))
    }
}

/// Local solar time in hours, `ut_s/3600 + lon_deg/15` (the formula the reference C code
/// documents), wrapped into [0, 24).
///
/// This is mean solar time; the equation of time (up to ±16 min) is left out, which the
/// reference calls of minor importance. Wrapping changes the model's diurnal phases only
/// through its rounded hour-to-radian constant (0.2618 rad/h instead of 2π/24): at most
/// 24 h × 6e-7 rad/h ≈ 1.5e-5 rad.
pub fn local_solar_time_h(ut_s: f64, lon_deg: f64) -> f64 {
    (ut_s / 3600.0 + lon_deg / 15.0).rem_euclid(24.0)
}

/// The 24 model switches (0 off, 1 on, 2 main effects off but cross terms on; switch 9 also
/// accepts −1 = use the 3-hour [`ApHistory`]).
///
/// | index | effect | index | effect |
/// |---|---|---|---|
/// | 1 | F10.7 effect on mean | 13 | mixed Ap/UT/longitude |
/// | 2 | time independent | 14 | terdiurnal |
/// | 3 | symmetrical annual | 15 | departures from diffusive equilibrium |
/// | 4 | symmetrical semiannual | 16 | all Tinf variations |
/// | 5 | asymmetrical annual | 17 | all Tlb variations |
/// | 6 | asymmetrical semiannual | 18 | all TN1 variations |
/// | 7 | diurnal | 19 | all S variations |
/// | 8 | semidiurnal | 20 | all TN2 variations |
/// | 9 | daily Ap (−1: Ap history) | 21 | all NLB variations |
/// | 10 | all UT/longitude effects | 22 | all TN3 variations |
/// | 11 | longitudinal | 23 | turbo scale height variations |
/// | 12 | UT and mixed UT/longitude | | |
///
/// Switch 0 of the C code (output in m and kg instead of cm and g) does not exist here: outputs
/// are always SI.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Switches {
    values: [i32; 24],
}

impl Default for Switches {
    /// All variations on (switches 1–23 = 1), daily Ap mode: the reference's standard setting.
    fn default() -> Self {
        let mut values = [1; 24];
        values[0] = 0;
        Self { values }
    }
}

impl Switches {
    /// All variations on, with switch 9 = −1: magnetic activity from [`Input::ap_history`].
    pub fn with_ap_history() -> Self {
        let mut s = Self::default();
        s.values[9] = -1;
        s
    }

    /// Sets switch `index` (1–23) to `value` (0, 1 or 2; switch 9 also −1).
    pub fn set(&mut self, index: usize, value: i32) -> Result<(), Error> {
        if !(1..24).contains(&index) {
            return Err(Error::InvalidSwitch {
                index,
                value,
                expected: "an index in 1..=23 (switch 0, the output unit system, is fixed to SI)",
            });
        }
        let ok = (0..=2).contains(&value) || (index == 9 && value == -1);
        if !ok {
            return Err(Error::InvalidSwitch {
                index,
                value,
                expected: "0 (off), 1 (on) or 2 (cross terms only); -1 only for switch 9",
            });
        }
        self.values[index] = value;
        Ok(())
    }

    /// Value of switch `index` (0 for indices outside 1–23).
    pub fn get(&self, index: usize) -> i32 {
        if (1..24).contains(&index) {
            self.values[index]
        } else {
            0
        }
    }
}

/// Species the model returns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Species {
    /// Helium.
    He,
    /// Atomic oxygen.
    O,
    /// Molecular nitrogen.
    N2,
    /// Molecular oxygen.
    O2,
    /// Argon.
    Ar,
    /// Atomic hydrogen.
    H,
    /// Atomic nitrogen.
    N,
    /// Anomalous oxygen (hot O and O⁺ above ≈500 km).
    AnomalousO,
}

impl Species {
    /// Every species, in the order of the reference's output array.
    pub const ALL: [Species; 8] = [
        Species::He,
        Species::O,
        Species::N2,
        Species::O2,
        Species::Ar,
        Species::H,
        Species::N,
        Species::AnomalousO,
    ];

    /// Mass number the model uses for the species' contribution to mass density.
    pub const fn mass_number(self) -> f64 {
        match self {
            Species::He => 4.0,
            Species::O | Species::AnomalousO => 16.0,
            Species::N2 => 28.0,
            Species::O2 => 32.0,
            Species::Ar => 40.0,
            Species::H => 1.0,
            Species::N => 14.0,
        }
    }

    /// Index in the reference's `d[]` output array.
    const fn c_index(self) -> usize {
        match self {
            Species::He => 0,
            Species::O => 1,
            Species::N2 => 2,
            Species::O2 => 3,
            Species::Ar => 4,
            Species::H => 6,
            Species::N => 7,
            Species::AnomalousO => 8,
        }
    }
}

/// Model output in SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output {
    /// Number densities in m⁻³, indexed like the C `d[]` (slot 5 unused).
    n_m3: [f64; 9],
    rho_gtd7_kg_m3: f64,
    rho_gtd7d_kg_m3: f64,
    t_exo_k: f64,
    t_alt_k: f64,
}

impl Output {
    /// Number density of `species`, m⁻³.
    pub fn number_density_m3(&self, species: Species) -> f64 {
        self.n_m3[species.c_index()]
    }

    /// He number density, m⁻³.
    pub fn he_m3(&self) -> f64 {
        self.number_density_m3(Species::He)
    }

    /// O number density, m⁻³.
    pub fn o_m3(&self) -> f64 {
        self.number_density_m3(Species::O)
    }

    /// N₂ number density, m⁻³.
    pub fn n2_m3(&self) -> f64 {
        self.number_density_m3(Species::N2)
    }

    /// O₂ number density, m⁻³.
    pub fn o2_m3(&self) -> f64 {
        self.number_density_m3(Species::O2)
    }

    /// Ar number density, m⁻³.
    pub fn ar_m3(&self) -> f64 {
        self.number_density_m3(Species::Ar)
    }

    /// H number density, m⁻³.
    pub fn h_m3(&self) -> f64 {
        self.number_density_m3(Species::H)
    }

    /// N number density, m⁻³.
    pub fn n_m3(&self) -> f64 {
        self.number_density_m3(Species::N)
    }

    /// Anomalous oxygen number density, m⁻³.
    pub fn anomalous_o_m3(&self) -> f64 {
        self.number_density_m3(Species::AnomalousO)
    }

    /// Total mass density for drag, kg m⁻³: the `gtd7d` value, **including** anomalous oxygen.
    /// This is the value to use for aerodynamic drag.
    pub fn rho_kg_m3(&self) -> f64 {
        self.rho_gtd7d_kg_m3
    }

    /// Total mass density without anomalous oxygen, kg m⁻³: the `gtd7` value (the one printed in
    /// the reference's test output). Below [`Self::rho_kg_m3`] by < 0.1 % at 300–400 km, typically
    /// 0.1–2 % at 500 km and more higher up (see the crate documentation).
    pub fn rho_without_anomalous_o_kg_m3(&self) -> f64 {
        self.rho_gtd7_kg_m3
    }

    /// Exospheric temperature, K (the global average below 123.4 km).
    pub fn t_exo_k(&self) -> f64 {
        self.t_exo_k
    }

    /// Neutral temperature at the altitude, K.
    pub fn t_alt_k(&self) -> f64 {
        self.t_alt_k
    }
}

/// Conversion from cm⁻³ to m⁻³.
const PER_CM3_TO_PER_M3: f64 = 1.0e6;
/// Conversion from g cm⁻³ to kg m⁻³.
const G_CM3_TO_KG_M3: f64 = 1.0e3;

/// Evaluates NRLMSISE-00 (`gtd7`, plus the `gtd7d` drag density) for `input` with `switches`.
///
/// Pure and thread-safe. Errors name the first invalid field. For many evaluations along an
/// orbit, [`Evaluator`] gives the same bits faster.
pub fn evaluate(input: &Input, switches: &Switches) -> Result<Output, Error> {
    Evaluator::new().evaluate(input, switches)
}

/// NRLMSISE-00 for a sequence of evaluations: keeps the terms that depend only on the day of
/// year, F10.7, F10.7A, daily Ap and the switches (the day-of-year harmonics and the solar and
/// magnetic activity functions of each coefficient row, ≈ 40 % of the model's cosines and
/// exponentials at 500 km) from one call to the next, and recomputes them when any of those
/// inputs changes.
///
/// Every result is bit for bit [`evaluate`]'s for the same input, whatever was evaluated before:
/// the kept terms are computed by the same expressions in the same order.
///
/// ```
/// use adcs_nrlmsise00::{Evaluator, Input, Switches, evaluate};
/// let mut model = Evaluator::new();
/// for ut_s in [0.0, 1.0, 2.0] {
///     let input = Input::new(172, ut_s, 500.0, 60.0, -70.0, 150.0, 150.0, 4.0);
///     let out = model.evaluate(&input, &Switches::default())?;
///     assert_eq!(out, evaluate(&input, &Switches::default())?);
/// }
/// # Ok::<(), adcs_nrlmsise00::Error>(())
/// ```
#[derive(Debug, Clone, Default)]
pub struct Evaluator {
    day: model::DayCache,
}

impl Evaluator {
    /// An evaluator with nothing kept yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// As [`evaluate`], reusing the day's terms of the previous calls when they still apply.
    ///
    /// # Errors
    /// As [`evaluate`]: the first invalid input field.
    pub fn evaluate(&mut self, input: &Input, switches: &Switches) -> Result<Output, Error> {
        let model_input = input.validate(switches)?;
        let flags = Flags::from_switches(&switches.values);
        Ok(output_of(&model::gtd7(&model_input, &flags, &mut self.day)))
    }
}

/// The SI output of a raw (CGS) `gtd7` result.
fn output_of(raw: &model::RawOutput) -> Output {
    let mut n_m3 = [0.0; 9];
    for species in Species::ALL {
        let i = species.c_index();
        n_m3[i] = raw.d[i] * PER_CM3_TO_PER_M3;
    }
    Output {
        n_m3,
        rho_gtd7_kg_m3: raw.d[5] * G_CM3_TO_KG_M3,
        rho_gtd7d_kg_m3: model::gtd7d_mass_density(&raw.d) * G_CM3_TO_KG_M3,
        t_exo_k: raw.t[0],
        t_alt_k: raw.t[1],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Checks of the local-time helper against hand-computed values.
    #[test]
    fn local_solar_time_matches_formula_and_wraps() {
        const TOL_H: f64 = 1e-12; // rounding of a few divisions
        // 29 000 s = 8.0556 h; −70° = −4.6667 h.
        assert!(
            (local_solar_time_h(29_000.0, -70.0) - (29_000.0 / 3600.0 - 70.0 / 15.0)).abs() < TOL_H
        );
        // 12:00 UT at 90°E is 18:00.
        assert!((local_solar_time_h(43_200.0, 90.0) - 18.0).abs() < TOL_H);
        // 20:00 UT at 180° is 32:00 → 08:00.
        assert!((local_solar_time_h(72_000.0, 180.0) - 8.0).abs() < TOL_H);
        // 01:00 UT at −60° is −3:00 → 21:00.
        assert!((local_solar_time_h(3_600.0, -60.0) - 21.0).abs() < TOL_H);
        let i = Input::new(172, 3_600.0, 400.0, 60.0, -60.0, 150.0, 150.0, 4.0);
        assert!((i.lst_h - 21.0).abs() < TOL_H);
    }

    #[test]
    fn switches_reject_undefined_values() {
        let mut s = Switches::default();
        assert!(matches!(
            s.set(0, 1),
            Err(Error::InvalidSwitch { index: 0, .. })
        ));
        assert!(matches!(
            s.set(24, 1),
            Err(Error::InvalidSwitch { index: 24, .. })
        ));
        assert!(matches!(
            s.set(7, -1),
            Err(Error::InvalidSwitch {
                index: 7,
                value: -1,
                ..
            })
        ));
        assert!(matches!(
            s.set(7, 3),
            Err(Error::InvalidSwitch {
                index: 7,
                value: 3,
                ..
            })
        ));
        assert!(s.set(9, -1).is_ok());
        assert_eq!(s, Switches::with_ap_history());
        assert!(s.set(7, 2).is_ok());
        assert_eq!(s.get(7), 2);
    }
}
