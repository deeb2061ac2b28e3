"""The lens recharge sweep as independent Dask tasks: one eisph run per recharge rate,
gathered into one table (sweep_dask.csv) and one plot (sweep_dask.png).

Each task is a whole run (it writes its own directory under --out, as `eisph sweep`
does), so tasks share nothing but the scene and scale to any cluster: on one machine a
local cluster, elsewhere the address of a Dask scheduler. eisph releases the GIL while
it runs, so threads of one worker run rates side by side.

    python examples/python/sweep_dask.py --out out/sweep_dask
    python examples/python/sweep_dask.py --out out/sweep_dask --scheduler tcp://host:8786
    python examples/python/sweep_dask.py --out out/quick --end-time 600 --rates 1e-5,2e-5
"""

from __future__ import annotations

import argparse
import copy
import csv
import math
from pathlib import Path

import eisph

CASE = Path(__file__).resolve().parents[2] / "cases" / "lens_stoeckl2012_sea_boundary_dx15mm.json"


def at_rate(case: dict, w: float) -> dict:
    """The case with every inflow zone's Darcy velocity scaled to speed w (m/s), its
    direction kept, as `eisph sweep` sets a rate."""
    c = copy.deepcopy(case)
    for z in c["inflows"]:
        vx, vy = z["velocity_m_s"]
        s = math.hypot(vx, vy)
        z["velocity_m_s"] = [vx / s * w, vy / s * w]
    return c


def one_rate(case: dict, w: float, out: str, end_time, backend: str) -> dict:
    """One task: the run at rate w into out/recharge_<w>, and its final lens depth."""
    r = eisph.run(
        at_rate(case, w), out=Path(out) / f"recharge_{w:.3e}", backend=backend,
        end_time=end_time, force=True, progress=False,
    )
    d = r.diagnostics(as_frame=False)
    return {
        "recharge_m_s": w,
        "time_s": float(d["time_s"][-1]),
        "lens_depth_m": float(d["lens_depth_m"][-1]),
        "lens_depth_max_m": float(d["lens_depth_max_m"][-1]),
        "steps": r.summary["steps"],
        "wall_s": r.summary["wall_s"],
        "dir": str(r.dir),
    }


def sweep(client, case_path, rates, out, end_time=None, backend="cpu") -> list:
    """Submits one task per rate to the Dask client and gathers the rows, in rate order;
    writes out/sweep_dask.csv and, where matplotlib is installed, out/sweep_dask.png."""
    case = eisph.scene(case_path).case
    futures = [client.submit(one_rate, case, w, str(out), end_time, backend, pure=False)
               for w in rates]
    rows = sorted(client.gather(futures), key=lambda r: r["recharge_m_s"])
    Path(out).mkdir(parents=True, exist_ok=True)
    with open(Path(out) / "sweep_dask.csv", "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=list(rows[0]))
        wr.writeheader()
        wr.writerows(rows)
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no sweep_dask.png")
        return rows
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot([r["recharge_m_s"] for r in rows], [r["lens_depth_max_m"] for r in rows], "o-")
    ax.set_xlabel("recharge (m/s)")
    ax.set_ylabel("deepest lens depth (m)")
    ax.set_title(f"{eisph.scene(case_path).name}\nat t = {rows[0]['time_s']:.0f} s", fontsize=9)
    fig.tight_layout()
    fig.savefig(Path(out) / "sweep_dask.png", dpi=120)
    plt.close(fig)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--case", default=str(CASE))
    ap.add_argument("--out", required=True)
    ap.add_argument("--rates", default="6.65e-6,1.33e-5,2.66e-5",
                    help="recharge rates (m/s), comma-separated")
    ap.add_argument("--end-time", type=float, default=None, help="s (the case's by default)")
    ap.add_argument("--backend", default="cpu", choices=["auto", "cpu", "gpu"])
    ap.add_argument("--scheduler", default=None, help="a Dask scheduler's address")
    ap.add_argument("--threads", type=int, default=2, help="a local cluster's threads")
    a = ap.parse_args()
    from dask.distributed import Client, LocalCluster

    if a.scheduler:
        client = Client(a.scheduler)
    else:
        client = Client(LocalCluster(n_workers=1, threads_per_worker=a.threads, processes=False))
    rates = [float(w) for w in a.rates.split(",")]
    rows = sweep(client, a.case, rates, a.out, a.end_time, a.backend)
    for r in rows:
        print(f"{r['recharge_m_s']:.3e} m/s: lens {r['lens_depth_max_m']:.4f} m deep at "
              f"{r['time_s']:.0f} s ({r['steps']} steps in {r['wall_s']:.1f} s)")
    client.close()


if __name__ == "__main__":
    main()
