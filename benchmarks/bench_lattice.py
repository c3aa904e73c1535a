"""Speed of the lattice engine (schelling.lattice), this version against a baseline, in one run.

Every measurement runs in a fresh subprocess, with ``PYTHONPATH`` pointing at this checkout's
``src`` or at the baseline's (``--baseline``: the ``src`` folder of another version, e.g. made
with ``git archive main src | tar -x -C ../base``), the two versions alternating so that
both see the same machine. Cases:

1. **The whole command** ``schelling simulate lattice --L 1000 --rho 0.3 --t-max 200
   --replicates 1`` with its default recording: L*L*t_max = 2e8 attempts over the wall time
   and over the CPU time of the whole process (start-up, imports, the run, the records, the
   summary). Target: at least 3e7 attempts/s. Then, for this version, where that time goes:
   the pieces of the command's path timed one after the other in a fresh process.
2. **The kernel**: attempted moves per CPU second of one replicate from a random city,
   recording only at t = 0 and t_max (twin at L = 100, 1000 and rho = 0.1, 0.2, 0.3; gauvin at
   rho = 0.2). A city that freezes stops early (the rate counts the attempts until it froze).
3. **The classic rule on the ABMFrameworksComparison Schelling protocol**: small (40 x 40,
   1000 agents, radius 1, 3 like neighbours wanted) and large (100 x 100, 8000 agents,
   radius 2, 8 wanted), free edges; construction plus 20 sweeps, median wall time of several
   runs, by ``Lattice.simulate`` and (this version only) by the lean ``LatticeRun`` path.
   (benchmarks/bench_lattice_mesa.py runs Mesa's own model on the same protocol.)

    python benchmarks/bench_lattice.py --baseline ../base/src [--quick]

Without ``--baseline`` only this version is measured. Prints a table; writes
benchmarks/results/bench_lattice.json.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import _machine

HERE = Path(__file__).resolve().parent
SRC = HERE.parent / "src"
COMMAND = ["simulate", "lattice", "--L", "1000", "--rho", "0.3", "--t-max", "200",
           "--replicates", "1", "--seed", "1"]
COMMAND_ATTEMPTS = 1000 * 1000 * 200
#: ABMFrameworksComparison Schelling: (L, agents, radius, wanted like neighbours)
ABMFC = {"small": (40, 1000, 1, 3), "large": (100, 8000, 2, 8)}

# Run in the subprocess (either version: only the public API both have).
KERNEL_SNIPPET = """
import json, sys, time
from schelling.lattice import Lattice
rule, L, rho, attempts = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
lat = Lattice(L, rule=rule)
lat.simulate(rho, 0.01, seed=0, record_every=0.01)  # load the kernels
t_max = attempts / (L * L)
cpu = time.process_time()
ens = lat.simulate(rho, t_max, seed=0, record_every=t_max)
cpu = time.process_time() - cpu
frozen = bool(ens.data["frozen"].values[0])
done = (float(ens.data["t_frozen"].values[0]) if frozen else t_max) * L * L
print(json.dumps({"attempts": done, "cpu_seconds": cpu, "frozen": frozen,
                  "accepted": float(ens.data["accepted"].values[0, -1])}))
"""

# Where the whole command's time goes (this version: the path the command takes without --out),
# piece by piece in one fresh process, CPU and wall.
PIECES_SNIPPET = """
import json, time
marks = [("start", time.process_time(), time.perf_counter())]
def mark(name):
    marks.append((name, time.process_time(), time.perf_counter()))
import numpy
mark("importing numpy")
import schelling.cli.lattice_commands
from schelling.lattice import Lattice, stochastic
mark("importing the command and the lattice (numba)")
lat = Lattice(1000)
run = stochastic.LatticeRun(lat).start(0.3, 1, 0)
mark("building the city (and numba's first call)")
run.advance(200 * lat.n_sites)
mark("the kernel, 2e8 attempts")
obs = run.observe()
mark("x, s, unhappy at the end")
print(json.dumps({name: {"cpu_seconds": c - marks[k][1], "wall_seconds": w - marks[k][2]}
                  for k, (name, c, w) in enumerate(marks[1:])}))
"""

CLASSIC_SNIPPET = """
import json, statistics, sys, time
from schelling.lattice import Lattice
L, agents, radius, wanted, repeats, lean = (int(a) for a in sys.argv[1:7])
rho = 1 - agents / (L * L)
def make():
    return Lattice(L, rule="classic", radius=radius, wanted_count=wanted, boundary="free")
make().simulate(rho, 2, seed=0, record_every=2)  # load the kernels
times, unhappy = [], []
for seed in range(1, repeats + 1):
    start = time.perf_counter()
    if lean:
        run = make().run().start(rho, seed)
        run.advance(20)
        u = run.unhappy
    else:
        ens = make().simulate(rho, 20, seed=seed, record_every=20)
        u = float(ens.data["unhappy"].values[0, -1])
    times.append(time.perf_counter() - start)
    unhappy.append(u)
print(json.dumps({"median_seconds": statistics.median(times), "min_seconds": min(times),
                  "unhappy_mean": statistics.fmean(unhappy)}))
"""


def _env(src: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(src)
    return env


def _run_json(src: Path, snippet: str, *args: object) -> dict:
    proc = subprocess.run([sys.executable, "-c", snippet, *map(str, args)], env=_env(src),
                          capture_output=True, text=True, check=False)
    if proc.returncode:
        sys.exit(f"benchmark subprocess failed ({src}):\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def whole_command(src: Path) -> dict:
    """Wall and CPU time of the whole ``schelling simulate lattice`` process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "schelling.cli", *COMMAND], env=_env(src),
                          capture_output=True, text=True, check=False)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode:
        sys.exit(f"the command failed ({src}):\n{proc.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall_seconds": wall, "cpu_seconds": cpu,
            "attempts_per_wall_second": COMMAND_ATTEMPTS / wall,
            "attempts_per_cpu_second": COMMAND_ATTEMPTS / cpu, "summary": proc.stdout.strip()}


def _commit(folder: Path) -> str | None:
    """The git commit of the checkout holding ``folder``, if it is one."""
    proc = subprocess.run(["git", "-C", str(folder), "rev-parse", "--short", "HEAD"],
                          capture_output=True, text=True, check=False)
    return proc.stdout.strip() or None


def _best(rows: list[dict], key: str) -> dict:
    return min(rows, key=lambda r: r[key])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--baseline", type=Path, default=None,
                        help="the src folder of the version to compare with")
    parser.add_argument("--baseline-commit", default=None,
                        help="the commit the baseline was checked out at (for the record; "
                             "found by git when the baseline is a checkout)")
    parser.add_argument("--quick", action="store_true", help="fewer attempts and repeats")
    parser.add_argument("--repeats", type=int, default=None,
                        help="runs of the whole command per version (default 3; quick 1)")
    args = parser.parse_args()
    _machine.start()
    versions = {"this": SRC}
    if args.baseline is not None:
        if not (args.baseline / "schelling" / "lattice").is_dir():
            sys.exit(f"--baseline must be a src folder holding schelling/; got {args.baseline}")
        versions = {"baseline": args.baseline.resolve(), "this": SRC}
    attempts = 5e6 if args.quick else 3e7
    repeats = args.repeats or (1 if args.quick else 3)
    classic_repeats = 5 if args.quick else 20

    # where each version came from, without the machine's paths
    out: dict = {"versions": {"this": "src/ of this checkout", **(
        {"baseline": f"--baseline {args.baseline.name}/ (a checkout's src/)"}
        if args.baseline is not None else {})}}
    if args.baseline is not None:
        out["baseline_commit"] = args.baseline_commit or _commit(args.baseline)
    # 1. the whole command (a first run per version fills numba's cache; not counted)
    for src in versions.values():
        whole_command(src)
    runs: dict[str, list[dict]] = {v: [] for v in versions}
    for _ in range(repeats):
        for name, src in versions.items():
            runs[name].append(whole_command(src))
    out["whole_command"] = {"command": "schelling " + " ".join(COMMAND),
                            "attempts": COMMAND_ATTEMPTS,
                            **{name: {"runs": rows, "best_wall": _best(rows, "wall_seconds"),
                                      "best_cpu": _best(rows, "cpu_seconds")}
                               for name, rows in runs.items()}}
    pieces = [_run_json(SRC, PIECES_SNIPPET) for _ in range(repeats)]
    out["whole_command"]["this_pieces"] = {  # the run with the least kernel CPU time
        "note": "one fresh process of this version, the command's path without --out",
        **min(pieces, key=lambda p: p["the kernel, 2e8 attempts"]["cpu_seconds"])}
    # 2. the kernel
    cases = [("twin", L, rho) for L in (100, 1000) for rho in (0.1, 0.2, 0.3)]
    cases += [("gauvin", L, 0.2) for L in (100, 1000)]
    kernel = []
    for rule, L, rho in cases:
        row = {"rule": rule, "L": L, "rho": rho}
        for name, src in versions.items():
            r = _run_json(src, KERNEL_SNIPPET, rule, L, rho, attempts)
            row[name] = {**r, "attempts_per_cpu_second": r["attempts"] / r["cpu_seconds"]}
        kernel.append(row)
    out["kernel"] = kernel
    # 3. the classic rule on the ABMFrameworksComparison protocol
    classic = []
    for size, (L, agents, radius, wanted) in ABMFC.items():
        row = {"protocol": size, "L": L, "agents": agents, "radius": radius,
               "wanted_count": wanted, "steps": 20, "repeats": classic_repeats}
        for name, src in versions.items():
            row[name] = _run_json(src, CLASSIC_SNIPPET, L, agents, radius, wanted,
                                  classic_repeats, 0)
        row["this_lean"] = _run_json(SRC, CLASSIC_SNIPPET, L, agents, radius, wanted,
                                     classic_repeats, 1)
        classic.append(row)
    out["classic_abmfc"] = classic
    out["machine"] = _machine.describe()
    _print(out, list(versions))
    path = HERE / "results" / "bench_lattice.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2))
    print(f"\nwritten to {path}")


def _ratio(row: dict, key: str, names: list[str], higher_is_better: bool = True) -> str:
    if len(names) < 2:
        return ""
    a, b = row[names[0]][key], row[names[1]][key]
    return f"{(b / a if higher_is_better else a / b):8.2f}x"


def _print(out: dict, names: list[str]) -> None:
    head = "  ".join(f"{n:>12}" for n in names) + ("     ratio" if len(names) > 1 else "")
    w = out["whole_command"]
    print(f"\n1. the whole command, {w['command']} ({w['attempts']:.0e} attempts; best of "
          f"{len(w[names[0]]['runs'])} runs)")
    print(f"{'':>26} {head}")
    for label, best, key in (("attempts / wall second", "best_wall", "attempts_per_wall_second"),
                             ("attempts / CPU second", "best_cpu", "attempts_per_cpu_second")):
        vals = [w[n][best][key] for n in names]
        ratio = f"{vals[-1] / vals[0]:8.2f}x" if len(vals) > 1 else ""
        print(f"{label:>26} " + "  ".join(f"{v:>12.3g}" for v in vals) + f"  {ratio}")
    for label, best, key in (("wall seconds", "best_wall", "wall_seconds"),
                             ("CPU seconds", "best_cpu", "cpu_seconds")):
        print(f"{label:>26} " + "  ".join(f"{w[n][best][key]:>12.2f}" for n in names))
    pieces = {k: v for k, v in w.get("this_pieces", {}).items() if k != "note"}
    if pieces:
        print(f"\n{'where the time goes (this)':>52}   CPU s   wall s")
        for name, p in pieces.items():
            print(f"{name:>52}  {p['cpu_seconds']:6.3f}  {p['wall_seconds']:7.3f}")
    print("\n2. the kernel: attempted moves per CPU second (records at the ends only)")
    print(f"{'rule':>7} {'L':>5} {'rho':>5} {head}   frozen accepted")
    for r in out["kernel"]:
        vals = "  ".join(f"{r[n]['attempts_per_cpu_second']:>12.3g}" for n in names)
        last = r[names[-1]]
        print(f"{r['rule']:>7} {r['L']:>5} {r['rho']:>5} {vals}  "
              f"{_ratio(r, 'attempts_per_cpu_second', names)} {last['frozen']!s:>6} "
              f"{last['accepted']:8.4f}")
    print("\n3. classic rule, ABMFrameworksComparison protocol: construction + 20 sweeps, "
          "median ms")
    print(f"{'protocol':>8} {head}   lean path (LatticeRun)   unhappy after 20")
    for r in out["classic_abmfc"]:
        vals = "  ".join(f"{1e3 * r[n]['median_seconds']:>12.3f}" for n in names)
        print(f"{r['protocol']:>8} {vals}  {_ratio(r, 'median_seconds', names, False)} "
              f"{1e3 * r['this_lean']['median_seconds']:>12.3f}"
              f"{r[names[-1]]['unhappy_mean']:>21.4f}")


if __name__ == "__main__":
    main()
