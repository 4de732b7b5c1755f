//! Contact with the smooth kinds (a sine bump, a height map) by sampling the section along u
//! and refining each local minimum of the distance by golden-section search.
//!
//! For a given u the section's v solves `c_z + v e_z = h(c_xy + u f_xy + v e_xy)`: explicit
//! for a vertical plane (`e_xy = 0`), otherwise found by Newton's method safeguarded by
//! bisection inside the bracket that the terrain's height range gives, which always converges
//! (to the jump of a discontinuous height). The section must be a curve over u: where the
//! terrain slopes across the plane more steeply than the plane is tilted, the contact is
//! refused.

use super::{Candidate, Collector, Frame, WheelContact, dot, extruded_gradient};
use crate::error::TerrainError;
use crate::shape::{Grid, Shape, SineBump, YRange};

/// Golden-section search stops when the bracket is this narrow in u, m.
const GOLDEN_TOLERANCE: f64 = 1e-11;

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
    /// Height and slopes at (x, y); a height map is clamped to its grid.
    fn eval(&self, x: f64, y: f64) -> (f64, f64, f64) {
        match self {
            Surface::Sine(bump, range) => {
                if range.contains(y) {
                    let (h, slope) = bump.eval(x);
                    (h, slope, 0.0)
                } else {
                    (0.0, 0.0, 0.0)
                }
            }
            Surface::Grid(grid, _) => grid.eval(x, y),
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
            v = if slope > 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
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

    /// The point of the section at u, starting from `guess`.
    fn at(&self, u: f64, guess: f64) -> Result<Candidate, TerrainError> {
        Ok(Candidate::new(u, self.v(u, guess)?))
    }

    /// The nearest point of the section for u in [a, b], by golden-section search.
    fn golden(&self, mut a: f64, mut b: f64, guess: f64) -> Result<Candidate, TerrainError> {
        const INVERSE_PHI: f64 = 0.618_033_988_749_894_9;
        let mut p1 = self.at(b - INVERSE_PHI * (b - a), guess)?;
        let mut p2 = self.at(a + INVERSE_PHI * (b - a), p1.v)?;
        while b - a > GOLDEN_TOLERANCE {
            if p1.dist <= p2.dist {
                b = p2.u;
                p2 = p1;
                p1 = self.at(b - INVERSE_PHI * (b - a), p2.v)?;
            } else {
                a = p1.u;
                p1 = p2;
                p2 = self.at(a + INVERSE_PHI * (b - a), p1.v)?;
            }
        }
        Ok(if p1.dist <= p2.dist { p1 } else { p2 })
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
        let p = section.at(u, guess)?;
        guess = p.v;
        collector.consider(p);
        if let Some(m) = middle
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
    let inside = section.v(0.0, guess)? > 0.0;
    let a = frame.a;
    collector.finish(frame, inside, |normal, point| match surface {
        Surface::Sine(..) if a[1].abs() >= 1e-6 => extruded_gradient(normal, &a),
        _ => {
            let (_, hx, hy) = surface.eval(point[0], point[1]);
            surface_gradient(normal, &a, [-hx, -hy, 1.0])
        }
    })
}

/// Refines the sampled minimum `sample` on [a, b] and records it.
fn refine(
    section: &Section,
    collector: &mut Collector,
    a: f64,
    b: f64,
    sample: Candidate,
) -> Result<(), TerrainError> {
    let refined = section.golden(a, b, sample.v)?;
    let best = if refined.dist <= sample.dist {
        refined
    } else {
        sample
    };
    collector.consider(best);
    collector.local_min(best, section.frame);
    Ok(())
}

/// The gradient of the gap at a contact on a surface of (unnormalised) normal `surface`: the
/// in-plane normal n plus the multiple of the axle a that keeps the contact on the surface
/// when the plane moves, `n + (N.a)(n.N) / (1 - (N.a)^2) a` with N the unit surface normal.
fn surface_gradient(normal: &[f64; 3], a: &[f64; 3], surface: [f64; 3]) -> [f64; 3] {
    let length = dot(&surface, &surface).sqrt();
    let unit = surface.map(|x| x / length);
    let na = dot(&unit, a);
    let denominator = 1.0 - na * na;
    if !(denominator > 1e-12) {
        return *normal;
    }
    let k = na * dot(normal, &unit) / denominator;
    std::array::from_fn(|i| normal[i] + k * a[i])
}
