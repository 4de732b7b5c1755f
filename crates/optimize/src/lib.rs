//! The optimisation stage of quasistatic: optimal wheel torques (section V of the paper).
//!
//! The torques minimise the slip measure `f = max_i |T_i| / N_i` over the solution space of
//! `M U = R`, subject to `|m_k| <= MaxTrq_k` and `N_i >= N_min`. A [`Chain`] runs
//! [`Stage`]s with a branch rule: the paper's chain ([`Chain::paper`]: equal torques, then fixed
//! point or simplex, then gradient), the certified optimum ([`Chain::exact`]), or any chain
//! written in RON ([`Chain::from_ron`]) or built in code with stages of your own.
//!
//! ```
//! use quasistatic_optimize::{optimize, Chain, ChainStatus};
//! use quasistatic_model::examples::TWO_WHEELS;
//! let model = quasistatic_model::load_str(TWO_WHEELS, "two_wheels.ron")?;
//! let plan = quasistatic_statics::ReductionPlan::new(&model);
//! let report = optimize(&model, &plan, &model.state(Some("slope"))?, &Chain::paper())?;
//! assert_eq!(report.status, ChainStatus::Solved);
//! assert!(report.verification.as_ref().is_some_and(|v| v.passed));
//! println!("front wheel torque {:?}", report.torque("axle_front"));
//! let reference = report.reference.expect("the paper chain computes the reference");
//! assert!(reference.certified);
//! assert!(reference.lower <= report.max_ratio + 1e-9 && reference.upper <= report.max_ratio + 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod certify;
pub mod chain;
mod cone_ipm;
mod conic;
mod dense_lp;
mod dual;
mod problem;
mod redistribute;
pub mod report;
mod rolling;
mod rolling_step;
pub mod run;
pub mod stages;
mod violation;
pub mod workspace;

pub use chain::{
    Chain, ChainSettings, ChainSpec, Condition, OptimizeError, RollingSettings, StageSpec, StepSpec,
};
pub use conic::ConicStatus;
pub use problem::{
    Affine, Constraint, MARGIN, MotorVar, Problem, SlipMeasure, VALID_TOLERANCE, Wheel,
};
pub use report::{
    ChainReport, ChainStatus, ContactReport, Infeasibility, ReportedPoint, RollingReport,
    Verification,
};
pub use run::{optimize, optimize_in, problem_at};
pub use stages::{
    Certificate, ChainState, LpBackend, SettingError, Stage, StageError, StageReport, StageScratch,
    StageSettings, StageStatus,
};
pub use violation::{LeastViolation, least_violation};
pub use workspace::{Workspace, WorkspacePool};
