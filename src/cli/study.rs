//! `adcs study`: the control studies of thesis §10.3–10.4 that are not closed-loop runs of the
//! whole flight software.
//!
//! # `adcs study detumble` — table 8, figs 63–64
//! Each of the five detumbling laws of [`adcs_control::detumble`] flies the plant of
//! `scenarios/detumble_table8.toml` (all physics from `adcs-plant`: orbit, WMM field, gravity
//! gradient and aerodynamics, the coarse gyro and magnetometer models) from
//! `ω₀ = 0.05 rad/s` per axis until the true `‖ω‖` reaches 0.02 rad/s (§10.3). The law runs on the
//! magnetometer–torquer–dither cycle of the scenario's `[control.duty_cycle]` (default §10.3's 2 s / 2 s / 1 s): the two
//! magnetometer samples of the measure window give `Ḃ` (eq. 168, 1 s apart), the command is
//! computed at the first actuation step and held for the 2 s window, the dither step commands
//! no dipole. Gains are table 8's multiples of `k*` (eq. 169) computed from the scenario's
//! orbit and its smallest principal inertia (the panels stowed, as at separation).
//!
//! **Power model** (the thesis reports energy only as "kJ × c", an unknown constant): a coil's
//! power is ohmic, `P = R I²`, and its dipole is `m = N I A`, so `P = c Σᵢ mᵢ²` with one
//! constant `c` \[W/(A m²)²\] for three identical coils; energy is `c Σ mᵢ² Δt` summed over the
//! actuation steps, reported in kJ × c with `c = 1 W/(A m²)²`. The dither is not counted.
//!
//! # `adcs study desat` — figs 65–66 and eq. 175
//! A reduced model, stated: the attitude is held exactly in LVLH by the wheels (ideal
//! regulation), so the wheels' body-frame momentum obeys `Ḣ_w = L_ext − ω_LI × (J ω_LI + H_w)`
//! with `ω_LI` the LVLH rate (the inertial momentum is conserved but seen from a rotating
//! frame) and `L_ext` the magnetorquer torque. The field is WMM2015v2 along the scenario's
//! orbit. Magnetic desaturation (eq. 172–174, unit-consistent form of
//! [`adcs_control::momentum`]) starts from `‖H_w‖ = 0.5 N m s` and runs until 0.005 N m s for
//! gains 0.25k'…5k' on the same duty cycle; energy as above.
//!
//! Attitude desaturation (eq. 175, proposed by the thesis and never implemented) dumps only the
//! pitch component: the body is pitched by `θ = −k H_w,y` (clamped to ±5°), and the pitch
//! torque of gravity gradient plus aerodynamics at that pitch ([`pitch_study`], the figs 21–24
//! model) changes `H_w,y` exactly (`Ḣ_y = τ_y(θ)`, the LVLH rate is along y). It is compared
//! with magnetic desaturation of the same pitch momentum: time to 0.005 N m s and coil energy.
//!
//! # Limitations
//! - Detumbling ignores the coil dither's small mean dipole (zero is commanded).
//! - The desaturation model has no wheel limits: the thesis' 0.5 N m s exceeds what Infante's
//!   four 83.9 mN m s wheels can hold (docs/DIFFERENCES.md), so the study treats the wheels as
//!   an ideal momentum store, as the thesis' figure must have.
//! - The attitude law uses a static atmosphere at a fixed density (`--density-kg-m3`).

use super::{Failure, csv_sink, plot_failure, save_figure, write_line};
use adcs_actuators::magnetorquer::DutyPhase;
use adcs_control::detumble::{DetumbleLaw, DipoleLimits, DutyCycle, Table8Row, k_star_nms};
use adcs_control::momentum::{AttitudeDesaturation, k_prime_per_s, magnetic_desaturation_dipole};
use adcs_disturbances::study::{PitchStudyInput, pitch_study};
use adcs_environment::SimTime;
use adcs_environment::frames::{
    gci_to_ecef_matrix, gci_to_ecef_position, gci_to_lvlh, lvlh_angular_velocity_lvlh,
};
use adcs_environment::time::decimal_year;
use adcs_messages::SensorFrame;
use adcs_plant::Plant;
use adcs_plot::{Axis, Figure, LegendPos, LineStyle, Panel, RefLine, Series};
use adcs_scenario::Scenario;
use clap::{Args, Subcommand};
use nalgebra::{Matrix3, Vector3};
use serde_json::json;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The detumbling scenario, embedded (a file given with `--scenario` replaces it).
const DETUMBLE_SCENARIO: &str = include_str!("../../scenarios/detumble_table8.toml");

/// §10.3: detumbling ends at `‖ω‖ = 0.02 rad/s`.
pub const DETUMBLE_STOP_RAD_S: f64 = 0.02;
/// Figs 65–66: the wheels start with 0.5 N m s …
pub const DESAT_START_NMS: f64 = 0.5;
/// … and desaturation ends at 0.005 N m s.
pub const DESAT_STOP_NMS: f64 = 0.005;
/// The desaturation gains of figs 65–66, as multiples of `k'`.
pub const DESAT_GAIN_FACTORS: [f64; 5] = [0.25, 0.5, 1.0, 2.0, 5.0];
/// Largest pitch offset of the attitude desaturation \[deg\]: a tenth of the 5° stand-by
/// requirement's margin is not enough torque, the full 5° is what stand-by allows (thesis §3).
pub const ATTITUDE_DESAT_MAX_PITCH_DEG: f64 = 5.0;

/// The studies.
#[derive(Debug, Subcommand)]
pub enum StudyCommand {
    /// Table 8: the five detumbling laws from 0.05 rad/s per axis to ‖ω‖ = 0.02 rad/s, time and
    /// energy beside the thesis' numbers (figs 63–64).
    Detumble(DetumbleArgs),
    /// Figs 65–66: magnetic desaturation of 0.5 N m s for gains 0.25k'…5k', and the attitude
    /// desaturation of eq. 175 compared with it.
    Desat(DesatArgs),
}

/// `adcs study detumble`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct DetumbleArgs {
    /// Scenario (default: the embedded scenarios/detumble_table8.toml).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Give up on a law after this much simulated time (s).
    #[arg(long, default_value_t = 60_000.0)]
    max_s: f64,
    /// How a dipole command beyond the coil limits is saturated: each coil clamped on its own
    /// (`per-axis`, keeps the sign of every component) or the whole vector scaled
    /// (`scaled`, keeps its direction).
    #[arg(long, value_enum, default_value = "per-axis")]
    saturation: Saturation,
    /// Write the ‖ω‖ and energy histories (every 10 s) to this CSV file.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Draw figs 63–64 to this file (.svg or .png).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// Dipole saturation rule of the detumbling study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Saturation {
    /// Each coil clamps to its own limit (component signs kept).
    PerAxis,
    /// The vector is scaled until every component is within its limit (direction kept).
    Scaled,
}

/// `adcs study desat`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct DesatArgs {
    /// Scenario for the orbit, field model and inertia (default: the detumbling scenario,
    /// with the panels deployed).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Give up after this much simulated time (s).
    #[arg(long, default_value_t = 200_000.0)]
    max_s: f64,
    /// Attitude-desaturation gain k of eq. 175 (deg per N m s of pitch momentum).
    #[arg(long, default_value_t = 500.0)]
    attitude_gain_deg_per_nms: f64,
    /// Atmospheric density for the attitude desaturation's aerodynamic torque (kg/m³).
    #[arg(long, default_value_t = 1e-12)]
    density_kg_m3: f64,
    /// Write the momentum and energy histories (every 10 s) to this CSV file.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Draw figs 65–66 to this file (.svg or .png).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs a study.
pub fn run(cmd: &StudyCommand) -> Result<(), Failure> {
    match cmd {
        StudyCommand::Detumble(a) => detumble(a),
        StudyCommand::Desat(a) => desat(a),
    }
}

fn load(path: Option<&Path>) -> Result<Scenario, Failure> {
    let (name, text) = match path {
        Some(p) => (
            p.display().to_string(),
            std::fs::read_to_string(p)
                .map_err(|e| Failure::Input(format!("{}: {e}", p.display())))?,
        ),
        None => (
            "scenarios/detumble_table8.toml (embedded)".to_string(),
            DETUMBLE_SCENARIO.to_string(),
        ),
    };
    Scenario::parse(&name, &text).map_err(|e| Failure::Input(e.to_string()))
}

fn check_duration(flag: &str, v: f64) -> Result<u64, Failure> {
    if v.is_finite() && v > 0.0 && v <= 1e7 {
        Ok(v as u64)
    } else {
        Err(Failure::Input(format!(
            "{flag} is {v}; expected a duration in (0, 1e7] s"
        )))
    }
}

/// Orbit rate `|r × v|/r²` \[rad/s\] and inclination \[rad\] of the scenario's initial orbit.
fn orbit_rate_and_inclination(s: &Scenario) -> Result<(f64, f64), Failure> {
    let setup = s.plant_setup().map_err(Failure::Input)?;
    let st = setup.orbit.state_at(SimTime::ZERO);
    let h = st.r_gci_m.cross(&st.v_gci_m_s);
    let r2 = st.r_gci_m.norm_squared();
    Ok((h.norm() / r2, (h.z / h.norm()).acos()))
}

fn min_principal_inertia(j: &[[f64; 3]; 3]) -> f64 {
    Matrix3::from_fn(|i, c| j[i][c])
        .symmetric_eigenvalues()
        .min()
}

/// `(t_s, value, energy kJ×c)` samples every 10 s.
type Trace = Vec<(f64, f64, f64)>;

/// One row of table 8.
#[derive(Debug, Clone)]
struct DetumbleResult {
    row: Table8Row,
    name: &'static str,
    gain: &'static str,
    /// Time to `‖ω‖ ≤ 0.02 rad/s` \[s\]; `None` if not reached.
    time_s: Option<f64>,
    energy_kj_c: f64,
    /// `(t_s, ‖ω‖, energy kJ×c)` every 10 s.
    trace: Vec<(f64, f64, f64)>,
}

/// Table 8 as printed: `(law, gain, φ, time s, energy kJ×c)`.
const TABLE8: [(Table8Row, &str, &str, f64, f64); 5] = [
    (
        Table8Row::GyroStatic,
        "gyro feedback, static gain",
        "0.75k*",
        20174.0,
        10.88,
    ),
    (
        Table8Row::GyroDynamic,
        "gyro feedback, dynamic gain",
        "k*, φ=12",
        20228.0,
        10.48,
    ),
    (
        Table8Row::BdotStatic,
        "B-dot, static gain",
        "k*",
        22233.0,
        11.54,
    ),
    (
        Table8Row::BdotDynamic,
        "B-dot, dynamic gain",
        "1.5k*, φ=12",
        22206.0,
        11.35,
    ),
    (Table8Row::BangBang, "bang-bang", "∞", 21618.0, 15.15),
];

/// The clean field sample of a frame: outer magnetometer when valid, else inner.
fn field_sample(f: &SensorFrame) -> Option<Vector3<f64>> {
    if f.valid & SensorFrame::VALID_MAG_OUTER != 0 {
        Some(Vector3::from(f.mag_outer_t))
    } else if f.valid & SensorFrame::VALID_MAG_INNER != 0 {
        Some(Vector3::from(f.mag_inner_t))
    } else {
        None
    }
}

/// `c Σ mᵢ²` with `c = 1 W/(A m²)²` (module doc) \[W/c\].
fn coil_power_w_per_c(m: &Vector3<f64>) -> f64 {
    m.norm_squared()
}

/// The magnetorquer node's duty cycle (`[control.duty_cycle]`) and the coils' limits
/// (`[devices.magnetorquers]`) of the study's scenario: the same the closed-loop runs fly.
struct Coils {
    duty: DutyCycle,
    limits: DipoleLimits,
}

fn coils(scenario: &Scenario) -> Result<Coils, Failure> {
    Ok(Coils {
        duty: DutyCycle::new(&scenario.control.duty_cycle)
            .map_err(|e| Failure::Input(format!("[control.duty_cycle]: {e}")))?,
        limits: DipoleLimits {
            max_a_m2: Vector3::from(scenario.devices.magnetorquers.max_dipole_am2),
        },
    })
}

fn detumble_one(
    scenario: &Scenario,
    law: &DetumbleLaw,
    saturation: Saturation,
    max_steps: u64,
) -> Result<(Option<f64>, f64, Trace), Failure> {
    let setup = scenario.plant_setup().map_err(Failure::Input)?;
    let dt_s = setup.dt_s;
    let mut plant = Plant::new(setup).map_err(|e| Failure::Input(e.to_string()))?;
    let Coils { duty, limits } = coils(scenario)?;
    let dt_ns = (dt_s * 1e9).round() as u64;
    let mut samples: Vec<(u64, Vector3<f64>)> = Vec::new();
    let mut held = Vector3::zeros();
    let mut energy_j_c = 0.0;
    let mut trace = Vec::new();
    for k in 0..max_steps {
        let (frame, _, truth) = plant.sense().map_err(|e| Failure::Run(e.to_string()))?;
        let t_s = k as f64 * dt_s;
        let w = Vector3::from(truth.omega_true_b_rad_s).norm();
        if k % 10 == 0 {
            trace.push((t_s, w, energy_j_c * 1e-3));
        }
        if w <= DETUMBLE_STOP_RAD_S {
            trace.push((t_s, w, energy_j_c * 1e-3));
            return Ok((Some(t_s), energy_j_c * 1e-3, trace));
        }
        let info = duty
            .phase_info_at(k * dt_ns)
            .map_err(|e| Failure::Run(e.to_string()))?;
        let dipole = match info.phase {
            DutyPhase::Measure => {
                if info.elapsed_ns == 0 {
                    samples.clear();
                }
                if let Some(b) = field_sample(&frame) {
                    samples.push((k * dt_ns, b));
                }
                None
            }
            DutyPhase::Actuate => {
                if info.elapsed_ns == 0 {
                    held = command(law, &frame, &samples, &limits, saturation);
                }
                Some(held)
            }
            DutyPhase::Dither => None,
        };
        if let Some(m) = &dipole {
            energy_j_c += coil_power_w_per_c(m) * dt_s;
        }
        plant
            .advance(&[], dipole)
            .map_err(|e| Failure::Run(e.to_string()))?;
    }
    Ok((None, energy_j_c * 1e-3, trace))
}

/// The law's saturated dipole from the measure window's samples; zero when an input is missing
/// (for example a magnetometer sample lost), as the flight software would.
fn command(
    law: &DetumbleLaw,
    frame: &SensorFrame,
    samples: &[(u64, Vector3<f64>)],
    limits: &DipoleLimits,
    saturation: Saturation,
) -> Vector3<f64> {
    let Some((t_now, b_now)) = samples.last() else {
        return Vector3::zeros();
    };
    let prev = samples.len().checked_sub(2).map(|i| samples[i]);
    let dt_s = prev.map_or(1.0, |(t0, _)| (t_now - t0) as f64 * 1e-9);
    let gyro = (frame.valid & SensorFrame::VALID_GYRO_COARSE != 0)
        .then(|| Vector3::from(frame.gyro_coarse_rad_s));
    // Per axis: the law's unsaturated command (limits far beyond any command), then each coil
    // clamped; bang-bang is at the limits either way.
    let unbounded = DipoleLimits {
        max_a_m2: Vector3::repeat(UNBOUNDED_DIPOLE_A_M2),
    };
    let law_limits = match (saturation, law) {
        (Saturation::PerAxis, DetumbleLaw::BangBang) | (Saturation::Scaled, _) => limits,
        (Saturation::PerAxis, _) => &unbounded,
    };
    let m = law
        .dipole(
            gyro.as_ref(),
            b_now,
            prev.as_ref().map(|(_, b)| b),
            dt_s,
            law_limits,
        )
        .unwrap_or_else(|_| Vector3::zeros());
    Vector3::from_fn(|i, _| m[i].clamp(-limits.max_a_m2[i], limits.max_a_m2[i]))
}

/// A dipole limit no law command reaches \[A m²\] (the commands are ~10 A m² at most here).
const UNBOUNDED_DIPOLE_A_M2: f64 = 1e12;

fn detumble(args: &DetumbleArgs) -> Result<(), Failure> {
    let scenario = load(args.scenario.as_deref())?;
    let max_steps = check_duration("--max-s", args.max_s)?;
    let (w0, inc) = orbit_rate_and_inclination(&scenario)?;
    let j = if scenario.spacecraft.deployed {
        &scenario.spacecraft.inertia_deployed_kg_m2
    } else {
        &scenario.spacecraft.inertia_stowed_kg_m2
    };
    let j_min = min_principal_inertia(j);
    let k_star = k_star_nms(w0, inc, j_min).map_err(|e| Failure::Input(e.to_string()))?;
    // The coarse gyro's range is the largest rate the sensors report (eq. 171).
    let omega_max = scenario
        .devices
        .sensors
        .suite()
        .gyro_coarse
        .map_or(2000f64.to_radians(), |g| g.max_rate_rad_per_s);
    let mut results = Vec::new();
    for (row, name, gain, _, _) in TABLE8 {
        let law = DetumbleLaw::table8(row, k_star, omega_max);
        let (time_s, energy_kj_c, trace) =
            detumble_one(&scenario, &law, args.saturation, max_steps)?;
        results.push(DetumbleResult {
            row,
            name,
            gain,
            time_s,
            energy_kj_c,
            trace,
        });
    }
    if let Some(p) = &args.csv {
        let mut out = csv_sink(Some(p))?;
        write_line(&mut out, format_args!("law,t_s,omega_rad_s,energy_kj_c"))?;
        for r in &results {
            for (t, w, e) in &r.trace {
                write_line(&mut out, format_args!("{:?},{t},{w:.6e},{e:.6e}", r.row))?;
            }
        }
        out.flush().map_err(|e| Failure::Run(e.to_string()))?;
    }
    if let Some(p) = &args.plot {
        // The five |ω| curves lie on each other, wobbling at the tumbling rate: plot their
        // one-orbit running means, and each law's difference from the first law's, so the laws
        // can be told apart (line styles as well as colours).
        const ORBIT_S: f64 = 5670.0;
        let styles = [LineStyle::Solid, LineStyle::Dashed, LineStyle::Dotted];
        let mean = |trace: &[(f64, f64, f64)]| -> Vec<f64> {
            let mut out = Vec::with_capacity(trace.len());
            let mut sum = 0.0;
            let mut start = 0;
            for (k, x) in trace.iter().enumerate() {
                sum += x.1;
                while x.0 - trace[start].0 > ORBIT_S {
                    sum -= trace[start].1;
                    start += 1;
                }
                out.push((sum / (k + 1 - start) as f64).to_degrees());
            }
            out
        };
        let hours = Axis::linear("t [h]");
        let mut top = Panel::new(
            hours.clone(),
            Axis::linear("|ω|, one-orbit running mean [°/s]"),
        );
        let mut middle = Panel::new(
            hours.clone(),
            Axis::linear("mean |ω| − that of the first law [°/s]"),
        )
        .ref_line(RefLine::horizontal(0.0).map_err(plot_failure)?)
        .legend(LegendPos::None);
        let mut bottom = Panel::new(hours, Axis::linear("energy [kJ x c]")).legend(LegendPos::None);
        let reference = results.first().map(|r| mean(&r.trace)).unwrap_or_default();
        for (k, r) in results.iter().enumerate() {
            let t: Vec<f64> = r.trace.iter().map(|x| x.0 / 3600.0).collect();
            let w = mean(&r.trace);
            let d: Vec<f64> = w.iter().zip(&reference).map(|(a, b)| a - b).collect();
            let e: Vec<f64> = r.trace.iter().map(|x| x.2).collect();
            let style = |s: Series| -> Result<Series, Failure> {
                s.line(styles[k % styles.len()])
                    .width_px(2.0)
                    .map_err(plot_failure)
            };
            top = top.series(style(
                Series::new(r.name, t.clone(), w).map_err(plot_failure)?,
            )?);
            middle = middle.series(style(
                Series::new(r.name, t[..d.len()].to_vec(), d).map_err(plot_failure)?,
            )?);
            bottom = bottom.series(style(Series::new(r.name, t, e).map_err(plot_failure)?)?);
        }
        let fig = Figure::new(900, 1000, "Detumbling (thesis figs 63-64, table 8)")
            .map_err(plot_failure)?
            .panel(top)
            .panel(middle)
            .panel(bottom);
        save_figure(&fig, p)?;
    }
    let mut out = std::io::stdout().lock();
    if args.json {
        let rows: Vec<_> = results
            .iter()
            .zip(TABLE8)
            .map(|(r, (_, _, _, t8, e8))| {
                json!({
                    "law": format!("{:?}", r.row),
                    "name": r.name,
                    "gain": r.gain,
                    "time_s": r.time_s,
                    "energy_kj_c": r.energy_kj_c,
                    "thesis_time_s": t8,
                    "thesis_energy_kj_c": e8,
                })
            })
            .collect();
        let doc = json!({
            "k_star_nms": k_star,
            "j_min_kg_m2": j_min,
            "orbit_rate_rad_s": w0,
            "inclination_deg": inc.to_degrees(),
            "omega_max_rad_s": omega_max,
            "stop_rad_s": DETUMBLE_STOP_RAD_S,
            "saturation": format!("{:?}", args.saturation),
            "power_model": "P = c·Σ m_i² during actuation (ohmic coils), c = 1 W/(A m²)²",
            "rows": rows,
        });
        write_line(&mut out, format_args!("{doc:#}"))?;
    } else {
        write_line(
            &mut out,
            format_args!(
                "k* = 2ω0(1+sin i)J_min = {k_star:.4e} N m s (ω0 = {w0:.4e} rad/s, i = {:.2}°, J_min = {j_min:.3} kg m²)",
                inc.to_degrees()
            ),
        )?;
        write_line(
            &mut out,
            format_args!(
                "{:<30} {:>12} {:>10} {:>12} {:>12} {:>12}",
                "law", "gain", "time [s]", "thesis [s]", "E [kJ×c]", "thesis"
            ),
        )?;
        for (r, (_, _, _, t8, e8)) in results.iter().zip(TABLE8) {
            let t = r
                .time_s
                .map_or("not reached".to_string(), |t| format!("{t:.0}"));
            write_line(
                &mut out,
                format_args!(
                    "{:<30} {:>12} {:>10} {:>12.0} {:>12.3} {:>12.2}",
                    r.name, r.gain, t, t8, r.energy_kj_c, e8
                ),
            )?;
        }
    }
    Ok(())
}

/// The LVLH frame along the orbit: `(A_LI, ω_LI in LVLH)` at time `t`.
fn lvlh_at(
    setup: &adcs_plant::PlantSetup,
    t: SimTime,
) -> Result<(Matrix3<f64>, Vector3<f64>), Failure> {
    let st = setup.orbit.state_at(t);
    let a = gci_to_lvlh(&st.r_gci_m, &st.v_gci_m_s)
        .ok_or_else(|| Failure::Run("degenerate orbit state".into()))?;
    let w = lvlh_angular_velocity_lvlh(&st.r_gci_m, &st.v_gci_m_s)
        .ok_or_else(|| Failure::Run("degenerate orbit state".into()))?;
    Ok((a, w))
}

/// Outcome of one desaturation run.
#[derive(Debug, Clone)]
struct DesatResult {
    label: String,
    time_s: Option<f64>,
    energy_kj_c: f64,
    /// `(t_s, ‖H_w‖, energy)` every 10 s.
    trace: Vec<(f64, f64, f64)>,
}

/// Magnetic desaturation of `h0` (body frame) with gain `k` \[1/s\] on the duty cycle, under
/// the reduced model of the module doc; `‖H_w‖` or only `|H_w,y|` is the stop criterion.
fn magnetic_desat(
    setup: &adcs_plant::PlantSetup,
    model: &adcs_geomag::Model,
    coils: &Coils,
    h0: Vector3<f64>,
    k_per_s: f64,
    max_steps: u64,
    label: String,
) -> Result<DesatResult, Failure> {
    let dt_s = setup.dt_s;
    let dt_ns = (dt_s * 1e9).round() as u64;
    let inertia = &if setup.deployed {
        setup.inertia_deployed_b
    } else {
        setup.inertia_stowed_b
    };
    let (duty, limits) = (coils.duty, &coils.limits);
    let mut h = h0;
    let mut held = Vector3::zeros();
    let mut energy = 0.0;
    let mut trace = Vec::new();
    for k in 0..max_steps {
        let t = SimTime::from_nanos((k * dt_ns) as i64);
        if k % 10 == 0 {
            trace.push((k as f64 * dt_s, h.norm(), energy * 1e-3));
        }
        if h.norm() <= DESAT_STOP_NMS {
            trace.push((k as f64 * dt_s, h.norm(), energy * 1e-3));
            return Ok(DesatResult {
                label,
                time_s: Some(k as f64 * dt_s),
                energy_kj_c: energy * 1e-3,
                trace,
            });
        }
        let (a_li, w_l) = lvlh_at(setup, t)?;
        let info = duty
            .phase_info_at(k * dt_ns)
            .map_err(|e| Failure::Run(e.to_string()))?;
        // The field is evaluated only while the coils act (the costly part of a step).
        let (m, l_mag) = match info.phase {
            DutyPhase::Actuate => {
                let b_b = a_li * field_gci(setup, model, t)?;
                if info.elapsed_ns == 0 {
                    held = magnetic_desaturation_dipole(k_per_s, &h, &b_b)
                        .map(|m| limits.saturate(&m))
                        .unwrap_or_else(|_| Vector3::zeros());
                }
                (held, held.cross(&b_b))
            }
            DutyPhase::Measure | DutyPhase::Dither => (Vector3::zeros(), Vector3::zeros()),
        };
        energy += coil_power_w_per_c(&m) * dt_s;
        // Ḣ_w = m × B − ω × (Jω + H_w), body = LVLH; one RK2 (midpoint) step: the field and
        // the rotation change slowly over 1 s.
        let f = |h: &Vector3<f64>| l_mag - w_l.cross(&(inertia * w_l + h));
        let mid = h + f(&h) * (0.5 * dt_s);
        h += f(&mid) * dt_s;
    }
    Ok(DesatResult {
        label,
        time_s: None,
        energy_kj_c: energy * 1e-3,
        trace,
    })
}

fn field_gci(
    setup: &adcs_plant::PlantSetup,
    model: &adcs_geomag::Model,
    t: SimTime,
) -> Result<Vector3<f64>, Failure> {
    let st = setup.orbit.state_at(t);
    let epoch = setup.orbit.epoch_at(t);
    // As the plant: the model in ECEF at the epoch's decimal year, rotated by GMST.
    let gmst = adcs_environment::gmst_rad(&epoch);
    let r_ecef = gci_to_ecef_position(&st.r_gci_m, gmst);
    let b_ecef = model
        .field_ecef(&r_ecef, decimal_year(&epoch))
        .map_err(|e| Failure::Run(e.to_string()))?;
    Ok(gci_to_ecef_matrix(gmst).transpose() * b_ecef)
}

fn desat(args: &DesatArgs) -> Result<(), Failure> {
    let mut scenario = load(args.scenario.as_deref())?;
    if args.scenario.is_none() {
        scenario.spacecraft.deployed = true;
    }
    let max_steps = check_duration("--max-s", args.max_s)?;
    if !(args.density_kg_m3.is_finite() && args.density_kg_m3 >= 0.0) {
        return Err(Failure::Input(format!(
            "--density-kg-m3 is {}; expected a finite number >= 0",
            args.density_kg_m3
        )));
    }
    let setup = scenario.plant_setup().map_err(Failure::Input)?;
    let model = adcs_geomag::Model::from_kind(setup.magnetic_model, decimal_year(&setup.start))
        .map_err(|e| Failure::Input(e.to_string()))?;
    let inertia = if setup.deployed {
        setup.inertia_deployed_b
    } else {
        setup.inertia_stowed_b
    };
    let (w0, inc) = orbit_rate_and_inclination(&scenario)?;
    let k_prime = k_prime_per_s(w0, inc).map_err(|e| Failure::Input(e.to_string()))?;
    // Figs 65–66: 0.5 N m s absorbed from a tumble; its direction is not given: equal parts on
    // the three body axes.
    let h0 = Vector3::new(1.0, 1.0, 1.0).normalize() * DESAT_START_NMS;
    let coils = coils(&scenario)?;
    let mut results = Vec::new();
    for f in DESAT_GAIN_FACTORS {
        results.push(magnetic_desat(
            &setup,
            &model,
            &coils,
            h0,
            f * k_prime,
            max_steps,
            format!("magnetic {f}k'"),
        )?);
    }
    // Eq. 175 against magnetic desaturation on the same pitch momentum.
    let h_pitch0 = Vector3::new(0.0, 0.05, 0.0);
    let mag_pitch = magnetic_desat(
        &setup,
        &model,
        &coils,
        h_pitch0,
        k_prime,
        max_steps,
        "magnetic k', pitch momentum 0.05 N m s".into(),
    )?;
    let att = attitude_desat(&scenario, &inertia, args, h_pitch0.y, max_steps)?;

    if let Some(p) = &args.csv {
        let mut out = csv_sink(Some(p))?;
        write_line(&mut out, format_args!("case,t_s,h_wheels_nms,energy_kj_c"))?;
        for r in results.iter().chain([&mag_pitch, &att.0]) {
            for (t, h, e) in &r.trace {
                write_line(&mut out, format_args!("{},{t},{h:.6e},{e:.6e}", r.label))?;
            }
        }
        out.flush().map_err(|e| Failure::Run(e.to_string()))?;
    }
    if let Some(p) = &args.plot {
        let mut top = Panel::new(Axis::linear("t [s]"), Axis::log10("|H_w| [N m s]"));
        let mut bottom = Panel::new(Axis::linear("t [s]"), Axis::linear("energy [kJ x c]"));
        for r in &results {
            let t: Vec<f64> = r.trace.iter().map(|x| x.0).collect();
            let h: Vec<f64> = r.trace.iter().map(|x| x.1).collect();
            let e: Vec<f64> = r.trace.iter().map(|x| x.2).collect();
            top = top.series(Series::new(&r.label, t.clone(), h).map_err(plot_failure)?);
            bottom = bottom.series(Series::new(&r.label, t, e).map_err(plot_failure)?);
        }
        let fig = Figure::new(900, 700, "Magnetic desaturation (thesis figs 65-66)")
            .map_err(plot_failure)?
            .panel(top)
            .panel(bottom);
        save_figure(&fig, p)?;
    }
    let row = |r: &DesatResult| json!({"case": r.label, "time_s": r.time_s, "energy_kj_c": r.energy_kj_c});
    let mut out = std::io::stdout().lock();
    if args.json {
        let doc = json!({
            "k_prime_per_s": k_prime,
            "start_nms": DESAT_START_NMS,
            "stop_nms": DESAT_STOP_NMS,
            "magnetic": results.iter().map(row).collect::<Vec<_>>(),
            "pitch_comparison": {
                "start_nms": h_pitch0.y,
                "magnetic": row(&mag_pitch),
                "attitude": row(&att.0),
                "attitude_gain_deg_per_nms": args.attitude_gain_deg_per_nms,
                "torque_at_zero_pitch_nm": att.1,
                "torque_slope_nm_per_deg": att.2,
            },
            "power_model": "P = c·Σ m_i² during actuation (ohmic coils), c = 1 W/(A m²)²",
        });
        write_line(&mut out, format_args!("{doc:#}"))?;
    } else {
        write_line(
            &mut out,
            format_args!("k' = ω0(1+sin i) = {k_prime:.4e} 1/s"),
        )?;
        for r in results.iter().chain([&mag_pitch, &att.0]) {
            let t = r
                .time_s
                .map_or("not reached".to_string(), |t| format!("{t:.0} s"));
            write_line(
                &mut out,
                format_args!("{:<45} {:>14} {:>10.4} kJ×c", r.label, t, r.energy_kj_c),
            )?;
        }
    }
    Ok(())
}

/// Eq. 175 on the pitch momentum: returns the run, `τ_y(0)` and `∂τ_y/∂θ` \[N m/deg\].
fn attitude_desat(
    scenario: &Scenario,
    inertia: &Matrix3<f64>,
    args: &DesatArgs,
    h_y0_nms: f64,
    max_steps: u64,
) -> Result<(DesatResult, f64, f64), Failure> {
    let alt_m = match &scenario.orbit {
        adcs_scenario::OrbitSpec::SunSynchronous { altitude_km, .. } => altitude_km * 1e3,
        _ => {
            return Err(Failure::Input(
                "attitude desaturation needs a circular sun_synchronous orbit".into(),
            ));
        }
    };
    let mut geometry = scenario
        .spacecraft
        .geometry
        .unwrap_or_else(|| adcs_disturbances::geometry::Geometry::infante(0.007));
    geometry.wings.state = if scenario.spacecraft.deployed {
        adcs_disturbances::WingState::Deployed
    } else {
        adcs_disturbances::WingState::Stowed
    };
    let max_deg = ATTITUDE_DESAT_MAX_PITCH_DEG;
    let study = pitch_study(&PitchStudyInput {
        altitude_m: alt_m,
        density_kg_m3: args.density_kg_m3,
        inertia_b_kg_m2: *inertia,
        geometry,
        aero: Default::default(),
        resolution: Default::default(),
        pitch_min_deg: -max_deg,
        pitch_max_deg: max_deg,
        pitch_step_deg: 0.25,
    })
    .map_err(|e| Failure::Input(e.to_string()))?;
    let rows: Vec<(f64, f64)> = study
        .rows
        .iter()
        .map(|r| (r.pitch_deg, r.total_torque_y_nm))
        .collect();
    let tau_at = |deg: f64| -> f64 {
        let i = rows
            .partition_point(|r| r.0 <= deg)
            .clamp(1, rows.len() - 1);
        let (a, b) = (rows[i - 1], rows[i]);
        a.1 + (b.1 - a.1) * (deg - a.0) / (b.0 - a.0)
    };
    let tau0 = tau_at(0.0);
    let slope = (tau_at(1.0) - tau_at(-1.0)) / 2.0;
    // Eq. 175 needs sign(k) = sign(∂τ/∂θ) (adcs_control::momentum): the gain's size is the
    // flag, its sign follows the physics.
    let gain_rad = args.attitude_gain_deg_per_nms.to_radians() * slope.signum();
    let law = AttitudeDesaturation::new(gain_rad, max_deg.to_radians())
        .map_err(|e| Failure::Input(e.to_string()))?;
    let dt_s = scenario.simulation.dt_s;
    let mut h = h_y0_nms;
    let mut trace = Vec::new();
    let mut time_s = None;
    for k in 0..max_steps {
        if k % 10 == 0 {
            trace.push((k as f64 * dt_s, h.abs(), 0.0));
        }
        if h.abs() <= DESAT_STOP_NMS {
            trace.push((k as f64 * dt_s, h.abs(), 0.0));
            time_s = Some(k as f64 * dt_s);
            break;
        }
        // Ḣ_y = τ_y(θ): the wheels absorb the environmental pitch torque that the attitude
        // loop rejects, so their momentum changes by it. Sign: the body's total momentum
        // changes by τ; with the attitude held, all of it goes into the wheels.
        let theta_deg = law.pitch_offset_rad(h).to_degrees();
        h += tau_at(theta_deg) * dt_s;
    }
    Ok((
        DesatResult {
            label: format!("attitude (eq. 175), pitch momentum {h_y0_nms} N m s"),
            time_s,
            energy_kj_c: 0.0,
            trace,
        },
        tau0,
        slope,
    ))
}
