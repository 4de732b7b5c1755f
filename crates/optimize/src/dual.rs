//! The dual solution behind a certified lower bound, as the exact stage keeps it for
//! [`crate::certify`] to check: data only, so that the stages and the check share it without
//! depending on each other.

use serde::Serialize;

/// What a level program's optimum proves about the slip measure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum BoundKind {
    /// A Dinkelbach step at `mu = f(z_k)` with weights `w`: `min f >= mu + min(s*, 0) w_max /
    /// n_min`.
    Descent,
    /// The program at `mu` with unit weights has `s* > 0`: no point has every ratio at or
    /// below `mu`, so `min f > mu`.
    Separation,
    /// The program at `mu` is infeasible (the dual is a Farkas vector): `min f > mu`.
    Farkas,
}

/// The dual solution behind a certificate's lower bound: the level program's data and the
/// solver's multipliers, in the program's row order (the problem's constraints, the box rows
/// when the coordinates are not bounded by limits, `s >= s_lower`, then per wheel its two
/// traction rows or, for the friction cone, its cone).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LevelDual {
    /// The level.
    pub mu: f64,
    /// The weight of every wheel's ratio row.
    pub weights: Vec<f64>,
    /// The artificial lower bound on `s`.
    pub s_lower: f64,
    /// What the program's optimum proves.
    pub kind: BoundKind,
    /// Multipliers of the inequality rows.
    pub inequalities: Vec<f64>,
    /// Multipliers of the cones' rows, three per cone.
    pub cones: Vec<f64>,
    /// The bound the solver claimed from them (before the check).
    pub claimed: f64,
    /// The exact stage's relative gap tolerance.
    pub tolerance: f64,
    /// The exact stage's absolute gap tolerance.
    pub absolute_tolerance: f64,
}
