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

/// A dimension, 2 or 3 (see the module doc).
pub trait Dim: Copy + Clone + std::fmt::Debug + Default + PartialEq + Send + Sync + 'static {
    /// The number of dimensions, 2 or 3.
    const D: usize;
    /// Whether particles move along z (a constant: branches on it fold
    /// away).
    const THREE: bool = Self::D == 3;
    /// The record's third coordinate ([`NoDepth`] or [`Depth`]).
    type Depth: DepthData;
    /// "disk" or "sphere", for messages.
    const PARTICLE: &'static str;
}

/// Disks in the plane.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Two;

/// Spheres in a box W × L × D.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Three;

impl Dim for Two {
    const D: usize = 2;
    type Depth = NoDepth;
    const PARTICLE: &'static str = "disk";
}

impl Dim for Three {
    const D: usize = 3;
    type Depth = Depth;
    const PARTICLE: &'static str = "sphere";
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
