//! Free flight under gravity and the cancellation-free roots that predict
//! when a disk reaches a level or another disk.
//!
//! A disk's height follows the parabola y(t) = y0 + vy t - g t²/2, so wall
//! and shell crossings are quadratic roots. Each root is written in the form
//! that never subtracts two nearly equal numbers (the "citardauq" form),
//! because the naive (-b ± sqrt(b² - 4ac)) / 2a loses every digit at grazing
//! contact and lets disks tunnel through walls after long runs.
//!
//! Two disks fall alike, so their relative motion is a straight line and the
//! pair collision time needs no gravity (docs/MODEL.md).

/// Time until the height, now `drop` above a level (`drop >= 0`), comes down
/// to that level, moving with vertical velocity `vy` under gravity `g >= 0`.
/// Returns +inf when it never does (g = 0 and not moving down).
#[inline(always)]
pub fn time_to_fall(drop: f64, vy: f64, g: f64) -> f64 {
    let drop = drop.max(0.0);
    if vy < 0.0 {
        // positive root of g/2 t² - vy t - drop = 0, written as
        // 2 drop / (sqrt(vy² + 2 g drop) - vy): both terms of the sum are positive.
        2.0 * drop / ((vy * vy + 2.0 * g * drop).sqrt() - vy)
    } else if g > 0.0 {
        (vy + (vy * vy + 2.0 * g * drop).sqrt()) / g
    } else {
        f64::INFINITY
    }
}

/// Time until the height, now `rise` below a level (`rise >= 0`), reaches it
/// on the way up. Returns +inf when the parabola turns back first.
#[inline(always)]
pub fn time_to_rise(rise: f64, vy: f64, g: f64) -> f64 {
    if vy <= 0.0 {
        return f64::INFINITY;
    }
    let rise = rise.max(0.0);
    let disc = vy * vy - 2.0 * g * rise;
    if disc < 0.0 {
        return f64::INFINITY;
    }
    // smaller root of g/2 t² - vy t + rise = 0 without cancellation
    2.0 * rise / (vy + disc.sqrt())
}

/// `x.rem_euclid(w)` for w > 0, bit for bit, without the library's
/// remainder where x is within one period of [0, w) (a periodic disk's x
/// always is): x itself, x − w (exact there) or x + w, as `rem_euclid`
/// computes them (x = −w is left to it: its remainder is −0).
#[inline(always)]
pub fn wrap(x: f64, w: f64) -> f64 {
    if (0.0..w).contains(&x) {
        x
    } else if (w..2.0 * w).contains(&x) {
        x - w
    } else if x < 0.0 && x > -w {
        x + w
    } else {
        x.rem_euclid(w)
    }
}

/// Time until a coordinate moving at constant speed `v` reaches the level
/// `lo` (when moving down) or `hi` (when moving up); +inf when at rest.
#[inline(always)]
pub fn time_to_leave_linear(pos: f64, v: f64, lo: f64, hi: f64) -> f64 {
    if v > 0.0 {
        ((hi - pos) / v).max(0.0)
    } else if v < 0.0 {
        ((lo - pos) / v).max(0.0)
    } else {
        f64::INFINITY
    }
}

/// Time until two disks of diameter `sigma`, at relative position (dx, dy)
/// and relative velocity (dvx, dvy), touch; +inf when they never do.
///
/// Uses t = c / (-b + sqrt(b² - v² c)) with b = r·v, c = r² - σ², which has
/// no cancellation for approaching pairs (b < 0). A pair that overlaps by
/// round-off while approaching collides at once (t = 0); one that overlaps
/// while separating is left alone, so a collision is never repeated.
#[inline(always)]
pub fn pair_collision_time(dx: f64, dy: f64, dvx: f64, dvy: f64, sigma2: f64) -> f64 {
    let b = dx * dvx + dy * dvy;
    if b >= 0.0 {
        return f64::INFINITY;
    }
    let c = dx * dx + dy * dy - sigma2;
    let v2 = dvx * dvx + dvy * dvy;
    let disc = b * b - v2 * c;
    if disc < 0.0 {
        return f64::INFINITY;
    }
    (c / (-b + disc.sqrt())).max(0.0)
}

/// The same root computed without branches, for the hot loop over
/// neighbours (whether a pair approaches is a coin flip, and mispredicted
/// branches cost more than the arithmetic): returns the time and whether the
/// pair collides at all; the time is meaningless when it does not.
#[inline(always)]
pub fn pair_collision_candidate(dx: f64, dy: f64, dvx: f64, dvy: f64, sigma2: f64) -> (f64, bool) {
    let b = dx * dvx + dy * dvy;
    let c = dx * dx + dy * dy - sigma2;
    let v2 = dvx * dvx + dvy * dvy;
    let disc = b * b - v2 * c;
    let t = (c / (-b + disc.max(0.0).sqrt())).max(0.0);
    (t, (b < 0.0) & (disc >= 0.0))
}

/// [`pair_collision_candidate`] for spheres: (dx, dy, dz), (dvx, dvy,
/// dvz), the same root (in 2D, D = [`crate::Two`], dz and dvz are not
/// read and this is `pair_collision_candidate` operation for operation).
#[inline(always)]
pub fn pair_collision_candidate_in<D: crate::dim::Dim>(rel: &[f64; 7]) -> (f64, bool) {
    let [dx, dy, dvx, dvy, sigma2, dz, dvz] = *rel;
    if !D::THREE {
        return pair_collision_candidate(dx, dy, dvx, dvy, sigma2);
    }
    let b = dx * dvx + dy * dvy + dz * dvz;
    let c = dx * dx + dy * dy + dz * dz - sigma2;
    let v2 = dvx * dvx + dvy * dvy + dvz * dvz;
    let disc = b * b - v2 * c;
    let t = (c / (-b + disc.max(0.0).sqrt())).max(0.0);
    (t, (b < 0.0) & (disc >= 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn height(y0: f64, vy: f64, g: f64, t: f64) -> f64 {
        y0 + vy * t - 0.5 * g * t * t
    }

    #[test]
    fn wrap_is_rem_euclid_bit_for_bit() {
        let mut state = 5u64;
        let mut rand = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for w in [1.0, 3.7, 100.17805747251937, 1e-3, 1e6] {
            let mut xs = vec![0.0, -0.0, w, -w, 2.0 * w, -2.0 * w, 3.0 * w, 1e300, -1e300, f64::MIN_POSITIVE];
            for e in [0.0, w, 2.0 * w, -w] {
                xs.extend([e.next_down(), e.next_up()]);
            }
            for _ in 0..100_000 {
                xs.push((rand() * 5.0 - 2.0) * w);
            }
            for x in xs {
                assert_eq!(wrap(x, w).to_bits(), x.rem_euclid(w).to_bits(), "{x} mod {w}");
            }
        }
        assert!(wrap(f64::NAN, 2.0).is_nan());
    }

    #[test]
    fn fall_time_lands_on_the_level() {
        for &(drop, vy, g) in &[(3.0, 1.0, 0.5), (3.0, -1.0, 0.5), (0.0, 2.0, 1.0), (5.0, -2.0, 0.0)] {
            let t = time_to_fall(drop, vy, g);
            assert!((height(drop, vy, g, t)).abs() < 1e-12, "{drop} {vy} {g} -> {t}");
        }
        assert_eq!(time_to_fall(1.0, 0.5, 0.0), f64::INFINITY);
    }

    #[test]
    fn rise_time_reaches_the_level_or_never() {
        let t = time_to_rise(1.0, 2.0, 1.0);
        assert!((height(0.0, 2.0, 1.0, t) - 1.0).abs() < 1e-12);
        assert_eq!(time_to_rise(3.0, 2.0, 1.0), f64::INFINITY); // apex at 2
        assert_eq!(time_to_rise(1.0, -1.0, 1.0), f64::INFINITY);
    }

    #[test]
    fn grazing_fall_is_accurate_where_the_naive_formula_fails() {
        // tiny drop, fast downward motion: naive (vy + sqrt(vy²+2gh))/g cancels
        let (drop, vy, g) = (1e-9, -3.0, 1e-3);
        let t = time_to_fall(drop, vy, g);
        let exact = drop / 3.0; // to first order
        assert!((t - exact).abs() / exact < 1e-8);
    }

    #[test]
    fn pair_time_puts_disks_at_contact() {
        let (dx, dy, dvx, dvy) = (3.0, 0.4, -1.0, 0.1);
        let t = pair_collision_time(dx, dy, dvx, dvy, 1.0);
        let (rx, ry) = (dx + dvx * t, dy + dvy * t);
        assert!(((rx * rx + ry * ry).sqrt() - 1.0).abs() < 1e-14);
        assert_eq!(pair_collision_time(3.0, 0.0, 1.0, 0.0, 1.0), f64::INFINITY);
        assert_eq!(pair_collision_time(3.0, 2.0, -1.0, 0.0, 1.0), f64::INFINITY);
        // overlapping by round-off and approaching: collide now
        assert_eq!(pair_collision_time(0.999_999_999, 0.0, -1.0, 0.0, 1.0), 0.0);
    }

    #[test]
    fn branchless_candidate_agrees_with_the_plain_root() {
        let mut state = 7u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 6.0 - 3.0
        };
        for _ in 0..100_000 {
            let (dx, dy, dvx, dvy) = (next(), next(), next(), next());
            let plain = pair_collision_time(dx, dy, dvx, dvy, 1.0);
            let (t, hit) = pair_collision_candidate(dx, dy, dvx, dvy, 1.0);
            assert_eq!(hit, plain.is_finite(), "{dx} {dy} {dvx} {dvy}");
            if hit {
                assert_eq!(t, plain);
            }
        }
    }
}
