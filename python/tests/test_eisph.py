"""The Python face against the command line and the library: a Python run is the
command line's run bit for bit on the CPU path, bad scenes raise naming their field, the
arrays have their documented shapes and units, and a stopped run resumes to the
uninterrupted run."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import eisph

ROOT = Path(__file__).resolve().parents[2]
CASES = ROOT / "cases"


def cli() -> Path:
    """The command line's binary: EISPH_BIN, or target/release/eisph (built if absent)."""
    b = Path(os.environ.get("EISPH_BIN", ROOT / "target" / "release" / "eisph"))
    if not b.exists():
        subprocess.run(["cargo", "build", "--release", "--bin", "eisph"], cwd=ROOT, check=True)
    return b


@pytest.mark.parametrize(
    "case,end", [("recharge_box.json", 1.0), ("salt_patch.json", 1.0), ("sink_box.json", 2.0)]
)
def test_a_python_run_is_the_command_lines_bit_for_bit(tmp_path, case, end):
    # inflow and deletion budgets, salt transport, a sink: every file of the run equal
    # byte for byte (the pictures, diagnostics.csv, the VTK files), and the checkpoint
    # but for the wall time it records
    a, b = tmp_path / "cli", tmp_path / "py"
    subprocess.run(
        [cli(), "run", CASES / case, "--out", a, "--backend", "cpu", "--quiet",
         "--end-time", str(end)],
        check=True, capture_output=True,
    )
    r = eisph.run(CASES / case, out=b, backend="cpu", end_time=end, progress=False)
    assert r.status == "complete"
    names = sorted(p.name for p in a.iterdir() if p.name != "eisph-run.json")
    assert names == sorted(p.name for p in b.iterdir() if p.name != "eisph-run.json")
    assert "diagnostics.csv" in names and "checkpoint.json" in names
    for n in names:
        if n == "checkpoint.json":
            ca, cb = (json.loads((d / n).read_text()) for d in (a, b))
            ca.pop("wall_s"), cb.pop("wall_s")
            assert ca == cb
        else:
            assert (a / n).read_bytes() == (b / n).read_bytes(), n


@pytest.mark.parametrize(
    "edit,field",
    [
        (("numerics", "dx_m", -1.0), "numerics.dx_m"),
        (("run", "end_time_s", float("nan")), "run.end_time_s"),
        (("fluids", "fresh", {"density": "heavy"}), "fluids.fresh.density"),
        (("walls", "top", "sideways"), "walls.top"),
    ],
)
def test_bad_scenes_raise_with_the_field_named(edit, field):
    case = json.loads((CASES / "hydrostatic_porous.json").read_text())
    section, key, value = edit
    case[section][key] = value
    with pytest.raises(ValueError) as e:
        eisph.scene(case)
    assert e.value.field == field, str(e.value)
    assert field in str(e.value)


def test_bad_arguments_raise_with_what_is_wrong(tmp_path):
    with pytest.raises(OSError, match="cannot read case file"):
        eisph.scene(tmp_path / "no_such_case.json")
    with pytest.raises(ValueError) as e:
        eisph.run(CASES / "hydrostatic_porous.json", out=tmp_path / "r", backend="fast")
    assert e.value.field == "backend"
    with pytest.raises(eisph.ResumeError):
        eisph.resume(tmp_path / "nothing_here", backend="cpu")


def test_arrays_have_their_documented_shapes_and_units(tmp_path):
    sc = eisph.scene(CASES / "recharge_box.json")
    facts = sc.facts()
    r = eisph.run(sc, out=tmp_path / "r", backend="cpu", end_time=1.0, progress=False)
    d = r.diagnostics(as_frame=False)
    header = (r.dir / "diagnostics.csv").read_text().splitlines()[0].split(",")
    assert list(d) == header
    rows = len((r.dir / "diagnostics.csv").read_text().splitlines()) - 1
    assert all(v.shape == (rows,) and v.dtype == np.float64 for v in d.values())
    assert d["time_s"][0] == 0.0 and d["time_s"][-1] == pytest.approx(1.0)
    outs = r.outputs()
    assert len(outs) == rows
    first = r.particles(0)
    assert len(first["x"]) == facts["particles"]
    p = r.particles()
    n = len(p["x"])
    for k in ("x", "y", "pressure", "salinity", "density", "porosity", "kind", "id",
              "fluid_volume"):
        assert p[k].shape == (n,), k
    assert p["velocity"].shape == (n, 2)
    assert p["time"] == pytest.approx(1.0)
    fluid = p["kind"] == 0
    # the .vtp holds fluid and inflow particles; its fluid ones are the diagnostics'
    # particle count, and their volume sum the fluid volume (the file's float32 values
    # summed: a relative 1e-5 is 100 float32 roundings)
    assert fluid.sum() == d["particles"][-1]
    assert p["fluid_volume"][fluid].astype(np.float64).sum() == pytest.approx(
        d["fluid_volume_m2"][-1], rel=1e-5
    )
    # metres inside the domain, pascals at most rho g H at depth, densities of water
    dom = sc.case["domain"]
    assert p["x"].min() >= dom["min"][0] and p["x"].max() <= dom["max"][0]
    assert p["y"].min() >= dom["min"][1] and p["y"].max() <= dom["max"][1]
    assert 990.0 < p["density"].min() <= p["density"].max() < 1100.0
    assert p["pressure"].max() < 1.1 * 1000.0 * 9.81 * (dom["max"][1] - dom["min"][1])
    assert np.unique(p["id"]).size == n


def test_a_stopped_run_keeps_its_outputs_and_resumes_to_the_full_run(tmp_path):
    case = CASES / "recharge_box.json"
    full = eisph.run(case, out=tmp_path / "full", backend="cpu", end_time=1.5, progress=False)
    seen = []

    def stop_past(p):
        seen.append(p["time_s"])
        return p["time_s"] < 0.7  # False stops the run

    part = eisph.run(case, out=tmp_path / "part", backend="cpu", end_time=1.5, progress=stop_past)
    assert part.status == "stopped" and 0.7 <= part.summary["time_s"] <= 1.0 + 1e-9
    manifest = json.loads((part.dir / "eisph-run.json").read_text())
    assert manifest["status"] == "stopped"
    assert (part.dir / "checkpoint.json").exists()
    done = eisph.resume(part.dir, backend="cpu", progress=False)
    assert done.status == "complete"
    assert (full.dir / "diagnostics.csv").read_bytes() == (part.dir / "diagnostics.csv").read_bytes()


def test_ctrl_c_stops_the_run_and_keeps_its_checkpoint(tmp_path):
    import signal

    def interrupt(p):
        if p["time_s"] > 0.6:
            os.kill(os.getpid(), signal.SIGINT)

    # Python's own handler, as an interactive session has it (a process started in the
    # background inherits SIGINT ignored, and Python then installs none)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            eisph.run(CASES / "recharge_box.json", out=tmp_path / "r", backend="cpu",
                      end_time=1.5, progress=interrupt)
    finally:
        signal.signal(signal.SIGINT, previous)
    manifest = json.loads((tmp_path / "r" / "eisph-run.json").read_text())
    assert manifest["status"] == "stopped"
    assert (tmp_path / "r" / "checkpoint.json").exists()
    assert eisph.resume(tmp_path / "r", backend="cpu", progress=False).status == "complete"


def test_the_progress_callback_gets_the_documented_fields(tmp_path):
    got = []
    eisph.run(CASES / "hydrostatic_porous.json", out=tmp_path / "r", backend="cpu",
              end_time=0.3, progress=got.append)
    assert got, "no progress"
    assert set(got[-1]) == {"time_s", "start_s", "end_s", "steps", "steps_per_s", "particles"}
    assert got[-1]["time_s"] == pytest.approx(0.3) and got[-1]["end_s"] == 0.3
    assert [g["steps"] for g in got] == sorted(g["steps"] for g in got)


def test_a_dataframe_where_pandas_is_installed(tmp_path):
    pd = pytest.importorskip("pandas")
    r = eisph.run(CASES / "hydrostatic_porous.json", out=tmp_path / "r", backend="cpu",
                  end_time=0.2, progress=False)
    df = r.diagnostics()
    assert isinstance(df, pd.DataFrame) and df["time_s"].iloc[-1] == pytest.approx(0.2)


def test_a_sweep_on_a_local_dask_cluster_is_the_serial_runs(tmp_path):
    # two rates of the lens as Dask tasks on a local cluster (threads: eisph releases
    # the GIL), each row equal to the same rate run alone, and the table and plot written
    distributed = pytest.importorskip("dask.distributed")
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "sweep_dask", ROOT / "examples" / "python" / "sweep_dask.py")
    ex = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ex)
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                       dashboard_address=None)
    with distributed.Client(cluster) as client:
        rows = ex.sweep(client, ex.CASE, [1.33e-5, 2.66e-5], tmp_path / "sweep", end_time=30.0)
    cluster.close()
    assert [r["recharge_m_s"] for r in rows] == [1.33e-5, 2.66e-5]
    alone = ex.one_rate(eisph.scene(ex.CASE).case, 2.66e-5, str(tmp_path / "alone"), 30.0, "cpu")
    assert rows[1]["lens_depth_max_m"] == alone["lens_depth_max_m"]
    assert rows[1]["steps"] == alone["steps"]
    assert (tmp_path / "sweep" / "sweep_dask.csv").read_text().count("\n") == 3
    if importlib.util.find_spec("matplotlib"):
        assert (tmp_path / "sweep" / "sweep_dask.png").stat().st_size > 1000


def test_the_notebook_example_runs_and_draws_its_pictures(tmp_path):
    # the cells of examples/python/lens_notebook.py as a script, 120 s of the lens
    pytest.importorskip("matplotlib")
    env = dict(os.environ, EISPH_EXAMPLE_OUT=str(tmp_path / "lens"),
               EISPH_EXAMPLE_END_TIME="120", MPLBACKEND="Agg")
    env.pop("DISPLAY", None)
    r = subprocess.run([sys.executable, ROOT / "examples" / "python" / "lens_notebook.py"],
                       env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "fluid particles" in r.stdout
    for png in ("lens_depth.png", "salinity.png"):
        assert (tmp_path / "lens" / png).stat().st_size > 5000, png
    d = eisph.read_diagnostics(tmp_path / "lens", as_frame=False)
    assert d["time_s"][-1] == pytest.approx(120.0)
