"""One lattice run, started at construction and advanced in chunks: what the explorer steps.

:class:`LatticeStepper` is a :class:`schelling.lattice.stochastic.LatticeRun` started on
replicate ``replicate`` of ``seed``, the run :meth:`Lattice.simulate` makes: after ``n`` steps,
however they were cut into chunks, the city is the one
``Lattice(...).simulate(rho, t_max=n / steps_per_unit, seed=seed)`` ends with, and the
observables agree number for number (tested). Time units as in the engine
(docs/conventions.md, "Time units").
"""

from __future__ import annotations

from ..seeds import SeedLike
from .definition import LatticeParams
from .stochastic import LatticeObservation, LatticeRun

__all__ = ["LatticeObservation", "LatticeStepper"]


class LatticeStepper(LatticeRun):
    """Replicate ``replicate`` of ``lattice.simulate(rho, ..., seed=seed)``, step by step."""

    def __init__(self, lattice: LatticeParams, rho: float, seed: SeedLike = None,
                 replicate: int = 0) -> None:
        super().__init__(lattice)
        self.start(rho, seed, replicate)

    @property
    def acceptable(self) -> tuple[float, float]:
        """(w_A, w_B): the fractions of sites that are vacancies some A (B) agent may move to,
        as :func:`~schelling.lattice.stochastic.simulate` records them."""
        w_A, w_B = super().acceptable
        return w_A / self.lattice.n_sites, w_B / self.lattice.n_sites
