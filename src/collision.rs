//! The inelastic hard-disk collision rule (MODEL.md, "Collisions between disks").
//!
//! With v12 = c1 - c2 and n the unit vector from disk 2 to disk 1 at contact,
//! the normal part of v12 becomes -r (v12·n) with r = 1 - 2q, the tangential
//! part is kept, and the total momentum is conserved: each disk (m = 1) gets
//! the impulse ∓(1 + r)/2 (v12·n) n. The energy lost is (1 - r²)/4 (v12·n)².

/// Restitution coefficient from the paper's dissipation parameter: r = 1 - 2q.
pub fn restitution_from_q(q: f64) -> f64 {
    1.0 - 2.0 * q
}

/// Change of disk 1's velocity (disk 2 gets the opposite) for a collision
/// with normal (nx, ny) and normal relative velocity `vn` = v12·n < 0.
#[inline(always)]
pub fn impulse(vn: f64, nx: f64, ny: f64, restitution: f64) -> (f64, f64) {
    let k = -0.5 * (1.0 + restitution) * vn;
    (k * nx, k * ny)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn head_on_collision_reverses_and_damps_the_normal_velocity() {
        let r = restitution_from_q(0.1);
        let (v1, v2) = ((1.0, 0.3), (-1.0, 0.3));
        let vn = v1.0 - v2.0; // n = x̂
        let (dx, dy) = impulse(vn, 1.0, 0.0, r);
        let (a, b) = ((v1.0 + dx, v1.1 + dy), (v2.0 - dx, v2.1 - dy));
        assert!(((a.0 - b.0) + r * vn).abs() < 1e-15);
        assert_eq!(a.1, 0.3); // tangential kept
        let lost = 0.5 * (v1.0 * v1.0 + v2.0 * v2.0 - a.0 * a.0 - b.0 * b.0);
        assert!((lost - 0.25 * (1.0 - r * r) * vn * vn).abs() < 1e-14);
    }
}
