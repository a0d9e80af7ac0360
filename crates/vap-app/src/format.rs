//! Numbers as the UI writes them: compact labels and tick steps. A leaf: every view uses it.

/// A compact number for labels.
pub fn short_num(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.2e}")
    } else {
        let s = format!("{v:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" { "0".into() } else { s.into() }
    }
}

/// A "nice" tick step (1, 2 or 5 × 10^k) for about `target` ticks over `range`.
pub fn nice_step(range: f64, target: f64) -> f64 {
    if !(range.is_finite() && range > 0.0) {
        return 1.0;
    }
    let raw = range / target.max(1.0);
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    let nice = if norm < 1.5 {
        1.0
    } else if norm < 3.5 {
        2.0
    } else if norm < 7.5 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_steps() {
        assert!((nice_step(10.0, 5.0) - 2.0).abs() < 1e-12);
        assert!((nice_step(1.0, 10.0) - 0.1).abs() < 1e-12);
        assert!((nice_step(0.0, 5.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn short_numbers() {
        assert_eq!(short_num(0.1), "0.1");
        assert_eq!(short_num(-0.0001), "-1.00e-4");
        assert_eq!(short_num(-0.0), "0");
        assert_eq!(short_num(123_456.0), "1.23e5");
    }
}
