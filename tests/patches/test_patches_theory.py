"""The mean field (P1) is the step rule's exact drift; the base state (P2) is stationary;
the rates (P3) are the Jacobian's, and on regular graphs the random-walk Laplacian's."""

import math

import numpy as np
import pytest

from schelling.patches import Patches, make_graph
from schelling.patches.linear import coefficients
from schelling.patches.meanfield import homogeneous_residual

TAU, KAPPA = 0.45, 0.1
# an irregular graph (degrees 1 to 3) with unequal capacities
IRREGULAR = {0: [1], 1: [0, 2, 3], 2: [1, 3], 3: [1, 2, 4], 4: [3]}
CAPS = [1.0, 2.0, 1.0, 1.5, 0.5]


def theta(x, kappa):
    return 1.0 / (1.0 + math.exp(-4.0 * x / kappa))


def destination_rule(kind, i, j, a, b, Kc, tau, kappa):
    return theta(tau - (b[j] if kind == "A" else a[j]) / Kc[j], kappa)


def origin_rule(kind, i, j, a, b, Kc, tau, kappa):
    # the wrong variant (the paper's misprint): the origin's counts decide
    return theta(tau - (b[i] if kind == "A" else a[i]) / Kc[i], kappa)


def literal_drift(graph, a, b, Kc, tau, kappa, accept=destination_rule):
    """d(a_i)/dt and d(b_i)/dt of the step rule, every residence enumerated (time in units of
    sum K_i steps): draw a residence, a neighbour with 1/deg, a residence there."""
    total = sum(Kc)
    da, db = np.zeros(len(a)), np.zeros(len(a))
    for i in range(len(a)):
        nbrs = graph.neighbours(i)
        for r in range(Kc[i]):
            kind = "A" if r < a[i] else ("B" if r < a[i] + b[i] else None)
            if kind is None:
                continue
            for j in nbrs:
                for r2 in range(Kc[j]):
                    if r2 < a[j] + b[j]:
                        continue
                    p = accept(kind, i, j, a, b, Kc, tau, kappa) / total / len(nbrs) / Kc[j]
                    d = da if kind == "A" else db
                    d[i] -= p * total
                    d[j] += p * total
    return da, db


def _state():
    model = Patches(IRREGULAR, tau=0.5, kappa=0.3, capacity=CAPS)
    Kc = [round(c * 6) for c in CAPS]  # K = 6
    a, b = [2, 5, 1, 3, 0], [1, 4, 3, 2, 2]
    return model, Kc, a, b


def test_mean_field_is_the_exact_drift_of_the_step_rule():
    model, Kc, a, b = _state()
    da, db = literal_drift(model.graph, a, b, Kc, 0.5, 0.3)
    fa, fb = model.rhs(np.divide(a, Kc), np.divide(b, Kc))
    assert np.allclose(fa * Kc, da, rtol=1e-12, atol=1e-14)
    assert np.allclose(fb * Kc, db, rtol=1e-12, atol=1e-14)
    assert np.abs(da).max() > 0.1  # not trivially zero


def test_the_origin_rule_is_not_the_model():
    model, Kc, a, b = _state()
    da, _ = literal_drift(model.graph, a, b, Kc, 0.5, 0.3, accept=origin_rule)
    fa, _ = model.rhs(np.divide(a, Kc), np.divide(b, Kc))
    assert np.abs(fa * Kc - da).max() > 0.05


def symmetric_laplacian_rhs(graph, tau, kappa, alpha, beta):
    """The wrong variant: the ring's g L alpha - alpha L g with the symmetric Laplacian
    L = (A - D)/2 (right on the cycle; misses the rule's 1/deg elsewhere)."""
    A = graph.adjacency().toarray()
    L = 0.5 * (A - np.diag(A.sum(axis=1)))
    g = (1 - alpha - beta) / (1 + np.exp(-4 * (tau - beta) / kappa))
    return g * (L @ alpha) - alpha * (L @ g)


def test_a_symmetric_laplacian_misses_the_one_over_degree():
    rng = np.random.default_rng(1)
    alpha, beta = rng.uniform(0.2, 0.45, 5), rng.uniform(0.2, 0.45, 5)
    ring = Patches("ring:5", tau=TAU, kappa=KAPPA)  # on the cycle the variant is right ...
    assert np.allclose(symmetric_laplacian_rhs(ring.graph, TAU, KAPPA, alpha, beta),
                       ring.rhs(alpha, beta)[0], atol=1e-15)
    irregular = Patches(IRREGULAR, tau=TAU, kappa=KAPPA)  # ... on an irregular graph, not
    wrong = symmetric_laplacian_rhs(irregular.graph, TAU, KAPPA, alpha, beta)
    assert np.abs(wrong - irregular.rhs(alpha, beta)[0]).max() > 1e-2


@pytest.mark.parametrize(("spec", "capacity"), [("chicago", None), ("chicago", "AREA"),
                                                 (IRREGULAR, CAPS), ("path:7", None)])
def test_the_base_state_is_stationary_and_the_homogeneous_state_is_not(spec, capacity):
    model = Patches(spec, tau=TAU, kappa=KAPPA, capacity=capacity)
    base = model.base_state(0.1)
    c = model.graph.capacity
    assert base.residual < 1e-14
    assert np.sum(c * base.u) / np.sum(c) == pytest.approx(0.45, abs=1e-13)
    assert np.ptp(base.u) > 1e-3  # not homogeneous ...
    # ... and the homogeneous state (the wrong base state here) is far from stationary
    assert homogeneous_residual(model.operators, TAU, KAPPA, 0.1) > 1e-3


def test_capacities_proportional_to_degree_make_the_homogeneous_state_stationary():
    g = make_graph("chicago")
    model = Patches(g, tau=TAU, kappa=KAPPA, capacity=g.degree.astype(float))
    assert homogeneous_residual(model.operators, TAU, KAPPA, 0.1) < 1e-15
    assert np.ptp(model.base_state(0.1).u) < 1e-12


def test_integration_conserves_each_types_agents_and_methods_agree():
    model = Patches(IRREGULAR, tau=TAU, kappa=0.3, capacity=CAPS)
    c = np.array(CAPS)
    a0 = np.array([0.3, 0.5, 0.2, 0.4, 0.1])
    b0 = np.array([0.4, 0.2, 0.3, 0.3, 0.5])
    traj = model.mean_field(a0, b0, 50.0)
    assert np.allclose(traj.alpha @ c, a0 @ c, rtol=1e-9)
    assert np.allclose(traj.beta @ c, b0 @ c, rtol=1e-9)
    assert np.abs(traj.alpha[-1] - a0).max() > 0.05  # it moved
    stiff = model.mean_field(a0, b0, 50.0, method="BDF", rtol=1e-9, atol=1e-12)  # sparse jac
    assert np.abs(stiff.alpha[-1] - traj.alpha[-1]).max() < 1e-6


def _fd_jacobian(model, alpha, beta, h=1e-7):
    n = len(alpha)
    y = np.concatenate([alpha, beta])
    J = np.empty((2 * n, 2 * n))
    for k in range(2 * n):
        e = np.zeros(2 * n)
        e[k] = h
        up = np.concatenate(model.rhs((y + e)[:n], (y + e)[n:]))
        dn = np.concatenate(model.rhs((y - e)[:n], (y - e)[n:]))
        J[:, k] = (up - dn) / (2 * h)
    return J


def test_jacobian_and_rates_agree_with_finite_differences():
    model = Patches("chicago", tau=TAU, kappa=KAPPA)
    rng = np.random.default_rng(3)
    alpha, beta = rng.uniform(0.3, 0.5, 77), rng.uniform(0.3, 0.5, 77)
    fd = _fd_jacobian(model, alpha, beta)
    assert np.abs(model.jacobian(alpha, beta).toarray() - fd).max() < 1e-6
    # the rates about the base state from a finite-difference Jacobian, split into zeta/sigma
    rates = model.rates(0.1)
    u = rates.base.u
    J = _fd_jacobian(model, u, u)
    n = 77
    Jz = J[:n, :n] - J[:n, n:]
    ez = np.sort(np.linalg.eigvals(Jz).real)[::-1]
    # drop the conserved zero mode (the eigenvalue nearest 0 of the FD matrix)
    ez = np.delete(ez, np.argmin(np.abs(ez)))
    assert np.allclose(ez, rates.rate_zeta, atol=1e-6)
    # the fastest shape is an eigenvector of J_zeta
    v = rates.modes_zeta[:, 0]
    assert np.allclose(Jz @ v, rates.rate_zeta[0] * v, atol=1e-6)
    assert rates.fastest_rate > 0.8  # faster than any regular graph at these parameters


REGULAR = ["ring:10", "square:6x6", "square:5x5", "moore:6x6", "triangular:6x6",
           "hexagonal:6x6", "petersen"]


@pytest.mark.parametrize("spec", REGULAR)
def test_regular_graphs_rates_are_the_random_walk_laplacians(spec):
    model = Patches(spec, tau=TAU, kappa=KAPPA)
    for rho in (0.1, 0.3):
        rates = model.rates(rho)
        rz, rg = model.laplacian_rates(rho)
        assert np.allclose(np.sort(rz), np.sort(rates.rate_zeta), atol=1e-12)
        assert np.allclose(np.sort(rg), np.sort(rates.rate_gamma), atol=1e-12)
    # the alternating pattern (eigenvalue 2 of I - P) exists iff the graph is bipartite
    Dz, _ = coefficients(0.1, TAU, KAPPA)
    alternating = abs(model.rates(0.1).rate_zeta[0] - (-2 * Dz)) < 1e-9
    assert alternating == model.graph.bipartite


def test_what_grows_on_frustrated_lattices():
    Dz, _ = coefficients(0.1, TAU, KAPPA)
    assert Dz == pytest.approx(-0.4)
    for spec, eigenvalue in (("triangular:6x6", 1.5), ("moore:6x6", 1.5), ("petersen", 5 / 3)):
        rates = Patches(spec, tau=TAU, kappa=KAPPA).rates(0.1)
        assert rates.fastest_rate == pytest.approx(-Dz * eigenvalue, abs=1e-12)


def test_a_large_graph_uses_the_sparse_eigensolver():
    model = Patches("square:40x40", tau=TAU, kappa=KAPPA)
    rates = model.rates(0.1)
    assert rates.method.startswith("arpack")
    assert rates.fastest_rate == pytest.approx(0.8, abs=1e-8)
    rz, _ = model.laplacian_rates(0.1)  # Lanczos on P for the extreme eigenvalues
    assert np.allclose(rz[:3], rates.rate_zeta[:3], atol=1e-8)


def test_the_boundary_on_an_irregular_graph_lies_above_the_rings():
    ring = Patches("ring:10", tau=TAU, kappa=KAPPA).stability_boundary()
    chicago = Patches("chicago", tau=TAU, kappa=KAPPA)
    rho_star = chicago.stability_boundary()
    assert rho_star > ring + 0.05
    assert chicago.rates(rho_star - 0.01).fastest_rate > 0 > chicago.rates(rho_star + 0.01
                                                                           ).fastest_rate


def test_from_the_perturbed_base_state_the_mean_field_grows_at_the_fastest_rate():
    from schelling.patches.meanfield import fit_growth_rate

    for spec in ("triangular:6x6", "chicago"):
        model = Patches(spec, tau=TAU, kappa=KAPPA)
        traj = model.mean_field(t_max=6.0, rho=0.1, epsilon=1e-7, dt=0.05)
        z = traj.zeta_abs_mean
        fit = fit_growth_rate(traj.t, z, 2 * z[0], 1e-4)
        assert fit == pytest.approx(model.rates(0.1).fastest_rate, rel=1e-3)


def test_regular_boundary_shortcut_is_the_jacobians():
    from schelling.patches.linear import mode_rates

    model = Patches("hexagonal:6x6", tau=TAU, kappa=KAPPA)
    rho_star = model.stability_boundary()
    assert mode_rates(model.operators, TAU, KAPPA, rho_star - 1e-4).fastest_rate > 0
    assert mode_rates(model.operators, TAU, KAPPA, rho_star + 1e-4).fastest_rate < 0
