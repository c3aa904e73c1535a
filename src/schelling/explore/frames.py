"""The pictures of a run as they travel to the page: packed, or as the pixels that changed.

An index image (uint8 codes, :data:`schelling.explore.render.PALETTE`) goes *packed*: at
``bits`` = 1, 2, 4 or 8 bits a pixel, the fewest that hold its largest code, pixel ``k`` in
byte ``k * bits // 8`` at bit ``(k * bits) % 8`` (the low bits first). A lattice city (codes 0,
1, 2) is two bits a pixel: a quarter of a megabyte at L = 1000 where the bytes were a megabyte,
which the server, the socket and the browser each handle four times faster.

A frame that changed in few pixels since the last one sent goes as those pixels only
(``delta``: their number; uint32 positions, then their codes, one byte each) when that is
smaller than the packed picture. One compiled pass over the image counts the changes
(:func:`_changes`), another packs it (:func:`_pack`): a few tenths of a millisecond at L = 1000.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

#: bytes a changed pixel costs in a delta frame (its uint32 position and its code)
DELTA_BYTES = 5


@njit(cache=True)
def _changes(img: np.ndarray, shown: np.ndarray) -> tuple[int, int]:  # pragma: no cover
    """(pixels of ``img`` that differ from ``shown``, the largest code in ``img``), both flat
    uint8; without a branch in the loop (a fifth of the pixels may change, at random)."""
    n = 0
    top = 0
    for i in range(img.size):
        v = img[i]
        top = max(top, v)
        n += v != shown[i]
    return n, top


@njit(cache=True)
def _pack(img: np.ndarray, bits: int, out: np.ndarray) -> None:  # pragma: no cover - compiled
    """``img`` (flat uint8, every code below 2**bits) packed into ``out``, the low bits first
    (a loop for each width, written out: four times faster than one loop over the widths)."""
    n = img.size
    per = 8 // bits
    full = n // per
    if bits == 1:
        for j in range(full):
            k = 8 * j
            out[j] = (img[k] | (img[k + 1] << 1) | (img[k + 2] << 2) | (img[k + 3] << 3)
                      | (img[k + 4] << 4) | (img[k + 5] << 5) | (img[k + 6] << 6)
                      | (img[k + 7] << 7))
    elif bits == 2:
        for j in range(full):
            k = 4 * j
            out[j] = img[k] | (img[k + 1] << 2) | (img[k + 2] << 4) | (img[k + 3] << 6)
    else:
        for j in range(full):
            k = 2 * j
            out[j] = img[k] | (img[k + 1] << 4)
    if full < out.size:  # the last byte, not full
        v = 0
        for k in range(n - full * per):
            v |= img[full * per + k] << (k * bits)
        out[full] = v


def bits_for(top: int) -> int:
    """The fewest bits a pixel (1, 2, 4 or 8) that hold codes up to ``top``."""
    for bits in (1, 2, 4):
        if top < 1 << bits:
            return bits
    return 8


def packed_size(n: int, bits: int) -> int:
    """Bytes of ``n`` pixels packed at ``bits`` a pixel."""
    return -(-n * bits // 8)


def pack(img: np.ndarray, bits: int | None = None) -> tuple[int, bytes]:
    """(bits, bytes) of an index image packed (``bits``: the fewest that hold its codes)."""
    flat = np.ascontiguousarray(img, dtype=np.uint8).ravel()
    if bits is None:
        bits = bits_for(int(flat.max()) if flat.size else 0)
    if bits == 8:
        return 8, flat.tobytes()
    out = np.empty(packed_size(flat.size, bits), dtype=np.uint8)
    _pack(flat, bits, out)
    return bits, out.tobytes()


def unpack(data: bytes, n: int, bits: int) -> np.ndarray:
    """The ``n`` codes of a packed picture (the inverse of :func:`pack`; the page does the
    same in JavaScript)."""
    raw = np.frombuffer(data, np.uint8)
    if bits == 8:
        return raw[:n].copy()
    per = 8 // bits
    shifts = np.arange(per, dtype=np.uint8) * bits
    codes = (raw[:, None] >> shifts[None, :]) & ((1 << bits) - 1)
    return codes.ravel()[:n].astype(np.uint8)


class FrameEncoder:
    """What one page shows, and the payload that brings it to the next picture."""

    def __init__(self) -> None:
        self._shown: np.ndarray | None = None

    def reset(self) -> None:
        """The page shows nothing we know of: the next picture goes whole."""
        self._shown = None

    def encode(self, img: np.ndarray) -> tuple[dict[str, Any], bytes]:
        """(header fields, payload) for index image ``img``: ``{"bits": b}`` and the picture
        packed, or ``{"delta": n}`` and the ``n`` pixels that changed, whichever is smaller."""
        flat = np.ascontiguousarray(img, dtype=np.uint8).ravel()
        shown = self._shown
        if shown is None or shown.size != flat.size:
            self._shown = flat.copy()
            bits, data = pack(flat)
            return {"bits": bits}, data
        n, top = _changes(flat, shown)
        bits = bits_for(int(top))
        if n * DELTA_BYTES < packed_size(flat.size, bits):
            pos = np.flatnonzero(flat != shown)
            shown[pos] = flat[pos]
            return {"delta": int(n)}, pos.astype("<u4").tobytes() + flat[pos].tobytes()
        shown[:] = flat
        return {"bits": bits}, pack(flat, bits)[1]
