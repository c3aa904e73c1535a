"""The master equation (eq. 2): conservation, Jacobian, kernels, integrators."""

import numpy as np
import pytest

from schelling import SchellingError, WellMixed
from schelling.wellmixed import _meanfield_kernels as kern
from schelling.wellmixed.meanfield import (
    _system,
    conserved_eigenvalues,
    evolution_rate,
    integrate,
    jacobian,
    jammed_growth_rate,
    mirror,
    segregated_state,
    well_mixed_state,
)
from schelling.wellmixed.observables import acceptable_vacancies, interface_density

MODEL = WellMixed(9, 3)


def random_state(model, seed):
    F = np.random.default_rng(seed).random(model.n_states)
    return F / F.sum()


@pytest.mark.parametrize("K,T", [(9, 3), (5, 2), (12, 4)])
def test_rate_conserves_patches_and_agents_for_any_state(K, T):
    model = WellMixed(K, T)
    S = model.states
    for seed in range(5):
        r = evolution_rate(model, random_state(model, seed))
        assert abs(r.sum()) < 1e-15
        assert abs(r @ S.a) < 1e-14
        assert abs(r @ S.b) < 1e-14
        assert np.max(np.abs(r)) > 1e-3  # a random state is not an equilibrium


def test_rate_matches_a_brute_force_sum_over_partner_states():
    """Eq. (2) summed over primed states literally, O(n^2), against the O(n) form."""
    model = WellMixed(4, 2)
    S, K, T = model.states, model.K, model.T
    F = random_state(model, 3)
    n = len(S)
    out = np.zeros(n)

    def idx(a, b):
        return S.index[a, b] if a >= 0 and b >= 0 and a + b <= K else None

    for s in range(n):  # origin patch
        for d in range(n):  # destination patch
            for own, other_at_dest in ((S.a, S.b), (S.b, S.a)):
                p = F[s] * own[s] / K * F[d] * S.v[d] / K * (other_at_dest[d] < T)
                if p == 0:
                    continue
                is_a = own is S.a
                o2 = idx(S.a[s] - is_a, S.b[s] - (not is_a))
                d2 = idx(S.a[d] + is_a, S.b[d] + (not is_a))
                out[s] -= p
                out[o2] += p
                out[d] -= p
                out[d2] += p
    np.testing.assert_allclose(evolution_rate(model, F), out, atol=1e-15)


@pytest.mark.parametrize("K,T", [(9, 3), (4, 1), (11, 5)])
def test_compiled_rate_equals_numpy_rate_on_states_and_on_mirror_orbits(K, T):
    model = WellMixed(K, T)
    F = random_state(model, 7)
    full = _system(model, False)
    y = np.append(full.reduce(F), 0.0)
    out = np.empty_like(y)
    kern.rhs(y, *full.args, out)
    np.testing.assert_allclose(out[:-1], evolution_rate(model, F), atol=1e-16)
    assert out[-1] == pytest.approx(interface_density(model, F), abs=1e-15)
    # an A/B-symmetric state, integrated on the orbits {(a,b), (b,a)}
    Fs = 0.5 * (F + F[mirror(model)])
    sym = _system(model, True)
    assert len(sym.rep_state) == int(np.sum(model.states.a >= model.states.b))
    ys = np.append(sym.reduce(Fs), 0.0)
    outs = np.empty_like(ys)
    kern.rhs(ys, *sym.args, outs)
    np.testing.assert_allclose(sym.expand(outs[:-1]), evolution_rate(model, Fs), atol=1e-16)
    assert outs[-1] == pytest.approx(interface_density(model, Fs), abs=1e-15)


def test_symmetric_integration_equals_the_full_one():
    t = np.array([0.0, 10.0, 300.0, 3000.0])
    a = integrate(MODEL, 0.0797, t_max=3000.0, t_eval=t, symmetric=True)
    b = integrate(MODEL, 0.0797, t_max=3000.0, t_eval=t, symmetric=False)
    np.testing.assert_allclose(a.F, b.F, rtol=1e-7, atol=1e-14)
    with pytest.raises(SchellingError, match="symmetric"):
        integrate(MODEL, 0.1, t_max=1.0, initial=random_state(MODEL, 1), symmetric=True)


@pytest.mark.parametrize("K,T", [(9, 3), (6, 1), (10, 5)])
def test_jacobian_matches_central_finite_differences(K, T):
    model = WellMixed(K, T)
    F = random_state(model, 11)
    J = jacobian(model, F)
    h = 1e-6
    fd = np.empty_like(J)
    for j in range(model.n_states):
        e = np.zeros(model.n_states)
        e[j] = h
        fd[:, j] = (evolution_rate(model, F + e) - evolution_rate(model, F - e)) / (2 * h)
    np.testing.assert_allclose(J, fd, atol=1e-9)


def test_sparse_low_rank_jacobian_operator_equals_the_dense_jacobian():
    from schelling.wellmixed.meanfield import jacobian_operator

    model = WellMixed(20, 7)
    F = random_state(model, 5)
    J = jacobian(model, F)
    Jop = jacobian_operator(model, F)
    x = np.random.default_rng(1).standard_normal(model.n_states)
    np.testing.assert_allclose(Jop @ x, J @ x, atol=1e-13)
    np.testing.assert_allclose(Jop.rmatvec(x), J.T @ x, atol=1e-13)


def test_jacobian_has_the_three_conservation_laws_as_left_null_vectors():
    J = jacobian(MODEL, random_state(MODEL, 2))
    S = MODEL.states
    for c in (np.ones(MODEL.n_states), S.a, S.b):
        assert np.max(np.abs(c @ J)) < 1e-13
    # and only those: the rest of the spectrum is not identically zero
    assert np.sum(np.abs(np.linalg.eigvals(J)) < 1e-10) == 3


def test_well_mixed_state_is_multinomial():
    rho = 0.1
    F = well_mixed_state(MODEL, rho)
    S = MODEL.states
    assert F.sum() == pytest.approx(1.0, abs=1e-15)
    assert F @ S.a / 9 == pytest.approx((1 - rho) / 2, abs=1e-15)
    assert F @ S.v / 9 == pytest.approx(rho, abs=1e-15)
    # given n = a + b agents the types are Binomial(n, 1/2): E[2ab/(n(n-1))] = 1/2
    p_few = F[(S.a + S.b) < 2].sum()
    assert interface_density(MODEL, F) == pytest.approx(0.5 * (1 - p_few), abs=1e-14)


def test_segregated_state_has_no_interfaces_and_the_same_conserved_quantities():
    rho = 0.2
    F, G = segregated_state(MODEL, rho), well_mixed_state(MODEL, rho)
    S = MODEL.states
    assert interface_density(MODEL, F) == 0.0
    for c in (np.ones(MODEL.n_states), S.a, S.b):
        assert F @ c == pytest.approx(G @ c, abs=1e-14)


def test_pair_weighted_interface_density():
    F = np.zeros(MODEL.n_states)
    F[MODEL.states.of_counts(3, 1)] = 0.5  # 3 unlike pairs of 6
    F[MODEL.states.of_counts(2, 0)] = 0.5  # 0 of 1
    assert interface_density(MODEL, F, kind="pairs") == pytest.approx(3 / 7)
    assert interface_density(MODEL, F, kind="patch") == pytest.approx(0.5 * 0.5)


def test_integration_conserves_to_round_off_and_records_trajectory():
    tr = integrate(MODEL, 0.1, t_max=200.0, t_eval=np.linspace(0, 200, 21))
    assert tr.conservation_error < 1e-13
    np.testing.assert_allclose(tr.t, np.linspace(0, 200, 21))
    assert np.allclose(tr.F.sum(axis=1), 1.0, atol=1e-13)
    WA, WB = acceptable_vacancies(MODEL, tr.F)
    np.testing.assert_allclose(tr.W_A, WA)
    np.testing.assert_allclose(tr.W_B, WB)  # A/B symmetric start
    np.testing.assert_allclose(tr.W_A, tr.W_B, rtol=1e-9)
    assert tr.x[0] == pytest.approx(interface_density(MODEL, well_mixed_state(MODEL, 0.1)))
    assert np.all(np.diff(tr.x) < 0)  # segregating: x falls


def test_adaptive_integrator_is_converged():
    t = np.array([0.0, 50.0, 500.0])
    a = integrate(MODEL, 0.12, t_max=500.0, t_eval=t, rtol=1e-9)
    b = integrate(MODEL, 0.12, t_max=500.0, t_eval=t, rtol=1e-12)
    np.testing.assert_allclose(a.x, b.x, rtol=1e-7, atol=1e-12)


def test_euler_converges_to_the_adaptive_solution_at_first_order():
    t = np.array([0.0, 20.0, 100.0, 300.0])
    exact = integrate(MODEL, 0.15, t_max=300.0, t_eval=t)
    err = []
    for dt in (0.2, 0.1, 0.05):
        eu = integrate(MODEL, 0.15, t_max=300.0, t_eval=t, method="euler", dt=dt)
        err.append(np.max(np.abs(eu.x - exact.x)))
    assert err[0] < 5e-3
    assert err[0] / err[1] == pytest.approx(2.0, rel=0.1)
    assert err[1] / err[2] == pytest.approx(2.0, rel=0.1)


def test_outcomes_on_either_side_of_the_transition():
    below = integrate(MODEL, 0.05)
    above = integrate(MODEL, 0.12)
    assert below.outcome == "jammed"
    assert 0.44 < below.x_inf < 0.49
    assert below.W_A[-1] < 1e-11
    assert below.growth_rate < 0
    assert above.outcome == "segregated"
    assert above.x_inf < 1e-3
    assert above.W_A[-1] > 1e-2  # agents still move at a segregated equilibrium


def test_jammed_growth_rate_is_the_slowest_nonzero_eigenvalue_of_the_end_state():
    tr = integrate(MODEL, 0.06)
    eig = conserved_eigenvalues(MODEL, tr.F_end)
    nonzero = eig[np.abs(eig) > 1e-7]
    assert np.sum(np.abs(eig) < 1e-7) >= 5  # a manifold of absorbing states, not a point
    lam = jammed_growth_rate(MODEL, tr.F_end)
    assert lam == pytest.approx(np.max(nonzero.real), rel=1e-6)
    assert lam < 0


def test_to_xarray_round_trip(tmp_path):
    import schelling as sg

    tr = integrate(MODEL, 0.1, t_max=10.0, t_eval=np.array([0.0, 5.0, 10.0]))
    path = tmp_path / "traj.nc"
    tr.save(path)
    ds = sg.load(path)
    np.testing.assert_allclose(ds["x"].values, tr.x)
    prov = sg.read_provenance(ds)
    assert prov["parameters"] == {"K": 9, "T": 3, "rho": 0.1}
    assert prov["schelling_version"] == sg.__version__
    assert prov["engine"] == "adaptive"


@pytest.mark.parametrize(("kwargs", "fragment"), [
    ({"rho": 1.2}, "rho"),
    ({"rho": 0.0}, "rho"),
    ({"rho": 0.1, "method": "rk4"}, "method must be"),
    ({"rho": 0.1, "method": "euler", "dt": 3.0, "t_max": 10.0}, "dt=3.0 is too large"),
    ({"rho": 0.1, "method": "euler", "dt": -1.0}, "positive"),
    ({"rho": 0.1, "t_max": -5.0}, "t_max"),
    ({"rho": 0.1, "rtol": 1e-20}, "rtol"),
    ({"rho": 0.1, "initial": np.ones(55)}, "sum to 1"),
    ({"rho": 0.1, "initial": np.ones(3) / 3}, "55 patch-state fractions"),
    ({"rho": 0.1, "initial": "stripes"}, "initial must be"),
])
def test_bad_input_is_refused(kwargs, fragment):
    rho = kwargs.pop("rho")
    with pytest.raises(SchellingError, match=fragment):
        integrate(MODEL, rho, **kwargs)
