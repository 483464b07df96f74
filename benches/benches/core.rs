//! Core family: one call of each hot path on the Sawyer, the MR UR5 and random chains of 3, 6,
//! 12 and 16 revolute joints. One `Data` per robot, reused (the path callers use; no allocation),
//! inputs cycled over `N_INPUTS` seeded samples and passed through `black_box`.
//!
//! Bench ids are `<op>/<robot>`, e.g. `rnea/sawyer`, `mass_matrix/chain16`. Run with
//! `cargo bench -p poe-benches --bench core` (append `-- <regex>` to filter). Figures, machine
//! and versions: `benches/README.md`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use poe_benches::{Cycle, N_INPUTS, SEED, State, core_robots, states};
use poe_core::{Data, Environment, Model};
use std::hint::black_box;

/// Registers `op/<robot>` for every core robot; `f` is one timed call.
fn family(c: &mut Criterion, op: &str, mut f: impl FnMut(&Model, &mut Data, &State)) {
    let mut g = c.benchmark_group(op);
    for r in core_robots() {
        let inputs = states(&r.model, N_INPUTS, SEED);
        let mut data = Data::new(&r.model);
        let mut cyc = Cycle::new(&inputs);
        g.bench_function(BenchmarkId::from_parameter(&r.name), |b| {
            b.iter(|| f(&r.model, &mut data, black_box(cyc.next())))
        });
    }
    g.finish();
}

fn core(c: &mut Criterion) {
    let env = Environment::default();
    family(c, "fk_tool", |m, d, s| {
        black_box(m.fk_space(d, black_box(s.q())).unwrap());
    });
    family(c, "fk_all", |m, d, s| {
        m.fk_all(d, black_box(s.q())).unwrap();
        black_box(d.frame_poses());
    });
    family(c, "jacobian_space", |m, d, s| {
        black_box(m.jacobian_space(d, black_box(s.q())).unwrap());
    });
    family(c, "jacobian_body", |m, d, s| {
        black_box(m.jacobian_body(d, black_box(s.q())).unwrap());
    });
    family(c, "rnea", |m, d, s| {
        black_box(m.rnea(d, s.q(), s.qd(), s.qdd(), black_box(&env)).unwrap());
    });
    family(c, "mass_matrix", |m, d, s| {
        black_box(m.mass_matrix(d, black_box(s.q())).unwrap());
    });
    family(c, "forward_dynamics", |m, d, s| {
        black_box(m.forward_dynamics(d, s.q(), s.qd(), s.tau(), black_box(&env)).unwrap());
    });
    family(c, "rk4_step", |m, d, s| {
        let (mut q, mut qd) = (s.q, s.qd);
        let n = m.dof();
        m.rk4_step(d, &mut q[..n], &mut qd[..n], s.tau(), black_box(&env), 1e-3).unwrap();
        black_box((&q, &qd));
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(poe_benches::WARM_UP)
        .measurement_time(poe_benches::MEASUREMENT);
    targets = core
}
criterion_main!(benches);
