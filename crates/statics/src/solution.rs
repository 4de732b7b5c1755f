//! The solution space of `M U = R`: its dimension, a particular solution, a null-space basis,
//! and `U` as an affine function of chosen free unknowns (the paper's eqs. 12-13).

use crate::equations::{Unknown, UnknownKind};
use crate::reduction::{ReducedSystem, StaticsError};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// `U = particular + basis * z`, and the same written over chosen free unknowns.
#[derive(Debug, Clone, Serialize, Default)]
pub struct SolutionSpace {
    /// Rank of `M`.
    pub rank: usize,
    /// Dimension of the solution space, `cols - rank`.
    pub dimension: usize,
    /// The solution with every free unknown at zero.
    pub particular: Vec<f64>,
    /// A basis of the null space of `M` (`dimension` vectors of length `cols`): vector `k` is 1
    /// at the free unknown `free[k]` and 0 at the other free unknowns, so the coordinates `z`
    /// of a point are the values of its free unknowns.
    pub basis: Vec<Vec<f64>>,
    /// Residual of the rows that the elimination left without a pivot (zero when consistent).
    pub residual: f64,
    /// True when `M U = R` has a solution (to the tolerance).
    pub consistent: bool,
    /// Indices of the unknowns chosen as free parameters (motor torques, last first).
    pub free: Vec<usize>,
    /// For every unknown `i`: `U_i = offset_i + sum_k coefficients_i[k] * U_{free[k]}`.
    pub affine: Vec<AffineForm>,
}

/// One unknown as an affine function of the free unknowns.
#[derive(Debug, Clone, Serialize, Default)]
pub struct AffineForm {
    /// Constant term.
    pub offset: f64,
    /// One coefficient per free unknown.
    pub coefficients: Vec<f64>,
}

impl ReducedSystem {
    /// `M` as a matrix.
    pub fn m_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(self.rows, self.cols, &self.m())
    }

    /// `R` as a vector.
    pub fn r_vector(&self) -> DVector<f64> {
        DVector::from_column_slice(&self.r)
    }

    /// `|M U - R|` for a candidate `U`.
    pub fn residual(&self, u: &[f64]) -> f64 {
        (0..self.rows)
            .map(|i| {
                let s: f64 = self
                    .row(i)
                    .iter()
                    .map(|&(c, a)| a * u.get(c).copied().unwrap_or(f64::NAN))
                    .sum::<f64>()
                    - self.r[i];
                s * s
            })
            .sum::<f64>()
            .sqrt()
    }

    /// The solution space, with free unknowns chosen among `unknowns`: motor torques, the last
    /// motors preferred (the paper writes m1 in terms of m2 and m3), then other unknowns only if
    /// the torques do not span the space.
    ///
    /// Gauss-Jordan elimination with partial pivoting over the columns in that order: the
    /// pivot columns are the dependent unknowns, the others the free ones, and the reduced rows
    /// give every unknown as an affine function of the free ones directly.
    ///
    /// Hand-written rather than a library factorisation on purpose: the column order (torques
    /// last) decides which unknowns are free, as in the paper's eqs. 12-13, and a column-pivoting
    /// factorisation would not keep it; the matrices are small (15x20 for the Shrimp).
    ///
    /// Complexity: O(rows² cols).
    pub fn solution_space(&self, unknowns: &[Unknown]) -> Result<SolutionSpace, StaticsError> {
        let mut space = SolutionSpace::default();
        self.solution_space_into(unknowns, &mut space, &mut SolutionScratch::default())?;
        Ok(space)
    }

    /// As [`ReducedSystem::solution_space`], into `out` with the buffers of `scratch`: once
    /// they have grown to this size, no allocation.
    pub fn solution_space_into(
        &self,
        unknowns: &[Unknown],
        out: &mut SolutionSpace,
        scratch: &mut SolutionScratch,
    ) -> Result<(), StaticsError> {
        let (m, n) = (self.rows, self.cols);
        let is_torque = |i: usize| {
            unknowns
                .get(i)
                .is_some_and(|u| u.kind == UnknownKind::Torque)
        };
        let SolutionScratch {
            order,
            position,
            skipped,
            a,
            pivots,
            is_pivot,
        } = scratch;
        order.clear();
        order.extend((0..n).filter(|&i| !is_torque(i)));
        order.extend((0..n).filter(|&i| is_torque(i)));
        position.clear();
        position.resize(n, 0);
        for (j, &c) in order.iter().enumerate() {
            position[c] = j;
        }
        // Row-major, the columns in pivoting order (the right-hand side last).
        let w = n + 1;
        a.clear();
        a.resize(m * w, 0.0);
        for i in 0..m {
            for &(c, v) in self.row(i) {
                a[i * w + position[c]] += v;
            }
            a[i * w + n] = self.r[i];
        }
        // Every entry finite: `x * 0` is 0 for a finite `x` and NaN otherwise, and the sum of
        // them vectorises where a short-circuiting search does not.
        if a.iter().map(|x| x * 0.0).sum::<f64>() != 0.0 {
            return Err(StaticsError::Decomposition { rows: m, cols: n });
        }
        // The largest entry of M (not of R), all finite now.
        let mut scale = 0.0f64;
        for row in a.chunks_exact(w) {
            for x in &row[..n] {
                let x = x.abs();
                scale = if x > scale { x } else { scale };
            }
        }
        let tol = 1e-10 * scale.max(f64::MIN_POSITIVE);
        gauss_jordan(a, m, n, tol, order, skipped, pivots);
        let rank = pivots.len();
        let residual = (rank..m).map(|i| a[i * w + n].powi(2)).sum::<f64>().sqrt();
        let r_scale = self.r.iter().map(|x| x.abs()).fold(1.0, f64::max);
        is_pivot.clear();
        is_pivot.resize(n, None);
        for &(i, c) in pivots.iter() {
            is_pivot[c] = Some(i);
        }
        out.free.clear();
        out.free.extend((0..n).filter(|&c| is_pivot[c].is_none()));
        let d = out.free.len();
        out.affine.resize_with(n, AffineForm::default);
        for (c, form) in out.affine.iter_mut().enumerate() {
            form.coefficients.clear();
            match is_pivot[c] {
                Some(i) => {
                    form.offset = a[i * w + n];
                    form.coefficients
                        .extend(out.free.iter().map(|&f| -a[i * w + position[f]]));
                }
                None => {
                    form.offset = 0.0;
                    form.coefficients
                        .extend(out.free.iter().map(|&f| if f == c { 1.0 } else { 0.0 }));
                }
            }
        }
        out.particular.clear();
        out.particular.extend(out.affine.iter().map(|f| f.offset));
        out.basis.resize_with(d, Vec::new);
        for (k, b) in out.basis.iter_mut().enumerate() {
            b.clear();
            b.extend(out.affine.iter().map(|f| f.coefficients[k]));
        }
        out.rank = rank;
        out.dimension = d;
        out.residual = residual;
        out.consistent = residual <= 1e-8 * r_scale;
        Ok(())
    }
}

/// Gauss-Jordan elimination with partial pivoting of the row-major `m x (n + 1)` block `a`
/// (the right-hand side last), over its columns from left to right: each pivot `(row, column)`
/// goes into `pivots`, the pivoted column becoming a unit vector; columns without a pivot above
/// `tol` go into `skipped`.
fn gauss_jordan(
    a: &mut [f64],
    m: usize,
    n: usize,
    tol: f64,
    order: &[usize],
    skipped: &mut Vec<usize>,
    pivots: &mut Vec<(usize, usize)>,
) {
    let w = n + 1;
    pivots.clear();
    skipped.clear();
    // From left to right: a pivoted column becomes a unit vector, so a step updates only the
    // columns to its right and the ones skipped before it.
    let mut row = 0;
    for j in 0..n {
        if row == m {
            break;
        }
        let (p, best) = (row..m)
            .map(|i| (i, a[i * w + j].abs()))
            .fold((row, -1.0), |acc, x| if x.1 > acc.1 { x } else { acc });
        if best <= tol {
            skipped.push(j);
            continue;
        }
        if p != row {
            let (upper, lower) = a.split_at_mut(p * w);
            upper[row * w..(row + 1) * w].swap_with_slice(&mut lower[..w]);
        }
        let (before, rest) = a.split_at_mut(row * w);
        let (pivot_row, after) = rest.split_at_mut(w);
        let inv = 1.0 / pivot_row[j];
        for x in &mut pivot_row[j + 1..] {
            *x *= inv;
        }
        for &k in skipped.iter() {
            pivot_row[k] *= inv;
        }
        pivot_row[j] = 1.0;
        let pivot_row = &*pivot_row;
        // The rows above and below, in two plain loops (a chained iterator costs more here).
        for other in before.chunks_exact_mut(w) {
            eliminate_row(other, pivot_row, j, skipped);
        }
        for other in after.chunks_exact_mut(w) {
            eliminate_row(other, pivot_row, j, skipped);
        }
        pivots.push((row, order[j]));
        row += 1;
    }
}

/// Subtracts the multiple of `pivot_row` (1 in column `j`) that zeroes `other[j]`, over the
/// columns right of `j` and the skipped ones (the others are zero in the pivot row).
#[inline]
fn eliminate_row(other: &mut [f64], pivot_row: &[f64], j: usize, skipped: &[usize]) {
    let f = other[j];
    if f != 0.0 {
        other[j] = 0.0;
        for (x, y) in other[j + 1..].iter_mut().zip(&pivot_row[j + 1..]) {
            *x -= f * y;
        }
        for &k in skipped {
            other[k] -= f * pivot_row[k];
        }
    }
}

/// Buffers of [`ReducedSystem::solution_space_into`].
#[derive(Debug, Clone, Default)]
pub struct SolutionScratch {
    /// The columns in pivoting order, and each column's place in it.
    order: Vec<usize>,
    position: Vec<usize>,
    /// Places of the columns passed over for want of a pivot.
    skipped: Vec<usize>,
    a: Vec<f64>,
    pivots: Vec<(usize, usize)>,
    is_pivot: Vec<Option<usize>>,
}

impl SolutionSpace {
    /// The unknowns of interest for given values of the free unknowns.
    pub fn at(&self, free_values: &[f64]) -> Vec<f64> {
        self.affine
            .iter()
            .map(|a| {
                a.offset
                    + a.coefficients
                        .iter()
                        .zip(free_values)
                        .map(|(c, v)| c * v)
                        .sum::<f64>()
            })
            .collect()
    }

    /// The unknowns of interest `particular + basis * z`.
    pub fn point(&self, z: &[f64]) -> Vec<f64> {
        let mut u = self.particular.clone();
        for (b, &zk) in self.basis.iter().zip(z) {
            for (ui, bi) in u.iter_mut().zip(b) {
                *ui += bi * zk;
            }
        }
        u
    }
}
