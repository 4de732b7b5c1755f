//! The statics stage of quasistatic: per-part equilibrium equations and their reduction to
//! `M U = R`.
//!
//! [`Equations`] writes the 6 (planar 3) equilibrium equations of every part as symbolic linear
//! forms over named unknowns. [`ReductionPlan`] computes once per model how the internal
//! reactions are eliminated and compiles every coefficient; [`ReductionPlan::reduce`] then gives
//! the [`ReducedSystem`] `M U = R` at any state, [`ReducedSystem::solution_space`] its
//! parameterisation, and [`ReductionPlan::recover`] all internal forces back from a solution.
//!
//! ```
//! use quasistatic_statics::ReductionPlan;
//! use quasistatic_model::examples::TWO_WHEELS;
//! let model = quasistatic_model::load_str(TWO_WHEELS, "two_wheels.ron")?;
//! let plan = ReductionPlan::new(&model); // once per model
//! let reduced = plan.reduce(&model, &model.state(Some("slope"))?)?; // per state
//! assert_eq!((reduced.rows(), reduced.cols()), (5, 6));
//! let space = reduced.solution_space(&plan.equations().unknowns())?;
//! assert_eq!(space.dimension, 1);
//! // Any point of the space balances every part once the internal forces are recovered.
//! let u = space.point(&[0.3]);
//! let x = plan.recover(&reduced, &u)?;
//! assert!(plan.residuals(&reduced, &x)?.iter().all(|(r, scale)| r.abs() <= 1e-9 * scale.max(1.0)));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod equations;
pub mod reduction;
pub mod solution;

pub use equations::{Equation, Equations, Unknown, UnknownKind};
pub use reduction::{
    GroupExport, LeastSquares, PartExport, PlanExport, RecoveryScratch, ReducedSystem,
    ReductionPlan, ReductionWorkspace, RowExport, RowOrigin, StaticsError, least_squares,
};
pub use solution::{AffineForm, SolutionScratch, SolutionSpace};
