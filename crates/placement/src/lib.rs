//! Placement of a rover model on a terrain, lift-off and traversals.
//!
//! Given the root part's station along a path (world x, lateral y, heading), [`place`] solves
//! for the root's height, its attitude and the independent joint angles so that every wheel
//! touches the terrain (Newton's method on the wheels' gaps, with the kinematic loops closed
//! at every step and exact derivatives from the model's expression graph); the contact angles
//! follow from the contact points. [`Traversal`] sweeps a path: it places the rover at every
//! station, finds the wheels that lift when no equilibrium keeps every normal force positive,
//! settles the configuration they free, and runs the optimiser chains at every position, on
//! all cores.
//!
//! Structure once, numbers per state: a [`Rover`] (the unknowns, the compiled wheel and mass
//! positions with their derivatives) is built once per model, sub-models without lifted
//! wheels once per set of lifted wheels ([`LiftCache`]).

mod lift;
pub mod mjcf;
mod parallel;
mod path;
mod place;
mod report;
mod rover;
mod stability;
mod submodel;
mod traverse;

/// The matrix type of poses (nalgebra's).
pub use nalgebra::{Matrix3, Vector3};
pub use parallel::Parallelism;
pub use path::{NamedChain, Path, PathError, TraverseSettings};
pub use place::{
    GAP_TOLERANCE, MAX_STATIONS, PlaceFailure, Placement, Station, Touch, WheelPlacement, place,
};
pub use report::{
    BehindPose, ClimbReport, ContactPose, JointPose, PartPose, PositionReport, PositionStatus,
    StrategyReport, StrategyStatus, Summary, TraverseReport, required_friction,
};
pub use rover::{Rover, WheelSlot};
pub use stability::{Stability, stability};
pub use submodel::{LiftCache, SecondContact, SubModel};
pub use traverse::Traversal;

/// Why a model cannot be placed at all.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlacementError {
    /// The model's form does not allow placement (an attitude or contact angle that is an
    /// expression, or as many unknowns as wheels missing).
    #[error("{0}")]
    Model(String),
}
