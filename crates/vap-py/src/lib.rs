//! # vap-py
//!
//! The Python package `vap` over vap-core and vap-io: `vap.encode`, `Encoding.decode`,
//! `Encoding.rotations`, `vap.encode_periodic`, `vap.load`, `vap.clone`, `vap.manipulability`,
//! `vap.dmp`, `vap.features`, `vap.optimize`, VAP documents.
//!
//! Two layers:
//!
//! - the Rust layer (this crate without features): options checked with the command line's
//!   messages ([`options`]), encoding, decoding and cloning dispatched to vap-core as `vap`
//!   does it ([`fit`]), periodic encodings as `vap encode --periodic` ([`periodic`]), features
//!   and embeddings as `vap features` ([`features`]), a set's optimum as `vap optimize`
//!   ([`set`]), reading files ([`load`]), one error type ([`error`]). `cargo test` runs it
//!   with no Python around.
//! - the bindings (feature `python`, which maturin turns on): PyO3 classes and functions that
//!   convert numpy arrays in and out, release the GIL around the numerics and raise
//!   `ValueError` with [`error::ApiError::one_line`].
//!
//! Build and install: `pip install ./crates/vap-py` (maturin is the PEP 517 backend; one abi3
//! wheel for CPython ≥ 3.9).

pub mod error;
pub mod features;
pub mod fit;
pub mod load;
pub mod options;
pub mod periodic;
pub mod set;

#[cfg(feature = "python")]
mod python;

pub use error::{ApiError, Result};
