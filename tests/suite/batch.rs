//! The batched kernels agree with the one-state kernels (bit for bit, except the regressor,
//! computed in vector lanes, to a few ulps), and no result depends on the thread count.

use crate::common;
use crate::common::{random_model, random_state};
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

/// The motor-side TX40 (motor 6 coupled to joints 5 and 6: three more columns written
/// outside the lane recursion), over an output that needs the streamed stores (over 32 MiB)
/// and starts 16 bytes past a cache line, as a large NumPy array does.
#[test]
fn coupled_wrist_and_streamed_output_match_one_state_calls() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let cfg = idim::identification::IdentifyConfig::load(root.join("examples/tx40/identify-real.toml")).unwrap();
    let model = cfg.load_model().unwrap();
    assert_eq!(model.coupled_motors().len(), 1);
    let (n, p) = (model.dof(), model.n_std());
    // 8 3xx states so that the output passes 32 MiB; 3 of them are checked one by one per
    // block of 8 (first, a middle lane, and the last state of a short tail block).
    let states = (32 << 20) / (8 * n * p) + 13;
    let (mut q, mut qd, mut qdd) = (Vec::new(), Vec::new(), Vec::new());
    for s in 0..states {
        let (a, b, c) = common::random_state(7000 + s as u64 % 97, n);
        q.extend(a);
        qd.extend(b);
        qdd.extend(c);
    }
    let mut buf = vec![f64::NAN; states * n * p + 8];
    let start = (8 - (buf.as_ptr() as usize % 64) / 8) % 8 + 2;
    let out = &mut buf[start..start + states * n * p];
    regressor_batch(&model, &q, &qd, &qdd, Coulomb::Smooth { alpha: 30.0 }, out, 0);
    let mut data = Data::new(&model);
    let mut one = vec![0.0; n * p];
    let motor_columns = 14 * n..p;
    for s in (0..states).filter(|s| s % 8 == 0 || s % 8 == 5 || *s == states - 1) {
        let r = s * n..(s + 1) * n;
        regressor_into(&model, &mut data, &q[r.clone()], &qd[r.clone()], &qdd[r], Coulomb::Smooth { alpha: 30.0 }, &mut one);
        let got = &out[s * n * p..(s + 1) * n * p];
        let scale = one.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (k, (a, b)) in got.iter().zip(&one).enumerate() {
            assert!((a - b).abs() <= 8.0 * f64::EPSILON * scale, "state {s}, entry {k}: {a} against {b}");
            if motor_columns.contains(&(k % p)) {
                assert_eq!(a, b, "state {s}: the coupled motor's column {} is computed as the one-state call does", k % p);
            }
        }
    }
    assert!(buf[..start].iter().chain(&buf[start + states * n * p..]).all(|v| v.is_nan()), "wrote outside the output");
}
