//! Autosave: the document kept in a key-value store (browser local storage, eframe's storage
//! natively) and restored on the next start.
//!
//! Two keys: the edits ([`AUTOSAVE_KEY`], small, written on every change) and the samples
//! ([`AUTOSAVE_DEMO_KEY`], packed, written only when the demonstration changes). The edits
//! carry the samples' [`demo_fingerprint`], a stable hash, and are restored only onto the
//! samples they belong to.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::document::{DemoData, Document};
use crate::fingerprint::demo_fingerprint;

/// Reading a key-value store of strings.
pub trait StoreRead {
    /// The value under `key`.
    fn get(&self, key: &str) -> Option<String>;
}

/// A key-value store of strings.
pub trait Store: StoreRead {
    /// Sets the value under `key`.
    fn set(&mut self, key: &str, value: String);
    /// Removes `key`.
    fn remove(&mut self, key: &str);
}

/// The fingerprint autosaves carried before [`demo_fingerprint`]: std's `DefaultHasher` over
/// the same fields. Accepted on load only, so those autosaves still restore with the toolchain
/// that wrote them; new autosaves carry the stable hash.
fn legacy_fingerprint(demo: &DemoData) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    demo.name.hash(&mut h);
    demo.dims.hash(&mut h);
    demo.t.len().hash(&mut h);
    let m = demo.t.len();
    let stride = (m / 256).max(1);
    for j in (0..m).step_by(stride).chain(m.checked_sub(1)) {
        demo.t[j].to_bits().hash(&mut h);
        for v in &demo.positions[j] {
            v.to_bits().hash(&mut h);
        }
    }
    h.finish()
}

/// The storage key of the autosaved document (everything but its samples: [`Autosave`]).
pub const AUTOSAVE_KEY: &str = "vap-studio-document";

/// The storage key of the autosaved demonstration (its samples), written only when it changes.
pub const AUTOSAVE_DEMO_KEY: &str = "vap-studio-demonstration";

/// Browsers keep about 5 million characters per site; a demonstration whose packed text is
/// larger than this is not autosaved (the user is told to export instead), so the edits' key
/// always fits. Packed (deflated JSON), 100 000 samples of 3 dims take about 2 million.
pub const MAX_AUTOSAVED_DEMO_CHARS: usize = 4_000_000;

/// The autosaved samples: base64 of the deflated JSON (numbers as text compress about 2.5×).
pub fn pack(json: &str) -> String {
    use base64::Engine as _;
    use std::io::Write as _;
    let mut z = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::fast());
    // Writing into a Vec cannot fail.
    let _ = z.write_all(json.as_bytes());
    let bytes = z.finish().unwrap_or_default();
    base64::engine::general_purpose::STANDARD_NO_PAD.encode(bytes)
}

/// [`pack`] undone; `None` for text that is not packed samples (at most 1 GiB inflated).
pub fn unpack(text: &str) -> Option<String> {
    use base64::Engine as _;
    use std::io::Read as _;
    let bytes = base64::engine::general_purpose::STANDARD_NO_PAD
        .decode(text)
        .ok()?;
    let mut json = String::new();
    flate2::read::DeflateDecoder::new(bytes.as_slice())
        .take(1 << 30)
        .read_to_string(&mut json)
        .ok()?;
    Some(json)
}

/// Most undo steps an autosave keeps.
pub const AUTOSAVED_UNDO_STEPS: usize = 30;

/// What [`AUTOSAVE_KEY`] holds: the document with its samples left out, and a fingerprint of
/// the samples stored under [`AUTOSAVE_DEMO_KEY`]. A drag frame then writes a few hundred
/// bytes, not the whole recording (100 000 samples are ~4 MB of JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Autosave {
    /// [`demo_fingerprint`] of the demonstration.
    pub demo: u64,
    /// The document; its `demo` is empty.
    pub doc: Document,
    /// The last undo steps on the same samples (oldest first; their `demo` empty too). Steps
    /// on other samples — before a file was opened — are not kept: their samples are not
    /// stored.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub undo: Vec<Document>,
}

/// A document restored from autosave, with the undo steps kept for it.
#[derive(Debug, Clone, PartialEq)]
pub struct Restored {
    /// The document.
    pub doc: Document,
    /// Its undo steps, oldest first, sharing its samples.
    pub undo: Vec<Document>,
}

impl Autosave {
    /// Writes `doc`; the samples only if they are not `saved_demo` (the ones written last).
    /// Returns the samples now stored, or an error message when they are too large to keep.
    pub fn store(
        storage: &mut dyn Store,
        doc: &Document,
        saved_demo: Option<&Arc<DemoData>>,
    ) -> Result<Arc<DemoData>, String> {
        Self::store_with_history(storage, doc, &[], saved_demo)
    }

    /// [`Self::store`] with the undo steps `undo` (oldest first): the last
    /// [`AUTOSAVED_UNDO_STEPS`] of those on the same samples as `doc` are kept.
    pub fn store_with_history(
        storage: &mut dyn Store,
        doc: &Document,
        undo: &[Document],
        saved_demo: Option<&Arc<DemoData>>,
    ) -> Result<Arc<DemoData>, String> {
        if !saved_demo.is_some_and(|d| Arc::ptr_eq(d, &doc.demo)) {
            let json = serde_json::to_string(&*doc.demo).map_err(|e| e.to_string())?;
            let text = pack(&json);
            if text.len() > MAX_AUTOSAVED_DEMO_CHARS {
                storage.remove(AUTOSAVE_DEMO_KEY);
                storage.remove(AUTOSAVE_KEY);
                return Err(format!(
                    "This demonstration ({} samples, {:.1} MB packed) is too large for the \
                     browser's autosave: export the document (Export JSON) to keep your edits.",
                    doc.demo.t.len(),
                    text.len() as f64 / 1e6
                ));
            }
            storage.set(AUTOSAVE_DEMO_KEY, text);
        }
        let empty = Arc::new(DemoData {
            name: String::new(),
            dims: Vec::new(),
            t: Vec::new(),
            positions: Vec::new(),
            orientation: None,
        });
        let without_samples = |d: &Document| Document {
            demo: empty.clone(),
            ..d.clone()
        };
        // The most recent steps on these samples; the walk stops at the first on other samples
        // (undoing past it would need them).
        let mut kept: Vec<Document> = undo
            .iter()
            .rev()
            .take_while(|d| Arc::ptr_eq(&d.demo, &doc.demo))
            .take(AUTOSAVED_UNDO_STEPS)
            .map(without_samples)
            .collect();
        kept.reverse();
        let edits = Self {
            demo: demo_fingerprint(&doc.demo),
            doc: without_samples(doc),
            undo: kept,
        };
        store_json(storage, AUTOSAVE_KEY, &edits);
        Ok(doc.demo.clone())
    }

    /// The autosaved document with its undo steps, if both parts are there and belong together.
    pub fn load_with_history(storage: &dyn StoreRead) -> Option<Restored> {
        let edits = load_json::<Self>(storage, AUTOSAVE_KEY)?;
        let demo: DemoData = storage
            .get(AUTOSAVE_DEMO_KEY)
            .and_then(|packed| unpack(&packed))
            .and_then(|json| serde_json::from_str(&json).ok())?;
        if demo_fingerprint(&demo) != edits.demo && legacy_fingerprint(&demo) != edits.demo {
            log::warn!("the autosaved edits belong to another demonstration; starting afresh");
            return None;
        }
        let demo = Arc::new(demo);
        let with_samples = |d: Document| Document {
            demo: demo.clone(),
            ..d
        };
        Some(Restored {
            undo: edits.undo.into_iter().map(with_samples).collect(),
            doc: with_samples(edits.doc),
        })
    }

    /// The autosaved document, if both parts are there and belong together.
    pub fn load(storage: &dyn StoreRead) -> Option<Document> {
        Self::load_with_history(storage).map(|r| r.doc)
    }
}

/// Stores `value` as JSON (exact for every f64: serde_json's float_roundtrip). JSON rather
/// than eframe's RON helpers: the web build then needs no RON code (about 460 KB of wasm).
pub fn store_json<T: Serialize>(storage: &mut dyn Store, key: &str, value: &T) {
    match serde_json::to_string(value) {
        Ok(text) => storage.set(key, text),
        Err(e) => log::warn!("could not autosave {key}: {e}"),
    }
}

/// The value stored under `key` by [`store_json`], if it is there and reads.
pub fn load_json<T: serde::de::DeserializeOwned>(storage: &dyn StoreRead, key: &str) -> Option<T> {
    let text = storage.get(key)?;
    serde_json::from_str(&text)
        .map_err(|e| log::warn!("the autosaved {key} does not read ({e}); starting afresh"))
        .ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    #[derive(Default)]
    struct Map(HashMap<String, String>);

    impl StoreRead for Map {
        fn get(&self, key: &str) -> Option<String> {
            self.0.get(key).cloned()
        }
    }

    impl Store for Map {
        fn set(&mut self, key: &str, value: String) {
            self.0.insert(key.to_owned(), value);
        }
        fn remove(&mut self, key: &str) {
            self.0.remove(key);
        }
    }

    fn doc() -> Document {
        Document::new(crate::gallery::demo("passage").unwrap())
    }

    #[test]
    fn a_document_round_trips_and_carries_the_stable_fingerprint() {
        let mut store = Map::default();
        let doc = doc();
        Autosave::store(&mut store, &doc, None).unwrap();
        assert_eq!(Autosave::load(&store).as_ref(), Some(&doc));
        let edits: Autosave = load_json(&store, AUTOSAVE_KEY).unwrap();
        assert_eq!(edits.demo, demo_fingerprint(&doc.demo));
    }

    #[test]
    fn autosaves_with_the_std_hasher_fingerprint_still_restore() {
        let mut store = Map::default();
        let doc = doc();
        Autosave::store(&mut store, &doc, None).unwrap();
        let mut edits: Autosave = load_json(&store, AUTOSAVE_KEY).unwrap();
        edits.demo = legacy_fingerprint(&doc.demo);
        store_json(&mut store, AUTOSAVE_KEY, &edits);
        assert_eq!(Autosave::load(&store).as_ref(), Some(&doc));
        // Any other value is another demonstration's edits.
        edits.demo ^= 1;
        store_json(&mut store, AUTOSAVE_KEY, &edits);
        assert_eq!(Autosave::load(&store), None);
    }
}
