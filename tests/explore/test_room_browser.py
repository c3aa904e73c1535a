"""The explorer for a room in a real headless Chromium: the page with its token, the banner when
the server goes away, the reconnect that sets the same run up again, and the full explorer."""

from __future__ import annotations

import socket

import numpy as np
import pytest

from schelling import Lattice
from schelling.explore import browser, create_app
from schelling.explore.limits import Limits
from schelling.explore.server import running
from schelling.lattice.stepper import LatticeStepper

from .test_browser import city_pixels, set_up

pytestmark = [pytest.mark.browser, pytest.mark.integration,
              pytest.mark.skipif(not browser.available(),
                                 reason=f"needs Playwright and Chromium at {browser.CHROMIUM}")]

TOKEN = "classroom-7"
PALETTE = np.array([[255, 255, 255], [0xC0, 0x39, 0x2B], [0x5D, 0xAD, 0xE2]], np.uint8)


@pytest.fixture(scope="module")
def chromium():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = browser.launch(pw)
        yield b
        b.close()


@pytest.fixture()
def page(chromium):
    context = chromium.new_context(viewport={"width": 1300, "height": 900})
    pg = context.new_page()
    errors: list[str] = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    yield pg
    context.close()
    assert not errors, f"the page raised: {errors}"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_the_banner_shows_when_the_server_goes_and_reconnecting_restores_the_run(page):
    port = free_port()
    with running(create_app(token=TOKEN), port=port) as url:
        page.goto(url + f"?token={TOKEN}")
        page.wait_for_function("window.explorer && explorer.framesDrawn > 0", timeout=15000)
        set_up(page, L=40, rho=0.3, seed=5)
        page.click("#step")
        page.wait_for_function("explorer.tNow === 1")
        assert page.is_hidden("#offline")
    # the server is gone
    page.wait_for_selector("#offline:not([hidden])", timeout=10000)
    text = page.inner_text("#offline-text")
    assert "server went away" in text and "same seed and parameters" in text
    assert page.is_visible("#reconnect")
    with running(create_app(token=TOKEN), port=port):  # back, knowing nothing of the page
        page.click("#reconnect")
        page.wait_for_function("explorer.state && explorer.state.params.L === 40 && "
                               "explorer.lastFrame && explorer.lastFrame.run === "
                               "explorer.state.run && explorer.lastFrame.width === 40",
                               timeout=15000)
        state = page.evaluate("explorer.state")
        assert page.is_hidden("#offline")
        assert state["seed"] == "5" and state["params"]["rho"] == 0.3 and state["t"] == 0
        assert state["run"] == 2  # the new server's default run, then this one
        # the same city as the library's, from the seed
        grid = LatticeStepper(Lattice(40), 0.3, seed=5).grid
        np.testing.assert_array_equal(city_pixels(page), PALETTE[grid])
        page.click("#step")  # and it runs on
        page.wait_for_function("explorer.tNow === 1")


def test_a_tab_past_the_cap_says_the_explorer_is_full(page, chromium):
    with running(create_app(limits=Limits(max_sessions=1))) as url:
        other = chromium.new_page()
        other.goto(url)
        other.wait_for_function("window.explorer && explorer.framesDrawn > 0", timeout=15000)
        page.goto(url)
        page.wait_for_selector("#offline:not([hidden])", timeout=10000)
        assert "this explorer is full: 1 tabs are open" in page.inner_text("#offline-text")
        frames = other.evaluate("explorer.framesDrawn")
        other.click("#step")  # the tab inside is unaffected
        other.wait_for_function(f"explorer.framesDrawn > {frames}")
        other.close()
