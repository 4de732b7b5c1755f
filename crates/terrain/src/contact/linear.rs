//! Exact contact with a polyline extruded along y (flat ground with a lateral range, a step, a
//! ramp, stairs, a profile).
//!
//! The wheel plane cuts the extruded surface along a polygon: each vertex (x_i, z_i) of the
//! polyline is a line parallel to y, which meets the plane at one point, and the section is
//! the polygon through these points (faces included, as segments between two points of equal
//! x). The distance from the centre to each segment is computed in closed form, so the result
//! is exact to rounding whatever the tilt of the plane. A lateral range clips the feature's
//! segments to the part of the plane over `[y_min, y_max]` and the z = 0 ground's section to
//! the rest (the side faces are left out: a discontinuity of the section).

use super::{Candidate, Collector, Frame, TOUCH_TOLERANCE, WheelContact, tangent_gradient};
use crate::blocks::{Node, Visitor};
use crate::error::TerrainError;
use crate::shape::{Polyline, Shape, YRange};

/// Smallest |f_x| of a wheel on a terrain that varies along x: below it the wheel rolls along
/// y and the section degenerates into lines parallel to the wheel's rolling direction.
const MIN_FORWARD_X: f64 = 1e-6;

/// A vertex of the section: plane coordinates, world y, and the polyline's (x, z).
#[derive(Debug, Clone, Copy)]
struct Vertex {
    u: f64,
    v: f64,
    y: f64,
    s: f64,
    z: f64,
}

/// Which part of a segment belongs to the section.
#[derive(Debug, Clone, Copy)]
enum Keep {
    /// All of it.
    All,
    /// Where the world y is in the range (the feature).
    Inside(YRange),
    /// Where the world y is outside the range (the z = 0 ground beside the feature).
    Outside(YRange),
}

/// The contact of a wheel with an extruded polyline; `shape` names the terrain in errors.
pub(super) fn contact(
    shape: &Shape,
    line: &Polyline,
    range: YRange,
    frame: &Frame,
) -> Result<WheelContact, TerrainError> {
    walk_section(shape, line, range, frame, true)
}

/// [`contact`], skipping the runs of segments too far from the wheel to matter when `prune`
/// (the tests compare it with the walk of every segment).
fn walk_section(
    shape: &Shape,
    line: &Polyline,
    range: YRange,
    frame: &Frame,
    prune: bool,
) -> Result<WheelContact, TerrainError> {
    let [cx, cy, cz] = frame.c;
    let [fx, fy, _] = frame.f;
    let [ex, ey, ez] = frame.e;
    if fx.abs() < MIN_FORWARD_X {
        return Err(TerrainError::contact(
            format!(
                "the wheel rolls along y (forward direction {:?}) over a terrain that varies along x",
                frame.f
            ),
            "turn the wheel towards the x axis",
        ));
    }
    // The range of x the section can span under the window: |u| <= the window plus a margin,
    // and v between the lowest and highest ground (a tilted plane moves x with v).
    let ranged = !range.is_all();
    let (z_lo, z_hi) = if ranged {
        (line.z_min.min(0.0), line.z_max.max(0.0))
    } else {
        (line.z_min, line.z_max)
    };
    let (ea, eb) = ((z_lo - cz) / ez * ex, (z_hi - cz) / ez * ex);
    let reach = (frame.r + 4.0 * TOUCH_TOLERANCE) * fx.abs();
    let s_lo = cx - reach + ea.min(eb);
    let s_hi = cx + reach + ea.max(eb);
    let to_plane = |s: f64, z: f64| {
        let v = (z - cz) / ez;
        let u = (s - cx - v * ex) / fx;
        Vertex {
            u,
            v,
            y: cy + u * fy + v * ey,
            s,
            z,
        }
    };

    let n = line.xs.len();
    if line.bounded {
        check_covered(shape, line, frame, (s_lo, s_hi), &to_plane)?;
    }
    // Vertices strictly inside (s_lo, s_hi), with the section's ends at s_lo and s_hi (the
    // ends of a bounded polyline instead, when the window reaches past them).
    let k_lo = line.xs.partition_point(|&s| s <= s_lo);
    let k_hi = line.xs.partition_point(|&s| s < s_hi);
    let start = match k_lo {
        0 if line.bounded => None,
        0 => Some((s_lo, line.zs[0])),
        _ => Some((s_lo, line.height(s_lo))),
    };
    let end = if k_hi == n {
        (!line.bounded).then(|| (s_hi, line.zs[n - 1]))
    } else if k_hi == 0 {
        Some((s_hi, line.zs[0]))
    } else {
        Some((s_hi, line.interpolate(k_hi - 1, s_hi)))
    };

    let mut walk = Walk::new(frame);
    let keep = if ranged {
        Keep::Inside(range)
    } else {
        Keep::All
    };
    let mut previous = start.map(|(s, z)| to_plane(s, z));
    if k_lo < k_hi {
        let vertex = |k: usize| to_plane(line.xs[k], line.zs[k]);
        if let Some(p) = previous {
            walk.segment(p, vertex(k_lo), keep);
        }
        let mut visitor = Interior {
            frame,
            keep,
            prune,
            walk: &mut walk,
            vertex,
            last: None,
        };
        line.blocks.visit(&line.xs, (k_lo, k_hi - 1), &mut visitor);
        previous = Some(vertex(k_hi - 1));
    }
    if let (Some(p), Some((s, z))) = (previous, end) {
        walk.segment(p, to_plane(s, z), keep);
    }
    walk.break_chain();
    if ranged {
        walk.segment(
            to_plane(s_lo, 0.0),
            to_plane(s_hi, 0.0),
            Keep::Outside(range),
        );
        walk.break_chain();
    }

    let ground = if range.contains(cy) {
        line.height(cx)
    } else {
        0.0
    };
    let a = frame.a;
    walk.collector
        .finish(frame, cz < ground, |normal, _, best| {
            tangent_gradient(normal, &a, &best.edge)
        })
}

/// The walk over the polyline's inner segments, in order, skipping the runs of segments that lie
/// too far from the centre to matter: farther than both the nearest point found so far and
/// the rim's touching band (with a margin of a touching tolerance for rounding), or wholly
/// outside the window. A skipped run cannot hold the nearest point nor a touching point, and
/// its vertices next to the walked segments are not touching, so breaking the chain there
/// changes no local minimum: the result is the same as walking every segment, and the cost is
/// that of the segments near the wheel plus a logarithm of the polyline's size (stairs of
/// 10,000 steps under one wheel had every step walked at every query).
struct Interior<'w, 'f, F> {
    frame: &'f Frame,
    keep: Keep,
    /// Whether to skip at all.
    prune: bool,
    walk: &'w mut Walk<'f>,
    vertex: F,
    /// The last vertex computed, with its index, for the next segment's start.
    last: Option<(usize, Vertex)>,
}

impl<F: Fn(usize) -> Vertex> Visitor for Interior<'_, '_, F> {
    fn skip(&mut self, node: &Node) -> bool {
        if !self.prune {
            return false;
        }
        let frame = self.frame;
        let [cx, _, cz] = frame.c;
        let (fx, ex, ez) = (frame.f[0], frame.e[0], frame.e[2]);
        // The node's box in plane coordinates, by interval arithmetic: v from z (e_z > 0),
        // then u from x and v.
        let v = [(node.z[0] - cz) / ez, (node.z[1] - cz) / ez];
        let shift = [v[0] * ex, v[1] * ex];
        let n = [
            node.x[0] - cx - shift[0].max(shift[1]),
            node.x[1] - cx - shift[0].min(shift[1]),
        ];
        let u = if fx > 0.0 {
            [n[0] / fx, n[1] / fx]
        } else {
            [n[1] / fx, n[0] / fx]
        };
        // The distance of an interval from 0.
        let off = |[lo, hi]: [f64; 2]| lo.max(0.0) + (-hi).max(0.0);
        let (du, dv) = (off(u), off(v));
        if du > frame.window() + TOUCH_TOLERANCE {
            return true;
        }
        let needed = self
            .walk
            .collector
            .best_distance()
            .max(frame.r + 2.0 * TOUCH_TOLERANCE);
        (du * du + dv * dv).sqrt() > needed * (1.0 + 1e-12) + TOUCH_TOLERANCE
    }

    fn segment(&mut self, k: usize) {
        let p = match self.last {
            Some((i, v)) if i == k => v,
            _ => (self.vertex)(k),
        };
        let q = (self.vertex)(k + 1);
        self.walk.segment(p, q, self.keep);
        self.last = Some((k + 1, q));
    }

    fn skipped(&mut self) {
        self.walk.break_chain();
    }
}

/// An off-terrain error unless the bounded polyline's section covers the window.
fn check_covered(
    shape: &Shape,
    line: &Polyline,
    frame: &Frame,
    (s_lo, s_hi): (f64, f64),
    to_plane: &impl Fn(f64, f64) -> Vertex,
) -> Result<(), TerrainError> {
    let n = line.xs.len();
    let sigma = frame.f[0].signum();
    let r = frame.r - TOUCH_TOLERANCE;
    let off = |side: f64| {
        let p = frame.world(side * frame.r, 0.0);
        Err(shape.off(p[0], p[1]))
    };
    if s_lo < line.xs[0] {
        let first = to_plane(line.xs[0], line.zs[0]);
        if sigma * first.u > -r {
            return off(-sigma);
        }
    }
    if s_hi > line.xs[n - 1] {
        let last = to_plane(line.xs[n - 1], line.zs[n - 1]);
        if sigma * last.u < r {
            return off(sigma);
        }
    }
    Ok(())
}

/// The walk along the section's segments in order: clips each to the window and the lateral
/// range, keeps the nearest point, and finds the local minima of the distance along the
/// section (a segment's interior nearest point, or a vertex nearest on both of its sides).
struct Walk<'a> {
    frame: &'a Frame,
    collector: Collector,
    /// The previous piece ended at its segment's end, so the next segment continues it.
    open: bool,
    /// The previous piece's nearest point, at its end: a local minimum if the next piece's
    /// nearest point is its start (or if the chain ends there).
    pending: Option<Candidate>,
    /// Half-width of the window in u.
    window: f64,
}

impl<'a> Walk<'a> {
    fn new(frame: &'a Frame) -> Walk<'a> {
        Walk {
            frame,
            collector: Collector::new(frame.r),
            open: false,
            pending: None,
            window: frame.window(),
        }
    }

    /// The segment from p to q, clipped.
    fn segment(&mut self, p: Vertex, q: Vertex, keep: Keep) {
        let (du, dv, dy) = (q.u - p.u, q.v - p.v, q.y - p.y);
        if du == 0.0 && dv == 0.0 {
            // A repeated vertex: transparent, the chain goes on.
            return;
        }
        let window = clip((0.0, 1.0), p.u, du, -self.window, self.window);
        let cut = |(a, b): (f64, f64)| clip(window, p.y, dy, a, b);
        match keep {
            Keep::All => self.piece(p, q, window, window),
            Keep::Inside(y) => self.piece(p, q, window, cut((y.min, y.max))),
            Keep::Outside(y) => {
                for range in [(f64::NEG_INFINITY, y.min), (y.max, f64::INFINITY)] {
                    self.break_chain();
                    self.piece(p, q, window, cut(range));
                }
            }
        }
    }

    /// The part `[lo, hi]` of the segment from p to q; `window` is the part inside the
    /// window alone, so that an end of `[lo, hi]` inside it is a cut by the lateral range.
    fn piece(&mut self, p: Vertex, q: Vertex, window: (f64, f64), (lo, hi): (f64, f64)) {
        if !(lo < hi) {
            // Empty, or a single point at the window's edge: the chain is cut here.
            self.break_chain();
            return;
        }
        let (du, dv) = (q.u - p.u, q.v - p.v);
        let t = (-(p.u * du + p.v * dv) / (du * du + dv * dv)).clamp(lo, hi);
        let mut candidate = Candidate::new(p.u + t * du, p.v + t * dv);
        if (t == lo && lo > window.0) || (t == hi && hi < window.1) {
            // At a cut, the section ends on the edge of the feature's side, along the
            // polyline's own direction.
            candidate.edge = [q.s - p.s, 0.0, q.z - p.z];
        }
        self.collector.consider(candidate);
        let joined = self.open && lo == 0.0;
        if joined {
            match self.pending.take() {
                Some(vertex) if t == lo => self.collector.local_min(vertex, self.frame),
                _ => {}
            }
        } else {
            self.flush();
        }
        if t > lo && t < hi {
            self.collector.local_min(candidate, self.frame);
        } else if t == hi && hi == 1.0 {
            self.pending = Some(candidate);
        } else if t == hi || !joined {
            self.collector.local_min(candidate, self.frame);
        }
        self.open = hi == 1.0;
    }

    /// Ends the current chain of connected pieces.
    fn break_chain(&mut self) {
        self.flush();
        self.open = false;
    }

    /// A pending vertex at the end of a chain is a local minimum.
    fn flush(&mut self) {
        if let Some(vertex) = self.pending.take() {
            self.collector.local_min(vertex, self.frame);
        }
    }
}

/// `[lo, hi]` narrowed to the parameters t with `w0 + t dw` in `[w_min, w_max]` (empty, with
/// lo > hi, when none); `dw = 0` keeps all or nothing.
fn clip((lo, hi): (f64, f64), w0: f64, dw: f64, w_min: f64, w_max: f64) -> (f64, f64) {
    if dw == 0.0 {
        return if w_min <= w0 && w0 <= w_max {
            (lo, hi)
        } else {
            (1.0, 0.0)
        };
    }
    let (t1, t2) = ((w_min - w0) / dw, (w_max - w0) / dw);
    (lo.max(t1.min(t2)), hi.min(t1.max(t2)))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::expect_used)]

    use super::*;
    use crate::contact::Wheel;
    use crate::{Pair, Terrain, TerrainKind};
    use std::path::Path;

    /// Pruning the walk never changes a contact: over stairs (fine, merged and coarse), a
    /// rough profile and one-sided features, for wheels near the surface at random heights,
    /// headings and tilts, the pruned walk gives exactly the contact of the walk of every
    /// segment.
    #[test]
    fn pruned_walks_give_the_contacts_of_the_full_walk() {
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut random = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut points = Vec::new();
        for i in 0..3000 {
            points.push([i as f64 * 1e-3, 0.02 * random()]);
        }
        let terrains = [
            Terrain::parse_arg("stairs:at=0.5,rise=0.1,run=0.3,count=300", Path::new(".")),
            Terrain::parse_arg(
                "stairs:at=0.5,rise=0.01,run=0.002,count=3000",
                Path::new("."),
            ),
            Terrain::parse_arg(
                "stairs:at=0.5,rise=0.1,run=1e-12,count=10000",
                Path::new("."),
            ),
            Terrain::parse_arg(
                "stairs:at=0.5,rise=-0.05,run=0.05,count=500,y_min=0,y_max=0.3",
                Path::new("."),
            ),
            Terrain::parse_arg(
                "step:at=0.5,height=0.1,y_min=-0.1,y_max=0.2",
                Path::new("."),
            ),
            Terrain::from_kind(
                &TerrainKind::Profile {
                    points: Some(points.iter().map(|p| Pair(*p)).collect()),
                    file: None,
                },
                Path::new("."),
            ),
        ];
        let mut compared = 0;
        for terrain in terrains {
            let terrain = terrain.expect("a valid terrain");
            let Shape::Extruded { line, y } = &terrain.shape else {
                panic!("{terrain} is extruded");
            };
            for _ in 0..400 {
                let r = 0.02 + 0.2 * random();
                let x = 0.3 + 2.4 * random();
                let wy = 0.4 * random() - 0.1;
                let ground = terrain.height(x, wy).unwrap_or(0.0);
                let z = ground + r * (0.5 + 1.5 * random());
                let heading: f64 = 0.6 * (random() - 0.5);
                let tilt: f64 = 0.4 * (random() - 0.5);
                let axle = [-heading.sin(), heading.cos() * tilt.cos(), tilt.sin()];
                let mut wheel = Wheel::new([x, wy, z], axle, r);
                wheel.forward = [heading.cos(), heading.sin(), 0.0];
                let frame = Frame::new(&wheel).expect("a valid wheel");
                let pruned = walk_section(&terrain.shape, line, *y, &frame, true);
                let full = walk_section(&terrain.shape, line, *y, &frame, false);
                match (pruned, full) {
                    (Ok(p), Ok(f)) => {
                        assert_eq!(p, f, "{terrain}, wheel {wheel:?}");
                        compared += 1;
                    }
                    (Err(_), Err(_)) => {}
                    (p, f) => panic!("{terrain}, wheel {wheel:?}: {p:?} against {f:?}"),
                }
            }
        }
        assert!(compared > 2000, "{compared} contacts compared");
    }

    #[test]
    fn clip_keeps_the_parameters_inside_the_bounds() {
        assert_eq!(clip((0.0, 1.0), 0.0, 2.0, 0.5, 1.0), (0.25, 0.5));
        assert_eq!(clip((0.0, 1.0), 1.0, -2.0, 0.5, 1.0), (0.0, 0.25));
        assert_eq!(clip((0.0, 1.0), 3.0, 0.0, 0.0, 1.0), (1.0, 0.0));
        assert_eq!(
            clip((0.0, 1.0), 0.0, 1.0, f64::NEG_INFINITY, 0.5),
            (0.0, 0.5)
        );
    }
}
