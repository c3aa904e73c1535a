"""What the explorer's tests share: a websocket client that speaks its protocol."""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

import pytest
from starlette.testclient import TestClient

from schelling.explore import create_app
from schelling.explore.protocol import FILE, FRAME, frame_image, unpack


class Tab:
    """One page's side of the protocol, over Starlette's test websocket."""

    def __init__(self, ws: Any) -> None:
        self.ws = ws
        self.frames: list[tuple[dict[str, Any], bytes]] = []
        self.texts: list[dict[str, Any]] = []
        self.image = b""  # the index image shown now
        self.deltas = 0  # frames that came as changes

    def send(self, **msg: Any) -> None:
        self.ws.send_text(json.dumps(msg))

    def recv(self) -> tuple[str, Any]:
        """The next message: ("text", obj), ("frame", (head, payload)) or ("file", ...)."""
        msg = self.ws.receive()
        if msg.get("text") is not None:
            obj = json.loads(msg["text"])
            self.texts.append(obj)
            return "text", obj
        kind, head, payload = unpack(msg["bytes"])
        if kind == FRAME:
            if head["kind"] == "image":  # rebuild the whole picture, as the page does
                self.deltas += "delta" in head
                payload = self.image = frame_image(self.image, head, payload)
            self.frames.append((head, payload))
            return "frame", (head, payload)
        assert kind == FILE
        return "file", (head, payload)

    def until(self, pred: Callable[[str, Any], bool], limit: int = 500) -> tuple[str, Any]:
        for _ in range(limit):
            kind, obj = self.recv()
            if pred(kind, obj):
                return kind, obj
        raise AssertionError("the expected message did not come")

    def text(self, type_: str) -> dict[str, Any]:
        return self.until(lambda k, o: k == "text" and o["type"] == type_)[1]

    def frame(self, ack: bool = True) -> tuple[dict[str, Any], bytes]:
        head, payload = self.until(lambda k, o: k == "frame")[1]
        if ack:
            self.send(type="ack", frame=head["frame"])
        return head, payload

    def file(self) -> tuple[dict[str, Any], bytes]:
        return self.until(lambda k, o: k == "file")[1]

    def error(self) -> str:
        return self.text("error")["message"]

    def setup(self, model: str, **params: Any) -> tuple[dict[str, Any], dict[str, Any], bytes]:
        """Set a run up; return its state and first frame (acknowledged)."""
        self.send(type="setup", model=model, params=params)
        state = self.text("state")
        while True:
            head, payload = self.frame()
            if head["run"] == state["run"]:
                return state, head, payload

    def opened(self) -> dict[str, Any]:
        """Read the greeting: schema, the default run's theory, state and first frame."""
        schema = self.text("schema")
        self.text("state")
        self.frame()
        return schema


@pytest.fixture()
def app():
    return create_app("lattice")


@pytest.fixture()
def client(app):
    with TestClient(app) as c:
        yield c


@pytest.fixture()
def tab(client):
    with client.websocket_connect("/ws") as ws:
        t = Tab(ws)
        t.opened()
        yield t
