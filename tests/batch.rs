//! The batched kernels agree with the one-state kernels (bit for bit, except the regressor,
//! computed in vector lanes, to a few ulps), and no result depends on the thread count.

mod common;
use common::{random_model, random_state};
use idim::dynamics::*;

#[test]
fn batches_equal_one_state_calls_for_any_thread_count() {
    for seed in 0..8 {
        let model = random_model(seed, true);
        let n = model.dof();
        let states = 37;
        let (mut q, mut qd, mut qdd) = (Vec::new(), Vec::new(), Vec::new());
        for s in 0..states {
            let (a, b, c) = random_state(seed * 100 + s as u64, n);
            q.extend(a);
            qd.extend(b);
            qdd.extend(c);
        }
        let mut data = Data::new(&model);
        let p = model.n_std();
        let (mut w1, mut t1, mut m1, mut f1) = (vec![0.0; states * n * p], vec![0.0; states * n], vec![0.0; states * n * n], vec![0.0; states * n]);
        for s in 0..states {
            let r = s * n..(s + 1) * n;
            regressor_into(&model, &mut data, &q[r.clone()], &qd[r.clone()], &qdd[r.clone()], Coulomb::Sign, &mut w1[s * n * p..(s + 1) * n * p]);
            rnea(&model, &mut data, &q[r.clone()], &qd[r.clone()], &qdd[r.clone()], Coulomb::Sign, &mut t1[r.clone()]);
            let m = mass_matrix(&model, &mut data, &q[r.clone()]).clone();
            for i in 0..n {
                for j in 0..n {
                    m1[s * n * n + i * n + j] = m[(i, j)];
                }
            }
            forward_dynamics(&model, &mut data, &q[r.clone()], &qd[r.clone()], &t1[r.clone()], Coulomb::Sign, &mut f1[r]).unwrap();
        }
        let mut w_first: Option<Vec<f64>> = None;
        for threads in [1, 2, 3, 0] {
            let (mut w, mut t, mut m, mut f) = (vec![0.0; w1.len()], vec![0.0; t1.len()], vec![0.0; m1.len()], vec![0.0; f1.len()]);
            regressor_batch(&model, &q, &qd, &qdd, Coulomb::Sign, &mut w, threads);
            rnea_batch(&model, &q, &qd, &qdd, Coulomb::Sign, &mut t, threads);
            mass_matrix_batch(&model, &q, &mut m, threads);
            forward_dynamics_batch(&model, &q, &qd, &t1, Coulomb::Sign, &mut f, threads).unwrap();
            assert!(t == t1 && m == m1 && f == f1, "seed {seed}, {threads} threads");
            // Each state's regressor to within 8 ulps of its largest entry.
            for s in 0..states {
                let (a, b) = (&w[s * n * p..(s + 1) * n * p], &w1[s * n * p..(s + 1) * n * p]);
                let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let worst = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
                assert!(worst <= 8.0 * f64::EPSILON * scale, "seed {seed}, state {s}: {worst:e} against a scale of {scale:e}");
                // Structural zeros stay exact zeros.
                assert!(a.iter().zip(b).all(|(x, y)| (*x == 0.0) == (*y == 0.0) || y.abs() < 1e-300));
            }
            match &w_first {
                None => w_first = Some(w),
                Some(w0) => assert!(*w0 == w, "seed {seed}: the regressor batch changed with {threads} threads"),
            }
        }
    }
}
