"""Statistical checks of engine="auto" of Model A (schelling.wellmixed.stochastic.run_auto).

auto hands the city from one exact engine to the other at window boundaries. That is exact
only if time is handled right there, so the tests force a switch at every window, with
windows of a few steps, and compare with the exact law of a tiny city, with the micro
engine, and (the default windows) with the mean field. The pairs engine, auto's other
half, is checked against the exact law too, with a wrong variant of its own. Two wrong
handovers are kept here and shown to fail the same tests:

- ``keep_crossing_wait``: at the end of a rejection-free window, instead of discarding the
  waiting time that crosses the boundary, the clock is moved on to the step it drew (the
  move itself is lost, as it must be once the state is handed over): the process then
  waits too long for its moves.
- ``double_count_time``: at a switch, the steps of the window just run are added to the
  clock a second time (as a handover that adds the window's length to a clock the engine
  had already moved on would): the moves come too slowly.

Fixed seeds; each tolerance follows from the standard error (stated at each test).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from schelling import rules
from schelling.seeds import replicate_rng
from schelling.wellmixed import WellMixed, _kernels, meanfield, stochastic
from schelling.wellmixed.observables import interface_density
from schelling.wellmixed.stochastic import simulate

MODEL = WellMixed(K=9, T=3)
TINY = WellMixed(K=4, T=2)


def _alternate(current: str | None, f: float, q: float) -> str:
    """Switch at every window (the test's choice, not the package's; the first window
    rejection-free)."""
    return "pairs" if current == "rejection-free" else "rejection-free"


def keep_crossing_wait(ctl: np.ndarray, window_start: int) -> None:
    """Wrong: the crossing waiting time is kept, i.e. the clock jumps to its move."""
    if ctl[_kernels.STATUS] == _kernels.STOPPED and ctl[_kernels.DISCARDED] >= 0:
        ctl[_kernels.STEP] = ctl[_kernels.DISCARDED]  # (a window that crossed its boundary)


def double_count_time(ctl: np.ndarray, window_start: int) -> None:
    """Wrong: the window just run is counted twice on the clock."""
    ctl[_kernels.STEP] += ctl[_kernels.STEP] - window_start


def _auto_runs(model: WellMixed, N: int, rho: float | None, counts0: np.ndarray | None,
               rec_steps: np.ndarray, R: int, seed: int, handover=None, pairs_window: int = 1,
               rf_window: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """counts (replicate, record, state) and moves (replicate) of R runs of run_auto
    switching at every window."""
    statics = stochastic._Statics(model, N * model.K)
    out = np.zeros((R, len(rec_steps), model.n_states), dtype=np.int64)
    moves = np.zeros(R)
    switches = 0
    for i in range(R):
        rng = replicate_rng(seed, i)
        if counts0 is None:
            n = stochastic.agents_per_type(N, model.K, rho)
            counts = stochastic.counts_of_city(model, stochastic.random_city(rng, N, model.K,
                                                                             n, n))
        else:
            counts = counts0.copy()
        run = stochastic.run_auto(model, counts, rec_steps, rng, 0.25, statics=statics,
                                  choose=_alternate, pairs_window=pairs_window,
                                  rf_window=rf_window, handover=handover)
        out[i] = run.counts
        moves[i] = run.moves
        switches += run.switches
    assert switches > 2 * R  # the runs did switch, again and again
    return out, moves


# --------------------------------------------------------------------------------------
# the exact law of a tiny city
# --------------------------------------------------------------------------------------
def _tiny_start() -> np.ndarray:
    counts = np.zeros(TINY.n_states, dtype=np.int64)
    counts[TINY.states.of_counts(1, 1)] = 3
    return counts


def test_auto_switching_at_every_window_follows_the_exact_law(exact_law):
    """N = 3 patches of K = 4, T = 2, from three patches (1 A, 1 B, 2 vacancies); the law
    of the counts after 8, 16 and 24 steps, exactly, from powers of the transition matrix.
    auto switches engine at every window (pairs: one candidate expected, 4 steps;
    rejection-free: one move expected). Chi-square goodness of fit on 4000 runs at each
    time: a correct engine fails one of the three with probability 3e-4;
    ``double_count_time`` is rejected at p < 1e-10 at every time by the same test.
    (``keep_crossing_wait`` is not: this chain forgets its start within a few steps, so a
    slower clock hardly shows; the next test catches it.)"""
    N, R = 3, 4000
    rec = np.array([8, 16, 24], dtype=np.int64)
    states, where, M = exact_law.chain(TINY, _tiny_start(), exact_law.residence_step)
    e0 = np.zeros(len(states))
    e0[0] = 1.0

    def pvalues(counts: np.ndarray) -> list[float]:
        out = []
        for j, steps in enumerate(rec):
            p = e0 @ np.linalg.matrix_power(M, int(steps))
            observed = np.bincount([where[exact_law.key(c)] for c in counts[:, j]],
                                   minlength=len(states))
            big = p * R >= 5  # pool the rare states into one bin (if any)
            obs, exp = observed[big], p[big] * R
            if not big.all():
                obs, exp = np.append(obs, observed[~big].sum()), np.append(exp, p[~big].sum() * R)
            out.append(stats.chisquare(obs, exp).pvalue)
        return out

    right, _ = _auto_runs(TINY, N, None, _tiny_start(), rec, R, seed=31)
    assert min(pvalues(right)) > 1e-4
    bad, _ = _auto_runs(TINY, N, None, _tiny_start(), rec, R, seed=31,
                        handover=double_count_time)
    assert max(pvalues(bad)) < 1e-10


# --------------------------------------------------------------------------------------
# against the micro engine, and the mean field
# --------------------------------------------------------------------------------------
def test_auto_switching_at_every_window_matches_the_micro_engine():
    """N = 30, rho = 0.2, x at t = 2, 8 and 20 and the moves up to t = 20: auto switching
    at every window (pairs: 19 steps; rejection-free: one move expected) against the micro
    engine, 600 runs each. Two-sample z test of the means, |z| < 3.9 (a correct engine
    fails one of the four with probability 4e-4) and KS tests at p > 1e-4. Both wrong
    handovers give |z| > 6 (keep_crossing_wait: the moves about 10 standard errors short;
    double_count_time: far more)."""
    N, rho, R = 30, 0.2, 600
    times = np.array([2.0, 8.0, 20.0])
    rec = np.append(stochastic._steps_of(times, N), int(times[-1] * N))
    ens = simulate(MODEL, N=N, rho=rho, t_max=times[-1], t_eval=times, replicates=R,
                   seed=41, engine="micro")
    micro = np.column_stack([ens.x.values, ens.data["moves"].values])

    def observed(runs: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        counts, moves = runs
        return np.column_stack([interface_density(MODEL, counts[:, :-1, :] / N), moves])

    def z(x: np.ndarray) -> np.ndarray:
        return (x.mean(axis=0) - micro.mean(axis=0)) / np.hypot(
            x.std(axis=0, ddof=1), micro.std(axis=0, ddof=1)) * np.sqrt(R)

    right = observed(_auto_runs(MODEL, N, rho, None, rec, R, seed=42, pairs_window=3))
    assert np.all(np.abs(z(right)) < 3.9), z(right)
    for j in range(micro.shape[1]):
        assert stats.ks_2samp(right[:, j], micro[:, j]).pvalue > 1e-4
    for wrong in (keep_crossing_wait, double_count_time):
        bad = observed(_auto_runs(MODEL, N, rho, None, rec, R, seed=42, pairs_window=3,
                                  handover=wrong))
        assert np.abs(z(bad)).max() > 6, (wrong.__name__, z(bad))


@pytest.mark.parametrize(("rho", "engine_mostly", "times"),
                         [(0.3, "pairs", [0.0, 10.0, 25.0, 50.0, 100.0, 150.0]),
                          (0.05, "rejection-free", [0.0, 20.0, 50.0, 100.0, 200.0, 500.0])])
def test_default_auto_agrees_with_the_mean_field_at_N1000(rho, engine_mostly, times):
    """The default engine (auto, its own windows and choice) at N = 1000: |mean - x_MF| <=
    4 sem + 1/N at every time (1/N: the finite-N bias, about 0.3/N at rho = 0.2; see
    test_wellmixed_simulation.py). At rho = 0.3 (10 % of steps move, q = 0.21) auto runs
    pairs after its first, short window (1024 moves, about 10 units of time); at rho = 0.05
    (under 1 %) rejection-free: the test checks the choice too."""
    N, R = 1000, 100 if engine_mostly == "pairs" else 200
    t = np.array(times)
    x_mf = np.asarray(meanfield.integrate(MODEL, rho, t_max=float(t[-1]), t_eval=t).x)
    runs = simulate(MODEL, N=N, rho=rho, t_max=t[-1], t_eval=t, replicates=R, seed=51)
    assert runs.data.attrs["engine"] == "auto"
    share = runs.data.attrs["auto_pairs_time_fraction"]
    assert share > 0.85 if engine_mostly == "pairs" else share < 0.1
    gap = np.abs(runs.x_mean.values - x_mf)
    sem = runs.x_sem.values
    assert np.all(gap <= 4 * sem + 1.0 / N), (gap, sem)
    assert np.ptp(x_mf) > 5 * (4 * sem.max() + 1.0 / N)  # the comparison has teeth


def test_pairs_engine_follows_the_exact_law(exact_law, monkeypatch):
    """engine="pairs" on the tiny city: the law of the counts after 4, 8 and 12 steps,
    chi-square on 30000 runs (a correct engine fails one of three with probability 3e-4).
    The wrong variant draws its two residences without replacement (q = n_agents V /
    (NK (NK - 1))): its clock runs 9 % fast at N K = 12, and the same test rejects it at
    p < 1e-10 (p = 5e-18 at 8 steps with this seed)."""
    N, R = 3, 30000
    steps = [4, 8, 12]
    t = np.array(steps, dtype=float) / N
    states, where, M = exact_law.chain(TINY, _tiny_start(), exact_law.residence_step)
    e0 = np.zeros(len(states))
    e0[0] = 1.0

    def pvalues() -> list[float]:
        runs = simulate(TINY, N=N, rho=None, t_max=t[-1], t_eval=t, initial=_tiny_start(),
                        replicates=R, seed=61, engine="pairs", record_counts=True)
        out = []
        for j in range(len(t)):
            p = e0 @ np.linalg.matrix_power(M, steps[j])
            observed = np.bincount([where[exact_law.key(c)]
                                    for c in runs.data["counts"].values[:, j]],
                                   minlength=len(states))
            big = p * R >= 5
            obs, exp = observed[big], p[big] * R
            if not big.all():
                obs, exp = np.append(obs, observed[~big].sum()), np.append(exp, p[~big].sum() * R)
            out.append(stats.chisquare(obs, exp).pvalue)
        return out

    assert min(pvalues()) > 1e-4
    right_tables = stochastic.geometric_tables
    NK = N * TINY.K
    monkeypatch.setattr(stochastic, "geometric_tables",
                        lambda q: right_tables(q * NK / (NK - 1)))
    assert min(pvalues()) < 1e-10


def _windows(model: WellMixed, monkeypatch, growth: int) -> tuple[int, int]:
    """Windows run_auto needs for 0 .. 2000 (N = 200, rho = 0.3) while its choice never
    changes, with windows growing up to ``growth`` base lengths; and the moves made."""
    monkeypatch.setattr(stochastic, "_AUTO_GROWTH", growth)
    calls = []

    def stay(engine, f, q):
        calls.append(engine)
        return engine or "rejection-free"

    rng = replicate_rng(5, 0)
    n = stochastic.agents_per_type(200, model.K, 0.3)
    counts = stochastic.counts_of_city(model, stochastic.random_city(rng, 200, model.K, n, n))
    run = stochastic.run_auto(model, counts, np.array([0, 2000 * 200]), rng, 0.25,
                              choose=stay, rf_window=256)
    return len(calls), run.moves


def test_auto_windows_grow_while_the_choice_holds(monkeypatch):
    """A long run in one regime pays for few windows: each is twice the one before, up to
    _AUTO_GROWTH base lengths (without growth, one window per base length of moves)."""
    model = WellMixed(9, 3)
    grown, moves = _windows(model, monkeypatch, 64)
    flat, _ = _windows(model, monkeypatch, 1)  # the wrong variant: windows never grow
    assert moves > 100 * 256  # a long run: many base lengths of moves
    assert grown <= 6 + moves / (64 * 256)  # the doubling, then windows of 64 base lengths
    assert flat >= moves / (4 * 256)  # at most 4 base lengths a window without growth


# --------------------------------------------------------------------------------------
# the numbers an engine keeps from one of its windows to its next
# --------------------------------------------------------------------------------------
def _reuse_crossing_number(window, at_ctl: int):
    """Wrong: after a window that stopped at its boundary, the number that drew the waiting
    time across it is handed to the next window again (as a buffer kept one number too
    far back would), instead of being dropped with the waiting time it drew."""
    def wrong(*args, **kwargs):
        window(*args, **kwargs)
        ctl, numbers = args[at_ctl], args[at_ctl + 2]  # (ctl, xsum, numbers, ...)
        if ctl[_kernels.STATUS] == _kernels.STOPPED and numbers.pos > 0:
            numbers.pos -= 1
    return wrong


@pytest.mark.parametrize(("engine", "window", "at_ctl"), [("rejection-free", "_rf_window", 5),
                                                          ("pairs", "_pairs_window", 6)])
def test_numbers_kept_across_windows_leave_the_law_unchanged(engine, window, at_ctl,
                                                             monkeypatch):
    """run_auto keeps the random numbers an engine drew and did not use for its next window.
    N = 30, rho = 0.2: auto staying with one engine in windows of about one move
    (rejection-free) or one candidate (pairs), dozens of windows a run, against the micro
    engine: x at t = 2, 8 and 20 and the moves up to t = 20, 600 runs each, two-sample z of
    the means |z| < 3.9 (a correct engine fails one of the four with probability 4e-4).
    The wrong variant hands the number that drew the crossing waiting time to the next
    window again: its waits are too long, |z| > 6."""
    N, rho, R = 30, 0.2, 600
    monkeypatch.setattr(stochastic, "_AUTO_GROWTH", 1)  # windows that never grow
    times = np.array([2.0, 8.0, 20.0])
    rec = np.append(stochastic._steps_of(times, N), int(times[-1] * N))
    ens = simulate(MODEL, N=N, rho=rho, t_max=times[-1], t_eval=times, replicates=R,
                   seed=41, engine="micro")
    micro = np.column_stack([ens.x.values, ens.data["moves"].values])
    statics = stochastic._Statics(MODEL, N * MODEL.K)
    n = stochastic.agents_per_type(N, MODEL.K, rho)

    def observed() -> np.ndarray:
        out = np.zeros((R, 4))
        windows = 0
        for i in range(R):
            rng = replicate_rng(43, i)
            counts = stochastic.counts_of_city(MODEL, stochastic.random_city(rng, N, MODEL.K,
                                                                             n, n))
            calls = []

            def stay(current, f, q, calls=calls):
                calls.append(current)
                return engine

            run = stochastic.run_auto(MODEL, counts, rec, rng, 0.25, statics=statics,
                                      choose=stay, pairs_window=1, rf_window=1)
            assert run.switches == 0
            windows += len(calls)
            out[i, :3] = interface_density(MODEL, run.counts[:-1] / N)
            out[i, 3] = run.moves
        assert windows > 20 * R  # many windows: many numbers kept across a boundary
        return out

    def z(x: np.ndarray) -> np.ndarray:
        return (x.mean(axis=0) - micro.mean(axis=0)) / np.hypot(
            x.std(axis=0, ddof=1), micro.std(axis=0, ddof=1)) * np.sqrt(R)

    right = observed()
    assert np.all(np.abs(z(right)) < 3.9), z(right)
    monkeypatch.setattr(stochastic, window,
                        _reuse_crossing_number(getattr(stochastic, window), at_ctl))
    bad = observed()
    assert np.abs(z(bad)).max() > 6, z(bad)


# --------------------------------------------------------------------------------------
# counted candidates: after the unjamming, a stretch's candidates are binomial in number
# --------------------------------------------------------------------------------------
class _ExpectedCount:
    """Wrong: a stretch of S steps gets round(q S) candidates, the expected number, instead
    of a binomial (S, q) number of them (the rest of the generator as it is)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def binomial(self, n: int, p: float) -> int:
        return round(n * p)


def test_counted_candidates_follow_the_exact_law(exact_law, monkeypatch):
    """The tiny city (as above), unjammed from the start (threshold 2), auto in pairs
    windows whose every stretch between records is counted (_AUTO_COUNT_MIN = 1): a
    binomial number of candidates per stretch, applied by the pairs_candidates kernel. The
    law of the counts after 8, 16 and 24 steps, chi-square on 4000 runs (a correct engine
    fails one of the three with probability 3e-4); a stretch given its expected number of
    candidates (``_ExpectedCount``) is rejected at p < 1e-10 after 8 steps."""
    N, R = 3, 4000
    rec = np.array([8, 16, 24], dtype=np.int64)
    states, where, M = exact_law.chain(TINY, _tiny_start(), exact_law.residence_step)
    e0 = np.zeros(len(states))
    e0[0] = 1.0
    monkeypatch.setattr(stochastic, "_AUTO_COUNT_MIN", 1)
    statics = stochastic._Statics(TINY, N * TINY.K)
    counted = []
    count_stretch = stochastic._count_stretch

    def counting(*args):
        counted.append(1)
        return count_stretch(*args)

    monkeypatch.setattr(stochastic, "_count_stretch", counting)

    def pvalues() -> list[float]:
        runs = np.zeros((R, len(rec), TINY.n_states), dtype=np.int64)
        for i in range(R):
            run = stochastic.run_auto(TINY, _tiny_start(), rec, replicate_rng(71, i), 2.0,
                                      statics=statics, choose=lambda c, f, q: "pairs")
            runs[i] = run.counts
        out = []
        for j, steps in enumerate(rec):
            p = e0 @ np.linalg.matrix_power(M, int(steps))
            observed = np.bincount([where[exact_law.key(c)] for c in runs[:, j]],
                                   minlength=len(states))
            big = p * R >= 5
            obs, exp = observed[big], p[big] * R
            if not big.all():
                obs, exp = np.append(obs, observed[~big].sum()), np.append(exp, p[~big].sum() * R)
            out.append(stats.chisquare(obs, exp).pvalue)
        return out

    assert min(pvalues()) > 1e-4
    assert len(counted) >= 3 * R  # every stretch was counted
    monkeypatch.setattr(stochastic, "_count_stretch",
                        lambda pairs, s, counts, rec_steps, rec_counts, ctl, words, rng, *rest:
                        count_stretch(pairs, s, counts, rec_steps, rec_counts, ctl, words,
                                      _ExpectedCount(rng), *rest))
    assert pvalues()[0] < 1e-10  # (p = 3e-39 after 8 steps; the chain forgets by 24)


@pytest.mark.parametrize(("model", "threshold", "seed"), [
    (MODEL, 0.25, 81),
    (WellMixed(9, rule=rules.logit(0.3), phi=0.4), 0.4, 91)], ids=["paper", "logit-phi0.4"])
def test_default_auto_with_counted_stretches_matches_the_micro_engine(model, threshold, seed,
                                                                      monkeypatch):
    """The default engine (its own choice, windows and counted stretches) against the micro
    engine at N = 100, rho = 0.3, 300 runs each: x at t = 100, 200, 400, 700 and 1000, the
    moves up to t = 1000 and the unjamming time, two-sample z of the means |z| < 4 (a
    correct engine fails one of the seven with probability 4e-4); the paper's rule, and a
    rule with probabilities between 0 and 1 (logit, a fraction 0.4 of A's: one more word
    per candidate that may move). The runs unjam early and count the candidates of most
    stretches after it (checked)."""
    N, rho, R = 100, 0.3, 300
    t = np.array([100.0, 200.0, 400.0, 700.0, 1000.0])
    counted = []
    count_stretch = stochastic._count_stretch

    def counting(*args):
        counted.append(1)
        return count_stretch(*args)

    monkeypatch.setattr(stochastic, "_count_stretch", counting)

    def observed(engine: str) -> np.ndarray:
        ens = simulate(model, N=N, rho=rho, t_max=t[-1], t_eval=t, replicates=R, seed=seed,
                       engine=engine, jam_threshold=threshold)
        assert np.all(np.isfinite(ens.unjamming_times))
        return np.column_stack([ens.x.values, ens.moves, ens.unjamming_times])

    micro, auto = observed("micro"), observed("auto")
    assert len(counted) >= 3 * R  # most stretches after the unjamming were counted
    z = (auto.mean(axis=0) - micro.mean(axis=0)) / np.hypot(
        auto.std(axis=0, ddof=1), micro.std(axis=0, ddof=1)) * np.sqrt(R)
    assert np.all(np.abs(z) < 4), z
