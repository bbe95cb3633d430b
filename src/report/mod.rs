//! Reports: plots of identification and IDIM-ILIC results (PNG or SVG by the file
//! extension, drawn with plotters), and self-contained HTML pages (inline SVG, no network,
//! no external script) an engineer reads instead of the terminal.

pub mod folded;
pub mod html;
mod interactive;
mod study;

pub use study::plot_study;

use crate::error::{Error, Result};
use crate::identification::Identification;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One panel: named series over a common time axis.
pub struct Panel<'a> {
    pub title: String,
    pub y_label: String,
    pub series: Vec<(&'a str, &'a [f64], RGBColor)>,
}

fn draw_panels<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, t: &[f64], panels: &[Panel]) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: &dyn std::fmt::Display| Error::numerical(format!("plot: {e}"));
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let areas = root.split_evenly((panels.len(), 1));
    for (area, panel) in areas.iter().zip(panels) {
        // The legend in a strip beside the plot, never over the data.
        let (plot, legend) = area.split_horizontally(area.dim_in_pixel().0.saturating_sub(LEGEND_WIDTH));
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (_, s, _) in &panel.series {
            for v in s.iter().filter(|v| v.is_finite()) {
                lo = lo.min(*v);
                hi = hi.max(*v);
            }
        }
        if !(lo.is_finite() && hi.is_finite()) {
            lo = -1.0;
            hi = 1.0;
        }
        let pad = ((hi - lo) * 0.05).max(1e-12);
        let (t0, t1) = (t.first().copied().unwrap_or(0.0), t.last().copied().unwrap_or(1.0));
        let mut chart = ChartBuilder::on(&plot)
            .caption(&panel.title, ("sans-serif", 18))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1.max(t0 + 1e-9), (lo - pad)..(hi + pad))
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(panel.y_label.as_str())
            .draw()
            .map_err(|e| err(&e))?;
        for (_, s, color) in &panel.series {
            // Gaps where the series is not finite (a value not defined there): drawn as gaps.
            let points: Vec<(f64, f64)> = t.iter().copied().zip(s.iter().copied()).collect();
            for run in points.split(|p| !p.1.is_finite()).filter(|r| !r.is_empty()) {
                chart.draw_series(LineSeries::new(run.iter().copied(), *color)).map_err(|e| err(&e))?;
            }
        }
        draw_legend(&legend, panel).map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// At most `max` evenly spaced samples of `x` (for plots of long logs).
pub(crate) fn thin(x: &[f64], max: usize) -> Vec<f64> {
    let step = x.len().div_ceil(max).max(1);
    x.iter().step_by(step).copied().collect()
}

/// A joint's unit of force: N m, or N for a prismatic joint.
pub(crate) fn force_unit(model: &crate::model::Model, j: usize) -> &'static str {
    if model.joint(j).kind == crate::model::JointType::Prismatic { "N" } else { "N m" }
}

/// The width [px] of the strip beside each panel that holds its legend.
const LEGEND_WIDTH: u32 = 170;

/// A panel's legend: a stroke of each series' colour and its name, top down.
fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, panel: &Panel) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    for (k, (name, _, color)) in panel.series.iter().enumerate() {
        let y = 40 + 22 * k as i32;
        area.draw(&PathElement::new(vec![(6, y), (30, y)], color.stroke_width(2)))?;
        area.draw(&Text::new(name.to_string(), (36, y - 7), ("sans-serif", 14)))?;
    }
    Ok(())
}

/// Stacked panels as an SVG document in a string (for inline use in a page).
pub fn panels_svg(t: &[f64], panels: &[Panel], width: u32) -> Result<String> {
    let height = 220 * panels.len().max(1) as u32;
    let mut out = String::new();
    draw_panels(SVGBackend::with_string(&mut out, (width, height)).into_drawing_area(), t, panels)?;
    Ok(out)
}

/// Draw stacked panels to a PNG or SVG file (chosen by extension).
pub fn plot_panels(path: &Path, t: &[f64], panels: &[Panel], width: u32) -> Result<()> {
    let height = 260 * panels.len().max(1) as u32;
    match path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).as_deref() {
        Some("svg") => draw_panels(SVGBackend::new(path, (width, height)).into_drawing_area(), t, panels),
        Some("png") => draw_panels(BitMapBackend::new(path, (width, height)).into_drawing_area(), t, panels),
        _ => Err(Error::setting("--plot", format!("{}: use a .png or .svg file name", path.display()))),
    }
}

/// A closed loop's tracking, per joint: the reference and measured position (for the first
/// `positions` joints), then the tracking error `q_r - q` on its own axis, in the joint's unit.
pub fn plot_tracking(path: &Path, log: &crate::simulation::SimLog, plant: &crate::model::Model, positions: usize) -> Result<()> {
    let unit = |j: usize| if plant.joint(j).kind == crate::model::JointType::Prismatic { "m" } else { "rad" };
    let errors: Vec<Vec<f64>> = (0..log.dof()).map(|j| log.qr[j].iter().zip(&log.q[j]).map(|(a, b)| a - b).collect()).collect();
    let mut panels = Vec::new();
    for (j, e) in errors.iter().enumerate() {
        if j < positions {
            panels.push(Panel { title: format!("joint {}: reference q_r (red) and measured q (blue) [{}]", j + 1, unit(j)), y_label: format!("q [{}]", unit(j)), series: vec![("reference", &log.qr[j][..], RED), ("measured", &log.q[j][..], BLUE)] });
        }
        panels.push(Panel { title: format!("joint {}: tracking error q_r - q [{}]", j + 1, unit(j)), y_label: format!("e [{}]", unit(j)), series: vec![("q_r - q", &e[..], BLACK)] });
    }
    plot_panels(path, &log.t, &panels, 1000)
}

/// Measured and estimated torque and their difference, one panel per joint (of the first
/// experiment), in each joint's unit of force (N m, or N for a prismatic joint).
pub fn plot_identification(path: &Path, id: &Identification, model: &crate::model::Model) -> Result<()> {
    let n = model.dof();
    let obs = &id.observation;
    let y: Vec<f64> = obs.y.iter().copied().collect();
    let err: Vec<f64> = y.iter().zip(&id.estimate).map(|(a, b)| a - b).collect();
    let panels: Vec<Panel> = (0..n)
        .map(|j| {
            let r = obs.rows_of(0, j);
            Panel {
                title: format!("joint {}: measured and estimated torque ({})", j + 1, id.method_name()),
                y_label: format!("torque [{}]", force_unit(model, j)),
                series: vec![("measured Y", &y[r.clone()], BLUE), ("estimated W chi", &id.estimate[r.clone()], RED), ("error", &err[r], BLACK)],
            }
        })
        .collect();
    plot_panels(path, &obs.experiments[0].t, &panels, 1000)
}
