//! The vibrating base (docs/MODEL.md, "The vibrating base"): a plate that
//! moves up and down, its exact contact times with disks on their
//! parabolas, and its collision rule.
//!
//! The plate's surface is at y_p(t) ≥ 0 and never above 2A, so the box
//! [0, W] × [0, L] keeps holding every disk and heights are measured from
//! the plate's lowest position:
//! - sine: y_p(t) = A (1 + sin(ωt + φ)), velocity V = Aω cos(ωt + φ);
//! - sawtooth: y_p(t) = 2A · frac((ωt + φ)/2π): the plate rises at the
//!   constant speed V = 2Af and drops back to 0 at once at the end of each
//!   period (the idealisation of kinetic theories of vibrated gases).
//!
//! A disk of radius R touches the plate when its height gap
//! h(s) = y(s) − R − y_p(now + s) reaches 0. Contacts can only happen while
//! the disk's centre is in the plate's band [R, 2A + R]; above it the next
//! entry into the band is a plain parabola root, and the engine is asked to
//! look again then (a "recheck", not a collision). Inside the band:
//! - sine: the first root of h is bracketed by interval halving with
//!   Taylor bounds: h'' = −g + Aω² sin(…) lies in [−g − Aω², Aω² − g], so
//!   on an interval [a, b] h stays above the parabolas
//!   h(a) + h'(a)(t − a) − M(t − a)²/2 and h(b) + h'(b)(t − b) − M(t − b)²/2
//!   (M = g + Aω²); an interval where both bounds stay positive holds no
//!   root, one where h(b) ≤ 0 and h' is provably negative holds exactly
//!   one, found by safeguarded Newton steps. Nothing is missed, however the
//!   disk grazes the plate or the plate catches it from below;
//! - sawtooth: on each rise h is a quadratic, solved exactly without
//!   cancellation ([`crate::flight::time_to_fall`]); each drop ends one
//!   piece of the search and the next rise starts with the gap grown by 2A.
//!   The drop needs no event of a disk: the plate leaves every disk.
//!
//! The rule, in the plate's frame: v_y' − V = e_p |v_y − V|, at least
//! [`MIN_SEPARATION`] so that a disk always leaves the plate.

use crate::flight::{time_to_fall, time_to_rise};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// The shape of the plate's motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Waveform {
    /// y_p = A (1 + sin(ωt + φ)).
    Sine,
    /// Rises from 0 to 2A at speed 2Af, then drops back at once.
    Sawtooth,
}

impl std::fmt::Display for Waveform {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Waveform::Sine => "sine",
            Waveform::Sawtooth => "sawtooth",
        })
    }
}

/// Relative speed (in the plate's frame) a disk leaves the plate with at
/// least: a grazing contact then still separates, and the next search
/// starts from a disk provably above the plate.
pub const MIN_SEPARATION: f64 = 1e-7;

/// Gap below which a disk counts as touching the plate.
const TOUCH: f64 = 1e-12;

/// A vibrating plate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plate {
    /// A, in σ (the plate moves between 0 and 2A).
    pub amplitude: f64,
    /// f, per unit time (ω = 2πf).
    pub frequency: f64,
    /// φ, in radians.
    pub phase: f64,
    pub waveform: Waveform,
    /// e_p: the normal restitution in the plate's frame (1: elastic).
    pub restitution: f64,
}

impl Plate {
    pub fn omega(&self) -> f64 {
        TAU * self.frequency
    }
    pub fn period(&self) -> f64 {
        1.0 / self.frequency
    }
    /// The highest point the plate reaches (2A).
    pub fn reach(&self) -> f64 {
        2.0 * self.amplitude
    }

    /// The phase ωt + φ reduced to one period before multiplying, so that
    /// long runs keep the phase to round-off of t mod T.
    #[inline(always)]
    fn angle(&self, t: f64) -> f64 {
        self.omega() * t.rem_euclid(self.period()) + self.phase
    }

    /// The fraction of the sawtooth's rise done at time t, in [0, 1).
    #[inline(always)]
    fn ramp(&self, t: f64) -> f64 {
        let u = self.angle(t) / TAU;
        let u = u - u.floor();
        if u >= 1.0 { 0.0 } else { u }
    }

    /// y_p(t).
    pub fn position(&self, t: f64) -> f64 {
        match self.waveform {
            Waveform::Sine => self.amplitude * (1.0 + self.angle(t).sin()),
            Waveform::Sawtooth => self.reach() * self.ramp(t),
        }
    }

    /// V(t) = dy_p/dt (the sawtooth's drops are not velocities).
    pub fn velocity(&self, t: f64) -> f64 {
        match self.waveform {
            Waveform::Sine => self.amplitude * self.omega() * self.angle(t).cos(),
            Waveform::Sawtooth => self.reach() * self.frequency,
        }
    }

    /// ⟨V²⟩ over a period: A²ω²/2 (sine), (2Af)² (sawtooth).
    pub fn mean_square_velocity(&self) -> f64 {
        match self.waveform {
            Waveform::Sine => 0.5 * (self.amplitude * self.omega()).powi(2),
            Waveform::Sawtooth => (self.reach() * self.frequency).powi(2),
        }
    }

    /// Γ = Aω²/g, the plate's peak acceleration in units of g (for the
    /// sawtooth the same number, A being half its stroke).
    pub fn gamma(&self, g: f64) -> f64 {
        self.amplitude * self.omega().powi(2) / g
    }

    /// S = A²ω²/(gσ) (σ = 1), the shaking strength.
    pub fn shaking_strength(&self, g: f64) -> f64 {
        (self.amplitude * self.omega()).powi(2) / g
    }

    /// The plate's height where disk `y` (its centre, radius R) touches it
    /// at time t: y_p(t) + R. At a sawtooth's drop the plate is taken on
    /// the side of the jump the disk is on.
    pub fn contact_height(&self, t: f64, radius: f64, y: f64) -> f64 {
        let p = self.position(t);
        let p =
            if self.waveform == Waveform::Sawtooth && y - radius - p > self.amplitude { p + self.reach() } else { p };
        p + radius
    }

    /// The new vertical velocity of a disk arriving with `vy` at time t:
    /// v' = V + max(e_p |vy − V|, MIN_SEPARATION).
    pub fn rule(&self, vy: f64, t: f64) -> f64 {
        let v = self.velocity(t);
        v + (self.restitution * (vy - v).abs()).max(MIN_SEPARATION)
    }

    /// When a disk of radius R at height y with vertical velocity vy under
    /// gravity g, at time `now`, touches the plate: `(s, true)` with s the
    /// time from now, or `(s, false)` when nothing happens before s and the
    /// disk must be looked at again then (s may be +inf). The search need
    /// not look past `horizon` (a time by which the disk has another event).
    pub fn time_to_hit(&self, radius: f64, y: f64, vy: f64, g: f64, now: f64, horizon: f64) -> (f64, bool) {
        let top = self.reach() + radius;
        // where the disk's stay in the band begins and ends
        let start = if y > top {
            let enter = time_to_fall(y - top, vy, g);
            if enter > horizon {
                return (enter, false);
            }
            enter
        } else {
            0.0
        };
        let exit = if start == 0.0 && vy > 0.0 { time_to_rise(top - y, vy, g) } else { f64::INFINITY };
        let floor = time_to_fall(y - radius, vy, g);
        let stay_end = exit.min(floor);
        let end = stay_end.min(horizon.max(start)).min(start + 2.0 * self.period());
        let gap = |s: f64| -> (f64, f64) {
            let t = now + s;
            (y + (vy - 0.5 * g * s) * s - radius - self.position(t), vy - g * s - self.velocity(t))
        };
        let (h0, d0) = gap(start);
        // touching and leaving (just bounced): the gap is taken as exactly 0
        let lifting = h0 <= TOUCH;
        if lifting && d0 <= 0.0 {
            return (start, true);
        }
        let found = match self.waveform {
            Waveform::Sine => self.sine_root(&gap, start, end, g, lifting.then_some(d0), y),
            Waveform::Sawtooth => self.sawtooth_root(radius, y, vy, g, now, start, end, lifting),
        };
        match found {
            Some(s) => (s, true),
            None if end == exit => {
                // out of the band on the way up: back at its top after 2 v/g
                let v_exit = vy - g * exit;
                (if g > 0.0 { exit + 2.0 * v_exit.max(0.0) / g } else { f64::INFINITY }, false)
            }
            None => (end, false),
        }
    }

    /// The first root of the sine gap in [start, end], h(start) > 0; or,
    /// when the disk lifts off the plate at `start` with relative speed
    /// `lift` = h'(start) > 0, the first root after it.
    fn sine_root(
        &self,
        gap: &impl Fn(f64) -> (f64, f64),
        start: f64,
        end: f64,
        g: f64,
        lift: Option<f64>,
        height: f64,
    ) -> Option<f64> {
        let aw2 = self.amplitude * self.omega().powi(2);
        // the gap is a difference of heights ~ `height`: a few ulps of it
        let noise = 4.0 * f64::EPSILON * (height.abs() + 1.0);
        let bounds = Bounds { m_lo: g + aw2, m_hi: (aw2 - g).max(0.0), noise };
        let (a, floor) = match lift {
            // h ≥ d s − M s²/2 > 0 up to s = 2d/M: start at its top, d²/2M
            Some(d) => (start + d / bounds.m_lo, 0.5 * d * d / bounds.m_lo),
            None => (start, 0.0),
        };
        if end <= a {
            return None;
        }
        let (ha, da) = gap(a);
        // after a lift-off the gap is known to be positive here: a
        // computed h ≤ 0 is round-off
        let ha = if lift.is_some() { ha.max(floor) } else { ha };
        if ha <= 0.0 {
            return Some(a);
        }
        let (hb, db) = gap(end);
        first_root(gap, &bounds, [a, ha, da], [end, hb, db], 0)
    }

    /// The first root on the sawtooth's successive rises in [a, end].
    #[allow(clippy::too_many_arguments)]
    fn sawtooth_root(
        &self,
        radius: f64,
        y: f64,
        vy: f64,
        g: f64,
        now: f64,
        a: f64,
        end: f64,
        lifting: bool,
    ) -> Option<f64> {
        let period = self.period();
        let speed = self.reach() * self.frequency;
        let mut s = a;
        // the plate's height at s, and the time of its next drop
        let mut height = self.position(now + s);
        let mut drop = s + (1.0 - self.ramp(now + s)) * period;
        for piece in 0..1_000_000 {
            if s >= end {
                return None;
            }
            let mut h = y + (vy - 0.5 * g * s) * s - radius - height;
            if piece == 0 && lifting {
                h = h.max(0.0);
            }
            let dh = vy - g * s - speed;
            let piece_end = drop.min(end);
            if h <= 0.0 && !(piece == 0 && lifting) {
                return Some(s);
            }
            let u = time_to_fall(h, dh, g);
            if s + u <= piece_end {
                return Some(s + u);
            }
            s = drop;
            height = 0.0;
            drop += period;
        }
        None
    }
}

/// Bounds on the gap's second derivative, −m_lo ≤ h'' ≤ m_hi, and the
/// gap's round-off.
struct Bounds {
    m_lo: f64,
    m_hi: f64,
    noise: f64,
}

/// The first root of h in [a, b] given h(a) > 0: `a` and `b` are
/// [t, h(t), h'(t)].
fn first_root(gap: &impl Fn(f64) -> (f64, f64), k: &Bounds, a: [f64; 3], b: [f64; 3], depth: u32) -> Option<f64> {
    let [ta, ha, da] = a;
    let [tb, hb, db] = b;
    let w = tb - ta;
    if hb <= 0.0 && da + k.m_hi * w < 0.0 {
        // h' < 0 on all of [a, b]: exactly one root
        return Some(refine(gap, a, b, k.noise));
    }
    if hb > 0.0 {
        let half = 0.5 * w;
        let left = ha + half * (da - 0.5 * k.m_lo * half);
        let right = hb - half * (db + 0.5 * k.m_lo * half);
        if left > 0.0 && right > 0.0 {
            return None;
        }
    }
    if w <= 1e-13 * tb.abs().max(1.0) || depth > 200 {
        // an unresolved graze, shallower than M w² / 8
        return if hb <= 0.0 { Some(ta) } else { None };
    }
    let tm = ta + 0.5 * w;
    let (hm, dm) = gap(tm);
    let m = [tm, hm, dm];
    if hm <= 0.0 {
        return Some(first_root(gap, k, a, m, depth + 1).unwrap_or(tm));
    }
    first_root(gap, k, a, m, depth + 1).or_else(|| first_root(gap, k, m, b, depth + 1))
}

/// The one root of a decreasing h in [a, b] (h(a) > 0 ≥ h(b)): Newton
/// steps kept inside the bracket, bisection when one would leave it; stops
/// when the bracket is down to round-off or the gap to `noise` (its
/// round-off: the time is then known to noise / |h'|).
fn refine(gap: &impl Fn(f64) -> (f64, f64), a: [f64; 3], b: [f64; 3], noise: f64) -> f64 {
    let (mut lo, mut hi) = (a[0], b[0]);
    let (mut t, mut h, mut d) = (a[0], a[1], a[2]);
    for _ in 0..100 {
        let tol = 4.0 * f64::EPSILON * hi.abs().max(1e-300);
        if hi - lo <= tol {
            return lo;
        }
        let newton = t - h / d;
        let inside = d < 0.0 && newton > lo && newton < hi;
        let next = if inside { newton } else { 0.5 * (lo + hi) };
        let step = (next - t).abs();
        t = next;
        (h, d) = gap(t);
        if h > 0.0 {
            lo = t;
        } else if h < 0.0 {
            hi = t;
        } else {
            return t;
        }
        if h.abs() <= noise || (inside && step <= tol) {
            // t is the root to round-off
            return t;
        }
    }
    lo
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(a: f64, f: f64) -> Plate {
        Plate { amplitude: a, frequency: f, phase: 0.3, waveform: Waveform::Sine, restitution: 1.0 }
    }

    #[test]
    fn the_plate_moves_between_zero_and_twice_the_amplitude() {
        for waveform in [Waveform::Sine, Waveform::Sawtooth] {
            let p = Plate { waveform, ..sine(0.05, 2.0) };
            for k in 0..1000 {
                let t = k as f64 * 0.0137;
                let y = p.position(t);
                assert!((0.0..=0.1 + 1e-15).contains(&y), "{waveform} {t} {y}");
            }
        }
    }

    #[test]
    fn the_sine_velocity_is_the_derivative_of_the_position() {
        let p = sine(0.05, 2.0);
        for k in 0..100 {
            let t = 1.0 + k as f64 * 0.031;
            let h = 1e-6;
            let numeric = (p.position(t + h) - p.position(t - h)) / (2.0 * h);
            assert!((numeric - p.velocity(t)).abs() < 1e-8);
        }
    }

    #[test]
    fn a_disk_resting_on_a_rising_plate_is_hit_at_once_and_leaves_faster() {
        let p = sine(0.05, 2.0);
        let t = 0.0; // angle 0.3: rising
        let y = p.position(t) + 0.5;
        let (s, hit) = p.time_to_hit(0.5, y, 0.0, 1.0, t, 10.0);
        assert!(hit && s == 0.0);
        let v = p.rule(0.0, t);
        assert!((v - 2.0 * p.velocity(t)).abs() < 1e-12);
    }
}

/// The contact times against a brute-force search (the engine's tests and
/// `granconv validate` both use it): random disks far above the plate, in
/// its band, resting on it, rising slowly while the plate catches them
/// from below, just lifted off, and grazing it; for each, the first sign
/// change of the gap h(s) = y(s) − R − y_p(now + s) found by a scan of
/// 2000 steps per period and bisection, against [`Plate::time_to_hit`]
/// followed through its look-again answers as the engine follows them.
pub mod audit {
    use super::{Plate, Waveform};
    use rand::rngs::Xoshiro256PlusPlus;
    use rand::{RngExt, SeedableRng};

    const R: f64 = 0.5;

    /// What an audit found.
    #[derive(Clone, Debug, Default)]
    pub struct Audit {
        pub cases: usize,
        /// Both found the same contact.
        pub hits: usize,
        /// The prediction found a contact between two scan points that a
        /// finer scan around it confirmed.
        pub grazes: usize,
        /// Neither found a contact within the horizon.
        pub misses: usize,
        /// Largest |t_predicted − t_brute| over contacts whose time the
        /// gap's round-off over the approach speed fixes to 1e-11 or
        /// better (slower, grazing approaches are known only to that).
        pub worst: f64,
        /// The cases that disagree, described.
        pub failures: Vec<String>,
    }

    struct Case {
        plate: Plate,
        g: f64,
        now: f64,
        y: f64,
        vy: f64,
        horizon: f64,
    }

    impl Case {
        fn gap(&self, s: f64) -> f64 {
            self.y + (self.vy - 0.5 * self.g * s) * s - R - self.plate.position(self.now + s)
        }
        /// |h'(s)|: how fast the disk and the plate approach.
        fn approach(&self, s: f64) -> f64 {
            (self.vy - self.g * s - self.plate.velocity(self.now + s)).abs()
        }
        /// How well the gap is known: 4 ulps of the absolute time times
        /// the plate's top speed, plus 1e-14 σ.
        fn round_off(&self) -> f64 {
            let ulp = (self.now + 3.0 * self.plate.period()) * f64::EPSILON;
            1e-14 + 4.0 * ulp * 2.0 * self.plate.amplitude * self.plate.omega()
        }
        fn describe(&self) -> String {
            let p = &self.plate;
            format!(
                "A {} f {} φ {} g {} now {} y {} vy {} horizon {}",
                p.amplitude, p.frequency, p.phase, self.g, self.now, self.y, self.vy, self.horizon
            )
        }

        /// The first s in (0, s_max] where the gap is ≤ 0: a scan of
        /// `steps` steps per period, then bisection to 1e-14.
        fn brute_force(&self, s_max: f64, steps: f64) -> Option<f64> {
            let ds = self.plate.period() / steps;
            let mut a = 0.0;
            while a < s_max {
                let b = (a + ds).min(s_max);
                if self.gap(b) <= 0.0 {
                    let (mut lo, mut hi) = (a, b);
                    while hi - lo > 1e-14 * hi.max(1.0) {
                        let m = 0.5 * (lo + hi);
                        if self.gap(m) > 0.0 { lo = m } else { hi = m }
                    }
                    return Some(lo);
                }
                a = b;
            }
            None
        }

        /// The prediction, following the look-again answers (the disk
        /// moved along its parabola to each) up to `s_max`; Err when a
        /// look-again answer does not move on.
        fn predicted(&self, s_max: f64) -> Result<Option<f64>, String> {
            let (mut s, mut y, mut vy) = (0.0, self.y, self.vy);
            for _ in 0..100_000 {
                let (t, hit) = self.plate.time_to_hit(R, y, vy, self.g, self.now + s, self.horizon);
                if hit {
                    return Ok(Some(s + t).filter(|&a| a <= s_max));
                }
                if s + t > s_max {
                    return Ok(None);
                }
                if t <= 0.0 && self.horizon > 0.0 {
                    return Err(format!("a look-again answer {t} that does not move on at s = {s}"));
                }
                s += t;
                y = self.y + (self.vy - 0.5 * self.g * s) * s;
                vy = self.vy - self.g * s;
            }
            Err("no answer after 10⁵ look-again steps".into())
        }
    }

    fn random_case(rng: &mut Xoshiro256PlusPlus, waveform: Waveform) -> Case {
        let plate = Plate {
            amplitude: 10f64.powf(rng.random_range(-2.5..-0.5)),
            frequency: 10f64.powf(rng.random_range(-1.0..0.7)),
            phase: rng.random_range(0.0..std::f64::consts::TAU),
            waveform,
            restitution: 1.0,
        };
        let g = if rng.random_bool(0.1) { 0.0 } else { 10f64.powf(rng.random_range(-3.0..0.5)) };
        let now = rng.random_range(0.0..1e3);
        let surface = plate.position(now) + R;
        let aw = plate.amplitude * plate.omega();
        let (y, vy) = match rng.random_range(0..5) {
            // anywhere up to a few strokes above the plate
            0 => (surface + rng.random_range(0.0..4.0) * plate.reach(), rng.random_range(-2.0..2.0)),
            // in the band, slow
            1 => (surface + rng.random_range(0.0..1.0) * plate.reach(), rng.random_range(-1.0..1.0) * aw),
            // just above, moving with the plate (caught from below, or resting)
            2 => (surface + 1e-9 * rng.random::<f64>(), plate.velocity(now) + rng.random_range(-0.01..0.01) * aw),
            // just lifted off
            3 => (surface, plate.velocity(now) + rng.random_range(1e-6..0.1) * aw.max(1e-3)),
            // tangent to the plate at a later time s*, shifted by ±1e-9: grazes
            _ => {
                let s = rng.random_range(0.0..plate.period());
                let t = now + s;
                let v = plate.velocity(t);
                let h = plate.position(t) + R + rng.random_range(-1e-9..1e-9);
                let vy = v + g * s;
                (h - (vy - 0.5 * g * s) * s, vy)
            }
        };
        let horizon = match rng.random_range(0..3) {
            0 => f64::INFINITY,
            1 => rng.random_range(0.0..3.0) * plate.period(),
            _ => rng.random_range(0.01..0.1) * plate.period(),
        };
        Case { plate, g, now, y, vy, horizon }
    }

    /// Audits `cases` random cases of the waveform.
    pub fn audit(waveform: Waveform, cases: usize, seed: u64) -> Audit {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut out = Audit { cases, ..Audit::default() };
        let mut n = 0;
        while n < cases {
            let c = random_case(&mut rng, waveform);
            if c.gap(0.0) < -1e-12 {
                continue; // a graze constructed below the plate at s = 0
            }
            n += 1;
            // both searches cover three periods or the fall to the plate's bottom
            let floor = if c.g > 0.0 {
                (c.vy + (c.vy * c.vy + 2.0 * c.g * (c.y - R).max(0.0)).sqrt()) / c.g
            } else if c.vy < 0.0 {
                (c.y - R) / -c.vy
            } else {
                f64::INFINITY
            };
            let s_max = (3.0 * c.plate.period()).min(floor + 1e-9);
            let ours = match c.predicted(s_max) {
                Ok(t) => t,
                Err(e) => {
                    out.failures.push(format!("{e} ({})", c.describe()));
                    continue;
                }
            };
            match (ours, c.brute_force(s_max, 2000.0)) {
                // a contact's time is known to the gap's round-off over the
                // approach speed: the plate's height is known to its speed
                // times the spacing of doubles at the absolute time
                (Some(a), Some(b)) if (a - b).abs() <= 1e-10 + c.round_off() / c.approach(b) => {
                    out.hits += 1;
                    if c.round_off() / c.approach(b) <= 1e-11 {
                        out.worst = out.worst.max((a - b).abs());
                    }
                }
                (Some(a), b) if b.is_none_or(|b| a < b) => {
                    // earlier than the scan: a graze between two scan
                    // points, which a fine scan around it must confirm
                    let dip = (0..=2000)
                        .map(|k| c.gap(a + (k as f64 - 1000.0) * 1e-9 * c.plate.period()))
                        .fold(f64::INFINITY, f64::min);
                    if c.gap(a).abs() < 1e-11 && dip <= 1e-11 {
                        out.grazes += 1;
                    } else {
                        out.failures.push(format!(
                            "predicted {a} where the gap is {} and stays ≥ {dip} nearby ({})",
                            c.gap(a),
                            c.describe()
                        ));
                    }
                }
                (None, None) => out.misses += 1,
                (a, b) => out.failures.push(format!("predicted {a:?}, brute force {b:?} ({})", c.describe())),
            }
        }
        out
    }
}
