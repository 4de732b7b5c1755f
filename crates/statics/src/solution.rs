//! The solution space of `M U = R`: its dimension, a particular solution, a null-space basis,
//! and `U` as an affine function of chosen free unknowns (the paper's eqs. 12-13).

use crate::equations::{Unknown, UnknownKind};
use crate::reduction::{ReducedSystem, StaticsError};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// `U = particular + basis * z`, and the same written over chosen free unknowns.
#[derive(Debug, Clone, Serialize)]
pub struct SolutionSpace {
    /// Rank of `M`.
    pub rank: usize,
    /// Dimension of the solution space, `cols - rank`.
    pub dimension: usize,
    /// The minimum-norm solution.
    pub particular: Vec<f64>,
    /// An orthonormal basis of the null space of `M` (`dimension` vectors of length `cols`).
    pub basis: Vec<Vec<f64>>,
    /// Least-squares residual `|M U - R|` of the particular solution (zero when consistent).
    pub residual: f64,
    /// True when `M U = R` has a solution (to the tolerance).
    pub consistent: bool,
    /// Indices of the unknowns chosen as free parameters (motor torques, last first).
    pub free: Vec<usize>,
    /// For every unknown `i`: `U_i = offset_i + sum_k coefficients_i[k] * U_{free[k]}`.
    pub affine: Vec<AffineForm>,
}

/// One unknown as an affine function of the free unknowns.
#[derive(Debug, Clone, Serialize)]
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

    /// The solution space, with free unknowns chosen among `unknowns` (motor torques first,
    /// the last motors preferred, as the paper writes m1 in terms of m2 and m3).
    ///
    /// Complexity: one SVD of the `cols x cols` padded matrix, O(cols³).
    pub fn solution_space(&self, unknowns: &[Unknown]) -> Result<SolutionSpace, StaticsError> {
        let n = self.cols;
        let m = self.m_matrix();
        // Pad to at least square so that the SVD yields the full right singular basis.
        let rows = self.rows.max(n);
        let mut padded = DMatrix::<f64>::zeros(rows, n);
        padded.view_mut((0, 0), (self.rows, n)).copy_from(&m);
        let svd = nalgebra::linalg::SVD::try_new(padded, true, true, 1e-14, 10_000).ok_or(
            StaticsError::Decomposition {
                rows: self.rows,
                cols: n,
            },
        )?;
        let (Some(u), Some(vt)) = (svd.u.as_ref(), svd.v_t.as_ref()) else {
            return Err(StaticsError::Decomposition {
                rows: self.rows,
                cols: n,
            });
        };
        let s = &svd.singular_values;
        let smax = s.iter().copied().fold(0.0f64, f64::max);
        let tol = 1e-10 * smax.max(f64::MIN_POSITIVE);
        let mut r_p = DVector::<f64>::zeros(rows);
        r_p.rows_mut(0, self.rows).copy_from(&self.r_vector());
        // Particular solution: V S^+ U^T R.
        let mut particular = DVector::<f64>::zeros(n);
        let mut null = Vec::new();
        for k in 0..s.len() {
            let v_k = vt.row(k).transpose();
            if s[k] > tol {
                let coef = u.column(k).dot(&r_p) / s[k];
                particular += v_k * coef;
            } else {
                null.push(v_k.iter().copied().collect::<Vec<f64>>());
            }
        }
        let rank = s.iter().filter(|&&x| x > tol).count();
        let residual = (&m * &particular - self.r_vector()).norm();
        let scale = self.r_vector().norm().max(1.0);
        let consistent = residual <= 1e-8 * scale;
        let d = null.len();
        // Choose free unknowns: motors from the last, then the rest.
        let mut candidates: Vec<usize> = (0..n)
            .filter(|&i| {
                unknowns
                    .get(i)
                    .is_some_and(|u| u.kind == UnknownKind::Torque)
            })
            .collect();
        candidates.reverse();
        candidates.extend((0..n).filter(|&i| {
            unknowns
                .get(i)
                .is_none_or(|u| u.kind != UnknownKind::Torque)
        }));
        let z = DMatrix::from_fn(n, d, |i, k| null[k][i]);
        let mut free: Vec<usize> = Vec::new();
        let mut ortho: Vec<DVector<f64>> = Vec::new();
        for &c in &candidates {
            if free.len() == d {
                break;
            }
            let mut row = z.row(c).transpose();
            for q in &ortho {
                let proj = q.dot(&row);
                row -= q * proj;
            }
            let nr = row.norm();
            if nr > 1e-8 {
                ortho.push(row / nr);
                free.push(c);
            }
        }
        // Rounding can leave the greedy pass short: complete with any unused unknowns.
        for &c in &candidates {
            if free.len() >= d {
                break;
            }
            if !free.contains(&c) {
                free.push(c);
            }
        }
        free.sort_unstable();
        let zs = DMatrix::from_fn(d, d, |a, k| z[(free[a], k)]);
        let inv = zs.try_inverse().unwrap_or_else(|| DMatrix::zeros(d, d));
        // U = U0 + Z inv (u_sel - U0_sel).
        let zinv = &z * &inv;
        let u0_sel = DVector::from_fn(d, |a, _| particular[free[a]]);
        let offset = &particular - &zinv * u0_sel;
        let affine = (0..n)
            .map(|i| AffineForm {
                offset: offset[i],
                coefficients: (0..d).map(|k| zinv[(i, k)]).collect(),
            })
            .collect();
        Ok(SolutionSpace {
            rank,
            dimension: d,
            particular: particular.iter().copied().collect(),
            basis: null,
            residual,
            consistent,
            free,
            affine,
        })
    }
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
