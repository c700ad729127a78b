//! The run configuration: TOML in, validated, and turned into engine
//! parameters. Every key has a default (the paper's case, docs/MODEL.md); unknown
//! keys, wrong types and bad values are errors that name the key, and the
//! file, line and column when the key came from a file.

use crate::boundary::{HorizontalWall, SideWalls};
use crate::collision::restitution_from_q;
use crate::engine::Params;
use crate::engine::plate::{Plate, Waveform};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    pub system: SystemConfig,
    pub walls: WallsConfig,
    pub collisions: CollisionsConfig,
    pub run: RunConfig,
    pub measure: MeasureConfig,
    pub engine: EngineConfig,
    /// The species of a mixture (`[[species]]`, docs/MODEL.md "Mixtures
    /// and rough disks"); none given is one species of unit disks.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub species: Vec<SpeciesConfig>,
}

/// One species of a mixture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeciesConfig {
    /// A name for tables, fields and pictures (letters, digits, `_`, `-`).
    pub name: String,
    /// Number fraction (normalised over the species; default 1).
    #[serde(default = "one")]
    pub fraction: f64,
    /// Diameter in σ (default 1); or give `diameter_range`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub diameter: Option<f64>,
    /// Diameters spread evenly over [min, max] (a continuous size
    /// distribution, uniform in d), instead of one `diameter`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub diameter_range: Option<[f64; 2]>,
    /// Mass of each disk in m (default: d², disks of one material).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
}

fn one() -> f64 {
    1.0
}

/// The restitution of one pair of species (`[[collisions.pair_restitution]]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairRestitution {
    /// Two species names (the same name twice for like pairs).
    pub species: [String; 2],
    /// Normal restitution r of that pair, in (0, 1].
    pub restitution: f64,
}

/// What a thermal wall does to a rough disk's spin.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum SpinAtWalls {
    /// Shear-free walls exert no torque: the spin is kept (the default).
    #[default]
    Keep,
    /// The spin is drawn anew at the wall temperature.
    Thermal,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SystemConfig {
    /// Number of disks.
    #[serde(deserialize_with = "integer::signed")]
    pub n: i64,
    /// N π σ² / (4 W L), disks only (a 3D box takes `volume_fraction`).
    /// Absent is the default, 0.18, written out in 2D by
    /// [`Config::from_toml`]; given in 3D it is refused (it would be
    /// ignored).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub area_fraction: Option<f64>,
    /// Width / height.
    pub aspect_ratio: f64,
    /// Fr = m g L / T_base; 0 turns gravity off.
    pub froude: f64,
    /// 2 (disks, the default) or 3 (spheres in a W × L × D box).
    #[serde(deserialize_with = "integer::signed", skip_serializing_if = "is_two")]
    pub dimensions: i64,
    /// 3D: the depth D in σ (give this or `depth_ratio`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth: Option<f64>,
    /// 3D: the depth as D / L (give this or `depth`; 1 with
    /// `aspect_ratio = 1` is a cube).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth_ratio: Option<f64>,
    /// 3D: N π σ³ / (6 W L D) (default 0.12 = ⅔ · 0.18: the paper's disks
    /// as spheres, a layer one σ deep with the disks' coverage).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub volume_fraction: Option<f64>,
}

/// The area fraction of the paper's box (the default in 2D).
pub const DEFAULT_AREA_FRACTION: f64 = 0.18;
/// The volume fraction of a 3D box unless given: ⅔ of the default area
/// fraction, the packing of a layer of spheres one σ deep whose disks'
/// coverage is the paper's.
pub const DEFAULT_VOLUME_FRACTION: f64 = 0.12;

fn is_two(d: &i64) -> bool {
    *d == 2
}

impl Default for SystemConfig {
    fn default() -> Self {
        SystemConfig {
            n: 2300,
            area_fraction: None,
            aspect_ratio: 1.0,
            froude: 0.1,
            dimensions: 2,
            depth: None,
            depth_ratio: None,
            volume_fraction: None,
        }
    }
}

impl SystemConfig {
    /// Whether the box is three-dimensional (spheres).
    pub fn three_d(&self) -> bool {
        self.dimensions == 3
    }
    /// The area fraction of a 2D box.
    pub fn area_fraction(&self) -> f64 {
        self.area_fraction.unwrap_or(DEFAULT_AREA_FRACTION)
    }
    /// The volume fraction of a 3D box.
    pub fn volume_fraction(&self) -> f64 {
        self.volume_fraction.unwrap_or(DEFAULT_VOLUME_FRACTION)
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WallsConfig {
    pub bottom: WallKind,
    pub top: WallKind,
    pub sides: SideWalls,
    /// 3D: the walls at z = 0 and z = D, elastic (the default) or periodic.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth: Option<SideWalls>,
    /// Temperature of the thermal walls (and of the initial velocities).
    pub temperature: f64,
    /// The vibrating base (`bottom = "vibrating"` only): amplitude A in σ
    /// (the plate moves between 0 and 2A).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<f64>,
    /// Frequency f per unit time (ω = 2πf).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frequency: Option<f64>,
    /// `sine` (default) or `sawtooth`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub waveform: Option<Waveform>,
    /// φ in radians (default 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub phase: Option<f64>,
    /// Normal restitution in the plate's frame (default 1: elastic).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plate_restitution: Option<f64>,
}

/// The kinds of horizontal wall a config names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WallKind {
    Thermal,
    Elastic,
    /// A vibrating plate (bottom only; `walls.amplitude`, `walls.frequency`).
    Vibrating,
    /// No wall: y is periodic (bottom and top both, no gravity). With
    /// periodic sides (and depth) a fully periodic box: the homogeneous
    /// cooling state, equilibrium.
    Periodic,
}

impl fmt::Display for WallKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            WallKind::Thermal => "thermal",
            WallKind::Elastic => "elastic",
            WallKind::Vibrating => "vibrating",
            WallKind::Periodic => "periodic",
        })
    }
}

impl Default for WallsConfig {
    fn default() -> Self {
        WallsConfig {
            bottom: WallKind::Thermal,
            top: WallKind::Elastic,
            sides: SideWalls::Elastic,
            depth: None,
            temperature: 1.0,
            amplitude: None,
            frequency: None,
            waveform: None,
            phase: None,
            plate_restitution: None,
        }
    }
}

impl WallsConfig {
    /// The vibrating plate, when the bottom is one (defaults filled in).
    pub fn plate(&self) -> Option<Plate> {
        (self.bottom == WallKind::Vibrating).then(|| Plate {
            amplitude: self.amplitude.unwrap_or(0.0),
            frequency: self.frequency.unwrap_or(0.0),
            phase: self.phase.unwrap_or(0.0),
            waveform: self.waveform.unwrap_or(Waveform::Sine),
            restitution: self.plate_restitution.unwrap_or(1.0),
        })
    }

    fn wall(&self, kind: WallKind) -> HorizontalWall {
        match kind {
            WallKind::Thermal => HorizontalWall::Thermal,
            WallKind::Elastic => HorizontalWall::Elastic,
            WallKind::Vibrating => {
                HorizontalWall::Vibrating(self.plate().expect("validated: only the bottom vibrates"))
            }
            // no wall: the engine's y is periodic (`Params::periodic_y`),
            // where it takes both walls as elastic placeholders
            WallKind::Periodic => HorizontalWall::Elastic,
        }
    }

    /// Whether y is periodic (bottom and top both `periodic`, validated
    /// together).
    pub fn periodic_y(&self) -> bool {
        self.bottom == WallKind::Periodic
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CollisionsConfig {
    /// The paper's control parameter q·N (give this or `q`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub qn: Option<f64>,
    /// Dissipation q = (1 - r)/2 (give this or `qn`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub q: Option<f64>,
    /// false: disks pass through each other (ideal gas).
    pub pairs: bool,
    /// TC model against inelastic collapse (Luding & McNamara 1998): a
    /// collision is elastic when either disk collided less than `tc` ago.
    /// 0 (the default) turns it off.
    pub tc: f64,
    /// Rough disks: tangential restitution β in [−1, 1] (−1 smooth, the
    /// default; 0 sticking; +1 perfectly rough).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tangential: Option<f64>,
    /// Rough disks: κ = I / (m R²) in (0, 1] (default 0.5, a uniform disk).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inertia: Option<f64>,
    /// Rough disks: the thermal walls keep the spin (default) or redraw it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spin_at_walls: Option<SpinAtWalls>,
    /// Restitution per pair of species; other pairs use the global one.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub pair_restitution: Vec<PairRestitution>,
}

impl Default for CollisionsConfig {
    fn default() -> Self {
        CollisionsConfig {
            qn: None,
            q: None,
            pairs: true,
            tc: 0.0,
            tangential: None,
            inertia: None,
            spin_at_walls: None,
            pair_restitution: Vec::new(),
        }
    }
}

impl CollisionsConfig {
    /// β (−1, smooth, unless given).
    pub fn tangential(&self) -> f64 {
        self.tangential.unwrap_or(-1.0)
    }
    /// Whether the disks are rough (β > −1).
    pub fn rough(&self) -> bool {
        self.tangential() > -1.0
    }
}

/// qN of the paper's default case.
pub const DEFAULT_QN: f64 = 20.0;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    #[serde(deserialize_with = "integer::unsigned")]
    pub seed: u64,
    /// Collisions per particle in one cycle (c = 2 · pair collisions / N).
    pub cycle: f64,
    /// Cycles run before measuring, to reach the steady state.
    #[serde(deserialize_with = "integer::unsigned")]
    pub warmup_cycles: u64,
    /// Cycles measured.
    #[serde(deserialize_with = "integer::unsigned")]
    pub cycles: u64,
    /// Write a checkpoint every this many cycles (warm-up included); 0: only
    /// at the end and when interrupted.
    #[serde(deserialize_with = "integer::unsigned")]
    pub checkpoint_every: u64,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig { seed: 1, cycle: 250.0, warmup_cycles: 20, cycles: 100, checkpoint_every: 10 }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeasureConfig {
    /// Cells [nx, ny] of the main grid: fields, profiles and Δ.
    #[serde(deserialize_with = "integer::pair")]
    pub grid: [i64; 2],
    /// Cells of the coarse grid on which the circulation Φ is measured.
    #[serde(deserialize_with = "integer::pair")]
    pub circulation_grid: [i64; 2],
    /// Cells of the grid on which the velocity correlation C_tot is measured.
    #[serde(deserialize_with = "integer::pair")]
    pub correlation_grid: [i64; 2],
    /// Time between samples of the fields (uniform in time, never at events).
    /// The default, 0.5, is about half the mean free time of the paper's gas
    /// at T = 1.
    pub sample_interval: f64,
    /// Cycles in one averaging window (the paper: one cycle of 250
    /// collisions per particle); run.cycles must be a multiple of it.
    #[serde(deserialize_with = "integer::signed")]
    pub window_cycles: i64,
    /// Write a particle snapshot every this many measured cycles (0: none).
    #[serde(deserialize_with = "integer::signed")]
    pub snapshot_every: i64,
    /// Snapshot file format: `lammps` (text dump, snapshots.lammpstrj) or
    /// `gsd` (HOOMD's binary format, snapshots.gsd, single precision).
    pub snapshot_format: SnapshotFormat,
    /// Digits of the LAMMPS dump: `double` (every bit) or `single`.
    pub snapshot_precision: SnapshotPrecision,
}

/// The file format of particle snapshots.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum SnapshotFormat {
    #[default]
    Lammps,
    Gsd,
}

/// The precision of numbers in LAMMPS text snapshots.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum SnapshotPrecision {
    #[default]
    Double,
    Single,
}

impl Default for MeasureConfig {
    fn default() -> Self {
        MeasureConfig {
            grid: [20, 20],
            circulation_grid: [10, 10],
            correlation_grid: [10, 10],
            sample_interval: 0.5,
            window_cycles: 1,
            snapshot_every: 0,
            snapshot_format: SnapshotFormat::Lammps,
            snapshot_precision: SnapshotPrecision::Double,
        }
    }
}

impl MeasureConfig {
    pub fn grid_cells(g: [i64; 2]) -> [usize; 2] {
        [g[0] as usize, g[1] as usize]
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct EngineConfig {
    /// Half-side of the square neighbour shells in σ: a speed knob only, the
    /// trajectory does not depend on it beyond round-off. Absent from a
    /// file is the dimension's default, written out: 0.6 for disks, 0.3
    /// for spheres (docs/spheres.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shell: Option<f64>,
}

/// The neighbour shells' half-side for disks unless given.
pub const DEFAULT_SHELL: f64 = 0.6;
/// The neighbour shells' half-side for spheres unless given (the fastest
/// of 0.15, 0.3, 0.6 on a quasi-2D box of 2000 spheres at φ = 0.12,
/// docs/spheres.md).
pub const DEFAULT_SPHERE_SHELL: f64 = 0.3;

/// κ = I/(m R²) of rough particles unless given: a uniform disk's 1/2 in
/// 2D, a solid sphere's 2/5 in 3D.
pub const DEFAULT_DISK_INERTIA: f64 = 0.5;
pub const DEFAULT_SPHERE_INERTIA: f64 = 0.4;

/// A configuration problem, with where it comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    /// "file.toml:3:5", "--set system.n=..", or empty.
    pub origin: String,
    /// Dotted key, e.g. "system.n"; empty for syntax errors.
    pub key: String,
    pub message: String,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut parts = vec![];
        if !self.origin.is_empty() {
            parts.push(self.origin.clone());
        }
        if !self.key.is_empty() {
            parts.push(format!("`{}`", self.key));
        }
        parts.push(self.message.clone());
        write!(f, "{}", parts.join(": "))
    }
}

impl std::error::Error for ConfigError {}

/// Geometry and parameters that follow from a config.
#[derive(Clone, Debug, PartialEq)]
pub struct Resolved {
    pub params: Params,
    pub q: f64,
    pub qn: f64,
}

impl Config {
    /// Reads a config from TOML text (`name` is used in messages) and applies
    /// `--set key=value` overrides.
    pub fn from_toml(text: &str, name: &str, overrides: &[String]) -> Result<Config, ConfigError> {
        let de = toml::Deserializer::parse(text).map_err(|e| toml_error(text, name, e))?;
        let config: Config = serde_path_to_error::deserialize(de).map_err(|e| {
            let key = e.path().to_string();
            let inner = e.into_inner();
            let mut err = toml_error(text, name, inner);
            err.key = if key == "." { String::new() } else { key };
            err
        })?;
        if overrides.is_empty() {
            config.validate().map_err(|mut e| {
                e.origin = locate(text, name, &e.key);
                e
            })?;
            return Ok(config.with_every_key());
        }
        let mut table: toml::Table = toml::from_str(text).map_err(|e| toml_error(text, name, e))?;
        for o in overrides {
            apply_override(&mut table, o)?;
        }
        let overridden: Config = serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
            let key = e.path().to_string();
            let origin = overrides
                .iter()
                .rev()
                .find(|o| o.split('=').next().map(str::trim) == Some(key.as_str()))
                .map(|o| format!("--set {o}"))
                .unwrap_or_else(|| "--set".into());
            ConfigError { origin, key, message: first_line(&e.into_inner().to_string()) }
        })?;
        overridden.validate().map_err(|mut e| {
            e.origin = match overrides.iter().rev().find(|o| o.split('=').next().map(str::trim) == Some(&e.key)) {
                Some(o) => format!("--set {o}"),
                None => locate(text, name, &e.key),
            };
            e
        })?;
        Ok(overridden.with_every_key())
    }

    /// The config with the keys that have implicit defaults written out
    /// (qN = 20 when neither q nor qN is given), so that config.toml and the
    /// config in summary.json name every value the run used.
    fn with_every_key(mut self) -> Config {
        if self.collisions.q.is_none() && self.collisions.qn.is_none() {
            self.collisions.qn = Some(DEFAULT_QN);
        }
        if self.collisions.rough() {
            let inertia = self.inertia();
            let c = &mut self.collisions;
            c.inertia = Some(inertia);
            c.spin_at_walls = Some(c.spin_at_walls.unwrap_or_default());
        }
        self.engine.shell = Some(self.shell());
        if self.system.three_d() {
            self.system.volume_fraction = Some(self.system.volume_fraction());
            self.walls.depth = Some(self.walls.depth.unwrap_or(SideWalls::Elastic));
        } else {
            self.system.area_fraction = Some(self.system.area_fraction());
        }
        if let Some(plate) = self.walls.plate() {
            let w = &mut self.walls;
            w.waveform = Some(plate.waveform);
            w.phase = Some(plate.phase);
            w.plate_restitution = Some(plate.restitution);
        }
        self
    }

    /// Reads a config file, or the built-in default when `path` is None.
    pub fn load(path: Option<&Path>, overrides: &[String]) -> Result<Config, ConfigError> {
        match path {
            None => Config::from_toml("", "", overrides),
            Some(p) => {
                let name = p.display().to_string();
                let text = std::fs::read_to_string(p).map_err(|e| ConfigError {
                    origin: name.clone(),
                    key: String::new(),
                    message: format!("cannot read the config file: {e}"),
                })?;
                if let Some(format) = not_toml(p, &text) {
                    return Err(ConfigError {
                        origin: name,
                        key: String::new(),
                        message: format!(
                            "this looks like {format}, but configs are TOML (`[collisions]` then `qn = 8`; `granconv run --help`, README \"The config\")"
                        ),
                    });
                }
                Config::from_toml(&text, &name, overrides)
            }
        }
    }

    /// The config as TOML with a comment on every key (`granconv config`).
    pub fn commented_toml(&self) -> String {
        let mut out = String::new();
        let mut section = "";
        for line in self.to_toml().lines() {
            if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
                // `[[species]]`: an array of tables
                section = name.trim_start_matches('[').trim_end_matches(']');
            }
            let key = line.split_once(" = ").map(|(k, _)| format!("{section}.{}", k.trim()));
            match key.and_then(|k| KEY_DOCS.iter().find(|(d, _)| *d == k)) {
                Some((_, doc)) => out.push_str(&format!("{line:<28} # {doc}\n")),
                None => {
                    out.push_str(line);
                    out.push('\n');
                }
            }
        }
        out
    }

    /// Whether a config file's text sets no key at all (empty, or only
    /// comments): the run is then the built-in default.
    pub fn sets_no_key(text: &str) -> bool {
        toml::from_str::<toml::Table>(text).is_ok_and(|t| t.is_empty())
    }

    /// The config as TOML, with every key written out.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a config always serializes")
    }

    /// qN and q from whichever of the two was given (qN = 20 when neither).
    pub fn dissipation(&self) -> (f64, f64) {
        let n = self.system.n as f64;
        match (self.collisions.qn, self.collisions.q) {
            (Some(qn), _) => (qn / n, qn),
            (None, Some(q)) => (q, q * n),
            (None, None) => (DEFAULT_QN / n, DEFAULT_QN),
        }
    }

    /// Height of the box: N π / 4 = φ W L with W = aspect · L (for a
    /// mixture, N π ⟨d²⟩ / 4 = φ W L with the disks' own diameters). In 3D,
    /// N π / 6 = φ W L D (Σ π d³ / 6 for a mixture), with D given in σ or
    /// as D / L.
    pub fn height(&self) -> f64 {
        let s = &self.system;
        let table = crate::species::Table::of(self);
        if s.three_d() {
            let volume = table.map_or(s.n as f64 * std::f64::consts::PI / 6.0, |t| t.particle_volume());
            let base = volume / (s.volume_fraction() * s.aspect_ratio);
            return match (s.depth, s.depth_ratio) {
                (Some(d), _) => (base / d).sqrt(),
                (None, Some(r)) => (base / r).cbrt(),
                // validated: one of the two is given
                (None, None) => f64::NAN,
            };
        }
        match table {
            None => (s.n as f64 * std::f64::consts::PI / (4.0 * s.area_fraction() * s.aspect_ratio)).sqrt(),
            Some(t) => (t.disk_area() / (s.area_fraction() * s.aspect_ratio)).sqrt(),
        }
    }

    /// Rough particles' κ = I/(m R²): the key, or that of a uniform disk
    /// (1/2) in 2D and of a solid sphere (2/5) in 3D.
    pub fn inertia(&self) -> f64 {
        let default = if self.system.three_d() { DEFAULT_SPHERE_INERTIA } else { DEFAULT_DISK_INERTIA };
        self.collisions.inertia.unwrap_or(default)
    }

    /// The neighbour shells' half-side: the given one, or the dimension's
    /// default.
    pub fn shell(&self) -> f64 {
        let default = if self.system.three_d() { DEFAULT_SPHERE_SHELL } else { DEFAULT_SHELL };
        self.engine.shell.unwrap_or(default)
    }

    /// The depth D of a 3D box (None in 2D).
    pub fn depth(&self) -> Option<f64> {
        let s = &self.system;
        s.three_d().then(|| s.depth.unwrap_or_else(|| s.depth_ratio.unwrap_or(f64::NAN) * self.height()))
    }

    pub fn width(&self) -> f64 {
        self.system.aspect_ratio * self.height()
    }

    pub fn resolve(&self) -> Resolved {
        let (q, qn) = self.dissipation();
        let height = self.height();
        let params = Params {
            n: self.system.n as usize,
            width: self.width(),
            height,
            gravity: self.system.froude * self.walls.temperature / height,
            restitution: restitution_from_q(q),
            bottom: self.walls.wall(self.walls.bottom),
            top: self.walls.wall(self.walls.top),
            sides: self.walls.sides,
            wall_temperature: self.walls.temperature,
            pair_collisions: self.collisions.pairs,
            shell: self.shell(),
            seed: self.run.seed,
            tc: self.collisions.tc,
            depth: self.depth().map(|length| crate::engine::DepthBox {
                length,
                walls: self.walls.depth.unwrap_or(SideWalls::Elastic),
            }),
            periodic_y: self.walls.periodic_y(),
        };
        Resolved { params, q, qn }
    }

    /// Checks every value; the first problem found names its key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |key: &str, message: String| Err(ConfigError { origin: String::new(), key: key.into(), message });
        let finite = |key: &str, v: f64| -> Result<(), ConfigError> {
            if v.is_finite() { Ok(()) } else { bad(key, format!("must be a finite number (got {v})")) }
        };
        let s = &self.system;
        if s.n < 1 {
            return bad("system.n", format!("must be at least 1 (got {})", s.n));
        }
        if s.n > 200_000_000 {
            return bad("system.n", format!("is too large for one machine (got {}, at most 200000000)", s.n));
        }
        if s.dimensions != 2 && s.dimensions != 3 {
            return bad("system.dimensions", format!("must be 2 (disks) or 3 (spheres) (got {})", s.dimensions));
        }
        self.validate_dimensions()?;
        if s.three_d() {
            let phi = s.volume_fraction();
            finite("system.volume_fraction", phi)?;
            // π/(3√2) = 0.7405 is the close packing of spheres; the spheres
            // start on a simple cubic lattice, which holds at most π/6
            if !(phi > 0.0 && phi < 0.7405) {
                return bad(
                    "system.volume_fraction",
                    format!("must be in (0, 0.7405), the close-packing limit of spheres (got {phi})"),
                );
            }
        } else {
            let a = s.area_fraction();
            finite("system.area_fraction", a)?;
            // 0.9069 is the close packing of disks: nothing denser exists
            if !(a > 0.0 && a < 0.9069) {
                return bad(
                    "system.area_fraction",
                    format!("must be in (0, 0.9069), the close-packing limit (got {a})"),
                );
            }
        }
        finite("system.aspect_ratio", s.aspect_ratio)?;
        if s.aspect_ratio <= 0.0 {
            return bad("system.aspect_ratio", format!("must be positive (got {})", s.aspect_ratio));
        }
        finite("system.froude", s.froude)?;
        if s.froude < 0.0 {
            return bad("system.froude", format!("must be 0 (no gravity) or positive (got {})", s.froude));
        }
        finite("walls.temperature", self.walls.temperature)?;
        if self.walls.temperature <= 0.0 {
            return bad("walls.temperature", format!("must be positive (got {})", self.walls.temperature));
        }
        self.validate_plate()?;
        let c = &self.collisions;
        if c.q.is_some() && c.qn.is_some() {
            return bad("collisions.q", "give one of collisions.q and collisions.qn, not both".into());
        }
        if let Some(qn) = c.qn {
            finite("collisions.qn", qn)?;
            if !(qn >= 0.0 && qn < 0.5 * s.n as f64) {
                return bad(
                    "collisions.qn",
                    format!("must be in [0, N/2) so that q is in [0, 0.5) (got {qn} with N = {})", s.n),
                );
            }
        }
        if let Some(q) = c.q {
            finite("collisions.q", q)?;
            if !(0.0..0.5).contains(&q) {
                return bad(
                    "collisions.q",
                    format!("must be in [0, 0.5): the restitution 1 - 2q must be in (0, 1] (got {q})"),
                );
            }
        }
        finite("collisions.tc", c.tc)?;
        if c.tc < 0.0 {
            return bad("collisions.tc", format!("must be 0 (off) or positive (got {})", c.tc));
        }
        crate::species::validate(self)?;
        let r = &self.run;
        finite("run.cycle", r.cycle)?;
        if r.cycle <= 0.0 {
            return bad("run.cycle", format!("must be positive (got {})", r.cycle));
        }
        if r.cycles < 1 {
            return bad("run.cycles", "must be at least 1".into());
        }
        finite("measure.sample_interval", self.measure.sample_interval)?;
        if self.measure.sample_interval <= 0.0 {
            return bad("measure.sample_interval", format!("must be positive (got {})", self.measure.sample_interval));
        }
        let (w, h) = (self.width(), self.height());
        let m = &self.measure;
        for (key, g, min) in [
            ("measure.grid", m.grid, 1),
            ("measure.circulation_grid", m.circulation_grid, 2),
            ("measure.correlation_grid", m.correlation_grid, 1),
        ] {
            if g[0] < min || g[1] < min {
                return bad(key, format!("needs at least {min} cells each way (got [{}, {}])", g[0], g[1]));
            }
            // a cell narrower than a disk holds no meaningful average
            if g[0] as f64 > w || g[1] as f64 > h {
                return bad(
                    key,
                    format!(
                        "[{}, {}] cells do not fit the {w:.2} x {h:.2} box: cells must be at least one disk diameter wide",
                        g[0], g[1]
                    ),
                );
            }
        }
        if m.window_cycles < 1 {
            return bad("measure.window_cycles", format!("must be at least 1 (got {})", m.window_cycles));
        }
        if !r.cycles.is_multiple_of(m.window_cycles as u64) {
            return bad(
                "measure.window_cycles",
                format!("run.cycles ({}) must be a multiple of measure.window_cycles ({})", r.cycles, m.window_cycles),
            );
        }
        if m.snapshot_every < 0 {
            return bad(
                "measure.snapshot_every",
                format!("must be 0 (no snapshots) or positive (got {})", m.snapshot_every),
            );
        }
        let shell = self.shell();
        finite("engine.shell", shell)?;
        if !(0.05..=10.0).contains(&shell) {
            return bad("engine.shell", format!("must be in [0.05, 10] σ (got {shell})"));
        }
        // the box must hold a disk, and a periodic channel at least three
        // shell cells across so that every pair has one nearest image
        if h < 1.0 || w < 1.0 {
            return bad(
                "system.n",
                format!(
                    "gives a box of {w:.3} x {h:.3}, smaller than one disk: raise system.n or lower system.area_fraction"
                ),
            );
        }
        let largest = crate::species::Table::of(self).map_or(1.0, |t| t.max_diameter());
        if h < largest || w < largest {
            return bad(
                "system.n",
                format!(
                    "gives a box of {w:.3} x {h:.3}, smaller than the largest disk ({largest}): raise system.n or lower system.area_fraction"
                ),
            );
        }
        if let Some(d) = self.depth() {
            let key = if self.system.depth.is_some() { "system.depth" } else { "system.depth_ratio" };
            if d < largest {
                return bad(
                    key,
                    format!("gives a depth of {d:.3} σ, which cannot hold a sphere of diameter {largest}"),
                );
            }
            let cells = 3.0 * (largest + 2.0 * shell);
            if self.walls.depth == Some(SideWalls::Periodic) && d < cells {
                return bad(
                    "walls.depth",
                    format!(
                        "a periodic depth needs a box at least {cells:.2} deep (3 neighbour cells), this one is {d:.3}: raise {key} or make the depth walls elastic"
                    ),
                );
            }
        }
        if self.walls.periodic_y() && h < 3.0 * (largest + 2.0 * shell) {
            return bad(
                "walls.bottom",
                format!(
                    "a periodic y needs a box at least {:.2} high (3 neighbour cells), this one is {h:.3}: raise system.n",
                    3.0 * (largest + 2.0 * shell)
                ),
            );
        }
        if self.walls.sides == SideWalls::Periodic && w < 3.0 * (largest + 2.0 * shell) {
            return bad(
                "walls.sides",
                format!(
                    "periodic sides need a box at least {:.2} wide (3 neighbour cells), this one is {w:.3}: raise system.n or system.aspect_ratio",
                    3.0 * (largest + 2.0 * shell)
                ),
            );
        }
        Ok(())
    }
}

impl Config {
    /// The keys of the dimension: a 3D key with `dimensions = 2` and the
    /// disks' packing in 3D are refused (each would be ignored), and a 3D
    /// box has one depth.
    fn validate_dimensions(&self) -> Result<(), ConfigError> {
        let bad = |key: &str, message: String| Err(ConfigError { origin: String::new(), key: key.into(), message });
        let s = &self.system;
        if !s.three_d() {
            for (key, given) in [
                ("system.depth", s.depth.is_some()),
                ("system.depth_ratio", s.depth_ratio.is_some()),
                ("system.volume_fraction", s.volume_fraction.is_some()),
                ("walls.depth", self.walls.depth.is_some()),
            ] {
                if given {
                    return bad(key, "is a key of a 3D box: set system.dimensions = 3, or remove it".into());
                }
            }
            return Ok(());
        }
        if s.area_fraction.is_some() {
            return bad(
                "system.area_fraction",
                "is the packing of disks: a 3D box takes system.volume_fraction (N π σ³ / 6 W L D)".into(),
            );
        }
        match (s.depth, s.depth_ratio) {
            (Some(_), Some(_)) => {
                return bad("system.depth", "give one of system.depth and system.depth_ratio, not both".into());
            }
            (None, None) => {
                return bad(
                    "system.depth",
                    "a 3D box needs its depth: system.depth (in σ, e.g. 5 for a quasi-2D container) or system.depth_ratio (D / L, 1 for a cube)".into(),
                );
            }
            (Some(d), None) if !(d.is_finite() && d > 0.0) => {
                return bad("system.depth", format!("must be a positive number of σ (got {d})"));
            }
            (None, Some(r)) if !(r.is_finite() && r > 0.0) => {
                return bad("system.depth_ratio", format!("must be positive (got {r})"));
            }
            _ => {}
        }
        Ok(())
    }

    /// The vibrating base's keys: present exactly when the bottom vibrates,
    /// each in its range, and a plate that leaves the disks room.
    fn validate_plate(&self) -> Result<(), ConfigError> {
        let bad = |key: &str, message: String| Err(ConfigError { origin: String::new(), key: key.into(), message });
        let w = &self.walls;
        if w.top == WallKind::Vibrating {
            return bad("walls.top", "only the bottom can vibrate: use thermal or elastic".into());
        }
        match (w.bottom == WallKind::Periodic, w.top == WallKind::Periodic) {
            (true, false) => {
                return bad(
                    "walls.top",
                    format!(
                        "must be \"periodic\" too: y is periodic only as a whole (walls.bottom = \"periodic\"), not {}",
                        w.top
                    ),
                );
            }
            (false, true) => {
                return bad(
                    "walls.bottom",
                    format!(
                        "must be \"periodic\" too: y is periodic only as a whole (walls.top = \"periodic\"), not {}",
                        w.bottom
                    ),
                );
            }
            (true, true) if self.system.froude != 0.0 => {
                return bad(
                    "system.froude",
                    format!(
                        "must be 0 with a periodic y (walls.bottom = walls.top = \"periodic\"): gravity would pull the gas through the seam forever (got {})",
                        self.system.froude
                    ),
                );
            }
            _ => {}
        }
        let plate_keys = [
            ("walls.amplitude", w.amplitude.is_some()),
            ("walls.frequency", w.frequency.is_some()),
            ("walls.waveform", w.waveform.is_some()),
            ("walls.phase", w.phase.is_some()),
            ("walls.plate_restitution", w.plate_restitution.is_some()),
        ];
        let Some(plate) = w.plate() else {
            if let Some((key, _)) = plate_keys.iter().find(|k| k.1) {
                return bad(
                    key,
                    format!("is a key of the vibrating base: set walls.bottom = \"vibrating\" (it is {})", w.bottom),
                );
            }
            return Ok(());
        };
        for (key, value) in [("walls.amplitude", w.amplitude), ("walls.frequency", w.frequency)] {
            match value {
                None => {
                    return bad(
                        key,
                        "the vibrating base needs it (walls.amplitude in σ, walls.frequency per unit time)".into(),
                    );
                }
                Some(v) if !v.is_finite() => return bad(key, format!("must be a finite number (got {v})")),
                Some(v) if v <= 0.0 => return bad(key, format!("must be positive (got {v})")),
                _ => {}
            }
        }
        if !plate.phase.is_finite() {
            return bad("walls.phase", format!("must be a finite number (got {})", plate.phase));
        }
        if !(plate.restitution > 0.0 && plate.restitution <= 1.0) {
            return bad("walls.plate_restitution", format!("must be in (0, 1] (got {})", plate.restitution));
        }
        let h = self.height();
        if plate.reach() > 0.25 * h {
            return bad(
                "walls.amplitude",
                format!(
                    "the plate's stroke 2A = {:.4} reaches more than a quarter of the box height {h:.3}: the disks start above it",
                    plate.reach()
                ),
            );
        }
        // the disks start above the plate's stroke: that strip must leave room
        let free = (h - plate.reach()) * self.width();
        let fraction = match self.depth() {
            // spheres: the volume they take of the box above the stroke
            Some(d) => self.system.n as f64 * std::f64::consts::PI / 6.0 / (free * d),
            None => self.system.n as f64 * std::f64::consts::PI / 4.0 / free,
        };
        if fraction > 0.85 {
            return bad(
                "walls.amplitude",
                format!(
                    "the disks cannot start above the plate's stroke 2A = {:.4}: they would fill {fraction:.3} of the rest of the box",
                    plate.reach()
                ),
            );
        }
        Ok(())
    }

    /// What is allowed but probably not meant, one line each naming its key.
    pub fn warnings(&self) -> Vec<String> {
        let mut out = vec![];
        if let Some(plate) = self.walls.plate() {
            let g = self.resolve().params.gravity;
            let v = 2.0 * plate.amplitude * plate.omega();
            if g == 0.0 {
                out.push(
                    "`walls.bottom`: a vibrating base without gravity drives a gas that only pair collisions cool"
                        .into(),
                );
            } else {
                if plate.gamma(g) < 1.0 {
                    out.push(format!(
                        "`walls.frequency`: Γ = Aω²/g = {:.3} < 1: the plate cannot lift a disk resting on it; only moving disks gain energy",
                        plate.gamma(g)
                    ));
                }
                // where gravity confines the gas (Fr ≥ 1: thermal height ≤ L),
                // a plate that throws a resting disk over the lid does not
                let throw = v * v / (2.0 * g);
                if self.system.froude >= 1.0 && throw > self.height() {
                    out.push(format!(
                        "`walls.frequency`: Γ = {:.3}: the plate throws a disk at rest {throw:.1} σ high, above the lid at {:.1} σ: the lid, not gravity, holds the gas",
                        plate.gamma(g),
                        self.height()
                    ));
                }
            }
            if plate.restitution < 1.0 && g > 0.0 && plate.gamma(g) < 1.0 {
                out.push(format!(
                    "`walls.plate_restitution`: below 1 with Γ = {:.3} < 1 a disk that comes to rest on the plate stays there, hopping at the minimum separation speed (one event per hop)",
                    plate.gamma(g)
                ));
            }
        }
        out
    }
}

/// One comment per key: what `granconv config` prints beside each value
/// (and the README's config block, which a test keeps equal to it).
pub const KEY_DOCS: &[(&str, &str)] = &[
    ("system.n", "number of disks"),
    ("system.area_fraction", "N π σ² / (4 W L)"),
    ("system.aspect_ratio", "W / L"),
    ("system.froude", "Fr = m g L / T_base; 0 = no gravity"),
    ("system.dimensions", "2 (disks) | 3 (spheres, W × L × D)"),
    ("system.depth", "3D: D in σ (or depth_ratio = D / L)"),
    ("system.depth_ratio", "3D: D / L (or depth in σ)"),
    ("system.volume_fraction", "3D: N π σ³ / (6 W L D)"),
    ("walls.bottom", "thermal | elastic | vibrating | periodic (y periodic, with walls.top; no gravity)"),
    ("walls.top", "elastic | thermal | periodic (with walls.bottom)"),
    ("walls.sides", "elastic | periodic"),
    ("walls.depth", "3D: the walls at z = 0, D: elastic | periodic"),
    ("walls.temperature", "of the thermal walls and the initial Maxwellian"),
    ("walls.amplitude", "vibrating base: A in σ (the plate moves in [0, 2A])"),
    ("walls.frequency", "vibrating base: f per unit time, ω = 2πf"),
    ("walls.waveform", "vibrating base: sine | sawtooth"),
    ("walls.phase", "vibrating base: φ in radians"),
    ("walls.plate_restitution", "vibrating base: restitution in the plate's frame"),
    ("collisions.qn", "q·N; or q = 0.0087 (give one of the two); r = 1 - 2q"),
    ("collisions.q", "q; or qn = q·N (give one of the two); r = 1 - 2q"),
    ("collisions.pairs", "false: ideal gas, disks do not collide"),
    ("collisions.tc", "TC model time (0: off)"),
    ("collisions.tangential", "rough disks or spheres: β in [-1, 1]; -1 smooth, 0 sticking, 1 perfectly rough"),
    (
        "collisions.inertia",
        "rough particles: κ = I/(m R²) in (0, 1]; default 0.5 (uniform disk), 0.4 in 3D (solid sphere)",
    ),
    ("collisions.spin_at_walls", "rough particles: keep | thermal (what a thermal wall does to the spin)"),
    ("run.seed", "random seed: same config and seed, same results bit for bit"),
    ("run.cycle", "collisions per particle in one cycle (c = 2·pairs/N)"),
    ("run.warmup_cycles", "cycles before measuring"),
    ("run.cycles", "cycles measured"),
    ("run.checkpoint_every", "cycles between checkpoints (0: only at the end)"),
    ("measure.grid", "[nx, ny] cells of the fields, profiles and Δ"),
    ("measure.circulation_grid", "cells of the field Φ is measured on"),
    ("measure.correlation_grid", "cells of the field C_tot is measured on"),
    ("measure.sample_interval", "time between samples (≈ half a mean free time at T = 1)"),
    ("measure.window_cycles", "cycles per averaging window; run.cycles must be a multiple"),
    ("measure.snapshot_every", "cycles between particle snapshots; 0 = none"),
    ("measure.snapshot_format", "lammps (text dump) | gsd (HOOMD, OVITO, freud)"),
    ("measure.snapshot_precision", "double | single (digits of the lammps dump)"),
    ("engine.shell", "half-side of the neighbour shells in σ: speed only"),
    ("species.name", "a species: its name in tables, fields and pictures"),
    ("species.fraction", "number fraction (normalised over the species)"),
    ("species.diameter", "diameter in σ (or diameter_range = [min, max])"),
    ("species.diameter_range", "diameters spread evenly over [min, max]"),
    ("species.mass", "mass of each disk in m (default d²)"),
    ("collisions.pair_restitution.species", "the pair of species"),
    ("collisions.pair_restitution.restitution", "r of that pair"),
];

/// Integer keys that also take integral floats (`n = 1e5`, `cycles = 40.0`),
/// with messages in the user's words ("a non-negative integer").
mod integer {
    use serde::de::{self, Deserializer, Visitor};
    use std::fmt;

    struct Integer {
        unsigned: bool,
    }

    /// Integral floats up to 2⁵³ are integers exactly.
    const EXACT: f64 = 9_007_199_254_740_992.0;

    impl<'de> Visitor<'de> for Integer {
        type Value = i128;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str(if self.unsigned { "a non-negative integer" } else { "an integer" })
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<i128, E> {
            if self.unsigned && v < 0 {
                return Err(E::custom(format!("expected a non-negative integer, got {v}")));
            }
            Ok(v as i128)
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<i128, E> {
            Ok(v as i128)
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<i128, E> {
            if v.fract() == 0.0 && v.abs() <= EXACT {
                return self.visit_i64(v as i64);
            }
            Err(E::custom(format!(
                "expected {}, got {v}",
                if self.unsigned { "a non-negative integer" } else { "an integer" }
            )))
        }
    }

    fn value<'de, D: Deserializer<'de>>(d: D, unsigned: bool) -> Result<i128, D::Error> {
        d.deserialize_any(Integer { unsigned })
    }

    pub fn signed<'de, D: Deserializer<'de>>(d: D) -> Result<i64, D::Error> {
        let v = value(d, false)?;
        i64::try_from(v).map_err(|_| de::Error::custom(format!("{v} is too large")))
    }

    pub fn unsigned<'de, D: Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
        let v = value(d, true)?;
        u64::try_from(v).map_err(|_| de::Error::custom(format!("{v} is too large")))
    }

    struct Wrapped(i64);
    impl<'de> serde::Deserialize<'de> for Wrapped {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            signed(d).map(Wrapped)
        }
    }

    pub fn pair<'de, D: Deserializer<'de>>(d: D) -> Result<[i64; 2], D::Error> {
        let [a, b]: [Wrapped; 2] = serde::Deserialize::deserialize(d)?;
        Ok([a.0, b.0])
    }
}

/// "JSON" or "YAML" when a config file is evidently one of those.
fn not_toml(path: &Path, text: &str) -> Option<&'static str> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("json") => return Some("JSON"),
        Some("yaml" | "yml") => return Some("YAML"),
        _ => {}
    }
    let first = text.lines().map(str::trim).find(|l| !l.is_empty() && !l.starts_with('#'))?;
    if first.starts_with('{') {
        Some("JSON")
    } else if first == "---" || (first.contains(": ") && !first.contains('=') && !first.starts_with('[')) {
        Some("YAML")
    } else {
        None
    }
}

/// The first line of an error message, trimmed (messages stay one line).
pub(crate) fn first_line(s: &str) -> String {
    s.lines().next().unwrap_or("").trim().to_string()
}

/// Turns a toml error into "file:line:col" and its message.
fn toml_error(text: &str, name: &str, e: toml::de::Error) -> ConfigError {
    let origin = match e.span() {
        Some(span) => {
            let (line, col) = line_col(text, span.start);
            format!("{name}:{line}:{col}")
        }
        None => name.to_string(),
    };
    ConfigError { origin, key: String::new(), message: e.message().trim().to_string() }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// "file:line:col" of a dotted key's value in the file, or just the file name.
fn locate(text: &str, name: &str, key: &str) -> String {
    let Ok(root) = toml::de::DeTable::parse(text) else {
        return name.to_string();
    };
    let mut table = root.get_ref();
    let parts: Vec<&str> = key.split('.').collect();
    for (k, part) in parts.iter().enumerate() {
        let Some((_, value)) = table.iter().find(|(key, _)| key.get_ref().as_ref() == *part) else {
            return name.to_string();
        };
        if k + 1 == parts.len() {
            let (line, col) = line_col(text, value.span().start);
            return format!("{name}:{line}:{col}");
        }
        match value.get_ref() {
            toml::de::DeValue::Table(t) => table = t,
            _ => return name.to_string(),
        }
    }
    name.to_string()
}

/// Applies one `section.key=value` override; the value is read as TOML, a
/// bare word as a string.
fn apply_override(table: &mut toml::Table, spec: &str) -> Result<(), ConfigError> {
    let err = |message: String| ConfigError { origin: format!("--set {spec}"), key: String::new(), message };
    let Some((key, raw)) = spec.split_once('=') else {
        return Err(err("expected section.key=value".into()));
    };
    let key = key.trim();
    let raw = raw.trim();
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(err(format!("`{key}` is not a dotted key like system.n")));
    }
    let value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t.remove("v").expect("parsed v"),
        Err(_) => toml::Value::String(raw.to_string()),
    };
    let mut current = table;
    for part in &parts[..parts.len() - 1] {
        let entry = current.entry(part.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        current = match entry {
            toml::Value::Table(t) => t,
            _ => return Err(err(format!("`{part}` is a value, not a section"))),
        };
    }
    let last = parts[parts.len() - 1];
    // q and qN are two spellings of one value: setting one replaces the other
    if parts.len() == 2 && parts[0] == "collisions" {
        match last {
            "q" => current.remove("qn"),
            "qn" => current.remove("q"),
            _ => None,
        };
    }
    current.insert(last.to_string(), value);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_has_a_comment_and_the_commented_config_reads_back() {
        let c = Config::default().with_every_key();
        let text = c.commented_toml();
        for line in text.lines().filter(|l| l.contains(" = ")) {
            assert!(line.contains(" # "), "no comment: {line}");
        }
        assert_eq!(Config::from_toml(&text, "t", &[]).unwrap(), c);
        let q = Config::from_toml("[collisions]\nq = 0.01\n", "t", &[]).unwrap().commented_toml();
        assert!(q.contains("# q; or qn"), "{q}");
    }

    #[test]
    fn every_key_is_written_and_q_replaces_qn() {
        let c = Config::from_toml("", "t", &[]).unwrap();
        assert!(c.to_toml().contains("qn = 20.0"), "{}", c.to_toml());
        let d = Config::from_toml(&c.to_toml(), "t", &["collisions.q=0.01".into()]).unwrap();
        assert_eq!((d.collisions.q, d.collisions.qn), (Some(0.01), None));
        assert_eq!(d.dissipation(), (0.01, 23.0));
        let e = Config::from_toml(&d.to_toml(), "t", &["collisions.qn=8".into()]).unwrap();
        assert_eq!((e.collisions.q, e.collisions.qn), (None, Some(8.0)));
        assert!(Config::from_toml("[collisions]\nq = 0.01\nqn = 8\n", "t", &[]).is_err());
    }

    #[test]
    fn integer_keys_take_integral_floats_and_say_integer_otherwise() {
        let c = Config::from_toml("[system]\nn = 1e4\n[run]\ncycles = 40.0\nseed = 7.0\n", "t", &[]).unwrap();
        assert_eq!((c.system.n, c.run.cycles, c.run.seed), (10_000, 40, 7));
        let c = Config::from_toml("", "t", &["system.n=2.3e3".into(), "measure.grid=[10.0, 5]".into()]).unwrap();
        assert_eq!((c.system.n, c.measure.grid), (2300, [10, 5]));
        let e = Config::from_toml("[system]\nn = 1.5\n", "t", &[]).unwrap_err().to_string();
        assert!(e.contains("`system.n`") && e.contains("expected an integer, got 1.5"), "{e}");
        let e = Config::from_toml("", "t", &["run.seed=-1".into()]).unwrap_err().to_string();
        assert!(e.contains("`run.seed`") && e.contains("expected a non-negative integer, got -1"), "{e}");
        let e = Config::from_toml("[run]\nwarmup_cycles = 2.5\n", "t", &[]).unwrap_err().to_string();
        assert!(e.contains("a non-negative integer") && !e.contains("u64"), "{e}");
    }

    #[test]
    fn default_is_the_papers_case() {
        let c = Config::load(None, &[]).unwrap();
        let r = c.resolve();
        assert_eq!(r.params.n, 2300);
        assert!((r.params.height - 100.178).abs() < 1e-3);
        assert!((r.params.gravity - 9.98e-4).abs() < 1e-6);
        assert_eq!(r.qn, 20.0);
    }

    #[test]
    fn overrides_are_read_as_toml_or_bare_words() {
        let sets = ["collisions.qn=8", "walls.sides=periodic", "collisions.pairs=false", "run.cycles = 5"];
        let c = Config::from_toml("", "", &sets.map(String::from)).unwrap();
        assert_eq!(c.collisions.qn, Some(8.0));
        assert_eq!(c.walls.sides, SideWalls::Periodic);
        assert!(!c.collisions.pairs);
        assert_eq!(c.run.cycles, 5);
    }

    #[test]
    fn resolved_config_round_trips() {
        let c = Config::from_toml("[collisions]\nq = 0.01\n", "x", &[]).unwrap();
        let back = Config::from_toml(&c.to_toml(), "y", &[]).unwrap();
        assert_eq!(c, back);
    }

    #[test]
    fn a_bad_value_from_a_file_names_line_and_column() {
        let e = Config::from_toml("[system]\nn = 10\narea_fraction = 1.5\n", "c.toml", &[]).unwrap_err();
        assert_eq!(e.origin, "c.toml:3:17");
        assert_eq!(e.key, "system.area_fraction");
    }

    #[test]
    fn a_bad_override_names_the_flag() {
        let e = Config::from_toml("", "", &["system.n=-3".into()]).unwrap_err();
        assert_eq!(e.origin, "--set system.n=-3");
        assert_eq!(e.key, "system.n");
        let e = Config::from_toml("", "", &["walls.sides=round".into()]).unwrap_err();
        assert_eq!(e.key, "walls.sides");
        assert!(e.message.contains("periodic"), "{e}");
    }

    #[test]
    fn a_vibrating_base_is_checked_key_by_key() {
        let vib = |extra: &[&str]| {
            let mut sets = vec!["walls.bottom=vibrating".to_string()];
            sets.extend(extra.iter().map(|s| s.to_string()));
            Config::from_toml("", "", &sets)
        };
        let ok = vib(&["walls.amplitude=0.05", "walls.frequency=2"]).unwrap();
        // the defaults are written out, so config.toml names every value used
        assert_eq!(
            (ok.walls.waveform, ok.walls.phase, ok.walls.plate_restitution),
            (Some(Waveform::Sine), Some(0.0), Some(1.0))
        );
        assert!(ok.to_toml().contains("waveform = \"sine\""));
        match ok.resolve().params.bottom {
            HorizontalWall::Vibrating(p) => assert_eq!((p.amplitude, p.frequency), (0.05, 2.0)),
            other => panic!("{other:?}"),
        }
        for (extra, key, words) in [
            (&["walls.frequency=2"][..], "walls.amplitude", "needs it"),
            (&["walls.amplitude=0.05"][..], "walls.frequency", "needs it"),
            (&["walls.amplitude=0", "walls.frequency=2"][..], "walls.amplitude", "positive"),
            (&["walls.amplitude=0.05", "walls.frequency=-1"][..], "walls.frequency", "positive"),
            (
                &["walls.amplitude=0.05", "walls.frequency=2", "walls.plate_restitution=1.5"][..],
                "walls.plate_restitution",
                "(0, 1]",
            ),
            (&["walls.amplitude=0.05", "walls.frequency=2", "walls.waveform=square"][..], "walls.waveform", "sawtooth"),
            (&["walls.amplitude=30", "walls.frequency=2"][..], "walls.amplitude", "quarter of the box"),
            (
                &["walls.amplitude=5", "walls.frequency=2", "system.area_fraction=0.8"][..],
                "walls.amplitude",
                "cannot start above",
            ),
        ] {
            let e = vib(extra).unwrap_err();
            assert_eq!(e.key, key, "{extra:?}: {e}");
            assert!(e.message.contains(words), "{extra:?}: {e}");
        }
        let e = Config::from_toml("", "", &["walls.amplitude=0.05".into()]).unwrap_err();
        assert_eq!(e.key, "walls.amplitude");
        assert!(e.message.contains("vibrating"), "{e}");
        let e = Config::from_toml("", "", &["walls.top=vibrating".into()]).unwrap_err();
        assert_eq!(e.key, "walls.top");
        // allowed but flagged: a plate too weak to lift a resting disk
        let weak = vib(&["walls.amplitude=0.001", "walls.frequency=0.1"]).unwrap();
        assert!(
            weak.warnings().iter().any(|w| w.contains("Γ") && w.contains("walls.frequency")),
            "{:?}",
            weak.warnings()
        );
        assert!(ok.warnings().is_empty(), "{:?}", ok.warnings());
    }
}
