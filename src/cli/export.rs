//! `adcs export RUN.mcap [--topic T] [--csv FILE]`: the numbers of a recording for other tools.
//!
//! Without `--topic` it lists the channels (topic, schema, message count). With `--topic` it
//! writes that channel's messages as JSON lines on stdout, or with `--csv FILE` as CSV whose
//! columns are the flattened field names (`q_est_bi.0`, …, nested objects joined with `.`),
//! preceded by `log_time_ns` (simulated time, Unix nanoseconds). Floats are written in the
//! shortest form that parses back to the same `f64`.

use super::{Failure, write_line};
use adcs_recording::replay::{Recording, for_each_message};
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

fn warn_truncated(path: &std::path::Path, why: Option<&str>) {
    if let Some(why) = why {
        eprintln!(
            "adcs: warning: {} ends early ({why}); exporting what is complete",
            path.display()
        );
    }
}

/// Runs `adcs export`.
pub fn run(args: &ExportArgs) -> Result<(), Failure> {
    let path = if args.recording.is_dir() {
        args.recording.join("run.mcap")
    } else {
        args.recording.clone()
    };
    let stdout = std::io::stdout();
    let Some(topic) = &args.topic else {
        // Parse no message: the listing counts them.
        let rec = Recording::read_filtered(&path, &|_| false).map_err(Failure::Input)?;
        warn_truncated(&path, rec.truncated.as_deref());
        let mut out = stdout.lock();
        write_line(&mut out, format_args!("topic,schema,messages"))?;
        for (t, info) in &rec.topics {
            write_line(&mut out, format_args!("{t},{},{}", info.schema, info.count))?;
        }
        return Ok(());
    };
    let no_such_channel = |topics: &std::collections::BTreeMap<String, _>| {
        let known: Vec<&str> = topics.keys().map(String::as_str).collect();
        Failure::Input(format!(
            "{}: --topic {topic}: no such channel (the recording has {})",
            path.display(),
            known.join(", ")
        ))
    };
    match &args.csv {
        None => {
            // JSON lines stream: memory does not grow with the recording (issue 20). Values
            // come from CRC-checked chunks; damage found later (outside the chunks) still ends
            // the export with an error.
            let mut out = std::io::BufWriter::new(stdout.lock());
            let mut failure = None;
            let read = for_each_message(&path, &|t| t == topic, &mut |_, _, v| {
                write_line(&mut out, format_args!("{v}")).map_err(|f| {
                    failure = Some(f);
                    String::from("output failed")
                })
            });
            if let Some(f) = failure {
                return Err(f);
            }
            let (_, topics, truncated) = read.map_err(Failure::Input)?;
            out.flush().map_err(super::output_failure)?;
            warn_truncated(&path, truncated.as_deref());
            if !topics.contains_key(topic) {
                return Err(no_such_channel(&topics));
            }
            Ok(())
        }
        Some(file) => {
            // Two streaming passes (memory does not grow with the recording): the columns in
            // first-seen order (a later message may carry more fields), then the rows.
            let mut columns: Vec<String> = Vec::new();
            let mut cells = Vec::new();
            let (_, topics, truncated) =
                for_each_message(&path, &|t| t == topic, &mut |_, _, v| {
                    cells.clear();
                    flatten("", &v, &mut cells);
                    for (c, _) in &cells {
                        if !columns.contains(c) {
                            columns.push(c.clone());
                        }
                    }
                    Ok(())
                })
                .map_err(Failure::Input)?;
            warn_truncated(&path, truncated.as_deref());
            if !topics.contains_key(topic) {
                return Err(no_such_channel(&topics));
            }
            let fail = |e: csv::Error| Failure::Run(format!("{}: {e}", file.display()));
            let mut w = csv::Writer::from_path(file).map_err(fail)?;
            let mut header = vec!["log_time_ns".to_string()];
            header.extend(columns.iter().cloned());
            w.write_record(&header).map_err(fail)?;
            let mut rows = 0u64;
            let mut failure = None;
            for_each_message(&path, &|t| t == topic, &mut |_, t, v| {
                cells.clear();
                flatten("", &v, &mut cells);
                let mut record = vec![t.to_string()];
                record.extend(columns.iter().map(|c| {
                    cells
                        .iter()
                        .find(|(k, _)| k == c)
                        .map_or_else(String::new, |(_, v)| v.clone())
                }));
                rows += 1;
                w.write_record(&record).map_err(|e| {
                    failure = Some(fail(e));
                    String::from("output failed")
                })
            })
            .map_err(|e| failure.take().unwrap_or(Failure::Input(e)))?;
            w.flush()
                .map_err(|e| Failure::Run(format!("{}: {e}", file.display())))?;
            println!("wrote {rows} rows of {topic} to {}", file.display());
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
