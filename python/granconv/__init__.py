"""granconv from Python: event-driven simulation of convection in granular
gases of inelastic hard disks under gravity.

The same runs as the ``granconv`` command (bit for bit for the same config
and seed), step-by-step simulations for notebooks, sweeps and their
analysis, with results as numpy arrays and pandas DataFrames::

    import granconv
    run = granconv.run({"collisions": {"qn": 8}, "run": {"cycles": 20}})
    print(run.summary["circulation"], run.fields["ux"].shape)

Units are those of the model (docs/MODEL.md of the repository): disk
diameter, disk mass and base temperature are 1.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Sequence, Union

import numpy as np

from . import _core

__all__ = [
    "Config",
    "Run",
    "Simulation",
    "SweepResult",
    "run",
    "resume",
    "load",
    "movie",
    "sweep",
    "collect",
    "theory",
    "__version__",
]

__version__: str = _core.__version__

PathLike = Union[str, "os.PathLike[str]"]


def _toml_value(value: Any) -> str:
    """A Python value as a TOML literal."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {_toml_value(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise ValueError(f"cannot put a {type(value).__name__} into a config: use numbers, strings, booleans or lists")


def _flatten(d: Mapping[str, Any], prefix: str = "") -> list:
    """{"collisions": {"qn": 8}} -> [("collisions.qn", 8)]"""
    items = []
    for key, value in d.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, Mapping) and prefix == "":
            items.extend(_flatten(value, dotted + "."))
        else:
            items.append((dotted, value))
    return items


class Config:
    """A run configuration: the built-in default (the paper's box at
    qN = 20), a TOML file, a TOML string or a nested dict, with every value
    checked as ``granconv run`` checks it. A bad value raises ``ValueError``
    with the message the command prints.

    >>> cfg = Config({"collisions": {"qn": 8}})
    >>> cfg.set("walls.sides", "periodic")["walls.sides"]
    'periodic'
    """

    def __init__(self, source: Union[None, Mapping[str, Any], PathLike, "Config"] = None):
        if source is None:
            self._toml = _core.check_config("", "defaults", [])
        elif isinstance(source, Config):
            self._toml = source._toml
        elif isinstance(source, Mapping):
            overrides = [f"{k}={_toml_value(v)}" for k, v in _flatten(source)]
            self._toml = _core.check_config("", "dict", overrides)
        elif isinstance(source, (str, os.PathLike)) and Path(source).is_file():
            self._toml = _core.check_config(Path(source).read_text(), str(source), [])
        elif isinstance(source, str) and ("=" in source or source.strip() == "" or "[" in source):
            self._toml = _core.check_config(source, "string", [])
        else:
            raise ValueError(f"{source!r} is neither a config file nor TOML text")

    @classmethod
    def from_file(cls, path: PathLike) -> "Config":
        """The config in a TOML file."""
        c = cls.__new__(cls)
        c._toml = _core.check_config(Path(path).read_text(), str(path), [])
        return c

    @classmethod
    def from_toml(cls, text: str) -> "Config":
        """The config in a TOML string."""
        c = cls.__new__(cls)
        c._toml = _core.check_config(text, "string", [])
        return c

    def set(self, key: str, value: Any) -> "Config":
        """Sets a dotted key (``"collisions.qn"``) and returns the config."""
        self._toml = _core.check_config(self._toml, "config", [f"{key}={_toml_value(value)}"])
        return self

    def __setitem__(self, key: str, value: Any) -> None:
        self.set(key, value)

    def __getitem__(self, key: str) -> Any:
        node: Any = self.to_dict()
        for part in key.split("."):
            if not isinstance(node, dict) or part not in node:
                if isinstance(node, dict) and key.startswith(("collisions.q", "collisions.qn")):
                    return None
                raise KeyError(key)
            node = node[part]
        return node

    def to_toml(self) -> str:
        """The config as TOML, as ``config.toml`` of a run holds it."""
        return self._toml

    def to_dict(self) -> dict:
        """The config as nested dicts."""
        return json.loads(_core.config_json(self._toml))

    def copy(self) -> "Config":
        return Config(self)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Config) and other._toml == self._toml

    def __repr__(self) -> str:
        return f"granconv.Config({self.to_dict()!r})"


def _as_config(config: Union[None, Config, Mapping[str, Any], PathLike]) -> Config:
    return config if isinstance(config, Config) else Config(config)


class _Progress:
    """A progress callback for the engine: a tqdm bar when tqdm is installed
    (the notebook bar in Jupyter), plain lines otherwise, nothing when off."""

    def __init__(self, enabled: bool, label: str):
        self.enabled = enabled
        self.label = label
        self.bar = None
        self.last_line = -1.0

    def __enter__(self) -> Optional[Callable[[float, float], None]]:
        if not self.enabled:
            return None
        try:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=1000, desc=self.label, bar_format="{desc} {bar} {percentage:3.0f}% {remaining}")
        except ImportError:
            self.bar = None
        return self

    def __call__(self, done: float, total: float) -> None:
        fraction = done / total if total > 0 else 1.0
        if self.bar is not None:
            self.bar.n = int(1000 * fraction)
            self.bar.refresh()
        elif fraction - self.last_line >= 0.1 or fraction >= 1.0 > self.last_line:
            self.last_line = fraction
            print(f"{self.label}: {100 * fraction:.0f}%", flush=True)

    def __exit__(self, *exc: Any) -> None:
        if self.bar is not None:
            self.bar.close()


def _read_csv(path: Path):
    """A granconv CSV (one comment line, then a header): a DataFrame when
    pandas is importable, else a dict of numpy arrays."""
    try:
        import pandas as pd

        return pd.read_csv(path, comment="#")
    except ImportError:
        with open(path) as f:
            lines = [line for line in f if not line.startswith("#")]
        header = lines[0].strip().split(",")
        rows = [line.rstrip("\n").split(",") for line in lines[1:] if line.strip()]
        columns = {}
        for k, name in enumerate(header):
            values = [r[k] for r in rows]
            try:
                columns[name] = np.array([float(v) if v != "" else np.nan for v in values])
            except ValueError:
                columns[name] = np.array(values)
        return columns


class Run:
    """A finished run folder: ``summary`` (summary.json as a dict),
    ``fields`` (fields.npz as a dict of numpy arrays), ``windows`` and
    ``profiles`` (DataFrames when pandas is importable), ``path``."""

    def __init__(self, path: PathLike):
        self.path = Path(path)
        if not (self.path / "summary.json").is_file():
            if (self.path / "checkpoint.bin").is_file():
                raise ValueError(
                    f"the run in {self.path} has not finished (no summary.json): continue it with "
                    f"granconv.resume({str(self.path)!r}) or `granconv run --resume {self.path}`"
                )
            raise ValueError(f"{self.path} is not a granconv run folder (no summary.json)")
        self._summary: Optional[dict] = None
        self._fields: Optional[dict] = None

    @property
    def summary(self) -> dict:
        if self._summary is None:
            self._summary = json.loads((self.path / "summary.json").read_text())
        return self._summary

    @property
    def fields(self) -> dict:
        if self._fields is None:
            with np.load(self.path / "fields.npz") as f:
                self._fields = {k: f[k] for k in f.files}
        return self._fields

    @property
    def metadata(self) -> dict:
        """The run's metadata stored in fields.npz (summary.json's content)."""
        return json.loads(bytes(self.fields["metadata_json"]).decode())

    @property
    def windows(self):
        return _read_csv(self.path / "windows.csv")

    @property
    def profiles(self):
        return _read_csv(self.path / "profiles.csv")

    @property
    def config(self) -> Config:
        return Config.from_file(self.path / "config.toml")

    def __repr__(self) -> str:
        return f"granconv.Run({str(self.path)!r})"


def run(
    config: Union[None, Config, Mapping[str, Any], PathLike] = None,
    out: Optional[PathLike] = None,
    *,
    start_from: Optional[PathLike] = None,
    progress: bool = True,
    force: bool = False,
    plots: bool = True,
) -> Run:
    """Runs a simulation as ``granconv run`` does and returns the finished
    run. ``out`` defaults to the next free ``runs/run-NNNN``. With
    ``start_from`` (a run folder) the run starts from that run's last state
    (``granconv run --from``), with that run's config when ``config`` is
    None; N, the box and the side walls must stay. The GIL is released
    while it runs; Ctrl-C (KeyboardInterrupt) stops it with a checkpoint
    that ``resume`` (or ``granconv run --resume``) continues."""
    if start_from is not None and config is None:
        cfg = Config.from_file(Path(start_from) / "config.toml")
    else:
        cfg = _as_config(config)
    folder = str(out) if out is not None else _core.next_run_dir("runs")
    with _Progress(progress, "run") as callback:
        _core.run(cfg.to_toml(), folder, force, not plots, callback, None if start_from is None else str(start_from))
    return Run(folder)


def resume(path: PathLike, *, cycles: Optional[int] = None, progress: bool = True, plots: bool = True) -> Run:
    """Continues an interrupted run from its checkpoint to its end. With
    ``cycles``, makes the run (a finished one too) one of that many
    measured cycles in all, bit for bit as if it had asked for them from
    the start (``granconv run --resume DIR --cycles N``)."""
    with _Progress(progress, "resume") as callback:
        _core.resume(str(path), not plots, callback, cycles)
    return Run(path)


def theory(
    config: Union[None, Config, Mapping[str, Any], PathLike] = None,
    *,
    coefficients: str = "enskog",
    jump: str = "kinetic",
    points: int = 48,
    onset: bool = True,
    out: Optional[PathLike] = None,
) -> dict:
    """What granular hydrodynamics predicts for a config, as ``granconv
    theory`` does: the conductive state (``conductive``, and
    ``conductive_other_jump`` for the other wall condition: Δ, Q(0), the
    temperatures at the base and the lid, the Knudsen number), the leading
    allowed ``modes`` at the config's qN, and the ``onset`` of the box and
    the channel (None with ``onset=False``). ``profile`` holds numpy arrays
    ``height``, ``density``, ``area_fraction``, ``T``, ``heat_flux`` of the
    conductive state. ``coefficients``: "enskog" or "dilute"; ``jump``:
    "kinetic" or "none". With ``out``, the command's files and figures are
    written there too. A config the theory does not cover (a vibrating
    base, no gravity, ...) raises ValueError naming the key."""
    cfg = _as_config(config)
    text, columns = _core.theory(cfg.to_toml(), coefficients, jump, points, onset, None if out is None else str(out))
    result = json.loads(text)
    result["profile"] = dict(zip(["height", "density", "area_fraction", "T", "heat_flux"], columns))
    return result


def load(path: PathLike) -> Run:
    """A finished run folder (written by ``granconv run`` or ``run``)."""
    return Run(path)


class Simulation:
    """A simulation under step-by-step control.

    >>> sim = Simulation({"system": {"n": 200}})
    >>> sim.advance(collisions=1000)
    >>> sim.positions.shape
    (200, 2)

    Between two ``advance`` calls the restitution and the wall temperature
    may change (a quench, a ramp of qN); the energy ledger stays closed, as
    it books what the walls give and the collisions take, whatever the
    parameters were. Advancing in pieces gives the same trajectory, bit for
    bit, as one advance of the sum.
    """

    def __init__(self, config: Union[None, Config, Mapping[str, Any], PathLike] = None):
        self.config = _as_config(config)
        self._sim = _core.Simulation(self.config.to_toml())

    def advance(
        self, *, cycles: Optional[float] = None, collisions: Optional[int] = None, time: Optional[float] = None
    ) -> None:
        """Advances by ``cycles`` (of the config's collisions per particle),
        by ``collisions`` pair collisions, or by ``time`` time units (give
        one). The GIL is released; Ctrl-C raises KeyboardInterrupt between
        chunks, leaving the simulation consistent."""
        given = [x is not None for x in (cycles, collisions, time)]
        if sum(given) != 1:
            raise ValueError("give exactly one of cycles, collisions or time")
        if cycles is not None:
            collisions = round(cycles * self.config["run.cycle"] * self.n / 2)
        if collisions is not None:
            if collisions < 0:
                raise ValueError(f"collisions must be non-negative, not {collisions}")
            self._sim.advance_collisions(int(collisions))
        else:
            if not time >= 0:
                raise ValueError(f"time must be non-negative, not {time}")
            self._sim.advance_time(float(time))

    @property
    def n(self) -> int:
        return self._sim.n

    @property
    def time(self) -> float:
        return self._sim.time

    @property
    def dimensions(self) -> int:
        """2 (disks) or 3 (spheres, ``system.dimensions = 3``)."""
        return self._sim.dimensions

    @property
    def positions(self) -> np.ndarray:
        """Positions at the current time: N×2 for disks, N×3 (x, y, z) for
        spheres (x wrapped in a channel, z in a periodic depth)."""
        return self._sim.positions()

    @property
    def velocities(self) -> np.ndarray:
        """Velocities at the current time: N×2 for disks, N×3 for spheres."""
        return self._sim.velocities()

    @property
    def ids(self) -> np.ndarray:
        """Each row's disk number in the initial state (rows are reordered as the engine renumbers disks)."""
        return self._sim.ids()

    @property
    def pair_collisions(self) -> int:
        return self._sim.pair_collisions

    @property
    def wall_collisions(self) -> int:
        return self._sim.wall_collisions

    @property
    def energy(self) -> dict:
        """total, initial, injected, dissipated and the ledger error
        |E − E0 − injected + dissipated| / E0."""
        return self._sim.energy()

    @property
    def temperature(self) -> float:
        """Mean kinetic temperature Σ m v² / 2N now."""
        return self._sim.temperature

    @property
    def momentum_x(self) -> float:
        return self._sim.momentum_x

    @property
    def restitution(self) -> float:
        return self._sim.restitution

    @restitution.setter
    def restitution(self, r: float) -> None:
        self._sim.set_restitution(float(r))

    @property
    def wall_temperature(self) -> float:
        return self._sim.wall_temperature

    @wall_temperature.setter
    def wall_temperature(self, t: float) -> None:
        self._sim.set_wall_temperature(float(t))

    def attach_measurements(self) -> None:
        """Starts the built-in measurements (the config's grids and sample
        interval) from now on: fields window by window, as in a run."""
        self._sim.attach_measurements()

    def end_window(self) -> None:
        """Closes the current averaging window and opens the next."""
        self._sim.end_window()

    def window_fields(self) -> dict:
        """The last closed window's fields on the main grid (ny×nx arrays:
        density, ux, uy) and the window's scalars."""
        return self._sim.window_fields()

    def fields(self) -> dict:
        """The fields averaged over the closed windows so far (ny×nx
        arrays: density, area_fraction, ux, uy, temperature; for spheres the
        averages over the depth, with volume_fraction and temperature_z)."""
        return self._sim.fields()

    def __repr__(self) -> str:
        return f"granconv.Simulation(n={self.n}, time={self.time:.6g}, pair_collisions={self.pair_collisions})"


class SweepResult:
    """A collected sweep folder: ``runs`` and ``aggregated`` (runs.csv and
    aggregated.csv as DataFrames when pandas is importable), ``fits``
    (fits.json as a dict), ``path``, and each run by name (``result.run(name)``)."""

    def __init__(self, path: PathLike):
        self.path = Path(path)
        self.runs = _read_csv(self.path / "runs.csv")
        self.aggregated = _read_csv(self.path / "aggregated.csv")
        self.fits = json.loads((self.path / "fits.json").read_text())

    def run(self, name: str) -> Run:
        return Run(self.path / "runs" / name)

    def __repr__(self) -> str:
        return f"granconv.SweepResult({str(self.path)!r})"


def sweep(
    sweep: Union[Mapping[str, Any], PathLike],
    out: PathLike,
    *,
    jobs: Optional[int] = None,
    progress: bool = True,
    force: bool = False,
    plots: bool = False,
) -> SweepResult:
    """Runs a sweep (a sweep file, or a dict in the sweep-file layout:
    ``{"vary": {"collisions.qn": [2, 8]}, "seeds": 2, "set": {...}}``) on
    ``jobs`` cores (default: all) in ``out``, as ``granconv sweep`` does,
    then collects it. Started again it skips finished runs and continues
    interrupted ones."""
    if isinstance(sweep, Mapping):
        text = _sweep_toml(sweep)
        name, base = str(sweep.get("name", Path(out).name)), "."
    else:
        path = Path(sweep)
        text, name, base = path.read_text(), path.stem, str(path.parent)
    with _Progress(progress, "sweep") as callback:
        _core.sweep(text, name, base, str(out), jobs or 0, force, not plots, callback)
    return SweepResult(out)


def _sweep_toml(d: Mapping[str, Any]) -> str:
    lines = []
    for key, value in d.items():
        if not isinstance(value, Mapping):
            lines.append(f"{key} = {_toml_value(value)}")
    for key, value in d.items():
        if isinstance(value, Mapping):
            lines.append(f"[{key}]")
            for k, v in _flatten(value):
                lines.append(f"{json.dumps(k)} = {_toml_value(v)}")
    return "\n".join(lines) + "\n"


def movie(
    path: PathLike, *, fps: int = 8, max_frames: int = 240, width: int = 720, disks: bool = False
) -> dict[str, int]:
    """Animates a finished run as ``granconv movie`` does: ``movie.gif`` (a
    box: the velocity field over density window by window; a channel: J(x)
    and the mass-flux field), and with ``disks=True`` ``disks.gif`` from its
    snapshots. Returns {file path: frames}. Bad input raises ValueError."""
    written = _core.movie(str(path), fps, max_frames, width, disks)
    return {p: n for p, n in written}


def collect(path: PathLike) -> SweepResult:
    """Collects a sweep folder (runs.csv, aggregated.csv, fits.json, the
    figures and report.md, as ``granconv collect``) and returns it."""
    _core.collect(str(path))
    return SweepResult(path)
