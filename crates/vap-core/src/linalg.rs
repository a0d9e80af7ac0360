//! Householder QR least squares with many right-hand sides.
//!
//! One factorisation of the m × k design matrix serves every dimension of the data: the d
//! right-hand sides ride along as extra columns. The normal equations are never formed —
//! Bernstein at n = 30 has cond(A) ≈ 5e8, whose square is beyond f64.

use nalgebra::DMatrix;

use crate::Real;

/// Reusable storage for [`solve_least_squares`]: repeated solves of the same size (the δ
/// search) allocate nothing.
#[derive(Debug, Default, Clone)]
pub struct LsWorkspace {
    diag: Vec<Real>,
}

/// The solution of min_X ‖B − M·X‖_F.
#[derive(Debug, Clone, PartialEq)]
pub struct LsSolution {
    /// X, k × r.
    pub x: DMatrix<Real>,
    /// ‖B − M·X‖_F² summed over all right-hand sides.
    pub residual_sq: Real,
    /// Columns of M that were (numerically) dependent on earlier ones; their coefficient is 0.
    pub rank_deficient: usize,
}

/// Solves min_X ‖B − M·X‖_F by Householder QR, overwriting `m_mat` (m × k) and `b` (m × r).
///
/// Column pivoting is not used: the bases here have a natural order and a column whose
/// remaining norm falls below 1e-13 of the largest is treated as dependent (coefficient 0),
/// which keeps the result finite on degenerate grids.
pub fn solve_least_squares(
    m_mat: &mut DMatrix<Real>,
    b: &mut DMatrix<Real>,
    ws: &mut LsWorkspace,
) -> LsSolution {
    let (m, k) = m_mat.shape();
    let r = b.ncols();
    debug_assert_eq!(b.nrows(), m);
    let steps = k.min(m);
    ws.diag.clear();
    ws.diag.resize(k, 0.0);
    let a = m_mat.as_mut_slice();
    let bs = b.as_mut_slice();
    let mut max_norm: Real = 0.0;
    let mut dependent = vec![false; k];
    for c in 0..steps {
        let (head, tail) = a.split_at_mut((c + 1) * m);
        let col = &mut head[c * m + c..];
        let norm = norm2(col);
        max_norm = max_norm.max(norm);
        if norm <= 1e-13 * max_norm || norm == 0.0 {
            dependent[c] = true;
            continue;
        }
        // v = x − α e₁ with α = −sign(x₀)‖x‖ (no cancellation); H = I − vvᵀ/(−α·v₀).
        let alpha = if col[0] >= 0.0 { -norm } else { norm };
        col[0] -= alpha;
        let beta = -alpha * col[0]; // = vᵀv / 2
        ws.diag[c] = alpha;
        for other in tail.chunks_exact_mut(m) {
            reflect(col, &mut other[c..], beta);
        }
        for rhs in bs.chunks_exact_mut(m) {
            reflect(col, &mut rhs[c..], beta);
        }
    }
    // Back substitution R X = (Qᵀ B)[..k].
    let mut x = DMatrix::zeros(k, r);
    for (ri, rhs) in bs.chunks_exact(m).enumerate() {
        for c in (0..steps).rev() {
            if dependent[c] {
                continue;
            }
            let mut s = rhs[c];
            for cc in c + 1..steps {
                s -= a[cc * m + c] * x[(cc, ri)];
            }
            x[(c, ri)] = s / ws.diag[c];
        }
    }
    let residual_sq = bs
        .chunks_exact(m)
        .map(|rhs| rhs[steps..].iter().map(|v| v * v).sum::<Real>())
        .sum();
    LsSolution {
        x,
        residual_sq,
        rank_deficient: dependent.iter().filter(|&&d| d).count(),
    }
}

/// y ← y − v (vᵀy)/β.
#[inline]
fn reflect(v: &[Real], y: &mut [Real], beta: Real) {
    let s = dot(v, y) / beta;
    for (yi, vi) in y.iter_mut().zip(v) {
        *yi -= s * vi;
    }
}

/// Dot product with four independent accumulators, so the loop vectorises.
#[inline]
pub(crate) fn dot(a: &[Real], b: &[Real]) -> Real {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (x, y) in (&mut ca).zip(&mut cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        s += x * y;
    }
    s
}

/// Euclidean norm, scaled so that huge or tiny entries neither overflow nor underflow.
pub(crate) fn norm2(x: &[Real]) -> Real {
    let scale = x.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return scale;
    }
    if (1e-150..1e150).contains(&scale) {
        return dot(x, x).sqrt();
    }
    let inv = 1.0 / scale;
    scale * x.iter().map(|v| (v * inv) * (v * inv)).sum::<Real>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_overdetermined_system_exactly_when_consistent() {
        // M = [1 t t²] on 5 points, B = 2 − t + 3t².
        let t: [Real; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];
        let mut m = DMatrix::from_fn(5, 3, |j, i| t[j].powi(i as i32));
        let mut b = DMatrix::from_fn(5, 1, |j, _| 2.0 - t[j] + 3.0 * t[j] * t[j]);
        let sol = solve_least_squares(&mut m, &mut b, &mut LsWorkspace::default());
        let expect = [2.0, -1.0, 3.0];
        for (i, e) in expect.iter().enumerate() {
            assert!(
                (sol.x[(i, 0)] - e).abs() < 1e-12,
                "coef {i}: {}",
                sol.x[(i, 0)]
            );
        }
        assert!(sol.residual_sq < 1e-24);
        assert_eq!(sol.rank_deficient, 0);
    }

    #[test]
    fn residual_matches_direct_computation() {
        let mut m = DMatrix::from_fn(7, 2, |j, i| ((j + 1) as Real).powi(i as i32));
        let m0 = m.clone();
        let mut b = DMatrix::from_fn(7, 2, |j, c| ((j * j + c) as Real).sin());
        let b0 = b.clone();
        let sol = solve_least_squares(&mut m, &mut b, &mut LsWorkspace::default());
        let direct = (&b0 - &m0 * &sol.x).norm_squared();
        assert!((direct - sol.residual_sq).abs() < 1e-12 * (1.0 + direct));
        // Optimality: the residual is orthogonal to the columns of M.
        let g = m0.transpose() * (&b0 - &m0 * &sol.x);
        assert!(g.amax() < 1e-10, "gradient {g}");
    }

    #[test]
    fn dependent_column_gets_zero_coefficient_and_stays_finite() {
        let mut m = DMatrix::from_fn(4, 2, |j, _| j as Real + 1.0);
        let mut b = DMatrix::from_fn(4, 1, |j, _| 2.0 * (j as Real + 1.0));
        let sol = solve_least_squares(&mut m, &mut b, &mut LsWorkspace::default());
        assert_eq!(sol.rank_deficient, 1);
        assert!(sol.x.iter().all(|v| v.is_finite()));
        assert!(sol.residual_sq < 1e-20);
    }
}
