//! The state's kinematic loops: checked at every step, and closed on request
//! ([`crate::Allocator::close`]) from the independent angles, by Gauss-Newton on each loop
//! group's compiled residuals and Jacobian (the desktop's `LoopGroup::close`: the same
//! tapes, the same target and iteration cap, a backtracking step), so that a caller may give
//! only the angles its sensors measure.

use crate::blob::{Blob, Tag};
pub use crate::layout::LOOP_WORDS;
use crate::layout::Reals;
/// Largest residual of a closed loop, as the desktop's closure aims for.
pub const TARGET: f64 = 1e-12;
/// Gauss-Newton iterations per loop group at most.
pub const MAX_ITERATIONS: usize = 60;
/// Halvings of a step at most.
const BACKTRACK: usize = 30;

/// One loop group's places in the blob.
struct Group {
    regs: (usize, usize),
    code: (usize, usize),
    out: (usize, usize),
    equations: usize,
    vars: usize,
    dep: (usize, usize),
}

fn group(blob: &Blob, g: usize) -> Group {
    let q = |k: usize| blob.ix(Tag::Loops, LOOP_WORDS * g + k);
    Group {
        regs: (q(0), q(1)),
        code: (q(2), q(3)),
        out: (q(4), q(5)),
        equations: q(6),
        vars: q(7),
        dep: (q(9), q(10)),
    }
}

/// Evaluates group `g`'s tape at `state` into `out` (its first outputs: the residuals, then,
/// as far as `out` reaches, the Jacobian's columns); returns the largest residual (NaN
/// propagates as infinity).
fn evaluate(blob: &Blob, g: &Group, state: &[f64], regs: &mut [f64], out: &mut [f64]) -> f64 {
    crate::tape::run(blob, Tag::LoopCode, g.code.0, g.code.1 / 4, regs, state);
    let len = g.out.1.min(out.len());
    let out = &mut out[..len];
    crate::tape::outputs(blob, Tag::LoopOut, g.out.0, regs, out);
    out[..g.equations].iter().fold(0.0f64, |m, r| {
        let r = libm::fabs(*r);
        if r.is_nan() { f64::INFINITY } else { m.max(r) }
    })
}

/// The loop groups one after the other: `f(group, its registers)`; false as soon as `f` is.
fn each_group(
    blob: &Blob,
    regs: &mut [f64],
    mut f: impl FnMut(&Group, &mut [f64]) -> bool,
) -> bool {
    let mut base = 0;
    for g in 0..blob.len(Tag::Loops) / LOOP_WORDS {
        let grp = group(blob, g);
        let regs = &mut regs[base..base + grp.regs.1];
        base += grp.regs.1;
        if !f(&grp, regs) {
            return false;
        }
    }
    true
}

/// Whether every loop group's residuals at `state` are within the blob's tolerance.
pub fn closed(blob: &Blob, state: &[f64], regs: &mut [f64], out: &mut [f64]) -> bool {
    let tol = blob.f(Tag::Reals, Reals::ClosureTolerance as usize);
    each_group(blob, regs, |g, regs| {
        evaluate(blob, g, state, regs, &mut out[..g.equations]) <= tol
    })
}

/// Solves every loop group's dependent angles in `state` (from their values there); false
/// where a group does not close (a dead point, angles out of reach), `state` then holding the
/// best angles found. `scratch` holds `d² + 3 d` values for the largest group's `d` dependent
/// angles.
pub fn close(
    blob: &Blob,
    state: &mut [f64],
    regs: &mut [f64],
    out: &mut [f64],
    scratch: &mut [f64],
) -> bool {
    each_group(blob, regs, |g, regs| {
        close_group(blob, g, state, regs, out, scratch)
    })
}

fn close_group(
    blob: &Blob,
    g: &Group,
    state: &mut [f64],
    regs: &mut [f64],
    out: &mut [f64],
    scratch: &mut [f64],
) -> bool {
    let (m, n) = (g.equations, g.dep.1);
    let dep = |k: usize| blob.ix(Tag::LoopVars, g.dep.0 + k);
    let var = |p: usize| blob.ix(Tag::LoopVars, g.vars + p);
    let (normal, rest) = scratch.split_at_mut(n * n);
    let (rhs, rest) = rest.split_at_mut(n);
    let (start, step) = rest.split_at_mut(n);
    let mut norm = evaluate(blob, g, state, regs, out);
    for _ in 0..MAX_ITERATIONS {
        if norm <= TARGET {
            return true;
        }
        if !norm.is_finite() {
            return false;
        }
        // The normal equations of the dependent angles' columns: J'J step = J'r.
        let column = |k: usize| &out[m + dep(k) * m..m + (dep(k) + 1) * m];
        for a in 0..n {
            rhs[a] = column(a).iter().zip(&out[..m]).map(|(x, r)| x * r).sum();
            for b in 0..n {
                normal[a * n + b] = column(a).iter().zip(column(b)).map(|(x, y)| x * y).sum();
            }
        }
        if !solve(normal, rhs, n, step) {
            return false;
        }
        for k in 0..n {
            start[k] = state[var(dep(k))];
        }
        let mut t = 1.0;
        let mut improved = false;
        for _ in 0..BACKTRACK {
            for k in 0..n {
                state[var(dep(k))] = start[k] - t * step[k];
            }
            let trial = evaluate(blob, g, state, regs, out);
            if trial < norm {
                norm = trial;
                improved = true;
                break;
            }
            t *= 0.5;
        }
        if !improved {
            for k in 0..n {
                state[var(dep(k))] = start[k];
            }
            return false;
        }
    }
    norm <= TARGET
}

/// Solves the `n x n` system `a x = b` by Gaussian elimination with partial pivoting (`a`,
/// `b` overwritten); false where a pivot vanishes (a dead point).
fn solve(a: &mut [f64], b: &mut [f64], n: usize, x: &mut [f64]) -> bool {
    let scale = a[..n * n].iter().fold(0.0f64, |m, v| m.max(libm::fabs(*v)));
    for k in 0..n {
        let p = (k..n).fold(k, |p, i| {
            if libm::fabs(a[i * n + k]) > libm::fabs(a[p * n + k]) {
                i
            } else {
                p
            }
        });
        if !(libm::fabs(a[p * n + k]) > 1e-14 * scale) {
            return false;
        }
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
            b.swap(k, p);
        }
        for i in k + 1..n {
            let f = a[i * n + k] / a[k * n + k];
            for j in k..n {
                a[i * n + j] -= f * a[k * n + j];
            }
            b[i] -= f * b[k];
        }
    }
    for k in (0..n).rev() {
        let s: f64 = (k + 1..n).map(|j| a[k * n + j] * x[j]).sum();
        x[k] = (b[k] - s) / a[k * n + k];
    }
    true
}
