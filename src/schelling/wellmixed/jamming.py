"""The jamming transition of Model A's mean field (paper section II, Figs. 1 and 3).

- :func:`outcome`: does the flow from the well-mixed start jam or segregate?
- :func:`jamming_point`: rho_c as a bracket certified by that outcome (jammed below,
  segregated above), its probes placed by extrapolating the slowest eigenvalue of the
  jammed end states to zero (or by plain bisection), and independently by that
  extrapolation alone (saddle-node: lambda^2 ~ rho_c - rho, docs/conventions.md,
  "Jammed state").
- :func:`x_inf_curve`: x_inf(rho), the line of Fig. 1.
- :func:`relaxation_times`: R(rho) of eq. (3) just above rho_c and its power law (Fig. 3).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np

from ..errors import SchellingError
from ..progress import bar
from ..results import provenance
from ..validation import check_meanfield, check_rho
from .definition import WellMixedParams as WellMixed  # the parameters, not the facade
from .meanfield import Method, Trajectory, integrate, resolve_method
from .settling import SettlingCriterion

if TYPE_CHECKING:
    import xarray as xr

#: The rho grid scanned upwards to bracket the first jammed -> segregated change.
SCAN_GRID = np.concatenate([np.geomspace(1e-4, 0.04, 12), np.arange(0.05, 0.951, 0.025)])
MIN_TOL = 1e-11
#: Longest run in a search with an explicit integrator (Dormand-Prince, Euler) or RODAS4; a
#: run still in the bottleneck then is within ~1e-11 of rho_c.
BISECTION_T_LIMIT = 2e7
#: Longest run in a search with CVODE (``method="stiff"``), whose steps grow with the age of
#: a slow run, so that a 100-times longer limit costs little. It is needed where the jammed
#: states just below rho_c relax slowly: at K = 25, T = 1, 2e-10 below rho_c, the slowest
#: eigenvalue is -4e-7 and the run settles at t = 2.9e7 (tests/wellmixed/test_jamming.py).
STIFF_T_LIMIT = 2e9


def search_t_limit(method: str) -> float:
    """The longest run of a jamming-point search with integrator ``method``."""
    return STIFF_T_LIMIT if method == "stiff" else BISECTION_T_LIMIT
#: How the probes of :func:`jamming_point` are placed (see there).
Strategy = Literal["guided", "bisection"]
STRATEGIES = ("guided", "bisection")


#: The integrator of a jamming-point search (and of :func:`outcome`) unless told otherwise
#: (:data:`~.meanfield.METHODS`): CVODE's BDF with the analytic Jacobian, whose steps in the
#: saddle-node bottleneck near rho_c are not held to Dormand-Prince's stability limit (its
#: brackets overlap Dormand-Prince's: tests/wellmixed/test_stiff.py; speed:
#: benchmarks/bench_rho_c.py). For a rule that does not factorise, Dormand-Prince.
SEARCH_METHOD: Method = "stiff"


@dataclass(frozen=True)
class IntegratorChoice:
    method: Method = SEARCH_METHOD
    dt: float = 0.01
    rtol: float = 1e-10
    atol: float = 1e-30
    t_limit: float | None = None  # None: search_t_limit(method)
    settling: SettlingCriterion | None = None

    def run(self, model: WellMixed, rho: float, **kwargs) -> Trajectory:
        check_meanfield(model.K, dt=self.dt)
        method = resolve_method(model, self.method)
        t_limit = search_t_limit(method) if self.t_limit is None else self.t_limit
        return integrate(model, rho, method=method, dt=self.dt, rtol=self.rtol,
                         atol=self.atol, t_limit=t_limit, record=False,
                         settling=self.settling, **kwargs)

    def decide(self, model: WellMixed, rho: float) -> Trajectory:
        """A run that stops once its outcome is decided (segregated: not yet settled)."""
        return self.run(model, rho, stop_when_segregated=True)


def outcome(model: WellMixed, rho: float, *, method: Method = SEARCH_METHOD, dt: float = 0.01,
            rtol: float = 1e-10, atol: float = 1e-30,
            t_limit: float | None = None, settling: SettlingCriterion | None = None
            ) -> Trajectory:
    """Integrate eq. (2) from the well-mixed start to equilibrium; ``.outcome`` tells how
    (``settling``: the criterion's constants, :mod:`schelling.wellmixed.settling`;
    ``t_limit``: the longest run, by default :func:`search_t_limit` of the method)."""
    return IntegratorChoice(method, dt, rtol, atol, t_limit, settling).run(model, rho)


def _can_jam(model: WellMixed) -> bool:
    """Can the rule leave a city with no possible move? (Not for logit moves at T > 0.)"""
    return model.tables.can_refuse


def _decided(tr: Trajectory) -> bool:
    """Did the run end in the low-density phase: jammed (or, for a rule without absorbing
    states, settled well mixed)? False: it segregated."""
    if tr.outcome == "undecided":
        raise SchellingError(
            f"the run at rho={tr.rho!r} did not settle by t={tr.t_end:.3g}; raise t_limit"
        )
    return tr.outcome == ("jammed" if _can_jam(tr.model) else "mixed")


@dataclass(frozen=True)
class EigenvalueEstimate:
    """rho_c from the slowest eigenvalue lambda of jammed end states just below rho_c.

    Near the saddle-node, rho is analytic in lambda: ``rho = rho_c + c2 lambda^2 +
    c3 |lambda|^3 + c4 lambda^4``, fitted by least squares to six end states;
    ``rho_c`` is its value at lambda = 0.
    """

    rho_c: float
    stderr: float
    rho: list[float]
    growth_rate: list[float]


@dataclass(frozen=True)
class JammingPoint:
    """The jamming point rho_c(K, T) of the mean field, with how it was found.

    ``rho_c`` is the midpoint of ``bracket`` = (highest jammed, lowest segregated rho
    run), whose width is at most ``tol``; ``strategy`` says how the runs were placed
    ("guided" or "bisection", :func:`jamming_point`); ``has_transition`` is False when the flow from
    the well-mixed start segregates (or jams) at every rho scanned, in which case
    ``rho_c`` is None and ``note`` says which. For a rule without absorbing states
    (logit moves) "jammed" reads "settled well mixed" (x >= 0.25). ``rule`` and ``phi``
    describe the model (``T`` is None unless its rule is the paper's threshold rule).
    """

    K: int
    T: int | None
    has_transition: bool
    rho_c: float | None
    bracket: tuple[float, float] | None
    tol: float
    method: str
    dt: float | None
    eigenvalue: EigenvalueEstimate | None
    integrations: int
    note: str = ""
    rule: dict | None = None
    phi: float = 0.5
    strategy: str = "guided"

    @property
    def uncertainty(self) -> float | None:
        return None if self.bracket is None else (self.bracket[1] - self.bracket[0]) / 2

    @property
    def eigenvalue_estimate(self) -> float | None:
        return None if self.eigenvalue is None else self.eigenvalue.rho_c

    def to_dict(self) -> dict:
        d = asdict(self)
        d["uncertainty"] = self.uncertainty
        d["eigenvalue_estimate"] = self.eigenvalue_estimate
        return d

    def _repr_html_(self) -> str:  # a notebook shows it so
        from ..display import jamming_point_html
        return jamming_point_html(self)


def _scan_bracket(model: WellMixed, choice: IntegratorChoice, on_run: Callable[[], None]
                  ) -> tuple[_Bracket | None, str]:
    """The first jammed -> segregated change on :data:`SCAN_GRID` (None, and why, if none);
    the bracket keeps the growth rates of the jammed runs below it."""
    br = None
    for rho in map(float, SCAN_GRID):
        tr = choice.decide(model, rho)
        on_run()
        if _decided(tr):
            br = br or _Bracket(rho, math.inf)
            br.add(rho, tr)
        elif br is None:
            return None, (f"segregates at every rho scanned, down to "
                          f"rho = {SCAN_GRID[0]:g} (no jammed phase)")
        else:
            br.add(rho, tr)
            return br, ""
    return None, (f"jams at every rho scanned, up to rho = {SCAN_GRID[-1]:g} "
                  f"(no segregated phase)")


def eigenvalue_estimate(model: WellMixed, rho_jammed: float, scale: float, *,
                        choice: IntegratorChoice | None = None,
                        on_run: Callable[[], None] | None = None) -> EigenvalueEstimate:
    """Extrapolate the slowest eigenvalue of jammed end states to zero.

    The end states at ``rho_jammed - scale * 2**k`` (k = 0..5) must all jam; their
    Perron-Frobenius rates lambda < 0 vanish like sqrt(rho_c - rho).
    """
    choice = choice or IntegratorChoice()
    rhos, lams = [], []
    for k in range(6):
        rho = rho_jammed - scale * 2.0**k
        if rho <= 0:
            break
        tr = choice.run(model, rho)
        if on_run:
            on_run()
        if tr.outcome != "jammed":
            raise SchellingError(f"expected a jammed end state at rho={rho}; got {tr.outcome}")
        rhos.append(rho)
        lams.append(tr.growth_rate)
    if len(rhos) < 4:
        raise SchellingError("too few jammed points below rho_c to extrapolate the eigenvalue")
    lam = np.array(lams)
    design = np.vstack([np.ones_like(lam), lam**2, np.abs(lam) ** 3, lam**4]).T
    coef, *_ = np.linalg.lstsq(design, np.array(rhos), rcond=None)
    resid = np.array(rhos) - design @ coef
    dof = max(1, len(rhos) - design.shape[1])
    cov = np.linalg.pinv(design.T @ design) * (resid @ resid) / dof
    return EigenvalueEstimate(rho_c=float(coef[0]), stderr=float(math.sqrt(max(cov[0, 0], 0))),
                              rho=rhos, growth_rate=lams)


@dataclass
class _Bracket:
    """The certificate of rho_c: ``lo`` ended in the low phase (jammed), ``hi`` segregated,
    both actual outcomes of eq. (2); and the (rho, lambda_PF) of the jammed runs so far."""

    lo: float
    hi: float
    jammed: list[tuple[float, float]] = field(default_factory=list)

    @property
    def width(self) -> float:
        return self.hi - self.lo

    def add(self, rho: float, tr: Trajectory) -> None:
        """Move the end of the bracket that the decided run ``tr`` at ``rho`` certifies."""
        if _decided(tr):
            self.lo = max(self.lo, rho)
            if tr.outcome == "jammed" and math.isfinite(tr.growth_rate) and tr.growth_rate < 0:
                self.jammed.append((rho, tr.growth_rate))
        else:
            self.hi = min(self.hi, rho)


def _probe(model: WellMixed, choice: IntegratorChoice, br: _Bracket, rho: float, tol: float,
           tick: Callable[[], None]) -> bool:
    """Decide the outcome at ``rho`` (inside the bracket) and shrink the bracket.

    Returns False when the run was still in the saddle-node bottleneck at ``t_limit``:
    ``rho`` then lies within about (C / t_limit)^2 of rho_c, and the bracket is closed
    around it by two more runs at ``rho -+ tol/4``; the search is over.
    """
    tr = choice.decide(model, rho)
    tick()
    if tr.outcome != "undecided":
        br.add(rho, tr)
        return True
    lo_new, hi_new = max(br.lo, rho - tol / 4), min(br.hi, rho + tol / 4)
    jam_lo, jam_hi = (_decided(choice.decide(model, r)) for r in (lo_new, hi_new))
    tick()
    tick()
    if not jam_lo or jam_hi:
        raise SchellingError(f"the outcome near rho={rho} is not monotonic in rho")
    br.lo, br.hi = lo_new, hi_new
    return False


def _bisect(model: WellMixed, choice: IntegratorChoice, br: _Bracket, tol: float,
            tick: Callable[[], None]) -> None:
    """Plain bisection on the outcome, down to a bracket of width ``tol``."""
    while br.width > tol:
        mid = 0.5 * (br.lo + br.hi)
        if mid <= br.lo or mid >= br.hi or not _probe(model, choice, br, mid, tol, tick):
            break


def _extrapolate(jammed: Sequence[tuple[float, float]], lo: float
                 ) -> tuple[float, float] | None:
    """rho_c from the growth rates lambda_PF < 0 of jammed end states, and a scale of its error.

    The saddle-node of :class:`EigenvalueEstimate`: ``rho = rho_c + c2 lambda^2 + c3
    |lambda|^3``. The three runs nearest rho_c give the estimate; the nearest two (with
    ``c3 = 0``) another, whose difference from it is the error scale (with only two runs
    the error is unknown: inf). None with fewer than two runs or an estimate not above ``lo``.
    """
    pts = sorted(jammed)[-3:]
    if len(pts) < 2:
        return None
    rho = np.array([r for r, _ in pts]) - lo
    lam = np.abs(np.array([g for _, g in pts]))
    x = lam / lam.max()
    with np.errstate(all="ignore"):
        two = np.linalg.lstsq(np.vstack([np.ones(2), x[-2:] ** 2]).T, rho[-2:], rcond=None)[0][0]
        if len(pts) == 3:
            three = np.linalg.lstsq(np.vstack([np.ones(3), x**2, x**3]).T, rho, rcond=None)[0][0]
            est, err = three, abs(three - two)
        else:
            est, err = two, math.inf
    if not (math.isfinite(est) and est > 0):
        return None
    return lo + float(est), float(err)


#: Guided probes: a probe below the estimate keeps this many error scales from it ...
GUIDED_MARGIN = 16.0
#: ... and comes at most this fraction of the way closer to it from the last jammed run;
GUIDED_STEP = 1 / 8
#: the estimate places the final bracket once its error scale is below this times tol.
GUIDED_TRUST = 0.25


def _jam_end(hi: float, tol: float) -> float:
    """The smallest rho with ``hi - rho <= tol`` in floating point: where the final jammed run
    goes."""
    rho = hi - tol
    while hi - rho > tol:
        rho = float(np.nextafter(rho, hi))
    return rho


def _guided_probe(br: _Bracket, tol: float) -> float | None:
    """Where to decide the outcome next, from the extrapolated rho_c (None: bisect).

    While the estimate is uncertain, a run below it at a safe margin (a closer jammed end
    state: a better estimate); once its error is below tol / 4, the final bracket around it:
    first ``rho_hat + tol/2`` (should segregate), then ``hi - tol`` (should jam).
    """
    fit = _extrapolate(br.jammed, br.lo)
    if fit is None:
        return None
    rho_hat, err = fit
    if err <= GUIDED_TRUST * tol:
        seg = rho_hat + tol / 2
        rho = seg if br.hi - seg > GUIDED_TRUST * tol else _jam_end(br.hi, tol)
    else:
        d = min(GUIDED_MARGIN * err, GUIDED_STEP * (rho_hat - br.lo))
        rho = rho_hat - d if d >= tol / 2 else rho_hat + tol / 2
    return rho if br.lo < rho < br.hi else None


def _guided(model: WellMixed, choice: IntegratorChoice, br: _Bracket, tol: float,
            tick: Callable[[], None]) -> None:
    """Shrink the certified bracket to ``tol`` with probes placed by :func:`_guided_probe`.

    Every probe is an actual outcome of eq. (2) inside the bracket, so the bracket stays the
    certificate whatever the estimate. Where the estimate has nothing to say (fewer than two
    jammed runs, a fit outside the bracket), and after twice as many guided probes as
    bisection would need, a bisection step.
    """
    budget = 2 * math.ceil(math.log2(max(br.width / tol, 2.0)))
    while br.width > tol:
        rho = _guided_probe(br, tol) if budget > 0 else None
        budget -= 1
        if rho is None:
            rho = 0.5 * (br.lo + br.hi)
            if rho <= br.lo or rho >= br.hi:
                break
        if not _probe(model, choice, br, rho, tol, tick):
            break


def jamming_point(
    model: WellMixed,
    *,
    tol: float = 1e-9,
    method: Method = SEARCH_METHOD,
    dt: float = 0.01,
    rtol: float = 1e-10,
    atol: float = 1e-30,
    bracket: tuple[float, float] | None = None,
    eigen: bool = True,
    t_limit: float | None = None,
    progress: bool | None = None,
    strategy: Strategy = "guided",
    settling: SettlingCriterion | None = None,
) -> JammingPoint:
    """The jamming point rho_c of the mean field from the well-mixed start.

    rho_c is bracketed by the outcomes of integrations of eq. (2) (jammed below rho_c,
    segregated above) down to a bracket of width ``tol``; the bracket is the certificate,
    its two ends actual runs. ``strategy="bisection"`` halves it with each run; ``"guided"``
    (default) places the runs by extrapolating rho(lambda) of the jammed runs so far to
    lambda = 0 (the saddle-node of :func:`eigenvalue_estimate`: lambda^2 is linear in rho at
    rho_c), so that the final bracket takes two runs near rho_c instead of a dozen, and
    bisects where the extrapolation has nothing to say. Both brackets hold the same rho_c,
    so they agree within ``tol``. Then, if ``eigen``, the independent estimate of
    :func:`eigenvalue_estimate` from jammed end states below the bracket. ``bracket``
    (jammed rho, segregated rho) skips the initial scan. For a rule without absorbing
    states (logit moves) the low phase is "settled well mixed", there is no lambda to
    extrapolate (the search bisects) and no eigenvalue estimate. ``settling``: the
    constants that decide each run's outcome (:mod:`schelling.wellmixed.settling`;
    ``None``: the package's); ``t_limit``: the longest run (``None``:
    :func:`search_t_limit`, 2e9 for CVODE and 2e7 for the others).

    With the converged default integrator rho_c = 0.0796145 for K = 9, T = 3; forward
    Euler shifts it by about +7.8e-5 dt (the paper's 0.079615 is Euler with dt ~ 0.01).
    """
    if not (tol > 0 and math.isfinite(tol)):
        raise SchellingError(f"tol must be a positive number; got tol={tol}")
    if tol < MIN_TOL:
        raise SchellingError(
            f"tol={tol:g} cannot be met: the integrations decide the outcome to about "
            f"{MIN_TOL:g} in rho; use tol >= {MIN_TOL:g}"
        )
    if strategy not in STRATEGIES:
        raise SchellingError(f"strategy must be one of {', '.join(STRATEGIES)}; "
                             f"got {strategy!r}")
    method = resolve_method(model, method)
    choice = IntegratorChoice(method, dt, rtol, atol, t_limit, settling)
    count = 0
    described = {"rule": model.rule.describe(), "phi": model.phi, "strategy": strategy}
    phase = "jam" if _can_jam(model) else "stay mixed"
    if not _can_jam(model):
        eigen = False  # no absorbing state, no lambda_PF to extrapolate
    with bar(total=None, desc=f"rho_c {model.label}", enabled=progress, unit="run") as pbar:
        def tick() -> None:
            nonlocal count
            count += 1
            pbar.update(1)

        if bracket is None:
            br, note = _scan_bracket(model, choice, tick)
            if br is None:
                return JammingPoint(K=model.K, T=model.T, has_transition=False, rho_c=None,
                                    bracket=None, tol=tol, method=method,
                                    dt=dt if method == "euler" else None, eigenvalue=None,
                                    integrations=count, note=note, **described)
        else:
            br = _checked_bracket(model, choice, bracket, phase, tick)
        pbar.total = count + math.ceil(math.log2(max(br.width / tol, 1.0))) + (6 if eigen else 0)
        (_guided if strategy == "guided" else _bisect)(model, choice, br, tol, tick)
        pbar.total = count + (6 if eigen else 0)
        lo, hi = br.lo, br.hi
        estimate = None
        if eigen:
            scale = max(hi - lo, 1e-6) * 4
            estimate = eigenvalue_estimate(model, lo, scale, choice=choice, on_run=tick)
    return JammingPoint(K=model.K, T=model.T, has_transition=True, rho_c=0.5 * (lo + hi),
                        bracket=(lo, hi), tol=tol, method=method,
                        dt=dt if method == "euler" else None, eigenvalue=estimate,
                        integrations=count, **described)


def _checked_bracket(model: WellMixed, choice: IntegratorChoice,
                     bracket: tuple[float, float], phase: str, tick: Callable[[], None]
                     ) -> _Bracket:
    """A bracket given by the caller, its two ends decided."""
    lo, hi = (check_rho(r) for r in bracket)
    if not lo < hi:
        raise SchellingError(f"bracket must be (jammed rho, segregated rho) with "
                             f"the first smaller; got {bracket}")
    br = _Bracket(lo, hi)
    tr = choice.decide(model, lo)
    tick()
    if not _decided(tr):
        raise SchellingError(f"bracket: the flow at rho={lo} does not {phase}")
    br.add(lo, tr)
    tr = choice.decide(model, hi)
    tick()
    if _decided(tr):
        raise SchellingError(f"bracket: the flow at rho={hi} does not segregate")
    return br


# ----------------------------------------------------------------------------------------
# Fig. 1: x_inf(rho)
# ----------------------------------------------------------------------------------------
def x_inf_curve(model: WellMixed, rho: Sequence[float] | np.ndarray, *,
                initial: str = "well-mixed", method: Method = "adaptive", dt: float = 0.01,
                rtol: float = 1e-10, atol: float = 1e-30, t_limit: float = 1e8,
                progress: bool | None = None) -> xr.Dataset:
    """x_inf at each rho, integrating eq. (2) to equilibrium (the solid line of Fig. 1).

    Returns a Dataset over ``rho`` with ``x_inf``, ``x_pairs_inf``, ``outcome`` and
    ``t_settle``.
    """
    rhos = np.asarray(rho, dtype=float)
    if rhos.ndim != 1 or rhos.size == 0:
        raise SchellingError("rho must be a non-empty 1-D list of vacancy densities")
    for r in rhos:
        check_rho(r)
    choice = IntegratorChoice(method, dt, rtol, atol, t_limit)
    x, xp, out, ts = [], [], [], []
    with bar(total=len(rhos), desc="x_inf(rho)", enabled=progress, unit="rho") as pbar:
        for r in rhos:
            tr = choice.run(model, float(r), initial=initial)
            x.append(tr.x_inf)
            xp.append(float(tr.x_pairs[-1]))
            out.append(tr.outcome)
            ts.append(tr.t_settle)
            pbar.update(1)
    import xarray as xr

    ds = xr.Dataset(
        {"x_inf": ("rho", np.array(x)), "x_pairs_inf": ("rho", np.array(xp)),
         "outcome": ("rho", np.array(out, dtype=str)), "t_settle": ("rho", np.array(ts))},
        coords={"rho": rhos},
    )
    ds.attrs.update(provenance(model="wellmixed.meanfield", parameters=model.parameters,
                               engine=method, dt=dt if method == "euler" else None,
                               initial=initial, **model.rule_provenance))
    return ds


# ----------------------------------------------------------------------------------------
# Fig. 3: the relaxation time R
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RelaxationFit:
    """R(rho) = integral (x - x_inf) dt at rho = rho_c + delta, and its power law.

    ``exponent`` is the slope of log R against log delta (the paper: -1/2),
    ``exponent_stderr`` its standard error from the fit.
    """

    K: int
    T: int | None
    rho_c: float
    delta: list[float]
    R: list[float]
    exponent: float
    exponent_stderr: float
    prefactor: float
    method: str
    points: list[dict] = field(default_factory=list)


def relaxation_times(model: WellMixed, delta: Sequence[float] | np.ndarray, *,
                     rho_c: float | None = None, method: Method = "adaptive", dt: float = 0.01,
                     rtol: float = 1e-10, atol: float = 1e-30, t_limit: float = 1e9,
                     tol: float = 1e-10, progress: bool | None = None) -> RelaxationFit:
    """R (eq. 3) at rho = rho_c + delta for each delta > 0, and the fitted exponent.

    rho_c is found first (to ``tol``, by bisection with the same integrator) unless
    given. Each run goes to the segregated equilibrium; R is the integral of
    x(t) - x_inf over the run, integrated along with F.
    """
    deltas = np.asarray(delta, dtype=float)
    if deltas.ndim != 1 or deltas.size < 2 or np.any(deltas <= 0):
        raise SchellingError("delta must be a list of at least two positive numbers")
    if rho_c is None:
        jp = jamming_point(model, tol=tol, method=method, dt=dt, rtol=rtol, atol=atol,
                           eigen=False, progress=progress)
        if not jp.has_transition:
            raise SchellingError(f"{model.label} has no jamming transition: {jp.note}")
        rho_c = jp.bracket[1] if jp.bracket else jp.rho_c
    choice = IntegratorChoice(method, dt, rtol, atol, t_limit)
    R, points = [], []
    with bar(total=len(deltas), desc="R(rho)", enabled=progress, unit="rho") as pbar:
        for d in deltas:
            rho = check_rho(rho_c + d)
            tr = choice.run(model, rho)
            if tr.outcome != "segregated":
                raise SchellingError(f"rho = rho_c + {d:g} = {rho} did not segregate "
                                     f"({tr.outcome}); use larger delta")
            R.append(tr.R)
            points.append({"delta": float(d), "rho": rho, "R": tr.R, "x_inf": tr.x_inf,
                           "t_settle": tr.t_settle})
            pbar.update(1)
    logd, logR = np.log(deltas), np.log(np.array(R))
    A = np.vstack([logd, np.ones_like(logd)]).T
    coef, *_ = np.linalg.lstsq(A, logR, rcond=None)
    resid = logR - A @ coef
    dof = max(1, len(deltas) - 2)
    cov = np.linalg.inv(A.T @ A) * (resid @ resid) / dof
    return RelaxationFit(K=model.K, T=model.T, rho_c=float(rho_c), delta=deltas.tolist(), R=R,
                         exponent=float(coef[0]), exponent_stderr=float(math.sqrt(cov[0, 0])),
                         prefactor=float(math.exp(coef[1])), method=method, points=points)
