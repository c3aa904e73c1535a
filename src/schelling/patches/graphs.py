"""Graphs of patches for Model B: built-ins by spec string, networkx and libpysal graphs,
adjacency lists and files, stored as CSR arrays (numpy only).

A :class:`Graph` holds the undirected simple graph as ``indptr``/``indices`` (row ``i`` lists
the neighbours of patch ``i``), node positions for drawing, optional polygons (maps), the
capacities ``c_i`` (patch ``i`` has ``K_i = c_i K`` residences) and the spec it came from.

Neighbour order (the order of the hop channels in the exact engine) is canonical: row ``i``
lists its neighbours ``j`` by increasing ``(i - j) mod n``. On the cycle ``0-1-...-(n-1)-0``
that is ``(i-1, i+1)``, the ring engine's order, so the cycle draws its random numbers exactly
as :class:`schelling.ring.Ring` does.

Built-in specs: ``ring:N``, ``path:N``, ``square:NxM``, ``moore:NxM``, ``triangular:NxM``,
``hexagonal:NxM`` (tori; ``square-free:NxM`` and ``moore-free:NxM`` with free edges),
``petersen``, ``file:PATH`` (an edge list, or GraphML read with networkx) and ``chicago``
(Chicago's 77 community areas, queen contiguity, from libpysal's shipped example).
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SchellingError

MAPS_HINT = "install the maps extra: pip install 'schelling[maps]'"
GRAPHS_HINT = "install the graphs extra: pip install 'schelling[graphs]'"
#: Most patches a graph may have (the engine keeps a few arrays per patch and per edge).
MAX_PATCHES = 10**6


@dataclass(frozen=True, eq=False)
class Graph:
    """An undirected simple connected graph of patches, in CSR form, with capacities.

    ``indptr``/``indices``: neighbours of patch ``i`` are ``indices[indptr[i]:indptr[i+1]]``.
    ``capacity``: ``c_i`` (patch ``i`` has ``K_i = c_i K`` residences). ``positions``: an
    (n, 2) array for drawing (lattice coordinates, map centroids) or None. ``polygons``: per
    patch a list of rings ((m, 2) arrays) for maps, else None. ``attributes``: per-node
    numeric attributes (a map's table, GraphML node data), usable as ``capacity=NAME``.
    """

    indptr: np.ndarray
    indices: np.ndarray
    spec: str
    labels: tuple[str, ...]
    capacity: np.ndarray
    positions: np.ndarray | None = None
    polygons: list[list[np.ndarray]] | None = None
    attributes: Mapping[str, np.ndarray] = field(default_factory=dict)

    @property
    def n(self) -> int:
        """The number of patches."""
        return int(self.indptr.shape[0] - 1)

    @property
    def degree(self) -> np.ndarray:
        return np.diff(self.indptr)

    @property
    def n_edges(self) -> int:
        return int(self.indices.shape[0] // 2)

    def neighbours(self, i: int) -> np.ndarray:
        return self.indices[self.indptr[i]:self.indptr[i + 1]]

    @property
    def regular(self) -> bool:
        d = self.degree
        return bool(np.all(d == d[0]))

    @property
    def equal_capacities(self) -> bool:
        return bool(np.all(self.capacity == self.capacity[0]))

    @property
    def bipartite(self) -> bool:
        """True iff the patches 2-colour, i.e. the random-walk operator has eigenvalue -1."""
        return two_colouring(self.indptr, self.indices) is not None

    def adjacency(self):
        """The adjacency matrix as a scipy CSR matrix."""
        from scipy.sparse import csr_matrix

        data = np.ones(self.indices.shape[0])
        return csr_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))

    def edges(self) -> np.ndarray:
        """Each undirected edge once, as an (m, 2) array with i < j."""
        rows = np.repeat(np.arange(self.n), self.degree)
        keep = rows < self.indices
        return np.column_stack([rows[keep], self.indices[keep]])

    def with_capacity(self, capacity: Any) -> Graph:
        """The same graph with other capacities (a list, a file path or an attribute name)."""
        return Graph(self.indptr, self.indices, self.spec, self.labels,
                     parse_capacity(capacity, self.n, self.attributes), self.positions,
                     self.polygons, self.attributes)

    def summary(self) -> dict[str, Any]:
        """Plain data describing the graph (for provenance and the command line)."""
        d = self.degree
        return {"spec": self.spec, "n_patches": self.n, "n_edges": self.n_edges,
                "degree_min": int(d.min()), "degree_max": int(d.max()),
                "regular": self.regular, "bipartite": self.bipartite,
                "equal_capacities": self.equal_capacities,
                "capacity_min": float(self.capacity.min()),
                "capacity_max": float(self.capacity.max())}


# ---------------------------------------------------------------------------------------
# CSR from an edge list, with the checks every graph passes
# ---------------------------------------------------------------------------------------
def two_colouring(indptr: np.ndarray, indices: np.ndarray) -> np.ndarray | None:
    """A 0/1 colour per patch with no edge inside a colour, or None if the graph has an odd
    cycle (breadth-first search)."""
    n = indptr.shape[0] - 1
    colour = np.full(n, -1, dtype=np.int64)
    for root in range(n):
        if colour[root] >= 0:
            continue
        colour[root] = 0
        frontier = np.array([root])
        while frontier.size:
            nbr_lists = [indices[indptr[i]:indptr[i + 1]] for i in frontier]
            owners = np.repeat(frontier, [len(x) for x in nbr_lists])
            nbrs = np.concatenate(nbr_lists) if nbr_lists else np.array([], np.int64)
            if np.any(colour[nbrs] == colour[owners]):
                return None
            fresh = nbrs[colour[nbrs] < 0]
            fresh, first = np.unique(fresh, return_index=True)
            colour[fresh] = 1 - colour[owners[colour[nbrs] < 0][first]]
            frontier = fresh
    return colour


def _components(indptr: np.ndarray, indices: np.ndarray) -> int:
    n = indptr.shape[0] - 1
    seen = np.zeros(n, dtype=bool)
    count = 0
    for root in range(n):
        if seen[root]:
            continue
        count += 1
        seen[root] = True
        frontier = np.array([root])
        while frontier.size:
            nbrs = np.concatenate([indices[indptr[i]:indptr[i + 1]] for i in frontier])
            fresh = np.unique(nbrs[~seen[nbrs]])
            seen[fresh] = True
            frontier = fresh
    return count


def csr_from_edges(n: int, edges: Any, what: str) -> tuple[np.ndarray, np.ndarray]:
    """CSR arrays of the undirected simple graph on ``n`` patches with these edges.

    Duplicate edges collapse; a self-loop, an isolated patch or a disconnected graph is an
    error (one line, naming the patch). Rows are in the canonical order (module docstring).
    """
    if n < 2:
        raise SchellingError(f"{what} has {n} patch(es); a graph of patches needs at least 2")
    if n > MAX_PATCHES:
        raise SchellingError(f"{what} has {n} patches; at most {MAX_PATCHES} are supported")
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    loops = e[:, 0] == e[:, 1]
    if np.any(loops):
        raise SchellingError(f"{what} has a self-loop at patch {int(e[loops][0, 0])}: an agent "
                             f"must move to a different patch; remove it")
    both = np.concatenate([e, e[:, ::-1]])
    both = np.unique(both, axis=0)
    order = np.lexsort(((both[:, 0] - both[:, 1]) % n, both[:, 0]))
    both = both[order]
    deg = np.bincount(both[:, 0], minlength=n)
    isolated = np.flatnonzero(deg == 0)
    if isolated.size:
        raise SchellingError(f"{what} has an isolated patch ({isolated.size} in all, the first "
                             f"is patch {int(isolated[0])}): its agents could never move; "
                             f"connect it or remove it")
    indptr = np.concatenate([[0], np.cumsum(deg)]).astype(np.int64)
    indices = np.ascontiguousarray(both[:, 1], dtype=np.int64)
    parts = _components(indptr, indices)
    if parts > 1:
        raise SchellingError(f"{what} falls into {parts} separate pieces: give a connected "
                             f"graph (agents cannot move between the pieces)")
    return indptr, indices


def _finish(n: int, edges: Any, spec: str, *, labels: Sequence[Any] | None = None,
            positions: Any = None, polygons: Any = None,
            attributes: Mapping[str, np.ndarray] | None = None, capacity: Any = None,
            what: str | None = None) -> Graph:
    indptr, indices = csr_from_edges(n, edges, what or f"the graph {spec!r}")
    attrs = dict(attributes or {})
    labs = tuple(str(x) for x in (labels if labels is not None else range(n)))
    pos = None if positions is None else np.asarray(positions, dtype=float).reshape(n, 2)
    return Graph(indptr, indices, spec, labs, parse_capacity(capacity, n, attrs), pos,
                 polygons, attrs)


# ---------------------------------------------------------------------------------------
# capacities
# ---------------------------------------------------------------------------------------
def parse_capacity(capacity: Any, n: int, attributes: Mapping[str, np.ndarray] | None = None
                   ) -> np.ndarray:
    """Capacities ``c_i`` from None (all 1), a sequence, a file (one number a line) or the
    name of a node attribute; every ``c_i`` must be a positive finite number."""
    attributes = attributes or {}
    if capacity is None:
        return np.ones(n)
    if isinstance(capacity, str | os.PathLike):
        name = str(capacity)
        if name in attributes:
            values: Any = attributes[name]
        elif Path(name).is_file():
            values = _read_numbers(Path(name))
        else:
            known = f" (attributes: {', '.join(sorted(attributes))})" if attributes else ""
            raise SchellingError(f"capacity {name!r} is neither a file nor an attribute of "
                                 f"the graph{known}")
    else:
        values = capacity
    try:
        c = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise SchellingError("capacity must be numbers, one per patch") from None
    if c.ndim == 0:
        c = np.full(n, float(c))
    if c.shape != (n,):
        raise SchellingError(f"capacity must give one number per patch ({n}); got {c.size}")
    bad = np.flatnonzero(~(np.isfinite(c) & (c > 0)))
    if bad.size:
        raise SchellingError(f"capacity must be positive and finite for every patch; patch "
                             f"{int(bad[0])} has capacity {c[bad[0]]:g}")
    return c


def _read_numbers(path: Path) -> np.ndarray:
    try:
        text = path.read_text(encoding="utf-8")
        return np.array([float(w) for line in text.splitlines()
                         for w in line.split("#")[0].split()[-1:]])
    except (UnicodeDecodeError, ValueError, OSError):
        raise SchellingError(f"capacity file {str(path)!r} must hold one number a line") \
            from None


# ---------------------------------------------------------------------------------------
# built-in graphs (numpy only)
# ---------------------------------------------------------------------------------------
def _check_size(n: int, spec: str) -> None:
    """Refuse a built-in graph too large to build, before anything is allocated."""
    if n > MAX_PATCHES:
        raise SchellingError(f"{spec} has {n} patches; at most {MAX_PATCHES} are supported")


def ring(N: int) -> Graph:
    """The cycle 0-1-...-(N-1)-0 (Model B's ring); N >= 3."""
    _check_size(N, f"ring:{N}")
    if N < 3:
        raise SchellingError(f"ring:N needs N >= 3 (two distinct neighbours); got N={N}")
    i = np.arange(N)
    angle = 2 * np.pi * i / N
    return _finish(N, np.column_stack([i, (i + 1) % N]), f"ring:{N}",
                   positions=np.column_stack([np.cos(angle), np.sin(angle)]))


def path(N: int) -> Graph:
    """The path 0-1-...-(N-1); N >= 2."""
    _check_size(N, f"path:{N}")
    i = np.arange(N - 1)
    return _finish(N, np.column_stack([i, i + 1]), f"path:{N}",
                   positions=np.column_stack([np.arange(N), np.zeros(N)]))


def _grid_edges(N: int, M: int, offsets: Sequence[tuple[int, int]], periodic: bool,
                what: str) -> np.ndarray:
    if periodic and (N < 3 or M < 3):
        raise SchellingError(f"{what}: a torus needs both sides >= 3 (else two neighbours "
                             f"coincide); got {N}x{M}")
    x, y = np.meshgrid(np.arange(N), np.arange(M), indexing="ij")
    x, y = x.ravel(), y.ravel()
    out = []
    for dx, dy in offsets:
        xx, yy = x + dx, y + dy
        if periodic:
            xx, yy = xx % N, yy % M
            keep = np.ones(x.shape, dtype=bool)
        else:
            keep = (xx >= 0) & (xx < N) & (yy >= 0) & (yy < M)
        out.append(np.column_stack([(x * M + y)[keep], (xx * M + yy)[keep]]))
    return np.concatenate(out)


def _grid_positions(N: int, M: int) -> np.ndarray:
    x, y = np.meshgrid(np.arange(N), np.arange(M), indexing="ij")
    return np.column_stack([x.ravel(), y.ravel()]).astype(float)


_SQUARE = [(1, 0), (0, 1)]
_MOORE = [(1, 0), (0, 1), (1, 1), (1, -1)]
_TRIANGULAR = [(1, 0), (0, 1), (1, 1)]


def lattice(kind: str, N: int, M: int, periodic: bool = True) -> Graph:
    """``square`` (4 neighbours), ``moore`` (8), ``triangular`` (6) or ``hexagonal`` (3,
    the honeycomb as a brick wall) on an N x M torus (or with free edges: square, moore).
    Patch ``(x, y)`` is number ``x*M + y``."""
    spec = f"{kind}{'' if periodic else '-free'}:{N}x{M}"
    _check_size(N * M, spec)
    if N * M < 2:
        raise SchellingError(f"{spec} has fewer than 2 patches")
    if kind == "hexagonal":
        return _honeycomb(N, M, spec)
    offsets = {"square": _SQUARE, "moore": _MOORE, "triangular": _TRIANGULAR}[kind]
    edges = _grid_edges(N, M, offsets, periodic, spec)
    pos = _grid_positions(N, M)
    if kind == "triangular":  # the sheared grid drawn as equilateral triangles
        pos = np.column_stack([pos[:, 0] - 0.5 * pos[:, 1], pos[:, 1] * math.sqrt(3) / 2])
    return _finish(N * M, edges, spec, positions=pos)


def _honeycomb(N: int, M: int, spec: str) -> Graph:
    if N < 4 or M < 2 or N % 2 or M % 2:
        raise SchellingError(f"{spec}: the honeycomb torus needs an even N >= 4 and an even "
                             f"M >= 2; got {N}x{M}")
    x, y = np.meshgrid(np.arange(N), np.arange(M), indexing="ij")
    x, y = x.ravel(), y.ravel()
    node = x * M + y
    right = ((x + 1) % N) * M + y
    up = x * M + (y + 1) % M
    even = (x + y) % 2 == 0  # (x, y) bonds upwards when x + y is even
    edges = np.concatenate([np.column_stack([node, right]),
                            np.column_stack([node[even], up[even]])])
    pos = np.column_stack([x * math.sqrt(3) / 2, 1.5 * y + np.where(even, 0.25, -0.25)])
    return _finish(N * M, edges, spec, positions=pos)


def petersen() -> Graph:
    """The Petersen graph: 10 patches of degree 3, not bipartite (odd cycles of 5)."""
    i = np.arange(5)
    edges = np.concatenate([np.column_stack([i, (i + 1) % 5]), np.column_stack([i, i + 5]),
                            np.column_stack([i + 5, (i + 2) % 5 + 5])])
    angle = np.pi / 2 + 2 * np.pi * i / 5
    ring_pos = np.column_stack([np.cos(angle), np.sin(angle)])
    return _finish(10, edges, "petersen", positions=np.concatenate([ring_pos, 0.5 * ring_pos]))


# ---------------------------------------------------------------------------------------
# graphs from other libraries and files
# ---------------------------------------------------------------------------------------
def from_adjacency(adjacency: Mapping[Any, Sequence[Any]] | Sequence[Sequence[int]],
                   spec: str = "adjacency", capacity: Any = None) -> Graph:
    """A graph from an adjacency list: a dict ``{node: [neighbours]}`` or a list of lists
    (patch ``i``'s neighbours, numbered from 0). It must be symmetric."""
    if isinstance(adjacency, Mapping):
        labels = list(adjacency)
        index = {lab: k for k, lab in enumerate(labels)}
        rows = [adjacency[lab] for lab in labels]
    else:
        labels = list(range(len(adjacency)))
        index = {k: k for k in labels}
        rows = list(adjacency)
    edges = []
    for k, nbrs in enumerate(rows):
        for j in nbrs:
            if j not in index:
                raise SchellingError(f"adjacency: patch {labels[k]!r} lists an unknown "
                                     f"neighbour {j!r}")
            edges.append((k, index[j]))
    pairs = {(i, j) for i, j in edges}
    missing = next(((i, j) for i, j in pairs if (j, i) not in pairs), None)
    if missing is not None:
        i, j = missing
        raise SchellingError(f"adjacency is not symmetric: {labels[i]!r} lists {labels[j]!r} "
                             f"but not the reverse; give an undirected graph")
    return _finish(len(labels), np.array(edges, dtype=np.int64).reshape(-1, 2), spec,
                   labels=labels, capacity=capacity)


def from_networkx(G: Any, spec: str = "networkx", capacity: Any = None) -> Graph:
    """A graph from a networkx graph (undirected); node attribute ``pos`` gives positions,
    numeric node attributes can serve as ``capacity=NAME``."""
    if G.is_directed():
        raise SchellingError("the networkx graph is directed; give an undirected graph")
    nodes = list(G.nodes)
    index = {v: k for k, v in enumerate(nodes)}
    edges = np.array([(index[u], index[v]) for u, v in G.edges()], dtype=np.int64)
    pos = None
    if nodes and all("pos" in G.nodes[v] for v in nodes):
        try:
            pos = np.array([G.nodes[v]["pos"] for v in nodes], dtype=float).reshape(-1, 2)
        except (TypeError, ValueError):
            pos = None
    attrs: dict[str, np.ndarray] = {}
    keys = set().union(*(G.nodes[v].keys() for v in nodes)) if nodes else set()
    for key in sorted(keys - {"pos"}):
        try:
            attrs[str(key)] = np.array([float(G.nodes[v][key]) for v in nodes])
        except (KeyError, TypeError, ValueError):
            continue
    return _finish(len(nodes), edges.reshape(-1, 2), spec, labels=nodes, positions=pos,
                   attributes=attrs, capacity=capacity,
                   what=f"the graph {spec!r}")


def from_libpysal(w: Any, spec: str = "libpysal", capacity: Any = None) -> Graph:
    """A graph from a libpysal weights object (its neighbours; the weights are ignored)."""
    ids = list(w.id_order)
    return from_adjacency({i: list(w.neighbors[i]) for i in ids}, spec, capacity)


def read_file(name: str, capacity: Any = None) -> Graph:
    """``file:PATH``: GraphML (``.graphml``, via networkx) or an edge list (two labels a
    line; ``#`` starts a comment)."""
    p = Path(name)
    spec = f"file:{name}"
    if not p.is_file():
        raise SchellingError(f"no such graph file: {name!r}")
    if p.suffix.lower() in {".graphml", ".xml"}:
        try:
            import networkx as nx
        except ImportError:
            raise SchellingError(f"reading GraphML needs networkx: {GRAPHS_HINT}") from None
        try:
            G = nx.read_graphml(p)
        except Exception as err:  # networkx raises many kinds for a broken file
            raise SchellingError(f"{name!r} is not a GraphML graph ({type(err).__name__})") \
                from None
        if G.is_directed():
            G = G.to_undirected()
        return from_networkx(G, spec, capacity)
    try:
        text = p.read_text(encoding="utf-8")
    except (UnicodeDecodeError, OSError):
        raise SchellingError(f"{name!r} is not a graph: expected an edge list (two patch "
                             f"labels a line) or a .graphml file") from None
    labels: dict[str, int] = {}
    edges = []
    for number, line in enumerate(text.splitlines(), 1):
        words = line.split("#")[0].replace(",", " ").split()
        if not words:
            continue
        if len(words) not in (2, 3):
            raise SchellingError(f"{name!r} is not a graph: line {number} should hold two "
                                 f"patch labels (an edge); got {line.strip()[:40]!r}")
        edges.append(tuple(labels.setdefault(w, len(labels)) for w in words[:2]))
    if not edges:
        raise SchellingError(f"{name!r} is not a graph: it holds no edge")
    return _finish(len(labels), np.array(edges), spec, labels=list(labels), capacity=capacity)


def chicago(capacity: Any = None) -> Graph:
    """Chicago's 77 community areas, queen contiguity, from libpysal's shipped example
    ``chicago`` (Chicago77.shp; read offline). Positions are the polygons' centroids; the
    polygons are kept for drawing; the numeric columns of the table can be capacities."""
    import warnings

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import libpysal
            from libpysal import examples
    except ImportError:
        raise SchellingError(f"the chicago map needs libpysal: {MAPS_HINT}") from None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        shp = Path(examples.__file__).parent / "chicago" / "Chicago77.shp"
        if not shp.is_file():
            raise SchellingError(f"libpysal's chicago example is missing ({shp}); "
                                 f"reinstall it: pip install 'schelling[maps]'")
        w = libpysal.weights.Queen.from_shapefile(str(shp))
        f = libpysal.io.open(str(shp))
        shapes = f.read()
        f.close()
        f = libpysal.io.open(str(shp.with_suffix(".dbf")))
        header, rows = list(f.header), f.read()
        f.close()
        centroids = np.array([s.centroid for s in shapes], dtype=float)
        polygons = [[np.asarray(part, dtype=float) for part in s.parts] for s in shapes]
    attrs: dict[str, np.ndarray] = {}
    for k, col in enumerate(header):
        try:
            attrs[col] = np.array([float(r[k]) for r in rows])
        except (TypeError, ValueError):
            continue
    names = [str(r[header.index("COMMUNITY")]).title() for r in rows]
    ids = list(w.id_order)
    edges = [(i, j) for i in ids for j in w.neighbors[i]]
    return _finish(len(ids), np.array(edges), "chicago", labels=names, positions=centroids,
                   polygons=polygons, attributes=attrs, capacity=capacity)


# ---------------------------------------------------------------------------------------
# the one entry point
# ---------------------------------------------------------------------------------------
_SIZE = re.compile(r"^(\d+)x(\d+)$")
GRAPH_SPECS = ("ring:N", "path:N", "square:NxM", "square-free:NxM", "moore:NxM", "moore-free:NxM",
         "triangular:NxM", "hexagonal:NxM", "petersen", "file:PATH", "chicago")


def _int_arg(spec: str, text: str) -> int:
    if not text.isdigit():
        raise SchellingError(f"unknown graph spec {spec!r}: after ':' give a whole number")
    return int(text)


def _from_spec(spec: str, capacity: Any) -> Graph:
    name, _, arg = spec.partition(":")
    name = name.strip().lower()
    if name == "file" and arg:
        return read_file(arg, capacity)
    if name in {"petersen", "chicago"} and not arg:
        return petersen().with_capacity(capacity) if name == "petersen" else chicago(capacity)
    if name in {"ring", "path"} and arg:
        g = ring(_int_arg(spec, arg)) if name == "ring" else path(_int_arg(spec, arg))
        return g.with_capacity(capacity)
    kind, _, free = name.partition("-")
    m = _SIZE.match(arg)
    if kind in {"square", "moore", "triangular", "hexagonal"} and m and free in {"", "free"}:
        if free and kind not in {"square", "moore"}:
            raise SchellingError(f"unknown graph spec {spec!r}: only square and moore have "
                                 f"a -free variant")
        g = lattice(kind, int(m.group(1)), int(m.group(2)), periodic=not free)
        return g.with_capacity(capacity)
    raise SchellingError(f"unknown graph spec {spec!r}; known: {', '.join(GRAPH_SPECS)}")


def make_graph(graph: Any, capacity: Any = None) -> Graph:
    """A :class:`Graph` from a spec string, a networkx graph, a libpysal weights object, an
    adjacency list (dict or list of lists) or a :class:`Graph` (capacities replaced if
    given)."""
    if isinstance(graph, Graph):
        return graph if capacity is None else graph.with_capacity(capacity)
    if isinstance(graph, str):
        return _from_spec(graph.strip(), capacity)
    if hasattr(graph, "is_directed") and hasattr(graph, "edges"):
        return from_networkx(graph, capacity=capacity)
    if hasattr(graph, "neighbors") and hasattr(graph, "id_order"):
        return from_libpysal(graph, capacity=capacity)
    if isinstance(graph, Mapping | list | tuple):
        return from_adjacency(graph, capacity=capacity)
    raise SchellingError(f"cannot make a graph of patches from {type(graph).__name__}: give a "
                         f"spec string ({', '.join(GRAPH_SPECS)}), a networkx graph, a libpysal "
                         f"weights object or an adjacency list")
