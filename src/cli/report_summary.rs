//! The summary of `adcs report`'s page: tables a person reads, drawn from `summary.json`:
//! the verdict and requirements first, then the SAR scans against the thesis' 0.25° knowledge
//! requirement (§3), the failures and their transients, detumbling and deployment, the battery,
//! the run itself; the transitions of the state machines in a collapsible section.

use serde_json::Value;

/// Thesis §3: attitude knowledge 0.25° (3σ) during a SAR scan.
pub const SAR_KNOWLEDGE_REQUIREMENT_DEG: f64 = 0.25;

/// HTML-escapes text.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn num(v: Option<&Value>) -> Option<f64> {
    v.and_then(Value::as_f64)
}

fn fmt(v: Option<f64>, digits: usize) -> String {
    v.map_or("—".into(), |x| format!("{x:.digits$}"))
}

/// A time in seconds as `h:mm:ss` (and the seconds).
fn hms(t_s: Option<f64>) -> String {
    match t_s {
        Some(t) if t.is_finite() && t >= 0.0 => {
            let s = t.round() as u64;
            format!("{}:{:02}:{:02} ({t:.0} s)", s / 3600, s / 60 % 60, s % 60)
        }
        _ => "—".into(),
    }
}

fn verdict_cell(pass: Option<bool>) -> &'static str {
    match pass {
        Some(true) => "<td class=\"pass\">pass</td>",
        Some(false) => "<td class=\"fail\">fail</td>",
        None => "<td>—</td>",
    }
}

fn table(title: &str, head: &[&str], rows: &[String]) -> String {
    if rows.is_empty() {
        return String::new();
    }
    let head: String = head.iter().map(|h| format!("<th>{h}</th>")).collect();
    format!(
        "<h2>{title}</h2>\n<table>\n<tr>{head}</tr>\n{}\n</table>\n",
        rows.join("\n")
    )
}

/// The summary section of the report page.
pub fn html(summary: &Value) -> String {
    let mut out = String::new();
    // Verdict and requirements (`requirements`, `verdict` of summary.json, when present).
    if let Some(verdict) = summary.get("verdict").and_then(Value::as_str) {
        let class = if verdict == "pass" { "pass" } else { "fail" };
        out.push_str(&format!(
            "<p class=\"verdict {class}\">Verdict: <b>{}</b></p>\n",
            escape(verdict)
        ));
    }
    if let Some(reqs) = summary.get("requirements").and_then(Value::as_array) {
        let rows: Vec<String> = reqs
            .iter()
            .map(|r| {
                format!(
                    "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td>{}</tr>",
                    escape(r.get("metric").and_then(Value::as_str).unwrap_or("?")),
                    fmt(num(r.get("value")), 4),
                    fmt(num(r.get("min")), 4),
                    fmt(num(r.get("max")), 4),
                    verdict_cell(r.get("pass").and_then(Value::as_bool))
                )
            })
            .collect();
        out.push_str(&table(
            "Requirements",
            &["metric", "value", "min", "max", "verdict"],
            &rows,
        ));
    }
    let mission = summary.get("mission");
    if let Some(scans) = mission
        .and_then(|m| m.get("scans"))
        .and_then(Value::as_array)
    {
        let rows: Vec<String> = scans
            .iter()
            .map(|s| {
                let knowledge = num(s.get("max_estimation_error_deg"));
                let performed = s.get("performed").and_then(Value::as_bool) == Some(true);
                let window = s.get("scan_s").and_then(Value::as_array).map(|w| {
                    let t = |i: usize| w.get(i).and_then(Value::as_f64).unwrap_or(f64::NAN);
                    format!(
                        "{:.0} – {:.0} s ({:.2} – {:.2} h)",
                        t(0),
                        t(1),
                        t(0) / 3600.0,
                        t(1) / 3600.0
                    )
                });
                format!(
                    "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>{}</tr>",
                    escape(s.get("utc").and_then(Value::as_str).unwrap_or("?")),
                    if performed { "yes" } else { "no" },
                    window.unwrap_or_else(|| "—".into()),
                    fmt(num(s.get("mean_roll_deg")), 2),
                    fmt(num(s.get("max_pointing_error_deg")), 3),
                    fmt(knowledge, 3),
                    verdict_cell(
                        knowledge.map(|k| performed && k <= SAR_KNOWLEDGE_REQUIREMENT_DEG)
                    )
                )
            })
            .collect();
        out.push_str(&table(
            &format!(
                "SAR scans (knowledge requirement {SAR_KNOWLEDGE_REQUIREMENT_DEG}°, thesis §3)"
            ),
            &[
                "pass over target (UTC)",
                "performed",
                "scan window",
                "mean roll [°]",
                "max pointing error [°]",
                "max knowledge error [°]",
                "≤ 0.25°",
            ],
            &rows,
        ));
    }
    if let Some(failures) = mission
        .and_then(|m| m.get("failures"))
        .and_then(Value::as_array)
    {
        let rows: Vec<String> = failures
            .iter()
            .map(|f| {
                format!(
                    "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                    hms(num(f.get("t_s"))),
                    escape(f.get("what").and_then(Value::as_str).unwrap_or("?")),
                    fmt(num(f.get("pointing_error_before_deg")), 3),
                    fmt(num(f.get("max_pointing_error_deg")), 3),
                )
            })
            .collect();
        out.push_str(&table(
            "Failures and their transients",
            &[
                "time",
                "what",
                "pointing error before [°]",
                "largest pointing error after [°]",
            ],
            &rows,
        ));
    }
    if let Some(m) = mission {
        let mut rows = Vec::new();
        for (label, key) in [
            ("detumbling done (a2x)", "detumbled_t_s"),
            ("solar panels deployed", "panels_deployed_t_s"),
            ("outer magnetometer deployed", "outer_mag_deployed_t_s"),
            ("ready for the mission (a4x)", "ready_t_s"),
        ] {
            rows.push(format!(
                "<tr><td>{label}</td><td>{}</td></tr>",
                hms(num(m.get(key)))
            ));
        }
        out.push_str(&table(
            "Detumbling and deployment",
            &["event", "time"],
            &rows,
        ));
        let mut rows = Vec::new();
        let pct = |v: Option<f64>| v.map_or("—".into(), |x| format!("{:.1} %", 100.0 * x));
        rows.push(format!(
            "<tr><td>lowest level</td><td>{}</td></tr>",
            pct(num(m.get("min_battery_level")))
        ));
        rows.push(format!(
            "<tr><td>level at the end</td><td>{}</td></tr>",
            pct(num(m.get("final_battery_level")))
        ));
        rows.push(format!(
            "<tr><td>time with regulation on</td><td>{}</td></tr>",
            pct(num(m.get("regulation_fraction")))
        ));
        if let Some(lows) = m.get("low_power").and_then(Value::as_array) {
            for l in lows {
                rows.push(format!(
                    "<tr><td>low power at {}</td><td>recovered at {}; largest pointing error {} °</td></tr>",
                    hms(num(l.get("t_s"))),
                    hms(num(l.get("recovered_t_s"))),
                    fmt(num(l.get("max_pointing_error_deg")), 3)
                ));
            }
        }
        out.push_str(&table("Battery", &["", ""], &rows));
    }
    // Pointing and knowledge over the run.
    let mut rows = Vec::new();
    for (label, key) in [
        ("pointing (control) error", "pointing_error"),
        ("estimation (knowledge) error", "estimation_error"),
    ] {
        if let Some(e) = summary.get(key).filter(|v| v.is_object()) {
            rows.push(format!(
                "<tr><td>{label}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                fmt(num(e.get("final_deg")), 4),
                fmt(num(e.get("max_deg")), 4),
                fmt(num(e.get("max_last_quarter_deg")), 4),
                fmt(num(e.get("rms_last_quarter_deg")), 4)
            ));
        }
    }
    out.push_str(&table(
        "Errors [°]",
        &["", "final", "max", "max, last quarter", "RMS, last quarter"],
        &rows,
    ));
    // The run.
    let mut rows = Vec::new();
    let text = |k: &str| {
        summary
            .get(k)
            .map_or("—".into(), |v| escape(v.to_string().trim_matches('"')))
    };
    rows.push(format!(
        "<tr><td>scenario</td><td>{}</td></tr>",
        text("scenario")
    ));
    rows.push(format!(
        "<tr><td>transport, seed</td><td>{}, {}</td></tr>",
        text("transport"),
        text("seed")
    ));
    rows.push(format!(
        "<tr><td>steps</td><td>{} ({} simulated, completed: {})</td></tr>",
        text("steps"),
        hms(num(summary.get("sim_time_s"))),
        text("completed")
    ));
    rows.push(format!(
        "<tr><td>wall time</td><td>{} s ({} steps/s)</td></tr>",
        fmt(num(summary.get("wall_time_s")), 1),
        fmt(num(summary.get("steps_per_s")), 0)
    ));
    out.push_str(&table("Run", &["", ""], &rows));
    // The transitions, out of the way.
    let transitions = mission
        .and_then(|m| m.get("transitions"))
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    if !transitions.is_empty() {
        let rows: String = transitions
            .iter()
            .map(|t| {
                format!(
                    "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                    text_of(t.get("step")),
                    escape(t.get("machine").and_then(Value::as_str).unwrap_or("?")),
                    text_of(t.get("from")),
                    text_of(t.get("to"))
                )
            })
            .collect();
        out.push_str(&format!(
            "<details><summary>{} state-machine transitions</summary>\n<table>\n\
             <tr><th>step</th><th>machine</th><th>from</th><th>to</th></tr>\n{rows}</table>\n</details>\n",
            transitions.len()
        ));
    }
    if let Some(mt) = summary
        .get("mode_transitions")
        .and_then(Value::as_array)
        .filter(|a| !a.is_empty())
    {
        let rows: String = mt
            .iter()
            .filter_map(Value::as_array)
            .map(|t| {
                format!(
                    "<tr><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                    text_of(t.first()),
                    text_of(t.get(1)),
                    text_of(t.get(2))
                )
            })
            .collect();
        out.push_str(&format!(
            "<details><summary>{} main-mode transitions</summary>\n<table>\n\
             <tr><th>step</th><th>from</th><th>to</th></tr>\n{rows}</table>\n</details>\n",
            mt.len()
        ));
    }
    out
}

fn text_of(v: Option<&Value>) -> String {
    v.map_or("—".into(), |v| escape(v.to_string().trim_matches('"')))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requirements_and_verdict_come_first_and_scans_are_judged_against_the_requirement() {
        let summary = serde_json::json!({
            "scenario": "m.toml", "steps": 129600, "sim_time_s": 129600.0,
            "mode_transitions": [[1, 0, 1]],
            "requirements": [{"metric": "scan_knowledge_deg", "value": 0.2, "min": null, "max": 0.25, "pass": true}],
            "verdict": "fail",
            "mission": {
                "scans": [
                    {"utc": "A", "performed": true, "scan_s": [10.0, 70.0], "max_estimation_error_deg": 0.1},
                    {"utc": "B", "performed": true, "scan_s": [90.0, 150.0], "max_estimation_error_deg": 0.4}
                ],
                "failures": [], "low_power": [], "transitions": [{"step": 5, "machine": "main", "from": 10, "to": 20}],
                "regulation_fraction": 0.5
            }
        });
        let page = html(&summary);
        let verdict = page.find("Verdict").unwrap();
        assert!(verdict < page.find("SAR scans").unwrap());
        assert!(page.find("Requirements").unwrap() < page.find("SAR scans").unwrap());
        let a = &page[page.find("<td>A</td>").unwrap()..];
        assert!(a[..a.find("</tr>").unwrap()].contains("pass"));
        let b = &page[page.find("<td>B</td>").unwrap()..];
        assert!(b[..b.find("</tr>").unwrap()].contains("fail"));
        assert!(page.contains("<details><summary>1 state-machine transitions"));
        assert!(page.contains("129600"));
        assert!(!page.contains("\"scans\""), "no JSON dump");
    }
}
