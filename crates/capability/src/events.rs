//! Sweeps that do not miss a peak between samples: where a wheel's contact point jumps between
//! two positions (it reaches a step's edge, lands on its top, leaves the ground), the jump is
//! located by bisection on the station and the positions just before and just after it are
//! evaluated too; and the largest friction to drive on is searched between the neighbours of
//! the best sample (golden section), so that a smooth peak is not missed either.

use quasistatic_placement::{
    PlaceFailure, PositionReport, Station, Traversal, TraverseReport, place,
};

/// Bisection steps that locate an event (the interval shrinks by 2^-EVENT_STEPS, or until it
/// is a few ulps of the station wide). The position just after an event stands for the
/// one-sided limit there, where the required friction peaks (a wheel meeting an edge): at
/// 2^-12 of the spacing it missed the peak by 5e-5 relative on ThreeWheels, at 2^-52 the pose
/// is the event's to the placement's own tolerance.
const EVENT_STEPS: usize = 52;

/// How far past the located jump the position just after it is placed, m: half the band in
/// which a rim counts as touching a point ([`quasistatic_terrain::TOUCH_TOLERANCE`]). The
/// bisection stops where the first wheel's second point enters that band, at its edge; a
/// wheel that reaches its corner at the same station (the other of a symmetric pair) is then
/// at the same edge, in or out of it by rounding. Half a band further, both are inside it.
const PAST_JUMP: f64 = 0.5 * quasistatic_terrain::TOUCH_TOLERANCE;

/// The contact points of a placement, in wheel order.
fn points(p: &quasistatic_placement::Placement) -> Vec<Vec<f64>> {
    p.wheels
        .iter()
        .map(|w| vec![w.point.x, w.point.y, w.point.z])
        .collect()
}

/// The contact points of a reported position (empty where it was not placed).
fn reported_points(p: &PositionReport) -> Vec<Vec<f64>> {
    p.contacts.values().map(|c| c.point.clone()).collect()
}

/// True when some contact point moved by more than `limit` (vectors of 2 or 3 components).
fn jumped(a: &[Vec<f64>], b: &[Vec<f64>], limit: f64) -> bool {
    a.len() != b.len()
        || a.iter().zip(b).any(|(p, q)| {
            let d = p
                .iter()
                .zip(q)
                .map(|(x, y)| (x - y).powi(2))
                .sum::<f64>()
                .sqrt();
            d > limit
        })
}

/// The placement warm start of a reported position: its state and height.
fn warm_start(t: &Traversal, p: &PositionReport) -> Option<(quasistatic_model::State, f64)> {
    let mut state = t.model().default_state();
    for (name, v) in &p.state {
        state.set(name, *v).ok()?;
    }
    Some((state, p.z?))
}

/// Sweeps `stations` (in path order, evenly spaced) with `t`, and adds, for every pair of
/// neighbours between which a contact point moves by more than twice the spacing plus a
/// tenth of a wheel radius, the position just after the jump, located to
/// a few ulps of the station (see `EVENT_STEPS`). The added positions keep the path order.
pub fn sweep_with_events(
    t: &Traversal,
    stations: &[Station],
    progress: &(dyn Fn() + Sync),
) -> Result<TraverseReport, PlaceFailure> {
    let mut report = t.run(stations, progress)?;
    if stations.len() < 2 {
        return Ok(report);
    }
    let spacing = (stations[1].x - stations[0].x).abs();
    let radius = t.rover().max_wheel_radius();
    let limit = 2.0 * spacing + 0.1 * radius;
    // The jumps between neighbouring stations, each bisected on its own: on the
    // traversal's threads, the positions kept in path order.
    let jumps: Vec<usize> = (1..report.positions.len())
        .filter(|&k| {
            let (a, b) = (&report.positions[k - 1], &report.positions[k]);
            !a.contacts.is_empty()
                && !b.contacts.is_empty()
                && jumped(&reported_points(a), &reported_points(b), limit)
        })
        .collect();
    let positions = &report.positions;
    let extra: Vec<PositionReport> = t.settings().parallelism.install(|| {
        use rayon::prelude::*;
        jumps
            .par_iter()
            .map(|&k| around_jump(t, stations, &positions[k - 1], k, limit))
            .collect::<Vec<_>>()
            .into_iter()
            .flatten()
            .collect()
    });
    report.positions.extend(extra);
    sort(&mut report.positions);
    let peaks = refine_peaks(t, stations[0], &report.positions);
    if !peaks.is_empty() {
        report.positions.extend(peaks);
        sort(&mut report.positions);
    }
    report.summary = t.summary(&report.positions);
    Ok(report)
}

/// The positions just before and just after the jump between stations `k - 1` (whose report
/// is `before`) and `k`, located by bisection on the station: none where the bisection finds
/// no placement past the jump.
fn around_jump(
    t: &Traversal,
    stations: &[Station],
    before: &PositionReport,
    k: usize,
    limit: f64,
) -> Vec<PositionReport> {
    let mut extra = Vec::new();
    let Some((state, z)) = warm_start(t, before) else {
        return Vec::new();
    };
    let station = stations[k - 1];
    let Ok(first) = place(
        t.model(),
        t.rover(),
        t.terrain(),
        station,
        Some((&state, z)),
    ) else {
        return Vec::new();
    };
    // Bisect: `lo` keeps the contacts of the earlier position; `hi` is past the jump.
    let (mut lo, mut hi_x) = (first, stations[k].x);
    let mut hi: Option<quasistatic_placement::Placement> = None;
    for _ in 0..EVENT_STEPS {
        let mid = Station {
            x: 0.5 * (lo.station.x + hi_x),
            ..lo.station
        };
        if mid.x <= lo.station.x || mid.x >= hi_x {
            break;
        }
        let Ok(m) = place(
            t.model(),
            t.rover(),
            t.terrain(),
            mid,
            Some((&lo.state, lo.z)),
        ) else {
            hi_x = mid.x;
            continue;
        };
        if jumped(&points(&lo), &points(&m), limit) {
            hi_x = mid.x;
            hi = Some(m);
        } else {
            lo = m;
        }
    }
    if let Some(h) = hi {
        // Inside the touching band rather than on its edge (see `PAST_JUMP`), where the
        // placement there succeeds and is still short of the next station.
        let inside = Station {
            x: h.station.x + PAST_JUMP,
            ..h.station
        };
        let h = match (inside.x < stations[k].x).then(|| {
            place(
                t.model(),
                t.rover(),
                t.terrain(),
                inside,
                Some((&h.state, h.z)),
            )
        }) {
            Some(Ok(past)) => past,
            _ => h,
        };
        // Both one-sided limits: the friction can peak on either side of the jump (a
        // wheel meeting an edge peaks after it, one reaching the top of a face before).
        if lo.station.x > stations[k - 1].x {
            let mut before = t.position(lo.station, Ok(lo));
            before
                .events
                .push("a contact point jumps just after this position".into());
            extra.push(before);
        }
        let mut p = t.position(h.station, Ok(h));
        p.events
            .push("a contact point jumps just before this position".into());
        extra.push(p);
    }
    extra
}

fn sort(positions: &mut [PositionReport]) {
    positions.sort_by(|p, q| p.s.partial_cmp(&q.s).unwrap_or(std::cmp::Ordering::Equal));
}

/// Golden-section steps of a peak's search: the bracket of two spacings shrinks to 0.618^24,
/// about 1e-5 of it, where a smooth peak's value is off by about 1e-10 of its curvature.
const PEAK_STEPS: usize = 24;

/// For every chain, the largest friction to drive through a position is searched between the
/// neighbours of the best sampled one (a golden-section search on the station, maximising),
/// so that the supremum along the path does not depend on where the samples fall: a quarter
/// of a wheel radius apart the Shrimp's sweep over a step of two radii missed its peak by
/// 3.5%. `path` gives the stations' `y` and heading. Returns the best position found per chain where it beats the samples.
fn refine_peaks(t: &Traversal, path: Station, positions: &[PositionReport]) -> Vec<PositionReport> {
    let mut found: Vec<PositionReport> = Vec::new();
    for quasistatic_placement::NamedChain { name, .. } in t.chains() {
        let figure = |p: &PositionReport| p.strategy(name).and_then(|s| s.passing_mu());
        let values: Vec<Option<f64>> = positions.iter().map(figure).collect();
        let Some((k, best)) = values
            .iter()
            .enumerate()
            .filter_map(|(k, v)| v.map(|v| (k, v)))
            .filter(|&(k, _)| k > 0 && k + 1 < positions.len())
            .max_by(|a, b| a.1.total_cmp(&b.1))
        else {
            continue;
        };
        if !(best > 0.0) || values[k - 1].is_none() || values[k + 1].is_none() {
            continue;
        }
        let Some((state, z)) = warm_start(t, &positions[k]) else {
            continue;
        };
        let evaluate = |x: f64| -> Option<(f64, PositionReport)> {
            let st = Station { x, ..path };
            let placed = place(t.model(), t.rover(), t.terrain(), st, Some((&state, z))).ok()?;
            let p = t.position(st, Ok(placed));
            Some((figure(&p)?, p))
        };
        let (mut a, mut b) = (positions[k - 1].s, positions[k + 1].s);
        let ratio = 0.5 * (5f64.sqrt() - 1.0);
        let mut c = b - ratio * (b - a);
        let mut d = a + ratio * (b - a);
        let mut fc = evaluate(c);
        let mut fd = evaluate(d);
        let mut top: Option<(f64, PositionReport)> = None;
        let keep = |top: &mut Option<(f64, PositionReport)>, v: &Option<(f64, PositionReport)>| {
            if let Some((f, p)) = v
                && top.as_ref().is_none_or(|(g, _)| f > g)
            {
                *top = Some((*f, p.clone()));
            }
        };
        keep(&mut top, &fc);
        keep(&mut top, &fd);
        for _ in 0..PEAK_STEPS {
            let (vc, vd) = (
                fc.as_ref().map_or(f64::NEG_INFINITY, |x| x.0),
                fd.as_ref().map_or(f64::NEG_INFINITY, |x| x.0),
            );
            if vc >= vd {
                (b, d, fd) = (d, c, fc);
                c = b - ratio * (b - a);
                fc = evaluate(c);
                keep(&mut top, &fc);
            } else {
                (a, c, fc) = (c, d, fd);
                d = a + ratio * (b - a);
                fd = evaluate(d);
                keep(&mut top, &fd);
            }
        }
        if let Some((f, mut p)) = top
            && f > best
        {
            p.events.push(format!(
                "the largest friction to drive on near here for `{name}`, located by a golden-section search between the neighbouring stations"
            ));
            found.push(p);
        }
    }
    found
}
