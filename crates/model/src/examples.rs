//! Small example models as text, for documentation and tests that must not depend on files.

/// A planar rover with a body and two driven wheels: 3 parts, 2 pins, 2 contacts
/// (`MO = 3*3 - 2*4 = 1`), a reduced system `M` of 5x6 and a 1-dimensional torque space.
/// Named state `slope`: a 0.1 rad slope under both wheels.
pub const TWO_WHEELS: &str = r#"
Model(
    name: "TwoWheels",
    space: Planar,
    parameters: { "r": 0.1, "max_trq": 2.0 },
    state: {
        "pitch": (default: 0.0, doc: "positive raises the front"),
        "delta_front": (default: 0.0),
        "delta_rear": (default: 0.0),
    },
    states: { "slope": { "pitch": 0.1, "delta_front": 0.1, "delta_rear": 0.1 } },
    attitude: [ (axis: [0, -1, 0], angle: "pitch") ],
    parts: [
        (name: "body", mass: 10.0, com: [0.2, 0.2]),
        (name: "wheel_front", mass: 0.5, com: [0.4, "r"]),
        (name: "wheel_rear", mass: 0.5, com: [0.0, "r"]),
    ],
    joints: [
        (name: "axle_front", parts: ("body", "wheel_front"), origin: [0.4, "r"],
         dofs: Revolute(Y), motor: (limit: "max_trq")),
        (name: "axle_rear", parts: ("body", "wheel_rear"), origin: [0.0, "r"],
         dofs: Revolute(Y), motor: (limit: "max_trq")),
    ],
    contacts: [
        (name: "contact_front", wheel: "wheel_front", radius: "r", angle: "delta_front"),
        (name: "contact_rear", wheel: "wheel_rear", radius: "r", angle: "delta_rear"),
    ],
)
"#;

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    #[test]
    fn two_wheels_loads() {
        let model = crate::load_str(super::TWO_WHEELS, "two_wheels.ron").unwrap();
        assert_eq!((model.parts.len(), model.joints.len()), (3, 4));
    }
}
