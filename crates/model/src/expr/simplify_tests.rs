//! Unit tests of the simplifier: the identities it must find, the NaNs it must keep, and equal
//! values on random expressions.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use super::*;
use quasistatic_testkit::Rng;

fn setup(names: &[&str]) -> (ExprPool, HashMap<String, ExprId>) {
    let mut pool = ExprPool::new();
    let mut map = HashMap::new();
    for (i, n) in names.iter().enumerate() {
        map.insert(n.to_string(), pool.symbol(n, SymbolKind::State(i)));
    }
    (pool, map)
}

fn simplified(text: &str, names: &[&str]) -> (String, ExprPool, ExprId, ExprId) {
    let (mut pool, map) = setup(names);
    let e = parse(text, &mut pool, &map).unwrap();
    let s = Simplifier::new().simplify(&mut pool, e);
    (pool.to_text(s), pool, e, s)
}

#[test]
fn angle_addition_and_pythagoras() {
    let (t, ..) = simplified("sin(a)*cos(b) - cos(a)*sin(b)", &["a", "b"]);
    assert_eq!(t, "sin(a - b)");
    let (t, ..) = simplified("cos(a)*cos(b) + sin(a)*sin(b)", &["a", "b"]);
    assert_eq!(t, "cos(a - b)");
    let (t, ..) = simplified("sin(a)^2 + cos(a)^2", &["a"]);
    assert_eq!(t, "1");
    let (t, ..) = simplified("r*sin(a)*sin(a) + r*cos(a)*cos(a)", &["a", "r"]);
    assert_eq!(t, "r");
}

#[test]
fn rotations_compose_before_they_expand() {
    // A frame rotated by d in a body pitched by p: R(p)^T R(d) has entries in d - p only.
    let (t, ..) = simplified(
        "cos(p)*cos(d) + sin(p)*sin(d) + 2*(cos(p)*sin(d) - sin(p)*cos(d))",
        &["p", "d"],
    );
    assert_eq!(t, "cos(p - d) - 2*sin(p - d)");
}

#[test]
fn products_of_independent_angles_stay_products() {
    let (t, ..) = simplified("sin(p)*cos(r)", &["p", "r"]);
    assert_eq!(t, "sin(p)*cos(r)");
    let (t, ..) = simplified("g*m*cos(p)*cos(r) + 0", &["p", "r", "g", "m"]);
    assert_eq!(t, "g*m*cos(p)*cos(r)");
}

#[test]
fn like_terms_and_common_factors_are_collected() {
    let (t, ..) = simplified("x*y + 2*x*y - 3*y*x + z", &["x", "y", "z"]);
    assert_eq!(t, "z");
    let (t, ..) = simplified("2*x*sin(a) + y*sin(a) - (x + y)*sin(a)", &["x", "y", "a"]);
    assert_eq!(t, "x*sin(a)");
}

#[test]
fn nothing_that_may_be_nan_is_folded_away() {
    // `0/0`, a square root of anything and a power are not known to be finite: kept whole.
    for text in [
        "x/y - x/y",
        "sqrt(x) - sqrt(x) + sin(x)^2 + cos(x)^2",
        "x^y*0 + 1",
    ] {
        let (t, pool, e, s) = simplified(text, &["x", "y"]);
        assert_eq!(e, s, "{text} became {t}");
        assert!(pool.eval(s, &[0.0, 0.0]).is_nan() || !pool.stays_finite(e));
    }
}

#[test]
fn a_quotient_by_a_vouched_non_zero_divides_out() {
    let (mut pool, map) = setup(&["a", "b"]);
    let n = parse("sqrt(a^2 + b^2 + 1)", &mut pool, &map).unwrap();
    pool.assume_nonzero(n);
    let x = pool.symbol("x", SymbolKind::State(2));
    let q = pool.div(x, n);
    let e = pool.mul(q, n);
    let s = Simplifier::new().simplify(&mut pool, e);
    assert_eq!(pool.to_text(s), "x");
}

/// A random trigonometric polynomial in `symbols`, of the shapes the kinematics builds:
/// products of rotations, lever arms and parameters, summed.
fn random_expr(pool: &mut ExprPool, symbols: &[ExprId], rng: &mut Rng, depth: u32) -> ExprId {
    if depth == 0 || rng.below(4) == 0 {
        return match rng.below(3) {
            0 => pool.constant((rng.uniform(-2.0, 2.0) * 20.0).round() / 20.0),
            _ => symbols[rng.below(symbols.len() as u64) as usize],
        };
    }
    let a = random_expr(pool, symbols, rng, depth - 1);
    match rng.below(6) {
        0 => pool.call(Func::Sin, a),
        1 => pool.call(Func::Cos, a),
        2 => pool.neg(a),
        3 => {
            let b = random_expr(pool, symbols, rng, depth - 1);
            pool.sub(a, b)
        }
        4 => {
            let b = random_expr(pool, symbols, rng, depth - 1);
            pool.add(a, b)
        }
        _ => {
            let b = random_expr(pool, symbols, rng, depth - 1);
            pool.mul(a, b)
        }
    }
}

#[test]
fn simplified_expressions_keep_their_values() {
    let mut rng = Rng::new(0x9e37_79b9_7f4a_7c15);
    let mut changed = 0;
    for case in 0..400 {
        let (mut pool, map) = setup(&["a", "b", "c"]);
        let symbols: Vec<ExprId> = ["a", "b", "c"].iter().map(|n| map[*n]).collect();
        let e = random_expr(&mut pool, &symbols, &mut rng, 5);
        let mut simplifier = Simplifier::new();
        let s = simplifier.simplify(&mut pool, e);
        if s != e {
            changed += 1;
        }
        assert!(
            simplifier.printed_size(&pool, s) <= simplifier.printed_size(&pool, e),
            "case {case}: larger"
        );
        for _ in 0..5 {
            let x: Vec<f64> = (0..3).map(|_| rng.uniform(-4.0, 4.0)).collect();
            let (ve, vs) = (pool.eval(e, &x), pool.eval(s, &x));
            let scale = 1.0 + ve.abs();
            assert!(
                (ve - vs).abs() <= 1e-9 * scale,
                "case {case}: {} = {ve} but {} = {vs} at {x:?}",
                pool.to_text(e),
                pool.to_text(s)
            );
        }
    }
    // The generator makes many reducible expressions; most must have been rewritten.
    assert!(changed > 100, "only {changed} of 400 simplified");
}
