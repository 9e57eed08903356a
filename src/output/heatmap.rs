//! Heat maps of a design map's metric over two design variables (PNG): the cells coloured by
//! value, contour lines, the feasibility boundary, the study's designs and the best cell
//! marked, a colour bar with the metric's unit.

use anyhow::Context;
use plotters::prelude::*;

use super::plot::{encode_png, ensure_font};
use crate::units::significant;

/// A heat map to draw.
#[derive(Debug, Clone)]
pub struct HeatMap {
    /// Title.
    pub title: String,
    /// Second title line (what the marks mean).
    pub subtitle: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Colour-bar label with unit.
    pub value_label: String,
    /// The cells' x values (ascending or descending, equally spaced).
    pub xs: Vec<f64>,
    /// The cells' y values.
    pub ys: Vec<f64>,
    /// One value per cell, row by row (`iy · nx + ix`); NaN where there is none.
    pub values: Vec<f64>,
    /// Whether each cell is feasible (its geometry checks pass).
    pub feasible: Vec<bool>,
    /// Designs to mark: name, x, y.
    pub markers: Vec<(String, f64, f64)>,
    /// The best feasible cell (x, y), marked.
    pub best: Option<(f64, f64)>,
}

/// Colour of `t` ∈ [0, 1] on a perceptually ordered scale from dark blue through green to
/// yellow (five stops of the viridis scale, linearly interpolated).
pub fn scale_colour(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (STOPS.len() - 1) as f64;
    let i = (s.floor() as usize).min(STOPS.len() - 2);
    let f = s - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let lerp = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

/// How values map onto the colour scale: linear, or logarithmic where the values are all
/// positive and span more than a factor of [`LOG_RATIO`] (a resonance's DMF beside the quiet
/// designs' would otherwise leave every other cell the darkest colour).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColourScale {
    /// Smallest value.
    pub lo: f64,
    /// Largest value.
    pub hi: f64,
    /// Logarithmic.
    pub log: bool,
}

/// The ratio of the largest to the smallest value beyond which the scale is logarithmic.
pub const LOG_RATIO: f64 = 30.0;

impl ColourScale {
    /// The scale of `values` (NaN ignored).
    pub fn of(values: impl Iterator<Item = f64>) -> Self {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values.filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        Self {
            lo,
            hi,
            log: lo > 0.0 && hi / lo > LOG_RATIO,
        }
    }

    /// Where `v` lies on the scale, 0 … 1.
    pub fn position(&self, v: f64) -> f64 {
        let (f, lo, hi) = if self.log {
            (v.ln(), self.lo.ln(), self.hi.ln())
        } else {
            (v, self.lo, self.hi)
        };
        if hi > lo {
            ((f - lo) / (hi - lo)).clamp(0.0, 1.0)
        } else {
            0.5
        }
    }

    /// Round levels inside the range: 1, 2, 5 × powers of ten on a log scale.
    pub fn levels(&self, n: usize) -> Vec<f64> {
        if !self.log {
            return nice_levels(self.lo, self.hi, n);
        }
        let mut out = Vec::new();
        let mut p = 10f64.powf(self.lo.log10().floor());
        while p < self.hi && out.len() < 40 {
            for m in [1.0, 2.0, 5.0] {
                let v = m * p;
                if v > self.lo && v < self.hi {
                    out.push(v);
                }
            }
            p *= 10.0;
        }
        out
    }
}

/// `c` washed towards white (an infeasible cell's colour).
fn washed(c: RGBColor) -> RGBColor {
    let w = |v: u8| (f64::from(v) * 0.35 + 255.0 * 0.65).round() as u8;
    RGBColor(w(c.0), w(c.1), w(c.2))
}

/// Up to about `n` round levels between `lo` and `hi` (steps of 1, 2 or 5 × a power of ten),
/// strictly inside the range.
pub fn nice_levels(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) || n == 0 {
        return Vec::new();
    }
    let raw = (hi - lo) / n as f64;
    let p = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * p);
    let mut v = (lo / step).floor() * step + step;
    let mut out = Vec::new();
    while v < hi - 1e-9 * step && out.len() < 4 * n {
        // Round-off of the multiples (0.30000000000000004) cleaned to the step's digits.
        let k = (v / step).round() * step;
        out.push(format!("{k:.11e}").parse().unwrap_or(k));
        v += step;
    }
    out
}

/// The values with each NaN replaced by the mean of its valued neighbours, repeatedly (so a
/// contour does not bend around the cells without a value; its segments there are dropped).
fn filled(values: &[f64], nx: usize, ny: usize) -> Vec<f64> {
    let mut v = values.to_vec();
    if v.iter().all(|x| !x.is_finite()) {
        return v;
    }
    loop {
        let mut changed = false;
        let before = v.clone();
        for iy in 0..ny {
            for ix in 0..nx {
                let i = iy * nx + ix;
                if before[i].is_finite() {
                    continue;
                }
                let mut sum = 0.0;
                let mut n = 0.0;
                let mut add = |j: usize| {
                    if before[j].is_finite() {
                        sum += before[j];
                        n += 1.0;
                    }
                };
                if ix > 0 {
                    add(i - 1);
                }
                if ix + 1 < nx {
                    add(i + 1);
                }
                if iy > 0 {
                    add(i - nx);
                }
                if iy + 1 < ny {
                    add(i + nx);
                }
                if n > 0.0 {
                    v[i] = sum / n;
                    changed = true;
                }
            }
        }
        if !changed {
            return v;
        }
    }
}

/// Contour segments of `values` at `levels` in grid coordinates (cell `ix` centred on
/// `ix`), only those inside the hull of the cell centres and in cells with a value.
fn contour_segments(
    values: &[f64],
    nx: usize,
    ny: usize,
    levels: &[f64],
) -> Vec<((f64, f64), (f64, f64))> {
    if nx < 2 || ny < 2 || levels.is_empty() {
        return Vec::new();
    }
    let grid = filled(values, nx, ny);
    if grid.iter().any(|x| !x.is_finite()) {
        return Vec::new();
    }
    let Ok(lines) = contour::ContourBuilder::new(nx, ny, true).lines(&grid, levels) else {
        return Vec::new();
    };
    // The builder puts cell i's value at i + 0.5.
    let inside = |p: (f64, f64)| {
        p.0 >= 0.0 && p.0 <= (nx - 1) as f64 && p.1 >= 0.0 && p.1 <= (ny - 1) as f64
    };
    let valued = |p: (f64, f64)| {
        let (ix, iy) = (p.0.round() as usize, p.1.round() as usize);
        values
            .get(iy.min(ny - 1) * nx + ix.min(nx - 1))
            .is_some_and(|v| v.is_finite())
    };
    let mut out = Vec::new();
    for line in &lines {
        for ls in &line.geometry().0 {
            for w in ls.0.windows(2) {
                let a = (w[0].x - 0.5, w[0].y - 0.5);
                let b = (w[1].x - 0.5, w[1].y - 0.5);
                let mid = ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0);
                if inside(a) && inside(b) && valued(mid) {
                    out.push((a, b));
                }
            }
        }
    }
    out
}

/// Renders the heat map as PNG bytes of `width` × `height` pixels.
pub fn render_heatmap_png(map: &HeatMap, width: u32, height: u32) -> anyhow::Result<Vec<u8>> {
    ensure_font();
    let (nx, ny) = (map.xs.len(), map.ys.len());
    anyhow::ensure!(
        nx >= 1 && ny >= 1 && map.values.len() == nx * ny && map.feasible.len() == nx * ny,
        "a heat map needs one value and one feasibility per cell"
    );
    let step = |v: &[f64]| {
        if v.len() > 1 {
            (v[v.len() - 1] - v[0]) / (v.len() - 1) as f64
        } else {
            1.0
        }
    };
    let (dx, dy) = (step(&map.xs), step(&map.ys));
    let (dx, dy) = (
        if dx == 0.0 { 1.0 } else { dx },
        if dy == 0.0 { 1.0 } else { dy },
    );
    // The scale of the feasible cells (a pointed tip's negative thickness, or the ε of gears
    // that do not mesh, would stretch it); where none is, of every cell.
    let feasible_only = map
        .values
        .iter()
        .zip(&map.feasible)
        .filter(|(_, ok)| **ok)
        .map(|(v, _)| *v);
    let scale = if map.feasible.iter().any(|ok| *ok) {
        ColourScale::of(feasible_only)
    } else {
        ColourScale::of(map.values.iter().copied())
    };
    let t = |v: f64| scale.position(v);
    let err = |e: &dyn std::fmt::Debug| anyhow::anyhow!("heat map: {e:?}");

    let mut rgb = vec![255u8; (width * height * 3) as usize];
    {
        let whole = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        whole.fill(&WHITE).map_err(|e| err(&e))?;
        let (top, rest) = whole.split_vertically(58);
        top.draw(&Text::new(
            map.title.clone(),
            (14, 8),
            ("sans-serif", 19).into_font(),
        ))
        .map_err(|e| err(&e))?;
        top.draw(&Text::new(
            map.subtitle.clone(),
            (14, 34),
            ("sans-serif", 14).into_font().color(&RGBColor(70, 70, 70)),
        ))
        .map_err(|e| err(&e))?;
        let (root, bar) = rest.split_horizontally(width.saturating_sub(150));
        let (x0, x1) = (map.xs[0] - dx / 2.0, map.xs[nx - 1] + dx / 2.0);
        let (y0, y1) = (map.ys[0] - dy / 2.0, map.ys[ny - 1] + dy / 2.0);
        let mut chart = ChartBuilder::on(&root)
            .margin(14)
            .x_label_area_size(52)
            .y_label_area_size(78)
            .build_cartesian_2d(x0.min(x1)..x0.max(x1), y0.min(y1)..y0.max(y1))
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(map.x_label.clone())
            .y_desc(map.y_label.clone())
            .x_labels(8)
            .y_labels(8)
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .x_label_formatter(&|v| significant(*v, 4))
            .y_label_formatter(&|v| significant(*v, 4))
            .draw()
            .map_err(|e| err(&e))?;
        // Cells.
        chart
            .draw_series((0..ny).flat_map(|iy| {
                (0..nx).map(move |ix| {
                    let i = iy * nx + ix;
                    let (x, y) = (map.xs[ix], map.ys[iy]);
                    let v = map.values[i];
                    let c = if v.is_finite() {
                        let c = scale_colour(t(v));
                        if map.feasible[i] {
                            c
                        } else {
                            washed(c)
                        }
                    } else {
                        RGBColor(200, 200, 200)
                    };
                    Rectangle::new(
                        [(x - dx / 2.0, y - dy / 2.0), (x + dx / 2.0, y + dy / 2.0)],
                        c.filled(),
                    )
                })
            }))
            .map_err(|e| err(&e))?;
        // Contour lines, only over feasible cells' values.
        let feasible_values: Vec<f64> = map
            .values
            .iter()
            .zip(&map.feasible)
            .map(|(v, ok)| if *ok { *v } else { f64::NAN })
            .collect();
        let levels = scale.levels(6);
        // On a log scale the contours follow the logarithm.
        let contoured: Vec<f64> = if scale.log {
            feasible_values.iter().map(|v| v.ln()).collect()
        } else {
            feasible_values
        };
        let contour_levels: Vec<f64> = if scale.log {
            levels.iter().map(|v| v.ln()).collect()
        } else {
            levels.clone()
        };
        let to_data = |p: (f64, f64)| (map.xs[0] + p.0 * dx, map.ys[0] + p.1 * dy);
        chart
            .draw_series(
                contour_segments(&contoured, nx, ny, &contour_levels)
                    .into_iter()
                    .map(|(a, b)| {
                        PathElement::new(
                            vec![to_data(a), to_data(b)],
                            RGBColor(255, 255, 255).stroke_width(1),
                        )
                    }),
            )
            .map_err(|e| err(&e))?;
        // The feasibility boundary: the edges between a feasible cell and an infeasible one.
        let mut edges = Vec::new();
        for iy in 0..ny {
            for ix in 0..nx {
                let i = iy * nx + ix;
                let (x, y) = (map.xs[ix], map.ys[iy]);
                if ix + 1 < nx && map.feasible[i] != map.feasible[i + 1] {
                    let xe = x + dx / 2.0;
                    edges.push(vec![(xe, y - dy / 2.0), (xe, y + dy / 2.0)]);
                }
                if iy + 1 < ny && map.feasible[i] != map.feasible[i + nx] {
                    let ye = y + dy / 2.0;
                    edges.push(vec![(x - dx / 2.0, ye), (x + dx / 2.0, ye)]);
                }
            }
        }
        chart
            .draw_series(
                edges
                    .into_iter()
                    .map(|e| PathElement::new(e, BLACK.stroke_width(3))),
            )
            .map_err(|e| err(&e))?;
        // The study's designs (a ring with a name), the best cell (a cross in a ring).
        let label = ("sans-serif", 15).into_font();
        for (name, x, y) in &map.markers {
            chart
                .draw_series(std::iter::once(Circle::new(
                    (*x, *y),
                    7,
                    RGBColor(220, 30, 30).stroke_width(3),
                )))
                .map_err(|e| err(&e))?;
            chart
                .draw_series(std::iter::once(Text::new(
                    name.clone(),
                    (*x, *y),
                    label.clone().color(&BLACK),
                )))
                .map_err(|e| err(&e))?;
        }
        if let Some((x, y)) = map.best {
            chart
                .draw_series([
                    PathElement::new(
                        vec![(x - dx / 2.0, y - dy / 2.0), (x + dx / 2.0, y + dy / 2.0)],
                        WHITE.stroke_width(3),
                    ),
                    PathElement::new(
                        vec![(x - dx / 2.0, y + dy / 2.0), (x + dx / 2.0, y - dy / 2.0)],
                        WHITE.stroke_width(3),
                    ),
                ])
                .map_err(|e| err(&e))?;
            chart
                .draw_series(std::iter::once(Circle::new(
                    (x, y),
                    9,
                    BLACK.stroke_width(2),
                )))
                .map_err(|e| err(&e))?;
        }
        colour_bar(&bar, &scale, &levels, &map.value_label)?;
        whole.present().map_err(|e| err(&e))?;
    }
    encode_png(&rgb, width, height, 3).context("heat map")
}

/// The colour bar: the scale from `lo` (bottom) to `hi` (top), the contour levels labelled.
fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    scale: &ColourScale,
    levels: &[f64],
    label: &str,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let (_, h) = area.dim_in_pixel();
    let (top, bottom) = (40i32, h as i32 - 70);
    let (x0, x1) = (10i32, 32i32);
    let err = |e| anyhow::anyhow!("heat map: {e:?}");
    let font = ("sans-serif", 14).into_font();
    area.draw(&Text::new(label.to_string(), (2, 10), font.clone()))
        .map_err(err)?;
    let (lo, hi) = (scale.lo, scale.hi);
    if scale.log {
        area.draw(&Text::new("(log scale)".to_string(), (2, 24), font.clone()))
            .map_err(err)?;
    }
    if !(lo.is_finite() && hi.is_finite()) {
        area.draw(&Text::new("no values".to_string(), (x0, top), font))
            .map_err(err)?;
        return Ok(());
    }
    let span = (bottom - top).max(1);
    for y in top..bottom {
        let t = f64::from(bottom - y) / f64::from(span);
        area.draw(&Rectangle::new(
            [(x0, y), (x1, y + 1)],
            scale_colour(t).filled(),
        ))
        .map_err(err)?;
    }
    let at = |v: f64| bottom - (scale.position(v) * f64::from(span)).round() as i32;
    let mut ticks = vec![lo, hi];
    ticks.extend_from_slice(levels);
    for v in ticks {
        let y = at(v);
        area.draw(&PathElement::new(vec![(x1, y), (x1 + 5, y)], BLACK))
            .map_err(err)?;
        area.draw(&Text::new(significant(v, 4), (x1 + 8, y - 7), font.clone()))
            .map_err(err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scale_over_decades_is_logarithmic() {
        let s = ColourScale::of([2000.0, 20000.0, 310000.0, f64::NAN].into_iter());
        assert!(s.log);
        assert!((s.position(20000.0) - (10f64.ln() / 155f64.ln())).abs() < 1e-12);
        assert_eq!(s.levels(6)[..3], [5000.0, 10000.0, 20000.0]);
        let l = ColourScale::of([1.5, 2.9].into_iter());
        assert!(!l.log);
        assert!((l.position(2.2) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn levels_are_round_and_inside() {
        assert_eq!(nice_levels(0.03, 0.97, 5), vec![0.2, 0.4, 0.6, 0.8]);
        assert_eq!(nice_levels(1.0, 1.0, 5), Vec::<f64>::new());
        let l = nice_levels(1234.0, 98765.0, 6);
        assert!(l
            .iter()
            .all(|v| *v > 1234.0 && *v < 98765.0 && v % 10000.0 == 0.0));
    }

    #[test]
    fn a_plane_has_straight_contours_at_the_right_places() {
        // v = ix: the level 2.5 lies half-way between columns 2 and 3, on every row.
        let (nx, ny) = (6, 4);
        let v: Vec<f64> = (0..ny).flat_map(|_| (0..nx).map(|ix| ix as f64)).collect();
        let segs = contour_segments(&v, nx, ny, &[2.5]);
        assert!(!segs.is_empty());
        for (a, b) in segs {
            assert!(
                (a.0 - 2.5).abs() < 1e-9 && (b.0 - 2.5).abs() < 1e-9,
                "{a:?} {b:?}"
            );
        }
    }

    #[test]
    fn no_contour_runs_through_cells_without_a_value() {
        let (nx, ny) = (6, 4);
        let mut v: Vec<f64> = (0..ny).flat_map(|_| (0..nx).map(|ix| ix as f64)).collect();
        for iy in 0..ny {
            v[iy * nx + 2] = f64::NAN;
            v[iy * nx + 3] = f64::NAN;
        }
        assert!(contour_segments(&v, nx, ny, &[2.5]).is_empty());
    }
}
