//! Value parsers for the command line. Each refuses a bad value with a message that says what is
//! allowed and ends with the offending value; clap turns it into a usage error (exit status 2).

use vap_core::basis::MAX_ORDER;
use vap_core::dmp::MAX_WEIGHTS;

/// The most uniform samples `vap manipulability --samples` accepts (bounds memory: m × (n+1)).
pub const MAX_SAMPLES: usize = 1_000_000;

pub use vap_io::limits::{MAX_BASIS_VALUES, check_basis_size};

/// Refuses a DMP design matrix of m samples × K weights over [`MAX_BASIS_VALUES`].
pub fn check_dmp_size(samples: usize, weights: usize) -> Result<(), String> {
    let values = samples.saturating_mul(weights);
    if values > MAX_BASIS_VALUES {
        return Err(format!(
            "{weights} DMP weights on {samples} samples need a design matrix of {values} values, \
             over the limit of {MAX_BASIS_VALUES}: lower --weights or resample to fewer samples"
        ));
    }
    Ok(())
}

/// Refuses, before any work, the orders of a list that `samples` cannot carry (order n needs
/// n + 1 samples) and a basis matrix over [`MAX_BASIS_VALUES`] for the largest of them.
pub fn check_orders_fit(samples: usize, orders: &[usize]) -> Result<(), String> {
    let Some(&max) = orders.iter().max() else {
        return Ok(());
    };
    if max.saturating_add(1) > samples {
        let higher = orders
            .iter()
            .filter(|&&n| n.saturating_add(1) > samples)
            .count();
        return Err(format!(
            "order {max} needs at least {} samples (order + 1), got {samples}: ask for orders \
             up to {}{}",
            max.saturating_add(1),
            samples.saturating_sub(1),
            how_many(higher, orders.len(), "higher")
        ));
    }
    check_basis_size(samples, max)
}

/// Refuses, before any work, the DMP weight counts of a list that `samples` cannot carry (K
/// weights need K samples) and a design matrix over [`MAX_BASIS_VALUES`] for the largest.
pub fn check_weights_fit(samples: usize, weights: &[usize]) -> Result<(), String> {
    let Some(&max) = weights.iter().max() else {
        return Ok(());
    };
    if max > samples {
        let more = weights.iter().filter(|&&k| k > samples).count();
        return Err(format!(
            "{max} DMP weights need at least {max} samples, got {samples}: ask for at most \
             {samples} weights{}",
            how_many(more, weights.len(), "more")
        ));
    }
    check_dmp_size(samples, max)
}

/// ` (B of the A asked for are …)` where some of a list are refused, nothing where all are.
fn how_many(refused: usize, asked: usize, comparison: &str) -> String {
    if refused < asked {
        format!(" ({refused} of the {asked} asked for are {comparison})")
    } else {
        String::new()
    }
}

/// The most orders (or weight counts) one `--order` (`--weights`) list or range may name.
pub const MAX_ORDERS: usize = 1000;

/// `--delta auto|X`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DeltaArg {
    /// Search δ (docs/method.md §3, eq. 7).
    Auto,
    /// A δ given by the user (positive, finite).
    Fixed(f64),
}

/// One or more orders: `N`, `A,B,C`, `A..B` (B excluded) or `A..=B`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OrderSpec {
    /// The orders, in the order given, each in 1..=MAX_ORDER.
    pub orders: Vec<usize>,
    /// Whether the user named one order (`N`) rather than a list or a range.
    pub single: bool,
}

/// A basis order n ∈ [1, MAX_ORDER].
pub fn parse_order(s: &str) -> Result<usize, String> {
    parse_count(s, "order", MAX_ORDER)
}

/// `N`, `A,B,…`, `A..B` or `A..=B`.
pub fn parse_orders(s: &str) -> Result<OrderSpec, String> {
    parse_counts(s, "order", "orders", MAX_ORDER)
}

/// DMP weights K ∈ [1, MAX_WEIGHTS]: `K`, `A,B,…`, `A..B` or `A..=B` (the same forms as
/// `--order`; the spec's `orders` are then numbers of weights).
pub fn parse_weights(s: &str) -> Result<OrderSpec, String> {
    parse_counts(s, "weights", "weight counts", MAX_WEIGHTS)
}

/// One count (an order, a number of weights) in 1..=max; `what` names it in the message.
fn parse_count(s: &str, what: &str, max: usize) -> Result<usize, String> {
    let n: usize = s
        .trim()
        .parse()
        .map_err(|_| format!("{what} must be a whole number from 1 to {max}: {s:?}"))?;
    if n == 0 || n > max {
        return Err(format!("{what} must be from 1 to {max}, got {n}"));
    }
    Ok(n)
}

/// `N`, `A,B,…`, `A..B` or `A..=B` of counts in 1..=max.
fn parse_counts(s: &str, what: &str, plural: &str, max: usize) -> Result<OrderSpec, String> {
    let s = s.trim();
    let one = |v: &str| parse_count(v, what, max);
    let range = |a: &str, b: &str, inclusive: bool| -> Result<Vec<usize>, String> {
        let lo = one(a)?;
        let hi: usize = b
            .trim()
            .parse()
            .map_err(|_| format!("{what} range end must be a whole number: {b:?}"))?;
        let hi = if inclusive { hi } else { hi.saturating_sub(1) };
        if hi > max {
            return Err(format!("{what} must be from 1 to {max}, got {hi}"));
        }
        if hi < lo {
            return Err(format!("{what} range is empty: {s:?}"));
        }
        Ok((lo..=hi).collect())
    };
    let (orders, single) = if let Some((a, b)) = s.split_once("..=") {
        (range(a, b, true)?, false)
    } else if let Some((a, b)) = s.split_once("..") {
        (range(a, b, false)?, false)
    } else if s.contains(',') {
        let orders = s.split(',').map(one).collect::<Result<Vec<_>, _>>()?;
        (orders, false)
    } else {
        (vec![one(s)?], true)
    };
    if orders.len() > MAX_ORDERS {
        return Err(format!(
            "at most {MAX_ORDERS} {plural} at once, got {}",
            orders.len()
        ));
    }
    Ok(OrderSpec { orders, single })
}

/// `auto` or a positive finite δ.
pub fn parse_delta(s: &str) -> Result<DeltaArg, String> {
    if s.trim().eq_ignore_ascii_case("auto") {
        return Ok(DeltaArg::Auto);
    }
    parse_fixed_delta(s).map(DeltaArg::Fixed)
}

/// A positive finite δ.
pub fn parse_fixed_delta(s: &str) -> Result<f64, String> {
    let d: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("delta must be `auto` or a positive number: {s:?}"))?;
    if !(d.is_finite() && d > 0.0) {
        return Err(format!("delta must be positive and finite, got {s}"));
    }
    Ok(d)
}

/// `--period`: `auto` (estimated from the samples) or a cycle's length in seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PeriodArg {
    /// Estimated from the samples (several cycles).
    Auto,
    /// This many seconds.
    Secs(f64),
}

/// `auto` or a positive finite number of seconds.
pub fn parse_period(s: &str) -> Result<PeriodArg, String> {
    if s.trim().eq_ignore_ascii_case("auto") {
        return Ok(PeriodArg::Auto);
    }
    let p: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("period must be `auto` or a number of seconds: {s:?}"))?;
    if !(p.is_finite() && p > 0.0) {
        return Err(format!("period must be positive and finite, got {s}"));
    }
    Ok(PeriodArg::Secs(p))
}

/// The near fit's reach: a finite fraction of the extent, at least 0.
pub fn parse_reach(s: &str) -> Result<f64, String> {
    let r: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("reach must be a number (a fraction of the path's extent): {s:?}"))?;
    if !(r.is_finite() && r >= 0.0) {
        return Err(format!("reach must be finite and at least 0, got {s}"));
    }
    Ok(r)
}

/// A 1-based demonstration index.
pub fn parse_demo(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(k) if k >= 1 => Ok(k),
        _ => Err(format!(
            "demo must be a whole number from 1 (the first demonstration): {s:?}"
        )),
    }
}

/// A positive finite sample rate in Hz.
pub fn parse_rate(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(r) if r.is_finite() && r > 0.0 => Ok(r),
        _ => Err(format!(
            "sample rate must be a positive number of Hz: {s:?}"
        )),
    }
}

/// A number of samples in [2, MAX_SAMPLES].
pub fn parse_samples(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(m) if (2..=MAX_SAMPLES).contains(&m) => Ok(m),
        _ => Err(format!(
            "samples must be a whole number from 2 to {MAX_SAMPLES}: {s:?}"
        )),
    }
}

/// The most coordinates a point given on the command line may have.
pub const MAX_POINT_DIMS: usize = 10_000;

/// A point given as `X,Y[,Z…]` (one value to clap, not a list of values).
#[derive(Debug, Clone, PartialEq)]
pub struct Point(pub Vec<f64>);

/// A point `X,Y[,Z…]`: comma-separated finite numbers.
pub fn parse_point(s: &str) -> Result<Point, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() > MAX_POINT_DIMS {
        return Err(format!(
            "a point may have at most {MAX_POINT_DIMS} coordinates, got {}",
            parts.len()
        ));
    }
    parts
        .iter()
        .enumerate()
        .map(|(i, p)| match p.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(format!(
                "a point is comma-separated finite numbers X,Y[,Z…]: coordinate {} is {p:?}",
                i + 1
            )),
        })
        .collect::<Result<Vec<f64>, String>>()
        .map(Point)
}

/// The most L-BFGS iterations `vap optimize --max-iterations` accepts.
pub const MAX_ITERATIONS: usize = 1_000_000;

/// A weight of eq. 13 (α, β): finite and non-negative.
pub fn parse_weight(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(w) if w.is_finite() && w >= 0.0 => Ok(w),
        _ => Err(format!("weight must be a finite number, 0 or more: {s:?}")),
    }
}

/// A fraction in [0, 1].
pub fn parse_fraction(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(r) if (0.0..=1.0).contains(&r) => Ok(r),
        _ => Err(format!("must be a number from 0 to 1: {s:?}")),
    }
}

/// An iteration budget in [0, MAX_ITERATIONS] (0 reports the start).
pub fn parse_iterations(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(k) if k <= MAX_ITERATIONS => Ok(k),
        _ => Err(format!(
            "iterations must be a whole number from 0 to {MAX_ITERATIONS}: {s:?}"
        )),
    }
}

/// The largest feature length or count (`--deviation-len`, `--curvature-grid`, `--fft-bins`).
pub const MAX_FEATURE_LEN: usize = 10_000;

/// A feature length or count in [1, MAX_FEATURE_LEN]; the lower bounds of each (L ≥ 2, K ≥ 4,
/// F ≤ K/2 + 1) are the core's, checked together once all are parsed.
pub fn parse_feature_len(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if (1..=MAX_FEATURE_LEN).contains(&n) => Ok(n),
        _ => Err(format!(
            "must be a whole number from 1 to {MAX_FEATURE_LEN}: {s:?}"
        )),
    }
}

/// A positive finite t-SNE perplexity.
pub fn parse_perplexity(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(p) if p.is_finite() && p > 0.0 => Ok(p),
        _ => Err(format!("perplexity must be a positive number: {s:?}")),
    }
}

/// The most t-SNE steps.
pub const MAX_TSNE_ITERATIONS: usize = 100_000;

/// A number of t-SNE steps in [1, MAX_TSNE_ITERATIONS].
pub fn parse_tsne_iterations(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if (1..=MAX_TSNE_ITERATIONS).contains(&n) => Ok(n),
        _ => Err(format!(
            "iterations must be a whole number from 1 to {MAX_TSNE_ITERATIONS}: {s:?}"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_parse_or_say_which_coordinate_is_bad() {
        assert_eq!(parse_point("1.5,-2").unwrap().0, vec![1.5, -2.0]);
        assert_eq!(parse_point(" 3 ").unwrap().0, vec![3.0]);
        let e = parse_point("1,x,3").unwrap_err();
        assert!(e.contains("coordinate 2") && e.contains("\"x\""), "{e}");
        assert!(parse_point("1,inf").unwrap_err().contains("coordinate 2"));
        assert!(parse_point("").is_err());
        assert!(parse_point("1,,2").is_err());
    }

    #[test]
    fn orders() {
        assert_eq!(parse_orders("7").unwrap().orders, vec![7]);
        assert!(parse_orders("7").unwrap().single);
        assert_eq!(parse_orders("1..4").unwrap().orders, vec![1, 2, 3]);
        assert_eq!(parse_orders("1..=4").unwrap().orders, vec![1, 2, 3, 4]);
        assert_eq!(parse_orders("10,20, 30").unwrap().orders, vec![10, 20, 30]);
        for bad in [
            "0", "1001", "abc", "5..5", "5..=4", "0..3", "1..2000", "", "-3", "1,,2",
        ] {
            assert!(parse_orders(bad).is_err(), "{bad:?} should be refused");
        }
    }

    #[test]
    fn weights() {
        assert_eq!(parse_weights("20").unwrap().orders, vec![20]);
        assert_eq!(
            parse_weights("5,10,20,50").unwrap().orders,
            vec![5, 10, 20, 50]
        );
        assert_eq!(parse_weights("1..=3").unwrap().orders, vec![1, 2, 3]);
        assert_eq!(
            parse_weights("0"),
            Err("weights must be from 1 to 1000, got 0".to_string())
        );
        for bad in ["1001", "x", "", "-1", "3..3", "1..=1001"] {
            assert!(parse_weights(bad).is_err(), "{bad:?} should be refused");
        }
        // The order messages are as they were.
        assert_eq!(
            parse_orders("0"),
            Err("order must be from 1 to 1000, got 0".to_string())
        );
        assert!(check_dmp_size(1000, 1000).is_ok());
        assert!(check_dmp_size(1 << 20, 1000).is_err());
    }

    #[test]
    fn deltas() {
        assert_eq!(parse_delta("auto"), Ok(DeltaArg::Auto));
        assert_eq!(parse_delta("AUTO"), Ok(DeltaArg::Auto));
        assert_eq!(parse_delta("82.5"), Ok(DeltaArg::Fixed(82.5)));
        for bad in ["0", "-1", "nan", "inf", "1e999", "x", ""] {
            assert!(parse_delta(bad).is_err(), "{bad:?} should be refused");
        }
    }

    #[test]
    fn small_numbers() {
        assert_eq!(parse_demo("3"), Ok(3));
        assert!(parse_demo("0").is_err());
        assert!(parse_rate("0").is_err());
        assert!(parse_rate("NaN").is_err());
        assert_eq!(parse_rate("30"), Ok(30.0));
        assert!(parse_samples("1").is_err());
        assert!(parse_samples("10000000").is_err());
        assert!(check_basis_size(1000, 1000).is_ok());
        assert!(check_basis_size(1_000_000, 1000).is_err());
        assert!(check_basis_size(usize::MAX, usize::MAX).is_err());
        assert_eq!(parse_weight("5e-4"), Ok(5e-4));
        assert_eq!(parse_weight("0"), Ok(0.0));
        for bad in ["-1", "nan", "inf", "x", ""] {
            assert!(parse_weight(bad).is_err(), "{bad:?} should be refused");
        }
        assert_eq!(parse_fraction("0.1"), Ok(0.1));
        assert!(parse_fraction("1.5").is_err() && parse_fraction("-0.1").is_err());
        assert_eq!(parse_iterations("0"), Ok(0));
        assert!(parse_iterations("-1").is_err());
        assert!(parse_iterations("10000000").is_err());
    }
}
