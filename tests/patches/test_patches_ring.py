"""On the cycle with unit capacities Model B on a graph is the ring: the same numbers."""

import networkx as nx
import numpy as np
import pytest

from schelling.patches import Patches, make_graph
from schelling.patches.graphs import csr_from_edges
from schelling.ring import Ring
from schelling.ring import meanfield as ring_mf


@pytest.mark.parametrize(("N", "K", "rho", "tau", "kappa", "t_max"),
                         [(10, 3000, 0.1, 0.45, 0.1, 6.0), (7, 400, 0.2, 0.4, 0.2, 20.0),
                          (3, 40, 0.3, 0.5, 0.3, 30.0)])
def test_same_seed_gives_the_rings_numbers_bit_for_bit(N, K, rho, tau, kappa, t_max):
    ours = Patches(f"ring:{N}", tau=tau, kappa=kappa).simulate(K, rho, t_max, 3, seed=42)
    ring = Ring(N, tau, kappa).simulate(K, rho, t_max, 3, seed=42)
    assert ours.data["events"].values[:, -1].min() > 100  # the runs did something
    for name in ("a", "b", "v", "events"):
        assert np.array_equal(ours.data[name].values, ring.data[name].values), name
    assert np.array_equal(ours.zeta_abs_mean.values, ring.zeta_abs_mean.values)


def test_a_networkx_cycle_is_the_same_ring():
    g = make_graph(nx.cycle_graph(6))
    ours = Patches(g, tau=0.45, kappa=0.1).simulate(500, 0.1, 8.0, 2, seed=7)
    ring = Ring(6, 0.45, 0.1).simulate(500, 0.1, 8.0, 2, seed=7)
    assert np.array_equal(ours.data["a"].values, ring.data["a"].values)


def test_another_channel_order_is_not_the_ring():
    # the wrong variant: neighbours in plain sorted order (0 lists 1 before N-1) reorders the
    # hop channels, and the same seed then gives other numbers
    N = 6
    i = np.arange(N)
    indptr, indices = csr_from_edges(N, np.column_stack([i, (i + 1) % N]), "cycle")
    rows = [np.sort(indices[indptr[k]:indptr[k + 1]]) for k in range(N)]
    g = make_graph("ring:6")
    wrong = type(g)(indptr, np.concatenate(rows), "sorted", g.labels, g.capacity)
    ours = Patches(wrong, tau=0.45, kappa=0.1).simulate(500, 0.1, 8.0, 1, seed=7)
    ring = Ring(6, 0.45, 0.1).simulate(500, 0.1, 8.0, 1, seed=7)
    assert not np.array_equal(ours.data["a"].values, ring.data["a"].values)


def test_mean_field_and_rates_are_the_rings():
    model, ring = Patches("ring:9", tau=0.45, kappa=0.1), Ring(9, 0.45, 0.1)
    rng = np.random.default_rng(0)
    a, b = rng.uniform(0.3, 0.5, 9), rng.uniform(0.3, 0.45, 9)
    for x, y in zip(model.rhs(a, b), ring_mf.rhs(ring, a, b)):
        assert np.allclose(x, y, rtol=0, atol=1e-15)
    assert np.allclose(model.jacobian(a, b).toarray(), ring_mf.jacobian(ring, a, b), atol=1e-14)
    rates = model.rates(0.1)
    modes = ring.growth_rates(0.1)
    assert np.allclose(np.sort(rates.rate_zeta), np.sort(modes.rate_zeta[1:]), atol=1e-12)
    assert np.allclose(np.sort(rates.rate_gamma), np.sort(modes.rate_gamma[1:]), atol=1e-12)
    assert model.stability_boundary() == pytest.approx(
        __import__("schelling.ring", fromlist=["x"]).stability_boundary(0.45, 0.1), abs=1e-8)
