//! The reference of every scenario table and field (`adcs scenario reference`, committed as
//! `docs/scenarios.md`).
//!
//! What cannot go stale is taken from the types themselves: the fields are the leaves of
//! [`REFERENCE_SCENARIO`] as the simulator resolves them ([`Scenario::resolved`]), a field's
//! default is what the parser fills in when the field is removed (or "required" when it refuses),
//! and the values of a choice are the ones the parser lists when given an unknown one. Only
//! what the types cannot say (the unit, the range, the source, a sentence) is in [`FIELDS`]; a
//! test fails when a field has no entry or an entry no field.

use crate::Scenario;
use std::collections::BTreeMap;

/// What the types cannot say about one field.
#[derive(Debug, Clone, Copy)]
pub struct FieldDoc {
    /// Key path as [`leaves`] writes it: `devices.wheels[].axis`, `orbit:elements.a_km`,
    /// `timeline:fail_wheel.mode`.
    pub path: &'static str,
    /// Unit (`-` for none).
    pub unit: &'static str,
    /// Accepted values (choices are listed by the parser and need not be repeated here).
    pub range: &'static str,
    /// Thesis equation, section or datasheet the field comes from.
    pub source: &'static str,
    /// What it is.
    pub doc: &'static str,
}

/// The scenario that holds every field once (every optional table, every timeline event); the
/// reference also walks it with its orbit given as elements ([`reference_docs`]).
pub const REFERENCE_SCENARIO: &str = include_str!("scenario_reference.toml");

/// The orbit of the second reference document: classical elements.
const ELEMENTS_ORBIT: &str = "kind = \"elements\"\na_km = 6878.137\ne = 0.001\ni_deg = 97.4\n\
     raan_deg = 0.0\nargp_deg = 0.0\nm0_deg = 0.0\n";

/// The resolved documents the reference is drawn from: [`REFERENCE_SCENARIO`] with its
/// sun-synchronous orbit, then with classical elements.
///
/// # Errors
/// A reference document that does not parse (a bug, caught by the tests).
pub fn reference_docs() -> Result<Vec<toml::Table>, String> {
    let first = resolved_doc("scenario_reference.toml", REFERENCE_SCENARIO)?;
    let mut second = first.clone();
    let orbit: toml::Table = toml::from_str(ELEMENTS_ORBIT).map_err(|e| e.to_string())?;
    second.insert("orbit".into(), toml::Value::Table(orbit));
    let text = toml::to_string(&second).map_err(|e| e.to_string())?;
    let second = resolved_doc("scenario_reference.toml (elements orbit)", &text)?;
    Ok(vec![first, second])
}

/// Tables whose key `tag` picks a variant: their leaves are written `table:variant.key`.
const TAGGED: &[(&str, &str)] = &[("orbit", "kind"), ("timeline", "event")];

/// The sections in the order a scenario file usually has them.
const SECTION_ORDER: &[&str] = &[
    "simulation",
    "orbit",
    "spacecraft",
    "environment",
    "devices",
    "knowledge",
    "control",
    "power",
    "modes",
    "recording",
    "timeline",
];

/// Tables documented elsewhere and not walked.
const OPAQUE: &[(&str, &str)] = &[("montecarlo", "docs/montecarlo.md")];

/// The leaf key paths of a scenario document and their values.
pub fn leaves(doc: &toml::Table) -> BTreeMap<String, toml::Value> {
    let mut out = BTreeMap::new();
    walk_table("", doc, &mut out);
    out
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

fn walk_table(prefix: &str, table: &toml::Table, out: &mut BTreeMap<String, toml::Value>) {
    let tag = TAGGED
        .iter()
        .find(|(t, _)| *t == prefix.trim_end_matches("[]"))
        .and_then(|(_, tag)| table.get(*tag).and_then(|v| v.as_str()).map(|v| (*tag, v)));
    let prefix = match tag {
        Some((_, variant)) => format!("{}:{variant}", prefix.trim_end_matches("[]")),
        None => prefix.to_string(),
    };
    for (key, value) in table {
        if tag.is_some_and(|(t, _)| t == key) || OPAQUE.iter().any(|(o, _)| *o == key) {
            continue;
        }
        let path = join(&prefix, key);
        match value {
            toml::Value::Table(t) => walk_table(&path, t, out),
            toml::Value::Array(items)
                if !items.is_empty() && items.iter().all(|v| v.is_table()) =>
            {
                for item in items {
                    if let toml::Value::Table(t) = item {
                        walk_table(&format!("{path}[]"), t, out);
                    }
                }
            }
            v => {
                out.entry(path).or_insert_with(|| v.clone());
            }
        }
    }
}

/// The resolved document of a scenario text.
fn resolved_doc(name: &str, text: &str) -> Result<toml::Table, String> {
    let s = Scenario::parse(name, text).map_err(|e| e.to_string())?;
    toml::Table::try_from(s.resolved()).map_err(|e| format!("{name}: serialising: {e}"))
}

/// One key of a path and, for an array or tagged table, which element: `Some(None)` the first,
/// `Some(Some((tag, variant)))` the first with that tag.
type Segment = (String, Option<Option<(String, String)>>);

/// A path's segments: `(key, element)` where `element` picks the array element (`[]`: the
/// first; `:variant`: the first with that tag).
fn segments(path: &str) -> Vec<Segment> {
    let mut segs = Vec::new();
    for part in path.split('.') {
        if let Some(key) = part.strip_suffix("[]") {
            segs.push((key.to_string(), Some(None)));
        } else if let Some((key, variant)) = part.split_once(':') {
            let tag = TAGGED
                .iter()
                .find(|(t, _)| *t == key)
                .map_or("", |(_, g)| *g);
            segs.push((
                key.to_string(),
                Some(Some((tag.to_string(), variant.to_string()))),
            ));
        } else {
            segs.push((part.to_string(), None));
        }
    }
    segs
}

/// The value at `path` (mutable), if the document has it.
fn value_at<'a>(doc: &'a mut toml::Table, path: &str) -> Option<&'a mut toml::Value> {
    let segs = segments(path);
    let (last, parents) = segs.split_last()?;
    let mut table = doc;
    for (key, element) in parents {
        table = pick(table.get_mut(key)?, element.as_ref())?;
    }
    if last.1.is_some() {
        return None;
    }
    table.get_mut(&last.0)
}

fn pick<'a>(
    value: &'a mut toml::Value,
    element: Option<&Option<(String, String)>>,
) -> Option<&'a mut toml::Table> {
    match (value, element) {
        (toml::Value::Table(t), None) => Some(t),
        // A tagged single table (`[orbit]`).
        (toml::Value::Table(t), Some(Some((tag, variant)))) => {
            (t.get(tag).and_then(|v| v.as_str()) == Some(variant)).then_some(t)
        }
        (toml::Value::Array(items), Some(element)) => items.iter_mut().find_map(|v| match v {
            toml::Value::Table(t) => match element {
                None => Some(t),
                Some((tag, variant)) => {
                    (t.get(tag).and_then(|v| v.as_str()) == Some(variant)).then_some(t)
                }
            },
            _ => None,
        }),
        _ => None,
    }
}

fn remove_at(doc: &mut toml::Table, path: &str) -> bool {
    let segs = segments(path);
    let Some((last, parents)) = segs.split_last() else {
        return false;
    };
    let mut table = doc;
    for (key, element) in parents {
        match table.get_mut(key).and_then(|v| pick(v, element.as_ref())) {
            Some(t) => table = t,
            None => return false,
        }
    }
    table.remove(&last.0).is_some()
}

/// What the parser does without the field: `Ok(Some(default))`, `Ok(None)` (optional, no
/// value) or `Err(())` (required).
fn default_of(doc: &toml::Table, path: &str) -> Result<Option<toml::Value>, ()> {
    let mut without = doc.clone();
    if !remove_at(&mut without, path) {
        return Err(());
    }
    let text = toml::to_string(&without).map_err(|_| ())?;
    match Scenario::parse("probe", &text) {
        Ok(s) => {
            let mut back = toml::Table::try_from(s.resolved()).map_err(|_| ())?;
            Ok(value_at(&mut back, path).cloned())
        }
        Err(_) => Err(()),
    }
}

/// The choices the parser lists when the field (a string or an array of strings) is given an
/// unknown one.
fn choices_of(doc: &toml::Table, path: &str) -> Option<String> {
    const PROBE: &str = "__not_a_choice__";
    let mut probe = doc.clone();
    let slot = value_at(&mut probe, path)?;
    match slot {
        toml::Value::String(_) => *slot = toml::Value::String(PROBE.into()),
        toml::Value::Array(a) if a.iter().all(toml::Value::is_str) => {
            *slot = toml::Value::Array(vec![toml::Value::String(PROBE.into())]);
        }
        _ => return None,
    }
    let text = toml::to_string(&probe).ok()?;
    let e = Scenario::parse("probe", &text).err()?.to_string();
    let (_, rest) = e.split_once(&format!("unknown variant `{PROBE}`, expected "))?;
    Some(rest.trim_start_matches("one of ").trim().to_string())
}

/// A value as it is written in a scenario, floats in the shortest form that reads back.
fn show(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) => {
            let a = f.abs();
            if a != 0.0 && a.is_finite() && !(1e-3..1e6).contains(&a) {
                format!("{f:e}")
            } else {
                format!("{f:?}")
            }
        }
        toml::Value::Array(items) => format!(
            "[{}]",
            items.iter().map(show).collect::<Vec<_>>().join(", ")
        ),
        toml::Value::Table(t) => format!(
            "{{ {} }}",
            t.iter()
                .map(|(k, v)| format!("{k} = {}", show(v)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        v => v.to_string(),
    }
}

/// The table a leaf belongs to, as its heading (`[devices.wheels.params]`, `[[timeline]]
/// event = "fail_wheel"`).
fn heading(path: &str) -> String {
    let table = path.rsplit_once('.').map_or("", |(t, _)| t);
    if table.is_empty() {
        return "top level".into();
    }
    let is_array = table.contains("[]")
        || TAGGED
            .iter()
            .any(|(t, _)| *t == "timeline" && table.starts_with(t));
    let plain: String = table.replace("[]", "");
    match plain.split_once(':') {
        Some((t, variant)) => {
            let (variant, rest) = variant.split_once('.').unwrap_or((variant, ""));
            let tag = TAGGED.iter().find(|(x, _)| *x == t).map_or("", |(_, g)| *g);
            let brackets = if is_array { ("[[", "]]") } else { ("[", "]") };
            let rest = if rest.is_empty() {
                String::new()
            } else {
                format!(" → `{rest}`")
            };
            format!(
                "`{}{t}{}` {tag} = \"{variant}\"{rest}",
                brackets.0, brackets.1
            )
        }
        None if table.ends_with("[]") => format!("`[[{plain}]]`"),
        None => format!("`[{plain}]`"),
    }
}

/// The reference as Markdown.
///
/// # Errors
/// A reference scenario that does not parse, or a field without an entry in [`FIELDS`].
pub fn markdown() -> Result<String, String> {
    let docs = reference_docs()?;
    // Rows by (section in file order, table, key): each table's fields together.
    let mut rows: BTreeMap<(usize, String, String), (String, usize, toml::Value)> = BTreeMap::new();
    for (i, d) in docs.iter().enumerate() {
        for (path, v) in leaves(d) {
            let (table, key) = path.rsplit_once('.').unwrap_or(("", path.as_str()));
            let top = table.split(['.', ':', '[']).next().unwrap_or("");
            let rank = SECTION_ORDER
                .iter()
                .position(|s| *s == top)
                .unwrap_or(SECTION_ORDER.len());
            rows.entry((rank, table.to_string(), key.to_string()))
                .or_insert((path.clone(), i, v));
        }
    }
    let by_path: BTreeMap<&str, &FieldDoc> = FIELDS.iter().map(|f| (f.path, f)).collect();
    let mut out = String::new();
    out.push_str(
        "# Scenario reference\n\n\
         Generated by `adcs scenario reference` from the scenario types \
         (`crates/scenario/src/reference.rs`); a test fails when this file differs. \
         Do not edit by hand.\n\n\
         A scenario is a TOML file; unknown keys are refused, and every error names the file, \
         the line, the field and what was expected. A table that gives only some keys keeps the \
         default of the others (`[devices.sensors.gyro_precise]` with `arw_rad_per_sqrt_s` alone \
         keeps the STIM210's other values). `adcs scenario show --resolved FILE` prints a \
         scenario with every default filled in; `adcs scenario list` lists the embedded ones.\n\n\
         Units are in the key names and converted to SI once, when the file is read. \
         *required*: the file must give it; *absent*: optional, no value by default.\n",
    );
    for (table, doc) in OPAQUE {
        out.push_str(&format!("\n`[{table}]` is described in `{doc}`.\n"));
    }
    let mut current = String::new();
    for (path, doc_index, example) in rows.values() {
        let field = by_path
            .get(path.as_str())
            .ok_or_else(|| format!("{path}: no entry in scenario_reference::FIELDS"))?;
        let h = heading(path);
        if h != current {
            out.push_str(&format!(
                "\n## {h}\n\n| field | unit | default | valid | source | meaning |\n|---|---|---|---|---|---|\n"
            ));
            current = h;
        }
        let default = match default_of(&docs[*doc_index], path) {
            Ok(Some(v)) => format!("`{}`", show(&v)),
            Ok(None) => "*absent*".into(),
            Err(()) => format!("*required* (e.g. `{}`)", show(example)),
        };
        let valid = match choices_of(&docs[*doc_index], path) {
            Some(c) if field.range.is_empty() => c,
            Some(c) => format!("{c}; {}", field.range),
            None => field.range.to_string(),
        };
        let key = path.rsplit_once('.').map_or(path.as_str(), |(_, k)| k);
        out.push_str(&format!(
            "| `{key}` | {} | {default} | {} | {} | {} |\n",
            field.unit,
            cell(&valid),
            cell(field.source),
            cell(field.doc)
        ));
    }
    Ok(out)
}

fn cell(s: &str) -> String {
    if s.is_empty() {
        "".into()
    } else {
        s.replace('|', "\\|")
    }
}

/// Every field: unit, range, source and meaning.
pub const FIELDS: &[FieldDoc] = &[
    FieldDoc {
        path: "simulation.start_utc",
        unit: "-",
        range: "ISO 8601 UTC, e.g. `2019-07-10T22:15:00Z`",
        source: "§12",
        doc: "Start epoch, ISO 8601 UTC.",
    },
    FieldDoc {
        path: "simulation.duration_s",
        unit: "s",
        range: "≥ dt_s, finite",
        source: "",
        doc: "Duration.",
    },
    FieldDoc {
        path: "simulation.dt_s",
        unit: "s",
        range: "> 0, a whole number of nanoseconds",
        source: "ch. 10 (1 s bus)",
        doc: "Bus step.",
    },
    FieldDoc {
        path: "simulation.rotor_substeps",
        unit: "-",
        range: "≥ 1",
        source: "§7 (motor model needs sub-steps)",
        doc: "Rotor and motor-driver sub-steps per bus step.",
    },
    FieldDoc {
        path: "simulation.seed",
        unit: "-",
        range: "0 … 2⁶⁴−1",
        source: "",
        doc: "Seed of every random stream (each device derives its own from it and its id).",
    },
    FieldDoc {
        path: "orbit:sun_synchronous.altitude_km",
        unit: "km",
        range: "> 0 (LEO)",
        source: "§3, §5.2 (inclination from J2)",
        doc: "Altitude above the equatorial radius.",
    },
    FieldDoc {
        path: "orbit:sun_synchronous.ltan_h",
        unit: "h",
        range: "0 … 24",
        source: "§5.2",
        doc: "Local time of the ascending node (12 = noon/midnight orbit).",
    },
    FieldDoc {
        path: "orbit:sun_synchronous.start_latitude_deg",
        unit: "deg",
        range: "−i … i",
        source: "§12",
        doc: "Geocentric latitude at the start.",
    },
    FieldDoc {
        path: "orbit:sun_synchronous.pass",
        unit: "-",
        range: "",
        source: "",
        doc: "`ascending` or `descending` pass at the start.",
    },
    FieldDoc {
        path: "orbit:sun_synchronous.eccentricity",
        unit: "-",
        range: "0 ≤ e < 1",
        source: "§5.1",
        doc: "Eccentricity.",
    },
    FieldDoc {
        path: "orbit:elements.a_km",
        unit: "km",
        range: "> Earth radius",
        source: "§5.1",
        doc: "Semi-major axis.",
    },
    FieldDoc {
        path: "orbit:elements.e",
        unit: "-",
        range: "0 ≤ e < 1",
        source: "§5.1",
        doc: "Eccentricity.",
    },
    FieldDoc {
        path: "orbit:elements.i_deg",
        unit: "deg",
        range: "0 … 180",
        source: "§5.1",
        doc: "Inclination.",
    },
    FieldDoc {
        path: "orbit:elements.raan_deg",
        unit: "deg",
        range: "any",
        source: "§5.1",
        doc: "Right ascension of the ascending node.",
    },
    FieldDoc {
        path: "orbit:elements.argp_deg",
        unit: "deg",
        range: "any",
        source: "§5.1",
        doc: "Argument of perigee.",
    },
    FieldDoc {
        path: "orbit:elements.m0_deg",
        unit: "deg",
        range: "any",
        source: "§5.1",
        doc: "Mean anomaly.",
    },
    FieldDoc {
        path: "spacecraft.inertia_stowed_kg_m2",
        unit: "kg m²",
        range: "symmetric positive definite 3×3",
        source: "§3 (inertia figure missing, our values)",
        doc: "Hub inertia with the panels stowed, rows.",
    },
    FieldDoc {
        path: "spacecraft.inertia_deployed_kg_m2",
        unit: "kg m²",
        range: "symmetric positive definite 3×3",
        source: "§3",
        doc: "Hub inertia with the panels deployed, rows.",
    },
    FieldDoc {
        path: "spacecraft.deployed",
        unit: "-",
        range: "",
        source: "",
        doc: "Panels deployed at the start.",
    },
    FieldDoc {
        path: "spacecraft.initial_rate_deg_s",
        unit: "deg/s",
        range: "finite 3-vector",
        source: "§12 (mission: [1.72, 2.29, 2.29])",
        doc: "Initial body rate: with respect to the inertial frame, or to LVLH when the initial attitude is given in LVLH.",
    },
    FieldDoc {
        path: "spacecraft.initial_attitude_q_bi",
        unit: "-",
        range: "finite, non-zero; normalised on reading",
        source: "eq. 7–9 (scalar last)",
        doc: "Initial attitude `q̄_BI`, scalar last (ignored when `initial_attitude_lvlh_euler123_deg` is given).",
    },
    FieldDoc {
        path: "spacecraft.initial_attitude_lvlh_euler123_deg",
        unit: "deg",
        range: "finite 3-vector",
        source: "eq. 141–145",
        doc: "Initial attitude relative to LVLH as 1-2-3 Euler angles (roll, pitch, yaw).",
    },
    FieldDoc {
        path: "spacecraft.geometry.com_offset_m",
        unit: "m",
        range: "finite",
        source: "§3, table 2",
        doc: "Centre of mass relative to the box's geometric centre, body axes (Δx > 0 ahead, Δz > 0 below the centre).",
    },
    FieldDoc {
        path: "spacecraft.geometry.body.length_x_m",
        unit: "m",
        range: "finite",
        source: "§3, table 2",
        doc: "Length along body x (ahead).",
    },
    FieldDoc {
        path: "spacecraft.geometry.body.width_y_m",
        unit: "m",
        range: "finite",
        source: "§3, table 2",
        doc: "Width along body y (right).",
    },
    FieldDoc {
        path: "spacecraft.geometry.body.height_z_m",
        unit: "m",
        range: "finite",
        source: "§3, table 2",
        doc: "Height along body z (down).",
    },
    FieldDoc {
        path: "spacecraft.geometry.wings.chord_x_m",
        unit: "m",
        range: "finite",
        source: "table 2",
        doc: "Wing length along body x (table 2: l_x).",
    },
    FieldDoc {
        path: "spacecraft.geometry.wings.span_y_m",
        unit: "m",
        range: "finite",
        source: "§3, table 2",
        doc: "Deployed span of one wing along body y, from hinge to tip (l_w).",
    },
    FieldDoc {
        path: "spacecraft.geometry.wings.segments",
        unit: "-",
        range: "",
        source: "§3",
        doc: "Number of fold segments (4 in §3); a stowed segment is `span_y_m / segments` high.",
    },
    FieldDoc {
        path: "spacecraft.geometry.wings.state",
        unit: "-",
        range: "",
        source: "§3, table 2",
        doc: "Stowed or deployed.",
    },
    FieldDoc {
        path: "spacecraft.geometry.optics.body.absorbed",
        unit: "-",
        range: "",
        source: "§3, table 2",
        doc: "Absorbed fraction ρ_a.",
    },
    FieldDoc {
        path: "spacecraft.geometry.optics.body.specular",
        unit: "-",
        range: "",
        source: "§3, table 2",
        doc: "Specularly reflected fraction ρ_s.",
    },
    FieldDoc {
        path: "spacecraft.geometry.optics.body.diffuse",
        unit: "-",
        range: "",
        source: "§3, table 2",
        doc: "Diffusely (Lambertian) reflected fraction ρ_d.",
    },
    FieldDoc {
        path: "spacecraft.geometry.optics.wing_top.absorbed",
        unit: "-",
        range: "",
        source: "§3, table 2",
        doc: "Absorbed fraction ρ_a.",
    },
    FieldDoc {
        path: "spacecraft.geometry.optics.wing_top.specular",
        unit: "-",
        range: "",
        source: "§3, table 2",
        doc: "Specularly reflected fraction ρ_s.",
    },
    FieldDoc {
        path: "spacecraft.geometry.optics.wing_top.diffuse",
        unit: "-",
        range: "",
        source: "§3, table 2",
        doc: "Diffusely (Lambertian) reflected fraction ρ_d.",
    },
    FieldDoc {
        path: "spacecraft.geometry.optics.wing_bottom.absorbed",
        unit: "-",
        range: "",
        source: "§3, table 2",
        doc: "Absorbed fraction ρ_a.",
    },
    FieldDoc {
        path: "spacecraft.geometry.optics.wing_bottom.specular",
        unit: "-",
        range: "",
        source: "§3, table 2",
        doc: "Specularly reflected fraction ρ_s.",
    },
    FieldDoc {
        path: "spacecraft.geometry.optics.wing_bottom.diffuse",
        unit: "-",
        range: "",
        source: "§3, table 2",
        doc: "Diffusely (Lambertian) reflected fraction ρ_d.",
    },
    FieldDoc {
        path: "environment.magnetic_model",
        unit: "-",
        range: "",
        source: "§6.5 (WMM), IGRF-14",
        doc: "Geomagnetic model: `wmm2015`, `wmm2015v2`, `wmm2025`, `igrf14` or `dipole`.",
    },
    FieldDoc {
        path: "environment.albedo_reflectance",
        unit: "-",
        range: "0 … 1",
        source: "§6.6",
        doc: "Mean Earth reflectance for the albedo seen by the sun sensor.",
    },
    FieldDoc {
        path: "environment.update_period_s",
        unit: "s",
        range: "> 0; a whole number of steps",
        source: "",
        doc: "Period at which the plant evaluates the slow models (geomagnetic field, NRLMSISE-00 density, Sun ephemeris), interpolating between (a whole number of steps; `dt_s` or less: every step). Error bounds in `adcs_plant`'s documentation.",
    },
    FieldDoc {
        path: "environment.space_weather.f107_sfu",
        unit: "sfu",
        range: "≥ 0",
        source: "§6.3 (NRLMSISE-00), thesis 150",
        doc: "F10.7 of the previous day.",
    },
    FieldDoc {
        path: "environment.space_weather.f107a_sfu",
        unit: "sfu",
        range: "≥ 0",
        source: "§6.3, thesis 150",
        doc: "81-day mean F10.7.",
    },
    FieldDoc {
        path: "environment.space_weather.ap",
        unit: "-",
        range: "≥ 0",
        source: "§6.3, thesis 4",
        doc: "Daily Ap.",
    },
    FieldDoc {
        path: "environment.disturbances.gravity_gradient",
        unit: "-",
        range: "",
        source: "§6.1",
        doc: "Gravity-gradient torque.",
    },
    FieldDoc {
        path: "environment.disturbances.aerodynamic",
        unit: "-",
        range: "",
        source: "§6.2–6.3",
        doc: "Aerodynamic torque (ray-traced panels, NRLMSISE-00 density).",
    },
    FieldDoc {
        path: "environment.disturbances.solar_radiation",
        unit: "-",
        range: "",
        source: "§13.2 (neglected by the thesis)",
        doc: "Solar radiation pressure torque (neglected by the thesis).",
    },
    FieldDoc {
        path: "devices.off_at_start",
        unit: "-",
        range: "",
        source: "",
        doc: "Devices switched off at the start.",
    },
    FieldDoc {
        path: "devices.wheels[].name",
        unit: "-",
        range: "unique, ≤ 24 printable ASCII bytes",
        source: "",
        doc: "Unique name.",
    },
    FieldDoc {
        path: "devices.wheels[].id",
        unit: "-",
        range: "unique",
        source: "",
        doc: "Unique id.",
    },
    FieldDoc {
        path: "devices.wheels[].axis",
        unit: "-",
        range: "non-zero finite 3-vector (normalised)",
        source: "ch. 9 (eq. 138 pyramids)",
        doc: "Spin axis, body frame (normalised on reading).",
    },
    FieldDoc {
        path: "knowledge.inertia_stowed_kg_m2",
        unit: "kg m²",
        range: "symmetric positive definite 3×3 (absent: spacecraft.inertia_stowed_kg_m2)",
        source: "§8–§10 (the estimate J of eq. 146)",
        doc: "The inertia the flight software believes with the panels stowed (the ads's estimate); the plant flies `spacecraft.inertia_stowed_kg_m2`.",
    },
    FieldDoc {
        path: "knowledge.inertia_deployed_kg_m2",
        unit: "kg m²",
        range: "symmetric positive definite 3×3 (absent: spacecraft.inertia_deployed_kg_m2)",
        source: "§8–§10 (the estimate J of eq. 146)",
        doc: "The inertia the flight software believes with the panels deployed.",
    },
    FieldDoc {
        path: "knowledge.wheels[].name",
        unit: "-",
        range: "a wheel of devices.wheels or of an add_wheel event, once",
        source: "ch. 9",
        doc: "The wheel whose node believes another spin axis than the mounted one.",
    },
    FieldDoc {
        path: "knowledge.wheels[].axis",
        unit: "-",
        range: "non-zero finite 3-vector (normalised)",
        source: "ch. 9 (the axis of eq. 132)",
        doc: "The spin axis the wheel's node believes and projects the command on; the plant spins the rotor about `devices.wheels[].axis`.",
    },
    FieldDoc {
        path: "devices.wheels[].initial_speed_rpm",
        unit: "rpm",
        range: "|ω| ≤ max_speed_rad_s",
        source: "table 7",
        doc: "Initial rotor speed.",
    },
    FieldDoc {
        path: "devices.wheels[].distribution",
        unit: "-",
        range: "",
        source: "eq. 132, eq. 101–102, §13.2",
        doc: "How this wheel's node shares the control torque: `dot` (default, eq. 132), `pseudo_inverse` (its row of the central eq. 101–102 for the scenario's initial wheels), `registry` (minimum-norm row from the wheels present) or `blind` (adaptive row).",
    },
    FieldDoc {
        path: "devices.wheels[].params.voltage_limit_v",
        unit: "V",
        range: "> 0",
        source: "table 7",
        doc: "Supply voltage limit `|U| ≤`.",
    },
    FieldDoc {
        path: "devices.wheels[].params.resistance_ohm",
        unit: "Ω",
        range: "> 0",
        source: "table 7",
        doc: "Winding resistance `R`.",
    },
    FieldDoc {
        path: "devices.wheels[].params.torque_constant_nm_per_a",
        unit: "N m/A",
        range: "> 0",
        source: "table 7",
        doc: "Torque constant `K_m`.",
    },
    FieldDoc {
        path: "devices.wheels[].params.back_emf_v_s_per_rad",
        unit: "V s/rad",
        range: "≥ 0",
        source: "table 7",
        doc: "Back-EMF constant `K_e`.",
    },
    FieldDoc {
        path: "devices.wheels[].params.current_limit_a",
        unit: "A",
        range: "> 0",
        source: "table 7",
        doc: "Current limit `|I| ≤`.",
    },
    FieldDoc {
        path: "devices.wheels[].params.coulomb_friction_nm",
        unit: "N m",
        range: "≥ 0",
        source: "table 7",
        doc: "Coulomb friction `C_c`.",
    },
    FieldDoc {
        path: "devices.wheels[].params.viscous_friction_nm_s_per_rad",
        unit: "N m s/rad",
        range: "≥ 0",
        source: "table 7",
        doc: "Viscous friction `C_d`.",
    },
    FieldDoc {
        path: "devices.wheels[].params.coulomb_smoothing_rad_s",
        unit: "rad/s",
        range: "> 0",
        source: "table 7",
        doc: "Half-width `ω_ε` of the linear band that regularises `sgn(ω)`.",
    },
    FieldDoc {
        path: "devices.wheels[].params.rotor_inertia_kg_m2",
        unit: "kg m²",
        range: "> 0",
        source: "table 7",
        doc: "Rotor inertia about the spin axis `J`.",
    },
    FieldDoc {
        path: "devices.wheels[].params.max_speed_rad_s",
        unit: "rad/s",
        range: "> 0",
        source: "table 7",
        doc: "Speed limit `|ω| ≤`.",
    },
    FieldDoc {
        path: "devices.sensors.not_fitted",
        unit: "-",
        range: "",
        source: "",
        doc: "Devices not carried at all.",
    },
    FieldDoc {
        path: "devices.sensors.gyro_coarse.arw_rad_per_sqrt_s",
        unit: "rad/√s",
        range: "≥ 0",
        source: "eq. 84–89, table 3 (BMG250)",
        doc: "Angular random walk coefficient `N` (white rate noise of PSD `N²`).",
    },
    FieldDoc {
        path: "devices.sensors.gyro_coarse.bias_instability_rad_per_s",
        unit: "rad/s",
        range: "≥ 0",
        source: "table 3 (BMG250)",
        doc: "Bias instability: stationary standard deviation `σ_GM` of the Gauss–Markov bias.",
    },
    FieldDoc {
        path: "devices.sensors.gyro_coarse.bias_correlation_time_s",
        unit: "s",
        range: "> 0",
        source: "eq. 89",
        doc: "Correlation time `T_c` of the Gauss–Markov bias (> 0; infinity gives a constant bias).",
    },
    FieldDoc {
        path: "devices.sensors.gyro_coarse.turn_on_bias_sigma_rad_per_s",
        unit: "rad/s",
        range: "≥ 0",
        source: "table 3 (BMG250)",
        doc: "Standard deviation of the constant turn-on bias, per axis.",
    },
    FieldDoc {
        path: "devices.sensors.gyro_coarse.max_rate_rad_per_s",
        unit: "rad/s",
        range: "> 0",
        source: "table 3 (BMG250)",
        doc: "Measurement range: outputs saturate at ± this rate.",
    },
    FieldDoc {
        path: "devices.sensors.gyro_coarse.quantisation_rad_per_s",
        unit: "rad/s",
        range: "> 0",
        source: "table 3 (BMG250)",
        doc: "Output resolution; `None` for a continuous output.",
    },
    FieldDoc {
        path: "devices.sensors.gyro_precise.arw_rad_per_sqrt_s",
        unit: "rad/√s",
        range: "≥ 0",
        source: "eq. 84–89, table 4 (STIM210)",
        doc: "Angular random walk coefficient `N` (white rate noise of PSD `N²`).",
    },
    FieldDoc {
        path: "devices.sensors.gyro_precise.bias_instability_rad_per_s",
        unit: "rad/s",
        range: "≥ 0",
        source: "table 4 (STIM210)",
        doc: "Bias instability: stationary standard deviation `σ_GM` of the Gauss–Markov bias.",
    },
    FieldDoc {
        path: "devices.sensors.gyro_precise.bias_correlation_time_s",
        unit: "s",
        range: "> 0",
        source: "eq. 89",
        doc: "Correlation time `T_c` of the Gauss–Markov bias (> 0; infinity gives a constant bias).",
    },
    FieldDoc {
        path: "devices.sensors.gyro_precise.turn_on_bias_sigma_rad_per_s",
        unit: "rad/s",
        range: "≥ 0",
        source: "table 4 (STIM210)",
        doc: "Standard deviation of the constant turn-on bias, per axis.",
    },
    FieldDoc {
        path: "devices.sensors.gyro_precise.max_rate_rad_per_s",
        unit: "rad/s",
        range: "> 0",
        source: "table 4 (STIM210)",
        doc: "Measurement range: outputs saturate at ± this rate.",
    },
    FieldDoc {
        path: "devices.sensors.gyro_precise.quantisation_rad_per_s",
        unit: "rad/s",
        range: "> 0",
        source: "table 4 (STIM210)",
        doc: "Output resolution; `None` for a continuous output.",
    },
    FieldDoc {
        path: "devices.sensors.sun_sensor.noise_sigma",
        unit: "-",
        range: "≥ 0",
        source: "§7.2",
        doc: "White noise per differential axis, relative to the full-sun signal (dimensionless).",
    },
    FieldDoc {
        path: "devices.sensors.sun_sensor.min_signal",
        unit: "-",
        range: "≥ 0",
        source: "§7.2",
        doc: "Minimum length of the noisy light vector for a valid direction (relative to full sun).",
    },
    FieldDoc {
        path: "devices.sensors.mag_inner.noise_sigma_t",
        unit: "T",
        range: "≥ 0",
        source: "§7.3 (IIS2MDC datasheet)",
        doc: "White noise standard deviation per axis.",
    },
    FieldDoc {
        path: "devices.sensors.mag_inner.bias_sigma_t",
        unit: "T",
        range: "≥ 0",
        source: "§7.3 (IIS2MDC datasheet)",
        doc: "Stationary standard deviation of the Gauss–Markov bias per axis.",
    },
    FieldDoc {
        path: "devices.sensors.mag_inner.bias_correlation_time_s",
        unit: "s",
        range: "> 0",
        source: "§7.3 (IIS2MDC datasheet)",
        doc: "Correlation time of the bias.",
    },
    FieldDoc {
        path: "devices.sensors.mag_inner.resolution_t",
        unit: "T",
        range: "> 0",
        source: "§7.3 (IIS2MDC datasheet)",
        doc: "Output resolution; `None` for a continuous output.",
    },
    FieldDoc {
        path: "devices.sensors.mag_inner.requires_deployment",
        unit: "-",
        range: "",
        source: "§7.3 (IIS2MDC datasheet)",
        doc: "The sensor is on a boom and gives readings only once deployed.",
    },
    FieldDoc {
        path: "devices.sensors.mag_outer.noise_sigma_t",
        unit: "T",
        range: "≥ 0",
        source: "§7.3 (BMM150 datasheet)",
        doc: "White noise standard deviation per axis.",
    },
    FieldDoc {
        path: "devices.sensors.mag_outer.bias_sigma_t",
        unit: "T",
        range: "≥ 0",
        source: "§7.3 (BMM150 datasheet)",
        doc: "Stationary standard deviation of the Gauss–Markov bias per axis.",
    },
    FieldDoc {
        path: "devices.sensors.mag_outer.bias_correlation_time_s",
        unit: "s",
        range: "> 0",
        source: "§7.3 (BMM150 datasheet)",
        doc: "Correlation time of the bias.",
    },
    FieldDoc {
        path: "devices.sensors.mag_outer.resolution_t",
        unit: "T",
        range: "> 0",
        source: "§7.3 (BMM150 datasheet)",
        doc: "Output resolution; `None` for a continuous output.",
    },
    FieldDoc {
        path: "devices.sensors.mag_outer.requires_deployment",
        unit: "-",
        range: "",
        source: "§7.3 (BMM150 datasheet)",
        doc: "The sensor is on a boom and gives readings only once deployed.",
    },
    FieldDoc {
        path: "devices.sensors.star_tracker.systematic_sigma_rad",
        unit: "rad",
        range: "≥ 0",
        source: "§7.4 (KU Leuven star tracker)",
        doc: "Stationary standard deviation of the systematic error angle about body x, y, z.",
    },
    FieldDoc {
        path: "devices.sensors.star_tracker.systematic_correlation_time_s",
        unit: "s",
        range: "> 0",
        source: "§7.4 (KU Leuven star tracker)",
        doc: "Correlation time of the systematic error.",
    },
    FieldDoc {
        path: "devices.sensors.star_tracker.component_noise_sigma",
        unit: "-",
        range: "≥ 0",
        source: "§7.4 (KU Leuven star tracker)",
        doc: "White noise added to each quaternion component (dimensionless).",
    },
    FieldDoc {
        path: "devices.sensors.star_tracker.component_quantisation",
        unit: "-",
        range: "> 0",
        source: "§7.4 (KU Leuven star tracker)",
        doc: "Quantisation step of each quaternion component; `None` for none.",
    },
    FieldDoc {
        path: "devices.sensors.star_tracker.boresight_b",
        unit: "-",
        range: "",
        source: "§7.4 (KU Leuven star tracker)",
        doc: "Boresight direction, body frame (normalised on use).",
    },
    FieldDoc {
        path: "devices.sensors.star_tracker.sun_exclusion_half_angle_rad",
        unit: "rad",
        range: "≥ 0",
        source: "§7.4 (KU Leuven star tracker)",
        doc: "Sun exclusion half-angle around the boresight.",
    },
    FieldDoc {
        path: "devices.sensors.star_tracker.max_rate_rad_per_s",
        unit: "rad/s",
        range: "≥ 0",
        source: "§7.4 (KU Leuven star tracker)",
        doc: "Maximum body rate for a valid solution.",
    },
    FieldDoc {
        path: "control.navigation",
        unit: "-",
        range: "",
        source: "ch. 8 (MEKF)",
        doc: "`mekf` (the estimator on the sensors) or `perfect` (truth passed through).",
    },
    FieldDoc {
        path: "control.target_euler123_deg",
        unit: "deg",
        range: "finite 3-vector",
        source: "eq. 141–145",
        doc: "Target attitude at the start: 1-2-3 Euler angles in LVLH.",
    },
    FieldDoc {
        path: "control.omega_n_rad_s",
        unit: "rad/s",
        range: "> 0",
        source: "eq. 152",
        doc: "Closed-loop natural frequency ωn (eq. 152).",
    },
    FieldDoc {
        path: "control.zeta",
        unit: "-",
        range: "> 0",
        source: "eq. 153",
        doc: "Closed-loop damping ζ (eq. 153).",
    },
    FieldDoc {
        path: "control.momentum_management",
        unit: "-",
        range: "",
        source: "eq. 179",
        doc: "Blind null-space momentum management in every wheel (eq. 179).",
    },
    FieldDoc {
        path: "control.target_q_bi",
        unit: "-",
        range: "finite, non-zero",
        source: "eq. 7–9",
        doc: "Inertially fixed target `q̄_BI` (scalar last) instead of the LVLH one; the benchmark scenario's inertial pointing. `None`: `target_euler123_deg` in LVLH.",
    },
    FieldDoc {
        path: "power.capacity_wh",
        unit: "Wh",
        range: "> 0",
        source: "not given by the thesis",
        doc: "Battery capacity.",
    },
    FieldDoc {
        path: "power.initial_level",
        unit: "-",
        range: "0 … 1",
        source: "not given by the thesis",
        doc: "State of charge at the start, 0…1.",
    },
    FieldDoc {
        path: "power.solar_constant_w_m2",
        unit: "W/m²",
        range: "finite",
        source: "not given by the thesis (our values)",
        doc: "Irradiance at 1 AU (default 1361).",
    },
    FieldDoc {
        path: "power.panels_stowed[].normal_b",
        unit: "-",
        range: "",
        source: "not given by the thesis (our values)",
        doc: "Outward normal of the cells, body axes (normalised on use).",
    },
    FieldDoc {
        path: "power.panels_stowed[].area_m2",
        unit: "m²",
        range: "finite",
        source: "not given by the thesis (our values)",
        doc: "Cell area.",
    },
    FieldDoc {
        path: "power.panels_stowed[].efficiency",
        unit: "-",
        range: "",
        source: "not given by the thesis (our values)",
        doc: "Cell efficiency times packing factor.",
    },
    FieldDoc {
        path: "power.panels_deployed[].normal_b",
        unit: "-",
        range: "",
        source: "not given by the thesis (our values)",
        doc: "Outward normal of the cells, body axes (normalised on use).",
    },
    FieldDoc {
        path: "power.panels_deployed[].area_m2",
        unit: "m²",
        range: "finite",
        source: "not given by the thesis (our values)",
        doc: "Cell area.",
    },
    FieldDoc {
        path: "power.panels_deployed[].efficiency",
        unit: "-",
        range: "",
        source: "not given by the thesis (our values)",
        doc: "Cell efficiency times packing factor.",
    },
    FieldDoc {
        path: "power.loads.base_w",
        unit: "W",
        range: "finite",
        source: "not given by the thesis (our values)",
        doc: "Always-on consumers (computers, radio, heaters).",
    },
    FieldDoc {
        path: "power.loads.gyro_coarse_w",
        unit: "W",
        range: "finite",
        source: "not given by the thesis (our values)",
        doc: "Coarse gyro.",
    },
    FieldDoc {
        path: "power.loads.gyro_precise_w",
        unit: "W",
        range: "finite",
        source: "not given by the thesis (our values)",
        doc: "Precise gyro.",
    },
    FieldDoc {
        path: "power.loads.sun_sensor_w",
        unit: "W",
        range: "finite",
        source: "not given by the thesis (our values)",
        doc: "Sun sensor.",
    },
    FieldDoc {
        path: "power.loads.mag_inner_w",
        unit: "W",
        range: "finite",
        source: "not given by the thesis (our values)",
        doc: "Inner magnetometer.",
    },
    FieldDoc {
        path: "power.loads.mag_outer_w",
        unit: "W",
        range: "finite",
        source: "not given by the thesis (our values)",
        doc: "Outer magnetometer.",
    },
    FieldDoc {
        path: "power.loads.star_tracker_w",
        unit: "W",
        range: "finite",
        source: "not given by the thesis (our values)",
        doc: "Star tracker.",
    },
    FieldDoc {
        path: "power.loads.magnetorquers_w",
        unit: "W",
        range: "finite",
        source: "not given by the thesis (our values)",
        doc: "Magnetorquers while driven.",
    },
    FieldDoc {
        path: "power.loads.wheel_w",
        unit: "W",
        range: "finite",
        source: "not given by the thesis (our values)",
        doc: "Each powered reaction wheel.",
    },
    FieldDoc {
        path: "modes.h_regulation_nms",
        unit: "N m s",
        range: "finite",
        source: "§11",
        doc: "a10 → a20 below this `H` (default 0.05: below the 4-wheel pyramid's ≈ 0.1 N m s capacity on any axis, §11 \"somewhat below the maximum momentum\").",
    },
    FieldDoc {
        path: "modes.h_deploy_nms",
        unit: "N m s",
        range: "finite",
        source: "ch. 11, tables 9–11",
        doc: "a20 → a30 (deploy) below this `H` (default 0.02, \"very small\").",
    },
    FieldDoc {
        path: "modes.h_detumble_nms",
        unit: "N m s",
        range: "finite",
        source: "§11",
        doc: "Back to a10 above this `H` (default 0.2: above any SAR roll, §11).",
    },
    FieldDoc {
        path: "modes.dwell_s",
        unit: "s",
        range: "finite",
        source: "ch. 11, tables 9–11",
        doc: "Time a momentum threshold must hold before it counts (default 60).",
    },
    FieldDoc {
        path: "modes.eps_regulation_off",
        unit: "-",
        range: "> 0",
        source: "eq. 180",
        doc: "Regulation off above this ε (eq. 180) (default 10).",
    },
    FieldDoc {
        path: "modes.eps_regulation_on",
        unit: "-",
        range: "> 0",
        source: "eq. 180",
        doc: "Regulation back on below this ε (default 5).",
    },
    FieldDoc {
        path: "modes.eps_star_tracker_on",
        unit: "-",
        range: "> 0",
        source: "eq. 180",
        doc: "Star tracker on above this ε (default 5).",
    },
    FieldDoc {
        path: "modes.star_tracker_min_on_s",
        unit: "s",
        range: "finite",
        source: "ch. 11, tables 9–11",
        doc: "Fig. 74 `after(200, sec)`.",
    },
    FieldDoc {
        path: "modes.battery_low",
        unit: "-",
        range: "0 … 1",
        source: "ch. 11",
        doc: "Critical battery level (thesis 0.1).",
    },
    FieldDoc {
        path: "modes.battery_high",
        unit: "-",
        range: "0 … 1, > battery_low",
        source: "ch. 11",
        doc: "Battery level for precise sensors and to come back on (thesis 0.2).",
    },
    FieldDoc {
        path: "modes.sensor_time_min",
        unit: "min",
        range: "finite",
        source: "ch. 11, tables 9–11",
        doc: "`sensor_time` (default 15).",
    },
    FieldDoc {
        path: "modes.maneuver_time_min",
        unit: "min",
        range: "finite",
        source: "§11",
        doc: "`maneuver_time` (default 7, §11 \"something like seven minutes\").",
    },
    FieldDoc {
        path: "modes.t_min_min",
        unit: "min",
        range: "finite",
        source: "ch. 11, tables 9–11",
        doc: "`t_min`: a pass closer than this when first seen is skipped (default 5).",
    },
    FieldDoc {
        path: "modes.maneuver_s",
        unit: "s",
        range: "finite",
        source: "§11",
        doc: "Time allowed for the roll before `sar_ready` (default 240: §11 \"approximately four minutes to perform any maneuver\").",
    },
    FieldDoc {
        path: "modes.roll_back_s",
        unit: "s",
        range: "finite",
        source: "ch. 11, tables 9–11",
        doc: "Time allowed for the roll back (default 240).",
    },
    FieldDoc {
        path: "modes.sar_roll_deg",
        unit: "deg",
        range: "finite",
        source: "§3",
        doc: "SAR roll about the LVLH x axis (thesis §3: 30).",
    },
    FieldDoc {
        path: "modes.dynamic_control_in_scan",
        unit: "-",
        range: "true or false",
        source: "§11 (departure: docs/DIFFERENCES.md)",
        doc: "Keep the dynamic gains through the SAR scan (b50); false as §11, true in the mission (the cruise gains cannot hold the 30° roll against gravity gradient).",
    },
    FieldDoc {
        path: "control.detumble.law",
        unit: "-",
        range: "a listed law",
        source: "§10.3, table 8",
        doc: "Detumbling law of the magnetorquer node.",
    },
    FieldDoc {
        path: "control.detumble.k_nms",
        unit: "N m s",
        range: "> 0",
        source: "eq. 169",
        doc: "Detumbling gain k (default 8.3765e-3, thesis table 8).",
    },
    FieldDoc {
        path: "control.detumble.rate_factor",
        unit: "-",
        range: "> 0",
        source: "table 8",
        doc: "Rate factor φ of the dynamic laws (table 8: 12).",
    },
    FieldDoc {
        path: "control.detumble.epsilon",
        unit: "-",
        range: "> 0",
        source: "§10.3",
        doc: "Tuning parameter ε of the dynamic laws (§10.3: 1).",
    },
    FieldDoc {
        path: "control.detumble.omega_max_deg_s",
        unit: "deg/s",
        range: "> 0",
        source: "eq. 171, BMG250 datasheet",
        doc: "|ω_max| of eq. 171 (default 2000, the BMG250 range).",
    },
    FieldDoc {
        path: "control.detumble.rate_input",
        unit: "-",
        range: "a listed input",
        source: "§10.3",
        doc: "Rate the gyro laws use: the estimate or the coarse gyro.",
    },
    FieldDoc {
        path: "control.desaturation.enabled",
        unit: "-",
        range: "true or false",
        source: "§10.4.1",
        doc: "Magnetic desaturation of the wheels while pointing (the thesis keeps it always on).",
    },
    FieldDoc {
        path: "control.desaturation.gain_per_s",
        unit: "1/s",
        range: ">= 0",
        source: "eq. 172–174",
        doc: "Desaturation gain k'; absent: eq. 174 from the on-board orbit.",
    },
    FieldDoc {
        path: "control.desaturation.min_momentum_nms",
        unit: "N m s",
        range: ">= 0",
        source: "fig. 65",
        doc: "No desaturation while the wheels' momentum is at or below this (default 0.005).",
    },
    FieldDoc {
        path: "control.duty_cycle.magnetometer_s",
        unit: "s",
        range: "> 0, below 1e6",
        source: "§10.3",
        doc: "Magnetometer window of the magnetorquer node's cycle, coils off (default 2: two readings for Ḃ).",
    },
    FieldDoc {
        path: "control.duty_cycle.torquer_s",
        unit: "s",
        range: ">= 0, below 1e6",
        source: "§10.3",
        doc: "Torquer window: the command of the measure window is held (default 2).",
    },
    FieldDoc {
        path: "control.duty_cycle.dither_s",
        unit: "s",
        range: ">= 0, below 1e6",
        source: "§10.3",
        doc: "Dither (demagnetisation) window before the next measurement (default 1).",
    },
    FieldDoc {
        path: "devices.magnetorquers.max_dipole_am2",
        unit: "A m²",
        range: "3 values > 0",
        source: "§3 (Infante coils)",
        doc: "Per-axis dipole limits of the coils, seen by the plant and the magnetorquer node (default 0.52, 0.52, 1.0).",
    },
    FieldDoc {
        path: "power.loads.survival_base_w",
        unit: "W",
        range: ">= 0, <= base_w",
        source: "docs/power.md",
        doc: "Platform load in survival mode (absent: base_w).",
    },
    FieldDoc {
        path: "requirements[].metric",
        unit: "-",
        range: "a run metric of the scenario",
        source: "crates/metrics/src/requirements.rs",
        doc: "Run metric the requirement bounds (evaluated at the end of `adcs run`; exit 3 when one fails).",
    },
    FieldDoc {
        path: "requirements[].max",
        unit: "metric's",
        range: "finite, >= min",
        source: "-",
        doc: "Largest acceptable value (inclusive; at least one of max and min).",
    },
    FieldDoc {
        path: "requirements[].min",
        unit: "metric's",
        range: "finite, <= max",
        source: "-",
        doc: "Smallest acceptable value (inclusive).",
    },
    FieldDoc {
        path: "modes.sar[].utc",
        unit: "-",
        range: "ISO 8601 UTC, in time order",
        source: "§12",
        doc: "`JD_mission` as a UTC epoch (ISO 8601): the time over the target.",
    },
    FieldDoc {
        path: "modes.sar[].scan_duration_s",
        unit: "s",
        range: "> 0",
        source: "§12",
        doc: "Length of the scan, centred on `utc`.",
    },
    FieldDoc {
        path: "recording.bus_period_s",
        unit: "s",
        range: "> 0 (rounded to whole steps)",
        source: "",
        doc: "Simulated time between two recorded steps of the bus messages, rounded to whole steps (absent: every step, or every 10 s in runs longer than 6 h). Membership changes and the node log are always written.",
    },
    FieldDoc {
        path: "recording.view_period_s",
        unit: "s",
        range: "> 0 (rounded to whole steps)",
        source: "",
        doc: "Simulated time between two views, rounded to whole steps (absent: the views' default period for the run's length).",
    },
    FieldDoc {
        path: "timeline:fail_wheel.t_s",
        unit: "s",
        range: "0 … duration_s, in time order",
        source: "",
        doc: "Time from the start.",
    },
    FieldDoc {
        path: "timeline:fail_wheel.wheel",
        unit: "-",
        range: "",
        source: "",
        doc: "Wheel name.",
    },
    FieldDoc {
        path: "timeline:fail_wheel.mode",
        unit: "-",
        range: "",
        source: "",
        doc: "Failure mode.",
    },
    FieldDoc {
        path: "timeline:recover_wheel.t_s",
        unit: "s",
        range: "0 … duration_s, in time order",
        source: "",
        doc: "Time.",
    },
    FieldDoc {
        path: "timeline:recover_wheel.wheel",
        unit: "-",
        range: "",
        source: "",
        doc: "Wheel name.",
    },
    FieldDoc {
        path: "timeline:remove_wheel.t_s",
        unit: "s",
        range: "0 … duration_s, in time order",
        source: "",
        doc: "Time.",
    },
    FieldDoc {
        path: "timeline:remove_wheel.wheel",
        unit: "-",
        range: "",
        source: "",
        doc: "Wheel name.",
    },
    FieldDoc {
        path: "timeline:add_wheel.t_s",
        unit: "s",
        range: "0 … duration_s, in time order",
        source: "",
        doc: "Time.",
    },
    FieldDoc {
        path: "timeline:power.t_s",
        unit: "s",
        range: "0 … duration_s, in time order",
        source: "",
        doc: "Time.",
    },
    FieldDoc {
        path: "timeline:power.device",
        unit: "-",
        range: "",
        source: "",
        doc: "The device.",
    },
    FieldDoc {
        path: "timeline:power.on",
        unit: "-",
        range: "",
        source: "",
        doc: "On or off.",
    },
    FieldDoc {
        path: "timeline:deploy.t_s",
        unit: "s",
        range: "0 … duration_s, in time order",
        source: "",
        doc: "Time.",
    },
    FieldDoc {
        path: "timeline:attitude.t_s",
        unit: "s",
        range: "0 … duration_s, in time order",
        source: "",
        doc: "Time.",
    },
    FieldDoc {
        path: "timeline:attitude.euler123_deg",
        unit: "deg",
        range: "finite 3-vector",
        source: "eq. 141–145",
        doc: "Roll, pitch, yaw.",
    },
    FieldDoc {
        path: "timeline:gains.t_s",
        unit: "s",
        range: "0 … duration_s, in time order",
        source: "",
        doc: "Time.",
    },
    FieldDoc {
        path: "timeline:gains.omega_n_rad_s",
        unit: "rad/s",
        range: "> 0",
        source: "eq. 152, §10.1",
        doc: "Natural frequency ωn.",
    },
    FieldDoc {
        path: "timeline:gains.zeta",
        unit: "-",
        range: "> 0",
        source: "eq. 153, §10.1",
        doc: "Damping ζ.",
    },
    FieldDoc {
        path: "timeline:fail_device.t_s",
        unit: "s",
        range: "0 … duration_s, in time order",
        source: "",
        doc: "Time.",
    },
    FieldDoc {
        path: "timeline:fail_device.device",
        unit: "-",
        range: "",
        source: "",
        doc: "The device.",
    },
    FieldDoc {
        path: "timeline:recover_device.t_s",
        unit: "s",
        range: "0 … duration_s, in time order",
        source: "",
        doc: "Time.",
    },
    FieldDoc {
        path: "timeline:recover_device.device",
        unit: "-",
        range: "",
        source: "",
        doc: "The device.",
    },
    FieldDoc {
        path: "timeline:deploy_fault.t_s",
        unit: "s",
        range: "0 … duration_s, in time order",
        source: "",
        doc: "Time.",
    },
    FieldDoc {
        path: "timeline:deploy_fault.part",
        unit: "-",
        range: "",
        source: "",
        doc: "`solar_panels` or `outer_magnetometer`.",
    },
    FieldDoc {
        path: "timeline:low_power.t_s",
        unit: "s",
        range: "0 … duration_s, in time order",
        source: "",
        doc: "Time.",
    },
    FieldDoc {
        path: "timeline:low_power.battery_level",
        unit: "-",
        range: "0 … 1; needs [power]",
        source: "§12",
        doc: "State of charge after the event, 0…1.",
    },
    FieldDoc {
        path: "timeline:add_wheel.wheel.name",
        unit: "-",
        range: "unique, ≤ 24 printable ASCII bytes",
        source: "",
        doc: "Unique name.",
    },
    FieldDoc {
        path: "timeline:add_wheel.wheel.id",
        unit: "-",
        range: "unique",
        source: "",
        doc: "Unique id.",
    },
    FieldDoc {
        path: "timeline:add_wheel.wheel.axis",
        unit: "-",
        range: "non-zero finite 3-vector (normalised)",
        source: "ch. 9 (eq. 138 pyramids)",
        doc: "Spin axis, body frame (normalised on reading).",
    },
    FieldDoc {
        path: "timeline:add_wheel.wheel.initial_speed_rpm",
        unit: "rpm",
        range: "|ω| ≤ max_speed_rad_s",
        source: "table 7",
        doc: "Initial rotor speed.",
    },
    FieldDoc {
        path: "timeline:add_wheel.wheel.distribution",
        unit: "-",
        range: "",
        source: "eq. 132, eq. 101–102, §13.2",
        doc: "How this wheel's node shares the control torque: `dot` (default, eq. 132), `pseudo_inverse` (its row of the central eq. 101–102 for the scenario's initial wheels), `registry` (minimum-norm row from the wheels present) or `blind` (adaptive row).",
    },
    FieldDoc {
        path: "timeline:add_wheel.wheel.params.voltage_limit_v",
        unit: "V",
        range: "> 0",
        source: "table 7",
        doc: "Supply voltage limit `|U| ≤`.",
    },
    FieldDoc {
        path: "timeline:add_wheel.wheel.params.resistance_ohm",
        unit: "Ω",
        range: "> 0",
        source: "table 7",
        doc: "Winding resistance `R`.",
    },
    FieldDoc {
        path: "timeline:add_wheel.wheel.params.torque_constant_nm_per_a",
        unit: "N m/A",
        range: "> 0",
        source: "table 7",
        doc: "Torque constant `K_m`.",
    },
    FieldDoc {
        path: "timeline:add_wheel.wheel.params.back_emf_v_s_per_rad",
        unit: "V s/rad",
        range: "≥ 0",
        source: "table 7",
        doc: "Back-EMF constant `K_e`.",
    },
    FieldDoc {
        path: "timeline:add_wheel.wheel.params.current_limit_a",
        unit: "A",
        range: "> 0",
        source: "table 7",
        doc: "Current limit `|I| ≤`.",
    },
    FieldDoc {
        path: "timeline:add_wheel.wheel.params.coulomb_friction_nm",
        unit: "N m",
        range: "≥ 0",
        source: "table 7",
        doc: "Coulomb friction `C_c`.",
    },
    FieldDoc {
        path: "timeline:add_wheel.wheel.params.viscous_friction_nm_s_per_rad",
        unit: "N m s/rad",
        range: "≥ 0",
        source: "table 7",
        doc: "Viscous friction `C_d`.",
    },
    FieldDoc {
        path: "timeline:add_wheel.wheel.params.coulomb_smoothing_rad_s",
        unit: "rad/s",
        range: "> 0",
        source: "table 7",
        doc: "Half-width `ω_ε` of the linear band that regularises `sgn(ω)`.",
    },
    FieldDoc {
        path: "timeline:add_wheel.wheel.params.rotor_inertia_kg_m2",
        unit: "kg m²",
        range: "> 0",
        source: "table 7",
        doc: "Rotor inertia about the spin axis `J`.",
    },
    FieldDoc {
        path: "timeline:add_wheel.wheel.params.max_speed_rad_s",
        unit: "rad/s",
        range: "> 0",
        source: "table 7",
        doc: "Speed limit `|ω| ≤`.",
    },
];

#[cfg(test)]
mod tests {
    use super::*;

    /// Every leaf of every reference and embedded scenario has an entry, and every entry a leaf.
    #[test]
    fn every_field_has_an_entry_and_every_entry_a_field() {
        let mut all = BTreeMap::new();
        for doc in reference_docs().unwrap() {
            all.extend(leaves(&doc));
        }
        let documented: Vec<&str> = FIELDS.iter().map(|f| f.path).collect();
        let missing: Vec<&String> = all
            .keys()
            .filter(|p| !documented.contains(&p.as_str()))
            .collect();
        assert!(
            missing.is_empty(),
            "fields without an entry in FIELDS: {missing:#?}"
        );
        let stale: Vec<&&str> = documented
            .iter()
            .filter(|p| !all.contains_key(**p))
            .collect();
        assert!(
            stale.is_empty(),
            "entries of FIELDS that are no field: {stale:#?}"
        );
        let mut seen = std::collections::BTreeSet::new();
        for f in FIELDS {
            assert!(seen.insert(f.path), "{} twice in FIELDS", f.path);
        }
    }

    /// Every timeline event the parser knows is in the reference scenarios.
    #[test]
    fn the_reference_scenarios_hold_every_timeline_event() {
        let probe =
            format!("{REFERENCE_SCENARIO}\n[[timeline]]\nt_s = 1.0\nevent = \"__none__\"\n");
        let e = Scenario::parse("probe", &probe).unwrap_err().to_string();
        let (_, list) = e.split_once("expected one of ").unwrap();
        let doc = resolved_doc("reference", REFERENCE_SCENARIO).unwrap();
        let paths: Vec<String> = leaves(&doc).into_keys().collect();
        for variant in list.split(", ") {
            let variant = variant.trim().trim_matches('`');
            assert!(
                paths
                    .iter()
                    .any(|p| p.starts_with(&format!("timeline:{variant}."))),
                "timeline event `{variant}` missing from scenario_reference.toml"
            );
        }
    }

    /// The committed `docs/scenarios.md` is the output of `adcs scenario reference`.
    #[test]
    fn the_committed_reference_is_up_to_date() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/scenarios.md");
        let generated = markdown().unwrap();
        // `ADCS_WRITE_REFERENCE=1 cargo test -p adcs-runtime committed_reference` rewrites it
        // (the same text as `adcs scenario reference`).
        if std::env::var_os("ADCS_WRITE_REFERENCE").is_some() {
            std::fs::write(path, format!("{}\n", generated.trim_end())).unwrap();
        }
        let committed = std::fs::read_to_string(path).unwrap_or_default();
        assert!(
            committed.trim_end() == generated.trim_end(),
            "docs/scenarios.md is stale: run `adcs scenario reference > docs/scenarios.md`"
        );
    }

    #[test]
    fn defaults_and_choices_come_from_the_parser() {
        let doc = resolved_doc("reference", REFERENCE_SCENARIO).unwrap();
        assert_eq!(
            default_of(&doc, "simulation.dt_s"),
            Ok(Some(toml::Value::Float(1.0)))
        );
        assert_eq!(default_of(&doc, "simulation.duration_s"), Err(()));
        let stim210 = adcs_sensors::gyro::GyroParams::stim210();
        assert_eq!(
            default_of(&doc, "devices.sensors.gyro_precise.bias_correlation_time_s"),
            Ok(Some(toml::Value::Float(stim210.bias_correlation_time_s)))
        );
        let c = choices_of(&doc, "environment.magnetic_model").unwrap();
        assert!(c.contains("`igrf14`") && c.contains("`dipole`"), "{c}");
    }
}
