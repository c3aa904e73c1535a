"""The fastest mode's growth rate on other graphs, measured in exact runs of Model B.

Each run starts at the base state plus a small multiple of its fastest zeta mode (eq. P3;
counts rounded), at Fig. 4's parameters (K = 1e6, rho = 0.1, kappa = 0.1, tau = 0.45). The
growth rate of <|zeta|> is measured as log(z(t1)/z(0))/t1 up to the time t1 at which the mean
field from the same start reaches 1% (before the nonlinearity bends it), for the runs and for
the mean field. Prints the rate with its standard error over the runs beside the mean field's
and the theory's fastest rate, and writes benchmarks/results/patches_fastest.json.

    nice -n 10 .venv/bin/python benchmarks/measure_patches_fastest.py
"""

from __future__ import annotations

import json
import os
import platform
from pathlib import Path

import numpy as np

import schelling as sg

GRAPHS = ["square:4x4", "hexagonal:4x4", "triangular:6x3", "moore:4x4", "petersen"]
K, RHO, TAU, KAPPA, EPSILON, RUNS = 10**6, 0.1, 0.45, 0.1, 4e-3, 8


def run(spec: str, seed: int) -> dict:
    model = sg.Patches(spec, tau=TAU, kappa=KAPPA)
    rate = model.rates(RHO).fastest_rate
    alpha, beta = model.perturbed_base_state(RHO, EPSILON)
    Ki = np.rint(model.graph.capacity * K)
    initial = (np.rint(alpha * Ki).astype(np.int64), np.rint(beta * Ki).astype(np.int64))
    z0 = EPSILON * float(np.abs(model.rates(RHO).modes_zeta[:, 0]).mean())
    guess = float(np.log(0.01 / z0) / rate)
    mf = model.mean_field(initial[0] / Ki, initial[1] / Ki, 2 * guess, dt=guess / 200)
    t1 = float(mf.t[np.argmax(mf.zeta_abs_mean >= 0.01)])
    ens = model.simulate(K, initial=initial, t_max=t1, dt=t1, replicates=RUNS, seed=seed)
    z = ens.zeta_abs_mean.values
    rates = np.log(z[:, -1] / z[:, 0]) / t1
    z_mf = model.mean_field(initial[0] / Ki, initial[1] / Ki, t1, t_eval=[0.0, t1]).zeta_abs_mean
    return {"graph": spec, "bipartite": model.graph.bipartite, "K": K, "epsilon": EPSILON,
            "runs": RUNS, "seed": seed, "t1": t1, "fitted_rate": float(rates.mean()),
            "fitted_rate_sem": float(rates.std(ddof=1) / np.sqrt(RUNS)),
            "meanfield_rate": float(np.log(z_mf[-1] / z_mf[0]) / t1),
            "fastest_rate": rate, "rates": rates.tolist()}


def main() -> None:
    rows = [run(g, 7 + k) for k, g in enumerate(GRAPHS)]
    print(f"{'graph':16s} {'runs':>17s} {'mean field':>10s} {'theory':>8s} {'bipartite':>9s}")
    for r in rows:
        print(f"{r['graph']:16s} {r['fitted_rate']:8.4f} ± {r['fitted_rate_sem']:.4f} "
              f"{r['meanfield_rate']:10.4f} {r['fastest_rate']:8.4f} {r['bipartite']!s:>9s}")
    out = {"machine": {"platform": platform.platform(), "processor": platform.processor(),
                       "cpus": os.cpu_count(), "python": platform.python_version()},
           "schelling_version": sg.__version__,
           "parameters": {"rho": RHO, "tau": TAU, "kappa": KAPPA, "K": K}, "rows": rows}
    path = Path(__file__).parent / "results" / "patches_fastest.json"
    path.write_text(json.dumps(out, indent=2) + "\n", encoding="utf-8")
    print(f"written {path}")


if __name__ == "__main__":
    main()
