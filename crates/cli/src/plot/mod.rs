//! Pictures of the slip measure over two free torques: a heat map of the space (like the
//! paper's Fig. 6a, in `map`) and a cross-section with the per-wheel ratios (like Fig. 6b, in
//! `section`), and the required friction along a traversal (`path`), as SVG or PNG; this module
//! holds the shared font, output, axis and legend code.

mod animation;
mod axis;
mod geometry;
mod map;
mod path;
mod section;
mod view;

#[cfg(test)]
mod checks;
#[cfg(test)]
#[path = "../../tests/common/svg.rs"]
pub(crate) mod svg;

pub use path::{Curve, PathSample};
pub use view::{ViewPanel, ViewPart, ViewSample, ViewWheel};

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::IntoDynElement;
use plotters::prelude::*;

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
    render_to(&map::SpacePicture::new(sample)?, path)
}

/// Renders the cross-section at `y = section_y` with one line per wheel ratio and their
/// maximum (like the paper's Fig. 6b) to `path`; the backend follows the extension
/// (`.svg` or `.png`).
pub fn render_section(sample: &SpaceSample, path: &Path) -> Result<(), String> {
    render_to(&section::SectionPicture::new(sample)?, path)
}

/// Renders the required friction along a path per strategy, with the contact events and the
/// terrain profile, to `path` (`.svg` or `.png`).
pub fn render_path(sample: &PathSample, path: &Path) -> Result<(), String> {
    render_to(&path::PathPicture::new(sample)?, path)
}

/// Renders a side view of the rover on the terrain to `path` (`.svg` or `.png`).
pub fn render_view(sample: &ViewSample, path: &Path) -> Result<(), String> {
    render_to(&view::ViewPicture::new(sample)?, path)
}

/// Renders `frames` as an animated GIF, `delay_ms` between frames, all on one frame of
/// reference; the frames are rendered in parallel, and `tick` is called once per frame
/// rendered (from any thread).
pub fn render_animation(
    frames: &[ViewSample],
    path: &Path,
    delay_ms: u32,
    tick: &(dyn Fn() + Sync),
) -> Result<(), String> {
    ensure_font()?;
    let views = view::common_views(frames)?;
    animation::write_gif(&views, path, delay_ms, tick)
}

// ---------------------------------------------------------------------------------------------
// Common machinery
// ---------------------------------------------------------------------------------------------

/// Width of every picture.
const WIDTH: u32 = 800;
/// Height of the part above the legend strip; the strip adds its own height, so that more
/// entries never squeeze the chart.
const CHART_HEIGHT: u32 = 550;
const FONT: &str = "sans-serif";
const TITLE_SIZE: u32 = 20;
const MIN_TITLE_SIZE: u32 = 12;
const LABEL_SIZE: u32 = 14;
const DESC_SIZE: u32 = 16;
const X_TICKS: usize = 9;
const Y_TICKS: usize = 9;

/// Legend layout: the icon is `ICON_W` pixels wide, centred on the row.
const ICON_W: i32 = 26;
const ICON_GAP: u32 = 8;
const LEGEND_MARGIN: u32 = 6;
const LEGEND_TOP: i32 = 2;

/// A chart over `f64 x f64` data coordinates.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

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

/// Draws polylines in data coordinates, all in one style, each clipped to the chart's range
/// (plotters would clamp the points outside onto the border instead).
fn draw_paths<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    paths: Vec<Vec<(f64, f64)>>,
    style: ShapeStyle,
) -> Result<(), String> {
    let (x, y) = (chart.x_range(), chart.y_range());
    let pieces = paths
        .iter()
        .flat_map(|p| geometry::clip_to_box(p, (x.start, x.end), (y.start, y.end)));
    chart
        .draw_series(pieces.map(|p| PathElement::new(p, style)))
        .map_err(draw_err)?;
    Ok(())
}

/// The colour of the frame drawn round every chart's plotting area (the tests find the
/// plotting area by it).
pub(crate) const FRAME: RGBColor = RGBColor(90, 90, 90);

/// Draws the frame round the chart's plotting area.
fn draw_frame<DB: DrawingBackend>(chart: &mut Chart<'_, DB>) -> Result<(), String> {
    let (x, y) = (chart.x_range(), chart.y_range());
    chart
        .plotting_area()
        .draw(&Rectangle::new(
            [(x.start, y.end), (x.end, y.start)],
            FRAME.stroke_width(1),
        ))
        .map_err(draw_err)
}

/// Something that can be drawn onto any plotters backend.
trait Picture {
    /// Number of entries in the legend strip under the chart.
    fn legend_entries(&self) -> usize;
    /// Size of the picture in pixels: the chart and the legend strip.
    fn size(&self) -> (u32, u32) {
        (WIDTH, CHART_HEIGHT + legend_height(self.legend_entries()))
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

fn render_to<P: Picture>(picture: &P, path: &Path) -> Result<(), String> {
    ensure_font()?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let size = picture.size();
    // The errors do not name `path`: the caller says which file they are about.
    match ext.as_deref() {
        Some("svg") => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            picture.draw(&root)?;
            root.present().map_err(draw_err)
        }
        Some("png") => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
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

/// The title's style: `TITLE_SIZE`, or smaller until `text` fits the width of `area`.
fn caption_style<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
) -> Result<TextStyle<'static>, String> {
    let room = area.dim_in_pixel().0.saturating_sub(20);
    let mut size = TITLE_SIZE;
    while size > MIN_TITLE_SIZE {
        let (w, _) = area
            .estimate_text_size(text, &text_style(size))
            .map_err(draw_err)?;
        if w <= room {
            break;
        }
        size -= 1;
    }
    Ok(text_style(size))
}

/// Height of the legend strip for `entries` rows: plotters stacks them 1.25 font sizes apart.
fn legend_height(entries: usize) -> u32 {
    let gaps = entries.saturating_sub(1) as f64;
    let rows = (gaps * 1.25 * f64::from(LABEL_SIZE)).ceil() as u32 + LABEL_SIZE;
    rows + 2 * LEGEND_MARGIN + 2 * LEGEND_TOP as u32
}

/// The legend strip below a chart, drawn by plotters' series labels (`configure_series_labels`).
/// Own chart with one empty series per entry, because plotters clamps the labels into the
/// plotting area, where they would hide data.
struct Legend<'a, DB: DrawingBackend> {
    chart: Chart<'a, DB>,
    /// Left edge of the icons, in pixels from the strip's left edge.
    left: i32,
}

impl<'a, DB: DrawingBackend + 'a> Legend<'a, DB> {
    /// A legend on `strip` whose icons start at the picture's pixel column `left`.
    fn new(strip: &'a DrawingArea<DB, Shift>, left: i32) -> Result<Self, String> {
        let chart = ChartBuilder::on(strip)
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)
            .map_err(draw_err)?;
        let left = left - strip.get_base_pixel().0;
        Ok(Self { chart, left })
    }

    /// Adds the entry `label` with the icon drawn by `icon` from its left-middle point.
    fn entry<E, F>(&mut self, label: impl Into<String>, icon: F) -> Result<(), String>
    where
        E: IntoDynElement<'a, DB, (i32, i32)>,
        F: Fn((i32, i32)) -> E + 'a,
    {
        self.chart
            .draw_series(std::iter::empty::<EmptyElement<(f64, f64), DB>>())
            .map_err(draw_err)?
            .label(label)
            .legend(icon);
        Ok(())
    }

    fn draw(mut self) -> Result<(), String> {
        let x = self.left - LEGEND_MARGIN as i32;
        self.chart
            .configure_series_labels()
            .position(SeriesLabelPosition::Coordinate(x, LEGEND_TOP))
            .margin(LEGEND_MARGIN)
            .legend_area_size(ICON_W as u32 + ICON_GAP)
            .label_font(text_style(LABEL_SIZE))
            .background_style(WHITE)
            .border_style(TRANSPARENT)
            .draw()
            .map_err(draw_err)
    }
}

/// Legend icon: a horizontal line from the icon's left-middle point `(x, y)`.
fn line_icon((x, y): (i32, i32), style: ShapeStyle) -> PathElement<(i32, i32)> {
    PathElement::new(vec![(x, y), (x + ICON_W, y)], style)
}

/// The viridis colour at `t` in `[0, 1]` (plotters' map); non-finite `t` is the top colour
/// (plotters' map would panic on NaN).
fn viridis(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        1.0
    };
    ViridisRGB::get_color(t)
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

/// The smallest and the largest of `values`, NaN skipped; `(inf, -inf)` when there is none.
fn extent(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    values
        .into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

/// The range of an axis over data from `lo` to `hi`: `margin` times their span added on
/// each side, or, where they span nothing (a single value), `single(lo)` either side of `lo`.
/// Every picture's axes and colour scale come from here.
fn axis_range((lo, hi): (f64, f64), margin: f64, single: impl FnOnce(f64) -> f64) -> (f64, f64) {
    if hi > lo {
        let pad = margin * (hi - lo);
        (lo - pad, hi + pad)
    } else {
        let h = single(lo);
        (lo - h, lo + h)
    }
}

/// [`axis_range`]'s half-width about a single value `v`: half its magnitude, at least 0.5.
fn half_magnitude(v: f64) -> f64 {
    0.5 * v.abs().max(1.0)
}

/// Builds the chart of a picture on `area` over `x x y` with the shared margins, label
/// areas and a title fitted to the width.
fn build_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    x: (f64, f64),
    y: (f64, f64),
    margin_right: u32,
) -> Result<Chart<'a, DB>, String> {
    ChartBuilder::on(area)
        .caption(title, caption_style(area, title)?)
        .margin(10)
        .margin_right(margin_right)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(draw_err)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
pub(super) mod tests {
    use super::*;

    #[test]
    fn both_pictures_render_as_svg_and_png() {
        type Render = fn(&SpaceSample, &Path) -> Result<(), String>;
        let sample = synthetic();
        let pictures: [(&str, Render, &str); 2] = [
            ("space", render_space, "infeasible"),
            ("section", render_section, "Mu3"),
        ];
        for (name, render, needle) in pictures {
            let svg = out(&format!("quasistatic_plot_{name}.svg"));
            let png = out(&format!("quasistatic_plot_{name}.png"));
            assert_eq!(render(&sample, &svg), Ok(()), "{name}");
            assert_eq!(render(&sample, &png), Ok(()), "{name}");
            assert_written(&svg);
            assert_written(&png);
            let text = std::fs::read_to_string(&svg).unwrap_or_default();
            assert!(
                text.contains(&sample.title) && text.contains(needle),
                "{name}"
            );
        }
    }

    fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
            .collect()
    }

    pub(crate) fn synthetic() -> SpaceSample {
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

    pub(crate) fn out(name: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(name)
    }

    pub(crate) fn assert_written(path: &Path) {
        let len = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
        assert!(len > 0, "{} missing or empty", path.display());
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
    fn plot_viridis_ends_and_non_finite() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(254, 232, 37));
        assert_eq!(viridis(-3.0), viridis(0.0));
        assert_eq!(viridis(f64::NAN), viridis(1.0));
    }
}
