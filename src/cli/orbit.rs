//! `adcs orbit`: propagate an orbit and print CSV.

use super::{Failure, write_line};
use adcs_environment::{
    EclipseParams, KeplerElements, Orbit, PropagationOptions, SimTime, eclipse, frames, gmst_rad,
    orbit::sun_synchronous_inclination_rad, parse_utc, sun_gci,
};
use clap::Args;
use std::io::Write;

/// Default orbit: Infante's 500 km circular sun-synchronous orbit (thesis §3) at the mission start.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct OrbitArgs {
    /// Semi-major axis (km) (default: 500 km altitude on the WGS84 equatorial radius).
    #[arg(long, default_value_t = 6878.137)]
    a_km: f64,
    /// Eccentricity, 0 ≤ e < 1.
    #[arg(long, default_value_t = 0.0)]
    e: f64,
    /// Inclination (deg) (default: sun-synchronous for a and e, computed from J2).
    #[arg(long)]
    i_deg: Option<f64>,
    /// Right ascension of the ascending node (deg).
    #[arg(long, default_value_t = 0.0)]
    raan_deg: f64,
    /// Argument of perigee (deg).
    #[arg(long, default_value_t = 0.0)]
    argp_deg: f64,
    /// Mean anomaly at the epoch (deg).
    #[arg(long, default_value_t = 0.0)]
    m0_deg: f64,
    /// Epoch of the elements, ISO 8601 UTC.
    #[arg(long, default_value = "2019-07-10T22:15:00Z")]
    epoch: String,
    /// Output step (s).
    #[arg(long, default_value_t = 60.0)]
    step_s: f64,
    /// Duration (s) (default: about one orbit).
    #[arg(long, default_value_t = 5700.0)]
    duration_s: f64,
    /// Keep the node fixed (pure two-body motion) instead of applying the J2 drift of eq. 34.
    #[arg(long)]
    no_raan_drift: bool,
}

fn positive(name: &str, v: f64) -> Result<f64, Failure> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Failure::Input(format!(
            "--{name} is {v}; expected a finite number > 0"
        )))
    }
}

/// Most rows of one table (a 10⁷-row CSV is about 1 GB).
const MAX_ROWS: f64 = 1e7;

/// Runs the command.
pub fn run(args: &OrbitArgs) -> Result<(), Failure> {
    let epoch = parse_utc(&args.epoch).map_err(|e| Failure::Input(format!("--epoch: {e}")))?;
    let a_m = positive("a-km", args.a_km)? * 1e3;
    let step = SimTime::from_secs_f64(positive("step-s", args.step_s)?)
        .map_err(|e| Failure::Input(format!("--step-s: {e}")))?;
    let duration = SimTime::from_secs_f64(args.duration_s)
        .ok()
        .filter(|d| d.as_nanos() >= 0)
        .ok_or_else(|| {
            Failure::Input(format!(
                "--duration-s is {}; expected a finite number >= 0",
                args.duration_s
            ))
        })?;
    // A step below a nanosecond rounds to zero (no progress); a tiny step makes billions of
    // rows: bound the table.
    let rows = duration.as_nanos() as f64 / step.as_nanos().max(0) as f64;
    if step.as_nanos() <= 0 || rows > MAX_ROWS {
        return Err(Failure::Input(format!(
            "--step-s {} over --duration-s {}: {rows:.3e} rows; expected at most {MAX_ROWS:e} \
             rows (a step of at least {:.3e} s)",
            args.step_s,
            args.duration_s,
            (args.duration_s / MAX_ROWS).max(1e-9)
        )));
    }
    let inclination_rad = match args.i_deg {
        Some(i) => i.to_radians(),
        None => sun_synchronous_inclination_rad(a_m, args.e)
            .map_err(|e| Failure::Input(format!("no sun-synchronous inclination: {e}")))?,
    };
    let elements = KeplerElements {
        semi_major_axis_m: a_m,
        eccentricity: args.e,
        inclination_rad,
        raan_rad: args.raan_deg.to_radians(),
        arg_perigee_rad: args.argp_deg.to_radians(),
        mean_anomaly_rad: args.m0_deg.to_radians(),
    };
    let options = PropagationOptions {
        raan_drift: !args.no_raan_drift,
        ..PropagationOptions::default()
    };
    let orbit = Orbit::new(elements, epoch, options)
        .map_err(|e| Failure::Input(format!("orbit elements: {e}")))?;
    let shadow = EclipseParams::default();

    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    write_line(
        &mut out,
        format_args!("t_s,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,lat_deg,lon_deg,alt_km,eclipse"),
    )?;
    // Integer step counting: t_k = k·step exactly, never an accumulated float.
    let mut k: i64 = 0;
    loop {
        let t = step
            .checked_mul(k)
            .ok_or_else(|| Failure::Input("too many output steps".into()))?;
        if t > duration {
            break;
        }
        let s = orbit.state_at(t);
        let now = orbit.epoch_at(t);
        let geo =
            frames::ecef_to_geodetic(&frames::gci_to_ecef_position(&s.r_gci_m, gmst_rad(&now)));
        let dark = eclipse(&s.r_gci_m, &sun_gci(&now), &shadow).eclipse;
        write_line(
            &mut out,
            format_args!(
                "{},{:.3},{:.3},{:.3},{:.6},{:.6},{:.6},{:.6},{:.6},{:.4},{}",
                t.as_secs_f64(),
                s.r_gci_m.x,
                s.r_gci_m.y,
                s.r_gci_m.z,
                s.v_gci_m_s.x,
                s.v_gci_m_s.y,
                s.v_gci_m_s.z,
                geo.lat_rad.to_degrees(),
                geo.lon_rad.to_degrees(),
                geo.alt_m / 1e3,
                u8::from(dark)
            ),
        )?;
        k += 1;
    }
    out.flush().map_err(super::output_failure)
}
