//! The stability chart as CSV and as a PNG map (speed × mesh damping ratio).

use anyhow::Context;
use plotters::prelude::*;

use crate::io::plot::{encode_png, ensure_font};
use crate::sim::gearbox::stability::StabilityChart;

/// Every point of every chart: design, speed, ζ_m, largest |μ|, growth rate, verdict.
pub fn stability_csv(charts: &[StabilityChart]) -> Result<String, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "design",
        "speed_rpm",
        "mesh_damping_ratio",
        "max_floquet_multiplier",
        "growth_rate_1_s",
        "stable",
    ])?;
    for c in charts {
        for (i, z) in c.zetas.iter().enumerate() {
            for (j, s) in c.speeds_rpm.iter().enumerate() {
                let mu = c.max_multiplier[i][j];
                w.write_record([
                    c.name.clone(),
                    format!("{s:.1}"),
                    format!("{z:.5}"),
                    format!("{mu:.8}"),
                    format!("{:.5}", c.growth_rate(i, j)),
                    (mu <= 1.0).to_string(),
                ])?;
            }
        }
    }
    let bytes = w
        .into_inner()
        .map_err(|e| csv::Error::from(e.into_error()))?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// Cell colour from the growth rate (1/s): red where unstable (darker = faster growth), pale
/// where stable (paler = better damped).
fn color(rate: f64) -> RGBColor {
    if rate > 0.0 {
        let t = (rate / 20.0).min(1.0);
        RGBColor(230 - (90.0 * t) as u8, 40, 30)
    } else {
        let t = (-rate / 30.0).min(1.0);
        let g = 200 + (50.0 * t) as u8;
        RGBColor(g, g, 255)
    }
}

/// The chart as a PNG map, `width` × `height` pixels.
pub fn stability_png(c: &StabilityChart, width: u32, height: u32) -> anyhow::Result<Vec<u8>> {
    ensure_font();
    let (ns, nz) = (c.speeds_rpm.len(), c.zetas.len());
    anyhow::ensure!(
        ns >= 2 && nz >= 1,
        "a stability map needs at least 2 speeds and 1 damping ratio"
    );
    let ds = (c.speeds_rpm[ns - 1] - c.speeds_rpm[0]) / (ns - 1) as f64;
    let dz = if nz > 1 {
        (c.zetas[nz - 1] - c.zetas[0]) / (nz - 1) as f64
    } else {
        c.zetas[0].max(1e-3)
    };
    let mut rgb = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
        let title = format!(
            "{}: parametric stability (red: largest Floquet multiplier > 1, unstable; {} of {} points)",
            c.name,
            c.unstable_points(),
            ns * nz
        );
        let x0 = c.speeds_rpm[0] - ds / 2.0;
        let x1 = c.speeds_rpm[ns - 1] + ds / 2.0;
        let y0 = c.zetas[0] - dz / 2.0;
        let y1 = c.zetas[nz - 1] + dz / 2.0;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 19))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(78)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("pinion speed (rpm)")
            .y_desc("mesh damping ratio ζ_m (–)")
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| format!("{y:.3}"))
            .draw()
            .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
        chart
            .draw_series(c.zetas.iter().enumerate().flat_map(|(i, z)| {
                c.speeds_rpm.iter().enumerate().map(move |(j, s)| {
                    Rectangle::new(
                        [(s - ds / 2.0, z - dz / 2.0), (s + ds / 2.0, z + dz / 2.0)],
                        color(c.growth_rate(i, j)).filled(),
                    )
                })
            }))
            .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
        root.present().map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    }
    encode_png(&rgb, width, height, 3).context("stability map")
}
