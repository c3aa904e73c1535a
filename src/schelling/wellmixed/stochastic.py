"""Exact stochastic simulation of Model A (paper section II; docs/conventions.md, "Model A").

The process: ``N`` patches of ``K`` residences. One step draws two residences
uniformly and independently from all ``N*K`` (the same patch, even the same
residence, may come up twice); if the first holds an agent and the second is
vacant, the agent moves there with the probability the model's rule gives
(:mod:`schelling.rules`; the paper's: iff the destination patch holds strictly fewer
than ``T`` agents of the other type). One unit of time is ``N`` steps; the state at
time ``t`` is the state after ``floor(t N)`` steps.

Four engines simulate this one process exactly:

``engine="micro"``
    residences and agents, step by step (numba kernel
    :func:`schelling.wellmixed._kernels.micro_advance`). Its cost is one attempt per
    step, accepted or not.
``engine="rejection-free"``
    the counts ``n_s`` of patches per state. The probability that one step moves an
    A agent from a patch in state s to a *different* patch in state s' is
    ``n_s (n_s' - delta_ss') a_s v_s' P_A(s, s') / (N K)^2`` (the paper's rule:
    ``P_A = [b_s' < T]``; B alike); a move inside one patch changes nothing. The engine
    draws the number of steps up to the next move that changes the counts (geometric
    with the total of those probabilities) and then the move in proportion to them;
    for a rule with probabilities between 0 and 1 it proposes moves with an integer
    envelope of them and accepts each with the ratio (thinning, exact; see
    :mod:`schelling.wellmixed._kernels`).
    Its cost is per move, so it does not grow with the rejections that dominate
    near and below the jamming point, and it stops as soon as the city is
    absorbed (no move possible: jammed for good).

``engine="pairs"``
    the micro engine's process with only its steps that draw an agent and then a vacancy:
    they come with the constant probability ``q = n_agents V / (N K)^2`` a step, so the
    steps between them are geometric (drawn by inversion from a table, no logarithm) and
    the pair is uniform (numba kernel :func:`schelling.wellmixed._kernels.pairs_advance`).
    Its cost is per such candidate: q per step, a quarter or less of micro's.
``engine="auto"`` (the default)
    pairs or rejection-free, window by window, whichever the cost model finds cheaper for
    the chance that a step moves at the window's start, computed from the counts
    (:func:`move_rate`, :func:`run_auto`): the city changes hands between steps, the
    waiting time across a window boundary discarded (exact: memoryless).

All give the same law of ``n_s(t)`` at every ``N``, finite-N terms included; the
kernels are checked against the readable versions in
:mod:`schelling.wellmixed.reference`, and the engines against each other and
against the exact law of a tiny city in the tests.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from .. import rules as _rules
from ..errors import SchellingError
from ..progress import bar
from ..results import InterfaceEnsemble, provenance
from ..seeds import SeedLike, replicate_rng, resolve_seed
from ..validation import check_rho
from . import _kernels
from . import params as _declared
from .definition import WellMixedParams as WellMixed  # the parameters, not the facade
from .observables import interface_density, patch_interface_weights
from .params import check_simulation

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "AUTO_SWITCH_RATIO",
    "DEFAULT_JAM_THRESHOLD",
    "ENGINES",
    "WellMixedEnsemble",
    "agents_per_type",
    "city_from_counts",
    "counts_of_city",
    "envelope_quantum",
    "move_rate",
    "random_city",
    "random_counts",
    "run_auto",
    "simulate",
]

Engine = Literal["auto", "rejection-free", "pairs", "micro"]
#: The engines, and the default threshold on x below which a replicate counts as unjammed
#: (declared once, with the other parameters, in schelling.wellmixed.params).
ENGINES = _declared.ENGINES
DEFAULT_JAM_THRESHOLD = _declared.JAM_THRESHOLD
#: default number of record intervals when neither record_every nor t_eval is given
DEFAULT_RECORDS = 200

_MICRO_CHUNK = 1 << 16  # 64-bit words per call of the micro kernel (one word per step)
_RF_CHUNK = 1 << 16  # uniforms per refill of the rejection-free kernel
_RF_MAX_MOVES = 1 << 18  # moves per call of the rejection-free kernel (progress updates)

# engine="auto": the cost model behind its choice between its two engines. The pairs
# engine costs c_p per candidate, and meets q candidates a step (q = n_agents V / (N K)^2,
# fixed by the numbers of agents and vacancies); the rejection-free engine costs c_r per
# move that changes the counts, f moves a step, whatever the rejections. Rejection-free
# is the cheaper while f < (c_p / c_r) q. Measured with benchmarks/bench_engine_auto.py,
# section 1 (CPU ns, one core, K = 9, T = 3, N = 1000, random cities at rho = 0.1 .. 0.7,
# t = 0 .. 200; AMD EPYC, 2 cores shared with other work, load average 5 to 6), medians
# over the eight densities, two runs:
#     c_p = 31.8, 30.8   c_r = 130, 129   c_p / c_r = 0.244, 0.239
# Absolute costs move with the load; their ratio, which alone sets the choice, by 2%.
# A misjudged ratio costs speed only, never exactness.
AUTO_PAIRS_NS_PER_CANDIDATE = 31.0  # c_p
AUTO_RF_NS_PER_MOVE = 130.0  # c_r
#: auto runs rejection-free while the moves per step f < AUTO_SWITCH_RATIO q
AUTO_SWITCH_RATIO = AUTO_PAIRS_NS_PER_CANDIDATE / AUTO_RF_NS_PER_MOVE
_AUTO_HYSTERESIS = 0.15  # switch only once f is this far (relative) past the break-even
_AUTO_PAIRS_WINDOW = 1 << 16  # candidates expected per window of the pairs engine
_AUTO_RF_WINDOW = 1 << 13  # moves expected per window of the rejection-free engine
_AUTO_GROWTH = 64  # windows double while the engine stays, up to this many base lengths
#: pairs windows before the city has unjammed (or between close records): kernel calls of this
#: many candidates expected
_AUTO_JAMMED_STRETCH = 1 << 12
#: pairs windows after it: a stretch between records with this many candidates expected, or
#: more, is run by counting them (binomial) instead of drawing the steps between them
_AUTO_COUNT_MIN = 256
#: ... and a stretch holds this many candidates expected at most (its words: 8 bytes each)
_AUTO_COUNT_MAX = 1 << 18


# ---------------------------------------------------------------------------------
# the result
# ---------------------------------------------------------------------------------
@dataclass
class _Deferred:
    """What a Dataset of Model A's runs is made of, as numpy arrays: built into one only when
    asked for (xarray costs the command line more than a short run)."""

    data: dict[str, tuple[Any, np.ndarray]]
    coords: dict[str, Any]
    attrs: dict[str, Any]

    def build(self) -> xr.Dataset:
        import xarray as xr

        ds = xr.Dataset(self.data, coords=self.coords, attrs=self.attrs)
        ds["x"].attrs["long_name"] = "interface density (patch average)"
        ds["unjamming_time"].attrs["long_name"] = (f"first time x < {self.attrs['jam_threshold']}"
                                                   " (NaN: never)")
        return ds


class WellMixedEnsemble(InterfaceEnsemble):
    """Replicate runs of Model A: an xarray Dataset with dims (replicate, t, state).

    Variables: ``x`` (replicate, t), the patch-averaged interface density
    (docs/conventions.md, "Interface density"); ``final_counts`` (replicate, state), patches
    per state at ``t_max``;
    ``unjamming_time`` (replicate), the first time x fell below ``jam_threshold``
    (NaN if never, exact to one step); ``moves`` (replicate), moves that changed
    the counts; with ``record_counts=True`` also ``counts`` (replicate, t, state); with
    ``engine="auto"`` also ``pairs_time_fraction`` and ``engine_switches`` (replicate).
    The state coordinate carries ``a``, ``b``, ``v``. Attributes: the provenance,
    with ``n_A``, ``n_B``, ``rho_effective`` and ``jam_threshold``.

    :func:`simulate` hands over the arrays; the Dataset (:attr:`data`) is built on first use,
    so a summary read from :attr:`attrs`, :attr:`x_final`, :attr:`unjamming_times`,
    :attr:`moves` and :attr:`replicate_ids` never imports xarray.
    """

    def __init__(self, data: xr.Dataset | None = None, *,
                 deferred: _Deferred | None = None) -> None:
        if (data is None) == (deferred is None):
            raise TypeError("give the Dataset or its parts, not both")
        self._data = data
        self._deferred = deferred

    @property  # type: ignore[override]
    def data(self) -> xr.Dataset:
        if self._data is None:
            assert self._deferred is not None
            self._data = self._deferred.build()
        return self._data

    @data.setter
    def data(self, value: xr.Dataset) -> None:
        self._data, self._deferred = value, None

    def _array(self, name: str) -> np.ndarray:
        if self._data is None and self._deferred is not None:
            held = self._deferred.data.get(name) or self._deferred.coords.get(name)
            return np.asarray(held[1] if isinstance(held, tuple) else held)
        return self.data[name].values

    @property
    def attrs(self) -> dict[str, Any]:
        """The provenance attributes (those of the Dataset)."""
        return self._deferred.attrs if self._data is None and self._deferred else \
            dict(self.data.attrs)

    @property
    def seed(self) -> int:
        return int(self.attrs["seed"])

    @property
    def n_replicates(self) -> int:
        return len(self.replicate_ids)

    @property
    def replicate_ids(self) -> list[int]:
        return self._array("replicate").tolist()

    @property
    def t(self) -> np.ndarray:
        return self._array("t")

    @property
    def x_final(self) -> np.ndarray:
        """x at the last recorded time, per replicate."""
        return self._array("x")[:, -1]

    @property
    def unjamming_times(self) -> np.ndarray:
        """:attr:`unjamming_time` as a numpy array."""
        return self._array("unjamming_time")

    @property
    def moves(self) -> np.ndarray:
        """Per replicate, the moves that changed the counts."""
        return self._array("moves")

    @property
    def unjamming_time(self) -> xr.DataArray:
        """Per replicate, the first time x < jam_threshold (NaN if it never did)."""
        return self.data["unjamming_time"]

    @property
    def jam_threshold(self) -> float:
        return float(self.attrs["jam_threshold"])

    @property
    def jammed_fractions(self) -> np.ndarray:
        """:attr:`jammed_fraction` as a numpy array over :attr:`t`."""
        tu = self.unjamming_times[:, None]
        still = ~(tu <= self.t[None, :])  # NaN compares False: never unjammed
        return still.mean(axis=0)

    @property
    def jammed_fraction(self) -> xr.DataArray:
        """At each t, the fraction of replicates whose x has not yet fallen below the
        threshold (unjamming time > t, or never)."""
        import xarray as xr

        return xr.DataArray(self.jammed_fractions, coords={"t": self.data["t"]}, dims=("t",),
                            name="jammed_fraction")

    @property
    def final_counts(self) -> xr.DataArray:
        return self.data["final_counts"]

    @property
    def final_F(self) -> xr.DataArray:
        """Final fractions of patches per state, F = counts / N."""
        return self.final_counts / int(self.data.attrs["N"])

    @property
    def n_A(self) -> int:
        return int(self.attrs["n_A"])

    @property
    def n_B(self) -> int:
        return int(self.attrs["n_B"])

    @property
    def rho_effective(self) -> float:
        return float(self.attrs["rho_effective"])

    def first_time_below(self, threshold: float) -> xr.DataArray:
        """Per replicate, the first *recorded* time with x < threshold (NaN if none).

        For another threshold than the run's; resolution is that of the time grid.
        """
        below = (self.x < threshold).values
        hit = below.any(axis=1)
        first = np.where(hit, self.t[np.argmax(below, axis=1)], np.nan)
        import xarray as xr

        return xr.DataArray(first, coords={"replicate": self.data["replicate"]},
                            dims=("replicate",), name="first_time_below")

    def summary(self) -> xr.Dataset:
        """x_mean, x_sem and jammed_fraction over t, in one Dataset."""
        import xarray as xr

        return xr.Dataset({"x_mean": self.x_mean, "x_sem": self.x_sem,
                           "jammed_fraction": self.jammed_fraction}, attrs=self.data.attrs)


# ---------------------------------------------------------------------------------
# validation and set-up
# ---------------------------------------------------------------------------------
def agents_per_type(N: int, K: int, rho: float) -> int:
    """Agents of each type in a random city: ``round((1 - rho)/2 * N K)`` (docs/conventions.md).

    Python's ``round`` (to nearest, halves to even), so the two types are always
    equal in number and the vacancy density actually simulated is
    ``1 - 2 n_A / (N K)``. With a fraction phi of A agents:
    :func:`schelling.rules.agent_numbers`.
    """
    return round((1.0 - rho) / 2.0 * N * K)


#: The largest envelope quantum of the rejection-free engine.
_MAX_QUANTUM = 1 << 16


def envelope_quantum(NK: int) -> int:
    """Q of the rejection-free engine's integer envelopes ``ceil(Q p)`` of probabilities p
    between 0 and 1: the largest power of two up to 2**16 with ``NK Q <= 2**26``, so that
    its totals (at most ``(NK Q)^2``) stay below 2**52, exact in a double. (Factors that
    are all 0 or 1 use Q = 1.)"""
    Q = 1
    while Q < _MAX_QUANTUM and NK * 2 * Q <= 1 << 26:
        Q *= 2
    return Q


def _time_grid(t_max: float, record_every: float | None, t_eval: Any) -> np.ndarray:
    if t_eval is not None:
        if record_every is not None:
            raise SchellingError("give either record_every or t_eval, not both")
        t = np.asarray(t_eval, dtype=float)
        if t.ndim != 1 or t.size == 0:
            raise SchellingError("t_eval must be a non-empty 1-D array of times")
        if not np.all(np.isfinite(t)) or t[0] < 0 or t[-1] > t_max or np.any(np.diff(t) < 0):
            raise SchellingError(
                f"t_eval must be sorted, finite times between 0 and t_max = {t_max}; "
                f"got t_eval from {t.min()} to {t.max()}"
            )
        return t
    if record_every is None:
        record_every = t_max / DEFAULT_RECORDS
    try:
        dt = float(record_every)
    except (TypeError, ValueError):
        raise SchellingError(f"record_every must be a positive number; got {record_every!r}"
                             ) from None
    if not (dt > 0 and math.isfinite(dt)):
        raise SchellingError(f"record_every must be a positive number; got {record_every}")
    n = math.floor(t_max / dt * (1 + 1e-12))
    if n > 10**7:
        raise SchellingError(f"record_every = {dt} gives {n} records up to t_max = {t_max}: "
                             "choose a larger record_every")
    t = dt * np.arange(n + 1)
    if t[-1] < t_max * (1 - 1e-12):
        t = np.append(t, t_max)
    t[-1] = min(t[-1], t_max)
    return t


def _steps_of(t: np.ndarray, N: int) -> np.ndarray:
    """floor(t N), forgiving the rounding of t N (3 * 0.1 = 0.30000000000000004)."""
    return np.floor(np.round(np.asarray(t, dtype=float) * N, 6)).astype(np.int64)


def random_city(rng: np.random.Generator, N: int, K: int, n_A: int, n_B: int) -> np.ndarray:
    """Residences (0 vacant, 1 A, 2 B) of a random city: ``n_A`` A's and ``n_B`` B's
    placed uniformly at random over the ``N K`` residences (docs/conventions.md, "Initial city")."""
    occ = np.zeros(N * K, dtype=np.int8)
    occ[:n_A] = 1
    occ[n_A:n_A + n_B] = 2
    rng.shuffle(occ)
    return occ


def city_from_counts(model: WellMixed, counts: np.ndarray) -> np.ndarray:
    """Residences of a city with ``counts[s]`` patches in state s (patches in state
    order; within a patch the A's, then the B's, then the vacancies)."""
    st = model.states
    patch = np.zeros((len(st), model.K), dtype=np.int8)
    for s in range(len(st)):
        patch[s, :st.a[s]] = 1
        patch[s, st.a[s]:st.a[s] + st.b[s]] = 2
    return np.repeat(patch, counts, axis=0).reshape(-1)


def random_counts(model: WellMixed, rng: np.random.Generator, N: int, n_A: int, n_B: int
                  ) -> np.ndarray:
    """Patches per state of a random city (docs/conventions.md, "Initial city"): the law of
    ``counts_of_city(model, random_city(rng, N, K, n_A, n_B))``, drawn without laying out
    the residences (:func:`schelling.wellmixed._kernels.random_counts`: about one 64-bit
    word per two residences), for the engines that need the counts alone."""
    counts = np.zeros(model.n_states, dtype=np.int64)
    index = np.ascontiguousarray(model.states.index, dtype=np.int64)
    words = rng.bit_generator.random_raw(N * model.K // 2 + 64)
    while _kernels.random_counts(words, N, model.K, n_A, n_B, index, counts) < 0:
        counts[:] = 0  # (all but never: a redraw per 2**32 / (N K) halves)
        words = np.concatenate([words, rng.bit_generator.random_raw(64)])
    return counts


def patch_states(model: WellMixed, occ: np.ndarray) -> np.ndarray:
    """The state number of each patch of the residences ``occ`` (int16, or int32 for
    more than 32767 states)."""
    by_patch = occ.reshape(-1, model.K)
    a = (by_patch == 1).sum(axis=1)
    b = (by_patch == 2).sum(axis=1)
    dtype = np.int16 if model.n_states < 2**15 else np.int32
    return model.states.index[a, b].astype(dtype)


def counts_of_city(model: WellMixed, occ: np.ndarray) -> np.ndarray:
    """Patches per state of the residences ``occ``."""
    return np.bincount(patch_states(model, occ), minlength=model.n_states).astype(np.int64)


def _city_numbers(model: WellMixed, N: int, rho: float | None, initial: Any
                  ) -> tuple[np.ndarray | None, int, int, float | None]:
    """(initial counts or None, n_A, n_B, rho) of the city a run starts from."""
    K = model.K
    if initial is not None:
        counts0 = _check_initial(model, N, initial)
        n_A = int(counts0 @ model.states.a)
        n_B = int(counts0 @ model.states.b)
        if rho is not None:
            rho = check_rho(rho)
            want = _rules.agent_numbers(rho, model.phi, N, K)
            if want != (n_A, n_B):
                what = (f"{n_A} agents of each type" if n_A == n_B
                        else f"{n_A} A and {n_B} B agents")
                gives = (f"{want[0]}" if want[0] == want[1] else f"{want[0]} A and {want[1]} B")
                raise SchellingError(f"initial city holds {what}, but rho={rho} gives "
                                     f"{gives}: pass rho=None with initial")
        return counts0, n_A, n_B, rho
    if rho is None:
        raise SchellingError("give rho (the vacancy density) or an initial city")
    rho = check_rho(rho)
    n_A, n_B = _rules.agent_numbers(rho, model.phi, N, K)
    if min(n_A, n_B) < 1:
        raise SchellingError(f"rho={rho} with N*K={N * K} residences leaves no agents"
                             + ("" if model.phi == _rules.DEFAULT_PHI else
                                f" of one type (phi={model.phi:g}: {n_A} A, {n_B} B)"))
    if N * K - n_A - n_B < 1:
        per_type = (f"{n_A} agents per type" if n_A == n_B else f"{n_A} A and {n_B} B agents")
        raise SchellingError(f"rho={rho} with N*K={N * K} residences leaves no vacancy "
                             f"after rounding to {per_type}: raise N or rho")
    return None, n_A, n_B, rho


def _check_initial(model: WellMixed, N: int, initial: Any) -> np.ndarray:
    counts = np.asarray(initial)
    if counts.shape != (model.n_states,):
        raise SchellingError(
            f"initial must give the number of patches in each of the {model.n_states} states "
            f"(a, b, v) of K={model.K}, in the order of model.states; got shape {counts.shape}"
        )
    if not np.issubdtype(counts.dtype, np.number) or np.any(counts != np.round(counts)) \
            or np.any(counts < 0):
        raise SchellingError("initial must hold non-negative whole numbers of patches")
    counts = counts.astype(np.int64)
    if int(counts.sum()) != N:
        raise SchellingError(f"initial counts must sum to N = {N} patches; they sum to "
                             f"{int(counts.sum())}")
    n_A = int(counts @ model.states.a)
    n_B = int(counts @ model.states.b)
    if model.phi == _rules.DEFAULT_PHI:
        if n_A != n_B:
            raise SchellingError(f"initial city must hold as many A agents as B agents; "
                                 f"it holds {n_A} A and {n_B} B")
    elif n_A != round(model.phi * (n_A + n_B)):
        raise SchellingError(f"initial city must hold a fraction phi={model.phi:g} of A agents "
                             f"(round(phi (n_A + n_B)) = {round(model.phi * (n_A + n_B))}); "
                             f"it holds {n_A} A and {n_B} B")
    return counts


@dataclass
class _Run:
    counts: np.ndarray  # (n_records, n_states)
    unjam_step: int
    moves: int
    accepted: int
    steps: int


class _Statics:
    """Per-model arrays for the kernels (built once per simulate call, for N K residences)."""

    def __init__(self, model: WellMixed, NK: int = 1) -> None:
        st = model.states
        K = model.K
        tab = model.tables
        i64 = np.int64
        self.index = np.array(st.index, dtype=i64)
        self.weights = np.array(patch_interface_weights(model), dtype=float)
        a, b, v = (np.array(z, dtype=i64) for z in (st.a, st.b, st.v))
        self.agents = a + b  # agents per patch, by state
        padded = -np.ones((K + 2, K + 2), dtype=i64)
        padded[:K + 1, :K + 1] = st.index
        self.minusA = np.where(a > 0, padded[a - 1, b], -1).astype(i64)
        self.minusB = np.where(b > 0, padded[a, b - 1], -1).astype(i64)
        self.plusA = np.where(v > 0, padded[a + 1, b], -1).astype(i64)
        self.plusB = np.where(v > 0, padded[a, b + 1], -1).astype(i64)
        # the micro kernel's tables, by agent type (row 0: A, row 1: B)
        # (None where the rule does not need a table: numba compiles each case apart)
        dest_binary = bool(np.all((tab.destination == 0.0) | (tab.destination == 1.0)))
        self.accepts = (tab.destination > 0).astype(np.int8)
        self.pair_tab = None if tab.factorises else np.ascontiguousarray(tab.pair)
        self.o_tab = (None if tab.origin_trivial or not tab.factorises
                      else np.ascontiguousarray(tab.origin))
        self.d_tab = (None if (tab.origin_trivial and dest_binary) or not tab.factorises
                      else np.ascontiguousarray(tab.destination))
        self.leave = np.stack([self.minusA, self.minusB])
        self.arrive = np.stack([self.plusA, self.plusB])
        self._rejection_free_tables(model, a, b, v, NK)

    def _rejection_free_tables(self, model: WellMixed, a: np.ndarray, b: np.ndarray,
                               v: np.ndarray, NK: int) -> None:
        """Integer envelopes o^ = ceil(o Q_o), d^ = ceil(d Q_d) and the thinning ratios."""
        st = model.states
        K = model.K
        tab = model.tables
        i64 = np.int64

        def binary(t: np.ndarray) -> bool:
            return bool(np.all((t == 0.0) | (t == 1.0)))

        Q = envelope_quantum(NK)
        self.Q_o = 1 if binary(tab.origin) else Q
        self.Q_d = 1 if binary(tab.destination) else Q
        o_hat = np.ceil(tab.origin * self.Q_o).astype(i64)
        d_hat = np.ceil(tab.destination * self.Q_d).astype(i64)
        # the four weightings (A origin, A destination, B origin, B destination),
        # grouped by level: a, b, b, a; within a level the other count ascending
        self.factor = np.stack([a * o_hat[0], v * d_hat[0], b * o_hat[1], v * d_hat[1]])
        self.same = np.stack([self.factor[0] * self.factor[1], self.factor[2] * self.factor[3]])
        self.level_of = np.stack([a, b, b, a])
        self.members = -np.ones((4, K + 1, K + 1), dtype=i64)
        self.n_members = np.zeros((4, K + 1), dtype=i64)
        for kind in range(4):
            for L in range(K + 1):
                others = np.arange(K + 1 - L)
                row = st.index[L, others] if kind in (0, 3) else st.index[others, L]
                self.members[kind, L, :len(row)] = row
                self.n_members[kind, L] = len(row)
        with np.errstate(divide="ignore", invalid="ignore"):
            self.r_o = np.where(o_hat > 0, tab.origin * self.Q_o / o_hat, 0.0)
            self.r_d = np.where(d_hat > 0, tab.destination * self.Q_d / d_hat, 0.0)
            if not tab.factorises:
                env = o_hat[:, :, None] * d_hat[:, None, :]
                self.r_pair = np.where(env > 0, tab.pair * (self.Q_o * self.Q_d) / env, 0.0)
        if tab.factorises:  # None: no thinning needed (numba compiles each case apart)
            self.r_pair = None
            if binary(self.r_o) and binary(self.r_d):
                self.r_o = self.r_d = None
        else:
            self.r_o = self.r_d = None
        self.NK2 = float(NK) * float(NK) * self.Q_o * self.Q_d


def _new_ctl(counts: np.ndarray, weights: np.ndarray, threshold: float, N: int
             ) -> tuple[np.ndarray, np.ndarray]:
    ctl = np.zeros(_kernels.N_CTL, dtype=np.int64)
    x0 = float(counts @ weights)
    ctl[_kernels.UNJAM] = 0 if x0 < threshold * N else -1
    return ctl, np.array([x0])


def run_micro(model: WellMixed, occ: np.ndarray, rec_steps: np.ndarray,
              rng: np.random.Generator, threshold: float, *, statics: _Statics | None = None,
              chunk: int = _MICRO_CHUNK, on_steps: Callable[[int], None] | None = None) -> _Run:
    """Run the microscopic kernel on residences ``occ`` (modified in place) up to the
    last of ``rec_steps``, drawing one 64-bit word per attempt from ``rng``."""
    statics = statics or _Statics(model, occ.shape[0])
    K = model.K
    N = occ.shape[0] // K
    ps = patch_states(model, occ)
    counts = np.bincount(ps, minlength=model.n_states).astype(np.int64)
    rec_counts = np.zeros((len(rec_steps), model.n_states), dtype=np.int64)
    ctl, xsum = _new_ctl(counts, statics.weights, threshold, N)
    rec_steps = np.ascontiguousarray(rec_steps, dtype=np.int64)
    before = 0
    S_end = int(rec_steps[-1])
    s = statics
    left = np.zeros(0, dtype=np.uint64)  # words a step left unused at the end of a buffer
    while True:
        # about one word per attempt: never draw many more than the run can use
        fresh = rng.bit_generator.random_raw(min(chunk, S_end - int(ctl[_kernels.STEP]) + 64))
        words = np.concatenate([left, fresh]) if left.size else fresh
        _kernels.micro_advance(words, occ, ps, counts, s.accepts, s.leave, s.arrive, s.weights,
                               K, threshold * N, rec_steps, rec_counts, ctl, xsum, s.o_tab,
                               s.d_tab, s.pair_tab)
        left = words[ctl[_kernels.POS]:]
        if on_steps is not None:
            on_steps(int(ctl[_kernels.STEP]) - before)
            before = int(ctl[_kernels.STEP])
        if ctl[_kernels.STATUS] == _kernels.DONE:
            break
    return _Run(counts=rec_counts, unjam_step=int(ctl[_kernels.UNJAM]),
                moves=int(ctl[_kernels.MOVES]), accepted=int(ctl[_kernels.ACCEPTED]),
                steps=int(ctl[_kernels.STEP]))


def run_rejection_free(model: WellMixed, counts: np.ndarray, rec_steps: np.ndarray,
                       rng: np.random.Generator, threshold: float, *,
                       statics: _Statics | None = None, chunk: int = _RF_CHUNK,
                       max_moves: int = _RF_MAX_MOVES,
                       on_steps: Callable[[int], None] | None = None) -> _Run:
    """Run the rejection-free kernel from ``counts`` (modified in place) up to the
    last of ``rec_steps``, drawing uniforms from ``rng`` (``rng.random``)."""
    N = int(counts.sum())
    NK = N * model.K
    statics = statics or _Statics(model, NK)
    rec_counts = np.zeros((len(rec_steps), model.n_states), dtype=np.int64)
    ctl, xsum = _new_ctl(counts, statics.weights, threshold, N)
    rec_steps = np.ascontiguousarray(rec_steps, dtype=np.int64)
    size = min(chunk, 1024)  # grows to `chunk`: short runs draw few numbers
    u = rng.random(size)
    before = 0
    s = statics
    while True:
        _kernels.rejection_free_advance(
            u, counts, s.factor, s.level_of, s.members, s.n_members, s.same,
            s.minusA, s.minusB, s.plusA, s.plusB, s.r_o, s.r_d, s.r_pair, s.weights, s.NK2,
            threshold * N, rec_steps, rec_counts, ctl, xsum, max_moves)
        if on_steps is not None:
            on_steps(int(ctl[_kernels.STEP]) - before)
            before = int(ctl[_kernels.STEP])
        status = ctl[_kernels.STATUS]
        if status == _kernels.DONE:
            break
        if status == _kernels.NEED_NUMBERS:  # keep the unused numbers, append fresh ones
            size = min(2 * size, chunk)
            u = np.concatenate([u[ctl[_kernels.POS]:], rng.random(size)])
            ctl[_kernels.POS] = 0
    return _Run(counts=rec_counts, unjam_step=int(ctl[_kernels.UNJAM]),
                moves=int(ctl[_kernels.MOVES]), accepted=int(ctl[_kernels.MOVES]),
                steps=int(ctl[_kernels.STEP]))

def geometric_tables(q: float) -> tuple[np.ndarray, np.ndarray]:
    """``cdf[g] = 1 - (1 - q)^g`` for g = 0 .. L and its guide table (``guide[c]``: the
    smallest g with ``cdf[g] > c / m``), ``L = clip(ceil(16 / q), 64, 8192)``, ``m = 4 L``:
    the pairs kernel's geometric numbers of steps by inversion, without a logarithm. (The
    guide only says where the search starts: its length changes the speed, never the g
    found; four cells per table entry leave the search about one comparison.)"""
    if not 0.0 < q < 1.0:
        raise SchellingError(f"the pairs engine needs 0 < q < 1; got q = {q}")
    L = int(min(8192, max(64, math.ceil(16.0 / q))))
    cdf = -np.expm1(np.arange(L + 1) * math.log1p(-q))
    m = 4 * L
    guide = np.searchsorted(cdf, np.arange(m) / m, side="right").astype(np.int64)
    return cdf, guide


class _Pairs:
    """The pairs engine's state: the patch of every agent and of every vacancy, the type of
    every agent and the state of every patch (from residences ``occ``: agents in the
    order of their residences, vacancies likewise)."""

    def __init__(self, model: WellMixed, occ: np.ndarray) -> None:
        K = model.K
        NK = occ.shape[0]
        agents = np.flatnonzero(occ)
        # int32 patch numbers where they fit: the two tables stay in the nearest cache
        patch_t = np.int32 if NK // K < 2**31 else np.int64
        self.agent_patch = (agents // K).astype(patch_t)
        self.agent_type = occ[agents].astype(np.int8)
        self.vac_patch = (np.flatnonzero(occ == 0) // K).astype(patch_t)
        self.ps = patch_states(model, occ)
        #: the probability that one step draws an agent, then a vacancy (constant)
        self.q = agents.size * self.vac_patch.size / (float(NK) * float(NK))
        self.cdf, self.guide = geometric_tables(self.q)

    def candidates(self, s: _Statics, words: np.ndarray, n: int, counts: np.ndarray,
                   ctl: np.ndarray) -> int:
        """Apply up to n candidates, their steps counted by the caller
        (:func:`schelling.wellmixed._kernels.pairs_candidates`); return how many."""
        return int(_kernels.pairs_candidates(words, n, self.agent_patch, self.agent_type,
                                             self.vac_patch, self.ps, counts, s.accepts,
                                             s.leave, s.arrive, ctl, s.o_tab, s.d_tab,
                                             s.pair_tab))

    def advance(self, s: _Statics, words: np.ndarray, counts: np.ndarray, thresholdN: float,
                rec_steps: np.ndarray, rec_counts: np.ndarray, ctl: np.ndarray,
                xsum: np.ndarray, stop: int = -1) -> None:
        _kernels.pairs_advance(words, self.agent_patch, self.agent_type, self.vac_patch,
                               self.ps, counts, s.accepts, s.leave, s.arrive, s.weights,
                               self.cdf, self.guide, thresholdN, rec_steps, rec_counts, ctl,
                               xsum, stop,
                               s.o_tab, s.d_tab, s.pair_tab)


def _pairs_words(pairs: _Pairs, ctl: np.ndarray, end: int, chunk: int) -> int:
    """Words for about the candidates a pairs engine meets up to step ``end`` (two each)."""
    ahead = max(0, end - int(ctl[_kernels.STEP]))
    return int(min(chunk, 2.05 * pairs.q * ahead + 64))


def run_pairs(model: WellMixed, occ: np.ndarray, rec_steps: np.ndarray,
              rng: np.random.Generator, threshold: float, *, statics: _Statics | None = None,
              chunk: int = _MICRO_CHUNK, on_steps: Callable[[int], None] | None = None) -> _Run:
    """Run the pairs kernel (:func:`schelling.wellmixed._kernels.pairs_advance`) from the
    residences ``occ`` up to the last of ``rec_steps``, drawing 64-bit words from ``rng``."""
    statics = statics or _Statics(model, occ.shape[0])
    N = occ.shape[0] // model.K
    pairs = _Pairs(model, occ)
    counts = np.bincount(pairs.ps, minlength=model.n_states).astype(np.int64)
    rec_counts = np.zeros((len(rec_steps), model.n_states), dtype=np.int64)
    ctl, xsum = _new_ctl(counts, statics.weights, threshold, N)
    rec_steps = np.ascontiguousarray(rec_steps, dtype=np.int64)
    S_end = int(rec_steps[-1])
    words = rng.bit_generator.random_raw(_pairs_words(pairs, ctl, S_end, chunk))
    while True:
        before = int(ctl[_kernels.STEP])
        pairs.advance(statics, words, counts, threshold * N, rec_steps, rec_counts, ctl, xsum)
        if on_steps is not None:
            on_steps(int(ctl[_kernels.STEP]) - before)
        if ctl[_kernels.STATUS] == _kernels.DONE:
            break
        words = np.concatenate([words[ctl[_kernels.POS]:], rng.bit_generator.random_raw(
            _pairs_words(pairs, ctl, S_end, chunk))])
    return _Run(counts=rec_counts, unjam_step=int(ctl[_kernels.UNJAM]),
                moves=int(ctl[_kernels.MOVES]), accepted=int(ctl[_kernels.ACCEPTED]),
                steps=int(ctl[_kernels.STEP]))


# ---------------------------------------------------------------------------------
# engine="auto": the faster engine, window by window
# ---------------------------------------------------------------------------------
@dataclass
class _AutoRun(_Run):
    pairs_steps: int = 0  # steps run by the pairs engine (the rest: rejection-free)
    switches: int = 0


def _auto_rule() -> str:
    return (f"rejection-free while the moves per attempted step f < {AUTO_SWITCH_RATIO:.4g} q "
            f"(f: the chance that a step moves an agent to another patch, from the counts at "
            f"the start of each window; q: the chance that a step draws an agent, then a "
            f"vacancy), pairs above, hysteresis {_AUTO_HYSTERESIS:g}; windows of "
            f"{_AUTO_PAIRS_WINDOW} candidates (pairs) or {_AUTO_RF_WINDOW} moves "
            f"(rejection-free) expected, doubling while the choice holds, up to "
            f"{_AUTO_GROWTH} times")


def move_rate(statics: _Statics, counts: np.ndarray) -> float:
    """f, the chance that the next step moves an agent to another patch, at ``counts``:
    ``(P_A + P_B) / (N K)^2`` (:mod:`schelling.wellmixed._kernels`, "Rejection-free engine";
    for a rule with probabilities between 0 and 1, the chance of a move its envelope
    proposes: what the rejection-free engine pays for). Exact integers up to the division."""
    o_a, w_a, o_b, w_b = (statics.factor @ counts).tolist()
    d_a, d_b = (statics.same @ counts).tolist()
    return (o_a * w_a - d_a + o_b * w_b - d_b) / statics.NK2


def choose_engine(current: str | None, f: float, q: float) -> str:
    """The engine for the next window of ``engine="auto"``, from ``f``, the chance that a step
    moves an agent to another patch at the window's start (:func:`move_rate`): rejection-free
    below ``AUTO_SWITCH_RATIO q``, pairs above it (the cost model beside the constants; q,
    the chance that a step draws an agent and then a vacancy, is fixed by the numbers of
    agents and vacancies); ``current`` keeps its engine inside a band of hysteresis around
    the break-even. The start (``current`` None) counts as rejection-free: a random city's
    first moves are its easiest, so its f soon falls, and a rejection-free window too many
    costs far less there than a pairs window. Counts only, never the clock: the same seed
    gives the same choices, and so the same numbers, on every machine."""
    f_star = AUTO_SWITCH_RATIO * q
    if current == "pairs":
        return "rejection-free" if f < f_star * (1 - _AUTO_HYSTERESIS) else "pairs"
    return "pairs" if f > f_star * (1 + _AUTO_HYSTERESIS) else "rejection-free"


Handover = Callable[[np.ndarray, int], None]


_NO_WORDS = np.zeros(0, dtype=np.uint64)


class _Numbers:
    """Random numbers one engine of :func:`run_auto` drew and has not used yet, kept from
    one of its windows to its next: unused numbers are independent of everything that
    happened, so using them later is as exact as drawing fresh ones, and no window pays
    for numbers it drew and dropped. ``draw(n)``: n fresh numbers."""

    def __init__(self, draw: Callable[[int], np.ndarray], first: int, next_size: int) -> None:
        self.draw = draw
        self.size = next_size  # the size of the next refill
        self.data = draw(first) if first else _NO_WORDS
        self.pos = 0

    def refill(self, pos: int, size: int) -> None:
        """Keep the numbers from ``pos`` on and append ``size`` fresh ones."""
        self.data = np.concatenate([self.data[pos:], self.draw(size)])
        self.pos = 0


def run_auto(model: WellMixed, counts: np.ndarray, rec_steps: np.ndarray,
             rng: np.random.Generator, threshold: float, *, statics: _Statics | None = None,
             choose: Callable[[str | None, float, float], str] = choose_engine,
             pairs_window: int = _AUTO_PAIRS_WINDOW, rf_window: int = _AUTO_RF_WINDOW,
             handover: Handover | None = None,
             on_steps: Callable[[int], None] | None = None) -> _AutoRun:
    """Run Model A from ``counts`` (modified in place) up to the last of ``rec_steps``,
    window by window, each window with the engine ``choose(engine, f, q)`` picks from the
    chance f that a step moves at the window's start (:func:`move_rate`; the first window:
    ``choose(None, f, q)``). The engines run the one Markov chain of the counts (paper
    section II), so the city may change hands between steps.

    A pairs window ends at the step ``pairs_window / q`` ahead, on residences laid out from
    the counts (:func:`city_from_counts`: the law of the counts ahead depends on the counts
    alone, not on where in its patch an agent sits, nor on the order of the patches). A
    rejection-free window ends at the step ``rf_window / f`` ahead, or after
    ``2 rf_window`` moves if that comes first, just after a move: a stopping time. At a
    boundary step the waiting time that crosses it is discarded (exact: it is memoryless;
    :mod:`schelling.wellmixed._kernels`, "Windows"). Each engine keeps the random numbers
    it drew and did not use for its next window (:class:`_Numbers`). Once the city has
    unjammed, a pairs window counts the candidates of each stretch between records instead
    of drawing the steps between them (:func:`_pairs_window`).

    While the choice stays the same, each window is twice as long as the one before (up to
    ``_AUTO_GROWTH`` times the base length), so a long run in one regime pays for few calls;
    a switch starts again from the base length.

    ``handover(ctl, window_start)`` (tests only) is called at every switch of engine.
    """
    N = int(counts.sum())
    NK = N * model.K
    s = statics or _Statics(model, NK)
    rec_counts = np.zeros((len(rec_steps), model.n_states), dtype=np.int64)
    ctl, xsum = _new_ctl(counts, s.weights, threshold, N)
    rec_steps = np.ascontiguousarray(rec_steps, dtype=np.int64)
    S_end = int(rec_steps[-1])
    n_agents = int(counts @ s.agents)
    q = n_agents * (NK - n_agents) / (float(NK) * float(NK))
    run = _AutoRun(counts=rec_counts, unjam_step=-1, moves=0, accepted=0, steps=0)
    uniforms = _Numbers(rng.random, 1024, 2048)  # (as run_rejection_free: short runs, few)
    words = _Numbers(rng.bit_generator.random_raw, 0, 0)  # (drawn once pairs runs)
    f = move_rate(s, counts)
    engine = choose(None, f, q)
    pairs: _Pairs | None = None
    scale = 1  # windows double while the choice holds (fewer calls), up to _AUTO_GROWTH
    while True:
        start, moves0 = int(ctl[_kernels.STEP]), int(ctl[_kernels.MOVES])
        if engine == "pairs":
            if pairs is None:  # residences from the counts
                pairs = _Pairs(model, city_from_counts(model, counts))
                xsum[0] = float(counts @ s.weights)
            acc0 = int(ctl[_kernels.ACCEPTED])
            stop = min(S_end, start + math.ceil(scale * pairs_window / q))
            _pairs_window(pairs, s, threshold * N, counts, rec_steps, rec_counts, ctl, xsum,
                          words, rng, stop, on_steps)
            run.accepted += int(ctl[_kernels.ACCEPTED]) - acc0
            run.pairs_steps += int(ctl[_kernels.STEP]) - start
        else:
            pairs = None
            if f > 0.0:  # a window of rf_window moves expected, at most 2 rf_window
                stop = min(S_end, start + math.ceil(scale * rf_window / f))
                most = 2 * scale * rf_window
            else:  # no move possible: the kernel ends the run at once
                stop, most = S_end, 1
            _rf_window(s, threshold * N, counts, rec_steps, rec_counts, ctl, xsum, uniforms,
                       stop, most, on_steps)
            run.accepted += int(ctl[_kernels.MOVES]) - moves0
        if ctl[_kernels.STATUS] == _kernels.DONE:
            break
        f = move_rate(s, counts)
        new = choose(engine, f, q)
        scale = min(2 * scale, _AUTO_GROWTH) if new == engine else 1
        if new != engine:
            run.switches += 1
            if handover is not None:
                handover(ctl, start)
            engine = new
    run.unjam_step = int(ctl[_kernels.UNJAM])
    run.moves = int(ctl[_kernels.MOVES])
    run.steps = int(ctl[_kernels.STEP])
    return run


def _pairs_window(pairs: _Pairs, s: _Statics, thresholdN: float, counts: np.ndarray,
                  rec_steps: np.ndarray, rec_counts: np.ndarray, ctl: np.ndarray,
                  xsum: np.ndarray, words: _Numbers, rng: np.random.Generator, stop: int,
                  on_steps: Callable[[int], None] | None) -> None:
    """The pairs engine from ctl[STEP] to ``stop`` (or the end of the run), on the words left
    from its last window and fresh ones as needed. Until the city has unjammed, the pairs
    kernel, which draws the steps between candidates (the unjamming step is exact to the
    step), in stretches of ``_AUTO_JAMMED_STRETCH`` candidates expected. After it, each
    stretch up to the next record (at most ``_AUTO_COUNT_MAX`` candidates expected) with at
    least ``_AUTO_COUNT_MIN`` candidates expected gets a binomial number of them (the steps
    are i.i.d. candidates with probability q; numpy's ``Generator.binomial``), applied one
    word each by
    :func:`schelling.wellmixed._kernels.pairs_candidates`: exact, and no number is spent on
    the steps between them (a record closer than that: the pairs kernel up to it, or, where
    the records come that close one after the other, through them for one stretch)."""
    S_end = int(rec_steps[-1])
    end = min(stop, S_end)
    n_rec = rec_steps.shape[0]
    counted = False
    while True:
        step, k = int(ctl[_kernels.STEP]), int(ctl[_kernels.REC])
        seg = min(end, int(rec_steps[k])) if k < n_rec else end
        seg = min(seg, step + math.ceil(_AUTO_COUNT_MAX / pairs.q))  # (bounded memory)
        ahead = min(end, step + math.ceil(_AUTO_JAMMED_STRETCH / pairs.q))
        if ctl[_kernels.UNJAM] < 0:  # the pairs kernel: the unjamming step exact
            _pairs_stretch(pairs, s, thresholdN, counts, rec_steps, rec_counts, ctl, xsum,
                           words, ahead, on_steps)
        elif pairs.q * (seg - step) >= _AUTO_COUNT_MIN:
            _count_stretch(pairs, s, counts, rec_steps, rec_counts, ctl, words, rng, seg,
                           S_end, on_steps)
            counted = True
        else:  # the next record too close: the pairs kernel to it, or through dense records
            after = min(end, int(rec_steps[k + 1])) if k + 1 < n_rec else end
            dense = pairs.q * (after - seg) < _AUTO_COUNT_MIN
            _pairs_stretch(pairs, s, thresholdN, counts, rec_steps, rec_counts, ctl, xsum,
                           words, max(seg, ahead) if dense else seg, on_steps)
        if ctl[_kernels.STATUS] == _kernels.DONE or int(ctl[_kernels.STEP]) >= end:
            break
    if counted:
        xsum[0] = float(counts @ s.weights)


def _pairs_stretch(pairs: _Pairs, s: _Statics, thresholdN: float, counts: np.ndarray,
                   rec_steps: np.ndarray, rec_counts: np.ndarray, ctl: np.ndarray,
                   xsum: np.ndarray, words: _Numbers, stop: int,
                   on_steps: Callable[[int], None] | None) -> None:
    """The pairs kernel from ctl[STEP] to ``stop`` (the waiting time across it discarded) or
    the end of the run, from the word ``words.pos`` on (the kernel reads its words from the
    first: it is handed those not yet used)."""
    while True:
        if words.pos >= words.data.size:
            words.refill(words.pos, _pairs_words(pairs, ctl, stop, _MICRO_CHUNK))
        before = int(ctl[_kernels.STEP])
        pairs.advance(s, words.data[words.pos:], counts, thresholdN, rec_steps, rec_counts,
                      ctl, xsum, stop)
        words.pos += int(ctl[_kernels.POS])
        if on_steps is not None:
            on_steps(int(ctl[_kernels.STEP]) - before)
        if ctl[_kernels.STATUS] in (_kernels.DONE, _kernels.STOPPED):
            return
        words.refill(words.pos, _pairs_words(pairs, ctl, stop, _MICRO_CHUNK))


def _count_stretch(pairs: _Pairs, s: _Statics, counts: np.ndarray, rec_steps: np.ndarray,
                   rec_counts: np.ndarray, ctl: np.ndarray, words: _Numbers,
                   rng: np.random.Generator, seg: int, S_end: int,
                   on_steps: Callable[[int], None] | None) -> None:
    """The steps from ctl[STEP] to ``seg`` (no record inside, the city unjammed): a
    binomial (steps, q) number of candidates, applied in order; the records due at ``seg``
    taken after them."""
    step = int(ctl[_kernels.STEP])
    n = int(rng.binomial(seg - step, pairs.q))
    done = 0
    while done < n:
        need = n - done + 64
        if words.data.size - words.pos < need:
            words.refill(words.pos, need - (words.data.size - words.pos))
        done += pairs.candidates(s, words.data[words.pos:], n - done, counts, ctl)
        words.pos += int(ctl[_kernels.POS])
    ctl[_kernels.STEP] = seg
    ctl[_kernels.REC] = _kernels._record(counts, rec_steps, rec_counts, int(ctl[_kernels.REC]),
                                         seg)
    ctl[_kernels.STATUS] = _kernels.DONE if seg >= S_end else _kernels.STOPPED
    ctl[_kernels.DISCARDED] = -1
    if on_steps is not None:
        on_steps(seg - step)


def _rf_window(s: _Statics, thresholdN: float, counts: np.ndarray, rec_steps: np.ndarray,
               rec_counts: np.ndarray, ctl: np.ndarray, xsum: np.ndarray,
               uniforms: _Numbers, stop: int, most: int,
               on_steps: Callable[[int], None] | None) -> None:
    """The rejection-free kernel from ctl[STEP], up to ``stop`` or after ``most`` moves, or
    to the end of the run, on the uniforms left from its last window and fresh ones as
    needed (refills double, as in :func:`run_rejection_free`)."""
    ctl[_kernels.POS] = uniforms.pos
    moves0 = int(ctl[_kernels.MOVES])
    while True:
        if ctl[_kernels.POS] >= uniforms.data.size:
            uniforms.refill(int(ctl[_kernels.POS]), uniforms.size)
            uniforms.size = min(2 * uniforms.size, _RF_CHUNK)
            ctl[_kernels.POS] = 0
        before = int(ctl[_kernels.STEP])
        budget = most - (int(ctl[_kernels.MOVES]) - moves0)
        _kernels.rejection_free_advance(
            uniforms.data, counts, s.factor, s.level_of, s.members, s.n_members, s.same,
            s.minusA, s.minusB, s.plusA, s.plusB, s.r_o, s.r_d, s.r_pair, s.weights, s.NK2,
            thresholdN, rec_steps, rec_counts, ctl, xsum, min(budget, _RF_MAX_MOVES), stop)
        if on_steps is not None:
            on_steps(int(ctl[_kernels.STEP]) - before)
        status = ctl[_kernels.STATUS]
        if status in (_kernels.DONE, _kernels.STOPPED) \
                or int(ctl[_kernels.MOVES]) - moves0 >= most:
            uniforms.pos = int(ctl[_kernels.POS])
            return
        if status == _kernels.NEED_NUMBERS:  # keep the unused numbers, append fresh ones
            uniforms.refill(int(ctl[_kernels.POS]), uniforms.size)
            uniforms.size = min(2 * uniforms.size, _RF_CHUNK)
            ctl[_kernels.POS] = 0


# ---------------------------------------------------------------------------------
# the public entry point
# ---------------------------------------------------------------------------------
def simulate(
    model: WellMixed,
    *,
    N: int,
    rho: float | None,
    t_max: float,
    replicates: int | None = None,
    seed: SeedLike = None,
    engine: Engine = "auto",
    record_every: float | None = None,
    t_eval: Sequence[float] | np.ndarray | None = None,
    initial: Sequence[int] | np.ndarray | None = None,
    replicate_ids: Sequence[int] | None = None,
    jam_threshold: float = DEFAULT_JAM_THRESHOLD,
    record_counts: bool = False,
    progress: bool | None = None,
) -> WellMixedEnsemble:
    """Exact stochastic simulation of Model A (paper section II, Figs. 1 and 2).

    Parameters
    ----------
    model
        ``WellMixed(K, T)``, or ``WellMixed(K, rule=..., phi=...)`` for any rule.
    N
        Number of patches (``N K`` must stay below 2**32).
    rho
        Vacancy density of a random initial city. Each type gets
        ``round((1 - rho)/2 * N K)`` agents (Python's round, halves to even; with
        ``phi != 1/2``: ``round(phi (1 - rho) N K)`` A and ``round((1 - phi)(1 - rho) N K)``
        B agents), placed uniformly at random over all residences; the density
        actually simulated is ``rho_effective = 1 - (n_A + n_B) / (N K)``, recorded in
        the result with ``n_A`` and ``n_B``. May be ``None`` when
        ``initial`` is given (then it is only checked against it).
    t_max
        Length of the run, in units of ``N`` steps.
    replicates, replicate_ids
        How many replicates (default 1), or exactly which: replicate ``i`` draws
        from ``schelling.seeds.replicate_rng(seed, i)``, so it gives the same numbers
        alone as in a batch. ``replicates=n`` means ids ``0 .. n-1``.
    seed
        int, SeedSequence or None (fresh entropy; the seed used is recorded).
    engine
        ``"auto"`` (default: window by window the faster of pairs and rejection-free,
        chosen from the counts, see :func:`run_auto`), ``"rejection-free"``
        (cost per move that changes the city), ``"pairs"`` (the steps that draw an
        agent and then a vacancy, the others skipped) or ``"micro"`` (residences, step
        by step). The same process, exactly; for one seed each engine draws its own
        numbers. With ``"auto"`` the result also holds ``pairs_time_fraction`` and
        ``engine_switches`` per replicate, and their totals in the attrs.
    record_every, t_eval
        The time grid of x: every ``record_every`` from 0 to ``t_max`` (default
        ``t_max / 200``), or the sorted times ``t_eval`` in [0, t_max]. The state at
        time t is the state after ``floor(t N)`` steps.
    initial
        Start from a given city: the number of patches in each state, in the order
        of ``model.states`` (length ``model.n_states``, summing to ``N``, as many A's
        as B's, or a fraction phi of A's). Default: a random city with density ``rho``.
    jam_threshold
        A replicate unjams at the first step after which ``x < jam_threshold``
        (default 0.25: jammed states have x near 0.45, segregated ones near 0).
    record_counts
        Also keep the counts per patch state at every recorded time.
    progress
        Progress bar over simulated time (None: only on a terminal).

    Returns
    -------
    WellMixedEnsemble
        x(t) per replicate (patch-averaged interface density), final counts
        per state, unjamming time per replicate, and summaries (``x_mean``, ``x_sem``,
        ``jammed_fraction``); provenance in the attrs.
    """
    return _simulate(model, N=N, rho=rho, t_max=t_max, replicates=replicates, seed=seed,
                     engine=engine, record_every=record_every, t_eval=t_eval, initial=initial,
                     replicate_ids=replicate_ids, jam_threshold=jam_threshold,
                     record_counts=record_counts, progress=progress)


def _simulate(model: WellMixed, *, N: int, rho: float | None, t_max: float,
              replicates: int | None, seed: SeedLike, engine: Engine,
              record_every: float | None, t_eval: Any, initial: Any,
              replicate_ids: Sequence[int] | None, jam_threshold: float,
              record_counts: bool, progress: bool | None) -> WellMixedEnsemble:
    """The body of :func:`simulate`: check, run every replicate, build the ensemble."""
    if not isinstance(model, WellMixed):
        raise SchellingError(f"model must be a WellMixed(K, T) or WellMixed(K, rule=...); got "
                             f"{model!r}")
    K = model.K
    checked = check_simulation(K, N=N, t_max=t_max, engine=engine, jam_threshold=jam_threshold,
                               replicates=replicates, replicate_ids=replicate_ids,
                               record_every=record_every, t_eval=t_eval)
    N, t_max, jam_threshold, ids = (checked[k] for k in ("N", "t_max", "jam_threshold", "ids"))

    counts0, n_A, n_B, rho = _city_numbers(model, N, rho, initial)
    rho_eff = 1.0 - (n_A + n_B) / (N * K)

    t = _time_grid(t_max, record_every, t_eval)
    S_end = int(_steps_of(np.array([t_max]), N)[0])
    rec_steps = np.append(_steps_of(t, N), S_end)
    used_seed = resolve_seed(seed)
    statics = _Statics(model, N * K)

    counts_out, unjam, moves, pairs_share, switches = _run_replicates(
        model, ids, N=N, counts0=counts0, n_A=n_A, n_B=n_B, rec_steps=rec_steps,
        S_end=S_end, used_seed=used_seed, statics=statics, engine=engine,
        jam_threshold=jam_threshold, progress=progress)

    coords, data = _ensemble_data(model, N, ids, t, counts_out, unjam, moves, record_counts)
    auto: dict[str, Any] = {}
    if engine == "auto":
        data["pairs_time_fraction"] = (("replicate",), pairs_share)
        data["engine_switches"] = (("replicate",), switches)
        share = float(pairs_share.mean())
        auto = {"auto_pairs_time_fraction": share,
                "auto_rejection_free_time_fraction": 1.0 - share,
                "auto_engine_switches": int(switches.sum()),
                "auto_rule": _auto_rule()}
    parameters = {"K": K, "T": model.T, "N": N, "rho": rho, "t_max": t_max,
                  "initial": "given" if counts0 is not None else "random",
                  "jam_threshold": jam_threshold}
    attrs = provenance(model="WellMixed", parameters=parameters, seed=used_seed, engine=engine,
                       N=N, K=K, T=model.T, t_max=t_max, n_A=n_A, n_B=n_B,
                       rho_effective=rho_eff, jam_threshold=jam_threshold,
                       initial_counts=None if counts0 is None else counts0.tolist(),
                       time_unit="N steps; the state at t is the state after floor(t N) steps",
                       **auto, **model.rule_provenance)
    return WellMixedEnsemble(deferred=_Deferred(data, coords, attrs))


def _run_replicates(model: WellMixed, ids: Sequence[int], *, N: int, counts0: np.ndarray | None,
                    n_A: int, n_B: int, rec_steps: np.ndarray, S_end: int, used_seed: Any,
                    statics: _Statics, engine: Engine, jam_threshold: float,
                    progress: bool | None) -> tuple[np.ndarray, ...]:
    """Run every replicate ``ids[j]`` on its own stream ``replicate_rng(used_seed, ids[j])``."""
    K = model.K
    n_rep = len(ids)
    counts_out = np.zeros((n_rep, len(rec_steps), model.n_states), dtype=np.int64)
    unjam = np.full(n_rep, np.nan)
    moves = np.zeros(n_rep, dtype=np.int64)
    pairs_share = np.zeros(n_rep)  # engine="auto": the fraction of the steps run by pairs
    switches = np.zeros(n_rep, dtype=np.int64)
    with bar(total=n_rep * S_end / N, desc=f"Model A ({engine})", enabled=progress,
             unit="t") as pbar:
        def on_steps(n: int) -> None:
            pbar.update(n / N)

        for j, rep in enumerate(ids):
            rng = replicate_rng(used_seed, rep)
            if engine in ("micro", "pairs"):
                occ = (city_from_counts(model, counts0) if counts0 is not None
                       else random_city(rng, N, K, n_A, n_B))
                run_engine = run_micro if engine == "micro" else run_pairs
                run = run_engine(model, occ, rec_steps, rng, jam_threshold, statics=statics,
                                 on_steps=on_steps)
            else:
                if counts0 is not None:
                    counts = counts0.copy()
                elif engine == "auto":  # the counts alone: no residences to lay out
                    counts = random_counts(model, rng, N, n_A, n_B)
                else:
                    counts = counts_of_city(model, random_city(rng, N, K, n_A, n_B))
                if engine == "auto":
                    run = run_auto(model, counts, rec_steps, rng, jam_threshold,
                                   statics=statics, on_steps=on_steps)
                    pairs_share[j] = run.pairs_steps / S_end if S_end else 0.0
                    switches[j] = run.switches
                else:
                    run = run_rejection_free(model, counts, rec_steps, rng, jam_threshold,
                                             statics=statics, on_steps=on_steps)
            counts_out[j] = run.counts
            unjam[j] = run.unjam_step / N if run.unjam_step >= 0 else np.nan
            moves[j] = run.moves
    return counts_out, unjam, moves, pairs_share, switches


def _ensemble_data(model: WellMixed, N: int, ids: Sequence[int], t: np.ndarray,
                   counts_out: np.ndarray, unjam: np.ndarray, moves: np.ndarray,
                   record_counts: bool) -> tuple[dict[str, Any], dict[str, Any]]:
    """The coordinates and data variables of a :class:`WellMixedEnsemble`."""
    x = np.asarray(interface_density(model, counts_out[:, :-1, :] / N))
    st = model.states
    coords = {"replicate": np.array(ids, dtype=np.int64), "t": t,
              "state": np.arange(model.n_states),
              "a": ("state", np.array(st.a)), "b": ("state", np.array(st.b)),
              "v": ("state", np.array(st.v))}
    data = {
        "x": (("replicate", "t"), x),
        "final_counts": (("replicate", "state"), counts_out[:, -1, :]),
        "unjamming_time": (("replicate",), unjam),
        "moves": (("replicate",), moves),
    }
    if record_counts:
        data["counts"] = (("replicate", "t", "state"), counts_out[:, :-1, :])
    return coords, data
