//! The hot paths never touch the heap: run them under a counting global allocator.

mod common;
use common::{Rng, random_chain, random_tree};
use poe_core::{Data, Environment, Model, robots};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count<R>(f: impl FnOnce() -> R) -> (usize, R) {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    COUNTING.with(|c| c.set(true));
    let r = f();
    COUNTING.with(|c| c.set(false));
    (ALLOCATIONS.load(Ordering::SeqCst) - before, r)
}

fn exercise(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64]) -> f64 {
    let env = Environment { friction: 0.05, ..Environment::default() };
    let mut acc = 0.0;
    acc += model.fk_space(data, q).unwrap().translation.x;
    acc += model.fk_body(q).unwrap().translation.y;
    model.fk_all(data, q).unwrap();
    acc += data.frame_poses()[0].translation.z;
    acc += model.jacobian_space(data, q).unwrap()[(0, 0)];
    acc += model.jacobian_body(data, q).unwrap()[(1, 0)];
    acc += model.jacobian_dot_space(data, q, qd).unwrap()[(2, 0)];
    acc += model.jacobian_dot_body(data, q, qd).unwrap()[(3, 0)];
    acc += model.rnea(data, q, qd, qdd, &env).unwrap()[0];
    acc += model.bias(data, q, qd, &env).unwrap()[0];
    acc += model.gravity_torques(data, q, &env.gravity).unwrap()[0];
    acc += model.mass_matrix(data, q).unwrap()[(0, 0)];
    acc += model.forward_dynamics(data, q, qd, qdd, &env).unwrap()[0];
    let (mut qs, mut vs) = ([0.0; poe_core::MAX_DOF], [0.0; poe_core::MAX_DOF]);
    let n = model.dof();
    qs[..n].copy_from_slice(q);
    vs[..n].copy_from_slice(qd);
    model.rk4_step(data, &mut qs[..n], &mut vs[..n], qdd, &env, 0.01).unwrap();
    model.semi_implicit_euler_step(data, &mut qs[..n], &mut vs[..n], qdd, &env, 0.01).unwrap();
    acc += model.energy(data, q, qd, &env.gravity).unwrap().0;
    let mut all = [0.0; poe_core::MAX_JOINTS];
    model.expand_positions(q, &mut all[..model.joint_count()]).unwrap();
    model.jacobian_space(data, q).unwrap();
    acc += model.point_jacobian_column(data, 0, model.joint_count(), &nalgebra::Vector3::new(0.1, 0.2, 0.3)).x;
    acc += all[0];
    // Batches of 5 configurations (a full lane set and one more), into caller-owned buffers.
    let mut poses = [poe_core::Pose::IDENTITY; 5];
    let (mut q5, mut v5, mut a5) =
        ([0.0; 5 * poe_core::MAX_DOF], [0.0; 5 * poe_core::MAX_DOF], [0.0; 5 * poe_core::MAX_DOF]);
    for k in 0..5 {
        q5[k * n..(k + 1) * n].copy_from_slice(q);
        v5[k * n..(k + 1) * n].copy_from_slice(qd);
        a5[k * n..(k + 1) * n].copy_from_slice(qdd);
    }
    let (q5, v5, a5) = (&q5[..5 * n], &v5[..5 * n], &a5[..5 * n]);
    model.fk_batch(q5, &mut poses).unwrap();
    let mut big = [0.0; 5 * poe_core::MAX_DOF * poe_core::MAX_DOF];
    model.jacobian_batch(q5, &mut big[..5 * 6 * n]).unwrap();
    model.mass_matrix_batch(q5, &mut big[..5 * n * n]).unwrap();
    model.rnea_batch(q5, v5, a5, &env, &mut big[..5 * n]).unwrap();
    acc += poses[4].translation.x + big[0];
    // Error paths do not allocate either.
    assert!(model.rnea(data, &q[..n - 1], qd, qdd, &env).is_err());
    acc + qs[0]
}

#[test]
fn hot_paths_do_not_allocate() {
    let mut rng = Rng(1);
    // A tree with mimic joints on and off the tool's path, and the largest tree: 32 joints, 16 DoF.
    let (tree, _) =
        random_tree(&mut rng, &[0, 1, 2, 2, 3, 5, 1, 7], |i| i == 4, &[(3, 2, -1.0, 0.05), (7, 1, 0.6, 0.0)], 6);
    let parents: Vec<usize> = (0..poe_core::MAX_JOINTS).map(|i| if i % 2 == 1 { i } else { i / 2 }).collect();
    let mimics: Vec<(usize, usize, f64, f64)> = (16..poe_core::MAX_JOINTS).map(|i| (i, i - 16, 0.5, 0.1)).collect();
    let (big, _) = random_tree(&mut rng, &parents, |i| i % 7 == 3, &mimics, poe_core::MAX_JOINTS);
    assert_eq!((big.dof(), big.joint_count()), (poe_core::MAX_DOF, poe_core::MAX_JOINTS));
    let models =
        [robots::sawyer(), random_chain(&mut rng, 16, |i| i % 5 == 2), random_chain(&mut rng, 1, |_| false), tree, big];
    for model in &models {
        let n = model.dof();
        let (q, qd, qdd) = (rng.vec(n, -2.0, 2.0), rng.vec(n, -1.0, 1.0), rng.vec(n, -1.0, 1.0));
        let mut data = Data::new(model);
        let (allocations, acc) = count(|| exercise(model, &mut data, &q, &qd, &qdd));
        assert!(acc.is_finite());
        assert_eq!(allocations, 0, "{n}-DoF chain: {allocations} heap allocations on the hot paths");
    }
    // The counter works: a Vec allocates.
    let (allocations, v) = count(|| vec![1.0f64; 8]);
    assert_eq!(v.len(), 8);
    assert!(allocations >= 1);
}
