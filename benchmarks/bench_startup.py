"""Whole commands from the shell prompt: the start-up of the command line, and the jamming
point's commands (``--set jamming``: ``schelling jamming`` at K = 9 and at K = 30; ``--set
diagram``: the (K, T) phase diagram to 1e-9 on two workers, once, no warm-up).

Each command is run as a fresh process in a fresh working directory, ``--repeats`` times after
one warm-up run (which fills the byte-code and numba caches), in the way of hyperfine; the
median wall time is reported.
With ``--baseline REF`` the same commands also run against the package as it was at the git
commit REF (its ``src`` exported to a temporary directory and put first on ``PYTHONPATH``),
interleaved run by run with the current tree, so that both see the same load on a shared
machine and the ratio is fair.

    python benchmarks/bench_startup.py [--repeats 11] [--baseline 0de951b]
    python benchmarks/bench_startup.py --set jamming --repeats 3 --baseline 0816dc3

Prints a table and writes benchmarks/results/startup.json (``--set jamming``:
jamming_commands.json; ``--set diagram``: phase_diagram_command.json).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from io import BytesIO
from pathlib import Path

import _machine

ROOT = Path(__file__).resolve().parents[1]

COMMANDS: dict[str, list[str]] = {
    "--version": ["--version"],
    "--help": ["--help"],
    "simulate wellmixed --t-max 1": ["simulate", "wellmixed", "--N", "1000", "--K", "9",
                                     "--T", "3", "--rho", "0.1", "--t-max", "1",
                                     "--seed", "1"],
    "jamming --help": ["jamming", "--help"],
}
JAMMING: dict[str, list[str]] = {
    "jamming --K 9 --T 3": ["jamming", "--K", "9", "--T", "3"],
    "jamming --K 30 --T 10 --no-eigen": ["jamming", "--K", "30", "--T", "10", "--no-eigen"],
}
DIAGRAM: dict[str, list[str]] = {
    "phase-diagram --K-max 30 --tol 1e-9 --workers 2": [
        "phase-diagram", "--K-max", "30", "--tol", "1e-9", "--method", "stiff",
        "--workers", "2"],
}
#: name -> (commands, results file, warm-up run first)
SETS = {"startup": (COMMANDS, "startup.json", True),
        "jamming": (JAMMING, "jamming_commands.json", True),
        "diagram": (DIAGRAM, "phase_diagram_command.json", False)}


def _export(ref: str, into: Path) -> Path:
    """The ``src`` tree of git commit ``ref``, written under ``into``."""
    blob = subprocess.run(["git", "-C", str(ROOT), "archive", ref, "src"], check=True,
                          capture_output=True).stdout
    with tarfile.open(fileobj=BytesIO(blob)) as tar:
        tar.extractall(into, filter="data")
    return into / "src"


def _run(args: list[str], src: Path) -> tuple[float, float]:
    """(wall time, CPU time: user + system, its worker processes included) of one fresh
    process running the command, in a fresh working directory (a store it writes is new)."""
    env = {**os.environ, "PYTHONPATH": str(src)}
    with tempfile.TemporaryDirectory(prefix="schelling-bench-") as cwd:
        start = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-m", "schelling.cli", *args], env=env,
                                cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - start
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise RuntimeError(f"{args} failed with status {proc.returncode}")
    return wall, usage.ru_utime + usage.ru_stime


def _which(src: Path) -> str:
    env = {**os.environ, "PYTHONPATH": str(src)}
    return subprocess.run([sys.executable, "-c", "import schelling; print(schelling.__file__)"],
                          env=env, check=True, capture_output=True, text=True).stdout.strip()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=11)
    ap.add_argument("--baseline", default=None, help="git commit to compare with")
    ap.add_argument("--set", choices=tuple(SETS), default="startup", dest="which")
    ap.add_argument("--out", default=None)
    opts = ap.parse_args()
    commands, filename, warm_up = SETS[opts.which]
    opts.out = opts.out or str(ROOT / "benchmarks" / "results" / filename)
    _machine.start()

    trees = {"current": ROOT / "src"}
    with tempfile.TemporaryDirectory() as tmp:
        if opts.baseline:
            trees["baseline"] = _export(opts.baseline, Path(tmp))
        for name, src in trees.items():  # each run imports the tree it is meant to
            assert _which(src).startswith(str(src)), (name, _which(src))
        wall: dict[str, dict[str, list[float]]] = {t: {c: [] for c in commands} for t in trees}
        cpu: dict[str, dict[str, list[float]]] = {t: {c: [] for c in commands} for t in trees}
        for label, args in commands.items():
            for src in trees.values():
                if warm_up:
                    _run(args, src)  # warm-up: byte-code and numba caches
            for _ in range(opts.repeats):
                for tree, src in trees.items():
                    w, c = _run(args, src)
                    wall[tree][label].append(w)
                    cpu[tree][label].append(c)

    rows = []
    print(f"{'command':30s}" + "".join(f"{t + ' wall/cpu (s)':>26s}" for t in trees)
          + ("  ratio wall/cpu" if len(trees) > 1 else ""))
    for label in commands:
        mw = {t: statistics.median(wall[t][label]) for t in trees}
        mc = {t: statistics.median(cpu[t][label]) for t in trees}
        row: dict = {"command": "schelling " + label, "argv": commands[label]}
        for t in trees:
            row.update({f"{t}_wall_median_s": mw[t], f"{t}_cpu_median_s": mc[t],
                        f"{t}_wall_runs_s": wall[t][label], f"{t}_cpu_runs_s": cpu[t][label]})
        line = f"{label:30s}" + "".join(f"{mw[t]:16.3f} / {mc[t]:6.3f}" for t in trees)
        if "baseline" in trees:
            row["speedup_wall"] = mw["baseline"] / mw["current"]
            row["speedup_cpu"] = mc["baseline"] / mc["current"]
            line += f"{row['speedup_wall']:9.2f} / {row['speedup_cpu']:.2f}"
        rows.append(row)
        print(line)
    load = os.getloadavg()
    result = {
        "benchmark": f"whole commands, set {opts.which!r} (fresh process; median wall and CPU "
                     "time, user + system, of the process and its waited-for children)",
        "set": opts.which,
        "repeats": opts.repeats, "baseline": opts.baseline,
        "machine": {**_machine.describe(),
                    "note": "cores shared with other jobs: wall times grow with the load, CPU "
                            "times less so; runs interleaved current/baseline"},
        "rows": rows,
    }
    print(f"load average {load[0]:.1f} on {os.cpu_count()} cores")
    out = Path(opts.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"written to {out}")


if __name__ == "__main__":
    main()
