//! Each format feature on a small hand-written description (a `<mimic>` differential, a xacro
//! macro with block parameters and an include through a package, an SDF loop in `<gazebo>`, an
//! MJCF `equality connect`), and the located errors of bad input.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic_import::{ImportError, ImportSettings, Imported, import_file, import_str};
use std::path::{Path, PathBuf};

fn import(text: &str, name: &str) -> Result<Imported, ImportError> {
    import_str(text, Path::new(name), &ImportSettings::default())
}

fn mobility(i: &Imported) -> (usize, usize, Option<i64>) {
    let m = i
        .diagnosis
        .mobility
        .as_ref()
        .expect("the imported model is analysed");
    (m.mobility, m.hyperstatism, m.suspension_freedoms)
}

/// A cylinder wheel link and its continuous joint on `parent` at `xyz`.
fn wheel(name: &str, parent: &str, xyz: &str) -> String {
    format!(
        r#"<link name="{name}"><inertial><mass value="1"/></inertial><collision><origin rpy="1.5707963 0 0"/><geometry><cylinder radius="0.1" length="0.05"/></geometry></collision></link>
<joint name="{name}_axle" type="continuous"><parent link="{parent}"/><child link="{name}"/><origin xyz="{xyz}"/><axis xyz="0 1 0"/><limit effort="4" velocity="1"/></joint>"#
    )
}

/// A rocker-bogie as URDF, its two rockers free; `extra` goes into the right rocker's joint.
fn rocker_bogie(extra: &str) -> String {
    let mut s = String::from(
        r#"<robot name="rb"><link name="body"><inertial><origin xyz="0 0 0.4"/><mass value="10"/></inertial></link>"#,
    );
    for (side, y) in [("left", 0.3), ("right", -0.3)] {
        let mimic = if side == "right" { extra } else { "" };
        s.push_str(&format!(
            r#"<link name="rocker_{side}"><inertial><origin xyz="0.1 {y} 0.25"/><mass value="1"/></inertial></link>
<joint name="rocker_{side}_pivot" type="revolute"><parent link="body"/><child link="rocker_{side}"/><origin xyz="0 {y} 0.3"/><axis xyz="0 1 0"/><limit lower="-0.5" upper="0.5" effort="0" velocity="0"/>{mimic}</joint>
<link name="bogie_{side}"><inertial><origin xyz="-0.2 {y} 0.15"/><mass value="0.5"/></inertial></link>
<joint name="bogie_{side}_pivot" type="revolute"><parent link="rocker_{side}"/><child link="bogie_{side}"/><origin xyz="-0.2 {y} 0.2"/><axis xyz="0 1 0"/><limit lower="-0.5" upper="0.5" effort="0" velocity="0"/></joint>"#
        ));
        s.push_str(&wheel(
            &format!("wheel_{side}_front"),
            &format!("rocker_{side}"),
            &format!("0.4 {y} 0.1"),
        ));
        s.push_str(&wheel(
            &format!("wheel_{side}_middle"),
            &format!("bogie_{side}"),
            &format!("0 {y} 0.1"),
        ));
        s.push_str(&wheel(
            &format!("wheel_{side}_rear"),
            &format!("bogie_{side}"),
            &format!("-0.4 {y} 0.1"),
        ));
    }
    s.push_str("</robot>");
    s
}

#[test]
fn an_open_differential_is_named_and_a_mimic_closes_it() {
    let open = import(&rocker_bogie(""), "open.urdf").expect("imports");
    assert_eq!(
        mobility(&open).0,
        2,
        "two free rockers: the body pitches freely"
    );
    assert!(
        open.diagnosis
            .findings
            .iter()
            .any(|f| f.message.contains("under-constrained"))
    );
    let closed = import(
        &rocker_bogie(r#"<mimic joint="rocker_left_pivot" multiplier="-1"/>"#),
        "mimic.urdf",
    )
    .expect("imports");
    assert_eq!(
        mobility(&closed),
        (1, 0, Some(3)),
        "{}",
        closed.diagnosis.to_text()
    );
    assert!(closed.text.contains("differential_rocker_left_pivot"));
    // Every wheel is driven with the file's effort limit.
    assert_eq!(
        closed
            .diagnosis
            .wheels
            .iter()
            .filter(|w| w.motor.is_some())
            .count(),
        6
    );
    assert!(closed.text.contains("\"max_trq\": 4.0"));
}

#[test]
fn passive_and_lock_globs_override_the_file() {
    let settings = ImportSettings {
        lock: vec!["bogie_*".into()],
        ..ImportSettings::default()
    };
    let i = import_str(&rocker_bogie(""), Path::new("lock.urdf"), &settings).expect("imports");
    let locked: Vec<_> = i
        .diagnosis
        .joints
        .iter()
        .filter(|j| j.role == quasistatic_import::JointRole::Locked)
        .map(|j| j.name.as_str())
        .collect();
    assert_eq!(locked, ["bogie_left_pivot", "bogie_right_pivot"]);
    let bad = ImportSettings {
        passive: vec!["nothing_*".into()],
        ..ImportSettings::default()
    };
    let e = import_str(&rocker_bogie(""), Path::new("bad.urdf"), &bad)
        .expect_err("a glob matching nothing is refused");
    assert!(e.to_string().contains("matches no joint"), "{e}");
}

#[test]
fn xacro_macros_blocks_math_conditions_and_packages_expand() {
    let dir = std::env::temp_dir().join(format!("qs_import_xacro_{}", std::process::id()));
    let pkg = dir.join("my_pkg");
    std::fs::create_dir_all(pkg.join("urdf")).expect("temp dir");
    std::fs::write(
        pkg.join("urdf/wheel.xacro"),
        r#"<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="wheel" params="name parent x y:=0 *origin_block **extra">
    <link name="${name}"><inertial><mass value="${mass_wheel}"/></inertial>
      <collision><xacro:insert_block name="origin_block"/><geometry><cylinder radius="${radius}" length="0.05"/></geometry></collision></link>
    <joint name="${name}_axle" type="continuous"><parent link="${parent}"/><child link="${name}"/>
      <origin xyz="${x} ${y} ${radius}"/><axis xyz="0 1 0"/><xacro:insert_block name="extra"/></joint>
  </xacro:macro>
</robot>"#,
    )
    .expect("write");
    let main = dir.join("rover.urdf.xacro");
    std::fs::write(
        &main,
        r#"<?xml version="1.0"?>
<robot name="cart" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="track" default="0.4"/>
  <xacro:property name="radius" value="0.1"/>
  <xacro:property name="mass_wheel" value="${2 * 0.25}"/>
  <xacro:include filename="$(find my_pkg)/urdf/wheel.xacro"/>
  <link name="body"><inertial><origin xyz="0 0 0.3"/><mass value="${10 if radius > 0.05 else 1}"/></inertial></link>
  <xacro:if value="${radius > 0.05}">
    <xacro:wheel name="wl" parent="body" x="0" y="${$(arg track) / 2}">
      <origin rpy="${pi/2} 0 0"/>
      <wrapper><limit effort="${3 * 2}" velocity="1"/></wrapper>
    </xacro:wheel>
  </xacro:if>
  <xacro:unless value="false">
    <xacro:wheel name="wr" parent="body" x="0" y="${-$(arg track) / 2}"><origin rpy="${pi/2} 0 0"/><wrapper/></xacro:wheel>
  </xacro:unless>
  <xacro:wheel name="wf" parent="body" x="${0.5}"><origin rpy="${math.pi/2} 0 0"/><wrapper/></xacro:wheel>
</robot>"#,
    )
    .expect("write");
    let mut settings = ImportSettings::default();
    settings.xacro.packages.insert("my_pkg".into(), pkg.clone());
    settings.xacro.args.insert("track".into(), "0.6".into());
    let i = import_file(&main, &settings).expect("imports");
    assert_eq!(i.diagnosis.wheels.len(), 3, "{}", i.diagnosis.to_text());
    assert!(
        i.text.contains("\"max_trq\"") || i.text.contains("6.0"),
        "the block's effort reaches the joint"
    );
    assert!(
        i.text.contains("0.3, 0.1]") || i.text.contains("0.3,"),
        "--arg track=0.6 sets y = 0.3: {}",
        i.text
    );
    // Without the package map the include cannot be found: it is left out with the calls of
    // its macros, and the mechanism left (a body without wheels) is refused with a hint that
    // names the package.
    let e = import_file(&main, &ImportSettings::default()).expect_err("no wheels left");
    let hint = format!("{e:?}");
    assert!(
        hint.contains("`my_pkg`") && hint.contains("--package"),
        "{hint}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// An include of a package that is not there (a sensor's description) is left out with the
/// calls of the macros it would define, each named with its line in the diagnosis; the
/// mechanism imports. A file that is missing is still an error, and so is a macro that no
/// file defines when nothing was left out.
#[test]
fn an_include_of_a_missing_package_is_left_out_and_named() {
    let xacro = |extra: &str| {
        rocker_bogie("")
            .replace(
                "<robot name=",
                r#"<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="#,
            )
            .replace("</robot>", &format!("\n{extra}\n</robot>"))
    };
    let rover = xacro(
        r#"<xacro:include filename="$(find velodyne_description)/urdf/VLP-16.urdf.xacro"/>
  <xacro:VLP-16 parent="body" name="velodyne"><origin xyz="0 0 0.5"/></xacro:VLP-16>"#,
    );
    let settings = ImportSettings {
        format: Some(quasistatic_import::Format::Xacro),
        ..Default::default()
    };
    let i =
        quasistatic_import::import_str(&rover, std::path::Path::new("rover.urdf.xacro"), &settings)
            .expect("imports without the sensor");
    let text = i.diagnosis.to_text();
    assert!(
        text.contains("velodyne_description") && text.contains("xacro:VLP-16"),
        "{text}"
    );
    assert!(
        i.diagnosis
            .unsupported
            .iter()
            .filter(|u| u.place.line > 1)
            .count()
            >= 2,
        "{:?}",
        i.diagnosis.unsupported
    );
    assert_eq!(i.diagnosis.wheels.len(), 6, "{text}");
    // A missing file (no package involved) and an undefined macro stay errors.
    let missing = xacro(r#"<xacro:include filename="no_such_file.xacro"/>"#);
    let e = quasistatic_import::import_str(
        &missing,
        std::path::Path::new("rover.urdf.xacro"),
        &settings,
    )
    .expect_err("a missing file");
    assert!(e.to_string().contains("no_such_file.xacro"), "{e}");
    let undefined = xacro(r#"<xacro:VLP-16 parent="body"/>"#);
    let e = quasistatic_import::import_str(
        &undefined,
        std::path::Path::new("rover.urdf.xacro"),
        &settings,
    )
    .expect_err("an undefined macro");
    assert!(e.to_string().contains("VLP-16"), "{e}");
}

#[test]
fn an_sdf_loop_in_gazebo_closes_the_differential() {
    // The rocker-bogie with a bar on the body and two rods in SDF, as a Gazebo extension.
    let mut text = rocker_bogie("");
    let gazebo = r#"<link name="bar"><inertial><origin xyz="-0.15 0 0.42"/><mass value="0.1"/></inertial></link>
<joint name="bar_pivot" type="revolute"><parent link="body"/><child link="bar"/><origin xyz="-0.15 0 0.42"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="0" velocity="0"/></joint>
<gazebo>
  <link name="rod_left"><pose>-0.05 0.25 0.43 0 0 0</pose><inertial><mass>0.01</mass></inertial></link>
  <joint name="rod_left_bar" type="ball"><pose>-0.1 0 -0.01 0 0 0</pose><parent>bar</parent><child>rod_left</child></joint>
  <joint name="rod_left_arm" type="ball"><pose>0.05 0 0.01 0 0 0</pose><parent>rocker_left</parent><child>rod_left</child></joint>
  <link name="rod_right"><pose>-0.05 -0.25 0.43 0 0 0</pose><inertial><mass>0.01</mass></inertial></link>
  <joint name="rod_right_bar" type="ball"><pose>-0.1 0 -0.01 0 0 0</pose><parent>bar</parent><child>rod_right</child></joint>
  <joint name="rod_right_arm" type="ball"><pose>0.05 0 0.01 0 0 0</pose><parent>rocker_right</parent><child>rod_right</child></joint>
</gazebo></robot>"#;
    text = text.replace("</robot>", gazebo);
    let i = import(&text, "sdf_loop.urdf").expect("imports");
    assert_eq!(mobility(&i), (1, 0, Some(3)), "{}", i.diagnosis.to_text());
    assert!(
        i.diagnosis
            .joints
            .iter()
            .any(|j| j.closes_loop && j.name == "rod_left_arm")
    );
    assert!(
        i.diagnosis
            .findings
            .iter()
            .any(|f| f.message.contains("spin idly"))
    );
}

#[test]
fn a_standalone_sdf_model_with_nested_links_reads() {
    let sdf = r#"<sdf version="1.7"><model name="cart">
  <link name="body"><pose>0 0 0.3 0 0 0</pose><inertial><mass>10</mass></inertial></link>
  <model name="axle"><link name="wl"><pose>0 0.2 0.1 1.5707963 0 0</pose><inertial><mass>1</mass></inertial><collision name="c"><geometry><cylinder><radius>0.1</radius><length>0.05</length></cylinder></geometry></collision></link></model>
  <link name="wr"><pose>0 -0.2 0.1 1.5707963 0 0</pose><inertial><mass>1</mass></inertial><collision name="c"><geometry><cylinder><radius>0.1</radius><length>0.05</length></cylinder></geometry></collision></link>
  <link name="caster"><pose>0.5 0 0.05 0 0 0</pose><collision name="c"><geometry><sphere><radius>0.05</radius></sphere></geometry></collision></link>
  <joint name="jl" type="revolute"><parent>body</parent><child>axle::wl</child><axis><xyz>0 0 1</xyz></axis></joint>
  <joint name="jr" type="revolute"><parent>body</parent><child>wr</child><axis><xyz>0 0 1</xyz><limit><effort>2</effort></limit></axis></joint>
  <joint name="jc" type="revolute"><parent>body</parent><child>caster</child><axis><xyz>0 1 0</xyz></axis></joint>
  <sensor name="cam" type="camera"/>
</model></sdf>"#;
    let i = import(sdf, "cart.sdf").expect("imports");
    assert_eq!(i.diagnosis.wheels.len(), 3, "{}", i.diagnosis.to_text());
    assert!(
        i.diagnosis
            .unsupported
            .iter()
            .any(|u| u.element == "<sensor>" && u.place.line == 9)
    );
}

#[test]
fn an_mjcf_equality_connect_closes_a_loop() {
    // A four-bar fork on a cart, closed by `connect`, with actuated wheels.
    let mjcf = r#"<mujoco model="fork"><compiler angle="radian"/>
  <worldbody><body name="body" pos="0 0 0.3"><freejoint/><inertial pos="0 0 0" mass="10" diaginertia="1 1 1"/>
    <body name="wl" pos="-0.3 0.2 -0.2"><joint name="al" type="hinge" axis="0 1 0"/><geom type="cylinder" size="0.1 0.02" zaxis="0 1 0" mass="1"/></body>
    <body name="wr" pos="-0.3 -0.2 -0.2"><joint name="ar" type="hinge" axis="0 1 0"/><geom type="cylinder" size="0.1 0.02" zaxis="0 1 0" mass="1"/></body>
    <body name="upper" pos="0.1 0 0"><joint name="pu" type="hinge" axis="0 1 0"/><geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.01" mass="0.1"/><site name="su" pos="0.2 0 0"/></body>
    <body name="lower" pos="0.1 0 -0.1"><joint name="pl" type="hinge" axis="0 1 0"/><geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.01" mass="0.1"/>
      <body name="fork" pos="0.2 0 0"><joint name="pf" type="hinge" axis="0 1 0"/><site name="sf" pos="0 0 0.1"/>
        <body name="wf" pos="0.1 0 -0.1"><joint name="af" type="hinge" axis="0 1 0"/><geom type="sphere" size="0.1" mass="1"/></body></body></body>
  </body></worldbody>
  <equality><connect name="close" site1="su" site2="sf"/></equality>
  <actuator><motor joint="al" ctrlrange="-2 2"/><motor joint="ar" ctrlrange="-2 2"/><motor joint="af" ctrlrange="-2 2"/></actuator>
  <sensor><jointpos joint="pu"/></sensor>
</mujoco>"#;
    let i = import(mjcf, "fork.xml").expect("imports");
    assert!(
        i.diagnosis
            .joints
            .iter()
            .any(|j| j.name == "close" && j.closes_loop),
        "{}",
        i.diagnosis.to_text()
    );
    assert_eq!(i.diagnosis.wheels.len(), 3);
    // Three parallel pins and a ball: the four-bar moves, but one constraint is redundant (the
    // spin about the line through the ball), which the relax suggestion frees.
    assert_eq!(mobility(&i).1, 1, "{}", i.diagnosis.to_text());
    assert!(
        !i.diagnosis
            .mobility
            .as_ref()
            .map(|m| m.relax.clone())
            .unwrap_or_default()
            .is_empty()
    );
    assert!(
        i.diagnosis
            .unsupported
            .iter()
            .any(|u| u.element == "<sensor>")
    );
}

#[test]
fn malformed_xml_names_its_line_and_column() {
    let e = import(
        "<robot name=\"r\">\n  <link name=\"a\">\n</robot>",
        "bad.urdf",
    )
    .expect_err("malformed");
    let place = e.place().expect("located");
    assert_eq!((place.file.as_str(), place.line), ("bad.urdf", 3), "{e}");
    assert!(e.hint().is_some_and(|h| !h.is_empty()));
}

#[test]
fn an_unknown_joint_type_is_named() {
    let text = rocker_bogie("").replace(
        r#"name="bogie_left_pivot" type="revolute""#,
        r#"name="bogie_left_pivot" type="hinge""#,
    );
    let e = import(&text, "type.urdf").expect_err("unknown type");
    assert!(
        e.to_string().contains("unknown type `hinge`")
            && e.to_string().contains("bogie_left_pivot"),
        "{e}"
    );
    assert!(e.place().is_some_and(|p| p.line > 0));
}

#[test]
fn a_missing_link_reference_is_named() {
    let text = rocker_bogie("").replace(
        r#"<child link="bogie_left"/>"#,
        r#"<child link="bogie_lft"/>"#,
    );
    let e = import(&text, "link.urdf").expect_err("missing link");
    assert!(
        e.to_string()
            .contains("names link `bogie_lft`, which is not defined"),
        "{e}"
    );
    assert!(e.place().is_some());
}

#[test]
fn bad_files_are_errors_not_panics() {
    for (text, name) in [
        ("", "empty.urdf"),
        ("<robot/>", "none.urdf"),
        ("<mujoco/>", "m.xml"),
        ("<sdf/>", "s.sdf"),
        ("plain text", "t.txt"),
    ] {
        assert!(import(text, name).is_err(), "{name}");
    }
    let missing = PathBuf::from("/nonexistent/rover.urdf");
    assert!(matches!(
        import_file(&missing, &ImportSettings::default()),
        Err(ImportError::Io { .. })
    ));
}

/// A description exported the way SolidWorks' exporter writes one: the rocker pivots fixed with
/// a zero axis, the right side mirrored (its wheels spin about -y). A zero axis on a fixed
/// joint is accepted; `--passive` frees such a pivot about the spin axis of the wheels it
/// carries; and `--differential` couples the two rockers to turn opposite ways in the world,
/// whatever the signs of their axes: the rocker-bogie's mobility (one with every wheel down,
/// hyperstatism 0, three suspension freedoms), and the model loads.
#[test]
fn fixed_rockers_with_zero_axes_and_a_mirrored_side_import_as_a_differential() {
    let text = rocker_bogie("")
        .replace(
            r#"type="revolute"><parent link="body"/><child link="rocker_left"/><origin xyz="0 0.3 0.3"/><axis xyz="0 1 0"/>"#,
            r#"type="fixed"><parent link="body"/><child link="rocker_left"/><origin xyz="0 0.3 0.3"/><axis xyz="0 0 0"/>"#,
        )
        .replace(
            r#"type="revolute"><parent link="body"/><child link="rocker_right"/><origin xyz="0 -0.3 0.3"/><axis xyz="0 1 0"/>"#,
            r#"type="fixed"><parent link="body"/><child link="rocker_right"/><origin xyz="0 -0.3 0.3"/><axis xyz="0 0 0"/>"#,
        );
    // The right wheels turn about -y, as a mirrored export writes them.
    let mut mirrored = String::new();
    for (k, part) in text.split("<joint ").enumerate() {
        if k > 0 {
            mirrored.push_str("<joint ");
        }
        if part.starts_with(r#"name="wheel_right"#) {
            mirrored.push_str(&part.replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 -1 0"/>"#));
        } else {
            mirrored.push_str(part);
        }
    }
    assert!(
        mirrored.contains(r#"<axis xyz="0 -1 0"/>"#) && mirrored.contains(r#"<axis xyz="0 0 0"/>"#)
    );
    // As written: the fixed rockers leave the bogies only, and the file imports.
    let rigid =
        import(&mirrored, "exported.urdf").expect("a zero axis on a fixed joint is accepted");
    assert_eq!(mobility(&rigid).2, Some(2), "{}", rigid.diagnosis.to_text());
    let settings = ImportSettings {
        passive: vec!["rocker_*_pivot".into()],
        differential: vec![("rocker_left_pivot".into(), "rocker_right_pivot".into())],
        ..Default::default()
    };
    let i = import_str(&mirrored, Path::new("exported.urdf"), &settings).expect("imports");
    let text = i.diagnosis.to_text();
    assert!(text.contains("spin axis"), "{text}");
    let (mobility_down, hyperstatism, suspension) = mobility(&i);
    assert_eq!(
        (mobility_down, hyperstatism, suspension),
        (1, 0, Some(3)),
        "{text}"
    );
    quasistatic_model::load_str(&i.text, "exported.ron").expect("loads");
}

/// A `<mimic>` between two joints the import holds (locked) becomes the coupling it stands
/// for: the follower is held at the multiplier times the leader's angle, without an angle of
/// its own.
#[test]
fn a_mimic_between_held_joints_holds_the_follower_at_the_leaders_angle() {
    let text = rocker_bogie(r#"<mimic joint="rocker_left_pivot" multiplier="-1"/>"#);
    let settings = ImportSettings {
        lock: vec!["rocker_*_pivot".into()],
        ..Default::default()
    };
    let i = import_str(&text, Path::new("held.urdf"), &settings).expect("imports");
    assert!(
        i.text.contains(r#"angle: "-1.0 * q_rocker_left_pivot""#),
        "{}",
        i.text
    );
    let model = quasistatic_model::load_str(&i.text, "held.ron").expect("loads");
    let names: Vec<&str> = model
        .state_variables()
        .iter()
        .map(|v| v.name.as_str())
        .collect();
    assert!(names.contains(&"q_rocker_left_pivot"), "{names:?}");
    assert!(!names.contains(&"q_rocker_right_pivot"), "{names:?}");
    assert!(
        i.diagnosis.to_text().contains("both held"),
        "{}",
        i.diagnosis.to_text()
    );
}
