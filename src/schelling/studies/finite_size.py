"""Beyond the paper: finite size at the paper's rho = 0.08 (K = 9, T = 3), N = 10^3 ... 2.56e5.

The paper (Fig. 2 and its Discussion) says the effect of finite size is "mainly limited to
fluctuations in timing" and is "reduced in larger system sizes". At rho = 0.08, just above
rho_c, each row of :data:`ROWS` runs ``runs`` random cities of N patches to t = 5000
(:func:`schelling.wellmixed.unjamming.follow_city`, one city a task of the sweep kind
``wellmixed.unjamming``, the engine pinned: :data:`ENGINE`), and counts the cities still
jammed (not yet unjammed: x below 1/4, the trigger re-armed above 0.40) at t = 2000 and 5000,
the cities absorbed (no move possible: :func:`schelling.wellmixed.unjamming.movable`), and the
distribution of the unjamming times.

:func:`compute` runs the rows (one resumable sweep a row) and returns the summary
that ships as ``docs/data/finite-size.json`` (:data:`DATA`); :func:`page_table` makes the
table of docs/going-further.md from it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

#: (N, cities) of each row.
ROWS: tuple[tuple[int, int], ...] = ((1000, 400), (4000, 200), (16000, 100), (64000, 50),
                                     (256000, 25))
QUICK_ROWS: tuple[tuple[int, int], ...] = ((1000, 40), (4000, 20))
K, T, RHO, T_MAX = 9, 3, 0.08, 5000.0
#: The times at which the jammed fraction is read.
TIMES: tuple[float, ...] = (2000.0, 5000.0)
SEED = 2012
#: Every city is drawn by this engine (each engine draws its own cities from one seed).
ENGINE = "rejection-free"
DATA = Path("docs") / "data" / "finite-size.json"
#: Rows of at most this many cities are shown as counts, not fractions.
COUNT_ROWS = 25


def grid(quick: bool = False) -> list[Any]:
    """One sweep of the kind ``wellmixed.unjamming`` per row: ``runs`` cities of N patches
    at rho = 0.08, each followed to t = 5000 (or until it is absorbed, or has unjammed and
    settled), the engine pinned in the recipe, no eq. (2) integration."""
    from ..sweep import SweepSpec
    from . import kinds  # noqa: F401  (registers wellmixed.unjamming)

    return [SweepSpec.from_dict({
        "sweep": {"kind": "wellmixed.unjamming", "replicates": runs, "seed": SEED,
                  "name": f"N{N}"},
        "fixed": {"K": K, "T": T, "N": N, "rho": RHO, "t_max": T_MAX, "predict": False,
                  "engine": ENGINE}}) for N, runs in (QUICK_ROWS if quick else ROWS)]


def compute(*, quick: bool = False, out: str | Path | None = None,
            workers: int | None = None, progress: bool | None = None) -> dict[str, Any]:
    """Run (or resume, from the sweep folders under ``out``) every row and return the
    summary: per row each city's unjamming time (None if it did not unjam) and fate."""
    from .. import __version__
    from . import _run_specs

    result = _run_specs("finite-size", grid(quick), out, workers, progress)
    rows = []
    for table in result.tables.values():
        table = table.sort_values("replicate")
        tau = table["unjamming_time"].to_numpy(dtype=float)
        rows.append({"N": int(table["N"].iloc[0]), "runs": len(table),
                     "unjamming_time": [float(t) if math.isfinite(t) else None for t in tau],
                     "fate": [str(f) for f in table["fate"]]})
    return {"provenance": {"model": "wellmixed.unjamming", "K": K, "T": T, "rho": RHO,
                           "t_max": T_MAX, "seed": SEED, "engine": ENGINE,
                           "schelling_version": __version__,
                           "unjammed": "x below 0.25 (re-armed above 0.40), "
                                       "schelling.wellmixed.unjamming.follow_city"},
            "quick": quick, "rows": rows}


def _fraction(k: int, n: int) -> str:
    if n <= COUNT_ROWS:
        return f"{k} of {n}"
    p = k / n
    return f"{p:.2f} ± {math.sqrt(p * (1 - p) / n):.2f}"


def table_rows(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """Per row: the cities still jammed at each of :data:`TIMES`, the absorbed ones, and the
    median (10 %, 90 %) of the unjamming times of those that unjammed."""
    out = []
    for r in summary["rows"]:
        tau = np.array([math.inf if t is None else t for t in r["unjamming_time"]])
        unj = tau[np.isfinite(tau)]
        q = np.percentile(unj, [50, 10, 90]) if unj.size else [math.nan] * 3
        out.append({"N": r["N"], "runs": r["runs"],
                    **{f"jammed_{t:g}": int(np.sum(~(tau <= t))) for t in TIMES},
                    "absorbed": sum(f == "absorbed" for f in r["fate"]),
                    "median": float(q[0]), "p10": float(q[1]), "p90": float(q[2])})
    return out


def markdown(summary: dict[str, Any]) -> str:
    head = ("| N | runs | " + " | ".join(f"still jammed at t = {t:g}" for t in TIMES)
            + " | absorbed by t = 5000 | unjamming time: median (10 %–90 %) |")
    lines = [head, "|---" * (4 + len(TIMES)) + "|"]
    for r in table_rows(summary):
        n = r["runs"]
        cells = [f"{r['N']:,}".replace(",", " "), str(n),
                 *(_fraction(r[f"jammed_{t:g}"], n) for t in TIMES),
                 _fraction(r["absorbed"], n),
                 f"{r['median']:.0f} ({r['p10']:.0f}–{r['p90']:.0f})"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def save(summary: dict[str, Any], path: str | Path = DATA) -> Path:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    return out


def load(path: str | Path = DATA) -> dict[str, Any]:
    return json.loads(Path(path).read_text(encoding="utf-8"))


def page_table(root: str | Path = ".") -> str:
    """docs/going-further.md's table, from the shipped summary under ``root``."""
    return markdown(load(Path(root) / DATA))
