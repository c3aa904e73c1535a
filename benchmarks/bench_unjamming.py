"""Cost of the finite-cities study (schelling.wellmixed.unjamming, studies.finite_cities).

1. one city followed to its fate (t_max = 1e4, K = 9, T = 3): seconds of the default engine
   (follow_city, stopped once absorbed or unjammed) and of eq. (2) from its start
   (predict_fate), at rho = rho_c and rho = rho_c + 0.6 N^-1/2, for N = 1e2 .. 1e5;
2. side by side in one run: following a city that unjams, against simulating the same city
   (same seed, same engine) all the way to t_max with ``simulate`` (what the early stop saves);
3. the CPU time of the FULL settings of studies.finite_cities, estimated from (1) (cities per
   N times the mean cost per city at rho_c and at rho_c + 0.6 N^-1/2), and the wall time on
   two workers.

Each timing is the mean over the cities (their costs differ by their fates: an absorbed city
stops early, an unjamming one runs until x < 0.1). Times are CPU time of this process (the
machine is shared).
Prints a table and writes benchmarks/results/bench_unjamming.json.

    python benchmarks/bench_unjamming.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

import _machine
import schelling
from schelling.studies import finite_cities
from schelling.wellmixed import WellMixed
from schelling.wellmixed.unjamming import follow_city, predict_fate

MODEL = WellMixed(K=9, T=3)
RHO_C = finite_cities.RHO_C_K9_T3
T_MAX = 1e4


def time_cities(N: int, rho: float, cities: int, seed: int = 11) -> dict:
    sim, pred, fates = [], [], []
    for i in range(cities):
        start = time.process_time()
        fate = follow_city(MODEL, N, rho, T_MAX, seed=seed, replicate=i, predict=False)
        mid = time.process_time()
        predict_fate(MODEL, fate.initial_counts)
        end = time.process_time()
        sim.append(mid - start)
        pred.append(end - mid)
        fates.append(fate)
    return {"N": N, "rho": rho, "cities": cities,
            "simulate_s": float(np.mean(sim)), "predict_s": float(np.mean(pred)),
            "unjammed": sum(f.status == "unjammed" for f in fates),
            "absorbed": sum(f.status == "absorbed" for f in fates),
            "segments": float(np.mean([f.segments for f in fates])),
            "moves": float(np.mean([f.moves for f in fates]))}


def early_stop_ratio(N: int, rho: float, seed: int = 5, tries: int = 40) -> dict | None:
    """Follow the first unjamming city among replicates 0.. and simulate it to t_max."""
    for i in range(tries):
        start = time.process_time()
        fate = follow_city(MODEL, N, rho, T_MAX, seed=seed, replicate=i, predict=False)
        followed = time.process_time() - start
        if fate.status != "unjammed":
            continue
        start = time.process_time()
        ens = MODEL.simulate(N=N, rho=rho, t_max=T_MAX, seed=seed, replicate_ids=[i],
                             record_every=T_MAX / 1000, progress=False)
        full = time.process_time() - start
        return {"N": N, "rho": rho, "replicate": i, "unjamming_time": fate.unjamming_time,
                "followed_s": followed, "to_t_max_s": full, "speedup": full / followed,
                "moves_followed": fate.moves, "moves_to_t_max": int(ens.data["moves"][0])}
    return None


def full_estimate(rows: list[dict]) -> dict:
    s = finite_cities.FULL
    by_N = {}
    for N in sorted({r["N"] for r in rows}):
        costs = [r["simulate_s"] + r["predict_s"] for r in rows if r["N"] == N]
        by_N[N] = float(np.mean(costs))
    sizes = np.array(sorted(by_N))
    logc = np.log([by_N[n] for n in sizes])
    cpu = 0.0
    for N in s.N:  # interpolate the cost per city in log N
        cost = math.exp(float(np.interp(math.log(N), np.log(sizes), logc)))
        cpu += cost * len(s.rho_values(N, RHO_C)) * s.replicates
    n_cities = sum(len(s.rho_values(N, RHO_C)) * s.replicates for N in s.N)
    return {"cities": n_cities, "cpu_s": cpu, "wall_s_2_workers": cpu / 2}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer cities, N up to 1e4")
    args = parser.parse_args()
    _machine.start()
    sizes = [100, 1000, 10000] if args.quick else [100, 1000, 10000, 100000]
    follow_city(MODEL, 100, 0.08, 100.0, seed=1)  # compile / load the kernels first
    rows = []
    print(f"{'N':>7} {'rho':>9} {'cities':>6} {'sim s':>8} {'eq.2 s':>8} {'unj':>4} "
          f"{'abs':>4} {'segs':>5} {'moves':>9}")
    for N in sizes:
        cities = (8 if N >= 100000 else 20) if args.quick else (12 if N >= 100000 else 40)
        for rho in (RHO_C, RHO_C + 0.6 / math.sqrt(N)):
            r = time_cities(N, rho, cities)
            rows.append(r)
            print(f"{N:>7} {rho:>9.6f} {cities:>6} {r['simulate_s']:>8.4f} "
                  f"{r['predict_s']:>8.4f} {r['unjammed']:>4} {r['absorbed']:>4} "
                  f"{r['segments']:>5.1f} {r['moves']:>9.3g}", flush=True)
    print("\nearly stop: follow an unjamming city against simulating it to t_max = 1e4")
    ratios = []
    for N in sizes[1:]:
        r = early_stop_ratio(N, 0.08)
        if r is not None:
            ratios.append(r)
            print(f"  N = {N:>6}: followed {r['followed_s']:.3f} s ({r['moves_followed']:.3g} "
                  f"moves), to t_max {r['to_t_max_s']:.3f} s ({r['moves_to_t_max']:.3g} "
                  f"moves): {r['speedup']:.1f}x")
    est = full_estimate(rows)
    print(f"\nFULL settings of studies.finite_cities: {est['cities']} cities, about "
          f"{est['cpu_s'] / 60:.0f} CPU min, {est['wall_s_2_workers'] / 60:.0f} min wall on 2 "
          "workers (cost per city interpolated in log N from the table)")
    out = Path(__file__).parent / "results"
    out.mkdir(exist_ok=True)
    payload = {"benchmark": "bench_unjamming", "schelling": schelling.__version__,
               "machine": _machine.describe(),
               "quick": args.quick, "t_max": T_MAX, "rho_c": RHO_C, "cities": rows,
               "early_stop": ratios, "full_estimate": est}
    (out / "bench_unjamming.json").write_text(json.dumps(payload, indent=2))
    print(f"written to {out / 'bench_unjamming.json'}")


if __name__ == "__main__":
    main()
