//! Gravity: point mass or point mass + J2 (paper Eq. 12), with the energy- and
//! L_z-conserving discrete gradient of NUMERICS §5 in place of the paper's radial-only Eq. 13.
//!
//! The potential per unit mass is written in `q = r²` and `z`:
//! `V = −μ q^{-1/2} + K (3 z² q^{-5/2} − q^{-3/2})`, `K = μ J2 R²/2`.
//! Over a step from `x₀` to `x₁` the force per unit mass is `−∇̄V` with
//! `∇̄V = 2·∂̄_q V·x_m + ∂̄_z V·ẑ`, where `∂̄_q` and `∂̄_z` are symmetric difference quotients
//! (so that `∇̄V·(x₁ − x₀) = V(x₁) − V(x₀)` exactly) written in closed, cancellation-free form:
//! the central part's quotient is `μ/(r₀ r₁ (r₀ + r₁))` (NUMERICS §5). The force lies in the
//! plane of `x_m` and `ẑ`, so it exerts no torque about `z`: L_z is conserved too.

use crate::V3;
use crate::planet::Planet;
use nalgebra::Matrix3;

/// A gravity model: its potential, gradient and discrete gradient per unit mass.
pub trait Gravity: Sync {
    /// Potential per unit mass V(x) [J/kg].
    fn potential(&self, x: &V3) -> f64;
    /// Gradient ∇V(x) [m/s²] (the acceleration is its negative).
    fn gradient(&self, x: &V3) -> V3;
    /// Discrete gradient ∇̄V(x₀, x₁) with `∇̄V·(x₁ − x₀) = V(x₁) − V(x₀)`.
    fn discrete_gradient(&self, x0: &V3, x1: &V3) -> V3;
    /// Hessian ∇∇V(x) [1/s²] (the implicit mode's tangent).
    fn hessian(&self, x: &V3) -> Matrix3<f64>;
}

/// Central point-mass gravity.
#[derive(Debug, Clone, Copy)]
pub struct PointMass {
    /// μ [m³/s²].
    pub gm: f64,
}

impl Gravity for PointMass {
    #[inline]
    fn potential(&self, x: &V3) -> f64 {
        -self.gm / x.norm()
    }
    #[inline]
    fn gradient(&self, x: &V3) -> V3 {
        let r2 = x.norm_squared();
        (self.gm / (r2 * r2.sqrt())) * x
    }
    #[inline]
    fn discrete_gradient(&self, x0: &V3, x1: &V3) -> V3 {
        let (r0, r1) = (x0.norm(), x1.norm());
        let dq = self.gm / (r0 * r1 * (r0 + r1));
        (2.0 * dq) * (0.5 * (x0 + x1))
    }
    #[inline]
    fn hessian(&self, x: &V3) -> Matrix3<f64> {
        // ∇∇(−μ/r) = μ(I/r³ − 3 x xᵀ/r⁵).
        let r2 = x.norm_squared();
        let r3 = r2 * r2.sqrt();
        (self.gm / r3) * (Matrix3::identity() - (3.0 / r2) * x * x.transpose())
    }
}

/// Point mass plus the J2 zonal harmonic.
#[derive(Debug, Clone, Copy)]
pub struct J2 {
    /// μ [m³/s²].
    pub gm: f64,
    /// K = μ J2 R²/2 [m⁵/s²].
    pub k: f64,
}

impl J2 {
    /// From the planet's μ, J2 and reference radius.
    pub fn new(planet: &Planet) -> Self {
        let r = planet.j2_reference_radius;
        J2 {
            gm: planet.gm,
            k: 0.5 * planet.gm * planet.j2 * r * r,
        }
    }
}

impl Gravity for J2 {
    #[inline]
    fn potential(&self, x: &V3) -> f64 {
        let q = x.norm_squared();
        let r = q.sqrt();
        let r3 = q * r;
        -self.gm / r + self.k * (3.0 * x.z * x.z / (r3 * q) - 1.0 / r3)
    }
    #[inline]
    fn gradient(&self, x: &V3) -> V3 {
        let q = x.norm_squared();
        let r = q.sqrt();
        let q32 = q * r; // q^{3/2}
        let q52 = q32 * q;
        let q72 = q52 * q;
        let z2 = x.z * x.z;
        // ∂V/∂q and ∂V/∂z.
        let dq = 0.5 * self.gm / q32 + self.k * (-7.5 * z2 / q72 + 1.5 / q52);
        let dz = 6.0 * self.k * x.z / q52;
        let mut g = (2.0 * dq) * x;
        g.z += dz;
        g
    }
    #[inline]
    fn discrete_gradient(&self, x0: &V3, x1: &V3) -> V3 {
        let (q0, q1) = (x0.norm_squared(), x1.norm_squared());
        let (r0, r1) = (q0.sqrt(), q1.sqrt());
        let (z0, z1) = (x0.z, x1.z);
        let s = r0 + r1;
        let p0 = r0 * r0 * r0; // r0³
        let p1 = r1 * r1 * r1;
        // Closed-form quotients of q^{-1/2}, q^{-3/2}, q^{-5/2} between q0 and q1.
        let dc = self.gm / (r0 * r1 * s);
        let d3 = -(r0 * r0 + r0 * r1 + r1 * r1) / (p0 * p1 * s);
        let r02 = r0 * r0;
        let r12 = r1 * r1;
        let d5 = -(r02 * r02 + r02 * r0 * r1 + r02 * r12 + r0 * r1 * r12 + r12 * r12)
            / (p0 * r02 * p1 * r12 * s);
        let dq = dc + self.k * (1.5 * (z0 * z0 + z1 * z1) * d5 - d3);
        let inv52 = 1.0 / (p0 * r02) + 1.0 / (p1 * r12);
        let dz = 1.5 * self.k * (z0 + z1) * inv52;
        let mut g = dq * (x0 + x1); // 2·∂̄_q V·x_m
        g.z += dz;
        g
    }
    fn hessian(&self, x: &V3) -> Matrix3<f64> {
        // V(q, z): ∇V = 2V_q x + V_z ẑ, so
        // ∇∇V = 2V_q I + 4V_qq x xᵀ + 2V_qz (x ẑᵀ + ẑ xᵀ) + V_zz ẑ ẑᵀ.
        let q = x.norm_squared();
        let r = q.sqrt();
        let q32 = q * r;
        let q52 = q32 * q;
        let q72 = q52 * q;
        let q92 = q72 * q;
        let z = x.z;
        let z2 = z * z;
        let k = self.k;
        let vq = 0.5 * self.gm / q32 + k * (-7.5 * z2 / q72 + 1.5 / q52);
        let vqq = -0.75 * self.gm / q52 + k * (26.25 * z2 / q92 - 3.75 / q72);
        let vqz = -15.0 * k * z / q72;
        let vzz = 6.0 * k / q52;
        let ez = V3::z();
        let mut h = (2.0 * vq) * Matrix3::identity() + (4.0 * vqq) * x * x.transpose();
        h += (2.0 * vqz) * (x * ez.transpose() + ez * x.transpose());
        h[(2, 2)] += vzz;
        h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_model(g: &dyn Gravity) {
        let x0 = V3::new(3.7e6, 1.2e6, 2.9e6);
        // Gradient against a central difference of the potential.
        for k in 0..3 {
            let mut e = V3::zeros();
            e[k] = 1.0;
            let h = 1.0;
            let fd = (g.potential(&(x0 + h * e)) - g.potential(&(x0 - h * e))) / (2.0 * h);
            assert!((fd - g.gradient(&x0)[k]).abs() < 1e-7 * g.gradient(&x0).norm());
        }
        // Discrete gradient: exact energy difference, and the gradient in the limit.
        let x1 = x0 + V3::new(3.0e3, -4.0e3, 2.5e3);
        let dv = g.potential(&x1) - g.potential(&x0);
        let dg = g.discrete_gradient(&x0, &x1).dot(&(x1 - x0));
        assert!(
            (dv - dg).abs() < 1e-12 * g.potential(&x0).abs(),
            "{dv} {dg}"
        );
        let lim = g.discrete_gradient(&x0, &x0);
        assert!((lim - g.gradient(&x0)).norm() < 1e-13 * lim.norm());
        // Hessian against a central difference of the gradient.
        let h = g.hessian(&x0);
        for k in 0..3 {
            let mut e = V3::zeros();
            e[k] = 10.0;
            let fd = (g.gradient(&(x0 + e)) - g.gradient(&(x0 - e))) / 20.0;
            let col = h.column(k).into_owned();
            assert!((fd - col).norm() < 1e-6 * h.norm(), "{k}: {fd} vs {col}");
        }
    }

    #[test]
    fn point_mass_and_j2_are_consistent() {
        let p = Planet::mars();
        check_model(&PointMass { gm: p.gm });
        check_model(&J2::new(&p));
    }
}
