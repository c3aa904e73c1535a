"""Speed of the two exact engines of Model A (schelling.wellmixed.stochastic).

1. the microscopic engine: attempted steps per second on one core;
2. the rejection-free engine's speed-up over it at rho = 0.05, 0.08, 0.2
   (N = 1000, K = 9, T = 3, t from 0 to 5000, the setting of the paper's Fig. 2,
   and from 0 to 500, the jammed plateau), beside the fraction of attempts the
   micro engine accepts;
3. the cost of one unit of time (N steps) for N = 1e3 .. 1e6, both engines, over
   the same stretch t = 0 .. 20 of the dynamics.

Timings exclude building the random city and include drawing the random numbers;
each is the best of three identical runs (the machine is shared).
Prints a table and writes benchmarks/results/bench_wellmixed_stochastic.json.

    python benchmarks/bench_wellmixed_stochastic.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import _machine
import schelling
from schelling.seeds import replicate_rng
from schelling.wellmixed import WellMixed
from schelling.wellmixed import stochastic as S

MODEL = WellMixed(K=9, T=3)
STATICS = S._Statics(MODEL)  # the per-model tables, built once (as simulate() does)


def _city(N: int, rho: float, seed: int):
    rng = replicate_rng(seed, 0)
    n = S.agents_per_type(N, MODEL.K, rho)
    return rng, S.random_city(rng, N, MODEL.K, n, n)


REPEATS = 3  # each timing is the best of this many identical runs (the machine is shared)


def time_micro(N: int, rho: float, t_max: float, seed: int = 1) -> dict:
    rec = S._steps_of(np.linspace(0, t_max, 11), N)
    wall = float("inf")
    for _ in range(REPEATS):
        rng, occ = _city(N, rho, seed)
        start = time.perf_counter()
        run = S.run_micro(MODEL, occ, rec, rng, S.DEFAULT_JAM_THRESHOLD, statics=STATICS)
        wall = min(wall, time.perf_counter() - start)
    return {"engine": "micro", "N": N, "rho": rho, "t_max": t_max, "wall_s": wall,
            "steps": run.steps, "accepted": run.accepted, "moves": run.moves,
            "accepted_fraction": run.accepted / run.steps, "steps_per_s": run.steps / wall,
            "s_per_unit_time": wall / t_max}


def time_rejection_free(N: int, rho: float, t_max: float, seed: int = 1) -> dict:
    rec = S._steps_of(np.linspace(0, t_max, 11), N)
    wall = float("inf")
    for _ in range(REPEATS):
        rng, occ = _city(N, rho, seed)
        counts = S.counts_of_city(MODEL, occ)
        start = time.perf_counter()
        run = S.run_rejection_free(MODEL, counts, rec, rng, S.DEFAULT_JAM_THRESHOLD,
                                   statics=STATICS)
        wall = min(wall, time.perf_counter() - start)
    return {"engine": "rejection-free", "N": N, "rho": rho, "t_max": t_max, "wall_s": wall,
            "steps": run.steps, "moves": run.moves,
            "ns_per_move": wall / max(run.moves, 1) * 1e9,
            "s_per_unit_time": wall / t_max}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller runs")
    args = parser.parse_args()
    _machine.start()
    scale = 0.1 if args.quick else 1.0

    # warm up (compile)
    time_micro(50, 0.2, 2.0)
    time_rejection_free(50, 0.2, 2.0)

    results: dict = {"schelling_version": schelling.__version__,
                     "K": MODEL.K, "T": MODEL.T,
                     "repeats": REPEATS, "quick": args.quick}

    # 1. micro throughput
    rows = [time_micro(1000, rho, 20000 * scale) for rho in (0.05, 0.08, 0.2)]
    results["micro_throughput"] = rows
    print("1. micro engine, N = 1000: attempted steps per second (one core)")
    print(f"   {'rho':>5} {'steps':>10} {'wall s':>8} {'steps/s':>10} {'accepted':>9}")
    for r in rows:
        print(f"   {r['rho']:5.2f} {r['steps']:10.3g} {r['wall_s']:8.3f} {r['steps_per_s']:10.3g} "
              f"{r['accepted_fraction']:9.2%}")

    # 2. speed-up, Fig. 2 setting: the whole run, and its first tenth (the jammed plateau)
    print("\n2. rejection-free vs micro, N = 1000 (3 replicates each; accepted: the micro "
          "engine's accepted attempts, moves inside one patch included)")
    print(f"   {'rho':>5} {'t':>11} {'accepted':>9} {'micro s':>8} {'r-free s':>9} "
          f"{'speed-up':>9} {'ns/move':>8}")
    speed = []
    for t_max in (500 * scale, 5000 * scale):
        for rho in (0.05, 0.08, 0.2):
            micro = [time_micro(1000, rho, t_max, seed) for seed in (1, 2, 3)]
            free = [time_rejection_free(1000, rho, t_max, seed) for seed in (1, 2, 3)]
            row = {"rho": rho, "N": 1000, "t_max": t_max,
                   "accepted_fraction": sum(m["accepted"] for m in micro)
                   / sum(m["steps"] for m in micro),
                   "micro_s": sum(m["wall_s"] for m in micro),
                   "rejection_free_s": sum(f["wall_s"] for f in free),
                   "rejection_free_ns_per_move": sum(f["wall_s"] for f in free)
                   / max(sum(f["moves"] for f in free), 1) * 1e9}
            row["speedup"] = row["micro_s"] / row["rejection_free_s"]
            speed.append(row)
            print(f"   {rho:5.2f} {'0 .. ' + format(t_max, 'g'):>11} "
                  f"{row['accepted_fraction']:9.2%} {row['micro_s']:8.3f} "
                  f"{row['rejection_free_s']:9.4f} {row['speedup']:9.1f} "
                  f"{row['rejection_free_ns_per_move']:8.0f}")
    results["speedup"] = speed

    # 3. scaling with N: cost of one unit of time, at rho = 0.08 and 0.2, from t = 0
    print("\n3. seconds per unit of time (N steps) vs N, over t = 0 .. 20 from a random city")
    print(f"   {'N':>8} {'rho':>5} {'micro':>10} {'r-free':>10} {'micro steps/s':>14}")
    scaling = []
    for N in (1000, 10_000, 100_000, 1_000_000):
        for rho in (0.08, 0.2):
            t_max = 20.0  # the same stretch of the dynamics (t = 0 .. 20) at every N
            m = time_micro(N, rho, t_max)
            f = time_rejection_free(N, rho, t_max)
            scaling.append({"N": N, "rho": rho, "t_max": t_max,
                            "micro_s_per_unit_time": m["s_per_unit_time"],
                            "rejection_free_s_per_unit_time": f["s_per_unit_time"],
                            "micro_steps_per_s": m["steps_per_s"],
                            "rejection_free_moves": f["moves"]})
            print(f"   {N:8d} {rho:5.2f} {m['s_per_unit_time']:10.3g} "
                  f"{f['s_per_unit_time']:10.3g} {m['steps_per_s']:14.3g}")
    results["scaling"] = scaling

    results["machine"] = _machine.describe()
    out = Path(__file__).parent / "results" / "bench_wellmixed_stochastic.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2))
    print(f"\nwritten to {out}")


if __name__ == "__main__":
    main()
