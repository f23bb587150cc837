"""The Python package against the command line it wraps (docs/python.md):
the same numbers bitwise, the same files, the same one-line errors, Ctrl-C
that leaves the command line's checkpoint, the GIL released while it runs.

Run by ctest (label python) as
    GRANBATH=build/bin/granbath PYTHONPATH=build/python /usr/bin/python3 -m pytest tests/python
"""
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import granbath

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
GRANBATH = os.environ.get("GRANBATH", os.path.join(ROOT, "build", "bin", "granbath"))
PARAMETERS = os.path.join(ROOT, "parameters")
SCENES = os.path.join(ROOT, "tests", "scenes")


def cli(*args, check=True):
    run = subprocess.run([GRANBATH, *args], capture_output=True, text=True)
    if check and run.returncode != 0:
        raise AssertionError(f"granbath {' '.join(args)}: exit {run.returncode}\n{run.stderr}")
    return run


def evolve_scene(end_time=12):
    """The paper's M = 100 relaxing from T = 1 (tests/scenes/interrupt/)."""
    scene = granbath.Scene.from_file(os.path.join(SCENES, "interrupt", "evolve_M100.prm"))
    scene.set("Time stepping/End time", end_time)
    return scene


def same_numbers(a, b):
    """Equal floats, NaN equal to NaN (an absent CSV field)."""
    return np.array_equal(a, b, equal_nan=True)


def test_stationary_T_tr_equals_the_command_line_bitwise(tmp_path):
    scene_file = os.path.join(PARAMETERS, "default.prm")
    cli(scene_file, "--output", str(tmp_path / "cli"))
    with open(tmp_path / "cli" / "summary.json") as f:
        expected = json.load(f)
    result = granbath.run(scene_file, quiet=True)
    for key in ("T_tr", "a2", "mass", "min_P"):
        assert result.summary[key] == expected[key], key
    # The physics, not only the agreement: the Langevin stationary state.
    assert abs(result["T_tr"] - result["theory"]["T_tr"]) < 1e-9 * result["theory"]["T_tr"]
    assert result.summary["provenance"]["commit"] == expected["provenance"]["commit"]
    # P on the mesh's points integrates to the mass (a nodal field: only a
    # check of the units and the weight here, to the mesh's resolution).
    V, P = result.P_points
    assert V.shape == (len(P), 2) and P.max() > 0
    vx, vy, grid = result.P_map
    assert grid.shape == (len(vy), len(vx))
    T_grid = np.sum(grid * (vx[None, :] ** 2 + vy[:, None] ** 2)) * (vx[1] - vx[0]) ** 2 \
        / np.sum(grid * (vx[1] - vx[0]) ** 2) * result["physics"]["M"] / 2
    assert abs(T_grid - result["T_tr"]) < 2e-3 * result["T_tr"]


def test_evolve_arrays_equal_the_csv_files(tmp_path):
    scene = evolve_scene()
    scene_file = tmp_path / "evolve.prm"
    scene_file.write_text(scene.to_prm())
    cli(str(scene_file), "--output", str(tmp_path / "cli"))
    in_memory = granbath.run(scene, quiet=True)
    written = granbath.run(scene, output=tmp_path / "py", quiet=True)
    for name in ("timeseries.csv", "P_slice.csv"):
        on_disk = (tmp_path / "cli" / name).read_text()
        assert in_memory.files[name] == on_disk, name
        assert (tmp_path / "py" / name).read_text() == on_disk, name
        columns = np.genfromtxt(tmp_path / "cli" / name, delimiter=",", names=True)
        table = in_memory.table(name)
        for column in columns.dtype.names:
            assert same_numbers(table[column], columns[column]), (name, column)
    t = in_memory.timeseries
    assert len(t["t"]) == 25 and t["t"][-1] > 0
    # The Ornstein-Uhlenbeck transient T_st + (T0 - T_st) exp(-2 t/tau).
    T_st, T0 = in_memory["theory"]["T_tr"], 1.0
    exact = T_st + (T0 - T_st) * np.exp(-2 * t["t_relaxation"])
    assert np.max(np.abs(t["T_tr"] - exact)) < 1e-6
    assert not (tmp_path / "py" / "P_points.csv").exists()


def test_a_bad_scene_raises_the_command_lines_message_and_writes_nothing(tmp_path):
    for name in ("bad_restitution", "bad_no_effects", "bad_memory_budget"):
        scene_file = os.path.join(SCENES, name + ".prm")
        run = cli(scene_file, "--output", str(tmp_path / "cli"), check=False)
        assert run.returncode == 1, name
        lines = [l for l in run.stderr.splitlines() if l.startswith("granbath: error")]
        assert len(lines) == 1, run.stderr
        message = lines[0].split(": ", 2)[2]
        output = tmp_path / ("py_" + name)
        with pytest.raises(ValueError) as error:
            granbath.run(granbath.Scene.from_file(scene_file), output=output, quiet=True)
        assert str(error.value) == message, name
        assert not output.exists(), name


def test_set_checks_the_pattern_and_a_dict_scene_equals_its_file():
    scene = granbath.Scene({"Task": "stationary", "Physics/Intruder mass": 50})
    with pytest.raises(ValueError, match="Physics/Restitution coefficient"):
        scene.set("Physics/Restitution coefficient", 1.5)
    with pytest.raises(ValueError, match="not a scene entry"):
        scene.set("Physics/Intruder mas", 5)
    assert scene["Physics/Intruder mass"] == "50"
    assert "Physics/Intruder mass" in scene.paths()
    again = granbath.Scene()
    again.set({"Task": "stationary", "Physics/Intruder mass": 50})
    assert again.to_prm() == scene.to_prm()


@pytest.mark.parametrize("source", ["file", "text"])
def test_keyboard_interrupt_leaves_a_checkpoint_that_resume_completes(tmp_path, source):
    """A scene read from a file (the checkpoint names it) and one built from
    text (no file: the checkpoint's parameters are the scene)."""
    scene = evolve_scene(end_time=24)  # about 5 s
    scene_file = tmp_path / "long.prm"
    scene_file.write_text(scene.to_prm())
    out = tmp_path / "run"
    make = (f"granbath.Scene.from_file({str(scene_file)!r})" if source == "file" else
            f"granbath.Scene.from_text(open({str(scene_file)!r}).read())")
    script = (
        "import sys, granbath\n"
        f"scene = {make}\n"
        "try:\n"
        f"    granbath.run(scene, output={str(out)!r}, quiet=True)\n"
        "except KeyboardInterrupt as e:\n"
        "    print('interrupted:', e); sys.exit(42)\n"
        "sys.exit(0)\n")
    reference = granbath.run(scene, quiet=True)
    delay = 0.4 * reference["wall_time_s"]
    for attempt in range(4):
        child = subprocess.Popen([sys.executable, "-c", script], env=os.environ,
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(delay + 1.0)  # the import and the set-up first
        child.send_signal(signal.SIGINT)
        stdout, stderr = child.communicate(timeout=600)
        if child.returncode == 42:
            break
        assert child.returncode == 0, stderr
        delay /= 2  # the run ended before the signal: try earlier
    assert child.returncode == 42, stderr
    assert "granbath --resume" in stdout
    assert (out / "checkpoint.json").exists()
    with open(out / "summary.json") as f:
        assert json.load(f)["complete"] is False
    cli("--resume", str(out))
    assert not (out / "checkpoint.json").exists()
    with open(out / "summary.json") as f:
        resumed = json.load(f)
    assert resumed["complete"] is True
    # Resumed from its checkpoint, the run ends where the uninterrupted one did.
    assert (out / "timeseries.csv").read_text() == reference.files["timeseries.csv"]
    assert resumed["T_tr"] == reference["T_tr"]


def test_the_gil_is_released_while_the_solver_runs():
    """This thread runs while two others each run the scene; their results
    are the serial run's, bit for bit."""
    scene = evolve_scene(end_time=24)
    reference = granbath.run(scene, quiet=True)
    results = [None, None]

    def run(i):
        results[i] = granbath.run(scene, quiet=True)

    workers = [threading.Thread(target=run, args=(i,)) for i in range(2)]
    start = time.monotonic()
    for w in workers:
        w.start()
    ticks = [start]
    while any(w.is_alive() for w in workers):
        time.sleep(0.01)
        ticks.append(time.monotonic())
    wall = ticks[-1] - start
    # With the GIL held, this thread would not run until the solves ended:
    # one gap as long as the run. Released, the gaps are the scheduler's.
    gap = max(b - a for a, b in zip(ticks, ticks[1:]))
    assert wall > 1 and len(ticks) > 10 and gap < 0.25 * wall, (len(ticks), gap, wall)
    # The two runs go one after the other (docs/python.md), each the serial
    # run bit for bit.
    for r in results:
        assert r.files["timeseries.csv"] == reference.files["timeseries.csv"]
        assert r["T_tr"] == reference["T_tr"]


def test_a_sweep_returns_every_points_result():
    result = granbath.run(os.path.join(SCENES, "sweep_dimension.prm"), quiet=True)
    rows = result["sweep"]["points"]
    assert len(result.points) == len(rows) == 2
    for point, row in zip(result.points, rows):
        assert point.name == row["directory"]
        assert point["T_tr"] == row["T_tr"]
        assert abs(point["T_tr"] - point["theory"]["T_tr"]) < 1e-8 * point["theory"]["T_tr"]
        assert point.P_points[0].shape[1] == point["physics"]["d"]
    assert "sweep.csv" in result.files
    table = result.table("sweep.csv")
    assert same_numbers(table["T_tr"], [r["T_tr"] for r in rows])


def test_the_monte_carlo_histogram_and_correlation(tmp_path):
    scene = granbath.Scene.from_file(os.path.join(PARAMETERS, "paper", "fig1_M100_monte_carlo.prm"))
    scene.set({"Monte Carlo/Walkers": 2000, "Monte Carlo/Measurement relaxation times": 20})
    result = granbath.run(scene, output=tmp_path / "mc", quiet=True)
    for name in ("histogram.csv", "autocorrelation.csv"):
        assert (tmp_path / "mc" / name).read_text() == result.files[name]
    vx, vy, density, stderr = result.histogram
    width = vx[1, 0] - vx[0, 0]
    inside = 1 - result["histogram_outside_fraction"]
    assert abs(density.sum() * width ** 2 - inside) < 1e-9
    t, C, error = result.correlation()
    # C(0) = <V_x^2> = T_tr/M: the same samples as the temperature.
    assert t[0] == 0 and abs(C[0] - result["T_tr"] / result["physics"]["M"]) < 1e-12 * C[0]
    assert np.all(error >= 0)


def test_version_is_the_command_lines():
    assert granbath.version() == cli("--version").stdout
