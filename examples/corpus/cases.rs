//! The cases of the defaults corpus: a robot under CTC on a wrong model, simulated by idim's
//! closed loop, logged the way real robots are logged (encoder noise or quantisation,
//! torque noise, a current with a gain, jittered stamps with dropped packets), on an
//! estimation and a held-out validation trajectory.

use idim::control::{Ctc, EdotMode};
use idim::dynamics::{rnea, Coulomb, Data};
use idim::io::Table;
use idim::model::{Model, ModelSource};
use idim::parameters::{FrictionModel, ParameterModel};
use idim::simulation::{Scenario, SimLog, Simulation};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use std::path::{Path, PathBuf};

/// Jittered time stamps and dropped packets, as a robot's logger stamps the controller's
/// regular samples.
#[derive(Debug, Clone, Copy)]
pub struct Irregular {
    /// Standard deviation of each stamp's error [s].
    pub jitter: f64,
    /// Chance that a packet starts a burst of drops, and the longest burst.
    pub drop: f64,
    pub burst: usize,
}

/// One log pair (estimation, validation) and how it was made.
#[derive(Debug, Clone)]
pub struct Case {
    pub name: String,
    /// A built-in example or a model file of the repository.
    pub robot: &'static str,
    pub rate: f64,
    pub duration: f64,
    /// The reference: a Fourier series of `harmonics` over `period` (band `harmonics / period`).
    pub period: f64,
    pub harmonics: usize,
    /// White encoder noise (joint units, 1 sigma).
    pub encoder_noise: f64,
    /// Encoder counts per turn (0: none); prismatic joints: per mm.
    pub counts: f64,
    /// Torque noise, % of each joint's rms torque.
    pub torque_noise_pct: f64,
    pub irregular: Option<Irregular>,
    /// The torque is logged as the drive's command (a current) with its gain in the config.
    pub current: bool,
    /// The trajectory's seed, and the noise's.
    pub seed: u64,
    pub noise_seed: u64,
}

impl Case {
    /// A case of `robot` at 1 kHz, 40 s, motion below 1 Hz, 1e-4 encoder noise, 1 % torque.
    pub fn base(name: &str, robot: &'static str) -> Case {
        Case { name: name.into(), robot, rate: 1000.0, duration: 40.0, period: 10.0, harmonics: 5, encoder_noise: 1e-4, counts: 0.0, torque_noise_pct: 1.0, irregular: None, current: false, seed: 1, noise_seed: 0 }
    }
    /// The motion band of the reference [Hz].
    pub fn band(&self) -> f64 {
        self.harmonics as f64 / self.period
    }
    pub fn model(&self) -> Model {
        self.source().load().expect("a corpus robot loads")
    }
    pub fn source(&self) -> ModelSource {
        ModelSource::parse(self.robot, &repo())
    }
}

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The controller's wrong model: each body's mass and first moments scaled by one factor in
/// [0.8, 1.2], its inertia by another, rotor inertias x1.2, viscous friction x0.8, no Coulomb.
fn wrong_model(plant: &Model, seed: u64) -> Model {
    use idim::model::params::idx;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let mut m = plant.clone();
    for j in 0..m.dof() {
        let (f1, f2): (f64, f64) = (rng.random_range(0.8..1.2), rng.random_range(0.8..1.2));
        let p = &mut m.params_mut(j).0;
        for k in [idx::MX, idx::MY, idx::MZ, idx::M] {
            p[k] *= f1;
        }
        for k in [idx::XX, idx::XY, idx::XZ, idx::YY, idx::YZ, idx::ZZ] {
            p[k] *= f2;
        }
        p[idx::IA] *= 1.2;
        p[idx::FV] *= 0.8;
        p[idx::FC] = 0.0;
    }
    m
}

/// The rms torque of each joint along the reference (the true model, no noise).
fn rms_torque(plant: &Model, s: &Scenario) -> Vec<f64> {
    let n = plant.dof();
    let traj = s.trajectory(plant).expect("the reference");
    let mut data = Data::new(plant);
    let (mut q, mut qd, mut qdd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut sum = vec![0.0; n];
    let samples = 2000;
    for k in 0..samples {
        traj.eval(s.duration.unwrap() * k as f64 / samples as f64, &mut q, &mut qd, &mut qdd);
        rnea(plant, &mut data, &q, &qd, &qdd, Coulomb::Sign, &mut tau);
        for j in 0..n {
            sum[j] += tau[j] * tau[j];
        }
    }
    sum.iter().map(|s| (s / samples as f64).sqrt()).collect()
}

/// The closed loop of `case` on the trajectory of `seed` (`validation`: a shorter run on
/// another trajectory).
pub fn simulate(case: &Case, validation: bool) -> SimLog {
    let plant = case.model();
    let n = plant.dof();
    let (seed, duration, period) = if validation { (case.seed + 100, 0.5 * case.duration, 0.8 * case.period) } else { (case.seed, case.duration, case.period) };
    let substeps = ((1.0 / case.rate) / 5e-4).ceil().max(1.0) as usize;
    let list = |v: Vec<f64>| v.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>().join(", ");
    let step = |j: &idim::model::Joint| if case.counts > 0.0 { if j.is_revolute() { 2.0 * std::f64::consts::PI / case.counts } else { 1e-3 / case.counts } } else { 0.0 };
    let text = |torque: Vec<f64>| {
        format!(
            "plant = \"{}\"\nduration = {duration}\nrate = {}\nsubsteps = {substeps}\nseed = {}\nlimit_margin = 2.0\n\
             [trajectory]\nkind = \"fourier\"\nperiod = {period}\nharmonics = {}\nseed = {seed}\nfraction = 0.5\n\
             [controller]\nkind = \"ctc\"\n\
             [sensors]\nposition_noise = [{}]\nposition_step = [{}]\ntorque_noise = [{}]\n",
            case.robot,
            case.rate,
            case.noise_seed * 7919 + seed * 7 + 3,
            case.harmonics,
            list(vec![case.encoder_noise; n]),
            list(plant.joints().iter().map(step).collect()),
            list(torque),
        )
    };
    let probe = Scenario::parse(&text(vec![0.0; n]), &repo()).expect("a corpus scenario");
    let sd: Vec<f64> = rms_torque(&plant, &probe).iter().map(|r| 0.01 * case.torque_noise_pct * r).collect();
    let s = Scenario::parse(&text(sd), &repo()).expect("a corpus scenario");
    let wrong = wrong_model(&plant, case.seed);
    let pm = ParameterModel::new(&wrong, FrictionModel::Symmetric, true).expect("the controller's parameters");
    let chi = pm.values_of(&wrong);
    let omega = 2.0 * std::f64::consts::PI * 5.0;
    let ctc = Ctc::new(&wrong, pm, chi, omega, std::f64::consts::FRAC_1_SQRT_2, 1000.0, EdotMode::ErrorDifference, 1.0 / case.rate).expect("the controller");
    let mut sim = Simulation::new(&s, &plant, ctc).expect("the closed loop");
    sim.run(|_, _| {}).unwrap_or_else(|e| panic!("{}: {e}", case.name));
    sim.into_parts().1
}

/// The log as a robot would write it: `t, q*, tau*` (or the command `u*`), with the case's
/// stamps and drops.
pub fn write_log(case: &Case, log: &SimLog, path: &Path) {
    let n = log.dof();
    let mut keep: Vec<usize> = (0..log.t.len()).collect();
    let mut t = log.t.clone();
    if let Some(irr) = case.irregular {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(case.seed ^ 0x7177e5 ^ (case.noise_seed << 20));
        let normal = Normal::new(0.0, irr.jitter.max(1e-300)).unwrap();
        let dt = 1.0 / case.rate;
        for x in t.iter_mut().skip(1) {
            *x += normal.sample(&mut rng).clamp(-0.45 * dt, 0.45 * dt);
        }
        keep.clear();
        let mut k = 0;
        while k < log.t.len() {
            keep.push(k);
            k += 1;
            if k > 10 && k + 10 < log.t.len() && rng.random::<f64>() < irr.drop {
                k += rng.random_range(1..=irr.burst);
            }
        }
    }
    let mut table = Table::new(path.display().to_string());
    table.push("t", keep.iter().map(|&k| t[k]).collect());
    for j in 0..n {
        table.push(format!("q{}", j + 1), keep.iter().map(|&k| log.q[j][k]).collect());
    }
    for j in 0..n {
        let src = if case.current { &log.u[j] } else { &log.tau[j] };
        table.push(format!("tau{}", j + 1), keep.iter().map(|&k| src[k]).collect());
    }
    table.write_csv(path).expect("the corpus log is written");
}

/// The config of a case: its model, logs and (for a current) gains; `processing` the rest.
pub fn config_text(case: &Case, est: &Path, val: &Path, processing: &str) -> String {
    let model = case.source();
    let mut text = format!("model = {:?}\ndata = {:?}\nvalidate = {:?}\n", model_path(&model), est.display().to_string(), val.display().to_string());
    if case.current {
        let gains: Vec<String> = case.model().joints().iter().map(|j| format!("{:e}", j.drive_gain.unwrap_or(1.0))).collect();
        text += &format!("[gains]\ntau = [{}]\n", gains.join(", "));
    }
    // The torque is the controller's command, held over each period: a fact of these logs.
    text += &format!("[processing]\nhold_midpoint = true\n{processing}\n");
    text
}

fn model_path(m: &ModelSource) -> String {
    match m {
        ModelSource::File(p) => p.display().to_string(),
        ModelSource::Example(e) => e.clone(),
    }
}
