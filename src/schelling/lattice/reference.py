"""Slow, readable pure-Python versions of the lattice kernels, for the tests.

They keep no incremental counts and read no table: every decision recounts the neighbours on
the grid and asks the rule itself (:meth:`schelling.rules.Rule.acceptance`), and the frozen
test after every move checks every (agent, vacancy) pair by brute force. They draw random
numbers exactly as :mod:`._kernels` does (``rng.random()``, an index below n is ``int(u * n)``,
one more draw only for a probability strictly between 0 and 1, in the same order), so fed a
generator in the same state they must give the same city, number for number.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .definition import LatticeParams


def neighbours(lattice: LatticeParams, y: int, x: int) -> list[tuple[int, int]]:
    """The neighbour sites of (y, x): wrapped if periodic, dropped beyond a free edge."""
    L = lattice.L
    out = []
    for dy, dx in zip(*lattice.offsets):
        yy, xx = y + int(dy), x + int(dx)
        if lattice.periodic:
            out.append((yy % L, xx % L))
        elif 0 <= yy < L and 0 <= xx < L:
            out.append((yy, xx))
    return out


def counts_at(lattice: LatticeParams, grid: np.ndarray, y: int, x: int, t: int,
              exclude: tuple[int, int] | None = None) -> tuple[int, int]:
    """(like, unlike) for an agent of type t at (y, x), not counting the site ``exclude``."""
    like = unlike = 0
    for yy, xx in neighbours(lattice, y, x):
        if (yy, xx) == exclude:
            continue
        g = grid[yy, xx]
        if g == t:
            like += 1
        elif g != 0:
            unlike += 1
    return like, unlike


def probability(lattice: LatticeParams, grid: np.ndarray, i: tuple[int, int],
                j: tuple[int, int]) -> float:
    """The probability that the agent at i moves to the vacancy j: the rule's, for the
    composition of i's neighbours and that of j's neighbours after the move (i vacant)."""
    t = int(grid[i])
    origin = counts_at(lattice, grid, i[0], i[1], t)
    destination = counts_at(lattice, grid, j[0], j[1], t, exclude=i)
    return lattice.move_rule.acceptance(t - 1, origin, destination)


def would_accept(lattice: LatticeParams, grid: np.ndarray, i: tuple[int, int],
                 j: tuple[int, int]) -> bool:
    """Would the agent at i move to the vacancy j with a positive probability?"""
    return probability(lattice, grid, i, j) > 0.0


def may_leave(lattice: LatticeParams, grid: np.ndarray, y: int, x: int) -> bool:
    """Sweep schedule: does the agent at (y, x) draw a vacancy when activated? Iff its origin
    factor is positive (a rule that does not factorise: iff some move from its composition
    has a positive probability)."""
    rule = lattice.move_rule
    t = int(grid[y, x])
    like, unlike = counts_at(lattice, grid, y, x, t)
    if rule.factorises:
        return rule.origin_factor(t - 1, like, unlike) > 0.0
    n = lattice.n_neighbours
    return any(rule.acceptance(t - 1, (like, unlike), (a, b)) > 0.0
               for a in range(n + 1) for b in range(n + 1 - a))


def is_frozen(lattice: LatticeParams, grid: np.ndarray) -> bool:
    """Does no (agent, vacancy) move have a positive probability? (all pairs, brute force)"""
    agents = list(zip(*np.nonzero(grid)))
    vacancies = list(zip(*np.nonzero(grid == 0)))
    return not any(would_accept(lattice, grid, i, j) for j in vacancies for i in agents)


def _accepts(p: float, rng: np.random.Generator) -> bool:
    """A move of probability p: no draw for 0 or 1, else one uniform below p."""
    if p <= 0.0:
        return False
    return p >= 1.0 or rng.random() < p


def _move(grid: np.ndarray, i: tuple[int, int], j: tuple[int, int]) -> None:
    grid[j] = grid[i]
    grid[i] = 0


@dataclass
class PairsResult:
    grid: np.ndarray
    accepted: int
    attempts: int
    frozen: bool


def run_pairs(lattice: LatticeParams, grid: np.ndarray, n_attempts: int,
              rng: np.random.Generator) -> PairsResult:
    """``n_attempts`` steps of the random-pair schedule (see ``_kernels.run_pairs``)."""
    grid = np.array(grid, dtype=np.int8)
    L = lattice.L
    n = L * L
    if is_frozen(lattice, grid):
        return PairsResult(grid, 0, 0, True)
    accepted = 0
    for a in range(n_attempts):
        i = divmod(int(rng.random() * n), L)
        j = divmod(int(rng.random() * n), L)
        if grid[i] == 0 or grid[j] != 0:
            continue
        if _accepts(probability(lattice, grid, i, j), rng):
            _move(grid, i, j)
            accepted += 1
            if is_frozen(lattice, grid):
                return PairsResult(grid, accepted, a + 1, True)
    return PairsResult(grid, accepted, n_attempts, False)


def is_unhappy(lattice: LatticeParams, grid: np.ndarray, y: int, x: int) -> bool:
    """Does the rule's test of contentment fail for the agent at (y, x)?"""
    t = int(grid[y, x])
    like, unlike = counts_at(lattice, grid, y, x, t)
    return not lattice.is_happy(like, unlike, t - 1)


@dataclass
class SweepsResult:
    grid: np.ndarray
    moves: list[int]
    frozen: bool


def run_sweeps(lattice: LatticeParams, grid: np.ndarray, n_sweeps: int,
               rng: np.random.Generator) -> SweepsResult:
    """``n_sweeps`` sweeps of the sweep schedule (see ``_kernels.run_sweeps``).

    Agents are numbered by their site in the initial city (row-major order), vacancies listed
    likewise; both lists evolve as in the kernel. Stops, frozen, when no move is possible
    (checked by brute force at the start and after every sweep).
    """
    grid = np.array(grid, dtype=np.int8)
    L = lattice.L
    flat = grid.ravel()
    pos = [int(s) for s in np.flatnonzero(flat != 0)]
    empties = [int(s) for s in np.flatnonzero(flat == 0)]
    order = list(range(len(pos)))
    moves: list[int] = []
    if is_frozen(lattice, grid):
        return SweepsResult(grid, moves, True)
    for _ in range(n_sweeps):
        for k in range(len(order) - 1, 0, -1):  # Fisher-Yates
            r = int(rng.random() * (k + 1))
            order[k], order[r] = order[r], order[k]
        m = 0
        for agent in order:
            i = divmod(pos[agent], L)
            if not may_leave(lattice, grid, *i):
                continue
            e_idx = int(rng.random() * len(empties))
            e = empties[e_idx]
            if _accepts(probability(lattice, grid, i, divmod(e, L)), rng):
                _move(grid, i, divmod(e, L))
                empties[e_idx] = pos[agent]
                pos[agent] = e
                m += 1
        moves.append(m)
        if is_frozen(lattice, grid):
            return SweepsResult(grid, moves, True)
    return SweepsResult(grid, moves, False)
