//! The kinds of validation errors.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::builder::ModelBuilder;
use crate::error::{InvalidKind, ModelError};
use crate::examples::TWO_WHEELS;
use crate::schema::Space;

/// The kind of the error of [`TWO_WHEELS`] with `from` replaced by `to` (once).
fn kind_after(from: &str, to: &str) -> InvalidKind {
    assert!(TWO_WHEELS.contains(from), "`{from}` is not in the model");
    let text = TWO_WHEELS.replacen(from, to, 1);
    let e = crate::load_str(&text, "two_wheels.ron").expect_err(to);
    assert!(matches!(e, ModelError::Invalid { .. }), "{e}");
    e.invalid_kind().expect("an invalid-model error has a kind")
}

#[test]
fn errors_have_kinds() {
    use InvalidKind::*;
    assert!(crate::load_str(TWO_WHEELS, "two_wheels.ron").is_ok());
    #[rustfmt::skip]
    let cases = [
        (r#"wheel: "wheel_front""#, r#"wheel: "wheel_frnt""#, UnknownName),
        (r#"("body", "wheel_rear")"#, r#"("bdy", "wheel_rear")"#, UnknownName),
        (r#"origin: [0.4, "r"]"#, r#"origin: [0.4, "rr"]"#, UnknownName),
        (r#""wheel_rear", mass"#, r#""wheel_front", mass"#, DuplicateName),
        (r#""axle_rear", parts"#, r#""axle_front", parts"#, DuplicateName),
        (r#""wheel_rear", mass"#, r#""ground", mass"#, BadName),
        (r#""wheel_rear", mass"#, r#""wheel rear", mass"#, BadName),
        (r#""r": 0.1"#, r#""sin": 0.1"#, BadName),
        ("mass: 10.0", "mass: -1", BadValue),
        ("mass: 10.0", "mass: 1e12", BadValue),
        ("com: [0.2, 0.2]", "com: [0.2, 0.2, 0.2]", BadValue),
        ("com: [0.2, 0.2]", r#"com: [0.2, "1/0"]"#, BadValue),
        ("com: [0.2, 0.2]", r#"com: [0.2, "(0.2"]"#, Expression),
        ("mass: 10.0", r#"mass: "10 + pitch""#, StateDependent),
        (
            "dofs: Revolute(Y), motor",
            "frame: (x: [0, 0, 0], y: [0, 1, 0]), dofs: Revolute(Y), motor",
            Degenerate,
        ),
        (
            "dofs: Revolute(Y), motor",
            "frame: (x: [1, 0, 0], y: [1, 0, 1]), dofs: Revolute(Y), motor",
            Degenerate,
        ),
        ("axis: [0, -1, 0]", "axis: [0, 0, 0]", Degenerate),
        (r#"("body", "wheel_rear")"#, r#"("wheel_rear", "wheel_rear")"#, Structure),
        (r#"wheel: "wheel_rear""#, r#"wheel: "ground""#, Structure),
        ("motor: (limit", "motor: (axis: Tx, limit", Dofs),
        ("dofs: Revolute(Y)", "dofs: Revolute(X)", Dofs),
        ("dofs: Revolute(Y)", "dofs: Fixed", Dofs),
    ];
    for (from, to, kind) in cases {
        assert_eq!(kind_after(from, to), kind, "{from} -> {to}");
    }
}

#[test]
fn builder_errors_have_kinds() {
    let misuse = ModelBuilder::new("m", Space::Planar)
        .part("body", 1.0, &[0.0.into(), 0.0.into()])
        .motor("axel", 2.0)
        .build()
        .unwrap_err();
    assert_eq!(misuse.invalid_kind(), Some(InvalidKind::Builder));
    // Without a file, the kind is the same as with one.
    let unconnected = ModelBuilder::new("m", Space::Planar)
        .part("body", 1.0, &[0.0.into(), 0.0.into()])
        .build()
        .unwrap_err();
    assert_eq!(unconnected.invalid_kind(), Some(InvalidKind::Structure));
    assert_eq!(unconnected.location(), None);
    let state = ModelError::state("a state error", "none");
    assert_eq!(state.invalid_kind(), None);
}

/// Two contacts that share one angle variable are a model error, located at the second
/// contact's angle (a terrain set that angle for one wheel and not the other).
#[test]
fn contacts_sharing_an_angle_variable_are_refused() {
    let text = TWO_WHEELS.replacen(
        r#"radius: "r", angle: "delta_rear""#,
        r#"radius: "r", angle: "delta_front""#,
        1,
    );
    let e = crate::load_str(&text, "two_wheels.ron").expect_err("a shared angle");
    assert_eq!(e.invalid_kind(), Some(InvalidKind::Structure));
    let message = e.to_string();
    assert!(
        message
            .contains("`contact_front` and `contact_rear` share the contact angle `delta_front`"),
        "{message}"
    );
}

/// In the Shrimp, `contact_rear` given the front contact's angle variable is refused at that
/// variable (file, line and column of `"delta_front"` in the rear contact), naming both
/// contacts, with a hint that names the variable to declare: a step set the angle for one
/// wheel and not the other, and the forces came out 3 N off as `solved`.
#[test]
fn contacts_sharing_an_angle_variable_are_located_with_a_hint() {
    use miette::Diagnostic;
    let shrimp = include_str!("../../../../models/shrimp.ron");
    let rear = r#"(name: "contact_rear", wheel: "wheel_rear", radius: "r", angle: "delta_rear""#;
    assert!(
        shrimp.contains(rear),
        "the Shrimp's rear contact is as expected"
    );
    let text = shrimp.replacen(
        rear,
        r#"(name: "contact_rear", wheel: "wheel_rear", radius: "r", angle: "delta_front""#,
        1,
    );
    let e = crate::load_str(&text, "shrimp.ron").expect_err("a shared angle");
    let at = e.location().expect("located");
    let line_start = text.find(r#"(name: "contact_rear""#).unwrap();
    let line = text[..line_start].matches('\n').count() + 1;
    let value = line_start + text[line_start..].find(r#""delta_front""#).unwrap() + 1;
    let column = value - text[..value].rfind('\n').map_or(0, |i| i + 1) + 1;
    assert_eq!(
        (at.file.as_str(), at.line, at.column),
        ("shrimp.ron", line, column)
    );
    assert_eq!(at.len, "delta_front".len());
    let message = e.to_string();
    assert!(
        message.starts_with(&format!("shrimp.ron:{line}:{column}: "))
            && message.contains("`contact_front` and `contact_rear` share the contact angle"),
        "{message}"
    );
    let help = e.help().map(|h| h.to_string()).unwrap_or_default();
    assert!(
        help.contains("its own state variable") && help.contains("`delta_rear`"),
        "{help}"
    );
}
