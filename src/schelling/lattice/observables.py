"""Observables of a lattice city, from an L x L grid (0 vacant, 1 A, 2 B).

Readable NumPy versions; the simulation computes the same numbers in :mod:`._kernels` from the
neighbour counts it keeps, and the tests check the two against each other and against
brute-force loops.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SchellingError
from .definition import LatticeParams


def check_grid(lattice: LatticeParams, grid: np.ndarray) -> np.ndarray:
    """Validate a city: an L x L array of 0 (vacant), 1 (A) and 2 (B); returned as int8."""
    grid = np.asarray(grid)
    if grid.shape != (lattice.L, lattice.L):
        raise SchellingError(
            f"a city of this lattice is a {lattice.L} x {lattice.L} array; got shape {grid.shape}"
        )
    if grid.size and (grid.min() < 0 or grid.max() > 2):
        raise SchellingError("a city holds only 0 (vacant), 1 (type A) and 2 (type B)")
    return grid.astype(np.int8)


def _shifted(lattice: LatticeParams, mask: np.ndarray, dy: int, dx: int) -> np.ndarray:
    """out[y, x] = mask[y + dy, x + dx], wrapped (periodic) or 0 beyond a free edge."""
    if lattice.periodic:
        return np.roll(mask, shift=(-dy, -dx), axis=(0, 1))
    L = lattice.L
    out = np.zeros_like(mask)
    ys = slice(max(0, -dy), min(L, L - dy))
    xs = slice(max(0, -dx), min(L, L - dx))
    ys_src = slice(max(0, dy), min(L, L + dy))
    xs_src = slice(max(0, dx), min(L, L + dx))
    out[ys, xs] = mask[ys_src, xs_src]
    return out


def neighbour_counts(lattice: LatticeParams, grid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(nA, nB): the number of A and of B agents among the neighbours of every site."""
    grid = check_grid(lattice, grid)
    isA = (grid == 1).astype(np.int64)
    isB = (grid == 2).astype(np.int64)
    nA = np.zeros_like(isA)
    nB = np.zeros_like(isB)
    for dy, dx in zip(*lattice.offsets):
        nA += _shifted(lattice, isA, int(dy), int(dx))
        nB += _shifted(lattice, isB, int(dy), int(dx))
    return nA, nB


def interface_density(lattice: LatticeParams, grid: np.ndarray) -> float:
    """Interface density x: the fraction of occupied neighbour pairs whose agents differ.

    docs/conventions.md, "Lattice rules". Pairs are unordered pairs of sites that are neighbours
    (Moore by default), both occupied. NaN if there is no such pair.
    """
    grid = check_grid(lattice, grid)
    nA, nB = neighbour_counts(lattice, grid)
    isA, isB = grid == 1, grid == 2
    unlike = (nB * isA).sum() + (nA * isB).sum()
    occupied = ((nA + nB) * (isA | isB)).sum()
    return float(unlike / occupied) if occupied else float("nan")


def cluster_sizes(lattice: LatticeParams, grid: np.ndarray) -> np.ndarray:
    """Sizes of the like-type 4-connected clusters (across the edges if periodic)."""
    from scipy import ndimage  # imported here: it takes a while, and the engine needs it not

    grid = check_grid(lattice, grid)
    sizes: list[np.ndarray] = []
    four = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]])
    for t in (1, 2):
        labels, n = ndimage.label(grid == t, structure=four)
        if n == 0:
            continue
        parent = np.arange(n + 1)

        def find(a: int, parent: np.ndarray = parent) -> int:
            while parent[a] != a:
                parent[a] = parent[parent[a]]
                a = parent[a]
            return a

        if lattice.periodic:
            for u, v in zip(
                np.concatenate([labels[:, -1], labels[-1, :]]),
                np.concatenate([labels[:, 0], labels[0, :]]),
            ):
                if u and v:
                    ru, rv = find(int(u)), find(int(v))
                    if ru != rv:
                        parent[ru] = rv
        roots = np.array([find(int(k)) for k in range(n + 1)])
        counts = np.bincount(roots[labels[labels > 0]], minlength=n + 1)
        sizes.append(counts[counts > 0])
    return np.concatenate(sizes) if sizes else np.zeros(0, dtype=np.int64)


def segregation_coefficient(lattice: LatticeParams, grid: np.ndarray) -> float:
    """Gauvin, Vannimenus and Nadal's segregation coefficient.

    docs/conventions.md, "Lattice rules".

    ``s = 2 sum_c n_c^2 / N_agents^2`` over like-type 4-connected clusters c, with
    N_agents = L^2 (1 - rho) taken as the actual number of agents (it differs from
    L^2 (1 - rho) only by the rounding of the initial city). s = 1 for two clusters of N/2,
    about 2/N_agents when every agent is alone.
    """
    sizes = cluster_sizes(lattice, grid)
    n_agents = sizes.sum()
    if n_agents == 0:
        return float("nan")
    return float(2.0 * (sizes.astype(float) ** 2).sum() / float(n_agents) ** 2)


def unhappy_fraction(lattice: LatticeParams, grid: np.ndarray) -> float:
    """The fraction of agents for whom the rule's test of contentment fails where they stand
    (:attr:`Lattice.contentment_table`; NaN for a rule without one).

    twin: T or more unlike neighbours (the agent would not move into its own site);
    gauvin: unlike share of the occupied neighbours above T; classic: fewer like neighbours
    than wanted (share or count).
    """
    grid = check_grid(lattice, grid)
    if not lattice.has_contentment:
        return float("nan")
    nA, nB = neighbour_counts(lattice, grid)
    table = lattice.contentment_table
    isA, isB = grid == 1, grid == 2
    unhappy = (~table[0, nA[isA], nB[isA]].astype(bool)).sum()
    unhappy += (~table[1, nB[isB], nA[isB]].astype(bool)).sum()
    n = isA.sum() + isB.sum()
    return float(unhappy / n) if n else float("nan")


@dataclass(frozen=True)
class AcceptableVacancies:
    """Vacancies to which some agent of each type, among those that may leave, would move with
    a positive probability.

    The lattice analogue of Model A's W_A, W_B (as counts of sites). The city is frozen, no move is
    possible, iff both are 0.
    """

    A: int
    B: int

    @property
    def frozen(self) -> bool:
        return self.A == 0 and self.B == 0


def acceptable_vacancies(lattice: LatticeParams, grid: np.ndarray) -> AcceptableVacancies:
    """Count the vacancies to which some A agent and some B agent would move (NumPy).

    From the rule's tables (:meth:`schelling.rules.Rule.neighbourhood_tables`): an agent of type
    X at i moves to the vacancy j with a positive probability iff ``pair[X, k_i, k_j] > 0`` for
    the compositions of i and of j as the mover would see it (one like neighbour fewer when it
    stands next to j: its old site is then vacant). For a rule whose positive moves factorise,
    j counts iff some agent that may leave would take it: one that stands next to j (as many as
    j's X neighbours that may leave) or one that does not (all the others).
    """
    grid = check_grid(lattice, grid)
    tab = lattice.move_rule.neighbourhood_tables(lattice.n_neighbours)
    nA, nB = neighbour_counts(lattice, grid)
    positive = tab.pair > 0
    leaves = positive.any(axis=2)  # [X, k]: some move from composition k
    takes = positive.any(axis=1)  # [X, k']: some move into k'
    factorises = np.all(positive == (leaves[:, :, None] & takes[:, None, :]))
    vac = grid == 0
    out = []
    for X, (mine, other) in enumerate(((nA, nB), (nB, nA))):
        agents = grid == X + 1
        k_here = np.where(agents, tab.index[mine, other], 0)
        if factorises:
            may_leave = agents & leaves[X][k_here]
            n_leave = int(may_leave.sum())
            near = neighbour_counts(lattice, np.where(may_leave, 1, 0))[0]  # movers next to j
            far_ok = takes[X][tab.index[mine, other]] & (near < n_leave)
            near_ok = (mine >= 1) & takes[X][tab.index[np.maximum(mine - 1, 0), other]] & (near > 0)
            ok = vac & (far_ok | near_ok)
        else:
            if tab.destination_uses_like:
                raise SchellingError("this rule's positive moves do not factorise and depend on "
                                     "like neighbours: the lattice cannot use it")
            present = np.zeros(tab.n_compositions, dtype=bool)
            present[k_here[agents]] = True
            reachable = positive[X][present].any(axis=0)
            ok = vac & reachable[tab.index[mine, other]]
        out.append(int(ok.sum()))
    return AcceptableVacancies(A=out[0], B=out[1])
