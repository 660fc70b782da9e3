//! Line, point and bar charts drawn on `sim::raster::Canvas`, for the
//! experiment reports and the latency profiles.

use std::path::Path;

use sim::raster::{Canvas, RasterError, Rgb};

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
}

const MARGIN_L: i64 = 70;
const MARGIN_R: i64 = 20;
const MARGIN_T: i64 = 40;
const MARGIN_B: i64 = 50;
const INK: Rgb = [30, 30, 30];
const GRID: Rgb = [225, 225, 225];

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
        }
    }

    /// Adds a series with the next palette colour.
    pub fn with(mut self, label: &str, points: Vec<[f64; 2]>, style: Style) -> Self {
        let color = PALETTE[self.series.len() % PALETTE.len()];
        self.series.push(Series { label: label.into(), points, color, style });
        self
    }

    fn data_range(&self) -> ((f64, f64), (f64, f64)) {
        let pts = self.series.iter().flat_map(|s| s.points.iter()).filter(|p| p[0].is_finite() && p[1].is_finite());
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for p in pts {
            x0 = x0.min(p[0]);
            x1 = x1.max(p[0]);
            y0 = y0.min(p[1]);
            y1 = y1.max(p[1]);
        }
        if self.series.iter().any(|s| s.style == Style::Bars) {
            y0 = y0.min(0.0);
        }
        let fix = |a: f64, b: f64| if !(a.is_finite() && b.is_finite()) { (0.0, 1.0) } else if b - a < 1e-12 { (a - 0.5, b + 0.5) } else { (a, b) };
        let xr = fix(x0, x1);
        let yr = self.y_range.unwrap_or_else(|| {
            let (a, b) = fix(y0, y1);
            let pad = (b - a) * 0.05;
            (a - pad, b + pad)
        });
        (xr, yr)
    }

    /// Draws the chart.
    pub fn render(&self) -> Canvas {
        let mut c = Canvas::new(self.width, self.height, [255, 255, 255]);
        let ((x0, x1), (y0, y1)) = self.data_range();
        let (pw, ph) = (self.width as i64 - MARGIN_L - MARGIN_R, self.height as i64 - MARGIN_T - MARGIN_B);
        let sx = |x: f64| MARGIN_L as f32 + ((x - x0) / (x1 - x0) * pw as f64) as f32;
        let sy = |y: f64| (MARGIN_T + ph) as f32 - ((y - y0) / (y1 - y0) * ph as f64) as f32;
        for &(a, b) in &self.spans {
            c.fill_rect(sx(a) as i64, MARGIN_T, (sx(b) as i64).max(sx(a) as i64 + 1), MARGIN_T + ph, self.span_color);
        }
        for t in ticks(y0, y1) {
            let y = sy(t);
            c.line([MARGIN_L as f32, y], [(MARGIN_L + pw) as f32, y], 1.0, GRID);
            let label = tick_label(t);
            c.text(MARGIN_L - 6 - Canvas::text_width(&label, 1), y as i64 - 3, &label, 1, INK);
        }
        for t in ticks(x0, x1) {
            let x = sx(t);
            c.line([x, (MARGIN_T + ph) as f32], [x, (MARGIN_T + ph + 4) as f32], 1.0, INK);
            let label = tick_label(t);
            c.text(x as i64 - Canvas::text_width(&label, 1) / 2, MARGIN_T + ph + 8, &label, 1, INK);
        }
        let (l, r, t, b) = (MARGIN_L as f32, (MARGIN_L + pw) as f32, MARGIN_T as f32, (MARGIN_T + ph) as f32);
        c.polyline(&[[l, t], [l, b], [r, b]], 1.0, INK);
        // Bars are 0.8 of the closest spacing of any two bars' x, so bar
        // series side by side (x offset per series) do not overlap.
        let mut bar_x: Vec<f64> =
            self.series.iter().filter(|s| s.style == Style::Bars).flat_map(|s| s.points.iter().map(|p| p[0])).filter(|x| x.is_finite()).collect();
        bar_x.sort_by(f64::total_cmp);
        bar_x.dedup();
        let gap = bar_x.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
        let bar_w = if gap.is_finite() { (gap / (x1 - x0) * pw as f64 * 0.8) as f32 } else { pw as f32 * 0.8 };
        for s in &self.series {
            let pts: Vec<[f32; 2]> = s.points.iter().filter(|p| p[0].is_finite() && p[1].is_finite()).map(|p| [sx(p[0]), sy(p[1])]).collect();
            match s.style {
                Style::Line => c.polyline(&pts, 1.5, s.color),
                Style::Points => pts.iter().for_each(|p| c.disc(p[0], p[1], 2.0, s.color)),
                Style::Bars => {
                    let bw = bar_w.max(1.0);
                    let base = sy(0.0f64.clamp(y0, y1));
                    for p in &pts {
                        let (top, bot) = (p[1].min(base), p[1].max(base));
                        c.fill_rect((p[0] - bw / 2.0) as i64, top as i64, (p[0] + bw / 2.0).ceil() as i64, bot.ceil() as i64 + 1, s.color);
                    }
                }
            }
        }
        c.text(MARGIN_L, 12, &self.title, 2, INK);
        c.text(MARGIN_L + pw / 2 - Canvas::text_width(&self.x_label, 1) / 2, self.height as i64 - 18, &self.x_label, 1, INK);
        c.text(4, MARGIN_T - 14, &self.y_label, 1, INK);
        let mut lx = MARGIN_L + pw;
        for s in self.series.iter().rev() {
            lx -= Canvas::text_width(&s.label, 1) + 24;
            c.fill_rect(lx, MARGIN_T - 12, lx + 10, MARGIN_T - 4, s.color);
            c.text(lx + 14, MARGIN_T - 12, &s.label, 1, INK);
        }
        c
    }

    /// Draws and writes the chart as PNG.
    pub fn save(&self, path: &Path) -> Result<(), RasterError> {
        self.render().save_png(path)
    }
}

/// About five round tick values covering `[a, b]`.
pub fn ticks(a: f64, b: f64) -> Vec<f64> {
    let span = b - a;
    if !span.is_finite() || span <= 0.0 {
        return vec![a];
    }
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag);
    let mut t = (a / step).ceil() * step;
    let mut out = Vec::new();
    while t <= b + step * 1e-9 {
        out.push(if t.abs() < step * 1e-9 { 0.0 } else { t });
        t += step;
    }
    out
}

fn tick_label(t: f64) -> String {
    let a = t.abs();
    if a == 0.0 {
        "0".into()
    } else if a >= 1000.0 || a.fract() == 0.0 {
        format!("{t:.0}")
    } else if a >= 1.0 {
        format!("{t:.1}")
    } else {
        format!("{t:.2}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover() {
        assert_eq!(ticks(0.0, 10.0), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        let t = ticks(-1.0, 1.0);
        assert_eq!(t.first(), Some(&-1.0));
        assert_eq!(t.last(), Some(&1.0));
    }

    /// A suite's figure before any experiment has finished: bar series with no points.
    #[test]
    fn an_empty_bar_chart_draws_its_axes() {
        let chart = Chart::new("t", "x", "y").with("a", Vec::new(), Style::Bars).with("b", Vec::new(), Style::Bars);
        assert_eq!(chart.data_range(), ((0.0, 1.0), (-0.05, 1.05)));
        chart.render();
    }

    #[test]
    fn series_are_drawn_in_their_colour() {
        let chart = Chart::new("t", "x", "y").with("a", vec![[0.0, 0.0], [1.0, 1.0]], Style::Line);
        let c = chart.render();
        let n = c.pixels().chunks(3).filter(|p| *p == PALETTE[0]).count();
        assert!(n > 100, "only {n} pixels of the series colour");
    }
}
