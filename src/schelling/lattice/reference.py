"""Slow, readable pure-Python versions of the lattice kernels, for the tests.

They keep no incremental counts: every decision recounts the neighbours on the grid, and the
frozen test after every move checks every (agent type, vacancy) pair by brute force. They draw
random numbers exactly as :mod:`._kernels` does (``rng.random()``, an index below n is
``int(u * n)``, in the same order), so fed a generator in the same state they must give the same
city, number for number.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import Lattice


def neighbours(lattice: Lattice, y: int, x: int) -> list[tuple[int, int]]:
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


def counts_at(lattice: Lattice, grid: np.ndarray, y: int, x: int, t: int,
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


def would_accept(lattice: Lattice, grid: np.ndarray, i: tuple[int, int],
                 j: tuple[int, int]) -> bool:
    """Random-pair rules: would the agent at i move to the vacancy j?

    The counts are those the mover would have at j: its old site i is vacant after the move.
    (For the twin rule this changes nothing: the mover is never "other".)
    """
    t = int(grid[i])
    like, unlike = counts_at(lattice, grid, j[0], j[1], t, exclude=i)
    return lattice.is_happy(like, unlike)


def is_frozen(lattice: Lattice, grid: np.ndarray) -> bool:
    """Random-pair rules: is no (agent, vacancy) move acceptable? (all pairs, brute force)"""
    agents = list(zip(*np.nonzero(grid)))
    vacancies = list(zip(*np.nonzero(grid == 0)))
    for t in (1, 2):
        for j in vacancies:
            for i in agents:
                if grid[i] == t and would_accept(lattice, grid, i, j):
                    return False
    return True


@dataclass
class PairsResult:
    grid: np.ndarray
    accepted: int
    attempts: int
    frozen: bool


def run_pairs(lattice: Lattice, grid: np.ndarray, n_attempts: int,
              rng: np.random.Generator) -> PairsResult:
    """``n_attempts`` steps of the twin or gauvin rule (see ``_kernels.run_pairs``)."""
    grid = np.array(grid, dtype=np.int8)
    L = lattice.L
    n = L * L
    if is_frozen(lattice, grid):
        return PairsResult(grid, 0, 0, True)
    accepted = 0
    for a in range(n_attempts):
        i = int(rng.random() * n)
        j = int(rng.random() * n)
        yi, xi = divmod(i, L)
        yj, xj = divmod(j, L)
        if grid[yi, xi] == 0 or grid[yj, xj] != 0:
            continue
        if would_accept(lattice, grid, (yi, xi), (yj, xj)):
            grid[yj, xj] = grid[yi, xi]
            grid[yi, xi] = 0
            accepted += 1
            if is_frozen(lattice, grid):
                return PairsResult(grid, accepted, a + 1, True)
    return PairsResult(grid, accepted, n_attempts, False)


def is_unhappy(lattice: Lattice, grid: np.ndarray, y: int, x: int) -> bool:
    """Classic rule: is the agent at (y, x) unhappy where it stands?"""
    like, unlike = counts_at(lattice, grid, y, x, int(grid[y, x]))
    return not lattice.is_happy(like, unlike)


@dataclass
class SweepsResult:
    grid: np.ndarray
    moves: list[int]
    frozen: bool


def run_sweeps(lattice: Lattice, grid: np.ndarray, n_sweeps: int,
               rng: np.random.Generator) -> SweepsResult:
    """``n_sweeps`` sweeps of the classic rule (see ``_kernels.run_sweeps``).

    Agents are numbered by their site in the initial city (row-major order), vacancies listed
    likewise; both lists evolve as in the kernel. Stops, frozen, when no agent is unhappy (checked
    by brute force at the start and after every sweep).
    """
    grid = np.array(grid, dtype=np.int8)
    L = lattice.L
    flat = grid.ravel()
    pos = [int(s) for s in np.flatnonzero(flat != 0)]
    empties = [int(s) for s in np.flatnonzero(flat == 0)]
    order = list(range(len(pos)))
    moves: list[int] = []

    def none_unhappy() -> bool:
        return not any(is_unhappy(lattice, grid, *divmod(p, L)) for p in pos)

    if none_unhappy():
        return SweepsResult(grid, moves, True)
    for _ in range(n_sweeps):
        for k in range(len(order) - 1, 0, -1):  # Fisher-Yates
            r = int(rng.random() * (k + 1))
            order[k], order[r] = order[r], order[k]
        m = 0
        for agent in order:
            y, x = divmod(pos[agent], L)
            if is_unhappy(lattice, grid, y, x):
                e_idx = int(rng.random() * len(empties))
                e = empties[e_idx]
                grid[divmod(e, L)] = grid[y, x]
                grid[y, x] = 0
                empties[e_idx] = pos[agent]
                pos[agent] = e
                m += 1
        moves.append(m)
        if none_unhappy():
            return SweepsResult(grid, moves, True)
    return SweepsResult(grid, moves, False)
