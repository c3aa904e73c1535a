"""The lattice's phase diagram under Gauvin, Vannimenus and Nadal's rule: frozen, segregated
and mixed cities in the plane of tolerance T and vacancy density rho.

Gauvin, Vannimenus & Nadal, "Phase diagram of a Schelling segregation model", Eur. Phys. J. B
70, 293 (2009), arXiv:0903.4694. Their settings, as we read them, and where ours differ, are
on the docs page ``docs/lattice-phases.md``; the rule is our ``"gauvin"`` preset
(docs/conventions.md, "Lattice rules").

One *run* is one random city evolved with :meth:`schelling.lattice.Lattice.simulate`; its
regime is decided from its own time series (:func:`classify`):

- ``"frozen"``: the city froze, no agent can move anywhere (detected exactly by the engine);
- otherwise ``"segregated"`` if the density of unlike neighbour pairs, averaged over the last
  ``window`` of the run, is below ``x_segregated`` (1/4: half its value 1/2 in a random city,
  at any rho), else ``"mixed"``.

A *point* (rho, T) is many runs; :func:`diagram` turns a table of runs (one row a run, as
the sweep collects them) into a Dataset over (rho, T): the fraction of runs in each regime with
Wilson intervals, the segregation coefficient s (Gauvin et al.'s eq. 2, over like-type
4-connected clusters) and its fluctuations, the unlike-pair densities; :func:`transitions`
finds the lines T_f(rho) (frozen -> segregated) and T_s(rho) (segregated -> mixed) and says
whether each is abrupt or continuous.

Only tolerances k/n with n up to the number of neighbours are distinct (a site has at most 8
Moore neighbours, so the unlike share is always such a fraction): :func:`distinct_tolerances`.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..errors import SchellingError
from ..lattice import Lattice
from ..lattice.observables import check_grid, neighbour_counts
from ..seeds import SeedLike

FROZEN, SEGREGATED, MIXED = "frozen", "segregated", "mixed"
REGIMES: tuple[str, ...] = (FROZEN, SEGREGATED, MIXED)
#: A random city has unlike-pair fraction 1/2 whatever rho; segregated: below half that.
X_SEGREGATED = 0.25
#: The last quarter of a run is its late-time window.
WINDOW = 0.25
#: Gauvin et al.'s criterion for T_f: at least 95% of the runs do not freeze.
NOT_FROZEN_LEVEL = 0.95


# ---- tolerances ------------------------------------------------------------------------


def distinct_tolerances(n_max: int = 8) -> tuple[Fraction, ...]:
    """All distinct fractions k/n with 0 <= k <= n <= n_max, in increasing order.

    With at most ``n_max`` neighbours the unlike share of an agent's occupied neighbours is
    one of these, so any tolerance T in [0, 1] acts exactly like the largest of them <= T.
    23 values for the Moore neighbourhood (n_max = 8).
    """
    if isinstance(n_max, bool) or not isinstance(n_max, int) or n_max < 1:
        raise SchellingError(f"n_max must be a positive integer; got {n_max!r}")
    return tuple(sorted({Fraction(k, n) for n in range(1, n_max + 1) for k in range(n + 1)}))


def tolerance_label(T: float, n_max: int = 8) -> str:
    """``3/7`` for 0.42857..., ``0`` and ``1`` for the ends."""
    f = Fraction(float(T)).limit_denominator(n_max)
    return str(f)


def check_tolerance(T: Any) -> float:
    """A tolerance: a number in [0, 1] (a fraction of the occupied neighbours)."""
    if isinstance(T, bool) or not isinstance(T, int | float | Fraction | np.integer
                                             | np.floating) or not 0.0 <= float(T) <= 1.0:
        raise SchellingError(
            f"the tolerance T is the largest tolerated share of unlike neighbours, a number "
            f"between 0 and 1; got T={T!r}")
    return float(T)


# ---- one run ---------------------------------------------------------------------------


@dataclass(frozen=True)
class RunRegime:
    """The regime of one run and the late-time averages it was decided from.

    ``s_late``, ``x_late``: the mean of s and of the unlike-pair fraction x over the last
    ``window`` of the records; ``s_var``: the variance of s over those records (its temporal
    fluctuations).
    """

    regime: str
    s_late: float
    s_var: float
    x_late: float


def classify(t: Sequence[float], s: Sequence[float], x: Sequence[float], frozen: bool, *,
             window: float = WINDOW, x_segregated: float = X_SEGREGATED) -> RunRegime:
    """Decide the regime of one run from its time series (see the module docstring).

    ``t``, ``s``, ``x``: record times and the segregation coefficient and unlike-pair fraction
    there (s may be NaN at records where it was not computed: those are left out);
    ``frozen``: did the city freeze (no move possible) by the last record? The late window is
    the records with t >= t_end - window (t_end - t_0).
    """
    t_arr, s_arr, x_arr = (np.asarray(v, dtype=float) for v in (t, s, x))
    if not (t_arr.ndim == s_arr.ndim == x_arr.ndim == 1) or not (
            t_arr.size == s_arr.size == x_arr.size) or t_arr.size < 2:
        raise SchellingError("t, s and x must be 1-D series of the same length, at least 2")
    if np.any(np.diff(t_arr) <= 0):
        raise SchellingError("the record times t must be increasing")
    if not 0.0 < window <= 1.0:
        raise SchellingError(f"window is a fraction of the run, in (0, 1]; got {window!r}")
    if not 0.0 < x_segregated < 1.0:
        raise SchellingError(f"x_segregated must lie in (0, 1); got {x_segregated!r}")
    start = t_arr[-1] - window * (t_arr[-1] - t_arr[0])
    late = t_arr >= start - 1e-9 * max(1.0, abs(t_arr[-1]))
    s_window = s_arr[late][np.isfinite(s_arr[late])]  # s may be recorded at fewer records
    s_late = float(np.mean(s_window)) if s_window.size else math.nan
    s_var = float(np.var(s_window)) if s_window.size else math.nan
    x_late = float(np.mean(x_arr[late]))
    if frozen:
        regime = FROZEN
    elif x_late < x_segregated:
        regime = SEGREGATED
    else:
        regime = MIXED
    return RunRegime(regime=regime, s_late=s_late, s_var=s_var, x_late=x_late)


def unlike_pair_density(lattice: Lattice, grid: np.ndarray) -> float:
    """Unordered neighbour pairs of unlike agents, per site (the Blume-Capel-like "energy" of
    a city; compare the interface density x, the same pairs per occupied pair)."""
    grid = check_grid(lattice, grid)
    _, nB = neighbour_counts(lattice, grid)
    return float((nB * (grid == 1)).sum()) / lattice.n_sites


def run_regime(lattice: Lattice, rho: float, t_max: float, *, seed: SeedLike = None,
               record_every: float | None = None, window: float = WINDOW,
               x_segregated: float = X_SEGREGATED) -> dict[str, Any]:
    """One run from a random city: its regime and the numbers behind it (a dict of scalars,
    one row of the phase table; what the sweep kind ``lattice.regime`` returns).

    Keys: ``regime``; ``frozen`` (0/1) and ``t_frozen``; ``s_late``, ``s_var``, ``x_late``
    (:func:`classify`); ``s_initial``, ``x_initial`` (the random city); ``s_final``,
    ``x_final``; ``unlike_pairs`` (:func:`unlike_pair_density` of the final city);
    ``n_agents``; ``moves_late`` (the fraction of steps that moved an agent, late window).
    """
    ens = lattice.simulate(rho, t_max, replicates=1, seed=seed, record_every=record_every,
                           keep_final=True, progress=False)
    ds = ens.to_xarray()
    t = ds["t"].values
    s = ds["s"].values[0]
    x = ds["x"].values[0]
    frozen = bool(ds["frozen"].values[0])
    reg = classify(t, s, x, frozen, window=window, x_segregated=x_segregated)
    start = t[-1] - window * (t[-1] - t[0])
    accepted = ds["accepted"].values[0][t >= start]
    return {
        "regime": reg.regime,
        "frozen": int(frozen),
        "t_frozen": float(ds["t_frozen"].values[0]),
        "s_late": reg.s_late,
        "s_var": reg.s_var,
        "x_late": reg.x_late,
        "s_initial": float(s[0]),
        "x_initial": float(x[0]),
        "s_final": float(s[-1]),
        "x_final": float(x[-1]),
        "unlike_pairs": unlike_pair_density(lattice, ds["final"].values[0]),
        "n_agents": int(ds.attrs["N_A"]) + int(ds.attrs["N_B"]),
        "moves_late": float(np.nanmean(accepted)) if np.any(np.isfinite(accepted)) else 0.0,
    }


# ---- settings of a diagram -------------------------------------------------------------


#: Vacancy densities of the full diagram: every 2% to 20%, then coarser, with every density at
#: which Gauvin et al. print a number (2, 4, 10, 12, 14, 20, 30, 40, 46%; Fig. 3: 2, 6, 12,
#: 18, 26%).
GAUVIN_RHOS: tuple[float, ...] = (0.02, 0.04, 0.06, 0.08, 0.10, 0.12, 0.14, 0.16, 0.18, 0.20,
                                  0.23, 0.26, 0.30, 0.35, 0.40, 0.46, 0.50)


@dataclass(frozen=True)
class PhaseSettings:
    """What a phase diagram computes: the lattice, the grid of (rho, T), runs per point, and
    how long a run is (in our time units, L*L attempted moves) and how it is judged.

    ``tolerances`` are fractions written as text ("3/7"); default: every distinct one.
    """

    L: int = 50
    boundary: str = "free"
    neighbourhood: str = "moore"
    radius: int = 1
    rule: str = "gauvin"
    rhos: tuple[float, ...] = GAUVIN_RHOS
    tolerances: tuple[str, ...] = tuple(str(f) for f in distinct_tolerances(8))
    replicates: int = 20
    t_max: float = 2000.0
    record_every: float = 20.0
    window: float = WINDOW
    x_segregated: float = X_SEGREGATED
    check_replicates: int = 100

    def validate(self) -> None:
        """Refuse bad settings with a message a person can act on."""
        if self.rule != "gauvin":
            raise SchellingError(f"the phase diagram takes rule='gauvin' (tolerance a share of "
                                 f"unlike neighbours); got rule={self.rule!r}")
        if not self.rhos:
            raise SchellingError("give at least one vacancy density rho")
        for rho in self.rhos:
            if not 0.0 < float(rho) < 1.0:
                raise SchellingError(f"rho (the vacancy density) must lie strictly between 0 "
                                     f"and 1; got rho={rho}")
        if list(self.rhos) != sorted(set(self.rhos)):
            raise SchellingError(f"rhos must be increasing and distinct; got {self.rhos!r}")
        values = self.tolerance_values
        if list(values) != sorted(set(values)):
            raise SchellingError("tolerances must be increasing and distinct")
        for rho in self.rhos:
            self.lattice(values[0]).agent_counts(rho)  # L too small for some rho: a clear error
        if isinstance(self.replicates, bool) or not isinstance(self.replicates, int) or (
                self.replicates < 1):
            raise SchellingError(f"replicates must be a positive integer; "
                                 f"got {self.replicates!r}")
        if not self.t_max > 0 or not 0 < self.record_every <= self.t_max / 4:
            raise SchellingError(f"need t_max > 0 and 0 < record_every <= t_max/4 (a late "
                                 f"window of several records); got t_max={self.t_max}, "
                                 f"record_every={self.record_every}")
        if not 0 < self.window <= 1:
            raise SchellingError(f"window is a fraction of the run, in (0, 1]; "
                                 f"got {self.window}")

    @property
    def tolerance_values(self) -> tuple[float, ...]:
        out = []
        for text in self.tolerances:
            try:
                value = Fraction(str(text))
            except (ValueError, ZeroDivisionError):
                raise SchellingError(f"a tolerance is a fraction such as 3/7 or a number in "
                                     f"[0, 1]; got {text!r}") from None
            out.append(check_tolerance(value))
        return tuple(out)

    def lattice(self, T: float) -> Lattice:
        """The lattice of a point of the diagram (its T in [0, 1], checked)."""
        if self.L < 3:
            raise SchellingError(f"L must be at least 3 for a phase diagram; got L={self.L}")
        return Lattice(self.L, T=check_tolerance(T), rule=self.rule, boundary=self.boundary,
                       neighbourhood=self.neighbourhood, radius=self.radius)

    def with_(self, **changes: Any) -> PhaseSettings:
        clean = {k: tuple(v) if isinstance(v, list) else v for k, v in changes.items()}
        return replace(self, **clean)

    def to_dict(self) -> dict[str, Any]:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


#: Gauvin et al.'s lattice (L = 50, free edges, Moore; their section 2 as we read it),
#: every distinct tolerance, the densities GAUVIN_RHOS, 20 runs a point; 100 runs (their
#: number) where our T_f and theirs differ (:func:`check_thresholds`).
GAUVIN = PhaseSettings()
#: A few minutes: a smaller lattice, fewer densities and runs, shorter runs.
GAUVIN_QUICK = PhaseSettings(L=30, rhos=(0.02, 0.06, 0.1, 0.2, 0.3, 0.4, 0.46), replicates=8,
                             t_max=1000.0, record_every=10.0, check_replicates=0)


# ---- what Gauvin et al. print ------------------------------------------------------------

#: Their T_f(rho): the tolerance above which at least 95% of 100 runs do not freeze (their
#: Table 1, appendix; "1/5" is printed for rho from 30% to 40%, we compare at both ends).
GAUVIN_T_F: dict[float, str] = {0.02: "1/2", 0.04: "1/2", 0.10: "3/8", 0.12: "3/8",
                                0.14: "3/8", 0.20: "1/3", 0.30: "1/5", 0.40: "1/5",
                                0.46: "1/8"}
#: Their segregated -> mixed transition: between T = 5/7 and T = 3/4 at every density of
#: their Fig. 3 (rho = 2, 6, 12, 18, 26%); there <s> at 5/7 is 1.00, 1.00, 0.96, 0.90,
#: 0.75 and at 3/4 between 0.03 and 0.09 (read off the figure, +-0.03).
GAUVIN_T_S: tuple[str, str] = ("5/7", "3/4")
GAUVIN_FIG3_S: dict[float, float] = {0.02: 1.00, 0.06: 1.00, 0.12: 0.96, 0.18: 0.90,
                                     0.26: 0.75}


# ---- from runs to a diagram -------------------------------------------------------------


def wilson_interval(k: int | np.ndarray, n: int | np.ndarray, z: float = 1.96
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Wilson score interval of a binomial fraction k/n (95% for z = 1.96); NaN for n = 0."""
    k = np.asarray(k, dtype=float)
    n = np.asarray(n, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = k / n
        denom = 1 + z**2 / n
        centre = (p + z**2 / (2 * n)) / denom
        half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / denom
    return np.clip(centre - half, 0.0, 1.0), np.clip(centre + half, 0.0, 1.0)


@dataclass
class _Point:
    regimes: list[str] = field(default_factory=list)
    rows: list[Mapping[str, Any]] = field(default_factory=list)


def _group(rows: Sequence[Mapping[str, Any]], rhos: Sequence[float], Ts: Sequence[float]
           ) -> dict[tuple[int, int], _Point]:
    def index(values: Sequence[float], v: float, name: str) -> int:
        hits = [i for i, w in enumerate(values) if math.isclose(w, float(v), abs_tol=1e-9)]
        if not hits:
            raise SchellingError(f"a run at {name}={v} is not on the diagram's grid")
        return hits[0]

    points: dict[tuple[int, int], _Point] = {}
    for row in rows:
        key = (index(rhos, row["rho"], "rho"), index(Ts, row["T"], "T"))
        p = points.setdefault(key, _Point())
        p.regimes.append(str(row["regime"]))
        p.rows.append(row)
    return points


def diagram(rows: Sequence[Mapping[str, Any]], settings: PhaseSettings, *,
            attrs: Mapping[str, Any] | None = None) -> xr.Dataset:
    """The phase diagram over (rho, T) from the runs ``rows`` (dicts or a DataFrame's records
    with ``rho``, ``T`` and the keys of :func:`run_regime`).

    Variables: ``n_runs``; ``n_frozen``, ``n_segregated``, ``n_mixed`` and the fractions
    ``f_*`` with 95% Wilson bounds ``f_*_low``, ``f_*_high``; ``s_mean`` (mean over runs of
    the late s) and ``s_sem``; ``s_fluct`` (the standard deviation of s over the late records
    of all runs) and ``chi_s`` = N_agents * s_fluct^2, the susceptibility-like fluctuation
    Gauvin et al. use to locate transitions; ``x_mean``, ``unlike_pairs``, ``s_initial``;
    ``regime``: the majority regime (0 frozen, 1 segregated, 2 mixed; -1 no runs).
    """
    rhos = [float(r) for r in settings.rhos]
    Ts = list(settings.tolerance_values)
    points = _group(rows, rhos, Ts)
    shape = (len(rhos), len(Ts))
    n = np.zeros(shape, dtype=np.int64)
    counts = {r: np.zeros(shape, dtype=np.int64) for r in REGIMES}
    means = {k: np.full(shape, np.nan) for k in ("s_mean", "s_sem", "s_fluct", "chi_s",
                                                 "x_mean", "x_sem", "unlike_pairs",
                                                 "s_initial", "moves_late")}
    for (i, j), p in points.items():
        n[i, j] = len(p.regimes)
        for r in REGIMES:
            counts[r][i, j] = sum(1 for g in p.regimes if g == r)
        s_late = np.array([float(row["s_late"]) for row in p.rows])
        s_var = np.array([float(row["s_var"]) for row in p.rows])
        x_late = np.array([float(row["x_late"]) for row in p.rows])
        means["s_mean"][i, j] = s_late.mean()
        means["s_sem"][i, j] = s_late.std(ddof=1) / math.sqrt(s_late.size) if s_late.size > 1 \
            else math.nan
        total_var = float(np.mean(s_var + (s_late - s_late.mean()) ** 2))
        means["s_fluct"][i, j] = math.sqrt(total_var)
        means["chi_s"][i, j] = float(np.mean([row["n_agents"] for row in p.rows])) * total_var
        means["x_mean"][i, j] = x_late.mean()
        means["x_sem"][i, j] = x_late.std(ddof=1) / math.sqrt(x_late.size) if x_late.size > 1 \
            else math.nan
        for key in ("unlike_pairs", "s_initial", "moves_late"):
            means[key][i, j] = float(np.mean([float(row[key]) for row in p.rows]))
    data: dict[str, Any] = {"n_runs": (("rho", "T"), n)}
    for r in REGIMES:
        data[f"n_{r}"] = (("rho", "T"), counts[r])
        with np.errstate(invalid="ignore", divide="ignore"):
            data[f"f_{r}"] = (("rho", "T"), counts[r] / np.where(n > 0, n, np.nan))
        lo, hi = wilson_interval(counts[r], n)
        data[f"f_{r}_low"] = (("rho", "T"), lo)
        data[f"f_{r}_high"] = (("rho", "T"), hi)
    for key, arr in means.items():
        data[key] = (("rho", "T"), arr)
    stacked = np.stack([counts[r] for r in REGIMES])
    data["regime"] = (("rho", "T"), np.where(n > 0, stacked.argmax(axis=0), -1))
    coords = {"rho": rhos, "T": Ts,
              "T_label": ("T", [tolerance_label(T) for T in Ts])}
    ds = xr.Dataset(data, coords=coords, attrs=dict(attrs or {}))
    ds["regime"].attrs["flag_meanings"] = "frozen segregated mixed"
    return ds


# ---- transition lines ---------------------------------------------------------------------
#
# The rule depends on T only through the largest k/n <= T, so along T a transition is a step
# between two neighbouring distinct tolerances: T_f(rho) and T_s(rho) are such steps (their
# form, Gauvin et al.'s Table 1). Along rho the fractions change continuously, so the same
# lines are also located as densities rho_f(T), rho_s(T) where a fraction crosses 1/2,
# interpolated between densities, with bootstrap errors over runs.


def _crossing(x: np.ndarray, f: np.ndarray, level: float) -> float:
    """The first x at which ``f`` crosses ``level`` (either way), by linear interpolation
    between neighbouring grid points; NaN if it never does."""
    for k in range(1, len(x)):
        a, b = f[k - 1], f[k]
        if (np.isfinite(a) and np.isfinite(b) and (a - level) * (b - level) < 0) or (
                np.isfinite(a) and np.isfinite(b) and b == level and a != level):
            return float(x[k - 1] + (level - a) * (x[k] - x[k - 1]) / (b - a))
    return float("nan")


@dataclass(frozen=True)
class Transition:
    """One transition line at one density, as a step between distinct tolerances.

    ``T_step``: the first scanned tolerance past the transition (T_f: the smallest from which
    on at least 95% of the runs do not freeze, Gauvin et al.'s criterion; T_s: the first, above
    the segregated ones, where most runs are mixed); ``T_before``: the scanned tolerance below
    it. ``jump``: the largest change of <s> between neighbouring tolerances as a share of its
    whole change across the transition (1: all at one step); ``coexistence``: at T_before or
    T_step the runs fall into two separate populations of s (:func:`two_populations`).
    ``nature``, by the criteria of a discontinuous transition: "abrupt" if the runs coexist
    in two populations or jump >= 1/2, else "continuous" ("none": no such transition at this
    density). ``T_peak``: the scanned
    tolerance where the fluctuations of s (``chi_s``) peak on that side of the diagram,
    Gauvin et al.'s locator.
    """

    kind: str
    rho: float
    T_before: float
    T_step: float
    jump: float
    coexistence: bool
    nature: str
    T_peak: float = math.nan

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        for key in ("T_before", "T_step", "T_peak"):
            d[f"{key}_label"] = tolerance_label(d[key]) if math.isfinite(d[key]) else "-"
        return d


def _jump(s: np.ndarray) -> float:
    """The largest step of a curve between neighbours, as a share of its whole range."""
    s = s[np.isfinite(s)]
    if s.size < 2 or np.ptp(s) == 0:
        return float("nan")
    return float(np.max(np.abs(np.diff(s))) / np.ptp(s))


def _fraction(regimes: Sequence[Sequence[str]], which: Sequence[str]) -> np.ndarray:
    return np.array([sum(g in which for g in rs) / len(rs) if rs else np.nan
                     for rs in regimes])


def two_populations(s: Sequence[float], scale: float, min_share: float = 0.1) -> bool:
    """Do the runs of one point fall into two separate groups? Yes if the widest gap between
    their sorted late s exceeds ``scale`` / 2 (half the change of <s> across the transition)
    with at least ``min_share`` of the runs (and 2) on each side: a bimodal distribution,
    the signature of coexisting phases at a discontinuous transition."""
    v = np.sort(np.asarray(s, dtype=float))
    if v.size < 4 or not np.isfinite(scale) or scale <= 0:
        return False
    need = max(2, math.ceil(min_share * v.size))
    gaps = np.diff(v)
    k = int(np.argmax(gaps))
    return bool(gaps[k] > scale / 2 and k + 1 >= need and v.size - k - 1 >= need)


@dataclass
class _Column:
    """The runs of one density: per tolerance, their regimes and their late s."""

    regimes: list[list[str]]
    s: list[list[float]]


def _columns(rows: Sequence[Mapping[str, Any]], ds: xr.Dataset) -> list[_Column]:
    rhos = [float(r) for r in ds["rho"].values]
    Ts = [float(T) for T in ds["T"].values]
    points = _group(rows, rhos, Ts)
    out = []
    for i in range(len(rhos)):
        got = [points.get((i, j)) for j in range(len(Ts))]
        out.append(_Column(regimes=[p.regimes if p else [] for p in got],
                           s=[[float(r["s_late"]) for r in p.rows] if p else [] for p in got]))
    return out


def transitions(ds: xr.Dataset, rows: Sequence[Mapping[str, Any]]) -> list[Transition]:
    """T_f and T_s at every density of the diagram ``ds`` (made from ``rows`` by
    :func:`diagram`); see :class:`Transition`."""
    Ts = np.asarray(ds["T"].values, dtype=float)
    out: list[Transition] = []
    for i, col in enumerate(_columns(rows, ds)):
        rho = float(ds["rho"].values[i])
        s_mean = ds["s_mean"].values[i]
        chi = ds["chi_s"].values[i]
        frozen_line = _frozen_line(rho, Ts, col, s_mean)
        mixed_line = _mixed_line(rho, Ts, col, s_mean, frozen_line)
        edge = frozen_line.T_step if math.isfinite(frozen_line.T_step) else -1.0
        out += [_with_peak(frozen_line, Ts, chi, -1.0, edge),
                _with_peak(mixed_line, Ts, chi, edge + 1e-9, 2.0)]
    return out


def _with_peak(line: Transition, Ts: np.ndarray, chi: np.ndarray, lo: float, hi: float
               ) -> Transition:
    """``line`` with ``T_peak``: the tolerance of the largest chi_s with lo <= T <= hi (the
    frozen side: up to T_f; the mixed side: above T_f)."""
    inside = (Ts >= lo - 1e-12) & (Ts <= hi + 1e-12) & np.isfinite(chi)
    if line.nature == "none" or not np.any(inside):
        return line
    k = np.flatnonzero(inside)[int(np.argmax(chi[inside]))]
    return replace(line, T_peak=float(Ts[k]))


def _nature(jump: float, split: bool) -> str:
    return "abrupt" if split or (np.isfinite(jump) and jump >= 0.5) else "continuous"


def _frozen_line(rho: float, Ts: np.ndarray, col: _Column, s_mean: np.ndarray) -> Transition:
    moving = _fraction(col.regimes, (SEGREGATED, MIXED))
    ok = (moving >= NOT_FROZEN_LEVEL) | ~np.isfinite(moving)
    # the smallest tolerance from which on (to T = 1) at least 95% of the runs move
    k_step = next((k for k in range(len(Ts)) if np.all(ok[k:])), len(Ts))
    if k_step == 0:  # nothing freezes: no frozen -> segregated transition on this grid
        return Transition("T_f", rho, math.nan, float(Ts[0]), math.nan, False, "none")
    T_step = float(Ts[k_step]) if k_step < len(Ts) else math.nan
    window = s_mean[max(0, k_step - 2):min(len(Ts), k_step + 2)]
    jump = _jump(window)
    scale = float(np.nanmax(window) - np.nanmin(window)) if window.size else math.nan
    split = any(two_populations(col.s[k], scale) for k in (k_step - 1, k_step)
                if 0 <= k < len(Ts))
    return Transition("T_f", rho, float(Ts[k_step - 1]), T_step, jump, split,
                      _nature(jump, split))


def _mixed_line(rho: float, Ts: np.ndarray, col: _Column, s_mean: np.ndarray,
                frozen_line: Transition) -> Transition:
    start = 0
    if math.isfinite(frozen_line.T_step):
        start = int(np.flatnonzero(np.isclose(Ts, frozen_line.T_step))[0])
    mixed = _fraction(col.regimes, (MIXED,))
    seg = _fraction(col.regimes, (SEGREGATED,))
    none = Transition("T_s", rho, math.nan, math.nan, math.nan, False, "none")
    k_seg = next((k for k in range(start, len(Ts)) if seg[k] > 0.5), None)
    if k_seg is None:
        return none
    k_step = next((k for k in range(k_seg, len(Ts)) if mixed[k] > 0.5), None)
    if k_step is None:
        return none
    tail = s_mean[k_seg:]
    jump = _jump(tail)
    scale = float(np.nanmax(tail) - np.nanmin(tail))
    split = any(two_populations(col.s[k], scale) for k in (k_step - 1, k_step))
    return Transition("T_s", rho, float(Ts[k_step - 1]), float(Ts[k_step]), jump, split,
                      _nature(jump, split))


def density_crossings(ds: xr.Dataset, rows: Sequence[Mapping[str, Any]], *,
                      n_boot: int = 400, seed: int = 0) -> xr.Dataset:
    """The lines along rho, at every tolerance: ``rho_f`` where the fraction of frozen runs
    crosses 1/2 and ``rho_s`` where the fraction of mixed runs does (linear interpolation
    between densities; NaN if it does not cross on the grid), with standard errors
    ``rho_f_err``, ``rho_s_err``: the bootstrap spread (runs resampled within each point;
    seeded), or, for a clean step (every run on one side, none on the other), the gap between
    the two densities over sqrt(12), all a grid can say."""
    rng = np.random.default_rng(seed)
    rhos = np.asarray(ds["rho"].values, dtype=float)
    regimes = [col.regimes for col in _columns(rows, ds)]
    out: dict[str, list[float]] = {k: [] for k in ("rho_f", "rho_f_err", "rho_s", "rho_s_err")}
    for j in range(ds.sizes["T"]):
        column = [np.asarray(regimes[i][j]) for i in range(len(rhos))]
        for name, which in (("rho_f", FROZEN), ("rho_s", MIXED)):
            def fractions(sample: list[np.ndarray], which: str = which) -> np.ndarray:
                return np.array([np.mean(a == which) if a.size else np.nan for a in sample])

            f = fractions(column)
            value = _crossing(rhos, f, 0.5)
            boot = np.array([_crossing(rhos, fractions([a[rng.integers(0, a.size, a.size)]
                                                        if a.size else a for a in column]),
                                       0.5) for _ in range(n_boot)])
            finite = boot[np.isfinite(boot)]
            err = float(np.std(finite)) if finite.size > 1 else math.nan
            if math.isfinite(value):
                k = int(np.searchsorted(rhos, value))
                if {f[k - 1], f[k]} == {0.0, 1.0}:
                    err = float(rhos[k] - rhos[k - 1]) / math.sqrt(12)
            out[name].append(value)
            out[f"{name}_err"].append(err if math.isfinite(value) else math.nan)
    return xr.Dataset({k: ("T", v) for k, v in out.items()}, coords={"T": ds["T"].values})


# ---- running a diagram through the sweep machinery ---------------------------------------

#: The default seed of the diagrams (any seed gives the same diagram on any machine).
DEFAULT_SEED = 2009


def run_sweep(spec: Any, out: str | os.PathLike[str] | None, *, workers: int | None = None,
              progress: bool | None = None) -> list[dict[str, Any]]:
    """Run the sweep ``spec`` into the folder ``out`` (resuming what is there; a temporary
    folder if None) and return its runs: one dict per task, its grid parameters and scalars.

    Failed tasks are retried once by this call; if some still fail, a SchellingError says
    which, and a rerun tries them again.
    """
    from ..sweep import SweepStore
    from ..sweep import run as run_spec
    from . import kinds  # noqa: F401  (registers the study's sweep kind)

    def gather(folder: str | os.PathLike[str]) -> list[dict[str, Any]]:
        status = run_spec(spec, folder, workers=workers, retry_failed=True, progress=progress)
        if status.failed:
            first = status.failures[0]
            raise SchellingError(f"{status.failed} of {status.total} runs failed (first: "
                                 f"{first.point}, replicate {first.replicate}: {first.error});"
                                 f" rerun to retry them")
        rows = []
        for task, rec in SweepStore(folder).records(spec):
            if rec is None or rec.get("status") != "done":
                continue
            rows.append({**task["params"], "replicate": task["replicate"],
                         "seed": task["seed"], **rec["scalars"]})
        return rows

    if out is None:
        with tempfile.TemporaryDirectory(prefix="schelling-phases-") as tmp:
            return gather(Path(tmp) / "sweep")
    return gather(out)


def sweep_spec(settings: PhaseSettings, seed: int) -> Any:
    """The sweep of a phase diagram: kind ``lattice.regime`` over rho x T, ``replicates``
    runs a point; every run's seed follows from ``seed`` and the run's identity alone."""
    from ..sweep import SweepSpec
    from . import kinds  # noqa: F401  (registers the study's sweep kind)

    fixed = {"L": settings.L, "rule": settings.rule, "boundary": settings.boundary,
             "neighbourhood": settings.neighbourhood, "radius": settings.radius,
             "t_max": float(settings.t_max), "record_every": float(settings.record_every),
             "window": float(settings.window), "x_segregated": float(settings.x_segregated)}
    grid = {"rho": [float(r) for r in settings.rhos],
            "T": [float(T) for T in settings.tolerance_values]}
    return SweepSpec.from_dict({"sweep": {"kind": "lattice.regime",
                                          "replicates": settings.replicates, "seed": int(seed),
                                          "name": f"lattice phase diagram ({settings.rule})"},
                                "fixed": fixed, "grid": grid})


def phase_diagram(settings: PhaseSettings = GAUVIN, *, seed: int = DEFAULT_SEED,
                  out: str | os.PathLike[str] | None = None, workers: int | None = None,
                  progress: bool | None = None) -> xr.Dataset:
    """Gauvin et al.'s phase diagram for the ``gauvin`` preset: every run of the grid
    (resumably, through the sweep folder ``out``), then :func:`diagram` and
    :func:`transitions`.

    The Dataset holds the diagram over (rho, T); over rho, the lines as steps in T:
    ``T_f_step``, ``T_f_before``, ``T_f_jump``, ``T_f_peak``, ``T_f_nature``,
    ``T_f_coexistence`` and the same for ``T_s`` (:func:`transitions`); over T, the lines as
    densities ``rho_f``, ``rho_s`` with errors (:func:`density_crossings`). Its attrs hold
    the provenance (settings, seed, version) and ``comparison``, the table of
    :func:`compare_with_gauvin` as JSON.
    """
    from ..results import provenance

    settings.validate()
    resolve_seed_check(seed)
    rows = run_sweep(sweep_spec(settings, seed), out, workers=workers, progress=progress)
    attrs = provenance(model="lattice.phases", parameters=settings.to_dict(), seed=seed,
                       engine="schelling.lattice (numba pairs) via sweep kind lattice.regime")
    ds = diagram(rows, settings, attrs=attrs)
    ds = ds.merge(density_crossings(ds, rows, seed=seed))
    ds = with_transitions(ds, transitions(ds, rows))
    if settings.check_replicates:
        check = check_thresholds(ds, settings, seed=seed,
                                 out=None if out is None else Path(out) / "check",
                                 workers=workers, progress=progress)
        ds.attrs["threshold_check"] = json.dumps(check)
        ds.attrs["comparison"] = json.dumps(_judge_with_check(
            json.loads(ds.attrs["comparison"]), check))
    return ds


def _judge_with_check(comparison: list[dict[str, Any]], check: list[dict[str, Any]]
                      ) -> list[dict[str, Any]]:
    """The comparison rows of T_f judged again with the checked fractions (their number of
    runs) wherever the check has them; the row keeps its 20-run verdict as ``agree_20``."""
    by_rho = {c["rho"]: c for c in check}
    out = []
    for row in comparison:
        c = by_rho.get(row["rho"]) if row["line"] == "T_f" else None
        if c is None:
            out.append(row)
            continue
        points = {p["T"]: p for p in c["points"]}
        theirs = float(Fraction(row["theirs"]))
        labels = [p["T"] for p in c["points"]]
        below = [t for t in labels if float(Fraction(t)) < theirs - 1e-9]
        at = points[row["theirs"]]
        ok = at["moving_high"] >= NOT_FROZEN_LEVEL
        if below:
            ok = ok and points[below[-1]]["moving_low"] < NOT_FROZEN_LEVEL
        elif row["moving_below_theirs"][1] == row["moving_below_theirs"][1]:  # not NaN
            ok = ok and row["moving_below_theirs"][1] < NOT_FROZEN_LEVEL
        out.append({**row, "agree_20": row["agree"], "agree": bool(ok),
                    "ours_checked": c["ours_checked"], "checked": c["points"]})
    return out


def check_thresholds(ds: xr.Dataset, settings: PhaseSettings, *, seed: int,
                     out: Path | None, workers: int | None = None,
                     progress: bool | None = None) -> list[dict[str, Any]]:
    """Where our T_f differs from Gauvin et al.'s, rerun ``settings.check_replicates`` runs
    (their 100) at every scanned tolerance from the smaller to the larger of the two, so that
    the 95% criterion is decided with their statistics. The runs of a point share their seeds
    with the diagram's (same parameters, same replicate numbers), so its runs are among them.
    Returns, per density, the tolerances with their non-frozen fractions (and 95% Wilson
    bounds) and our T_f with those fractions in place of the diagram's."""
    Ts = np.asarray(ds["T"].values, dtype=float)
    out_rows = []
    for row in json.loads(ds.attrs["comparison"]):
        if row["line"] != "T_f" or row["ours"] == row["theirs"]:
            continue
        i = _at(ds, row["rho"])
        ours = float(ds["T_f_step"].values[i])
        theirs = float(Fraction(row["theirs"]))
        lo, hi = min(ours, theirs), max(ours, theirs)
        picked = [float(T) for T in Ts if lo - 1e-9 <= T <= hi + 1e-9]
        checked = settings.with_(rhos=(float(row["rho"]),),
                                 tolerances=tuple(tolerance_label(T) for T in picked),
                                 replicates=settings.check_replicates)
        folder = None if out is None else out / f"rho{row['rho']:g}"
        runs = run_sweep(sweep_spec(checked, seed), folder, workers=workers,
                         progress=progress)
        moving = 1.0 - ds["f_frozen"].values[i].copy()
        fractions = []
        for T in picked:
            regimes = [r["regime"] for r in runs if math.isclose(r["T"], T, abs_tol=1e-9)]
            k = sum(g != FROZEN for g in regimes)
            lo_b, hi_b = wilson_interval(k, len(regimes))
            moving[_index_of(ds, T)] = k / len(regimes)
            fractions.append({"T": tolerance_label(T), "runs": len(regimes),
                              "moving": k / len(regimes), "moving_low": float(lo_b),
                              "moving_high": float(hi_b)})
        ok = moving >= NOT_FROZEN_LEVEL
        k_step = next((k for k in range(len(Ts)) if np.all(ok[k:])), len(Ts))
        out_rows.append({"rho": row["rho"], "theirs": row["theirs"], "ours_20": row["ours"],
                         "ours_checked": tolerance_label(Ts[k_step]) if k_step < len(Ts)
                         else "-", "points": fractions})
    return out_rows


def resolve_seed_check(seed: Any) -> int:
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise SchellingError(f"seed must be a non-negative integer; got seed={seed!r}")
    return int(seed)


def with_transitions(ds: xr.Dataset, lines: Sequence[Transition]) -> xr.Dataset:
    """``ds`` with the transition lines as variables over rho, and the comparison table."""
    rhos = [float(r) for r in ds["rho"].values]
    ds = ds.copy()
    for kind in ("T_f", "T_s"):
        by_rho = {line.rho: line for line in lines if line.kind == kind}
        for name, short in (("T_step", "step"), ("T_before", "before"), ("jump", "jump"),
                            ("T_peak", "peak")):
            ds[f"{kind}_{short}"] = ("rho", [getattr(by_rho[r], name) for r in rhos])
        ds[f"{kind}_nature"] = ("rho", [by_rho[r].nature for r in rhos])
        ds[f"{kind}_coexistence"] = ("rho", [int(by_rho[r].coexistence) for r in rhos])
    ds.attrs["comparison"] = json.dumps(compare_with_gauvin(ds))
    return ds


def _at(ds: xr.Dataset, rho: float) -> int | None:
    hits = np.flatnonzero(np.isclose(ds["rho"].values, rho, atol=1e-9))
    return int(hits[0]) if hits.size else None


def _index_of(ds: xr.Dataset, T: float) -> int | None:
    hits = np.flatnonzero(np.isclose(ds["T"].values, T, atol=1e-9))
    return int(hits[0]) if hits.size else None


def compare_with_gauvin(ds: xr.Dataset) -> list[dict[str, Any]]:
    """Our thresholds beside Gauvin et al.'s, wherever they print a number and our grid has
    the density.

    T_f: theirs is the tolerance from which at least 95% of the runs do not freeze. We agree
    if our 95% Wilson intervals allow it: at their T_f the interval of our non-frozen
    fraction reaches 95%, and at the tolerance below theirs it reaches below 95%.
    T_s: theirs lies between 5/7 and 3/4; we agree if our intervals allow most runs to be
    not mixed at 5/7 and mixed at 3/4.
    """
    out: list[dict[str, Any]] = []

    def frac(name: str, i: int, j: int) -> list[float]:
        return [float(ds[f"f_{name}{suffix}"].values[i, j]) for suffix in ("", "_low", "_high")]

    for rho, label in GAUVIN_T_F.items():
        i, j = _at(ds, rho), _index_of(ds, float(Fraction(label)))
        if i is None or j is None:
            continue
        at = [1.0 - v for v in frac(FROZEN, i, j)]  # moving fraction, then its bounds
        at[1], at[2] = at[2], at[1]
        below = [1.0 - v for v in frac(FROZEN, i, j - 1)] if j > 0 else [math.nan] * 3
        below[1], below[2] = below[2], below[1]
        ok = at[2] >= NOT_FROZEN_LEVEL and (j == 0 or below[1] < NOT_FROZEN_LEVEL)
        step = float(ds["T_f_step"].values[i])
        out.append({"line": "T_f", "rho": rho, "theirs": label,
                    "ours": tolerance_label(step) if math.isfinite(step) else "-",
                    "moving_at_theirs": at, "moving_below_theirs": below,
                    "agree": bool(ok)})
    j_lo, j_hi = (_index_of(ds, float(Fraction(v))) for v in GAUVIN_T_S)
    for rho, s_theirs in GAUVIN_FIG3_S.items():
        i = _at(ds, rho)
        if i is None or j_lo is None or j_hi is None:
            continue
        mixed_lo, mixed_hi = frac(MIXED, i, j_lo), frac(MIXED, i, j_hi)
        ok = mixed_lo[1] <= 0.5 <= mixed_hi[2]
        step, before, peak = (float(ds[f"T_s_{k}"].values[i]) for k in ("step", "before",
                                                                           "peak"))
        out.append({"line": "T_s", "rho": rho, "theirs": "-".join(GAUVIN_T_S),
                    "ours": f"{tolerance_label(before)}-{tolerance_label(step)}"
                    if math.isfinite(step) else "-",
                    "ours_peak": tolerance_label(peak) if math.isfinite(peak) else "-",
                    "mixed_at_5/7": mixed_lo, "mixed_at_3/4": mixed_hi,
                    "s_theirs_at_5/7": s_theirs,
                    "s_ours_at_5/7": [float(ds["s_mean"].values[i, j_lo]),
                                      float(ds["s_sem"].values[i, j_lo])],
                    "s_ours_at_3/4": [float(ds["s_mean"].values[i, j_hi]),
                                      float(ds["s_sem"].values[i, j_hi])],
                    "agree": bool(ok)})
    return out
