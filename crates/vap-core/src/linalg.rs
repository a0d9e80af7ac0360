//! Householder QR least squares with many right-hand sides.
//!
//! One factorisation of the m × k design matrix serves every dimension of the data: the d
//! right-hand sides ride along as extra columns. The normal equations are never formed —
//! Bernstein at n = 30 has cond(A) ≈ 5e8, whose square is beyond f64.
//!
//! # Blocked Householder (compact WY)
//!
//! Columns are factored in panels of [`PANEL`]. Inside a panel each reflector
//! H_c = I − v_c v_cᵀ/β_c is applied column by column (level 2). The panel's reflectors then
//! act on everything to their right — the later columns and all right-hand sides — at once as
//! H_{p}⋯H_{p+b−1} = I − V·T·Vᵀ (Schreiber–Van Loan; T upper triangular, b × b), i.e.
//! C ← C − V·(Tᵀ·(Vᵀ·C)): two matrix products, which nalgebra hands to `matrixmultiply` and
//! which pick AVX2/FMA/AVX-512 kernels at run time on x86-64 (no target flags, plain code on
//! wasm32). Rounding behaviour is that of Householder QR: backward stable, no squaring of the
//! condition number. Rows below a panel's profile (where it and every column before it are
//! zero) are left out of its reflectors: at large δ the N-Bernstein design is nearly banded.
//! Where it is banded enough, the encoder uses the row-block solver of `band.rs` instead,
//! whose reflectors do not fill in between the top rows and the band.
//!
//! # Krylov (N-Bernstein, pinned)
//!
//! [`krylov_least_squares`] solves the same problem in O(m·k) for the N-Bernstein basis, whose
//! columns are a Krylov sequence (each the previous times a per-sample ratio): Lanczos builds
//! the orthonormal basis and R comes from its tridiagonal matrix. It checks its own result and
//! declines when Lanczos has lost orthogonality or a column is nearly dependent; the encoder
//! then uses Householder. On the 210 LASA demonstrations (n = 5…40, 21 values of δ from 1e-2
//! to 1e5, 30 870 fits, `vap-bench krylov`) it served 19 896 of the 22 050 fits with
//! δ ≤ 1000 (90 %). Its errors and fitted curves differ from Householder's by less than 1e-9
//! (relative) up to n = 30, and by at most 5.8e-7 and 1.6e-7 at n = 40, in both directions
//! (123 fits worse by more than 1e-9, 130 better): there cond(A) puts both methods' rounding
//! at that level.

use nalgebra::{DMatrix, DMatrixView, DMatrixViewMut};

use crate::Real;

/// Columns per panel of the blocked factorisation. 8 matches the 8-row micro-kernels of
/// `matrixmultiply` (and nalgebra only dispatches products whose sides all exceed 5).
const PANEL: usize = 8;

/// Reusable storage for [`solve_least_squares`]: repeated solves of the same size (the δ
/// search) allocate nothing but the solution.
#[derive(Debug, Default, Clone)]
pub struct LsWorkspace {
    diag: Vec<Real>,
    /// [M | B], m × (k + r), for [`solve_least_squares`].
    combined: DMatrix<Real>,
    /// The panel's reflectors, rows × b (zeros above each v's first entry), column-major.
    /// The panel buffers are plain vectors viewed at each panel's size, so nothing is
    /// reallocated from panel to panel.
    v: Vec<Real>,
    /// Vᵀ, b × rows (an explicit copy: nalgebra's transposed products do not reach the fast
    /// kernels).
    vt: Vec<Real>,
    /// T, b × b.
    t: DMatrix<Real>,
    /// VᵀV, b × b.
    gram: Vec<Real>,
    /// Vᵀ·C and Tᵀ·(Vᵀ·C), b × (columns to the right).
    y: Vec<Real>,
    y2: Vec<Real>,
    dependent: Vec<bool>,
    /// The row where reflector c starts (the number of independent columns before c).
    prow: Vec<usize>,
    /// The row below which columns ..=c are zero (and stay zero).
    limit: Vec<usize>,
    /// Per design column, the first row that may be nonzero (m for none).
    first: Vec<usize>,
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
/// which keeps the result finite on degenerate grids. A dependent column gets no reflector and
/// the next column's reflector starts on the same row, so R is a staircase and the residual
/// (rows from the rank down) stays exact. On return `m_mat` holds R and `b` holds Qᵀ·B.
pub fn solve_least_squares(
    m_mat: &mut DMatrix<Real>,
    b: &mut DMatrix<Real>,
    ws: &mut LsWorkspace,
) -> LsSolution {
    let (m, k) = m_mat.shape();
    let r = b.ncols();
    debug_assert_eq!(b.nrows(), m);
    let mut combined = std::mem::take(&mut ws.combined);
    if combined.shape() != (m, k + r) {
        combined = DMatrix::zeros(m, k + r);
    }
    combined.as_mut_slice()[..m * k].copy_from_slice(m_mat.as_slice());
    combined.as_mut_slice()[m * k..].copy_from_slice(b.as_slice());
    let sol = solve_least_squares_combined(&mut combined, k, ws);
    m_mat.copy_from_slice(&combined.as_slice()[..m * k]);
    b.copy_from_slice(&combined.as_slice()[m * k..]);
    ws.combined = combined;
    sol
}

/// As [`solve_least_squares`], on one m × (k + r) matrix [M | B] (M its first k columns),
/// overwritten by [R | Qᵀ·B]. Saves the copies when the caller can build [M | B] directly.
pub fn solve_least_squares_combined(
    w: &mut DMatrix<Real>,
    k: usize,
    ws: &mut LsWorkspace,
) -> LsSolution {
    let (m, total) = w.shape();
    assert!(
        k <= total,
        "design columns {k} exceed the {total} columns given"
    );
    let r = total - k;
    let steps = k.min(m);
    ws.diag.clear();
    ws.diag.resize(k, 0.0);
    ws.dependent.clear();
    ws.dependent.resize(k, true);
    ws.prow.clear();
    ws.prow.resize(k, m);
    // The profile: no reflector of columns ..=c reaches below row limit[c] (the last nonzero
    // row of those columns), since a reflector only mixes rows where its column or an earlier
    // one was nonzero. Bases at large δ are nearly banded, and with entries below 1e-20
    // zeroed the reflectors there span a fraction of the rows.
    ws.limit.clear();
    ws.first.clear();
    let mut lim = 0;
    for col in w.as_slice()[..m * k].chunks_exact(m) {
        let last = col.iter().rposition(|&v| v != 0.0).map_or(0, |j| j + 1);
        lim = lim.max(last);
        ws.limit.push(lim);
        ws.first
            .push(col.iter().position(|&v| v != 0.0).unwrap_or(m));
    }
    let mut max_norm: Real = 0.0;
    let mut rank = 0;
    let mut p0 = 0;
    while p0 < steps && rank < m {
        let p1 = (p0 + PANEL).min(steps);
        let row0 = rank;
        rank = factor_panel(w, p0, p1, row0, &mut max_norm, ws);
        if p1 < total {
            // Design columns that are zero on every row the panel's reflectors touch are left
            // as they are (at large δ, those past the band): the update would add V·0.
            let lim = ws.limit[p1 - 1].max(row0);
            let end = (p1..k)
                .rev()
                .find(|&l| ws.first[l] < lim)
                .map_or(p1, |l| l + 1);
            for f in &mut ws.first[p1..end] {
                *f = (*f).min(row0);
            }
            apply_panel(w, p0, p1, row0, ws, end);
        }
        p0 = p1;
    }
    let a = w.as_slice();
    let (a, bs) = a.split_at(m * k);
    // Back substitution R X = (Qᵀ B)[..rank], row prow[c] for column c.
    let mut x = DMatrix::zeros(k, r);
    for (ri, rhs) in bs.chunks_exact(m).enumerate() {
        for c in (0..k).rev() {
            if ws.dependent[c] {
                continue;
            }
            let row = ws.prow[c];
            let mut s = rhs[row];
            for cc in c + 1..k {
                s -= a[cc * m + row] * x[(cc, ri)];
            }
            x[(c, ri)] = s / ws.diag[c];
        }
    }
    let residual_sq = bs
        .chunks_exact(m)
        .map(|rhs| rhs[rank..].iter().map(|v| v * v).sum::<Real>())
        .sum();
    LsSolution {
        x,
        residual_sq,
        rank_deficient: ws.dependent.iter().filter(|&&d| d).count(),
    }
}

/// The triangle of the last [`solve_least_squares_combined`] on `w` (m × (k + r), as it
/// returned it): G (k × k) and Y (k × r) with ‖B − M·X‖²_F = residual_sq + ‖G·X − Y‖²_F for
/// every X, so a constrained problem on X can be solved on k rows instead of m.
///
/// Row i of G is R's row i (upper triangular, a staircase where a column was dependent); rows
/// from the rank down are zero. A dependent column keeps its entries above the rank it met
/// (what the reflectors before it left) and drops its remainder, which is below 1e-13 of the
/// largest column's norm.
pub(crate) fn least_squares_triangle(
    w: &DMatrix<Real>,
    k: usize,
    ws: &LsWorkspace,
) -> (DMatrix<Real>, DMatrix<Real>) {
    let (m, total) = w.shape();
    let r = total - k;
    let a = w.as_slice();
    let mut g = DMatrix::zeros(k, k);
    let mut row = 0;
    for c in 0..k {
        let col = &a[c * m..(c + 1) * m];
        for i in 0..row.min(m) {
            g[(i, c)] = col[i];
        }
        if !ws.dependent[c] && row < m {
            g[(row, c)] = ws.diag[c];
            row += 1;
        }
    }
    let rank = row;
    let mut y = DMatrix::zeros(k, r);
    for j in 0..r {
        let rhs = &a[(k + j) * m..(k + j + 1) * m];
        for i in 0..rank.min(k) {
            y[(i, j)] = rhs[i];
        }
    }
    (g, y)
}

/// Householder reflectors for columns p0..p1 (level 2, inside the panel only), the first one
/// starting on row `row0`; returns the row after the last one (the rank so far). Reflector c is
/// stored in column c from row prow[c] down (v₀ = x₀ − α); 1/β (β = −α·v₀ = vᵀv/2) goes to
/// `ws.t[c−p0, c−p0]` (0 for a dependent column, whose reflector is the identity), and
/// α = R_{prow[c], c} to `ws.diag`.
fn factor_panel(
    w: &mut DMatrix<Real>,
    p0: usize,
    p1: usize,
    row0: usize,
    max_norm: &mut Real,
    ws: &mut LsWorkspace,
) -> usize {
    let m = w.nrows();
    let b = p1 - p0;
    resize(&mut ws.t, b, b);
    ws.t.fill(0.0);
    let a = w.as_mut_slice();
    let mut row = row0;
    for c in p0..p1 {
        if row >= m {
            break;
        }
        let (head, tail) = a.split_at_mut((c + 1) * m);
        let lim = ws.limit[c].max(row);
        let col = &mut head[c * m + row..c * m + lim];
        let norm = norm2(col);
        *max_norm = max_norm.max(norm);
        if norm <= 1e-13 * *max_norm || norm == 0.0 {
            continue;
        }
        // v = x − α e₁ with α = −sign(x₀)‖x‖ (no cancellation); H = I − vvᵀ/(−α·v₀).
        let alpha = if col[0] >= 0.0 { -norm } else { norm };
        col[0] -= alpha;
        let beta = -alpha * col[0]; // = vᵀv / 2
        ws.diag[c] = alpha;
        ws.dependent[c] = false;
        ws.prow[c] = row;
        ws.t[(c - p0, c - p0)] = 1.0 / beta;
        reflect_many(col, &mut tail[..(p1 - c - 1) * m], m, row, beta);
        row += 1;
    }
    row
}

/// Applies the panel's reflectors (columns p0..p1, starting on row `row0`) to the columns
/// p1..end and to the right-hand sides (columns k.., after the design's k; `end` ≤ k, and
/// the columns end..k must be zero on the reflectors' rows): C ← (I − V T Vᵀ)ᵀ C =
/// C − V·(Tᵀ·(Vᵀ·C)).
fn apply_panel(
    w: &mut DMatrix<Real>,
    p0: usize,
    p1: usize,
    row0: usize,
    ws: &mut LsWorkspace,
    end: usize,
) {
    let (m, total) = w.shape();
    // Rows from limit[p1 − 1] down are zero in every reflector of the panel.
    let (b, rows, nc) = (p1 - p0, ws.limit[p1 - 1].max(row0) - row0, total - p1);
    if rows == 0 {
        return;
    }
    // V with explicit zeros above each reflector's first entry, and its transpose.
    grow(&mut ws.v, rows * b);
    grow(&mut ws.vt, rows * b);
    for c in 0..b {
        let src = &w.as_slice()[(p0 + c) * m + row0..(p0 + c) * m + row0 + rows];
        let dst = &mut ws.v[c * rows..(c + 1) * rows];
        if ws.dependent[p0 + c] {
            dst.fill(0.0);
        } else {
            let start = ws.prow[p0 + c] - row0;
            dst[..start].fill(0.0);
            dst[start..].copy_from_slice(&src[start..]);
        }
    }
    // Row by row: contiguous writes, b sequential read streams. (Copying 8-row tiles instead
    // measured the same.)
    for (r, row) in ws.vt[..rows * b].chunks_exact_mut(b).enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x = ws.v[c * rows + r];
        }
    }
    let v = DMatrixView::from_slice(&ws.v[..rows * b], rows, b);
    let vt = DMatrixView::from_slice(&ws.vt[..rows * b], b, rows);
    // T of the forward product H₀H₁⋯ (LAPACK dlarft): T[..i, i] = −τ_i·T[..i, ..i]·(Vᵀv_i)[..i].
    // nalgebra hands a product to `matrixmultiply` only when every side exceeds 5; below
    // that its fallback is a slow axpy loop, so small panels (the last one) and the last
    // columns (the right-hand sides alone) take dot products and axpys here instead.
    let small_gram = b <= 5 || nc <= 5;
    grow(&mut ws.gram, b * b);
    let mut gram = DMatrixViewMut::from_slice(&mut ws.gram[..b * b], b, b);
    if small_gram {
        for i in 0..b {
            for l in 0..b {
                gram[(l, i)] = dot(
                    &ws.v[l * rows..(l + 1) * rows],
                    &ws.v[i * rows..(i + 1) * rows],
                );
            }
        }
    } else {
        gram.gemm(1.0, &vt, &v, 0.0);
    }
    for i in 1..b {
        let tau = ws.t[(i, i)];
        if tau == 0.0 {
            continue;
        }
        for row in 0..i {
            let mut s = 0.0;
            for l in row..i {
                s += ws.t[(row, l)] * gram[(l, i)];
            }
            ws.t[(row, i)] = -tau * s;
        }
    }
    // The trailing design columns that need it, then the right-hand sides (one run when
    // they meet).
    let k = ws.diag.len();
    let runs = if end >= k {
        [(p1, total - p1), (total, 0)]
    } else {
        [(p1, end - p1), (k, total - k)]
    };
    for (c0, nc) in runs {
        if nc == 0 {
            continue;
        }
        let small = b <= 5 || nc <= 5;
        grow(&mut ws.y, b * nc);
        grow(&mut ws.y2, b * nc);
        let mut y = DMatrixViewMut::from_slice(&mut ws.y[..b * nc], b, nc);
        let mut y2 = DMatrixViewMut::from_slice(&mut ws.y2[..b * nc], b, nc);
        if small {
            for col in 0..nc {
                let c = &w.as_slice()[(c0 + col) * m + row0..(c0 + col + 1) * m];
                for l in 0..b {
                    y[(l, col)] = dot(&ws.v[l * rows..(l + 1) * rows], c);
                }
            }
        } else {
            y.gemm(1.0, &vt, &w.view((row0, c0), (rows, nc)), 0.0);
        }
        // y2 = Tᵀ·y (T upper triangular, so Tᵀ lower).
        for col in 0..nc {
            for i in 0..b {
                let mut s = 0.0;
                for l in 0..=i {
                    s += ws.t[(l, i)] * y[(l, col)];
                }
                y2[(i, col)] = s;
            }
        }
        if small {
            for col in 0..nc {
                let c = &mut w.as_mut_slice()[(c0 + col) * m + row0..(c0 + col + 1) * m];
                for l in 0..b {
                    let s = y2[(l, col)];
                    for (ci, vi) in c.iter_mut().zip(&ws.v[l * rows..(l + 1) * rows]) {
                        *ci -= s * vi;
                    }
                }
            }
        } else {
            w.view_mut((row0, c0), (rows, nc)).gemm(-1.0, &v, &y2, 1.0);
        }
    }
}

impl KrylovWorkspace {
    /// B − M·X of the last solve that succeeded, m × r column-major.
    pub(crate) fn residual(&self) -> &[Real] {
        &self.e
    }
}

/// Reusable storage for [`krylov_least_squares`].
#[derive(Debug, Default, Clone)]
pub struct KrylovWorkspace {
    q_prev: Vec<Real>,
    q: Vec<Real>,
    w: Vec<Real>,
    /// The first two Lanczos vectors (the last one is checked against them).
    q0: Vec<Real>,
    q1: Vec<Real>,
    /// Q·Qᵀ·B, m × r.
    proj: Vec<Real>,
    /// The residual B − M·X of the coefficients found, m × r.
    e: Vec<Real>,
    alpha: Vec<Real>,
    beta: Vec<Real>,
    /// Qᵀ·B, k × r (row-major by step).
    gamma: Vec<Real>,
    /// R̂, k × k column-major, each column scaled to unit norm.
    r_hat: Vec<Real>,
    lambda: Vec<Real>,
    /// Zeros standing in for a second right-hand side and its projection (one-dim data).
    spare: Vec<Real>,
}

/// Least squares min_X ‖B − M·X‖_F for a Vandermonde-like design in O(m·k): column i of M
/// (m × k, column-major) is u ⊙ xⁱ · e^{s_i} up to rounding, u its first column, x ≥ 0 a
/// weight per row and s = `log_scale` (s₀ = 0). That is the N-Bernstein basis: its columns
/// are consecutive ratios of one another (module docs of [`crate::basis`]).
///
/// The columns span the Krylov space of diag(x) from u, so Lanczos' three-term recurrence
/// (the Stieltjes procedure for the discrete inner product; Reichel, "Fast QR decomposition
/// of Vandermonde-like matrices and polynomial least squares approximation", SIAM J. Matrix
/// Anal. Appl. 12, 1991) gives an orthonormal basis Q of the column space one vector at a
/// time, with M = Q·R. R needs no products with M: column i+1 of R is the tridiagonal
/// Lanczos matrix times column i. Then R·X = Qᵀ·B as in Householder QR. The work is ≈ 14
/// flops per entry instead of Householder's 2k, and no k-column matrix is written.
///
/// Lanczos without reorthogonalisation is exact only while its vectors stay orthogonal, and
/// the recurrence stands for M only where u does not underflow; so the result is checked and
/// `None` returned (the caller falls back to Householder) unless: the last vector is
/// orthogonal to the first two to 1e-10; R's diagonal spans less than 1e13 (no column is
/// nearly dependent, where Householder's rank rule should decide); and the residual of the
/// coefficients found, B − M·X with the given M, matches the projection's, B − Q·Qᵀ·B, to
/// 1e-8 (so X reaches the Krylov space's optimum, and Q spans M's columns).
pub(crate) fn krylov_least_squares(
    design: &[Real],
    x: &[Real],
    log_scale: &[Real],
    rhs: &[Real],
    ws: &mut KrylovWorkspace,
) -> Option<LsSolution> {
    let m = x.len();
    let k = log_scale.len();
    if k < 2 || m < k || design.len() != m * k || !rhs.len().is_multiple_of(m) {
        return None;
    }
    let r = rhs.len() / m;
    let u = &design[..m];
    let nu = norm2(u);
    if !(nu.is_finite() && nu > 0.0) {
        return None;
    }
    for buf in [&mut ws.q_prev, &mut ws.q, &mut ws.w, &mut ws.q0, &mut ws.q1] {
        buf.clear();
        buf.resize(m, 0.0);
    }
    ws.proj.clear();
    ws.proj.resize(m * r, 0.0);
    ws.gamma.clear();
    ws.gamma.resize(k * r, 0.0);
    ws.alpha.clear();
    ws.beta.clear();
    // One pass over the samples per step, fused over the first two right-hand sides (any
    // further ones get their own dot and update): it writes q = w/β, adds γ_c·q to the
    // projections, forms the next w = x⊙q − β·q_prev − α·q in place and sums what the next
    // step needs from it: wᵀw (β'²), wᵀ(x⊙w), wᵀq and wᵀb_c. The next step's α' = q'ᵀ(x⊙q') −
    // β'·q'ᵀq (the stable form, with its sum split) and γ'_c = q'ᵀb_c follow from those sums
    // without reading q' = w/β' first, so each vector is read once per step, not twice.
    let fused = r.min(2);
    // With one right-hand side the second slot reads and updates zeros.
    ws.spare.clear();
    ws.spare.resize(if r == 1 { 2 * m } else { 0 }, 0.0);
    ws.w.copy_from_slice(u);
    let mut scale = 1.0 / nu;
    // Step 0's sums (q_prev is zero); the pass rewrites q₀ the same way.
    let b1 = if r == 1 { &ws.spare[..m] } else { &rhs[m..] };
    let [g0, g1, xq, _] = lanczos_first(u, scale, &mut ws.q, &ws.q_prev, x, [rhs, b1]);
    let (mut g, mut a, mut beta) = ([g0, g1], xq, 0.0);
    for step in 0..k {
        ws.gamma[step * r] = g[0];
        if r > 1 {
            ws.gamma[step * r + 1] = g[1];
        }
        let spare_len = ws.spare.len();
        let (spare_b, spare_p) = ws.spare.split_at_mut(m.min(spare_len));
        let b1 = if r == 1 { &*spare_b } else { &rhs[m..] };
        let (p0, rest) = ws.proj.split_at_mut(m);
        let p1 = if r == 1 { spare_p } else { rest };
        let last = step + 1 == k;
        let sums = if last {
            for (((qo, &wj), a0), a1) in ws.q.iter_mut().zip(&ws.w).zip(p0).zip(p1) {
                let v = wj * scale;
                *qo = v;
                *a0 += g[0] * v;
                *a1 += g[1] * v;
            }
            [0.0; 5]
        } else {
            lanczos_step(
                &mut ws.w,
                scale,
                &mut ws.q,
                &ws.q_prev,
                x,
                [a, beta],
                g,
                [p0, p1],
                [rhs, b1],
            )
        };
        for c in fused..r {
            let gc = dot(&ws.q, &rhs[c * m..(c + 1) * m]);
            ws.gamma[step * r + c] = gc;
            for (pj, &qj) in ws.proj[c * m..(c + 1) * m].iter_mut().zip(&ws.q) {
                *pj += gc * qj;
            }
        }
        if step == 0 {
            ws.q0.copy_from_slice(&ws.q);
        } else if step == 1 {
            ws.q1.copy_from_slice(&ws.q);
        }
        if last {
            break;
        }
        let [ss, xss, wq, wb0, wb1] = sums;
        std::mem::swap(&mut ws.q_prev, &mut ws.q);
        let (b, next_a, next_g) = if (1e-280..1e280).contains(&ss) && xss.is_finite() {
            let b = ss.sqrt();
            (b, xss / ss - wq, [wb0 / b, wb1 / b])
        } else {
            // Out of the sums' safe range: normalise first, then sum over q' (the old order).
            let b = norm2(&ws.w);
            let b1 = if r == 1 { &ws.spare[..m] } else { &rhs[m..] };
            let [g0, g1, xq, qp] =
                lanczos_first(&ws.w, 1.0 / b, &mut ws.q, &ws.q_prev, x, [rhs, b1]);
            (b, xq - b * qp, [g0, g1])
        };
        if !(b.is_finite() && b > 0.0 && a.is_finite() && next_a.is_finite()) {
            return None;
        }
        ws.alpha.push(a);
        ws.beta.push(b);
        scale = 1.0 / b;
        beta = b;
        a = next_a;
        g = next_g;
    }
    if k >= 3 && (dot(&ws.q, &ws.q0).abs() > 1e-10 || dot(&ws.q, &ws.q1).abs() > 1e-10) {
        return None;
    }
    // R̂: column 0 = e₀, column i = J·(column i−1), normalised (J tridiagonal: α on the
    // diagonal, β_p between p−1 and p); λ_i = ln of column i's scale in M = Q·R̂·diag(e^λ).
    ws.r_hat.clear();
    ws.r_hat.resize(k * k, 0.0);
    ws.lambda.clear();
    ws.r_hat[0] = 1.0;
    let mut log_rho = 0.0;
    ws.lambda.push(nu.ln() + log_scale[0]);
    for i in 1..k {
        let (prev, cur) = ws.r_hat.split_at_mut(i * k);
        let prev = &prev[(i - 1) * k..];
        let cur = &mut cur[..k];
        for p in 0..=i {
            let mut v = 0.0;
            if p >= 1 {
                v += ws.beta[p - 1] * prev[p - 1];
            }
            if p < i {
                v += ws.alpha[p] * prev[p];
                if p + 1 < i {
                    v += ws.beta[p] * prev[p + 1];
                }
            }
            cur[p] = v;
        }
        let rho = norm2(&cur[..=i]);
        if !(rho.is_finite() && rho > 0.0) {
            return None;
        }
        for v in &mut cur[..=i] {
            *v /= rho;
        }
        log_rho += rho.ln();
        ws.lambda.push(nu.ln() + log_scale[i] + log_rho);
    }
    let diag = |i: usize| ws.lambda[i] + ws.r_hat[i * k + i].abs().ln();
    let (lo, hi) = (0..k).fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), i| {
        let d = diag(i);
        (lo.min(d), hi.max(d))
    });
    let spread = hi - lo;
    if spread.is_nan() || spread > 13.0 * std::f64::consts::LN_10 {
        return None;
    }
    // R̂·ĉ = γ, X_i = ĉ_i·e^{−λ_i}.
    let mut sol = DMatrix::zeros(k, r);
    for c in 0..r {
        for i in (0..k).rev() {
            let mut s = ws.gamma[i * r + c];
            for l in i + 1..k {
                s -= ws.r_hat[l * k + i] * sol[(l, c)];
            }
            sol[(i, c)] = s / ws.r_hat[i * k + i];
        }
        for i in 0..k {
            sol[(i, c)] *= (-ws.lambda[i]).exp();
        }
    }
    if !sol.iter().all(|v| v.is_finite()) {
        return None;
    }
    // The residual of these coefficients on the given M, against the projection's.
    ws.e.clear();
    ws.e.extend_from_slice(&rhs[..m * r]);
    // E = B − M·X.
    subtract_columns(&mut ws.e, m, design, &(0..k), |i, c| sol[(i, c)]);
    // 1e-8 (of ‖E‖², so 5e-9 of the error): a design as ill-conditioned as n = 30 at small δ
    // (nearly Bernstein, cond ≈ 1e9) leaves mismatches of 1–3e-9 from rounding alone, while a
    // Lanczos run that lost orthogonality misses by far more (n = 45: 1e-6).
    let (mut residual_sq, mut projected_sq, mut rhs_sq) = (0.0, 0.0, 0.0);
    for ((b, p), e) in rhs
        .chunks_exact(m)
        .zip(ws.proj.chunks_exact(m))
        .zip(ws.e.chunks_exact(m))
    {
        residual_sq += dot(e, e);
        rhs_sq += dot(b, b);
        projected_sq += b
            .iter()
            .zip(p)
            .map(|(bj, pj)| (bj - pj) * (bj - pj))
            .sum::<Real>();
    }
    let floor = 1e-26 * rhs_sq;
    let mismatch = (residual_sq - projected_sq).abs();
    if mismatch.is_nan() || mismatch > 1e-8 * projected_sq + floor {
        return None;
    }
    Some(LsSolution {
        x: sol,
        residual_sq,
        rank_deficient: 0,
    })
}

/// E_c −= Σ_i coef(i, c)·col_i over the columns `order` of `cols` (m rows each, column-major),
/// for every m-row column E_c of `e`: the columns in groups of four, in that order, each
/// group's sum Σ coef·col formed left to right and then subtracted (the rest of the columns
/// one at a time), and each column read once for two of E's columns. The Krylov check and
/// the encoder's error measures both form residuals with it, so the same columns in the same
/// order give the same residual to the bit. (One column at a time read and wrote E once per
/// column: the loop was bound by those loads and stores.)
pub(crate) fn subtract_columns(
    e: &mut [Real],
    m: usize,
    cols: &[Real],
    order: &(impl Iterator<Item = usize> + Clone),
    coef: impl Fn(usize, usize) -> Real,
) {
    let order: Vec<usize> = order.clone().collect();
    subtract_ordered_columns(e, m, cols, &order, &coef);
}

crate::simd::avx2_dispatch! {
    /// [`subtract_columns`] over the columns `order`, compiled for AVX2 where the CPU has it.
    fn subtract_ordered_columns(
        e: &mut [Real],
        m: usize,
        cols: &[Real],
        order: &[usize],
        coef: &dyn Fn(usize, usize) -> Real,
    ) = subtract_columns_lanes
}

#[inline(always)]
fn subtract_columns_lanes(
    e: &mut [Real],
    m: usize,
    cols: &[Real],
    order: &[usize],
    coef: &dyn Fn(usize, usize) -> Real,
) {
    let col = |i: usize| &cols[i * m..(i + 1) * m];
    for (pair, e) in e.chunks_mut(2 * m).enumerate() {
        let c = 2 * pair;
        let (e0, e1) = e.split_at_mut(m);
        let mut groups = order.chunks_exact(4);
        for g in groups.by_ref() {
            let (va, vb, vc, vd) = (col(g[0]), col(g[1]), col(g[2]), col(g[3]));
            let x0 = [coef(g[0], c), coef(g[1], c), coef(g[2], c), coef(g[3], c)];
            if e1.is_empty() {
                for ((((a, &p), &q), &r), &s) in e0.iter_mut().zip(va).zip(vb).zip(vc).zip(vd) {
                    *a -= x0[0] * p + x0[1] * q + x0[2] * r + x0[3] * s;
                }
            } else {
                let x1 = [
                    coef(g[0], c + 1),
                    coef(g[1], c + 1),
                    coef(g[2], c + 1),
                    coef(g[3], c + 1),
                ];
                for (((((a, b), &p), &q), &r), &s) in e0
                    .iter_mut()
                    .zip(e1.iter_mut())
                    .zip(va)
                    .zip(vb)
                    .zip(vc)
                    .zip(vd)
                {
                    *a -= x0[0] * p + x0[1] * q + x0[2] * r + x0[3] * s;
                    *b -= x1[0] * p + x1[1] * q + x1[2] * r + x1[3] * s;
                }
            }
        }
        for &i in groups.remainder() {
            let x0 = coef(i, c);
            if e1.is_empty() {
                for (a, &v) in e0.iter_mut().zip(col(i)) {
                    *a -= x0 * v;
                }
            } else {
                let x1 = coef(i, c + 1);
                for ((a, b), &v) in e0.iter_mut().zip(e1.iter_mut()).zip(col(i)) {
                    *a -= x0 * v;
                    *b -= x1 * v;
                }
            }
        }
    }
}

/// Lanes of the fused Lanczos passes' sums (independent accumulators, so the loops vectorise).
const LANES: usize = 4;

/// The sum of four lanes, paired as vector registers hold them ([0, 1] and [2, 3] in two SSE
/// registers, all four in one AVX register: first the halves' sum, then its two entries).
/// Another order (say (a₀ + a₁) + …) makes the compiler shuffle lanes in every iteration of
/// the loop that fills them, which made these loops twice as slow.
fn lane_sum(a: [Real; LANES]) -> Real {
    (a[0] + a[2]) + (a[1] + a[3])
}

/// [`lane_sum`] for eight lanes (two AVX or four SSE registers).
pub(crate) fn lane_sum8(a: [Real; 8]) -> Real {
    ((a[0] + a[4]) + (a[2] + a[6])) + ((a[1] + a[5]) + (a[3] + a[7]))
}

/// The sums a Lanczos step starts from, over q = scale·src (written): (qᵀb₀, qᵀb₁, qᵀ(x⊙q),
/// qᵀq_prev). For the first step, and for a step whose w is too large or small to sum
/// unnormalised ([`lanczos_step`] sums over w instead). Kept out of line: inlined into the
/// solver, the compiler vectorised it worse.
#[inline(never)]
fn lanczos_first(
    src: &[Real],
    scale: Real,
    q: &mut [Real],
    q_prev: &[Real],
    x: &[Real],
    [b0, b1]: [&[Real]; 2],
) -> [Real; 4] {
    let m = q.len();
    let (src, q_prev, x, b0, b1) = (&src[..m], &q_prev[..m], &x[..m], &b0[..m], &b1[..m]);
    let mut acc = [[0.0; LANES]; 4];
    for (((((s, qo), p), xs), c0), c1) in src
        .chunks_exact(LANES)
        .zip(q.chunks_exact_mut(LANES))
        .zip(q_prev.chunks_exact(LANES))
        .zip(x.chunks_exact(LANES))
        .zip(b0.chunks_exact(LANES))
        .zip(b1.chunks_exact(LANES))
    {
        for l in 0..LANES {
            let v = s[l] * scale;
            qo[l] = v;
            acc[0][l] += v * c0[l];
            acc[1][l] += v * c1[l];
            acc[2][l] += xs[l] * v * v;
            acc[3][l] += v * p[l];
        }
    }
    let mut sums = acc.map(lane_sum);
    for j in m / LANES * LANES..m {
        let v = src[j] * scale;
        q[j] = v;
        sums[0] += v * b0[j];
        sums[1] += v * b1[j];
        sums[2] += x[j] * v * v;
        sums[3] += v * q_prev[j];
    }
    sums
}

crate::simd::avx2_dispatch! {
    /// One Lanczos step over the samples (see [`krylov_least_squares`]): q = scale·w
    /// (written), p_c += g_c·q for the two projections, then w ← x⊙q − β·q_prev − α·q in
    /// place, with `ab` = [α, β], `g` = [g₀, g₁], `p` the projections and `b` the right-hand
    /// sides; returns the new w's sums (wᵀw, wᵀ(x⊙w), wᵀq, wᵀb₀, wᵀb₁). Four lanes, compiled
    /// for AVX2 where the CPU has it (the same sums, so the same bits).
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    fn lanczos_step(
        w: &mut [Real],
        scale: Real,
        q: &mut [Real],
        q_prev: &[Real],
        x: &[Real],
        ab: [Real; 2],
        g: [Real; 2],
        p: [&mut [Real]; 2],
        b: [&[Real]; 2],
    ) -> [Real; 5] = lanczos_step_lanes::<4>
}

/// The sum of a register's lanes in the order the register holds them (see [`lane_sum`]).
#[inline(always)]
fn register_sum<const L: usize>(a: [Real; L]) -> Real {
    match L {
        2 => a[0] + a[1],
        4 => (a[0] + a[2]) + (a[1] + a[3]),
        _ => a.iter().sum(),
    }
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn lanczos_step_lanes<const L2: usize>(
    w: &mut [Real],
    scale: Real,
    q: &mut [Real],
    q_prev: &[Real],
    x: &[Real],
    [alpha, beta]: [Real; 2],
    [g0, g1]: [Real; 2],
    [p0, p1]: [&mut [Real]; 2],
    [b0, b1]: [&[Real]; 2],
) -> [Real; 5] {
    let m = q.len();
    let (w, q_prev, x, p0, p1, b0, b1) = (
        &mut w[..m],
        &q_prev[..m],
        &x[..m],
        &mut p0[..m],
        &mut p1[..m],
        &b0[..m],
        &b1[..m],
    );
    // Five sums of L2 lanes each: one AVX register apiece, or two SSE2 registers. Four lanes
    // although two are a little faster in the SSE2 copy alone, because four keep the SSE2 and
    // AVX2 copies' results equal to the bit; an array of arrays for the sums, or one lane loop
    // for all seven updates, was slower (`probe fixed`; docs/performance.md, "AVX2").
    let (mut ww, mut xww, mut wq, mut wb0, mut wb1) =
        ([0.0; L2], [0.0; L2], [0.0; L2], [0.0; L2], [0.0; L2]);
    for (((((((wc, qo), ps), xs), a0), a1), c0), c1) in w
        .chunks_exact_mut(L2)
        .zip(q.chunks_exact_mut(L2))
        .zip(q_prev.chunks_exact(L2))
        .zip(x.chunks_exact(L2))
        .zip(p0.chunks_exact_mut(L2))
        .zip(p1.chunks_exact_mut(L2))
        .zip(b0.chunks_exact(L2))
        .zip(b1.chunks_exact(L2))
    {
        // One statement per lane group, so that each becomes one vector operation.
        let qv: [Real; L2] = std::array::from_fn(|l| wc[l] * scale);
        let v: [Real; L2] = std::array::from_fn(|l| xs[l] * qv[l] - beta * ps[l] - alpha * qv[l]);
        qo.copy_from_slice(&qv);
        wc.copy_from_slice(&v);
        for l in 0..L2 {
            a0[l] += g0 * qv[l];
        }
        for l in 0..L2 {
            a1[l] += g1 * qv[l];
        }
        for l in 0..L2 {
            ww[l] += v[l] * v[l];
        }
        for l in 0..L2 {
            xww[l] += xs[l] * v[l] * v[l];
        }
        for l in 0..L2 {
            wq[l] += v[l] * qv[l];
        }
        for l in 0..L2 {
            wb0[l] += v[l] * c0[l];
        }
        for l in 0..L2 {
            wb1[l] += v[l] * c1[l];
        }
    }
    let mut sums = [ww, xww, wq, wb0, wb1].map(register_sum);
    for j in m / L2 * L2..m {
        let qv = w[j] * scale;
        q[j] = qv;
        p0[j] += g0 * qv;
        p1[j] += g1 * qv;
        let v = x[j] * qv - beta * q_prev[j] - alpha * qv;
        w[j] = v;
        sums[0] += v * v;
        sums[1] += x[j] * v * v;
        sums[2] += v * qv;
        sums[3] += v * b0[j];
        sums[4] += v * b1[j];
    }
    sums
}

/// Makes `buf` at least `len` long (never shrinks: the panels reuse it).
fn grow(buf: &mut Vec<Real>, len: usize) {
    if buf.len() < len {
        buf.resize(len, 0.0);
    }
}

fn resize(mat: &mut DMatrix<Real>, rows: usize, cols: usize) {
    if mat.shape() != (rows, cols) {
        *mat = DMatrix::zeros(rows, cols);
    }
}

/// Applies H = I − v vᵀ/β to every column of `cols` (column-major, `m` rows each, at most
/// `PANEL − 1` of them) from row `row` down: y ← y − v (vᵀy)/β.
///
/// The dot products of all columns come from one pass over the rows (v read once, not once per
/// column; the panel, m × 8, does not fit the first-level cache), measured faster than a dot
/// and an update per column (docs/performance.md, "Smaller decisions"). Fusing the updates the
/// same way gained nothing, so they stay one per column. Each dot product keeps [`dot`]'s
/// eight lanes and summation order, so the result is the same to the bit as one [`dot`] per
/// column.
fn reflect_many(v: &[Real], cols: &mut [Real], m: usize, row: usize, beta: Real) {
    const MAX: usize = PANEL - 1;
    let count = cols.len() / m;
    debug_assert!(count <= MAX && v.len() <= m - row);
    if count == 0 {
        return;
    }
    let n = v.len();
    let mut acc = [[0.0 as Real; 8]; MAX];
    let body = n - n % 8;
    for start in (0..body).step_by(8) {
        let vc = &v[start..start + 8];
        for (o, a) in acc.iter_mut().enumerate().take(count) {
            let y = &cols[o * m + row + start..o * m + row + start + 8];
            for l in 0..8 {
                a[l] += vc[l] * y[l];
            }
        }
    }
    let mut scale = [0.0 as Real; MAX];
    for (o, (a, sc)) in acc.iter().zip(scale.iter_mut()).enumerate().take(count) {
        let mut s = lane_sum8(*a);
        let y = &cols[o * m + row..(o + 1) * m];
        for (x, yi) in v[body..].iter().zip(&y[body..]) {
            s += x * yi;
        }
        *sc = s / beta;
    }
    for (o, y) in cols.chunks_exact_mut(m).enumerate() {
        let s = scale[o];
        for (yi, vi) in y[row..].iter_mut().zip(v) {
            *yi -= s * vi;
        }
    }
}

/// Dot product with eight independent accumulators, so the loop vectorises (and pipelines).
#[inline]
pub(crate) fn dot(a: &[Real], b: &[Real]) -> Real {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 8];
    let mut ca = a.chunks_exact(8);
    let mut cb = b.chunks_exact(8);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for l in 0..8 {
            acc[l] += x[l] * y[l];
        }
    }
    let mut s = lane_sum8(acc);
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        s += x * y;
    }
    s
}

/// Euclidean norm, scaled so that huge or tiny entries neither overflow nor underflow.
///
/// One plain pass when the sum of squares lands safely inside the normal range (the usual
/// case); otherwise a second, scaled pass.
pub(crate) fn norm2(x: &[Real]) -> Real {
    let ss = dot(x, x);
    if (1e-280..1e280).contains(&ss) {
        return ss.sqrt();
    }
    let scale = x.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return scale;
    }
    let inv = 1.0 / scale;
    scale * x.iter().map(|v| (v * inv) * (v * inv)).sum::<Real>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX2 copies of the Lanczos step and of `subtract_columns` give the SSE2 copies'
    /// results to the bit (on a CPU without AVX2 there is only one copy to run).
    #[test]
    fn avx2_copies_give_the_same_bits() {
        #[cfg(target_arch = "x86_64")]
        if crate::simd::avx2() {
            let m = 1003; // not a multiple of the lanes
            let v = |k: usize| -> Vec<Real> {
                (0..m)
                    .map(|j| ((j * (k + 3)) as Real * 0.37).sin() + 0.1 * k as Real)
                    .collect()
            };
            let (x, q_prev, b0, b1) = (v(1), v(2), v(3), v(4));
            let run = |avx: bool| {
                let (mut w, mut q, mut p0, mut p1) = (v(5), vec![0.0; m], v(6), v(7));
                let args = ([0.3, 0.7], [1.5, -0.25]);
                let sums = if avx {
                    // On this CPU (it has AVX2) the dispatching function runs the AVX2 copy.
                    lanczos_step(
                        &mut w,
                        0.9,
                        &mut q,
                        &q_prev,
                        &x,
                        args.0,
                        args.1,
                        [&mut p0, &mut p1],
                        [&b0, &b1],
                    )
                } else {
                    lanczos_step_lanes::<4>(
                        &mut w,
                        0.9,
                        &mut q,
                        &q_prev,
                        &x,
                        args.0,
                        args.1,
                        [&mut p0, &mut p1],
                        [&b0, &b1],
                    )
                };
                let mut e = [v(8), v(9), v(10)].concat();
                let cols = [v(11), v(12), v(13), v(14), v(15), v(16)].concat();
                let order = [5, 0, 3, 1, 2, 4];
                let coef = |i: usize, c: usize| (i as Real + 1.0) * (c as Real - 0.5);
                if avx {
                    subtract_ordered_columns(&mut e, m, &cols, &order, &coef);
                } else {
                    subtract_columns_lanes(&mut e, m, &cols, &order, &coef);
                }
                let bits = |a: &[Real]| a.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                [
                    bits(&sums),
                    bits(&w),
                    bits(&q),
                    bits(&p0),
                    bits(&p1),
                    bits(&e),
                ]
            };
            assert_eq!(run(true), run(false));
        }
    }

    /// Krylov least squares on a small Vandermonde-like design (column i = u ⊙ xⁱ) matches
    /// the SVD's solution, with one, two and three right-hand sides; and with x scaled by
    /// 1e150 (the columns unchanged through `log_scale`) Lanczos' sums leave their safe range,
    /// so the steps take the normalised path, and the solution is the same.
    #[test]
    fn krylov_solution_matches_svd_and_survives_huge_weights() {
        let (m, k) = (200, 6);
        let t: Vec<Real> = (0..m).map(|j| (j as Real + 0.5) / m as Real).collect();
        let design = DMatrix::from_fn(m, k, |j, i| (-t[j]).exp() * t[j].powi(i as i32));
        let rhs = DMatrix::from_fn(m, 3, |j, c| ((c + 2) as Real * t[j]).sin() + c as Real);
        for r in 1..=3 {
            let b = rhs.columns(0, r).into_owned();
            let expect = design.clone().svd(true, true).solve(&b, 1e-14).unwrap();
            for c in [1.0, 1e150] {
                let x: Vec<Real> = t.iter().map(|v| v * c).collect();
                let log_scale: Vec<Real> = (0..k).map(|i| -(i as Real) * c.ln()).collect();
                let sol = krylov_least_squares(
                    design.as_slice(),
                    &x,
                    &log_scale,
                    b.as_slice(),
                    &mut KrylovWorkspace::default(),
                )
                .unwrap_or_else(|| panic!("declined: r = {r}, scale {c:e}"));
                let gap = (&sol.x - &expect).amax() / expect.amax();
                assert!(gap < 1e-8, "r = {r}, scale {c:e}: {gap:e}");
                let direct = (&b - &design * &sol.x).norm_squared();
                assert!((sol.residual_sq - direct).abs() <= 1e-12 * direct.max(1e-30));
            }
        }
    }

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

    /// Several panels and many right-hand sides: the blocked solve agrees with nalgebra's QR
    /// and its residual is orthogonal to the columns.
    #[test]
    fn blocked_solve_matches_svd_over_several_panels() {
        for &(m, k, r) in &[
            (200usize, 29usize, 3usize),
            (97, 17, 1),
            (60, 8, 9),
            (40, 9, 7),
        ] {
            let m0 = DMatrix::from_fn(m, k, |j, i| {
                let t = j as Real / (m - 1) as Real;
                (-(20.0 * (t - i as Real / k as Real)).powi(2)).exp()
                    + 0.01 * ((i * j) as Real).sin()
            });
            let b0 = DMatrix::from_fn(m, r, |j, c| {
                ((j * (c + 2)) as Real * 0.37).sin() + c as Real
            });
            let (mut mm, mut b) = (m0.clone(), b0.clone());
            let sol = solve_least_squares(&mut mm, &mut b, &mut LsWorkspace::default());
            let qr = m0.clone().qr();
            let reference = qr
                .r()
                .solve_upper_triangular(&(qr.q().transpose() * &b0))
                .unwrap();
            let err = (&sol.x - &reference).amax() / reference.amax();
            assert!(err < 1e-9, "m={m} k={k} r={r}: x differs by {err:e}");
            let res = &b0 - &m0 * &sol.x;
            let direct = res.norm_squared();
            assert!(
                (direct - sol.residual_sq).abs() <= 1e-10 * direct.max(1e-300),
                "m={m} k={k} r={r}: residual {direct} vs {}",
                sol.residual_sq
            );
            let g = m0.transpose() * &res;
            assert!(
                g.amax() < 1e-10 * b0.amax() * m0.amax() * m as Real,
                "gradient {}",
                g.amax()
            );
        }
    }

    /// A banded design (each column zero outside a window that moves down with the column,
    /// like N-Bernstein at large δ once tiny entries are zeroed): the QR that skips the zero
    /// rows below each panel's profile solves it as nalgebra's dense QR does, with dependent
    /// and all-zero columns among them.
    #[test]
    fn banded_solve_skips_zero_rows_and_matches_dense_qr() {
        for &(m, k, r, w) in &[(300usize, 29usize, 2usize, 30usize), (120, 20, 3, 12)] {
            let m0 = DMatrix::from_fn(m, k, |j, i| {
                let centre = (i * m) / k;
                if j + w < centre || j > centre + w || i == k / 2 {
                    0.0
                } else {
                    1.0 + ((i * 7 + j * 3) as Real * 0.11).sin()
                }
            });
            let b0 = DMatrix::from_fn(m, r, |j, c| ((j * (c + 3)) as Real * 0.23).cos());
            let (mut mm, mut b) = (m0.clone(), b0.clone());
            let sol = solve_least_squares(&mut mm, &mut b, &mut LsWorkspace::default());
            assert_eq!(sol.rank_deficient, 1, "the all-zero column is dependent");
            let res = &b0 - &m0 * &sol.x;
            let direct = res.norm_squared();
            let svd = m0.clone().svd(true, true).solve(&b0, 1e-12).unwrap();
            let best = (&b0 - &m0 * svd).norm_squared();
            assert!(
                (direct - best).abs() <= 1e-10 * best
                    && (sol.residual_sq - best).abs() <= 1e-10 * best,
                "m={m} k={k}: residual {direct} (reported {}) vs SVD {best}",
                sol.residual_sq
            );
        }
    }

    /// Trailing columns outside a panel's rows are skipped, found by each column's first
    /// nonzero row, not by their order: a banded design whose last column also has entries on
    /// the first rows (and one whose band ends early) still matches the SVD.
    #[test]
    fn panel_updates_every_column_that_meets_its_rows() {
        let (m, k, r) = (200usize, 24usize, 2usize);
        for wide_last in [false, true] {
            let m0 = DMatrix::from_fn(m, k, |j, i| {
                let centre = (i * m) / k;
                let in_band = j + 9 >= centre && j <= centre + 9;
                let top = wide_last && i == k - 1 && j < 5;
                if in_band || top {
                    1.0 + ((i * 5 + j * 7) as Real * 0.13).sin()
                } else {
                    0.0
                }
            });
            let b0 = DMatrix::from_fn(m, r, |j, c| ((j * (c + 2)) as Real * 0.17).sin());
            let (mut mm, mut b) = (m0.clone(), b0.clone());
            let sol = solve_least_squares(&mut mm, &mut b, &mut LsWorkspace::default());
            let svd = m0.clone().svd(true, true).solve(&b0, 1e-12).unwrap();
            let gap = (&sol.x - &svd).amax() / svd.amax();
            assert!(gap < 1e-9, "wide_last = {wide_last}: {gap:e}");
        }
    }

    /// The fused reflector application is bit-for-bit one `dot` and one update per column, for
    /// every count of columns and row offsets that leave a remainder or none.
    #[test]
    fn reflect_many_equals_one_reflection_per_column_to_the_bit() {
        let m = 43;
        for count in 0..PANEL {
            for row in [0usize, 3, 11, 35] {
                let v: Vec<Real> = (0..m - row).map(|i| ((i * 7 + 1) as Real).sin()).collect();
                let cols0: Vec<Real> = (0..m * count)
                    .map(|i| ((i * 13 + 5) as Real * 0.37).cos() * 1e3)
                    .collect();
                let beta = 1.7;
                let mut fused = cols0.clone();
                reflect_many(&v, &mut fused, m, row, beta);
                let mut reference = cols0.clone();
                for y in reference.chunks_exact_mut(m) {
                    let s = dot(&v, &y[row..]) / beta;
                    for (yi, vi) in y[row..].iter_mut().zip(&v) {
                        *yi -= s * vi;
                    }
                }
                let same = fused
                    .iter()
                    .zip(&reference)
                    .all(|(a, b)| a.to_bits() == b.to_bits());
                assert!(same, "count {count}, row {row}");
                assert_ne!(count > 0, fused == cols0, "count {count}: nothing changed");
            }
        }
    }

    /// A dependent column inside a later panel gets coefficient 0 and poisons nothing.
    #[test]
    fn dependent_column_in_later_panel() {
        let (m, k) = (50, 12);
        let mut m0 = DMatrix::from_fn(m, k, |j, i| ((i + 1) as Real * j as Real * 0.07).cos());
        let copy = m0.column(2).clone_owned();
        m0.set_column(10, &copy);
        let b0 = DMatrix::from_fn(m, 2, |j, c| (j + c) as Real);
        let (mut mm, mut b) = (m0.clone(), b0.clone());
        let sol = solve_least_squares(&mut mm, &mut b, &mut LsWorkspace::default());
        assert_eq!(sol.rank_deficient, 1);
        assert_eq!(sol.x[(10, 0)], 0.0);
        assert!(sol.x.iter().all(|v| v.is_finite()));
        let direct = (&b0 - &m0 * &sol.x).norm_squared();
        assert!((direct - sol.residual_sq).abs() < 1e-9 * direct);
    }
}
