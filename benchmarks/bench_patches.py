"""The graph engine of Model B beside the ring engine, and its speed on other graphs.

1. On the ring (N = 10 and 100 patches, K = 1e5, Fig. 4's rho, tau, kappa) both engines make
   the same hops from the same seed (checked); the ratio of their CPU times per hop.
2. Hops per CPU second of the graph engine on tori, the honeycomb and Chicago's map at
   K = 1e6, and on a 100 x 100 torus (10^4 patches) at K = 5e4 (a random city must hold
   fewer than 1e9 residences).

Each time is the best of three identical runs (CPU time of this process: the machine may be
shared). Prints a table and writes benchmarks/results/bench_patches.json.

    nice -n 10 python benchmarks/bench_patches.py
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

import _machine
import schelling
from schelling.patches import make_graph
from schelling.patches._kernels import simulate_graph
from schelling.patches.stochastic import patch_sizes, random_city
from schelling.ring._kernels import simulate_ring
from schelling.seeds import replicate_rng

RHO, TAU, KAPPA = 0.1, 0.45, 0.1


def _best(run, repeats: int = 3) -> tuple[float, int, np.ndarray]:
    best, events, state = float("inf"), 0, None
    for _ in range(repeats):
        start = time.process_time()
        events, state = run()
        best = min(best, time.process_time() - start)
    return best, events, state


def _graph_run(graph, K: int, t_max: float, seed: int = 1):
    Kc = patch_sizes(graph, K)
    record = np.array([0, int(t_max * Kc.sum())], dtype=np.int64)

    def run():
        rng = replicate_rng(seed, 0)
        a, b = random_city(Kc, K, RHO, rng)
        oa, ob = np.zeros((2, graph.n), np.int64), np.zeros((2, graph.n), np.int64)
        oe = np.zeros(2, np.int64)
        ev = simulate_graph(graph.indptr, graph.indices, Kc, K, a, b, TAU, KAPPA, record, rng,
                            oa, ob, oe)
        return ev, oa[-1].copy()

    return run


def _ring_run(N: int, K: int, t_max: float, seed: int = 1):
    Kc = np.full(N, K, dtype=np.int64)
    record = np.array([0, int(t_max * N * K)], dtype=np.int64)

    def run():
        rng = replicate_rng(seed, 0)
        a, b = random_city(Kc, K, RHO, rng)
        oa, ob = np.zeros((2, N), np.int64), np.zeros((2, N), np.int64)
        oe = np.zeros(2, np.int64)
        ev = simulate_ring(a, b, K, TAU, KAPPA, record, rng, oa, ob, oe)
        return ev, oa[-1].copy()

    return run


def main() -> None:
    _machine.start()
    _graph_run(make_graph("ring:3"), 100, 1.0)()  # compile both kernels first
    _ring_run(3, 100, 1.0)()
    ring_rows = []
    for N in (10, 100):
        tg, eg, sg = _best(_graph_run(make_graph(f"ring:{N}"), 10**5, 2.0))
        tr, er, sr = _best(_ring_run(N, 10**5, 2.0))
        ring_rows.append({"N": N, "K": 10**5, "hops": eg, "same_hops": bool(eg == er and
                                                                          np.array_equal(sg, sr)),
                          "graph_s": tg, "ring_s": tr, "ratio": tg / tr})
    speed_rows = []
    for spec, t_max in (("square:8x8", 0.25), ("triangular:9x9", 0.25), ("hexagonal:8x8", 0.25),
                        ("moore:8x8", 0.25), ("chicago", 0.25), ("square:100x100", 0.1)):
        g = make_graph(spec)
        K = 10**6 if g.n < 1000 else 5 * 10**4  # a random city of < 1e9 residences
        t, ev, _ = _best(_graph_run(g, K, t_max), repeats=1 if g.n > 1000 else 3)
        speed_rows.append({"graph": spec, "patches": g.n, "K": K, "t_max": t_max,
                           "hops": ev, "cpu_s": t, "hops_per_s": ev / t})
    print("ring: graph engine vs ring engine (same seed, same hops)")
    print(f"{'N':>5s} {'hops':>10s} {'same':>5s} {'graph s':>8s} {'ring s':>8s} {'ratio':>6s}")
    for r in ring_rows:
        print(f"{r['N']:5d} {r['hops']:10d} {r['same_hops']!s:>5s} {r['graph_s']:8.3f} "
              f"{r['ring_s']:8.3f} {r['ratio']:6.2f}")
    print("\ngraph engine")
    print(f"{'graph':16s} {'patches':>7s} {'K':>8s} {'hops':>10s} {'CPU s':>7s} {'hops/s':>10s}")
    for r in speed_rows:
        print(f"{r['graph']:16s} {r['patches']:7d} {r['K']:8.0e} {r['hops']:10d} "
              f"{r['cpu_s']:7.2f} {r['hops_per_s']:10.3g}")
    out = {"machine": {**_machine.describe(),
                       "note": "a busy machine (other jobs running): CPU times of this "
                               "process, best of three"},
           "schelling_version": schelling.__version__, "ring": ring_rows, "graphs": speed_rows}
    path = Path(__file__).parent / "results" / "bench_patches.json"
    path.write_text(json.dumps(out, indent=2) + "\n", encoding="utf-8")
    print(f"\nwritten {path}")


if __name__ == "__main__":
    main()
