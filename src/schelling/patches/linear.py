"""Linear stability of Model B on a graph about its base state (docs/patches.md, eq. (P3)).

At the symmetric base state ``alpha = beta = u`` (eq. (P2)) the Jacobian of eq. (P1) splits
into ``zeta = alpha - beta`` and ``sigma = alpha + beta = 1 - gamma``:

    J_zeta  = diag(Q u * e) + diag(G) Q - diag(P G) - diag(u) P diag(e),  e = gamma Theta',
    J_sigma = diag(Q u * m) + diag(G) Q - diag(P G) - diag(u) P diag(m),  m = -2 Theta - e,

with ``G = gamma Theta(tau - u)``, ``Theta' = Theta_kappa'(tau - u)``, ``P = D^-1 A``,
``Q = C^-1 P^T C``. ``sum_i c_i zeta_i`` and ``sum_i c_i sigma_i`` are conserved: ``c`` is a
left null vector of both, and that one zero mode is set aside (shifted far left by a rank-one
update, which leaves every other eigenvalue unchanged). On a regular graph with equal
capacities ``u = (1-rho)/2`` and ``J_zeta = -D_zeta (I - P)``, ``J_sigma = -D_gamma (I - P)``:
the ring's coefficients times the spectrum of the random-walk Laplacian ``I - P``
(:func:`laplacian_rates`). ``I - P`` has eigenvalue 2 (the alternating pattern) iff the graph
is bipartite.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import xarray as xr
from scipy import sparse
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from scipy.sparse.linalg import LinearOperator, eigs
from scipy.special import expit

from ..errors import SchellingError
from ..results import provenance as make_provenance
from ..validation import check_rho
from .meanfield import BaseState, Operators, base_state, theta, theta_prime

#: Up to this many patches every mode is computed densely; above, the rightmost few (ARPACK).
DENSE_MAX = 1200


def field_jacobians(ops: Operators, tau: float, kappa: float, u: np.ndarray
                    ) -> tuple[sparse.csr_matrix, sparse.csr_matrix]:
    """``(J_zeta, J_sigma)`` of eq. (P3) at the symmetric state ``alpha = beta = u``."""
    gamma = 1.0 - 2.0 * u
    th, thp = theta(tau - u, kappa), theta_prime(tau - u, kappa)
    G = gamma * th
    e = gamma * thp
    m = -2.0 * th - e
    D = sparse.diags
    Qu, PG = ops.Q @ u, ops.P @ G
    common = D(G) @ ops.Q - D(PG)
    Jz = common + D(Qu * e) - D(u) @ ops.P @ D(e)
    Js = common + D(Qu * m) - D(u) @ ops.P @ D(m)
    return sparse.csr_matrix(Jz), sparse.csr_matrix(Js)


def coefficients(rho: Any, tau: Any, kappa: float) -> tuple[Any, Any]:
    """``(D_zeta, D_gamma)`` about the homogeneous state: ``rho (f + s f')`` and
    ``f - s rho f'``, ``s = (1-rho)/2``, ``f = Theta_kappa(tau - s)`` (the ring's eq. (6))."""
    rho = np.asarray(rho, dtype=float)
    s = (1.0 - rho) / 2.0
    z = 4.0 * (tau - s) / kappa
    f = expit(z)
    f_prime = -(4.0 / kappa) * f * expit(-z)
    return rho * f * (1.0 - (4.0 * s / kappa) * expit(-z)), f - s * rho * f_prime


def _shift(J: sparse.csr_matrix) -> float:
    return -(2.0 * float(abs(J).sum(axis=1).max()) + 1.0)


def _spectrum(J: sparse.csr_matrix, c: np.ndarray, k: int | None
              ) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (decreasing real part) and right eigenvectors of ``J`` without its
    conserved zero mode: ``J + shift w c^T`` (``c.w = 1``) moves that one eigenvalue to
    ``shift`` and leaves the others (Brauer); the shifted one is then dropped."""
    n = J.shape[0]
    w = c / (c @ c)
    shift = _shift(J)
    if k is None or n <= DENSE_MAX:
        vals, vecs = np.linalg.eig(J.toarray() + shift * np.outer(w, c))
    else:
        op = LinearOperator((n, n), matvec=lambda x: J @ x + shift * w * (c @ x),
                            dtype=float)
        vals, vecs = eigs(op, k=min(k, n - 2), which="LR", tol=1e-10, maxiter=20 * n)
    keep = np.abs(vals - shift) > 1e-9 * abs(shift)
    if keep.all() and (k is None or n <= DENSE_MAX):  # pragma: no cover - defensive
        keep[np.argmin(np.abs(vals - shift))] = False
    vals, vecs = vals[keep], vecs[:, keep]
    order = np.argsort(-vals.real, kind="stable")
    return vals[order], vecs[:, order]


@dataclass(frozen=True)
class ModeRates:
    """Every mode's growth rate about the base state, for ``zeta`` and for the vacancies.

    ``rate_zeta``/``rate_gamma``: real parts, decreasing, the conserved mode left out;
    ``modes_zeta``/``modes_gamma``: the matching shapes (columns, per patch, largest entry
    +1). ``fastest_*``: the largest rate over both fields, its field and its shape.
    """

    base: BaseState
    tau: float
    kappa: float
    rate_zeta: np.ndarray
    rate_gamma: np.ndarray
    modes_zeta: np.ndarray
    modes_gamma: np.ndarray
    imag_max: float
    method: str
    provenance: dict[str, Any] = field(default_factory=dict)

    @property
    def rho(self) -> float:
        return self.base.rho

    @property
    def fastest_field(self) -> str:
        return "zeta" if self.rate_zeta[0] >= self.rate_gamma[0] else "gamma"

    @property
    def fastest_rate(self) -> float:
        return float(max(self.rate_zeta[0], self.rate_gamma[0]))

    @property
    def fastest_mode(self) -> np.ndarray:
        return (self.modes_zeta if self.fastest_field == "zeta" else self.modes_gamma)[:, 0]

    @property
    def stable(self) -> bool:
        return self.fastest_rate <= 0.0

    def to_xarray(self) -> xr.Dataset:
        nz, ng = len(self.rate_zeta), len(self.rate_gamma)
        return xr.Dataset(
            {"rate_zeta": ("mode_zeta", self.rate_zeta),
             "rate_gamma": ("mode_gamma", self.rate_gamma),
             "shape_zeta": (("patch", "mode_zeta"), self.modes_zeta),
             "shape_gamma": (("patch", "mode_gamma"), self.modes_gamma),
             "base_state": ("patch", self.base.u)},
            coords={"mode_zeta": np.arange(nz), "mode_gamma": np.arange(ng)},
            attrs=make_provenance(model="patches", engine=f"linear-P3-{self.method}",
                             parameters={**self.provenance, "rho": self.rho, "tau": self.tau,
                                         "kappa": self.kappa},
                             fastest_rate=self.fastest_rate,
                             fastest_field=self.fastest_field),
        )


def _normalise(vecs: np.ndarray) -> np.ndarray:
    v = vecs.real.copy()
    big = np.argmax(np.abs(v), axis=0)
    scale = v[big, np.arange(v.shape[1])]
    scale[scale == 0] = 1.0
    return v / scale


def mode_rates(ops: Operators, tau: float, kappa: float, rho: float,
               n_modes: int | None = None, provenance: dict[str, Any] | None = None
               ) -> ModeRates:
    """The rates and shapes of the modes of eq. (P3) about the base state at ``rho``.

    Every mode for graphs up to :data:`DENSE_MAX` patches (dense eigen-decomposition);
    beyond, the ``n_modes`` (default 6) rightmost of each field (ARPACK on the sparse
    Jacobian with its conserved mode shifted away).
    """
    base = base_state(ops, tau, kappa, rho)
    Jz, Js = field_jacobians(ops, tau, kappa, base.u)
    n = ops.c.shape[0]
    k = None if n <= DENSE_MAX else (n_modes or 6)
    vz, Vz = _spectrum(Jz, ops.c, k)
    vs, Vs = _spectrum(Js, ops.c, k)
    # sigma = 1 - gamma: the vacancy modes are the sigma modes (shapes up to sign)
    return ModeRates(base=base, tau=tau, kappa=kappa, rate_zeta=vz.real, rate_gamma=vs.real,
                     modes_zeta=_normalise(Vz), modes_gamma=_normalise(Vs),
                     imag_max=float(max(np.abs(vz.imag).max(), np.abs(vs.imag).max())),
                     method="dense" if k is None else f"arpack-{k}",
                     provenance=dict(provenance or {}))


def walk_spectrum(ops: Operators, k: int = 6) -> np.ndarray:
    """Eigenvalues of the random-walk Laplacian ``I - P`` of a regular graph, increasing
    (``P = A/d`` is then symmetric): all of them up to :data:`DENSE_MAX` patches, else the
    ``k + 1`` smallest and the ``k`` largest (Lanczos, ``scipy.sparse.linalg.eigsh``)."""
    from scipy.sparse.linalg import eigsh

    if np.ptp(ops.degree) != 0:
        raise SchellingError("the Laplacian route needs a regular graph (equal degrees)")
    n = ops.c.shape[0]
    P = 0.5 * (ops.P + ops.P.T)
    if n <= DENSE_MAX:
        return np.sort(1.0 - np.linalg.eigvalsh(P.toarray()))
    top = eigsh(P, k=k + 1, which="LA", return_eigenvectors=False, tol=1e-12)
    bottom = eigsh(P, k=k, which="SA", return_eigenvectors=False, tol=1e-12)
    return np.sort(1.0 - np.concatenate([top, bottom]))


def laplacian_rates(ops: Operators, tau: float, kappa: float, rho: float
                    ) -> tuple[np.ndarray, np.ndarray]:
    """On a regular graph with equal capacities: the rates ``-D_zeta lambda`` and
    ``-D_gamma lambda`` over the non-zero eigenvalues ``lambda`` of ``I - P``, decreasing
    (on a large graph, over the extreme eigenvalues :func:`walk_spectrum` finds)."""
    if np.ptp(ops.c) != 0:
        raise SchellingError("the Laplacian route needs equal capacities")
    lam = walk_spectrum(ops)[1:]  # the zero eigenvalue is the conserved total
    Dz, Dg = coefficients(check_rho(rho), tau, kappa)
    return np.sort(-Dz * lam)[::-1], np.sort(-Dg * lam)[::-1]


def stability_boundary(ops: Operators, tau: float, kappa: float,
                       grid: Any = None) -> float:
    """The vacancy density where the fastest rate about the base state crosses zero (from
    unstable below to stable above), at this ``tau``; ``nan`` if it does not cross."""
    rho = np.linspace(0.01, 0.99, 50) if grid is None else np.asarray(grid, dtype=float)

    def rate(r: float) -> float:
        return mode_rates(ops, tau, kappa, r, n_modes=2).fastest_rate

    if np.ptp(ops.degree) == 0 and np.ptp(ops.c) == 0:
        # regular, equal capacities: the fastest rate has the sign of -D_zeta (D_gamma > 0)
        def rate(r: float) -> float:
            return -float(coefficients(r, tau, kappa)[0])

    values = np.array([rate(r) for r in rho])
    cross = np.flatnonzero((values[:-1] > 0) & (values[1:] <= 0))
    if not cross.size:
        return float("nan")
    i = int(cross[-1])
    return float(brentq(rate, rho[i], rho[i + 1], xtol=1e-10))


def stability_diagram(ops: Operators, kappa: float, rho: Any, tau: Any) -> xr.Dataset:
    """The fastest rate about the base state over a grid of (rho, tau), with ``stable``."""
    rho = np.asarray(rho, dtype=float)
    tau = np.asarray(tau, dtype=float)
    if np.any((tau <= 0) | (tau >= 1)):
        raise SchellingError("tau values must lie strictly between 0 and 1")
    rate = np.array([[mode_rates(ops, float(t), kappa, float(r), n_modes=2).fastest_rate
                      for t in tau] for r in rho])
    return xr.Dataset({"fastest_rate": (("rho", "tau"), rate), "stable": (("rho", "tau"),
                                                                            rate <= 0)},
                      coords={"rho": rho, "tau": tau}, attrs={"kappa": float(kappa)})


@dataclass(frozen=True)
class LinearPrediction:
    """``zeta(t)`` of eq. (P1) linearised in ``zeta`` about the symmetric solution from the
    same start, and ``<|zeta|>(t)``."""

    t: np.ndarray
    zeta: np.ndarray  #: (len(t), n)

    @property
    def zeta_abs_mean(self) -> np.ndarray:
        return np.abs(self.zeta).mean(axis=1)


def linear_prediction(ops: Operators, tau: float, kappa: float, alpha0: Any, beta0: Any,
                      t: Any) -> LinearPrediction:
    """The linear theory from a given start: ``u = (alpha0 + beta0)/2`` follows eq. (P1) on
    the symmetric subspace (it relaxes to the base state; it stays put if it starts there)
    and ``d zeta/dt = J_zeta(u(t)) zeta`` from ``zeta0 = alpha0 - beta0`` (eq. (P3))."""
    alpha0 = np.asarray(alpha0, dtype=float)
    beta0 = np.asarray(beta0, dtype=float)
    n = ops.c.shape[0]
    if alpha0.shape != (n,) or beta0.shape != (n,):
        raise SchellingError(f"initial densities must each have one entry per patch ({n})")
    t = np.atleast_1d(np.asarray(t, dtype=float))

    def f(_t: float, y: np.ndarray) -> np.ndarray:
        u, z = y[:n], y[n:]
        gamma = 1.0 - 2.0 * u
        G = gamma * theta(tau - u, kappa)
        e = gamma * theta_prime(tau - u, kappa)
        Qu, PG = ops.Q @ u, ops.P @ G
        du = G * Qu - u * PG
        dz = G * (ops.Q @ z) - PG * z + Qu * e * z - u * (ops.P @ (e * z))  # J_zeta(u) z
        return np.concatenate([du, dz])

    y0 = np.concatenate([(alpha0 + beta0) / 2.0, alpha0 - beta0])
    sol = solve_ivp(f, (0.0, float(t[-1])), y0, method="DOP853", t_eval=t, rtol=1e-9,
                    atol=1e-14)
    if not sol.success:  # pragma: no cover
        raise SchellingError(f"the linear prediction failed: {sol.message}")
    return LinearPrediction(t=sol.t, zeta=sol.y.T[:, n:])
