"""The twin rule on other neighbourhood graphs: the control that tells why the twin lattice
jams at a different density from Model A.

The twin lattice and Model A share everything but the shape of the neighbourhoods: an agent
may move to any vacancy of the city, and it moves iff fewer than T = 3 agents of the other
type stand among the destination's 8 neighbours. In Model A the neighbours of a residence are
the other 8 residences of its patch: the city is cut into disjoint, closed groups of 9 in
which everyone neighbours everyone. On the lattice they are the 8 Moore neighbours: every
site has its own block of 9, overlapping its neighbours' blocks. Running the same rule on

- ``"blocks"``: the L x L lattice cut into 3 x 3 tiles, neighbours = the rest of one's tile
  (this *is* Model A with N = L^2 / 9 patches of K = 9);
- ``"moore"``: the Moore lattice with periodic edges (the twin lattice);
- ``"rewired"``: the Moore lattice with a fraction of its edges rewired at random by degree-
  preserving double-edge swaps (8 neighbours each, fewer shared);
- ``"random"``: a random 8-regular graph (neighbourhoods share almost nothing)

orders the geometries by how closed a neighbourhood is, measured by its clustering
coefficient C (the share of pairs of a site's neighbours that are neighbours themselves:
1 for blocks, 3/7 for Moore, about 7/n for a random graph), and measures the jamming point
of each (:mod:`schelling.studies.lattice_jamming`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import SchellingError
from ..seeds import SeedLike, resolve_seed
from ..validation import check_rho
from . import _graph_kernels as GK

GRAPHS: tuple[str, ...] = ("blocks", "moore", "rewired", "random")


@dataclass(frozen=True)
class NeighbourGraph:
    """A symmetric graph of n sites with k neighbours each: ``nb[s]`` lists s's neighbours."""

    name: str
    nb: np.ndarray

    def __post_init__(self) -> None:
        nb = self.nb
        if nb.ndim != 2 or nb.dtype != np.int64:
            raise SchellingError("nb must be an (n, k) int64 array")
        n = nb.shape[0]
        if nb.size and (nb.min() < 0 or nb.max() >= n):
            raise SchellingError("neighbour indices must lie in 0..n-1")
        if np.any(nb == np.arange(n)[:, None]):
            raise SchellingError("a site may not be its own neighbour")
        srt = np.sort(nb, axis=1)
        if np.any(srt[:, 1:] == srt[:, :-1]):
            raise SchellingError("a neighbour may be listed only once")
        edges = set(zip(np.repeat(np.arange(n), nb.shape[1]).tolist(), nb.ravel().tolist()))
        if any((b, a) not in edges for a, b in edges):
            raise SchellingError("the neighbourhood graph must be symmetric")

    @property
    def n_sites(self) -> int:
        return int(self.nb.shape[0])

    @property
    def degree(self) -> int:
        return int(self.nb.shape[1])

    def clustering(self) -> float:
        """Mean clustering coefficient: over sites, the share of pairs of neighbours that are
        neighbours of each other."""
        k = self.degree
        neighbour_sets = [set(row) for row in self.nb.tolist()]
        total = 0
        for row in self.nb.tolist():
            total += sum(len(neighbour_sets[u].intersection(row)) for u in row) // 2
        return total / (self.n_sites * k * (k - 1) / 2)


def moore_graph(L: int) -> NeighbourGraph:
    """The L x L Moore lattice with periodic edges (L >= 3)."""
    _check_L(L, 3)
    idx = np.arange(L * L).reshape(L, L)
    cols = [np.roll(idx, (-dy, -dx), axis=(0, 1)).ravel()
            for dy in (-1, 0, 1) for dx in (-1, 0, 1) if (dy, dx) != (0, 0)]
    return NeighbourGraph("moore", np.stack(cols, axis=1).astype(np.int64))


def block_graph(L: int) -> NeighbourGraph:
    """The L x L lattice cut into 3 x 3 tiles; a site's neighbours are the other 8 of its tile
    (Model A's patches of K = 9; L a multiple of 3)."""
    _check_L(L, 3)
    if L % 3:
        raise SchellingError(f"blocks of 3 x 3 need L to be a multiple of 3; got L={L}")
    y, x = np.divmod(np.arange(L * L), L)
    by, bx = (y // 3) * 3, (x // 3) * 3
    members = np.stack([(by + a) * L + bx + b for a in range(3) for b in range(3)], axis=1)
    nb = np.array([row[row != s] for s, row in enumerate(members)], dtype=np.int64)
    return NeighbourGraph("blocks", nb)


def _check_L(L: Any, low: int) -> None:
    if isinstance(L, bool) or not isinstance(L, int | np.integer) or L < low:
        raise SchellingError(f"L must be an integer of at least {low}; got L={L!r}")


def _edges_to_table(n: int, edges: list[tuple[int, int]], k: int) -> np.ndarray:
    nb = [[] for _ in range(n)]
    for a, b in edges:
        nb[a].append(b)
        nb[b].append(a)
    if any(len(row) != k for row in nb):
        raise SchellingError("the rewiring lost the regular degree (internal error)")
    return np.array(nb, dtype=np.int64)


def _swap_edges(edges: list[tuple[int, int]], n_swaps: int, rng: np.random.Generator,
                bad: set[int] | None = None) -> list[tuple[int, int]]:
    """Degree-preserving double-edge swaps: (a, b), (c, d) -> (a, d), (c, b), refused if they
    would make a self-loop or a repeated edge. With ``bad`` (indices of edges that are
    self-loops or repeats), swap those until none is left; else make ``n_swaps`` swaps."""
    edges = list(edges)
    present: dict[tuple[int, int], int] = {}
    for a, b in edges:
        key = (min(a, b), max(a, b))
        present[key] = present.get(key, 0) + 1

    def drop(e: tuple[int, int]) -> None:
        key = (min(e), max(e))
        present[key] -= 1
        if not present[key]:
            del present[key]

    def ok(e: tuple[int, int]) -> bool:
        return e[0] != e[1] and (min(e), max(e)) not in present

    todo = sorted(bad) if bad is not None else None
    done = 0
    tries = 0
    while (todo if todo is not None else done < n_swaps):
        tries += 1
        if tries > 100 * (len(edges) + n_swaps) + 10_000:
            raise SchellingError("could not rewire the graph (too few edges to swap)")
        p = todo[-1] if todo is not None else int(rng.integers(len(edges)))
        q = int(rng.integers(len(edges)))
        if p == q:
            continue
        (a, b), (c, d) = edges[p], edges[q]
        if rng.random() < 0.5:
            c, d = d, c
        drop(edges[p])
        drop(edges[q])
        e1, e2 = (a, d), (c, b)
        if ok(e1) and ok(e2) and (min(e1), max(e1)) != (min(e2), max(e2)):
            edges[p], edges[q] = e1, e2
            for e in (e1, e2):
                present[(min(e), max(e))] = 1
            if todo is not None:
                todo.pop()
                if q in todo:
                    todo.remove(q)
            done += 1
        else:
            for e in (edges[p], edges[q]):
                key = (min(e), max(e))
                present[key] = present.get(key, 0) + 1
    return edges


def random_regular_graph(n: int, k: int = 8, seed: SeedLike | np.random.Generator = None
                         ) -> NeighbourGraph:
    """A random simple k-regular graph on n sites (k even): the union of k/2 random
    permutation cycles, then double-edge swaps until no self-loop or repeated edge is left."""
    if k % 2 or k < 2 or n <= k:
        raise SchellingError(f"need an even k >= 2 and n > k; got n={n}, k={k}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(
        resolve_seed(seed))
    edges = []
    for _ in range(k // 2):
        perm = rng.permutation(n)
        edges += [(int(s), int(perm[s])) for s in range(n)]
    seen: set[tuple[int, int]] = set()
    bad = set()
    for idx, (a, b) in enumerate(edges):
        key = (min(a, b), max(a, b))
        if a == b or key in seen:
            bad.add(idx)
        seen.add(key)
    edges = _swap_edges(edges, 0, rng, bad=bad)
    return NeighbourGraph("random", _edges_to_table(n, edges, k))


def rewired_graph(L: int, fraction: float, seed: SeedLike | np.random.Generator = None
                  ) -> NeighbourGraph:
    """The periodic Moore lattice with ``fraction`` x (number of edges) double-edge swaps."""
    if not 0.0 <= fraction:
        raise SchellingError(f"the rewired fraction must be non-negative; got {fraction}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(
        resolve_seed(seed))
    moore = moore_graph(L)
    edges = [(int(a), int(b)) for a, row in enumerate(moore.nb) for b in row if a < b]
    edges = _swap_edges(edges, round(fraction * len(edges)), rng)
    return NeighbourGraph("rewired", _edges_to_table(L * L, edges, 8))


def check_graph(name: str, L: int, rewire: float = 0.0) -> None:
    """Refuse a bad graph name, size or rewired fraction (cheaply, without building it)."""
    if name not in GRAPHS:
        raise SchellingError(f"graph must be one of {', '.join(GRAPHS)}; got {name!r}")
    _check_L(L, 3)
    if name == "blocks" and L % 3:
        raise SchellingError(f"blocks of 3 x 3 need L to be a multiple of 3; got L={L}")
    if not (isinstance(rewire, int | float) and 0.0 <= rewire <= 10.0):
        raise SchellingError(f"rewire (double-edge swaps per edge) must lie in [0, 10]; "
                             f"got {rewire!r}")


def make_graph(name: str, L: int, *, rewire: float = 0.0,
               seed: SeedLike | np.random.Generator = None) -> NeighbourGraph:
    """The graph called ``name`` (one of :data:`GRAPHS`) on L x L sites."""
    check_graph(name, L, rewire)
    if name == "blocks":
        return block_graph(L)
    if name == "moore":
        return moore_graph(L)
    if name == "rewired":
        return rewired_graph(L, rewire, seed)
    return random_regular_graph(L * L, 8, seed)


# ---- running the twin rule on a graph ----------------------------------------------------


def interface_density(graph: NeighbourGraph, grid: np.ndarray) -> float:
    """The fraction of occupied neighbour pairs whose agents differ (NaN if none)."""
    a = grid[:, None]
    b = grid[graph.nb]
    occupied = (a != 0) & (b != 0)
    pairs = int(occupied.sum())
    return float(((a != b) & occupied).sum() / pairs) if pairs else math.nan


@dataclass(frozen=True)
class GraphRun:
    """One run of the twin rule on a graph: did it freeze (and when), and x over time."""

    frozen: bool
    t_frozen: float
    t: np.ndarray
    x: np.ndarray
    final: np.ndarray


def simulate_twin(graph: NeighbourGraph, rho: float, t_max: float, *, T: int = 3,
                  record_every: float = 10.0, seed: SeedLike | np.random.Generator = None
                  ) -> GraphRun:
    """The twin rule (Model A's rule) on ``graph`` from a random city of vacancy density rho:
    round((1 - rho)/2 n) agents of each type placed uniformly, then t_max units of n steps
    (site i then site j drawn uniformly; see :func:`._graph_kernels.run_twin`), x recorded
    every ``record_every``; stops when the city freezes."""
    rho = check_rho(rho)
    if isinstance(T, bool) or not isinstance(T, int | np.integer) or not 1 <= T <= graph.degree:
        raise SchellingError(f"T must be an integer from 1 to {graph.degree}; got T={T!r}")
    if not t_max > 0 or not 0 < record_every <= t_max:
        raise SchellingError("need t_max > 0 and 0 < record_every <= t_max")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(
        resolve_seed(seed))
    n = graph.n_sites
    grid = random_city(n, rho, rng)
    nA, nB = GK.neighbour_counts(grid, graph.nb)
    W = GK.acceptable(grid, nA, nB, T)
    NA = NB = int((grid == 1).sum())
    times = [0.0]
    xs = [interface_density(graph, grid)]
    frozen, t_frozen, done = False, math.nan, 0
    n_chunks = math.ceil(t_max / record_every - 1e-9)
    for c in range(1, n_chunks + 1):
        target = round(min(c * record_every, t_max) * n)
        _, steps, frozen = GK.run_twin(grid, graph.nb, nA, nB, W, NA, NB, T, target - done, rng)
        if frozen:
            t_frozen = (done + steps) / n
            times.append(t_frozen)
            xs.append(interface_density(graph, grid))
            break
        done = target
        times.append(target / n)
        xs.append(interface_density(graph, grid))
    return GraphRun(frozen=frozen, t_frozen=t_frozen, t=np.array(times), x=np.array(xs),
                    final=grid)


def random_city(n: int, rho: float, rng: np.random.Generator) -> np.ndarray:
    """round((1 - rho)/2 n) agents of each type on n sites, uniformly (the lattice's rule)."""
    m = round((1.0 - rho) / 2.0 * n)
    if m < 1 or 2 * m >= n:
        raise SchellingError(f"rho={rho} leaves no agent or no vacancy on {n} sites")
    grid = np.zeros(n, dtype=np.int8)
    sites = rng.permutation(n)
    grid[sites[:m]] = 1
    grid[sites[m:2 * m]] = 2
    return grid


def reference_steps(graph: NeighbourGraph, grid: np.ndarray, T: int, n_attempts: int,
                    rng: np.random.Generator) -> tuple[int, bool]:
    """Plain-Python twin steps with the kernel's draws, recounting from scratch (slow; for the
    tests). Changes ``grid`` in place; returns (attempts_done, frozen)."""
    n = graph.n_sites
    NA, NB = int((grid == 1).sum()), int((grid == 2).sum())

    def frozen_now() -> bool:
        vac = grid == 0
        nA = (grid[graph.nb] == 1).sum(axis=1)
        nB = (grid[graph.nb] == 2).sum(axis=1)
        return (NA == 0 or not np.any(vac & (nB < T))) and (NB == 0 or not np.any(vac & (nA < T)))

    if frozen_now():
        return 0, True
    for att in range(n_attempts):
        i = int(rng.random() * n)
        j = int(rng.random() * n)
        if grid[i] == 0 or grid[j] != 0:
            continue
        other = 3 - grid[i]
        if int((grid[graph.nb[j]] == other).sum()) >= T:
            continue
        grid[j], grid[i] = grid[i], 0
        if frozen_now():
            return att + 1, True
    return n_attempts, False
