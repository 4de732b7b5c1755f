//! Whether standard output is open: `quasistatic traverse ... >&-` exited 0 with its report
//! lost. Rust's runtime reopens a closed standard descriptor on `/dev/null` (read-write)
//! before `main`, and writes there succeed; a shell's `>/dev/null` opens it write-only. So a
//! standard output that is `/dev/null` opened read-write was closed when the program started.

// Two `fcntl`/`fstat` calls, reached through libc, which is `unsafe` to call; each says why it
// is sound.
#![allow(unsafe_code)]

/// Whether standard output was closed when the program started (always `false` where this
/// cannot be asked).
pub fn stdout_closed() -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        // SAFETY: `F_GETFL` only reads the descriptor's status flags; on a closed descriptor
        // it returns -1 and changes nothing.
        let flags = unsafe { libc::fcntl(1, libc::F_GETFL) };
        if flags == -1 {
            return true;
        }
        if flags & libc::O_ACCMODE != libc::O_RDWR {
            return false;
        }
        // SAFETY: `stat` is plain data, for which all zeroes is a valid value, and `fstat`
        // writes it for an open descriptor (checked above) or fails leaving it so.
        let mut st: libc::stat = unsafe { std::mem::zeroed() };
        if unsafe { libc::fstat(1, &mut st) } != 0 {
            return false;
        }
        let is_char = (st.st_mode & libc::S_IFMT) == libc::S_IFCHR;
        std::fs::metadata("/dev/null").is_ok_and(|null| is_char && null.rdev() == st.st_rdev)
    }
    #[cfg(not(unix))]
    {
        false
    }
}
