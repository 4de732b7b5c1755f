//! Stability of a placed rover: the static stability margin (the horizontal distance from the
//! centre of mass's projection to the support polygon's edges) and Papadopoulos and Rey's
//! force-angle stability measure, and the load spread `N_max / N_min` of a solution.

use crate::Placement;
use crate::rover::Rover;
use nalgebra::Vector3;
use serde::Serialize;

/// Stability numbers of one position.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stability {
    /// Smallest horizontal distance from the centre of mass's projection to an edge of the
    /// support polygon (the convex hull of the loaded contact points seen from above), m;
    /// negative when the projection lies outside.
    pub static_margin: f64,
    /// Papadopoulos and Rey's force-angle measure (weight only), N m: per tipping axis (an
    /// edge of the support polygon) the angle between the weight and the vector from the
    /// centre of mass to the axis, both taken normal to the axis (the rotation left before
    /// the weight passes over the axis), times the lever of the weight about the axis and its
    /// magnitude; the smallest over the axes, negative when the rover tips.
    pub force_angle: f64,
    /// The centre of mass, world.
    pub centre_of_mass: Vec<f64>,
}

/// The convex hull of `p` in the horizontal plane, counter-clockwise seen from above
/// (Andrew's monotone chain; a handful of points).
fn hull(mut p: Vec<Vector3<f64>>) -> Vec<Vector3<f64>> {
    p.sort_by(|a, b| {
        (a.x, a.y)
            .partial_cmp(&(b.x, b.y))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let cross = |o: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>| {
        (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
    };
    let mut lower: Vec<Vector3<f64>> = Vec::new();
    for q in &p {
        while lower.len() >= 2
            && cross(&lower[lower.len() - 2], &lower[lower.len() - 1], q) <= 1e-12
        {
            lower.pop();
        }
        lower.push(*q);
    }
    let mut upper: Vec<Vector3<f64>> = Vec::new();
    for q in p.iter().rev() {
        while upper.len() >= 2
            && cross(&upper[upper.len() - 2], &upper[upper.len() - 1], q) <= 1e-12
        {
            upper.pop();
        }
        upper.push(*q);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// The stability of placement `p` (the lifted wheels do not support it). `None` with fewer
/// than two supporting wheels or no mass.
pub fn stability(rover: &Rover, p: &Placement) -> Option<Stability> {
    let eval = rover.evaluate(&p.state);
    let mass: f64 = rover.masses.iter().map(|(_, m)| m).sum();
    if !(mass > 0.0) {
        return None;
    }
    let t = p.translation();
    let mut com = Vector3::zeros();
    for ((_, m), c) in rover.masses.iter().zip(&eval.coms) {
        com += (p.rotation * c + t) * *m;
    }
    com /= mass;
    let weight = rover.gravity * mass;
    let support: Vec<Vector3<f64>> = p
        .wheels
        .iter()
        .filter(|w| !w.lifted)
        .map(|w| w.point)
        .collect();
    if support.len() < 2 {
        return None;
    }
    // The tipping axes: the edges of the support polygon (in a planar model, the support is a
    // segment along x and the axes are the lines through its ends along y).
    let edges: Vec<(Vector3<f64>, Vector3<f64>)> = if rover.planar {
        let lo = support
            .iter()
            .copied()
            .fold(support[0], |a, b| if b.x < a.x { b } else { a });
        let hi = support
            .iter()
            .copied()
            .fold(support[0], |a, b| if b.x > a.x { b } else { a });
        // Counter-clockwise seen from above: the rear axis runs along -y, the front along +y.
        vec![(lo, lo - Vector3::y()), (hi, hi + Vector3::y())]
    } else {
        let h = hull(support);
        if h.len() < 3 {
            return None;
        }
        (0..h.len()).map(|i| (h[i], h[(i + 1) % h.len()])).collect()
    };
    let mut margin = f64::INFINITY;
    let mut measure = f64::INFINITY;
    for (a, b) in edges {
        let axis = (b - a).normalize();
        // Horizontal distance of the projection to the edge line: positive on the inner
        // (left, counter-clockwise) side.
        let rel = com - a;
        let side = axis.x * rel.y - axis.y * rel.x;
        let horizontal = (axis.x * axis.x + axis.y * axis.y).sqrt().max(1e-300);
        margin = margin.min(side / horizontal);
        // Force-angle: both vectors normal to the axis; `l` runs from the centre of mass to
        // the axis, so that the angle to the weight is the rotation left before tipping.
        let normal = |v: Vector3<f64>| v - axis * axis.dot(&v);
        let l = normal(a - com);
        let f = normal(weight);
        if l.norm() < 1e-12 || f.norm() < 1e-12 {
            measure = measure.min(0.0);
            continue;
        }
        let theta = (f.normalize().dot(&l.normalize())).clamp(-1.0, 1.0).acos();
        // The lever of the weight about the axis: the part of l across the force's line.
        let d = l - f.normalize() * l.dot(&f.normalize());
        let sign = if side >= 0.0 { 1.0 } else { -1.0 };
        measure = measure.min(sign * theta * d.norm() * weight.norm());
    }
    Some(Stability {
        static_margin: margin,
        force_angle: measure,
        centre_of_mass: if rover.planar {
            vec![com.x, com.z]
        } else {
            vec![com.x, com.y, com.z]
        },
    })
}
