#!/usr/bin/env python3
"""Henry's problem, speed against error: one row per run, against the reference.

    python3 scripts/henry_table.py REFERENCE_DIR OUT.csv RUN_DIR...

REFERENCE_DIR holds the reference's diagnostics.csv
(docs/validation/data/henry_reference_henry or ..._half_inflow); each RUN_DIR an eisph run
of the same variant (diagnostics.csv, eisph-run.json, run.log with its "done:" line). It
prints a markdown table and writes OUT.csv with the columns the validation page plots
(wall_time_s, bottom_isochlor_error_m, ...). Only the standard library is needed.
"""
import csv
import json
import math
import pathlib
import re
import sys

LEVELS = ["isochlor_x_m_c0.25_y0", "isochlor_x_m_c0.5_y0", "isochlor_x_m_c0.75_y0", "isochlor_x_m_c0.5_y0.5"]


def rows(path):
    with open(path) as f:
        r = csv.DictReader(f)
        return [{k: float(v) for k, v in row.items()} for row in r]


def run_row(d, ref_last):
    d = pathlib.Path(d)
    diag = rows(d / "diagnostics.csv")
    case = json.loads((d / "eisph-run.json").read_text())["case"]
    eps = case["media"][0]["porosity"]
    spacing = case["numerics"]["dx_m"] / math.sqrt(eps)
    done = re.search(r"done: (\d+) steps in ([0-9.]+) s", (d / "run.log").read_text())
    last = diag[-1]
    salt0 = diag[0]["salt_volume_m2"]
    budget = max(abs(salt0 + r["sea_salt_in_m2"] - r["sea_salt_out_m2"] - r["salt_volume_m2"]) for r in diag)
    heads = [r["sea_face_head_m"] for r in diag[1:]]
    return {
        "porous_spacing_m": spacing,
        "particles": int(diag[0]["particles"]),
        "steps": int(done.group(1)) if done else int(last["step"]),
        "wall_time_s": float(done.group(2)) if done else float("nan"),
        "time_s": last["time_s"],
        **{k: last[k] for k in LEVELS},
        "salt_volume_m2": last["salt_volume_m2"],
        "bottom_isochlor_error_m": last["isochlor_x_m_c0.5_y0"] - ref_last["isochlor_x_m_c0.5_y0"],
        "face_head_min_m": min(heads),
        "face_head_max_m": max(heads),
        "salt_budget_m2": budget,
    }


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    ref = rows(pathlib.Path(sys.argv[1]) / "diagnostics.csv")[-1]
    out = [run_row(d, ref) for d in sys.argv[3:]]
    out.sort(key=lambda r: -r["porous_spacing_m"])
    with open(sys.argv[2], "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(out[0]))
        w.writeheader()
        w.writerows(out)
    print("| porous spacing | fluid particles | steps | wall (s) | bottom 0.25 / 0.5 / 0.75 (m) | mid-depth 0.5 (m) | salt (m²) | bottom 0.5 to sea of the reference | face head (m) | salt budget (m²) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    print("| reference | | | | %.3f / %.3f / %.3f | %.3f | %.3f | | | |" % (
        ref[LEVELS[0]], ref[LEVELS[1]], ref[LEVELS[2]], ref[LEVELS[3]], ref["salt_volume_m2"]))
    for r in out:
        print("| %.3g cm | %d | %d | %.0f | %.3f / %.3f / %.3f | %.3f | %.3f | %+.1f cm | %.4f-%.4f | %.1e |" % (
            r["porous_spacing_m"] * 100, r["particles"], r["steps"], r["wall_time_s"],
            r[LEVELS[0]], r[LEVELS[1]], r[LEVELS[2]], r[LEVELS[3]], r["salt_volume_m2"],
            r["bottom_isochlor_error_m"] * 100, r["face_head_min_m"], r["face_head_max_m"], r["salt_budget_m2"]))


if __name__ == "__main__":
    main()
