//! Rolling resistance in a step: the Hertz-Foeppl torque `base N^1.5` of each contact with
//! rolling data, linearised as `rho N` with `rho = base sqrt(n)` at normal forces `n`, until
//! the optimum's normal forces are those the linearisation was made at.
//!
//! The coefficients `rho` are the coefficient tape's inputs after the state, and each enters
//! `M U = R` only in its contact's normal-force column, linearly (the rolling torque is a
//! couple on the wheel, proportional to its normal force; the loop elimination's reflections
//! depend on the chord columns alone): so a step that needs a second linearisation reduces
//! once more, every `rho` one higher, and each later system is the first with those columns
//! moved along their images, instead of the tape and the reduction once per linearisation
//! (they are most of a linearisation's work). Where anything else differs between the two
//! reductions, each linearisation reduces in full.

use crate::blob::{Blob, Tag};
use crate::layout::{Reals, Sizes};
use crate::{Report, Status, Work, allocate};

/// Rolling-resistance linearisations a step makes at most (the desktop's default cap).
pub const MAX_LINEARISATIONS: u32 = 30;

/// A linearisation has converged when the normal forces of its optimum differ from those it
/// was made at by at most this, relative to the largest normal force (or `n_min`): tighter
/// than the desktop's default (1e-6), so that the fixed point is the desktop's to 1e-9.
pub const ROLLING_TOLERANCE: f64 = 1e-9;

/// The reduced system of a step's first linearisation and the images of the rolling columns.
pub struct Images<'m> {
    /// `M(rho_0)`, row-major, `reduced x interest`.
    pub m: &'m mut [f64],
    /// `R` (which `rho` does not change).
    pub r: &'m mut [f64],
    /// `rho_0`, the first linearisation's coefficients.
    pub at: &'m mut [f64],
    /// Per row, per rolling input `k`, `M(rho_0 + 1) - M(rho_0)` in its normal-force column.
    pub slopes: &'m mut [f64],
}

/// Writes `rho_k = base_k sqrt(n_k)` at the normal forces `linearised_at` into the tape's
/// inputs after the state.
fn set_coefficients(blob: &Blob, s: &Sizes, w: &mut Work) {
    for k in 0..s.rolling {
        let base = blob.f(Tag::RollingBase, k);
        w.input[s.states + k] = base * libm::sqrt(w.linearised_at[k].max(0.0));
    }
}

/// After the first linearisation (whose `rows` reduced rows are still in `w.reduce`, at the
/// coefficients in `w.images.at`): keeps them, reduces again with every coefficient one
/// higher, and keeps the rolling columns' images. `Some(rows)` when everything else is the
/// same in both (the system is affine in `rho`, as it should be); `None` when not (each
/// linearisation then reduces in full); `Err` when the state is refused. The tape's inputs are
/// left at the next linearisation's coefficients.
fn images(blob: &Blob, s: &Sizes, w: &mut Work, rows: usize) -> Result<Option<usize>, Status> {
    let nu = s.interest;
    w.images.m[..rows * nu].copy_from_slice(&w.reduce.m[..rows * nu]);
    w.images.r[..rows].copy_from_slice(&w.reduce.r[..rows]);
    for k in 0..s.rolling {
        w.input[s.states + k] = w.images.at[k] + 1.0;
    }
    let probe = crate::reduced(blob, s, w);
    set_coefficients(blob, s, w);
    if probe? != rows || w.reduce.r[..rows] != w.images.r[..rows] {
        return Ok(None);
    }
    // Per row: each rolling column's image taken out (the moved row then overwritten by
    // `at_coefficients`), the rest must be the first's.
    for i in 0..rows {
        let moved = &mut w.reduce.m[i * nu..(i + 1) * nu];
        let first = &w.images.m[i * nu..(i + 1) * nu];
        for k in 0..s.rolling {
            let c = blob.ix(Tag::RollingNormal, k);
            w.images.slopes[i * s.rolling + k] = moved[c] - first[c];
            moved[c] = first[c];
        }
        if moved != first {
            return Ok(None);
        }
    }
    Ok(Some(rows))
}

/// `M(rho)`: the first linearisation's with each rolling column moved by `rho_k - rho_0k`
/// times its image, and `R`, into `w.reduce` (from the coefficients in the tape's inputs).
fn at_coefficients(blob: &Blob, s: &Sizes, w: &mut Work, rows: usize) {
    let nu = s.interest;
    w.reduce.m[..rows * nu].copy_from_slice(&w.images.m[..rows * nu]);
    w.reduce.r[..rows].copy_from_slice(&w.images.r[..rows]);
    for k in 0..s.rolling {
        let c = blob.ix(Tag::RollingNormal, k);
        let step = w.input[s.states + k] - w.images.at[k];
        for i in 0..rows {
            w.reduce.m[i * nu + c] += step * w.images.slopes[i * s.rolling + k];
        }
    }
}

/// A step with rolling resistance: linearised at the normal forces of the last
/// linearisation's optimum (at none the first time, or at the last step's where the state is
/// near it), until they are those it was made at; halfway steps once the change stops
/// shrinking (an optimum jumping between two vertices); each linearisation after the first
/// starts next to the last one's optimum. The answer is the last linearisation's, certified
/// as the desktop's is: for the torque linearised at its own normal forces. One that does not
/// converge within [`MAX_LINEARISATIONS`] or the step's LP budget is `Uncertified` (its
/// torques balance its last linearisation).
pub(crate) fn rolling(blob: &Blob, s: &Sizes, w: &mut Work, budget: u32) -> Report {
    if !w.rolling_warm {
        w.linearised_at.fill(0.0);
    }
    w.rolling_warm = false;
    let n_min = blob.f(Tag::Reals, Reals::NMin as usize);
    let (mut lps, mut previous_change, mut damping) = (0, f64::INFINITY, false);
    let mut report = Report::failed(Status::Failed);
    // The first linearisation's rows, and (from the second on) whether the later ones move
    // its rolling columns (`Some(Some(rows))`) or reduce in full (`Some(None)`).
    let (mut first_rows, mut affine) = (0, None);
    for k in 0..MAX_LINEARISATIONS {
        set_coefficients(blob, s, w);
        let step = match (k, affine) {
            (0, _) => crate::reduced(blob, s, w).inspect(|&rows| {
                first_rows = rows;
                w.images
                    .at
                    .copy_from_slice(&w.input[s.states..s.states + s.rolling]);
            }),
            (_, None) => images(blob, s, w, first_rows).and_then(|found| {
                affine = Some(found);
                match found {
                    Some(rows) => {
                        at_coefficients(blob, s, w, rows);
                        Ok(rows)
                    }
                    None => crate::reduced(blob, s, w),
                }
            }),
            (_, Some(Some(rows))) => {
                at_coefficients(blob, s, w, rows);
                Ok(rows)
            }
            (_, Some(None)) => crate::reduced(blob, s, w),
        };
        let rows = match step {
            Ok(rows) => rows,
            Err(status) => return Report::failed(status),
        };
        // After the first, each starts next to the last one's optimum.
        let hint = (k > 0).then_some(report.upper);
        report = crate::solved(blob, s, w, rows, budget.saturating_sub(lps), hint);
        lps += report.lps;
        report.lps = lps;
        report.linearisations = k + 1;
        if !matches!(report.status, Status::Optimal | Status::Uncertified) {
            return report;
        }
        let (mut change, mut scale) = (0.0f64, n_min);
        for r in 0..s.rolling {
            let n = allocate::rolling_normal(blob, s, w.space.affine, w.zbest, r);
            change = change.max(libm::fabs(n - w.linearised_at[r]));
            scale = scale.max(n);
        }
        change /= scale;
        if change <= ROLLING_TOLERANCE {
            w.rolling_warm = true;
            return report;
        }
        if lps >= budget {
            break;
        }
        damping |= k >= 2 && change > 0.5 * previous_change;
        previous_change = change;
        for r in 0..s.rolling {
            let n = allocate::rolling_normal(blob, s, w.space.affine, w.zbest, r);
            let at = &mut w.linearised_at[r];
            *at = if damping { 0.5 * (*at + n) } else { n };
        }
    }
    report.status = Status::Uncertified;
    report.certified = false;
    report.lower = 0.0;
    report
}
