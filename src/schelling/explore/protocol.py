"""The explorer's messages: what the page may send, checked, and the binary frames it gets.

Page -> server: JSON text messages, one object each, with a ``type``:

=============  ===============================================================================
``setup``      ``{"model": "lattice", "params": {...}}``: build a new run from the controls
``step``       ``{"t": 1}``: run that much time (default one unit) and show it
``play``       run continuously; ``pause`` stops
``speed``      ``{"value": 10}``: time units per second; 0 means as fast as it goes
``view``       ``{"unhappy": true}``: mark the unhappy agents on the picture
``ack``        ``{"frame": n}``: frame n is drawn (the server sends the next only then)
``export``     ``{"format": "png" | "csv" | "netcdf" | "gif" | "mp4"}``: send a file
=============  ===============================================================================

Server -> page: JSON text messages (``schema``, ``state``, ``theory``, ``error``, ``notice``)
and binary messages, each ``kind (1 byte) | header length (uint32, little-endian) | header
(JSON) | payload``: kind :data:`FRAME` (a picture and the series' new points) or :data:`FILE`
(an export, sent as a download; nothing is written where the page could name). A frame's
picture is the whole index image, packed at ``bits`` bits a pixel (:mod:`~schelling.explore.frames`;
no ``bits``: a byte a pixel), or with ``delta`` in its header only the pixels that changed since
the frame before (:func:`apply_delta`); :func:`frame_image` rebuilds the picture from either.
"""

from __future__ import annotations

import json
import math
import struct
from collections.abc import Callable
from typing import Any

from .._json import jsonable as _jsonable
from ..errors import SchellingError

FRAME = 1
FILE = 2
#: the largest text message accepted from the page
MAX_MESSAGE = 64 * 1024
EXPORT_FORMATS = ("png", "csv", "netcdf", "gif", "mp4")
#: the slowest and fastest speeds, in time units per second (0: as fast as it goes)
SPEED_MIN, SPEED_MAX = 1e-3, 1e4
STEP_MAX = 1e4


def _bool(value: Any, name: str) -> bool:
    if not isinstance(value, bool):
        raise SchellingError(f"{name} must be true or false; got {value!r}")
    return value


def _number(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise SchellingError(f"{name} must be a finite number; got {value!r}")
    return float(value)


def _speed(msg: dict[str, Any]) -> dict[str, Any]:
    v = _number(msg.get("value"), "speed")
    if v != 0 and not SPEED_MIN <= v <= SPEED_MAX:
        raise SchellingError(f"speed must be 0 (as fast as possible) or between {SPEED_MIN:g} "
                             f"and {SPEED_MAX:g} time units per second; got {v:g}")
    return {"value": v}


def _step(msg: dict[str, Any]) -> dict[str, Any]:
    t = _number(msg.get("t", 1.0), "the step")
    if not 0 < t <= STEP_MAX:
        raise SchellingError(f"a step must run between 0 and {STEP_MAX:g} time units; got {t:g}")
    return {"t": t}


def _setup(msg: dict[str, Any]) -> dict[str, Any]:
    model = msg.get("model")
    if not isinstance(model, str):
        raise SchellingError("setup needs the model: lattice, wellmixed or ring")
    params = msg.get("params", {})
    if not isinstance(params, dict):
        raise SchellingError("setup params must be an object of parameter values")
    return {"model": model, "params": params}


def _ack(msg: dict[str, Any]) -> dict[str, Any]:
    n = msg.get("frame")
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise SchellingError(f"ack needs the frame number; got {n!r}")
    return {"frame": n}


def _export(msg: dict[str, Any]) -> dict[str, Any]:
    fmt = msg.get("format")
    if fmt not in EXPORT_FORMATS:
        raise SchellingError(f"export format must be one of {', '.join(EXPORT_FORMATS)}; "
                             f"got {fmt!r}")
    return {"format": fmt}


def _view(msg: dict[str, Any]) -> dict[str, Any]:
    return {"unhappy": _bool(msg.get("unhappy"), "unhappy")}


def _empty(msg: dict[str, Any]) -> dict[str, Any]:
    return {}


#: message type -> (allowed fields, checker)
MESSAGES: dict[str, tuple[frozenset[str], Callable[[dict[str, Any]], dict[str, Any]]]] = {
    "setup": (frozenset({"model", "params"}), _setup),
    "step": (frozenset({"t"}), _step),
    "play": (frozenset(), _empty),
    "pause": (frozenset(), _empty),
    "speed": (frozenset({"value"}), _speed),
    "view": (frozenset({"unhappy"}), _view),
    "ack": (frozenset({"frame"}), _ack),
    "export": (frozenset({"format"}), _export),
}


def parse_message(text: Any) -> tuple[str, dict[str, Any]]:
    """``(type, fields)`` of a message from the page, every field checked; a
    :class:`SchellingError` saying what is wrong otherwise."""
    if not isinstance(text, str):
        raise SchellingError("messages to the explorer are JSON text, not binary")
    if len(text) > MAX_MESSAGE:
        raise SchellingError(f"message too long ({len(text)} characters; at most "
                             f"{MAX_MESSAGE})")
    try:
        msg = json.loads(text)
    except ValueError:
        raise SchellingError("malformed message: not JSON") from None
    if not isinstance(msg, dict):
        raise SchellingError("malformed message: expected a JSON object")
    kind = msg.pop("type", None)
    if kind not in MESSAGES:
        raise SchellingError(f"unknown message type {kind!r}; expected one of "
                             f"{', '.join(MESSAGES)}")
    allowed, check = MESSAGES[kind]
    extra = sorted(set(msg) - allowed)
    if extra:
        raise SchellingError(f"unexpected field(s) in a {kind} message: {', '.join(extra)}")
    return kind, check(msg)


def jsonable(value: Any) -> Any:
    """Plain JSON: NaN and infinities become null (:func:`schelling._json.jsonable`)."""
    return _jsonable(value, finite=True)


def dumps(obj: Any) -> str:
    """JSON text of ``obj``, as :func:`jsonable` makes it (tried as it is first: most messages
    hold only plain, finite values, and converting them costs a millisecond a frame)."""
    try:
        return json.dumps(obj, separators=(",", ":"), allow_nan=False)
    except (ValueError, TypeError):
        return json.dumps(jsonable(obj), separators=(",", ":"), allow_nan=False)


def pack(kind: int, header: dict[str, Any], payload: bytes = b"") -> bytes:
    """A binary message: kind, header length, JSON header, payload."""
    head = dumps(header).encode()
    return struct.pack("<BI", kind, len(head)) + head + payload


def unpack(data: bytes) -> tuple[int, dict[str, Any], bytes]:
    """The inverse of :func:`pack` (the page does the same in JavaScript)."""
    kind, n = struct.unpack_from("<BI", data)
    head = json.loads(data[5:5 + n].decode())
    return kind, head, data[5 + n:]


def apply_delta(image: bytes, payload: bytes, n: int) -> bytes:
    """The index image after a ``delta`` frame of ``n`` changed pixels: ``n`` uint32
    positions, then their ``n`` uint8 codes (the page does the same in JavaScript)."""
    import numpy as np

    out = np.frombuffer(image, np.uint8).copy()
    out[np.frombuffer(payload, "<u4", count=n)] = np.frombuffer(payload, np.uint8,
                                                                 offset=4 * n, count=n)
    return out.tobytes()


def frame_image(image: bytes, head: dict[str, Any], payload: bytes) -> bytes:
    """The index image (a byte a pixel) an image frame brings the page to, from the one it
    showed (``image``): a ``delta`` applied to it, a packed picture unpacked, or the bytes."""
    if "delta" in head:
        return apply_delta(image, payload, head["delta"])
    bits = head.get("bits", 8)
    if bits == 8:
        return bytes(payload)
    from .frames import unpack as unpack_image

    return unpack_image(payload, head["width"] * head["height"], bits).tobytes()
