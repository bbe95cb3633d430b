//! `idim bench`: median time per call of the dynamics kernels on random states, so that a
//! user can see whether a 1 kHz loop fits.

use idim::dynamics::{forward_dynamics, mass_matrix, regressor_into, rnea, Coulomb, Data};
use idim::error::Result;
use idim::model::Model;
use rand::{Rng, SeedableRng};
use serde_json::json;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Model file (TOML or URDF) or built-in example name (tx40, planar2, emps, emps-paper). Default: tx40.
    pub model: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Random states per timed batch.
    #[arg(long, default_value_t = 1000)]
    pub states: usize,
    /// Timed batches (the median is reported).
    #[arg(long, default_value_t = 31)]
    pub repeats: usize,
}

/// Median nanoseconds per call of each kernel.
#[derive(Debug, Clone, Copy)]
pub struct KernelTimes {
    pub idm_ns: f64,
    pub regressor_ns: f64,
    pub mass_matrix_ns: f64,
    pub forward_dynamics_ns: f64,
}

pub fn time_kernels(model: &Model, states: usize, repeats: usize) -> KernelTimes {
    let n = model.dof();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let xs: Vec<f64> = (0..states * 3 * n).map(|_| rng.random_range(-2.0..2.0)).collect();
    let state = |s: usize| {
        let b = &xs[3 * n * s..3 * n * (s + 1)];
        (&b[..n], &b[n..2 * n], &b[2 * n..])
    };
    let mut data = Data::new(model);
    let mut tau = vec![0.0; n];
    let mut reg = vec![0.0; n * model.n_std()];
    let mut acc = vec![0.0; n];
    let median = |f: &mut dyn FnMut(usize)| {
        let mut t: Vec<f64> = (0..repeats.max(1))
            .map(|_| {
                let start = Instant::now();
                for s in 0..states {
                    f(s);
                }
                start.elapsed().as_nanos() as f64 / states as f64
            })
            .collect();
        t.sort_by(f64::total_cmp);
        t[t.len() / 2]
    };
    let idm_ns = median(&mut |s| {
        let (q, qd, qdd) = state(s);
        rnea(model, &mut data, q, qd, qdd, Coulomb::Sign, &mut tau);
        black_box(&tau);
    });
    let regressor_ns = median(&mut |s| {
        let (q, qd, qdd) = state(s);
        regressor_into(model, &mut data, q, qd, qdd, Coulomb::Sign, &mut reg);
        black_box(&reg);
    });
    let mass_matrix_ns = median(&mut |s| {
        let (q, _, _) = state(s);
        black_box(mass_matrix(model, &mut data, q));
    });
    let forward_dynamics_ns = median(&mut |s| {
        let (q, qd, tau_in) = state(s);
        let _ = forward_dynamics(model, &mut data, q, qd, tau_in, Coulomb::Sign, &mut acc);
        black_box(&acc);
    });
    KernelTimes { idm_ns, regressor_ns, mass_matrix_ns, forward_dynamics_ns }
}

pub fn run(args: BenchArgs) -> Result<()> {
    for (key, v) in [("--states", args.states), ("--repeats", args.repeats)] {
        if v == 0 {
            return Err(idim::error::Error::setting(key, "0: at least 1 is needed to time anything"));
        }
    }
    let model = super::model_arg(args.model.as_deref(), "tx40")?;
    let t = time_kernels(&model, args.states, args.repeats);
    if args.json {
        return super::write_json(
            None,
            &json!({"model": model.name, "joints": model.dof(), "idm_ns": t.idm_ns, "regressor_ns": t.regressor_ns,
                    "mass_matrix_ns": t.mass_matrix_ns, "forward_dynamics_ns": t.forward_dynamics_ns}),
        );
    }
    println!("Model `{}` ({} joints), median over {} batches of {} random states:", model.name, model.dof(), args.repeats, args.states);
    println!("  inverse dynamics (Newton-Euler)     {:>9.1} ns", t.idm_ns);
    println!("  standard regressor ({:>3} columns)   {:>9.1} ns", model.n_std(), t.regressor_ns);
    println!("  inertia matrix (CRBA)               {:>9.1} ns", t.mass_matrix_ns);
    println!("  forward dynamics                    {:>9.1} ns", t.forward_dynamics_ns);
    let per_ms = 1e6 / (t.idm_ns + t.regressor_ns + t.forward_dynamics_ns);
    println!("  a 1 kHz step needing all of IDM + regressor + forward dynamics uses {:.3} % of one core", 100.0 / per_ms);
    Ok(())
}
