//! The Monte-Carlo study's figure: each method's `e_beta` (per dataset, and of the mean
//! estimate) across the noise levels, on a log axis, the legend beside the plot.

use crate::error::{Error, Result};
use crate::study::LevelSummary;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

const COLORS: [RGBColor; 8] = [RGBColor(31, 119, 180), RGBColor(255, 127, 14), RGBColor(44, 160, 44), RGBColor(214, 39, 40), RGBColor(148, 103, 189), RGBColor(140, 86, 75), RGBColor(227, 119, 194), RGBColor(127, 127, 127)];

/// Draw the study's figure to a PNG or SVG file (by extension).
pub fn plot_study(path: &Path, levels: &[LevelSummary]) -> Result<()> {
    let size = (1100, 520);
    match path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).as_deref() {
        Some("svg") => draw(SVGBackend::new(path, size).into_drawing_area(), levels),
        Some("png") => draw(BitMapBackend::new(path, size).into_drawing_area(), levels),
        _ => Err(Error::setting("--plot", format!("{}: use a .png or .svg file name", path.display()))),
    }
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, levels: &[LevelSummary]) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: &dyn std::fmt::Display| Error::numerical(format!("plot: {e}"));
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (plot, legend) = root.split_horizontally(860);
    let values = levels.iter().flat_map(|l| l.methods.iter().flat_map(|m| [m.e_beta_pct, m.e_beta_of_mean_pct])).filter(|v| v.is_finite() && *v > 0.0);
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    let (lo, hi) = if lo.is_finite() { (lo / 2.0, hi * 2.0) } else { (1e-3, 1e2) };
    let labels: Vec<String> = levels.iter().map(|l| format!("{:e} deg, {} N m", l.position_noise_deg, l.torque_noise)).collect();
    let mut chart = ChartBuilder::on(&plot)
        .caption("parameter error e_beta per dataset (solid) and of the mean estimate (dashed)", ("sans-serif", 17))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.3f64..(levels.len() as f64 - 0.7).max(0.3), (lo..hi).log_scale())
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_labels(levels.len().max(1))
        .x_label_formatter(&|x| labels.get(x.round() as usize).filter(|_| (x - x.round()).abs() < 1e-6).cloned().unwrap_or_default())
        .x_desc("noise level (encoder noise, torque noise)")
        .y_desc("e_beta [%]")
        .draw()
        .map_err(|e| err(&e))?;
    let names: Vec<&str> = levels.first().map_or(Vec::new(), |l| l.methods.iter().map(|m| m.method.as_str()).collect());
    for (k, name) in names.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        let series = |f: &dyn Fn(&crate::study::MethodSummary) -> f64| -> Vec<(f64, f64)> {
            levels.iter().enumerate().filter_map(|(i, l)| l.methods.iter().find(|m| m.method == *name).map(|m| (i as f64, f(m)))).filter(|(_, v)| v.is_finite() && *v > 0.0).collect()
        };
        let per = series(&|m| m.e_beta_pct);
        chart.draw_series(LineSeries::new(per.clone(), color.stroke_width(2))).map_err(|e| err(&e))?;
        chart.draw_series(per.iter().map(|p| Circle::new(*p, 4, color.filled()))).map_err(|e| err(&e))?;
        let mean = series(&|m| m.e_beta_of_mean_pct);
        for w in mean.windows(2) {
            chart.draw_series(DashedLineSeries::new(w.iter().copied(), 6, 4, color.into())).map_err(|e| err(&e))?;
        }
        legend.draw(&PathElement::new(vec![(10, 40 + 26 * k as i32), (40, 40 + 26 * k as i32)], color.stroke_width(3))).map_err(|e| err(&e))?;
        legend.draw(&Text::new(name.to_string(), (48, 32 + 26 * k as i32), ("sans-serif", 16))).map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
