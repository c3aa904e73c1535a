"""Who may use the explorer: a token in the URL or a cookie, as Jupyter does it.

Away from this machine (any address that is not loopback) the server makes a random token
(:func:`secrets.token_urlsafe`) and prints the URL that carries it as ``?token=...``. Every
request, the page, each asset and the websocket, must then carry the token, in the query
string or in the cookie the first visit sets (HttpOnly, SameSite=Strict). The token is compared
in constant time (:func:`hmac.compare_digest`). A request without it, or with a wrong one, gets
403, and a websocket without it is refused before a session opens.

The token keeps out whoever can reach the port but was not given the URL; it does not encrypt
anything (there is no TLS), so on an untrusted network anyone who can read the traffic can read
the token too.
"""

from __future__ import annotations

import hmac
import ipaddress
import secrets
from http.cookies import SimpleCookie
from typing import Any
from urllib.parse import parse_qs

from ..errors import SchellingError

#: the query parameter that carries the token
PARAM = "token"


def is_loopback(host: str) -> bool:
    """Whether ``host`` is reachable from this machine only (127.0.0.0/8, ::1, localhost)."""
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:  # a host name: it may resolve to anything
        return False


def resolve_token(host: str, token: str | None = None, no_token: bool = False) -> str | None:
    """The token the server will require, or None for none.

    On loopback there is none unless ``token`` is given. Elsewhere there is always one:
    ``token`` if given, else a fresh random one; ``no_token`` is refused there.
    """
    if token is not None and no_token:
        raise SchellingError("--token and --no-token contradict each other; give one")
    if token is not None:
        if not token or len(token) > 256 or not token.isprintable() or not token.isascii() \
                or any(c in token for c in " ;,&#?%=\"'\\"):
            raise SchellingError("--token must be 1 to 256 printable ASCII characters without "
                                 "spaces or any of ;,&#?%=\"'\\")
        return token
    if is_loopback(host):
        return None
    if no_token:
        raise SchellingError(f"--no-token is only allowed on a loopback host (127.0.0.1, ::1); "
                             f"{host} can be reached from the network")
    return secrets.token_urlsafe(24)


def _equal(given: str | None, token: str) -> bool:
    if given is None:
        return False
    return hmac.compare_digest(given.encode("utf-8", "surrogatepass"), token.encode())


def cookie_name(scope: dict[str, Any]) -> str:
    """One cookie per port: cookies do not tell ports apart, explorers on one host should."""
    server = scope.get("server") or ("", 0)
    return f"schelling-explore-{server[1]}"


def _headers(scope: dict[str, Any], name: bytes) -> list[str]:
    return [v.decode("latin-1") for k, v in scope.get("headers", []) if k == name]


def given_tokens(scope: dict[str, Any]) -> tuple[str | None, str | None]:
    """``(from the query string, from the cookie)`` of a request."""
    query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
    from_query = query.get(PARAM, [None])[-1]
    from_cookie = None
    name = cookie_name(scope)
    for header in _headers(scope, b"cookie"):
        jar: SimpleCookie = SimpleCookie()
        try:
            jar.load(header)
        except Exception:  # a malformed cookie header is no token
            continue
        if name in jar:
            from_cookie = jar[name].value
    return from_query, from_cookie


class TokenGate:
    """ASGI middleware: pass a request on only if it carries ``token``; 403 otherwise.

    A page fetched with the token in its query string gets it back as a cookie, so that its
    assets and its websocket need not carry it in their URLs.
    """

    def __init__(self, app: Any, token: str) -> None:
        self.app = app
        self.token = token

    async def __call__(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        from_query, from_cookie = given_tokens(scope)
        by_query = _equal(from_query, self.token)
        if not (by_query or _equal(from_cookie, self.token)):
            await self._refuse(scope, receive, send)
            return
        if scope["type"] == "http" and by_query and from_cookie != self.token:
            send = self._with_cookie(scope, send)
        await self.app(scope, receive, send)

    def _with_cookie(self, scope: dict[str, Any], send: Any) -> Any:
        cookie = (f"{cookie_name(scope)}={self.token}; Path=/; HttpOnly; SameSite=Strict"
                  .encode())

        async def sending(message: dict[str, Any]) -> None:
            if message["type"] == "http.response.start":
                message = {**message,
                           "headers": [*message.get("headers", []), (b"set-cookie", cookie)]}
            await send(message)
        return sending

    @staticmethod
    async def _refuse(scope: dict[str, Any], receive: Any, send: Any) -> None:
        if scope["type"] == "websocket":
            await receive()  # websocket.connect
            await send({"type": "websocket.close", "code": 1008})  # before accept: HTTP 403
            return
        body = (b"403: this explorer needs its token: open the URL with ?token=... that the "
                b"server printed when it started\n")
        await send({"type": "http.response.start", "status": 403,
                    "headers": [(b"content-type", b"text/plain; charset=utf-8"),
                                (b"content-length", str(len(body)).encode()),
                                (b"cache-control", b"no-store")]})
        await send({"type": "http.response.body", "body": body})
