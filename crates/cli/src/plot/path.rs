//! Curves against a station or a height: the required friction along a path per strategy, a
//! climbing envelope, a comparison of rovers. The value axis shows every curve whole (broken
//! where one rises far above the others), a curve hidden under another is drawn with markers,
//! a curve's end is marked with its reason, and the contact events are drawn on the curves at
//! their stations and on the terrain panel where the wheel meets the feature.

use super::axis::{ValueAxis, peak, short};
use super::{
    Chart, DESC_SIZE, ICON_W, LABEL_SIZE, Legend, Picture, WIDTH, X_TICKS, axis_range, build_chart,
    draw_err, draw_frame, draw_paths, extent, fmt_num, line_icon, percentile, text_style,
    tick_formatter, viridis,
};
use plotters::coord::Shift;
use plotters::prelude::*;

/// A station (or height) and the curve's value there (none where it has no solution).
pub type Sample = (f64, Option<f64>);

/// Where a curve ends: the first sample of a gap after a solved one (or the first sample, when
/// the curve starts in a gap), and why, where the report says.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveEnd {
    /// The station or height of the first sample without a value.
    pub at: f64,
    /// Why the curve has no value there.
    pub reason: Option<String>,
}

/// One curve of the picture.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// Its name in the legend: a strategy or a model.
    pub name: String,
    /// Its samples, in increasing station.
    pub points: Vec<Sample>,
    /// Where it ends (see [`CurveEnd`]).
    pub ends: Vec<CurveEnd>,
}

impl Curve {
    /// The curve `name` through `points`; each end takes its reason from `reason(i)`, `i` the
    /// index of the end's sample in `points`.
    pub fn new(
        name: impl Into<String>,
        points: Vec<Sample>,
        reason: impl Fn(usize) -> Option<String>,
    ) -> Curve {
        let solved = |i: usize| points[i].1.is_some_and(f64::is_finite);
        let ends = (0..points.len())
            .filter(|&i| !solved(i) && (i == 0 || solved(i - 1)))
            .map(|i| CurveEnd {
                at: points[i].0,
                reason: reason(i),
            })
            .collect();
        Curve {
            name: name.into(),
            points,
            ends,
        }
    }
}

/// What the path picture shows.
#[derive(Debug, Clone, PartialEq)]
pub struct PathSample {
    /// Title, e.g. `"Shrimp over a step of 0.1 m"`.
    pub title: String,
    /// Label of the x axis.
    pub x_label: String,
    /// Label of the y axis.
    pub y_label: String,
    /// The curves, drawn in this order.
    pub curves: Vec<Curve>,
    /// Stations with a contact event (drawn on the curves' chart).
    pub events: Vec<f64>,
    /// The terrain's profile `(x, z)` under the path, world x (empty: no terrain panel).
    pub profile: Vec<(f64, f64)>,
    /// World x where a wheel meets a feature of the terrain at an event (drawn on the terrain
    /// panel).
    pub features: Vec<f64>,
}

/// Heights of the two charts.
const TOP: u32 = 400;
const BOTTOM: u32 = 200;
const EVENT: RGBColor = RGBColor(200, 60, 60);
const GROUND: RGBColor = RGBColor(120, 90, 50);
/// A curve within this fraction of the axis's height of a later one, at six samples in ten
/// (of those off the axis's bottom), is hidden under it.
const HIDDEN: f64 = 0.004;
/// Longest legend entry with a reason, in characters (the strip is about 105 wide).
const LABEL_CHARS: usize = 100;
/// Most failure entries per curve in the legend.
const ENDS_LISTED: usize = 2;

/// How a curve is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Look {
    Solid,
    /// Under a later curve: with markers.
    Marked,
    /// Over an earlier curve that it hides: dashed, so that it shows through.
    Dashed,
    /// Both.
    MarkedDashed,
}

/// A legend entry.
enum Entry {
    Curve(usize, String),
    End(usize, String),
    Event,
    Break(f64),
}

pub(super) struct PathPicture<'a> {
    s: &'a PathSample,
    x: (f64, f64),
    axis: ValueAxis,
    /// The terrain panel's world x and z.
    tx: (f64, f64),
    z: (f64, f64),
    looks: Vec<Look>,
    /// Per curve, the one it hides under.
    under: Vec<Option<usize>>,
    entries: Vec<Entry>,
}

impl<'a> PathPicture<'a> {
    pub(super) fn new(s: &'a PathSample) -> Result<Self, String> {
        let stations = extent(
            s.curves
                .iter()
                .flat_map(|c| c.points.iter().map(|(x, _)| *x))
                .filter(|x| x.is_finite()),
        );
        if !stations.0.is_finite() {
            return Err("the path has no station".into());
        }
        let x = axis_range(stations, 0.0, |_| 0.5);
        let values = || {
            s.curves
                .iter()
                .flat_map(|c| c.points.iter().filter_map(|(_, v)| *v))
                .filter(|v| v.is_finite())
        };
        let peaks: Vec<f64> = s
            .curves
            .iter()
            .filter_map(|c| peak(c.points.iter().filter_map(|p| p.1)))
            .collect();
        let typical = percentile(values(), 0.9);
        let axis = ValueAxis::fit(extent(values()).0, &peaks, typical);
        let tx = axis_range(
            extent(
                s.profile
                    .iter()
                    .map(|(x, _)| *x)
                    .chain(s.features.iter().copied()),
            ),
            0.0,
            |_| 0.5,
        );
        let z = axis_range(extent(s.profile.iter().map(|(_, z)| *z)), 0.1, |_| 0.05);
        let mut picture = Self {
            s,
            x,
            axis,
            tx,
            z,
            looks: vec![Look::Solid; s.curves.len()],
            under: vec![None; s.curves.len()],
            entries: Vec::new(),
        };
        picture.find_hidden();
        picture.entries = picture.legend();
        Ok(picture)
    }

    /// Marks each curve that a later one mostly covers (see [`HIDDEN`]) and dashes the later
    /// one.
    fn find_hidden(&mut self) {
        let (lo, hi) = self.axis.range();
        let tol = HIDDEN * (hi - lo);
        let curves = &self.s.curves;
        for k in 0..curves.len() {
            for j in k + 1..curves.len() {
                let (mut common, mut close) = (0usize, 0usize);
                for ((xa, a), (xb, b)) in curves[k].points.iter().zip(&curves[j].points) {
                    let (Some(a), Some(b)) = (a, b) else { continue };
                    let (a, b) = (self.axis.at(*a), self.axis.at(*b));
                    // Where both lie on the axis's bottom, every curve hides every other:
                    // those samples do not count.
                    if xa != xb || (a - lo).abs().max((b - lo).abs()) <= tol {
                        continue;
                    }
                    common += 1;
                    if (a - b).abs() <= tol {
                        close += 1;
                    }
                }
                if common >= 2 && 10 * close >= 6 * common {
                    self.under[k] = Some(j);
                    self.looks[k] = match self.looks[k] {
                        Look::Dashed | Look::MarkedDashed => Look::MarkedDashed,
                        _ => Look::Marked,
                    };
                    self.looks[j] = match self.looks[j] {
                        Look::Marked | Look::MarkedDashed => Look::MarkedDashed,
                        _ => Look::Dashed,
                    };
                    break;
                }
            }
        }
    }

    /// The legend entries: each curve with its peak (and what hides it), each curve's ends
    /// with their reasons, the events, the axis's break.
    fn legend(&self) -> Vec<Entry> {
        let mut entries = Vec::new();
        for (k, c) in self.s.curves.iter().enumerate() {
            let mut label = c.name.clone();
            match peak(c.points.iter().filter_map(|p| p.1)) {
                Some(p) => label.push_str(&format!(": peak {}", fmt_num(p))),
                None => label.push_str(": no solution"),
            }
            if let Some(j) = self.under[k] {
                label.push_str(&format!(
                    " (circles: mostly under {})",
                    self.s.curves[j].name
                ));
            }
            entries.push(Entry::Curve(k, label));
        }
        // Ends at one place for one reason are listed once, with every curve's name.
        let mut ends: Vec<(usize, Vec<&str>, &CurveEnd)> = Vec::new();
        for (k, c) in self.s.curves.iter().enumerate() {
            for end in c.ends.iter().take(ENDS_LISTED) {
                match ends.iter_mut().find(|(_, _, e)| *e == end) {
                    Some((_, names, _)) => names.push(&c.name),
                    None => ends.push((k, vec![&c.name], end)),
                }
            }
            if c.ends.len() > ENDS_LISTED {
                let more = c.ends.len() - ENDS_LISTED;
                entries.push(Entry::End(k, format!("{} ends {more} more times", c.name)));
            }
        }
        for (k, names, end) in ends {
            let verb = if names.len() > 1 { "end" } else { "ends" };
            let mut label = format!("{} {verb} at {}", names.join(", "), short(end.at));
            if let Some(r) = &end.reason {
                let room = LABEL_CHARS
                    .saturating_sub(label.chars().count() + 2)
                    .max(20);
                label.push_str(&format!(": {}", shorten(r, room)));
            }
            entries.push(Entry::End(k, label));
        }
        if !self.s.events.is_empty() || !self.s.features.is_empty() {
            entries.push(Entry::Event);
        }
        if let Some(cap) = self.axis.cap() {
            entries.push(Entry::Break(cap));
        }
        entries
    }

    fn colour(&self, k: usize) -> RGBColor {
        viridis(k as f64 / self.s.curves.len().max(1) as f64)
    }

    /// The curve `k`, in the axis's coordinates, split at its gaps.
    fn runs(&self, k: usize) -> Vec<Vec<(f64, f64)>> {
        let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for (x, v) in &self.s.curves[k].points {
            match v {
                Some(v) if v.is_finite() => {
                    if let Some(run) = runs.last_mut() {
                        run.push((*x, self.axis.at(*v)));
                    }
                }
                _ => runs.push(Vec::new()),
            }
        }
        runs.retain(|r| !r.is_empty());
        runs
    }

    fn draw_curve<DB: DrawingBackend>(
        &self,
        chart: &mut Chart<'_, DB>,
        k: usize,
    ) -> Result<(), String> {
        let style = self.colour(k).stroke_width(2);
        let look = self.looks[k];
        let runs = self.runs(k);
        if matches!(look, Look::Dashed | Look::MarkedDashed) {
            let (x, y) = (chart.x_range(), chart.y_range());
            let pieces = runs
                .iter()
                .flat_map(|r| super::geometry::clip_to_box(r, (x.start, x.end), (y.start, y.end)));
            chart
                .draw_series(
                    pieces.map(|p| plotters::element::DashedPathElement::new(p, 9, 6, style)),
                )
                .map_err(draw_err)?;
        } else {
            // A single point (one solved sample between gaps) as a dot.
            let dots: Vec<(f64, f64)> =
                runs.iter().filter(|r| r.len() == 1).map(|r| r[0]).collect();
            chart
                .draw_series(dots.into_iter().map(|p| Circle::new(p, 2, style.filled())))
                .map_err(draw_err)?;
            draw_paths(chart, runs.clone(), style)?;
        }
        if matches!(look, Look::Marked | Look::MarkedDashed) {
            let all: Vec<(f64, f64)> = runs.into_iter().flatten().collect();
            let every = all.len().div_ceil(30).max(1);
            chart
                .draw_series(
                    all.into_iter()
                        .step_by(every)
                        .map(|p| Circle::new(p, 4, self.colour(k).stroke_width(2))),
                )
                .map_err(draw_err)?;
        }
        Ok(())
    }

    /// A cross at each end of curve `k`: at the station of the end, at the height of the
    /// curve's last value before it (the axis's bottom when there is none).
    fn draw_ends<DB: DrawingBackend>(
        &self,
        chart: &mut Chart<'_, DB>,
        k: usize,
    ) -> Result<(), String> {
        let curve = &self.s.curves[k];
        let (lo, _) = self.axis.range();
        let style = self.colour(k).stroke_width(3);
        for end in &curve.ends {
            let before = curve
                .points
                .iter()
                .take_while(|(x, _)| *x < end.at)
                .filter_map(|(_, v)| v.filter(|v| v.is_finite()))
                .last();
            let at = (end.at, before.map_or(lo, |v| self.axis.at(v)));
            chart
                .plotting_area()
                .draw(
                    &(EmptyElement::at(at)
                        + PathElement::new(vec![(-5, -5), (5, 5)], style)
                        + PathElement::new(vec![(-5, 5), (5, -5)], style)),
                )
                .map_err(draw_err)?;
        }
        Ok(())
    }

    fn draw_legend<'l, DB: DrawingBackend + 'l>(
        &self,
        legend: &mut Legend<'l, DB>,
    ) -> Result<(), String> {
        for e in &self.entries {
            match e {
                Entry::Curve(k, label) => {
                    let style = self.colour(*k).stroke_width(2);
                    let look = self.looks[*k];
                    legend.entry(label.clone(), move |p| {
                        let dashed = matches!(look, Look::Dashed | Look::MarkedDashed);
                        let marked = matches!(look, Look::Marked | Look::MarkedDashed);
                        let line = if dashed {
                            PathElement::new(vec![(0, 0), (9, 0)], style)
                        } else {
                            PathElement::new(vec![(0, 0), (ICON_W, 0)], style)
                        };
                        let tail = PathElement::new(
                            vec![(if dashed { 15 } else { 0 }, 0), (ICON_W, 0)],
                            style,
                        );
                        let r = if marked { 4 } else { 0 };
                        EmptyElement::at(p) + line + tail + Circle::new((ICON_W / 2, 0), r, style)
                    })?;
                }
                Entry::End(k, label) => {
                    let style = self.colour(*k).stroke_width(3);
                    legend.entry(label.clone(), move |p| {
                        let c = ICON_W / 2;
                        EmptyElement::at(p)
                            + PathElement::new(vec![(c - 5, -5), (c + 5, 5)], style)
                            + PathElement::new(vec![(c - 5, 5), (c + 5, -5)], style)
                    })?;
                }
                Entry::Event => {
                    let red = ShapeStyle::from(&EVENT).stroke_width(1);
                    legend.entry(
                        "contact event (curves: station; terrain: where the wheel meets it)",
                        move |p| line_icon(p, red),
                    )?;
                }
                Entry::Break(cap) => {
                    let grey = ShapeStyle::from(&RGBColor(110, 110, 110)).stroke_width(1);
                    legend.entry(
                        format!("axis linear up to {}, logarithmic above", fmt_num(*cap)),
                        move |p| line_icon(p, grey),
                    )?;
                }
            }
        }
        Ok(())
    }

    fn draw_terrain<DB: DrawingBackend>(
        &self,
        lower: &DrawingArea<DB, Shift>,
    ) -> Result<(), String> {
        let fx = tick_formatter(self.tx.0, self.tx.1, X_TICKS);
        let fz = tick_formatter(self.z.0, self.z.1, 5);
        let mut ground = build_chart(lower, "", self.tx, self.z, 25)?;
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
        draw_frame(&mut ground)?;
        let brown = ShapeStyle::from(&GROUND).stroke_width(2);
        draw_paths(&mut ground, vec![self.s.profile.clone()], brown)?;
        let red = ShapeStyle::from(&EVENT).stroke_width(1);
        let lines = self
            .s
            .features
            .iter()
            .map(|&x| vec![(x, self.z.0), (x, self.z.1)])
            .collect();
        draw_paths(&mut ground, lines, red)
    }
}

/// The first line of a reason, cut to `room` characters.
fn shorten(reason: &str, room: usize) -> String {
    let line = reason.lines().next().unwrap_or("");
    if line.chars().count() <= room && !reason.contains('\n') {
        line.to_string()
    } else {
        let cut: String = line.chars().take(room.saturating_sub(1)).collect();
        format!("{cut}\u{2026}")
    }
}

impl Picture for PathPicture<'_> {
    fn legend_entries(&self) -> usize {
        self.entries.len()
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
        let mut chart = build_chart(&upper, &self.s.title, self.x, self.axis.range(), 25)?;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(200, 200, 200))
            .x_desc(self.s.x_label.as_str())
            .y_desc(self.s.y_label.as_str())
            .x_labels(X_TICKS)
            .y_labels(0)
            .x_label_formatter(&fx)
            .label_style(text_style(LABEL_SIZE))
            .axis_desc_style(text_style(DESC_SIZE))
            .draw()
            .map_err(draw_err)?;
        self.axis.draw(&upper, &mut chart)?;
        draw_frame(&mut chart)?;
        let (u0, u1) = self.axis.range();
        let red = ShapeStyle::from(&EVENT).stroke_width(1);
        let mut events = self.s.events.clone();
        events.sort_by(f64::total_cmp);
        events.dedup();
        draw_paths(
            &mut chart,
            events.iter().map(|&x| vec![(x, u0), (x, u1)]).collect(),
            red,
        )?;
        for k in 0..self.s.curves.len() {
            self.draw_curve(&mut chart, k)?;
        }
        for k in 0..self.s.curves.len() {
            self.draw_ends(&mut chart, k)?;
        }
        let mut legend = Legend::new(&strip, chart.plotting_area().get_base_pixel().0)?;
        self.draw_legend(&mut legend)?;
        if !self.s.profile.is_empty() {
            self.draw_terrain(&lower)?;
        }
        legend.draw()
    }
}
