"""One run of Model A's microscopic engine, advanced in chunks of any size.

:class:`WellMixedStepper` builds the city of replicate ``replicate`` of ``seed`` exactly as
``WellMixed(K, T).simulate(..., engine="micro")`` does and feeds the same kernel
(:func:`schelling.wellmixed._kernels.micro_advance`) the same stream of 64-bit words. A step
consumes whole words and never straddles two, so the run does not depend on how it is cut into
chunks: after ``n`` steps the city is the one ``simulate(N=N, rho=rho, t_max=n / N,
engine="micro", seed=seed)`` ends with (tested). Residences keep their patch, so a picture of
the patches shows each one fill, empty and change colour. It is what the explorer steps.

The rejection-free engine (the default of ``simulate``) is not used here: it draws the waiting
time to the next move across the end of a run, so a run cut in two is a different (equally
exact) sample than the run in one piece.

Time: one unit = N steps (docs/conventions.md, "Time units").
"""

from __future__ import annotations

import numpy as np

from ..errors import SchellingError
from ..seeds import SeedLike, replicate_rng, resolve_seed
from ..validation import check_rho
from . import _kernels
from .definition import WellMixedParams
from .observables import interface_density
from .stochastic import (
    DEFAULT_JAM_THRESHOLD,
    _new_ctl,
    _Statics,
    agents_per_type,
    patch_states,
    random_city,
)

#: words (steps) per kernel call: bounds the memory of one call
_CHUNK = 1 << 18


class WellMixedStepper:
    """Replicate ``replicate`` of ``model.simulate(N=N, rho=rho, engine="micro", seed=seed)``,
    step by step.

    ``steps`` counts the steps (attempts) done, ``accepted`` the accepted attempts (moves
    inside one patch included), ``moves`` the moves that changed the patch counts.
    """

    def __init__(self, model: WellMixedParams, N: int, rho: float, seed: SeedLike = None,
                 replicate: int = 0, jam_threshold: float = DEFAULT_JAM_THRESHOLD) -> None:
        if not isinstance(model, WellMixedParams):
            raise SchellingError(f"model must be a WellMixed(K, T); got {model!r}")
        if isinstance(N, bool) or not isinstance(N, int | np.integer) or N < 1:
            raise SchellingError(f"N must be a positive integer; got N={N!r}")
        N = int(N)
        K = model.K
        if N * K > 2**32 - 1:
            raise SchellingError(f"N*K must stay below 2**32; got N={N}, K={K}")
        rho = check_rho(rho)
        n = agents_per_type(N, K, rho)
        if n < 1:
            raise SchellingError(f"rho={rho} with N*K={N * K} residences leaves no agents")
        if N * K - 2 * n < 1:
            raise SchellingError(f"rho={rho} with N*K={N * K} residences leaves no vacancy: "
                                 "raise N or rho")
        self.model = model
        self.N = N
        self.rho = rho
        self.n_A = self.n_B = n
        self.seed = resolve_seed(seed)
        self.replicate = int(replicate)
        self.jam_threshold = float(jam_threshold)
        self._rng = replicate_rng(self.seed, self.replicate)
        self._occ = random_city(self._rng, N, K, n, n)
        self._statics = _Statics(model)
        self._ps = patch_states(model, self._occ)
        self._counts = np.bincount(self._ps, minlength=model.n_states).astype(np.int64)
        self._ctl, self._xsum = _new_ctl(self._counts, self._statics.weights,
                                         self.jam_threshold, N)
        self._rec = np.zeros((1, model.n_states), dtype=np.int64)

    # ---- time ---------------------------------------------------------------------------
    @property
    def steps(self) -> int:
        return int(self._ctl[_kernels.STEP])

    @property
    def t(self) -> float:
        return self.steps / self.N

    @property
    def accepted(self) -> int:
        return int(self._ctl[_kernels.ACCEPTED])

    @property
    def moves(self) -> int:
        return int(self._ctl[_kernels.MOVES])

    @property
    def unjamming_time(self) -> float:
        """The first time x fell below ``jam_threshold`` (NaN if not yet)."""
        step = int(self._ctl[_kernels.UNJAM])
        return step / self.N if step >= 0 else float("nan")

    # ---- the run ------------------------------------------------------------------------
    def advance(self, n: int) -> int:
        """Run ``n`` more steps; return the accepted attempts among them.

        Each kernel call gets exactly as many words as steps remain, so it uses them all
        (a word rejected for exact uniformity leaves a step to do, and the next call gets a
        word for it): the words consumed are the stream's prefix, whatever the chunks.
        """
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 0:
            raise SchellingError(f"the number of steps must be a non-negative integer; got {n!r}")
        before = self.accepted
        target = self.steps + int(n)
        rec_steps = np.array([target], dtype=np.int64)
        s = self._statics
        ctl = self._ctl
        while int(ctl[_kernels.STEP]) < target:
            ctl[_kernels.REC] = 0
            k = min(target - int(ctl[_kernels.STEP]), _CHUNK)
            words = self._rng.bit_generator.random_raw(k)
            _kernels.micro_advance(words, self._occ, self._ps, self._counts, s.accepts, s.leave,
                                   s.arrive, s.weights, self.model.K,
                                   self.jam_threshold * self.N, rec_steps, self._rec, ctl,
                                   self._xsum)
        return self.accepted - before

    # ---- what it looks like -------------------------------------------------------------
    @property
    def counts(self) -> np.ndarray:
        """Patches per state (in the order of ``model.states``), a copy."""
        return self._counts.copy()

    @property
    def patch_counts(self) -> tuple[np.ndarray, np.ndarray]:
        """(a, b): A and B agents in each of the N patches, in patch order."""
        st = self.model.states
        return np.asarray(st.a)[self._ps], np.asarray(st.b)[self._ps]

    @property
    def x(self) -> float:
        """The patch-averaged interface density, computed as ``simulate`` computes it."""
        return float(interface_density(self.model, self._counts / self.N))

    @property
    def acceptable(self) -> tuple[float, float]:
        """(W_A, W_B) = sum_s F_s (v_s/K) [b_s < T] (resp. [a_s < T]): the densities of
        vacancies an A (a B) agent may move to, as in eq. (2)."""
        s = self._statics
        NK = self.N * self.model.K
        v = s.factor[1], s.factor[3]  # v [b < T] and v [a < T] per state
        return float(self._counts @ v[0]) / NK, float(self._counts @ v[1]) / NK
