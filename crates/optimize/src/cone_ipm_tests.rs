//! The interior-point method's pieces (scaling, Jordan algebra, step lengths) and its answers
//! against clarabel's on random cone programs.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use super::*;
use quasistatic_testkit::Rng;

fn random_interior(rng: &mut Rng, scale: f64) -> [f64; 3] {
    let v = [rng.symmetric() * scale, rng.symmetric() * scale];
    let r = v[0].hypot(v[1]);
    [r + scale * (0.01 + rng.unit()), v[0], v[1]]
}

#[test]
fn nt_scaling_maps_z_and_s_to_the_same_point() {
    let mut rng = Rng::new(7);
    for _ in 0..500 {
        let (ks, kz) = (rng.symmetric(), rng.symmetric());
        let s = random_interior(&mut rng, 10f64.powf(3.0 * ks));
        let z = random_interior(&mut rng, 10f64.powf(3.0 * kz));
        let (w, wi) = nt_scaling(&s, &z).unwrap();
        let a = mat3_vec(&w, &z);
        let b = mat3_vec(&wi, &s);
        let size = a.iter().chain(&b).fold(0.0f64, |m, v| m.max(v.abs()));
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() <= 1e-9 * size, "{a:?} {b:?}");
        }
        // W W^-1 = I, and W symmetric.
        for i in 0..3 {
            for j in 0..3 {
                let p: f64 = (0..3).map(|k| w[3 * i + k] * wi[3 * k + j]).sum();
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((p - e).abs() < 1e-9, "W W^-1 = {p} at ({i}, {j})");
                assert_eq!(w[3 * i + j], w[3 * j + i]);
            }
        }
        // lambda inside the cone.
        assert!(a[0] > a[1].hypot(a[2]));
    }
}

#[test]
fn jordan_division_inverts_the_product() {
    let mut rng = Rng::new(8);
    for _ in 0..200 {
        let l = random_interior(&mut rng, 1.0);
        let r = [rng.symmetric(), rng.symmetric(), rng.symmetric()];
        let x = jordan_divide(&l, &r);
        let p = [
            l[0] * x[0] + l[1] * x[1] + l[2] * x[2],
            l[0] * x[1] + x[0] * l[1],
            l[0] * x[2] + x[0] * l[2],
        ];
        for k in 0..3 {
            assert!((p[k] - r[k]).abs() < 1e-9, "{p:?} {r:?}");
        }
    }
}

#[test]
fn the_step_to_the_boundary_lands_on_it() {
    let mut rng = Rng::new(9);
    for _ in 0..500 {
        let v = random_interior(&mut rng, 1.0);
        let d = [rng.symmetric(), rng.symmetric(), rng.symmetric()];
        let a = step_to_boundary(&v, &d, 0, 1);
        let at = |t: f64| {
            let p = [v[0] + t * d[0], v[1] + t * d[1], v[2] + t * d[2]];
            p[0] - p[1].hypot(p[2])
        };
        if a.is_finite() {
            assert!(
                at(a).abs() < 1e-9 * (1.0 + a),
                "off the boundary: {}",
                at(a)
            );
            assert!(at(0.999 * a) > 0.0, "outside before the boundary");
        } else {
            assert!(at(1e6) >= 0.0);
        }
    }
}

/// A random bounded, strictly feasible program: a box, random rows and random cones around a
/// feasible point, a random objective.
fn random_program(rng: &mut Rng, n: usize, rows: usize, cones: usize) -> ConicProgram {
    let x0: Vec<f64> = (0..n).map(|_| 10.0 * rng.symmetric()).collect();
    let q: Vec<f64> = (0..n).map(|_| rng.symmetric()).collect();
    let mut p = ConicProgram::new(n, q);
    let row = |rng: &mut Rng| -> Vec<f64> { (0..n).map(|_| rng.symmetric()).collect() };
    for k in 0..n {
        for sign in [1.0, -1.0] {
            let mut a = vec![0.0; n];
            a[k] = sign;
            p.inequalities.push((a, sign * x0[k] + 50.0));
        }
    }
    for _ in 0..rows {
        let a = row(rng);
        let b = dot(&a, &x0) + 5.0 * rng.unit();
        p.inequalities.push((a, b));
    }
    for _ in 0..cones {
        let a1 = row(rng);
        let a2 = row(rng);
        let a0 = row(rng);
        let (b1, b2) = (10.0 * rng.symmetric(), 10.0 * rng.symmetric());
        let r1 = b1 - dot(&a1, &x0);
        let r2 = b2 - dot(&a2, &x0);
        let b0 = dot(&a0, &x0) + r1.hypot(r2) + 2.0 * rng.unit();
        p.cones.push([(a0, b0), (a1, b1), (a2, b2)]);
    }
    p
}

#[test]
fn agrees_with_clarabel_on_random_cone_programs() {
    let mut rng = Rng::new(0xC0DE);
    let mut ipm = ConeIpm::default();
    let mut solved = 0;
    for trial in 0..300 {
        let n = 2 + trial % 7;
        let p = random_program(&mut rng, n, 3 + trial % 20, 1 + trial % 4);
        let reference = p.solve();
        assert_eq!(
            reference.status,
            ConicStatus::Solved,
            "clarabel, trial {trial}"
        );
        let Some(sol) = ipm.solve(&p, None) else {
            continue;
        };
        solved += 1;
        let scale = 1.0 + reference.objective.abs();
        assert!(
            (sol.objective - reference.objective).abs() <= 1e-7 * scale,
            "trial {trial}: {} against clarabel's {}",
            sol.objective,
            reference.objective
        );
        // Dual feasibility in the program's own rows: q + A'y = 0, y >= 0, cone duals in the
        // cone; and the dual objective equals the primal one.
        let mut r = p.q.clone();
        let mut dual_objective = 0.0;
        for ((a, b), y) in p.inequalities.iter().zip(&sol.inequality_duals) {
            assert!(*y >= 0.0);
            for j in 0..n {
                r[j] += a[j] * y;
            }
            dual_objective -= b * y;
        }
        for (k, cone) in p.cones.iter().enumerate() {
            let u = &sol.cone_duals[3 * k..3 * k + 3];
            assert!(u[0] >= u[1].hypot(u[2]) * (1.0 - 1e-9));
            for ((a, b), y) in cone.iter().zip(u) {
                for j in 0..n {
                    r[j] += a[j] * y;
                }
                dual_objective -= b * y;
            }
        }
        let size = sol
            .inequality_duals
            .iter()
            .chain(&sol.cone_duals)
            .fold(1.0f64, |m, v| m.max(v.abs()));
        assert!(
            r.iter().all(|v| v.abs() <= 1e-7 * size),
            "trial {trial}: dual residual {r:?}"
        );
        assert!((dual_objective - sol.objective).abs() <= 1e-7 * scale);
    }
    assert!(solved >= 295, "only {solved} of 300 solved");
}

#[test]
fn refuses_what_it_does_not_take() {
    let mut ipm = ConeIpm::default();
    let mut p = ConicProgram::new(1, vec![1.0]);
    p.inequalities.push((vec![-1.0], 0.0));
    p.equalities.push((vec![1.0], 1.0));
    assert!(ipm.solve(&p, None).is_none(), "equalities");
    let mut p = ConicProgram::new(1, vec![1.0]);
    p.inequalities.push((vec![0.0], 1.0));
    assert!(ipm.solve(&p, None).is_none(), "a zero row");
    let mut p = ConicProgram::new(1, vec![1.0]);
    p.inequalities.push((vec![f64::NAN], 1.0));
    assert!(ipm.solve(&p, None).is_none(), "NaN");
    // Unbounded below: no answer, not a wrong one.
    let mut p = ConicProgram::new(1, vec![1.0]);
    p.inequalities.push((vec![1.0], 1.0));
    assert!(ipm.solve(&p, None).is_none(), "unbounded");
    // Infeasible.
    let mut p = ConicProgram::new(1, vec![1.0]);
    p.inequalities.push((vec![1.0], -1.0));
    p.inequalities.push((vec![-1.0], -1.0));
    assert!(ipm.solve(&p, None).is_none(), "infeasible");
}
