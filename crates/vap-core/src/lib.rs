//! # vap-core
//!
//! Virtual Attention Points (VAP) trajectory encoding: pure numerics, no UI, no I/O.
//!
//! A demonstration F (d × m) is encoded as n+1 points P = [σ, p₁ … pₙ₋₁, ζ] of a basis
//! A ((n+1) × m), F ≈ P·A. See `docs/method.md` for the method.

// Tests compare floats exactly on purpose (endpoint values, reproducibility).
#![cfg_attr(test, allow(clippy::float_cmp))]

pub mod attention;
mod band;
pub mod basis;
pub mod clone;
pub mod delta;
pub mod demo;
pub mod dmp;
pub mod embed;
pub mod encode;
mod error;
pub mod features;
pub mod geometry;
pub mod lbfgs;
pub mod linalg;
pub mod loops;
pub mod manipulability;
pub mod near;
pub mod optimize;
pub mod periodic;
pub mod promp;
pub mod rhythm;
pub mod rotation;
mod simd;
pub mod solver;
pub mod synth;
pub mod timing;

pub use basis::{Basis, BasisKind};
pub use demo::Demonstration;
pub use dmp::{Dmp, DmpFit, DmpParams};
pub use encode::{Encoder, Encoding, Endpoints, ErrorMeasures};
pub use error::{CoreError, Result};
pub use features::{FeatureOptions, FeatureVector};

/// The one floating-point type of the core.
pub type Real = f64;
