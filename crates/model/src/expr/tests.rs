//! Unit tests of the expression pool, parser, printers and tape.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use super::*;

fn setup() -> (ExprPool, HashMap<String, ExprId>) {
    let mut pool = ExprPool::new();
    let mut names = HashMap::new();
    names.insert("L".to_string(), pool.symbol("L", SymbolKind::Parameter(0)));
    names.insert("r".to_string(), pool.symbol("r", SymbolKind::Parameter(1)));
    names.insert(
        "delta_front".to_string(),
        pool.symbol("delta_front", SymbolKind::State(0)),
    );
    (pool, names)
}

#[test]
fn parses_and_evaluates_with_precedence() {
    let (mut pool, names) = setup();
    let e = parse("L/2 + r*sin(delta_front) - 2^3^0.5 * -1", &mut pool, &names).unwrap();
    let v = pool.eval(e, &[0.6, 0.1, 0.3]);
    let expected = 0.3 + 0.1 * 0.3f64.sin() + 2f64.powf(3f64.powf(0.5));
    assert!((v - expected).abs() < 1e-12, "{v} vs {expected}");
    let tape = Tape::compile(&pool, &[e], &[0.6, 0.1]);
    assert!((tape.eval(&[0.3])[0] - expected).abs() < 1e-12);
}

#[test]
fn folds_constants_and_identities() {
    let (mut pool, names) = setup();
    let e = parse("0*delta_front + 1*L + 2*3 - pi*0", &mut pool, &names).unwrap();
    assert_eq!(pool.to_text(e), "L + 6");
    let zero = parse("delta_front - delta_front", &mut pool, &names).unwrap();
    assert_eq!(pool.as_const(zero), Some(0.0));
}

#[test]
fn parameter_only_nodes_are_folded_at_compile_time() {
    let (mut pool, names) = setup();
    let e = parse("sin(L)*cos(r) + delta_front", &mut pool, &names).unwrap();
    let tape = Tape::compile(&pool, &[e], &[0.6, 0.1]);
    assert_eq!(
        tape.instructions(),
        2,
        "only the state symbol and the sum run per state"
    );
}

#[test]
fn reports_positions_of_errors() {
    let (mut pool, names) = setup();
    let err = parse("L/2 + rr*2", &mut pool, &names).unwrap_err();
    assert_eq!((err.offset, err.len), (6, 2));
    assert_eq!(err.help.as_deref(), Some("did you mean `r`?"));
    let err = parse("L/2 +", &mut pool, &names).unwrap_err();
    assert_eq!(err.offset, 5);
    let err = parse("sinn(L)", &mut pool, &names).unwrap_err();
    assert!(err.message.contains("unknown function"));
    let err = parse("L $ 2", &mut pool, &names).unwrap_err();
    assert_eq!(err.offset, 2);
    let err = parse("(L", &mut pool, &names).unwrap_err();
    assert!(err.message.contains("`)`"));
}

#[test]
fn prints_text_and_latex() {
    let (mut pool, names) = setup();
    let e = parse("-(L - r)*sin(delta_front)/2", &mut pool, &names).unwrap();
    assert_eq!(pool.to_text(e), "-(L - r)*sin(delta_front)/2");
    assert!(
        pool.to_latex(e)
            .contains("\\sin\\left(\\delta_{\\mathrm{front}}\\right)")
    );
}

/// Parses `text` and evaluates it both directly and through a compiled tape, with
/// `L = 0.6`, `r = 0.1` and `delta_front = state`.
fn both_evals(text: &str, state: f64) -> (f64, f64) {
    let (mut pool, names) = setup();
    let e = parse(text, &mut pool, &names).unwrap();
    let direct = pool.eval(e, &[0.6, 0.1, state]);
    let tape = Tape::compile(&pool, &[e], &[0.6, 0.1]);
    (direct, tape.eval(&[state])[0])
}

#[test]
fn deep_parentheses_are_an_error_not_a_stack_overflow() {
    let (mut pool, names) = setup();
    let n = 20_000;
    let text = format!("{}L{}", "(".repeat(n), ")".repeat(n));
    let err = parse(&text, &mut pool, &names).unwrap_err();
    assert_eq!((err.offset, err.len), (MAX_NESTING, 1), "{err:?}");
    assert_eq!(err.message, "expression nested more than 200 levels deep");
    assert_eq!(err.help.as_deref(), Some("split it into parameters"));
    // Function calls count as nesting too; the error points at the call's `(`.
    let text = format!("{}L{}", "sin(".repeat(n), ")".repeat(n));
    let err = parse(&text, &mut pool, &names).unwrap_err();
    assert_eq!(err.offset, 4 * MAX_NESTING + 3, "{err:?}");
    // Up to the limit, nesting is fine.
    let text = format!("{}L{}", "(".repeat(MAX_NESTING), ")".repeat(MAX_NESTING));
    let e = parse(&text, &mut pool, &names).unwrap();
    assert_eq!(pool.to_text(e), "L");
    let text = format!("{}L{}", "abs(".repeat(MAX_NESTING), ")".repeat(MAX_NESTING));
    assert!(parse(&text, &mut pool, &names).is_ok());
}

#[test]
fn long_runs_of_unary_signs_are_counted() {
    let (mut pool, names) = setup();
    let even = format!("{}delta_front", "- ".repeat(100_000));
    let e = parse(&even, &mut pool, &names).unwrap();
    assert_eq!(pool.to_text(e), "delta_front");
    let odd = format!("{}delta_front", "- + ".repeat(100_001));
    let e = parse(&odd, &mut pool, &names).unwrap();
    assert_eq!(pool.to_text(e), "-delta_front");
    let e = parse("L*-+-2^-2", &mut pool, &names).unwrap();
    assert_eq!(pool.eval(e, &[0.6, 0.1, 0.0]), 0.6 * 0.25);
}

#[test]
fn long_power_chains_parse_print_and_evaluate() {
    let (mut pool, names) = setup();
    let n = 100_000;
    let text = format!("delta_front{}", "^delta_front".repeat(n));
    let e = parse(&text, &mut pool, &names).unwrap();
    assert_eq!(pool.to_text(e), text);
    // `\delta_{\mathrm{front}}` is 23 bytes; each power adds `^{` and `}`.
    assert_eq!(pool.to_latex(e).len(), 23 * (n + 1) + 3 * n);
    assert_eq!(pool.eval(e, &[0.6, 0.1, 1.0]), 1.0);
    let tape = Tape::compile(&pool, &[e], &[0.6, 0.1]);
    assert_eq!(tape.eval(&[1.0])[0], 1.0);
    // Right-associative, with signs on the exponents: 2^-(3^2).
    let e = parse("2^-3^2", &mut pool, &names).unwrap();
    assert_eq!(pool.as_const(e), Some(2f64.powi(-9)));
}

#[test]
fn deep_graphs_print_and_evaluate_without_recursion() {
    let (mut pool, names) = setup();
    let x = names["delta_front"];
    let l = names["L"];
    let one = pool.one();
    let n = 100_000;
    // A chain of products, and one of sines of sums.
    let mut product = x;
    let mut sines = x;
    let mut negations = x;
    for _ in 0..n {
        product = pool.mul(product, x);
        let s = pool.add(sines, l);
        sines = pool.call(Func::Sin, s);
        let a = pool.add(negations, one);
        negations = pool.neg(a);
    }
    let text = pool.to_text(product);
    // A product prints flat: no parentheses, whatever its depth.
    assert_eq!(text.len(), 11 * (n + 1) + n);
    assert!(text.starts_with("delta_front*delta_front*"));
    assert!(
        pool.to_latex(product)
            .ends_with("\\cdot \\delta_{\\mathrm{front}}")
    );
    assert_eq!(pool.eval(product, &[0.6, 0.1, 1.0]), 1.0);
    let text = pool.to_text(sines);
    assert!(text.starts_with("sin(L + sin(L + "));
    assert!(text.ends_with(&format!("sin(L + delta_front{}", ")".repeat(n))));
    assert!(
        pool.to_latex(sines)
            .starts_with("\\sin\\left(L + \\sin\\left(")
    );
    let mut expected = 0.3;
    for _ in 0..n {
        expected = (expected + 0.6f64).sin();
    }
    assert_eq!(pool.eval(sines, &[0.6, 0.1, 0.3]), expected);
    let tape = Tape::compile(&pool, &[product, sines, negations], &[0.6, 0.1]);
    let v = tape.eval(&[0.3]);
    assert_eq!(v[1], expected);
    assert_eq!(v[2], pool.eval(negations, &[0.6, 0.1, 0.3]));
}

#[test]
fn long_sums_merge_like_terms_in_one_pass() {
    let mut pool = ExprPool::new();
    let mut names = HashMap::new();
    let x = pool.symbol("x", SymbolKind::State(0));
    names.insert("x".to_string(), x);
    let k = 2_500;
    for i in 0..k {
        let name = format!("p{i}");
        names.insert(name.clone(), pool.symbol(&name, SymbolKind::Parameter(i)));
    }
    // 10,000 terms: x, 2*p_i, p_i*x and -1 for each i; the x and the constants merge.
    let mut text = String::new();
    for i in 0..k {
        text.push_str(&format!("x + 2*p{i} + p{i}*x - 1 + "));
    }
    text.push('0');
    let e = parse(&text, &mut pool, &names).unwrap();
    let mut values: Vec<f64> = vec![0.5];
    values.extend((0..k).map(|i| i as f64 / k as f64));
    let p_sum: f64 = values[1..].iter().sum();
    let expected = k as f64 * 0.5 + 2.0 * p_sum + p_sum * 0.5 - k as f64;
    let v = pool.eval(e, &values);
    assert!(
        (v - expected).abs() < 1e-9 * expected.abs(),
        "{v} vs {expected}"
    );
    let tape = Tape::compile(&pool, &[e], &values[1..]);
    assert!((tape.eval(&[0.5])[0] - v).abs() < 1e-9 * expected.abs());
    // One constant, one multiple of x and the 2*k other terms remain.
    let printed = pool.to_text(e);
    assert_eq!(
        printed.matches(" + ").count() + printed.matches(" - ").count(),
        2 * k + 1
    );
    assert!(printed.contains("2500*x") && printed.contains("2500"));
    // Cancelling sums fold away entirely.
    let text = format!("{text} - ({text})");
    let e = parse(&text, &mut pool, &names).unwrap();
    assert_eq!(pool.as_const(e), Some(0.0));
}

#[test]
fn small_sums_fold_as_pairwise_adds() {
    let (mut pool, names) = setup();
    let e = parse("L + r - L", &mut pool, &names).unwrap();
    assert_eq!(pool.to_text(e), "r");
    let e = parse("2 + L + 3", &mut pool, &names).unwrap();
    assert_eq!(pool.to_text(e), "L + 5");
    let e = parse("L*r + 2*L*r + delta_front", &mut pool, &names).unwrap();
    assert_eq!(pool.eval(e, &[0.6, 0.1, 0.3]), 3.0 * 0.6 * 0.1 + 0.3);
    let (l, r) = (names["L"], names["r"]);
    let pairwise = pool.add(l, r);
    assert_eq!(pool.sum(&[l, r]), pairwise);
    let three = pool.sum(&[l, r, l]);
    let two_l = pool.add(l, l);
    assert_eq!(pool.to_text(three), "r + 2*L");
    assert_eq!(pool.to_text(two_l), "2*L");
    assert_eq!(pool.sum(&[]), pool.zero());
}

#[test]
fn non_finite_values_survive_folding() {
    for text in [
        "0/0",
        "0*(1/0)",
        "0*sqrt(-1)",
        "(1/0) - (1/0)",
        "0*ln(0)",
        "acos(2)*0 + L",
        "0/(delta_front - 0.3)",
        "0*(1/(delta_front - 0.3))",
        "1/(delta_front - 0.3) - 1/(delta_front - 0.3)",
        "L + 0*ln(delta_front - 0.3) - L",
    ] {
        let (direct, taped) = both_evals(text, 0.3);
        assert!(!direct.is_finite(), "{text} = {direct}");
        assert!(!taped.is_finite(), "{text} = {taped} on the tape");
    }
    let (mut pool, names) = setup();
    let e = parse("0/0", &mut pool, &names).unwrap();
    assert!(!pool.stays_finite(e));
    let e = parse(
        "sin(L)*abs(r) + atan2(delta_front, 2) - cos(L/2)",
        &mut pool,
        &names,
    );
    assert!(pool.stays_finite(e.unwrap()));
}

#[test]
fn finite_terms_still_fold_to_zero() {
    let (mut pool, names) = setup();
    for text in [
        "0*delta_front",
        "delta_front - delta_front",
        "0*sin(L/2)*r",
        "r*atan(delta_front) - atan(delta_front)*r",
        "0/2",
    ] {
        let e = parse(text, &mut pool, &names).unwrap();
        assert_eq!(pool.as_const(e), Some(0.0), "{text}");
    }
    let x = names["delta_front"];
    let zero = pool.zero();
    assert_eq!(pool.mul(zero, x), zero);
    assert_eq!(pool.sub(x, x), zero);
}

#[test]
fn checked_lengths_let_zero_components_fold() {
    let (mut pool, names) = setup();
    let (l, x) = (names["L"], names["delta_front"]);
    let zero = pool.zero();
    // The length of [L*sin(x), 0]: dividing by it is not known to be finite...
    let s = pool.call(Func::Sin, x);
    let c = pool.mul(l, s);
    let cc = pool.mul(c, c);
    let n = pool.call(Func::Sqrt, cc);
    let unchecked = pool.div(zero, n);
    assert_eq!(pool.as_const(unchecked), None);
    assert!(!pool.stays_finite(unchecked));
    // ... until the caller vouches for it.
    pool.assume_nonzero(n);
    assert_eq!(pool.div(zero, n), zero);
    let unit = pool.div(c, n);
    assert!(pool.stays_finite(unit));
    assert_eq!(pool.mul(zero, unit), zero);
    // A constant length speaks for itself: a zero vector still normalises to NaN.
    pool.assume_nonzero(zero);
    let nan = pool.div(zero, zero);
    assert!(pool.eval(nan, &[0.6, 0.1, 0.3]).is_nan());
}

#[test]
fn numbers_are_shared_by_bit_pattern() {
    let mut pool = ExprPool::new();
    let zero = pool.zero();
    assert_eq!(pool.constant(-0.0), zero);
    let nan = pool.constant(f64::NAN);
    assert_eq!(pool.constant(f64::NAN), nan);
    assert_ne!(pool.constant(1.0), pool.constant(1.0 + f64::EPSILON));
    let x = pool.symbol("x", SymbolKind::State(0));
    let y = pool.symbol("y", SymbolKind::State(1));
    let s = pool.call(Func::Sin, x);
    assert_eq!(pool.call(Func::Sin, x), s);
    assert_ne!(pool.call(Func::Cos, x), s);
    let q = pool.div(x, y);
    assert_eq!(pool.div(x, y), q);
    assert_ne!(pool.div(y, x), q);
    assert_ne!(pool.pow(x, y), q);
}

#[test]
fn suggestions_are_close_names() {
    let names = ["delta_front", "delta_rear", "pitch", "r"];
    let suggest = |name: &str| did_you_mean(name, names.iter().copied());
    assert_eq!(suggest("delta_frnt"), Some("delta_front"));
    assert_eq!(suggest("delta_raer"), Some("delta_rear"));
    assert_eq!(suggest("ptch"), Some("pitch"));
    assert_eq!(suggest("rr"), Some("r"));
    assert_eq!(suggest("roll"), None);
    assert_eq!(suggest("pitchangle"), None);
}
