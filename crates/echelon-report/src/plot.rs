//! A small declarative figure model and its renderer to PNG and SVG.
//!
//! Figures are built as data first ([`Figure`], [`Panel`], [`Series`]), so tests can check
//! exactly what is plotted, then drawn by plotters with the embedded DejaVu Sans font.

use crate::ReportError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::sync::Once;

/// Name under which the embedded font is registered (and which SVG text refers to).
pub const FONT_FAMILY: &str = "sans-serif";

/// DejaVu Sans 2.37 (Bitstream Vera licence, assets/LICENSE-DejaVu.txt).
static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

fn ensure_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The embedded font is a valid TrueType file; if registration ever failed, drawing
        // text would report FontUnavailable, which surfaces as a ReportError::Draw.
        let _ = plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT);
    });
}

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    fn color(self) -> RGBColor {
        RGBColor(self.0, self.1, self.2)
    }
}

/// How a series is drawn.
#[derive(Debug, Clone, PartialEq)]
pub enum Style {
    /// A solid polyline of the given width \[px\].
    Line(u32),
    /// A dashed polyline of the given width \[px\].
    Dashed(u32),
    /// Filled circles of the given radius \[px\].
    Points(u32),
    /// Vertical lines from y = 0 to each point, with a dot on top.
    Stems,
    /// Bars from y = 0 centred on each x, of the given width in x units.
    Bars(f64),
    /// A translucent band between each point's y (lower) and `upper` at the same index.
    Band(Vec<f64>),
    /// A vertical error bar from each point's y (lower) to `upper` at the same index, with
    /// short caps (confidence intervals).
    ErrorBars(Vec<f64>),
    /// A filled rectangle of the given width and height (x and y units) centred on each point:
    /// a heat map's cells, one series per colour.
    Cells(f64, f64),
}

/// One data series of a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry (none: not in the legend).
    pub label: Option<String>,
    /// Colour.
    pub color: Rgb,
    /// Drawing style.
    pub style: Style,
    /// Data points (x, y), in x order for lines.
    pub points: Vec<(f64, f64)>,
}

/// A text label placed in data coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Label {
    /// x position (data units).
    pub x: f64,
    /// y position (data units).
    pub y: f64,
    /// The text.
    pub text: String,
    /// Colour.
    pub color: Rgb,
    /// Centred on (x, y) (a heat map's cell values), instead of starting there.
    pub centred: bool,
}

/// Where the legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LegendAt {
    /// Upper right corner of the plotting area.
    UpperRight,
    /// Upper left corner.
    UpperLeft,
    /// Lower right corner.
    LowerRight,
    /// Lower left corner.
    LowerLeft,
}

/// One set of axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Caption above the axes.
    pub title: String,
    /// x axis description, with unit.
    pub x_label: String,
    /// y axis description, with unit.
    pub y_label: String,
    /// x range.
    pub x_range: (f64, f64),
    /// y range.
    pub y_range: (f64, f64),
    /// The data, drawn in order.
    pub series: Vec<Series>,
    /// Text labels.
    pub labels: Vec<Label>,
    /// Legend position.
    pub legend: LegendAt,
    /// Names of categorical x positions (bar charts): (x, name); empty for numeric axes.
    pub categories: Vec<(f64, String)>,
    /// Names of categorical y positions (heat maps): (y, name); empty for numeric axes.
    pub y_categories: Vec<(f64, String)>,
}

impl Panel {
    /// An empty panel with the given caption, axis descriptions and ranges.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        x_range: (f64, f64),
        y_range: (f64, f64),
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_range,
            y_range,
            series: Vec::new(),
            labels: Vec::new(),
            legend: LegendAt::UpperRight,
            categories: Vec::new(),
            y_categories: Vec::new(),
        }
    }

    /// Adds a series.
    pub fn with(
        mut self,
        label: Option<&str>,
        color: Rgb,
        style: Style,
        points: Vec<(f64, f64)>,
    ) -> Self {
        self.series.push(Series {
            label: label.map(str::to_string),
            color,
            style,
            points,
        });
        self
    }

    /// The first series whose legend label is `label`.
    pub fn series_labelled(&self, label: &str) -> Option<&Series> {
        self.series
            .iter()
            .find(|s| s.label.as_deref() == Some(label))
    }
}

/// A figure: a title, a grid of panels and an optional note below.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File stem, e.g. `fig05_x_error` (the paper's numbering first).
    pub name: String,
    /// Title drawn at the top.
    pub title: String,
    /// Pixel size (width, height) of the PNG (and the SVG's view box).
    pub size: (u32, u32),
    /// Grid (rows, columns) of the panels.
    pub grid: (usize, usize),
    /// Panels, row by row.
    pub panels: Vec<Panel>,
    /// A line of text under the panels (what is shown, how it was made).
    pub note: Option<String>,
}

/// A rendered figure.
#[derive(Debug, Clone)]
pub struct Rendered {
    /// File stem.
    pub name: String,
    /// PNG file contents.
    pub png: Vec<u8>,
    /// SVG document.
    pub svg: String,
}

const TITLE_SIZE: u32 = 26;
const CAPTION_SIZE: u32 = 19;
const AXIS_DESC_SIZE: u32 = 17;
const TICK_SIZE: u32 = 15;
const LEGEND_SIZE: u32 = 15;
const NOTE_SIZE: u32 = 15;

/// Splits a polyline into the pieces that lie inside the box, cutting at the box edges
/// (Liang–Barsky per segment), so out-of-range data never spills over the axes.
pub fn clip_polyline(
    points: &[(f64, f64)],
    xr: (f64, f64),
    yr: (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let mut pieces: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let inside = |p: (f64, f64)| p.0 >= xr.0 && p.0 <= xr.1 && p.1 >= yr.0 && p.1 <= yr.1;
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        if !(a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite()) {
            if current.len() > 1 {
                pieces.push(std::mem::take(&mut current));
            }
            current.clear();
            continue;
        }
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let mut t0: f64 = 0.0;
        let mut t1: f64 = 1.0;
        let mut visible = true;
        for (p, q) in [
            (-dx, a.0 - xr.0),
            (dx, xr.1 - a.0),
            (-dy, a.1 - yr.0),
            (dy, yr.1 - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    visible = false;
                    break;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
        if !visible || t0 > t1 {
            if current.len() > 1 {
                pieces.push(std::mem::take(&mut current));
            }
            current.clear();
            continue;
        }
        let start = (a.0 + t0 * dx, a.1 + t0 * dy);
        let end = (a.0 + t1 * dx, a.1 + t1 * dy);
        if current.is_empty() {
            current.push(start);
        } else if t0 > 0.0 || !inside(a) {
            if current.len() > 1 {
                pieces.push(std::mem::take(&mut current));
            }
            current.clear();
            current.push(start);
        }
        current.push(end);
        if t1 < 1.0 {
            pieces.push(std::mem::take(&mut current));
        }
    }
    if current.len() > 1 {
        pieces.push(current);
    }
    if points.len() == 1 && inside(points[0]) {
        pieces.push(vec![points[0]]);
    }
    pieces
}

fn legend_position(at: LegendAt) -> SeriesLabelPosition {
    match at {
        LegendAt::UpperRight => SeriesLabelPosition::UpperRight,
        LegendAt::UpperLeft => SeriesLabelPosition::UpperLeft,
        LegendAt::LowerRight => SeriesLabelPosition::LowerRight,
        LegendAt::LowerLeft => SeriesLabelPosition::LowerLeft,
    }
}

type DrawResult<T> = Result<T, String>;

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

fn draw_panel<DB: DrawingBackend>(
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
    raster: bool,
) -> DrawResult<()> {
    let (x0, x1) = panel.x_range;
    let (y0, y1) = panel.y_range;
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT_FAMILY, CAPTION_SIZE))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    // The name of the category at a tick (none between categories).
    let named = |categories: &[(f64, String)], at: f64| {
        categories
            .iter()
            .find(|(c, _)| (c - at).abs() < 1e-6)
            .map(|(_, n)| n.clone())
            .unwrap_or_default()
    };
    let category_name = |x: &f64| named(&panel.categories, *x);
    let y_category_name = |y: &f64| named(&panel.y_categories, *y);
    let numeric = |v: &f64| {
        let a = v.abs();
        // Tick positions are multiples of a step; 1e-17 is a rounding remainder of 0.
        if a < 1e-10 {
            "0".to_string()
        } else if !(1e-3..1e5).contains(&a) {
            format!("{v:.1e}")
        } else {
            // Enough digits to tell neighbouring ticks apart, no trailing noise.
            let s = format!("{v:.3}");
            let s = s.trim_end_matches('0').trim_end_matches('.');
            s.to_string()
        }
    };
    {
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(panel.x_label.as_str())
            .y_desc(panel.y_label.as_str())
            .label_style((FONT_FAMILY, TICK_SIZE))
            .axis_desc_style((FONT_FAMILY, AXIS_DESC_SIZE))
            .bold_line_style(RGBColor(215, 215, 215))
            .light_line_style(RGBColor(242, 242, 242))
            .y_label_formatter(&numeric);
        if !panel.y_categories.is_empty() {
            mesh.y_labels(panel.y_categories.len() * 2 + 1)
                .y_label_formatter(&y_category_name)
                .disable_y_mesh();
        }
        if panel.categories.is_empty() {
            mesh.x_label_formatter(&numeric);
            mesh.draw().map_err(err)?;
        } else {
            mesh.x_labels(panel.categories.len() * 2 + 1)
                .x_label_formatter(&category_name)
                .disable_x_mesh();
            mesh.draw().map_err(err)?;
        }
    }
    let mut any_label = false;
    for s in &panel.series {
        let color = s.color.color();
        let legend_style = match &s.style {
            Style::Line(w) | Style::Dashed(w) => ShapeStyle::from(color).stroke_width(*w),
            _ => ShapeStyle::from(color).stroke_width(2),
        };
        let anno = match &s.style {
            Style::Line(w) if raster && *w > 1 => {
                // plotters fills wide lines as thin polygons, and its bitmap polygon filler
                // spills long, steep ones outside the axes; draw one-pixel lines offset by a
                // pixel instead.
                let base = area.get_base_pixel();
                let thin_style = ShapeStyle::from(color).stroke_width(1);
                let pieces = clip_polyline(&s.points, panel.x_range, panel.y_range);
                for piece in &pieces {
                    let px: Vec<(i32, i32)> = piece
                        .iter()
                        .map(|p| {
                            let (x, y) = chart.backend_coord(p);
                            (x - base.0, y - base.1)
                        })
                        .collect();
                    // w + 1 copies (at most 4) so that both steep and flat lines thicken.
                    for &(dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)]
                        .iter()
                        .take(*w as usize + 1)
                    {
                        let shifted: Vec<(i32, i32)> =
                            px.iter().map(|&(x, y)| (x + dx, y + dy)).collect();
                        area.draw(&PathElement::new(shifted, thin_style))
                            .map_err(err)?;
                    }
                }
                chart
                    .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                    .map_err(err)?
            }
            Style::Line(w) => {
                let style = ShapeStyle::from(color).stroke_width(*w);
                let pieces = clip_polyline(&s.points, panel.x_range, panel.y_range);
                chart
                    .draw_series(pieces.into_iter().map(|p| PathElement::new(p, style)))
                    .map_err(err)?
            }
            Style::Dashed(w) => {
                let style = ShapeStyle::from(color).stroke_width(*w);
                let mut last = None;
                for piece in clip_polyline(&s.points, panel.x_range, panel.y_range) {
                    last = Some(
                        chart
                            .draw_series(DashedLineSeries::new(piece, 9, 6, style))
                            .map_err(err)?,
                    );
                }
                match last {
                    Some(a) => a,
                    None => chart
                        .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                        .map_err(err)?,
                }
            }
            Style::Points(r) => {
                let style = ShapeStyle::from(color).filled();
                chart
                    .draw_series(
                        s.points
                            .iter()
                            .filter(|p| in_box(**p, panel))
                            .map(|&p| Circle::new(p, *r, style)),
                    )
                    .map_err(err)?
            }
            Style::Stems => {
                let base = 0.0f64.clamp(y0, y1);
                let style = ShapeStyle::from(color).stroke_width(1);
                chart
                    .draw_series(s.points.iter().filter(|p| p.0 >= x0 && p.0 <= x1).map(
                        |&(x, y)| PathElement::new(vec![(x, base), (x, y.clamp(y0, y1))], style),
                    ))
                    .map_err(err)?
            }
            Style::Bars(width) => {
                let style = ShapeStyle::from(color).filled();
                let base = 0.0f64.clamp(y0, y1);
                chart
                    .draw_series(s.points.iter().map(|&(x, y)| {
                        Rectangle::new(
                            [(x - width / 2.0, base), (x + width / 2.0, y.clamp(y0, y1))],
                            style,
                        )
                    }))
                    .map_err(err)?
            }
            Style::Cells(width, height) => {
                let style = ShapeStyle::from(color).filled();
                chart
                    .draw_series(
                        s.points
                            .iter()
                            .filter(|p| in_box(**p, panel))
                            .map(|&(x, y)| {
                                let (w, h) = (width / 2.0, height / 2.0);
                                Rectangle::new(
                                    [
                                        ((x - w).max(x0), (y - h).max(y0)),
                                        ((x + w).min(x1), (y + h).min(y1)),
                                    ],
                                    style,
                                )
                            }),
                    )
                    .map_err(err)?
            }
            Style::ErrorBars(upper) => {
                let style = ShapeStyle::from(color).stroke_width(2);
                // Caps: a fiftieth of the x range on each side.
                let cap = (x1 - x0).abs() / 100.0;
                let mut lines = Vec::new();
                for (&(x, lo), &hi) in s.points.iter().zip(upper) {
                    if x < x0 || x > x1 || !lo.is_finite() || !hi.is_finite() {
                        continue;
                    }
                    let (lo, hi) = (lo.clamp(y0, y1), hi.clamp(y0, y1));
                    lines.push(PathElement::new(vec![(x, lo), (x, hi)], style));
                    for y in [lo, hi] {
                        lines.push(PathElement::new(vec![(x - cap, y), (x + cap, y)], style));
                    }
                }
                chart.draw_series(lines).map_err(err)?
            }
            Style::Band(upper) => {
                let mut poly: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .map(|&(x, y)| (x.clamp(x0, x1), y.clamp(y0, y1)))
                    .collect();
                poly.extend(
                    s.points
                        .iter()
                        .zip(upper)
                        .rev()
                        .map(|(&(x, _), &u)| (x.clamp(x0, x1), u.clamp(y0, y1))),
                );
                let style = ShapeStyle::from(color.mix(0.16)).filled();
                chart
                    .draw_series(std::iter::once(Polygon::new(poly, style)))
                    .map_err(err)?
            }
        };
        if let Some(label) = &s.label {
            any_label = true;
            let is_fill = matches!(s.style, Style::Bars(_) | Style::Band(_));
            let is_dot = matches!(s.style, Style::Points(_) | Style::Stems);
            let fill = if matches!(s.style, Style::Band(_)) {
                ShapeStyle::from(color.mix(0.3)).filled()
            } else {
                ShapeStyle::from(color).filled()
            };
            anno.label(label.as_str()).legend(
                move |(x, y)| -> DynElement<'static, DB, (i32, i32)> {
                    if is_fill {
                        Rectangle::new([(x, y - 6), (x + 22, y + 6)], fill).into_dyn()
                    } else if is_dot {
                        Circle::new((x + 11, y), 4, fill).into_dyn()
                    } else {
                        PathElement::new(vec![(x, y), (x + 22, y)], legend_style).into_dyn()
                    }
                },
            );
        }
    }
    for l in &panel.labels {
        if in_box((l.x, l.y), panel) {
            let mut font = (FONT_FAMILY, TICK_SIZE).into_font().color(&l.color.color());
            if l.centred {
                font = font.pos(Pos::new(HPos::Center, VPos::Center));
            }
            chart
                .draw_series(std::iter::once(Text::new(l.text.clone(), (l.x, l.y), font)))
                .map_err(err)?;
        }
    }
    if any_label {
        chart
            .configure_series_labels()
            .position(legend_position(panel.legend))
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(160, 160, 160))
            .label_font((FONT_FAMILY, LEGEND_SIZE))
            .margin(8)
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

fn in_box(p: (f64, f64), panel: &Panel) -> bool {
    p.0 >= panel.x_range.0
        && p.0 <= panel.x_range.1
        && p.1 >= panel.y_range.0
        && p.1 <= panel.y_range.1
}

fn draw_figure<DB: DrawingBackend>(
    fig: &Figure,
    root: DrawingArea<DB, Shift>,
    raster: bool,
) -> DrawResult<()> {
    root.fill(&WHITE).map_err(err)?;
    let root = root
        .titled(&fig.title, (FONT_FAMILY, TITLE_SIZE))
        .map_err(err)?;
    let (w, h) = root.dim_in_pixel();
    let main = match &fig.note {
        Some(note) => {
            let font = (FONT_FAMILY, NOTE_SIZE)
                .into_font()
                .color(&RGBColor(80, 80, 80));
            let lines = wrap(note, w.saturating_sub(28), |t| {
                root.estimate_text_size(t, &font).map_or(0, |(w, _)| w)
            });
            // One line keeps the footer of 28 px; each further line adds a line's height.
            let footer_height = 28 + (lines.len() as u32 - 1) * (NOTE_SIZE + 4);
            let (main, footer) = root.split_vertically(h.saturating_sub(footer_height));
            for (i, line) in lines.iter().enumerate() {
                footer
                    .draw_text(line, &font, (14, 4 + i as i32 * (NOTE_SIZE as i32 + 4)))
                    .map_err(err)?;
            }
            main
        }
        None => root,
    };
    let areas = main.split_evenly(fig.grid);
    for (panel, area) in fig.panels.iter().zip(areas.iter()) {
        draw_panel(panel, area, raster)?;
    }
    main.present().map_err(err)
}

/// `text` in lines no wider than `width` by `measure` (words kept whole; a single word wider
/// than the line gets a line of its own). A text that fits is its one line, unchanged.
fn wrap(text: &str, width: u32, measure: impl Fn(&str) -> u32) -> Vec<String> {
    if measure(text) <= width {
        return vec![text.to_string()];
    }
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if line.is_empty() || measure(&candidate) <= width {
            line = candidate;
        } else {
            lines.push(std::mem::replace(&mut line, word.to_string()));
        }
    }
    lines.push(line);
    lines
}

/// Draws `fig` as a PNG (RGB, 8 bit) and as an SVG document.
pub fn render(fig: &Figure) -> Result<Rendered, ReportError> {
    ensure_font();
    let (w, h) = fig.size;
    let draw_error = |reason: String| ReportError::Draw {
        figure: fig.name.clone(),
        reason,
    };
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let backend = BitMapBackend::with_buffer(&mut rgb, (w, h));
        draw_figure(fig, backend.into_drawing_area(), true).map_err(draw_error)?;
    }
    let mut svg = String::new();
    {
        let backend = SVGBackend::with_string(&mut svg, (w, h));
        draw_figure(fig, backend.into_drawing_area(), false).map_err(draw_error)?;
    }
    let png = encode_png(&rgb, w, h).map_err(|reason| ReportError::Png {
        figure: fig.name.clone(),
        reason,
    })?;
    Ok(Rendered {
        name: fig.name.clone(),
        png,
        svg,
    })
}

fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(err)?;
        writer.write_image_data(rgb).map_err(err)?;
        writer.finish().map_err(err)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_inside_pieces_and_cuts_at_edges() {
        let pts = vec![(0.0, 0.0), (1.0, 2.0), (2.0, 0.0), (3.0, 0.5)];
        let pieces = clip_polyline(&pts, (0.0, 3.0), (-1.0, 1.0));
        assert_eq!(pieces.len(), 2);
        assert_eq!(pieces[0], vec![(0.0, 0.0), (0.5, 1.0)]);
        assert_eq!(pieces[1][0], (1.5, 1.0));
        assert_eq!(*pieces[1].last().unwrap(), (3.0, 0.5));
        for p in pieces.iter().flatten() {
            assert!(p.1 >= -1.0 && p.1 <= 1.0);
        }
        // Entirely inside: one piece, unchanged.
        let inside = vec![(0.0, 0.1), (1.0, 0.2), (2.0, 0.3)];
        assert_eq!(
            clip_polyline(&inside, (0.0, 3.0), (-1.0, 1.0)),
            vec![inside.clone()]
        );
        // Entirely outside: nothing.
        assert!(clip_polyline(&[(0.0, 5.0), (1.0, 6.0)], (0.0, 3.0), (-1.0, 1.0)).is_empty());
        // A NaN breaks the line.
        let gap = vec![
            (0.0, 0.0),
            (1.0, 0.0),
            (2.0, f64::NAN),
            (3.0, 0.0),
            (4.0, 0.0),
        ];
        assert_eq!(clip_polyline(&gap, (0.0, 4.0), (-1.0, 1.0)).len(), 2);
    }

    /// With one unit per character: a text that fits is one line as it is; a longer one is cut
    /// between words into lines that fit, which joined give the text back.
    #[test]
    fn notes_wrap_between_words_into_lines_that_fit() {
        let measure = |t: &str| t.chars().count() as u32;
        assert_eq!(wrap("a short note", 12, measure), ["a short note"]);
        let text = "one two three four five six seven";
        let lines = wrap(text, 10, measure);
        assert_eq!(lines, ["one two", "three four", "five six", "seven"]);
        assert!(lines.iter().all(|l| measure(l) <= 10));
        assert_eq!(lines.join(" "), text);
        // A word longer than the line stands alone.
        assert_eq!(
            wrap("a verylongword b", 5, measure),
            ["a", "verylongword", "b"]
        );
    }
}
#[cfg(test)]
mod clip_random {
    use super::*;
    #[test]
    fn random_clip_stays_inside() {
        let mut s: u64 = 12345;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s % 10_000) as f64 / 100.0 - 50.0
        };
        let pts: Vec<(f64, f64)> = (0..5000)
            .map(|k| (k as f64 * 0.01, rnd() * rnd().abs()))
            .collect();
        for piece in clip_polyline(&pts, (0.0, 50.0), (-20.0, 30.0)) {
            for p in piece {
                assert!(p.1 >= -20.0 - 1e-9 && p.1 <= 30.0 + 1e-9, "{p:?}");
            }
        }
    }
}
