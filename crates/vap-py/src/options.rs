//! The encoding options of `vap.encode`, checked with the command line's messages (its value
//! parsers', e.g. `order must be from 1 to 1000, got 0`).

use vap_core::basis::MAX_ORDER;
use vap_core::near::Fit;
use vap_core::{BasisKind, Endpoints, Real};

use crate::error::{ApiError, Result};

/// The bases of `basis=`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BasisName {
    /// N-Bernstein (Bernstein weighted by Gaussians of precision δ).
    NBernstein,
    /// Bernstein polynomials.
    Bernstein,
    /// Monomials tⁱ (for comparison).
    Power,
}

impl BasisName {
    /// `"nbernstein"`, `"bernstein"` or `"power"` (any case).
    pub fn parse(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "nbernstein" => Ok(Self::NBernstein),
            "bernstein" => Ok(Self::Bernstein),
            "power" => Ok(Self::Power),
            _ => Err(ApiError::other(
                "basis",
                format!("must be \"nbernstein\", \"bernstein\" or \"power\", got {s:?}"),
            )),
        }
    }

    /// The core's basis kind; `delta` is used for N-Bernstein only.
    pub fn kind(self, delta: Real) -> BasisKind {
        match self {
            Self::NBernstein => BasisKind::NBernstein { delta },
            Self::Bernstein => BasisKind::Bernstein,
            Self::Power => BasisKind::Power,
        }
    }
}

/// `delta=`: searched, or given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DeltaChoice {
    /// Minimise the error over δ.
    Auto,
    /// A positive finite δ.
    Fixed(Real),
}

impl DeltaChoice {
    /// `"auto"` (any case) or a number written as text.
    pub fn parse(s: &str) -> Result<Self> {
        if s.trim().eq_ignore_ascii_case("auto") {
            return Ok(Self::Auto);
        }
        let d: Real = s.trim().parse().map_err(|_| {
            ApiError::Argument(format!("delta must be `auto` or a positive number: {s:?}"))
        })?;
        Self::fixed(d)
    }

    /// A δ given as a number: positive and finite.
    pub fn fixed(d: Real) -> Result<Self> {
        if d.is_finite() && d > 0.0 {
            Ok(Self::Fixed(d))
        } else {
            Err(ApiError::Argument(format!(
                "delta must be positive and finite, got {}",
                crate::error::num(d)
            )))
        }
    }
}

/// An order n in 1 ..= [`MAX_ORDER`].
pub fn check_order(n: i64) -> Result<usize> {
    match usize::try_from(n) {
        Ok(n) if (1..=MAX_ORDER).contains(&n) => Ok(n),
        _ => Err(ApiError::Argument(format!(
            "order must be from 1 to {MAX_ORDER}, got {n}"
        ))),
    }
}

pub use vap_io::limits::{MAX_BASIS_VALUES, check_basis_size};

/// `timing=`: when the VAPs are attended (docs/method.md §16).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TimingName {
    /// At t = i/n (the paper's).
    #[default]
    Uniform,
    /// At τ_i = u⁻¹(i/n), the two-parameter warp u fitted with δ.
    Warped,
}

impl TimingName {
    /// `"uniform"` or `"warped"` (any case).
    pub fn parse(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "uniform" => Ok(Self::Uniform),
            "warped" => Ok(Self::Warped),
            _ => Err(ApiError::other(
                "timing",
                format!("must be \"uniform\" or \"warped\", got {s:?}"),
            )),
        }
    }
}

/// `period=` of `vap.encode_periodic` (`--period` of `vap encode --periodic`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PeriodChoice {
    /// The whole recording is one cycle (`--period` left out).
    Whole,
    /// One cycle lasts this many seconds: positive and finite.
    Given(Real),
    /// Estimated from the samples (several cycles).
    Auto,
}

impl PeriodChoice {
    /// `"auto"` (any case) or a number of seconds written as text; the messages are
    /// `--period`'s value parser's.
    pub fn parse(s: &str) -> Result<Self> {
        if s.trim().eq_ignore_ascii_case("auto") {
            return Ok(Self::Auto);
        }
        let p: Real = s.trim().parse().map_err(|_| {
            ApiError::Argument(format!(
                "period must be `auto` or a number of seconds: {s:?}"
            ))
        })?;
        Self::given(p)
    }

    /// A period given as a number of seconds: positive and finite.
    pub fn given(p: Real) -> Result<Self> {
        if p.is_finite() && p > 0.0 {
            Ok(Self::Given(p))
        } else {
            Err(ApiError::Argument(format!(
                "period must be positive and finite, got {}",
                crate::error::num(p)
            )))
        }
    }
}

/// What to encode with (the options of `vap encode`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    pub basis: BasisName,
    pub order: usize,
    pub delta: DeltaChoice,
    pub endpoints: Endpoints,
    pub fit: Fit,
    /// The near fit's reach r (a fraction of the path's extent).
    pub reach: Real,
    /// Uniform unless [`Settings::with_timing`] says otherwise.
    pub timing: TimingName,
}

impl Settings {
    /// Checks the options together: a fixed δ needs N-Bernstein, the near fit a basis with
    /// points on the path (not power). `delta` is `None` for `"auto"` given as text by default.
    pub fn new(
        basis: &str,
        order: i64,
        delta: DeltaChoice,
        endpoints: &str,
        fit: &str,
        reach: Real,
    ) -> Result<Self> {
        let basis = BasisName::parse(basis)?;
        let order = check_order(order)?;
        let endpoints = match endpoints.trim().to_ascii_lowercase().as_str() {
            "pinned" => Endpoints::Pinned,
            "paper" => Endpoints::Paper,
            _ => {
                return Err(ApiError::other(
                    "endpoints",
                    format!("must be \"pinned\" or \"paper\", got {endpoints:?}"),
                ));
            }
        };
        let fit = match fit.trim().to_ascii_lowercase().as_str() {
            "free" => Fit::Free,
            "near" => Fit::Near,
            _ => {
                return Err(ApiError::other(
                    "fit",
                    format!("must be \"free\" or \"near\", got {fit:?}"),
                ));
            }
        };
        if !(reach.is_finite() && reach >= 0.0) {
            return Err(ApiError::Argument(format!(
                "reach must be finite and at least 0, got {reach}"
            )));
        }
        if matches!(delta, DeltaChoice::Fixed(_)) && basis != BasisName::NBernstein {
            return Err(ApiError::Argument(
                "delta applies only to basis=\"nbernstein\"".to_owned(),
            ));
        }
        if fit == Fit::Near && basis == BasisName::Power {
            return Err(ApiError::Argument(
                "fit=\"near\" needs basis=\"nbernstein\" or \"bernstein\" (the power basis has \
                 no points on the path)"
                    .to_owned(),
            ));
        }
        Ok(Self {
            basis,
            order,
            delta,
            endpoints,
            fit,
            reach,
            timing: TimingName::Uniform,
        })
    }

    /// The same settings with the attention timing `timing` (`"uniform"` or `"warped"`); any
    /// basis, endpoints and fit take either, as on the command line.
    pub fn with_timing(self, timing: &str) -> Result<Self> {
        Ok(Self {
            timing: TimingName::parse(timing)?,
            ..self
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn msg(r: Result<impl std::fmt::Debug>) -> String {
        r.err().map(|e| e.one_line()).unwrap_or_default()
    }

    #[test]
    fn options_are_checked_with_the_command_lines_messages() {
        let auto = DeltaChoice::Auto;
        let ok = Settings::new("NBernstein", 20, auto, "pinned", "free", 0.1).unwrap();
        assert_eq!(ok.basis, BasisName::NBernstein);
        assert_eq!(
            msg(Settings::new("nbernstein", 0, auto, "pinned", "free", 0.1)),
            "order must be from 1 to 1000, got 0"
        );
        assert_eq!(
            msg(Settings::new(
                "nbernstein",
                1001,
                auto,
                "pinned",
                "free",
                0.1
            )),
            "order must be from 1 to 1000, got 1001"
        );
        assert_eq!(
            msg(Settings::new("spline", 5, auto, "pinned", "free", 0.1)),
            "basis: must be \"nbernstein\", \"bernstein\" or \"power\", got \"spline\""
        );
        let fixed = DeltaChoice::fixed(50.0).unwrap();
        assert_eq!(
            msg(Settings::new("bernstein", 5, fixed, "pinned", "free", 0.1)),
            "delta applies only to basis=\"nbernstein\""
        );
        assert!(msg(Settings::new("power", 5, auto, "pinned", "near", 0.1)).contains("power"));
        assert!(msg(Settings::new("bernstein", 5, auto, "loose", "free", 0.1)).contains("loose"));
        assert!(
            msg(Settings::new(
                "bernstein",
                5,
                auto,
                "pinned",
                "free",
                Real::NAN
            ))
            .contains("reach")
        );
        assert_eq!(DeltaChoice::parse(" AUTO ").unwrap(), DeltaChoice::Auto);
        assert_eq!(
            DeltaChoice::parse("82.5").unwrap(),
            DeltaChoice::Fixed(82.5)
        );
        for bad in ["0", "-1", "nan", "inf", "x", ""] {
            assert!(
                DeltaChoice::parse(bad).is_err(),
                "{bad:?} should be refused"
            );
        }
        assert_eq!(
            msg(ok.with_timing("bent")),
            "timing: must be \"uniform\" or \"warped\", got \"bent\""
        );
        assert_eq!(
            ok.with_timing(" Warped ").unwrap().timing,
            TimingName::Warped
        );
        assert_eq!(PeriodChoice::parse("AUTO").unwrap(), PeriodChoice::Auto);
        assert_eq!(
            PeriodChoice::parse(" 2.5").unwrap(),
            PeriodChoice::Given(2.5)
        );
        assert_eq!(
            msg(PeriodChoice::parse("sometimes")),
            "period must be `auto` or a number of seconds: \"sometimes\""
        );
        assert_eq!(
            msg(PeriodChoice::given(-1.0)),
            "period must be positive and finite, got -1"
        );
        assert!(PeriodChoice::parse("inf").is_err() && PeriodChoice::parse("0").is_err());
        assert!(check_basis_size(1_000_000, 1000).is_err());
        assert!(check_basis_size(1000, 1000).is_ok());
    }
}
