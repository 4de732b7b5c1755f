//! The cross-section of the slip measure at `y = section_y` (like the paper's Fig. 6b): one
//! line per wheel ratio `|T_i| / N_i`, their maximum as a broad band, the optimum and the
//! legend below.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    CHART_HEIGHT, Chart, DESC_SIZE, ICON_W, LABEL_SIZE, Legend, Picture, SpaceSample, X_TICKS,
    Y_TICKS, axis_range, build_chart, draw_err, draw_frame, draw_paths, extent, fmt_num,
    half_magnitude, line_icon, percentile, text_style, tick_formatter,
};

const OPTIMUM: RGBColor = RGBColor(200, 0, 0);
const MAX_COLOR: RGBColor = RGBColor(120, 120, 120);
const MAX_WIDTH: u32 = 7;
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

/// The cross-section of a validated sample, with its ranges and the max curve.
pub(super) struct SectionPicture<'a> {
    s: &'a SpaceSample,
    names: Vec<&'a str>,
    /// `(x, max_i |T_i|/N_i)`, NaN where some ratio is not finite.
    max_line: Vec<(f64, f64)>,
    x: (f64, f64),
    /// `[0, 2 f*]` if the optimum is known, otherwise from the median of the max.
    y: (f64, f64),
    /// The optimum if its x is inside the chart.
    optimum_in_view: Option<(f64, f64, f64)>,
    /// The largest finite ratio, where it is above the chart (the curves are cut there).
    cut_peak: Option<f64>,
}

impl<'a> SectionPicture<'a> {
    /// Checks the cross-section of `s` and works out the ranges and the max curve.
    pub(super) fn new(s: &'a SpaceSample) -> Result<Self, String> {
        validate_section(s)?;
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
        let x = axis_range(
            extent(s.section.iter().map(|(x, _)| *x)),
            0.0,
            half_magnitude,
        );
        let y_hi = match s.optimum {
            Some((_, _, of)) if of.is_finite() && of > 0.0 => 2.0 * of,
            _ => percentile(max_line.iter().map(|p| p.1), 0.5)
                .filter(|m| *m > 0.0)
                .map_or(1.0, |m| 2.0 * m),
        };
        let optimum_in_view = s.optimum.filter(|(ox, _, _)| (x.0..=x.1).contains(ox));
        let cut_peak = super::axis::peak(
            s.section
                .iter()
                .flat_map(|(_, ratios)| ratios.iter().map(|r| r.1)),
        )
        .filter(|p| *p > y_hi);
        Ok(Self {
            cut_peak,
            s,
            names,
            max_line,
            x,
            y: (0.0, y_hi),
            optimum_in_view,
        })
    }

    /// Adds the legend entries: one per wheel, the max, and the optimum if in view.
    fn add_legend<'l, DB: DrawingBackend + 'l>(
        &self,
        legend: &mut Legend<'l, DB>,
    ) -> Result<(), String> {
        for (i, name) in self.names.iter().enumerate() {
            let colour = wheel_colour(i);
            legend.entry(*name, move |p| line_icon(p, colour.stroke_width(2)))?;
        }
        if !self.names.is_empty() {
            legend.entry("max = f", |p| {
                line_icon(p, MAX_COLOR.stroke_width(MAX_WIDTH))
            })?;
        }
        if let Some(peak) = self.cut_peak {
            let label = format!(
                "cut at {} (the ratios rise to {} as some N_i falls to 0)",
                fmt_num(self.y.1),
                fmt_num(peak)
            );
            legend.entry(label, |p| {
                let c = ICON_W / 2;
                EmptyElement::at(p)
                    + PathElement::new(vec![(c - 6, 4), (c, -4), (c + 6, 4)], BLACK.stroke_width(2))
            })?;
        }
        if let Some((ox, _, of)) = self.optimum_in_view {
            let dash =
                |a: i32, b: i32| PathElement::new(vec![(a, 0), (b, 0)], OPTIMUM.stroke_width(2));
            let label = format!("optimum x = {}, f* = {}", fmt_num(ox), fmt_num(of));
            legend.entry(label, move |p| {
                let c = (ICON_W / 2, 0);
                EmptyElement::at(p)
                    + dash(0, 5)
                    + dash(21, ICON_W)
                    + Circle::new(c, 5, WHITE.filled())
                    + Circle::new(c, 5, OPTIMUM.stroke_width(2))
            })?;
        }
        Ok(())
    }

    /// The max (= f) as a broad band underneath, so the active wheel's line stays visible,
    /// then one line per wheel.
    fn draw_lines<DB: DrawingBackend>(&self, chart: &mut Chart<'_, DB>) -> Result<(), String> {
        if !self.names.is_empty() {
            let band = vec![self.max_line.clone()];
            draw_paths(chart, band, MAX_COLOR.stroke_width(MAX_WIDTH))?;
        }
        for i in 0..self.names.len() {
            let points: Vec<(f64, f64)> = self
                .s
                .section
                .iter()
                .map(|(x, ratios)| (*x, ratios.get(i).map_or(f64::NAN, |r| r.1)))
                .collect();
            let style = wheel_colour(i).stroke_width(2);
            draw_paths(chart, vec![points], style)?;
        }
        Ok(())
    }

    /// The optimum's vertical dashed line (behind the curves).
    fn draw_optimum_line<DB: DrawingBackend>(
        &self,
        chart: &mut Chart<'_, DB>,
        ox: f64,
    ) -> Result<(), String> {
        let (y_lo, y_hi) = self.y;
        let n_dash = 40;
        let step = (y_hi - y_lo) / f64::from(n_dash);
        chart
            .draw_series((0..n_dash).filter(|k| k % 2 == 0).map(|k| {
                let ya = y_lo + f64::from(k) * step;
                PathElement::new(vec![(ox, ya), (ox, ya + step)], OPTIMUM.stroke_width(2))
            }))
            .map_err(draw_err)?;
        Ok(())
    }

    /// The optimum on the max curve, if the section passes through it.
    fn draw_optimum<DB: DrawingBackend>(
        &self,
        chart: &mut Chart<'_, DB>,
        (ox, oy, of): (f64, f64, f64),
    ) -> Result<(), String> {
        let ys = &self.s.ys;
        let tol = 1e-6
            * (ys.last().unwrap_or(&1.0) - ys.first().unwrap_or(&0.0))
                .abs()
                .max(1.0);
        if (oy - self.s.section_y).abs() <= tol
            && of.is_finite()
            && (self.y.0..=self.y.1).contains(&of)
        {
            let marker = EmptyElement::at((ox, of))
                + Circle::new((0, 0), 7, WHITE.filled())
                + Circle::new((0, 0), 7, OPTIMUM.stroke_width(3));
            chart.plotting_area().draw(&marker).map_err(draw_err)?;
        }
        Ok(())
    }
}

fn wheel_colour(i: usize) -> RGBColor {
    WHEEL_COLORS[i % WHEEL_COLORS.len()]
}

impl Picture for SectionPicture<'_> {
    fn legend_entries(&self) -> usize {
        let n = self.names.len();
        n + usize::from(n > 0)
            + usize::from(self.optimum_in_view.is_some())
            + usize::from(self.cut_peak.is_some())
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let s = self.s;
        root.fill(&WHITE).map_err(draw_err)?;
        let (chart_area, strip) = root.split_vertically(CHART_HEIGHT);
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
        let (x, y) = (self.x, self.y);
        let fx = tick_formatter(x.0, x.1, X_TICKS);
        let fy = tick_formatter(y.0, y.1, Y_TICKS);
        let mut chart = build_chart(&chart_area, &caption, x, y, 25)?;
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
        draw_frame(&mut chart)?;

        if let Some((ox, _, _)) = self.optimum_in_view {
            self.draw_optimum_line(&mut chart, ox)?;
        }
        self.draw_lines(&mut chart)?;
        if let Some(optimum) = self.optimum_in_view {
            self.draw_optimum(&mut chart, optimum)?;
        }
        let mut legend = Legend::new(&strip, chart.plotting_area().get_base_pixel().0)?;
        self.add_legend(&mut legend)?;
        legend.draw()
    }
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
