//! Interrupted runs leave no temporary files: the binary is sent SIGINT or SIGTERM while it
//! writes an output (once its temporary file exists), and must end by that signal with every
//! temporary removed and no output written.
#![cfg(unix)]
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::model;

/// A guard against a hang, not a measurement: far longer than any of these runs takes.
const PATIENCE: Duration = Duration::from_secs(600);

/// The temporaries (`.name.tmp-<pid>.ext`) in `dir`.
fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect()
}

/// Waits until `child` has a temporary file in `dir`; false if it ended first.
fn wait_for_temporary(child: &mut Child, dir: &Path) -> bool {
    let start = Instant::now();
    while temporaries(dir).is_empty() {
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        assert!(start.elapsed() < PATIENCE, "no temporary file appeared");
        std::thread::sleep(Duration::from_millis(5));
    }
    true
}

/// Waits for `child` to end and returns the signal that ended it, if one did.
fn wait_for_end(child: &mut Child) -> Option<i32> {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status.signal();
        }
        if start.elapsed() > PATIENCE {
            let _ = child.kill();
            panic!("the interrupted run did not end");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// A fresh directory for one case.
fn fresh_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "quasistatic_cli_interrupt_{name}_{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `traverse --animate` interrupted while it renders its GIF (a `.gif` temporary was left).
#[test]
fn an_interrupted_animation_leaves_no_temporary_file() {
    for (signal, number) in [("INT", 2), ("TERM", 15)] {
        let dir = fresh_dir(signal);
        let gif = dir.join("walk.gif");
        let mut child = Command::new(env!("CARGO_BIN_EXE_quasistatic"))
            .args([
                "traverse",
                &model("three_wheels"),
                "--terrain",
                "sine:at=0.5,length=1,amplitude=0.05",
                "--from",
                "0",
                "--to",
                "1.99",
                "--step",
                "0.01",
                "--chains",
                "paper",
                "--animate",
                gif.to_str().unwrap(),
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // The temporary exists from before the first frame is drawn until the rename, which
        // is after the last of 200 frames: the signal comes while it is being written.
        assert!(
            wait_for_temporary(&mut child, &dir),
            "the run ended before writing its animation"
        );
        let sent = Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(sent.success(), "kill -{signal} failed");
        assert_eq!(
            wait_for_end(&mut child),
            Some(number),
            "the run ends by SIG{signal}"
        );
        assert_eq!(temporaries(&dir), Vec::<String>::new(), "SIG{signal}");
        assert!(!gif.exists(), "no animation is written when interrupted");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
