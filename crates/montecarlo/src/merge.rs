//! The campaign table and report, built from the result files alone.
//!
//! - `campaign.csv`: one row per run in index order, `run,seed,status,` then the dispersion
//!   samples and the metrics of the manifest's columns. Numbers are written in Rust's shortest
//!   round-trip form, so the table is a pure function of the result bits: the same campaign
//!   gives the same bytes whatever the shard count, thread count or machine that ran it.
//! - `report.md`: counts, the success rate with its Wilson 95 % interval, a percentile table
//!   per column, text histograms, the worst runs per requirement with their seeds, and the
//!   failed runs with their errors. Wall-clock times are left out so the report is
//!   reproducible too.

use crate::campaign::{Campaign, McError};
use crate::results::{RunState, write_atomic};
use crate::stats::{histogram, percentile, wilson_interval};
use std::fmt::Write as _;

/// One row of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Run index.
    pub run: u64,
    /// Run seed.
    pub seed: u64,
    /// `ok` or `failed`.
    pub ok: bool,
    /// Error of a failed run.
    pub error: Option<String>,
    /// Values in column order (all `None` for a failed run).
    pub values: Vec<Option<f64>>,
}

/// The merged campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Columns after `run,seed,status`.
    pub columns: Vec<String>,
    /// Rows in run order.
    pub rows: Vec<Row>,
    /// Runs without a usable result file (only with `allow_incomplete`).
    pub missing: Vec<u64>,
}

/// A number in the shortest form that reads back to the same bits; exponent form outside
/// 1e-4…1e15 so tiny values stay short. Empty for an absent value.
pub fn fmt_exact(v: Option<f64>) -> String {
    match v {
        None => String::new(),
        Some(x) if x.is_nan() => "NaN".into(),
        Some(x) if x == 0.0 || (1e-4..1e15).contains(&x.abs()) || x.is_infinite() => {
            format!("{x}")
        }
        Some(x) => format!("{x:e}"),
    }
}

fn fmt_short(v: f64) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        format!("{v:.4}")
    } else {
        format!("{v:.4e}")
    }
}

/// Builds the table from the result files.
///
/// # Errors
/// [`McError::Run`] naming the missing or corrupt runs unless `allow_incomplete`, or a result
/// whose columns differ from the manifest's.
pub fn build_table(c: &Campaign, allow_incomplete: bool) -> Result<Table, McError> {
    let columns = c.manifest.columns.clone();
    let mut rows = Vec::new();
    let mut missing = Vec::new();
    let mut problems = Vec::new();
    for (i, state) in c.states().into_iter().enumerate() {
        let i = i as u64;
        match state {
            RunState::Ok(r) => {
                let names: Vec<&str> = r.values.iter().map(|v| v.name.as_str()).collect();
                if names != columns.iter().map(String::as_str).collect::<Vec<_>>() {
                    return Err(McError::Run(format!(
                        "run {i}: result columns {names:?} differ from the manifest's"
                    )));
                }
                rows.push(Row {
                    run: i,
                    seed: r.seed,
                    ok: true,
                    error: None,
                    values: r.exact_values().map_err(McError::Run)?,
                });
            }
            RunState::Failed(r) => rows.push(Row {
                run: i,
                seed: r.seed,
                ok: false,
                error: r.error,
                values: vec![None; columns.len()],
            }),
            RunState::Missing => {
                missing.push(i);
                problems.push(format!("run {i} missing"));
            }
            RunState::Corrupt(m) => {
                missing.push(i);
                problems.push(m);
            }
        }
    }
    if !problems.is_empty() && !allow_incomplete {
        let shards = c.shards_to_resubmit(&c.states());
        return Err(McError::Run(format!(
            "{} of {} runs have no usable result ({}{}); resubmit shards {}",
            problems.len(),
            c.manifest.runs,
            problems
                .iter()
                .take(5)
                .cloned()
                .collect::<Vec<_>>()
                .join("; "),
            if problems.len() > 5 { "; …" } else { "" },
            shards
                .iter()
                .map(u64::to_string)
                .collect::<Vec<_>>()
                .join(",")
        )));
    }
    Ok(Table {
        columns,
        rows,
        missing,
    })
}

impl Table {
    /// `campaign.csv`.
    pub fn to_csv(&self) -> String {
        let mut out = String::from("run,seed,status");
        for c in &self.columns {
            out.push(',');
            out.push_str(c);
        }
        out.push('\n');
        for r in &self.rows {
            let _ = write!(
                out,
                "{},{},{}",
                r.run,
                r.seed,
                if r.ok { "ok" } else { "failed" }
            );
            for v in &r.values {
                out.push(',');
                out.push_str(&fmt_exact(*v));
            }
            out.push('\n');
        }
        out
    }

    fn column(&self, i: usize) -> Vec<(u64, u64, f64)> {
        self.rows
            .iter()
            .filter_map(|r| {
                r.values[i]
                    .filter(|v| v.is_finite())
                    .map(|v| (r.run, r.seed, v))
            })
            .collect()
    }

    /// `report.md`.
    pub fn report(&self, c: &Campaign) -> String {
        let m = &c.manifest;
        let ok = self.rows.iter().filter(|r| r.ok).count();
        let failed = self.rows.len() - ok;
        let mut out = String::new();
        let _ = writeln!(out, "# Monte Carlo campaign `{}`\n", m.campaign_id);
        let _ = writeln!(
            out,
            "- scenario: `{}`{}\n- runs: {} (seed {}, {}), binary {}\n- ok: {ok}, failed: {failed}, without result: {}",
            m.scenario_name,
            m.campaign_name
                .as_ref()
                .map_or(String::new(), |n| format!(", campaign `{n}`")),
            m.runs,
            m.seed,
            m.seed_derivation,
            m.binary_version,
            self.missing.len()
        );
        let success_col = self.columns.iter().position(|c| c == "success");
        if let Some(si) = success_col {
            let n = self.rows.len() as u64;
            let k = self
                .rows
                .iter()
                .filter(|r| r.values[si] == Some(1.0))
                .count() as u64;
            if let Some((lo, hi)) = wilson_interval(k, n, 1.959964) {
                let _ = writeln!(
                    out,
                    "- success against the requirements: {k}/{n} = {:.1} % (Wilson 95 % interval {:.1}–{:.1} %; a failed run counts as unsuccessful)",
                    100.0 * k as f64 / n as f64,
                    100.0 * lo,
                    100.0 * hi
                );
            }
        }
        let pcts = &c.spec.metrics.percentiles;
        let _ = writeln!(
            out,
            "\n## Percentiles (type 7, over the runs with a value)\n"
        );
        let _ = write!(out, "| column | n | min |");
        for p in pcts {
            let _ = write!(out, " p{p} |");
        }
        let _ = writeln!(out, " max |");
        let _ = writeln!(out, "|---|---|---|{}---|", "---|".repeat(pcts.len()));
        for (i, name) in self.columns.iter().enumerate() {
            let vals: Vec<f64> = self.column(i).into_iter().map(|(_, _, v)| v).collect();
            if vals.is_empty() {
                let _ = writeln!(out, "| `{name}` | 0 | | {}|", "| ".repeat(pcts.len()));
                continue;
            }
            let _ = write!(
                out,
                "| `{name}` | {} | {} |",
                vals.len(),
                fmt_short(percentile(&vals, 0.0).unwrap_or(f64::NAN))
            );
            for p in pcts {
                let _ = write!(
                    out,
                    " {} |",
                    fmt_short(percentile(&vals, *p).unwrap_or(f64::NAN))
                );
            }
            let _ = writeln!(
                out,
                " {} |",
                fmt_short(percentile(&vals, 100.0).unwrap_or(f64::NAN))
            );
        }
        if !c.spec.requirements.is_empty() {
            let _ = writeln!(out, "\n## Requirements and the worst runs\n");
            for r in &c.spec.requirements {
                let Some(i) = self.columns.iter().position(|c| *c == r.metric) else {
                    continue;
                };
                let mut vals = self.column(i);
                let bound = match (r.min, r.max) {
                    (Some(lo), Some(hi)) => format!("{lo} ≤ x ≤ {hi}"),
                    (Some(lo), None) => format!("x ≥ {lo}"),
                    (None, Some(hi)) => format!("x ≤ {hi}"),
                    (None, None) => String::new(),
                };
                let met = vals.iter().filter(|(_, _, v)| r.met_by(Some(*v))).count();
                let _ = writeln!(
                    out,
                    "### `{}` ({bound}): met by {met} of {} runs\n",
                    r.metric,
                    self.rows.len()
                );
                // Worst first: largest for an upper bound, smallest for a lower one; ties by run.
                if r.max.is_some() {
                    vals.sort_by(|a, b| b.2.total_cmp(&a.2).then(a.0.cmp(&b.0)));
                } else {
                    vals.sort_by(|a, b| a.2.total_cmp(&b.2).then(a.0.cmp(&b.0)));
                }
                let _ = writeln!(out, "| run | seed | value |\n|---|---|---|");
                for (run, seed, v) in vals.iter().take(5) {
                    let _ = writeln!(out, "| {run} | {seed} | {} |", fmt_exact(Some(*v)));
                }
                out.push('\n');
            }
        }
        let _ = writeln!(out, "\n## Histograms (10 equal bins from min to max)\n");
        for (i, name) in self.columns.iter().enumerate() {
            let vals: Vec<f64> = self.column(i).into_iter().map(|(_, _, v)| v).collect();
            let Some((edges, counts)) = histogram(&vals, 10) else {
                continue;
            };
            let top = counts.iter().copied().max().unwrap_or(1).max(1);
            let _ = writeln!(out, "`{name}`\n```");
            for (k, n) in counts.iter().enumerate() {
                let bar = "#".repeat((*n * 40).div_ceil(top) as usize);
                let _ = writeln!(
                    out,
                    "{:>12} – {:<12} {:>5} {bar}",
                    fmt_short(edges[k]),
                    fmt_short(edges[k + 1]),
                    n
                );
            }
            let _ = writeln!(out, "```");
        }
        if failed > 0 {
            let _ = writeln!(
                out,
                "\n## Failed runs\n\n| run | seed | error |\n|---|---|---|"
            );
            for r in self.rows.iter().filter(|r| !r.ok) {
                let _ = writeln!(
                    out,
                    "| {} | {} | {} |",
                    r.run,
                    r.seed,
                    r.error.as_deref().unwrap_or("").replace('|', "\\|")
                );
            }
        }
        out
    }
}

/// Merges a campaign: writes `campaign.csv` and `report.md` (atomically) into its directory.
///
/// # Errors
/// As [`build_table`], or an I/O error.
pub fn merge(c: &Campaign, allow_incomplete: bool) -> Result<Table, McError> {
    let table = build_table(c, allow_incomplete)?;
    write_atomic(&c.dir.join("campaign.csv"), table.to_csv().as_bytes()).map_err(McError::Run)?;
    write_atomic(&c.dir.join("report.md"), table.report(c).as_bytes()).map_err(McError::Run)?;
    Ok(table)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_written_in_a_form_that_reads_back_exactly() {
        for x in [
            0.1 + 0.2,
            1e-300,
            -2.5e-7,
            123456.789,
            1e20,
            5.0,
            -0.0,
            1.0 / 3.0,
        ] {
            let s = fmt_exact(Some(x));
            assert_eq!(
                s.parse::<f64>().unwrap().to_bits(),
                x.to_bits(),
                "{x} → {s}"
            );
        }
        assert_eq!(fmt_exact(None), "");
        assert_eq!(fmt_exact(Some(5.0)), "5");
    }
}
