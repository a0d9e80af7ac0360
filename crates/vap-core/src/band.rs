//! Householder least squares for a design whose rows each touch a short run of columns: the
//! N-Bernstein basis at large δ, where every sample sees a few neighbouring basis functions.
//!
//! # Row blocks
//!
//! The rows are taken in blocks of [`ROWS`]. Each block's nonzero columns are a window
//! lo..hi, and the block is folded into the triangular factor R of the rows before it: for
//! each column c of the window one Householder reflector acts on R's row c and the block's
//! rows, zeroing the block's column c (that is LAPACK's `dtpqrt` for a stack of R on the
//! block). After the window the block's rows are zero in every design column; what remains in
//! their right-hand sides is their share of the residual. The result is R and Qᵀ·B of a
//! Householder QR of the whole design, reached in another order: backward stable as it is,
//! and the normal equations are never formed.
//!
//! The work is about 4·(ROWS + 1)·w(w/2 + r) per block for a window of w columns and r
//! right-hand sides, against about 2·m·k·w for the profile-skipping dense QR of
//! [`crate::linalg`] (whose reflectors fill in everything between the top rows and the band).
//! At n = 30, m = 250 and δ = 5660 (w ≈ 8 of 29) that is ≈ 50 000 flops against ≈ 300 000.
//!
//! Rank is not decided here: when a diagonal entry of R comes out at most 1e-13 of the
//! largest, the solver declines and the caller's dense QR, with its rank rule, decides.

use nalgebra::DMatrix;

use crate::Real;
use crate::linalg::{LsSolution, lane_sum8};

/// Rows per block: one AVX-512 register, two AVX2 ones per column of the block.
const ROWS: usize = 8;

/// A column of the current block.
type Lanes = [Real; ROWS];

/// Reusable storage for [`banded_least_squares`].
#[derive(Debug, Default, Clone)]
pub(crate) struct BandWorkspace {
    /// [R | Qᵀ·B], k × (k + r), row-major (a reflector reads and writes one row of it).
    r: Vec<Real>,
    /// The block, one [`Lanes`] per column of [M | B].
    block: Vec<Lanes>,
    /// One past the last column where row c of R may be nonzero.
    extent: Vec<usize>,
    /// Per design column, its first and one past its last nonzero row.
    first: Vec<usize>,
    last: Vec<usize>,
}

/// How much cheaper the banded solver must be, by its work estimate against the dense QR's,
/// to be used. Chosen where the banded solver is measured faster with both solvers forced
/// (the `probe` example's `slope` case, best of 7): at an estimated gain of 1.2× or more it
/// was faster in every case tried but one (n = 100, m = 1000, δ = 0.01, where the dense QR's
/// blocked products are at their most efficient), often by far; below 1.2× the two were
/// within a few per cent, so the dense QR, which also decides rank, keeps those. Cases and
/// figures: docs/performance.md, "Banded", item 4.
const MIN_GAIN: Real = 1.2;

/// Solves min_X ‖B − M·X‖_F for the design M (`design`, m × k, column-major) and right-hand
/// sides B (`rhs`, m × r), by the row-block Householder QR of the module docs; entries of M
/// below `tiny` in magnitude count as zero (as the dense path zeroes them). `None` when its
/// work estimate is not well below the dense QR's (the rows' windows are too wide) or a
/// column is (numerically) dependent: the caller then uses
/// [`crate::linalg::solve_least_squares_combined`].
pub(crate) fn banded_least_squares(
    design: &[Real],
    rhs: &[Real],
    m: usize,
    k: usize,
    tiny: Real,
    ws: &mut BandWorkspace,
) -> Option<LsSolution> {
    if k == 0 || m == 0 || design.len() != m * k || !rhs.len().is_multiple_of(m) {
        return None;
    }
    let r = rhs.len() / m;
    let keep = |v: Real| v.abs() >= tiny && v != 0.0;
    ws.first.clear();
    ws.last.clear();
    for col in design.chunks_exact(m) {
        let first = first_kept(col, keep);
        let last = m - rejected_at_end(&col[first..], keep);
        ws.first.push(first);
        ws.last.push(last.max(first));
    }
    // The window of rows j0..j1: every column with a nonzero there.
    let window = |first: &[usize], last: &[usize], j0: usize, j1: usize| {
        let touches = |c: &usize| first[*c] < j1 && last[*c] > j0;
        let lo = (0..k).find(touches)?;
        let hi = (lo..k).rev().find(touches).map_or(lo, |c| c + 1);
        Some((lo, hi))
    };
    // Estimated work (in units of 4 flops): banded against dense. A block's window is about a
    // row's columns (the columns' spans over m) plus the columns that start within the block.
    let spans: usize = ws.first.iter().zip(&ws.last).map(|(f, l)| l - f).sum();
    let band = (spans + ROWS * k) as Real / m as Real;
    let blocks = m.div_ceil(ROWS) as Real;
    let banded = blocks * (ROWS + 1) as Real * band * (0.5 * band + r as Real);
    let mut dense = 0.0;
    let mut limit = 0;
    for c in 0..k {
        limit = limit.max(ws.last[c]);
        let rows = limit.saturating_sub(c);
        let cols = ws.first[c + 1..].iter().filter(|&&f| f < limit).count() + r;
        dense += (rows * cols) as Real;
    }
    if banded * MIN_GAIN > dense {
        return None;
    }
    let width = k + r;
    ws.r.clear();
    ws.r.resize(k * width, 0.0);
    ws.block.clear();
    ws.block.resize(width, [0.0; ROWS]);
    ws.extent.clear();
    ws.extent.extend(1..=k);
    let mut residual_sq = 0.0;
    for j0 in (0..m).step_by(ROWS) {
        let j1 = (j0 + ROWS).min(m);
        let rows = j1 - j0;
        for (s, lanes) in ws.block[k..].iter_mut().enumerate() {
            lanes[..rows].copy_from_slice(&rhs[s * m + j0..s * m + j1]);
        }
        if let Some((lo, hi)) = window(&ws.first, &ws.last, j0, j1) {
            for c in lo..hi {
                let src = &design[c * m + j0..c * m + j1];
                for (o, &v) in ws.block[c].iter_mut().zip(src) {
                    *o = if keep(v) { v } else { 0.0 };
                }
            }
            fold_block(ws, k, lo, hi);
        }
        // The block's rows are now zero in M: their right-hand sides are residual.
        for lanes in &mut ws.block[k..] {
            residual_sq += lanes.iter().map(|v| v * v).sum::<Real>();
            *lanes = [0.0; ROWS];
        }
    }
    let diag = |c: usize| ws.r[c * width + c].abs();
    let max = (0..k).map(diag).fold(0.0, Real::max);
    if !(max > 0.0 && max.is_finite()) || (0..k).any(|c| diag(c) <= 1e-13 * max) {
        return None;
    }
    // Back substitution R·X = (Qᵀ·B)[..k].
    let mut x = DMatrix::zeros(k, r);
    for s in 0..r {
        for c in (0..k).rev() {
            let row = &ws.r[c * width..(c + 1) * width];
            let mut v = row[k + s];
            for j in c + 1..ws.extent[c] {
                v -= row[j] * x[(j, s)];
            }
            x[(c, s)] = v / row[c];
        }
    }
    Some(LsSolution {
        x,
        residual_sq,
        rank_deficient: 0,
    })
}

/// The index of the first entry `keep` accepts (`col.len()` if none), eight at a time: a
/// test without an early exit inside each group vectorises.
fn first_kept(col: &[Real], keep: impl Fn(Real) -> bool) -> usize {
    let mut start = 0;
    for group in col.chunks_exact(8) {
        if group.iter().fold(false, |any, &v| any | keep(v)) {
            break;
        }
        start += 8;
    }
    col[start..]
        .iter()
        .position(|&v| keep(v))
        .map_or(col.len(), |p| start + p)
}

/// How many entries at the end of `col` `keep` rejects (`col.len()` if it rejects all).
fn rejected_at_end(col: &[Real], keep: impl Fn(Real) -> bool) -> usize {
    let mut end = col.len();
    for group in col.rchunks_exact(8) {
        if group.iter().fold(false, |any, &v| any | keep(v)) {
            break;
        }
        end -= 8;
    }
    col[..end]
        .iter()
        .rposition(|&v| keep(v))
        .map_or(col.len(), |p| col.len() - p - 1)
}

crate::simd::avx2_dispatch! {
    /// Folds the block (its design columns lo..hi loaded, zero elsewhere) into R: one reflector
    /// per column, each acting on R's row c and the block's rows. A row of R that reaches past
    /// the window fills the block in further columns, which are then folded too.
    fn fold_block(ws: &mut BandWorkspace, k: usize, lo: usize, hi: usize) = fold_block_lanes
}

#[inline(always)]
fn fold_block_lanes(ws: &mut BandWorkspace, k: usize, lo: usize, hi: usize) {
    let width = ws.block.len();
    let mut hi = hi;
    for c in lo..k {
        if c >= hi {
            break;
        }
        let v = ws.block[c];
        let row = &mut ws.r[c * width..(c + 1) * width];
        let r0 = row[c];
        let ss = v.iter().fold(r0 * r0, |s, x| s + x * x);
        if ss == 0.0 {
            continue;
        }
        hi = hi.max(ws.extent[c]);
        ws.extent[c] = hi;
        // v = (r0 − α, block column) with α = −sign(r0)·‖·‖ (no cancellation);
        // H = I − v·vᵀ/β, β = −α·v₀ = vᵀv/2.
        let norm = ss.sqrt();
        let alpha = if r0 >= 0.0 { -norm } else { norm };
        let v0 = r0 - alpha;
        let inv_beta = 1.0 / (-alpha * v0);
        let (inner, rhs) = ws.block.split_at_mut(k);
        let (row_inner, row_rhs) = row.split_at_mut(k);
        for (rj, lanes) in row_inner[c + 1..hi]
            .iter_mut()
            .zip(&mut inner[c + 1..hi])
            .chain(row_rhs.iter_mut().zip(rhs.iter_mut()))
        {
            let mut acc = [0.0; ROWS];
            for l in 0..ROWS {
                acc[l] = v[l] * lanes[l];
            }
            let s = (v0 * *rj + lane_sum8(acc)) * inv_beta;
            *rj -= s * v0;
            for l in 0..ROWS {
                lanes[l] -= s * v[l];
            }
        }
        row_inner[c] = alpha;
        inner[c] = [0.0; ROWS];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::{LsWorkspace, solve_least_squares_combined};

    /// [`banded_least_squares`] on [M | B] (k design columns), nothing treated as zero.
    fn banded(w: &DMatrix<Real>, k: usize) -> Option<LsSolution> {
        let m = w.nrows();
        let (design, rhs) = w.as_slice().split_at(m * k);
        banded_least_squares(design, rhs, m, k, 0.0, &mut BandWorkspace::default())
    }

    /// A staircase design: row j touches `width` columns starting near j·k/m, values from a
    /// bump, plus `r` smooth right-hand sides.
    fn staircase(m: usize, k: usize, width: usize, r: usize) -> DMatrix<Real> {
        DMatrix::from_fn(m, k + r, |j, c| {
            if c >= k {
                return ((j * (c + 1)) as Real * 0.013).sin() * 3.0 + c as Real;
            }
            let centre = j as Real * k as Real / m as Real;
            let off = c as Real - centre;
            if off.abs() * 2.0 < width as Real {
                (-0.5 * off * off).exp() + 0.01 * ((j + 7 * c) as Real).cos()
            } else {
                0.0
            }
        })
    }

    #[test]
    fn banded_solution_equals_dense_householder() {
        for (m, k, width, r) in [
            (250, 29, 7, 2),
            (1000, 29, 5, 3),
            (397, 40, 4, 1),
            (250, 29, 3, 2),
        ] {
            let w = staircase(m, k, width, r);
            let sol =
                banded(&w, k).unwrap_or_else(|| panic!("m {m}, k {k}, width {width}: declined"));
            let mut dense = w.clone();
            let reference =
                solve_least_squares_combined(&mut dense, k, &mut LsWorkspace::default());
            let scale = reference.x.norm();
            assert!(
                (&sol.x - &reference.x).norm() <= 1e-12 * scale,
                "m {m}, k {k}: x differs by {:e}",
                (&sol.x - &reference.x).norm() / scale
            );
            // The residual it reports is the one of its x.
            let design = w.columns(0, k);
            let e = w.columns(k, r) - design * &sol.x;
            let direct = e.norm_squared();
            assert!(
                (sol.residual_sq - direct).abs() <= 1e-12 * w.columns(k, r).norm_squared(),
                "m {m}, k {k}: residual {} against {direct}",
                sol.residual_sq
            );
            assert!((sol.residual_sq - reference.residual_sq).abs() <= 1e-12 * direct.max(1.0));
        }
    }

    #[test]
    fn wide_or_dependent_designs_are_declined() {
        // Dense: no gain.
        let dense = DMatrix::from_fn(200, 10 + 2, |j, c| ((j * (c + 3)) as Real * 0.1).cos());
        assert!(banded(&dense, 10).is_none());
        // A column with no rows at all: rank is left to the dense QR.
        let mut w = staircase(250, 29, 5, 2);
        w.column_mut(13).fill(0.0);
        assert!(banded(&w, 29).is_none());
        // A column equal to its neighbour.
        let mut w = staircase(250, 29, 5, 2);
        let copy = w.column(12).clone_owned();
        w.set_column(13, &copy);
        assert!(banded(&w, 29).is_none());
    }

    /// The AVX2 copy of the block fold gives the SSE2 copy's results to the bit (on a CPU
    /// without AVX2 there is only one copy to run).
    #[test]
    fn fold_block_avx2_copy_gives_the_same_bits() {
        #[cfg(target_arch = "x86_64")]
        if crate::simd::avx2() {
            let (k, r) = (12, 2);
            let width = k + r;
            let value = |i: usize| ((i * 37 + 11) as Real * 0.173).sin();
            let mut ws = BandWorkspace {
                r: (0..k * width).map(|i| value(i) + 2.0).collect(),
                block: vec![[0.0; ROWS]; width],
                extent: (1..=k).map(|e| (e + 3).min(k)).collect(),
                ..BandWorkspace::default()
            };
            let (lo, hi) = (3, 7);
            for c in (lo..hi).chain(k..width) {
                ws.block[c] = std::array::from_fn(|l| value(c * ROWS + l + 500));
            }
            let mut plain = ws.clone();
            fold_block_lanes(&mut plain, k, lo, hi);
            // On this CPU (it has AVX2) the dispatching function runs the AVX2 copy.
            fold_block(&mut ws, k, lo, hi);
            let bits = |w: &BandWorkspace| {
                let block = w.block.iter().flatten();
                w.r.iter()
                    .chain(block)
                    .map(|v| v.to_bits())
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&plain), bits(&ws));
            assert_eq!(plain.extent, ws.extent);
            // R's rows reached past the window (extent 10 at c = 6), so the fold went on there.
            assert_eq!(plain.extent[6], 10);
        }
    }

    /// Rows out of order (a row reaching back to early columns after later ones were folded):
    /// R's rows then reach past a block's window, which must still give the dense answer.
    #[test]
    fn rows_out_of_order_still_solve() {
        let (m, k, r) = (240, 24, 2);
        let sorted = staircase(m, k, 4, r);
        // Swap blocks of rows so that late rows come first.
        let order: Vec<usize> = (0..m).map(|j| (j + 120) % m).collect();
        let w = DMatrix::from_fn(m, k + r, |j, c| sorted[(order[j], c)]);
        let sol = banded(&w, k).expect("declined");
        let mut dense = w.clone();
        let reference = solve_least_squares_combined(&mut dense, k, &mut LsWorkspace::default());
        assert!((&sol.x - &reference.x).norm() <= 1e-12 * reference.x.norm());
    }
}
