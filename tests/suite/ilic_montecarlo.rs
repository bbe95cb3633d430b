//! A seeded Monte-Carlo of the realistic EMPS under IDIM-ILIC (`ilic-twin.toml`: 1 N force
//! noise, 5e-8 m encoder, offset, sticking friction, drive gain and saturation at the real
//! level) over 200 seeds. Ignored by default (about a minute): `cargo test --release --test
//! ilic_montecarlo -- --ignored --nocapture`.

use crate::common::*;
use idim::ilic::run_ilic;
use idim::simulation::Scenario;

#[test]
#[ignore]
fn two_hundred_seeds_of_the_realistic_emps_converge_and_none_diverges() {
    let text = std::fs::read_to_string(example("emps/ilic-twin.toml")).unwrap();
    let seeds = 200;
    let (mut converged, mut worst) = (0, [0.0f64; 3]);
    let mut settled: Vec<Vec<f64>> = vec![Vec::new(); 3];
    let mut sigma: Vec<Vec<f64>> = vec![Vec::new(); 3];
    for seed in 0..seeds {
        let s = Scenario::parse(&text.replace("seed = 7", &format!("seed = {seed}")), &example("emps")).unwrap();
        let r = run_ilic(&s, None).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        // From window 3 to the last before the payload (window 9): every essential parameter
        // within 1 %.
        let mut ok = true;
        for w in &r.windows[2..9] {
            for i in 0..3 {
                let e = ((w.chi[i] - w.truth[i]) / w.truth[i]).abs();
                worst[i] = worst[i].max(e);
                ok &= e < 0.01;
            }
        }
        converged += usize::from(ok);
        let w = &r.windows[8];
        for i in 0..3 {
            settled[i].push(w.chi[i] / w.truth[i] - 1.0);
            sigma[i].push(w.std_pct[i].unwrap_or(f64::NAN));
        }
        assert!(r.windows.iter().all(|w| w.tracking_error_rel.is_finite()), "seed {seed} diverged");
    }
    eprintln!("{converged} of {seeds} runs within 1 % from window 3; worst M {:.2e}, Fv {:.2e}, Fc {:.2e}", worst[0], worst[1], worst[2]);
    for (i, name) in ["M1R", "Fv1", "Fc1"].iter().enumerate() {
        let m = settled[i].iter().sum::<f64>() / seeds as f64;
        let sd = (settled[i].iter().map(|x| (x - m).powi(2)).sum::<f64>() / (seeds - 1) as f64).sqrt();
        let pct = sigma[i].iter().filter(|v| v.is_finite()).sum::<f64>() / seeds as f64;
        eprintln!("{name}: settled bias {m:+.2e}, spread (1 sd) {:.3} % against a mean %σ of {pct:.3} %", 100.0 * sd);
    }
    assert_eq!(converged, seeds);
}
