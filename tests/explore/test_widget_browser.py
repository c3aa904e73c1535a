"""The notebook explorer in a real JupyterLab, driven by Playwright in headless Chromium.

The test starts its own JupyterLab on the loopback (a random token, a temporary root with a
notebook it writes), opens the notebook, runs ``sg.Lattice(100).explore()``, presses Play on
the widget and sets the parameters from a second cell, then stops the server. Screenshots go
to ``$SCHELLING_ARTIFACTS`` if set, else to pytest's temporary directory.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import secrets
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from schelling import Lattice
from schelling.explore import browser
from schelling.explore.render import PALETTE
from schelling.lattice.stepper import LatticeStepper

pytestmark = [
    pytest.mark.browser, pytest.mark.integration,
    pytest.mark.skipif(not browser.available(),
                       reason=f"needs Playwright and Chromium at {browser.CHROMIUM}"),
    pytest.mark.skipif(importlib.util.find_spec("jupyterlab") is None
                       or importlib.util.find_spec("anywidget") is None,
                       reason="needs JupyterLab and anywidget: pip install 'schelling[notebook]'"),
]

CELLS = [
    "import schelling as sg\nw = sg.Lattice(100).explore()\nw",
    'w.params = {"L": 60, "rho": 0.3, "seed": 11}\nw.params["L"], w.run.t',
]
HOST = "document.querySelector('.schelling-explorer')"


def _notebook(cells: list[str]) -> dict:
    return {"nbformat": 4, "nbformat_minor": 5,
            "metadata": {"kernelspec": {"name": "python3", "display_name": "Python 3",
                                        "language": "python"}},
            "cells": [{"cell_type": "code", "id": f"c{i}", "metadata": {}, "outputs": [],
                       "execution_count": None, "source": src} for i, src in enumerate(cells)]}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """A JupyterLab on the loopback serving a temporary folder; yields (url, token)."""
    root = tmp_path_factory.mktemp("lab")
    home = tmp_path_factory.mktemp("jupyter-home")
    (root / "explore.ipynb").write_text(json.dumps(_notebook(CELLS)))
    token, port = secrets.token_hex(16), _free_port()
    env = {**os.environ, "JUPYTER_CONFIG_DIR": str(home / "config"),
           "JUPYTER_RUNTIME_DIR": str(home / "runtime"), "IPYTHONDIR": str(home / "ipython"),
           "JUPYTERLAB_SETTINGS_DIR": str(home / "settings"),
           "JUPYTERLAB_WORKSPACES_DIR": str(home / "workspaces")}
    news = (home / "settings" / "@jupyterlab" / "apputils-extension"
            / "notification.jupyterlab-settings")
    news.parent.mkdir(parents=True)
    news.write_text(json.dumps({"fetchNews": "false"}))  # no question about news over the page
    log = (home / "lab.log").open("w")
    proc = subprocess.Popen(
        [sys.executable, "-m", "jupyter", "lab", "--no-browser", "--ip=127.0.0.1",
         f"--port={port}", "--ServerApp.port_retries=0", f"--IdentityProvider.token={token}",
         f"--ServerApp.root_dir={root}", "--LabApp.news_url=None",
         *(["--allow-root"] if hasattr(os, "geteuid") and os.geteuid() == 0 else [])],
        stdout=log, stderr=subprocess.STDOUT, env=env, cwd=root)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 40
        while True:
            try:
                urllib.request.urlopen(f"{url}/api/status?token={token}", timeout=2).read()
                break
            except OSError:
                if proc.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError("JupyterLab did not start:\n"
                                       + (home / "lab.log").read_text()[-3000:]) from None
                time.sleep(0.3)
        yield url, token
    finally:
        proc.terminate()
        try:
            proc.wait(15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)
        log.close()


@pytest.fixture()
def artifacts(tmp_path) -> Path:
    out = Path(os.environ.get("SCHELLING_ARTIFACTS") or tmp_path)
    out.mkdir(parents=True, exist_ok=True)
    return out


def _city(page) -> np.ndarray:
    """The widget's city canvas as an (H, W, 3) array, one pixel per site."""
    w, h, flat = page.evaluate(f"""() => {{
        const c = {HOST}.shadowRoot.getElementById('city');
        const d = c.getContext('2d', {{willReadFrequently: true}})
                   .getImageData(0, 0, c.width, c.height);
        return [c.width, c.height, Array.from(d.data)]; }}""")
    return np.array(flat, dtype=np.uint8).reshape(h, w, 4)[..., :3]


def _run_cell(page, index: int) -> None:
    cell = page.locator(".jp-Notebook .jp-Cell").nth(index)
    cell.locator(".cm-content").click()
    page.keyboard.press("Shift+Enter")
    prompt = cell.locator(".jp-InputPrompt")
    page.wait_for_function("(el) => /\\[[*0-9]+\\]/.test(el.textContent)",
                           arg=prompt.element_handle(), timeout=10000)


def test_the_widget_plays_in_jupyterlab_and_follows_python(lab, artifacts):
    from playwright.sync_api import sync_playwright

    url, token = lab
    with sync_playwright() as pw:
        chromium = browser.launch(pw)
        try:
            page = chromium.new_page(viewport={"width": 1500, "height": 1250})
            errors: list[str] = []
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(f"{url}/lab/tree/explore.ipynb?token={token}")
            page.wait_for_selector(".jp-Notebook .jp-Cell .cm-content", timeout=30000)
            page.wait_for_selector("text=/\\| Idle/", timeout=30000)  # the kernel is up
            _run_cell(page, 0)
            page.wait_for_function(f"{HOST} && {HOST}.explorer.framesDrawn > 0 && "
                                   f"{HOST}.explorer.lastFrame.width === 100", timeout=40000)
            explorer = page.locator(".schelling-explorer")
            assert explorer.locator("#models button").count() == 4
            command = explorer.locator("#command").inner_text()
            assert "--L 100 --rho 0.2 --rule twin --T 3" in command
            before = _city(page)
            frames0 = int(explorer.locator("#frames").inner_text())
            explorer.locator("#play").click()
            page.wait_for_function(f"{HOST}.explorer.framesDrawn > {frames0 + 5} && "
                                   f"{HOST}.explorer.series.t.length > 5", timeout=20000)
            explorer.locator("#play").click()  # pause
            page.wait_for_function(f"!{HOST}.explorer.state.playing")
            assert int(explorer.locator("#frames").inner_text()) > frames0 + 5
            assert float(explorer.locator("#t").inner_text()) > 0
            moved = int(np.any(_city(page) != before, axis=2).sum())
            assert moved > 100, f"the city changed in only {moved} sites"
            with page.expect_download() as info:  # the exports travel over the kernel too
                explorer.locator("button[data-export=csv]").click()
            download = info.value
            assert re.fullmatch(r"schelling-lattice-seed1-t[0-9.]+\.csv",
                                download.suggested_filename)
            lines = Path(download.path()).read_text().splitlines()
            assert "t,x,s,unhappy,accepted,w_A,w_B" in lines
            page.wait_for_timeout(300)  # the plots are redrawn within 0.1 s of the last frame
            playing = artifacts / "explorer-jupyterlab-played.png"
            explorer.locator("header").scroll_into_view_if_needed()
            page.screenshot(path=str(playing))

            _run_cell(page, 1)  # w.params = {...} from Python: the page follows
            page.wait_for_function(f"{HOST}.explorer.state.params.L === 60 && "
                                   f"{HOST}.explorer.lastFrame.width === 60 && "
                                   f"{HOST}.explorer.lastFrame.run === "
                                   f"{HOST}.explorer.state.run", timeout=20000)
            assert explorer.locator("#p-L").input_value() == "60"
            assert explorer.locator("#p-rho").input_value() == "0.3"
            assert explorer.locator("#p-seed").input_value() == "11"
            page.wait_for_selector(".jp-Cell >> nth=1 >> .jp-OutputArea-output >> text=(60, 0.0)")
            # the picture is the library's city of that seed, site for site
            lut = np.array([[int(c[i:i + 2], 16) for i in (1, 3, 5)] for c in PALETTE], np.uint8)
            start = LatticeStepper(Lattice(60), 0.3, seed=11).grid
            np.testing.assert_array_equal(_city(page), lut[start])
            explorer.locator("header").scroll_into_view_if_needed()
            path = artifacts / "explorer-jupyterlab.png"
            page.screenshot(path=str(path))
            # typing in the page's boxes is the page's: no notebook shortcut fires ("a" in
            # command mode inserts a cell above), and Enter sets up, as on the page
            cells = page.locator(".jp-Notebook .jp-Cell").count()
            box = explorer.locator("#p-L")
            box.click()
            box.press("a")
            box.press("Control+a")
            box.press_sequentially("80")
            box.press("Enter")
            page.wait_for_function(f"{HOST}.explorer.lastFrame.width === 80", timeout=20000)
            assert page.locator(".jp-Notebook .jp-Cell").count() == cells
            assert path.stat().st_size > 20_000 and playing.stat().st_size > 20_000
            assert not errors, f"the page raised: {errors}"
        finally:
            chromium.close()
