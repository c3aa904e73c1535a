"""The activation study: its two laws recovered from synthetic counts, its errors, its grid."""

from __future__ import annotations

import math

import numpy as np
import pytest

from schelling.errors import SchellingError
from schelling.studies import activation as act
from schelling.wellmixed.stochastic import agents_per_type

DELTAS = (-0.006, -0.004, -0.0025)
SIZES = {-0.006: (100, 180, 320, 560, 1000, 1800, 3200),
         -0.004: (200, 360, 640, 1100, 2000, 3600, 6400),
         -0.0025: (500, 900, 1600, 2800, 5000, 9000, 16000)}
CITIES = 3000


def _design():
    group = np.array([d for d in DELTAS for _ in SIZES[d]], dtype=float)
    N = np.array([n for d in DELTAS for n in SIZES[d]], dtype=float)
    return group, N, np.full(N.size, float(CITIES))


def _points(group, N, n, k):
    return [{"delta": float(g), "delta_effective": float(g), "N": int(s), "cities": int(c),
             "unjammed": int(u), "absorbed": int(c - u), "undecided": 0}
            for g, s, c, u in zip(group, N, n, k)]


#: an activation law whose rate grows like |delta|^(3/2) (a barrier of a saddle-node)
ACT_TRUE = {-0.006: (math.log(0.12), 1.2), -0.004: (math.log(0.12), 0.65),
            -0.0025: (math.log(0.12), 0.32)}
TAIL_TRUE = (0.105, 0.17)


def _draw_activation(rng):
    group, N, n = _design()
    p = np.concatenate([act.p_activation(ACT_TRUE[d], N[group == d]) for d in DELTAS])
    return group, N, n, rng.binomial(n.astype(int), p)


def _draw_tail(rng):
    group, N, n = _design()
    return group, N, n, rng.binomial(n.astype(int), act.p_tail(TAIL_TRUE, group, N))


def test_counts_drawn_from_exp_minus_cN_prefer_activation():
    group, N, n, k = _draw_activation(np.random.default_rng(11))
    out = act.compare(_points(group, N, n, k), bootstrap=60, seed=3)
    assert out["delta_aic"] < -10  # activation has 6 parameters against 2, and still wins
    assert out["p_if_tail"] < 0.05  # the tail would rarely fit this badly
    assert out["p_if_activation"] > 0.05
    fit = out["activation"]
    for d in DELTAS:  # the rates come back within three Fisher errors
        i = fit.names.index(f"c[{d:g}]")
        assert abs(fit.values[i] - ACT_TRUE[d][1]) < 3 * fit.errors[i]


def test_counts_drawn_from_the_gaussian_tail_prefer_the_tail():
    group, N, n, k = _draw_tail(np.random.default_rng(12))
    out = act.compare(_points(group, N, n, k), bootstrap=60, seed=4)
    assert out["delta_aic"] > 4
    assert out["p_if_activation"] < 0.05
    assert out["p_if_tail"] > 0.05
    tail = out["tail"]
    for value, truth, err in zip(tail.values, TAIL_TRUE, tail.errors):
        assert abs(value - truth) < 3 * err
    assert 0.05 < tail.gof_p() < 1.0 or tail.deviance < 2 * tail.dof + 10


def _wrong_fisher_errors(grad, p, n):
    """A plausible mistake: the information weighted by n p (1 - p) instead of
    n / (p (1 - p))."""
    info = (grad * (n * p * (1 - p))[:, None]).T @ grad
    return np.sqrt(np.diag(np.linalg.inv(info)))


@pytest.mark.statistical
def test_fisher_errors_are_the_spread_of_the_estimates():
    rng = np.random.default_rng(5)
    fits = []
    for _ in range(150):
        group, N, n, k = _draw_tail(rng)
        fits.append(act.fit_tail(group, N, k, n))
    values = np.array([f.values for f in fits])
    spread = values.std(axis=0, ddof=1)
    errors = np.array([f.errors for f in fits]).mean(axis=0)
    # the sd of 150 estimates is known to about 1/sqrt(2 * 149) = 6%: allow 4 of those
    assert np.all(np.abs(errors / spread - 1) < 0.24), (errors, spread)
    group, N, n, _ = _draw_tail(rng)
    z = act._tail_z(TAIL_TRUE, group, N)
    phi = np.exp(-z * z / 2) / math.sqrt(2 * math.pi)
    p = act.p_tail(TAIL_TRUE, group, N)
    grad = np.column_stack([-phi * z / TAIL_TRUE[0], -phi * N ** act.MIDPOINT_POWER /
                            TAIL_TRUE[0]])
    right = act._fisher_errors(grad, p, n)
    wrong = _wrong_fisher_errors(grad, p, n)
    assert np.all(np.abs(right / spread - 1) < 0.24)
    assert np.any(np.abs(wrong / spread - 1) > 0.24)  # the mistake fails the same check


def test_fit_at_the_truth_has_the_chi2_deviance_of_its_degrees_of_freedom():
    rng = np.random.default_rng(6)
    dev = []
    for _ in range(60):
        group, N, n, k = _draw_activation(rng)
        dev.append(act.fit_activation(group, N, k, n).deviance)
    dof = len(N) - 6
    # mean of chi^2_dof is dof, its sd over 60 fits sqrt(2 dof / 60)
    assert abs(np.mean(dev) - dof) < 4 * math.sqrt(2 * dof / 60)


def test_matched_sizes_realise_the_distance_closely():
    for delta in DELTAS:
        for target in (100, 500, 3000):
            N = act.matched_N(target, delta)
            assert abs(N - target) <= 0.04 * target + 1
            rho = act.RHO_C_K9_T3 + delta
            miss = abs(1 - 2 * agents_per_type(N, 9, rho) / (N * 9) - rho)
            plain = abs(1 - 2 * agents_per_type(target, 9, rho) / (target * 9) - rho)
            assert miss <= plain
            assert miss < 0.02 * abs(delta) or target == 100


def test_the_declared_grid_pins_the_engine_and_spans_a_decade_and_a_half():
    specs = act.grid()
    assert len(specs) == len(act.FULL)
    for spec in specs.values():
        assert spec.kind == "wellmixed.unjamming"
        assert spec.fixed["engine"] == act.ENGINE and spec.fixed["predict"] is False
        assert spec.seed == act.SEED
    for d in {p.delta for p in act.FULL}:
        sizes = [p.N for p in act.FULL if p.delta == d]
        assert max(sizes) / min(sizes) >= 10 ** 1.5
    assert all(s.fixed["engine"] == "auto" for s in act.grid(quick=True,
                                                             engine="auto").values())


@pytest.mark.parametrize("points, message", [
    ([act.Point(0.001, 100, 5)], "below the jamming point"),
    ([act.Point(-0.004, 1, 5)], "N must be"),
    ([act.Point(-0.004, 100, 0)], "replicates"),
    ([act.Point(-0.004, 100, 5), act.Point(-0.004, 100, 6)], "repeats"),
    ([], "at least one"),
])
def test_bad_grids_get_a_clear_error(points, message):
    with pytest.raises(SchellingError, match=message):
        act.grid(points=points)


def test_summary_round_trips_and_bad_files_get_a_clear_error(tmp_path):
    summary = {"study": "x", "engine": "rejection-free", "seed": 1, "points": [
        {"delta": -0.004, "N": 200, "cities": 10, "unjammed": 1}]}
    path = act.save_summary(summary, tmp_path / "s.json")
    assert act.load_summary(path) == summary
    (tmp_path / "bad.json").write_text("{", encoding="utf-8")
    with pytest.raises(SchellingError, match="cannot read"):
        act.load_summary(tmp_path / "bad.json")
    with pytest.raises(SchellingError, match="no sweep folder"):
        act.summarise(tmp_path / "nowhere")
    with pytest.raises(SchellingError, match="no sweep folder"):
        act.summarise(tmp_path)


@pytest.mark.integration
def test_a_tiny_grid_runs_end_to_end_and_resumes(tmp_path):
    points = [act.Point(-0.006, 100, 12), act.Point(-0.006, 300, 12),
              act.Point(-0.004, 200, 12)]
    summary = act.compute(tmp_path, points=points, workers=1, progress=False)
    assert [(r["delta"], r["N"]) for r in summary["points"]] == \
        sorted((p.delta, p.N) for p in points)
    for r in summary["points"]:
        assert r["cities"] == 12 == r["unjammed"] + r["absorbed"] + r["undecided"]
        assert abs(r["delta_effective"] - r["delta"]) < 1 / (r["N"] * 9)
    assert summary["engine"] == act.ENGINE and summary["seed"] == act.SEED
    again = act.compute(tmp_path, points=points, workers=1, progress=False)
    assert again["points"] == summary["points"]  # resumed: the same cities, none rerun
    result = act.analysis(summary, bootstrap=0)
    text = act.markdown(result)
    assert text.count("\n| -0.00") == 3 and "ΔAIC" in text


def test_follow_city_draws_with_the_engine_it_is_given():
    from schelling.wellmixed import WellMixed
    from schelling.wellmixed.unjamming import follow_city

    model, rho = WellMixed(9, 3), act.RHO_C_K9_T3 - 0.004

    def fates(**kw):
        return [follow_city(model, 100, rho, 2000.0, seed=3, replicate=i, predict=False, **kw)
                for i in range(4)]

    def key(f):
        return (f.status, f.moves, f.unjamming_time, f.absorption_time)

    default, auto = fates(), fates(engine="auto")
    assert [key(f) for f in default] == [key(f) for f in auto]  # the default stays auto
    rf, micro = fates(engine="rejection-free"), fates(engine="micro")
    assert [key(f) for f in rf] != [key(f) for f in micro]  # the engine reaches simulate
    assert [key(f) for f in rf] == [key(f) for f in fates(engine="rejection-free")]


def test_the_sweep_kind_takes_an_engine_and_refuses_an_unknown_one():
    from schelling.sweep import SweepSpec

    base = {"sweep": {"kind": "wellmixed.unjamming", "replicates": 1, "seed": 1},
            "fixed": {"N": 100, "t_max": 100.0}, "grid": {"rho": [0.07]}}
    SweepSpec.from_dict({**base, "fixed": {**base["fixed"], "engine": "micro"}})
    with pytest.raises(SchellingError, match="engine must be one of"):
        SweepSpec.from_dict({**base, "fixed": {**base["fixed"], "engine": "warp"}})


def test_leaving_out_an_outlier_moves_the_verdict_most():
    group, N, n, k = _draw_tail(np.random.default_rng(13))
    k = k.copy()
    k[3] = 3 * k[3] + 60  # one point far above either law
    pts = _points(group, N, n, k)
    out = act._leave_one_out(pts)
    full = act.compare(pts, bootstrap=0)["delta_aic"]
    swing = [abs(r["delta_aic"] - full) for r in out]
    worst = out[int(np.argmax(swing))]
    assert (worst["delta"], worst["N"]) == (pts[3]["delta"], pts[3]["N"])
