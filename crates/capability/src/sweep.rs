//! Design sweeps and comparisons: what to compute for each design or rover ([`Metric`]), the
//! grid of designs ([`grid`], bounded by [`MAX_DESIGNS`]) and the columns of a row from each
//! metric's report, shared by every front end (`quasistatic sweep` and `compare`, Python's
//! `sweep` and `quasistatic.dask.sweep`) so that all of them print the same columns.
//!
//! The metrics themselves run in the facade (`quasistatic::Pipeline::sweep` and `compare`),
//! which owns the models' caches; this module turns their reports into rows.

use crate::{CapabilityError, ClimbReport, ClimbSettings, GradeReport};
use quasistatic_optimize::{Chain, ChainReport, ChainStatus};
use quasistatic_placement::{Path, TraverseReport, TraverseSettings};
use quasistatic_terrain::Terrain;
use serde::Serialize;
use std::collections::BTreeMap;

/// Largest number of designs of one sweep (a front end may ask for confirmation well before).
pub const MAX_DESIGNS: usize = 1_000_000;

/// One design: parameter overrides by name.
pub type Design = Vec<(String, f64)>;

/// What a sweep computes for each design, or a comparison for each rover.
#[derive(Debug, Clone)]
pub enum Metric {
    /// The optimum of `chain` at each of `states` (a named state, or `None` for the model's
    /// defaults): one row per state, with the columns `status`, `max_ratio` (missing unless
    /// solved) and `torque_<joint>` per motor.
    Optimize {
        /// The states, by name.
        states: Vec<Option<String>>,
        /// The chain.
        chain: Chain,
    },
    /// The climbing envelope: `h_max_<chain>_mu<mu>` (m) and `h_max_over_r_<chain>_mu<mu>`
    /// per strategy and friction coefficient. Heights in wheel radii are resolved per design,
    /// since the radius may be a parameter.
    Climb(ClimbSettings),
    /// The tip-over angles `tip_over_<direction>` and the steepest slopes held per friction
    /// coefficient, `<direction>_mu<mu>` (degrees), with the reference chain of the
    /// strategies (or the built-in exact chain).
    Gradeability {
        /// The friction coefficients.
        mus: Vec<f64>,
    },
    /// A traversal of `terrain` along `path`: the required friction per strategy to hold
    /// still at every position, `required_mu_<chain>`, and to drive the path (climbing where
    /// a wheel is in a corner), `climb_mu_<chain>`, the number of positions per status,
    /// `positions_<status>`, and the smallest static stability margin, `min_static_margin`.
    Traverse {
        /// The terrain.
        terrain: Terrain,
        /// The path.
        path: Path,
        /// Lift-off, events and threads.
        settings: TraverseSettings,
    },
}

impl Metric {
    /// The metric's name: `optimize`, `climb`, `gradeability` or `traverse`.
    pub fn name(&self) -> &'static str {
        match self {
            Metric::Optimize { .. } => "optimize",
            Metric::Climb(_) => "climb",
            Metric::Gradeability { .. } => "gradeability",
            Metric::Traverse { .. } => "traverse",
        }
    }
}

/// One cell of a sweep's row.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Value {
    /// A number (NaN where the computation gives none).
    Number(f64),
    /// A count.
    Count(usize),
    /// Text: a status or an error message.
    Text(String),
    /// Nothing: a required friction where the strategy fails, a ratio that is not a result.
    Missing,
}

impl From<Option<f64>> for Value {
    fn from(v: Option<f64>) -> Value {
        v.map_or(Value::Missing, Value::Number)
    }
}

/// One row of a sweep: the state (for [`Metric::Optimize`]) and the metric's columns by name.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// The state of the row, for metrics evaluated per state.
    pub state: Option<String>,
    /// The columns.
    pub values: BTreeMap<String, Value>,
}

impl Row {
    /// The row of a design or state that could not be evaluated: its `error` column.
    pub fn error(state: Option<String>, message: String) -> Row {
        let mut values = BTreeMap::new();
        values.insert("error".to_string(), Value::Text(message));
        Row { state, values }
    }

    /// The rows of a design that could not be evaluated: one per state of
    /// [`Metric::Optimize`], else one, each with `message` as its `error` column.
    pub fn errors(metric: &Metric, message: &str) -> Vec<Row> {
        match metric {
            Metric::Optimize { states, .. } => states
                .iter()
                .map(|s| Row::error(s.clone(), message.to_string()))
                .collect(),
            _ => vec![Row::error(None, message.to_string())],
        }
    }

    /// The row's error message, if it is the row of a failure.
    pub fn error_message(&self) -> Option<&str> {
        match self.values.get("error") {
            Some(Value::Text(m)) => Some(m),
            _ => None,
        }
    }
}

/// The cartesian product of one list of values per parameter, the first parameter outermost
/// (the order of nested loops); an error past [`MAX_DESIGNS`] designs, before any is built.
///
/// ```
/// let axes = vec![("a".to_string(), vec![1.0, 2.0]), ("b".to_string(), vec![5.0, 6.0, 7.0])];
/// let designs = quasistatic_capability::sweep::grid(&axes)?;
/// assert_eq!(designs.len(), 6);
/// assert_eq!(designs[1], vec![("a".to_string(), 1.0), ("b".to_string(), 6.0)]);
/// let wide = vec![("a".to_string(), vec![0.0; 10_000]), ("b".to_string(), vec![0.0; 10_000])];
/// assert!(quasistatic_capability::sweep::grid(&wide).is_err());
/// # Ok::<(), quasistatic_capability::CapabilityError>(())
/// ```
pub fn grid(axes: &[(String, Vec<f64>)]) -> Result<Vec<Design>, CapabilityError> {
    let size: f64 = axes.iter().map(|(_, v)| v.len() as f64).product();
    if size > MAX_DESIGNS as f64 {
        return Err(CapabilityError::TooMany {
            what: "designs",
            count: size,
            max: MAX_DESIGNS,
        });
    }
    let mut designs: Vec<Design> = vec![Vec::new()];
    for (name, values) in axes {
        designs = designs
            .into_iter()
            .flat_map(|d| {
                values.iter().map(move |v| {
                    let mut e = d.clone();
                    e.push((name.clone(), *v));
                    e
                })
            })
            .collect();
    }
    Ok(designs)
}

/// A chain status as its report writes it (`solved`, `infeasible`, `not_converged`, ...).
pub fn status_name(status: ChainStatus) -> String {
    match status {
        ChainStatus::Solved => "solved",
        ChainStatus::NotConverged => "not_converged",
        ChainStatus::Infeasible => "infeasible",
        ChainStatus::Failed => "failed",
        _ => "unknown",
    }
    .to_string()
}

/// The columns of one optimisation ([`Metric::Optimize`]).
pub fn optimize_columns(report: &ChainReport) -> BTreeMap<String, Value> {
    let mut values = BTreeMap::new();
    values.insert("status".into(), Value::Text(status_name(report.status)));
    values.insert("max_ratio".into(), report.solution_ratio().into());
    if let Some(why) = report.reason() {
        values.insert("reason".into(), Value::Text(why));
    }
    for (joint, t) in &report.torques {
        values.insert(format!("torque_{joint}"), Value::Number(*t));
    }
    values
}

/// The columns of a climbing envelope ([`Metric::Climb`]).
pub fn climb_columns(report: &ClimbReport) -> BTreeMap<String, Value> {
    let mut row = BTreeMap::new();
    for (mu, per) in &report.h_max {
        for (chain, h) in per {
            row.insert(format!("h_max_{chain}_mu{mu}"), Value::Number(*h));
            row.insert(
                format!("h_max_over_r_{chain}_mu{mu}"),
                Value::Number(*h / report.radius),
            );
            if let Some(Some(end)) = report.limit.get(mu).and_then(|per| per.get(chain)) {
                row.insert(
                    format!("limit_{chain}_mu{mu}"),
                    Value::Text(end.to_string()),
                );
            }
        }
    }
    row
}

/// The columns of a gradeability analysis ([`Metric::Gradeability`]).
pub fn grade_columns(report: &GradeReport) -> BTreeMap<String, Value> {
    let mut row = BTreeMap::new();
    for (dir, a) in &report.tip_over {
        row.insert(format!("tip_over_{dir}"), Value::Number(*a));
    }
    for per in &report.gradeability {
        for (dir, s) in &per.slopes {
            row.insert(format!("{dir}_mu{}", per.mu), Value::Number(s.degrees));
        }
    }
    row
}

/// The columns of a traversal ([`Metric::Traverse`]).
pub fn traverse_columns(report: &TraverseReport) -> BTreeMap<String, Value> {
    let mut row = BTreeMap::new();
    for (chain, mu) in &report.summary.required_mu {
        row.insert(format!("required_mu_{chain}"), (*mu).into());
    }
    for (chain, mu) in &report.summary.climb_mu {
        row.insert(format!("climb_mu_{chain}"), (*mu).into());
    }
    for (status, count) in &report.summary.statuses {
        row.insert(format!("positions_{status}"), Value::Count(*count));
    }
    // Where a chain's figure is missing, why: its first position without a solution.
    for (chain, mu) in &report.summary.required_mu {
        if mu.is_some() {
            continue;
        }
        let first = report.positions.iter().find_map(|q| {
            if !q.status.stands() {
                return Some(format!(
                    "{} at s = {:.4} m{}",
                    q.status,
                    q.s,
                    q.message
                        .as_ref()
                        .map(|m| format!(": {m}"))
                        .unwrap_or_default()
                ));
            }
            let s = q.strategies.get(chain)?;
            (s.status != quasistatic_placement::StrategyStatus::Solved).then(|| {
                format!(
                    "{} at s = {:.4} m: {}",
                    s.status,
                    q.s,
                    s.why().unwrap_or("no reason given")
                )
            })
        });
        if let Some(why) = first {
            row.insert(format!("failure_{chain}"), Value::Text(why));
        }
    }
    let margin = report
        .positions
        .iter()
        .filter_map(|q| q.stability.as_ref().map(|s| s.static_margin))
        .fold(f64::INFINITY, f64::min);
    row.insert(
        "min_static_margin".into(),
        margin.is_finite().then_some(margin).into(),
    );
    row
}
