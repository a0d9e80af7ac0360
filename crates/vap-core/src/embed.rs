//! A set of feature vectors in two dimensions (docs/method.md §10): PCA, the fast default, and t-SNE.
//!
//! Both take the set as an N × p matrix, one row per demonstration (see
//! [`crate::features::feature_matrix`]), and return N × 2 coordinates, row i for row i.
//!
//! # Preprocessing
//!
//! Columns are centred, then scaled as [`Scaling`] says: not at all, each column to unit
//! variance, or each group of columns (the feature groups: deviations in the data's length
//! unit, log κ range and spectrum in nats) to unit total variance. A constant column (standard
//! deviation 0, or below 10⁻¹² of its mean's magnitude, which is rounding) becomes exactly 0
//! rather than 0/0.
//!
//! # Why an own t-SNE
//!
//! The crates that exist are heavier than the job: `bhtsne` pulls rayon, rand, rustfft and a
//! pinned Barnes–Hut tree (and needs getrandom's `wasm_js` on the web), `linfa-tsne` adds
//! linfa and ndarray on top. Sets of demonstrations are tens to a few hundred rows, where the
//! exact O(N²) method of van der Maaten & Hinton (2008) takes a fraction of a second, needs no
//! approximation, and fits in a hundred lines on nalgebra.

use nalgebra::DMatrix;

use crate::synth::SplitMix64;
use crate::{CoreError, Real, Result};

/// How the columns are scaled before an embedding; they are always centred first.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Scaling {
    /// Centred only: distances in the features' own units.
    #[default]
    None,
    /// Every column to unit variance (a constant column becomes 0).
    Columns,
    /// Every group of columns — `Groups(g)` names the group g[c] of column c — to unit mean
    /// squared norm over the rows: each group weighs alike whatever its unit and its number of
    /// columns, and keeps the relative scale of its own columns (a constant group becomes 0).
    Groups(Vec<usize>),
}

/// The columns of `data` centred and scaled as `scaling` says.
///
/// ```
/// # use vap_core::embed::{scale_columns, Scaling};
/// # use nalgebra::DMatrix;
/// let x = DMatrix::from_row_slice(3, 2, &[1.0, 5.0, 2.0, 5.0, 3.0, 5.0]);
/// let s = scale_columns(&x, &Scaling::Columns)?;
/// assert!((s[(0, 0)] + 1.5f64.sqrt()).abs() < 1e-12); // (1 − 2)/sqrt(2/3)
/// assert_eq!(s.column(1).iter().copied().collect::<Vec<_>>(), vec![0.0; 3]);
/// # Ok::<(), vap_core::CoreError>(())
/// ```
pub fn scale_columns(data: &DMatrix<Real>, scaling: &Scaling) -> Result<DMatrix<Real>> {
    let (n, p) = data.shape();
    let mut out = data.clone();
    if let Scaling::Groups(g) = scaling
        && g.len() != p
    {
        return Err(CoreError::SizeMismatch {
            what: "group labels vs feature columns",
            expected: p,
            got: g.len(),
        });
    }
    if n == 0 {
        return Ok(out);
    }
    // Centre; a column that is constant up to rounding becomes exactly 0.
    let mut sd = vec![0.0; p];
    for (c, s) in sd.iter_mut().enumerate() {
        let mut col = out.column_mut(c);
        let mean = col.mean();
        col.add_scalar_mut(-mean);
        *s = (col.norm_squared() / n as Real).sqrt();
        if *s == 0.0 || *s <= 1e-12 * mean.abs() {
            col.fill(0.0);
            *s = 0.0;
        }
    }
    match scaling {
        Scaling::None => {}
        Scaling::Columns => {
            for (c, &s) in sd.iter().enumerate() {
                if s > 0.0 {
                    out.column_mut(c).unscale_mut(s);
                }
            }
        }
        Scaling::Groups(g) => {
            let mut labels = g.clone();
            labels.sort_unstable();
            labels.dedup();
            for label in labels {
                let cols: Vec<usize> = (0..p).filter(|&c| g[c] == label).collect();
                // Mean over rows of the squared norm of the group = Σ of its variances.
                let total: Real = cols.iter().map(|&c| sd[c] * sd[c]).sum::<Real>().sqrt();
                if total > 0.0 {
                    for &c in &cols {
                        out.column_mut(c).unscale_mut(total);
                    }
                }
            }
        }
    }
    Ok(out)
}

/// Settings of [`pca_2d`].
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct PcaOptions {
    /// How the columns are scaled before the decomposition (see the module docs).
    pub scaling: Scaling,
}

/// A PCA embedding.
#[derive(Debug, Clone, PartialEq)]
pub struct Pca {
    /// N × 2: the scores of the first two principal components.
    pub coords: DMatrix<Real>,
    /// p × 2: the components (unit vectors in the preprocessed feature space), each signed so
    /// that its entry of largest magnitude is positive (a deterministic choice).
    pub components: DMatrix<Real>,
    /// Fraction of the total variance each component explains (0 when there is none).
    pub explained: [Real; 2],
}

/// PCA to two dimensions: the centred (optionally standardised) rows X = U·Σ·Vᵀ by SVD, scores
/// X·v₁ and X·v₂ for the two largest singular values.
///
/// Degenerate sets are no error: one row, identical rows or a single column give zero
/// coordinates where there is no variance (one row: (0, 0); two rows, or one column: the
/// second coordinate 0).
///
/// ```
/// # use vap_core::embed::{pca_2d, PcaOptions};
/// # use nalgebra::DMatrix;
/// // Points on a line in ℝ³: all variance in the first component, distances kept.
/// let x = DMatrix::from_fn(5, 3, |i, c| 1.0 + i as f64 * [1.0, 2.0, 2.0][c]);
/// let pca = pca_2d(&x, &PcaOptions::default())?;
/// assert!(((pca.coords[(4, 0)] - pca.coords[(0, 0)]).abs() - 12.0).abs() < 1e-12);
/// assert!(pca.coords.column(1).amax() < 1e-12);
/// # Ok::<(), vap_core::CoreError>(())
/// ```
pub fn pca_2d(data: &DMatrix<Real>, opts: &PcaOptions) -> Result<Pca> {
    check_set(data)?;
    let x = scale_columns(data, &opts.scaling)?;
    let (n, p) = x.shape();
    let mut out = Pca {
        coords: DMatrix::zeros(n, 2),
        components: DMatrix::zeros(p, 2),
        explained: [0.0; 2],
    };
    let total = x.norm_squared();
    if n < 2 || total == 0.0 {
        return Ok(out);
    }
    // Sorted by decreasing singular value; only V is needed.
    let svd = x
        .clone()
        .try_svd(false, true, Real::EPSILON, 1_000_000)
        .ok_or(CoreError::Numerical(
            "the SVD of the feature set did not converge",
        ))?;
    let v_t = svd.v_t.ok_or(CoreError::Numerical(
        "the SVD returned no right singular vectors",
    ))?;
    for k in 0..v_t.nrows().min(2) {
        let mut v = v_t.row(k).transpose();
        let lead = v.iamax();
        if v[lead] < 0.0 {
            v.neg_mut();
        }
        out.coords.set_column(k, &(&x * &v));
        out.components.set_column(k, &v);
        let s = svd.singular_values[k];
        out.explained[k] = (s * s / total).min(1.0);
    }
    Ok(out)
}

/// Settings of [`tsne_2d`].
#[derive(Debug, Clone, PartialEq)]
pub struct TsneOptions {
    /// Target perplexity, the effective number of neighbours (> 0); clamped to the set's size by
    /// [`effective_perplexity`].
    pub perplexity: Real,
    /// Gradient steps.
    pub iterations: usize,
    /// Step size; `None` picks max(N/(4·exaggeration), 50) (Belkina et al. 2019, as scikit-learn).
    pub learning_rate: Option<Real>,
    /// Factor on P during the first [`TsneOptions::exaggeration_iterations`] steps (≥ 1).
    pub early_exaggeration: Real,
    /// Steps with exaggeration and momentum 0.5; momentum 0.8 after.
    pub exaggeration_iterations: usize,
    /// Seed of the random start (N(0, 10⁻⁸) per coordinate): equal seeds, equal output.
    pub seed: u64,
    /// How the columns are scaled first (see the module docs).
    pub scaling: Scaling,
}

impl Default for TsneOptions {
    fn default() -> Self {
        Self {
            perplexity: 30.0,
            iterations: 1000,
            learning_rate: None,
            early_exaggeration: 12.0,
            exaggeration_iterations: 250,
            seed: 1,
            scaling: Scaling::None,
        }
    }
}

/// A t-SNE embedding.
#[derive(Debug, Clone, PartialEq)]
pub struct Tsne {
    /// N × 2, centred.
    pub coords: DMatrix<Real>,
    /// The perplexity used (after [`effective_perplexity`]).
    pub perplexity: Real,
    /// KL(P‖Q) of the result, in nats.
    pub kl_divergence: Real,
}

/// The perplexity t-SNE uses for N rows: `perplexity` clamped to [1, (N − 1)/3].
///
/// Perplexity is the effective number of neighbours each point attends to, so it must stay
/// below N − 1; the customary bound N − 1 ≥ 3·perplexity (van der Maaten's reference code)
/// keeps each neighbourhood a minority of the set. Below 1 (N ≤ 4) it is 1: each point
/// attends to its nearest neighbour.
pub fn effective_perplexity(perplexity: Real, n: usize) -> Real {
    let cap = (n.saturating_sub(1) as Real / 3.0).max(1.0);
    perplexity.clamp(1.0, cap)
}

/// t-SNE to two dimensions (van der Maaten & Hinton 2008), exact: Gaussian affinities p_{j|i}
/// with β_i found by bisection so that the entropy of P_i is ln(perplexity), symmetrised
/// p_ij = (p_{j|i} + p_{i|j})/2N; Student-t affinities q_ij ∝ (1 + ‖y_i − y_j‖²)⁻¹; gradient
/// 4·Σ_j (p_ij − q_ij)(y_i − y_j)/(1 + ‖y_i − y_j‖²) with early exaggeration, momentum and
/// per-coordinate gains (Jacobs 1988). O(N²) time and memory per step.
///
/// Deterministic: the only randomness is the start, from `seed`. One row gives (0, 0); two or
/// three rows and identical rows give finite coordinates.
pub fn tsne_2d(data: &DMatrix<Real>, opts: &TsneOptions) -> Result<Tsne> {
    check_set(data)?;
    let bad = |what, value| Err(CoreError::InvalidOption { what, value });
    if !(opts.perplexity.is_finite() && opts.perplexity > 0.0) {
        return bad("perplexity must be positive and finite", opts.perplexity);
    }
    if !(opts.early_exaggeration.is_finite() && opts.early_exaggeration >= 1.0) {
        return bad(
            "early exaggeration must be at least 1",
            opts.early_exaggeration,
        );
    }
    if let Some(lr) = opts.learning_rate
        && !(lr.is_finite() && lr > 0.0)
    {
        return bad("learning rate must be positive and finite", lr);
    }
    let n = data.nrows();
    let perplexity = effective_perplexity(opts.perplexity, n);
    if n == 1 {
        return Ok(Tsne {
            coords: DMatrix::zeros(1, 2),
            perplexity,
            kl_divergence: 0.0,
        });
    }
    let x = scale_columns(data, &opts.scaling)?;
    let p = joint_probabilities(&x, perplexity);
    let lr = opts
        .learning_rate
        .unwrap_or_else(|| (n as Real / opts.early_exaggeration / 4.0).max(50.0));

    let mut rng = SplitMix64(opts.seed);
    // Row-major n × 2 in plain vectors: the inner loops index them directly.
    let mut y: Vec<[Real; 2]> = (0..n)
        .map(|_| [1e-4 * rng.normal(), 1e-4 * rng.normal()])
        .collect();
    let mut step = vec![[0.0; 2]; n];
    let mut gains: Vec<[Real; 2]> = vec![[1.0; 2]; n];
    let mut grad = vec![[0.0; 2]; n];
    let mut num = vec![0.0; n * n];
    for iter in 0..opts.iterations {
        let early = iter < opts.exaggeration_iterations;
        let exaggeration = if early { opts.early_exaggeration } else { 1.0 };
        let momentum = if early { 0.5 } else { 0.8 };
        let z = student_t(&y, &mut num);
        for i in 0..n {
            let mut g = [0.0; 2];
            for j in 0..n {
                let w = num[i * n + j];
                let f = (exaggeration * p[i * n + j] - w / z) * w;
                g[0] += f * (y[i][0] - y[j][0]);
                g[1] += f * (y[i][1] - y[j][1]);
            }
            grad[i] = [4.0 * g[0], 4.0 * g[1]];
        }
        for i in 0..n {
            for c in 0..2 {
                // Grow the gain while the gradient keeps its direction against the step.
                gains[i][c] = if (grad[i][c] > 0.0) == (step[i][c] > 0.0) {
                    (gains[i][c] * 0.8).max(0.01)
                } else {
                    gains[i][c] + 0.2
                };
                step[i][c] = momentum * step[i][c] - lr * gains[i][c] * grad[i][c];
                y[i][c] += step[i][c];
            }
        }
        let mean = y
            .iter()
            .fold([0.0; 2], |a, v| [a[0] + v[0], a[1] + v[1]])
            .map(|s| s / n as Real);
        for v in &mut y {
            v[0] -= mean[0];
            v[1] -= mean[1];
        }
    }
    let z = student_t(&y, &mut num);
    let mut kl = 0.0;
    for i in 0..n {
        for j in 0..n {
            let pij = p[i * n + j];
            if i != j && pij > 0.0 {
                kl += pij * (pij / (num[i * n + j] / z).max(Real::MIN_POSITIVE)).ln();
            }
        }
    }
    let coords = DMatrix::from_fn(n, 2, |i, c| y[i][c]);
    if let Some((i, v)) = coords
        .row_iter()
        .enumerate()
        .find(|(_, r)| !r.iter().all(|v| v.is_finite()))
        .map(|(i, r)| (i, r[0] + r[1]))
    {
        return Err(CoreError::NonFinite {
            what: "t-SNE coordinate",
            index: i,
            value: v,
        });
    }
    Ok(Tsne {
        coords,
        perplexity,
        kl_divergence: kl,
    })
}

/// num_ij = 1/(1 + ‖y_i − y_j‖²) (0 on the diagonal) into `num`; returns Z = Σ_{i≠j} num_ij.
fn student_t(y: &[[Real; 2]], num: &mut [Real]) -> Real {
    let n = y.len();
    let mut z = 0.0;
    for i in 0..n {
        num[i * n + i] = 0.0;
        for j in i + 1..n {
            let (dx, dy) = (y[i][0] - y[j][0], y[i][1] - y[j][1]);
            let w = 1.0 / (1.0 + dx * dx + dy * dy);
            num[i * n + j] = w;
            num[j * n + i] = w;
            z += 2.0 * w;
        }
    }
    z.max(Real::MIN_POSITIVE)
}

/// Symmetric p_ij (row-major N × N, zero diagonal, summing to 1), floored at 10⁻¹² as in the
/// reference implementation so that no pair is ignored entirely.
fn joint_probabilities(x: &DMatrix<Real>, perplexity: Real) -> Vec<Real> {
    let n = x.nrows();
    let cond = conditional_probabilities(x, perplexity);
    let mut p = vec![0.0; n * n];
    let scale = 1.0 / (2.0 * n as Real);
    for i in 0..n {
        for j in 0..n {
            if i != j {
                p[i * n + j] = ((cond[i * n + j] + cond[j * n + i]) * scale).max(1e-12);
            }
        }
    }
    p
}

/// p_{j|i} (row i sums to 1) with β_i bisected until the entropy of row i is ln(perplexity)
/// within 10⁻¹⁰ nats, or 200 steps (a row whose neighbours are all equally far has entropy
/// ln(N − 1) whatever β: it stays uniform).
fn conditional_probabilities(x: &DMatrix<Real>, perplexity: Real) -> Vec<Real> {
    let n = x.nrows();
    let mut d = vec![0.0; n * n];
    for i in 0..n {
        for j in i + 1..n {
            let s = (x.row(i) - x.row(j)).norm_squared();
            d[i * n + j] = s;
            d[j * n + i] = s;
        }
    }
    let target = perplexity.ln();
    let mut cond = vec![0.0; n * n];
    let mut row = vec![0.0; n];
    for i in 0..n {
        let di = &d[i * n..(i + 1) * n];
        // Distances relative to the nearest neighbour: the largest term is exp(0) = 1, so the
        // sum never underflows to 0, whatever β and the scale of the data.
        let dmin = (0..n)
            .filter(|&j| j != i)
            .map(|j| di[j])
            .fold(Real::INFINITY, Real::min);
        let spread: Real = (0..n)
            .filter(|&j| j != i)
            .map(|j| di[j] - dmin)
            .sum::<Real>()
            / (n - 1) as Real;
        let mut beta = if spread > 0.0 { 1.0 / spread } else { 1.0 };
        let (mut lo, mut hi) = (0.0, Real::INFINITY);
        for _ in 0..200 {
            let mut sum = 0.0;
            let mut weighted = 0.0;
            for j in 0..n {
                row[j] = if j == i {
                    0.0
                } else {
                    (-(beta * (di[j] - dmin))).exp()
                };
                sum += row[j];
                weighted += row[j] * (di[j] - dmin);
            }
            // H = ln Σ + β·E[d − d_min]: the entropy of P_i in nats.
            let entropy = sum.ln() + beta * weighted / sum;
            let diff = entropy - target;
            if diff.abs() < 1e-10 {
                break;
            }
            if diff > 0.0 {
                lo = beta;
                beta = if hi.is_finite() {
                    0.5 * (beta + hi)
                } else {
                    2.0 * beta
                };
            } else {
                hi = beta;
                beta = 0.5 * (beta + lo);
            }
        }
        let sum: Real = row.iter().sum();
        for j in 0..n {
            cond[i * n + j] = row[j] / sum;
        }
    }
    cond
}

/// At least one row and one column, all finite.
fn check_set(data: &DMatrix<Real>) -> Result<()> {
    let (n, p) = data.shape();
    if n == 0 || p == 0 {
        return Err(CoreError::InvalidOption {
            what: "an embedding needs at least one row and one feature column (rows)",
            value: n as Real,
        });
    }
    for (i, row) in data.row_iter().enumerate() {
        if let Some(&v) = row.iter().find(|v| !v.is_finite()) {
            return Err(CoreError::NonFinite {
                what: "feature value of row",
                index: i,
                value: v,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two clusters of `per` points each in ℝ⁶, centres 10 apart, spread 0.5.
    fn two_clusters(per: usize, seed: u64) -> DMatrix<Real> {
        let mut rng = SplitMix64(seed);
        DMatrix::from_fn(2 * per, 6, |i, c| {
            let centre = if i < per { 0.0 } else { 10.0 };
            let off = if c == 0 { centre } else { 0.3 * centre };
            off + 0.5 * rng.normal()
        })
    }

    fn nearest(coords: &DMatrix<Real>, i: usize) -> usize {
        (0..coords.nrows())
            .filter(|&j| j != i)
            .min_by(|&a, &b| {
                let da = (coords.row(a) - coords.row(i)).norm();
                let db = (coords.row(b) - coords.row(i)).norm();
                da.total_cmp(&db)
            })
            .unwrap()
    }

    #[test]
    fn pca_of_points_on_a_line_is_one_dimensional_and_keeps_distances() {
        let u = [0.3, -1.2, 2.0, 0.0, 0.7];
        let ts = [-2.0, 0.0, 0.5, 1.25, 3.0, 7.5];
        let x = DMatrix::from_fn(ts.len(), 5, |i, c| 10.0 + c as Real + ts[i] * u[c]);
        let norm_u = u.iter().map(|v| v * v).sum::<Real>().sqrt();
        let pca = pca_2d(&x, &PcaOptions::default()).unwrap();
        assert_eq!(pca.coords.shape(), (6, 2));
        for i in 0..ts.len() {
            assert!(pca.coords[(i, 1)].abs() < 1e-10, "row {i}: {}", pca.coords);
            for j in 0..ts.len() {
                let got = (pca.coords[(i, 0)] - pca.coords[(j, 0)]).abs();
                let want = (ts[i] - ts[j]).abs() * norm_u;
                assert!((got - want).abs() < 1e-10, "rows {i}, {j}: {got} vs {want}");
            }
        }
        assert!((pca.explained[0] - 1.0).abs() < 1e-12);
        assert!(pca.explained[1] < 1e-12);
    }

    #[test]
    fn pca_recovers_the_dominant_direction_and_standardises_safely() {
        // Column 0 varies most, column 2 is constant: standardising must not divide by 0.
        let x = DMatrix::from_fn(8, 3, |i, c| match c {
            0 => 5.0 * (i as Real).sin(),
            1 => 0.1 * (i as Real * 1.7).cos(),
            _ => 42.0,
        });
        let plain = pca_2d(&x, &PcaOptions::default()).unwrap();
        assert!(plain.components[(0, 0)] > 0.99, "{}", plain.components);
        let std = pca_2d(
            &x,
            &PcaOptions {
                scaling: Scaling::Columns,
            },
        )
        .unwrap();
        assert!(std.coords.iter().all(|v| v.is_finite()));
        assert_eq!(std.components[(2, 0)], 0.0);
        assert_eq!(std.components[(2, 1)], 0.0);
        // Standardised, both varying columns carry unit variance: explained ≈ ½ each.
        assert!((std.explained[0] + std.explained[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn group_scaling_weighs_groups_alike_whatever_their_unit() {
        // Group 0: five columns in "millimetres", group 1: one column of another unit.
        let x = DMatrix::from_fn(9, 6, |i, c| {
            let v = ((i * 7 + c * 3) % 11) as Real;
            if c < 5 { 1e3 * v } else { 0.01 * v * v }
        });
        let labels = vec![0, 0, 0, 0, 0, 1];
        let s = scale_columns(&x, &Scaling::Groups(labels.clone())).unwrap();
        let group_norm = |cols: std::ops::Range<usize>| {
            (0..9)
                .map(|i| cols.clone().map(|c| s[(i, c)] * s[(i, c)]).sum::<Real>())
                .sum::<Real>()
                / 9.0
        };
        assert!((group_norm(0..5) - 1.0).abs() < 1e-12);
        assert!((group_norm(5..6) - 1.0).abs() < 1e-12);
        // Within a group the relative scale stays: column ratios of the spread are kept.
        let spread = |m: &DMatrix<Real>, c: usize| m.column(c).norm();
        let centred = scale_columns(&x, &Scaling::None).unwrap();
        let before = spread(&centred, 0) / spread(&centred, 1);
        assert!((spread(&s, 0) / spread(&s, 1) - before).abs() < 1e-9 * before);
        // Changing a group's unit changes nothing.
        let mut metres = x.clone();
        for i in 0..9 {
            for c in 0..5 {
                metres[(i, c)] *= 1e-3;
            }
        }
        let s2 = scale_columns(&metres, &Scaling::Groups(labels)).unwrap();
        assert!((&s - &s2).amax() < 1e-12);
        assert!(matches!(
            scale_columns(&x, &Scaling::Groups(vec![0; 5])),
            Err(CoreError::SizeMismatch { .. })
        ));
    }

    #[test]
    fn small_and_degenerate_sets_give_finite_embeddings() {
        for n in 1..=4 {
            let x = DMatrix::from_fn(n, 3, |i, c| (i * 3 + c) as Real * 0.7 - (i * i) as Real);
            let pca = pca_2d(
                &x,
                &PcaOptions {
                    scaling: Scaling::Columns,
                },
            )
            .unwrap();
            let t = tsne_2d(&x, &TsneOptions::default()).unwrap();
            for (what, c) in [("pca", &pca.coords), ("tsne", &t.coords)] {
                assert_eq!(c.shape(), (n, 2), "{what} n = {n}");
                assert!(c.iter().all(|v| v.is_finite()), "{what} n = {n}: {c}");
            }
            assert_eq!(t.perplexity, 1.0, "n = {n}");
            if n == 1 {
                assert_eq!(pca.coords, DMatrix::zeros(1, 2));
                assert_eq!(t.coords, DMatrix::zeros(1, 2));
            }
            if n == 2 {
                assert!(pca.coords.column(1).amax() < 1e-12);
            }
        }
        // Identical rows: no variance anywhere.
        let same = DMatrix::from_fn(6, 4, |_, c| c as Real);
        let pca = pca_2d(
            &same,
            &PcaOptions {
                scaling: Scaling::Columns,
            },
        )
        .unwrap();
        assert_eq!(pca.coords, DMatrix::zeros(6, 2));
        let t = tsne_2d(&same, &TsneOptions::default()).unwrap();
        assert!(t.coords.iter().all(|v| v.is_finite()), "{}", t.coords);
        // One column.
        let col = DMatrix::from_fn(5, 1, |i, _| (i * i) as Real);
        let pca = pca_2d(&col, &PcaOptions::default()).unwrap();
        assert_eq!(pca.coords.column(1).amax(), 0.0);
    }

    #[test]
    fn bad_sets_and_settings_are_typed_errors() {
        let empty = DMatrix::<Real>::zeros(0, 3);
        assert!(matches!(
            pca_2d(&empty, &PcaOptions::default()),
            Err(CoreError::InvalidOption { .. })
        ));
        assert!(matches!(
            tsne_2d(&DMatrix::zeros(3, 0), &TsneOptions::default()),
            Err(CoreError::InvalidOption { .. })
        ));
        let mut x = DMatrix::from_element(4, 2, 1.0);
        x[(2, 1)] = Real::NAN;
        assert!(matches!(
            pca_2d(&x, &PcaOptions::default()),
            Err(CoreError::NonFinite { index: 2, .. })
        ));
        let ok = two_clusters(3, 1);
        for opts in [
            TsneOptions {
                perplexity: 0.0,
                ..TsneOptions::default()
            },
            TsneOptions {
                perplexity: Real::NAN,
                ..TsneOptions::default()
            },
            TsneOptions {
                learning_rate: Some(-1.0),
                ..TsneOptions::default()
            },
            TsneOptions {
                early_exaggeration: 0.5,
                ..TsneOptions::default()
            },
        ] {
            assert!(
                matches!(tsne_2d(&ok, &opts), Err(CoreError::InvalidOption { .. })),
                "{opts:?}"
            );
        }
    }

    #[test]
    fn tsne_separates_two_clusters_and_is_deterministic() {
        let x = two_clusters(20, 7);
        let opts = TsneOptions {
            perplexity: 8.0,
            ..TsneOptions::default()
        };
        let a = tsne_2d(&x, &opts).unwrap();
        assert_eq!(a.coords.shape(), (40, 2));
        assert!(a.coords.iter().all(|v| v.is_finite()));
        for i in 0..40 {
            let j = nearest(&a.coords, i);
            assert_eq!(i < 20, j < 20, "point {i}'s nearest is {j}:\n{}", a.coords);
        }
        assert!(a.kl_divergence.is_finite() && a.kl_divergence >= 0.0);
        let b = tsne_2d(&x, &opts).unwrap();
        assert_eq!(a, b, "same seed, same embedding");
        let c = tsne_2d(
            &x,
            &TsneOptions {
                seed: 2,
                ..opts.clone()
            },
        )
        .unwrap();
        assert_ne!(a.coords, c.coords, "another seed, another start");
        // The clusters are also apart in PCA.
        let pca = pca_2d(&x, &PcaOptions::default()).unwrap();
        for i in 0..40 {
            assert_eq!(i < 20, nearest(&pca.coords, i) < 20, "pca point {i}");
        }
    }

    #[test]
    fn perplexity_is_clamped_to_the_set() {
        assert_eq!(effective_perplexity(30.0, 1), 1.0);
        assert_eq!(effective_perplexity(30.0, 3), 1.0);
        assert_eq!(effective_perplexity(30.0, 28), 9.0);
        assert_eq!(effective_perplexity(30.0, 210), 30.0);
        assert_eq!(effective_perplexity(0.2, 210), 1.0);
    }

    #[test]
    fn conditional_entropies_hit_the_perplexity() {
        let x = two_clusters(10, 3);
        let n = x.nrows();
        let cond = conditional_probabilities(&x, 5.0);
        for i in 0..n {
            let row = &cond[i * n..(i + 1) * n];
            assert_eq!(row[i], 0.0);
            let h: Real = row.iter().filter(|&&v| v > 0.0).map(|v| -v * v.ln()).sum();
            assert!((h - 5f64.ln()).abs() < 1e-8, "row {i}: entropy {h}");
        }
        let p = joint_probabilities(&x, 5.0);
        let sum: Real = p.iter().sum();
        assert!((sum - 1.0).abs() < 1e-9, "Σp = {sum}");
        for i in 0..n {
            for j in 0..n {
                assert_eq!(p[i * n + j], p[j * n + i]);
            }
        }
    }
}
