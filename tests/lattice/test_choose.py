"""The ``destination="choose"`` reading of the gauvin preset (``_choose_kernels``).

- number for number: the numba kernel against a slow, readable pure-Python step below, fed
  generators in the same state (same cities, same moves, same draws, same freezing step);
- the exact law of one step on a tiny city, enumerated by brute force, against the kernel's
  empirical moves (chi-squared, fixed seed), and two wrong variants shown to fail that test:
  the site reading (today's rule, uniform over all pairs) and a choice that forgets to discount
  the mover (uniform over the vacancies satisfying an agent not standing next to them, the
  move refused when the drawn one does not satisfy the mover).
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest
from scipy import stats

from schelling.errors import SchellingError
from schelling.lattice import Lattice, acceptable_vacancies, interface_density, neighbour_counts
from schelling.lattice import reference as ref
from schelling.lattice.stochastic import LatticeRun

# ---- the readable step -------------------------------------------------------------------


def satisfies(lat: Lattice, grid: np.ndarray, v: tuple[int, int], t: int,
              exclude: tuple[int, int] | None = None) -> bool:
    """Would an agent of type t be satisfied at the vacancy v (not counting ``exclude``)?
    The rule's own destination factor, recounted on the grid."""
    like, unlike = ref.counts_at(lat, grid, v[0], v[1], t, exclude=exclude)
    return lat.move_rule.destination_factor(t - 1, like, unlike) > 0.0


class IndexedSet:
    """A list with O(1) removal by swapping in the last entry (the kernel's set, readably)."""

    def __init__(self) -> None:
        self.items: list[int] = []

    def add(self, s: int) -> None:
        self.items.append(s)

    def remove(self, s: int) -> None:
        k = self.items.index(s)
        self.items[k] = self.items[-1]
        self.items.pop()


def satisfying_sets(lat: Lattice, grid: np.ndarray) -> list[set[int]]:
    """For each type, the vacancies (flat sites) satisfying an agent not next to them."""
    L = lat.L
    return [{s for s in range(L * L) if grid.flat[s] == 0
             and satisfies(lat, grid, divmod(s, L), t)} for t in (1, 2)]


def options(lat: Lattice, grid: np.ndarray, sets: list[IndexedSet], i: int) -> list[int]:
    """The mover's vacancies, in the order the kernel numbers them: first those next to it that
    satisfy it once it is discounted (in the order of the neighbour offsets), then the entries
    of its type's set that are not next to it."""
    L = lat.L
    t = int(grid.flat[i])
    adjacent = [a * L + b for a, b in ref.neighbours(lat, *divmod(i, L)) if grid[a, b] == 0]
    near = [v for v in adjacent if satisfies(lat, grid, divmod(v, L), t, exclude=divmod(i, L))]
    return near + [v for v in sets[t - 1].items if v not in adjacent]


def run_choose(lat: Lattice, grid: np.ndarray, n_steps: int, rng: np.random.Generator
               ) -> tuple[np.ndarray, int, int, bool]:
    """``n_steps`` steps of the choose reading; returns (grid, moves, steps done, frozen).

    Agents are numbered by their site in the initial city (row-major order); a step draws
    agent ``int(u N)``, and, if it has options, the option ``int(u n_options)``. After a move
    the sets are recomputed from scratch and brought up to date entry by entry (the old site,
    its neighbours, the new site, its neighbours, each once: removals swap in the last entry,
    insertions append), and the
    city is checked for freezing by brute force over every (agent, vacancy) pair.
    """
    grid = np.array(grid, dtype=np.int8)
    L = lat.L
    pos = [int(s) for s in np.flatnonzero(grid.ravel())]
    sets = [IndexedSet(), IndexedSet()]
    for k, members in enumerate(satisfying_sets(lat, grid)):
        for s in sorted(members):
            sets[k].add(s)
    if ref.is_frozen(lat, grid):
        return grid, 0, 0, True
    moves = 0
    for step in range(n_steps):
        a = int(rng.random() * len(pos))
        i = pos[a]
        opts = options(lat, grid, sets, i)
        # the options are exactly the vacancies the rule lets it move to (brute force)
        assert set(opts) == {v for v in range(L * L) if grid.flat[v] == 0
                             and ref.would_accept(lat, grid, divmod(i, L), divmod(v, L))}
        if not opts:
            continue
        j = opts[int(rng.random() * len(opts))]
        grid.flat[j], grid.flat[i] = grid.flat[i], 0
        pos[a] = j
        moves += 1
        fresh = satisfying_sets(lat, grid)
        order = []  # i, its neighbours, j, its neighbours (offset order), each once
        for c in (i, j):
            for s in [c, *(a * L + b for a, b in ref.neighbours(lat, *divmod(c, L)))]:
                if s not in order:
                    order.append(s)
        for k in range(2):
            old = set(sets[k].items)
            assert (old ^ fresh[k]) <= set(order)  # nothing else changed
            for s in order:
                if (s in old) != (s in fresh[k]):
                    (sets[k].remove if s in old else sets[k].add)(s)
        if ref.is_frozen(lat, grid):
            return grid, moves, step + 1, True
    return grid, moves, n_steps, False


# ---- number for number ---------------------------------------------------------------------

CASES = [
    ("periodic-half", Lattice(7, rule="gauvin", T=0.5, destination="choose"), 0.3, 400),
    ("free-third", Lattice(8, rule="gauvin", T=1 / 3, boundary="free", destination="choose"),
     0.2, 600),
    ("free-low-freezes", Lattice(6, rule="gauvin", T=0.2, boundary="free",
                                 destination="choose"), 0.25, 300),
    ("periodic-zero", Lattice(6, rule="gauvin", T=0.0, destination="choose"), 0.5, 300),
    ("free-r2", Lattice(7, rule="gauvin", T=0.45, boundary="free", radius=2,
                        destination="choose"), 0.3, 120),
    ("von-neumann", Lattice(6, rule="gauvin", T=0.3, neighbourhood="von_neumann",
                            destination="choose"), 0.3, 300),
]


@pytest.mark.parametrize(("name", "lat", "rho", "steps"), CASES, ids=[c[0] for c in CASES])
@pytest.mark.parametrize("seed", [1, 2])
def test_kernel_equals_the_readable_step(name, lat, rho, steps, seed):
    grid = lat.random_city(rho, seed=100 + seed)
    rk, rr = np.random.default_rng(seed), np.random.default_rng(seed)
    run = LatticeRun(lat).start_city(grid, rk)
    chunks = [1, steps // 3, steps - 1 - steps // 3]  # chunked as a run is
    for n in chunks:
        run.advance(n)
    g, moves, done, frozen = run_choose(lat, grid, steps, rr)
    np.testing.assert_array_equal(run.grid, g)
    assert run.accepted == moves
    assert run.frozen == frozen
    if frozen:
        assert round(run.t_frozen * run.steps_per_unit) == done
    else:
        assert rk.random() == rr.random()  # the same number of draws
    # what the run keeps as it moves equals a recount (and a frozen city has no acceptable
    # vacancy for anyone, as the site reading counts them)
    nA, nB = neighbour_counts(lat, g)
    np.testing.assert_array_equal(run.neighbour_counts[0], nA)
    np.testing.assert_array_equal(run.neighbour_counts[1], nB)
    assert run.x == interface_density(lat, g) or math.isnan(run.x)
    W = acceptable_vacancies(lat, g)
    assert run.acceptable == (W.A, W.B)
    assert (run.acceptable == (0, 0)) == frozen


def test_the_cases_move_and_some_freeze():
    """The cases above are not idle: every one moves, and one freezes midway."""
    froze = []
    for _, lat, rho, steps in CASES:
        run = LatticeRun(lat).start_city(lat.random_city(rho, seed=101), 1)
        run.advance(steps)
        assert run.accepted > 0
        froze.append(run.frozen and run.t_frozen > 0)
    assert any(froze)


def test_time_unit_is_one_attempt_per_agent_and_recorded():
    lat = Lattice(10, rule="gauvin", T=0.5, destination="choose")
    ens = lat.simulate(0.2, 3.0, seed=5, record_every=1.0)
    run = LatticeRun(lat).start(0.2, seed=5)
    assert run.steps_per_unit == run.n_agents == 80
    run.advance(3 * run.n_agents)
    np.testing.assert_array_equal(ens.data["final"].values[0], run.grid)
    attrs = ens.to_xarray().attrs
    assert attrs["engine"] == "numba choose"
    assert "one attempt per agent" in attrs["time_unit"]
    assert ens.lattice.destination == "choose"  # rebuilt from the provenance


def test_default_is_the_site_reading_unchanged():
    a = Lattice(12, rule="gauvin", T=0.4).simulate(0.2, 20, seed=7)
    b = Lattice(12, rule="gauvin", T=0.4, destination="site").simulate(0.2, 20, seed=7)
    c = Lattice(12, rule="gauvin", T=0.4, destination="choose").simulate(0.2, 20, seed=7)
    np.testing.assert_array_equal(a.data["final"].values, b.data["final"].values)
    assert not np.array_equal(a.data["final"].values, c.data["final"].values)
    assert a.to_xarray().attrs["engine"] == "numba pairs"


@pytest.mark.parametrize("kwargs", [{"rule": "twin"}, {"rule": "classic"},
                                    {"rule": "gauvin", "schedule": "sweep"},
                                    {"rule": "gauvin", "destination": "anywhere"}])
def test_bad_destination_is_a_one_line_error(kwargs):
    kwargs.setdefault("destination", "choose")
    with pytest.raises(SchellingError, match="destination"):
        Lattice(10, **kwargs)


# ---- the exact law of one step ---------------------------------------------------------------


def exact_law(lat: Lattice, grid: np.ndarray) -> dict[tuple[int, int] | None, float]:
    """P(the step moves the agent at i to j), by enumeration: the agent is one of N with
    probability 1/N, its destination one of its satisfying vacancies (discounting itself) with
    probability 1/|M|; None: it stays."""
    L = lat.L
    agents = [int(s) for s in np.flatnonzero(grid.ravel())]
    vacancies = [int(s) for s in np.flatnonzero(grid.ravel() == 0)]
    law: dict[tuple[int, int] | None, float] = {None: 0.0}
    for i in agents:
        M = [v for v in vacancies if ref.would_accept(lat, grid, divmod(i, L), divmod(v, L))]
        if not M:
            law[None] += 1 / len(agents)
        for v in M:
            law[(i, v)] = 1 / (len(agents) * len(M))
    return law


def pairs_law(lat: Lattice, grid: np.ndarray) -> dict[tuple[int, int] | None, float]:
    """The site reading's law of one step (agent site and destination site drawn uniformly)."""
    L = lat.L
    n = L * L
    law: dict[tuple[int, int] | None, float] = {None: 1.0}
    for i in np.flatnonzero(grid.ravel()):
        for v in np.flatnonzero(grid.ravel() == 0):
            if ref.would_accept(lat, grid, divmod(int(i), L), divmod(int(v), L)):
                law[(int(i), int(v))] = 1 / n**2
                law[None] -= 1 / n**2
    return law


def outcome(before: np.ndarray, after: np.ndarray) -> tuple[int, int] | None:
    diff = np.flatnonzero(before.ravel() != after.ravel())
    if diff.size == 0:
        return None
    a, b = int(diff[0]), int(diff[1])
    return (a, b) if before.flat[a] != 0 else (b, a)


_RUNS: dict[Lattice, LatticeRun] = {}


def _run(lat: Lattice) -> LatticeRun:
    """One engine per lattice, restarted for every sample (its tables built once)."""
    return _RUNS.setdefault(lat, LatticeRun(lat))


def kernel_step(lat: Lattice, grid: np.ndarray, rng: np.random.Generator):
    run = _run(lat).start_city(grid, rng)
    run.advance(1)
    return outcome(grid, run.grid)


def forgets_the_mover(lat: Lattice, grid: np.ndarray, rng: np.random.Generator):
    """WRONG: the destination drawn uniformly from the vacancies satisfying an agent not next to
    them (the mover counted as its own neighbour); the move refused if, the mover discounted, it
    does not satisfy it."""
    L = lat.L
    agents = [int(s) for s in np.flatnonzero(grid.ravel())]
    i = agents[int(rng.random() * len(agents))]
    S = sorted(satisfying_sets(lat, grid)[int(grid.flat[i]) - 1])
    if not S:
        return None
    j = S[int(rng.random() * len(S))]
    return (i, j) if ref.would_accept(lat, grid, divmod(i, L), divmod(j, L)) else None


def site_reading_step(lat: Lattice, grid: np.ndarray, rng: np.random.Generator):
    """WRONG for this law: today's rule (the default destination), one step of the kernel."""
    site = lat if lat.destination == "site" else SITE_LAT
    run = _run(site).start_city(grid, rng)
    run.advance(1)
    return outcome(grid, run.grid)


#: A 4 x 4 city with free edges, 4 vacancies, T = 2/5: its 12 agents have 0 to 3 satisfying
#: vacancies, and for some the discount of their own site removes one.
TINY = np.array([[2, 0, 2, 2],
                 [1, 2, 1, 0],
                 [1, 2, 1, 1],
                 [0, 1, 0, 2]], dtype=np.int8)
TINY_LAT = Lattice(4, rule="gauvin", T=0.4, boundary="free", destination="choose")
SITE_LAT = Lattice(4, rule="gauvin", T=0.4, boundary="free")


def chi2_pvalue(sampler, law, n: int, seed: int) -> float:
    """Chi-squared test of n samples of ``sampler`` against ``law`` (outcomes of zero
    probability seen make the p-value 0)."""
    rng = np.random.default_rng(seed)
    seen = Counter(sampler(TINY_LAT, TINY, rng) for _ in range(n))
    if any(law.get(k, 0.0) == 0.0 for k in seen):
        return 0.0
    keys = [k for k, p in law.items() if p > 0]
    observed = np.array([seen.get(k, 0) for k in keys], dtype=float)
    expected = np.array([law[k] * n for k in keys])
    return float(stats.chisquare(observed, expected).pvalue)


def test_the_tiny_city_tells_the_readings_apart():
    """The test city is one where the variants differ: numbers of options vary, and the discount
    of the mover removes some vacancy from some agent's options."""
    L = TINY_LAT.L
    law = exact_law(TINY_LAT, TINY)
    sizes = Counter(k[0] for k in law if k is not None)
    assert len(set(sizes.values())) >= 3 and law[None] > 0
    S = satisfying_sets(TINY_LAT, TINY)
    discounted = [(i, v) for i in np.flatnonzero(TINY.ravel()) for v in S[TINY.flat[i] - 1]
                  if not ref.would_accept(TINY_LAT, TINY, divmod(int(i), L), divmod(v, L))]
    assert discounted
    assert math.isclose(sum(law.values()), 1.0)


@pytest.mark.slow
@pytest.mark.statistical
def test_one_step_law_of_the_kernel():
    law = exact_law(TINY_LAT, TINY)
    assert chi2_pvalue(kernel_step, law, 20000, seed=11) > 1e-3


@pytest.mark.slow
@pytest.mark.statistical
@pytest.mark.parametrize("wrong", [forgets_the_mover, site_reading_step])
def test_wrong_variants_fail_the_law(wrong):
    law = exact_law(TINY_LAT, TINY)
    assert chi2_pvalue(wrong, law, 20000, seed=11) < 1e-6


@pytest.mark.slow
@pytest.mark.statistical
def test_the_site_reading_passes_its_own_law():
    """The chi-squared test is fair: the site reading passes against its own law."""
    assert chi2_pvalue(site_reading_step, pairs_law(TINY_LAT, TINY), 20000, seed=11) > 1e-3


def test_the_command_line_and_the_sweep_options(capsys):
    import json

    import schelling.studies.kinds  # noqa: F401  (registers the studies' kind lattice.regime)
    from schelling.cli import main
    from schelling.lattice import lattice_from_options
    from schelling.sweep.tasks import get_kind

    code = main(["simulate", "lattice", "--L", "12", "--rho", "0.2", "--rule", "gauvin",
                 "--destination", "choose", "--t-max", "4", "--seed", "3", "--json"])
    payload = json.loads(capsys.readouterr().out)
    assert code == 0 and payload["destination"] == "choose"
    ens = Lattice(12, rule="gauvin", destination="choose").simulate(0.2, 4, seed=3)
    assert payload["x_final_mean"] == ens.x_final_mean
    assert main(["simulate", "lattice", "--L", "12", "--rho", "0.2", "--rule", "twin",
                 "--destination", "choose", "--t-max", "4"]) == 2
    assert "destination" in capsys.readouterr().err
    assert lattice_from_options(12, rule="gauvin", destination="choose").destination == "choose"
    for kind in ("lattice.simulate", "lattice.regime"):
        assert get_kind(kind).params["destination"].default == "site"
