//! The report's numbers: medians that skip what is not finite, numbers and percentages as the
//! report writes them, and its Markdown tables. A leaf: the report and its evidence both use it.

use std::fmt::Write as _;

use vap_core::Real;

/// The median of finite values (NaN for none).
pub(super) fn median(mut v: Vec<Real>) -> Real {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return Real::NAN;
    }
    v.sort_by(Real::total_cmp);
    let k = v.len() / 2;
    if v.len() % 2 == 1 {
        v[k]
    } else {
        0.5 * (v[k - 1] + v[k])
    }
}

/// A percentage with one decimal: `12.3%`.
pub(super) fn pct(v: Real) -> String {
    format!("{v:.1}%")
}

/// A number as the CLI writes it (`output::fmt_num`).
pub(super) fn num(v: Real) -> String {
    crate::output::fmt_num(v)
}

/// A Markdown table: the header row, its rule, then one row per item of `rows`.
pub(super) fn table<R: AsRef<[String]>>(
    s: &mut String,
    header: &[&str],
    rows: impl IntoIterator<Item = R>,
) {
    let _ = writeln!(s, "| {} |", header.join(" | "));
    let _ = writeln!(s, "|{}", "---|".repeat(header.len()));
    for row in rows {
        let _ = writeln!(s, "| {} |", row.as_ref().join(" | "));
    }
}
