"""The explorer in a real headless Chromium, driven by Playwright: what a person sees and does.

Needs Debian's chromium (``/usr/bin/chromium``; CI installs it) and Playwright for Python.
Screenshots go to ``$SCHELLING_ARTIFACTS`` if set, else to pytest's temporary directory.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from schelling import Lattice
from schelling.explore import browser, create_app
from schelling.explore.render import PALETTE, marked_city
from schelling.explore.runs import Run, shortest_time
from schelling.explore.server import running
from schelling.lattice.stepper import LatticeStepper

pytestmark = pytest.mark.skipif(not browser.available(),
                                reason=f"needs Playwright and Chromium at {browser.CHROMIUM}")

A_RGB = (0xC0, 0x39, 0x2B)  # the page's colour of A agents and of the x(t) simulation line


@pytest.fixture(scope="module")
def server():
    with running(create_app("lattice")) as url:
        yield url


@pytest.fixture(scope="module")
def chromium():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = browser.launch(pw)
        yield b
        b.close()


@pytest.fixture()
def page(chromium, server):
    context = chromium.new_context(viewport={"width": 1400, "height": 950}, accept_downloads=True)
    pg = context.new_page()
    errors: list[str] = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.goto(server)
    pg.wait_for_function("window.explorer && explorer.framesDrawn > 0", timeout=15000)
    yield pg
    context.close()
    assert not errors, f"the page raised: {errors}"


@pytest.fixture()
def artifacts(tmp_path) -> Path:
    out = Path(os.environ.get("SCHELLING_ARTIFACTS") or tmp_path)
    out.mkdir(parents=True, exist_ok=True)
    return out


def set_param(page, name: str, value: str) -> None:
    page.fill(f"#p-{name}", value)


def set_up(page, **params) -> None:
    run = page.evaluate("explorer.state.run")
    for name, value in params.items():
        set_param(page, name, str(value))
    page.click("#setup")
    page.wait_for_function(f"explorer.state.run > {run} && explorer.lastFrame.run === "
                           "explorer.state.run")


def city_pixels(page) -> np.ndarray:
    """The city canvas as an (H, W, 3) array, one pixel per site."""
    data = page.evaluate("""() => { const c = document.getElementById('city');
        const d = c.getContext('2d', {willReadFrequently: true})
                   .getImageData(0, 0, c.width, c.height);
        return [c.width, c.height, Array.from(d.data)]; }""")
    w, h, flat = data
    return np.array(flat, dtype=np.uint8).reshape(h, w, 4)[..., :3]


def plot_colour_pixels(page, plot: str, rgb: tuple[int, int, int]) -> int:
    """How many pixels of a plot are (about) the given colour."""
    return page.evaluate("""([id, rgb]) => {
        const c = document.querySelector(`.plot[data-plot="${id}"] canvas`);
        const d = c.getContext('2d', {willReadFrequently: true})
                   .getImageData(0, 0, c.width, c.height).data;
        const near = (i) => [0, 1, 2].every((k) => Math.abs(d[i + k] - rgb[k]) < 40);
        let n = 0;
        for (let i = 0; i < d.length; i += 4) if (d[i + 3] > 200 && near(i)) n++;
        return n; }""", [plot, list(rgb)])


def test_play_advances_the_frame_counter_and_the_plots(page, artifacts):
    assert page.title() == "schelling explore"
    assert page.locator("#models button").count() == 4  # lattice, A, B, B on a map
    set_up(page, L=60, rho=0.25, seed=7)
    assert "--L 60 --rho 0.25 --rule twin --T 3" in page.inner_text("#command")
    frames0 = int(page.inner_text("#frames"))
    line0 = plot_colour_pixels(page, "x", A_RGB)
    page.click("#play")
    page.wait_for_function(f"explorer.framesDrawn > {frames0 + 10} && explorer.series.t.length > 8"
                           " && explorer.plotsDrawn > 3", timeout=15000)
    page.click("#play")  # pause: the last frame carries the last point
    page.wait_for_function("!explorer.state.playing && !explorer.lastFrame.stats.playing")
    assert int(page.inner_text("#frames")) > frames0 + 10
    t = page.evaluate("explorer.series.t")
    x = page.evaluate("explorer.series.x")
    assert t == sorted(t) and t[-1] > 0.5 and len(x) == len(t)
    assert x[-1] < x[0], "the twin rule at rho = 0.25 segregates: x falls"
    page.wait_for_timeout(300)  # the plots are redrawn within 0.1 s of the last frame
    assert plot_colour_pixels(page, "x", A_RGB) > line0 + 50, "the x(t) line grew"
    assert float(page.inner_text("#t")) == pytest.approx(t[-1], rel=1e-4)
    t_max = shortest_time(round(t[-1] * 3600), 3600, Run.steps_of)
    assert f"--t-max {t_max} --seed 7" in page.inner_text("#command")
    # the picture after many frames (most of them changes only) is the library's city
    steps = page.evaluate("explorer.lastFrame.steps")
    st = LatticeStepper(Lattice(60), 0.25, seed=7)
    st.advance(steps)
    lut = np.array([[int(c[i:i + 2], 16) for i in (1, 3, 5)] for c in PALETTE], np.uint8)
    np.testing.assert_array_equal(city_pixels(page), lut[st.grid])
    page.screenshot(path=str(artifacts / "explorer-lattice.png"), full_page=True)
    assert (artifacts / "explorer-lattice.png").stat().st_size > 20_000


def test_every_kind_of_whole_frame_draws_the_library_city(page):
    """Pictures packed at two bits a pixel, drawn into a canvas of another size, and into one
    of the same size (coloured as they are unpacked); at four bits with the unhappy marked."""
    lut = np.array([[int(c[i:i + 2], 16) for i in (1, 3, 5)] for c in PALETTE], np.uint8)
    set_up(page, L=33, rho=0.3, seed=11)  # 33 x 33 pixels: the last byte is not full
    assert page.evaluate("explorer.lastFrame.bits") == 2
    np.testing.assert_array_equal(city_pixels(page),
                                  lut[LatticeStepper(Lattice(33), 0.3, seed=11).grid])
    set_up(page, seed=12)
    st = LatticeStepper(Lattice(33), 0.3, seed=12)
    np.testing.assert_array_equal(city_pixels(page), lut[st.grid])
    frame = page.evaluate("explorer.lastFrame.frame")
    page.check("#unhappy")
    page.wait_for_function(f"explorer.lastFrame.frame > {frame}")
    assert page.evaluate("explorer.lastFrame.bits") == 4
    marked = marked_city(st.grid, st.unhappy_mask())
    assert marked.max() > 2  # some agents are unhappy: the test sees the marks
    np.testing.assert_array_equal(city_pixels(page), lut[marked])
    page.uncheck("#unhappy")


def test_moving_the_rho_slider_and_setting_up_changes_the_city(page):
    set_up(page, L=40, rho=0.2, seed=3)
    before = city_pixels(page)
    assert before.shape == (40, 40, 3)
    vacant = lambda img: int(np.all(img == 255, axis=2).sum())  # noqa: E731
    assert vacant(before) == 40 * 40 - 2 * round(0.8 / 2 * 1600)
    page.locator('.param[data-name="rho"] input[type=range]').fill("0.6")
    assert page.input_value("#p-rho") == "0.6"
    assert "pending" in page.get_attribute("#setup", "class")
    set_up(page)
    after = city_pixels(page)
    assert vacant(after) == 40 * 40 - 2 * round(0.4 / 2 * 1600)
    reds = lambda img: int(np.all(img == A_RGB, axis=2).sum())  # noqa: E731
    assert reds(after) == round(0.4 / 2 * 1600) and reds(before) == round(0.8 / 2 * 1600)


def test_csv_export_downloads_the_series(page, tmp_path):
    set_up(page, L=30, rho=0.2, seed=2)
    for _ in range(3):
        page.click("#step")
    page.wait_for_function("explorer.tNow === 3")
    with page.expect_download() as info:
        page.click("button[data-export=csv]")
    download = info.value
    assert download.suggested_filename == "schelling-lattice-seed2-t3.csv"
    path = tmp_path / download.suggested_filename
    download.save_as(path)
    lines = path.read_text().splitlines()
    body = [ln for ln in lines if not ln.startswith("#")]
    assert body[0] == "t,x,s,unhappy,accepted,w_A,w_B"
    rows = [ln.split(",") for ln in body[1:]]
    assert [float(r[0]) for r in rows] == [0.0, 1.0, 2.0, 3.0]
    assert all(0 < float(r[1]) < 1 for r in rows) and rows[0][4] == ""
    assert any(ln.startswith("# command = schelling simulate lattice --L 30") for ln in lines)


def test_bad_input_shows_an_error_and_the_page_goes_on(page):
    set_param(page, "L", "5000")
    page.click("#setup")
    page.wait_for_selector("#error:not([hidden])")
    assert "capped at 1000" in page.inner_text("#error-text")
    set_param(page, "rho", "")  # an emptied box
    page.click("#setup")
    page.wait_for_function("document.getElementById('error-text').textContent.includes('rho')")
    assert "must be a number" in page.inner_text("#error-text")
    assert "invalid" in page.get_attribute('.param[data-name="rho"]', "class")
    set_up(page, L=25, rho=0.3, seed=1)  # and it still works
    assert page.evaluate("explorer.lastFrame.width") == 25


def test_model_a_and_model_b_tabs_draw_their_pictures(page, artifacts):
    page.click("#models button[data-model=wellmixed]")
    page.wait_for_function("explorer.state.model === 'wellmixed' && explorer.lastFrame.run "
                           "=== explorer.state.run")
    assert page.evaluate("explorer.lastFrame.kind") == "image"
    assert "schelling simulate wellmixed" in page.inner_text("#command")
    assert page.locator(".plot").count() == 3
    page.click("#models button[data-model=ring]")
    page.wait_for_function("explorer.state.model === 'ring' && explorer.lastFrame.run "
                           "=== explorer.state.run", timeout=15000)
    set_up(page, K=10000, t_max=4)
    page.locator("#speed").fill("5")  # the last speed: as fast as it goes
    page.wait_for_function("explorer.state.speed === 0")
    page.click("#play")
    page.wait_for_function("explorer.state.finished && explorer.lastFrame.t === 4",
                           timeout=15000)
    alpha = page.evaluate("explorer.ringData.alpha")
    assert len(alpha) == 10 and all(0 < a < 1 for a in alpha)
    assert len(page.evaluate("explorer.series.zeta")) == 401
    page.screenshot(path=str(artifacts / "explorer-ring.png"), full_page=True)
