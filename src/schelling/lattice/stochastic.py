"""Stochastic simulation of the lattice model (docs/conventions.md, "Lattice rules"), one engine
for every rule.

Time: for the random-pair schedule one unit is L*L steps (each step draws two sites); for the
sweep schedule one unit is one sweep (every agent activated once); for the gauvin preset's
``destination="choose"`` one unit is N_agents steps (each draws an agent: one attempt per agent).

Seeds follow the package contract (:mod:`schelling.seeds`): replicate ``i`` draws from
``replicate_rng(seed, i)`` alone, so ``first_replicate=i, replicates=1`` reruns it.

Two ways in:

- :func:`simulate` (``Lattice.simulate``): replicates, observables recorded on a time grid, an
  xarray Dataset with provenance (:class:`LatticeEnsemble`);
- :class:`LatticeRun` (``Lattice.run()``): one run at a time, advanced in chunks of any size,
  its city and observables readable between chunks. :func:`simulate` is built on it, so
  ``run.start(rho, seed, i)`` followed by ``advance`` calls adding up to ``t * steps_per_unit``
  gives the city and the numbers that ``simulate`` records for replicate ``i`` at time ``t``,
  however the steps are cut into chunks. Its tables and buffers are built once and reused by
  every ``start``: the lean path for many short runs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import rules as _rules
from ..errors import SchellingError
from ..progress import bar
from ..results import InterfaceEnsemble, provenance
from ..seeds import SeedLike, replicate_rng, resolve_seed
from ..validation import check_lattice_simulation, check_rho
from . import _choose_kernels as CK
from . import _kernels as K
from ._tables import MOVERS, ORIGIN_FREE, T_M, T_OCCUPIED, T_U, T_UNLIKE, T_W
from .definition import LatticeParams


def agent_counts(lattice: LatticeParams, rho: float) -> tuple[int, int]:
    """(N_A, N_B) of a random city (:func:`schelling.rules.agent_numbers`): round((1-rho)/2 L^2)
    each for equal groups, else round(phi (1-rho) L^2) and round((1-phi)(1-rho) L^2). At least
    one agent of each type and one vacancy are needed."""
    rho = check_rho(rho)
    nA, nB = _rules.agent_numbers(rho, lattice.phi, lattice.n_sites)
    for n, name in ((nA, "A"), (nB, "B")):
        if n < 1:
            extra = "" if lattice.phi == _rules.DEFAULT_PHI else f" with phi={lattice.phi:g}"
            raise SchellingError(
                f"rho={rho}{extra} leaves no {name} agent on a {lattice.L} x {lattice.L} "
                "lattice; lower rho or raise L"
            )
    if nA + nB >= lattice.n_sites:
        raise SchellingError(
            f"rho={rho} leaves no vacancy on a {lattice.L} x {lattice.L} lattice; "
            "raise rho or L"
        )
    return nA, nB


def _generator(seed: SeedLike | np.random.Generator) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(resolve_seed(seed))


def random_city(lattice: LatticeParams, rho: float, seed: SeedLike | np.random.Generator = None
                ) -> np.ndarray:
    """A random initial city: :func:`agent_counts` agents of each type placed uniformly.

    Returns an L x L int8 grid (0 vacant, 1 A, 2 B). ``seed`` may also be a Generator (used as
    is: the simulation passes the replicate's generator).
    """
    nA, nB = agent_counts(lattice, rho)
    flat = np.zeros(lattice.n_sites, dtype=np.int8)
    _place(flat, _generator(seed), nA, nB)
    return flat.reshape(lattice.L, lattice.L)


def _place(flat: np.ndarray, rng: np.random.Generator, nA: int, nB: int) -> None:
    sites = rng.permutation(flat.size)
    flat[:] = 0
    flat[sites[:nA]] = 1
    flat[sites[nA:nA + nB]] = 2


@dataclass(frozen=True)
class LatticeObservation:
    """The observables of a city, as :func:`simulate` records them.

    ``x`` interface density (the fraction of occupied neighbour pairs whose agents differ),
    ``s`` segregation coefficient, ``unhappy`` fraction of agents for whom the rule's test of
    contentment fails where they stand (NaN for a rule without one), ``w_A``, ``w_B`` the
    fractions of sites that are vacancies to which some A (B) agent that may leave would move.
    """

    x: float
    s: float
    unhappy: float
    w_A: float
    w_B: float


class LatticeRun:
    """One run of a :class:`Lattice`, advanced in chunks: the engine :func:`simulate` drives.

    >>> from schelling import Lattice
    >>> lat = Lattice(50)
    >>> run = lat.run().start(rho=0.2, seed=1)   # replicate 0 of seed 1, as simulate draws it
    >>> moved = run.advance(10 * lat.n_sites)    # 10 units of time (attempts; sweeps: sweeps)
    >>> round(run.t, 6), run.frozen
    (10.0, False)
    >>> 0 < run.x < 0.5 and 0 <= run.unhappy <= 1
    True

    A step is one attempt (random-pair schedule) or one sweep (sweep schedule); ``t`` counts
    units of time (``steps / steps_per_unit``). ``advance(n)`` makes ``n`` steps and returns the
    moves made; the same seed gives the same run whether it is advanced in one go or in chunks
    (the kernels draw attempt by attempt, sweep by sweep). Once the city is frozen (no move has
    a positive probability) ``advance`` only counts time.

    Read between chunks: ``grid`` (the city, an L x L int8 copy), ``x``, ``unhappy``,
    ``unhappy_A``, ``unhappy_B`` (kept by the kernels as they move: free), ``acceptable``
    (``w_A``, ``w_B``), ``s`` (a cluster labelling of the city: computed when read),
    :meth:`observe` (all of them, as :func:`simulate` records them), :meth:`unhappy_mask`;
    ``steps``, ``accepted`` (moves so far), ``activations`` (the denominator of the accepted
    fraction: attempts, or agent activations for sweeps), ``frozen``, ``t_frozen``.

    One LatticeRun holds the lattice's tables and the city's buffers; :meth:`start` (and
    :meth:`start_city`) reuses them, so many short runs pay for them once.
    """

    def __init__(self, lattice: LatticeParams) -> None:
        if not isinstance(lattice, LatticeParams):
            raise SchellingError(f"lattice must be a Lattice; got {lattice!r}")
        self.lattice = lattice
        tab = lattice.tables
        self._tab = tab
        self._types = tab.type_of.astype(np.int8)  # for grid (np.take on int8: no cast after)
        self._sweep = lattice.scheme == "sweep"
        self._choose = lattice.destination == "choose"
        if self._choose:  # its frozen test needs d1 <= d0 (true of the gauvin rule)
            if np.any(tab.d1 & ~tab.d0):
                raise SchellingError(f"destination='choose' cannot run {lattice.rule_label}")
            self._members = np.empty((2, lattice.n_sites), dtype=np.int64)
            self._where = np.empty((2, lattice.n_sites), dtype=np.int64)
            self._size = np.zeros(2, dtype=np.int64)
            self._stamp = np.zeros(lattice.n_sites, dtype=np.int64)
        self.steps_per_unit = 1 if self._sweep else lattice.n_sites
        dy, dx = lattice.offsets
        self._geometry = (lattice.L, lattice.periodic, np.ascontiguousarray(dy),
                          np.ascontiguousarray(dx), lattice.radius,
                          lattice.neighbourhood == "moore")
        self._rule_args = (tab.next, tab.dest, tab.orig, tab.comp, tab.dcomp, tab.pair)
        self._cell = np.zeros(lattice.n_sites, dtype=tab.dtype)
        self._flat = np.zeros(lattice.n_sites, dtype=np.int8)
        self._moves = np.zeros(16, dtype=np.int64)
        self._started = False
        self.rho = math.nan
        self.seed: int | None = None
        self.replicate: int | None = None

    # ---- starting -------------------------------------------------------------------------
    def start(self, rho: float, seed: SeedLike = None, replicate: int = 0) -> LatticeRun:
        """Start from the random city of replicate ``replicate`` of ``seed`` (the city and the
        generator :func:`simulate` gives that replicate); returns the run itself."""
        if isinstance(replicate, bool) or not isinstance(replicate, int | np.integer) \
                or replicate < 0:
            raise SchellingError(f"replicate must be a non-negative integer; got {replicate!r}")
        nA, nB = agent_counts(self.lattice, rho)
        seed_used = resolve_seed(seed)
        rng = replicate_rng(seed_used, int(replicate))
        _place(self._flat, rng, nA, nB)
        self._begin(rng, nA, nB)
        self.rho = float(rho)
        self.seed = seed_used
        self.replicate = int(replicate)
        return self

    def start_city(self, city: np.ndarray, seed: SeedLike | np.random.Generator = None
                   ) -> LatticeRun:
        """Start from a given city (L x L of 0 vacant, 1 A, 2 B) with the generator ``seed``
        (a Generator is used as is, and advanced by the run)."""
        from .observables import check_grid

        grid = check_grid(self.lattice, city)
        self._flat[:] = grid.ravel()
        nA = int(np.count_nonzero(self._flat == 1))
        nB = int(np.count_nonzero(self._flat == 2))
        if nA + nB == 0 or nA + nB == self.lattice.n_sites:
            raise SchellingError("a city needs at least one agent and one vacancy")
        self._begin(_generator(seed), nA, nB)
        self.rho = 1.0 - (nA + nB) / self.lattice.n_sites
        self.seed = None if isinstance(seed, np.random.Generator) else resolve_seed(seed)
        self.replicate = None
        return self

    def _begin(self, rng: np.random.Generator, nA: int, nB: int) -> None:
        L, periodic, dy, dx, _, _ = self._geometry
        tab = self._tab
        K.encode(self._flat, L, periodic, dy, dx, tab.index, self._cell)
        self._F = tab.counters(nA, nB)
        self._dF = tab.neighbour_deltas(nA, nB)
        self._tot = K.totals(self._cell, self._F)
        self._rng = rng
        self.n_A, self.n_B = nA, nB
        self.n_agents = nA + nB
        if self._sweep:
            self._pos = np.flatnonzero(self._flat).astype(np.int64)
            self._order = np.arange(self.n_agents, dtype=np.int64)
            self._empties = np.flatnonzero(self._flat == 0).astype(np.int64)
        if self._choose:  # the agents in site order; the sets of satisfying vacancies
            self._pos = np.flatnonzero(self._flat).astype(np.int64)
            self._n_of_type = np.array([nA, nB], dtype=np.int64)
            CK.build_sets(self._cell, tab.d0, self._members, self._where, self._size)
            self.steps_per_unit = self.n_agents
        self.steps = 0
        self.accepted = 0
        self.activations = 0
        self.frozen = False
        self.t_frozen = math.nan
        self._started = True
        v = K.verdict(self._tot, tab.mode, tab.uses_like, tab.n)
        if self._choose:
            alive = CK.can_move(self._cell, self._n_of_type, L, periodic, dy, dx,
                                self.lattice.radius, tab.d1, self._members, self._where,
                                self._size)
            v = K.ALIVE if alive else K.FROZEN
        elif v == K.UNKNOWN:
            v = K.FROZEN if sum(self._acceptable_scan()) == 0 else K.ALIVE
        if v == K.FROZEN:
            self.frozen, self.t_frozen = True, 0.0

    def _check_started(self) -> None:
        if not self._started:
            raise SchellingError("start the run first: run.start(rho, seed) or "
                                 "run.start_city(city, seed)")

    # ---- stepping -------------------------------------------------------------------------
    def advance(self, steps: int) -> int:
        """Make ``steps`` steps (attempts; sweeps for the sweep schedule); returns the moves
        made. A frozen city stays as it is; its steps still count time."""
        self._check_started()
        if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 0:
            raise SchellingError(f"steps must be a non-negative integer; got {steps!r}")
        steps = int(steps)
        moved = 0
        if steps and not self.frozen:
            tab = self._tab
            state = (self._cell, self._tot)
            rule = (*self._rule_args, self._F, self._dF, tab.opos, tab.d0, tab.d1,
                    tab.factorised, tab.origin_one, tab.uses_like)
            if self._sweep:
                if self._moves.size < steps:
                    self._moves = np.zeros(max(steps, 2 * self._moves.size), dtype=np.int64)
                done, frozen = K.run_sweeps(*state, self._pos, self._order, self._empties,
                                            *self._geometry, *rule, tab.mode, steps, self._rng,
                                            self._moves)
                moved = int(self._moves[:done].sum())
            elif self._choose:
                L, periodic, dy, dx, radius, _ = self._geometry
                moved, done, frozen = CK.run_choose(
                    *state, self._pos, self._members, self._where, self._size,
                    self._n_of_type, self._stamp, L, periodic, dy, dx, radius, tab.next,
                    self._F, self._dF, tab.d0, tab.d1, tab.mode == MOVERS, steps, self._rng)
            else:
                moved, done, frozen = K.run_pairs(*state, *self._geometry, *rule, tab.binary,
                                                  tab.mode, steps, self._rng, tab.pair_gate)
            if frozen:
                self.frozen = True
                self.t_frozen = (self.steps + done) / self.steps_per_unit
        self.steps += steps
        self.accepted += int(moved)
        self.activations += steps * (self.n_agents if self._sweep else 1)
        return int(moved)

    # ---- what it looks like ---------------------------------------------------------------
    @property
    def t(self) -> float:
        """Time so far, in units (L*L attempts, or sweeps)."""
        return self.steps / self.steps_per_unit

    @property
    def grid(self) -> np.ndarray:
        """The city now: an L x L int8 array (0 vacant, 1 A, 2 B), a copy."""
        self._check_started()
        L = self.lattice.L
        # np.take on an int8 table: half the time of fancy indexing and a cast (the explorer
        # draws this every frame; 0.9 ms against 1.8 ms at L = 1000)
        return np.take(self._types, self._cell).reshape(L, L)

    @property
    def neighbour_counts(self) -> tuple[np.ndarray, np.ndarray]:
        """(nA, nB): the A and B agents among the neighbours of every site, L x L, as kept."""
        self._check_started()
        L, tab = self.lattice.L, self._tab
        return tab.n_A_of[self._cell].reshape(L, L), tab.n_B_of[self._cell].reshape(L, L)

    def _pair_counts(self) -> tuple[int, int]:
        return int(self._tot[T_UNLIKE]), int(self._tot[T_OCCUPIED])

    @property
    def x(self) -> float:
        """Interface density: the fraction of occupied neighbour pairs whose agents differ
        (docs/conventions.md, "Interface density"); NaN without such a pair."""
        self._check_started()
        unlike, occupied = self._pair_counts()
        return unlike / occupied if occupied else math.nan

    @property
    def unhappy_counts(self) -> tuple[int, int]:
        """A and B agents for whom the rule's test of contentment fails where they stand."""
        self._check_started()
        return int(self._tot[T_U]), int(self._tot[T_U + 1])

    @property
    def unhappy(self) -> float:
        """The fraction of agents unhappy where they stand (NaN: the rule has no test)."""
        if not self._tab.has_contentment:
            return math.nan
        a, b = self.unhappy_counts
        return (a + b) / self.n_agents

    @property
    def unhappy_A(self) -> float:
        """The fraction of A agents unhappy (NaN: the rule has no test)."""
        return self.unhappy_counts[0] / self.n_A if self._tab.has_contentment else math.nan

    @property
    def unhappy_B(self) -> float:
        """The fraction of B agents unhappy (NaN: the rule has no test)."""
        return self.unhappy_counts[1] / self.n_B if self._tab.has_contentment else math.nan

    def _acceptable_scan(self) -> tuple[int, int]:
        L, periodic, dy, dx, _, _ = self._geometry
        tab = self._tab
        W = K.acceptable_exact(self._cell, L, periodic, dy, dx, tab.opos, tab.d0, tab.d1,
                               tab.comp, tab.dcomp, tab.pair, tab.mode, tab.uses_like)
        return int(W[0]), int(W[1])

    @property
    def acceptable(self) -> tuple[int, int]:
        """(W_A, W_B): the vacancies to which some A (B) agent that may leave would move with a
        positive probability (the lattice's W_A, W_B of Model A, as counts of sites). Kept by
        the kernels for most rules; counted by a scan for the others."""
        return self._acceptable_counts()

    def _acceptable_counts(self) -> tuple[int, int]:
        self._check_started()
        tab = self._tab
        w = self._tot[T_W:T_W + 2].tolist()
        if tab.mode == ORIGIN_FREE:
            return w[0], w[1]
        if tab.mode == MOVERS and not tab.uses_like:
            m = self._tot[T_M:T_M + 2].tolist()
            return (w[0] if m[0] else 0), (w[1] if m[1] else 0)
        return self._acceptable_scan()

    @property
    def s(self) -> float:
        """Segregation coefficient ``2 sum_c n_c^2 / N_agents^2`` over like-type 4-connected
        clusters (computed now, in compiled code)."""
        self._check_started()
        total = K.cluster_sum_squares(self._cell, self.lattice.L, self.lattice.periodic)
        return 2.0 * total / float(self.n_agents) ** 2

    def observe(self, segregation: bool = True) -> LatticeObservation:
        """x, s, the unhappy fraction and w_A, w_B now, as :func:`simulate` records them
        (``segregation=False``: s is left NaN, not computed)."""
        wA, wB = self._acceptable_counts()
        n = self.lattice.n_sites
        return LatticeObservation(x=self.x, s=self.s if segregation else math.nan,
                                  unhappy=self.unhappy, w_A=wA / n, w_B=wB / n)

    def unhappy_mask(self) -> np.ndarray:
        """L x L bool: the agents for whom the rule's test of contentment fails."""
        nA, nB = self.neighbour_counts
        g = self.grid
        a = g == 1
        content = self._tab.content
        like = np.where(a, nA, nB)
        unlike = np.where(a, nB, nA)
        c = np.where(a, 0, 1)
        return (g != 0) & (content[c, np.minimum(like, self._tab.n),
                                   np.minimum(unlike, self._tab.n)] == 0)


@dataclass
class _Schedule:
    """Chunk boundaries (in attempts or sweeps) and which are records / snapshots."""

    t: np.ndarray  # record times, in model time units
    record_steps: np.ndarray  # the same, in steps
    with_s: np.ndarray  # bool per record: is s computed there
    s_every: float
    snapshot_t: np.ndarray
    snapshot_steps: np.ndarray
    boundaries: np.ndarray  # sorted union of the two, in steps
    steps_per_unit: int


#: By default s is recorded at every record as long as that scans at most this many sites a
#: replicate (a cluster labelling costs about 10 ns a site); else at every k-th record.
S_SITE_BUDGET = 2e7


def _schedule(lattice: LatticeParams, t_max: float, record_every: float | None,
              snapshots: Sequence[float] | None, s_every: float | None = None,
              steps_per_unit: int | None = None) -> _Schedule:
    sweep = lattice.scheme == "sweep"
    if not (isinstance(t_max, int | float | np.integer | np.floating)
            and not isinstance(t_max, bool)) or not math.isfinite(t_max) or t_max <= 0:
        raise SchellingError(f"t_max must be a positive number; got t_max={t_max!r}")
    if sweep and not float(t_max).is_integer():
        raise SchellingError(
            f"the sweep schedule counts time in whole sweeps: t_max must be an integer; "
            f"got {t_max}"
        )
    if record_every is None:
        record_every = t_max / 100 if t_max >= 100 else min(1.0, float(t_max))
        if sweep:
            record_every = max(1, math.floor(record_every))
    if not math.isfinite(record_every) or record_every <= 0 or record_every > t_max:
        raise SchellingError(
            f"record_every must be positive and at most t_max={t_max}; got {record_every}"
        )
    if sweep and not float(record_every).is_integer():
        raise SchellingError(
            "the sweep schedule counts time in whole sweeps: record_every must be an integer; "
            f"got {record_every}"
        )
    unit = steps_per_unit or (1 if sweep else lattice.n_sites)
    n_rec = math.floor(t_max / record_every + 1e-9)
    t = np.arange(n_rec + 1) * float(record_every)
    if t[-1] < t_max - 1e-9 * t_max:
        t = np.append(t, float(t_max))
    steps = np.round(t * unit).astype(np.int64)
    if snapshots is None:
        snap = np.zeros(0)
    else:
        snap = np.unique(np.asarray(list(snapshots), dtype=float))
        if not np.all((snap >= 0) & (snap <= t_max)):  # NaN too
            raise SchellingError(f"snapshot times must lie between 0 and t_max={t_max}")
        if sweep and not np.all(snap == np.round(snap)):
            raise SchellingError("the sweep schedule takes snapshots at whole sweeps (integers)")
    snap_steps = np.round(snap * unit).astype(np.int64)
    bounds = np.unique(np.concatenate([steps, snap_steps]))
    with_s, s_every = _s_records(lattice, t, float(record_every), s_every)
    return _Schedule(t=t, record_steps=steps, with_s=with_s, s_every=s_every, snapshot_t=snap,
                     snapshot_steps=snap_steps, boundaries=bounds, steps_per_unit=unit)


def _s_records(lattice: LatticeParams, t: np.ndarray, record_every: float, s_every: float | None
               ) -> tuple[np.ndarray, float]:
    """Which records compute s: those at multiples of ``s_every`` (a multiple of record_every),
    and the last. Default: every record, or every k-th with k the smallest that keeps the
    labelling within :data:`S_SITE_BUDGET` sites."""
    if s_every is None:
        k = max(1, math.ceil(t.size * lattice.n_sites / S_SITE_BUDGET))
    else:
        if isinstance(s_every, bool) or not isinstance(s_every, int | float | np.integer
                                                       | np.floating) \
                or not math.isfinite(s_every) or s_every <= 0:
            raise SchellingError(f"s_every must be a positive number; got s_every={s_every!r}")
        if s_every > t[-1]:
            raise SchellingError(f"s_every must be at most t_max={t[-1]:g} (s is always "
                                 f"recorded at the end); got s_every={s_every:g}")
        ratio = float(s_every) / record_every
        k = round(ratio)
        if k < 1 or abs(ratio - k) > 1e-9 * max(1.0, ratio):
            raise SchellingError(f"s_every must be a whole multiple of record_every="
                                 f"{record_every:g}; got s_every={s_every}")
    with_s = np.arange(t.size) % k == 0
    with_s[-1] = True
    return with_s, k * record_every


@dataclass
class _Record:
    """The output of one replicate."""

    x: np.ndarray
    s: np.ndarray
    unhappy: np.ndarray
    accepted: np.ndarray
    w_A: np.ndarray
    w_B: np.ndarray
    snapshots: np.ndarray
    frozen: bool
    t_frozen: float
    final: np.ndarray


def record_replicate(run: LatticeRun, schedule: _Schedule, tick: Any = None) -> _Record:
    """Advance a started run along ``schedule``, recording its observables."""
    L = run.lattice.L
    n_rec = schedule.record_steps.size
    out = {name: np.full(n_rec, np.nan) for name in ("x", "s", "unhappy", "accepted", "w_A",
                                                     "w_B")}
    snaps = np.zeros((schedule.snapshot_steps.size, L, L), dtype=np.int8)
    rec_index = {int(v): k for k, v in enumerate(schedule.record_steps)}
    snap_index = {int(v): k for k, v in enumerate(schedule.snapshot_steps)}
    accepted_since = activations_since = 0
    for target in schedule.boundaries:
        n = int(target) - run.steps
        if n > 0:
            a0, n0 = run.accepted, run.activations
            run.advance(n)
            accepted_since += run.accepted - a0
            activations_since += run.activations - n0
            if tick is not None:
                tick(n)
        k = rec_index.get(int(target))
        if k is not None:
            obs = run.observe(segregation=bool(schedule.with_s[k]))
            out["x"][k], out["s"][k], out["unhappy"][k] = obs.x, obs.s, obs.unhappy
            out["w_A"][k], out["w_B"][k] = obs.w_A, obs.w_B
            if k > 0:
                out["accepted"][k] = (accepted_since / activations_since if activations_since
                                      else math.nan)
            accepted_since = activations_since = 0
        if int(target) in snap_index:
            snaps[snap_index[int(target)]] = run.grid
    return _Record(**out, snapshots=snaps, frozen=run.frozen, t_frozen=run.t_frozen,
                   final=run.grid)


class LatticeEnsemble(InterfaceEnsemble):
    """Replicate runs of a :class:`Lattice`: a Dataset with dims (replicate, t).

    Variables: ``x`` interface density, ``s`` segregation coefficient, ``unhappy`` fraction of
    agents for whom the rule's test of contentment fails (NaN for a rule without one),
    ``accepted`` fraction of the steps since the previous record that moved an agent (for the
    sweep schedule: of the agent activations), ``w_A``, ``w_B`` the fractions of sites that are
    vacancies to which some A (B) agent that may leave would move; per replicate ``frozen`` (no
    move is possible at the end) and ``t_frozen`` (when it froze, NaN if it did not; for the
    sweep schedule the end of the sweep after which no move was possible); with snapshots,
    ``snapshot`` (replicate, snapshot_time, row, col) int8 grids (0 vacant, 1 A, 2 B) and
    ``final`` the city at t_max. The attributes record the rule (``rule``, its description:
    ``schelling.rules.from_dict`` rebuilds it) and ``phi``.
    """

    #: The class :attr:`lattice` rebuilds: the facade :class:`schelling.lattice.Lattice`, which
    #: registers itself here when it is defined.
    model_class: type[LatticeParams] = LatticeParams

    @property
    def lattice(self) -> LatticeParams:
        """The lattice of these runs, rebuilt from the provenance."""
        params = self.provenance["parameters"]
        keys = ("L", "T", "rule", "boundary", "neighbourhood", "radius", "wanted_share",
                "wanted_count", "phi", "schedule", "destination")
        return self.model_class(**{k: params[k] for k in keys if k in params})

    @property
    def x_final(self) -> np.ndarray:
        """Interface density at t_max, per replicate."""
        return self.data["x"].isel(t=-1).values

    @property
    def x_final_mean(self) -> float:
        return float(np.mean(self.x_final))

    @property
    def x_final_sem(self) -> float:
        """Standard error of :attr:`x_final_mean` (NaN for one replicate)."""
        v = self.x_final
        return float(np.std(v, ddof=1) / math.sqrt(v.size)) if v.size > 1 else math.nan

    @property
    def frozen_fraction(self) -> float:
        return float(np.mean(self.data["frozen"].values))

    def snapshot(self, replicate: int | None = None, t: float | None = None) -> np.ndarray:
        """The L x L grid of ``replicate`` (default: the first) at snapshot time ``t``
        (default: the last snapshot; without snapshots, the final city)."""
        rep = int(self.data["replicate"].values[0]) if replicate is None else replicate
        if "snapshot" not in self.data:
            if t is not None:
                raise SchellingError("this run took no snapshots; pass snapshots=[...]")
            if "final" not in self.data:
                raise SchellingError("this run kept no city; pass snapshots=[...] or "
                                     "keep_final=True")
            return self.data["final"].sel(replicate=rep).values
        da = self.data["snapshot"].sel(replicate=rep)
        if t is None:
            return da.isel(snapshot_time=-1).values
        times = self.data["snapshot_time"].values
        if not np.any(np.isclose(times, t)):
            raise SchellingError(f"no snapshot at t={t}; snapshots were taken at {list(times)}")
        return da.isel(snapshot_time=int(np.argmin(np.abs(times - t)))).values

    def summary(self) -> dict[str, Any]:
        """The numbers a command prints: final x, s, unhappy fraction, frozen fraction, seed."""
        return self.final().summary()

    def final(self) -> LatticeFinal:
        """The end of the runs (:class:`LatticeFinal`, as :func:`simulate_final` gives it)."""
        d = self.data
        last = d.isel(t=-1)
        return LatticeFinal(
            seed=self.seed, replicate_ids=d["replicate"].values, x_final=self.x_final,
            s_final=last["s"].values, unhappy_final=last["unhappy"].values,
            frozen=d["frozen"].values, t_frozen=d["t_frozen"].values,
            t_max=float(d["t"].values[-1]), time_unit=d.attrs.get("time_unit", ""),
            snapshot_times=d["snapshot_time"].values if "snapshot_time" in d.coords
            else np.zeros(0))


def _nanmean(v: np.ndarray) -> float:
    """The mean of the non-NaN values (NaN if none, silently), as xarray's ``mean`` takes it."""
    v = np.asarray(v, dtype=float)
    keep = ~np.isnan(v)
    return float(np.nanmean(v)) if keep.any() else math.nan


def _summary(x_final: np.ndarray, s_final: np.ndarray, unhappy_final: np.ndarray,
             frozen: np.ndarray, t_frozen: np.ndarray, t_max: float, seed: int
             ) -> dict[str, Any]:
    """:meth:`LatticeEnsemble.summary` from the final records (shared with
    :class:`LatticeFinal`, so the two print the same digits)."""
    n = x_final.size
    return {
        "x_final_mean": float(np.mean(x_final)),
        "x_final_sem": float(np.std(x_final, ddof=1) / math.sqrt(n)) if n > 1 else math.nan,
        "s_final_mean": _nanmean(s_final),
        "unhappy_final_mean": _nanmean(unhappy_final),
        "frozen_fraction": float(np.mean(frozen)),
        "t_frozen_mean": float(np.nanmean(t_frozen)) if np.any(frozen) else None,
        "replicates": int(n),
        "t_max": float(t_max),
        "seed": int(seed),
    }


@dataclass(frozen=True)
class LatticeFinal:
    """The end of :func:`simulate`'s runs, without the series recorded on the way: what
    :func:`simulate_final` returns, and a command prints. The same seed gives the same numbers
    as ``simulate(...).summary()`` and its ``x_final``, ``frozen``, ``t_frozen``."""

    seed: int
    replicate_ids: np.ndarray
    x_final: np.ndarray
    s_final: np.ndarray
    unhappy_final: np.ndarray
    frozen: np.ndarray
    t_frozen: np.ndarray
    t_max: float
    time_unit: str
    snapshot_times: np.ndarray

    @property
    def n_replicates(self) -> int:
        return int(self.replicate_ids.size)

    def summary(self) -> dict[str, Any]:
        """As :meth:`LatticeEnsemble.summary`."""
        return _summary(self.x_final, self.s_final, self.unhappy_final, self.frozen,
                        self.t_frozen, self.t_max, self.seed)


def _replicate_ids(replicates: int | None, replicate_ids: Sequence[int] | None,
                   first_replicate: int) -> np.ndarray:
    for name, value, low in (("replicates", replicates, 1),
                             ("first_replicate", first_replicate, 0)):
        if value is not None and (isinstance(value, bool)
                                  or not isinstance(value, int | np.integer) or value < low):
            raise SchellingError(
                f"{name} must be an integer of at least {low}; got {name}={value!r}")
    if replicate_ids is not None:
        ids = [int(i) for i in replicate_ids]
        if not ids or min(ids) < 0 or len(set(ids)) != len(ids):
            raise SchellingError(
                f"replicate_ids must be distinct non-negative integers; got {replicate_ids!r}")
        if replicates is not None and replicates != len(ids):
            raise SchellingError(
                f"replicates={replicates} disagrees with {len(ids)} replicate_ids; give one")
        return np.array(ids, dtype=np.int64)
    n = 1 if replicates is None else int(replicates)
    return np.arange(first_replicate, first_replicate + n, dtype=np.int64)


def _ensemble_data(runs: list[_Record], sched: _Schedule, keep_final: bool) -> dict[str, Any]:
    """The data variables of :func:`simulate`'s :class:`LatticeEnsemble`, from its records."""
    dims = ("replicate", "t")
    data: dict[str, Any] = {
        "x": (dims, np.stack([r.x for r in runs]),
              {"long_name": "interface density (fraction of unlike occupied neighbour pairs)"}),
        "s": (dims, np.stack([r.s for r in runs]),
              {"long_name": "segregation coefficient 2 sum n_c^2 / N_agents^2 (NaN where not "
                            "computed: see s_every)"}),
        "unhappy": (dims, np.stack([r.unhappy for r in runs]),
                    {"long_name": "fraction of agents unsatisfied"}),
        "accepted": (dims, np.stack([r.accepted for r in runs]),
                     {"long_name": "fraction of steps since the previous record that moved"}),
        "frozen": (("replicate",), np.array([r.frozen for r in runs], dtype=bool)),
        "t_frozen": (("replicate",), np.array([r.t_frozen for r in runs], dtype=float)),
    }
    if keep_final:
        data["final"] = (("replicate", "row", "col"), np.stack([r.final for r in runs]))
    data["w_A"] = (dims, np.stack([r.w_A for r in runs]),
                   {"long_name": "fraction of sites that are vacancies acceptable to A"})
    data["w_B"] = (dims, np.stack([r.w_B for r in runs]),
                   {"long_name": "fraction of sites that are vacancies acceptable to B"})
    if sched.snapshot_t.size:
        data["snapshot"] = (("replicate", "snapshot_time", "row", "col"),
                            np.stack([r.snapshots for r in runs]))
    return data


def simulate(
    lattice: LatticeParams,
    rho: float,
    t_max: float,
    *,
    replicates: int | None = None,
    seed: SeedLike = None,
    replicate_ids: Sequence[int] | None = None,
    first_replicate: int = 0,
    record_every: float | None = None,
    snapshots: Sequence[float] | None = None,
    s_every: float | None = None,
    keep_final: bool = True,
    progress: bool | None = None,
) -> LatticeEnsemble:
    """Simulate random cities of vacancy density ``rho`` up to time ``t_max``.

    docs/conventions.md, "Lattice rules". Replicate ``i`` starts from :func:`random_city` drawn
    from its own generator ``replicate_rng(seed, i)`` and runs the lattice's rule
    (:class:`LatticeRun`); it gives the same numbers alone as in a batch. Which replicates:
    ``replicate_ids`` exactly, or ``replicates`` of them (default 1) numbered from
    ``first_replicate`` (default 0). Observables are recorded at t = 0, record_every,
    2 record_every, ..., t_max (default: 101 records for t_max >= 100, else every unit);
    ``snapshots`` lists times at which to keep the whole city. x, the unhappy fraction and
    w_A, w_B are kept by the kernels as they move, so they cost nothing to record; s needs a
    cluster labelling of the city (~10 ns a site), so it is recorded at multiples of ``s_every``
    (a multiple of record_every) and at t_max, NaN at the other records; by default at every
    record, or at every k-th when that would label more than 2e7 sites a replicate (L = 1000:
    every 6th of the 101 default records). A frozen city (no move has a
    positive probability) is detected exactly and the run stops there (its observables stay
    constant, ``accepted`` drops to 0). Time: L*L steps a unit (random pairs), sweeps (sweep
    schedule). ``keep_final=False`` leaves out the final cities (L*L bytes a replicate).
    """
    reps, rho, (NA, NB), sched, seed_used, runs = _run(
        lattice, rho, t_max, replicates, seed, replicate_ids, first_replicate, record_every,
        snapshots, s_every, keep_final, progress, final_only=False)
    import xarray as xr  # here, not at the top: simulate_final builds no Dataset

    data = _ensemble_data(runs, sched, keep_final)
    coords: dict[str, Any] = {"replicate": reps, "t": sched.t}
    if sched.snapshot_t.size:
        coords["snapshot_time"] = sched.snapshot_t
    params = {**lattice.parameters, "rho": rho, "t_max": float(t_max),
              "record_every": float(sched.t[1] - sched.t[0]) if sched.t.size > 1 else None,
              "s_every": sched.s_every, "replicates": int(reps.size)}
    attrs = provenance(
        model="lattice", parameters=params, seed=seed_used,
        engine="numba choose" if lattice.destination == "choose" else f"numba {lattice.scheme}",
        N_A=NA, N_B=NB, time_unit=_time_unit(lattice), **lattice.rule_provenance,
    )
    return LatticeEnsemble(xr.Dataset(data, coords=coords, attrs=attrs))


def simulate_final(
    lattice: LatticeParams,
    rho: float,
    t_max: float,
    *,
    replicates: int | None = None,
    seed: SeedLike = None,
    replicate_ids: Sequence[int] | None = None,
    first_replicate: int = 0,
    record_every: float | None = None,
    snapshots: Sequence[float] | None = None,
    s_every: float | None = None,
    progress: bool | None = None,
) -> LatticeFinal:
    """The runs of :func:`simulate` (same arguments, checked alike), keeping only their end:
    x, s, the unhappy fraction, ``frozen`` and ``t_frozen`` at t_max (:class:`LatticeFinal`).

    Nothing is recorded on the way (the runs go to t_max in one chunk: the kernels give the same
    run however it is cut, :class:`LatticeRun`) and no Dataset is built, so it costs the kernel,
    one cluster labelling for s, and the start-up: what ``schelling simulate lattice`` needs
    when it writes no file. ``record_every``, ``snapshots`` and ``s_every`` are only checked.
    """
    reps, _, _, sched, seed_used, runs = _run(
        lattice, rho, t_max, replicates, seed, replicate_ids, first_replicate, record_every,
        snapshots, s_every, True, progress, final_only=True)
    return LatticeFinal(
        seed=seed_used, replicate_ids=reps,
        x_final=np.array([r.x[-1] for r in runs]), s_final=np.array([r.s[-1] for r in runs]),
        unhappy_final=np.array([r.unhappy[-1] for r in runs]),
        frozen=np.array([r.frozen for r in runs], dtype=bool),
        t_frozen=np.array([r.t_frozen for r in runs], dtype=float),
        t_max=float(sched.t[-1]), time_unit=_time_unit(lattice),
        snapshot_times=sched.snapshot_t)


def _time_unit(lattice: LatticeParams) -> str:
    if lattice.scheme == "sweep":
        return "sweeps over all agents"
    if lattice.destination == "choose":
        return "N_agents agent draws (one attempt per agent)"
    return "L*L attempted moves"


def _final_schedule(sched: _Schedule) -> _Schedule:
    """``sched`` cut down to its last record (t_max, with s), no snapshots."""
    last = sched.record_steps[-1:]
    return _Schedule(t=sched.t[-1:], record_steps=last, with_s=np.ones(1, dtype=bool),
                     s_every=sched.s_every, snapshot_t=np.zeros(0),
                     snapshot_steps=np.zeros(0, dtype=np.int64), boundaries=last,
                     steps_per_unit=sched.steps_per_unit)


def _run(lattice: LatticeParams, rho: float, t_max: float, replicates: int | None,
         seed: SeedLike, replicate_ids: Sequence[int] | None, first_replicate: int,
         record_every: float | None, snapshots: Sequence[float] | None,
         s_every: float | None, keep_final: bool, progress: bool | None, final_only: bool
         ) -> tuple[np.ndarray, float, tuple[int, int], _Schedule, int, list[_Record]]:
    """Check the arguments of :func:`simulate` and run its replicates along its schedule (or,
    ``final_only``, to t_max in one chunk)."""
    check_lattice_simulation(lattice.L, replicates, t_max, record_every, snapshots, keep_final,
                             first_replicate, replicate_ids)
    reps = _replicate_ids(replicates, replicate_ids, first_replicate)
    rho = check_rho(rho)
    NA, NB = agent_counts(lattice, rho)
    sched = _schedule(lattice, t_max, record_every, snapshots, s_every,
                      NA + NB if lattice.destination == "choose" else None)
    walk = _final_schedule(sched) if final_only else sched
    seed_used = resolve_seed(seed)
    runs: list[_Record] = []
    total = int(sched.boundaries[-1]) * int(reps.size)
    unit = "attempts" if lattice.scheme == "pairs" else "sweeps"
    engine = LatticeRun(lattice)
    label = lattice.preset or lattice.move_rule.name
    with bar(total=total, desc=f"lattice {label}", enabled=progress, unit=unit) as b:
        for rep in reps:
            engine.start(rho, seed_used, int(rep))
            runs.append(record_replicate(engine, walk, tick=b.update))
    return reps, rho, (NA, NB), sched, seed_used, runs
