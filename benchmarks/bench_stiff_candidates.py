"""Candidate integrators of eq. (2) side by side, in the saddle-node bottleneck near rho_c.

The work left in a jamming-point search is the two final runs near rho_c, which linger in
the bottleneck for t ~ 1e6. This benchmark takes the state of a run just below rho_c at
``t0`` (in the bottleneck) and integrates a window of length ``L`` with each candidate, at
the package's tolerances (every component to relative accuracy rtol; atol 1e-30):

- ``dp5``: the package's Dormand-Prince 5(4) (numba; ``method="adaptive"``);
- ``rodas4``: the package's RODAS4 with the banded M-matrix LU and the Woodbury correction
  (numba; ``method="stiff"``);
- ``scipy-BDF`` and ``scipy-Radau``: ``scipy.integrate.solve_ivp`` with the analytic
  Jacobian (dense; K = 9 only: at K = 30 they take minutes);
- ``cvode-BDF``: SUNDIALS CVODE through scikit-sundae with the analytic Jacobian (dense),
  if installed.

For each: wall time, steps, right-hand-side evaluations, LU factorisations, and the largest
relative error over the components above 1e-18 (below atol/rtol nothing is integrated to
relative accuracy), and that of the mobility W = W_A + W_B (what decides the outcome),
against a Dormand-Prince reference at rtol 1e-13 (atol 1e-40). Speed as ratios in one run;
the step and evaluation counts do not depend on the machine's load.

    python benchmarks/bench_stiff_candidates.py

Prints a table and writes benchmarks/results/stiff_candidates.json.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

import _machine
import schelling as sg
from schelling.wellmixed import _stiff_kernels as sk
from schelling.wellmixed import meanfield as mf
from schelling.wellmixed._meanfield_kernels import rhs

#: (label, K, T, rho just below rho_c, t0 in the bottleneck, window L)
CASES = [
    ("K=9 T=3", 9, 3, 0.07961445, 5e4, 2e4),
    ("K=30 T=10", 30, 10, 0.1152454, 2e4, 1e4),
]
RTOLS = (1e-10, 1e-9)
ATOL = 1e-30
#: Components below atol/rtol are not integrated to relative accuracy by any candidate: the
#: errors are compared on the components above this.
FLOOR = 1e-18


class Problem:
    """Eq. (2) on the A/B-mirror orbits (plus the quadrature of x), as plain callables."""

    def __init__(self, K: int, T: int, rho: float, t0: float) -> None:
        self.model = sg.WellMixed(K, T)
        F0 = mf.well_mixed_state(self.model, rho)
        run = mf._Integrator.start(self.model, F0, True, "adaptive", 0.01, 1e-10, ATOL)
        while run.t < t0:
            run.advance(t0)
        self.system = run.system
        self.y0 = run.y.copy()
        self.args = run.system.args
        self.m = len(self.y0) - 1
        self.bl, self.bu = sk.band_width(self.m, self.args[2], self.args[3])
        self.rows = mf._rank_rows(self.model)
        self.nfev = 0
        self.njev = 0

    def f(self, t, y, out=None):
        self.nfev += 1
        out = np.empty(len(y)) if out is None else out
        rhs(y, *self.args, out)
        return out

    def jac(self, t, y):
        """The analytic Jacobian, dense (band part S(c) plus U scal_w; the quadrature row)."""
        self.njev += 1
        m, bl, bu = self.m, self.bl, self.bu
        ab = np.empty((m, bl + bu + 1))
        U = np.empty((m, 4))
        sk.build(y, 0.0, *self.args[:6], bl, ab, U)
        J = np.zeros((m + 1, m + 1))
        for i in range(m):
            lo, hi = max(0, i - bl), min(m, i + bu + 1)
            J[i, lo:hi] = -ab[i, lo - i + bl:hi - i + bl]
        J[:m, :m] += U @ self.args[0]
        J[m, :m] = self.args[6]
        return J

    def package(self, method: str, rtol: float, L: float, atol: float = ATOL):
        run = mf._Integrator(self.model, self.system, method, 0.01, rtol, atol,
                             self.y0.copy(), 0.0, 1.0)
        t0 = time.perf_counter()
        while run.t < L:
            run.advance(L)
        wall = time.perf_counter() - t0
        per_step = (7, 0) if method == "adaptive" else (sk._STAGES, 1)
        return run.y, wall, run.steps, per_step[0] * run.steps, per_step[1] * run.steps


def scipy_run(p: Problem, method: str, rtol: float, L: float):
    from scipy.integrate import solve_ivp

    p.nfev = 0
    t0 = time.perf_counter()
    sol = solve_ivp(p.f, (0.0, L), p.y0, method=method, jac=p.jac, rtol=rtol, atol=ATOL,
                    t_eval=[L])
    wall = time.perf_counter() - t0
    return sol.y[:, -1], wall, int(sol.t.size and len(sol.t)), sol.nfev, sol.nlu, sol.status


def cvode_run(p: Problem, rtol: float, L: float):
    from sksundae.cvode import CVODE

    def rhsfn(t, y, yp):
        rhs(y, *p.args, yp)

    def jacfn(t, y, yp, JJ):
        JJ[:, :] = p.jac(t, y)

    solver = CVODE(rhsfn, method="BDF", rtol=rtol, atol=ATOL, linsolver="dense",
                   jacfn=jacfn, max_num_steps=10**7)
    t0 = time.perf_counter()
    res = solver.solve(np.array([0.0, L]), p.y0.copy())
    wall = time.perf_counter() - t0
    stats = {k: getattr(res, k) for k in ("nfev", "njev", "status") if hasattr(res, k)}
    return res.y[-1], wall, stats, res


def main() -> None:
    _machine.start()
    sg.WellMixed(9, 3).mean_field(0.1, t_max=1.0, method="stiff")  # warm the numba cache
    rows = []
    for label, K, T, rho, t0, L in CASES:
        p = Problem(K, T, rho, t0)
        ref, *_ = p.package("adaptive", 1e-13, L, atol=1e-40)

        big = np.abs(ref) >= FLOOR
        scal = p.args[0]

        def err(y, ref=ref, big=big, scal=scal):
            """(largest relative error of the components above FLOOR, of W = W_A + W_B)."""
            W, W_ref = scal[2:] @ y[:-1], scal[2:] @ ref[:-1]
            return (float(np.max(np.abs(y[big] - ref[big]) / np.abs(ref[big]))),
                    float(np.max(np.abs(W - W_ref) / W_ref)))

        for rtol in RTOLS:
            out = []
            for method, name in (("adaptive", "dp5"), ("stiff", "rodas4")):
                y, wall, steps, nfev, nlu = p.package(method, rtol, L)
                out.append({"candidate": name, "wall_s": wall, "steps": steps, "nfev": nfev,
                            "nlu": nlu, "max_rel_error": err(y)[0], "W_rel_error": err(y)[1]})
            if K <= 9:
                for method in ("BDF", "Radau"):
                    y, wall, steps, nfev, nlu, status = scipy_run(p, method, rtol, L)
                    out.append({"candidate": f"scipy-{method}", "wall_s": wall, "steps": None,
                                "nfev": nfev, "nlu": nlu, "max_rel_error": err(y)[0],
                                "W_rel_error": err(y)[1], "status": status})
            try:
                y, wall, stats, _ = cvode_run(p, rtol, L)
                out.append({"candidate": "cvode-BDF", "wall_s": wall, "steps": None,
                            "nfev": stats.get("nfev"), "nlu": stats.get("njev"),
                            "max_rel_error": err(y)[0], "W_rel_error": err(y)[1]})
            except ImportError:
                print("cvode-BDF: scikit-sundae is not installed (pip install scikit-sundae)")
            for r in out:
                r.update(case=label, rtol=rtol, window=[t0, t0 + L], rho=rho)
                print(f"{label:<10} rtol {rtol:.0e} {r['candidate']:<12} {r['wall_s']:8.3f} s "
                      f"steps {r['steps'] or '-':>7} nfev {r['nfev'] or '-':>8} "
                      f"LU {r['nlu'] if r['nlu'] is not None else '-':>7} "
                      f"max rel error {r['max_rel_error']:.1e} (W {r['W_rel_error']:.1e})",
                      flush=True)
            rows += out
    load = os.getloadavg()
    print(f"load average during the run: {load[0]:.2f} (1 min), {os.cpu_count()} cores")
    out_path = Path(__file__).parent / "results" / "stiff_candidates.json"
    out_path.parent.mkdir(exist_ok=True)
    out_path.write_text(json.dumps({"machine": _machine.describe(),
                                    "cores": os.cpu_count(), "load_average": load,
                                    "schelling_version": sg.__version__, "rows": rows},
                                   indent=2))
    print(f"wrote {out_path}")


if __name__ == "__main__":
    main()
