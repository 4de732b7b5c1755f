//! A bounded, deterministic campaign over the command line's upper surfaces, next to the
//! library's terrain campaign (`tests/terrain_campaign.rs`): argument ranges (stations,
//! spacings, heights, headings, friction coefficients, resolutions, parameter ranges drawn
//! from sensible and hostile values) and output targets (devices, FIFOs, directories,
//! symbolic links, missing directories, `-`, existing files, two outputs with one name).
//!
//! Every run must end within its time limit with a documented exit status (0, 1, 2, 3 or 4),
//! never a panic, with a bounded message on failure and valid JSON on success; an output
//! target that is not a regular file is left as it was, a failed run writes no file at all,
//! and no temporary file is ever left behind.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::entries;

use quasistatic_testkit::Rng;
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Runs of the argument campaign (`CLI_CAMPAIGN_CASES` overrides it, for a longer local run).
const ARGUMENT_CASES: usize = 90;

/// The campaign's seed.
const SEED: u64 = 0xc11_ca3b;

/// The longest a run may take before it counts as a hang.
const TIME_LIMIT: Duration = Duration::from_secs(60);

/// The longest message a failing run may print on standard error, in bytes.
const MAX_MESSAGE: usize = 8_000;

fn model(name: &str) -> String {
    format!("{}/../../models/{name}.ron", env!("CARGO_MANIFEST_DIR"))
}

/// How a run ended.
struct Ran {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

/// Runs the binary with a time limit (a run past it is killed and reported as a hang).
fn run(args: &[String]) -> Result<Ran, String> {
    // One directory per run: the tests of this file run in parallel.
    static RUNS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("qs-cli-campaign-io-{}-{n}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (out, err) = (dir.join("stdout"), dir.join("stderr"));
    let mut child = Command::new(env!("CARGO_BIN_EXE_quasistatic"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .spawn()
        .map_err(|e| format!("cannot start: {e}"))?;
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > TIME_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("still running after {} s", TIME_LIMIT.as_secs()));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let read =
        |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap_or_default()).into_owned();
    let ran = Ran {
        code: status.code(),
        stdout: read(&out),
        stderr: read(&err),
    };
    let _ = std::fs::remove_dir_all(&dir);
    Ok(ran)
}

/// What is wrong with a run's ending, if anything: a hang, a signal, an undocumented status, a
/// panic, a message that is empty or unbounded, JSON that does not parse.
fn ending_defects(ran: &Result<Ran, String>, json: bool) -> Vec<String> {
    let ran = match ran {
        Ok(ran) => ran,
        Err(hang) => return vec![hang.clone()],
    };
    let mut defects = Vec::new();
    match ran.code {
        Some(0 | 3 | 4)
            if json && serde_json::from_str::<serde_json::Value>(&ran.stdout).is_err() =>
        {
            defects.push(format!("exit {:?} without valid JSON", ran.code))
        }
        Some(0..=4) => {}
        other => defects.push(format!("exit status {other:?}")),
    }
    if ran.stderr.contains("panicked") || ran.stderr.contains("RUST_BACKTRACE") {
        defects.push(format!("panic: {}", first_line(&ran.stderr)));
    }
    if matches!(ran.code, Some(1 | 2)) && ran.stderr.trim().is_empty() {
        defects.push("failed without a message".into());
    }
    if ran.stderr.len() > MAX_MESSAGE {
        defects.push(format!("{} bytes on standard error", ran.stderr.len()));
    }
    defects
}

fn first_line(s: &str) -> String {
    s.lines()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("")
        .chars()
        .take(200)
        .collect()
}

/// A number for an argument: mostly sensible, sometimes hostile.
fn number(rng: &mut Rng, lo: f64, hi: f64) -> String {
    const HOSTILE: [&str; 14] = [
        "0", "-0.01", "1e-12", "1e-300", "1e9", "1e300", "-1e300", "NaN", "inf", "-inf", "abc", "",
        "0x10", "1e400",
    ];
    if rng.unit() < 0.7 {
        format!("{}", (rng.uniform(lo, hi) * 1e3).round() / 1e3)
    } else {
        HOSTILE[rng.index(HOSTILE.len())].to_string()
    }
}

/// One command line of the argument campaign, and whether it asks for JSON.
fn arguments(rng: &mut Rng) -> Vec<String> {
    let rover = ["three_wheels", "rocker_bogie"][rng.index(2)];
    let s = |v: &str| v.to_string();
    let mut args = match rng.index(7) {
        0 => vec![
            s("traverse"),
            model(rover),
            s("--terrain"),
            s("step:at=0.4,height=0.05"),
            s("--from"),
            number(rng, -0.5, 0.5),
            s("--to"),
            number(rng, 0.0, 1.0),
            s("--step"),
            number(rng, 0.02, 0.3),
        ],
        1 => vec![
            s("place"),
            model(rover),
            s("--terrain"),
            s("ramp:at=0.2,length=1,rise=0.2"),
            s("--at"),
            number(rng, -0.5, 1.5),
            s("--y"),
            number(rng, -0.2, 0.2),
            s("--heading"),
            number(rng, -0.5, 0.5),
        ],
        2 => vec![
            s("climb"),
            model("three_wheels"),
            s("--heights"),
            format!("{}r:{}r:1r", number(rng, 0.5, 1.0), number(rng, 1.0, 2.0)),
            s("--mu"),
            number(rng, 0.3, 1.0),
            s("--spacing"),
            number(rng, 0.005, 0.05),
        ],
        3 => vec![s("grade"), model(rover), s("--mu"), number(rng, 0.1, 1.5)],
        4 => vec![
            s("sweep"),
            model("three_wheels"),
            s("--param"),
            format!(
                "r={}:{}:{}",
                number(rng, 0.05, 0.1),
                number(rng, 0.1, 0.2),
                number(rng, 0.02, 0.1)
            ),
            s("--metric"),
            s("gradeability"),
            s("--mu"),
            s("0.8"),
        ],
        5 => vec![
            s("compare"),
            model("three_wheels"),
            model("rocker_bogie"),
            s("--terrain"),
            s("flat"),
            s("--from"),
            number(rng, -0.2, 0.2),
            s("--to"),
            number(rng, 0.2, 0.6),
            s("--step"),
            number(rng, 0.05, 0.3),
        ],
        _ => vec![
            s("optimize"),
            model(rover),
            s("--param"),
            format!("max_trq={}", number(rng, 0.5, 5.0)),
        ],
    };
    if matches!(args[0].as_str(), "traverse" | "place" | "climb") {
        args.extend(["--chains".into(), "exact".into()]);
    }
    args.push("--json".into());
    args
}

#[test]
fn hostile_argument_values_end_with_a_documented_status_and_a_bounded_message() {
    let cases: usize = std::env::var("CLI_CAMPAIGN_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(ARGUMENT_CASES);
    let mut rng = Rng::mixed(SEED);
    let (mut succeeded, mut failures) = (0, Vec::new());
    for _ in 0..cases {
        let args = arguments(&mut rng);
        let ran = run(&args);
        if ran.as_ref().is_ok_and(|r| r.code == Some(0)) {
            succeeded += 1;
        }
        failures.extend(
            ending_defects(&ran, true)
                .into_iter()
                .map(|d| format!("{}: {d}", args.join(" "))),
        );
    }
    assert!(
        failures.is_empty(),
        "{} defects:\n{}",
        failures.len(),
        failures.join("\n")
    );
    // The campaign must reach the computations, not only the argument checks.
    assert!(
        succeeded >= cases / 4,
        "only {succeeded} of {cases} runs succeeded"
    );
}

// ---------------------------------------------------------------------------------------------
// Output targets.

/// A directory of its own for the output campaign, removed at the end.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// What a target is before a run, to compare after it.
#[derive(Debug, PartialEq)]
enum Kind {
    Missing,
    File(Vec<u8>),
    Dir,
    Link(PathBuf),
    Fifo,
    CharDevice,
}

fn kind(path: &Path) -> Kind {
    match std::fs::symlink_metadata(path) {
        Err(_) => Kind::Missing,
        Ok(m) if m.file_type().is_symlink() => Kind::Link(std::fs::read_link(path).unwrap()),
        Ok(m) if m.is_dir() => Kind::Dir,
        Ok(m) if m.file_type().is_fifo() => Kind::Fifo,
        Ok(m) if m.file_type().is_char_device() => Kind::CharDevice,
        Ok(_) => Kind::File(std::fs::read(path).unwrap()),
    }
}

/// The commands that write files, with `target` as a file name and, with `prefixes`, as a
/// prefix too (`--plot`, `--output`: a device's prefix would write beside the device, in
/// `/dev`).
fn output_commands(target: &str, prefixes: bool) -> Vec<Vec<String>> {
    let s = |v: &str| v.to_string();
    let traverse = |option: &str| {
        vec![
            s("traverse"),
            model("three_wheels"),
            s("--terrain"),
            s("step:at=0.3,height=0.04"),
            s("--from"),
            s("0"),
            s("--to"),
            s("0.4"),
            s("--step"),
            s("0.2"),
            s("--chains"),
            s("exact"),
            s(option),
            s(target),
        ]
    };
    let mut commands = vec![
        traverse("--csv"),
        traverse("--animate"),
        vec![
            s("climb"),
            model("three_wheels"),
            s("--heights"),
            s("1r:1r:1r"),
            s("--mu"),
            s("0.8"),
            s("--csv"),
            s(target),
        ],
    ];
    if prefixes {
        commands.push(traverse("--plot"));
        commands.push(vec![
            s("space"),
            model("three_wheels"),
            s("--resolution"),
            s("5"),
            s("--output"),
            s(target),
        ]);
    }
    commands
}

/// Makes an output target of one kind in a directory and returns its path.
type MakeTarget = Box<dyn Fn(&Path) -> PathBuf>;

/// Every output option against every kind of target, with and without `--force`: a target
/// that is not a regular file (a device, a FIFO, a directory, a symbolic link) is refused and
/// left as it was; an existing file is kept without `--force`; a failed run writes nothing;
/// no temporary is left behind; nothing hangs on a FIFO.
#[test]
fn outputs_go_only_to_regular_files_and_failed_runs_write_nothing() {
    let dir = std::env::temp_dir().join(format!("qs-cli-campaign-out-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scratch = Scratch(dir.clone());
    let mut failures = Vec::new();
    let targets: Vec<(&str, MakeTarget)> = vec![
        ("/dev/full", Box::new(|_| PathBuf::from("/dev/full"))),
        ("/dev/null", Box::new(|_| PathBuf::from("/dev/null"))),
        (
            "a directory",
            Box::new(|d| {
                let p = d.join("dir");
                std::fs::create_dir_all(&p).unwrap();
                p
            }),
        ),
        (
            "a FIFO",
            Box::new(|d| {
                let p = d.join("fifo");
                let _ = Command::new("mkfifo").arg(&p).status();
                p
            }),
        ),
        (
            "a symbolic link",
            Box::new(|d| {
                let target = d.join("kept.txt");
                std::fs::write(&target, "kept").unwrap();
                let p = d.join("link");
                let _ = std::os::unix::fs::symlink(&target, &p);
                p
            }),
        ),
        (
            "a missing directory",
            Box::new(|d| d.join("no/such/dir/out")),
        ),
        (
            "an existing file",
            Box::new(|d| {
                let p = d.join("existing");
                std::fs::write(&p, "kept").unwrap();
                p
            }),
        ),
        ("-", Box::new(|_| PathBuf::from("-"))),
    ];
    for (what, make) in &targets {
        for force in [false, true] {
            let prefixes = !what.starts_with('/') && *what != "-";
            for mut args in output_commands("TARGET", prefixes) {
                // A fresh directory for every run: only the target is in it.
                for name in entries(&dir) {
                    let p = dir.join(&name);
                    let _ = std::fs::remove_dir_all(&p).or_else(|_| std::fs::remove_file(&p));
                }
                let target = make(&dir);
                let before = kind(&target);
                let listed = entries(&dir);
                let t = target.to_string_lossy().into_owned();
                for a in args.iter_mut().filter(|a| *a == "TARGET") {
                    a.clone_from(&t);
                }
                if force {
                    args.push("--force".into());
                }
                let case = format!(
                    "{what}: {}",
                    args[..1]
                        .iter()
                        .chain(args.iter().rev().take(3).rev())
                        .cloned()
                        .collect::<Vec<_>>()
                        .join(" ")
                );
                let ran = run(&args);
                failures.extend(
                    ending_defects(&ran, false)
                        .into_iter()
                        .map(|d| format!("{case}: {d}")),
                );
                let Ok(ran) = ran else { continue };
                let after = kind(&target);
                let is_regular = matches!(before, Kind::File(_) | Kind::Missing);
                if !is_regular && after != before {
                    failures.push(format!(
                        "{case}: the target changed from {before:?} to {after:?}"
                    ));
                }
                if let Kind::Link(to) = &before
                    && std::fs::read(dir.join(to)).ok().as_deref() != Some(b"kept".as_slice())
                {
                    failures.push(format!("{case}: written through the link"));
                }
                if matches!(before, Kind::File(_)) && !force && after != before {
                    failures.push(format!("{case}: an existing file replaced without --force"));
                }
                let now = entries(&dir);
                if ran.code != Some(0) && now != listed {
                    failures.push(format!(
                        "{case}: exit {:?} but the directory went from {listed:?} to {now:?}",
                        ran.code
                    ));
                }
                if let Some(tmp) = now
                    .iter()
                    .find(|n| n.contains(".tmp") || n.starts_with(".qs"))
                {
                    failures.push(format!("{case}: temporary {tmp} left behind"));
                }
                if t == "-" && std::path::Path::new("-").exists() {
                    failures.push(format!("{case}: wrote a file named `-`"));
                }
            }
        }
    }
    drop(scratch);
    assert!(
        failures.is_empty(),
        "{} defects:\n{}",
        failures.len(),
        failures.join("\n")
    );
    // The devices are still devices.
    assert_eq!(kind(Path::new("/dev/full")), Kind::CharDevice);
    assert_eq!(kind(Path::new("/dev/null")), Kind::CharDevice);
}

/// Two outputs of one run with the same name: refused before anything is written.
#[test]
fn two_outputs_with_one_name_write_nothing() {
    let dir = std::env::temp_dir().join(format!("qs-cli-campaign-same-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scratch = Scratch(dir.clone());
    let p = dir.join("same").to_string_lossy().into_owned();
    let args: Vec<String> = [
        "traverse",
        &model("three_wheels"),
        "--terrain",
        "flat",
        "--from",
        "0",
        "--to",
        "0.2",
        "--step",
        "0.1",
        "--csv",
        &format!("{p}.svg"),
        "--plot",
        &p,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let ran = run(&args).unwrap();
    assert_eq!(ran.code, Some(1), "{}", ran.stderr);
    assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
    drop(scratch);
}
