"""Below the jamming point: how the chance that a finite city unjams falls with its size N.

At a fixed distance delta = rho - rho_c < 0 below the jamming point of eq. (2) (K = 9, T = 3),
a finite city of Model A either unjams (a fluctuation carries it past the bottleneck) or is
absorbed for good (docs/finite-cities.md). Two laws for P_unjam(N) at fixed delta are compared,
by binomial maximum likelihood on the counts of cities that unjam:

- **activation**, an escape over a barrier that grows like N: ``P = A_delta exp(-c_delta N)``,
  with A and c free at every delta (:func:`p_activation`);
- **the Gaussian tail** of the finite-size transition in u = delta N^(1/2), whose width w is
  constant in u and whose midpoint moves like N^(-2/3) in rho:
  ``P = Phi((delta N^(1/2) - a N^(-1/6)) / w)``, with w and a shared by every delta
  (:func:`p_tail`).

The declared grid (:func:`grid`) is one sweep of the kind ``wellmixed.unjamming`` per
(delta, N), with the engine pinned in the recipe, run (resumably) by :func:`compute`.
:func:`summarise` reduces the stored cities to counts per (delta, N) (the shipped
``docs/data/activation.json``); :func:`analysis` fits both laws to those counts and compares
them; :func:`markdown` writes the tables.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SchellingError
from ..seeds import SeedLike, resolve_seed
from ..wellmixed.stochastic import agents_per_type

__all__ = [
    "ENGINE", "FULL", "QUICK", "RHO_C_K9_T3", "SEED", "Fit", "Point", "analysis", "compare",
    "compute", "fit_activation", "fit_tail", "grid", "load_summary", "markdown", "matched_N",
    "p_activation", "p_tail", "page_table", "save_summary", "summarise",
]

#: rho_c for K = 9, T = 3, by bisection on eq. (2) to a bracket of 7.5e-10
#: (:func:`schelling.wellmixed.jamming.jamming_point`).
RHO_C_K9_T3 = 0.07961448468
K, T = 9, 3
T_MAX = 1e4
#: The engine every city of the study is drawn with (pinned: each engine draws its own cities
#: from one seed, see :func:`schelling.wellmixed.stochastic.simulate`).
ENGINE = "rejection-free"
SEED = 20261224
#: where the summary of the full run ships
DATA = Path("docs") / "data" / "activation.json"


@dataclass(frozen=True)
class Point:
    """One point of the grid: ``replicates`` cities of N patches at rho = rho_c + delta."""

    delta: float
    N: int
    replicates: int

    def key(self) -> str:
        return f"d{self.delta:+.4f}_N{self.N}"


def matched_N(target: float, delta: float, rho_c: float = RHO_C_K9_T3, *,
              spread: float = 0.04) -> int:
    """The city size within ``spread`` of ``target`` whose realised vacancy density
    1 - 2 round((1 - rho)/2 N K)/(N K) lies closest to rho_c + delta (at N = 100 the
    realised density moves in steps of 2/(N K) = 2.2e-3, comparable to delta itself)."""
    lo, hi = max(2, math.floor(target * (1 - spread))), math.ceil(target * (1 + spread))
    rho = rho_c + delta

    def miss(N: int) -> float:
        return abs(1.0 - 2.0 * agents_per_type(N, K, rho) / (N * K) - rho)

    return min(range(lo, hi + 1), key=lambda N: (miss(N), abs(N - target)))


def _line(delta: float, N_min: float, N_max: float, planned: Sequence[int]) -> list[Point]:
    targets = np.geomspace(N_min, N_max, len(planned))
    return [Point(delta, matched_N(float(n), delta), int(r)) for n, r in zip(targets, planned)]


#: The full grid: three distances below rho_c, each over a factor 32 in N (1.5 decades),
#: 7 sizes each. Cities per point: planned (from the probit law of docs/finite-cities.md,
#: w = 0.105 and midpoint 0.17 N^(-2/3) in rho) to expect at least ~15 cities that unjam
#: where P_unjam > 1e-3, between 3000 and 12000 per point. The plan sets only the counts;
#: the analysis never uses it.
FULL: tuple[Point, ...] = (
    *_line(-0.006, 100, 3200, (3000, 3000, 3000, 3000, 3000, 7000, 12000)),
    *_line(-0.004, 200, 6400, (3000, 3000, 3000, 3000, 3000, 4000, 12000)),
    *_line(-0.0025, 500, 16500, (3000, 3000, 3000, 3000, 3000, 4000, 12000)),
)
#: A small grid with the same structure (under two minutes on two cores).
QUICK: tuple[Point, ...] = (
    *_line(-0.006, 100, 1000, (300, 300, 300)),
    *_line(-0.004, 200, 2000, (300, 300, 300)),
)


def _points(quick: bool, points: Sequence[Point] | None) -> tuple[Point, ...]:
    chosen = tuple(points) if points is not None else (QUICK if quick else FULL)
    if not chosen:
        raise SchellingError("the grid needs at least one point")
    for p in chosen:
        if not isinstance(p, Point):
            raise SchellingError(f"grid points must be Point(delta, N, replicates); got {p!r}")
        if not (-RHO_C_K9_T3 < p.delta < 0):
            raise SchellingError(f"delta must lie in (-rho_c, 0) (below the jamming point); "
                                 f"got delta={p.delta}")
        if isinstance(p.N, bool) or not isinstance(p.N, int) or p.N < 2:
            raise SchellingError(f"N must be an integer >= 2; got N={p.N!r}")
        if isinstance(p.replicates, bool) or not isinstance(p.replicates, int) \
                or p.replicates < 1:
            raise SchellingError(f"replicates must be a positive integer; got {p.replicates!r}")
    if len({(p.delta, p.N) for p in chosen}) != len(chosen):
        raise SchellingError("the grid repeats a (delta, N) point")
    return chosen


def grid(*, quick: bool = False, seed: SeedLike = SEED, engine: str = ENGINE,
         points: Sequence[Point] | None = None) -> dict[str, Any]:
    """The declared grid: one :class:`~schelling.sweep.SweepSpec` of the kind
    ``wellmixed.unjamming`` per (delta, N), keyed by :meth:`Point.key` (the sub-folder it runs
    into). Every sweep has the same seed (each city's seed is drawn from it, its parameters and
    its replicate number), ``predict=False`` (no eq. (2) integration), t_max = 1e4 and the
    engine pinned in its fixed parameters, so the recipe records it."""
    from ..sweep import SweepSpec

    seed = resolve_seed(seed)
    out = {}
    for p in _points(quick, points):
        data = {"sweep": {"kind": "wellmixed.unjamming", "replicates": p.replicates,
                          "seed": seed, "name": f"activation below rho_c, {p.key()}"},
                "fixed": {"K": K, "T": T, "N": p.N, "t_max": T_MAX, "predict": False,
                          "engine": engine},
                "grid": {"rho": [round(RHO_C_K9_T3 + p.delta, 12)]}}
        out[p.key()] = SweepSpec.from_dict(data)
    return out


def compute(out: str | Path, *, quick: bool = False, seed: SeedLike = SEED,
            engine: str = ENGINE, points: Sequence[Point] | None = None,
            workers: int | None = 2, progress: bool | None = None) -> dict[str, Any]:
    """Run (or resume) every sweep of :func:`grid` into ``out/<key>`` and return
    :func:`summarise` of the folder. A rerun skips every city already stored; a grid with
    more replicates at a point extends it (the first cities are the same)."""
    from ..sweep import run

    root = Path(out)
    specs = grid(quick=quick, seed=seed, engine=engine, points=points)
    for key, spec in specs.items():
        status = run(spec, root / key, workers=workers, progress=progress)
        if status.failed:
            raise SchellingError(f"{status.failed} cities of {root / key} failed; see "
                                 "`schelling sweep status` there")
    return summarise(root, keys=list(specs))


def summarise(out: str | Path, keys: Sequence[str] | None = None) -> dict[str, Any]:
    """Counts per (delta, N) from the sweep folders under ``out``: cities, unjammed, absorbed,
    undecided (still jammed at t_max), the realised vacancy density, the median unjamming time
    of the cities that unjam and the median absorption time; with the recipe's engine, seed,
    t_max, criterion and the package version that ran the cities."""
    from ..sweep.collection import build

    root = Path(out)
    keys = sorted(p.name for p in root.iterdir() if (p / "sweep.json").exists()) \
        if keys is None else list(keys)
    if not keys:
        raise SchellingError(f"no sweep folder under {root}")
    rows, meta = [], set()
    versions: set[str] = set()
    for key in keys:
        table, _, prov = build(root / key)
        sweep = prov["sweep"]
        fixed = sweep["fixed"]
        done = table[table["status"] == "done"]
        fate = done["fate"].astype(str).to_numpy()
        unj = done["unjamming_time"].to_numpy(dtype=float)[fate == "unjammed"]
        t_abs = done["absorption_time"].to_numpy(dtype=float)[fate == "absorbed"]
        rho = float(sweep["grid"]["rho"][0])
        rho_eff = np.unique(np.round(done["rho_effective"].to_numpy(dtype=float), 14))
        if rho_eff.size != 1:
            raise SchellingError(f"{root / key}: cities at one rho must share one rho_eff")
        rows.append({
            "delta": round(rho - RHO_C_K9_T3, 10), "N": int(fixed["N"]), "rho": rho,
            "rho_effective": float(rho_eff[0]),
            "delta_effective": float(rho_eff[0]) - RHO_C_K9_T3,
            "cities": int(len(done)), "unjammed": int((fate == "unjammed").sum()),
            "absorbed": int((fate == "absorbed").sum()),
            "undecided": int((fate == "jammed").sum()),
            "failed": int(len(table) - len(done)),
            "median_unjamming_time": float(np.median(unj)) if unj.size else None,
            "median_absorption_time": float(np.median(t_abs)) if t_abs.size else None,
        })
        meta.add(json.dumps({"engine": fixed.get("engine", "auto"), "seed": sweep["sweep"]["seed"],
                             "t_max": float(fixed["t_max"]), "K": fixed.get("K", K),
                             "T": fixed.get("T", T), "predict": fixed.get("predict", True),
                             "criterion": {k: fixed.get(k, d) for k, d in
                                           (("lower", 0.25), ("upper", 0.40),
                                            ("settled", 0.10))}}, sort_keys=True))
        versions.update(prov["task_versions"])
    if len(meta) != 1:
        raise SchellingError(f"the sweeps under {root} differ in engine, seed or t_max")
    rows.sort(key=lambda r: (r["delta"], r["N"]))
    return {"study": "activation below rho_c", "rho_c": RHO_C_K9_T3, **json.loads(meta.pop()),
            "schelling_version": sorted(versions),
            "recipe": "schelling.studies.activation.compute(out, seed=SEED, engine=ENGINE)",
            "points": rows}


def save_summary(summary: dict[str, Any], path: str | Path) -> Path:
    """Write the summary as JSON (sorted keys, one point a line)."""
    path = Path(path)
    head = {k: v for k, v in summary.items() if k != "points"}
    lines = [json.dumps(r, sort_keys=True) for r in summary["points"]]
    text = json.dumps(head, sort_keys=True, indent=1)[:-2] + ',\n "points": [\n  ' + \
        ",\n  ".join(lines) + "\n ]\n}\n"
    json.loads(text)  # the file must read back
    path.write_text(text, encoding="utf-8")
    return path


def load_summary(path: str | Path) -> dict[str, Any]:
    """Read a summary written by :func:`save_summary`."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise SchellingError(f"cannot read the activation summary {path}: {exc}") from None
    if "points" not in data:
        raise SchellingError(f"{path} is not an activation summary (no 'points')")
    return data
