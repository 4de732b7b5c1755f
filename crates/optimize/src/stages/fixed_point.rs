//! The fixed-point stage (the paper's Fig. 8): forces from the torques, an average friction
//! coefficient from the forces, tractions from it, torques from the tractions, again.

use super::{
    ChainState, SettingError, Stage, StageError, StageReport, StageScratch, StageSettings,
    StageStatus,
};
use crate::problem::Problem;
use serde::{Deserialize, Serialize};

/// Settings of the fixed-point iteration (the paper's Fig. 8).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct FixedPointSettings {
    /// Iterations (the paper: twenty are sufficient).
    pub iterations: usize,
    /// Converged when the torques change by less than this (relative).
    pub tolerance: f64,
}

impl Default for FixedPointSettings {
    fn default() -> Self {
        FixedPointSettings {
            iterations: 20,
            tolerance: 1e-9,
        }
    }
}

impl StageSettings for FixedPointSettings {
    /// Checks the settings: at least one iteration, a positive tolerance.
    fn validate(&self) -> Result<(), SettingError> {
        SettingError::at_least_one("iterations", self.iterations)?;
        SettingError::positive("tolerance", self.tolerance)
    }
}

/// Fixed-point stage: forces from the torques, an average friction coefficient from the forces,
/// tractions `mu N_i` from it, torques from the tractions, again.
#[derive(Debug, Clone, Default)]
pub struct FixedPoint(pub FixedPointSettings);

impl Stage for FixedPoint {
    fn name(&self) -> &str {
        "fixed_point"
    }

    fn run(
        &self,
        problem: &Problem,
        state: &ChainState,
        scratch: &mut StageScratch,
    ) -> Result<StageReport, StageError> {
        self.0.check(self.name())?;
        let Some(mut z) = state.current().map(<[f64]>::to_vec) else {
            return Ok(StageReport::new(
                self.name(),
                StageStatus::Skipped,
                "no start point",
            ));
        };
        let d = problem.dim;
        let start = problem.objective(&z);
        let mut iterations = 0;
        let mut converged = false;
        // The tractions' gradients stay: factored once (in this thread's solver), solved at
        // each iteration.
        let diverged = (|solver: &mut super::MinNormSolver| {
            solver.refactor(problem.wheels.iter().map(|w| w.tangential.g.as_slice()), d);
            let (mut n, mut rhs, mut next) = (Vec::new(), Vec::new(), Vec::new());
            for _ in 0..self.0.iterations {
                iterations += 1;
                n.clear();
                n.extend(problem.wheels.iter().map(|w| w.normal.at(&z)));
                let sum_t: f64 = problem.wheels.iter().map(|w| w.tangential.at(&z)).sum();
                let sum_n: f64 = n.iter().sum();
                if !(sum_n > 0.0) || n.iter().any(|x| !x.is_finite()) {
                    return true;
                }
                let mu = sum_t / sum_n;
                // Least squares: T_i(z) = mu * N_i (the previous forces).
                rhs.clear();
                rhs.extend(
                    problem
                        .wheels
                        .iter()
                        .zip(&n)
                        .map(|(w, ni)| mu * ni - w.tangential.c0),
                );
                solver.solve_into(&rhs, &mut next);
                let change = next
                    .iter()
                    .zip(&z)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                let scale = z.iter().map(|x| x.abs()).fold(1.0, f64::max);
                std::mem::swap(&mut z, &mut next);
                if z.iter().any(|x| !x.is_finite()) {
                    break;
                }
                if change <= self.0.tolerance * scale {
                    converged = true;
                    break;
                }
            }
            false
        })(&mut scratch.min_norm);
        if diverged {
            let mut r = StageReport::with_point(
                self.name(),
                problem,
                z,
                iterations,
                "the normal forces lost their sign",
            );
            r.status = StageStatus::Diverged;
            return Ok(r);
        }
        let f = problem.objective(&z);
        let mut report = StageReport::with_point(self.name(), problem, z.clone(), iterations, "");
        if !f.is_finite() || f > start * (1.0 + 1e-9) + 1e-12 {
            report.status = StageStatus::Diverged;
            report.note = format!("f went from {start:.6} to {f:.6}");
        } else if report.status == StageStatus::Invalid {
            report.note = format!(
                "ignores the constraints: violates {}",
                problem.violation(&z).1.join(", ")
            );
        } else if !converged {
            report.status = StageStatus::IterationLimit;
        }
        Ok(report)
    }
}
