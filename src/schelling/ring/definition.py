"""Model B's parameters as a plain object: ``N`` patches on a ring, the threshold ``tau = T/K``
and the smoothing ``kappa`` of Theta_kappa (Rogers & McKane 2012, section III), validated.

The engines (:mod:`.meanfield`, :mod:`.linear`, :mod:`.stochastic`) take a :class:`RingParams`;
the facade :class:`schelling.ring.Ring` is one, with the methods that call them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import SchellingError
from ..validation import check_at_most, check_memory

#: Widest smoothing of the threshold: Theta_kappa(1) = 0.51 at kappa = 100.
MAX_KAPPA = 100.0


def _as_float(name: str, value: Any) -> float:
    if isinstance(value, bool):
        raise SchellingError(f"{name} must be a number; got {name}={value!r}")
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise SchellingError(f"{name} must be a number; got {name}={value!r}") from None
    if not math.isfinite(out):
        raise SchellingError(f"{name} must be a finite number; got {name}={value!r}")
    return out


@dataclass(frozen=True)
class RingParams:
    """Model B's parameters: ``N`` patches on a ring, threshold ``tau = T/K``, smoothing
    ``kappa``. Validated when made: ``N >= 3`` (with two patches both neighbours would be the
    same patch), ``0 < tau < 1``, ``kappa > 0``. The facade :class:`schelling.ring.Ring` adds
    the methods that run the engines.
    """

    N: int
    tau: float
    kappa: float

    def __post_init__(self) -> None:
        if isinstance(self.N, bool) or not isinstance(self.N, int | np.integer):
            raise SchellingError(f"N (the number of patches) must be an integer; got N={self.N!r}")
        if self.N < 3:
            raise SchellingError(
                f"N (the number of patches on the ring) must be at least 3, so that a patch "
                f"has two distinct neighbours; got N={self.N}"
            )
        check_memory(64.0 * self.N, f"a ring of N={self.N} patches", "choose a smaller N")
        tau = _as_float("tau", self.tau)
        if not 0.0 < tau < 1.0:
            raise SchellingError(
                f"tau = T/K (the tolerated fraction of the other type) must lie strictly "
                f"between 0 and 1; got tau={self.tau}"
            )
        kappa = _as_float("kappa", self.kappa)
        if not kappa > 0.0:
            raise SchellingError(
                f"kappa (the width of the smoothed threshold) must be positive; "
                f"got kappa={self.kappa}"
            )
        check_at_most("kappa", kappa, MAX_KAPPA, "beyond it Theta_kappa is flat to 2% over "
                                                 "the whole range of its argument")
        object.__setattr__(self, "N", int(self.N))
        object.__setattr__(self, "tau", tau)
        object.__setattr__(self, "kappa", kappa)

    @property
    def parameters(self) -> dict[str, Any]:
        return {"N": self.N, "tau": self.tau, "kappa": self.kappa}

    # ---- the smoothed threshold -------------------------------------------------
    def theta(self, x: Any) -> Any:
        """``Theta_kappa(x) = (1 + tanh(2x/kappa))/2`` (paper, section III)."""
        return 0.5 * (1.0 + np.tanh(2.0 * np.asarray(x, dtype=float) / self.kappa))

    def check_K(self, K: Any) -> int:
        """Validate a patch size ``K`` for this ring: ``T = tau*K`` must hold >= 1 agent."""
        if isinstance(K, bool):
            raise SchellingError(f"K (residences per patch) must be an integer; got K={K!r}")
        if isinstance(K, float) and K.is_integer():
            K = int(K)
        if not isinstance(K, int | np.integer):
            raise SchellingError(f"K (residences per patch) must be an integer; got K={K!r}")
        K = int(K)
        if K < 2:
            raise SchellingError(f"K (residences per patch) must be at least 2; got K={K}")
        check_at_most("N*K", float(self.N) * K, 2.0**53, "step numbers are counted exactly "
                                                         "in 64-bit floats and integers")
        if self.tau * K < 1.0 or (1.0 - self.tau) * K < 1.0:
            need = math.ceil(1.0 / min(self.tau, 1.0 - self.tau))
            raise SchellingError(
                f"K={K} is too small for tau={self.tau}: the threshold T = tau*K = "
                f"{self.tau * K:g} must lie between 1 and K-1; use K >= {need}"
            )
        return K
