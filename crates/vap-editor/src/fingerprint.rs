//! Stable fingerprints: 64-bit FNV-1a over little-endian bytes.
//!
//! The autosave stores a demonstration's fingerprint beside the edits and restores the edits
//! only onto the demonstration it matches, so the value must not change between builds,
//! toolchains or platforms (std's `DefaultHasher` may). FNV-1a is fixed by its definition
//! (offset basis 0xcbf29ce484222325, prime 0x100000001b3); a test pins known values.

use crate::document::DemoData;

const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0000_0100_0000_01b3;

/// An FNV-1a hasher.
#[derive(Debug, Clone, Copy)]
pub struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Self(OFFSET)
    }
}

impl Fnv {
    /// Feeds bytes.
    pub fn bytes(&mut self, bytes: &[u8]) -> &mut Self {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(PRIME);
        }
        self
    }

    /// Feeds a count (as 8 little-endian bytes, whatever the platform's usize).
    pub fn count(&mut self, n: usize) -> &mut Self {
        self.bytes(&(n as u64).to_le_bytes())
    }

    /// Feeds a string: its length, then its UTF-8 bytes (so "ab","c" differs from "a","bc").
    pub fn str(&mut self, s: &str) -> &mut Self {
        self.count(s.len()).bytes(s.as_bytes())
    }

    /// Feeds an f64's bits.
    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.bytes(&v.to_bits().to_le_bytes())
    }

    /// The hash so far.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

/// A cheap fingerprint of a demonstration: its name, dims, sample count and about 256 of its
/// samples (the last one always), enough to tell files apart without hashing 380 000 JIGSAWS
/// values every frame.
pub fn demo_fingerprint(demo: &DemoData) -> u64 {
    let mut h = Fnv::default();
    h.str(&demo.name).count(demo.dims.len());
    for d in &demo.dims {
        h.str(d);
    }
    let m = demo.t.len();
    h.count(m);
    let stride = (m / 256).max(1);
    for j in (0..m).step_by(stride).chain(m.checked_sub(1)) {
        h.f64(demo.t[j]);
        for &v in &demo.positions[j] {
            h.f64(v);
        }
    }
    // An orientation changes what the samples mean; without one the value is as it always was.
    if let Some(o) = &demo.orientation {
        h.str("orientation");
        for d in &o.dims {
            h.str(d);
        }
        for &v in o.reference.iter().flatten() {
            h.f64(v);
        }
    }
    h.finish()
}

/// A fingerprint of a matrix's shape and values.
pub fn matrix_fingerprint(m: &nalgebra::DMatrix<f64>) -> u64 {
    let mut h = Fnv::default();
    h.count(m.nrows()).count(m.ncols());
    for &v in m {
        h.f64(v);
    }
    h.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_has_its_published_values() {
        // The FNV-1a 64 test vectors of the reference implementation.
        assert_eq!(Fnv::default().finish(), 0xcbf2_9ce4_8422_2325);
        assert_eq!(Fnv::default().bytes(b"a").finish(), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(
            Fnv::default().bytes(b"foobar").finish(),
            0x8594_4171_f739_67e8
        );
    }

    #[test]
    fn a_demonstration_fingerprint_is_pinned() {
        // Autosaves carry this value for this demonstration: if it changes, users' autosaved
        // edits are dropped on the next start.
        let demo = DemoData {
            name: "demo1".into(),
            dims: vec!["x".into(), "y".into()],
            t: vec![0.0, 0.5, 1.0],
            positions: vec![vec![0.0, 1.0], vec![0.5, 0.25], vec![1.0, -0.0]],
            orientation: None,
        };
        assert_eq!(demo_fingerprint(&demo), PINNED);
        let mut other = demo.clone();
        other.positions[2][1] = 0.0; // −0.0 and 0.0 differ in bits
        assert_ne!(demo_fingerprint(&other), PINNED);
    }

    const PINNED: u64 = 6_192_126_987_846_455_738;
}
