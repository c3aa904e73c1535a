"""Speed of Model B's exact engine (schelling.ring).

1. One replicate of the paper's Fig. 4 (N = 10, K = 1e6, rho = 0.1, kappa = 0.1,
   tau = 0.45, to t = 16): wall time, accepted hops, time per hop.
2. Cost against K at N = 10, and against N at K = 1e4 (same rho, tau, kappa, t).

The cost is (number of accepted hops) x (cost per hop; 'ns/hop' is CPU time per
hop); hops grow like N*K*t times the acceptance rate, and the cost per hop like
log N (a sum tree over patches). Prints a table; writes benchmarks/results/ring.json.

    python benchmarks/bench_ring.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import _machine
from schelling.ring import Ring


def one(N: int, K: int, t_max: float = 16.0, seed: int = 0) -> dict:
    ring = Ring(N, 0.45, 0.1)
    start, cpu = time.perf_counter(), time.process_time()
    ens = ring.simulate(K=K, rho=0.1, t_max=t_max, seed=seed)
    seconds = time.perf_counter() - start
    cpu = time.process_time() - cpu
    hops = int(ens.data["events"].values[0, -1])
    return {"N": N, "K": K, "t_max": t_max, "seconds": seconds, "cpu_seconds": cpu,
            "hops": hops, "ns_per_hop": 1e9 * cpu / max(hops, 1),
            "hops_per_NK_per_unit_t": hops / (N * K * t_max)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="smaller sizes")
    args = parser.parse_args()
    _machine.start()
    one(10, 1000, 1.0)  # compile / load the numba cache

    fig4 = [one(10, 10**6, seed=s) for s in range(3)]
    Ks = [10**3, 10**4, 10**5, 10**6] + ([] if args.quick else [10**7])
    Ns = [10, 100, 1000] + ([] if args.quick else [10000])
    by_K = [one(10, K) for K in Ks]
    by_N = [one(N, 10**4) for N in Ns]

    def table(title: str, rows: list[dict]) -> None:
        print(f"\n{title}")
        print(f"{'N':>7} {'K':>10} {'hops':>12} {'wall s':>8} {'cpu s':>8} {'ns/hop':>7} "
              f"{'hops/(NKt)':>11}")
        for r in rows:
            print(f"{r['N']:>7} {r['K']:>10} {r['hops']:>12} {r['seconds']:>8.3f} "
                  f"{r['cpu_seconds']:>8.3f} {r['ns_per_hop']:>7.1f} "
                  f"{r['hops_per_NK_per_unit_t']:>11.4f}")

    table("Fig. 4 replicate (N=10, K=1e6, t=16), 3 seeds", fig4)
    table("cost against K (N=10, t=16)", by_K)
    table("cost against N (K=1e4, t=16)", by_N)
    best = min(r["seconds"] for r in fig4)
    best_cpu = min(r["cpu_seconds"] for r in fig4)
    print(f"\nFig. 4 replicate: best {best:.3f} s wall, {best_cpu:.3f} s cpu "
          "(target < 1 s on one core)")
    out = Path(__file__).parent / "results" / "ring.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"machine": _machine.describe(),
                               "quick": args.quick, "fig4": fig4, "by_K": by_K, "by_N": by_N,
                               "fig4_best_seconds": best, "fig4_best_cpu_seconds": best_cpu},
                              indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
