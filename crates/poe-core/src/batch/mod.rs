//! Batches: FK, space Jacobian, RNEA and mass matrix of N configurations in one call, eight
//! configurations per lane set ([`crate::lanes::F8`], structure of arrays), on the CPU's vector
//! units.
//!
//! ```
//! use poe_core::{Pose, robots};
//! let model = robots::sawyer();
//! let q = [0.1; 7 * 10]; // 10 configurations, row-major (N, n)
//! let mut poses = [Pose::IDENTITY; 10];
//! model.fk_batch(&q, &mut poses).unwrap();
//! let mut data = poe_core::Data::new(&model);
//! let one = model.fk_space(&mut data, &q[..7]).unwrap();
//! assert!((poses[9].translation - one.translation).norm() < 1e-14);
//! ```
//!
//! **Layout.** Inputs are row-major (N, n) slices (configuration k is `q[k·n..(k+1)·n]`);
//! outputs are row-major too: poses (N), Jacobians (N, 6, n) with rows (ω, v), torques (N, n),
//! mass matrices (N, n, n) — the layout of a C-contiguous NumPy array, so the wheel's (N, n)
//! calls write straight into theirs.
//!
//! **Contract.** Each result equals the scalar call's ([`Model::fk_space`],
//! [`Model::jacobian_space`], [`Model::rnea`], [`Model::mass_matrix`]) to 1e-14 relative to the
//! largest entry of that result (tests check it on trees, mimic joints and prismatic joints): the
//! lanes run the same formulas in the same order, the same branch-free sin/cos, no FMA. And the
//! bits of a result depend only on its own configuration — not on N, on its position in the
//! batch or on the other configurations in its lane set — so they are identical from run to run
//! and between the AVX-512, the AVX2 and the baseline code on one machine (a test compares
//! them).
//!
//! **Dispatch.** Each kernel is compiled three times: for the build's baseline target (SSE2 on
//! x86-64) and inside `#[target_feature(enable = "avx2")]` and `#[target_feature(enable =
//! "avx512f")]` functions; `is_x86_feature_detected!` picks the widest one per call (with `std`;
//! without it the baseline runs). A lane set is one AVX-512 register, two AVX2 or four SSE2
//! ones. The wheel is an abi3 build for baseline x86-64 and still gets AVX-512 or AVX2 where the
//! CPU has them; [`Model::fk_batch_with`] and its siblings take a narrower path on request (on
//! CPUs that lower their clock for 512-bit work, for instance).
//!
//! **Cost.** No heap allocation; the scratch (per-joint lane poses, twists, inertias, at most ≈ 70 KiB
//! for [`crate::MAX_JOINTS`] joints) lives on the stack of the call. Trees and mimic joints run
//! in the same kernels (the tree's structure is the same in every lane).

mod crba;
mod fk;
mod jacobian;
mod rnea;

use crate::error::{Error, Result, first_non_finite};
use crate::lanes::{F8, LANES};
use crate::model::{MAX_JOINTS, Model};
use crate::rnea::Environment;
use crate::se3::Pose;

/// Which code the batch kernels run on this machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Simd {
    /// The build's baseline target (SSE2 on x86-64, NEON on aarch64).
    Baseline,
    /// x86-64 AVX2, detected at run time.
    Avx2,
    /// x86-64 AVX-512F, detected at run time.
    Avx512,
}

/// The code the batch calls take on this CPU.
pub fn simd() -> Simd {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return Simd::Avx512;
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            return Simd::Avx2;
        }
    }
    Simd::Baseline
}

/// `fn $name(args) -> R` runs `$inner(args)` compiled for AVX-512F or AVX2 when [`simd`] (or the
/// caller's `force`) says so, else the same code for the baseline target; with a second path,
/// the AVX-512 build runs that one instead.
macro_rules! multiversion {
    ($name:ident => $inner:path; ($($arg:ident : $ty:ty),*) $(-> $ret:ty)?) => {
        multiversion!($name => $inner, $inner; ($($arg: $ty),*) $(-> $ret)?);
    };
    ($name:ident => $inner:path, $inner512:path; ($($arg:ident : $ty:ty),*) $(-> $ret:ty)?) => {
        fn $name(simd: Simd, $($arg: $ty),*) $(-> $ret)? {
            #[cfg(all(feature = "std", target_arch = "x86_64"))]
            {
                #[target_feature(enable = "avx2")]
                fn avx2($($arg: $ty),*) $(-> $ret)? {
                    $inner($($arg),*)
                }
                #[target_feature(enable = "avx512f")]
                fn avx512($($arg: $ty),*) $(-> $ret)? {
                    $inner512($($arg),*)
                }
                if simd == Simd::Avx512 && std::arch::is_x86_feature_detected!("avx512f") {
                    // SAFETY: the CPU has AVX-512F (checked on the line above).
                    return unsafe { avx512($($arg),*) };
                }
                if simd != Simd::Baseline && std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU has AVX2 (checked on the line above).
                    return unsafe { avx2($($arg),*) };
                }
            }
            let _ = simd;
            $inner($($arg),*)
        }
    };
}

multiversion!(fk_run => fk::fk_all_chunks::<false>, fk::fk_all_chunks::<true>; (m: &Model, q: &[f64], out: &mut [Pose]));
multiversion!(jacobian_run => jacobian::jacobian_all_chunks; (m: &Model, q: &[f64], out: &mut [f64]));
multiversion!(rnea_run => rnea::rnea_all_chunks; (m: &Model, q: &[f64], qd: &[f64], qdd: &[f64], env: &Environment, out: &mut [f64]));
multiversion!(crba_run => crba::crba_all_chunks; (m: &Model, q: &[f64], out: &mut [f64]));
// The input and output checks of a batch are long enough for the wider vectors to pay.
multiversion!(scan_finite => first_non_finite; (x: &[f64]) -> Option<usize>);

/// The expanded joint values θ_full (positions with mimic offsets, or rates) of the lane set
/// starting at configuration `k0`, lanes past the end repeating the last configuration.
#[inline(always)]
pub(crate) fn load_lanes(m: &Model, x: &[f64], k0: usize, positions: bool, out: &mut [F8; MAX_JOINTS]) {
    let n = m.dof();
    if m.serial {
        // θ_full = θ.
        transpose_lanes(x, n, k0, out);
        return;
    }
    let count = x.len() / n;
    for l in 0..LANES {
        let k = (k0 + l).min(count - 1);
        let row = &x[k * n..(k + 1) * n];
        for i in 0..m.joint_count() {
            out[i].0[l] = m.expand_one(row, i, positions);
        }
    }
}

/// The rows of `x` (row-major, `n` per row) as given, lane `l` holding configuration `k0 + l`
/// and lanes past the end repeating the last one: a plain transpose into `out[..n]`.
#[inline(always)]
pub(crate) fn transpose_lanes(x: &[f64], n: usize, k0: usize, out: &mut [F8; MAX_JOINTS]) {
    let count = x.len() / n;
    if k0 + LANES <= count {
        // A whole lane set: each lane vector built from eight loads in registers (no per-lane
        // clamp, no scalar stores read back as a vector).
        let rows: [&[f64]; LANES] = core::array::from_fn(|l| &x[(k0 + l) * n..(k0 + l + 1) * n]);
        for (i, o) in out[..n].iter_mut().enumerate() {
            *o = F8(core::array::from_fn(|l| rows[l][i]));
        }
        return;
    }
    for l in 0..LANES {
        let k = (k0 + l).min(count - 1);
        let row = &x[k * n..(k + 1) * n];
        for i in 0..n {
            out[i].0[l] = row[i];
        }
    }
}

/// Checks a row-major (N, n) input: a whole number of rows, all finite; returns N.
fn check_rows(simd: Simd, what: &'static str, x: &[f64], n: usize) -> Result<usize> {
    if !x.len().is_multiple_of(n) {
        return Err(Error::SizeMismatch { what, expected: (x.len() / n + 1) * n, got: x.len() });
    }
    if let Some(index) = scan_finite(simd, x) {
        return Err(Error::NonFinite { what, index });
    }
    Ok(x.len() / n)
}

fn check_out(what: &'static str, len: usize, expected: usize) -> Result<()> {
    if len != expected {
        return Err(Error::SizeMismatch { what, expected, got: len });
    }
    Ok(())
}

impl Model {
    /// Tool poses T_sb(θ_k) of N configurations (row-major `q`, N·n entries) into `out` (N):
    /// the batch form of [`Model::fk_space`] (module docs: layout, contract). Never allocates.
    ///
    /// # Errors
    /// [`Error::SizeMismatch`] when `q` is not a whole number of rows or `out` has not N poses;
    /// [`Error::NonFinite`] with the flat index into `q` of a NaN or ±∞.
    pub fn fk_batch(&self, q: &[f64], out: &mut [Pose]) -> Result<()> {
        self.fk_batch_with(simd(), q, out)
    }

    /// [`Model::fk_batch`] on the given code path ([`Simd::Avx512`] falls back to AVX2, and
    /// AVX2 to the baseline, when the CPU lacks them): for tests and benchmarks that compare the two.
    pub fn fk_batch_with(&self, simd: Simd, q: &[f64], out: &mut [Pose]) -> Result<()> {
        let count = check_rows(simd, "joint positions (batch)", q, self.n)?;
        check_out("batch poses", out.len(), count)?;
        if count > 0 {
            fk_run(simd, self, q, out);
        }
        Ok(())
    }

    /// Space Jacobians J_s(θ_k) of N configurations into `out`, row-major (N, 6, n), rows
    /// (ω, v): the batch form of [`Model::jacobian_space`]. Never allocates.
    ///
    /// # Errors
    /// As [`Model::fk_batch`]; `out` must have N·6·n entries.
    pub fn jacobian_batch(&self, q: &[f64], out: &mut [f64]) -> Result<()> {
        self.jacobian_batch_with(simd(), q, out)
    }

    /// [`Model::jacobian_batch`] on the given code path.
    pub fn jacobian_batch_with(&self, simd: Simd, q: &[f64], out: &mut [f64]) -> Result<()> {
        let count = check_rows(simd, "joint positions (batch)", q, self.n)?;
        check_out("batch Jacobians", out.len(), count * 6 * self.n)?;
        if count > 0 {
            jacobian_run(simd, self, q, out);
        }
        Ok(())
    }

    /// Inverse dynamics τ_k = RNEA(θ_k, θ̇_k, θ̈_k) of N states into `out` (N, n): the batch
    /// form of [`Model::rnea`], one environment for all. Never allocates.
    ///
    /// # Errors
    /// As [`Model::fk_batch`] for each input (all N·n); [`Error::NonFiniteResult`] when finite
    /// inputs overflow; the model's dynamics check as [`Model::rnea`].
    pub fn rnea_batch(&self, q: &[f64], qd: &[f64], qdd: &[f64], env: &Environment, out: &mut [f64]) -> Result<()> {
        self.rnea_batch_with(simd(), q, qd, qdd, env, out)
    }

    /// [`Model::rnea_batch`] on the given code path.
    pub fn rnea_batch_with(
        &self,
        simd: Simd,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        env: &Environment,
        out: &mut [f64],
    ) -> Result<()> {
        self.check_dynamics()?;
        let count = check_rows(simd, "joint positions (batch)", q, self.n)?;
        check_out("joint velocities (batch)", check_rows(simd, "joint velocities (batch)", qd, self.n)?, count)?;
        check_out("joint accelerations (batch)", check_rows(simd, "joint accelerations (batch)", qdd, self.n)?, count)?;
        env.check()?;
        check_out("batch torques", out.len(), count * self.n)?;
        if count > 0 {
            rnea_run(simd, self, q, qd, qdd, env, out);
        }
        match scan_finite(simd, out) {
            Some(index) => Err(Error::NonFiniteResult { what: "joint torques (batch)", index }),
            None => Ok(()),
        }
    }

    /// Mass matrices M(θ_k) of N configurations into `out`, row-major (N, n, n): the batch form
    /// of [`Model::mass_matrix`]. Never allocates.
    ///
    /// # Errors
    /// As [`Model::fk_batch`]; `out` must have N·n·n entries.
    pub fn mass_matrix_batch(&self, q: &[f64], out: &mut [f64]) -> Result<()> {
        self.mass_matrix_batch_with(simd(), q, out)
    }

    /// [`Model::mass_matrix_batch`] on the given code path.
    pub fn mass_matrix_batch_with(&self, simd: Simd, q: &[f64], out: &mut [f64]) -> Result<()> {
        self.check_dynamics()?;
        let count = check_rows(simd, "joint positions (batch)", q, self.n)?;
        check_out("batch mass matrices", out.len(), count * self.n * self.n)?;
        if count > 0 {
            crba_run(simd, self, q, out);
        }
        Ok(())
    }
}
