"""The classic Schelling rule: schelling.lattice against Mesa, side by side.

The ABMFrameworksComparison Schelling protocol (its Mesa benchmark): small = 40 x 40 grid, 1000
agents, radius 1, an agent wants at least 3 like neighbours; large = 100 x 100, 8000 agents,
radius 2, 8 wanted. Finite space (no wrap-around), Moore neighbourhood, one agent per cell, two
types in equal numbers placed at random; in each step every agent is activated once in random
order and an unhappy one moves to a random empty cell. Timed: construction plus 20 steps; the
median over several runs. Ours by the lean path for many short runs
(``Lattice(...).run().start(rho, seed).advance(20)``) and, for comparison, by
``Lattice.simulate``.

Mesa's side is the ABMFrameworksComparison Mesa model (``CellAgent`` on an
``OrthogonalMooreGrid``, ``agents.shuffle_do("step")``, ``select_random_empty_cell``), written out
here for Mesa 3.5 (with the exact agent numbers instead of a random density). Mesa needs
Python >= 3.12: it lives in its own virtual environment (benchmarks/requirements-mesa.txt),
never in the package's. This script runs in the package's environment and calls the Mesa
environment's Python on itself (``--mesa-only``) for Mesa's part.

Both sides also report the fraction of agents unhappy after the 20 steps (mean over the runs),
a check that they run the same rule: the two means should agree within a few standard errors.

    python benchmarks/bench_lattice_mesa.py [--runs 20] [--mesa-python .venv-mesa/bin/python]

Prints a table; writes benchmarks/results/bench_lattice_mesa.json.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import _machine

#: protocol: (L, agents, radius, wanted like neighbours)
PROTOCOLS = {"small": (40, 1000, 1, 3), "large": (100, 8000, 2, 8)}
STEPS = 20
#: The Mesa environment's Python (benchmarks/requirements-mesa.txt says how to make it).
MESA_PYTHON = Path(__file__).resolve().parent.parent / ".venv-mesa" / "bin" / "python"


# ---- Mesa (runs in the Mesa environment; imports nothing from schelling) -------------------


def mesa_run(L: int, n_agents: int, radius: int, wanted: int, seed: int,
             steps: int = STEPS) -> tuple[float, float]:
    """Construction plus ``steps`` steps of the Mesa model: (seconds, unhappy fraction after)."""
    from mesa import Model
    from mesa.discrete_space import CellAgent, OrthogonalMooreGrid

    class SchellingAgent(CellAgent):
        def __init__(self, model: Model, cell: object, agent_type: int) -> None:
            super().__init__(model)
            self.cell = cell
            self.type = agent_type

        def similar(self) -> int:
            return sum(1 for n in self.cell.get_neighborhood(radius=self.model.radius).agents
                       if n.type == self.type)

        def step(self) -> None:
            if self.similar() < self.model.homophily:
                self.cell = self.model.grid.select_random_empty_cell()

    class SchellingModel(Model):
        def __init__(self, seed: int) -> None:
            super().__init__(rng=seed)
            self.homophily = wanted
            self.radius = radius
            self.grid = OrthogonalMooreGrid((L, L), torus=False, capacity=1, random=self.random)
            cells = self.random.sample(list(self.grid.all_cells), n_agents)
            for k, cell in enumerate(cells):
                SchellingAgent(self, cell, k % 2)

        def step(self) -> None:
            self.agents.shuffle_do("step")

    start = time.perf_counter()
    model = SchellingModel(seed)
    for _ in range(steps):
        model.step()
    seconds = time.perf_counter() - start
    unhappy = sum(a.similar() < wanted for a in model.agents) / n_agents
    return seconds, unhappy


def mesa_main(runs: int) -> None:
    import mesa

    out: dict[str, object] = {"mesa_version": mesa.__version__,
                              "python": platform.python_version()}
    for name, (L, n, r, w) in PROTOCOLS.items():
        results = [mesa_run(L, n, r, w, seed) for seed in range(1, runs + 1)]
        after_1 = [mesa_run(L, n, r, w, seed, steps=1)[1] for seed in range(1, runs + 1)]
        out[name] = {"seconds": [s for s, _ in results], "unhappy": [u for _, u in results],
                     "unhappy_1": after_1}
    json.dump(out, sys.stdout)


# ---- schelling.lattice (the package's environment) -----------------------------------------


def ours(L: int, n_agents: int, radius: int, wanted: int, runs: int) -> dict:
    """Construction (the Lattice, its engine, the random city) plus ``STEPS`` sweeps, by the
    lean path (:class:`schelling.lattice.LatticeRun`: cached tables, one kernel call for the
    20 sweeps) and by ``Lattice.simulate`` (validation, schedule, records, an xarray Dataset
    with provenance); the same runs (seed k is replicate 0 of seed k in both)."""
    from schelling.lattice import Lattice

    rho = 1 - n_agents / (L * L)

    def make() -> Lattice:
        return Lattice(L, rule="classic", wanted_count=wanted, radius=radius, boundary="free")

    assert sum(make().agent_counts(rho)) == n_agents
    make().simulate(rho, 2, seed=0, record_every=2)  # load the numba cache
    seconds, unhappy, seconds_simulate = [], [], []
    for seed in range(1, runs + 1):
        start = time.perf_counter()
        run = make().run().start(rho, seed)
        run.advance(STEPS)
        seconds.append(time.perf_counter() - start)
        unhappy.append(run.unhappy)
        start = time.perf_counter()
        ens = make().simulate(rho, STEPS, seed=seed, record_every=STEPS)
        seconds_simulate.append(time.perf_counter() - start)
        assert float(ens.data["unhappy"].values[0, -1]) == unhappy[-1]
    after_1 = []
    for seed in range(1, runs + 1):
        run = make().run().start(rho, seed)
        run.advance(1)
        after_1.append(run.unhappy)
    return {"seconds": seconds, "seconds_simulate": seconds_simulate, "unhappy": unhappy,
            "unhappy_1": after_1}


def mean_sem(values: list[float]) -> tuple[float, float]:
    m = statistics.fmean(values)
    s = statistics.stdev(values) / math.sqrt(len(values)) if len(values) > 1 else math.nan
    return m, s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=20, help="runs per protocol (20)")
    parser.add_argument("--mesa-python", default=str(MESA_PYTHON),
                        help="the Python of the Mesa environment (default: .venv-mesa/bin/python "
                             "in the repository)")
    parser.add_argument("--mesa-only", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    _machine.start()
    if args.mesa_only:
        mesa_main(args.runs)
        return

    proc = subprocess.run([args.mesa_python, __file__, "--mesa-only", "--runs", str(args.runs)],
                          capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        sys.exit(f"the Mesa run failed (is {args.mesa_python} a Mesa environment? see "
                 f"benchmarks/requirements-mesa.txt):\n{proc.stderr}")
    mesa = json.loads(proc.stdout)
    rows = []
    for name, (L, n, r, w) in PROTOCOLS.items():
        us = ours(L, n, r, w, args.runs)
        them = mesa[name]
        t_us, t_them = statistics.median(us["seconds"]), statistics.median(them["seconds"])
        t_sim = statistics.median(us["seconds_simulate"])
        u_us, e_us = mean_sem(us["unhappy"])
        u_them, e_them = mean_sem(them["unhappy"])
        u1_us, e1_us = mean_sem(us["unhappy_1"])
        u1_them, e1_them = mean_sem(them["unhappy_1"])
        rows.append({"protocol": name, "L": L, "agents": n, "radius": r, "wanted_count": w,
                     "steps": STEPS, "runs": args.runs,
                     "schelling_median_seconds": t_us, "mesa_median_seconds": t_them,
                     "speedup": t_them / t_us,
                     "schelling_simulate_median_seconds": t_sim,
                     "speedup_simulate": t_them / t_sim,
                     "schelling_unhappy_mean": u_us, "schelling_unhappy_sem": e_us,
                     "mesa_unhappy_mean": u_them, "mesa_unhappy_sem": e_them,
                     "schelling_unhappy_after_1_mean": u1_us,
                     "schelling_unhappy_after_1_sem": e1_us,
                     "mesa_unhappy_after_1_mean": u1_them, "mesa_unhappy_after_1_sem": e1_them})

    print(f"classic Schelling rule, construction + {STEPS} steps, median of {args.runs} runs "
          f"(Mesa {mesa['mesa_version']}, Python {mesa['python']})")
    print(f"{'protocol':>8} {'schelling ms':>13} {'Mesa ms':>10} {'speed-up':>9}   "
          f"{'simulate() ms':>14} {'speed-up':>9}")
    for row in rows:
        print(f"{row['protocol']:>8} {1e3 * row['schelling_median_seconds']:>13.3f} "
              f"{1e3 * row['mesa_median_seconds']:>10.1f} {row['speedup']:>8.0f}x   "
              f"{1e3 * row['schelling_simulate_median_seconds']:>14.3f} "
              f"{row['speedup_simulate']:>8.0f}x")
    print("(schelling: construction + 20 sweeps by the lean LatticeRun path; simulate(): the "
          "same runs through Lattice.simulate)")
    print("\nsame rule? fraction of agents unhappy (mean +- sem over the runs)")
    print(f"{'protocol':>8} {'after 1 step: ours':>20} {'Mesa':>16} {'after 20: ours':>18} "
          f"{'Mesa':>16}")
    for row in rows:
        print(f"{row['protocol']:>8} "
              f"{row['schelling_unhappy_after_1_mean']:>11.4f}+-"
              f"{row['schelling_unhappy_after_1_sem']:.4f} "
              f"{row['mesa_unhappy_after_1_mean']:>9.4f}+-{row['mesa_unhappy_after_1_sem']:.4f} "
              f"{row['schelling_unhappy_mean']:>11.4f}+-{row['schelling_unhappy_sem']:.4f} "
              f"{row['mesa_unhappy_mean']:>9.4f}+-{row['mesa_unhappy_sem']:.4f}")
    out = Path(__file__).parent / "results" / "bench_lattice_mesa.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"machine": _machine.describe(),
                               "mesa_version": mesa["mesa_version"], "rows": rows}, indent=2))
    print(f"\nwritten to {out}")


if __name__ == "__main__":
    main()
