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
    let points = start
        .into_iter()
        .chain((k_lo..k_hi).map(|k| (line.xs[k], line.zs[k])))
        .chain(end);
    let mut previous: Option<Vertex> = None;
    for (s, z) in points {
        let vertex = to_plane(s, z);
        if let Some(p) = previous {
            walk.segment(p, vertex, keep);
        }
        previous = Some(vertex);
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
    use super::*;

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
