"""Speed of Model A under move rules, as ratios side by side in one run.

1. The right-hand side of eq. (2): the O(n) kernel of a factorising rule (the paper's threshold,
   logit moves against the tolerance) against the O(n^2) kernel of logit moves against the
   origin, for K = 9 (55 states) and K = 30 (496 states); time per evaluation, from 2000
   forward-Euler steps in the compiled loop.
2. A whole integration to equilibrium (rho = 0.1) with each rule, K = 9 and K = 30.
3. The engines with the paper's rule: its own fast path against the same rule pushed through
   the general machinery (a table rule, and the pair tables: mode 2 of both kernels), so that
   the cost of generality shows; the default must not pay for it.

    python benchmarks/bench_rules.py [--quick]

Prints a table and writes benchmarks/results/rules.json.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

import _machine
from schelling import rules
from schelling.wellmixed import WellMixed
from schelling.wellmixed import _meanfield_kernels as kern
from schelling.wellmixed.meanfield import _system, integrate, well_mixed_state
from schelling.wellmixed.stochastic import simulate


@dataclass(frozen=True)
class PairThreshold(rules.Rule):
    """threshold(T) declared as not factorising (the general O(n^2) / pair-table paths)."""

    T: int = 3
    name: ClassVar[str] = "pair_threshold"

    @property
    def factorises(self) -> bool:
        return False

    def _pair(self, c, lo, uo, ld, ud):
        return 1.0 if ud < self.T else 0.0

    def describe(self):
        return {"rule": self.name, "T": self.T}


def cpu(fn, repeats: int = 3) -> float:
    """Best CPU time of ``repeats`` calls (CPU time: the machine is shared)."""
    best = float("inf")
    for _ in range(repeats):
        c = time.process_time()
        fn()
        best = min(best, time.process_time() - c)
    return best


def rhs_time(model: WellMixed, steps: int = 2000) -> float:
    """Seconds per evaluation of the right-hand side (forward Euler, tiny dt)."""
    system = _system(model, False)
    y0 = np.append(well_mixed_state(model, 0.1), 0.0)

    def run():
        y = y0.copy()
        kern.euler_advance(y, 0.0, steps, 1e-6, *system.kernel_args)

    run()
    return cpu(run) / steps


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="smaller runs")
    args = ap.parse_args()
    _machine.start()
    rows: list[dict] = []

    def add(section, case, seconds, baseline=None, **extra):
        rows.append({"section": section, "case": case, "cpu_s": seconds,
                     "ratio": None if baseline is None else seconds / baseline, **extra})

    # 1. right-hand side
    for K, T in ((9, 3), (30, 10)):
        base = rhs_time(WellMixed(K, T))
        add("rhs", f"K={K} threshold({T}) O(n)", base, base)
        add("rhs", f"K={K} logit(0.3) tolerance O(n)",
            rhs_time(WellMixed(K, rule=rules.logit(0.3, T))), base)
        add("rhs", f"K={K} logit(0.3) origin O(n^2)",
            rhs_time(WellMixed(K, rule=rules.logit(0.3, T, compare="origin"))), base)

    # 2. whole integrations
    for K, T in ((9, 3), (30, 10)):
        models = {f"threshold({T})": WellMixed(K, T),
                  "logit(0.3) tolerance": WellMixed(K, rule=rules.logit(0.3, T)),
                  "logit(0.3) origin": WellMixed(K, rule=rules.logit(0.3, T, compare="origin"))}
        base = None
        for name, model in models.items():
            integrate(model, 0.1, t_max=1.0)  # compile, build tables
            tr = integrate(model, 0.1)
            seconds = cpu(lambda model=model: integrate(model, 0.1), repeats=1 if K == 30 else 3)
            base = base or seconds
            add("integration", f"K={K} {name} rho=0.1", seconds, base, outcome=tr.outcome,
                t_settle=tr.t_settle, steps=tr.steps)

    # 3. engines, the paper's rule
    table = rules.tabulated([1, 1, 1, 0, 0, 0, 0, 0, 0])
    variants = {"paper's rule (fast path)": WellMixed(9, 3),
                "same as tabulated rule": WellMixed(9, rule=table),
                "same through pair tables": WellMixed(9, rule=PairThreshold())}
    t_micro, t_rf = (300.0, 2000.0) if args.quick else (3000.0, 20000.0)
    for engine, kw in (("micro", dict(N=1000, rho=0.2, t_max=t_micro)),
                       ("rejection-free", dict(N=1000, rho=0.2, t_max=t_rf))):
        base = None
        for name, model in variants.items():
            simulate(model, N=20, rho=0.2, t_max=1.0, engine=engine)  # compile
            seconds = cpu(lambda model=model, engine=engine, kw=kw: simulate(
                model, seed=1, engine=engine, **kw))
            base = base or seconds
            add("engine", f"{engine}: {name}", seconds, base, **kw)

    print(f"{'section':<12} {'case':<48} {'cpu s':>11} {'ratio':>7}")
    for r in rows:
        ratio = "" if r["ratio"] is None else f"{r['ratio']:.2f}"
        print(f"{r['section']:<12} {r['case']:<48} {r['cpu_s']:>11.3e} {ratio:>7}")
    out = Path(__file__).parent / "results" / "rules.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps({"machine": _machine.describe(),
                               "rows": rows}, indent=1))
    print(f"written to {out}")


if __name__ == "__main__":
    main()
