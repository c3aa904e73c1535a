"""The K -> infinity limit of Model B: the paper's eq. (5).

    d alpha_i/dt = g_i Delta alpha_i - alpha_i Delta g_i,  g_i = gamma_i Theta_kappa(tau - beta_i)
    d beta_i/dt  = h_i Delta beta_i  - beta_i  Delta h_i,  h_i = gamma_i Theta_kappa(tau - alpha_i)

with ``gamma = 1 - alpha - beta`` and the neighbour-average Laplacian
``Delta u_i = (u_{i+1} + u_{i-1})/2 - u_i`` (docs/conventions.md, "Model B"). Written out,
``d alpha_i/dt = (1/2) sum_{j = i +- 1} (alpha_j g_i - alpha_i g_j)``: A agents hop
from j into i at rate ``alpha_j gamma_i Theta(tau - beta_i)/2`` per unit time
(time in units of N*K steps). ``sum_i alpha_i`` and ``sum_i beta_i`` are conserved.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr
from scipy.integrate import solve_ivp

from ..errors import SchellingError
from ..results import provenance
from ..validation import check_rho, check_ring
from .linear import theta, theta_prime

if TYPE_CHECKING:
    from .definition import RingParams


def _neighbour_sum(u: np.ndarray) -> np.ndarray:
    return np.roll(u, 1, axis=-1) + np.roll(u, -1, axis=-1)


def laplacian(u: np.ndarray) -> np.ndarray:
    """The neighbour-average Laplacian on the ring: ``(u_{i+1} + u_{i-1})/2 - u_i``."""
    return 0.5 * _neighbour_sum(u) - u


def rhs(ring: RingParams, alpha: np.ndarray, beta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (4): ``(d alpha/dt, d beta/dt)`` at densities ``alpha``, ``beta``."""
    alpha = np.asarray(alpha, dtype=float)
    beta = np.asarray(beta, dtype=float)
    gamma = 1.0 - alpha - beta
    g = gamma * theta(ring.tau - beta, ring.kappa)
    h = gamma * theta(ring.tau - alpha, ring.kappa)
    dalpha = g * laplacian(alpha) - alpha * laplacian(g)
    dbeta = h * laplacian(beta) - beta * laplacian(h)
    return dalpha, dbeta


def _rhs_flat(ring: RingParams):
    N = ring.N

    def f(_t: float, y: np.ndarray) -> np.ndarray:
        da, db = rhs(ring, y[:N], y[N:])
        return np.concatenate([da, db])

    return f


def jacobian(ring: RingParams, alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """The exact Jacobian of eq. (5) at any state, in variables ``(alpha, beta)`` (2N x 2N).

    With ``S`` the neighbour-sum matrix, eq. (5) reads
    ``alpha' = (1/2)[g (S alpha) - alpha (S g)]``, ``g = (1 - alpha - beta) Theta(tau - beta)``.
    """
    alpha = np.asarray(alpha, dtype=float)
    beta = np.asarray(beta, dtype=float)
    N = ring.N
    i = np.arange(N)
    S = np.zeros((N, N))
    S[i, (i + 1) % N] = 1.0
    S[i, (i - 1) % N] = 1.0
    gamma = 1.0 - alpha - beta
    th_b, th_a = theta(ring.tau - beta, ring.kappa), theta(ring.tau - alpha, ring.kappa)
    thp_b = theta_prime(ring.tau - beta, ring.kappa)
    thp_a = theta_prime(ring.tau - alpha, ring.kappa)
    g, h = gamma * th_b, gamma * th_a
    # partial derivatives of g and h with respect to the patch's own alpha and beta
    g_a, g_b = -th_b, -th_b - gamma * thp_b
    h_a, h_b = -th_a - gamma * thp_a, -th_a

    def block(x, gx, G, own: bool) -> np.ndarray:
        # d/dy of (1/2)[G (S x) - x (S G)], where y is x itself (own) or the other density
        J = np.diag(S @ x * gx) - np.diag(x) @ S @ np.diag(gx)
        if own:
            J += np.diag(G) @ S - np.diag(S @ G)
        return 0.5 * J

    J_aa = block(alpha, g_a, g, True)
    J_ab = block(alpha, g_b, g, False)
    J_bb = block(beta, h_b, h, True)
    J_ba = block(beta, h_a, h, False)
    return np.block([[J_aa, J_ab], [J_ba, J_bb]])


def homogeneous_state(ring: RingParams, rho: float) -> tuple[np.ndarray, np.ndarray]:
    """``alpha_i = beta_i = (1 - rho)/2``: the homogeneous fixed point of eq. (5)."""
    rho = check_rho(rho)
    s = np.full(ring.N, (1.0 - rho) / 2.0)
    return s.copy(), s.copy()


def alternating_state(ring: RingParams, rho: float, epsilon: float = 1e-3
                      ) -> tuple[np.ndarray, np.ndarray]:
    """The paper's alternating perturbation ``alpha_i = s + eps(-1)^i``, ``beta_i = s - eps(-1)^i``.

    (On a ring with odd N the pattern has one defect where two equal signs meet.)
    """
    alpha, beta = homogeneous_state(ring, rho)
    s = alpha[0]
    if not 0.0 < abs(epsilon) <= s:
        raise SchellingError(f"epsilon must satisfy 0 < |epsilon| <= (1-rho)/2 = {s:g}; "
                             f"got epsilon={epsilon}")
    sign = (-1.0) ** np.arange(ring.N)
    return alpha + epsilon * sign, beta - epsilon * sign


def check_densities(ring: RingParams, alpha: Any, beta: Any) -> tuple[np.ndarray, np.ndarray]:
    """Validate initial densities: N entries each, alpha, beta >= 0, alpha + beta <= 1."""
    alpha = np.asarray(alpha, dtype=float)
    beta = np.asarray(beta, dtype=float)
    if alpha.shape != (ring.N,) or beta.shape != (ring.N,):
        raise SchellingError(f"alpha and beta must each have N = {ring.N} entries; "
                             f"got shapes {alpha.shape} and {beta.shape}")
    if np.any(alpha < 0) or np.any(beta < 0) or np.any(alpha + beta > 1 + 1e-12):
        raise SchellingError("densities must satisfy alpha >= 0, beta >= 0, alpha + beta <= 1")
    return alpha, beta


@dataclass(frozen=True)
class RingTrajectory:
    """A solution of eq. (5): densities per patch at times ``t``."""

    ring: RingParams
    t: np.ndarray
    alpha: np.ndarray  #: shape (len(t), N)
    beta: np.ndarray
    method: str

    @property
    def gamma(self) -> np.ndarray:
        return 1.0 - self.alpha - self.beta

    @property
    def zeta(self) -> np.ndarray:
        return self.alpha - self.beta

    @property
    def zeta_abs_mean(self) -> np.ndarray:
        """``<|zeta|>(t) = (1/N) sum_i |alpha_i - beta_i|`` (the paper's Fig. 4 observable)."""
        return np.abs(self.zeta).mean(axis=1)

    @property
    def rho(self) -> float:
        return float(1.0 - (self.alpha[0] + self.beta[0]).mean())

    def to_xarray(self) -> xr.Dataset:
        return xr.Dataset(
            {
                "alpha": (("t", "patch"), self.alpha),
                "beta": (("t", "patch"), self.beta),
                "gamma": (("t", "patch"), self.gamma),
                "zeta_abs_mean": ("t", self.zeta_abs_mean),
            },
            coords={"t": self.t, "patch": np.arange(self.ring.N)},
            attrs=provenance(model="ring", parameters={**self.ring.parameters, "rho": self.rho},
                             engine=f"meanfield-eq5-{self.method}"),
        )

    def _repr_html_(self) -> str:  # a notebook shows it so
        from ..display import ring_trajectory_html
        return ring_trajectory_html(self)

    def __repr__(self) -> str:  # short: the arrays are in to_xarray()
        from ..display import short_repr
        return short_repr(self, ('ring', 'rho', 'method'))


def integrate(ring: RingParams, alpha0: Any, beta0: Any, t_max: float, *, dt: float | None = None,
              t_eval: Any = None, method: str = "DOP853", rtol: float = 1e-10,
              atol: float = 1e-13) -> RingTrajectory:
    """Integrate eq. (5) from ``(alpha0, beta0)`` up to ``t_max``.

    Output at ``t_eval`` if given, else every ``dt`` (default ``t_max/200``). The
    default integrator is DOP853 with tight tolerances; stiff methods (``"Radau"``,
    ``"BDF"``, ``"LSODA"``) get the exact Jacobian of :func:`jacobian`.
    """
    alpha0, beta0 = check_densities(ring, alpha0, beta0)
    if not t_max > 0:
        raise SchellingError(f"t_max must be positive; got t_max={t_max}")
    check_ring(ring.N, t_max=t_max, dt=dt, meanfield=True)
    if t_eval is None:
        step = t_max / 200 if dt is None else float(dt)
        if not step > 0:
            raise SchellingError(f"dt must be positive; got dt={dt}")
        n = int(np.floor(t_max / step + 1e-9))
        t_eval = np.arange(n + 1) * step
        if t_eval[-1] < t_max - 1e-12:
            t_eval = np.append(t_eval, t_max)
    t_eval = np.asarray(t_eval, dtype=float)
    N = ring.N
    kwargs: dict[str, Any] = {}
    if method in {"Radau", "BDF", "LSODA"}:
        kwargs["jac"] = lambda _t, y: jacobian(ring, y[:N], y[N:])
    sol = solve_ivp(_rhs_flat(ring), (0.0, float(t_max)), np.concatenate([alpha0, beta0]),
                    method=method, t_eval=t_eval, rtol=rtol, atol=atol, **kwargs)
    if not sol.success:  # pragma: no cover - the equations are smooth
        raise SchellingError(f"the integration of eq. (5) failed: {sol.message}")
    y = sol.y.T
    return RingTrajectory(ring=ring, t=sol.t, alpha=y[:, :N], beta=y[:, N:], method=method)


def fit_growth_rate(t: Any, zeta_abs_mean: Any, lower: float, upper: float) -> float:
    """Least-squares slope of ``log <|zeta|>`` over the times where it lies in [lower, upper].

    Only the first contiguous stretch inside the window is used (the exponential
    phase before saturation). ``nan`` if it holds fewer than 3 points.
    """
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
