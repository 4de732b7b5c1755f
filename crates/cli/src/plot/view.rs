//! A side view (x-z) of the rover on the terrain at one position: parts as links between their
//! joints, wheels as circles, contact forces as arrows scaled by magnitude.

use super::{LABEL_SIZE, Picture, WIDTH, build_chart, draw_err, draw_paths, extent, text_style};
use plotters::coord::Shift;
use plotters::prelude::*;

/// What a side view shows (world x and z, metres).
#[derive(Debug, Clone, PartialEq)]
pub struct ViewSample {
    /// Title.
    pub title: String,
    /// Each part as the polyline through its joints.
    pub links: Vec<Vec<(f64, f64)>>,
    /// Wheels: centre and radius, and whether lifted.
    pub wheels: Vec<((f64, f64), f64, bool)>,
    /// Contact forces: point and force (N) in the x-z plane.
    pub forces: Vec<((f64, f64), (f64, f64))>,
    /// The terrain's profile.
    pub profile: Vec<(f64, f64)>,
}

/// Height of the picture.
const HEIGHT: u32 = 520;

pub(super) struct ViewPicture<'a> {
    s: &'a ViewSample,
    x: (f64, f64),
    z: (f64, f64),
    scale: f64,
}

impl<'a> ViewPicture<'a> {
    pub(super) fn new(s: &'a ViewSample) -> Result<Self, String> {
        let pts = s.links.iter().flatten().copied().chain(
            s.wheels
                .iter()
                .flat_map(|((x, z), r, _)| [(x - r, z - r), (x + r, z + r)]),
        );
        let (x0, x1) = extent(pts.clone().map(|(x, _)| x));
        let (z0, z1) = extent(pts.map(|(_, z)| z));
        if !(x1 > x0) {
            return Err("the rover has no geometry to draw".into());
        }
        // Equal scales on both axes, with a margin; forces scaled to a third of the span.
        let span = (x1 - x0).max(z1 - z0) * 1.2;
        let (cx, cz) = (0.5 * (x0 + x1), 0.5 * (z0 + z1));
        let aspect = f64::from(HEIGHT - 60) / f64::from(WIDTH - 100);
        let (w, h) = (span, span * aspect);
        let largest = s
            .forces
            .iter()
            .map(|(_, (fx, fz))| (fx * fx + fz * fz).sqrt())
            .fold(0.0f64, f64::max);
        let scale = if largest > 0.0 {
            span / 3.0 / largest
        } else {
            0.0
        };
        Ok(Self {
            s,
            x: (cx - w / 2.0, cx + w / 2.0),
            z: (cz - h / 2.0, cz + h / 2.0),
            scale,
        })
    }
}

/// Pictures of `frames` on one frame of reference: the union of their views and one force
/// scale, so that an animation does not jitter.
pub(super) fn common_views(frames: &[ViewSample]) -> Result<Vec<ViewPicture<'_>>, String> {
    let mut views = frames
        .iter()
        .map(ViewPicture::new)
        .collect::<Result<Vec<_>, _>>()?;
    // Each view's range runs from its `.0` up to its `.1`: their extent is the union.
    let x = extent(views.iter().flat_map(|v| [v.x.0, v.x.1]));
    let z = extent(views.iter().flat_map(|v| [v.z.0, v.z.1]));
    let scale = views
        .iter()
        .map(|v| v.scale)
        .filter(|s| *s > 0.0)
        .fold(f64::INFINITY, f64::min);
    for v in &mut views {
        v.x = x;
        v.z = z;
        if scale.is_finite() {
            v.scale = scale;
        }
    }
    Ok(views)
}

impl Picture for ViewPicture<'_> {
    fn legend_entries(&self) -> usize {
        0
    }

    fn size(&self) -> (u32, u32) {
        (WIDTH, HEIGHT)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(draw_err)?;
        let mut chart = build_chart(root, &self.s.title, self.x, self.z, 25)?;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(240, 240, 240))
            .bold_line_style(RGBColor(210, 210, 210))
            .x_desc("world x [m]")
            .y_desc("world z [m]")
            .label_style(text_style(LABEL_SIZE))
            .draw()
            .map_err(draw_err)?;
        let ground = ShapeStyle::from(&RGBColor(120, 90, 50)).stroke_width(2);
        let profile: Vec<(f64, f64)> = self
            .s
            .profile
            .iter()
            .copied()
            .filter(|(x, _)| *x >= self.x.0 && *x <= self.x.1)
            .collect();
        draw_paths(&mut chart, vec![profile], ground)?;
        let link = ShapeStyle::from(&RGBColor(40, 40, 40)).stroke_width(3);
        draw_paths(&mut chart, self.s.links.clone(), link)?;
        for &((x, z), r, lifted) in &self.s.wheels {
            let colour = if lifted {
                RGBColor(170, 170, 170)
            } else {
                RGBColor(30, 90, 160)
            };
            let circle: Vec<(f64, f64)> = (0..=48)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / 48.0;
                    (x + r * a.cos(), z + r * a.sin())
                })
                .collect();
            draw_paths(
                &mut chart,
                vec![circle],
                ShapeStyle::from(&colour).stroke_width(2),
            )?;
        }
        let red = ShapeStyle::from(&RGBColor(200, 40, 40)).stroke_width(2);
        for &((px, pz), (fx, fz)) in &self.s.forces {
            let (ex, ez) = (px + fx * self.scale, pz + fz * self.scale);
            let len = ((ex - px).powi(2) + (ez - pz).powi(2)).sqrt();
            if len <= 0.0 {
                continue;
            }
            // The arrow head: two short strokes back from the tip.
            let (ux, uz) = ((ex - px) / len, (ez - pz) / len);
            let head = 0.25 * len.min(0.05 * (self.x.1 - self.x.0));
            let left = (ex - head * (ux - 0.5 * uz), ez - head * (uz + 0.5 * ux));
            let right = (ex - head * (ux + 0.5 * uz), ez - head * (uz - 0.5 * ux));
            draw_paths(
                &mut chart,
                vec![vec![(px, pz), (ex, ez)], vec![left, (ex, ez), right]],
                red,
            )?;
        }
        Ok(())
    }
}
