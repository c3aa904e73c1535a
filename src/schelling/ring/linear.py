"""Linear theory of Model B about its homogeneous state: eq. (6) and its generalisation.

About ``alpha_i = beta_i = s = (1-rho)/2`` (any rho, tau, kappa) eq. (5) linearises,
with ``f = Theta_kappa(tau - s)`` and ``f' = df/ds = -Theta_kappa'(tau - s)``, to

    d(zeta)/dt  = D_zeta  Delta zeta,   D_zeta  = rho (f + s f'),
    d(gamma)/dt = D_gamma Delta gamma,  D_gamma = f - s rho f',

where ``zeta = alpha - beta``, ``gamma = 1 - alpha - beta`` and ``Delta`` is the
neighbour-average Laplacian (docs/conventions.md, "Model B"). At ``rho = 1 - 2 tau``,
``f = 1/2`` and ``f' = -1/kappa``, which is the paper's eq. (6):
``D_gamma = (1 + rho(1-rho)/kappa)/2`` and ``D_zeta = (rho - rho(1-rho)/kappa)/2``.

On the ring the Fourier mode ``q = 2 pi k / N`` of ``Delta`` has eigenvalue
``cos q - 1``, so the mode grows at rate ``-D (1 - cos q)`` (the general growth
rate). ``D_gamma > 0`` always (vacancies diffuse); ``D_zeta < 0`` (anti-diffusion of
zeta, fastest at ``q = pi``) exactly when ``exp(4(tau - s)/kappa) < 4s/kappa - 1``,
i.e. for ``rho`` below :func:`stability_boundary`. Far below ``1 - 2 tau`` the
rate is exponentially small in ``(1 - 2 tau - rho)/kappa`` (almost no move is
accepted: frozen in practice).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr
from scipy.optimize import brentq
from scipy.special import expit

from ..errors import SchellingError
from ..validation import check_rho

if TYPE_CHECKING:
    from .definition import RingParams


def theta(x: Any, kappa: float) -> Any:
    """``Theta_kappa(x) = (1 + tanh(2x/kappa))/2 = 1/(1 + exp(-4x/kappa))`` (stable form)."""
    return expit(4.0 * np.asarray(x, dtype=float) / kappa)


def theta_prime(x: Any, kappa: float) -> Any:
    """``d Theta_kappa / dx = (4/kappa) Theta (1 - Theta)`` (stable for large |x|/kappa)."""
    z = 4.0 * np.asarray(x, dtype=float) / kappa
    return (4.0 / kappa) * expit(z) * expit(-z)


@dataclass(frozen=True)
class Linearisation:
    """Coefficients of the linearised eq. (5) about the homogeneous state (eq. 6 in general).

    ``D_zeta`` and ``D_gamma`` multiply the neighbour-average Laplacian; a negative
    ``D_zeta`` means anti-diffusion (pattern formation).
    """

    rho: float
    tau: float
    kappa: float
    s: float  #: (1 - rho)/2, the density of each type
    f: float  #: Theta_kappa(tau - s)
    f_prime: float  #: d f / d s = -Theta_kappa'(tau - s)
    D_zeta: float  #: rho (f + s f')
    D_gamma: float  #: f - s rho f'

    def rate_zeta(self, q: Any) -> Any:
        """Growth rate of the zeta mode with wavenumber q: ``-D_zeta (1 - cos q)``."""
        return -self.D_zeta * (1.0 - np.cos(q))

    def rate_gamma(self, q: Any) -> Any:
        """Growth rate of the vacancy mode with wavenumber q: ``-D_gamma (1 - cos q)``."""
        return -self.D_gamma * (1.0 - np.cos(q))

    @property
    def unstable(self) -> bool:
        return self.D_zeta < 0.0


def _coefficients(rho: Any, tau: Any, kappa: float) -> dict[str, Any]:
    rho = np.asarray(rho, dtype=float)
    s = (1.0 - rho) / 2.0
    x = tau - s
    z = 4.0 * x / kappa
    f = expit(z)
    f_prime = -(4.0 / kappa) * f * expit(-z)
    # f + s f' = f (1 - (4 s / kappa) expit(-z)), written so that it stays accurate
    # when f is exponentially small.
    D_zeta = rho * f * (1.0 - (4.0 * s / kappa) * expit(-z))
    D_gamma = f - s * rho * f_prime
    return {"s": s, "f": f, "f_prime": f_prime, "D_zeta": D_zeta, "D_gamma": D_gamma}


def linearisation(rho: float, tau: float, kappa: float) -> Linearisation:
    """The linearisation of eq. (5) about ``alpha = beta = (1-rho)/2`` (eq. 6, any rho)."""
    rho = check_rho(rho)
    from .definition import RingParams

    ring = RingParams(3, tau, kappa)  # validates tau and kappa
    c = _coefficients(rho, ring.tau, ring.kappa)
    return Linearisation(rho=rho, tau=ring.tau, kappa=ring.kappa,
                         **{k: float(v) for k, v in c.items()})


def wavenumbers(N: int) -> np.ndarray:
    """The ring's Fourier wavenumbers ``q_k = 2 pi k / N``, k = 0..N-1 (numpy FFT order)."""
    return 2.0 * np.pi * np.arange(N) / N


@dataclass(frozen=True)
class ModeRates:
    """The growth rate of every Fourier mode of zeta and of the vacancies on a ring.

    Mode ``k`` has wavenumber ``q = 2 pi k / N``; ``k = 0`` is the conserved total
    (rate 0). ``max_rate`` is the largest rate over the non-conserved modes of both
    fields; ``fastest_q`` its wavenumber (the one closest to ``pi`` when zeta is
    anti-diffusive).
    """

    N: int
    linearisation: Linearisation
    k: np.ndarray
    q: np.ndarray
    rate_zeta: np.ndarray
    rate_gamma: np.ndarray

    @property
    def max_rate(self) -> float:
        return float(max(self.rate_zeta[1:].max(), self.rate_gamma[1:].max()))

    @property
    def fastest_k(self) -> int:
        rates = np.maximum(self.rate_zeta, self.rate_gamma)
        return int(np.argmax(np.where(self.k == 0, -np.inf, rates)))

    @property
    def fastest_q(self) -> float:
        return float(self.q[self.fastest_k])

    @property
    def fastest_field(self) -> str:
        k = self.fastest_k
        return "zeta" if self.rate_zeta[k] >= self.rate_gamma[k] else "gamma"

    @property
    def unstable(self) -> bool:
        return self.max_rate > 0.0

    def to_xarray(self) -> xr.Dataset:
        lin = self.linearisation
        return xr.Dataset(
            {"rate_zeta": ("k", self.rate_zeta), "rate_gamma": ("k", self.rate_gamma)},
            coords={"k": self.k, "q": ("k", self.q)},
            attrs={"N": self.N, "rho": lin.rho, "tau": lin.tau, "kappa": lin.kappa,
                   "D_zeta": lin.D_zeta, "D_gamma": lin.D_gamma},
        )


def growth_rates(ring: RingParams, rho: float) -> ModeRates:
    """The rate of each of the ring's N Fourier modes of zeta and of gamma.

    The general formula of docs/conventions.md, "Model B".
    """
    lin = linearisation(rho, ring.tau, ring.kappa)
    q = wavenumbers(ring.N)
    return ModeRates(N=ring.N, linearisation=lin, k=np.arange(ring.N), q=q,
                     rate_zeta=lin.rate_zeta(q), rate_gamma=lin.rate_gamma(q))


def laplacian_matrix(N: int) -> np.ndarray:
    """The neighbour-average Laplacian on a ring: ``(u_{i+1} + u_{i-1})/2 - u_i``."""
    L = -np.eye(N)
    i = np.arange(N)
    L[i, (i + 1) % N] += 0.5
    L[i, (i - 1) % N] += 0.5
    return L


def linear_jacobian(ring: RingParams, rho: float) -> np.ndarray:
    """The Jacobian of eq. (5) at the homogeneous state, in variables ``(alpha, beta)``.

    ``[[ (rho f + s f) L, (s f - s rho f') L ], [ same, swapped ]]`` with ``L`` the
    neighbour-average Laplacian; ``A - B`` acts on zeta, ``A + B`` on ``alpha + beta``.
    """
    lin = linearisation(rho, ring.tau, ring.kappa)
    L = laplacian_matrix(ring.N)
    s, f, fp = lin.s, lin.f, lin.f_prime
    A = (lin.rho * f + s * f) * L
    B = (s * f - s * lin.rho * fp) * L
    return np.block([[A, B], [B, A]])


@dataclass(frozen=True)
class LinearPrediction:
    """zeta(t) of the linearised eq. (5) from an initial state, and <|zeta|>(t)."""

    t: np.ndarray
    zeta: np.ndarray  #: shape (len(t), N)
    rho: float  #: the initial state's mean vacancy density (the linearisation point)

    @property
    def zeta_abs_mean(self) -> np.ndarray:
        """``<|zeta|>(t) = (1/N) sum_i |alpha_i - beta_i|``."""
        return np.abs(self.zeta).mean(axis=1)


def linear_prediction(ring: RingParams, alpha0: Any, beta0: Any, t: Any) -> LinearPrediction:
    """Evolve the initial zeta under the linearised dynamics (eq. 6 generalised).

    The initial ``zeta = alpha0 - beta0`` is projected on the ring's Fourier modes;
    mode ``q`` is multiplied by ``exp(-D_zeta (1 - cos q) t)``. The linearisation
    point is the homogeneous state at the initial mean vacancy density.
    """
    alpha0 = np.asarray(alpha0, dtype=float)
    beta0 = np.asarray(beta0, dtype=float)
    if alpha0.shape != (ring.N,) or beta0.shape != (ring.N,):
        raise SchellingError(
            f"initial densities must each have N = {ring.N} entries; "
            f"got shapes {alpha0.shape} and {beta0.shape}"
        )
    rho = 1.0 - float(np.mean(alpha0 + beta0))
    rates = growth_rates(ring, rho).rate_zeta
    t = np.atleast_1d(np.asarray(t, dtype=float))
    modes = np.fft.fft(alpha0 - beta0)
    zeta = np.fft.ifft(modes[None, :] * np.exp(np.outer(t, rates)), axis=1).real
    return LinearPrediction(t=t, zeta=zeta, rho=rho)


def stability_boundary(tau: float, kappa: float) -> float:
    """The vacancy density above which the homogeneous state is stable.

    The zeta modes grow iff ``exp(4(tau - s)/kappa) < 4s/kappa - 1`` with
    ``s = (1-rho)/2``; the left side rises and the right side falls with rho, so
    there is one crossing ``rho*``, close to ``1 - 2 tau + (kappa/2) ln(2(1-rho*)/kappa - 1)``.
    Returns ``nan`` when no ``rho`` in (0, 1) is unstable.
    """
    from .definition import RingParams

    ring = RingParams(3, tau, kappa)
    tau, kappa = ring.tau, ring.kappa

    def g(rho: float) -> float:
        s = (1.0 - rho) / 2.0
        return 4.0 * (tau - s) / kappa - np.log(4.0 * s / kappa - 1.0)

    hi = 1.0 - kappa / 2.0  # above this 4 s / kappa <= 1: never unstable
    if hi <= 0.0:
        return float("nan")
    lo = 1e-300
    hi_eval = hi * (1.0 - 1e-15)
    if g(lo) >= 0.0:
        return float("nan")
    return float(brentq(g, lo, hi_eval, xtol=1e-15, rtol=1e-14))


def stability_diagram(kappa: float, rho: Any = None, tau: Any = None,
                      N: int | None = None) -> xr.Dataset:
    """The homogeneous state's largest growth rate over a grid of (rho, tau) at given kappa.

    ``N=None`` takes the ring's best case ``1 - cos q = 2`` (q = pi, any even N);
    otherwise the modes of a ring of ``N`` patches. Variables: ``max_rate`` (the
    largest rate of a non-conserved mode of zeta or gamma), ``D_zeta``,
    ``D_gamma``, ``unstable``, and ``rho_boundary`` (per tau, from
    :func:`stability_boundary`) beside the paper's line ``rho = 1 - 2 tau``.
    """
    from .definition import RingParams

    RingParams(3, 0.5, kappa)  # validates kappa
    rho = np.linspace(0.005, 0.995, 199) if rho is None else np.asarray(rho, dtype=float)
    tau = np.linspace(0.005, 0.995, 199) if tau is None else np.asarray(tau, dtype=float)
    if rho.ndim != 1 or np.any((rho <= 0) | (rho >= 1)):
        raise SchellingError("rho values must lie strictly between 0 and 1")
    if tau.ndim != 1 or np.any((tau <= 0) | (tau >= 1)):
        raise SchellingError("tau values must lie strictly between 0 and 1")
    if N is None:
        one_minus_cos = np.array([2.0])
    else:
        if N < 3:
            raise SchellingError(f"N must be at least 3; got N={N}")
        one_minus_cos = 1.0 - np.cos(wavenumbers(N)[1:])
    c = _coefficients(rho[:, None], tau[None, :], kappa)
    Dz, Dg = c["D_zeta"], c["D_gamma"]
    # the largest of -D (1 - cos q) over the non-conserved modes
    rz = np.where(Dz < 0, -Dz * one_minus_cos.max(), -Dz * one_minus_cos.min())
    rg = np.where(Dg < 0, -Dg * one_minus_cos.max(), -Dg * one_minus_cos.min())
    max_rate = np.maximum(rz, rg)
    boundary = np.array([stability_boundary(t, kappa) for t in tau])
    return xr.Dataset(
        {
            "max_rate": (("rho", "tau"), max_rate),
            "D_zeta": (("rho", "tau"), Dz),
            "D_gamma": (("rho", "tau"), Dg),
            "unstable": (("rho", "tau"), max_rate > 0),
            "rho_boundary": ("tau", boundary),
            "rho_paper": ("tau", 1.0 - 2.0 * tau),
        },
        coords={"rho": rho, "tau": tau},
        attrs={"kappa": float(kappa), "N": "even/infinite (q = pi)" if N is None else int(N),
               "description": "largest growth rate of a Fourier mode about the homogeneous "
                              "state of Model B (linearised eq. 5)"},
    )
