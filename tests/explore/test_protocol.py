"""The explorer's websocket protocol, without a browser: Starlette's TestClient plays the page."""

from __future__ import annotations

import io
import json
import time

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from starlette.websockets import WebSocketDisconnect

from schelling import Lattice, Ring, WellMixed
from schelling.errors import SchellingError
from schelling.explore.protocol import parse_message
from schelling.explore.render import PALETTE
from schelling.explore.schema import L_MAX
from schelling.lattice.stepper import LatticeStepper

from .conftest import Tab


def test_greeting_sends_the_schema_and_a_first_frame(client):
    with client.websocket_connect("/ws") as ws:
        tab = Tab(ws)
        schema = tab.text("schema")
        assert set(schema["models"]) == {"lattice", "wellmixed", "ring", "patches"}
        lattice = schema["models"]["lattice"]
        names = {p["name"] for p in lattice["params"]}
        assert {"rule", "T", "T_share", "wanted_share", "rho", "L", "boundary",
                "neighbourhood", "seed"} <= names
        assert set(lattice["presets"]) == {"twin", "gauvin", "classic"}
        L = next(p for p in lattice["params"] if p["name"] == "L")
        assert (L["minimum"], L["maximum"]) == (20, L_MAX)
        theory = tab.text("theory")
        assert "x_mf" in theory["curves"]  # the twin rule is the default
        state = tab.text("state")
        head, payload = tab.frame()
        assert head["kind"] == "image" and head["width"] == head["height"] == 100
        assert len(payload) == 100 * 100 and set(np.unique(np.frombuffer(payload, np.uint8))) \
            == {0, 1, 2}
        assert head["series"]["t"] == [0.0] and head["run"] == state["run"]


def test_setup_gives_the_library_city_and_step_its_run(tab):
    state, head, payload = tab.setup("lattice", rule="twin", T=3, rho=0.3, L=30, seed=5)
    assert state["seed"] == "5" and state["params"]["L"] == 30
    lat = Lattice(30, T=3, rule="twin")
    ens = lat.simulate(0.3, 2.0, record_every=1.0, snapshots=[0.0, 2.0], seed=5, progress=False)
    grid = np.frombuffer(payload, np.uint8).reshape(30, 30)
    np.testing.assert_array_equal(grid, ens.snapshot(t=0.0))
    tab.send(type="step")
    s1 = tab.text("state")
    assert s1["t"] == 1.0 and "--t-max 1 --seed 5" in s1["command"]
    head, _ = tab.frame()
    assert head["series"]["t"] == [1.0]
    assert head["series"]["x"] == [float(ens.data["x"].values[0, 1])]
    tab.send(type="step", t=1)
    tab.text("state")
    head, payload = tab.frame()
    np.testing.assert_array_equal(np.frombuffer(payload, np.uint8).reshape(30, 30),
                                  ens.snapshot(t=2.0))
    assert head["series"]["s"] == [float(ens.data["s"].values[0, 2])]
    assert head["series"]["unhappy"] == [float(ens.data["unhappy"].values[0, 2])]
    assert head["series"]["accepted"] == [float(ens.data["accepted"].values[0, 2])]


def test_unhappy_agents_are_marked_on_demand(tab):
    _, _, plain = tab.setup("lattice", rule="classic", wanted_share=0.5, rho=0.2, L=24, seed=2)
    tab.send(type="view", unhappy=True)
    _, marked = tab.frame()
    st = LatticeStepper(Lattice(24, rule="classic", wanted_share=0.5), 0.2, seed=2)
    mask = st.unhappy_mask()
    g, m = np.frombuffer(plain, np.uint8), np.frombuffer(marked, np.uint8).reshape(24, 24)
    assert 0 < mask.sum() < (g > 0).sum()
    np.testing.assert_array_equal(m[mask], g.reshape(24, 24)[mask] + 2)
    np.testing.assert_array_equal(m[~mask], g.reshape(24, 24)[~mask])


def test_play_sends_a_frame_only_once_the_last_is_drawn_and_never_waits(tab):
    tab.setup("lattice", rho=0.2, L=40, seed=3)
    tab.send(type="speed", value=0)
    tab.text("state")
    tab.send(type="play")
    assert tab.text("state")["playing"] is True
    head, _ = tab.frame(ack=False)  # drawn, but not acknowledged yet
    t_first = head["t"]
    time.sleep(0.3)  # the simulation runs on; the page is "slow"
    tab.send(type="pause")
    kinds = []
    while True:
        kind, obj = tab.recv()
        kinds.append(kind)
        if kind == "text" and obj["type"] == "state" and not obj["playing"]:
            break
    assert "frame" not in kinds, "a frame came before the previous one was acknowledged"
    t_paused = obj["t"]
    assert t_paused > t_first + 1, "the simulation must not wait for the page"
    tab.send(type="ack", frame=head["frame"])
    head2, _ = tab.frame()
    assert head2["t"] == t_paused
    # every point observed while unacknowledged arrives with the next frame
    ts = head2["series"]["t"]
    assert ts == sorted(ts) and ts[-1] == t_paused and ts[0] > t_first - 1e-12


def test_play_at_a_set_speed_keeps_pace(tab):
    tab.setup("lattice", rho=0.2, L=30, seed=4)
    tab.send(type="speed", value=10)
    tab.text("state")
    tab.send(type="play")
    tab.text("state")
    start = time.perf_counter()
    while time.perf_counter() - start < 1.0:
        _head, _ = tab.frame()
    tab.send(type="pause")
    t = tab.text("state")["t"]
    elapsed = time.perf_counter() - start
    assert 0.5 * 10 * elapsed < t < 1.5 * 10 * elapsed + 1


def test_csv_export_is_the_library_run(tab):
    L, rho, seed = 24, 0.25, 9
    tab.setup("lattice", rho=rho, L=L, seed=seed)
    tab.send(type="speed", value=3)
    tab.text("state")
    tab.send(type="play")
    for _ in range(12):
        tab.frame()
    tab.send(type="pause")
    tab.text("state")
    tab.send(type="export", format="csv")
    head, data = tab.file()
    assert head["filename"].endswith(".csv") and head["mime"] == "text/csv"
    text = data.decode()
    assert "# seed = 9" in text and "# command = schelling simulate lattice" in text
    df = pd.read_csv(io.StringIO(text), comment="#")
    assert list(df.columns) == ["t", "x", "s", "unhappy", "accepted", "w_A", "w_B"]
    assert len(df) >= 5 and np.all(np.diff(df["t"]) > 0) and df["t"][0] == 0
    assert np.isnan(df["accepted"][0]) and df["accepted"][1:].notna().all()
    # each row is the library's run at that time
    st = LatticeStepper(Lattice(L), rho, seed=seed)
    for t, x, s in df[["t", "x", "s"]].itertuples(index=False):
        st.advance(round(t * L * L) - st.steps)
        obs = st.observe()
        assert (obs.x, obs.s) == (x, s)


def test_png_and_netcdf_exports_carry_the_state_and_provenance(tab, tmp_path):
    from PIL import Image

    _, _, payload = tab.setup("lattice", rho=0.2, L=20, seed=6)
    grid = np.frombuffer(payload, np.uint8).reshape(20, 20)
    tab.send(type="export", format="png")
    head, data = tab.file()
    img = np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))
    scale = img.shape[0] // 20
    assert img.shape == (20 * scale, 20 * scale, 3) and scale >= 1
    lut = np.array([[int(c[i:i + 2], 16) for i in (1, 3, 5)] for c in PALETTE])
    np.testing.assert_array_equal(img[::scale, ::scale], lut[grid])
    tab.send(type="step", t=2)
    tab.text("state")
    tab.frame()
    tab.send(type="export", format="netcdf")
    head, data = tab.file()
    assert head["filename"].endswith(".nc")
    path = tmp_path / head["filename"]
    path.write_bytes(data)
    ds = xr.load_dataset(path)
    assert ds.attrs["seed"] == "6" and ds.attrs["source"] == "schelling explore"
    assert json.loads(ds.attrs["parameters"])["rho"] == 0.2
    assert list(ds["t"].values) == [0.0, 2.0]
    ens = Lattice(20).simulate(0.2, 2.0, record_every=2.0, keep_final=True, seed=6,
                               progress=False)
    np.testing.assert_array_equal(ds["city"].values, ens.data["final"].values[0])
    np.testing.assert_array_equal(ds["x"].values, ens.data["x"].values[0])


def test_video_exports_are_gif_and_mp4(tab):
    tab.setup("lattice", rho=0.2, L=20, seed=6)
    tab.send(type="export", format="gif")
    assert "nothing to animate" in tab.error()
    for _ in range(4):
        tab.send(type="step")
        tab.text("state")
        tab.frame()
    for fmt, magic in (("gif", b"GIF89a"), ("mp4", b"ftyp")):
        tab.send(type="export", format=fmt)
        assert tab.text("notice")["message"].startswith("encoding 5 frames")
        head, data = tab.file()
        assert head["filename"].endswith("." + fmt) and magic in data[:12]


@pytest.mark.parametrize("message, expected", [
    ("not json", "not JSON"),
    ("[1, 2]", "expected a JSON object"),
    ('{"type": "launch"}', "unknown message type"),
    ('{"type": "play", "now": true}', "unexpected field"),
    ('{"type": "speed", "value": -3}', "speed must be"),
    ('{"type": "speed", "value": "fast"}', "speed must be a finite number"),
    ('{"type": "step", "t": 1e9}', "a step must run"),
    ('{"type": "export", "format": "../../etc/passwd"}', "export format must be one of"),
    ('{"type": "setup", "model": "lattice", "params": {"L": 5000}}', "L is capped at 1000"),
    ('{"type": "setup", "model": "lattice", "params": {"L": 10}}', "at least 20"),
    ('{"type": "setup", "model": "lattice", "params": {"rho": "abc"}}', "must be a number"),
    ('{"type": "setup", "model": "lattice", "params": {"T": 12}}', "between 1 and the number"),
    ('{"type": "setup", "model": "lattice", "params": {"colour": 1}}', "unknown parameter"),
    ('{"type": "setup", "model": "lattice", "params": {"seed": -1}}', "the seed must be"),
    ('{"type": "setup", "model": "city", "params": {}}', "model must be one of"),
    ('{"type": "setup", "model": "wellmixed", "params": {"T": 12}}', "T must be"),
    ('{"type": "setup", "model": "ring", "params": {"K": 1e7, "N": 200, "t_max": 200}}',
     "hops"),
])
def test_bad_messages_get_an_error_and_the_session_goes_on(tab, message, expected):
    tab.ws.send_text(message)
    assert expected in tab.error()
    tab.send(type="step")
    assert tab.text("state")["t"] == 1.0  # the run from before is still there


def test_binary_from_the_page_is_refused(tab):
    tab.ws.send_bytes(b"\x00\x01")
    assert "not binary" in tab.error()


def test_parse_message_checks_every_field():
    assert parse_message('{"type": "speed", "value": 0}') == ("speed", {"value": 0.0})
    assert parse_message('{"type": "view", "unhappy": true}') == ("view", {"unhappy": True})
    for bad in ('{"type": "view", "unhappy": 1}', '{"type": "ack", "frame": -1}',
                '{"type": "ack", "frame": 1.5}', '{"type": "setup", "model": "ring", '
                '"params": []}', "x" * 70000):
        with pytest.raises(SchellingError):
            parse_message(bad)


def test_two_tabs_are_independent(client):
    with client.websocket_connect("/ws") as ws1, client.websocket_connect("/ws") as ws2:
        a, b = Tab(ws1), Tab(ws2)
        a.opened()
        b.opened()
        _, _, pa = a.setup("lattice", rho=0.2, L=20, seed=1)
        _, _, pb = b.setup("lattice", rho=0.2, L=20, seed=2)
        assert pa != pb
        for _ in range(3):
            a.send(type="step")
            a.text("state")
        b.send(type="step")
        assert b.text("state")["t"] == 1.0
        a.send(type="pause")
        assert a.text("state")["t"] == 3.0


def test_a_closed_tab_ends_its_session(app, client):
    with client.websocket_connect("/ws") as ws:
        tab = Tab(ws)
        tab.opened()
        tab.send(type="speed", value=0)
        tab.send(type="play")
        tab.frame()
        assert len(app.state.sessions) == 1
    deadline = time.time() + 5
    while app.state.sessions and time.time() < deadline:
        time.sleep(0.02)
    assert not app.state.sessions


def test_a_page_from_another_site_is_refused(client):
    with pytest.raises(WebSocketDisconnect) as info:
        with client.websocket_connect("/ws", headers={"origin": "http://evil.example"}) as ws:
            ws.receive_text()
    assert info.value.code == 1008


def test_model_a_through_the_explorer_is_the_library_micro_run(tab):
    N, rho, seed = 120, 0.1, 4
    state, head, _payload = tab.setup("wellmixed", K=9, T=3, N=N, rho=rho, seed=seed)
    assert "--engine micro --seed 4" in state["command"]
    assert head["kind"] == "image"
    ens = WellMixed(K=9, T=3).simulate(N, rho, 3.0, engine="micro", record_every=1.0,
                                       seed=seed, progress=False)
    xs = []
    for _ in range(3):
        tab.send(type="step")
        tab.text("state")
        xs += tab.frame()[0]["series"]["x"]
    np.testing.assert_allclose(xs, ens.data["x"].values[0, 1:], rtol=1e-14, atol=0)
    theory = [o for o in tab.texts if o["type"] == "theory"][-1]
    assert {"x_mf", "W_mf"} <= set(theory["curves"])


def test_model_b_through_the_explorer_is_the_library_run(tab):
    params = dict(N=8, K=2000, rho=0.1, tau=0.45, kappa=0.1, start="random", t_max=2.0, seed=3)
    state, head, payload = tab.setup("ring", **params)
    assert head["kind"] == "ring" and head["t_end"] == 2.0
    dt = 1 / 200
    assert f"--dt {dt!r} --seed 3" in state["command"]
    ens = Ring(8, 0.45, 0.1).simulate(2000, 0.1, 2.0, seed=3, dt=dt, progress=False)
    f = np.frombuffer(payload, "<f4")
    np.testing.assert_allclose(f[:8], ens.data["a"].values[0, 0] / 2000, rtol=1e-6)
    tab.send(type="speed", value=0)
    tab.text("state")
    tab.send(type="play")
    state = tab.until(lambda k, o: k == "text" and o["type"] == "state" and o["finished"])[1]
    assert state["t"] == 2.0 and not state["playing"]
    tab.send(type="export", format="csv")
    df = pd.read_csv(io.BytesIO(tab.file()[1]), comment="#")
    assert list(df.columns) == ["t", "zeta", "hops"]
    np.testing.assert_allclose(df["zeta"], ens.data["zeta_abs_mean"].values[0], rtol=1e-12)
    tab.send(type="play")
    assert "ends at t_max" in tab.error()


def test_model_b_alternating_start_has_python_but_no_command(tab):
    state, _, payload = tab.setup("ring", N=6, K=10000, rho=0.1, start="alternating",
                                  epsilon=0.01, t_max=1.0, seed=1)
    assert state["command"] is None and "alternating_state(0.1, 0.01)" in state["python"]
    alpha = np.frombuffer(payload, "<f4")[:6]
    np.testing.assert_allclose(alpha, 0.45 + 0.01 * (-1.0) ** np.arange(6), rtol=1e-6)


@pytest.mark.parametrize("model, params, step, frames", [
    ("wellmixed", {"N": 100, "rho": 0.3, "seed": 2}, 0.5, 3),  # a frame at each record
    ("ring", {"N": 6, "K": 1000, "t_max": 1.0, "seed": 2}, 0.1, 81),  # every record, 1/400
])
def test_model_a_and_b_export_pictures_and_videos(tab, model, params, step, frames, tmp_path):
    from PIL import Image

    tab.setup(model, **params)
    for _ in range(2):
        tab.send(type="step", t=step)
        tab.text("state")
        tab.frame()
    tab.send(type="export", format="png")
    data = tab.file()[1]
    img = Image.open(io.BytesIO(data))
    assert img.format == "PNG" and min(img.size) >= 100
    assert img.info["seed"] == "2" and img.info["model"] == model
    tab.send(type="export", format="gif")
    assert tab.text("notice")["message"] == f"encoding {frames} frames as GIF"
    assert Image.open(io.BytesIO(tab.file()[1])).format == "GIF"
    tab.send(type="export", format="netcdf")
    data = tab.file()[1]
    (tmp_path / "x.nc").write_bytes(data)
    ds = xr.load_dataset(tmp_path / "x.nc")
    t = ds["t"].values  # the ring records every 1/400, Model A at each step
    assert t[0] == 0 and t[-1] == pytest.approx(2 * step) and len(t) == frames


def test_play_pauses_by_itself_when_the_city_freezes(tab):
    tab.setup("lattice", rule="twin", T=2, rho=0.05, L=20, seed=3)
    tab.send(type="speed", value=0)
    tab.text("state")
    tab.send(type="play")
    assert tab.text("state")["playing"]
    state = tab.until(lambda k, o: k == "text" and o["type"] == "state" and not o["playing"])[1]
    assert state["status"].startswith("frozen since t = ")
    t_frozen = float(state["status"].split()[4].rstrip(":"))
    ens = Lattice(20, T=2).simulate(0.05, 20.0, seed=3, progress=False)
    assert t_frozen == pytest.approx(float(ens.data["t_frozen"].values[0]), abs=1e-5)


def test_frames_of_few_changes_travel_as_changes_and_rebuild_the_city(tab):
    L, seed = 200, 8
    tab.setup("lattice", rho=0.2, L=L, seed=seed)
    st = LatticeStepper(Lattice(L), 0.2, seed=seed)
    for t in (0.01, 0.02, 40.0):  # a few moves, a few more, then most of the city
        tab.send(type="step", t=t)
        tab.text("state")
        head, payload = tab.frame()
        st.advance(round(t * L * L))
        np.testing.assert_array_equal(np.frombuffer(payload, np.uint8).reshape(L, L), st.grid)
        assert ("delta" in head) == (t < 1)
    assert tab.deltas == 2
