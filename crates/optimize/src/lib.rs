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
//! let model = quasistatic_model::load_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/three_wheels.ron"))?;
//! let plan = quasistatic_statics::ReductionPlan::new(&model);
//! let report = optimize(&model, &plan, &model.state(Some("slope10"))?, &Chain::paper())?;
//! assert_eq!(report.status, ChainStatus::Solved);
//! let (lower, upper) = report.reference.expect("the paper chain computes the reference");
//! assert!(lower <= report.max_ratio + 1e-9 && upper <= report.max_ratio + 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod chain;
pub mod conic;
pub mod problem;
pub mod stages;

pub use chain::{
    Chain, ChainReport, ChainSettings, ChainSpec, ChainStatus, Condition, ContactReport,
    Infeasibility, OptimizeError, RollingReport, RollingSettings, StageSpec, StepSpec, optimize,
    problem_at,
};
pub use problem::{Problem, SlipMeasure};
pub use stages::{ChainState, Stage, StageError, StageReport, StageStatus};
