//! Periodic encodings (docs/method.md §17): what `vap.encode_periodic` and
//! `PeriodicEncoding.decode` do, dispatched to vap-core as `vap encode --periodic` and
//! `vap decode` of a periodic document do, so the numbers are the command line's bit for bit.

use vap_core::periodic::{PeriodicEncoding, encode_periodic, estimate_period};
use vap_core::{Demonstration, ErrorMeasures, Real};
use vap_io::VapDocument;
use vap_io::encoded::{periodic_document_of, periodic_of};

use crate::error::{ApiError, Result};
use crate::options::{DeltaChoice, PeriodChoice};

pub use vap_io::trajectory::Trajectory;

/// How the period of an encoding was found (the `period` field of `vap encode --periodic
/// --json`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PeriodSource {
    /// The whole recording is one cycle.
    Whole,
    /// Given in seconds.
    Given,
    /// Estimated from the samples.
    Estimated,
}

impl PeriodSource {
    /// `"whole"`, `"given"` or `"estimated"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Whole => "whole",
            Self::Given => "given",
            Self::Estimated => "estimated",
        }
    }
}

/// One periodic encoding, with what the command line reports besides the points.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicFitted {
    pub encoding: PeriodicEncoding,
    /// Whether δ was searched.
    pub delta_auto: bool,
    pub source: PeriodSource,
    /// l2 and rmse of the fit (the core's), and the largest distance of a sample from the
    /// decoded curve.
    pub error: ErrorMeasures,
}

/// Encodes `demo` (`what` names it in messages) on the periodic basis of `order` points, as
/// `vap encode --periodic` does: the period first (estimated for [`PeriodChoice::Auto`], with
/// the command line's message when there is no repetition), then the sample count, then the fit.
pub fn encode(
    what: &str,
    demo: &Demonstration,
    order: usize,
    delta: DeltaChoice,
    period: PeriodChoice,
) -> Result<PeriodicFitted> {
    let core = |e| ApiError::core(what, e);
    let (period_secs, source) = match period {
        PeriodChoice::Whole => (None, PeriodSource::Whole),
        PeriodChoice::Given(s) => (Some(s), PeriodSource::Given),
        PeriodChoice::Auto => match estimate_period(demo) {
            Some(p) => (Some(p), PeriodSource::Estimated),
            None => {
                return Err(ApiError::other(
                    what,
                    "period=\"auto\" found no repetition in the samples (one cycle? then leave \
                     period out: the whole recording is taken as one cycle)",
                ));
            }
        },
    };
    let m = demo.sample_count();
    vap_io::limits::check_basis_size(m, order).map_err(|e| ApiError::other(what, e))?;
    if m < order {
        return Err(ApiError::other(
            what,
            format!("order {order} needs at least {order} samples, the data has {m}"),
        ));
    }
    let fixed = match delta {
        DeltaChoice::Fixed(d) => Some(d),
        DeltaChoice::Auto => None,
    };
    let encoding = encode_periodic(demo, order, fixed, period_secs).map_err(core)?;
    let (l2, rmse) = encoding.error();
    let max = max_distance(&encoding, demo).map_err(core)?;
    Ok(PeriodicFitted {
        encoding,
        delta_auto: fixed.is_none(),
        source,
        error: ErrorMeasures { l2, rmse, max },
    })
}

/// The largest distance of a sample of `demo` from the curve of `encoding`.
fn max_distance(encoding: &PeriodicEncoding, demo: &Demonstration) -> vap_core::Result<Real> {
    let decoded = encoding.decode(demo.times_secs())?;
    Ok((demo.positions() - decoded)
        .column_iter()
        .map(|c| c.norm())
        .fold(0.0, Real::max))
}

/// The error measures of `encoding` on `samples`, as the fit reports them: ‖F − P·Z‖_F, the
/// rmse over all samples and dims (the periodic fit's, [`PeriodicEncoding::error`]; the open
/// fit's is over samples), and the largest distance of a sample from the curve — for points
/// read from a document, whose fit measures are not stored.
pub fn error_on(
    encoding: &PeriodicEncoding,
    samples: &Demonstration,
) -> vap_core::Result<ErrorMeasures> {
    let residual = samples.positions() - encoding.decode(samples.times_secs())?;
    let measures = ErrorMeasures::of(&residual);
    let count = (residual.nrows() * residual.ncols()).max(1) as Real;
    Ok(ErrorMeasures {
        rmse: measures.l2 / count.sqrt(),
        ..measures
    })
}

/// The VAP document of a periodic encoding fitted to `demo` with its period from `source`
/// (what `vap encode --periodic --document` writes).
pub fn document(
    demo: &Demonstration,
    encoding: &PeriodicEncoding,
    source: PeriodSource,
) -> Result<VapDocument> {
    Ok(periodic_document_of(
        demo,
        encoding,
        source == PeriodSource::Estimated,
    )?)
}

/// The periodic encoding a document holds, with what it was fitted to.
#[derive(Debug, Clone, PartialEq)]
pub struct DocumentPeriodic {
    pub encoding: PeriodicEncoding,
    /// The document's `demonstration`, else its `trajectory`; `None` when neither makes a
    /// demonstration (fewer than 2 samples).
    pub samples: Option<Demonstration>,
    /// The measures on `samples`; `None` without them.
    pub error: Option<ErrorMeasures>,
    /// The periodic block's `estimated`; otherwise a period equal to the document's duration is
    /// the whole recording (what `vap encode --periodic` without `--period` writes), any other
    /// a given one.
    pub source: PeriodSource,
    /// When the movement starts: the trajectory's first time, else the encoding's phase 0 (as
    /// `vap decode` takes it).
    pub start_secs: Real,
    /// `duration_secs`.
    pub duration_secs: Real,
}

/// The periodic encoding of a document that [`vap_io::read_document`] read; `None` for a
/// document of an open basis.
pub fn of_document(name: &str, doc: &VapDocument) -> Result<Option<DocumentPeriodic>> {
    let Some(encoding) = periodic_of(name, doc)? else {
        return Ok(None);
    };
    let samples_block = doc.demonstration.as_ref().unwrap_or(&doc.trajectory);
    let samples = doc.demonstration_of(samples_block).ok();
    let error = samples
        .as_ref()
        .map(|s| error_on(&encoding, s))
        .transpose()
        .map_err(|e| ApiError::core(name, e))?;
    let estimated = doc.periodic.as_ref().is_some_and(|b| b.estimated);
    let source = if estimated {
        PeriodSource::Estimated
    } else if encoding.period_secs().total_cmp(&doc.duration_secs).is_eq() {
        // Exactly: the whole recording's period is the duration written beside it.
        PeriodSource::Whole
    } else {
        PeriodSource::Given
    };
    Ok(Some(DocumentPeriodic {
        start_secs: doc
            .trajectory
            .t
            .first()
            .copied()
            .unwrap_or(encoding.start_secs()),
        duration_secs: doc.duration_secs,
        encoding,
        samples,
        error,
        source,
    }))
}

/// The times `start_secs + k/rate_hz` from the start to `until_secs`, as `vap decode --rate
/// --until` takes them for a periodic document ([`vap_io::trajectory::times_until`]; messages
/// name `rate` and `until`).
pub fn times_until(start_secs: Real, until_secs: Real, rate_hz: Real) -> Result<Vec<Real>> {
    Ok(vap_io::trajectory::times_until(
        ("rate", "until"),
        start_secs,
        until_secs,
        rate_hz,
    )?)
}

/// The curve at `times_secs` (any times: it repeats), with `derivatives` (0, 1 or 2) time
/// derivatives; `what` names the times in messages.
pub fn decode(
    encoding: &PeriodicEncoding,
    times_secs: &[Real],
    derivatives: u8,
    what: &str,
) -> Result<Trajectory> {
    crate::fit::check_derivatives(derivatives)?;
    Ok(vap_io::trajectory::decode_periodic_trajectory(
        what,
        encoding,
        times_secs,
        derivatives,
    )?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    /// Three loops of a wobbly circle over 6 s at 50 Hz.
    fn loops() -> Demonstration {
        let m = 301;
        let f = DMatrix::from_fn(2, m, |c, j| {
            let phase = std::f64::consts::TAU * j as Real / 100.0;
            if c == 0 {
                phase.cos() + 0.2 * (3.0 * phase).cos()
            } else {
                phase.sin()
            }
        });
        Demonstration::uniform("loops", vec!["x".into(), "y".into()], 50.0, f).unwrap()
    }

    #[test]
    fn the_period_is_found_and_the_curve_repeats() {
        let demo = loops();
        let f = encode("X", &demo, 12, DeltaChoice::Auto, PeriodChoice::Auto).unwrap();
        assert_eq!(f.source, PeriodSource::Estimated);
        let period = f.encoding.period_secs();
        assert!((period - 2.0).abs() < 1e-3, "{period}");
        assert!(f.error.max < 1e-3 && f.delta_auto);
        let at = [0.3, 7.1];
        let later: Vec<Real> = at.iter().map(|t| t + 5.0 * period).collect();
        let a = decode(&f.encoding, &at, 2, "t").unwrap();
        let b = decode(&f.encoding, &later, 2, "t").unwrap();
        assert!((a.positions - b.positions).amax() < 1e-9);
        assert!((a.accelerations.unwrap() - b.accelerations.unwrap()).amax() < 1e-6);
        let doc = document(&demo, &f.encoding, f.source).unwrap();
        let back = of_document("doc", &doc).unwrap().unwrap();
        assert_eq!(back.encoding.points(), f.encoding.points());
        assert_eq!(back.source, PeriodSource::Estimated);
        let e = back.error.unwrap();
        assert!((e.l2 - f.error.l2).abs() <= 1e-9 * f.error.l2);
        assert!((e.max - f.error.max).abs() <= 1e-12);
    }

    #[test]
    fn bad_input_gets_the_command_lines_messages() {
        let demo = loops();
        let msg = |r: Result<PeriodicFitted>| r.err().map(|e| e.one_line()).unwrap_or_default();
        assert_eq!(
            msg(encode(
                "X",
                &demo,
                400,
                DeltaChoice::Auto,
                PeriodChoice::Whole
            )),
            "X: order 400 needs at least 400 samples, the data has 301"
        );
        assert!(
            msg(encode(
                "X",
                &demo,
                2,
                DeltaChoice::Auto,
                PeriodChoice::Whole
            ))
            .contains("at least 3 points")
        );
        let line = Demonstration::uniform(
            "line",
            vec!["x".into()],
            10.0,
            DMatrix::from_fn(1, 50, |_, j| j as Real),
        )
        .unwrap();
        assert!(
            msg(encode("X", &line, 5, DeltaChoice::Auto, PeriodChoice::Auto))
                .starts_with("X: period=\"auto\" found no repetition")
        );
        let times = |r: Result<Vec<Real>>| r.err().map(|e| e.one_line()).unwrap_or_default();
        assert_eq!(times_until(0.0, 1.0, 10.0).unwrap().len(), 11);
        assert_eq!(
            times(times_until(1.0, 0.5, 10.0)),
            "until: must be after the start, 1, got 0.5"
        );
        assert!(times(times_until(0.0, 1e300, 1e300)).contains("at most 2000000"));
        assert!(times(times_until(0.0, 1.0, 0.0)).starts_with("rate: sample rate"));
    }
}
