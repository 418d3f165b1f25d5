//! Durations that vary (issue 15): the distributions a cell file may give
//! wherever it gives a time in seconds, as validated plain data. Sampling
//! them is the line model's business ([`crate::line::sample`]); the cell only
//! says what they are and what their nominal value is.

use serde::Serialize;

/// A distribution of a duration in seconds, its parameters validated: every
/// number finite, every sample it can give 0 or more.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "dist", rename_all = "lowercase")]
pub enum Dist {
    /// Normal(mean, sd), truncated to [`min`, `max`]; `min` is 0 when not
    /// given and `max` unbounded. Samples outside are drawn again.
    Normal {
        mean: f64,
        sd: f64,
        min: f64,
        max: Option<f64>,
    },
    /// Uniform on [min, max].
    Uniform { min: f64, max: f64 },
    /// Triangular on [min, max] with its peak at `mode`.
    Triangular { min: f64, mode: f64, max: f64 },
    /// Lognormal with this mean and standard deviation of the duration itself
    /// (not of its logarithm).
    Lognormal { mean: f64, sd: f64 },
    /// Exponential with this mean.
    Exponential { mean: f64 },
    /// One of the observed durations, each as likely: sampling with
    /// replacement, never a value between two of them.
    Empirical { values: Vec<f64> },
}

impl Dist {
    /// The names the cell file uses, in the order the book lists them.
    pub const NAMES: [&'static str; 6] = [
        "normal",
        "uniform",
        "triangular",
        "lognormal",
        "exponential",
        "empirical",
    ];

    /// The nominal duration: the value a deterministic run, the verifier's
    /// bounds, the synthesiser and the estimates use. The mean of the
    /// distribution as written: for a normal, its `mean` parameter (the
    /// truncated distribution's mean lies a little above it when the
    /// truncation cuts off much).
    pub fn nominal(&self) -> f64 {
        match self {
            Dist::Normal { mean, .. } | Dist::Lognormal { mean, .. } => *mean,
            Dist::Exponential { mean } => *mean,
            Dist::Uniform { min, max } => (min + max) / 2.0,
            Dist::Triangular { min, mode, max } => (min + mode + max) / 3.0,
            Dist::Empirical { values } => values.iter().sum::<f64>() / values.len().max(1) as f64,
        }
    }

    /// The least duration a sample can take.
    pub fn lower(&self) -> f64 {
        match self {
            Dist::Normal { min, .. } => *min,
            Dist::Uniform { min, .. } | Dist::Triangular { min, .. } => *min,
            Dist::Lognormal { .. } | Dist::Exponential { .. } => 0.0,
            Dist::Empirical { values } => values.iter().copied().fold(f64::INFINITY, f64::min),
        }
    }
}
