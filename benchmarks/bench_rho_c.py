"""Speed of the mean-field jamming point rho_c.

Targets (2 cores): rho_c(K=9, T=3) to 1e-9 in at most 2 s (the whole call of
``jamming_point``, numba compiled already); rho_c(K=30, T=10) to 1e-9 in at most 60 s.

The guided search (default) and plain bisection (``strategy="bisection"``, the algorithm
before) run side by side in one process, on the same cases: wall time (best of ``--repeat``),
integrations, integrator steps (a measure of the work that does not depend on the load),
and the two brackets, which must overlap (both hold rho_c) with midpoints within tol.

    python benchmarks/bench_rho_c.py [--full] [--repeat 3]

Prints a table and writes benchmarks/results/rho_c.json. ``--full`` adds K = 30, T = 10
to 1e-9 (several minutes for the bisection).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import schelling as sg
from schelling import rules
from schelling.wellmixed import jamming


class StepCounter:
    """Counts the integrations and integrator steps of the runs a call makes."""

    def __init__(self) -> None:
        self.steps = 0
        self._integrate = jamming.integrate

    def __enter__(self) -> StepCounter:
        def counted(*args, **kwargs):
            tr = self._integrate(*args, **kwargs)
            self.steps += tr.steps
            return tr

        jamming.integrate = counted
        return self

    def __exit__(self, *exc) -> None:
        jamming.integrate = self._integrate


def run(model, tol: float, strategy: str, eigen: bool, repeat: int) -> dict:
    best, jp, steps = float("inf"), None, 0
    for _ in range(repeat):
        with StepCounter() as counter:
            t0 = time.perf_counter()
            jp = jamming.jamming_point(model, tol=tol, eigen=eigen, strategy=strategy,
                                       progress=False)
            best = min(best, time.perf_counter() - t0)
        steps = counter.steps
    return {"wall_s": best, "integrations": jp.integrations, "steps": steps,
            "rho_c": jp.rho_c, "bracket": list(jp.bracket),
            "eigenvalue_estimate": jp.eigenvalue_estimate}


def first_call_seconds() -> dict:
    """rho_c(9, 3) to 1e-9 in a fresh process: the first call (numba's cache loaded, the
    model's tables built) and the second."""
    code = ("import time, schelling as sg\n"
            "from schelling.wellmixed.jamming import jamming_point\n"
            "out = []\n"
            "for _ in range(2):\n"
            "    t0 = time.perf_counter()\n"
            "    jamming_point(sg.WellMixed(9, 3), tol=1e-9, progress=False)\n"
            "    out.append(time.perf_counter() - t0)\n"
            "print(out[0], out[1])\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    first, second = map(float, res.stdout.split())
    return {"first_call_s": first, "second_call_s": second}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    sg.WellMixed(9, 3).mean_field(0.1, t_max=1.0)  # warm the numba cache
    cases = [
        ("K=9 T=3 tol 1e-9 (+ eigenvalue estimate)", sg.WellMixed(9, 3), 1e-9, True, 2.0),
        ("K=9 T=3 tol 1e-9", sg.WellMixed(9, 3), 1e-9, False, None),
        ("K=12 T=4 tol 1e-8", sg.WellMixed(12, 4), 1e-8, False, None),
        ("K=9 T_A=3 T_B=4 tol 1e-8", sg.WellMixed(9, rule=rules.threshold(3, T_B=4)), 1e-8,
         False, None),
        ("K=9 T=3 phi=0.4 tol 1e-8", sg.WellMixed(9, 3, phi=0.4), 1e-8, False, None),
        ("K=9 push T=3 tol 1e-8", sg.WellMixed(9, rule=rules.from_options(T=3, push=True)),
         1e-8, False, None),
    ]
    if args.full:
        cases.append(("K=30 T=10 tol 1e-9", sg.WellMixed(30, 10), 1e-9, False, 60.0))
    rows = []
    for name, model, tol, eigen, target in cases:
        repeat = args.repeat if model.K < 30 else 1
        after = run(model, tol, "guided", eigen, repeat)
        before = run(model, tol, "bisection", eigen, repeat)
        lo = max(after["bracket"][0], before["bracket"][0])
        hi = min(after["bracket"][1], before["bracket"][1])
        rows.append({"case": name, "tol": tol, "target_s": target, "before": before,
                     "after": after, "speedup": before["wall_s"] / after["wall_s"],
                     "step_ratio": before["steps"] / after["steps"],
                     "brackets_overlap": lo < hi,
                     "rho_c_difference": abs(after["rho_c"] - before["rho_c"])})
        r = rows[-1]
        print(f"{name:<42} before {before['wall_s']:7.2f} s {before['integrations']:3d} runs "
              f"{before['steps'] / 1e6:6.2f} M steps | after {after['wall_s']:7.2f} s "
              f"{after['integrations']:3d} runs {after['steps'] / 1e6:6.2f} M steps | "
              f"x{r['speedup']:.2f} (steps x{r['step_ratio']:.2f}) "
              f"|d rho_c| {r['rho_c_difference']:.1e} overlap {r['brackets_overlap']}",
              flush=True)
    first = first_call_seconds()
    print(f"K=9 T=3 tol 1e-9 (guided, + eigenvalue estimate) in a fresh process: first call "
          f"{first['first_call_s']:.2f} s, second {first['second_call_s']:.2f} s")
    load = os.getloadavg()
    print(f"load average during the run: {load[0]:.2f} (1 min), {os.cpu_count()} cores")
    out = Path(__file__).parent / "results" / "rho_c.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps({"machine": platform.platform(), "processor": platform.processor(),
                               "cores": os.cpu_count(), "load_average": load,
                               "schelling_version": sg.__version__, "rows": rows,
                               "fresh_process": first}, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
