//! What a design hands on: a trajectory file that scenarios read (`[trajectory] kind =
//! "file"`, or the `kind = "series"` table pasted in), a CSV a real controller replays, and
//! the JSON figures.

use super::Design;
use crate::io::Table;
use crate::trajectory::Trajectory;
use serde_json::json;

/// The `[trajectory]` table of a scenario (`kind = "series"`), with the design's figures as
/// comments.
pub fn to_toml(d: &Design, model_name: &str) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "# Exciting trajectory for `{model_name}` designed by `idim excite` (criterion {}):\n\
         # cond {:.4} (best of {} random series {:.4}), ln det W'W {:.4}, median predicted %sigma {:.4}.\n\
         # q_j(t) = q0_j + sum_k a_jk sin(k wf t) / (k wf) + b_jk (1 - cos(k wf t)) / (k wf), wf = 2 pi / period:\n\
         # at rest at q0 at t = 0 and at every period. Use it as a scenario's trajectory with\n\
         # [trajectory] kind = \"file\", file = \"<this file>\", or paste the table below.\n",
        d.criterion.name(),
        d.figures.cond,
        d.random,
        d.random_best.cond,
        d.figures.logdet,
        d.figures.median_percent_sigma
    ));
    s.push_str(&series_toml(&d.series, &d.x));
    s
}

/// The `[trajectory]` table (`kind = "series"`) of free coefficients `x` of `series`.
pub fn series_toml(series: &super::RestSeries, x: &[f64]) -> String {
    let mut s = String::from("[trajectory]\nkind = \"series\"\n");
    s.push_str(&format!("period = {:?}\n", series.period()));
    let row = |v: &[f64]| format!("[{}]", v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", "));
    s.push_str(&format!("q0 = {}\n", row(&series.q0)));
    let (a, b) = series.all_coefficients(x);
    let (a, b): (Vec<String>, Vec<String>) = (a.iter().map(|r| row(r)).collect(), b.iter().map(|r| row(r)).collect());
    s.push_str(&format!("a = [\n    {},\n]\n", a.join(",\n    ")));
    s.push_str(&format!("b = [\n    {},\n]\n", b.join(",\n    ")));
    s
}

/// `t, q1..qn, qd1..qdn, qdd1..qddn` over one period at `rate` (the last sample one step
/// before the period, so that a controller can loop it).
pub fn to_table(d: &Design, rate: f64, source: &str) -> Table {
    let n = d.series.dof();
    let samples = (d.series.period() * rate).round() as usize;
    let mut cols = vec![Vec::with_capacity(samples); 1 + 3 * n];
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for s in 0..samples {
        let t = s as f64 / rate;
        d.trajectory.eval(t, &mut q, &mut qd, &mut qdd);
        cols[0].push(t);
        for j in 0..n {
            cols[1 + j].push(q[j]);
            cols[1 + n + j].push(qd[j]);
            cols[1 + 2 * n + j].push(qdd[j]);
        }
    }
    let mut table = Table::new(source);
    let mut names = vec!["t".to_string()];
    for p in ["q", "qd", "qdd"] {
        names.extend((1..=n).map(|j| format!("{p}{j}")));
    }
    for (name, c) in names.into_iter().zip(cols) {
        table.push(name, c);
    }
    table
}

fn finite(x: f64) -> serde_json::Value {
    if x.is_finite() {
        json!(x)
    } else {
        serde_json::Value::Null
    }
}

/// The figures: `criterion`, `cond`, `random_best_cond`, `evaluations`, `seconds` and more.
pub fn to_json(d: &Design) -> serde_json::Value {
    let (a, b) = d.series.all_coefficients(&d.x);
    let per_eval = if d.evaluations > 0 { d.seconds / (d.evaluations + d.gradients) as f64 } else { f64::NAN };
    json!({
        "criterion": d.criterion.name(),
        "cond": finite(d.figures.cond),
        "cond_unscaled": finite(d.figures.cond_unscaled),
        "logdet": finite(d.figures.logdet),
        "birdy": finite(d.figures.birdy),
        "random_best_birdy": finite(d.random_best.birdy),
        "median_percent_sigma": finite(d.figures.median_percent_sigma),
        "random_best_cond": finite(d.random_best.cond),
        "random_best_logdet": finite(d.random_best.logdet),
        "random_best_median_percent_sigma": finite(d.random_best.median_percent_sigma),
        "random_median_cond": finite(d.random_median_cond),
        "random_series": d.random,
        "cond_at_check_rate": finite(d.cond_dense),
        "random_best_cond_at_check_rate": finite(d.random_best_cond_dense),
        "evaluations": d.evaluations,
        "gradient_evaluations": d.gradients,
        // Wall-clock figures, the only fields that change between two runs of one seed.
        "timing": {
            "seconds": d.seconds,
            "seconds_per_evaluation_upper_bound": finite(per_eval),
            "start_seconds": d.starts.iter().map(|s| s.seconds).collect::<Vec<_>>(),
            "refine_seconds": d.refine.as_ref().map(|s| s.seconds),
        },
        "rate": d.rate,
        "check_rate": d.check_rate,
        "period": d.series.period(),
        "harmonics": d.series.harmonics,
        "q0": d.series.q0,
        "a": a,
        "b": b,
        "range_fraction": d.range_fraction,
        "limit_use": d.limit_use.iter().map(|u| json!({"position": u[0], "velocity": u[1], "acceleration": u[2], "torque": u[3]})).collect::<Vec<_>>(),
        "lowest_origin": d.lowest_origin,
        "starts": d.starts,
        "refine": d.refine,
        "converged": d.starts.iter().all(|s| s.converged),
        "stopped_by_time_limit": d.stopped_by_time_limit,
        "cond_ratio_to_random_best": finite(d.figures.cond / d.random_best.cond),
        "warnings": d.warnings,
        "base": d.names.iter().enumerate().map(|(i, name)| json!({
            "name": name,
            "value": d.base_values[i],
            "percent_sigma": d.figures.percent_sigma[i].map(finite),
            "random_best_percent_sigma": d.random_best.percent_sigma[i].map(finite),
        })).collect::<Vec<_>>(),
    })
}
