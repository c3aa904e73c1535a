"""The explorer's map view of Model B on a graph: the run adapter and the page's drawing."""

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import schelling.explore
from schelling.errors import SchellingError
from schelling.explore.patches_run import PATCHES_SCHEMA, PatchesRun, mix_colours, register


@pytest.fixture(scope="module")
def run():
    return PatchesRun(PATCHES_SCHEMA.validate({"graph": "hexagonal:16x16", "K": 5000,
                                                "t_max": 4.0, "seed": 3}))


def test_the_run_is_the_librarys_run_and_plays_back(run):
    head, payload = run.frame()
    geometry = head["geometry"]
    assert head["kind"] == "map" and payload.dtype == np.dtype("<f4")
    assert len(geometry["centres"]) == 256 and len(geometry["edges"]) < 384  # no wrap edges
    run.advance(1)
    assert "geometry" not in run.frame()[0]  # only the first record carries it
    run.advance(10**6)
    assert run.finished and run.t == pytest.approx(4.0)
    rows = run.observe()
    assert rows[-1]["zeta"] == pytest.approx(float(run.ensemble.zeta_abs_mean.values[0, -1]))
    # the equivalent call gives the same numbers
    import schelling as sg

    again = sg.Patches("hexagonal:16x16", tau=0.45, kappa=0.1).simulate(
        K=5000, rho=0.1, t_max=4.0, dt=run.dt, seed=3)
    assert np.array_equal(again.data["a"].values, run.ensemble.data["a"].values)
    assert "--seed 3" in run.command() and "seed=3" in run.python()
    theory, notes = run.theory()
    assert set(theory) == {"zeta_lin", "zeta_mf"} and "P3" in notes[0]
    assert run.rgb(5).shape[2] == 3


def test_a_map_sends_its_polygons_and_a_costly_run_is_refused():
    chicago = PatchesRun(PATCHES_SCHEMA.validate({"graph": "chicago", "K": 2000,
                                                  "t_max": 1.0, "seed": 1}))
    geometry = chicago.frame()[0]["geometry"]
    assert len(geometry["polygons"]) == 77
    xy = np.concatenate([np.array(r) for parts in geometry["polygons"] for r in parts])
    assert xy.min() >= 0 and xy.max() <= 1
    with pytest.raises(SchellingError, match="hops"):
        PatchesRun(PATCHES_SCHEMA.validate({"graph": "square:16x16", "K": 10**6}))


def test_register_adds_the_model():
    runs, schemas = {}, {}
    register(runs, schemas)
    assert runs["patches"] is PatchesRun and schemas["patches"] is PATCHES_SCHEMA


@pytest.mark.skipif(shutil.which("node") is None, reason="needs node")
def test_the_page_mixes_colours_as_the_export_does():
    js = Path(schelling.explore.__file__).parent / "static" / "map.js"
    alpha, beta = [0.7, 0.1, 0.3], [0.1, 0.8, 0.3]
    code = (f"const m = require({json.dumps(str(js))}); "
            f"console.log(JSON.stringify({json.dumps(alpha)}.map((a, i) => "
            f"m.mapColour(a, {json.dumps(beta)}[i]))))")
    out = json.loads(subprocess.run(["node", "-e", code], capture_output=True, text=True,
                                    check=True).stdout)
    expect = np.rint(mix_colours(np.array(alpha), np.array(beta)) * 255).astype(int)
    got = np.array([[int(x) for x in s[4:-1].split(",")] for s in out])
    assert np.abs(got - expect).max() <= 1
