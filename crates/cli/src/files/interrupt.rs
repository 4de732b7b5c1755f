//! The process-wide list of temporary output files, removed when the program is interrupted
//! (SIGINT, SIGTERM): an interrupted `space --resolution 2000` or `traverse --animate` left its
//! `.tmp` files behind.
//!
//! [`install`], first thing in `main`, blocks the two signals in the main thread, so that every
//! thread started afterwards has them blocked too, and starts one thread that waits for them
//! with `sigwait`. The cleanup thus runs as ordinary code on that thread, not in a signal
//! handler: it takes the list's lock, removes every file on it and, still holding the lock,
//! ends the process by the same signal (the shell sees an interrupted program). A temporary
//! is created and put on the list under the same lock ([`create`]), and taken off it when it
//! is renamed or removed ([`rename`], [`remove`]), so no temporary is created after the
//! cleanup has looked, nor left off the list.

// `sigwait` and the signal mask are reached through libc, which is `unsafe` to call; this
// module is the crate's only unsafe code, and each call says why it is sound.
#![allow(unsafe_code)]

use std::fs::{self, OpenOptions};
use std::io;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// The temporaries that exist now.
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// The list, locked; a thread that panicked while holding it left it usable (it is a list of
/// paths, consistent after every push and removal).
fn temporaries() -> MutexGuard<'static, Vec<PathBuf>> {
    TEMPORARIES.lock().unwrap_or_else(|e| e.into_inner())
}

/// Creates the temporary file `path` (a new file: never an existing one or a link) and puts it
/// on the list.
pub fn create(path: &Path) -> io::Result<()> {
    let mut list = temporaries();
    OpenOptions::new().write(true).create_new(true).open(path)?;
    list.push(path.to_path_buf());
    Ok(())
}

/// Renames the temporary `from` to `to` and takes it off the list.
pub fn rename(from: &Path, to: &Path) -> io::Result<()> {
    let mut list = temporaries();
    fs::rename(from, to)?;
    list.retain(|p| p != from);
    Ok(())
}

/// Removes the temporary `path` (a missing file is fine) and takes it off the list.
pub fn remove(path: &Path) {
    let mut list = temporaries();
    let _ = fs::remove_file(path);
    list.retain(|p| p != path);
}

/// Whether `path` is on the list (for the tests).
#[cfg(test)]
pub fn listed(path: &Path) -> bool {
    temporaries().iter().any(|p| p == path)
}

/// Sets up the cleanup on SIGINT and SIGTERM; call it before any other thread is started.
/// Where signals cannot be handled so (not a Unix system, or the thread cannot be started),
/// the signals keep their default action.
pub fn install() {
    #[cfg(unix)]
    unix::install();
}

#[cfg(unix)]
mod unix {
    use super::temporaries;

    /// The signals that clean up: SIGINT and SIGTERM.
    fn signals() -> libc::sigset_t {
        // SAFETY: `sigset_t` is plain data, for which all zeroes is a valid value, and
        // `sigemptyset` initialises it before use; `sigaddset` gets a valid set and two valid
        // signal numbers, so neither can fail.
        unsafe {
            let mut set: libc::sigset_t = std::mem::zeroed();
            libc::sigemptyset(&mut set);
            libc::sigaddset(&mut set, libc::SIGINT);
            libc::sigaddset(&mut set, libc::SIGTERM);
            set
        }
    }

    /// Changes the calling thread's mask for `set` (`how`: `SIG_BLOCK` or `SIG_UNBLOCK`);
    /// whether it worked.
    fn mask(how: libc::c_int, set: &libc::sigset_t) -> bool {
        // SAFETY: `set` is an initialised signal set and the old mask is not asked for (a null
        // pointer is allowed there).
        unsafe { libc::pthread_sigmask(how, set, std::ptr::null_mut()) == 0 }
    }

    pub(super) fn install() {
        let set = signals();
        if !mask(libc::SIG_BLOCK, &set) {
            return;
        }
        let watcher = std::thread::Builder::new()
            .name("signals".into())
            .spawn(move || wait(set));
        if watcher.is_err() {
            // Nobody would take the signals: give them their default action back.
            mask(libc::SIG_UNBLOCK, &set);
        }
    }

    /// Waits for SIGINT or SIGTERM, removes the temporaries and ends the process by that
    /// signal.
    fn wait(set: libc::sigset_t) {
        let mut signal: libc::c_int = 0;
        // SAFETY: `set` is an initialised signal set blocked in every thread, and `signal` a
        // valid place for the number; `sigwait` only fails for an invalid set.
        while unsafe { libc::sigwait(&set, &mut signal) } != 0 {}
        // The lock is kept until the process ends, so no temporary is created after this.
        let list = temporaries();
        for path in list.iter() {
            let _ = std::fs::remove_file(path);
        }
        // SAFETY: `signal` is SIGINT or SIGTERM, whose default action is valid to restore and
        // ends the process; unblocking it in this thread then lets `raise` deliver it here.
        unsafe {
            libc::signal(signal, libc::SIG_DFL);
        }
        mask(libc::SIG_UNBLOCK, &set);
        // SAFETY: raising a valid signal number.
        unsafe {
            libc::raise(signal);
        }
        // Not reached when the signal ended the process as it should.
        std::process::exit(128 + signal);
    }
}
