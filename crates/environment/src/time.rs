//! Epochs, simulated time, Julian date, day of year and Greenwich mean sidereal time.
//!
//! # What is modelled
//! - **Epoch**: one absolute time type, [`Epoch`] from `hifitime` 4 (re-exported). It stores TAI
//!   as an integer (centuries + nanoseconds) and knows the leap seconds, so UTC ↔ TAI is exact.
//! - **Simulated time** [`SimTime`]: an integer count of nanoseconds from the scenario start. The
//!   epoch at a simulated time is `start + t`, computed exactly in integers by
//!   [`epoch_at`]; it is never accumulated in floating point.
//! - **Julian date** (thesis eq. 35–36) as a two-part value [`JulianDate`] (JD of the preceding 0 h
//!   UTC + fraction of day), so that no precision is lost to the large day number. The calendar
//!   conversion [`cal2jd`] uses the general Gregorian rule (valid for every Gregorian date); thesis
//!   eq. 35 is only valid for 1901–2099 (it lacks the century rule) and the tests check the two
//!   agree there. [`jd2cal`] is the inverse.
//! - **Day of year** (eq. 37) as a fractional number, 1.0 at 1 January 0 h UTC; **UT seconds of
//!   day**; **decimal year** `year + (doy − 1) / days_in_year` for the magnetic model.
//! - **GMST** (eq. 47–49, IAU 1982 model of Aoki et al. 1982) in [`gmst82_rad`] / [`gmst_rad`].
//!
//! # Corrections to the thesis (docs/design-notes.md §3)
//! - eq. 48: the cubic term is `−6.2 × 10⁻⁶ T³` (printed `−6.2 × 10⁶`).
//! - eq. 49: the reduced value in seconds is divided by 240 s/° to get degrees (printed /86400).
//! - The thesis evaluates the T² and T³ terms at 0 h UT (T0, eq. 47) and adds
//!   1.002 737 909 350 795 × UT seconds. Here the whole polynomial is evaluated at the actual
//!   instant (as in the IAU 1982 definition and SOFA `iauGmst82`), with the day number split into
//!   0 h + fraction for precision; the two forms differ by < 3e-11 rad and are identical at 0 h.
//!
//! # Assumptions and limitations
//! - **UT1 ≈ UTC**: no UT1−UTC (DUT1, |DUT1| < 0.9 s) is applied. GMST is therefore in error by
//!   up to 0.9 s × 7.29e-5 rad/s ≈ 6.6e-5 rad (0.0038°), i.e. ≈ 420 m of ground track at the
//!   equator. The Julian date used by the Sun model is the UTC one (the Almanac formula wants TT;
//!   the ≈69 s difference moves the Sun by 0.0008°).
//! - During an inserted leap second (23:59:60 UTC) the day fraction is taken as
//!   `(seconds of day)/86 400`, which may reach 1.0000116; eq. 35 would use a 61 s minute.
//! - [`parse_utc`] accepts `YYYY-MM-DD[(T| )HH:MM[:SS[.fffffffff]]][Z|±HH[:MM]| UTC]`; a string
//!   without a zone is UTC.

use core::f64::consts::TAU;

pub use hifitime::{Duration, Epoch, TimeScale};
use thiserror::Error;

use crate::constants::{
    DAYS_PER_JULIAN_CENTURY, JD_J2000, MJD_OFFSET_DAYS, NANOSECONDS_PER_DAY, SECONDS_PER_DAY,
};

/// Errors of the time module. Each names the offending field and what was expected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TimeError {
    /// A time in seconds was NaN or infinite.
    #[error("simulated time must be a finite number of seconds, got {value_s}")]
    NonFiniteSeconds {
        /// The rejected value \[s\].
        value_s: f64,
    },
    /// A time in seconds does not fit in an `i64` count of nanoseconds (±292 years).
    #[error("simulated time {value_s} s is out of range: |t| must be below 9.2e9 s")]
    SimTimeOutOfRange {
        /// The rejected value \[s\].
        value_s: f64,
    },
    /// A UTC timestamp could not be parsed.
    #[error("invalid UTC timestamp {input:?}: {reason}")]
    Parse {
        /// The text that was given.
        input: String,
        /// What was wrong, naming the field and what was expected.
        reason: String,
    },
    /// A calendar date is not a valid Gregorian date.
    #[error("invalid calendar date {year:04}-{month:02}-{day:02}: {reason}")]
    InvalidDate {
        /// Year.
        year: i32,
        /// Month, 1–12.
        month: u32,
        /// Day of month.
        day: u32,
        /// What was wrong.
        reason: &'static str,
    },
    /// A two-part Julian date is not finite or out of the supported range.
    #[error(
        "Julian date {jd1} + {jd2} is not finite or outside the supported range (-68569.5 .. 1e9 days)"
    )]
    InvalidJulianDate {
        /// First part \[days\].
        jd1: f64,
        /// Second part \[days\].
        jd2: f64,
    },
}

// ---------------------------------------------------------------------------------------------
// Simulated time
// ---------------------------------------------------------------------------------------------

/// Simulated time: an integer number of nanoseconds since the scenario start.
///
/// The integer representation makes stepping exact (`k × dt` never drifts) and comparisons
/// deterministic. Convert to seconds only at the point of use with [`SimTime::as_secs_f64`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct SimTime(i64);

impl SimTime {
    /// The scenario start.
    pub const ZERO: SimTime = SimTime(0);

    /// From an integer count of nanoseconds.
    #[must_use]
    pub const fn from_nanos(nanos: i64) -> Self {
        SimTime(nanos)
    }

    /// The integer count of nanoseconds.
    #[must_use]
    pub const fn as_nanos(self) -> i64 {
        self.0
    }

    /// From whole seconds; `None` if the result overflows `i64` nanoseconds.
    #[must_use]
    pub const fn from_secs(secs: i64) -> Option<Self> {
        match secs.checked_mul(1_000_000_000) {
            Some(n) => Some(SimTime(n)),
            None => None,
        }
    }

    /// From seconds as a float, rounded to the nearest nanosecond.
    ///
    /// # Errors
    /// [`TimeError::NonFiniteSeconds`] for NaN/±∞ and [`TimeError::SimTimeOutOfRange`] when the
    /// value does not fit in `i64` nanoseconds.
    pub fn from_secs_f64(secs: f64) -> Result<Self, TimeError> {
        if !secs.is_finite() {
            return Err(TimeError::NonFiniteSeconds { value_s: secs });
        }
        let nanos = (secs * 1e9).round();
        // i64::MAX ≈ 9.223e18; 9.2e18 keeps a margin so that the cast below cannot saturate.
        if nanos.abs() > 9.2e18 {
            return Err(TimeError::SimTimeOutOfRange { value_s: secs });
        }
        Ok(SimTime(nanos as i64))
    }

    /// Seconds as `f64`. Whole seconds and the nanosecond remainder are converted separately, so
    /// the result is the correctly rounded value for any |t| below 2⁵³ s.
    #[must_use]
    pub fn as_secs_f64(self) -> f64 {
        let whole = self.0 / 1_000_000_000;
        let rem = self.0 % 1_000_000_000;
        whole as f64 + rem as f64 * 1e-9
    }

    /// The equivalent `hifitime` duration (exact).
    #[must_use]
    pub fn to_duration(self) -> Duration {
        Duration::from_total_nanoseconds(i128::from(self.0))
    }

    /// `self + other`, `None` on overflow.
    #[must_use]
    pub const fn checked_add(self, other: SimTime) -> Option<SimTime> {
        match self.0.checked_add(other.0) {
            Some(n) => Some(SimTime(n)),
            None => None,
        }
    }

    /// `self × k` (e.g. step number × step length), `None` on overflow.
    #[must_use]
    pub const fn checked_mul(self, k: i64) -> Option<SimTime> {
        match self.0.checked_mul(k) {
            Some(n) => Some(SimTime(n)),
            None => None,
        }
    }
}

/// The epoch at simulated time `t` after `start`, computed exactly (integer nanoseconds).
///
/// `t` is physical elapsed time, so the addition is done in TAI (hifitime adds a duration in the
/// epoch's own scale, which for a UTC epoch would skip inserted leap seconds); the result is
/// returned in the time scale of `start`.
#[must_use]
pub fn epoch_at(start: &Epoch, t: SimTime) -> Epoch {
    (start.to_time_scale(TimeScale::TAI) + t.to_duration()).to_time_scale(start.time_scale)
}

// ---------------------------------------------------------------------------------------------
// Calendar and Julian date
// ---------------------------------------------------------------------------------------------

/// `true` for Gregorian leap years.
#[must_use]
pub const fn is_leap_year(year: i32) -> bool {
    (year % 4 == 0 && year % 100 != 0) || year % 400 == 0
}

/// Days in `month` (1–12) of `year`; 0 for an invalid month.
#[must_use]
pub const fn days_in_month(year: i32, month: u32) -> u32 {
    match month {
        1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
        4 | 6 | 9 | 11 => 30,
        2 if is_leap_year(year) => 29,
        2 => 28,
        _ => 0,
    }
}

/// Days in `year` (365 or 366).
#[must_use]
pub const fn days_in_year(year: i32) -> u32 {
    if is_leap_year(year) { 366 } else { 365 }
}

/// Modified Julian date (JD − 2 400 000.5) of 0 h on a Gregorian calendar date.
///
/// Same contract as SOFA `iauCal2jd`: the Julian date is `MJD_OFFSET_DAYS + returned value`,
/// exactly. Uses the general Gregorian day count (own implementation: days since 1 March of a
/// shifted year, with the 4/100/400 rule), valid from −4799 onwards.
///
/// # Errors
/// [`TimeError::InvalidDate`] if the year is before −4799, the month outside 1–12 or the day
/// outside the month.
pub fn cal2jd(year: i32, month: u32, day: u32) -> Result<f64, TimeError> {
    let err = |reason| TimeError::InvalidDate {
        year,
        month,
        day,
        reason,
    };
    if year < -4799 {
        return Err(err("year must be -4799 or later"));
    }
    if !(1..=12).contains(&month) {
        return Err(err("month must be 1-12"));
    }
    if day < 1 || day > days_in_month(year, month) {
        return Err(err("day is outside the month"));
    }
    Ok(mjd_of_date(i64::from(year), i64::from(month), i64::from(day)) as f64)
}

/// Integer MJD of a (valid) Gregorian date. Counts from 1 March so that the leap day is last.
fn mjd_of_date(year: i64, month: i64, day: i64) -> i64 {
    // Shift the year so it starts in March; keep everything non-negative by adding 4800 years
    // (a multiple of the 400-year cycle).
    let (y, m) = if month <= 2 {
        (year + 4800 - 1, month + 9)
    } else {
        (year + 4800, month - 3)
    };
    // Days from 1 March to the first of month m (m = 0 for March), the 153-day five-month cycle.
    let day_of_shifted_year = (153 * m + 2) / 5 + day - 1;
    let days = 365 * y + y / 4 - y / 100 + y / 400 + day_of_shifted_year;
    // 1 March of shifted year 0 (= -4800-03-01) is JD 0.5 - 32044.0 - ... ; calibrated by
    // 1858-11-17 (MJD 0): the constant below makes that date 0.
    days - MJD_CONSTANT
}

/// Day count of 1858-11-17 in [`mjd_of_date`]'s internal scale (computed, not typed in).
const MJD_CONSTANT: i64 = {
    let y: i64 = 1858 + 4800;
    let m: i64 = 11 - 3;
    365 * y + y / 4 - y / 100 + y / 400 + (153 * m + 2) / 5 + 17 - 1
};

/// Thesis eq. 35 verbatim (Julian date of 0 h of a date, valid 1901–2099 only), kept for the test
/// that checks [`cal2jd`] against it.
#[cfg(test)]
fn jd_thesis_eq35(year: i32, month: u32, day: u32) -> f64 {
    let y = f64::from(year);
    let m = f64::from(month);
    1_721_013.5 + 367.0 * y - ((7.0 / 4.0) * (y + ((m + 9.0) / 12.0).trunc())).trunc()
        + (275.0 * m / 9.0).trunc()
        + f64::from(day)
}

/// Gregorian calendar date and fraction of day of a two-part Julian date (inverse of [`cal2jd`]).
///
/// Same contract as SOFA `iauJd2cal`: returns `(year, month, day, fraction_of_day)`, with the
/// two parts combined so that the fraction keeps full precision. Own implementation of the
/// inverse of the day count used in [`cal2jd`].
///
/// # Errors
/// [`TimeError::InvalidJulianDate`] if a part is not finite or the date is outside
/// −68 569.5 … 1e9 days (SOFA's lower limit).
pub fn jd2cal(jd1: f64, jd2: f64) -> Result<(i32, u32, u32, f64), TimeError> {
    let bad = TimeError::InvalidJulianDate { jd1, jd2 };
    if !jd1.is_finite() || !jd2.is_finite() {
        return Err(bad);
    }
    let total = jd1 + jd2;
    if !(-68_569.5..=1e9).contains(&total) {
        return Err(bad);
    }
    // Split each part into integer days and a fraction relative to 0 h (JD − 0.5), then carry.
    let (i1, f1) = split_day(jd1 - 0.5);
    let (i2, f2) = split_day(jd2);
    let mut days = i1 + i2;
    let mut frac = f1 + f2;
    // Two-sum style normalisation of the fraction into [0, 1).
    while frac >= 1.0 {
        frac -= 1.0;
        days += 1;
    }
    while frac < 0.0 {
        frac += 1.0;
        days -= 1;
    }
    // `days` is now the integer JD of 0 h minus 0.5, i.e. JD0 − 0.5 → MJD = days − 2 400 000.
    let mjd = days - 2_400_000;
    let (y, m, d) = date_of_mjd(mjd);
    let year = i32::try_from(y).map_err(|_| bad.clone())?;
    Ok((year, m as u32, d as u32, frac))
}

/// Floor split of `x` into an integer and a fraction in [0, 1).
fn split_day(x: f64) -> (i64, f64) {
    let i = x.floor();
    (i as i64, x - i)
}

/// Gregorian date of an integer MJD (inverse of [`mjd_of_date`]).
fn date_of_mjd(mjd: i64) -> (i64, i64, i64) {
    let days = mjd + MJD_CONSTANT;
    // Invert 365y + y/4 − y/100 + y/400 by 400-year eras (146 097 days).
    let era = days.div_euclid(146_097);
    let doe = days.rem_euclid(146_097); // day of era, 0..146096
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365; // year of era, 0..399
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100); // day of shifted year, 0..365
    let m = (5 * doy + 2) / 153; // 0 = March
    let d = doy - (153 * m + 2) / 5 + 1;
    let y = era * 400 + yoe - 4800;
    if m < 10 {
        (y, m + 3, d)
    } else {
        (y + 1, m - 9, d)
    }
}

/// Two-part Julian date (UTC-based; UT1 ≈ UTC is assumed where it is used as UT1).
///
/// `jd0_days` is the Julian date of the preceding 0 h (always ends in .5) and `day_fraction` the
/// fraction of the day since then, in \[0, 1) (up to 1.0000116 during a leap second).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JulianDate {
    /// Julian date of 0 h UTC of the current day \[days\].
    pub jd0_days: f64,
    /// Fraction of the UTC day elapsed since 0 h \[-\].
    pub day_fraction: f64,
}

impl JulianDate {
    /// Single-number Julian date (loses ~20 µs of resolution; prefer the parts).
    #[must_use]
    pub fn jd(&self) -> f64 {
        self.jd0_days + self.day_fraction
    }

    /// Days since J2000.0 (thesis eq. 36), computed from the parts without cancellation.
    #[must_use]
    pub fn days_since_j2000(&self) -> f64 {
        (self.jd0_days - JD_J2000) + self.day_fraction
    }

    /// Modified Julian date (JD − 2 400 000.5).
    #[must_use]
    pub fn mjd(&self) -> f64 {
        (self.jd0_days - MJD_OFFSET_DAYS) + self.day_fraction
    }
}

/// UTC Gregorian components of an epoch: (year, month, day, nanoseconds of day).
fn utc_parts(epoch: &Epoch) -> (i32, u32, u32, i64) {
    let (y, mo, d, h, mi, s, ns) = epoch.to_gregorian_utc();
    let ns_of_day =
        (i64::from(h) * 3600 + i64::from(mi) * 60 + i64::from(s)) * 1_000_000_000 + i64::from(ns);
    (y, u32::from(mo), u32::from(d), ns_of_day)
}

/// Two-part UTC Julian date of an epoch (thesis eq. 35 generalised to all Gregorian dates).
#[must_use]
pub fn julian_date(epoch: &Epoch) -> JulianDate {
    let (y, mo, d, ns_of_day) = utc_parts(epoch);
    // The components come from a valid epoch, so the date is valid; the integer day count is
    // used directly to avoid an error path that cannot occur.
    let mjd = mjd_of_date(i64::from(y), i64::from(mo), i64::from(d));
    JulianDate {
        jd0_days: mjd as f64 + MJD_OFFSET_DAYS,
        // ns_of_day < 8.64e13 < 2^53: exact in f64, one rounding in the division.
        day_fraction: ns_of_day as f64 / NANOSECONDS_PER_DAY as f64,
    }
}

/// UTC seconds elapsed since 0 h of the current day \[s\].
#[must_use]
pub fn ut_seconds_of_day(epoch: &Epoch) -> f64 {
    let (_, _, _, ns_of_day) = utc_parts(epoch);
    ns_of_day as f64 * 1e-9
}

/// Fractional day of year (thesis eq. 37): 1.0 at 1 January 0 h UTC, 1.5 at noon that day,
/// 365.99… (366.99… in leap years) at the end of the year.
#[must_use]
pub fn day_of_year(epoch: &Epoch) -> f64 {
    day_of_year_of(utc_parts(epoch))
}

/// [`day_of_year`] from the epoch's UTC parts (year, month, day, nanoseconds of the day).
fn day_of_year_of((y, mo, d, ns_of_day): (i32, u32, u32, i64)) -> f64 {
    let y64 = i64::from(y);
    let day_number = mjd_of_date(y64, i64::from(mo), i64::from(d)) - mjd_of_date(y64, 1, 1) + 1;
    day_number as f64 + ns_of_day as f64 / NANOSECONDS_PER_DAY as f64
}

/// Integer day of year, 1 on 1 January (as NRLMSISE-00's `doy`), and the UTC year.
#[must_use]
pub fn year_and_day_of_year(epoch: &Epoch) -> (i32, u32) {
    let (y, mo, d, _) = utc_parts(epoch);
    let y64 = i64::from(y);
    let day_number = mjd_of_date(y64, i64::from(mo), i64::from(d)) - mjd_of_date(y64, 1, 1) + 1;
    (y, day_number as u32)
}

/// Decimal year for the magnetic model: `year + (doy − 1) / days_in_year`, with the fractional
/// day of year of [`day_of_year`] (so 2025-01-01 0 h UTC is exactly 2025.0).
#[must_use]
pub fn decimal_year(epoch: &Epoch) -> f64 {
    // One calendar conversion for both the year and the day of year (it is the costly part).
    let parts = utc_parts(epoch);
    let y = parts.0;
    f64::from(y) + (day_of_year_of(parts) - 1.0) / f64::from(days_in_year(y))
}

// ---------------------------------------------------------------------------------------------
// Sidereal time
// ---------------------------------------------------------------------------------------------

/// IAU 1982 GMST polynomial coefficients (Aoki et al. 1982; thesis eq. 48 corrected) in seconds
/// of time, with T in Julian centuries of UT1 from J2000.0.
const GMST82_A_S: f64 = 24_110.548_41;
const GMST82_B_S: f64 = 8_640_184.812_866;
const GMST82_C_S: f64 = 0.093_104;
/// Cubic coefficient: −6.2e-6 s (the thesis prints −6.2e6).
const GMST82_D_S: f64 = -6.2e-6;

/// Greenwich mean sidereal time (IAU 1982) of a two-part UT1 Julian date, in \[0, 2π) rad.
///
/// The parts may be split any way (e.g. 2 400 000.5 + MJD, or 0 h + fraction). The polynomial
/// is thesis eq. 48 (corrected) evaluated at the instant; the UT1 day fraction enters through the
/// ratio of sidereal to solar day, 1 + B / (86 400 × 36 525) = 1.002 737 909 350 795, exactly the
/// factor printed in eq. 48.
#[must_use]
pub fn gmst82_rad(jd1_ut1: f64, jd2_ut1: f64) -> f64 {
    // Fraction of day since 0 h of each part (JD days start at noon, hence the 0.5 shifts), and the
    // whole days, kept apart so the large day number never swamps the fraction.
    let (d1, f1) = split_day(jd1_ut1 - 0.5);
    let (d2, f2) = split_day(jd2_ut1);
    let day_fraction = f1 + f2; // may exceed 1; the modulo below absorbs it
    // Julian centuries from J2000.0 to the instant. (d1 + d2) + 0.5 is JD of 0 h; the difference
    // to J2000 (a half-integer) is exact in f64.
    let days0 = (d1 + d2) as f64 + 0.5 - JD_J2000;
    let t = (days0 + day_fraction) / DAYS_PER_JULIAN_CENTURY;
    // Seconds of sidereal time. The B·T term is split into its 0 h part and its fraction part:
    // B·days0/36525 + B·frac/36525 = B·T, and B/36525 = 236.555…, so the fraction part plus
    // 86 400·frac is the eq. 48 term 1.002 737 909 350 795 × UT seconds.
    let b_per_day = GMST82_B_S / DAYS_PER_JULIAN_CENTURY;
    let sec_0h = (GMST82_A_S + b_per_day * days0).rem_euclid(SECONDS_PER_DAY);
    let sec_frac = (SECONDS_PER_DAY + b_per_day) * day_fraction;
    let sec_poly = (GMST82_C_S + GMST82_D_S * t) * t * t;
    let seconds = sec_0h + sec_frac + sec_poly;
    // eq. 49 (corrected): reduce to one day and convert; 86 400 s of sidereal time = 2π rad.
    (seconds.rem_euclid(SECONDS_PER_DAY) * (TAU / SECONDS_PER_DAY)).rem_euclid(TAU)
}

/// Greenwich mean sidereal time of an epoch \[rad, 0..2π\], assuming UT1 ≈ UTC (see module doc).
#[must_use]
pub fn gmst_rad(epoch: &Epoch) -> f64 {
    let jd = julian_date(epoch);
    gmst82_rad(jd.jd0_days, jd.day_fraction)
}

// ---------------------------------------------------------------------------------------------
// Parsing
// ---------------------------------------------------------------------------------------------

/// Parse an ISO 8601 / RFC 3339 UTC timestamp into an [`Epoch`].
///
/// Accepted: `YYYY-MM-DD`, optionally followed by `T` (or one space) and `HH:MM`, `HH:MM:SS` or
/// `HH:MM:SS.f…` (1–9 fraction digits), optionally followed by `Z`, a `±HH`, `±HH:MM` or `±HHMM`
/// offset, or ` UTC`. Without a zone the time is UTC. `23:59:60` is accepted only at a real leap
/// second.
///
/// # Errors
/// [`TimeError::Parse`] naming the field that is malformed or out of range.
pub fn parse_utc(input: &str) -> Result<Epoch, TimeError> {
    let fail = |reason: String| TimeError::Parse {
        input: input.to_owned(),
        reason,
    };
    let s = input.trim();
    if s.is_empty() {
        return Err(fail("empty string; expected YYYY-MM-DDTHH:MM:SSZ".into()));
    }
    let mut cur = Cursor { s, pos: 0 };

    let sign = if cur.eat('-') { -1 } else { 1 };
    let year = cur
        .digits("year", 4, 4)
        .map_err(&fail)
        .map(|v| sign * v as i32)?;
    cur.expect('-', "'-' after the year").map_err(&fail)?;
    let month = cur.digits("month", 2, 2).map_err(&fail)? as u32;
    cur.expect('-', "'-' after the month").map_err(&fail)?;
    let day = cur.digits("day", 2, 2).map_err(&fail)? as u32;
    if !(1..=12).contains(&month) {
        return Err(fail(format!("month must be 01-12, got {month:02}")));
    }
    let dim = days_in_month(year, month);
    if day < 1 || day > dim {
        return Err(fail(format!(
            "day must be 01-{dim:02} for {year:04}-{month:02}, got {day:02}"
        )));
    }

    let (mut hour, mut minute, mut second, mut nanos) = (0u32, 0u32, 0u32, 0u32);
    if cur.eat('T') || cur.eat('t') || cur.eat(' ') {
        hour = cur.digits("hour", 2, 2).map_err(&fail)? as u32;
        cur.expect(':', "':' after the hour").map_err(&fail)?;
        minute = cur.digits("minute", 2, 2).map_err(&fail)? as u32;
        if cur.eat(':') {
            second = cur.digits("second", 2, 2).map_err(&fail)? as u32;
            if cur.eat('.') || cur.eat(',') {
                let start = cur.pos;
                let frac = cur.digits("fraction of second", 1, 9).map_err(&fail)?;
                let n_digits = (cur.pos - start) as u32;
                nanos = frac as u32 * 10u32.pow(9 - n_digits);
            }
        }
        if hour > 23 {
            return Err(fail(format!("hour must be 00-23, got {hour:02}")));
        }
        if minute > 59 {
            return Err(fail(format!("minute must be 00-59, got {minute:02}")));
        }
        if second > 60 {
            return Err(fail(format!(
                "second must be 00-59 (60 at a leap second), got {second:02}"
            )));
        }
    }

    // Zone designator.
    let mut offset_minutes: i64 = 0;
    if cur.eat('Z') || cur.eat('z') {
    } else if cur.rest().trim() == "UTC" {
        cur.pos = s.len();
    } else if let Some(c) = cur.peek().filter(|c| *c == '+' || *c == '-') {
        cur.pos += 1;
        let oh = cur.digits("offset hours", 2, 2).map_err(&fail)?;
        let _ = cur.eat(':');
        let om = if cur.at_end() {
            0
        } else {
            cur.digits("offset minutes", 2, 2).map_err(&fail)?
        };
        if oh > 23 || om > 59 {
            return Err(fail(format!(
                "UTC offset must be within ±23:59, got {c}{oh:02}:{om:02}"
            )));
        }
        let mag = oh * 60 + om;
        offset_minutes = if c == '+' { mag } else { -mag };
    }
    if !cur.at_end() {
        return Err(fail(format!(
            "unexpected text {:?}; expected end of string, 'Z', '±HH:MM' or ' UTC'",
            cur.rest()
        )));
    }

    // Validated above, so the narrowing casts cannot truncate.
    let epoch = Epoch::maybe_from_gregorian_utc(
        year,
        month as u8,
        day as u8,
        hour as u8,
        minute as u8,
        second as u8,
        nanos,
    )
    .map_err(|e| {
        if second == 60 {
            fail(format!(
                "second 60 is only valid during an inserted leap second ({e})"
            ))
        } else {
            fail(format!("date outside the range hifitime supports ({e})"))
        }
    })?;
    // Local time = UTC + offset, so UTC = local − offset.
    Ok(epoch - Duration::from_total_nanoseconds(i128::from(offset_minutes) * 60_000_000_000))
}

/// Minimal cursor over an ASCII timestamp.
struct Cursor<'a> {
    s: &'a str,
    pos: usize,
}

impl Cursor<'_> {
    fn peek(&self) -> Option<char> {
        self.s[self.pos..].chars().next()
    }
    fn rest(&self) -> &str {
        &self.s[self.pos..]
    }
    fn at_end(&self) -> bool {
        self.pos >= self.s.len()
    }
    fn eat(&mut self, c: char) -> bool {
        if self.peek() == Some(c) {
            self.pos += c.len_utf8();
            true
        } else {
            false
        }
    }
    fn expect(&mut self, c: char, what: &str) -> Result<(), String> {
        if self.eat(c) {
            Ok(())
        } else {
            Err(format!(
                "expected {what} at position {}, found {:?}",
                self.pos,
                self.peek()
                    .map_or_else(|| "end of string".to_owned(), |c| c.to_string())
            ))
        }
    }
    /// Reads between `min` and `max` ASCII digits as a number.
    fn digits(&mut self, field: &str, min: usize, max: usize) -> Result<i64, String> {
        let bytes = self.s.as_bytes();
        let start = self.pos;
        let mut end = start;
        while end < bytes.len() && end - start < max && bytes[end].is_ascii_digit() {
            end += 1;
        }
        let n = end - start;
        if n < min {
            let want = if min == max {
                format!("{min} digits")
            } else {
                format!("{min}-{max} digits")
            };
            return Err(format!(
                "{field}: expected {want} at position {start}, found {:?}",
                &self.s[start..]
            ));
        }
        self.pos = end;
        let mut v: i64 = 0;
        for b in &bytes[start..end] {
            v = v * 10 + i64::from(b - b'0');
        }
        Ok(v)
    }
}

#[cfg(test)]
// Reference literals are kept exactly as published (SOFA prints more digits than f64 holds).
#[allow(clippy::excessive_precision)]
mod tests {
    use super::*;

    // SOFA / ERFA published test values, copied from
    // /work/shared/refs/sofa_erfa_published_test_values.csv (the literals of SOFA's t_sofa_c.c;
    // reproduced there with pyerfa 2.0.1.5).

    /// SOFA t_gmst82: iauGmst82(2400000.5, 53736.0) = 1.754174981860675096 rad, tolerance 1e-12.
    const SOFA_GMST82_RAD: f64 = 1.754_174_981_860_675_096;
    /// SOFA's own tolerance for t_gmst82 \[rad\].
    const SOFA_GMST82_TOL_RAD: f64 = 1e-12;

    #[test]
    fn gmst82_matches_sofa() {
        let g = gmst82_rad(2_400_000.5, 53_736.0);
        let err = (g - SOFA_GMST82_RAD).abs();
        eprintln!("gmst82 error vs SOFA: {err:e} rad");
        assert!(err < SOFA_GMST82_TOL_RAD, "gmst82 error {err:e} rad");
        // The same instant split differently (0 h + fraction, and as one number) gives the same
        // angle, and so does the Epoch path (2006-01-01 00:00 UTC, UT1 ≈ UTC).
        let g2 = gmst82_rad(2_453_736.5, 0.0);
        assert!((g2 - SOFA_GMST82_RAD).abs() < SOFA_GMST82_TOL_RAD);
        let e = Epoch::from_gregorian_utc_at_midnight(2006, 1, 1);
        assert!((gmst_rad(&e) - SOFA_GMST82_RAD).abs() < SOFA_GMST82_TOL_RAD);
    }

    /// pyerfa 2.0.1.5 `erfa.gmst82(d1, d2)` at non-midnight instants and odd day splits
    /// (SOFA publishes only the 0 h case). Generated with CPython 3.11.7:
    /// `for d1, d2 in cases: print(d1, d2, erfa.gmst82(d1, d2))`.
    const PYERFA_GMST82: &[(f64, f64, f64)] = &[
        (2400000.5, 58562.5, 6.243633516018683),
        (2451545.0, 0.0, 4.894961212823059),
        (2400000.5, 60000.123456789, 3.4761386508828807),
        (2458563.0, 0.25, 1.5355452336031234),
        (2400000.5, 47000.987654321, 5.196110520865176),
        (2469807.5, 0.7654321, 0.29942422367991384),
    ];

    #[test]
    fn gmst82_matches_pyerfa_at_fractional_days() {
        let mut worst = 0.0f64;
        for &(d1, d2, want) in PYERFA_GMST82 {
            let got = gmst82_rad(d1, d2);
            let err = (got - want + core::f64::consts::PI).rem_euclid(TAU) - core::f64::consts::PI;
            worst = worst.max(err.abs());
            assert!(err.abs() < SOFA_GMST82_TOL_RAD, "{d1} + {d2}: {err:e}");
            // Swapping the parts must not matter.
            let swapped = gmst82_rad(d2, d1);
            assert!((swapped - got).abs() < SOFA_GMST82_TOL_RAD);
        }
        eprintln!("gmst82 worst error vs pyerfa: {worst:e} rad");
    }

    /// The thesis form of eq. 48 (T0 at 0 h for the T² and T³ terms, 1.002 737 909 350 795 × UT
    /// seconds) and this implementation agree to 3e-11 rad (the T0-vs-T difference in the small
    /// terms), and the GMST rate equals the WGS 84 Earth rotation rate.
    #[test]
    fn gmst_agrees_with_thesis_form_and_earth_rate() {
        // The forms differ by C (T² − T0²) ≈ 2 C T ΔT seconds (ΔT ≤ 1/36525 century), bounded
        // per case below, plus 1e-12 rad of rounding.
        for &(y, mo, d, h, mi, s) in &[
            (2019, 3, 20, 12, 0, 0),
            (2006, 1, 1, 17, 33, 21),
            (2029, 12, 31, 23, 59, 59),
        ] {
            let e = Epoch::from_gregorian_utc(y, mo, d, h, mi, s, 0);
            let jd0 = julian_date(&Epoch::from_gregorian_utc_at_midnight(y, mo, d)).jd0_days;
            let t0 = (jd0 - JD_J2000) / DAYS_PER_JULIAN_CENTURY;
            let ut_s = f64::from(h) * 3600.0 + f64::from(mi) * 60.0 + f64::from(s);
            let thesis_s = 24_110.548_41 + 8_640_184.812_866 * t0 + 0.093_104 * t0 * t0
                - 6.2e-6 * t0 * t0 * t0
                + 1.002_737_909_350_795 * ut_s;
            let thesis_rad = (thesis_s.rem_euclid(86_400.0) / 240.0).to_radians();
            let ours = gmst_rad(&e);
            let diff =
                (ours - thesis_rad + core::f64::consts::PI).rem_euclid(TAU) - core::f64::consts::PI;
            let t = julian_date(&e).days_since_j2000() / DAYS_PER_JULIAN_CENTURY;
            let bound_rad =
                (2.0 * 0.093_104 * t.abs() * (ut_s / 86_400.0 / DAYS_PER_JULIAN_CENTURY))
                    * (TAU / 86_400.0)
                    + 1e-12;
            assert!(
                diff.abs() < bound_rad,
                "{y}-{mo}-{d}: {diff:e} vs bound {bound_rad:e}"
            );
        }
        // Rate over 1000 s vs ω_E: WGS 84 rounds the rate to 7.292115e-5 rad/s; the IAU 1982
        // GMST rate is 7.2921158553e-5 rad/s, 1.17e-7 relative higher.
        const RATE_REL_TOL: f64 = 2e-7;
        let e0 = Epoch::from_gregorian_utc_hms(2019, 3, 20, 12, 0, 0);
        let e1 = epoch_at(&e0, SimTime::from_secs(1000).unwrap());
        let rate = (gmst_rad(&e1) - gmst_rad(&e0)).rem_euclid(TAU) / 1000.0;
        let rel = (rate / crate::constants::OMEGA_EARTH_RAD_S - 1.0).abs();
        assert!(rel < RATE_REL_TOL, "GMST rate {rate} rel {rel:e}");
    }

    /// SOFA t_cal2jd: iauCal2jd(2003, 6, 1) → djm0 = 2400000.5, djm = 52791.0 (exact).
    #[test]
    fn cal2jd_matches_sofa_exactly() {
        let mjd = cal2jd(2003, 6, 1).unwrap();
        assert_eq!(mjd, 52_791.0);
        assert_eq!(MJD_OFFSET_DAYS, 2_400_000.5);
        // MJD 0 is 1858-11-17 by definition; J2000 is 2000-01-01 12h = MJD 51544.5.
        assert_eq!(cal2jd(1858, 11, 17).unwrap(), 0.0);
        assert_eq!(
            cal2jd(2000, 1, 1).unwrap() + 0.5 + MJD_OFFSET_DAYS,
            JD_J2000
        );
    }

    #[test]
    fn cal2jd_rejects_invalid_dates() {
        assert!(matches!(
            cal2jd(2019, 2, 29),
            Err(TimeError::InvalidDate { day: 29, .. })
        ));
        assert!(cal2jd(2020, 2, 29).is_ok());
        assert!(cal2jd(2019, 13, 1).is_err());
        assert!(cal2jd(2019, 0, 1).is_err());
        assert!(cal2jd(-4800, 1, 1).is_err());
        // Century rule: 1900 is not a leap year, 2000 is.
        assert!(cal2jd(1900, 2, 29).is_err());
        assert!(cal2jd(2000, 2, 29).is_ok());
    }

    /// eq. 35 (valid 1901–2099) and the general day count agree on every day of that range,
    /// and consecutive days differ by exactly one.
    #[test]
    fn cal2jd_agrees_with_thesis_eq35_1901_2099() {
        let mut prev = None;
        for year in 1901..=2099 {
            for month in 1..=12 {
                for day in 1..=days_in_month(year, month) {
                    let ours = cal2jd(year, month, day).unwrap() + MJD_OFFSET_DAYS;
                    assert_eq!(
                        ours,
                        jd_thesis_eq35(year, month, day),
                        "{year}-{month}-{day}"
                    );
                    if let Some(p) = prev {
                        assert_eq!(ours - p, 1.0);
                    }
                    prev = Some(ours);
                }
            }
        }
    }

    /// SOFA t_jd2cal: iauJd2cal(2400000.5, 50123.9999) → 1996-02-10, fd = 0.9999 (tol 1e-7).
    #[test]
    fn jd2cal_matches_sofa() {
        const SOFA_JD2CAL_FD_TOL: f64 = 1e-7;
        let (y, m, d, fd) = jd2cal(2_400_000.5, 50_123.999_9).unwrap();
        assert_eq!((y, m, d), (1996, 2, 10));
        assert!((fd - 0.9999).abs() < SOFA_JD2CAL_FD_TOL, "fd {fd}");
        // Round trip over a wide range of dates, including both sides of century years.
        for &(y, m, d) in &[
            (-4799, 3, 1),
            (1600, 2, 29),
            (1900, 3, 1),
            (2000, 2, 29),
            (2099, 12, 31),
        ] {
            let mjd = cal2jd(y, m, d).unwrap();
            assert_eq!(
                jd2cal(MJD_OFFSET_DAYS, mjd + 0.25).unwrap(),
                (y, m, d, 0.25)
            );
        }
        assert!(jd2cal(f64::NAN, 0.0).is_err());
        assert!(jd2cal(-1e6, 0.0).is_err());
    }

    #[test]
    fn julian_date_two_part_and_j2000() {
        // J2000.0 is 2000-01-01 12:00 TT = 11:58:55.816 UTC; at 12:00 UTC the UTC JD is 2451545.0.
        let e = Epoch::from_gregorian_utc_hms(2000, 1, 1, 12, 0, 0);
        let jd = julian_date(&e);
        assert_eq!(jd.jd0_days, 2_451_544.5);
        assert_eq!(jd.day_fraction, 0.5);
        assert_eq!(jd.days_since_j2000(), 0.0);
        // A nanosecond-resolution time survives in the fraction (one rounding of ns / 8.64e13).
        let e = Epoch::from_gregorian_utc(2019, 3, 20, 6, 0, 0, 1);
        let jd = julian_date(&e);
        assert_eq!(jd.jd0_days, cal2jd(2019, 3, 20).unwrap() + MJD_OFFSET_DAYS);
        assert_eq!(jd.day_fraction, (6.0 * 3600e9 + 1.0) / 8.64e13);
    }

    #[test]
    fn day_of_year_ut_seconds_and_decimal_year() {
        let e = Epoch::from_gregorian_utc_at_midnight(2019, 1, 1);
        assert_eq!(day_of_year(&e), 1.0);
        assert_eq!(decimal_year(&e), 2019.0);
        let e = Epoch::from_gregorian_utc_hms(2019, 1, 1, 12, 0, 0);
        assert_eq!(day_of_year(&e), 1.5);
        assert_eq!(ut_seconds_of_day(&e), 43_200.0);
        // 2019-03-20 is day 31 + 28 + 20 = 79 of a common year.
        let e = Epoch::from_gregorian_utc_hms(2019, 3, 20, 18, 0, 0);
        assert_eq!(day_of_year(&e), 79.75);
        assert_eq!(year_and_day_of_year(&e), (2019, 79));
        // 2020 is a leap year: 31 December is day 366 and mid-year is 2020 + 182/366.
        let e = Epoch::from_gregorian_utc_at_midnight(2020, 12, 31);
        assert_eq!(year_and_day_of_year(&e), (2020, 366));
        let e = Epoch::from_gregorian_utc_at_midnight(2020, 7, 1);
        assert_eq!(decimal_year(&e), 2020.0 + 182.0 / 366.0);
        // eq. 37 literally: DOY = JD − JD(31 Dec of previous year, 0 h).
        let e = Epoch::from_gregorian_utc(2021, 11, 5, 7, 30, 0, 0);
        let eq37 = julian_date(&e).jd() - (cal2jd(2020, 12, 31).unwrap() + MJD_OFFSET_DAYS);
        assert!((day_of_year(&e) - eq37).abs() < 1e-9);
    }

    #[test]
    fn sim_time_is_exact_and_rejects_non_finite() {
        assert!(matches!(
            SimTime::from_secs_f64(f64::NAN),
            Err(TimeError::NonFiniteSeconds { .. })
        ));
        assert!(SimTime::from_secs_f64(f64::INFINITY).is_err());
        assert!(matches!(
            SimTime::from_secs_f64(1e10),
            Err(TimeError::SimTimeOutOfRange { .. })
        ));
        assert_eq!(SimTime::from_secs_f64(0.1).unwrap().as_nanos(), 100_000_000);
        assert_eq!(
            SimTime::from_secs_f64(-1.5).unwrap().as_nanos(),
            -1_500_000_000
        );
        assert_eq!(SimTime::from_secs(i64::MAX), None);
        // 36 h in 0.1 s steps: k × dt is exact, and the epoch at it equals start + 36 h exactly.
        let dt = SimTime::from_secs_f64(0.1).unwrap();
        let t = dt.checked_mul(1_296_000).unwrap();
        assert_eq!(t, SimTime::from_secs(129_600).unwrap());
        assert_eq!(t.as_secs_f64(), 129_600.0);
        let start = Epoch::from_gregorian_utc_hms(2019, 3, 20, 12, 0, 0);
        assert_eq!(
            epoch_at(&start, t),
            Epoch::from_gregorian_utc_hms(2019, 3, 22, 0, 0, 0)
        );
        assert_eq!(
            SimTime::from_nanos(1_234_567_890_123).as_secs_f64(),
            1_234.567_890_123
        );
    }

    /// Epochs across a leap second: UTC 2016-12-31 23:59:59 + 2 s of elapsed time is
    /// 2017-01-01 00:00:00 UTC (the inserted 23:59:60 takes one second).
    #[test]
    fn epoch_at_counts_elapsed_seconds_across_leap_second() {
        let start = Epoch::from_gregorian_utc_hms(2016, 12, 31, 23, 59, 59);
        let e = epoch_at(&start, SimTime::from_secs(2).unwrap());
        assert_eq!(e, Epoch::from_gregorian_utc_at_midnight(2017, 1, 1));
    }

    #[test]
    fn parse_utc_accepts_iso_forms() {
        let want = Epoch::from_gregorian_utc_hms(2019, 3, 20, 12, 0, 0);
        for s in [
            "2019-03-20T12:00:00Z",
            "2019-03-20T12:00:00",
            "2019-03-20 12:00:00 UTC",
            "2019-03-20T12:00Z",
            "2019-03-20T14:00:00+02:00",
            "2019-03-20T07:00:00-0500",
            "2019-03-20T13:00:00+01",
            "  2019-03-20t12:00:00.000z ",
        ] {
            assert_eq!(parse_utc(s).unwrap(), want, "{s}");
        }
        assert_eq!(
            parse_utc("2019-03-20").unwrap(),
            Epoch::from_gregorian_utc_at_midnight(2019, 3, 20)
        );
        assert_eq!(
            parse_utc("2019-03-20T12:00:00.123456789Z").unwrap(),
            Epoch::from_gregorian_utc(2019, 3, 20, 12, 0, 0, 123_456_789)
        );
        assert_eq!(
            parse_utc("2019-03-20T12:00:00.5Z").unwrap(),
            Epoch::from_gregorian_utc(2019, 3, 20, 12, 0, 0, 500_000_000)
        );
        // A real leap second is accepted.
        assert!(parse_utc("2016-12-31T23:59:60Z").is_ok());
    }

    #[test]
    fn parse_utc_errors_name_the_field() {
        let reason = |s: &str| match parse_utc(s) {
            Err(TimeError::Parse { reason, .. }) => reason,
            other => panic!("{s}: expected a parse error, got {other:?}"),
        };
        assert!(reason("").contains("empty"));
        assert!(reason("2019-13-01").contains("month"));
        assert!(reason("2019-02-29").contains("day"));
        assert!(reason("2019-03-20T25:00:00Z").contains("hour"));
        assert!(reason("2019-03-20T12:61:00Z").contains("minute"));
        assert!(reason("2019-03-20T12:00:61Z").contains("second"));
        assert!(reason("2019-03-20T23:59:60Z").contains("leap second"));
        assert!(reason("2019-3-20").contains("month"));
        assert!(reason("20190320").contains("'-'"));
        assert!(reason("2019-03-20T12:00:00 TAI").contains("unexpected text"));
        assert!(reason("2019-03-20T12:00:00.Z").contains("fraction"));
        assert!(reason("2019-03-20T12:00:00+25:00").contains("offset"));
        // The error message carries the input.
        let msg = parse_utc("2019-13-01").unwrap_err().to_string();
        assert!(msg.contains("2019-13-01") && msg.contains("month"), "{msg}");
    }
}
