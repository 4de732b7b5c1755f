//! `quasistatic import` from the command line: a kept public description (Curio's xacro, its
//! includes through `--package` given relative to the working directory, its loops in SDF
//! inside `<gazebo>`) becomes a model the other commands take as it is; bad input is a located
//! error.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{json, run};

fn root() -> std::path::PathBuf {
    std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).to_path_buf()
}

#[test]
fn a_public_xacro_imports_into_a_model_the_other_commands_take() {
    let dir = std::env::temp_dir().join(format!("qs-cli-import-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("curio.ron");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_quasistatic"))
        .current_dir(root())
        .args([
            "import",
            "models/zoo/sources/curio/curio_description/urdf/curio.urdf.xacro",
            "--package",
            "curio_description=models/zoo/sources/curio/curio_description",
            "-o",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let m = out.to_str().unwrap();
    let v = json(&["mobility", m, "--json"]);
    assert_eq!(v["rank"]["mobility"], 1, "{v}");
    assert_eq!(v["rank"]["hyperstatism"], 0, "{v}");
    let v = json(&[
        "place",
        m,
        "--terrain",
        "flat",
        "--chains",
        "exact",
        "--json",
    ]);
    assert_eq!(v["status"], "placed", "{v}");
    assert_eq!(v["strategies"]["exact"]["status"], "solved", "{v}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn malformed_xml_is_a_located_error() {
    let dir = std::env::temp_dir().join(format!("qs-cli-import-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.urdf");
    std::fs::write(&file, "<robot name=\"r\">\n  <link name=\"a\">\n</robot>\n").unwrap();
    let (code, _, stderr) = run(&["import", file.to_str().unwrap()]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stderr.contains("bad.urdf:"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}
