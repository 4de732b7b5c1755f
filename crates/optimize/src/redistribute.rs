//! The contact forces a choice of torques leaves free. Where the contacts are hyperstatic (a
//! wheel touching the terrain at two points, a closed chain of contacts), `M U = R` keeps
//! directions of `z` that change contact forces but no motor torque: a self-stress, such as
//! the squeeze of a wheel between the ground and a step's face. The torques are what a
//! controller commands; how the contacts share the load along a self-stress is not. So the
//! torque-choosing stages' points are completed here with the distribution that needs the
//! least friction: the exact optimum over the self-stress with the torques fixed. Without
//! this, the paper's simplex (the largest sum of normal forces) squeezed a wheel in a corner
//! up to the artificial bound on `z`, and its required friction tended to the corner's
//! wedging ratio.

use crate::problem::{Affine, Constraint, Problem};
use crate::stages::{ChainState, Exact, Stage, StageScratch};

/// A basis of the directions of `z` along which no motor torque changes (orthonormal), empty
/// when every coordinate of `z` is pinned by the torques (the isostatic case).
pub(crate) fn self_stress_basis(problem: &Problem) -> Vec<Vec<f64>> {
    let d = problem.dim;
    // The common case needs no factorisation: every coordinate is a motor torque.
    let torque_columns = problem
        .space
        .free
        .iter()
        .filter(|f| problem.motors.iter().any(|m| m.col == **f))
        .count();
    if d == 0 || torque_columns == d {
        return Vec::new();
    }
    let rows = problem.motors.len();
    let g = faer::Mat::<f64>::from_fn(rows.max(1), d, |r, c| {
        problem.motors.get(r).map_or(0.0, |m| m.torque.g[c])
    });
    let Ok(svd) = g.svd() else {
        return Vec::new();
    };
    let s = svd.S();
    let largest = (0..s.dim()).map(|i| s[i].abs()).fold(0.0f64, f64::max);
    let rank = (0..s.dim())
        .filter(|&i| s[i].abs() > 1e-10 * largest.max(1e-300))
        .count();
    let v = svd.V();
    (rank..d)
        .map(|c| (0..d).map(|r| v[(r, c)]).collect())
        .collect()
}

/// `z0` with its self-stress (along `basis`) chosen for the least slip ratio, the torques
/// unchanged; `None` when that is no better than `z0` or fails (then `z0` stands).
pub(crate) fn redistribute(
    problem: &Problem,
    basis: &[Vec<f64>],
    z0: &[f64],
    scratch: &mut StageScratch,
) -> Option<Vec<f64>> {
    if basis.is_empty() || z0.len() != problem.dim {
        return None;
    }
    let restricted = restrict(problem, basis, z0);
    let report = Exact::default()
        .run(&restricted, &ChainState::default(), scratch)
        .ok()?;
    let w = report.point?;
    let mut z = z0.to_vec();
    for (wk, b) in w.iter().zip(basis) {
        for (zi, bi) in z.iter_mut().zip(b) {
            *zi += wk * bi;
        }
    }
    let improves = problem.is_valid(&z)
        && (!problem.is_valid(z0) || problem.objective(&z) <= problem.objective(z0));
    improves.then_some(z)
}

/// The problem over `w` with `z = z0 + B w`: every affine form and constraint composed with
/// that map.
fn restrict(problem: &Problem, basis: &[Vec<f64>], z0: &[f64]) -> Problem {
    let compose = |a: &Affine| Affine {
        c0: a.at(z0),
        g: basis
            .iter()
            .map(|b| a.g.iter().zip(b).map(|(x, y)| x * y).sum())
            .collect(),
    };
    let mut p = problem.clone();
    p.dim = basis.len();
    p.coordinates_bounded = false;
    for w in &mut p.wheels {
        w.normal = compose(&w.normal);
        w.tangential = compose(&w.tangential);
        if let Some(l) = &mut w.lateral {
            *l = compose(l);
        }
    }
    for m in &mut p.motors {
        m.torque = compose(&m.torque);
    }
    for c in &mut p.constraints {
        let form = compose(&Affine {
            c0: 0.0,
            g: c.a.clone(),
        });
        c.b -= form.c0;
        c.a = form.g;
    }
    // A constraint the self-stress does not move (a torque limit) holds or fails as it is;
    // only a failing one stays, so that the program is infeasible as it should be.
    let scale = |a: &[f64]| a.iter().map(|x| x.abs()).fold(0.0, f64::max);
    p.constraints
        .retain(|c| scale(&c.a) > 1e-14 * c.scale.max(1e-300) || c.b < 0.0);
    // Where the least slip is reached only in the limit of an infinite squeeze (a wheel in a
    // corner whose torque pins its ratio above the corner's wedging ratio), the squeeze stops
    // at ten times the rover's load rather than at the artificial box. The load is that of
    // the particular solution (`z = 0`: no torque, no free contact force), whatever `z0` holds.
    let load: f64 = problem.wheels.iter().map(|w| w.normal.c0.abs()).sum();
    let cap = 10.0 * load.max(problem.n_min);
    for w in &p.wheels {
        if scale(&w.normal.g) > 0.0 {
            p.constraints.push(Constraint {
                name: format!("N_{} <= {cap:.3e} (squeeze bound)", w.contact),
                a: w.normal.g.clone(),
                b: cap - w.normal.c0,
                scale: cap,
                column: w.normal_col,
                sign: 1.0,
                bound: cap,
            });
        }
    }
    p
}
