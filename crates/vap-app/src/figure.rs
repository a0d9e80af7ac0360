//! Figures for slides: the canvas and the plots as SVG (written from the app's own geometry)
//! and as PNG (a screenshot of the frame, cropped, encoded with the `png` crate).
//!
//! The canvas draws itself as a [`Scene`], a list of primitives in screen points; the painter
//! and the SVG writer read the same list, so the SVG is what is on screen, as vectors.

use std::fmt::Write as _;

use egui::{Align, Align2, Color32, FontId, Pos2, Rect, Shape, Stroke, pos2};

/// One thing drawn on the canvas, in screen points.
#[derive(Debug, Clone, PartialEq)]
pub enum Prim {
    /// A filled rectangle.
    Rect { rect: Rect, fill: Color32 },
    /// An open polyline, dashed when `dash` is (dash, gap) lengths.
    Line {
        points: Vec<Pos2>,
        width: f32,
        color: Color32,
        dash: Option<(f32, f32)>,
    },
    /// A filled circle with an outline.
    Circle {
        center: Pos2,
        radius: f32,
        fill: Color32,
        stroke: Stroke,
    },
    /// A closed, filled polygon with an outline.
    Polygon {
        points: Vec<Pos2>,
        fill: Color32,
        stroke: Stroke,
    },
    /// Text anchored at `pos`.
    Text {
        pos: Pos2,
        anchor: Align2,
        text: String,
        size: f32,
        color: Color32,
        monospace: bool,
    },
}

/// What the canvas drew last frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The canvas rectangle (screen points).
    pub rect: Rect,
    /// Back to front.
    pub prims: Vec<Prim>,
}

impl Default for Scene {
    fn default() -> Self {
        Self::new(Rect::NOTHING)
    }
}

impl Scene {
    /// An empty scene over `rect`.
    pub fn new(rect: Rect) -> Self {
        Self {
            rect,
            prims: Vec::new(),
        }
    }

    /// Adds a primitive.
    pub fn push(&mut self, prim: Prim) {
        self.prims.push(prim);
    }

    /// Paints the scene.
    pub fn paint(&self, painter: &egui::Painter) {
        for prim in &self.prims {
            match prim {
                Prim::Rect { rect, fill } => {
                    painter.rect_filled(*rect, 0.0, *fill);
                }
                Prim::Line {
                    points,
                    width,
                    color,
                    dash,
                } => {
                    let stroke = Stroke::new(*width, *color);
                    match dash {
                        Some((dash, gap)) => {
                            painter.extend(Shape::dashed_line(points, stroke, *dash, *gap));
                        }
                        None => {
                            painter.add(Shape::line(points.clone(), stroke));
                        }
                    }
                }
                Prim::Circle {
                    center,
                    radius,
                    fill,
                    stroke,
                } => {
                    painter.circle(*center, *radius, *fill, *stroke);
                }
                Prim::Polygon {
                    points,
                    fill,
                    stroke,
                } => {
                    painter.add(Shape::convex_polygon(points.clone(), *fill, *stroke));
                }
                Prim::Text {
                    pos,
                    anchor,
                    text,
                    size,
                    color,
                    monospace,
                } => {
                    let font = if *monospace {
                        FontId::monospace(*size)
                    } else {
                        FontId::proportional(*size)
                    };
                    painter.text(*pos, *anchor, text, font, *color);
                }
            }
        }
    }

    /// The scene as a standalone SVG document, the canvas rectangle as its view box (origin at
    /// the canvas's top left, one unit per screen point).
    pub fn to_svg(&self) -> String {
        let w = self.rect.width().max(1.0);
        let h = self.rect.height().max(1.0);
        let origin = self.rect.min;
        let mut svg = Svg::new(w, h);
        // Far-away points (Bernstein VAPs) are clipped to the view box.
        svg.open_clip(w, h);
        let at = |p: Pos2| pos2(p.x - origin.x, p.y - origin.y);
        for prim in &self.prims {
            match prim {
                Prim::Rect { rect, fill } => {
                    svg.rect(Rect::from_min_max(at(rect.min), at(rect.max)), *fill);
                }
                Prim::Line {
                    points,
                    width,
                    color,
                    dash,
                } => {
                    let pts: Vec<Pos2> = points.iter().map(|&p| at(p)).collect();
                    svg.polyline(&pts, *width, *color, *dash);
                }
                Prim::Circle {
                    center,
                    radius,
                    fill,
                    stroke,
                } => svg.circle(at(*center), *radius, *fill, *stroke),
                Prim::Polygon {
                    points,
                    fill,
                    stroke,
                } => {
                    let pts: Vec<Pos2> = points.iter().map(|&p| at(p)).collect();
                    svg.polygon(&pts, *fill, *stroke);
                }
                Prim::Text {
                    pos,
                    anchor,
                    text,
                    size,
                    color,
                    monospace,
                } => svg.text(at(*pos), *anchor, text, *size, *color, *monospace),
            }
        }
        svg.close_clip();
        svg.finish()
    }
}

/// A minimal SVG writer: numbers with two decimals, colours as `#rrggbb` with opacity.
struct Svg {
    out: String,
}

fn num(v: f32) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// `attr="#rrggbb"` and, if not opaque, `attr-opacity="a"` (unmultiplied).
fn paint_attr(attr: &str, c: Color32) -> String {
    let [r, g, b, a] = c.to_srgba_unmultiplied();
    let mut s = format!(r##"{attr}="#{r:02x}{g:02x}{b:02x}""##);
    if a < 255 {
        let _ = write!(s, r#" {attr}-opacity="{}""#, num(f32::from(a) / 255.0));
    }
    s
}

fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            c if c.is_control() => {}
            c => s.push(c),
        }
    }
    s
}

fn points_attr(points: &[Pos2]) -> String {
    let mut s = String::with_capacity(points.len() * 14);
    for (k, p) in points
        .iter()
        .filter(|p| p.x.is_finite() && p.y.is_finite())
        .enumerate()
    {
        if k > 0 {
            s.push(' ');
        }
        let _ = write!(s, "{},{}", num(p.x), num(p.y));
    }
    s
}

impl Svg {
    fn new(w: f32, h: f32) -> Self {
        let (w, h) = (num(w), num(h));
        Self {
            out: format!(
                "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
                 <svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" \
                 viewBox=\"0 0 {w} {h}\" font-family=\"Helvetica, Arial, sans-serif\">\n"
            ),
        }
    }

    fn open_clip(&mut self, w: f32, h: f32) {
        let _ = writeln!(
            self.out,
            "<defs><clipPath id=\"view\"><rect width=\"{}\" height=\"{}\"/></clipPath></defs>\n<g clip-path=\"url(#view)\">",
            num(w),
            num(h)
        );
    }

    fn close_clip(&mut self) {
        self.out.push_str("</g>\n");
    }

    fn rect(&mut self, r: Rect, fill: Color32) {
        let _ = writeln!(
            self.out,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" {}/>",
            num(r.min.x),
            num(r.min.y),
            num(r.width()),
            num(r.height()),
            paint_attr("fill", fill)
        );
    }

    fn polyline(&mut self, points: &[Pos2], width: f32, color: Color32, dash: Option<(f32, f32)>) {
        if points.len() < 2 {
            return;
        }
        let dash = dash.map_or(String::new(), |(d, g)| {
            format!(" stroke-dasharray=\"{} {}\"", num(d), num(g))
        });
        let _ = writeln!(
            self.out,
            "<polyline fill=\"none\" {} stroke-width=\"{}\" stroke-linejoin=\"round\" stroke-linecap=\"round\"{dash} points=\"{}\"/>",
            paint_attr("stroke", color),
            num(width),
            points_attr(points)
        );
    }

    fn circle(&mut self, c: Pos2, r: f32, fill: Color32, stroke: Stroke) {
        let _ = writeln!(
            self.out,
            "<circle cx=\"{}\" cy=\"{}\" r=\"{}\" {} {} stroke-width=\"{}\"/>",
            num(c.x),
            num(c.y),
            num(r),
            paint_attr("fill", fill),
            paint_attr("stroke", stroke.color),
            num(stroke.width)
        );
    }

    fn polygon(&mut self, points: &[Pos2], fill: Color32, stroke: Stroke) {
        let _ = writeln!(
            self.out,
            "<polygon {} {} stroke-width=\"{}\" points=\"{}\"/>",
            paint_attr("fill", fill),
            paint_attr("stroke", stroke.color),
            num(stroke.width),
            points_attr(points)
        );
    }

    fn text(&mut self, p: Pos2, anchor: Align2, text: &str, size: f32, color: Color32, mono: bool) {
        let text_anchor = match anchor.x() {
            Align::Min => "start",
            Align::Center => "middle",
            Align::Max => "end",
        };
        // Baseline from the anchor: SVG positions text by its alphabetic baseline.
        let y = match anchor.y() {
            Align::Min => p.y + 0.8 * size,
            Align::Center => p.y + 0.35 * size,
            Align::Max => p.y - 0.22 * size,
        };
        let family = if mono {
            " font-family=\"DejaVu Sans Mono, Menlo, Consolas, monospace\""
        } else {
            ""
        };
        let _ = writeln!(
            self.out,
            "<text x=\"{}\" y=\"{}\" font-size=\"{}\" text-anchor=\"{text_anchor}\"{family} {}>{}</text>",
            num(p.x),
            num(y),
            num(size),
            paint_attr("fill", color),
            escape(text)
        );
    }

    fn finish(mut self) -> String {
        self.out.push_str("</svg>\n");
        self.out
    }
}

/// Colours of a figure, from the theme.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotColors {
    /// Background.
    pub background: Color32,
    /// Axes, ticks and text.
    pub text: Color32,
    /// Grid lines.
    pub grid: Color32,
}

impl PlotColors {
    /// For a light or dark figure.
    pub fn for_theme(dark: bool) -> Self {
        if dark {
            Self {
                background: Color32::from_gray(27),
                text: Color32::from_gray(220),
                grid: Color32::from_gray(70),
            }
        } else {
            Self {
                background: Color32::WHITE,
                text: Color32::from_gray(20),
                grid: Color32::from_gray(215),
            }
        }
    }
}

/// One curve of a line plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// (x, y) in data units.
    pub points: Vec<[f64; 2]>,
    /// Line colour.
    pub color: Color32,
    /// Line width in points.
    pub width: f32,
}

/// A line plot as SVG (640 × 360): axes with ticks over `x` and `y` ranges (data units),
/// the series, a title and axis names.
pub fn plot_svg(
    title: &str,
    x_name: &str,
    y_name: &str,
    series: &[Series],
    x: [f64; 2],
    y: [f64; 2],
    colors: PlotColors,
) -> String {
    let (w, h) = (640.0f32, 360.0f32);
    let frame = Rect::from_min_max(pos2(64.0, 34.0), pos2(w - 18.0, h - 46.0));
    let span = |r: [f64; 2]| {
        let d = r[1] - r[0];
        if d.is_finite() && d > 0.0 { d } else { 1.0 }
    };
    let (sx, sy) = (span(x), span(y));
    let to_screen = |p: [f64; 2]| {
        pos2(
            frame.min.x + ((p[0] - x[0]) / sx) as f32 * frame.width(),
            frame.max.y - ((p[1] - y[0]) / sy) as f32 * frame.height(),
        )
    };
    let mut svg = Svg::new(w, h);
    svg.rect(
        Rect::from_min_size(Pos2::ZERO, egui::vec2(w, h)),
        colors.background,
    );
    let font = 12.0;
    for (axis, range, s) in [(0, x, sx), (1, y, sy)] {
        let step = crate::format::nice_step(s, if axis == 0 { 8.0 } else { 5.0 });
        let first = (range[0] / step).ceil() as i64;
        let last = (range[1] / step).floor() as i64;
        for k in first..=last.min(first + 100) {
            let v = k as f64 * step;
            let label = crate::format::short_num(v);
            if axis == 0 {
                let px = to_screen([v, y[0]]).x;
                svg.polyline(
                    &[pos2(px, frame.min.y), pos2(px, frame.max.y)],
                    1.0,
                    colors.grid,
                    None,
                );
                svg.text(
                    pos2(px, frame.max.y + 4.0),
                    Align2::CENTER_TOP,
                    &label,
                    font,
                    colors.text,
                    false,
                );
            } else {
                let py = to_screen([x[0], v]).y;
                svg.polyline(
                    &[pos2(frame.min.x, py), pos2(frame.max.x, py)],
                    1.0,
                    colors.grid,
                    None,
                );
                svg.text(
                    pos2(frame.min.x - 6.0, py),
                    Align2::RIGHT_CENTER,
                    &label,
                    font,
                    colors.text,
                    false,
                );
            }
        }
    }
    let (fw, fh) = (frame.width(), frame.height());
    svg.open_clip_at(frame, fw, fh);
    for s in series {
        let pts: Vec<Pos2> = s.points.iter().map(|&p| to_screen(p)).collect();
        svg.polyline(&pts, s.width, s.color, None);
    }
    svg.close_clip();
    svg.polyline(
        &[
            frame.left_top(),
            frame.left_bottom(),
            frame.right_bottom(),
            frame.right_top(),
            frame.left_top(),
        ],
        1.0,
        colors.text,
        None,
    );
    svg.text(
        pos2(frame.min.x, 22.0),
        Align2::LEFT_BOTTOM,
        title,
        14.0,
        colors.text,
        false,
    );
    svg.text(
        pos2(frame.center().x, h - 6.0),
        Align2::CENTER_BOTTOM,
        x_name,
        font,
        colors.text,
        false,
    );
    svg.vertical_text(pos2(16.0, frame.center().y), y_name, font, colors.text);
    svg.finish()
}

impl Svg {
    /// Text read bottom to top, centred on `p` (a y axis name).
    fn vertical_text(&mut self, p: Pos2, text: &str, size: f32, color: Color32) {
        let (x, y) = (num(p.x), num(p.y + 0.35 * size));
        let _ = writeln!(
            self.out,
            "<text x=\"{x}\" y=\"{y}\" font-size=\"{}\" text-anchor=\"middle\" transform=\"rotate(-90 {x} {})\" {}>{}</text>",
            num(size),
            num(p.y),
            paint_attr("fill", color),
            escape(text)
        );
    }

    /// A clip rectangle that is not at the origin.
    fn open_clip_at(&mut self, r: Rect, w: f32, h: f32) {
        let _ = writeln!(
            self.out,
            "<defs><clipPath id=\"frame\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath></defs>\n<g clip-path=\"url(#frame)\">",
            num(r.min.x),
            num(r.min.y),
            num(w),
            num(h)
        );
    }
}

/// The part `rect` (screen points) of a screenshot taken at `pixels_per_point`, as PNG bytes.
pub fn png_of_region(
    image: &egui::ColorImage,
    rect: Rect,
    pixels_per_point: f32,
) -> Result<Vec<u8>, String> {
    let [iw, ih] = image.size;
    let clamp = |v: f32, max: usize| (v.round().max(0.0) as usize).min(max);
    let x0 = clamp(rect.min.x * pixels_per_point, iw);
    let y0 = clamp(rect.min.y * pixels_per_point, ih);
    let x1 = clamp(rect.max.x * pixels_per_point, iw);
    let y1 = clamp(rect.max.y * pixels_per_point, ih);
    if x1 <= x0 || y1 <= y0 {
        return Err(format!(
            "nothing to save: the region {rect:?} is outside the {iw} × {ih} screenshot"
        ));
    }
    let (w, h) = (x1 - x0, y1 - y0);
    let mut rgba = Vec::with_capacity(w * h * 4);
    for y in y0..y1 {
        for px in &image.pixels[y * iw + x0..y * iw + x1] {
            // The frame is opaque: drop any alpha the read-back carries.
            let [r, g, b, _] = px.to_array();
            rgba.extend_from_slice(&[r, g, b, 255]);
        }
    }
    encode_png(w as u32, h as u32, &rgba)
}

/// RGBA8 pixels (row by row) as a PNG file.
pub fn encode_png(width: u32, height: u32, rgba: &[u8]) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder
        .write_header()
        .map_err(|e| format!("PNG encoding failed: {e}"))?;
    writer
        .write_image_data(rgba)
        .and_then(|()| writer.finish())
        .map_err(|e| format!("PNG encoding failed: {e}"))?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svg_of_a_scene_is_well_formed_and_clipped_to_the_canvas() {
        let mut scene = Scene::new(Rect::from_min_size(
            pos2(100.0, 50.0),
            egui::vec2(300.0, 200.0),
        ));
        scene.push(Prim::Rect {
            rect: scene.rect,
            fill: Color32::WHITE,
        });
        scene.push(Prim::Line {
            points: vec![pos2(100.0, 50.0), pos2(400.0, 250.0), pos2(f32::NAN, 1.0)],
            width: 2.0,
            color: Color32::from_rgba_unmultiplied(10, 20, 30, 128),
            dash: Some((6.0, 4.0)),
        });
        scene.push(Prim::Text {
            pos: pos2(110.0, 60.0),
            anchor: Align2::LEFT_BOTTOM,
            text: "VAP <1> & \"σ\"".into(),
            size: 12.0,
            color: Color32::BLACK,
            monospace: false,
        });
        let svg = scene.to_svg();
        assert!(svg.contains(r#"viewBox="0 0 300 200""#), "{svg}");
        assert!(svg.contains(r#"points="0,0 300,200""#), "{svg}");
        assert!(svg.contains("stroke-opacity=\"0.5\""), "{svg}");
        assert!(svg.contains("VAP &lt;1&gt; &amp; &quot;σ&quot;"), "{svg}");
        assert!(svg.trim_end().ends_with("</svg>"));
    }

    #[test]
    fn png_crop_has_the_region_size_and_signature() {
        let mut img = egui::ColorImage::filled([40, 30], Color32::RED);
        img.pixels[0] = Color32::BLUE;
        let png = png_of_region(
            &img,
            Rect::from_min_size(Pos2::ZERO, egui::vec2(10.0, 5.0)),
            2.0,
        )
        .unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        // IHDR: width and height, big-endian, at bytes 16..24.
        assert_eq!(&png[16..24], &[0, 0, 0, 20, 0, 0, 0, 10]);
        assert!(
            png_of_region(
                &img,
                Rect::from_min_size(pos2(100.0, 0.0), egui::vec2(5.0, 5.0)),
                1.0
            )
            .is_err()
        );
    }

    #[test]
    fn plot_svg_has_title_and_series() {
        let svg = plot_svg(
            "Basis functions",
            "t",
            "a_i(t)",
            &[Series {
                points: vec![[0.0, 0.0], [0.5, 1.0], [1.0, 0.0]],
                color: Color32::BLUE,
                width: 1.5,
            }],
            [0.0, 1.0],
            [0.0, 1.0],
            PlotColors::for_theme(false),
        );
        assert!(svg.contains("Basis functions") && svg.contains("<polyline"));
        assert!(svg.contains(r#"viewBox="0 0 640 360""#));
    }
}
