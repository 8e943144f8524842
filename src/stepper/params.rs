//! Generalized-α parameters from the spectral radius ρ_b (paper Eq. 3, 5; NUMERICS §1).
//!
//! `α_m = (2ρ_b − 1)/(ρ_b + 1)`, `α_f = 1/2`, `γ = 1/2 − α_m + α_f`,
//! `β = (5 − 3ρ_b)/((1 + ρ_b)²(2 − ρ_b)) − (1 − α_f)γ`. The transcription's Eq. 5b lacks the
//! square on `(1 + ρ_b)`; with it the one-pass scheme is exactly Hulbert & Chung's explicit
//! generalized-α (NUMERICS §1).

/// The four parameters of one generalized-α scheme.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GenAlphaParams {
    /// Spectral radius ρ_b it was built from.
    pub rho_b: f64,
    /// α_m.
    pub alpha_m: f64,
    /// α_f (1/2 for the paper's mid-point scheme).
    pub alpha_f: f64,
    /// Newmark γ.
    pub gamma: f64,
    /// Newmark β.
    pub beta: f64,
}

impl GenAlphaParams {
    /// The paper's mid-point scheme (α_f = 1/2), NUMERICS §1.
    pub fn midpoint(rho_b: f64) -> Self {
        let alpha_m = (2.0 * rho_b - 1.0) / (rho_b + 1.0);
        let alpha_f = 0.5;
        let gamma = 0.5 - alpha_m + alpha_f;
        let beta =
            (5.0 - 3.0 * rho_b) / ((1.0 + rho_b).powi(2) * (2.0 - rho_b)) - (1.0 - alpha_f) * gamma;
        GenAlphaParams {
            rho_b,
            alpha_m,
            alpha_f,
            gamma,
            beta,
        }
    }

    /// Chung & Hulbert's implicit generalized-α (NUMERICS §2, last paragraph):
    /// `α_f = ρ_b/(1 + ρ_b)`, `β = (1 − α_m + α_f)²/4`, high-frequency spectral radius ρ_b.
    pub fn chung_hulbert(rho_b: f64) -> Self {
        let alpha_m = (2.0 * rho_b - 1.0) / (rho_b + 1.0);
        let alpha_f = rho_b / (1.0 + rho_b);
        let gamma = 0.5 - alpha_m + alpha_f;
        let beta = 0.25 * (1.0 - alpha_m + alpha_f).powi(2);
        GenAlphaParams {
            rho_b,
            alpha_m,
            alpha_f,
            gamma,
            beta,
        }
    }

    /// One-pass stability limit Ω_s = ω·dt (NUMERICS §2): `Ω_s² = 12(1+ρ)(2−ρ)/(10 − 5ρ + ρ²)`.
    pub fn one_pass_stability_limit(&self) -> f64 {
        let r = self.rho_b;
        (12.0 * (1.0 + r) * (2.0 - r) / (10.0 - 5.0 * r + r * r)).sqrt()
    }

    /// Ω_b, where the one-pass roots meet at −ρ_b: `(1+ρ)√(2−ρ)` (NUMERICS §2).
    pub fn one_pass_bifurcation(&self) -> f64 {
        (1.0 + self.rho_b) * (2.0 - self.rho_b).sqrt()
    }

    /// Fixed-point limit of the converged corrector, `Ω_iter = √(2(1−α_m)/β)` (NUMERICS §2).
    pub fn fixed_point_limit(&self) -> f64 {
        (2.0 * (1.0 - self.alpha_m) / self.beta).sqrt()
    }

    /// Drag damping factor of the iteration mass, `c_v = (1 − α_f)γ·dt/(1 − α_m)` (NUMERICS §3).
    pub fn damping_factor(&self, dt: f64) -> f64 {
        (1.0 - self.alpha_f) * self.gamma * dt / (1.0 - self.alpha_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::approx_constant)] // 1.4142 is NUMERICS' tabulated Ω_b(0), not √2 by intent
    fn reference_limits_of_numerics_table() {
        let table = [
            (0.0, 1.5492, 1.4142, 1.6330),
            (0.5, 1.8665, 1.8371, 1.9298),
            (0.9, 1.9937, 1.9927, 1.9991),
            (1.0, 2.0, 2.0, 2.0),
        ];
        for (rho, s, b, it) in table {
            let p = GenAlphaParams::midpoint(rho);
            assert!((p.one_pass_stability_limit() - s).abs() < 1e-4);
            assert!((p.one_pass_bifurcation() - b).abs() < 1e-4);
            assert!((p.fixed_point_limit() - it).abs() < 1e-4);
        }
    }
}
