//! One control step: the state's closure checked, the coefficients evaluated, `M U = R`
//! reduced and solved for its free unknowns, then the least slip ratio `max_i |T_i| / N_i`
//! over the torques within their limits that keep every wheel loaded (`N_i >= n_min`), by
//! Dinkelbach iterations on level LPs, and a certificate: a dual solution proving that no
//! torques reach a ratio below the lower end of the interval.
//!
//! A level LP at ratio `t` with weights `w_i > 0`, over the free unknowns `z` and a level `s`:
//! `min s` subject to `±T_i(z) - t N_i(z) <= w_i s`, `N_i(z) >= n_min`, `|m_j(z)| <= L_j`,
//! `|z_k| <= X_k` (the free unknown's limit, or the blob's box) and `s >= -S`. At `t` the ratio
//! of a point `z_k` and `w_i = N_i(z_k)`, its solution has a lower ratio unless `s = 0`
//! (Dinkelbach's step). Below the optimum, `s > 0`: the LP's multipliers `y >= 0` give, for
//! every feasible point in the box, `s >= -b·y - Σ_j |ρ_j| X_j` with `ρ = Aᵀ y + e_s`, and a
//! positive bound proves that ratio `t` is out of reach.

use crate::blob::{Blob, Tag};
use crate::layout::{Meta, Reals, Sizes};
use crate::lp::{self, Lp, LpStatus};
use crate::{Report, Status, Work};

/// Dinkelbach iterations at most (each one LP; they converge superlinearly, in 2-4 steps on
/// the shipped rovers).
pub const MAX_ITERATIONS: usize = 25;

/// A slip ratio this small is certified by the trivial bound 0 (the interval's width).
pub const ZERO_RATIO: f64 = 1e-12;

/// The affine form of column `c` (offset, then `d` coefficients) at `z`.
fn at(affine: &[f64], nu: usize, c: usize, z: &[f64]) -> f64 {
    let form = &affine[c * (nu + 1)..(c + 1) * (nu + 1)];
    form[0] + form[1..].iter().zip(z).map(|(a, b)| a * b).sum::<f64>()
}

/// The columns of wheel `i`: normal, tangential.
fn wheel(blob: &Blob, i: usize) -> (usize, usize) {
    (blob.ix(Tag::Wheels, 3 * i), blob.ix(Tag::Wheels, 3 * i + 1))
}

/// The slip ratio at `z`, or infinity where a wheel is not loaded.
fn ratio(blob: &Blob, s: &Sizes, affine: &[f64], z: &[f64]) -> f64 {
    let mut worst = 0.0f64;
    for i in 0..s.wheels {
        let (nc, tc) = wheel(blob, i);
        let (n, t) = (at(affine, s.interest, nc, z), at(affine, s.interest, tc, z));
        if !(n > 0.0) {
            return f64::INFINITY;
        }
        worst = worst.max(libm::fabs(t) / n);
    }
    worst
}

/// Where the level LP's rows come from: its level, its weights (`None` for all 1) and the
/// box on the level variable.
struct Level<'z> {
    t: f64,
    weights_at: Option<&'z [f64]>,
    s_box: f64,
}

/// The motor whose torque is free unknown `k`, if it is one.
fn free_motor(blob: &Blob, s: &Sizes, free: &[f64], k: usize) -> Option<usize> {
    let c = free[k] as usize;
    (0..s.motors).find(|&j| blob.ix(Tag::Motors, j) == c)
}

/// The bound on free unknown `k` (its motor's limit, or the blob's box).
fn free_bound(blob: &Blob, s: &Sizes, free: &[f64], k: usize) -> f64 {
    let z_box = blob.f(Tag::Reals, Reals::ZBox as usize);
    free_motor(blob, s, free, k).map_or(z_box, |j| blob.f(Tag::Limits, j).min(z_box))
}

/// Appends row `rows` to the level LP: `fill` writes its coefficients over the free unknowns,
/// then the level's coefficient and the right-hand side, the whole row scaled to unit norm.
/// Generic in `fill` (inlined per row kind): a closure called per coefficient through `dyn`
/// was a tenth of a step's instructions.
fn push(
    lp: &mut Lp,
    rows: &mut usize,
    d: usize,
    (level_coef, rhs): (f64, f64),
    fill: impl FnOnce(&mut [f64]),
) {
    let n = d + 1;
    let row = &mut lp.a[*rows * n..(*rows + 1) * n];
    fill(&mut row[..d]);
    row[d] = level_coef;
    let norm = libm::sqrt(row.iter().map(|x| x * x).sum::<f64>());
    let scale = if norm > 0.0 { 1.0 / norm } else { 1.0 };
    for x in row.iter_mut() {
        *x *= scale;
    }
    lp.b[*rows] = rhs * scale;
    *rows += 1;
}

/// Writes the level LP into `lp` (rows scaled to unit norm); returns its row count.
fn level_lp(
    blob: &Blob,
    s: &Sizes,
    affine: &[f64],
    free: &[f64],
    d: usize,
    level: &Level,
    lp: &mut Lp,
) -> usize {
    let nu = s.interest;
    let n_min = blob.f(Tag::Reals, Reals::NMin as usize);
    let mut rows = 0;
    let form = |c: usize| &affine[c * (nu + 1)..(c + 1) * (nu + 1)];
    let t = level.t;
    for i in 0..s.wheels {
        let (nc, tc) = wheel(blob, i);
        let (fn_, ft) = (form(nc), form(tc));
        let w = match level.weights_at {
            Some(z) => at(affine, nu, nc, z).max(n_min),
            None => 1.0,
        };
        let (fn_, n0, ft, t0) = (&fn_[1..], fn_[0], &ft[1..], ft[0]);
        push(lp, &mut rows, d, (-w, -(t0 - t * n0)), |row| {
            for ((x, a), b) in row.iter_mut().zip(ft).zip(fn_) {
                *x = a - t * b;
            }
        });
        push(lp, &mut rows, d, (-w, t0 + t * n0), |row| {
            for ((x, a), b) in row.iter_mut().zip(ft).zip(fn_) {
                *x = -a - t * b;
            }
        });
        push(lp, &mut rows, d, (0.0, n0 - n_min), |row| {
            for (x, b) in row.iter_mut().zip(fn_) {
                *x = -b;
            }
        });
    }
    for j in 0..s.motors {
        let limit = blob.f(Tag::Limits, j);
        if !limit.is_finite() {
            continue;
        }
        let fm = form(blob.ix(Tag::Motors, j));
        push(lp, &mut rows, d, (0.0, limit - fm[0]), |row| {
            row.copy_from_slice(&fm[1..=d]);
        });
        push(lp, &mut rows, d, (0.0, limit + fm[0]), |row| {
            for (x, a) in row.iter_mut().zip(&fm[1..]) {
                *x = -a;
            }
        });
    }
    // The box on the free unknowns, where a motor's limit rows (the same rows, for a free
    // torque) do not already bound them.
    let z_box = blob.f(Tag::Reals, Reals::ZBox as usize);
    for k in 0..d {
        let x = free_bound(blob, s, free, k);
        if x < z_box && free_motor(blob, s, free, k).is_some() {
            continue;
        }
        for sign in [1.0, -1.0] {
            push(lp, &mut rows, d, (0.0, x), |row| {
                row.fill(0.0);
                row[k] = sign;
            });
        }
    }
    push(lp, &mut rows, d, (-1.0, level.s_box), |row| row.fill(0.0));
    rows
}

/// The lower bound on the level LP's objective that its multipliers prove over the box.
fn proven_bound(
    blob: &Blob,
    s: &Sizes,
    free: &[f64],
    lp: &Lp,
    rows: usize,
    d: usize,
    s_box: f64,
) -> f64 {
    let n = d + 1;
    let mut bound = 0.0;
    for i in 0..rows {
        bound -= lp.b[i] * lp.y[i];
    }
    for j in 0..n {
        let mut rho = if j == d { 1.0 } else { 0.0 };
        for i in 0..rows {
            rho += lp.a[i * n + j] * lp.y[i];
        }
        let x = if j == d {
            s_box
        } else {
            free_bound(blob, s, free, j)
        };
        bound -= libm::fabs(rho) * x;
    }
    bound
}

/// The least slip ratio over the solution space in `w.affine` (dimension `d`), into
/// `w.zbest`; the report's status, interval and LP count.
///
/// With `hint`, the ratio of the optimum of a problem next to this one (the previous
/// linearisation of its rolling torques, its point in `w.zbest`): where that point is not
/// valid here (a wheel at `n_min` there is just below it here), the first LP is at a level
/// just above `hint`, weighted at that point, instead of at level 0: a point next to the
/// optimum, not one of the least torques (a dozen Dinkelbach steps fewer in a state whose
/// optimum has a wheel at `n_min`).
pub fn optimise(
    blob: &Blob,
    s: &Sizes,
    w: &mut Work,
    d: usize,
    budget: u32,
    hint: Option<f64>,
) -> Report {
    let mut report = Report::failed(Status::Failed);
    let gap = blob.f(Tag::Reals, Reals::Gap as usize);
    let Work {
        space,
        lp,
        zbest,
        start,
        ..
    } = w;
    let (affine, free) = (&*space.affine, &*space.free);
    let mut level = Level {
        t: 0.0,
        weights_at: None,
        s_box: 1.0,
    };
    // The last step's answer, where it is still valid here, is the first point (and its LP
    // basis the first basis); otherwise the LP at level 0 gives one.
    let warm = *start == Some(d) && valid(blob, s, affine, &zbest[..d]);
    if !warm {
        let near = hint.filter(|h| *start == Some(d) && h.is_finite());
        let rows = match near {
            Some(h) => level_lp(
                blob,
                s,
                affine,
                free,
                d,
                &Level {
                    t: h * (1.0 + gap),
                    weights_at: Some(&zbest[..d]),
                    s_box: 1.0 + 10.0 * h,
                },
                lp,
            ),
            None => level_lp(blob, s, affine, free, d, &level, lp),
        };
        report.lps += 1;
        match lp::solve(lp, rows, d + 1, near.is_some()) {
            LpStatus::Optimal => {}
            LpStatus::Infeasible => return Report::failed(Status::Infeasible),
            _ => return report,
        }
        zbest[..d].copy_from_slice(&lp.x[..d]);
    }
    let mut upper = ratio(blob, s, affine, &zbest[..d]);
    if !upper.is_finite() {
        return report;
    }
    report.status = Status::Uncertified;
    report.upper = upper;
    report.lower = 0.0;
    // Dinkelbach steps at a level just below the best ratio found, `t = upper (1 - gap)`:
    // each LP either proves that level out of reach (the certificate) or, its level value
    // negative, gives torques of a ratio below it (the next step). Where the LPs stop
    // improving without a proof (rounding at the optimum), the gap widens a hundredfold, twice.
    let s_box = 1.0 + 10.0 * upper;
    let mut widen = 1.0;
    for _ in 0..MAX_ITERATIONS {
        // A ratio within rounding of zero needs no level (see below); the step's LP budget
        // spent: the best torques found, uncertified.
        if upper <= ZERO_RATIO || report.lps >= budget {
            break;
        }
        let t = upper * (1.0 - gap * widen);
        let weights = &zbest[..d];
        level = Level {
            t,
            weights_at: Some(weights),
            s_box,
        };
        let rows = level_lp(blob, s, affine, free, d, &level, lp);
        report.lps += 1;
        if lp::solve(lp, rows, d + 1, true) != LpStatus::Optimal {
            break;
        }
        if proven_bound(blob, s, free, lp, rows, d, s_box) > 0.0 {
            report.lower = t;
            report.upper = upper;
            report.certified = true;
            report.status = Status::Optimal;
            break;
        }
        let next = ratio(blob, s, affine, &lp.x[..d]);
        // A step that gains less than the gap is rounding at the optimum, not progress: it is
        // kept, and the level widens (so that such steps cannot spend the iterations).
        let stalled = next >= upper * (1.0 - gap * widen);
        if next < upper {
            upper = next;
            zbest[..d].copy_from_slice(&lp.x[..d]);
        }
        if stalled {
            if widen >= 1e4 {
                break;
            }
            widen *= 100.0;
        }
    }
    // A ratio within rounding of zero (flat ground, no traction needed), found first or by a
    // level: 0 bounds every ratio, and the interval is that narrow.
    if upper <= ZERO_RATIO {
        report.status = Status::Optimal;
        report.certified = true;
        report.lower = 0.0;
    }
    report.upper = upper;
    report
}

/// Checks that the unknowns of interest at `z` keep every wheel loaded and every motor within
/// its limit (the last check before torques leave the allocator), to the LPs' accuracy: 1e-9
/// of the largest normal force (or of 1 N) below `n_min`, 1e-9 of the limit above it.
pub fn valid(blob: &Blob, s: &Sizes, affine: &[f64], z: &[f64]) -> bool {
    let nu = s.interest;
    let n_min = blob.f(Tag::Reals, Reals::NMin as usize);
    let normal = |i: usize| at(affine, nu, wheel(blob, i).0, z);
    let scale = (0..s.wheels).fold(1.0f64, |m, i| m.max(libm::fabs(normal(i))));
    let loaded = (0..s.wheels).all(|i| normal(i) >= n_min - 1e-9 * scale);
    let limited = (0..s.motors).all(|j| {
        let limit = blob.f(Tag::Limits, j);
        !(libm::fabs(at(affine, nu, blob.ix(Tag::Motors, j), z)) > limit + 1e-9 * limit.max(1.0))
    });
    loaded && limited
}

/// The normal force at `z` of the contact of rolling-resistance input `r`.
pub fn rolling_normal(blob: &Blob, s: &Sizes, affine: &[f64], z: &[f64], r: usize) -> f64 {
    at(affine, s.interest, blob.ix(Tag::RollingNormal, r), z)
}

/// The torques and normal forces at `z`.
pub fn write_out(
    blob: &Blob,
    s: &Sizes,
    affine: &[f64],
    z: &[f64],
    torques: &mut [f64],
    normals: &mut [f64],
) {
    for (j, t) in torques.iter_mut().enumerate().take(s.motors) {
        *t = at(affine, s.interest, blob.ix(Tag::Motors, j), z);
    }
    for (i, n) in normals.iter_mut().enumerate().take(s.wheels) {
        *n = at(affine, s.interest, wheel(blob, i).0, z);
    }
}

/// Sets every tape's registers to their constants, once when the blob is loaded: the
/// coefficient tape's in `regs`, the closure tapes' one after the other in `loop_regs`.
pub fn init_registers(blob: &Blob, regs: &mut [f64], loop_regs: &mut [f64]) {
    crate::tape::init(blob, Tag::TapeInit, 0, regs);
    let mut base = 0;
    let words = crate::layout::LOOP_WORDS;
    for g in 0..blob.len(Tag::Loops) / words {
        let (i0, il) = (
            blob.ix(Tag::Loops, words * g),
            blob.ix(Tag::Loops, words * g + 1),
        );
        crate::tape::init(blob, Tag::LoopInit, i0, &mut loop_regs[base..base + il]);
        base += il;
    }
}

/// The coefficient tape at `input` (the state, then the rolling-resistance coefficients) into
/// `out`; false where a value is not finite or a geometric condition fails.
pub fn coefficients(
    blob: &Blob,
    s: &Sizes,
    input: &[f64],
    regs: &mut [f64],
    out: &mut [f64],
) -> bool {
    crate::tape::run(
        blob,
        Tag::TapeCode,
        0,
        blob.len(Tag::TapeCode) / 4,
        regs,
        input,
    );
    crate::tape::outputs(blob, Tag::TapeOut, 0, regs, out);
    let limit = blob.f(Tag::Reals, Reals::Degeneracy as usize);
    let cond = blob.ix(Tag::Meta, Meta::CondOut as usize);
    out.iter().all(|x| x.is_finite()) && out[cond..s.outputs].iter().all(|c| *c >= limit)
}

/// The motor columns' marker for the solution space.
pub fn is_torque(blob: &Blob, c: usize) -> bool {
    blob.u(Tag::Torque, c) == 1
}
