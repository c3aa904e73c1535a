"""Observables against brute-force counts on small random lattices."""

from collections import deque

import numpy as np
import pytest

from schelling.lattice import (
    Lattice,
    acceptable_vacancies,
    cluster_sizes,
    interface_density,
    neighbour_counts,
    segregation_coefficient,
    unhappy_fraction,
)
from schelling.lattice import _kernels as K
from schelling.lattice import reference as ref

LATTICES = [
    Lattice(7),
    Lattice(8, boundary="free"),
    Lattice(9, neighbourhood="von_neumann"),
    Lattice(10, radius=2, T=10),
    Lattice(8, rule="gauvin", T=0.4, boundary="free"),
    Lattice(7, rule="classic", wanted_share=0.5, neighbourhood="von_neumann", radius=2),
]


def random_grid(L, rng, p=(0.3, 0.35, 0.35)):
    return rng.choice(3, size=(L, L), p=p).astype(np.int8)


def brute_pairs(lat, grid):
    """Unordered neighbour pairs of occupied sites, found by listing them."""
    L = lat.L
    pairs = set()
    for y in range(L):
        for x in range(L):
            for yy, xx in ref.neighbours(lat, y, x):
                if grid[y, x] and grid[yy, xx]:
                    pairs.add(frozenset({(y, x), (yy, xx)}))
    unlike = sum(1 for p in pairs if len({grid[s] for s in p}) == 2)
    return unlike, len(pairs)


def brute_clusters(lat, grid):
    """Like-type 4-connected cluster sizes by breadth-first flood fill."""
    L = lat.L
    seen = np.zeros_like(grid, dtype=bool)
    sizes = []
    for y0 in range(L):
        for x0 in range(L):
            if grid[y0, x0] == 0 or seen[y0, x0]:
                continue
            t = grid[y0, x0]
            queue = deque([(y0, x0)])
            seen[y0, x0] = True
            n = 0
            while queue:
                y, x = queue.popleft()
                n += 1
                for dy, dx in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                    yy, xx = y + dy, x + dx
                    if lat.periodic:
                        yy, xx = yy % L, xx % L
                    elif not (0 <= yy < L and 0 <= xx < L):
                        continue
                    if grid[yy, xx] == t and not seen[yy, xx]:
                        seen[yy, xx] = True
                        queue.append((yy, xx))
            sizes.append(n)
    return sorted(sizes)


@pytest.mark.parametrize("lat", LATTICES, ids=lambda lat: str(lat.parameters))
def test_observables_match_brute_force(lat):
    rng = np.random.default_rng(11)
    dy, dx = lat.offsets
    for _ in range(4):
        grid = random_grid(lat.L, rng)
        flat = grid.ravel().copy()
        # neighbour counts: numpy, kernel and counting one site at a time
        nA, nB = neighbour_counts(lat, grid)
        kA, kB = K.neighbour_counts(flat, lat.L, lat.periodic, dy, dx)
        for y in range(lat.L):
            for x in range(lat.L):
                nbrs = [grid[s] for s in ref.neighbours(lat, y, x)]
                assert nA[y, x] == nbrs.count(1) == kA[y * lat.L + x]
                assert nB[y, x] == nbrs.count(2) == kB[y * lat.L + x]
        # interface density
        unlike, pairs = brute_pairs(lat, grid)
        assert interface_density(lat, grid) == pytest.approx(unlike / pairs, abs=1e-15)
        ku, ko = K.interface_pairs(flat, kA, kB)
        assert (ku, ko) == (2 * unlike, 2 * pairs)  # the kernel counts ordered pairs
        # clusters and the segregation coefficient
        sizes = brute_clusters(lat, grid)
        assert sorted(cluster_sizes(lat, grid).tolist()) == sizes
        n_agents = int((grid > 0).sum())
        s = 2 * sum(n * n for n in sizes) / n_agents**2
        assert segregation_coefficient(lat, grid) == pytest.approx(s, abs=1e-15)
        assert K.cluster_sum_squares(flat, lat.L, lat.periodic) == sum(n * n for n in sizes)
        # unhappy fraction
        unhappy = [
            ref.counts_at(lat, grid, y, x, grid[y, x])
            for y in range(lat.L) for x in range(lat.L) if grid[y, x]
        ]
        frac = np.mean([not lat.is_happy(*c) for c in unhappy])
        assert unhappy_fraction(lat, grid) == pytest.approx(frac, abs=1e-15)
        assert K.unhappy_count(flat, kA, kB, lat.happy_table) == round(frac * n_agents)


def test_periodic_clusters_join_across_the_edges():
    grid = np.zeros((5, 5), dtype=np.int8)
    grid[2, 0] = grid[2, 4] = 1  # neighbours only through the wrap
    grid[0, 3] = grid[4, 3] = 2
    assert sorted(cluster_sizes(Lattice(5), grid).tolist()) == [2, 2]
    assert sorted(cluster_sizes(Lattice(5, boundary="free"), grid).tolist()) == [1, 1, 1, 1]


def test_free_edges_do_not_wrap():
    grid = np.zeros((5, 5), dtype=np.int8)
    grid[0, 0] = 1
    grid[4, 4] = 2
    grid[0, 4] = 2
    nA, nB = neighbour_counts(Lattice(5, boundary="free"), grid)
    assert nA.sum() == 3 and nB.sum() == 6  # corner sites have 3 neighbours
    assert np.isnan(interface_density(Lattice(5, boundary="free"), grid))  # no pair at all
    pA, pB = neighbour_counts(Lattice(5), grid)
    assert pA.sum() == 8 and pB.sum() == 16
    assert interface_density(Lattice(5), grid) == pytest.approx(2 / 3)  # 2 unlike of 3 pairs


def test_segregated_city_has_s_near_one_and_no_interface():
    grid = np.zeros((10, 10), dtype=np.int8)
    grid[:, :5] = 1
    grid[:, 5:] = 2
    grid[:, 0] = 0  # vacancies between the two types' blocks on the torus
    grid[:, 5] = 0
    lat = Lattice(10)
    assert interface_density(lat, grid) == 0
    assert segregation_coefficient(lat, grid) == pytest.approx(1.0)


@pytest.mark.parametrize(
    "lat",
    [Lattice(6, T=2), Lattice(6, rule="gauvin", T=0.3), Lattice(5, rule="gauvin", T=0.0,
                                                             boundary="free")],
    ids=["twin", "gauvin", "gauvin-free"],
)
def test_acceptable_vacancies_match_brute_force(lat):
    rng = np.random.default_rng(5)
    for _ in range(6):
        grid = random_grid(lat.L, rng, p=(0.2, 0.4, 0.4))
        W = acceptable_vacancies(lat, grid)
        for t, count in ((1, W.A), (2, W.B)):
            brute = sum(
                any(ref.would_accept(lat, grid, i, j) for i in zip(*np.nonzero(grid == t)))
                for j in zip(*np.nonzero(grid == 0))
            )
            assert count == brute
        assert W.frozen == ref.is_frozen(lat, grid)
        NA, NB = int((grid == 1).sum()), int((grid == 2).sum())
        nA, nB = K.neighbour_counts(grid.ravel().copy(), lat.L, lat.periodic, *lat.offsets)
        acc = K.acceptability_table(lat.happy_table, NA, NB, lat.uses_like)
        assert K.acceptable_counts(grid.ravel(), nA, nB, acc).tolist() == [W.A, W.B]
