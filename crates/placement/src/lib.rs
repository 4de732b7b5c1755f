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
mod placed;
mod reach;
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
    GAP_TOLERANCE, MAX_STATIONS, PlaceFailure, Placement, Station, Touch, Unreachable,
    WheelPlacement, place,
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
    /// An attitude angle is an expression, so placement cannot solve for it.
    #[error(
        "placement solves for the attitude angles, but an attitude angle of model `{model}` is an expression: make each attitude angle a state variable"
    )]
    AttitudeExpression {
        /// The model.
        model: String,
    },
    /// A contact angle is an expression, so placement cannot set it.
    #[error(
        "placement sets the contact angles, but the angle of contact `{contact}` is an expression: give it a state variable of its own"
    )]
    ContactAngleExpression {
        /// The contact.
        contact: String,
    },
    /// The wheels and the placement unknowns (the height, the attitude angles, the
    /// independent joint angles) are not as many.
    #[error(
        "model `{model}` has {wheels} wheels and {} placement unknowns ({}): {}",
        .unknowns.len(),
        .unknowns.join(", "),
        if .wheels > &.unknowns.len() {
            "over-determined: the wheels cannot all touch an uneven terrain; free a suspension joint (a joint angle) for each extra wheel"
        } else {
            "under-determined: the wheels do not fix the pose; fix the extra joint angles (make them parameters) or add wheels"
        }
    )]
    Unknowns {
        /// The model.
        model: String,
        /// Its wheels.
        wheels: usize,
        /// The placement unknowns, by name.
        unknowns: Vec<String>,
    },
    /// A planar model was asked to turn.
    #[error(
        "model `{model}` is planar, so it cannot turn: the path's heading is {heading} (a planar model moves along x)"
    )]
    PlanarHeading {
        /// The model.
        model: String,
        /// The heading asked for, rad.
        heading: f64,
    },
}
