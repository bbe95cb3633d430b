//! The identified robot as a model file (TOML, URDF or MJCF): standard parameters that reproduce
//! the identified torques (`W_st chi_st = W_b chi_b`), each base value carried by its own
//! standard parameter and the regrouped ones left at the input model's (prior) values, with
//! notes saying so, and saying which bodies are not physically consistent.

use super::IdentifyRun;
use crate::base::format_sig;
use crate::error::{Error, Result};
use crate::model::{params::idx, Model, ModelSource};
use crate::spatial::BodyInertia;
use std::path::Path;

/// The identified model and what a reader of its file must know.
#[derive(Debug, Clone)]
pub struct IdentifiedModel {
    pub model: Model,
    pub notes: Vec<String>,
}

/// The model of an IDIM-LS run. Parameters the data did not excite keep the input model's
/// values.
pub fn identified_model(run: &IdentifyRun) -> Result<IdentifiedModel> {
    if let Some(c) = &run.identification.consistent {
        return consistent_model(run, c);
    }
    let (model, pm, s) = (&run.model, &run.parameters, &run.identification.solution);
    let prior = pm.values_of(model);
    let values: Vec<f64> = (0..pm.len()).map(|i| if s.excited[i] { s.values[i] } else { prior[i] }).collect();
    let out = pm.to_model_with_prior(model, &values)?;
    let sources: Vec<String> = run.experiments.iter().map(|e| e.display()).collect();
    let mut notes = vec![format!("{}: parameters identified by IDIM-LS from {}", model.name, sources.join(", "))];
    notes.push("Each base parameter's value is carried by its first standard parameter; the parameters regrouped into it keep the input model's values:".into());
    for (name, carrier, regrouped) in pm.carriers(model) {
        let i = pm.names.iter().position(|n| *n == name).expect("a rigid base parameter is identified");
        let tail = if regrouped.is_empty() { String::new() } else { format!("; kept: {}", regrouped.join(", ")) };
        notes.push(format!("  {name} = {} carried by {carrier}{tail}", format_sig(values[i], 6)));
    }
    let unexcited: Vec<&str> = (0..pm.len()).filter(|&i| !s.excited[i]).map(|i| pm.names[i].as_str()).collect();
    if !unexcited.is_empty() {
        notes.push(format!("Not excited by the data, kept at the input model's values: {}", unexcited.join(", ")));
    }
    notes.extend(consistency_notes(&out));
    Ok(IdentifiedModel { model: out, notes })
}

/// The consistent estimate's own standard parameters: every body physical, the directions
/// the data did not see at the regulariser's choice (near the prior).
fn consistent_model(run: &IdentifyRun, c: &crate::consistency::ConsistentSolution) -> Result<IdentifiedModel> {
    let model = &run.model;
    if run.parameters.friction == crate::parameters::FrictionModel::Asymmetric {
        return Err(Error::setting("estimation.friction", "asymmetric friction (Fv+, Fc+, Fv-, Fc-) cannot be written to a model file; use `symmetric`"));
    }
    let out = model.with_standard_parameters(&c.standard)?;
    let sources: Vec<String> = run.experiments.iter().map(|e| e.display()).collect();
    let mut notes = vec![format!("{}: physically consistent parameters identified by IDIM-LS from {}", model.name, sources.join(", "))];
    notes.push(format!(
        "Relative error {:.4} % (least squares {:.4} %); regulariser toward the input model's values, weight {:.3e}: {}",
        c.relative_error_pct, c.unconstrained_error_pct, c.prior_weight, c.weight_reason
    ));
    if !c.undetermined.is_empty() {
        notes.push(format!("Set by the prior (the input model), not by the data: {}", c.undetermined.join(", ")));
    }
    notes.extend(consistency_notes(&out));
    Ok(IdentifiedModel { model: out, notes })
}

/// One note per body that no mass distribution can realise, and per negative drive term.
pub fn consistency_notes(model: &Model) -> Vec<String> {
    let mut notes = Vec::new();
    for (j, joint) in model.joints().iter().enumerate() {
        let p = &joint.params.0;
        let margin = BodyInertia::from_khalil(&p[..10]).consistency_margin();
        if margin < 0.0 {
            notes.push(format!(
                "NOT PHYSICALLY CONSISTENT: body of joint {} (`{}`): smallest eigenvalue of its pseudo-inertia {} (a least-squares fit is free to leave the physical set; the torques are reproduced, the body is not a real one)",
                j + 1,
                joint.name,
                format_sig(margin, 4)
            ));
        }
        for (k, name) in [(idx::IA, "Ia"), (idx::FV, "Fv"), (idx::FC, "Fc")] {
            if p[k] < 0.0 {
                notes.push(format!("NOT PHYSICALLY CONSISTENT: {name}{} = {} is negative", j + 1, format_sig(p[k], 6)));
            }
        }
    }
    notes
}

/// The forms an identified model is written in, told by the file's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelFormat {
    Toml,
    Urdf,
    Mjcf,
}

impl ModelFormat {
    /// The format of `path` (`.toml`, `.urdf`, `.xml` or `.mjcf`, any case), or an error
    /// naming `--write-model`.
    pub fn of(path: &Path) -> Result<ModelFormat> {
        match path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).as_deref() {
            Some("toml") => Ok(ModelFormat::Toml),
            Some("urdf") => Ok(ModelFormat::Urdf),
            Some("xml" | "mjcf") => Ok(ModelFormat::Mjcf),
            _ => Err(Error::setting("--write-model", format!("{}: use a .toml, .urdf or .xml (MJCF) file name", path.display()))),
        }
    }
}

/// Whether the model of `cfg` can be written to `path`: its format from the extension, a
/// URDF only for a model read from a URDF (the written file is that source with the
/// identified values put in), MJCF from any model without a transmission (the source MJCF
/// edited, or a new file). Called before the identification so that a run is not wasted, and
/// by [`write_model`]'s callers.
pub fn check_target(path: &Path, cfg: &super::IdentifyConfig) -> Result<ModelFormat> {
    let format = ModelFormat::of(path)?;
    let source = &cfg.model;
    let urdf_in = matches!(source, ModelSource::File(p) if crate::model::is_urdf_path(p));
    if format == ModelFormat::Urdf && !urdf_in {
        return Err(Error::setting("--write-model", format!("{}: only a model read from a URDF can be written as URDF (this one is {}); write a .toml model instead", path.display(), source.display())));
    }
    if format == ModelFormat::Mjcf && cfg.load_model()?.transmission().is_some() {
        return Err(Error::setting("--write-model", format!("{}: {} has a transmission (coupled motors), which MJCF joints cannot hold; write a .toml model", path.display(), source.display())));
    }
    Ok(format)
}

/// Write an identified model as TOML, URDF or MJCF (by the file's extension), its notes as
/// comments.
pub fn write_model(path: &Path, m: &IdentifiedModel) -> Result<()> {
    let text = match ModelFormat::of(path)? {
        ModelFormat::Urdf => crate::model::urdf::urdf_with_parameters(&m.model, &m.notes)?,
        ModelFormat::Mjcf => crate::model::mjcf::mjcf_with_parameters(&m.model, &m.notes)?,
        ModelFormat::Toml => {
            let head: String = m.notes.iter().map(|n| format!("# {n}\n")).collect();
            head + &crate::model::model_to_toml_string(&m.model)?
        }
    };
    std::fs::write(path, text).map_err(|e| Error::io(path, e))
}
