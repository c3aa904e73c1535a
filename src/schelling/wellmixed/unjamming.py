"""Finite cities near the jamming point: when does a run unjam, and does its start decide?

Below the jamming point rho_c the mean field of eq. (2) ends on an absorbing (jammed) state,
above it the city segregates (paper section II; docs/conventions.md, "Jammed state"). A finite
city near rho_c does either, at a random time (the paper's Fig. 2). This module measures that:

- **the unjamming criterion** (:class:`UnjammingCriterion`): a Schmitt trigger on the interface
  density x. A run unjams when x falls below ``lower``; a run that then climbs back above
  ``upper`` before settling counts as jammed again (the trigger re-arms), so noise near a level
  is never counted twice or as an escape. Both levels sit far from the jammed plateau
  (x ~ 0.45 for K = 9, T = 3, drifting by 0.02 between N = 100 and 1e5) and from the
  segregated value (x ~ 0), in units of the spread of x between cities (0.02 at N = 100);
- **one city followed** (:func:`follow_city`): the exact engines (the default, ``"auto"``, of
  :func:`schelling.wellmixed.stochastic.simulate`: rejection-free near jamming) run in
  segments, stopped once the city is absorbed (no move possible: jammed for good), or once
  it has unjammed and x is below ``settled``, or at ``t_max`` (then it is *censored*: still
  jammed, fate unknown);
- **the deterministic prediction for that city** (:func:`predict_fate`): eq. (2) integrated
  from the city's own initial patch distribution (the empirical F0 of its N patches, at its
  realised vacancy density), and whether that start jams;
- **the survival curve** S(t) = P(still jammed at t) (:func:`kaplan_meier`, right-censored,
  scipy's Kaplan-Meier estimator with log-log Greenwood bands), P_unjam(t_max) with a Wilson
  interval, and the median unjamming time with its Brookmeyer-Crowley interval;
- :func:`unjamming`: all of this for a batch of replicates (``WellMixed.unjamming``).
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import xarray as xr

from ..errors import SchellingError
from ..progress import bar
from ..results import Ensemble, provenance
from ..seeds import SeedLike, resolve_seed
from ..validation import check_rho
from .definition import WellMixedParams
from .observables import patch_interface_weights
from .params import JAM_THRESHOLD

__all__ = [
    "DEFAULT_CRITERION",
    "CityFate",
    "Estimate",
    "Prediction",
    "SurvivalCurve",
    "UnjammingCriterion",
    "UnjammingResult",
    "check_city_inputs",
    "conditional_median",
    "fate_scalars",
    "follow_city",
    "kaplan_meier",
    "median_time",
    "movable",
    "predict_fate",
    "proportion_ci",
    "schmitt_unjamming_time",
    "survival_summary",
    "unjamming",
]

Status = Literal["unjammed", "absorbed", "jammed"]
Verdict = Literal["unjams", "jams", "mixed", "undecided"]

#: Confidence level of every interval reported here.
CONFIDENCE = 0.95
#: Time after which the deterministic prediction gives up ("undecided").
DEFAULT_PREDICT_LIMIT = 1e6


# ---------------------------------------------------------------------------------------
# the criterion
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class UnjammingCriterion:
    """When a run of Model A counts as unjammed: a Schmitt trigger on x(t).

    ``lower``: a run unjams at the first time its interface density x falls below ``lower``.
    ``upper``: if x climbs back above ``upper`` afterwards, the run counts as jammed again and
    its unjamming time is its next fall below ``lower`` (noise that crosses ``lower`` and comes
    back is not an escape). ``settled``: once unjammed, a run is no longer followed when x
    falls below ``settled`` (deep in the segregated basin: from there no run was seen to climb
    back, see docs/finite-cities.md).

    The defaults, 0.25 / 0.40 / 0.10, are for K = 9, T = 3 near rho_c (measured over 30720
    cities, docs/finite-cities.md): absorbed cities sit at x = 0.468 (sd 0.021) for N = 100 down
    to 0.449 (sd 0.003) for N = 1e5, none below 0.377, so ``lower`` is ten spreads below the
    plateau even at N = 100 and every level between 0.10 and 0.37 classifies the cities alike;
    random starts spread by 0.092 N^-1/2 in x; the trigger never re-armed; an escape takes
    237 (N = 100) to 274 (N = 1e5) time units from ``upper`` to ``lower``.
    """

    lower: float = JAM_THRESHOLD
    upper: float = 0.40
    settled: float = 0.10

    def __post_init__(self) -> None:
        for name in ("lower", "upper", "settled"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
                raise SchellingError(f"the criterion's {name} must be a number; got {value!r}")
            object.__setattr__(self, name, float(value))
        if not 0.0 < self.settled <= self.lower < self.upper < 1.0:
            raise SchellingError(
                "the unjamming criterion needs 0 < settled <= lower < upper < 1 (levels of the "
                f"interface density x); got settled={self.settled}, lower={self.lower}, "
                f"upper={self.upper}")

    def as_dict(self) -> dict[str, float]:
        return {"lower": self.lower, "upper": self.upper, "settled": self.settled}


DEFAULT_CRITERION = UnjammingCriterion()


def schmitt_unjamming_time(t: Sequence[float] | np.ndarray, x: Sequence[float] | np.ndarray,
                           lower: float, upper: float,
                           exact: Sequence[float] | np.ndarray = ()) -> float:
    """The unjamming time of a recorded trajectory x(t) under the Schmitt trigger.

    Scanning the records in order: the trigger starts armed (jammed); an armed trigger fires
    at the first record with ``x < lower`` (the run unjams there); a fired trigger re-arms at
    the first record with ``x > upper`` (the run counts as jammed again). Returns the time of
    the last firing not followed by a re-arming, NaN if the run ends jammed.

    ``exact``: times at which x is known to have fallen below ``lower`` exactly (the engine's
    first crossing in each segment of a run). The firing at record ``i`` is moved back to the
    earliest such time after the last re-arming record (or after the start) and no later than
    ``t[i]``: the records only bound the crossing, the engine knows it to one step.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.shape != x.shape or t.ndim != 1:
        raise SchellingError("t and x must be 1-D arrays of the same length")
    armed = True
    fired_at = -1
    rearmed_at = -1
    for i in range(len(x)):
        if armed and x[i] < lower:
            armed, fired_at = False, i
        elif not armed and x[i] > upper:
            armed, rearmed_at = True, i
    if armed or fired_at < 0:
        return math.nan
    # the last re-arming before this firing bounds where the crossing can be
    before = t[rearmed_at] if 0 <= rearmed_at < fired_at else -math.inf
    exact = np.asarray(exact, dtype=float)
    ok = exact[(exact > before) & (exact <= t[fired_at])] if exact.size else exact
    return float(ok.min()) if ok.size else float(t[fired_at])


# ---------------------------------------------------------------------------------------
# absorbing states
# ---------------------------------------------------------------------------------------
def movable(model: WellMixedParams, counts: np.ndarray) -> np.ndarray:
    """How many (origin, destination) residence pairs would change the city's state counts.

    ``sum_c sum_{s, s'} n_s (n_s' - delta_ss') c_s v_s' [p_c(s, s') > 0]`` over the agent types c
    (``c_s`` the agents of type c in a patch in state s, ``p_c`` the model's move rule, pairs
    inside one patch left out since their moves change nothing). For the paper's rule this is
    ``P_A + P_B`` with ``P_A = n_A W_A - D_A`` (docs/conventions.md, "Model A"): ``n_A`` A agents,
    ``W_A = sum_s n_s v_s [b_s < T]`` acceptable vacancies, ``D_A`` the pairs inside one patch.
    Zero exactly when the city is absorbed: no move can ever happen again (jammed for good).
    ``counts`` has the states on its last axis; the result has the other axes.
    """
    counts = np.asarray(counts, dtype=np.int64)
    st, tab = model.states, model.tables
    total = np.zeros(counts.shape[:-1], dtype=np.int64)
    for c, agents in enumerate((st.a, st.b)):
        origins = counts * agents  # residences holding a type-c agent, per state
        vacancies = counts * st.v
        if tab.factorises:  # [p_c(s, s') > 0] = [origin factor > 0] [destination factor > 0]
            o, d = (tab.origin[c] > 0).astype(np.int64), (tab.destination[c] > 0).astype(np.int64)
            total = total + (origins @ o) * (vacancies @ d)
            same = o * d
        else:
            allowed = (tab.pair[c] > 0).astype(np.int64)
            total = total + np.einsum("...s,st,...t->...", origins, allowed, vacancies)
            same = np.diagonal(allowed)
        total = total - (origins * st.v * same).sum(axis=-1)
    return total


# ---------------------------------------------------------------------------------------
# survival statistics
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SurvivalCurve:
    """A Kaplan-Meier survival curve with pointwise confidence limits.

    ``S[i]`` is the estimate of P(T > t) for ``t[i] <= t < t[i+1]``; ``t[0] = 0`` and
    ``S[0] = 1``; ``t_end`` is the last time observed (event or censoring), beyond which
    the curve says nothing; ``lo``/``hi`` are pointwise limits at level ``confidence`` (scipy's
    log-log transformed Greenwood interval, ``scipy.stats.ecdf(...).sf.confidence_interval(
    method="log-log")``). Where that interval is undefined (S = 1 before the first event,
    S = 0 after the last) the limits equal S.
    """

    t: np.ndarray
    S: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    n: int
    events: int
    t_end: float
    confidence: float = CONFIDENCE
    method: str = "Kaplan-Meier; pointwise log-log (exponential Greenwood) limits"

    def __call__(self, time: float | np.ndarray) -> np.ndarray:
        """S at ``time`` (right-continuous steps)."""
        i = np.searchsorted(self.t, np.asarray(time, dtype=float), side="right") - 1
        return self.S[np.clip(i, 0, None)]

    def as_dict(self) -> dict[str, list[float]]:
        return {"t": self.t.tolist(), "S": self.S.tolist(), "lo": self.lo.tolist(),
                "hi": self.hi.tolist()}


def kaplan_meier(times: Sequence[float] | np.ndarray, observed: Sequence[bool] | np.ndarray,
                 *, confidence: float = CONFIDENCE) -> SurvivalCurve:
    """The Kaplan-Meier estimate of the survival function from right-censored times.

    ``times[i]`` is the event time of run i if ``observed[i]``, else the time it was last seen
    without the event (its censoring time). Computed by :func:`scipy.stats.ecdf` on
    :class:`scipy.stats.CensoredData`; the confidence limits are scipy's log-log
    (Kalbfleisch-Prentice, "exponential Greenwood") pointwise intervals.
    """
    from scipy import stats

    times = np.asarray(times, dtype=float)
    observed = np.asarray(observed, dtype=bool)
    if times.ndim != 1 or times.shape != observed.shape or times.size == 0:
        raise SchellingError("times and observed must be non-empty 1-D arrays of one length")
    if not np.all(np.isfinite(times)) or np.any(times < 0):
        raise SchellingError("survival times must be finite and non-negative")
    if not 0 < confidence < 1:
        raise SchellingError(f"confidence must lie in (0, 1); got {confidence}")
    n_events = int(observed.sum())
    if n_events == 0:  # scipy needs one event; S = 1 throughout, the interval is degenerate
        return SurvivalCurve(t=np.array([0.0]), S=np.array([1.0]), lo=np.array([1.0]),
                             hi=np.array([1.0]), n=times.size, events=0,
                             t_end=float(times.max()), confidence=confidence)
    data = stats.CensoredData(uncensored=times[observed], right=times[~observed])
    sf = stats.ecdf(data).sf
    with np.errstate(all="ignore"), warnings.catch_warnings():
        # scipy warns that the log-log interval is undefined where S is 0 or 1
        warnings.simplefilter("ignore", RuntimeWarning)
        ci = sf.confidence_interval(confidence, method="log-log")
    S = sf.probabilities
    lo = np.where(np.isfinite(ci.low.probabilities), ci.low.probabilities, S)
    hi = np.where(np.isfinite(ci.high.probabilities), ci.high.probabilities, S)
    t = sf.quantiles
    keep = t > 0
    return SurvivalCurve(t=np.concatenate([[0.0], t[keep]]), S=np.concatenate([[1.0], S[keep]]),
                         lo=np.concatenate([[1.0], lo[keep]]), hi=np.concatenate([[1.0],
                                                                                  hi[keep]]),
                         n=times.size, events=n_events, t_end=float(times.max()),
                         confidence=confidence)


@dataclass(frozen=True)
class Estimate:
    """A value with a confidence interval (NaN where not identified; inf: unbounded)."""

    value: float
    lo: float
    hi: float
    method: str

    def as_list(self) -> list[float]:
        return [self.lo, self.hi]


def proportion_ci(k: int, n: int, *, confidence: float = CONFIDENCE) -> Estimate:
    """k successes in n trials: k/n with the Wilson score interval (scipy's binomtest).

    Used for P_unjam(t_max): every run is followed to t_max unless it unjams, so the
    Kaplan-Meier estimate at t_max is exactly k/n, and Wilson's interval stays honest at
    k = 0 and k = n where Greenwood's collapses to a point.
    """
    from scipy import stats

    if n < 1 or not 0 <= k <= n:
        raise SchellingError(f"need 0 <= k <= n and n >= 1; got k={k}, n={n}")
    ci = stats.binomtest(int(k), int(n)).proportion_ci(confidence, method="wilson")
    return Estimate(value=k / n, lo=float(ci.low), hi=float(ci.high), method="Wilson score")


def median_time(curve: SurvivalCurve) -> Estimate:
    """The median of the time to the event, where S first falls to 1/2 or below, with the
    Brookmeyer-Crowley interval: the times where the pointwise band contains 1/2 (from the
    first time the lower limit is <= 1/2 to the first time the upper limit is).

    Where the data end first: the median is NaN when S stays above 1/2 up to ``t_end`` (it
    lies beyond); the lower limit is ``t_end`` when even the lower band stays above 1/2 (the
    median exceeds t_end with that confidence); the upper limit is inf when the upper band
    does."""

    def first(values: np.ndarray, otherwise: float) -> float:
        i = np.flatnonzero(values <= 0.5)
        return float(curve.t[i[0]]) if i.size else otherwise

    return Estimate(value=first(curve.S, math.nan), lo=first(curve.lo, curve.t_end),
                    hi=first(curve.hi, math.inf), method="Kaplan-Meier median, "
                    "Brookmeyer-Crowley interval from the log-log band")


def conditional_median(times: np.ndarray, *, confidence: float = CONFIDENCE) -> Estimate:
    """The median of the unjamming times of the runs that unjammed, with the distribution-free
    order-statistic interval (:func:`scipy.stats.quantile_test`). It estimates the median time
    *given* that a city unjams when no run was left undecided at t_max."""
    from scipy import stats

    times = np.sort(np.asarray(times, dtype=float))
    if times.size == 0:
        return Estimate(math.nan, math.nan, math.nan, "no run unjammed")
    value = float(np.median(times))
    if times.size < 2:
        return Estimate(value, math.nan, math.nan, "one run: no interval")
    ci = stats.quantile_test(times, q=value, p=0.5).confidence_interval(confidence)
    lo = float(ci.low) if np.isfinite(ci.low) else -math.inf
    hi = float(ci.high) if np.isfinite(ci.high) else math.inf
    return Estimate(value, lo, hi, "order statistics (scipy.stats.quantile_test)")


# ---------------------------------------------------------------------------------------
# the deterministic prediction for one city
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Prediction:
    """What eq. (2) does from one city's start: ``verdict`` "unjams" (x falls below the
    criterion's ``lower`` at ``time``), "jams" (settles on an absorbing state at ``time``),
    "mixed" (settles on a flowing equilibrium above ``lower``) or "undecided" (neither by
    ``t_limit``)."""

    verdict: Verdict
    time: float


def predict_fate(model: WellMixedParams, initial: np.ndarray, *, rho: float | None = None,
                 criterion: UnjammingCriterion = DEFAULT_CRITERION,
                 t_limit: float = DEFAULT_PREDICT_LIMIT, points: int = 50) -> Prediction:
    """Integrate eq. (2) from one city's own start and say whether it jams.

    ``initial``: the city's patch counts per state (length ``model.n_states``; F0 = counts/N),
    or fractions F0 summing to 1. Its vacancy density is what it holds,
    ``rho = 1 - sum F0 (a + b)/K``; a given ``rho`` must match it. The integration
    (:func:`schelling.wellmixed.meanfield.integrate`, the converged adaptive integrator) runs
    in stretches of doubling length (500, 1000, ... up to 1e5 time units), recording x at
    ``points`` times per stretch, until x falls below ``criterion.lower`` (verdict "unjams",
    time by linear interpolation between records), the run settles (its documented criterion:
    "jams" or "mixed") or ``t_limit`` passes ("undecided").
    """
    from .meanfield import integrate

    F = np.asarray(initial, dtype=float)
    if F.shape != (model.n_states,) or np.any(F < 0) or not np.all(np.isfinite(F)):
        raise SchellingError(f"initial must be {model.n_states} non-negative counts or "
                             f"fractions of patches per state for K={model.K}")
    if F.sum() <= 0:
        raise SchellingError("initial holds no patch")
    F = F / F.sum()
    st = model.states
    rho_F = 1.0 - float(F @ (st.a + st.b)) / model.K
    if rho is not None and abs(check_rho(rho) - rho_F) > 1e-9:
        raise SchellingError(f"this start has vacancy density {rho_F:.10g}, not rho={rho}: "
                             "pass rho=None to use the start's own")
    check_rho(rho_F)
    weights = patch_interface_weights(model)
    x0 = float(F @ weights)
    if x0 < criterion.lower:
        return Prediction("unjams", 0.0)
    t_done, stretch = 0.0, 500.0
    while t_done < t_limit:
        span = min(stretch, t_limit - t_done)
        tr = integrate(model, rho_F, initial=F, t_max=span, stop_when_settled=True,
                       t_eval=np.linspace(0.0, span, points + 1))
        below = np.flatnonzero(tr.x < criterion.lower)
        if below.size:
            i = int(below[0])
            t0, t1, x0_, x1 = tr.t[i - 1], tr.t[i], tr.x[i - 1], tr.x[i]
            t_cross = t0 + (x0_ - criterion.lower) * (t1 - t0) / (x0_ - x1)
            return Prediction("unjams", float(t_done + t_cross))
        if tr.outcome == "jammed":
            return Prediction("jams", float(t_done + tr.t_settle))
        if tr.outcome in ("segregated", "mixed"):  # flowing, x never below lower
            return Prediction("mixed", float(t_done + tr.t_settle))
        F = np.clip(tr.F_end, 0.0, None)  # the integrator's round-off can leave -1e-30
        F /= F.sum()
        t_done += span
        stretch = min(2.0 * stretch, 1e5)
    return Prediction("undecided", math.nan)


# ---------------------------------------------------------------------------------------
# one city
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CityFate:
    """What happened to one random city, followed up to ``t_max``.

    ``status``: "unjammed" (the criterion fired at ``unjamming_time``), "absorbed" (no move
    possible any more, first seen at the record ``absorption_time``: jammed for good) or
    "jammed" (neither by t_max: censored, its fate unknown). An unjammed city that froze
    afterwards keeps status "unjammed" with ``absorbed`` True. ``leave_time``: the last record
    before the unjamming with x above the criterion's ``upper`` (where the escape left the
    jammed band; NaN if not unjammed), so ``unjamming_time - leave_time`` is the transit.
    ``rejammed`` counts re-armings of the trigger. ``rho_effective``: the vacancy density the
    city really holds (docs/conventions.md, "Initial city"). ``prediction`` is eq. (2) from
    this city's start (None if not asked).
    """

    replicate: int
    status: Status
    rho_effective: float
    unjamming_time: float
    leave_time: float
    absorbed: bool
    absorption_time: float
    t_end: float
    x0: float
    x_end: float
    moves: int
    segments: int
    rejammed: int
    initial_counts: np.ndarray = field(repr=False)
    prediction: Prediction | None = None

    @property
    def unjammed(self) -> bool:
        return self.status == "unjammed"

    def _repr_html_(self) -> str:  # a notebook shows it so
        from ..display import city_fate_html
        return city_fate_html(self)


def _segment_length(N: int, record_every: float) -> float:
    """Length of the stretches a city is simulated in, a whole number of records.

    Each stretch costs a fixed overhead (a call of ``simulate``, ~3 ms) and an unjammed city
    is simulated up to one stretch past the moment it can be let go (its segregated moves
    cost ~0.04 N moves per unit time at ~0.1 us each), so the length balancing the two over
    t ~ 1e4 is about sqrt(7e9 / N): 260 for N = 1e5, 8000 for N = 100. Cost only: the law of
    the process does not depend on it (each stretch restarts the exact engine from the
    counts: the process is Markov in its counts).
    """
    length = min(max(math.sqrt(7e9 / N), 100.0), 1e4)
    return max(1, round(length / record_every)) * record_every


def _segment_seed(seed: int, replicate: int, segment: int) -> int:
    """An integer seed for stretch ``segment >= 1`` of replicate ``replicate``."""
    ss = np.random.SeedSequence(seed, spawn_key=(int(replicate), int(segment)))
    return int(ss.generate_state(2, np.uint64)[0] >> np.uint64(1))


def _check_int(name: str, value: Any, minimum: int, what: str = "") -> int:
    label = f"{name} ({what})" if what else name
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise SchellingError(f"{label} must be an integer; got {name}={value!r}")
    if value < minimum:
        raise SchellingError(f"{label} must be at least {minimum}; got {name}={value}")
    return int(value)


def _check_positive(name: str, value: Any) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise SchellingError(f"{name} must be a positive number; got {name}={value!r}") from None
    if not (out > 0 and math.isfinite(out)):
        raise SchellingError(f"{name} must be a positive, finite number; got {name}={value}")
    return out


def _default_record_every(t_max: float) -> float:
    return t_max / 1000.0


def _follow_grid(model: WellMixedParams, N: int, t_max: float, record_every: float | None,
                 segment: float | None) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    """:func:`follow_city`'s grid of record times, their steps, stretch length
    and patch interface weights."""
    dt = _default_record_every(t_max) if record_every is None else _check_positive(
        "record_every", record_every)
    if dt > t_max:
        raise SchellingError(f"record_every must be at most t_max={t_max:g}; got "
                             f"record_every={dt:g}")
    n_rec = max(1, math.floor(t_max / dt * (1 + 1e-12)))
    grid = dt * np.arange(n_rec + 1)
    if grid[-1] < t_max * (1 - 1e-12):
        grid = np.append(grid, t_max)
    grid[-1] = min(grid[-1], t_max)
    if not N * t_max < 2**62:  # checked before the cast below, which would wrap silently
        raise SchellingError(f"following a city of N={N} patches to t_max={t_max:g}: "
                             f"N * t_max = {N * t_max:.3g} steps do not fit in 64 bits")
    step_of = np.floor(np.round(grid * N, 6)).astype(np.int64)  # the engine's floor(t N)
    length = _segment_length(N, dt) if segment is None else max(
        1, round(_check_positive("segment", segment) / dt)) * dt
    weights = patch_interface_weights(model)
    return grid, step_of, length, weights


def _run_stretch(model: WellMixedParams, N: int, rho: float, seed: int, replicate: int,
                 stretch: int, counts: np.ndarray | None, local_t: np.ndarray,
                 local_t_max: float, criterion: UnjammingCriterion, engine: str) -> Any:
    """Stretch ``stretch`` of :func:`follow_city`: the first from a random city, the others
    from ``counts`` with their own seed."""
    from .stochastic import simulate

    common = {"t_max": local_t_max, "t_eval": local_t, "jam_threshold": criterion.lower,
              "record_counts": True, "progress": False, "engine": engine}
    if stretch == 0:
        ens = simulate(model, N=N, rho=rho, seed=seed, replicate_ids=[replicate], **common)
    else:
        ens = simulate(model, N=N, rho=None, initial=counts,
                       seed=_segment_seed(seed, replicate, stretch), **common)
    return ens.to_xarray()


def _city_fate(model: WellMixedParams, replicate: int, t_rec: list[np.ndarray],
               x_rec: list[np.ndarray], tau: float, absorbed_at: float,
               counts0: np.ndarray | None, rho_eff: float, moves: int, stretch: int,
               criterion: UnjammingCriterion, predict: bool, predict_limit: float) -> CityFate:
    """The :class:`CityFate` of :func:`follow_city` from its records."""
    t_all = np.concatenate(t_rec)
    x_all = np.concatenate(x_rec)
    rejammed = _count_rearms(x_all, criterion)
    above = t_all[(x_all > criterion.upper) & (t_all < tau)] if np.isfinite(tau) else t_all[:0]
    leave = float(above.max()) if above.size else math.nan
    absorbed = bool(np.isfinite(absorbed_at))
    status: Status = "unjammed" if np.isfinite(tau) else ("absorbed" if absorbed else "jammed")
    prediction = None
    if predict:
        prediction = predict_fate(model, counts0, criterion=criterion, t_limit=predict_limit)
    return CityFate(
        replicate=int(replicate), status=status, rho_effective=rho_eff, unjamming_time=tau,
        leave_time=leave, absorbed=absorbed,
        absorption_time=absorbed_at, t_end=float(t_all[-1]), x0=float(x_all[0]),
        x_end=float(x_all[-1]), moves=moves, segments=stretch, rejammed=rejammed,
        initial_counts=counts0, prediction=prediction)


def follow_city(model: WellMixedParams, N: int, rho: float, t_max: float, *, seed: int,
                replicate: int = 0, criterion: UnjammingCriterion = DEFAULT_CRITERION,
                record_every: float | None = None, predict: bool = True,
                predict_limit: float = DEFAULT_PREDICT_LIMIT,
                segment: float | None = None, engine: str = "auto") -> CityFate:
    """Follow replicate ``replicate`` of a random city (N patches, vacancy density rho) until
    it is absorbed, or has unjammed and x < ``criterion.settled``, or until t_max.

    The city and its first stretch are replicate ``replicate`` of
    ``simulate(model, N=N, rho=rho, seed=seed, engine=engine, ...)``; stretch
    k >= 1 continues from the counts with seed ``SeedSequence(seed, spawn_key=(replicate,
    k))``. x is recorded every ``record_every`` (default t_max/1000); the engine's exact
    first crossing of ``criterion.lower`` in each stretch refines the unjamming time
    (:func:`schmitt_unjamming_time`). The absorption time is the first record at which no
    move is possible (:func:`movable`). ``segment``: the length of the stretches (default:
    chosen for speed, see :func:`_segment_length`); it changes the random numbers, never the
    law of the process. ``engine``: :func:`~schelling.wellmixed.stochastic.simulate`'s engine
    (every engine runs the same process, but each draws its own cities from one seed).
    """
    grid, step_of, length, weights = _follow_grid(model, N, t_max, record_every, segment)

    t_rec: list[np.ndarray] = []
    x_rec: list[np.ndarray] = []
    exact: list[float] = []
    counts = None
    counts0 = None
    moves = 0
    stretch = 0
    absorbed_at = math.nan
    start = 0  # index into grid of the stretch's first record
    tau = math.nan
    while True:
        stop = min(int(np.searchsorted(grid, grid[start] + length * (1 - 1e-12))),
                   len(grid) - 1)
        if stop <= start:
            stop = start + 1
        s0 = int(step_of[start])
        local_t = (step_of[start:stop + 1] - s0) / N
        local_t_max = float(local_t[-1])
        ds = _run_stretch(model, N, rho, seed, replicate, stretch, counts, local_t,
                          local_t_max, criterion, engine)
        rec_counts = ds["counts"].values[0]
        if stretch == 0:
            counts0 = rec_counts[0].copy()
            rho_eff = float(ds.attrs["rho_effective"])
        counts = ds["final_counts"].values[0].copy()
        moves += int(ds["moves"].values[0])
        first = float(ds["unjamming_time"].values[0])
        if np.isfinite(first):
            exact.append(s0 / N + first)
        t_seg = grid[start:stop + 1]
        x_seg = rec_counts @ weights / N
        # records shared by two stretches (the boundary) are kept once
        t_rec.append(t_seg if stretch == 0 else t_seg[1:])
        x_rec.append(x_seg if stretch == 0 else x_seg[1:])
        stretch += 1
        P = movable(model, rec_counts)
        frozen = np.flatnonzero(P == 0)
        t_all = np.concatenate(t_rec)
        x_all = np.concatenate(x_rec)
        tau = schmitt_unjamming_time(t_all, x_all, criterion.lower, criterion.upper, exact)
        if frozen.size:
            absorbed_at = float(t_seg[frozen[0]])
            break
        if np.isfinite(tau) and x_all[-1] < criterion.settled:
            break
        if stop >= len(grid) - 1:
            break
        start = stop

    return _city_fate(model, replicate, t_rec, x_rec, tau, absorbed_at, counts0, rho_eff,
                      moves, stretch, criterion, predict, predict_limit)

def fate_scalars(fate: CityFate) -> dict[str, Any]:
    """One city's fate as flat scalars (a row of a sweep's table; ``fate`` is its status)."""
    p = fate.prediction
    return {"fate": fate.status, "rho_effective": fate.rho_effective,
            "unjammed": int(fate.unjammed),
            "absorbed": int(fate.absorbed), "unjamming_time": fate.unjamming_time,
            "leave_time": fate.leave_time, "absorption_time": fate.absorption_time,
            "t_end": fate.t_end, "x0": fate.x0, "x_end": fate.x_end, "moves": fate.moves,
            "segments": fate.segments, "rejammed": fate.rejammed,
            "predicted": p.verdict if p is not None else "",
            "predicted_time": p.time if p is not None else math.nan,
            "initial_counts": json.dumps(fate.initial_counts.tolist(), separators=(",", ":"))}


def _count_rearms(x: np.ndarray, criterion: UnjammingCriterion) -> int:
    """How often the Schmitt trigger re-armed (x back above upper after falling below lower)."""
    armed, n = True, 0
    for value in x:
        if armed and value < criterion.lower:
            armed = False
        elif not armed and value > criterion.upper:
            armed, n = True, n + 1
    return n


# ---------------------------------------------------------------------------------------
# a batch of cities
# ---------------------------------------------------------------------------------------
class UnjammingResult(Ensemble):
    """Replicate cities near the jamming point and their survival curve, as a Dataset.

    Per replicate: ``status`` ("unjammed", "absorbed", "jammed": censored at t_max),
    ``unjamming_time`` (NaN unless unjammed), ``absorbed``, ``absorption_time``, ``x0``,
    ``x_end``, ``moves``, ``rejammed``, ``initial_counts`` (replicate, state) and, with
    ``predict``, ``predicted`` and ``predicted_time`` (:class:`Prediction`). Along ``t``: the
    Kaplan-Meier survival curve ``S`` with limits ``S_lo``, ``S_hi``. The attrs hold the
    provenance and the summary numbers (:meth:`summary`).
    """

    @property
    def survival(self) -> SurvivalCurve:
        d = self.data
        return SurvivalCurve(t=d["t"].values, S=d["S"].values, lo=d["S_lo"].values,
                             hi=d["S_hi"].values, n=self.n_replicates,
                             events=int(d.attrs["unjammed"]), t_end=float(d.attrs["t_max"]),
                             confidence=float(d.attrs["confidence"]))

    @property
    def p_unjam(self) -> Estimate:
        a = self.data.attrs
        return Estimate(a["p_unjam"], a["p_unjam_lo"], a["p_unjam_hi"], a["p_unjam_method"])

    @property
    def median_time(self) -> Estimate:
        a = self.data.attrs
        return Estimate(a["median_time"], a["median_time_lo"], a["median_time_hi"],
                        a["median_method"])

    def agreement(self) -> dict[str, int]:
        """Counts of (stochastic status, deterministic verdict) pairs; "agree" counts the
        decided runs whose fate is the prediction's (unjammed/unjams, absorbed/jams)."""
        if "predicted" not in self.data:
            raise SchellingError("this result has no predictions (run with predict=True)")
        status = self.data["status"].values.astype(str)
        verdict = self.data["predicted"].values.astype(str)
        out: dict[str, int] = {}
        for s, v in zip(status, verdict):
            key = f"{s}/{v}"
            out[key] = out.get(key, 0) + 1
        decided = np.isin(status, ["unjammed", "absorbed"]) & np.isin(verdict, ["unjams",
                                                                                 "jams"])
        agree = decided & (((status == "unjammed") & (verdict == "unjams"))
                           | ((status == "absorbed") & (verdict == "jams")))
        out["decided"] = int(decided.sum())
        out["agree"] = int(agree.sum())
        return out

    def summary(self) -> dict[str, Any]:
        """The numbers of the result as one JSON-ready dict (what ``--json`` prints)."""
        a = self.data.attrs
        out: dict[str, Any] = {
            "model": "WellMixed", "K": int(a["K"]),
            "T": None if a.get("T") in (None, "null") else int(a["T"]), "N": int(a["N"]),
            "rho": float(a["rho"]), "rho_effective": float(a["rho_effective"]),
            "t_max": float(a["t_max"]), "replicates": self.n_replicates, "seed": self.seed,
            "criterion": {"lower": a["lower"], "upper": a["upper"], "settled": a["settled"]},
            "unjammed": int(a["unjammed"]), "absorbed": int(a["absorbed"]),
            "censored": int(a["censored"]), "undecided": int(a["undecided"]),
            "p_unjam": self.p_unjam.value, "p_unjam_ci": self.p_unjam.as_list(),
            "p_unjam_method": self.p_unjam.method,
            "median_time": self.median_time.value, "median_time_ci": self.median_time.as_list(),
            "median_method": self.median_time.method,
            "median_time_unjammed": a["median_time_unjammed"],
            "median_time_unjammed_ci": [a["median_time_unjammed_lo"],
                                        a["median_time_unjammed_hi"]],
            "confidence": float(a["confidence"]),
            "survival": self.survival.as_dict(),
            "survival_method": a["survival_method"],
        }
        if "predicted" in self.data:
            out["agreement"] = self.agreement()
        return out

    def _repr_html_(self) -> str:  # a notebook shows it so
        from ..display import unjamming_html
        return unjamming_html(self)


def check_city_inputs(model: WellMixedParams, N: Any, rho: Any, t_max: Any, replicates: Any
                      ) -> tuple[int, float, float, int]:
    """Validate (N >= 2, 0 < rho < 1, t_max > 0, replicates >= 1), or a clear SchellingError."""
    if not isinstance(model, WellMixedParams):
        raise SchellingError(f"model must be a WellMixed(K, T); got {model!r}")
    N = _check_int("N", N, 2, "the number of patches")
    rho = check_rho(rho)
    t_max = _check_positive("t_max", t_max)
    replicates = _check_int("replicates", replicates, 1, "the number of cities")
    return N, rho, t_max, replicates


def unjamming(model: WellMixedParams, N: int, rho: float, t_max: float, replicates: int = 100,
              seed: SeedLike = None, *, criterion: UnjammingCriterion | None = None,
              record_every: float | None = None, predict: bool = True,
              predict_limit: float = DEFAULT_PREDICT_LIMIT, confidence: float = CONFIDENCE,
              progress: bool | None = None) -> UnjammingResult:
    """Survival of the jammed state in ``replicates`` random cities of N patches at rho.

    Each replicate i is :func:`follow_city` with ``replicate=i`` (so it gives the same city
    alone as in a batch). Returns the per-city fates, the Kaplan-Meier survival curve
    S(t) = P(still jammed at t) right-censored at t_max, P_unjam(t_max) = 1 - S(t_max) (the
    fraction unjammed, with its Wilson interval: no run is censored before t_max), the median
    unjamming time (where S reaches 1/2, NaN if fewer than half unjam by t_max) with its
    Brookmeyer-Crowley interval, and the median among the runs that unjammed with its
    order-statistic interval. With ``predict`` (default) each city's own start is also
    integrated with eq. (2) (:func:`predict_fate`).

    Errors (:class:`SchellingError`): N < 2, rho outside (0, 1), t_max <= 0, replicates < 1.
    """
    N, rho, t_max, replicates = check_city_inputs(model, N, rho, t_max, replicates)
    criterion = DEFAULT_CRITERION if criterion is None else criterion
    if not isinstance(criterion, UnjammingCriterion):
        raise SchellingError("criterion must be an UnjammingCriterion(lower, upper, settled)")
    predict_limit = _check_positive("predict_limit", predict_limit)
    used_seed = resolve_seed(seed)
    fates: list[CityFate] = []
    with bar(total=replicates, desc=f"unjamming N={N} rho={rho:g}", enabled=progress,
             unit="city") as pbar:
        for i in range(replicates):
            fates.append(follow_city(model, N, rho, t_max, seed=used_seed, replicate=i,
                                     criterion=criterion, record_every=record_every,
                                     predict=predict, predict_limit=predict_limit))
            pbar.update(1)
    return _result(model, N, rho, fates[0].rho_effective, t_max, used_seed, criterion, fates,
                   predict, confidence, record_every)


def survival_summary(times: np.ndarray, unjammed: np.ndarray, t_max: float, *,
                     confidence: float = CONFIDENCE) -> dict[str, Any]:
    """The survival numbers of a set of runs followed to t_max (unless they unjammed):
    the curve, P_unjam(t_max) with its Wilson interval, the Kaplan-Meier median and the
    median among unjammed runs, each with its interval."""
    times = np.asarray(times, dtype=float)
    unjammed = np.asarray(unjammed, dtype=bool)
    obs = np.where(unjammed, times, t_max)
    curve = kaplan_meier(obs, unjammed, confidence=confidence)
    k = int(unjammed.sum())
    return {"curve": curve, "p_unjam": proportion_ci(k, unjammed.size, confidence=confidence),
            "median": median_time(curve),
            "median_unjammed": conditional_median(times[unjammed], confidence=confidence)}


def _result(model: WellMixedParams, N: int, rho: float, rho_eff: float, t_max: float, seed: int,
            criterion: UnjammingCriterion, fates: list[CityFate], predict: bool,
            confidence: float, record_every: float | None) -> UnjammingResult:
    status = np.array([f.status for f in fates])
    tau = np.array([f.unjamming_time for f in fates])
    s = survival_summary(tau, status == "unjammed", t_max, confidence=confidence)
    curve, p, med, cmed = s["curve"], s["p_unjam"], s["median"], s["median_unjammed"]
    st = model.states
    data: dict[str, Any] = {
        "status": ("replicate", status.astype(str)),
        "unjamming_time": ("replicate", tau),
        "leave_time": ("replicate", np.array([f.leave_time for f in fates])),
        "absorbed": ("replicate", np.array([f.absorbed for f in fates], dtype=np.int8)),
        "absorption_time": ("replicate", np.array([f.absorption_time for f in fates])),
        "x0": ("replicate", np.array([f.x0 for f in fates])),
        "x_end": ("replicate", np.array([f.x_end for f in fates])),
        "moves": ("replicate", np.array([f.moves for f in fates], dtype=np.int64)),
        "rejammed": ("replicate", np.array([f.rejammed for f in fates], dtype=np.int64)),
        "initial_counts": (("replicate", "state"), np.array([f.initial_counts for f in fates])),
        "S": ("t", curve.S), "S_lo": ("t", curve.lo), "S_hi": ("t", curve.hi),
    }
    if predict:
        data["predicted"] = ("replicate", np.array([f.prediction.verdict for f in fates]))
        data["predicted_time"] = ("replicate", np.array([f.prediction.time for f in fates]))
    n_unj = int((status == "unjammed").sum())
    n_abs = int((status == "absorbed").sum())
    coords = {"replicate": np.arange(len(fates)), "t": curve.t,
              "state": np.arange(model.n_states), "a": ("state", np.array(st.a)),
              "b": ("state", np.array(st.b)), "v": ("state", np.array(st.v))}
    parameters = {"K": model.K, "T": model.T, "N": N, "rho": rho, "t_max": t_max,
                  "replicates": len(fates), **criterion.as_dict(), "predict": predict,
                  "record_every": record_every}
    attrs = provenance(
        model="WellMixed.unjamming", parameters=parameters, seed=seed, engine="auto",
        K=model.K, T=model.T, N=N, rho=rho, rho_effective=rho_eff, t_max=t_max,
        **criterion.as_dict(), unjammed=n_unj, absorbed=n_abs, censored=len(fates) - n_unj,
        undecided=len(fates) - n_unj - n_abs, confidence=confidence,
        p_unjam=p.value, p_unjam_lo=p.lo, p_unjam_hi=p.hi, p_unjam_method=p.method,
        median_time=med.value, median_time_lo=med.lo, median_time_hi=med.hi,
        median_method=med.method, median_time_unjammed=cmed.value,
        median_time_unjammed_lo=cmed.lo, median_time_unjammed_hi=cmed.hi,
        survival_method=curve.method,
        time_unit="N steps; the state at t is the state after floor(t N) steps")
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    ds["S"].attrs["long_name"] = "P(still jammed at t), Kaplan-Meier"
    ds["unjamming_time"].attrs["long_name"] = (f"first fall of x below {criterion.lower} "
                                               f"(Schmitt trigger, re-armed above "
                                               f"{criterion.upper}); NaN: not by t_max")
    return UnjammingResult(ds)
