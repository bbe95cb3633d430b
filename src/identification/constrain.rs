//! The constrain stage: the physically consistent estimate (`[estimation] consistency =
//! "lmi"`), the LS estimate projected onto the consistent set in the metric of its factor; or,
//! after IDIM-IV or DIDIM with `"lmi"`, the loop's last projection. The fit then is the
//! consistent estimate's, and the unconstrained fit is kept beside it.

use super::fit::{fit_of, Fit};
use super::ls::LsSolution;
use super::{refine, IdentifyOptions, Observation};
use crate::consistency::{prior_of, ConsistencyMode, ConsistentSolution};
use crate::error::Result;
use crate::model::Model;
use crate::parameters::ParameterModel;
use nalgebra::DMatrix;

/// The estimate's fit after the constraint, the consistent estimate when there is one, and
/// what the stage warns of.
pub(super) struct Constrained {
    pub fit: Fit,
    pub consistent: Option<ConsistentSolution>,
    pub unconstrained_fit: Option<Fit>,
    pub warnings: Vec<String>,
}

/// The consistent estimate of `solution` (IDIM-LS's, or the refinement's when `refined`),
/// `ls_fit` the fit of the LS estimate before any refinement.
#[allow(clippy::too_many_arguments)]
pub(super) fn constrain(model: &Model, pm: &ParameterModel, obs: &Observation, factor: &DMatrix<f64>, solution: &LsSolution, ls_fit: Fit, refined: Option<&refine::Refined>, opts: &IdentifyOptions) -> Result<Constrained> {
    let n = model.dof();
    if let Some(r) = refined {
        let mut warnings = super::warnings::refine_warnings(r);
        let fit = fit_of(obs, &solution.values, n, solution.condition_number);
        let Some(c) = &r.update.consistent else { return Ok(Constrained { fit, consistent: None, unconstrained_fit: None, warnings }) };
        // Every update was projected: the last projection is the consistent estimate.
        warnings.extend(c.warnings.iter().cloned());
        return Ok(Constrained { fit, consistent: Some(c.clone()), unconstrained_fit: Some(ls_fit), warnings });
    }
    if opts.estimation.consistency != ConsistencyMode::Lmi {
        return Ok(Constrained { fit: ls_fit, consistent: None, unconstrained_fit: None, warnings: Vec::new() });
    }
    let c = crate::consistency::solve(model, pm, factor, &solution.values, &prior_of(model, pm), &opts.consistency)?;
    let fit = fit_of(obs, &c.values, n, solution.condition_number);
    Ok(Constrained { fit, warnings: c.warnings.clone(), consistent: Some(c), unconstrained_fit: Some(ls_fit) })
}
