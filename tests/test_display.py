"""Results show themselves in a notebook: each ``_repr_html_`` renders, shows the seed and the
key numbers, draws its curve where it has one, and prints what it holds as text, never markup."""

from __future__ import annotations

import base64
import io
import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

import schelling as sg
from schelling import display
from schelling.report import Report, Reproduction, Row
from schelling.results import Ensemble
from schelling.studies.lattice_jamming import JammingPoint as LatticeJammingPoint
from schelling.sweep.collection import Collection
from schelling.sweep.runners import Failure, SweepStatus
from schelling.wellmixed.unjamming import CityFate

EVIL = "<script>alert(1)</script>"


def images(html: str) -> list[tuple[int, int]]:
    """The sizes of the inline PNGs of a rendering."""
    from PIL import Image

    out = []
    for data in re.findall(r'src="data:image/png;base64,([^"]+)"', html):
        out.append(Image.open(io.BytesIO(base64.b64decode(data))).size)
    return out


def assert_inert(html: str) -> None:
    """Nothing a result holds becomes markup: no script element, the text escaped."""
    assert "<script" not in html.lower()
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in html


def rows_of(html: str) -> dict[str, str]:
    return dict(re.findall(r"<th[^>]*>(.*?)</th><td[^>]*>(.*?)</td>", html))


def test_the_table_escapes_and_the_plain_variant_would_not():
    html = display.table([("note", EVIL), ("a&b", '"quoted"')])
    assert_inert(html)
    assert "a&amp;b" in html and "&quot;quoted&quot;" in html

    def naive(rows):  # the plausible mistake: formatting values straight into the markup
        return "<table>" + "".join(f"<tr><th>{k}</th><td>{v}</td></tr>" for k, v in rows) + \
            "</table>"

    with pytest.raises(AssertionError):
        assert_inert(naive([("note", EVIL)]))


def test_numbers_are_short_and_missing_ones_say_so():
    assert display.num(0.0796144842338805, 6) == "0.0796145"
    assert display.num(float("nan")) == display.num(None) == "\u2013"
    assert display.num(np.int64(12)) == "12" and display.num(True) == "True"
    assert display.pm(0.5, 0.0123) == "0.5 \u00b1 0.012"


def test_a_lattice_ensemble_shows_seed_parameters_final_x_and_a_plot():
    ens = sg.Lattice(20).simulate(0.2, 3, replicates=3, seed=5, progress=False)
    html = ens._repr_html_()
    rows = rows_of(html)
    assert rows["seed"] == "5" and rows["replicates"] == "3" and rows["engine"] == "numba pairs"
    x = ens.data["x"].values[:, -1]
    sem = x.std(ddof=1) / np.sqrt(3)
    assert rows["x at t = 3"] == f"{x.mean():.4g} \u00b1 {sem:.2g}"
    assert "L = 20" in rows["parameters"] and "rho = 0.2" in rows["parameters"]
    (w, h), = images(html)
    assert w <= 320 and h <= 200, "a small plot"
    assert len(repr(ens)) < len(html)


def test_an_ensemble_with_markup_in_its_parameters_prints_it_as_text():
    ds = xr.Dataset({"x": (("replicate", "t"), np.full((2, 3), 0.4))},
                    coords={"t": [0.0, 1.0, 2.0], "replicate": [0, 1]},
                    attrs={"model": EVIL, "seed": "17", "engine": "e",
                           "parameters": json.dumps({"rule": EVIL, "rho": 0.1})})
    html = Ensemble(ds)._repr_html_()
    assert_inert(html)
    assert rows_of(html)["seed"] == "17"


def test_model_a_results_show_themselves():
    model = sg.WellMixed(K=9, T=3)
    tr = model.mean_field(rho=0.08, t_max=100)
    html = tr._repr_html_()
    rows = rows_of(html)
    assert rows["seed"] == "none (deterministic)" and rows["outcome"] == tr.outcome
    assert rows["x_inf"] == f"{tr.x_inf:.4g}" and len(images(html)) == 1
    assert len(repr(tr)) < 300 and "outcome=" in repr(tr), "a plain repr stays short"
    jp = model.jamming_point(tol=1e-3)
    rows = rows_of(jp._repr_html_())
    assert rows["rho_c"].startswith(f"{jp.rho_c:.6g} \u00b1 ")
    assert rows["seed"] == "none (deterministic)"
    ens = model.simulate(N=100, rho=0.1, t_max=2, seed=8, engine="micro", progress=False)
    assert rows_of(ens._repr_html_())["seed"] == "8"


def test_model_b_results_show_the_growth_of_zeta():
    ring = sg.Ring(10, 0.45, 0.1)
    alpha, beta = ring.alternating_state(0.1)
    tr = ring.mean_field(alpha, beta, 5)
    html = tr._repr_html_()
    assert "&lt;|zeta|&gt;" in html and len(images(html)) == 1
    assert rows_of(html)["seed"] == "none (deterministic)"
    assert len(repr(tr)) < 300
    ens = ring.simulate(500, 0.1, 2, seed=4, progress=False)
    html = ens._repr_html_()
    assert rows_of(html)["seed"] == "4" and len(images(html)) == 1


@pytest.mark.slow
def test_an_unjamming_study_shows_its_survival_curve():
    res = sg.WellMixed(K=9, T=3).unjamming(N=30, rho=0.12, t_max=50, replicates=6, seed=3,
                                           predict=False, progress=False)
    html = res._repr_html_()
    rows = rows_of(html)
    s = res.summary()
    assert rows["seed"] == "3" and rows["replicates"] == "6"
    assert rows["unjammed / absorbed / censored"] == \
        f"{s['unjammed']} / {s['absorbed']} / {s['censored']}"
    assert len(images(html)) == 1


def test_records_without_curves_render_with_escaped_text():
    fate = CityFate(replicate=2, status="jammed", rho_effective=0.1, unjamming_time=np.nan,
                    leave_time=np.nan, absorbed=False, absorption_time=np.nan, t_end=50.0,
                    x0=0.5, x_end=0.49, moves=10, segments=1, rejammed=0,
                    initial_counts=np.zeros(3, int))
    assert rows_of(fate._repr_html_())["replicate"] == "2"
    lj = LatticeJammingPoint(rho_c=0.3, rho_c_err=0.01, width=0.02, rho_c_interp=0.31,
                             n_runs=40, undecided=1)
    assert rows_of(lj._repr_html_())["rho_c"] == "0.3 \u00b1 0.01"
    row = Row(key="k", figure="2", quantity="rho_c", paper="0.08", ours=EVIL, agrees=True)
    report = Report(rows=[row], figures={"fig2": {"computed": True, "seed": 11}})
    html = report._repr_html_()
    assert_inert(html)
    assert "fig2: 11" in rows_of(html)["seed"] and "1 rows agree" in html
    rep = Reproduction(out="reproduced", figures=[], report=report, report_md="", report_json="",
                       report_html="", seconds=1.5)
    assert "Reproduction" in rep._repr_html_()


def test_sweep_tables_render_their_rows_escaped():
    table = pd.DataFrame({"rho": [0.1, 0.2], "replicate": [0, 0], "seed": [123, 456],
                          "status": ["done", EVIL], "x": [0.41234567, np.nan]})
    col = Collection(table=table, dataset=xr.Dataset(), provenance={"sweep_seed": 99},
                     table_path=Path("t.parquet"), dataset_path=Path("d.nc"),
                     provenance_path=Path("p.json"), total=2, done=1, failed=1)
    html = col._repr_html_()
    assert_inert(html)
    assert rows_of(html)["seed"] == "99" and "0.4123" in html and "456" in html
    st = SweepStatus(directory="out", kind="lattice", seed=7, total=3, done=1, failed=1,
                     failures=[Failure("t1", {}, 0, EVIL)])
    html = st._repr_html_()
    assert_inert(html)
    assert rows_of(html)["seed"] == "7" and "1 / 1 / 1 / 3" in html
