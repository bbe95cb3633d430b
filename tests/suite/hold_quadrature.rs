//! The improved formulation's hold average against a fine quadrature of the reference's own
//! rows, evaluated directly (not through the grid): on a smooth trajectory, where the rows come
//! from the grid's cubic, and on a trapezoidal one whose acceleration switches fall between
//! samples, where the holds near a switch go piece by piece.

use crate::common;

use idim::dynamics::Coulomb;
use idim::ilic::{Formulation, HoldAverager};
use idim::model::{example_model, Model};
use idim::parameters::{FrictionModel, ParameterModel};
use idim::trajectory::{Fourier, Move, Trajectory, Trapezoidal};

/// The average of the rows over `[t0, t1]`: composite Simpson with `m` intervals on each
/// piece between acceleration switches, each piece's ends taken as one-sided limits (1e-5 of
/// the piece inside: a trapezoid's switch owns the 1e-9 s around it).
fn fine_average(model: &Model, pm: &ParameterModel, traj: &dyn Trajectory, coulomb: Coulomb, t0: f64, t1: f64, m: usize) -> Vec<f64> {
    let n = model.dof();
    let mut ws = pm.workspace(model);
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut rows = vec![0.0; n * pm.len()];
    let mut avg = vec![0.0; n * pm.len()];
    let mut a = t0;
    while a < t1 {
        let b = traj.next_switch(a, t1).unwrap_or(t1);
        let h = (b - a) / m as f64;
        for i in 0..=m {
            let w = if i == 0 || i == m { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 };
            let t = (a + i as f64 * h).clamp(a + 1e-5 * (b - a), b - 1e-5 * (b - a));
            traj.eval(t, &mut q, &mut qd, &mut qdd);
            pm.rows_into(model, &mut ws, &q, &qd, &qdd, coulomb, &mut rows);
            for (s, r) in avg.iter_mut().zip(&rows) {
                *s += w * h / 3.0 * r / (t1 - t0);
            }
        }
        a = b;
    }
    avg
}

/// The largest error of the hold averages of samples `0..holds` over the rigid-body entries,
/// relative to each row's largest entry, and over the velocity-only entries (friction,
/// offsets), absolute, against the fine quadrature.
fn errors<T: Trajectory + Clone + 'static>(model: &Model, pm: &ParameterModel, traj: T, coulomb: Coulomb, dt: f64, holds: usize) -> (f64, f64) {
    let mut hold = HoldAverager::new(model, pm, Box::new(traj.clone()), Formulation::Improved, coulomb, dt);
    let (n, p) = (model.dof(), pm.len());
    let zeros = vec![0.0; n];
    let velocity: Vec<usize> = pm.velocity_entries().collect();
    let (mut rigid, mut drive) = (0.0f64, 0.0f64);
    for k in 0..holds {
        hold.hold(k, &zeros, &zeros, &zeros);
        let fine = fine_average(model, pm, &traj, coulomb, k as f64 * dt, (k + 1) as f64 * dt, 16);
        // The hold's rows from its structural entries; the others are zero.
        let mut rows = vec![0.0; n * p];
        for (e, v) in pm.structure.iter().zip(hold.entries()) {
            rows[e.offset(p)] = *v;
        }
        for i in 0..n {
            let row = i * p..(i + 1) * p;
            let scale = fine[row.clone()].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for o in row {
                let e = (rows[o] - fine[o]).abs();
                if velocity.iter().any(|&v| pm.structure[v].offset(p) == o) {
                    drive = drive.max(e);
                } else {
                    rigid = rigid.max(e / scale);
                }
            }
        }
    }
    (rigid, drive)
}

#[test]
fn smooth_reference_holds_agree_with_a_fine_quadrature() {
    let model = example_model("tx40").unwrap().unwrap();
    let pm = ParameterModel::new(&model, FrictionModel::Symmetric, true).unwrap();
    let traj = Fourier::exciting(&model, 0.628, 5, 3, 0.5).unwrap();
    // A gentle Coulomb term (alpha = 1), smooth on the scale of a hold as the rigid entries
    // are: at alpha = 1000 it turns within a millisecond where a velocity crosses zero, and no
    // three-point rule is within 1e-6 there.
    let (rigid, drive) = errors(&model, &pm, traj, Coulomb::Smooth { alpha: 1.0 }, 1e-3, 1500);
    eprintln!("smooth: rigid {rigid:.1e} (relative), velocity-only {drive:.1e}");
    // Fourth order at T = 1 ms: 11/720 T^4 |f''''| of the rows.
    assert!(rigid < 1e-9, "rigid entries off by {rigid:.2e} of their row");
    assert!(drive < 1e-9, "velocity-only entries off by {drive:.2e}");
}

#[test]
fn switches_between_samples_are_averaged_piece_by_piece() {
    let model = example_model("emps").unwrap().unwrap();
    let pm = ParameterModel::new(&model, FrictionModel::Symmetric, true).unwrap();
    let mv = |target, v_max, a_max, dwell| Move { target, v_max, a_max, dwell };
    // Segment lengths that are not whole milliseconds: every switch falls inside a hold.
    let moves = [mv(0.1, 0.17, 2.3, 0.0137), mv(0.03, 0.11, 1.7, 0.0), mv(0.0, 0.09, 2.9, 0.0211)];
    let traj = Trapezoidal::new(0.0, &moves, Some(2.0)).unwrap();
    let mut switches = 0;
    let mut t = 0.0;
    while let Some(s) = traj.next_switch(t, 1.8) {
        assert!((s * 1e3 - (s * 1e3).round()).abs() > 1e-3, "switch at {s} s lies on a sample");
        switches += 1;
        t = s;
    }
    assert!(switches >= 8, "{switches} switches");
    let (rigid, drive) = errors(&model, &pm, traj, Coulomb::Smooth { alpha: 1.0 }, 1e-3, 1800);
    eprintln!("switches: rigid {rigid:.1e} (relative), velocity-only {drive:.1e}");
    // A cubic through a switch would be off by about T |jump of qdd| / 24 (1e-4 here).
    assert!(rigid < 1e-9, "rigid entries off by {rigid:.2e} of their row");
    // The left limits, 1e-5 of a piece inside it, move qd by about 1e-8 T |qdd|.
    assert!(drive < 1e-8, "velocity-only entries off by {drive:.2e}");
}

/// The structural entries are the rows' own, to the bit, and so are the velocity-only
/// entries, with a coupled motor, asymmetric friction and both Coulomb forms; nothing else is
/// written.
#[test]
fn velocity_rows_are_those_of_the_rows() {
    let root = common::repo();
    let cfg = idim::identification::IdentifyConfig::load(root.join("examples/tx40/identify-real.toml")).unwrap();
    let coupled = cfg.load_model().unwrap();
    assert_eq!(coupled.coupled_motors().len(), 1);
    let tx40 = example_model("tx40").unwrap().unwrap();
    for (model, friction) in [(&coupled, FrictionModel::Symmetric), (&tx40, FrictionModel::Asymmetric), (&tx40, FrictionModel::Symmetric)] {
        let pm = ParameterModel::new(model, friction, true).unwrap();
        let (n, p, m) = (model.dof(), pm.len(), pm.structure.len());
        let mut ws = pm.workspace(model);
        let velocity: Vec<usize> = pm.velocity_entries().collect();
        assert!(velocity.len() >= 2 * n, "{friction:?}: {} velocity-only entries", velocity.len());
        for seed in 0..20 {
            let (q, mut qd, qdd) = common::random_state(300 + seed, n);
            qd[seed as usize % n] = 0.0;
            for coulomb in [Coulomb::Smooth { alpha: 1000.0 }, Coulomb::Sign] {
                let mut rows = vec![0.0; n * p];
                pm.rows_into(model, &mut ws, &q, &qd, &qdd, coulomb, &mut rows);
                // The entries are the rows' structural entries, and the rows are zero elsewhere.
                let mut entries = vec![f64::NAN; m];
                pm.entries_into(model, &mut ws, &q, &qd, &qdd, coulomb, &mut entries);
                let mut zeros = rows.clone();
                for (e, v) in pm.structure.iter().zip(&entries) {
                    assert_eq!(v.to_bits(), rows[e.offset(p)].to_bits(), "{friction:?} {coulomb:?}, entry {e:?}");
                    zeros[e.offset(p)] = 0.0;
                }
                assert!(zeros.iter().all(|v| *v == 0.0), "{friction:?}: a non-zero outside the structure");
                let mut only = vec![f64::NAN; m];
                pm.velocity_entries_into(model, &mut ws, &qd, coulomb, &mut only);
                for (i, v) in only.iter().enumerate() {
                    if velocity.contains(&i) {
                        assert_eq!(v.to_bits(), entries[i].to_bits(), "{friction:?} {coulomb:?}, entry {i}");
                    } else {
                        assert!(v.is_nan(), "{friction:?}: entry {i} written");
                    }
                }
            }
        }
    }
}
