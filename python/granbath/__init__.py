"""granbath from Python: scenes as objects, runs on the C++ core, results as
dicts and numpy arrays (docs/python.md).

    import granbath
    scene = granbath.Scene.from_file("parameters/paper/fig1_M100_langevin.prm")
    scene.set("Physics/Intruder mass", 50)
    result = granbath.run(scene)
    result.summary["T_tr"], result.table("timeseries.csv")["T_tr"]

The module runs the same code as the command line (granbath SCENE.prm): the
same checks, with bad input raised as ValueError carrying the command line's
one-line message; Ctrl-C stops a run as SIGINT stops the command line
(KeyboardInterrupt; with an output directory, the checkpoint that
``granbath --resume DIR`` or :func:`resume` completes); the GIL is released
while the solver runs.
"""

import csv
import io
import json
import warnings

import numpy as np

from . import _core

__all__ = ["Scene", "Result", "run", "resume", "version"]


def _prm_value(value):
    """A Python value as the text of a scene entry."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return ", ".join(_prm_value(v) for v in value)
    return str(value)


class Scene:
    """A scene: every entry of a .prm file (granbath --print-parameters),
    read from a file, a dict of ``"Subsection/Entry": value`` or both (the
    dict's entries set after the file's)."""

    def __init__(self, entries=None, file=None):
        self._parameters = _core.Parameters()
        if file is not None:
            self._parameters.read_file(str(file))
        for path, value in (entries or {}).items():
            self.set(path, value)

    @classmethod
    def from_file(cls, file, entries=None):
        return cls(entries, file=file)

    @classmethod
    def from_dict(cls, entries):
        return cls(entries)

    @classmethod
    def from_text(cls, text, entries=None):
        """A scene from .prm text (its includes relative to the working
        directory); it has no file: a checkpoint of its run holds its
        parameters, so ``granbath --resume`` needs none."""
        scene = cls()
        scene._parameters.read_text(text)
        for path, value in (entries or {}).items():
            scene.set(path, value)
        return scene

    @property
    def file(self):
        """The .prm file the scene was read from, or None."""
        return self._parameters.file or None

    def set(self, path, value=None):
        """Set one entry (``scene.set("Physics/Intruder mass", 5)``) or
        several (``scene.set({"Task": "stationary", ...})``); returns the
        scene. A value the entry's pattern rejects raises ValueError."""
        if isinstance(path, dict):
            for p, v in path.items():
                self._parameters.set(p, _prm_value(v))
        else:
            self._parameters.set(path, _prm_value(value))
        return self

    def get(self, path):
        """The entry's value as the scene text has it."""
        return self._parameters.get(path)

    def __getitem__(self, path):
        return self.get(path)

    def __setitem__(self, path, value):
        self.set(path, value)

    def paths(self):
        """Every entry's path, sorted."""
        return list(self._parameters.paths())

    def validate(self):
        """Every check the command line makes before a run (granbath
        --validate): raises ValueError with its one-line message, else
        returns the warnings (also issued as Python warnings)."""
        found = list(self._parameters.validate())
        for w in found:
            warnings.warn("granbath: " + w, stacklevel=2)
        return found

    def to_prm(self):
        """The scene as .prm text (every entry)."""
        return self._parameters.text()


def _column(values):
    """A CSV column as a float array (empty fields: NaN), else as strings."""
    try:
        return np.array([float(v) if v != "" else np.nan for v in values])
    except ValueError:
        return np.array(values, dtype=object)


def _parse_table(text):
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    return {name: _column([r[i] if i < len(r) else "" for r in body])
            for i, name in enumerate(header)}


class Result:
    """What a run produced, in memory.

    summary   summary.json as a dict
    files     every data file's text by name (the files the run writes, and
              P_points.csv, P at the mesh's points, which only the Python
              result holds; the VTU snapshots are not made in memory)
    points    for a sweep, every point's Result, in the order of sweep.csv
    incomplete  for a sweep some of whose points failed, the command line's
              message (exit status 3 there), else None
    """

    def __init__(self, captured):
        self.summary = json.loads(captured["summary"])
        self.files = {name: bytes(text).decode()
                      for name, text in captured["files"].items()}
        self.name = captured["name"] or None
        self.points = [Result(p) for p in captured["points"]]
        self.incomplete = captured.get("incomplete") or None
        self._tables = {}

    def __getitem__(self, key):
        return self.summary[key]

    def table(self, name):
        """Data file ``name`` (a CSV) as {column: numpy array}."""
        if name not in self.files:
            raise KeyError(f"{name}: not among this run's files "
                           f"({', '.join(sorted(self.files))})")
        if name not in self._tables:
            self._tables[name] = _parse_table(self.files[name])
        return self._tables[name]

    def dataframe(self, name):
        """Data file ``name`` as a pandas DataFrame (pandas must be installed)."""
        import pandas
        return pandas.DataFrame(self.table(name))

    @property
    def timeseries(self):
        """timeseries.csv (evolve, stationary): t, T_tr, a2, mass, ... per
        output time."""
        return self.table("timeseries.csv")

    @property
    def P_points(self):
        """(V, P): the velocities of the mesh's points, shape (n, d), and P
        there (physical units)."""
        t = self.table("P_points.csv")
        names = [c for c in t if c.startswith("V_")]
        return np.column_stack([t[c] for c in names]), t["P"]

    @property
    def P_map(self):
        """(V_x, V_y, P) on the regular grid of P_map.csv (stationary; in 3D
        the plane through the mean velocity): 1D axes and P[j, i] at
        (V_x[i], V_y[j])."""
        t = self.table("P_map.csv")
        vx, vy = np.unique(t["V_x"]), np.unique(t["V_y"])
        return vx, vy, t["P"].reshape(len(vy), len(vx))

    def correlation(self, model=None):
        """C(t) with its error bars: the Monte Carlo's (monte-carlo,
        compare), or with ``model`` the FE gas model's of a compare run.
        Returns (t, C, stderr); the FE's stderr is zeros."""
        if model is None:
            t = self.table("autocorrelation.csv")
            return t["t"], t["C"], t["stderr"]
        t = self.table(f"fe_autocorrelation_{model}.csv")
        names = list(t)
        return t[names[0]], t[names[1]], np.zeros_like(t[names[1]])

    @property
    def histogram(self):
        """The Monte Carlo's (V_x, V_y) histogram: (vx, vy, density, stderr),
        each of shape (bins, bins), indexed [i, k] at (vx[i], vy[k])."""
        t = self.table("histogram.csv")
        n = int(round(np.sqrt(len(t["vx"]))))
        return tuple(t[c].reshape(n, n) for c in ("vx", "vy", "density", "stderr"))


def _result(captured):
    result = Result(captured)
    if result.incomplete:
        warnings.warn("granbath: " + result.incomplete, stacklevel=3)
    return result


def run(scene, output=None, quiet=False):
    """Run ``scene`` (a Scene, a .prm path or a dict of entries) and return
    its Result. With ``output`` (a directory) the run also writes the usual
    files there, as ``granbath SCENE --output DIR``; without, it writes
    nothing. ``quiet`` silences the banner, report and progress line."""
    if not isinstance(scene, Scene):
        scene = Scene(scene) if isinstance(scene, dict) else Scene.from_file(scene)
    for w in scene._parameters.validate():
        warnings.warn("granbath: " + w, stacklevel=2)
    return _result(_core.run(scene._parameters,
                             None if output is None else str(output), quiet))


def resume(directory, quiet=False):
    """Continue the interrupted run in ``directory`` (granbath --resume DIR)."""
    return _result(_core.resume(str(directory), quiet))


def version():
    """What ``granbath --version`` prints: version, commit, build type and
    the libraries."""
    return _core.version()
