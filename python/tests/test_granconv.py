"""Tests of the Python package against the command line and the physics
identities: bit-identical runs, arrays, errors, the GIL, Ctrl-C and resume,
advancing in pieces, a quench with the ledger closed, sweeps."""

import json
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import granconv

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("GRANCONV_BIN", REPO / "target" / "release" / "granconv"))
TIMINGS = ("cpu_seconds", "wall_seconds", "collisions_per_second")

SMALL = {
    "system": {"n": 300},
    "run": {"seed": 3, "cycle": 50, "warmup_cycles": 2, "cycles": 4},
    "measure": {"grid": [6, 6], "circulation_grid": [6, 6], "correlation_grid": [3, 3]},
}


def _need(module):
    """The module; skipped where it is missing, unless GRANCONV_REQUIRE_NOTEBOOK
    is set (as .ci/run sets it, having installed everything)."""
    import importlib

    if os.environ.get("GRANCONV_REQUIRE_NOTEBOOK"):
        return importlib.import_module(module)
    return pytest.importorskip(module)


def cli(*args):
    assert BIN.exists(), f"build the command first (cargo build --release): {BIN}"
    return subprocess.run([str(BIN), *map(str, args)], capture_output=True, text=True)


def summary_without_timings(path):
    s = json.loads((Path(path) / "summary.json").read_text())
    for k in TIMINGS:
        s.pop(k)
    return s


def same_fields(a, b):
    fa, fb = np.load(Path(a) / "fields.npz"), np.load(Path(b) / "fields.npz")
    assert sorted(fa.files) == sorted(fb.files)
    for k in fa.files:
        if k == "metadata_json":
            continue
        assert fa[k].dtype == fb[k].dtype and fa[k].shape == fb[k].shape, k
        assert fa[k].tobytes() == fb[k].tobytes(), f"{k} differs"


def test_a_python_run_equals_the_cli_run_bit_for_bit(tmp_path):
    cfg = granconv.Config(SMALL)
    run = granconv.run(cfg, tmp_path / "py", progress=False, plots=False)
    (tmp_path / "c.toml").write_text(cfg.to_toml())
    r = cli("run", tmp_path / "c.toml", "--out", tmp_path / "cli", "-q", "--no-plots")
    assert r.returncode == 0, r.stderr
    assert summary_without_timings(tmp_path / "py") == summary_without_timings(tmp_path / "cli")
    same_fields(tmp_path / "py", tmp_path / "cli")
    s = run.summary
    for k in TIMINGS:
        s.pop(k)
    assert s == summary_without_timings(tmp_path / "cli")
    for name in ("windows.csv", "profiles.csv"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()


def test_arrays_have_the_grid_shapes_and_load_reads_a_cli_run(tmp_path):
    r = cli(
        "run", "--out", tmp_path / "cli", "-q", "--no-plots",
        "--set", "system.n=300", "--set", "run.cycle=50", "--set", "run.warmup_cycles=1",
        "--set", "run.cycles=3", "--set", "measure.grid=[8, 5]",
    )
    assert r.returncode == 0, r.stderr
    run = granconv.load(tmp_path / "cli")
    f = run.fields
    assert f["x"].shape == (8,) and f["y"].shape == (5,)
    for name in ("density", "ux", "uy", "temperature", "area_fraction"):
        assert f[name].dtype == np.float64, name
        assert f[name].shape == (5, 8), name
    assert f["metadata_json"].dtype == np.uint8
    assert run.metadata["n"] == 300
    assert len(run.windows) == 3
    assert len(run.profiles) == 5
    assert run.summary["n"] == 300 and run.config["system.n"] == 300


def test_an_unfinished_or_foreign_folder_is_refused(tmp_path):
    with pytest.raises(ValueError, match="not a granconv run folder"):
        granconv.load(tmp_path)
    (tmp_path / "checkpoint.bin").write_bytes(b"x")
    with pytest.raises(ValueError, match="has not finished"):
        granconv.load(tmp_path)


def test_config_errors_raise_valueerror_naming_the_key():
    with pytest.raises(ValueError, match="collisions.qn"):
        granconv.Config({"collisions": {"qn": -1}})
    with pytest.raises(ValueError, match="system.nn"):
        granconv.Config().set("system.nn", 3)
    with pytest.raises(ValueError, match="walls.sides"):
        granconv.Config.from_toml('[walls]\nsides = "round"\n')
    cfg = granconv.Config()
    cfg["collisions.qn"] = 8
    assert cfg["collisions.qn"] == 8
    assert granconv.Config.from_toml(cfg.to_toml()) == cfg
    assert granconv.Config({"collisions": {"qn": 8}}) == cfg


def test_the_gil_is_released_while_a_run_is_in_flight(tmp_path):
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(1)
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    cfg = granconv.Config(SMALL).set("system.n", 1000).set("run.cycles", 10)
    t0 = time.perf_counter()
    granconv.run(cfg, tmp_path / "r", progress=False, plots=False)
    elapsed = time.perf_counter() - t0
    stop.set()
    t.join()
    # a thread sleeping 1 ms a tick gets ~1000 ticks a second when it can
    # run; with the GIL held for the whole run it would get a handful
    assert elapsed > 0.3, "the run is too short to tell"
    assert len(ticks) > 100 * elapsed, (len(ticks), elapsed)


def test_ctrl_c_leaves_a_checkpoint_that_the_cli_resumes(tmp_path):
    # Python's own Ctrl-C handler, also where SIGINT was ignored when the
    # interpreter started (a background job of a non-interactive shell)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    cfg = granconv.Config(SMALL).set("system.n", 1000).set("run.cycles", 60).set("run.checkpoint_every", 1)
    out = tmp_path / "r"

    def interrupt_later():
        while not (out / "checkpoint.bin").exists():
            time.sleep(0.002)
        time.sleep(0.1)
        os.kill(os.getpid(), signal.SIGINT)

    threading.Thread(target=interrupt_later, daemon=True).start()
    try:
        with pytest.raises(KeyboardInterrupt, match="--resume"):
            granconv.run(cfg, out, progress=False, plots=False)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert (out / "checkpoint.bin").exists() and not (out / "summary.json").exists()
    r = cli("run", "--resume", out, "-q", "--no-plots")
    assert r.returncode == 0, r.stderr
    straight = granconv.run(cfg, tmp_path / "straight", progress=False, plots=False)
    assert summary_without_timings(out) == summary_without_timings(straight.path)
    same_fields(out, straight.path)


def test_advancing_in_pieces_equals_one_advance_of_the_sum():
    cfg = granconv.Config(SMALL).set("walls.sides", "periodic")
    a, b = granconv.Simulation(cfg), granconv.Simulation(cfg)
    a.advance(collisions=30_000)
    for n in (1, 999, 10_000, 19_000):
        b.advance(collisions=n)
    assert a.pair_collisions == b.pair_collisions == 30_000
    assert a.time == b.time
    assert np.array_equal(a.ids, b.ids)
    assert a.positions.tobytes() == b.positions.tobytes()
    assert a.velocities.tobytes() == b.velocities.tobytes()
    c, d = granconv.Simulation(cfg), granconv.Simulation(cfg)
    c.advance(time=30.0)
    for dt in (0.5, 12.25, 17.25):
        d.advance(time=dt)
    assert c.time == d.time == 30.0
    assert c.positions.tobytes() == d.positions.tobytes()
    assert c.momentum_x == 0.0


def test_a_quench_keeps_the_energy_ledger_closed():
    sim = granconv.Simulation(SMALL)
    sim.advance(collisions=20_000)
    sim.restitution = 0.5
    sim.wall_temperature = 2.0
    sim.advance(cycles=1)
    e = sim.energy
    assert e["ledger_error"] < 1e-10, e
    assert sim.restitution == 0.5 and sim.wall_temperature == 2.0
    assert e["dissipated"] > 0 and e["injected"] > 0
    with pytest.raises(ValueError, match="restitution"):
        sim.restitution = 1.5


def test_built_in_measurements_attach_to_a_simulation():
    sim = granconv.Simulation(SMALL)
    sim.advance(cycles=1)
    with pytest.raises(ValueError, match="attach_measurements"):
        sim.fields()
    sim.attach_measurements()
    sim.advance(cycles=1)
    sim.end_window()
    w = sim.window_fields()
    assert w["ux"].shape == (6, 6) and w["density"].dtype == np.float64
    f = sim.fields()
    assert f["temperature"].shape == (6, 6) and np.all(f["temperature"] > 0)
    # about N disks on the grid: density × cell area summed
    cell = (f["x"][1] - f["x"][0]) * (f["y"][1] - f["y"][0])
    assert abs(f["density"].sum() * cell - sim.n) < 1e-6 * sim.n


def test_a_sweep_and_its_collection_come_back_as_tables(tmp_path):
    spec = {"name": "tiny", "seeds": 2, "set": SMALL | {"walls": {"sides": "periodic"}}, "vary": {"collisions.qn": [0, 10]}}
    spec["set"] = {f"{s}.{k}": v for s, d in spec["set"].items() for k, v in d.items()}
    result = granconv.sweep(spec, tmp_path / "sw", jobs=2, progress=False)
    assert len(result.runs) == 4
    assert set(result.runs["collisions.qn"]) == {0, 10}
    assert len(result.aggregated) == 2
    assert result.fits["sweep"] == "tiny"
    assert result.run(result.runs["name"][0]).summary["n"] == 300
    again = granconv.collect(tmp_path / "sw")
    assert list(again.runs["name"]) == list(result.runs["name"])


def test_progress_prints_plain_lines_without_tqdm(tmp_path, capsys, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_tqdm(name, *a, **k):
        if name.startswith("tqdm"):
            raise ImportError("no tqdm here")
        return real_import(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_tqdm)
    granconv.run(SMALL, tmp_path / "r", progress=True, plots=False)
    out = capsys.readouterr().out
    assert "run: 100%" in out


def test_a_finished_run_extended_from_python_equals_the_longer_run(tmp_path):
    long = granconv.run(granconv.Config(SMALL).set("run.cycles", 6), tmp_path / "long", progress=False, plots=False)
    granconv.run(SMALL, tmp_path / "short", progress=False, plots=False)
    extended = granconv.resume(tmp_path / "short", cycles=6, progress=False, plots=False)
    assert summary_without_timings(extended.path) == summary_without_timings(long.path)
    same_fields(extended.path, long.path)


def test_a_run_started_from_another_run_keeps_its_disks_and_refuses_another_n(tmp_path):
    a = granconv.run(SMALL, tmp_path / "a", progress=False, plots=False)
    b = granconv.run(granconv.Config(a.config).set("collisions.qn", 40), tmp_path / "b", start_from=a.path, progress=False, plots=False)
    assert b.summary["qn"] == 40
    assert abs(b.summary["energy"]["initial"] - a.summary["energy"]["final"]) < 1e-12 * a.summary["energy"]["final"]
    with pytest.raises(ValueError, match="system.n"):
        granconv.run(granconv.Config(a.config).set("system.n", 200), tmp_path / "c", start_from=a.path, progress=False)


def test_gsd_snapshots_are_read_by_gsd_and_ovito_and_start_a_run(tmp_path):
    gsd_hoomd = _need("gsd.hoomd")
    ovito_io = _need("ovito.io")
    cfg = granconv.Config(SMALL).set("measure.snapshot_every", 1)
    text = granconv.run(cfg, tmp_path / "text", progress=False, plots=False)
    binary = granconv.run(cfg.copy().set("measure.snapshot_format", "gsd"), tmp_path / "gsd", progress=False, plots=False)
    path = binary.path / "snapshots.gsd"
    with gsd_hoomd.open(path, "r") as traj:
        assert len(traj) == 4
        frame = traj[-1]
        assert frame.configuration.dimensions == 2
        assert frame.particles.N == 300
        assert frame.particles.position.dtype == np.float32 and frame.particles.position.shape == (300, 3)
        box = frame.configuration.box
        assert abs(box[0] - text.summary["width"]) < 1e-4 and abs(box[1] - text.summary["height"]) < 1e-4
        # the same trajectory as the text dump, in single precision
        lines = (text.path / "snapshots.lammpstrj").read_text().splitlines()
        atoms = lines[len(lines) - 300:]
        xy = np.array([[float(v) for v in line.split()[2:4]] for line in atoms])
        assert np.allclose(frame.particles.position[:, :2] + box[:2] / 2, xy, atol=1e-4)
    pipeline = ovito_io.import_file(str(path))
    assert pipeline.source.num_frames == 4
    assert pipeline.compute(3).particles.count == 300
    # a GSD frame as the initial state of a new run
    r = cli("run", "--initial", path, "--frame", "2", "--out", tmp_path / "from-gsd", "-q", "--no-plots",
            "--set", "system.n=300", "--set", "run.cycle=50", "--set", "run.cycles=2")
    assert r.returncode == 0, r.stderr


def test_a_vibrating_base_reports_its_plate_and_ovito_and_gsd_read_its_position(tmp_path):
    gsd_hoomd = _need("gsd.hoomd")
    ovito_io = _need("ovito.io")
    # the plate's keys come together: each set() is checked at once
    cfg = granconv.Config({**SMALL, "walls": {"bottom": "vibrating", "amplitude": 0.05, "frequency": 2.0}})
    cfg.set("measure.snapshot_every", 1).set("measure.snapshot_format", "gsd")
    run = granconv.run(cfg, tmp_path / "vib", progress=False, plots=False)
    plate = run.summary["plate"]
    omega = 2 * np.pi * 2.0
    assert plate["waveform"] == "sine"
    assert abs(plate["gamma"] - 0.05 * omega**2 / run.summary["gravity"]) < 1e-9 * plate["gamma"]
    assert plate["power_per_length"] > 0 and run.summary["energy"]["ledger_error"] < 1e-10
    with gsd_hoomd.open(run.path / "snapshots.gsd", "r") as traj:
        heights = [float(f.log["plate_position"][0]) for f in traj]
    assert len(heights) == 4 and all(0.0 <= y <= 0.1 for y in heights)
    data = ovito_io.import_file(str(run.path / "snapshots.gsd")).compute(3)
    assert abs(data.attributes["plate_position"] - heights[3]) < 1e-12
    with pytest.raises(ValueError, match="walls.frequency"):
        granconv.Config({"walls": {"bottom": "vibrating", "amplitude": 0.05}})


def test_theory_gives_the_conductive_state_and_the_onset_as_the_command_does(tmp_path):
    t = granconv.theory({"collisions.qn": 2}, points=32, out=tmp_path / "theory")
    p = t["profile"]
    assert p["height"].shape == (201,) and p["T"].shape == (201,)
    # the heat flux vanishes at the lid, and the base is hotter than the lid
    assert abs(p["heat_flux"][-1]) < 1e-8 and p["T"][0] > p["T"][-1]
    # the gas holds N disks: W ∫ n dy = N (trapezoid on 201 points: 1e-3)
    integral = np.trapezoid(p["density"], p["height"]) if hasattr(np, "trapezoid") else np.trapz(p["density"], p["height"])
    assert abs(integral * t["width"] / 2300 - 1) < 1e-3
    assert 1 < t["onset"]["box_walls"]["qn_critical"] < t["onset"]["channel"]["qn_critical"]
    saved = json.loads((tmp_path / "theory" / "theory.json").read_text())
    assert saved["conductive"]["delta"] == t["conductive"]["delta"]
    with pytest.raises(ValueError, match="walls.bottom"):
        granconv.theory({"walls.bottom": "vibrating", "walls.amplitude": 0.5, "walls.frequency": 0.05}, onset=False)
    with pytest.raises(ValueError, match="jump"):
        granconv.theory(None, jump="sometimes", onset=False)


def test_a_rough_mixture_runs_from_python_and_its_snapshots_carry_sizes_types_and_spins(tmp_path):
    gsd_hoomd = _need("gsd.hoomd")
    ovito_io = _need("ovito.io")
    cfg = granconv.Config({
        **SMALL,
        "collisions": {"qn": 10, "tangential": 0.0},
        "species": [{"name": "small", "fraction": 0.8}, {"name": "large", "fraction": 0.2, "diameter": 2.0}],
    })
    cfg.set("measure.snapshot_every", 1).set("measure.snapshot_format", "gsd")
    run = granconv.run(cfg, tmp_path / "mix", progress=False, plots=False)
    mixture = run.summary["mixture"]
    assert [s["count"] for s in mixture["species"]] == [240, 60]
    assert mixture["species"][1]["mass"] == 4.0 and mixture["rotational_temperature"] > 0
    with np.load(run.path / "fields.npz") as f:
        assert np.allclose(f["area_fraction_small"] + f["area_fraction_large"], f["area_fraction"])
    pd = _need("pandas")
    profiles = pd.read_csv(run.path / "species-profiles.csv", comment="#")
    assert set(profiles["species"]) == {"small", "large"}
    with gsd_hoomd.open(run.path / "snapshots.gsd", "r") as traj:
        frame = traj[-1]
        assert list(frame.particles.types) == ["small", "large"]
        large = frame.particles.typeid == 1
        assert large.sum() == 60 and np.all(frame.particles.diameter[large] == 2.0)
        assert np.all(frame.particles.mass[large] == 4.0)
        assert np.allclose(frame.particles.moment_inertia[large, 2], 0.5 * 4.0 * 1.0)
        assert frame.log["particles/angular_velocity_z"].shape == (300,)
    pipeline = ovito_io.import_file(str(run.path / "snapshots.gsd"))
    data = pipeline.compute(pipeline.source.num_frames - 1)
    radii = np.asarray(data.particles["Radius"])
    assert sorted(set(np.round(radii, 6))) == [0.5, 1.0]
    # the step-by-step Simulation runs one species of smooth disks and says so
    with pytest.raises(ValueError, match="species"):
        granconv.Simulation(cfg)


def test_movie_writes_gifs_whose_frames_pil_counts(tmp_path):
    Image = _need("PIL.Image")
    cfg = granconv.Config(SMALL).set("measure.snapshot_every", 2).set("run.cycles", 6)
    run = granconv.run(cfg, tmp_path / "r", progress=False, plots=False)
    written = granconv.movie(run.path, fps=4, width=320, disks=True)
    assert {Path(p).name: n for p, n in written.items()} == {"movie.gif": 6, "disks.gif": 3}
    for p, n in written.items():
        with Image.open(p) as im:
            assert im.n_frames == n and im.size[0] == 320
            assert im.info["duration"] == 250  # 4 frames per second
    with pytest.raises(ValueError, match="fps"):
        granconv.movie(run.path, fps=0)
    with pytest.raises(ValueError, match="not a finished run"):
        granconv.movie(tmp_path)


SPHERES = {
    "system": {"dimensions": 3, "n": 400, "depth": 4},
    "collisions": {"qn": 8},
    "run": {"cycle": 20, "warmup_cycles": 0, "cycles": 2},
    "measure": {"grid": [5, 5], "circulation_grid": [5, 5], "correlation_grid": [5, 5], "snapshot_every": 1},
}


def test_a_run_of_spheres_writes_3d_snapshots_that_gsd_and_ovito_read_and_depth_averaged_fields(tmp_path):
    gsd_hoomd = _need("gsd.hoomd")
    ovito_io = _need("ovito.io")
    cfg = granconv.Config(SPHERES)
    text = granconv.run(cfg, tmp_path / "text", progress=False, plots=False)
    binary = granconv.run(cfg.copy().set("measure.snapshot_format", "gsd"), tmp_path / "gsd", progress=False, plots=False)
    s = text.summary
    assert s["depth"] == 4 and s["config"]["system"]["dimensions"] == 3
    with gsd_hoomd.open(binary.path / "snapshots.gsd", "r") as traj:
        frame = traj[-1]
        assert frame.configuration.dimensions == 3
        box = frame.configuration.box
        assert abs(box[2] - 4) < 1e-6 and abs(box[0] - s["width"]) < 1e-4
        z = frame.particles.position[:, 2] + box[2] / 2
        # every sphere inside the depth, its centre half a diameter from the walls
        assert z.min() >= 0.5 - 1e-4 and z.max() <= 4 - 0.5 + 1e-4
        assert np.abs(frame.particles.velocity[:, 2]).max() > 0
        # the same trajectory as the text dump (z in its fifth column)
        lines = (text.path / "snapshots.lammpstrj").read_text().splitlines()
        dumped = np.array([[float(v) for v in line.split()[2:5]] for line in lines[-400:]])
        assert np.allclose(frame.particles.position + box[:3] / 2, dumped, atol=1e-4)
    data = ovito_io.import_file(str(text.path / "snapshots.lammpstrj")).compute(1)
    assert data.particles.count == 400
    assert abs(data.cell.matrix[2, 2] - 4) < 1e-9
    assert np.ptp(np.asarray(data.particles.positions)[:, 2]) > 1
    ov = ovito_io.import_file(str(binary.path / "snapshots.gsd")).compute(1)
    assert ov.particles.count == 400
    # the fields are averages over the depth, with T_z beside T_x and T_y
    f = np.load(text.path / "fields.npz")
    assert f["density"].shape == (5, 5) and "temperature_z" in f and "volume_fraction" in f
    assert np.allclose(f["temperature"], (f["temperature_x"] + f["temperature_y"] + f["temperature_z"]) / 3)
    assert f["density_3d"].shape[1:] == (5, 5)
    cell = s["width"] / 5 * s["height"] / 5 * 4
    assert abs(f["density"].sum() * cell - 400) < 1e-9
    profiles = text.profiles
    assert "T_z" in profiles.columns and "volume_fraction" in profiles.columns


def test_rough_spheres_write_their_3_vector_spins_and_moments_to_gsd_as_hoomd_names_them(tmp_path):
    gsd_hoomd = _need("gsd.hoomd")
    cfg = granconv.Config(SPHERES).set("collisions.tangential", 0.3).set("measure.snapshot_format", "gsd")
    run = granconv.run(cfg, tmp_path / "rough", progress=False, plots=False)
    assert run.summary["config"]["collisions"]["inertia"] == 0.4
    energy = run.summary["mixture"]["rotational_energy"]
    with gsd_hoomd.open(run.path / "snapshots.gsd", "r") as traj:
        frame = traj[-1]
        # a solid unit sphere: I = (2/5) m R² = 0.1 about every axis
        assert np.allclose(frame.particles.moment_inertia, 0.1)
        w = frame.log["particles/angular_velocity"]
        assert w.shape == (400, 3) and np.all(w != 0)
        # the last frame is the run's end: its spins hold the energy the summary reports
        assert abs(0.5 * 0.1 * (w ** 2).sum() / energy - 1) < 1e-12


def test_a_step_by_step_simulation_of_spheres_gives_n_by_3_arrays():
    sim = granconv.Simulation(SPHERES)
    sim.advance(collisions=2000)
    assert sim.dimensions == 3
    assert sim.positions.shape == (400, 3) and sim.velocities.shape == (400, 3)
    z = sim.positions[:, 2]
    assert z.min() >= 0.5 - 1e-12 and z.max() <= 3.5 + 1e-12
    e = sim.energy
    assert e["ledger_error"] < 1e-9
    # the kinetic temperature counts three degrees of freedom
    v = sim.velocities
    assert abs(sim.temperature - (v ** 2).sum() / (3 * 400)) < 1e-12


def test_3d_keys_in_a_2d_config_are_refused_naming_the_key():
    with pytest.raises(ValueError, match="system.depth"):
        granconv.Simulation({"system": {"depth": 5}})
    with pytest.raises(ValueError, match="system.depth"):
        granconv.run({"system": {"dimensions": 3}}, progress=False)
