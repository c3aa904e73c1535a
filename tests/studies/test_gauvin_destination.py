"""The destination study (schelling.studies.gauvin_destination): its runs, resuming, the
threshold criterion and the tables."""

from fractions import Fraction

import numpy as np
import pytest

from schelling.errors import SchellingError
from schelling.lattice import Lattice
from schelling.studies import gauvin_destination as gd

TINY = gd.Settings(rhos=(0.2,), offsets=(-1, 0), t_maxes=(3.0, 6.0), runs=3, L=10)


def test_tolerances_around_theirs():
    st = gd.Settings()
    assert st.tolerances(0.2) == (Fraction(1, 4), Fraction(2, 7), Fraction(1, 3), Fraction(3, 8))
    assert st.tolerances(0.46) == (Fraction(0), Fraction(1, 8), Fraction(1, 7))  # 0 is the end


def test_a_run_passes_through_its_shorter_self():
    """The t = 6 record of a run is the run to 6 made in one go; the t = 3 record its
    midpoint: the long run extends the short one, it does not redraw it."""
    row = gd.one_run(TINY, "choose", 0.2, Fraction(1, 3), 1, seed=4)
    lat = Lattice(10, T=1 / 3, rule="gauvin", boundary="free", destination="choose")
    for k, t in enumerate((3.0, 6.0)):
        run = lat.run().start(0.2, 4, 1)
        run.advance(round(t * run.steps_per_unit))
        assert row["s"][k] == run.s and row["x"][k] == run.x
        assert row["frozen"][k] == run.frozen


def test_measure_resumes_and_summarises(tmp_path):
    cache = tmp_path / "runs.jsonl"
    rows = gd.measure(TINY, seed=3, cache=cache, progress=False)
    assert len(rows) == 2 * 2 * 3  # readings x tolerances x runs
    again = gd.measure(TINY, seed=3, cache=cache, progress=False)  # nothing left to run
    assert again == rows and len(cache.read_text().splitlines()) == len(rows)
    result = gd.summarise(rows, [TINY], seed=3)
    assert result["provenance"]["seed"] == 3
    assert result["provenance"]["stages"][0]["t_maxes"] == [3.0, 6.0]
    assert {"site", "choose"} <= set(result["provenance"]["engine"])
    for p in result["points"]:
        assert 0 <= p["not_frozen"] <= p["runs"] == 3
        frozen = [r for r in rows if r["reading"] == p["reading"] and r["T"] == p["T"]]
        k = frozen[0]["t_max"].index(p["t_max"])
        assert p["not_frozen"] == sum(not r["frozen"][k] for r in frozen)
        assert p["s_mean"] == pytest.approx(np.mean([r["s"][k] for r in frozen]))
    text = gd.markdown_tables(result)
    assert "| 0.2 | 1/3 (theirs) |" in text
    assert "| site, t = 3 | site, t = 6 | choose, t = 3" in text


def test_a_run_made_twice_counts_once_and_must_agree(tmp_path):
    short = gd.Settings(rhos=(0.2,), offsets=(0,), t_maxes=(2.0,), runs=2, L=8,
                        readings=("site",))
    long = gd.Settings(rhos=(0.2,), offsets=(0,), t_maxes=(2.0, 4.0), runs=1, first_run=1,
                       L=8, readings=("site",))
    rows = (gd.measure(short, seed=1, cache=tmp_path / "a.jsonl", progress=False)
            + gd.measure(long, seed=1, cache=tmp_path / "b.jsonl", progress=False))
    assert [r["replicate"] for r in rows] == [0, 1, 1]
    result = gd.summarise(rows, [short, long], seed=1)
    assert [(p["t_max"], p["runs"]) for p in result["points"]] == [(2.0, 2), (4.0, 1)]
    bad = [*rows[:2], {**rows[2], "s": [rows[2]["s"][0] + 0.5, rows[2]["s"][1]]}]
    with pytest.raises(SchellingError, match="differs"):
        gd.summarise(bad, [short, long], seed=1)


def _pt(T, k, n=100):
    return {"T": T, "not_frozen": k, "runs": n}


@pytest.mark.parametrize(("points", "expected"), [
    ([_pt("1/4", 10), _pt("2/7", 96), _pt("1/3", 100)], "2/7"),
    ([_pt("1/4", 10), _pt("2/7", 94), _pt("1/3", 100)], "1/3"),
    ([_pt("1/4", 95), _pt("2/7", 100)], "<= 1/4"),
    ([_pt("1/4", 0), _pt("2/7", 50)], "> 2/7"),
    ([_pt("1/4", 99), _pt("2/7", 90), _pt("1/3", 100)], "1/3"),  # from that one on
])
def test_threshold_is_their_criterion(points, expected):
    assert gd.threshold(points) == expected


@pytest.mark.parametrize(("points", "expected"), [
    ([_pt("2/7", 100), _pt("1/3", 100)], "theirs excluded (lower)"),  # [0.96, 1] at 2/7
    ([_pt("2/7", 99), _pt("1/3", 100)], "theirs allowed"),  # [0.945, 0.998] reaches below
    ([_pt("2/7", 10), _pt("1/3", 80)], "theirs excluded (higher)"),
    ([_pt("2/7", 10)], "theirs allowed"),
])
def test_verdict_on_their_threshold(points, expected):
    assert gd.verdict(points, "1/3") == expected


def test_bad_settings_are_one_line_errors():
    with pytest.raises(SchellingError, match="Table 1"):
        gd.Settings(rhos=(0.5,)).validate()
    with pytest.raises(SchellingError, match="reading"):
        gd.Settings(readings=("nearest",)).validate()
    with pytest.raises(SchellingError, match="seed"):
        gd.measure(TINY, seed=-1, cache="unused.jsonl")
