//! `adcs export RUN.mcap [--topic T] [--csv FILE]`: the numbers of a recording for other tools.
//!
//! Without `--topic` it lists the channels (topic, schema, message count). With `--topic` it
//! writes that channel's messages as JSON lines on stdout, or with `--csv FILE` as CSV whose
//! columns are the flattened field names (`q_est_bi.0`, …, nested objects joined with `.`),
//! preceded by `log_time_ns` (simulated time, Unix nanoseconds). Floats are written in the
//! shortest form that parses back to the same `f64`.

use super::{Failure, write_line};
use adcs_runtime::replay::Recording;
use clap::Args;
use serde_json::Value;
use std::io::Write;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The recording (`run.mcap`, or a run directory holding one).
    recording: PathBuf,
    /// The channel to export (e.g. `/attitude`); without it the channels are listed.
    #[arg(long)]
    topic: Option<String>,
    /// Write CSV to this file instead of JSON lines on stdout.
    #[arg(long)]
    csv: Option<PathBuf>,
}

/// `(column, value)` of every leaf of `v` (object fields in `serde_json`'s map order).
fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, String)>) {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        Value::Object(m) => m.iter().for_each(|(k, x)| flatten(&join(k), x, out)),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| flatten(&join(&i.to_string()), x, out)),
        Value::String(s) => out.push((prefix.to_string(), s.clone())),
        Value::Null => out.push((prefix.to_string(), String::new())),
        other => out.push((prefix.to_string(), other.to_string())),
    }
}

/// Runs `adcs export`.
pub fn run(args: &ExportArgs) -> Result<(), Failure> {
    let path = if args.recording.is_dir() {
        args.recording.join("run.mcap")
    } else {
        args.recording.clone()
    };
    // Parse only the channel asked for (none for the listing).
    let wanted = args.topic.clone();
    let rec = Recording::read_filtered(&path, &|t| wanted.as_deref() == Some(t))
        .map_err(Failure::Input)?;
    if let Some(why) = &rec.truncated {
        eprintln!(
            "adcs: warning: {} ends early ({why}); exporting what is complete",
            path.display()
        );
    }
    let stdout = std::io::stdout();
    let Some(topic) = &args.topic else {
        let mut out = stdout.lock();
        write_line(&mut out, format_args!("topic,schema,messages"))?;
        for (t, info) in &rec.topics {
            write_line(&mut out, format_args!("{t},{},{}", info.schema, info.count))?;
        }
        return Ok(());
    };
    if !rec.topics.contains_key(topic) {
        let known: Vec<&str> = rec.topics.keys().map(String::as_str).collect();
        return Err(Failure::Input(format!(
            "{}: --topic {topic}: no such channel (the recording has {})",
            path.display(),
            known.join(", ")
        )));
    }
    let messages = rec.messages.iter().filter(|(t, _, _)| t == topic);
    match &args.csv {
        None => {
            let mut out = std::io::BufWriter::new(stdout.lock());
            for (_, _, v) in messages {
                write_line(&mut out, format_args!("{v}"))?;
            }
            out.flush()
                .map_err(|e| Failure::Run(format!("writing output: {e}")))
        }
        Some(file) => {
            let rows: Vec<(u64, Vec<(String, String)>)> = messages
                .map(|(_, t, v)| {
                    let mut cells = Vec::new();
                    flatten("", v, &mut cells);
                    (*t, cells)
                })
                .collect();
            // Columns in first-seen order (a later message may carry more fields).
            let mut columns: Vec<String> = Vec::new();
            for (_, cells) in &rows {
                for (c, _) in cells {
                    if !columns.contains(c) {
                        columns.push(c.clone());
                    }
                }
            }
            let fail = |e: csv::Error| Failure::Run(format!("{}: {e}", file.display()));
            let mut w = csv::Writer::from_path(file).map_err(fail)?;
            let mut header = vec!["log_time_ns".to_string()];
            header.extend(columns.iter().cloned());
            w.write_record(&header).map_err(fail)?;
            for (t, cells) in &rows {
                let mut record = vec![t.to_string()];
                record.extend(columns.iter().map(|c| {
                    cells
                        .iter()
                        .find(|(k, _)| k == c)
                        .map_or_else(String::new, |(_, v)| v.clone())
                }));
                w.write_record(&record).map_err(fail)?;
            }
            w.flush()
                .map_err(|e| Failure::Run(format!("{}: {e}", file.display())))?;
            println!("wrote {} rows of {topic} to {}", rows.len(), file.display());
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_flatten_with_dotted_names() {
        let v = serde_json::json!({"step": 2, "q": [0.5, -1.0e-300], "o": {"a": true}, "n": null});
        let mut cells = Vec::new();
        flatten("", &v, &mut cells);
        let get = |k: &str| cells.iter().find(|(c, _)| c == k).map(|(_, v)| v.as_str());
        assert_eq!(cells.len(), 5);
        assert_eq!(get("step"), Some("2"));
        assert_eq!(get("q.0"), Some("0.5"));
        assert_eq!(get("q.1"), Some("-1e-300"));
        assert_eq!(get("o.a"), Some("true"));
        assert_eq!(get("n"), Some(""));
    }
}
