"""eisph from Python: build, check and run scenes, and read what a run writes.

A scene is a JSON file or a dict in the scene format (docs/scene-format.md); it is checked
by the same validation as the command line, and a bad field raises ValueError naming it
(its ``field`` attribute). A run is the command line's run: it writes the same
diagnostics.csv, VTK particle files, pictures and checkpoints, and ``resume`` goes on from
the last checkpoint. Long runs release the GIL; Ctrl-C stops a run at the next batch of
steps, keeping its outputs and checkpoint.

    import eisph
    scene = eisph.scene("cases/recharge_mound.json")
    result = eisph.run(scene, out="out/mound", backend="cpu", end_time=20.0)
    d = result.diagnostics()          # dict of numpy arrays (a DataFrame: as_frame=True)
    p = result.particles()            # the last output's particles
"""

from __future__ import annotations

import copy
import csv
import json
import os
import re
import sys
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Union

import numpy as np

from . import _eisph
from ._eisph import EisphError, GpuError, ResumeError, UnstableError

__all__ = [
    "Scene",
    "Run",
    "scene",
    "run",
    "resume",
    "read_diagnostics",
    "read_particles",
    "EisphError",
    "UnstableError",
    "ResumeError",
    "GpuError",
]
__version__ = _eisph.VERSION

Progress = Union[bool, Callable[[dict], Any], None]


class Scene:
    """A checked scene: ``case`` is the scene as a dict, every default filled in."""

    def __init__(self, case: Mapping[str, Any], origin: str = "<dict>"):
        text = json.dumps(case)
        self.case: dict = json.loads(_eisph.load(text, origin))
        self.origin = origin

    @classmethod
    def _checked(cls, case: dict, origin: str) -> "Scene":
        """A Scene of a case `_eisph.load` has just returned (checked, defaults filled)."""
        sc = cls.__new__(cls)
        sc.case, sc.origin = case, origin
        return sc

    @property
    def name(self) -> str:
        return self.case["name"]

    def facts(self) -> dict:
        """What the scene holds once seeded, without running it: particles, spacing,
        water depth, the step limits (name, dt in s) and the first step's dt."""
        return _eisph.facts(json.dumps(self.case))

    def with_changes(self, **fields: Any) -> "Scene":
        """A copy with fields set by path, ``numerics__dx_m=0.01`` for
        ``numerics.dx_m`` (checked again)."""
        case = copy.deepcopy(self.case)
        for path, value in fields.items():
            keys = path.split("__")
            node = case
            for k in keys[:-1]:
                node = node[int(k)] if isinstance(node, list) else node[k]
            last = keys[-1]
            if isinstance(node, list):
                node[int(last)] = value
            else:
                node[last] = value
        return Scene(case, self.origin)

    def __repr__(self) -> str:
        return f"Scene({self.name!r})"


def scene(source: Union[str, os.PathLike, Mapping[str, Any], Scene]) -> Scene:
    """A scene from a JSON file's path or from a dict (or a Scene, as it is)."""
    if isinstance(source, Scene):
        return source
    if isinstance(source, Mapping):
        return Scene(source)
    path = Path(source)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise OSError(f"cannot read case file {path}: {e}") from e
    return Scene._checked(json.loads(_eisph.load(text, str(path))), str(path))


class Run:
    """A run's directory and what the run that wrote it said about it."""

    def __init__(self, summary: dict):
        self.summary = summary
        self.dir = Path(summary["dir"])
        self.status: str = summary["status"]

    def diagnostics(self, as_frame: Optional[bool] = None):
        """diagnostics.csv (read_diagnostics)."""
        return read_diagnostics(self.dir, as_frame)

    def outputs(self) -> list:
        """The output series: (time in s, the .vtp file's path), in time order."""
        return outputs(self.dir)

    def particles(self, k: int = -1) -> dict:
        """The particles of output k (the last by default): read_particles."""
        return read_particles(self.outputs()[k][1])

    def __repr__(self) -> str:
        return f"Run({str(self.dir)!r}, status={self.status!r})"


def _progress(progress: Progress) -> Optional[Callable[[dict], Any]]:
    """The callback for a progress argument: True a bar (tqdm's, in a terminal or a
    notebook, where tqdm is installed; a line on stderr otherwise), False or None none,
    a callable itself (it gets a dict each batch of steps; returning False stops)."""
    if progress is None or progress is False:
        return None
    if callable(progress):
        return progress
    try:
        from tqdm.auto import tqdm
    except ImportError:
        tqdm = None
    state: dict = {}

    def show(p: dict) -> None:
        span = max(p["end_s"] - p["start_s"], 1e-300)
        done = (p["time_s"] - p["start_s"]) / span
        if tqdm is not None:
            if "bar" not in state:
                state["bar"] = tqdm(total=1000, unit="‰", leave=False)
            bar = state["bar"]
            bar.update(int(1000 * done) - bar.n)
            bar.set_postfix(t=f"{p['time_s']:.4g} s", steps=p["steps"])
            if done >= 1.0 - 1e-9:
                bar.close()
        else:
            end = "\n" if done >= 1.0 - 1e-9 else "\r"
            sys.stderr.write(
                f"t = {p['time_s']:.4g} s of {p['end_s']:.4g} ({100 * done:.0f} %), "
                f"{p['steps']} steps, {p['steps_per_s']:.0f} steps/s{end}"
            )

    return show


def run(
    source: Union[str, os.PathLike, Mapping[str, Any], Scene],
    out: Union[str, os.PathLike],
    backend: str = "auto",
    end_time: Optional[float] = None,
    dx: Optional[float] = None,
    force: bool = False,
    progress: Progress = True,
) -> Run:
    """Runs a scene into the directory ``out``, as ``eisph run`` does.

    backend: "auto" (the GPU path on a hardware adapter, else the CPU path), "gpu" or
    "cpu". end_time (s) and dx (m) override the scene's. force replaces a different
    earlier run in ``out``. progress: True a progress bar, False none, or a callable that
    gets a dict (time_s, start_s, end_s, steps, steps_per_s, particles) after each batch
    of steps and stops the run by returning False. A stopped run keeps its outputs and
    checkpoint (``resume`` goes on); its Run has status "stopped". Ctrl-C stops it too and
    raises KeyboardInterrupt.
    """
    sc = scene(source)
    if end_time is not None or dx is not None:
        changes = {}
        if end_time is not None:
            changes["run__end_time_s"] = float(end_time)
        if dx is not None:
            changes["numerics__dx_m"] = float(dx)
        sc = sc.with_changes(**changes)
    summary = _eisph.run(
        json.dumps(sc.case), os.fspath(out), backend, force, _progress(progress)
    )
    return Run(summary)


def resume(
    out: Union[str, os.PathLike],
    backend: str = "auto",
    end_time: Optional[float] = None,
    progress: Progress = True,
) -> Run:
    """Goes on with the run in ``out`` from its last checkpoint, to ``end_time`` where
    given (past the run's own, it extends a complete run), as ``eisph resume`` does."""
    summary = _eisph.resume(os.fspath(out), backend, end_time, _progress(progress))
    return Run(summary)


def read_diagnostics(dir_or_file: Union[str, os.PathLike], as_frame: Optional[bool] = None):
    """A run's diagnostics.csv as a dict of numpy float arrays, one per column, in the
    file's order (docs/outputs.md names each column and its unit). as_frame=True gives a
    pandas DataFrame; None gives one where pandas is installed."""
    path = Path(dir_or_file)
    if path.is_dir():
        path = path / "diagnostics.csv"
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{path} is empty")
    header, body = rows[0], rows[1:]
    data = np.array([[float(v) for v in r] for r in body], dtype=np.float64)
    data = data.reshape(len(body), len(header))
    columns = {name: data[:, k].copy() for k, name in enumerate(header)}
    if as_frame is None:
        try:
            import pandas  # noqa: F401

            as_frame = True
        except ImportError:
            as_frame = False
    if as_frame:
        import pandas as pd

        return pd.DataFrame(columns)
    return columns


def outputs(dir: Union[str, os.PathLike]) -> list:
    """A run's output series from particles.pvd: (time in s, .vtp path), in time order."""
    d = Path(dir)
    text = (d / "particles.pvd").read_text()
    found = re.findall(r'<DataSet\s+timestep="([^"]+)"[^>]*file="([^"]+)"', text)
    return [(float(t), d / f) for t, f in found]


_VTK_TYPES = {"Float32": np.float32, "Float64": np.float64, "Int64": np.int64}


def read_particles(path: Union[str, os.PathLike]) -> dict:
    """The particles of one .vtp file a run wrote, as numpy arrays: ``x`` and ``y`` (m),
    ``velocity`` (n, 2; m/s, the Darcy velocity in porous media), ``pressure`` (Pa),
    ``salinity`` (C, 0 fresh to 1 sea), ``density`` (kg/m^3), ``porosity``, ``kind``
    (int8: 0 fluid, 1 inflow), ``id`` (int64), ``fluid_volume`` (m^2 per unit
    thickness), each of shape (n,) but the velocity, and ``time`` (s). The values are the
    file's float32."""
    raw = Path(path).read_bytes()
    head_end = raw.index(b'<AppendedData encoding="raw">')
    head = raw[:head_end].decode()
    start = raw.index(b"_", head_end) + 1
    t = re.search(r'Name="TimeValue"[^>]*>([^<]+)<', head)
    out: dict = {"time": float(t.group(1)) if t else float("nan")}
    arrays = re.findall(
        r'<DataArray type="(\w+)" Name="(\w+)"(?: NumberOfComponents="(\d+)")? '
        r'format="appended" offset="(\d+)"/>',
        head,
    )
    for typ, name, comps, offset in arrays:
        at = start + int(offset)
        nbytes = int(np.frombuffer(raw, dtype="<u8", count=1, offset=at)[0])
        dtype = np.dtype(_VTK_TYPES[typ]).newbyteorder("<")
        v = np.frombuffer(raw, dtype=dtype, count=nbytes // dtype.itemsize, offset=at + 8)
        c = int(comps or 1)
        if c > 1:
            v = v.reshape(-1, c)
        out[name] = v.copy()
    pts = out.pop("Points")
    out["x"], out["y"] = pts[:, 0].copy(), pts[:, 1].copy()
    out["velocity"] = out["velocity"][:, :2].copy()
    out["kind"] = out["kind"].astype(np.int8)
    out["id"] = out["id"].astype(np.int64)
    for k in ("connectivity", "offsets"):
        out.pop(k, None)
    return out
