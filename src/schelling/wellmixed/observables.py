"""Observables of Model A computed from the patch-state fractions F[a, b, v]."""

from __future__ import annotations

from typing import Literal

import numpy as np

from ..errors import SchellingError
from .definition import WellMixedParams

InterfaceKind = Literal["patch", "pairs"]


def patch_interface_weights(model: WellMixedParams) -> np.ndarray:
    """Per state, 2ab / ((a+b)(a+b-1)); 0 for a patch with fewer than two agents."""
    a = model.states.a.astype(float)
    b = model.states.b.astype(float)
    n = a + b
    out = np.zeros_like(a)
    ok = n >= 2
    out[ok] = 2.0 * a[ok] * b[ok] / (n[ok] * (n[ok] - 1.0))
    return out


def interface_density(
    model: WellMixedParams, F: np.ndarray, kind: InterfaceKind = "patch"
) -> np.ndarray | float:
    """The interface density x of a state F (last axis: the states).

    ``kind="patch"`` (the paper's figures, and the default) averages over patches:
    ``x = sum F[a,b,v] 2ab / ((a+b)(a+b-1))`` (paper, the formula after eq. 2),
    a patch with fewer than two agents contributing 0. ``kind="pairs"`` weights by
    pairs: ``x = sum F ab / sum F (a+b)(a+b-1)/2``.

    >>> from schelling import WellMixed
    >>> model = WellMixed(K=9, T=3)
    >>> F = model.well_mixed_state(rho=0.05)           # a random city: x = 1/2
    >>> [round(float(interface_density(model, F, kind)), 6) for kind in ("patch", "pairs")]
    [0.5, 0.5]
    """
    F = np.asarray(F, dtype=float)
    if F.shape[-1] != model.n_states:
        raise SchellingError(
            f"F must have {model.n_states} states on its last axis for K={model.K}; "
            f"got shape {F.shape}"
        )
    if kind == "patch":
        return F @ patch_interface_weights(model)
    if kind == "pairs":
        a = model.states.a.astype(float)
        b = model.states.b.astype(float)
        n = a + b
        pairs = F @ (n * (n - 1.0) / 2.0)
        unlike = F @ (a * b)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(pairs > 0, unlike / np.where(pairs > 0, pairs, 1.0), 0.0)
    raise SchellingError(f"interface density kind must be 'patch' or 'pairs'; got {kind!r}")


def acceptable_vacancies(model: WellMixedParams, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """W_A = sum F (v/K) Theta(T-b) and W_B = sum F (v/K) Theta(T-a) (eq. 2's sums).

    The probability that a uniformly drawn residence is a vacancy an A (resp. B)
    agent would accept.
    """
    F = np.asarray(F, dtype=float)
    v = model.states.v / model.K
    return F @ (v * model.accepts_A), F @ (v * model.accepts_B)
