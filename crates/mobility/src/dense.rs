//! The dense rank analysis: one SVD of the whole equilibrium matrix. It is the reference the
//! structured analysis (`crate::structured`) is checked against on small models, and the relax
//! assistant's source of an explicit self-stress basis.

use crate::{Column, MAX_DENSE_ENTRIES, MobilityError, RankFacts, active_rows, unit_wrench};
use quasistatic_model::{Body, Dof, Model};

/// Refuses a dense matrix of `rows x cols` past [`MAX_DENSE_ENTRIES`].
pub(crate) fn check_size(model: &Model, rows: usize, cols: usize) -> Result<(), MobilityError> {
    if rows.saturating_mul(cols) > MAX_DENSE_ENTRIES {
        return Err(MobilityError::TooLarge {
            model: model.name().to_string(),
            rows,
            cols,
            megabytes: rows.saturating_mul(cols).saturating_mul(5 * 8) >> 20,
            limit: MAX_DENSE_ENTRIES,
        });
    }
    Ok(())
}

/// The rank facts of the kept columns from one SVD of their dense matrix (the supports from
/// the entries of its orthonormal null bases above 1e-7).
pub(crate) fn facts(
    model: &Model,
    columns: &[Column],
    keep: &[bool],
    tol: f64,
) -> Result<RankFacts, MobilityError> {
    let rows_of = active_rows(model.space());
    let dim = rows_of.len();
    let n = model.parts().len();
    let kept: Vec<usize> = (0..columns.len()).filter(|k| keep[*k]).collect();
    let mut a = faer::Mat::<f64>::zeros(dim * n, kept.len());
    for (col, &k) in kept.iter().enumerate() {
        let j = &model.joints()[columns[k].joint];
        for (body, sign) in [(j.child, 1.0), (j.parent, -1.0)] {
            if let Body::Part(p) = body {
                for (r, &i) in rows_of.iter().enumerate() {
                    a[(p.0 * dim + r, col)] += sign * columns[k].wrench[i];
                }
            }
        }
    }
    let (rank, left, right, smallest) = rank_and_nulls(&a, tol)?;
    let mut column_redundant = vec![false; columns.len()];
    for v in &right {
        for (col, x) in v.iter().enumerate() {
            if x.abs() > 1e-7 {
                column_redundant[kept[col]] = true;
            }
        }
    }
    let mut moving = vec![false; n];
    for v in &left {
        for (row, x) in v.iter().enumerate() {
            if x.abs() > 1e-7 {
                moving[row / dim] = true;
            }
        }
    }
    Ok(RankFacts {
        rank,
        hyperstatism: kept.len() - rank,
        mobility: dim * n - rank,
        column_redundant,
        moving,
        smallest,
    })
}

/// The equilibrium matrix of all joint reactions at a pose, with what each column is.
pub(crate) struct Equilibrium {
    /// `dim * parts` rows, one column per constrained joint axis (unit wrenches, normalised).
    pub(crate) a: faer::Mat<f64>,
    /// Per column: the joint and its unit wrench.
    pub(crate) columns: Vec<(usize, [f64; 6])>,
    /// Per column: the constrained axis.
    pub(crate) column_dofs: Vec<Dof>,
}

/// Builds the equilibrium matrix, refusing sizes the dense analysis cannot take on.
pub(crate) fn equilibrium_matrix(
    model: &Model,
    pose: &quasistatic_model::Pose,
) -> Result<Equilibrium, MobilityError> {
    let rows_of = active_rows(model.space());
    let dim = rows_of.len();
    let n = model.parts().len();
    let equations = dim * n;
    // Columns: every constrained axis of every joint.
    let mut columns: Vec<(usize, [f64; 6])> = Vec::new();
    let mut column_dofs: Vec<Dof> = Vec::new();
    for (ji, j) in model.joints().iter().enumerate() {
        for d in j.dofs.constrained(model.space_dofs()) {
            columns.push((
                ji,
                unit_wrench(d, pose.joint_origin[ji], &pose.joint_axes[ji]),
            ));
            column_dofs.push(d);
        }
    }
    let c = columns.len();
    check_size(model, equations, c)?;
    let mut a = faer::Mat::<f64>::zeros(equations, c);
    for (col, (ji, w)) in columns.iter().enumerate() {
        let j = &model.joints()[*ji];
        let norm = w
            .iter()
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt()
            .max(f64::MIN_POSITIVE);
        for (body, sign) in [(j.child, 1.0), (j.parent, -1.0)] {
            if let Body::Part(p) = body {
                for (r, &k) in rows_of.iter().enumerate() {
                    a[(p.0 * dim + r, col)] += sign * w[k] / norm;
                }
            }
        }
    }
    Ok(Equilibrium {
        a,
        columns,
        column_dofs,
    })
}

type Nulls = (usize, Vec<Vec<f64>>, Vec<Vec<f64>>, f64);

/// Rank, a basis of the left null space, a basis of the null space, and the smallest relative
/// singular value counted in the rank.
pub(crate) fn rank_and_nulls(a: &faer::Mat<f64>, tol: f64) -> Result<Nulls, MobilityError> {
    let (m, n) = (a.nrows(), a.ncols());
    if m == 0 || n == 0 {
        let left = (0..m)
            .map(|i| (0..m).map(|k| if k == i { 1.0 } else { 0.0 }).collect())
            .collect();
        let right = (0..n)
            .map(|i| (0..n).map(|k| if k == i { 1.0 } else { 0.0 }).collect())
            .collect();
        return Ok((0, left, right, 1.0));
    }
    // The full SVD, sequential: at these sizes threads only slow it down, and a library must
    // not change faer's global parallelism for its users.
    let k = m.min(n);
    let mut s = faer::diag::Diag::<f64>::zeros(k);
    let mut u = faer::Mat::<f64>::zeros(m, m);
    let mut v = faer::Mat::<f64>::zeros(n, n);
    let par = faer::Par::Seq;
    let full = faer::linalg::svd::ComputeSvdVectors::Full;
    let mut buffer = faer::dyn_stack::MemBuffer::new(faer::linalg::svd::svd_scratch::<f64>(
        m,
        n,
        full,
        full,
        par,
        Default::default(),
    ));
    faer::linalg::svd::svd(
        a.as_ref(),
        s.as_mut(),
        Some(u.as_mut()),
        Some(v.as_mut()),
        par,
        faer::dyn_stack::MemStack::new(&mut buffer),
        Default::default(),
    )
    .map_err(|_| MobilityError::Decomposition { rows: m, cols: n })?;
    let s = s.column_vector();
    let smax = (0..k).map(|i| s[i]).fold(0.0f64, f64::max);
    let rank = (0..k).filter(|&i| s[i] > tol * smax).count();
    let smallest = (0..k)
        .map(|i| s[i])
        .filter(|&x| x > tol * smax)
        .fold(f64::INFINITY, f64::min)
        / smax.max(f64::MIN_POSITIVE);
    let left = (rank..m)
        .map(|c| (0..m).map(|r| u[(r, c)]).collect())
        .collect();
    let right = (rank..n)
        .map(|c| (0..n).map(|r| v[(r, c)]).collect())
        .collect();
    Ok((rank, left, right, smallest))
}
