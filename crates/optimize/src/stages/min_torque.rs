//! The minimum-torque stage: least total torque with the slip ratio kept below a bound.

use super::{
    ChainState, Exact, SettingError, Stage, StageError, StageReport, StageScratch, StageSettings,
    StageStatus,
};
use crate::conic::ConicStatus;
use crate::problem::Problem;
use serde::{Deserialize, Serialize};

/// Settings of the minimum-torque stage.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
#[derive(Default)]
pub struct MinTorqueSettings {
    /// Largest admissible slip ratio; `None` uses 1.1 times the certified optimum.
    pub mu_max: Option<f64>,
}

impl StageSettings for MinTorqueSettings {
    /// Checks the settings: `mu_max`, when given, is a non-negative number.
    fn validate(&self) -> Result<(), SettingError> {
        match self.mu_max {
            Some(m) => SettingError::check(
                m >= 0.0 && m.is_finite(),
                "mu_max",
                m,
                "a non-negative number",
            ),
            None => Ok(()),
        }
    }
}

/// Minimum total torque (`sum m_i^2`, a proxy of power) with the slip ratio kept below `mu_max`.
#[derive(Debug, Clone, Default)]
pub struct MinTorque(pub MinTorqueSettings);

impl Stage for MinTorque {
    fn name(&self) -> &str {
        "min_torque"
    }

    fn run(
        &self,
        problem: &Problem,
        state: &ChainState,
        scratch: &mut StageScratch,
    ) -> Result<StageReport, StageError> {
        let d = problem.dim;
        let mut solves = 0;
        self.0.check(self.name())?;
        let mu_max = match self.0.mu_max {
            Some(m) => m,
            None => {
                let upper = match state.reference() {
                    Some(c) => Some(c.upper),
                    None => {
                        let r = Exact::default().run(problem, state, scratch)?;
                        solves += r.iterations;
                        r.certificate.map(|c| c.upper)
                    }
                };
                match upper {
                    Some(hi) => hi * 1.1 + 1e-9,
                    None => {
                        return Ok(StageReport::new(
                            self.name(),
                            StageStatus::Infeasible,
                            "no feasible slip ratio",
                        ));
                    }
                }
            }
        };
        // Objective sum (c0 + g z)^2 = z' (sum g g') z + 2 (sum c0 g) z + const.
        let mut p = vec![vec![0.0; d]; d];
        let mut q = vec![0.0; d];
        for m in &problem.motors {
            for i in 0..d {
                q[i] += 2.0 * m.torque.c0 * m.torque.g[i];
                for j in 0..d {
                    p[i][j] += 2.0 * m.torque.g[i] * m.torque.g[j];
                }
            }
        }
        let mut prog = super::rows::level_program(problem, mu_max, None, -1.0);
        // Reuse the level set rows over (z, s) with s fixed to zero.
        prog.q = q.into_iter().chain([0.0]).collect();
        let mut pp = p
            .into_iter()
            .map(|row| row.into_iter().chain([0.0]).collect::<Vec<_>>())
            .collect::<Vec<_>>();
        pp.push(vec![0.0; d + 1]);
        prog.p = Some(pp);
        let mut fix = vec![0.0; d + 1];
        fix[d] = 1.0;
        prog.equalities.push((fix, 0.0));
        let sol = prog.solve();
        solves += 1;
        let report = match sol.status {
            status if status.has_point() => {
                let z = sol.x[..d].to_vec();
                let total: f64 = problem.motors.iter().map(|m| m.torque.at(&z).powi(2)).sum();
                let mut r = StageReport::with_point(
                    self.name(),
                    problem,
                    z,
                    solves,
                    format!("sum m^2 = {total:.6} with f <= {mu_max:.6}"),
                );
                r.iterations = solves;
                r
            }
            ConicStatus::Infeasible => StageReport::new(
                self.name(),
                StageStatus::Infeasible,
                format!("no torques keep f <= {mu_max}"),
            ),
            _ => StageReport::new(
                self.name(),
                StageStatus::Failed,
                "the QP solver did not converge",
            ),
        };
        // The minimum-torque point answers another question: report it, do not make it current.
        Ok(report)
    }
}
