//! The control law of IDIM-ILIC's loop: the CTC with `chi_hat^k`, in the paper's form or with
//! its feed-forward averaged over the hold ([`Formulation`]), and the models it keeps in step
//! with `chi_hat` (rebuilt when the parameters change, never in a step).

use super::{Formulation, HoldAverager};
use crate::control::{Controller, Ctc};
use crate::dynamics::{mass_times, Data};
use crate::error::Result;
use crate::linalg::dot;
use crate::model::Model;
use crate::parameters::ParameterModel;

/// The CTC and what its averaged form reads: `chi_hat` at each structural entry of the hold's
/// rows, and `chi_hat` as a standard-parameter model whose inertia gives the feedback term
/// `M_hat(q_r) (Kp e + Kv e_dot)` ([`mass_times`]).
pub(crate) struct ControlLaw {
    ctc: Ctc,
    ctl_model: Model,
    data: Data,
    /// The feedback acceleration and `M_hat` times it.
    fb: Vec<f64>,
    m_fb: Vec<f64>,
    /// Each joint's row among the hold's structural entries (`pm.structure` is row by row),
    /// and `chi_hat` at each entry's column.
    row_entries: Vec<std::ops::Range<usize>>,
    chi_entries: Vec<f64>,
}

impl ControlLaw {
    pub(crate) fn new(ctc: Ctc, model: &Model) -> Result<ControlLaw> {
        let pm = ctc.parameter_model();
        let n = model.dof();
        Ok(ControlLaw {
            ctl_model: pm.to_model(model, ctc.parameters())?,
            data: Data::new(model),
            fb: vec![0.0; n],
            m_fb: vec![0.0; n],
            row_entries: pm.row_entries(),
            chi_entries: at_entries(pm, ctc.parameters()),
            ctc,
        })
    }

    /// `chi_hat`.
    pub(crate) fn parameters(&self) -> &[f64] {
        self.ctc.parameters()
    }

    /// Put the parameters of `u` into the controller and what follows from them, and the
    /// current ones into `u` (exchanges: allocates and frees nothing).
    pub(crate) fn swap_in(&mut self, u: &mut LawUpdate) {
        self.ctc.swap_parameters(&mut u.chi);
        std::mem::swap(&mut self.chi_entries, &mut u.chi_entries);
        if let Some(m) = u.model.as_mut() {
            std::mem::swap(&mut self.ctl_model, m);
        }
    }

    /// Joint `j`'s structural entries among the hold's.
    pub(crate) fn row(&self, j: usize) -> std::ops::Range<usize> {
        self.row_entries[j].clone()
    }

    /// The command for sample `k` into `tau`, the hold fed with the reference. Allocates
    /// nothing.
    pub(crate) fn command(&mut self, formulation: Formulation, hold: &mut HoldAverager, k: usize, q: &[f64], r: [&[f64]; 3], tau: &mut [f64]) {
        let [qr, qdr, qddr] = r;
        match formulation {
            Formulation::Paper => {
                self.ctc.command(q, qr, qdr, qddr, tau);
                hold.hold(k, qr, qdr, qddr);
            }
            Formulation::Improved => {
                // The CTC with its feed-forward averaged over the hold: the torque is held over
                // [t_k, t_k + T], and the average of IDM(q_r, qd_r, qdd_r) over that interval
                // is the constant torque that moves the plant along the reference on average;
                // sampling it at t_k leaves a tracking error of T/2 times its rate of change,
                // which the identification then sees (NOTES.md, "Averaged CTC feed-forward").
                // So tau = avg(W_r) chi_hat + M_hat(q_r(t_k)) (Kp e + Kv e_dot).
                self.ctc.feedback(q, qr, qdr, &mut self.fb);
                hold.hold(k, qr, qdr, qddr);
                // In four sums: one running sum per row, a chain of dependent additions, was
                // 7 % of the step.
                let entries = hold.entries();
                for (t, r) in tau.iter_mut().zip(&self.row_entries) {
                    *t = dot(&entries[r.clone()], &self.chi_entries[r.clone()]);
                }
                mass_times(&self.ctl_model, &mut self.data, qr, &self.fb, &mut self.m_fb);
                for (t, m) in tau.iter_mut().zip(&self.m_fb) {
                    *t += m;
                }
            }
        }
    }
}

/// An update's essential parameters and what the control law reads of them, built off the
/// control thread (it allocates) and put in by [`ControlLaw::swap_in`] at a step boundary.
pub struct LawUpdate {
    chi: Vec<f64>,
    chi_entries: Vec<f64>,
    /// `chi` as a standard-parameter model (`None` when it has none: the law keeps its own).
    model: Option<Model>,
}

impl LawUpdate {
    pub(crate) fn build(model: &Model, pm: &ParameterModel, chi: &[f64]) -> LawUpdate {
        LawUpdate { chi: chi.to_vec(), chi_entries: at_entries(pm, chi), model: pm.to_model(model, chi).ok() }
    }
}

/// `chi` at each structural entry's column: the feed-forward's row products then run over
/// contiguous slices.
fn at_entries(pm: &ParameterModel, chi: &[f64]) -> Vec<f64> {
    pm.structure.iter().map(|e| chi[e.col]).collect()
}
