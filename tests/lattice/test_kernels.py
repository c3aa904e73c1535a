"""The numba kernels against the pure-Python reference, fed generators in the same state."""

import numpy as np
import pytest

from schelling.lattice import Lattice, acceptable_vacancies, neighbour_counts, random_city
from schelling.lattice import _kernels as K
from schelling.lattice import reference as ref


def kernel_state(lat, grid):
    flat = grid.ravel().copy()
    nA, nB = K.neighbour_counts(flat, lat.L, lat.periodic, *lat.offsets)
    NA, NB = int((flat == 1).sum()), int((flat == 2).sum())
    acc = K.acceptability_table(lat.happy_table, NA, NB, lat.uses_like)
    W = K.acceptable_counts(flat, nA, nB, acc)
    return flat, nA, nB, NA, NB, acc, W


def kernel_pairs(lat, grid, n, rng):
    flat, nA, nB, NA, NB, acc, W = kernel_state(lat, grid)
    a, done, frozen = K.run_pairs(flat, nA, nB, W, NA, NB, lat.L, lat.periodic, *lat.offsets,
                                  lat.radius, lat.neighbourhood == "moore", lat.happy_table, acc,
                                  lat.uses_like, n, rng)
    return flat.reshape(lat.L, lat.L), nA, nB, W, a, done, frozen


PAIR_CASES = [
    (Lattice(8), 0.25),
    (Lattice(8, boundary="free"), 0.3),
    (Lattice(9, T=2, neighbourhood="von_neumann"), 0.3),
    (Lattice(8, rule="gauvin", T=0.5), 0.25),
    (Lattice(7, rule="gauvin", T=0.6, boundary="free", radius=2), 0.3),
    (Lattice(6, rule="gauvin", T=0.0), 0.6),
]


@pytest.mark.parametrize(("lat", "rho"), PAIR_CASES, ids=lambda c: str(c))
def test_pairs_kernel_matches_reference_number_for_number(lat, rho):
    for seed in range(3):
        grid = random_city(lat, rho, seed=seed)
        rk = np.random.default_rng(100 + seed)
        rr = np.random.default_rng(100 + seed)
        n = 40 * lat.n_sites
        g, nA, nB, W, a, done, frozen = kernel_pairs(lat, grid, n, rk)
        r = ref.run_pairs(lat, grid, n, rr)
        np.testing.assert_array_equal(g, r.grid)
        assert (a, done, frozen) == (r.accepted, r.attempts, r.frozen)
        assert rk.random() == rr.random()  # the same number of draws
        # the incremental counts and W equal a recount of the final city
        cA, cB = neighbour_counts(lat, g)
        np.testing.assert_array_equal(nA.reshape(g.shape), cA)
        np.testing.assert_array_equal(nB.reshape(g.shape), cB)
        Wc = acceptable_vacancies(lat, g)
        assert W.tolist() == [Wc.A, Wc.B]
        # agents conserved
        assert (g == 1).sum() == (grid == 1).sum() and (g == 2).sum() == (grid == 2).sum()
        assert a > 0


def test_pairs_kernel_stops_exactly_when_frozen():
    lat = Lattice(8, T=1)  # hard to please: freezes fast
    frozen_seen = 0
    for seed in range(6):
        grid = random_city(lat, 0.1, seed=seed)
        rk, rr = np.random.default_rng(seed), np.random.default_rng(seed)
        g, *_, a, done, frozen = kernel_pairs(lat, grid, 10_000, rk)
        r = ref.run_pairs(lat, grid, 10_000, rr)
        np.testing.assert_array_equal(g, r.grid)
        assert (a, done, frozen) == (r.accepted, r.attempts, r.frozen)
        if frozen:
            frozen_seen += 1
            assert done < 10_000 and ref.is_frozen(lat, g)
    assert frozen_seen >= 3


SWEEP_CASES = [
    (Lattice(8, rule="classic", wanted_share=0.5), 0.2),
    (Lattice(8, rule="classic", wanted_count=3, boundary="free"), 0.3),
    (Lattice(9, rule="classic", wanted_count=6, radius=2), 0.25),
    (Lattice(8, rule="classic", wanted_share=0.7, neighbourhood="von_neumann"), 0.2),
]


@pytest.mark.parametrize(("lat", "rho"), SWEEP_CASES, ids=lambda c: str(c))
def test_sweep_kernel_matches_reference_number_for_number(lat, rho):
    for seed in range(3):
        grid = random_city(lat, rho, seed=seed)
        flat = grid.ravel().copy()
        nA, nB = K.neighbour_counts(flat, lat.L, lat.periodic, *lat.offsets)
        pos = np.flatnonzero(flat != 0).astype(np.int64)
        order = np.arange(pos.size, dtype=np.int64)
        empties = np.flatnonzero(flat == 0).astype(np.int64)
        moves = np.zeros(20, dtype=np.int64)
        U = np.array([K.unhappy_count(flat, nA, nB, lat.happy_table)])
        rk, rr = np.random.default_rng(seed), np.random.default_rng(seed)
        done, frozen = K.run_sweeps(flat, nA, nB, pos, order, empties, U, lat.L, lat.periodic,
                                    *lat.offsets, lat.radius, lat.happy_table, 20, rk, moves)
        r = ref.run_sweeps(lat, grid, 20, rr)
        g = flat.reshape(grid.shape)
        np.testing.assert_array_equal(g, r.grid)
        assert moves[:done].tolist() == r.moves and frozen == r.frozen
        assert rk.random() == rr.random()
        cA, cB = neighbour_counts(lat, g)
        np.testing.assert_array_equal(nA.reshape(g.shape), cA)
        np.testing.assert_array_equal(nB.reshape(g.shape), cB)
        assert U[0] == K.unhappy_count(flat, nA, nB, lat.happy_table)  # kept up to date
        assert (U[0] == 0) == frozen
        assert sorted(pos.tolist() + empties.tolist()) == list(range(lat.n_sites))
        assert np.all(flat[pos] != 0) and np.all(flat[empties] == 0)
        assert (g == 1).sum() == (grid == 1).sum() and (g == 2).sum() == (grid == 2).sum()
        assert sum(r.moves) > 0
