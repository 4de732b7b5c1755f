//! What a blob holds, checked once when it is loaded: every index the per-step code follows is
//! inside the array it indexes, so that a step never reads out of bounds; and the sizes of
//! the working memory, known from the blob alone.

use crate::blob::{Blob, LoadError, NONE, Tag};

/// Positions in [`Tag::Meta`].
#[derive(Debug, Clone, Copy)]
#[repr(usize)]
pub enum Meta {
    /// Number of state variables.
    States,
    /// Number of rolling-resistance inputs (the coefficient tape's inputs after the state;
    /// see [`Tag::RollingBase`]).
    Rolling,
    /// Number of unknowns of interest.
    Interest,
    /// Number of unknowns.
    Total,
    /// Output index of the first centre of mass.
    ComOut,
    /// Output index of the first joint frame.
    JointOut,
    /// Output index of the first geometric condition.
    CondOut,
}
/// Number of [`Meta`] words.
pub const META_WORDS: usize = 7;

/// Positions in [`Tag::Reals`].
#[derive(Debug, Clone, Copy)]
#[repr(usize)]
pub enum Reals {
    /// Least normal force of a valid solution, N.
    NMin,
    /// Largest closure residual of a closed state.
    ClosureTolerance,
    /// Least value of a geometric condition.
    Degeneracy,
    /// Bound on a free unknown that no torque limit bounds.
    ZBox,
    /// Relative gap of a certificate.
    Gap,
}
/// Number of [`Reals`] values.
pub const REALS: usize = 5;

/// Words per loop group in [`Tag::Loops`] (see there).
pub const LOOP_WORDS: usize = 11;

/// Words per part position in [`Tag::Parts`]: part, constant, joint, then start and length of
/// its columns, own entries, children, skipped and kept slots.
pub const PART_WORDS: usize = 13;

/// The sizes of a loaded blob and of its working memory.
#[derive(Debug, Clone, Copy, Default)]
pub struct Sizes {
    /// State variables.
    pub states: usize,
    /// Rolling-resistance inputs (the coefficient tape's inputs after the state).
    pub rolling: usize,
    /// Unknowns of interest.
    pub interest: usize,
    /// Unknowns.
    pub total: usize,
    /// Tape registers and outputs.
    pub regs: usize,
    /// Tape outputs.
    pub outputs: usize,
    /// Part positions.
    pub parts: usize,
    /// Accumulator slots.
    pub slots: usize,
    /// Rows before elimination.
    pub rows: usize,
    /// Largest number of reduced rows.
    pub reduced: usize,
    /// Largest loop block (rows times width).
    pub block: usize,
    /// Largest loop block's rows.
    pub block_rows: usize,
    /// Largest number of chords of a group.
    pub chords: usize,
    /// Wheels.
    pub wheels: usize,
    /// Motors.
    pub motors: usize,
    /// Rows of a level LP.
    pub lp_rows: usize,
    /// LP tableau values.
    pub tableau: usize,
    /// The closure tapes' registers, all of them (each tape keeps its constants).
    pub loop_regs: usize,
    /// Largest closure output count.
    pub loop_outputs: usize,
    /// Largest number of dependent angles of a loop group.
    pub loop_dependent: usize,
    /// The odometry tape's registers.
    pub odo_regs: usize,
    /// Its outputs.
    pub odo_outputs: usize,
}

pub(crate) fn within(ok: bool, t: Tag) -> Result<(), LoadError> {
    if ok {
        Ok(())
    } else {
        Err(LoadError::Malformed(t))
    }
}

/// A `(start, len)` range of `pool` that fits.
fn range(blob: &Blob, t: Tag, i: usize, pool: Tag) -> Result<(usize, usize), LoadError> {
    let (s, l) = (blob.ix(t, i), blob.ix(t, i + 1));
    within(
        s != NONE as usize && l != NONE as usize && s + l <= blob.len(pool),
        t,
    )?;
    Ok((s, l))
}

/// Validates a tape (instructions in `code[c0..c0 + 4 cl]` over `regs` registers, outputs
/// `out[o0..o0 + ol]`).
pub(crate) fn check_tape(
    blob: &Blob,
    (code, c0, cl): (Tag, usize, usize),
    (out, o0, ol): (Tag, usize, usize),
    regs: usize,
) -> Result<(), LoadError> {
    for k in 0..cl {
        let (op, d, a, b) = crate::tape::decode(blob, code, c0 / 4 + k);
        let ok = d < regs
            && match op {
                crate::tape::STATE => true,
                crate::tape::NEG => a < regs,
                op if op >= crate::tape::CALL => op < crate::tape::CALL + 10 && a < regs,
                op if op <= crate::tape::ATAN2 => a < regs && b < regs,
                _ => false,
            };
        within(ok, code)?;
    }
    for k in 0..ol {
        within(blob.ix(out, o0 + k) < regs, out)?;
    }
    Ok(())
}

/// Checks `blob`'s contents and returns its sizes.
pub fn validate(blob: &Blob) -> Result<Sizes, LoadError> {
    for t in [
        Tag::Meta,
        Tag::Reals,
        Tag::TapeInit,
        Tag::TapeCode,
        Tag::TapeOut,
        Tag::Parts,
        Tag::AccOffset,
        Tag::Rows,
        Tag::Active,
        Tag::Torque,
        Tag::Wheels,
        Tag::Motors,
        Tag::Limits,
    ] {
        within(blob.has(t), t)?;
    }
    within(blob.len(Tag::Meta) == META_WORDS, Tag::Meta)?;
    within(blob.len(Tag::Reals) == REALS, Tag::Reals)?;
    let meta = |m: Meta| blob.ix(Tag::Meta, m as usize);
    let mut s = Sizes {
        states: meta(Meta::States),
        rolling: meta(Meta::Rolling),
        interest: meta(Meta::Interest),
        total: meta(Meta::Total),
        regs: blob.len(Tag::TapeInit),
        outputs: blob.len(Tag::TapeOut),
        ..Sizes::default()
    };
    within(s.interest <= s.total && s.interest > 0, Tag::Meta)?;
    // Rolling resistance: per input of the tape after the state, a finite coefficient (not
    // negative) and the column of a normal force of interest.
    if s.rolling > 0 {
        within(blob.len(Tag::RollingBase) == s.rolling, Tag::RollingBase)?;
        within(
            blob.len(Tag::RollingNormal) == s.rolling,
            Tag::RollingNormal,
        )?;
        for r in 0..s.rolling {
            let base = blob.f(Tag::RollingBase, r);
            within(base.is_finite() && base >= 0.0, Tag::RollingBase)?;
            within(
                blob.ix(Tag::RollingNormal, r) < s.interest,
                Tag::RollingNormal,
            )?;
        }
    }
    within(
        !blob.has(Tag::Defaults) || blob.len(Tag::Defaults) == s.states,
        Tag::Defaults,
    )?;
    within(blob.len(Tag::TapeCode).is_multiple_of(4), Tag::TapeCode)?;
    check_tape(
        blob,
        (Tag::TapeCode, 0, blob.len(Tag::TapeCode) / 4),
        (Tag::TapeOut, 0, s.outputs),
        s.regs,
    )?;
    // Parts.
    within(
        blob.len(Tag::Parts).is_multiple_of(PART_WORDS) && blob.len(Tag::Parts) > 0,
        Tag::Parts,
    )?;
    s.parts = blob.len(Tag::Parts) / PART_WORDS;
    let joints_end = s.outputs.saturating_sub(meta(Meta::JointOut)) / 12;
    within(
        meta(Meta::ComOut) + 3 * s.parts <= s.outputs
            && meta(Meta::JointOut) <= s.outputs
            && meta(Meta::CondOut) <= s.outputs,
        Tag::Meta,
    )?;
    within(blob.len(Tag::AccOffset) == s.parts + 1, Tag::AccOffset)?;
    for pos in 0..s.parts {
        let w = |k: usize| blob.ix(Tag::Parts, pos * PART_WORDS + k);
        let at = pos * PART_WORDS;
        let (c0, cl) = range(blob, Tag::Parts, at + 3, Tag::Columns)?;
        let (o0, ol) = range(blob, Tag::Parts, at + 5, Tag::Own)?;
        let (h0, hl) = range(blob, Tag::Parts, at + 7, Tag::Children)?;
        let (k0, kl) = range(blob, Tag::Parts, at + 9, Tag::Skip)?;
        let (e0, el) = range(blob, Tag::Parts, at + 11, Tag::Kept)?;
        within(
            w(0) < s.parts
                && w(1) + 6 <= s.outputs
                && (w(2) == NONE as usize || w(2) < joints_end)
                && ol.is_multiple_of(2)
                && hl.is_multiple_of(2),
            Tag::Parts,
        )?;
        let off = (
            blob.ix(Tag::AccOffset, pos),
            blob.ix(Tag::AccOffset, pos + 1),
        );
        within(off.0 + cl == off.1, Tag::AccOffset)?;
        for k in 0..cl {
            within(blob.ix(Tag::Columns, c0 + k) < s.total, Tag::Columns)?;
        }
        for k in (0..ol).step_by(2) {
            within(
                blob.ix(Tag::Own, o0 + k) + 6 <= s.outputs && blob.ix(Tag::Own, o0 + k + 1) < cl,
                Tag::Own,
            )?;
        }
        for k in (0..hl).step_by(2) {
            let child = blob.ix(Tag::Children, h0 + k);
            let map = blob.ix(Tag::Children, h0 + k + 1);
            within(child < s.parts && child > pos, Tag::Children)?;
            let child_cols = blob.ix(Tag::Parts, child * PART_WORDS + 4);
            within(map + child_cols <= blob.len(Tag::Maps), Tag::Maps)?;
            for m in 0..child_cols {
                let slot = blob.u(Tag::Maps, map + m);
                within(slot == NONE || (slot as usize) < cl, Tag::Maps)?;
            }
        }
        for (pool, p0, pl) in [(Tag::Skip, k0, kl), (Tag::Kept, e0, el)] {
            for k in 0..pl {
                within(blob.ix(pool, p0 + k) < cl, pool)?;
            }
        }
    }
    s.slots = blob.ix(Tag::AccOffset, s.parts);
    // Rows, plain rows and groups.
    within(blob.len(Tag::Rows).is_multiple_of(4), Tag::Rows)?;
    s.rows = blob.len(Tag::Rows) / 4;
    for r in 0..s.rows {
        let (kind, pos, j, dof) = (
            blob.u(Tag::Rows, 4 * r),
            blob.ix(Tag::Rows, 4 * r + 1),
            blob.ix(Tag::Rows, 4 * r + 2),
            blob.ix(Tag::Rows, 4 * r + 3),
        );
        let ok = pos < s.parts
            && match kind {
                0 => j < joints_end && dof < 6,
                1 => j < 6,
                _ => false,
            };
        within(ok, Tag::Rows)?;
    }
    for k in 0..blob.len(Tag::Plain) {
        within(blob.ix(Tag::Plain, k) < s.rows, Tag::Plain)?;
    }
    s.reduced = blob.len(Tag::Plain);
    within(blob.len(Tag::Groups).is_multiple_of(6), Tag::Groups)?;
    for g in 0..blob.len(Tag::Groups) / 6 {
        let (r0, rl) = range(blob, Tag::Groups, 6 * g, Tag::GroupPool)?;
        let (c0, cl) = range(blob, Tag::Groups, 6 * g + 2, Tag::GroupPool)?;
        let (u0, ul) = range(blob, Tag::Groups, 6 * g + 4, Tag::GroupPool)?;
        for (p0, pl, bound) in [(r0, rl, s.rows), (c0, cl, s.total), (u0, ul, s.interest)] {
            for k in 0..pl {
                within(blob.ix(Tag::GroupPool, p0 + k) < bound, Tag::GroupPool)?;
            }
        }
        s.reduced += rl;
        s.block = s.block.max(rl * (cl + ul + 1));
        s.block_rows = s.block_rows.max(rl);
        s.chords = s.chords.max(cl);
    }
    for k in 0..blob.len(Tag::Active) {
        within(blob.ix(Tag::Active, k) < 6, Tag::Active)?;
    }
    // The torque problem.
    within(blob.len(Tag::Torque) == s.interest, Tag::Torque)?;
    within(blob.len(Tag::Wheels).is_multiple_of(3), Tag::Wheels)?;
    s.wheels = blob.len(Tag::Wheels) / 3;
    for k in 0..3 * s.wheels {
        let c = blob.u(Tag::Wheels, k);
        within(
            (c as usize) < s.interest || (k % 3 == 2 && c == NONE),
            Tag::Wheels,
        )?;
    }
    s.motors = blob.len(Tag::Motors);
    within(blob.len(Tag::Limits) == s.motors, Tag::Limits)?;
    for k in 0..s.motors {
        within(blob.ix(Tag::Motors, k) < s.interest, Tag::Motors)?;
        within(!(blob.f(Tag::Limits, k) <= 0.0), Tag::Limits)?;
    }
    // The LP: per wheel two slip rows and a normal-force row, two rows per motor and per free
    // unknown's box, and the lower bound of the level variable.
    s.lp_rows = 3 * s.wheels + 2 * s.motors + 2 * s.interest + 1;
    let n = s.interest + 1;
    s.tableau = (n + 1) * (s.lp_rows + n + 1);
    // The closure tapes.
    let words = LOOP_WORDS;
    within(blob.len(Tag::Loops).is_multiple_of(words), Tag::Loops)?;
    for g in 0..blob.len(Tag::Loops) / words {
        let at = words * g;
        let (i0, il) = range(blob, Tag::Loops, at, Tag::LoopInit)?;
        let (c0, cl) = range(blob, Tag::Loops, at + 2, Tag::LoopCode)?;
        let (o0, ol) = range(blob, Tag::Loops, at + 4, Tag::LoopOut)?;
        let equations = blob.ix(Tag::Loops, at + 6);
        let (v0, vl) = range(blob, Tag::Loops, at + 7, Tag::LoopVars)?;
        let (d0, dl) = range(blob, Tag::Loops, at + 9, Tag::LoopVars)?;
        within(
            c0.is_multiple_of(4)
                && cl.is_multiple_of(4)
                && equations * (1 + vl) <= ol
                && i0 <= blob.len(Tag::LoopInit)
                && dl <= vl,
            Tag::Loops,
        )?;
        for k in 0..vl {
            within(blob.ix(Tag::LoopVars, v0 + k) < s.states, Tag::LoopVars)?;
        }
        for k in 0..dl {
            within(blob.ix(Tag::LoopVars, d0 + k) < vl, Tag::LoopVars)?;
        }
        check_tape(
            blob,
            (Tag::LoopCode, c0, cl / 4),
            (Tag::LoopOut, o0, ol),
            il,
        )?;
        s.loop_regs += il;
        s.loop_outputs = s.loop_outputs.max(ol);
        s.loop_dependent = s.loop_dependent.max(dl);
    }
    Ok(s)
}
