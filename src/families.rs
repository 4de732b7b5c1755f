//! Generated rover families, for benchmarks and property tests: rovers of any size.

use quasistatic_model::schema::{Axis, DofSpec, ExprSrc};
use quasistatic_model::{Model, ModelBuilder, ModelError, Space};

/// A body carrying `modules` two-wheeled bogies: `1 + 3 * modules` parts.
///
/// Bogie `i` is pinned to the body about y, alternately on the left and right side and spread
/// along x; each of its two wheels has a motorised axle and a ground contact. The first bogie's
/// contacts carry lateral force, the others do not. State variables: `pitch`, `roll` and one
/// contact angle per wheel (`delta_<i>_front`, `delta_<i>_rear`).
pub fn bogie_train(modules: usize) -> Result<Model, ModelError> {
    let n = |v: f64| ExprSrc::Number(v);
    let mut b = ModelBuilder::new(&format!("bogie train x{modules}"), Space::Spatial)
        .parameter("r", 0.05)
        .parameter("max_trq", 2.0)
        .state("pitch", 0.0)
        .state("roll", 0.0)
        .attitude([0.0, -1.0, 0.0], "pitch")
        .attitude([1.0, 0.0, 0.0], "roll")
        .part("body", 5.0 + modules as f64, &[n(0.0), n(0.0), n(0.3)]);
    for i in 0..modules {
        let x = 0.5 * (i / 2) as f64;
        let y = if i % 2 == 0 { 0.2 } else { -0.2 };
        let bogie = format!("bogie_{i}");
        b = b.part(&bogie, 0.0, &[n(x), n(y), n(0.15)]).joint(
            &format!("pivot_{i}"),
            "body",
            &bogie,
            &[n(x), n(y), n(0.15)],
            DofSpec::Revolute(Axis::Y),
        );
        for (end, dx) in [("front", 0.1), ("rear", -0.1)] {
            let wheel = format!("wheel_{i}_{end}");
            let delta = format!("delta_{i}_{end}");
            let centre = [n(x + dx), n(y), ExprSrc::Text("r".into())];
            b = b
                .state(&delta, 0.0)
                .part(&wheel, 0.2, &centre)
                .joint(
                    &format!("axle_{i}_{end}"),
                    &bogie,
                    &wheel,
                    &centre,
                    DofSpec::Revolute(Axis::Y),
                )
                .motor(&format!("axle_{i}_{end}"), "max_trq")
                .contact(
                    &format!("contact_{i}_{end}"),
                    &wheel,
                    "r",
                    delta.as_str(),
                    i == 0,
                );
        }
    }
    b.build()
}

/// An articulated train of `carts` two-wheeled carts: `3 * carts` parts in a chain as deep as
/// the train is long.
///
/// Cart `i` is pinned to cart `i - 1` about y (the first cart is the root); each cart has a left
/// and a right wheel on motorised axles with ground contacts. The first cart's contacts carry
/// lateral force, the others do not. State variables: `pitch`, `roll` and one contact angle per
/// wheel (`delta_<i>_left`, `delta_<i>_right`).
pub fn wheeled_chain(carts: usize) -> Result<Model, ModelError> {
    let n = |v: f64| ExprSrc::Number(v);
    let mut b = ModelBuilder::new(&format!("wheeled chain x{carts}"), Space::Spatial)
        .parameter("r", 0.05)
        .parameter("max_trq", 2.0)
        .state("pitch", 0.0)
        .state("roll", 0.0)
        .attitude([0.0, -1.0, 0.0], "pitch")
        .attitude([1.0, 0.0, 0.0], "roll");
    for i in 0..carts {
        let x = -0.4 * i as f64;
        let cart = format!("cart_{i}");
        b = b.part(&cart, 2.0, &[n(x), n(0.0), n(0.15)]);
        if i > 0 {
            b = b.joint(
                &format!("hitch_{i}"),
                &format!("cart_{}", i - 1),
                &cart,
                &[n(x + 0.2), n(0.0), n(0.15)],
                DofSpec::Revolute(Axis::Y),
            );
        }
        for (side, y) in [("left", 0.15), ("right", -0.15)] {
            let wheel = format!("wheel_{i}_{side}");
            let delta = format!("delta_{i}_{side}");
            let centre = [n(x), n(y), ExprSrc::Text("r".into())];
            b = b
                .state(&delta, 0.0)
                .part(&wheel, 0.2, &centre)
                .joint(
                    &format!("axle_{i}_{side}"),
                    &cart,
                    &wheel,
                    &centre,
                    DofSpec::Revolute(Axis::Y),
                )
                .motor(&format!("axle_{i}_{side}"), "max_trq")
                .contact(
                    &format!("contact_{i}_{side}"),
                    &wheel,
                    "r",
                    delta.as_str(),
                    i == 0,
                );
        }
    }
    b.build()
}
