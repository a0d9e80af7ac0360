//! Share links: an editor document in a URL fragment, `#v1.<base64url(deflate(payload))>`.
//!
//! A link carries what the editor needs to show exactly the same view: the demonstration (by
//! the name of a bundled example, or its samples, with its orientation for a pose), the basis
//! (open or periodic), n, δ (exact f64), the endpoint rule, the fit and its reach, the
//! attention timing, the periodic cycle, the two shown dims, the edited points (exact f64) and
//! the clone. Nothing else travels: the decoded curve (and a warp's two numbers, fitted again
//! from the samples) is recomputed.
//!
//! **Layout, version 1.** The fragment is `v1.` followed by unpadded base64url (RFC 4648 §5) of
//! the raw-deflate (RFC 1951) compression of this payload; integers are LEB128 varints
//! (`uv`), zig-zag for signed values (`sv`), floats 8 bytes little-endian (`f64`), strings a
//! `uv` byte length and UTF-8:
//!
//! ```text
//! u8   flags        bit 0 δ automatic, bit 1 paper endpoints, bit 2 points follow, bit 3 clone follows,
//!                   bit 4 the near fit (else the free fit), bit 5 the reach follows (else the default),
//!                   bit 6 warped attention timing (else uniform), bit 7 a second flags byte follows
//! -- flags bit 7: u8 flags2   bit 0 a periodic cycle follows, bit 1 an orientation follows
//! u8   basis        0 N-Bernstein, 1 Bernstein, 2 periodic (a closed polygon of n + 1 points)
//! uv   order n
//! f64  δ
//! uv   view x dim, uv view y dim
//! u8   source       0 a bundled example, 1 samples
//! str  name         the example's name, or the demonstration's display name
//! -- source 0: uv d (the example's dims, checked by the receiver)
//! -- source 1:
//! uv   d, then d × str dim names
//! uv   m (samples)
//! chan t, then d × chan (one per dim, over all samples)
//! -- flags bit 2: (n + 1) · d × f64 points, source first, each point's d values together
//! -- flags bit 3: u8 method (0 cosine, 1 ramp, 2 shape), d × f64 original sink, f64 loss
//! -- flags bit 5: f64 the near fit's reach r
//! -- flags2 bit 0: f64 the cycle in seconds (absent: the whole recording is one cycle)
//! -- flags2 bit 1: uv first orientation dim, u8 chart (0 quaternion, 1 rotation vector),
//!                  9 × f64 the reference rotation, row by row
//! ```
//!
//! Links without bit 7 (every link written before it existed) read as they always did.
//!
//! A channel (`chan`) is m values, stored in one of two ways, whichever the encoder finds exact:
//!
//! - tag 0: m × f64, the values' bits as they are;
//! - tag 1, *decimal*: `sv` exponent p, `u8` difference order r ∈ {0, 1, 2}, then m `sv`
//!   integers, the r-th differences of the k_j with value_j = k_j / 10^p (p ≥ 0) or
//!   k_j · 10^−p (p < 0), computed exactly this way on both ends, so the value round-trips bit
//!   for bit. The encoder uses it only when every value of the channel comes back bit for bit.
//!
//! The editor's draw mode records on such a grid (whole milliseconds, positions rounded to a
//! decimal step), so a drawn demonstration round-trips exactly and compresses to about one byte
//! per number. Samples of loaded files with few decimals take the same path; any other values
//! travel as raw f64.
//!
//! **Limits.** [`encode`] refuses a link longer than [`MAX_LINK_CHARS`] with
//! [`IoError::TooLarge`] (the caller says so and suggests a file instead). [`decode`] never
//! panics on any input: the fragment is bounded by [`MAX_FRAGMENT_CHARS`] before base64
//! decoding, the inflated payload by [`MAX_INFLATED_BYTES`] (inflation stops one byte past it),
//! and every count is checked against the bytes left before anything is allocated.
//!
//! **Versions.** Only `v1.` exists. A link with a higher version is refused with
//! [`IoError::FutureVersion`] ("update VAP Studio"); later versions must keep reading `v1.`.

use std::io::{Read, Write};

use base64::Engine;
use base64::engine::general_purpose::URL_SAFE_NO_PAD;
use vap_core::Endpoints;
use vap_core::clone::CloneMethod;
use vap_core::near::{DEFAULT_REACH, Fit};
use vap_core::rotation::{Chart, Orientation};

use crate::error::{IoError, Result, too_large};

/// The source name in messages about links.
const SOURCE: &str = "share link";

/// The version this build writes, and the newest it reads.
pub const LINK_VERSION: u32 = 1;

/// The prefix of a version-1 fragment (after the `#`).
pub const PREFIX_V1: &str = "v1.";

/// Longest fragment [`encode`] writes, in characters (= bytes: base64url is ASCII), `v1.`
/// included. Every browser takes far longer URLs; this keeps links pasteable into mail and
/// chat. A demonstration drawn for 20 s at 60 Hz fits in about a third of it.
pub const MAX_LINK_CHARS: usize = 8 * 1024;

/// Longest fragment [`decode`] reads at all (a link from a later build with a higher
/// [`MAX_LINK_CHARS`] still opens).
pub const MAX_FRAGMENT_CHARS: usize = 64 * 1024;

/// Most bytes inflated from a link's payload.
pub const MAX_INFLATED_BYTES: usize = 4 * 1024 * 1024;

/// Most samples in a shared demonstration.
pub const MAX_SAMPLES: usize = 100_000;

/// Most dims of a shared demonstration.
pub const MAX_DIMS: usize = 64;

/// Highest order n in a link.
pub const MAX_ORDER: usize = 1000;

/// Longest name (demonstration or dim) in a link, in bytes.
pub const MAX_NAME_BYTES: usize = 1024;

/// Largest |k| of a decimal channel: every integer up to it is an exact f64.
const MAX_DECIMAL_INT: f64 = 9_007_199_254_740_992.0; // 2^53

/// Decimal exponents the encoder tries, smallest (coarsest grid) first.
const MIN_EXPONENT: i32 = -8;
const MAX_EXPONENT: i32 = 15;

/// 10^0 … 10^22, each exact in f64.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The basis families a link can name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SharedBasis {
    /// The paper's N-Bernstein basis (δ applies).
    NBernstein,
    /// Plain Bernstein.
    Bernstein,
    /// The periodic basis: a closed polygon (δ applies).
    Periodic,
}

/// Where the demonstration of a shared document comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum SharedSource {
    /// A bundled example, by name (e.g. `"sharp-turn"`); the receiver has the same samples.
    Example {
        /// The example's name.
        name: String,
        /// Its dims d, as the sender had it (the receiver checks its copy).
        dim_count: usize,
    },
    /// The samples themselves.
    Samples {
        /// Display name.
        name: String,
        /// Dim names (d of them).
        dims: Vec<String>,
        /// Times in seconds (m of them).
        t: Vec<f64>,
        /// m positions of d values each.
        positions: Vec<Vec<f64>>,
    },
}

/// A clone, as shared.
#[derive(Debug, Clone, PartialEq)]
pub struct SharedClone {
    /// How it was cloned.
    pub method: CloneMethod,
    /// The fitted sink before it was moved (d values).
    pub original_sink: Vec<f64>,
    /// Σ cosine loss.
    pub loss: f64,
}

/// Everything a link carries: the editor's document in a compact form.
#[derive(Debug, Clone, PartialEq)]
pub struct SharedDocument {
    /// The demonstration.
    pub source: SharedSource,
    /// Basis family.
    pub basis: SharedBasis,
    /// Order n.
    pub order: usize,
    /// δ (kept even for Bernstein, so switching back restores it).
    pub delta: f64,
    /// Whether δ follows the automatic search.
    pub delta_auto: bool,
    /// Endpoint rule.
    pub endpoints: Endpoints,
    /// Near or free fit (links without the flag are free fits).
    pub fit: Fit,
    /// The near fit's reach r (kept for the free fit too, so switching back restores it).
    pub reach: f64,
    /// The dims the canvas shows (x, y).
    pub view_dims: [usize; 2],
    /// Edited points (n + 1 of d values), `None` while they are the fitted ones.
    pub points: Option<Vec<Vec<f64>>>,
    /// Set for clones.
    pub clone: Option<SharedClone>,
    /// Warped attention timing (else uniform); the warp is fitted again on opening.
    pub warped: bool,
    /// The periodic basis's cycle in seconds; `None`: the whole recording.
    pub period: Option<f64>,
    /// Which dims are an orientation (a pose's), of samples sent by value.
    pub orientation: Option<Orientation>,
}

impl SharedDocument {
    /// d.
    pub fn dim_count(&self) -> usize {
        match &self.source {
            SharedSource::Samples { dims, .. } => dims.len(),
            SharedSource::Example { dim_count, .. } => *dim_count,
        }
    }
}

const FLAG_DELTA_AUTO: u8 = 1;
const FLAG_PAPER: u8 = 2;
const FLAG_POINTS: u8 = 4;
const FLAG_CLONE: u8 = 8;
const FLAG_NEAR: u8 = 16;
const FLAG_REACH: u8 = 32;
const FLAG_WARPED: u8 = 64;
const FLAG_MORE: u8 = 128;
const FLAG2_PERIOD: u8 = 1;
const FLAG2_ORIENTATION: u8 = 2;
const FLAGS2_KNOWN: u8 = FLAG2_PERIOD | FLAG2_ORIENTATION;

/// The fragment (without `#`) for `doc`: `v1.` and the payload.
///
/// Fails with [`IoError::TooLarge`] (`got` = the length it would have) when the link would be
/// longer than [`MAX_LINK_CHARS`], and with [`IoError::InvalidDocument`] for a document that
/// does not fit together (sizes, non-finite values) or that [`decode`] would refuse.
pub fn encode(doc: &SharedDocument) -> Result<String> {
    let payload = payload(doc)?;
    let mut deflater = flate2::write::DeflateEncoder::new(
        Vec::with_capacity(payload.len() / 2),
        flate2::Compression::best(),
    );
    let compressed = deflater
        .write_all(&payload)
        .and_then(|()| deflater.finish())
        .map_err(|e| invalid(format!("compression failed: {e}")))?;
    let fragment = format!("{PREFIX_V1}{}", URL_SAFE_NO_PAD.encode(compressed));
    if fragment.len() > MAX_LINK_CHARS {
        return Err(too_large(
            SOURCE,
            "link characters",
            MAX_LINK_CHARS,
            Some(fragment.len()),
        ));
    }
    Ok(fragment)
}

/// The shared document in a link: a whole URL, a fragment with or without `#`, surrounding
/// whitespace allowed. Never panics; every failure is one [`IoError`] naming "share link".
pub fn decode(link: &str) -> Result<SharedDocument> {
    let link = link.trim();
    let fragment = link.rsplit_once('#').map_or(link, |(_, f)| f);
    if fragment.len() > MAX_FRAGMENT_CHARS {
        return Err(too_large(
            SOURCE,
            "link characters",
            MAX_FRAGMENT_CHARS,
            Some(fragment.len()),
        ));
    }
    let Some(body) = fragment.strip_prefix(PREFIX_V1) else {
        return Err(version_error(fragment));
    };
    let compressed = URL_SAFE_NO_PAD
        .decode(body)
        .map_err(|e| bad(format!("not base64url: {e}")))?;
    let mut payload = Vec::new();
    let mut inflater = flate2::read::DeflateDecoder::new(compressed.as_slice())
        .take(MAX_INFLATED_BYTES as u64 + 1);
    inflater
        .read_to_end(&mut payload)
        .map_err(|e| bad(format!("the compressed data is corrupt: {e}")))?;
    if payload.len() > MAX_INFLATED_BYTES {
        return Err(too_large(
            SOURCE,
            "inflated bytes",
            MAX_INFLATED_BYTES,
            None,
        ));
    }
    parse(&payload)
}

/// What is wrong with a fragment that is not `v1.…`.
fn version_error(fragment: &str) -> IoError {
    let version = fragment
        .strip_prefix('v')
        .and_then(|rest| rest.split_once('.'))
        .and_then(|(digits, _)| digits.parse::<u64>().ok());
    match version {
        Some(v) if v > u64::from(LINK_VERSION) => IoError::FutureVersion {
            source_name: SOURCE.into(),
            version: v,
            supported: LINK_VERSION,
        },
        _ => bad(format!(
            "it should start with #{PREFIX_V1}, got {:?}",
            crate::error::snippet(fragment)
        )),
    }
}

fn bad(problem: String) -> IoError {
    IoError::BadLink {
        source_name: SOURCE.into(),
        problem,
    }
}

fn invalid(problem: String) -> IoError {
    IoError::InvalidDocument {
        source_name: SOURCE.into(),
        problem,
    }
}

// ----- writing -----

fn payload(doc: &SharedDocument) -> Result<Vec<u8>> {
    check(doc)?;
    let mut out = Vec::new();
    let mut flags = 0;
    if doc.delta_auto {
        flags |= FLAG_DELTA_AUTO;
    }
    if doc.endpoints == Endpoints::Paper {
        flags |= FLAG_PAPER;
    }
    if doc.points.is_some() {
        flags |= FLAG_POINTS;
    }
    if doc.clone.is_some() {
        flags |= FLAG_CLONE;
    }
    if doc.fit == Fit::Near {
        flags |= FLAG_NEAR;
    }
    let reach_follows = doc.reach.to_bits() != DEFAULT_REACH.to_bits();
    if reach_follows {
        flags |= FLAG_REACH;
    }
    if doc.warped {
        flags |= FLAG_WARPED;
    }
    let mut flags2 = 0;
    if doc.period.is_some() {
        flags2 |= FLAG2_PERIOD;
    }
    if doc.orientation.is_some() {
        flags2 |= FLAG2_ORIENTATION;
    }
    if flags2 != 0 {
        flags |= FLAG_MORE;
    }
    out.push(flags);
    if flags2 != 0 {
        out.push(flags2);
    }
    out.push(match doc.basis {
        SharedBasis::NBernstein => 0,
        SharedBasis::Bernstein => 1,
        SharedBasis::Periodic => 2,
    });
    put_uv(&mut out, doc.order as u64);
    put_f64(&mut out, doc.delta);
    put_uv(&mut out, doc.view_dims[0] as u64);
    put_uv(&mut out, doc.view_dims[1] as u64);
    match &doc.source {
        SharedSource::Example { name, dim_count } => {
            out.push(0);
            put_str(&mut out, name);
            put_uv(&mut out, *dim_count as u64);
        }
        SharedSource::Samples {
            name,
            dims,
            t,
            positions,
        } => {
            out.push(1);
            put_str(&mut out, name);
            put_uv(&mut out, dims.len() as u64);
            for dim in dims {
                put_str(&mut out, dim);
            }
            put_uv(&mut out, t.len() as u64);
            put_channel(&mut out, t);
            let mut channel = Vec::with_capacity(t.len());
            for c in 0..dims.len() {
                channel.clear();
                channel.extend(positions.iter().map(|p| p[c]));
                put_channel(&mut out, &channel);
            }
        }
    }
    if let Some(points) = &doc.points {
        for v in points.iter().flatten() {
            put_f64(&mut out, *v);
        }
    }
    if let Some(clone) = &doc.clone {
        out.push(match clone.method {
            CloneMethod::Cosine => 0,
            CloneMethod::Ramp => 1,
            CloneMethod::Shape => 2,
        });
        for v in &clone.original_sink {
            put_f64(&mut out, *v);
        }
        put_f64(&mut out, clone.loss);
    }
    if reach_follows {
        put_f64(&mut out, doc.reach);
    }
    if let Some(period) = doc.period {
        put_f64(&mut out, period);
    }
    if let Some(o) = &doc.orientation {
        put_uv(&mut out, o.first_dim as u64);
        out.push(match o.chart {
            Chart::Quaternion => 0,
            Chart::Vector => 1,
        });
        for v in o.reference.transpose().iter() {
            put_f64(&mut out, *v);
        }
    }
    Ok(out)
}

/// What [`parse`] would refuse, refused before writing.
fn check(doc: &SharedDocument) -> Result<()> {
    if doc.order == 0 || doc.order > MAX_ORDER {
        return Err(invalid(format!(
            "order must be 1 to {MAX_ORDER}, got {}",
            doc.order
        )));
    }
    let d = doc.dim_count();
    if d == 0 || d > MAX_DIMS {
        return Err(invalid(format!(
            "a demonstration needs 1 to {MAX_DIMS} dims, got {d}"
        )));
    }
    match &doc.source {
        SharedSource::Example { name, .. } => check_name(name)?,
        SharedSource::Samples {
            name,
            dims,
            t,
            positions,
        } => {
            check_name(name)?;
            dims.iter().try_for_each(|n| check_name(n))?;
            if t.len() > MAX_SAMPLES {
                return Err(too_large(SOURCE, "samples", MAX_SAMPLES, Some(t.len())));
            }
            if positions.len() != t.len() || positions.iter().any(|p| p.len() != dims.len()) {
                return Err(invalid(format!(
                    "positions do not match {} times × {} dims",
                    t.len(),
                    dims.len()
                )));
            }
        }
    }
    if doc.view_dims.iter().any(|&v| v >= d) {
        return Err(invalid(format!(
            "view dims {:?} outside {d} dims",
            doc.view_dims
        )));
    }
    if !(doc.reach.is_finite() && doc.reach >= 0.0) {
        return Err(invalid(format!(
            "the reach must be finite and at least 0, got {}",
            doc.reach
        )));
    }
    if let Some(points) = &doc.points
        && (points.len() != doc.order + 1 || points.iter().any(|p| p.len() != d))
    {
        return Err(invalid(format!(
            "expected {} points of {d} values",
            doc.order + 1
        )));
    }
    if let Some(clone) = &doc.clone
        && clone.original_sink.len() != d
    {
        return Err(invalid(format!("the clone's sink needs {d} values")));
    }
    if !(doc.delta.is_finite() && doc.delta > 0.0) {
        return Err(invalid(format!(
            "δ must be positive and finite, got {}",
            doc.delta
        )));
    }
    if let Some(p) = doc.period
        && !(p.is_finite() && p > 0.0)
    {
        return Err(invalid(format!(
            "the period must be positive and finite, got {p}"
        )));
    }
    if let Some(o) = &doc.orientation {
        if matches!(doc.source, SharedSource::Example { .. }) {
            return Err(invalid(
                "an orientation travels with samples, not with an example".into(),
            ));
        }
        o.check(d)
            .map_err(|e| invalid(format!("the orientation: {e}")))?;
    }
    let finite = |v: &f64| v.is_finite();
    let all_finite = match &doc.source {
        SharedSource::Samples { t, positions, .. } => {
            t.iter().all(finite) && positions.iter().flatten().all(finite)
        }
        SharedSource::Example { .. } => true,
    } && doc.points.iter().flatten().flatten().all(finite)
        && doc
            .clone
            .as_ref()
            .is_none_or(|c| c.original_sink.iter().all(finite) && c.loss.is_finite());
    if !all_finite {
        return Err(invalid("values must be finite".into()));
    }
    Ok(())
}

fn check_name(name: &str) -> Result<()> {
    if name.len() > MAX_NAME_BYTES {
        return Err(too_large(
            SOURCE,
            "name bytes",
            MAX_NAME_BYTES,
            Some(name.len()),
        ));
    }
    Ok(())
}

fn put_uv(out: &mut Vec<u8>, mut v: u64) {
    loop {
        let byte = (v & 0x7f) as u8;
        v >>= 7;
        if v == 0 {
            out.push(byte);
            return;
        }
        out.push(byte | 0x80);
    }
}

fn zigzag(v: i64) -> u64 {
    ((v << 1) ^ (v >> 63)) as u64
}

fn unzigzag(u: u64) -> i64 {
    ((u >> 1) as i64) ^ -((u & 1) as i64)
}

fn put_sv(out: &mut Vec<u8>, v: i64) {
    put_uv(out, zigzag(v));
}

fn uv_len(v: u64) -> usize {
    (64 - v.leading_zeros() as usize).div_ceil(7).max(1)
}

fn put_f64(out: &mut Vec<u8>, v: f64) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn put_str(out: &mut Vec<u8>, s: &str) {
    put_uv(out, s.len() as u64);
    out.extend_from_slice(s.as_bytes());
}

/// value = k / 10^p (p ≥ 0) or k · 10^−p (p < 0); the one formula both ends use.
fn decimal_value(k: i64, p: i32) -> f64 {
    let k = k as f64;
    if p >= 0 {
        k / POW10[p as usize]
    } else {
        k * POW10[(-p) as usize]
    }
}

/// The integers k_j with `decimal_value(k_j, p)` bit-identical to every value, if there are.
fn decimal_ints(values: &[f64], p: i32) -> Option<Vec<i64>> {
    let scaled = |v: f64| {
        if p >= 0 {
            v * POW10[p as usize]
        } else {
            v / POW10[(-p) as usize]
        }
    };
    values
        .iter()
        .map(|&v| {
            let k = scaled(v).round();
            if k.is_nan() || k.abs() > MAX_DECIMAL_INT {
                return None;
            }
            let k = k as i64;
            (decimal_value(k, p).to_bits() == v.to_bits()).then_some(k)
        })
        .collect()
}

/// r-th differences (r ≤ 2), in place; `None` on overflow (cannot happen for |k| ≤ 2^53).
fn differences(ks: &mut [i64], r: u8) -> Option<()> {
    for _ in 0..r {
        for j in (1..ks.len()).rev() {
            ks[j] = ks[j].checked_sub(ks[j - 1])?;
        }
    }
    Some(())
}

fn put_channel(out: &mut Vec<u8>, values: &[f64]) {
    let decimal =
        (MIN_EXPONENT..=MAX_EXPONENT).find_map(|p| decimal_ints(values, p).map(|ks| (p, ks)));
    let Some((p, ks)) = decimal else {
        out.push(0);
        for &v in values {
            put_f64(out, v);
        }
        return;
    };
    // The difference order with the fewest varint bytes.
    let mut best: Option<(usize, u8, Vec<i64>)> = None;
    for r in 0..=2u8 {
        let mut d = ks.clone();
        if differences(&mut d, r).is_none() {
            continue;
        }
        let len: usize = d.iter().map(|&v| uv_len(zigzag(v))).sum();
        if best.as_ref().is_none_or(|(l, _, _)| len < *l) {
            best = Some((len, r, d));
        }
    }
    let Some((_, r, diffs)) = best else {
        out.push(0);
        for &v in values {
            put_f64(out, v);
        }
        return;
    };
    out.push(1);
    put_sv(out, i64::from(p));
    out.push(r);
    for v in diffs {
        put_sv(out, v);
    }
}

// ----- reading -----

/// A cursor over the payload; every read is checked.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn left(&self) -> usize {
        self.bytes.len() - self.at
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        if n > self.left() {
            return Err(bad(format!("it ends inside the {what}")));
        }
        let s = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }

    fn u8(&mut self, what: &str) -> Result<u8> {
        Ok(self.take(1, what)?[0])
    }

    fn uv(&mut self, what: &str) -> Result<u64> {
        let mut v: u64 = 0;
        for shift in (0..64).step_by(7) {
            let byte = self.u8(what)?;
            let bits = u64::from(byte & 0x7f);
            if shift == 63 && bits > 1 {
                return Err(bad(format!("the {what} is out of range")));
            }
            v |= bits << shift;
            if byte & 0x80 == 0 {
                return Ok(v);
            }
        }
        Err(bad(format!("the {what} is out of range")))
    }

    /// A count of at most `max`.
    fn count(&mut self, max: usize, what: &str) -> Result<usize> {
        let v = self.uv(what)?;
        usize::try_from(v)
            .ok()
            .filter(|&n| n <= max)
            .ok_or_else(|| bad(format!("{what} {v} is over the limit of {max}")))
    }

    fn sv(&mut self, what: &str) -> Result<i64> {
        self.uv(what).map(unzigzag)
    }

    fn f64(&mut self, what: &str) -> Result<f64> {
        let b = self.take(8, what)?;
        let mut a = [0; 8];
        a.copy_from_slice(b);
        Ok(f64::from_le_bytes(a))
    }

    fn finite(&mut self, what: &str) -> Result<f64> {
        let v = self.f64(what)?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(bad(format!("the {what} is not finite: {v}")))
        }
    }

    fn string(&mut self, what: &str) -> Result<String> {
        let n = self.count(MAX_NAME_BYTES, what)?;
        let b = self.take(n, what)?;
        String::from_utf8(b.to_vec()).map_err(|_| bad(format!("the {what} is not UTF-8")))
    }

    fn channel(&mut self, m: usize, what: &str) -> Result<Vec<f64>> {
        match self.u8(what)? {
            0 => {
                if m.saturating_mul(8) > self.left() {
                    return Err(bad(format!("it ends inside the {what}")));
                }
                (0..m).map(|_| self.finite(what)).collect()
            }
            1 => {
                let p = self.sv(what)?;
                let p = i32::try_from(p)
                    .ok()
                    .filter(|p| (MIN_EXPONENT..=MAX_EXPONENT).contains(p))
                    .ok_or_else(|| bad(format!("the {what} has a bad decimal exponent {p}")))?;
                let r = self.u8(what)?;
                if r > 2 {
                    return Err(bad(format!("the {what} has a bad difference order {r}")));
                }
                // Each integer takes at least one byte.
                if m > self.left() {
                    return Err(bad(format!("it ends inside the {what}")));
                }
                let mut ks = Vec::with_capacity(m);
                for _ in 0..m {
                    ks.push(self.sv(what)?);
                }
                // Undo the differences (prefix sums), checked: hostile input may overflow.
                for _ in 0..r {
                    for j in 1..ks.len() {
                        ks[j] = ks[j]
                            .checked_add(ks[j - 1])
                            .ok_or_else(|| bad(format!("the {what} overflows")))?;
                    }
                }
                ks.iter()
                    .map(|&k| {
                        if (k as f64).abs() <= MAX_DECIMAL_INT {
                            Ok(decimal_value(k, p))
                        } else {
                            Err(bad(format!("the {what} is out of range")))
                        }
                    })
                    .collect()
            }
            tag => Err(bad(format!("the {what} has an unknown encoding {tag}"))),
        }
    }
}

fn parse(payload: &[u8]) -> Result<SharedDocument> {
    let mut r = Reader {
        bytes: payload,
        at: 0,
    };
    let flags = r.u8("flags")?;
    let flags2 = if flags & FLAG_MORE != 0 {
        r.u8("flags")?
    } else {
        0
    };
    if flags2 & !FLAGS2_KNOWN != 0 {
        return Err(bad(format!(
            "unknown flags {flags2:#04x} (a link from a newer VAP Studio?)"
        )));
    }
    let basis = match r.u8("basis")? {
        0 => SharedBasis::NBernstein,
        1 => SharedBasis::Bernstein,
        2 => SharedBasis::Periodic,
        other => return Err(bad(format!("unknown basis {other}"))),
    };
    let order = r.count(MAX_ORDER, "order")?;
    if order == 0 {
        return Err(bad("order 0".into()));
    }
    let delta = r.finite("δ")?;
    if delta <= 0.0 {
        return Err(bad(format!("δ must be positive, got {delta}")));
    }
    let view_dims = [
        r.count(MAX_DIMS - 1, "view dim")?,
        r.count(MAX_DIMS - 1, "view dim")?,
    ];
    let source = match r.u8("source")? {
        0 => SharedSource::Example {
            name: r.string("example name")?,
            dim_count: match r.count(MAX_DIMS, "dim count")? {
                0 => return Err(bad("no dims".into())),
                d => d,
            },
        },
        1 => {
            let name = r.string("name")?;
            let d = r.count(MAX_DIMS, "dim count")?;
            if d == 0 {
                return Err(bad("no dims".into()));
            }
            let dims = (0..d)
                .map(|_| r.string("dim name"))
                .collect::<Result<Vec<_>>>()?;
            let m = r.count(MAX_SAMPLES, "sample count")?;
            // Each of the d + 1 channels takes at least a tag and a byte per sample.
            if (d + 1).saturating_mul(m + 1) > r.left() {
                return Err(bad("it ends inside the samples".into()));
            }
            let t = r.channel(m, "times")?;
            let mut positions = vec![Vec::with_capacity(d); m];
            for _ in 0..d {
                for (p, v) in positions.iter_mut().zip(r.channel(m, "positions")?) {
                    p.push(v);
                }
            }
            SharedSource::Samples {
                name,
                dims,
                t,
                positions,
            }
        }
        other => return Err(bad(format!("unknown source {other}"))),
    };
    let mut doc = SharedDocument {
        source,
        basis,
        order,
        delta,
        delta_auto: flags & FLAG_DELTA_AUTO != 0,
        endpoints: if flags & FLAG_PAPER != 0 {
            Endpoints::Paper
        } else {
            Endpoints::Pinned
        },
        fit: if flags & FLAG_NEAR != 0 {
            Fit::Near
        } else {
            Fit::Free
        },
        reach: DEFAULT_REACH,
        view_dims,
        points: None,
        clone: None,
        warped: flags & FLAG_WARPED != 0,
        period: None,
        orientation: None,
    };
    let d = doc.dim_count();
    if flags & FLAG_POINTS != 0 {
        if (order + 1).saturating_mul(d).saturating_mul(8) > r.left() {
            return Err(bad("it ends inside the points".into()));
        }
        let mut points = Vec::with_capacity(order + 1);
        for _ in 0..=order {
            points.push((0..d).map(|_| r.finite("points")).collect::<Result<_>>()?);
        }
        doc.points = Some(points);
    }
    if flags & FLAG_CLONE != 0 {
        let method = match r.u8("clone method")? {
            0 => CloneMethod::Cosine,
            1 => CloneMethod::Ramp,
            2 => CloneMethod::Shape,
            other => return Err(bad(format!("unknown clone method {other}"))),
        };
        let original_sink = (0..d)
            .map(|_| r.finite("clone sink"))
            .collect::<Result<_>>()?;
        let loss = r.finite("clone loss")?;
        doc.clone = Some(SharedClone {
            method,
            original_sink,
            loss,
        });
    }
    if flags & FLAG_REACH != 0 {
        doc.reach = r.finite("reach")?;
        if doc.reach < 0.0 {
            return Err(bad(format!("a negative reach {}", doc.reach)));
        }
    }
    if flags2 & FLAG2_PERIOD != 0 {
        let p = r.finite("period")?;
        if p <= 0.0 {
            return Err(bad(format!("the period must be positive, got {p}")));
        }
        doc.period = Some(p);
    }
    if flags2 & FLAG2_ORIENTATION != 0 {
        let first_dim = r.count(MAX_DIMS, "orientation dim")?;
        let chart = match r.u8("orientation chart")? {
            0 => Chart::Quaternion,
            1 => Chart::Vector,
            other => return Err(bad(format!("unknown orientation chart {other}"))),
        };
        let rows = (0..9)
            .map(|_| r.finite("orientation reference"))
            .collect::<Result<Vec<_>>>()?;
        let o = Orientation {
            first_dim,
            reference: nalgebra::Matrix3::from_row_slice(&rows),
            chart,
        };
        if matches!(doc.source, SharedSource::Example { .. }) {
            return Err(bad("an orientation with an example".into()));
        }
        o.check(d)
            .map_err(|e| bad(format!("the orientation: {e}")))?;
        doc.orientation = Some(o);
    }
    if r.left() != 0 {
        return Err(bad(format!("{} bytes left over", r.left())));
    }
    if doc.view_dims.iter().any(|&v| v >= d) {
        return Err(bad(format!(
            "view dims {:?} outside {d} dims",
            doc.view_dims
        )));
    }
    Ok(doc)
}

/// A decimal grid step for recording: the exponent p of the step 10^−p that is at most `step`
/// (clamped to what links store), and the value of `v` rounded to it, computed exactly as
/// [`decode`] does, so recorded values travel through a link bit for bit.
pub fn decimal_exponent_for_step(step: f64) -> i32 {
    if !(step.is_finite() && step > 0.0) {
        return 0;
    }
    let p = (-step.log10()).ceil() as i32;
    p.clamp(MIN_EXPONENT, MAX_EXPONENT)
}

/// `v` rounded to the grid 10^−p ([`decimal_exponent_for_step`]), as a link would carry it.
/// Values beyond the grid's exact range are returned unchanged (they travel as raw f64).
pub fn round_to_decimal(v: f64, p: i32) -> f64 {
    let p = p.clamp(MIN_EXPONENT, MAX_EXPONENT);
    let scaled = if p >= 0 {
        v * POW10[p as usize]
    } else {
        v / POW10[(-p) as usize]
    };
    let k = scaled.round();
    if k.abs() <= MAX_DECIMAL_INT {
        decimal_value(k as i64, p)
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn drawn(m: usize) -> SharedDocument {
        let t: Vec<f64> = (0..m).map(|j| (j as i64 * 17) as f64 / 1000.0).collect();
        let positions = (0..m)
            .map(|j| {
                let s = j as f64 / m as f64;
                vec![
                    round_to_decimal(80.0 * s + 3.0 * (9.0 * s).sin(), 2),
                    round_to_decimal(40.0 * (3.0 * s).sin(), 2),
                ]
            })
            .collect();
        SharedDocument {
            source: SharedSource::Samples {
                name: "drawn stroke".into(),
                dims: vec!["x".into(), "y".into()],
                t,
                positions,
            },
            basis: SharedBasis::NBernstein,
            order: 12,
            delta: 123.456_789_012_345_67,
            delta_auto: true,
            endpoints: Endpoints::Pinned,
            fit: Fit::Near,
            reach: DEFAULT_REACH,
            view_dims: [0, 1],
            points: None,
            clone: None,
            warped: false,
            period: None,
            orientation: None,
        }
    }

    #[test]
    fn a_drawn_stroke_round_trips_exactly_and_is_short() {
        let doc = drawn(180);
        let link = encode(&doc).unwrap();
        assert!(link.starts_with("v1."), "{link}");
        assert!(link.len() < 2048, "{} characters", link.len());
        assert!(
            link.bytes()
                .all(|b| b.is_ascii_alphanumeric() || b"-_.".contains(&b))
        );
        assert_eq!(decode(&link).unwrap(), doc);
        assert_eq!(decode(&format!("#{link}")).unwrap(), doc);
        assert_eq!(
            decode(&format!(
                "  https://h.example/a/b/index.html?renderer=gl#{link}\n"
            ))
            .unwrap(),
            doc
        );
    }

    #[test]
    fn examples_with_edits_and_clones_round_trip() {
        let doc = SharedDocument {
            source: SharedSource::Example {
                name: "sharp-turn".into(),
                dim_count: 2,
            },
            basis: SharedBasis::Bernstein,
            order: 3,
            delta: 0.1 + 0.2,
            delta_auto: false,
            endpoints: Endpoints::Paper,
            fit: Fit::Free,
            reach: 0.25,
            view_dims: [1, 0],
            points: Some(vec![
                vec![0.0, -1e-300],
                vec![1.0 / 3.0, f64::MAX],
                vec![-0.0, 5e-324],
                vec![7.0, 8.0],
            ]),
            clone: Some(SharedClone {
                method: CloneMethod::Ramp,
                original_sink: vec![1.5, -2.25],
                loss: 0.0,
            }),
            warped: false,
            period: None,
            orientation: None,
        };
        let back = decode(&encode(&doc).unwrap()).unwrap();
        assert_eq!(back, doc);
        // Bits, not just values: -0.0 stays -0.0.
        let pts = back.points.unwrap();
        assert_eq!(pts[2][0].to_bits(), (-0.0f64).to_bits());
        let plain = SharedDocument {
            points: None,
            clone: None,
            ..doc
        };
        let link = encode(&plain).unwrap();
        assert!(link.len() < 64, "{link}");
        assert_eq!(decode(&link).unwrap(), plain);
    }

    #[test]
    fn a_pose_a_periodic_cycle_and_a_warped_timing_travel() {
        use vap_core::rotation::exp;
        let mut doc = drawn(60);
        let reference = exp(&nalgebra::Vector3::new(0.3, -1.2, 2.9));
        if let SharedSource::Samples {
            dims, positions, ..
        } = &mut doc.source
        {
            dims.extend(["qw", "qx", "qy", "qz"].map(String::from));
            for p in positions.iter_mut() {
                p.extend([1.0, 0.0, 0.0, 0.0]);
            }
        }
        doc.orientation = Some(Orientation {
            first_dim: 2,
            reference,
            chart: Chart::Quaternion,
        });
        doc.warped = true;
        let back = decode(&encode(&doc).unwrap()).unwrap();
        assert_eq!(back, doc);
        // The reference bit for bit.
        let o = back.orientation.unwrap();
        assert!(
            o.reference
                .iter()
                .zip(reference.iter())
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        // A periodic document with its cycle.
        let periodic = SharedDocument {
            basis: SharedBasis::Periodic,
            period: Some(0.7),
            orientation: None,
            ..drawn(60)
        };
        assert_eq!(decode(&encode(&periodic).unwrap()).unwrap(), periodic);
        // What a link cannot hold: an orientation beyond the dims, or on an example; a
        // non-positive period.
        let mut beyond = doc.clone();
        beyond.orientation = Some(Orientation { first_dim: 3, ..o });
        assert!(
            encode(&beyond)
                .unwrap_err()
                .to_string()
                .contains("the orientation")
        );
        let example = SharedDocument {
            source: SharedSource::Example {
                name: "reach".into(),
                dim_count: 6,
            },
            ..doc.clone()
        };
        assert!(encode(&example).is_err());
        let zero = SharedDocument {
            period: Some(0.0),
            ..periodic
        };
        assert!(encode(&zero).unwrap_err().to_string().contains("period"));
        // A link whose reference is not a rotation (its bytes changed) is refused, not opened.
        let mut payload = payload(&doc).unwrap();
        let at = payload.len() - 8;
        payload[at..].copy_from_slice(&2.0f64.to_le_bytes());
        assert!(
            parse(&payload)
                .unwrap_err()
                .to_string()
                .contains("not a rotation")
        );
    }

    #[test]
    fn raw_doubles_travel_as_raw_doubles() {
        let mut doc = drawn(50);
        if let SharedSource::Samples { positions, t, .. } = &mut doc.source {
            for (j, p) in positions.iter_mut().enumerate() {
                p[0] = (j as f64).sqrt() * std::f64::consts::PI;
            }
            t[3] = 0.051_000_000_000_000_01; // not on the millisecond grid
        }
        assert_eq!(decode(&encode(&doc).unwrap()).unwrap(), doc);
    }

    #[test]
    fn too_long_links_are_refused_with_the_size() {
        let mut doc = drawn(3000);
        if let SharedSource::Samples { positions, .. } = &mut doc.source {
            for (j, p) in positions.iter_mut().enumerate() {
                p[0] = (j as f64 * 0.37).sin();
            }
        }
        match encode(&doc) {
            Err(IoError::TooLarge {
                limit,
                got: Some(got),
                ..
            }) => {
                assert_eq!(limit, MAX_LINK_CHARS as u64);
                assert!(got > limit, "{got}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn versions_and_garbage_are_clear_errors() {
        let e = decode("#v2.AAAA").unwrap_err();
        assert!(
            matches!(e, IoError::FutureVersion { version: 2, .. }),
            "{e}"
        );
        assert!(e.to_string().contains("update VAP Studio"), "{e}");
        for bad_link in ["", "#", "#v1.", "#v1.***", "#hello", "#v1.AAAA", "#v0.AA"] {
            let e = decode(bad_link).unwrap_err();
            assert!(
                e.to_string().starts_with("share link: "),
                "{bad_link:?}: {e}"
            );
        }
        let huge = format!("#v1.{}", "A".repeat(MAX_FRAGMENT_CHARS));
        assert!(matches!(decode(&huge), Err(IoError::TooLarge { .. })));
    }

    #[test]
    fn a_deflate_bomb_stops_at_the_limit() {
        let zeros = vec![0u8; MAX_INFLATED_BYTES + 10];
        let mut e = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::best());
        e.write_all(&zeros).unwrap();
        let link = format!("v1.{}", URL_SAFE_NO_PAD.encode(e.finish().unwrap()));
        assert!(link.len() < MAX_FRAGMENT_CHARS);
        assert!(matches!(decode(&link), Err(IoError::TooLarge { .. })));
    }

    #[test]
    fn recording_grid() {
        assert_eq!(decimal_exponent_for_step(0.05), 2);
        assert_eq!(decimal_exponent_for_step(0.01), 2);
        assert_eq!(decimal_exponent_for_step(30.0), -1);
        assert_eq!(decimal_exponent_for_step(f64::NAN), 0);
        assert_eq!(round_to_decimal(1.23456, 2), 1.23);
        assert_eq!(round_to_decimal(1234.0, -2), 1200.0);
        assert_eq!(round_to_decimal(1e300, 15), 1e300);
    }

    fn arb_samples() -> impl Strategy<Value = SharedSource> {
        (1usize..4, 2usize..60).prop_flat_map(|(d, m)| {
            let grid = (
                0i32..4,
                prop::collection::vec(-1_000_000i64..1_000_000, m * d),
            );
            let raw = prop::collection::vec(-1e9f64..1e9, m * d);
            (
                Just(d),
                prop::collection::vec(1u32..100, m),
                prop_oneof![
                    grid.prop_map(|(p, ks)| ks.iter().map(|&k| decimal_value(k, p)).collect()),
                    raw,
                ],
                "[a-z ]{0,12}",
            )
                .prop_map(move |(d, dt, values, name): (_, _, Vec<f64>, _)| {
                    let mut acc = 0u64;
                    let t = dt
                        .iter()
                        .map(|&s| {
                            acc += u64::from(s);
                            acc as f64 / 1000.0
                        })
                        .collect();
                    SharedSource::Samples {
                        name,
                        dims: (0..d).map(|c| format!("q{c}")).collect(),
                        t,
                        positions: values.chunks(d).map(<[f64]>::to_vec).collect(),
                    }
                })
        })
    }

    fn arb_doc() -> impl Strategy<Value = SharedDocument> {
        (
            prop_oneof![
                "[a-z-]{1,12}".prop_map(|name| SharedSource::Example { name, dim_count: 2 }),
                arb_samples()
            ],
            1usize..8,
            any::<bool>(),
            any::<bool>(),
            any::<bool>(),
            1e-3f64..1e6,
            any::<bool>(),
            any::<bool>(),
            (
                any::<u64>(),
                any::<bool>(),
                prop_oneof![Just(DEFAULT_REACH), 0.0..1.0f64],
                any::<bool>(),
                prop_oneof![Just(None), (1e-3f64..1e3).prop_map(Some)],
            ),
        )
            .prop_map(
                |(
                    source,
                    order,
                    bern,
                    auto,
                    paper,
                    delta,
                    edited,
                    cloned,
                    (seed, near, reach, warped, period),
                )| {
                    let d = match &source {
                        SharedSource::Samples { dims, .. } => dims.len(),
                        SharedSource::Example { dim_count, .. } => *dim_count,
                    };
                    let val = |i: u64| {
                        ((seed ^ i.wrapping_mul(0x9E37_79B9)) % 10_007) as f64 / 7.0 - 300.0
                    };
                    let points = (edited || cloned).then(|| {
                        (0..=order)
                            .map(|i| (0..d).map(|c| val((i * d + c) as u64)).collect())
                            .collect()
                    });
                    SharedDocument {
                        source,
                        basis: match (bern, period.is_some()) {
                            (_, true) => SharedBasis::Periodic,
                            (true, false) => SharedBasis::Bernstein,
                            (false, false) => SharedBasis::NBernstein,
                        },
                        order,
                        delta,
                        delta_auto: auto,
                        endpoints: if paper {
                            Endpoints::Paper
                        } else {
                            Endpoints::Pinned
                        },
                        fit: if near { Fit::Near } else { Fit::Free },
                        reach,
                        view_dims: [0, d - 1],
                        points,
                        clone: cloned.then(|| SharedClone {
                            method: CloneMethod::Cosine,
                            original_sink: (0..d).map(|c| val(1000 + c as u64)).collect(),
                            loss: val(7).abs(),
                        }),
                        warped,
                        period,
                        orientation: None,
                    }
                },
            )
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        #[test]
        fn documents_round_trip_bit_for_bit(doc in arb_doc()) {
            let link = encode(&doc).unwrap();
            prop_assert!(link.starts_with(PREFIX_V1));
            let back = decode(&link).unwrap();
            prop_assert_eq!(&back, &doc);
            // And the link of the decoded document is the same link.
            prop_assert_eq!(encode(&back).unwrap(), link);
        }

        #[test]
        fn random_fragments_never_panic(s in "\\PC{0,300}") {
            let _ = decode(&s);
            let _ = decode(&format!("v1.{s}"));
        }

        #[test]
        fn random_payloads_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
            let mut e = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::fast());
            e.write_all(&bytes).unwrap();
            let link = format!("v1.{}", URL_SAFE_NO_PAD.encode(e.finish().unwrap()));
            let _ = decode(&link);
            let _ = decode(&format!("v1.{}", URL_SAFE_NO_PAD.encode(&bytes)));
        }

        #[test]
        fn corrupted_links_never_panic(doc in arb_doc(), at in any::<prop::sample::Index>(), byte in any::<u8>()) {
            // Flip one byte of a valid payload: decode must fail cleanly or give some document.
            let mut payload = payload(&doc).unwrap();
            let i = at.index(payload.len());
            payload[i] ^= byte | 1;
            let mut e = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::fast());
            e.write_all(&payload).unwrap();
            let _ = decode(&format!("v1.{}", URL_SAFE_NO_PAD.encode(e.finish().unwrap())));
            // Truncated too.
            let cut = &payload[..i];
            let mut e = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::fast());
            e.write_all(cut).unwrap();
            let link = format!("v1.{}", URL_SAFE_NO_PAD.encode(e.finish().unwrap()));
            prop_assert!(decode(&link).is_err(), "a truncated payload decoded: {}", link);
        }
    }
}
