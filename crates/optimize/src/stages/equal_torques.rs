//! The equal-torques stage: every motor gives the same torque (the start of the paper's chain).

use super::{
    ChainState, Stage, StageError, StageReport, StageSettings, StageStatus, min_norm_solve,
};
use crate::problem::Problem;
use serde::{Deserialize, Serialize};

/// Equal torques: every motor gives the same torque.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct EqualTorquesSettings {}

impl StageSettings for EqualTorquesSettings {}

/// Equal-torques stage.
#[derive(Debug, Clone, Default)]
pub struct EqualTorques(pub EqualTorquesSettings);

impl Stage for EqualTorques {
    fn name(&self) -> &str {
        "equal_torques"
    }

    fn run(&self, problem: &Problem, _state: &ChainState) -> Result<StageReport, StageError> {
        let d = problem.dim;
        let k = problem.motors.len();
        if k == 0 {
            return Ok(StageReport::new(
                self.name(),
                StageStatus::Skipped,
                "the model has no motors",
            ));
        }
        // (m_i - m_0)(z) = 0 for i >= 1: rows g_i - g_0, rhs c0_0 - c0_i.
        let rows: Vec<Vec<f64>> = (1..k)
            .map(|i| {
                (0..d)
                    .map(|j| problem.motors[i].torque.g[j] - problem.motors[0].torque.g[j])
                    .collect()
            })
            .collect();
        let rhs: Vec<f64> = (1..k)
            .map(|i| problem.motors[0].torque.c0 - problem.motors[i].torque.c0)
            .collect();
        let z = if d == 0 {
            Vec::new()
        } else {
            min_norm_solve(&rows, &rhs, d)
        };
        let residual = rows
            .iter()
            .zip(&rhs)
            .map(|(r, b)| (r.iter().zip(&z).map(|(a, x)| a * x).sum::<f64>() - b).abs())
            .fold(0.0, f64::max);
        let scale = problem
            .motors
            .iter()
            .map(|m| m.torque.c0.abs())
            .fold(1.0, f64::max);
        if residual > 1e-8 * scale {
            return Ok(StageReport::new(
                self.name(),
                StageStatus::Infeasible,
                format!("no equal-torque equilibrium exists (residual {residual:.3e})"),
            ));
        }
        let mut report = StageReport::with_point(self.name(), problem, z.clone(), 1, "");
        if report.status == StageStatus::Invalid {
            let (_, names) = problem.violation(&z);
            report.note = format!("violates {}", names.join(", "));
        }
        Ok(report)
    }
}
