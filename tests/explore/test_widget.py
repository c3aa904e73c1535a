"""The notebook explorer's Python side, driven without a browser: its runs are the library's,
its messages are the page's protocol, and it says what to install when the extra is missing."""

from __future__ import annotations

import ast
import importlib
import json
import re
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

import schelling as sg
from schelling import SchellingError, _hooks
from schelling.explore import protocol

widget = pytest.importorskip("schelling.explore.widget")
pytest.importorskip("anywidget")

SRC = Path(sg.__file__).parent
SERIES = ["x", "s", "unhappy", "w_A", "w_B"]


@pytest.fixture()
def opened():
    made = []

    def make(*args, **kwargs):
        w = sg.explore(*args, **kwargs)
        made.append(w)
        return w

    yield make
    for w in made:
        w.close()


def _lattice_run(seed, t_max):
    ens = sg.Lattice(30).simulate(0.25, t_max, record_every=0.5, keep_final=True, seed=seed,
                                  progress=False)
    return ens.data.isel(replicate=0)


def test_stepped_from_python_the_widget_runs_the_library_lattice_run(opened):
    w = opened(sg.Lattice(30), rho=0.25, seed=7)
    assert w.params["seed"] == 7 and w.model == "lattice"
    assert repr(w) == "ExplorerWidget(lattice, t=0, seed=7, playing=False)"
    for t in (1, 1, 1, 2.5):
        w.step(t)
    got = w.series
    assert list(got.t.values) == [0, 1, 2, 3, 5.5]
    want = _lattice_run(7, 5.5).sel(t=got.t.values)
    for name in SERIES:
        np.testing.assert_array_equal(got[name].values, want[name].values, err_msg=name)
    np.testing.assert_array_equal(got["city"].values, want["final"].values)
    assert got.attrs["seed"] == "7" and got.attrs["model"] == "lattice"
    # the check can fail: another seed is another run
    other = _lattice_run(8, 5.5).sel(t=got.t.values)
    assert not np.array_equal(got["x"].values, other["x"].values)


def test_played_the_widget_is_the_run_its_python_line_makes(opened):
    w = opened("lattice", L=30, rho=0.25, seed=5)
    w.speed = 0  # as fast as it goes
    w.play()
    assert w.playing
    w.wait(t=3)
    assert not w.playing and w.run.t >= 3
    got = w.series
    line = w.run.python()
    assert line.startswith("sg.Lattice(30, T=3, rule=\"twin\").simulate(rho=0.25, t_max=")
    ens = eval(line, {"sg": sg})  # the page's "In Python" line, as a person would paste it
    ds = ens.data.isel(replicate=0)
    # the line's t_max is the shortest decimal that gives the steps run (3.593, not 3.59305...)
    assert round(float(ds.t[-1]) * 900) == w.run.steps
    for name in SERIES:
        assert float(ds[name][-1]) == float(got[name][-1]), name
    # played in ticks of its own size, it still passed through the library's states
    steps = w.run.steps
    replay = sg.Lattice(30).run().start(rho=0.25, seed=5)
    replay.advance(steps)
    np.testing.assert_array_equal(got["city"].values, replay.grid)


def test_a_model_a_widget_runs_the_micro_engine_run(opened):
    w = opened(sg.WellMixed(K=9, T=3), N=200, rho=0.1, seed=3)
    w.step(2)
    w.step(2)
    got = w.series
    ens = sg.WellMixed(K=9, T=3).simulate(N=200, rho=0.1, t_max=4, engine="micro", seed=3,
                                         record_every=2, record_counts=True, progress=False)
    ds = ens.data.isel(replicate=0)
    np.testing.assert_array_equal(got.t.values, ds.t.values)
    np.testing.assert_array_equal(got["counts"].values, ds["final_counts"].values)
    # x: the same function of the same counts, summed in another order (a batch there)
    np.testing.assert_allclose(got["x"].values, ds["x"].values, rtol=1e-14, atol=0)
    other = sg.WellMixed(K=9, T=3).simulate(N=200, rho=0.1, t_max=4, engine="micro", seed=4,
                                           record_every=2, record_counts=True, progress=False)
    assert not np.array_equal(got["counts"].values, other.data["final_counts"].values[0])


def test_params_set_from_python_keep_the_rest_and_the_seed(opened):
    w = opened(sg.Lattice(40, T=2), rho=0.3, seed=4)
    w.step(2)
    w.params = {"rho": 0.2}
    assert w.params == {**w.params, "L": 40, "T": 2, "rho": 0.2, "seed": 4}
    assert w.run.t == 0 and w.run.stepper.n_A == round(0.8 / 2 * 1600)
    w.setup(seed=None)  # a fresh seed, as the page's "New seed"
    assert w.params["rho"] == 0.2 and isinstance(w.run.seed, int)


def test_bad_input_from_python_is_a_one_line_error_and_the_run_stays(opened):
    w = opened(sg.Lattice(30), rho=0.25, seed=1)
    run = w.run
    with pytest.raises(SchellingError, match="rho") as err:
        w.params = {"rho": 5}
    assert "\n" not in str(err.value)
    with pytest.raises(SchellingError, match="unknown parameter"):
        w.params = {"rhoo": 0.3}
    with pytest.raises(SchellingError, match="step"):
        w.step(-1)
    assert w.run is run
    with pytest.raises(SchellingError, match="rho"):
        sg.explore(sg.Lattice(30), rho=2.0)
    with pytest.raises(SchellingError, match="explore a Lattice"):
        sg.explore(3.5)


class _Page:
    """The page's side of the widget's messages: what the transport in the ESM does."""

    def __init__(self, w):
        self.w = w
        self.texts: list[dict] = []
        self.frames: list[tuple[dict, bytes]] = []
        self.image = b""
        w.send = self._receive  # the widget's messages to the front end come here

    def _receive(self, content, buffers=None):
        if "text" in content:
            self.texts.append(json.loads(content["text"]))
            return
        assert content == {"binary": True} and len(buffers) == 1
        kind, head, payload = protocol.unpack(bytes(buffers[0]))
        assert kind == protocol.FRAME
        if head["kind"] == "image":
            payload = self.image = protocol.frame_image(self.image, head, payload)
        self.frames.append((head, payload))

    def say(self, content):
        self.w._on_page(self.w, content, [])

    def frame(self, after: int, timeout: float = 10.0) -> tuple[dict, bytes]:
        end = time.monotonic() + timeout
        while len(self.frames) <= after:
            assert time.monotonic() < end, "no frame came"
            time.sleep(0.01)
        return self.frames[after]


def test_a_view_that_opens_late_is_sent_all_it_shows_then_frames_on_ack(opened):
    w = opened(sg.Lattice(30), rho=0.25, seed=9)
    end = time.monotonic() + 10  # the session has sent its greeting and first frame to no one
    while not (w._session.frame_no == 1 and w._session._sending.done()):
        assert time.monotonic() < end
        time.sleep(0.01)
    page = _Page(w)  # the view opens after the session started: its first messages are lost
    page.say({"hello": True})
    head, picture = page.frame(0)
    assert [m["type"] for m in page.texts] == ["schema", "theory", "state"]
    assert page.texts[2]["params"]["seed"] == 9
    assert "delta" not in head and head["width"] == 30
    start = sg.Lattice(30).run().start(rho=0.25, seed=9).grid
    assert picture == start.astype(np.uint8).tobytes()
    # the page acknowledges, asks for a step: the next frame may come as changes only
    page.say({"text": json.dumps({"type": "ack", "frame": head["frame"]})})
    page.say({"text": json.dumps({"type": "step", "t": 1})})
    head2, picture2 = page.frame(1)
    assert head2["frame"] == head["frame"] + 1 and head2["t"] == 1
    replay = sg.Lattice(30).run().start(rho=0.25, seed=9)
    replay.advance(head2["steps"])
    assert picture2 == replay.grid.astype(np.uint8).tobytes()
    # a message the page should not send is answered with an error, as over the websocket
    page.say({"text": "not json"})
    end = time.monotonic() + 5
    while page.texts[-1]["type"] != "error":
        assert time.monotonic() < end
        time.sleep(0.01)
    assert "malformed" in page.texts[-1]["message"]


def test_explore_accepts_a_result_and_opens_at_its_seed(opened):
    ens = sg.Lattice(30, T=2).simulate(0.3, 2, seed=12, progress=False)
    w = opened(ens)
    assert w.params["seed"] == 12 and w.params["T"] == 2 and w.params["rho"] == 0.3
    w.step(1)
    w.step(1)
    np.testing.assert_array_equal(w.series["x"].values, ens.data["x"].values[0])
    ring = opened(sg.Ring(8, 0.45, 0.1), K=500, t_max=2, seed=2)
    assert ring.model == "ring" and ring.params["N"] == 8


def test_a_lattice_the_page_cannot_show_is_refused():
    with pytest.raises(SchellingError, match="schedule"):
        sg.explore(sg.Lattice(30, schedule="sweep"))


def test_without_the_extra_explore_says_what_to_install(monkeypatch):
    monkeypatch.setattr(widget, "anywidget", None)
    with pytest.raises(SchellingError) as err:
        sg.Lattice(30).explore()
    assert str(err.value).endswith("pip install 'schelling[notebook]'")
    assert "\n" not in str(err.value)


def test_the_models_reach_the_explorer_through_the_hook_not_an_import():
    assert _hooks.explore_hook is widget.explore
    # sg.explore is the explorer's package, and called it opens the widget
    assert sg.explore is importlib.import_module("schelling.explore") and callable(sg.explore)
    for facade in ("lattice/model.py", "wellmixed/model.py", "ring/model.py"):
        tree = ast.parse((SRC / facade).read_text())
        names = [n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
        names += [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
        assert not [n for n in names if "explore" in n], facade
        assert "_hooks" in names, facade


def test_the_esm_is_the_page_s_own_scripts_with_a_transport():
    esm = widget.build_esm()
    static = SRC / "explore" / "static"
    assert (static / "app.js").read_text() in esm and (static / "plot.js").read_text() in esm
    assert 'typeof explorerTransport === "object"' in (static / "app.js").read_text()
    css = widget.page_css()
    assert ":root" not in css and not re.search(r"(^|\n)body\s*\{", css) and ":host" in css
    markup = widget.page_markup()
    ids = set(re.findall(r'\$\("([\w-]+)"\)', (static / "app.js").read_text()))
    missing = [i for i in ids if f'id="{i}"' not in markup and not i.startswith("p-")]
    assert not missing, f"app.js looks for elements the widget's markup lacks: {missing}"
    assert "<script" not in markup
    if shutil.which("node"):
        out = subprocess.run(["node", "--input-type=module", "--check"], input=esm,
                             capture_output=True, text=True, timeout=30)
        assert out.returncode == 0, out.stderr
