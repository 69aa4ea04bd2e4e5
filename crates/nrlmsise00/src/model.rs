//! The NRLMSISE-00 algorithm, ported from the public-domain C release of D. Brodowski
//! (`nrlmsise-00.c`, release 20041227), itself a port of the FORTRAN model of Picone, Hedin and
//! Drob (NRL).
//!
//! The port keeps the reference's structure, names and floating-point evaluation order
//! (`pow(x, 2.0)` stays `powf(2.0)`, sums stay in the same order) so that results match the C code
//! to rounding. What changes:
//!
//! - The C globals (`gsurf`, `re`, `dm28`, the `meso_*` node arrays, `plg`, the `*tloc` terms,
//!   `dfa`, `apdf`, `apt`) live in a [`Context`] created for one evaluation, so the model is a pure
//!   function and thread-safe. The evaluation order of `globe7`/`glob7s` is preserved because
//!   `apdf` and `apt[0]` carry over from one `globe7` call to the next `glob7s` call exactly as in C.
//! - The C code writes two coefficients in place: `p[24] = 1e-4` when `p[24] < 1e-4` (in `globe7`)
//!   and `p[99] = 2` when `p[99] == 0` (in `glob7s`). Here the clamp is applied to a local copy, and
//!   the tables are checked by a unit test to hold `p[99] == 2` already.
//! - Output is always CGS internally (switch 0 = 0); the public API converts to SI once.
//! - The diagnostic `printf`s of `dnet` and `splint` are dropped; their fall-back values are kept.
//! - `spline` uses a stack buffer instead of `malloc`.
//! - The terms of each `globe7`/`glob7s` coefficient row that depend only on the day of year,
//!   F10.7, F10.7A, daily Ap and the switches (the `cd*` day-of-year cosines, `t[0]`, `f1`, `f2`,
//!   `apdf`, the day factors of `glob7s`' longitudinal term) are computed by the same
//!   expressions in a [`DayCache`] that [`crate::Evaluator`] keeps between calls; `cos`/`sin` of
//!   the longitude are computed once per evaluation instead of once per row. Same operations in
//!   the same order: the same bits.

use crate::coefficients::{PAVGM, PD, PDL, PDM, PMA, PS, PT, PTL, PTM};

/// Model input in the reference's own units (km, degrees, hours, solar flux units).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ModelInput {
    pub doy: f64,
    pub sec: f64,
    pub alt: f64,
    pub g_lat: f64,
    pub g_long: f64,
    pub lst: f64,
    pub f107a: f64,
    pub f107: f64,
    pub ap: f64,
    pub ap_a: [f64; 7],
}

/// `sw` and `swc` of the C `nrlmsise_flags`, as set by `tselec`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Flags {
    pub sw: [f64; 24],
    pub swc: [f64; 24],
}

impl Flags {
    /// Port of `tselec`: switch value 1 turns a main effect on, >0 turns cross terms on; switch 9
    /// is copied as is (−1 selects the 3-hour Ap history).
    pub(crate) fn from_switches(switches: &[i32; 24]) -> Self {
        let mut sw = [0.0; 24];
        let mut swc = [0.0; 24];
        for i in 0..24 {
            if i != 9 {
                sw[i] = if switches[i] == 1 { 1.0 } else { 0.0 };
                swc[i] = if switches[i] > 0 { 1.0 } else { 0.0 };
            } else {
                sw[i] = f64::from(switches[i]);
                swc[i] = f64::from(switches[i]);
            }
        }
        Self { sw, swc }
    }
}

/// Output of `gtd7` in CGS: `d` = He, O, N2, O2, Ar number densities (cm⁻³), total mass density
/// without anomalous oxygen (g cm⁻³), H, N, anomalous O (cm⁻³); `t` = exospheric temperature and
/// temperature at altitude (K).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct RawOutput {
    pub d: [f64; 9],
    pub t: [f64; 2],
}

/// Atomic mass unit used by the model for total mass density, in g (the reference's `1.66E-24`).
pub(crate) const AMU_MODEL_G: f64 = 1.66e-24;

/// Total mass density in g cm⁻³ as `gtd7d` computes it: `gtd7`'s sum plus anomalous oxygen.
pub(crate) fn gtd7d_mass_density(d: &[f64; 9]) -> f64 {
    AMU_MODEL_G
        * (4.0 * d[0]
            + 16.0 * d[1]
            + 28.0 * d[2]
            + 32.0 * d[3]
            + 40.0 * d[4]
            + d[6]
            + 14.0 * d[7]
            + 16.0 * d[8])
}

// Constants of the reference, kept with its (rounded) values on purpose: the published outputs
// were computed with them.
/// Degrees to radians as the reference rounds it.
const DGTR: f64 = 1.74533e-2;
/// Day of year to radians (2π/365).
const DR: f64 = 1.72142e-2;
/// Hours to radians (2π/24, rounded).
const HR: f64 = 0.2618;
/// UT seconds to radians (2π/86400, rounded).
const SR: f64 = 7.2722e-5;
/// Gas constant in the reference's units.
const RGAS: f64 = 831.4;

/// A coefficient row of `globe7`, as `gts7` passes them.
#[derive(Debug, Clone, Copy)]
enum Globe7Row {
    Pt,
    Ps,
    Pd(usize),
}

impl Globe7Row {
    fn coeffs(self) -> &'static [f64; 150] {
        match self {
            Self::Pt => &PT,
            Self::Ps => &PS,
            Self::Pd(i) => &PD[i],
        }
    }

    /// Slot in [`DayCache::globe7`].
    fn slot(self) -> usize {
        match self {
            Self::Pt => 0,
            Self::Ps => 1,
            Self::Pd(i) => 2 + i,
        }
    }
}

/// A coefficient row of `glob7s`.
#[derive(Debug, Clone, Copy)]
enum Glob7sRow {
    Ptl(usize),
    Pma(usize),
}

impl Glob7sRow {
    fn coeffs(self) -> &'static [f64; 100] {
        match self {
            Self::Ptl(i) => &PTL[i],
            Self::Pma(i) => &PMA[i],
        }
    }

    /// Slot in [`DayCache::glob7s`].
    fn slot(self) -> usize {
        match self {
            Self::Ptl(i) => i,
            Self::Pma(i) => PTL.len() + i,
        }
    }
}

/// The terms of one `globe7` row that depend only on the day of year, F10.7, F10.7A, daily Ap
/// and the switches: computed by the reference's own expressions, so a kept value has the bits
/// a fresh one would have.
#[derive(Debug, Clone, Copy)]
struct Globe7Day {
    cd32: f64,
    cd18: f64,
    cd14: f64,
    cd39: f64,
    /// `t[0]`, the F10.7 effect.
    t0: f64,
    f1: f64,
    f2: f64,
    /// The daily-Ap function (unused, 0, under switch 9 = −1).
    apdf: f64,
}

impl Globe7Day {
    fn new(p: &[f64; 150], input: &ModelInput, flags: &Flags) -> Self {
        let swc = &flags.swc;
        let df = input.f107 - input.f107a;
        let dfa = input.f107a - 150.0;
        let apdf = if flags.sw[9] == -1.0 {
            0.0
        } else {
            let apd = input.ap - 4.0;
            let mut p44 = p[43];
            let p45 = p[44];
            if p44 < 0.0 {
                p44 = 1.0e-5;
            }
            apd + (p45 - 1.0) * (apd + ((-p44 * apd).exp() - 1.0) / p44)
        };
        Self {
            cd32: (DR * (input.doy - p[31])).cos(),
            cd18: (2.0 * DR * (input.doy - p[17])).cos(),
            cd14: (DR * (input.doy - p[13])).cos(),
            cd39: (2.0 * DR * (input.doy - p[38])).cos(),
            t0: p[19] * df * (1.0 + p[59] * dfa)
                + p[20] * df * df
                + p[21] * dfa
                + p[29] * dfa.powf(2.0),
            f1: 1.0 + (p[47] * dfa + p[19] * df + p[20] * df * df) * swc[1],
            f2: 1.0 + (p[49] * dfa + p[19] * df + p[20] * df * df) * swc[1],
            apdf,
        }
    }
}

/// The day's terms of one `glob7s` row (see [`Globe7Day`]).
#[derive(Debug, Clone, Copy)]
struct Glob7sDay {
    cd32: f64,
    cd18: f64,
    cd14: f64,
    cd39: f64,
    /// The day-of-year factors of the longitudinal term `t[10]`: `1 + plg[0][1]·ab + c + d`.
    lon_doy_ab: f64,
    lon_doy_c: f64,
    lon_doy_d: f64,
}

impl Glob7sDay {
    fn new(p: &[f64; 100], input: &ModelInput, flags: &Flags) -> Self {
        let (sw, swc) = (&flags.sw, &flags.swc);
        // Read only by the longitudinal term, under switches 10 and 11.
        let (lon_doy_ab, lon_doy_c, lon_doy_d) = if sw[10] == 0.0 || sw[11] == 0.0 {
            (0.0, 0.0, 0.0)
        } else {
            (
                p[80] * swc[5] * (DR * (input.doy - p[81])).cos()
                    + p[85] * swc[6] * (2.0 * DR * (input.doy - p[86])).cos(),
                p[83] * swc[3] * (DR * (input.doy - p[84])).cos(),
                p[87] * swc[4] * (2.0 * DR * (input.doy - p[88])).cos(),
            )
        };
        Self {
            cd32: (DR * (input.doy - p[31])).cos(),
            cd18: (2.0 * DR * (input.doy - p[17])).cos(),
            cd14: (DR * (input.doy - p[13])).cos(),
            cd39: (2.0 * DR * (input.doy - p[38])).cos(),
            lon_doy_ab,
            lon_doy_c,
            lon_doy_d,
        }
    }
}

/// What the day's terms were computed for: day of year, F10.7, F10.7A, daily Ap (as bits)
/// and the switches.
#[derive(Debug, Clone, Copy, PartialEq)]
struct DayKey {
    bits: [u64; 4],
    sw: [u64; 24],
    swc: [u64; 24],
}

impl DayKey {
    fn of(input: &ModelInput, flags: &Flags) -> Self {
        Self {
            bits: [input.doy, input.f107, input.f107a, input.ap].map(f64::to_bits),
            sw: flags.sw.map(f64::to_bits),
            swc: flags.swc.map(f64::to_bits),
        }
    }
}

/// The terms of the `globe7`/`glob7s` rows that change once a day (day of year, F10.7, Ap),
/// filled row by row on first use and kept until the day, the solar and magnetic indices or the
/// switches change. Along an orbit they are the same for ≈ 86 400 consecutive evaluations.
#[derive(Debug, Clone, Default)]
pub(crate) struct DayCache {
    key: Option<DayKey>,
    globe7: [Option<Globe7Day>; 11],
    glob7s: [Option<Glob7sDay>; 14],
}

impl DayCache {
    /// Forgets the kept terms unless they were computed for `input`'s day, indices and `flags`.
    fn prepare(&mut self, input: &ModelInput, flags: &Flags) {
        let key = DayKey::of(input, flags);
        if self.key != Some(key) {
            *self = Self {
                key: Some(key),
                ..Self::default()
            };
        }
    }

    fn globe7(&mut self, row: Globe7Row, input: &ModelInput, flags: &Flags) -> Globe7Day {
        *self.globe7[row.slot()].get_or_insert_with(|| Globe7Day::new(row.coeffs(), input, flags))
    }

    fn glob7s(&mut self, row: Glob7sRow, input: &ModelInput, flags: &Flags) -> Glob7sDay {
        *self.glob7s[row.slot()].get_or_insert_with(|| Glob7sDay::new(row.coeffs(), input, flags))
    }
}

/// Per-evaluation state: the globals of the C code, and the day's terms kept between
/// evaluations.
struct Context<'a> {
    day: &'a mut DayCache,
    gsurf: f64,
    re: f64,
    dm28: f64,
    meso_tn1: [f64; 5],
    meso_tn2: [f64; 4],
    meso_tn3: [f64; 5],
    meso_tgn1: [f64; 2],
    meso_tgn2: [f64; 2],
    meso_tgn3: [f64; 2],
    dfa: f64,
    plg: [[f64; 9]; 4],
    ctloc: f64,
    stloc: f64,
    c2tloc: f64,
    s2tloc: f64,
    s3tloc: f64,
    c3tloc: f64,
    apdf: f64,
    apt: [f64; 4],
    /// `cos(DGTR g_long)` and `sin(DGTR g_long)`: the same in every `globe7`/`glob7s` call.
    cos_lon: f64,
    sin_lon: f64,
}

impl<'a> Context<'a> {
    fn new(day: &'a mut DayCache) -> Self {
        Self {
            day,
            gsurf: 0.0,
            re: 0.0,
            dm28: 0.0,
            meso_tn1: [0.0; 5],
            meso_tn2: [0.0; 4],
            meso_tn3: [0.0; 5],
            meso_tgn1: [0.0; 2],
            meso_tgn2: [0.0; 2],
            meso_tgn3: [0.0; 2],
            dfa: 0.0,
            plg: [[0.0; 9]; 4],
            ctloc: 0.0,
            stloc: 0.0,
            c2tloc: 0.0,
            s2tloc: 0.0,
            s3tloc: 0.0,
            c3tloc: 0.0,
            apdf: 0.0,
            apt: [0.0; 4],
            cos_lon: 0.0,
            sin_lon: 0.0,
        }
    }

    /// Port of `glatf`: latitude variation of surface gravity (cm s⁻²) and effective Earth radius
    /// (km).
    fn glatf(&mut self, lat: f64) {
        let c2 = (2.0 * DGTR * lat).cos();
        self.gsurf = 980.616 * (1.0 - 0.0026373 * c2);
        self.re = 2.0 * self.gsurf / (3.085462e-6 + 2.27e-9 * c2) * 1.0e-5;
    }

    /// Port of `scalh`: scale height.
    fn scalh(&self, alt: f64, xm: f64, temp: f64) -> f64 {
        let g = self.gsurf / (1.0 + alt / self.re).powf(2.0);
        RGAS * temp / (g * xm)
    }

    /// Port of `zeta`: geopotential height difference.
    fn zeta(&self, zz: f64, zl: f64) -> f64 {
        (zz - zl) * (self.re + zl) / (self.re + zz)
    }

    /// Port of `densm`: temperature and density profiles of the lower atmosphere. Returns the
    /// density (or the temperature when `xm == 0`) and the temperature at `alt`.
    #[allow(clippy::too_many_arguments)]
    fn densm(
        &self,
        alt: f64,
        d0: f64,
        xm: f64,
        tz_in: f64,
        zn3: &[f64; 5],
        tn3: &[f64; 5],
        tgn3: &[f64; 2],
        zn2: &[f64; 4],
        tn2: &[f64; 4],
        tgn2: &[f64; 2],
    ) -> (f64, f64) {
        let mut tz = tz_in;
        let mut densm_tmp = d0;
        if alt > zn2[0] {
            return if xm == 0.0 { (tz, tz) } else { (d0, tz) };
        }

        // Stratosphere / mesosphere temperature.
        let z = if alt > zn2[3] { alt } else { zn2[3] };
        let z1 = zn2[0];
        let z2 = zn2[3];
        let t1 = tn2[0];
        let t2 = tn2[3];
        let zg = self.zeta(z, z1);
        let zgdif = self.zeta(z2, z1);
        let mut xs = [0.0; 5];
        let mut ys = [0.0; 5];
        for k in 0..4 {
            xs[k] = self.zeta(zn2[k], z1) / zgdif;
            ys[k] = 1.0 / tn2[k];
        }
        let yd1 = -tgn2[0] / (t1 * t1) * zgdif;
        let yd2 = -tgn2[1] / (t2 * t2) * zgdif * ((self.re + z2) / (self.re + z1)).powf(2.0);
        let y2out = spline(&xs[..4], &ys[..4], yd1, yd2);
        let x = zg / zgdif;
        let y = splint(&xs[..4], &ys[..4], &y2out[..4], x);
        tz = 1.0 / y;
        if xm != 0.0 {
            let glb = self.gsurf / (1.0 + z1 / self.re).powf(2.0);
            let gamm = xm * glb * zgdif / RGAS;
            let yi = splini(&xs[..4], &ys[..4], &y2out[..4], x);
            let mut expl = gamm * yi;
            if expl > 50.0 {
                expl = 50.0;
            }
            densm_tmp = densm_tmp * (t1 / tz) * (-expl).exp();
        }

        if alt > zn3[0] {
            return if xm == 0.0 { (tz, tz) } else { (densm_tmp, tz) };
        }

        // Troposphere / stratosphere temperature.
        let z = alt;
        let z1 = zn3[0];
        let z2 = zn3[4];
        let t1 = tn3[0];
        let t2 = tn3[4];
        let zg = self.zeta(z, z1);
        let zgdif = self.zeta(z2, z1);
        for k in 0..5 {
            xs[k] = self.zeta(zn3[k], z1) / zgdif;
            ys[k] = 1.0 / tn3[k];
        }
        let yd1 = -tgn3[0] / (t1 * t1) * zgdif;
        let yd2 = -tgn3[1] / (t2 * t2) * zgdif * ((self.re + z2) / (self.re + z1)).powf(2.0);
        let y2out = spline(&xs, &ys, yd1, yd2);
        let x = zg / zgdif;
        let y = splint(&xs, &ys, &y2out[..5], x);
        tz = 1.0 / y;
        if xm != 0.0 {
            let glb = self.gsurf / (1.0 + z1 / self.re).powf(2.0);
            let gamm = xm * glb * zgdif / RGAS;
            let yi = splini(&xs, &ys, &y2out[..5], x);
            let mut expl = gamm * yi;
            if expl > 50.0 {
                expl = 50.0;
            }
            densm_tmp = densm_tmp * (t1 / tz) * (-expl).exp();
        }
        if xm == 0.0 { (tz, tz) } else { (densm_tmp, tz) }
    }

    /// Port of `densu`: temperature and density profiles of the thermosphere (Bates profile above
    /// `zn1[0]`, spline below). Returns the density (or temperature when `xm == 0`) and the
    /// temperature at `alt`. Like the C code it writes `meso_tn1[0]` and `meso_tgn1[0]`.
    #[allow(clippy::too_many_arguments)]
    fn densu(
        &mut self,
        alt: f64,
        dlb: f64,
        tinf: f64,
        tlb: f64,
        xm: f64,
        alpha: f64,
        zlb: f64,
        s2: f64,
        zn1: &[f64; 5],
    ) -> (f64, f64) {
        let mut x = 0.0;
        let mut z1 = 0.0;
        let mut t1 = 0.0;
        let mut zgdif = 0.0;
        let mut xs = [0.0; 5];
        let mut ys = [0.0; 5];
        let mut y2out = [0.0; 10];

        // Joining altitude of Bates and spline.
        let za = zn1[0];
        let z = if alt > za { alt } else { za };
        // Geopotential altitude difference from ZLB.
        let zg2 = self.zeta(z, zlb);
        // Bates temperature.
        let tt = tinf - (tinf - tlb) * (-s2 * zg2).exp();
        let ta = tt;
        let mut tz = tt;
        let mut densu_temp = tz;

        if alt < za {
            // Temperature gradient at ZA from the Bates profile.
            let dta = (tinf - ta) * s2 * ((self.re + zlb) / (self.re + za)).powf(2.0);
            self.meso_tgn1[0] = dta;
            self.meso_tn1[0] = ta;
            let z = if alt > zn1[4] { alt } else { zn1[4] };
            z1 = zn1[0];
            let z2 = zn1[4];
            t1 = self.meso_tn1[0];
            let t2 = self.meso_tn1[4];
            let zg = self.zeta(z, z1);
            zgdif = self.zeta(z2, z1);
            for k in 0..5 {
                xs[k] = self.zeta(zn1[k], z1) / zgdif;
                ys[k] = 1.0 / self.meso_tn1[k];
            }
            let yd1 = -self.meso_tgn1[0] / (t1 * t1) * zgdif;
            let yd2 = -self.meso_tgn1[1] / (t2 * t2)
                * zgdif
                * ((self.re + z2) / (self.re + z1)).powf(2.0);
            y2out = spline(&xs, &ys, yd1, yd2);
            x = zg / zgdif;
            let y = splint(&xs, &ys, &y2out[..5], x);
            tz = 1.0 / y;
            densu_temp = tz;
        }
        if xm == 0.0 {
            return (densu_temp, tz);
        }

        // Density above ZA.
        let glb = self.gsurf / (1.0 + zlb / self.re).powf(2.0);
        let gamma = xm * glb / (s2 * RGAS * tinf);
        let mut expl = (-s2 * gamma * zg2).exp();
        if expl > 50.0 {
            expl = 50.0;
        }
        if tt <= 0.0 {
            expl = 50.0;
        }
        let densa = dlb * (tlb / tt).powf(1.0 + alpha + gamma) * expl;
        densu_temp = densa;
        if alt >= za {
            return (densu_temp, tz);
        }

        // Density below ZA.
        let glb = self.gsurf / (1.0 + z1 / self.re).powf(2.0);
        let gamm = xm * glb * zgdif / RGAS;
        let yi = splini(&xs, &ys, &y2out[..5], x);
        let mut expl = gamm * yi;
        if expl > 50.0 {
            expl = 50.0;
        }
        if tz <= 0.0 {
            expl = 50.0;
        }
        densu_temp = densu_temp * (t1 / tz).powf(1.0 + alpha) * (-expl).exp();
        (densu_temp, tz)
    }

    /// Legendre polynomials and local-time harmonics: the first part of the C `globe7`. They
    /// depend only on the input, so they are computed once per evaluation.
    fn set_harmonics(&mut self, input: &ModelInput, flags: &Flags) {
        let c = (input.g_lat * DGTR).sin();
        let s = (input.g_lat * DGTR).cos();
        let c2 = c * c;
        let c4 = c2 * c2;
        let s2 = s * s;
        let plg = &mut self.plg;
        plg[0][1] = c;
        plg[0][2] = 0.5 * (3.0 * c2 - 1.0);
        plg[0][3] = 0.5 * (5.0 * c * c2 - 3.0 * c);
        plg[0][4] = (35.0 * c4 - 30.0 * c2 + 3.0) / 8.0;
        plg[0][5] = (63.0 * c2 * c2 * c - 70.0 * c2 * c + 15.0 * c) / 8.0;
        plg[0][6] = (11.0 * c * plg[0][5] - 5.0 * plg[0][4]) / 6.0;
        plg[1][1] = s;
        plg[1][2] = 3.0 * c * s;
        plg[1][3] = 1.5 * (5.0 * c2 - 1.0) * s;
        plg[1][4] = 2.5 * (7.0 * c2 * c - 3.0 * c) * s;
        plg[1][5] = 1.875 * (21.0 * c4 - 14.0 * c2 + 1.0) * s;
        plg[1][6] = (11.0 * c * plg[1][5] - 6.0 * plg[1][4]) / 5.0;
        plg[2][2] = 3.0 * s2;
        plg[2][3] = 15.0 * s2 * c;
        plg[2][4] = 7.5 * (7.0 * c2 - 1.0) * s2;
        plg[2][5] = 3.0 * c * plg[2][4] - 2.0 * plg[2][3];
        plg[2][6] = (11.0 * c * plg[2][5] - 7.0 * plg[2][4]) / 4.0;
        plg[2][7] = (13.0 * c * plg[2][6] - 8.0 * plg[2][5]) / 5.0;
        plg[3][3] = 15.0 * s2 * s;
        plg[3][4] = 105.0 * s2 * s * c;
        plg[3][5] = (9.0 * c * plg[3][4] - 7.0 * plg[3][3]) / 2.0;
        plg[3][6] = (11.0 * c * plg[3][5] - 8.0 * plg[3][4]) / 3.0;

        let tloc = input.lst;
        if !(flags.sw[7] == 0.0 && flags.sw[8] == 0.0 && flags.sw[14] == 0.0) {
            self.stloc = (HR * tloc).sin();
            self.ctloc = (HR * tloc).cos();
            self.s2tloc = (2.0 * HR * tloc).sin();
            self.c2tloc = (2.0 * HR * tloc).cos();
            self.s3tloc = (3.0 * HR * tloc).sin();
            self.c3tloc = (3.0 * HR * tloc).cos();
        }
        // Read only under switch 10 (UT/longitude effects).
        if flags.sw[10] != 0.0 {
            self.cos_lon = (DGTR * input.g_long).cos();
            self.sin_lon = (DGTR * input.g_long).sin();
        }
        self.dfa = input.f107a - 150.0;
    }

    /// Port of `globe7`: the G(L) expansion of the upper thermosphere. Sets `apdf` (daily Ap
    /// mode) or `apt[0]` (3-hour history mode) for the `glob7s` calls that follow, as in C.
    fn globe7(&mut self, row: Globe7Row, input: &ModelInput, flags: &Flags) -> f64 {
        let p = row.coeffs();
        let sw = &flags.sw;
        let swc = &flags.swc;
        let plg = self.plg;
        let mut t = [0.0; 15];
        let tloc = input.lst;

        // The day-of-year harmonics and the F10.7 terms (the day's terms of this row).
        let Globe7Day {
            cd32,
            cd18,
            cd14,
            cd39,
            t0,
            f1,
            f2,
            apdf,
        } = self.day.globe7(row, input, flags);
        let dfa = self.dfa;
        t[0] = t0;

        // Time independent.
        t[1] = (p[1] * plg[0][2] + p[2] * plg[0][4] + p[22] * plg[0][6])
            + (p[14] * plg[0][2]) * dfa * swc[1]
            + p[26] * plg[0][1];
        // Symmetrical annual.
        t[2] = p[18] * cd32;
        // Symmetrical semiannual.
        t[3] = (p[15] + p[16] * plg[0][2]) * cd18;
        // Asymmetrical annual.
        t[4] = f1 * (p[9] * plg[0][1] + p[10] * plg[0][3]) * cd14;
        // Asymmetrical semiannual.
        t[5] = p[37] * plg[0][1] * cd39;

        // Diurnal.
        if sw[7] != 0.0 {
            let t71 = (p[11] * plg[1][2]) * cd14 * swc[5];
            let t72 = (p[12] * plg[1][2]) * cd14 * swc[5];
            t[6] = f2
                * ((p[3] * plg[1][1] + p[4] * plg[1][3] + p[27] * plg[1][5] + t71) * self.ctloc
                    + (p[6] * plg[1][1] + p[7] * plg[1][3] + p[28] * plg[1][5] + t72) * self.stloc);
        }
        // Semidiurnal.
        if sw[8] != 0.0 {
            let t81 = (p[23] * plg[2][3] + p[35] * plg[2][5]) * cd14 * swc[5];
            let t82 = (p[33] * plg[2][3] + p[36] * plg[2][5]) * cd14 * swc[5];
            t[7] = f2
                * ((p[5] * plg[2][2] + p[41] * plg[2][4] + t81) * self.c2tloc
                    + (p[8] * plg[2][2] + p[42] * plg[2][4] + t82) * self.s2tloc);
        }
        // Terdiurnal.
        if sw[14] != 0.0 {
            t[13] = f2
                * ((p[39] * plg[3][3] + (p[93] * plg[3][4] + p[46] * plg[3][6]) * cd14 * swc[5])
                    * self.s3tloc
                    + (p[40] * plg[3][3]
                        + (p[94] * plg[3][4] + p[48] * plg[3][6]) * cd14 * swc[5])
                        * self.c3tloc);
        }

        // Magnetic activity.
        if sw[9] == -1.0 {
            if p[51] != 0.0 {
                let mut exp1 = (-10800.0 * (p[51] * p[51]).sqrt()
                    / (1.0 + p[138] * (45.0 - (input.g_lat * input.g_lat).sqrt())))
                .exp();
                if exp1 > 0.99999 {
                    exp1 = 0.99999;
                }
                // The C code clamps p[24] in the shared table; a local copy gives the same value.
                let p24 = if p[24] < 1.0e-4 { 1.0e-4 } else { p[24] };
                self.apt[0] = sg0(exp1, p, p24, &input.ap_a);
                if sw[9] != 0.0 {
                    t[8] = self.apt[0]
                        * (p[50]
                            + p[96] * plg[0][2]
                            + p[54] * plg[0][4]
                            + (p[125] * plg[0][1] + p[126] * plg[0][3] + p[127] * plg[0][5])
                                * cd14
                                * swc[5]
                            + (p[128] * plg[1][1] + p[129] * plg[1][3] + p[130] * plg[1][5])
                                * swc[7]
                                * (HR * (tloc - p[131])).cos());
                }
            }
        } else {
            self.apdf = apdf;
            if sw[9] != 0.0 {
                t[8] = self.apdf
                    * (p[32]
                        + p[45] * plg[0][2]
                        + p[34] * plg[0][4]
                        + (p[100] * plg[0][1] + p[101] * plg[0][3] + p[102] * plg[0][5])
                            * cd14
                            * swc[5]
                        + (p[121] * plg[1][1] + p[122] * plg[1][3] + p[123] * plg[1][5])
                            * swc[7]
                            * (HR * (tloc - p[124])).cos());
            }
        }

        if sw[10] != 0.0 && input.g_long > -1000.0 {
            // Longitudinal.
            if sw[11] != 0.0 {
                t[10] = (1.0 + p[80] * dfa * swc[1])
                    * ((p[64] * plg[1][2]
                        + p[65] * plg[1][4]
                        + p[66] * plg[1][6]
                        + p[103] * plg[1][1]
                        + p[104] * plg[1][3]
                        + p[105] * plg[1][5]
                        + swc[5]
                            * (p[109] * plg[1][1] + p[110] * plg[1][3] + p[111] * plg[1][5])
                            * cd14)
                        * self.cos_lon
                        + (p[90] * plg[1][2]
                            + p[91] * plg[1][4]
                            + p[92] * plg[1][6]
                            + p[106] * plg[1][1]
                            + p[107] * plg[1][3]
                            + p[108] * plg[1][5]
                            + swc[5]
                                * (p[112] * plg[1][1] + p[113] * plg[1][3] + p[114] * plg[1][5])
                                * cd14)
                            * self.sin_lon);
            }
            // UT and mixed UT, longitude.
            if sw[12] != 0.0 {
                t[11] = (1.0 + p[95] * plg[0][1])
                    * (1.0 + p[81] * dfa * swc[1])
                    * (1.0 + p[119] * plg[0][1] * swc[5] * cd14)
                    * ((p[68] * plg[0][1] + p[69] * plg[0][3] + p[70] * plg[0][5])
                        * (SR * (input.sec - p[71])).cos());
                t[11] += swc[11]
                    * (p[76] * plg[2][3] + p[77] * plg[2][5] + p[78] * plg[2][7])
                    * (SR * (input.sec - p[79]) + 2.0 * DGTR * input.g_long).cos()
                    * (1.0 + p[137] * dfa * swc[1]);
            }
            // UT, longitude magnetic activity.
            if sw[13] != 0.0 {
                if sw[9] == -1.0 {
                    if p[51] != 0.0 {
                        let apt0 = self.apt[0];
                        t[12] = apt0
                            * swc[11]
                            * (1.0 + p[132] * plg[0][1])
                            * ((p[52] * plg[1][2] + p[98] * plg[1][4] + p[67] * plg[1][6])
                                * (DGTR * (input.g_long - p[97])).cos())
                            + apt0
                                * swc[11]
                                * swc[5]
                                * (p[133] * plg[1][1] + p[134] * plg[1][3] + p[135] * plg[1][5])
                                * cd14
                                * (DGTR * (input.g_long - p[136])).cos()
                            + apt0
                                * swc[12]
                                * (p[55] * plg[0][1] + p[56] * plg[0][3] + p[57] * plg[0][5])
                                * (SR * (input.sec - p[58])).cos();
                    }
                } else {
                    let apdf = self.apdf;
                    t[12] = apdf
                        * swc[11]
                        * (1.0 + p[120] * plg[0][1])
                        * ((p[60] * plg[1][2] + p[61] * plg[1][4] + p[62] * plg[1][6])
                            * (DGTR * (input.g_long - p[63])).cos())
                        + apdf
                            * swc[11]
                            * swc[5]
                            * (p[115] * plg[1][1] + p[116] * plg[1][3] + p[117] * plg[1][5])
                            * cd14
                            * (DGTR * (input.g_long - p[118])).cos()
                        + apdf
                            * swc[12]
                            * (p[83] * plg[0][1] + p[84] * plg[0][3] + p[85] * plg[0][5])
                            * (SR * (input.sec - p[75])).cos();
                }
            }
        }

        // Parameters not used: 82, 89, 99, 139-149.
        let mut tinf = p[30];
        for i in 0..14 {
            tinf += sw[i + 1].abs() * t[i];
        }
        tinf
    }

    /// Port of `glob7s`: the G(L) expansion of the lower atmosphere. Uses `apdf`/`apt[0]` left
    /// by the last `globe7` call, as the C code does.
    fn glob7s(&mut self, row: Glob7sRow, input: &ModelInput, flags: &Flags) -> f64 {
        let p = row.coeffs();
        let sw = &flags.sw;
        let swc = &flags.swc;
        // The C code checks the parameter set (p[99] == 2, or 0 which it overwrites with 2); the
        // tables are fixed and a unit test checks that every row passed here holds 2.
        let mut t = [0.0; 14];
        let Glob7sDay {
            cd32,
            cd18,
            cd14,
            cd39,
            lon_doy_ab,
            lon_doy_c,
            lon_doy_d,
        } = self.day.glob7s(row, input, flags);
        let plg = &self.plg;

        // F10.7.
        t[0] = p[21] * self.dfa;
        // Time independent.
        t[1] = p[1] * plg[0][2]
            + p[2] * plg[0][4]
            + p[22] * plg[0][6]
            + p[26] * plg[0][1]
            + p[14] * plg[0][3]
            + p[59] * plg[0][5];
        // Symmetrical annual.
        t[2] = (p[18] + p[47] * plg[0][2] + p[29] * plg[0][4]) * cd32;
        // Symmetrical semiannual.
        t[3] = (p[15] + p[16] * plg[0][2] + p[30] * plg[0][4]) * cd18;
        // Asymmetrical annual.
        t[4] = (p[9] * plg[0][1] + p[10] * plg[0][3] + p[20] * plg[0][5]) * cd14;
        // Asymmetrical semiannual.
        t[5] = (p[37] * plg[0][1]) * cd39;

        // Diurnal.
        if sw[7] != 0.0 {
            let t71 = p[11] * plg[1][2] * cd14 * swc[5];
            let t72 = p[12] * plg[1][2] * cd14 * swc[5];
            t[6] = (p[3] * plg[1][1] + p[4] * plg[1][3] + t71) * self.ctloc
                + (p[6] * plg[1][1] + p[7] * plg[1][3] + t72) * self.stloc;
        }
        // Semidiurnal.
        if sw[8] != 0.0 {
            let t81 = (p[23] * plg[2][3] + p[35] * plg[2][5]) * cd14 * swc[5];
            let t82 = (p[33] * plg[2][3] + p[36] * plg[2][5]) * cd14 * swc[5];
            t[7] = (p[5] * plg[2][2] + p[41] * plg[2][4] + t81) * self.c2tloc
                + (p[8] * plg[2][2] + p[42] * plg[2][4] + t82) * self.s2tloc;
        }
        // Terdiurnal.
        if sw[14] != 0.0 {
            t[13] = p[39] * plg[3][3] * self.s3tloc + p[40] * plg[3][3] * self.c3tloc;
        }
        // Magnetic activity.
        if sw[9] != 0.0 {
            if sw[9] == 1.0 {
                t[8] = self.apdf * (p[32] + p[45] * plg[0][2] * swc[2]);
            }
            if sw[9] == -1.0 {
                t[8] = p[50] * self.apt[0] + p[96] * plg[0][2] * self.apt[0] * swc[2];
            }
        }
        // Longitudinal.
        if !(sw[10] == 0.0 || sw[11] == 0.0 || input.g_long <= -1000.0) {
            t[10] = (1.0 + plg[0][1] * lon_doy_ab + lon_doy_c + lon_doy_d)
                * ((p[64] * plg[1][2]
                    + p[65] * plg[1][4]
                    + p[66] * plg[1][6]
                    + p[74] * plg[1][1]
                    + p[75] * plg[1][3]
                    + p[76] * plg[1][5])
                    * self.cos_lon
                    + (p[90] * plg[1][2]
                        + p[91] * plg[1][4]
                        + p[92] * plg[1][6]
                        + p[77] * plg[1][1]
                        + p[78] * plg[1][3]
                        + p[79] * plg[1][5])
                        * self.sin_lon);
        }
        let mut tt = 0.0;
        for i in 0..14 {
            tt += sw[i + 1].abs() * t[i];
        }
        tt
    }

    /// Port of `gts7`: the thermospheric part (valid for `alt >= 72.5` km).
    fn gts7(&mut self, input: &ModelInput, flags: &Flags) -> RawOutput {
        let sw = &flags.sw;
        let mut output = RawOutput::default();
        let mut zn1 = [120.0, 110.0, 100.0, 90.0, 72.5];
        let alpha = [-0.38, 0.0, 0.0, 0.0, 0.17, 0.0, -0.38, 0.0, 0.0];
        let altl = [200.0, 300.0, 160.0, 250.0, 240.0, 450.0, 320.0, 450.0];
        let za = PDL[1][15];
        zn1[0] = za;

        // Tinf variations are not important below ZA or ZN1(1).
        let tinf = if input.alt > zn1[0] {
            PTM[0] * PT[0] * (1.0 + sw[16] * self.globe7(Globe7Row::Pt, input, flags))
        } else {
            PTM[0] * PT[0]
        };
        output.t[0] = tinf;

        // Gradient variations are not important below ZN1(5).
        let g0 = if input.alt > zn1[4] {
            PTM[3] * PS[0] * (1.0 + sw[19] * self.globe7(Globe7Row::Ps, input, flags))
        } else {
            PTM[3] * PS[0]
        };
        let tlb = PTM[1] * (1.0 + sw[17] * self.globe7(Globe7Row::Pd(3), input, flags)) * PD[3][0];
        let s = g0 / (tinf - tlb);

        // Lower-thermosphere temperature variations are not significant for density above 300 km.
        if input.alt < 300.0 {
            self.meso_tn1[1] =
                PTM[6] * PTL[0][0] / (1.0 - sw[18] * self.glob7s(Glob7sRow::Ptl(0), input, flags));
            self.meso_tn1[2] =
                PTM[2] * PTL[1][0] / (1.0 - sw[18] * self.glob7s(Glob7sRow::Ptl(1), input, flags));
            self.meso_tn1[3] =
                PTM[7] * PTL[2][0] / (1.0 - sw[18] * self.glob7s(Glob7sRow::Ptl(2), input, flags));
            self.meso_tn1[4] = PTM[4] * PTL[3][0]
                / (1.0 - sw[18] * sw[20] * self.glob7s(Glob7sRow::Ptl(3), input, flags));
            self.meso_tgn1[1] = PTM[8]
                * PMA[8][0]
                * (1.0 + sw[18] * sw[20] * self.glob7s(Glob7sRow::Pma(8), input, flags))
                * self.meso_tn1[4]
                * self.meso_tn1[4]
                / (PTM[4] * PTL[3][0]).powf(2.0);
        } else {
            self.meso_tn1[1] = PTM[6] * PTL[0][0];
            self.meso_tn1[2] = PTM[2] * PTL[1][0];
            self.meso_tn1[3] = PTM[7] * PTL[2][0];
            self.meso_tn1[4] = PTM[4] * PTL[3][0];
            self.meso_tgn1[1] = PTM[8] * PMA[8][0] * self.meso_tn1[4] * self.meso_tn1[4]
                / (PTM[4] * PTL[3][0]).powf(2.0);
        }

        // N2 variation factor at Zlb.
        let g28 = sw[21] * self.globe7(Globe7Row::Pd(2), input, flags);
        // `cos(DR (doy − PT[13]))`: the `cd14` of the PT row, the same expression.
        let zhf_cd14 = self.day.globe7(Globe7Row::Pt, input, flags).cd14;

        // Variation of turbopause height.
        let zhf = PDL[1][24] * (1.0 + sw[5] * PDL[0][24] * self.plg[0][1] * zhf_cd14);
        output.t[0] = tinf;
        let xmm = PDM[2][4];
        let z = input.alt;
        let zlb = PTM[5];

        // ---- N2 density ----
        // Diffusive density at Zlb.
        let db28 = PDM[2][0] * g28.exp() * PD[2][0];
        // Diffusive density at alt.
        output.d[2] = self
            .densu(z, db28, tinf, tlb, 28.0, alpha[2], zlb, s, &zn1)
            .0;
        // Turbopause.
        let zh28 = PDM[2][2] * zhf;
        let zhm28 = PDM[2][3] * PDL[1][5];
        let xmd = 28.0 - xmm;
        // Mixed density at Zlb.
        let b28 = self
            .densu(zh28, db28, tinf, tlb, xmd, alpha[2] - 1.0, zlb, s, &zn1)
            .0;
        if sw[15] != 0.0 && z <= altl[2] {
            // Mixed density at alt.
            self.dm28 = self.densu(z, b28, tinf, tlb, xmm, alpha[2], zlb, s, &zn1).0;
            // Net density at alt.
            output.d[2] = dnet(output.d[2], self.dm28, zhm28, xmm, 28.0);
        }

        // ---- He density ----
        let g4 = sw[21] * self.globe7(Globe7Row::Pd(0), input, flags);
        let db04 = PDM[0][0] * g4.exp() * PD[0][0];
        output.d[0] = self
            .densu(z, db04, tinf, tlb, 4.0, alpha[0], zlb, s, &zn1)
            .0;
        if sw[15] != 0.0 && z < altl[0] {
            let zh04 = PDM[0][2];
            let b04 = self
                .densu(
                    zh04,
                    db04,
                    tinf,
                    tlb,
                    4.0 - xmm,
                    alpha[0] - 1.0,
                    zlb,
                    s,
                    &zn1,
                )
                .0;
            let dm04 = self.densu(z, b04, tinf, tlb, xmm, 0.0, zlb, s, &zn1).0;
            let zhm04 = zhm28;
            output.d[0] = dnet(output.d[0], dm04, zhm04, xmm, 4.0);
            // Correction to the specified mixing ratio at ground.
            let rl = (b28 * PDM[0][1] / b04).ln();
            let zc04 = PDM[0][4] * PDL[1][0];
            let hc04 = PDM[0][5] * PDL[1][1];
            output.d[0] *= ccor(z, rl, hc04, zc04);
        }

        // ---- O density ----
        let g16 = sw[21] * self.globe7(Globe7Row::Pd(1), input, flags);
        let db16 = PDM[1][0] * g16.exp() * PD[1][0];
        output.d[1] = self
            .densu(z, db16, tinf, tlb, 16.0, alpha[1], zlb, s, &zn1)
            .0;
        if sw[15] != 0.0 && z <= altl[1] {
            let zh16 = PDM[1][2];
            let b16 = self
                .densu(
                    zh16,
                    db16,
                    tinf,
                    tlb,
                    16.0 - xmm,
                    alpha[1] - 1.0,
                    zlb,
                    s,
                    &zn1,
                )
                .0;
            let dm16 = self.densu(z, b16, tinf, tlb, xmm, 0.0, zlb, s, &zn1).0;
            let zhm16 = zhm28;
            output.d[1] = dnet(output.d[1], dm16, zhm16, xmm, 16.0);
            let rl = PDM[1][1] * PDL[1][16] * (1.0 + sw[1] * PDL[0][23] * (input.f107a - 150.0));
            let hc16 = PDM[1][5] * PDL[1][3];
            let zc16 = PDM[1][4] * PDL[1][2];
            let hc216 = PDM[1][5] * PDL[1][4];
            output.d[1] *= ccor2(z, rl, hc16, zc16, hc216);
            // Chemistry correction.
            let hcc16 = PDM[1][7] * PDL[1][13];
            let zcc16 = PDM[1][6] * PDL[1][12];
            let rc16 = PDM[1][3] * PDL[1][14];
            output.d[1] *= ccor(z, rc16, hcc16, zcc16);
        }

        // ---- O2 density ----
        let g32 = sw[21] * self.globe7(Globe7Row::Pd(4), input, flags);
        let db32 = PDM[3][0] * g32.exp() * PD[4][0];
        output.d[3] = self
            .densu(z, db32, tinf, tlb, 32.0, alpha[3], zlb, s, &zn1)
            .0;
        if sw[15] != 0.0 {
            if z <= altl[3] {
                let zh32 = PDM[3][2];
                let b32 = self
                    .densu(
                        zh32,
                        db32,
                        tinf,
                        tlb,
                        32.0 - xmm,
                        alpha[3] - 1.0,
                        zlb,
                        s,
                        &zn1,
                    )
                    .0;
                let dm32 = self.densu(z, b32, tinf, tlb, xmm, 0.0, zlb, s, &zn1).0;
                let zhm32 = zhm28;
                output.d[3] = dnet(output.d[3], dm32, zhm32, xmm, 32.0);
                let rl = (b28 * PDM[3][1] / b32).ln();
                let hc32 = PDM[3][5] * PDL[1][7];
                let zc32 = PDM[3][4] * PDL[1][6];
                output.d[3] *= ccor(z, rl, hc32, zc32);
            }
            // Correction for general departure from diffusive equilibrium above Zlb.
            let hcc32 = PDM[3][7] * PDL[1][22];
            let hcc232 = PDM[3][7] * PDL[0][22];
            let zcc32 = PDM[3][6] * PDL[1][21];
            let rc32 = PDM[3][3] * PDL[1][23] * (1.0 + sw[1] * PDL[0][23] * (input.f107a - 150.0));
            output.d[3] *= ccor2(z, rc32, hcc32, zcc32, hcc232);
        }

        // ---- Ar density ----
        let g40 = sw[21] * self.globe7(Globe7Row::Pd(5), input, flags);
        let db40 = PDM[4][0] * g40.exp() * PD[5][0];
        output.d[4] = self
            .densu(z, db40, tinf, tlb, 40.0, alpha[4], zlb, s, &zn1)
            .0;
        if sw[15] != 0.0 && z <= altl[4] {
            let zh40 = PDM[4][2];
            let b40 = self
                .densu(
                    zh40,
                    db40,
                    tinf,
                    tlb,
                    40.0 - xmm,
                    alpha[4] - 1.0,
                    zlb,
                    s,
                    &zn1,
                )
                .0;
            let dm40 = self.densu(z, b40, tinf, tlb, xmm, 0.0, zlb, s, &zn1).0;
            let zhm40 = zhm28;
            output.d[4] = dnet(output.d[4], dm40, zhm40, xmm, 40.0);
            let rl = (b28 * PDM[4][1] / b40).ln();
            let hc40 = PDM[4][5] * PDL[1][9];
            let zc40 = PDM[4][4] * PDL[1][8];
            output.d[4] *= ccor(z, rl, hc40, zc40);
        }

        // ---- H density ----
        let g1 = sw[21] * self.globe7(Globe7Row::Pd(6), input, flags);
        let db01 = PDM[5][0] * g1.exp() * PD[6][0];
        output.d[6] = self
            .densu(z, db01, tinf, tlb, 1.0, alpha[6], zlb, s, &zn1)
            .0;
        if sw[15] != 0.0 && z <= altl[6] {
            let zh01 = PDM[5][2];
            let b01 = self
                .densu(
                    zh01,
                    db01,
                    tinf,
                    tlb,
                    1.0 - xmm,
                    alpha[6] - 1.0,
                    zlb,
                    s,
                    &zn1,
                )
                .0;
            let dm01 = self.densu(z, b01, tinf, tlb, xmm, 0.0, zlb, s, &zn1).0;
            let zhm01 = zhm28;
            output.d[6] = dnet(output.d[6], dm01, zhm01, xmm, 1.0);
            let rl = (b28 * PDM[5][1] * (PDL[1][17] * PDL[1][17]).sqrt() / b01).ln();
            let hc01 = PDM[5][5] * PDL[1][11];
            let zc01 = PDM[5][4] * PDL[1][10];
            output.d[6] *= ccor(z, rl, hc01, zc01);
            // Chemistry correction.
            let hcc01 = PDM[5][7] * PDL[1][19];
            let zcc01 = PDM[5][6] * PDL[1][18];
            let rc01 = PDM[5][3] * PDL[1][20];
            output.d[6] *= ccor(z, rc01, hcc01, zcc01);
        }

        // ---- N density ----
        let g14 = sw[21] * self.globe7(Globe7Row::Pd(7), input, flags);
        let db14 = PDM[6][0] * g14.exp() * PD[7][0];
        output.d[7] = self
            .densu(z, db14, tinf, tlb, 14.0, alpha[7], zlb, s, &zn1)
            .0;
        if sw[15] != 0.0 && z <= altl[7] {
            let zh14 = PDM[6][2];
            let b14 = self
                .densu(
                    zh14,
                    db14,
                    tinf,
                    tlb,
                    14.0 - xmm,
                    alpha[7] - 1.0,
                    zlb,
                    s,
                    &zn1,
                )
                .0;
            let dm14 = self.densu(z, b14, tinf, tlb, xmm, 0.0, zlb, s, &zn1).0;
            let zhm14 = zhm28;
            output.d[7] = dnet(output.d[7], dm14, zhm14, xmm, 14.0);
            let rl = (b28 * PDM[6][1] * (PDL[0][2] * PDL[0][2]).sqrt() / b14).ln();
            let hc14 = PDM[6][5] * PDL[0][1];
            let zc14 = PDM[6][4] * PDL[0][0];
            output.d[7] *= ccor(z, rl, hc14, zc14);
            // Chemistry correction.
            let hcc14 = PDM[6][7] * PDL[0][4];
            let zcc14 = PDM[6][6] * PDL[0][3];
            let rc14 = PDM[6][3] * PDL[0][5];
            output.d[7] *= ccor(z, rc14, hcc14, zcc14);
        }

        // ---- Anomalous O density ----
        let g16h = sw[21] * self.globe7(Globe7Row::Pd(8), input, flags);
        let db16h = PDM[7][0] * g16h.exp() * PD[8][0];
        let tho = PDM[7][9] * PDL[0][6];
        let dd = self
            .densu(z, db16h, tho, tho, 16.0, alpha[8], zlb, s, &zn1)
            .0;
        let zsht = PDM[7][5];
        let zmho = PDM[7][4];
        let zsho = self.scalh(zmho, 16.0, tho);
        output.d[8] = dd * (-zsht / zsho * ((-(z - zmho) / zsht).exp() - 1.0)).exp();

        // Total mass density (without anomalous O).
        output.d[5] = AMU_MODEL_G
            * (4.0 * output.d[0]
                + 16.0 * output.d[1]
                + 28.0 * output.d[2]
                + 32.0 * output.d[3]
                + 40.0 * output.d[4]
                + output.d[6]
                + 14.0 * output.d[7]);

        // Temperature.
        let z = (input.alt * input.alt).sqrt();
        output.t[1] = self.densu(z, 1.0, tinf, tlb, 0.0, 0.0, zlb, s, &zn1).1;
        output
    }
}

/// Port of `gtd7`: neutral atmosphere from the surface to the lower exosphere, CGS output,
/// total mass density without anomalous oxygen. `input` must be valid (checked by the caller).
///
/// `day` holds the terms that depend only on the day of year, F10.7, Ap and the switches
/// ([`DayCache`]); it is refreshed here when any of them changed, so the result does not depend
/// on what `day` held.
pub(crate) fn gtd7(input: &ModelInput, flags: &Flags, day: &mut DayCache) -> RawOutput {
    let sw = &flags.sw;
    let zn3 = [32.5, 20.0, 15.0, 10.0, 0.0];
    let zn2 = [72.5, 55.0, 45.0, 32.5];
    let zmix = 62.5;
    day.prepare(input, flags);
    let mut ctx = Context::new(day);
    ctx.set_harmonics(input, flags);

    // Latitude variation of gravity (none for sw[2] = 0).
    let xlat = if sw[2] == 0.0 { 45.0 } else { input.g_lat };
    ctx.glatf(xlat);
    let xmm = PDM[2][4];

    // Thermosphere / mesosphere (above zn2[0]).
    let altt = if input.alt > zn2[0] {
        input.alt
    } else {
        zn2[0]
    };
    let thermo_input = ModelInput {
        alt: altt,
        ..*input
    };
    let soutput = ctx.gts7(&thermo_input, flags);
    let dm28m = ctx.dm28;
    let mut output = RawOutput {
        d: [0.0; 9],
        t: soutput.t,
    };
    if input.alt >= zn2[0] {
        output.d = soutput.d;
        return output;
    }

    // Lower mesosphere / upper stratosphere (between zn3[0] and zn2[0]): temperature at the nodes
    // and gradients at the end nodes; inverse temperature is linear in spherical harmonics.
    ctx.meso_tgn2[0] = ctx.meso_tgn1[1];
    ctx.meso_tn2[0] = ctx.meso_tn1[4];
    ctx.meso_tn2[1] =
        PMA[0][0] * PAVGM[0] / (1.0 - sw[20] * ctx.glob7s(Glob7sRow::Pma(0), input, flags));
    ctx.meso_tn2[2] =
        PMA[1][0] * PAVGM[1] / (1.0 - sw[20] * ctx.glob7s(Glob7sRow::Pma(1), input, flags));
    ctx.meso_tn2[3] = PMA[2][0] * PAVGM[2]
        / (1.0 - sw[20] * sw[22] * ctx.glob7s(Glob7sRow::Pma(2), input, flags));
    ctx.meso_tgn2[1] = PAVGM[8]
        * PMA[9][0]
        * (1.0 + sw[20] * sw[22] * ctx.glob7s(Glob7sRow::Pma(9), input, flags))
        * ctx.meso_tn2[3]
        * ctx.meso_tn2[3]
        / (PMA[2][0] * PAVGM[2]).powf(2.0);
    ctx.meso_tn3[0] = ctx.meso_tn2[3];

    if input.alt <= zn3[0] {
        // Lower stratosphere and troposphere (below zn3[0]).
        ctx.meso_tgn3[0] = ctx.meso_tgn2[1];
        ctx.meso_tn3[1] =
            PMA[3][0] * PAVGM[3] / (1.0 - sw[22] * ctx.glob7s(Glob7sRow::Pma(3), input, flags));
        ctx.meso_tn3[2] =
            PMA[4][0] * PAVGM[4] / (1.0 - sw[22] * ctx.glob7s(Glob7sRow::Pma(4), input, flags));
        ctx.meso_tn3[3] =
            PMA[5][0] * PAVGM[5] / (1.0 - sw[22] * ctx.glob7s(Glob7sRow::Pma(5), input, flags));
        ctx.meso_tn3[4] =
            PMA[6][0] * PAVGM[6] / (1.0 - sw[22] * ctx.glob7s(Glob7sRow::Pma(6), input, flags));
        ctx.meso_tgn3[1] = PMA[7][0]
            * PAVGM[7]
            * (1.0 + sw[22] * ctx.glob7s(Glob7sRow::Pma(7), input, flags))
            * ctx.meso_tn3[4]
            * ctx.meso_tn3[4]
            / (PMA[6][0] * PAVGM[6]).powf(2.0);
    }

    // Linear transition to full mixing below zn2[0].
    let mut dmc = 0.0;
    if input.alt > zmix {
        dmc = 1.0 - (zn2[0] - input.alt) / (zn2[0] - zmix);
    }
    let dz28 = soutput.d[2];

    let (tn3, tgn3, tn2, tgn2) = (ctx.meso_tn3, ctx.meso_tgn3, ctx.meso_tn2, ctx.meso_tgn2);
    // N2 density.
    let dmr = soutput.d[2] / dm28m - 1.0;
    let (d2, tz) = ctx.densm(
        input.alt, dm28m, xmm, 0.0, &zn3, &tn3, &tgn3, &zn2, &tn2, &tgn2,
    );
    output.d[2] = d2 * (1.0 + dmr * dmc);
    // He density.
    let dmr = soutput.d[0] / (dz28 * PDM[0][1]) - 1.0;
    output.d[0] = output.d[2] * PDM[0][1] * (1.0 + dmr * dmc);
    // O density.
    output.d[1] = 0.0;
    output.d[8] = 0.0;
    // O2 density.
    let dmr = soutput.d[3] / (dz28 * PDM[3][1]) - 1.0;
    output.d[3] = output.d[2] * PDM[3][1] * (1.0 + dmr * dmc);
    // Ar density.
    let dmr = soutput.d[4] / (dz28 * PDM[4][1]) - 1.0;
    output.d[4] = output.d[2] * PDM[4][1] * (1.0 + dmr * dmc);
    // H density.
    output.d[6] = 0.0;
    // N density.
    output.d[7] = 0.0;
    // Total mass density.
    output.d[5] = AMU_MODEL_G
        * (4.0 * output.d[0]
            + 16.0 * output.d[1]
            + 28.0 * output.d[2]
            + 32.0 * output.d[3]
            + 40.0 * output.d[4]
            + output.d[6]
            + 14.0 * output.d[7]);
    // Temperature at altitude.
    let (_, tz) = ctx.densm(
        input.alt, 1.0, 0.0, tz, &zn3, &tn3, &tgn3, &zn2, &tn2, &tgn2,
    );
    output.t[1] = tz;
    output
}

/// Eq. A24d of Picone et al.: 3-hour magnetic activity function.
fn g0(a: f64, p: &[f64; 150], p24: f64) -> f64 {
    a - 4.0
        + (p[25] - 1.0)
            * (a - 4.0 + ((-(p24 * p24).sqrt() * (a - 4.0)).exp() - 1.0) / (p24 * p24).sqrt())
}

/// Eq. A24c.
fn sumex(ex: f64) -> f64 {
    1.0 + (1.0 - ex.powf(19.0)) / (1.0 - ex) * ex.powf(0.5)
}

/// Eq. A24a: weighted Ap history.
fn sg0(ex: f64, p: &[f64; 150], p24: f64, ap: &[f64; 7]) -> f64 {
    (g0(ap[1], p, p24)
        + (g0(ap[2], p, p24) * ex
            + g0(ap[3], p, p24) * ex * ex
            + g0(ap[4], p, p24) * ex.powf(3.0)
            + (g0(ap[5], p, p24) * ex.powf(4.0) + g0(ap[6], p, p24) * ex.powf(12.0))
                * (1.0 - ex.powf(8.0))
                / (1.0 - ex)))
        / sumex(ex)
}

/// Port of `ccor`: chemistry / dissociation correction.
fn ccor(alt: f64, r: f64, h1: f64, zh: f64) -> f64 {
    let e = (alt - zh) / h1;
    if e > 70.0 {
        return 1.0;
    }
    if e < -70.0 {
        return r.exp();
    }
    let ex = e.exp();
    (r / (1.0 + ex)).exp()
}

/// Port of `ccor2`: chemistry / dissociation correction with two scale lengths.
fn ccor2(alt: f64, r: f64, h1: f64, zh: f64, h2: f64) -> f64 {
    let e1 = (alt - zh) / h1;
    let e2 = (alt - zh) / h2;
    if e1 > 70.0 || e2 > 70.0 {
        return 1.0;
    }
    if e1 < -70.0 && e2 < -70.0 {
        return r.exp();
    }
    let ex1 = e1.exp();
    let ex2 = e2.exp();
    (r / (1.0 + 0.5 * (ex1 + ex2))).exp()
}

/// Port of `dnet`: turbopause correction combining diffusive (`dd`) and fully mixed (`dm`)
/// densities.
fn dnet(dd: f64, dm: f64, zhm: f64, xmm: f64, xm: f64) -> f64 {
    let mut dd = dd;
    let a = zhm / (xmm - xm);
    if !(dm > 0.0 && dd > 0.0) {
        // The C code prints "dnet log error" here and falls back as below.
        if dd == 0.0 && dm == 0.0 {
            dd = 1.0;
        }
        if dm == 0.0 {
            return dd;
        }
        if dd == 0.0 {
            return dm;
        }
    }
    let ylog = a * (dm / dd).ln();
    if ylog < -10.0 {
        return dd;
    }
    if ylog > 10.0 {
        return dm;
    }
    dd * (1.0 + ylog.exp()).powf(1.0 / a)
}

/// Port of `splini`: integral of the cubic spline from `xa[0]` to `x`.
fn splini(xa: &[f64], ya: &[f64], y2a: &[f64], x: f64) -> f64 {
    let n = xa.len();
    let mut yi = 0.0;
    let mut klo = 0;
    let mut khi = 1;
    while x > xa[klo] && khi < n {
        let mut xx = x;
        if khi < n - 1 {
            xx = if x < xa[khi] { x } else { xa[khi] };
        }
        let h = xa[khi] - xa[klo];
        let a = (xa[khi] - xx) / h;
        let b = (xx - xa[klo]) / h;
        let a2 = a * a;
        let b2 = b * b;
        yi += ((1.0 - a2) * ya[klo] / 2.0
            + b2 * ya[khi] / 2.0
            + ((-(1.0 + a2 * a2) / 4.0 + a2 / 2.0) * y2a[klo]
                + (b2 * b2 / 4.0 - b2 / 2.0) * y2a[khi])
                * h
                * h
                / 6.0)
            * h;
        klo += 1;
        khi += 1;
    }
    yi
}

/// Port of `splint`: cubic spline interpolation (Numerical Recipes).
fn splint(xa: &[f64], ya: &[f64], y2a: &[f64], x: f64) -> f64 {
    let n = xa.len();
    let mut klo = 0;
    let mut khi = n - 1;
    while khi - klo > 1 {
        let k = (khi + klo) / 2;
        if xa[k] > x {
            khi = k;
        } else {
            klo = k;
        }
    }
    // The C code prints "bad XA input to splint" when h == 0; the node tables never repeat.
    let h = xa[khi] - xa[klo];
    let a = (xa[khi] - x) / h;
    let b = (x - xa[klo]) / h;
    a * ya[klo]
        + b * ya[khi]
        + ((a * a * a - a) * y2a[klo] + (b * b * b - b) * y2a[khi]) * h * h / 6.0
}

/// Port of `spline`: second derivatives of the cubic spline through `(x, y)` with end slopes
/// `yp1`, `ypn` (values ≥ 1e30 mean natural ends). Supports up to 10 nodes.
fn spline(x: &[f64], y: &[f64], yp1: f64, ypn: f64) -> [f64; 10] {
    let n = x.len();
    let mut y2 = [0.0; 10];
    let mut u = [0.0; 10];
    if yp1 > 0.99e30 {
        y2[0] = 0.0;
        u[0] = 0.0;
    } else {
        y2[0] = -0.5;
        u[0] = (3.0 / (x[1] - x[0])) * ((y[1] - y[0]) / (x[1] - x[0]) - yp1);
    }
    for i in 1..n - 1 {
        let sig = (x[i] - x[i - 1]) / (x[i + 1] - x[i - 1]);
        let p = sig * y2[i - 1] + 2.0;
        y2[i] = (sig - 1.0) / p;
        u[i] = (6.0
            * ((y[i + 1] - y[i]) / (x[i + 1] - x[i]) - (y[i] - y[i - 1]) / (x[i] - x[i - 1]))
            / (x[i + 1] - x[i - 1])
            - sig * u[i - 1])
            / p;
    }
    let (qn, un) = if ypn > 0.99e30 {
        (0.0, 0.0)
    } else {
        (
            0.5,
            (3.0 / (x[n - 1] - x[n - 2])) * (ypn - (y[n - 1] - y[n - 2]) / (x[n - 1] - x[n - 2])),
        )
    };
    y2[n - 1] = (un - qn * u[n - 2]) / (qn * y2[n - 2] + 1.0);
    for k in (0..n - 1).rev() {
        y2[k] = y2[k] * y2[k + 1] + u[k];
    }
    y2
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The C `glob7s` refuses a row whose p[99] is neither 0 nor 2 ("Wrong parameter set") and
    /// writes 2 into a 0. This port skips that check, which is valid only if every row it is
    /// given already holds 2.
    #[test]
    fn glob7s_rows_hold_parameter_set_2() {
        for row in PTL.iter().chain(PMA.iter()) {
            assert_eq!(row[99], 2.0);
        }
    }

    /// The C `globe7` clamps p[24] to ≥ 1e-4 in the shared table; the port clamps a local copy.
    /// That is equivalent only if no other code reads p[24]; it is also a no-op for these tables.
    #[test]
    fn globe7_rows_need_no_p24_clamp() {
        for row in std::iter::once(&PT)
            .chain(std::iter::once(&PS))
            .chain(PD.iter())
        {
            assert!(row[24] >= 1.0e-4);
        }
    }

    /// Natural cubic spline through points of a straight line has zero second derivatives and
    /// interpolates the line exactly; its integral is the trapezoid (closed form).
    #[test]
    fn spline_of_a_line_is_exact() {
        // Values are of order 1 but second derivatives carry rounding divided by the squared
        // node spacing (0.2² here): allow ~100 ulps.
        const TOL: f64 = 1e-13;
        let x = [0.0, 0.2, 0.5, 0.7, 1.0];
        let y: Vec<f64> = x.iter().map(|v| 2.0 + 3.0 * v).collect();
        let y2 = spline(&x, &y, 3.0, 3.0);
        for v in &y2[..5] {
            assert!(v.abs() < TOL, "{y2:?}");
        }
        let yi = splint(&x, &y, &y2[..5], 0.6);
        assert!((yi - 3.8).abs() < TOL);
        let integral = splini(&x, &y, &y2[..5], 0.6);
        assert!((integral - (2.0 * 0.6 + 1.5 * 0.36)).abs() < TOL);
    }
}
