//! Particle swarm optimisation: the one update law and constriction factor that SI-PoE (ch. 5,
//! Eq. 5.11–5.13, over joint angles) and the CSA fit (ch. 4, Eq. 4.13–4.15, over three angles)
//! share.
//!
//! v ← κ[ω v + c₁r₁(PB − x) + c₂r₂(GB − x)],  x ← x + v, with Clerc's constriction
//! κ = 2/|2 − φ − √(φ² − 4φ)|, φ = c₁ + c₂ > 4 (Table 5.2 / §4.2: ω = 1, c₁ = 2, c₂ = 2.5, κ = 0.5).

/// Clerc's constriction factor κ = 2/|2 − φ − √(φ² − 4φ)| with φ = c1 + c2 (Eq. 5.13); `None`
/// unless φ > 4. Table 5.2: c1 = 2, c2 = 2.5 → φ = 4.5, κ = 0.5.
///
/// ```
/// assert_eq!(poe_ik::pso::constriction(2.0, 2.5), Some(0.5));
/// assert_eq!(poe_ik::pso::constriction(2.0, 2.0), None);
/// ```
pub fn constriction(c1: f64, c2: f64) -> Option<f64> {
    let phi = c1 + c2;
    (phi > 4.0 && phi.is_finite()).then(|| 2.0 / (2.0 - phi - (phi * phi - 4.0 * phi).sqrt()).abs())
}

/// The coefficients of the update law: constriction κ, inertia ω, cognitive c₁, social c₂.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Law {
    /// κ (Eq. 4.15 / 5.13, or 1 without constriction).
    pub kappa: f64,
    /// ω.
    pub inertia: f64,
    /// c₁.
    pub c1: f64,
    /// c₂.
    pub c2: f64,
}

impl Law {
    /// One coordinate of one particle: the new velocity
    /// v' = κ[ω v + c₁r₁(pb − x) + c₂r₂(gb − x)] (Eq. 4.13 / 5.11); the caller then moves
    /// x ← x + v' (Eq. 4.14 / 5.12). `r1`, `r2` ∈ [0, 1] are the random factors of this
    /// coordinate.
    ///
    /// ```
    /// let law = poe_ik::pso::Law { kappa: 0.5, inertia: 1.0, c1: 2.0, c2: 2.5 };
    /// // From x = 0 at rest with PB = 1, GB = 2 and r1 = r2 = 1: 0.5·(2·1 + 2.5·2) = 3.5.
    /// assert_eq!(law.velocity(0.0, 0.0, 1.0, 2.0, 1.0, 1.0), 3.5);
    /// ```
    #[inline(always)]
    pub fn velocity(&self, v: f64, x: f64, pb: f64, gb: f64, r1: f64, r2: f64) -> f64 {
        self.kappa * (self.inertia * v + self.c1 * r1 * (pb - x) + self.c2 * r2 * (gb - x))
    }
}
