//! What every plot shares: tick labels in data units that stay readable at any magnitude
//! (egui_plot's default rounds 2·10⁻⁵ to "0"). A leaf.

use egui_plot::Plot;

use crate::format::short_num;

/// `plot` with both axes' tick labels written by [`short_num`].
pub fn readable(plot: Plot<'_>) -> Plot<'_> {
    plot.x_axis_formatter(|mark, _| short_num(mark.value))
        .y_axis_formatter(|mark, _| short_num(mark.value))
}
