//! Demonstrations: timestamps and positions (docs/method.md §1).

use nalgebra::DMatrix;

use crate::rotation::Orientation;
use crate::{CoreError, Real, Result};

/// One demonstration: m strictly increasing timestamps and a d × m matrix of positions
/// (column j is sample j).
///
/// Construct with [`Demonstration::new`], which checks every invariant the numerics rely on,
/// so every other function can take a `&Demonstration` without re-checking.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration {
    name: String,
    dims: Vec<String>,
    times_secs: Vec<Real>,
    positions: DMatrix<Real>,
    /// The dims that are an orientation track (chart coordinates), where the data has one.
    orientation: Option<Orientation>,
}

impl Demonstration {
    /// A checked demonstration.
    ///
    /// `positions` is d × m; `times_secs` has m strictly increasing finite values; `dims` has d
    /// names. Needs m ≥ 2 and d ≥ 1; every position must be finite.
    pub fn new(
        name: impl Into<String>,
        dims: Vec<String>,
        times_secs: Vec<Real>,
        positions: DMatrix<Real>,
    ) -> Result<Self> {
        let (d, m) = positions.shape();
        if m < 2 || d == 0 {
            return Err(CoreError::EmptyDemonstration {
                samples: m,
                dims: d,
            });
        }
        if times_secs.len() != m {
            return Err(CoreError::SizeMismatch {
                what: "timestamps vs samples",
                expected: m,
                got: times_secs.len(),
            });
        }
        if dims.len() != d {
            return Err(CoreError::SizeMismatch {
                what: "dimension names vs dimensions",
                expected: d,
                got: dims.len(),
            });
        }
        check_times(&times_secs)?;
        for (j, col) in positions.column_iter().enumerate() {
            if let Some(&v) = col.iter().find(|v| !v.is_finite()) {
                return Err(CoreError::NonFinite {
                    what: "position",
                    index: j,
                    value: v,
                });
            }
        }
        Ok(Self {
            name: name.into(),
            dims,
            times_secs,
            positions,
            orientation: None,
        })
    }

    /// The same demonstration with some of its dims marked as an orientation track (checked:
    /// the dims exist and the reference is a rotation).
    pub fn with_orientation(mut self, orientation: Orientation) -> Result<Self> {
        orientation.check(self.dim_count())?;
        self.orientation = Some(orientation);
        Ok(self)
    }

    /// The orientation track among the dims, if any.
    pub fn orientation(&self) -> Option<&Orientation> {
        self.orientation.as_ref()
    }

    /// A demonstration sampled uniformly at `rate_hz`, starting at t = 0.
    pub fn uniform(
        name: impl Into<String>,
        dims: Vec<String>,
        rate_hz: Real,
        positions: DMatrix<Real>,
    ) -> Result<Self> {
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(CoreError::NonFinite {
                what: "sample rate",
                index: 0,
                value: rate_hz,
            });
        }
        let m = positions.ncols();
        let times = (0..m).map(|j| j as Real / rate_hz).collect();
        Self::new(name, dims, times, positions)
    }

    /// The demonstration's name (e.g. the file and demo index it came from).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Rename the demonstration.
    pub fn set_name(&mut self, name: impl Into<String>) {
        self.name = name.into();
    }

    /// Names of the d dimensions.
    pub fn dims(&self) -> &[String] {
        &self.dims
    }

    /// The m timestamps in seconds, strictly increasing.
    pub fn times_secs(&self) -> &[Real] {
        &self.times_secs
    }

    /// Positions, d × m.
    pub fn positions(&self) -> &DMatrix<Real> {
        &self.positions
    }

    /// Number of dimensions d.
    pub fn dim_count(&self) -> usize {
        self.positions.nrows()
    }

    /// Number of samples m.
    pub fn sample_count(&self) -> usize {
        self.positions.ncols()
    }

    /// τ_m − τ₁ in seconds (> 0 by construction).
    pub fn duration_secs(&self) -> Real {
        self.times_secs[self.times_secs.len() - 1] - self.times_secs[0]
    }

    /// Normalised time t_j = (τ_j − τ₁)/(τ_m − τ₁) ∈ [0, 1]; exactly 0 and 1 at the ends.
    pub fn t_norm(&self) -> Vec<Real> {
        normalise_times(&self.times_secs)
    }

    /// The same demonstration restricted to the given dimensions (indices into `dims`).
    pub fn select_dims(&self, indices: &[usize]) -> Result<Self> {
        let d = self.dim_count();
        if let Some(&bad) = indices.iter().find(|&&i| i >= d) {
            return Err(CoreError::SizeMismatch {
                what: "dimension index out of range (dimension count)",
                expected: d,
                got: bad,
            });
        }
        let positions = self.positions.select_rows(indices);
        let dims = indices.iter().map(|&i| self.dims[i].clone()).collect();
        let selected = Self::new(self.name.clone(), dims, self.times_secs.clone(), positions)?;
        // The orientation stays where its dims stay together and in order.
        let kept = self.orientation.and_then(|o| {
            let at = indices
                .windows(o.dims().len())
                .position(|w| w.iter().copied().eq(o.dims()))?;
            Some(Orientation { first_dim: at, ..o })
        });
        match kept {
            Some(o) => selected.with_orientation(o),
            None => Ok(selected),
        }
    }
}

/// Normalised time of strictly increasing timestamps: exactly 0 first and 1 last.
pub fn normalise_times(times: &[Real]) -> Vec<Real> {
    let Some((&first, &last)) = times.first().zip(times.last()) else {
        return Vec::new();
    };
    let span = last - first;
    let m = times.len();
    times
        .iter()
        .enumerate()
        .map(|(j, &tau)| {
            if j == 0 {
                0.0
            } else if j + 1 == m {
                1.0
            } else {
                ((tau - first) / span).clamp(0.0, 1.0)
            }
        })
        .collect()
}

/// Uniform normalised grid of m points on [0, 1] (exact endpoints).
pub fn uniform_grid(m: usize) -> Vec<Real> {
    match m {
        0 => Vec::new(),
        1 => vec![0.0],
        _ => (0..m).map(|j| j as Real / (m - 1) as Real).collect(),
    }
}

/// Checks that timestamps are finite and strictly increasing.
pub fn check_times(times: &[Real]) -> Result<()> {
    for (j, &t) in times.iter().enumerate() {
        if !t.is_finite() {
            return Err(CoreError::NonFinite {
                what: "time",
                index: j,
                value: t,
            });
        }
        if j > 0 && t <= times[j - 1] {
            return Err(CoreError::TimeNotIncreasing {
                index: j,
                previous: times[j - 1],
                value: t,
            });
        }
    }
    // Normalised time divides by the span: it must be a finite number.
    if let (Some(&first), Some(&last)) = (times.first(), times.last())
        && !(last - first).is_finite()
    {
        return Err(CoreError::TimeSpanTooLarge { first, last });
    }
    Ok(())
}
