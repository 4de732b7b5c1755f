//! The required friction along a path: one line per strategy of `max_i |T_i|/N_i` against the
//! station, the contact events marked, and the terrain's profile underneath.

use super::{
    Chart, DESC_SIZE, LABEL_SIZE, Legend, Picture, WIDTH, X_TICKS, Y_TICKS, axis_range,
    build_chart, draw_err, draw_paths, extent, line_icon, text_style, tick_formatter, viridis,
};
use plotters::coord::Shift;
use plotters::prelude::*;

/// A station and the strategy's `max_ratio` there (none where it has no solution).
pub type Sample = (f64, Option<f64>);

/// What the path picture shows.
#[derive(Debug, Clone, PartialEq)]
pub struct PathSample {
    /// Title, e.g. `"Shrimp over a step of 0.1 m"`.
    pub title: String,
    /// Label of the x axis.
    pub x_label: String,
    /// Label of the y axis.
    pub y_label: String,
    /// Per strategy: its name and `(s, max_ratio)` where it solved (gaps elsewhere).
    pub strategies: Vec<(String, Vec<Sample>)>,
    /// Stations with a contact event.
    pub events: Vec<f64>,
    /// The terrain's profile `(x, z)` under the path, world x (empty: no terrain panel).
    pub profile: Vec<(f64, f64)>,
}

/// Heights of the two charts.
const TOP: u32 = 400;
const BOTTOM: u32 = 200;

pub(super) struct PathPicture<'a> {
    s: &'a PathSample,
    x: (f64, f64),
    y: (f64, f64),
    z: (f64, f64),
}

impl<'a> PathPicture<'a> {
    pub(super) fn new(s: &'a PathSample) -> Result<Self, String> {
        let xs = s
            .strategies
            .iter()
            .flat_map(|(_, v)| v.iter().map(|(x, _)| *x))
            .chain(s.profile.iter().map(|(x, _)| *x));
        let stations = extent(xs);
        if !(stations.1 > stations.0) && !stations.0.is_finite() {
            return Err("the path has no station".into());
        }
        let x = axis_range(stations, 0.0, |_| 0.5);
        let top = s
            .strategies
            .iter()
            .flat_map(|(_, v)| v.iter().filter_map(|(_, r)| *r))
            .filter(|r| r.is_finite())
            .fold(0.0f64, f64::max);
        // A heuristic's outliers would flatten the rest: cap the axis at twice the exact
        // optimum's peak when there is one, else at 2.
        let exact = s
            .strategies
            .iter()
            .find(|(n, _)| n == "exact")
            .map(|(_, v)| v.iter().filter_map(|(_, r)| *r).fold(0.0f64, f64::max));
        let cap = exact.map_or(f64::INFINITY, |e| (2.0 * e).max(0.1));
        let y1 = top.min(cap).max(0.05) * 1.05;
        let z = axis_range(extent(s.profile.iter().map(|(_, z)| *z)), 0.1, |_| 0.05);
        Ok(Self {
            s,
            x,
            y: (0.0, y1),
            z,
        })
    }

    fn draw_events<DB: DrawingBackend>(
        &self,
        chart: &mut Chart<'_, DB>,
        lo: f64,
        hi: f64,
    ) -> Result<(), String> {
        let style = ShapeStyle::from(&RGBColor(200, 60, 60)).stroke_width(1);
        draw_paths(
            chart,
            self.s
                .events
                .iter()
                .map(|&x| vec![(x, lo), (x, hi)])
                .collect(),
            style,
        )
    }
}

impl Picture for PathPicture<'_> {
    fn legend_entries(&self) -> usize {
        self.s.strategies.len() + usize::from(!self.s.events.is_empty())
    }

    fn size(&self) -> (u32, u32) {
        let bottom = if self.s.profile.is_empty() { 0 } else { BOTTOM };
        (
            WIDTH,
            TOP + bottom + super::legend_height(self.legend_entries()),
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(draw_err)?;
        let (upper, rest) = root.split_vertically(TOP);
        let bottom = if self.s.profile.is_empty() { 0 } else { BOTTOM };
        let (lower, strip) = rest.split_vertically(bottom);
        let fx = tick_formatter(self.x.0, self.x.1, X_TICKS);
        let fy = tick_formatter(self.y.0, self.y.1, Y_TICKS);
        let mut chart = build_chart(&upper, &self.s.title, self.x, self.y, 25)?;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(200, 200, 200))
            .x_desc(self.s.x_label.as_str())
            .y_desc(self.s.y_label.as_str())
            .x_labels(X_TICKS)
            .y_labels(Y_TICKS)
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style(text_style(LABEL_SIZE))
            .axis_desc_style(text_style(DESC_SIZE))
            .draw()
            .map_err(draw_err)?;
        self.draw_events(&mut chart, self.y.0, self.y.1)?;
        let n = self.s.strategies.len().max(1);
        let mut legend = Legend::new(&strip, chart.plotting_area().get_base_pixel().0)?;
        for (k, (name, points)) in self.s.strategies.iter().enumerate() {
            let colour = viridis(k as f64 / n as f64);
            let style = ShapeStyle::from(&colour).stroke_width(2);
            // Split at the gaps (positions where the strategy has no solution), and clip the
            // line at the top of the axis.
            let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            for (x, r) in points {
                match r {
                    Some(v) if v.is_finite() => runs
                        .last_mut()
                        .map(|run| run.push((*x, v.min(self.y.1))))
                        .unwrap_or(()),
                    _ => runs.push(Vec::new()),
                }
            }
            runs.retain(|r| !r.is_empty());
            draw_paths(&mut chart, runs, style)?;
            legend.entry(name.clone(), move |p| line_icon(p, style))?;
        }
        let red = ShapeStyle::from(&RGBColor(200, 60, 60)).stroke_width(1);
        if !self.s.events.is_empty() {
            legend.entry("contact event", move |p| line_icon(p, red))?;
        }
        if self.s.profile.is_empty() {
            return legend.draw();
        }
        let fz = tick_formatter(self.z.0, self.z.1, 5);
        let mut ground = build_chart(&lower, "", self.x, self.z, 25)?;
        ground
            .configure_mesh()
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(200, 200, 200))
            .x_desc("world x [m]")
            .y_desc("terrain z [m]")
            .x_labels(X_TICKS)
            .y_labels(5)
            .x_label_formatter(&fx)
            .y_label_formatter(&fz)
            .label_style(text_style(LABEL_SIZE))
            .axis_desc_style(text_style(DESC_SIZE))
            .draw()
            .map_err(draw_err)?;
        let brown = ShapeStyle::from(&RGBColor(120, 90, 50)).stroke_width(2);
        draw_paths(&mut ground, vec![self.s.profile.clone()], brown)?;
        self.draw_events(&mut ground, self.z.0, self.z.1)?;
        legend.draw()
    }
}
