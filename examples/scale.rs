//! How the cost of IDIM-LS grows with the log's length and the number of joints (issue 15's
//! scaling study): a random chain or tree of `n` joints (MDH, friction and offsets), a Fourier
//! excitation of 5 harmonics, noise-free torques from the IDM at 1 kHz, then `identify` with
//! the settings of `examples/seed3_dof6` (200 Hz low-pass, decimation by 20, OLS).
//!
//!   cargo run --release --example scale -- JOINTS SECONDS [chain|tree] [THREADS] [SERIES_MIB] [W_MIB]
//!
//! Prints one JSON line: the observation's size, the seconds spent and the peak resident
//! memory of the process (`VmHWM`, so run one configuration per process).

use idim::dynamics::{rnea, Coulomb, Data};
use idim::identification::{identify, IdentifyOptions, Log};
use idim::model::{Joint, JointType, Mdh, Model, StandardParams};
use idim::parameters::{FrictionModel, ParameterModel};
use idim::trajectory::{Fourier, Trajectory};
use rand::{Rng, SeedableRng};

fn random_model(n: usize, tree: bool, seed: u64) -> Model {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let joints = (0..n)
        .map(|j| {
            let alphas = [0.0, std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2];
            let mdh = Mdh { alpha: alphas[rng.random_range(0..3)], d: rng.random_range(0.0..0.3), theta: 0.0, r: rng.random_range(0.0..0.2) };
            let mut joint = Joint::from_mdh(format!("j{}", j + 1), JointType::Revolute, mdh);
            joint.parent = if j == 0 { None } else if tree { Some(rng.random_range(j.saturating_sub(3)..j)) } else { Some(j - 1) };
            let m: f64 = rng.random_range(0.5..5.0);
            let c = [rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1)];
            let i0 = 0.05 * m;
            let mut p = [0.0; 14];
            // A solid body about its centre of mass, moved to the origin (parallel axes).
            let (cx, cy, cz) = (c[0], c[1], c[2]);
            p[..10].copy_from_slice(&[i0 + m * (cy * cy + cz * cz), -m * cx * cy, -m * cx * cz, i0 + m * (cx * cx + cz * cz), -m * cy * cz, i0 + m * (cx * cx + cy * cy), m * cx, m * cy, m * cz, m]);
            p[10] = 0.1;
            p[11] = rng.random_range(0.1..2.0);
            p[12] = rng.random_range(0.1..2.0);
            p[13] = rng.random_range(-0.5..0.5);
            joint.params = StandardParams(p);
            joint
        })
        .collect();
    Model::new(format!("random{n}"), [0.0, 0.0, -9.81], joints).expect("a valid random model")
}

fn peak_rss_mib() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1)).and_then(|k| k.parse::<f64>().ok()).map_or(f64::NAN, |k| k / 1024.0)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = || -> ! {
        eprintln!("usage: scale JOINTS SECONDS [chain|tree] [THREADS] [SERIES_MIB] [W_MIB]   (1 <= JOINTS <= 64, 2 <= SECONDS <= 36000; SERIES_MIB: processing.series_memory_mib, W_MIB: processing.observation_memory_mib)");
        std::process::exit(1)
    };
    let n: usize = args.get(1).and_then(|a| a.parse().ok()).filter(|n| (1..=64).contains(n)).unwrap_or_else(|| usage());
    let seconds: f64 = args.get(2).and_then(|a| a.parse().ok()).filter(|s: &f64| (2.0..=36000.0).contains(s)).unwrap_or_else(|| usage());
    let tree = match args.get(3).map(String::as_str) {
        None | Some("chain") => false,
        Some("tree") => true,
        Some(_) => usage(),
    };
    let threads: usize = match args.get(4) {
        None => 0,
        Some(a) => a.parse().ok().filter(|t| *t <= idim::identification::MAX_THREADS).unwrap_or_else(|| usage()),
    };
    let series_mib: usize = match args.get(5) {
        None => idim::identification::SERIES_MEMORY_MIB,
        Some(a) => a.parse().ok().filter(|m| *m >= 1).unwrap_or_else(|| usage()),
    };
    let w_mib: usize = match args.get(6) {
        None => idim::identification::OBSERVATION_MEMORY_MIB,
        Some(a) => a.parse().ok().unwrap_or_else(|| usage()),
    };
    let model = random_model(n, tree, 7);
    let traj = Fourier::exciting(&model, 2.0 * std::f64::consts::PI / 10.0, 5, 3, 0.5).expect("an excitation");
    let (dt, samples) = (1e-3, (seconds * 1000.0) as usize);
    let mut log = Log { source: format!("random {n}-joint {}", if tree { "tree" } else { "chain" }), t: Vec::with_capacity(samples), dt, q: vec![Vec::with_capacity(samples); n], qd: None, qdd: None, tau: vec![Vec::with_capacity(samples); n], jitter: None };
    let (mut q, mut qd, mut qdd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut data = Data::new(&model);
    for k in 0..samples {
        let t = k as f64 * dt;
        traj.eval(t, &mut q, &mut qd, &mut qdd);
        rnea(&model, &mut data, &q, &qd, &qdd, Coulomb::Sign, &mut tau);
        log.t.push(t);
        for j in 0..n {
            log.q[j].push(q[j]);
            log.tau[j].push(tau[j]);
        }
    }
    let before = peak_rss_mib();
    let pm = ParameterModel::new(&model, FrictionModel::Symmetric, true).expect("the base parameters");
    let mut opts = IdentifyOptions::default();
    opts.processing.lowpass_cutoff = Some(200.0);
    opts.processing.decimate = Some(20);
    opts.processing.drop_start = Some(20);
    opts.processing.drop_end = Some(20);
    opts.processing.min_velocity = Some(0.0.into());
    opts.processing.threads = threads;
    opts.processing.series_memory_mib = series_mib;
    opts.processing.observation_memory_mib = w_mib;
    let start = std::time::Instant::now();
    let id = identify(&model, &pm, &log, &opts).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(1)
    });
    let secs = start.elapsed().as_secs_f64();
    println!(
        "{{\"joints\": {n}, \"tree\": {tree}, \"seconds_of_log\": {seconds}, \"samples\": {samples}, \"parameters\": {}, \"series\": {}, \"rows\": {}, \"series_memory_mib\": {series_mib}, \"observation_memory_mib\": {w_mib}, \"w_held\": {}, \"identify_s\": {secs:.4}, \"peak_rss_mib_before\": {before:.1}, \"peak_rss_mib\": {:.1}, \"relative_error_pct\": {:.2e}}}",
        pm.len(),
        pm.structure.len(),
        id.observation.y.len(),
        id.observation.w.dense().is_some(),
        peak_rss_mib(),
        id.fit.relative_error_pct
    );
}
