//! Tests of the dense LP solver: small programs with known answers, degenerate, infeasible,
//! unbounded and non-finite programs, warm starts, and agreement with clarabel on random LPs.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use super::*;
use crate::conic::{ConicProgram, ConicStatus};

fn lp(n: usize, c: &[f64], rows: &[(&[f64], f64)]) -> DenseLp {
    let mut p = DenseLp::new(n);
    p.set_objective(c);
    for (a, b) in rows {
        p.push_row(a, *b);
    }
    p
}

/// Checks the returned certificate independently of the solver: primal feasibility, `y >= 0`,
/// `c + A' y = 0` and the gap, to `tol`.
fn assert_certified(p: &DenseLp, s: &LpSolution, tol: f64) {
    assert_eq!(s.status, LpStatus::Optimal);
    for i in 0..p.rows() {
        let (a, b) = p.row(i);
        let ax: f64 = a.iter().zip(&s.x).map(|(u, v)| u * v).sum();
        assert!(ax <= b + tol * (1.0 + b.abs()), "row {i}: {ax} > {b}");
        assert!(s.y[i] >= 0.0);
    }
    for k in 0..p.variables() {
        let r = p.objective()[k] + (0..p.rows()).map(|i| s.y[i] * p.row(i).0[k]).sum::<f64>();
        assert!(r.abs() <= tol, "dual residual {r} in variable {k}");
    }
    let by: f64 = (0..p.rows()).map(|i| s.y[i] * p.row(i).1).sum();
    assert!((s.objective + by).abs() <= tol * (1.0 + s.objective.abs()));
}

#[test]
fn solves_a_small_lp_with_and_without_a_start() {
    // min -x - y s.t. x + 2y <= 4, 3x + y <= 6, x, y >= 0  -> (1.6, 1.2), objective -2.8.
    let p = lp(
        2,
        &[-1.0, -1.0],
        &[
            (&[1.0, 2.0], 4.0),
            (&[3.0, 1.0], 6.0),
            (&[-1.0, 0.0], 0.0),
            (&[0.0, -1.0], 0.0),
        ],
    );
    let mut solver = DenseLpSolver::new();
    for start in [None, Some(&[0.5, 0.5][..]), Some(&[0.0, 0.0][..])] {
        let s = solver.solve(&p, start, &[]).clone();
        assert_certified(&p, &s, 1e-9);
        assert!(
            (s.x[0] - 1.6).abs() < 1e-12 && (s.x[1] - 1.2).abs() < 1e-12,
            "{:?}",
            s.x
        );
        assert!((s.objective + 2.8).abs() < 1e-12);
        assert!((s.y[0] - 0.4).abs() < 1e-12 && (s.y[1] - 0.2).abs() < 1e-12);
    }
}

#[test]
fn an_infeasible_start_goes_through_phase_one() {
    let p = lp(
        2,
        &[1.0, 1.0],
        &[
            (&[-1.0, 0.0], -3.0),
            (&[0.0, -1.0], -2.0),
            (&[1.0, 1.0], 10.0),
        ],
    );
    let s = DenseLpSolver::new()
        .solve(&p, Some(&[0.0, 0.0]), &[])
        .clone();
    assert_certified(&p, &s, 1e-9);
    assert!((s.objective - 5.0).abs() < 1e-12);
}

#[test]
fn detects_infeasibility_with_a_farkas_vector() {
    // x <= 1 and x >= 2.
    let p = lp(1, &[1.0], &[(&[1.0], 1.0), (&[-1.0], -2.0)]);
    let s = DenseLpSolver::new().solve(&p, None, &[]).clone();
    assert_eq!(s.status, LpStatus::Infeasible);
    // y' A = 0, y' b < 0.
    assert!((s.y[0] - s.y[1]).abs() < 1e-12 && s.y[0] > 0.0);
    assert!(s.y[0] * 1.0 - s.y[1] * 2.0 < 0.0);
    // A constant row that cannot hold: 0 x <= -1.
    let p = lp(2, &[1.0, 0.0], &[(&[0.0, 0.0], -1.0), (&[1.0, 0.0], 1.0)]);
    assert_eq!(
        DenseLpSolver::new().solve(&p, None, &[]).status,
        LpStatus::Infeasible
    );
}

#[test]
fn detects_unboundedness_with_a_ray() {
    // min -x s.t. y <= 1, -y <= 1: x is free.
    let p = lp(2, &[-1.0, 0.0], &[(&[0.0, 1.0], 1.0), (&[0.0, -1.0], 1.0)]);
    let s = DenseLpSolver::new().solve(&p, None, &[]).clone();
    assert_eq!(s.status, LpStatus::Unbounded);
    assert!(s.ray[0] > 0.0 && s.ray[1].abs() < 1e-12);
}

#[test]
fn refuses_non_finite_input() {
    for bad in [f64::NAN, f64::INFINITY] {
        let p = lp(2, &[1.0, 1.0], &[(&[bad, 1.0], 1.0), (&[-1.0, -1.0], 0.0)]);
        let s = DenseLpSolver::new().solve(&p, None, &[]).clone();
        assert_eq!(s.status, LpStatus::Undecided(Undecided::NotFinite));
        let p = lp(1, &[bad], &[(&[1.0], 1.0)]);
        let s = DenseLpSolver::new().solve(&p, None, &[]).clone();
        assert_eq!(s.status, LpStatus::Undecided(Undecided::NotFinite));
        let p = lp(1, &[1.0], &[(&[-1.0], 1.0)]);
        let s = DenseLpSolver::new().solve(&p, Some(&[bad]), &[]).clone();
        assert_eq!(s.status, LpStatus::Undecided(Undecided::NotFinite));
    }
}

#[test]
fn solves_degenerate_vertices() {
    // Many rows through the optimal vertex (0, 0) of min x + y over x, y >= 0: the rows
    // x + k y >= 0 and k x + y >= 0 are all active there.
    let mut p = DenseLp::new(2);
    p.set_objective(&[1.0, 1.0]);
    for k in 0..12 {
        let k = k as f64;
        p.push_row(&[-1.0, -k], 0.0);
        p.push_row(&[-k, -1.0], 0.0);
    }
    p.push_row(&[1.0, 1.0], 5.0);
    for start in [None, Some(&[1.0, 2.0][..]), Some(&[0.0, 0.0][..])] {
        let s = DenseLpSolver::new().solve(&p, start, &[]).clone();
        assert_certified(&p, &s, 1e-9);
        assert!(s.objective.abs() < 1e-12);
    }
    // A degenerate 3-D pyramid apex with the objective along an edge.
    let mut p = DenseLp::new(3);
    p.set_objective(&[0.0, 0.0, -1.0]);
    for k in 0..8 {
        let a = k as f64 * std::f64::consts::PI / 4.0;
        p.push_row(&[a.cos(), a.sin(), 1.0], 1.0);
    }
    let s = DenseLpSolver::new().solve(&p, None, &[]).clone();
    assert_certified(&p, &s, 1e-9);
    assert!((s.objective + 1.0).abs() < 1e-9);
}

#[test]
fn an_objective_of_zero_accepts_the_feasible_start() {
    let p = lp(1, &[0.0], &[(&[1.0], 1.0), (&[-1.0], 1.0)]);
    let s = DenseLpSolver::new().solve(&p, Some(&[0.3]), &[]).clone();
    assert_certified(&p, &s, 1e-12);
    assert_eq!(s.x, vec![0.3]);
}

use quasistatic_testkit::Rng;

/// A random bounded LP: a box, random rows around a random interior point, a random objective.
fn random_lp(rng: &mut Rng, n: usize, m: usize) -> (DenseLp, ConicProgram, Vec<f64>) {
    let mut p = DenseLp::new(n);
    let c: Vec<f64> = (0..n).map(|_| rng.symmetric()).collect();
    p.set_objective(&c);
    let mut q = ConicProgram::new(n, c);
    let centre: Vec<f64> = (0..n).map(|_| 0.5 * rng.symmetric()).collect();
    for k in 0..n {
        for s in [1.0, -1.0] {
            let mut a = vec![0.0; n];
            a[k] = s;
            p.push_row(&a, 3.0);
            q.inequalities.push((a, 3.0));
        }
    }
    for _ in 0..m {
        let a: Vec<f64> = (0..n).map(|_| rng.symmetric()).collect();
        let slack = 0.1 + rng.symmetric().abs();
        let b = a.iter().zip(&centre).map(|(u, v)| u * v).sum::<f64>() + slack;
        p.push_row(&a, b);
        q.inequalities.push((a, b));
    }
    (p, q, centre)
}

#[test]
fn agrees_with_clarabel_on_random_lps_cold_and_warm() {
    let mut rng = Rng::new(0x2545_F491_4F6C_DD1D);
    let mut solver = DenseLpSolver::new();
    let mut agreed = 0;
    for trial in 0..300 {
        let n = 2 + trial % 7;
        let m = 5 + trial % 30;
        let (p, q, centre) = random_lp(&mut rng, n, m);
        let reference = q.solve();
        assert_eq!(reference.status, ConicStatus::Solved);
        let cold = solver.solve(&p, None, &[]).clone();
        assert_certified(&p, &cold, 1e-9);
        assert!(
            (cold.objective - reference.objective).abs()
                <= 1e-6 * (1.0 + reference.objective.abs()),
            "trial {trial}: dense {} clarabel {}",
            cold.objective,
            reference.objective
        );
        let warm = solver.solve(&p, Some(&centre), &cold.working_set).clone();
        assert_certified(&p, &warm, 1e-9);
        assert!((warm.objective - cold.objective).abs() <= 1e-10 * (1.0 + cold.objective.abs()));
        // Started at the optimum with its working set, it is optimal at once.
        let again = solver.solve(&p, Some(&cold.x), &cold.working_set).clone();
        assert_certified(&p, &again, 1e-9);
        assert!(again.iterations <= 2, "{} steps", again.iterations);
        agreed += 1;
    }
    assert_eq!(agreed, 300);
}

#[test]
fn badly_scaled_rows_are_solved_or_left_undecided_never_wrong() {
    let mut rng = Rng::new(0x9E37_79B9_7F4A_7C15);
    for trial in 0..100 {
        let (mut p, mut q, _) = random_lp(&mut rng, 4, 12);
        // Scale rows by factors between 1e-6 and 1e6.
        let mut scaled = DenseLp::new(4);
        scaled.set_objective(p.objective());
        for (i, (a, b)) in q.inequalities.iter_mut().enumerate() {
            let f = 10f64.powi((i as i32 * 7 + trial) % 13 - 6);
            for v in a.iter_mut() {
                *v *= f;
            }
            *b *= f;
            scaled.push_row(a, *b);
        }
        p = scaled;
        let reference = q.solve();
        let s = DenseLpSolver::new().solve(&p, None, &[]).clone();
        match s.status {
            LpStatus::Optimal => {
                assert!(reference.status.has_point());
                assert!(
                    (s.objective - reference.objective).abs() <= 1e-6 * (1.0 + s.objective.abs())
                );
            }
            LpStatus::Undecided(_) => {}
            other => panic!("trial {trial}: {other:?} on a bounded feasible LP"),
        }
    }
}

#[test]
fn a_moved_program_starts_at_the_old_vertex() {
    // Each random LP is solved cold, its bounds then moved by up to 1e-6 and solved again from
    // the centre with the old working set: where the old vertex still keeps every row (a
    // hundredth of the tolerance) the solve starts there and is optimal at once; every answer
    // agrees with the cold solve of the moved program.
    let mut rng = Rng::new(0x0DDB_1A5E_5BAD_5EED);
    let mut solver = DenseLpSolver::new();
    let mut at_once = 0;
    for trial in 0..200 {
        let n = 2 + trial % 6;
        let (p, _, centre) = random_lp(&mut rng, n, 8 + trial % 20);
        let old = solver.solve(&p, None, &[]).clone();
        assert_certified(&p, &old, 1e-9);
        let mut moved = DenseLp::new(n);
        moved.set_objective(p.objective());
        for i in 0..p.rows() {
            let (a, b) = p.row(i);
            moved.push_row(a, b + 1e-6 * rng.symmetric());
        }
        let cold = solver.solve(&moved, None, &[]).clone();
        assert_certified(&moved, &cold, 1e-9);
        let warm = solver
            .solve(&moved, Some(&centre), &old.working_set)
            .clone();
        assert_certified(&moved, &warm, 1e-9);
        assert!(
            (warm.objective - cold.objective).abs() <= 1e-10 * (1.0 + cold.objective.abs()),
            "trial {trial}: warm {} cold {}",
            warm.objective,
            cold.objective
        );
        if warm.working_set == old.working_set && warm.iterations == 1 {
            at_once += 1;
        }
    }
    // A move of 1e-6 keeps most vertices (the rest step away from it as before).
    assert!(at_once >= 100, "{at_once} of 200 decided at the old vertex");
}
