//! Self-contained HTML pages: the identification report (`idim identify --report DIR`) and
//! the IDIM-ILIC report (`idim ilic --report DIR`). Charts are inline SVG; a few lines of
//! script make tables sortable and mark the page as rendered (`data-ready`) and whether it
//! scrolls sideways (`data-overflow`), which the browser test checks.

use super::interactive::{self, chart, Chart};
use super::{panels_svg, thin, Panel};
use crate::base::format_sig;
use crate::error::Result;
use crate::identification::IdentifyRun;
use crate::ilic::IlicRun;
use plotters::style::{BLACK, BLUE, RED};
use std::fmt::Write as _;

/// `&`, `<`, `>`, `"` escaped.
pub fn escape(s: &str) -> String {
    crate::io::escape_markup(s)
}

const STYLE: &str = "body{font-family:sans-serif;margin:2em auto;max-width:1100px;color:#222}h1{font-size:1.6em}h2{margin-top:1.6em;border-bottom:1px solid #ccc}table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:.2em .6em;text-align:right}th{background:#f3f3f3;cursor:pointer}td.l,th.l{text-align:left}.warn{background:#fff4e0;border-left:4px solid #e69500;padding:.4em .8em;margin:.3em 0}.windows td{white-space:nowrap}.ok{color:#2a7a2a}.bad{color:#b00020}code{background:#f3f3f3;padding:0 .2em}";

const SCRIPT: &str = "document.querySelectorAll('table.sortable th').forEach(function(h,i){h.addEventListener('click',function(){var t=h.closest('table'),rows=Array.from(t.querySelectorAll('tr')).slice(1),asc=h.dataset.asc!=='1';h.dataset.asc=asc?'1':'0';rows.sort(function(a,b){var x=a.children[i].textContent,y=b.children[i].textContent,nx=parseFloat(x),ny=parseFloat(y);var c=(isNaN(nx)||isNaN(ny))?x.localeCompare(y):nx-ny;return asc?c:-c;});rows.forEach(function(r){t.appendChild(r);});});});document.body.dataset.overflow=document.documentElement.scrollWidth>window.innerWidth?'1':'0';document.body.dataset.ready='1';";

/// A page: its interactive figures' library inlined only when it has one
/// ([`super::interactive`]); the page's own script last, marking it ready.
fn page(title: &str, body: &str) -> String {
    let (css, js) = if body.contains("data-chart=") { (interactive::UPLOT_CSS, format!("<script>{}</script><script>{}</script>", interactive::UPLOT_JS, interactive::CHART_SCRIPT)) } else { ("", String::new()) };
    format!("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title><style>{STYLE}</style><style>{css}</style></head><body data-ready=\"0\">\n{body}\n{js}<script>{SCRIPT}</script></body></html>\n", escape(title))
}

/// A vertical bar chart of `values` (capped at `cap`) labelled by `names`, inline SVG, on a
/// log axis from the decade below the smallest value to `cap`, with the warning `bound` drawn.
fn bar_chart(names: &[String], values: &[Option<f64>], cap: f64, bound: f64, unit: &str) -> String {
    let (w, h, left, top, bottom) = (1000.0, 270.0, 56.0, 12.0, 70.0);
    let n = names.len().max(1) as f64;
    let bw = (w - left - 10.0) / n;
    let smallest = values.iter().flatten().filter(|v| **v > 0.0).fold(cap, |m, v| m.min(*v));
    let (lo_dec, hi_dec) = ((smallest.max(1e-6)).log10().floor().min(cap.log10() - 1.0), cap.log10());
    let mut s = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">");
    let y = |v: f64| top + (h - bottom - top) * (1.0 - (v.clamp(10f64.powf(lo_dec), cap).log10() - lo_dec) / (hi_dec - lo_dec));
    let mut d = lo_dec;
    while d <= hi_dec + 1e-9 {
        let yy = y(10f64.powf(d));
        let _ = write!(s, "<line x1=\"{left}\" y1=\"{yy:.1}\" x2=\"{w}\" y2=\"{yy:.1}\" stroke=\"#ddd\"/><text x=\"{}\" y=\"{:.1}\" font-size=\"10\" text-anchor=\"end\">{}{unit}</text>", left - 4.0, yy + 3.0, format_sig(10f64.powf(d), 3));
        d += 1.0;
    }
    let yb = y(bound);
    let _ = write!(s, "<line x1=\"{left}\" y1=\"{yb:.1}\" x2=\"{w}\" y2=\"{yb:.1}\" stroke=\"#b00020\" stroke-dasharray=\"5,4\"/><text x=\"{}\" y=\"{:.1}\" font-size=\"10\" fill=\"#b00020\" text-anchor=\"end\">warning above {}{unit}</text>", w - 4.0, yb - 3.0, format_sig(bound, 3));
    let _ = write!(s, "<text transform=\"translate(12,{:.1}) rotate(-90)\" font-size=\"10\" text-anchor=\"middle\">%σ (log scale)</text>", (h - bottom + top) / 2.0);
    for (i, (name, v)) in names.iter().zip(values).enumerate() {
        let x = left + i as f64 * bw;
        if let Some(v) = v {
            let color = if *v > bound { "#b00020" } else if *v > bound / 3.0 { "#e69500" } else { "#2a7a9a" };
            let _ = write!(s, "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"{color}\"><title>{}: {}{unit}</title></rect>", x + 1.0, y(*v), (bw - 2.0).max(1.0), (h - bottom) - y(*v), escape(name), format_sig(*v, 3));
        }
        let _ = write!(s, "<text transform=\"translate({:.1},{:.1}) rotate(-60)\" font-size=\"9\" text-anchor=\"end\">{}</text>", x + bw / 2.0 + 3.0, h - bottom + 8.0, escape(name));
    }
    s.push_str("</svg>");
    s
}

/// A heat map of `values[row][column]` (relative errors, shown as `log10 |v|` from 1e-6 to
/// 1 (1e-4 % to 100 %) on a blue-to-red scale; grey where not defined), rows labelled by `rows`, columns by
/// `columns`; each cell's value on hover.
fn heat_map(rows: &[String], columns: &[String], values: &[Vec<Option<f64>>]) -> String {
    let (left, top, w_max) = (90.0, 40.0, 1000.0);
    let cw = ((w_max - left - 110.0) / columns.len().max(1) as f64).clamp(4.0, 40.0);
    let rh = 13.0;
    let (w, h) = (left + cw * columns.len() as f64 + 110.0, top + rh * rows.len() as f64 + 10.0);
    let (lo, hi) = (-6.0, 0.0);
    let colour = |x: f64| {
        // Blue (small error) through yellow to red (100 % and more).
        let u = ((x - lo) / (hi - lo)).clamp(0.0, 1.0);
        let (r, g, b) = if u < 0.5 { let v = u / 0.5; (40.0 + 215.0 * v, 90.0 + 150.0 * v, 200.0 - 150.0 * v) } else { let v = (u - 0.5) / 0.5; (255.0, 240.0 - 200.0 * v, 50.0 - 20.0 * v) };
        format!("rgb({:.0},{:.0},{:.0})", r, g, b)
    };
    let mut s = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{h:.0}\" viewBox=\"0 0 {w:.0} {h:.0}\">");
    for (c, label) in columns.iter().enumerate() {
        if columns.len() <= 30 || c % (columns.len() / 20).max(1) == 0 {
            let _ = write!(s, "<text transform=\"translate({:.1},{:.1}) rotate(-45)\" font-size=\"9\">{}</text>", left + (c as f64 + 0.3) * cw, top - 4.0, escape(label));
        }
    }
    for (r, name) in rows.iter().enumerate() {
        let y = top + r as f64 * rh;
        let _ = write!(s, "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\" text-anchor=\"end\">{}</text>", left - 4.0, y + rh - 3.0, escape(name));
        for (c, v) in values[r].iter().enumerate() {
            let (fill, text) = match v {
                Some(v) if v.is_finite() => (colour(v.abs().max(1e-300).log10()), format!("{}: {} {}", escape(name), escape(&columns[c]), format_sig(100.0 * v, 3) + " %")),
                _ => ("#ccc".to_string(), format!("{}: {} not defined", escape(name), escape(&columns[c]))),
            };
            let _ = write!(s, "<rect x=\"{:.1}\" y=\"{y:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"{fill}\"><title>{text}</title></rect>", left + c as f64 * cw, cw - 0.5, rh - 0.5);
        }
    }
    // The colour scale.
    let x0 = left + cw * columns.len() as f64 + 20.0;
    for k in 0..=12 {
        let x = lo + (hi - lo) * k as f64 / 12.0;
        let y = top + (rows.len() as f64 * rh - 10.0) * (1.0 - k as f64 / 12.0);
        let _ = write!(s, "<rect x=\"{x0:.1}\" y=\"{y:.1}\" width=\"12\" height=\"{:.1}\" fill=\"{}\"/>", (rows.len() as f64 * rh - 10.0) / 12.0 + 0.5, colour(x));
        if k % 2 == 0 {
            let label = ["0.0001 %", "0.001 %", "0.01 %", "0.1 %", "1 %", "10 %", "100 % and more"][((x - lo).round() as usize).min(6)];
            let _ = write!(s, "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"9\">{label}</text>", x0 + 15.0, y + 4.0);
        }
    }
    s.push_str("</svg>");
    s
}

/// A histogram of `x` in `bins` bins, inline SVG.
fn histogram(x: &[f64], bins: usize) -> String {
    let (w, h) = (600.0, 220.0);
    let (lo, hi) = x.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
    let mut s = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">");
    if !(hi > lo) {
        s.push_str("<text x=\"10\" y=\"20\">no spread</text></svg>");
        return s;
    }
    let mut count = vec![0usize; bins];
    for v in x {
        count[(((v - lo) / (hi - lo) * bins as f64) as usize).min(bins - 1)] += 1;
    }
    let peak = *count.iter().max().unwrap_or(&1) as f64;
    let bw = (w - 20.0) / bins as f64;
    for (i, c) in count.iter().enumerate() {
        let bh = (h - 40.0) * *c as f64 / peak;
        let _ = write!(s, "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{bh:.1}\" fill=\"#2a7a9a\"><title>{}</title></rect>", 10.0 + i as f64 * bw, h - 30.0 - bh, bw - 1.0, c);
    }
    let _ = write!(s, "<text x=\"10\" y=\"{}\" font-size=\"11\">{}</text><text x=\"{}\" y=\"{}\" font-size=\"11\" text-anchor=\"end\">{}</text><text x=\"{}\" y=\"{}\" font-size=\"11\" text-anchor=\"middle\">0</text>", h - 12.0, format_sig(lo, 3), w - 10.0, h - 12.0, format_sig(hi, 3), 10.0 + (w - 20.0) * (-lo / (hi - lo)), h - 12.0);
    s.push_str("</svg>");
    s
}

fn table(head: &[&str], rows: &[Vec<String>], sortable: bool) -> String {
    let mut s = format!("<table{}><tr>", if sortable { " class=\"sortable\"" } else { "" });
    for (i, h) in head.iter().enumerate() {
        let _ = write!(s, "<th{}>{}</th>", if i == 0 { " class=\"l\"" } else { "" }, escape(h));
    }
    s.push_str("</tr>");
    for r in rows {
        s.push_str("<tr>");
        for (i, c) in r.iter().enumerate() {
            let _ = write!(s, "<td{}>{}</td>", if i == 0 || c.parse::<f64>().is_err() { " class=\"l\"" } else { "" }, escape(c));
        }
        s.push_str("</tr>");
    }
    s.push_str("</table>");
    s
}

/// The identification report of an IDIM-LS run.
pub fn identification_page(run: &IdentifyRun, title: &str) -> Result<String> {
    let (id, pm, s) = (&run.identification, &run.parameters, &run.identification.solution);
    let mut b = String::new();
    let _ = write!(b, "<h1>{}</h1><p>Model <code>{}</code> ({} joints), {} base parameters (rank {}), {} rows after decimation. Relative torque error <b>{:.3} %</b>, condition number {}.</p>",
        escape(title), escape(&run.model.name), run.model.dof(), pm.len(), s.rank, id.fit.rows, id.fit.relative_error_pct, format_sig(s.condition_number, 4));
    summary_tables(&mut b, run);
    settings_section(&mut b, id);
    if let Some(sel) = &id.selection {
        selection_section(&mut b, sel);
    }
    b.push_str("<h2>Warnings</h2>");
    if id.warnings.is_empty() {
        b.push_str("<p class=\"ok\">None.</p>");
    }
    for w in &id.warnings {
        let _ = write!(b, "<div class=\"warn\">{}</div>", escape(w));
    }
    parameters_section(&mut b, run);
    if let Some(c) = &id.consistent {
        consistent_section(&mut b, id, c);
    }
    b.push_str("<h2>Regrouping relations</h2><ul>");
    for e in &pm.rigid.expressions {
        let _ = write!(b, "<li><code>{}</code></li>", escape(e));
    }
    b.push_str("</ul>");
    torque_section(&mut b, run)?;
    let resid: Vec<f64> = s.residual.iter().zip(&id.observation.used).filter(|(_, u)| **u).map(|(e, _)| *e).collect();
    let _ = write!(b, "<h2>Residual</h2><p>Histogram of <code>Y - W chi</code> over the rows used (σ<sub>ρ</sub> = {}):</p>{}", format_sig(s.sigma_rho, 4), histogram(&resid, 40));
    if let Some(d) = &id.delay {
        delay_section(&mut b, d)?;
    }
    Ok(page(title, &b))
}

/// Per experiment: the settings used and why, the band, and each joint's spectrum figures.
fn settings_section(b: &mut String, id: &crate::identification::Identification) {
    b.push_str("<h2>Settings used, and why</h2>");
    for x in &id.observation.experiments {
        let rows: Vec<Vec<String>> = x.settled.choices.iter().map(|c| vec![c.key.clone(), c.value.clone(), if c.derived { "derived".into() } else { "config".into() }, c.reason.clone()]).collect();
        let jitter = x.jitter.map_or(String::new(), |j| {
            format!(
                "; resampled from time stamps with a median step of {} s (mean {} s, std {} s, worst gap {} s at row {}; {} gaps longer than 1.5 steps, {} samples missing, bridged by the cubic spline for positions and linearly for torques)",
                format_sig(j.median_step, 5),
                format_sig(j.mean_step, 5),
                format_sig(j.std_step, 3),
                format_sig(j.max_step, 5),
                j.max_row,
                j.gaps,
                j.missing_samples
            )
        });
        let _ = write!(b, "<p>{} (motion band {} Hz, noise-limited band {} Hz{jitter})</p>{}", escape(&x.name), format_sig(x.settled.excitation_hz, 4), format_sig(x.settled.noise_limited_hz, 4), table(&["setting", "value", "from", "why"], &rows, false));
        let spectra: Vec<Vec<String>> = x.settled.spectra.iter().enumerate().map(|(j, s)| vec![format!("{}", j + 1), format_sig(s.noise_rms, 3), format_sig(s.band_hz, 4), format_sig(s.noise_limited_hz, 4)]).collect();
        b.push_str(&table(&["joint", "noise floor (white rms)", "motion band [Hz]", "noise-limited band [Hz]"], &spectra, false));
    }
}

/// The selection's candidates, their scores, and which was kept and why.
fn selection_section(b: &mut String, sel: &crate::identification::select::Selection) {
    let _ = write!(b, "<h2>Settings chosen by validation</h2><p>Held back: {}. A candidate's score is the geometric mean, over the candidates' processings of the held-back rows, of its error there relative to the best candidate's (1: best whoever processes the data). Kept: {}.</p>", escape(&sel.held_out), escape(&sel.reason));
    let rows: Vec<Vec<String>> = sel
        .candidates
        .iter()
        .enumerate()
        .map(|(i, c)| vec![format!("{}{}", c.label(), if i == sel.chosen { " (kept)" } else { "" }), format_sig(c.lowpass_cutoff_hz[0], 5), c.decimate[0].to_string(), format!("{:.4}", c.score), c.held_out_pct.get(i).map_or("-".into(), |v| format!("{v:.4}"))])
        .collect();
    b.push_str(&table(&["candidate", "cut-off [Hz]", "decimate", "score", "own held-back error %"], &rows, false));
}

/// The base parameters (value, σ, %σ) and the bar chart of %σ against the warning bound.
fn parameters_section(b: &mut String, run: &IdentifyRun) {
    let (id, pm, s) = (&run.identification, &run.parameters, &run.identification.solution);
    // Which estimate the table holds: the solver's, the consistent one having its own section.
    let method = id.method_name();
    let which = if id.consistent.is_some() { format!("the {method} estimate, unconstrained; the physically consistent one, which the JSON's <code>parameters</code> holds, is in its section below") } else { format!("the {method} estimate") };
    let _ = write!(b, "<h2>Base parameters</h2><p>Values, σ and %σ of {which}.</p>");
    let rows: Vec<Vec<String>> = (0..pm.len())
        .map(|i| if s.excited[i] { vec![id.names[i].clone(), format_sig(s.values[i], 8), format_sig(s.std[i], 4), s.std_pct(i).map_or("-".into(), |p| format!("{p:.3}"))] } else { vec![id.names[i].clone(), "not excited".into(), "-".into(), "-".into()] })
        .collect();
    b.push_str(&table(&["parameter", "value", "σ", "%σ"], &rows, true));
    let pct: Vec<Option<f64>> = (0..pm.len()).map(|i| s.std_pct(i)).collect();
    let _ = write!(b, "<p>%σ of each parameter ([GJJ] eq. 10), log scale, capped at 100 %; the dashed line is the warning bound:</p>{}", bar_chart(&id.names, &pct, 100.0, id.std_pct_bound, "%"));
}

/// The torque delay used, and its scan when one ran.
fn delay_section(b: &mut String, d: &crate::identification::DelayScan) -> Result<()> {
    let _ = write!(b, "<h2>Torque delay</h2><p>{} s ({}).</p>", format_sig(d.delay_s, 5), if d.auto { "estimated: the least residual" } else { "set in the config" });
    if !d.scan.is_empty() {
        let x: Vec<f64> = d.scan.iter().map(|p| 1e3 * p.0).collect();
        let y: Vec<f64> = d.scan.iter().map(|p| p.1).collect();
        b.push_str(&panels_svg(&x, &[Panel { title: "relative error against the torque delay [ms]".into(), y_label: "error [%]".into(), series: vec![("relative error", &y[..], BLUE)] }], 900)?);
    }
    Ok(())
}

/// One period of a designed trajectory: each joint's position and velocity.
fn trajectory_section(b: &mut String, d: &crate::excite::Design, model: &crate::model::Model) -> Result<()> {
    use crate::trajectory::Trajectory;
    b.push_str("<h2>Trajectory</h2>");
    let n = d.series.dof();
    let samples = 1000;
    let t: Vec<f64> = (0..samples).map(|s| d.series.period() * s as f64 / samples as f64).collect();
    let mut q = vec![vec![0.0; samples]; n];
    let mut qd = vec![vec![0.0; samples]; n];
    let (mut a, mut v, mut acc) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for (s, ts) in t.iter().enumerate() {
        d.trajectory.eval(*ts, &mut a, &mut v, &mut acc);
        for j in 0..n {
            q[j][s] = a[j];
            qd[j][s] = v[j];
        }
    }
    let panels: Vec<Panel> = (0..n)
        .map(|j| Panel { title: format!("{}: position and velocity", model.joint(j).name), y_label: "rad, rad/s".into(), series: vec![("q", &q[j][..], BLUE), ("qd", &qd[j][..], RED)] })
        .collect();
    b.push_str(&panels_svg(&t, &panels, 1000)?);
    Ok(())
}

/// The physically consistent estimate beside the LS one, its bodies and what the prior set.
fn consistent_section(b: &mut String, id: &crate::identification::Identification, c: &crate::consistency::ConsistentSolution) {
    let _ = write!(
        b,
        "<h2>Physically consistent estimate</h2><p>Every body's pseudo-inertia positive definite, rotor inertias and friction non-negative. Relative error <b>{:.3} %</b> (least squares {:.3} %, best consistent fit {:.3} %); prior weight {}: {}.</p>",
        c.relative_error_pct,
        c.unconstrained_error_pct,
        c.best_consistent_error_pct,
        format_sig(c.prior_weight, 3),
        escape(&c.weight_reason)
    );
    let std = id.std();
    let rows: Vec<Vec<String>> = (0..id.names.len()).map(|i| vec![id.names[i].clone(), format_sig(id.solution.values[i], 8), format_sig(c.values[i], 8), format_sig(std[i], 4)]).collect();
    b.push_str(&table(&["parameter", "least squares", "consistent", "consistent σ (local covariance)"], &rows, true));
    let bodies: Vec<Vec<String>> = c
        .bodies
        .iter()
        .map(|x| vec![x.joint.to_string(), escape(&x.name), format_sig(x.mass, 5), format!("({}, {}, {})", format_sig(x.com[0], 4), format_sig(x.com[1], 4), format_sig(x.com[2], 4)), format_sig(x.margin, 3), format_sig(x.divergence, 3)])
        .collect();
    b.push_str(&table(&["body", "link", "mass [kg]", "centre of mass [m]", "margin", "divergence from prior"], &bodies, false));
    if !c.undetermined.is_empty() {
        let _ = write!(b, "<p>Set by the prior, not the data ({}): {}</p>", c.undetermined.len(), escape(&c.undetermined.join(", ")));
    }
    for a in &c.active_bounds {
        let _ = write!(b, "<div class=\"warn\">bound reached: {}</div>", escape(a));
    }
    for n in &c.notes {
        let _ = write!(b, "<p>{}</p>", escape(n));
    }
}

/// Errors per joint, per experiment, and the validation.
fn summary_tables(b: &mut String, run: &IdentifyRun) {
    let id = &run.identification;
    let joints: Vec<Vec<String>> = id.fit.per_joint.iter().map(|j| vec![format!("joint {}", j.joint), format!("{:.3}", j.relative_error_pct), format_sig(j.rms, 4)]).collect();
    b.push_str("<h2>Errors</h2>");
    b.push_str(&table(&["joint", "relative error [%]", "rms"], &joints, false));
    let mut exps: Vec<Vec<String>> = id.fit.per_experiment.iter().map(|e| vec![e.name.clone(), "estimation".into(), format!("{:.3}", e.relative_error_pct), e.rows.to_string()]).collect();
    if let Some(v) = &run.validation {
        exps.extend(v.per_experiment.iter().map(|e| vec![e.name.clone(), "validation".into(), format!("{:.3}", e.relative_error_pct), e.rows.to_string()]));
        exps.push(vec!["all validation".into(), "validation".into(), format!("{:.3}", v.relative_error_pct), v.rows.to_string()]);
    }
    b.push_str(&table(&["experiment", "role", "relative error [%]", "rows"], &exps, false));
}

/// Measured and predicted torque and the residual over time, per joint of each experiment.
fn torque_section(b: &mut String, run: &IdentifyRun) -> Result<()> {
    let id = &run.identification;
    let obs = &id.observation;
    let y: Vec<f64> = obs.y.iter().copied().collect();
    b.push_str("<h2>Measured and predicted torque</h2><p>Per joint: the measured torque <code>Y</code> and the prediction <code>W chi</code>, then the residual on its own axis. Drag across a figure to zoom in time, double-click to zoom out; the values under the cursor are in the legend. The static figures are below.</p>");
    let mut svg = String::new();
    for (e, x) in obs.experiments.iter().enumerate() {
        let mut series = Vec::new();
        for j in 0..run.model.dof() {
            let r = obs.rows_of(e, j);
            let res: Vec<f64> = y[r.clone()].iter().zip(&id.estimate[r.clone()]).map(|(a, b)| a - b).collect();
            let unit = super::force_unit(&run.model, j);
            let torque = Chart { title: format!("{}: joint {} torque", x.name, j + 1), x_label: "time [s]".into(), y_label: format!("torque [{unit}]"), log: false, x: &x.t, series: vec![("measured Y", &y[r.clone()], BLUE), ("predicted W chi", &id.estimate[r.clone()], RED)] };
            b.push_str(&chart(&format!("torque-{e}-{j}"), &torque));
            let residual = Chart { title: format!("{}: joint {} residual Y - W chi", x.name, j + 1), x_label: "time [s]".into(), y_label: format!("residual [{unit}]"), log: false, x: &x.t, series: vec![("residual", &res, BLACK)] };
            b.push_str(&chart(&format!("residual-{e}-{j}"), &residual));
            series.push((thin(&y[r.clone()], 1500), thin(&id.estimate[r.clone()], 1500), thin(&res, 1500)));
        }
        let t = thin(&x.t, 1500);
        let panels: Vec<Panel> = series.iter().enumerate().map(|(j, (m, p, r))| Panel { title: format!("{}: joint {}", x.name, j + 1), y_label: format!("torque [{}]", super::force_unit(&run.model, j)), series: vec![("measured Y", &m[..], BLUE), ("predicted W chi", &p[..], RED), ("residual", &r[..], BLACK)] }).collect();
        svg.push_str(&panels_svg(&t, &panels, 1000)?);
    }
    let _ = write!(b, "<details><summary>Static figures</summary>{svg}</details>");
    Ok(())
}

/// The IDIM-ILIC report: the windows' table, the parameters per window against the truth,
/// the tracking error.
/// `show`: the parameters the small multiples plot, by name (empty: the six furthest from the
/// truth); a name the run does not have is an error naming it and the names there are.
pub fn ilic_page(runs: &[&IlicRun], title: &str, show: &[String]) -> Result<String> {
    let mut b = format!("<h1>{}</h1>", escape(title));
    for r in runs {
        let _ = write!(b, "<h2>{:?} formulation</h2><p>{} windows, {:.2} s of computation.</p>", r.formulation, r.windows.len(), r.elapsed_s);
        b.push_str("<p>chi_hat after each window's update: value (%σ of the window's estimate), * where the window updated it; the parameters as rows, the windows as columns, in blocks of six windows.</p><div class=\"windows\">");
        for block in r.windows.chunks(6) {
            let mut head: Vec<String> = vec!["parameter".into()];
            head.extend(block.iter().map(|w| format!("k={} ({:.1} s)", w.k, w.t_end)));
            let mut rows: Vec<Vec<String>> = (0..r.names.len())
                .map(|i| std::iter::once(r.names[i].clone()).chain(block.iter().map(|w| format!("{} ({}){}", format_sig(w.chi[i], 5), w.std_pct[i].map_or("-".into(), |p| format_sig(p, 2)), if w.updated[i] { "*" } else { "" }))).collect())
                .collect();
            rows.push(std::iter::once("tracking ‖e‖/‖q−q̄‖".to_string()).chain(block.iter().map(|w| format_sig(w.tracking_error_rel, 3))).collect());
            rows.push(std::iter::once("torque error [%]".to_string()).chain(block.iter().map(|w| w.torque_error_rel.map_or("not solved".into(), |e| format_sig(100.0 * e, 3)))).collect());
            let head_ref: Vec<&str> = head.iter().map(|s| s.as_str()).collect();
            b.push_str(&table(&head_ref, &rows, true));
        }
        b.push_str("</div>");
        // Every parameter in one picture: the relative error of chi_hat per window against the
        // truth (against the final estimate where the truth is zero).
        let last = r.windows.last();
        let errors: Vec<Vec<Option<f64>>> = (0..r.names.len())
            .map(|i| {
                r.windows
                    .iter()
                    .map(|w| {
                        let reference = if w.truth[i] != 0.0 { w.truth[i] } else { last.map_or(0.0, |l| l.chi[i]) };
                        (reference != 0.0).then(|| (w.chi[i] - reference) / reference.abs())
                    })
                    .collect()
            })
            .collect();
        let labels: Vec<String> = r.windows.iter().map(|w| format!("k={}", w.k)).collect();
        let _ = write!(b, "<p>Convergence of every parameter: |chi_hat - truth| / |truth| after each window (log colour scale, 0.0001 % blue to 100 % red; against the final estimate where the truth is zero; grey: not defined). Hover a cell for its value.</p>{}", heat_map(&r.names, &labels, &errors));
        let t: Vec<f64> = r.windows.iter().map(|w| w.t_end).collect();
        let (shown, note) = shown_parameters(r, show)?;
        let _ = write!(b, "<p>Below: {note}; every parameter is in the tables and the heat map above.</p>");
        let rel: Vec<Vec<f64>> = shown.iter().map(|&i| r.windows.iter().map(|w| if w.truth[i] != 0.0 { parameter_error_pct(i, w) } else { f64::NAN }).collect()).collect();
        let panels: Vec<Panel> = rel.iter().zip(&shown).map(|(v, &i)| Panel { title: format!("{}: chi_hat - truth [% of truth]", r.names[i]), y_label: "%".into(), series: vec![("IDIM-ILIC", &v[..], RED)] }).collect();
        let f = format!("{:?}", r.formulation).to_lowercase();
        for (k, (v, &i)) in rel.iter().zip(&shown).enumerate() {
            let c = Chart { title: format!("{}: chi_hat - truth after each window", r.names[i]), x_label: "time [s]".into(), y_label: "error [% of truth]".into(), log: false, x: &t, series: vec![("IDIM-ILIC", &v[..], RED)] };
            b.push_str(&chart(&format!("ilic-{f}-param-{k}"), &c));
        }
        let track: Vec<f64> = r.windows.iter().map(|w| w.tracking_error_rel).collect();
        let c = Chart { title: "tracking error ||e|| / ||q - mean(q)|| per window (log scale)".into(), x_label: "time [s]".into(), y_label: "relative tracking error [-]".into(), log: true, x: &t, series: vec![("tracking", &track[..], BLACK)] };
        b.push_str(&chart(&format!("ilic-{f}-tracking"), &c));
        let log_track: Vec<f64> = track.iter().map(|e| e.max(1e-300).log10()).collect();
        let mut svg = panels_svg(&t, &panels, 1000)?;
        svg.push_str(&panels_svg(&t, &[Panel { title: "log10 tracking error ||e|| / ||q - mean(q)|| per window".into(), y_label: "log10".into(), series: vec![("tracking", &log_track[..], BLACK)] }], 1000)?);
        let _ = write!(b, "<details><summary>Static figures</summary>{svg}</details>");
    }
    Ok(page(title, &b))
}

/// Parameter `i`'s error after window `w`, in % of its true value (which must not be 0).
fn parameter_error_pct(i: usize, w: &crate::ilic::WindowReport) -> f64 {
    100.0 * (w.chi[i] - w.truth[i]) / w.truth[i].abs()
}

/// The parameters the small multiples show and the note saying which: those named (checked
/// against the run's), else the six furthest from the truth after the last window (of those
/// with a non-zero truth).
fn shown_parameters(r: &IlicRun, show: &[String]) -> Result<(Vec<usize>, String)> {
    if !show.is_empty() {
        let shown = show
            .iter()
            .map(|name| r.names.iter().position(|n| n == name).ok_or_else(|| crate::error::Error::setting("--show", format!("`{name}` is not a parameter of this run (its parameters: {})", r.names.join(", ")))))
            .collect::<Result<Vec<usize>>>()?;
        return Ok((shown, format!("the {} parameters named by --show, of {}", show.len(), r.names.len())));
    }
    let mut shown: Vec<usize> = (0..r.names.len()).filter(|&i| r.windows.last().is_some_and(|w| w.truth[i] != 0.0)).collect();
    if let Some(last) = r.windows.last() {
        shown.sort_by(|&a, &c| parameter_error_pct(c, last).abs().total_cmp(&parameter_error_pct(a, last).abs()));
    }
    shown.truncate(6);
    let note = format!("the {} of {} parameters furthest from the truth after the last window (relative error; --show names others)", shown.len(), r.names.len());
    Ok((shown, note))
}

/// The page of an exciting-trajectory design (`idim excite --report DIR`): the figures
/// against the random baseline, the predicted `%sigma` per base parameter, the limits' use
/// and the trajectory per joint.
pub fn excite_page(d: &crate::excite::Design, model: &crate::model::Model) -> Result<String> {
    let title = format!("Exciting trajectory for {}", model.name);
    let mut b = format!("<h1>{}</h1>", escape(&title));
    let _ = write!(
        b,
        "<p>{} harmonics per joint, period {} s, criterion <code>{}</code>; figures over {} Hz samples with <code>sign</code> friction, limits checked at {} Hz. {} criterion and {} gradient evaluations, {:.2} s.</p>",
        d.series.harmonics,
        d.series.period(),
        d.criterion.name(),
        d.rate,
        d.check_rate,
        d.evaluations,
        d.gradients,
        d.seconds
    );
    let rows = vec![
        vec!["condition number (column-scaled)".into(), format_sig(d.figures.cond, 4), format_sig(d.random_best.cond, 4)],
        vec!["ln det W'W".into(), format_sig(d.figures.logdet, 5), format_sig(d.random_best.logdet, 5)],
        vec!["median predicted %σ".into(), format_sig(d.figures.median_percent_sigma, 4), format_sig(d.random_best.median_percent_sigma, 4)],
    ];
    b.push_str(&table(&["figure", "designed", &format!("best of {} random series", d.random)], &rows, false));
    for w in &d.warnings {
        let _ = write!(b, "<div class=\"warn\">{}</div>", escape(w));
    }
    b.push_str("<h2>Predicted %σ per base parameter</h2>");
    b.push_str(&bar_chart(&d.names, &d.figures.percent_sigma, 100.0, 30.0, "%"));
    let rows: Vec<Vec<String>> = d
        .names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let f = |v: Option<f64>| v.map_or("value 0".into(), |p| format_sig(p, 3));
            vec![n.clone(), format_sig(d.base_values[i], 5), f(d.figures.percent_sigma[i]), f(d.random_best.percent_sigma[i])]
        })
        .collect();
    b.push_str(&table(&["base parameter", "model value", "%σ designed", "%σ random best"], &rows, true));
    b.push_str("<h2>Limits</h2>");
    let rows: Vec<Vec<String>> = d
        .limit_use
        .iter()
        .enumerate()
        .map(|(j, u)| {
            let mut r = vec![model.joint(j).name.clone()];
            r.extend(u.iter().map(|v| v.map_or("no limit".into(), |v| format!("{:.1}", 100.0 * v))));
            r
        })
        .collect();
    b.push_str(&table(&["joint", "position [%]", "velocity [%]", "acceleration [%]", "torque [%]"], &rows, false));
    trajectory_section(&mut b, d, model)?;
    Ok(page(&title, &b))
}
