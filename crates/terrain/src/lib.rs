//! Terrains for quasistatic: ground surfaces `z = h(x, y)` and exact wheel-terrain contact.
//!
//! A [`Terrain`] is level ground, a step, a ramp, a sine bump, stairs, a polyline profile or a
//! height map, in the world frame (x forward along the path, y left, z up, metres). It comes
//! from a RON terrain file ([`Terrain::load_file`], format in [`schema`]), from a command-line
//! shorthand such as `step:at=0.5,height=0.1` ([`Terrain::parse_arg`], keys in [`shorthand`]),
//! or from code ([`Terrain::from_kind`]). Errors point at the file, line and column, or at the
//! key in the argument, with a hint ([`TerrainError`]).
//!
//! The key query is [`Terrain::contact`]: for a wheel (a disc in the plane normal to its axle)
//! it returns the gap between the rim and the terrain's section in the wheel plane, the
//! contact point, normal and angle, the gradient of the gap with respect to the centre, and
//! the points where the rim touches (two at the foot of a step). See [`contact`] for the
//! geometry and the accuracy.
//!
//! ```
//! use quasistatic_terrain::{Terrain, Wheel};
//! let step = Terrain::parse_arg("step:at=0.5,height=0.1", std::path::Path::new("."))?;
//! // A wheel of radius 0.2 m resting on the lower ground, touching the step's edge.
//! let r: f64 = 0.2;
//! let x = 0.5 - (r * r - (r - 0.1_f64).powi(2)).sqrt();
//! let contact = step.contact(&Wheel::new([x, 0.0, r], [0.0, 1.0, 0.0], r))?;
//! assert!(contact.gap.abs() < 1e-12);
//! assert_eq!(contact.touching().len(), 2); // the ground below and the edge ahead
//! let edge = contact.touching()[1];
//! assert!((edge.point[0] - 0.5).abs() < 1e-12 && (edge.point[2] - 0.1).abs() < 1e-12);
//! assert!((edge.angle - ((0.5 - x) / r).asin()).abs() < 1e-12);
//! # Ok::<(), quasistatic_terrain::TerrainError>(())
//! ```

mod blocks;
mod build;
pub mod contact;
pub mod error;
mod files;
pub mod schema;
mod shape;
pub mod shorthand;
mod surface;
mod terrain;

pub use contact::{
    MAX_TOUCHING, TOUCH_SEPARATION, TOUCH_TOLERANCE, TouchPoint, Wheel, WheelContact,
};
pub use error::{Location, TerrainError};
pub use schema::{KIND_NAMES, Pair, TerrainFile, TerrainKind};
pub use shorthand::SHORTHAND_KINDS;
pub use surface::Surface;
pub use terrain::{Bounds, Terrain};

/// Largest terrain or CSV file read, in bytes (64 MiB): a device or a multi-gigabyte file is
/// refused rather than read into memory.
pub const MAX_FILE_BYTES: u64 = 64 << 20;

/// Most cells of a height map (4,000,000, 32 MB of heights).
pub const MAX_GRID_CELLS: usize = 4_000_000;

/// Most points of a profile.
pub const MAX_PROFILE_POINTS: usize = 4_000_000;

/// Most steps of a flight of stairs.
pub const MAX_STAIRS: u64 = 10_000;

/// Largest magnitude of a terrain coordinate or height, m (a million kilometres): far past
/// any terrain, and far enough inside the range of `f64` that the placement's squares and
/// sums of coordinates stay finite (a step of 1e308 m placed a wheel at a height of NaN).
pub const MAX_COORDINATE: f64 = 1e9;
