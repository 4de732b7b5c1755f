//! The slip-margin stage: the largest margin to slip for a known friction coefficient.

use super::{
    ChainState, SettingError, Stage, StageError, StageReport, StageScratch, StageSettings,
    StageStatus,
};
use crate::conic::ConicStatus;
use crate::problem::Problem;
use serde::{Deserialize, Serialize};

/// Settings of the slip-margin stage.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SlipMarginSettings {
    /// The known friction coefficient.
    pub mu: f64,
}

impl Default for SlipMarginSettings {
    fn default() -> Self {
        SlipMarginSettings { mu: 0.6 }
    }
}

impl StageSettings for SlipMarginSettings {
    /// Checks the settings: `mu` is a positive number.
    fn validate(&self) -> Result<(), SettingError> {
        SettingError::check(
            self.mu > 0.0 && self.mu.is_finite(),
            "mu",
            self.mu,
            "a positive number",
        )
    }
}

/// Largest slip margin for a known friction coefficient: maximise `min_i (mu N_i - |T_i|)`.
#[derive(Debug, Clone, Default)]
pub struct SlipMargin(pub SlipMarginSettings);

impl Stage for SlipMargin {
    fn name(&self) -> &str {
        "slip_margin"
    }

    fn run(
        &self,
        problem: &Problem,
        _state: &ChainState,
        _scratch: &mut StageScratch,
    ) -> Result<StageReport, StageError> {
        self.0.check(self.name())?;
        let mu = self.0.mu;
        let d = problem.dim;
        // Margin e: |T_i| + e <= mu N_i; maximise e, i.e. minimise -e. Reuse the level program
        // with unit weights: |T_i| - mu N_i <= s, minimise s, margin = -s.
        let weights = vec![1.0; problem.wheels.len()];
        // The margin is bounded by the largest normal force; the bound on s only keeps the
        // program bounded when the torques do not bound the space.
        let prog = super::rows::level_program(problem, mu, Some(&weights), -1e9);
        let sol = prog.solve();
        let report = match sol.status {
            status if status.has_point() => {
                let z = sol.x[..d].to_vec();
                StageReport::with_point(
                    self.name(),
                    problem,
                    z,
                    1,
                    format!("slip margin {:.6} N at mu = {mu}", -sol.objective),
                )
            }
            ConicStatus::Infeasible => StageReport::new(
                self.name(),
                StageStatus::Infeasible,
                "no torques satisfy the limits and positive normal forces",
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
