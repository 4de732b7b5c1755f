//! Terrain files as data: every shipped file in `models/terrain/` loads and gives a contact,
//! and malformed files and arguments give located errors with a hint, never a panic.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use miette::Diagnostic;
use quasistatic_terrain::{Terrain, TerrainError, Wheel};

fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/terrain")
}

/// A scratch directory for this test binary, removed by the caller.
fn scratch(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("quasistatic-terrain-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn every_shipped_terrain_loads_and_gives_a_contact() {
    let mut count = 0;
    for entry in std::fs::read_dir(models()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("ron") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.trim_start().starts_with("//"),
            "{}: a terrain file starts with a comment saying what it is",
            path.display()
        );
        let terrain =
            Terrain::load_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(terrain.name().is_some(), "{}", path.display());
        assert!(!terrain.to_string().is_empty());
        // The path works as a --terrain argument too.
        let again = Terrain::parse_arg(path.to_str().unwrap(), Path::new(".")).unwrap();
        assert_eq!(again, terrain);
        // A wheel resting on the ground somewhere inside the terrain.
        let b = terrain.bounds();
        let x = if b.x[0].is_finite() {
            0.5 * (b.x[0] + b.x[1])
        } else {
            0.2
        };
        let r = 0.1;
        let z = terrain.height(x, 0.0).unwrap() + 2.0 * r;
        let c = terrain
            .contact(&Wheel::new([x, 0.0, z], [0.0, 1.0, 0.0], r))
            .unwrap();
        assert!(
            c.gap > 0.0 && c.gap <= r + 1e-12,
            "{}: gap {}",
            path.display(),
            c.gap
        );
        count += 1;
    }
    assert!(count >= 8, "expected the shipped terrains, found {count}");
}

#[test]
fn shipped_terrains_are_what_their_names_say() {
    let load = |f: &str| Terrain::load_file(models().join(f)).unwrap();
    assert_eq!(
        load("step_10cm.ron").to_string(),
        "step of 0.1 m at x = 0.5 m"
    );
    let stairs = load("stairs.ron");
    assert!((stairs.height(1.3, 0.0).unwrap() - 0.36).abs() < 1e-12);
    let ramp = load("ramp_20deg.ron");
    let slope = ramp.height(1.0, 0.0).unwrap() - ramp.height(0.9, 0.0).unwrap();
    assert!((slope / 0.1 - 20f64.to_radians().tan()).abs() < 1e-12);
    let one_side = load("one_side_step.ron");
    assert_eq!(one_side.height(0.6, 0.5).unwrap(), 0.1);
    assert_eq!(one_side.height(0.6, -0.5).unwrap(), 0.0);
    let mound = load("mound.ron");
    let b = mound.bounds();
    assert_eq!((b.x, b.y), ([0.0, 4.0], [-1.0, 1.0]));
    assert!((b.z[1] - 0.1).abs() < 1e-12 && mound.height(2.0, 0.0).unwrap() == b.z[1]);
    let profile = load("profile.ron");
    assert_eq!(profile.height(0.8, 0.0).unwrap(), 0.05);
    assert_eq!(profile.height(2.2, 0.0).unwrap(), -0.05);
}

#[test]
fn unknown_kind_and_field_are_located_with_a_hint() {
    let text = "// test\nTerrain(\n    kind: Stpe(at: 1.0, height: 0.1),\n)";
    let e = Terrain::load_str(text, "bad.ron", Path::new(".")).unwrap_err();
    let l = e.location().unwrap();
    assert_eq!((l.file.as_str(), l.line, l.column), ("bad.ron", 3, 11));
    assert_eq!(e.to_string(), "bad.ron:3:11: unknown terrain kind `Stpe`");
    let help = e.help().unwrap().to_string();
    assert!(help.starts_with("did you mean `Step`?"), "{help}");
    assert!(e.labels().is_some_and(|mut l| l.next().is_some()));

    let text = "Terrain(kind: Ramp(at: 0, lenght: 1, rise: 0.1))";
    let e = Terrain::load_str(text, "bad.ron", Path::new(".")).unwrap_err();
    assert_eq!(e.location().map(|l| l.column), Some(27));
    assert!(
        e.help()
            .unwrap()
            .to_string()
            .contains("did you mean `length`?")
    );
}

#[test]
fn bad_values_are_errors_at_their_field() {
    let text = "Terrain(kind: Step(\n    at: 0.5,\n    height: NaN,\n))";
    let e = Terrain::load_str(text, "nan.ron", Path::new(".")).unwrap_err();
    assert_eq!(e.location().map(|l| (l.line, l.column)), Some((3, 5)));
    assert!(e.to_string().contains("`height` of the Step is NaN"), "{e}");
    let text = "Terrain(kind: Sine(at: 0, length: -1, amplitude: 0.1))";
    let e = Terrain::load_str(text, "neg.ron", Path::new(".")).unwrap_err();
    assert!(
        e.to_string()
            .contains("`length` of the Sine must be positive"),
        "{e}"
    );
}

#[test]
fn missing_and_malformed_csv_files_name_the_file_and_line() {
    let dir = scratch("csv");
    let missing = "Terrain(kind: Profile(file: \"nowhere.csv\"))";
    let e = Terrain::load_str(missing, "p.ron", &dir).unwrap_err();
    // Located at the terrain file's `file` field, naming the table.
    assert_eq!(
        e.location().map(|l| l.to_string()).as_deref(),
        Some("p.ron:1:23"),
        "{e}"
    );
    assert!(e.to_string().contains("nowhere.csv"), "{e}");

    std::fs::write(dir.join("ragged.csv"), "# map\n0,0,0\n0,1,0\n0,0\n").unwrap();
    let ragged = "Terrain(kind: HeightMap(file: \"ragged.csv\", spacing: [0.1, 0.1]))";
    let e = Terrain::load_str(ragged, "m.ron", &dir).unwrap_err();
    let l = e.location().unwrap();
    assert!(l.file.ends_with("ragged.csv") && l.line == 4, "{e}");
    assert!(
        e.to_string()
            .contains("row 3 has 2 values, the first row has 3"),
        "{e}"
    );

    std::fs::write(dir.join("back.csv"), "x,z\n0,0\n1,0\n0.5,0.1\n").unwrap();
    let e = Terrain::parse_arg("profile:back.csv", &dir).unwrap_err();
    assert_eq!(e.location().map(|l| l.line), Some(4));
    assert!(
        e.to_string()
            .contains("row 3 has x = 0.5, less than the x = 1"),
        "{e}"
    );

    std::fs::write(dir.join("ok.csv"), "0,0,0\n0,0.1,0\n").unwrap();
    let ok = Terrain::parse_arg("heightmap:ok.csv,dx=0.5,y0=-0.5", &dir).unwrap();
    assert_eq!(ok.bounds().x, [0.0, 1.0]);
    assert!((ok.height(0.5, 0.0).unwrap() - 0.1).abs() < 1e-15);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_shorthands_name_the_key_and_the_valid_ones() {
    let here = Path::new(".");
    let e = Terrain::parse_arg("stairs:at=0.6,rise=0.12,rnu=0.3,count=3", here).unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid terrain `stairs:at=0.6,rise=0.12,rnu=0.3,count=3`: unknown key `rnu` for a stairs"
    );
    let help = e.help().unwrap().to_string();
    assert!(
        help.contains("did you mean `run`?") && help.contains("at, rise, run, count, y_min, y_max")
    );
    let e = Terrain::parse_arg("bump:at=0", here).unwrap_err();
    assert!(
        e.help()
            .unwrap()
            .to_string()
            .contains("flat, step, ramp, sine, stairs, profile, heightmap")
    );
    let e = Terrain::parse_arg("heightmap:map.csv", here).unwrap_err();
    assert!(e.to_string().contains("a heightmap needs `dx`"), "{e}");
}

#[test]
fn off_terrain_heights_name_the_point_and_the_extent() {
    let mound = Terrain::load_file(models().join("mound.ron")).unwrap();
    let e = mound.height(4.5, 0.2).unwrap_err();
    assert_eq!(
        e.to_string(),
        "the point (x = 4.5 m, y = 0.2 m) is off the terrain, which is defined for x in [0, 4] m and y in [-1, 1] m"
    );
    assert!(e.help().is_some());
}

/// The excerpt an error carries, its span and its rendered message (help included).
fn excerpt_of(e: &TerrainError) -> (String, usize, String) {
    let (src, span) = match e {
        TerrainError::Syntax { src, span, .. } | TerrainError::Shorthand { src, span, .. } => {
            (src, span)
        }
        TerrainError::Invalid {
            src: Some(src),
            span: Some(span),
            ..
        } => (src, span),
        other => panic!("no excerpt: {other}"),
    };
    let help = e.help().map(|h| h.to_string()).unwrap_or_default();
    (src.inner().clone(), span.offset(), format!("{e}\n{help}"))
}

/// An error on a line of ten million characters (a terrain file, a profile CSV, a shorthand)
/// quotes a bounded excerpt with the offending token marked, and a bounded message: a model
/// error on such a line took 159 s and printed 20 MB.
#[test]
fn an_error_on_a_huge_line_quotes_a_bounded_excerpt() {
    let dir = scratch("huge");
    let filler = "0, ".repeat(3_400_000);
    let cases = [
        // A syntax error (a stray token) at the end of a huge inline profile.
        (
            "huge.ron",
            format!(
                "// a profile\nTerrain(name: \"p\", kind: Profile(points: [{}(1, 0)] oops))\n",
                "(0, 0), ".repeat(1_000_000)
            ),
            "oops",
        ),
        // A CSV row whose field is a huge non-number.
        (
            "huge.csv",
            format!("x,z\n0,0\n1,{}bad\n", "9".repeat(10_000_000)),
            "9999",
        ),
        // A CSV row with too many fields on a huge line.
        ("wide.csv", format!("x,z\n0,0\n1,{filler}2\n"), "1"),
    ];
    for (name, text, token) in cases {
        let path = dir.join(name);
        std::fs::write(&path, &text).unwrap();
        let arg = if name.ends_with(".csv") {
            format!("profile:{}", path.display())
        } else {
            path.display().to_string()
        };
        let e = Terrain::parse_arg(&arg, Path::new(".")).expect_err(name);
        assert!(e.location().is_some(), "{name}: located: {e}");
        let (excerpt, at, message) = excerpt_of(&e);
        assert!(
            excerpt.len() < 2_000,
            "{name}: {} bytes quoted",
            excerpt.len()
        );
        assert!(
            message.len() < 2_000,
            "{name}: {} bytes of message",
            message.len()
        );
        assert_eq!(
            excerpt.lines().count(),
            text.lines().count(),
            "{name}: line numbers kept"
        );
        assert!(
            excerpt[at..].starts_with(token),
            "{name}: the span marks `{token}`: {:?}",
            &excerpt[at.saturating_sub(20)..(at + 20).min(excerpt.len())]
        );
    }
    // A shorthand with a huge value.
    let arg = format!("step:at=0.5,height={}x", "1".repeat(10_000_000));
    let e = Terrain::parse_arg(&arg, Path::new(".")).expect_err("not a number");
    let (excerpt, at, message) = excerpt_of(&e);
    assert!(excerpt.len() < 2_000, "{} bytes quoted", excerpt.len());
    assert!(message.len() < 2_000, "{} bytes of message", message.len());
    assert!(excerpt[at..].starts_with("111"), "the span marks the value");
    let _ = std::fs::remove_dir_all(&dir);
}

/// RON syntax errors that the parser's message does not explain carry a hint: a decimal
/// number where a whole one is expected (RON stops at the point with "expected comma") and an
/// unclosed comment.
#[test]
fn syntax_errors_of_a_decimal_count_and_an_unclosed_comment_say_how_to_fix_them() {
    use miette::Diagnostic;
    for (text, hint) in [
        (
            "Terrain(kind: Stairs(at: 0.5, rise: 0.1, run: 0.3, count: 2.5))",
            "whole number",
        ),
        ("Terrain(kind: Flat() /* forgot to close", "*/"),
    ] {
        let e = Terrain::load_str(text, "t.ron", Path::new(".")).unwrap_err();
        let help = e.help().map(|h| h.to_string()).unwrap_or_default();
        assert!(help.contains(hint), "{text}: {e} (help: {help})");
    }
}
