"""The engines take the plain parameter objects (WellMixedParams, LatticeParams, RingParams),
not the facades: fed one, they give the facade's numbers exactly; the facades are parameter
objects with the engines' methods, equal to what their results rebuild."""

from __future__ import annotations

import numpy as np

from schelling import Lattice, Ring, WellMixed
from schelling.lattice import stochastic as lattice_engine
from schelling.lattice.definition import LatticeParams
from schelling.ring import linear, meanfield
from schelling.ring.definition import RingParams
from schelling.wellmixed import stochastic as wellmixed_engine
from schelling.wellmixed.definition import WellMixedParams
from schelling.wellmixed.meanfield import integrate


def test_wellmixed_engines_take_the_parameters():
    plain, model = WellMixedParams(9, 3), WellMixed(9, 3)
    assert isinstance(model, WellMixedParams) and not hasattr(plain, "mean_field")
    a, b = integrate(plain, 0.1, t_max=50.0), model.mean_field(0.1, t_max=50.0)
    assert np.array_equal(a.x, b.x) and a.outcome == b.outcome
    runs = wellmixed_engine.simulate(plain, N=100, rho=0.3, t_max=20, replicates=2, seed=4)
    again = model.simulate(N=100, rho=0.3, t_max=20, replicates=2, seed=4)
    assert np.array_equal(runs.x.values, again.x.values)


def test_lattice_engine_takes_the_parameters():
    plain, lattice = LatticeParams(20, T=3), Lattice(20, T=3)
    a = lattice_engine.simulate(plain, 0.3, 5.0, replicates=2, seed=7)
    b = lattice.simulate(0.3, 5.0, replicates=2, seed=7)
    assert np.array_equal(a.x.values, b.x.values)
    # a result rebuilds the facade, with its methods
    assert type(b.lattice) is Lattice and b.lattice == lattice


def test_ring_engines_take_the_parameters():
    plain, ring = RingParams(10, 0.45, 0.1), Ring(10, 0.45, 0.1)
    assert linear.growth_rates(plain, 0.1).max_rate == ring.growth_rates(0.1).max_rate
    alpha, beta = ring.alternating_state(0.1)
    a = meanfield.integrate(plain, alpha, beta, 1.0)
    assert np.array_equal(a.zeta_abs_mean, ring.mean_field(alpha, beta, 1.0).zeta_abs_mean)
    ens = ring.simulate(100, 0.1, 0.5, replicates=1, seed=3)
    assert type(ens.ring) is Ring and ens.ring == ring
