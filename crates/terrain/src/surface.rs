//! A read-only view of a terrain's surface, for exporters that rebuild it as geometry (the
//! MJCF export of `quasistatic-placement`).

use crate::shape::Shape;
use crate::terrain::Terrain;

/// The surface of a [`Terrain`] in the terms its geometry is built from.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Surface<'a> {
    /// Level ground z = `height` everywhere.
    Plane {
        /// Height, m.
        height: f64,
    },
    /// A polyline of (x, z) vertices, x non-decreasing (equal x: a vertical face), extruded
    /// along y over `y` (`[-inf, inf]` when unbounded); z = 0 outside that range. Unless
    /// `bounded`, the first and last heights continue to infinity.
    Extruded {
        /// x of the vertices.
        xs: &'a [f64],
        /// z of the vertices.
        zs: &'a [f64],
        /// Defined only between the first and last vertex.
        bounded: bool,
        /// `[y_min, y_max]` of the feature.
        y: [f64; 2],
    },
    /// One bump `amplitude (1 - cos(2 pi (x - at) / length)) / 2` on `[at, at + length]`,
    /// extruded over `y`; z = 0 elsewhere.
    Sine {
        /// Start, m.
        at: f64,
        /// Length, m.
        length: f64,
        /// Height of the top, m.
        amplitude: f64,
        /// `[y_min, y_max]` of the feature.
        y: [f64; 2],
    },
    /// A grid of heights, bilinear in each cell: `heights[j * nx + i]` at
    /// `(x0 + i dx, y0 + j dy)`.
    Grid {
        /// x of column 0, m.
        x0: f64,
        /// y of row 0, m.
        y0: f64,
        /// Column spacing, m.
        dx: f64,
        /// Row spacing, m.
        dy: f64,
        /// Columns.
        nx: usize,
        /// Rows.
        ny: usize,
        /// Heights, row-major.
        heights: &'a [f64],
    },
}

impl Terrain {
    /// The surface, for rebuilding the terrain as geometry elsewhere.
    pub fn surface(&self) -> Surface<'_> {
        match &self.shape {
            Shape::Plane { height } => Surface::Plane { height: *height },
            Shape::Extruded { line, y } => Surface::Extruded {
                xs: &line.xs,
                zs: &line.zs,
                bounded: line.bounded,
                y: [y.min, y.max],
            },
            Shape::Sine { bump, y } => Surface::Sine {
                at: bump.at,
                length: bump.length,
                amplitude: bump.amplitude,
                y: [y.min, y.max],
            },
            Shape::Grid(g) => Surface::Grid {
                x0: g.x0,
                y0: g.y0,
                dx: g.dx,
                dy: g.dy,
                nx: g.nx,
                ny: g.ny,
                heights: &g.heights,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TerrainError;

    #[test]
    fn a_one_sided_step_is_an_extruded_polyline_with_its_lateral_range() -> Result<(), TerrainError>
    {
        let t = Terrain::parse_arg(
            "step:at=0.5,height=0.1,y_min=0,y_max=1",
            std::path::Path::new("."),
        )?;
        let Surface::Extruded { xs, zs, y, .. } = t.surface() else {
            return Err(TerrainError::invalid("a step is not extruded", ""));
        };
        assert_eq!(y, [0.0, 1.0]);
        assert_eq!(xs.last(), Some(&0.5));
        assert_eq!(zs.last(), Some(&0.1));
        Ok(())
    }
}
