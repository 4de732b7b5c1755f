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

/// Runs `quasistatic import ARGS -o OUT` in `cwd` and checks that it succeeds; returns what
/// it printed.
fn import_in(cwd: &std::path::Path, args: &[&str], out: &std::path::Path) -> String {
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_quasistatic"))
        .current_dir(cwd)
        .arg("import")
        .args(args)
        .args(["-o", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    String::from_utf8_lossy(&status.stdout).into_owned()
}

#[test]
fn a_public_xacro_imports_into_a_model_the_other_commands_take() {
    let dir = std::env::temp_dir().join(format!("qs-cli-import-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("curio.ron");
    import_in(
        &root(),
        &[
            "models/zoo/sources/curio/curio_description/urdf/curio.urdf.xacro",
            "--package",
            "curio_description=models/zoo/sources/curio/curio_description",
        ],
        &out,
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

/// A file named without a directory, run from its own folder, finds its package from the
/// `package.xml` above it (the lookup started from an empty directory and found nothing).
#[test]
fn a_file_named_without_a_directory_finds_its_package_above_it() {
    let dir = std::env::temp_dir().join(format!("qs-cli-import-here-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("curio.ron");
    let here = root().join("models/zoo/sources/curio/curio_description/urdf");
    let printed = import_in(&here, &["curio.urdf.xacro"], &out);
    assert!(
        !printed.contains("left out"),
        "an include was left out: {printed}"
    );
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
