//! The numbers per state: the subtree accumulation and the reduced rows, the loop
//! eliminations, the recovery of every internal force, and the per-part residuals.

use super::householder::{
    back_substitute, householder_eliminate_in, householder_eliminate_with, least_squares_in,
    normal_solve_small,
};
use super::{GroupBlock, ReducedSystem, ReductionPlan, RowSpec, StaticsError, check_len};
use nalgebra::Vector3;
use quasistatic_model::Model;

/// Adds the wrench `w` (force; moment about a point at `d` from the target's reference point)
/// to `target`, moving its moment to the target's reference point.
#[inline]
fn add_shifted(target: &mut [f64; 6], w: &[f64; 6], d: &Vector3<f64>) {
    let m = d.cross(&Vector3::new(w[0], w[1], w[2]));
    for k in 0..3 {
        target[k] += w[k];
        target[k + 3] += w[k + 3] + m[k];
    }
}

/// Buffers of [`ReductionPlan::recover_into`].
#[derive(Debug, Clone, Default)]
pub struct RecoveryScratch {
    data: Vec<f64>,
    sol: Vec<f64>,
    perm: Vec<usize>,
    v: Vec<f64>,
}

/// Buffers of [`ReductionPlan::reduce_numeric`].
#[derive(Debug, Clone, Default)]
pub(super) struct NumericScratch {
    row: Vec<(usize, f64)>,
    v: Vec<f64>,
    /// The rolling images of the rows before the loops' elimination.
    pre_images: Vec<f64>,
    /// Where each rolling image meets `M`'s entries (see `ReductionPlan::relinearise_in`).
    pub(super) slots: Vec<usize>,
}

impl ReductionPlan {
    pub(super) fn degenerate(&self, model: &Model, output: usize) -> quasistatic_model::ModelError {
        if output >= self.cond_out {
            let (j, _) = model.kinematics().conditions[output - self.cond_out];
            return quasistatic_model::kinematics::degenerate(model, j);
        }
        if output >= self.joint_out {
            let j = (output - self.joint_out) / 12;
            return quasistatic_model::kinematics::degenerate(model, quasistatic_model::JointId(j));
        }
        if output >= self.com_out {
            let p = (output - self.com_out) / 3;
            return quasistatic_model::ModelError::state(
                format!(
                    "the centre of mass of part `{}` is not finite in this state",
                    model.parts()[p].name
                ),
                "check the part's expressions and the joint angles on its path",
            );
        }
        let Some(p) = self
            .block_ranges
            .iter()
            .position(|&(start, end)| output >= start && output < end)
        else {
            return quasistatic_model::ModelError::state(
                "a coefficient of the equilibrium equations is not finite in this state",
                "check the state values",
            );
        };
        let (start, _) = self.block_ranges[p];
        let entries = &self.equations.blocks[p].entries;
        let k = (output - start) / 6;
        let component = crate::equations::COMPONENTS[(output - start) % 6];
        let name = &model.parts()[p].name;
        let what = match entries.get(k) {
            Some((col, _)) => format!(
                "the coefficient of `{}` in equation {name}.{component}",
                self.equations.unknowns[*col].name
            ),
            None => format!("the known term (weight, springs) of equation {name}.{component}"),
        };
        quasistatic_model::ModelError::state(
            format!("{what} is not finite in this state"),
            format!(
                "check the state values and the expressions of part `{name}` and of the joints and springs acting on it"
            ),
        )
    }

    fn com(&self, v: &[f64], p: usize) -> Vector3<f64> {
        let i = self.com_out + 3 * p;
        Vector3::new(v[i], v[i + 1], v[i + 2])
    }

    pub(super) fn joint_frame(&self, v: &[f64], j: usize) -> (Vector3<f64>, [Vector3<f64>; 3]) {
        let i = self.joint_out + 12 * j;
        let g = |k: usize| Vector3::new(v[i + k], v[i + k + 1], v[i + k + 2]);
        (g(0), [g(3), g(6), g(9)])
    }

    /// The reduced system from the tape's outputs in `out.coefficients`, written into `out`'s
    /// buffers (no allocation once they have grown to this plan's size).
    pub(super) fn reduce_numeric(&self, out: &mut ReducedSystem, ws: &mut NumericScratch) {
        let n = self.parts.len();
        let off = &self.acc_offset;
        let v = &out.coefficients;
        let acc = &mut out.acc;
        acc.clear();
        acc.resize(off[n], [0.0; 6]);
        let acc_const = &mut out.acc_const;
        acc_const.clear();
        acc_const.resize(n, [0.0; 6]);
        for pos in (0..n).rev() {
            let plan = &self.parts[pos];
            let (done, rest) = acc.split_at_mut(off[pos + 1]);
            let mine = &mut done[off[pos]..];
            for &(o, s) in &plan.own {
                for k in 0..6 {
                    mine[s][k] += v[o + k];
                }
            }
            let mut cst = [0.0; 6];
            cst.copy_from_slice(&v[plan.constant..plan.constant + 6]);
            let cp = self.com(v, plan.part);
            for (child, map) in &plan.children {
                let d = self.com(v, self.parts[*child].part) - cp;
                let child_acc = &rest[off[*child] - off[pos + 1]..off[*child + 1] - off[pos + 1]];
                for (w, target) in child_acc.iter().zip(map) {
                    if let Some(s) = *target {
                        add_shifted(&mut mine[s], w, &d);
                    }
                }
                add_shifted(&mut cst, &acc_const[*child], &d);
            }
            acc_const[pos] = cst;
        }
        let acc = &out.acc;
        let acc_const = &out.acc_const;
        // One row before loop elimination, written into `out` as (col, value) pairs; returns
        // its constant.
        let row_into = |spec: &RowSpec, out: &mut Vec<(usize, f64)>| -> f64 {
            out.clear();
            match *spec {
                RowSpec::Global { pos, k } => {
                    let plan = &self.parts[pos];
                    out.extend(
                        plan.columns
                            .iter()
                            .zip(&acc[off[pos]..off[pos + 1]])
                            .map(|(&c, w)| (c, w[k])),
                    );
                    acc_const[pos][k]
                }
                RowSpec::Joint { pos, joint, dof } => {
                    let plan = &self.parts[pos];
                    let (o, axes) = self.joint_frame(v, joint);
                    let e = axes[dof.axis()];
                    let c = self.com(v, plan.part);
                    // Free twist about the subtree's reference point c.
                    let (omega, vel) = if dof.is_rotation() {
                        (e, e.cross(&(c - o)))
                    } else {
                        (Vector3::zeros(), e)
                    };
                    let power = |w: &[f64; 6]| {
                        omega.dot(&Vector3::new(w[3], w[4], w[5]))
                            + vel.dot(&Vector3::new(w[0], w[1], w[2]))
                    };
                    let acc = &acc[off[pos]..off[pos + 1]];
                    out.extend(plan.kept.iter().map(|&s| (plan.columns[s], power(&acc[s]))));
                    power(&acc_const[pos])
                }
            }
        };
        let nu = self.interest;
        let nr = self.n_rolling;
        let rolling = self.has_rolling_sites();
        if rolling {
            self.pre_images(v, &mut ws.pre_images);
        }
        let pre = &ws.pre_images;
        let images = &mut out.images;
        images.clear();
        let entries = &mut out.entries;
        entries.clear();
        let row_start = &mut out.row_start;
        row_start.clear();
        row_start.push(0);
        let r = &mut out.r;
        r.clear();
        for &ri in &self.plain_rows {
            let cst = row_into(&self.rows[ri], &mut ws.row);
            entries.extend(ws.row.iter().copied().filter(|&(c, _)| c < nu));
            row_start.push(entries.len());
            r.push(-cst);
            if rolling {
                images.extend_from_slice(&pre[ri * nr..(ri + 1) * nr]);
            }
        }
        let group_blocks = &mut out.group_blocks;
        group_blocks.truncate(self.groups.len());
        let mut deficit = 0;
        for (g, group) in self.groups.iter().enumerate() {
            let (m, nc, nk) = (group.rows.len(), group.chords.len(), group.ucols.len());
            let width = nc + nk + 1;
            if group_blocks.len() == g {
                group_blocks.push(GroupBlock {
                    rows: m,
                    chords: nc,
                    ucols: group.ucols.clone(),
                    data: Vec::new(),
                    rank: 0,
                    perm: Vec::new(),
                    images: Vec::new(),
                });
            }
            let block = &mut group_blocks[g];
            block.rows = m;
            block.chords = nc;
            block.ucols.clone_from(&group.ucols);
            let data = &mut block.data;
            data.clear();
            data.resize(width * m, 0.0);
            for (i, &ri) in group.rows.iter().enumerate() {
                let cst = row_into(&self.rows[ri], &mut ws.row);
                for &(c, x) in ws.row.iter() {
                    let col = if c < nu {
                        group.ucols.binary_search(&c).map(|k| nc + k)
                    } else {
                        group.chords.binary_search(&c)
                    };
                    if let Ok(col) = col {
                        data[col * m + i] += x;
                    }
                }
                data[(width - 1) * m + i] = cst;
            }
            let rank = if rolling {
                let columns = &mut block.images;
                columns.clear();
                columns.resize(m * nr, 0.0);
                for (i, &ri) in group.rows.iter().enumerate() {
                    for k in 0..nr {
                        columns[k * m + i] = pre[ri * nr + k];
                    }
                }
                let perm = &mut block.perm;
                householder_eliminate_with(data, m, width, nc, perm, &mut ws.v, columns, nr)
            } else {
                block.images.clear();
                householder_eliminate_in(data, m, width, nc, &mut block.perm, &mut ws.v)
            };
            block.rank = rank;
            deficit += nc - rank;
            for i in rank..m {
                entries.extend(
                    group
                        .ucols
                        .iter()
                        .enumerate()
                        .map(|(k, &c)| (c, data[(nc + k) * m + i])),
                );
                row_start.push(entries.len());
                r.push(-data[(width - 1) * m + i]);
                if rolling {
                    images.extend((0..nr).map(|k| block.images[k * m + i]));
                }
            }
        }
        out.rows = out.r.len();
        out.cols = nu;
        out.loop_rank_deficit = deficit;
        out.fingerprint = self.fingerprint;
    }

    /// Recovers every unknown (internal reactions included) from the unknowns of interest `u`,
    /// which should satisfy `M u = R`. Loop forces that are indeterminate take their
    /// least-squares (basic) values.
    pub fn recover(&self, reduced: &ReducedSystem, u: &[f64]) -> Result<Vec<f64>, StaticsError> {
        let mut x = Vec::new();
        self.recover_into(reduced, u, &mut x, &mut RecoveryScratch::default())?;
        Ok(x)
    }

    /// [`ReductionPlan::recover`] into `x`, with caller-owned buffers (no allocation once they
    /// have grown to this plan's size).
    pub fn recover_into(
        &self,
        reduced: &ReducedSystem,
        u: &[f64],
        x: &mut Vec<f64>,
        scratch: &mut RecoveryScratch,
    ) -> Result<(), StaticsError> {
        self.check_reduced(reduced)?;
        check_len("the unknowns of interest", u.len(), self.interest)?;
        x.clear();
        x.resize(self.total, 0.0);
        x[..self.interest].copy_from_slice(u);
        let RecoveryScratch { data, sol, perm, v } = scratch;
        // Loop (chord) unknowns: least squares on each group's rows, from the reduction's own
        // elimination (its reflectors already applied to the U and constant columns).
        for (g, group) in reduced.group_blocks.iter().zip(&self.groups) {
            let (m, nc) = (g.rows, g.chords);
            let width = nc + g.ucols.len() + 1;
            data.clear();
            data.extend((0..g.rank).map(|i| {
                let known: f64 = g
                    .ucols
                    .iter()
                    .enumerate()
                    .map(|(k, &c)| g.data[(nc + k) * m + i] * u[c])
                    .sum();
                -(g.data[(width - 1) * m + i] + known)
            }));
            sol.clear();
            sol.resize(nc, 0.0);
            back_substitute(&g.data, m, &g.perm, g.rank, data, sol);
            for (k, &c) in group.chords.iter().enumerate() {
                x[c] = sol[k];
            }
        }
        // Tree joints, from each subtree's accumulated balance: W lambda = -s over the active
        // components, W the joint's own reaction columns.
        let m = self.active.len();
        for (pos, plan) in self.parts.iter().enumerate() {
            if plan.joint.is_none() {
                continue;
            }
            let mut s = reduced.acc_const[pos];
            let acc = &reduced.acc[self.acc_offset[pos]..self.acc_offset[pos + 1]];
            for &slot in &plan.kept {
                let (w, xc) = (&acc[slot], x[plan.columns[slot]]);
                for k in 0..6 {
                    s[k] += w[k] * xc;
                }
            }
            let n = plan.skip.len();
            if n == 0 {
                continue;
            }
            let fast = (m <= 6 && n <= m)
                .then(|| {
                    let mut cols = [[0.0; 6]; 6];
                    for (col, &sl) in cols.iter_mut().zip(&plan.skip) {
                        for (c, &k) in col.iter_mut().zip(self.active) {
                            *c = acc[sl][k];
                        }
                    }
                    let mut rhs = [0.0; 6];
                    for (r, &k) in rhs.iter_mut().zip(self.active) {
                        *r = -s[k];
                    }
                    normal_solve_small(&cols, n, &rhs)
                })
                .flatten();
            sol.clear();
            match fast {
                Some(fast) => sol.extend_from_slice(&fast[..n]),
                None => {
                    // Column-major [W | -s].
                    data.clear();
                    for &sl in &plan.skip {
                        data.extend(self.active.iter().map(|&k| acc[sl][k]));
                    }
                    data.extend(self.active.iter().map(|&k| -s[k]));
                    sol.resize(n, 0.0);
                    least_squares_in(data, m, n, sol, perm, v);
                }
            }
            for (i, &sl) in plan.skip.iter().enumerate() {
                x[plan.columns[sl]] = sol[i];
            }
        }
        Ok(())
    }

    /// Residuals of every per-part equation for the full unknown vector `x`, in the order of
    /// [`Equations::equations`](crate::Equations::equations), with the scale (largest term magnitude) of each.
    ///
    /// Errors when `reduced` comes from another model's plan or `x` has the wrong length.
    pub fn residuals(
        &self,
        reduced: &ReducedSystem,
        x: &[f64],
    ) -> Result<Vec<(f64, f64)>, StaticsError> {
        let mut out = Vec::new();
        self.each_residual(reduced, x, |r, scale| out.push((r, scale)))?;
        Ok(out)
    }

    /// Calls `f(residual, scale)` for every per-part equation, in the order of
    /// [`ReductionPlan::residuals`], without allocating.
    fn each_residual(
        &self,
        reduced: &ReducedSystem,
        x: &[f64],
        mut f: impl FnMut(f64, f64),
    ) -> Result<(), StaticsError> {
        self.check_reduced(reduced)?;
        check_len("the unknowns", x.len(), self.total)?;
        let v = &reduced.coefficients;
        // Blocks are in part order; own entries index the coefficient outputs.
        for (block, &cst) in self.equations.blocks.iter().zip(&self.part_constant) {
            // The block's coefficients, six per entry, just before its constant.
            let coefficients = &v[cst - 6 * block.entries.len()..cst];
            // Entries two at a time into two sets of accumulators: half the chain of dependent
            // additions and maxima per component (the pass is latency-bound, not arithmetic).
            let (mut sum, mut sum2) = ([0.0; 6], [0.0; 6]);
            let (mut scale, mut scale2) = ([0.0f64; 6], [0.0f64; 6]);
            let mut pairs = block
                .entries
                .chunks_exact(2)
                .zip(coefficients.chunks_exact(12));
            for (e, w) in pairs.by_ref() {
                let (xa, xb) = (x[e[0].0], x[e[1].0]);
                for k in 0..6 {
                    let (ta, tb) = (w[k] * xa, w[k + 6] * xb);
                    sum[k] += ta;
                    sum2[k] += tb;
                    scale[k] = scale[k].max(ta.abs());
                    scale2[k] = scale2[k].max(tb.abs());
                }
            }
            if let [(c, _)] = block.entries.chunks_exact(2).remainder() {
                let w = &coefficients[coefficients.len() - 6..];
                let xc = x[*c];
                for k in 0..6 {
                    let t = w[k] * xc;
                    sum2[k] += t;
                    scale2[k] = scale2[k].max(t.abs());
                }
            }
            for &k in self.active {
                let scale = scale[k].max(scale2[k]).max(v[cst + k].abs());
                f(sum[k] + sum2[k] + v[cst + k], scale);
            }
        }
        Ok(())
    }

    /// The largest per-part residual for the full unknown vector `x`, relative to its
    /// equation's largest term (and to 1 N): the full equilibrium check of a solution. A NaN
    /// residual counts as infinite.
    pub fn max_relative_residual(
        &self,
        reduced: &ReducedSystem,
        x: &[f64],
    ) -> Result<f64, StaticsError> {
        let mut worst = 0.0f64;
        self.each_residual(reduced, x, |r, s| {
            let b = r.abs() / s.max(1.0);
            worst = if b.is_nan() {
                f64::INFINITY
            } else {
                worst.max(b)
            };
        })?;
        Ok(worst)
    }
}
