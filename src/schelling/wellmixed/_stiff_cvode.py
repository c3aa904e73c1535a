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
    :func:`._meanfield_kernels.rhs`, advanced a span of time at a time."""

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

    def steps(self) -> int:
        """The work done so far, in evaluations of eq. (2): scikit-sundae does not report
        CVODE's internal steps (about one evaluation each, plus the Newton iterations)."""
        return self.nfev

    def advance(self, y: np.ndarray, target: float, span: float,
                failed: Callable[[float, str], SchellingError]) -> float:
        """Integrate towards ``target`` for at most ``span`` of time (CVODE's internal steps,
        without Python in between; never past ``target``); y is overwritten with the state
        reached (CVODE's interpolant where it stepped past). Returns the time reached."""
        stop = min(target, self.t + span)
        res = self._solver.step(stop, method="normal", tstop=target)
        if not res.success:
            raise failed(float(np.atleast_1d(res.t)[-1]), str(res.message))
        self.t = stop if stop == target else float(np.atleast_1d(res.t)[-1])
        y[:] = np.asarray(res.y).reshape(-1, y.shape[0])[-1]
        return self.t
