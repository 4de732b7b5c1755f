//! The heat map of the slip measure over two free torques (like the paper's Fig. 6a): cells
//! coloured by viridis, the infeasible region in grey, over-limit cells hatched, the
//! cross-section line, the optimum, a colour bar and the legend below.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{
    CHART_HEIGHT, Chart, DESC_SIZE, ICON_W, LABEL_SIZE, Legend, Picture, SpaceSample, X_TICKS,
    Y_TICKS, axis_range, build_chart, caption_style, draw_err, draw_paths, extent, fmt_num,
    half_magnitude, percentile, text_style, tick_formatter, viridis,
};

const BAR_WIDTH: u32 = 105;
const BAR_TICKS: usize = 6;
const INFEASIBLE: RGBColor = RGBColor(165, 165, 165);
const HATCH: RGBColor = RGBColor(230, 30, 30);
/// Half the height of a legend icon box.
const ICON_H2: i32 = 6;

/// The heat map of a validated sample, with its colour scale and what it has to show.
pub(super) struct SpacePicture<'a> {
    s: &'a SpaceSample,
    /// Cell boundaries along x and y (one more than the grid points).
    bx: Vec<f64>,
    by: Vec<f64>,
    /// Colour scale: from the minimum to the 95th percentile of the finite values.
    c_lo: f64,
    c_hi: f64,
    any_clipped: bool,
    any_infeasible: bool,
    any_over: bool,
    section_visible: bool,
}

impl<'a> SpacePicture<'a> {
    /// Checks the grid of `s` and works out the colour scale and the legend entries.
    pub(super) fn new(s: &'a SpaceSample) -> Result<Self, String> {
        validate_grid(s)?;
        let finite = || s.values.iter().copied().filter(|v| v.is_finite());
        let f_min = extent(finite()).0;
        let (c_lo, c_hi) = match percentile(finite(), 0.95) {
            Some(p95) if f_min.is_finite() => axis_range((f_min, p95), 0.0, half_magnitude),
            _ => (0.0, 1.0),
        };
        let by = cell_bounds(&s.ys);
        let (y_lo, y_hi) = (by[0], by[by.len() - 1]);
        let mut picture = Self {
            s,
            bx: cell_bounds(&s.xs),
            c_lo,
            c_hi,
            any_clipped: finite().any(|v| v > c_hi),
            any_infeasible: s.values.iter().any(|v| !v.is_finite()),
            any_over: false,
            section_visible: s.section_y.is_finite() && s.section_y >= y_lo && s.section_y <= y_hi,
            by,
        };
        picture.any_over = (0..s.values.len()).any(|i| picture.hatched(i));
        Ok(picture)
    }

    /// `(x_lo, x_hi, y_lo, y_hi)` of the chart: the outer cell boundaries.
    fn range(&self) -> (f64, f64, f64, f64) {
        let (bx, by) = (&self.bx, &self.by);
        (bx[0], bx[bx.len() - 1], by[0], by[by.len() - 1])
    }

    /// Whether cell `i` is hatched: over a motor limit and feasible (infeasible is grey).
    fn hatched(&self, i: usize) -> bool {
        self.s.over_limit.get(i).copied().unwrap_or(false) && self.s.values[i].is_finite()
    }

    /// The rectangle of cell `i` (row-major).
    fn cell(&self, i: usize, style: ShapeStyle) -> Rectangle<(f64, f64)> {
        let nx = self.s.xs.len();
        let (ix, iy) = (i % nx, i / nx);
        Rectangle::new(
            [
                (self.bx[ix], self.by[iy]),
                (self.bx[ix + 1], self.by[iy + 1]),
            ],
            style,
        )
    }

    /// Adds the legend entries: colour scale, infeasible, over limit, optimum, cross-section.
    fn add_legend<'l, DB: DrawingBackend + 'l>(
        &self,
        legend: &mut Legend<'l, DB>,
    ) -> Result<(), String> {
        let clipped = if self.any_clipped {
            " (95th pct., higher clipped)"
        } else {
            ""
        };
        let scale = format!(
            "colour: f from {} to {}{clipped}",
            fmt_num(self.c_lo),
            fmt_num(self.c_hi)
        );
        legend.entry(scale, |p| {
            let band = |k: i32| {
                let (x0, x1) = (k * ICON_W / 8, (k + 1) * ICON_W / 8);
                let colour = viridis(f64::from(k) / 7.0);
                Rectangle::new([(x0, -ICON_H2), (x1, ICON_H2)], colour.filled())
            };
            EmptyElement::at(p)
                + band(0)
                + band(1)
                + band(2)
                + band(3)
                + band(4)
                + band(5)
                + band(6)
                + band(7)
                + icon_frame()
        })?;
        if self.any_infeasible {
            legend.entry("infeasible (some N_i \u{2264} 0)", |p| {
                EmptyElement::at(p) + icon_box(INFEASIBLE) + icon_frame()
            })?;
        }
        if self.any_over {
            legend.entry("motor torque over its limit", |p| {
                EmptyElement::at(p)
                    + icon_box(viridis(0.5))
                    + icon_hatch_line(-7)
                    + icon_hatch_line(0)
                    + icon_hatch_line(7)
                    + icon_hatch_line(14)
                    + icon_hatch_line(21)
                    + icon_frame()
            })?;
        }
        let optimum = match self.s.optimum {
            Some((ox, oy, of)) => format!(
                "optimum f* = {} at ({}, {})",
                fmt_num(of),
                fmt_num(ox),
                fmt_num(oy)
            ),
            None => "no certified optimum".to_string(),
        };
        legend.entry(optimum, |p| {
            let c = (ICON_W / 2, 0);
            EmptyElement::at(p)
                + Circle::new(c, 6, WHITE.filled())
                + Circle::new(c, 6, BLACK.stroke_width(2))
        })?;
        if self.section_visible {
            let dash = |a: i32, b: i32, colour: RGBColor| {
                PathElement::new(vec![(a, 0), (b, 0)], colour.stroke_width(2))
            };
            let label = format!("cross-section y = {}", fmt_num(self.s.section_y));
            legend.entry(label, move |p| {
                EmptyElement::at(p)
                    + icon_box(viridis(0.5))
                    + dash(0, ICON_W, BLACK)
                    + dash(5, 10, WHITE)
                    + dash(15, 20, WHITE)
            })?;
        }
        Ok(())
    }

    /// The cells: feasible ones by colour, infeasible ones grey.
    fn draw_cells<DB: DrawingBackend>(&self, chart: &mut Chart<'_, DB>) -> Result<(), String> {
        let (c_lo, c_hi) = (self.c_lo, self.c_hi);
        let values = &self.s.values;
        chart
            .draw_series((0..values.len()).map(|i| {
                let v = values[i];
                let colour = if v.is_finite() {
                    viridis((v - c_lo) / (c_hi - c_lo))
                } else {
                    INFEASIBLE
                };
                self.cell(i, colour.filled())
            }))
            .map_err(draw_err)?;
        Ok(())
    }

    /// Over-limit hatching, continuous across neighbouring cells.
    fn draw_hatch<DB: DrawingBackend>(&self, chart: &mut Chart<'_, DB>) -> Result<(), String> {
        let (pw, ph) = chart.plotting_area().dim_in_pixel();
        let range = self.range();
        let nx = self.s.xs.len();
        let mut segments = Vec::new();
        for i in (0..self.s.values.len()).filter(|&i| self.hatched(i)) {
            let (ix, iy) = (i % nx, i / nx);
            hatch_segments(
                (self.bx[ix], self.bx[ix + 1], self.by[iy], self.by[iy + 1]),
                range,
                (f64::from(pw), f64::from(ph)),
                9.0,
                &mut segments,
            );
        }
        draw_paths(chart, segments, HATCH.stroke_width(2))
    }

    /// The cross-section line, dashed black/white so that it shows on any colour.
    fn draw_section_line<DB: DrawingBackend>(
        &self,
        chart: &mut Chart<'_, DB>,
    ) -> Result<(), String> {
        let (x_lo, x_hi, _, _) = self.range();
        let y = self.s.section_y;
        let n_dash = 60;
        let step = (x_hi - x_lo) / f64::from(n_dash);
        chart
            .draw_series((0..n_dash).map(|k| {
                let xa = x_lo + f64::from(k) * step;
                let colour = if k % 2 == 0 { BLACK } else { WHITE };
                PathElement::new(vec![(xa, y), (xa + step, y)], colour.stroke_width(2))
            }))
            .map_err(draw_err)?;
        Ok(())
    }

    /// The optimum's marker with its value beside it, if it is inside the chart.
    fn draw_optimum<DB: DrawingBackend>(&self, chart: &mut Chart<'_, DB>) -> Result<(), String> {
        let (x_lo, x_hi, y_lo, y_hi) = self.range();
        let Some((ox, oy, of)) = self.s.optimum else {
            return Ok(());
        };
        if !((x_lo..=x_hi).contains(&ox) && (y_lo..=y_hi).contains(&oy)) {
            return Ok(());
        }
        let style = text_style(LABEL_SIZE).pos(Pos::new(HPos::Left, VPos::Center));
        let label = format!("f* = {}", fmt_num(of));
        let (tw, th) = chart
            .plotting_area()
            .estimate_text_size(&label, &style)
            .map_err(draw_err)?;
        let (tw, th) = (tw as i32, th as i32);
        // Put the label on the side with more room.
        let (bx0, bx1) = if ox > x_lo + 0.7 * (x_hi - x_lo) {
            (-12 - tw - 10, -12)
        } else {
            (12, 12 + tw + 10)
        };
        let dy = if oy > y_lo + 0.85 * (y_hi - y_lo) {
            16
        } else {
            -16
        };
        let corners = [(bx0, dy - th / 2 - 3), (bx1, dy + th / 2 + 3)];
        let marker = EmptyElement::at((ox, oy))
            + Rectangle::new(corners, WHITE.mix(0.85).filled())
            + Rectangle::new(corners, BLACK.stroke_width(1))
            + Text::new(label, (bx0 + 4, dy), style)
            + Circle::new((0, 0), 6, WHITE.filled())
            + Circle::new((0, 0), 6, BLACK.stroke_width(2));
        chart.plotting_area().draw(&marker).map_err(draw_err)
    }

    /// The colour bar on `area`, aligned with the main plotting area (same title height and
    /// x label area); plotters puts its labels to the right of the bar.
    fn draw_colour_bar<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        caption: TextStyle<'_>,
    ) -> Result<(), String> {
        let (c_lo, c_hi) = (self.c_lo, self.c_hi);
        let fbar = tick_formatter(c_lo, c_hi, BAR_TICKS);
        let mut bar = ChartBuilder::on(area)
            .caption("f", caption)
            .margin(10)
            .margin_left(15)
            .margin_right(0)
            .x_label_area_size(45)
            .right_y_label_area_size(55)
            .build_cartesian_2d(0.0..1.0, c_lo..c_hi)
            .map_err(draw_err)?;
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(BAR_TICKS)
            .set_tick_mark_size(LabelAreaPosition::Right, 5)
            .y_label_formatter(&fbar)
            .label_style(text_style(LABEL_SIZE - 1))
            .draw()
            .map_err(draw_err)?;
        let n_steps = 128;
        let dv = (c_hi - c_lo) / f64::from(n_steps);
        bar.draw_series((0..n_steps).map(|k| {
            let v0 = c_lo + f64::from(k) * dv;
            let colour = viridis((f64::from(k) + 0.5) / f64::from(n_steps));
            Rectangle::new([(0.0, v0), (1.0, v0 + dv)], colour.filled())
        }))
        .map_err(draw_err)?;
        bar.plotting_area()
            .draw(&Rectangle::new(
                [(0.0, c_lo), (1.0, c_hi)],
                BLACK.stroke_width(1),
            ))
            .map_err(draw_err)?;
        Ok(())
    }
}

impl Picture for SpacePicture<'_> {
    /// The legend entries, in the order of `add_legend` (sizes the picture before drawing).
    fn legend_entries(&self) -> usize {
        2 + usize::from(self.any_infeasible)
            + usize::from(self.any_over)
            + usize::from(self.section_visible)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let s = self.s;
        root.fill(&WHITE).map_err(draw_err)?;
        let (upper, strip) = root.split_vertically(CHART_HEIGHT);
        let width = upper.dim_in_pixel().0;
        let (main_area, bar_area) = upper.split_horizontally(width.saturating_sub(BAR_WIDTH));

        let (x_lo, x_hi, y_lo, y_hi) = self.range();
        let fx = tick_formatter(x_lo, x_hi, X_TICKS);
        let fy = tick_formatter(y_lo, y_hi, Y_TICKS);
        let mut chart = build_chart(&main_area, &s.title, (x_lo, x_hi), (y_lo, y_hi), 10)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(s.x_label.as_str())
            .y_desc(s.y_label.as_str())
            .x_labels(X_TICKS)
            .y_labels(Y_TICKS)
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style(text_style(LABEL_SIZE))
            .axis_desc_style(text_style(DESC_SIZE))
            .draw()
            .map_err(draw_err)?;

        self.draw_cells(&mut chart)?;
        if self.any_over {
            self.draw_hatch(&mut chart)?;
        }
        if self.section_visible {
            self.draw_section_line(&mut chart)?;
        }
        self.draw_optimum(&mut chart)?;
        self.draw_colour_bar(&bar_area, caption_style(&main_area, &s.title)?)?;

        let mut legend = Legend::new(&strip, chart.plotting_area().get_base_pixel().0)?;
        self.add_legend(&mut legend)?;
        legend.draw()
    }
}

/// Legend icon parts, relative to the icon's left-middle point.
fn icon_box(colour: RGBColor) -> Rectangle<(i32, i32)> {
    Rectangle::new([(0, -ICON_H2), (ICON_W, ICON_H2)], colour.filled())
}

fn icon_frame() -> Rectangle<(i32, i32)> {
    Rectangle::new([(0, -ICON_H2), (ICON_W, ICON_H2)], BLACK.stroke_width(1))
}

/// A 45-degree hatch line of the legend icon starting at `x = off` on its bottom edge,
/// clipped to the icon box.
fn icon_hatch_line(off: i32) -> PathElement<(i32, i32)> {
    let (mut ax, mut ay) = (off, ICON_H2);
    let (mut bx, mut by) = (off + 2 * ICON_H2, -ICON_H2);
    if ax < 0 {
        ay += ax;
        ax = 0;
    }
    if bx > ICON_W {
        by += bx - ICON_W;
        bx = ICON_W;
    }
    PathElement::new(vec![(ax, ay), (bx, by)], HATCH.stroke_width(2))
}

/// Checks that the values are finite and strictly increasing.
fn check_axis(name: &str, values: &[f64]) -> Result<(), String> {
    if values.is_empty() {
        return Err(format!("{name} is empty"));
    }
    if let Some(bad) = values.iter().find(|v| !v.is_finite()) {
        return Err(format!("{name} contains the non-finite value {bad}"));
    }
    if values.windows(2).any(|w| w[1] <= w[0]) {
        return Err(format!("{name} must be strictly increasing"));
    }
    Ok(())
}

fn validate_grid(sample: &SpaceSample) -> Result<(), String> {
    check_axis("xs", &sample.xs)?;
    check_axis("ys", &sample.ys)?;
    let n = sample.xs.len() * sample.ys.len();
    if sample.values.len() != n {
        return Err(format!(
            "values has {} entries, expected xs.len() * ys.len() = {} * {} = {n}",
            sample.values.len(),
            sample.xs.len(),
            sample.ys.len()
        ));
    }
    if !sample.over_limit.is_empty() && sample.over_limit.len() != n {
        return Err(format!(
            "over_limit has {} entries, expected 0 or {n} (same layout as values)",
            sample.over_limit.len()
        ));
    }
    Ok(())
}

/// Cell boundaries around grid points: midpoints between neighbours, half a step outside.
fn cell_bounds(points: &[f64]) -> Vec<f64> {
    match points {
        [] => vec![0.0, 1.0],
        [p] => {
            let (lo, hi) = axis_range((*p, *p), 0.0, half_magnitude);
            vec![lo, hi]
        }
        _ => {
            let n = points.len();
            let mut b = Vec::with_capacity(n + 1);
            b.push(points[0] - 0.5 * (points[1] - points[0]));
            b.extend(points.windows(2).map(|w| 0.5 * (w[0] + w[1])));
            b.push(points[n - 1] + 0.5 * (points[n - 1] - points[n - 2]));
            b
        }
    }
}

/// Diagonal hatch segments (in data coordinates) covering the cell `[xa, xb] x [ya, yb]`;
/// hand-written because plotters has no hatched fill.
///
/// The lines are `u - v = k * spacing` in pixel-like coordinates `u`, `v`, so that neighbouring
/// cells join into one continuous hatch pattern.
fn hatch_segments(
    cell: (f64, f64, f64, f64),
    range: (f64, f64, f64, f64),
    pixels: (f64, f64),
    spacing: f64,
    out: &mut Vec<Vec<(f64, f64)>>,
) {
    let (xa, xb, ya, yb) = cell;
    let (x_lo, x_hi, y_lo, y_hi) = range;
    let (w, h) = pixels;
    let sx = w / (x_hi - x_lo);
    let sy = h / (y_hi - y_lo);
    let (ua, ub) = ((xa - x_lo) * sx, (xb - x_lo) * sx);
    let (va, vb) = ((ya - y_lo) * sy, (yb - y_lo) * sy);
    let k_lo = ((ua - vb) / spacing).ceil() as i64;
    let k_hi = ((ub - va) / spacing).floor() as i64;
    for k in k_lo..=k_hi {
        let c = k as f64 * spacing;
        // v = u - c inside the cell.
        let u0 = ua.max(va + c);
        let u1 = ub.min(vb + c);
        if u1 > u0 {
            out.push(vec![
                (x_lo + u0 / sx, y_lo + (u0 - c) / sy),
                (x_lo + u1 / sx, y_lo + (u1 - c) / sy),
            ]);
        }
    }
}
