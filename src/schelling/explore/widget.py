"""The explorer in a notebook: the same page and the same session, with the kernel as the server.

:class:`ExplorerWidget` is an `anywidget <https://anywidget.dev>`_ (JupyterLab, Notebook 7,
VS Code). Its front end is the explorer's own page: ``static/app.js``, ``plot.js``,
``style.css`` and the markup of ``index.html`` are read from the package when this module is
imported and wrapped in one ES module (:func:`build_esm`), which draws the page in a shadow
root of the output cell and hands app.js a *transport* that carries the protocol's messages
(:mod:`schelling.explore.protocol`) over the widget's custom messages: text messages as JSON
strings, frames and files as binary buffers, instead of a websocket.

Its Python side drives an explorer :class:`~schelling.explore.session.Session`, on an event
loop of its own in a background thread, so the kernel stays free for the cells that read the
run (:attr:`~ExplorerWidget.run`, :attr:`~ExplorerWidget.series`) and steer it
(:attr:`~ExplorerWidget.params`, :meth:`~ExplorerWidget.play`, :meth:`~ExplorerWidget.pause`,
:meth:`~ExplorerWidget.step`). Every run is the library's run of the same seed and parameters,
as on the page: ``w.run.python()`` is the call that makes it.

>>> import schelling as sg
>>> w = sg.Lattice(60).explore(rho=0.25, seed=7)   # doctest: +SKIP
>>> w.step(5); w.series.x.values[-1]                # doctest: +SKIP
"""

from __future__ import annotations

import asyncio
import json
import re
import threading
import time
import warnings
from collections.abc import Coroutine
from pathlib import Path
from typing import Any

from .. import _hooks
from ..errors import SchellingError
from . import protocol
from .schema import MODELS

try:  # the notebook extra
    import anywidget
except ImportError:  # pragma: no cover - exercised where the extra is missing
    anywidget = None

STATIC = Path(__file__).parent / "static"
INSTALL = "the notebook explorer needs the notebook extra: pip install 'schelling[notebook]'"
#: the longest a call from Python waits for the session (a Model B set-up can take seconds)
TIMEOUT = 120.0

# ---- the front end ------------------------------------------------------------------------
#: additions for a page inside an output cell: its layout follows the cell's width, not the
#: window's; the page's own rules stay as they are
_WIDGET_CSS = """
:host { display: block; }
.explorer-body { container-type: inline-size; background: #fff; }
@container (max-width: 1020px) { main { grid-template-columns: 300px 1fr; }
                                 #plots { grid-column: 1 / -1; } }
@container (max-width: 700px) { main { grid-template-columns: 1fr; } }
"""

#: the module around the page's scripts: ``/*PAGE*/`` becomes plot.js and app.js, which see
#: the shadow root as their ``document`` and the transport as ``explorerTransport``
_HOST_JS = r"""
const CSS = /*CSS*/;
const MARKUP = /*MARKUP*/;

function explorerPage(explorerTransport, document, window, setInterval) {
/*PAGE*/
  return app;
}

function render({ model, el }) {
  const host = globalThis.document.createElement("div");
  host.className = "schelling-explorer";
  el.appendChild(host);
  const root = host.attachShadow({ mode: "open" });
  root.innerHTML = `<style>${CSS}</style><div class="explorer-body">${MARKUP}</div>`;
  const timers = [], listeners = [], own = {};
  const real = globalThis.window;
  const doc = {
    getElementById: (id) => root.getElementById(id),
    querySelector: (s) => root.querySelector(s),
    querySelectorAll: (s) => root.querySelectorAll(s),
    createElement: (t) => globalThis.document.createElement(t),
    addEventListener: (t, f, o) => root.addEventListener(t, f, o),
    execCommand: (...a) => globalThis.document.execCommand(...a),
    get body() { return root.querySelector(".explorer-body"); },
    // the page's :root: custom properties set on the host are inherited by the shadow tree
    get documentElement() { return host; },
  };
  const addListener = (t, f, o) => { listeners.push([t, f, o]); real.addEventListener(t, f, o); };
  const win = new Proxy(real, {
    get: (t, k) => (k in own ? own[k] : k === "addEventListener" ? addListener
      : typeof t[k] === "function" ? t[k].bind(t) : t[k]),
    set: (t, k, v) => { own[k] = v; return true; },
  });
  const every = (f, ms) => {
    const id = globalThis.setInterval(f, ms);
    timers.push(id);
    return id;
  };
  const transport = {
    open(on) {
      model.on("msg:custom", (msg, buffers) => {
        if (msg.text !== undefined) on.text(JSON.parse(msg.text));
        else if (msg.binary) {
          const v = buffers[0];
          on.binary(v instanceof ArrayBuffer ? v
            : v.buffer.slice(v.byteOffset, v.byteOffset + v.byteLength));
        }
      });
      model.send({ hello: true });  // the session sends this view all it shows
    },
    send(text) { model.send({ text }); },
  };
  host.explorer = explorerPage(transport, doc, win, every);
  return () => {
    timers.forEach((id) => globalThis.clearInterval(id));
    listeners.forEach(([t, f, o]) => real.removeEventListener(t, f, o));
  };
}

export default { render };
"""


def page_markup() -> str:
    """The page's body (index.html without its scripts): the elements app.js fills."""
    html = (STATIC / "index.html").read_text(encoding="utf-8")
    body = re.search(r"<body>(.*?)<script", html, re.S)
    if body is None:
        raise SchellingError("the explorer's index.html has no body before its scripts")
    return body.group(1).strip()


def page_css() -> str:
    """style.css for a shadow root: the page's ``:root`` is the widget's host, its ``body``
    the page's box; then the widget's own few rules."""
    css = (STATIC / "style.css").read_text(encoding="utf-8")
    css = css.replace(":root", ":host")
    css = re.sub(r"(^|\n)body\s*\{", r"\1.explorer-body {", css)
    return css + _WIDGET_CSS


def build_esm() -> str:
    """The widget's ES module, from the page's own files (read now, not copied)."""
    page = "\n".join((STATIC / name).read_text(encoding="utf-8")
                     for name in ("plot.js", "map.js", "app.js"))
    return (_HOST_JS.replace("/*CSS*/", json.dumps(page_css()))
            .replace("/*MARKUP*/", json.dumps(page_markup()))
            .replace("/*PAGE*/", page))


# ---- the session's event loop --------------------------------------------------------------
class _Loop:
    """One asyncio loop in a daemon thread, for every widget of the kernel."""

    loop: asyncio.AbstractEventLoop | None = None
    _lock = threading.Lock()

    @classmethod
    def get(cls) -> asyncio.AbstractEventLoop:
        with cls._lock:
            if cls.loop is None or cls.loop.is_closed():
                loop = asyncio.new_event_loop()
                threading.Thread(target=loop.run_forever, name="schelling-explore",
                                 daemon=True).start()
                cls.loop = loop
            return cls.loop


def _call(coro: Coroutine[Any, Any, Any], timeout: float = TIMEOUT) -> Any:
    """Run ``coro`` on the sessions' loop and wait for its result."""
    future = asyncio.run_coroutine_threadsafe(coro, _Loop.get())
    try:
        return future.result(timeout)
    except TimeoutError:
        future.cancel()
        raise SchellingError(f"the explorer did not answer within {timeout:g} s") from None


# ---- from a library object to the page's controls -------------------------------------------
def _lattice_controls(lat: Any) -> dict[str, Any]:
    from ..lattice import Lattice

    if not isinstance(lat.rule, str) or lat.rule not in ("twin", "gauvin", "classic"):
        raise SchellingError("the explorer shows the twin, gauvin and classic rules; this lattice "
                             f"has {lat.rule_label}")
    out: dict[str, Any] = {"L": lat.L, "rule": lat.rule, "boundary": lat.boundary,
                           "neighbourhood": lat.neighbourhood, "radius": lat.radius}
    key = {"twin": "T", "gauvin": "T_share", "classic": "wanted_share"}[lat.rule]
    out[key] = lat.wanted_share if lat.rule == "classic" else lat.T
    kwargs = {k: v for k, v in out.items() if k not in ("T", "T_share", "wanted_share")}
    kwargs.update({"wanted_share": lat.wanted_share} if lat.rule == "classic" else {"T": lat.T})
    same = Lattice(**kwargs).parameters
    if same != lat.parameters:
        diff = sorted(k for k in same if same[k] != lat.parameters.get(k))
        raise SchellingError(f"the explorer cannot run this lattice as it is ({', '.join(diff)} "
                             "differ from what its controls offer)")
    return out


def controls_of(obj: Any) -> tuple[str, dict[str, Any]]:
    """The explorer's model and controls for a model (``Lattice``, ``WellMixed``, ``Ring``),
    a result with provenance (what their ``simulate`` returns) or a model name."""
    from ..lattice import Lattice
    from ..ring import Ring
    from ..wellmixed import WellMixed

    if obj is None:
        return "lattice", {}
    if isinstance(obj, str):
        if obj not in MODELS:
            raise SchellingError(f"model must be one of {', '.join(MODELS)}; got {obj!r}")
        return obj, {}
    if isinstance(obj, Lattice):
        return "lattice", _lattice_controls(obj)
    if isinstance(obj, WellMixed):
        if obj.T is None or obj.phi != 0.5:
            raise SchellingError("the explorer runs Model A with the paper's threshold rule and "
                                 "equal groups; this model has " + obj.label)
        return "wellmixed", {"K": obj.K, "T": obj.T}
    if isinstance(obj, Ring):
        return "ring", dict(obj.parameters)
    attrs = getattr(getattr(obj, "data", None), "attrs", None)
    if attrs and "parameters" in attrs and "model" in attrs:
        return _controls_of_result(attrs)
    raise SchellingError("explore a Lattice, WellMixed or Ring model, or a result of their "
                         f"simulate(); got {type(obj).__name__}")


def _controls_of_result(attrs: dict[str, Any]) -> tuple[str, dict[str, Any]]:
    """A result's model, parameters and seed (its replicate 0, from its start)."""
    from ..lattice import Lattice
    from ..ring import Ring
    from ..wellmixed import WellMixed

    p = json.loads(attrs["parameters"])
    seed = int(attrs["seed"])
    model = str(attrs["model"]).lower()
    if model == "lattice":
        fields = ("L", "T", "rule", "boundary", "neighbourhood", "radius", "wanted_share",
                  "wanted_count", "phi", "schedule")
        name, out = controls_of(Lattice(**{k: p[k] for k in fields if k in p}))
        return name, {**out, "rho": p["rho"], "seed": seed}
    if model == "wellmixed":
        if attrs.get("engine") != "micro":
            warnings.warn(f"this run was made by the {attrs.get('engine')} engine; the explorer "
                          "steps Model A residence by residence (engine 'micro'): the same seed "
                          "gives another run", stacklevel=3)
        name, out = controls_of(WellMixed(K=p["K"], T=p["T"]))
        return name, {**out, "N": p["N"], "rho": p["rho"], "seed": seed}
    if model == "ring":
        name, out = controls_of(Ring(p["N"], p["tau"], p["kappa"]))
        return name, {**out, "K": p["K"], "rho": p["rho"], "t_max": p["t_max"], "seed": seed}
    raise SchellingError(f"the explorer has no page for results of model {attrs['model']!r}")


# ---- the widget ------------------------------------------------------------------------------
if anywidget is not None:
    from .session import Session

    class ExplorerWidget(anywidget.AnyWidget):
        """The live explorer in a notebook cell, read and steered from Python.

        ``model``: "lattice", "wellmixed" or "ring"; ``params``: the page's controls (the
        others at their defaults; ``seed`` defaults to 1, None draws a fresh one).
        """

        _esm = build_esm()

        def __init__(self, model: str = "lattice", params: dict[str, Any] | None = None,
                     **kwargs: Any) -> None:
            super().__init__(**kwargs)
            self._last: dict[str, str] = {}  # schema, theory, state: for a view opening later
            self._errors: list[str] | None = None
            self._session = Session(self._send_text, self._send_bytes, model)
            self.on_msg(self._on_page)
            try:
                _call(self._session.start(dict(params or {})))
            except BaseException:
                _call(self._session.close())
                raise

        # ---- to the page (on the sessions' loop) -----------------------------------------
        async def _send_text(self, text: str) -> None:
            msg = json.loads(text)
            if msg["type"] in ("schema", "theory", "state"):
                self._last[msg["type"]] = text
            elif msg["type"] == "error" and self._errors is not None:
                self._errors.append(msg["message"])
            self.send({"text": text})

        async def _send_bytes(self, data: bytes) -> None:
            self.send({"binary": True}, [data])

        async def _greet(self) -> None:
            for kind in ("schema", "theory", "state"):
                if kind in self._last:
                    self.send({"text": self._last[kind]})
            self._session.redraw()

        # ---- from the page (on the kernel's thread) --------------------------------------
        def _on_page(self, _widget: Any, content: dict[str, Any], buffers: list[Any]) -> None:
            if content.get("hello"):
                coro = self._greet()
            elif isinstance(content.get("text"), str):
                coro = self._session.receive(content["text"])
            else:
                return
            asyncio.run_coroutine_threadsafe(coro, _Loop.get())

        # ---- from Python ------------------------------------------------------------------
        async def _do(self, msg: dict[str, Any]) -> list[str]:
            self._errors = []
            try:
                await self._session.receive(protocol.dumps(msg))
                return self._errors
            finally:
                self._errors = None

        def _command(self, **msg: Any) -> None:
            errors = _call(self._do(msg))
            if errors:
                raise SchellingError(errors[0])

        @property
        def run(self) -> Any:
            """The run shown: the explorer's adapter around the library's engine (``model``,
            ``params``, ``seed``, ``t``, ``steps``; ``python()`` is the library call that
            makes it). Pause before reading its state."""
            return self._session.run

        @property
        def model(self) -> str:
            return self._session.run.model

        @property
        def params(self) -> dict[str, Any]:
            """The run's parameters, seed included. Setting them sets up a new run with these
            changed and the others kept (the seed too, unless given)."""
            return dict(self._session.run.params)

        @params.setter
        def params(self, values: dict[str, Any]) -> None:
            self.setup(**values)

        def setup(self, model: str | None = None, **params: Any) -> None:
            """Set up a new run: of ``model`` (default: the one shown), with ``params`` changed
            from the run's (all of them at their defaults for another model)."""
            model = model or self.model
            base = self.params if model == self.model else {}
            self._command(type="setup", model=model, params={**base, **params})

        def play(self) -> None:
            """Run on, as the Play button does (in the background: the cell returns)."""
            self._command(type="play")

        def pause(self) -> None:
            self._command(type="pause")

        def step(self, t: float = 1.0) -> None:
            """Run ``t`` units of time now, and record the series there."""
            self._command(type="step", t=t)

        @property
        def playing(self) -> bool:
            return self._session.playing

        @property
        def speed(self) -> float:
            """Units of time per second; 0: as fast as it goes."""
            return self._session.speed

        @speed.setter
        def speed(self, value: float) -> None:
            self._command(type="speed", value=value)

        def wait(self, t: float | None = None, timeout: float = 60.0) -> None:
            """Block until the run reaches time ``t`` (then pause), or until it stops by
            itself (the end of a Model B run, a frozen city); a SchellingError after
            ``timeout`` seconds. The run plays in ticks, so it pauses at the first tick past
            ``t`` (at full speed a tick is 1/40 s of simulation); :meth:`step` runs an exact
            time."""
            end = time.monotonic() + timeout
            while self.playing and (t is None or self._session.run.t < t):
                if time.monotonic() > end:
                    raise SchellingError(f"the run did not reach t = {t} within {timeout:g} s")
                time.sleep(0.02)
            if t is not None:
                self.pause()

        async def _dataset(self) -> Any:
            from .export import dataset

            return dataset(self._session.run, {k: list(v) for k, v in
                                               self._session.series.items()})

        @property
        def series(self) -> Any:
            """The series recorded so far and the state now, as an xarray Dataset over ``t``
            with the provenance in its attributes (what the netCDF export holds)."""
            return _call(self._dataset())

        def __repr__(self) -> str:
            session = self.__dict__.get("_session")
            run = session.run if session is not None else None
            if run is None:
                return "ExplorerWidget(closed)"
            return (f"ExplorerWidget({run.model}, t={run.t:g}, seed={run.seed}, "
                    f"playing={session.playing})")

        def close(self) -> None:
            """Stop the run and close the widget."""
            session = self.__dict__.get("_session")
            loop = _Loop.loop
            if session is not None and loop is not None and loop.is_running() \
                    and session.run is not None:
                _call(session.close(), timeout=10)
            super().close()


def explore(obj: Any = None, **params: Any) -> Any:
    """The live explorer in a notebook cell, set up on ``obj``: a ``Lattice``, ``WellMixed`` or
    ``Ring`` (its parameters), a result of their ``simulate()`` (its parameters and seed), or a
    model name; ``params`` set or override the page's controls (``rho``, ``seed``, ...).

    Returns the :class:`ExplorerWidget` (shown when it ends a cell). Needs the ``notebook``
    extra.
    """
    if anywidget is None:
        raise SchellingError(INSTALL)
    model, controls = controls_of(obj)
    return ExplorerWidget(model, {**controls, **params})


_hooks.explore_hook = explore
