"""Gauvin et al.'s frozen threshold T_f under the two readings of their destination rule.

Gauvin, Vannimenus & Nadal, Eur. Phys. J. B 70, 293 (2009), section 2: a randomly chosen agent
moves to "a vacancy where it would be satisfied"; their Table 1 gives T_f(rho), the tolerance
from which at least 95% of 100 runs (L = 50, free edges, Moore) do not freeze. Two readings,
both options of our ``gauvin`` preset (:class:`schelling.lattice.Lattice`, ``destination=``):

- ``"site"``: a step draws an agent and a site uniformly; the agent moves iff the site is a
  vacancy that satisfies it (one unit of time: L^2 steps);
- ``"choose"``: a step draws an agent uniformly, which moves to a vacancy drawn uniformly among
  those that satisfy it, if any (one unit: N_agents steps, one attempt per agent, their Monte
  Carlo step).

:func:`measure` runs, for each reading, at each of their nine densities and at the tolerances
around their T_f (their value, one and two steps below, one above: our T_f under the site
reading is at most one step below theirs), 100 runs from random cities, each followed to
t = 2000 and on to 8000 (the same run: the 8000 run passes through the 2000 one), and counts
the runs not frozen at each length. Run ``i`` at density rho starts from the random city of
replicate ``i`` of the seed (:meth:`schelling.lattice.LatticeRun.start`): both readings and
every tolerance start from the same 100 cities. :func:`markdown_tables` turns the result (the
JSON file ``docs/data/gauvin-destination.json``) into the docs page's tables, with 95% Wilson
intervals (:func:`schelling.studies.lattice_phases.wilson_interval`).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SchellingError
from ..lattice import Lattice
from ..progress import bar
from .lattice_phases import (
    GAUVIN_T_F,
    NOT_FROZEN_LEVEL,
    distinct_tolerances,
    wilson_interval,
)

READINGS: tuple[str, ...] = ("site", "choose")
#: The densities of their Table 1.
RHOS: tuple[float, ...] = tuple(GAUVIN_T_F)
#: Run lengths: today's (the phase diagram's) and four times longer.
T_MAXES: tuple[float, ...] = (2000.0, 8000.0)
#: Steps of the distinct tolerances around their T_f: two below, one below, theirs, one above.
OFFSETS: tuple[int, ...] = (-2, -1, 0, 1)
DEFAULT_SEED = 2009
#: The shipped result.
DATA = Path("docs/data/gauvin-destination.json")


@dataclass(frozen=True)
class Settings:
    """What :func:`measure` runs: readings x rhos x (their T_f + offsets), ``runs`` a point,
    each followed through ``t_maxes``; ``L``, free edges, Moore (their lattice)."""

    readings: tuple[str, ...] = READINGS
    rhos: tuple[float, ...] = RHOS
    offsets: tuple[int, ...] = OFFSETS
    t_maxes: tuple[float, ...] = T_MAXES
    runs: int = 100
    L: int = 50
    boundary: str = "free"
    #: the runs are replicates first_run, ..., first_run + runs - 1 of the seed
    first_run: int = 0

    def validate(self) -> None:
        for r in self.readings:
            if r not in READINGS:
                raise SchellingError(f"a reading is 'site' or 'choose'; got {r!r}")
        for rho in self.rhos:
            if not any(math.isclose(rho, g) for g in GAUVIN_T_F):
                raise SchellingError(f"rho={rho} is not a density of their Table 1 "
                                     f"({', '.join(f'{g:g}' for g in GAUVIN_T_F)})")
        if not self.t_maxes or list(self.t_maxes) != sorted(set(self.t_maxes)) \
                or self.t_maxes[0] <= 0:
            raise SchellingError(f"t_maxes must be positive and increasing; got {self.t_maxes}")
        if isinstance(self.runs, bool) or not isinstance(self.runs, int) or self.runs < 1:
            raise SchellingError(f"runs must be a positive integer; got {self.runs!r}")

    def tolerances(self, rho: float) -> tuple[Fraction, ...]:
        """The scanned tolerances at rho: their T_f shifted by each offset (within [0, 1])."""
        grid = distinct_tolerances(8)
        theirs = Fraction(GAUVIN_T_F[_their_key(rho)])
        k = grid.index(theirs)
        return tuple(grid[k + o] for o in self.offsets if 0 <= k + o < len(grid))

    def lattice(self, reading: str, T: Fraction) -> Lattice:
        return Lattice(self.L, T=float(T), rule="gauvin", boundary=self.boundary,
                       destination=reading)  # type: ignore[arg-type]


def _their_key(rho: float) -> float:
    return next(g for g in GAUVIN_T_F if math.isclose(g, rho))


# ---- one run ----------------------------------------------------------------------------


def one_run(settings: Settings, reading: str, rho: float, T: Fraction, replicate: int,
            seed: int) -> dict[str, Any]:
    """Run ``replicate`` of ``seed`` at (rho, T) under ``reading`` through every t_max: whether
    it is frozen at each, when it froze, and s and x at each (the city's own values)."""
    run = settings.lattice(reading, T).run().start(rho, seed, replicate)
    frozen, s, x = [], [], []
    for t_end in settings.t_maxes:
        run.advance(round(t_end * run.steps_per_unit) - run.steps)
        frozen.append(bool(run.frozen))
        s.append(float(run.s))
        x.append(float(run.x))
    return {"reading": reading, "rho": float(rho), "T": str(T), "replicate": int(replicate),
            "t_max": [float(t) for t in settings.t_maxes], "frozen": frozen,
            "t_frozen": None if math.isnan(run.t_frozen) else run.t_frozen,
            "s": s, "x": x}


def _batch(args: tuple[Settings, str, float, str, Sequence[int], int]) -> list[dict[str, Any]]:
    settings, reading, rho, T, reps, seed = args
    return [one_run(settings, reading, rho, Fraction(T), r, seed) for r in reps]


def _key(row: Mapping[str, Any]) -> tuple[str, float, str, int]:
    return (str(row["reading"]), round(float(row["rho"]), 9), str(row["T"]),
            int(row["replicate"]))


def _tasks(settings: Settings, seed: int, done: set[tuple[str, float, str, int]],
           batch: int) -> list[tuple[Settings, str, float, str, list[int], int]]:
    out = []
    for reading in settings.readings:
        for rho in settings.rhos:
            for T in settings.tolerances(rho):
                todo = [r for r in range(settings.first_run,
                                         settings.first_run + settings.runs)
                        if (reading, round(float(rho), 9), str(T), r) not in done]
                for k in range(0, len(todo), batch):
                    out.append((settings, reading, float(rho), str(T), todo[k:k + batch], seed))
    return out


def _read_cache(path: Path, settings: Settings) -> list[dict[str, Any]]:
    if not path.exists():
        return []
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    return [r for r in rows if r["t_max"] == [float(t) for t in settings.t_maxes]]


def measure(settings: Settings = Settings(), *, seed: int = DEFAULT_SEED,
            cache: str | os.PathLike[str], workers: int = 1,
            progress: bool | None = None) -> list[dict[str, Any]]:
    """Run every run of ``settings`` (resumably: each finished run is appended to the JSON-lines
    file ``cache``, and a rerun skips those) and return them all (:func:`summarise` them).

    The same seed gives the same numbers whatever ``workers`` (each run draws from its own
    generator, ``replicate_rng(seed, replicate)``)."""
    settings.validate()
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SchellingError(f"seed must be a non-negative integer; got {seed!r}")
    path = Path(cache)
    path.parent.mkdir(parents=True, exist_ok=True)
    rows = _read_cache(path, settings)
    tasks = _tasks(settings, seed, {_key(r) for r in rows}, batch=5)
    from ..sweep.runners import map_calls

    with bar(total=sum(len(t[4]) for t in tasks), desc="gauvin destination", unit="runs",
             enabled=progress) as b, path.open("a") as sink:
        for _, chunk in map_calls(_batch, [{"args": t} for t in tasks], workers=workers):
            for row in chunk:
                sink.write(json.dumps(row) + "\n")
            sink.flush()
            rows += chunk
            b.update(len(chunk))
    return rows


# ---- the result ---------------------------------------------------------------------------


def summarise(rows: Sequence[Mapping[str, Any]], stages: Sequence[Settings], seed: int
              ) -> dict[str, Any]:
    """Counts of non-frozen runs and s per (reading, rho, T, t_max), with provenance: the
    ``stages`` are the settings the runs were made with (:func:`measure` calls)."""
    from .. import __version__

    groups: dict[tuple[str, float, str, float], dict[int, tuple[Mapping[str, Any], int]]] = {}
    for r in rows:
        for k, t_end in enumerate(r["t_max"]):
            key = (r["reading"], round(float(r["rho"]), 9), r["T"], float(t_end))
            runs = groups.setdefault(key, {})
            other = runs.get(r["replicate"])
            # a run made twice (to 2000, and to 8000 through 2000) must say the same at 2000
            if other is not None and (other[0]["frozen"][other[1]], other[0]["s"][other[1]]) \
                    != (r["frozen"][k], r["s"][k]):
                raise SchellingError(f"run {key}, replicate {r['replicate']}, differs between "
                                     f"two records of t={t_end}")
            runs[r["replicate"]] = (r, k)
    points = []
    for (reading, rho, T, t_end), by_rep in sorted(groups.items(), key=lambda kv: (
            kv[0][0], kv[0][1], Fraction(kv[0][2]), kv[0][3])):
        rks = list(by_rep.values())
        rs = [r for r, _ in rks]
        s = np.array([r["s"][k] for r, k in rks])
        points.append({"reading": reading, "rho": rho, "T": T, "t_max": t_end,
                       "runs": len(rs),
                       "not_frozen": int(sum(not r["frozen"][k] for r, k in rks)),
                       "s_mean": float(s.mean()),
                       "s_sem": float(s.std(ddof=1) / math.sqrt(s.size)) if s.size > 1
                       else None})
    t_frozen = [r["t_frozen"] for r in rows if r["t_frozen"] is not None]
    return {
        "provenance": {
            "model": "lattice", "rule": "gauvin", "schelling_version": __version__,
            "seed": int(seed),
            "stages": [{k: list(v) if isinstance(v, tuple) else v
                        for k, v in asdict(st).items()} for st in stages],
            "neighbourhood": "moore",
            "engine": {"site": "numba pairs (schelling.lattice._kernels.run_pairs)",
                       "choose": "numba choose (schelling.lattice._choose_kernels.run_choose)"},
            "time_unit": {"site": "L*L steps (each draws an agent's site and a site)",
                          "choose": "N_agents steps (each draws an agent: one attempt per "
                                    "agent)"},
            "cities": "run i at rho starts from replicate i's random city of the seed",
        },
        "points": points,
        "t_frozen_max": {reading: max((r["t_frozen"] for r in rows
                                       if r["reading"] == reading and r["t_frozen"] is not None),
                                      default=None) for reading in READINGS},
        "frozen_runs": len(t_frozen),
        "frozen_by_reading": {reading: sum(1 for r in rows if r["reading"] == reading
                                           and r["t_frozen"] is not None)
                              for reading in READINGS},
    }


def collect(caches: Sequence[str | os.PathLike[str]]) -> list[dict[str, Any]]:
    """The runs of several :func:`measure` caches, each run once (a run found in two caches
    must be the same run: same seed, same numbers)."""
    seen: dict[tuple[Any, ...], dict[str, Any]] = {}
    for cache in caches:
        for line in Path(cache).read_text().splitlines():
            if not line.strip():
                continue
            row = json.loads(line)
            key = (*_key(row), tuple(row["t_max"]))
            if key in seen and seen[key] != row:
                raise SchellingError(f"run {key} differs between caches")
            seen[key] = row
    return list(seen.values())


def write(result: Mapping[str, Any], path: str | os.PathLike[str]) -> Path:
    """Write :func:`measure`'s result as JSON (the shipped file: :data:`DATA`)."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1, sort_keys=True) + "\n")
    return out


def load(path: str | os.PathLike[str] = DATA) -> dict[str, Any]:
    return json.loads(Path(path).read_text())


# ---- the page's tables --------------------------------------------------------------------


def _frac(T: str) -> Fraction:
    return Fraction(T)


def threshold(points: Sequence[Mapping[str, Any]]) -> str:
    """T_f from the scanned tolerances of one (reading, rho, t_max), Gauvin et al.'s criterion:
    the smallest scanned tolerance from which on every scanned one has at least 95% of its runs
    not frozen. ``"<= a"`` if the lowest scanned one already does (T_f is a or below), ``"> b"``
    if the highest does not."""
    ps = sorted(points, key=lambda p: _frac(p["T"]))
    ok = [p["not_frozen"] >= NOT_FROZEN_LEVEL * p["runs"] for p in ps]
    k = next((k for k in range(len(ps)) if all(ok[k:])), None)
    if k is None:
        return f"> {ps[-1]['T']}"
    return f"<= {ps[0]['T']}" if k == 0 else ps[k]["T"]


def _cell(p: Mapping[str, Any] | None) -> str:
    if p is None:
        return ""
    lo, hi = wilson_interval(p["not_frozen"], p["runs"])
    return f"{p['not_frozen']}/{p['runs']} [{float(lo):.2f}, {float(hi):.2f}]"


def _columns(result: Mapping[str, Any]) -> list[tuple[str, float]]:
    have = {(p["reading"], p["t_max"]) for p in result["points"]}
    return sorted(have, key=lambda c: (READINGS.index(c[0]), c[1]))


def verdict(points: Sequence[Mapping[str, Any]], theirs: str) -> str:
    """Is their T_f allowed by these runs? Excluded if at the scanned tolerance just below
    theirs the 95% Wilson interval of the non-frozen fraction lies above 95% (T_f would then be
    lower), or at theirs it lies below 95% (higher); else allowed."""
    grid = distinct_tolerances(8)
    k = grid.index(Fraction(theirs))
    by = {_frac(p["T"]): p for p in points}
    below = by.get(grid[k - 1]) if k > 0 else None
    if below is not None and wilson_interval(below["not_frozen"], below["runs"])[0] \
            >= NOT_FROZEN_LEVEL:
        return "theirs excluded (lower)"
    at = by.get(grid[k])
    if at is not None and wilson_interval(at["not_frozen"], at["runs"])[1] < NOT_FROZEN_LEVEL:
        return "theirs excluded (higher)"
    return "theirs allowed"


def threshold_table(result: Mapping[str, Any]) -> str:
    """Markdown: per density, their T_f, ours under each reading and run length as far as the
    scanned tolerances tell (:func:`threshold`), and whether theirs is allowed
    (:func:`verdict`)."""
    cols = _columns(result)
    head = "| rho | theirs | " + " | ".join(f"{r}, t = {t:g}" for r, t in cols) + " |"
    lines = [head, "|---" * (2 + len(cols)) + "|"]
    for rho in sorted({p["rho"] for p in result["points"]}):
        their = GAUVIN_T_F[_their_key(rho)]
        cells = []
        for reading, t_end in cols:
            pts = [p for p in result["points"] if p["reading"] == reading
                   and math.isclose(p["rho"], rho) and p["t_max"] == t_end]
            cells.append(f"T_f {threshold(pts)}: {verdict(pts, their)}" if pts else "")
        lines.append(f"| {rho:g} | {their} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def counts_table(result: Mapping[str, Any]) -> str:
    """Markdown: per (rho, T), the runs not frozen with 95% Wilson intervals, and <s> of all the
    runs of the point at the end of each run length."""
    cols = _columns(result)
    by = {(p["reading"], round(p["rho"], 9), p["T"], p["t_max"]): p for p in result["points"]}
    head = ("| rho | T | " + " | ".join(f"{r}, t = {t:g}" for r, t in cols)
            + " | <s>: " + ", ".join(f"{r} {t:g}" for r, t in cols) + " |")
    lines = [head, "|---" * (3 + len(cols)) + "|"]
    keys = sorted({(round(p["rho"], 9), p["T"]) for p in result["points"]},
                  key=lambda k: (k[0], _frac(k[1])))
    for rho, T in keys:
        pts = [by.get((r, rho, T, t)) for r, t in cols]
        mark = " (theirs)" if T == GAUVIN_T_F[_their_key(rho)] else ""
        s = ", ".join("" if p is None else f"{p['s_mean']:.2f}" for p in pts)
        lines.append(f"| {rho:g} | {T}{mark} | " + " | ".join(_cell(p) for p in pts)
                     + f" | {s} |")
    return "\n".join(lines) + "\n"


def frozen_sentence(result: Mapping[str, Any]) -> str:
    """When the frozen runs froze: the latest freezing time of each reading."""
    parts = []
    for reading in READINGS:
        t = result["t_frozen_max"].get(reading)
        n = result.get("frozen_by_reading", {}).get(reading)
        if t is not None:
            parts.append(f"{reading}: {n} runs froze, the last at t = {t:.3g}")
    return ("Runs that froze (any t_max): " + "; ".join(parts) + ".\n") if parts else ""


def markdown_tables(result: Mapping[str, Any]) -> str:
    """The page's two tables (thresholds, then the counts behind them), and when runs froze."""
    return (threshold_table(result) + "\n" + counts_table(result) + "\n"
            + frozen_sentence(result))


def page_tables(root: str | os.PathLike[str]) -> str:
    """The docs page's generated region: :func:`markdown_tables` of the shipped data."""
    return markdown_tables(load(Path(root) / DATA))


# ---- T_s: abrupt or continuous (the phase diagram's shipped data) -------------------------

#: The phase diagram behind the page (seed 2009; ``schelling lattice-phases --rule gauvin``).
DIAGRAM = Path("docs/images/lattice-phases-gauvin.nc")


def t_s_steps(ds: Any, *, rho_min: float = 0.16, n_boot: int = 2000, seed: int = 0
              ) -> list[dict[str, Any]]:
    """Per density of the diagram ``ds``: T_s as a step, its nature, and ``jump`` (the largest
    fall of <s> between neighbouring tolerances as a share of its whole fall, from the first
    segregated tolerance on: :func:`schelling.studies.lattice_phases.transitions`), with
    ``jump_err``,
    the spread of the jump when each <s> is redrawn from a normal law of its standard error
    (seeded), and ``p_abrupt``, the share of those redraws with jump >= 1/2 (the criterion's
    cut). Coexistence of two populations of runs is read from ``T_s_coexistence``."""
    from .lattice_phases import tolerance_label

    rng = np.random.default_rng(seed)
    Ts = np.asarray(ds["T"].values, dtype=float)
    out = []
    for i, rho in enumerate(np.asarray(ds["rho"].values, dtype=float)):
        if rho < rho_min - 1e-9 or not np.isfinite(ds["T_s_step"].values[i]):
            continue
        start = float(ds["T_f_step"].values[i]) if np.isfinite(ds["T_f_step"].values[i]) \
            else -1.0
        seg = np.asarray(ds["f_segregated"].values[i])
        k = next(k for k in range(len(Ts)) if Ts[k] >= start - 1e-9 and seg[k] > 0.5)
        mean = np.asarray(ds["s_mean"].values[i][k:], dtype=float)
        sem = np.asarray(ds["s_sem"].values[i][k:], dtype=float)

        def jump(s: np.ndarray) -> float:
            return float(np.max(np.abs(np.diff(s))) / np.ptp(s))

        value = jump(mean)
        if not math.isclose(value, float(ds["T_s_jump"].values[i]), rel_tol=1e-9):
            raise SchellingError(f"the jump at rho={rho} does not match the diagram's")
        boot = np.array([jump(mean + rng.normal(size=mean.size) * sem) for _ in range(n_boot)])
        out.append({"rho": float(rho), "before": tolerance_label(ds["T_s_before"].values[i]),
                    "step": tolerance_label(ds["T_s_step"].values[i]),
                    "nature": str(ds["T_s_nature"].values[i]), "jump": value,
                    "jump_err": float(boot.std()), "p_abrupt": float(np.mean(boot >= 0.5)),
                    "coexistence": bool(ds["T_s_coexistence"].values[i])})
    return out


def t_s_table(root: str | os.PathLike[str]) -> str:
    """The page's table of T_s's nature (:func:`t_s_steps` of the shipped diagram)."""
    import xarray as xr

    with xr.open_dataset(Path(root) / DIAGRAM) as ds:
        rows = t_s_steps(ds.load())
    lines = ["| rho | T_s between | largest share of the fall in one step | share of redraws "
             ">= 1/2 | two populations | verdict |", "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['rho']:g} | {r['before']} and {r['step']} | {r['jump']:.2f} +- "
                     f"{r['jump_err']:.2f} | {r['p_abrupt']:.2f} | "
                     f"{'yes' if r['coexistence'] else 'no'} | {r['nature']} |")
    return "\n".join(lines) + "\n"
