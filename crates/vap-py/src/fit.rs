//! Encoding, decoding and cloning: what `vap.encode`, `Encoding.decode` and `vap.clone` do,
//! dispatched to vap-core exactly as `vap encode` and `vap clone` do, so the numbers are the
//! command line's bit for bit.

use serde_json::{Map, json};
use vap_core::attention::{encode_warped, warped_demonstration};
use vap_core::clone::{CloneMethod, clone_pose, shift_source};
use vap_core::delta::{AutoDelta, DeltaSearch, SharedGrid};
use vap_core::encode::encode as encode_with;
use vap_core::manipulability::{DEFAULT_SAMPLES, manipulability};
use vap_core::near::{Fit, NearOptions, encode_near, encode_near_auto, reach};
use vap_core::rotation::Orientation;
use vap_core::{Basis, Demonstration, Encoding, Real};
use vap_io::VapDocument;
use vap_io::document::CloneBlock;
use vap_io::encoded::{FitRecord, document_of};

use crate::error::{ApiError, Result};
use crate::options::{BasisName, DeltaChoice, Settings, TimingName, check_basis_size};

/// One encoding, with what the command line reports besides the points.
#[derive(Debug, Clone, PartialEq)]
pub struct Fitted {
    pub encoding: Encoding,
    /// Free or near, the reach asked of a near fit, the points' reach, whether δ was searched.
    pub record: FitRecord,
}

/// Encodes `demo` (`what` names it in messages: a file, or the argument `X`).
pub fn encode(what: &str, demo: &Demonstration, s: &Settings) -> Result<Fitted> {
    encode_shared(what, demo, s, None)
}

/// As [`encode`], with the δ search's grid fits taken from `shared` where it serves.
pub fn encode_shared(
    what: &str,
    demo: &Demonstration,
    s: &Settings,
    shared: Option<&SharedGrid>,
) -> Result<Fitted> {
    check_basis_size(demo.sample_count(), s.order).map_err(|e| ApiError::other(what, e))?;
    let (encoding, delta_auto) = fit(demo, s, shared).map_err(|e| ApiError::core(what, e))?;
    let record = FitRecord {
        fit: s.fit,
        reach: Some(reach(encoding.points(), demo.positions())),
        reach_limit: (s.fit == Fit::Near).then_some(s.reach),
        delta_auto,
    };
    Ok(Fitted { encoding, record })
}

/// Batches from this many demonstrations on share the δ grid's subsample fits when their time
/// grids agree (the command line's threshold: building the shared designs costs about two
/// searches, and each later search saves about half of one).
const SHARE_FROM: usize = 6;

/// Encodes every demonstration (each named by its `what`), in order, sharing the δ grid's fits
/// as `vap encode` does for a batch: results equal the one-by-one encodings to rounding.
pub fn encode_all(demos: &[(String, Demonstration)], s: &Settings) -> Vec<Result<Fitted>> {
    let shared = shared_grid(demos, s);
    demos
        .iter()
        .map(|(what, demo)| encode_shared(what, demo, s, shared.as_ref()))
        .collect()
}

/// The shared δ grid on the first demonstration's times, for automatic-δ, pinned, free,
/// uniform-timing N-Bernstein batches with at least [`SHARE_FROM`] demonstrations on that grid.
fn shared_grid(demos: &[(String, Demonstration)], s: &Settings) -> Option<SharedGrid> {
    let auto = s.basis == BasisName::NBernstein && s.delta == DeltaChoice::Auto;
    if !auto
        || s.fit != Fit::Free
        || s.timing != TimingName::Uniform
        || s.endpoints != vap_core::Endpoints::Pinned
        || demos.len() < SHARE_FROM
    {
        return None;
    }
    let (_, first) = demos.first()?;
    let t = first.t_norm();
    let on_grid = demos
        .iter()
        .filter(|(_, d)| d.sample_count() == t.len())
        .count();
    (on_grid >= SHARE_FROM)
        .then(|| SharedGrid::new(s.order, &t, &DeltaSearch::default()))
        .flatten()
}

/// The encoding, and whether δ was searched.
fn fit(
    demo: &Demonstration,
    s: &Settings,
    shared: Option<&SharedGrid>,
) -> vap_core::Result<(Encoding, bool)> {
    match s.timing {
        TimingName::Uniform => fit_uniform(demo, s, shared),
        TimingName::Warped => fit_warped(demo, s),
    }
}

/// The warped timing (docs/method.md §16), as `vap encode --timing warped` makes it: searched
/// with δ for the free fit (δ searched jointly unless given; a basis without δ fixed). A near
/// fit is then made at the timing the free fit found — the same samples at the warped times,
/// its δ searched again under the reach where δ is automatic — or at the uniform timing where
/// the search found no warp.
fn fit_warped(demo: &Demonstration, s: &Settings) -> vap_core::Result<(Encoding, bool)> {
    let auto = s.basis == BasisName::NBernstein && s.delta == DeltaChoice::Auto;
    let fixed = match (s.basis, s.delta) {
        (BasisName::NBernstein, DeltaChoice::Fixed(delta)) => {
            Some(Basis::nbernstein(s.order, delta)?)
        }
        (BasisName::NBernstein, DeltaChoice::Auto) => None,
        (basis, _) => Some(Basis::new(basis.kind(0.0), s.order)?),
    };
    let (free, found) = encode_warped(demo, s.order, fixed.as_ref(), s.endpoints)?;
    if s.fit == Fit::Free {
        return Ok((free, auto));
    }
    if found.timing.is_uniform() {
        return fit_uniform(demo, s, None);
    }
    let warped = warped_demonstration(demo, found.timing)?;
    let (near, delta_auto) = fit_uniform(&warped, s, None)?;
    Ok((near.with_timing(found.timing), delta_auto))
}

/// The encoding at the uniform timing, and whether δ was searched.
fn fit_uniform(
    demo: &Demonstration,
    s: &Settings,
    shared: Option<&SharedGrid>,
) -> vap_core::Result<(Encoding, bool)> {
    let fixed_basis = || -> vap_core::Result<Basis> {
        match (s.basis, s.delta) {
            (BasisName::NBernstein, DeltaChoice::Fixed(delta)) => Basis::nbernstein(s.order, delta),
            (basis, _) => Basis::new(basis.kind(0.0), s.order),
        }
    };
    let auto = s.basis == BasisName::NBernstein && s.delta == DeltaChoice::Auto;
    if s.fit == Fit::Near {
        let opts = NearOptions::with_reach(s.reach);
        return Ok(if auto {
            (encode_near_auto(demo, s.order, s.endpoints, &opts)?.0, true)
        } else {
            (
                encode_near(demo, &fixed_basis()?, s.endpoints, &opts)?,
                false,
            )
        });
    }
    Ok(if auto {
        (
            AutoDelta::new(s.order)
                .endpoints(s.endpoints)
                .shared(shared)
                .encode(demo)?
                .0,
            true,
        )
    } else {
        (encode_with(demo, &fixed_basis()?, s.endpoints)?, false)
    })
}

/// μ of the basis on max(1000, n+1) uniform samples, as `vap encode` reports it; +∞ when
/// numerically singular.
pub fn encoding_manipulability(basis: &Basis) -> Result<Real> {
    let samples = DEFAULT_SAMPLES.max(basis.len());
    manipulability(basis, samples).map_err(|e| ApiError::core("manipulability", e))
}

pub use vap_io::trajectory::{END_SLACK, Trajectory};

/// The curve at `times_secs` (seconds on the movement's own clock: it runs from `start_secs`
/// for `duration_secs`), with `derivatives` time derivatives, as `vap decode` decodes it.
///
/// Every time must be finite and within the movement, up to [`END_SLACK`] of its duration;
/// the messages name `what` (the argument) and the time ("time k of m", from 1).
pub fn decode(
    encoding: &Encoding,
    start_secs: Real,
    duration_secs: Real,
    times_secs: &[Real],
    derivatives: u8,
    what: &str,
) -> Result<Trajectory> {
    check_derivatives(derivatives)?;
    check_basis_size(times_secs.len(), encoding.basis().order())
        .map_err(|e| ApiError::other(what, e))?;
    let clock = vap_io::trajectory::Clock {
        start_secs,
        duration_secs,
    };
    Ok(vap_io::trajectory::decode_trajectory(
        what,
        encoding,
        clock,
        times_secs,
        derivatives,
    )?)
}

/// Refuses a derivative count other than 0, 1 or 2.
pub fn check_derivatives(derivatives: u8) -> Result<()> {
    if derivatives > 2 {
        return Err(ApiError::Argument(format!(
            "derivatives must be 0, 1 or 2, got {derivatives}"
        )));
    }
    Ok(())
}

/// The times from `start_secs` to the end of a movement of `duration_secs` at `rate_hz`
/// ([`vap_io::trajectory::times_at_rate`]); messages name the argument `rate`.
pub fn times_at_rate(
    start_secs: Real,
    duration_secs: Real,
    rate_hz: Real,
    order: usize,
) -> Result<Vec<Real>> {
    let clock = vap_io::trajectory::Clock {
        start_secs,
        duration_secs,
    };
    Ok(vap_io::trajectory::times_at_rate(
        "rate", clock, rate_hz, order,
    )?)
}

/// A clone of an encoding: the cloned points (same basis and endpoints, the original's error)
/// and what the `clone` block of its document records.
#[derive(Debug, Clone, PartialEq)]
pub struct CloneOutcome {
    pub encoding: Encoding,
    pub method: CloneMethod,
    /// The sink before the move (after any shift of the source).
    pub original_sink: Vec<Real>,
    /// The source before any shift.
    pub original_source: Vec<Real>,
    /// The cosine loss of the clone (0 where every dim was scaled exactly).
    pub loss: Real,
    /// Dims that used the ramp under the cosine method.
    pub fallback_dims: Vec<usize>,
}

/// `method=` of `vap.clone`.
pub fn clone_method(name: &str) -> Result<CloneMethod> {
    match name.trim().to_ascii_lowercase().as_str() {
        "shape" => Ok(CloneMethod::Shape),
        "cosine" => Ok(CloneMethod::Cosine),
        "ramp" => Ok(CloneMethod::Ramp),
        _ => Err(ApiError::other(
            "method",
            format!("must be \"shape\", \"cosine\" or \"ramp\", got {name:?}"),
        )),
    }
}

/// Moves the sink of `encoding` to `sink` (after translating the source to `source`, if
/// given), as `vap clone` does; `extent` is the demonstration's, where known, for the shape
/// method's choice between similarity and ramp (for a pose, of the dims other than the
/// orientation's). A pose's orientation dims (`orientation`) follow by the ramp, the others by
/// `method` in their own space.
pub fn clone(
    encoding: &Encoding,
    dims: &[String],
    sink: &[Real],
    source: Option<&[Real]>,
    method: CloneMethod,
    extent: Option<Real>,
    orientation: Option<&Orientation>,
) -> Result<CloneOutcome> {
    for (option, point) in std::iter::once(("sink", Some(sink))).chain([("source", source)]) {
        let Some(point) = point else { continue };
        let d = dims.len();
        if point.len() != d {
            return Err(ApiError::other(
                option,
                format!(
                    "has {} coordinate{} but the encoding has {d} dim{} ({})",
                    point.len(),
                    if point.len() == 1 { "" } else { "s" },
                    if d == 1 { "" } else { "s" },
                    dims.join(", ")
                ),
            ));
        }
        if let Some((k, v)) = point.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ApiError::other(
                option,
                format!("coordinate {} must be finite, got {v}", k + 1),
            ));
        }
    }
    let core = |e| ApiError::core("clone", e);
    let shifted = match source {
        Some(s) => shift_source(encoding.points(), s).map_err(core)?,
        None => encoding.points().clone(),
    };
    let cloned = clone_pose(&shifted, sink, method, extent, orientation).map_err(core)?;
    let n = shifted.ncols() - 1;
    Ok(CloneOutcome {
        encoding: Encoding::from_points(
            encoding.basis().clone(),
            encoding.endpoints(),
            cloned.points,
            encoding.error(),
        )
        .map_err(core)?
        // The clone is attended when the original is (as `vap clone --timing warped` writes).
        .with_timing(encoding.timing()),
        method,
        original_sink: shifted.column(n).iter().copied().collect(),
        original_source: encoding.source(),
        loss: cloned.loss,
        fallback_dims: cloned.fallback_rows,
    })
}

/// The VAP document of an encoding fitted to `demo` (what the editor exports), or of a clone
/// of one: then the name gains " (clone)", the `clone` block records the method, the original
/// sink and the loss, and the editor shows the points as edited, as `vap clone --json` writes.
pub fn document(
    demo: &Demonstration,
    encoding: &Encoding,
    record: &FitRecord,
    clone: Option<&CloneOutcome>,
) -> Result<VapDocument> {
    let mut doc = document_of(demo, encoding, record)?;
    if let Some(c) = clone {
        doc.name = format!("{} (clone)", demo.name());
        let mut clone_extra = Map::new();
        clone_extra.insert("fallback_dims".into(), json!(c.fallback_dims));
        clone_extra.insert("original_source".into(), json!(c.original_source));
        doc.clone = Some(CloneBlock {
            method: c.method.name().into(),
            original_sink: c.original_sink.clone(),
            loss: c.loss,
            extra: clone_extra,
        });
        doc.extra.insert(
            "editor".into(),
            json!({ "delta_auto": false, "edited": true }),
        );
        vap_io::document::validate(demo.name(), &doc)?;
    }
    Ok(doc)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;
    use vap_core::Endpoints;

    fn demo(m: usize) -> Demonstration {
        let f = DMatrix::from_fn(2, m, |c, j| {
            let t = j as Real / (m - 1) as Real;
            if c == 0 { (3.0 * t).sin() } else { t * t }
        });
        Demonstration::uniform("arc", vec!["x".into(), "y".into()], 100.0, f).unwrap()
    }

    fn settings(order: i64) -> Settings {
        Settings::new(
            "nbernstein",
            order,
            DeltaChoice::Auto,
            "pinned",
            "free",
            0.1,
        )
        .unwrap()
    }

    #[test]
    fn encode_matches_the_core_and_names_the_input_in_errors() {
        let d = demo(200);
        let got = encode("X", &d, &settings(10)).unwrap();
        let (want, _) = vap_core::delta::encode_auto(&d, 10, Endpoints::Pinned).unwrap();
        assert_eq!(got.encoding, want);
        assert!(got.record.delta_auto);
        let e = encode("X", &demo(5), &settings(10)).unwrap_err().one_line();
        assert_eq!(
            e,
            "X: order 10 needs at least 11 samples (order + 1), got 5"
        );
    }

    #[test]
    fn a_batch_equals_one_by_one_to_rounding() {
        let demos: Vec<(String, Demonstration)> = (0..7)
            .map(|k| {
                // A corner at t = 0.5 keeps the error well above rounding.
                let mut d = demo(300);
                let mut f = d.positions().map(|v| v * (1.0 + 0.1 * k as Real));
                for j in 0..300 {
                    f[(1, j)] = (j as Real / 299.0 - 0.5).abs();
                }
                d = Demonstration::new("d", d.dims().to_vec(), d.times_secs().to_vec(), f).unwrap();
                (format!("demo {k}"), d)
            })
            .collect();
        let s = settings(12);
        for ((what, d), batch) in demos.iter().zip(encode_all(&demos, &s)) {
            let alone = encode(what, d, &s).unwrap().encoding;
            let batch = batch.unwrap().encoding;
            let (a, b) = (alone.error().l2, batch.error().l2);
            assert!((a - b).abs() <= 1e-9 * a, "{what}: {a} vs {b}");
        }
    }

    #[test]
    fn decoding_checks_times_and_derivatives_match_finite_differences() {
        let d = demo(200);
        let f = encode("X", &d, &settings(8)).unwrap();
        let (start, dur) = (0.0, d.duration_secs());
        let e = decode(&f.encoding, start, dur, &[0.5, 2.5], 0, "t")
            .unwrap_err()
            .one_line();
        assert!(e.starts_with("t: time 2 of 2 is 2.5 s, outside"), "{e}");
        assert!(decode(&f.encoding, start, dur, &[Real::NAN], 0, "t").is_err());
        assert!(decode(&f.encoding, start, dur, &[0.5], 3, "t").is_err());
        let h = 1e-5;
        let at = [0.7 - h, 0.7, 0.7 + h];
        let tr = decode(&f.encoding, start, dur, &at, 2, "t").unwrap();
        let (p, v, a) = (
            &tr.positions,
            tr.velocities.as_ref().unwrap(),
            tr.accelerations.as_ref().unwrap(),
        );
        for c in 0..2 {
            let fd = (p[(c, 2)] - p[(c, 0)]) / (2.0 * h);
            assert!(
                (fd - v[(c, 1)]).abs() < 1e-5 * (1.0 + fd.abs()),
                "dim {c}: {fd} vs {}",
                v[(c, 1)]
            );
            let fd2 = (v[(c, 2)] - v[(c, 0)]) / (2.0 * h);
            assert!(
                (fd2 - a[(c, 1)]).abs() < 1e-4 * (1.0 + fd2.abs()),
                "dim {c}: {fd2} vs {}",
                a[(c, 1)]
            );
        }
        let times = times_at_rate(0.0, dur, 100.0, 8).unwrap();
        assert_eq!(times.len(), 200, "1.99 s at 100 Hz: 0 to 1.99 s");
        assert!(times_at_rate(0.0, dur, 0.0, 8).is_err());
        let e = times_at_rate(0.0, 1e300, 1e300, 8).unwrap_err().one_line();
        assert!(
            e.starts_with("rate: 1e300 Hz over 1e300 s gives inf samples"),
            "{e}"
        );
        let tiny = decode(&f.encoding, 0.0, 1e-300, &[0.5e-300], 2, "t");
        assert!(tiny.unwrap_err().one_line().contains("overflow"));
    }

    #[test]
    fn the_warped_timing_is_never_worse_and_clones_and_documents_keep_it() {
        let d = demo(200);
        let uniform = encode("X", &d, &settings(8)).unwrap();
        let warped_settings = settings(8).with_timing("warped").unwrap();
        let warped = encode("X", &d, &warped_settings).unwrap();
        let (want, _) = vap_core::attention::encode_warped(&d, 8, None, Endpoints::Pinned).unwrap();
        assert_eq!(warped.encoding, want);
        assert!(warped.encoding.error().l2 <= uniform.encoding.error().l2);
        let c = clone(
            &warped.encoding,
            d.dims(),
            &[1.0, 2.0],
            None,
            CloneMethod::Shape,
            None,
            None,
        )
        .unwrap();
        assert_eq!(c.encoding.timing(), warped.encoding.timing());
        let doc = document(&d, &warped.encoding, &warped.record, None).unwrap();
        let back = vap_io::encoded::encoding_of("doc", &doc).unwrap();
        assert_eq!(back.encoding.timing(), warped.encoding.timing());
        assert_eq!(back.encoding.points(), warped.encoding.points());
    }

    #[test]
    fn a_clone_reaches_its_sink_and_its_document_says_so() {
        let d = demo(100);
        let f = encode("X", &d, &settings(6)).unwrap();
        let c = clone(
            &f.encoding,
            d.dims(),
            &[1.0, 2.0],
            None,
            CloneMethod::Shape,
            None,
            None,
        )
        .unwrap();
        assert_eq!(c.encoding.sink(), vec![1.0, 2.0]);
        let doc = document(&d, &c.encoding, &f.record, Some(&c)).unwrap();
        assert_eq!(doc.name, "arc (clone)");
        assert_eq!(doc.clone.as_ref().map(|b| b.method.as_str()), Some("shape"));
        let e = clone(
            &f.encoding,
            d.dims(),
            &[1.0],
            None,
            CloneMethod::Shape,
            None,
            None,
        )
        .unwrap_err()
        .one_line();
        assert_eq!(
            e,
            "sink: has 1 coordinate but the encoding has 2 dims (x, y)"
        );
    }
}
