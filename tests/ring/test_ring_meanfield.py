"""Eq. (4), the K -> infinity limit of Model B."""

import numpy as np
import pytest

from schelling.errors import SchellingError
from schelling.ring import Ring
from schelling.ring.meanfield import fit_growth_rate, rhs


def test_rhs_is_the_hop_rate_balance():
    # d alpha_i/dt = (1/2) sum_{j = i +- 1} [alpha_j gamma_i Th(tau - beta_i)
    #                                       - alpha_i gamma_j Th(tau - beta_j)]
    ring = Ring(5, 0.4, 0.2)
    rng = np.random.default_rng(1)
    alpha = rng.uniform(0, 0.5, 5)
    beta = rng.uniform(0, 0.5, 5)
    gamma = 1 - alpha - beta
    da, db = rhs(ring, alpha, beta)
    for i in range(5):
        exp_a = exp_b = 0.0
        for j in ((i - 1) % 5, (i + 1) % 5):
            exp_a += 0.5 * (alpha[j] * gamma[i] * ring.theta(0.4 - beta[i])
                            - alpha[i] * gamma[j] * ring.theta(0.4 - beta[j]))
            exp_b += 0.5 * (beta[j] * gamma[i] * ring.theta(0.4 - alpha[i])
                            - beta[i] * gamma[j] * ring.theta(0.4 - alpha[j]))
        assert da[i] == pytest.approx(exp_a, abs=1e-15)
        assert db[i] == pytest.approx(exp_b, abs=1e-15)


def test_homogeneous_state_is_fixed():
    ring = Ring(8, 0.45, 0.1)
    da, db = rhs(ring, *ring.homogeneous_state(0.1))
    assert np.abs(da).max() < 1e-16 and np.abs(db).max() < 1e-16


def test_each_type_is_conserved():
    ring = Ring(10, 0.45, 0.1)
    traj = ring.mean_field(*ring.alternating_state(0.1, 0.05), t_max=16)
    assert np.allclose(traj.alpha.sum(axis=1), traj.alpha[0].sum(), atol=1e-10)
    assert np.allclose(traj.beta.sum(axis=1), traj.beta[0].sum(), atol=1e-10)
    assert traj.zeta_abs_mean[-1] > 0.5  # the pattern has formed
    assert traj.gamma.min() >= -1e-12


def test_rate_0_8_fitted_from_alternating_start():
    ring = Ring(10, 0.45, 0.1)
    traj = ring.mean_field(*ring.alternating_state(0.1, 1e-7), t_max=8, dt=0.05)
    z = traj.zeta_abs_mean
    # amplitude 2 eps e^{0.8 t} while linear
    assert z[0] == pytest.approx(2e-7)
    assert fit_growth_rate(traj.t, z, 1e-7, 1e-4) == pytest.approx(0.8, abs=1e-4)
    lin = ring.linear_prediction(traj.alpha[0], traj.beta[0], traj.t)
    assert np.allclose(z[traj.t < 6], lin[traj.t < 6], rtol=1e-3)


def test_stiff_integrator_agrees_with_default():
    ring = Ring(6, 0.4, 0.1)
    init = ring.alternating_state(0.2, 0.01)
    a = ring.mean_field(*init, t_max=5)
    b = ring.mean_field(*init, t_max=5, method="Radau", rtol=1e-9, atol=1e-12)
    assert np.allclose(a.alpha, b.alpha, atol=1e-7)


def test_trajectory_to_xarray():
    ring = Ring(4, 0.4, 0.1)
    ds = ring.mean_field(*ring.alternating_state(0.2), t_max=1, dt=0.5).to_xarray()
    assert ds["alpha"].dims == ("t", "patch") and list(ds["t"].values) == [0, 0.5, 1]
    assert ds.attrs["model"] == "ring"


def test_bad_initial_densities():
    ring = Ring(4, 0.4, 0.1)
    with pytest.raises(SchellingError, match="N = 4"):
        ring.mean_field(np.ones(3) / 3, np.ones(3) / 3, 1.0)
    with pytest.raises(SchellingError, match="alpha"):
        ring.mean_field(np.full(4, 0.7), np.full(4, 0.7), 1.0)
    with pytest.raises(SchellingError, match="epsilon"):
        ring.alternating_state(0.2, 0.9)
