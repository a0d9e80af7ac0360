//! Trajectory cloning (docs/method.md §7, eqs. 8–9): move the sink, keep the local shape.
//!
//! The incidence matrix C^P ∈ ℝ^{d×n} has column k = p_{k+1} − p_k (σ through the VAPs to ζ).
//! Cloning to a new sink ζ̄ looks for inner points p̄ whose incidence rows point the same way:
//! min Σ_rows cosineLoss(C^P_{i,:}, C^{P̄}_{i,:}), cosineLoss(u, v) = 1 − u·v/(‖u‖‖v‖).
//!
//! Row i of C^P sums to ζ_i − σ_i. Where λ_i = (ζ̄_i − σ_i)/(ζ_i − σ_i) > 0, scaling the row by
//! λ_i keeps its direction (loss 0) and ends it at ζ̄_i: p̄_{k,i} = σ_i + λ_i(p_{k,i} − σ_i).
//! That is exact and it is what [`CloneMethod::Cosine`] does for every such row.
//!
//! Rows where no positive scale exists — λ_i ≤ 0 (the new sink lies on the other side of the
//! source) or |ζ_i − σ_i| ≈ 0 (a closed shape: the movement returns to where it started) — have
//! no zero-loss clone with the sink moved, and, taken literally, the cosine loss has **no
//! minimiser** there. Write the row's differences as c = (D/n)·1 + c⊥ (D = ζ_i − σ_i, c⊥ ⊥ 1)
//! and a clone's as c̄ = (D̄/n)·1 + w (D̄ = ζ̄_i − σ_i fixed by the new sink). For ‖w‖ = s the
//! best w is s·c⊥/‖c⊥‖, giving cos(s) = (D·D̄/n + s‖c⊥‖)/(‖c‖·√(D̄²/n + s²)), whose derivative
//! has the sign of ‖c⊥‖·D̄²/n − s·D·D̄/n ≥ 0 when D·D̄ ≤ 0: the loss only falls as the row's
//! excursions grow, towards 1 − ‖c⊥‖/‖c‖ at s → ∞. A numerical optimiser would run off to
//! arbitrarily large VAPs. So this module solves the bounded problem instead — the clone may
//! not vary about its drift more than the original did, ‖c̄⊥‖ ≤ ‖c⊥‖ — whose exact minimiser, by
//! the monotonicity above, is s = ‖c⊥‖, i.e. c̄ = c + ((D̄ − D)/n)·1: the [`CloneMethod::Ramp`]
//! warp p̄_{k,i} = p_{k,i} + (k/n)(ζ̄_i − ζ_i), also the least-squares smallest change of the
//! differences that reaches ζ̄_i. For D̄ = 0 (the clone becomes closed) every s > 0 gives the
//! same loss and the ramp is again a minimiser. The tests check the closed form against a
//! numerical search over the bounded set. The resulting loss is reported so the user sees it.
//! "≈ 0" means |ζ_i − σ_i| ≤ 1e-9·(1 + max_k |p_{k,i} − σ_i|).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::{CoreError, Real, Result};

/// How to warp the points to the new sink.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CloneMethod {
    /// Keep the shape ([`clone_shape`]): the similarity about σ taking ζ to ζ̄ for an open
    /// movement, the ramp for a closed one, blended smoothly in between. Never explodes: the
    /// curve moves by at most 2.5 × the sink's move.
    #[default]
    Shape,
    /// The paper's per-axis scaling (eq. 9): keep each incidence row's direction, ramp
    /// fallback where no positive scale exists. Each axis scales by (ζ̄_i − σ_i)/(ζ_i − σ_i),
    /// which is unbounded as ζ_i − σ_i → 0.
    Cosine,
    /// p̄_k = p_k + (k/n)(ζ̄ − ζ) for every row.
    Ramp,
}

impl CloneMethod {
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Shape => "shape",
            Self::Cosine => "cosine",
            Self::Ramp => "ramp",
        }
    }
}

/// Below this |ζ − σ| / extent, [`CloneMethod::Shape`] is the ramp alone (a closed or nearly
/// closed movement: a similarity would scale it by the sink's move over a short span).
pub const SHAPE_RAMP_BELOW: Real = 0.2;
/// From this |ζ − σ| / extent on, [`CloneMethod::Shape`] is the similarity alone.
pub const SHAPE_SIMILARITY_FROM: Real = 0.4;

/// The shape-keeping clone: points (d × (n+1), n ≥ 1) moved so the sink lands on `new_sink`,
/// the source kept, for a movement of the given `extent` (its bounding-box diagonal; the
/// points' own when `None`).
///
/// With D = ζ − σ and D̄ = ζ̄ − σ, the **similarity** S(p) = σ + s·R·(p − σ) has s = ‖D̄‖/‖D‖
/// and R the rotation by the angle between D and D̄ in their plane (identity on its
/// complement), so S(ζ) = ζ̄ and every shape is kept exactly. S is affine and the basis sums
/// to one, so the decoded curve is S of the old curve, and a curve point c moves by at most
/// ‖c − σ‖·‖D̄ − D‖/‖D‖. That is large when ‖D‖ is small against the extent, so with
/// ρ = ‖D‖/extent the result is w·S(P) + (1 − w)·ramp(P), w = smoothstep((ρ − 0.2)/0.2): the
/// ramp (each point moves by at most ‖ζ̄ − ζ‖) below ρ = 0.2, the similarity from ρ = 0.4,
/// continuous in between. The curve then moves by at most 2.5·‖ζ̄ − ζ‖ whatever the shape.
/// Both ends are exact (σ untouched, ζ̄ written).
///
/// ```
/// # use vap_core::clone::clone_shape;
/// # use nalgebra::DMatrix;
/// // An open L: doubling the span and turning it by 90° doubles and turns every point.
/// let p = DMatrix::from_row_slice(2, 3, &[0.0, 1.0, 2.0,   0.0, 1.0, 0.0]);
/// let c = clone_shape(&p, &[0.0, 4.0], None)?;
/// assert!((c.points[(0, 1)] + 2.0).abs() < 1e-12 && (c.points[(1, 1)] - 2.0).abs() < 1e-12);
/// assert_eq!((c.points[(0, 2)], c.points[(1, 2)]), (0.0, 4.0));
/// # Ok::<(), vap_core::CoreError>(())
/// ```
pub fn clone_shape(
    points: &DMatrix<Real>,
    new_sink: &[Real],
    extent: Option<Real>,
) -> Result<Cloned> {
    check_clone_inputs(points, new_sink)?;
    let (d, k) = points.shape();
    let n = k - 1;
    let sigma: Vec<Real> = points.column(0).iter().copied().collect();
    let span: Vec<Real> = (0..d).map(|i| points[(i, n)] - sigma[i]).collect();
    let target: Vec<Real> = (0..d).map(|i| new_sink[i] - sigma[i]).collect();
    let extent = extent.unwrap_or_else(|| crate::near::extent(points));
    let norm = |v: &[Real]| v.iter().map(|x| x * x).sum::<Real>().sqrt();
    let (len, len_new) = (norm(&span), norm(&target));
    let rho = if extent > 0.0 { len / extent } else { 0.0 };
    let x = ((rho - SHAPE_RAMP_BELOW) / (SHAPE_SIMILARITY_FROM - SHAPE_RAMP_BELOW)).clamp(0.0, 1.0);
    let w = if len > 0.0 && len_new > 0.0 {
        x * x * (3.0 - 2.0 * x)
    } else {
        0.0
    };
    let mut out = points.clone();
    for c in 1..n {
        let ramp = c as Real / n as Real;
        let v: Vec<Real> = (0..d).map(|i| points[(i, c)] - sigma[i]).collect();
        let sim = if w > 0.0 {
            similarity(&v, &span, &target, len, len_new)
        } else {
            v.clone()
        };
        for i in 0..d {
            let ramped = points[(i, c)] + ramp * (new_sink[i] - points[(i, n)]);
            out[(i, c)] = w * (sigma[i] + sim[i]) + (1.0 - w) * ramped;
        }
    }
    for i in 0..d {
        out[(i, n)] = new_sink[i];
    }
    if !out.iter().all(|v| v.is_finite()) {
        return Err(CoreError::Numerical("cloned points overflow f64"));
    }
    let loss = total_cosine_loss(points, &out);
    Ok(Cloned {
        points: out,
        loss,
        fallback_rows: Vec::new(),
    })
}

/// s·R·v for the similarity taking `from` (length `len` > 0) to `to` (length `len_to` > 0):
/// R rotates in the plane of the two by the angle between them.
fn similarity(v: &[Real], from: &[Real], to: &[Real], len: Real, len_to: Real) -> Vec<Real> {
    let d = v.len();
    let s = len_to / len;
    let e1: Vec<Real> = from.iter().map(|x| x / len).collect();
    let u: Vec<Real> = to.iter().map(|x| x / len_to).collect();
    let cos = e1
        .iter()
        .zip(&u)
        .map(|(a, b)| a * b)
        .sum::<Real>()
        .clamp(-1.0, 1.0);
    // e2: the unit vector of u's part orthogonal to e1 (the plane's second axis).
    let mut e2: Vec<Real> = (0..d).map(|i| u[i] - cos * e1[i]).collect();
    let mut sin = norm2(&e2);
    if sin <= 1e-15 {
        if cos > 0.0 {
            return v.iter().map(|x| s * x).collect();
        }
        // Opposite directions: a half turn in any plane through e1.
        let axis = (0..d)
            .min_by(|&a, &b| e1[a].abs().total_cmp(&e1[b].abs()))
            .unwrap_or(0);
        e2 = (0..d)
            .map(|i| Real::from(u8::from(i == axis)) - e1[axis] * e1[i])
            .collect();
        let n2 = norm2(&e2);
        if n2 == 0.0 {
            // d = 1: the half turn is a reflection through σ.
            return v.iter().map(|x| -s * x).collect();
        }
        e2.iter_mut().for_each(|x| *x /= n2);
        sin = 0.0;
    } else {
        e2.iter_mut().for_each(|x| *x /= sin);
    }
    let a = v.iter().zip(&e1).map(|(x, y)| x * y).sum::<Real>();
    let b = v.iter().zip(&e2).map(|(x, y)| x * y).sum::<Real>();
    // v = a·e1 + b·e2 + rest; R turns (a, b) by the angle and keeps the rest.
    let (ra, rb) = (cos * a - sin * b, sin * a + cos * b);
    (0..d)
        .map(|i| s * (v[i] + (ra - a) * e1[i] + (rb - b) * e2[i]))
        .collect()
}

fn norm2(v: &[Real]) -> Real {
    v.iter().map(|x| x * x).sum::<Real>().sqrt()
}

fn check_clone_inputs(points: &DMatrix<Real>, new_sink: &[Real]) -> Result<()> {
    let d = points.nrows();
    check_member(points, d)?;
    if new_sink.len() != d {
        return Err(CoreError::SizeMismatch {
            what: "new sink vs dims",
            expected: d,
            got: new_sink.len(),
        });
    }
    if let Some((index, &value)) = new_sink.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(CoreError::NonFinite {
            what: "new sink",
            index,
            value,
        });
    }
    Ok(())
}

/// A cloned set of points and how well each row kept its direction.
#[derive(Debug, Clone, PartialEq)]
pub struct Cloned {
    /// P̄, d × (n+1): σ unchanged, ζ̄ last.
    pub points: DMatrix<Real>,
    /// Σ_rows cosineLoss(C^P_i, C^{P̄}_i); 0 when every row was scaled exactly.
    pub loss: Real,
    /// Rows (dims) that used the ramp fallback under [`CloneMethod::Cosine`].
    pub fallback_rows: Vec<usize>,
}

/// The incidence matrix C^P (d × n): column k = p_{k+1} − p_k.
pub fn incidence(points: &DMatrix<Real>) -> DMatrix<Real> {
    let n = points.ncols().saturating_sub(1);
    DMatrix::from_fn(points.nrows(), n, |i, k| {
        points[(i, k + 1)] - points[(i, k)]
    })
}

/// cosineLoss(u, v) = 1 − u·v/(‖u‖‖v‖); 0 if both are zero, 1 if exactly one is.
pub fn cosine_loss(u: &[Real], v: &[Real]) -> Real {
    let dot: Real = u.iter().zip(v).map(|(a, b)| a * b).sum();
    let nu = u.iter().map(|a| a * a).sum::<Real>().sqrt();
    let nv = v.iter().map(|a| a * a).sum::<Real>().sqrt();
    match (nu > 0.0, nv > 0.0) {
        (false, false) => 0.0,
        (true, true) => (1.0 - dot / (nu * nv)).max(0.0),
        _ => 1.0,
    }
}

/// Σ_rows cosineLoss between the incidence rows of two point sets.
pub fn total_cosine_loss(original: &DMatrix<Real>, cloned: &DMatrix<Real>) -> Real {
    let (c0, c1) = (incidence(original), incidence(cloned));
    (0..c0.nrows())
        .map(|i| {
            let u: Vec<Real> = c0.row(i).iter().copied().collect();
            let v: Vec<Real> = c1.row(i).iter().copied().collect();
            cosine_loss(&u, &v)
        })
        .sum()
}

/// Clones `points` (d × (n+1), n ≥ 1) to end at `new_sink`; the source stays put.
///
/// ```
/// # use vap_core::clone::{clone_to_sink, CloneMethod};
/// # use nalgebra::DMatrix;
/// let p = DMatrix::from_row_slice(2, 4, &[0.0, 1.0, 3.0, 4.0,   0.0, 2.0, 1.0, 2.0]);
/// let c = clone_to_sink(&p, &[8.0, 1.0], CloneMethod::Cosine)?;
/// assert_eq!(c.points[(0, 3)], 8.0);
/// assert_eq!(c.points[(1, 3)], 1.0);
/// assert!(c.loss < 1e-12); // both rows scaled by a positive λ
/// # Ok::<(), vap_core::CoreError>(())
/// ```
pub fn clone_to_sink(
    points: &DMatrix<Real>,
    new_sink: &[Real],
    method: CloneMethod,
) -> Result<Cloned> {
    clone_to_sink_in(points, new_sink, method, None)
}

/// As [`clone_to_sink`], for a movement of the given extent (its bounding-box diagonal), which
/// [`CloneMethod::Shape`] weighs its similarity and ramp by (the points' own extent when
/// `None`; far-off VAPs make that larger than the movement's).
pub fn clone_to_sink_in(
    points: &DMatrix<Real>,
    new_sink: &[Real],
    method: CloneMethod,
    extent: Option<Real>,
) -> Result<Cloned> {
    if method == CloneMethod::Shape {
        return clone_shape(points, new_sink, extent);
    }
    check_clone_inputs(points, new_sink)?;
    let (d, k) = points.shape();
    let n = k - 1;
    let mut out = points.clone();
    let mut fallback_rows = Vec::new();
    for i in 0..d {
        let sigma = points[(i, 0)];
        let zeta = points[(i, n)];
        let target = new_sink[i];
        let span = zeta - sigma;
        let extent = (0..k)
            .map(|c| (points[(i, c)] - sigma).abs())
            .fold(0.0, Real::max);
        let lambda = (target - sigma) / span;
        let exact = method == CloneMethod::Cosine
            && span.abs() > 1e-9 * (1.0 + extent)
            && lambda.is_finite()
            && lambda > 0.0;
        if exact {
            for c in 1..n {
                out[(i, c)] = sigma + lambda * (points[(i, c)] - sigma);
            }
        } else {
            if method == CloneMethod::Cosine {
                fallback_rows.push(i);
            }
            for c in 1..n {
                out[(i, c)] = points[(i, c)] + (c as Real / n as Real) * (target - zeta);
            }
        }
        out[(i, n)] = target; // exactly ζ̄
    }
    if !out.iter().all(|v| v.is_finite()) {
        return Err(CoreError::Numerical("cloned points overflow f64"));
    }
    let loss = total_cosine_loss(points, &out);
    Ok(Cloned {
        points: out,
        loss,
        fallback_rows,
    })
}

/// Clones a pose (docs/method.md §15): the dims other than the orientation's by `method` (in
/// their own space: a similarity never mixes millimetres with radians), the orientation's
/// dims by the ramp. The ramp adds (k/n)·(c̄ − c) to the k-th point's chart coordinates, so the
/// orientation ends exactly at the new one, each point's coordinates move by at most the
/// sink's change, and every decoded orientation is still a rotation. `extent` is the
/// movement's extent in the other dims (as for [`clone_to_sink_in`]).
///
/// Without an orientation (`None`) this is [`clone_to_sink_in`].
pub fn clone_pose(
    points: &DMatrix<Real>,
    new_sink: &[Real],
    method: CloneMethod,
    extent: Option<Real>,
    orientation: Option<&crate::rotation::Orientation>,
) -> Result<Cloned> {
    let Some(orientation) = orientation else {
        return clone_to_sink_in(points, new_sink, method, extent);
    };
    check_clone_inputs(points, new_sink)?;
    orientation.check(points.nrows())?;
    let turn = orientation.dims();
    let (others, turning): (Vec<usize>, Vec<usize>) =
        (0..points.nrows()).partition(|i| !turn.contains(i));
    let part = |rows: &[usize], method: CloneMethod, extent: Option<Real>| {
        let sink: Vec<Real> = rows.iter().map(|&i| new_sink[i]).collect();
        clone_to_sink_in(&points.select_rows(rows), &sink, method, extent)
    };
    let mut out = points.clone();
    let mut fallback_rows = Vec::new();
    for (rows, cloned) in [
        (&others, part(&others, method, extent)),
        (&turning, part(&turning, CloneMethod::Ramp, None)),
    ] {
        if rows.is_empty() {
            continue;
        }
        let cloned = cloned?;
        for (r, &i) in rows.iter().enumerate() {
            out.set_row(i, &cloned.points.row(r));
        }
        fallback_rows.extend(cloned.fallback_rows.iter().map(|&r| rows[r]));
    }
    fallback_rows.sort_unstable();
    let loss = total_cosine_loss(points, &out);
    Ok(Cloned {
        points: out,
        loss,
        fallback_rows,
    })
}

/// Translates all points so the source lands on `new_source` (the VAPs move with it).
pub fn shift_source(points: &DMatrix<Real>, new_source: &[Real]) -> Result<DMatrix<Real>> {
    if new_source.len() != points.nrows() || points.ncols() == 0 {
        return Err(CoreError::SizeMismatch {
            what: "new source vs dims",
            expected: points.nrows(),
            got: new_source.len(),
        });
    }
    let mut out = points.clone();
    for i in 0..points.nrows() {
        let shift = new_source[i] - points[(i, 0)];
        for c in 0..points.ncols() {
            out[(i, c)] += shift;
        }
        out[(i, 0)] = new_source[i];
    }
    Ok(out)
}

/// The default common source and sink of a set (docs/method.md §7, "cloning a set"): the mean of the
/// sources σ_k and the mean of the sinks ζ_k of the point sets (each d × (n_k+1), n_k ≥ 1).
///
/// Errors on an empty set, a set whose members differ in d, or a member with fewer than two
/// points.
///
/// ```
/// # use vap_core::clone::mean_endpoints;
/// # use nalgebra::DMatrix;
/// let a = DMatrix::from_row_slice(1, 3, &[0.0, 5.0, 2.0]);
/// let b = DMatrix::from_row_slice(1, 3, &[2.0, 1.0, 6.0]);
/// let (source, sink) = mean_endpoints(&[a, b])?;
/// assert_eq!((source, sink), (vec![1.0], vec![4.0]));
/// # Ok::<(), vap_core::CoreError>(())
/// ```
pub fn mean_endpoints(sets: &[DMatrix<Real>]) -> Result<(Vec<Real>, Vec<Real>)> {
    let Some(first) = sets.first() else {
        return Err(CoreError::SizeMismatch {
            what: "point sets in the set (at least one)",
            expected: 1,
            got: 0,
        });
    };
    let d = first.nrows();
    let mut source = vec![0.0; d];
    let mut sink = vec![0.0; d];
    for p in sets {
        check_member(p, d)?;
        let last = p.ncols() - 1;
        for i in 0..d {
            source[i] += p[(i, 0)];
            sink[i] += p[(i, last)];
        }
    }
    let inv = 1.0 / sets.len() as Real;
    for v in source.iter_mut().chain(sink.iter_mut()) {
        *v *= inv;
    }
    if let Some((index, &value)) = source
        .iter()
        .chain(&sink)
        .enumerate()
        .find(|(_, v)| !v.is_finite())
    {
        return Err(CoreError::NonFinite {
            what: "mean of the endpoints",
            index,
            value,
        });
    }
    Ok((source, sink))
}

/// Clones every point set of a set to one common source and sink (docs/method.md §7, "cloning a set:
/// all demos to one common source and sink").
///
/// Each P_k is first translated so its source lands on `source` ([`shift_source`]: the VAPs
/// move with it, the incidence matrix is unchanged), then cloned to `sink` by `method`
/// ([`clone_to_sink`]). Every clone therefore starts exactly at `source` and ends exactly at
/// `sink`, bit for bit; each [`Cloned::loss`] is that of its own clone. The members may have
/// different orders but must share d.
///
/// ```
/// # use vap_core::clone::{clone_set, mean_endpoints, CloneMethod};
/// # use nalgebra::DMatrix;
/// let a = DMatrix::from_row_slice(2, 3, &[0.0, 1.0, 2.0,   0.0, 2.0, 1.0]);
/// let b = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 5.0,   1.0, 4.0, 3.0]);
/// let (source, sink) = mean_endpoints(&[a.clone(), b.clone()])?;
/// for c in clone_set(&[a, b], &source, &sink, CloneMethod::Cosine)? {
///     assert_eq!(c.points.column(0).as_slice(), source.as_slice());
///     assert_eq!(c.points.column(2).as_slice(), sink.as_slice());
///     assert!(c.loss < 1e-12); // both rows of both sets scale by a positive λ
/// }
/// # Ok::<(), vap_core::CoreError>(())
/// ```
pub fn clone_set(
    sets: &[DMatrix<Real>],
    source: &[Real],
    sink: &[Real],
    method: CloneMethod,
) -> Result<Vec<Cloned>> {
    clone_set_in(sets, source, sink, method, None)
}

/// As [`clone_set`], with each member's movement extent (its bounding-box diagonal, one per
/// set), which [`CloneMethod::Shape`] weighs its similarity and ramp by ([`clone_to_sink_in`];
/// `None`: each member's points' own extent).
///
/// ```
/// # use vap_core::clone::{clone_set_in, CloneMethod};
/// # use nalgebra::DMatrix;
/// let a = DMatrix::from_row_slice(2, 3, &[0.0, 1.0, 2.0,   0.0, 2.0, 1.0]);
/// let b = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 5.0,   1.0, 4.0, 3.0]);
/// let sink = [3.0, 2.0];
/// let clones = clone_set_in(&[a, b], &[0.5, 0.5], &sink, CloneMethod::Shape, Some(&[2.5, 4.5]))?;
/// for c in clones {
///     assert_eq!(c.points.column(0).as_slice(), &[0.5, 0.5]);
///     assert_eq!(c.points.column(2).as_slice(), &sink);
/// }
/// # Ok::<(), vap_core::CoreError>(())
/// ```
pub fn clone_set_in(
    sets: &[DMatrix<Real>],
    source: &[Real],
    sink: &[Real],
    method: CloneMethod,
    extents: Option<&[Real]>,
) -> Result<Vec<Cloned>> {
    if let Some(e) = extents
        && e.len() != sets.len()
    {
        return Err(CoreError::SizeMismatch {
            what: "extents vs point sets",
            expected: sets.len(),
            got: e.len(),
        });
    }
    let d = source.len();
    if sink.len() != d {
        return Err(CoreError::SizeMismatch {
            what: "common sink vs common source dims",
            expected: d,
            got: sink.len(),
        });
    }
    if let Some((index, &value)) = source.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(CoreError::NonFinite {
            what: "common source",
            index,
            value,
        });
    }
    sets.iter()
        .enumerate()
        .map(|(i, p)| {
            check_member(p, d)?;
            let extent = extents.map(|e| e[i]);
            clone_to_sink_in(&shift_source(p, source)?, sink, method, extent)
        })
        .collect()
}

/// A member of a set: d rows, at least source and sink.
fn check_member(p: &DMatrix<Real>, d: usize) -> Result<()> {
    if p.nrows() != d {
        return Err(CoreError::SizeMismatch {
            what: "dims of a point set vs the set's",
            expected: d,
            got: p.nrows(),
        });
    }
    if p.ncols() < 2 {
        return Err(CoreError::SizeMismatch {
            what: "points (at least source and sink)",
            expected: 2,
            got: p.ncols(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> DMatrix<Real> {
        DMatrix::from_row_slice(2, 5, &[0.0, 1.0, 2.5, 3.0, 4.0, 1.0, 3.0, 2.0, 4.0, 5.0])
    }

    #[test]
    fn identity_when_sink_unchanged() {
        let p = sample();
        let c = clone_to_sink(&p, &[4.0, 5.0], CloneMethod::Cosine).unwrap();
        assert!((&c.points - &p).amax() < 1e-15);
        assert!(c.loss < 1e-15);
    }

    #[test]
    fn exact_rows_keep_direction() {
        let p = sample();
        let c = clone_to_sink(&p, &[10.0, 2.0], CloneMethod::Cosine).unwrap();
        assert_eq!(c.points.column(0), p.column(0));
        assert_eq!(c.points[(0, 4)], 10.0);
        assert_eq!(c.points[(1, 4)], 2.0);
        let (a, b) = (incidence(&p), incidence(&c.points));
        for i in 0..2 {
            let lambda = b.row(i).sum() / a.row(i).sum();
            assert!(lambda > 0.0);
            for k in 0..4 {
                assert!((b[(i, k)] - lambda * a[(i, k)]).abs() < 1e-9);
            }
        }
        assert!(c.loss < 1e-12 && c.fallback_rows.is_empty());
    }

    #[test]
    fn negative_scale_falls_back_to_ramp_and_reports_loss() {
        let p = sample();
        let c = clone_to_sink(&p, &[-4.0, 5.0], CloneMethod::Cosine).unwrap();
        assert_eq!(c.fallback_rows, vec![0]);
        assert_eq!(c.points[(0, 4)], -4.0);
        for k in 1..4 {
            let want = p[(0, k)] + (k as Real / 4.0) * (-8.0);
            assert!((c.points[(0, k)] - want).abs() < 1e-12);
        }
        assert!(c.loss > 0.0);
    }

    #[test]
    fn closed_shape_uses_ramp() {
        let p = DMatrix::from_row_slice(1, 4, &[0.0, 2.0, -1.0, 0.0]);
        let c = clone_to_sink(&p, &[3.0], CloneMethod::Cosine).unwrap();
        assert_eq!(c.fallback_rows, vec![0]);
        assert_eq!(c.points[(0, 3)], 3.0);
        assert!((c.points[(0, 1)] - 3.0).abs() < 1e-12);
        assert!((c.points[(0, 2)] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn ramp_matches_formula() {
        let p = sample();
        let c = clone_to_sink(&p, &[6.0, 9.0], CloneMethod::Ramp).unwrap();
        for i in 0..2 {
            let delta = [2.0, 4.0][i];
            for k in 0..5 {
                let want = p[(i, k)] + (k as Real / 4.0) * delta;
                assert!((c.points[(i, k)] - want).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn bad_input_is_typed() {
        let p = sample();
        assert!(clone_to_sink(&p, &[1.0], CloneMethod::Cosine).is_err());
        assert!(clone_to_sink(&p, &[f64::NAN, 1.0], CloneMethod::Cosine).is_err());
        let s = shift_source(&p, &[10.0, 10.0]).unwrap();
        assert_eq!(s[(0, 0)], 10.0);
        assert!((s[(1, 4)] - 14.0).abs() < 1e-12);
    }

    #[test]
    fn set_clones_start_and_end_exactly_at_the_common_endpoints() {
        let a = sample();
        let mut b = sample() * 1.7;
        b.add_scalar_mut(0.3);
        b[(1, 2)] = -6.0;
        // A member whose x row runs backwards (negative λ) and a closed one.
        let c = DMatrix::from_row_slice(2, 5, &[3.0, 2.0, 1.5, 0.5, 0.1, 1.0, 3.0, 2.0, 4.0, 1.0]);
        let sets = vec![a, b, c];
        let (source, sink) = mean_endpoints(&sets).unwrap();
        for i in 0..2 {
            let want_src: Real = sets.iter().map(|p| p[(i, 0)]).sum::<Real>() / 3.0;
            let want_snk: Real = sets.iter().map(|p| p[(i, 4)]).sum::<Real>() / 3.0;
            assert!((source[i] - want_src).abs() < 1e-12, "source {source:?}");
            assert!((sink[i] - want_snk).abs() < 1e-12, "sink {sink:?}");
        }
        for method in [CloneMethod::Cosine, CloneMethod::Ramp] {
            let clones = clone_set(&sets, &source, &sink, method).unwrap();
            assert_eq!(clones.len(), 3);
            for (k, cl) in clones.iter().enumerate() {
                assert_eq!(
                    cl.points.column(0).as_slice(),
                    &source[..],
                    "{method:?} {k}"
                );
                assert_eq!(cl.points.column(4).as_slice(), &sink[..], "{method:?} {k}");
                assert!(cl.points.iter().all(|v| v.is_finite()));
            }
        }
        // Translation first: a member that already has the common ends is unchanged.
        let mut d = sample();
        for i in 0..2 {
            d[(i, 0)] = source[i];
            d[(i, 4)] = sink[i];
        }
        let same = clone_set(
            std::slice::from_ref(&d),
            &source,
            &sink,
            CloneMethod::Cosine,
        )
        .unwrap();
        assert!((&same[0].points - &d).amax() < 1e-12);
    }

    #[test]
    fn bad_sets_are_typed_errors() {
        assert!(mean_endpoints(&[]).is_err());
        let three = DMatrix::zeros(3, 4);
        assert!(mean_endpoints(&[sample(), three.clone()]).is_err());
        assert!(
            clone_set(
                &[sample(), three],
                &[0.0, 0.0],
                &[1.0, 1.0],
                CloneMethod::Cosine
            )
            .is_err()
        );
        assert!(clone_set(&[sample()], &[0.0, 0.0], &[1.0], CloneMethod::Cosine).is_err());
        assert!(
            clone_set(
                &[sample()],
                &[f64::NAN, 0.0],
                &[1.0, 1.0],
                CloneMethod::Cosine
            )
            .is_err()
        );
        assert!(
            clone_set(
                &[DMatrix::zeros(2, 1)],
                &[0.0; 2],
                &[1.0; 2],
                CloneMethod::Ramp
            )
            .is_err()
        );
        assert!(
            clone_set(&[], &[0.0; 2], &[1.0; 2], CloneMethod::Ramp)
                .unwrap()
                .is_empty()
        );
    }

    /// Loss of one row's differences against a candidate.
    fn row_loss(c: &[Real], cbar: &[Real]) -> Real {
        cosine_loss(c, cbar)
    }

    /// Projects w onto {w ⊥ 1, ‖w‖ ≤ r}.
    fn project(w: &mut [Real], r: Real) {
        let mean = w.iter().sum::<Real>() / w.len() as Real;
        w.iter_mut().for_each(|x| *x -= mean);
        let norm = w.iter().map(|x| x * x).sum::<Real>().sqrt();
        if norm > r {
            w.iter_mut().for_each(|x| *x *= r / norm);
        }
    }

    proptest::proptest! {
        /// Where no positive scale exists, the ramp is the exact cosine minimiser over clones
        /// that vary about their drift no more than the original (the module doc's argument):
        /// projected gradient descent from many starts inside that set never beats it, and
        /// leaving the set (larger excursions) does lower the loss — why the bound is needed.
        #[test]
        fn ramp_is_the_bounded_cosine_minimiser(
            inner in proptest::collection::vec(-5.0..5.0f64, 2..7),
            sink in -20.0..-0.5f64,
            seed in 0u64..1000,
        ) {
            // σ = 0, ζ = 1 (D > 0), ζ̄ = sink < 0: λ < 0 for this row.
            let mut row = vec![0.0];
            row.extend(&inner);
            row.push(1.0);
            let n = row.len() - 1;
            let p = DMatrix::from_row_slice(1, n + 1, &row);
            let cloned = clone_to_sink(&p, &[sink], CloneMethod::Cosine).unwrap();
            proptest::prop_assert_eq!(&cloned.fallback_rows, &vec![0]);
            let c: Vec<Real> = incidence(&p).row(0).iter().copied().collect();
            let mut c_perp = c.clone();
            project(&mut c_perp, Real::INFINITY);
            let r = c_perp.iter().map(|x| x * x).sum::<Real>().sqrt();
            let drift = sink / n as Real;
            let best = cloned.loss;
            // Numerical search: projected gradient (central differences) from random starts.
            let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
            let mut uniform = || {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as Real / (1u64 << 53) as Real * 2.0 - 1.0
            };
            for _ in 0..8 {
                let mut w: Vec<Real> = (0..n).map(|_| uniform() * r).collect();
                project(&mut w, r);
                let loss_of = |w: &[Real]| {
                    let cbar: Vec<Real> = w.iter().map(|x| x + drift).collect();
                    row_loss(&c, &cbar)
                };
                let mut step = 0.1 * (r + drift.abs());
                for _ in 0..200 {
                    let h = 1e-6 * (r + drift.abs());
                    let g: Vec<Real> = (0..n)
                        .map(|k| {
                            let (mut a, mut b) = (w.clone(), w.clone());
                            a[k] += h;
                            b[k] -= h;
                            (loss_of(&a) - loss_of(&b)) / (2.0 * h)
                        })
                        .collect();
                    let mut trial: Vec<Real> = w.iter().zip(&g).map(|(x, gk)| x - step * gk).collect();
                    project(&mut trial, r);
                    if loss_of(&trial) < loss_of(&w) {
                        w = trial;
                    } else {
                        step *= 0.5;
                    }
                }
                proptest::prop_assert!(loss_of(&w) >= best - 1e-9, "search found {} < ramp {}", loss_of(&w), best);
            }
            // Outside the bound the loss keeps falling (no minimiser without it).
            if r > 1e-6 {
                let wide: Vec<Real> = c_perp.iter().map(|x| 10.0 * x + drift).collect();
                proptest::prop_assert!(row_loss(&c, &wide) < best);
            }
        }
    }
}
