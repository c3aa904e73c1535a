"""Where the twin lattice jams (schelling.studies.lattice_jamming) and the twin rule on other
neighbourhood graphs (schelling.lattice.neighbourhoods)."""

import math

import numpy as np
import pytest

from schelling.errors import SchellingError
from schelling.lattice import Lattice
from schelling.lattice import _graph_kernels as GK
from schelling.lattice import neighbourhoods as N
from schelling.studies import lattice_jamming as J

# ---- the graphs --------------------------------------------------------------------------------


def test_moore_graph_is_the_periodic_moore_lattice():
    g = N.moore_graph(6)
    assert g.degree == 8 and g.n_sites == 36
    assert sorted(g.nb[0].tolist()) == sorted([1, 5, 6, 7, 11, 30, 31, 35])
    assert g.clustering() == pytest.approx(3 / 7)  # 12 of the 28 pairs of a 3 x 3 ring


def test_block_graph_is_model_a_patches():
    g = N.block_graph(6)
    assert sorted(g.nb[0].tolist()) == [1, 2, 6, 7, 8, 12, 13, 14]  # the rest of its tile
    tile = {3, 4, 5, 9, 10, 11, 15, 16, 17}
    assert set(g.nb[4].tolist()) == tile - {4}
    assert g.clustering() == 1.0
    with pytest.raises(SchellingError, match="multiple of 3"):
        N.block_graph(10)


def test_random_and_rewired_graphs_are_simple_regular_and_less_clustered():
    rnd = N.random_regular_graph(900, 8, seed=1)  # the constructor checks simple + symmetric
    assert rnd.degree == 8 and rnd.clustering() < 0.05
    light = N.rewired_graph(30, 0.05, seed=2)
    heavy = N.rewired_graph(30, 0.5, seed=2)
    assert 3 / 7 > light.clustering() > heavy.clustering() > rnd.clustering()
    assert N.rewired_graph(30, 0.0, seed=2).clustering() == pytest.approx(3 / 7)


@pytest.mark.parametrize("nb", [np.array([[1], [0], [0]]), np.array([[0], [1]]),
                                np.array([[1, 1], [0, 0]])])
def test_bad_graphs_are_refused(nb):
    with pytest.raises(SchellingError):
        N.NeighbourGraph("bad", nb.astype(np.int64))


# ---- the kernel ----------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["blocks", "moore", "random", "rewired"])
@pytest.mark.parametrize("rho", [0.05, 0.15, 0.3])
def test_kernel_matches_the_slow_reference_number_for_number(name, rho):
    g = N.make_graph(name, 12, rewire=0.2, seed=4)
    r1, r2 = np.random.default_rng(9), np.random.default_rng(9)
    grid, ref = N.random_city(g.n_sites, rho, r1), N.random_city(g.n_sites, rho, r2)
    nA, nB = GK.neighbour_counts(grid, g.nb)
    W = GK.acceptable(grid, nA, nB, 3)
    n_agents = int((grid == 1).sum())
    _, done, frozen = GK.run_twin(grid, g.nb, nA, nB, W, n_agents, n_agents, 3, 5000, r1)
    done_ref, frozen_ref = N.reference_steps(g, ref, 3, 5000, r2)
    assert (done, frozen) == (done_ref, frozen_ref)
    assert np.array_equal(grid, ref)
    # the kept counts are the counts of the final city
    nA2, nB2 = GK.neighbour_counts(grid, g.nb)
    assert np.array_equal(nA, nA2) and np.array_equal(nB, nB2)
    assert np.array_equal(W, GK.acceptable(grid, nA, nB, 3))


def test_moore_graph_jams_like_the_twin_lattice():
    # the same rule, two engines: the frozen fractions at rho = 0.12 agree within 3 SE
    L, rho, n = 30, 0.12, 60
    lat = Lattice(L, T=3, rule="twin").simulate(rho, 300, replicates=n, seed=11,
                                                keep_final=False)
    p_lat = float(np.mean(lat.data["frozen"].values))
    g = N.moore_graph(L)
    p_graph = np.mean([N.simulate_twin(g, rho, 300, seed=1000 + k).frozen for k in range(n)])
    se = math.sqrt(max(p_lat * (1 - p_lat), 0.05) * 2 / n)
    assert 0.05 < p_lat < 0.95  # near the transition, where a wrong rule would show
    assert abs(p_graph - p_lat) < 3 * se


def test_simulate_twin_on_blocks_freezes_only_with_every_patch_blocked():
    g = N.block_graph(9)
    run = N.simulate_twin(g, 0.05, 200, seed=3)
    assert run.frozen
    patches = run.final.reshape(3, 3, 3, 3).transpose(0, 2, 1, 3).reshape(9, 9)
    for p in patches:  # Model A's jammed state: a >= 3 and b >= 3 wherever there is a vacancy
        if np.any(p == 0):
            assert (p == 1).sum() >= 3 and (p == 2).sum() >= 3


def test_graph_run_is_seeded():
    params = {"graph": "random", "L": 12, "rewire": 0.0, "T": 3, "rho": 0.15, "t_max": 40.0,
              "record_every": 5.0}
    assert J.graph_run(params, 5) == J.graph_run(params, 5)
    with pytest.raises(SchellingError):
        N.check_graph("hexagonal", 12)


# ---- locating a jamming point -------------------------------------------------------------------


def _runs(centre, width, rhos, n, seed):
    rng = np.random.default_rng(seed)
    rows = []
    for r in rhos:
        p = 1 / (1 + math.exp((r - centre) / width))
        rows += [{"rho": r, "regime": "frozen" if rng.random() < p else "segregated"}
                 for _ in range(n)]
    return rows


def test_logistic_fit_recovers_the_jamming_point_within_its_error():
    rhos, n, w = np.linspace(0.105, 0.125, 9), 100, 0.003
    rows = _runs(0.115, w, rhos, n, seed=1)
    # the Fisher standard error of the centre: w / sqrt(sum n p (1 - p))
    p = 1 / (1 + np.exp((rhos - 0.115) / w))
    se = w / math.sqrt(np.sum(n * p * (1 - p)))
    point = J.locate(rows, n_boot=30)
    assert abs(point.rho_c - 0.115) < 3 * se
    assert 0.5 < point.rho_c_err / se < 2  # the bootstrap error is the right size
    assert point.width == pytest.approx(w, rel=0.3)
    assert abs(point.rho_c_interp - 0.115) < 0.003


def test_a_clean_step_gives_the_gap_and_its_uniform_error():
    rows = [{"rho": r, "regime": "frozen" if r < 0.12 else "segregated"}
            for r in (0.10, 0.11, 0.12, 0.13) for _ in range(5)]
    rows.append({"rho": 0.13, "regime": "mixed"})  # undecided: counted, not frozen
    point = J.locate(rows)
    assert point.rho_c == pytest.approx(0.115)
    assert point.rho_c_err == pytest.approx(0.01 / math.sqrt(12))
    assert point.undecided == 1


def test_fine_grid_is_centred_and_spaced_by_the_width():
    point = J.JammingPoint(0.1152, 0.001, 0.002, 0.115, 100, 0)
    grid = J.fine_grid(point, [0.09, 0.15], 5)
    assert grid == pytest.approx([0.1092, 0.1122, 0.1152, 0.1182, 0.1212])
    narrow = J.fine_grid(J.JammingPoint(0.1, 0.001, 1e-5, 0.1, 10, 0), [0.09], 3)
    assert narrow == pytest.approx([0.099, 0.1, 0.101])  # never finer than 0.001


def test_extrapolation_recovers_a_known_law():
    L = np.array([25, 50, 100, 200] * 2, dtype=float)
    edge = np.array(["free"] * 4 + ["periodic"] * 4)
    amp = np.where(edge == "free", -0.3, 0.2)
    rho_c = 0.11 + amp * L**-1.0
    err = np.full(L.size, 1e-4)
    noisy = rho_c + np.random.default_rng(3).normal(0, 1e-4, L.size)
    fit = J.extrapolate(L, noisy, err, edge)
    assert abs(fit["rho_inf"] - 0.11) < 3 * fit["rho_inf_err"]
    assert fit["b"] == pytest.approx(1.0, abs=0.3)


def test_two_stage_runs_resumably(tmp_path):
    settings = J.TwinSettings(t_max=30.0, record_every=5.0)
    spec_for = J._graph_spec(settings, "moore", 12, 0.0, seed=3)
    args = ([0.08, 0.14, 0.2], 3, 3, 3, tmp_path / "s")
    point, rows = J.two_stage(spec_for, *args, workers=1, progress=False, seed=3, n_boot=10)
    assert len(rows) == 18 and (tmp_path / "s" / "coarse").is_dir()
    again, rows2 = J.two_stage(spec_for, *args, workers=1, progress=False, seed=3,
                               n_boot=10)
    assert again == point and rows2 == rows


def test_bad_twin_settings():
    with pytest.raises(SchellingError, match="multiples of 3"):
        J.TwinSettings(geometry_Ls=(50,)).validate()
    with pytest.raises(SchellingError, match="at least 5"):
        J.TwinSettings(Ls=(3,)).validate()


def test_an_unresolved_step_is_refined_inside_its_gap():
    def rows(fracs):
        out = []
        for rho, f in fracs.items():
            out += [{"rho": rho, "regime": "frozen" if k < f * 20 else "segregated"}
                    for k in range(20)]
        return out

    # one density inside the transition: refine between the neighbours of the crossing
    step = rows({0.11: 1.0, 0.115: 0.5, 0.12: 0.0, 0.13: 0.0})
    assert J.unresolved_gap(step) == (0.11, 0.12)
    assert J.refined_grid(0.11, 0.12, 4) == [0.112, 0.114, 0.116, 0.118]
    # two densities inside: resolved
    assert J.unresolved_gap(rows({0.11: 1.0, 0.114: 0.7, 0.117: 0.3, 0.12: 0.0})) is None
    # a gap already at the resolution floor is not refined further
    assert J.unresolved_gap(rows({0.1150: 1.0, 0.1158: 0.0})) is None
