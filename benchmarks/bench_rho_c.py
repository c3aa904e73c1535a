"""Speed of the mean-field jamming point rho_c.

Targets (2 cores): rho_c(K=9, T=3) to 1e-9 in at most 2 s (the whole call of
``jamming_point``, numba compiled already); rho_c(K=30, T=10) to 1e-9 in at most 60 s.

Columns side by side in one process, on the same cases: the guided search with
Dormand-Prince (``method="adaptive"``, "before"), with CVODE's BDF (``method="stiff"``,
"after"), with the Rosenbrock method RODAS4 (``method="rodas4"``; on K = 9, T = 3 only: it
takes minutes per case; ``--no-rodas4`` skips it), and plain bisection with Dormand-Prince
(``strategy="bisection"``, the algorithm before the guided search; ``--no-bisection`` skips
it). For each: wall time (best of ``--repeat``), integrations, integrator steps,
right-hand-side evaluations and LU factorisations (measures of the work that do not depend
on the load), and the brackets, which must overlap (all hold rho_c).

    python benchmarks/bench_rho_c.py [--full] [--repeat 3] [--no-bisection] [--no-rodas4]

Prints a table and writes benchmarks/results/rho_c.json. ``--full`` adds K = 30, T = 10
to 1e-9 (several minutes per column).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import _machine
import schelling as sg
from schelling import rules
from schelling.wellmixed import jamming
from schelling.wellmixed._stiff_cvode import CvodeRun

#: Right-hand-side evaluations and LU factorisations per step of each integrator
#: (Dormand-Prince: 6 new stages and the first-same-as-last one; RODAS4: 6 stages, 1 LU).
#: (CVODE's BDF: its counts are read from the run, not from a fixed ratio.)
WORK_PER_STEP = {"adaptive": (7, 0), "rodas4": (6, 1), "euler": (1, 0)}


class StepCounter:
    """Counts the integrator steps, right-hand-side evaluations and LU factorisations of the
    runs a call makes."""

    def __init__(self) -> None:
        self.steps = 0
        self.nfev = 0
        self.nlu = 0
        self._integrate = jamming.integrate
        self._cvode_init = CvodeRun.__init__
        self._cvode_runs: list[CvodeRun] = []

    def __enter__(self) -> StepCounter:
        def counted(*args, **kwargs):
            tr = self._integrate(*args, **kwargs)
            self.steps += tr.steps
            if tr.method != "stiff":
                f, lu = WORK_PER_STEP[tr.method]
                self.nfev += f * tr.steps
                self.nlu += lu * tr.steps
            return tr

        def registered(run, *args, **kwargs):
            self._cvode_init(run, *args, **kwargs)
            self._cvode_runs.append(run)

        CvodeRun.__init__ = registered

        jamming.integrate = counted
        return self

    def __exit__(self, *exc) -> None:
        jamming.integrate = self._integrate
        CvodeRun.__init__ = self._cvode_init
        # CVODE's work as counted by the run: evaluations of eq. (2) and of its Jacobian (each
        # Jacobian is followed by an LU; CVODE also refactors when its step changes)
        self.nfev += sum(r.nfev for r in self._cvode_runs)
        self.nlu += sum(r.njev for r in self._cvode_runs)


def run(model, tol: float, strategy: str, eigen: bool, repeat: int, method: str) -> dict:
    best, jp, steps = float("inf"), None, (0, 0, 0)
    for _ in range(repeat):
        with StepCounter() as counter:
            t0 = time.perf_counter()
            jp = jamming.jamming_point(model, tol=tol, eigen=eigen, strategy=strategy,
                                       method=method, progress=False)
            best = min(best, time.perf_counter() - t0)
        steps = (counter.steps, counter.nfev, counter.nlu)
    return {"method": jp.method, "strategy": strategy, "wall_s": best,
            "integrations": jp.integrations, "steps": steps[0], "nfev": steps[1],
            "nlu": steps[2], "rho_c": jp.rho_c, "bracket": list(jp.bracket),
            "eigenvalue_estimate": jp.eigenvalue_estimate}


def first_call_seconds(method: str) -> dict:
    """rho_c(9, 3) to 1e-9 in a fresh process: the first call (numba's cache loaded, the
    model's tables built) and the second."""
    code = ("import time, schelling as sg\n"
            "from schelling.wellmixed.jamming import jamming_point\n"
            "out = []\n"
            "for _ in range(2):\n"
            "    t0 = time.perf_counter()\n"
            f"    jamming_point(sg.WellMixed(9, 3), tol=1e-9, progress=False, method={method!r})\n"
            "    out.append(time.perf_counter() - t0)\n"
            "print(out[0], out[1])\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    first, second = map(float, res.stdout.split())
    return {"method": method, "first_call_s": first, "second_call_s": second}


def _line(name: str, col: str, r: dict) -> str:
    return (f"{name:<42} {col:<18} {r['wall_s']:8.2f} s {r['integrations']:3d} runs "
            f"{r['steps'] / 1e6:7.3f} M steps {r['nfev'] / 1e6:7.3f} M f-evals "
            f"{r['nlu'] / 1e3:7.1f} k LU/J  bracket [{r['bracket'][0]:.12f}, "
            f"{r['bracket'][1]:.12f}]")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-bisection", action="store_true")
    ap.add_argument("--no-rodas4", action="store_true")
    args = ap.parse_args()
    _machine.start()
    for method in ("adaptive", "stiff", "rodas4"):  # warm the numba cache
        sg.WellMixed(9, 3).mean_field(0.1, t_max=1.0, method=method)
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
    if args.full:  # second: the longest, and a target
        cases.insert(1, ("K=30 T=10 tol 1e-9", sg.WellMixed(30, 10), 1e-9, False, 60.0))
    columns = [("before", "adaptive", "guided"), ("after", "stiff", "guided")]
    if not args.no_rodas4:
        columns.append(("rodas4", "rodas4", "guided"))
    if not args.no_bisection:
        columns.append(("bisection", "adaptive", "bisection"))
    rows = []
    for name, model, tol, eigen, target in cases:
        repeat = args.repeat if model.K < 30 else 1
        row = {"case": name, "tol": tol, "target_s": target}
        for key, method, strategy in columns:
            if method == "rodas4" and not name.startswith("K=9 T=3 tol"):
                continue  # minutes per case: measured on K = 9, T = 3 only
            row[key] = run(model, tol, strategy, eigen, repeat, method)
            print(_line(name, f"{method}/{strategy}", row[key]), flush=True)
        brackets = [row[key]["bracket"] for key, *_ in columns if key in row]
        lo, hi = max(b[0] for b in brackets), min(b[1] for b in brackets)
        row.update(speedup=row["before"]["wall_s"] / row["after"]["wall_s"],
                   step_ratio=row["before"]["steps"] / row["after"]["steps"],
                   brackets_overlap=lo < hi,
                   rho_c_difference=abs(row["after"]["rho_c"] - row["before"]["rho_c"]))
        rows.append(row)
        _write(rows, None)  # after every row: a long run interrupted keeps what it measured
        print(f"{'':<42} stiff / adaptive: x{row['speedup']:.2f} in wall time, steps "
              f"x{row['step_ratio']:.2f}; |d rho_c| {row['rho_c_difference']:.1e}, brackets "
              f"overlap: {row['brackets_overlap']}", flush=True)
    fresh = [first_call_seconds(m) for m in ("adaptive", "stiff")]
    for f in fresh:
        print(f"K=9 T=3 tol 1e-9 ({f['method']}, guided, + eigenvalue estimate) in a fresh "
              f"process: first call {f['first_call_s']:.2f} s, second {f['second_call_s']:.2f} s")
    print(f"load average during the run: {os.getloadavg()[0]:.2f} (1 min), {os.cpu_count()} "
          f"cores")
    print(f"wrote {_write(rows, fresh)}")


def _write(rows: list[dict], fresh: list[dict] | None) -> Path:
    out = Path(__file__).parent / "results" / "rho_c.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps({"machine": _machine.describe(),
                               "cores": os.cpu_count(), "load_average": os.getloadavg(),
                               "schelling_version": sg.__version__, "rows": rows,
                               "fresh_process": fresh}, indent=2))
    return out


if __name__ == "__main__":
    main()
