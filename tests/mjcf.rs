//! The MJCF export of every shipped model: well-formed XML, one body per part, one motor per
//! motor, the loops closed by equality constraints, and a keyframe as long as the joints and
//! actuators it sets. (Whether MuJoCo's forces agree with the statics is checked in Python,
//! `crates/python/tests/test_mujoco.py`.)
#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic::placement::Station;
use quasistatic::placement::mjcf::MjcfError;
use quasistatic::terrain::Terrain;
use quasistatic::{Error, MjcfExport, Pipeline};
use std::collections::BTreeSet;

const MODELS: [&str; 4] = ["three_wheels", "rocker_bogie", "shrimp", "shrimp_rigid"];

fn pipeline(name: &str) -> Pipeline {
    Pipeline::load(format!("{}/models/{name}.ron", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn export(p: &Pipeline, state: &str, terrain: Option<(&Terrain, f64)>) -> Result<String, Error> {
    let state = p.state(Some(state), &[])?;
    // As the command line runs it: the reference chain on a terrain, the chain as given
    // without one.
    let chain = match terrain {
        Some(_) => quasistatic::NamedChain::exact(),
        None => quasistatic::NamedChain::new("exact", quasistatic::optimize::Chain::exact()),
    };
    p.to_mjcf(&MjcfExport {
        state: &state,
        terrain: terrain.map(|(t, x)| {
            (
                t,
                Station {
                    x,
                    y: 0.0,
                    heading: 0.0,
                },
            )
        }),
        chain: &chain,
        mu: 1.0,
        climbing: false,
    })
}

/// The element names of `xml` in document order, checking that every tag is closed in order
/// (comments and the text between tags are skipped).
fn elements(xml: &str) -> Vec<String> {
    let mut open: Vec<String> = Vec::new();
    let mut seen = Vec::new();
    let mut rest = xml;
    while let Some(start) = rest.find('<') {
        rest = &rest[start..];
        if let Some(after) = rest.strip_prefix("<!--") {
            let end = after.find("-->").expect("an unclosed comment");
            rest = &after[end + 3..];
            continue;
        }
        let end = rest.find('>').expect("an unclosed tag");
        let tag = &rest[1..end];
        assert_eq!(
            tag.matches('"').count() % 2,
            0,
            "unbalanced quotes in <{tag}>"
        );
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(
                open.pop().as_deref(),
                Some(name.trim()),
                "</{name}> closes another tag"
            );
        } else {
            let name = tag.split_whitespace().next().unwrap().trim_end_matches('/');
            seen.push(name.to_string());
            if !tag.ends_with('/') {
                open.push(name.to_string());
            }
        }
        rest = &rest[end + 1..];
    }
    assert!(open.is_empty(), "unclosed elements: {open:?}");
    seen
}

/// The values of attribute `attr` of the elements `<tag ...>`.
fn attributes(xml: &str, tag: &str, attr: &str) -> Vec<String> {
    let prefix = format!("<{tag} ");
    xml.match_indices(&prefix)
        .filter_map(|(i, _)| {
            let element = &xml[i..i + xml[i..].find('>').unwrap()];
            let key = format!(" {attr}=\"");
            let at = element.find(&key)? + key.len();
            Some(element[at..at + element[at..].find('"').unwrap()].to_string())
        })
        .collect()
}

fn numbers(list: &str) -> usize {
    list.split_whitespace()
        .inspect(|x| assert!(x.parse::<f64>().unwrap().is_finite()))
        .count()
}

fn check(p: &Pipeline, xml: &str) {
    let model = p.model();
    let elements = elements(xml);
    assert_eq!(elements.first().map(String::as_str), Some("mujoco"));
    let bodies: BTreeSet<String> = attributes(xml, "body", "name").into_iter().collect();
    for part in model.parts() {
        assert!(
            bodies.contains(&part.name),
            "no body for part {}",
            part.name
        );
    }
    let treads = bodies.iter().filter(|b| b.starts_with("tread:")).count();
    assert_eq!(bodies.len(), model.parts().len() + treads);
    let motors = attributes(xml, "motor", "name");
    let axles: Vec<&String> = motors.iter().filter(|m| !m.contains(':')).collect();
    assert_eq!(axles.len(), model.motors().count(), "{motors:?}");
    for (j, _) in model.motors() {
        assert!(motors.contains(&model.joint(j).name));
    }
    // Every loop (internal joints beyond a spanning tree) is closed by one joint, as one or two
    // connects (a ball, a pin) or a weld.
    let internal = model
        .joints()
        .iter()
        .filter(|j| j.contact.is_none())
        .count();
    let loops = internal + 1 - model.parts().len();
    let closing: BTreeSet<String> = attributes(xml, "connect", "name")
        .into_iter()
        .chain(attributes(xml, "weld", "name"))
        .map(|n| n.split(':').next().unwrap().to_string())
        .collect();
    assert_eq!(closing.len(), loops, "{closing:?}");
    for j in &closing {
        assert!(model.joint_id(j).is_some(), "{j} is no joint of the model");
    }
    // The keyframe sets every coordinate and every actuator.
    let free = attributes(xml, "freejoint", "name").len();
    let kinds = attributes(xml, "joint", "type");
    let balls = kinds.iter().filter(|k| *k == "ball").count();
    let qpos = 7 * free + 4 * balls + kinds.len() - balls;
    let key_qpos = attributes(xml, "key", "qpos");
    assert_eq!(numbers(&key_qpos[0]), qpos);
    let key_ctrl = attributes(xml, "key", "ctrl");
    assert_eq!(numbers(&key_ctrl[0]), motors.len());
    let geoms = attributes(xml, "geom", "name");
    for (j, _) in model.contacts() {
        assert!(
            geoms.contains(&model.joint(j).name),
            "no wheel geom for a contact"
        );
    }
}

#[test]
fn every_shipped_model_exports_on_the_plane_of_its_flat_state() {
    for name in MODELS {
        let p = pipeline(name);
        let xml = export(&p, "flat", None).unwrap();
        check(&p, &xml);
        assert!(xml.contains(r#"type="plane""#), "{name}");
    }
}

#[test]
fn a_state_whose_wheels_are_not_on_one_plane_stands_on_a_pad_per_wheel() {
    let p = pipeline("shrimp");
    let xml = export(&p, "step_front", None).unwrap();
    check(&p, &xml);
    assert_eq!(
        attributes(&xml, "geom", "class")
            .iter()
            .filter(|c| *c == "ground")
            .count(),
        p.model().contacts().count()
    );
}

#[test]
fn placed_models_export_their_terrain_as_boxes() {
    let step = Terrain::parse_arg(
        "step:at=0.55,height=0.05,y_min=0,y_max=1",
        std::path::Path::new("."),
    )
    .unwrap();
    for (name, at) in [
        ("three_wheels", 0.0),
        ("rocker_bogie", 0.1),
        ("shrimp", 0.0),
    ] {
        let p = pipeline(name);
        let xml = export(&p, "flat", Some((&step, at))).unwrap();
        check(&p, &xml);
        assert!(xml.contains(r#"type="box""#), "{name}");
    }
}

#[test]
fn loops_close_through_balls_so_universal_joints_stay_in_the_tree() {
    // The rocker-bogie's rods have a ball at the bar and a universal joint at the rocker: the
    // balls close the differential's two loops, the universal joints become two hinges each.
    let p = pipeline("rocker_bogie");
    let xml = export(&p, "flat", None).unwrap();
    let connects = attributes(&xml, "connect", "name");
    assert_eq!(connects.len(), 2);
    assert!(connects.iter().all(|c| c.contains("_bar:")), "{connects:?}");
    let joints = attributes(&xml, "joint", "name");
    assert!(joints.contains(&"diff_link_left_rocker:Ry".to_string()));
    assert!(joints.contains(&"diff_link_left_rocker:Rz".to_string()));
}

#[test]
fn a_friction_coefficient_that_is_not_positive_is_an_error() {
    let p = pipeline("three_wheels");
    let state = p.state(None, &[]).unwrap();
    let err = p
        .to_mjcf(&MjcfExport {
            state: &state,
            terrain: None,
            chain: &quasistatic::NamedChain::exact(),
            mu: 0.0,
            climbing: false,
        })
        .unwrap_err();
    assert!(matches!(err, Error::Mjcf(MjcfError::Friction(_))), "{err}");
}

#[test]
fn a_model_that_cannot_be_placed_is_an_error_not_a_file() {
    let p = pipeline("shrimp_rigid");
    let flat = Terrain::flat();
    let err = export(&p, "flat", Some((&flat, 0.0))).unwrap_err();
    assert!(matches!(err, Error::Placement(_)), "{err}");
}
