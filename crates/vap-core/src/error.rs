//! The one error type of the core.

use crate::Real;

/// Everything that can go wrong in the numerical core.
///
/// Messages say what is wrong, then the offending value last.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CoreError {
    /// A 3 × 3 matrix given as an orientation is not a rotation (within the tolerance).
    #[error(
        "sample {index} is not a rotation: its columns are {distance:.3e} from orthonormal \
         (at most {tolerance:e}){reflection}"
    )]
    NotARotation {
        index: usize,
        distance: Real,
        tolerance: Real,
        /// `", and it is a reflection (determinant −1)"` where it is one, else empty.
        reflection: &'static str,
    },
    /// The basis order must be at least 1.
    #[error("basis order must be at least 1, got {0}")]
    OrderTooSmall(usize),
    /// The basis order is beyond what the core evaluates stably.
    #[error("basis order must be at most {max}, got {order}")]
    OrderTooLarge { order: usize, max: usize },
    /// Fewer samples than basis functions: the fit is underdetermined.
    #[error("order {order} needs at least {needed} samples (order + 1), got {samples}")]
    TooFewSamples {
        order: usize,
        needed: usize,
        samples: usize,
    },
    /// δ must be a positive finite number.
    #[error("delta must be positive and finite, got {0}")]
    InvalidDelta(Real),
    /// A value that must be finite was NaN or infinite.
    #[error("{what} must be finite: sample {index} is {value}")]
    NonFinite {
        what: &'static str,
        index: usize,
        value: Real,
    },
    /// Timestamps must strictly increase.
    #[error("time must strictly increase: sample {index} has t = {value} after {previous}")]
    TimeNotIncreasing {
        index: usize,
        previous: Real,
        value: Real,
    },
    /// The first and last timestamps are so far apart that their difference overflows f64.
    #[error(
        "the time span from {first:e} to {last:e} s is too large (its length overflows f64): rescale the time"
    )]
    TimeSpanTooLarge { first: Real, last: Real },
    /// Time steps so short (subnormal seconds) that derivatives by them overflow f64.
    #[error(
        "time steps are too short (velocities overflow f64): rescale the time, e.g. to seconds"
    )]
    TimeStepsTooShort,
    /// Normalised time must lie in [0, 1].
    #[error("normalised time must lie in [0, 1]: sample {index} is {value}")]
    TimeOutOfRange { index: usize, value: Real },
    /// A demonstration needs at least two samples and one dimension.
    #[error(
        "a demonstration needs at least 2 samples and 1 dimension, got {samples} samples × {dims} dims"
    )]
    EmptyDemonstration { samples: usize, dims: usize },
    /// Two inputs that must agree in size do not.
    #[error("size mismatch: {what}: expected {expected}, got {got}")]
    SizeMismatch {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// Curvature needs at least two dimensions.
    #[error("curvature needs at least 2 dimensions, got {0}")]
    CurvatureNeedsTwoDims(usize),
    /// A setting (a length, a count, a perplexity) is outside what the method accepts.
    #[error("{what}, got {value}")]
    InvalidOption { what: &'static str, value: Real },
    /// Feature vectors of one set name their columns differently (e.g. other dim names).
    #[error(
        "feature columns differ: row {row} has {got:?} where the first row has {expected:?} (column {column})"
    )]
    FeatureColumnsDiffer {
        row: usize,
        column: usize,
        expected: String,
        got: String,
    },
    /// The mean of a set, encoded at the chosen order, comes to rest and turns: its curvature
    /// is infinite, so the curvature term of the set objective cannot be evaluated.
    #[error(
        "the mean of the set stops and turns (zero speed, non-zero acceleration), so its curvature is infinite: leave the slowest samples out of max κ (a minimum speed), give curvature no weight (α = 0), or choose another order"
    )]
    MeanStopsAndTurns,
    /// A factorisation or solver failed (e.g. an exactly singular basis).
    #[error("numerical failure: {0}")]
    Numerical(&'static str),
    /// A parameter (a weight, a tolerance) out of its range.
    #[error("{what} must be {rule}, got {value}")]
    InvalidParameter {
        what: &'static str,
        rule: &'static str,
        value: Real,
    },
    /// The number of DMP weights K is outside 1 to `max`.
    #[error("DMP weights must be from 1 to {max}, got {weights}")]
    DmpWeightsOutOfRange { weights: usize, max: usize },
    /// Fewer samples than DMP weights: the fit of the weights is underdetermined.
    #[error("{weights} DMP weights need at least {weights} samples, got {samples}")]
    DmpTooFewSamples { weights: usize, samples: usize },
    /// A DMP gain or setting outside its range.
    #[error("DMP parameter {name} must be {allowed}, got {value}")]
    InvalidDmpParameter {
        name: &'static str,
        allowed: &'static str,
        value: Real,
    },
}

/// `Result` with [`CoreError`].
pub type Result<T, E = CoreError> = std::result::Result<T, E>;
