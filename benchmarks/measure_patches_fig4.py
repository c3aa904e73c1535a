"""Fig. 4 of the paper on other graphs: the fitted growth rate of <|zeta|> in exact runs of
Model B against the linear theory (eq. P3) from each run's own start, and the fastest mode.

Fig. 4's parameters (K = 1e6, rho = 0.1, kappa = 0.1, tau = 0.45) on small tori and on
Chicago's map, from random cities; the rates are fitted over the same window (5 times the start
to 2% of saturation) to the runs, to the linear theory and to the mean field from each run's own
start. Prints a table and writes benchmarks/results/patches_fig4.json (with the machine
described).

    nice -n 10 .venv/bin/python benchmarks/measure_patches_fig4.py
"""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

import schelling as sg

#: (graph, replicates): the map has 77 patches, so fewer runs of it
GRAPHS = [("ring:10", 12), ("square:4x4", 12), ("hexagonal:4x4", 12), ("triangular:6x3", 12),
          ("moore:4x4", 12), ("chicago", 4)]


def run(spec: str, K: int, replicates: int, t_max: float, seed: int) -> dict:
    model = sg.Patches(spec, tau=0.45, kappa=0.1)
    start = time.perf_counter()
    ens = model.simulate(K=K, rho=0.1, t_max=t_max, replicates=replicates, seed=seed)
    seconds = time.perf_counter() - start
    cmp = model.compare(ens)
    fs, fl = cmp["fit_sim"].values, cmp["fit_linear"].values
    fm = cmp["fit_meanfield"].values
    ok = np.isfinite(fs) & np.isfinite(fl) & np.isfinite(fm)
    n = int(ok.sum())

    def sem(x: np.ndarray) -> float:
        return float(x.std(ddof=1) / np.sqrt(x.size)) if x.size > 1 else float("nan")

    d = fs[ok] - fl[ok]
    return {"graph": spec, "K": K, "replicates": replicates, "fitted": n, "seed": seed,
            "t_max": t_max, "growth_rate": float(fs[ok].mean()), "growth_rate_sem": sem(fs[ok]),
            "linear_fit": float(fl[ok].mean()), "linear_fit_sem": sem(fl[ok]),
            "paired_difference": float(d.mean()), "paired_difference_sem": sem(d),
            "meanfield_fit": float(fm[ok].mean()), "meanfield_fit_sem": sem(fm[ok]),
            "fastest_rate": float(cmp.attrs["fastest_rate"]),
            "bipartite": model.graph.bipartite,
            "events": int(ens.data["events"].values[:, -1].sum()), "seconds": seconds}


def main() -> None:
    K = int(float(sys.argv[1])) if len(sys.argv) > 1 else 10**6
    # one seed per graph: the same seed would draw the same random cities on graphs of equal
    # size (square and hexagonal 4x4), and their errors would not be independent
    rows = [run(g, K, reps, 7.0, 2026 + k) for k, (g, reps) in enumerate(GRAPHS)]
    print(f"{'graph':16s} {'runs':>16s} {'linear theory':>16s} {'runs - linear':>16s} "
          f"{'mean field':>16s} {'fastest':>8s} {'bipartite':>9s} {'s':>6s}")
    for r in rows:
        print(f"{r['graph']:16s} {r['growth_rate']:8.4f} ± {r['growth_rate_sem']:.4f} "
              f"{r['linear_fit']:8.4f} ± {r['linear_fit_sem']:.4f} "
              f"{r['paired_difference']:+8.4f} ± {r['paired_difference_sem']:.4f} "
              f"{r['meanfield_fit']:8.4f} ± {r['meanfield_fit_sem']:.4f} "
              f"{r['fastest_rate']:8.4f} {r['bipartite']!s:>9s} {r['seconds']:6.1f}")
    out = {"machine": {"platform": platform.platform(), "processor": platform.processor(),
                       "cpus": os.cpu_count(), "python": platform.python_version(),
                       "note": "a busy machine (other jobs running); times are indicative only"},
           "schelling_version": sg.__version__,
           "parameters": {"rho": 0.1, "tau": 0.45, "kappa": 0.1, "K": K}, "rows": rows}
    path = Path(__file__).parent / "results" / "patches_fig4.json"
    path.write_text(json.dumps(out, indent=2) + "\n", encoding="utf-8")
    print(f"written {path}")


if __name__ == "__main__":
    main()
