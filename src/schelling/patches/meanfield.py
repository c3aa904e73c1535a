"""The K -> infinity limit of Model B on a graph of patches (docs/patches.md, eq. (P1)).

With ``alpha_i = a_i/K_i``, ``beta_i = b_i/K_i``, ``gamma_i = 1 - alpha_i - beta_i``,
``K_i = c_i K``, degree ``d_i`` and time in units of ``sum_i K_i`` steps, an A agent hops
from ``i`` to a neighbour ``j`` at rate ``c_i K alpha_i (1/d_i) gamma_j Theta_kappa(tau -
beta_j)`` per unit time, so

    d alpha_i/dt = g_i (1/c_i) sum_{j~i} c_j alpha_j / d_j - alpha_i (1/d_i) sum_{j~i} g_j,
    d beta_i/dt  = h_i (1/c_i) sum_{j~i} c_j beta_j  / d_j - beta_i  (1/d_i) sum_{j~i} h_j,

with ``g_i = gamma_i Theta_kappa(tau - beta_i)``, ``h_i = gamma_i Theta_kappa(tau - alpha_i)``
(eq. (P1)). In matrix form, with ``P = D^-1 A`` (the random walk) and ``Q = C^-1 P^T C``:
``alpha' = g (Q alpha) - alpha (P g)``. On the cycle with ``c_i = 1`` (``d_i = 2``) this is the
ring's eq. (5), ``g Delta alpha - alpha Delta g``. ``sum_i c_i alpha_i`` and
``sum_i c_i beta_i`` are conserved.

The symmetric stationary state (the base state, eq. (P2)) obeys detailed balance on every
edge: ``c_i u_i / (d_i G(u_i))`` is the same on every patch, ``G(u) = (1 - 2u)
Theta_kappa(tau - u)``. :func:`base_state` solves it by two monotone one-dimensional root
findings (no Newton iteration, no starting guess).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr
from scipy import sparse
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from scipy.special import expit

from ..errors import SchellingError
from ..results import provenance
from ..validation import check_rho, check_time
from .graphs import Graph


def theta(x: Any, kappa: float) -> Any:
    """``Theta_kappa(x) = (1 + tanh(2x/kappa))/2 = 1/(1 + exp(-4x/kappa))`` (stable form)."""
    return expit(4.0 * np.asarray(x, dtype=float) / kappa)


def theta_prime(x: Any, kappa: float) -> Any:
    """``d Theta_kappa/dx = (4/kappa) Theta (1 - Theta)``."""
    z = 4.0 * np.asarray(x, dtype=float) / kappa
    return (4.0 / kappa) * expit(z) * expit(-z)


@dataclass(frozen=True, eq=False)
class Operators:
    """The sparse operators of eq. (P1): ``P = D^-1 A`` and ``Q = C^-1 P^T C``."""

    P: sparse.csr_matrix
    Q: sparse.csr_matrix
    c: np.ndarray
    degree: np.ndarray

    @classmethod
    def of(cls, graph: Graph) -> Operators:
        A = graph.adjacency()
        d = graph.degree.astype(float)
        c = np.asarray(graph.capacity, dtype=float)
        P = sparse.diags(1.0 / d) @ A
        Q = sparse.diags(1.0 / c) @ A @ sparse.diags(c / d)
        return cls(P=sparse.csr_matrix(P), Q=sparse.csr_matrix(Q), c=c, degree=d)


def rhs(ops: Operators, tau: float, kappa: float, alpha: np.ndarray, beta: np.ndarray
        ) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (P1): ``(d alpha/dt, d beta/dt)``."""
    gamma = 1.0 - alpha - beta
    g = gamma * theta(tau - beta, kappa)
    h = gamma * theta(tau - alpha, kappa)
    return g * (ops.Q @ alpha) - alpha * (ops.P @ g), h * (ops.Q @ beta) - beta * (ops.P @ h)


def jacobian(ops: Operators, tau: float, kappa: float, alpha: np.ndarray, beta: np.ndarray
             ) -> sparse.csr_matrix:
    """The exact Jacobian of eq. (P1) in variables ``(alpha, beta)``, sparse (2n x 2n)."""
    gamma = 1.0 - alpha - beta
    th_b, th_a = theta(tau - beta, kappa), theta(tau - alpha, kappa)
    thp_b, thp_a = theta_prime(tau - beta, kappa), theta_prime(tau - alpha, kappa)
    g, h = gamma * th_b, gamma * th_a
    g_a, g_b = -th_b, -th_b - gamma * thp_b
    h_a, h_b = -th_a - gamma * thp_a, -th_a
    D = sparse.diags
    Qa, Qb = ops.Q @ alpha, ops.Q @ beta
    J_aa = D(Qa * g_a) + D(g) @ ops.Q - D(ops.P @ g) - D(alpha) @ ops.P @ D(g_a)
    J_ab = D(Qa * g_b) - D(alpha) @ ops.P @ D(g_b)
    J_bb = D(Qb * h_b) + D(h) @ ops.Q - D(ops.P @ h) - D(beta) @ ops.P @ D(h_b)
    J_ba = D(Qb * h_a) - D(beta) @ ops.P @ D(h_a)
    return sparse.csr_matrix(sparse.bmat([[J_aa, J_ab], [J_ba, J_bb]]))


# ---------------------------------------------------------------------------------------
# the base state
# ---------------------------------------------------------------------------------------
def _log_phi(u: np.ndarray, tau: float, kappa: float) -> np.ndarray:
    """``log(u / G(u))``, ``G(u) = (1 - 2u) Theta_kappa(tau - u)``: increasing on (0, 1/2)."""
    return np.log(u) - np.log1p(-2.0 * u) + np.logaddexp(0.0, -4.0 * (tau - u) / kappa)


def _invert(target: np.ndarray, tau: float, kappa: float) -> np.ndarray:
    """The u in (0, 1/2) with ``log_phi(u) = target``, patch by patch (bisection to the ulp)."""
    lo = np.zeros_like(target)
    hi = np.full_like(target, 0.5)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if np.all((mid == lo) | (mid == hi)):
            break
        up = _log_phi(mid, tau, kappa) < target
        lo = np.where(up, mid, lo)
        hi = np.where(up, hi, mid)
    return 0.5 * (lo + hi)


@dataclass(frozen=True)
class BaseState:
    """The symmetric stationary state ``alpha_i = beta_i = u_i`` of eq. (P1) (eq. (P2)).

    ``lam``: the common value of ``c_i u_i / (d_i G(u_i))``; ``residual``: the largest
    ``|d alpha_i/dt|`` of eq. (P1) there (it is stationary to rounding).
    """

    u: np.ndarray
    rho: float
    lam: float
    residual: float

    @property
    def alpha(self) -> np.ndarray:
        return self.u

    @property
    def gamma(self) -> np.ndarray:
        return 1.0 - 2.0 * self.u


def base_state(ops: Operators, tau: float, kappa: float, rho: float) -> BaseState:
    """The symmetric stationary state at mean vacancy density ``rho`` (eq. (P2)).

    Every symmetric stationary state has zero net flux over every edge (the net flux into
    ``i`` is ``sum_j G_i G_j (x_j - x_i)`` with ``x_i = c_i u_i/(d_i G_i)``, a Laplacian with
    positive weights, so ``x`` is constant on the connected graph). So ``u_i = phi^-1(lam
    d_i / c_i)`` with ``phi(u) = u / G(u)`` increasing, and ``lam`` is fixed by the number of
    agents, ``sum_i c_i u_i = (1 - rho)/2 sum_i c_i``; both are monotone 1-D root findings.
    """
    rho = check_rho(rho)
    s = (1.0 - rho) / 2.0
    shift = np.log(ops.degree / ops.c)
    mass = float(np.sum(ops.c))

    def excess(L: float) -> float:
        return float(np.sum(ops.c * _invert(L + shift, tau, kappa)) / mass - s)

    target = float(_log_phi(np.array([s]), tau, kappa)[0])
    lo, hi = target - shift.max(), target - shift.min()
    if np.ptp(ops.degree / ops.c) == 0.0:  # every d_i/c_i equal: the homogeneous state
        L, u = lo, np.full(ops.c.shape, s)
    else:
        L = brentq(excess, lo, hi, xtol=1e-15, rtol=1e-15, maxiter=200)
        u = _invert(L + shift, tau, kappa)
    da, _ = rhs(ops, tau, kappa, u, u)
    return BaseState(u=u, rho=rho, lam=float(np.exp(L)), residual=float(np.abs(da).max()))


def homogeneous_residual(ops: Operators, tau: float, kappa: float, rho: float) -> float:
    """``max_i |d alpha_i/dt|`` of eq. (P1) at ``alpha_i = beta_i = (1 - rho)/2``: zero iff
    ``sum_{j~i} c_j/d_j = c_i`` for every patch (e.g. a regular graph with equal capacities)."""
    s = np.full(ops.c.shape, (1.0 - check_rho(rho)) / 2.0)
    return float(np.abs(rhs(ops, tau, kappa, s, s)[0]).max())


# ---------------------------------------------------------------------------------------
# integration
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PatchesTrajectory:
    """A solution of eq. (P1): densities per patch at times ``t``."""

    t: np.ndarray
    alpha: np.ndarray  #: shape (len(t), n)
    beta: np.ndarray
    capacity: np.ndarray
    method: str
    parameters: dict[str, Any]

    @property
    def gamma(self) -> np.ndarray:
        return 1.0 - self.alpha - self.beta

    @property
    def zeta(self) -> np.ndarray:
        return self.alpha - self.beta

    @property
    def zeta_abs_mean(self) -> np.ndarray:
        """``<|zeta|>(t) = (1/n) sum_i |alpha_i - beta_i|`` (Fig. 4's observable)."""
        return np.abs(self.zeta).mean(axis=1)

    @property
    def rho(self) -> float:
        c = self.capacity
        return float(1.0 - np.sum(c * (self.alpha[0] + self.beta[0])) / np.sum(c))

    def to_xarray(self) -> xr.Dataset:
        n = self.alpha.shape[1]
        return xr.Dataset(
            {"alpha": (("t", "patch"), self.alpha), "beta": (("t", "patch"), self.beta),
             "gamma": (("t", "patch"), self.gamma),
             "zeta_abs_mean": ("t", self.zeta_abs_mean)},
            coords={"t": self.t, "patch": np.arange(n), "capacity": ("patch", self.capacity)},
            attrs=provenance(model="patches", parameters={**self.parameters, "rho": self.rho},
                             engine=f"meanfield-P1-{self.method}"),
        )


def check_densities(n: int, alpha: Any, beta: Any) -> tuple[np.ndarray, np.ndarray]:
    """Initial densities: ``n`` entries each, ``alpha, beta >= 0``, ``alpha + beta <= 1``."""
    alpha = np.asarray(alpha, dtype=float)
    beta = np.asarray(beta, dtype=float)
    if alpha.shape != (n,) or beta.shape != (n,):
        raise SchellingError(f"alpha and beta must each have one entry per patch ({n}); "
                             f"got shapes {alpha.shape} and {beta.shape}")
    if not (np.all(np.isfinite(alpha)) and np.all(np.isfinite(beta))) or np.any(alpha < 0) \
            or np.any(beta < 0) or np.any(alpha + beta > 1 + 1e-12):
        raise SchellingError("densities must satisfy alpha >= 0, beta >= 0, alpha + beta <= 1")
    return alpha, beta


def time_grid(t_max: float, dt: float | None, default_points: int) -> np.ndarray:
    """Times 0, dt, 2 dt, ... up to ``t_max`` (which is always included)."""
    t_max = check_time(t_max)
    step = t_max / default_points if dt is None else float(dt)
    if not (step > 0 and step <= t_max):
        raise SchellingError(f"dt must lie in (0, t_max]; got dt={dt} for t_max={t_max}")
    n = int(np.floor(t_max / step + 1e-9))
    t = np.arange(n + 1) * step
    if t[-1] < t_max * (1 - 1e-12):
        t = np.append(t, t_max)
    return t


def integrate(ops: Operators, tau: float, kappa: float, alpha0: Any, beta0: Any,
              t_max: float, *, dt: float | None = None, t_eval: Any = None,
              method: str = "DOP853", rtol: float = 1e-10, atol: float = 1e-13,
              parameters: dict[str, Any] | None = None) -> PatchesTrajectory:
    """Integrate eq. (P1) with an adaptive integrator (scipy ``solve_ivp``).

    Explicit methods cost one sparse product per stage; the implicit ones (``"BDF"``,
    ``"Radau"``) get the exact sparse Jacobian of :func:`jacobian`.
    """
    n = ops.c.shape[0]
    alpha0, beta0 = check_densities(n, alpha0, beta0)
    t = time_grid(t_max, dt, 200) if t_eval is None else np.asarray(t_eval, dtype=float)
    if method not in {"DOP853", "RK45", "RK23", "BDF", "Radau"}:
        raise SchellingError(f"method must be one of DOP853, RK45, RK23, BDF, Radau; "
                             f"got {method!r}")

    def f(_t: float, y: np.ndarray) -> np.ndarray:
        return np.concatenate(rhs(ops, tau, kappa, y[:n], y[n:]))

    kwargs: dict[str, Any] = {}
    if method in {"BDF", "Radau"}:
        kwargs["jac"] = lambda _t, y: jacobian(ops, tau, kappa, y[:n], y[n:])
    sol = solve_ivp(f, (0.0, float(t[-1])), np.concatenate([alpha0, beta0]), method=method,
                    t_eval=t, rtol=rtol, atol=atol, **kwargs)
    if not sol.success:  # pragma: no cover - the equations are smooth
        raise SchellingError(f"the integration of eq. (P1) failed: {sol.message}")
    y = sol.y.T
    return PatchesTrajectory(t=sol.t, alpha=y[:, :n], beta=y[:, n:], capacity=ops.c,
                             method=method, parameters=dict(parameters or {}))


def fit_growth_rate(t: Any, zeta_abs_mean: Any, lower: float, upper: float) -> float:
    """Least-squares slope of ``log <|zeta|>`` over the first stretch of times where it lies
    in ``[lower, upper]`` (the exponential phase); ``nan`` with fewer than 3 points."""
    t = np.asarray(t, dtype=float)
    z = np.asarray(zeta_abs_mean, dtype=float)
    inside = (z >= lower) & (z <= upper)
    if not inside.any():
        return float("nan")
    first = int(np.argmax(inside))
    stop = first
    while stop < len(z) and inside[stop]:
        stop += 1
    if stop - first < 3:
        return float("nan")
    return float(np.polyfit(t[first:stop], np.log(z[first:stop]), 1)[0])
