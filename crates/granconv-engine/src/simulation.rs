//! The event loop: inelastic hard disks in free flight under gravity,
//! advanced from one event to the next.
//!
//! [`Simulation::run`] pops the earliest pending event from the
//! [`Calendar`]; `Simulation::handle` checks that it is still valid (a
//! pair event is stale once the partner has had another collision since it
//! was predicted), moves the disks involved to the event time and applies
//! the rule: `collide` (pair), `hit_wall` or
//! `rebuild_shell` (in `shells.rs`); then
//! `predict` finds the disks' next events. Disks not involved
//! are not touched: each is stored at its own last update time (lazy update).
//!
//! Numerical choices, each for a reason:
//! - x momenta are stored in fixed point (integer multiples of 2⁻⁴⁴), so
//!   every pair impulse adds to one disk exactly what it takes from the
//!   other and the total P_x of a periodic channel stays exactly zero, for
//!   any masses;
//! - roots are cancellation-free ([`crate::flight`]);
//! - a pair that overlaps by round-off while approaching collides at once,
//!   one that overlaps while separating is never collided again.

use crate::boundary::{HorizontalWall, Side, SideWalls, Wall};
use crate::calendar::Calendar;
use crate::collision::{
    Contact, normal_impulse, normal_impulse_size, reduced_mass, rough_sphere_impulse, tangential_impulse,
};
use crate::dim::{DepthBox, DepthData, Dim, SpinData, Two};
use crate::disk::{
    Disk, DiskState, EV_BACK, EV_BOTTOM, EV_FRONT, EV_LEFT, EV_NONE, EV_RECHECK, EV_RIGHT, EV_TOP, EventCache,
    EventView, PX_UNIT, px_to_fixed,
};
use crate::flight::{pair_collision_candidate, pair_collision_candidate_in, time_to_leave_linear};
use crate::init::{self, InitError};
use crate::kind::{Monodisperse, ParticleKind, WallSpin};
use crate::ledger::Counters;
use crate::neighbors::{NeighborTable, ShellGrid, padded};
use crate::observer::Observer;
use crate::state::{DiskSet, EngineState};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};

/// Everything that defines a system, in the units of docs/MODEL.md
/// (m = σ = T_base = 1).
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
    /// The box along z (3D only; `None` in 2D): its depth and walls.
    pub depth: Option<DepthBox>,
    /// y periodic (no bottom or top wall, no gravity): with periodic sides
    /// (and depth) a fully periodic box, for the homogeneous cooling state
    /// and equilibrium checks. `bottom` and `top` must then be elastic
    /// (they are not walls).
    pub periodic_y: bool,
}

impl Params {
    /// Whether these parameters describe a box of dimension `D`: its depth
    /// given exactly in 3D, positive and finite, y periodic only without
    /// gravity, each periodic direction at least three neighbour cells
    /// wide. The message names the parameter.
    pub fn check_geometry<D: Dim>(&self, cell: f64) -> Result<(), String> {
        match (D::THREE, self.depth) {
            (false, Some(_)) => return Err("a depth is given for a 2D box (system.dimensions = 2)".into()),
            (true, None) => return Err("a 3D box needs its depth (system.depth)".into()),
            (true, Some(depth)) => {
                if !(depth.length.is_finite() && depth.length > 0.0) {
                    return Err(format!("the depth must be positive and finite, not {}", depth.length));
                }
                if depth.walls == SideWalls::Elastic && depth.length < 1.0 {
                    return Err(format!(
                        "a depth of {} cannot hold a sphere between its walls (at least its diameter)",
                        depth.length
                    ));
                }
                if depth.walls == SideWalls::Periodic && depth.length < 3.0 * cell {
                    return Err(format!(
                        "a periodic depth of {} is narrower than three neighbour cells ({} each): make it at least {}",
                        depth.length,
                        cell,
                        3.0 * cell
                    ));
                }
            }
            (false, None) => {}
        }
        if self.periodic_y {
            if self.gravity != 0.0 {
                return Err(format!("y cannot be periodic under gravity (gravity = {})", self.gravity));
            }
            if self.bottom != HorizontalWall::Elastic || self.top != HorizontalWall::Elastic {
                return Err("with y periodic there is no bottom or top wall: leave both elastic".into());
            }
            if self.height < 3.0 * cell {
                return Err(format!(
                    "a periodic height of {} is narrower than three neighbour cells ({} each)",
                    self.height, cell
                ));
            }
        }
        if self.sides == SideWalls::Periodic && self.width < 3.0 * cell && (D::THREE || self.periodic_y) {
            return Err(format!(
                "a periodic width of {} is narrower than three neighbour cells ({} each)",
                self.width, cell
            ));
        }
        Ok(())
    }

    /// N elastic unit spheres in a fully periodic cube at `volume_fraction`
    /// (no walls, no gravity, T = 1, shells of half-side 0.15σ, the 3D
    /// bench's; seed 1): the system of the 3D checks and of `granconv bench
    /// --dimensions 3`. Set other fields on the result for other cases.
    pub fn periodic_cube(n: usize, volume_fraction: f64) -> Params {
        let side = (n as f64 * std::f64::consts::PI / (6.0 * volume_fraction)).cbrt();
        Params {
            n,
            width: side,
            height: side,
            gravity: 0.0,
            restitution: 1.0,
            bottom: HorizontalWall::Elastic,
            top: HorizontalWall::Elastic,
            sides: SideWalls::Periodic,
            wall_temperature: 1.0,
            pair_collisions: true,
            shell: 0.15,
            seed: 1,
            tc: 0.0,
            depth: Some(DepthBox { length: side, walls: SideWalls::Periodic }),
            periodic_y: true,
        }
    }

    /// The box's volume (its area in 2D).
    pub fn volume(&self) -> f64 {
        self.width * self.height * self.depth.map_or(1.0, |d| d.length)
    }
}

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

/// Disks from which the calendar prefetches what the next events read
/// (below, the engine's data sit in the L2 cache and the prefetches cost
/// about 3% at N = 2300).
pub(crate) const PREFETCH_FROM: usize = 10_000;

/// Disks from which the big arrays are put on huge pages (`pages.rs`): at
/// N = 10^6 that measured 1.08x, at 10^5, where the arrays fit in L3, 0.82x
/// before the prefetching pipeline and 0.988x with it (README, "Speed").
pub(crate) const HUGE_PAGES_FROM: usize = 500_000;

/// Disks from which the prefetching also asks, for a shell exit about to be
/// handled, for the shell centres of every disk in the cells of its next
/// shell (stage 3 of the pipeline): at N = 10^6, beyond the L3 cache, that
/// measured 1.127x; at 10^5, where the arrays fit in L3, 0.88x and 0.93x
/// (two sets; README, "Speed"; no size between them was measured).
pub(crate) const CENTRES_AHEAD_FROM: usize = 500_000;

/// Events per disk between two renumberings of the disks in space order.
pub(crate) const RENUMBER_EVERY: u64 = 50;

/// A running simulation: the ground state ([`EngineState`]) and the indexes
/// derived from it (neighbour grid and lists, calendar), which are rebuilt
/// from the state and never influence the trajectory.
pub struct Simulation<K: ParticleKind = Monodisperse, D: Dim = Two> {
    pub(crate) params: Params,
    pub(crate) state: EngineState<K, D>,
    pub(crate) calendar: Calendar,
    pub(crate) grid: ShellGrid,
    pub(crate) neighbors: NeighborTable,
    /// Scratch copy of a disk's old neighbours at a shell rebuild.
    pub(crate) old_neighbors: Vec<u32>,
    /// Scratch for its new neighbours (only a prefix is them).
    pub(crate) new_neighbors: Vec<u32>,
    /// Scratch for the new neighbours it did not have before.
    pub(crate) gained_neighbors: Vec<u32>,
    // constants derived from params for the hot path
    pub(crate) half_g: f64,
    /// x periodic (the sides).
    pub(crate) periodic: bool,
    /// y periodic, and z periodic (3D).
    pub(crate) periodic_y: bool,
    pub(crate) periodic_z: bool,
    /// Any of the three: only then are images looked for.
    pub(crate) periodic_any: bool,
    /// The box's depth (3D; 0 in 2D).
    pub(crate) depth: f64,
    /// Whether a horizontal wall moves (it may ask to look again).
    pub(crate) moving_wall: bool,
    /// Whether the calendar prefetches the next events' data (only where
    /// it does not sit in cache anyway: `PREFETCH_FROM` disks and more).
    pub(crate) prefetch: bool,
    /// Whether it also prefetches the shell centres in a rebuild's cells
    /// (`CENTRES_AHEAD_FROM` disks and more).
    pub(crate) prefetch_centres: bool,
    /// Whether the event loop running is the x86-64-v3 copy, whose pair
    /// predictions take four pairs in one AVX register (set only while it
    /// runs).
    pub(crate) wide: bool,
}

impl Simulation<Monodisperse> {
    /// Builds the initial state of one species of unit disks (docs/MODEL.md):
    /// random non-overlapping positions, Maxwellian velocities at the wall
    /// temperature, total P_x exactly zero.
    pub fn new(params: Params) -> Result<Self, InitError> {
        Simulation::with_kind(params, Monodisperse)
    }
}

impl<K: ParticleKind> Simulation<K> {
    /// The initial state for disks of the given kind.
    pub fn with_kind(params: Params, kind: K) -> Result<Self, InitError> {
        Simulation::build(params, kind)
    }

    /// A simulation at time 0 whose disk k (id k) starts at `states[k]`
    /// (another run's state, a file): refused, naming the disk, when one is
    /// outside the box, two overlap or a number is not finite. The random
    /// generator is seeded from `params.seed`.
    pub fn from_disk_states(params: Params, kind: K, states: &[DiskState]) -> Result<Self, InitError> {
        Simulation::from_states(params, kind, states, &[])
    }
}

impl<K: ParticleKind, D: Dim> Simulation<K, D> {
    /// The initial state for particles of the given kind in dimension `D`
    /// (`Simulation::<Monodisperse, Three>::build(params, Monodisperse)` for
    /// spheres): random non-overlapping positions, Maxwellian velocities,
    /// total P_x exactly zero. Refused, naming the parameter, when the box
    /// does not fit the dimension (`Params::check_geometry`).
    pub fn build(params: Params, kind: K) -> Result<Self, InitError> {
        kind.check(params.n).map_err(InitError::BadKind)?;
        params.check_geometry::<D>(Self::cell_side(&params, &kind)).map_err(InitError::BadGeometry)?;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(params.seed);
        let (disks, kind) = init::initial_disks::<K, D, _>(&params, kind, &mut rng)?;
        Ok(Simulation::start(params, disks, kind, rng))
    }

    /// A simulation at time 0 whose particle k (id k) starts at
    /// `states[k]` (x, y, v_x, v_y) and, in 3D, `depth[k]` (z, v_z; empty
    /// in 2D): another run's state, a file. Refused, naming the particle,
    /// when one is outside the box, two overlap or a number is not finite.
    /// The random generator is seeded from `params.seed`.
    pub fn from_states(params: Params, kind: K, states: &[DiskState], depth: &[(f64, f64)]) -> Result<Self, InitError> {
        Simulation::from_states_with_spins(params, kind, states, depth, None)
    }

    /// [`Simulation::from_states`] with each rough particle's spin ω given
    /// (in the order of the ids, a 3-vector; a disk's is (0, 0, ω)) instead
    /// of drawn: refused, naming the particle, when the kind is smooth, the
    /// count differs, a component is not finite, or a disk spins about x
    /// or y.
    pub fn from_states_with_spins(
        params: Params,
        kind: K,
        states: &[DiskState],
        depth: &[(f64, f64)],
        spins: Option<&[[f64; 3]]>,
    ) -> Result<Self, InitError> {
        kind.check(params.n).map_err(InitError::BadKind)?;
        params.check_geometry::<D>(Self::cell_side(&params, &kind)).map_err(InitError::BadGeometry)?;
        let disks = init::given_disks::<K, D>(&params, &kind, states, depth)?;
        if let Some(w) = spins {
            init::check_spins::<K, D>(&kind, params.n, w)?;
        }
        let rng = Xoshiro256PlusPlus::seed_from_u64(params.seed);
        Ok(Simulation::start_spinning(params, disks, kind, rng, spins))
    }

    /// Every rough particle's spin now as a 3-vector (a disk's is (0, 0,
    /// ω)), in the order of their ids; empty for smooth kinds. With
    /// [`Simulation::disk_states`] and [`Simulation::depth_states`], what
    /// [`Simulation::from_states_with_spins`] takes.
    pub fn spin_states(&self) -> Vec<[f64; 3]> {
        if self.kind().roughness().is_none() {
            return Vec::new();
        }
        let mut rows: Vec<(u32, [f64; 3])> = (0..self.n()).map(|i| (self.disk_id(i), self.spin_vector(i))).collect();
        rows.sort_unstable_by_key(|r| r.0);
        rows.into_iter().map(|r| r.1).collect()
    }

    /// Every particle's (z, v_z) now, in the order of their ids (empty in
    /// 2D): with [`Simulation::disk_states`], what [`Simulation::from_states`]
    /// takes.
    pub fn depth_states(&self) -> Vec<(f64, f64)> {
        if !D::THREE {
            return Vec::new();
        }
        let mut rows: Vec<(u32, (f64, f64))> =
            (0..self.n()).map(|i| (self.disk_id(i), self.depth_at(i, self.state.now))).collect();
        rows.sort_unstable_by_key(|r| r.0);
        rows.into_iter().map(|r| r.1).collect()
    }

    /// The neighbour grid's least cell side: the largest diameter and two
    /// shell half-sides.
    fn cell_side(params: &Params, kind: &K) -> f64 {
        kind.max_diameter() + 2.0 * params.shell
    }

    /// Every disk's position and velocity now, in the order of their ids.
    pub fn disk_states(&self) -> Vec<DiskState> {
        let mut rows: Vec<(u32, DiskState)> =
            (0..self.n()).map(|i| (self.disk_id(i), self.state_at(i, self.state.now))).collect();
        rows.sort_unstable_by_key(|r| r.0);
        rows.into_iter().map(|r| r.1).collect()
    }

    /// A fresh simulation of these disks at time 0: shells, predictions,
    /// calendar, initial energy.
    fn start(params: Params, disks: Vec<Disk<D>>, kind: K, rng: Xoshiro256PlusPlus) -> Self {
        Simulation::start_spinning(params, disks, kind, rng, None)
    }

    /// [`Simulation::start`] with the rough particles' spins given (in the
    /// order of the records, checked by `init::check_spins`), or drawn when
    /// None.
    fn start_spinning(
        params: Params,
        disks: Vec<Disk<D>>,
        kind: K,
        rng: Xoshiro256PlusPlus,
        given: Option<&[[f64; 3]]>,
    ) -> Self {
        let n = params.n;
        let last_collision = if params.tc > 0.0 { vec![f64::NEG_INFINITY; n] } else { Vec::new() };
        let mut rng = rng;
        // rough particles start with the given spins, or thermal ones, each
        // component ω_a ~ N(0, T/I)
        let spins = match (kind.roughness(), given) {
            (Some(_), Some(w)) => w.iter().map(|&w| D::Spin::from_vector(w)).collect(),
            (Some(rough), None) => (0..n)
                .map(|k| {
                    let r = kind.radius(k);
                    let inertia = rough.inertia * kind.mass(k) * r * r;
                    let sd = (params.wall_temperature / inertia).sqrt();
                    D::Spin::draw(|| rng.sample::<f64, _>(rand_distr::StandardNormal) * sd)
                })
                .collect(),
            (None, _) => Vec::new(),
        };
        let state = EngineState {
            disks: DiskSet { disks, events: vec![EventCache::NONE; n], last_collision, spins, kind },
            rng,
            now: 0.0,
            counters: Counters::default(),
            initial_energy: 0.0,
            sample_interval: f64::INFINITY,
            samples_taken: 0,
            next_renumbering: 0,
            species_pairs: Vec::new(),
        };
        let species = state.disks.kind.species_count();
        let mut state = state;
        if species > 1 {
            state.species_pairs = vec![0; species * species];
        }
        let mut sim = Simulation::assemble(params, state);
        for i in 0..n {
            sim.rebuild_shell(i);
        }
        for i in 0..n {
            sim.predict(i);
        }
        sim.calendar.rebuild(&sim.state.disks.events[..]);
        sim.state.initial_energy = sim.total_energy();
        sim.advise_huge_pages();
        sim
    }

    /// Continues a run from a saved state. The neighbour lists, the grid and
    /// the calendar are rebuilt from the disks: they hold nothing the
    /// trajectory depends on beyond the disks and their pending events.
    pub fn from_state(params: Params, state: EngineState<K, D>) -> Result<Self, String> {
        let n = params.n;
        params.check_geometry::<D>(Self::cell_side(&params, &state.disks.kind))?;
        let set = &state.disks;
        if set.disks.len() != n || set.events.len() != n {
            return Err(format!("the state holds {} disks, the config {n}", set.disks.len()));
        }
        if params.tc > 0.0 && set.last_collision.len() != n {
            return Err("the state has no collision times for the TC model".into());
        }
        if set.kind.roughness().is_some() != (set.spins.len() == n) {
            return Err("the state's spins do not match its particle kind".into());
        }
        let species = set.kind.species_count();
        if state.species_pairs.len() != if species > 1 { species * species } else { 0 } {
            return Err("the state's species-pair counts do not match its particle kind".into());
        }
        set.kind.check(n)?;
        let mut sim = Simulation::assemble(params, state);
        for i in 0..n {
            sim.insert_shell(i);
        }
        sim.schedule_all();
        sim.advise_huge_pages();
        Ok(sim)
    }

    /// From `HUGE_PAGES_FROM` disks, asks for huge pages under the arrays
    /// an event reads at random (every page of them written by now):
    /// `pages.rs`. Changes no byte of them. True when the disk records were
    /// put on huge pages.
    pub(crate) fn advise_huge_pages(&self) -> bool {
        if self.n() < HUGE_PAGES_FROM {
            return false;
        }
        let disks = crate::pages::advise_huge(&self.state.disks.disks);
        crate::pages::advise_huge(&self.state.disks.events);
        self.neighbors.advise_huge_pages();
        self.grid.advise_huge_pages();
        disks
    }

    /// A simulation of this state with empty grid, neighbour lists and
    /// calendar, and the constants derived from the parameters.
    fn assemble(params: Params, state: EngineState<K, D>) -> Self {
        let n = params.n;
        let periodic = params.sides == SideWalls::Periodic;
        let periodic_y = params.periodic_y;
        let periodic_z = D::THREE && params.depth.is_some_and(|d| d.walls == SideWalls::Periodic);
        let depth = if D::THREE { params.depth.map_or(0.0, |d| d.length) } else { 0.0 };
        let cell = Self::cell_side(&params, &state.disks.kind);
        let layers = if D::THREE { Some((depth, periodic_z)) } else { None };
        Simulation {
            half_g: 0.5 * params.gravity,
            periodic,
            periodic_y,
            periodic_z,
            periodic_any: periodic || periodic_y || periodic_z,
            depth,
            moving_wall: params.bottom.reach() > 0.0 || params.top.reach() > 0.0,
            prefetch: n >= PREFETCH_FROM,
            prefetch_centres: n >= CENTRES_AHEAD_FROM,
            wide: false,
            calendar: Calendar::new(n),
            grid: ShellGrid::new(n, params.width, params.height, cell, periodic).with_layers(layers, periodic_y),
            // spheres have about twice a disk's neighbours (10.6 at φ =
            // 0.45 with the 3D bench's shells): rows of 15 at any N, which
            // measured 272 -> 64 bytes a sphere there at N = 1.08 x 10^5
            neighbors: if D::THREE { NeighborTable::with_inline(n, 15) } else { NeighborTable::new(n) },
            old_neighbors: Vec::with_capacity(64),
            new_neighbors: Vec::with_capacity(64),
            gained_neighbors: Vec::with_capacity(64),
            state,
            params,
        }
    }

    /// Everything needed to continue this run exactly (a copy of the ground
    /// state).
    pub fn state(&self) -> EngineState<K, D> {
        self.state.clone()
    }

    /// The ground state, borrowed (what a checkpoint encodes).
    pub fn ground_state(&self) -> &EngineState<K, D> {
        &self.state
    }

    pub fn params(&self) -> &Params {
        &self.params
    }
    pub fn time(&self) -> f64 {
        self.state.now
    }
    pub fn counters(&self) -> &Counters {
        &self.state.counters
    }
    pub fn initial_energy(&self) -> f64 {
        self.state.initial_energy
    }
    pub fn n(&self) -> usize {
        self.state.disks.disks.len()
    }
    pub fn kind(&self) -> &K {
        &self.state.disks.kind
    }

    /// Changes the restitution from now on (a quench, a ramp of qN). Pending
    /// events do not depend on it, and the ledger books what each collision
    /// takes, so it stays closed across the change.
    pub fn set_restitution(&mut self, restitution: f64) -> Result<(), String> {
        if !(0.0..=1.0).contains(&restitution) {
            return Err(format!("the restitution must be in [0, 1], not {restitution}"));
        }
        self.params.restitution = restitution;
        Ok(())
    }

    /// Changes the temperature of the thermal walls from now on; the ledger
    /// books what the walls give, so it stays closed across the change.
    pub fn set_wall_temperature(&mut self, temperature: f64) -> Result<(), String> {
        if !(temperature > 0.0 && temperature.is_finite()) {
            return Err(format!("the wall temperature must be positive, not {temperature}"));
        }
        self.params.wall_temperature = temperature;
        Ok(())
    }

    /// Sample the state every `interval` time units from now on (observers
    /// get [`Observer::sample`] at t = k · interval).
    pub fn set_sample_interval(&mut self, interval: f64) {
        self.state.sample_interval = interval;
        self.state.samples_taken = (self.state.now / interval).floor() as u64 + 1;
    }

    #[inline(always)]
    pub(crate) fn disk(&self, i: usize) -> &Disk<D> {
        &self.state.disks.disks[i]
    }
    #[inline(always)]
    pub(crate) fn disk_mut(&mut self, i: usize) -> &mut Disk<D> {
        &mut self.state.disks.disks[i]
    }

    /// x velocity of disk i (its fixed-point momentum over its mass).
    #[inline(always)]
    pub(crate) fn vx(&self, i: usize) -> f64 {
        self.disk(i).pxq as f64 * PX_UNIT * self.kind().inverse_mass(i)
    }

    /// Disk i's position (x wrapped into [0, W) when periodic) and velocity
    /// at time `t` ≥ its last update, without changing anything.
    #[inline]
    pub fn state_at(&self, i: usize, t: f64) -> DiskState {
        let d = self.disk(i);
        let vx = self.vx(i);
        let dt = t - d.t;
        let mut x = d.x + vx * dt;
        if self.periodic {
            x = crate::flight::wrap(x, self.params.width);
        }
        let mut y = d.y + (d.vy - self.half_g * dt) * dt;
        if self.periodic_y {
            y = crate::flight::wrap(y, self.params.height);
        }
        DiskState { x, y, vx, vy: d.vy - self.params.gravity * dt }
    }

    /// Particle i's z (wrapped into [0, D) when periodic) and v_z at time
    /// `t` ≥ its last update (0 and 0 in 2D).
    #[inline]
    pub fn depth_at(&self, i: usize, t: f64) -> (f64, f64) {
        if !D::THREE {
            return (0.0, 0.0);
        }
        let d = &self.disk(i).depth;
        let mut z = d.z() + d.vz() * (t - self.disk(i).t);
        if self.periodic_z {
            z = crate::flight::wrap(z, self.depth);
        }
        (z, d.vz())
    }

    /// The box's depth (0 in 2D).
    pub fn depth(&self) -> f64 {
        self.depth
    }

    /// Total energy Σ m (v²/2 + g y) + I ω²/2 at the current time.
    pub fn total_energy(&self) -> f64 {
        let translational: f64 = (0..self.n())
            .map(|i| {
                let s = self.state_at(i, self.state.now);
                let m = self.kind().mass(i);
                let mut e = 0.5 * m * (s.vx * s.vx + s.vy * s.vy) + m * self.params.gravity * s.y;
                if D::THREE {
                    let vz = self.disk(i).depth.vz();
                    e += 0.5 * m * vz * vz;
                }
                e
            })
            .sum();
        match self.kind().roughness() {
            None => translational,
            Some(_) => translational + self.rotational_energy(),
        }
    }

    /// Pair collisions so far per species pair, row-major species ×
    /// species, counted at [min, max] (empty for one species).
    pub fn species_pair_collisions(&self) -> &[u64] {
        &self.state.species_pairs
    }

    /// Angular velocity of particle i: ω about z for a disk, the 3-vector
    /// ω for a sphere (0 for smooth kinds; spins do not change in free
    /// flight).
    #[inline]
    pub fn spin(&self, i: usize) -> D::Spin {
        match self.kind().roughness() {
            None => D::Spin::default(),
            Some(_) => self.state.disks.spins[i],
        }
    }

    /// The spin of particle i as a 3-vector (a disk's is (0, 0, ω)).
    #[inline]
    pub fn spin_vector(&self, i: usize) -> [f64; 3] {
        self.spin(i).vector()
    }

    /// Moment of inertia I = κ m R² of particle i (0 for smooth kinds).
    #[inline]
    pub fn moment_of_inertia(&self, i: usize) -> f64 {
        match self.kind().roughness() {
            None => 0.0,
            Some(rough) => {
                let r = self.kind().radius(i);
                rough.inertia * self.kind().mass(i) * r * r
            }
        }
    }

    /// Σ I |ω|² / 2 (0 for smooth kinds).
    pub fn rotational_energy(&self) -> f64 {
        (0..self.n()).map(|i| self.spin(i).scaled_square(0.5 * self.moment_of_inertia(i))).sum()
    }

    /// Mean rotational temperature Σ I |ω|² / (f N), with f the rotational
    /// degrees of freedom of one particle (1 for a disk, 3 for a sphere; 0
    /// for smooth kinds).
    pub fn rotational_temperature(&self) -> f64 {
        2.0 * self.rotational_energy() / (<D::Spin as SpinData>::ROTATIONS * self.n()) as f64
    }

    /// Total angular momentum about the origin, Σ m r × v + I ω, now, as a
    /// 3-vector (conserved by pair collisions; a box's walls do not
    /// conserve it). In 2D only its z component is not zero.
    pub fn angular_momentum_vector(&self) -> [f64; 3] {
        let t = self.state.now;
        let mut l = [0.0; 3];
        for i in 0..self.n() {
            let s = self.state_at(i, t);
            let (z, vz) = if D::THREE { self.depth_at(i, t) } else { (0.0, 0.0) };
            let (m, inertia, w) = (self.kind().mass(i), self.moment_of_inertia(i), self.spin_vector(i));
            let (r, v) = ([s.x, s.y, z], [s.vx, s.vy, vz]);
            l[0] += m * (r[1] * v[2] - r[2] * v[1]) + inertia * w[0];
            l[1] += m * (r[2] * v[0] - r[0] * v[2]) + inertia * w[1];
            l[2] += m * (r[0] * v[1] - r[1] * v[0]) + inertia * w[2];
        }
        l
    }

    /// The z component of the total angular momentum, Σ m (x v_y − y v_x)
    /// + I ω_z, now: a disk gas's whole angular momentum.
    pub fn angular_momentum(&self) -> f64 {
        if D::THREE {
            return self.angular_momentum_vector()[2];
        }
        (0..self.n())
            .map(|i| {
                let s = self.state_at(i, self.state.now);
                self.kind().mass(i) * (s.x * s.vy - s.y * s.vx) + self.moment_of_inertia(i) * self.spin_vector(i)[2]
            })
            .sum()
    }

    /// Mean kinetic temperature Σ m v² / dN (per degree of freedom, d the
    /// dimension), now.
    pub fn kinetic_temperature(&self) -> f64 {
        self.kinetic_temperature_at(self.state.now)
    }

    /// The same at a time `t` no earlier than any disk's last update (a
    /// sampling time).
    pub fn kinetic_temperature_at(&self, t: f64) -> f64 {
        let v2: f64 = (0..self.n())
            .map(|i| {
                let s = self.state_at(i, t);
                let vz = self.disk(i).depth.vz();
                self.kind().mass(i) * (s.vx * s.vx + s.vy * s.vy + if D::THREE { vz * vz } else { 0.0 })
            })
            .sum();
        v2 / (D::D * self.n()) as f64
    }

    /// Total horizontal momentum in the fixed-point units of the engine, exact.
    pub fn momentum_x_exact(&self) -> i128 {
        self.state.disks.disks.iter().map(|d| d.pxq as i128).sum()
    }

    /// Total horizontal momentum Σ m v_x.
    pub fn momentum_x(&self) -> f64 {
        self.momentum_x_exact() as f64 * PX_UNIT
    }

    /// Total z momentum of spheres in the engine's fixed-point units, exact
    /// (0 in 2D): conserved bit for bit when the depth is periodic.
    pub fn momentum_z_exact(&self) -> i128 {
        self.state.disks.disks.iter().map(|d| d.depth.pzq() as i128).sum()
    }

    /// Total z momentum Σ m v_z (0 in 2D).
    pub fn momentum_z(&self) -> f64 {
        self.momentum_z_exact() as f64 * PX_UNIT
    }

    /// |E - E0 - injected + dissipated| / |E0|: zero up to round-off.
    pub fn ledger_error(&self) -> f64 {
        let c = &self.state.counters;
        (self.total_energy() - self.state.initial_energy - c.injected() + c.dissipated.value()).abs()
            / self.state.initial_energy.abs()
    }

    /// Every particle's position (x, y, z) now, by index: positions alone,
    /// 24 bytes a particle (the distance audits run at the end of a run,
    /// beside everything the engine holds).
    fn positions_now(&self) -> Vec<[f64; 3]> {
        let now = self.state.now;
        (0..self.n())
            .map(|i| {
                let s = self.state_at(i, now);
                [s.x, s.y, self.depth_at(i, now).0]
            })
            .collect()
    }

    /// Smallest centre-to-centre distance among near pairs, now, in units of
    /// their contact distance (σ for one species; pairs further apart than a
    /// shell cell are not looked at).
    pub fn min_distance(&self) -> f64 {
        let mut best = f64::INFINITY;
        let pos = self.positions_now();
        for i in 0..self.n() {
            self.grid.for_each_around(self.cell_of(i), |k, _| {
                let k = k as usize;
                if k > i {
                    let dx = nearest_image(pos[i][0] - pos[k][0], self.periodic, self.params.width);
                    let dy = nearest_image(pos[i][1] - pos[k][1], self.periodic_y, self.params.height);
                    let dz = nearest_image(pos[i][2] - pos[k][2], self.periodic_z, self.depth);
                    best = best.min((dx * dx + dy * dy + dz * dz).sqrt() / self.kind().contact(i, k));
                }
            });
        }
        best
    }

    /// Smallest centre-to-centre distance over all pairs, now, in units of
    /// their contact distance, from the positions alone (nearest image
    /// along each periodic direction): O(N²) and independent of the
    /// neighbour grid and shells, an audit of them (for N up to a few
    /// thousand).
    pub fn min_distance_all_pairs(&self) -> f64 {
        let pos = self.positions_now();
        let lengths = [self.params.width, self.params.height, self.depth];
        let periodic = [self.periodic, self.periodic_y, self.periodic_z];
        let mut best = f64::INFINITY;
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                let mut r2 = 0.0;
                for a in 0..3 {
                    let d = nearest_image(pos[i][a] - pos[j][a], periodic[a], lengths[a]);
                    r2 += d * d;
                }
                best = best.min(r2.sqrt() / self.kind().contact(i, j));
            }
        }
        best
    }

    /// Number of disk i in the initial state (indices change when the disks
    /// are renumbered; ids never do).
    pub fn disk_id(&self, i: usize) -> u32 {
        self.disk(i).id
    }

    /// Mean length of the neighbour lists (a cost indicator for benchmarks).
    pub fn mean_neighbors(&self) -> f64 {
        (0..self.n()).map(|i| self.neighbors.of(i).len()).sum::<usize>() as f64 / self.n() as f64
    }

    /// Bytes held by each part of the engine (allocated capacities): the
    /// ground state's per-disk arrays, the neighbour lists, the grid, the
    /// calendar.
    pub fn memory(&self) -> [(&'static str, usize); 4] {
        let set = &self.state.disks;
        let state = set.disks.capacity() * std::mem::size_of::<Disk<D>>()
            + set.events.capacity() * std::mem::size_of::<EventCache>()
            + set.last_collision.capacity() * 8
            + set.spins.capacity() * std::mem::size_of::<D::Spin>();
        [
            ("disks", state),
            ("neighbours", self.neighbors.bytes()),
            ("grid", self.grid.bytes()),
            ("calendar", self.calendar.bytes()),
        ]
    }

    /// Advance until `stop`, calling the observer at every sampling time.
    ///
    /// On an x86-64 CPU with AVX2 and BMI2 (x86-64-v3) the event loop runs
    /// in a copy compiled for those instructions, chosen once per process
    /// ([`wide_loop`]); the trajectory is the same bit for bit (no fused
    /// multiply-add is enabled, and Rust never contracts float arithmetic).
    pub fn run<O: Observer<K, D>>(&mut self, stop: Stop, observer: &mut O) -> Result<(), RunError> {
        #[cfg(target_arch = "x86_64")]
        if wide_loop() {
            // SAFETY: `wide_loop` checked that this CPU has every feature
            // `run_x86_64_v3` is compiled for.
            return unsafe { self.run_x86_64_v3(stop, observer) };
        }
        self.run_loop(stop, observer)
    }

    /// [`Simulation::run`]'s event loop compiled for x86-64-v3: the loop and
    /// the steps of an event are `#[inline(always)]` into it, so they get
    /// the wider instruction set (cachegrind at N = 2300: 13% fewer
    /// instructions than the baseline build).
    ///
    /// # Safety
    /// The CPU must have AVX, AVX2, BMI1, BMI2, LZCNT and POPCNT.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,avx2,bmi1,bmi2,lzcnt,popcnt")]
    unsafe fn run_x86_64_v3<O: Observer<K, D>>(&mut self, stop: Stop, observer: &mut O) -> Result<(), RunError> {
        self.wide = true;
        let done = self.run_loop(stop, observer);
        self.wide = false;
        done
    }

    #[inline(always)]
    fn run_loop<O: Observer<K, D>>(&mut self, stop: Stop, observer: &mut O) -> Result<(), RunError> {
        loop {
            let c = &self.state.counters;
            let done = match stop {
                Stop::PairCollisions(n) => c.pair_collisions >= n,
                Stop::WallCollisions(n) => c.wall_collisions >= n,
                Stop::Events(n) => c.events >= n,
                Stop::Time(_) => false,
            };
            if done {
                return Ok(());
            }
            if self.state.counters.events >= self.state.next_renumbering {
                self.renumber_spatially();
                self.state.next_renumbering = self.state.counters.events + RENUMBER_EVERY * self.n() as u64;
            }
            let view = EventView {
                events: &self.state.disks.events,
                disks: &self.state.disks.disks,
                rows: &self.neighbors,
                grid: &self.grid,
                kind: &self.state.disks.kind,
                gravity: self.params.gravity,
                lead: crate::shells::SHELL_LEAD * self.params.shell,
                on: self.prefetch,
                centres: self.prefetch_centres,
            };
            let (t, i) = self.calendar.peek_next(&view);
            if let Stop::Time(t_stop) = stop
                && t > t_stop
            {
                self.sample_until(t_stop, observer);
                self.state.now = self.state.now.max(t_stop);
                return Ok(());
            }
            if !t.is_finite() {
                return Err(RunError::NoEvents(self.state.now));
            }
            self.sample_until(t, observer);
            self.state.now = t;
            self.handle(i, observer);
        }
    }

    #[inline(always)]
    fn sample_until<O: Observer<K, D>>(&mut self, t: f64, observer: &mut O) {
        loop {
            let ts = self.state.samples_taken as f64 * self.state.sample_interval;
            if ts > t {
                return;
            }
            observer.sample(self, ts);
            self.state.samples_taken += 1;
        }
    }

    /// Disk i's pending event: a pair collision, a shell exit or a wall hit.
    #[inline(always)]
    fn handle<O: Observer<K, D>>(&mut self, i: usize, observer: &mut O) {
        self.state.counters.events += 1;
        let e = self.state.disks.events[i];
        if e.is_pair() {
            let j = self.disk(i).partner as usize;
            if self.disk(j).count == self.disk(i).partner_count {
                self.collide(i, j, observer);
            } else {
                // the partner moved on: only the pair candidates changed
                self.state.counters.stale_events += 1;
                self.advance(i);
                self.predict_pairs(i);
                self.schedule(i);
            }
            return;
        }
        self.advance(i);
        if e.is_shell_exit() {
            self.state.counters.shell_rebuilds += 1;
            self.rebuild_shell(i);
            return;
        }
        self.hit_wall(i, e.wall_kind, observer);
        self.predict(i);
    }

    /// Disk i (at the current time) hits the wall of the event code `code`.
    #[inline(always)]
    fn hit_wall<O: Observer<K, D>>(&mut self, i: usize, code: u32, observer: &mut O) {
        match code {
            EV_BOTTOM => self.hit_horizontal_wall(i, Side::Bottom, observer),
            EV_TOP => self.hit_horizontal_wall(i, Side::Top, observer),
            EV_LEFT | EV_RIGHT => {
                let r = self.kind().radius(i);
                let m = self.kind().mass(i);
                let x = if code == EV_LEFT { r } else { self.params.width - r };
                let before = [self.vx(i), self.disk(i).vy];
                self.state.counters.impulse_sides += 2.0 * m * before[0].abs();
                let d = self.disk_mut(i);
                d.x = x;
                d.pxq = -d.pxq;
                d.count = d.count.wrapping_add(1);
                self.state.counters.wall_collisions += 1;
                let wall = if code == EV_LEFT { Wall::Left } else { Wall::Right };
                observer.wall_hit(wall, self.state.now, before, [-before[0], before[1]]);
            }
            EV_FRONT | EV_BACK if D::THREE => {
                let r = self.kind().radius(i);
                let z = if code == EV_FRONT { r } else { self.depth - r };
                let before = [self.vx(i), self.disk(i).vy];
                let d = self.disk_mut(i);
                d.depth.set_z(z);
                d.depth.reverse_z();
                d.count = d.count.wrapping_add(1);
                self.state.counters.wall_collisions += 1;
                let wall = if code == EV_FRONT { Wall::Front } else { Wall::Back };
                observer.wall_hit(wall, self.state.now, before, before);
            }
            _ => {}
        }
    }

    #[inline(always)]
    fn hit_horizontal_wall<O: Observer<K, D>>(&mut self, i: usize, side: Side, observer: &mut O) {
        let (kind, surface) = match side {
            Side::Bottom => (self.params.bottom, 0.0),
            Side::Top => (self.params.top, self.params.height),
        };
        let r = self.kind().radius(i);
        let m = self.kind().mass(i);
        let temperature = self.params.wall_temperature * self.kind().inverse_mass(i);
        let vx = self.vx(i);
        let now = self.state.now;
        let d = &mut self.state.disks.disks[i];
        d.y = kind.contact_height(side, surface, r, d.y, now);
        let before = d.vy;
        let after = kind.rule(side, before, temperature, now, &mut self.state.rng);
        d.vy = after;
        d.count = d.count.wrapping_add(1);
        let wall = if side == Side::Bottom { Wall::Bottom } else { Wall::Top };
        observer.wall_hit(wall, self.state.now, [vx, before], [vx, after]);
        let mut gained = 0.5 * m * (after * after - before * before);
        if let Some(rough) = self.state.disks.kind.roughness()
            && rough.wall_spin == WallSpin::Thermal
            && kind == HorizontalWall::Thermal
        {
            let inertia = rough.inertia * m * r * r;
            let rng = &mut self.state.rng;
            let sd = (self.params.wall_temperature / inertia).sqrt();
            let new = D::Spin::draw(|| rng.sample::<f64, _>(rand_distr::StandardNormal) * sd);
            let w = &mut self.state.disks.spins[i];
            gained += 0.5 * inertia * (new.squared() - w.squared());
            *w = new;
        }
        let c = &mut self.state.counters;
        c.wall_collisions += 1;
        match side {
            Side::Bottom => {
                c.impulse_bottom += m * (after - before);
                if kind.exchanges_energy() {
                    c.injected_bottom.add(gained);
                }
            }
            Side::Top => {
                c.impulse_top += m * (before - after);
                if kind.exchanges_energy() {
                    c.injected_top.add(gained);
                }
            }
        }
    }

    /// Moves disk i to the current time along its trajectory.
    #[inline(always)]
    pub(crate) fn advance(&mut self, i: usize) {
        let now = self.state.now;
        let g = self.params.gravity;
        let half_g = self.half_g;
        let vx = self.vx(i);
        let d = self.disk_mut(i);
        let dt = now - d.t;
        d.x += vx * dt;
        d.y += (d.vy - half_g * dt) * dt;
        d.vy -= g * dt;
        if D::THREE {
            let z = d.depth.z() + d.depth.vz() * dt;
            d.depth.set_z(z);
        }
        d.t = now;
    }

    /// The x, y and z offsets of particle j's image nearest to particle i
    /// (0 along a direction that is not periodic), from their shell centres.
    /// `PY`: whether y may be periodic (false: a planar box with walls
    /// above and below, which looks at x alone, as before 3D).
    /// `WRAP` false: particle i is away from every seam
    /// ([`Simulation::near_seam`]), so no neighbour of it is across one.
    #[inline(always)]
    fn image_offset<const PY: bool, const WRAP: bool>(&self, i: usize, j: usize) -> [f64; 3] {
        if !PY && !D::THREE {
            if !self.periodic {
                return [0.0; 3];
            }
            let w = self.params.width;
            let d = self.disk(i).shell[0] as f64 - self.disk(j).shell[0] as f64;
            let x = if d > 0.5 * w {
                w
            } else if d < -0.5 * w {
                -w
            } else {
                0.0
            };
            return [x, 0.0, 0.0];
        }
        if !WRAP || !self.periodic_any {
            return [0.0; 3];
        }
        // ±w beyond half a period, else 0: the same values as the planar
        // case's branches, as a mask (a coin flip near the seam is no
        // branch to mispredict)
        let nearest = |d: f64, w: f64| if d.abs() > 0.5 * w { w.copysign(d) } else { 0.0 };
        let (a, b) = (self.disk(i), self.disk(j));
        let mut o = [0.0; 3];
        if self.periodic {
            o[0] = nearest(a.shell[0] as f64 - b.shell[0] as f64, self.params.width);
        }
        if self.periodic_y {
            o[1] = nearest(a.shell[1] as f64 - b.shell[1] as f64, self.params.height);
        }
        if D::THREE && self.periodic_z {
            o[2] = nearest(a.depth.shell_z() as f64 - b.depth.shell_z() as f64, self.depth);
        }
        o
    }

    /// Disks i and j collide now: the pair rule ([`crate::collision`]), the
    /// energy lost booked, both re-predicted.
    #[inline(always)]
    fn collide<O: Observer<K, D>>(&mut self, i: usize, j: usize, observer: &mut O) {
        self.advance(i);
        self.advance(j);
        let offset = self.image_offset::<true, true>(i, j);
        let (a, b) = (*self.disk(i), *self.disk(j));
        let (ma, mb) = (self.kind().mass(i), self.kind().mass(j));
        let (inv_a, inv_b) = (self.kind().inverse_mass(i), self.kind().inverse_mass(j));
        let dx = a.x - b.x - offset[0];
        let dy = a.y - b.y - offset[1];
        let (vxa, vxb) = (self.vx(i), self.vx(j));
        // spheres: z, its normal and velocity parts (2D: none of this)
        let (dz, vza, vzb) = if D::THREE {
            (a.depth.z() - b.depth.z() - offset[2], a.depth.vz(), b.depth.vz())
        } else {
            (0.0, 0.0, 0.0)
        };
        let inv = if D::THREE { 1.0 / (dx * dx + dy * dy + dz * dz).sqrt() } else { 1.0 / (dx * dx + dy * dy).sqrt() };
        let (nx, ny) = (dx * inv, dy * inv);
        let nz = dz * inv;
        let mut vn = (vxa - vxb) * nx + (a.vy - b.vy) * ny;
        let mut kinetic_before = ma * vxa * vxa + ma * a.vy * a.vy + mb * vxb * vxb + mb * b.vy * b.vy;
        if D::THREE {
            vn += (vza - vzb) * nz;
            kinetic_before += ma * vza * vza + mb * vzb * vzb;
        }
        let mut restitution = self.kind().restitution(i, j, self.params.restitution);
        let now = self.state.now;
        let last = &mut self.state.disks.last_collision;
        if !last.is_empty() {
            let tc = self.params.tc;
            if now - last[i] < tc || now - last[j] < tc {
                restitution = 1.0;
                self.state.counters.tc_elastic_collisions += 1;
            }
            last[i] = now;
            last[j] = now;
        }
        let contact = Contact { nx, ny, vn, reduced_mass: reduced_mass(ma, mb) };
        let (mut jx, mut jy) = normal_impulse(&contact, restitution);
        // a sphere's normal impulse along z, k n_z
        let mut jz = if D::THREE { normal_impulse_size(&contact, restitution) * nz } else { 0.0 };
        // rough particles: the tangential impulse from the contact points'
        // relative velocity, and the spins it changes (folded away for
        // smooth kinds)
        let mut rotational_lost = 0.0;
        if let Some(rough) = self.kind().roughness()
            && D::THREE
        {
            // spheres: 3-vector spins (collision::rough_sphere_impulse)
            let (ra, rb) = (self.kind().radius(i), self.kind().radius(j));
            let (wa, wb) = (self.state.disks.spins[i].vector(), self.state.disks.spins[j].vector());
            let v12 = [vxa - vxb, a.vy - b.vy, vza - vzb];
            let s = [ra * wa[0] + rb * wb[0], ra * wa[1] + rb * wb[1], ra * wa[2] + rb * wb[2]];
            let (jt, nxj) =
                rough_sphere_impulse([nx, ny, nz], v12, s, contact.reduced_mass, rough.tangential, rough.inertia);
            jx += jt[0];
            jy += jt[1];
            jz += jt[2];
            let (ia, ib) = (rough.inertia * ma * ra * ra, rough.inertia * mb * rb * rb);
            let (ka, kb) = (ra / ia, rb / ib);
            let wa2 = [wa[0] - ka * nxj[0], wa[1] - ka * nxj[1], wa[2] - ka * nxj[2]];
            let wb2 = [wb[0] - kb * nxj[0], wb[1] - kb * nxj[1], wb[2] - kb * nxj[2]];
            self.state.disks.spins[i] = D::Spin::from_vector(wa2);
            self.state.disks.spins[j] = D::Spin::from_vector(wb2);
            let e = |w: [f64; 3]| w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
            rotational_lost = 0.5 * ((ia * e(wa) + ib * e(wb)) - (ia * e(wa2) + ib * e(wb2)));
        } else if let Some(rough) = self.kind().roughness() {
            let (ra, rb) = (self.kind().radius(i), self.kind().radius(j));
            // disks: ω about z
            let (wa, wb) = (self.state.disks.spins[i].vector()[2], self.state.disks.spins[j].vector()[2]);
            let (tx, ty) = (-ny, nx);
            let gt = (vxa - vxb) * tx + (a.vy - b.vy) * ty - (ra * wa + rb * wb);
            let jt = tangential_impulse(contact.reduced_mass, gt, rough.tangential, rough.inertia);
            jx += jt * tx;
            jy += jt * ty;
            let (ia, ib) = (rough.inertia * ma * ra * ra, rough.inertia * mb * rb * rb);
            let (wa2, wb2) = (wa - ra * jt / ia, wb - rb * jt / ib);
            self.state.disks.spins[i] = D::Spin::from_vector([0.0, 0.0, wa2]);
            self.state.disks.spins[j] = D::Spin::from_vector([0.0, 0.0, wb2]);
            rotational_lost = 0.5 * ((ia * wa * wa + ib * wb * wb) - (ia * wa2 * wa2 + ib * wb2 * wb2));
        }
        let jxq = px_to_fixed(jx);
        let jzq = if D::THREE { px_to_fixed(jz) } else { 0 };
        {
            let a = self.disk_mut(i);
            a.pxq += jxq;
            a.vy += jy * inv_a;
            if D::THREE {
                let pzq = a.depth.pzq() + jzq;
                a.depth.set_pzq(pzq, inv_a);
            }
            a.count = a.count.wrapping_add(1);
        }
        {
            let b = self.disk_mut(j);
            b.pxq -= jxq;
            b.vy -= jy * inv_b;
            if D::THREE {
                let pzq = b.depth.pzq() - jzq;
                b.depth.set_pzq(pzq, inv_b);
            }
            b.count = b.count.wrapping_add(1);
        }
        // the virial r_ij · J_i, with J_i's x part as booked (fixed point)
        observer.pair_collision(self.state.now, dx * (jxq as f64 * PX_UNIT) + dy * jy + dz * (jzq as f64 * PX_UNIT));
        let (vxa, vxb) = (self.vx(i), self.vx(j));
        let (vya, vyb) = (self.disk(i).vy, self.disk(j).vy);
        let mut kinetic_after = ma * vxa * vxa + ma * vya * vya + mb * vxb * vxb + mb * vyb * vyb;
        if D::THREE {
            let (vza, vzb) = (self.disk(i).depth.vz(), self.disk(j).depth.vz());
            kinetic_after += ma * vza * vza + mb * vzb * vzb;
        }
        self.state.counters.dissipated.add(0.5 * (kinetic_before - kinetic_after));
        if self.kind().roughness().is_some() {
            self.state.counters.dissipated.add(rotational_lost);
        }
        self.state.counters.pair_collisions += 1;
        let species = self.kind().species_count();
        if species > 1 {
            let (a, b) = (self.kind().species(i), self.kind().species(j));
            self.state.species_pairs[a.min(b) * species + a.max(b)] += 1;
        }
        self.predict(i);
        self.predict(j);
    }

    /// Finds all of disk i's candidate events (disk i must be at the
    /// current time) and schedules the earliest.
    #[inline(always)]
    pub(crate) fn predict(&mut self, i: usize) {
        // walls last: a moving wall's search stops at the disk's next other event
        self.predict_shell(i);
        self.predict_pairs(i);
        self.predict_walls(i);
        self.schedule(i);
    }

    /// Puts disk i's earliest candidate into the calendar.
    #[inline(always)]
    pub(crate) fn schedule(&mut self, i: usize) {
        self.calendar.set(i, self.state.disks.events[i].earliest());
    }

    /// A fresh calendar holding every disk's earliest candidate event.
    pub(crate) fn schedule_all(&mut self) {
        self.calendar.rebuild(&self.state.disks.events[..]);
    }

    /// The next wall hit: bottom and top by their kinds' roots, sides
    /// linear. A moving wall may answer with a time to look again instead
    /// (`EV_RECHECK`); it need not search past the disk's pair and shell
    /// events, which are predicted first.
    #[inline(always)]
    pub(crate) fn predict_walls(&mut self, i: usize) {
        let d = *self.disk(i);
        let vx = self.vx(i);
        let r = self.kind().radius(i);
        let now = self.state.now;
        // static walls never look again: they need no horizon
        let next_event = if self.moving_wall {
            let e = &self.state.disks.events[i];
            e.pair.min(e.shell)
        } else {
            f64::INFINITY
        };
        let horizon = next_event - now;
        let p = &self.params;
        let g = p.gravity;
        let (mut best_t, mut best) = (f64::INFINITY, EV_NONE);
        if !self.periodic_y {
            let hit;
            (best_t, hit) = p.bottom.time_to_hit(Side::Bottom, 0.0, r, d.y, d.vy, g, now, horizon);
            best = if hit { EV_BOTTOM } else { EV_RECHECK };
            let (t_top, hit) = p.top.time_to_hit(Side::Top, p.height, r, d.y, d.vy, g, now, horizon);
            if t_top < best_t {
                best_t = t_top;
                best = if hit { EV_TOP } else { EV_RECHECK };
            }
        }
        if !self.periodic {
            let t = time_to_leave_linear(d.x, vx, r, p.width - r);
            if t < best_t {
                best_t = t;
                best = if vx > 0.0 { EV_RIGHT } else { EV_LEFT };
            }
        }
        if D::THREE && !self.periodic_z {
            let vz = d.depth.vz();
            let t = time_to_leave_linear(d.depth.z(), vz, r, self.depth - r);
            if t < best_t {
                best_t = t;
                best = if vz > 0.0 { EV_BACK } else { EV_FRONT };
            }
        }
        let e = &mut self.state.disks.events[i];
        let mut at = now + best_t;
        if self.moving_wall
            && best == EV_RECHECK
            && next_event.is_finite()
            && (at - next_event).abs() <= 4.0 * f64::EPSILON * next_event.abs()
        {
            // a search cut at the horizon looks again just after the disk's
            // next event, which re-predicts it anyway: never a tie with it
            at = next_event.next_up();
        }
        e.wall = at;
        e.wall_kind = best;
    }

    /// Time until disks i and j touch, both brought to the current time
    /// (+inf when they never do).
    #[inline(always)]
    pub(crate) fn pair_time(&self, d: &Disk<D>, i: usize, j: usize) -> (f64, bool) {
        let rel = if self.periodic_y || D::THREE {
            self.relative_motion::<true, true>(d, i, j)
        } else {
            self.relative_motion::<false, true>(d, i, j)
        };
        pair_collision_candidate_in::<D>(&rel)
    }

    /// Disk i's (`d`) position and velocity relative to disk j's at the
    /// current time, and their contact distance squared: [dx, dy, dvx, dvy,
    /// σ², dz, dvz] (dz and dvz 0 in 2D).
    #[inline(always)]
    fn relative_motion<const PY: bool, const WRAP: bool>(&self, d: &Disk<D>, i: usize, j: usize) -> [f64; 7] {
        let now = self.state.now;
        let (g, half_g) = (self.params.gravity, self.half_g);
        let o = self.disk(j);
        let dt = now - o.t;
        let ovx = self.vx(j);
        let offset = self.image_offset::<PY, WRAP>(i, j);
        let dx = d.x - (o.x + ovx * dt) - offset[0];
        let mut dy = d.y - (o.y + (o.vy - half_g * dt) * dt);
        if PY {
            dy -= offset[1];
        }
        let dvx = self.vx(i) - ovx;
        let dvy = d.vy - (o.vy - g * dt);
        let contact = self.kind().contact(i, j);
        let (dz, dvz) = if D::THREE {
            (d.depth.z() - (o.depth.z() + o.depth.vz() * dt) - offset[2], d.depth.vz() - o.depth.vz())
        } else {
            (0.0, 0.0)
        };
        [dx, dy, dvx, dvy, contact * contact, dz, dvz]
    }

    /// The earliest pair collision of disk i with all its neighbours.
    #[inline(always)]
    pub(crate) fn predict_pairs(&mut self, i: usize) {
        if !D::THREE {
            // the planar box and channel as before 3D, a periodic y with
            // its images always (two copies of the loop in 2D, not three)
            if self.periodic_y {
                self.predict_pairs_in::<true, true>(i);
            } else {
                self.predict_pairs_in::<false, true>(i);
            }
        } else if self.near_seam(i) {
            self.predict_pairs_in::<true, true>(i);
        } else {
            self.predict_pairs_in::<true, false>(i);
        }
    }

    /// Whether particle i's shell centre is within reach of a periodic
    /// seam: closer than 2s + the largest contact distance + the shell's
    /// lead to a face of a periodic direction. Only then can a neighbour's
    /// shell centre be stored across the seam (centres are kept within the
    /// lead of their particle, which is wrapped into the box at each
    /// rebuild), so only then are image offsets looked for.
    #[inline(always)]
    fn near_seam(&self, i: usize) -> bool {
        if !self.periodic_any {
            return false;
        }
        let margin = (2.0 + crate::shells::SHELL_LEAD) * self.params.shell + self.kind().max_diameter();
        let d = self.disk(i);
        let near = |c: f64, length: f64| c < margin || c > length - margin;
        (self.periodic && near(d.shell[0] as f64, self.params.width))
            || (self.periodic_y && near(d.shell[1] as f64, self.params.height))
            || (D::THREE && self.periodic_z && near(d.depth.shell_z() as f64, self.depth))
    }

    /// [`Simulation::predict_pairs`]: y periodic or 3D (`PY`), and images
    /// looked for (`WRAP`, always in the planar case).
    #[inline(always)]
    fn predict_pairs_in<const PY: bool, const WRAP: bool>(&mut self, i: usize) {
        let d = *self.disk(i);
        let mut best_t = f64::INFINITY;
        let mut best = EV_NONE;
        let mut partner_count = 0;
        if self.params.pair_collisions {
            // four neighbours at a time, lanes past the list's end given
            // disk i itself (at the current time, so every difference is 0
            // and b = 0: never a hit); the earliest then taken lane by lane
            // in the list's order, as one by one
            debug_assert!(d.t == self.state.now, "pairs are predicted from the current time");
            let (groups, rest) = self.neighbors.of(i).as_chunks::<LANES>();
            let last = (!rest.is_empty()).then(|| padded(rest, i as u32));
            for js in groups.iter().copied().chain(last) {
                // `pair_time`'s relative motion, lane by lane
                let mut rel = PairLanes::default();
                for (k, &j) in js.iter().enumerate() {
                    let m = self.relative_motion::<PY, WRAP>(&d, i, j as usize);
                    [rel.dx[k], rel.dy[k], rel.dvx[k], rel.dvy[k], rel.sigma2[k]] = [m[0], m[1], m[2], m[3], m[4]];
                    if D::THREE {
                        [rel.dz[k], rel.dvz[k]] = [m[5], m[6]];
                    }
                }
                let (t, hit) = if self.wide {
                    // SAFETY: `wide` is set only while the x86-64-v3 loop
                    // runs, on a CPU with AVX
                    unsafe { rel.candidates_avx::<D>() }
                } else {
                    rel.candidates::<D>()
                };
                for k in 0..LANES {
                    let earlier = hit[k] & (t[k] < best_t);
                    best_t = if earlier { t[k] } else { best_t };
                    best = if earlier { js[k] } else { best };
                    partner_count = if earlier { self.disk(js[k] as usize).count } else { partner_count };
                }
            }
        }
        let now = self.state.now;
        let d = self.disk_mut(i);
        d.partner = best;
        d.partner_count = partner_count;
        self.state.disks.events[i].pair = now + best_t;
    }
}

/// Neighbours whose pair times [`Simulation::predict_pairs`] finds together.
const LANES: usize = 4;

/// The relative positions and velocities of four pairs (and their contact
/// distances squared), for [`pair_collision_candidate`] of all four.
#[derive(Default)]
struct PairLanes {
    dx: [f64; LANES],
    dy: [f64; LANES],
    dvx: [f64; LANES],
    dvy: [f64; LANES],
    sigma2: [f64; LANES],
    /// Spheres only (not read in 2D).
    dz: [f64; LANES],
    dvz: [f64; LANES],
}

impl PairLanes {
    /// Each pair's (time, hit), one by one.
    #[inline(always)]
    fn candidates<D: Dim>(&self) -> ([f64; LANES], [bool; LANES]) {
        let mut t = [0.0; LANES];
        let mut hit = [false; LANES];
        for k in 0..LANES {
            (t[k], hit[k]) = if D::THREE {
                let rel = [self.dx[k], self.dy[k], self.dvx[k], self.dvy[k], self.sigma2[k], self.dz[k], self.dvz[k]];
                pair_collision_candidate_in::<D>(&rel)
            } else {
                pair_collision_candidate(self.dx[k], self.dy[k], self.dvx[k], self.dvy[k], self.sigma2[k])
            };
        }
        (t, hit)
    }

    /// The same in one AVX register a quantity: each lane the scalar
    /// code's operations in its order, so the same bits (`vmaxpd` with 0 as
    /// its second operand is `f64::max(x, 0.0)`, a NaN giving 0; where it
    /// gives −0 and the scalar maximum may give +0, the pair is no hit, b =
    /// 0, or its time is 0 either way). Tested bit for bit against
    /// [`PairLanes::candidates`], and through both event loops.
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    #[inline]
    unsafe fn candidates_avx<D: Dim>(&self) -> ([f64; LANES], [bool; LANES]) {
        use core::arch::x86_64::*;
        // SAFETY: each array is four f64
        let load = |a: &[f64; LANES]| unsafe { _mm256_loadu_pd(a.as_ptr()) };
        let (dx, dy, dvx, dvy) = (load(&self.dx), load(&self.dy), load(&self.dvx), load(&self.dvy));
        let (add, sub, mul) = (_mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd);
        let zero = _mm256_setzero_pd();
        let (b, c, v2) = if D::THREE {
            // the scalar 3D root's order: (x + y) + z
            let (dz, dvz) = (load(&self.dz), load(&self.dvz));
            (
                add(add(mul(dx, dvx), mul(dy, dvy)), mul(dz, dvz)),
                sub(add(add(mul(dx, dx), mul(dy, dy)), mul(dz, dz)), load(&self.sigma2)),
                add(add(mul(dvx, dvx), mul(dvy, dvy)), mul(dvz, dvz)),
            )
        } else {
            (
                add(mul(dx, dvx), mul(dy, dvy)),
                sub(add(mul(dx, dx), mul(dy, dy)), load(&self.sigma2)),
                add(mul(dvx, dvx), mul(dvy, dvy)),
            )
        };
        let disc = sub(mul(b, b), mul(v2, c));
        let root = add(_mm256_xor_pd(b, _mm256_set1_pd(-0.0)), _mm256_sqrt_pd(_mm256_max_pd(disc, zero)));
        let t = _mm256_max_pd(_mm256_div_pd(c, root), zero);
        let hit = _mm256_and_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(b, zero), _mm256_cmp_pd::<_CMP_GE_OQ>(disc, zero));
        let mut out = [0.0; LANES];
        // SAFETY: four f64
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), t) };
        let mask = _mm256_movemask_pd(hit);
        (out, std::array::from_fn(|k| mask >> k & 1 != 0))
    }

    #[cfg(not(target_arch = "x86_64"))]
    unsafe fn candidates_avx<D: Dim>(&self) -> ([f64; LANES], [bool; LANES]) {
        self.candidates::<D>()
    }
}

/// Whether [`Simulation::run`] takes its x86-64-v3 copy of the event loop:
/// the CPU has the features (asked once per process) and the environment
/// variable `GRANCONV_PORTABLE_LOOP` is not set (set, the baseline loop runs:
/// to compare the two, which give the same trajectory bit for bit).
#[cfg(target_arch = "x86_64")]
pub fn wide_loop() -> bool {
    static WIDE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *WIDE.get_or_init(|| cpu_has_x86_64_v3() && std::env::var_os("GRANCONV_PORTABLE_LOOP").is_none())
}

/// Whether this CPU has every feature `run_x86_64_v3` is compiled for.
#[cfg(target_arch = "x86_64")]
fn cpu_has_x86_64_v3() -> bool {
    std::arch::is_x86_feature_detected!("avx")
        && std::arch::is_x86_feature_detected!("avx2")
        && std::arch::is_x86_feature_detected!("bmi1")
        && std::arch::is_x86_feature_detected!("bmi2")
        && std::arch::is_x86_feature_detected!("lzcnt")
        && std::arch::is_x86_feature_detected!("popcnt")
}

/// Elsewhere there is one event loop.
#[cfg(not(target_arch = "x86_64"))]
pub fn wide_loop() -> bool {
    false
}

/// The separation `d` along a direction of length `length`, by the nearest
/// image when the direction is periodic (the distance audits').
#[inline]
fn nearest_image(d: f64, periodic: bool, length: f64) -> f64 {
    if periodic { d - length * (d / length).round() } else { d }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dim::Three;
    use crate::kind::{Grain, Mixture, Roughness};
    use crate::plate::{Plate, Waveform};

    fn params(n: usize, sides: SideWalls, bottom: HorizontalWall) -> Params {
        Params { n, width: 60.0, height: 60.0, bottom, ..crate::shells::tests::params(sides) }
    }

    /// Everything a trajectory leaves behind, as bits.
    fn bits<K: ParticleKind, D: Dim>(s: &Simulation<K, D>) -> Vec<u64> {
        let mut b = vec![s.time().to_bits(), s.counters().events, s.counters().pair_collisions];
        b.push(s.counters().dissipated.value().to_bits());
        b.push(s.counters().injected_bottom.value().to_bits());
        b.extend(s.ground_state().disks.spins.iter().flat_map(|w| w.bits()));
        for d in s.disk_states() {
            b.extend([d.x, d.y, d.vx, d.vy].map(f64::to_bits));
        }
        if D::THREE {
            let mut depth: Vec<(u32, (f64, f64))> =
                (0..s.n()).map(|i| (s.disk_id(i), s.depth_at(i, s.time()))).collect();
            depth.sort_unstable_by_key(|d| d.0);
            b.extend(depth.iter().flat_map(|(_, (z, vz))| [z.to_bits(), vz.to_bits()]));
        }
        b
    }

    /// Four pairs in one AVX register give each pair's scalar time and hit
    /// bit for bit: random approaching and receding pairs, grazing ones
    /// (discriminant 0), overlapping ones, b = 0 (a disk with itself),
    /// signed zeros, tiny and huge values. Times may differ only as +0
    /// against −0 (`f64::max` may return either zero).
    #[test]
    #[cfg(target_arch = "x86_64")]
    fn four_pairs_at_once_give_each_pair_s_bits() {
        if !std::arch::is_x86_feature_detected!("avx") {
            eprintln!("this CPU has no AVX: nothing to compare");
            return;
        }
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let mut rand = move || rng.random::<f64>();
        let special = [0.0, -0.0, 1.0, -1.0, 1e-300, -1e-300, 1e300, 0.5, f64::MIN_POSITIVE];
        let mut pick = |k: u32| -> f64 {
            match k % 4 {
                0 => special[(rand() * special.len() as f64) as usize % special.len()],
                _ => (rand() - 0.5) * 8.0,
            }
        };
        let mut checked = [0usize; 2];
        for round in 0..200_000u32 {
            let mut lanes = PairLanes::default();
            for k in 0..LANES {
                let r = round.wrapping_mul(31).wrapping_add(k as u32);
                lanes.dx[k] = pick(r);
                lanes.dy[k] = pick(r / 4);
                lanes.dvx[k] = pick(r / 16);
                lanes.dvy[k] = pick(r / 64);
                lanes.sigma2[k] = [1.0, 0.81, 2.25][k % 3];
                // (read by the 3D roots only; 0 in a third of the rounds,
                // spheres in the plane)
                if round % 3 != 0 {
                    lanes.dz[k] = pick(r / 128);
                    lanes.dvz[k] = pick(r / 256);
                }
            }
            if round % 7 == 0 {
                // grazing: relative velocity along the normal to the offset
                // at exactly the contact distance
                lanes.dx[0] = 1.0;
                lanes.dy[0] = 0.0;
                lanes.dvx[0] = 0.0;
                lanes.sigma2[0] = 1.0;
                // a disk with itself
                lanes.dx[1] = 0.0;
                lanes.dy[1] = 0.0;
                lanes.dvx[1] = 0.0;
                lanes.dvy[1] = 0.0;
                lanes.dz[..2].fill(0.0);
                lanes.dvz[..2].fill(0.0);
            }
            // disks, then spheres
            for (three, (t, hit)) in [(false, lanes.candidates::<Two>()), (true, lanes.candidates::<Three>())] {
                // SAFETY: the CPU has AVX
                let (t_avx, hit_avx) =
                    unsafe { if three { lanes.candidates_avx::<Three>() } else { lanes.candidates_avx::<Two>() } };
                assert_eq!(hit, hit_avx, "round {round}, 3D {three}");
                for k in 0..LANES {
                    let same = t[k].to_bits() == t_avx[k].to_bits() || (t[k] == 0.0 && t_avx[k] == 0.0);
                    assert!(same, "round {round} lane {k}, 3D {three}: {} against {}", t[k], t_avx[k]);
                    checked[hit[k] as usize] += 1;
                }
            }
        }
        // both kinds of pair were met often
        assert!(checked[0] > 200_000 && checked[1] > 200_000, "{checked:?}");
    }

    /// The x86-64-v3 copy of the event loop and the baseline one give the
    /// same trajectory bit for bit (here by calling both directly; the
    /// fingerprint tests compare whole runs, `GRANCONV_PORTABLE_LOOP` set or
    /// not).
    fn both_loops_agree<K: ParticleKind + Clone>(p: Params, kind: K) {
        both_loops_agree_in::<K, Two>(p, kind);
    }

    fn both_loops_agree_in<K: ParticleKind + Clone, D: Dim>(p: Params, kind: K) {
        let mut a = Simulation::<K, D>::build(p.clone(), kind.clone()).unwrap();
        let mut b = Simulation::<K, D>::build(p, kind).unwrap();
        let stop = Stop::PairCollisions(150_000);
        a.run_loop(stop, &mut ()).unwrap();
        // the CPU's features, not `wide_loop`: GRANCONV_PORTABLE_LOOP in the
        // test's environment must not turn this into baseline against baseline
        #[cfg(target_arch = "x86_64")]
        if cpu_has_x86_64_v3() {
            // SAFETY: the CPU has every feature run_x86_64_v3 needs.
            unsafe { b.run_x86_64_v3(stop, &mut ()) }.unwrap();
        } else {
            eprintln!("this CPU has no x86-64-v3: only the baseline loop ran");
            b.run_loop(stop, &mut ()).unwrap();
        }
        #[cfg(not(target_arch = "x86_64"))]
        b.run_loop(stop, &mut ()).unwrap();
        assert!(a.counters().pair_collisions >= 150_000);
        assert_eq!(bits(&a), bits(&b));
    }

    /// Spheres: a periodic cube (four pairs of 3D roots at once in AVX,
    /// images) and a quasi-2D box under gravity with depth walls.
    #[test]
    fn both_event_loops_give_spheres_bit_for_bit() {
        use crate::dim::DepthBox;
        let side = (1500.0 * std::f64::consts::PI / (6.0 * 0.3f64)).cbrt();
        let cube = Params {
            n: 1500,
            width: side,
            height: side,
            gravity: 0.0,
            restitution: 0.95,
            bottom: HorizontalWall::Elastic,
            top: HorizontalWall::Elastic,
            shell: 0.15,
            depth: Some(DepthBox { length: side, walls: SideWalls::Periodic }),
            periodic_y: true,
            ..params(1500, SideWalls::Periodic, HorizontalWall::Elastic)
        };
        both_loops_agree_in::<Monodisperse, Three>(cube, Monodisperse);
        let slab = Params {
            depth: Some(DepthBox { length: 4.0, walls: SideWalls::Elastic }),
            ..params(600, SideWalls::Periodic, HorizontalWall::Thermal)
        };
        both_loops_agree_in::<Monodisperse, Three>(slab.clone(), Monodisperse);
        // rough spheres of two sizes (3-vector spins, thermal spins at the base)
        let grains: Vec<Grain> =
            (0..600).map(|k| if k % 5 == 0 { Grain::new(1.4, 2.7, 1) } else { Grain::new(1.0, 1.0, 0) }).collect();
        let roughness = Some(Roughness { tangential: 0.3, inertia: 0.4, wall_spin: WallSpin::Thermal });
        let mix = Mixture { grains, species: 2, pair_restitution: None, roughness };
        both_loops_agree_in::<Mixture, Three>(slab, mix);
    }

    #[test]
    fn both_event_loops_give_the_paper_box_bit_for_bit() {
        both_loops_agree(params(1000, SideWalls::Elastic, HorizontalWall::Thermal), Monodisperse);
    }

    #[test]
    fn both_event_loops_give_a_rough_binary_mixture_in_a_channel_bit_for_bit() {
        let n = 800;
        let grains =
            (0..n).map(|k| if k % 5 == 0 { Grain::new(2.0, 4.0, 1) } else { Grain::new(1.0, 1.0, 0) }).collect();
        let roughness = Some(Roughness { tangential: 0.5, inertia: 0.5, wall_spin: WallSpin::Thermal });
        let mix = Mixture { grains, species: 2, pair_restitution: None, roughness };
        both_loops_agree(params(n, SideWalls::Periodic, HorizontalWall::Thermal), mix);
    }

    #[test]
    fn both_event_loops_give_a_vibrating_base_bit_for_bit() {
        let plate = Plate { amplitude: 0.5, frequency: 0.2, phase: 0.0, waveform: Waveform::Sine, restitution: 1.0 };
        both_loops_agree(params(1000, SideWalls::Periodic, HorizontalWall::Vibrating(plate)), Monodisperse);
    }
}
