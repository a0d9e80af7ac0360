//! # vap-editor — VAP Studio's editor model, with no UI
//!
//! Everything the editor knows and does, apart from drawing it: the views (vap-app, on egui)
//! read this model and hand it commands. No UI, windowing or browser crate is a dependency
//! (scripts/check.sh enforces it), so all of it is tested without a window.
//!
//! - [`document`]: the serde [`document::Document`] (what autosave stores and undo snapshots)
//!   and the [`document::Command`]s that change it;
//! - [`editor`]: the [`Editor`] — document, fit and undo history, changed only by
//!   [`Editor::apply`];
//! - [`derived`]: the encoding and curves computed from it by vap-core, cached;
//! - [`gallery`]: the bundled examples and what to try with each;
//! - [`limits`]: what the editor opens (less than the readers: what it holds live and exports);
//! - [`share`]: the document in a link (`#v1.…`, see `vap_io::share`);
//! - [`export`]: the VAP document, both ways;
//! - [`fingerprint`]: stable hashes (the autosave's key);
//! - [`autosave`]: the document in a key-value store, restored on the next start;
//! - [`set`]: a set of demonstrations, cloned to a common source and sink and optimised
//!   together; [`run`]: that optimisation a time slice at a time.

pub mod autosave;
pub mod derived;
pub mod document;
pub mod editor;
pub mod export;
pub mod fingerprint;
pub mod gallery;
pub mod limits;
pub mod run;
pub mod set;
pub mod share;

pub use derived::{Derived, set_clock};
pub use document::{Command, Document};
pub use editor::{Editor, EditorError};
