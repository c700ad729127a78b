//! The circulation Φ of a velocity field on an nx × ny grid (docs/MODEL.md).
//!
//! Ring k (k = 0 outermost) is the set of cells with
//! min(i, j, nx-1-i, ny-1-j) = k. The closed rectangle through the ring's
//! cell centres is walked counter-clockwise; on each segment between two
//! neighbouring centres the tangential part of the mean of their two
//! velocities is taken (trapezoid rule). The line integral divided by the
//! path length is the ring's mean tangential velocity, and Φ is the plain
//! mean over the rings. Rings that collapse to a line or a point (the centre
//! of an odd grid) have no enclosed area and are skipped. Φ is a velocity:
//! positive for a counter-clockwise roll.

/// Velocity field cell (i, j) = column i, row j (row 0 at the bottom),
/// stored row-major: index j * nx + i.
pub fn circulation(ux: &[f64], uy: &[f64], nx: usize, ny: usize, dx: f64, dy: f64) -> f64 {
    let rings = ring_velocities(ux, uy, nx, ny, dx, dy);
    if rings.is_empty() { 0.0 } else { rings.iter().sum::<f64>() / rings.len() as f64 }
}

/// Mean tangential velocity of each ring, outermost first.
pub fn ring_velocities(ux: &[f64], uy: &[f64], nx: usize, ny: usize, dx: f64, dy: f64) -> Vec<f64> {
    let at = |i: usize, j: usize| (ux[j * nx + i], uy[j * nx + i]);
    let mut out = Vec::new();
    let mut k = 0;
    while 2 * k + 1 < nx && 2 * k + 1 < ny {
        let (i0, i1, j0, j1) = (k, nx - 1 - k, k, ny - 1 - k);
        let mut integral = 0.0;
        // bottom edge, left to right: tangent +x
        for i in i0..i1 {
            integral += 0.5 * (at(i, j0).0 + at(i + 1, j0).0) * dx;
        }
        // right edge, bottom to top: tangent +y
        for j in j0..j1 {
            integral += 0.5 * (at(i1, j).1 + at(i1, j + 1).1) * dy;
        }
        // top edge, right to left: tangent -x
        for i in i0..i1 {
            integral -= 0.5 * (at(i, j1).0 + at(i + 1, j1).0) * dx;
        }
        // left edge, top to bottom: tangent -y
        for j in j0..j1 {
            integral -= 0.5 * (at(i0, j).1 + at(i0, j + 1).1) * dy;
        }
        let length = 2.0 * ((i1 - i0) as f64 * dx + (j1 - j0) as f64 * dy);
        out.push(integral / length);
        k += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// u = ω ẑ × (r - r_c) with the centre of rotation at the box centre.
    fn rotation(nx: usize, ny: usize, omega: f64, dx: f64, dy: f64) -> (Vec<f64>, Vec<f64>) {
        let (cx, cy) = (nx as f64 * dx / 2.0, ny as f64 * dy / 2.0);
        let mut ux = vec![0.0; nx * ny];
        let mut uy = vec![0.0; nx * ny];
        for j in 0..ny {
            for i in 0..nx {
                let (x, y) = ((i as f64 + 0.5) * dx - cx, (j as f64 + 0.5) * dy - cy);
                ux[j * nx + i] = -omega * y;
                uy[j * nx + i] = omega * x;
            }
        }
        (ux, uy)
    }

    #[test]
    fn solid_body_rotation_gives_omega_times_the_mean_ring_half_side() {
        // on a square ring of half-side a the tangential velocity of a solid
        // rotation is ω a everywhere on the edges, and the trapezoid rule is
        // exact for a linear field
        let (nx, d, omega) = (10, 10.0, 0.003);
        let (ux, uy) = rotation(nx, nx, omega, d, d);
        let rings = ring_velocities(&ux, &uy, nx, nx, d, d);
        assert_eq!(rings.len(), 5);
        for (k, v) in rings.iter().enumerate() {
            let a = (nx - 1 - 2 * k) as f64 * d / 2.0;
            assert!((v - omega * a).abs() < 1e-12, "ring {k}: {v} vs {}", omega * a);
        }
        let expected = omega * d * (9.0 + 7.0 + 5.0 + 3.0 + 1.0) / 2.0 / 5.0;
        assert!((circulation(&ux, &uy, nx, nx, d, d) - expected).abs() < 1e-12);
        // the opposite sense flips the sign
        let (ux, uy) = rotation(nx, nx, -omega, d, d);
        assert!((circulation(&ux, &uy, nx, nx, d, d) + expected).abs() < 1e-12);
    }

    #[test]
    fn two_symmetric_counter_rotating_rolls_have_no_circulation() {
        // left half turns one way, right half the other (mirror images)
        let (nx, d) = (10, 1.0);
        let (l_ux, l_uy) = rotation(nx / 2, nx, 1.0, d, d);
        let mut ux = vec![0.0; nx * nx];
        let mut uy = vec![0.0; nx * nx];
        for j in 0..nx {
            for i in 0..nx / 2 {
                ux[j * nx + i] = l_ux[j * (nx / 2) + i];
                uy[j * nx + i] = l_uy[j * (nx / 2) + i];
                // the mirror image in x: u'(W - x, y) = (-ux, uy)
                ux[j * nx + (nx - 1 - i)] = -l_ux[j * (nx / 2) + i];
                uy[j * nx + (nx - 1 - i)] = l_uy[j * (nx / 2) + i];
            }
        }
        assert!(circulation(&ux, &uy, nx, nx, d, d).abs() < 1e-12);
        assert!(ring_velocities(&ux, &uy, nx, nx, d, d).iter().all(|v| v.abs() < 1e-12));
    }

    #[test]
    fn odd_grids_skip_the_central_point() {
        let (ux, uy) = rotation(5, 5, 1.0, 1.0, 1.0);
        assert_eq!(ring_velocities(&ux, &uy, 5, 5, 1.0, 1.0).len(), 2);
    }
}
