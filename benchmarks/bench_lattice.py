"""Speed of the lattice engine (schelling.lattice).

1. Attempted moves per second of the twin rule (K = 9 block, T = 3) on one core, L = 100 and
   L = 1000, at vacancy densities in the jammed (0.1) and segregating (0.2, 0.3) regimes; one
   replicate from a random city, records only at t = 0 and t_max. A city that freezes stops
   early (then the rate counts the attempts until it froze). Target: >= 3e7 attempts/s.
2. The same for the gauvin rule (T = 0.5).
3. The classic rule on the ABMFrameworksComparison Schelling protocol: small (40 x 40, 1000
   agents, radius 1, 3 like neighbours wanted) and large (100 x 100, 8000 agents, radius 2,
   8 wanted); free edges (the protocol's space is "finite, not periodic"); construction plus
   20 steps (sweeps), median wall time of several runs.
   (benchmarks/bench_lattice_mesa.py runs Mesa's own model on the same protocol.)

    python benchmarks/bench_lattice.py [--quick]

Prints a table; writes benchmarks/results/bench_lattice.json.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path

from schelling.lattice import Lattice

#: ABMFrameworksComparison Schelling: (L, agents, radius, wanted like neighbours)
ABMFC = {"small": (40, 1000, 1, 3), "large": (100, 8000, 2, 8)}


def pairs_rate(rule: str, L: int, rho: float, attempts: float, seed: int = 0) -> dict:
    lat = Lattice(L, rule=rule, T=None)
    t_max = attempts / (L * L)
    start, cpu = time.perf_counter(), time.process_time()
    ens = lat.simulate(rho, t_max, seed=seed, record_every=t_max)
    seconds = time.perf_counter() - start
    cpu = time.process_time() - cpu
    frozen = bool(ens.data["frozen"].values[0])
    t_done = float(ens.data["t_frozen"].values[0]) if frozen else t_max
    done = t_done * L * L
    return {"rule": rule, "L": L, "rho": rho, "t_max": t_max, "attempts": done,
            "seconds": seconds, "cpu_seconds": cpu, "attempts_per_second": done / cpu,
            "attempts_per_wall_second": done / seconds,
            "accepted_fraction": float(ens.data["accepted"].values[0, -1]), "frozen": frozen,
            "x_final": float(ens.data["x"].values[0, -1])}


def classic_abmfc(size: str, repeats: int) -> dict:
    L, agents, radius, wanted = ABMFC[size]
    rho = 1 - agents / (L * L)
    lat = Lattice(L, rule="classic", radius=radius, wanted_count=wanted, boundary="free")
    assert sum(lat.agent_counts(rho)) == agents
    times, cpus = [], []
    for seed in range(repeats):
        start, cpu = time.perf_counter(), time.process_time()
        ens = lat.simulate(rho, 20, seed=seed, record_every=20)
        times.append(time.perf_counter() - start)
        cpus.append(time.process_time() - cpu)
    return {"protocol": size, "L": L, "agents": agents, "radius": radius, "wanted_count": wanted,
            "steps": 20, "repeats": repeats, "median_seconds": statistics.median(times),
            "min_seconds": min(times), "median_cpu_seconds": statistics.median(cpus),
            "unhappy_final": float(ens.data["unhappy"].values[0, -1])}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer attempts and repeats")
    args = parser.parse_args()
    attempts = 5e6 if args.quick else 3e7
    repeats = 5 if args.quick else 20
    # compile / load the numba cache
    pairs_rate("twin", 20, 0.2, 4e3)
    pairs_rate("gauvin", 20, 0.2, 4e3)
    classic_abmfc("small", 1)

    twin = [pairs_rate("twin", L, rho, attempts) for L in (100, 1000) for rho in (0.1, 0.2, 0.3)]
    gauvin = [pairs_rate("gauvin", L, 0.2, attempts) for L in (100, 1000)]
    classic = [classic_abmfc(size, repeats) for size in ("small", "large")]

    print("\nrandom-pair rules: attempted moves per CPU second, one core")
    print(f"{'rule':>7} {'L':>5} {'rho':>5} {'attempts':>10} {'cpu s':>8} {'attempts/s':>11} "
          f"{'accepted':>9} {'frozen':>6}")
    for r in twin + gauvin:
        print(f"{r['rule']:>7} {r['L']:>5} {r['rho']:>5} {r['attempts']:>10.3g} "
              f"{r['cpu_seconds']:>8.3f} {r['attempts_per_second']:>11.3g} "
              f"{r['accepted_fraction']:>9.4f} {r['frozen']!s:>6}")
    print("\nclassic rule, ABMFrameworksComparison Schelling protocol (construction + 20 steps)")
    print(f"{'protocol':>8} {'L':>4} {'agents':>6} {'radius':>6} {'wanted':>6} "
          f"{'median ms':>10} {'min ms':>8}")
    for r in classic:
        print(f"{r['protocol']:>8} {r['L']:>4} {r['agents']:>6} {r['radius']:>6} "
              f"{r['wanted_count']:>6} {1e3 * r['median_seconds']:>10.2f} "
              f"{1e3 * r['min_seconds']:>8.2f}")

    out = Path(__file__).parent / "results" / "bench_lattice.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({
        "machine": {"python": platform.python_version(), "processor": platform.processor(),
                    "platform": platform.platform()},
        "twin": twin, "gauvin": gauvin, "classic_abmfc": classic,
    }, indent=2))
    print(f"\nwritten to {out}")


if __name__ == "__main__":
    main()
