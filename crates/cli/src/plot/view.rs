//! A side view (x-z) of the rover on the terrain at one position, and for a 3-D model a front
//! view (y-z) beside it that shows a roll or a step under one side: parts as rounded outlines
//! round their joints, wheels as circles (both axes at one scale), contact forces as arrows
//! scaled by magnitude.

use super::geometry::{Point, rounded_hull};
use super::{
    LABEL_SIZE, Picture, caption_style, draw_err, draw_frame, draw_paths, extent, text_style,
    tick_formatter,
};
use plotters::coord::Shift;
use plotters::prelude::*;

/// A part: the points of its joints in the view's plane.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewPart {
    /// Its joints (at least one).
    pub points: Vec<Point>,
    /// Behind the other parts (the left side in a side view, seen from the right).
    pub far: bool,
}

/// A wheel in a view.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewWheel {
    /// Centre.
    pub centre: Point,
    /// Radius, m.
    pub radius: f64,
    /// In the view's plane, the direction of the wheel's plane (a side view sees the wheel as
    /// a circle, `None`; a front view edge-on, along this direction).
    pub edge: Option<Point>,
    /// Lifted off the terrain.
    pub lifted: bool,
}

/// What one panel shows (world coordinates, metres).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ViewPanel {
    /// The parts.
    pub parts: Vec<ViewPart>,
    /// The wheels.
    pub wheels: Vec<ViewWheel>,
    /// Contact forces: point and force (N) in the panel's plane.
    pub forces: Vec<(Point, Point)>,
    /// The terrain: polylines (a profile, or a cross-section under each wheel).
    pub ground: Vec<Vec<Point>>,
    /// The terrain under the far side, drawn lighter.
    pub far_ground: Vec<Vec<Point>>,
}

/// What a view shows.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewSample {
    /// Title.
    pub title: String,
    /// The side view (x-z).
    pub side: ViewPanel,
    /// The front view (y-z) of a 3-D model: seen from ahead, so the left side (+y) is on the
    /// right.
    pub front: Option<ViewPanel>,
}

/// Height of the picture, and the widths of the side view alone and with a front view.
const HEIGHT: u32 = 520;
const SIDE_WIDTH: u32 = 800;
const FRONT_WIDTH: u32 = 380;
/// The colours the tests find the parts, the wheels and the forces by.
pub(crate) const PART: RGBColor = RGBColor(40, 40, 40);
pub(crate) const FAR_PART: RGBColor = RGBColor(150, 150, 150);
pub(crate) const WHEEL: RGBColor = RGBColor(30, 90, 160);
pub(crate) const LIFTED: RGBColor = RGBColor(170, 170, 170);
pub(crate) const FORCE: RGBColor = RGBColor(200, 40, 40);
const GROUND: RGBColor = RGBColor(120, 90, 50);
const FAR_GROUND: RGBColor = RGBColor(200, 175, 140);
/// The outline's distance from the joints, in pixels.
const OUTLINE_PX: f64 = 5.0;

/// A panel's data box: `(x_lo, x_hi, z_lo, z_hi)`.
type Extent = (f64, f64, f64, f64);

pub(super) struct ViewPicture<'a> {
    s: &'a ViewSample,
    side: Extent,
    front: Option<Extent>,
    /// Metres of arrow per newton.
    scale: f64,
}

/// The data box of a panel's geometry (and its forces' arrows at `scale`), with a margin.
fn panel_extent(p: &ViewPanel, scale: f64) -> Extent {
    let wheels = p.wheels.iter().flat_map(|w| {
        let (x, z) = w.centre;
        let r = w.radius;
        [(x - r, z - r), (x + r, z + r)]
    });
    let tips = p
        .forces
        .iter()
        .map(|((px, pz), (fx, fz))| (px + fx * scale, pz + fz * scale));
    let pts: Vec<Point> = p
        .parts
        .iter()
        .flat_map(|q| q.points.iter().copied())
        .chain(wheels)
        .chain(tips)
        .filter(|(x, z)| x.is_finite() && z.is_finite())
        .collect();
    let (x0, x1) = extent(pts.iter().map(|p| p.0));
    let (z0, z1) = extent(pts.iter().map(|p| p.1));
    let pad = 0.08 * (x1 - x0).max(z1 - z0).max(1e-3);
    (x0 - pad, x1 + pad, z0 - pad, z1 + pad)
}

/// The union of two data boxes.
fn union(a: Extent, b: Extent) -> Extent {
    (a.0.min(b.0), a.1.max(b.1), a.2.min(b.2), a.3.max(b.3))
}

impl<'a> ViewPicture<'a> {
    pub(super) fn new(s: &'a ViewSample) -> Result<Self, String> {
        let bare = panel_extent(&s.side, 0.0);
        if !(bare.1 > bare.0) || !bare.0.is_finite() {
            return Err("the rover has no geometry to draw".into());
        }
        // Forces scaled to a third of the rover's size.
        let largest = s
            .side
            .forces
            .iter()
            .chain(s.front.iter().flat_map(|f| f.forces.iter()))
            .map(|(_, (fx, fz))| fx.hypot(*fz))
            .filter(|f| f.is_finite())
            .fold(0.0f64, f64::max);
        let size = (bare.1 - bare.0).max(bare.3 - bare.2);
        let scale = if largest > 0.0 {
            size / 3.0 / largest
        } else {
            0.0
        };
        Ok(Self {
            s,
            side: panel_extent(&s.side, scale),
            front: s.front.as_ref().map(|f| panel_extent(f, scale)),
            scale,
        })
    }

    /// Draws one panel on `area` at `ppm` pixels per metre about the centre of `box_`.
    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        panel: &ViewPanel,
        title: (&str, &TextStyle<'_>),
        labels: (&str, &str),
        (cx, cz, ppm): (f64, f64, f64),
        plot: (u32, u32),
    ) -> Result<(), String> {
        let (hw, hh) = (f64::from(plot.0) / ppm / 2.0, f64::from(plot.1) / ppm / 2.0);
        let x = (cx - hw, cx + hw);
        let z = (cz - hh, cz + hh);
        let mut chart = chart_on(area, title, x, z)?;
        // About one label per 80 pixels.
        let (nx, nz) = ((plot.0 / 80).max(3) as usize, (plot.1 / 60).max(3) as usize);
        let fx = tick_formatter(x.0, x.1, nx);
        let fz = tick_formatter(z.0, z.1, nz);
        chart
            .configure_mesh()
            .light_line_style(RGBColor(240, 240, 240))
            .bold_line_style(RGBColor(210, 210, 210))
            .x_labels(nx)
            .y_labels(nz)
            .x_label_formatter(&fx)
            .y_label_formatter(&fz)
            .x_desc(labels.0)
            .y_desc(labels.1)
            .label_style(text_style(LABEL_SIZE))
            .draw()
            .map_err(draw_err)?;
        draw_frame(&mut chart)?;
        let far_ground = ShapeStyle::from(&FAR_GROUND).stroke_width(2);
        draw_paths(&mut chart, panel.far_ground.clone(), far_ground)?;
        let ground = ShapeStyle::from(&GROUND).stroke_width(2);
        draw_paths(&mut chart, panel.ground.clone(), ground)?;
        let r = OUTLINE_PX / ppm;
        for far in [true, false] {
            let (line, fill) = if far {
                (FAR_PART, RGBColor(235, 235, 235))
            } else {
                (PART, RGBColor(215, 215, 215))
            };
            let outlines: Vec<Vec<Point>> = panel
                .parts
                .iter()
                .filter(|p| p.far == far)
                .map(|p| rounded_hull(&p.points, r))
                .filter(|o| o.len() > 2)
                .collect();
            chart
                .draw_series(
                    outlines
                        .iter()
                        .map(|o| Polygon::new(o.clone(), fill.mix(0.6).filled())),
                )
                .map_err(draw_err)?;
            draw_paths(
                &mut chart,
                outlines,
                ShapeStyle::from(&line).stroke_width(2),
            )?;
        }
        for w in &panel.wheels {
            let colour = if w.lifted { LIFTED } else { WHEEL };
            let shape = match w.edge {
                // Edge-on: a thin outline along the wheel's plane.
                Some((ex, ez)) => {
                    let n = ex.hypot(ez).max(1e-12);
                    let (ux, uz) = (ex / n * w.radius, ez / n * w.radius);
                    let (x0, z0) = w.centre;
                    rounded_hull(&[(x0 - ux, z0 - uz), (x0 + ux, z0 + uz)], 0.12 * w.radius)
                }
                None => circle(w.centre, w.radius),
            };
            draw_paths(
                &mut chart,
                vec![shape],
                ShapeStyle::from(&colour).stroke_width(2),
            )?;
        }
        let red = ShapeStyle::from(&FORCE).stroke_width(2);
        for &((px, pz), (fx, fz)) in &panel.forces {
            let (ex, ez) = (px + fx * self.scale, pz + fz * self.scale);
            let len = (ex - px).hypot(ez - pz);
            if !(len > 0.0) {
                continue;
            }
            // The arrow head: two short strokes back from the tip, each its own polyline.
            let (ux, uz) = ((ex - px) / len, (ez - pz) / len);
            let head = (0.25 * len).min(12.0 / ppm);
            let left = (ex - head * (ux - 0.5 * uz), ez - head * (uz + 0.5 * ux));
            let right = (ex - head * (ux + 0.5 * uz), ez - head * (uz - 0.5 * ux));
            draw_paths(
                &mut chart,
                vec![
                    vec![(px, pz), (ex, ez)],
                    vec![left, (ex, ez)],
                    vec![right, (ex, ez)],
                ],
                red,
            )?;
        }
        Ok(())
    }
}

/// A circle as a closed polyline of 48 sides.
fn circle((x, z): Point, r: f64) -> Vec<Point> {
    (0..=48)
        .map(|k| {
            let a = std::f64::consts::TAU * f64::from(k) / 48.0;
            (x + r * a.cos(), z + r * a.sin())
        })
        .collect()
}

/// The chart of a panel with the shared margins.
fn chart_on<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    (title, style): (&str, &TextStyle<'_>),
    x: (f64, f64),
    z: (f64, f64),
) -> Result<super::Chart<'a, DB>, String> {
    ChartBuilder::on(area)
        .caption(title, style.clone())
        .margin(10)
        .margin_right(25)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x.0..x.1, z.0..z.1)
        .map_err(draw_err)
}

/// The size of the plotting area of [`chart_on`] on `area` (the same for any range).
fn plot_size<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: (&str, &TextStyle<'_>),
) -> Result<(u32, u32), String> {
    Ok(chart_on(area, title, (0.0, 1.0), (0.0, 1.0))?
        .plotting_area()
        .dim_in_pixel())
}

/// Pictures of `frames` on one frame of reference: the union of their boxes and one force
/// scale, so that an animation does not jitter.
pub(super) fn common_views(frames: &[ViewSample]) -> Result<Vec<ViewPicture<'_>>, String> {
    let mut views = frames
        .iter()
        .map(ViewPicture::new)
        .collect::<Result<Vec<_>, _>>()?;
    let scale = views
        .iter()
        .map(|v| v.scale)
        .filter(|s| *s > 0.0)
        .fold(f64::INFINITY, f64::min);
    let scale = if scale.is_finite() { scale } else { 0.0 };
    let side = frames
        .iter()
        .map(|f| panel_extent(&f.side, scale))
        .reduce(union);
    let front = frames
        .iter()
        .filter_map(|f| f.front.as_ref().map(|p| panel_extent(p, scale)))
        .reduce(union);
    for v in &mut views {
        v.scale = scale;
        if let Some(side) = side {
            v.side = side;
        }
        if v.front.is_some() {
            v.front = front;
        }
    }
    Ok(views)
}

impl Picture for ViewPicture<'_> {
    fn legend_entries(&self) -> usize {
        0
    }

    fn size(&self) -> (u32, u32) {
        let front = if self.front.is_some() { FRONT_WIDTH } else { 0 };
        (SIDE_WIDTH + front, HEIGHT)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(draw_err)?;
        let (side_area, front_area) = root.split_horizontally(SIDE_WIDTH);
        let style = caption_style(&side_area, &self.s.title)?;
        let side_title = (self.s.title.as_str(), &style);
        let front_title = ("front view", &style);
        let side_px = plot_size(&side_area, side_title)?;
        let ratio = |px: u32, m: f64| f64::from(px) / m;
        // One scale for both panels: the largest at which both boxes fit.
        let b = self.side;
        let mut ppm = ratio(side_px.0, b.1 - b.0).min(ratio(side_px.1, b.3 - b.2));
        let front = match (&self.s.front, self.front) {
            (Some(panel), Some(f)) => {
                let px = plot_size(&front_area, front_title)?;
                ppm = ppm.min(ratio(px.0, f.1 - f.0)).min(ratio(px.1, f.3 - f.2));
                Some((panel, f, px))
            }
            _ => None,
        };
        if !(ppm > 0.0 && ppm.is_finite()) {
            return Err("the view has no extent".into());
        }
        let centre = |e: Extent| (0.5 * (e.0 + e.1), 0.5 * (e.2 + e.3), ppm);
        self.draw_panel(
            &side_area,
            &self.s.side,
            side_title,
            ("world x [m]", "world z [m]"),
            centre(b),
            side_px,
        )?;
        if let Some((panel, f, px)) = front {
            self.draw_panel(
                &front_area,
                panel,
                front_title,
                ("world y [m] (left +)", "world z [m]"),
                centre(f),
                px,
            )?;
        }
        Ok(())
    }
}
