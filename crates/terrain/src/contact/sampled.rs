//! Contact with the smooth kinds (a sine bump, a height map) by sampling the section along u
//! and refining each local minimum of the distance by Brent's method.
//!
//! For a given u the section's v solves `c_z + v e_z = h(c_xy + u f_xy + v e_xy)`: explicit
//! for a vertical plane (`e_xy = 0`), otherwise found by Newton's method safeguarded by
//! bisection inside the bracket that the terrain's height range gives, which always converges
//! (to the jump of a discontinuous height). The section must be a curve over u: where the
//! terrain slopes across the plane more steeply than the plane is tilted, the contact is
//! refused.
//!
//! A bump with a lateral range is handled as the polylines are: the section of the bump (as
//! if it were everywhere) counts where the plane is over the range, and the section of the
//! z = 0 ground (a line, exact) elsewhere; the side faces are left out.

use super::{Candidate, Collector, Frame, WheelContact, dot, tangent_gradient};
use crate::error::TerrainError;
use crate::shape::{Grid, Shape, SineBump, YRange};

/// Brent's minimisation stops when the minimum is known to within this fraction of |u| plus
/// `BRENT_ABSOLUTE`, m.
const BRENT_RELATIVE: f64 = 1e-8;

/// See [`BRENT_RELATIVE`], m.
const BRENT_ABSOLUTE: f64 = 1e-10;

/// Fewest and most samples of the window.
const SAMPLES: (usize, usize) = (16, 512);

/// Iterations of the safeguarded Newton solve before giving up (bisection alone halves the
/// bracket each time, so this is never reached for a bracket of sane size).
const MAX_ITERATIONS: usize = 200;

/// A smooth terrain surface.
pub(crate) enum Surface<'a> {
    /// A sine bump along x with its lateral range.
    Sine(&'a SineBump, YRange),
    /// A height map, with its shape for off-terrain errors.
    Grid(&'a Grid, &'a Shape),
}

impl Surface<'_> {
    /// Height and slopes at (x, y), of the bump as if it were everywhere; a height map is
    /// clamped to its grid.
    fn eval(&self, x: f64, y: f64) -> (f64, f64, f64) {
        match self {
            Surface::Sine(bump, _) => {
                let (h, slope) = bump.eval(x);
                (h, slope, 0.0)
            }
            Surface::Grid(grid, _) => grid.eval(x, y),
        }
    }

    /// The lateral range of a bump that has one.
    fn range(&self) -> Option<YRange> {
        match self {
            Surface::Sine(_, range) if !range.is_all() => Some(*range),
            _ => None,
        }
    }

    /// Whether the centre c is inside the ground.
    fn inside(&self, c: &[f64; 3], section: &Section) -> Result<bool, TerrainError> {
        match self {
            Surface::Sine(bump, range) => {
                let h = if range.contains(c[1]) {
                    bump.eval(c[0]).0
                } else {
                    0.0
                };
                Ok(c[2] < h)
            }
            Surface::Grid(grid, _) if grid.contains(c[0], c[1]) => {
                Ok(c[2] < grid.eval(c[0], c[1]).0)
            }
            // A tilted plane's centre may lie beyond the grid while the section is on it: the
            // section above the centre says it is inside.
            Surface::Grid(..) => Ok(section.v(0.0, 0.0)? > 0.0),
        }
    }

    /// The lowest and highest heights.
    fn z_range(&self) -> (f64, f64) {
        match self {
            Surface::Sine(bump, _) => (bump.amplitude.min(0.0), bump.amplitude.max(0.0)),
            Surface::Grid(grid, _) => (grid.z_min, grid.z_max),
        }
    }

    /// An off-terrain error for a point outside a height map.
    fn check(&self, x: f64, y: f64) -> Result<(), TerrainError> {
        match self {
            Surface::Grid(grid, shape) if !grid.contains(x, y) => Err(shape.off(x, y)),
            _ => Ok(()),
        }
    }

    /// A direction along the surface at `point` that leaves the plane of axle a: along a grid
    /// line (see [`grid_tangent`]), or, where a lateral range cuts a bump's section, the edge
    /// of the bump's side (or of the ground beside it).
    fn tangent(&self, a: &[f64; 3], point: &[f64; 3]) -> [f64; 3] {
        if let Surface::Sine(bump, range) = self {
            let at_cut = (point[1] - range.min).abs() < 1e-9 || (point[1] - range.max).abs() < 1e-9;
            if at_cut {
                let (h, slope) = bump.eval(point[0]);
                let on_bump = (point[2] - h).abs() <= point[2].abs();
                return [1.0, 0.0, if on_bump { slope } else { 0.0 }];
            }
        }
        let (_, hx, hy) = self.eval(point[0], point[1]);
        grid_tangent(a, hx, hy)
    }

    /// The number of samples of a window of half-width w, even (so that u = 0 is one):
    /// 32 per bump length, 8 per grid cell.
    fn samples(&self, w: f64) -> usize {
        let per_metre = match self {
            Surface::Sine(bump, _) => 32.0 / bump.length,
            Surface::Grid(grid, _) => 8.0 / grid.dx.min(grid.dy),
        };
        let n = (2.0 * w * per_metre).ceil();
        let n = if n.is_finite() { n as usize } else { SAMPLES.1 };
        n.clamp(SAMPLES.0, SAMPLES.1).next_multiple_of(2)
    }
}

/// The section's v for each u.
struct Section<'a> {
    surface: &'a Surface<'a>,
    frame: &'a Frame,
    /// The plane is vertical: v is explicit.
    explicit: bool,
    /// v at the lowest and highest ground: the bracket of every solve.
    bracket: (f64, f64),
    /// The lateral range of a bump, outside which its section does not count.
    range: Option<YRange>,
}

impl Section<'_> {
    /// v of the section at u, starting Newton's method from `guess`.
    fn v(&self, u: f64, guess: f64) -> Result<f64, TerrainError> {
        let [cx, cy, cz] = self.frame.c;
        let [fx, fy, _] = self.frame.f;
        let [ex, ey, ez] = self.frame.e;
        let (bx, by) = (cx + u * fx, cy + u * fy);
        if self.explicit {
            self.surface.check(bx, by)?;
            return Ok((self.surface.eval(bx, by).0 - cz) / ez);
        }
        let (mut lo, mut hi) = self.bracket;
        let mut v = guess.clamp(lo, hi);
        let tolerance = 1e-14 * (1.0 + cz.abs());
        for _ in 0..MAX_ITERATIONS {
            let (x, y) = (bx + v * ex, by + v * ey);
            let (h, hx, hy) = self.surface.eval(x, y);
            let residual = cz + v * ez - h;
            let slope = ez - (hx * ex + hy * ey);
            if residual.abs() <= tolerance {
                self.surface.check(x, y)?;
                if !(slope > 0.0) {
                    return Err(self.too_tilted());
                }
                return Ok(v);
            }
            if residual < 0.0 {
                lo = v;
            } else {
                hi = v;
            }
            if hi - lo <= 1e-15 * (1.0 + v.abs()) {
                // A jump of the height (the side of a lateral range): the section's point is
                // at the jump.
                self.surface.check(x, y)?;
                return Ok(v);
            }
            let newton = v - residual / slope;
            if slope > 0.0 && newton > lo && newton < hi {
                // Newton's method converges quadratically here: a step this small leaves an
                // error far below it, so the step is taken without evaluating again.
                if (newton - v).abs() <= 1e-12 * (1.0 + v.abs()) {
                    self.surface.check(bx + newton * ex, by + newton * ey)?;
                    return Ok(newton);
                }
                v = newton;
            } else {
                v = 0.5 * (lo + hi);
            }
        }
        Err(TerrainError::contact(
            format!("the section of the terrain at u = {u} m did not converge"),
            "this is a bug: the bracketed solve should always converge",
        ))
    }

    /// The error for a plane tilted too far for the terrain's slope.
    fn too_tilted(&self) -> TerrainError {
        let tilt = self.frame.e[2].clamp(-1.0, 1.0).acos().to_degrees();
        TerrainError::contact(
            format!(
                "the wheel plane, tilted {tilt:.1} deg from vertical, meets the terrain where it slopes across the plane more steeply: the section is not a curve along the wheel"
            ),
            "reduce the wheel's tilt or smooth the terrain",
        )
    }

    /// The point of the section at u, starting from `guess`; at an infinite distance where a
    /// bump's lateral range leaves it out.
    fn at(&self, u: f64, guess: f64) -> Result<Candidate, TerrainError> {
        let v = self.v(u, guess)?;
        let mut candidate = Candidate::new(u, v);
        if let Some(range) = self.range {
            let y = self.frame.c[1] + u * self.frame.f[1] + v * self.frame.e[1];
            if !range.contains(y) {
                candidate.dist = f64::INFINITY;
            }
        }
        Ok(candidate)
    }

    /// The nearest point of the section for u in [a, b], starting from the sample `x` inside
    /// (no farther than the ends), by Brent's method: parabolic interpolation where the
    /// distance is smooth, golden-section steps where it is not (a kink of a height map), so
    /// it converges superlinearly at smooth minima and surely at kinks.
    ///
    /// Reference: R. P. Brent, *Algorithms for Minimization without Derivatives*, 1973, ch. 5.
    fn brent(&self, mut a: f64, mut b: f64, x: Candidate) -> Result<Candidate, TerrainError> {
        const GOLDEN: f64 = 0.381_966_011_250_105_1;
        let f = |c: &Candidate| {
            if c.dist.is_finite() {
                c.u * c.u + c.v * c.v
            } else {
                f64::INFINITY
            }
        };
        // x: the best point so far; w: the second best; v: the previous w.
        let (mut x, mut fx) = (x, f(&x));
        let (mut w, mut fw, mut v, mut fv) = (x.u, fx, x.u, fx);
        let (mut step, mut previous) = (0.0f64, 0.0f64);
        for _ in 0..MAX_ITERATIONS {
            let middle = 0.5 * (a + b);
            let tol = BRENT_RELATIVE * x.u.abs() + BRENT_ABSOLUTE;
            if (x.u - middle).abs() <= 2.0 * tol - 0.5 * (b - a) {
                break;
            }
            let mut golden = true;
            if previous.abs() > tol {
                // The parabola through x, w and v.
                let r = (x.u - w) * (fx - fv);
                let q = (x.u - v) * (fx - fw);
                let mut p = (x.u - v) * q - (x.u - w) * r;
                let mut q = 2.0 * (q - r);
                if q > 0.0 {
                    p = -p;
                }
                q = q.abs();
                let before = previous;
                previous = step;
                if p.abs() < (0.5 * q * before).abs() && p > q * (a - x.u) && p < q * (b - x.u) {
                    step = p / q;
                    let u = x.u + step;
                    if u - a < 2.0 * tol || b - u < 2.0 * tol {
                        step = tol.copysign(middle - x.u);
                    }
                    golden = false;
                }
            }
            if golden {
                previous = if x.u >= middle { a - x.u } else { b - x.u };
                step = GOLDEN * previous;
            }
            let u = if step.abs() >= tol {
                x.u + step
            } else {
                x.u + tol.copysign(step)
            };
            let c = self.at(u, x.v)?;
            let fu = f(&c);
            if fu <= fx {
                if u >= x.u {
                    a = x.u;
                } else {
                    b = x.u;
                }
                (v, fv, w, fw) = (w, fw, x.u, fx);
                (x, fx) = (c, fu);
            } else {
                if u < x.u {
                    a = u;
                } else {
                    b = u;
                }
                if fu <= fw || w == x.u {
                    (v, fv, w, fw) = (w, fw, u, fu);
                } else if fu <= fv || v == x.u || v == w {
                    (v, fv) = (u, fu);
                }
            }
        }
        Ok(x)
    }
}

/// The contact of a wheel with a smooth surface.
pub(super) fn contact(surface: &Surface, frame: &Frame) -> Result<WheelContact, TerrainError> {
    let [_, _, cz] = frame.c;
    let ez = frame.e[2];
    let (z_lo, z_hi) = surface.z_range();
    let section = Section {
        surface,
        frame,
        explicit: frame.e[0].abs() + frame.e[1].abs() < 1e-15,
        bracket: ((z_lo - cz) / ez, (z_hi - cz) / ez),
        range: surface.range(),
    };
    let w = frame.window();
    let n = surface.samples(w);
    let mut collector = Collector::new(frame.r);
    // Slide over the samples keeping the last two: the middle one of three is a local minimum
    // when it is below its left neighbour and not above its right one.
    let mut before: Option<Candidate> = None;
    let mut middle: Option<Candidate> = None;
    let mut guess = 0.5 * (section.bracket.0 + section.bracket.1);
    for k in 0..=n {
        let u = -w + 2.0 * w * k as f64 / n as f64;
        // Start from the line through the last two samples.
        if let (Some(b), Some(m)) = (before, middle) {
            guess = 2.0 * m.v - b.v;
        }
        let p = section.at(u, guess)?;
        guess = p.v;
        collector.consider(p);
        if let Some(m) = middle
            && m.dist.is_finite()
            && before.is_none_or(|b| m.dist < b.dist)
            && m.dist <= p.dist
        {
            refine(
                &section,
                &mut collector,
                before.map_or(m.u, |b| b.u),
                p.u,
                m,
            )?;
        }
        before = middle;
        middle = Some(p);
    }
    if let (Some(b), Some(m)) = (before, middle)
        && m.dist < b.dist
    {
        refine(&section, &mut collector, b.u, m.u, m)?;
    }
    if let Some(range) = section.range {
        ground_beside(&mut collector, frame, range);
    }
    let inside = surface.inside(&frame.c, &section)?;
    collector.finish(frame, inside, |normal, point, _| {
        let tangent = surface.tangent(&frame.a, point);
        tangent_gradient(normal, &frame.a, &tangent)
    })
}

/// The section of the z = 0 ground beside a bump's lateral range: the line v = -c_z / e_z,
/// where the plane is outside the range, within the window.
fn ground_beside(collector: &mut Collector, frame: &Frame, range: YRange) {
    let v = -frame.c[2] / frame.e[2];
    let w = frame.window();
    // y along the line: y0 + u dy.
    let (y0, dy) = (frame.c[1] + v * frame.e[1], frame.f[1]);
    let interval = |y_lo: f64, y_hi: f64| -> (f64, f64) {
        if dy == 0.0 {
            return if y_lo <= y0 && y0 <= y_hi {
                (-w, w)
            } else {
                (w, -w)
            };
        }
        let (t1, t2) = ((y_lo - y0) / dy, (y_hi - y0) / dy);
        (t1.min(t2).max(-w), t1.max(t2).min(w))
    };
    for (lo, hi) in [
        interval(f64::NEG_INFINITY, range.min),
        interval(range.max, f64::INFINITY),
    ] {
        if lo <= hi {
            let candidate = Candidate::new(0.0f64.clamp(lo, hi), v);
            collector.consider(candidate);
            collector.local_min(candidate, frame);
        }
    }
}

/// Refines the sampled minimum `sample` on [a, b] and records it.
fn refine(
    section: &Section,
    collector: &mut Collector,
    a: f64,
    b: f64,
    sample: Candidate,
) -> Result<(), TerrainError> {
    let refined = section.brent(a, b, sample)?;
    let best = if refined.dist <= sample.dist {
        refined
    } else {
        sample
    };
    collector.consider(best);
    collector.local_min(best, section.frame);
    Ok(())
}

/// The tangent of a surface of slopes (hx, hy) along a grid line, `(0, 1, hy)` or
/// `(1, 0, hx)`, whichever leaves the plane of axle a more steeply: at a kink of a height map
/// on a grid line that tangent is common to both cells, so the gradient is right there too;
/// for a bump extruded along y it is y itself.
fn grid_tangent(a: &[f64; 3], hx: f64, hy: f64) -> [f64; 3] {
    let along_y = [0.0, 1.0, hy];
    let along_x = [1.0, 0.0, hx];
    let out = |t: &[f64; 3]| dot(a, t).abs() / dot(t, t).sqrt();
    if out(&along_y) >= out(&along_x) {
        along_y
    } else {
        along_x
    }
}
