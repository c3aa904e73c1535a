"""The exact engine on graphs: the literal step process, invariants, seeds, and agreement with
the mean field within standard errors (on a torus and on an irregular graph)."""

import math

import numpy as np
import pytest

from schelling.errors import SchellingError
from schelling.patches import Patches, PatchesEnsemble
from schelling.patches.meanfield import fit_growth_rate
from schelling.patches.stochastic import patch_sizes, type_count
from schelling.results import load

IRREGULAR = {0: [1], 1: [0, 2, 3], 2: [1, 3], 3: [1, 2, 4], 4: [3]}
CAPS = [1.0, 2.0, 1.0, 1.5, 0.5]


def literal_steps(graph, Kc, a, b, tau, kappa, n_steps, rng):
    """The step rule run literally, one step at a time."""
    a, b = np.array(a), np.array(b)
    starts = np.concatenate([[0], np.cumsum(Kc)])
    for _ in range(n_steps):
        r = int(rng.integers(starts[-1]))
        i = int(np.searchsorted(starts, r, side="right") - 1)
        r -= starts[i]
        kind = "A" if r < a[i] else ("B" if r < a[i] + b[i] else None)
        if kind is None:
            continue
        nbrs = graph.neighbours(i)
        j = int(nbrs[rng.integers(len(nbrs))])
        if rng.integers(Kc[j]) < a[j] + b[j]:
            continue
        other = b[j] if kind == "A" else a[j]
        if rng.random() < 1.0 / (1.0 + math.exp(-4.0 * (tau - other / Kc[j]) / kappa)):
            x = a if kind == "A" else b
            x[i] -= 1
            x[j] += 1
    return a, b


@pytest.mark.statistical
def test_engine_is_the_literal_step_process_on_an_irregular_graph():
    # 3000 replicates of 60 steps each way; 4 standard errors of the difference of means
    model = Patches(IRREGULAR, tau=0.5, kappa=0.2, capacity=CAPS)
    K = 4
    Kc = patch_sizes(model.graph, K)  # 4, 8, 4, 6, 2
    a0, b0 = np.array([4, 0, 1, 2, 0]), np.array([0, 6, 1, 1, 1])
    n_steps, reps = 60, 3000
    rng = np.random.default_rng(2)
    lit = np.array([np.concatenate(literal_steps(model.graph, Kc, a0, b0, 0.5, 0.2, n_steps,
                                                 rng)) for _ in range(reps)])
    t = n_steps / Kc.sum()
    ens = model.simulate(K, initial=(a0, b0), t_max=t, dt=t, replicates=reps, seed=3)
    eng = np.concatenate([ens.data["a"].values[:, -1], ens.data["b"].values[:, -1]], axis=1)
    se = np.sqrt(lit.var(axis=0) / reps + eng.var(axis=0) / reps)
    assert np.all(np.abs(lit.mean(axis=0) - eng.mean(axis=0)) < 4 * se + 1e-12)
    assert np.abs(eng.mean(axis=0) - np.concatenate([a0, b0])).max() > 0.5  # it has power


def test_conservation_bounds_and_capacities():
    model = Patches(IRREGULAR, tau=0.45, kappa=0.1, capacity=CAPS)
    ens = model.simulate(K=400, rho=0.1, t_max=5, dt=0.5, replicates=2, seed=4)
    ds = ens.data
    Kc = ds["K_i"].values
    assert list(Kc) == [400, 800, 400, 600, 200]
    n = type_count(Kc, 400, 0.1)
    assert n == round(0.45 * 2400)
    assert np.all(ds["a"].sum("patch") == n) and np.all(ds["b"].sum("patch") == n)
    assert np.all(ds["v"] >= 0) and np.all(ds["a"] + ds["b"] + ds["v"] == Kc)
    assert ds["events"].max() > 0
    assert np.allclose(ds["zeta_abs_mean"], (np.abs(ds["a"] - ds["b"]) / Kc).mean("patch"))


def test_the_base_city_starts_at_the_base_state():
    model = Patches("chicago", tau=0.45, kappa=0.1)
    u = model.base_state(0.1).u
    ens = model.simulate(K=10**5, rho=0.1, t_max=0.01, replicates=1, seed=5, init="base")
    alpha, beta = ens.densities(0)
    assert np.abs((alpha + beta) / 2 - u).max() < 1e-4  # the occupancy, to rounding
    assert np.abs(alpha - beta).max() < 0.02 and np.abs(alpha - beta).max() > 0  # random types
    uniform = model.simulate(K=10**5, rho=0.1, t_max=0.01, replicates=1, seed=5)
    alpha, beta = uniform.densities(0)
    assert np.abs((alpha + beta) / 2 - u).max() > 0.01  # a uniform city is not at it


def test_seeds_replicates_provenance_and_round_trip(tmp_path):
    model = Patches("square:3x4", tau=0.45, kappa=0.1)
    batch = model.simulate(K=300, rho=0.1, t_max=4, replicates=3, seed=123)
    again = model.simulate(K=300, rho=0.1, t_max=4, replicates=3, seed=123)
    alone = model.simulate(K=300, rho=0.1, t_max=4, replicates=1, seed=123, first_replicate=2)
    other = model.simulate(K=300, rho=0.1, t_max=4, replicates=1, seed=124)
    assert batch.data["a"].equals(again.data["a"])
    assert np.array_equal(batch.data["a"].sel(replicate=2), alone.data["a"].sel(replicate=2))
    assert not np.array_equal(batch.data["a"].sel(replicate=0), other.data["a"].sel(replicate=0))
    prov = batch.provenance
    assert prov["seed"] == 123 and prov["engine"].startswith("exact")
    assert prov["parameters"]["graph"] == "square:3x4" and prov["parameters"]["K"] == 300
    assert prov["schelling_version"] and "bipartite" in prov["graph"]
    back = PatchesEnsemble(load(batch.save(tmp_path / "p.nc")))
    assert back.data["a"].equals(batch.data["a"]) and back.to_xarray()["edges"].shape == (24, 2)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"K": 1, "rho": 0.1}, "too small"), ({"K": 100, "rho": 1.0}, "rho"),
    ({"K": 100, "rho": 0.1, "init": "nope"}, "init must be"),
    ({"K": 100, "rho": 0.1, "replicates": 0}, "replicates"),
    ({"K": 100, "rho": 0.1, "t_max": -1}, "t_max"),
    ({"K": 100, "initial": ([1, 2], [0, 0])}, "one entry per patch"),
    ({"K": 3 * 10**8, "rho": 0.1}, "cannot be drawn exactly")])
def test_bad_simulation_input(kwargs, message):
    with pytest.raises(SchellingError, match=message):
        Patches("ring:4", tau=0.45, kappa=0.1).simulate(**kwargs)


def _paired_fits(model, ens):
    """Per replicate: the run's growth rate and the mean field's from the run's own start,
    over the same window (3x the start to 15%: the mean field holds the nonlinearity)."""
    sim, mf = [], []
    for n in range(ens.n_replicates):
        z = ens.zeta_abs_mean.values[n]
        alpha0, beta0 = ens.densities(n)
        traj = model.mean_field(alpha0, beta0, float(ens.t[-1]), t_eval=ens.t)
        sim.append(fit_growth_rate(ens.t, z, 3 * z[0], 0.15))
        mf.append(fit_growth_rate(ens.t, traj.zeta_abs_mean, 3 * z[0], 0.15))
    return np.array(sim), np.array(mf)


@pytest.mark.statistical
@pytest.mark.parametrize(("spec", "capacity", "init"), [
    ("square:4x4", None, "random"), ("square-free:4x3", [1, 2, 1, 1, 1.5, 1, 1, 1, 2, 1, 1, 1],
                                     "base")])
def test_simulation_and_mean_field_agree_within_standard_errors(spec, capacity, init):
    model = Patches(spec, tau=0.45, kappa=0.1, capacity=capacity)
    reps = 8
    ens = model.simulate(K=20000, rho=0.1, t_max=6, dt=0.05, replicates=reps, seed=11,
                         init=init)
    sim, mf = _paired_fits(model, ens)
    assert np.all(np.isfinite(sim)) and np.all(np.isfinite(mf))
    d = sim - mf
    sem = d.std(ddof=1) / math.sqrt(reps)
    assert abs(d.mean()) < 4 * sem + 1e-3
    # the test has power: the runs grow, and the standard error is small against the rate
    assert sim.mean() > 0.3 and sem < 0.05
    # and <|zeta|>(t) itself: the mean of the runs against the mean of the mean fields
    k = int(np.searchsorted(ens.t, 3.0))
    z_mf = np.array([model.mean_field(*ens.densities(n), 3.0, t_eval=[0.0, 3.0]
                                      ).zeta_abs_mean[-1] for n in range(reps)])
    z_sim = ens.zeta_abs_mean.values[:, k]
    diff = z_sim - z_mf
    assert abs(diff.mean()) < 4 * diff.std(ddof=1) / math.sqrt(reps) + 1e-4


def test_ten_thousand_patches():
    model = Patches("square:100x100", tau=0.45, kappa=0.1)
    ens = model.simulate(K=20, rho=0.1, t_max=0.2, dt=0.1, seed=1)
    ds = ens.data
    assert ds.sizes["patch"] == 10**4 and ds["events"].values[0, -1] > 1000
    assert np.all(ds["a"].sum("patch") == type_count(ds["K_i"].values, 20, 0.1))
