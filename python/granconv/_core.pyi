"""Type stubs of granconv._core, the Rust extension behind granconv."""

from typing import Callable, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

__version__: str

ProgressCallback = Optional[Callable[[float, float], None]]

def check_config(text: str, name: str, overrides: list[str]) -> str:
    """Checks TOML text plus `key=value` overrides; returns the config as TOML. ValueError names the key."""

def config_json(text: str) -> str:
    """The config as JSON."""

def next_run_dir(base: str) -> str:
    """The next free BASE/run-NNNN."""

def run(
    config: str, out: str, force: bool, no_plots: bool, progress: ProgressCallback = None, start_from: Optional[str] = None
) -> str:
    """Runs a config into `out` (GIL released); returns summary.json's text. Ctrl-C: KeyboardInterrupt after a checkpoint."""

def resume(out: str, no_plots: bool, progress: ProgressCallback = None, cycles: Optional[int] = None) -> str:
    """Continues the interrupted run in `out`; with `cycles`, extends it to that many measured cycles."""

def sweep(
    text: str, name: str, base: str, out: str, jobs: int, force: bool, no_plots: bool, progress: ProgressCallback = None
) -> None:
    """Runs a sweep in `out` on `jobs` cores (0: all) and collects it."""

def theory(
    text: str, coefficients: str, jump: str, points: int, onset: bool, out: Optional[str] = None
) -> Tuple[str, List[np.ndarray]]:
    """The hydrodynamic prediction: theory.json's text and the profile's five columns."""

def collect(path: str) -> None:
    """Writes runs.csv, aggregated.csv, fits.json, figures and report.md of a sweep folder."""

def movie(path: str, fps: int = 8, max_frames: int = 240, width: int = 720, disks: bool = False) -> list[tuple[str, int]]:
    """Writes movie.gif (and disks.gif) of a finished run; returns (path, frames) of each."""

class Simulation:
    dimensions: int
    n: int
    time: float
    pair_collisions: int
    wall_collisions: int
    temperature: float
    momentum_x: float
    restitution: float
    wall_temperature: float
    def __init__(self, config: str) -> None: ...
    def advance_collisions(self, n: int) -> None: ...
    def advance_time(self, dt: float) -> None: ...
    def set_restitution(self, r: float) -> None: ...
    def set_wall_temperature(self, t: float) -> None: ...
    def positions(self) -> npt.NDArray[np.float64]:
        """N×2 (disks) or N×3 (spheres)."""
    def velocities(self) -> npt.NDArray[np.float64]:
        """N×2 (disks) or N×3 (spheres)."""
    def ids(self) -> npt.NDArray[np.uint32]: ...
    def energy(self) -> dict[str, float]: ...
    def attach_measurements(self) -> None: ...
    def end_window(self) -> None: ...
    def window_fields(self) -> dict: ...
    def fields(self) -> dict: ...
