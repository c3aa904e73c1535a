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
from . import params as _params
from .params import MAX_KAPPA  # noqa: F401 (declared once, with the other parameters)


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
        declared = _params.PARAMS  # types and ranges as declared, with their messages
        N = declared["N"].check(self.N, strict=True)
        check_memory(64.0 * N, f"a ring of N={N} patches", "choose a smaller N")
        tau = declared["tau"].check(self.tau)
        kappa = declared["kappa"].check(self.kappa)
        object.__setattr__(self, "N", N)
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
