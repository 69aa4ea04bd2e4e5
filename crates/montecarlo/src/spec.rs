//! The campaign specification: which parameters vary and how, which metrics each run yields,
//! and the requirements a run must meet. It is TOML, either a file of its own or the
//! `[montecarlo]` section of the scenario (same keys):
//!
//! ```toml
//! [[dispersions]]
//! target = "spacecraft.initial_rate_deg_s"   # a path into the scenario (see `crate::disperse`)
//! distribution = "uniform"                   # `normal` (mean, sigma), `uniform` (low, high),
//! low = -2.0                                 # or `choice` (values)
//! high = 2.0
//! apply = "set"                              # `set`, `add` (default) or `scale`
//!
//! [metrics]
//! detumble_below_deg_s = 1.146               # detumble time: first time ‖ω‖ falls below this
//! pointing_windows_s = [[600.0, 1200.0]]     # attitude-error percentiles within these windows
//! estimation_windows_s = [[600.0, 1200.0]]
//! percentiles = [50.0, 95.0, 99.7]
//!
//! [[requirements]]
//! metric = "pointing_p99.7_600_1200_deg"     # a metric column
//! max = 0.75                                 # and/or `min`
//! ```
//!
//! Unknown keys are refused; every error names the file, the key path and what was expected.

use serde::Deserialize;

/// A campaign specification could not be used: the same error (file, line and column, or
/// field) as a scenario's.
pub use adcs_scenario::ScenarioError as SpecError;

/// How a sample combines with the scenario's nominal value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Apply {
    /// The sample replaces the value.
    Set,
    /// The sample is added to the value (a perturbation).
    #[default]
    Add,
    /// The value is multiplied by the sample (a relative error: use mean 1).
    Scale,
}

/// One `[[dispersions]]` entry as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DispersionSpec {
    /// Path of the varied parameter in the scenario.
    pub target: String,
    /// `normal`, `uniform` or `choice`.
    pub distribution: String,
    /// Mean of a normal distribution (default 0).
    pub mean: Option<f64>,
    /// Standard deviation of a normal distribution.
    pub sigma: Option<f64>,
    /// Lower bound of a uniform distribution.
    pub low: Option<f64>,
    /// Upper bound of a uniform distribution.
    pub high: Option<f64>,
    /// The values of a `choice` (equally likely).
    pub values: Option<Vec<f64>>,
    /// How the sample combines with the nominal value.
    #[serde(default)]
    pub apply: Apply,
    /// Failure mode of a `timeline.fail_wheel[...]` target (`unpowered` default, or `stuck`).
    pub mode: Option<adcs_scenario::FailureMode>,
}

/// A distribution, checked.
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    /// Normal (Gaussian).
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (≥ 0).
        sigma: f64,
    },
    /// Uniform on `[low, high)`.
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound (> low).
        high: f64,
    },
    /// One of the values, equally likely.
    Choice(Vec<f64>),
}

/// `[metrics]`: what to extract from every run.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsSpec {
    /// Detumble threshold on the true body-rate norm \[deg/s\]: `detumble_time_s` is the first
    /// time the rate is below it (thesis §10.3 ends detumbling at 0.02 rad/s = 1.146 deg/s).
    pub detumble_below_deg_s: Option<f64>,
    /// Windows `[start, end]` \[s\] (inclusive) for pointing-error percentiles.
    pub pointing_windows_s: Vec<[f64; 2]>,
    /// Windows `[start, end]` \[s\] (inclusive) for estimation-error percentiles.
    pub estimation_windows_s: Vec<[f64; 2]>,
    /// Percentiles (0–100) taken in every window.
    pub percentiles: Vec<f64>,
    /// Run metrics of `adcs_metrics::requirements` to tabulate as columns (for a mission:
    /// `detumbled_h`, `battery_min_level`, …); those a requirement names are added anyway.
    pub run_metrics: Vec<String>,
}

impl Default for MetricsSpec {
    fn default() -> Self {
        Self {
            detumble_below_deg_s: None,
            pointing_windows_s: Vec::new(),
            estimation_windows_s: Vec::new(),
            // Median, 2σ and 3σ equivalents of a normal population.
            percentiles: vec![50.0, 95.0, 99.7],
            run_metrics: Vec::new(),
        }
    }
}

/// One requirement: the same form as a scenario's `[[requirements]]` (one type, one check).
pub use adcs_scenario::requirements::Requirement;

/// A whole campaign specification.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignSpec {
    /// The dispersions, applied in this order.
    #[serde(default)]
    pub dispersions: Vec<DispersionSpec>,
    /// The metrics.
    #[serde(default)]
    pub metrics: MetricsSpec,
    /// The requirements.
    #[serde(default)]
    pub requirements: Vec<Requirement>,
}

/// A scenario file read only for its `[montecarlo]` section (everything else is the scenario
/// parser's business).
#[derive(Deserialize)]
struct ScenarioSection {
    montecarlo: Option<CampaignSpec>,
}

fn parse_error(file: &str, text: &str, e: &toml::de::Error) -> SpecError {
    SpecError::from_toml(file, text, e)
}

impl CampaignSpec {
    /// Parses a campaign file of its own.
    ///
    /// # Errors
    /// A [`SpecError`] naming the file, line or field and what was expected.
    pub fn parse(file: &str, text: &str) -> Result<Self, SpecError> {
        let spec: CampaignSpec = toml::from_str(text).map_err(|e| parse_error(file, text, &e))?;
        spec.validate(file, "")?;
        Ok(spec)
    }

    /// Parses the `[montecarlo]` section of a scenario file; `None` when it has none.
    ///
    /// # Errors
    /// As [`CampaignSpec::parse`], with keys under `montecarlo.`.
    pub fn from_scenario(file: &str, text: &str) -> Result<Option<Self>, SpecError> {
        let section: ScenarioSection =
            toml::from_str(text).map_err(|e| parse_error(file, text, &e))?;
        match section.montecarlo {
            Some(spec) => {
                spec.validate(file, "montecarlo.")?;
                Ok(Some(spec))
            }
            None => Ok(None),
        }
    }

    fn validate(&self, file: &str, prefix: &str) -> Result<(), SpecError> {
        let bad = |field: String, message: String| SpecError::Invalid {
            file: file.into(),
            field: format!("{prefix}{field}"),
            message,
        };
        for (i, d) in self.dispersions.iter().enumerate() {
            d.distribution()
                .map_err(|(field, m)| bad(format!("dispersions[{i}].{field}"), m))?;
        }
        let m = &self.metrics;
        if let Some(t) = m.detumble_below_deg_s
            && !(t.is_finite() && t > 0.0)
        {
            return Err(bad(
                "metrics.detumble_below_deg_s".into(),
                format!("is {t}; expected a rate > 0 deg/s"),
            ));
        }
        for (name, windows) in [
            ("pointing_windows_s", &m.pointing_windows_s),
            ("estimation_windows_s", &m.estimation_windows_s),
        ] {
            for (i, [a, b]) in windows.iter().enumerate() {
                if !(a.is_finite() && b.is_finite() && *a >= 0.0 && a <= b) {
                    return Err(bad(
                        format!("metrics.{name}[{i}]"),
                        format!("is [{a}, {b}]; expected [start, end] s with 0 <= start <= end"),
                    ));
                }
            }
        }
        for (i, p) in m.percentiles.iter().enumerate() {
            if !(0.0..=100.0).contains(p) {
                return Err(bad(
                    format!("metrics.percentiles[{i}]"),
                    format!("is {p}; expected a percentile in [0, 100]"),
                ));
            }
        }
        for (i, r) in self.requirements.iter().enumerate() {
            if r.max.is_none() && r.min.is_none() {
                return Err(bad(
                    format!("requirements[{i}]"),
                    "has neither `max` nor `min`; expected at least one bound".into(),
                ));
            }
        }
        Ok(())
    }
}

impl DispersionSpec {
    /// The checked distribution; on error the offending key and what was expected.
    ///
    /// # Errors
    /// A missing, superfluous or out-of-domain parameter, as `(key, message)`.
    pub fn distribution(&self) -> Result<Distribution, (String, String)> {
        let finite = |name: &str, v: Option<f64>| -> Result<f64, (String, String)> {
            match v {
                Some(v) if v.is_finite() => Ok(v),
                Some(v) => Err((name.into(), format!("is {v}; expected a finite number"))),
                None => Err((
                    name.into(),
                    format!("missing; a `{}` distribution needs it", self.distribution),
                )),
            }
        };
        let unused = |names: &[(&str, bool)]| -> Result<(), (String, String)> {
            match names.iter().find(|(_, present)| *present) {
                Some((n, _)) => Err((
                    (*n).into(),
                    format!("does not belong to a `{}` distribution", self.distribution),
                )),
                None => Ok(()),
            }
        };
        match self.distribution.as_str() {
            "normal" => {
                unused(&[
                    ("low", self.low.is_some()),
                    ("high", self.high.is_some()),
                    ("values", self.values.is_some()),
                ])?;
                let mean = finite("mean", Some(self.mean.unwrap_or(0.0)))?;
                let sigma = finite("sigma", self.sigma)?;
                if sigma < 0.0 {
                    return Err(("sigma".into(), format!("is {sigma}; expected >= 0")));
                }
                Ok(Distribution::Normal { mean, sigma })
            }
            "uniform" => {
                unused(&[
                    ("mean", self.mean.is_some()),
                    ("sigma", self.sigma.is_some()),
                    ("values", self.values.is_some()),
                ])?;
                let low = finite("low", self.low)?;
                let high = finite("high", self.high)?;
                if high <= low {
                    return Err(("high".into(), format!("is {high}; expected > low ({low})")));
                }
                Ok(Distribution::Uniform { low, high })
            }
            "choice" => {
                unused(&[
                    ("mean", self.mean.is_some()),
                    ("sigma", self.sigma.is_some()),
                    ("low", self.low.is_some()),
                    ("high", self.high.is_some()),
                ])?;
                let values = self.values.clone().unwrap_or_default();
                if values.is_empty() || values.iter().any(|v| !v.is_finite()) {
                    return Err((
                        "values".into(),
                        "expected a non-empty list of finite numbers".into(),
                    ));
                }
                Ok(Distribution::Choice(values))
            }
            other => Err((
                "distribution".into(),
                format!("is `{other}`; expected `normal`, `uniform` or `choice`"),
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_specification_parses() {
        let text = r#"
[[dispersions]]
target = "spacecraft.initial_rate_deg_s"
distribution = "uniform"
low = -2.0
high = 2.0
apply = "set"

[[dispersions]]
target = "timeline.fail_wheel[rw4]"
distribution = "choice"
values = [100.0, 200.0]
apply = "set"
mode = "stuck"

[metrics]
detumble_below_deg_s = 1.146
pointing_windows_s = [[30.0, 60.0]]

[[requirements]]
metric = "final_rate_deg_s"
max = 0.5
"#;
        let s = CampaignSpec::parse("c.toml", text).unwrap();
        assert_eq!(s.dispersions.len(), 2);
        assert_eq!(
            s.dispersions[0].distribution().unwrap(),
            Distribution::Uniform {
                low: -2.0,
                high: 2.0
            }
        );
        assert_eq!(s.metrics.percentiles, vec![50.0, 95.0, 99.7]);
        assert!(s.requirements[0].met_by(Some(0.5)));
        assert!(!s.requirements[0].met_by(Some(0.51)));
        assert!(!s.requirements[0].met_by(None));
        assert!(!s.requirements[0].met_by(Some(f64::NAN)));
    }

    #[test]
    fn errors_name_the_file_the_key_and_what_was_expected() {
        let e = CampaignSpec::parse(
            "c.toml",
            "[[dispersions]]\ntarget = \"x\"\ndistribution = \"normal\"\nsigmaa = 1.0\n",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("c.toml: line 4, column 1: unknown field `sigmaa`"),
            "{e}"
        );
        let e = CampaignSpec::parse(
            "c.toml",
            "[[dispersions]]\ntarget = \"x\"\ndistribution = \"uniform\"\nlow = 1.0\nhigh = 1.0\n",
        )
        .unwrap_err()
        .to_string();
        assert_eq!(e, "c.toml: dispersions[0].high: is 1; expected > low (1)");
        let e = CampaignSpec::parse(
            "c.toml",
            "[[dispersions]]\ntarget = \"x\"\ndistribution = \"normal\"\nsigma = 1.0\nlow = 0.0\n",
        )
        .unwrap_err()
        .to_string();
        assert_eq!(
            e,
            "c.toml: dispersions[0].low: does not belong to a `normal` distribution"
        );
        let e = CampaignSpec::parse("c.toml", "[metrics]\npercentiles = [101.0]\n")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "c.toml: metrics.percentiles[0]: is 101; expected a percentile in [0, 100]"
        );
    }

    #[test]
    fn a_scenario_section_is_read_with_its_prefix() {
        let text = "[simulation]\nseed = 1\n[montecarlo.metrics]\npercentiles = [-1.0]\n";
        let e = CampaignSpec::from_scenario("s.toml", text)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "s.toml: montecarlo.metrics.percentiles[0]: is -1; expected a percentile in [0, 100]"
        );
        assert_eq!(
            CampaignSpec::from_scenario("s.toml", "[simulation]\n").unwrap(),
            None
        );
    }
}
