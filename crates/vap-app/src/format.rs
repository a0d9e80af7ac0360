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

/// A tick label for `v` on an axis whose ticks are `step` apart: as many decimals as the step
/// needs, so neighbouring ticks never print alike (0.0015 and 0.002 on a 0.0005 grid); values
/// outside 10⁻³…10⁵ in scientific notation, as [`short_num`] writes them; rounding noise
/// around zero prints as "0".
pub fn tick_label(v: f64, step: f64) -> String {
    let a = v.abs();
    if step.is_finite() && a < 1e-9 * step {
        return "0".into();
    }
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        return short_num(v);
    }
    let decimals = if step.is_finite() && step > 0.0 {
        (-step.log10()).ceil().clamp(0.0, 8.0) as usize
    } else {
        3
    };
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        "0".into()
    } else {
        s
    }
}

/// A size in bytes for a person: `812 bytes`, `4.2 MB`.
pub fn byte_size(bytes: usize) -> String {
    match bytes {
        0..1_000 => format!("{bytes} bytes"),
        1_000..1_000_000 => format!("{:.1} kB", bytes as f64 / 1e3),
        _ => format!("{:.1} MB", bytes as f64 / 1e6),
    }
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
    fn tick_labels_carry_the_decimals_of_the_step() {
        assert_eq!(tick_label(0.0015, 0.0005), "0.0015");
        assert_eq!(tick_label(0.002, 0.0005), "0.0020");
        assert_eq!(tick_label(0.5, 0.5), "0.5");
        assert_eq!(tick_label(20.0, 5.0), "20");
        assert_eq!(tick_label(-1e-17, 0.1), "0");
        assert_eq!(tick_label(2e5, 1e5), "2.00e5");
    }

    #[test]
    fn short_numbers() {
        assert_eq!(short_num(0.1), "0.1");
        assert_eq!(short_num(-0.0001), "-1.00e-4");
        assert_eq!(short_num(-0.0), "0");
        assert_eq!(short_num(123_456.0), "1.23e5");
    }
}
