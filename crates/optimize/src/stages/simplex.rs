//! The simplex stage: a valid start that maximises the sum of the normal forces (an LP).

use super::level::LpBackend;
use super::rows::{Z_BOX, box_rows, constraint_rows};
use super::{ChainState, Stage, StageError, StageReport, StageScratch, StageSettings, StageStatus};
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

impl Stage for Simplex {
    fn name(&self) -> &str {
        "simplex"
    }

    fn run(
        &self,
        problem: &Problem,
        _state: &ChainState,
        scratch: &mut StageScratch,
    ) -> Result<StageReport, StageError> {
        // The dense active-set solver gives a vertex, as the paper's simplex does (and its
        // answer is checked by its certificates); clarabel when it cannot decide.
        let mut level = std::mem::take(&mut scratch.level);
        level.reset(LpBackend::Dense, false);
        let simplex = level.simplex(problem);
        scratch.level = level;
        let (status, x) = match simplex {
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
