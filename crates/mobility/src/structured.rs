//! The rank analysis by structure: the equilibrium matrix reduced along the spanning tree of the
//! parts, in time and memory linear in the number of parts.
//!
//! The equilibrium matrix `A` (one row block a part, one column a constrained joint axis) is
//! block-sparse along the part graph. Summing each part's equations over its subtree and
//! projecting the sum on the free axes of the tree joint above it eliminates the tree joints'
//! reactions: what is left is the compatibility matrix `K` of the loop-closing joints (chords)
//! over the tree's freedoms, with `rank A = rank K + (tree constraints)`, the same mobility and
//! the same self-stresses (a tree reaction follows from the wrench its subtree transmits). A
//! chord between two parts is split into two halves, one on each part, tied by an equality row
//! at the lowest common ancestor of its ends; then every column (half or ground joint) is seen
//! by the parts above only through the wrench it transmits.
//!
//! The parts are processed leaves first. Each part holds the columns passed up by its children
//! and its own halves; its rows are the tree joint's free axes (at the root: the whole rigid
//! motion) and the equality rows of the chords closing there. A small SVD splits its columns
//! into those pinned by its rows (they count in the rank), those no row above can see (a
//! self-stress: hyperstatism) and at most `dim + open chords` combinations passed up, all by
//! orthogonal changes of basis, so that the columns stay orthonormal. Two passes from the root
//! then give the support of the self-stresses (the redundant joints) and of the motions (the
//! moving parts). A tree part contributes nothing to the redundancy, and the work per part is
//! bounded by the number of chords that cross it.
//!
//! Complexity: O(n (d + c)³) for `n` parts in `d` dimensions with at most `c` chord axes open
//! across any tree joint; memory O(n (d + c)²) (with one wide matrix at a part with many
//! children). The rank decisions match the dense SVD's (`crate::dense`) whenever no singular
//! value lies near the threshold; the tests check both on every shipped model and on random
//! mechanisms.

use crate::{Column, MobilityError, RankFacts};
use faer::{Mat, MatRef};
use quasistatic_model::{Body, Dof, Model, Pose};

/// A chord half (or a ground joint's column) on one part: its wrench is `sign` times the
/// column's unit wrench, and `sign` is its coefficient in the chord's equality row.
#[derive(Debug, Clone, Copy)]
struct Half {
    column: usize,
    sign: f64,
}

/// What one part keeps after the upward pass (for the two downward passes).
struct Node {
    /// Local columns: the children's fronts in this order, then `own`.
    children: Vec<usize>,
    own: Vec<Half>,
    /// Offsets of the children's fronts among the local columns.
    offsets: Vec<usize>,
    /// Chords open among the local columns (sorted); those closing here; those passed up.
    open_in: Vec<usize>,
    closing: Vec<usize>,
    open_out: Vec<usize>,
    /// Signature of the local columns: transmitted wrench (`dim` rows) then the equality
    /// coefficients over `open_in`.
    sig: Mat<f64>,
    /// Free twists of the tree joint above (the identity at the root), unit columns.
    twists: Mat<f64>,
    /// Constrained wrenches of the tree joint above (empty at the root).
    wrenches: Mat<f64>,
    /// The local rows' SVD: `u` (full), the counted singular values, `v_r` (pinned columns).
    u: Mat<f64>,
    s_r: Vec<f64>,
    v_r: Mat<f64>,
    /// The columns passed up and their signature over `dim` + `open_out`.
    v_cont: Mat<f64>,
    front_sig: Mat<f64>,
}

/// The structured rank facts of the columns kept by `keep`.
pub(crate) fn facts(
    model: &Model,
    pose: &Pose,
    columns: &[Column],
    keep: &[bool],
    tol: f64,
    supports: bool,
) -> Result<RankFacts, MobilityError> {
    let rows_of = model.space().active_rows();
    let dim = rows_of.len();
    let n = model.parts().len();
    let tree = &model.tree();
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    for p in 0..n {
        if let Some(q) = tree.parent[p] {
            children[q.0].push(p);
        }
    }
    let tree_joint: Vec<Option<usize>> = tree.parent_joint.iter().map(|j| j.map(|j| j.0)).collect();
    let mut is_tree = vec![false; model.joints().len()];
    for j in tree_joint.iter().flatten() {
        is_tree[*j] = true;
    }
    // Own halves per part; kept constrained axes of each tree joint.
    let mut own: Vec<Vec<Half>> = vec![Vec::new(); n];
    let mut tree_kept: Vec<Vec<usize>> = vec![Vec::new(); model.joints().len()];
    for (k, col) in columns.iter().enumerate() {
        if !keep[k] {
            continue;
        }
        if is_tree[col.joint] {
            tree_kept[col.joint].push(k);
            continue;
        }
        let j = &model.joints()[col.joint];
        for (body, sign) in [(j.child, 1.0), (j.parent, -1.0)] {
            if let Body::Part(p) = body {
                own[p.0].push(Half { column: k, sign });
            }
        }
    }
    let is_chord = |k: usize| {
        let j = &model.joints()[columns[k].joint];
        j.parent != Body::Ground && j.child != Body::Ground
    };
    let thresholds = Thresholds::new(tol);
    let mut out = Counts::default();
    let mut nodes: Vec<Option<Node>> = (0..n).map(|_| None).collect();
    let root = tree.order.first().map(|p| p.0);
    for &p in tree.order.iter().rev() {
        let p = p.0;
        let (twists, wrenches) = match tree_joint[p] {
            None => (Mat::<f64>::identity(dim, dim), Mat::<f64>::zeros(dim, 0)),
            Some(j) => joint_frames(model, pose, j, &tree_kept[j], columns, rows_of),
        };
        let kids = std::mem::take(&mut children[p]);
        let kid_nodes: Vec<&Node> = kids
            .iter()
            .map(|c| {
                nodes[*c]
                    .as_ref()
                    .ok_or_else(|| internal("child before parent"))
            })
            .collect::<Result<_, _>>()?;
        let node = eliminate(
            kids.clone(),
            &kid_nodes,
            std::mem::take(&mut own[p]),
            twists,
            wrenches,
            columns,
            rows_of,
            &is_chord,
            Some(p) == root,
            &thresholds,
            &mut out,
        )?;
        nodes[p] = Some(node);
    }
    let nodes: Vec<Node> = nodes
        .into_iter()
        .map(|n| n.ok_or_else(|| internal("part outside the tree")))
        .collect::<Result<_, _>>()?;
    let mut facts = RankFacts {
        rank: 0,
        hyperstatism: out.finished,
        mobility: out.free_rows,
        column_redundant: vec![false; columns.len()],
        moving: vec![false; n],
        smallest: if out.counted {
            out.smallest
        } else {
            f64::INFINITY
        },
    };
    let kept = keep.iter().filter(|k| **k).count();
    facts.rank = kept - out.finished;
    if kept == 0 {
        facts.smallest = 1.0;
    }
    if supports && let Some(root) = root {
        self_stress_support(&nodes, root, dim, &tree_joint, &tree_kept, &mut facts)?;
        motion_support(&nodes, root, dim, &mut facts.moving)?;
    }
    Ok(facts)
}

fn internal(what: &'static str) -> MobilityError {
    MobilityError::Structure(what)
}

/// Running totals of the upward pass.
#[derive(Default)]
struct Counts {
    free_rows: usize,
    finished: usize,
    smallest: f64,
    counted: bool,
}

impl Counts {
    fn count(&mut self, s: &[f64], scale: f64) {
        for &x in s {
            let r = x / scale;
            if !self.counted || r < self.smallest {
                self.smallest = r;
            }
            self.counted = true;
        }
    }
}

/// Where a singular value counts as zero.
struct Thresholds {
    tol: f64,
}

impl Thresholds {
    fn new(tol: f64) -> Thresholds {
        Thresholds { tol }
    }

    /// The scale a local matrix's singular values are compared with: its largest, and at
    /// least 1 (the equilibrium matrix has unit columns, so its norm is at least 1).
    fn scale(&self, s: &[f64]) -> f64 {
        s.first().copied().unwrap_or(0.0).max(1.0)
    }

    fn rank(&self, s: &[f64]) -> usize {
        let limit = self.tol * self.scale(s);
        s.iter().take_while(|x| **x > limit).count()
    }
}

/// The free twists (unit columns) and the kept constrained wrenches of tree joint `j`; an axis
/// left out of the analysis counts as free.
fn joint_frames(
    model: &Model,
    pose: &Pose,
    j: usize,
    kept: &[usize],
    columns: &[Column],
    rows_of: &[usize],
) -> (Mat<f64>, Mat<f64>) {
    let dim = rows_of.len();
    let constrained: Vec<Dof> = kept.iter().map(|k| columns[*k].dof).collect();
    let free: Vec<Dof> = model
        .space_dofs()
        .iter()
        .copied()
        .filter(|d| !constrained.contains(d))
        .collect();
    let o = pose.joint_origin[j];
    let axes = &pose.joint_axes[j];
    let mut twists = Mat::<f64>::zeros(dim, free.len());
    for (c, d) in free.iter().enumerate() {
        let t = unit_twist(*d, o, axes);
        let norm = rows_of
            .iter()
            .map(|&r| t[r] * t[r])
            .sum::<f64>()
            .sqrt()
            .max(f64::MIN_POSITIVE);
        for (i, &r) in rows_of.iter().enumerate() {
            twists[(i, c)] = t[r] / norm;
        }
    }
    let mut wrenches = Mat::<f64>::zeros(dim, kept.len());
    for (c, k) in kept.iter().enumerate() {
        for (i, &r) in rows_of.iter().enumerate() {
            wrenches[(i, c)] = columns[*k].wrench[r];
        }
    }
    (twists, wrenches)
}

/// The twist (velocity of the body origin; angular velocity) of a unit motion along `dof` of a
/// joint with origin `o`: it does no work against the joint's other unit wrenches.
fn unit_twist(dof: Dof, o: [f64; 3], axes: &[[f64; 3]; 3]) -> [f64; 6] {
    let a = axes[dof.axis()];
    if dof.is_rotation() {
        let v = [
            o[1] * a[2] - o[2] * a[1],
            o[2] * a[0] - o[0] * a[2],
            o[0] * a[1] - o[1] * a[0],
        ];
        [v[0], v[1], v[2], a[0], a[1], a[2]]
    } else {
        [a[0], a[1], a[2], 0.0, 0.0, 0.0]
    }
}

/// One part of the upward pass: assemble its local columns and rows, pin, finish and pass up.
#[allow(clippy::too_many_arguments)]
fn eliminate(
    kids: Vec<usize>,
    kid_nodes: &[&Node],
    own: Vec<Half>,
    twists: Mat<f64>,
    wrenches: Mat<f64>,
    columns: &[Column],
    rows_of: &[usize],
    is_chord: &dyn Fn(usize) -> bool,
    is_root: bool,
    th: &Thresholds,
    out: &mut Counts,
) -> Result<Node, MobilityError> {
    let dim = rows_of.len();
    // Open chords: those seen once close here, the others stay open.
    let mut seen: Vec<usize> = kid_nodes
        .iter()
        .flat_map(|k| k.open_out.iter().copied())
        .chain(own.iter().map(|h| h.column).filter(|k| is_chord(*k)))
        .collect();
    seen.sort_unstable();
    let mut open_in: Vec<usize> = Vec::new();
    let mut closing: Vec<usize> = Vec::new();
    for (i, &k) in seen.iter().enumerate() {
        if i > 0 && seen[i - 1] == k {
            closing.push(k);
        } else {
            open_in.push(k);
        }
    }
    let open_out: Vec<usize> = open_in
        .iter()
        .copied()
        .filter(|k| closing.binary_search(k).is_err())
        .collect();
    let mut offsets = Vec::with_capacity(kid_nodes.len());
    let mut width = 0;
    for k in kid_nodes {
        offsets.push(width);
        width += k.v_cont.ncols();
    }
    let own_start = width;
    width += own.len();
    let position = |k: usize| open_in.binary_search(&k).ok();
    let mut sig = Mat::<f64>::zeros(dim + open_in.len(), width);
    for (kid, &off) in kid_nodes.iter().zip(&offsets) {
        for c in 0..kid.v_cont.ncols() {
            for i in 0..dim {
                sig[(i, off + c)] = kid.front_sig[(i, c)];
            }
            for (a, &k) in kid.open_out.iter().enumerate() {
                let row = position(k).ok_or_else(|| internal("open chord lost"))?;
                sig[(dim + row, off + c)] = kid.front_sig[(dim + a, c)];
            }
        }
    }
    for (c, h) in own.iter().enumerate() {
        for (i, &r) in rows_of.iter().enumerate() {
            sig[(i, own_start + c)] = h.sign * columns[h.column].wrench[r];
        }
        if let Some(row) = position(h.column).filter(|_| is_chord(h.column)) {
            sig[(dim + row, own_start + c)] = h.sign;
        }
    }
    // Rows: the free axes of the joint above (S^T tau), then the closing equality rows.
    let f = twists.ncols();
    let mut x = Mat::<f64>::zeros(f + closing.len(), width);
    for c in 0..width {
        for i in 0..f {
            x[(i, c)] = (0..dim).map(|r| twists[(r, i)] * sig[(r, c)]).sum();
        }
        for (e, &k) in closing.iter().enumerate() {
            let row = position(k).ok_or_else(|| internal("closing chord lost"))?;
            x[(f + e, c)] = sig[(dim + row, c)];
        }
    }
    let (u, s, v) = svd(x.as_ref(), true)?;
    let r = th.rank(&s);
    out.count(&s[..r], th.scale(&s));
    out.free_rows += x.nrows() - r;
    let v_r = v.subcols(0, r).to_owned();
    // What the rows above see of the null combinations: their signature without the closed
    // chords. At the root nothing is above.
    let keep_rows: Vec<usize> = (0..dim)
        .chain(
            open_out
                .iter()
                .filter_map(|k| position(*k).map(|row| dim + row)),
        )
        .collect();
    let (v_cont, front_sig) = if is_root || width == r {
        (
            Mat::<f64>::zeros(width, 0),
            Mat::<f64>::zeros(keep_rows.len(), 0),
        )
    } else {
        let sig_out = Mat::<f64>::from_fn(keep_rows.len(), width, |i, c| sig[(keep_rows[i], c)]);
        // G = Sig_out (I - V_r V_r^T): the signature restricted to the null combinations.
        let g = &sig_out - (&sig_out * &v_r) * v_r.transpose();
        let (_, s2, v2) = svd(g.as_ref(), false)?;
        let r2 = th.rank(&s2);

        out.count(&s2[..r2], th.scale(&s2));
        let v_cont = v2.subcols(0, r2).to_owned();
        let front_sig = &sig_out * &v_cont;
        (v_cont, front_sig)
    };
    out.finished += width - r - v_cont.ncols();
    Ok(Node {
        children: kids,
        own,
        offsets,
        open_in,
        closing,
        open_out,
        sig,
        twists,
        wrenches,
        u,
        s_r: s[..r].to_vec(),
        v_r,
        v_cont,
        front_sig,
    })
}

/// `U`, the singular values and `V` of an SVD.
type Factors = (Mat<f64>, Vec<f64>, Mat<f64>);

/// The SVD of `a`, computed sequentially: `U` full when `full_u` (else not computed, empty),
/// the singular values in decreasing order, and the thin `V`.
fn svd(a: MatRef<'_, f64>, full_u: bool) -> Result<Factors, MobilityError> {
    let (m, n) = (a.nrows(), a.ncols());
    let k = m.min(n);
    if k == 0 {
        let u = if full_u {
            Mat::<f64>::identity(m, m)
        } else {
            Mat::<f64>::zeros(m, 0)
        };
        return Ok((u, Vec::new(), Mat::<f64>::zeros(n, 0)));
    }
    use faer::linalg::svd::ComputeSvdVectors;
    let compute_u = if full_u {
        ComputeSvdVectors::Full
    } else {
        ComputeSvdVectors::No
    };
    let thin = ComputeSvdVectors::Thin;
    let mut s = faer::diag::Diag::<f64>::zeros(k);
    let mut u = Mat::<f64>::zeros(m, if full_u { m } else { 0 });
    let mut v = Mat::<f64>::zeros(n, k);
    let par = faer::Par::Seq;
    let mut buffer = faer::dyn_stack::MemBuffer::new(faer::linalg::svd::svd_scratch::<f64>(
        m,
        n,
        compute_u,
        thin,
        par,
        Default::default(),
    ));
    faer::linalg::svd::svd(
        a,
        s.as_mut(),
        if full_u { Some(u.as_mut()) } else { None },
        Some(v.as_mut()),
        par,
        faer::dyn_stack::MemStack::new(&mut buffer),
        Default::default(),
    )
    .map_err(|_| MobilityError::Decomposition { rows: m, cols: n })?;
    let s = s.column_vector();
    Ok((u, (0..k).map(|i| s[i]).collect(), v))
}

/// Singular value (relative to the largest, and to 1) below which a direction of the reachable
/// motions is rounding.
const MOTION_LIMIT: f64 = 1e-7;

/// Squared length below which a component of an orthonormal basis counts as zero: a length of
/// 1e-6, above the rounding of the implicit projectors (about 1e-7 here) where the dense
/// analysis takes 1e-7 on the entries of its basis.
const SUPPORT: f64 = 1e-12;

/// The support of the self-stresses: for every part from the root down, the Gram matrix of the
/// self-stress space on its local columns, `V_c Γ V_c^T + (I - V_r V_r^T - V_c V_c^T)` (what
/// the ancestors pass down through the front, and what is finished here), without forming it.
fn self_stress_support(
    nodes: &[Node],
    root: usize,
    dim: usize,
    tree_joint: &[Option<usize>],
    tree_kept: &[Vec<usize>],
    facts: &mut RankFacts,
) -> Result<(), MobilityError> {
    let mut stack: Vec<(usize, Mat<f64>)> = vec![(root, Mat::<f64>::zeros(0, 0))];
    while let Some((p, gamma)) = stack.pop() {
        let node = &nodes[p];
        let width = node.sig.ncols();
        // W = V_c Γ^{1/2}-free form: A = V_c Γ V_c^T is applied as (V_c Γ) V_c^T.
        let vc_gamma = &node.v_cont * &gamma;
        // The finished part `I - V_r V_r^T - V_c V_c^T` is left out where nothing finishes
        // here, so that a column outside every self-stress reads exactly zero.
        let finished = width - node.v_r.ncols() - node.v_cont.ncols() > 0;
        let gram_block = |a: usize, len: usize| -> Mat<f64> {
            let vc = node.v_cont.subrows(a, len);
            let vr = node.v_r.subrows(a, len);
            let vg = vc_gamma.subrows(a, len);
            let passed = vg * vc.transpose();
            if finished {
                passed + Mat::<f64>::identity(len, len) - vr * vr.transpose() - vc * vc.transpose()
            } else {
                passed
            }
        };
        let own_start = width - node.own.len();
        for (c, h) in node.own.iter().enumerate() {
            let q = gram_block(own_start + c, 1)[(0, 0)];

            if q > SUPPORT {
                facts.column_redundant[h.column] = true;
            }
        }
        if let Some(j) = tree_joint[p] {
            // The reaction of the tree joint above: W lambda = tau of the local columns.
            let t = node.sig.subrows(0, dim);
            let tvc = t * &node.v_cont;
            let tvr = t * &node.v_r;
            let mut tq = (t * &vc_gamma) * tvc.transpose();
            if finished {
                tq = tq + t * t.transpose() - &tvr * tvr.transpose() - &tvc * tvc.transpose();
            }
            let w = &node.wrenches;
            if w.ncols() > 0 {
                let pinv = pseudo_inverse(w)?;
                let lam = &pinv * &tq * pinv.transpose();
                if (0..lam.nrows()).any(|i| lam[(i, i)] > SUPPORT) {
                    for k in &tree_kept[j] {
                        facts.column_redundant[*k] = true;
                    }
                }
            }
        }
        for (c, &off) in node.children.iter().zip(&node.offsets) {
            let len = nodes[*c].v_cont.ncols();
            stack.push((*c, gram_block(off, len)));
        }
    }
    Ok(())
}

/// The support of the motions: for every part from the root down, a basis of the reachable
/// states (the twist of its parent and the multipliers of the equality rows of the chords open
/// across it), then its own twist.
fn motion_support(
    nodes: &[Node],
    root: usize,
    dim: usize,
    moving: &mut [bool],
) -> Result<(), MobilityError> {
    let mut stack: Vec<(usize, Mat<f64>)> = vec![(root, Mat::<f64>::zeros(dim, 0))];
    while let Some((p, z)) = stack.pop() {
        let node = &nodes[p];
        let width = node.sig.ncols();
        let f = node.twists.ncols();
        let rows = node.u.nrows();
        let r = node.s_r.len();
        // Signature rows seen from above: tau and the multipliers of `open_out`.
        let pos = |k: usize| node.open_in.binary_search(&k).ok();
        let keep_rows: Vec<usize> = (0..dim)
            .chain(
                node.open_out
                    .iter()
                    .filter_map(|k| pos(*k).map(|i| dim + i)),
            )
            .collect();
        let sig_out =
            Mat::<f64>::from_fn(keep_rows.len(), width, |i, c| node.sig[(keep_rows[i], c)]);
        // Pinned rows: U_r^T y = -S_r^{-1} V_r^T Sig_out^T z; the other row combinations are free.
        let h = node.v_r.transpose() * (sig_out.transpose() * &z);
        let ur = node.u.subcols(0, r);
        let scaled = Mat::<f64>::from_fn(r, z.ncols(), |i, c| -h[(i, c)] / node.s_r[i]);
        let y_from_z = ur * &scaled;
        let free = node.u.subcols(r, rows - r);
        // Out-state rows: the part's twist, then multipliers over `open_in`.
        let out_rows = dim + node.open_in.len();
        let cols = z.ncols() + free.ncols();
        let mut b = Mat::<f64>::zeros(out_rows, cols);
        for c in 0..cols {
            let y = if c < z.ncols() {
                y_from_z.col(c)
            } else {
                free.col(c - z.ncols())
            };
            for i in 0..dim {
                let base = if c < z.ncols() { z[(i, c)] } else { 0.0 };
                b[(i, c)] = base + (0..f).map(|e| node.twists[(i, e)] * y[e]).sum::<f64>();
            }
            for (a, k) in node.open_out.iter().enumerate() {
                if let (Some(i), true) = (pos(*k), c < z.ncols()) {
                    b[(dim + i, c)] = z[(dim + a, c)];
                }
            }
            for (e, k) in node.closing.iter().enumerate() {
                if let Some(i) = pos(*k) {
                    b[(dim + i, c)] = y[f + e];
                }
            }
        }
        let ub = orthonormal(&b)?;
        let t_norm = (0..ub.ncols())
            .map(|c| (0..dim).map(|i| ub[(i, c)] * ub[(i, c)]).sum::<f64>())
            .fold(0.0f64, f64::max);
        moving[p] = t_norm > SUPPORT;
        for c in &node.children {
            let child = &nodes[*c];
            let sel: Vec<usize> = (0..dim)
                .chain(
                    child
                        .open_out
                        .iter()
                        .filter_map(|k| pos(*k).map(|i| dim + i)),
                )
                .collect();
            let zc = Mat::<f64>::from_fn(sel.len(), ub.ncols(), |i, c| ub[(sel[i], c)]);
            stack.push((*c, zc));
        }
    }
    Ok(())
}

/// An orthonormal basis of the column space of `b` (directions whose singular value is not
/// zero relative to the largest, and to 1): the right singular vectors of `b^T`.
fn orthonormal(b: &Mat<f64>) -> Result<Mat<f64>, MobilityError> {
    let (_, s, v) = svd(b.transpose(), false)?;
    // The columns of `b` are unit-scale combinations, but the pinned multipliers divide by
    // the local singular values, so near a singular configuration rounding reaches 1e-10 and
    // more (1/sigma times the machine epsilon): a direction below 1e-7, where the dense
    // analysis also stops counting an entry, is rounding, not a motion.
    let limit = MOTION_LIMIT * s.first().copied().unwrap_or(0.0).max(1.0);
    let r = s.iter().take_while(|x| **x > limit).count();
    Ok(v.subcols(0, r).to_owned())
}

/// The pseudo-inverse of a matrix of independent columns, `W^+ = U' S^-1 V'^T` from the SVD
/// `W^T = U' S V'^T`.
fn pseudo_inverse(w: &Mat<f64>) -> Result<Mat<f64>, MobilityError> {
    let (u, s, v) = svd(w.transpose(), true)?;
    let k = s.len();
    Ok(Mat::<f64>::from_fn(w.ncols(), w.nrows(), |i, c| {
        (0..k)
            .map(|m| u[(i, m)] * v[(c, m)] / s[m].max(f64::MIN_POSITIVE))
            .sum()
    }))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use quasistatic_model::ModelBuilder;
    use quasistatic_model::schema::{Axis, DofSpec, ExprSrc, Space};

    fn p(x: f64, z: f64) -> Vec<ExprSrc> {
        vec![x.into(), z.into()]
    }

    /// Two pins between the same two parts make the only self-stress, a force along the line
    /// through them; three wheels on one of the parts carry none of it, and their columns must
    /// read zero in the support, not the rounding of the projectors.
    #[test]
    fn two_pins_between_two_parts_make_the_only_self_stress() {
        let pin = || DofSpec::Revolute(Axis::Y);
        let mut b = ModelBuilder::new("two pins", Space::Planar)
            .part("part_0", 1.0, &p(0.0, 0.5))
            .part("part_1", 1.0, &p(0.1, 0.5))
            .part("part_2", 1.0, &p(0.2, 0.5))
            .joint("tree_1", "part_0", "part_1", &p(-0.313, -0.171), pin())
            .joint("tree_2", "part_0", "part_2", &p(0.0, 0.0), pin())
            .joint("chord_1", "part_0", "part_1", &p(0.649, -0.759), pin());
        let centres = [(0.612, 0.0), (0.503, -0.100), (0.251, 0.252)];
        for (k, c) in centres.iter().enumerate() {
            let wheel = format!("wheel_{k}");
            let delta = format!("delta_{k}");
            b = b
                .state(&delta, 0.1 * k as f64)
                .part(&wheel, 0.5, &p(c.0, c.1))
                .joint(&format!("axle_{k}"), "part_1", &wheel, &p(c.0, c.1), pin())
                .contact(&format!("contact_{k}"), &wheel, 0.1, delta.as_str(), false);
        }
        let model = b.build().unwrap();
        let st = model.default_state();
        let s = crate::analyse(&model, &st, &Default::default()).unwrap();
        let d = crate::analyse_dense(&model, &st, &Default::default()).unwrap();
        assert_eq!(s.rank.redundant_joints, ["tree_1", "chord_1"]);
        assert_eq!(s.rank.redundant_joints, d.rank.redundant_joints);
        assert_eq!(s.rank.moving_parts, ["part_2"]);
        assert_eq!((s.rank.mobility, s.rank.hyperstatism), (1, 1));
    }
}
