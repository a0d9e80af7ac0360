//! The PyO3 bindings: the module `vap`.
//!
//! Every function converts its arguments (numpy's `asarray` to float64, so lists, float32 and
//! non-contiguous views all work), releases the GIL around the numerics (`Python::detach`),
//! and turns every [`ApiError`] into `ValueError` with its one-line message. Arrays come back
//! as new float64 numpy arrays, one row per sample or point.

use std::path::PathBuf;
use std::sync::OnceLock;

use nalgebra::DMatrix;
use numpy::ndarray::{Array1, Array2, Array3, Ix1, Ix2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyString, PyTuple};
use vap_core::dmp::{Dmp, DmpParams, RolloutOptions};
use vap_core::periodic::PeriodicEncoding;
use vap_core::rotation::Orientation;
use vap_core::{Demonstration, Encoding, ErrorMeasures, Real};
use vap_io::VapDocument;
use vap_io::encoded::{encoding_of, periodic_of};

use crate::error::ApiError;
use crate::fit::{self, CloneOutcome, Fitted};
use crate::load as loader;
use crate::options::{DeltaChoice, PeriodChoice, Settings};
use crate::periodic::{self as periodic_fit, PeriodSource};

/// `ValueError` with the one-line message.
fn value_error(e: &ApiError) -> PyErr {
    PyValueError::new_err(e.one_line())
}

/// `Result` of the bindings: a message already turned into `ValueError`.
type PyRes<T> = PyResult<T>;

trait OrRaise<T> {
    fn or_raise(self) -> PyRes<T>;
}

impl<T> OrRaise<T> for crate::Result<T> {
    fn or_raise(self) -> PyRes<T> {
        self.map_err(|e| value_error(&e))
    }
}

fn argument(msg: impl Into<String>) -> PyErr {
    value_error(&ApiError::Argument(msg.into()))
}

// ----- arguments -----

/// `obj` as a float64 numpy array (numpy.asarray), or `ValueError` naming `what`.
fn float_array<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyRes<Bound<'py, PyArrayDyn<f64>>> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let not_numbers = |e: PyErr| {
        value_error(&ApiError::other(
            what,
            format!("must be an array of numbers: {e}"),
        ))
    };
    // Real numbers only: numpy would drop an imaginary part (with a warning) and turn text
    // into numbers where it can.
    let as_is = np.call_method1("asarray", (obj,)).map_err(not_numbers)?;
    let kind: String = as_is.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "b" | "i" | "u" | "f") {
        let dtype = as_is.getattr("dtype")?.str()?.to_string();
        return Err(value_error(&ApiError::other(
            what,
            format!("must be an array of real numbers, got dtype {dtype}"),
        )));
    }
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", np.getattr("float64")?)?;
    let arr = np
        .call_method("asarray", (&as_is,), Some(&kwargs))
        .map_err(|e| {
            value_error(&ApiError::other(
                what,
                format!("must be an array of numbers: {e}"),
            ))
        })?;
    arr.cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| value_error(&ApiError::other(what, "must be an array of numbers")))
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Samples as the core's d × m matrix from an (m, d) array (or (m,) for one dim).
fn samples_arg(obj: &Bound<'_, PyAny>, what: &str) -> PyRes<DMatrix<Real>> {
    let arr = float_array(obj, what)?;
    let ro = arr.readonly();
    let view = ro.as_array();
    match view.ndim() {
        1 => {
            let v = view
                .into_dimensionality::<Ix1>()
                .map_err(|e| argument(format!("{what}: {e}")))?;
            Ok(DMatrix::from_fn(1, v.len(), |_, j| v[j]))
        }
        2 => {
            let v = view
                .into_dimensionality::<Ix2>()
                .map_err(|e| argument(format!("{what}: {e}")))?;
            let (m, d) = v.dim();
            Ok(DMatrix::from_fn(d, m, |c, j| v[[j, c]]))
        }
        _ => Err(value_error(&ApiError::other(
            what,
            format!(
                "must be a 2-D array (m samples × d dims), got shape {}",
                shape_text(arr.shape())
            ),
        ))),
    }
}

/// A 1-D array of numbers (times, a point).
fn vector_arg(obj: &Bound<'_, PyAny>, what: &str) -> PyRes<Vec<Real>> {
    let arr = float_array(obj, what)?;
    if arr.ndim() != 1 {
        return Err(value_error(&ApiError::other(
            what,
            format!("must be a 1-D array, got shape {}", shape_text(arr.shape())),
        )));
    }
    let ro = arr.readonly();
    Ok(ro.as_array().iter().copied().collect())
}

/// A whole number argument; the messages are the command line's (`order must be a whole
/// number from 1 to 1000: …`, `… got 0`), `max` the largest allowed.
fn whole_arg(obj: &Bound<'_, PyAny>, what: &str, max: usize) -> PyRes<i64> {
    let text = obj.str().map(|s| s.to_string()).unwrap_or_default();
    // Integers are what has `__index__` (int, numpy's integers); bool has it too, but
    // `order=True` is a mistake rather than 1.
    let integral = !obj.is_instance_of::<PyBool>() && obj.hasattr("__index__").unwrap_or(false);
    if !integral {
        return Err(argument(format!(
            "{what} must be a whole number from 1 to {max}: {text}"
        )));
    }
    // An integer beyond i64 is out of range whatever the range.
    obj.extract::<i64>()
        .map_err(|_| argument(format!("{what} must be from 1 to {max}, got {text}")))
}

/// `delta=`: `"auto"`, a number, or a number written as text.
fn delta_arg(obj: &Bound<'_, PyAny>) -> PyRes<DeltaChoice> {
    if let Ok(s) = obj.cast::<PyString>() {
        return DeltaChoice::parse(&s.to_string()).or_raise();
    }
    if obj.is_instance_of::<PyBool>() {
        return Err(argument(format!(
            "delta must be `auto` or a positive number: {obj}"
        )));
    }
    match obj.extract::<f64>() {
        Ok(d) => DeltaChoice::fixed(d).or_raise(),
        Err(_) => Err(argument(format!(
            "delta must be `auto` or a positive number: {}",
            obj.repr().map(|r| r.to_string()).unwrap_or_default()
        ))),
    }
}

/// `period=`: None (the whole recording is one cycle), `"auto"`, a number of seconds, or a
/// number written as text.
fn period_arg(obj: Option<&Bound<'_, PyAny>>) -> PyRes<PeriodChoice> {
    let Some(obj) = obj else {
        return Ok(PeriodChoice::Whole);
    };
    if let Ok(s) = obj.cast::<PyString>() {
        return PeriodChoice::parse(&s.to_string()).or_raise();
    }
    let not_a_period = || {
        argument(format!(
            "period must be `auto` or a number of seconds: {}",
            obj.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    };
    if obj.is_instance_of::<PyBool>() {
        return Err(not_a_period());
    }
    match obj.extract::<f64>() {
        Ok(p) => PeriodChoice::given(p).or_raise(),
        Err(_) => Err(not_a_period()),
    }
}

/// `derivatives=`: 0, 1 or 2.
fn derivatives_arg(k: i64) -> PyRes<u8> {
    u8::try_from(k)
        .ok()
        .filter(|k| *k <= 2)
        .ok_or_else(|| argument(format!("derivatives must be 0, 1 or 2, got {k}")))
}

/// The bytes of a document given as str or bytes.
fn document_bytes(text: &Bound<'_, PyAny>, name: &str) -> PyRes<Vec<u8>> {
    if let Ok(s) = text.extract::<String>() {
        Ok(s.into_bytes())
    } else if let Ok(b) = text.extract::<Vec<u8>>() {
        Ok(b)
    } else {
        Err(argument(format!(
            "{name}: a document is JSON text (str or bytes)"
        )))
    }
}

/// Default dim names: x, y, z for up to three dims, else x1 … xd.
fn default_dims(d: usize) -> Vec<String> {
    if d <= 3 {
        ["x", "y", "z"][..d]
            .iter()
            .map(|s| (*s).to_owned())
            .collect()
    } else {
        (1..=d).map(|k| format!("x{k}")).collect()
    }
}

/// A demonstration from arrays: X (m, d), the times (given, at a rate, or uniform on
/// [0, 1] s), dim names and a name.
fn demo_from_arrays(
    x: &Bound<'_, PyAny>,
    t: Option<&Bound<'_, PyAny>>,
    rate: Option<f64>,
    dims: Option<Vec<String>>,
    name: Option<String>,
) -> PyRes<Demonstration> {
    let f = samples_arg(x, "X")?;
    let m = f.ncols();
    let times = match (t, rate) {
        (Some(_), Some(_)) => return Err(argument("give t or rate, not both")),
        (Some(t), None) => {
            let times = vector_arg(t, "t")?;
            if times.len() != m {
                return Err(value_error(&ApiError::other(
                    "t",
                    format!("has {} times but X has {m} samples (rows)", times.len()),
                )));
            }
            times
        }
        (None, Some(r)) => {
            if !(r.is_finite() && r > 0.0) {
                return Err(argument(format!(
                    "sample rate must be a positive number of Hz: {}",
                    crate::error::num(r)
                )));
            }
            (0..m).map(|j| j as Real / r).collect()
        }
        (None, None) => vap_core::demo::uniform_grid(m),
    };
    // NaN and unsorted times first, with the core's message; then a span beyond f64.
    vap_core::demo::check_times(&times).map_err(|e| {
        let about = if t.is_some() { "t" } else { "rate" };
        value_error(&ApiError::core(about, e))
    })?;
    if let (Some(&first), Some(&last)) = (times.first(), times.last())
        && !(last - first).is_finite()
    {
        return Err(value_error(&ApiError::other(
            "t",
            format!(
                "the duration must be finite: {} s to {} s",
                crate::error::num(first),
                crate::error::num(last)
            ),
        )));
    }
    let dims = match dims {
        Some(d) if d.len() != f.nrows() => {
            return Err(value_error(&ApiError::other(
                "dims",
                format!(
                    "has {} names but X has {} dims (columns)",
                    d.len(),
                    f.nrows()
                ),
            )));
        }
        Some(d) => d,
        None => default_dims(f.nrows()),
    };
    let what = if t.is_some() { "t" } else { "X" };
    Demonstration::new(
        name.unwrap_or_else(|| "demonstration".to_owned()),
        dims,
        times,
        f,
    )
    .map_err(|e| {
        // Times are the problem only for time errors; everything else is about X.
        let about = match e {
            vap_core::CoreError::TimeNotIncreasing { .. }
            | vap_core::CoreError::NonFinite { what: "time", .. } => what,
            _ => "X",
        };
        value_error(&ApiError::core(about, e))
    })
}

/// The demonstration (and what names it in messages) of `X`: a `Demonstration`, or arrays.
fn demo_arg(
    x: &Bound<'_, PyAny>,
    t: Option<&Bound<'_, PyAny>>,
    rate: Option<f64>,
    dims: Option<Vec<String>>,
    name: Option<String>,
) -> PyRes<(String, Demonstration)> {
    if let Ok(d) = x.cast::<PyDemonstration>() {
        if t.is_some() || rate.is_some() || dims.is_some() {
            return Err(argument(
                "X is a Demonstration: it has its own times and dims (give t, rate and dims with arrays only)",
            ));
        }
        let d = d.get();
        let mut demo = d.demo.clone();
        if let Some(n) = name {
            demo.set_name(n);
        }
        return Ok((d.label(), demo));
    }
    Ok(("X".to_owned(), demo_from_arrays(x, t, rate, dims, name)?))
}

// ----- arrays out -----

/// A d × k matrix as a (k, d) array: one row per column (sample or point).
fn rows_array<'py>(py: Python<'py>, m: &DMatrix<Real>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.ncols(), m.nrows()), |(k, c)| m[(c, k)]).into_pyarray(py)
}

fn vector_array<'py>(py: Python<'py>, v: &[Real]) -> Bound<'py, PyArray1<f64>> {
    Array1::from(v.to_vec()).into_pyarray(py)
}

fn error_dict<'py>(py: Python<'py>, e: ErrorMeasures) -> PyRes<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("l2", e.l2)?;
    d.set_item("rmse", e.rmse)?;
    d.set_item("max", e.max)?;
    Ok(d)
}

/// Positions, or (positions, velocities[, accelerations]).
fn trajectory_out<'py>(py: Python<'py>, tr: &fit::Trajectory) -> PyRes<Bound<'py, PyAny>> {
    let p = rows_array(py, &tr.positions).into_any();
    let Some(v) = &tr.velocities else {
        return Ok(p);
    };
    let mut items = vec![p, rows_array(py, v).into_any()];
    if let Some(a) = &tr.accelerations {
        items.push(rows_array(py, a).into_any());
    }
    Ok(PyTuple::new(py, items)?.into_any())
}

/// A Python-style repr of a string list: ['x', 'y'].
fn py_list(items: &[String]) -> String {
    let quoted: Vec<String> = items.iter().map(|s| py_str(s)).collect();
    format!("[{}]", quoted.join(", "))
}

/// A Python-style repr of a string: 'x' (Rust's escapes inside, enough for a repr).
fn py_str(s: &str) -> String {
    let debug = format!("{s:?}");
    let inner = debug
        .strip_prefix('"')
        .and_then(|d| d.strip_suffix('"'))
        .unwrap_or(&debug);
    format!("'{}'", inner.replace("\\\"", "\"").replace('\'', "\\'"))
}

// ----- Demonstration -----

/// One demonstration: times `t` (m,) in seconds, positions `X` (m, d), `dims` and `name`;
/// `file` and `index` (1-based) say where `vap.load` found it.
#[pyclass(name = "Demonstration", module = "vap", frozen)]
#[derive(Debug)]
struct PyDemonstration {
    demo: Demonstration,
    file: Option<String>,
    index: usize,
}

impl PyDemonstration {
    /// What names it in messages: its file, or `X`.
    fn label(&self) -> String {
        self.file.clone().unwrap_or_else(|| "X".to_owned())
    }
}

#[pymethods]
impl PyDemonstration {
    /// Demonstration(X, t=None, rate=None, dims=None, name=None)
    #[new]
    #[pyo3(signature = (X, t=None, rate=None, dims=None, name=None))]
    #[allow(non_snake_case)]
    fn new(
        X: &Bound<'_, PyAny>,
        t: Option<&Bound<'_, PyAny>>,
        rate: Option<f64>,
        dims: Option<Vec<String>>,
        name: Option<String>,
    ) -> PyRes<Self> {
        Ok(Self {
            demo: demo_from_arrays(X, t, rate, dims, name)?,
            file: None,
            index: 1,
        })
    }

    /// The m times in seconds, strictly increasing.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_array(py, self.demo.times_secs())
    }

    /// The positions, (m, d): one row per sample.
    #[getter(X)]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows_array(py, self.demo.positions())
    }

    #[getter]
    fn dims(&self) -> Vec<String> {
        self.demo.dims().to_vec()
    }

    #[getter]
    fn name(&self) -> String {
        self.demo.name().to_owned()
    }

    /// The file it was read from (as given to `vap.load`), or None.
    #[getter]
    fn file(&self) -> Option<String> {
        self.file.clone()
    }

    /// Its 1-based place in the file.
    #[getter]
    fn index(&self) -> usize {
        self.index
    }

    /// t_m − t_1 in seconds.
    #[getter]
    fn duration(&self) -> f64 {
        self.demo.duration_secs()
    }

    fn __len__(&self) -> usize {
        self.demo.sample_count()
    }

    fn __repr__(&self) -> String {
        format!(
            "Demonstration(name={}, samples={}, dims={}, duration={} s)",
            py_str(self.demo.name()),
            self.demo.sample_count(),
            py_list(self.demo.dims()),
            self.demo.duration_secs()
        )
    }
}

// ----- Encoding -----

/// An encoding: the n+1 points (source, VAPs, sink) of a basis, and how they were found.
#[pyclass(name = "Encoding", module = "vap", frozen)]
#[derive(Debug)]
struct PyEncoding {
    fitted: Fitted,
    /// What it was fitted to; `None` for a document without samples.
    demo: Option<Demonstration>,
    dims: Vec<String>,
    name: String,
    start_secs: Real,
    duration_secs: Real,
    /// Whether `fitted.encoding.error()` was measured (a document without samples: not).
    measured: bool,
    clone: Option<CloneOutcome>,
    /// The document it was read from: written back as it was.
    document: Option<VapDocument>,
    /// μ, computed on first use (it depends on the basis only).
    manipulability: OnceLock<Result<Real, String>>,
}

impl PyEncoding {
    fn new(fitted: Fitted, demo: Demonstration) -> Self {
        Self {
            dims: demo.dims().to_vec(),
            name: demo.name().to_owned(),
            start_secs: demo.times_secs().first().copied().unwrap_or(0.0),
            duration_secs: demo.duration_secs(),
            demo: Some(demo),
            fitted,
            measured: true,
            clone: None,
            document: None,
            manipulability: OnceLock::new(),
        }
    }

    fn encoding(&self) -> &Encoding {
        &self.fitted.encoding
    }

    /// The document of this encoding.
    /// The orientation among the dims: the demonstration's (a JIGSAWS pose), else the
    /// document's.
    fn orientation_track(&self) -> Option<Orientation> {
        self.demo
            .as_ref()
            .and_then(|d| d.orientation().copied())
            .or_else(|| self.document.as_ref().and_then(VapDocument::orientation))
    }

    /// The curve at `t`, or at `rate` Hz, or at the demonstration's times, with `derivatives`
    /// (0, 1 or 2) time derivatives.
    fn decoded(
        &self,
        py: Python<'_>,
        t: Option<&Bound<'_, PyAny>>,
        derivatives: i64,
        rate: Option<f64>,
    ) -> PyRes<fit::Trajectory> {
        let derivatives = derivatives_arg(derivatives)?;
        let order = self.encoding().basis().order();
        let (times, what) = match (t, rate) {
            (Some(_), Some(_)) => return Err(argument("give t or rate, not both")),
            (Some(t), None) => (vector_arg(t, "t")?, "t"),
            (None, Some(r)) => (
                fit::times_at_rate(self.start_secs, self.duration_secs, r, order).or_raise()?,
                "rate",
            ),
            (None, None) => match &self.demo {
                Some(d) => (d.times_secs().to_vec(), "t"),
                None => return Err(argument("give t or rate: the encoding has no samples")),
            },
        };
        let (start, duration) = (self.start_secs, self.duration_secs);
        let encoding = self.encoding();
        py.detach(|| fit::decode(encoding, start, duration, &times, derivatives, what))
            .or_raise()
    }

    fn vap_document(&self) -> crate::Result<VapDocument> {
        if let Some(doc) = &self.document {
            return Ok(doc.clone());
        }
        let Some(demo) = &self.demo else {
            return Err(ApiError::other(
                &self.name,
                "has no samples to write a document with",
            ));
        };
        fit::document(
            demo,
            self.encoding(),
            &self.fitted.record,
            self.clone.as_ref(),
        )
    }
}

#[pymethods]
impl PyEncoding {
    /// The points P, (n+1, d): the source first, the VAPs, the sink last.
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows_array(py, self.encoding().points())
    }

    /// δ of the N-Bernstein basis; None for the others.
    #[getter]
    fn delta(&self) -> Option<f64> {
        self.encoding().basis().kind().delta()
    }

    /// Whether δ was searched.
    #[getter]
    fn delta_auto(&self) -> bool {
        self.fitted.record.delta_auto
    }

    #[getter]
    fn basis(&self) -> &'static str {
        self.encoding().basis().kind().name()
    }

    #[getter]
    fn order(&self) -> usize {
        self.encoding().basis().order()
    }

    #[getter]
    fn endpoints(&self) -> &'static str {
        self.encoding().endpoints().name()
    }

    /// "free" or "near".
    #[getter]
    fn fit(&self) -> &'static str {
        self.fitted.record.fit.name()
    }

    /// The farthest inner VAP's distance from the path over the path's extent.
    #[getter]
    fn reach(&self) -> Option<f64> {
        self.fitted.record.reach
    }

    /// The near fit's limit on `reach`; None for the free fit.
    #[getter]
    fn reach_limit(&self) -> Option<f64> {
        self.fitted.record.reach_limit
    }

    /// When the VAPs are attended: {"kind" ("uniform" or "warped"), "skew" and "ends" (the
    /// warp's s and k; None for the uniform timing), "attention_times" (the n+1 τ_i in
    /// normalised time)}, the fields of `vap encode --json`'s "timing".
    #[getter]
    fn timing<'py>(&self, py: Python<'py>) -> PyRes<Bound<'py, PyDict>> {
        let timing = self.encoding().timing();
        let (skew, ends) = match timing {
            vap_core::timing::Timing::Warped { skew, ends } => (Some(skew), Some(ends)),
            vap_core::timing::Timing::Uniform => (None, None),
        };
        let d = PyDict::new(py);
        d.set_item("kind", timing.name())?;
        d.set_item("skew", skew)?;
        d.set_item("ends", ends)?;
        d.set_item(
            "attention_times",
            timing.attention_times(self.encoding().basis().order()),
        )?;
        Ok(d)
    }

    /// {"l2", "rmse", "max"} of F − P·A on the samples; None when there are none.
    #[getter]
    fn error<'py>(&self, py: Python<'py>) -> PyRes<Option<Bound<'py, PyDict>>> {
        if !self.measured {
            return Ok(None);
        }
        error_dict(py, self.encoding().error()).map(Some)
    }

    /// μ = s_max/s_min of the basis on max(1000, n+1) uniform samples (inf if singular).
    #[getter]
    fn manipulability(&self, py: Python<'_>) -> PyRes<f64> {
        let mu = self.manipulability.get_or_init(|| {
            let basis = self.encoding().basis().clone();
            py.detach(|| fit::encoding_manipulability(&basis).map_err(|e| e.one_line()))
        });
        mu.clone().map_err(PyValueError::new_err)
    }

    #[getter]
    fn dims(&self) -> Vec<String> {
        self.dims.clone()
    }

    #[getter]
    fn name(&self) -> String {
        self.name.clone()
    }

    /// When the movement starts, in seconds (its first sample's time).
    #[getter]
    fn start(&self) -> f64 {
        self.start_secs
    }

    /// How long the movement lasts, in seconds.
    #[getter]
    fn duration(&self) -> f64 {
        self.duration_secs
    }

    /// For a clone, {"method", "original_sink", "original_source", "loss", "fallback_dims"};
    /// None otherwise.
    #[getter]
    fn clone_info<'py>(&self, py: Python<'py>) -> PyRes<Option<Bound<'py, PyDict>>> {
        let Some(c) = &self.clone else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("method", c.method.name())?;
        d.set_item("original_sink", c.original_sink.clone())?;
        d.set_item("original_source", c.original_source.clone())?;
        d.set_item("loss", c.loss)?;
        d.set_item("fallback_dims", c.fallback_dims.clone())?;
        Ok(Some(d))
    }

    /// The demonstration it was fitted to (None for a document without samples).
    #[getter]
    fn demonstration(&self) -> Option<PyDemonstration> {
        self.demo.as_ref().map(|d| PyDemonstration {
            demo: d.clone(),
            file: None,
            index: 1,
        })
    }

    /// decode(t=None, derivatives=0, rate=None)
    ///
    /// The curve at times t in seconds (default: the demonstration's own times; or from the
    /// start to the end at `rate` Hz): positions (m, d), or with derivatives=1 or 2 a tuple
    /// (positions, velocities[, accelerations]) in units per second (per second²).
    #[pyo3(signature = (t=None, derivatives=0, rate=None))]
    fn decode<'py>(
        &self,
        py: Python<'py>,
        t: Option<&Bound<'py, PyAny>>,
        derivatives: i64,
        rate: Option<f64>,
    ) -> PyRes<Bound<'py, PyAny>> {
        let tr = self.decoded(py, t, derivatives, rate)?;
        trajectory_out(py, &tr)
    }

    /// For a pose ({"dims", "chart", "reference"}: which dims are its orientation, how they
    /// are written — "quaternion" or "vector" — and the rotation they are relative to, (3, 3));
    /// None otherwise.
    #[getter]
    fn orientation<'py>(&self, py: Python<'py>) -> PyRes<Option<Bound<'py, PyDict>>> {
        let Some(o) = self.orientation_track() else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("dims", self.dims.get(o.dims()).unwrap_or_default().to_vec())?;
        d.set_item("chart", o.chart.name())?;
        let r = o.reference;
        d.set_item(
            "reference",
            Array2::from_shape_fn((3, 3), |(a, b)| r[(a, b)]).into_pyarray(py),
        )?;
        Ok(Some(d))
    }

    /// rotations(t=None, derivatives=0, rate=None)
    ///
    /// For a pose (`vap.load(..., group="pose")`, or its document): the decoded orientation at
    /// the times `decode` takes, as rotation matrices (m, 3, 3), each orthonormal with
    /// determinant 1; with derivatives=1 or 2 a tuple (rotations, angular velocity (m, 3) in
    /// rad/s[, angular acceleration (m, 3) in rad/s²]), in the reference's (the world's) frame.
    #[pyo3(signature = (t=None, derivatives=0, rate=None))]
    fn rotations<'py>(
        &self,
        py: Python<'py>,
        t: Option<&Bound<'py, PyAny>>,
        derivatives: i64,
        rate: Option<f64>,
    ) -> PyRes<Bound<'py, PyAny>> {
        let Some(o) = self.orientation_track() else {
            return Err(argument(format!(
                "{}: has no orientation (load a JIGSAWS file with group=\"pose\")",
                self.name
            )));
        };
        let tr = self.decoded(py, t, derivatives, rate)?;
        let m = tr.t.len();
        let column = |mat: &DMatrix<Real>, j: usize| -> Vec<Real> {
            mat.column(j).iter().copied().collect()
        };
        let rotations: Vec<_> = (0..m)
            .map(|j| o.rotation_at(&column(&tr.positions, j)))
            .collect();
        let mut items = vec![
            Array3::from_shape_fn((m, 3, 3), |(j, a, b)| rotations[j][(a, b)])
                .into_pyarray(py)
                .into_any(),
        ];
        if let Some(v) = &tr.velocities {
            let w: Vec<_> = (0..m)
                .map(|j| o.angular_velocity_at(&column(&tr.positions, j), &column(v, j)))
                .collect();
            items.push(
                Array2::from_shape_fn((m, 3), |(j, c)| w[j][c])
                    .into_pyarray(py)
                    .into_any(),
            );
            if let Some(acc) = &tr.accelerations {
                let alpha: Vec<_> = (0..m)
                    .map(|j| {
                        o.angular_acceleration_at(
                            &column(&tr.positions, j),
                            &column(v, j),
                            &column(acc, j),
                        )
                    })
                    .collect();
                items.push(
                    Array2::from_shape_fn((m, 3), |(j, c)| alpha[j][c])
                        .into_pyarray(py)
                        .into_any(),
                );
            }
        }
        if items.len() == 1 {
            return Ok(items.remove(0));
        }
        Ok(PyTuple::new(py, items)?.into_any())
    }

    /// The VAP document (JSON text) the editor reads and exports.
    fn to_document(&self, py: Python<'_>) -> PyRes<String> {
        py.detach(|| {
            let doc = self.vap_document()?;
            vap_io::to_json(&doc).map_err(ApiError::from)
        })
        .or_raise()
    }

    /// Encoding.from_document(text, name="document")
    ///
    /// The encoding a VAP document holds (points, basis and endpoints as written; the error
    /// measured on the samples it carries). `name` names it in messages.
    #[staticmethod]
    #[pyo3(signature = (text, name="document"))]
    fn from_document(py: Python<'_>, text: &Bound<'_, PyAny>, name: &str) -> PyRes<Self> {
        let bytes = document_bytes(text, name)?;
        py.detach(|| -> crate::Result<Self> {
            let doc = vap_io::read_document(name, &bytes)?;
            // A periodic document's basis is not one of the open bases: say where it is read.
            if periodic_of(name, &doc)?.is_some() {
                return Err(ApiError::other(
                    name,
                    "is a periodic document (basis kind \"periodic\"): read it with \
                     vap.PeriodicEncoding.from_document",
                ));
            }
            let read = encoding_of(name, &doc)?;
            Ok(Self {
                dims: doc.dims.clone(),
                name: doc.name.clone(),
                start_secs: read.start_secs,
                duration_secs: read.duration_secs,
                measured: read.samples.is_some(),
                demo: read.samples,
                fitted: Fitted {
                    encoding: read.encoding,
                    record: read.record,
                },
                clone: None,
                document: Some(doc),
                manipulability: OnceLock::new(),
            })
        })
        .or_raise()
    }

    fn __repr__(&self) -> String {
        let delta = self
            .delta()
            .map_or_else(String::new, |d| format!(", delta={d}"));
        let error = if self.measured {
            format!(", rmse={}", self.encoding().error().rmse)
        } else {
            String::new()
        };
        let timing = if self.encoding().timing().is_uniform() {
            ""
        } else {
            ", timing='warped'"
        };
        format!(
            "Encoding(basis={}, order={}{delta}, dims={}{timing}{error})",
            py_str(self.basis()),
            self.order(),
            py_list(&self.dims)
        )
    }
}

// ----- PeriodicEncoding -----

/// A periodic encoding (docs/method.md §17): the closed polygon of n points of the periodic
/// basis, one cycle of `period` seconds from phase 0 at `start`.
#[pyclass(name = "PeriodicEncoding", module = "vap", frozen)]
#[derive(Debug)]
struct PyPeriodicEncoding {
    encoding: PeriodicEncoding,
    /// What it was fitted to; `None` for a document without samples.
    demo: Option<Demonstration>,
    dims: Vec<String>,
    name: String,
    delta_auto: bool,
    source: PeriodSource,
    /// The fit's measures (l2 and rmse the core's, max the largest sample distance); `None`
    /// without samples.
    error: Option<ErrorMeasures>,
    /// Where decoding at a rate starts: the first sample's time (a document's trajectory's, as
    /// `vap decode` takes it).
    start_secs: Real,
    /// The recording's duration: decoding at a rate ends there unless told otherwise.
    duration_secs: Real,
    /// The document it was read from: written back as it was.
    document: Option<VapDocument>,
}

#[pymethods]
impl PyPeriodicEncoding {
    /// The closed polygon P, (n, d): point i attended at phase i/n.
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows_array(py, self.encoding.points())
    }

    /// n, the number of points.
    #[getter]
    fn order(&self) -> usize {
        self.encoding.basis().order()
    }

    /// δ of the periodic basis (its von Mises concentration is δ/(4π²)).
    #[getter]
    fn delta(&self) -> f64 {
        self.encoding.basis().delta()
    }

    /// Whether δ was searched.
    #[getter]
    fn delta_auto(&self) -> bool {
        self.delta_auto
    }

    /// One cycle's length in seconds.
    #[getter]
    fn period(&self) -> f64 {
        self.encoding.period_secs()
    }

    /// "whole" (the recording is one cycle), "given" or "estimated".
    #[getter]
    fn period_source(&self) -> &'static str {
        self.source.name()
    }

    /// The time of phase 0 in seconds (the first sample's).
    #[getter]
    fn start(&self) -> f64 {
        self.encoding.start_secs()
    }

    /// How long the recording lasts, in seconds.
    #[getter]
    fn duration(&self) -> f64 {
        self.duration_secs
    }

    /// The recording's duration over the period.
    #[getter]
    fn cycles(&self) -> f64 {
        self.duration_secs / self.encoding.period_secs()
    }

    /// {"l2", "rmse", "max"}: ‖F − P·Z‖_F, its rmse over all samples and dims, the largest
    /// distance of a sample from the curve; None when there are no samples.
    #[getter]
    fn error<'py>(&self, py: Python<'py>) -> PyRes<Option<Bound<'py, PyDict>>> {
        self.error.map(|e| error_dict(py, e)).transpose()
    }

    #[getter]
    fn dims(&self) -> Vec<String> {
        self.dims.clone()
    }

    #[getter]
    fn name(&self) -> String {
        self.name.clone()
    }

    /// The demonstration it was fitted to (None for a document without samples).
    #[getter]
    fn demonstration(&self) -> Option<PyDemonstration> {
        self.demo.as_ref().map(|d| PyDemonstration {
            demo: d.clone(),
            file: None,
            index: 1,
        })
    }

    /// decode(t=None, derivatives=0, rate=None, until=None)
    ///
    /// The curve at times t in seconds — any times: the movement repeats every period (default:
    /// the demonstration's own times; or at `rate` Hz from the start until `until`, by default
    /// the end of the recording): positions (m, d), or with derivatives=1 or 2 a tuple
    /// (positions, velocities[, accelerations]) in units per second (per second²), as
    /// `vap decode` of a periodic document.
    #[pyo3(signature = (t=None, derivatives=0, rate=None, until=None))]
    fn decode<'py>(
        &self,
        py: Python<'py>,
        t: Option<&Bound<'py, PyAny>>,
        derivatives: i64,
        rate: Option<f64>,
        until: Option<f64>,
    ) -> PyRes<Bound<'py, PyAny>> {
        let derivatives = derivatives_arg(derivatives)?;
        let (times, what) = match (t, rate) {
            (Some(_), Some(_)) => return Err(argument("give t or rate, not both")),
            (_, None) if until.is_some() => {
                return Err(argument(
                    "until applies only with rate (decode from the start at `rate` Hz until then)",
                ));
            }
            (Some(t), None) => (vector_arg(t, "t")?, "t"),
            (None, Some(r)) => {
                let end = until.unwrap_or(self.start_secs + self.duration_secs);
                (
                    periodic_fit::times_until(self.start_secs, end, r).or_raise()?,
                    "rate",
                )
            }
            (None, None) => match &self.demo {
                Some(d) => (d.times_secs().to_vec(), "t"),
                None => return Err(argument("give t or rate: the encoding has no samples")),
            },
        };
        let encoding = &self.encoding;
        let tr = py
            .detach(|| periodic_fit::decode(encoding, &times, derivatives, what))
            .or_raise()?;
        trajectory_out(py, &tr)
    }

    /// The VAP document (JSON text) of `vap encode --periodic --document`, which `vap decode`
    /// decodes over any time span.
    fn to_document(&self, py: Python<'_>) -> PyRes<String> {
        py.detach(|| -> crate::Result<String> {
            let doc = match (&self.document, &self.demo) {
                (Some(doc), _) => doc.clone(),
                (None, Some(demo)) => periodic_fit::document(demo, &self.encoding, self.source)?,
                (None, None) => {
                    return Err(ApiError::other(
                        &self.name,
                        "has no samples to write a document with",
                    ));
                }
            };
            vap_io::to_json(&doc).map_err(ApiError::from)
        })
        .or_raise()
    }

    /// PeriodicEncoding.from_document(text, name="document")
    ///
    /// The periodic encoding a VAP document holds (basis kind "periodic": points, δ, period and
    /// start as written; the error measured on the samples it carries). `name` names it in
    /// messages.
    #[staticmethod]
    #[pyo3(signature = (text, name="document"))]
    fn from_document(py: Python<'_>, text: &Bound<'_, PyAny>, name: &str) -> PyRes<Self> {
        let bytes = document_bytes(text, name)?;
        py.detach(|| -> crate::Result<Self> {
            let doc = vap_io::read_document(name, &bytes)?;
            let Some(read) = periodic_fit::of_document(name, &doc)? else {
                return Err(ApiError::other(
                    name,
                    format!(
                        "is not a periodic document (basis kind {:?}): read it with \
                         vap.Encoding.from_document",
                        doc.basis.kind
                    ),
                ));
            };
            Ok(Self {
                encoding: read.encoding,
                demo: read.samples,
                dims: doc.dims.clone(),
                name: doc.name.clone(),
                // A δ written down stays that δ (the document does not say it was searched).
                delta_auto: false,
                source: read.source,
                error: read.error,
                start_secs: read.start_secs,
                duration_secs: read.duration_secs,
                document: Some(doc),
            })
        })
        .or_raise()
    }

    fn __repr__(&self) -> String {
        let error = self
            .error
            .map_or_else(String::new, |e| format!(", rmse={}", e.rmse));
        format!(
            "PeriodicEncoding(order={}, delta={}, period={} ({}), dims={}{error})",
            self.order(),
            self.delta(),
            self.period(),
            self.source.name(),
            py_list(&self.dims)
        )
    }
}

// ----- DMP -----

/// A DMP fitted to one demonstration (the baseline of `vap dmp`).
#[pyclass(name = "Dmp", module = "vap", frozen)]
#[derive(Debug)]
struct PyDmp {
    dmp: Dmp,
    demo: Demonstration,
    error: ErrorMeasures,
}

#[pymethods]
impl PyDmp {
    /// The weights, (d, K): row c holds dim c's.
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let w = self.dmp.weights();
        Array2::from_shape_fn((w.nrows(), w.ncols()), |(c, k)| w[(c, k)]).into_pyarray(py)
    }

    /// {"l2", "rmse", "max"} of the rollout against the demonstration.
    #[getter]
    fn error<'py>(&self, py: Python<'py>) -> PyRes<Bound<'py, PyDict>> {
        error_dict(py, self.error)
    }

    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_array(py, self.dmp.start())
    }

    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_array(py, self.dmp.goal())
    }

    #[getter]
    fn duration(&self) -> f64 {
        self.dmp.duration_secs()
    }

    /// 0-based dims whose forcing term is not scaled by g − y₀ (closed movements).
    #[getter]
    fn unscaled_dims(&self) -> Vec<usize> {
        self.dmp.unscaled_dims().to_vec()
    }

    #[getter]
    fn dims(&self) -> Vec<String> {
        self.demo.dims().to_vec()
    }

    /// rollout(t=None, goal=None, start=None, duration=None, derivatives=0)
    ///
    /// The rollout at times t in seconds from the start (default: the demonstration's own),
    /// towards `goal` from `start`, lasting `duration` seconds: positions (m, d), or with
    /// derivatives=1 or 2 a tuple (positions, velocities[, accelerations]).
    #[pyo3(signature = (t=None, goal=None, start=None, duration=None, derivatives=0))]
    fn rollout<'py>(
        &self,
        py: Python<'py>,
        t: Option<&Bound<'py, PyAny>>,
        goal: Option<&Bound<'py, PyAny>>,
        start: Option<&Bound<'py, PyAny>>,
        duration: Option<f64>,
        derivatives: u8,
    ) -> PyRes<Bound<'py, PyAny>> {
        if derivatives > 2 {
            return Err(argument(format!(
                "derivatives must be 0, 1 or 2, got {derivatives}"
            )));
        }
        let total = duration.unwrap_or(self.dmp.duration_secs());
        if !(total.is_finite() && total > 0.0) {
            return Err(argument(format!(
                "duration must be positive and finite, got {total}"
            )));
        }
        let t_norm: Vec<Real> = match t {
            Some(t) => vector_arg(t, "t")?.iter().map(|&s| s / total).collect(),
            None => self.demo.t_norm(),
        };
        let opts = RolloutOptions {
            goal: goal.map(|g| vector_arg(g, "goal")).transpose()?,
            start: start.map(|s| vector_arg(s, "start")).transpose()?,
            start_velocity: None,
            duration_secs: duration,
            substeps: 0,
        };
        let dmp = &self.dmp;
        let out = py
            .detach(|| dmp.rollout(&t_norm, &opts))
            .map_err(|e| value_error(&ApiError::core("rollout", e)))?;
        let tr = fit::Trajectory {
            t: t_norm.iter().map(|&u| u * total).collect(),
            positions: out.positions,
            velocities: (derivatives >= 1).then_some(out.velocity),
            accelerations: (derivatives == 2).then_some(out.acceleration),
        };
        trajectory_out(py, &tr)
    }

    fn __repr__(&self) -> String {
        format!(
            "Dmp(weights={}, dims={}, rmse={})",
            self.dmp.params().weights,
            py_list(self.demo.dims()),
            self.error.rmse
        )
    }
}

// ----- functions -----

/// encode(X, t=None, rate=None, order=20, basis="nbernstein", delta="auto",
///        endpoints="pinned", fit="free", reach=0.1, timing="uniform", dims=None, name=None)
///
/// Encodes a demonstration as n+1 points, as `vap encode` does. X: an (m, d) array (or a
/// Demonstration from vap.load); t: the m times in seconds, or `rate` in Hz; neither: uniform
/// on [0, 1] s. timing: "uniform" (VAP i attended at i/n) or "warped" (a two-parameter time
/// warp fitted with δ, as `vap encode --timing warped`).
#[pyfunction]
#[pyo3(signature = (X, t=None, rate=None, order=None, basis="nbernstein", delta=None,
                    endpoints="pinned", fit="free", reach=vap_core::near::DEFAULT_REACH,
                    timing="uniform", dims=None, name=None),
       text_signature = "(X, t=None, rate=None, order=20, basis='nbernstein', delta='auto', endpoints='pinned', fit='free', reach=0.1, timing='uniform', dims=None, name=None)")]
#[allow(non_snake_case, clippy::too_many_arguments)]
fn encode(
    py: Python<'_>,
    X: &Bound<'_, PyAny>,
    t: Option<&Bound<'_, PyAny>>,
    rate: Option<f64>,
    order: Option<&Bound<'_, PyAny>>,
    basis: &str,
    delta: Option<&Bound<'_, PyAny>>,
    endpoints: &str,
    fit: &str,
    reach: f64,
    timing: &str,
    dims: Option<Vec<String>>,
    name: Option<String>,
) -> PyRes<PyEncoding> {
    let settings = settings_arg(order, basis, delta, endpoints, fit, reach)?
        .with_timing(timing)
        .or_raise()?;
    let (what, demo) = demo_arg(X, t, rate, dims, name)?;
    let fitted = py
        .detach(|| fit::encode(&what, &demo, &settings))
        .or_raise()?;
    Ok(PyEncoding::new(fitted, demo))
}

fn settings_arg(
    order: Option<&Bound<'_, PyAny>>,
    basis: &str,
    delta: Option<&Bound<'_, PyAny>>,
    endpoints: &str,
    fit: &str,
    reach: f64,
) -> PyRes<Settings> {
    let order = match order {
        Some(o) => whole_arg(o, "order", vap_core::basis::MAX_ORDER)?,
        None => 20,
    };
    let delta = match delta {
        Some(d) => delta_arg(d)?,
        None => DeltaChoice::Auto,
    };
    Settings::new(basis, order, delta, endpoints, fit, reach).or_raise()
}

/// encode_all(demos, order=20, basis="nbernstein", delta="auto", endpoints="pinned",
///            fit="free", reach=0.1, timing="uniform")
///
/// Encodes a list of demonstrations (Demonstration objects or (m, d) arrays on [0, 1] s), in
/// order, as `vap encode` encodes a batch: from six on one time grid, the uniform timing's δ
/// search shares its grid fits (results equal one-by-one encoding to rounding). One thread,
/// GIL released.
#[pyfunction]
#[pyo3(signature = (demos, order=None, basis="nbernstein", delta=None, endpoints="pinned",
                    fit="free", reach=vap_core::near::DEFAULT_REACH, timing="uniform"),
       text_signature = "(demos, order=20, basis='nbernstein', delta='auto', endpoints='pinned', fit='free', reach=0.1, timing='uniform')")]
#[allow(clippy::too_many_arguments)]
fn encode_all(
    py: Python<'_>,
    demos: &Bound<'_, PyAny>,
    order: Option<&Bound<'_, PyAny>>,
    basis: &str,
    delta: Option<&Bound<'_, PyAny>>,
    endpoints: &str,
    fit: &str,
    reach: f64,
    timing: &str,
) -> PyRes<Vec<PyEncoding>> {
    let settings = settings_arg(order, basis, delta, endpoints, fit, reach)?
        .with_timing(timing)
        .or_raise()?;
    let mut items = Vec::new();
    for (k, item) in demos.try_iter()?.enumerate() {
        let item = item?;
        let (what, demo) = demo_arg(&item, None, None, None, None)
            .map_err(|e| PyValueError::new_err(format!("demos[{k}]: {}", e.value(item.py()))))?;
        items.push((what, demo));
    }
    let results = py.detach(|| fit::encode_all(&items, &settings));
    items
        .into_iter()
        .zip(results)
        .map(|((_, demo), r)| r.map(|f| PyEncoding::new(f, demo)).or_raise())
        .collect()
}

/// encode_periodic(X, t=None, rate=None, order=15, delta="auto", period=None, dims=None,
///                 name=None)
///
/// Encodes a repeated movement on the periodic basis (docs/method.md §17), as
/// `vap encode --periodic` does: `order` points form a closed polygon, the curve repeats every
/// period. period: None (the whole recording is one cycle, its first sample its last), a cycle's
/// length in seconds (every sample fitted at its phase), or "auto" (estimated from a recording
/// of several cycles). X, t, rate, dims and name as for `encode`.
#[pyfunction]
#[pyo3(signature = (X, t=None, rate=None, order=None, delta=None, period=None, dims=None,
                    name=None),
       text_signature = "(X, t=None, rate=None, order=15, delta='auto', period=None, dims=None, name=None)")]
#[allow(non_snake_case, clippy::too_many_arguments)]
fn encode_periodic(
    py: Python<'_>,
    X: &Bound<'_, PyAny>,
    t: Option<&Bound<'_, PyAny>>,
    rate: Option<f64>,
    order: Option<&Bound<'_, PyAny>>,
    delta: Option<&Bound<'_, PyAny>>,
    period: Option<&Bound<'_, PyAny>>,
    dims: Option<Vec<String>>,
    name: Option<String>,
) -> PyRes<PyPeriodicEncoding> {
    let order = match order {
        Some(o) => whole_arg(o, "order", vap_core::basis::MAX_ORDER)?,
        None => 15,
    };
    let order = crate::options::check_order(order).or_raise()?;
    let delta = match delta {
        Some(d) => delta_arg(d)?,
        None => DeltaChoice::Auto,
    };
    let period = period_arg(period)?;
    let (what, demo) = demo_arg(X, t, rate, dims, name)?;
    let fitted = py
        .detach(|| periodic_fit::encode(&what, &demo, order, delta, period))
        .or_raise()?;
    Ok(PyPeriodicEncoding {
        encoding: fitted.encoding,
        dims: demo.dims().to_vec(),
        name: demo.name().to_owned(),
        delta_auto: fitted.delta_auto,
        source: fitted.source,
        error: Some(fitted.error),
        start_secs: demo.times_secs().first().copied().unwrap_or(0.0),
        duration_secs: demo.duration_secs(),
        demo: Some(demo),
        document: None,
    })
}

/// load(path, rate=None, arm="slave_right", group="position")
///
/// Every demonstration in a file: CSV/TSV (with a time column, or `rate` in Hz), LASA .mat
/// (7), JIGSAWS kinematics .txt (`arm`, `group`), a VAP document .json (its samples).
#[pyfunction]
#[pyo3(signature = (path, rate=None, arm="slave_right", group="position"))]
// PyO3 extracts arguments as owned values (str or os.PathLike → PathBuf).
#[allow(clippy::needless_pass_by_value)]
fn load(
    py: Python<'_>,
    path: PathBuf,
    rate: Option<f64>,
    arm: &str,
    group: &str,
) -> PyRes<Vec<PyDemonstration>> {
    let hints = loader::hints(
        rate,
        loader::parse_arm(arm).or_raise()?,
        loader::parse_group(group).or_raise()?,
    )
    .or_raise()?;
    let file = path.display().to_string();
    let demos = py
        .detach(|| loader::read_demos(&path, &file, &hints))
        .or_raise()?;
    Ok(demos
        .into_iter()
        .enumerate()
        .map(|(i, demo)| PyDemonstration {
            demo,
            file: Some(file.clone()),
            index: i + 1,
        })
        .collect())
}

/// clone(encoding, sink, source=None, method="shape", sink_rotation=None)
///
/// Moves the sink of an encoding to `sink` (first translating the source to `source`, if
/// given) and keeps its shape, as `vap clone` does: method "shape", "cosine" (the paper's) or
/// "ramp". For a pose, its orientation dims follow by the ramp; `sink_rotation`, a (3, 3)
/// rotation, gives the new end orientation, and `sink` then the other dims only. Returns the
/// clone, an Encoding with `clone_info`.
#[pyfunction]
#[pyo3(signature = (encoding, sink, source=None, method="shape", sink_rotation=None))]
fn clone(
    py: Python<'_>,
    encoding: &Bound<'_, PyEncoding>,
    sink: &Bound<'_, PyAny>,
    source: Option<&Bound<'_, PyAny>>,
    method: &str,
    sink_rotation: Option<&Bound<'_, PyAny>>,
) -> PyRes<PyEncoding> {
    let method = fit::clone_method(method).or_raise()?;
    let mut sink = vector_arg(sink, "sink")?;
    let source = source.map(|s| vector_arg(s, "source")).transpose()?;
    let original = encoding.get();
    let orientation = original.orientation_track();
    if let Some(r) = sink_rotation {
        sink = pose_sink(original, orientation.as_ref(), &sink, r)?;
    }
    // A pose's extent is its position's: the orientation coordinates are not lengths.
    let extent = original.demo.as_ref().map(|d| {
        let rows: Vec<usize> = (0..d.dim_count())
            .filter(|i| !orientation.as_ref().is_some_and(|o| o.dims().contains(i)))
            .collect();
        vap_core::near::extent(&d.positions().select_rows(&rows))
    });
    let outcome = py
        .detach(|| {
            fit::clone(
                original.encoding(),
                &original.dims,
                &sink,
                source.as_deref(),
                method,
                extent,
                orientation.as_ref(),
            )
        })
        .or_raise()?;
    Ok(PyEncoding {
        fitted: Fitted {
            encoding: outcome.encoding.clone(),
            record: original.fitted.record,
        },
        demo: original.demo.clone(),
        dims: original.dims.clone(),
        name: format!("{} (clone)", original.name),
        start_secs: original.start_secs,
        duration_secs: original.duration_secs,
        measured: original.measured,
        clone: Some(outcome),
        document: None,
        manipulability: OnceLock::new(),
    })
}

/// The full sink of a pose clone: `others` for the dims other than the orientation's, and the
/// coordinates of `rotation` nearest the old sink's for the orientation's.
fn pose_sink(
    original: &PyEncoding,
    orientation: Option<&Orientation>,
    others: &[Real],
    rotation: &Bound<'_, PyAny>,
) -> PyRes<Vec<Real>> {
    let Some(o) = orientation else {
        return Err(argument(format!(
            "sink_rotation: {} has no orientation (load a JIGSAWS file with group=\"pose\")",
            original.name
        )));
    };
    // samples_arg reads (m, d) as d × m: the matrix's transpose.
    let m = samples_arg(rotation, "sink_rotation")?;
    if m.shape() != (3, 3) {
        return Err(argument(format!(
            "sink_rotation: must be a (3, 3) rotation matrix, got shape {}",
            shape_text(&[m.ncols(), m.nrows()])
        )));
    }
    let r = nalgebra::Matrix3::from_fn(|a, b| m[(b, a)]);
    let names: Vec<&str> = original
        .dims
        .iter()
        .enumerate()
        .filter(|(i, _)| !o.dims().contains(i))
        .map(|(_, d)| d.as_str())
        .collect();
    if others.len() != names.len() {
        return Err(argument(format!(
            "sink: with sink_rotation, give the dims other than the orientation's: {} \
             coordinate{} ({}), got {}",
            names.len(),
            if names.len() == 1 { "" } else { "s" },
            names.join(", "),
            others.len()
        )));
    }
    let old = original.encoding().sink();
    let coordinates = o.coordinates_of(&r, &old[o.dims()], 0).map_err(|e| {
        argument(format!(
            "sink_rotation: {}",
            e.to_string().replacen("sample 0 is", "is", 1)
        ))
    })?;
    let mut rest = others.iter().copied();
    Ok((0..original.dims.len())
        .map(|i| match i.checked_sub(o.first_dim) {
            Some(k) if k < coordinates.len() => coordinates[k],
            _ => rest.next().unwrap_or(Real::NAN),
        })
        .collect())
}

/// manipulability(basis, order, delta=None, samples=1000)
///
/// μ = s_max/s_min of the basis matrix on `samples` uniform points of [0, 1], as
/// `vap manipulability` computes it: basis "nbernstein" (needs delta), "bernstein", "power",
/// or "dmp" (the DMP forcing basis; order = the number of weights K). inf if singular.
#[pyfunction]
#[pyo3(signature = (basis, order, delta=None, samples=1000))]
fn manipulability(
    py: Python<'_>,
    basis: &str,
    order: &Bound<'_, PyAny>,
    delta: Option<f64>,
    samples: i64,
) -> PyRes<f64> {
    let max_samples = 1_000_000;
    let m = samples;
    let samples = usize::try_from(m)
        .ok()
        .filter(|m| (2..=max_samples).contains(m))
        .ok_or_else(|| {
            argument(format!(
                "samples must be a whole number from 2 to {max_samples}: {m}"
            ))
        })?;
    let is_dmp = basis.trim().eq_ignore_ascii_case("dmp");
    let max = if is_dmp {
        vap_core::dmp::MAX_WEIGHTS
    } else {
        vap_core::basis::MAX_ORDER
    };
    let n = whole_arg(order, "order", max)?;
    let order = match usize::try_from(n) {
        Ok(n) if (1..=max).contains(&n) => n,
        _ => {
            let what = if is_dmp { "weights" } else { "order" };
            return Err(argument(format!("{what} must be from 1 to {max}, got {n}")));
        }
    };
    let what = format!("order {order}");
    if is_dmp {
        if delta.is_some() {
            return Err(argument("delta applies only to basis=\"nbernstein\""));
        }
        crate::options::check_basis_size(samples, order.saturating_sub(1))
            .map_err(|e| value_error(&ApiError::other(&what, e)))?;
        return py
            .detach(|| {
                vap_core::manipulability::dmp_manipulability(&DmpParams::new(order), samples)
            })
            .map_err(|e| value_error(&ApiError::core(&what, e)));
    }
    let name = crate::options::BasisName::parse(basis).or_raise()?;
    let delta = match (name, delta) {
        (crate::options::BasisName::NBernstein, Some(d)) => {
            match DeltaChoice::fixed(d).or_raise()? {
                DeltaChoice::Fixed(d) => d,
                DeltaChoice::Auto => 0.0,
            }
        }
        (crate::options::BasisName::NBernstein, None) => {
            return Err(argument(
                "basis=\"nbernstein\" needs delta (a positive number)",
            ));
        }
        (_, Some(_)) => return Err(argument("delta applies only to basis=\"nbernstein\"")),
        (_, None) => 0.0,
    };
    crate::options::check_basis_size(samples, order)
        .map_err(|e| value_error(&ApiError::other(&what, e)))?;
    py.detach(|| {
        let basis = vap_core::Basis::new(name.kind(delta), order)?;
        vap_core::manipulability::manipulability(&basis, samples)
    })
    .map_err(|e| value_error(&ApiError::core(&what, e)))
}

/// dmp(X, weights=20, t=None, rate=None, dims=None, name=None)
///
/// Fits the DMP baseline (K weights per dim, the default gains) to a demonstration, as
/// `vap dmp` does; its `error` is the rollout's against the demonstration.
#[pyfunction]
#[pyo3(signature = (X, weights=None, t=None, rate=None, dims=None, name=None),
       text_signature = "(X, weights=20, t=None, rate=None, dims=None, name=None)")]
#[allow(non_snake_case)]
fn dmp(
    py: Python<'_>,
    X: &Bound<'_, PyAny>,
    weights: Option<&Bound<'_, PyAny>>,
    t: Option<&Bound<'_, PyAny>>,
    rate: Option<f64>,
    dims: Option<Vec<String>>,
    name: Option<String>,
) -> PyRes<PyDmp> {
    let max = vap_core::dmp::MAX_WEIGHTS;
    let k = match weights {
        Some(w) => whole_arg(w, "weights", max)?,
        None => 20,
    };
    let k = usize::try_from(k)
        .ok()
        .filter(|k| (1..=max).contains(k))
        .ok_or_else(|| argument(format!("weights must be from 1 to {max}, got {k}")))?;
    let (what, demo) = demo_arg(X, t, rate, dims, name)?;
    crate::options::check_basis_size(demo.sample_count(), k.saturating_sub(1))
        .map_err(|e| value_error(&ApiError::other(&what, e)))?;
    let (dmp, error) = py
        .detach(|| -> vap_core::Result<(Dmp, ErrorMeasures)> {
            let dmp = Dmp::fit(&demo, &DmpParams::new(k))?;
            let error = dmp.error_against(&demo.t_norm(), demo.positions())?;
            Ok((dmp, error))
        })
        .map_err(|e| value_error(&ApiError::core(&what, e)))?;
    Ok(PyDmp { dmp, demo, error })
}

// ----- features -----

/// The skill features of a set: `names` (p), `values` (N, p), `groups` (each column's group).
#[pyclass(name = "Features", module = "vap", frozen)]
#[derive(Debug)]
struct PyFeatures {
    rows: Vec<vap_core::FeatureVector>,
}

#[pymethods]
impl PyFeatures {
    /// The p column names (dev_<dim>_<k>, log_kappa_min, …).
    #[getter]
    fn names(&self) -> Vec<String> {
        self.rows
            .first()
            .map(|r| r.names().to_vec())
            .unwrap_or_default()
    }

    /// (N, p): one row per demonstration.
    #[getter]
    fn values<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let p = self.rows.first().map_or(0, vap_core::FeatureVector::len);
        Array2::from_shape_fn((self.rows.len(), p), |(i, c)| {
            self.rows[i].values().get(c).copied().unwrap_or(0.0)
        })
        .into_pyarray(py)
    }

    /// Each column's group: "deviation", "kappa-range" or "kappa-spectrum".
    #[getter]
    fn groups(&self) -> Vec<&'static str> {
        self.rows
            .first()
            .map(|r| r.groups().iter().map(|g| g.name()).collect())
            .unwrap_or_default()
    }

    /// embed(method="pca", scale="groups", perplexity=30.0, seed=1, iterations=1000)
    ///
    /// The rows' 2-D coordinates (N, 2), as `vap features --embed` computes them: "pca", or
    /// "tsne" (exact, seeded: equal seeds give equal output). `scale`: "none", "columns" or
    /// "groups" (each feature group to unit total variance).
    #[pyo3(signature = (method="pca", scale="groups", perplexity=30.0, seed=1, iterations=1000))]
    fn embed<'py>(
        &self,
        py: Python<'py>,
        method: &str,
        scale: &str,
        perplexity: f64,
        seed: u64,
        iterations: usize,
    ) -> PyRes<Bound<'py, PyArray2<f64>>> {
        let tsne = match method.trim().to_ascii_lowercase().as_str() {
            "pca" => false,
            "tsne" | "t-sne" => true,
            _ => {
                return Err(value_error(&ApiError::other(
                    "method",
                    format!("must be \"pca\" or \"tsne\", got {method:?}"),
                )));
            }
        };
        let settings = crate::features::EmbedSettings {
            tsne,
            scale: scale.to_owned(),
            perplexity,
            seed,
            iterations,
        };
        let rows = &self.rows;
        let coords = py
            .detach(|| crate::features::embed(rows, &settings))
            .or_raise()?;
        Ok(rows_array(py, &coords.transpose()))
    }

    fn __len__(&self) -> usize {
        self.rows.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Features(rows={}, columns={})",
            self.rows.len(),
            self.rows.first().map_or(0, vap_core::FeatureVector::len)
        )
    }
}

/// features(demos, order=20, basis="nbernstein", delta="auto", endpoints="pinned",
///          fit="free", reach=0.1, deviation_len=32, curvature_grid=64, fft_bins=8,
///          curvature_from="encoding", curvature_along="arc_length", curvature_planes=False,
///          feature_groups=None)
///
/// The skill features of a set of demonstrations (Demonstration objects or (m, d) arrays, all
/// with the same dims), one row each, as `vap features` computes them.
#[pyfunction]
#[pyo3(signature = (demos, order=None, basis="nbernstein", delta=None, endpoints="pinned",
                    fit="free", reach=vap_core::near::DEFAULT_REACH,
                    deviation_len=vap_core::features::DEFAULT_DEVIATION_LEN,
                    curvature_grid=vap_core::features::DEFAULT_CURVATURE_LEN,
                    fft_bins=vap_core::features::DEFAULT_FFT_BINS,
                    curvature_from="encoding", curvature_along="arc_length",
                    curvature_planes=false, feature_groups=None),
       text_signature = "(demos, order=20, basis='nbernstein', delta='auto', endpoints='pinned', fit='free', reach=0.1, deviation_len=32, curvature_grid=64, fft_bins=8, curvature_from='encoding', curvature_along='arc_length', curvature_planes=False, feature_groups=None)")]
// PyO3 extracts arguments as owned values.
#[allow(clippy::too_many_arguments, clippy::needless_pass_by_value)]
fn features(
    py: Python<'_>,
    demos: &Bound<'_, PyAny>,
    order: Option<&Bound<'_, PyAny>>,
    basis: &str,
    delta: Option<&Bound<'_, PyAny>>,
    endpoints: &str,
    fit: &str,
    reach: f64,
    deviation_len: usize,
    curvature_grid: usize,
    fft_bins: usize,
    curvature_from: &str,
    curvature_along: &str,
    curvature_planes: bool,
    feature_groups: Option<Vec<String>>,
) -> PyRes<PyFeatures> {
    let settings = settings_arg(order, basis, delta, endpoints, fit, reach)?;
    let opts = crate::features::feature_options(
        &settings,
        deviation_len,
        curvature_grid,
        fft_bins,
        curvature_from,
        curvature_along,
        curvature_planes,
        feature_groups.as_deref(),
    )
    .or_raise()?;
    let items = demo_list(demos)?;
    let rows = py
        .detach(|| crate::features::features(&items, &settings, &opts))
        .map_err(|errors| {
            let lines: Vec<String> = errors.iter().map(ApiError::one_line).collect();
            PyValueError::new_err(lines.join("\n"))
        })?;
    Ok(PyFeatures { rows })
}

fn comparison_dict<'py>(
    py: Python<'py>,
    c: vap_core::optimize::Comparison,
) -> PyRes<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("demos_mean", c.demos_mean)?;
    d.set_item("optimized", c.optimized)?;
    d.set_item("reduction_pct", c.reduction_pct)?;
    Ok(d)
}

fn terms_dict<'py>(py: Python<'py>, t: vap_core::optimize::Terms) -> PyRes<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("recons", t.recons)?;
    d.set_item("energy", t.energy)?;
    d.set_item("max_curvature", t.max_curvature)?;
    d.set_item("objective", t.objective)?;
    Ok(d)
}

/// optimize(demos, order=20, basis="nbernstein", delta="auto", alpha=5e-4, beta=50.0,
///          method="shape", samples=None, min_speed=0.0, max_iterations=1000)
///
/// One encoding for a set of demonstrations, as `vap optimize` computes it: every member is
/// cloned to the common source and sink, then min L_Recons + α·max κ + β·L_Energy. Returns a
/// dict with the command's JSON fields ("max_curvature", "energy", "recons", "points",
/// "delta", "source", "sink", "start", "optimum", "iterations", "converged", "stop", …) and
/// "encoding", the optimum as an Encoding.
#[pyfunction]
#[pyo3(signature = (demos, order=None, basis="nbernstein", delta=None,
                    alpha=vap_core::optimize::PAPER_ALPHA, beta=vap_core::optimize::PAPER_BETA,
                    method="shape", samples=None, min_speed=0.0, max_iterations=1000),
       text_signature = "(demos, order=20, basis='nbernstein', delta='auto', alpha=0.0005, beta=50.0, method='shape', samples=None, min_speed=0.0, max_iterations=1000)")]
#[allow(clippy::too_many_arguments)]
fn optimize<'py>(
    py: Python<'py>,
    demos: &Bound<'py, PyAny>,
    order: Option<&Bound<'py, PyAny>>,
    basis: &str,
    delta: Option<&Bound<'py, PyAny>>,
    alpha: f64,
    beta: f64,
    method: &str,
    samples: Option<usize>,
    min_speed: f64,
    max_iterations: usize,
) -> PyRes<Bound<'py, PyDict>> {
    let order = match order {
        Some(o) => whole_arg(o, "order", vap_core::basis::MAX_ORDER)?,
        None => 20,
    };
    let delta = match delta {
        Some(d) => delta_arg(d)?,
        None => DeltaChoice::Auto,
    };
    let settings = crate::set::SetSettings::new(
        order,
        basis,
        delta,
        alpha,
        beta,
        method,
        samples,
        min_speed,
        max_iterations,
    )
    .or_raise()?;
    let items = demo_list(demos)?;
    let mut labels: Vec<&str> = Vec::new();
    for (what, _) in &items {
        if !labels.contains(&what.as_str()) {
            labels.push(what);
        }
    }
    let label = labels.join(", ");
    let got = py
        .detach(|| crate::set::optimize(&items, &label, &settings))
        .or_raise()?;
    let (problem, out) = (&got.problem, &got.out);
    let enc = &out.encoding;
    let dims = items
        .first()
        .map(|(_, d)| d.dims().to_vec())
        .unwrap_or_default();
    let mean_duration =
        items.iter().map(|(_, d)| d.duration_secs()).sum::<Real>() / items.len().max(1) as Real;
    let d = PyDict::new(py);
    d.set_item(
        "max_curvature",
        out.max_curvature
            .map(|c| comparison_dict(py, c))
            .transpose()?,
    )?;
    d.set_item("energy", comparison_dict(py, out.energy)?)?;
    d.set_item("recons", out.recons)?;
    d.set_item("points", rows_array(py, enc.points()))?;
    d.set_item("alpha", alpha)?;
    d.set_item("beta", beta)?;
    d.set_item("min_speed", min_speed)?;
    d.set_item("basis", enc.basis().kind().name())?;
    d.set_item("order", enc.basis().order())?;
    d.set_item("delta", enc.basis().kind().delta())?;
    d.set_item("delta_auto", problem.delta_searched())?;
    d.set_item("clone_method", settings.options.clone_method.name())?;
    d.set_item("demos", items.len())?;
    d.set_item("dims", dims.clone())?;
    d.set_item("samples", problem.grid().len())?;
    d.set_item("source", problem.source().to_vec())?;
    d.set_item("sink", problem.sink().to_vec())?;
    d.set_item("start", terms_dict(py, out.start)?)?;
    d.set_item("optimum", terms_dict(py, out.terms)?)?;
    d.set_item("iterations", out.iterations)?;
    d.set_item("evaluations", out.evaluations)?;
    d.set_item("converged", out.converged)?;
    d.set_item("stop", out.stop.name())?;
    // The samples the optimum's document carries: the mean of the cloned demonstrations on the
    // common grid, over their mean duration — what the editor opens for an optimised set.
    let mean = Demonstration::new(
        "optimum",
        dims.clone(),
        problem.grid().iter().map(|&u| u * mean_duration).collect(),
        problem.target(),
    )
    .ok();
    let encoding = PyEncoding {
        fitted: Fitted {
            encoding: enc.clone(),
            record: vap_io::encoded::FitRecord {
                fit: vap_core::near::Fit::Free,
                reach: None,
                reach_limit: None,
                delta_auto: problem.delta_searched(),
            },
        },
        demo: mean,
        dims,
        name: "optimum".to_owned(),
        start_secs: 0.0,
        duration_secs: mean_duration,
        measured: true,
        clone: None,
        document: None,
        manipulability: OnceLock::new(),
    };
    d.set_item("encoding", Bound::new(py, encoding)?)?;
    Ok(d)
}

/// Every item of a sequence of demonstrations (Demonstration objects or arrays), with what
/// names it in messages; an item that is neither is named by its index.
fn demo_list(demos: &Bound<'_, PyAny>) -> PyRes<Vec<(String, Demonstration)>> {
    let mut items = Vec::new();
    for (k, item) in demos.try_iter()?.enumerate() {
        let item = item?;
        let (what, demo) = demo_arg(&item, None, None, None, None)
            .map_err(|e| PyValueError::new_err(format!("demos[{k}]: {}", e.value(item.py()))))?;
        items.push((what, demo));
    }
    Ok(items)
}

/// Virtual Attention Points: encode demonstrated trajectories as the n+1 points of an
/// N-Bernstein basis (VAP Studio's Rust core).
#[pymodule(name = "vap")]
fn vap_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<PyDemonstration>()?;
    m.add_class::<PyEncoding>()?;
    m.add_class::<PyPeriodicEncoding>()?;
    m.add_class::<PyDmp>()?;
    m.add_class::<PyFeatures>()?;
    m.add_function(wrap_pyfunction!(encode, m)?)?;
    m.add_function(wrap_pyfunction!(encode_all, m)?)?;
    m.add_function(wrap_pyfunction!(encode_periodic, m)?)?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(clone, m)?)?;
    m.add_function(wrap_pyfunction!(manipulability, m)?)?;
    m.add_function(wrap_pyfunction!(dmp, m)?)?;
    m.add_function(wrap_pyfunction!(features, m)?)?;
    m.add_function(wrap_pyfunction!(optimize, m)?)?;
    Ok(())
}
