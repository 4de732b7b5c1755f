//! Pictures of the slip measure over two free torques: a heat map of the space (like the
//! paper's Fig. 6a) and a cross-section with the per-wheel ratios (like Fig. 6b), as SVG or PNG.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// A sampled 2-D slice of the slip measure over two free torques.
#[derive(Debug, Clone, PartialEq)]
pub struct SpaceSample {
    /// Picture title, e.g. `"ThreeWheels, state slope10"`.
    pub title: String,
    /// Label of the x axis, e.g. `"m_axle_middle [N m]"`.
    pub x_label: String,
    /// Label of the y axis.
    pub y_label: String,
    /// Grid abscissae (length `nx`), strictly increasing.
    pub xs: Vec<f64>,
    /// Grid ordinates (length `ny`), strictly increasing.
    pub ys: Vec<f64>,
    /// Row-major values, `values[iy * nx + ix] = f(xs[ix], ys[iy])`; infinite or NaN where
    /// infeasible (some `N_i <= 0`).
    pub values: Vec<f64>,
    /// Same layout as `values`: `true` where a motor torque exceeds its limit (may be empty
    /// when nothing is flagged).
    pub over_limit: Vec<bool>,
    /// `(x, y, f)` of the certified optimum, if any.
    pub optimum: Option<(f64, f64, f64)>,
    /// The y of the cross-section (usually the optimum's y).
    pub section_y: f64,
    /// Along x at `y = section_y`: for each x, the per-wheel ratios `(name, |T_i|/N_i)`,
    /// infinite or NaN where `N_i <= 0`. Every entry must list the same wheels in the same order.
    pub section: Vec<(f64, Vec<(String, f64)>)>,
}

/// Renders the heat map of the slip measure over the two free torques (like the paper's
/// Fig. 6a) to `path`; the backend follows the extension (`.svg` or `.png`).
pub fn render_space(sample: &SpaceSample, path: &Path) -> Result<(), String> {
    validate_grid(sample)?;
    render_to(&SpacePicture(sample), path)
}

/// Renders the cross-section at `y = section_y` with one line per wheel ratio and their
/// maximum (like the paper's Fig. 6b) to `path`; the backend follows the extension
/// (`.svg` or `.png`).
pub fn render_section(sample: &SpaceSample, path: &Path) -> Result<(), String> {
    validate_section(sample)?;
    render_to(&SectionPicture(sample), path)
}

// ---------------------------------------------------------------------------------------------
// Common machinery
// ---------------------------------------------------------------------------------------------

const SIZE: (u32, u32) = (800, 600);
const FONT: &str = "sans-serif";
const TITLE_SIZE: u32 = 20;
const LABEL_SIZE: u32 = 14;
const DESC_SIZE: u32 = 16;
const X_TICKS: usize = 9;
const Y_TICKS: usize = 9;
const BAR_TICKS: usize = 6;

const INFEASIBLE: RGBColor = RGBColor(165, 165, 165);
const HATCH: RGBColor = RGBColor(230, 30, 30);
const OPTIMUM: RGBColor = RGBColor(200, 0, 0);
const MAX_COLOR: RGBColor = RGBColor(120, 120, 120);
const WHEEL_COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
];

/// Registers the embedded DejaVu Sans font once (text fails with `ab_glyph` otherwise).
fn ensure_font() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
                .map_err(|_| "could not register the embedded DejaVu Sans font".to_string())
        })
        .clone()
}

fn draw_err<E: std::fmt::Display>(e: E) -> String {
    format!("plotting failed: {e}")
}

/// Something that can be drawn onto any plotters backend.
trait Picture {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

fn render_to<P: Picture>(picture: &P, path: &Path) -> Result<(), String> {
    ensure_font()?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    // The errors do not name `path`: the caller says which file they are about.
    match ext.as_deref() {
        Some("svg") => {
            let root = SVGBackend::new(path, SIZE).into_drawing_area();
            picture.draw(&root)?;
            root.present().map_err(draw_err)
        }
        Some("png") => {
            let root = BitMapBackend::new(path, SIZE).into_drawing_area();
            picture.draw(&root)?;
            root.present().map_err(draw_err)
        }
        Some(other) => Err(format!(
            "unsupported plot file extension \".{other}\" in {}: expected .svg or .png",
            path.display()
        )),
        None => Err(format!(
            "plot file {} has no extension: expected .svg or .png",
            path.display()
        )),
    }
}

fn text_style(size: u32) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font())
}

/// Formats a number with about four significant digits.
fn fmt_num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.3e}")
    } else {
        let decimals = if a == 0.0 {
            1
        } else {
            (3 - a.log10().floor() as i32).clamp(0, 6) as usize
        };
        format!("{v:.decimals$}")
    }
}

/// A tick-label formatter for an axis over `lo..hi` with at most `labels` ticks: a fixed
/// number of decimals fitting the tick spacing, and round-off noise around zero shown as 0.
fn tick_formatter(lo: f64, hi: f64, labels: usize) -> impl Fn(&f64) -> String {
    let span = (hi - lo).abs();
    let big = lo.abs().max(hi.abs());
    let min_step = span / labels.max(1) as f64;
    let decimals = if min_step > 0.0 && min_step.is_finite() {
        (-min_step.log10().floor()).clamp(0.0, 9.0) as usize
    } else {
        2
    };
    move |v: &f64| {
        let v = if v.abs() <= span * 1e-9 { 0.0 } else { *v };
        if big >= 1e5 || decimals > 4 {
            format!("{v:.2e}")
        } else {
            format!("{v:.decimals$}")
        }
    }
}

/// Tick values at a 1-2-5 step in `lo..=hi`, at most about `count` of them.
fn nice_ticks(lo: f64, hi: f64, count: usize) -> Vec<f64> {
    let span = hi - lo;
    if !(span > 0.0 && span.is_finite()) {
        return vec![lo];
    }
    let raw = span / count.max(1) as f64;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * magnitude);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// The `p`-quantile (0..=1) of the finite values, by nearest rank.
fn percentile(values: impl Iterator<Item = f64>, p: f64) -> Option<f64> {
    let mut finite: Vec<f64> = values.filter(|v| v.is_finite()).collect();
    if finite.is_empty() {
        return None;
    }
    finite.sort_by(f64::total_cmp);
    let idx = (p.clamp(0.0, 1.0) * (finite.len() - 1) as f64).round() as usize;
    finite.get(idx.min(finite.len() - 1)).copied()
}

/// Approximation of the viridis colour map, `t` in `[0, 1]`.
fn viridis(t: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 9] = [
        (0.000, [68.0, 1.0, 84.0]),
        (0.125, [71.0, 44.0, 122.0]),
        (0.250, [59.0, 81.0, 139.0]),
        (0.375, [44.0, 113.0, 142.0]),
        (0.500, [33.0, 144.0, 141.0]),
        (0.625, [39.0, 173.0, 129.0]),
        (0.750, [92.0, 200.0, 99.0]),
        (0.875, [170.0, 220.0, 50.0]),
        (1.000, [253.0, 231.0, 37.0]),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        1.0
    };
    let mut lower = STOPS[0];
    let mut upper = STOPS[STOPS.len() - 1];
    for pair in STOPS.windows(2) {
        if t >= pair[0].0 && t <= pair[1].0 {
            lower = pair[0];
            upper = pair[1];
            break;
        }
    }
    let span = upper.0 - lower.0;
    let s = if span > 0.0 {
        (t - lower.0) / span
    } else {
        0.0
    };
    let ch = |i: usize| (lower.1[i] + s * (upper.1[i] - lower.1[i])).round() as u8;
    RGBColor(ch(0), ch(1), ch(2))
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

fn validate_section(sample: &SpaceSample) -> Result<(), String> {
    let Some((_, first)) = sample.section.first() else {
        return Err("the cross-section is empty".to_string());
    };
    for (i, (x, ratios)) in sample.section.iter().enumerate() {
        if !x.is_finite() {
            return Err(format!("cross-section point {i} has the non-finite x {x}"));
        }
        let same =
            ratios.len() == first.len() && ratios.iter().zip(first).all(|((a, _), (b, _))| a == b);
        if !same {
            return Err(format!(
                "cross-section point {i} lists different wheels than point 0"
            ));
        }
    }
    if sample.section.windows(2).any(|w| w[1].0 < w[0].0) {
        return Err("cross-section x values must be increasing".to_string());
    }
    Ok(())
}

/// Cell boundaries around grid points: midpoints between neighbours, half a step outside.
fn cell_bounds(points: &[f64]) -> Vec<f64> {
    match points {
        [] => vec![0.0, 1.0],
        [p] => {
            let h = 0.5 * p.abs().max(1.0);
            vec![p - h, p + h]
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

/// A non-degenerate range containing `lo..hi`.
fn padded_range(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        (lo, hi)
    } else {
        let h = 0.5 * lo.abs().max(1.0);
        (lo - h, lo + h)
    }
}

// ---------------------------------------------------------------------------------------------
// Legend strip (drawn below the chart so that it never hides data)
// ---------------------------------------------------------------------------------------------

#[derive(Clone, Copy)]
enum Icon {
    Fill(RGBColor),
    Gradient,
    Hatch,
    Marker,
    Line(RGBColor, u32),
    DashedLine(RGBColor),
    AltDash,
}

const ICON_W: i32 = 26;
const ICON_GAP: i32 = 6;
const ENTRY_GAP: i32 = 22;
const ROW_H: i32 = 22;
const PAD: i32 = 10;

/// Lays out the legend entries left to right, wrapping into rows; returns the positions
/// `(x, row)` of the entries and the number of rows.
fn layout_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(Icon, String)],
) -> Result<(Vec<(i32, i32)>, i32), String> {
    let width = area.dim_in_pixel().0 as i32;
    let style = text_style(LABEL_SIZE);
    let mut positions = Vec::with_capacity(entries.len());
    let (mut x, mut row) = (PAD, 0);
    for (_, label) in entries {
        let (tw, _) = area.estimate_text_size(label, &style).map_err(draw_err)?;
        let w = ICON_W + ICON_GAP + tw as i32;
        if x > PAD && x + w > width - PAD {
            row += 1;
            x = PAD;
        }
        positions.push((x, row));
        x += w + ENTRY_GAP;
    }
    Ok((positions, row + 1))
}

fn legend_height(rows: i32) -> i32 {
    rows * ROW_H + PAD
}

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(Icon, String)],
    positions: &[(i32, i32)],
) -> Result<(), String> {
    let style = text_style(LABEL_SIZE).pos(Pos::new(HPos::Left, VPos::Center));
    for ((icon, label), &(x, row)) in entries.iter().zip(positions) {
        let yc = PAD / 2 + row * ROW_H + ROW_H / 2;
        let (x0, x1, y0, y1) = (x, x + ICON_W, yc - 7, yc + 7);
        match *icon {
            Icon::Fill(color) => {
                area.draw(&Rectangle::new([(x0, y0), (x1, y1)], color.filled()))
                    .map_err(draw_err)?;
                area.draw(&Rectangle::new([(x0, y0), (x1, y1)], BLACK.stroke_width(1)))
                    .map_err(draw_err)?;
            }
            Icon::Gradient => {
                for k in 0..ICON_W {
                    let t = f64::from(k) / f64::from(ICON_W - 1);
                    area.draw(&Rectangle::new(
                        [(x0 + k, y0), (x0 + k + 1, y1)],
                        viridis(t).filled(),
                    ))
                    .map_err(draw_err)?;
                }
                area.draw(&Rectangle::new([(x0, y0), (x1, y1)], BLACK.stroke_width(1)))
                    .map_err(draw_err)?;
            }
            Icon::Hatch => {
                area.draw(&Rectangle::new([(x0, y0), (x1, y1)], viridis(0.5).filled()))
                    .map_err(draw_err)?;
                let mut off = -(y1 - y0);
                while off < ICON_W {
                    // A 45-degree line clipped to the icon box.
                    let (mut ax, mut ay) = (x0 + off, y1);
                    let (mut bx, mut by) = (x0 + off + (y1 - y0), y0);
                    if ax < x0 {
                        ay -= x0 - ax;
                        ax = x0;
                    }
                    if bx > x1 {
                        by += bx - x1;
                        bx = x1;
                    }
                    area.draw(&PathElement::new(
                        vec![(ax, ay), (bx, by)],
                        HATCH.stroke_width(2),
                    ))
                    .map_err(draw_err)?;
                    off += 7;
                }
                area.draw(&Rectangle::new([(x0, y0), (x1, y1)], BLACK.stroke_width(1)))
                    .map_err(draw_err)?;
            }
            Icon::Marker => {
                let c = ((x0 + x1) / 2, yc);
                area.draw(&Circle::new(c, 6, WHITE.filled()))
                    .map_err(draw_err)?;
                area.draw(&Circle::new(c, 6, BLACK.stroke_width(2)))
                    .map_err(draw_err)?;
            }
            Icon::Line(color, width) => {
                area.draw(&PathElement::new(
                    vec![(x0, yc), (x1, yc)],
                    color.stroke_width(width),
                ))
                .map_err(draw_err)?;
            }
            Icon::DashedLine(color) => {
                let mut sx = x0;
                while sx < x1 {
                    area.draw(&PathElement::new(
                        vec![(sx, yc), ((sx + 5).min(x1), yc)],
                        color.stroke_width(2),
                    ))
                    .map_err(draw_err)?;
                    sx += 9;
                }
            }
            Icon::AltDash => {
                area.draw(&Rectangle::new([(x0, y0), (x1, y1)], viridis(0.5).filled()))
                    .map_err(draw_err)?;
                let mut sx = x0;
                let mut black = true;
                while sx < x1 {
                    let color = if black { BLACK } else { WHITE };
                    area.draw(&PathElement::new(
                        vec![(sx, yc), ((sx + 5).min(x1), yc)],
                        color.stroke_width(2),
                    ))
                    .map_err(draw_err)?;
                    sx += 5;
                    black = !black;
                }
            }
        }
        area.draw(&Text::new(
            label.clone(),
            (x1 + ICON_GAP, yc),
            style.clone(),
        ))
        .map_err(draw_err)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// The space picture (Fig. 6a)
// ---------------------------------------------------------------------------------------------

struct SpacePicture<'a>(&'a SpaceSample);

/// Diagonal hatch segments (in data coordinates) covering the cell `[xa, xb] x [ya, yb]`.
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

impl Picture for SpacePicture<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let s = self.0;
        let nx = s.xs.len();
        root.fill(&WHITE).map_err(draw_err)?;

        // Colour scale: from the minimum to the 95th percentile of the finite values.
        let finite = || s.values.iter().copied().filter(|v| v.is_finite());
        let f_min = finite().fold(f64::INFINITY, f64::min);
        let (c_lo, c_hi) = match percentile(finite(), 0.95) {
            Some(p95) if f_min.is_finite() => padded_range(f_min, p95),
            _ => (0.0, 1.0),
        };
        let any_clipped = finite().any(|v| v > c_hi);
        let any_infeasible = s.values.iter().any(|v| !v.is_finite());
        let flagged = |i: usize| s.over_limit.get(i).copied().unwrap_or(false);
        let any_over = (0..s.values.len()).any(|i| flagged(i) && s.values[i].is_finite());

        let bx = cell_bounds(&s.xs);
        let by = cell_bounds(&s.ys);
        let (x_lo, x_hi) = (bx[0], bx[bx.len() - 1]);
        let (y_lo, y_hi) = (by[0], by[by.len() - 1]);

        // Legend entries.
        let mut entries: Vec<(Icon, String)> = Vec::new();
        entries.push((
            Icon::Gradient,
            format!(
                "colour: f from {} to {}{}",
                fmt_num(c_lo),
                fmt_num(c_hi),
                if any_clipped {
                    " (95th pct., higher clipped)"
                } else {
                    ""
                }
            ),
        ));
        if any_infeasible {
            entries.push((
                Icon::Fill(INFEASIBLE),
                "infeasible (some N_i \u{2264} 0)".to_string(),
            ));
        }
        if any_over {
            entries.push((Icon::Hatch, "motor torque over its limit".to_string()));
        }
        match s.optimum {
            Some((ox, oy, of)) => entries.push((
                Icon::Marker,
                format!(
                    "optimum f* = {} at ({}, {})",
                    fmt_num(of),
                    fmt_num(ox),
                    fmt_num(oy)
                ),
            )),
            None => entries.push((Icon::Marker, "no certified optimum".to_string())),
        }
        let section_visible = s.section_y.is_finite() && s.section_y >= y_lo && s.section_y <= y_hi;
        if section_visible {
            entries.push((
                Icon::AltDash,
                format!("cross-section y = {}", fmt_num(s.section_y)),
            ));
        }
        let (positions, rows) = layout_legend(root, &entries)?;
        let height = root.dim_in_pixel().1 as i32;
        let (upper, legend_area) = root.split_vertically(height - legend_height(rows));
        let width = upper.dim_in_pixel().0 as i32;
        let (main_area, bar_area) = upper.split_horizontally(width - 105);

        // Main chart.
        let fx = tick_formatter(x_lo, x_hi, X_TICKS);
        let fy = tick_formatter(y_lo, y_hi, Y_TICKS);
        let mut chart = ChartBuilder::on(&main_area)
            .caption(&s.title, text_style(TITLE_SIZE))
            .margin(10)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
            .map_err(draw_err)?;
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

        let colour_of = |v: f64| {
            if v.is_finite() {
                viridis((v - c_lo) / (c_hi - c_lo))
            } else {
                INFEASIBLE
            }
        };
        chart
            .draw_series((0..s.values.len()).map(|i| {
                let (ix, iy) = (i % nx, i / nx);
                Rectangle::new(
                    [(bx[ix], by[iy]), (bx[ix + 1], by[iy + 1])],
                    colour_of(s.values[i]).filled(),
                )
            }))
            .map_err(draw_err)?;

        // Over-limit hatching (only where feasible; infeasible cells are already grey).
        if any_over {
            let (pw, ph) = chart.plotting_area().dim_in_pixel();
            let mut segments = Vec::new();
            for i in (0..s.values.len()).filter(|&i| flagged(i) && s.values[i].is_finite()) {
                let (ix, iy) = (i % nx, i / nx);
                hatch_segments(
                    (bx[ix], bx[ix + 1], by[iy], by[iy + 1]),
                    (x_lo, x_hi, y_lo, y_hi),
                    (f64::from(pw), f64::from(ph)),
                    9.0,
                    &mut segments,
                );
            }
            chart
                .draw_series(
                    segments
                        .into_iter()
                        .map(|seg| PathElement::new(seg, HATCH.stroke_width(2))),
                )
                .map_err(draw_err)?;
        }

        // Cross-section line, dashed black/white so that it shows on any colour.
        if section_visible {
            let n_dash = 60;
            let step = (x_hi - x_lo) / f64::from(n_dash);
            chart
                .draw_series((0..n_dash).map(|k| {
                    let xa = x_lo + f64::from(k) * step;
                    let color = if k % 2 == 0 { BLACK } else { WHITE };
                    PathElement::new(
                        vec![(xa, s.section_y), (xa + step, s.section_y)],
                        color.stroke_width(2),
                    )
                }))
                .map_err(draw_err)?;
        }

        // Optimum marker with its value.
        if let Some((ox, oy, of)) = s.optimum
            && ox >= x_lo
            && ox <= x_hi
            && oy >= y_lo
            && oy <= y_hi
        {
            let label = format!("f* = {}", fmt_num(of));
            let style = text_style(LABEL_SIZE).pos(Pos::new(HPos::Left, VPos::Center));
            let (tw, th) = chart
                .plotting_area()
                .estimate_text_size(&label, &style)
                .map_err(draw_err)?;
            let (tw, th) = (tw as i32, th as i32);
            // Put the label on the side with more room.
            let left = ox > x_lo + 0.7 * (x_hi - x_lo);
            let (bx0, bx1) = if left {
                (-12 - tw - 10, -12)
            } else {
                (12, 12 + tw + 10)
            };
            let dy = if oy > y_lo + 0.85 * (y_hi - y_lo) {
                16
            } else {
                -16
            };
            let marker = EmptyElement::at((ox, oy))
                + Rectangle::new(
                    [(bx0, dy - th / 2 - 3), (bx1, dy + th / 2 + 3)],
                    WHITE.mix(0.85).filled(),
                )
                + Rectangle::new(
                    [(bx0, dy - th / 2 - 3), (bx1, dy + th / 2 + 3)],
                    BLACK.stroke_width(1),
                )
                + Text::new(label, (bx0 + 4, dy), style)
                + Circle::new((0, 0), 6, WHITE.filled())
                + Circle::new((0, 0), 6, BLACK.stroke_width(2));
            chart.plotting_area().draw(&marker).map_err(draw_err)?;
        }

        // Colour bar, aligned with the main plotting area; its labels are drawn left-anchored
        // to the right of the bar so that they can never overlap it.
        let fbar = tick_formatter(c_lo, c_hi, BAR_TICKS);
        let bar = ChartBuilder::on(&bar_area)
            .caption("f", text_style(TITLE_SIZE))
            .margin(10)
            .margin_left(15)
            .margin_right(55)
            .x_label_area_size(45)
            .build_cartesian_2d(0.0..1.0, c_lo..c_hi)
            .map_err(draw_err)?;
        let n_steps = 128;
        let dv = (c_hi - c_lo) / f64::from(n_steps);
        let bar_area = bar.plotting_area();
        for k in 0..n_steps {
            let v0 = c_lo + f64::from(k) * dv;
            bar_area
                .draw(&Rectangle::new(
                    [(0.0, v0), (1.0, v0 + dv)],
                    viridis((f64::from(k) + 0.5) / f64::from(n_steps)).filled(),
                ))
                .map_err(draw_err)?;
        }
        bar_area
            .draw(&Rectangle::new(
                [(0.0, c_lo), (1.0, c_hi)],
                BLACK.stroke_width(1),
            ))
            .map_err(draw_err)?;
        let tick_style = text_style(LABEL_SIZE - 1).pos(Pos::new(HPos::Left, VPos::Center));
        for v in nice_ticks(c_lo, c_hi, BAR_TICKS) {
            let tick = EmptyElement::at((1.0, v))
                + PathElement::new(vec![(0, 0), (5, 0)], BLACK.stroke_width(1))
                + Text::new(fbar(&v), (8, 0), tick_style.clone());
            bar_area.draw(&tick).map_err(draw_err)?;
        }

        draw_legend(&legend_area, &entries, &positions)
    }
}

// ---------------------------------------------------------------------------------------------
// The cross-section picture (Fig. 6b)
// ---------------------------------------------------------------------------------------------

struct SectionPicture<'a>(&'a SpaceSample);

/// Splits a polyline into runs of finite points and clips them to `lo <= y <= hi`.
fn clip_polyline(points: &[(f64, f64)], lo: f64, hi: f64) -> Vec<Vec<(f64, f64)>> {
    fn flush(cur: &mut Vec<(f64, f64)>, out: &mut Vec<Vec<(f64, f64)>>) {
        if cur.len() >= 2 {
            out.push(std::mem::take(cur));
        } else {
            cur.clear();
        }
    }
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    for &(x, y) in points {
        if !(x.is_finite() && y.is_finite()) {
            flush(&mut cur, &mut out);
            prev = None;
            continue;
        }
        match prev {
            None => {
                if (lo..=hi).contains(&y) {
                    cur.push((x, y));
                }
            }
            Some((px, py)) => {
                let range = if y == py {
                    (lo..=hi).contains(&y).then_some((0.0, 1.0))
                } else {
                    let ta = (lo - py) / (y - py);
                    let tb = (hi - py) / (y - py);
                    let t0 = ta.min(tb).max(0.0);
                    let t1 = ta.max(tb).min(1.0);
                    (t0 <= t1).then_some((t0, t1))
                };
                match range {
                    Some((t0, t1)) => {
                        let at = |t: f64| (px + t * (x - px), py + t * (y - py));
                        if t0 > 0.0 || cur.is_empty() {
                            flush(&mut cur, &mut out);
                            cur.push(at(t0));
                        }
                        cur.push(at(t1));
                        if t1 < 1.0 {
                            flush(&mut cur, &mut out);
                        }
                    }
                    None => flush(&mut cur, &mut out),
                }
            }
        }
        prev = Some((x, y));
    }
    flush(&mut cur, &mut out);
    out
}

impl Picture for SectionPicture<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let s = self.0;
        root.fill(&WHITE).map_err(draw_err)?;

        let names: Vec<&str> = s
            .section
            .first()
            .map(|(_, r)| r.iter().map(|(n, _)| n.as_str()).collect())
            .unwrap_or_default();
        let max_line: Vec<(f64, f64)> = s
            .section
            .iter()
            .map(|(x, ratios)| {
                let f = if ratios.iter().all(|(_, v)| v.is_finite()) {
                    ratios
                        .iter()
                        .map(|(_, v)| *v)
                        .fold(f64::NEG_INFINITY, f64::max)
                } else {
                    f64::NAN
                };
                (*x, f)
            })
            .collect();

        let xs = s.section.iter().map(|(x, _)| *x);
        let (x_lo, x_hi) = padded_range(
            xs.clone().fold(f64::INFINITY, f64::min),
            xs.fold(f64::NEG_INFINITY, f64::max),
        );

        // y range: [0, 2 f*] if the optimum is known, otherwise from a percentile of f.
        let y_hi = match s.optimum {
            Some((_, _, of)) if of.is_finite() && of > 0.0 => 2.0 * of,
            _ => percentile(max_line.iter().map(|p| p.1), 0.5)
                .filter(|m| *m > 0.0)
                .map_or(1.0, |m| 2.0 * m),
        };
        let y_lo = 0.0;

        let optimum_in_view = s.optimum.filter(|(ox, _, _)| *ox >= x_lo && *ox <= x_hi);
        let mut entries: Vec<(Icon, String)> = names
            .iter()
            .enumerate()
            .map(|(i, n)| {
                (
                    Icon::Line(WHEEL_COLORS[i % WHEEL_COLORS.len()], 2),
                    (*n).to_string(),
                )
            })
            .collect();
        if !names.is_empty() {
            entries.push((Icon::Line(MAX_COLOR, 7), "max = f".to_string()));
        }
        if let Some((ox, _, of)) = optimum_in_view {
            entries.push((
                Icon::DashedLine(OPTIMUM),
                format!("optimum x = {}, f* = {}", fmt_num(ox), fmt_num(of)),
            ));
        }
        let (positions, rows) = layout_legend(root, &entries)?;
        let height = root.dim_in_pixel().1 as i32;
        let (chart_area, legend_area) = root.split_vertically(height - legend_height(rows));

        let caption = format!(
            "{} \u{2014} section at {} = {}",
            s.title,
            if s.y_label.is_empty() {
                "y"
            } else {
                &s.y_label
            },
            fmt_num(s.section_y)
        );
        let fx = tick_formatter(x_lo, x_hi, X_TICKS);
        let fy = tick_formatter(y_lo, y_hi, Y_TICKS);
        let mut chart = ChartBuilder::on(&chart_area)
            .caption(caption, text_style(TITLE_SIZE))
            .margin(10)
            .margin_right(25)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(200, 200, 200))
            .x_desc(s.x_label.as_str())
            .y_desc("|T_i| / N_i")
            .x_labels(X_TICKS)
            .y_labels(Y_TICKS)
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style(text_style(LABEL_SIZE))
            .axis_desc_style(text_style(DESC_SIZE))
            .draw()
            .map_err(draw_err)?;

        // Optimum's vertical line (behind the curves).
        if let Some((ox, _, _)) = optimum_in_view {
            let n_dash = 40;
            let step = (y_hi - y_lo) / f64::from(n_dash);
            chart
                .draw_series((0..n_dash).filter(|k| k % 2 == 0).map(|k| {
                    let ya = y_lo + f64::from(k) * step;
                    PathElement::new(vec![(ox, ya), (ox, ya + step)], OPTIMUM.stroke_width(2))
                }))
                .map_err(draw_err)?;
        }

        // The max (= f) as a broad band underneath, so the active wheel's line stays visible.
        if !names.is_empty() {
            chart
                .draw_series(
                    clip_polyline(&max_line, y_lo, y_hi)
                        .into_iter()
                        .map(|run| PathElement::new(run, MAX_COLOR.stroke_width(7))),
                )
                .map_err(draw_err)?;
        }
        for (i, _) in names.iter().enumerate() {
            let points: Vec<(f64, f64)> = s
                .section
                .iter()
                .map(|(x, ratios)| (*x, ratios.get(i).map_or(f64::NAN, |r| r.1)))
                .collect();
            let color = WHEEL_COLORS[i % WHEEL_COLORS.len()];
            chart
                .draw_series(
                    clip_polyline(&points, y_lo, y_hi)
                        .into_iter()
                        .map(|run| PathElement::new(run, color.stroke_width(2))),
                )
                .map_err(draw_err)?;
        }

        // The optimum on the max curve, if the section passes through it.
        if let Some((ox, oy, of)) = optimum_in_view {
            let tol = 1e-6
                * (s.ys.last().unwrap_or(&1.0) - s.ys.first().unwrap_or(&0.0))
                    .abs()
                    .max(1.0);
            if (oy - s.section_y).abs() <= tol && of.is_finite() && (y_lo..=y_hi).contains(&of) {
                let marker = EmptyElement::at((ox, of))
                    + Circle::new((0, 0), 7, WHITE.filled())
                    + Circle::new((0, 0), 7, OPTIMUM.stroke_width(3));
                chart.plotting_area().draw(&marker).map_err(draw_err)?;
            }
        }

        draw_legend(&legend_area, &entries, &positions)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
            .collect()
    }

    fn synthetic() -> SpaceSample {
        let xs = linspace(-1.0, 1.0, 81);
        let ys = linspace(-1.0, 1.0, 61);
        let mut values = Vec::new();
        let mut over_limit = Vec::new();
        for &y in &ys {
            for &x in &xs {
                let f = 0.2 + (x - 0.3_f64).abs() + (y + 0.2_f64).abs();
                // Infeasible upper-right corner (one NaN among the infinities).
                let v = if x + y > 1.2 {
                    if x > 0.95 { f64::NAN } else { f64::INFINITY }
                } else {
                    f
                };
                values.push(v);
                over_limit.push(x < -0.6 || y > 0.75);
            }
        }
        let section = linspace(-1.0, 1.0, 201)
            .into_iter()
            .map(|x| {
                let n3_positive = x < 0.9;
                (
                    x,
                    vec![
                        ("Mu1".to_string(), 0.2 + (x - 0.3).abs()),
                        ("Mu2".to_string(), 0.2 + 0.8 * (x - 0.3)),
                        (
                            "Mu3".to_string(),
                            if n3_positive {
                                0.15 - 0.1 * x
                            } else {
                                f64::INFINITY
                            },
                        ),
                    ],
                )
            })
            .collect();
        SpaceSample {
            title: "Synthetic test, state flat".to_string(),
            x_label: "m_axle_middle [N m]".to_string(),
            y_label: "m_axle_rear [N m]".to_string(),
            xs,
            ys,
            values,
            over_limit,
            optimum: Some((0.3, -0.2, 0.2)),
            section_y: -0.2,
            section,
        }
    }

    fn out(name: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(name)
    }

    fn assert_written(path: &Path) {
        let len = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
        assert!(len > 0, "{} missing or empty", path.display());
    }

    #[test]
    fn plot_space_svg_and_png() {
        let sample = synthetic();
        let svg = out("quasistatic_plot_space.svg");
        let png = out("quasistatic_plot_space.png");
        assert_eq!(render_space(&sample, &svg), Ok(()));
        assert_eq!(render_space(&sample, &png), Ok(()));
        assert_written(&svg);
        assert_written(&png);
        let text = std::fs::read_to_string(&svg).unwrap_or_default();
        assert!(text.contains(&sample.title));
        assert!(text.contains("infeasible"));
    }

    #[test]
    fn plot_section_svg_and_png() {
        let sample = synthetic();
        let svg = out("quasistatic_plot_section.svg");
        let png = out("quasistatic_plot_section.png");
        assert_eq!(render_section(&sample, &svg), Ok(()));
        assert_eq!(render_section(&sample, &png), Ok(()));
        assert_written(&svg);
        assert_written(&png);
        let text = std::fs::read_to_string(&svg).unwrap_or_default();
        assert!(text.contains(&sample.title));
        assert!(text.contains("Mu3"));
    }

    #[test]
    fn plot_rejects_bad_input() {
        let sample = synthetic();
        let err = render_space(&sample, &out("quasistatic_plot_bad.jpg"));
        assert!(err.is_err_and(|e| e.contains(".jpg")));
        assert!(render_section(&sample, &out("quasistatic_plot_bad")).is_err());
        let mut broken = sample.clone();
        broken.values.pop();
        assert!(render_space(&broken, &out("quasistatic_plot_bad.svg")).is_err());
        let mut empty = sample;
        empty.section.clear();
        assert!(render_section(&empty, &out("quasistatic_plot_bad.svg")).is_err());
    }

    #[test]
    fn plot_clip_polyline_gaps_and_bounds() {
        let pts = [
            (0.0, 0.5),
            (1.0, 1.5),
            (2.0, 0.5),
            (3.0, f64::NAN),
            (4.0, 0.2),
            (5.0, 0.4),
        ];
        let runs = clip_polyline(&pts, 0.0, 1.0);
        assert_eq!(runs.len(), 3);
        assert_eq!(runs[0], vec![(0.0, 0.5), (0.5, 1.0)]);
        assert_eq!(runs[1], vec![(1.5, 1.0), (2.0, 0.5)]);
        assert_eq!(runs[2], vec![(4.0, 0.2), (5.0, 0.4)]);
    }
}
