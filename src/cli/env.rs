//! `adcs env eval`: the environment models at points read from CSV.

use super::{Failure, write_line};
use adcs_environment::{
    EclipseParams, Geodetic, eclipse, frames, gmst_rad, julian_date, parse_utc, sun_gci,
    time::{day_of_year, decimal_year, ut_seconds_of_day},
};
use adcs_geomag::{Model, ModelKind};
use adcs_nrlmsise00::{Input, Switches, evaluate};
use clap::{Args, Subcommand};
use std::io::Write;
use std::path::PathBuf;

#[derive(Debug, Subcommand)]
pub enum EnvCommand {
    /// Evaluate time, Sun, eclipse, magnetic field and atmosphere at each row of a CSV file.
    ///
    /// Input columns: `utc` (ISO 8601), `lat_deg` (geodetic), `lon_deg` (east), `alt_km` (above
    /// the WGS84 ellipsoid); optional `f107`, `f107a`, `ap` override the flags per row. Any other
    /// columns are passed through.
    ///
    /// Output: the input columns, then `jd` (Julian date, UT1 ≈ UTC), `gmst_deg` (IAU 1982),
    /// `sun_x,sun_y,sun_z` (unit vector to the Sun in GCI: mean equator and mean equinox of date,
    /// the frame in which GMST is measured), `eclipse` (1 inside the shadow cylinder with the
    /// atmospheric margin, eq. 51–52 corrected), `b_north_nT,b_east_nT,b_down_nT` (geodetic NED),
    /// `rho_kg_m3` (NRLMSISE-00 total mass density including anomalous oxygen, gtd7d) and
    /// `temp_k` (temperature at altitude).
    Eval(EvalArgs),
}

#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct EvalArgs {
    /// CSV file of points.
    #[arg(long)]
    input: PathBuf,
    /// Magnetic model: wmm2025, wmm2015v2, wmm2015, igrf14, dipole (degree 1 of IGRF-14) or
    /// none (no field columns: time, Sun, eclipse and atmosphere for epochs no model covers).
    #[arg(long, default_value = "igrf14", value_parser = magnetic_choice)]
    magnetic: MagneticChoice,
    /// F10.7 solar flux of the previous day (sfu).
    #[arg(long, default_value_t = 150.0)]
    f107: f64,
    /// 81-day average F10.7 (sfu).
    #[arg(long, default_value_t = 150.0)]
    f107a: f64,
    /// Daily Ap geomagnetic index.
    #[arg(long, default_value_t = 4.0)]
    ap: f64,
}

/// `--magnetic`: a model, or none.
#[derive(Debug, Clone, Copy)]
pub struct MagneticChoice(Option<ModelKind>);

fn magnetic_choice(s: &str) -> Result<MagneticChoice, String> {
    if s == "none" {
        return Ok(MagneticChoice(None));
    }
    s.parse::<ModelKind>()
        .map(|k| MagneticChoice(Some(k)))
        .map_err(|e| format!("{e}; expected wmm2025, wmm2015v2, wmm2015, igrf14, dipole or none"))
}

/// Runs the command.
pub fn run(cmd: &EnvCommand) -> Result<(), Failure> {
    match cmd {
        EnvCommand::Eval(args) => eval(args),
    }
}

/// Index of a required column, or an error naming the file and what the header holds.
fn column(file: &str, header: &csv::StringRecord, name: &str) -> Result<usize, Failure> {
    header.iter().position(|h| h.trim() == name).ok_or_else(|| {
        let have: Vec<&str> = header.iter().collect();
        Failure::Input(format!(
            "{file}: missing column `{name}` (the header has: {})",
            have.join(",")
        ))
    })
}

fn number(file: &str, line: u64, field: &str, text: &str) -> Result<f64, Failure> {
    text.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| {
            Failure::Input(format!(
                "{file}: line {line}: column `{field}` is `{text}`; expected a finite number"
            ))
        })
}

fn eval(args: &EvalArgs) -> Result<(), Failure> {
    let file = args.input.display().to_string();
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(&args.input)
        .map_err(|e| Failure::Input(format!("{file}: {e}")))?;
    let header = reader
        .headers()
        .map_err(|e| Failure::Input(format!("{file}: header: {e}")))?
        .clone();
    let utc_col = column(&file, &header, "utc")?;
    let lat_col = column(&file, &header, "lat_deg")?;
    let lon_col = column(&file, &header, "lon_deg")?;
    let alt_col = column(&file, &header, "alt_km")?;
    let optional = |name: &str| header.iter().position(|h| h == name);
    let (f107_col, f107a_col, ap_col) = (optional("f107"), optional("f107a"), optional("ap"));
    let shadow = EclipseParams::default();

    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    write_line(
        &mut out,
        format_args!(
            "{},jd,gmst_deg,sun_x,sun_y,sun_z,eclipse,b_north_nT,b_east_nT,b_down_nT,rho_kg_m3,temp_k",
            header.iter().collect::<Vec<_>>().join(",")
        ),
    )?;
    for record in reader.records() {
        let record = record.map_err(|e| Failure::Input(format!("{file}: {e}")))?;
        let line = record.position().map_or(0, |p| p.line());
        let field = |i: usize| record.get(i).unwrap_or("");
        let epoch = parse_utc(field(utc_col))
            .map_err(|e| Failure::Input(format!("{file}: line {line}: column `utc`: {e}")))?;
        let lat_deg = number(&file, line, "lat_deg", field(lat_col))?;
        let lon_deg = number(&file, line, "lon_deg", field(lon_col))?;
        let alt_km = number(&file, line, "alt_km", field(alt_col))?;
        if lat_deg.abs() > 90.0 {
            return Err(Failure::Input(format!(
                "{file}: line {line}: column `lat_deg` is {lat_deg}; expected a latitude in [-90, 90]"
            )));
        }
        let per_row = |col: Option<usize>, name: &str, default: f64| match col {
            Some(c) if !field(c).is_empty() => number(&file, line, name, field(c)),
            _ => Ok(default),
        };
        let f107 = per_row(f107_col, "f107", args.f107)?;
        let f107a = per_row(f107a_col, "f107a", args.f107a)?;
        let ap = per_row(ap_col, "ap", args.ap)?;

        let jd = julian_date(&epoch);
        let gmst = gmst_rad(&epoch);
        let sun = sun_gci(&epoch);
        let geo = Geodetic {
            lat_rad: lat_deg.to_radians(),
            lon_rad: lon_deg.to_radians(),
            alt_m: alt_km * 1e3,
        };
        let r_gci = frames::ecef_to_gci_position(&frames::geodetic_to_ecef(&geo), gmst);
        let dark = eclipse(&r_gci, &sun, &shadow).eclipse;

        let year = decimal_year(&epoch);
        // Empty field columns when no model is asked for (`--magnetic none`).
        let b_ned = match args.magnetic.0 {
            Some(kind) => {
                let model = Model::from_kind(kind, year)
                    .map_err(|e| Failure::Input(format!("{file}: line {line}: {e}")))?;
                let b = model
                    .field_ned(
                        &adcs_geomag::Geodetic::from_degrees(lat_deg, lon_deg, alt_km * 1e3),
                        year,
                    )
                    .map_err(|e| Failure::Input(format!("{file}: line {line}: {e}")))?;
                format!("{:.3},{:.3},{:.3}", b.x_nt(), b.y_nt(), b.z_nt())
            }
            None => ",,".to_string(),
        };

        // Day of year as the integer day number (1 = 1 January) the model expects.
        let doy = day_of_year(&epoch).floor() as u16;
        let atmosphere = evaluate(
            &Input::new(
                doy,
                ut_seconds_of_day(&epoch),
                alt_km,
                lat_deg,
                lon_deg,
                f107a,
                f107,
                ap,
            ),
            &Switches::default(),
        )
        .map_err(|e| Failure::Input(format!("{file}: line {line}: atmosphere: {e}")))?;

        write_line(
            &mut out,
            format_args!(
                "{},{:.9},{:.9},{:.9},{:.9},{:.9},{},{b_ned},{:.6e},{:.3}",
                record.iter().collect::<Vec<_>>().join(","),
                jd.jd(),
                gmst.to_degrees(),
                sun.unit_gci.x,
                sun.unit_gci.y,
                sun.unit_gci.z,
                u8::from(dark),
                atmosphere.rho_kg_m3(),
                atmosphere.t_alt_k()
            ),
        )?;
    }
    out.flush().map_err(super::output_failure)
}
