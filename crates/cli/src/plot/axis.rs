//! The value axis of the curve pictures: linear over the whole range of the data, or, where
//! one curve rises far above the others, broken: linear up to a cap under which every other
//! curve fits, logarithmic above it up to the highest peak. Nothing is clipped either way.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{Chart, LABEL_SIZE, draw_err, draw_paths, text_style};

/// A curve this many times higher than the reference (the second highest peak) breaks the
/// axis: on a linear axis the others would use less than a quarter of the height.
const BREAK_RATIO: f64 = 4.0;
/// The broken axis's linear part ends this much above the reference.
const CAP_MARGIN: f64 = 1.25;
/// The logarithmic part's height, as a fraction of the linear part's.
const LOG_SHARE: f64 = 0.5;

/// A value axis: chart coordinates `u` and the ticks to label them with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ValueAxis {
    lo: f64,
    hi: f64,
    /// Where the linear part ends and the logarithmic one starts, if the axis is broken.
    cap: Option<f64>,
}

/// The largest finite value of `values`, if any.
pub(super) fn peak(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |m, v| Some(m.map_or(v, |m: f64| m.max(v))))
}

impl ValueAxis {
    /// The axis for curves whose finite values run from `low` (the smallest) up to their
    /// peaks `peaks`; `typical` is the reference of a single curve (a high quantile of its
    /// values), as one curve has no second peak to compare with.
    pub(super) fn fit(low: f64, peaks: &[f64], typical: Option<f64>) -> ValueAxis {
        let mut sorted: Vec<f64> = peaks.iter().copied().filter(|p| p.is_finite()).collect();
        sorted.sort_by(|a, b| b.total_cmp(a));
        let Some(&top) = sorted.first() else {
            return ValueAxis {
                lo: 0.0,
                hi: 1.0,
                cap: None,
            };
        };
        let lo = if low.is_finite() { low.min(0.0) } else { 0.0 };
        let reference = if sorted.len() >= 2 {
            Some(sorted[1])
        } else {
            typical
        };
        if let Some(r) = reference.filter(|r| *r > 0.0 && r.is_finite()) {
            let cap = CAP_MARGIN * r;
            if top > BREAK_RATIO * r && cap > lo {
                return ValueAxis {
                    lo,
                    hi: top * 1.15,
                    cap: Some(cap),
                };
            }
        }
        let span = (top - lo).max(0.05);
        ValueAxis {
            lo: if lo < 0.0 { lo - 0.05 * span } else { 0.0 },
            hi: lo + 1.05 * span,
            cap: None,
        }
    }

    /// The chart's range of `u`.
    pub(super) fn range(&self) -> (f64, f64) {
        match self.cap {
            Some(cap) => (self.lo, cap + LOG_SHARE * (cap - self.lo)),
            None => (self.lo, self.hi),
        }
    }

    /// Where the axis breaks, if it does.
    pub(super) fn cap(&self) -> Option<f64> {
        self.cap
    }

    /// The chart coordinate of the value `v` (NaN stays NaN).
    pub(super) fn at(&self, v: f64) -> f64 {
        match self.cap {
            Some(cap) if v > cap => {
                let top = self.range().1;
                cap + (top - cap) * (v / cap).ln() / (self.hi / cap).ln()
            }
            _ => v,
        }
    }

    /// The ticks: `(u, label)`, linear ones up to the cap (or the top), then 1, 2 and 5 times
    /// the powers of ten above it (only the powers when they span three decades or more).
    pub(super) fn ticks(&self) -> Vec<(f64, String)> {
        let linear_top = self.cap.unwrap_or(self.hi);
        let mut ticks = linear_ticks(self.lo, linear_top, 8);
        if let Some(cap) = self.cap {
            let decades = (self.hi / cap).log10();
            let mantissas: &[f64] = if decades >= 3.0 {
                &[1.0]
            } else {
                &[1.0, 2.0, 5.0]
            };
            let mut e = cap.log10().floor() as i32;
            while 10f64.powi(e) <= self.hi {
                for m in mantissas {
                    let v = m * 10f64.powi(e);
                    // Clear of the cap's own label.
                    if v > cap * 1.2 && v <= self.hi {
                        ticks.push((self.at(v), short(v)));
                    }
                }
                e += 1;
            }
        }
        ticks
    }

    /// Draws the grid lines and the tick labels onto the chart (the labels left of its
    /// plotting area, on `area`, the chart's drawing area), and the break as a dashed line.
    pub(super) fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        chart: &mut Chart<'_, DB>,
    ) -> Result<(), String> {
        let x = chart.x_range();
        let grid = ShapeStyle::from(&RGBColor(225, 225, 225)).stroke_width(1);
        let ticks = self.ticks();
        let lines = ticks
            .iter()
            .map(|(u, _)| vec![(x.start, *u), (x.end, *u)])
            .collect();
        draw_paths(chart, lines, grid)?;
        let (bx, by) = area.get_base_pixel();
        let style = text_style(LABEL_SIZE).pos(Pos::new(HPos::Right, VPos::Center));
        for (u, label) in &ticks {
            let (px, py) = chart.backend_coord(&(x.start, *u));
            let (px, py) = (px - bx, py - by);
            area.draw(&Text::new(label.clone(), (px - 8, py), style.clone()))
                .map_err(draw_err)?;
            area.draw(&PathElement::new(vec![(px - 5, py), (px, py)], BLACK))
                .map_err(draw_err)?;
        }
        if let Some(cap) = self.cap {
            let dash = ShapeStyle::from(&RGBColor(110, 110, 110)).stroke_width(1);
            chart
                .draw_series(std::iter::once(plotters::element::DashedPathElement::new(
                    vec![(x.start, cap), (x.end, cap)],
                    6,
                    4,
                    dash,
                )))
                .map_err(draw_err)?;
            let (px, py) = chart.backend_coord(&(x.start, cap));
            let note = text_style(LABEL_SIZE - 2).pos(Pos::new(HPos::Left, VPos::Bottom));
            area.draw(&Text::new(
                "log scale above",
                (px - bx + 4, py - by - 3),
                note,
            ))
            .map_err(draw_err)?;
        }
        Ok(())
    }
}

/// Up to about `n` ticks from `lo` to `hi` at 1, 2 or 5 times a power of ten, labelled with
/// the decimals of their step.
fn linear_ticks(lo: f64, hi: f64, n: usize) -> Vec<(f64, String)> {
    let span = hi - lo;
    if !(span > 0.0 && span.is_finite()) {
        return vec![(lo, short(lo))];
    }
    let raw = span / n.max(1) as f64;
    let power = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * power)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * power);
    let decimals = (-step.log10().floor()).clamp(0.0, 9.0) as usize;
    let first = (lo / step).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last)
        .map(|k| {
            let v = k as f64 * step;
            let v = if v.abs() < 1e-12 * step { 0.0 } else { v };
            (v, format!("{v:.decimals$}"))
        })
        .collect()
}

/// A short label for a tick value: no trailing zeros.
pub(super) fn short(v: f64) -> String {
    let s = super::fmt_num(v);
    if s.contains('.') && !s.contains('e') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plot_axis_is_linear_over_the_whole_range_when_curves_are_alike() {
        // Equal torques peaking at 1.42 beside an exact optimum of 0.45: all shown.
        let axis = ValueAxis::fit(0.0, &[1.42, 0.45, 0.6], None);
        assert_eq!(axis.cap(), None);
        let (lo, hi) = axis.range();
        assert!(lo == 0.0 && hi >= 1.42, "{lo} {hi}");
        assert_eq!(axis.at(1.42), 1.42);
    }

    #[test]
    fn plot_axis_breaks_above_the_others_when_one_curve_needs_far_more() {
        let axis = ValueAxis::fit(0.0, &[0.5, 0.9, 128.0], None);
        let cap = axis.cap().unwrap_or(f64::NAN);
        assert!((cap - 1.125).abs() < 1e-12, "{cap}");
        let (_, top) = axis.range();
        // Monotonic, continuous at the cap, the peak inside the chart.
        assert_eq!(axis.at(cap), cap);
        assert!(axis.at(2.0) > cap && axis.at(128.0) < top && axis.at(128.0) > axis.at(100.0));
        let labels: Vec<String> = axis.ticks().into_iter().map(|t| t.1).collect();
        assert!(labels.contains(&"100".to_string()), "{labels:?}");
        assert!(labels.contains(&"1.0".to_string()), "{labels:?}");
        // A single curve with one spike far above its typical values.
        assert!(ValueAxis::fit(0.0, &[40.0], Some(0.5)).cap().is_some());
        assert!(ValueAxis::fit(0.0, &[0.6], Some(0.5)).cap().is_none());
    }

    #[test]
    fn plot_axis_keeps_negative_values_and_survives_no_data() {
        let axis = ValueAxis::fit(-0.2, &[0.3], None);
        assert!(axis.range().0 < -0.2 && axis.range().1 >= 0.3);
        assert_eq!(ValueAxis::fit(0.0, &[], None).range(), (0.0, 1.0));
        assert_eq!(linear_ticks(0.0, 1.0, 5).len(), 6);
    }
}
