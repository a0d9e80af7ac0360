//! A small, bounded reader of MATLAB level-5 `.mat` files (the format of `save -v6` and `-v7`).
//!
//! It reads what trajectory data sets hold — real numeric arrays of every class (converted to
//! f64), logical and char arrays, cells and structs, compressed or not, little- or big-endian —
//! and refuses, with a clear error, what it does not: complex and sparse arrays, objects,
//! function handles, and v7.3 files (HDF5). Every size in the file is checked against the input
//! and against [`crate::limits`] before anything is allocated; no input makes it panic.
//!
//! Layout (MathWorks, "MAT-File Format", level 5):
//! - a 128-byte header: 116 bytes of text starting `MATLAB 5.0 MAT-file`, 8 bytes of subsystem
//!   offset, a 2-byte version (0x0100) and the endian indicator `IM` (little-endian) or `MI`;
//! - then data elements, each an 8-byte tag (u32 type, u32 byte count) and its data padded to 8
//!   bytes, or a *small* element (byte count ≤ 4 in the upper 16 bits of the type word, data in
//!   the tag's second word);
//! - top-level elements are `miMATRIX` (14), one variable each, or `miCOMPRESSED` (15), a zlib
//!   stream (not padded) holding one `miMATRIX`.
//!
//! An `miMATRIX` holds array flags (class, complex, logical), dimensions, a name and then, by
//! class: the real part (any numeric type); characters; one `miMATRIX` per cell; or, for a
//! struct, the field-name length, the names and one `miMATRIX` per field per element.

use std::io::Read as _;

use crate::error::{IoError, MatPos, Result, display_name, too_large};
use crate::limits;

/// A value read from a `.mat` file. Arrays are column-major, as in MATLAB.
#[derive(Debug, Clone, PartialEq)]
pub enum MatValue {
    /// A real numeric or logical array, every class converted to f64 (64-bit integers beyond
    /// 2⁵³ are rounded). An empty cell element or struct field is `Numeric { dims: [0, 0] }`.
    Numeric {
        /// Size along each dimension (at least 2).
        dims: Vec<usize>,
        /// The ∏dims values, column-major.
        data: Vec<f64>,
    },
    /// A char array as text. A matrix of several rows becomes its rows joined by `'\n'`.
    Char(String),
    /// A cell array.
    Cell {
        /// Size along each dimension.
        dims: Vec<usize>,
        /// The ∏dims cells, column-major.
        items: Vec<MatValue>,
    },
    /// A struct array.
    Struct {
        /// Size along each dimension (1 × 1 for a plain struct).
        dims: Vec<usize>,
        /// Field names, in file order.
        fields: Vec<String>,
        /// `items[e][f]`: field `fields[f]` of element e (column-major).
        items: Vec<Vec<MatValue>>,
    },
}

impl MatValue {
    /// Size along each dimension (a char value reports 1 × its length in characters).
    pub fn dims(&self) -> Vec<usize> {
        match self {
            Self::Numeric { dims, .. } | Self::Cell { dims, .. } | Self::Struct { dims, .. } => {
                dims.clone()
            }
            Self::Char(s) => vec![1, s.chars().count()],
        }
    }

    /// Field `name` of element `index` of a struct; `None` for anything else.
    pub fn field(&self, index: usize, name: &str) -> Option<&MatValue> {
        match self {
            Self::Struct { fields, items, .. } => {
                let f = fields.iter().position(|n| n == name)?;
                items.get(index)?.get(f)
            }
            _ => None,
        }
    }

    /// A short description for messages, e.g. `"2×1000 numeric array"`.
    pub fn describe(&self) -> String {
        let dims = self
            .dims()
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join("×");
        let kind = match self {
            Self::Numeric { .. } => "numeric array",
            Self::Char(_) => "char array",
            Self::Cell { .. } => "cell array",
            Self::Struct { .. } => "struct array",
        };
        format!("{dims} {kind}")
    }
}

/// Reads every variable of a level-5 `.mat` file, in file order, as `(name, value)`.
///
/// Bounded by [`limits::MAX_INPUT_BYTES`], [`limits::MAX_MAT_ELEMENT_BYTES`],
/// [`limits::MAX_MAT_DECOMPRESSED_BYTES`], [`limits::MAX_MAT_VALUES`],
/// [`limits::MAX_MAT_ARRAYS`], [`limits::MAX_MAT_DEPTH`], [`limits::MAX_MAT_DIMS`] and
/// [`limits::MAX_MAT_FIELDS`]. Errors name the byte offset of the offending element (inside the
/// decompressed data, for compressed variables).
pub fn read_mat(source_name: &str, bytes: &[u8]) -> Result<Vec<(String, MatValue)>> {
    read_mat_with(source_name, bytes, &MatLimits::DEFAULT)
}

/// [`read_mat`] within `limits` (input size, decompressed bytes, values and arrays; each capped
/// at its default).
pub fn read_mat_within(
    source_name: &str,
    bytes: &[u8],
    limits: &limits::Limits,
) -> Result<Vec<(String, MatValue)>> {
    read_mat_with(source_name, bytes, &MatLimits::from_limits(limits))
}

/// The bounds one read works under: [`MatLimits::DEFAULT`] outside tests.
#[derive(Debug, Clone, Copy)]
pub(crate) struct MatLimits {
    pub input_bytes: usize,
    pub element_bytes: usize,
    pub decompressed_bytes: usize,
    pub values: usize,
    pub arrays: usize,
    pub depth: usize,
}

impl MatLimits {
    pub const DEFAULT: Self = Self {
        input_bytes: limits::MAX_INPUT_BYTES,
        element_bytes: limits::MAX_MAT_ELEMENT_BYTES,
        decompressed_bytes: limits::MAX_MAT_DECOMPRESSED_BYTES,
        values: limits::MAX_MAT_VALUES,
        arrays: limits::MAX_MAT_ARRAYS,
        depth: limits::MAX_MAT_DEPTH,
    };

    fn from_limits(l: &limits::Limits) -> Self {
        let l = l.capped();
        Self {
            input_bytes: l.input_bytes,
            decompressed_bytes: l.mat_decompressed_bytes,
            values: l.mat_values,
            arrays: l.mat_arrays,
            ..Self::DEFAULT
        }
    }
}

/// The most bytes deflate can inflate from one compressed byte (a long run of one byte:
/// 258 bytes per 2-bit code at best, RFC 1951), with room for the stream's own header.
const MAX_DEFLATE_RATIO: usize = 1032;

/// Header size in bytes.
const HEADER_LEN: usize = 128;
/// The signature of an HDF5 file (MAT v7.3 puts it at byte 512, after its 512-byte header).
const HDF5_SIGNATURE: &[u8] = b"\x89HDF\r\n\x1a\n";

// Data types.
const MI_INT8: u32 = 1;
const MI_UINT8: u32 = 2;
const MI_INT16: u32 = 3;
const MI_UINT16: u32 = 4;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_SINGLE: u32 = 7;
const MI_DOUBLE: u32 = 9;
const MI_INT64: u32 = 12;
const MI_UINT64: u32 = 13;
const MI_MATRIX: u32 = 14;
const MI_COMPRESSED: u32 = 15;
const MI_UTF8: u32 = 16;
const MI_UTF16: u32 = 17;
const MI_UTF32: u32 = 18;

// Array classes.
const MX_CELL: u8 = 1;
const MX_STRUCT: u8 = 2;
const MX_OBJECT: u8 = 3;
const MX_CHAR: u8 = 4;
const MX_SPARSE: u8 = 5;
const MX_DOUBLE: u8 = 6;
const MX_UINT64: u8 = 15;
const MX_FUNCTION: u8 = 16;
const MX_OPAQUE: u8 = 17;

// Array flags.
const FLAG_COMPLEX: u32 = 0x0800;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Endian {
    Little,
    Big,
}

impl Endian {
    fn u16(self, b: [u8; 2]) -> u16 {
        match self {
            Self::Little => u16::from_le_bytes(b),
            Self::Big => u16::from_be_bytes(b),
        }
    }

    fn u32(self, b: [u8; 4]) -> u32 {
        match self {
            Self::Little => u32::from_le_bytes(b),
            Self::Big => u32::from_be_bytes(b),
        }
    }

    fn u64(self, b: [u8; 8]) -> u64 {
        match self {
            Self::Little => u64::from_le_bytes(b),
            Self::Big => u64::from_be_bytes(b),
        }
    }
}

/// The name of a data type, for messages.
fn type_name(ty: u32) -> String {
    let name = match ty {
        MI_INT8 => "miINT8",
        MI_UINT8 => "miUINT8",
        MI_INT16 => "miINT16",
        MI_UINT16 => "miUINT16",
        MI_INT32 => "miINT32",
        MI_UINT32 => "miUINT32",
        MI_SINGLE => "miSINGLE",
        MI_DOUBLE => "miDOUBLE",
        MI_INT64 => "miINT64",
        MI_UINT64 => "miUINT64",
        MI_MATRIX => "miMATRIX",
        MI_COMPRESSED => "miCOMPRESSED",
        MI_UTF8 => "miUTF8",
        MI_UTF16 => "miUTF16",
        MI_UTF32 => "miUTF32",
        _ => return format!("unknown type {ty}"),
    };
    format!("{name} ({ty})")
}

/// One data element: its type, its data and where its tag is.
#[derive(Debug, Clone, Copy)]
struct Element<'a> {
    ty: u32,
    data: &'a [u8],
    /// Offset of the data in the cursor's buffer.
    data_start: usize,
    at: MatPos,
}

/// A cursor over `buf[pos..end]`; offsets are absolute in `buf` (the file, or the decompressed
/// data of the element at `compressed_at`), so errors point to the right byte.
#[derive(Debug, Clone, Copy)]
struct Cursor<'a> {
    buf: &'a [u8],
    pos: usize,
    end: usize,
    compressed_at: Option<usize>,
}

impl<'a> Cursor<'a> {
    fn at(&self, offset: usize) -> MatPos {
        MatPos {
            offset,
            compressed_at: self.compressed_at,
        }
    }

    fn is_empty(&self) -> bool {
        self.pos >= self.end
    }

    /// The cursor over one element's data.
    fn inner(&self, element: &Element<'a>) -> Self {
        Self {
            buf: self.buf,
            pos: element.data_start,
            end: element.data_start.saturating_add(element.data.len()),
            compressed_at: self.compressed_at,
        }
    }
}

/// Reads until `buf` is full or the stream ends; the count read.
fn read_up_to(reader: &mut impl std::io::Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut filled = 0;
    while let Some(rest) = buf.get_mut(filled..).filter(|r| !r.is_empty()) {
        match reader.read(rest) {
            Ok(0) => break,
            Ok(n) => filled += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(filled)
}

/// `N` bytes as an array (zeros if the slice is shorter: callers pass exact chunks).
fn arr<const N: usize>(bytes: &[u8]) -> [u8; N] {
    bytes
        .get(..N)
        .and_then(|b| b.try_into().ok())
        .unwrap_or([0; N])
}

/// The state of one read: the source, the byte order, the limits and what has been spent.
struct Reader<'s> {
    source_name: &'s str,
    endian: Endian,
    limits: MatLimits,
    inflated: usize,
    values: usize,
    arrays: usize,
    /// Name of the top-level variable being read, for messages.
    variable: String,
}

/// Reads with explicit limits (tests use small ones).
pub(crate) fn read_mat_with(
    source_name: &str,
    bytes: &[u8],
    limits: &MatLimits,
) -> Result<Vec<(String, MatValue)>> {
    if bytes.len() > limits.input_bytes {
        return Err(too_large(
            source_name,
            "input size in bytes",
            limits.input_bytes,
            Some(bytes.len()),
        ));
    }
    let endian = read_header(source_name, bytes)?;
    let mut reader = Reader {
        source_name,
        endian,
        limits: *limits,
        inflated: 0,
        values: 0,
        arrays: 0,
        variable: String::new(),
    };
    let mut cursor = Cursor {
        buf: bytes,
        pos: HEADER_LEN,
        end: bytes.len(),
        compressed_at: None,
    };
    let mut variables = Vec::new();
    while !cursor.is_empty() {
        let rest = bytes.get(cursor.pos..).unwrap_or_default();
        if rest.len() < 8 && rest.iter().all(|&b| b == 0) {
            break; // padding after the last element
        }
        let element = reader.element(&mut cursor, true)?;
        match element.ty {
            MI_MATRIX => {
                if let Some(variable) = reader.variable(&cursor, &element)? {
                    variables.push(variable);
                }
            }
            MI_COMPRESSED => {
                let inflated = reader.inflate(&element)?;
                let mut inner = Cursor {
                    buf: &inflated,
                    pos: 0,
                    end: inflated.len(),
                    compressed_at: Some(element.at.offset),
                };
                while !inner.is_empty() {
                    let element = reader.element(&mut inner, false)?;
                    if element.ty != MI_MATRIX {
                        return Err(reader.malformed(
                            element.at,
                            format!(
                                "compressed data holds a {}, expected miMATRIX (14)",
                                type_name(element.ty)
                            ),
                        ));
                    }
                    if let Some(variable) = reader.variable(&inner, &element)? {
                        variables.push(variable);
                    }
                }
            }
            other => {
                return Err(reader.malformed(
                    element.at,
                    format!(
                        "top-level data element is {}, expected miMATRIX (14) or miCOMPRESSED (15)",
                        type_name(other)
                    ),
                ));
            }
        }
    }
    Ok(variables)
}

/// Checks the 128-byte header; returns the byte order.
fn read_header(source_name: &str, bytes: &[u8]) -> Result<Endian> {
    let name = || display_name(source_name);
    if bytes.starts_with(HDF5_SIGNATURE) || bytes.get(512..520) == Some(HDF5_SIGNATURE) {
        return Err(IoError::MatV73 {
            source_name: name(),
        });
    }
    let text = String::from_utf8_lossy(bytes.get(..116).unwrap_or(bytes));
    if text.starts_with("MATLAB 7.3") {
        return Err(IoError::MatV73 {
            source_name: name(),
        });
    }
    if !text.starts_with("MATLAB") {
        return Err(IoError::NotMat {
            source_name: name(),
            reason: "the header does not start with \"MATLAB 5.0 MAT-file\"".to_owned(),
        });
    }
    let Some(tail) = bytes.get(124..HEADER_LEN) else {
        return Err(IoError::Truncated {
            source_name: name(),
            at: MatPos {
                offset: bytes.len(),
                compressed_at: None,
            },
            what: format!(
                "the header needs {HEADER_LEN} bytes, the file has {}",
                bytes.len()
            ),
        });
    };
    let endian = match tail.get(2..4) {
        Some(b"IM") => Endian::Little,
        Some(b"MI") => Endian::Big,
        _ => {
            return Err(IoError::NotMat {
                source_name: name(),
                reason: format!(
                    "endian indicator at byte 126 is {:?}, expected \"IM\" or \"MI\"",
                    String::from_utf8_lossy(tail.get(2..).unwrap_or_default())
                ),
            });
        }
    };
    match endian.u16(arr(tail)) {
        0x0100 => Ok(endian),
        0x0200 => Err(IoError::MatV73 {
            source_name: name(),
        }),
        other => Err(IoError::NotMat {
            source_name: name(),
            reason: format!("header version is 0x{other:04x}, expected 0x0100"),
        }),
    }
}

impl Reader<'_> {
    fn name(&self) -> String {
        display_name(self.source_name)
    }

    fn malformed(&self, at: MatPos, problem: String) -> IoError {
        let problem = if self.variable.is_empty() {
            problem
        } else {
            format!("variable {:?}: {problem}", self.variable)
        };
        IoError::MalformedMat {
            source_name: self.name(),
            at,
            problem,
        }
    }

    fn truncated(&self, at: MatPos, what: String) -> IoError {
        IoError::Truncated {
            source_name: self.name(),
            at,
            what,
        }
    }

    fn unsupported(&self, at: MatPos, what: &str) -> IoError {
        let what = if self.variable.is_empty() {
            what.to_owned()
        } else {
            format!("{what} (variable {:?})", self.variable)
        };
        IoError::UnsupportedMat {
            source_name: self.name(),
            at,
            what,
        }
    }

    /// The `index`-th u32 of `bytes`.
    fn read_u32(&self, bytes: &[u8], index: usize) -> Option<u32> {
        let start = index.checked_mul(4)?;
        let b = bytes.get(start..start.checked_add(4)?)?;
        Some(self.endian.u32(arr(b)))
    }

    /// The next data element; advances the cursor past it and its padding to 8 bytes. A
    /// compressed element at the top level (`top_level`) is not padded.
    fn element<'a>(&self, cursor: &mut Cursor<'a>, top_level: bool) -> Result<Element<'a>> {
        let start = cursor.pos;
        let at = cursor.at(start);
        let tag = start
            .checked_add(8)
            .filter(|&e| e <= cursor.end)
            .and_then(|e| cursor.buf.get(start..e))
            .ok_or_else(|| {
                self.truncated(
                    at,
                    format!(
                        "a data element's 8-byte tag, {} bytes left",
                        cursor.end.saturating_sub(start)
                    ),
                )
            })?;
        let word = self.read_u32(tag, 0).unwrap_or(0);
        if word >> 16 != 0 {
            // Small element: byte count in the upper 16 bits, data in the tag's second word.
            let ty = word & 0xFFFF;
            let size = (word >> 16) as usize;
            if size > 4 {
                return Err(self.malformed(
                    at,
                    format!(
                        "small data element of {} claims {size} bytes (at most 4)",
                        type_name(ty)
                    ),
                ));
            }
            cursor.pos = start + 8;
            return Ok(Element {
                ty,
                data: tag.get(4..4 + size).unwrap_or_default(),
                data_start: start + 4,
                at,
            });
        }
        let ty = word;
        let size = self.read_u32(tag, 1).unwrap_or(0) as usize;
        if size > self.limits.element_bytes {
            return Err(too_large(
                self.source_name,
                "size of one .mat data element in bytes",
                self.limits.element_bytes,
                Some(size),
            ));
        }
        let data_start = start + 8;
        let data = data_start
            .checked_add(size)
            .filter(|&e| e <= cursor.end)
            .and_then(|e| cursor.buf.get(data_start..e))
            .ok_or_else(|| {
                self.truncated(
                    at,
                    format!(
                        "a {} element of {size} bytes, {} bytes left",
                        type_name(ty),
                        cursor.end.saturating_sub(data_start)
                    ),
                )
            })?;
        let padded = if top_level && ty == MI_COMPRESSED {
            size
        } else {
            size.div_ceil(8).saturating_mul(8)
        };
        // A missing pad after the very last element is tolerated.
        cursor.pos = data_start.saturating_add(padded).min(cursor.end);
        Ok(Element {
            ty,
            data,
            data_start,
            at,
        })
    }

    /// Inflates a compressed element, within what is left of the decompression budget.
    ///
    /// One inner element at a time: its 8-byte tag first, whose declared size is checked before
    /// any of its bytes are inflated — against the budget (refused at once: a bomb costs 8
    /// bytes of inflation, not the budget), and against what the compressed bytes could inflate
    /// to at deflate's best ratio — and then exactly that many bytes are inflated into storage
    /// reserved for them, never more. A tag that is not a matrix, is over the element limit or
    /// claims more than the stream can hold ends inflation there: the parser then refuses it
    /// with its usual message, having spent nothing on it.
    fn inflate(&mut self, element: &Element<'_>) -> Result<Vec<u8>> {
        let decompress = |e: std::io::Error| IoError::Decompress {
            source_name: self.name(),
            at: element.at,
            detail: e.to_string(),
        };
        let mut decoder = flate2::read::ZlibDecoder::new(element.data);
        let mut out: Vec<u8> = Vec::new();
        let most = element.data.len().saturating_mul(MAX_DEFLATE_RATIO);
        loop {
            let mut tag = [0u8; 8];
            let got = read_up_to(&mut decoder, &mut tag).map_err(decompress)?;
            out.extend_from_slice(tag.get(..got).unwrap_or_default());
            if got < tag.len() {
                break; // the end of the stream (or a cut tag, which the parser names)
            }
            let ty = self.endian.u32(arr(&tag));
            let size = self.endian.u32(arr(tag.get(4..).unwrap_or_default())) as usize;
            if ty != MI_MATRIX || size > self.limits.element_bytes || size > most {
                break;
            }
            let padded = size.div_ceil(8).saturating_mul(8);
            let total = self
                .inflated
                .saturating_add(out.len())
                .saturating_add(padded);
            if total > self.limits.decompressed_bytes {
                return Err(too_large(
                    self.source_name,
                    "decompressed .mat data in bytes",
                    self.limits.decompressed_bytes,
                    Some(total),
                ));
            }
            out.try_reserve_exact(padded).map_err(|_| {
                too_large(
                    self.source_name,
                    "decompressed .mat data in bytes",
                    self.limits.decompressed_bytes,
                    Some(total),
                )
            })?;
            let start = out.len();
            (&mut decoder)
                .take(padded as u64)
                .read_to_end(&mut out)
                .map_err(decompress)?;
            if out.len() - start < padded {
                break; // the stream ended inside the element (or its padding)
            }
        }
        self.inflated = self.inflated.saturating_add(out.len());
        Ok(out)
    }

    /// One top-level variable; `None` for the unnamed subsystem data MATLAB may append.
    fn variable(
        &mut self,
        cursor: &Cursor<'_>,
        element: &Element<'_>,
    ) -> Result<Option<(String, MatValue)>> {
        self.variable.clear();
        let (name, value) = self.matrix(cursor, element, 0)?;
        self.variable.clear();
        Ok((!name.is_empty()).then_some((name, value)))
    }

    /// Counts `n` more arrays against the limit.
    fn spend_arrays(&mut self, n: usize) -> Result<()> {
        self.arrays = self.arrays.saturating_add(n);
        if self.arrays > self.limits.arrays {
            return Err(too_large(
                self.source_name,
                "arrays in the .mat file",
                self.limits.arrays,
                None,
            ));
        }
        Ok(())
    }

    /// Counts `n` more decoded values against the limit.
    fn spend_values(&mut self, n: usize) -> Result<()> {
        self.values = self.values.saturating_add(n);
        if self.values > self.limits.values {
            return Err(too_large(
                self.source_name,
                "numbers and characters in the .mat file",
                self.limits.values,
                None,
            ));
        }
        Ok(())
    }

    /// An `miMATRIX` element (whose tag `outer` has just read): `(name, value)`.
    fn matrix(
        &mut self,
        outer: &Cursor<'_>,
        element: &Element<'_>,
        depth: usize,
    ) -> Result<(String, MatValue)> {
        if depth > self.limits.depth {
            return Err(too_large(
                self.source_name,
                "nesting depth of .mat cells and structs",
                self.limits.depth,
                Some(depth),
            ));
        }
        self.spend_arrays(1)?;
        if element.data.is_empty() {
            // An empty array: MATLAB writes `[]` in a cell or a field as a bare tag.
            return Ok((
                String::new(),
                MatValue::Numeric {
                    dims: vec![0, 0],
                    data: Vec::new(),
                },
            ));
        }
        let mut cursor = outer.inner(element);

        // Array flags.
        let flags = self.element(&mut cursor, false)?;
        if flags.ty != MI_UINT32 || flags.data.len() != 8 {
            return Err(self.malformed(
                flags.at,
                format!(
                    "array flags must be miUINT32 of 8 bytes, got {} of {} bytes",
                    type_name(flags.ty),
                    flags.data.len()
                ),
            ));
        }
        let flag_word = self.read_u32(flags.data, 0).unwrap_or(0);
        let class = (flag_word & 0xFF) as u8;
        let complex = flag_word & FLAG_COMPLEX != 0;

        // Dimensions.
        let dims_el = self.element(&mut cursor, false)?;
        if dims_el.ty != MI_INT32 || dims_el.data.len() % 4 != 0 || dims_el.data.len() < 8 {
            return Err(self.malformed(
                dims_el.at,
                format!(
                    "dimensions must be at least 2 miINT32 values, got {} of {} bytes",
                    type_name(dims_el.ty),
                    dims_el.data.len()
                ),
            ));
        }
        let ndims = dims_el.data.len() / 4;
        if ndims > limits::MAX_MAT_DIMS {
            return Err(too_large(
                self.source_name,
                "dimensions of one .mat array",
                limits::MAX_MAT_DIMS,
                Some(ndims),
            ));
        }
        let mut dims = Vec::with_capacity(ndims);
        for k in 0..ndims {
            let raw = self.read_u32(dims_el.data, k).unwrap_or(0).cast_signed();
            let Ok(n) = usize::try_from(raw) else {
                return Err(self.malformed(
                    dims_el.at,
                    format!("dimension {} is negative: {raw}", k + 1),
                ));
            };
            dims.push(n);
        }
        let numel = dims
            .iter()
            .try_fold(1usize, |acc, &n| acc.checked_mul(n))
            .ok_or_else(|| self.malformed(dims_el.at, format!("array size {dims:?} overflows")))?;

        // Name.
        let name_el = self.element(&mut cursor, false)?;
        if !matches!(name_el.ty, MI_INT8 | MI_UINT8 | MI_UTF8) {
            return Err(self.malformed(
                name_el.at,
                format!("array name must be miINT8, got {}", type_name(name_el.ty)),
            ));
        }
        let name = String::from_utf8_lossy(name_el.data)
            .trim_end_matches('\0')
            .to_owned();
        if depth == 0 {
            self.variable.clone_from(&name);
        }

        let here = cursor.at(cursor.pos);
        match class {
            MX_SPARSE => return Err(self.unsupported(here, "sparse arrays")),
            MX_OBJECT => return Err(self.unsupported(here, "objects")),
            MX_FUNCTION => return Err(self.unsupported(here, "function handles")),
            MX_OPAQUE => {
                return Err(self.unsupported(here, "opaque objects (e.g. string, table)"));
            }
            _ if complex => return Err(self.unsupported(here, "complex numbers")),
            _ => {}
        }

        let value = match class {
            MX_CELL => {
                self.check_count(&cursor, numel)?;
                // Each item is an array: a cell that claims more than the limit is refused
                // from its dimensions, before any item is read.
                let arrays = self.arrays.saturating_add(numel);
                if arrays > self.limits.arrays {
                    return Err(too_large(
                        self.source_name,
                        "arrays in the .mat file",
                        self.limits.arrays,
                        Some(arrays),
                    ));
                }
                let mut items = Vec::new();
                for _ in 0..numel {
                    let item = self.element(&mut cursor, false)?;
                    if item.ty != MI_MATRIX {
                        return Err(self.malformed(
                            item.at,
                            format!(
                                "a cell holds a {}, expected miMATRIX (14)",
                                type_name(item.ty)
                            ),
                        ));
                    }
                    items.push(self.matrix(&cursor, &item, depth + 1)?.1);
                }
                MatValue::Cell { dims, items }
            }
            MX_STRUCT => self.structure(&mut cursor, dims, numel, depth)?,
            MX_CHAR => {
                if cursor.is_empty() && numel == 0 {
                    MatValue::Char(String::new())
                } else {
                    let data = self.element(&mut cursor, false)?;
                    self.chars(&data, &dims, numel)?
                }
            }
            MX_DOUBLE..=MX_UINT64 => {
                let data = if cursor.is_empty() && numel == 0 {
                    Vec::new()
                } else {
                    let data = self.element(&mut cursor, false)?;
                    self.numbers(&data, numel)?
                };
                MatValue::Numeric { dims, data }
            }
            other => {
                return Err(self.malformed(here, format!("unknown array class {other}")));
            }
        };
        Ok((name, value))
    }

    /// Refuses a cell or struct that claims more items than its remaining bytes can hold (each
    /// needs at least an 8-byte tag), before anything is allocated for them.
    fn check_count(&self, cursor: &Cursor<'_>, items: usize) -> Result<()> {
        let room = cursor.end.saturating_sub(cursor.pos) / 8;
        if items > room {
            return Err(self.truncated(
                cursor.at(cursor.pos),
                format!("{items} array elements, room for at most {room}"),
            ));
        }
        Ok(())
    }

    /// The rest of a struct: field-name length, names, then one matrix per field per element.
    fn structure(
        &mut self,
        cursor: &mut Cursor<'_>,
        dims: Vec<usize>,
        numel: usize,
        depth: usize,
    ) -> Result<MatValue> {
        let len_el = self.element(cursor, false)?;
        let name_len = match (len_el.ty, self.read_u32(len_el.data, 0)) {
            (MI_INT32, Some(n)) if len_el.data.len() == 4 => n as usize,
            _ => {
                return Err(self.malformed(
                    len_el.at,
                    format!(
                        "struct field-name length must be one miINT32, got {} of {} bytes",
                        type_name(len_el.ty),
                        len_el.data.len()
                    ),
                ));
            }
        };
        let names_el = self.element(cursor, false)?;
        if !matches!(names_el.ty, MI_INT8 | MI_UINT8) {
            return Err(self.malformed(
                names_el.at,
                format!(
                    "struct field names must be miINT8, got {}",
                    type_name(names_el.ty)
                ),
            ));
        }
        let fields: Vec<String> = if name_len == 0 {
            Vec::new()
        } else {
            if names_el.data.len() % name_len != 0 {
                return Err(self.malformed(
                    names_el.at,
                    format!(
                        "{} bytes of field names is not a multiple of the name length {name_len}",
                        names_el.data.len()
                    ),
                ));
            }
            let count = names_el.data.len() / name_len;
            if count > limits::MAX_MAT_FIELDS {
                return Err(too_large(
                    self.source_name,
                    "fields of one .mat struct",
                    limits::MAX_MAT_FIELDS,
                    Some(count),
                ));
            }
            names_el
                .data
                .chunks_exact(name_len)
                .map(|chunk| {
                    let end = chunk.iter().position(|&b| b == 0).unwrap_or(chunk.len());
                    String::from_utf8_lossy(chunk.get(..end).unwrap_or_default()).into_owned()
                })
                .collect()
        };
        self.check_count(cursor, numel.saturating_mul(fields.len()))?;
        // Each element counts as an array, so that a struct without fields cannot claim a
        // billion (empty) elements for free.
        self.spend_arrays(numel)?;
        let mut items = Vec::new();
        for _ in 0..numel {
            let mut element_fields = Vec::with_capacity(fields.len());
            for field in &fields {
                let item = self.element(cursor, false)?;
                if item.ty != MI_MATRIX {
                    return Err(self.malformed(
                        item.at,
                        format!(
                            "struct field {field:?} holds a {}, expected miMATRIX (14)",
                            type_name(item.ty)
                        ),
                    ));
                }
                element_fields.push(self.matrix(cursor, &item, depth + 1)?.1);
            }
            items.push(element_fields);
        }
        Ok(MatValue::Struct {
            dims,
            fields,
            items,
        })
    }

    /// A numeric data element as `numel` f64 values.
    fn numbers(&mut self, data: &Element<'_>, numel: usize) -> Result<Vec<f64>> {
        let width = match data.ty {
            MI_INT8 | MI_UINT8 => 1,
            MI_INT16 | MI_UINT16 => 2,
            MI_INT32 | MI_UINT32 | MI_SINGLE => 4,
            MI_DOUBLE | MI_INT64 | MI_UINT64 => 8,
            other => {
                return Err(self.malformed(
                    data.at,
                    format!("numeric data of type {}", type_name(other)),
                ));
            }
        };
        let bytes = data.data;
        if !bytes.len().is_multiple_of(width) || bytes.len() / width != numel {
            return Err(self.malformed(
                data.at,
                format!(
                    "an array of {numel} elements holds {} bytes of {}",
                    bytes.len(),
                    type_name(data.ty)
                ),
            ));
        }
        self.spend_values(numel)?;
        let e = self.endian;
        let out = match data.ty {
            MI_INT8 => bytes.iter().map(|&b| f64::from(b.cast_signed())).collect(),
            MI_UINT8 => bytes.iter().map(|&b| f64::from(b)).collect(),
            MI_INT16 => bytes
                .chunks_exact(2)
                .map(|c| f64::from(e.u16(arr(c)).cast_signed()))
                .collect(),
            MI_UINT16 => bytes
                .chunks_exact(2)
                .map(|c| f64::from(e.u16(arr(c))))
                .collect(),
            MI_INT32 => bytes
                .chunks_exact(4)
                .map(|c| f64::from(e.u32(arr(c)).cast_signed()))
                .collect(),
            MI_UINT32 => bytes
                .chunks_exact(4)
                .map(|c| f64::from(e.u32(arr(c))))
                .collect(),
            MI_SINGLE => bytes
                .chunks_exact(4)
                .map(|c| f64::from(f32::from_bits(e.u32(arr(c)))))
                .collect(),
            MI_DOUBLE => bytes
                .chunks_exact(8)
                .map(|c| f64::from_bits(e.u64(arr(c))))
                .collect(),
            // 64-bit integers beyond 2^53 round to the nearest f64, as documented.
            MI_INT64 => bytes
                .chunks_exact(8)
                .map(|c| e.u64(arr(c)).cast_signed() as f64)
                .collect(),
            _ => bytes
                .chunks_exact(8)
                .map(|c| e.u64(arr(c)) as f64)
                .collect(),
        };
        Ok(out)
    }

    /// A char data element as text; the rows of a matrix joined by `'\n'`.
    fn chars(&mut self, data: &Element<'_>, dims: &[usize], numel: usize) -> Result<MatValue> {
        let e = self.endian;
        let chars: Vec<char> = match data.ty {
            MI_UINT16 | MI_UTF16 | MI_INT16 => {
                if !data.data.len().is_multiple_of(2) {
                    return Err(
                        self.malformed(data.at, "an odd number of bytes of UTF-16 text".to_owned())
                    );
                }
                let units = data.data.chunks_exact(2).map(|c| e.u16(arr(c)));
                char::decode_utf16(units)
                    .map(|c| c.unwrap_or(char::REPLACEMENT_CHARACTER))
                    .collect()
            }
            MI_UTF8 => String::from_utf8_lossy(data.data).chars().collect(),
            // Single bytes: Latin-1.
            MI_UINT8 | MI_INT8 => data.data.iter().map(|&b| char::from(b)).collect(),
            other => {
                return Err(
                    self.malformed(data.at, format!("char data of type {}", type_name(other)))
                );
            }
        };
        self.spend_values(chars.len())?;
        let rows = dims.first().copied().unwrap_or(1);
        if rows > 1 && chars.len() == numel {
            let cols = numel / rows;
            let mut text = String::with_capacity(numel + rows);
            for r in 0..rows {
                if r > 0 {
                    text.push('\n');
                }
                for c in 0..cols {
                    if let Some(&ch) = chars.get(c * rows + r) {
                        text.push(ch);
                    }
                }
            }
            Ok(MatValue::Char(text))
        } else {
            Ok(MatValue::Char(chars.into_iter().collect()))
        }
    }
}

/// A tiny MAT v5 writer for tests: builds files the reader must read, and broken ones.
#[cfg(test)]
pub(crate) mod testing {
    use std::io::Write as _;

    use super::*;

    /// An array to write.
    #[derive(Debug, Clone)]
    pub enum Arr {
        /// Numeric array of `class`, stored as data type `ty`.
        Num {
            class: u8,
            ty: u32,
            dims: Vec<usize>,
            data: Vec<f64>,
            logical: bool,
        },
        /// Char array stored as UTF-16.
        Char {
            dims: Vec<usize>,
            text: String,
        },
        Cell {
            dims: Vec<usize>,
            items: Vec<Arr>,
        },
        Struct {
            dims: Vec<usize>,
            fields: Vec<String>,
            items: Vec<Vec<Arr>>,
        },
        /// Flags, dims and name only, of `class`, with the complex flag if asked.
        Header {
            class: u8,
            complex: bool,
        },
        /// `[]` as MATLAB writes it in a cell: a bare miMATRIX tag.
        Empty,
    }

    pub fn double(dims: &[usize], data: &[f64]) -> Arr {
        Arr::Num {
            class: MX_DOUBLE,
            ty: MI_DOUBLE,
            dims: dims.to_vec(),
            data: data.to_vec(),
            logical: false,
        }
    }

    pub fn cell(dims: &[usize], items: &[Arr]) -> Arr {
        Arr::Cell {
            dims: dims.to_vec(),
            items: items.to_vec(),
        }
    }

    pub fn structure(dims: &[usize], fields: &[&str], items: &[Vec<Arr>]) -> Arr {
        Arr::Struct {
            dims: dims.to_vec(),
            fields: fields.iter().map(|f| (*f).to_owned()).collect(),
            items: items.to_vec(),
        }
    }

    /// A 1 × 1 struct.
    pub fn empty_struct_row(fields: &[&str], values: &[Arr]) -> Arr {
        structure(&[1, 1], fields, &[values.to_vec()])
    }

    /// Writes a file variable by variable.
    #[derive(Debug)]
    pub struct MatWriter {
        pub endian: Endian,
        pub body: Vec<u8>,
    }

    impl MatWriter {
        pub fn little() -> Self {
            Self {
                endian: Endian::Little,
                body: Vec::new(),
            }
        }

        pub fn big() -> Self {
            Self {
                endian: Endian::Big,
                body: Vec::new(),
            }
        }

        pub fn u32(&self, v: u32) -> [u8; 4] {
            match self.endian {
                Endian::Little => v.to_le_bytes(),
                Endian::Big => v.to_be_bytes(),
            }
        }

        /// The 128-byte header.
        pub fn header(&self) -> Vec<u8> {
            let mut h = b"MATLAB 5.0 MAT-file, written by the vap-io tests".to_vec();
            h.resize(116, b' ');
            h.extend_from_slice(&[0; 8]);
            match self.endian {
                Endian::Little => h.extend_from_slice(&[0x00, 0x01, b'I', b'M']),
                Endian::Big => h.extend_from_slice(&[0x01, 0x00, b'M', b'I']),
            }
            h
        }

        /// A tag.
        pub fn tag(&self, ty: u32, size: usize) -> Vec<u8> {
            let mut out = self.u32(ty).to_vec();
            out.extend_from_slice(&self.u32(size as u32));
            out
        }

        /// A data element: small form for ≤ 4 bytes, else tag, data and padding.
        pub fn element(&self, ty: u32, data: &[u8]) -> Vec<u8> {
            if !data.is_empty() && data.len() <= 4 {
                let mut out = self.u32(((data.len() as u32) << 16) | ty).to_vec();
                let mut four = data.to_vec();
                four.resize(4, 0);
                out.extend_from_slice(&four);
                return out;
            }
            let mut out = self.tag(ty, data.len());
            out.extend_from_slice(data);
            out.resize(8 + data.len().div_ceil(8) * 8, 0);
            out
        }

        fn encode(&self, ty: u32, data: &[f64]) -> Vec<u8> {
            let big = self.endian == Endian::Big;
            let mut out = Vec::new();
            for &v in data {
                let bytes: Vec<u8> = match (ty, big) {
                    (MI_INT8, _) => vec![(v as i8).cast_unsigned()],
                    (MI_UINT8, _) => vec![v as u8],
                    (MI_INT16, false) => (v as i16).to_le_bytes().to_vec(),
                    (MI_INT16, true) => (v as i16).to_be_bytes().to_vec(),
                    (MI_UINT16, false) => (v as u16).to_le_bytes().to_vec(),
                    (MI_UINT16, true) => (v as u16).to_be_bytes().to_vec(),
                    (MI_INT32, false) => (v as i32).to_le_bytes().to_vec(),
                    (MI_INT32, true) => (v as i32).to_be_bytes().to_vec(),
                    (MI_UINT32, false) => (v as u32).to_le_bytes().to_vec(),
                    (MI_UINT32, true) => (v as u32).to_be_bytes().to_vec(),
                    (MI_SINGLE, false) => (v as f32).to_le_bytes().to_vec(),
                    (MI_SINGLE, true) => (v as f32).to_be_bytes().to_vec(),
                    (MI_INT64, false) => (v as i64).to_le_bytes().to_vec(),
                    (MI_INT64, true) => (v as i64).to_be_bytes().to_vec(),
                    (MI_UINT64, false) => (v as u64).to_le_bytes().to_vec(),
                    (MI_UINT64, true) => (v as u64).to_be_bytes().to_vec(),
                    (_, false) => v.to_le_bytes().to_vec(),
                    (_, true) => v.to_be_bytes().to_vec(),
                };
                out.extend_from_slice(&bytes);
            }
            out
        }

        fn prefix(&self, class: u8, flags: u32, dims: &[usize], name: &str) -> Vec<u8> {
            let mut body = self.tag(MI_UINT32, 8);
            body.extend_from_slice(&self.u32(u32::from(class) | flags));
            body.extend_from_slice(&self.u32(0));
            let dims: Vec<u8> = dims.iter().flat_map(|&d| self.u32(d as u32)).collect();
            body.extend(self.element(MI_INT32, &dims));
            body.extend(self.element(MI_INT8, name.as_bytes()));
            body
        }

        /// An miMATRIX element for `arr` named `name`.
        pub fn matrix(&self, name: &str, arr: &Arr) -> Vec<u8> {
            let body = match arr {
                Arr::Empty => return self.tag(MI_MATRIX, 0),
                Arr::Num {
                    class,
                    ty,
                    dims,
                    data,
                    logical,
                } => {
                    let flags = if *logical { 0x0200 } else { 0 };
                    let mut body = self.prefix(*class, flags, dims, name);
                    body.extend(self.element(*ty, &self.encode(*ty, data)));
                    body
                }
                Arr::Char { dims, text } => {
                    let mut body = self.prefix(MX_CHAR, 0, dims, name);
                    let units: Vec<f64> = text.encode_utf16().map(f64::from).collect();
                    body.extend(self.element(MI_UINT16, &self.encode(MI_UINT16, &units)));
                    body
                }
                Arr::Cell { dims, items } => {
                    let mut body = self.prefix(MX_CELL, 0, dims, name);
                    for item in items {
                        body.extend(self.matrix("", item));
                    }
                    body
                }
                Arr::Struct {
                    dims,
                    fields,
                    items,
                } => {
                    let mut body = self.prefix(MX_STRUCT, 0, dims, name);
                    let len = fields.iter().map(|f| f.len() + 1).max().unwrap_or(1);
                    body.extend(self.element(MI_INT32, &self.u32(len as u32)));
                    let mut names = Vec::new();
                    for f in fields {
                        let mut bytes = f.as_bytes().to_vec();
                        bytes.resize(len, 0);
                        names.extend(bytes);
                    }
                    body.extend(self.element(MI_INT8, &names));
                    for element in items {
                        for value in element {
                            body.extend(self.matrix("", value));
                        }
                    }
                    body
                }
                Arr::Header { class, complex } => {
                    let flags = if *complex { FLAG_COMPLEX } else { 0 };
                    let mut body = self.prefix(*class, flags, &[1, 1], name);
                    body.extend(self.element(MI_DOUBLE, &self.encode(MI_DOUBLE, &[1.0])));
                    body
                }
            };
            self.element(MI_MATRIX, &body)
        }

        /// zlib-compresses `data`.
        pub fn zlib(data: &[u8]) -> Vec<u8> {
            let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
            z.write_all(data).unwrap();
            z.finish().unwrap()
        }

        /// Appends a variable, compressed (miCOMPRESSED, unpadded) or not.
        pub fn variable(&mut self, name: &str, arr: &Arr, compressed: bool) {
            let matrix = self.matrix(name, arr);
            if compressed {
                let z = Self::zlib(&matrix);
                self.body.extend(self.tag(MI_COMPRESSED, z.len()));
                self.body.extend(z);
            } else {
                self.body.extend(matrix);
            }
        }

        /// Appends raw bytes after the header.
        pub fn raw(&mut self, bytes: &[u8]) {
            self.body.extend_from_slice(bytes);
        }

        /// Header and body.
        pub fn finish(&self) -> Vec<u8> {
            let mut out = self.header();
            out.extend_from_slice(&self.body);
            out
        }
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::testing::*;
    use super::*;

    fn sample_file(w: &mut MatWriter, compressed: bool) {
        let s = structure(
            &[1, 2],
            &["pos", "label"],
            &[
                vec![
                    double(&[2, 3], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]),
                    Arr::Char {
                        dims: vec![1, 5],
                        text: "first".to_owned(),
                    },
                ],
                vec![Arr::Empty, cell(&[1, 1], &[double(&[1, 1], &[-0.5])])],
            ],
        );
        w.variable("s", &s, compressed);
        w.variable(
            "c",
            &cell(&[2, 1], &[double(&[1, 1], &[7.0]), Arr::Empty]),
            compressed,
        );
    }

    fn check_sample(vars: &[(String, MatValue)]) {
        assert_eq!(vars.len(), 2, "{vars:?}");
        let (name, s) = &vars[0];
        assert_eq!(name, "s");
        assert_eq!(s.dims(), [1, 2]);
        assert_eq!(
            s.field(0, "pos"),
            Some(&MatValue::Numeric {
                dims: vec![2, 3],
                data: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
            })
        );
        assert_eq!(
            s.field(0, "label"),
            Some(&MatValue::Char("first".to_owned()))
        );
        assert_eq!(
            s.field(1, "pos"),
            Some(&MatValue::Numeric {
                dims: vec![0, 0],
                data: vec![]
            })
        );
        assert_eq!(
            s.field(1, "label"),
            Some(&MatValue::Cell {
                dims: vec![1, 1],
                items: vec![MatValue::Numeric {
                    dims: vec![1, 1],
                    data: vec![-0.5]
                }]
            })
        );
        assert_eq!(s.field(2, "pos"), None);
        assert_eq!(s.field(0, "nope"), None);
        let (name, c) = &vars[1];
        assert_eq!(name, "c");
        assert!(matches!(c, MatValue::Cell { dims, items } if dims == &[2, 1] && items.len() == 2));
    }

    #[test]
    fn reads_struct_and_cell_uncompressed_compressed_and_big_endian() {
        for (mut w, compressed) in [
            (MatWriter::little(), false),
            (MatWriter::little(), true),
            (MatWriter::big(), false),
            (MatWriter::big(), true),
        ] {
            sample_file(&mut w, compressed);
            let vars = read_mat("s.mat", &w.finish()).unwrap();
            check_sample(&vars);
        }
    }

    #[test]
    fn converts_every_numeric_class_and_char_matrix() {
        for endian in [MatWriter::little(), MatWriter::big()] {
            let mut w = endian;
            let classes = [
                (7, MI_SINGLE, vec![1.5, -2.25]),
                (8, MI_INT8, vec![-128.0, 127.0]),
                (9, MI_UINT8, vec![0.0, 255.0]),
                (10, MI_INT16, vec![-32768.0, 5.0]),
                (11, MI_UINT16, vec![65535.0, 1.0]),
                (12, MI_INT32, vec![-2147483648.0, 3.0]),
                (13, MI_UINT32, vec![4294967295.0, 0.0]),
                (14, MI_INT64, vec![-9007199254740992.0, 1.0]),
                (15, MI_UINT64, vec![18446744073709551615.0, 2.0]),
                // A double stored as bytes, as MATLAB does for small integers.
                (6, MI_UINT8, vec![3.0, 200.0]),
            ];
            for (i, (class, ty, data)) in classes.iter().enumerate() {
                let arr = Arr::Num {
                    class: *class,
                    ty: *ty,
                    dims: vec![1, 2],
                    data: data.clone(),
                    logical: false,
                };
                w.variable(&format!("v{i}"), &arr, i % 2 == 0);
            }
            let logical = Arr::Num {
                class: 9,
                ty: MI_UINT8,
                dims: vec![1, 3],
                data: vec![1.0, 0.0, 1.0],
                logical: true,
            };
            w.variable("flags", &logical, false);
            // 2 × 3 char matrix, column-major: rows "abc" and "def".
            w.variable(
                "text",
                &Arr::Char {
                    dims: vec![2, 3],
                    text: "adbecf".to_owned(),
                },
                false,
            );
            let vars = read_mat("n.mat", &w.finish()).unwrap();
            for (i, (_, _, data)) in classes.iter().enumerate() {
                assert_eq!(
                    vars[i].1,
                    MatValue::Numeric {
                        dims: vec![1, 2],
                        data: data.clone()
                    },
                    "class {i}"
                );
            }
            assert_eq!(
                vars[classes.len()].1,
                MatValue::Numeric {
                    dims: vec![1, 3],
                    data: vec![1.0, 0.0, 1.0]
                }
            );
            assert_eq!(
                vars[classes.len() + 1].1,
                MatValue::Char("abc\ndef".to_owned())
            );
        }
    }

    fn name() -> String {
        "h.mat".to_owned()
    }

    #[test]
    fn truncated_header() {
        let err = read_mat("h.mat", b"MATLAB 5.0 MAT-file, Platform").unwrap_err();
        assert_eq!(
            err,
            IoError::Truncated {
                source_name: name(),
                at: MatPos {
                    offset: 29,
                    compressed_at: None
                },
                what: "the header needs 128 bytes, the file has 29".to_owned()
            }
        );
        assert_eq!(
            err.to_string(),
            "h.mat: truncated at byte 29: the header needs 128 bytes, the file has 29"
        );
        assert!(matches!(
            read_mat("h.mat", b"PK\x03\x04"),
            Err(IoError::NotMat { .. })
        ));
        assert!(matches!(
            read_mat("h.mat", b""),
            Err(IoError::NotMat { .. })
        ));
    }

    #[test]
    fn wrong_endian_indicator_and_version() {
        let mut bytes = MatWriter::little().finish();
        bytes[126] = b'X';
        bytes[127] = b'Y';
        let err = read_mat("h.mat", &bytes).unwrap_err();
        assert_eq!(
            err,
            IoError::NotMat {
                source_name: name(),
                reason: "endian indicator at byte 126 is \"XY\", expected \"IM\" or \"MI\""
                    .to_owned()
            }
        );
        let mut bytes = MatWriter::little().finish();
        bytes[124] = 0x07;
        let err = read_mat("h.mat", &bytes).unwrap_err();
        assert!(
            matches!(&err, IoError::NotMat { reason, .. } if reason.contains("0x0107")),
            "{err}"
        );
    }

    #[test]
    fn v73_is_refused() {
        let mut bytes = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, HDF5 schema 1.00".to_vec();
        bytes.resize(116, b' ');
        bytes.extend_from_slice(&[0; 8]);
        bytes.extend_from_slice(&[0x00, 0x02, b'I', b'M']);
        bytes.resize(512, 0);
        bytes.extend_from_slice(HDF5_SIGNATURE);
        let err = read_mat("v73.mat", &bytes).unwrap_err();
        assert_eq!(
            err,
            IoError::MatV73 {
                source_name: "v73.mat".to_owned()
            }
        );
        assert!(err.to_string().contains("save -v7"));
        // Version 0x0200 alone says so too.
        let mut bytes = MatWriter::little().finish();
        bytes[124] = 0x00;
        bytes[125] = 0x02;
        assert!(matches!(
            read_mat("h.mat", &bytes),
            Err(IoError::MatV73 { .. })
        ));
    }

    #[test]
    fn tag_size_beyond_end() {
        let mut w = MatWriter::little();
        let tag = w.tag(MI_MATRIX, 1000);
        w.raw(&tag);
        w.raw(&[0; 16]);
        let err = read_mat("h.mat", &w.finish()).unwrap_err();
        assert_eq!(
            err,
            IoError::Truncated {
                source_name: name(),
                at: MatPos {
                    offset: 128,
                    compressed_at: None
                },
                what: "a miMATRIX (14) element of 1000 bytes, 16 bytes left".to_owned()
            }
        );
        // A tag cut in half.
        let mut w = MatWriter::little();
        w.raw(&[14, 0, 0, 0, 1]);
        let err = read_mat("h.mat", &w.finish()).unwrap_err();
        assert!(matches!(err, IoError::Truncated { .. }), "{err}");
    }

    #[test]
    fn element_size_over_limit() {
        let mut w = MatWriter::little();
        let tag = w.tag(MI_MATRIX, u32::MAX as usize);
        w.raw(&tag);
        let err = read_mat("h.mat", &w.finish()).unwrap_err();
        assert_eq!(
            err,
            IoError::TooLarge {
                source_name: name(),
                what: "size of one .mat data element in bytes",
                limit: limits::MAX_MAT_ELEMENT_BYTES as u64,
                got: Some(u64::from(u32::MAX))
            }
        );
    }

    /// A compressed variable whose stream inflates to `tail` after `head`.
    fn compressed(w: &mut MatWriter, head: &[u8], tail: &[u8]) {
        let mut stream = head.to_vec();
        stream.extend_from_slice(tail);
        let z = MatWriter::zlib(&stream);
        let tag = w.tag(MI_COMPRESSED, z.len());
        w.raw(&tag);
        w.raw(&z);
    }

    #[test]
    fn a_bomb_of_zeros_is_refused_from_its_first_tag() {
        // 1 MiB of zeros: the first inflated tag is no matrix, and nothing more is inflated.
        let mut w = MatWriter::little();
        compressed(&mut w, &[], &vec![0u8; 1 << 20]);
        let mut reader_limits = MatLimits::DEFAULT;
        reader_limits.decompressed_bytes = 64 * 1024;
        let err = read_mat_with("bomb.mat", &w.finish(), &reader_limits).unwrap_err();
        assert!(
            matches!(&err, IoError::MalformedMat { problem, .. }
                if problem.contains("compressed data holds a unknown type 0")),
            "{err}"
        );
    }

    #[test]
    fn a_matrix_declared_over_the_budget_is_refused_before_it_is_inflated() {
        // The tag declares 1 MiB of matrix: over a 64 KiB budget, refused from the tag, with the
        // size it would reach.
        let mut w = MatWriter::little();
        let tag = w.tag(MI_MATRIX, 1 << 20);
        compressed(&mut w, &tag, &vec![0u8; 1 << 20]);
        let mut reader_limits = MatLimits::DEFAULT;
        reader_limits.decompressed_bytes = 64 * 1024;
        let err = read_mat_with("bomb.mat", &w.finish(), &reader_limits).unwrap_err();
        assert_eq!(
            err,
            IoError::TooLarge {
                source_name: "bomb.mat".to_owned(),
                what: "decompressed .mat data in bytes",
                limit: 64 * 1024,
                got: Some(8 + (1 << 20)),
            }
        );
        assert_eq!(
            err.to_string(),
            "bomb.mat: too large: decompressed .mat data in bytes over the limit of 65536: 1048584"
        );
        // Through the public limits, the same.
        let small = limits::Limits {
            mat_decompressed_bytes: 64 * 1024,
            ..limits::Limits::DEFAULT
        };
        assert_eq!(
            read_mat_within("bomb.mat", &w.finish(), &small).unwrap_err(),
            err
        );
    }

    #[test]
    fn a_tag_claiming_more_than_the_stream_can_hold_reserves_nothing() {
        // 200 MB claimed from a few compressed bytes: deflate cannot inflate that much from so
        // little, so the tag alone is read, and the parser says the data is missing.
        let mut w = MatWriter::little();
        let tag = w.tag(MI_MATRIX, 200_000_000);
        compressed(&mut w, &tag, &[]);
        let err = read_mat("lie.mat", &w.finish()).unwrap_err();
        assert!(
            matches!(&err, IoError::Truncated { what, .. }
                if what.contains("of 200000000 bytes, 0 bytes left")),
            "{err}"
        );
    }

    #[test]
    fn inflation_stops_at_the_declared_size() {
        // A valid variable followed, inside the same stream, by a megabyte of zeros: the
        // variable is read, and the zeros are refused from their first tag.
        let mut w = MatWriter::little();
        let matrix = w.matrix("a", &double(&[1, 2], &[1.0, 2.0]));
        compressed(&mut w, &matrix, &vec![0u8; 1 << 20]);
        let mut reader_limits = MatLimits::DEFAULT;
        reader_limits.decompressed_bytes = matrix.len() + 8;
        let err = read_mat_with("two.mat", &w.finish(), &reader_limits).unwrap_err();
        assert!(
            matches!(&err, IoError::MalformedMat { problem, .. }
                if problem.contains("compressed data holds a unknown type 0")),
            "{err}"
        );
        // Without the trailing zeros, the variable reads.
        let mut w = MatWriter::little();
        compressed(&mut w, &matrix, &[]);
        let vars = read_mat_with("one.mat", &w.finish(), &reader_limits).unwrap();
        assert_eq!(
            vars,
            [(
                "a".to_owned(),
                MatValue::Numeric {
                    dims: vec![1, 2],
                    data: vec![1.0, 2.0]
                }
            )]
        );
    }

    #[test]
    fn a_cell_of_more_items_than_the_array_limit_is_refused_from_its_dims() {
        let items = vec![Arr::Empty; 20];
        let mut w = MatWriter::little();
        w.variable("demos", &cell(&[1, 20], &items), false);
        let mut reader_limits = MatLimits::DEFAULT;
        reader_limits.arrays = 10;
        let err = read_mat_with("cells.mat", &w.finish(), &reader_limits).unwrap_err();
        assert_eq!(
            err,
            IoError::TooLarge {
                source_name: "cells.mat".to_owned(),
                what: "arrays in the .mat file",
                limit: 10,
                got: Some(21),
            }
        );
    }

    #[test]
    fn corrupt_compressed_data() {
        let mut w = MatWriter::little();
        let tag = w.tag(MI_COMPRESSED, 8);
        w.raw(&tag);
        w.raw(b"notzlib!");
        let err = read_mat("h.mat", &w.finish()).unwrap_err();
        assert!(
            matches!(&err, IoError::Decompress { at, .. } if at.offset == 128),
            "{err}"
        );
    }

    #[test]
    fn nesting_too_deep() {
        let mut arr = double(&[1, 1], &[1.0]);
        for _ in 0..40 {
            arr = cell(&[1, 1], &[arr]);
        }
        let mut w = MatWriter::little();
        w.variable("deep", &arr, true);
        let err = read_mat("h.mat", &w.finish()).unwrap_err();
        assert_eq!(
            err,
            IoError::TooLarge {
                source_name: name(),
                what: "nesting depth of .mat cells and structs",
                limit: limits::MAX_MAT_DEPTH as u64,
                got: Some(limits::MAX_MAT_DEPTH as u64 + 1)
            }
        );
        // Up to the limit is fine.
        let mut arr = double(&[1, 1], &[1.0]);
        for _ in 0..limits::MAX_MAT_DEPTH {
            arr = cell(&[1, 1], &[arr]);
        }
        let mut w = MatWriter::little();
        w.variable("deep", &arr, false);
        assert!(read_mat("h.mat", &w.finish()).is_ok());
    }

    #[test]
    fn complex_sparse_objects_unsupported() {
        for (class, complex, what) in [
            (MX_DOUBLE, true, "complex numbers"),
            (MX_SPARSE, false, "sparse arrays"),
            (MX_OBJECT, false, "objects"),
            (MX_FUNCTION, false, "function handles"),
        ] {
            let mut w = MatWriter::little();
            w.variable("z", &Arr::Header { class, complex }, false);
            let err = read_mat("h.mat", &w.finish()).unwrap_err();
            match &err {
                IoError::UnsupportedMat { what: got, .. } => {
                    assert_eq!(got, &format!("{what} (variable \"z\")"));
                }
                other => panic!("{class}: {other:?}"),
            }
        }
        let mut w = MatWriter::little();
        w.variable(
            "z",
            &Arr::Header {
                class: MX_DOUBLE,
                complex: true,
            },
            false,
        );
        let err = read_mat("h.mat", &w.finish()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "h.mat: byte 176: unsupported in .mat files: complex numbers (variable \"z\")"
        );
    }

    #[test]
    fn malformed_elements() {
        // A top-level element that is not a matrix.
        let mut w = MatWriter::little();
        let e = w.element(MI_DOUBLE, &[0; 8]);
        w.raw(&e);
        let err = read_mat("h.mat", &w.finish()).unwrap_err();
        assert_eq!(
            err,
            IoError::MalformedMat {
                source_name: name(),
                at: MatPos {
                    offset: 128,
                    compressed_at: None
                },
                problem: "top-level data element is miDOUBLE (9), expected miMATRIX (14) or miCOMPRESSED (15)".to_owned()
            }
        );
        // Data that does not match the dimensions, inside a compressed element.
        let mut w = MatWriter::little();
        let arr = Arr::Num {
            class: MX_DOUBLE,
            ty: MI_DOUBLE,
            dims: vec![2, 2],
            data: vec![1.0, 2.0, 3.0],
            logical: false,
        };
        w.variable("m", &arr, true);
        let err = read_mat("h.mat", &w.finish()).unwrap_err();
        match &err {
            IoError::MalformedMat { at, problem, .. } => {
                assert_eq!(at.compressed_at, Some(128));
                assert_eq!(
                    problem,
                    "variable \"m\": an array of 4 elements holds 24 bytes of miDOUBLE (9)"
                );
            }
            other => panic!("{other:?}"),
        }
        assert!(
            err.to_string()
                .contains("of the data decompressed from the element at byte 128")
        );
        // A cell claiming a billion items in a few bytes.
        let mut w = MatWriter::little();
        w.variable("c", &cell(&[1, 1_000_000_000], &[]), false);
        let err = read_mat("h.mat", &w.finish()).unwrap_err();
        assert!(
            matches!(&err, IoError::Truncated { what, .. } if what.contains("1000000000 array elements")),
            "{err}"
        );
    }

    #[test]
    fn struct_without_fields_cannot_claim_a_billion_elements() {
        let mut w = MatWriter::little();
        w.variable("s", &structure(&[1, 1_000_000_000], &[], &[]), false);
        let err = read_mat("h.mat", &w.finish()).unwrap_err();
        assert_eq!(
            err,
            IoError::TooLarge {
                source_name: name(),
                what: "arrays in the .mat file",
                limit: limits::MAX_MAT_ARRAYS as u64,
                got: None
            }
        );
        // A few are fine.
        let mut w = MatWriter::little();
        w.variable("s", &structure(&[1, 3], &[], &[]), false);
        let vars = read_mat("h.mat", &w.finish()).unwrap();
        assert!(
            matches!(&vars[0].1, MatValue::Struct { items, fields, .. } if items.len() == 3 && fields.is_empty())
        );
    }

    #[test]
    fn value_limit() {
        let mut w = MatWriter::little();
        w.variable("a", &double(&[1, 10], &[0.0; 10]), false);
        w.variable("b", &double(&[1, 10], &[0.0; 10]), false);
        let limits = MatLimits {
            values: 15,
            ..MatLimits::DEFAULT
        };
        let err = read_mat_with("h.mat", &w.finish(), &limits).unwrap_err();
        assert!(
            matches!(
                err,
                IoError::TooLarge {
                    what: "numbers and characters in the .mat file",
                    limit: 15,
                    ..
                }
            ),
            "{err}"
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// Truncating or corrupting a valid file gives an error or a value, never a panic.
        #[test]
        fn hostile_bytes_never_panic(
            compressed in any::<bool>(),
            big in any::<bool>(),
            cut in 0usize..2000,
            flips in proptest::collection::vec((0usize..2000, any::<u8>()), 0..6),
        ) {
            let mut w = if big { MatWriter::big() } else { MatWriter::little() };
            sample_file(&mut w, compressed);
            let mut bytes = w.finish();
            for (at, byte) in flips {
                let n = bytes.len();
                bytes[at % n] = byte;
            }
            bytes.truncate(cut.max(120));
            let _ = read_mat("fuzz.mat", &bytes);
        }
    }
}
