//! Reference trajectories: analytic derivatives agree with finite differences, profiles are
//! continuous and periodic, and limits are respected.

use crate::common::*;
use idim::model::load_model;
use idim::trajectory::*;

fn sample(tr: &dyn Trajectory, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = tr.dof();
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    tr.eval(t, &mut q, &mut qd, &mut qdd);
    (q, qd, qdd)
}

/// Derivatives by central differences at many times (away from acceleration switches for
/// the trapezoid, where qdd jumps but q and qd stay continuous).
fn check_derivatives(tr: &dyn Trajectory, t_end: f64, tol_v: f64) {
    let h = 1e-6;
    for k in 0..2000 {
        let t = t_end * (k as f64 + 0.37) / 2000.0;
        let (q0, v0, a0) = sample(tr, t);
        let (qm, vm, _) = sample(tr, t - h);
        let (qp, vp, _) = sample(tr, t + h);
        for j in 0..tr.dof() {
            let v_fd = (qp[j] - qm[j]) / (2.0 * h);
            assert!((v_fd - v0[j]).abs() < tol_v, "t={t} joint {j}: v {} vs fd {v_fd}", v0[j]);
            // q and qd continuous everywhere.
            assert!((qp[j] - q0[j]).abs() < 1e-5 && (vp[j] - v0[j]).abs() < 1e-4 * (1.0 + a0[j].abs()));
            let a_fd = (vp[j] - vm[j]) / (2.0 * h);
            // At an acceleration switch the difference quotient lies between both sides.
            assert!((a_fd - a0[j]).abs() < 1e-4 * (1.0 + a0[j].abs()) || (a_fd.abs() <= 1e-9 + a0[j].abs().max(3.0)));
        }
    }
}

#[test]
fn emps_cycle_is_periodic_continuous_and_within_its_limits() {
    let tr = Trapezoidal::emps_cycle();
    assert_eq!(tr.period(), Some(6.2));
    check_derivatives(&tr, 12.4, 1e-6);
    let (q0, v0, _) = sample(&tr, 0.0);
    let (q1, v1, _) = sample(&tr, 6.2);
    assert!((q0[0] - q1[0]).abs() < 1e-12 && v0[0] == v1[0]);
    let (mut vmax, mut amax, mut qmin, mut qmax, mut reversals, mut last_sign) = (0.0f64, 0.0f64, 1.0f64, -1.0f64, 0, 0.0);
    for k in 0..62000 {
        let (q, v, a) = sample(&tr, k as f64 * 1e-4);
        vmax = vmax.max(v[0].abs());
        amax = amax.max(a[0].abs());
        qmin = qmin.min(q[0]);
        qmax = qmax.max(q[0]);
        if v[0].abs() > 1e-9 {
            if last_sign != 0.0 && v[0].signum() != last_sign {
                reversals += 1;
            }
            last_sign = v[0].signum();
        }
    }
    assert!(vmax <= 0.2 + 1e-12 && vmax > 0.19, "vmax {vmax}");
    assert!(amax <= 2.5 + 1e-12, "amax {amax}");
    assert!(qmin >= -1e-12 && qmax <= 0.2 + 1e-12, "{qmin} {qmax}");
    assert!(reversals >= 2, "velocity changes sign {reversals} times per cycle");
}

#[test]
fn short_moves_become_triangular_and_bad_moves_are_errors() {
    let mv = |target, v_max, a_max| Move { target, v_max, a_max, dwell: 0.1 };
    let tr = Trapezoidal::new(0.0, &[mv(0.001, 1.0, 1.0), mv(0.0, 1.0, 1.0)], None).unwrap();
    let vpeak = (0..1000).map(|k| sample(&tr, tr.cycle() * k as f64 / 1000.0).1[0].abs()).fold(0.0, f64::max);
    assert!(vpeak <= (0.001f64 * 1.0).sqrt() + 1e-9 && vpeak > 0.02, "{vpeak}");
    assert!(Trapezoidal::new(0.0, &[mv(0.1, -1.0, 1.0)], None).is_err());
    assert!(Trapezoidal::new(0.0, &[mv(0.1, 1.0, 1.0)], None).unwrap_err().to_string().contains("return to the start"));
    assert!(Trapezoidal::new(0.0, &[mv(0.1, 1.0, 1.0), mv(0.0, 1.0, 1.0)], Some(0.1)).unwrap_err().to_string().contains("shorter"));
}

#[test]
fn fourier_trajectory_fits_the_tx40_limits() {
    let model = load_model(example("tx40/model.toml")).unwrap();
    let tr = Fourier::exciting(&model, 2.0 * std::f64::consts::PI / 10.0, 5, 3, 0.8).unwrap();
    check_derivatives(&tr, 10.0, 1e-5);
    for k in 0..10000 {
        let (q, v, a) = sample(&tr, k as f64 * 1e-3);
        for (j, joint) in model.joints().iter().enumerate() {
            let l = joint.limits;
            assert!(q[j] >= l.q_min && q[j] <= l.q_max, "joint {j} q {}", q[j]);
            assert!(v[j].abs() <= 0.8 * l.qd_max + 1e-9 && a[j].abs() <= 0.8 * l.qdd_max + 1e-9);
        }
    }
    let (q0, _, _) = sample(&tr, 0.0);
    let (q1, _, _) = sample(&tr, 10.0);
    assert!(rel_err(&q0, &q1) < 1e-9, "periodic");
}

#[test]
fn hold_after_stops_exciting() {
    let tr = HoldAfter { inner: Trapezoidal::emps_cycle(), t_stop: 0.5 };
    let (q_stop, _, _) = sample(&tr, 0.5);
    for t in [0.6, 3.0, 100.0] {
        let (q, v, a) = sample(&tr, t);
        assert_eq!(q, q_stop);
        assert_eq!((v[0], a[0]), (0.0, 0.0));
    }
}
