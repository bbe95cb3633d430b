//! The real-time kernels allocate nothing once the workspace exists (a counting allocator).

use idim::dynamics::*;
use idim::model::example_model;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, s: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(p, l, s) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn dynamics_kernels_do_not_allocate() {
    let model = example_model("tx40").unwrap().unwrap();
    let n = model.dof();
    let mut d = Data::new(&model);
    let (q, qd, qdd) = (vec![0.3; n], vec![-0.2; n], vec![0.5; n]);
    let mut tau = vec![0.0; n];
    let mut reg = vec![0.0; n * model.n_std()];
    let mut acc = vec![0.0; n];
    let tau_in = vec![1.0; n];
    let before = ALLOCS.load(Ordering::SeqCst);
    for _ in 0..10 {
        rnea(&model, &mut d, &q, &qd, &qdd, Coulomb::Smooth { alpha: 100.0 }, &mut tau);
        regressor_into(&model, &mut d, &q, &qd, &qdd, Coulomb::Sign, &mut reg);
        mass_matrix(&model, &mut d, &q);
        gravity_torque(&model, &mut d, &q, &mut tau);
        nonlinear_effects(&model, &mut d, &q, &qd, Coulomb::Sign, &mut tau);
        forward_dynamics(&model, &mut d, &q, &qd, &tau_in, Coulomb::Sign, &mut acc).unwrap();
    }
    let after = ALLOCS.load(Ordering::SeqCst);
    assert_eq!(after - before, 0, "{} allocations in the kernels", after - before);
}

