"""How long ``schelling reproduce`` takes: the whole command, in a fresh process.

Runs ``schelling reproduce --quick --json`` (and, with ``--full``, the full settings too) into
a temporary folder (``--force``: nothing reused), timing the wall clock and the CPU time of the
process and its workers. The figures run on the command's default workers (two local
processes on a 2-core machine), so the wall time is what a user waits for.

Prints a table and writes benchmarks/results/reproduce.json.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import _machine


def run(quick: bool) -> dict:
    """Wall and CPU seconds of one ``schelling reproduce`` into a fresh folder."""
    with tempfile.TemporaryDirectory() as out:
        argv = [sys.executable, "-m", "schelling.cli", "reproduce", "--out", out, "--force",
                "--json", *(["--quick"] if quick else [])]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        proc = subprocess.run(argv, capture_output=True, text=True, check=False)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode:
        sys.exit(f"schelling reproduce failed:\n{proc.stderr[-2000:]}")
    report = json.loads(proc.stdout)
    figures = {name: f.get("seconds") for name, f in report.get("figures", {}).items()}
    return {"settings": "quick" if quick else "full", "wall_seconds": wall,
            "command_seconds": report.get("seconds"),
            "cpu_seconds": (after.ru_utime - before.ru_utime)
            + (after.ru_stime - before.ru_stime), "figure_seconds": figures}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true",
                        help="also time the full settings (several minutes)")
    args = parser.parse_args()
    _machine.start()
    rows = [run(quick=True)] + ([run(quick=False)] if args.full else [])
    print(f"{'settings':>8} {'wall s':>8} {'CPU s':>8}")
    for r in rows:
        print(f"{r['settings']:>8} {r['wall_seconds']:8.1f} {r['cpu_seconds']:8.1f}")
    out = Path(__file__).parent / "results" / "reproduce.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"benchmark": "schelling reproduce, whole command, fresh folder",
                               "machine": _machine.describe(), "rows": rows}, indent=2) + "\n")
    print(f"written to {out}")


if __name__ == "__main__":
    main()
