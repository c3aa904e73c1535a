"""Each preset accepts and refuses the right moves on hand-made configurations."""

import numpy as np
import pytest

from schelling.lattice import Lattice, acceptable_vacancies
from schelling.lattice import _kernels as K
from schelling.lattice import reference as ref

O, A, B = 0, 1, 2


def decide(lat, grid, i, j):
    """The kernel's decision for the step (i, j), checked against the reference's."""
    flat = np.asarray(grid, dtype=np.int8).ravel().copy()
    nA, nB = K.neighbour_counts(flat, lat.L, lat.periodic, *lat.offsets)
    L = lat.L
    out = bool(K.decide(flat, nA, nB, i[0] * L + i[1], j[0] * L + j[1], L, lat.periodic,
                        lat.radius, lat.neighbourhood == "moore", lat.happy_table, lat.uses_like))
    if grid[i] != 0 and grid[j] == 0:
        assert out == ref.would_accept(lat, np.asarray(grid), i, j)
    return out


def empty(L=5):
    return np.zeros((L, L), dtype=np.int8)


def test_twin_counts_other_type_among_the_destination_block():
    lat = Lattice(5, T=3)
    g = empty()
    g[0, 0] = A  # the mover, not next to the destination (2, 2)
    g[1, 1] = g[1, 2] = B
    assert decide(lat, g, (0, 0), (2, 2))  # 2 B < T = 3
    g[1, 3] = B
    assert not decide(lat, g, (0, 0), (2, 2))  # 3 B: refused
    g[1, 3] = O
    g[3, 1] = g[3, 2] = g[3, 3] = g[2, 1] = A  # own type plays no part
    assert decide(lat, g, (0, 0), (2, 2))
    g[4, 4] = B  # a B mover: the destination holds 4 A, 4 >= 3
    assert not decide(lat, g, (4, 4), (2, 2))


def test_twin_mover_next_to_its_destination_is_never_other():
    lat = Lattice(5, T=3)
    g = empty()
    g[2, 1] = A  # the mover stands next to the destination (2, 2)
    g[1, 1] = g[1, 2] = B
    assert decide(lat, g, (2, 1), (2, 2))  # 2 B among the 8 neighbours; the mover is not other
    g[3, 3] = B
    assert not decide(lat, g, (2, 1), (2, 2))
    # its own satisfaction where it stands plays no part: surround the origin with B
    g2 = empty()
    g2[2, 1] = A
    g2[1, 0] = g2[2, 0] = g2[3, 0] = B
    assert not lat.is_happy(0, 3)  # unhappy where it stands (3 B >= T)
    assert decide(lat, g2, (2, 1), (2, 2))  # no B among the 8 neighbours of (2, 2)
    g2[1, 3] = g2[2, 3] = g2[3, 3] = B
    assert not decide(lat, g2, (2, 1), (2, 2))


def test_twin_refuses_non_moves():
    lat = Lattice(5)
    g = empty()
    g[0, 0] = A
    g[4, 4] = B
    assert not decide(lat, g, (1, 1), (2, 2))  # the first site is vacant
    assert not decide(lat, g, (0, 0), (4, 4))  # the second is occupied


def test_twin_free_edges_do_not_wrap():
    g = empty()
    g[0, 2] = A
    g[4, 0] = g[4, 1] = g[4, 2] = B  # next to (0, 1) only through the wrap
    assert not decide(Lattice(5, T=3), g, (0, 2), (0, 1))
    assert decide(Lattice(5, T=3, boundary="free"), g, (0, 2), (0, 1))


def test_gauvin_mover_leaves_its_old_site_vacant():
    lat = Lattice(5, rule="gauvin", T=0.5)
    g = empty()
    g[2, 1] = A  # next to the destination (2, 2)
    g[0, 0] = A  # not next to it
    g[2, 3] = B
    # (2,1) moving: at (2,2) its only occupied neighbour would be B: share 1 > 1/2
    assert not decide(lat, g, (2, 1), (2, 2))
    # (0,0) moving: at (2,2) it would have A at (2,1) and B at (2,3): share 1/2 <= 1/2
    assert decide(lat, g, (0, 0), (2, 2))
    # no occupied neighbour once moved: satisfied
    g2 = empty()
    g2[2, 1] = A
    g2[0, 4] = B
    assert decide(lat, g2, (2, 1), (2, 2))


def test_gauvin_frozen_count_knows_when_every_like_agent_is_adjacent():
    lat = Lattice(5, rule="gauvin", T=0.5)
    g = empty()
    g[2, 1] = A  # the only A agent
    g[2, 3] = B  # the only B agent
    W = acceptable_vacancies(lat, g)
    brute = sum(ref.would_accept(lat, g, (2, 1), j) for j in zip(*np.nonzero(g == 0)))
    assert W.A == brute
    # vacancy (2,2) would be counted for A if the mover were not excluded
    lonely = [j for j in zip(*np.nonzero(g == 0)) if not ref.would_accept(lat, g, (2, 1), j)]
    assert (2, 2) in lonely


def test_gauvin_share_threshold_is_non_strict():
    lat = Lattice(5, rule="gauvin", T=0.25)
    g = empty()
    g[0, 0] = A
    g[1, 1] = g[1, 2] = g[1, 3] = A
    g[3, 3] = B  # at (2,2): 3 A and 1 B, share 1/4 <= 1/4
    assert decide(lat, g, (0, 0), (2, 2))
    g[3, 2] = B  # 2 of 5
    assert not decide(lat, g, (0, 0), (2, 2))


def one_unhappy_city():
    """All A but two adjacent B at (0,0), (0,1), a lone B at (2,2), one vacancy at (4,4)."""
    g = np.full((5, 5), A, dtype=np.int8)
    g[0, 0] = g[0, 1] = B
    g[2, 2] = B
    g[4, 4] = O
    return g


def sweep(lat, grid, n, seed=0):
    return ref.run_sweeps(lat, grid, n, np.random.default_rng(seed))


def test_classic_count_rule_moves_the_unhappy_agent_only():
    lat = Lattice(5, rule="classic", wanted_count=1)
    g = one_unhappy_city()
    assert ref.is_unhappy(lat, g, 2, 2)
    assert not any(ref.is_unhappy(lat, g, y, x) for y in range(5) for x in range(5)
                   if g[y, x] and (y, x) != (2, 2))
    r = sweep(lat, g, 5)
    # periodic: at (4,4) the B touches (0,0) through the corner, so it is happy: frozen
    assert r.moves == [1] and r.frozen
    assert r.grid[4, 4] == B and r.grid[2, 2] == O


def test_classic_free_edges_keep_the_lone_agent_moving():
    lat = Lattice(5, rule="classic", wanted_count=1, boundary="free")
    r = sweep(lat, one_unhappy_city(), 5)
    assert r.moves == [1, 1, 1, 1, 1] and not r.frozen
    assert r.grid[2, 2] == O and r.grid[4, 4] == B  # an odd number of moves


@pytest.mark.parametrize("seed", [0, 1])
def test_classic_kernel_on_the_hand_made_city(seed):
    for boundary, moves in (("periodic", [1]), ("free", [1, 1, 1])):
        lat = Lattice(5, rule="classic", wanted_count=1, boundary=boundary)
        flat = one_unhappy_city().ravel().copy()
        nA, nB = K.neighbour_counts(flat, 5, lat.periodic, *lat.offsets)
        pos = np.flatnonzero(flat).astype(np.int64)
        empties = np.flatnonzero(flat == 0).astype(np.int64)
        out = np.zeros(3, dtype=np.int64)
        U = np.array([1])
        done, frozen = K.run_sweeps(flat, nA, nB, pos, np.arange(pos.size), empties, U, 5,
                                    lat.periodic, *lat.offsets, lat.radius, lat.happy_table, 3,
                                    np.random.default_rng(seed), out)
        assert out[:done].tolist() == moves and frozen == (boundary == "periodic")


def test_classic_share_rule():
    lat = Lattice(5, rule="classic", wanted_share=0.5)
    g = empty()
    g[2, 2] = A
    g[1, 1] = g[1, 2] = B
    g[3, 3] = A  # 1 like of 3 occupied: 1/3 < 1/2
    assert ref.is_unhappy(lat, g, 2, 2)
    g[3, 2] = A  # 2 of 4
    assert not ref.is_unhappy(lat, g, 2, 2)
    g2 = empty()
    g2[2, 2] = A
    assert not ref.is_unhappy(lat, g2, 2, 2)  # no neighbour: happy (NetLogo)
