//! The numeric reduction per step, `M U = R` from the tape's outputs: the subtree
//! accumulation along the spanning tree, the reduced rows (a joint's free axis, the root's
//! global balance), and the loop groups' column-pivoted Householder elimination of their
//! chord unknowns. The same arithmetic as the desktop's `reduction/numeric.rs`, over the
//! blob's index maps, into dense caller-owned buffers.

use crate::blob::{Blob, NONE, Tag};
use crate::layout::{Meta, PART_WORDS, Sizes};

/// The buffers of a reduction.
pub struct Buffers<'m> {
    /// Accumulated wrenches, six per slot.
    pub acc: &'m mut [f64],
    /// Accumulated constants, six per part position.
    pub acc_const: &'m mut [f64],
    /// `M`, row-major, `reduced x interest`.
    pub m: &'m mut [f64],
    /// `R`.
    pub r: &'m mut [f64],
    /// A loop block, column-major.
    pub block: &'m mut [f64],
    /// The Householder vector.
    pub v: &'m mut [f64],
    /// The chords' pivot order (small integers held as `f64`: the working memory is one
    /// caller-provided `f64` array).
    pub perm: &'m mut [f64],
    /// One row over every unknown.
    pub row: &'m mut [f64],
}

/// Word `i` of a section's bytes (see [`Blob::section`]); `NONE` outside it.
#[inline]
fn word(bytes: &[u8], i: usize) -> usize {
    match bytes.get(4 * i..4 * i + 4) {
        Some(w) => u32::from_le_bytes([w[0], w[1], w[2], w[3]]) as usize,
        None => NONE as usize,
    }
}

fn vec3(v: &[f64], i: usize) -> [f64; 3] {
    [v[i], v[i + 1], v[i + 2]]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Adds the wrench `w` (moment about a point at `d` from the target's reference point) to
/// `target`, moving its moment there.
fn add_shifted(target: &mut [f64], w: &[f64; 6], d: [f64; 3]) {
    let m = cross(d, [w[0], w[1], w[2]]);
    for k in 0..3 {
        target[k] += w[k];
        target[k + 3] += w[k + 3] + m[k];
    }
}

/// Reduces the tape outputs `out` into `b.m` and `b.r`; returns the number of rows of `M`.
pub fn reduce(blob: &Blob, s: &Sizes, out: &[f64], b: &mut Buffers) -> usize {
    let meta = |m: Meta| blob.ix(Tag::Meta, m as usize);
    let (com_out, joint_out) = (meta(Meta::ComOut), meta(Meta::JointOut));
    let (parts, own, children, maps, offsets) = (
        blob.section(Tag::Parts),
        blob.section(Tag::Own),
        blob.section(Tag::Children),
        blob.section(Tag::Maps),
        blob.section(Tag::AccOffset),
    );
    let part = |pos: usize, k: usize| word(parts, pos * PART_WORDS + k);
    let com = |pos: usize| vec3(out, com_out + 3 * part(pos, 0));
    let acc = &mut b.acc[..6 * s.slots];
    acc.fill(0.0);
    for pos in (0..s.parts).rev() {
        let base = word(offsets, pos);
        let (o0, ol) = (part(pos, 5), part(pos, 6));
        for k in (0..ol).step_by(2) {
            let (o, slot) = (word(own, o0 + k), word(own, o0 + k + 1));
            let target = &mut acc[6 * (base + slot)..6 * (base + slot) + 6];
            for (t, x) in target.iter_mut().zip(&out[o..o + 6]) {
                *t += x;
            }
        }
        let mut cst = [0.0; 6];
        cst.copy_from_slice(&out[part(pos, 1)..part(pos, 1) + 6]);
        let cp = com(pos);
        let (h0, hl) = (part(pos, 7), part(pos, 8));
        for k in (0..hl).step_by(2) {
            let (child, map) = (word(children, h0 + k), word(children, h0 + k + 1));
            let d = sub(com(child), cp);
            let child_base = word(offsets, child);
            // The child's slots lie after the parent's (children come later in breadth-first
            // order): split once, then move each slot into its place.
            let (mine, theirs) = acc.split_at_mut(6 * child_base);
            let child_cols = part(child, 4);
            for (cs, w) in theirs[..6 * child_cols].chunks_exact(6).enumerate() {
                let target = word(maps, map + cs);
                if target == NONE as usize {
                    continue;
                }
                let mut wrench = [0.0; 6];
                wrench.copy_from_slice(w);
                let t = 6 * (base + target);
                add_shifted(&mut mine[t..t + 6], &wrench, d);
            }
            let mut w = [0.0; 6];
            w.copy_from_slice(&b.acc_const[6 * child..6 * child + 6]);
            add_shifted(&mut cst, &w, d);
        }
        b.acc_const[6 * pos..6 * pos + 6].copy_from_slice(&cst);
    }
    let nu = s.interest;
    b.row[..s.total].fill(0.0);
    let mut rows = 0;
    for k in 0..blob.len(Tag::Plain) {
        let ri = blob.ix(Tag::Plain, k);
        let cst = row_into(blob, out, (com_out, joint_out), ri, b);
        b.m[rows * nu..(rows + 1) * nu].copy_from_slice(&b.row[..nu]);
        b.r[rows] = -cst;
        clear_row(blob, ri, b.row);
        rows += 1;
    }
    let pool = |i: usize| blob.ix(Tag::GroupPool, i);
    for g in 0..blob.len(Tag::Groups) / 6 {
        let w = |k: usize| blob.ix(Tag::Groups, 6 * g + k);
        let ((r0, m), (c0, nc), (u0, nk)) = ((w(0), w(1)), (w(2), w(3)), (w(4), w(5)));
        let width = nc + nk + 1;
        for (i, ri) in (0..m).map(|i| (i, pool(r0 + i))) {
            let cst = row_into(blob, out, (com_out, joint_out), ri, b);
            for k in 0..nc {
                b.block[k * m + i] = b.row[pool(c0 + k)];
            }
            for k in 0..nk {
                b.block[(nc + k) * m + i] = b.row[pool(u0 + k)];
            }
            b.block[(width - 1) * m + i] = cst;
            clear_row(blob, ri, b.row);
        }
        let rank = eliminate(&mut b.block[..m * width], m, width, nc, b.perm, b.v);
        for i in rank..m {
            b.m[rows * nu..(rows + 1) * nu].fill(0.0);
            for k in 0..nk {
                b.m[rows * nu + pool(u0 + k)] = b.block[(nc + k) * m + i];
            }
            b.r[rows] = -b.block[(width - 1) * m + i];
            rows += 1;
        }
    }
    rows
}

/// Writes row `ri` (before the loops' elimination) over every unknown into `b.row` (whose
/// other entries stay zero); returns its constant.
fn row_into(
    blob: &Blob,
    out: &[f64],
    (com_out, joint_out): (usize, usize),
    ri: usize,
    b: &mut Buffers,
) -> f64 {
    let (kind, pos) = (blob.u(Tag::Rows, 4 * ri), blob.ix(Tag::Rows, 4 * ri + 1));
    let part = |k: usize| blob.ix(Tag::Parts, pos * PART_WORDS + k);
    let (c0, cl) = (part(3), part(4));
    let base = blob.ix(Tag::AccOffset, pos);
    let slot = |s: usize| {
        let mut w = [0.0; 6];
        w.copy_from_slice(&b.acc[6 * (base + s)..6 * (base + s) + 6]);
        w
    };
    if kind == 1 {
        let k = blob.ix(Tag::Rows, 4 * ri + 2);
        for s in 0..cl {
            b.row[blob.ix(Tag::Columns, c0 + s)] = slot(s)[k];
        }
        return b.acc_const[6 * pos + k];
    }
    let (joint, dof) = (
        blob.ix(Tag::Rows, 4 * ri + 2),
        blob.ix(Tag::Rows, 4 * ri + 3),
    );
    let j = joint_out + 12 * joint;
    let (o, e) = (vec3(out, j), vec3(out, j + 3 + 3 * (dof % 3)));
    let c = vec3(out, com_out + 3 * part(0));
    // The free twist about the subtree's reference point.
    let (omega, vel) = if dof >= 3 {
        (e, cross(e, sub(c, o)))
    } else {
        ([0.0; 3], e)
    };
    let power = |w: &[f64; 6]| dot(omega, [w[3], w[4], w[5]]) + dot(vel, [w[0], w[1], w[2]]);
    let (k0, kl) = (part(11), part(12));
    for k in 0..kl {
        let s = blob.ix(Tag::Kept, k0 + k);
        b.row[blob.ix(Tag::Columns, c0 + s)] = power(&slot(s));
    }
    let mut cst = [0.0; 6];
    cst.copy_from_slice(&b.acc_const[6 * pos..6 * pos + 6]);
    power(&cst)
}

/// Zeroes the entries [`row_into`] wrote for row `ri`.
fn clear_row(blob: &Blob, ri: usize, row: &mut [f64]) {
    let pos = blob.ix(Tag::Rows, 4 * ri + 1);
    let (c0, cl) = (
        blob.ix(Tag::Parts, pos * PART_WORDS + 3),
        blob.ix(Tag::Parts, pos * PART_WORDS + 4),
    );
    for s in 0..cl {
        row[blob.ix(Tag::Columns, c0 + s)] = 0.0;
    }
}

/// Column-pivoted Householder elimination of the first `nc` columns of the column-major
/// `m x width` block (applied to every column); returns the numerical rank (the desktop's
/// `householder_eliminate_in`, step for step).
fn eliminate(
    data: &mut [f64],
    m: usize,
    width: usize,
    nc: usize,
    perm: &mut [f64],
    v: &mut [f64],
) -> usize {
    for (k, p) in perm[..nc].iter_mut().enumerate() {
        *p = k as f64;
    }
    if m == 0 || nc == 0 {
        return 0;
    }
    let col_norm2 = |data: &[f64], c: usize, from: usize| -> f64 {
        data[c * m + from..(c + 1) * m].iter().map(|x| x * x).sum()
    };
    let mut scale = 0.0f64;
    for c in 0..nc {
        scale = scale.max(col_norm2(data, c, 0));
    }
    let tol = 1e-10 * libm::sqrt(scale).max(f64::MIN_POSITIVE);
    let mut rank = 0;
    for k in 0..nc.min(m) {
        let (mut best, mut norm2) = (k, -1.0);
        for c in k..nc {
            let n2 = col_norm2(data, perm[c] as usize, k);
            if n2 > norm2 {
                (best, norm2) = (c, n2);
            }
        }
        let norm = libm::sqrt(norm2.max(0.0));
        if norm <= tol {
            break;
        }
        perm.swap(k, best);
        let c = perm[k] as usize;
        let head = data[c * m + k];
        let alpha = if head > 0.0 { -norm } else { norm };
        v[k..m].copy_from_slice(&data[c * m + k..(c + 1) * m]);
        v[k] -= alpha;
        let vnorm2: f64 = v[k..m].iter().map(|x| x * x).sum();
        if vnorm2 > 0.0 {
            for j in 0..width {
                let col = &mut data[j * m + k..(j + 1) * m];
                let d: f64 = col.iter().zip(&v[k..m]).map(|(a, b)| a * b).sum();
                let f = 2.0 * d / vnorm2;
                if f != 0.0 {
                    for (a, b) in col.iter_mut().zip(&v[k..m]) {
                        *a -= f * b;
                    }
                }
            }
        }
        rank += 1;
    }
    rank
}
