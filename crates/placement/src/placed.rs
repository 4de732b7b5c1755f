//! What a placement gives and why it fails: the station, the placed rover with its wheels,
//! and the failures (with the reasons a pose is not one the rover can be in).

use nalgebra::{Matrix3, Vector3};
use quasistatic_model::State;

/// Where the root is put along the path: its frame origin's world x and y and its heading.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Station {
    /// World x of the root frame's origin, m.
    pub x: f64,
    /// World y, m (0 by default).
    pub y: f64,
    /// Heading about the world vertical, rad (0 by default).
    pub heading: f64,
}

/// The most stations a path may have: [`Station::along`] gives none beyond it, and the front
/// ends refuse such a range with this bound named.
pub const MAX_STATIONS: usize = 1_000_000;

impl Station {
    /// How many stations `from, from + step, ...` reach `to` (within rounding), both ends
    /// included; as a float, for the caller to bound before anything is allocated (NaN or
    /// infinite for a bad range).
    pub fn count_along(from: f64, to: f64, step: f64) -> f64 {
        ((to - from) / step + 1e-9).floor() + 1.0
    }

    /// The stations `from + k step` up to `to` (see [`Station::count_along`]), at `y` and
    /// `heading`; empty for a reversed or non-finite range, and for one of more than
    /// [`MAX_STATIONS`] stations (nothing is allocated for it).
    pub fn along(from: f64, to: f64, step: f64, y: f64, heading: f64) -> Vec<Station> {
        let count = Station::count_along(from, to, step);
        let count = if count.is_finite() && count > 0.0 && count <= MAX_STATIONS as f64 {
            count as usize
        } else {
            0
        };
        (0..count)
            .map(|i| Station {
                x: from + step * i as f64,
                y,
                heading,
            })
            .collect()
    }
}

/// One wheel of a placement.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelPlacement {
    /// The contact's name.
    pub contact: String,
    /// Wheel centre, world.
    pub centre: Vector3<f64>,
    /// Axle direction (unit), world.
    pub axle: Vector3<f64>,
    /// Wheel radius, m.
    pub radius: f64,
    /// Contact point, world.
    pub point: Vector3<f64>,
    /// Contact angle from the downward vertical in the wheel plane, positive ahead (rad).
    pub angle: f64,
    /// The rim's gap to the terrain (0 when touching, positive when lifted).
    pub gap: f64,
    /// Number of separate points where the rim touches (2 or more is an event).
    pub touching: usize,
    /// True when the wheel is lifted (its contact removed).
    pub lifted: bool,
    /// Where the wheel touches at two points or more (in a step's corner: the ground and the
    /// face), the rearmost one; `point` and `angle` are then the foremost one, the point the
    /// wheel climbs onto when it drives forward. The statics take both (see
    /// [`crate::SubModel`]).
    pub behind: Option<Touch>,
}

/// A second point where a wheel touches the terrain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touch {
    /// The point, world frame, m.
    pub point: Vector3<f64>,
    /// Its contact angle (as [`WheelPlacement::angle`]), rad.
    pub angle: f64,
}

/// A placed rover: its closed state, its root's world pose and its wheels.
#[derive(Debug, Clone)]
pub struct Placement {
    /// The station.
    pub station: Station,
    /// The model's state (attitude, every joint angle, contact angles), closed.
    pub state: State,
    /// The root's world height.
    pub z: f64,
    /// The root's world rotation.
    pub rotation: Matrix3<f64>,
    /// The wheels.
    pub wheels: Vec<WheelPlacement>,
    /// Newton iterations.
    pub iterations: usize,
    /// The largest loop-closure residual.
    pub closure_residual: f64,
    /// Notable events (a wheel touching at several points).
    pub events: Vec<String>,
}

impl Placement {
    /// The root's world translation.
    pub fn translation(&self) -> Vector3<f64> {
        Vector3::new(self.station.x, self.station.y, self.z)
    }
}

/// Why a placement failed; the traversal reports it as a status. A `std::error::Error`, so
/// that `?` takes it into any error type, with the terrain's or the model's error as its
/// source.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlaceFailure {
    /// A wheel is off the terrain, or the terrain refuses a query.
    #[error("{}wheel of contact `{contact}`: {source}", at(*.station))]
    Terrain {
        /// The wheel's contact joint.
        contact: String,
        /// The station (root x), m, where the traversal knows it.
        station: Option<f64>,
        /// The terrain's error.
        #[source]
        source: quasistatic_terrain::TerrainError,
    },
    /// The loops cannot close in the pose the placement tried.
    #[error("{}the loops do not close: {source}", at(*.station))]
    Loops {
        /// The station (root x), m, where the traversal knows it.
        station: Option<f64>,
        /// The closure's error.
        #[source]
        source: quasistatic_model::ModelError,
    },
    /// A planar model asked to turn.
    #[error("a planar model moves in its x-z plane: its heading must be 0, not {heading}")]
    PlanarHeading {
        /// The heading asked for, rad.
        heading: f64,
    },
    /// Newton's method did not bring every wheel onto the terrain.
    #[error("no placement puts every wheel on the terrain here (a gap of {gap:.3e} m remains)")]
    NoConvergence {
        /// The largest gap reached.
        gap: f64,
    },
    /// A path that gave no position (a station refused before any was placed).
    #[error("no position was placed")]
    NoPosition,
    /// The wheels reach the terrain only in a pose the rover cannot be in.
    #[error("{}no reachable placement: {reason}", at(*.station))]
    Unreachable {
        /// The station (root x), m, where the traversal knows it.
        station: Option<f64>,
        /// What is impossible about the pose.
        reason: Unreachable,
    },
}

/// Why a pose that puts every wheel on the terrain is not one the rover can be in.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Unreachable {
    /// The rover would be upside down (its up axis turned past the horizontal).
    #[error("the rover would be upside down (its up axis {tilt:.3} rad from the vertical)")]
    UpsideDown {
        /// The angle between the root's up axis and the world's, rad.
        tilt: f64,
    },
    /// A wheel's centre would be inside the terrain (behind a step's face, under its top).
    #[error(
        "the wheel of contact `{contact}` would be inside the terrain ({depth:.4} m under its surface)"
    )]
    WheelInside {
        /// The wheel's contact joint.
        contact: String,
        /// How far its centre is under the surface, m.
        depth: f64,
    },
    /// A wheel's rim would pass through the terrain away from its contact: a tilted wheel
    /// against the side wall of a one-sided feature, which the contact in the wheel's plane
    /// does not see.
    #[error(
        "the rim of the wheel of contact `{contact}` would pass {depth:.4} m into the terrain at ({x:.4}, {y:.4}): a contact with a feature's side wall is not modelled; place the rover clear of the feature's side"
    )]
    RimThrough {
        /// The wheel's contact joint.
        contact: String,
        /// How far the deepest rim point is under the surface, m.
        depth: f64,
        /// World x of that point, m.
        x: f64,
        /// World y of that point, m.
        y: f64,
    },
    /// A joint's angle would leave the range the model gives it (its end stops).
    #[error(
        "joint `{joint}` would need the angle {value:.4}, outside its range [{lo}, {hi}]: the suspension reaches its end stop"
    )]
    OutOfRange {
        /// The joint.
        joint: String,
        /// The angle the pose needs (rad, or m along a translation).
        value: f64,
        /// The range's lower end.
        lo: f64,
        /// The range's upper end.
        hi: f64,
    },
}

/// `at s = x: ` where the station is known.
fn at(station: Option<f64>) -> String {
    station.map_or_else(String::new, |x| format!("at s = {x}: "))
}

impl PlaceFailure {
    /// How to fix it.
    pub fn help(&self) -> &'static str {
        match self {
            PlaceFailure::Terrain {
                source: quasistatic_terrain::TerrainError::OffTerrain { .. },
                ..
            } => "sweep over the terrain's extent only, and use a height map wider than the rover",
            PlaceFailure::Terrain { .. } => {
                "check that the terrain's heights and the rover's state are finite and of the size of the rover"
            }
            PlaceFailure::Loops { .. } => {
                "check the model's joint angles and loop geometry at this pose"
            }
            PlaceFailure::PlanarHeading { .. } => "give a heading of 0 for a planar model",
            PlaceFailure::NoConvergence { .. } => {
                "try a nearby station, or sweep to it in small steps so that each placement starts from the last"
            }
            PlaceFailure::NoPosition => "give a path with at least one station on the terrain",
            PlaceFailure::Unreachable {
                reason: Unreachable::OutOfRange { .. },
                ..
            } => {
                "the suspension cannot bend this far: a lower obstacle, or a wider `range` in the model if the real joint allows it"
            }
            PlaceFailure::Unreachable { .. } => {
                "the rover cannot stand here: choose a station before or after the obstacle, or a lower one"
            }
        }
    }

    /// The same failure, located at station `x` (root x, m).
    pub fn at_station(self, x: f64) -> PlaceFailure {
        match self {
            PlaceFailure::Terrain {
                contact, source, ..
            } => PlaceFailure::Terrain {
                contact,
                station: Some(x),
                source,
            },
            PlaceFailure::Loops { source, .. } => PlaceFailure::Loops {
                station: Some(x),
                source,
            },
            PlaceFailure::Unreachable { reason, .. } => PlaceFailure::Unreachable {
                station: Some(x),
                reason,
            },
            other => other,
        }
    }
}
