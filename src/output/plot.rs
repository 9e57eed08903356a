//! Headless line plots for reports: PNG (plotters into an RGB buffer, the png crate) and SVG
//! (plotters' SVG backend), at any scale.
//!
//! The font is bundled (`assets/fonts/DejaVuSans.ttf`), so plots look the same on every machine
//! and need no system fonts.

use std::sync::Once;

use anyhow::Context;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
static FONT_ONCE: Once = Once::new();

/// Registers the bundled font once.
pub(crate) fn ensure_font() {
    FONT_ONCE.call_once(|| {
        // The bundled font is valid; a failure here would show as missing text, not a crash.
        let _ = register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// One curve: a name for the legend, (x, y) points (None leaves a gap), and a colour.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Points; `None` for a missing value (a failed or non-converged run).
    pub points: Vec<(f64, Option<f64>)>,
    /// Colour (r, g, b).
    pub color: (u8, u8, u8),
    /// Drawn dashed (a comparison curve: the linear mesh beside the nonlinear one).
    pub dashed: bool,
}

/// An arrow between two points of a plot (data coordinates), e.g. a jump between two
/// branches of a nonlinear response.
#[derive(Debug, Clone, PartialEq)]
pub struct Arrow {
    /// Tail (x, y).
    pub from: (f64, f64),
    /// Head (x, y).
    pub to: (f64, f64),
    /// Colour (r, g, b).
    pub color: (u8, u8, u8),
}

/// A line plot with vertical markers.
#[derive(Debug, Clone)]
pub struct LinePlot {
    /// Title.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Curves.
    pub series: Vec<Series>,
    /// Vertical markers (x, label), e.g. predicted critical speeds.
    pub markers: Vec<(f64, String)>,
    /// Shaded x ranges (from, to), e.g. unstable speeds.
    pub shaded: Vec<(f64, f64)>,
    /// Log-scale y axis.
    pub log_y: bool,
    /// Arrows drawn over the curves.
    pub arrows: Vec<Arrow>,
}

/// Colour of curve `i` of a family of `n` (a Harris map's relief amounts): from light blue (the
/// first, no relief) to dark red (the last); the explorer draws its map with the same ramp.
pub fn family_colour(i: usize, n: usize) -> (u8, u8, u8) {
    let t = i as f64 / (n.max(2) - 1) as f64;
    let lerp = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    (lerp(150.0, 160.0), lerp(170.0, 20.0), lerp(230.0, 30.0))
}

/// Renders the plot as PNG bytes of `width` × `height` pixels.
pub fn render_png(plot: &LinePlot, width: u32, height: u32) -> anyhow::Result<Vec<u8>> {
    render_png_scaled(plot, width, height, 1.0)
}

/// Renders the plot as PNG bytes at `scale` times `width` × `height` pixels: fonts, lines and
/// margins grow with it, so 2× is the same figure with twice the resolution.
pub fn render_png_scaled(
    plot: &LinePlot,
    width: u32,
    height: u32,
    scale: f64,
) -> anyhow::Result<Vec<u8>> {
    ensure_font();
    let (w, h) = scaled_size(width, height, scale);
    let mut rgb = vec![255u8; (w as usize) * (h as usize) * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw(&root, plot, scale)?;
        root.present().map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    }
    encode_png(&rgb, w, h, 3)
}

/// Renders the plot as an SVG document of `width` × `height` (scaled by `scale`) user units.
pub fn render_svg(plot: &LinePlot, width: u32, height: u32, scale: f64) -> anyhow::Result<String> {
    ensure_font();
    let (w, h) = scaled_size(width, height, scale);
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (w, h)).into_drawing_area();
        draw(&root, plot, scale)?;
        root.present().map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    }
    Ok(text)
}

/// The pixel size of a figure of `width` × `height` at `scale`.
pub fn scaled_size(width: u32, height: u32, scale: f64) -> (u32, u32) {
    let px = |v: u32| ((f64::from(v) * scale).round() as u32).max(1);
    (px(width), px(height))
}

/// About `target` round ticks (1, 2 or 5 × 10ⁿ apart) covering `lo..hi`, and their step.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, f64) {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return (vec![lo], 1.0);
    }
    let raw = span / target.max(1) as f64;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|k| k * magnitude)
        .find(|s| *s >= raw * 0.999)
        .unwrap_or(10.0 * magnitude);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    let ticks = (first..=last).map(|k| k as f64 * step).collect();
    (ticks, step)
}

/// A linear axis with the ticks given (round ones from [`nice_ticks`], so that every label
/// can carry the decimals of the step).
struct Ticked {
    inner: plotters::coord::types::RangedCoordf64,
    ticks: Vec<f64>,
}

impl Ticked {
    fn new(range: std::ops::Range<f64>, ticks: Vec<f64>) -> Self {
        Self {
            inner: range.into(),
            ticks,
        }
    }
}

impl plotters::coord::ranged1d::Ranged for Ticked {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;
    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }
    fn key_points<Hint: plotters::coord::ranged1d::KeyPointHint>(&self, _: Hint) -> Vec<f64> {
        self.ticks.clone()
    }
    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

/// Ticks of a logarithmic axis over `lo..hi`: 1, 2 and 5 × 10ⁿ, with 3, 4, 6, 7, 8 and 9 too
/// where the range spans less than a decade and a half (so that it has at least three).
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return Vec::new();
    }
    let leads: &[f64] = if hi / lo < 30.0 {
        &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]
    } else {
        &[1.0, 2.0, 5.0]
    };
    let (first, last) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let mut out = Vec::new();
    for e in first..=last {
        for k in leads {
            let v = k * 10f64.powi(e);
            if v >= lo * (1.0 - 1e-12) && v <= hi * (1.0 + 1e-12) {
                out.push(v);
            }
        }
    }
    out
}

/// A logarithmic axis with the ticks given.
struct LogTicked {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl LogTicked {
    fn new(lo: f64, hi: f64, ticks: Vec<f64>) -> Self {
        Self { lo, hi, ticks }
    }
}

impl plotters::coord::ranged1d::Ranged for LogTicked {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;
    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let span = self.hi.log10() - self.lo.log10();
        let f = (value.max(f64::MIN_POSITIVE).log10() - self.lo.log10()) / span;
        let (a, b) = (f64::from(limit.0), f64::from(limit.1));
        (a + f * (b - a)).round() as i32
    }
    fn key_points<Hint: plotters::coord::ranged1d::KeyPointHint>(&self, _: Hint) -> Vec<f64> {
        self.ticks.clone()
    }
    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// The legend's entries: a named series' name, colour and dash.
fn legend_entries(plot: &LinePlot) -> Vec<(String, RGBColor, bool)> {
    plot.series
        .iter()
        .filter(|s| !s.name.is_empty() && s.points.iter().any(|p| p.1.is_some()))
        .map(|s| {
            (
                s.name.clone(),
                RGBColor(s.color.0, s.color.1, s.color.2),
                s.dashed,
            )
        })
        .collect()
}

/// Draws the plot on `root`: the title and the legend in a strip above the data (a legend never
/// covers a curve), then the axes with round ticks labelled with their thousands separated.
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    plot: &LinePlot,
    scale: f64,
) -> anyhow::Result<()> {
    let px = |v: f64| (v * scale).round() as i32;
    let size = |v: f64| v * scale;
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("plot: {e}");
    root.fill(&WHITE).map_err(err)?;
    let (width, _) = root.dim_in_pixel();
    // Title, then the legend's entries in rows that wrap at the width.
    let title_font = ("sans-serif", size(22.0)).into_font();
    let legend_font = ("sans-serif", size(15.0)).into_font();
    let entries = legend_entries(plot);
    let (margin, swatch, gap, row) = (px(12.0), px(26.0), px(18.0), px(21.0));
    let mut placed = Vec::new();
    let (mut x, mut y) = (margin, px(40.0));
    for (name, color, dashed) in &entries {
        let (w, _) = root
            .estimate_text_size(name, &TextStyle::from(legend_font.clone()))
            .map_err(err)?;
        let need = swatch + px(6.0) + w as i32;
        if x > margin && x + need > width as i32 - margin {
            x = margin;
            y += row;
        }
        placed.push((x, y, name, *color, *dashed));
        x += need + gap;
    }
    let top = if entries.is_empty() {
        px(38.0)
    } else {
        y + row
    };
    let (head, body) = root.split_vertically(top.max(1) as u32);
    head.draw(&Text::new(
        plot.title.clone(),
        (margin, px(8.0)),
        title_font.clone(),
    ))
    .map_err(err)?;
    for (x, y, name, color, dashed) in placed {
        let mid = y + px(9.0);
        let style = color.stroke_width(px(3.0).max(1) as u32);
        if dashed {
            for k in 0..2 {
                let a = x + k * px(15.0);
                head.draw(&PathElement::new(
                    vec![(a, mid), (a + px(10.0), mid)],
                    style,
                ))
                .map_err(err)?;
            }
        } else {
            head.draw(&PathElement::new(
                vec![(x, mid), (x + swatch - px(2.0), mid)],
                style,
            ))
            .map_err(err)?;
        }
        head.draw(&Text::new(
            name.clone(),
            (x + swatch + px(6.0), y),
            legend_font.clone(),
        ))
        .map_err(err)?;
    }
    let xs = plot
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .filter(|x| x.is_finite());
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let ys = plot
        .series
        .iter()
        .flat_map(|s| s.points.iter().filter_map(|p| p.1))
        .filter(|y| y.is_finite() && (!plot.log_y || *y > 0.0));
    let (y0, y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    let (x0, x1) = if x0.is_finite() {
        (x0, x1.max(x0 + 1e-9))
    } else {
        (0.0, 1.0)
    };
    let (y0, y1) = if y0.is_finite() {
        (y0, y1.max(y0 * 1.0001 + 1e-12))
    } else {
        (0.0, 1.0)
    };
    let mut builder = ChartBuilder::on(&body);
    builder
        .margin(margin.max(0) as u32)
        .margin_top(px(4.0).max(0) as u32)
        .x_label_area_size(px(50.0).max(1) as u32)
        .y_label_area_size(px(86.0).max(1) as u32);
    let label_style = ("sans-serif", size(15.0));
    let desc_style = ("sans-serif", size(17.0));
    let (x_ticks, x_step) = nice_ticks(x0, x1, 8);
    let x_label = |x: &f64| crate::units::tick_label(*x, x_step);
    macro_rules! draw {
        ($chart:expr, $y_label:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(plot.x_label.as_str())
                .y_desc(plot.y_label.as_str())
                .label_style(label_style)
                .x_label_formatter(&x_label)
                .y_label_formatter(&$y_label)
                .axis_desc_style(desc_style)
                .bold_line_style(RGBColor(225, 225, 225).stroke_width(px(1.0).max(1) as u32))
                .light_line_style(TRANSPARENT)
                .axis_style(BLACK.stroke_width(px(1.0).max(1) as u32))
                .draw()
                .map_err(err)?;
            for &(a, b) in &plot.shaded {
                let (lo, hi) = (chart.y_range().start, chart.y_range().end);
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(a, lo), (b, hi)],
                        RGBColor(255, 210, 210).filled(),
                    )))
                    .map_err(err)?;
            }
            let x_range = chart.x_range();
            let (lo, hi) = (chart.y_range().start, chart.y_range().end);
            // A lone marker is the plot's design point (the design torque): drawn dark and
            // labelled large beside its line; many (critical speeds) stay light, with their
            // labels upright along the line, and markers closer than a label share one.
            let lone = plot.markers.len() == 1;
            let mut shown: Vec<(f64, String)> = Vec::new();
            // Closer than a label's height (in pixels) and two labels would overlap.
            let close = f64::from(px(14.0));
            let at = |x: f64| f64::from(chart.backend_coord(&(x, hi)).0);
            let mut markers: Vec<&(f64, String)> = plot
                .markers
                .iter()
                .filter(|m| x_range.contains(&m.0))
                .collect();
            markers.sort_by(|a, b| a.0.total_cmp(&b.0));
            for (x, label) in markers {
                match shown.last_mut() {
                    Some(last) if (at(*x) - at(last.0)).abs() < close => {
                        last.1 = format!("{} · {label}", last.1);
                    }
                    _ => shown.push((*x, label.clone())),
                }
            }
            let (grey, width, font) = if lone {
                (RGBColor(40, 40, 40), 2.0, 15.0)
            } else {
                (RGBColor(110, 110, 110), 1.0, 12.0)
            };
            for (x, label) in &shown {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(*x, lo), (*x, hi)],
                        grey.stroke_width(px(width).max(1) as u32),
                    )))
                    .map_err(err)?;
                let style = ("sans-serif", size(font)).into_font().color(&grey);
                let top = chart.backend_coord(&(*x, hi));
                if lone {
                    root.draw(&Text::new(
                        label.clone(),
                        (top.0 + px(4.0), top.1 + px(4.0)),
                        style,
                    ))
                    .map_err(err)?;
                } else {
                    let (w, _) = root.estimate_text_size(label, &style).map_err(err)?;
                    let upright = style.transform(FontTransform::Rotate270);
                    root.draw(&Text::new(
                        label.clone(),
                        (top.0 + px(2.0), top.1 + px(4.0) + w as i32),
                        upright,
                    ))
                    .map_err(err)?;
                }
            }
            let line = px(2.0).max(1) as u32;
            for s in &plot.series {
                let color = RGBColor(s.color.0, s.color.1, s.color.2);
                // Split at gaps so that a missing value breaks the line.
                let mut segments: Vec<Vec<(f64, f64)>> = vec![vec![]];
                for &(x, y) in &s.points {
                    match y.filter(|v| v.is_finite() && (!plot.log_y || *v > 0.0)) {
                        Some(y) => {
                            if let Some(seg) = segments.last_mut() {
                                seg.push((x, y));
                            }
                        }
                        None => segments.push(vec![]),
                    }
                }
                for seg in segments.into_iter().filter(|s| !s.is_empty()) {
                    if s.dashed {
                        chart
                            .draw_series(DashedLineSeries::new(
                                seg,
                                px(7.0).max(1) as u32,
                                px(5.0).max(1) as u32,
                                color.stroke_width(line),
                            ))
                            .map_err(err)?;
                    } else {
                        chart
                            .draw_series(LineSeries::new(seg, color.stroke_width(line)))
                            .map_err(err)?;
                    }
                }
            }
            for a in &plot.arrows {
                let usable =
                    |(x, y): (f64, f64)| x.is_finite() && y.is_finite() && (!plot.log_y || y > 0.0);
                if !(usable(a.from) && usable(a.to)) {
                    continue;
                }
                let p0 = chart.backend_coord(&a.from);
                let p1 = chart.backend_coord(&a.to);
                let style = RGBColor(a.color.0, a.color.1, a.color.2).stroke_width(line);
                root.draw(&PathElement::new(vec![p0, p1], style))
                    .map_err(err)?;
                for head in arrow_head(p0, p1, size(11.0)) {
                    root.draw(&PathElement::new(vec![p1, head], style))
                        .map_err(err)?;
                }
            }
        }};
    }
    if plot.log_y {
        let lo = (y0 * 0.8).max(1e-12);
        // Log ticks at 1, 2 and 5 × 10ⁿ, each with the decimals it needs.
        let hi = y1 * 1.25;
        let y_label = |y: &f64| crate::units::tick_label(*y, y.abs().min(1.0));
        draw!(
            builder
                .build_cartesian_2d(
                    Ticked::new(x0..x1, x_ticks),
                    LogTicked::new(lo, hi, log_ticks(lo, hi))
                )
                .map_err(err)?,
            y_label
        );
    } else {
        let pad = 0.08 * (y1.max(0.0) - y0.min(0.0));
        let lo = if y0 < 0.0 { y0 - pad } else { 0.0 };
        let hi = if y1 > 0.0 { y1 + pad } else { 0.0 };
        let (y_ticks, y_step) = nice_ticks(lo, hi, 6);
        let y_label = |y: &f64| crate::units::tick_label(*y, y_step);
        draw!(
            builder
                .build_cartesian_2d(Ticked::new(x0..x1, x_ticks), Ticked::new(lo..hi, y_ticks))
                .map_err(err)?,
            y_label
        );
    }
    Ok(())
}

/// The two ends of an arrow head of `length` pixels at `tip`, for an arrow from `tail`.
fn arrow_head(tail: (i32, i32), tip: (i32, i32), length: f64) -> [(i32, i32); 2] {
    let (dx, dy) = (f64::from(tip.0 - tail.0), f64::from(tip.1 - tail.1));
    let angle = dy.atan2(dx);
    let end = |a: f64| {
        (
            tip.0 - (length * a.cos()).round() as i32,
            tip.1 - (length * a.sin()).round() as i32,
        )
    };
    let spread = 25f64.to_radians();
    [end(angle + spread), end(angle - spread)]
}

/// Encodes 8-bit RGB (`channels` = 3) or RGBA (4) pixels as PNG bytes.
pub fn encode_png(pixels: &[u8], width: u32, height: u32, channels: u8) -> anyhow::Result<Vec<u8>> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(if channels == 4 {
            png::ColorType::Rgba
        } else {
            png::ColorType::Rgb
        });
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().context("PNG header")?;
        w.write_image_data(pixels).context("PNG data")?;
    }
    Ok(out)
}
