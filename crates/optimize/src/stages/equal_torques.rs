//! The equal-torques stage: every motor gives the same torque (the start of the paper's chain).

use super::{ChainState, Stage, StageError, StageReport, StageScratch, StageSettings, StageStatus};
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

    fn run(
        &self,
        problem: &Problem,
        _state: &ChainState,
        scratch: &mut StageScratch,
    ) -> Result<StageReport, StageError> {
        let d = problem.dim;
        let k = problem.motors.len();
        if k == 0 {
            return Ok(StageReport::new(
                self.name(),
                StageStatus::Skipped,
                "the model has no motors",
            ));
        }
        // (m_i - m_0)(z) = 0 for i >= 1: rows g_i - g_0 (one after the other, `d` entries
        // each), rhs c0_0 - c0_i.
        let first = &problem.motors[0].torque;
        let rows: Vec<f64> = problem.motors[1..]
            .iter()
            .flat_map(|m| m.torque.g.iter().zip(&first.g).map(|(a, b)| a - b))
            .collect();
        let rhs: Vec<f64> = problem.motors[1..]
            .iter()
            .map(|m| first.c0 - m.torque.c0)
            .collect();
        let mut z = Vec::new();
        if d > 0 {
            let solver = &mut scratch.min_norm;
            solver.refactor(rows.chunks_exact(d), d);
            solver.solve_into(&rhs, &mut z);
        }
        let residual = if d == 0 {
            rhs.iter().map(|b| b.abs()).fold(0.0, f64::max)
        } else {
            rows.chunks_exact(d)
                .zip(&rhs)
                .map(|(r, b)| (r.iter().zip(&z).map(|(a, x)| a * x).sum::<f64>() - b).abs())
                .fold(0.0, f64::max)
        };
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
