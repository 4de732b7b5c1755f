//! The importer as a user meets it through the facade: the zoo's public descriptions import
//! with the mobility of the real mechanism and weigh on flat ground what their wheels carry,
//! the zoo's models load as written, and a shipped model exported to MJCF imports back to the
//! same mobility, reduced system and optimum.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic::import::{ImportSettings, import_file, import_str};
use quasistatic::optimize::Chain;
use quasistatic::{MjcfExport, NamedChain, Pipeline};
use std::path::Path;

/// The mobility (rank, hyperstatism) and the weight check of an imported model's text.
fn check_model(text: &str, name: &str) -> Pipeline {
    let pipeline = Pipeline::from_str(text, name).unwrap_or_else(|e| panic!("{name}: {e:?}"));
    let state = pipeline.state(Some("flat"), &[]).expect("flat state");
    let mobility = pipeline.mobility(&state).expect("mobility");
    assert_eq!(
        (mobility.rank.mobility, mobility.rank.hyperstatism),
        (1, 0),
        "{name}: {}",
        mobility.grubler.formula
    );
    let report = pipeline
        .optimize(&state, &Chain::exact())
        .expect("optimize");
    let weight: f64 = pipeline
        .model()
        .parts()
        .iter()
        .map(|p| pipeline.model().constant_value(p.mass))
        .sum::<f64>()
        * 9.81;
    let normals: f64 = report.contacts.iter().map(|c| c.normal).sum();
    // Tolerance: the equilibrium is solved to rounding, relative 1e-9.
    assert!(
        (normals - weight).abs() <= 1e-9 * weight.max(1.0),
        "{name}: normals {normals} against weight {weight}"
    );
    assert!(weight > 0.0, "{name} has no weight");
    pipeline
}

fn zoo_source(path: &str, settings: ImportSettings) -> quasistatic::import::Imported {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models/zoo/sources")
        .join(path);
    import_file(&path, &settings).unwrap_or_else(|e| panic!("{}: {e:?}", path.display()))
}

#[test]
fn the_open_source_rover_imports_as_a_rocker_bogie_once_its_rockers_are_freed() {
    let settings = ImportSettings {
        passive: vec!["rocker_bogie_joint_*_1".into()],
        differential: vec![(
            "rocker_bogie_joint_L_1".into(),
            "rocker_bogie_joint_R_1".into(),
        )],
        ..ImportSettings::default()
    };
    let imported = zoo_source("osr/osr_gazebo/urdf/osr.urdf.xacro", settings);
    let mobility = imported.diagnosis.mobility.as_ref().expect("analysed");
    assert_eq!(
        mobility.suspension_freedoms,
        Some(3),
        "differential and two bogies"
    );
    check_model(&imported.text, "osr.ron");
    // As published (rockers fixed), the suspension cannot follow the ground: hyperstatic.
    let as_published = zoo_source(
        "osr/osr_gazebo/urdf/osr.urdf.xacro",
        ImportSettings::default(),
    );
    assert!(
        as_published
            .diagnosis
            .mobility
            .as_ref()
            .is_some_and(|m| m.hyperstatism > 0)
    );
}

#[test]
fn curio_closes_its_differential_with_the_sdf_loop_in_gazebo() {
    let imported = zoo_source(
        "curio/curio_description/urdf/curio.urdf.xacro",
        ImportSettings::default(),
    );
    assert_eq!(
        imported
            .diagnosis
            .mobility
            .as_ref()
            .and_then(|m| m.suspension_freedoms),
        Some(3)
    );
    // The file's joint limits are the model's joint ranges, which placement respects.
    let bogie = imported
        .model
        .joints
        .iter()
        .find(|j| j.name == "left_bogie_joint")
        .expect("the bogie joint");
    assert!(bogie.range.is_some(), "{bogie:?}");
    check_model(&imported.text, "curio.ron");
}

#[test]
fn the_zoo_models_load_as_written() {
    for name in ["osr.ron", "curio.ron", "m2020.ron"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("models/zoo")
            .join(name);
        let text = std::fs::read_to_string(&path).expect("zoo model");
        check_model(&text, name);
    }
}

#[test]
fn a_shipped_model_exported_to_mjcf_imports_back_to_the_same_mechanism_and_optimum() {
    for name in ["shrimp.ron", "rocker_bogie.ron"] {
        let original = Pipeline::load(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("models")
                .join(name),
        )
        .expect("shipped model");
        let flat = original.state(None, &[]).expect("state");
        let chain = NamedChain::new("exact", Chain::exact());
        let xml = original
            .to_mjcf(&MjcfExport {
                state: &flat,
                terrain: None,
                chain: &chain,
                mu: 1.0,
                climbing: false,
            })
            .expect("export");
        let imported = import_str(&xml, Path::new("exported.xml"), &ImportSettings::default())
            .expect("import");
        let back =
            Pipeline::from_str(&imported.text, "exported.ron").expect("the imported model loads");
        let (m0, m1) = (
            original.mobility(&flat).expect("mobility"),
            back.mobility(&back.state(None, &[]).expect("state"))
                .expect("mobility"),
        );
        assert_eq!(m0.grubler.formula, m1.grubler.formula, "{name}");
        assert_eq!(
            (m0.rank.mobility, m0.rank.hyperstatism),
            (m1.rank.mobility, m1.rank.hyperstatism),
            "{name}"
        );
        // A slope: pitch and every contact angle at 10 degrees, in both models' own names.
        let slope = |p: &Pipeline| {
            let vars: Vec<String> = p
                .model()
                .state_variables()
                .iter()
                .map(|v| v.name.clone())
                .filter(|n| n == "pitch" || n.starts_with("delta_"))
                .collect();
            let values: Vec<(&str, f64)> = vars.iter().map(|n| (n.as_str(), 0.1745)).collect();
            p.state(None, &values).expect("slope state")
        };
        let (s0, s1) = (slope(&original), slope(&back));
        let (r0, r1) = (
            original.reduce(&s0).expect("reduce"),
            back.reduce(&s1).expect("reduce"),
        );
        assert_eq!((r0.rows(), r0.cols()), (r1.rows(), r1.cols()), "{name}");
        if name == "shrimp.ron" {
            // The Shrimp has no rolling resistance, which MJCF does not carry: the same optimum.
            let (o0, o1) = (
                original.optimize(&s0, &Chain::exact()).expect("optimize"),
                back.optimize(&s1, &Chain::exact()).expect("optimize"),
            );
            // Tolerance: the two models differ only by rounding of the exported numbers (1e-9 m).
            assert!(
                (o0.max_ratio - o1.max_ratio).abs() < 1e-7,
                "{name}: {} against {}",
                o0.max_ratio,
                o1.max_ratio
            );
            let mut t0: Vec<f64> = o0.torques.iter().map(|t| t.1).collect();
            let mut t1: Vec<f64> = o1.torques.iter().map(|t| t.1).collect();
            t0.sort_by(f64::total_cmp);
            t1.sort_by(f64::total_cmp);
            assert!(
                t0.iter().zip(&t1).all(|(a, b)| (a - b).abs() < 1e-7),
                "{name}: {t0:?} against {t1:?}"
            );
        }
    }
}

/// A joint's range goes out to MJCF as the joint's limits (shifted to the exported pose, whose
/// angles are MuJoCo's zero) and comes back in as the imported joint's range.
#[test]
fn a_joint_range_survives_the_round_trip_through_mjcf() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/rocker_bogie.ron");
    let text = std::fs::read_to_string(&path).expect("shipped model");
    let stopped = text.replace(
        r#"angle: "bogie_left")"#,
        r#"angle: "bogie_left", range: (-0.3, 0.4))"#,
    );
    assert_ne!(stopped, text);
    let original = Pipeline::from_str(&stopped, "stopped.ron").expect("the model loads");
    let state = original.state(None, &[]).expect("state");
    let chain = NamedChain::new("exact", Chain::exact());
    let xml = original
        .to_mjcf(&MjcfExport {
            state: &state,
            terrain: None,
            chain: &chain,
            mu: 1.0,
            climbing: false,
        })
        .expect("export");
    let line = xml
        .lines()
        .find(|l| l.contains(r#"name="bogie_left_pivot""#) && l.contains("<joint"))
        .expect("the bogie's joint");
    assert!(line.contains(r#"limited="true""#), "{line}");
    let imported =
        import_str(&xml, Path::new("exported.xml"), &ImportSettings::default()).expect("import");
    let joint = imported
        .model
        .joints
        .iter()
        .find(|j| j.name == "bogie_left_pivot")
        .expect("the bogie's joint comes back");
    let range = joint.range.as_ref().expect("with its range");
    let back = Pipeline::from_str(&imported.text, "back.ron").expect("the imported model loads");
    let j = back
        .model()
        .joints()
        .iter()
        .find(|j| j.name == "bogie_left_pivot")
        .expect("the bogie's joint");
    let (lo, hi) = j.range.expect("a range");
    // The same end stops, whichever sign the imported frame gives the angle.
    let mut ends = [lo.abs(), hi.abs()];
    ends.sort_by(f64::total_cmp);
    assert!(
        (ends[0] - 0.3).abs() < 1e-9 && (ends[1] - 0.4).abs() < 1e-9,
        "{range:?}"
    );
}
