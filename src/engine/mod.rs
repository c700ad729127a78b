//! The event-driven engine: inelastic hard disks in free flight under gravity,
//! advanced from one collision to the next.
//!
//! The loop (see [`Simulation::run`]) pops the earliest pending event from the
//! [`Calendar`], checks that it is still valid (a pair event is stale once the
//! partner has had another collision since it was predicted), moves the
//! disks involved to the event time, applies the rule (pair, wall or shell
//! rebuild) and predicts their next events. Disks not involved are not
//! touched: each stores its state at its own last update time (lazy update).
//!
//! Numerical choices, each for a reason:
//! - x velocities are stored in fixed point (integer multiples of 2⁻⁴⁴), so
//!   every pair impulse adds to one disk exactly what it takes from the other
//!   and the total P_x of a periodic channel stays exactly zero;
//! - roots are cancellation-free ([`flight`]);
//! - a pair that overlaps by round-off while approaching collides at once,
//!   one that overlaps while separating is never collided again.

pub mod calendar;
pub mod flight;
mod init;
pub mod neighbors;

use crate::boundary::{HorizontalWall, SideWalls, thermal_normal_speed};
use crate::collision::impulse;
use calendar::Calendar;
use flight::{pair_collision_candidate, time_to_fall, time_to_leave_linear, time_to_rise};
use neighbors::{NeighborTable, ShellGrid};
use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

pub use init::InitError;

/// How far ahead of a disk its new shell is centred, as a fraction of the
/// shell's half-side (0: centred on the disk).
const SHELL_LEAD: f64 = 0.9;

/// Events per disk between two renumberings of the disks in space order.
const RENUMBER_EVERY: u64 = 50;

/// Disk diameter (the unit of length).
pub const SIGMA: f64 = 1.0;
const RADIUS: f64 = 0.5 * SIGMA;

/// Fixed-point scale of x velocities: 2⁴⁴ units per unit velocity. That
/// resolves 6e-14 and holds speeds up to 5e5, far beyond any granular gas.
const VX_SCALE: f64 = 17_592_186_044_416.0;
const VX_UNIT: f64 = 1.0 / VX_SCALE;

/// Interleaves the bits of x and y (Z-order curve).
fn morton(x: u32, y: u32) -> u64 {
    fn spread(v: u32) -> u64 {
        let mut v = v as u64;
        v = (v | (v << 16)) & 0x0000_FFFF_0000_FFFF;
        v = (v | (v << 8)) & 0x00FF_00FF_00FF_00FF;
        v = (v | (v << 4)) & 0x0F0F_0F0F_0F0F_0F0F;
        v = (v | (v << 2)) & 0x3333_3333_3333_3333;
        v = (v | (v << 1)) & 0x5555_5555_5555_5555;
        v
    }
    spread(x) | (spread(y) << 1)
}

#[inline(always)]
fn vx_to_fixed(v: f64) -> i64 {
    (v * VX_SCALE).round() as i64
}

/// Everything that defines a system, in the units of MODEL.md (m = σ = 1).
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    pub n: usize,
    pub width: f64,
    pub height: f64,
    /// Gravitational acceleration g along -y (≥ 0).
    pub gravity: f64,
    /// Normal restitution r = 1 - 2q.
    pub restitution: f64,
    pub bottom: HorizontalWall,
    pub top: HorizontalWall,
    pub sides: SideWalls,
    /// Temperature of the thermal walls and of the initial Maxwellian.
    pub wall_temperature: f64,
    /// false: disks pass through each other (ideal gas).
    pub pair_collisions: bool,
    /// Half-side of the square neighbour shells, in σ.
    pub shell: f64,
    pub seed: u64,
    /// TC model (Luding & McNamara): a collision is elastic when either disk
    /// collided less than `tc` ago; 0 turns it off.
    pub tc: f64,
}

/// One disk, stored as of its own last update time `t` (lazy update), with
/// its shell and its pending event: all an event needs of a disk in one
/// 64-byte cache line.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
#[repr(C, align(64))]
pub struct Disk {
    pub x: f64,
    pub y: f64,
    pub vy: f64,
    pub t: f64,
    /// x velocity in fixed point (see [`VX_SCALE`]).
    vxq: i64,
    /// Centre of the square shell (single precision is plenty: only the
    /// same stored value must be used everywhere).
    shell: [f32; 2],
    /// Number of velocity changes so far: pair events predicted against an
    /// older count are stale.
    count: u32,
    /// The pending event: a partner index, or one of the EV_ codes.
    partner: u32,
    /// The partner's count when the event was predicted.
    partner_count: u32,
    /// Number of the disk in the initial state (disks are renumbered to
    /// keep neighbours close in memory).
    pub id: u32,
}

impl Disk {
    #[inline(always)]
    pub fn vx(&self) -> f64 {
        self.vxq as f64 * VX_UNIT
    }
}

/// Position and velocity of one disk at a given time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiskState {
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
}

/// A disk's three candidate next events, as absolute times: the earliest
/// pair collision (partner in `Disk::partner`), wall hit (`wall_kind`) and
/// shell exit. Keeping them apart lets a shell rebuild recompute only the
/// shell exit and the pairs with new neighbours, and a stale pair event only
/// the pairs: the walls depend on the trajectory alone, which neither changes.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[repr(C, align(32))]
struct EventCache {
    pair: f64,
    wall: f64,
    shell: f64,
    wall_kind: u32,
}

impl EventCache {
    const NONE: EventCache =
        EventCache { pair: f64::INFINITY, wall: f64::INFINITY, shell: f64::INFINITY, wall_kind: EV_NONE };

    #[inline(always)]
    fn earliest(&self) -> f64 {
        self.pair.min(self.wall).min(self.shell)
    }
}

/// What a disk's pending event is: a partner index below N, or one of these.
const EV_BOTTOM: u32 = u32::MAX - 1;
const EV_TOP: u32 = u32::MAX - 2;
const EV_LEFT: u32 = u32::MAX - 3;
const EV_RIGHT: u32 = u32::MAX - 4;
pub(super) const EV_NONE: u32 = u32::MAX;

/// Running totals of what happened, the energy ledger among them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Counters {
    pub pair_collisions: u64,
    pub wall_collisions: u64,
    /// All events popped from the calendar, stale and shell rebuilds included.
    pub events: u64,
    pub stale_events: u64,
    pub shell_rebuilds: u64,
    /// Energy that entered through the bottom / top thermal wall.
    pub injected_bottom: CompensatedSum,
    pub injected_top: CompensatedSum,
    /// Energy lost in inelastic pair collisions.
    pub dissipated: CompensatedSum,
    /// Vertical momentum given to the disks by the bottom wall and taken by
    /// the top wall, and horizontal momentum taken by the side walls (their
    /// time rates are the forces, i.e. the pressures times the wall lengths).
    pub impulse_bottom: f64,
    pub impulse_top: f64,
    pub impulse_sides: f64,
    /// Collisions made elastic by the TC model.
    pub tc_elastic_collisions: u64,
}

impl Counters {
    pub fn injected(&self) -> f64 {
        self.injected_bottom.value() + self.injected_top.value()
    }
}

/// A running sum with Neumaier's compensation: 10⁹ small terms add up to
/// within a few ulps of the exact sum, instead of drifting by ~sqrt(10⁹)
/// ulps of the total, so the energy ledger stays closed over long runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CompensatedSum {
    sum: f64,
    compensation: f64,
}

impl CompensatedSum {
    #[inline(always)]
    pub fn add(&mut self, x: f64) {
        let t = self.sum + x;
        self.compensation += if self.sum.abs() >= x.abs() { (self.sum - t) + x } else { (x - t) + self.sum };
        self.sum = t;
    }
    pub fn value(&self) -> f64 {
        self.sum + self.compensation
    }
}

/// The state of a run, enough to continue it exactly: the disks, their
/// pending event times, the random generator and the counters.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EngineState {
    disks: Vec<Disk>,
    events: Vec<EventCache>,
    rng: Xoshiro256PlusPlus,
    now: f64,
    counters: Counters,
    initial_energy: f64,
    sample_interval: f64,
    samples_taken: u64,
    next_renumbering: u64,
    last_collision: Vec<f64>,
}

/// Which wall a disk hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wall {
    Bottom,
    Top,
    Left,
    Right,
}

/// Receives the state at uniform sampling times, and each wall collision;
/// observers only look. The calls are static (generic), so an observer that
/// ignores an event costs nothing in the event loop.
pub trait Observer {
    fn sample(&mut self, sim: &Simulation, time: f64) {
        let _ = (sim, time);
    }
    /// A disk hit `wall` at `time`; velocities (vx, vy) before and after.
    fn wall_hit(&mut self, wall: Wall, time: f64, before: [f64; 2], after: [f64; 2]) {
        let _ = (wall, time, before, after);
    }
}

impl Observer for () {}

/// When [`Simulation::run`] returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop {
    /// Once this many pair collisions have happened in total.
    PairCollisions(u64),
    /// Once this many wall collisions have happened in total.
    WallCollisions(u64),
    /// At this simulation time (events after it are not processed).
    Time(f64),
    /// Once this many events (of any kind) have been processed in total.
    Events(u64),
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum RunError {
    #[error("no event is left to happen at t = {0}: every disk is at rest with nothing to hit")]
    NoEvents(f64),
}

pub struct Simulation {
    params: Params,
    disks: Vec<Disk>,
    calendar: Calendar,
    grid: ShellGrid,
    neighbors: NeighborTable,
    rng: Xoshiro256PlusPlus,
    now: f64,
    counters: Counters,
    initial_energy: f64,
    sample_interval: f64,
    samples_taken: u64,
    next_renumbering: u64,
    /// Time of each disk's last pair collision (TC model only; else empty).
    last_collision: Vec<f64>,
    events: Vec<EventCache>,
    /// Scratch marks for telling old neighbours from new ones at a rebuild.
    marks: Vec<u32>,
    mark_epoch: u32,
    // constants derived from params for the hot path
    half_g: f64,
    x_lo: f64,
    x_hi: f64,
    y_lo: f64,
    y_hi: f64,
    periodic: bool,
}

impl Simulation {
    /// Builds the initial state (MODEL.md): random non-overlapping positions,
    /// Maxwellian velocities at the wall temperature, total P_x exactly zero.
    pub fn new(params: Params) -> Result<Self, InitError> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(params.seed);
        let disks = init::initial_disks(&params, &mut rng)?;
        let n = params.n;
        let last_collision = if params.tc > 0.0 { vec![f64::NEG_INFINITY; n] } else { Vec::new() };
        let mut sim = Simulation::assemble(params, disks, rng, last_collision);
        for i in 0..n {
            sim.rebuild_shell(i);
        }
        for i in 0..n {
            sim.predict(i);
        }
        sim.calendar.rebuild();
        sim.initial_energy = sim.total_energy();
        Ok(sim)
    }

    /// A simulation of these disks at time 0 with empty grid, neighbour
    /// lists and calendar, and the constants derived from the parameters.
    fn assemble(params: Params, disks: Vec<Disk>, rng: Xoshiro256PlusPlus, last_collision: Vec<f64>) -> Self {
        let n = params.n;
        let periodic = params.sides == SideWalls::Periodic;
        let (x_lo, x_hi) = if periodic { (0.0, params.width) } else { (RADIUS, params.width - RADIUS) };
        Simulation {
            half_g: 0.5 * params.gravity,
            x_lo,
            x_hi,
            y_lo: RADIUS,
            y_hi: params.height - RADIUS,
            periodic,
            calendar: Calendar::new(n),
            grid: ShellGrid::new(n, params.width, params.height, SIGMA + 2.0 * params.shell, periodic),
            neighbors: NeighborTable::new(n, 16),
            rng,
            now: 0.0,
            counters: Counters::default(),
            initial_energy: 0.0,
            sample_interval: f64::INFINITY,
            samples_taken: 0,
            next_renumbering: 0,
            last_collision,
            events: vec![EventCache::NONE; n],
            marks: vec![0; n],
            mark_epoch: 0,
            disks,
            params,
        }
    }

    pub fn params(&self) -> &Params {
        &self.params
    }
    pub fn time(&self) -> f64 {
        self.now
    }
    pub fn counters(&self) -> &Counters {
        &self.counters
    }
    pub fn initial_energy(&self) -> f64 {
        self.initial_energy
    }
    pub fn n(&self) -> usize {
        self.disks.len()
    }

    /// Sample the state every `interval` time units from now on (observers
    /// get [`Observer::sample`] at t = k · interval).
    pub fn set_sample_interval(&mut self, interval: f64) {
        self.sample_interval = interval;
        self.samples_taken = (self.now / interval).floor() as u64 + 1;
    }

    /// Disk i's position (x wrapped into [0, W) when periodic) and velocity
    /// at time `t` ≥ its last update, without changing anything.
    #[inline]
    pub fn state_at(&self, i: usize, t: f64) -> DiskState {
        let d = &self.disks[i];
        let dt = t - d.t;
        let mut x = d.x + d.vx() * dt;
        if self.periodic {
            x = x.rem_euclid(self.params.width);
        }
        DiskState { x, y: d.y + (d.vy - self.half_g * dt) * dt, vx: d.vx(), vy: d.vy - self.params.gravity * dt }
    }

    /// Total energy Σ (v²/2 + g y) at the current time.
    pub fn total_energy(&self) -> f64 {
        (0..self.n())
            .map(|i| {
                let s = self.state_at(i, self.now);
                0.5 * (s.vx * s.vx + s.vy * s.vy) + self.params.gravity * s.y
            })
            .sum()
    }

    /// Mean kinetic temperature Σ v² / 2N (per degree of freedom, m = 1), now.
    pub fn kinetic_temperature(&self) -> f64 {
        self.kinetic_temperature_at(self.now)
    }

    /// The same at a time `t` no earlier than any disk's last update (a
    /// sampling time).
    pub fn kinetic_temperature_at(&self, t: f64) -> f64 {
        let v2: f64 = (0..self.n())
            .map(|i| {
                let s = self.state_at(i, t);
                s.vx * s.vx + s.vy * s.vy
            })
            .sum();
        v2 / (2 * self.n()) as f64
    }

    /// Total horizontal momentum in the fixed-point units of the engine, exact.
    pub fn momentum_x_exact(&self) -> i128 {
        self.disks.iter().map(|d| d.vxq as i128).sum()
    }

    /// Total horizontal momentum (m = 1).
    pub fn momentum_x(&self) -> f64 {
        self.momentum_x_exact() as f64 * VX_UNIT
    }

    /// |E - E0 - injected + dissipated| / |E0|: zero up to round-off.
    pub fn ledger_error(&self) -> f64 {
        let c = &self.counters;
        (self.total_energy() - self.initial_energy - c.injected() + c.dissipated.value()).abs()
            / self.initial_energy.abs()
    }

    /// Smallest centre-to-centre distance among near pairs, now, in σ
    /// (pairs further apart than a shell cell are not looked at).
    pub fn min_distance(&self) -> f64 {
        let mut best = f64::INFINITY;
        let states: Vec<DiskState> = (0..self.n()).map(|i| self.state_at(i, self.now)).collect();
        for i in 0..self.n() {
            self.grid.for_each_around(self.shell_cell(self.shell_centre(i)), |m| {
                let k = m.id as usize;
                if k > i {
                    let mut dx = states[i].x - states[k].x;
                    if self.periodic {
                        dx -= self.params.width * (dx / self.params.width).round();
                    }
                    let dy = states[i].y - states[k].y;
                    best = best.min((dx * dx + dy * dy).sqrt());
                }
            });
        }
        best
    }

    /// Number of disk i in the initial state (indices change when the disks
    /// are renumbered; ids never do).
    pub fn disk_id(&self, i: usize) -> u32 {
        self.disks[i].id
    }

    /// Mean length of the neighbour lists (a cost indicator for benchmarks).
    pub fn mean_neighbors(&self) -> f64 {
        (0..self.n()).map(|i| self.neighbors.of(i).len()).sum::<usize>() as f64 / self.n() as f64
    }

    /// Advance until `stop`, calling the observer at every sampling time.
    pub fn run<O: Observer>(&mut self, stop: Stop, observer: &mut O) -> Result<(), RunError> {
        loop {
            let done = match stop {
                Stop::PairCollisions(n) => self.counters.pair_collisions >= n,
                Stop::WallCollisions(n) => self.counters.wall_collisions >= n,
                Stop::Events(n) => self.counters.events >= n,
                Stop::Time(_) => false,
            };
            if done {
                return Ok(());
            }
            if self.counters.events >= self.next_renumbering {
                self.renumber_spatially();
                self.next_renumbering = self.counters.events + RENUMBER_EVERY * self.n() as u64;
            }
            let (t, i) = self.calendar.peek_next();
            if let Stop::Time(t_stop) = stop
                && t > t_stop
            {
                self.sample_until(t_stop, observer);
                self.now = self.now.max(t_stop);
                return Ok(());
            }
            if !t.is_finite() {
                return Err(RunError::NoEvents(self.now));
            }
            self.sample_until(t, observer);
            self.now = t;
            self.handle(i, observer);
        }
    }

    #[inline(always)]
    fn sample_until<O: Observer>(&mut self, t: f64, observer: &mut O) {
        loop {
            let ts = self.samples_taken as f64 * self.sample_interval;
            if ts > t {
                return;
            }
            observer.sample(self, ts);
            self.samples_taken += 1;
        }
    }

    #[inline(always)]
    fn handle<O: Observer>(&mut self, i: usize, observer: &mut O) {
        self.counters.events += 1;
        let e = self.events[i];
        if e.pair <= e.wall && e.pair <= e.shell {
            let j = self.disks[i].partner as usize;
            if self.disks[j].count == self.disks[i].partner_count {
                self.collide(i, j);
            } else {
                // the partner moved on: only the pair candidates changed
                self.counters.stale_events += 1;
                self.advance(i);
                self.predict_pairs(i);
                self.schedule(i);
            }
            return;
        }
        self.advance(i);
        if e.shell < e.wall {
            self.counters.shell_rebuilds += 1;
            self.rebuild_shell(i);
            return;
        }
        match e.wall_kind {
            EV_BOTTOM => self.hit_horizontal_wall(i, true, observer),
            EV_TOP => self.hit_horizontal_wall(i, false, observer),
            EV_LEFT | EV_RIGHT => {
                let partner = e.wall_kind;
                let d = &mut self.disks[i];
                d.x = if partner == EV_LEFT { self.x_lo } else { self.x_hi };
                let before = [d.vx(), d.vy];
                self.counters.impulse_sides += 2.0 * before[0].abs();
                d.vxq = -d.vxq;
                d.count = d.count.wrapping_add(1);
                self.counters.wall_collisions += 1;
                let wall = if partner == EV_LEFT { Wall::Left } else { Wall::Right };
                observer.wall_hit(wall, self.now, before, [-before[0], before[1]]);
            }
            _ => {}
        }
        self.predict(i);
    }

    fn hit_horizontal_wall<O: Observer>(&mut self, i: usize, bottom: bool, observer: &mut O) {
        let (kind, level) = if bottom { (self.params.bottom, self.y_lo) } else { (self.params.top, self.y_hi) };
        let d = &mut self.disks[i];
        d.y = level;
        let before = d.vy;
        let after = match kind {
            HorizontalWall::Elastic => -before,
            HorizontalWall::Thermal => {
                let v = thermal_normal_speed(self.params.wall_temperature, &mut self.rng);
                if bottom { v } else { -v }
            }
        };
        d.vy = after;
        d.count = d.count.wrapping_add(1);
        let vx = d.vx();
        observer.wall_hit(if bottom { Wall::Bottom } else { Wall::Top }, self.now, [vx, before], [vx, after]);
        let gained = 0.5 * (after * after - before * before);
        let c = &mut self.counters;
        c.wall_collisions += 1;
        if bottom {
            c.impulse_bottom += after - before;
            if kind == HorizontalWall::Thermal {
                c.injected_bottom.add(gained);
            }
        } else {
            c.impulse_top += before - after;
            if kind == HorizontalWall::Thermal {
                c.injected_top.add(gained);
            }
        }
    }

    /// Moves disk i to the current time along its trajectory.
    #[inline(always)]
    fn advance(&mut self, i: usize) {
        let now = self.now;
        let g = self.params.gravity;
        let half_g = self.half_g;
        let d = &mut self.disks[i];
        let dt = now - d.t;
        d.x += d.vx() * dt;
        d.y += (d.vy - half_g * dt) * dt;
        d.vy -= g * dt;
        d.t = now;
    }

    /// x offset of disk j's image nearest to disk i (0 unless periodic).
    #[inline(always)]
    fn image_offset(&self, i: usize, j: usize) -> f64 {
        if !self.periodic {
            return 0.0;
        }
        let w = self.params.width;
        let d = self.disks[i].shell[0] as f64 - self.disks[j].shell[0] as f64;
        if d > 0.5 * w {
            w
        } else if d < -0.5 * w {
            -w
        } else {
            0.0
        }
    }

    fn collide(&mut self, i: usize, j: usize) {
        self.advance(i);
        self.advance(j);
        let offset = self.image_offset(i, j);
        let (a, b) = (self.disks[i], self.disks[j]);
        let dx = a.x - b.x - offset;
        let dy = a.y - b.y;
        let inv = 1.0 / (dx * dx + dy * dy).sqrt();
        let (nx, ny) = (dx * inv, dy * inv);
        let (vxa, vxb) = (a.vx(), b.vx());
        let vn = (vxa - vxb) * nx + (a.vy - b.vy) * ny;
        let kinetic_before = vxa * vxa + a.vy * a.vy + vxb * vxb + b.vy * b.vy;
        let mut restitution = self.params.restitution;
        if !self.last_collision.is_empty() {
            let tc = self.params.tc;
            if self.now - self.last_collision[i] < tc || self.now - self.last_collision[j] < tc {
                restitution = 1.0;
                self.counters.tc_elastic_collisions += 1;
            }
            self.last_collision[i] = self.now;
            self.last_collision[j] = self.now;
        }
        let (jx, jy) = impulse(vn, nx, ny, restitution);
        let jxq = vx_to_fixed(jx);
        {
            let a = &mut self.disks[i];
            a.vxq += jxq;
            a.vy += jy;
            a.count = a.count.wrapping_add(1);
        }
        {
            let b = &mut self.disks[j];
            b.vxq -= jxq;
            b.vy -= jy;
            b.count = b.count.wrapping_add(1);
        }
        let (a, b) = (&self.disks[i], &self.disks[j]);
        let kinetic_after = a.vx() * a.vx() + a.vy * a.vy + b.vx() * b.vx() + b.vy * b.vy;
        self.counters.dissipated.add(0.5 * (kinetic_before - kinetic_after));
        self.counters.pair_collisions += 1;
        self.predict(i);
        self.predict(j);
    }

    /// Gives disk i a new shell centred on where it is now, and refreshes
    /// the neighbour lists on both sides.
    fn rebuild_shell(&mut self, i: usize) {
        if self.periodic {
            let w = self.params.width;
            let d = &mut self.disks[i];
            if d.x >= w {
                d.x -= w;
            } else if d.x < 0.0 {
                d.x += w;
            }
        }
        let d = self.disks[i];
        if self.grid.contains(i) {
            self.grid.remove(i);
        }
        // centre the shell ahead of the disk, along its velocity: a straight
        // path then crosses more of the square before the next rebuild
        let lead = SHELL_LEAD * self.params.shell / d.vx().abs().max(d.vy.abs()).max(1e-300);
        // (kept unwrapped next to the disk; wrapped only to find its cell)
        let c32 = [(d.x + lead * d.vx()) as f32, (d.y + lead * d.vy) as f32];
        self.disks[i].shell = c32;
        let c = self.shell_centre(i);
        let cell = self.shell_cell(c);
        self.grid.insert(i, cell, c32[0], c32[1]);
        if !self.params.pair_collisions {
            self.predict_shell(i);
            self.schedule(i);
            return;
        }
        // remember the old neighbours: their pair times are already known
        self.mark_epoch = self.mark_epoch.wrapping_add(1);
        let epoch = self.mark_epoch;
        for &j in self.neighbors.of(i) {
            self.marks[j as usize] = epoch;
        }
        self.neighbors.detach(i);
        self.link_neighbors(i, cell, c);
        self.predict_shell(i);
        self.predict_new_pairs(i, epoch);
        self.schedule(i);
    }

    /// Adds the pairs (i, k) of overlapping shells, for all k in the grid.
    fn link_neighbors(&mut self, i: usize, cell: usize, c: [f64; 2]) {
        let reach = 2.0 * self.params.shell;
        let w = self.params.width;
        let periodic = self.periodic;
        let neighbors = &mut self.neighbors;
        // two centres each within `shell` of a square's middle can be within σ
        // only if the gap between the squares grown by 2·shell is below σ
        let limit = SIGMA * SIGMA * (1.0 + 1e-9);
        self.grid.for_each_around(cell, |m| {
            let k = m.id as usize;
            if k == i {
                return;
            }
            let mut dx = (c[0] - m.x as f64).abs();
            if periodic {
                dx = dx.rem_euclid(w);
                dx = dx.min(w - dx);
            }
            let ex = (dx - reach).max(0.0);
            let ey = ((c[1] - m.y as f64).abs() - reach).max(0.0);
            neighbors.link_if(i, k, ex * ex + ey * ey < limit);
        });
    }

    /// Everything needed to continue this run exactly (see [`EngineState`]).
    pub fn state(&self) -> EngineState {
        EngineState {
            disks: self.disks.clone(),
            events: self.events.clone(),
            rng: self.rng.clone(),
            now: self.now,
            counters: self.counters,
            initial_energy: self.initial_energy,
            sample_interval: self.sample_interval,
            samples_taken: self.samples_taken,
            next_renumbering: self.next_renumbering,
            last_collision: self.last_collision.clone(),
        }
    }

    /// Continues a run from a saved state. The neighbour lists, the grid and
    /// the calendar are rebuilt from the disks: they hold nothing the
    /// trajectory depends on beyond the disks and their pending events.
    pub fn from_state(params: Params, state: EngineState) -> Result<Self, String> {
        let n = params.n;
        if state.disks.len() != n || state.events.len() != n {
            return Err(format!("the state holds {} disks, the config {n}", state.disks.len()));
        }
        if params.tc > 0.0 && state.last_collision.len() != n {
            return Err("the state has no collision times for the TC model".into());
        }
        let mut sim = Simulation::assemble(params, state.disks, state.rng, state.last_collision);
        sim.now = state.now;
        sim.counters = state.counters;
        sim.initial_energy = state.initial_energy;
        sim.sample_interval = state.sample_interval;
        sim.samples_taken = state.samples_taken;
        sim.next_renumbering = state.next_renumbering;
        sim.events = state.events;
        for i in 0..n {
            sim.insert_shell(i);
        }
        sim.schedule_all();
        Ok(sim)
    }

    /// A fresh calendar holding every disk's earliest candidate event.
    fn schedule_all(&mut self) {
        self.calendar = Calendar::new(self.n());
        for i in 0..self.n() {
            self.calendar.set(i, self.events[i].earliest());
        }
        self.calendar.rebuild();
    }

    /// Puts disk i's current shell into the grid and links it with the
    /// shells already there.
    fn insert_shell(&mut self, i: usize) {
        let c32 = self.disks[i].shell;
        let c = self.shell_centre(i);
        let cell = self.shell_cell(c);
        self.grid.insert(i, cell, c32[0], c32[1]);
        if self.params.pair_collisions {
            self.link_neighbors(i, cell, c);
        }
    }

    /// Renumbers the disks along a Z-order curve of their shell cells, so
    /// that disks near in space are near in memory and an event touches few
    /// cache lines. Flows (convection rolls) scramble any order within a few
    /// cycles; doing this every few dozen events per disk costs about 1%.
    /// The trajectory does not depend on the numbering.
    fn renumber_spatially(&mut self) {
        let n = self.n();
        let nx = self.grid.cells().0;
        let keys: Vec<u64> = (0..n)
            .map(|i| {
                let cell = self.shell_cell(self.shell_centre(i));
                morton((cell % nx) as u32, (cell / nx) as u32)
            })
            .collect();
        let mut order: Vec<u32> = (0..n as u32).collect();
        order.sort_unstable_by_key(|&i| (keys[i as usize], i));
        let mut new_index = vec![0u32; n];
        for (new, &old) in order.iter().enumerate() {
            new_index[old as usize] = new as u32;
        }
        let disks: Vec<Disk> = order
            .iter()
            .map(|&old| {
                let mut d = self.disks[old as usize];
                if (d.partner as usize) < n {
                    d.partner = new_index[d.partner as usize];
                }
                d
            })
            .collect();
        self.disks = disks;
        if !self.last_collision.is_empty() {
            self.last_collision = order.iter().map(|&old| self.last_collision[old as usize]).collect();
        }
        self.events = order.iter().map(|&old| self.events[old as usize]).collect();
        self.neighbors = self.neighbors.renumbered(&order, &new_index);
        self.grid.clear();
        for i in 0..n {
            let c = self.disks[i].shell;
            let cell = self.shell_cell(self.shell_centre(i));
            self.grid.insert(i, cell, c[0], c[1]);
        }
        self.schedule_all();
    }

    #[inline(always)]
    fn shell_centre(&self, i: usize) -> [f64; 2] {
        let c = self.disks[i].shell;
        [c[0] as f64, c[1] as f64]
    }

    /// The grid cell of a shell centre (centres stay unwrapped next to their
    /// disk; only the cell is found on the wrapped x).
    fn shell_cell(&self, c: [f64; 2]) -> usize {
        let x = if self.periodic { c[0].rem_euclid(self.params.width) } else { c[0] };
        self.grid.cell_at(x, c[1])
    }

    /// Finds all of disk i's candidate events (disk i must be at the
    /// current time) and schedules the earliest.
    fn predict(&mut self, i: usize) {
        self.predict_walls(i);
        self.predict_shell(i);
        self.predict_pairs(i);
        self.schedule(i);
    }

    /// Puts disk i's earliest candidate into the calendar.
    #[inline(always)]
    fn schedule(&mut self, i: usize) {
        self.calendar.set(i, self.events[i].earliest());
    }

    /// The next wall hit: bottom and top on the parabola, sides linear.
    fn predict_walls(&mut self, i: usize) {
        let d = self.disks[i];
        let vx = d.vx();
        let g = self.params.gravity;
        let mut best_t = time_to_fall(d.y - self.y_lo, d.vy, g);
        let mut best = EV_BOTTOM;
        let t_top = time_to_rise(self.y_hi - d.y, d.vy, g);
        if t_top < best_t {
            best_t = t_top;
            best = EV_TOP;
        }
        if !self.periodic {
            let t = time_to_leave_linear(d.x, vx, self.x_lo, self.x_hi);
            if t < best_t {
                best_t = t;
                best = if vx > 0.0 { EV_RIGHT } else { EV_LEFT };
            }
        }
        let e = &mut self.events[i];
        e.wall = self.now + best_t;
        e.wall_kind = best;
    }

    /// When disk i leaves its square shell.
    fn predict_shell(&mut self, i: usize) {
        let d = self.disks[i];
        let vx = d.vx();
        let g = self.params.gravity;
        let s = self.params.shell;
        let c = self.shell_centre(i);
        let t_shell = time_to_leave_linear(d.x, vx, c[0] - s, c[0] + s)
            .min(time_to_rise(c[1] + s - d.y, d.vy, g))
            .min(time_to_fall(d.y - (c[1] - s), d.vy, g));
        self.events[i].shell = self.now + t_shell;
    }

    /// Time until disks i and j touch, both brought to the current time
    /// (+inf when they never do).
    #[inline(always)]
    fn pair_time(&self, d: &Disk, i: usize, j: usize) -> (f64, bool) {
        let now = self.now;
        let (g, half_g) = (self.params.gravity, self.half_g);
        let o = &self.disks[j];
        let dt = now - o.t;
        let ovx = o.vx();
        let dx = d.x - (o.x + ovx * dt) - self.image_offset(i, j);
        let dy = d.y - (o.y + (o.vy - half_g * dt) * dt);
        let dvx = d.vx() - ovx;
        let dvy = d.vy - (o.vy - g * dt);
        pair_collision_candidate(dx, dy, dvx, dvy, SIGMA * SIGMA)
    }

    /// The earliest pair collision of disk i with all its neighbours.
    fn predict_pairs(&mut self, i: usize) {
        let d = self.disks[i];
        let mut best_t = f64::INFINITY;
        let mut best = EV_NONE;
        let mut partner_count = 0;
        if self.params.pair_collisions {
            for &j in self.neighbors.of(i) {
                let (t, hit) = self.pair_time(&d, i, j as usize);
                let earlier = hit & (t < best_t);
                best_t = if earlier { t } else { best_t };
                best = if earlier { j } else { best };
                partner_count = if earlier { self.disks[j as usize].count } else { partner_count };
            }
        }
        let d = &mut self.disks[i];
        d.partner = best;
        d.partner_count = partner_count;
        self.events[i].pair = self.now + best_t;
    }

    /// After a shell rebuild: the pairs with the neighbours disk i did not
    /// have before (marked with another epoch) can only come earlier than the
    /// pair event it has; its trajectory did not change.
    fn predict_new_pairs(&mut self, i: usize, epoch: u32) {
        let d = self.disks[i];
        let mut best_at = self.events[i].pair;
        let (mut best, mut partner_count) = (d.partner, d.partner_count);
        for &j in self.neighbors.of(i) {
            if self.marks[j as usize] == epoch {
                continue;
            }
            let (t, hit) = self.pair_time(&d, i, j as usize);
            if hit && self.now + t < best_at {
                best_at = self.now + t;
                best = j;
                partner_count = self.disks[j as usize].count;
            }
        }
        let d = &mut self.disks[i];
        d.partner = best;
        d.partner_count = partner_count;
        self.events[i].pair = best_at;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(sides: SideWalls) -> Params {
        Params {
            n: 600,
            width: 40.0,
            height: 40.0,
            gravity: 0.01,
            restitution: 0.95,
            bottom: HorizontalWall::Thermal,
            top: HorizontalWall::Elastic,
            sides,
            wall_temperature: 1.0,
            pair_collisions: true,
            shell: 0.6,
            seed: 11,
            tc: 0.0,
        }
    }

    #[test]
    fn renumbering_the_disks_does_not_change_the_trajectory() {
        for sides in [SideWalls::Elastic, SideWalls::Periodic] {
            let mut a = Simulation::new(params(sides)).unwrap();
            let mut b = Simulation::new(params(sides)).unwrap();
            a.run(Stop::PairCollisions(50_000), &mut ()).unwrap();
            b.run(Stop::PairCollisions(50_000), &mut ()).unwrap();
            b.renumber_spatially();
            // reverse the order too, so that the numbering really changes
            b.disks.reverse();
            b.events.reverse();
            let n = b.n() as u32;
            let order: Vec<u32> = (0..n).rev().collect();
            let new_index: Vec<u32> = (0..n).map(|k| n - 1 - k).collect();
            for d in &mut b.disks {
                if d.partner < n {
                    d.partner = n - 1 - d.partner;
                }
            }
            b.neighbors = b.neighbors.renumbered(&order, &new_index);
            b.grid.clear();
            for i in 0..b.n() {
                let c = b.disks[i].shell;
                let cell = b.shell_cell(b.shell_centre(i));
                b.grid.insert(i, cell, c[0], c[1]);
            }
            let times: Vec<f64> = order.iter().map(|&o| b.calendar.time_of(o as usize)).collect();
            b.calendar = Calendar::new(b.n());
            for (i, &t) in times.iter().enumerate() {
                b.calendar.set(i, t);
            }
            b.calendar.rebuild();
            a.run(Stop::PairCollisions(150_000), &mut ()).unwrap();
            b.run(Stop::PairCollisions(150_000), &mut ()).unwrap();
            assert_eq!(a.time(), b.time());
            assert_eq!(a.counters().wall_collisions, b.counters().wall_collisions);
            let mut ea: Vec<(u32, u64)> = a.disks.iter().map(|d| (d.id, d.x.to_bits())).collect();
            let mut eb: Vec<(u32, u64)> = b.disks.iter().map(|d| (d.id, d.x.to_bits())).collect();
            ea.sort();
            eb.sort();
            assert_eq!(ea, eb, "{sides:?}");
        }
    }
}
