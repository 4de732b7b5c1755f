//! Loop closure, placement on terrains and traversals: the geometric invariants of issue 8
//! (closed loops, rigid parts, parallel bogie links, flat and ramp placements) and bad input.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use quasistatic::Pipeline;
use quasistatic::optimize::Chain;
use quasistatic::placement::{
    PositionStatus, Rover, Station, StrategyStatus, TraverseReport, place,
};
use quasistatic::terrain::Terrain;
use std::path::Path;

fn terrain(arg: &str) -> Terrain {
    Terrain::parse_arg(arg, Path::new(".")).unwrap_or_else(|e| panic!("{arg}: {e}"))
}

fn pipeline(name: &str) -> Pipeline {
    Pipeline::load(format!("models/{name}.ron")).unwrap_or_else(|e| panic!("{name}: {e:?}"))
}

/// Sweeps `p` over `ground` at world x = `xs` with the exact chain.
fn sweep(p: &Pipeline, ground: &Terrain, xs: impl Iterator<Item = f64>) -> TraverseReport {
    common::sweep_chains(
        p,
        ground,
        &[quasistatic::NamedChain::new("exact", Chain::exact())],
        xs,
    )
}

/// Distances between the joints of every part stay those of the nominal model: the loops are
/// closed and no part deforms. (A joint's origin is placed through its first part, so a part
/// reached through a loop sees its joints where the closure puts them.)
fn assert_rigid(p: &Pipeline, rover: &Rover, state: &quasistatic::model::State, what: &str) {
    let model = p.model();
    let nominal = rover.poses(&model.default_state()).1;
    let (_, now) = rover.poses(state);
    for (pi, _) in model.parts().iter().enumerate() {
        let on: Vec<usize> = model
            .joints()
            .iter()
            .enumerate()
            .filter(|(_, j)| {
                j.contact.is_none()
                    && (j.parent.part().map(|x| x.0) == Some(pi)
                        || j.child.part().map(|x| x.0) == Some(pi))
            })
            .map(|(k, _)| k)
            .collect();
        for a in 0..on.len() {
            for b in (a + 1)..on.len() {
                let d0 = (nominal[on[a]] - nominal[on[b]]).norm();
                let d1 = (now[on[a]] - now[on[b]]).norm();
                assert!(
                    (d0 - d1).abs() < 1e-10,
                    "{what}: part {} joints {} and {}: distance {d0} became {d1}",
                    model.parts()[pi].name,
                    model.joints()[on[a]].name,
                    model.joints()[on[b]].name
                );
            }
        }
    }
}

#[test]
fn three_wheels_on_flat_ground_places_level_with_the_fork_at_rest() {
    let p = pipeline("three_wheels");
    let rover = Rover::new(p.model()).unwrap();
    let placed = place(
        p.model(),
        &rover,
        &terrain("flat"),
        Station::default(),
        None,
    )
    .unwrap();
    for name in ["pitch", "fork", "delta_front", "delta_middle", "delta_rear"] {
        let v = placed.state.get(name).unwrap();
        assert!(v.abs() < 1e-9, "{name} = {v}");
    }
    assert!(placed.z.abs() < 1e-9, "z = {}", placed.z);
}

#[test]
fn on_a_ramp_the_pitch_and_every_contact_angle_equal_the_slope() {
    for (model, x) in [("three_wheels", 0.0), ("shrimp", 0.0)] {
        let p = pipeline(model);
        let rover = Rover::new(p.model()).unwrap();
        let rise: f64 = 0.9;
        let length: f64 = 4.0;
        let ramp = terrain(&format!("ramp:at=-2,length={length},rise={rise}"));
        let slope = (rise / length).atan();
        let placed = place(
            p.model(),
            &rover,
            &ramp,
            Station {
                x,
                ..Default::default()
            },
            None,
        )
        .unwrap_or_else(|e| panic!("{model}: {e}"));
        let pitch = placed.state.get("pitch").unwrap();
        assert!(
            (pitch - slope).abs() < 1e-9,
            "{model}: pitch {pitch} vs {slope}"
        );
        for w in &placed.wheels {
            assert!(
                (w.angle - slope).abs() < 1e-9,
                "{model}: {} angle {} vs {slope}",
                w.contact,
                w.angle
            );
            assert!(w.gap.abs() < 1e-10, "{model}: {} gap {}", w.contact, w.gap);
        }
        assert!(placed.closure_residual < 1e-10);
    }
}

#[test]
fn shrimp_bogie_links_stay_parallel_to_the_body_vertical() {
    let p = pipeline("shrimp");
    let rover = Rover::new(p.model()).unwrap();
    for angle in [-0.5f64, -0.2, 0.1, 0.35, 0.6] {
        let state = p
            .state(None, &[("bogie_left", angle), ("bogie_right", -angle)])
            .unwrap();
        assert!(p.model().closure().residual(&state) < 1e-10);
        let (parts, _) = rover.poses(&state);
        let body = p.model().part_id("body").unwrap().0;
        for link in [
            "bogie_left_front",
            "bogie_left_rear",
            "bogie_right_front",
            "bogie_right_rear",
        ] {
            let k = p.model().part_id(link).unwrap().0;
            let relative = parts[body].0.transpose() * parts[k].0;
            let deviation = (relative - quasistatic::placement::Matrix3::identity()).norm();
            assert!(
                deviation < 1e-10,
                "{link} at bogie angle {angle}: {deviation}"
            );
        }
        // The bars turn by the bogie angle: the upper bar's rotation is not the identity.
        let bar = p.model().part_id("bogie_left_upper").unwrap().0;
        let turned = (parts[bar].0 - quasistatic::placement::Matrix3::identity()).norm();
        assert!(
            turned > 0.1 * angle.abs(),
            "the upper bar did not turn at {angle}"
        );
        assert_rigid(&p, &rover, &state, &format!("bogie angle {angle}"));
    }
}

#[test]
fn a_sweep_over_a_step_keeps_the_loops_closed_and_the_parts_rigid() {
    let p = pipeline("shrimp");
    let model = p.model();
    let rover = Rover::new(model).unwrap();
    let step = terrain("step:at=0.5,height=0.05");
    let report = sweep(&p, &step, (0..=40).map(|i| 0.02 * i as f64));
    let mut placed = 0;
    for pos in &report.positions {
        if pos.status == PositionStatus::NoPlacement {
            continue;
        }
        placed += 1;
        let residual = pos.closure_residual.unwrap();
        assert!(
            residual < 1e-10,
            "s = {}: closure residual {residual}",
            pos.s
        );
        let mut state = model.default_state();
        for (k, v) in &pos.state {
            state.set(k, *v).unwrap();
        }
        assert_rigid(&p, &rover, &state, &format!("s = {}", pos.s));
        for (name, c) in &pos.contacts {
            if !c.lifted {
                let w = pos.state[&format!("delta_{}", name.trim_start_matches("contact_"))];
                assert!(
                    (w - c.angle).abs() < 1e-12,
                    "{name}: state and contact angle differ"
                );
            }
        }
    }
    assert!(placed >= 35, "only {placed} of 41 positions placed");
    // Flat ground before the step: level, no torque needed.
    let first = &report.positions[0];
    assert_eq!(first.status, PositionStatus::Placed);
    assert!(first.strategies["exact"].max_ratio.unwrap() < 1e-9);
}

/// A planar four-bar with angles on three of its pins, whose crank cannot turn all the way round (a Grashof double rocker:
/// ground 1, crank 0.6, coupler 0.3, rocker 0.92): past its reach the loop cannot close (at
/// theta = -1.5 the crank's end is 1.6 from the rocker's pin, which the coupler and the rocker
/// span at most 1.22).
fn four_bar() -> quasistatic::model::ModelBuilder {
    use quasistatic::model::ModelBuilder;
    use quasistatic::model::schema::{Axis, DofSpec};
    let pin = || DofSpec::Revolute(Axis::Y);
    ModelBuilder::new("double rocker", quasistatic::model::Space::Planar)
        .state("theta", 0.0)
        .state("phi", 0.0)
        .state("psi", 0.0)
        .part("frame", 1.0, &[0.5.into(), 0.0.into()])
        .part("crank", 1.0, &[0.0.into(), 0.3.into()])
        .part("coupler", 1.0, &[0.15.into(), 0.6.into()])
        .part("rocker", 1.0, &[0.65.into(), 0.3.into()])
        .joint(
            "crank_pin",
            "frame",
            "crank",
            &[0.0.into(), 0.0.into()],
            pin(),
        )
        .angle("crank_pin", "theta")
        .joint(
            "coupler_pin",
            "crank",
            "coupler",
            &[0.0.into(), 0.6.into()],
            pin(),
        )
        .angle("coupler_pin", "phi")
        .joint(
            "rocker_top",
            "coupler",
            "rocker",
            &[0.3.into(), 0.6.into()],
            pin(),
        )
        .joint(
            "rocker_pin",
            "frame",
            "rocker",
            &[1.0.into(), 0.0.into()],
            pin(),
        )
        .angle("rocker_pin", "psi")
}

fn double_rocker() -> quasistatic::model::Model {
    four_bar().build().unwrap()
}

#[test]
fn a_loop_that_cannot_close_is_an_error_naming_it() {
    let model = double_rocker();
    let mut state = model.default_state();
    state.set("theta", 0.1).unwrap();
    model.close(&mut state).unwrap();
    assert!(model.closure().residual(&state) < 1e-10);
    let mut far = model.default_state();
    far.set("theta", -1.5).unwrap();
    let e = model.close(&mut far).unwrap_err();
    let text = format!("{e}");
    assert!(text.contains("cannot close"), "{text}");
    for joint in ["crank_pin", "coupler_pin", "rocker_top", "rocker_pin"] {
        assert!(text.contains(joint), "{joint} not named: {text}");
    }
    assert_eq!(far.get("theta"), Some(-1.5), "the state keeps its values");
}

#[test]
fn loops_report_the_angles_the_framework_chose() {
    let model = double_rocker();
    let g = &model.closure().groups[0];
    assert!(g.chosen);
    assert_eq!(g.independent.len(), 1);
    assert_eq!(model.state_variables()[g.independent[0]].name, "theta");
}

#[test]
fn an_unclosed_state_is_refused_by_the_reduction() {
    let p = pipeline("shrimp");
    let mut state = p.model().default_state();
    p.model().set(&mut state, "fork", 0.2).unwrap();
    let e = p.reduce(&state).unwrap_err();
    assert!(format!("{e}").contains("is open by"), "{e}");
    p.model().close(&mut state).unwrap();
    p.reduce(&state).unwrap();
    // A closed state remembers its closure, but only for the loop angles it was closed with:
    // a contact angle may change, a loop angle changed afterwards is checked again.
    let mut contact = state.clone();
    p.model().set(&mut contact, "delta_front", 0.3).unwrap();
    p.reduce(&contact).unwrap();
    let mut moved = state.clone();
    p.model().set(&mut moved, "fork_lower", 0.1).unwrap();
    let e = p.reduce(&moved).unwrap_err();
    assert!(format!("{e}").contains("is open by"), "{e}");
    // Nor does another model's closure count: a design with other fork links checks it.
    let design = p.with_parameters(&[("fork_cz".into(), 0.2)]).unwrap();
    let e = design.reduce(&state).unwrap_err();
    assert!(format!("{e}").contains("is open by"), "{e}");
}

#[test]
fn bad_terrains_are_clear_errors() {
    for (arg, needle) in [
        ("stepp:at=1,height=0.1", "step"),
        ("step:at=1,hieght=0.1", "hieght"),
        ("step:at=1", "height"),
        ("step:at=nan,height=0.1", "nan"),
    ] {
        let e = Terrain::parse_arg(arg, Path::new(".")).unwrap_err();
        let text = format!("{e}").to_lowercase();
        assert!(text.contains(needle), "{arg}: {text}");
    }
}

#[test]
fn a_station_off_the_terrain_is_an_error_not_a_position() {
    let dir = std::env::temp_dir().join(format!("qs-profile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("short.csv");
    std::fs::write(&csv, "x,z\n-1,0\n1,0\n").unwrap();
    let t = terrain(&format!("profile:{}", csv.display()));
    let p = pipeline("three_wheels");
    let rover = Rover::new(p.model()).unwrap();
    let e = place(
        p.model(),
        &rover,
        &t,
        Station {
            x: 5.0,
            ..Default::default()
        },
        None,
    )
    .unwrap_err();
    assert!(
        matches!(e, quasistatic::placement::PlaceFailure::Terrain { .. }),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_angle_on_a_rigid_loop_is_a_located_error() {
    let text = std::fs::read_to_string("models/three_wheels.ron").unwrap();
    // Close a loop body - fork - wheel_front - body with a pin: the fork can then not turn.
    let closed = text.replace(
        "    ],\n    contacts: [",
        "        (name: \"brace\", parts: (\"body\", \"wheel_front\"), origin: [0.60, 0.1], dofs: Revolute(Y)),\n    ],\n    contacts: [",
    );
    assert_ne!(closed, text);
    let e = quasistatic::model::load_str(&closed, "braced.ron").unwrap_err();
    let msg = format!("{e}");
    assert!(
        msg.contains("cannot move") && msg.contains("`fork`"),
        "{msg}"
    );
}

/// The issue's bar for the shipped Shrimp: over a step of one wheel diameter every position
/// is placed with all six wheels down, and the exact chain needs a friction coefficient
/// below 1.
#[test]
fn shrimp_climbs_a_step_of_one_wheel_diameter_with_mu_below_one() {
    let p = pipeline("shrimp");
    let model = p.model();
    let diameter = 2.0
        * model.constant_value(
            model
                .parameters()
                .iter()
                .find(|q| q.name == "r")
                .unwrap()
                .symbol,
        );
    let step = terrain(&format!("step:at=0.5,height={diameter}"));
    let report = sweep(&p, &step, (0..=100).map(|i| 0.01 * i as f64));
    for pos in &report.positions {
        assert_eq!(
            pos.status,
            PositionStatus::Placed,
            "s = {}: {:?}",
            pos.s,
            pos.message
        );
        assert!(pos.lifted.is_empty());
        let s = &pos.strategies["exact"];
        assert_eq!(s.status, StrategyStatus::Solved, "s = {}", pos.s);
    }
    let mu = report.summary.required_mu["exact"].unwrap();
    assert!(mu < 1.0, "required friction coefficient {mu}");
    // The front wheel really climbs: it ends on the step's top.
    let last = report.positions.last().unwrap();
    assert!((last.contacts["contact_front"].point[2] - diameter).abs() < 1e-9);
}

/// The rocker-bogie's differential: a step under the left side only turns the rockers in
/// opposite directions (the bar turns), and the loop stays closed and rigid.
#[test]
fn rocker_bogie_differential_turns_the_rockers_oppositely() {
    let p = pipeline("rocker_bogie");
    let rover = Rover::new(p.model()).unwrap();
    let step = terrain("step:at=0.3,height=0.1,y_min=0,y_max=1");
    let placed = place(
        p.model(),
        &rover,
        &step,
        Station {
            x: 0.2,
            ..Default::default()
        },
        None,
    )
    .unwrap();
    let left = placed.state.get("rocker_left").unwrap();
    let right = placed.state.get("rocker_right").unwrap();
    assert!(left > 0.02, "the left rocker rises: {left}");
    assert!(right < -0.02, "the right rocker goes down: {right}");
    assert!(placed.state.get("differential").unwrap().abs() > 0.01);
    assert!(placed.closure_residual < 1e-10);
    for w in &placed.wheels {
        assert!(w.gap.abs() < 1e-10, "{} gap {}", w.contact, w.gap);
    }
    assert_rigid(
        &p,
        &rover,
        &placed.state,
        "rocker-bogie on a one-sided step",
    );
}

/// Driving off a drop deeper than the fork reaches: the front wheel lifts, the sprung fork
/// settles where its spring balances the wheel's weight (the chain then solves, verified
/// against every part's equilibrium in the model without the front contact), and further on
/// the rover, balanced on a wheel at the edge, would fall: `tips`, never a `placed` result
/// that needs a pulling normal force.
#[test]
fn a_deep_drop_lifts_the_front_wheel_then_tips_the_rover() {
    let p = pipeline("three_wheels");
    let drop = terrain("step:at=0.8,height=-0.5");
    let report = sweep(&p, &drop, (0..=15).map(|i| 0.30 + 0.02 * i as f64));
    let lifted = report
        .positions
        .iter()
        .find(|q| q.status == PositionStatus::LiftOff)
        .expect("a position with a lifted wheel");
    assert_eq!(lifted.lifted, vec!["contact_front".to_string()]);
    assert!(lifted.contacts["contact_front"].lifted);
    let s = &lifted.strategies["exact"];
    assert_eq!(s.status, StrategyStatus::Solved, "{s:?}");
    assert!(!s.normals.contains_key("contact_front"));
    assert!(
        s.normals.values().all(|&n| n >= 0.01 - 1e-9),
        "{:?}",
        s.normals
    );
    assert!(
        report
            .positions
            .iter()
            .any(|q| q.status == PositionStatus::Tips),
        "the rover falls past the edge"
    );
    for q in &report.positions {
        if let Some(r) = q.strategies.get("exact")
            && r.status == StrategyStatus::Solved
        {
            assert!(r.normals.values().all(|&n| n >= 0.01 - 1e-9), "s = {}", q.s);
        }
    }
}

/// A wheel at the foot of a low step touches the ground and the step's edge at once: the
/// placement reports the event.
#[test]
fn a_wheel_at_the_foot_of_a_step_is_an_event() {
    let p = pipeline("three_wheels");
    let rover = Rover::new(p.model()).unwrap();
    // Front wheel centre at x = 0.6, radius 0.1: a 5 cm edge at 0.6 + sqrt(0.1^2 - 0.05^2).
    let edge = 0.6 + (0.01f64 - 0.0025).sqrt();
    let step = terrain(&format!("step:at={edge},height=0.05"));
    let placed = place(p.model(), &rover, &step, Station::default(), None).unwrap();
    let front = placed
        .wheels
        .iter()
        .find(|w| w.contact == "contact_front")
        .unwrap();
    assert_eq!(front.touching, 2, "{front:?}");
    assert!(
        placed
            .events
            .iter()
            .any(|e| e.contains("contact_front") && e.contains("2 points")),
        "{:?}",
        placed.events
    );
}

/// With an angle on every joint of a planar four-bar, the loop-closing joint's angle is
/// measured from the relative pose of its parts; the relative rotations around a closed planar
/// loop add up to zero.
#[test]
fn an_angle_on_the_loop_closing_joint_follows_the_loop() {
    let model = four_bar()
        .state("chi", 0.0)
        .angle("rocker_top", "chi")
        .loop_independent("four-bar", &["theta"])
        .build()
        .unwrap();
    for theta in [0.1, 0.05, -0.05] {
        let mut state = model.default_state();
        state.set("theta", theta).unwrap();
        model.close(&mut state).unwrap();
        let g = |n: &str| state.get(n).unwrap();
        assert!(model.closure().residual(&state) < 1e-10);
        let sum = g("theta") + g("phi") + g("chi") - g("psi");
        assert!(
            sum.abs() < 1e-9,
            "theta {theta}: the rotations add up to {sum}"
        );
        assert!(g("chi").abs() > 1e-3 || theta.abs() < 1e-3);
    }
}

/// Stability along a path: on flat ground the Shrimp's static margin is the half track of its
/// bogies (its centre of mass lies on the middle plane), and on a slope both the margin and
/// the force-angle measure shrink; the load spread of a solution is at least 1.
#[test]
fn stability_margins_shrink_on_a_slope() {
    let p = pipeline("shrimp");
    let rover = Rover::new(p.model()).unwrap();
    let flat = place(
        p.model(),
        &rover,
        &terrain("flat"),
        Station::default(),
        None,
    )
    .unwrap();
    let ramp = terrain("ramp:at=-3,length=6,rise=1.5");
    let tilted = place(p.model(), &rover, &ramp, Station::default(), None).unwrap();
    let s0 = quasistatic::placement::stability(&rover, &flat).unwrap();
    let s1 = quasistatic::placement::stability(&rover, &tilted).unwrap();
    let w = p.model().constant_value(
        p.model()
            .parameters()
            .iter()
            .find(|q| q.name == "w")
            .unwrap()
            .symbol,
    );
    assert!((s0.static_margin - w).abs() < 1e-9, "{}", s0.static_margin);
    assert!(s1.static_margin < s0.static_margin && s1.static_margin > 0.0);
    assert!(s1.force_angle < s0.force_angle && s1.force_angle > 0.0);
    let report = sweep(&p, &terrain("flat"), [0.0].into_iter());
    let spread = report.positions[0].strategies["exact"].load_spread.unwrap();
    assert!(spread >= 1.0);
}

/// A symmetric rover on a symmetric obstacle (a step across the whole path) stays level
/// sideways: zero roll, and the exact optimum loads its left and right wheels alike. Where the
/// front wheel is in the step's corner the optimum to hold still is set by that wheel alone
/// and leaves the others' loads free, so the symmetry is checked on the climbing optimum.
#[test]
fn a_symmetric_rover_on_a_symmetric_obstacle_has_no_roll() {
    let p = pipeline("shrimp");
    let report = sweep(
        &p,
        &terrain("step:at=0.5,height=0.08"),
        (0..=16).map(|i| 0.05 * i as f64),
    );
    for pos in &report.positions {
        assert_eq!(pos.status, PositionStatus::Placed, "s = {}", pos.s);
        assert!(
            pos.state["roll"].abs() < 1e-9,
            "s = {}: roll {}",
            pos.s,
            pos.state["roll"]
        );
        assert!((pos.state["bogie_left"] - pos.state["bogie_right"]).abs() < 1e-9);
        let exact = &pos.strategies["exact"];
        let n = &exact.climb.as_deref().unwrap_or(exact).normals;
        for (l, r) in [
            ("contact_left_front", "contact_right_front"),
            ("contact_left_rear", "contact_right_rear"),
        ] {
            let scale = n[l].abs().max(1.0);
            assert!(
                (n[l] - n[r]).abs() < 1e-6 * scale,
                "s = {}: {l} {} vs {r} {}",
                pos.s,
                n[l],
                n[r]
            );
        }
    }
}

#[test]
fn the_sensitivities_of_a_closure_are_the_derivatives_of_its_dependent_angles() {
    // Closing with sensitivities reuses the closure's last evaluation: the same numbers as a
    // fresh one, and the derivatives of the dependent angles by central differences.
    let p = pipeline("shrimp");
    let model = p.model();
    let mut state = model.default_state();
    model.set(&mut state, "fork", 0.2).unwrap();
    let mut plain = state.clone();
    let (report, sensitivities) = model.close_with_sensitivities(&mut state).unwrap();
    assert_eq!(report, model.close(&mut plain).unwrap());
    assert_eq!(state.values, plain.values);
    let groups = &model.closure().groups;
    assert_eq!(sensitivities.len(), groups.len());
    assert!(!groups.is_empty());
    for (g, s) in groups.iter().zip(&sensitivities) {
        assert_eq!(s, &g.sensitivity(&state.values));
        for (c, &ind) in g.independent.iter().enumerate() {
            let h = 1e-6;
            let moved = |by: f64| {
                let mut m = state.clone();
                m.values[ind] += by;
                model.close(&mut m).unwrap();
                m
            };
            let (up, down) = (moved(h), moved(-h));
            for (r, &dep) in g.dependent.iter().enumerate() {
                let fd = (up.values[dep] - down.values[dep]) / (2.0 * h);
                assert!(
                    (fd - s[r][c]).abs() < 1e-6 * (1.0 + fd.abs()),
                    "d {} / d {}: {} against {fd}",
                    model.state_variables()[dep].name,
                    model.state_variables()[ind].name,
                    s[r][c]
                );
            }
        }
    }
}
