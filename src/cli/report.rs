//! `adcs report RUN`: figures of a recorded run, like the thesis' figs 80–86, and an HTML page.
//!
//! Everything is read back from `run.mcap` (the recording is the single source), so a report can
//! be made from any recording, including one whose run was interrupted.

use super::{Failure, plot_failure};
use adcs_attitude::{from_thesis, rotation_angle};
use adcs_environment::{Epoch, frames, gmst_rad};
use adcs_messages::{MembershipChange, ModeState, SensorFrame, main_mode, mode_flags};
use adcs_metrics::summary::euler123_in_lvlh_rad;
use adcs_plot::{
    Axis, Figure, LegendPos, LineStyle, Marker, PALETTE, Panel, RefLine, Rgb, Series, Shade,
    to_png, to_svg,
};
use adcs_recording::format::META_SCENARIO_TOML;
use adcs_recording::replay::for_each_message;
use adcs_recording::views;
use adcs_scenario::{Scenario, TimelineEvent};
use clap::Args;
use nalgebra::Vector3;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Most points drawn per series; longer records are decimated by taking every n-th sample.
const MAX_POINTS: usize = 3000;

/// Most recorded steps the report keeps in memory: a longer recording is read every k-th
/// recorded step (k from the run's length, known before reading), so the report's memory does
/// not grow with the recording (a 36-h mission recorded at every step: 129,600 steps, read
/// every 3rd). The lines are drawn with [`MAX_POINTS`] anyway; the mode and event bands keep a
/// resolution of k recorded steps. Recordings up to this length are read whole.
const MAX_SAMPLES: u64 = 50_000;

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Run directory (holding run.mcap and summary.json) or a run.mcap file.
    run: PathBuf,
    /// Where to write the figures and index.html (default: RUN/report).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// The signals of a run, one entry per step.
#[derive(Default)]
struct Record {
    t_s: Vec<f64>,
    unix_ns: Vec<u64>,
    euler_lvlh_deg: [Vec<f64>; 3],
    rate_deg_s: [Vec<f64>; 3],
    pointing_deg: Vec<f64>,
    estimation_deg: Vec<f64>,
    epsilon: Vec<f64>,
    eclipse: Vec<f64>,
    main_mode: Vec<u32>,
    sensors_valid: Vec<u32>,
    lat_deg: Vec<f64>,
    lon_deg: Vec<f64>,
    /// Per wheel id: (t, momentum N m s).
    wheel_momentum: BTreeMap<u64, (Vec<f64>, Vec<f64>)>,
    /// Mode manager flags (`ModeState::flags`), one per truth step.
    mode_flags: Vec<u32>,
    /// Wheel momentum in body axes Σ hₗ aₗ as the recorder's plot view has it
    /// (`/views/plot` `wheel_momentum_body_nms`, at the view period): (t, [x, y, z]).
    wheel_body: (Vec<f64>, [Vec<f64>; 3]),
    /// Step length \[s\].
    dt_s: f64,
    /// SAR targets (`/views/sar_target`): longitudes and latitudes in degrees.
    sar_lon_deg: Vec<f64>,
    sar_lat_deg: Vec<f64>,
    /// The mission machine is scanning (b50, thesis fig. 73), one per truth step.
    sar: Vec<bool>,
    /// Battery state of charge 0…1 (NaN where the power telemetry is not valid).
    battery: Vec<f64>,
    /// Wheel membership changes after the start: (step, label).
    membership: Vec<(u64, String)>,
    /// The scenario the run flew (metadata `scenario_toml`), if it parses.
    scenario: Option<Scenario>,
    /// One recorded step in this many was read ([`MAX_SAMPLES`]).
    thin: u64,
}

/// A dated event drawn as a vertical line on every time plot.
struct Event {
    t_s: f64,
    label: String,
    colour: Rgb,
}

/// Panel title of a figure whose channels are absent from the recording.
const NO_DATA: &str = "no data in this recording";

fn f64s<const N: usize>(v: &Value, key: &str) -> Option<[f64; N]> {
    let a = v.get(key)?.as_array()?;
    let mut out = [0.0; N];
    for (o, x) in out.iter_mut().zip(a) {
        *o = x.as_f64()?;
    }
    Some(out)
}

/// What one step contributes, gathered as its messages stream by.
struct PendingStep {
    /// `/truth`: (log time, value).
    truth: Option<(u64, Value)>,
    attitude: Option<Value>,
    main_mode: u32,
    flags: u32,
    sensors_valid: u32,
    sar: bool,
    battery: f64,
}

impl Default for PendingStep {
    fn default() -> Self {
        PendingStep {
            truth: None,
            attitude: None,
            main_mode: 0,
            flags: 0,
            sensors_valid: 0,
            sar: false,
            battery: f64::NAN,
        }
    }
}

/// Reads the recording as a stream ([`for_each_message`]: one chunk and a few steps in memory,
/// every CRC checked) into the per-step signals of [`Record`].
/// `(k, p)`: the report reads one recorded step in k ([`MAX_SAMPLES`]); the bus channels were
/// recorded every p steps. From the recording's metadata (its scenario's step count and the
/// recorded bus period); `(1, 1)` when they are missing.
fn thinning(path: &Path) -> (u64, u64) {
    let Ok(Some(meta)) = adcs_recording::mcap_read::read_metadata(path, "run") else {
        return (1, 1);
    };
    let every = meta
        .get(adcs_recording::format::META_BUS_EVERY_STEPS)
        .and_then(|e| e.parse::<u64>().ok())
        .unwrap_or(1)
        .max(1);
    let steps = meta
        .get(META_SCENARIO_TOML)
        .and_then(|text| Scenario::parse("scenario_toml", text).ok())
        .map_or(0, |s| s.steps());
    ((steps / every).div_ceil(MAX_SAMPLES).max(1), every)
}

fn read(path: &Path) -> Result<Record, Failure> {
    let mut rec = Record::default();
    let (thin, bus_every) = thinning(path);
    rec.thin = thin;
    let mut pending: BTreeMap<u64, PendingStep> = BTreeMap::new();
    // (step, log time) of the first two truths: the step length.
    let mut first_truths: Vec<(u64, u64)> = Vec::new();
    let mut truths = 0u64;
    let keep = |t: &str| {
        matches!(
            t,
            "/truth"
                | "/attitude"
                | "/modes"
                | "/sensors"
                | "/views/sar_target"
                | "/views/plot"
                | "/membership"
        ) || (t.starts_with("/wheel/") && t.ends_with("/telemetry"))
    };
    let (meta, _, truncated) = for_each_message(path, &keep, &mut |topic, log_time, v| {
        let step = v.get("step").and_then(Value::as_u64).unwrap_or(0);
        // Every `thin`-th recorded step of the bus channels (events are all kept).
        let thinned_out = thin > 1
            && !matches!(topic, "/membership" | "/views/sar_target" | "/views/plot")
            && !(step / bus_every).is_multiple_of(thin);
        if thinned_out {
            return Ok(());
        }
        match topic {
            "/membership" => {
                let change = v["change"].as_u64().unwrap_or(u64::MAX);
                // The wheels that are there from the start are not events.
                if step > 0 || change != u64::from(u32::from(MembershipChange::Joined)) {
                    let id = v["wheel_id"].as_u64().unwrap_or(0);
                    let name: String = v["name"]
                        .as_array()
                        .into_iter()
                        .flatten()
                        .filter_map(Value::as_u64)
                        .take_while(|&b| b != 0)
                        .filter_map(|b| char::from_u32(b as u32))
                        .collect();
                    let name = if name.is_empty() {
                        format!("wheel {id}")
                    } else {
                        name
                    };
                    let what = match u32::try_from(change).map(MembershipChange::try_from) {
                        Ok(Ok(MembershipChange::Joined)) => "joins",
                        Ok(Ok(MembershipChange::Left)) => "leaves",
                        Ok(Ok(MembershipChange::Lost)) => "lost",
                        Ok(Ok(MembershipChange::Failed)) => "fails",
                        _ => "changes",
                    };
                    rec.membership.push((step, format!("{name} {what}")));
                }
                return Ok(());
            }
            "/views/sar_target" => {
                if let (Some(lon), Some(lat)) = (v["longitude"].as_f64(), v["latitude"].as_f64()) {
                    rec.sar_lon_deg.push(lon);
                    rec.sar_lat_deg.push(lat);
                }
                return Ok(());
            }
            "/views/plot" => {
                // Σ hₗ aₗ as the recorder computed it, while wheels report.
                let reporting = v["wheel_momentum_nms"]
                    .as_object()
                    .is_some_and(|w| !w.is_empty());
                if let (true, Some(t_s), Some(h)) = (
                    reporting,
                    v["t_s"].as_f64(),
                    f64s::<3>(&v, "wheel_momentum_body_nms"),
                ) {
                    rec.wheel_body.0.push(t_s);
                    for (column, hi) in rec.wheel_body.1.iter_mut().zip(h) {
                        column.push(hi);
                    }
                }
                return Ok(());
            }
            t if t.starts_with("/wheel/") && t.ends_with("/telemetry") => {
                let id = v["wheel_id"].as_u64().unwrap_or(0);
                let entry = rec.wheel_momentum.entry(id).or_default();
                entry.0.push(step as f64);
                entry.1.push(v["momentum_nms"].as_f64().unwrap_or(0.0));
                return Ok(());
            }
            _ => {}
        }
        let entry = pending.entry(step).or_default();
        match topic {
            "/truth" => {
                if first_truths.len() < 2 {
                    first_truths.push((step, log_time));
                }
                truths += 1;
                entry.truth = Some((log_time, v));
            }
            "/attitude" => entry.attitude = Some(v),
            "/modes" => {
                entry.main_mode = v["main_mode"].as_u64().unwrap_or(0) as u32;
                entry.flags = v["flags"].as_u64().unwrap_or(0) as u32;
                let valid = v["valid"].as_u64().unwrap_or(0) as u32;
                entry.sar = valid & ModeState::VALID_MODES != 0
                    && v["sub_states"]
                        .get(views::MISSION_MACHINE)
                        .and_then(Value::as_u64)
                        == Some(u64::from(views::SAR_SCAN_STATE));
            }
            "/sensors" => {
                let valid = v["valid"].as_u64().unwrap_or(0) as u32;
                entry.sensors_valid = valid;
                if valid & SensorFrame::VALID_POWER != 0 {
                    entry.battery = v["battery_level"].as_f64().unwrap_or(f64::NAN);
                }
            }
            _ => {}
        }
        // The recorder writes steps in order: a step two behind the newest is complete.
        while let Some((&s, _)) = pending.first_key_value() {
            if s + 2 > step {
                break;
            }
            if let Some((_, p)) = pending.pop_first() {
                finish_step(&mut rec, p);
            }
        }
        Ok(())
    })
    .map_err(Failure::Input)?;
    while let Some((_, p)) = pending.pop_first() {
        finish_step(&mut rec, p);
    }
    if let Some(why) = truncated {
        eprintln!(
            "adcs: warning: {} ends early ({why}); reporting what is complete",
            path.display()
        );
    }
    if truths == 0 {
        return Err(Failure::Input(format!(
            "{}: no /truth messages: not an adcs run recording",
            path.display()
        )));
    }
    let dt = match first_truths.as_slice() {
        [(s0, t0), (s1, t1), ..] => {
            t1.saturating_sub(*t0) as f64 * 1e-9 / s1.saturating_sub(*s0).max(1) as f64
        }
        _ => 1.0,
    };
    for (t, _) in rec.wheel_momentum.values_mut() {
        t.iter_mut().for_each(|s| *s *= dt);
    }
    rec.dt_s = dt;
    rec.scenario = meta
        .get(META_SCENARIO_TOML)
        .and_then(|text| Scenario::parse("scenario_toml", text).ok());
    Ok(rec)
}

/// Appends one complete step's signals to `rec`.
fn finish_step(rec: &mut Record, p: PendingStep) {
    let Some((log_time, v)) = p.truth else { return };
    let (Some(q), Some(w), Some(r), Some(vel)) = (
        f64s::<4>(&v, "q_true_bi"),
        f64s::<3>(&v, "omega_true_b_rad_s"),
        f64s::<3>(&v, "r_gci_m"),
        f64s::<3>(&v, "v_gci_m_s"),
    ) else {
        return;
    };
    let Ok(q_true) = from_thesis(q) else { return };
    let (r, vel) = (Vector3::from(r), Vector3::from(vel));
    let euler = euler123_in_lvlh_rad(&q_true, &r, &vel);
    rec.t_s.push(v["t_ns"].as_f64().unwrap_or(0.0) * 1e-9);
    rec.unix_ns.push(log_time);
    for i in 0..3 {
        rec.euler_lvlh_deg[i].push(euler[i].to_degrees());
        rec.rate_deg_s[i].push(w[i].to_degrees());
    }
    let angle = |key: &str| {
        p.attitude
            .as_ref()
            .and_then(|a| f64s::<4>(a, key))
            .and_then(|q| from_thesis(q).ok())
            .map_or(f64::NAN, |q| {
                rotation_angle(&(q.inverse() * q_true)).to_degrees()
            })
    };
    rec.pointing_deg.push(angle("q_desired_bi"));
    rec.estimation_deg.push(angle("q_est_bi"));
    rec.epsilon.push(
        p.attitude
            .as_ref()
            .and_then(|a| a["epsilon"].as_f64())
            .unwrap_or(f64::NAN),
    );
    rec.eclipse.push(v["eclipse"].as_f64().unwrap_or(0.0));
    rec.main_mode.push(p.main_mode);
    rec.mode_flags.push(p.flags);
    rec.sensors_valid.push(p.sensors_valid);
    rec.sar.push(p.sar);
    rec.battery.push(p.battery);
    let epoch = Epoch::from_unix_seconds(log_time as f64 * 1e-9);
    let geo = frames::ecef_to_geodetic(&frames::gci_to_ecef_position(&r, gmst_rad(&epoch)));
    rec.lat_deg.push(geo.lat_rad.to_degrees());
    rec.lon_deg.push(geo.lon_rad.to_degrees());
}

fn decimate(v: &[f64]) -> Vec<f64> {
    let n = v.len().div_ceil(MAX_POINTS).max(1);
    v.iter().step_by(n).copied().collect()
}

/// Runs longer than this are plotted against hours.
const HOURS_ABOVE_S: f64 = 3.0 * 3600.0;

/// Seconds per unit of the time axis: 3600 for long runs, else 1.
fn time_unit_s(t_s: &[f64]) -> f64 {
    if t_s.last().is_some_and(|&end| end > HOURS_ABOVE_S) {
        3600.0
    } else {
        1.0
    }
}

fn series(name: &str, t: &[f64], y: &[f64]) -> Result<Series, Failure> {
    Series::new(name, decimate(t), decimate(y)).map_err(plot_failure)
}

/// Shaded intervals where `flag(i)` holds.
fn bands(t: &[f64], flag: impl Fn(usize) -> bool) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, &ti) in t.iter().enumerate() {
        match (flag(i), start) {
            (true, None) => start = Some(ti),
            (false, Some(s)) => {
                out.push((s, ti));
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(s), Some(end)) = (start, t.last()) {
        out.push((s, *end));
    }
    out
}

fn save(figure: &Figure, dir: &Path, stem: &str) -> Result<String, Failure> {
    let svg = dir.join(format!("{stem}.svg"));
    let png = dir.join(format!("{stem}.png"));
    std::fs::write(&svg, to_svg(figure).map_err(plot_failure)?)
        .map_err(|e| Failure::Run(format!("{}: {e}", svg.display())))?;
    let bytes = to_png(figure).map_err(plot_failure)?;
    std::fs::write(&png, bytes).map_err(|e| Failure::Run(format!("{}: {e}", png.display())))?;
    Ok(format!("{stem}.png"))
}

/// The dated events of the run: the scenario timeline's failures, recoveries, deployment and
/// scripted low power, and the wheel membership changes the recording holds.
fn events(rec: &Record) -> Vec<Event> {
    let mut out = Vec::new();
    let name = words;
    if let Some(sc) = &rec.scenario {
        for e in &sc.timeline {
            let (label, colour) = match e {
                TimelineEvent::FailWheel { wheel, mode, .. } => {
                    (format!("{wheel} fails ({})", name(mode)), Rgb::VERMILLION)
                }
                TimelineEvent::RecoverWheel { wheel, .. } => {
                    (format!("{wheel} recovers"), Rgb::GREEN)
                }
                TimelineEvent::FailDevice { device, .. } => {
                    (format!("{} fails", name(device)), Rgb::VERMILLION)
                }
                TimelineEvent::RecoverDevice { device, .. } => {
                    (format!("{} recovers", name(device)), Rgb::GREEN)
                }
                TimelineEvent::DeployFault { part, .. } => {
                    (format!("{} deploy fault", name(part)), Rgb::VERMILLION)
                }
                TimelineEvent::LowPower { battery_level, .. } => (
                    format!("low power: SoC {:.0} %", battery_level * 100.0),
                    Rgb::PURPLE,
                ),
                TimelineEvent::Deploy { .. } => ("deploy".to_string(), Rgb::BLACK),
                // Wheel joins and leaves come from the membership record; attitude, gains and
                // power switching are commands, not events.
                _ => continue,
            };
            out.push(Event {
                t_s: e.t_s(),
                label,
                colour,
            });
        }
    }
    for (step, label) in &rec.membership {
        let t_s = *step as f64 * rec.dt_s;
        // A scripted wheel failure is already there, with its mode.
        let wheel = label.split(' ').next().unwrap_or("");
        if label.ends_with("fails")
            && out
                .iter()
                .any(|e| e.label.starts_with(wheel) && (e.t_s - t_s).abs() <= 2.0 * rec.dt_s)
        {
            continue;
        }
        let colour = if label.ends_with("joins") {
            Rgb::GREEN
        } else {
            Rgb::VERMILLION
        };
        out.push(Event {
            t_s,
            label: label.clone(),
            colour,
        });
    }
    let end = rec.t_s.last().copied().unwrap_or(0.0);
    out.retain(|e| e.t_s.is_finite() && e.t_s <= end);
    out.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    out
}

/// A scenario enum's name in words, as the TOML spells it without underscores
/// (`GyroPrecise` → `gyro precise`).
fn words(v: &dyn std::fmt::Debug) -> String {
    let mut out = String::new();
    for c in format!("{v:?}").chars() {
        if c.is_uppercase() && !out.is_empty() {
            out.push(' ');
        }
        out.extend(c.to_lowercase());
    }
    out
}

/// What every time plot carries besides its data: the SAR scan windows and the low-power
/// periods as shaded bands, and the events as labelled vertical lines.
struct Overlay {
    sar: Vec<(f64, f64)>,
    low_power: Vec<(f64, f64)>,
    events: Vec<Event>,
}

impl Overlay {
    fn new(rec: &Record, t: &[f64], unit_s: f64) -> Overlay {
        let n = t.len();
        let at = |v: &Vec<bool>, i: usize| v.get(i).copied().unwrap_or(false);
        let sar = bands(t, |i| at(&rec.sar, i));
        // The main machine's "no power" children (a12 survival detumbling, a22/a32/a42).
        let low: Vec<bool> = (0..n)
            .map(|i| {
                rec.main_mode
                    .get(i)
                    .is_some_and(|m| *m >= 10 && m % 10 == 2)
            })
            .collect();
        let low_power = bands(t, |i| low[i]);
        let mut events = events(rec);
        for e in &mut events {
            e.t_s /= unit_s;
        }
        Overlay {
            sar,
            low_power,
            events,
        }
    }

    fn apply(&self, mut panel: Panel) -> Result<Panel, Failure> {
        for (k, (a, b)) in self.sar.iter().enumerate() {
            let mut s = Shade::new(*a, *b).map_err(plot_failure)?.color(Rgb::GREEN);
            if k == 0 {
                s = s.label("SAR scan");
            }
            panel = panel.shade(s);
        }
        for (k, (a, b)) in self.low_power.iter().enumerate() {
            let mut s = Shade::new(*a, *b)
                .map_err(plot_failure)?
                .color(Rgb::VERMILLION);
            if k == 0 {
                s = s.label("low power");
            }
            panel = panel.shade(s);
        }
        for e in &self.events {
            panel = panel.ref_line(
                RefLine::vertical(e.t_s)
                    .map_err(plot_failure)?
                    .label(e.label.as_str())
                    .color(e.colour)
                    .line(LineStyle::Dashed),
            );
        }
        Ok(panel)
    }
}

/// A timeline panel with one named row per entry of `rows` (row k at y = k, first at the
/// bottom) for [`bar`] series.
fn gantt(x: Axis, rows: &[String]) -> Result<Panel, Failure> {
    Ok(Panel::new(
        x,
        Axis::linear("")
            .with_range(-0.6, rows.len() as f64 - 0.1)
            .map_err(plot_failure)?
            .with_ticks(rows.iter().enumerate().map(|(k, n)| (k as f64, n.clone()))),
    )
    .legend(LegendPos::None))
}

/// Row `row` of a [`gantt`] panel: a thick bar over each interval of `on`, at least 1/800 of
/// the time axis wide so that a single step shows.
fn bar(row: usize, on: &[(f64, f64)], t: &[f64]) -> Result<Series, Failure> {
    let span = t.last().copied().unwrap_or(0.0) - t.first().copied().unwrap_or(0.0);
    let mut xs = Vec::with_capacity(on.len() * 3);
    let mut ys = Vec::with_capacity(on.len() * 3);
    for &(a, b) in on {
        xs.extend([a, b.max(a + span / 800.0), f64::NAN]);
        ys.extend([row as f64, row as f64, f64::NAN]);
    }
    Series::new("", xs, ys)
        .map_err(plot_failure)?
        .width_px(8.0)
        .map_err(plot_failure)
}

/// Titles a log-axis panel "no data" when `y` has no finite positive value (ε without an
/// estimator).
fn no_data_title(panel: Panel, y: &[f64]) -> Panel {
    if y.iter().any(|v| v.is_finite() && *v > 0.0) {
        panel
    } else {
        panel.title(NO_DATA)
    }
}

/// Main attitude states in display order (thesis figs 69–70): codes and their rows.
fn state_rows(modes: &[u32]) -> Vec<u32> {
    let mut m = modes.to_vec();
    m.sort_unstable();
    m.dedup();
    m
}

fn figures(rec: &Record, dir: &Path) -> Result<Vec<(String, String)>, Failure> {
    // Time in the axis unit (hours for long runs) for every time plot.
    let unit_s = time_unit_s(&rec.t_s);
    let scaled: Vec<f64> = rec.t_s.iter().map(|t| t / unit_s).collect();
    let t = &scaled;
    let mut out = Vec::new();
    let x_label = if unit_s > 1.0 { "t [h]" } else { "t [s]" };
    // One time range for every time plot, whatever data a panel has.
    let (t0, t1) = (
        t.first().copied().unwrap_or(0.0),
        t.last().copied().unwrap_or(0.0),
    );
    let x = || {
        let axis = Axis::linear(x_label);
        if t1 > t0 {
            axis.clone().with_range(t0, t1).unwrap_or(axis)
        } else {
            axis
        }
    };
    let overlay = Overlay::new(rec, t, unit_s);

    // Euler angles in LVLH with mode bands (figs 80–81), and the main state (figs 69–70).
    let mut euler = Panel::new(x(), Axis::linear("attitude in LVLH, 1-2-3 Euler [°]"));
    for (i, name) in ["roll", "pitch", "yaw"].iter().enumerate() {
        euler = euler.series(series(name, t, &rec.euler_lvlh_deg[i])?);
    }
    let modes = state_rows(&rec.main_mode);
    const STATE_COLOURS: [Rgb; 6] = [
        Rgb::SKY_BLUE,
        Rgb::ORANGE,
        Rgb::GREEN,
        Rgb::PURPLE,
        Rgb::YELLOW,
        Rgb::GREY,
    ];
    for (k, m) in modes.iter().enumerate() {
        let colour = STATE_COLOURS[k % STATE_COLOURS.len()];
        let spans = bands(t, |i| rec.main_mode[i] == *m);
        // One label per state, on its widest band (the renderer keeps labels apart).
        let widest = spans
            .iter()
            .enumerate()
            .max_by(|a, b| (a.1.1 - a.1.0).total_cmp(&(b.1.1 - b.1.0)))
            .map(|(i, _)| i);
        for (i, (a, b)) in spans.iter().enumerate() {
            let mut shade = Shade::new(*a, *b).map_err(plot_failure)?.color(colour);
            if Some(i) == widest {
                shade = shade.label(main_mode::name(*m));
            }
            euler = euler.shade(shade);
        }
    }
    let euler = overlay.apply(euler)?;
    let row_of = |m: u32| modes.iter().position(|x| *x == m).unwrap_or(0) as f64;
    let state_y: Vec<f64> = rec.main_mode.iter().map(|m| row_of(*m)).collect();
    let state = Panel::new(
        x(),
        Axis::linear("")
            .with_range(-0.5, modes.len().max(1) as f64 - 0.1)
            .map_err(plot_failure)?
            .with_ticks(
                modes
                    .iter()
                    .enumerate()
                    .map(|(k, m)| (k as f64, main_mode::name(*m))),
            ),
    )
    .title("main attitude state (figs 69–70)")
    .series(
        series("", t, &state_y)?
            .step()
            .color(Rgb::BLACK)
            .width_px(2.0)
            .map_err(plot_failure)?,
    )
    .legend(LegendPos::None);
    let state = overlay.apply(state)?;
    let fig = Figure::new(1100, 800, "Attitude in LVLH with modes")
        .map_err(plot_failure)?
        .panel(euler)
        .panel(state);
    out.push((
        save(&fig, dir, "euler_lvlh")?,
        "Attitude in LVLH (1-2-3 Euler) with the main-state bands; the main state as a timeline"
            .into(),
    ));

    // Control and estimation errors, and ε (figs 82–83).
    let errors = Panel::new(x(), Axis::log10("error [°]"))
        .series(series("pointing (control) error", t, &rec.pointing_deg)?)
        .series(series(
            "estimation (knowledge) error",
            t,
            &rec.estimation_deg,
        )?);
    // Thesis §3's requirements (3σ): knowledge 0.25° and control 0.75° in SAR, control 5° in
    // stand-by.
    let mut errors = errors;
    for (deg, label, colour) in [
        (0.25, "knowledge req. 0.25° (SAR)", Rgb::GREEN),
        (0.75, "control req. 0.75° (SAR)", Rgb::ORANGE),
        (5.0, "control req. 5° (stand-by)", Rgb::PURPLE),
    ] {
        errors = errors.ref_line(
            RefLine::horizontal(deg)
                .map_err(plot_failure)?
                .label(label)
                .color(colour),
        );
    }
    let errors = overlay.apply(errors)?;
    let eps = Panel::new(x(), Axis::log10("ε = 1000·trace(P)"))
        .series(series("ε", t, &rec.epsilon)?)
        .legend(LegendPos::None);
    let eps = overlay.apply(no_data_title(eps, &rec.epsilon))?;
    let fig = Figure::new(1100, 800, "Control and estimation errors, ε (eq. 180)")
        .map_err(plot_failure)?
        .panel(errors)
        .panel(eps);
    out.push((
        save(&fig, dir, "errors")?,
        "Control and estimation errors with the requirements; ε timeline".into(),
    ));

    // Control laws in force and ε (fig. 82): one bar per law where its mode flag is set.
    let law_names: Vec<String> = mode_flags::CONTROL_LAWS
        .iter()
        .map(|&bit| mode_flags::name(bit).unwrap_or("?").to_string())
        .collect();
    let mut laws = gantt(x(), &law_names)?.title("control law in force");
    for (k, bit) in mode_flags::CONTROL_LAWS.iter().enumerate() {
        let on = bands(t, |i| rec.mode_flags[i] & bit != 0);
        laws = laws.series(bar(k, &on, t)?.color(PALETTE[k]));
    }
    let laws = overlay.apply(laws)?;
    let eps = Panel::new(x(), Axis::log10("ε = 1000·trace(P)"))
        .series(series("ε", t, &rec.epsilon)?)
        .legend(LegendPos::None);
    let eps = overlay.apply(no_data_title(eps, &rec.epsilon))?;
    let fig = Figure::new(1100, 800, "Control laws and ε")
        .map_err(plot_failure)?
        .panel(laws)
        .panel(eps);
    out.push((
        save(&fig, dir, "control_laws")?,
        "Control laws in force (mode flags) and the ε timeline".into(),
    ));

    // Sensor on/off timeline (fig. 84): one row per sensor, named on the axis.
    let names = [
        "orbit (GPS)",
        "coarse gyro",
        "precise gyro",
        "sun sensor",
        "inner magnetometer",
        "outer magnetometer",
        "star tracker",
    ];
    let sensor_names: Vec<String> = names.iter().map(|n| n.to_string()).collect();
    let mut timeline = gantt(x(), &sensor_names)?.title("measurement valid");
    for bit in 0..names.len() {
        let on = bands(t, |i| rec.sensors_valid[i] & (1 << bit) != 0);
        timeline = timeline.series(bar(bit, &on, t)?.color(PALETTE[bit % 6]));
    }
    let timeline = overlay.apply(timeline)?;
    let fig = Figure::new(1100, 600, "Sensors producing measurements")
        .map_err(plot_failure)?
        .panel(timeline);
    out.push((save(&fig, dir, "sensors")?, "Sensor on/off timeline".into()));

    // Battery state of charge with the mode manager's thresholds.
    let soc: Vec<f64> = rec.battery.iter().map(|b| b * 100.0).collect();
    let mut battery = Panel::new(
        x(),
        Axis::linear("battery state of charge [%]")
            // Headroom above 100 % for the event labels.
            .with_range(0.0, 122.0)
            .map_err(plot_failure)?,
    )
    .series(
        series("state of charge", t, &soc)?
            .width_px(2.0)
            .map_err(plot_failure)?,
    )
    .legend(LegendPos::None);
    if soc.iter().all(|v| v.is_nan()) {
        battery = battery.title(NO_DATA);
    }
    let machines = rec
        .scenario
        .as_ref()
        .and_then(|s| s.modes.clone())
        .unwrap_or_default();
    for (level, label, colour) in [
        (
            machines.battery_low,
            format!(
                "battery_low {:.0} %: survival",
                machines.battery_low * 100.0
            ),
            Rgb::VERMILLION,
        ),
        (
            machines.battery_high,
            format!(
                "battery_high {:.0} %: precise sensors, back on",
                machines.battery_high * 100.0
            ),
            Rgb::ORANGE,
        ),
    ] {
        battery = battery.ref_line(
            RefLine::horizontal(level * 100.0)
                .map_err(plot_failure)?
                .label(label)
                .color(colour)
                .line(LineStyle::Dashed),
        );
    }
    let battery = overlay.apply(battery)?;
    let mut eclipse = Panel::new(x(), Axis::linear("true body rate [°/s]"));
    for (i, name) in ["ωx", "ωy", "ωz"].iter().enumerate() {
        eclipse = eclipse.series(series(name, t, &rec.rate_deg_s[i])?);
    }
    let fig = Figure::new(1100, 500, "Battery and the mode thresholds")
        .map_err(plot_failure)?
        .panel(battery);
    out.push((
        save(&fig, dir, "battery")?,
        "Battery state of charge with battery_low / battery_high, low-power periods and events"
            .into(),
    ));

    // Body rates and eclipse (fig. 85).
    let mut rates = eclipse;
    // Eclipses recur every orbit: one label says what the grey bands are.
    for (k, (a, b)) in bands(t, |i| rec.eclipse[i] > 0.5).into_iter().enumerate() {
        let shade = Shade::new(a, b).map_err(plot_failure)?.color(Rgb::GREY);
        rates = rates.shade(if k == 0 {
            shade.label("eclipse")
        } else {
            shade
        });
    }
    let rates = overlay.apply(rates)?;
    let fig = Figure::new(1100, 500, "Body rates and eclipse")
        .map_err(plot_failure)?
        .panel(rates);
    out.push((
        save(&fig, dir, "rates_eclipse")?,
        "Body rates with eclipse intervals".into(),
    ));

    // Wheel momentum in wheel space (fig. 86).
    let mut wheels = Panel::new(x(), Axis::linear("wheel momentum [N m s]"));
    for (id, (wt, h)) in &rec.wheel_momentum {
        let wt: Vec<f64> = wt.iter().map(|t| t / unit_s).collect();
        wheels = wheels.series(series(&format!("wheel {id}"), &wt, h)?);
    }
    let mut body = Panel::new(x(), Axis::linear("wheel momentum in body axes [N m s]"));
    for (i, name) in ["x", "y", "z"].iter().enumerate() {
        let bt: Vec<f64> = rec.wheel_body.0.iter().map(|t| t / unit_s).collect();
        body = body.series(series(name, &bt, &rec.wheel_body.1[i])?);
    }
    // A recording without wheels (or without their channels) still gets its figure.
    if rec.wheel_momentum.is_empty() {
        wheels = wheels.title(NO_DATA);
    }
    if rec.wheel_body.0.is_empty() {
        body = body.title(NO_DATA).legend(LegendPos::None);
    }
    let wheels = overlay.apply(wheels)?;
    let body = overlay.apply(body)?;
    let fig = Figure::new(1100, 800, "Reaction-wheel momentum")
        .map_err(plot_failure)?
        .panel(wheels)
        .panel(body);
    out.push((
        save(&fig, dir, "wheels")?,
        "Reaction-wheel momentum: each rotor (wheel space) and Σ hₗ aₗ (body space)".into(),
    ));

    // Ground track on the land outline.
    let mut map = Panel::new(
        Axis::linear("longitude [°]")
            .with_range(-180.0, 180.0)
            .map_err(plot_failure)?,
        Axis::linear("latitude [°]")
            .with_range(-90.0, 90.0)
            .map_err(plot_failure)?,
    )
    .legend(LegendPos::BottomLeft);
    let land: Value = serde_json::from_str(include_str!("data/land-110m.geojson"))
        .map_err(|e| Failure::Run(format!("embedded land outline: {e}")))?;
    for feature in land["features"].as_array().into_iter().flatten() {
        for polygon in feature["geometry"]["coordinates"]
            .as_array()
            .into_iter()
            .flatten()
        {
            for ring in polygon.as_array().into_iter().flatten() {
                let pts: Vec<(f64, f64)> = ring
                    .as_array()
                    .into_iter()
                    .flatten()
                    .filter_map(|p| Some((p[0].as_f64()?, p[1].as_f64()?)))
                    .collect();
                // Break the outline where a ring crosses the antimeridian (NaN splits a line).
                let mut lon = Vec::new();
                let mut lat = Vec::new();
                for (i, p) in pts.iter().enumerate() {
                    if i > 0 && (p.0 - pts[i - 1].0).abs() > 180.0 {
                        lon.push(f64::NAN);
                        lat.push(f64::NAN);
                    }
                    lon.push(p.0);
                    lat.push(p.1);
                }
                map = map.series(
                    Series::new("", lon, lat)
                        .map_err(plot_failure)?
                        .color(Rgb::GREY)
                        .width_px(0.8)
                        .map_err(plot_failure)?,
                );
            }
        }
    }
    let mut lon = Vec::new();
    let mut lat = Vec::new();
    for i in 0..rec.lon_deg.len() {
        if i > 0 && (rec.lon_deg[i] - rec.lon_deg[i - 1]).abs() > 180.0 {
            lon.push(f64::NAN);
            lat.push(f64::NAN);
        }
        lon.push(rec.lon_deg[i]);
        lat.push(rec.lat_deg[i]);
    }
    map = map.series(
        Series::new("ground track", lon, lat)
            .map_err(plot_failure)?
            .color(Rgb::VERMILLION)
            // Thin: a 36-hour track crosses the map 22 times.
            .width_px(if rec.t_s.last().is_some_and(|&e| e > 4.0 * 3600.0) {
                1.0
            } else {
                2.0
            })
            .map_err(plot_failure)?,
    );
    if !rec.sar_lon_deg.is_empty() {
        map = map.series(
            Series::new(
                "SAR target",
                rec.sar_lon_deg.clone(),
                rec.sar_lat_deg.clone(),
            )
            .map_err(plot_failure)?
            .color(Rgb::SKY_BLUE)
            .line(LineStyle::None)
            .marker(Marker::Cross),
        );
    }
    let fig = Figure::new(1100, 600, "Ground track and SAR targets")
        .map_err(plot_failure)?
        .panel(map);
    out.push((
        save(&fig, dir, "ground_track")?,
        "Ground track and SAR targets on the land outline".into(),
    ));
    Ok(out)
}

fn html(summary: Option<&Value>, figures: &[(String, String)]) -> String {
    let escape = super::report_summary::escape;
    let body = summary.map_or_else(
        || "<p>No summary.json next to the recording.</p>\n".to_string(),
        super::report_summary::html,
    );
    let mut imgs = String::new();
    for (file, caption) in figures {
        imgs.push_str(&format!(
            "<figure><img src=\"{file}\" alt=\"{c}\"><figcaption>{c}</figcaption></figure>\n",
            c = escape(caption)
        ));
    }
    format!(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>adcs run report</title>\
         <style>body{{font-family:sans-serif;max-width:1150px;margin:auto}}img{{max-width:100%}}\
         table{{border-collapse:collapse;margin-bottom:1em}}td,th{{border:1px solid #ccc;\
         padding:2px 8px;text-align:left}}.pass{{color:#060;font-weight:bold}}\
         .fail{{color:#b00;font-weight:bold}}.verdict{{font-size:1.4em}}</style></head><body>\n\
         <h1>adcs run report</h1>\n{body}<h2>Figures</h2>\n{imgs}</body></html>\n"
    )
}

/// Runs `adcs report`.
pub fn run(args: &ReportArgs) -> Result<(), Failure> {
    let (mcap, dir) = if args.run.is_dir() {
        (args.run.join("run.mcap"), args.run.clone())
    } else {
        let parent = args
            .run
            .parent()
            .map_or(PathBuf::from("."), Path::to_path_buf);
        (args.run.clone(), parent)
    };
    let rec = read(&mcap)?;
    let out = args.out.clone().unwrap_or_else(|| dir.join("report"));
    std::fs::create_dir_all(&out).map_err(|e| Failure::Run(format!("{}: {e}", out.display())))?;
    let figs = figures(&rec, &out)?;
    let summary = std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|s| serde_json::from_str::<Value>(&s).ok());
    let index = out.join("index.html");
    std::fs::write(&index, html(summary.as_ref(), &figs))
        .map_err(|e| Failure::Run(format!("{}: {e}", index.display())))?;
    // The recording may be decimated (long runs): the run's own step count is in summary.json.
    let steps = summary
        .as_ref()
        .and_then(|s| s.get("steps"))
        .and_then(Value::as_u64)
        .map_or_else(
            || format!("{} recorded samples", rec.t_s.len()),
            |n| format!("{n} steps ({} recorded samples)", rec.t_s.len()),
        );
    let steps = if rec.thin > 1 {
        format!(
            "{steps}, one recorded step in {} read (at most {MAX_SAMPLES} kept in memory)",
            rec.thin
        )
    } else {
        steps
    };
    println!(
        "{}: {steps}; wrote {} figures (PNG and SVG) and {}",
        mcap.display(),
        figs.len(),
        index.display()
    );
    Ok(())
}
