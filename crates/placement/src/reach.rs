//! Whether a pose that puts every wheel on the terrain is one the rover can be in: its joints
//! within their ranges, upright, no wheel centre inside the terrain, no rim through it (a tilted wheel against the side
//! wall of a one-sided feature, which the contact in the wheel's plane does not see).

use crate::placed::{PlaceFailure, Placement, Unreachable, WheelPlacement};
use nalgebra::Vector3;
use quasistatic_model::Model;
use quasistatic_terrain::Terrain;

/// Checks that a placement that puts every wheel on the terrain is a pose the rover can be
/// in: upright (its up axis above the horizontal) and no wheel centre inside the terrain (a
/// wheel can touch a face or an edge from outside only). Newton's method finds any pose
/// whose wheels touch, including the rover turned over onto the top of a wall or wheels
/// through a step's face; those are not placements.
pub(crate) fn reachable(
    model: &Model,
    terrain: &Terrain,
    placement: &Placement,
) -> Result<(), PlaceFailure> {
    let unreachable = |reason| PlaceFailure::Unreachable {
        station: None,
        reason,
    };
    // The joints' end stops, where the model gives them.
    for j in model.joints() {
        let (Some((lo, hi)), [c]) = (j.range, j.coordinates.as_slice()) else {
            continue;
        };
        let value = model.value_at(c.value, &placement.state);
        let slack = 1e-9 * (1.0 + lo.abs().max(hi.abs()));
        if !(value >= lo - slack && value <= hi + slack) {
            return Err(unreachable(Unreachable::OutOfRange {
                joint: j.name.clone(),
                value,
                lo,
                hi,
            }));
        }
    }
    let up = placement.rotation * Vector3::z();
    if !(up.z > 0.0) {
        return Err(unreachable(Unreachable::UpsideDown {
            tilt: up.z.clamp(-1.0, 1.0).acos(),
        }));
    }
    for w in &placement.wheels {
        let Ok(surface) = terrain.height(w.centre.x, w.centre.y) else {
            continue;
        };
        // A centre on a vertical face is not inside: the surface there is the lower side's
        // height or the upper's, by rounding; only a clear depth counts.
        let depth = surface - w.centre.z;
        if depth > 1e-6 {
            return Err(unreachable(Unreachable::WheelInside {
                contact: w.contact.clone(),
                depth,
            }));
        }
    }
    for w in &placement.wheels {
        if let Some((depth, x, y)) = rim_through(terrain, w) {
            return Err(unreachable(Unreachable::RimThrough {
                contact: w.contact.clone(),
                depth,
                x,
                y,
            }));
        }
    }
    Ok(())
}

/// Points sampled on a wheel's rim to find it passing through the terrain.
const RIM_SAMPLES: usize = 96;

/// The cosines and sines of the rim samples' angles, computed once: at every placement of a
/// traversal they were 4% of its instructions.
fn rim_angles() -> &'static [(f64, f64); RIM_SAMPLES] {
    static ANGLES: std::sync::OnceLock<[(f64, f64); RIM_SAMPLES]> = std::sync::OnceLock::new();
    ANGLES.get_or_init(|| {
        std::array::from_fn(|k| {
            let a = std::f64::consts::TAU * k as f64 / RIM_SAMPLES as f64;
            (a.cos(), a.sin())
        })
    })
}

/// The deepest point of `w`'s rim under the terrain, with its world x and y, where it is
/// deeper than a thousandth of the radius (rounding and the contact's own tolerance stay far
/// below; a rim through a side wall is centimetres deep).
fn rim_through(terrain: &Terrain, w: &WheelPlacement) -> Option<(f64, f64, f64)> {
    let axle = w.axle;
    // Two unit vectors spanning the wheel's plane.
    let helper = if axle.z.abs() < 0.9 {
        Vector3::z()
    } else {
        Vector3::x()
    };
    let u = axle.cross(&helper).normalize();
    let v = axle.cross(&u);
    let mut deepest: Option<(f64, f64, f64)> = None;
    for &(cos, sin) in rim_angles() {
        let p = w.centre + w.radius * (cos * u + sin * v);
        let Ok(surface) = terrain.height(p.x, p.y) else {
            continue;
        };
        let tolerance = 1e-3 * w.radius;
        if surface - p.z <= tolerance {
            continue;
        }
        // A point on a vertical face (a wheel touching it, the rim sampled at the contact)
        // sees the top or the foot by rounding: it is inside only if it is under the surface
        // on every side.
        let d = tolerance;
        let around = [(d, 0.0), (-d, 0.0), (0.0, d), (0.0, -d)]
            .iter()
            .filter_map(|(dx, dy)| terrain.height(p.x + dx, p.y + dy).ok())
            .fold(surface, f64::min);
        let depth = around - p.z;
        if depth > tolerance && deepest.is_none_or(|(deep, _, _)| depth > deep) {
            deepest = Some((depth, p.x, p.y));
        }
    }
    deepest
}
