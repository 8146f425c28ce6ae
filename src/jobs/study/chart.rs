//! The study's pictures: the MSE- and RMSE-against-time charts (SVG and PNG, drawn with plotters from the
//! summary), per-pixel maps in a perceptual colour scale, and the side-by-side crops.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

use super::report::SummaryRow;
use crate::error::{Error, Result};
use crate::film::Film;
use crate::output::{PngColor, write_atomically, write_png};

/// Chart size in pixels (and SVG units).
const CHART_SIZE: (u32, u32) = (900, 640);

/// One colour per sampler, in the order they are charted (Okabe–Ito, colour-blind safe).
const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
];

fn chart_error(path: &Path) -> impl Fn(String) -> Error + '_ {
    move |message| Error::Chart {
        path: path.to_owned(),
        message,
    }
}

/// Registers the embedded DejaVu Sans as plotters' `sans-serif` (once).
fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is compiled in and known to parse; a failure would only lose the text.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// The error a chart plots.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measure {
    /// Mean MSE.
    Mse,
    /// Mean RMSE.
    Rmse,
}

impl Measure {
    fn of(self, s: &SummaryRow) -> f64 {
        match self {
            Measure::Mse => s.mean_mse,
            Measure::Rmse => s.mean_rmse,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Measure::Mse => "MSE",
            Measure::Rmse => "RMSE",
        }
    }
}

/// Draws the log-log error-against-seconds chart of `summary`: one curve per sampler and
/// kind, the same colour per sampler, fixed counts solid with dots, adaptive targets dashed
/// with triangles; a sampler with a warp other than polar is drawn thinner.
fn draw_error_vs_time<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    summary: &[SummaryRow],
    measure: Measure,
) -> std::result::Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let span = |f: &dyn Fn(&SummaryRow) -> f64| {
        let lo = summary.iter().map(f).fold(f64::INFINITY, f64::min);
        let hi = summary.iter().map(f).fold(0.0f64, f64::max);
        (lo / 1.3)..(hi * 1.3)
    };
    let (xs, ys) = (span(&|s| s.mean_seconds), span(&|s| measure.of(s)));
    // The curves fall from upper left to lower right; room on the right holds the legend
    // above the slowest points.
    let xs = xs.start..xs.end * 6.0;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 26))
        .margin(16)
        .x_label_area_size(56)
        .y_label_area_size(90)
        .build_cartesian_2d(xs.log_scale(), ys.log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_labels(12)
        .y_labels(12)
        .x_desc("seconds per image (log)")
        .y_desc(format!("{} against the reference (log)", measure.name()))
        .axis_desc_style(("sans-serif", 20))
        .label_style(("sans-serif", 16))
        .x_label_formatter(&|v| format!("{v:.3}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(err)?;
    let mut samplers: Vec<&str> = Vec::new();
    for s in summary {
        if !samplers.contains(&s.sampler.as_str()) {
            samplers.push(&s.sampler);
        }
    }
    // A sampler with a warp other than polar (`halton+concentric`) takes its sampler's colour
    // and a dashed line.
    let mut bases: Vec<&str> = Vec::new();
    for name in &samplers {
        let base = name.split('+').next().unwrap_or(name);
        if !bases.contains(&base) {
            bases.push(base);
        }
    }
    for name in &samplers {
        let (base, warped) = match name.split_once('+') {
            Some((base, _)) => (base, true),
            None => (*name, false),
        };
        let i = bases.iter().position(|b| *b == base).unwrap_or(0);
        let colour = PALETTE[i % PALETTE.len()];
        for kind in ["fixed", "adaptive"] {
            let pts: Vec<(f64, f64)> = summary
                .iter()
                .filter(|s| s.sampler == *name && s.kind == kind)
                .map(|s| (s.mean_seconds, measure.of(s)))
                .collect();
            if pts.is_empty() {
                continue;
            }
            let style = colour.stroke_width(if warped { 1 } else { 2 });
            if kind == "fixed" {
                chart
                    .draw_series(LineSeries::new(pts.clone(), style))
                    .map_err(err)?
                    .label(*name)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3))
                    });
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled())))
                    .map_err(err)?;
            } else {
                chart
                    .draw_series(DashedLineSeries::new(pts.clone(), 8, 5, style))
                    .map_err(err)?
                    .label(format!("{name} adaptive"))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 10, y)], colour.stroke_width(3))
                    });
                chart
                    .draw_series(
                        pts.iter()
                            .map(|&p| TriangleMarker::new(p, 6, colour.filled())),
                    )
                    .map_err(err)?;
            }
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

/// Writes the chart of `measure` against time as `svg` and `png`.
pub fn error_vs_time(
    (svg, png): (&Path, &Path),
    title: &str,
    summary: &[SummaryRow],
    measure: Measure,
) -> Result<()> {
    register_fonts();
    let mut text = String::new();
    draw_error_vs_time(
        SVGBackend::with_string(&mut text, CHART_SIZE).into_drawing_area(),
        title,
        summary,
        measure,
    )
    .map_err(chart_error(svg))?;
    write_atomically(svg, |w| {
        std::io::Write::write_all(w, text.as_bytes()).map_err(|e| Error::io(svg, e))
    })?;
    let (w, h) = CHART_SIZE;
    let mut rgb = vec![0u8; 3 * w as usize * h as usize];
    draw_error_vs_time(
        BitMapBackend::with_buffer(&mut rgb, CHART_SIZE).into_drawing_area(),
        title,
        summary,
        measure,
    )
    .map_err(chart_error(png))?;
    write_png_rgb(png, w, h, &rgb)
}

/// Writes an 8-bit RGB PNG.
pub fn write_png_rgb(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<()> {
    write_png(path, (width, height), PngColor::Rgb, rgb, &Vec::new())?.commit()
}

/// Viridis at `t ∈ [0, 1]`, interpolated between nine of its stops.
pub fn viridis(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 9] = [
        [68.0, 1.0, 84.0],
        [71.0, 44.0, 122.0],
        [59.0, 81.0, 139.0],
        [44.0, 113.0, 142.0],
        [33.0, 144.0, 141.0],
        [39.0, 173.0, 129.0],
        [92.0, 200.0, 99.0],
        [170.0, 220.0, 50.0],
        [253.0, 231.0, 37.0],
    ];
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let c = |k: usize| (STOPS[i][k] + f * (STOPS[i + 1][k] - STOPS[i][k])).round() as u8;
    [c(0), c(1), c(2)]
}

/// Writes `values` (one per pixel of a `width × height` image) as a viridis map of
/// √(value / vmax), clamped to 1 (brighter is larger; the square root spreads the many small
/// values); pixels outside `mask` are black.
pub fn heat_map(
    path: &Path,
    values: &[f64],
    mask: &[bool],
    (width, height): (u32, u32),
    vmax: f64,
) -> Result<()> {
    let rgb: Vec<u8> = values
        .iter()
        .zip(mask)
        .flat_map(|(&v, &m)| {
            if m {
                viridis(if vmax > 0.0 {
                    (v / vmax).max(0.0).sqrt()
                } else {
                    0.0
                })
            } else {
                [0, 0, 0]
            }
        })
        .collect();
    write_png_rgb(path, width, height, &rgb)
}

/// The `q`-quantile (0..1) of the masked values (0 if none).
pub fn quantile(values: &[f64], mask: &[bool], q: f64) -> f64 {
    let mut v: Vec<f64> = values
        .iter()
        .zip(mask)
        .filter(|(_, m)| **m)
        .map(|(v, _)| *v)
        .collect();
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize]
}

/// A crop rectangle in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Crop {
    /// Left column.
    pub x: u32,
    /// Top row.
    pub y: u32,
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
}

/// Writes the same `crop` of each film side by side, magnified `zoom` times, each labelled.
pub fn crops(path: &Path, films: &[(String, &Film)], crop: Crop, zoom: u32) -> Result<()> {
    register_fonts();
    let (label_h, gap) = (30u32, 6u32);
    let n = films.len() as u32;
    let (cw, ch) = (crop.width * zoom, crop.height * zoom);
    let (w, h) = (n * cw + (n + 1) * gap, ch + label_h + gap);
    let mut rgb = vec![255u8; 3 * w as usize * h as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| chart_error(path)(e.to_string());
        root.fill(&WHITE).map_err(err)?;
        for (k, (name, film)) in films.iter().enumerate() {
            let x0 = gap + k as u32 * (cw + gap);
            root.draw(&Text::new(
                name.clone(),
                (x0 as i32, 4),
                ("sans-serif", 20).into_font().color(&BLACK),
            ))
            .map_err(err)?;
            for py in 0..ch {
                for px in 0..cw {
                    let (sx, sy) = (crop.x + px / zoom, crop.y + py / zoom);
                    let i = film.index(sx.min(film.width - 1), sy.min(film.height - 1));
                    let v = (film.y[i].clamp(0.0, 1.0) * 255.0).round() as u8;
                    root.draw_pixel(
                        ((x0 + px) as i32, (label_h + py) as i32),
                        &RGBColor(v, v, v),
                    )
                    .map_err(err)?;
                }
            }
        }
        root.present().map_err(err)?;
    }
    write_png_rgb(path, w, h, &rgb)
}
