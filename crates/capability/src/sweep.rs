//! Design sweeps: the metrics of one design (a model with some parameters overridden), shared
//! by the command line's `sweep` and the Python bindings (local and on Dask), so that every
//! front end computes the same columns from the same code.
//!
//! A sweep is a grid of designs ([`grid`], the cartesian product of one list of values per
//! parameter, the first parameter outermost); each design is loaded by the caller (only
//! front ends touch files) and handed to [`evaluate`] with a [`Metric`]. A design that cannot
//! be evaluated is a row with an `error` column, not an error of the sweep.

use crate::{Climb, ClimbSettings, Obstacle, climb, gradeability};
use quasistatic_model::Model;
use quasistatic_optimize::{Chain, ChainStatus, StageSpec};
use quasistatic_placement::{LiftCache, Rover, Traversal};
use quasistatic_statics::ReductionPlan;
use quasistatic_terrain::Terrain;
use serde::Serialize;
use std::collections::BTreeMap;

/// Largest number of heights of one climb.
pub const MAX_HEIGHTS: usize = 200;

/// What a sweep computes for each design.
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
    /// The largest step climbed per strategy and friction coefficient:
    /// `h_max_<chain>_mu<mu>`.
    Climb {
        /// The heights, as [`heights`] reads them (metres, or wheel radii with an `r` suffix,
        /// resolved per design since the radius may be a parameter).
        heights: String,
        /// The friction coefficients.
        mus: Vec<f64>,
    },
    /// The tip-over angles `tip_over_<direction>` and the steepest slopes held per friction
    /// coefficient, `<direction>_mu<mu>` (degrees), with the `exact` chain of the strategies
    /// (or the built-in exact chain).
    Gradeability {
        /// The friction coefficients.
        mus: Vec<f64>,
    },
    /// A traversal of `terrain` from `from` to `to` every `step` metres: the required friction
    /// per strategy to hold still at every position, `required_mu_<chain>`, and to drive the
    /// path (climbing where a wheel is in a corner), `climb_mu_<chain>`, and the number of
    /// positions per status, `positions_<status>`.
    Traverse {
        /// The terrain.
        terrain: Terrain,
        /// First station, m.
        from: f64,
        /// Last station, m.
        to: f64,
        /// Distance between stations, m.
        step: f64,
    },
}

impl Metric {
    /// The metric's name: `optimize`, `climb`, `gradeability` or `traverse`.
    pub fn name(&self) -> &'static str {
        match self {
            Metric::Optimize { .. } => "optimize",
            Metric::Climb { .. } => "climb",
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
    fn error(state: Option<String>, message: String) -> Row {
        let mut values = BTreeMap::new();
        values.insert("error".to_string(), Value::Text(message));
        Row { state, values }
    }
}

/// The cartesian product of one list of values per parameter, the first parameter outermost
/// (the order of nested loops).
///
/// ```
/// let axes = vec![("a".to_string(), vec![1.0, 2.0]), ("b".to_string(), vec![5.0, 6.0, 7.0])];
/// let designs = quasistatic_capability::sweep::grid(&axes);
/// assert_eq!(designs.len(), 6);
/// assert_eq!(designs[1], vec![("a".to_string(), 1.0), ("b".to_string(), 6.0)]);
/// ```
pub fn grid(axes: &[(String, Vec<f64>)]) -> Vec<Vec<(String, f64)>> {
    let mut designs: Vec<Vec<(String, f64)>> = vec![Vec::new()];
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
    designs
}

/// The built-in chains by name: `equal_torques` (the equal-torque stage alone), `paper` and
/// `exact`; `None` for any other name (a chain file, for the caller to read).
pub fn builtin_chain(name: &str) -> Option<Result<Chain, quasistatic_optimize::OptimizeError>> {
    match name {
        "equal_torques" => Some(Chain::of(vec![StageSpec::EqualTorques(Default::default())])),
        "paper" => Some(Ok(Chain::paper())),
        "exact" => Some(Ok(Chain::exact())),
        _ => None,
    }
}

/// Turns chains into strategies to compare along a path, as
/// [`NamedChain::for_sweeps`](quasistatic_placement::NamedChain::for_sweeps) does: every chain
/// but the one named `exact` without the certified reference, which the exact chain gives; the
/// built-in `exact` minimising the friction-cone measure.
pub fn strategies(chains: Vec<(String, Chain)>) -> Vec<(String, Chain)> {
    chains
        .into_iter()
        .map(|(name, chain)| {
            let c = quasistatic_placement::NamedChain::new(name, chain).for_sweeps();
            (c.name, c.chain)
        })
        .collect()
}

/// Why a height range cannot be read: the message and how to fix it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct HeightsError {
    /// What is wrong, quoting the text.
    pub message: String,
    /// How to fix it.
    pub help: &'static str,
}

fn heights_error(help: &'static str, message: String) -> HeightsError {
    HeightsError { message, help }
}

/// A length in metres, or in wheel radii with an `r` suffix.
fn length(text: &str, radius: f64) -> Result<f64, HeightsError> {
    let t = text.trim();
    let (number, scale) = match t.strip_suffix('r') {
        Some(n) => (n, radius),
        None => (t, 1.0),
    };
    let v: f64 = number.trim().parse().map_err(|_| {
        heights_error(
            "write metres (0.05) or wheel radii (1.5r)",
            format!("`{t}` is not a length"),
        )
    })?;
    if !v.is_finite() {
        return Err(heights_error(
            "give a finite number",
            format!("`{t}` is not finite"),
        ));
    }
    Ok(v * scale)
}

/// The heights of a climb written `H0:H1:DH` (both ends included), each a number of metres or
/// of wheel radii (`1.5r`, with `radius` the largest wheel radius); at most [`MAX_HEIGHTS`].
///
/// ```
/// let h = quasistatic_capability::sweep::heights("0.5r:1.5r:0.5r", 0.1)?;
/// assert_eq!(h, vec![0.05, 0.1, 0.15]);
/// assert!(quasistatic_capability::sweep::heights("0.2:0.1:0.1", 0.1).is_err());
/// # Ok::<(), quasistatic_capability::sweep::HeightsError>(())
/// ```
pub fn heights(text: &str, radius: f64) -> Result<Vec<f64>, HeightsError> {
    let parts: Vec<&str> = text.split(':').collect();
    let [a, b, d] = parts.as_slice() else {
        return Err(heights_error(
            "write H0:H1:DH, for example 0.05:0.2:0.05 or 0.5r:4r:0.5r",
            format!("`--heights {text}` is not a range"),
        ));
    };
    let (a, b, d) = (length(a, radius)?, length(b, radius)?, length(d, radius)?);
    if !(d > 0.0) {
        return Err(heights_error(
            "give a positive step",
            format!("the step of `--heights` is {d}"),
        ));
    }
    if b < a {
        return Err(heights_error(
            "write the lower height first",
            format!("`--heights {text}` is reversed: {b} < {a}"),
        ));
    }
    if !(a > 0.0) {
        return Err(heights_error(
            "heights start above zero",
            format!("the first height is {a}"),
        ));
    }
    let n = ((b - a) / d + 1e-9).floor() + 1.0;
    if !(n <= MAX_HEIGHTS as f64) {
        return Err(heights_error(
            "use a larger step or a shorter range",
            format!("`--heights {text}` has {n} heights, more than {MAX_HEIGHTS}"),
        ));
    }
    Ok((0..n as usize).map(|i| tidy(a + d * i as f64)).collect())
}

/// `x` without the rounding noise of `a + d*i` (twelve decimals).
pub fn tidy(x: f64) -> f64 {
    (x * 1e12).round() / 1e12
}

/// The rows of one design: a model (already loaded with the design's parameters) and its
/// plan, the metric and the strategies (`chains`, named, used by every metric but
/// [`Metric::Optimize`], which has its own chain).
///
/// Returns one row per state for [`Metric::Optimize`] and one row otherwise. Whatever goes
/// wrong with this design (the rover cannot be placed, a height range that does not fit its
/// wheels, an unknown state) becomes an `error` column of its row.
///
/// Complexity: that of the metric, on one thread (callers parallelise across designs).
pub fn evaluate(
    model: &Model,
    plan: &ReductionPlan,
    metric: &Metric,
    chains: &[(String, Chain)],
) -> Vec<Row> {
    if let Metric::Optimize { states, chain } = metric {
        return states
            .iter()
            .map(|name| optimize_row(model, plan, name.as_deref(), chain))
            .collect();
    }
    let mut values = BTreeMap::new();
    match capability(model, plan, metric, chains, &mut values) {
        Ok(()) => vec![Row {
            state: None,
            values,
        }],
        Err(e) => {
            // Columns computed before the error stay in the row, beside it.
            let mut row = Row::error(None, e);
            row.values.extend(values);
            vec![row]
        }
    }
}

fn optimize_row(model: &Model, plan: &ReductionPlan, name: Option<&str>, chain: &Chain) -> Row {
    let state_name = name.map(str::to_string);
    let result = model.state(name).and_then(|mut s| {
        model.close(&mut s)?;
        Ok(s)
    });
    let state = match result {
        Ok(s) => s,
        Err(e) => return Row::error(state_name, e.to_string()),
    };
    match quasistatic_optimize::optimize(model, plan, &state, chain) {
        Ok(report) => {
            let mut values = BTreeMap::new();
            values.insert("status".into(), Value::Text(status_name(report.status)));
            values.insert("max_ratio".into(), report.solution_ratio().into());
            for (joint, t) in &report.torques {
                values.insert(format!("torque_{joint}"), Value::Number(*t));
            }
            Row {
                state: state_name,
                values,
            }
        }
        Err(e) => Row::error(state_name, e.to_string()),
    }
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

fn capability(
    model: &Model,
    plan: &ReductionPlan,
    metric: &Metric,
    chains: &[(String, Chain)],
    row: &mut BTreeMap<String, Value>,
) -> Result<(), String> {
    match metric {
        Metric::Optimize { .. } => Ok(()),
        Metric::Gradeability { mus } => {
            let exact = chains
                .iter()
                .find(|(n, _)| n == "exact")
                .map(|(_, c)| c.clone())
                .unwrap_or_else(Chain::exact);
            let g = gradeability(model, plan, &exact, mus).map_err(|e| e.to_string())?;
            for (dir, a) in &g.tip_over {
                row.insert(format!("tip_over_{dir}"), Value::Number(*a));
            }
            for per in &g.gradeability {
                for (dir, s) in &per.slopes {
                    row.insert(format!("{dir}_mu{}", per.mu), Value::Number(s.degrees));
                }
            }
            Ok(())
        }
        Metric::Climb { heights: text, mus } => {
            let rover = Rover::new(model).map_err(|e| e.to_string())?;
            let radius = rover.max_wheel_radius();
            let settings = ClimbSettings {
                obstacle: Obstacle::Step,
                heights: heights(text, radius).map_err(|e| e.to_string())?,
                mus: mus.clone(),
                spacing: None,
                refine: 4,
            };
            let lifts = LiftCache::new();
            let job = Climb {
                model,
                plan,
                rover: &rover,
                chains,
                lifts: &lifts,
            };
            let c = climb(&job, &settings).map_err(|e| e.to_string())?;
            for (mu, per) in &c.h_max {
                for (chain, h) in per {
                    row.insert(format!("h_max_{chain}_mu{mu}"), Value::Number(*h));
                }
            }
            Ok(())
        }
        Metric::Traverse {
            terrain,
            from,
            to,
            step,
        } => {
            let rover = Rover::new(model).map_err(|e| e.to_string())?;
            let lifts = LiftCache::new();
            let trav = Traversal {
                model,
                plan,
                rover: &rover,
                terrain,
                chains,
                lifts: &lifts,
                settings: Default::default(),
            };
            let (from, to, step) = (*from, *to, *step);
            // The library's path bounds the range, as every front end's.
            let stations = quasistatic_placement::Path::new(from, to, step)
                .map_err(|e| format!("{}: {}", e.message, e.help))?
                .stations();
            let rep = trav.run(&stations, &|| {}).map_err(|e| e.to_string())?;
            for (chain, mu) in &rep.summary.required_mu {
                row.insert(format!("required_mu_{chain}"), (*mu).into());
            }
            for (chain, mu) in &rep.summary.climb_mu {
                row.insert(format!("climb_mu_{chain}"), (*mu).into());
            }
            for (status, count) in &rep.summary.statuses {
                row.insert(format!("positions_{status}"), Value::Count(*count));
            }
            Ok(())
        }
    }
}
