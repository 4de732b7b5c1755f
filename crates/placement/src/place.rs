//! Placement on a terrain: Newton's method on the wheels' gaps over the root's height, its
//! attitude and the independent joint angles, with the loops closed at every step; and the
//! settling of a rover whose lifted wheels free a motion (`settle`).

pub use crate::placed::{
    MAX_STATIONS, PlaceFailure, Placement, Station, Touch, Unreachable, WheelPlacement,
};
use crate::reach::reachable;
use crate::rover::{Evaluation, Rover};
use nalgebra::{Matrix3, Vector3};
use quasistatic_model::{Model, State};
use quasistatic_terrain::{Terrain, Wheel, WheelContact};

/// Largest wheel gap (m) of a placed rover.
pub const GAP_TOLERANCE: f64 = 1e-11;
/// Iteration limit of one placement.
const MAX_ITERATIONS: usize = 60;
/// Largest change of an angle in one Newton step (rad): keeps the iteration on the loops'
/// assembly branch and away from far-off solutions.
const MAX_ANGLE_STEP: f64 = 0.25;

/// The numbers of the rover at one point `u` of the unknowns.
pub(crate) struct Snapshot {
    pub(crate) state: State,
    pub(crate) rotation: Matrix3<f64>,
    pub(crate) translation: Vector3<f64>,
    pub(crate) eval: Evaluation,
    pub(crate) contacts: Vec<WheelContact>,
    /// d(world point of body point p)/du applied per wheel centre: rows per wheel, columns per
    /// unknown.
    pub(crate) d_centres: Vec<Vec<Vector3<f64>>>,
    /// The same for the centres of mass: per part, per unknown.
    pub(crate) d_coms: Vec<Vec<Vector3<f64>>>,
    /// Derivatives of each moving angle with respect to the unknowns.
    pub(crate) d_moving: Vec<Vec<f64>>,
}

/// Writes the unknowns `u` into a copy of `base`, closes the loops and evaluates everything.
pub(crate) fn snapshot(
    model: &Model,
    rover: &Rover,
    terrain: &Terrain,
    station: Station,
    base: &State,
    u: &[f64],
) -> Result<Snapshot, PlaceFailure> {
    let mut state = base.clone();
    let na = rover.attitude.len();
    for (k, (var, _)) in rover.attitude.iter().enumerate() {
        state.values[*var] = u[1 + k];
    }
    for (k, var) in rover.coordinates.iter().enumerate() {
        state.values[*var] = u[1 + na + k];
    }
    let (_, sensitivities) = model
        .close_with_sensitivities(&mut state)
        .map_err(|source| PlaceFailure::Loops {
            station: None,
            source,
        })?;
    let eval = rover.evaluate(&state);
    let (rotation, d_rotation) = rover.world_rotation(&state, station.heading);
    let translation = Vector3::new(station.x, station.y, u[0]);
    let n = rover.unknowns();
    // Derivatives of the moving angles with respect to the unknowns: unit for the independent
    // coordinates, the closure's sensitivities for the dependent ones.
    let mut d_moving = vec![vec![0.0; n]; rover.moving.len()];
    for (m, var) in rover.moving.iter().enumerate() {
        if let Some(c) = rover.coordinates.iter().position(|v| v == var) {
            d_moving[m][1 + na + c] = 1.0;
        }
    }
    for (g, s) in model.closure().groups.iter().zip(&sensitivities) {
        for (r, dep) in g.dependent.iter().enumerate() {
            let Some(m) = rover.moving.iter().position(|v| v == dep) else {
                continue;
            };
            for (c, ind) in g.independent.iter().enumerate() {
                if let Some(k) = rover.coordinates.iter().position(|v| v == ind) {
                    d_moving[m][1 + na + k] += s[r][c];
                }
            }
        }
    }
    let world_derivatives = |p: &Vector3<f64>, dp: &dyn Fn(usize) -> Vector3<f64>| {
        let mut out = vec![Vector3::zeros(); n];
        out[0] = Vector3::z();
        for k in 0..na {
            out[1 + k] = d_rotation[k] * p;
        }
        for (m, dm) in d_moving.iter().enumerate() {
            let local = rotation * dp(m);
            for (col, w) in dm.iter().enumerate() {
                if *w != 0.0 {
                    out[col] += local * *w;
                }
            }
        }
        out
    };
    let d_centres: Vec<Vec<Vector3<f64>>> = (0..rover.wheels.len())
        .map(|i| world_derivatives(&eval.centres[i], &|m| eval.d_centres[m][i]))
        .collect();
    let d_coms: Vec<Vec<Vector3<f64>>> = (0..rover.masses.len())
        .map(|i| world_derivatives(&eval.coms[i], &|m| eval.d_coms[m][i]))
        .collect();
    let forward = rotation * Vector3::x();
    let mut contacts = Vec::with_capacity(rover.wheels.len());
    for (i, w) in rover.wheels.iter().enumerate() {
        let c = rotation * eval.centres[i] + translation;
        let a = rotation * eval.axles[i];
        let wheel = Wheel {
            centre: c.into(),
            axle: a.into(),
            radius: w.radius,
            forward: forward.into(),
        };
        let contact = vertical_contact(terrain, wheel).map_err(|source| PlaceFailure::Terrain {
            contact: w.contact.clone(),
            station: None,
            source,
        })?;
        contacts.push(contact);
    }
    Ok(Snapshot {
        state,
        rotation,
        translation,
        eval,
        contacts,
        d_centres,
        d_coms,
        d_moving,
    })
}

/// Smallest vertical component of a contact normal for which the gap is measured vertically.
const STEEP: f64 = 0.2;

/// The wheel's contact, with its gap measured vertically: how far the wheel must come down to
/// touch (negative: go up). The vertical gap has the same zeros as the distance to the
/// terrain, but it is monotone in the height and smooth through penetration, where the
/// distance's nearest point jumps between a step's edge and its faces, which stalls Newton's
/// method. Against a steep face (a normal within about 80 degrees of horizontal) the distance
/// is kept. The contact's `gap` and `gradient` are replaced; its point, normal and angle are
/// those of the touching position.
fn vertical_contact(
    terrain: &Terrain,
    mut wheel: Wheel,
) -> Result<WheelContact, quasistatic_terrain::TerrainError> {
    let first = terrain.contact(&wheel)?;
    let z0 = wheel.centre[2];
    // Bracket the touching height: the gap never decreases as the wheel goes up.
    let (mut lo, mut hi) = (f64::NAN, f64::NAN);
    let mut t = -first.gap / first.normal[2].max(STEEP);
    let mut contact = first;
    for _ in 0..60 {
        if contact.gap.abs() <= 1e-13 {
            break;
        }
        if contact.gap < 0.0 {
            lo = t;
        } else {
            hi = t;
        }
        let newton = t - contact.gap / contact.normal[2].max(STEEP);
        t = if (lo.is_nan() || newton > lo) && (hi.is_nan() || newton < hi) {
            newton
        } else {
            0.5 * (lo + hi)
        };
        wheel.centre[2] = z0 + t;
        contact = terrain.contact(&wheel)?;
    }
    // The height of the centre above its touching height.
    let gap = -t;
    let n = contact.normal;
    if n[2] >= STEEP {
        // Along the touching positions n · dc = 0, so the touching height H(x, y) has slopes
        // -n_x/n_z and -n_y/n_z, and the vertical gap z - H has this gradient.
        contact.gradient = [n[0] / n[2], n[1] / n[2], 1.0];
        contact.gap = gap;
    } else {
        wheel.centre[2] = z0;
        contact = terrain.contact(&wheel)?;
    }
    Ok(contact)
}

/// The gaps of the wheels `active` and their Jacobian rows.
pub(crate) fn gaps(snap: &Snapshot, active: &[usize]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let f = active.iter().map(|&i| snap.contacts[i].gap).collect();
    let j = active
        .iter()
        .map(|&i| {
            let g = Vector3::from(snap.contacts[i].gradient);
            snap.d_centres[i].iter().map(|d| g.dot(d)).collect()
        })
        .collect();
    (f, j)
}

/// Solves the square system `J x = b` (row-major `J`); `None` when it is singular.
pub(crate) fn solve_square(j: &[Vec<f64>], b: &[f64]) -> Option<Vec<f64>> {
    use faer::linalg::solvers::Solve;
    let n = b.len();
    if j.len() != n || j.iter().any(|r| r.len() != n) {
        return None;
    }
    let m = faer::Mat::<f64>::from_fn(n, n, |r, c| j[r][c]);
    let rhs = faer::Mat::<f64>::from_fn(n, 1, |r, _| b[r]);
    let x = m.full_piv_lu().solve(&rhs);
    let out: Vec<f64> = (0..n).map(|r| x[(r, 0)]).collect();
    out.iter().all(|v| v.is_finite()).then_some(out)
}

/// The largest magnitude of `v`; NaN when any entry is NaN (so that a NaN iterate is never
/// taken for a converged one).
pub(crate) fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(
        0.0f64,
        |a, x| if x.is_nan() { f64::NAN } else { a.max(x.abs()) },
    )
}

/// The merit of a Newton iterate: the Euclidean norm of the gaps (smooth where the gaps are,
/// unlike the largest one).
fn merit(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Limits a Newton step: angles change by at most [`MAX_ANGLE_STEP`], the height by at most
/// a tenth of a metre. Returns the factor the step was scaled by (1 when it was within).
pub(crate) fn limit_step(step: &mut [f64]) -> f64 {
    let mut scale: f64 = 1.0;
    for (k, s) in step.iter().enumerate() {
        let cap = if k == 0 { 0.1 } else { MAX_ANGLE_STEP };
        if s.abs() > cap {
            scale = scale.min(cap / s.abs());
        }
    }
    for s in step.iter_mut() {
        *s *= scale;
    }
    scale
}

/// Backtracking along a Newton step: `try_at(t)` evaluates the step scaled by `t` (1, 1/2,
/// 1/4, ... twenty times) and gives its merit with what the caller keeps; the first merit
/// below `norm` wins. `None` when no fraction improves.
pub(crate) fn backtrack<T>(
    norm: f64,
    mut try_at: impl FnMut(f64) -> Option<(f64, T)>,
) -> Option<(f64, T)> {
    let mut t = 1.0;
    for _ in 0..20 {
        if let Some((merit, kept)) = try_at(t)
            && merit < norm
        {
            return Some((merit, kept));
        }
        t *= 0.5;
    }
    None
}

/// The unknowns of a state: its height `z` and its attitude and coordinate values.
pub(crate) fn unknowns_of(rover: &Rover, state: &State, z: f64) -> Vec<f64> {
    let mut u = vec![z];
    u.extend(rover.attitude.iter().map(|(k, _)| state.values[*k]));
    u.extend(rover.coordinates.iter().map(|k| state.values[*k]));
    u
}

/// Places the rover at `station` with every wheel on the terrain, starting from `start`
/// (a state and a height: the previous placement along a sweep, or `None` for a cold start at
/// the model's default angles).
pub fn place(
    model: &Model,
    rover: &Rover,
    terrain: &Terrain,
    station: Station,
    start: Option<(&State, f64)>,
) -> Result<Placement, PlaceFailure> {
    if rover.planar && station.heading != 0.0 {
        return Err(PlaceFailure::PlanarHeading {
            heading: station.heading,
        });
    }
    let direct = place_from(model, rover, terrain, station, start);
    if start.is_some() || !matches!(direct, Err(PlaceFailure::NoConvergence { .. })) {
        return direct;
    }
    // A cold start can stall where a wheel must climb an edge: approach the station from
    // behind, and then from ahead (where the wheel is already up), placing every quarter of
    // a wheel radius with warm starts.
    let r = rover.max_wheel_radius();
    let (sin, cos) = station.heading.sin_cos();
    // Where an approach reaches the station only in an impossible pose, that is the reason
    // to report, rather than the cold start's stall.
    let mut unreachable = None;
    for back in [2.0, 4.0, -2.0, -4.0, 8.0, -8.0] {
        let mut previous: Option<Placement> = None;
        let steps = (4.0 * f64::abs(back)) as usize;
        let mut ok = true;
        for k in (0..=steps).rev() {
            let d = back * r * k as f64 / steps as f64;
            let st = Station {
                x: station.x - d * cos,
                y: station.y - d * sin,
                heading: station.heading,
            };
            let warm = previous.as_ref().map(|p| (&p.state, p.z));
            match place_from(model, rover, terrain, st, warm) {
                Ok(p) => previous = Some(p),
                Err(e) => {
                    if k == 0 && matches!(e, PlaceFailure::Unreachable { .. }) {
                        unreachable = Some(e);
                    }
                    ok = false;
                    break;
                }
            }
        }
        if ok && let Some(mut p) = previous {
            p.station = station;
            return Ok(p);
        }
    }
    unreachable.map_or(direct, Err)
}

/// One Newton placement from `start` (or the defaults).
fn place_from(
    model: &Model,
    rover: &Rover,
    terrain: &Terrain,
    station: Station,
    start: Option<(&State, f64)>,
) -> Result<Placement, PlaceFailure> {
    let all: Vec<usize> = (0..rover.wheels.len()).collect();
    let (base, mut u) = match start {
        Some((s, z)) => (s.clone(), unknowns_of(rover, s, z)),
        None => {
            let s = model.default_state();
            let mut u = unknowns_of(rover, &s, 0.0);
            // Cold start: lift or lower the rover so that its wheels' mean gap is zero.
            let snap = snapshot(model, rover, terrain, station, &s, &u)?;
            let (f, _) = gaps(&snap, &all);
            u[0] = -f.iter().sum::<f64>() / f.len().max(1) as f64;
            (s, u)
        }
    };
    let mut snap = snapshot(model, rover, terrain, station, &base, &u)?;
    let (mut f, mut j) = gaps(&snap, &all);
    let mut norm = merit(&f);
    let mut iterations = 0;
    // Far from the origin (flat ground at z = 2e5 m) a gap of 1e-11 m is below the rounding
    // of the heights themselves: the tolerance grows with the height to a few ulps.
    let tolerance = GAP_TOLERANCE.max(8.0 * f64::EPSILON * u[0].abs());
    while max_abs(&f) > tolerance {
        if iterations >= MAX_ITERATIONS {
            return Err(PlaceFailure::NoConvergence { gap: norm });
        }
        iterations += 1;
        let Some(mut step) = solve_square(&j, &f) else {
            return Err(PlaceFailure::NoConvergence { gap: norm });
        };
        limit_step(&mut step);
        let accepted = backtrack(norm, |t| {
            let trial: Vec<f64> = u.iter().zip(&step).map(|(a, s)| a - t * s).collect();
            let s = snapshot(model, rover, terrain, station, &snap.state, &trial).ok()?;
            let (tf, tj) = gaps(&s, &all);
            Some((merit(&tf), (trial, s, tf, tj)))
        });
        let Some((tn, (trial, s, tf, tj))) = accepted else {
            return Err(PlaceFailure::NoConvergence { gap: norm });
        };
        (u, snap, f, j, norm) = (trial, s, tf, tj, tn);
    }
    let placement = finish(model, rover, station, snap, &u, iterations, &[]);
    reachable(model, terrain, &placement)?;
    Ok(placement)
}

/// The placement from a converged snapshot: contact angles written into the state, wheels and
/// events listed. `lifted` wheels keep their geometric contact angle (the nearest point).
pub(crate) fn finish(
    model: &Model,
    rover: &Rover,
    station: Station,
    snap: Snapshot,
    u: &[f64],
    iterations: usize,
    lifted: &[usize],
) -> Placement {
    let mut state = snap.state;
    let mut wheels = Vec::with_capacity(rover.wheels.len());
    let mut events = Vec::new();
    for (i, w) in rover.wheels.iter().enumerate() {
        let c = &snap.contacts[i];
        let is_lifted = lifted.contains(&i);
        // A wheel in a corner takes its foremost point as its contact, whichever point is
        // nearer by rounding, and keeps the rearmost as its second point.
        let touching = c.touching();
        let corner = match (touching.first(), touching.last()) {
            (Some(rear), Some(front)) if touching.len() > 1 && !is_lifted => Some((rear, front)),
            _ => None,
        };
        let (point, angle) = match corner {
            Some((_, front)) => (Vector3::from(front.point), front.angle),
            None => (Vector3::from(c.point), c.angle),
        };
        state.values[w.angle_var] = angle;
        if c.touching_count() > 1 && !is_lifted {
            events.push(format!(
                "the wheel of contact `{}` touches the terrain at {} points",
                w.contact,
                c.touching_count()
            ));
        }
        wheels.push(WheelPlacement {
            contact: w.contact.clone(),
            centre: snap.rotation * snap.eval.centres[i] + snap.translation,
            axle: (snap.rotation * snap.eval.axles[i]).normalize(),
            radius: w.radius,
            point,
            angle,
            gap: c.gap,
            touching: c.touching_count(),
            lifted: is_lifted,
            behind: corner.map(|(rear, _)| Touch {
                point: Vector3::from(rear.point),
                angle: rear.angle,
            }),
        });
    }
    let closure_residual = model.closure().residual(&state);
    Placement {
        station,
        state,
        z: u[0],
        rotation: snap.rotation,
        wheels,
        iterations,
        closure_residual,
        events,
    }
}

#[cfg(test)]
mod tests {
    use super::Station;

    #[test]
    fn stations_along_a_path_include_both_ends_and_refuse_bad_ranges() {
        let s = Station::along(0.0, 0.3, 0.1, 0.2, 0.5);
        assert_eq!(s.len(), 4, "0.3 is reached despite rounding");
        assert!((s[3].x - 0.3).abs() < 1e-12 && s.iter().all(|s| s.y == 0.2 && s.heading == 0.5));
        assert_eq!(Station::along(0.5, 0.5, 0.1, 0.0, 0.0).len(), 1);
        assert!(Station::along(1.0, 0.0, 0.1, 0.0, 0.0).is_empty());
        assert!(Station::along(0.0, 1.0, 0.0, 0.0, 0.0).is_empty());
        assert!(Station::along(0.0, f64::NAN, 0.1, 0.0, 0.0).is_empty());
        assert_eq!(Station::count_along(0.0, 1.0, 0.25), 5.0);
        // Past the bound nothing is allocated (it was a capacity-overflow panic).
        assert!(Station::along(0.0, 1e12, 1e-6, 0.0, 0.0).is_empty());
    }

    /// `?` takes a placement failure into `Box<dyn Error>` (it was no `std::error::Error`).
    #[test]
    fn a_place_failure_is_a_std_error() {
        fn fails() -> Result<(), Box<dyn std::error::Error>> {
            Err(super::PlaceFailure::NoConvergence { gap: 0.25 })?;
            Ok(())
        }
        let message = fails().err().map(|e| e.to_string()).unwrap_or_default();
        assert!(message.contains("2.500e-1 m"), "{message}");
    }
}
