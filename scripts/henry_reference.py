#!/usr/bin/env python3
"""Independent cell-centred finite-volume reference solver for Henry's
seawater-intrusion problem, MODFLOW 6 example variant (ex-gwt-henry-a/-b).

Units: SI (m, s, kg/m^3).  Relative concentration C in [0, 1].

Flow   : q = -K (grad h_f + (rho - rho_f)/rho_f e_z),  div q = W  (steady at
         every time step, density lagged one step as in the sequential
         GWF -> GWT coupling of MODFLOW 6).  Unknown: equivalent freshwater
         head h_f.  Face densities are arithmetic means of the two cells.
         (With that averaging this system is algebraically identical to the
         MODFLOW 6 BUY default "hydraulic head" formulation: every face flux
         reduces to  cond * [(p_m - p_n)/(rho_f g) + rho_face/rho_f (z_m - z_n)].)
Transport: porosity dC/dt + div(q C) - div(porosity D grad C) = 0, backward
         Euler, first-order upstream advection (MODFLOW 6 example's scheme:
         ADV SCHEME UPSTREAM) or optional TVD (van Leer, deferred correction).
Boundaries:
  x = 0 : fresh inflow q_in (m/s) injected into the first column cells
          (MODFLOW 6 WEL, one well per cell, C = 0).  No diffusion across x=0.
  x = 2 : hydrostatic sea, sea level at z = 1:
          h_f,sea(z) = 1 + (rho_s/rho_f - 1)(1 - z), applied at the face x = 2
          through a half-cell conductance K dz/(dx/2) from the last-column cell
          centre (= MODFLOW 6 GHB in the last column, stage 1.0,
          cond = K dz dy/(0.5 dx), aux concentration 35 -> density 1024.5).
          Inflow from the sea carries C = 1, outflow carries the cell C.
          No diffusive flux across the sea face (as GHB + SSM).
  top/bottom: no flow, no diffusion.
Initial condition: C = 1 everywhere.  Run 0.5 d = 43200 s.

Run (from the repository root; numpy and scipy; about 5 minutes on one core):

    python3 scripts/henry_reference.py

Writes docs/validation/data/henry_reference.csv; with the argument `series`, the runs
every 1 800 s as docs/validation/data/henry_reference_<case>/diagnostics.csv instead. On the 80 x 40 grid it puts the
bottom 0.5 isochlor at x = 1.1956 m, where MODFLOW 6's example reports 1.196 m.
"""
import os
for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import csv
import sys
import time

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

# ---------------------------------------------------------------- parameters
L, H = 2.0, 1.0
K = 0.01                 # m/s  (864 m/d)
POR = 0.35
RHO_F, RHO_S = 1000.0, 1024.5
DRHO = RHO_S - RHO_F     # rho = RHO_F + DRHO * C
DIFF = 6.6e-6            # m^2/s pore diffusion (diffc = 0.57024 m^2/d)
Q_STD = 6.6e-5           # m/s, 5.7024 m^3/d per m width over 1 m height
Q_HALF = 2.851 / 86400.0  # m/s (= 3.2998e-5; example uses 2.851 m^3/d)
T_END = 43200.0          # 0.5 d
T_MID = 21600.0          # 0.25 d
OUTDIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs", "validation", "data")


class Henry:
    def __init__(self, nx=80, nz=40, q_in=Q_STD, adv="upstream"):
        self.nx, self.nz = nx, nz
        self.dx, self.dz = L / nx, H / nz
        self.q_in = q_in
        self.adv = adv
        self.N = nx * nz
        self.xc = (np.arange(nx) + 0.5) * self.dx
        self.zc = (np.arange(nz) + 0.5) * self.dz        # row 0 = bottom
        idx = np.arange(self.N).reshape(nz, nx)           # idx[i, j]
        self.idx = idx
        # horizontal internal faces: (i, j) -> (i, j+1)
        self.hL = idx[:, :-1].ravel()
        self.hR = idx[:, 1:].ravel()
        # vertical internal faces: (i, j) -> (i+1, j)  (upward)
        self.vB = idx[:-1, :].ravel()
        self.vT = idx[1:, :].ravel()
        self.Tx = K * self.dz / self.dx                   # per unit width
        self.Tz = K * self.dx / self.dz
        self.Tb = K * self.dz / (0.5 * self.dx)           # GHB conductance
        self.sea = idx[:, -1].copy()                      # last column
        self.inl = idx[:, 0].copy()                       # first column
        self.hsea = 1.0 + (RHO_S / RHO_F - 1.0) * (1.0 - self.zc)
        self.W = q_in * self.dz                           # m^2/s per well
        self.vol = self.dx * self.dz
        # diffusion conductances (porosity * D * area / distance)
        self.Dx = POR * DIFF * self.dz / self.dx
        self.Dz = POR * DIFF * self.dx / self.dz
        self._static_diffusion()

    # ------------------------------------------------------------- flow
    def solve_flow(self, C):
        N = self.N
        rho_r = 1.0 + DRHO * C / RHO_F                    # rho / rho_f
        rows, cols, vals = [], [], []

        def add(r, c, v):
            rows.append(r); cols.append(c); vals.append(v)

        b = np.zeros(N)
        # horizontal: outflow from L = Tx (hL - hR)
        Tx = np.full(self.hL.size, self.Tx)
        add(self.hL, self.hL, Tx); add(self.hL, self.hR, -Tx)
        add(self.hR, self.hR, Tx); add(self.hR, self.hL, -Tx)
        # vertical: upward flow B->T = Tz[(hB - hT) - (rho_face/rho_f - 1) dz]
        Tz = np.full(self.vB.size, self.Tz)
        g = self.Tz * (0.5 * (rho_r[self.vB] + rho_r[self.vT]) - 1.0) * self.dz
        add(self.vB, self.vB, Tz); add(self.vB, self.vT, -Tz)
        add(self.vT, self.vT, Tz); add(self.vT, self.vB, -Tz)
        np.add.at(b, self.vB, g)     # outflow_B = Tz(hB-hT) - g  = ... ->  +g on rhs
        np.add.at(b, self.vT, -g)
        # sea (GHB): outflow = Tb (h - hsea)
        add(self.sea, self.sea, np.full(self.nz, self.Tb))
        b[self.sea] += self.Tb * self.hsea
        # wells
        b[self.inl] += self.W
        A = sp.csr_matrix((np.concatenate(vals),
                           (np.concatenate(rows), np.concatenate(cols))),
                          shape=(N, N))
        h = spsolve(A, b)
        Qx = self.Tx * (h[self.hL] - h[self.hR])
        Qz = self.Tz * (h[self.vB] - h[self.vT]) - g
        Qsea_in = self.Tb * (self.hsea - h[self.sea])   # >0: sea water enters
        return h, Qx, Qz, Qsea_in

    # -------------------------------------------------------- transport
    def _static_diffusion(self):
        N = self.N
        r = np.concatenate([self.hL, self.hR, self.hL, self.hR,
                            self.vB, self.vT, self.vB, self.vT])
        c = np.concatenate([self.hL, self.hR, self.hR, self.hL,
                            self.vB, self.vT, self.vT, self.vB])
        nh, nv = self.hL.size, self.vB.size
        v = np.concatenate([np.full(2 * nh, self.Dx), np.full(2 * nh, -self.Dx),
                            np.full(2 * nv, self.Dz), np.full(2 * nv, -self.Dz)])
        self.Adiff = sp.csr_matrix((v, (r, c)), shape=(N, N))

    def _adv_matrix(self, Qx, Qz, Qsea_in):
        """Upstream advection operator (outflow terms) + sea boundary."""
        N = self.N
        rows, cols, vals = [], [], []
        b = np.zeros(N)
        for a, bb, Q in ((self.hL, self.hR, Qx), (self.vB, self.vT, Qz)):
            pos = Q > 0
            up = np.where(pos, a, bb)
            dn = np.where(pos, bb, a)
            aq = np.abs(Q)
            rows += [up, dn]; cols += [up, up]; vals += [aq, -aq]
        # sea face
        inflow = Qsea_in > 0
        b[self.sea[inflow]] += Qsea_in[inflow] * 1.0
        rows.append(self.sea[~inflow]); cols.append(self.sea[~inflow])
        vals.append(-Qsea_in[~inflow])
        A = sp.csr_matrix((np.concatenate(vals),
                           (np.concatenate(rows), np.concatenate(cols))),
                          shape=(N, N))
        return A, b

    def _tvd_correction(self, C, Qx, Qz):
        """Explicit (deferred) high-order flux correction, van Leer limiter.
        Face value = C_up + 0.5 psi(r) (C_dn - C_up), r = (C_up - C_upup)/(C_dn - C_up)."""
        N = self.N
        Cg = C.reshape(self.nz, self.nx)
        corr = np.zeros(N)
        # horizontal faces
        nx, nz = self.nx, self.nz
        for axis, Q, a, bb in ((1, Qx, self.hL, self.hR), (0, Qz, self.vB, self.vT)):
            if axis == 1:
                Qg = Q.reshape(nz, nx - 1)
                Cm = Cg
            else:
                Qg = Q.reshape(nz - 1, nx).T
                Cm = Cg.T
            n = Cm.shape[1]
            # faces k between cells k and k+1 along the axis
            Cl, Cr = Cm[:, :-1], Cm[:, 1:]
            # far-upstream values (zero gradient beyond the domain)
            Cll = np.concatenate([Cm[:, :1], Cm[:, :-2]], axis=1)
            Crr = np.concatenate([Cm[:, 2:], Cm[:, -1:]], axis=1)
            pos = Qg > 0
            cu = np.where(pos, Cl, Cr)
            cd = np.where(pos, Cr, Cl)
            cuu = np.where(pos, Cll, Crr)
            den = cd - cu
            num = cu - cuu
            with np.errstate(divide="ignore", invalid="ignore"):
                rr = np.where(np.abs(den) > 1e-30, num / den, 0.0)
            psi = (rr + np.abs(rr)) / (1.0 + np.abs(rr))
            fcorr = Qg * 0.5 * psi * den          # signed extra flux along +axis
            if axis == 1:
                fl = fcorr.ravel()
            else:
                fl = fcorr.T.ravel()
            np.add.at(corr, a, -fl)
            np.add.at(corr, bb, fl)
        return corr                                # net gain per cell

    def run(self, dt=86.4, t_end=T_END, t_out=(T_MID, T_END), verbose=False,
            tvd_iters=3):
        C = np.ones(self.N)
        nsteps = int(round(t_end / dt))
        out_steps = {int(round(t / dt)): t for t in t_out}
        res = {}
        Sdiag = POR * self.vol / dt
        t0 = time.time()
        last_change = None
        for n in range(1, nsteps + 1):
            h, Qx, Qz, Qs = self.solve_flow(C)          # density from C^n
            Aadv, badv = self._adv_matrix(Qx, Qz, Qs)
            A = (Aadv + self.Adiff + sp.identity(self.N, format="csr") * Sdiag).tocsc()
            rhs = badv + Sdiag * C
            if self.adv == "tvd":
                Cn = C.copy()
                for _ in range(tvd_iters):
                    Cn = spsolve(A, rhs + self._tvd_correction(Cn, Qx, Qz))
                Cnew = Cn
            else:
                Cnew = spsolve(A, rhs)
            last_change = np.max(np.abs(Cnew - C))
            C = Cnew
            if n in out_steps:
                res[out_steps[n]] = dict(C=C.copy(), h=h.copy(), Qs=Qs.copy(),
                                         maxdc=last_change)
        if verbose:
            print(f"   run {self.nx}x{self.nz} dt={dt} adv={self.adv}: "
                  f"{time.time() - t0:.1f} s, last max|dC|/step={last_change:.2e}",
                  file=sys.stderr)
        return res

    # ------------------------------------------------------- post-processing
    def grid(self, C):
        return C.reshape(self.nz, self.nx)

    @staticmethod
    def crossing(x, c, level):
        """x where profile c(x) first reaches `level`, scanning from the sea
        (right) landward: the most landward point of the continuous salty
        region connected to the sea.  Linear interpolation between centres."""
        n = len(c)
        j = n - 1
        if c[j] < level:
            return np.nan
        while j > 0 and c[j - 1] >= level:
            j -= 1
        if j == 0:
            return x[0]
        # crossing between j-1 (below level) and j (>= level)
        c0, c1 = c[j - 1], c[j]
        return x[j - 1] + (level - c0) / (c1 - c0) * (x[j] - x[j - 1])

    def metrics(self, C):
        G = self.grid(C)
        x = self.xc
        bot = G[0]
        # floor value: quadratic with zero normal gradient at z=0 fitted to
        # the two bottom centres: C(0) = C0 - (C1 - C0)/8
        floor_q = G[0] - (G[1] - G[0]) / 8.0
        # plain linear extrapolation: C(0) = 1.5 C0 - 0.5 C1
        floor_l = 1.5 * G[0] - 0.5 * G[1]
        kmid = self.nz // 2
        mid = 0.5 * (G[kmid - 1] + G[kmid])   # z = 0.5 lies on a face
        m = {}
        for lev in (0.25, 0.5, 0.75):
            m[f"bot_x{lev}"] = self.crossing(x, bot, lev)
            m[f"floorq_x{lev}"] = self.crossing(x, floor_q, lev)
            m[f"floorl_x{lev}"] = self.crossing(x, floor_l, lev)
        m["mid_x0.5"] = self.crossing(x, mid, 0.5)
        m["salt_m2"] = POR * C.sum() * self.vol
        m["monotone_bottom"] = bool(np.all(np.diff(bot) >= -1e-12))
        return m


def main():
    rows = []
    t_all = time.time()
    cases = [
        # label, nx, nz, q_in, adv, dt[, t_end]
        ("standard", 80, 40, Q_STD, "upstream", 86.4),
        ("standard_to_1d", 80, 40, Q_STD, "upstream", 86.4, 86400.0),
        ("standard_dt/2", 80, 40, Q_STD, "upstream", 43.2),
        ("standard_dt/4", 80, 40, Q_STD, "upstream", 21.6),
        ("standard_tvd", 80, 40, Q_STD, "tvd", 86.4),
        ("half_inflow", 80, 40, Q_HALF, "upstream", 86.4),
        ("half_inflow_dt/2", 80, 40, Q_HALF, "upstream", 43.2),
        ("half_inflow_to_2d", 80, 40, Q_HALF, "upstream", 86.4, 172800.0),
        ("standard_160x80", 160, 80, Q_STD, "upstream", 86.4),
        ("standard_160x80_dt/2", 160, 80, Q_STD, "upstream", 43.2),
        ("half_inflow_160x80", 160, 80, Q_HALF, "upstream", 86.4),
    ]
    only = set(sys.argv[1:])
    for label, nx, nz, q, adv, dt, *rest in cases:
        if only and label not in only:
            continue
        model = Henry(nx, nz, q, adv)
        if rest:   # steadiness check: continue past 0.5 d
            touts = sorted({T_END, 86400.0, rest[0]})
            res = model.run(dt=dt, t_end=rest[0], t_out=touts,
                            verbose=True)
        else:
            res = model.run(dt=dt, verbose=True)
        for t, r in sorted(res.items()):
            m = model.metrics(r["C"])
            row = dict(case=label, grid=f"{nx}x{nz}", adv=adv, dt_s=dt,
                       q_in=q, t_d=t / 86400.0, maxdC_last_step=r["maxdc"],
                       sea_inflow_m2s=float(r["Qs"][r["Qs"] > 0].sum()))
            row.update(m)
            rows.append(row)

    # ---------------------------------------------------------- print table
    hdr = ("case", "grid", "t_d", "bottom row: x(C=.25)  x(.50)  x(.75)",
           "floor(z=0): x(.25)  x(.50)  x(.75)", "mid z=.5 x(.50)", "salt m2")
    print(f"{'case':22s} {'grid':7s} {'t[d]':5s} | {'bottom row z=dz/2':^26s} |"
          f" {'floor z=0 (dC/dz=0 fit)':^26s} | {'floor z=0 (linear)':^26s} |"
          f" {'z=0.5':>6s} | {'salt':>7s}")
    print(f"{'':22s} {'':7s} {'':5s} | {'x.25':>8s}{'x.50':>9s}{'x.75':>9s} |"
          f" {'x.25':>8s}{'x.50':>9s}{'x.75':>9s} | {'x.25':>8s}{'x.50':>9s}{'x.75':>9s} |"
          f" {'x.50':>6s} | {'m^2':>7s}")
    for r in rows:
        print(f"{r['case']:22s} {r['grid']:7s} {r['t_d']:5.2f} | "
              f"{r['bot_x0.25']:8.4f} {r['bot_x0.5']:8.4f} {r['bot_x0.75']:8.4f} | "
              f"{r['floorq_x0.25']:8.4f} {r['floorq_x0.5']:8.4f} {r['floorq_x0.75']:8.4f} | "
              f"{r['floorl_x0.25']:8.4f} {r['floorl_x0.5']:8.4f} {r['floorl_x0.75']:8.4f} | "
              f"{r['mid_x0.5']:6.4f} | {r['salt_m2']:7.5f}")
    ref = [r for r in rows if r["case"] == "standard" and abs(r["t_d"] - 0.5) < 1e-9]
    if ref:
        d = ref[0]["bot_x0.5"] - 1.196
        print(f"\nstandard 80x40, 0.5 d: bottom-row 0.5 isochlor at x = "
              f"{ref[0]['bot_x0.5']:.4f} m ({L - ref[0]['bot_x0.5']:.4f} m from the sea); "
              f"MODFLOW 6 reference 1.196 m -> difference {d * 100:+.2f} cm")
    print(f"total wall time {time.time() - t_all:.1f} s")

    path = os.path.join(OUTDIR, "henry_reference.csv")
    if rows:
        keys = list(rows[0].keys())
        with open(path, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=keys)
            w.writeheader()
            for r in rows:
                w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v)
                            for k, v in r.items()})
        print(f"wrote {path}")


def series():
    """The standard and half-inflow runs on 80 x 40, every 1 800 s, as diagnostics.csv
    files with eisph's column names (the isochlors on the floor, extrapolated with zero
    slope), so that `eisph plot` draws them beside a run."""
    for q, name in ((Q_STD, "henry"), (Q_HALF, "henry_half_inflow")):
        model = Henry(80, 40, q, "upstream")
        res = model.run(dt=86.4, t_end=T_END, t_out=[1800.0 * k for k in range(1, 25)])
        d = os.path.join(OUTDIR, f"henry_reference_{name}")
        os.makedirs(d, exist_ok=True)
        with open(os.path.join(d, "diagnostics.csv"), "w") as f:
            f.write("time_s,isochlor_x_m_c0.25_y0,isochlor_x_m_c0.5_y0,"
                    "isochlor_x_m_c0.75_y0,isochlor_x_m_c0.5_y0.5,salt_volume_m2\n")
            for t in sorted(res):
                m = model.metrics(res[t]["C"])
                f.write("%g,%.5f,%.5f,%.5f,%.5f,%.5f\n" % (
                    t, m["floorq_x0.25"], m["floorq_x0.5"], m["floorq_x0.75"],
                    m["mid_x0.5"], m["salt_m2"]))


if __name__ == "__main__":
    if sys.argv[1:] == ["series"]:
        series()
    else:
        main()
