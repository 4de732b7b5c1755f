//! The simplex stage: a valid start that maximises the sum of the normal forces (an LP), and
//! the constraint rows the LP-based stages share.

use super::level::{LevelSolver, LpBackend};
use super::{ChainState, Stage, StageError, StageReport, StageSettings, StageStatus};
use crate::conic::{ConicProgram, ConicStatus};
use crate::problem::Problem;
use serde::{Deserialize, Serialize};

/// Settings of the simplex stage.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SimplexSettings {}

impl StageSettings for SimplexSettings {}

/// Simplex stage: a valid start maximising the sum of the normal forces (an LP).
#[derive(Debug, Clone, Default)]
pub struct Simplex(pub SimplexSettings);

/// The constraints of `problem` as LP rows over `z` (plus `extra` zero columns).
pub fn constraint_rows(problem: &Problem, extra: usize) -> Vec<(Vec<f64>, f64)> {
    problem
        .constraints
        .iter()
        .map(|c| {
            let mut a = c.a.clone();
            a.extend(std::iter::repeat_n(0.0, extra));
            (a, c.b)
        })
        .collect()
}

/// A box `|z_k| <= bound` keeping the LPs bounded when the torques do not bound `z`.
pub(crate) fn box_rows(problem: &Problem, extra: usize, bound: f64) -> Vec<(Vec<f64>, f64)> {
    let d = problem.dim;
    let mut rows = Vec::new();
    if problem.coordinates_bounded {
        return rows;
    }
    for k in 0..d {
        for s in [1.0, -1.0] {
            let mut a = vec![0.0; d + extra];
            a[k] = s;
            rows.push((a, bound));
        }
    }
    rows
}

/// Half-width of the artificial box on `z` when the torques do not bound the space.
pub(crate) const Z_BOX: f64 = 1e6;

impl Stage for Simplex {
    fn name(&self) -> &str {
        "simplex"
    }

    fn run(&self, problem: &Problem, _state: &ChainState) -> Result<StageReport, StageError> {
        // The dense active-set solver gives a vertex, as the paper's simplex does (and its
        // answer is checked by its certificates); clarabel when it cannot decide.
        let (status, x) = match LevelSolver::new(LpBackend::Dense).simplex(problem) {
            Some(sol) => (sol.status, sol.x),
            None => {
                let d = problem.dim;
                let mut q = vec![0.0; d];
                for w in &problem.wheels {
                    for k in 0..d {
                        q[k] -= w.normal.g[k];
                    }
                }
                let mut lp = ConicProgram::new(d, q);
                lp.inequalities = constraint_rows(problem, 0);
                lp.inequalities.extend(box_rows(problem, 0, Z_BOX));
                let sol = lp.solve();
                (sol.status, sol.x)
            }
        };
        let report = match status {
            status if status.has_point() => {
                let mut r = StageReport::with_point(self.name(), problem, x, 1, "");
                r.note = format!(
                    "{}sum N = {:.6}",
                    if status == ConicStatus::AlmostSolved {
                        "the LP was solved to reduced accuracy only; "
                    } else {
                        ""
                    },
                    problem
                        .wheels
                        .iter()
                        .map(|w| w.normal.at(r.point.as_deref().unwrap_or(&[])))
                        .sum::<f64>()
                );
                r
            }
            ConicStatus::Infeasible => StageReport::new(
                self.name(),
                StageStatus::Infeasible,
                "no torques satisfy the limits and positive normal forces",
            ),
            ConicStatus::AlmostInfeasible => StageReport::new(
                self.name(),
                StageStatus::Failed,
                "the LP solver found the constraints probably infeasible, to reduced accuracy only",
            ),
            _ => StageReport::new(
                self.name(),
                StageStatus::Failed,
                "the LP solver did not converge",
            ),
        };
        Ok(report)
    }
}
