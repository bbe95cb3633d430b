//! The consistent identification problem in the standard parameters `x`:
//! `F(x) = ||R_w K x - r_y||^2 / ||Y||^2 + lambda (sum_b D(J_b(x) || J0_b) + sum_s d(x_s || x0_s))
//! - lambda_b sum log(bound slack)`, where `R_w, r_y` are the triangular factor of `[W | Y]`
//! (so the first term is the squared relative error of `chi = K x`, from a small system
//! whatever the log's length), `K` maps the standard parameters onto the identified ones
//! ([`ParameterModel::standard_map`]), `D` is the entropic divergence of each body's
//! pseudo-inertia from its prior and `d` that of each drive term that must stay positive.
//! Every term of the regulariser is finite only inside the physical set, so a minimiser
//! with finite `F` is physically consistent by construction.

use super::divergence::{basis, pseudo_inertia, scalar, BodyPrior};
use super::{Consistency, LinkBounds};
use crate::error::{Error, Result};
use crate::model::{params::idx, Model, N_STD};
use crate::parameters::{Carrier, ParameterModel};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix4, Vector3};

/// The prior: standard values (the model file's, or the previous window's) and the values of
/// identified columns without a standard parameter of their own.
#[derive(Debug, Clone)]
pub struct Prior {
    pub standard: Vec<f64>,
    pub columns: Vec<f64>,
    /// Bodies of the prior are raised to at least this fraction of a typical link (the
    /// dimensionless pseudo-inertia's eigenvalues): 1e-4 for a model file's, more for a
    /// prior that carries no bodies of its own.
    pub body_floor: f64,
}

/// A body's term: its ten parameters, each a variable or a fixed (known) value.
#[derive(Debug, Clone)]
pub(crate) struct BodyTerm {
    pub joint: usize,
    pub vars: [Option<usize>; 10],
    pub fixed: [f64; 10],
    pub prior: BodyPrior,
}

impl BodyTerm {
    pub fn params(&self, x: &[f64]) -> [f64; 10] {
        let mut p = self.fixed;
        for k in 0..10 {
            if let Some(v) = self.vars[k] {
                p[k] = x[v];
            }
        }
        p
    }
}

/// A linear bound `sum coef x >= rhs`.
#[derive(Debug, Clone)]
pub(crate) struct Bound {
    pub coef: Vec<(usize, f64)>,
    pub rhs: f64,
    pub label: String,
}

impl Bound {
    pub fn slack(&self, x: &[f64]) -> f64 {
        self.coef.iter().map(|(i, c)| c * x[*i]).sum::<f64>() - self.rhs
    }
}

/// Bounds weigh this fraction of the regulariser's weight: a barrier, not a pull.
pub(crate) const BOUND_WEIGHT: f64 = 1e-2;

#[derive(Debug, Clone)]
pub(crate) struct Problem {
    pub carriers: Vec<Carrier>,
    pub names: Vec<String>,
    /// `K` restricted to the variables (`p x nx`).
    pub map: DMatrix<f64>,
    /// The fit `||a x - b||^2 + floor` (the squared relative error), kept in residual form:
    /// the expanded quadratic loses the small residual of a good fit to cancellation.
    pub a: DMatrix<f64>,
    pub b: DVector<f64>,
    /// `a' a`.
    pub h0: DMatrix<f64>,
    /// The unconstrained LS's squared relative error (the fit's floor).
    pub floor: f64,
    /// `||Y||^2` over the rows used: the fit's normalisation.
    pub y_norm2: f64,
    pub bodies: Vec<BodyTerm>,
    /// Variables that must stay positive, with their prior (or scale).
    pub scalars: Vec<(usize, f64)>,
    pub bounds: Vec<Bound>,
    pub start: Vec<f64>,
    pub warnings: Vec<String>,
    pub notes: Vec<String>,
    basis: [Matrix4<f64>; 10],
}
/// The variables: every unknown inertial parameter of every body, and every carrier of a
/// drive column (sorted), their names, and the map `K` from them to the identified columns.
fn variables(model: &Model, pm: &ParameterModel, known: &[(usize, f64)]) -> (Vec<Carrier>, Vec<String>, DMatrix<f64>) {
    let terms = pm.standard_map();
    let is_known = |c: usize| known.iter().any(|(k, _)| *k == c);
    let mut carriers: Vec<Carrier> = (0..model.dof()).flat_map(|j| (0..10).map(move |k| Carrier::Standard(j * N_STD + k))).filter(|c| !matches!(c, Carrier::Standard(s) if is_known(*s))).collect();
    carriers.extend(terms.iter().flatten().map(|(c, _)| *c));
    carriers.sort_unstable();
    carriers.dedup();
    let names: Vec<String> = carriers.iter().map(|c| match *c { Carrier::Standard(s) => model.standard_name(s), Carrier::Column(k) => pm.names[k].clone() }).collect();
    let mut map = DMatrix::zeros(pm.len(), carriers.len());
    for (c, t) in terms.iter().enumerate() {
        for (carrier, coef) in t {
            map[(c, carriers.binary_search(carrier).expect("every carrier is a variable"))] += coef;
        }
    }
    (carriers, names, map)
}

/// The fit from the factor `R` of `[W | Y]`: `||W K x - Y||^2 = ||R K x - r||^2 + rho^2`,
/// scaled by `s = ||Y||^2` (`A = R_W K / sqrt(s)`, `b = r / sqrt(s)`, `H0 = A'A`).
struct Fit {
    a: DMatrix<f64>,
    b: DVector<f64>,
    h0: DMatrix<f64>,
    floor: f64,
    y_norm2: f64,
}

impl Fit {
    fn of(r_aug: &DMatrix<f64>, map: &DMatrix<f64>) -> Result<Fit> {
        let p = map.nrows();
        let rw = r_aug.view((0, 0), (p, p));
        let r = r_aug.view((0, p), (p, 1)).column(0).into_owned();
        let rho2: f64 = (p..r_aug.nrows()).map(|i| r_aug[(i, p)].powi(2)).sum();
        let s = r.norm_squared() + rho2;
        if !(s > 0.0) || !s.is_finite() {
            return Err(Error::numerical("the torque is zero (or not finite) on the rows used: there is nothing to fit"));
        }
        let a = (rw * map) / s.sqrt();
        let h0 = a.tr_mul(&a);
        Ok(Fit { a, b: r / s.sqrt(), h0, floor: rho2 / s, y_norm2: s })
    }
}

/// The prior value of each carrier (a known parameter's known value).
struct Priors<'a> {
    prior: &'a Prior,
    known: &'a [(usize, f64)],
}

impl Priors<'_> {
    fn of(&self, c: Carrier) -> f64 {
        match c {
            Carrier::Standard(i) => self.known.iter().find(|(k, _)| *k == i).map_or(self.prior.standard[i], |(_, v)| *v),
            Carrier::Column(k) => self.prior.columns[k],
        }
    }
}

/// Scales that make a pseudo-inertia dimensionless: a typical link mass and length.
struct Scale {
    m_ref: f64,
    l_ref: f64,
}

impl Scale {
    fn of(model: &Model, priors: &Priors) -> Scale {
        let masses: Vec<f64> = (0..model.dof()).map(|j| priors.of(Carrier::Standard(j * N_STD + idx::M))).filter(|m| *m > 0.0).collect();
        let m_ref = if masses.is_empty() { 1.0 } else { masses.iter().sum::<f64>() / masses.len() as f64 };
        let lengths: Vec<f64> = model.joints().iter().map(|j| j.placement.pos.norm()).filter(|l| *l > 1e-6).collect();
        let l_ref = if lengths.is_empty() { 0.1 } else { lengths.iter().sum::<f64>() / lengths.len() as f64 };
        Scale { m_ref, l_ref }
    }

    /// `S` with `S J S` dimensionless, and its inverse.
    fn matrices(&self) -> (Matrix4<f64>, Matrix4<f64>) {
        let l = self.l_ref;
        let scale = Matrix4::from_diagonal(&nalgebra::Vector4::new(1.0 / l, 1.0 / l, 1.0 / l, 1.0)) / self.m_ref.sqrt();
        let unscale = Matrix4::from_diagonal(&nalgebra::Vector4::new(l, l, l, 1.0)) * self.m_ref.sqrt();
        (scale, unscale)
    }
}

/// Each body's divergence term: its prior made strictly positive (eigenvalues of the
/// dimensionless pseudo-inertia raised to the floor), the start moved onto it.
#[allow(clippy::too_many_arguments)]
fn body_terms(model: &Model, priors: &Priors, sc: &Scale, var: &dyn Fn(Carrier) -> Option<usize>, e: &[Matrix4<f64>; 10], start: &mut [f64], warnings: &mut Vec<String>, notes: &mut Vec<String>) -> Result<Vec<BodyTerm>> {
    let (scale, unscale) = sc.matrices();
    let floor = priors.prior.body_floor;
    let mut bodies = Vec::new();
    let mut singular = Vec::new();
    for j in 0..model.dof() {
        let mut vars = [None; 10];
        let mut fixed = [0.0; 10];
        for k in 0..10 {
            let c = Carrier::Standard(j * N_STD + k);
            vars[k] = var(c);
            fixed[k] = priors.of(c);
        }
        let j0 = pseudo_inertia(e, &fixed);
        // The prior, made strictly positive: eigenvalues of the dimensionless
        // pseudo-inertia raised to 1e-4 (a body of 1e-4 of the typical link).
        let eig = (scale * j0 * scale).symmetric_eigen();
        let min = eig.eigenvalues.min();
        let j0r = if min < floor {
            if min < -1e-12 {
                warnings.push(format!(
                    "the prior of body {} (`{}`) is not physically consistent (smallest eigenvalue of its pseudo-inertia {:.3e}): the regulariser pulls toward the nearest consistent body instead",
                    j + 1,
                    model.joint(j).name,
                    j0.symmetric_eigenvalues().min()
                ));
            } else {
                singular.push(format!("{}", j + 1));
            }
            let d = eig.eigenvalues.map(|v| v.max(floor));
            unscale * (eig.eigenvectors * Matrix4::from_diagonal(&d) * eig.eigenvectors.transpose()) * unscale
        } else {
            j0
        };
        let j0r = (j0r + j0r.transpose()) * 0.5;
        let prior = BodyPrior::new(&j0r).ok_or_else(|| Error::numerical(format!("the regularised prior of body {} is not positive definite", j + 1)))?;
        let p0 = khalil_of(&j0r);
        for k in 0..10 {
            if let Some(v) = vars[k] {
                start[v] = p0[k];
            }
        }
        let term = BodyTerm { joint: j, vars, fixed, prior };
        if term.prior.value(&pseudo_inertia(e, &term.params(start))).is_none() {
            return Err(Error::setting("known", format!("the known parameters of body {} (`{}`) leave no physically consistent body", j + 1, model.joint(j).name)));
        }
        bodies.push(term);
    }
    if !singular.is_empty() {
        notes.push(format!("massless or flat prior bodies (of joints {}): the regulariser pulls toward a body of {:e} of the typical link ({:.3} kg, {:.3} m) instead", singular.join(", "), floor, sc.m_ref, sc.l_ref));
    }
    Ok(bodies)
}

/// Drive terms that must stay positive (rotor inertias and friction), with their priors; a
/// prior on the edge replaced by the largest share of an LS value the term could carry.
#[allow(clippy::too_many_arguments)]
fn drive_scalars(model: &Model, pm: &ParameterModel, carriers: &[Carrier], names: &[String], ls: &[f64], sc: &Scale, start: &mut [f64], notes: &mut Vec<String>) -> Vec<(usize, f64)> {
    let n = model.dof();
    let terms = pm.standard_map();
    let mut scalars = Vec::new();
    let mut zero_priors = Vec::new();
    for (v, c) in carriers.iter().enumerate() {
        let positive = match *c {
            Carrier::Standard(s) if s < N_STD * n => matches!(s % N_STD, idx::IA | idx::FV | idx::FC),
            Carrier::Standard(_) => true,
            Carrier::Column(k) => pm.is_friction(k),
        };
        if !positive {
            continue;
        }
        let mut x0 = start[v];
        let share = terms.iter().enumerate().flat_map(|(k, t)| t.iter().filter(|(cc, _)| cc == c).map(move |(_, a)| (ls[k] / a).abs())).fold(0.0, f64::max);
        // A prior within 1e-3 of the edge, relative to what the data put there, is on it
        // too (a previous window's value pressed against zero would pin the term there).
        if !(x0 > 1e-3 * share) {
            // A zero prior is on the edge, and no information: pull toward the largest
            // share of an identified value it could carry (`|chi_c / coef|` over the
            // columns it enters: Fv's own estimate, a rotor inertia's regrouped
            // ZZR), else a small scale.
            let inertia_like = matches!(*c, Carrier::Standard(s) if s >= N_STD * n || s % N_STD == idx::IA);
            x0 = if share > 0.0 && share.is_finite() {
                share
            } else if inertia_like {
                1e-4 * sc.m_ref * sc.l_ref * sc.l_ref
            } else {
                1e-3
            };
            zero_priors.push(names[v].clone());
            start[v] = x0;
        }
        scalars.push((v, x0));
    }
    if !zero_priors.is_empty() {
        notes.push(format!("zero or negative priors (on the edge of the physical set) replaced by the largest share of an LS value they could carry: {}", zero_priors.join(", ")));
    }
    scalars
}


/// The ten parameters of a pseudo-inertia `[[S, h], [h', m]]`: `I = tr(S) 1 - S`.
fn khalil_of(j: &Matrix4<f64>) -> [f64; 10] {
    let s = j.fixed_view::<3, 3>(0, 0);
    let i = Matrix3::identity() * s.trace() - s;
    [i[(0, 0)], i[(0, 1)], i[(0, 2)], i[(1, 1)], i[(1, 2)], i[(2, 2)], j[(0, 3)], j[(1, 3)], j[(2, 3)], j[(3, 3)]]
}

impl Problem {
    /// The problem for the factor `r_aug` of `[W | Y]` (`(p + 1) x (p + 1)`), the LS values
    /// `ls` (scales for zero priors), the prior and the user's bounds.
    pub fn build(model: &Model, pm: &ParameterModel, r_aug: &DMatrix<f64>, ls: &[f64], prior: &Prior, settings: &Consistency) -> Result<Problem> {
        let p = pm.len();
        if r_aug.ncols() != p + 1 || r_aug.nrows() < p + 1 {
            return Err(Error::numerical(format!("the factor of [W | Y] is {} x {}, expected {} x {}", r_aug.nrows(), r_aug.ncols(), p + 1, p + 1)));
        }
        let known: Vec<(usize, f64)> = pm.known().to_vec();
        let (carriers, names, map) = variables(model, pm, &known);
        let fit = Fit::of(r_aug, &map)?;
        let priors = Priors { prior, known: &known };
        let mut start: Vec<f64> = carriers.iter().map(|c| priors.of(*c)).collect();
        let scale = Scale::of(model, &priors);
        let var = |c: Carrier| carriers.binary_search(&c).ok();
        let (mut warnings, mut notes) = (Vec::new(), Vec::new());
        let e = basis();
        let bodies = body_terms(model, &priors, &scale, &var, &e, &mut start, &mut warnings, &mut notes)?;
        let scalars = drive_scalars(model, pm, &carriers, &names, ls, &scale, &mut start, &mut notes);
        let bounds = bounds_of(model, settings, &var, &known)?;
        let Fit { a, b, h0, floor, y_norm2 } = fit;
        let mut pb = Problem { carriers, names, map, a, b, h0, floor, y_norm2, bodies, scalars, bounds, start, warnings, notes, basis: e };
        pb.fit_start_to_bounds(model, settings)?;
        Ok(pb)
    }

    pub fn len(&self) -> usize {
        self.carriers.len()
    }

    /// The squared relative error of `K x`.
    pub fn fit(&self, x: &[f64]) -> f64 {
        (&self.a * DVector::from_column_slice(x) - &self.b).norm_squared() + self.floor
    }

    /// The regulariser (bodies and drive terms) and the bounds' barrier; `None` outside.
    pub fn regulariser(&self, x: &[f64]) -> Option<(f64, f64)> {
        let mut r = 0.0;
        for b in &self.bodies {
            r += b.prior.value(&pseudo_inertia(&self.basis, &b.params(x)))?;
        }
        for &(v, x0) in &self.scalars {
            r += scalar(x[v], x0)?.0;
        }
        let mut barrier = 0.0;
        for b in &self.bounds {
            let s = b.slack(x);
            if !(s > 0.0) {
                return None;
            }
            barrier -= s.ln();
        }
        Some((r, barrier))
    }

    /// `F(x)` at weight `lambda`; `None` outside the physical set or a bound.
    pub fn value(&self, x: &[f64], lambda: f64) -> Option<f64> {
        let (r, b) = self.regulariser(x)?;
        Some(self.fit(x) + lambda * r + BOUND_WEIGHT * lambda * b)
    }

    /// `F(x)` with its gradient and Hessian.
    pub fn derivatives(&self, x: &[f64], lambda: f64, g: &mut DVector<f64>, h: &mut DMatrix<f64>) -> Option<f64> {
        let e = &self.a * DVector::from_column_slice(x) - &self.b;
        g.copy_from(&(self.a.tr_mul(&e) * 2.0));
        h.copy_from(&(&self.h0 * 2.0));
        let mut f = e.norm_squared() + self.floor;
        let (mut gb, mut hb) = ([0.0; 10], [[0.0; 10]; 10]);
        for b in &self.bodies {
            f += lambda * b.prior.derivatives(&self.basis, &pseudo_inertia(&self.basis, &b.params(x)), &mut gb, &mut hb)?;
            for k in 0..10 {
                let Some(vk) = b.vars[k] else { continue };
                g[vk] += lambda * gb[k];
                for l in 0..10 {
                    if let Some(vl) = b.vars[l] {
                        h[(vk, vl)] += lambda * hb[k][l];
                    }
                }
            }
        }
        for &(v, x0) in &self.scalars {
            let (d, d1, d2) = scalar(x[v], x0)?;
            f += lambda * d;
            g[v] += lambda * d1;
            h[(v, v)] += lambda * d2;
        }
        let wb = BOUND_WEIGHT * lambda;
        for b in &self.bounds {
            let s = b.slack(x);
            if !(s > 0.0) {
                return None;
            }
            f -= wb * s.ln();
            for &(i, ci) in &b.coef {
                g[i] -= wb * ci / s;
                for &(k, ck) in &b.coef {
                    h[(i, k)] += wb * ci * ck / (s * s);
                }
            }
        }
        Some(f)
    }

    /// The ten parameters of each body at `x`.
    pub fn body_params(&self, x: &[f64]) -> Vec<(usize, [f64; 10])> {
        self.bodies.iter().map(|b| (b.joint, b.params(x))).collect()
    }

    /// The smallest ratio of a body's smallest to largest pseudo-inertia eigenvalue at `x`.
    pub fn thinnest_body(&self, x: &[f64]) -> f64 {
        self.bodies
            .iter()
            .map(|b| {
                let e = pseudo_inertia(&self.basis, &b.params(x)).symmetric_eigenvalues();
                e.min() / e.max().max(f64::MIN_POSITIVE)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Each body's divergence from its prior at `x`.
    pub fn body_divergence(&self, x: &[f64]) -> Vec<f64> {
        self.bodies.iter().map(|b| b.prior.value(&pseudo_inertia(&self.basis, &b.params(x))).unwrap_or(f64::INFINITY)).collect()
    }

    /// Move the start (the regularised prior) strictly inside the bounds: masses into their
    /// ranges and the total's, centres of mass into their boxes; the rotational inertia
    /// about the centre of mass is kept.
    fn fit_start_to_bounds(&mut self, model: &Model, settings: &Consistency) -> Result<()> {
        if self.bounds.is_empty() {
            return Ok(());
        }
        let n = model.dof();
        let link = |j: usize| settings.links.iter().find(|l| l.joint == j + 1);
        let interval = |r: [f64; 2]| [r[0] + 1e-3 * (r[1] - r[0]), r[1] - 1e-3 * (r[1] - r[0])];
        let mut mass: Vec<f64> = self.bodies.iter().map(|b| b.params(&self.start)[9]).collect();
        let ranges: Vec<[f64; 2]> = (0..n).map(|j| link(j).and_then(|l| l.mass).map_or([1e-9 * mass[j].abs().max(1e-6), f64::INFINITY], interval)).collect();
        let place = |t: f64, mass: &[f64]| -> Vec<f64> { mass.iter().zip(&ranges).map(|(m, r)| (m.max(1e-6) * t).clamp(r[0], r[1])).collect() };
        mass = place(1.0, &mass);
        if let Some(tm) = settings.total_mass {
            let [lo, hi] = interval(tm);
            let target = mass.iter().sum::<f64>().clamp(lo, hi);
            // The common factor that brings the total to the target (monotone in it).
            let (mut a, mut b) = (1e-9f64, 1e9f64);
            for _ in 0..200 {
                let mid = (a * b).sqrt();
                if place(mid, &mass).iter().sum::<f64>() < target {
                    a = mid;
                } else {
                    b = mid;
                }
            }
            mass = place((a * b).sqrt(), &mass);
        }
        for (j, b) in self.bodies.clone().iter().enumerate() {
            let p = b.params(&self.start);
            let body = crate::spatial::BodyInertia::from_khalil(&p);
            let m0 = body.mass;
            let c0 = if m0 > 0.0 { body.first_moment / m0 } else { Vector3::zeros() };
            let i_c = body.inertia - (Matrix3::identity() * c0.norm_squared() - c0 * c0.transpose()) * m0;
            let mut c = c0;
            if let Some(l) = link(j) {
                if let (Some(lo), Some(hi)) = (l.com_min, l.com_max) {
                    for a in 0..3 {
                        let w = hi[a] - lo[a];
                        c[a] = c[a].clamp(lo[a] + 1e-3 * w, hi[a] - 1e-3 * w);
                    }
                }
            }
            let ratio = if m0 > 0.0 { mass[j] / m0 } else { 1.0 };
            let moved = crate::spatial::BodyInertia::from_centre_of_mass(mass[j], c, i_c * ratio).to_khalil();
            for k in 0..10 {
                if let Some(v) = b.vars[k] {
                    self.start[v] = moved[k];
                }
            }
        }
        for bd in &self.bounds {
            if !(bd.slack(&self.start) > 0.0) {
                return Err(Error::setting("consistency", format!("{}: no physically consistent start meets it with the other bounds", bd.label)));
            }
        }
        if self.regulariser(&self.start).is_none() {
            return Err(Error::setting("consistency", "the bounds leave no physically consistent start"));
        }
        Ok(())
    }
}

/// `[min, max]` with `0 <= min < max`, both finite.
fn check_range(key: String, r: [f64; 2]) -> Result<()> {
    if !(r[0].is_finite() && r[1].is_finite() && r[0] >= 0.0 && r[0] < r[1]) {
        return Err(Error::setting(key, format!("[{}, {}]: give [min, max] with 0 <= min < max, finite", r[0], r[1])));
    }
    Ok(())
}

/// The user's bounds as linear inequalities in the variables, checked for feasibility.
fn bounds_of(model: &Model, s: &Consistency, var: &dyn Fn(Carrier) -> Option<usize>, known: &[(usize, f64)]) -> Result<Vec<Bound>> {
    let n = model.dof();
    let mut out = Vec::new();
    for l in &s.links {
        if l.joint == 0 || l.joint > n {
            return Err(Error::setting("consistency.link.joint", format!("joint {} out of range 1..={n}", l.joint)));
        }
        if s.links.iter().filter(|o| o.joint == l.joint).count() > 1 {
            return Err(Error::setting("consistency.link", format!("joint {} has two [[consistency.link]] tables", l.joint)));
        }
        out.extend(link_bounds(model, l, var, known)?);
    }
    if let Some(t) = s.total_mass {
        out.extend(total_mass_bounds(model, s, t, var, known)?);
    }
    Ok(out)
}

/// One link's bounds: its mass in a range, its centre of mass in a box (`h = m c`).
fn link_bounds(model: &Model, l: &LinkBounds, var: &dyn Fn(Carrier) -> Option<usize>, known: &[(usize, f64)]) -> Result<Vec<Bound>> {
    let j = l.joint - 1;
    let name = &model.joint(j).name;
    let Some(mv) = var(Carrier::Standard(j * N_STD + idx::M)) else {
        if known.iter().any(|(k, _)| *k == j * N_STD + idx::M) {
            return Err(Error::setting(format!("consistency.link (joint {})", l.joint), "the mass of this link is known: bound it through [known], not here"));
        }
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    if let Some(r) = l.mass {
        check_range(format!("consistency.link.mass (joint {})", l.joint), r)?;
        out.push(Bound { coef: vec![(mv, 1.0)], rhs: r[0], label: format!("mass of body {} (`{name}`) >= {}", l.joint, r[0]) });
        out.push(Bound { coef: vec![(mv, -1.0)], rhs: -r[1], label: format!("mass of body {} (`{name}`) <= {}", l.joint, r[1]) });
    }
    match (l.com_min, l.com_max) {
        (None, None) => {}
        (Some(lo), Some(hi)) => {
            for a in 0..3 {
                if !(lo[a].is_finite() && hi[a].is_finite() && lo[a] < hi[a]) {
                    return Err(Error::setting(format!("consistency.link.com_min/com_max (joint {})", l.joint), format!("axis {}: [{}, {}] is empty or not finite", ["x", "y", "z"][a], lo[a], hi[a])));
                }
                let Some(hv) = var(Carrier::Standard(j * N_STD + idx::MX + a)) else { continue };
                let axis = ["x", "y", "z"][a];
                out.push(Bound { coef: vec![(hv, 1.0), (mv, -lo[a])], rhs: 0.0, label: format!("centre of mass of body {} (`{name}`): {axis} >= {}", l.joint, lo[a]) });
                out.push(Bound { coef: vec![(hv, -1.0), (mv, hi[a])], rhs: 0.0, label: format!("centre of mass of body {} (`{name}`): {axis} <= {}", l.joint, hi[a]) });
            }
        }
        _ => return Err(Error::setting(format!("consistency.link (joint {})", l.joint), "give both com_min and com_max (the corners of the box)")),
    }
    Ok(out)
}

/// The total mass in `t`, checked against the links' own ranges; known masses moved to the
/// right-hand side.
fn total_mass_bounds(model: &Model, s: &Consistency, t: [f64; 2], var: &dyn Fn(Carrier) -> Option<usize>, known: &[(usize, f64)]) -> Result<Vec<Bound>> {
    let n = model.dof();
    check_range("consistency.total_mass".into(), t)?;
    let range = |j: usize| s.links.iter().find(|l| l.joint == j + 1).and_then(|l| l.mass);
    let min_sum: f64 = (0..n).map(|j| range(j).map_or(0.0, |r| r[0])).sum();
    let max_sum: f64 = (0..n).map(|j| range(j).map_or(f64::INFINITY, |r| r[1])).sum();
    if min_sum >= t[1] {
        return Err(Error::setting("consistency.total_mass", format!("[{}, {}] cannot be met: the links' minimum masses already sum to {min_sum}", t[0], t[1])));
    }
    if max_sum <= t[0] {
        return Err(Error::setting("consistency.total_mass", format!("[{}, {}] cannot be met: the links' maximum masses sum to {max_sum} only", t[0], t[1])));
    }
    let known_mass: f64 = known.iter().filter(|(k, _)| *k < N_STD * n && k % N_STD == idx::M).map(|(_, v)| v).sum();
    let coef: Vec<(usize, f64)> = (0..n).filter_map(|j| var(Carrier::Standard(j * N_STD + idx::M))).map(|v| (v, 1.0)).collect();
    Ok(vec![
        Bound { coef: coef.clone(), rhs: t[0] - known_mass, label: format!("total mass >= {}", t[0]) },
        Bound { coef: coef.iter().map(|(v, _)| (*v, -1.0)).collect(), rhs: known_mass - t[1], label: format!("total mass <= {}", t[1]) },
    ])
}
