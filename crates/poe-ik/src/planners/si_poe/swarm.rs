//! The swarm at one waypoint (§5.2, Fig. 5.3): initial particles about the previous solution and
//! the constricted update law of Eq. 5.11–5.13 ([`crate::pso`]), evaluated in parallel
//! deterministically.

use super::options::Init;
use super::planner::{Joints, Planner, Waypoint, stream};
use crate::pso::Law;
use crate::rng::SplitMix64;
use poe_core::{Data, MAX_DOF};
use rayon::prelude::*;

#[derive(Clone)]
pub(super) struct Particle {
    pub(super) x: Joints,
    pub(super) v: Joints,
    pub(super) pb: Joints,
    pub(super) f: f64,
    pub(super) pb_f: f64,
    pub(super) rng: SplitMix64,
}

pub(super) struct SwarmOutcome {
    pub(super) gb: Joints,
    pub(super) gb_f: f64,
    pub(super) iterations: usize,
    pub(super) evaluations: usize,
    /// Distinct personal bests, best first (GB first).
    pub(super) ranked: Vec<(Joints, f64)>,
}

impl Planner<'_> {
    /// Applies `f` to every particle, in parallel chunks when enabled. Each particle's result
    /// depends only on its own state and the shared read-only inputs.
    pub(super) fn for_each_particle(
        &self,
        particles: &mut [Particle],
        f: impl Fn(&mut Data, &mut Particle) + Sync + Send,
    ) {
        let threads = rayon::current_num_threads();
        if !self.opts.parallel || particles.len() < self.opts.parallel_min_particles.max(2) || threads < 2 {
            let mut d = self.pool.take();
            for p in particles.iter_mut() {
                f(&mut d, p);
            }
            self.pool.give(d);
            return;
        }
        let size = particles.len().div_ceil(threads);
        particles.par_chunks_mut(size).for_each(|chunk| {
            let mut d = self.pool.take();
            for p in chunk.iter_mut() {
                f(&mut d, p);
            }
            self.pool.give(d);
        });
    }

    pub(super) fn clamp(&self, wp: &Waypoint, x: &mut Joints, v: Option<&mut Joints>) {
        let mut v = v;
        for i in 0..self.n {
            let c = x[i].clamp(wp.lower[i], wp.upper[i]);
            if c != x[i] {
                x[i] = c;
                if let Some(v) = v.as_deref_mut() {
                    v[i] = 0.0;
                }
            }
        }
    }

    /// PSO at one waypoint (§5.2): initial swarm about `prev` plus `extra` particles, then the
    /// update law until the goal or the iteration cap.
    pub(super) fn swarm(
        &self,
        k: usize,
        attempt: usize,
        wp: &Waypoint,
        prev: &Joints,
        extra: &[Joints],
    ) -> SwarmOutcome {
        let n = self.n;
        let o = self.opts;
        let count = self.particles + extra.len();
        let mut particles: Vec<Particle> = (0..count)
            .map(|i| {
                let mut rng = stream(o.seed, k, attempt, i);
                let mut x = *prev;
                if i >= self.particles {
                    x = extra[i - self.particles];
                } else {
                    match o.init {
                        Init::Structured => {
                            if (1..=n).contains(&i) {
                                x[i - 1] += o.structured_offset;
                            } else if (n + 1..=2 * n).contains(&i) {
                                x[i - n - 1] -= o.structured_offset;
                            } else if i > 2 * n {
                                for j in 0..n {
                                    x[j] += rng.sym(o.structured_offset);
                                }
                            }
                        }
                        Init::Random => {
                            for j in 0..n {
                                x[j] += rng.sym(o.random_offset);
                            }
                        }
                    }
                }
                let mut v = [0.0; MAX_DOF];
                for j in 0..n {
                    v[j] = rng.sym(o.initial_velocity);
                }
                self.clamp(wp, &mut x, None);
                Particle { x, v, pb: x, f: f64::INFINITY, pb_f: f64::INFINITY, rng }
            })
            .collect();
        self.for_each_particle(&mut particles, |data, p| {
            p.f = self.evaluate(data, wp, &p.x).f;
            p.pb_f = p.f;
        });
        let mut evaluations = count;
        let (mut gb, mut gb_f) = (particles[0].pb, particles[0].pb_f);
        let reduce = |particles: &[Particle], gb: &mut Joints, gb_f: &mut f64| {
            for p in particles {
                if p.pb_f < *gb_f {
                    *gb_f = p.pb_f;
                    *gb = p.pb;
                }
            }
        };
        reduce(&particles, &mut gb, &mut gb_f);
        let mut iterations = 0;
        while iterations < o.max_iterations && !(gb_f < o.fitness_goal) {
            iterations += 1;
            let g = gb;
            let law = Law { kappa: self.kappa, inertia: o.inertia, c1: o.c1, c2: o.c2 };
            let per_joint = o.random_per_joint;
            self.for_each_particle(&mut particles, |data, p| {
                let (mut r1, mut r2) = (p.rng.unit(), p.rng.unit());
                for j in 0..n {
                    if per_joint && j > 0 {
                        (r1, r2) = (p.rng.unit(), p.rng.unit());
                    }
                    p.v[j] = law.velocity(p.v[j], p.x[j], p.pb[j], g[j], r1, r2);
                    p.x[j] += p.v[j];
                }
                let (mut x, mut v) = (p.x, p.v);
                self.clamp(wp, &mut x, Some(&mut v));
                p.x = x;
                p.v = v;
                p.f = self.evaluate(data, wp, &p.x).f;
                if p.f < p.pb_f {
                    p.pb_f = p.f;
                    p.pb = p.x;
                }
            });
            evaluations += count;
            reduce(&particles, &mut gb, &mut gb_f);
        }
        let mut ranked: Vec<(Joints, f64)> = Vec::with_capacity(count + 1);
        ranked.push((gb, gb_f));
        let mut order: Vec<usize> = (0..count).collect();
        order.sort_by(|&a, &b| particles[a].pb_f.total_cmp(&particles[b].pb_f).then(a.cmp(&b)));
        for i in order {
            let p = &particles[i];
            if ranked.iter().all(|(q, _)| (0..n).any(|j| (q[j] - p.pb[j]).abs() > 1e-6)) {
                ranked.push((p.pb, p.pb_f));
            }
        }
        SwarmOutcome { gb, gb_f, iterations, evaluations, ranked }
    }
}
