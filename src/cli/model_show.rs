//! `idim model show`: the model, its standard parameters, the physical consistency of each
//! body, and its base parameters.

use super::say;
use idim::base::{format_sig, BaseOptions, BaseParameters};
use idim::error::Result;
use idim::model::{JointType, Model, N_STD, STD_NAMES};
use idim::spatial::BodyInertia;
use serde_json::json;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct ShowArgs {
    /// Model file (TOML or URDF), or a built-in example name (tx40, planar2, emps). Default: tx40.
    pub model: Option<PathBuf>,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}

/// Each body's pseudo-inertia smallest eigenvalue (`>= 0`: realisable by a mass density).
fn consistency(model: &Model) -> Vec<f64> {
    model.joints().iter().map(|j| BodyInertia::from_khalil(&j.params.0[..10]).consistency_margin()).collect()
}

pub fn run(args: ShowArgs) -> Result<()> {
    let model = super::model_arg(args.model.as_deref(), "tx40")?;
    let base = BaseParameters::compute(&model, &BaseOptions::default())?;
    let chi = model.standard_parameters();
    let values = base.base_values(&chi);
    let margins = consistency(&model);
    if args.json {
        let joints: Vec<_> = model
            .joints()
            .iter()
            .zip(&margins)
            .map(|(j, m)| {
                let mdh = j.mdh.map(|m| json!({"alpha": m.alpha, "d": m.d, "theta": m.theta, "r": m.r}));
                json!({"name": j.name, "type": j.kind, "parent": j.parent.map_or(0, |p| p + 1), "mdh": mdh,
                       "link": j.urdf.as_ref().map(|u| u.link.clone()), "merged_links": j.urdf.as_ref().map(|u| u.merged_links.clone()),
                       "physically_consistent": *m >= 0.0, "pseudo_inertia_min_eigenvalue": m})
            })
            .collect();
        let standard: Vec<_> = model.standard_names().into_iter().zip(&chi).map(|(n, v)| json!({"name": n, "value": v})).collect();
        let terms = base.terms();
        let b: Vec<_> = (0..base.rank())
            .map(|i| json!({"name": base.names[i], "expression": base.expressions[i], "value": values[i], "terms": terms[i].iter().map(|(c, k)| json!({"coefficient": c, "name": model.standard_name(*k)})).collect::<Vec<_>>()}))
            .collect();
        let unid: Vec<String> = base.unidentifiable.iter().map(|&c| model.standard_name(c)).collect();
        return super::write_json(
            None,
            &json!({
                "name": model.name, "joints": model.dof(), "rank": base.rank(),
                "n_std": model.n_std(), "gravity": [model.gravity.x, model.gravity.y, model.gravity.z],
                "joint_list": joints, "standard": standard, "base": b, "unidentifiable": unid,
            }),
        );
    }
    print_joints(&model, &margins);
    say!();
    say!("Standard parameters (non-zero), SI units at the origin of frame j:");
    for (j, joint) in model.joints().iter().enumerate() {
        let items: Vec<String> = (0..N_STD).filter(|&k| joint.params.0[k] != 0.0).map(|k| format!("{}={}", STD_NAMES[k], format_sig(joint.params.0[k], 6))).collect();
        say!("  j{}: {}", j + 1, if items.is_empty() { "(none)".into() } else { items.join("  ") });
    }
    for (k, name) in (N_STD * model.dof()..model.n_std()).map(|c| (c, model.standard_name(c))) {
        say!("  {name} = {}", format_sig(chi[k], 6));
    }
    say!();
    say!("Base parameters: rank b = {} of {} standard parameters ({} not identifiable at all)", base.rank(), model.n_std(), base.unidentifiable.len());
    let w = base.names.iter().map(|n| n.len()).max().unwrap_or(4).max(4);
    say!("  {:<w$} {:>14}  regrouping", "name", "value");
    for i in 0..base.rank() {
        say!("  {:<w$} {:>14}  {}", base.names[i], format_sig(values[i], 8), base.expressions[i]);
    }
    Ok(())
}

/// The joint table: name, type, antecedent, MDH values (or the URDF link), and whether the
/// body is physically consistent.
fn print_joints(model: &Model, margins: &[f64]) {
    let g = model.gravity;
    say!("Model `{}`: {} joints, gravity ({}, {}, {}) in frame 0", model.name, model.dof(), g.x, g.y, g.z);
    say!();
    say!("{:>3}  {:<12} {:<9} {:>4} {:>9} {:>9} {:>9} {:>9}  {:>10} body", "j", "name", "type", "a(j)", "alpha", "d", "theta", "r", "min eig");
    let mut links = Vec::new();
    for (j, joint) in model.joints().iter().enumerate() {
        let kind = match joint.kind {
            JointType::Revolute => "revolute",
            JointType::Prismatic => "prismatic",
        };
        let mdh: Vec<String> = match joint.mdh {
            Some(m) => [m.alpha, m.d, m.theta, m.r].iter().map(|v| format!("{v:.5}")).collect(),
            None => vec!["-".into(); 4],
        };
        if let Some(u) = joint.urdf.as_ref() {
            links.push(format!("j{} {}{}", j + 1, u.link, if u.merged_links.is_empty() { String::new() } else { format!(" (+{})", u.merged_links.join(", ")) }));
        }
        let body = if margins[j] >= 0.0 { "consistent" } else { "NOT consistent" };
        say!(
            "{:>3}  {:<12} {:<9} {:>4} {:>9} {:>9} {:>9} {:>9}  {:>10} {body}",
            j + 1,
            joint.name,
            kind,
            joint.parent.map_or(0, |p| p + 1),
            mdh[0],
            mdh[1],
            mdh[2],
            mdh[3],
            format_sig(margins[j], 3)
        );
    }
    if !links.is_empty() {
        say!("  URDF links: {}", links.join(", "));
    }
    say!("  min eig: the smallest eigenvalue of the body's pseudo-inertia [[tr(J)/2 I - J, MS], [MS', M]]; >= 0 when some mass distribution has these inertial parameters");
}
