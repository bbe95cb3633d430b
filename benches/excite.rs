//! `idim excite` on the TX40 (5 harmonics, 10 s, 10 Hz criterion): one criterion evaluation,
//! one gradient (the regressor's tangent over every sample and joint), and the whole design.
//! Baseline in the same run: the stacked base regressor alone, which every evaluation builds.

use criterion::{criterion_group, criterion_main, Criterion};
use idim::base::{BaseOptions, BaseParameters};
use idim::dynamics::Coulomb;
use idim::excite::{design, Cartesian, Criterion as Crit, ExciteOptions, Gradient, Problem, RestSeries};
use idim::model::ModelSource;
use rand::{Rng, SeedableRng};

fn bench(c: &mut Criterion) {
    let model = ModelSource::Example("tx40".into()).load().unwrap();
    let base = BaseParameters::compute(&model, &BaseOptions::default()).unwrap();
    let series = RestSeries::new(10.0, vec![0.0; 6], 5).unwrap();
    let problem = Problem::new(&model, series.clone(), 100, Crit::Cond, base.independent.clone(), Coulomb::Smooth { alpha: 40.0 }, false, &Cartesian::default(), 0.003);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let xs: Vec<Vec<f64>> = (0..64).map(|_| (0..series.n_free()).map(|_| rng.random_range(-0.3..0.3)).collect()).collect();
    let mut g = vec![0.0; series.n_free()];
    let mut k = 0;
    let mut group = c.benchmark_group("excite_tx40");
    group.bench_function("stacked_regressor_100_samples", |b| b.iter(|| problem.regressor(&xs[0], &problem.basis, Coulomb::Sign)));
    group.bench_function("criterion", |b| {
        b.iter(|| {
            k = (k + 1) % xs.len();
            problem.objective(&xs[k])
        })
    });
    group.bench_function("criterion_and_gradient", |b| {
        b.iter(|| {
            k = (k + 1) % xs.len();
            problem.gradient(&xs[k], &mut g);
        })
    });
    let mut tangent = Problem::new(&model, series.clone(), 100, Crit::Cond, base.independent.clone(), Coulomb::Smooth { alpha: 40.0 }, false, &Cartesian::default(), 0.003);
    tangent.gradient = Gradient::Tangent;
    group.bench_function("criterion_and_gradient_by_tangents", |b| {
        b.iter(|| {
            k = (k + 1) % xs.len();
            tangent.gradient(&xs[k], &mut g);
        })
    });
    if std::env::var_os("IDIM_BENCH_DESIGN").is_some() {
        group.sample_size(10);
        group.bench_function("design", |b| b.iter(|| design(&model, &ExciteOptions::default()).unwrap().figures.cond));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
