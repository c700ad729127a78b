//! The initial state (docs/MODEL.md, "Time and cycles"): random non-overlapping
//! positions, Maxwellian velocities at the wall temperature, and total
//! horizontal momentum set exactly to zero (a drift would fake a travelling
//! roll, and nothing in the system can remove it).

use crate::boundary::SideWalls;
use crate::dim::{DepthData, Dim};
use crate::disk::{Disk, DiskState, EV_NONE, px_to_fixed};
use crate::kind::ParticleKind;
use crate::simulation::Params;
use rand::RngExt;
use rand_distr::StandardNormal;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum InitError {
    #[error(
        "cannot place {n} disks without overlap in a {width:.4} x {height:.4} box (area fraction {fraction:.4}); at most {fit} fit on a triangular lattice: lower system.n or system.area_fraction"
    )]
    TooDense { n: usize, width: f64, height: f64, fraction: f64, fit: usize },
    #[error("bad particle kind: {0}")]
    BadKind(String),
    #[error("the initial state has {found} disks, the config {expected}: set system.n = {found}")]
    Count { found: usize, expected: usize },
    #[error(
        "disk {id} of the initial state is at ({x}, {y}), outside the {width} x {height} box (its centre must be a radius inside every wall)"
    )]
    Outside { id: usize, x: f64, y: f64, width: f64, height: f64 },
    #[error(
        "disks {a} and {b} of the initial state overlap: their centres are {distance} apart, less than their contact distance {contact}"
    )]
    Overlap { a: usize, b: usize, distance: f64, contact: f64 },
    #[error("disk {id} of the initial state has a velocity that is not a finite number")]
    NotFinite { id: usize },
    #[error("bad box: {0}")]
    BadGeometry(String),
    #[error(
        "sphere {id} of the initial state is at z = {z}, outside the depth {depth} (its centre must be a radius inside both depth walls)"
    )]
    OutsideDepth { id: usize, z: f64, depth: f64 },
    #[error("the initial state's spins: {0}")]
    BadSpins(String),
}

/// Random sequential addition works up to its jamming limit (0.547 in 2D);
/// above this fraction the disks go on random sites of a triangular lattice.
const RANDOM_PLACEMENT_LIMIT: f64 = 0.40;

/// Disks of the given kind placed without overlap (every disk is placed as
/// if it had the largest diameter, so any mixture starts apart), with
/// Maxwellian velocities, v ~ N(0, T/m) per component, and Σ m v_x = 0
/// exactly. Disk k (id k) has the kind's data k. Returns the disks and
/// the kind.
pub fn initial_disks<K: ParticleKind, D: Dim, R: rand::Rng>(
    p: &Params,
    kind: K,
    rng: &mut R,
) -> Result<(Vec<Disk<D>>, K), InitError> {
    if D::THREE {
        return initial_spheres(p, kind, rng);
    }
    let diameter = kind.max_diameter();
    let fraction = p.n as f64 * std::f64::consts::PI * diameter * diameter / (4.0 * p.width * p.height);
    let positions = if fraction < RANDOM_PLACEMENT_LIMIT {
        random_positions(p, diameter, rng).map_or_else(|| lattice_positions(p, diameter, fraction, rng), Ok)?
    } else {
        lattice_positions(p, diameter, fraction, rng)?
    };
    // neighbours in space are neighbours in memory: fewer cache misses
    // (every disk was placed with the largest diameter, so the sites are
    // interchangeable: disk k takes site k and keeps the kind's data k)
    let mut positions = positions;
    positions.sort_by(|a, b| {
        let key = |q: &[f64; 2]| ((q[1] / 4.0).floor(), q[0]);
        key(a).partial_cmp(&key(b)).unwrap()
    });

    let mut disks: Vec<Disk<D>> = positions
        .into_iter()
        .enumerate()
        .map(|(k, [x, y])| {
            let sd = (p.wall_temperature * kind.inverse_mass(k)).sqrt();
            let vx: f64 = rng.sample::<f64, _>(StandardNormal) * sd;
            let vy: f64 = rng.sample::<f64, _>(StandardNormal) * sd;
            Disk { x, y, vy, t: 0.0, pxq: px_to_fixed(kind.mass(k) * vx), ..Default::default() }
        })
        .collect();
    zero_momentum_x(&mut disks);
    for (k, d) in disks.iter_mut().enumerate() {
        d.id = k as u32;
        d.partner = EV_NONE;
    }
    Ok((disks, kind))
}

/// Spheres on N random sites of a simple cubic lattice (spacing the
/// largest that still has N sites, at least a largest diameter: every
/// kind starts apart), with Maxwellian velocities v ~ N(0, T/m) per
/// component, Σ m v_x = 0 exactly and the mean v_z taken out. A simple
/// cubic lattice holds up to a volume fraction π/6 ≈ 0.52 (less next to
/// walls); denser boxes are refused. The lattice melts within a few
/// collisions per sphere.
fn initial_spheres<K: ParticleKind, D: Dim, R: rand::Rng>(
    p: &Params,
    kind: K,
    rng: &mut R,
) -> Result<(Vec<Disk<D>>, K), InitError> {
    let diameter = kind.max_diameter();
    let depth = p.depth.expect("a 3D box has a depth (check_geometry)");
    let radius = 0.5 * diameter;
    // per axis: where the centres may go, and whether it wraps
    let axes = [
        (0.0, p.width, p.sides == SideWalls::Periodic),
        (p.bottom.reach(), p.height, p.periodic_y),
        (0.0, depth.length, depth.walls == SideWalls::Periodic),
    ];
    let sites_along = |a: f64, (lo, hi, periodic): (f64, f64, bool)| -> Vec<f64> {
        if periodic {
            let count = ((hi - lo) / a).floor() as usize;
            let step = (hi - lo) / count.max(1) as f64;
            (0..count).map(|k| lo + (k as f64 + 0.5) * step).collect()
        } else {
            let usable = hi - lo - diameter;
            if usable < 0.0 {
                return Vec::new();
            }
            let count = (usable / a).floor() as usize + 1;
            let step = if count > 1 { usable / (count - 1) as f64 } else { 0.0 };
            (0..count).map(|k| lo + radius + if count > 1 { k as f64 * step } else { 0.5 * usable }).collect()
        }
    };
    let least = diameter * (1.0 + 1e-6);
    let mut spacing = (p.volume() / p.n as f64).cbrt().max(least);
    let count = |a: f64| axes.iter().map(|&axis| sites_along(a, axis).len()).product::<usize>();
    while count(spacing) < p.n && spacing > least {
        spacing = (spacing * 0.995).max(least);
    }
    if count(spacing) < p.n {
        let fraction = p.n as f64 * std::f64::consts::PI * diameter.powi(3) / (6.0 * p.volume());
        return Err(InitError::BadGeometry(format!(
            "cannot place {} spheres without overlap in a {} x {} x {} box (volume fraction {fraction:.4}, every sphere counted at the largest diameter); at most {} fit on a simple cubic lattice: lower system.n or system.volume_fraction",
            p.n,
            p.width,
            p.height,
            depth.length,
            count(spacing)
        )));
    }
    let [xs, ys, zs] = axes.map(|axis| sites_along(spacing, axis));
    let mut sites: Vec<[f64; 3]> = Vec::with_capacity(xs.len() * ys.len() * zs.len());
    for &y in &ys {
        for &z in &zs {
            for &x in &xs {
                sites.push([x, y, z]);
            }
        }
    }
    // N sites at random, kept in lattice order (near in space, near in memory)
    for k in 0..p.n {
        let pick = rng.random_range(k..sites.len());
        sites.swap(k, pick);
    }
    sites.truncate(p.n);
    sites.sort_by(|a, b| (a[1], a[2], a[0]).partial_cmp(&(b[1], b[2], b[0])).unwrap());
    let mut disks: Vec<Disk<D>> = sites
        .into_iter()
        .enumerate()
        .map(|(k, [x, y, z])| {
            let sd = (p.wall_temperature * kind.inverse_mass(k)).sqrt();
            let vx: f64 = rng.sample::<f64, _>(StandardNormal) * sd;
            let vy: f64 = rng.sample::<f64, _>(StandardNormal) * sd;
            let vz: f64 = rng.sample::<f64, _>(StandardNormal) * sd;
            let mut d: Disk<D> = Disk { x, y, vy, t: 0.0, pxq: px_to_fixed(kind.mass(k) * vx), ..Default::default() };
            d.depth.set_z(z);
            d.depth.set_pzq(px_to_fixed(kind.mass(k) * vz), kind.inverse_mass(k));
            d
        })
        .collect();
    zero_momentum_x(&mut disks);
    zero_momentum_z(&mut disks, &kind);
    for (k, d) in disks.iter_mut().enumerate() {
        d.id = k as u32;
        d.partner = EV_NONE;
    }
    Ok((disks, kind))
}

/// The cells (index j·nx + i) of the 3 × 3 block around cell (i, j) that
/// exist, x and y each wrapping when periodic (`periodic` = [x, y]), in a
/// fixed order; `visit` returns false to stop.
fn around(i: usize, j: usize, nx: usize, ny: usize, periodic: [bool; 2], mut visit: impl FnMut(usize) -> bool) {
    for dj in -1i64..=1 {
        let mut jj = j as i64 + dj;
        if periodic[1] {
            jj = jj.rem_euclid(ny as i64);
        } else if jj < 0 || jj >= ny as i64 {
            continue;
        }
        for di in -1i64..=1 {
            let mut ii = i as i64 + di;
            if periodic[0] {
                ii = ii.rem_euclid(nx as i64);
            } else if ii < 0 || ii >= nx as i64 {
                continue;
            }
            if !visit(jj as usize * nx + ii as usize) {
                return;
            }
        }
    }
}

/// Disks at given positions with given velocities (disk k is `states[k]`,
/// id k), refused with the offending disk named when one is outside the
/// box, two overlap, or a number is not finite. The x momenta are taken in
/// fixed point as they are (a state from a granconv run keeps Σ p_x = 0
/// exactly).
///
/// In 3D `depth[k]` is particle k's (z, v_z): z must lie in [r, D − r]
/// between elastic depth walls (is wrapped into [0, D) when periodic), and
/// overlaps are found in three dimensions. In 2D `depth` is empty.
pub fn given_disks<K: ParticleKind, D: Dim>(
    p: &Params,
    kind: &K,
    states: &[DiskState],
    depth: &[(f64, f64)],
) -> Result<Vec<Disk<D>>, InitError> {
    if states.len() != p.n || (D::THREE && depth.len() != p.n) {
        let found = if states.len() != p.n { states.len() } else { depth.len() };
        return Err(InitError::Count { found, expected: p.n });
    }
    let periodic = p.sides == SideWalls::Periodic;
    let periodic_y = p.periodic_y;
    // single-precision files (GSD) round positions by up to ~1e-5 σ: a disk
    // that far outside its reach is put back on the wall, and pairs that
    // far inside contact are let through (the engine collides a pair
    // overlapping by round-off at once, if approaching)
    const ROUNDING: f64 = 1e-5;
    let mut states = states.to_vec();
    // a moving plate's surface at t = 0
    let floor = p.bottom.displacement(0.0);
    for (id, s) in states.iter_mut().enumerate() {
        if ![s.x, s.y, s.vx, s.vy].iter().all(|v| v.is_finite()) {
            return Err(InitError::NotFinite { id });
        }
        let r = kind.radius(id);
        let (x_lo, x_hi) = if periodic { (0.0, p.width) } else { (r, p.width - r) };
        let (y_lo, y_hi) = if periodic_y { (0.0, p.height) } else { (floor + r, p.height - r) };
        let outside = s.x < x_lo - ROUNDING || s.x > x_hi + ROUNDING || s.y < y_lo - ROUNDING || s.y > y_hi + ROUNDING;
        if outside {
            return Err(InitError::Outside { id, x: s.x, y: s.y, width: p.width, height: p.height });
        }
        // a periodic coordinate into [0, length), a walled one onto its range
        let put_back = |v: &mut f64, length: f64, periodic: bool, lo: f64, hi: f64| {
            if periodic {
                // (within ROUNDING of the box, so one length at most)
                *v = crate::flight::wrap(*v, length);
                if !(0.0..length).contains(v) {
                    *v = 0.0;
                }
            } else {
                *v = v.clamp(lo, hi);
            }
        };
        put_back(&mut s.x, p.width, periodic, x_lo, x_hi);
        put_back(&mut s.y, p.height, periodic_y, y_lo, y_hi);
    }
    let states = &states[..];
    if D::THREE {
        let depth = given_depth(p, kind, depth)?;
        overlaps_3d(p, kind, states, &depth)?;
        return Ok(states
            .iter()
            .zip(&depth)
            .enumerate()
            .map(|(k, (s, &(z, vz)))| {
                let mut d: Disk<D> = given_record(kind, k, s);
                d.depth.set_z(z);
                d.depth.set_pzq(px_to_fixed(kind.mass(k) * vz), kind.inverse_mass(k));
                d
            })
            .collect());
    }
    // overlaps, on a grid of cells at least one largest diameter wide
    let d = kind.max_diameter();
    let nx = ((p.width / d).floor() as usize).max(1);
    let ny = ((p.height / d).floor() as usize).max(1);
    let cell = |x: f64, y: f64| {
        let i = ((x / p.width * nx as f64) as usize).min(nx - 1);
        let j = ((y / p.height * ny as f64) as usize).min(ny - 1);
        (i, j)
    };
    let mut cells: Vec<Vec<usize>> = vec![Vec::new(); nx * ny];
    for (k, s) in states.iter().enumerate() {
        let (i, j) = cell(s.x, s.y);
        cells[j * nx + i].push(k);
    }
    for (a, s) in states.iter().enumerate() {
        let (i, j) = cell(s.x, s.y);
        let mut overlap = None;
        around(i, j, nx, ny, [periodic, periodic_y], |c| {
            for &b in cells[c].iter().filter(|&&b| b > a) {
                let o = &states[b];
                let mut dx = (s.x - o.x).abs();
                if periodic {
                    dx = dx.min(p.width - dx);
                }
                let mut dy = (s.y - o.y).abs();
                if periodic_y {
                    dy = dy.min(p.height - dy);
                }
                let distance = (dx * dx + dy * dy).sqrt();
                let contact = kind.contact(a, b);
                if distance < contact - ROUNDING {
                    overlap = Some(InitError::Overlap { a, b, distance, contact });
                    return false;
                }
            }
            true
        });
        if let Some(e) = overlap {
            return Err(e);
        }
    }
    Ok(states.iter().enumerate().map(|(k, s)| given_record(kind, k, s)).collect())
}

/// Checks given spins (ω as 3-vectors, in the order of the ids) against
/// the particle kind and dimension: rough particles only, one each, finite,
/// and a disk's about z alone.
pub(crate) fn check_spins<K: ParticleKind, D: Dim>(kind: &K, n: usize, spins: &[[f64; 3]]) -> Result<(), InitError> {
    let bad = |m: String| Err(InitError::BadSpins(m));
    if kind.roughness().is_none() {
        return bad("the particles are smooth (no roughness): they have no spin".into());
    }
    if spins.len() != n {
        return bad(format!("{} spins for {n} particles", spins.len()));
    }
    if let Some(k) = spins.iter().position(|w| w.iter().any(|c| !c.is_finite())) {
        return bad(format!("particle {k}'s spin is not a finite number"));
    }
    if !D::THREE
        && let Some(k) = spins.iter().position(|w| w[0] != 0.0 || w[1] != 0.0)
    {
        let w = spins[k];
        return bad(format!(
            "disk {k} spins about x or y (ω = ({}, {}, {})): a disk spins about z alone",
            w[0], w[1], w[2]
        ));
    }
    Ok(())
}

/// Particle k's record at time 0 from its given x-y state (x momentum in
/// fixed point as it is).
fn given_record<K: ParticleKind, D: Dim>(kind: &K, k: usize, s: &DiskState) -> Disk<D> {
    Disk {
        x: s.x,
        y: s.y,
        vy: s.vy,
        t: 0.0,
        pxq: px_to_fixed(kind.mass(k) * s.vx),
        id: k as u32,
        partner: EV_NONE,
        ..Default::default()
    }
}

/// Subtracts the mean x momentum in exact integer arithmetic, spreading the
/// remainder of the division one unit at a time, so Σ p_x is exactly 0.
fn zero_momentum_x<D: Dim>(disks: &mut [Disk<D>]) {
    let n = disks.len() as i128;
    if n == 0 {
        return;
    }
    let total: i128 = disks.iter().map(|d| d.pxq as i128).sum();
    let mean = total.div_euclid(n);
    let remainder = total.rem_euclid(n) as usize;
    for (k, d) in disks.iter_mut().enumerate() {
        d.pxq -= mean as i64 + i64::from(k < remainder);
    }
}

/// The same for the z momentum of spheres (nothing in 2D), v_z following.
fn zero_momentum_z<K: ParticleKind, D: Dim>(disks: &mut [Disk<D>], kind: &K) {
    let n = disks.len() as i128;
    if !D::THREE || n == 0 {
        return;
    }
    let total: i128 = disks.iter().map(|d| d.depth.pzq() as i128).sum();
    let mean = total.div_euclid(n);
    let remainder = total.rem_euclid(n) as usize;
    for (k, d) in disks.iter_mut().enumerate() {
        let pzq = d.depth.pzq() - (mean as i64 + i64::from(k < remainder));
        d.depth.set_pzq(pzq, kind.inverse_mass(k));
    }
}

fn x_range(p: &Params, radius: f64) -> (f64, f64) {
    match p.sides {
        SideWalls::Elastic => (radius, p.width - radius),
        SideWalls::Periodic => (0.0, p.width),
    }
}

/// Random sequential addition with a hash grid of 1σ cells; None when it jams.
fn random_positions<R: rand::Rng>(p: &Params, diameter: f64, rng: &mut R) -> Option<Vec<[f64; 2]>> {
    let radius = 0.5 * diameter;
    let (x0, x1) = x_range(p, radius);
    let (y0, y1) = (p.bottom.reach() + radius, p.height - radius);
    if x1 <= x0 || y1 < y0 {
        return None;
    }
    let nx = (p.width / diameter).floor().max(1.0) as usize;
    let ny = (p.height / diameter).floor().max(1.0) as usize;
    let (cw, ch) = (p.width / nx as f64, p.height / ny as f64);
    // each cell a linked list through `next` (its most recent disk first):
    // two flat arrays, not a small allocation per cell, which would stay
    // in the allocator's arena after the placement (about 20 bytes a disk
    // of the simulation's peak memory)
    const END: u32 = u32::MAX;
    let mut head: Vec<u32> = vec![END; nx * ny];
    let mut next: Vec<u32> = Vec::with_capacity(p.n);
    let mut placed: Vec<[f64; 2]> = Vec::with_capacity(p.n);
    let periodic = p.sides == SideWalls::Periodic;
    let max_attempts = 1000 * p.n as u64 + 10_000;
    let mut attempts = 0u64;
    while placed.len() < p.n {
        attempts += 1;
        if attempts > max_attempts {
            return None;
        }
        let x = x0 + (x1 - x0) * rng.random::<f64>();
        let y = y0 + (y1 - y0) * rng.random::<f64>();
        let cx = ((x / cw) as usize).min(nx - 1);
        let cy = ((y / ch) as usize).min(ny - 1);
        let mut free = true;
        around(cx, cy, nx, ny, [periodic, false], |c| {
            let mut k = head[c];
            while k != END {
                let q = placed[k as usize];
                k = next[k as usize];
                let mut ddx = (x - q[0]).abs();
                if periodic {
                    ddx = ddx.min(p.width - ddx);
                }
                let ddy = y - q[1];
                if ddx * ddx + ddy * ddy < diameter * diameter * (1.0 + 1e-9) {
                    free = false;
                    return false;
                }
            }
            true
        });
        if free {
            let c = cy * nx + cx;
            next.push(head[c]);
            head[c] = placed.len() as u32;
            placed.push([x, y]);
        }
    }
    Some(placed)
}

/// N randomly chosen sites of a triangular lattice with spacing slightly
/// above σ; an error when the box holds fewer than N sites.
fn lattice_positions<R: rand::Rng>(
    p: &Params,
    diameter: f64,
    fraction: f64,
    rng: &mut R,
) -> Result<Vec<[f64; 2]>, InitError> {
    // the widest triangular lattice that still has N sites, so that disks
    // start apart (a lattice of touching disks would collide all at once)
    let area_per_site = (p.width * p.height) / p.n as f64;
    let mut spacing = (2.0 * area_per_site / 3f64.sqrt()).sqrt().max(diameter * (1.0 + 1e-6));
    let mut sites = lattice_sites(p, 0.5 * diameter, spacing);
    while sites.len() < p.n && spacing > diameter * (1.0 + 1e-6) {
        spacing = (spacing * 0.995).max(diameter * (1.0 + 1e-6));
        sites = lattice_sites(p, 0.5 * diameter, spacing);
    }
    if sites.len() < p.n {
        return Err(InitError::TooDense { n: p.n, width: p.width, height: p.height, fraction, fit: sites.len() });
    }
    // partial Fisher-Yates: the first N of a random permutation
    for k in 0..p.n {
        let pick = rng.random_range(k..sites.len());
        sites.swap(k, pick);
    }
    sites.truncate(p.n);
    Ok(sites)
}

/// The sites of a triangular lattice with the given spacing in the box.
fn lattice_sites(p: &Params, radius: f64, spacing: f64) -> Vec<[f64; 2]> {
    let row_height = spacing * 3f64.sqrt() / 2.0;
    let (x0, x1) = x_range(p, radius);
    let periodic = p.sides == SideWalls::Periodic;
    // above the highest point a moving plate reaches
    let (y0, y1) = (p.bottom.reach() + radius, p.height - radius);
    let mut sites = Vec::new();
    if y1 >= y0 && x1 > x0 {
        let rows = ((y1 - y0) / row_height).floor() as usize + 1;
        for row in 0..rows {
            let y = y0 + row as f64 * row_height;
            let shift = if row % 2 == 1 { 0.5 * spacing } else { 0.0 };
            let mut x = x0 + shift;
            // periodic: the last site must stay a spacing away from the first one's image
            let x_end = if periodic { x1 - spacing + shift } else { x1 };
            while x <= x_end + 1e-12 {
                sites.push([x, y]);
                x += spacing;
            }
        }
    }
    sites
}

/// The given (z, v_z) of spheres: finite, inside the depth (within the
/// rounding of single-precision files, then put on the wall), wrapped
/// into [0, D) when the depth is periodic.
fn given_depth<K: ParticleKind>(p: &Params, kind: &K, depth: &[(f64, f64)]) -> Result<Vec<(f64, f64)>, InitError> {
    const ROUNDING: f64 = 1e-5;
    let Some(b) = p.depth else {
        return Err(InitError::BadGeometry("a 3D box needs its depth".into()));
    };
    let periodic = b.walls == SideWalls::Periodic;
    depth
        .iter()
        .enumerate()
        .map(|(id, &(z, vz))| {
            if !(z.is_finite() && vz.is_finite()) {
                return Err(InitError::NotFinite { id });
            }
            if periodic {
                let z = z.rem_euclid(b.length);
                return Ok((if z < b.length { z } else { 0.0 }, vz));
            }
            let r = kind.radius(id);
            if z < r - ROUNDING || z > b.length - r + ROUNDING {
                return Err(InitError::OutsideDepth { id, z, depth: b.length });
            }
            Ok((z.clamp(r, b.length - r), vz))
        })
        .collect()
}

/// No two spheres overlap (beyond the rounding of single-precision files),
/// on a grid of cubes at least one largest diameter wide, x, y and z
/// wrapping where periodic.
fn overlaps_3d<K: ParticleKind>(
    p: &Params,
    kind: &K,
    states: &[DiskState],
    depth: &[(f64, f64)],
) -> Result<(), InitError> {
    const ROUNDING: f64 = 1e-5;
    let b = p.depth.expect("checked: a 3D box has its depth");
    let (periodic_x, periodic_z) = (p.sides == SideWalls::Periodic, b.walls == SideWalls::Periodic);
    let d = kind.max_diameter();
    let count = |l: f64| ((l / d).floor() as usize).max(1);
    let (nx, ny, nz) = (count(p.width), count(p.height), count(b.length));
    let index = |v: f64, l: f64, n: usize| ((v / l * n as f64) as usize).min(n - 1);
    let cell =
        |k: usize| (index(states[k].x, p.width, nx), index(states[k].y, p.height, ny), index(depth[k].0, b.length, nz));
    let mut cells: Vec<Vec<usize>> = vec![Vec::new(); nx * ny * nz];
    for k in 0..states.len() {
        let (i, j, l) = cell(k);
        cells[(l * ny + j) * nx + i].push(k);
    }
    let near = |c: usize, dc: i64, n: usize, periodic: bool| -> Option<usize> {
        let v = c as i64 + dc;
        if periodic { Some(v.rem_euclid(n as i64) as usize) } else { (0..n as i64).contains(&v).then_some(v as usize) }
    };
    for a in 0..states.len() {
        let (i, j, l) = cell(a);
        let mut seen: Vec<usize> = Vec::with_capacity(27);
        for dl in -1..=1 {
            for dj in -1..=1 {
                for di in -1..=1 {
                    let (Some(ii), Some(jj), Some(ll)) =
                        (near(i, di, nx, periodic_x), near(j, dj, ny, p.periodic_y), near(l, dl, nz, periodic_z))
                    else {
                        continue;
                    };
                    let c = (ll * ny + jj) * nx + ii;
                    // a narrow periodic direction wraps onto the same cell
                    if seen.contains(&c) {
                        continue;
                    }
                    seen.push(c);
                    for &o in cells[c].iter().filter(|&&o| o > a) {
                        let wrap = |dv: f64, l: f64, periodic: bool| {
                            let dv = dv.abs();
                            if periodic { dv.min(l - dv) } else { dv }
                        };
                        let dx = wrap(states[a].x - states[o].x, p.width, periodic_x);
                        let dy = wrap(states[a].y - states[o].y, p.height, p.periodic_y);
                        let dz = wrap(depth[a].0 - depth[o].0, b.length, periodic_z);
                        let distance = (dx * dx + dy * dy + dz * dz).sqrt();
                        let contact = kind.contact(a, o);
                        if distance < contact - ROUNDING {
                            return Err(InitError::Overlap { a, b: o, distance, contact });
                        }
                    }
                }
            }
        }
    }
    Ok(())
}
