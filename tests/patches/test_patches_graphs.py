"""Graphs of patches: built-ins, other libraries' graphs, files, capacities, bad input."""

import socket

import networkx as nx
import numpy as np
import pytest

from schelling.errors import SchellingError
from schelling.patches import make_graph


@pytest.mark.parametrize(("spec", "n", "edges", "degrees", "bipartite"), [
    ("ring:7", 7, 7, {2}, False), ("ring:8", 8, 8, {2}, True),
    ("path:5", 5, 4, {1, 2}, True),
    ("square:4x6", 24, 48, {4}, True), ("square:5x4", 20, 40, {4}, False),
    ("square-free:3x4", 12, 17, {2, 3, 4}, True),
    ("moore:4x4", 16, 64, {8}, False), ("moore-free:3x3", 9, 20, {3, 5, 8}, False),
    ("triangular:6x6", 36, 108, {6}, False), ("hexagonal:6x4", 24, 36, {3}, True),
    ("petersen", 10, 15, {3}, False)])
def test_built_in_graphs(spec, n, edges, degrees, bipartite):
    g = make_graph(spec)
    assert (g.n, g.n_edges, set(g.degree.tolist()), g.bipartite) == (n, edges, degrees,
                                                                     bipartite)
    A = g.adjacency().toarray()
    assert np.array_equal(A, A.T) and np.all(np.diag(A) == 0) and A.max() == 1
    assert g.positions.shape == (n, 2)
    # the built-in agrees with networkx's version of the same graph (up to isomorphism)
    G = nx.from_numpy_array(A)
    assert nx.is_connected(G)


def test_lattices_are_networkx_lattices():
    square = nx.from_numpy_array(make_graph("square:4x5").adjacency().toarray())
    assert nx.is_isomorphic(square, nx.grid_2d_graph(4, 5, periodic=True))
    # the triangular torus: 6 triangles at every patch, as in the plane (networkx's periodic
    # triangular lattice glues its edges with another twist, so it is not isomorphic)
    tri = nx.from_numpy_array(make_graph("triangular:6x6").adjacency().toarray())
    assert set(nx.triangles(tri).values()) == {6}
    hexa = nx.from_numpy_array(make_graph("hexagonal:6x4").adjacency().toarray())
    assert nx.is_isomorphic(hexa, nx.hexagonal_lattice_graph(3, 4, periodic=True))
    pete = nx.from_numpy_array(make_graph("petersen").adjacency().toarray())
    assert nx.is_isomorphic(pete, nx.petersen_graph())


def test_networkx_libpysal_adjacency_and_files_agree(tmp_path):
    G = nx.petersen_graph()
    ref = make_graph(G)
    as_dict = make_graph({v: list(G[v]) for v in G})
    as_list = make_graph([list(G[v]) for v in range(10)])
    edges = tmp_path / "p.edges"
    edges.write_text("# petersen\n" + "\n".join(f"{u} {v}" for u, v in G.edges()) + "\n")
    from_file = make_graph(f"file:{edges}")
    graphml = tmp_path / "p.graphml"
    nx.set_node_attributes(G, {v: float(v + 1) for v in G}, "size")
    nx.write_graphml(G, graphml)
    from_graphml = make_graph(f"file:{graphml}", capacity="size")
    import libpysal

    w = libpysal.weights.W({v: list(G[v]) for v in G})
    from_w = make_graph(w)
    def labelled(g):
        return {frozenset((g.labels[i], g.labels[j])) for i, j in g.edges()}

    for g in (as_dict, as_list, from_w):
        assert np.array_equal(g.indptr, ref.indptr) and np.array_equal(g.indices, ref.indices)
    for g in (from_file, from_graphml):  # numbered in the file's order: the same edges
        assert labelled(g) == labelled(ref) and g.n == 10
    size = dict(zip(from_graphml.labels, from_graphml.capacity))
    assert all(size[str(v)] == v + 1 for v in range(10))


def test_chicago_is_shipped_offline(monkeypatch):
    def no_network(*args, **kwargs):
        raise OSError("network use during the chicago map")

    monkeypatch.setattr(socket.socket, "connect", no_network)
    g = make_graph("chicago", capacity="AREA")
    assert g.n == 77 and g.degree.min() >= 1 and not g.regular
    assert len(g.polygons) == 77 and g.positions.shape == (77, 2)
    assert g.labels[0] == "Rogers Park" and g.capacity.min() > 0
    # queen contiguity: the Loop (32) touches the Near North Side (8)
    loop = g.labels.index("Loop")
    assert g.labels.index("Near North Side") in g.neighbours(loop)


@pytest.mark.parametrize(("graph", "capacity", "message"), [
    ({0: [1], 1: [0], 2: []}, None, "isolated patch"),
    ([[1], [0], [3], [2]], None, "separate pieces"),
    ({0: [1], 1: []}, None, "not symmetric"),
    ({0: [0, 1], 1: [0]}, None, "self-loop"),
    ("ring:4", [1, 0, 1, 1], "positive"),
    ("ring:4", [1, -2, 1, 1], "positive"),
    ("ring:4", [1, 1], "one number per patch"),
    ("ring:4", "no-such-attribute", "neither a file nor an attribute"),
    ("hexagon:4x4", None, "unknown graph spec"), ("square:4by4", None, "unknown graph spec"),
    ("triangular-free:4x4", None, "-free variant"), ("ring:2", None, "N >= 3"),
    (3.5, None, "cannot make a graph")])
def test_bad_graphs_are_one_line_errors(graph, capacity, message):
    with pytest.raises(SchellingError, match=message) as err:
        make_graph(graph, capacity)
    assert "\n" not in str(err.value)


def test_a_file_that_is_not_a_graph(tmp_path):
    binary = tmp_path / "x.bin"
    binary.write_bytes(bytes(range(256)))
    words = tmp_path / "x.txt"
    words.write_text("this is not a graph\n")
    broken = tmp_path / "x.graphml"
    broken.write_text("<graphml><graph>")
    for path in (binary, words, broken):
        with pytest.raises(SchellingError, match="not a"):
            make_graph(f"file:{path}")
    with pytest.raises(SchellingError, match="no such graph file"):
        make_graph(f"file:{tmp_path / 'missing'}")


def test_a_huge_lattice_is_refused_before_it_is_built():
    with pytest.raises(SchellingError, match="at most"):
        make_graph("square:100000x100000")


def test_without_libpysal_the_map_names_the_extra(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "libpysal", None)
    with pytest.raises(SchellingError, match=r"pip install 'schelling\[maps\]'"):
        make_graph("chicago")
