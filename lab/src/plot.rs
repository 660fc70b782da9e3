//! Line, point and bar charts for the experiment reports, tunings, soaks
//! and latency profiles, drawn with plotters: a PNG and, beside it, an SVG
//! of the same chart (for papers), with anti-aliased text in the embedded
//! DejaVu Sans Mono (`sim::raster::FONT_TTF`).

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use sim::raster::Rgb;

/// Distinct colours for series, in order.
pub const PALETTE: [Rgb; 6] = [[31, 119, 180], [214, 39, 40], [44, 160, 44], [255, 127, 14], [148, 103, 189], [90, 90, 90]];

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    Line,
    Points,
    /// Vertical bars from y = 0 (histograms).
    Bars,
}

/// One data series.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub points: Vec<[f64; 2]>,
    pub color: Rgb,
    pub style: Style,
    /// A (low, high) range per point, drawn as a whisker through it (the
    /// spread of a mean over variations); empty: none.
    pub ranges: Vec<(f64, f64)>,
}

/// A chart: axes with ticks, a title, a legend, series and optional shaded
/// x-spans (e.g. frames where the auto-pilot took over).
#[derive(Debug, Clone)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub spans: Vec<(f64, f64)>,
    pub span_color: Rgb,
    pub width: u32,
    pub height: u32,
    /// Fixed y range; `None` fits the data.
    pub y_range: Option<(f64, f64)>,
    /// A logarithmic y axis (latency histograms: the tail's few frames show);
    /// values at or below 0 are left out.
    pub log_y: bool,
    /// Names for the whole numbers of the x axis (a categorical axis: one
    /// method per index), written rotated under their ticks.
    pub x_names: Vec<String>,
    /// Vertical lines at these x, each with its label at the top of the
    /// plot (segment boundaries, with the segment's number and outcome).
    pub marks: Vec<(f64, String)>,
    /// A legend of the series (off where the title names the one series).
    pub legend: bool,
}

/// What the bitmap backend fails with (plotters-bitmap's error, which
/// plotters does not re-export).
type BitmapError = <BitMapBackend<'static> as DrawingBackend>::ErrorType;

/// Why a chart could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("drawing {path}: {source}")]
    DrawPng { path: PathBuf, source: DrawingAreaErrorKind<BitmapError> },
    #[error("drawing {path}: {source}")]
    DrawSvg { path: PathBuf, source: DrawingAreaErrorKind<std::io::Error> },
    #[error("writing {path}: {source}")]
    Write { path: PathBuf, source: image::ImageError },
    #[error("{path}: a grid of no charts")]
    NoCharts { path: PathBuf },
}

/// A picture that draws on any plotters backend (the PNG's and the SVG's).
trait Figure {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>;
}

/// Draws `figure` on a white `w` x `h` picture, written as PNG at `path`
/// and as SVG beside it (`.svg`).
fn save_with(path: &Path, (w, h): (u32, u32), figure: &impl Figure) -> Result<(), PlotError> {
    register_font();
    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        figure.draw_on(&root).map_err(|source| PlotError::DrawPng { path: path.to_path_buf(), source })?;
    }
    image::save_buffer(path, &rgb, w, h, image::ExtendedColorType::Rgb8).map_err(|source| PlotError::Write { path: path.to_path_buf(), source })?;
    let svg = path.with_extension("svg");
    let root = SVGBackend::new(&svg, (w, h)).into_drawing_area();
    figure.draw_on(&root).map_err(|source| PlotError::DrawSvg { path: svg.clone(), source })
}

impl Figure for Chart {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        self.paint(root)?;
        root.present()
    }
}

/// Charts in rows and columns.
struct Grid<'a> {
    charts: &'a [Chart],
    rows: usize,
    columns: usize,
}

impl Figure for Grid<'_> {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        root.fill(&WHITE)?;
        for (chart, area) in self.charts.iter().zip(root.split_evenly((self.rows, self.columns))) {
            chart.paint(&area)?;
        }
        root.present()
    }
}

/// Writes `charts` side by side in one picture, `columns` to a row (small
/// multiples: one figure to look at instead of a folder of files), each
/// panel the size of the first chart; PNG at `path` and SVG beside it.
pub fn save_grid(charts: &[Chart], columns: usize, path: &Path) -> Result<(), PlotError> {
    let first = charts.first().ok_or_else(|| PlotError::NoCharts { path: path.to_path_buf() })?;
    let columns = columns.clamp(1, charts.len());
    let rows = charts.len().div_ceil(columns);
    let size = (first.width * columns as u32, first.height * rows as u32);
    save_with(path, size, &Grid { charts, rows, columns })
}

impl Chart {
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            spans: Vec::new(),
            span_color: [255, 224, 200],
            width: 900,
            height: 420,
            y_range: None,
            log_y: false,
            x_names: Vec::new(),
            marks: Vec::new(),
            legend: true,
        }
    }

    /// Adds a series with the next palette colour.
    pub fn with(mut self, label: &str, points: Vec<[f64; 2]>, style: Style) -> Self {
        let color = PALETTE[self.series.len() % PALETTE.len()];
        self.series.push(Series { label: label.into(), points, color, style, ranges: Vec::new() });
        self
    }

    /// Adds a series with a (low, high) range per point.
    pub fn with_ranges(mut self, label: &str, points: Vec<[f64; 2]>, ranges: Vec<(f64, f64)>, style: Style) -> Self {
        self = self.with(label, points, style);
        if let Some(s) = self.series.last_mut() {
            s.ranges = ranges;
        }
        self
    }

    /// A data value on the y axis (its log10 on a log axis; `None` where it has no place).
    fn y(&self, v: f64) -> Option<f64> {
        match self.log_y {
            false => v.is_finite().then_some(v),
            true => (v.is_finite() && v > 0.0).then(|| v.log10()),
        }
    }

    fn points(&self, s: &Series) -> Vec<(f64, f64)> {
        s.points.iter().filter(|p| p[0].is_finite()).filter_map(|p| self.y(p[1]).map(|y| (p[0], y))).collect()
    }

    fn data_range(&self) -> ((f64, f64), (f64, f64)) {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for (x, y) in self.series.iter().flat_map(|s| self.points(s)) {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        for (lo, hi) in self.series.iter().flat_map(|s| s.ranges.iter()).filter_map(|&(lo, hi)| Some((self.y(lo)?, self.y(hi)?))) {
            y0 = y0.min(lo);
            y1 = y1.max(hi);
        }
        if !self.x_names.is_empty() {
            // Every name has its place, with room for the bars beside it.
            x0 = x0.min(-0.5);
            x1 = x1.max(self.x_names.len() as f64 - 0.5);
        }
        if self.series.iter().any(|s| s.style == Style::Bars) {
            // Bars stand on 0, or on a count of 1 on a log axis.
            y0 = y0.min(0.0);
        }
        let fix = |a: f64, b: f64| {
            if !(a.is_finite() && b.is_finite()) {
                (0.0, 1.0)
            } else if b - a < 1e-12 {
                (a - 0.5, b + 0.5)
            } else {
                (a, b)
            }
        };
        let mut xr = fix(x0, x1);
        if self.series.iter().any(|s| s.style == Style::Bars && !s.points.is_empty()) && self.x_names.is_empty() {
            // The outer bars whole, not cut by the axes.
            let half = self.bar_width(xr.1 - xr.0) / 2.0;
            xr = (xr.0 - half, xr.1 + half);
        }
        let yr = self.y_range.and_then(|(a, b)| Some((self.y(a)?, self.y(b)?))).unwrap_or_else(|| {
            let (a, b) = fix(y0, y1);
            let pad = (b - a) * 0.08;
            (a - pad, b + pad)
        });
        (xr, yr)
    }

    /// Writes the chart as PNG at `path` and as SVG beside it (`.svg`).
    pub fn save(&self, path: &Path) -> Result<(), PlotError> {
        save_with(path, (self.width, self.height), self)
    }

    /// Draws the chart on `root` (presenting is the caller's: an SVG is
    /// written once, when the whole picture is drawn).
    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        root.fill(&WHITE)?;
        let ((x0, x1), (y0, y1)) = self.data_range();
        let named = !self.x_names.is_empty();
        let longest = self.x_names.iter().map(|n| n.chars().count()).max().unwrap_or(0) as u32;
        let mut cc = ChartBuilder::on(root)
            .caption(self.title.as_str(), (FONT, 17))
            .margin(12)
            .x_label_area_size(if named { 44 + longest * 7 } else { 42 })
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        let log = self.log_y;
        // A log axis is labelled at its decades only (1, 10, 100, ...).
        let y_label = |v: &f64| match log {
            true if (v - v.round()).abs() < 1e-9 => tick_label(10f64.powf(v.round())),
            true => String::new(),
            false => tick_label(*v),
        };
        // Names are written below (rotated, hanging from their ticks), not as tick labels.
        let x_label = |v: &f64| if named { String::new() } else { tick_label(*v) };
        let mut mesh = cc.configure_mesh();
        mesh.x_desc(self.x_label.as_str())
            .y_desc(if log { format!("{} (log)", self.y_label) } else { self.y_label.clone() })
            .x_label_formatter(&x_label)
            .y_label_formatter(&y_label)
            .label_style((FONT, 12))
            .axis_desc_style((FONT, 13))
            .light_line_style(RGBColor(238, 238, 238))
            .bold_line_style(RGBColor(222, 222, 222));
        if named {
            mesh.disable_x_mesh();
        }
        if log {
            // One label per decade: plotters puts its round values on the whole numbers of log10.
            mesh.y_labels(((y1 - y0).ceil() as usize + 1).max(2));
        }
        mesh.draw()?;
        let style = TextStyle::from((FONT, 12).into_font()).transform(FontTransform::Rotate90).color(&BLACK);
        for (i, name) in self.x_names.iter().enumerate() {
            let (px, py) = cc.backend_coord(&(i as f64, y0));
            root.draw(&Text::new(name.as_str(), (px + 6, py + 6), style.clone()))?;
        }
        if !self.spans.is_empty() {
            let c = rgb(self.span_color);
            cc.draw_series(self.spans.iter().map(|&(a, b)| Rectangle::new([(a, y0), (b, y1)], c.filled())))?;
        }
        let grey = RGBColor(120, 120, 120);
        cc.draw_series(self.marks.iter().map(|(x, _)| PathElement::new(vec![(*x, y0), (*x, y1)], grey.stroke_width(1))))?;
        let mark_style = TextStyle::from((FONT, 11).into_font()).color(&grey);
        for (x, label) in &self.marks {
            let (px, py) = cc.backend_coord(&(*x, y1));
            root.draw(&Text::new(label.as_str(), (px + 3, py + 3), mark_style.clone()))?;
        }
        let bar_w = self.bar_width(x1 - x0);
        let base = 0.0f64.clamp(y0, y1);
        for s in &self.series {
            let color = rgb(s.color);
            let pts = self.points(s);
            let anno = match s.style {
                Style::Line => cc.draw_series(LineSeries::new(pts, color.stroke_width(2)))?,
                Style::Points => cc.draw_series(pts.into_iter().map(|p| Circle::new(p, 3, color.filled())))?,
                Style::Bars => cc.draw_series(pts.into_iter().map(|(x, y)| Rectangle::new([(x - bar_w / 2.0, base), (x + bar_w / 2.0, y)], color.filled())))?,
            };
            anno.label(s.label.as_str()).legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], color.filled()));
            let whiskers: Vec<(f64, f64, f64)> =
                s.points.iter().zip(&s.ranges).filter_map(|(p, &(lo, hi))| Some((p[0], self.y(lo)?, self.y(hi)?))).filter(|(_, lo, hi)| hi > lo).collect();
            let cap = bar_w * 0.3;
            cc.draw_series(whiskers.iter().flat_map(|&(x, lo, hi)| {
                [(x, lo, x, hi), (x - cap, lo, x + cap, lo), (x - cap, hi, x + cap, hi)]
                    .map(|(xa, ya, xb, yb)| PathElement::new(vec![(xa, ya), (xb, yb)], BLACK.stroke_width(1)))
            }))?;
        }
        if self.legend && !self.series.is_empty() {
            cc.configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .label_font((FONT, 12))
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(190, 190, 190))
                .draw()?;
        }
        Ok(())
    }

    /// Bars are 0.8 of the closest spacing of any two bars' x, so bar
    /// series side by side (x offset per series) do not overlap.
    fn bar_width(&self, x_span: f64) -> f64 {
        let mut xs: Vec<f64> =
            self.series.iter().filter(|s| s.style == Style::Bars).flat_map(|s| s.points.iter().map(|p| p[0])).filter(|x| x.is_finite()).collect();
        xs.sort_by(f64::total_cmp);
        xs.dedup();
        let gap = xs.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
        if gap.is_finite() {
            gap * 0.8
        } else {
            x_span * 0.8
        }
    }
}

/// The family name the embedded font is registered under.
const FONT: &str = "sans-serif";

/// Registers the embedded font with plotters (once per process).
fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if plotters::style::register_font(FONT, FontStyle::Normal, sim::raster::FONT_TTF).is_err() {
            tracing::warn!("the embedded font did not load: figures have no text");
        }
    });
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

fn tick_label(t: f64) -> String {
    let a = t.abs();
    // Rounding noise around zero is zero (no "-0.00").
    if a < 1e-9 {
        "0".into()
    } else if a >= 1000.0 || (t - t.round()).abs() < 1e-6 {
        format!("{t:.0}")
    } else if a >= 1.0 {
        format!("{t:.1}")
    } else {
        // Two significant digits however small (0.25, 0.005), no trailing zeros.
        let decimals = ((-a.log10()).floor() as usize + 2).min(9);
        let text = format!("{t:.decimals$}");
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A suite's figure before any experiment has finished: bar series with no points.
    #[test]
    fn an_empty_bar_chart_draws_its_axes() {
        let chart = Chart::new("t", "x", "y").with("a", Vec::new(), Style::Bars).with("b", Vec::new(), Style::Bars);
        assert_eq!(chart.data_range(), ((0.0, 1.0), (-0.08, 1.08)));
        let dir = tempfile::tempdir().unwrap();
        chart.save(&dir.path().join("empty.png")).unwrap();
    }

    fn near(p: &[u8], c: Rgb) -> bool {
        (0..3).all(|i| p[i].abs_diff(c[i]) <= 12)
    }

    #[test]
    fn a_chart_is_written_as_png_and_svg_with_its_series_in_colour() {
        let dir = tempfile::tempdir().unwrap();
        let png = dir.path().join("c.png");
        let chart = Chart::new("latency", "x", "y").with("a", vec![[0.0, 0.0], [1.0, 1.0]], Style::Line);
        chart.save(&png).unwrap();
        let img = image::open(&png).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (900, 420));
        let n = img.pixels().filter(|p| near(&p.0, PALETTE[0])).count();
        assert!(n > 100, "only {n} pixels of the series colour");
        // Text is drawn: dark anti-aliased pixels beyond the axes' own.
        let grey = img.pixels().filter(|p| p.0[0] > 40 && p.0[0] < 200 && p.0[0] == p.0[1] && p.0[1] == p.0[2]).count();
        assert!(grey > 200, "{grey} grey pixels: no text?");
        let svg = std::fs::read_to_string(png.with_extension("svg")).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("latency") && svg.contains("<polyline"), "{}", &svg[..200.min(svg.len())]);
    }

    /// A categorical axis names its bars; a whisker spans its range.
    #[test]
    fn named_bars_with_ranges_draw() {
        let mut chart =
            Chart::new("suite", "method", "completed").with_ranges("town1", vec![[0.0, 10.0], [1.0, 4.0]], vec![(8.0, 13.0), (4.0, 4.0)], Style::Bars);
        chart.x_names = vec!["siphon 0.05/0.40".into(), "auto-pilot tau 0.01".into()];
        let ((x0, x1), (_, y1)) = chart.data_range();
        assert!(x0 <= -0.5 && x1 >= 1.5 && y1 >= 13.0, "{x0} {x1} {y1}");
        let dir = tempfile::tempdir().unwrap();
        let png = dir.path().join("s.png");
        chart.save(&png).unwrap();
        let svg = std::fs::read_to_string(png.with_extension("svg")).unwrap();
        assert!(svg.contains("siphon 0.05/0.40") && svg.contains("auto-pilot tau 0.01"), "the method names are written");
    }

    /// Small multiples: every chart in its cell, in the PNG and the SVG.
    #[test]
    fn a_grid_holds_every_chart() {
        let charts: Vec<Chart> =
            (0..5).map(|i| Chart::new(&format!("panel {i}"), "x", "y").with("a", vec![[0.0, 1.0], [1.0, i as f64]], Style::Line)).collect();
        let dir = tempfile::tempdir().unwrap();
        let png = dir.path().join("g.png");
        save_grid(&charts, 2, &png).unwrap();
        assert_eq!(image::open(&png).unwrap().to_rgb8().dimensions(), (2 * 900, 3 * 420));
        let svg = std::fs::read_to_string(png.with_extension("svg")).unwrap();
        assert!((0..5).all(|i| svg.contains(&format!("panel {i}"))), "every panel's title is in the SVG");
        assert!(matches!(save_grid(&[], 2, &png), Err(PlotError::NoCharts { .. })));
    }

    #[test]
    fn tick_labels_keep_two_significant_digits() {
        let labels: Vec<String> = [0.0, -1e-17, 0.005, 0.0125, 0.25, 0.5, 1.5, 12.0, 2500.0].map(tick_label).to_vec();
        assert_eq!(labels, ["0", "0", "0.005", "0.013", "0.25", "0.5", "1.5", "12", "2500"]);
    }

    #[test]
    fn a_log_axis_keeps_the_tail_visible() {
        let counts = vec![[1.0, 5000.0], [2.0, 300.0], [3.0, 2.0], [4.0, 1.0], [5.0, 0.0]];
        let mut chart = Chart::new("hist", "latency (us)", "frames").with("a", counts, Style::Bars);
        chart.log_y = true;
        // The empty bin has no place on a log axis; a bin of 1 frame stands on the axis.
        assert_eq!(chart.points(&chart.series[0]).len(), 4);
        let ((_, _), (y0, y1)) = chart.data_range();
        assert!(y0 < 0.0 && (y1 - 5000f64.log10()).abs() < 0.3, "{y0} {y1}");
        let dir = tempfile::tempdir().unwrap();
        chart.save(&dir.path().join("h.png")).unwrap();
    }
}
