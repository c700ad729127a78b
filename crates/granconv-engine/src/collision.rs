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

/// The cross product a × b.
#[inline(always)]
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// The tangential impulse of rough spheres (docs/MODEL.md, "Rough
/// spheres"), the 3D form of [`tangential_impulse`]: with n the unit vector
/// from sphere 2 to sphere 1, v12 = c1 − c2 and s = R1 ω1 + R2 ω2, the
/// contact points' relative velocity is g = v12 − s × n and its tangential
/// part g_t = g − (g·n) n. Sphere 1 gets J_t = −(1 + β) μ κ/(1 + κ) g_t
/// (sphere 2 −J_t) and each spin changes by Δω_k = −R_k (n × J_t) / I_k:
/// then g_t becomes −β g_t, momentum and angular momentum (about any point)
/// are conserved, and the energy lost is (1 − β²) μ κ/(1 + κ) |g_t|² / 2.
/// Returns (J_t, n × J_t). In the plane (n_z = 0, ω along z) it is
/// [`tangential_impulse`] along t = (−n_y, n_x).
#[inline(always)]
pub fn rough_sphere_impulse(
    n: [f64; 3],
    v12: [f64; 3],
    s: [f64; 3],
    reduced_mass: f64,
    tangential: f64,
    inertia: f64,
) -> ([f64; 3], [f64; 3]) {
    let sxn = cross(s, n);
    let g = [v12[0] - sxn[0], v12[1] - sxn[1], v12[2] - sxn[2]];
    let gn = g[0] * n[0] + g[1] * n[1] + g[2] * n[2];
    let k = -(1.0 + tangential) * reduced_mass * inertia / (1.0 + inertia);
    let j = [k * (g[0] - gn * n[0]), k * (g[1] - gn * n[1]), k * (g[2] - gn * n[2])];
    (j, cross(n, j))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One rough-sphere contact with unequal masses, radii and every
    /// component of the spins: after it the contact points' tangential
    /// slip is −β times what it was, the normal part untouched, momentum
    /// and angular momentum about the origin kept, and the energy lost the
    /// stated amount; at β = −1 nothing changes.
    #[test]
    fn a_rough_sphere_contact_reverses_the_slip_by_beta_and_keeps_both_momenta() {
        let (m1, m2, r1, r2, kappa) = (1.0, 2.5, 0.5, 0.8, 0.4);
        let n = {
            let v = [0.3f64, -0.5, 0.81];
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            [v[0] / l, v[1] / l, v[2] / l]
        };
        // centre 1 at R n from the origin, centre 2 at -(r2) n: touching
        let (c1, c2) = ([r1 * n[0], r1 * n[1], r1 * n[2]], [-r2 * n[0], -r2 * n[1], -r2 * n[2]]);
        let (v1, v2) = ([0.2, 0.7, -0.4], [-0.6, 0.1, 0.9]);
        let (w1, w2) = ([1.1, -0.3, 0.6], [-0.2, 0.8, 0.5]);
        let (i1, i2) = (kappa * m1 * r1 * r1, kappa * m2 * r2 * r2);
        let mu = reduced_mass(m1, m2);
        let add = |a: [f64; 3], b: [f64; 3], c: f64| [a[0] + c * b[0], a[1] + c * b[1], a[2] + c * b[2]];
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let slip = |v1: [f64; 3], v2: [f64; 3], w1: [f64; 3], w2: [f64; 3]| {
            // contact point velocities: v + ω × (point − centre)
            let p1 = add(v1, cross(w1, [-r1 * n[0], -r1 * n[1], -r1 * n[2]]), 1.0);
            let p2 = add(v2, cross(w2, [r2 * n[0], r2 * n[1], r2 * n[2]]), 1.0);
            let g = add(p1, p2, -1.0);
            add(g, n, -dot(g, n))
        };
        let momentum = |v1: [f64; 3], v2: [f64; 3]| add(v1.map(|x| m1 * x), v2, m2);
        let angular = |v1: [f64; 3], v2: [f64; 3], w1: [f64; 3], w2: [f64; 3]| {
            let l1 = add(cross(c1, v1).map(|x| m1 * x), w1, i1);
            let l2 = add(cross(c2, v2).map(|x| m2 * x), w2, i2);
            add(l1, l2, 1.0)
        };
        let energy = |v1: [f64; 3], v2: [f64; 3], w1: [f64; 3], w2: [f64; 3]| {
            0.5 * (m1 * dot(v1, v1) + m2 * dot(v2, v2) + i1 * dot(w1, w1) + i2 * dot(w2, w2))
        };
        for beta in [-1.0, -0.5, 0.0, 0.5, 1.0] {
            let v12 = add(v1, v2, -1.0);
            let s = add(w1.map(|x| r1 * x), w2, r2);
            let (j, nxj) = rough_sphere_impulse(n, v12, s, mu, beta, kappa);
            assert!(dot(j, n).abs() < 1e-15, "J_t is tangential");
            let (u1, u2) = (add(v1, j, 1.0 / m1), add(v2, j, -1.0 / m2));
            let (o1, o2) = (add(w1, nxj, -r1 / i1), add(w2, nxj, -r2 / i2));
            let (g0, g1) = (slip(v1, v2, w1, w2), slip(u1, u2, o1, o2));
            for a in 0..3 {
                assert!((g1[a] + beta * g0[a]).abs() < 1e-14, "β = {beta}: slip {g0:?} -> {g1:?}");
            }
            assert!((dot(add(u1, u2, -1.0), n) - dot(v12, n)).abs() < 1e-15, "normal part kept");
            let (p0, p1) = (momentum(v1, v2), momentum(u1, u2));
            let (l0, l1) = (angular(v1, v2, w1, w2), angular(u1, u2, o1, o2));
            for a in 0..3 {
                assert!((p1[a] - p0[a]).abs() < 1e-14 && (l1[a] - l0[a]).abs() < 1e-14, "β = {beta}: P, L");
            }
            let lost = energy(v1, v2, w1, w2) - energy(u1, u2, o1, o2);
            let expected = 0.5 * (1.0 - beta * beta) * mu * kappa / (1.0 + kappa) * dot(g0, g0);
            assert!((lost - expected).abs() < 1e-14, "β = {beta}: lost {lost}, expected {expected}");
        }
        // in the plane it is the disks' rule
        let (n2, v12, s) = ([0.6, -0.8, 0.0], [0.3, 0.2, 0.0], [0.0, 0.0, 0.7]);
        let (j, nxj) = rough_sphere_impulse(n2, v12, s, 0.5, 0.3, 0.5);
        let (t, gt) = ([0.8, 0.6], 0.3 * 0.8 + 0.2 * 0.6 - 0.7);
        let jt = tangential_impulse(0.5, gt, 0.3, 0.5);
        assert!((j[0] - jt * t[0]).abs() < 1e-15 && (j[1] - jt * t[1]).abs() < 1e-15 && j[2] == 0.0);
        assert!((nxj[2] - jt).abs() < 1e-15, "n × J_t = J_t ẑ");
    }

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
