//! The dimension seam: one engine source for disks (2D) and spheres (3D).
//!
//! Everything the event loop does is written once, generic over a
//! [`Dim`] resolved at compile time ([`Two`] or [`Three`]): the third
//! coordinate lives in the disk record's [`Dim::Depth`], which is the
//! zero-sized [`NoDepth`] in 2D (the record stays the 64 bytes it was, and
//! every `if D::THREE` folds away) and [`Depth`] (z, v_z and the shell's z)
//! in 3D. The axes: x across, y up against gravity, z the depth.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// What a particle record carries beyond the plane (x, y): nothing in 2D,
/// z and v_z (and the z of its shell's centre) in 3D.
pub trait DepthData:
    Copy + Clone + std::fmt::Debug + Default + PartialEq + Send + Sync + Serialize + DeserializeOwned
{
    fn z(&self) -> f64;
    fn vz(&self) -> f64;
    fn shell_z(&self) -> f32;
    /// The z momentum m·v_z in the fixed point of the x momentum
    /// (integer multiples of 2⁻⁴⁴; see [`crate::Disk`]).
    fn pzq(&self) -> i64;
    fn set_z(&mut self, z: f64);
    /// Sets the z momentum (fixed point) and with it v_z = p_z / m, the
    /// one value every reader takes: v_z is always derived from p_z.
    fn set_pzq(&mut self, pzq: i64, inverse_mass: f64);
    /// An elastic reflection along z: p_z and v_z change sign, exactly.
    fn reverse_z(&mut self);
    fn set_shell_z(&mut self, z: f32);
}

/// A rough particle's angular velocity: a scalar ω about z for a disk
/// (one rotational degree of freedom), a 3-vector for a sphere (three).
pub trait SpinData:
    Copy + Clone + std::fmt::Debug + Default + PartialEq + Send + Sync + Serialize + DeserializeOwned
{
    /// The rotational degrees of freedom: 1 (disk) or 3 (sphere).
    const ROTATIONS: usize;
    /// |ω|².
    fn squared(&self) -> f64;
    /// c |ω|², as c · ω · ω for a disk (the order of its products kept, so
    /// that the 2D sums stay the same bits).
    fn scaled_square(&self, c: f64) -> f64;
    /// ω as a 3-vector (a disk's is (0, 0, ω)).
    fn vector(&self) -> [f64; 3];
    /// The spin of a 3-vector (a disk takes its z component).
    fn from_vector(w: [f64; 3]) -> Self;
    /// The spin whose components are drawn one after another from `draw`
    /// (once for a disk, three times, x y z, for a sphere).
    fn draw(draw: impl FnMut() -> f64) -> Self;
    /// The bits of every component, for fingerprints.
    fn bits(&self) -> impl Iterator<Item = u64>;
}

impl SpinData for f64 {
    const ROTATIONS: usize = 1;
    #[inline(always)]
    fn squared(&self) -> f64 {
        self * self
    }
    #[inline(always)]
    fn scaled_square(&self, c: f64) -> f64 {
        c * self * self
    }
    #[inline(always)]
    fn vector(&self) -> [f64; 3] {
        [0.0, 0.0, *self]
    }
    #[inline(always)]
    fn from_vector(w: [f64; 3]) -> Self {
        w[2]
    }
    fn draw(mut draw: impl FnMut() -> f64) -> Self {
        draw()
    }
    fn bits(&self) -> impl Iterator<Item = u64> {
        std::iter::once(self.to_bits())
    }
}

impl SpinData for [f64; 3] {
    const ROTATIONS: usize = 3;
    #[inline(always)]
    fn squared(&self) -> f64 {
        self[0] * self[0] + self[1] * self[1] + self[2] * self[2]
    }
    #[inline(always)]
    fn scaled_square(&self, c: f64) -> f64 {
        c * self.squared()
    }
    #[inline(always)]
    fn vector(&self) -> [f64; 3] {
        *self
    }
    #[inline(always)]
    fn from_vector(w: [f64; 3]) -> Self {
        w
    }
    fn draw(mut draw: impl FnMut() -> f64) -> Self {
        let x = draw();
        let y = draw();
        [x, y, draw()]
    }
    fn bits(&self) -> impl Iterator<Item = u64> {
        self.map(f64::to_bits).into_iter()
    }
}

/// A dimension, 2 or 3 (see the module doc).
pub trait Dim: Copy + Clone + std::fmt::Debug + Default + PartialEq + Send + Sync + 'static {
    /// The number of dimensions, 2 or 3.
    const D: usize;
    /// Whether particles move along z (a constant: branches on it fold
    /// away).
    const THREE: bool = Self::D == 3;
    /// The record's third coordinate ([`NoDepth`] or [`Depth`]).
    type Depth: DepthData;
    /// A rough particle's spin: `f64` (ω about z) in 2D, `[f64; 3]` in 3D.
    type Spin: SpinData;
    /// "disk" or "sphere", for messages.
    const PARTICLE: &'static str;
    /// A zero-sized field that sets the record's alignment: a disk's 64
    /// bytes are one cache line ([`Line`]); a sphere's 92 are padded to 96
    /// ([`HalfLine`]), not to two lines' 128 (a quarter less memory, and
    /// two lines touched an event either way).
    type Align: Copy + Clone + std::fmt::Debug + Default + PartialEq + Send + Sync + 'static;
}

/// Aligns a record to a 64-byte cache line (zero bytes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(C, align(64))]
pub struct Line;

/// Aligns a record to half a cache line, 32 bytes (zero bytes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct HalfLine;

/// Disks in the plane.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Two;

/// Spheres in a box W × L × D.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Three;

impl Dim for Two {
    const D: usize = 2;
    type Depth = NoDepth;
    type Spin = f64;
    const PARTICLE: &'static str = "disk";
    type Align = Line;
}

impl Dim for Three {
    const D: usize = 3;
    type Depth = Depth;
    type Spin = [f64; 3];
    const PARTICLE: &'static str = "sphere";
    type Align = HalfLine;
}

/// No third coordinate (2D): zero bytes in the record and in a checkpoint.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NoDepth;

impl DepthData for NoDepth {
    #[inline(always)]
    fn z(&self) -> f64 {
        0.0
    }
    #[inline(always)]
    fn vz(&self) -> f64 {
        0.0
    }
    #[inline(always)]
    fn shell_z(&self) -> f32 {
        0.0
    }
    #[inline(always)]
    fn pzq(&self) -> i64 {
        0
    }
    #[inline(always)]
    fn set_z(&mut self, _: f64) {}
    #[inline(always)]
    fn set_pzq(&mut self, _: i64, _: f64) {}
    #[inline(always)]
    fn reverse_z(&mut self) {}
    #[inline(always)]
    fn set_shell_z(&mut self, _: f32) {}
}

/// A sphere's depth coordinate z, its velocity v_z (no gravity along z, so
/// z moves linearly), its z momentum in fixed point, and the z of its
/// shell's centre. Σ p_z is exact as Σ p_x is: every pair impulse moves
/// one integer from one sphere to the other, and v_z is p_z / m as computed
/// from it (kept beside it, so that the hot path reads it without a
/// division by the mass).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Depth {
    pub z: f64,
    vz: f64,
    pzq: i64,
    pub shell_z: f32,
}

impl DepthData for Depth {
    #[inline(always)]
    fn z(&self) -> f64 {
        self.z
    }
    #[inline(always)]
    fn vz(&self) -> f64 {
        self.vz
    }
    #[inline(always)]
    fn shell_z(&self) -> f32 {
        self.shell_z
    }
    #[inline(always)]
    fn pzq(&self) -> i64 {
        self.pzq
    }
    #[inline(always)]
    fn set_z(&mut self, z: f64) {
        self.z = z;
    }
    #[inline(always)]
    fn set_pzq(&mut self, pzq: i64, inverse_mass: f64) {
        self.pzq = pzq;
        self.vz = pzq as f64 * crate::disk::PX_UNIT * inverse_mass;
    }
    #[inline(always)]
    fn reverse_z(&mut self) {
        self.pzq = -self.pzq;
        self.vz = -self.vz;
    }
    #[inline(always)]
    fn set_shell_z(&mut self, z: f32) {
        self.shell_z = z;
    }
}

/// The box along z in 3D: its depth (in σ) and what bounds it (two
/// elastic walls at z = 0 and z = D, or periodic).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthBox {
    pub length: f64,
    pub walls: crate::boundary::SideWalls,
}
