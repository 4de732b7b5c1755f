//! The compiled expressions, run per step over caller-owned registers: the same instructions
//! as the desktop tape (`quasistatic_model::expr::Tape`), read from the blob.

use crate::blob::{Blob, Tag};

/// `d = state[a]`.
pub const STATE: u32 = 0;
/// `d = -a`.
pub const NEG: u32 = 1;
/// `d = a + b`.
pub const ADD: u32 = 2;
/// `d = a * b`.
pub const MUL: u32 = 3;
/// `d = a / b`.
pub const DIV: u32 = 4;
/// `d = a ^ b`.
pub const POW: u32 = 5;
/// `d = atan2(a, b)`.
pub const ATAN2: u32 = 6;
/// `d = f(a)`, `f` from `CALL`: sin, cos, tan, asin, acos, atan, sqrt, abs, exp, ln.
pub const CALL: u32 = 16;

fn call(f: u32, x: f64) -> f64 {
    match f {
        0 => libm::sin(x),
        1 => libm::cos(x),
        2 => libm::tan(x),
        3 => libm::asin(x),
        4 => libm::acos(x),
        5 => libm::atan(x),
        6 => libm::sqrt(x),
        7 => libm::fabs(x),
        8 => libm::exp(x),
        9 => libm::log(x),
        _ => f64::NAN,
    }
}

/// Instruction `i` of the section `code`: (operation, destination, a, b).
pub fn decode(blob: &Blob, code: Tag, i: usize) -> (u32, usize, usize, usize) {
    let at = 4 * i;
    (
        blob.u(code, at),
        blob.ix(code, at + 1),
        blob.ix(code, at + 2),
        blob.ix(code, at + 3),
    )
}

fn word(b: &[u8; 16], k: usize) -> u32 {
    u32::from_le_bytes([b[4 * k], b[4 * k + 1], b[4 * k + 2], b[4 * k + 3]])
}

/// Runs `count` instructions of the section `code` from its word `c0` over `regs` (whose other
/// registers hold the tape's constants) with the state values `state`; a state index outside
/// `state` reads NaN. The instructions are read as 16-byte chunks of the blob (no decode
/// step, no copy: measured 100,000 instructions per Shrimp step through per-word accessors,
/// a third of that this way).
pub fn run(blob: &Blob, code: Tag, c0: usize, count: usize, regs: &mut [f64], state: &[f64]) {
    let bytes = blob.section(code);
    let Some(bytes) = bytes.get(4 * c0..4 * c0 + 16 * count) else {
        return;
    };
    for chunk in bytes.chunks_exact(16) {
        let mut ins = [0u8; 16];
        ins.copy_from_slice(chunk);
        let (op, d, a, b) = (
            word(&ins, 0),
            word(&ins, 1) as usize,
            word(&ins, 2) as usize,
            word(&ins, 3) as usize,
        );
        // Indices were validated with the blob (`layout::validate`).
        let v = match op {
            STATE => state.get(a).copied().unwrap_or(f64::NAN),
            NEG => -regs[a],
            ADD => regs[a] + regs[b],
            MUL => regs[a] * regs[b],
            DIV => regs[a] / regs[b],
            POW => libm::pow(regs[a], regs[b]),
            ATAN2 => libm::atan2(regs[a], regs[b]),
            // (Validated: a call; an unknown code reads NaN all the same.)
            f => call(f.wrapping_sub(CALL), regs[a]),
        };
        regs[d] = v;
    }
}

/// Copies the outputs `o0..o0 + count` of the section `outputs` from `regs` into `out`.
pub fn outputs(blob: &Blob, outputs: Tag, o0: usize, regs: &[f64], out: &mut [f64]) {
    let bytes = blob.section(outputs);
    let Some(bytes) = bytes.get(4 * o0..4 * (o0 + out.len())) else {
        return;
    };
    for (o, chunk) in out.iter_mut().zip(bytes.chunks_exact(4)) {
        let r = u32::from_le_bytes([chunk[0], chunk[1], chunk[2], chunk[3]]) as usize;
        *o = regs[r];
    }
}

/// Sets the registers to the tape's initial values (the constants; the state-dependent ones
/// are written by every run before they are read, in the tape's order).
pub fn init(blob: &Blob, init: Tag, i0: usize, regs: &mut [f64]) {
    for (k, r) in regs.iter_mut().enumerate() {
        *r = blob.f(init, i0 + k);
    }
}
