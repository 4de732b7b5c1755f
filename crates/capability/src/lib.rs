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
pub mod sweep;

pub use climb::{Climb, ClimbReport, ClimbSettings, HeightRow, Obstacle, climb};
pub use events::sweep_with_events;
pub use grade::{GradeReport, Gradeability, SlopeLimit, gradeability};

/// Why a capability analysis cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CapabilityError {
    /// The settings are not usable: `what` says which and how to fix it.
    #[error("{0}")]
    Settings(String),
    /// The model cannot be placed, or the terrain refuses a station.
    #[error("{0}")]
    Placement(String),
}
