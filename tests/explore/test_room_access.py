"""The explorer served to a room: the token on every route, the cookie, the CLI's options."""

from __future__ import annotations

import pytest
from starlette.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from schelling.cli import main
from schelling.errors import SchellingError
from schelling.explore import access, create_app
from schelling.explore.access import TokenGate, is_loopback, resolve_token
from schelling.explore.limits import parse_size
from schelling.explore.server import STATIC, url_for

from .conftest import Tab

TOKEN = "room-token-42"
ASSETS = sorted("/static/" + p.name for p in STATIC.iterdir() if p.is_file())


def open_routes(client: TestClient, query: str = "") -> list[str]:
    """The routes (page, each asset, the websocket) that let this client in."""
    let_in = [path for path in ["/", *ASSETS] if client.get(path + query).status_code != 403]
    try:
        with client.websocket_connect("/ws" + query) as ws:
            Tab(ws).text("schema")
            let_in.append("/ws")
    except WebSocketDisconnect as err:
        assert err.code == 1008  # refused before accept: an HTTP 403 on a real server
    return let_in


def test_every_route_needs_the_token():
    assert {"/static/app.js", "/static/index.html", "/static/plot.js",
            "/static/style.css"} <= set(ASSETS)
    app = create_app(token=TOKEN)
    with TestClient(app) as client:
        assert open_routes(client) == []
        for wrong in ("wrong", TOKEN[:-1], TOKEN + "x", "", TOKEN.upper()):
            assert open_routes(client, f"?token={wrong}") == [], wrong
        assert client.get("/").text.startswith("403: this explorer needs its token")
        assert not app.state.sessions and len(app.state.budget) == 0  # no session was opened
    with TestClient(app) as client:  # the token in every URL: every route lets it in
        assert open_routes(client, f"?token={TOKEN}") == ["/", *ASSETS, "/ws"]


def test_a_gate_on_the_page_only_is_caught():
    """The wrong variant: a gate in front of the page but not its assets and websocket."""

    class PageOnlyGate(TokenGate):
        async def __call__(self, scope, receive, send):
            if scope.get("path") == "/":
                return await super().__call__(scope, receive, send)
            return await self.app(scope, receive, send)

    app = create_app()
    with TestClient(PageOnlyGate(app, TOKEN)) as client:
        assert open_routes(client) == [*ASSETS, "/ws"]


def test_the_first_visit_sets_a_cookie_that_lets_the_rest_in():
    app = create_app(token=TOKEN)
    with TestClient(app) as client:
        first = client.get(f"/?token={TOKEN}")
        assert first.status_code == 200 and "<title>schelling explore</title>" in first.text
        cookie = first.headers["set-cookie"]
        assert cookie.startswith(f"{access.cookie_name({'server': ('testserver', 80)})}"
                                 f"={TOKEN};")
        assert "HttpOnly" in cookie and "SameSite=Strict" in cookie and "Path=/" in cookie
        # now without the token in the URLs: the cookie carries it
        assert open_routes(client) == ["/", *ASSETS, "/ws"]
        assert "set-cookie" not in client.get("/").headers  # set once, not on every request
    with TestClient(app) as client:  # a wrong cookie is no better than none
        client.cookies.set(access.cookie_name({"server": ("testserver", 80)}), "forged")
        assert open_routes(client) == []


def test_without_a_token_the_explorer_is_open_as_before(client):
    assert open_routes(client) == ["/", *ASSETS, "/ws"]
    assert "set-cookie" not in client.get(f"/?token={TOKEN}").headers


def test_the_token_policy():
    for host in ("127.0.0.1", "localhost", "::1", "127.0.0.2"):
        assert is_loopback(host)
        assert resolve_token(host) is None
        assert resolve_token(host, no_token=True) is None
        assert resolve_token(host, token="abc") == "abc"
    for host in ("0.0.0.0", "::", "192.168.1.20", "10.0.0.5", "my-laptop.local"):
        assert not is_loopback(host)
        a, b = resolve_token(host), resolve_token(host)
        assert a != b and len(a) >= 32 and a.replace("-", "").replace("_", "").isalnum()
        assert resolve_token(host, token="abc") == "abc"
        with pytest.raises(SchellingError, match="only allowed on a loopback host"):
            resolve_token(host, no_token=True)
    for bad in ("", "a b", "x;y", "é", "a" * 300):
        with pytest.raises(SchellingError, match="--token must be"):
            resolve_token("0.0.0.0", token=bad)
    assert url_for("0.0.0.0", 8050, "abc") == "http://127.0.0.1:8050/?token=abc"
    assert url_for("::1", 8050, None) == "http://[::1]:8050/"


def test_no_token_off_loopback_is_a_one_line_error(capsys):
    assert main(["explore", "--no-browser", "--host", "0.0.0.0", "--no-token"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--no-token is only allowed on a loopback host" in err


@pytest.mark.parametrize("args, expected", [
    (["--memory", "lots"], "--memory must be a size"),
    (["--memory", "10KB"], "at least 1MB"),
    (["--max-sessions", "0"], "--max-sessions must be a whole number, at least 1"),
    (["--token", "a b"], "--token must be"),
])
def test_bad_room_options_are_one_line_errors(capsys, args, expected):
    assert main(["explore", "--no-browser", "--port", "0", *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and expected in err


def test_memory_sizes():
    assert parse_size("512MB") == 512 * 2**20
    assert parse_size("1GB") == parse_size("1g") == parse_size("1 GiB") == 2**30
    assert parse_size("1.5GB") == 3 * 2**29
    assert parse_size(2**21) == 2**21
    for bad in ("", "GB", "-1GB", "1PB", "1e9"):
        with pytest.raises(SchellingError):
            parse_size(bad)
