//! Capability analysis of a rover model, after the locomotion performance comparisons of
//! Thueer, Krebs and Siegwart: the friction coefficient a rover needs to climb an obstacle, per
//! torque strategy, and the largest obstacle it climbs for a given friction (`climb`); the
//! steepest slopes it holds and its tip-over angles (`gradeability`).
//!
//! Everything here is built on [`quasistatic_placement::Traversal`]: an obstacle is a terrain,
//! a climb is a sweep over it, and the required friction on a path is the largest optimum
//! `max_i |T_i|/N_i` along it. Sweeps insert the positions just after every contact event (a
//! wheel's contact point jumping to a step's edge or onto its top), so that a peak between two
//! samples is not missed.

mod climb;
mod events;
mod grade;
mod heights;
pub mod sweep;

pub use climb::{Climb, ClimbLimit, ClimbReport, ClimbSettings, HeightRow, Obstacle, climb};
pub use events::sweep_with_events;
pub use grade::{GradeReport, Gradeability, SlopeLimit, gradeability};
pub use heights::{Heights, Length, MAX_HEIGHTS, steps};

/// `text` as an error quotes it: at most 60 characters, an ellipsis marking the cut.
pub(crate) fn excerpt(text: &str) -> String {
    quasistatic_files::source::quote(text, 60).into_owned()
}

/// Why a capability analysis cannot run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CapabilityError {
    /// A number outside its range: `what` it is, its value and what it must be.
    #[error("the {what} {value} is not {expected}")]
    OutOfRange {
        /// The setting (`friction coefficient`, `height`, `station spacing`).
        what: &'static str,
        /// Its value.
        value: f64,
        /// What it must be (`a positive number`).
        expected: &'static str,
    },
    /// The climb was given no height.
    #[error("the climb has no height: give a range H0:H1:DH with H0 <= H1")]
    NoHeights,
    /// The heights of a climb do not increase.
    #[error("the heights must increase")]
    HeightsNotIncreasing,
    /// A height range whose upper end is below its lower end.
    #[error("the height range is reversed: {to} m < {from} m; write the lower height first")]
    HeightsReversed {
        /// The lower end, m.
        from: f64,
        /// The upper end, m.
        to: f64,
    },
    /// A height range that is not `H0:H1:DH`.
    #[error(
        "`{text}` is not a height range: write H0:H1:DH, for example 0.05:0.2:0.05 or 0.5r:4r:0.5r"
    )]
    NotARange {
        /// The text, quoted up to 60 characters.
        text: String,
    },
    /// A length that is neither metres nor wheel radii.
    #[error("`{text}` is not a length: write metres (0.05) or wheel radii (1.5r), finite")]
    NotALength {
        /// The text, quoted up to 60 characters.
        text: String,
    },
    /// More items than a capability analysis runs.
    #[error("{count} {what} are more than {max}: use a larger step or a shorter range")]
    TooMany {
        /// What is counted (`heights`, `designs`).
        what: &'static str,
        /// How many were asked for.
        count: f64,
        /// The bound.
        max: usize,
    },
    /// The station spacing would step over contact events between stations.
    #[error(
        "the station spacing {spacing} m is coarser than half the smallest wheel radius ({radius} m): contact events between stations would be missed; give at most {} m",
        0.5 * .radius
    )]
    SpacingTooCoarse {
        /// The spacing asked for, m.
        spacing: f64,
        /// The smallest wheel radius, m.
        radius: f64,
    },
    /// The model has no mass, so no centre of mass to tip over.
    #[error("the model has no mass: no centre of mass to tip over")]
    NoMass,
    /// The obstacle's terrain cannot be built.
    #[error(transparent)]
    Terrain(#[from] quasistatic_terrain::TerrainError),
    /// The stations of a climb do not make a path (too many of them).
    #[error(transparent)]
    Path(#[from] quasistatic_placement::PathError),
    /// The model cannot be placed, or the terrain refuses a station.
    #[error(transparent)]
    Placement(#[from] quasistatic_placement::PlaceFailure),
    /// The model's pose cannot be evaluated.
    #[error(transparent)]
    Model(#[from] quasistatic_model::ModelError),
}
