"""The stiff integrator of eq. (2): SUNDIALS' CVODE (variable-order BDF, orders 1-5) with the
analytic Jacobian. Private: :mod:`.meanfield` runs it as ``method="stiff"``.

CVODE (A. C. Hindmarsh et al., "SUNDIALS: Suite of nonlinear and differential/algebraic
equation solvers", ACM TOMS 31, 363 (2005); the BDF formulas: Hairer & Wanner, *Solving
Ordinary Differential Equations II*, section III.1) through scikit-sundae, which bundles
SUNDIALS. The right-hand side is the compiled kernel of eq. (2)
(:func:`._meanfield_kernels.rhs`), the Jacobian the exact one
(:func:`._stiff_kernels.jacobian_dense`: band part plus rank 4), factorised by CVODE's dense
LU. A multistep BDF method has no order reduction on the slow manifold of the bottleneck
near rho_c, where the Rosenbrock method RODAS4 (``method="rodas4"``) keeps steps of a few
time units at rtol 1e-10: CVODE takes steps of hundreds there
(``benchmarks/bench_stiff_candidates.py``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..errors import SchellingError
from . import _stiff_kernels as sk
from ._meanfield_kernels import rhs


class CvodeRun:
    """One CVODE integration of eq. (2) on the kernel arguments ``args`` of
    :func:`._meanfield_kernels.rhs`, advanced a few internal steps at a time."""

    def __init__(self, args: tuple, y0: np.ndarray, t0: float, rtol: float, atol: float
                 ) -> None:
        from sksundae.cvode import CVODE

        self.nfev = 0
        self.njev = 0

        def f(t: float, y: np.ndarray, yp: np.ndarray) -> None:
            self.nfev += 1
            rhs(y, *args, yp)

        def jac(t: float, y: np.ndarray, yp: np.ndarray, J: np.ndarray) -> None:
            self.njev += 1
            sk.jacobian_dense(y, *args, J)

        self._solver = CVODE(f, method="BDF", rtol=rtol, atol=atol, linsolver="dense",
                             jacfn=jac, max_num_steps=10**9)
        self._solver.init_step(t0, np.array(y0, dtype=float))
        self.t = t0

    def advance(self, y: np.ndarray, target: float, max_steps: int,
                failed: Callable[[float, str], SchellingError]) -> tuple[float, int]:
        """At most ``max_steps`` internal steps towards ``target`` (never past it); y is
        overwritten with the state reached. Returns (t, steps taken)."""
        steps = 0
        res = None
        while steps < max_steps and self.t < target:
            res = self._solver.step(target, method="onestep", tstop=target)
            steps += 1
            if not res.success:
                raise failed(float(np.atleast_1d(res.t)[-1]), str(res.message))
            self.t = float(np.atleast_1d(res.t)[-1])
        if res is not None:
            y[:] = np.asarray(res.y).reshape(-1, y.shape[0])[-1]
        return self.t, steps
