"""The frames' encoding: packed pictures and deltas give back the picture exactly."""

from __future__ import annotations

import numpy as np
import pytest

from schelling.explore.frames import DELTA_BYTES, FrameEncoder, bits_for, pack, packed_size, unpack
from schelling.explore.protocol import frame_image


def msb_first_pack(img: np.ndarray, bits: int) -> bytes:
    """A plausible mistake: the first pixel of a byte in its high bits."""
    per = 8 // bits
    padded = np.zeros(packed_size(img.size, bits) * per, np.uint8)
    padded[:img.size] = img
    groups = padded.reshape(-1, per).astype(np.int64)
    shifts = (per - 1 - np.arange(per)) * bits
    return (groups << shifts).sum(axis=1).astype(np.uint8).tobytes()


@pytest.mark.parametrize("n", [1, 3, 7, 8, 9, 30 * 30, 1001])
@pytest.mark.parametrize("top", [1, 2, 3, 4, 5, 200])
def test_pack_then_unpack_is_the_picture(n, top):
    img = np.random.default_rng(n * 1000 + top).integers(0, top + 1, n).astype(np.uint8)
    img[-1] = top  # the largest code is there, in the last (perhaps partial) byte
    bits, data = pack(img)
    assert bits == bits_for(top) and len(data) == packed_size(n, bits)
    np.testing.assert_array_equal(unpack(data, n, bits), img)


def test_the_fewest_bits_and_the_low_bits_first():
    assert [bits_for(t) for t in (0, 1, 2, 3, 4, 15, 16, 255)] == [1, 1, 2, 2, 4, 4, 8, 8]
    img = np.array([1, 2, 0, 3, 2], np.uint8)
    bits, data = pack(img)
    assert bits == 2 and data == bytes([1 | 2 << 2 | 0 << 4 | 3 << 6, 2])
    assert msb_first_pack(img, 2) != data  # the wrong order is told apart


def test_the_wrong_bit_order_does_not_round_trip():
    img = np.random.default_rng(3).integers(0, 3, 64).astype(np.uint8)
    assert not np.array_equal(unpack(msb_first_pack(img, 2), img.size, 2), img)


def test_the_encoder_sends_what_is_smaller_and_the_page_rebuilds_every_picture():
    rng = np.random.default_rng(5)
    L = 100
    city = rng.integers(0, 3, (L, L)).astype(np.uint8)
    enc, shown, heads = FrameEncoder(), b"", []
    for changed in (None, 10, 0, 3000, 1500, 50):  # pixels changed since the frame before
        if changed is not None:
            where = rng.choice(city.size, changed, replace=False)
            city.ravel()[where] = (city.ravel()[where] + 1) % 3
        head, payload = enc.encode(city)
        head.update(width=L, height=L)
        heads.append(head)
        shown = frame_image(shown, head, payload)
        np.testing.assert_array_equal(np.frombuffer(shown, np.uint8).reshape(L, L), city)
        smaller = min(packed_size(city.size, 2), DELTA_BYTES * (changed or 0))
        assert len(payload) == (packed_size(city.size, 2) if changed is None else smaller)
    assert [h.get("delta") for h in heads] == [None, 10, 0, None, None, 50]
    assert all(h.get("bits") == 2 for h in heads if "delta" not in h)


def test_an_encoder_reset_sends_the_picture_whole():
    enc = FrameEncoder()
    city = np.ones((10, 10), np.uint8)
    enc.encode(city)
    assert "delta" in enc.encode(city)[0]
    enc.reset()
    assert enc.encode(city)[0] == {"bits": 1}


def test_marked_unhappy_agents_take_four_bits():
    city = np.array([[0, 1, 2, 3, 4]], np.uint8)  # codes 3 and 4: the unhappy A and B
    head, payload = FrameEncoder().encode(city)
    assert head == {"bits": 4} and len(payload) == 3
    np.testing.assert_array_equal(unpack(payload, 5, 4), city.ravel())
