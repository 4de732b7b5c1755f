//! The validated ground surfaces: a plane, an extruded polyline, a sine bump and a height grid,
//! with their heights and extents.

use crate::blocks::{Blocks, merge_narrow};
use crate::error::TerrainError;

/// The lateral range `[min, max]` of an analytic feature; infinite ends when unbounded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct YRange {
    /// Lowest y, m (`-inf` when unbounded).
    pub min: f64,
    /// Highest y, m (`+inf` when unbounded).
    pub max: f64,
}

impl YRange {
    /// The whole y axis.
    pub const ALL: YRange = YRange {
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
    };

    /// Whether y lies in the closed range.
    pub fn contains(&self, y: f64) -> bool {
        self.min <= y && y <= self.max
    }

    /// Whether the range is the whole y axis.
    pub fn is_all(&self) -> bool {
        *self == YRange::ALL
    }
}

/// A polyline of (x, z) vertices with x non-decreasing, extruded along y. Equal consecutive
/// x make a vertical face; the height at a face is the value after it (right-continuous).
/// Unless `bounded`, the first and last heights continue to infinity. Vertices closer in x
/// than [`MERGE_WIDTH`](crate::blocks::MERGE_WIDTH) are merged into a vertical face, and the
/// segments carry a tree of height ranges for the contact queries ([`Blocks`]).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Polyline {
    /// x of the vertices, non-decreasing, at least one.
    pub xs: Vec<f64>,
    /// z of the vertices.
    pub zs: Vec<f64>,
    /// Defined only on `[xs[0], xs[last]]` (a profile) rather than extended.
    pub bounded: bool,
    /// Lowest z.
    pub z_min: f64,
    /// Highest z.
    pub z_max: f64,
    /// Height ranges over runs of segments.
    pub blocks: Blocks,
}

impl Polyline {
    /// A polyline from its vertices (at least one, x non-decreasing: checked by the caller),
    /// with runs narrower than [`MERGE_WIDTH`](crate::blocks::MERGE_WIDTH) merged.
    pub fn new(points: Vec<[f64; 2]>, bounded: bool) -> Polyline {
        let points = merge_narrow(points, bounded);
        let xs: Vec<f64> = points.iter().map(|p| p[0]).collect();
        let zs: Vec<f64> = points.iter().map(|p| p[1]).collect();
        let z_min = zs.iter().copied().fold(f64::INFINITY, f64::min);
        let z_max = zs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Polyline {
            blocks: Blocks::new(&zs),
            xs,
            zs,
            bounded,
            z_min,
            z_max,
        }
    }

    /// First x of the definition domain.
    pub fn x_first(&self) -> f64 {
        self.xs[0]
    }

    /// Last x of the definition domain.
    pub fn x_last(&self) -> f64 {
        self.xs[self.xs.len() - 1]
    }

    /// Height at x, continuing the end heights outside the vertices (the caller checks the
    /// domain of a bounded polyline).
    pub fn height(&self, x: f64) -> f64 {
        // The last vertex with xs <= x: the height after a face at x.
        let k = self.xs.partition_point(|&s| s <= x);
        if k == 0 {
            return self.zs[0];
        }
        if k == self.xs.len() {
            return self.zs[k - 1];
        }
        self.interpolate(k - 1, x)
    }

    /// Height at x on the segment from vertex `i` to `i + 1` (`xs[i] < xs[i + 1]`).
    pub fn interpolate(&self, i: usize, x: f64) -> f64 {
        let (x0, x1) = (self.xs[i], self.xs[i + 1]);
        let (z0, z1) = (self.zs[i], self.zs[i + 1]);
        let t = (x - x0) / (x1 - x0);
        z0 + t * (z1 - z0)
    }
}

/// One bump `amplitude (1 - cos(2 pi (x - at) / length)) / 2` on `[at, at + length]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SineBump {
    /// Start, m.
    pub at: f64,
    /// Length, m (positive).
    pub length: f64,
    /// Height of the top, m.
    pub amplitude: f64,
}

impl SineBump {
    /// Height and slope at x.
    pub fn eval(&self, x: f64) -> (f64, f64) {
        let t = (x - self.at) / self.length;
        if !(0.0..=1.0).contains(&t) {
            return (0.0, 0.0);
        }
        let (sin, cos) = (std::f64::consts::TAU * t).sin_cos();
        let h = 0.5 * self.amplitude * (1.0 - cos);
        let slope = 0.5 * self.amplitude * sin * std::f64::consts::TAU / self.length;
        (h, slope)
    }
}

/// A grid of heights, bilinear in each cell; row j is y = y0 + j dy, column i is
/// x = x0 + i dx.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Grid {
    /// x of column 0, m.
    pub x0: f64,
    /// y of row 0, m.
    pub y0: f64,
    /// Column spacing, m.
    pub dx: f64,
    /// Row spacing, m.
    pub dy: f64,
    /// Number of columns (at least 2).
    pub nx: usize,
    /// Number of rows (at least 2).
    pub ny: usize,
    /// Heights, row-major: `heights[j * nx + i]`.
    pub heights: Vec<f64>,
    /// Lowest height.
    pub z_min: f64,
    /// Highest height.
    pub z_max: f64,
}

impl Grid {
    /// Last x of the grid.
    pub fn x_last(&self) -> f64 {
        self.x0 + (self.nx - 1) as f64 * self.dx
    }

    /// Last y of the grid.
    pub fn y_last(&self) -> f64 {
        self.y0 + (self.ny - 1) as f64 * self.dy
    }

    /// Whether (x, y) lies in the grid, with a margin of a billionth of a cell for rounding.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        let (mx, my) = (1e-9 * self.dx, 1e-9 * self.dy);
        x >= self.x0 - mx && x <= self.x_last() + mx && y >= self.y0 - my && y <= self.y_last() + my
    }

    /// Height and its x and y slopes at (x, y), bilinear; points outside are clamped to the
    /// grid (the caller checks the domain).
    pub fn eval(&self, x: f64, y: f64) -> (f64, f64, f64) {
        let (i, tx) = cell(x, self.x0, self.dx, self.nx);
        let (j, ty) = cell(y, self.y0, self.dy, self.ny);
        let at = |i: usize, j: usize| self.heights[j * self.nx + i];
        let (h00, h10, h01, h11) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
        let lower = h00 + tx * (h10 - h00);
        let upper = h01 + tx * (h11 - h01);
        let h = lower + ty * (upper - lower);
        let hx = ((1.0 - ty) * (h10 - h00) + ty * (h11 - h01)) / self.dx;
        let hy = (upper - lower) / self.dy;
        (h, hx, hy)
    }

    /// The grid's extent, for errors.
    pub fn extent(&self) -> String {
        format!(
            "x in [{}, {}] m and y in [{}, {}] m",
            self.x0,
            self.x_last(),
            self.y0,
            self.y_last()
        )
    }
}

/// The cell index and the fraction within it along one axis, clamped to the grid.
fn cell(x: f64, origin: f64, spacing: f64, n: usize) -> (usize, f64) {
    let s = ((x - origin) / spacing).clamp(0.0, (n - 1) as f64);
    // Truncation is the floor of a non-negative number, and cheaper than `floor`.
    let i = (s as usize).min(n - 2);
    (i, s - i as f64)
}

/// A validated ground surface.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Shape {
    /// Level ground z = height everywhere.
    Plane {
        /// Height, m.
        height: f64,
    },
    /// A polyline in x extruded along y: flat ground with a lateral range, a step, a ramp,
    /// stairs or a profile; z = 0 outside the lateral range.
    Extruded {
        /// The polyline.
        line: Polyline,
        /// Lateral range of the feature.
        y: YRange,
    },
    /// A sine bump in x extruded along y; z = 0 outside the lateral range.
    Sine {
        /// The bump.
        bump: SineBump,
        /// Lateral range of the feature.
        y: YRange,
    },
    /// A height map.
    Grid(Grid),
}

impl Shape {
    /// Height at (x, y), or an off-terrain error outside a profile or a height map.
    pub fn height(&self, x: f64, y: f64) -> Result<f64, TerrainError> {
        if !x.is_finite() || !y.is_finite() {
            return Err(TerrainError::invalid(
                format!("cannot evaluate the terrain at (x = {x}, y = {y})"),
                "give finite coordinates",
            ));
        }
        match self {
            Shape::Plane { height } => Ok(*height),
            Shape::Extruded { line, y: range } => {
                if line.bounded && (x < line.x_first() || x > line.x_last()) {
                    return Err(self.off(x, y));
                }
                Ok(if range.contains(y) {
                    line.height(x)
                } else {
                    0.0
                })
            }
            Shape::Sine { bump, y: range } => Ok(if range.contains(y) {
                bump.eval(x).0
            } else {
                0.0
            }),
            Shape::Grid(grid) => {
                if !grid.contains(x, y) {
                    return Err(self.off(x, y));
                }
                Ok(grid.eval(x, y).0)
            }
        }
    }

    /// An off-terrain error for the point (x, y).
    pub fn off(&self, x: f64, y: f64) -> TerrainError {
        let extent = match self {
            Shape::Extruded { line, .. } if line.bounded => {
                format!("x in [{}, {}] m", line.x_first(), line.x_last())
            }
            Shape::Grid(grid) => grid.extent(),
            _ => "all x and y".into(),
        };
        TerrainError::OffTerrain { x, y, extent }
    }

    /// `[[x_min, x_max], [y_min, y_max], [z_min, z_max]]`: the domain (infinite where
    /// unbounded) and the range of heights.
    pub fn bounds(&self) -> [[f64; 2]; 3] {
        const ALL: [f64; 2] = [f64::NEG_INFINITY, f64::INFINITY];
        let ranged = |lo: f64, hi: f64, y: &YRange| {
            if y.is_all() {
                [lo, hi]
            } else {
                [lo.min(0.0), hi.max(0.0)]
            }
        };
        match self {
            Shape::Plane { height } => [ALL, ALL, [*height, *height]],
            Shape::Extruded { line, y } => {
                let x = if line.bounded {
                    [line.x_first(), line.x_last()]
                } else {
                    ALL
                };
                [x, ALL, ranged(line.z_min, line.z_max, y)]
            }
            Shape::Sine { bump, .. } => {
                let a = bump.amplitude;
                [ALL, ALL, [a.min(0.0), a.max(0.0)]]
            }
            Shape::Grid(g) => [[g.x0, g.x_last()], [g.y0, g.y_last()], [g.z_min, g.z_max]],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polyline_heights_are_right_continuous_at_faces() {
        let step = Polyline::new(vec![[1.0, 0.0], [1.0, 0.2], [2.0, 0.2], [3.0, 0.0]], false);
        assert_eq!(step.height(0.0), 0.0);
        assert_eq!(step.height(1.0 - 1e-12), 0.0);
        assert_eq!(step.height(1.0), 0.2);
        assert!((step.height(2.5) - 0.1).abs() < 1e-15);
        assert_eq!(step.height(9.0), 0.0);
    }

    #[test]
    fn sine_bump_is_smooth_and_peaks_in_the_middle() {
        let b = SineBump {
            at: 1.0,
            length: 0.4,
            amplitude: 0.05,
        };
        assert_eq!(b.eval(0.9), (0.0, 0.0));
        let (h, s) = b.eval(1.2);
        assert!((h - 0.05).abs() < 1e-15 && s.abs() < 1e-12);
        let (h0, s0) = b.eval(1.0);
        assert!(h0.abs() < 1e-15 && s0.abs() < 1e-12);
    }

    #[test]
    fn grid_is_bilinear_and_exact_at_nodes() {
        // z = 1 + 2x + 3y + 4xy on a 3 x 2 grid reproduces the function exactly.
        let f = |x: f64, y: f64| 1.0 + 2.0 * x + 3.0 * y + 4.0 * x * y;
        let (dx, dy) = (0.5, 0.25);
        let mut heights = Vec::new();
        for j in 0..2 {
            for i in 0..3 {
                heights.push(f(i as f64 * dx, j as f64 * dy));
            }
        }
        let g = Grid {
            x0: 0.0,
            y0: 0.0,
            dx,
            dy,
            nx: 3,
            ny: 2,
            heights,
            z_min: 0.0,
            z_max: 0.0,
        };
        let (x, y) = (0.3, 0.1);
        let (h, hx, hy) = g.eval(x, y);
        assert!((h - f(x, y)).abs() < 1e-14);
        assert!((hx - (2.0 + 4.0 * y)).abs() < 1e-12);
        assert!((hy - (3.0 + 4.0 * x)).abs() < 1e-12);
        assert!((g.eval(1.0, 0.25).0 - f(1.0, 0.25)).abs() < 1e-14);
        assert!(g.contains(1.0, 0.25) && !g.contains(1.01, 0.0));
    }
}
