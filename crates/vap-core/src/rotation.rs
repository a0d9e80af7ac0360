//! Orientations that stay rotations (docs/method.md §15).
//!
//! An orientation track R_1 … R_m (3 × 3 rotation matrices) is encoded as ordinary dims in a
//! [`Chart`], relative to a reference rotation (the first frame). The default chart is four
//! dims, the unit quaternions of R_1ᵀ R_j, each of the sign nearest the previous one (hemisphere
//! continuity): S³ covers SO(3) twice without a singular point, so a smooth motion gives a
//! smooth quaternion curve whatever its axis does. Any four coordinates decode to a rotation
//! through q/|q|: a decoded matrix is orthonormal with determinant 1 to rounding, whatever the
//! encoding did between the samples. The rotation-vector chart (three dims, the log map,
//! unwrapped) reads older documents; it is singular at every vector of length 2πk, which a
//! motion coming near a full turn from its start about a changing axis reaches. Nine free dims
//! (the matrix entries) would decode to matrices that are not rotations.
//!
//! The maps keep their precision at every angle: the quaternion of a matrix from its largest
//! component (Shepperd, nothing cancels), the logarithm as θ = 2·atan2(|v|, w) (not acos of
//! the trace, which loses half the digits near 0 and π), the exponential by Rodrigues' formula
//! with the Taylor series of sin θ/θ and (1 − cos θ)/θ² near 0.

use nalgebra::{DMatrix, Matrix3, Vector3, Vector4};

use crate::{CoreError, Real, Result};

/// How far from orthonormal an input matrix may be, ‖RᵀR − I‖_F, before it is refused: data
/// printed with four or more decimals (JIGSAWS) is within it; a scaled or sheared matrix is not.
pub const ROTATION_TOLERANCE: Real = 1e-2;

/// The rotation nearest to `m` (its orthogonal polar factor, by SVD), if `m` is within
/// [`ROTATION_TOLERANCE`] of orthonormal and not a reflection; `index` names the sample in the
/// error.
pub fn nearest_rotation(m: &Matrix3<Real>, index: usize) -> Result<Matrix3<Real>> {
    if m.iter().any(|v| !v.is_finite()) {
        let value = m
            .iter()
            .copied()
            .find(|v| !v.is_finite())
            .unwrap_or(Real::NAN);
        return Err(CoreError::NonFinite {
            what: "a rotation's entries",
            index,
            value,
        });
    }
    let distance = (m.transpose() * m - Matrix3::identity()).norm();
    let reflection = if m.determinant() < 0.0 {
        ", and it is a reflection (determinant −1)"
    } else {
        ""
    };
    // Entries near f64::MAX make the distance ∞ or NaN: refused as well.
    if !distance.is_finite() || distance > ROTATION_TOLERANCE || !reflection.is_empty() {
        return Err(CoreError::NotARotation {
            index,
            distance,
            tolerance: ROTATION_TOLERANCE,
            reflection,
        });
    }
    let svd = m.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Err(CoreError::Numerical(
            "the SVD of a rotation did not converge",
        ));
    };
    Ok(u * v_t)
}

/// The rotation vector of `r` (the logarithm: axis × angle, angle in [0, π]).
pub fn log(r: &Matrix3<Real>) -> Vector3<Real> {
    let [w, x, y, z] = quaternion(r);
    let s = (x * x + y * y + z * z).sqrt();
    if s == 0.0 {
        return Vector3::zeros();
    }
    // The quaternion's sign is free; w ≥ 0 gives the angle in [0, π].
    let (w, x, y, z) = if w < 0.0 {
        (-w, -x, -y, -z)
    } else {
        (w, x, y, z)
    };
    let theta = 2.0 * s.atan2(w);
    Vector3::new(x, y, z) * (theta / s)
}

/// The rotation of rotation vector `omega` (the exponential map, Rodrigues' formula).
pub fn exp(omega: &Vector3<Real>) -> Matrix3<Real> {
    let theta2 = omega.norm_squared();
    let theta = theta2.sqrt();
    // sin θ / θ and (1 − cos θ) / θ², by their series where θ is small.
    let (a, b) = if theta < 1e-4 {
        (1.0 - theta2 / 6.0, 0.5 - theta2 / 24.0)
    } else {
        let half = 0.5 * theta;
        (theta.sin() / theta, 2.0 * (half.sin() / theta).powi(2))
    };
    let k = omega.cross_matrix();
    Matrix3::identity() + k * a + k * k * b
}

/// The coefficients a = (1 − cos θ)/θ², b = (θ − sin θ)/θ³ of the left Jacobian and their
/// derivatives over θ, a′/θ and b′/θ: by their series below θ = 1 (where the closed forms
/// cancel; eight terms leave under 1e-18), in closed form above.
fn jacobian_coefficients(theta: Real) -> [Real; 4] {
    let t2 = theta * theta;
    if theta < 1.0 {
        // a = Σ (−1)^k θ^2k/(2k+2)!, b = Σ (−1)^k θ^2k/(2k+3)!, a′/θ and b′/θ termwise.
        let mut out = [0.0; 4];
        let mut power = 1.0; // θ^2k
        let mut lower = 0.0; // θ^(2k−2), 0 for k = 0
        let mut factorial = 2.0; // (2k+2)!
        for k in 0..9 {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            let next = factorial * (2 * k + 3) as Real; // (2k+3)!
            out[0] += sign * power / factorial;
            out[1] += sign * power / next;
            if k > 0 {
                let derivative = sign * (2 * k) as Real * lower;
                out[2] += derivative / factorial;
                out[3] += derivative / next;
            }
            lower = power;
            power *= t2;
            factorial = next * (2 * k + 4) as Real;
        }
        out
    } else {
        let (sin, cos) = theta.sin_cos();
        let one_minus_cos = 2.0 * (0.5 * theta).sin().powi(2);
        let t3 = t2 * theta;
        let t4 = t2 * t2;
        [
            one_minus_cos / t2,
            (theta - sin) / t3,
            sin / t3 - 2.0 * one_minus_cos / t4,
            one_minus_cos / t4 - 3.0 * (theta - sin) / (t4 * theta),
        ]
        .map(|v| if cos.is_finite() { v } else { Real::NAN })
    }
}

/// The angular velocity (rad per time unit, in the reference's frame) of the orientation
/// R(t) = `reference` · exp(ω(t)) where ω = `omega` and ω̇ = `omega_dot`: Ṙ Rᵀ = [w]×,
/// w = reference · J(ω) ω̇, J the left Jacobian of SO(3),
/// J = I + a(θ)[ω]× + b(θ)[ω]×², θ = |ω|.
pub fn angular_velocity(
    reference: &Matrix3<Real>,
    omega: &Vector3<Real>,
    omega_dot: &Vector3<Real>,
) -> Vector3<Real> {
    let [a, b, ..] = jacobian_coefficients(omega.norm());
    let k = omega.cross(omega_dot);
    reference * (omega_dot + k * a + omega.cross(&k) * b)
}

/// The angular acceleration ẇ of the orientation of [`angular_velocity`], given ω̈ =
/// `omega_ddot` as well: reference · (J ω̈ + J̇ ω̇), where J̇ ω̇ = θ̇a′ (ω × ω̇) +
/// θ̇b′ ω × (ω × ω̇) + b ω̇ × (ω × ω̇), θ̇ = ω·ω̇/θ.
pub fn angular_acceleration(
    reference: &Matrix3<Real>,
    omega: &Vector3<Real>,
    omega_dot: &Vector3<Real>,
    omega_ddot: &Vector3<Real>,
) -> Vector3<Real> {
    let [a, b, da, db] = jacobian_coefficients(omega.norm());
    // θ̇ a′ = (ω·ω̇)(a′/θ), likewise for b: no division by θ.
    let rate = omega.dot(omega_dot);
    let k = omega.cross(omega_dot);
    let j_ddot =
        omega_ddot + omega.cross(omega_ddot) * a + omega.cross(&omega.cross(omega_ddot)) * b;
    let j_dot = k * (rate * da) + omega.cross(&k) * (rate * db) + omega_dot.cross(&k) * b;
    reference * (j_ddot + j_dot)
}

/// The angle of the rotation taking `a` to `b` (the geodesic distance), in [0, π].
pub fn angle_between(a: &Matrix3<Real>, b: &Matrix3<Real>) -> Real {
    log(&(a.transpose() * b)).norm()
}

/// How an orientation is written as coordinates (docs/method.md §15).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Chart {
    /// Four dims (w, x, y, z): the unit quaternion of Rᵣᵀ R, of the sign nearest the previous
    /// sample's; decoded through q/|q|. No singular point: the default.
    #[default]
    Quaternion,
    /// Three dims: the rotation vector log(Rᵣᵀ R), unwrapped; decoded through the exponential
    /// map. Singular where |ω| = 2πk, k ≥ 1 (every such vector is the reference itself).
    Vector,
}

impl Chart {
    /// Both charts.
    pub const ALL: [Self; 2] = [Self::Quaternion, Self::Vector];

    /// How many dims a point of the chart has.
    pub const fn dim_count(self) -> usize {
        match self {
            Self::Quaternion => 4,
            Self::Vector => 3,
        }
    }

    /// The name a document writes (`"quaternion"`, `"vector"`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Quaternion => "quaternion",
            Self::Vector => "vector",
        }
    }

    /// The chart of a document's name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// The suffixes of its dims' names (a JIGSAWS arm's pose names them `qw, qx, qy, qz` or
    /// `rx, ry, rz`).
    pub const fn dim_suffixes(self) -> &'static [&'static str] {
        match self {
            Self::Quaternion => &["qw", "qx", "qy", "qz"],
            Self::Vector => &["rx", "ry", "rz"],
        }
    }

    /// The rotation of chart coordinates `c` (relative to the reference; `c` has
    /// [`Chart::dim_count`] values). A quaternion of length 0 or not finite reads as the
    /// identity, so every input decodes to a rotation.
    pub fn rotation(self, c: &[Real]) -> Matrix3<Real> {
        match self {
            Self::Quaternion => {
                let q = Vector4::new(c[0], c[1], c[2], c[3]);
                let n = q.norm();
                if n > 0.0 && n.is_finite() {
                    quaternion_rotation(&(q / n))
                } else {
                    Matrix3::identity()
                }
            }
            Self::Vector => exp(&Vector3::new(c[0], c[1], c[2])),
        }
    }

    /// The coordinates of rotation `r` (relative to the reference), of its equivalents the
    /// one nearest `near` (the quaternion's sign, the rotation vector's whole turns).
    pub fn coordinates(self, r: &Matrix3<Real>, near: &[Real]) -> Vec<Real> {
        match self {
            Self::Quaternion => {
                let q = Vector4::from(quaternion(r));
                let near = Vector4::new(near[0], near[1], near[2], near[3]);
                let q = if q.dot(&near) < 0.0 { -q } else { q };
                q.as_slice().to_vec()
            }
            Self::Vector => {
                let near = Vector3::new(near[0], near[1], near[2]);
                unwrap(log(r), &near).as_slice().to_vec()
            }
        }
    }

    /// The coordinates of the identity (the reference itself).
    pub fn identity(self) -> Vec<Real> {
        match self {
            Self::Quaternion => vec![1.0, 0.0, 0.0, 0.0],
            Self::Vector => vec![0.0; 3],
        }
    }

    /// The angular velocity w (in the reference's frame before `reference` turns it: Ṙ Rᵀ =
    /// [w]×) of R(t) = `reference` · R(c(t)), given c and ċ = `dot`.
    pub fn angular_velocity(
        self,
        reference: &Matrix3<Real>,
        c: &[Real],
        dot: &[Real],
    ) -> Vector3<Real> {
        match self {
            Self::Quaternion => {
                let (q, q_dot) = (
                    Vector4::from_column_slice(c),
                    Vector4::from_column_slice(dot),
                );
                let n2 = q.norm_squared();
                if !(n2 > 0.0 && n2.is_finite()) {
                    return Vector3::zeros();
                }
                reference * (vector_part(&q_dot, &q) * (2.0 / n2))
            }
            Self::Vector => angular_velocity(
                reference,
                &Vector3::from_column_slice(c),
                &Vector3::from_column_slice(dot),
            ),
        }
    }

    /// The angular acceleration ẇ of [`Chart::angular_velocity`], given c̈ = `ddot` as well.
    pub fn angular_acceleration(
        self,
        reference: &Matrix3<Real>,
        c: &[Real],
        dot: &[Real],
        ddot: &[Real],
    ) -> Vector3<Real> {
        match self {
            Self::Quaternion => {
                let q = Vector4::from_column_slice(c);
                let (q_dot, q_ddot) = (
                    Vector4::from_column_slice(dot),
                    Vector4::from_column_slice(ddot),
                );
                let n2 = q.norm_squared();
                if !(n2 > 0.0 && n2.is_finite()) {
                    return Vector3::zeros();
                }
                // ω = 2 Im(q̇ q*)/|q|²; Im(q̇ q̇*) = 0, so ω̇ = 2 Im(q̈ q*)/|q|² − ω·2(q·q̇)/|q|².
                let omega = vector_part(&q_dot, &q) * (2.0 / n2);
                reference
                    * (vector_part(&q_ddot, &q) * (2.0 / n2) - omega * (2.0 * q.dot(&q_dot) / n2))
            }
            Self::Vector => angular_acceleration(
                reference,
                &Vector3::from_column_slice(c),
                &Vector3::from_column_slice(dot),
                &Vector3::from_column_slice(ddot),
            ),
        }
    }
}

/// Im(a b*) of quaternions a, b stored (w, x, y, z): b₀a⃗ − a₀b⃗ − a⃗ × b⃗.
fn vector_part(a: &Vector4<Real>, b: &Vector4<Real>) -> Vector3<Real> {
    let av = Vector3::new(a[1], a[2], a[3]);
    let bv = Vector3::new(b[1], b[2], b[3]);
    av * b[0] - bv * a[0] - av.cross(&bv)
}

/// The rotation of unit quaternion `q` = (w, x, y, z).
fn quaternion_rotation(q: &Vector4<Real>) -> Matrix3<Real> {
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    Matrix3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// An orientation track as chart coordinates: the reference (the first rotation) and the
/// coordinates of R_1ᵀ R_j, each the equivalent nearest the previous sample's,
/// `chart.dim_count()` × m.
#[derive(Debug, Clone, PartialEq)]
pub struct RotationTrack {
    /// R_1, the first orientation.
    pub reference: Matrix3<Real>,
    /// How the coordinates are written.
    pub chart: Chart,
    /// The coordinates, one column per sample.
    pub coordinates: DMatrix<Real>,
}

impl RotationTrack {
    /// The track of `rotations` in the default chart (quaternions). Each rotation must be
    /// within [`ROTATION_TOLERANCE`] of one (the nearest is used); an empty track is refused.
    pub fn new(rotations: &[Matrix3<Real>]) -> Result<Self> {
        Self::in_chart(rotations, Chart::default())
    }

    /// The track of `rotations` in `chart`.
    pub fn in_chart(rotations: &[Matrix3<Real>], chart: Chart) -> Result<Self> {
        let Some(first) = rotations.first() else {
            return Err(CoreError::EmptyDemonstration {
                samples: 0,
                dims: chart.dim_count(),
            });
        };
        let reference = nearest_rotation(first, 0)?;
        let mut coordinates = DMatrix::zeros(chart.dim_count(), rotations.len());
        let mut previous = chart.identity();
        for (j, r) in rotations.iter().enumerate() {
            let r = nearest_rotation(r, j)?;
            let c = chart.coordinates(&(reference.transpose() * r), &previous);
            coordinates.column_mut(j).copy_from_slice(&c);
            previous = c;
        }
        Ok(Self {
            reference,
            chart,
            coordinates,
        })
    }

    /// The rotation of chart coordinates `c` relative to the reference.
    pub fn rotation(&self, c: &[Real]) -> Matrix3<Real> {
        self.reference * self.chart.rotation(c)
    }

    /// The coordinates of orientation `r` relative to the reference, of its equivalents the
    /// one nearest `near` — for cloning to a new end pose, the new sink of the orientation
    /// dims, nearest the old sink so the clone turns the short way from it. `r` is checked as
    /// an input sample is (`index` names it).
    pub fn coordinates_of(
        &self,
        r: &Matrix3<Real>,
        near: &[Real],
        index: usize,
    ) -> Result<Vec<Real>> {
        Orientation::of_track(self, 0).coordinates_of(r, near, index)
    }
}

/// Which dims of a demonstration are an orientation track: the chart's coordinates in dims
/// `first_dim .. first_dim + chart.dim_count()`, relative to `reference`
/// (R(c) = reference · R_chart(c)).
///
/// A demonstration, an encoding's points and every curve they decode to share it: any
/// coordinates in those dims are a rotation, so editing, cloning or decoding them between the
/// samples keeps every orientation a rotation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orientation {
    /// Index of the first of the orientation's dims.
    pub first_dim: usize,
    /// The rotation the coordinates are relative to (the track's first orientation).
    pub reference: Matrix3<Real>,
    /// How the coordinates are written.
    pub chart: Chart,
}

impl Orientation {
    /// The orientation of a track whose coordinates are the dims from `first_dim` on.
    pub fn of_track(track: &RotationTrack, first_dim: usize) -> Self {
        Self {
            first_dim,
            reference: track.reference,
            chart: track.chart,
        }
    }

    /// The orientation's dims, as a range of row indices.
    pub fn dims(&self) -> std::ops::Range<usize> {
        self.first_dim..self.first_dim + self.chart.dim_count()
    }

    /// Checks that the dims fit in `dim_count` dims and that the reference is a rotation to
    /// rounding (orthonormal and of determinant 1 within 1e-9).
    pub fn check(&self, dim_count: usize) -> Result<()> {
        if self.dims().end > dim_count {
            return Err(CoreError::SizeMismatch {
                what: "orientation dims beyond the dimension count",
                expected: dim_count,
                got: self.dims().end,
            });
        }
        let distance = (self.reference.transpose() * self.reference - Matrix3::identity()).norm();
        let det = self.reference.determinant();
        if !(distance <= 1e-9 && (det - 1.0).abs() <= 1e-9) {
            return Err(CoreError::NotARotation {
                index: 0,
                distance: if distance.is_finite() {
                    distance
                } else {
                    Real::INFINITY
                },
                tolerance: 1e-9,
                reflection: if det < 0.0 {
                    ", and it is a reflection (determinant −1)"
                } else {
                    ""
                },
            });
        }
        Ok(())
    }

    /// The rotation of one position's column (all d coordinates; the orientation's are read).
    pub fn rotation_at(&self, column: &[Real]) -> Matrix3<Real> {
        self.reference * self.chart.rotation(&column[self.dims()])
    }

    /// The angular velocity at one position's column, given its time derivative (all d
    /// coordinates each).
    pub fn angular_velocity_at(&self, column: &[Real], dot: &[Real]) -> Vector3<Real> {
        let d = self.dims();
        self.chart
            .angular_velocity(&self.reference, &column[d.clone()], &dot[d])
    }

    /// The angular acceleration at one position's column, given its first and second time
    /// derivatives.
    pub fn angular_acceleration_at(
        &self,
        column: &[Real],
        dot: &[Real],
        ddot: &[Real],
    ) -> Vector3<Real> {
        let d = self.dims();
        self.chart.angular_acceleration(
            &self.reference,
            &column[d.clone()],
            &dot[d.clone()],
            &ddot[d],
        )
    }

    /// The coordinates of orientation `r` (checked as an input sample is, `index` naming it),
    /// of its equivalents the one nearest `near` (e.g. the old sink's orientation coordinates,
    /// so a clone turns the short way).
    pub fn coordinates_of(
        &self,
        r: &Matrix3<Real>,
        near: &[Real],
        index: usize,
    ) -> Result<Vec<Real>> {
        if near.len() != self.chart.dim_count() {
            return Err(CoreError::SizeMismatch {
                what: "orientation coordinates",
                expected: self.chart.dim_count(),
                got: near.len(),
            });
        }
        let r = nearest_rotation(r, index)?;
        Ok(self
            .chart
            .coordinates(&(self.reference.transpose() * r), near))
    }
}

/// Below this angle a rotation vector's axis is mostly rounding (ω is computed to about 1e-16
/// absolute), so [`unwrap`] takes the whole turns about the previous vector's axis instead.
const AXIS_NOISE_ANGLE: Real = 1e-6;

/// Of the rotation vectors equivalent to `omega` (the same rotation: ω + 2πk·ω̂ for whole k),
/// the one nearest `previous`.
///
/// Within [`AXIS_NOISE_ANGLE`] of the identity, ω̂ is rounding, and 2πk·ω̂ would carry that
/// noise times 2πk into the vector; the equivalent is then taken as 2πk·p̂ + ω (p̂ the previous
/// vector's axis), continuous, and the same rotation to within the angle of ω.
fn unwrap(omega: Vector3<Real>, previous: &Vector3<Real>) -> Vector3<Real> {
    let theta = omega.norm();
    let tau = std::f64::consts::TAU;
    let p = previous.norm();
    if theta < AXIS_NOISE_ANGLE {
        if p == 0.0 {
            return omega;
        }
        return previous * ((p / tau).round() * tau / p) + omega;
    }
    let axis = omega / theta;
    // Along the axis the equivalents are at θ + 2πk; the nearest to `previous` has k from the
    // previous vector's component along the axis.
    let along = previous.dot(&axis);
    let k = ((along - theta) / tau).round();
    let candidates = [k - 1.0, k, k + 1.0].map(|k| axis * (theta + tau * k));
    candidates
        .into_iter()
        .min_by(|a, b| (a - previous).norm().total_cmp(&(b - previous).norm()))
        .unwrap_or(omega)
}

/// The unit quaternion [w, x, y, z] of rotation `r`, from its largest component (Shepperd).
fn quaternion(r: &Matrix3<Real>) -> [Real; 4] {
    let (m00, m11, m22) = (r[(0, 0)], r[(1, 1)], r[(2, 2)]);
    let trace = m00 + m11 + m22;
    let q = if trace >= m00.max(m11).max(m22) {
        let s = 2.0 * (1.0 + trace).max(0.0).sqrt();
        [
            0.25 * s,
            (r[(2, 1)] - r[(1, 2)]) / s,
            (r[(0, 2)] - r[(2, 0)]) / s,
            (r[(1, 0)] - r[(0, 1)]) / s,
        ]
    } else if m00 >= m11 && m00 >= m22 {
        let s = 2.0 * (1.0 + m00 - m11 - m22).max(0.0).sqrt();
        [
            (r[(2, 1)] - r[(1, 2)]) / s,
            0.25 * s,
            (r[(0, 1)] + r[(1, 0)]) / s,
            (r[(0, 2)] + r[(2, 0)]) / s,
        ]
    } else if m11 >= m22 {
        let s = 2.0 * (1.0 + m11 - m00 - m22).max(0.0).sqrt();
        [
            (r[(0, 2)] - r[(2, 0)]) / s,
            (r[(0, 1)] + r[(1, 0)]) / s,
            0.25 * s,
            (r[(1, 2)] + r[(2, 1)]) / s,
        ]
    } else {
        let s = 2.0 * (1.0 + m22 - m00 - m11).max(0.0).sqrt();
        [
            (r[(1, 0)] - r[(0, 1)]) / s,
            (r[(0, 2)] + r[(2, 0)]) / s,
            (r[(1, 2)] + r[(2, 1)]) / s,
            0.25 * s,
        ]
    };
    let n = q.iter().map(|v| v * v).sum::<Real>().sqrt();
    q.map(|v| v / n)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::basis::Basis;
    use crate::encode::{Encoder, Endpoints};

    fn column(m: &DMatrix<Real>, j: usize) -> Vec<Real> {
        m.column(j).iter().copied().collect()
    }

    fn orthonormal_error(r: &Matrix3<Real>) -> Real {
        (r.transpose() * r - Matrix3::identity()).norm()
    }

    /// Rotation vectors at every kind of angle: 0, tiny, ordinary, near and at π.
    fn vectors() -> Vec<Vector3<Real>> {
        let axes = [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(0.3, -0.8, 0.52).normalize(),
            Vector3::new(-1.0, 1.0, 1.0).normalize(),
        ];
        let angles = [
            0.0,
            1e-12,
            1e-6,
            1e-3,
            0.7,
            2.0,
            std::f64::consts::PI - 1e-6,
            std::f64::consts::PI - 1e-9,
        ];
        axes.iter()
            .flat_map(|a| angles.iter().map(move |&t| a * t))
            .collect()
    }

    #[test]
    fn log_inverts_exp_at_every_angle() {
        for w in vectors() {
            let r = exp(&w);
            assert!(orthonormal_error(&r) < 1e-14, "{w:?}");
            assert!((r.determinant() - 1.0).abs() < 1e-14, "{w:?}");
            let back = log(&r);
            // The rotation is what matters (near π the axis may flip sign): compare rotations,
            // and the vector itself away from π.
            assert!(angle_between(&exp(&back), &r) < 1e-14, "{w:?}");
            if w.norm() < 3.0 {
                assert!(
                    (back - w).norm() < 1e-13 * (1.0 + w.norm()),
                    "{w:?} → {back:?}"
                );
            }
        }
    }

    #[test]
    fn a_tool_turning_three_times_unwraps_past_pi() {
        // Three turns about a tilted axis, 300 samples: |ω| grows to 6π without jumps.
        let axis = Vector3::new(0.2, 0.1, 1.0).normalize();
        let tilt = exp(&Vector3::new(0.4, -0.3, 0.1));
        let m = 300;
        let truth: Vec<Matrix3<Real>> = (0..m)
            .map(|j| {
                tilt * exp(&(axis * (3.0 * std::f64::consts::TAU * j as Real / (m - 1) as Real)))
            })
            .collect();
        let track = RotationTrack::in_chart(&truth, Chart::Vector).unwrap();
        let norms: Vec<Real> = track.coordinates.column_iter().map(|c| c.norm()).collect();
        assert!(
            norms.windows(2).all(|w| (w[1] - w[0]).abs() < 0.1),
            "a jump"
        );
        assert!(
            (norms[m - 1] - 3.0 * std::f64::consts::TAU).abs() < 1e-9,
            "{}",
            norms[m - 1]
        );
        // The last frame is the identity relative to the tilt (three whole turns), where the
        // log's axis is rounding: still the linear continuation, not that noise times 6π.
        let last = column(&track.coordinates, m - 1);
        let want = axis * (3.0 * std::f64::consts::TAU);
        assert!(
            (Vector3::from_column_slice(&last) - want).norm() < 1e-9,
            "{last:?}"
        );
        for (j, r) in truth.iter().enumerate() {
            let omega = column(&track.coordinates, j);
            assert!(
                angle_between(&track.rotation(&omega), r) < 1e-12,
                "sample {j}"
            );
        }
        // As quaternions: unit, each within a small step of the previous (no sign flips).
        let track = RotationTrack::new(&truth).unwrap();
        assert_eq!(track.coordinates.nrows(), 4);
        for (j, r) in truth.iter().enumerate() {
            let q = track.coordinates.column(j);
            assert!((q.norm() - 1.0).abs() < 1e-14);
            assert!(angle_between(&track.rotation(q.as_slice()), r) < 1e-12);
            if j > 0 {
                assert!(
                    (q - track.coordinates.column(j - 1)).norm() < 0.05,
                    "a flip at {j}"
                );
            }
        }
    }

    #[test]
    fn an_encoded_orientation_track_decodes_to_rotations_near_the_truth() {
        // A wrist-like motion: a smooth sweep of axis and angle, 400 samples.
        let m = 400;
        let t: Vec<Real> = (0..m).map(|j| j as Real / (m - 1) as Real).collect();
        let truth: Vec<Matrix3<Real>> = t
            .iter()
            .map(|&s| {
                exp(&Vector3::new(
                    1.2 * (3.0 * s).sin(),
                    0.8 * s * s,
                    2.5 * s - 0.6 * (5.0 * s).cos(),
                ))
            })
            .collect();
        for chart in Chart::ALL {
            let track = RotationTrack::in_chart(&truth, chart).unwrap();
            let basis = Basis::nbernstein(20, 200.0).unwrap();
            let enc = Encoder::new()
                .encode(&basis, Endpoints::Pinned, &t, &track.coordinates)
                .unwrap();
            let decoded = enc.decode(&t).unwrap();
            let mut worst: Real = 0.0;
            for (j, r) in truth.iter().enumerate() {
                let back = track.rotation(&column(&decoded, j));
                assert!(orthonormal_error(&back) < 1e-12, "{chart:?} sample {j}");
                assert!(
                    (back.determinant() - 1.0).abs() < 1e-12,
                    "{chart:?} sample {j}"
                );
                worst = worst.max(angle_between(&back, r));
            }
            // The encoding's own error, as an angle: small at n = 20.
            assert!(worst < 2e-2, "{chart:?}: worst angle error {worst}");
            // Between the samples too, on a finer grid: still rotations.
            let fine: Vec<Real> = (0..=1000).map(|j| j as Real / 1000.0).collect();
            let fine_decoded = enc.decode(&fine).unwrap();
            for j in 0..fine.len() {
                let r = track.rotation(&column(&fine_decoded, j));
                assert!(orthonormal_error(&r) < 1e-12);
            }
        }
    }

    #[test]
    fn quaternions_follow_near_full_turns_about_a_wandering_axis() {
        // 1.5 turns about an axis that wanders (n = 20, a fixed δ): the rotation vectors pass
        // near the 2π sphere (every point of it is the first frame) and swing; the quaternions
        // do not.
        let m = 300;
        let t: Vec<Real> = (0..m).map(|j| j as Real / (m - 1) as Real).collect();
        let truth: Vec<Matrix3<Real>> = t
            .iter()
            .map(|&s| {
                let axis = Vector3::new(0.4 * (2.0 * s).sin(), 0.3, 1.0).normalize();
                exp(&(axis * (0.3 + 3.0 * std::f64::consts::PI * s)))
            })
            .collect();
        let worst = |chart: Chart| {
            let track = RotationTrack::in_chart(&truth, chart).unwrap();
            let enc = Encoder::new()
                .encode(
                    &Basis::nbernstein(20, 200.0).unwrap(),
                    Endpoints::Pinned,
                    &t,
                    &track.coordinates,
                )
                .unwrap();
            let decoded = enc.decode(&t).unwrap();
            (0..m)
                .map(|j| angle_between(&track.rotation(&column(&decoded, j)), &truth[j]))
                .fold(0.0, Real::max)
        };
        let (quaternion, vector) = (worst(Chart::Quaternion), worst(Chart::Vector));
        assert!(quaternion < 5e-3, "quaternions off by {quaternion} rad");
        assert!(
            vector > 0.1,
            "the vectors' failure is gone ({vector} rad): revisit §15"
        );
    }

    #[test]
    fn any_quaternion_coordinates_decode_to_a_rotation() {
        let cases = [
            [1.0, 0.0, 0.0, 0.0],
            [2.0, -1.0, 0.5, 3.0],
            [1e-300, 1e-300, 0.0, 0.0],
            [0.0; 4],
            [Real::NAN, 0.0, 0.0, 1.0],
            [Real::INFINITY, 1.0, 0.0, 0.0],
        ];
        for c in cases {
            let r = Chart::Quaternion.rotation(&c);
            assert!(orthonormal_error(&r) < 1e-14, "{c:?}");
            assert!((r.determinant() - 1.0).abs() < 1e-14, "{c:?}");
        }
        // q and −q, and q scaled, are the same rotation.
        let q = [0.3, -0.5, 0.2, 0.7];
        let minus = q.map(|v| -v);
        let scaled = q.map(|v| 4.0 * v);
        let r = Chart::Quaternion.rotation(&q);
        assert!(angle_between(&r, &Chart::Quaternion.rotation(&minus)) < 1e-14);
        assert!(angle_between(&r, &Chart::Quaternion.rotation(&scaled)) < 1e-14);
        // The coordinates of a rotation come back with the sign nearest the hint.
        let back = Chart::Quaternion.coordinates(&r, &minus);
        assert!(back.iter().zip(&minus).map(|(a, b)| a * b).sum::<Real>() > 0.0);
        assert!(angle_between(&Chart::Quaternion.rotation(&back), &r) < 1e-14);
    }

    #[test]
    fn a_matrix_far_from_a_rotation_is_refused_with_its_sample() {
        let r = exp(&Vector3::new(0.3, 0.2, -0.1));
        // Rounded to four decimals (as a file prints it): accepted, and made orthonormal.
        let rounded = r.map(|v| (v * 1e4).round() / 1e4);
        let fixed = nearest_rotation(&rounded, 0).unwrap();
        assert!(orthonormal_error(&fixed) < 1e-14);
        assert!((fixed - r).norm() < 1e-4);
        // A column scaled by 1.5: refused, with the sample and the distance.
        let mut scaled = r;
        scaled.set_column(1, &(r.column(1) * 1.5));
        let err = RotationTrack::new(&[r, r, scaled]).unwrap_err();
        assert!(
            matches!(err, CoreError::NotARotation { index: 2, distance, .. } if distance > 1.0),
            "{err:?}"
        );
        assert!(
            err.to_string()
                .starts_with("sample 2 is not a rotation: its columns are"),
            "{err}"
        );
        // A reflection, orthonormal but with determinant −1: refused as one.
        let mirror = r * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
        let err = nearest_rotation(&mirror, 7).unwrap_err();
        assert!(
            err.to_string()
                .ends_with("and it is a reflection (determinant −1)"),
            "{err}"
        );
        // NaN entries: refused as not finite.
        let mut nan = r;
        nan[(1, 1)] = Real::NAN;
        assert!(matches!(
            nearest_rotation(&nan, 3),
            Err(CoreError::NonFinite { index: 3, .. })
        ));
        assert!(RotationTrack::new(&[]).is_err());
        // Entries near f64::MAX (products overflow, some to NaN): refused, no panic.
        let huge = Matrix3::from_fn(|i, j| if (i + j) % 2 == 0 { 1e300 } else { -1e300 });
        assert!(matches!(
            nearest_rotation(&huge, 4),
            Err(CoreError::NotARotation { index: 4, .. })
        ));
    }

    #[test]
    fn a_pose_cloned_to_a_new_end_orientation_ends_there_and_stays_rotations() {
        use crate::clone::{CloneMethod, clone_to_sink};
        let m = 300;
        let t: Vec<Real> = (0..m).map(|j| j as Real / (m - 1) as Real).collect();
        // An orientation sweep of 1.4 turns about a wandering axis.
        let truth: Vec<Matrix3<Real>> = t
            .iter()
            .map(|&s| exp(&(Vector3::new(0.3 * (2.0 * s).sin(), 0.2, 1.0).normalize() * (8.8 * s))))
            .collect();
        let track = RotationTrack::in_chart(&truth, Chart::Vector).unwrap();
        let basis = Basis::nbernstein(15, 100.0).unwrap();
        let enc = Encoder::new()
            .encode(&basis, Endpoints::Pinned, &t, &track.coordinates)
            .unwrap();
        // The new end orientation: the old one turned a further 0.5 rad about x.
        let old_sink = Vector3::from_column_slice(&column(enc.points(), enc.points().ncols() - 1));
        let target = truth[m - 1] * exp(&Vector3::new(0.5, 0.0, 0.0));
        let sink = Vector3::from_column_slice(
            &track
                .coordinates_of(&target, old_sink.as_slice(), m)
                .unwrap(),
        );
        // Of the vectors of the target orientation (a whole turn more or less about its axis),
        // the one nearest the old sink.
        let axis = sink.normalize();
        for k in [-2.0, -1.0, 1.0, 2.0] {
            let other = sink + axis * (std::f64::consts::TAU * k);
            assert!(angle_between(&track.rotation(other.as_slice()), &target) < 1e-12);
            assert!(
                (sink - old_sink).norm() < (other - old_sink).norm(),
                "k = {k}"
            );
        }
        let cloned = clone_to_sink(enc.points(), sink.as_slice(), CloneMethod::Shape).unwrap();
        let cloned = crate::encode::Encoding::from_points(
            basis,
            Endpoints::Pinned,
            cloned.points,
            crate::encode::ErrorMeasures::default(),
        )
        .unwrap();
        let decoded = cloned.decode(&t).unwrap();
        let end = track.rotation(&column(&decoded, m - 1));
        assert!(
            angle_between(&end, &target) < 1e-12,
            "{}",
            angle_between(&end, &target)
        );
        for j in 0..m {
            let r = track.rotation(&column(&decoded, j));
            assert!(orthonormal_error(&r) < 1e-12 && (r.determinant() - 1.0).abs() < 1e-12);
        }
        // The start is untouched.
        let start = track.rotation(&column(&decoded, 0));
        assert!(angle_between(&start, &truth[0]) < 1e-12);
    }

    #[test]
    fn a_pose_clones_its_position_by_shape_and_its_orientation_by_the_ramp() {
        use crate::clone::{CloneMethod, clone_pose, clone_to_sink_in};
        let m = 200;
        let t: Vec<Real> = (0..m).map(|j| j as Real / (m - 1) as Real).collect();
        let truth: Vec<Matrix3<Real>> = t
            .iter()
            .map(|&s| exp(&Vector3::new(0.4 * s, -0.9 * s * s, 1.7 * s)))
            .collect();
        let track = RotationTrack::new(&truth).unwrap();
        // Dims: x, y, z in millimetres, then the four quaternion dims.
        let mut f = DMatrix::zeros(7, m);
        for (j, &s) in t.iter().enumerate() {
            f[(0, j)] = 40.0 * s;
            f[(1, j)] = 15.0 * (3.0 * s).sin();
            f[(2, j)] = -8.0 * s * s;
            f.fixed_view_mut::<4, 1>(3, j)
                .copy_from(&track.coordinates.column(j));
        }
        let names = ["x", "y", "z", "qw", "qx", "qy", "qz"]
            .map(String::from)
            .to_vec();
        let orientation = Orientation::of_track(&track, 3);
        let demo = crate::Demonstration::new("pose", names, t.clone(), f)
            .unwrap()
            .with_orientation(orientation)
            .unwrap();
        let enc = Encoder::new()
            .encode(
                &Basis::nbernstein(12, 80.0).unwrap(),
                Endpoints::Pinned,
                &t,
                demo.positions(),
            )
            .unwrap();
        let p = enc.points();
        let n = p.ncols() - 1;
        let target = truth[m - 1] * exp(&Vector3::new(0.0, 0.3, 0.0));
        let old: Vec<Real> = (3..7).map(|i| p[(i, n)]).collect();
        let q = orientation.coordinates_of(&target, &old, 0).unwrap();
        let sink = [45.0, 2.0, -6.0, q[0], q[1], q[2], q[3]];
        let cloned =
            clone_pose(p, &sink, CloneMethod::Shape, Some(44.0), Some(&orientation)).unwrap();
        // The position rows: the shape clone of the position alone.
        let alone = clone_to_sink_in(
            &p.rows(0, 3).into_owned(),
            &sink[..3],
            CloneMethod::Shape,
            Some(44.0),
        )
        .unwrap();
        assert_eq!(cloned.points.rows(0, 3), alone.points.rows(0, 3));
        // The orientation rows: the ramp, ending exactly at the new orientation.
        for k in 0..=n {
            for i in 3..7 {
                let ramp = p[(i, k)] + (k as Real / n as Real) * (sink[i] - p[(i, n)]);
                assert!((cloned.points[(i, k)] - ramp).abs() < 1e-12);
            }
        }
        let end = orientation.rotation_at(cloned.points.column(n).as_slice());
        assert!(angle_between(&end, &target) < 1e-12);
        assert!(
            angle_between(
                &orientation.rotation_at(cloned.points.column(0).as_slice()),
                &truth[0]
            ) < 1e-12
        );
        // Selecting dims keeps the orientation where its dims stay together.
        let kept = demo.select_dims(&[0, 3, 4, 5, 6]).unwrap();
        assert_eq!(kept.orientation().map(|o| o.first_dim), Some(1));
        assert!(
            demo.select_dims(&[0, 1, 3, 4, 6])
                .unwrap()
                .orientation()
                .is_none()
        );
        // An orientation beyond the dims, or with a reference that is not a rotation: refused.
        let plain = demo.select_dims(&[0, 1, 2]).unwrap();
        assert!(plain.clone().with_orientation(orientation).is_err());
        let bad = Orientation {
            first_dim: 0,
            reference: Matrix3::identity() * 2.0,
            chart: Chart::Vector,
        };
        assert!(matches!(
            plain.with_orientation(bad),
            Err(CoreError::NotARotation { .. })
        ));
    }

    #[test]
    fn angular_velocity_and_acceleration_match_the_rotations_they_come_from() {
        // ω(t) passing near 0 (where the series take over) and past π, against central
        // differences of R(t) = R₀ exp(ω(t)).
        let reference = exp(&Vector3::new(0.2, -0.4, 0.9));
        let omega = |t: Real| {
            Vector3::new(
                0.3 * t - 0.03,
                1.1 * t * t - 0.004,
                2.0 * t + 0.01 * t.sin(),
            )
        };
        let omega_dot = |t: Real| Vector3::new(0.3, 2.2 * t, 2.0 + 0.01 * t.cos());
        let omega_ddot = |t: Real| Vector3::new(0.0, 2.2, -0.01 * t.sin());
        let rot = |t: Real| reference * exp(&omega(t));
        let velocity_of = |t: Real, h: Real| {
            let w = (rot(t + h) - rot(t - h)) / (2.0 * h) * rot(t).transpose();
            Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)])
        };
        for &t in &[0.0, 0.004, 0.01, 0.05, 0.3, 0.8, 1.7, 2.5] {
            let w = angular_velocity(&reference, &omega(t), &omega_dot(t));
            let fd = velocity_of(t, 1e-5);
            assert!(
                (w - fd).norm() < 1e-8 * (1.0 + w.norm()),
                "t = {t}: {w} vs {fd}"
            );
            let h = 1e-4;
            let dw = (angular_velocity(&reference, &omega(t + h), &omega_dot(t + h))
                - angular_velocity(&reference, &omega(t - h), &omega_dot(t - h)))
                / (2.0 * h);
            let alpha = angular_acceleration(&reference, &omega(t), &omega_dot(t), &omega_ddot(t));
            assert!(
                (alpha - dw).norm() < 1e-6 * (1.0 + alpha.norm()),
                "t = {t}: {alpha} vs {dw}"
            );
        }
        // At 0 the series' first terms; the series and the closed forms agree where they meet.
        assert_eq!(
            jacobian_coefficients(0.0),
            [0.5, 1.0 / 6.0, -1.0 / 12.0, -1.0 / 60.0]
        );
        let below = jacobian_coefficients(1.0 - 1e-12);
        let above = jacobian_coefficients(1.0 + 1e-12);
        for (x, y) in below.iter().zip(&above) {
            assert!((x - y).abs() < 1e-12, "{below:?} vs {above:?}");
        }
    }

    #[test]
    fn quaternion_angular_velocity_and_acceleration_match_their_rotations() {
        // Quaternion coordinates of varying length (as an encoding decodes them between its
        // samples), against central differences of R(t) = R₀ R(q(t)/|q(t)|).
        let reference = exp(&Vector3::new(-0.5, 0.1, 0.7));
        let q = |t: Real| [1.3 * t.cos(), 0.8 * t.sin(), 0.2 + 0.3 * t * t, -0.4 * t];
        let q_dot = |t: Real| [-1.3 * t.sin(), 0.8 * t.cos(), 0.6 * t, -0.4];
        let q_ddot = |t: Real| [-1.3 * t.cos(), -0.8 * t.sin(), 0.6, 0.0];
        let chart = Chart::Quaternion;
        let rot = |t: Real| reference * chart.rotation(&q(t));
        for &t in &[0.0, 0.3, 1.1, 2.0, 2.9] {
            let h = 1e-5;
            let w = chart.angular_velocity(&reference, &q(t), &q_dot(t));
            let fd = (rot(t + h) - rot(t - h)) / (2.0 * h) * rot(t).transpose();
            let fd = Vector3::new(fd[(2, 1)], fd[(0, 2)], fd[(1, 0)]);
            assert!(
                (w - fd).norm() < 1e-8 * (1.0 + w.norm()),
                "t = {t}: {w} vs {fd}"
            );
            let h = 1e-4;
            let dw = (chart.angular_velocity(&reference, &q(t + h), &q_dot(t + h))
                - chart.angular_velocity(&reference, &q(t - h), &q_dot(t - h)))
                / (2.0 * h);
            let alpha = chart.angular_acceleration(&reference, &q(t), &q_dot(t), &q_ddot(t));
            assert!(
                (alpha - dw).norm() < 1e-6 * (1.0 + alpha.norm()),
                "t = {t}: {alpha} vs {dw}"
            );
        }
        // A zero quaternion (no rotation to differentiate): zero, not NaN.
        let zero = chart.angular_acceleration(&reference, &[0.0; 4], &[1.0; 4], &[1.0; 4]);
        assert_eq!(zero, Vector3::zeros());
    }
}
