"""engine="auto" of Model A beside the engines it chooses between, this version against a baseline.

1. The cost model behind auto's choice (schelling.wellmixed.stochastic, AUTO_*): from
   random cities at rho = 0.1 .. 0.7 (K = 9, T = 3, N = 1000, t = 0 .. 200), the pairs
   engine's CPU time per candidate (a step that draws an agent, then a vacancy: q of
   them a step), c_p, and the rejection-free engine's per move that changes the counts,
   c_r (medians over the runs), and the micro engine's per step for reference. auto runs
   rejection-free while the moves per step f < (c_p / c_r) q. Printed beside the
   constants the package uses.
2. micro, pairs, rejection-free and auto side by side at rho = 0.05, 0.08, 0.2 (and 0.3,
   0.5): N = 1000, t = 0 .. 500 and 0 .. 5000, eight seeds each, the whole simulate() call
   (the random city included). Each engine draws its own numbers, so at rho = 0.08 (where
   a city may or may not unjam by t = 5000, and an unjammed one moves far more) the
   engines do different amounts of work: the table shows the moves each made, and for the
   seeds where auto ran rejection-free throughout and both cities stayed jammed (fewer than
   JAMMED_MOVES moves) it compares auto with rejection-free on those seeds alone. Speed-ups
   are ratios of times measured in this run; each time is the best of REPEATS identical
   runs (CPU time of the process: the machine is shared).

With ``--baseline DIR/src`` (the ``src`` folder of another version, e.g. made with
``git archive main src | tar -x -C ../base``) section 2 runs for both versions, each
setting in a fresh subprocess with ``PYTHONPATH`` at that version's ``src``, the two
versions alternating so that both see the same machine (only the public ``simulate`` is
used there, which both have).

Prints tables and writes benchmarks/results/bench_engine_auto.json.

    python benchmarks/bench_engine_auto.py [--baseline DIR/src] [--quick]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import _machine
import schelling
from schelling.seeds import replicate_rng
from schelling.wellmixed import WellMixed
from schelling.wellmixed import stochastic as S

MODEL = WellMixed(K=9, T=3)
REPEATS = 5
SRC = Path(__file__).resolve().parent.parent / "src"
JAMMED_MOVES = 20_000  # moves of a city that stayed jammed (N = 1000, t <= 5000), at most
SETTINGS = tuple((t, rho) for t in (500.0, 5000.0) for rho in (0.05, 0.08, 0.2, 0.3, 0.5))
SEEDS = tuple(range(1, 9))
ENGINES = ("micro", "pairs", "rejection-free", "auto")


def _best(fn) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(REPEATS):
        start = time.process_time()
        out = fn()
        best = min(best, time.process_time() - start)
    return best, out


def cost_model(N: int = 1000, t_max: float = 200.0) -> dict:
    """Section 1: per-candidate cost of pairs, per-move cost of rejection-free."""
    statics = S._Statics(MODEL, N * MODEL.K)
    rec = S._steps_of(np.linspace(0, t_max, 11), N)
    rows = []
    for rho in (0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7):
        n = S.agents_per_type(N, MODEL.K, rho)

        def micro(rho=rho, n=n):
            rng = replicate_rng(1, 0)
            occ = S.random_city(rng, N, MODEL.K, n, n)
            return S.run_micro(MODEL, occ, rec, rng, 0.25, statics=statics)

        def free(rho=rho, n=n):
            rng = replicate_rng(1, 0)
            counts = S.counts_of_city(MODEL, S.random_city(rng, N, MODEL.K, n, n))
            return S.run_rejection_free(MODEL, counts, rec, rng, 0.25, statics=statics)

        def pairs(rho=rho, n=n):
            rng = replicate_rng(1, 0)
            occ = S.random_city(rng, N, MODEL.K, n, n)
            return S.run_pairs(MODEL, occ, rec, rng, 0.25, statics=statics)

        tm, m = _best(micro)
        tr, r = _best(free)
        tp, p = _best(pairs)
        q = 2 * n * (N * MODEL.K - 2 * n) / (N * MODEL.K) ** 2
        rows.append({"rho": rho, "q": q, "f": m.moves / m.steps,
                     "micro_ns_per_step": tm / m.steps * 1e9,
                     "pairs_ns_per_candidate": tp / (q * p.steps) * 1e9,
                     "rf_ns_per_move": tr / max(r.moves, 1) * 1e9})
    c_p = float(np.median([r["pairs_ns_per_candidate"] for r in rows]))
    c_r = float(np.median([r["rf_ns_per_move"] for r in rows]))
    return {"rows": rows, "c_p": c_p, "c_r": c_r, "ratio": c_p / c_r,
            "package": {"c_p": S.AUTO_PAIRS_NS_PER_CANDIDATE, "c_r": S.AUTO_RF_NS_PER_MOVE,
                        "ratio": S.AUTO_SWITCH_RATIO}}


def side_by_side(rho: float, t_max: float, N: int = 1000) -> dict:
    """Section 2: the four engines on the same settings, SEEDS each (times and moves also
    seed by seed)."""
    row: dict = {"rho": rho, "N": N, "t_max": t_max}
    for engine in ENGINES:
        times, moves, pairs_share = [], [], []
        for seed in SEEDS:
            wall, ens = _best(lambda seed=seed, engine=engine: S.simulate(
                MODEL, N=N, rho=rho, t_max=t_max, seed=seed, engine=engine, progress=False,
                record_every=t_max / 10))
            times.append(wall)
            moves.append(int(ens.data["moves"].values.sum()))
            if engine == "auto":
                pairs_share.append(float(ens.data.attrs["auto_pairs_time_fraction"]))
        row[f"{engine}_s"] = float(sum(times))
        row[f"{engine}_moves"] = int(sum(moves))
        row[f"{engine}_s_per_seed"] = times
        row[f"{engine}_moves_per_seed"] = moves
        if engine == "auto":
            row["auto_pairs_time_fraction"] = float(np.mean(pairs_share))
            row["auto_pairs_share_per_seed"] = pairs_share
    row["f"] = row["micro_moves"] / (len(SEEDS) * N * t_max)
    row["rf_speedup"] = row["micro_s"] / row["rejection-free_s"]
    row["pairs_speedup"] = row["micro_s"] / row["pairs_s"]
    row["auto_speedup"] = row["micro_s"] / row["auto_s"]
    row["auto_vs_best_of_micro_rf"] = min(row["micro_s"], row["rejection-free_s"]) / row["auto_s"]
    row["auto_vs_best_other"] = min(row[f"{e}_s"] for e in ENGINES if e != "auto") / row["auto_s"]
    # where auto ran rejection-free throughout and both cities stayed jammed (each engine
    # draws its own city: an unjammed one makes ten times the moves and more)
    jammed = [i for i, sh in enumerate(pairs_share)
              if sh == 0.0 and max(row["auto_moves_per_seed"][i],
                                   row["rejection-free_moves_per_seed"][i]) < JAMMED_MOVES]
    row["seeds_rf_throughout_jammed"] = len(jammed)
    row["auto_vs_rf_jammed"] = (
        sum(row["rejection-free_s_per_seed"][i] for i in jammed)
        / sum(row["auto_s_per_seed"][i] for i in jammed) if jammed else None)
    return row


def _child(rho: float, t_max: float) -> None:
    """In a subprocess: warm up, measure one setting, print its row as JSON."""
    for engine in ENGINES:  # compile, or load the compiled kernels
        S.simulate(MODEL, N=50, rho=0.5, t_max=50.0, seed=1, engine=engine, progress=False)
    row = side_by_side(rho, t_max)
    row["schelling_version"] = schelling.__version__
    print(json.dumps(row))


def _in_subprocess(src: Path, rho: float, t_max: float) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src))
    proc = subprocess.run([sys.executable, __file__, "--child", str(rho), str(t_max)],
                          env=env, capture_output=True, text=True, check=False,
                          cwd=Path(__file__).parent)
    if proc.returncode != 0:
        sys.exit(f"benchmark subprocess failed ({src}):\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _commit(folder: Path) -> str | None:
    """The git commit of the checkout holding ``folder``, if it is one."""
    proc = subprocess.run(["git", "-C", str(folder), "rev-parse", "--short", "HEAD"],
                          capture_output=True, text=True, check=False)
    return proc.stdout.strip() or None


def _print_cost_model(cm: dict) -> None:
    print("1. cost model (CPU ns; N = 1000, t = 0 .. 200 from a random city)")
    print(f"   {'rho':>5} {'q':>7} {'f':>7} {'micro ns/step':>14} {'pairs ns/cand':>14} "
          f"{'r-free ns/move':>15}")
    for r in cm["rows"]:
        print(f"   {r['rho']:5.2f} {r['q']:7.4f} {r['f']:7.4f} {r['micro_ns_per_step']:14.1f} "
              f"{r['pairs_ns_per_candidate']:14.1f} {r['rf_ns_per_move']:15.1f}")
    pk = cm["package"]
    print(f"   medians: c_p = {cm['c_p']:.1f} ns/candidate, c_r = {cm['c_r']:.1f} ns/move, "
          f"c_p / c_r = {cm['ratio']:.3f}")
    print(f"   package constants: c_p = {pk['c_p']:g}, c_r = {pk['c_r']:g}, "
          f"ratio = {pk['ratio']:.3f}")


def _print_row(r: dict, before: dict | None) -> None:
    was = (f" {before['auto_speedup']:5.2f}x {before['auto_vs_best_other']:8.2f}x"
           if before else "")
    if r.get("auto_vs_rf_jammed") is not None:
        was += (f"  (jammed, r-free throughout, {r['seeds_rf_throughout_jammed']} seeds: "
                f"{r['auto_vs_rf_jammed']:.3f}x"
                + (f", before {before['auto_vs_rf_jammed']:.3f}x"
                   if before and before.get("auto_vs_rf_jammed") else "") + ")")
    print(f"   {r['rho']:5.2f} {'0 .. ' + format(r['t_max'], 'g'):>11} {r['f']:7.4f} "
          f"{r['micro_s']:8.4f} {r['pairs_s']:8.4f} {r['rejection-free_s']:8.4f} "
          f"{r['auto_s']:8.4f} {r['pairs_speedup']:5.2f}x {r['rf_speedup']:6.2f}x "
          f"{r['auto_speedup']:5.2f}x {r['auto_vs_best_other']:8.2f}x "
          f"{r['auto_pairs_time_fraction']:6.2f}{was}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="shorter runs")
    parser.add_argument("--baseline", type=Path, default=None,
                        help="src folder of the version to compare with")
    parser.add_argument("--baseline-commit", default=None,
                        help="the commit the baseline was exported from (for the record)")
    parser.add_argument("--child", nargs=2, type=float, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child is not None:
        _child(*args.child)
        return
    if args.baseline is not None and not (args.baseline / "schelling" / "wellmixed").is_dir():
        sys.exit(f"--baseline must be a src folder holding schelling/; got {args.baseline}")
    _machine.start()
    scale = 0.1 if args.quick else 1.0
    for engine in ENGINES:  # warm up (compile)
        S.simulate(MODEL, N=50, rho=0.5, t_max=50.0, seed=1, engine=engine, progress=False)

    results: dict = {"schelling_version": schelling.__version__,
                     "K": MODEL.K, "T": MODEL.T,
                     "repeats": REPEATS, "seeds": len(SEEDS),
                     "quick": args.quick}

    cm = cost_model(t_max=200.0 * scale)
    results["cost_model"] = cm
    _print_cost_model(cm)

    print(f"\n2. CPU seconds for {len(SEEDS)} seeds (best of {REPEATS} each), N = 1000; f: "
          "micro's moves per step; speed-ups over micro; auto/best: over the fastest other "
          "engine" + ("; before: the baseline's auto (over micro, over its fastest other)"
                      if args.baseline else ""))
    print(f"   {'rho':>5} {'t':>11} {'f':>7} {'micro':>8} {'pairs':>8} {'r-free':>8} "
          f"{'auto':>8} {'pairs':>6} {'r-free':>7} {'auto':>6} {'auto/best':>9} "
          f"{'pairs share':>6}" + (f" {'before':>6} {'b. /best':>9}" if args.baseline else ""))
    rows, before_rows = [], []
    for t_max, rho in SETTINGS:
        t_max *= scale
        if args.baseline is None:
            r, before = side_by_side(rho, t_max), None
        else:  # alternate: the baseline first on even settings, this version first on odd
            order = [args.baseline, SRC] if len(rows) % 2 == 0 else [SRC, args.baseline]
            got = {str(src): _in_subprocess(src, rho, t_max) for src in order}
            r, before = got[str(SRC)], got[str(args.baseline)]
            before_rows.append(before)
        rows.append(r)
        _print_row(r, before)
    results["side_by_side"] = rows
    if args.baseline is not None:
        results["baseline"] = {
            "src": f"--baseline {args.baseline.name}/ (an exported src/)",
            "commit": args.baseline_commit or _commit(args.baseline),
            "side_by_side": before_rows}
    results["machine"] = _machine.describe()

    out = Path(__file__).parent / "results" / "bench_engine_auto.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2))
    print(f"\nload average {results['machine']['load_average_at_start']} -> "
          f"{results['machine']['load_average_at_end']}; written to {out}")


if __name__ == "__main__":
    main()
