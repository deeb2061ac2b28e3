"""Recovers the sand's conductivity K of the recharge mound from its water table, without
PEST++: the same template and forward run that a PEST++ control file would name
(forward_run.py), and a golden-section search on log10 K for the least squared misfit.

The "measured" water table is the run at the case's own K (4.5e-3 m/s); the search
starts from the bracket [1e-3, 2e-2] m/s and should end within 1 % of it.

    python examples/pestpp/calibrate_k.py --out out/calibrate_k

Each run takes about 19 s on one core (CPU path, 936 particles, 200 s of flow).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import forward_run as fr

K_TRUE = 4.5e-3


def misfit(k: float, measured: dict, out: Path, log: list) -> float:
    """The sum of squared differences (m^2) of the water table at K = k from the measured."""
    obs = fr.observations(fr.template_case(k), out / f"k_{k:.6e}")
    phi = sum((obs[n] - measured[n]) ** 2 for n in measured)
    log.append((k, phi))
    print(f"K = {k:.5e} m/s: phi = {phi:.4e} m^2")
    return phi


def golden(f, lo: float, hi: float, tol: float) -> float:
    """The minimum of a unimodal f on [lo, hi] to within tol."""
    g = (math.sqrt(5.0) - 1.0) / 2.0
    a, b = lo, hi
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(c), f(d)
    while b - a > tol:
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(d)
    return 0.5 * (a + b)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    out = Path(a.out)
    measured = fr.observations(fr.template_case(K_TRUE), out / "measured")
    log: list = []
    lk = golden(lambda x: misfit(10.0 ** x, measured, out, log),
                math.log10(1e-3), math.log10(2e-2), 0.002)
    k = 10.0 ** lk
    print(f"recovered K = {k:.4e} m/s against {K_TRUE:.4e} ({100 * (k / K_TRUE - 1):+.2f} %) "
          f"in {len(log)} runs")
    with open(out / "calibration.csv", "w") as f:
        f.write("k_m_s,phi_m2\n")
        for kk, phi in log:
            f.write(f"{kk:.6e},{phi:.6e}\n")


if __name__ == "__main__":
    main()
