"""The explorer's web server: the page, its assets, and one websocket per tab.

A small ASGI application (Starlette) served by uvicorn. Every asset ships in the package
(``static/``), so it works offline. It listens on 127.0.0.1 unless told otherwise; away from
loopback every request must carry a token (:mod:`schelling.explore.access`). A websocket from a
page of another origin is refused, so a web site open in the same browser cannot drive the
explorer. The server holds to its :class:`~schelling.explore.limits.Limits` (open tabs, the
films' memory, idle tabs) and shares its time fairly among the tabs that play
(:mod:`schelling.explore.fair`). Ctrl-C or SIGTERM closes every tab (the page says so and
offers to reconnect) and stops the server within two seconds.
"""

from __future__ import annotations

import asyncio
import signal
import socket
import sys
import threading
import time
import webbrowser
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from urllib.parse import urlsplit

from starlette.applications import Starlette
from starlette.middleware import Middleware
from starlette.responses import FileResponse
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.websockets import WebSocket, WebSocketDisconnect

from ..errors import SchellingError
from . import protocol
from .access import TokenGate, is_loopback, resolve_token
from .fair import Scheduler, stop_worker
from .film import FilmBudget
from .limits import Limits
from .schema import MODELS
from .session import Session

STATIC = Path(__file__).parent / "static"


def _same_origin(ws: WebSocket) -> bool:
    """A browser says where the page came from; it must be this server."""
    origin = ws.headers.get("origin")
    if origin is None:  # not a browser (a script, a test client)
        return True
    return urlsplit(origin).netloc == ws.headers.get("host")


def create_app(default_model: str = "lattice", *, token: str | None = None,
               limits: Limits | None = None) -> Starlette:
    """The ASGI application; ``default_model`` is the model a new tab opens with.

    With ``token``, every request must carry it (:class:`~schelling.explore.access.TokenGate`).
    ``limits`` caps the open tabs, the films' memory and an idle tab's life (defaults:
    :class:`~schelling.explore.limits.Limits`).
    """
    if default_model not in MODELS:
        raise SchellingError(f"--model must be one of {', '.join(MODELS)}; got {default_model!r}")
    limits = limits or Limits()
    sessions: set[Session] = set()
    scheduler = Scheduler()
    budget = FilmBudget(limits.memory)

    async def index(request: object) -> FileResponse:
        return FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-store"})

    async def websocket(ws: WebSocket) -> None:
        if not _same_origin(ws):
            await ws.close(code=1008)
            return
        if len(sessions) >= limits.max_sessions:
            await _refuse_full(ws, limits.max_sessions)
            return
        model = ws.query_params.get("model", default_model)
        if model not in MODELS:
            model = default_model
        session = Session(ws.send_text, ws.send_bytes, model, scheduler=scheduler,
                          budget=budget)
        sessions.add(session)  # before the first await: the cap holds however many connect
        try:
            await ws.accept()
            await session.start()
            await _serve_messages(ws, session, limits.idle)
        except WebSocketDisconnect:
            pass
        finally:
            await session.close()
            sessions.discard(session)

    routes = [
        Route("/", index),
        WebSocketRoute("/ws", websocket),
        Mount("/static", StaticFiles(directory=STATIC), name="static"),
    ]
    middleware = [Middleware(TokenGate, token=token)] if token is not None else []
    app = Starlette(routes=routes, middleware=middleware)
    app.state.sessions = sessions  # the open tabs (a closed tab leaves this set)
    app.state.scheduler = scheduler
    app.state.budget = budget  # the films of all tabs together
    app.state.limits = limits
    return app


async def _refuse_full(ws: WebSocket, cap: int) -> None:
    """A tab past the cap is told so, on its page, and closed; the others go on."""
    message = (f"this explorer is full: {cap} tabs are open, the most it serves; close a tab "
               "or wait, then reconnect")
    await ws.accept()
    await ws.send_text(protocol.dumps({"type": "full", "message": message}))
    await ws.close(code=1013, reason="full")  # 1013: try again later


async def _serve_messages(ws: WebSocket, session: Session, idle: float) -> None:
    """Hand the page's messages to its session, in order, until it goes, or says nothing for
    ``idle`` seconds (then it is closed, and its page offers to reconnect). The next message is
    read while one is handled, so that a tab that goes (or a server that stops) does not wait
    for a set-up under way."""
    reading = asyncio.ensure_future(ws.receive())
    while True:
        try:
            message = await asyncio.wait_for(reading, idle)
        except TimeoutError:
            span = f"{idle / 60:g} minutes" if idle >= 120 else f"{idle:g} s"
            await ws.close(code=1000, reason=f"closed after {span} without a message")
            return
        if message["type"] == "websocket.disconnect":
            return
        text = message.get("text")
        handling = asyncio.ensure_future(session.receive(text if text is not None
                                                         else message.get("bytes")))
        reading = asyncio.ensure_future(ws.receive())
        await asyncio.wait({handling, reading}, return_when=asyncio.FIRST_COMPLETED)
        if reading.done() and not reading.cancelled() and reading.exception() is None \
                and reading.result()["type"] == "websocket.disconnect":
            handling.cancel()
            return
        try:
            await handling
        except BaseException:
            reading.cancel()
            raise


def _listen(host: str, port: int) -> socket.socket:
    """A listening socket, or a SchellingError that says what to do."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError as err:
        sock.close()
        hint = f"; is another explorer running? try --port {port + 1}" if port else ""
        raise SchellingError(f"cannot listen on {host}:{port}: {err.strerror}{hint}") from None
    sock.listen(64)
    return sock


def url_for(host: str, port: int, token: str | None = None) -> str:
    """The URL to open; with ``token``, carrying it as ``?token=``."""
    shown = "127.0.0.1" if host in ("0.0.0.0", "") else "::1" if host == "::" else host
    if ":" in shown:
        shown = f"[{shown}]"
    return f"http://{shown}:{port}/" + (f"?token={token}" if token else "")


def network_address() -> str | None:
    """This machine's address on its network, as others would reach it (None if unknown).
    A UDP socket "connected" to a private address sends nothing; it only picks the route."""
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
            probe.connect(("10.254.254.254", 1))
            address = probe.getsockname()[0]
    except OSError:
        return None
    return None if is_loopback(address) else address


def _server(app: Starlette) -> object:
    import uvicorn

    # no per-message deflate: compressing a megabyte frame costs the server more time than
    # sending it over the loopback (measured: 10 times fewer frames at L = 1000)
    config = uvicorn.Config(app, log_level="warning", ws="websockets-sansio", lifespan="off",
                            timeout_graceful_shutdown=2, ws_max_size=2**20,
                            ws_per_message_deflate=False)
    return uvicorn.Server(config)


@contextmanager
def running(app: Starlette | None = None, host: str = "127.0.0.1", port: int = 0
            ) -> Iterator[str]:
    """Serve ``app`` (default: a new explorer) in a background thread while the block runs;
    yields its URL. For tests and benchmarks."""
    app = app or create_app()
    sock = _listen(host, port)
    server = _server(app)
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    while not server.started:
        if not thread.is_alive():
            raise SchellingError("the explorer's server did not start")
        time.sleep(0.02)
    try:
        yield url_for(host, sock.getsockname()[1])
    finally:
        server.should_exit = True
        thread.join(10)
        sock.close()


def serve(model: str = "lattice", host: str = "127.0.0.1", port: int = 8050,
          open_browser: bool = True, announce: Callable[[str], None] | None = None, *,
          token: str | None = None, no_token: bool = False, limits: Limits | None = None
          ) -> str:
    """Serve the explorer until Ctrl-C or SIGTERM; return its URL.

    ``port=0`` takes a free port. ``announce(url)`` is called once it listens (default: print
    the URL). Away from loopback a token is required (``token``, or a random one; see
    :func:`~schelling.explore.access.resolve_token`) and the URL carries it; ``no_token`` is
    allowed on loopback only. ``limits``: see :class:`~schelling.explore.limits.Limits`.
    """
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise SchellingError(f"--port must be between 0 and 65535; got {port!r}")
    token = resolve_token(host, token, no_token)
    app = create_app(model, token=token, limits=limits)
    sock = _listen(host, port)
    url = url_for(host, sock.getsockname()[1], token)
    if not is_loopback(host):
        where = network_address() if host in ("0.0.0.0", "::", "") else None
        sys.stderr.write(
            f"schelling: note: serving on {host}: whoever has the URL with its token can use the "
            "explorer; there is no TLS, so serve it on a trusted network only"
            + (f"; on the network: {url_for(where, sock.getsockname()[1], token)}"
               if where else "") + "\n")
    server = _server(app)

    def when_ready() -> None:
        while not server.started and not server.should_exit:
            time.sleep(0.05)
        if server.started:
            (announce or (lambda u: print(f"schelling explore: {u}  (Ctrl-C stops it)",
                                          flush=True)))(url)
            if open_browser:
                webbrowser.open(url)

    threading.Thread(target=when_ready, daemon=True).start()
    with _sigterm_stops():
        try:
            server.run(sockets=[sock])
        except KeyboardInterrupt:  # uvicorn shut down cleanly, then passes Ctrl-C on: the way out
            pass
        finally:
            sock.close()
            stop_worker()
    return url


@contextmanager
def _sigterm_stops() -> Iterator[None]:
    """Under uvicorn, SIGTERM shuts the server down gracefully, as Ctrl-C does; uvicorn then
    raises the signal again, which would kill the process before it reports. Here that second
    SIGTERM is taken as the way out, as Ctrl-C's KeyboardInterrupt is."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, lambda signum, frame: None)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
