//! Plane geometry for the pictures: polylines clipped to a box (plotters clamps each point to
//! the plotting area instead, which bends a line along the border), and the outline of a part
//! as a rounded convex hull, which never turns back on itself (a reversal in a thick polyline
//! becomes a long spike in the PNG renderer).

/// A point in data coordinates.
pub(super) type Point = (f64, f64);

/// The parameters `(t0, t1)` of the part of the segment `a`-`b` inside the box
/// `[x.0, x.1] x [y.0, y.1]` (Liang-Barsky), none when it misses the box.
fn clip_segment(a: Point, b: Point, x: (f64, f64), y: (f64, f64)) -> Option<(f64, f64)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (p, q) in [
        (-dx, a.0 - x.0),
        (dx, x.1 - a.0),
        (-dy, a.1 - y.0),
        (dy, y.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

/// Splits a polyline into runs of finite points and clips each to the box
/// `[x.0, x.1] x [y.0, y.1]`: the pieces inside, each of two points or more.
pub(super) fn clip_to_box(points: &[Point], x: (f64, f64), y: (f64, f64)) -> Vec<Vec<Point>> {
    fn flush(cur: &mut Vec<Point>, out: &mut Vec<Vec<Point>>) {
        if cur.len() >= 2 {
            out.push(std::mem::take(cur));
        } else {
            cur.clear();
        }
    }
    let finite = |p: &Point| p.0.is_finite() && p.1.is_finite();
    let mut out = Vec::new();
    let mut cur: Vec<Point> = Vec::new();
    let mut prev: Option<Point> = None;
    for &p in points {
        if !finite(&p) {
            flush(&mut cur, &mut out);
            prev = None;
            continue;
        }
        if let Some(a) = prev {
            match clip_segment(a, p, x, y) {
                Some((t0, t1)) => {
                    let at = |t: f64| (a.0 + t * (p.0 - a.0), a.1 + t * (p.1 - a.1));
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
        prev = Some(p);
    }
    flush(&mut cur, &mut out);
    out
}

/// The convex hull of `points` counter-clockwise, without repeated or collinear vertices
/// (Andrew's monotone chain, O(n log n)); NaN points are skipped.
pub(super) fn convex_hull(points: &[Point]) -> Vec<Point> {
    let mut p: Vec<Point> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross =
        |o: Point, a: Point, b: Point| (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0);
    let mut hull: Vec<Point> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Point>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        // The last point of each chain is the first of the other.
        hull.pop();
    }
    hull
}

/// The outline of a part through `points` (its joints): the convex hull of the points each
/// widened to a regular octagon of radius `r`, closed (the first point repeated at the end).
/// Every turn is of 45 degrees or less, so that the outline never reverses, whatever the
/// points (one, two, collinear, coincident). Empty when no point is finite or `r <= 0`.
pub(super) fn rounded_hull(points: &[Point], r: f64) -> Vec<Point> {
    if !(r > 0.0 && r.is_finite()) {
        return Vec::new();
    }
    let octagon: Vec<Point> = (0..8)
        .map(|k| {
            let a = std::f64::consts::FRAC_PI_4 * (f64::from(k) + 0.5);
            (r * a.cos(), r * a.sin())
        })
        .collect();
    let widened: Vec<Point> = points
        .iter()
        .flat_map(|&(x, y)| octagon.iter().map(move |&(dx, dy)| (x + dx, y + dy)))
        .collect();
    let mut hull = convex_hull(&widened);
    if let Some(&first) = hull.first() {
        hull.push(first);
    }
    hull
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    const ALL: (f64, f64) = (f64::NEG_INFINITY, f64::INFINITY);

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
        let runs = clip_to_box(&pts, ALL, (0.0, 1.0));
        assert_eq!(runs.len(), 3);
        assert_eq!(runs[0], vec![(0.0, 0.5), (0.5, 1.0)]);
        assert_eq!(runs[1], vec![(1.5, 1.0), (2.0, 0.5)]);
        assert_eq!(runs[2], vec![(4.0, 0.2), (5.0, 0.4)]);
    }

    #[test]
    fn plot_clip_keeps_every_point_inside_the_box() {
        // A segment crossing the box from corner to corner, one outside it entirely.
        let runs = clip_to_box(
            &[(-1.0, -1.0), (2.0, 2.0), (3.0, 5.0)],
            (0.0, 1.0),
            (0.0, 1.0),
        );
        assert_eq!(runs, vec![vec![(0.0, 0.0), (1.0, 1.0)]]);
        let inside = clip_to_box(&[(0.2, 0.2), (0.8, 0.3)], (0.0, 1.0), (0.0, 1.0));
        assert_eq!(inside, vec![vec![(0.2, 0.2), (0.8, 0.3)]]);
    }

    /// The largest turn between consecutive segments of a closed polyline, in degrees.
    fn largest_turn(closed: &[Point]) -> f64 {
        crate::plot::svg::turns(closed)
            .into_iter()
            .fold(0.0, f64::max)
    }

    #[test]
    fn plot_outlines_are_closed_and_never_reverse() {
        let cases: [&[Point]; 5] = [
            &[(0.0, 0.0)],
            &[(0.0, 0.0), (1.0, 0.0)],
            // Collinear with the middle joint: sorted by angle this went back and forth.
            &[(0.0, 0.0), (0.5, 0.0), (1.0, 0.0)],
            // A flat triangle (a tilted bogie seen from the side): needle-sharp corners.
            &[(0.0, 0.0), (0.5, 0.01), (1.0, 0.0), (1.0, 0.0)],
            &[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (0.4, 0.6)],
        ];
        for points in cases {
            let outline = rounded_hull(points, 0.02);
            assert!(outline.len() >= 9, "{points:?}");
            assert_eq!(outline.first(), outline.last(), "{points:?} not closed");
            let turn = largest_turn(&outline);
            assert!(turn <= 45.0 + 1e-9, "{points:?}: a turn of {turn} degrees");
            // Every joint is inside the outline's bounding box.
            let (lo_x, hi_x) = super::super::extent(outline.iter().map(|p| p.0));
            let (lo_y, hi_y) = super::super::extent(outline.iter().map(|p| p.1));
            for &(x, y) in points {
                assert!(x > lo_x && x < hi_x && y > lo_y && y < hi_y, "{points:?}");
            }
        }
        assert!(rounded_hull(&[(f64::NAN, 0.0)], 0.02).is_empty());
        assert!(rounded_hull(&[(0.0, 0.0)], 0.0).is_empty());
    }

    #[test]
    fn plot_convex_hull_drops_inner_and_collinear_points() {
        let hull = convex_hull(&[(0.0, 0.0), (2.0, 0.0), (1.0, 0.0), (1.0, 1.0), (1.0, 0.2)]);
        assert_eq!(hull, vec![(0.0, 0.0), (2.0, 0.0), (1.0, 1.0)]);
    }
}
