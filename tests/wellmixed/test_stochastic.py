"""Exact tests of the stochastic engines of Model A (schelling.wellmixed.stochastic).

Kernel against reference number for number, conservation, reproducibility,
replicate independence, the rounding rule, bad input, the CLI. The statistical
checks (engines against each other, against the exact law of a tiny city and
against the mean field) are in tests/statistical/test_wellmixed_simulation.py.
"""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from schelling import rules
from schelling.cli import main
from schelling.errors import SchellingError
from schelling.seeds import replicate_rng
from schelling.wellmixed import WellMixed, _kernels, reference, stochastic
from schelling.wellmixed.observables import interface_density
from schelling.wellmixed.stochastic import WellMixedEnsemble, simulate

MODEL = WellMixed(K=9, T=3)
ENGINES = ["micro", "rejection-free"]
ALL_ENGINES = [*ENGINES, "pairs", "auto"]


def _reference_run(model, engine, *, N, rho, t_max, seed, rep, t, threshold):
    """The reference engine, fed the same generator, in the same state, as simulate()."""
    n = stochastic.agents_per_type(N, model.K, rho)
    rec = np.append(stochastic._steps_of(t, N), stochastic._steps_of(np.array([t_max]), N))
    rng = replicate_rng(seed, rep)
    occ = stochastic.random_city(rng, N, model.K, n, n)
    if engine == "micro":
        return reference.micro(model, occ, rec, rng, threshold)
    return reference.rejection_free(model, stochastic.counts_of_city(model, occ), rec, rng,
                                    threshold)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize(("K", "T", "N", "rho", "seed"),
                         [(9, 3, 12, 0.2, 1), (9, 3, 12, 0.3, 2), (4, 2, 5, 0.4, 3),
                          (3, 1, 6, 0.5, 4)])
def test_kernel_equals_reference(engine, K, T, N, rho, seed):
    model = WellMixed(K=K, T=T)
    t_max, threshold = 40.0, 0.3
    runs = simulate(model, N=N, rho=rho, t_max=t_max, seed=seed, engine=engine,
                    record_every=0.5, record_counts=True, jam_threshold=threshold,
                    replicate_ids=[5])
    ref = _reference_run(model, engine, N=N, rho=rho, t_max=t_max, seed=seed, rep=5,
                         t=runs.t, threshold=threshold)
    assert ref.moves > 5  # the run did something
    np.testing.assert_array_equal(runs.data["counts"].values[0], ref.counts[:-1])
    np.testing.assert_array_equal(runs.final_counts.values[0], ref.final_counts)
    assert int(runs.data["moves"].values[0]) == ref.moves
    expected_unjam = ref.unjam_step / N if ref.unjam_step >= 0 else np.nan
    np.testing.assert_equal(runs.unjamming_time.values[0], expected_unjam)


def test_reference_comparison_sees_an_unjamming():
    # the unjamming step must be compared too: find a case where it is finite
    runs = simulate(MODEL, N=12, rho=0.3, t_max=40, seed=2, replicates=4,
                    engine="rejection-free", jam_threshold=0.3)
    assert np.isfinite(runs.unjamming_time.values).any()


@pytest.mark.parametrize("engine", [*ENGINES, "pairs"])
def test_chunking_of_random_numbers_is_invisible(engine):
    N, rho = 15, 0.25
    n = stochastic.agents_per_type(N, MODEL.K, rho)
    rec = np.arange(0, 30 * N + 1, 7, dtype=np.int64)
    out = []
    for chunk, max_moves in ((5, 3), (1 << 16, 1 << 20)):
        rng = replicate_rng(9, 0)
        occ = stochastic.random_city(rng, N, MODEL.K, n, n)
        if engine == "micro":
            run = stochastic.run_micro(MODEL, occ, rec, rng, 0.3, chunk=chunk)
        elif engine == "pairs":
            run = stochastic.run_pairs(MODEL, occ, rec, rng, 0.3, chunk=chunk)
        else:
            run = stochastic.run_rejection_free(MODEL, stochastic.counts_of_city(MODEL, occ),
                                                rec, rng, 0.3, chunk=chunk,
                                                max_moves=max_moves)
        out.append(run)
    assert out[0].moves > 10
    np.testing.assert_array_equal(out[0].counts, out[1].counts)
    assert out[0].unjam_step == out[1].unjam_step


@pytest.mark.parametrize("engine", ALL_ENGINES)
def test_agents_and_patches_conserved(engine):
    N, rho = 40, 0.2
    runs = simulate(MODEL, N=N, rho=rho, t_max=30, seed=3, replicates=3, engine=engine,
                    record_counts=True)
    counts = runs.data["counts"].values  # (replicate, t, state)
    n = stochastic.agents_per_type(N, MODEL.K, rho)
    assert np.all(counts >= 0)
    np.testing.assert_array_equal(counts.sum(axis=-1), N)
    np.testing.assert_array_equal(counts @ MODEL.states.a, n)
    np.testing.assert_array_equal(counts @ MODEL.states.b, n)
    np.testing.assert_array_equal(runs.final_counts.values @ MODEL.states.a, n)
    # x is the patch-averaged interface density of F = counts / N
    np.testing.assert_allclose(runs.x.values, interface_density(MODEL, counts / N))
    assert np.all(runs.data["moves"].values > 0)


@pytest.mark.parametrize("engine", ALL_ENGINES)
def test_same_seed_same_result_and_replicates_stand_alone(engine):
    kw = dict(N=30, rho=0.2, t_max=20, engine=engine)
    batch = simulate(MODEL, replicates=4, seed=11, **kw)
    again = simulate(MODEL, replicates=4, seed=11, **kw)
    np.testing.assert_array_equal(batch.x.values, again.x.values)
    alone = simulate(MODEL, replicate_ids=[2], seed=11, **kw)
    np.testing.assert_array_equal(alone.x.values[0], batch.x.values[2])
    np.testing.assert_array_equal(alone.final_counts.values[0], batch.final_counts.values[2])
    assert alone.data["replicate"].values.tolist() == [2]
    other = simulate(MODEL, replicates=4, seed=12, **kw)
    assert not np.array_equal(other.x.values, batch.x.values)
    # replicates differ from each other
    assert not np.array_equal(batch.x.values[0], batch.x.values[1])


def test_seed_none_is_recorded_and_rebuilds_the_result():
    runs = simulate(MODEL, N=20, rho=0.2, t_max=10, seed=None, replicates=2)
    rerun = simulate(MODEL, N=20, rho=0.2, t_max=10, seed=runs.seed, replicates=2)
    np.testing.assert_array_equal(runs.x.values, rerun.x.values)
    params = runs.provenance["parameters"]
    assert params["N"] == 20 and params["K"] == 9 and params["T"] == 3
    assert runs.data.attrs["engine"] == "auto"


def test_rounding_rule_and_effective_rho_recorded():
    N, K, rho = 7, 9, 0.1  # (1 - rho)/2 * N K = 28.35 -> 28 agents of each type
    runs = simulate(WellMixed(K=K, T=3), N=N, rho=rho, t_max=1, seed=0)
    assert runs.n_A == runs.n_B == 28
    assert runs.rho_effective == pytest.approx(1 - 56 / 63)
    assert stochastic.agents_per_type(2, 5, 0.5) == 2  # 2.5 rounds half to even


@pytest.mark.parametrize("engine", ALL_ENGINES)
def test_initial_city_and_time_grid(engine):
    st = MODEL.states
    counts = np.zeros(MODEL.n_states, dtype=int)
    counts[st.of_counts(6, 0)] = 5  # segregated: 5 patches of A, 5 of B, 3 vacancies each
    counts[st.of_counts(0, 6)] = 5
    t_eval = [0.0, 0.5, 2.0, 10.0]
    runs = simulate(MODEL, N=10, rho=None, t_max=10, initial=counts, seed=1, engine=engine,
                    t_eval=t_eval, record_counts=True)
    np.testing.assert_array_equal(runs.t, t_eval)
    np.testing.assert_array_equal(runs.data["counts"].values[0, 0], counts)
    assert runs.x.values[0, 0] == 0.0
    assert runs.unjamming_time.values[0] == 0.0  # already below the threshold at t = 0
    assert runs.rho_effective == pytest.approx(1 / 3)
    # A's only ever enter patches with b < T: a segregated city stays segregated
    assert np.all(runs.x.values == 0.0)
    assert runs.data["moves"].values[0] > 0


def test_absorbing_city_costs_nothing_with_the_rejection_free_engine():
    # every vacancy sits in a patch with a >= T and b >= T: nothing can ever move
    counts = np.zeros(MODEL.n_states, dtype=int)
    counts[MODEL.states.of_counts(3, 3)] = 50
    runs = simulate(MODEL, N=50, rho=None, t_max=1e12, initial=counts, seed=1)
    assert runs.data["moves"].values[0] == 0
    np.testing.assert_array_equal(runs.final_counts.values[0], counts)
    assert np.isnan(runs.unjamming_time.values[0])
    assert runs.jammed_fraction.values[-1] == 1.0


def test_unjamming_time_and_jammed_fraction_agree_with_x():
    runs = simulate(MODEL, N=100, rho=0.2, t_max=300, seed=4, replicates=6, record_every=1)
    u = runs.unjamming_time.values
    assert np.isfinite(u).all()  # rho = 0.2 segregates well within t = 300
    x = runs.x.values
    for i in range(runs.n_replicates):
        before = runs.t < u[i]
        assert np.all(x[i, before] >= runs.jam_threshold)  # not unjammed before u
        assert x[i, runs.t >= u[i]][0] < runs.jam_threshold + 0.05
    frac = runs.jammed_fraction.values
    np.testing.assert_allclose(frac, (u[:, None] > runs.t[None, :]).mean(axis=0))
    assert frac[0] == 1.0 and frac[-1] == 0.0
    # the grid-resolution version is never earlier than the exact one
    assert np.all(runs.first_time_below(runs.jam_threshold).values >= u)
    s = runs.summary()
    assert set(s.data_vars) == {"x_mean", "x_sem", "jammed_fraction"}
    np.testing.assert_allclose(s["x_sem"].values, x.std(axis=0, ddof=1) / np.sqrt(6))


def test_save_and_load_round_trip(tmp_path):
    runs = simulate(MODEL, N=20, rho=0.2, t_max=5, seed=3, replicates=2)
    path = runs.save(tmp_path / "runs.nc")
    back = WellMixedEnsemble.load(path)
    np.testing.assert_array_equal(back.x.values, runs.x.values)
    assert back.seed == 3 and back.n_A == runs.n_A and back.rho_effective == runs.rho_effective
    np.testing.assert_array_equal(back.unjamming_time.values, runs.unjamming_time.values)


@pytest.mark.parametrize("engine", ALL_ENGINES)
def test_progress_bar_does_not_change_the_numbers(engine, capsys):
    kw = dict(N=20, rho=0.2, t_max=5, seed=3, replicates=2, engine=engine)
    shown = simulate(MODEL, progress=True, **kw)
    assert "Model A" in capsys.readouterr().err  # the bar went to stderr
    np.testing.assert_array_equal(shown.x.values, simulate(MODEL, progress=False, **kw).x.values)


def test_model_simulate_delegates():
    runs = MODEL.simulate(20, 0.2, 5, seed=3, replicates=2)
    direct = simulate(MODEL, N=20, rho=0.2, t_max=5, seed=3, replicates=2)
    np.testing.assert_array_equal(runs.x.values, direct.x.values)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(rho=0.0), "rho"),
        (dict(rho=1.2), "rho"),
        (dict(rho=None), "give rho"),
        (dict(N=0), "N must be at least 1"),
        (dict(N=2.5), "N must be an integer"),
        (dict(N=10**9), "2\\*\\*32"),
        (dict(t_max=0), "t_max"),
        (dict(t_max=float("inf")), "t_max"),
        (dict(engine="gillespie"), "engine"),
        (dict(replicates=0), "replicates"),
        (dict(replicate_ids=[1, 1]), "distinct"),
        (dict(replicates=3, replicate_ids=[1, 2]), "replicate_ids"),
        (dict(jam_threshold=0.0), "jam_threshold"),
        (dict(record_every=-1.0), "record_every"),
        (dict(t_eval=[0.0, 20.0]), "t_eval"),
        (dict(t_eval=[2.0, 1.0]), "t_eval"),
        (dict(t_eval=[1.0], record_every=1.0), "not both"),
        (dict(N=2, rho=0.01), "no vacancy"),
        (dict(initial=[1, 2, 3]), "55 states"),
        (dict(initial=np.full(55, -1)), "non-negative"),
    ],
)
def test_bad_input(kwargs, message):
    base = dict(N=20, rho=0.2, t_max=10.0, seed=1)
    base.update(kwargs)
    with pytest.raises(SchellingError, match=message):
        simulate(MODEL, **base)


def test_bad_initial_cities():
    st = MODEL.states
    counts = np.zeros(MODEL.n_states, dtype=int)
    counts[st.of_counts(4, 2)] = 10
    with pytest.raises(SchellingError, match="as many A agents as B"):
        simulate(MODEL, N=10, rho=None, t_max=1, initial=counts)
    counts[st.of_counts(4, 2)] = 9
    with pytest.raises(SchellingError, match="sum to N = 10"):
        simulate(MODEL, N=10, rho=None, t_max=1, initial=counts)
    counts[:] = 0
    counts[st.of_counts(3, 3)] = 10  # 60 agents of 90 residences: rho = 1/3
    with pytest.raises(SchellingError, match="pass rho=None"):
        simulate(MODEL, N=10, rho=0.2, t_max=1, initial=counts)
    ok = simulate(MODEL, N=10, rho=1 / 3, t_max=1, initial=counts)  # consistent: accepted
    assert ok.n_A == 30


def test_cli_json(capsys, tmp_path):
    out = tmp_path / "a.nc"
    code = main(["simulate", "wellmixed", "--N", "50", "--rho", "0.2", "--t-max", "50",
                 "--replicates", "3", "--seed", "1", "--engine", "micro",
                 "--record-every", "5", "--out", str(out), "--json"])
    assert code == 0
    payload = json.loads(capsys.readouterr().out)
    for key in ("x_final_mean", "x_final_sem", "jammed_fraction", "seed", "engine"):
        assert key in payload
    assert payload["seed"] == 1 and payload["engine"] == "micro"
    runs = simulate(MODEL, N=50, rho=0.2, t_max=50, replicates=3, seed=1, engine="micro",
                    record_every=5)
    assert payload["x_final_mean"] == pytest.approx(float(runs.x.values[:, -1].mean()))
    assert out.exists()
    assert WellMixedEnsemble.load(out).x.shape == (3, 11)
    # rerun replicate 2 alone from the command line
    main(["simulate", "wellmixed", "--N", "50", "--rho", "0.2", "--t-max", "50",
          "--replicates", "1", "--first-replicate", "2", "--seed", "1", "--engine", "micro",
          "--json"])
    alone = json.loads(capsys.readouterr().out)
    assert alone["x_final"] == [pytest.approx(payload["x_final"][2])]


def test_cli_summary_and_errors(capsys):
    assert main(["simulate", "wellmixed", "--N", "30", "--rho", "0.2", "--t-max", "5",
                 "--seed", "2"]) == 0
    assert "Model A" in capsys.readouterr().out
    assert main(["simulate", "wellmixed", "--N", "30", "--rho", "1.5", "--t-max", "5"]) == 2
    err = capsys.readouterr().err
    assert "rho" in err and "Traceback" not in err
    assert main(["simulate", "wellmixed", "--N", "30", "--rho", "0.2", "--t-max", "5",
                 "--T", "12"]) == 2
    assert "T must be between" in capsys.readouterr().err


# ---------------------------------------------------------------------------------
# explicit engines draw as before engine="auto" came; auto's own guarantees
# ---------------------------------------------------------------------------------
def _digest(ens: WellMixedEnsemble) -> str:
    """sha256 (16 hex digits) of the integer results: counts at every record, final
    counts, moves and unjamming step (as little-endian int64)."""
    h = hashlib.sha256()
    N = int(ens.data.attrs["N"])
    unjam = np.nan_to_num(ens.data["unjamming_time"].values * N, nan=-1.0)
    for a in (ens.data["counts"].values, ens.data["final_counts"].values,
              ens.data["moves"].values, np.round(unjam)):
        h.update(np.ascontiguousarray(a, dtype="<i8").tobytes())
    return h.hexdigest()[:16]


_DRAW_CASES = {
    "paper_rho0.2": (WellMixed(9, 3), dict(N=60, rho=0.2, t_max=40.0, replicates=2, seed=7)),
    "paper_rho0.05": (WellMixed(9, 3), dict(N=60, rho=0.05, t_max=40.0, replicates=2, seed=8)),
    "logit_phi0.4": (WellMixed(9, rule=rules.logit(0.3), phi=0.4),
                     dict(N=40, rho=0.2, t_max=20.0, replicates=2, seed=9)),
    "K4T2_rho0.4": (WellMixed(4, 2), dict(N=25, rho=0.4, t_max=30.0, replicates=3, seed=10)),
}
# Generated with this very _digest from the code of main at commit d30f0c8, before
# engine="auto" was added (record_every=0.5, record_counts=True): an engine chosen by
# name must keep giving these numbers for these seeds.
_DRAWN_BEFORE_AUTO = {
    ("paper_rho0.2", "micro"): "1eb65b1ee6cd9163",
    ("paper_rho0.2", "rejection-free"): "2e9654316c49600f",
    ("paper_rho0.05", "micro"): "aea1a610b849be0c",
    ("paper_rho0.05", "rejection-free"): "22f4d71a5652f6e1",
    ("logit_phi0.4", "micro"): "d164d33236d60cdc",
    ("logit_phi0.4", "rejection-free"): "2a93650d057cb41c",
    ("K4T2_rho0.4", "micro"): "dadee0cca92bc961",
    ("K4T2_rho0.4", "rejection-free"): "a3a4a156ad098a8d",
}


@pytest.mark.parametrize(("case", "engine"), sorted(_DRAWN_BEFORE_AUTO))
def test_explicit_engines_give_the_numbers_they_gave_before_auto(case, engine):
    model, kw = _DRAW_CASES[case]
    ens = simulate(model, engine=engine, record_counts=True, record_every=0.5, **kw)
    assert int(ens.data["moves"].values.sum()) > 0
    assert _digest(ens) == _DRAWN_BEFORE_AUTO[(case, engine)]


def test_the_digest_sees_a_change_of_one_count():
    model, kw = _DRAW_CASES["paper_rho0.2"]
    ens = simulate(model, engine="micro", record_counts=True, record_every=0.5, **kw)
    ens.data["counts"].values[1, 5, 3] += 1
    assert _digest(ens) != _DRAWN_BEFORE_AUTO[("paper_rho0.2", "micro")]


def test_auto_is_the_rejection_free_engine_within_its_first_window():
    """A jammed-like start (rho = 0.05: a move in under 1.2 % of steps, below the
    break-even) begins rejection-free, its uniforms drawn as engine='rejection-free' draws
    them: from the same city (``initial``), a run that ends within that first window draws
    the very numbers of engine='rejection-free' (and not those of another engine, pairs)."""
    N = 40
    n = stochastic.agents_per_type(N, MODEL.K, 0.05)
    start = stochastic.counts_of_city(MODEL, stochastic.random_city(replicate_rng(1, 0), N,
                                                                    MODEL.K, n, n))
    kw = dict(N=N, rho=None, initial=start, t_max=30.0, replicates=3, seed=5,
              record_every=1.0, record_counts=True)
    auto = simulate(MODEL, engine="auto", **kw)
    free = simulate(MODEL, engine="rejection-free", **kw)
    assert 0 < auto.data["moves"].values.max() < stochastic._AUTO_RF_WINDOW
    np.testing.assert_array_equal(auto.data["counts"].values, free.data["counts"].values)
    np.testing.assert_array_equal(auto.unjamming_time.values, free.unjamming_time.values)
    assert auto.data.attrs["auto_pairs_time_fraction"] == 0.0
    pairs = simulate(MODEL, engine="pairs", **kw)
    assert not np.array_equal(pairs.data["counts"].values, free.data["counts"].values)


def _start_rate(model: WellMixed, N: int, rho: float, seed: int, replicate: int
                ) -> tuple[float, float]:
    """f and q of replicate ``replicate``'s random start (the city auto builds)."""
    rng = replicate_rng(seed, replicate)
    n = stochastic.agents_per_type(N, model.K, rho)
    counts = stochastic.random_counts(model, rng, N, n, n)
    q = 2 * n * (N * model.K - 2 * n) / (N * model.K) ** 2
    return stochastic.move_rate(stochastic._Statics(model, N * model.K), counts), q


def test_auto_switches_and_records_its_choice():
    """auto's first window follows the choice at the start (f from the counts against
    AUTO_SWITCH_RATIO q); a city that starts below it and unjams (rho = 0.13, N = 200)
    changes to pairs on the way, and the result says so."""
    N, rho, seed = 200, 0.13, 3
    runs = simulate(MODEL, N=N, rho=rho, t_max=2000, replicates=3, seed=seed)
    attrs = runs.data.attrs
    assert attrs["engine"] == "auto" and "rejection-free while" in attrs["auto_rule"]
    share = runs.data["pairs_time_fraction"].values
    switches = runs.data["engine_switches"].values
    for i in range(3):
        f, q = _start_rate(MODEL, N, rho, seed, i)
        first = stochastic.choose_engine(None, f, q)
        if switches[i] == 0:  # one engine throughout: the one the start called for
            assert share[i] == (1.0 if first == "pairs" else 0.0)
        else:
            assert 0.0 < share[i] < 1.0
    assert np.any((switches > 0) & (share > 0) & (share < 1))  # a switch did happen
    assert attrs["auto_pairs_time_fraction"] == pytest.approx(share.mean())
    assert attrs["auto_rejection_free_time_fraction"] == pytest.approx(1 - share.mean())
    assert attrs["auto_engine_switches"] == int(switches.sum())
    moving = simulate(MODEL, N=100, rho=0.5, t_max=300, replicates=2, seed=3)
    assert moving.data.attrs["auto_pairs_time_fraction"] == 1.0  # f/q near 0.7: pairs
    jammed = simulate(MODEL, N=100, rho=0.05, t_max=300, replicates=2, seed=3)
    assert jammed.data.attrs["auto_pairs_time_fraction"] == 0.0  # jammed: rejection-free
    assert "pairs_time_fraction" not in simulate(MODEL, N=20, rho=0.2, t_max=5,
                                                 engine="micro").data


def test_random_counts_follow_the_law_of_a_random_city():
    """engine='auto' draws a random city's counts without its residences
    (stochastic.random_counts). N = 20 patches of K = 4 (T = 2), 20 A's, 20 B's, 40
    vacancies, 4000 cities: every one holds all the agents; the mean number of patches in
    each state against its exact value N C(n_A, a) C(n_B, b) C(V, K-a-b) / C(NK, K),
    |z| < 4.5 for all 15 states (a correct draw fails one with probability 1e-4). The wrong
    variant draws each residence's type with fixed chances n / (N K) (with replacement):
    its cities do not hold the agents they should."""
    from math import comb

    model, N, n, R = WellMixed(4, 2), 20, 20, 4000
    NK, V = N * model.K, N * model.K - 2 * n
    st = model.states
    exact = np.array([N * comb(n, a) * comb(n, b) * comb(V, model.K - a - b) / comb(NK, model.K)
                      for a, b in zip(st.a, st.b, strict=True)])
    draws = np.array([stochastic.random_counts(model, replicate_rng(13, i), N, n, n)
                      for i in range(R)])
    np.testing.assert_array_equal(draws @ st.a, n)
    np.testing.assert_array_equal(draws @ st.b, n)
    np.testing.assert_array_equal(draws.sum(axis=1), N)
    sem = draws.std(axis=0, ddof=1) / np.sqrt(R)
    z = (draws.mean(axis=0) - exact) / np.where(sem > 0, sem, 1.0)
    assert np.all(np.abs(z) < 4.5), z
    assert np.ptp(exact) > 20 * sem.max()  # the states differ far beyond the tolerance

    def with_replacement(rng: np.random.Generator) -> np.ndarray:
        types = rng.choice(3, size=NK, p=[n / NK, n / NK, V / NK])
        occ = np.where(types == 0, 1, np.where(types == 1, 2, 0)).astype(np.int8)
        return stochastic.counts_of_city(model, occ)

    wrong = np.array([with_replacement(replicate_rng(13, i)) for i in range(200)])
    assert np.any(wrong @ st.a != n)


def test_move_rate_is_the_chance_that_a_step_moves():
    """move_rate against a direct count over all (N K)^2 ordered pairs of residences of a
    small city: the pairs (agent, vacancy in another patch) whose move the rule allows."""
    model, N = WellMixed(4, 2), 5
    rng = replicate_rng(2, 0)
    occ = stochastic.random_city(rng, N, model.K, 7, 7)
    counts = stochastic.counts_of_city(model, occ)
    ps = stochastic.patch_states(model, occ)
    st = model.states
    allowed = 0
    for r1 in range(N * model.K):
        for r2 in range(N * model.K):
            c, p1, p2 = occ[r1], r1 // model.K, r2 // model.K
            if c == 0 or occ[r2] != 0 or p1 == p2:
                continue
            other = st.b[ps[p2]] if c == 1 else st.a[ps[p2]]
            allowed += other < model.T
    f = stochastic.move_rate(stochastic._Statics(model, N * model.K), counts)
    assert 0 < allowed < (N * model.K) ** 2
    assert f == allowed / (N * model.K) ** 2


def test_choose_engine_follows_the_break_even_with_hysteresis():
    assert stochastic.AUTO_SWITCH_RATIO == pytest.approx(
        stochastic.AUTO_PAIRS_NS_PER_CANDIDATE / stochastic.AUTO_RF_NS_PER_MOVE)
    choose = stochastic.choose_engine
    q = 0.16
    f_star = stochastic.AUTO_SWITCH_RATIO * q
    for current in ("pairs", "rejection-free", None):
        assert choose(current, 0.5 * f_star, q) == "rejection-free"
        assert choose(current, 2.0 * f_star, q) == "pairs"
    for current in ("pairs", "rejection-free"):
        assert choose(current, f_star, q) == current  # inside the band
    assert choose(None, 1.1 * f_star, q) == "rejection-free"  # the start: as rejection-free
    assert choose(None, 1.2 * f_star, q) == "pairs"
    # the break-even moves with q: the same f calls for pairs when q is small
    assert choose("rejection-free", f_star, q / 4) == "pairs"


def test_a_stopped_rejection_free_window_is_the_run_up_to_its_boundary():
    """The kernel stopped at step B consumed the same numbers as the whole run up to B:
    the same records up to B; and the move whose waiting time it discarded is the whole
    run's first move after B (counts change there, not before)."""
    N, B = 30, 137
    n = stochastic.agents_per_type(N, MODEL.K, 0.2)
    rec = np.arange(0, 400 + 1, dtype=np.int64)  # every step
    out = []
    for stop in (-1, B):
        rng = replicate_rng(4, 0)
        counts = stochastic.counts_of_city(MODEL, stochastic.random_city(rng, N, MODEL.K, n, n))
        s = stochastic._Statics(MODEL, N * MODEL.K)
        rec_counts = np.zeros((len(rec), MODEL.n_states), dtype=np.int64)
        ctl, xsum = stochastic._new_ctl(counts, s.weights, 0.25, N)
        _kernels.rejection_free_advance(
            rng.random(4000), counts, s.factor, s.level_of, s.members, s.n_members, s.same,
            s.minusA, s.minusB, s.plusA, s.plusB, s.r_o, s.r_d, s.r_pair, s.weights, s.NK2,
            0.25 * N, rec, rec_counts, ctl, xsum, 1 << 20, stop)
        out.append((rec_counts, ctl.copy()))
    (whole, ctl_whole), (part, ctl_part) = out
    assert ctl_whole[_kernels.STATUS] == _kernels.DONE
    assert ctl_part[_kernels.STATUS] == _kernels.STOPPED and ctl_part[_kernels.STEP] == B
    np.testing.assert_array_equal(part[:B + 1], whole[:B + 1])
    assert not part[B + 1:].any()  # nothing recorded past the boundary
    nxt = int(ctl_part[_kernels.DISCARDED])
    assert nxt > B
    np.testing.assert_array_equal(whole[nxt - 1], whole[B])
    assert not np.array_equal(whole[nxt], whole[nxt - 1])


def test_cli_default_engine_is_auto(capsys):
    assert main(["simulate", "wellmixed", "--N", "30", "--rho", "0.2", "--t-max", "5",
                 "--seed", "2", "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    f, q = _start_rate(MODEL, 30, 0.2, 2, 0)  # one window (150 steps): the start's choice
    first = stochastic.choose_engine(None, f, q)
    assert payload["engine"] == "auto"
    assert payload["pairs_time_fraction"] == (1.0 if first == "pairs" else 0.0)
    runs = simulate(MODEL, N=30, rho=0.2, t_max=5, seed=2)
    assert payload["x_final"] == [pytest.approx(float(runs.x.values[0, -1]))]


def test_pairs_geometric_tables_are_the_geometric_law():
    q = 0.16
    cdf, guide = stochastic.geometric_tables(q)
    g = np.arange(len(cdf))
    np.testing.assert_allclose(cdf, 1 - (1 - q) ** g, rtol=1e-13, atol=1e-16)
    # guide[c]: the smallest g with cdf[g] > c / m
    m = len(guide)
    for c in (0, 1, m // 3, m - 1):
        assert cdf[guide[c]] > c / m >= cdf[guide[c] - 1]
    with pytest.raises(SchellingError, match="0 < q < 1"):
        stochastic.geometric_tables(0.0)


def test_pairs_engine_skips_exactly_the_idle_steps():
    """A city where no move is possible but agents and vacancies exist: every candidate is
    refused, the counts never change, and the run still reaches t_max."""
    counts = np.zeros(MODEL.n_states, dtype=int)
    counts[MODEL.states.of_counts(3, 3)] = 50
    runs = simulate(MODEL, N=50, rho=None, t_max=200, initial=counts, seed=1, engine="pairs")
    assert runs.data["moves"].values[0] == 0
    np.testing.assert_array_equal(runs.final_counts.values[0], counts)


def test_cli_summary_of_one_replicate_has_no_nan(capsys):
    argv = ["simulate", "wellmixed", "--N", "100", "--rho", "0.1", "--t-max", "10", "--seed", "1"]
    assert main(argv) == 0
    one = capsys.readouterr().out
    assert "nan" not in one and "1 replicate: no sem" in one
    assert main([*argv, "--replicates", "3"]) == 0
    assert "(sem) over 3 replicates" in capsys.readouterr().out
