//! Lift-off: which wheels lift when no equilibrium keeps every `N_i >= n_min`, the models
//! without their contacts, and the settling of the motion a lifted wheel frees.
//!
//! The wheels that lift are those whose normal force stays below `n_min` at the least-violation
//! point of `{M U = R, N_i >= n_min}` (motor limits set aside: lift-off is about contact, not
//! about the motors). Their contacts are removed (a sub-model, built once per set of lifted
//! wheels), and the configuration settles: the unknowns of the placement move so that the
//! remaining wheels stay on the terrain and the weights and springs balance along every motion
//! the lifted wheels free (stationary potential energy under the remaining contacts, whose
//! multipliers are their normal forces). When no such balance exists the rover would tip over
//! or a suspension would swing: a status, not a result.

use crate::place::{
    GAP_TOLERANCE, Placement, Snapshot, backtrack, finish, gaps, limit_step, max_abs, snapshot,
    solve_square, unknowns_of,
};
use crate::report::PositionStatus;
use crate::submodel::LiftCache;
use crate::submodel::SubModel;
use quasistatic_model::Model;
use quasistatic_optimize::{Problem, SlipMeasure, least_violation};
use quasistatic_statics::ReductionPlan;
use quasistatic_terrain::Terrain;
use std::sync::Arc;

/// What lift-off works with: the rover's model, plan and placement structure, the terrain,
/// the sub-model cache and the normal force a wheel must be able to carry to stay down.
pub(crate) struct LiftContext<'a> {
    pub(crate) model: &'a Model,
    pub(crate) plan: &'a ReductionPlan,
    pub(crate) rover: &'a crate::Rover,
    pub(crate) terrain: &'a Terrain,
    pub(crate) lifts: &'a LiftCache,
    pub(crate) n_min: f64,
}

/// Largest normal force deficit (N) that still counts as `N_i >= n_min`.
pub(crate) const NORMAL_TOLERANCE: f64 = 1e-9;

/// The contacts whose normal force cannot reach `n_min` at `state`, or an empty list when an
/// equilibrium with every `N_i >= n_min` exists.
fn wheels_to_lift(
    model: &Model,
    plan: &ReductionPlan,
    state: &quasistatic_model::State,
    n_min: f64,
) -> Result<Vec<String>, String> {
    let reduced = plan.reduce(model, state).map_err(|e| e.to_string())?;
    let unknowns = &plan.equations().unknowns()[..plan.interest()];
    let space = reduced
        .solution_space(unknowns)
        .map_err(|e| e.to_string())?;
    if !space.consistent {
        return Err(format!(
            "the configuration is not a static equilibrium (residual {:.3e})",
            space.residual
        ));
    }
    // Motor limits set aside: far above the real ones, yet within the scale of the problem
    // (limits of 1e9 next to forces of a few newtons leave the LP badly conditioned).
    let largest = plan.motor_limits().iter().copied().fold(1.0, f64::max);
    let limits = vec![1e4 * largest; plan.motor_limits().len()];
    let problem = Problem::new(space, unknowns, &limits, n_min, SlipMeasure::Traction);
    let Some(lv) = least_violation(&problem) else {
        return Err("the least-violation program gave no point".into());
    };
    if lv.violation <= 0.0 {
        return Ok(Vec::new());
    }
    Ok(problem
        .wheels()
        .iter()
        .filter(|w| w.normal.at(&lv.z) < n_min - NORMAL_TOLERANCE)
        .map(|w| w.contact.clone())
        .collect())
}

/// What [`lift_off`] gives: the final placement and, when wheels lift or touch at two
/// points, the sub-model the statics run on (its state is [`SubModel::state`] of the
/// placement).
pub(crate) type Lifted = (Placement, Option<Arc<SubModel>>);

/// Lifts the wheels that must lift and settles the rest; on failure the status word, the
/// reason and the last placement.
///
/// With `corners`, a wheel that touches the terrain at two points (in a step's corner) has
/// both in the statics, its rearmost point as a second contact: the rover holding still. A
/// point whose normal force cannot reach `n_min` while the wheel's other point can is
/// released without moving the rover (the wheel still touches at the other); a wheel whose
/// points both fail lifts. Without `corners`, every wheel has its foremost point only: the
/// ground contact of a wheel in a corner is released, the lift-off condition of climbing the
/// step.
pub(crate) fn lift_off(
    t: &LiftContext,
    mut placement: Placement,
    corners: bool,
) -> Result<Lifted, (PositionStatus, String, Placement)> {
    let n_min = t.n_min;
    // Wheels that hang already (placed lifted because they cannot reach the terrain).
    let mut lifted: Vec<String> = placement
        .wheels
        .iter()
        .filter(|w| w.lifted)
        .map(|w| w.contact.clone())
        .collect();
    // Wheels in a corner whose foremost point, or whose rearmost point, carries no force.
    let mut front_released: Vec<String> = Vec::new();
    let mut rear_released: Vec<String> = Vec::new();
    let wheels = t.rover.wheels.len();
    for _ in 0..=2 * wheels {
        // The corners of the current placement (settling moves the wheels).
        let doubled: Vec<String> = if corners {
            placement
                .wheels
                .iter()
                .filter(|w| !w.lifted && w.behind.is_some() && !rear_released.contains(&w.contact))
                .map(|w| w.contact.clone())
                .collect()
        } else {
            Vec::new()
        };
        front_released.retain(|c| doubled.contains(c));
        let mut removed = lifted.clone();
        removed.extend(front_released.iter().cloned());
        let sub = if removed.is_empty() && doubled.is_empty() {
            None
        } else {
            Some(
                t.lifts
                    .get(t.model, &removed, &doubled)
                    .map_err(|e| (PositionStatus::NoPlacement, e, placement.clone()))?,
            )
        };
        let (model, plan, state) = match &sub {
            Some(s) => (
                &s.model,
                &s.plan,
                std::borrow::Cow::Owned(s.state(&placement)),
            ),
            None => (
                t.model,
                t.plan,
                std::borrow::Cow::Borrowed(&placement.state),
            ),
        };
        let more = wheels_to_lift(model, plan, &state, n_min).map_err(|e| {
            // With wheels lifted, a configuration the statics cannot balance is a rover that
            // would fall; with every wheel down it is a failure of the placement.
            let word = if lifted.is_empty() {
                PositionStatus::NoPlacement
            } else {
                PositionStatus::Tips
            };
            (word, e, placement.clone())
        })?;
        if more.is_empty() {
            return Ok((placement, sub));
        }
        // Sort the failing contacts into released points and lifting wheels.
        let second_of = |name: &str| {
            sub.as_ref()
                .and_then(|s| s.second_named(name))
                .map(|c| c.of.clone())
        };
        let mut lifting: Vec<String> = Vec::new();
        for name in &more {
            if let Some(of) = second_of(name) {
                // The rearmost point fails: the wheel rests on its foremost one, unless that
                // fails (or was released) too.
                if more.contains(&of) || front_released.contains(&of) {
                    lifting.push(of);
                } else {
                    rear_released.push(of);
                }
            } else if doubled.contains(name) {
                let rear_fails = more.iter().any(|m| second_of(m).as_deref() == Some(name));
                if rear_fails {
                    lifting.push(name.clone());
                } else {
                    front_released.push(name.clone());
                }
            } else {
                lifting.push(name.clone());
            }
        }
        lifting.sort();
        lifting.dedup();
        if lifting.is_empty() {
            continue;
        }
        front_released.retain(|c| !lifting.contains(c));
        lifted.extend(lifting);
        if lifted.len() >= wheels {
            return Err((
                PositionStatus::Tips,
                "every wheel would lift: no quasi-static configuration".into(),
                placement,
            ));
        }
        let indices: Vec<usize> = t
            .rover
            .wheels
            .iter()
            .enumerate()
            .filter(|(_, w)| lifted.contains(&w.contact))
            .map(|(i, _)| i)
            .collect();
        placement = settle(t, &placement, placement.station, &indices).map_err(|e| {
            (
                PositionStatus::Tips,
                format!(
                    "with {} lifted, {e}: the rover would tip over or a suspension would swing",
                    lifted.join(", ")
                ),
                placement.clone(),
            )
        })?;
    }
    Err((
        PositionStatus::Tips,
        "the wheels keep lifting: no quasi-static configuration".into(),
        placement,
    ))
}

/// The generalised forces of gravity and the springs along the unknowns.
fn generalised_forces(t: &LiftContext, snap: &Snapshot) -> Vec<f64> {
    let n = t.rover.unknowns();
    let mut q = vec![0.0; n];
    for (i, (_, mass)) in t.rover.masses.iter().enumerate() {
        let w = t.rover.gravity * *mass;
        for (c, d) in snap.d_coms[i].iter().enumerate() {
            q[c] += w.dot(d);
        }
    }
    for (s, var) in t.rover.springs.iter().enumerate() {
        let Some(m) = t.rover.moving.iter().position(|v| v == var) else {
            continue;
        };
        let torque = snap.eval.spring_torques[s];
        for (c, d) in snap.d_moving[m].iter().enumerate() {
            q[c] += torque * d;
        }
    }
    q
}

/// The settling residual: the remaining wheels' gaps (scaled to forces) and the balance
/// `Q + G^T lambda` of the generalised forces.
fn settle_residual(
    t: &LiftContext,
    snap: &Snapshot,
    active: &[usize],
    lambda: &[f64],
    scale: f64,
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let (f, g) = gaps(snap, active);
    let mut q = generalised_forces(t, snap);
    for (j, row) in g.iter().enumerate() {
        for (c, x) in row.iter().enumerate() {
            q[c] += lambda[j] * x;
        }
    }
    let mut out: Vec<f64> = f.iter().map(|x| x * scale).collect();
    out.extend(q);
    (out, g)
}

/// Settles the placement with the wheels `lifted` removed (see the module documentation).
fn settle(
    t: &LiftContext,
    from: &Placement,
    station: crate::Station,
    lifted: &[usize],
) -> Result<Placement, String> {
    let rover = t.rover;
    let n = rover.unknowns();
    let active: Vec<usize> = (0..rover.wheels.len())
        .filter(|i| !lifted.contains(i))
        .collect();
    let k = active.len();
    let weight: f64 = rover.masses.iter().map(|(_, m)| m).sum::<f64>() * rover.gravity.norm();
    let radius = rover.wheels.iter().map(|w| w.radius).sum::<f64>() / rover.wheels.len() as f64;
    let scale = weight / radius.max(1e-9);
    let eval = |u: &[f64]| snapshot(t.model, rover, t.terrain, station, &from.state, u);
    let mut u = unknowns_of(rover, &from.state, from.z);
    let mut snap = eval(&u).map_err(|e| e.to_string())?;
    // Starting multipliers: least squares of Q + G^T lambda = 0.
    let (_, g) = gaps(&snap, &active);
    let q = generalised_forces(t, &snap);
    let gg: Vec<Vec<f64>> = (0..k)
        .map(|a| (0..k).map(|b| dotv(&g[a], &g[b])).collect())
        .collect();
    let gq: Vec<f64> = (0..k).map(|a| -dotv(&g[a], &q)).collect();
    let mut lambda = solve_square(&gg, &gq).unwrap_or(vec![0.0; k]);
    let (mut f, _) = settle_residual(t, &snap, &active, &lambda, scale);
    let mut norm = max_abs(&f);
    let target = 1e-10 * weight * radius.max(1e-3);
    for _ in 0..60 {
        if norm <= target {
            break;
        }
        let jac = settle_jacobian(t, &eval, &u, &f, &lambda, &snap, &active, scale)?;
        let Some(step) = solve_square(&jac, &f) else {
            return Err("the balance is singular".into());
        };
        let (mut du, dl) = (step[..n].to_vec(), step[n..].to_vec());
        // The multipliers move with the configuration: scale their step alike.
        let ratio = limit_step(&mut du);
        let accepted = backtrack(norm, |tt| {
            let trial: Vec<f64> = u.iter().zip(&du).map(|(a, s)| a - tt * s).collect();
            let tl: Vec<f64> = lambda
                .iter()
                .zip(&dl)
                .map(|(a, s)| a - tt * ratio * s)
                .collect();
            let s = eval(&trial).ok()?;
            let (tf, _) = settle_residual(t, &s, &active, &tl, scale);
            Some((max_abs(&tf), (trial, tl, s, tf)))
        });
        let Some((tn, (trial, tl, s, tf))) = accepted else {
            return Err("no configuration balances the weights and springs".into());
        };
        (u, lambda, snap, f, norm) = (trial, tl, s, tf, tn);
    }
    if !(norm <= target) {
        return Err("no configuration balances the weights and springs".into());
    }
    if let Some(&i) = lifted
        .iter()
        .find(|&&i| !(snap.contacts[i].gap > GAP_TOLERANCE))
    {
        return Err(format!(
            "the wheel of contact `{}` would sink into the terrain",
            rover.wheels[i].contact
        ));
    }
    let jac = settle_jacobian(t, &eval, &u, &f, &lambda, &snap, &active, scale)?;
    if !stable(&jac, k, n) {
        return Err("the balance of the weights and springs is unstable".into());
    }
    let placement = finish(t.model, rover, station, snap, &u, 0, lifted);
    crate::reach::reachable(t.model, t.terrain, &placement).map_err(|e| e.to_string())?;
    Ok(placement)
}

/// The settling residual's Jacobian: forward differences in the unknowns, exact in the
/// multipliers.
#[allow(clippy::too_many_arguments)]
fn settle_jacobian(
    t: &LiftContext,
    eval: &dyn Fn(&[f64]) -> Result<Snapshot, crate::PlaceFailure>,
    u: &[f64],
    f: &[f64],
    lambda: &[f64],
    snap: &Snapshot,
    active: &[usize],
    scale: f64,
) -> Result<Vec<Vec<f64>>, String> {
    let n = u.len();
    let k = active.len();
    let mut jac = vec![vec![0.0; n + k]; k + n];
    for c in 0..n {
        let h = 1e-7 * (1.0 + u[c].abs());
        let mut up = u.to_vec();
        up[c] += h;
        let sp = eval(&up).map_err(|e| e.to_string())?;
        let (fp, _) = settle_residual(t, &sp, active, lambda, scale);
        for r in 0..(k + n) {
            jac[r][c] = (fp[r] - f[r]) / h;
        }
    }
    let (_, g) = gaps(snap, active);
    for (j, row) in g.iter().enumerate() {
        for (c, x) in row.iter().enumerate() {
            jac[k + c][n + j] = *x;
        }
    }
    Ok(jac)
}

/// True when the settled configuration is a stable balance: the potential energy, restricted
/// to the motions that keep the remaining wheels on the terrain, has a strict minimum. With
/// `F = Q + G^T lambda` (rows `k..k+n` of `jac`, `Q = -grad V`), its derivative in the unknowns
/// is minus the Hessian of the Lagrangian, which must be positive definite on the null space
/// of the gaps' Jacobian `G` (rows `0..k`, scaled).
fn stable(jac: &[Vec<f64>], k: usize, n: usize) -> bool {
    if n == k {
        return true;
    }
    let g = faer::Mat::<f64>::from_fn(k.max(1), n, |r, c| if k == 0 { 0.0 } else { jac[r][c] });
    let Ok(svd) = g.svd() else { return false };
    let v = svd.V();
    // The last n - k right singular vectors span the null space of G.
    let basis: Vec<Vec<f64>> = (k..n)
        .map(|c| (0..n).map(|r| v[(r, c)]).collect())
        .collect();
    let m = basis.len();
    let h = faer::Mat::<f64>::from_fn(m, m, |a, b| {
        let mut sum = 0.0;
        for r in 0..n {
            for c in 0..n {
                // Symmetrised: the finite differences are not exactly symmetric.
                let d = 0.5 * (jac[k + r][c] + jac[k + c][r]);
                sum -= basis[a][r] * d * basis[b][c];
            }
        }
        sum
    });
    let scale = (0..m)
        .map(|i| h[(i, i)].abs())
        .fold(0.0f64, f64::max)
        .max(1e-300);
    match h.self_adjoint_eigenvalues(faer::Side::Lower) {
        Ok(values) => values.iter().all(|&x| x > 1e-9 * scale),
        Err(_) => false,
    }
}

fn dotv(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A station where not every wheel can reach the terrain: the placement with one wheel
/// hanging, settled from the previous placement `from`, trying the wheels in turn. `None`
/// when no single hanging wheel gives a configuration.
pub(crate) fn hang(
    t: &LiftContext,
    from: &Placement,
    station: crate::Station,
) -> Option<Placement> {
    (0..t.rover.wheels.len()).find_map(|i| settle(t, from, station, &[i]).ok())
}
