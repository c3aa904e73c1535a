"""When has a run of the master equation, eq. (2), settled, and how (jammed, segregated, mixed)?

:func:`schelling.wellmixed.integrate` checks the state every 2000 steps against the criterion
below (documented in its Notes). Six constants decide every outcome of eq. (2), hence every
point of the phase diagram; :class:`SettlingCriterion` holds them, with the package's values as
its defaults, so that a run can be made with another criterion (``integrate(...,
settling=...)``) and the outcomes compared.

The evidence for each value (EVIDENCE below) was measured with ``benchmarks/measure_settling.py``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

from ..errors import SchellingError

# Evidence (benchmarks/measure_settling.py, schelling 0.1.0): 192 runs from the well-mixed
# start, adaptive integrator (rtol 1e-10), at rho_c -/+ (1e-6, 1e-5, 1e-4, 1e-3) and
# (0.01, 0.03, 0.1, 0.3) for K, T = 3,1  5,2  9,1  9,3  9,4  12,5  15,7  20,9  30,10  30,14 (rho_c
# stored) and K = 9 T_A,T_B = 3,4; K = 9 T = 3 phi = 0.4; K = 12 T_A,T_B = 5,3 phi = 0.6; K = 9
# push(T = 3) (rho_c to 1e-8): 80 jammed, 102 segregated, none mixed, 10 undecided at t_limit
# (below). Each constant was moved alone by 10^-6 .. 10^6 and the criterion replayed on the
# checks of the same run; "same outcomes" is the range of the constant over which all 182
# decided runs keep theirs (full runs, jamming.outcome; the bisection's early-stopping runs in
# brackets where they differ).

#: jammed: ``W <= JAM_ETA lambda^2`` (and lambda < 0). At the jam decision W/lambda^2 lies in
#: 1e-38 .. 3.5e-3 (largest near rho_c at large K: K = 30, T = 14, rho_c - 1.4e-6); runs that
#: escape have W/lambda^2 >= 35 while lambda < 0 and never reach W <= JAM_W_TOL (their W stays
#: >= 1e-6). Same outcomes for JAM_ETA in [5e-5, 5e4] (the ladder's end); below 5e-5 the
#: near-critical jams of K = 20, 30 are decided later than the measurement followed them.
JAM_ETA = 0.05
#: jammed: the mobility W must first fall to JAM_W_TOL. W at the jam decision: 1e-45 .. 1e-11
#: (near rho_c the first check below the bound, 2e-12 .. 1e-11; far from it W has long
#: underflowed); escaping runs keep W >= 9.98e-7. Same outcomes for JAM_W_TOL in
#: [1e-13, 1e-5] (the ladder's end); at 1e-14 near-critical jams are decided later than
#: followed.
JAM_W_TOL = 1e-11
#: segregated: W >= SEG_W_MIN (agents still move); below it only "jammed" can be decided.
#: W at a segregated decision: 5.3e-3 .. 0.49 (smallest: the segregated equilibria of
#: K = 15, T = 7 and K = 30, T = 14 at rho ~ 0.005); escaping runs dip once to 9.98e-7 (with
#: max |dF/dt| = 1.9e-8 there); approaching a jam, max |dF/dt| < 1e-13 happens only once
#: W < 1e-11. Same outcomes for SEG_W_MIN in [1e-10, 1e-3]: at 1e-11, K = 30, T = 10 at
#: rho_c - 1e-5 is called "mixed" on its way to the jam; at 1e-2 the equilibria with
#: W = 5e-3 are never decided.
SEG_W_MIN = 1e-6
#: segregated (or mixed): max |dF/dt| < SETTLE_RATE_TOL. Flowing runs decided by it: max |dF/dt|
#: 2e-32 .. 1e-13; a jamming run keeps max |dF/dt| >= 1.5e-8 while W >= SEG_W_MIN. Same
#: outcomes for SETTLE_RATE_TOL in [1e-14, 1e-9] (at 1e-14 one run, K = 9, T = 1, rho = 0.512,
#: settles at t = 2.4e5 instead of 5.6e3, checked by :func:`decisions` to t_limit); at 1e-8
#: K = 30, T = 10 runs near rho_c are called "mixed" on their way to the jam.
SETTLE_RATE_TOL = 1e-13
#: segregated (or mixed): a plateau of max |dF/dt| below this is round-off. Plateaus met: the
#: floors 4e-13 (K = 5, T = 2, rho = 0.33) and 1.1e-12 (K = 3, T = 1, rho = 0.374) (the
#: adaptive integrator's rtol 1e-10 times the gross flow; the symmetric runs otherwise reach
#: 1e-13). Same outcomes for NOISE_RATE_TOL in [1e-12, 1e-4]; at 1e-13 the K = 3 run is never
#: decided (its floor is 1.1e-12).
NOISE_RATE_TOL = 1e-10
#: checks without halving max |dF/dt| that make a plateau (and no halving
#: since half the run's age: see :class:`SettlingCriterion`). Same outcomes for NOISE_CHECKS in
#: [1, 200]; at 2000 the K = 3, T = 1 plateau is followed for longer than measured. An integer:
#: x10 = 200 and /10 = 2 are both meaningful (scaled() rounds, at least 1).
NOISE_CHECKS = 20

# Undecided at t_limit = 2e7 (full runs; the early-stopping runs of the bisection decide them
# all, "segregated", by t = 1.6e5): K = 9, T_A,T_B = 3,4 at rho_c + (1e-6 .. 1e-3) and
# K = 12, T_A,T_B = 5,3, phi = 0.6 at rho_c + (1e-6 .. 0.03): max |dF/dt| still 1e-10 .. 3e-9
# at t = 2e7, falling like t^-2 (x -> 0 like 1/t: no exponential approach). Here a factor 10
# *did* change an outcome, with the criterion as it was: with NOISE_RATE_TOL x 10 the run at
# K = 9, T_A,T_B = 3,4, rho_c + 1e-3 ended "segregated" at t = 1.2e7. Twenty checks without
# halving max |dF/dt| are 1.2e5 of time there, while a rate falling like t^-2 halves only every
# 0.4 t: the plateau test took a slow relaxation for round-off. A plateau must now also have
# lasted half the run's age (no halving since t/2), which round-off does and a power law never
# does; with it all twelve factor-10 variants leave that run undecided, and K = 9, T = 3,
# phi = 0.4 just above rho_c (plateau-decided at t = 2.7e6 before) settles by
# max |dF/dt| < 1e-13 at t = 4.9e6 under all twelve. The symmetric runs' plateau decisions
# are unchanged (K = 3, T = 1, rho = 0.374 still at t = 1.83e5).
#
# The stiff integrator (CVODE's BDF, ``method="stiff"``, the jamming-point search's default)
# is checked at other times (every 2% of t rather than every 2000 steps, about 50 checks per
# e-fold of t; in the bottleneck near rho_c that is ~1e4 of time between checks where
# Dormand-Prince's are ~6e3), so its evidence was taken again: the factor-10 test of
# tests/wellmixed/test_settling.py (each constant x10 and /10, on the twelve runs there: K, T =
# 3,1 9,3 9,4 near and far from rho_c, T_A,T_B = 3,4 near and far, full and early-stopping
# runs) keeps every outcome with either integrator, and the decisions of :func:`decisions` are
# those of the integrator for both. The plateau test sees fewer, sparser checks with CVODE,
# but also needs no halving since half the run's age, which does not depend on the cadence.


@dataclass(frozen=True)
class SettlingCriterion:
    """The constants of the settling criterion of eq. (2) (:func:`~schelling.wellmixed.integrate`).

    - *jammed*: mobility ``W <= jam_w_tol`` and the re-mobilisation rate ``lambda < 0`` of the
      projected absorbing state with ``W <= jam_eta * lambda**2``;
    - *segregated* (or *mixed*, by x): ``W >= seg_w_min`` and ``max |dF/dt| < settle_rate_tol``,
      or ``max |dF/dt| < noise_rate_tol`` on a plateau: without halving for ``noise_checks``
      checks and since half the run's age (``t >= 2 t_halved``: round-off is flat, a slow
      relaxation keeps halving).

    Each constant can be moved by a factor 10 either way without changing any outcome measured
    (module constants above: the measured margins).

    The default is the package's criterion; :meth:`scaled` moves one constant.
    """

    jam_eta: float = JAM_ETA
    jam_w_tol: float = JAM_W_TOL
    seg_w_min: float = SEG_W_MIN
    settle_rate_tol: float = SETTLE_RATE_TOL
    noise_rate_tol: float = NOISE_RATE_TOL
    noise_checks: int = NOISE_CHECKS

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name == "noise_checks":
                if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                    raise SchellingError(f"noise_checks must be a whole number >= 1; got {value!r}")
            elif (isinstance(value, bool) or not isinstance(value, (int, float))
                  or not (value > 0 and math.isfinite(value))):
                raise SchellingError(f"{f.name} must be a positive number; got {value!r}")

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The constants, by field name (``jam_eta``, ..., ``noise_checks``)."""
        return tuple(f.name for f in dataclasses.fields(cls))

    def scaled(self, name: str, factor: float) -> SettlingCriterion:
        """This criterion with the constant ``name`` (field name, or the module constant's
        name such as ``"JAM_ETA"``) multiplied by ``factor``; ``noise_checks`` is rounded to
        the nearest whole number, at least 1."""
        field = name.lower()
        if field not in self.names():
            raise SchellingError(f"no settling constant {name!r}; choose from {self.names()}")
        if not (factor > 0 and math.isfinite(factor)):
            raise SchellingError(f"factor must be a positive number; got {factor!r}")
        value = getattr(self, field) * factor
        if field == "noise_checks":
            value = max(1, round(value))
        return dataclasses.replace(self, **{field: value})


#: The package's criterion.
DEFAULT = SettlingCriterion()


@dataclass(frozen=True)
class Decision:
    """How a run of eq. (2) ended under one criterion: ``outcome`` ("jammed", "segregated",
    "mixed", or "undecided" when ``t_limit`` came first) at ``t_settle`` (NaN if undecided)."""

    outcome: str
    t_settle: float


def decisions(model, rho: float, criteria: Sequence[SettlingCriterion], *,
              early: bool = False, t_limit: float = 2e7, rtol: float = 1e-10,
              atol: float = 1e-30, method: str = "adaptive") -> list[Decision]:
    """The outcome of eq. (2) from the well-mixed start under each criterion, from one
    integration.

    The trajectory of eq. (2) does not depend on the criterion, only where the run stops, so
    one integration, checked by every criterion at the same checks, gives for each exactly the
    outcome and ``t_settle`` of ``integrate(model, rho, settling=c, record=False,
    t_limit=t_limit, stop_when_segregated=early, method=method)`` (an integrator with error
    control, ``"adaptive"``, ``"stiff"`` or ``"rodas4"``; ``jamming.outcome`` for
    ``early=False``, a step of the bisection of ``jamming.jamming_point`` for ``early=True``).
    The run goes on until every criterion has decided, or ``t_limit``.
    """
    from . import meanfield as mf  # meanfield imports this module

    crits = list(criteria)
    if not crits or not all(isinstance(c, SettlingCriterion) for c in crits):
        raise SchellingError("criteria must be a non-empty list of SettlingCriterion")
    if not (t_limit > 0 and math.isfinite(t_limit)):
        raise SchellingError(f"t_limit must be a positive number; got {t_limit}")
    if method not in mf.ADAPTIVE_METHODS:
        raise SchellingError(f"method must be one of {', '.join(mf.ADAPTIVE_METHODS)}; "
                             f"got {method!r}")
    mf._check_integrator(method, 0.01, rtol, atol, t_limit)
    F0 = mf.initial_state(model, rho, "well-mixed")
    run = mf._Integrator.start(model, F0, mf._use_mirror(model, F0, None), method, 0.01,
                               rtol, atol)
    checks = [mf._Settling(early=early, criterion=c) for c in crits]
    found: list[Decision | None] = [None] * len(crits)
    while not run.reached(t_limit) and None in found:
        run.advance(t_limit)
        for j, settling in enumerate(checks):
            if found[j] is None:
                verdict, _ = settling.check(model, run)
                if verdict is not None:
                    found[j] = Decision(verdict, run.t)
    return [d or Decision("undecided", math.nan) for d in found]
