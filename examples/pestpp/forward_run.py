"""The forward run a PEST++ control file names: reads recharge_mound.json (written by
PEST++ from recharge_mound.json.tpl, which sets the sand's conductivity K), runs it with
eisph and writes obs.txt, one observation a line, which obs.ins reads: the water table at
x = 0.25 m and x = 0.125 m (diagnostics.csv's columns water_table_m_x0.25 and
water_table_m_x0.125) at 50, 100, 150 and 200 s. (At 20-60 s, while the mound builds,
a reading jumped by up to 1.2 cm, a row of recharge, for a 1 % change of K; from 50 s
on it moves by 0.5-0.9 mm per 1 % and smoothly, which a least-squares search needs.)

    python forward_run.py            # in the directory PEST++ runs the model in
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import eisph

HERE = Path(__file__).resolve().parent
COLUMNS = {"wt_center": "water_table_m_x0.25", "wt_quarter": "water_table_m_x0.125"}


def template_case(k: float) -> dict:
    """The template's case with K = k, as PEST++ would write it (for runs without it)."""
    text = (HERE / "recharge_mound.json.tpl").read_text().split("\n", 1)[1]
    start, end = text.index("~"), text.index("~", text.index("~") + 1)
    return json.loads(text[:start] + repr(float(k)) + text[end + 1:])


def observations(case: dict, out: Path) -> dict:
    """Runs a case (CPU path, no progress) and reads its observations: name -> value."""
    r = eisph.run(case, out=out, backend="cpu", force=True, progress=False)
    d = r.diagnostics(as_frame=False)
    obs = {}
    for k, t in enumerate(d["time_s"]):
        if t <= 0.0:
            continue
        for name, col in COLUMNS.items():
            obs[f"{name}_{t:03.0f}"] = float(d[col][k])
    return obs


def write_obs(obs: dict, path: Path) -> None:
    """obs.txt: `name value` a line, in a fixed order (obs.ins reads it line by line)."""
    path.write_text("".join(f"{n} {v:.10e}\n" for n, v in sorted(obs.items())))


if __name__ == "__main__":
    case = json.loads(Path("recharge_mound.json").read_text())
    write_obs(observations(case, Path("run")), Path("obs.txt"))
    sys.exit(0)
