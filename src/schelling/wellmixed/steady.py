"""Steady states of Model A's mean field (eq. 2) and their linear stability.

Two kinds of end state (docs/conventions.md, "Jammed state"):

- *segregated*: an isolated equilibrium where agents still move; found by Newton's
  method on the subspace that keeps sum F, sum aF and sum bF fixed, and stable when
  all eigenvalues of the Jacobian on that subspace have negative real part;
- *jammed*: a point of the manifold of absorbing states (W_A = W_B = 0). It is not
  isolated (the Jacobian on the conserved subspace has many zero eigenvalues), so
  Newton's method cannot follow it; its stability is the sign of its slowest
  non-zero eigenvalue, :func:`~schelling.wellmixed.meanfield.jammed_growth_rate`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SchellingError
from ..validation import check_rho
from .definition import WellMixedParams
from .meanfield import (
    Trajectory,
    conserved_eigenvalues,
    evolution_rate,
    integrate,
    jacobian,
    jammed_growth_rate,
    operators,
)


@dataclass(frozen=True)
class SteadyState:
    """An end state F with its interface density and its stability.

    ``eigenvalues``: the Jacobian's eigenvalues on the conserved subspace (largest
    real part first). ``slowest_rate``: for a jammed state the slowest non-zero
    eigenvalue (Perron-Frobenius rate of re-mobilisation), for a segregated one the
    eigenvalue with the largest real part. ``stable``: that rate is negative.
    """

    model: WellMixedParams
    rho: float
    kind: str
    F: np.ndarray
    x: float
    eigenvalues: np.ndarray
    slowest_rate: float
    residual: float

    @property
    def stable(self) -> bool:
        return bool(self.slowest_rate < 0)


def _steady(model: WellMixedParams, rho: float, kind: str, F: np.ndarray) -> SteadyState:
    op = operators(model)
    eig = conserved_eigenvalues(model, F)
    if kind == "jammed":
        slowest = jammed_growth_rate(model, F)
    else:
        slowest = float(eig[0].real)
    return SteadyState(model=model, rho=rho, kind=kind, F=F, x=float(op.wx @ F),
                       eigenvalues=eig, slowest_rate=slowest,
                       residual=float(np.max(np.abs(evolution_rate(model, F)))))


def end_state(trajectory: Trajectory) -> SteadyState:
    """The end state of a settled run, with its eigenvalues on the conserved subspace."""
    if trajectory.outcome == "undecided":
        raise SchellingError("the run did not settle: integrate to equilibrium first "
                             "(t_max=None) or for longer")
    return _steady(trajectory.model, trajectory.rho, trajectory.outcome, trajectory.F_end)


def newton_equilibrium(model: WellMixedParams, F_guess: np.ndarray, *, tol: float = 1e-14,
                       max_iter: int = 50) -> np.ndarray:
    """Solve dF/dt = 0 by Newton's method on the conserved subspace.

    Unknowns ``F = F_guess + Q c`` with Q an orthonormal basis of the subspace keeping
    sum F, sum aF and sum bF fixed; equations ``Q^T dF/dt = 0`` (dF/dt lies in that
    subspace, so this is dF/dt = 0); Jacobian ``Q^T J Q``.
    """
    Q = operators(model).conserved_basis
    F = np.asarray(F_guess, dtype=float).copy()
    for _ in range(max_iter):
        r = evolution_rate(model, F)
        if np.max(np.abs(r)) < tol:
            return F
        step = np.linalg.solve(Q.T @ jacobian(model, F) @ Q, -(Q.T @ r))
        F = F + Q @ step
    if np.max(np.abs(evolution_rate(model, F))) < 1e3 * tol:
        return F
    raise SchellingError("Newton's method did not converge to an equilibrium from this guess")


def segregated_equilibrium(model: WellMixedParams, rho: float, *, t_relax: float = 200.0
                           ) -> SteadyState:
    """The segregated equilibrium: integrate from a segregated start, then Newton.

    It exists on both sides of rho_c (below rho_c it coexists with the jammed
    well-mixed branch).
    """
    rho = check_rho(rho)
    guess = integrate(model, rho, t_max=t_relax, initial="segregated", record=False).F_end
    F = newton_equilibrium(model, guess)
    if np.any(F < -1e-12):
        raise SchellingError(f"Newton's method left the simplex at rho={rho} (min F = "
                             f"{F.min():.3g}); no segregated equilibrium found")
    return _steady(model, rho, "segregated", np.clip(F, 0.0, None))
