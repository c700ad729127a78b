//! Observers: what a run measures, told of uniform sampling times and wall
//! hits, and (by whoever drives the run) of the end of each averaging
//! window. Observers only look: they get `&Simulation` and never change the
//! trajectory.
//!
//! The calls are static (the event loop is generic over the observer), so
//! an observer that ignores an event costs nothing. Several observers run
//! at once as a tuple, `(a, b)` or `(a, b, c)`, each told in turn; `()` is
//! the observer that does nothing, and `Option<O>` is `O` when present.

use crate::Simulation;
use crate::boundary::Wall;
use crate::dim::{Dim, Two};
use crate::kind::{Monodisperse, ParticleKind};

pub trait Observer<K: ParticleKind = Monodisperse, D: Dim = Two> {
    /// The state at a uniform sampling time `time` (disks are at their own
    /// last update; [`Simulation::state_at`] extrapolates them to `time`).
    #[inline(always)]
    fn sample(&mut self, sim: &Simulation<K, D>, time: f64) {
        let _ = (sim, time);
    }
    /// A disk hit `wall` at `time`; velocities (vx, vy) before and after
    /// (a depth wall of a 3D box changes v_z alone: both the same).
    #[inline(always)]
    fn wall_hit(&mut self, wall: Wall, time: f64, before: [f64; 2], after: [f64; 2]) {
        let _ = (wall, time, before, after);
    }
    /// A pair collision at `time`: `virial` is r_ij · J_i, the contact
    /// vector from j to i (nearest image) dotted with the impulse i took,
    /// whose sum over collisions per unit time and volume, divided by the
    /// dimension, is the collisional pressure (docs/MODEL.md).
    #[inline(always)]
    fn pair_collision(&mut self, time: f64, virial: f64) {
        let _ = (time, virial);
    }
    /// The end of an averaging window (called by the run driver, never by
    /// the engine's event loop).
    #[inline(always)]
    fn end_window(&mut self, sim: &Simulation<K, D>) {
        let _ = sim;
    }
}

impl<K: ParticleKind, D: Dim> Observer<K, D> for () {}

impl<K: ParticleKind, D: Dim, O: Observer<K, D> + ?Sized> Observer<K, D> for &mut O {
    #[inline(always)]
    fn sample(&mut self, sim: &Simulation<K, D>, time: f64) {
        (**self).sample(sim, time);
    }
    #[inline(always)]
    fn wall_hit(&mut self, wall: Wall, time: f64, before: [f64; 2], after: [f64; 2]) {
        (**self).wall_hit(wall, time, before, after);
    }
    #[inline(always)]
    fn pair_collision(&mut self, time: f64, virial: f64) {
        (**self).pair_collision(time, virial);
    }
    #[inline(always)]
    fn end_window(&mut self, sim: &Simulation<K, D>) {
        (**self).end_window(sim);
    }
}

impl<K: ParticleKind, D: Dim, O: Observer<K, D>> Observer<K, D> for Option<O> {
    #[inline(always)]
    fn sample(&mut self, sim: &Simulation<K, D>, time: f64) {
        if let Some(o) = self {
            o.sample(sim, time);
        }
    }
    #[inline(always)]
    fn wall_hit(&mut self, wall: Wall, time: f64, before: [f64; 2], after: [f64; 2]) {
        if let Some(o) = self {
            o.wall_hit(wall, time, before, after);
        }
    }
    #[inline(always)]
    fn pair_collision(&mut self, time: f64, virial: f64) {
        if let Some(o) = self {
            o.pair_collision(time, virial);
        }
    }
    #[inline(always)]
    fn end_window(&mut self, sim: &Simulation<K, D>) {
        if let Some(o) = self {
            o.end_window(sim);
        }
    }
}

macro_rules! tuple_observer {
    ($($name:ident . $index:tt),+) => {
        impl<K: ParticleKind, Dm: Dim, $($name: Observer<K, Dm>),+> Observer<K, Dm> for ($($name,)+) {
            #[inline(always)]
            fn sample(&mut self, sim: &Simulation<K, Dm>, time: f64) {
                $(self.$index.sample(sim, time);)+
            }
            #[inline(always)]
            fn wall_hit(&mut self, wall: Wall, time: f64, before: [f64; 2], after: [f64; 2]) {
                $(self.$index.wall_hit(wall, time, before, after);)+
            }
            #[inline(always)]
            fn pair_collision(&mut self, time: f64, virial: f64) {
                $(self.$index.pair_collision(time, virial);)+
            }
            #[inline(always)]
            fn end_window(&mut self, sim: &Simulation<K, Dm>) {
                $(self.$index.end_window(sim);)+
            }
        }
    };
}

tuple_observer!(A.0, B.1);
tuple_observer!(A.0, B.1, C.2);
tuple_observer!(A.0, B.1, C.2, D.3);
