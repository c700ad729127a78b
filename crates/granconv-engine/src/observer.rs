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
use crate::kind::{Monodisperse, ParticleKind};

pub trait Observer<K: ParticleKind = Monodisperse> {
    /// The state at a uniform sampling time `time` (disks are at their own
    /// last update; [`Simulation::state_at`] extrapolates them to `time`).
    #[inline(always)]
    fn sample(&mut self, sim: &Simulation<K>, time: f64) {
        let _ = (sim, time);
    }
    /// A disk hit `wall` at `time`; velocities (vx, vy) before and after.
    #[inline(always)]
    fn wall_hit(&mut self, wall: Wall, time: f64, before: [f64; 2], after: [f64; 2]) {
        let _ = (wall, time, before, after);
    }
    /// The end of an averaging window (called by the run driver, never by
    /// the engine's event loop).
    #[inline(always)]
    fn end_window(&mut self, sim: &Simulation<K>) {
        let _ = sim;
    }
}

impl<K: ParticleKind> Observer<K> for () {}

impl<K: ParticleKind, O: Observer<K> + ?Sized> Observer<K> for &mut O {
    #[inline(always)]
    fn sample(&mut self, sim: &Simulation<K>, time: f64) {
        (**self).sample(sim, time);
    }
    #[inline(always)]
    fn wall_hit(&mut self, wall: Wall, time: f64, before: [f64; 2], after: [f64; 2]) {
        (**self).wall_hit(wall, time, before, after);
    }
    #[inline(always)]
    fn end_window(&mut self, sim: &Simulation<K>) {
        (**self).end_window(sim);
    }
}

impl<K: ParticleKind, O: Observer<K>> Observer<K> for Option<O> {
    #[inline(always)]
    fn sample(&mut self, sim: &Simulation<K>, time: f64) {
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
    fn end_window(&mut self, sim: &Simulation<K>) {
        if let Some(o) = self {
            o.end_window(sim);
        }
    }
}

macro_rules! tuple_observer {
    ($($name:ident . $index:tt),+) => {
        impl<K: ParticleKind, $($name: Observer<K>),+> Observer<K> for ($($name,)+) {
            #[inline(always)]
            fn sample(&mut self, sim: &Simulation<K>, time: f64) {
                $(self.$index.sample(sim, time);)+
            }
            #[inline(always)]
            fn wall_hit(&mut self, wall: Wall, time: f64, before: [f64; 2], after: [f64; 2]) {
                $(self.$index.wall_hit(wall, time, before, after);)+
            }
            #[inline(always)]
            fn end_window(&mut self, sim: &Simulation<K>) {
                $(self.$index.end_window(sim);)+
            }
        }
    };
}

tuple_observer!(A.0, B.1);
tuple_observer!(A.0, B.1, C.2);
tuple_observer!(A.0, B.1, C.2, D.3);
