//! SVG figures for the reproduction report, drawn with plotters' SVG backend (text stays SVG
//! text: no fonts are embedded, so the files are small and editable).

use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// A colour-blind-safe palette (Okabe & Ito 2008).
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // green
    RGBColor(204, 121, 167), // purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky
    RGBColor(0, 0, 0),       // black
];

/// Light grey for data drawn underneath.
pub const DATA_GREY: RGBColor = RGBColor(170, 170, 170);

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    Line,
    Points,
    LinePoints,
    /// A thick line underneath the others (the data).
    Under,
}

/// One series of (x, y) values.
#[derive(Debug, Clone)]
pub struct Series {
    pub name: String,
    pub color: RGBColor,
    pub mark: Mark,
    pub points: Vec<(f64, f64)>,
}

impl Series {
    pub fn new(
        name: impl Into<String>,
        color: RGBColor,
        mark: Mark,
        points: Vec<(f64, f64)>,
    ) -> Self {
        Self {
            name: name.into(),
            color,
            mark,
            points: points
                .into_iter()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect(),
        }
    }
}

/// Axis scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    Linear,
    Log,
}

/// One panel: a caption, axis names and scales, the series, and optional x tick names.
#[derive(Debug, Clone)]
pub struct Panel {
    pub caption: String,
    pub x_desc: String,
    pub y_desc: String,
    pub x_scale: Scale,
    pub y_scale: Scale,
    pub series: Vec<Series>,
    /// Names for integer x positions (category axes), drawn instead of numbers.
    pub x_names: Option<Vec<String>>,
    /// Same units on both axes (trajectory plots).
    pub equal_aspect: bool,
    /// A fixed view (x from, x to, y from, y to) instead of the data's range; what lies outside
    /// is not drawn (lines are cut where they leave it). Linear axes only.
    pub view: Option<(f64, f64, f64, f64)>,
    /// Where the legend goes.
    pub legend: Legend,
}

/// Where a panel's legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Legend {
    /// Inside the plot, upper right.
    Inside,
    /// In a strip of its own right of the plot, so it never hides data.
    Right,
}

/// Width in pixels of the [`Legend::Right`] strip.
const LEGEND_STRIP: u32 = 200;

type DrawResult<T> = Result<T, String>;

fn err(e: impl std::fmt::Display) -> String {
    format!("drawing a figure: {e}")
}

/// The panels stacked in a grid of `cols` columns, as one SVG document.
pub fn svg(panels: &[Panel], cols: usize, panel_size: (u32, u32)) -> DrawResult<String> {
    let cols = cols.max(1);
    let rows = panels.len().div_ceil(cols).max(1);
    let size = (panel_size.0 * cols as u32, panel_size.1 * rows as u32);
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let areas = root.split_evenly((rows, cols));
        for (panel, area) in panels.iter().zip(&areas) {
            draw_panel(area, panel)?;
        }
        root.present().map_err(err)?;
    }
    Ok(out)
}

/// The data range of the panel's values along one axis, padded; positive only for log axes.
fn range(values: impl Iterator<Item = f64>, scale: Scale) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (scale == Scale::Linear || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return if scale == Scale::Log {
            (0.1, 10.0)
        } else {
            (0.0, 1.0)
        };
    }
    match scale {
        Scale::Log => {
            let (a, b) = (lo.log10().floor(), hi.log10().ceil());
            let b = if b <= a { a + 1.0 } else { b };
            (10f64.powf(a), 10f64.powf(b))
        }
        Scale::Linear => {
            let pad = if hi > lo {
                0.05 * (hi - lo)
            } else {
                0.5 * lo.abs().max(1.0)
            };
            (lo - pad, hi + pad)
        }
    }
}

fn draw_panel(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    panel: &Panel,
) -> DrawResult<()> {
    if panel.legend == Legend::Right {
        let width = area.dim_in_pixel().0;
        let (plot, strip) = area.split_horizontally(width.saturating_sub(LEGEND_STRIP));
        draw_legend_strip(&strip, panel)?;
        return draw_plot(&plot, panel);
    }
    draw_plot(area, panel)
}

/// The legend of [`Legend::Right`]: one line sample and name per named series, top down.
fn draw_legend_strip(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    panel: &Panel,
) -> DrawResult<()> {
    let style = ("sans-serif", 12)
        .into_font()
        .into_text_style(area)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let mut y = 48;
    for s in panel.series.iter().filter(|s| !s.name.is_empty()) {
        let color = s.color;
        area.draw(&PathElement::new(
            vec![(6, y), (28, y)],
            color.stroke_width(3),
        ))
        .map_err(err)?;
        if matches!(s.mark, Mark::Points | Mark::LinePoints) {
            area.draw(&Circle::new((17, y), 3, color.filled()))
                .map_err(err)?;
        }
        area.draw(&Text::new(s.name.clone(), (34, y), style.clone()))
            .map_err(err)?;
        y += 20;
    }
    Ok(())
}

fn draw_plot(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    panel: &Panel,
) -> DrawResult<()> {
    let mut xr = range(
        panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0)),
        panel.x_scale,
    );
    let mut yr = range(
        panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1)),
        panel.y_scale,
    );
    if let Some((x0, x1, y0, y1)) = panel.view {
        xr = (x0, x1);
        yr = (y0, y1);
    }
    if panel.equal_aspect {
        // Widen the shorter side so one unit is as long on both axes.
        let (w, h) = area.dim_in_pixel();
        let (w, h) = (
            f64::from(w.saturating_sub(90).max(1)),
            f64::from(h.saturating_sub(90).max(1)),
        );
        let (sx, sy) = ((xr.1 - xr.0) / w, (yr.1 - yr.0) / h);
        if sx > sy {
            let c = 0.5 * (yr.0 + yr.1);
            let half = 0.5 * sx * h;
            yr = (c - half, c + half);
        } else {
            let c = 0.5 * (xr.0 + xr.1);
            let half = 0.5 * sy * w;
            xr = (c - half, c + half);
        }
    }
    if let Some(names) = &panel.x_names {
        // A category axis: one tick (and name) per category, whatever plotters would pick.
        let x = Category(names.len());
        return match panel.y_scale {
            Scale::Linear => chart(area, panel, x, yr.0..yr.1),
            Scale::Log => chart(area, panel, x, (yr.0..yr.1).log_scale()),
        };
    }
    let clipped;
    let panel = if panel.view.is_some() {
        clipped = clip(panel, xr, yr);
        &clipped
    } else {
        panel
    };
    match (panel.x_scale, panel.y_scale) {
        (Scale::Linear, Scale::Linear) => chart(area, panel, xr.0..xr.1, yr.0..yr.1),
        (Scale::Linear, Scale::Log) => chart(area, panel, xr.0..xr.1, (yr.0..yr.1).log_scale()),
        (Scale::Log, Scale::Linear) => chart(area, panel, (xr.0..xr.1).log_scale(), yr.0..yr.1),
        (Scale::Log, Scale::Log) => chart(
            area,
            panel,
            (xr.0..xr.1).log_scale(),
            (yr.0..yr.1).log_scale(),
        ),
    }
}

/// The panel with only what lies inside the ranges: points outside dropped, lines cut into
/// the runs that stay inside (each run its own series, the first keeping the name).
fn clip(panel: &Panel, xr: (f64, f64), yr: (f64, f64)) -> Panel {
    let inside = |p: &(f64, f64)| p.0 >= xr.0 && p.0 <= xr.1 && p.1 >= yr.0 && p.1 <= yr.1;
    let mut series = Vec::new();
    for s in &panel.series {
        if s.mark == Mark::Points {
            series.push(Series {
                points: s.points.iter().copied().filter(inside).collect(),
                ..s.clone()
            });
            continue;
        }
        let mut first = true;
        for run in s.points.split(|p| !inside(p)).filter(|r| !r.is_empty()) {
            series.push(Series {
                name: if first { s.name.clone() } else { String::new() },
                points: run.to_vec(),
                ..s.clone()
            });
            first = false;
        }
        if first {
            // Nothing inside: keep the legend entry.
            series.push(Series {
                points: Vec::new(),
                ..s.clone()
            });
        }
    }
    Panel {
        series,
        ..panel.clone()
    }
}

/// A category axis of `n` slots at 0 … n−1: every slot is a key point.
#[derive(Debug, Clone, Copy)]
struct Category(usize);

impl Ranged for Category {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let span = self.0.max(1) as f64;
        let frac = (value + 0.5) / span;
        limit.0 + (frac * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<Hint: plotters::coord::ranged1d::KeyPointHint>(&self, _hint: Hint) -> Vec<f64> {
        (0..self.0).map(|i| i as f64).collect()
    }

    fn range(&self) -> std::ops::Range<f64> {
        -0.5..self.0 as f64 - 0.5
    }
}

fn chart<X, Y>(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    panel: &Panel,
    x: X,
    y: Y,
) -> DrawResult<()>
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .caption(&panel.caption, ("sans-serif", 17))
        .x_label_area_size(if panel.x_names.is_some() { 110 } else { 40 })
        .y_label_area_size(62)
        .build_cartesian_2d(x, y)
        .map_err(err)?;
    let names = panel.x_names.clone();
    let name_of = move |v: &f64| -> String {
        match &names {
            Some(n) => {
                let i = v.round();
                if (v - i).abs() < 1e-6 && i >= 0.0 {
                    n.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            }
            None => short(*v),
        }
    };
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(panel.x_desc.as_str())
        .y_desc(panel.y_desc.as_str())
        .light_line_style(RGBColor(235, 235, 235))
        .label_style(("sans-serif", 12))
        .x_label_formatter(&name_of)
        .y_label_formatter(&|v| short(*v));
    if let Some(n) = &panel.x_names {
        // The names are drawn below (rotated, starting at the axis), not by the mesh.
        mesh.x_labels(n.len() + 1)
            .x_label_formatter(&|_| String::new());
    }
    mesh.draw().map_err(err)?;
    if let Some(names) = &panel.x_names {
        let bottom = chart.y_range().start;
        let style = ("sans-serif", 12)
            .into_font()
            .transform(FontTransform::Rotate90)
            .into_text_style(area)
            .pos(Pos::new(HPos::Left, VPos::Center));
        chart
            .draw_series(names.iter().enumerate().map(|(i, name)| {
                EmptyElement::at((i as f64, bottom))
                    + Text::new(name.clone(), (0, 8), style.clone())
            }))
            .map_err(err)?;
    }
    for s in &panel.series {
        let color = s.color;
        let anno = match s.mark {
            Mark::Under => chart
                .draw_series(LineSeries::new(
                    s.points.iter().copied(),
                    color.stroke_width(5),
                ))
                .map_err(err)?,
            Mark::Line => chart
                .draw_series(LineSeries::new(
                    s.points.iter().copied(),
                    color.stroke_width(2),
                ))
                .map_err(err)?,
            Mark::Points => chart
                .draw_series(s.points.iter().map(|&p| Circle::new(p, 3, color.filled())))
                .map_err(err)?,
            Mark::LinePoints => {
                chart
                    .draw_series(LineSeries::new(
                        s.points.iter().copied(),
                        color.stroke_width(1),
                    ))
                    .map_err(err)?;
                chart
                    .draw_series(s.points.iter().map(|&p| Circle::new(p, 3, color.filled())))
                    .map_err(err)?
            }
        };
        if !s.name.is_empty() {
            anno.label(s.name.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(3))
            });
        }
    }
    if panel.legend == Legend::Inside && panel.series.iter().any(|s| !s.name.is_empty()) {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(200, 200, 200))
            .label_font(("sans-serif", 12))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

/// A tick label: plain for ordinary magnitudes, 1e±k otherwise.
fn short(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if (1e-2..1e4).contains(&a) {
        let s = format!("{v:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_owned()
    } else {
        let e = a.log10().round();
        if (a / 10f64.powf(e) - 1.0).abs() < 1e-6 {
            format!("{}1e{}", if v < 0.0 { "-" } else { "" }, e as i64)
        } else {
            format!("{v:.1e}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_svg_with_every_scale_holds_its_series() {
        let pts: Vec<(f64, f64)> = (1..20).map(|i| (f64::from(i), f64::from(i * i))).collect();
        let panels: Vec<Panel> = [Scale::Linear, Scale::Log]
            .iter()
            .flat_map(|&xs| {
                let pts = pts.clone();
                [Scale::Linear, Scale::Log]
                    .into_iter()
                    .map(move |ys| Panel {
                        caption: format!("{xs:?}/{ys:?}"),
                        x_desc: "x".into(),
                        y_desc: "y".into(),
                        x_scale: xs,
                        y_scale: ys,
                        series: vec![Series::new(
                            "squares",
                            PALETTE[0],
                            Mark::LinePoints,
                            pts.clone(),
                        )],
                        x_names: None,
                        equal_aspect: false,
                        view: None,
                        legend: Legend::Inside,
                    })
            })
            .collect();
        let s = svg(&panels, 2, (400, 300)).unwrap();
        assert!(s.starts_with("<svg") && s.trim_end().ends_with("</svg>"));
        assert_eq!(
            s.matches("<circle").count(),
            4 * 19,
            "every point of every panel"
        );
        assert!(s.contains("Log/Log") && s.contains("squares"));
    }

    #[test]
    fn empty_and_non_finite_series_still_draw() {
        let p = Panel {
            caption: "empty".into(),
            x_desc: String::new(),
            y_desc: String::new(),
            x_scale: Scale::Log,
            y_scale: Scale::Log,
            series: vec![Series::new(
                "",
                PALETTE[1],
                Mark::Line,
                vec![(f64::NAN, 1.0), (0.0, -1.0)],
            )],
            x_names: Some(vec!["a".into()]),
            equal_aspect: true,
            view: None,
            legend: Legend::Right,
        };
        assert!(svg(&[p], 1, (300, 200)).unwrap().contains("empty"));
    }

    #[test]
    fn a_view_cuts_lines_and_drops_points_outside_it() {
        let line: Vec<(f64, f64)> = (0..10).map(|i| (f64::from(i), 0.0)).collect();
        let mut far = line.clone();
        far[4] = (4.0, 1e4); // one point far off cuts the line in two
        let p = Panel {
            caption: "zoom".into(),
            x_desc: String::new(),
            y_desc: String::new(),
            x_scale: Scale::Linear,
            y_scale: Scale::Linear,
            series: vec![
                Series::new("curve", PALETTE[0], Mark::Line, far),
                Series::new(
                    "points",
                    PALETTE[1],
                    Mark::Points,
                    vec![(1.0, 0.0), (2.0, -5e3)],
                ),
            ],
            x_names: None,
            equal_aspect: false,
            view: Some((-1.0, 10.0, -1.0, 1.0)),
            legend: Legend::Right,
        };
        let c = clip(&p, (-1.0, 10.0), (-1.0, 1.0));
        let lines: Vec<usize> = c
            .series
            .iter()
            .filter(|s| s.mark == Mark::Line)
            .map(|s| s.points.len())
            .collect();
        assert_eq!(lines, [4, 5], "two runs, the far point left out");
        assert_eq!(c.series.iter().filter(|s| s.name == "curve").count(), 1);
        let pts = c.series.iter().find(|s| s.mark == Mark::Points).unwrap();
        assert_eq!(pts.points, [(1.0, 0.0)]);
        let svg = svg(&[p], 1, (600, 300)).unwrap();
        // The point inside, and the legend strip's sample of the points series.
        assert_eq!(
            svg.matches("<circle").count(),
            2,
            "the far point is not drawn"
        );
        assert!(
            svg.contains("curve") && svg.contains("points"),
            "the legend strip"
        );
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(short(1e6), "1e6");
        assert_eq!(short(0.5), "0.5");
        assert_eq!(short(120.0), "120");
        assert_eq!(short(-1e-5), "-1e-5");
    }
}
