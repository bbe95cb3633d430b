//! Interactive figures in the HTML pages: drag to zoom the time axis, double-click to reset,
//! hover for the values (shown in the legend below the plot, outside the data). Drawn by uPlot
//! (MIT, 51 KB; vendored unchanged in `assets/uplot`, see its README), compiled into the binary
//! and inlined into each page that has a figure, so that the page works offline. Plotting a
//! time series on a canvas with zoom and a cursor is what uPlot is made for; the static SVG
//! panels ([`super::panels_svg`]) stay for the command line's PNGs and for print.

use plotters::style::RGBColor;
use std::fmt::Write;

/// uPlot's script and style sheet.
pub(super) const UPLOT_JS: &str = include_str!("assets/uplot/uPlot.iife.min.js");
pub(super) const UPLOT_CSS: &str = include_str!("assets/uplot/uPlot.min.css");

/// Builds every `[data-chart]` element from its JSON (the `<script type="application/json">`
/// whose id it names), its width the page's; then counts the charts drawn into
/// `body[data-charts]` (the browser test compares it with the page's figures).
pub(super) const CHART_SCRIPT: &str = "document.querySelectorAll('[data-chart]').forEach(function(el){var d=JSON.parse(document.getElementById(el.dataset.chart).textContent);var w=Math.max(300,Math.min(el.clientWidth||1000,1300));var o={title:d.title,width:w,height:d.height,scales:{x:{time:false},y:{distr:d.log?3:1}},axes:[{label:d.x_label},{label:d.y_label,size:72}],series:[{label:d.x_label}].concat(d.series.map(function(s){return {label:s.label,stroke:s.color,width:1.2,points:{show:false}};})),cursor:{drag:{x:true,y:false}},legend:{show:true}};new uPlot(o,[d.x].concat(d.series.map(function(s){return s.values;})),el);});document.body.dataset.charts=String(document.querySelectorAll('.uplot').length);";

/// One interactive figure: curves over a common abscissa.
pub(super) struct Chart<'a> {
    pub title: String,
    /// With its unit, e.g. `time [s]`.
    pub x_label: String,
    /// With its unit, e.g. `torque [N m]`.
    pub y_label: String,
    /// A logarithmic ordinate (the values must be positive; others are left out).
    pub log: bool,
    pub x: &'a [f64],
    /// Label, values (as many as `x`), colour.
    pub series: Vec<(&'a str, &'a [f64], RGBColor)>,
}

/// At most this many points per curve are written into a page (every k-th sample).
const MAX_POINTS: usize = 2000;

/// A number for the figure's data: 7 significant digits (a plot's resolution; the results
/// themselves are in the JSON at full precision), `null` where it cannot be drawn.
fn number(v: f64, log: bool) -> String {
    if !v.is_finite() || (log && v <= 0.0) {
        "null".into()
    } else {
        format!("{v:.6e}")
    }
}

/// A curve's values, at most [`MAX_POINTS`] of them ([`super::thin`]: the same samples for
/// every curve of as many values).
fn array(v: &[f64], log: bool) -> String {
    let items: Vec<String> = super::thin(v, MAX_POINTS).iter().map(|x| number(*x, log)).collect();
    format!("[{}]", items.join(","))
}

/// The figure's element and its data, `id` unique within the page.
pub(super) fn chart(id: &str, c: &Chart) -> String {
    let mut series = Vec::new();
    for (label, values, color) in &c.series {
        let color = format!("#{:02x}{:02x}{:02x}", color.0, color.1, color.2);
        series.push(format!("{{\"label\":{},\"color\":\"{color}\",\"values\":{}}}", json_string(label), array(values, c.log)));
    }
    let mut s = String::new();
    let _ = write!(
        s,
        "<div class=\"chart\" data-chart=\"{id}\"></div><script type=\"application/json\" id=\"{id}\">{{\"title\":{},\"x_label\":{},\"y_label\":{},\"log\":{},\"height\":240,\"x\":{},\"series\":[{}]}}</script>",
        json_string(&c.title),
        json_string(&c.x_label),
        json_string(&c.y_label),
        c.log,
        array(c.x, false),
        series.join(",")
    );
    s
}

/// A JSON string that is also safe inside a `<script>` element.
fn json_string(s: &str) -> String {
    serde_json::to_string(s).expect("a string").replace("</", "<\\/")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chart_holds_its_data_as_json_thinned_and_with_gaps_for_what_cannot_be_drawn() {
        let x: Vec<f64> = (0..5000).map(|k| k as f64 * 1e-3).collect();
        let y: Vec<f64> = x.iter().map(|t| if *t < 1e-3 { -1.0 } else { *t }).collect();
        let html = chart("c1", &Chart { title: "a </script> title".into(), x_label: "time [s]".into(), y_label: "error [%]".into(), log: true, x: &x, series: vec![("e", &y, RGBColor(0, 0, 0))] });
        let json = html.split("id=\"c1\">").nth(1).unwrap().trim_end_matches("</script>");
        assert!(!json.contains("</script"), "{json}");
        let v: serde_json::Value = serde_json::from_str(json).unwrap();
        let xs = v["x"].as_array().unwrap();
        assert!(xs.len() <= MAX_POINTS && xs.len() >= MAX_POINTS / 2, "{}", xs.len());
        let ys = v["series"][0]["values"].as_array().unwrap();
        assert_eq!(ys.len(), xs.len());
        // The negative first value has no place on a log axis: a gap, not a wrong point.
        assert!(ys[0].is_null() && ys[1].as_f64().unwrap() > 0.0);
        assert_eq!(v["title"], "a </script> title");
        assert_eq!(v["y_label"], "error [%]");
    }
}
