"""Fuzzed messages never break a session: whatever a page (or anyone who has the token) sends,
each bad message is answered with an error, the session's loop lives on, and a valid set-up
and step afterwards give exactly the library's run.

The messages are drawn from the protocol's own shapes (every type, its fields present,
missing, mistyped or extra) and from raw text and bytes. Model B is left out of the set-ups:
its run is computed whole when it is set up (seconds), which would make the fuzz slow.
"""

from __future__ import annotations

import asyncio
import json

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from schelling import Lattice
from schelling.errors import SchellingError
from schelling.explore.film import FilmBudget
from schelling.explore.protocol import FRAME, MESSAGES, frame_image, parse_message, unpack
from schelling.explore.schema import SCHEMAS
from schelling.explore.session import Session
from schelling.lattice.stepper import LatticeStepper

scalars = (st.none() | st.booleans() | st.integers(-10**12, 10**12)
           | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=12))
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=3)
                      | st.dictionaries(st.text(max_size=6), inner, max_size=3), max_leaves=6)
PARAM_NAMES = sorted({p.name for m in ("lattice", "wellmixed") for p in SCHEMAS[m].params})
# plausible values of the fields, beside anything at all (few distinct valid set-ups: each new
# one builds a city and perhaps a mean field, and the fuzz is about the messages)
FIELD_VALUES = {
    "model": st.sampled_from(["lattice", "wellmixed", "Lattice", "", "city"]) | values,
    "params": st.dictionaries(st.sampled_from(PARAM_NAMES) | st.text(max_size=8),
                              st.sampled_from([-1, 0, 0.1, 0.25, 1, 2, 3, 20, 60, 5000])
                              | values, max_size=5)
    | values,
    "t": st.floats(-1, 20) | st.sampled_from([1e4, 1e5, 0, -0.0]) | values,
    "value": st.sampled_from([0, 1, 10, 1e4, 2e4, 1e-4]) | values,
    "unhappy": st.booleans() | values,
    "frame": st.integers(-3, 50) | values,
    "format": st.sampled_from(["png", "csv", "netcdf", "svg", "../x"]) | values,
}


@st.composite
def shaped(draw) -> str:
    """A message of one of the protocol's types, its fields perhaps wrong."""
    kind = draw(st.sampled_from([*MESSAGES, "launch", None]))
    allowed = sorted(MESSAGES[kind][0]) if kind in MESSAGES else ["model"]
    msg: dict = {} if kind is None else {"type": kind}
    for field in allowed:
        if draw(st.booleans()) or draw(st.booleans()):
            msg[field] = draw(FIELD_VALUES[field])
    if draw(st.integers(0, 5)) == 0:
        msg[draw(st.text(min_size=1, max_size=6))] = draw(values)
    try:
        return json.dumps(msg)
    except ValueError:
        return json.dumps(msg, default=str)


messages = (shaped() | st.text(max_size=40) | st.binary(max_size=20)
            | values.map(lambda v: json.dumps(v)))


class Page:
    """A page that keeps what it gets and acknowledges every frame at once."""

    def __init__(self) -> None:
        self.texts: list[dict] = []
        self.frames: list[tuple[dict, bytes]] = []
        self.session: Session | None = None

    async def text(self, data: str) -> None:
        self.texts.append(json.loads(data))

    async def binary(self, data: bytes) -> None:
        kind, head, payload = unpack(data)
        if kind == FRAME:
            self.frames.append((head, payload))
            ack = json.dumps({"type": "ack", "frame": head["frame"]})
            asyncio.get_running_loop().call_soon(
                lambda: asyncio.ensure_future(self.session.receive(ack)))


def refused(msg) -> bool:
    try:
        parse_message(msg)
    except SchellingError:
        return True
    return False


async def fuzz_then_use(msgs: list) -> tuple[Page, int]:
    page = Page()
    session = Session(page.text, page.binary, "lattice", budget=FilmBudget(2**26))
    page.session = session
    await session.start()
    for msg in msgs:
        await session.receive(msg)
        await asyncio.sleep(0)  # let the loop run: play, long steps and frames go on
        assert not session._task.done(), "the session's loop died"
    errors = sum(t["type"] == "error" for t in page.texts)
    await session.receive(json.dumps({"type": "setup", "model": "lattice",
                                      "params": {"L": 20, "rho": 0.2, "seed": 1}}))
    await session.receive(json.dumps({"type": "step", "t": 2}))
    for _ in range(400):  # the state and then the frame of the step (bounded)
        await asyncio.sleep(0.005)
        if page.frames and page.frames[-1][0]["t"] == 2.0:
            break
    await session.close()
    return page, errors


@settings(max_examples=30, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(st.lists(messages, min_size=1, max_size=8))
def test_fuzzed_messages_never_break_a_session(msgs):
    page, errors = asyncio.run(fuzz_then_use(msgs))
    assert errors >= sum(refused(m) for m in msgs)  # every refused message was answered
    state = next(t for t in reversed(page.texts) if t["type"] == "state")
    assert state["t"] == 2.0 and state["params"]["L"] == 20 and state["seed"] == "1"
    head = page.frames[-1][0]
    assert head["t"] == 2.0 and head["width"] == 20 and head["run"] == state["run"]
    image = b""  # the picture as the page rebuilds it from the last run's frames
    for h, payload in page.frames:
        if h["run"] == state["run"]:
            image = frame_image(image, h, payload)
    st_ = LatticeStepper(Lattice(20), 0.2, seed=1)
    st_.advance(2 * 400)
    shown = np.frombuffer(image, np.uint8).reshape(20, 20)
    shown = np.where(shown > 2, shown - 2, shown)  # a fuzzed "view" may have marked the unhappy
    np.testing.assert_array_equal(shown, st_.grid)


def test_the_fuzz_reaches_every_message_type():
    """The strategy is not vacuous: it yields every type, valid ones and refused ones."""
    drawn: list[str] = []

    @settings(max_examples=400, deadline=None, database=None, derandomize=True)
    @given(shaped())
    def record(text: str) -> None:
        drawn.append(text)

    record()
    seen, valid, bad = set(), 0, 0
    for text in drawn:
        try:
            kind, _ = parse_message(text)
            seen.add(kind)
            valid += 1
        except SchellingError:
            bad += 1
    assert seen == set(MESSAGES) and valid > 20 and bad > 20
