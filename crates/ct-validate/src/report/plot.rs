//! The plot: each group's success rate with its Wilson interval, baseline beside candidate.
//!
//! Drawn with `plotters` into an RGB buffer (bitmap backend, no system library), text in
//! DejaVu Sans embedded by the `dejavu` crate (no fontconfig), encoded as PNG by `image`.
//! The bytes are a function of the report.

use std::sync::Once;

use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use super::format::format_confidence;
use super::{CompareReport, Verdict};
use crate::error::CompareError;

const BASELINE: RGBColor = RGBColor(31, 119, 180);
const CANDIDATE: RGBColor = RGBColor(255, 127, 14);
const REGRESSED: RGBColor = RGBColor(176, 0, 32);
const FONT: &str = "sans-serif";

fn register_fonts() -> Result<(), CompareError> {
    static ONCE: Once = Once::new();
    let mut result = Ok(());
    ONCE.call_once(|| {
        result = register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
            .and_then(|()| register_font(FONT, FontStyle::Bold, dejavu::sans::bold()))
            .map_err(|_| CompareError::Plot("the embedded DejaVu font does not load".into()));
    });
    result
}

/// The plot of `report` as PNG bytes.
pub fn render_png(report: &CompareReport) -> Result<Vec<u8>, CompareError> {
    register_fonts()?;
    let groups = report.groups.len().max(1);
    let (w, h) = ((200 * groups as u32 + 220).max(720), 520_u32);
    let mut buffer = vec![0_u8; (w * h * 3) as usize];
    draw(report, &mut buffer, (w, h)).map_err(|e| CompareError::Plot(e.to_string()))?;
    let image = image::RgbImage::from_raw(w, h, buffer).ok_or_else(|| CompareError::Plot("buffer size".into()))?;
    let mut png = Vec::new();
    image.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).map_err(|e| CompareError::Plot(e.to_string()))?;
    Ok(png)
}

/// Draws the plot of `report` and writes it to `path` as PNG.
pub fn plot_png(report: &CompareReport, path: &std::path::Path) -> Result<(), CompareError> {
    let png = render_png(report)?;
    std::fs::write(path, png).map_err(|source| CompareError::Io { path: path.display().to_string(), source })
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

fn draw(report: &CompareReport, buffer: &mut [u8], size: (u32, u32)) -> DrawResult {
    let root = BitMapBackend::with_buffer(buffer, size).into_drawing_area();
    root.fill(&WHITE)?;
    let n = report.groups.len().max(1) as f64;
    let caption = format!("Success rate per group over the paired seeds ({} Wilson intervals)", format_confidence(report.options.confidence));
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, (FONT, 20).into_font())
        .margin(16)
        .x_label_area_size(70)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.5..(n - 0.5), 0.0..1.0)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(225, 225, 225))
        .x_labels(0)
        .y_labels(11)
        .y_label_formatter(&|y| format!("{:.0} %", 100.0 * y))
        .y_desc("success rate")
        .label_style((FONT, 14).into_font())
        .axis_desc_style((FONT, 15).into_font())
        .draw()?;
    for (side, color, offset) in [("baseline", BASELINE, -0.14), ("candidate", CANDIDATE, 0.14)] {
        let rates: Vec<(f64, super::Rate)> = report.groups.iter().enumerate().map(|(i, g)| (i as f64 + offset, if side == "baseline" { g.success.baseline } else { g.success.candidate })).collect();
        let style = color.stroke_width(2);
        chart
            .draw_series(rates.iter().map(|(x, r)| ErrorBar::new_vertical(*x, r.interval[0], r.rate, r.interval[1], style, 14)))?
            .label(side)
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, color.filled()));
        chart.draw_series(rates.iter().map(|(x, r)| Circle::new((*x, r.rate), 5, color.filled())))?;
        chart.draw_series(rates.iter().map(|(x, r)| Text::new(format!("{:.0} %", 100.0 * r.rate), (*x + 0.04, r.rate), (FONT, 13).into_font().color(&color))))?;
    }
    chart.configure_series_labels().position(SeriesLabelPosition::LowerRight).border_style(BLACK).background_style(WHITE.mix(0.9)).label_font((FONT, 14).into_font()).draw()?;
    // Group names under the axis, centred on each group, red when something regressed.
    for (i, g) in report.groups.iter().enumerate() {
        let (px, py) = chart.backend_coord(&(i as f64, 0.0));
        let regressed = g.success.test.verdict == Verdict::Regressed || g.metrics.iter().any(|m| m.test.verdict == Verdict::Regressed);
        let color = if regressed { REGRESSED } else { BLACK };
        let centred = |size: u32| (FONT, size).into_font().color(&color).pos(plotters::style::text_anchor::Pos::new(plotters::style::text_anchor::HPos::Center, plotters::style::text_anchor::VPos::Top));
        root.draw(&Text::new(g.group.clone(), (px, py + 10), centred(15)))?;
        let sub = format!("{} pairs, Δ {:+.1} pts{}", g.pairs, 100.0 * g.success.difference, if regressed { ", REGRESSED" } else { "" });
        root.draw(&Text::new(sub, (px, py + 30), centred(13)))?;
    }
    root.present()?;
    Ok(())
}
