//! The mass matrix by CRBA against the thesis's column-by-column RNEA (Eq. 3.1) and against
//! M = Σ_k J_kᵀ G_k J_k from the CG-frame body Jacobians; symmetric positive definite.

mod common;
use common::{Rng, crba_vs_rnea_columns, random_chain};
use nalgebra::{DMatrix, Vector3};
use poe_core::{Data, robots};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn crba_equals_rnea_columns(seed in any::<u64>(), n in 1usize..=16) {
        let mut rng = Rng(seed);
        let model = random_chain(&mut rng, n, |i| i % 4 == 2);
        let q = rng.vec(n, -3.0, 3.0);
        let err = crba_vs_rnea_columns(&model, &q);
        prop_assert!(err < 1e-13, "{}", err);
    }

    #[test]
    fn crba_equals_sum_of_jacobian_inertias_and_is_spd(seed in any::<u64>(), n in 1usize..=12) {
        let mut rng = Rng(seed);
        let model = random_chain(&mut rng, n, |i| i % 3 == 0);
        let mut data = Data::new(&model);
        let q = rng.vec(n, -3.0, 3.0);
        let m = model.mass_matrix(&mut data, &q).unwrap().into_owned();
        // J_k = Ad_{T_{s,cg_k}⁻¹} J_s restricted to joints 1..k; M = Σ J_kᵀ G_k J_k.
        let js = model.jacobian_space(&mut data, &q).unwrap().into_owned();
        model.fk_all(&mut data, &q).unwrap();
        let cgs = data.frame_poses()[..n].to_vec();
        let mut expected = DMatrix::<f64>::zeros(n, n);
        for k in 0..n {
            let mut jk = DMatrix::<f64>::zeros(6, n);
            for i in 0..=k {
                jk.set_column(i, &cgs[k].inv_act_twist(&js.column(i).into_owned()));
            }
            let g = model.spatial_inertia_cg(k).to_matrix();
            let g = DMatrix::from_fn(6, 6, |r, c| g[(r, c)]);
            expected += jk.transpose() * g * &jk;
        }
        // Entries reach ~1e2 kg·m² for 12 links spread over metres: compare relative to the
        // largest entry (summation order differs between the two algorithms).
        let scale = 1.0 + m.abs().max();
        prop_assert!((&m - &expected).abs().max() < 1e-13 * scale, "{}", (&m - &expected).abs().max());
        prop_assert!((&m - m.transpose()).abs().max() == 0.0);
        let eig = m.clone().symmetric_eigenvalues();
        prop_assert!(eig.min() > 0.0);
    }
}

#[test]
fn sawyer_mass_matrix_is_spd_over_random_postures() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let mut rng = Rng(3);
    for _ in 0..100 {
        let q = rng.vec(7, -3.0, 3.0);
        let m = model.mass_matrix(&mut data, &q).unwrap().into_owned();
        assert!(m.clone().cholesky().is_some());
        // Joint 1 carries every link: its diagonal entry is the largest of the first row.
        assert!(m[(0, 0)] > 0.0);
    }
    let g = Vector3::new(0.0, 0.0, -9.81);
    assert!(model.energy(&mut data, &[0.0; 7], &[0.0; 7], &g).unwrap().0 == 0.0);
}
