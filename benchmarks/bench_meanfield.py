"""Speed of Model A's mean field.

Targets, one core: rho_c (K=9, T=3) to 1e-9 in under 10 s; x_inf at 100 values of rho
in under 10 s; rho_c for K = 30 in under a minute.

    python benchmarks/bench_meanfield.py [--full]

Prints a table and writes benchmarks/results/meanfield.json. ``--full`` adds rho_c for
K = 30 to 1e-9 (several minutes).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import _machine
import schelling as sg
from schelling.wellmixed.jamming import jamming_point, x_inf_curve


def timed(fn):
    t0 = time.perf_counter()
    c0 = time.process_time()
    out = fn()
    return out, time.perf_counter() - t0, time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--full", action="store_true")
    args = ap.parse_args()
    _machine.start()
    # warm the numba cache
    sg.WellMixed(9, 3).mean_field(0.1, t_max=1.0)
    rows = []

    def add(name, target, fn, value):
        out, wall, cpu = timed(fn)
        rows.append({"case": name, "target_s": target, "wall_s": wall, "cpu_s": cpu,
                     "value": value(out)})

    m9 = sg.WellMixed(9, 3)
    add("rho_c K=9 T=3 tol 1e-9 (+ eigenvalue estimate)", 10,
        lambda: jamming_point(m9, tol=1e-9, progress=False), lambda jp: jp.rho_c)
    add("rho_c K=9 T=3 tol 1e-9 (bisection only)", 10,
        lambda: jamming_point(m9, tol=1e-9, eigen=False, progress=False), lambda jp: jp.rho_c)
    add("x_inf at 100 rho in [0.01, 0.3], K=9 T=3", 10,
        lambda: x_inf_curve(m9, np.linspace(0.01, 0.3, 100), progress=False),
        lambda ds: float(ds["x_inf"].sel(rho=0.05, method="nearest")))
    m30 = sg.WellMixed(30, 10)
    add("rho_c K=30 T=10 tol 1e-6", 60,
        lambda: jamming_point(m30, tol=1e-6, eigen=False, progress=False), lambda jp: jp.rho_c)
    if args.full:
        add("rho_c K=30 T=10 tol 1e-9", 60,
            lambda: jamming_point(m30, tol=1e-9, eigen=False, progress=False),
            lambda jp: jp.rho_c)
    print(f"{'case':<50} {'target s':>9} {'wall s':>8} {'cpu s':>8}  value")
    for r in rows:
        print(f"{r['case']:<50} {r['target_s']:>9} {r['wall_s']:>8.2f} {r['cpu_s']:>8.2f}  "
              f"{r['value']:.10g}")
    out = Path(__file__).parent / "results" / "meanfield.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps({"machine": _machine.describe(),
                               "schelling_version": sg.__version__, "rows": rows}, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
