//! The inelastic hard-disk pair rule (docs/MODEL.md, "Collisions
//! between disks").
//!
//! With v12 = c1 − c2 and n the unit vector from disk 2 to disk 1 at
//! contact, the normal part of v12 becomes −r (v12·n) with r = 1 − 2q, the
//! tangential part is kept, and the total momentum is conserved: disk 1 gets
//! the momentum J = −(1 + r) μ (v12·n) n and disk 2 −J, with the reduced mass
//! μ = m1 m2 / (m1 + m2) (μ = 1/2 for equal unit masses). The energy lost is
//! (1 − r²) μ (v12·n)² / 2.
//!
//! Rough disks add a tangential impulse from the contact points' relative
//! velocity ([`tangential_impulse`]); the normal part stays this one.

/// Restitution coefficient from the paper's dissipation parameter: r = 1 - 2q.
pub fn restitution_from_q(q: f64) -> f64 {
    1.0 - 2.0 * q
}

/// The geometry and kinematics of one contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Unit vector from disk 2 to disk 1.
    pub nx: f64,
    pub ny: f64,
    /// Normal relative velocity v12·n (< 0: approaching).
    pub vn: f64,
    /// Reduced mass m1 m2 / (m1 + m2).
    pub reduced_mass: f64,
}

/// Reduced mass of two disks, m1 m2 / (m1 + m2).
#[inline(always)]
pub fn reduced_mass(m1: f64, m2: f64) -> f64 {
    m1 * m2 / (m1 + m2)
}

/// Momentum given to disk 1 (disk 2 gets the opposite).
#[inline(always)]
pub fn normal_impulse(c: &Contact, restitution: f64) -> (f64, f64) {
    let k = normal_impulse_size(c, restitution);
    (k * c.nx, k * c.ny)
}

/// The normal impulse's size along n, k = −μ (1 + r) v_n (its components
/// are k n; a sphere's z component is k n_z).
#[inline(always)]
pub fn normal_impulse_size(c: &Contact, restitution: f64) -> f64 {
    -(c.reduced_mass * (1.0 + restitution)) * c.vn
}

/// The tangential impulse of rough disks (docs/MODEL.md, "Rough disks"):
/// with t = (−n_y, n_x) and the contact points' relative tangential
/// velocity g_t = v12·t − (R1 ω1 + R2 ω2), disk 1 gets J_t t with
/// J_t = −(1 + β) μ κ/(1 + κ) g_t (disk 2 −J_t t), and each disk's spin
/// changes by Δω = −J_t / (κ m R): then g_t becomes −β g_t, and the
/// energy lost is (1 − β²) μ κ/(1 + κ) g_t² / 2.
#[inline(always)]
pub fn tangential_impulse(reduced_mass: f64, gt: f64, tangential: f64, inertia: f64) -> f64 {
    -(1.0 + tangential) * reduced_mass * inertia / (1.0 + inertia) * gt
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn head_on_collision_reverses_and_damps_the_normal_velocity() {
        let r = restitution_from_q(0.1);
        let (v1, v2) = ((1.0, 0.3), (-1.0, 0.3));
        let vn = v1.0 - v2.0; // n = x̂
        let c = Contact { nx: 1.0, ny: 0.0, vn, reduced_mass: reduced_mass(1.0, 1.0) };
        let (dx, dy) = normal_impulse(&c, r);
        let (a, b) = ((v1.0 + dx, v1.1 + dy), (v2.0 - dx, v2.1 - dy));
        assert!(((a.0 - b.0) + r * vn).abs() < 1e-15);
        assert_eq!(a.1, 0.3); // tangential kept
        let lost = 0.5 * (v1.0 * v1.0 + v2.0 * v2.0 - a.0 * a.0 - b.0 * b.0);
        assert!((lost - 0.25 * (1.0 - r * r) * vn * vn).abs() < 1e-14);
    }

    #[test]
    fn unequal_masses_conserve_momentum_and_lose_the_stated_energy() {
        let (m1, m2, r) = (1.0, 3.0, 0.8);
        let (v1, v2) = ((0.7, -0.2), (-0.4, 0.5));
        let (nx, ny) = (0.6, -0.8);
        let vn = (v1.0 - v2.0) * nx + (v1.1 - v2.1) * ny;
        let mu = reduced_mass(m1, m2);
        let (jx, jy) = normal_impulse(&Contact { nx, ny, vn, reduced_mass: mu }, r);
        let a = (v1.0 + jx / m1, v1.1 + jy / m1);
        let b = (v2.0 - jx / m2, v2.1 - jy / m2);
        let p = |u: (f64, f64), w: (f64, f64)| (m1 * u.0 + m2 * w.0, m1 * u.1 + m2 * w.1);
        assert!((p(a, b).0 - p(v1, v2).0).abs() < 1e-15 && (p(a, b).1 - p(v1, v2).1).abs() < 1e-15);
        let vn_after = (a.0 - b.0) * nx + (a.1 - b.1) * ny;
        assert!((vn_after + r * vn).abs() < 1e-15);
        let e = |u: (f64, f64), w: (f64, f64)| 0.5 * m1 * (u.0 * u.0 + u.1 * u.1) + 0.5 * m2 * (w.0 * w.0 + w.1 * w.1);
        assert!((e(v1, v2) - e(a, b) - 0.5 * (1.0 - r * r) * mu * vn * vn).abs() < 1e-15);
    }
}
