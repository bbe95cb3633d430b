//! `idim model show`: the model, its standard parameters and its base parameters.

use idim::base::{format_sig, BaseOptions, BaseParameters};
use idim::error::Result;
use idim::model::{JointType, N_STD, STD_NAMES};
use serde_json::json;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct ShowArgs {
    /// Model file (TOML), or a built-in example name (tx40, planar2, emps). Default: tx40.
    pub model: Option<PathBuf>,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: ShowArgs) -> Result<()> {
    let model = super::model_arg(args.model.as_deref(), "tx40")?;
    let base = BaseParameters::compute(&model, &BaseOptions::default())?;
    let chi = model.standard_parameters();
    let values = base.base_values(&chi);
    if args.json {
        let joints: Vec<_> = model
            .joints()
            .iter()
            .map(|j| {
                let mdh = j.mdh.map(|m| json!({"alpha": m.alpha, "d": m.d, "theta": m.theta, "r": m.r}));
                json!({"name": j.name, "type": j.kind, "parent": j.parent.map_or(0, |p| p + 1), "mdh": mdh})
            })
            .collect();
        let standard: Vec<_> = model
            .standard_names()
            .into_iter()
            .zip(&chi)
            .map(|(n, v)| json!({"name": n, "value": v}))
            .collect();
        let b: Vec<_> = (0..base.rank())
            .map(|i| json!({"name": base.names[i], "expression": base.expressions[i], "value": values[i]}))
            .collect();
        let unid: Vec<String> = base.unidentifiable.iter().map(|&c| idim::model::params::std_column_name(c)).collect();
        return super::write_json(
            None,
            &json!({
                "name": model.name, "joints": model.dof(), "rank": base.rank(),
                "n_std": model.n_std(), "gravity": [model.gravity.x, model.gravity.y, model.gravity.z],
                "joint_list": joints, "standard": standard, "base": b, "unidentifiable": unid,
            }),
        );
    }
    let g = model.gravity;
    println!("Model `{}`: {} joints, gravity ({}, {}, {}) in frame 0", model.name, model.dof(), g.x, g.y, g.z);
    println!();
    println!("{:>3}  {:<12} {:<10} {:>6} {:>10} {:>10} {:>10} {:>10}", "j", "name", "type", "a(j)", "alpha", "d", "theta", "r");
    for (j, joint) in model.joints().iter().enumerate() {
        let kind = match joint.kind {
            JointType::Revolute => "revolute",
            JointType::Prismatic => "prismatic",
        };
        let m = joint.mdh.unwrap_or(idim::model::Mdh { alpha: f64::NAN, d: f64::NAN, theta: f64::NAN, r: f64::NAN });
        println!(
            "{:>3}  {:<12} {:<10} {:>6} {:>10.5} {:>10.5} {:>10.5} {:>10.5}",
            j + 1,
            joint.name,
            kind,
            joint.parent.map_or(0, |p| p + 1),
            m.alpha,
            m.d,
            m.theta,
            m.r
        );
    }
    println!();
    println!("Standard parameters (non-zero), SI units at the origin of frame j:");
    for (j, joint) in model.joints().iter().enumerate() {
        let items: Vec<String> = (0..N_STD)
            .filter(|&k| joint.params.0[k] != 0.0)
            .map(|k| format!("{}={}", STD_NAMES[k], format_sig(joint.params.0[k], 6)))
            .collect();
        println!("  j{}: {}", j + 1, if items.is_empty() { "(none)".into() } else { items.join("  ") });
    }
    println!();
    println!(
        "Base parameters: rank b = {} of {} standard parameters ({} not identifiable at all)",
        base.rank(),
        model.n_std(),
        base.unidentifiable.len()
    );
    let w = base.names.iter().map(|n| n.len()).max().unwrap_or(4).max(4);
    println!("  {:<w$} {:>14}  regrouping", "name", "value");
    for i in 0..base.rank() {
        println!("  {:<w$} {:>14}  {}", base.names[i], format_sig(values[i], 8), base.expressions[i]);
    }
    Ok(())
}
