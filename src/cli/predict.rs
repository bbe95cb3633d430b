//! `idim predict`: torques of a model along a logged trajectory.

use idim::dynamics::{rnea, Coulomb, Data};
use idim::error::Result;
use idim::io::{JointTrajectory, Table};
use serde_json::json;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct PredictArgs {
    /// Model file (TOML or URDF) or built-in example name (tx40, planar2, emps, emps-paper).
    pub model: PathBuf,
    /// Trajectory CSV with columns t, q1..qn, qd1..qdn, qdd1..qddn (and optionally tau1..taun).
    pub trajectory: PathBuf,
    /// Write t and the predicted torques tau_pred1..n to this CSV.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Coulomb friction form: sign, or smooth (2/pi) atan(alpha qd).
    #[arg(long, default_value = "sign")]
    pub coulomb: String,
    /// alpha of the smooth Coulomb form.
    #[arg(long, default_value_t = 1000.0)]
    pub alpha: f64,
}

pub(crate) fn coulomb_arg(kind: &str, alpha: f64) -> Result<Coulomb> {
    match kind {
        "sign" => Ok(Coulomb::Sign),
        "smooth" if alpha.is_finite() && alpha > 0.0 => Ok(Coulomb::Smooth { alpha }),
        "smooth" => Err(idim::Error::setting("alpha", "must be positive and finite")),
        other => Err(idim::Error::setting("coulomb", format!("`{other}`: expected `sign` or `smooth`"))),
    }
}

pub fn run(args: PredictArgs) -> Result<()> {
    let model = super::model_arg(Some(&args.model), "tx40")?;
    let coulomb = coulomb_arg(&args.coulomb, args.alpha)?;
    let table = Table::read_csv(&args.trajectory)?;
    let traj = JointTrajectory::from_table(&table, model.dof())?;
    let n = model.dof();
    let mut data = Data::new(&model);
    let (mut q, mut qd, mut qdd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut pred = vec![Vec::with_capacity(traj.len()); n];
    for k in 0..traj.len() {
        traj.state(k, &mut q, &mut qd, &mut qdd);
        rnea(&model, &mut data, &q, &qd, &qdd, coulomb, &mut tau);
        if let Some(j) = tau.iter().position(|v| !v.is_finite()) {
            // Finite inputs whose torque overflows (qd = 1e200): refused with the row, not
            // printed as inf.
            return Err(idim::Error::data(args.trajectory.display().to_string(), format!("row {} (t = {}): the torque of joint {} overflows ({}) for the state read there (q {:?}, qd {:?}, qdd {:?}): the trajectory's values are out of any physical range", k + 2, traj.t[k], j + 1, tau[j], q, qd, qdd)));
        }
        for j in 0..n {
            pred[j].push(tau[j]);
        }
    }
    if let Some(out) = &args.output {
        let mut t = Table::new(out.display().to_string());
        t.push("t", traj.t.clone());
        for (j, p) in pred.iter().enumerate() {
            t.push(format!("tau_pred{}", j + 1), p.clone());
        }
        t.write_csv(out)?;
    }
    let errors = traj.tau.as_ref().map(|meas| {
        let per: Vec<Option<f64>> = (0..n).map(|j| rel_error(&meas[j], &pred[j])).collect();
        let all = rel_error(&meas.concat(), &pred.concat());
        (per, all)
    });
    if args.json {
        let mut v = json!({"rows": traj.len(), "joints": n});
        if let Some((per, all)) = &errors {
            v["relative_error"] = json!({"per_joint": per, "overall": all});
        }
        return super::write_json(None, &v);
    }
    println!("{} samples, {} joints", traj.len(), n);
    if let Some((per, all)) = errors {
        println!("relative error ||tau - tau_pred|| / ||tau||:");
        let show = |e: &Option<f64>| e.map_or("undefined (the logged torque is zero, the prediction is not)".to_string(), |e| format!("{e:.3e}"));
        for (j, e) in per.iter().enumerate() {
            println!("  joint {}: {}", j + 1, show(e));
        }
        println!("  overall: {}", show(&all));
    } else {
        println!("no tau1..tau{n} columns: nothing to compare with");
    }
    if let Some(out) = &args.output {
        println!("predicted torques written to {}", out.display());
    }
    Ok(())
}

/// `||a - b|| / ||a||`; `None` (undefined) when the reference is zero and the estimate not.
pub(crate) fn rel_error(reference: &[f64], estimate: &[f64]) -> Option<f64> {
    let num: f64 = reference.iter().zip(estimate).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
    let den: f64 = reference.iter().map(|a| a * a).sum::<f64>().sqrt();
    if den == 0.0 {
        (num == 0.0).then_some(0.0)
    } else {
        Some(num / den)
    }
}
