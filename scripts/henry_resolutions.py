#!/usr/bin/env python3
"""Writes Henry's problem at other porous spacings than the shipped 5 cm and 3.5 cm cases,
for the speed-against-error table of docs/validation/henry.md.

    python3 scripts/henry_resolutions.py [--sweeps N] OUTDIR [SPACING_M ...]

For each spacing s (default 0.1 and 0.0625 m) it writes henry_dx<mm>mm.json and
henry_half_inflow_dx<mm>mm.json into OUTDIR, from cases/henry.json and
cases/henry_half_inflow.json: dx_m = s sqrt(eps), and the inflow zone (and the domain and
the medium left of the aquifer) made the fewest whole rows of the medium's lattice that are
at least the kernel support 2h = 2.4 s and at least the shipped 0.15 m, and the adaptive step's cap raised from 0.05 s to 10 s\n(the confined limit, which grows as s^4, then sets it). --sweeps N sets
numerics.pressure_sweeps (the shipped cases' 20 by default; the table's first runs took 5).
Nothing else changes.
"""
import json
import math
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent


def variant(src, s, sweeps):
    c = json.loads((ROOT / "cases" / src).read_text())
    if sweeps is not None:
        c["numerics"]["pressure_sweeps"] = sweeps
    eps = c["media"][0]["porosity"]
    z = c["inflows"][0]
    # 2h = 2.4 s is at most 3 rows of s; the shipped zone is 0.15 m
    rows = max(3, math.ceil(0.15 / s - 1e-9))
    t = round(rows * s, 6)
    z["thickness_m"] = t
    c["domain"]["min"][0] = -t
    for v in c["media"][0]["polygon"]:
        if v[0] < 0.0:
            v[0] = -t
    c["numerics"]["dx_m"] = round(s * math.sqrt(eps), 6)
    # the confined limit grows as dx^4 (0.046 s at 5 cm, 0.74 s at 10 cm): the default
    # cap of 0.05 s would hold the coarse spacings at the 5 cm step
    c["numerics"]["dt"] = {"adaptive": {"max_s": 10.0}}
    mm = f"{s * 1000:g}".replace(".", "p")
    c["name"] += f", {s * 100:g} cm"
    c["description"] = c["description"].replace(" 5 cm porous spacing (dx = 0.05 sqrt(0.35)).", "")
    c["description"] += (
        f" Written by scripts/henry_resolutions.py at {s * 100:g} cm porous spacing; "
        f"the inflow zone {rows} rows of that lattice ({t:g} m)."
    )
    return mm, c


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    args = sys.argv[1:]
    sweeps = None
    if args[:1] == ["--sweeps"]:
        sweeps, args = int(args[1]), args[2:]
    if not args:
        sys.exit(__doc__)
    out = pathlib.Path(args[0])
    out.mkdir(parents=True, exist_ok=True)
    spacings = [float(a) for a in args[1:]] or [0.1, 0.0625]
    for s in spacings:
        for src, stem in [("henry.json", "henry"), ("henry_half_inflow.json", "henry_half_inflow")]:
            mm, c = variant(src, s, sweeps)
            path = out / f"{stem}_dx{mm}mm.json"
            path.write_text(json.dumps(c, indent=2) + "\n")
            print(path)


if __name__ == "__main__":
    main()
