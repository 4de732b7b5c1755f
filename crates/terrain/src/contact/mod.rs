//! Wheel-terrain contact: the distance from a wheel's centre to the terrain's section in the
//! wheel plane, the contact point, angle and normal, the gradient of the gap, and the points
//! where the rim touches.
//!
//! The wheel is a disc of radius r through its centre c with normal a (the axle). Its plane
//! has the orthonormal basis f (forward: horizontal, `f = ±normalize(z × a)`, with
//! `f · forward >= 0`) and e (up: perpendicular to a and f, `e_z > 0`); plane coordinates
//! (u, v) place the point c + u f + v e. The terrain's section is the boundary of the solid
//! below `z = h(x, y)` cut by the plane: a curve that includes the vertical faces of steps,
//! stairs and profiles, so that it is continuous. Only the part of the section with
//! `|u| <= r + 2 TOUCH_TOLERANCE` (under the wheel) is considered.
//!
//! The piecewise-linear kinds (flat, step, ramp, stairs, profile) have a polygonal section,
//! whose distance to c is computed segment by segment in closed form (exact to rounding). The
//! sine bump and the height map are sampled along u and each local minimum of the distance is
//! refined by Brent's method (parabolic steps, golden-section steps at kinks) to about 1e-10
//! m in u, which puts the gap within about 1e-10 m at a kink and far closer at a smooth
//! minimum.

mod linear;
mod sampled;

use crate::error::TerrainError;
use crate::shape::Shape;
use crate::terrain::Terrain;

/// A wheel contact point is "touching" when its distance from the centre is within this of
/// the radius, m.
pub const TOUCH_TOLERANCE: f64 = 1e-9;

/// Two touching points closer than this in contact angle are one point, rad.
pub const TOUCH_SEPARATION: f64 = 1e-6;

/// The most touching points a [`WheelContact`] keeps (a wheel at the foot of a step touches
/// at two; more than four is a terrain finer than the wheel).
pub const MAX_TOUCHING: usize = 4;

/// A wheel for a contact query: a disc of `radius` about `centre` in the plane normal to
/// `axle`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wheel {
    /// Centre, world frame, m.
    pub centre: [f64; 3],
    /// Axle direction, world frame (any non-zero length; not within 1e-6 rad of vertical).
    pub axle: [f64; 3],
    /// Radius, m (positive).
    pub radius: f64,
    /// A direction the wheel's forward direction f should not point against (`f · forward >=
    /// 0`), usually the rover's heading; when perpendicular to f, f is chosen with
    /// `f_x >= 0`.
    pub forward: [f64; 3],
}

impl Wheel {
    /// A wheel heading along +x.
    pub fn new(centre: [f64; 3], axle: [f64; 3], radius: f64) -> Wheel {
        Wheel {
            centre,
            axle,
            radius,
            forward: [1.0, 0.0, 0.0],
        }
    }
}

/// A point where the rim touches the terrain, with its contact angle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TouchPoint {
    /// The point, world frame, m.
    pub point: [f64; 3],
    /// Contact angle, rad (as [`WheelContact::angle`]).
    pub angle: f64,
}

/// The contact of a wheel with the terrain's section in the wheel plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelContact {
    /// Signed distance from the centre to the section, minus the radius, m: 0 when the rim
    /// touches, positive above the terrain, minus the depth of penetration below it (the
    /// distance counts negative when the centre is inside the ground, so the gap is continuous).
    /// Only the section under the wheel (`|u| <= r + 2 TOUCH_TOLERANCE`) counts, so the gap is
    /// continuous in the centre wherever it is below `2 TOUCH_TOLERANCE` (the nearest point is
    /// then inside that window); higher up, an obstacle entering the window can make it drop.
    pub gap: f64,
    /// The nearest point of the section, world frame, m.
    pub point: [f64; 3],
    /// Unit in-plane direction from `point` to the centre (from the centre to `point` when the
    /// centre is inside the ground): the outward normal of the section.
    pub normal: [f64; 3],
    /// Contact angle: the angle of `point - centre` from the in-plane downward vertical `-e`
    /// towards `f`, rad: 0 under the centre on flat ground, positive ahead (pi/2 against a
    /// vertical face ahead at the centre's height), negative behind.
    pub angle: f64,
    /// d gap / d centre, world frame: `normal` plus the effect of the plane's moving along the
    /// axle. Exact for the plane and the kinds extruded along y (which then have no y
    /// component); for a height map it uses the surface's tangent along a grid line at the
    /// contact point, exact inside a cell and on a kink along a grid line, not at a node.
    pub gradient: [f64; 3],
    /// The wheel plane's forward direction f, world frame.
    pub forward: [f64; 3],
    /// The wheel plane's up direction e, world frame.
    pub up: [f64; 3],
    touching: [TouchPoint; MAX_TOUCHING],
    touching_len: usize,
    touching_found: usize,
}

impl WheelContact {
    /// The points where the rim touches the terrain: the local minima of the distance along
    /// the section whose distance is within [`TOUCH_TOLERANCE`] of the radius, at least
    /// [`TOUCH_SEPARATION`] apart in contact angle, from behind to ahead (by contact angle); at
    /// most [`MAX_TOUCHING`]. Empty when the wheel is clear of the ground or deeply in it. More than
    /// one means the wheel touches at several points at once (at the foot of a step).
    pub fn touching(&self) -> &[TouchPoint] {
        &self.touching[..self.touching_len]
    }

    /// How many touching points were found, which exceeds [`MAX_TOUCHING`] when some were
    /// dropped.
    pub fn touching_count(&self) -> usize {
        self.touching_found
    }
}

impl Terrain {
    /// The contact of a wheel with the terrain's section in the wheel plane (see the [module
    /// docs](crate::contact)).
    ///
    /// Cost: closed form for the piecewise-linear kinds (a binary search, then a few segments:
    /// well under a microsecond); about 60 height evaluations for a sine bump or a height map
    /// (a few microseconds). No allocation.
    ///
    /// # Errors
    /// [`TerrainError::Contact`] for a wheel input that is not finite, a zero or vertical axle,
    /// a non-positive radius, a wheel rolling along y on a terrain that varies along x, or a
    /// wheel plane tilted so far that the section is not a curve over u;
    /// [`TerrainError::OffTerrain`] when the section under the wheel leaves a profile or a
    /// height map.
    ///
    /// ```
    /// use quasistatic_terrain::{Terrain, Wheel};
    /// let flat = Terrain::flat();
    /// // 2 cm above the ground, the axle along y.
    /// let c = flat.contact(&Wheel::new([1.0, 0.0, 0.12], [0.0, 1.0, 0.0], 0.1))?;
    /// assert!((c.gap - 0.02).abs() < 1e-15 && c.angle == 0.0);
    /// assert_eq!(c.point, [1.0, 0.0, 0.0]);
    /// # Ok::<(), quasistatic_terrain::TerrainError>(())
    /// ```
    pub fn contact(&self, wheel: &Wheel) -> Result<WheelContact, TerrainError> {
        let frame = Frame::new(wheel)?;
        match &self.shape {
            Shape::Plane { height } => Ok(plane(*height, &frame)),
            Shape::Extruded { line, y } => linear::contact(&self.shape, line, *y, &frame),
            Shape::Sine { bump, y } => sampled::contact(&sampled::Surface::Sine(bump, *y), &frame),
            Shape::Grid(grid) => {
                sampled::contact(&sampled::Surface::Grid(grid, &self.shape), &frame)
            }
        }
    }
}

/// The wheel plane: centre, unit axle, forward and up directions, radius.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Frame {
    /// Centre.
    pub c: [f64; 3],
    /// Unit axle.
    pub a: [f64; 3],
    /// Forward, horizontal.
    pub f: [f64; 3],
    /// Up, `e_z > 0`.
    pub e: [f64; 3],
    /// Radius.
    pub r: f64,
}

impl Frame {
    /// The frame of a wheel, refusing non-finite input, a zero or vertical axle and a
    /// non-positive radius.
    fn new(w: &Wheel) -> Result<Frame, TerrainError> {
        let finite = |v: &[f64; 3]| v.iter().all(|x| x.is_finite());
        if !(finite(&w.centre) && finite(&w.axle) && finite(&w.forward) && w.radius.is_finite()) {
            return Err(TerrainError::contact(
                format!(
                    "the wheel (centre {:?}, axle {:?}, radius {}, forward {:?}) has a value that is not finite",
                    w.centre, w.axle, w.radius, w.forward
                ),
                "give finite numbers",
            ));
        }
        if !(w.radius > 0.0) {
            return Err(TerrainError::contact(
                format!("the wheel radius is {}, not positive", w.radius),
                "give the radius in metres",
            ));
        }
        let norm = dot(&w.axle, &w.axle).sqrt();
        if !(norm > 0.0) {
            return Err(TerrainError::contact(
                "the wheel axle is the zero vector",
                "give the axle direction",
            ));
        }
        let a = w.axle.map(|x| x / norm);
        let horizontal = (a[0] * a[0] + a[1] * a[1]).sqrt();
        if horizontal < 1e-6 {
            return Err(TerrainError::contact(
                format!(
                    "the wheel axle {:?} is vertical: the wheel lies flat",
                    w.axle
                ),
                "a wheel's axle must not be vertical",
            ));
        }
        let mut f = [-a[1] / horizontal, a[0] / horizontal, 0.0];
        let along = dot(&f, &w.forward);
        if along < 0.0 || (along == 0.0 && (f[0] < 0.0 || (f[0] == 0.0 && f[1] < 0.0))) {
            f = f.map(|x| -x);
        }
        let mut e = cross(&a, &f);
        if e[2] < 0.0 {
            e = e.map(|x| -x);
        }
        Ok(Frame {
            c: w.centre,
            a,
            f,
            e,
            r: w.radius,
        })
    }

    /// The world point at plane coordinates (u, v).
    pub fn world(&self, u: f64, v: f64) -> [f64; 3] {
        std::array::from_fn(|k| self.c[k] + u * self.f[k] + v * self.e[k])
    }

    /// The world direction of the in-plane vector (u, v).
    pub fn direction(&self, u: f64, v: f64) -> [f64; 3] {
        std::array::from_fn(|k| u * self.f[k] + v * self.e[k])
    }

    /// Half-width of the window of the section that is considered, in u: the radius plus
    /// twice the touching tolerance, so that a face at u = r is inside and a point at the
    /// window's edge is never mistaken for a touching point.
    pub fn window(&self) -> f64 {
        self.r + 2.0 * TOUCH_TOLERANCE
    }
}

/// A point of the section in plane coordinates, with its distance from the centre.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Candidate {
    /// Along f.
    pub u: f64,
    /// Along e.
    pub v: f64,
    /// Distance from the centre, `hypot(u, v)`.
    pub dist: f64,
    /// A direction along the terrain at the point that leaves the wheel plane, for the
    /// gradient: y for a terrain extruded along y, the edge where a lateral range cuts the
    /// section at a cut.
    pub edge: [f64; 3],
}

impl Candidate {
    /// A candidate at (u, v) on a terrain extruded along y.
    pub fn new(u: f64, v: f64) -> Candidate {
        Candidate {
            u,
            v,
            // Not `hypot`, which is several times slower; these are lengths of metres.
            dist: (u * u + v * v).sqrt(),
            edge: [0.0, 1.0, 0.0],
        }
    }

    /// Its contact angle.
    pub fn angle(&self) -> f64 {
        self.u.atan2(-self.v)
    }
}

/// The nearest section point and the touching local minima found so far.
#[derive(Debug, Clone)]
pub(crate) struct Collector {
    r: f64,
    best: Option<Candidate>,
    touching: [TouchPoint; MAX_TOUCHING],
    len: usize,
    found: usize,
    angles: [f64; MAX_TOUCHING],
}

impl Collector {
    /// An empty collector for a wheel of radius r.
    pub fn new(r: f64) -> Collector {
        Collector {
            r,
            best: None,
            touching: [TouchPoint::default(); MAX_TOUCHING],
            len: 0,
            found: 0,
            angles: [0.0; MAX_TOUCHING],
        }
    }

    /// A point of the section: kept if it is the nearest so far.
    pub fn consider(&mut self, c: Candidate) {
        if self.best.is_none_or(|b| c.dist < b.dist) {
            self.best = Some(c);
        }
    }

    /// The distance of the nearest point so far (infinite before the first).
    pub fn best_distance(&self) -> f64 {
        self.best.map_or(f64::INFINITY, |b| b.dist)
    }

    /// A local minimum of the distance along the section: a touching point if it is at the rim
    /// and not already found.
    pub fn local_min(&mut self, c: Candidate, frame: &Frame) {
        if (c.dist - self.r).abs() > TOUCH_TOLERANCE {
            return;
        }
        let angle = c.angle();
        if self.angles[..self.len.min(MAX_TOUCHING)]
            .iter()
            .any(|a| (a - angle).abs() <= TOUCH_SEPARATION)
        {
            return;
        }
        self.found += 1;
        if self.len < MAX_TOUCHING {
            self.touching[self.len] = TouchPoint {
                point: frame.world(c.u, c.v),
                angle,
            };
            self.angles[self.len] = angle;
            self.len += 1;
        }
    }

    /// The contact, given whether the centre is inside the ground and the gradient's rule
    /// (from the unit normal, the contact point's world position and the nearest candidate).
    pub fn finish(
        self,
        frame: &Frame,
        inside: bool,
        gradient: impl FnOnce(&[f64; 3], &[f64; 3], &Candidate) -> [f64; 3],
    ) -> Result<WheelContact, TerrainError> {
        let Some(best) = self.best else {
            return Err(TerrainError::contact(
                format!("no terrain lies under the wheel at {:?}", frame.c),
                "keep the wheel over the terrain",
            ));
        };
        let point = frame.world(best.u, best.v);
        let sign = if inside { -1.0 } else { 1.0 };
        let normal = if best.dist > 0.0 {
            frame.direction(-sign * best.u / best.dist, -sign * best.v / best.dist)
        } else {
            frame.e
        };
        let (mut touching, len, found) = if inside {
            ([TouchPoint::default(); MAX_TOUCHING], 0, 0)
        } else {
            (self.touching, self.len, self.found)
        };
        touching[..len].sort_by(|p, q| p.angle.total_cmp(&q.angle));
        Ok(WheelContact {
            gap: sign * best.dist - frame.r,
            gradient: gradient(&normal, &point, &best),
            point,
            normal,
            angle: best.angle(),
            forward: frame.f,
            up: frame.e,
            touching,
            touching_len: len,
            touching_found: found,
        })
    }
}

/// The contact with level ground z = height: the section is the line v = (height - c_z) / e_z,
/// nearest at u = 0, and the gap's gradient is (0, 0, 1 / e_z).
fn plane(height: f64, frame: &Frame) -> WheelContact {
    let v = (height - frame.c[2]) / frame.e[2];
    let candidate = Candidate::new(0.0, v);
    let point = frame.world(0.0, v);
    let gap = -v - frame.r;
    let mut touching = [TouchPoint::default(); MAX_TOUCHING];
    let len = if gap.abs() <= TOUCH_TOLERANCE {
        touching[0] = TouchPoint {
            point,
            angle: candidate.angle(),
        };
        1
    } else {
        0
    };
    WheelContact {
        gap,
        point,
        normal: frame.e,
        angle: candidate.angle(),
        gradient: [0.0, 0.0, 1.0 / frame.e[2]],
        forward: frame.f,
        up: frame.e,
        touching,
        touching_len: len,
        touching_found: len,
    }
}

/// The gradient of the gap at a contact where `tangent` is a direction along the terrain that
/// leaves the wheel plane: the in-plane normal n plus the multiple of the axle a that makes the
/// gradient orthogonal to the tangent, `n - (n.t) / (a.t) a`. Moving the centre along t moves
/// the plane's section along the terrain without changing the distance to first order (the
/// envelope theorem); for a terrain extruded along y, t = y and the gradient has no y
/// component. A tangent (nearly) in the plane falls back to y.
pub(crate) fn tangent_gradient(normal: &[f64; 3], a: &[f64; 3], tangent: &[f64; 3]) -> [f64; 3] {
    let along = dot(a, tangent);
    let (t, along) = if along.abs() > 1e-9 * dot(tangent, tangent).sqrt() {
        (*tangent, along)
    } else {
        ([0.0, 1.0, 0.0], a[1])
    };
    if along == 0.0 {
        return *normal;
    }
    let k = dot(normal, &t) / along;
    std::array::from_fn(|i| normal[i] - k * a[i])
}

/// Dot product.
pub(crate) fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Cross product.
pub(crate) fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
