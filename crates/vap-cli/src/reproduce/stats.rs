//! The report's numbers: medians that skip what is not finite, and numbers and percentages as
//! the report writes them. A leaf: the report and its evidence both use it.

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
