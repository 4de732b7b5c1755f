//! The C ABI of the onboard torque allocator ([`quasistatic_onboard`]): a few calls, plain
//! structs, the caller's memory. The header is `crates/onboard/include/quasistatic.h`,
//! generated from this file by cbindgen (`crates/onboard/cbindgen.toml`; CI checks that it is
//! current).
//!
//! ```c
//! size_t bytes = qs_required_bytes(blob, blob_len);        /* 0: not a valid blob */
//! void *memory = aligned_alloc(16, bytes);                 /* or a static array */
//! QsAllocator *a = qs_allocator_init(blob, blob_len, memory, bytes, &error);
//! QsResult r;
//! qs_estimate(a, state, n_state, encoders, n_wheels, NULL, NULL); /* contact angles, optional */
//! qs_allocate(a, state, n_state, torques, n_motors, normals, n_wheels, &r);
//! ```
//!
//! The allocator lives in the caller's memory (its first bytes, then the working values); it
//! borrows the blob, which must stay in place and unchanged while the allocator is used.
//! Nothing here allocates, and every call's time is bounded (see
//! [`quasistatic_onboard::allocate()`]).

use core::ffi::c_void;
use core::mem::{align_of, size_of};
use quasistatic_onboard::{Allocator, LoadError};

/// An allocator loaded into caller memory (opaque to C).
pub struct QsAllocator {
    inner: Allocator<'static>,
}

/// The outcome of one step.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct QsResult {
    /// `QS_OPTIMAL` (0), `QS_UNCERTIFIED` (1), `QS_LAST_CERTIFIED` (2), `QS_INFEASIBLE` (3),
    /// `QS_STATE_OPEN` (4), `QS_DEGENERATE` (5), `QS_NOT_EQUILIBRIUM` (6), `QS_BAD_INPUT` (7),
    /// `QS_FAILED` (8).
    pub status: u32,
    /// 1 when `lower` is proven.
    pub certified: u32,
    /// LPs solved.
    pub lps: u32,
    /// The proven lower bound on the least slip ratio.
    pub lower: f64,
    /// The returned torques' slip ratio.
    pub upper: f64,
    /// Simplex pivots made (see `qs_set_pivot_budget`).
    pub pivots: u32,
    /// Problems solved: 1, or with rolling resistance the linearisations of its torque.
    pub linearisations: u32,
}

/// The sizes of a loaded allocator: what its state and result arrays hold.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct QsSizes {
    /// State variables (the `state` array of `qs_allocate`).
    pub states: usize,
    /// Motors (the `torques` array).
    pub motors: usize,
    /// Wheels (the `normals` array).
    pub wheels: usize,
}

/// Optimal torques, certified.
pub const QS_OPTIMAL: u32 = 0;
/// Valid torques, not certified.
pub const QS_UNCERTIFIED: u32 = 1;
/// The last certified torques (this step found none).
pub const QS_LAST_CERTIFIED: u32 = 2;
/// No torques within the limits keep every wheel loaded.
pub const QS_INFEASIBLE: u32 = 3;
/// The state's loops are not closed.
pub const QS_STATE_OPEN: u32 = 4;
/// The state's geometry is degenerate.
pub const QS_DEGENERATE: u32 = 5;
/// Not a static equilibrium.
pub const QS_NOT_EQUILIBRIUM: u32 = 6;
/// Wrong number of values, or a value not finite.
pub const QS_BAD_INPUT: u32 = 7;
/// No valid torques and none certified before.
pub const QS_FAILED: u32 = 8;

/// Load errors of `qs_allocator_init`: not a blob (1), another version (2), truncated (3),
/// checksum (4), malformed (5), unknown section (6), too little memory (7), unsupported (8),
/// a null or misaligned pointer (9).
fn error_code(e: LoadError) -> u32 {
    match e {
        LoadError::NotABlob => 1,
        LoadError::Version(_) => 2,
        LoadError::Truncated => 3,
        LoadError::Checksum => 4,
        LoadError::Malformed(_) => 5,
        LoadError::UnknownSection(_) => 6,
        LoadError::Memory { .. } => 7,
        LoadError::Unsupported(_) => 8,
    }
}

/// Bytes before the working values: the allocator itself, rounded up to 16.
const HEAD: usize = size_of::<QsAllocator>().div_ceil(16) * 16;

/// # Safety
/// `blob` must point to `len` readable bytes (or be null).
unsafe fn blob_slice<'a>(blob: *const u8, len: usize) -> Option<&'a [u8]> {
    if blob.is_null() {
        return None;
    }
    // SAFETY: the caller guarantees `len` readable bytes at `blob`.
    Some(unsafe { core::slice::from_raw_parts(blob, len) })
}

/// The bytes of memory `qs_allocator_init` needs for `blob` (aligned to 16), or 0 when
/// `blob` is not a valid compiled rover.
///
/// # Safety
/// `blob` must point to `blob_len` readable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn qs_required_bytes(blob: *const u8, blob_len: usize) -> usize {
    // SAFETY: as the caller guarantees.
    let Some(bytes) = (unsafe { blob_slice(blob, blob_len) }) else {
        return 0;
    };
    quasistatic_onboard::required_f64s(bytes).map_or(0, |n| HEAD + 8 * n)
}

/// Loads `blob` into `memory` (`memory_len` bytes, at least `qs_required_bytes`, aligned to
/// 16); returns the allocator, or null with the reason in `*error` (when `error` is not null;
/// 0 on success).
///
/// # Safety
/// `blob` must point to `blob_len` readable bytes that stay unchanged while the allocator is
/// used; `memory` to `memory_len` writable bytes used by nothing else meanwhile; `error` to a
/// writable `uint32_t` or be null.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn qs_allocator_init(
    blob: *const u8,
    blob_len: usize,
    memory: *mut c_void,
    memory_len: usize,
    error: *mut u32,
) -> *mut QsAllocator {
    let fail = |code: u32| {
        if !error.is_null() {
            // SAFETY: `error` is writable when not null (the caller's guarantee).
            unsafe { *error = code };
        }
        core::ptr::null_mut()
    };
    // SAFETY: as the caller guarantees; the blob outlives the allocator (its guarantee too).
    let Some(bytes) = (unsafe { blob_slice(blob, blob_len) }) else {
        return fail(9);
    };
    let aligned = (memory as usize).is_multiple_of(align_of::<QsAllocator>().max(16));
    if memory.is_null() || !aligned || memory_len < HEAD {
        return fail(9);
    }
    // SAFETY: `memory` holds `memory_len` writable bytes, aligned to 16, of which the first
    // HEAD are the allocator and the rest (8-aligned, as HEAD is a multiple of 16) the values.
    let values: &'static mut [f64] = unsafe {
        core::slice::from_raw_parts_mut(
            (memory as *mut u8).add(HEAD) as *mut f64,
            (memory_len - HEAD) / 8,
        )
    };
    match Allocator::new(bytes, values) {
        Ok(inner) => {
            let slot = memory as *mut QsAllocator;
            // SAFETY: `slot` is aligned and has HEAD >= size_of::<QsAllocator>() bytes.
            unsafe { slot.write(QsAllocator { inner }) };
            if !error.is_null() {
                // SAFETY: as above.
                unsafe { *error = 0 };
            }
            slot
        }
        Err(e) => fail(error_code(e)),
    }
}

/// The sizes of a loaded allocator (all zero for a null one).
///
/// # Safety
/// `allocator` must come from `qs_allocator_init` or be null.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn qs_sizes(allocator: *const QsAllocator) -> QsSizes {
    // SAFETY: a pointer from `qs_allocator_init`, or null.
    match unsafe { allocator.as_ref() } {
        Some(a) => {
            let s = a.inner.sizes();
            QsSizes {
                states: s.states,
                motors: s.motors,
                wheels: s.wheels,
            }
        }
        None => QsSizes {
            states: 0,
            motors: 0,
            wheels: 0,
        },
    }
}

/// The compiled default state (closed) into `state` (`n_state` values; at most that many
/// are written).
///
/// # Safety
/// `allocator` must come from `qs_allocator_init`; `state` must point to `n_state` writable
/// doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn qs_default_state(
    allocator: *const QsAllocator,
    state: *mut f64,
    n_state: usize,
) {
    // SAFETY: as the caller guarantees.
    let (Some(a), false) = (unsafe { allocator.as_ref() }, state.is_null()) else {
        return;
    };
    // SAFETY: `n_state` writable doubles at `state`.
    let out = unsafe { core::slice::from_raw_parts_mut(state, n_state) };
    a.inner.default_state(out);
}

/// Closes the loops of `state` (`n_state` values, the model's state variables) in place:
/// the dependent angles solved from the others; 1 when every loop closed, 0 otherwise (a dead
/// point, angles out of reach, a null pointer), `state` then holding the best angles found.
///
/// # Safety
/// `allocator` must come from `qs_allocator_init`; `state` must point to `n_state` readable
/// and writable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn qs_close(
    allocator: *mut QsAllocator,
    state: *mut f64,
    n_state: usize,
) -> u32 {
    // SAFETY: as the caller guarantees.
    let (Some(a), false) = (unsafe { allocator.as_mut() }, state.is_null()) else {
        return 0;
    };
    // SAFETY: `n_state` readable and writable doubles at `state`.
    let values = unsafe { core::slice::from_raw_parts_mut(state, n_state) };
    u32::from(a.inner.close(values))
}

/// Limits the LPs a step may solve (at least 2; see `Allocator::set_lp_budget`): a step
/// whose budget runs out returns the best valid torques found, `QS_UNCERTIFIED`.
///
/// # Safety
/// `allocator` must come from `qs_allocator_init` or be null.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn qs_set_lp_budget(allocator: *mut QsAllocator, lps: u32) {
    // SAFETY: a pointer from `qs_allocator_init`, or null.
    if let Some(a) = unsafe { allocator.as_mut() } {
        a.inner.set_lp_budget(lps);
    }
}

/// Limits the simplex pivots a step may make over all its LPs (see
/// `Allocator::set_pivot_budget`): a step whose first LP cannot finish returns the last
/// certified torques (`QS_LAST_CERTIFIED`) or, before any, `QS_FAILED` with zero torques; one
/// whose later LPs run out returns the best valid torques found, `QS_UNCERTIFIED`.
///
/// # Safety
/// `allocator` must come from `qs_allocator_init` or be null.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn qs_set_pivot_budget(allocator: *mut QsAllocator, pivots: u32) {
    // SAFETY: a pointer from `qs_allocator_init`, or null.
    if let Some(a) = unsafe { allocator.as_mut() } {
        a.inner.set_pivot_budget(pivots);
    }
}

/// One control step: the torques (one per motor, in the model's order) into `torques`, the
/// normal forces (one per wheel) into `normals`, the outcome into `*result`; returns the
/// status. Arrays shorter than the sizes (`qs_sizes`) get the first values.
///
/// # Safety
/// `allocator` must come from `qs_allocator_init`; `state`, `torques`, `normals` must point to
/// `n_state` readable, `n_torques` and `n_normals` writable doubles; `result` to a writable
/// `QsResult` or be null.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn qs_allocate(
    allocator: *mut QsAllocator,
    state: *const f64,
    n_state: usize,
    torques: *mut f64,
    n_torques: usize,
    normals: *mut f64,
    n_normals: usize,
    result: *mut QsResult,
) -> u32 {
    // SAFETY: as the caller guarantees.
    let Some(a) = (unsafe { allocator.as_mut() }) else {
        return QS_BAD_INPUT;
    };
    if state.is_null() || torques.is_null() || normals.is_null() {
        return QS_BAD_INPUT;
    }
    // SAFETY: the arrays' lengths are the caller's guarantee.
    let (state, torques, normals) = unsafe {
        (
            core::slice::from_raw_parts(state, n_state),
            core::slice::from_raw_parts_mut(torques, n_torques),
            core::slice::from_raw_parts_mut(normals, n_normals),
        )
    };
    let r = a.inner.allocate(state, torques, normals);
    if !result.is_null() {
        // SAFETY: a writable QsResult.
        unsafe {
            *result = QsResult {
                status: r.status as u32,
                certified: u32::from(r.certified),
                lps: r.lps,
                pivots: r.pivots,
                linearisations: r.linearisations,
                lower: r.lower,
                upper: r.upper,
            };
        }
    }
    r.status as u32
}

/// The outcome of one contact-angle estimate.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct QsEstimate {
    /// `QS_ESTIMATED` (0), `QS_ESTIMATE_PARTIAL` (1), `QS_ESTIMATE_STANDING` (2),
    /// `QS_ESTIMATE_UNDETERMINED` (3), `QS_ESTIMATE_BAD_INPUT` (4).
    pub status: u32,
    /// Wheels whose angle is this sample's estimate.
    pub estimated: u32,
    /// The travel that decides whether the rover moved since the reference sample, m: the
    /// wheels' `r |psi|` in decreasing order, the one at half of them.
    pub travel: f64,
}

/// Every wheel's contact angle is this sample's estimate.
pub const QS_ESTIMATED: u32 = 0;
/// Some wheels' angles are estimated, the others held (see `wheel_status`).
pub const QS_ESTIMATE_PARTIAL: u32 = 1;
/// Most wheels have not turned far enough since the last estimate: angles held.
pub const QS_ESTIMATE_STANDING: u32 = 2;
/// A first sample, or a motion that does not determine the angles: angles held.
pub const QS_ESTIMATE_UNDETERMINED: u32 = 3;
/// Wrong lengths, a value not finite, or a null pointer.
pub const QS_ESTIMATE_BAD_INPUT: u32 = 4;

/// Estimates the contact angles from the sensed state and the wheel encoders, and writes them
/// into `state` (see `Allocator::estimate`): `state` (`n_state` values) holds the attitude
/// and joint angles, its loops closed; `encoders` each wheel's encoder angle (rad, `n_wheels`
/// values, the order of `qs_sizes`' wheels). `wheel_status` (null, or `n_wheels` writable
/// values) receives each wheel's part: estimated (0), held (1), slipping (2), the compiled
/// default (3), no angle variable (4). Returns the status, also in `*estimate` when not null.
///
/// # Safety
/// `allocator` must come from `qs_allocator_init`; `state` must point to `n_state` readable
/// and writable doubles, `encoders` to `n_wheels` readable doubles, `wheel_status` to
/// `n_wheels` writable `uint32_t` or be null, `estimate` to a writable `QsEstimate` or be null.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn qs_estimate(
    allocator: *mut QsAllocator,
    state: *mut f64,
    n_state: usize,
    encoders: *const f64,
    n_wheels: usize,
    wheel_status: *mut u32,
    estimate: *mut QsEstimate,
) -> u32 {
    // SAFETY: the caller's guarantees, passed on.
    unsafe {
        qs_estimate_heading(
            allocator,
            state,
            n_state,
            encoders,
            n_wheels,
            0.0,
            wheel_status,
            estimate,
        )
    }
}

/// `qs_estimate` for a rover that may turn (see `Allocator::estimate_heading`): `heading` is
/// the body's yaw about the world's vertical (rad, from any origin; the state's pitch and roll
/// in its frame), whose change between samples turns the last sample's wheel centres into this
/// one's frame.
///
/// # Safety
/// As `qs_estimate`.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn qs_estimate_heading(
    allocator: *mut QsAllocator,
    state: *mut f64,
    n_state: usize,
    encoders: *const f64,
    n_wheels: usize,
    heading: f64,
    wheel_status: *mut u32,
    estimate: *mut QsEstimate,
) -> u32 {
    // SAFETY: as the caller guarantees.
    let Some(a) = (unsafe { allocator.as_mut() }) else {
        return QS_ESTIMATE_BAD_INPUT;
    };
    if state.is_null() || encoders.is_null() {
        return QS_ESTIMATE_BAD_INPUT;
    }
    // SAFETY: the arrays' lengths are the caller's guarantee.
    let (values, enc) = unsafe {
        (
            core::slice::from_raw_parts_mut(state, n_state),
            core::slice::from_raw_parts(encoders, n_wheels),
        )
    };
    let r = a.inner.estimate_heading(values, enc, heading);
    if !wheel_status.is_null() {
        // SAFETY: `n_wheels` writable values at `wheel_status`.
        let out = unsafe { core::slice::from_raw_parts_mut(wheel_status, n_wheels) };
        for (i, o) in out.iter_mut().enumerate() {
            *o = a.inner.wheel_estimate(i) as u32;
        }
    }
    if !estimate.is_null() {
        // SAFETY: a writable QsEstimate.
        unsafe {
            *estimate = QsEstimate {
                status: r.status as u32,
                estimated: r.estimated,
                travel: r.travel,
            };
        }
    }
    r.status as u32
}

// The constants are numbers (cbindgen writes literals only); the test below keeps them equal
// to the statuses.
#[cfg(test)]
mod tests {
    use super::*;
    use quasistatic_onboard::Status;

    #[test]
    fn the_status_constants_are_the_statuses() {
        for (c, s) in [
            (QS_OPTIMAL, Status::Optimal),
            (QS_UNCERTIFIED, Status::Uncertified),
            (QS_LAST_CERTIFIED, Status::LastCertified),
            (QS_INFEASIBLE, Status::Infeasible),
            (QS_STATE_OPEN, Status::StateOpen),
            (QS_DEGENERATE, Status::Degenerate),
            (QS_NOT_EQUILIBRIUM, Status::NotEquilibrium),
            (QS_BAD_INPUT, Status::BadInput),
            (QS_FAILED, Status::Failed),
        ] {
            assert_eq!(c, s as u32);
        }
        use quasistatic_onboard::Estimate;
        for (c, s) in [
            (QS_ESTIMATED, Estimate::Estimated),
            (QS_ESTIMATE_PARTIAL, Estimate::Partial),
            (QS_ESTIMATE_STANDING, Estimate::Standing),
            (QS_ESTIMATE_UNDETERMINED, Estimate::Undetermined),
            (QS_ESTIMATE_BAD_INPUT, Estimate::BadInput),
        ] {
            assert_eq!(c, s as u32);
        }
    }
}
