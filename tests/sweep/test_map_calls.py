"""The sweep runner's pools for plain calls (what the figures and the (K, T) phase diagram run
on): every backend returns the same results as running the calls here, one by one, and an error
in a call is raised."""

from __future__ import annotations

import numpy as np
import pytest
from schelling_test_kinds import fail, random_walk

from schelling.sweep.runners import current_scheduler, map_calls, use_scheduler

CALLS = [{"params": {"n_steps": 50, "drift": d, "sigma": 1.0, "sleep": 0.0}, "seed": s}
         for d in (0.0, 0.5) for s in (1, 2, 3)]


def _results(pairs) -> dict[int, float]:
    return {i: r["scalars"]["x_final"] for i, r in pairs}


def test_every_index_once_and_the_serial_numbers():
    serial = _results(map_calls(random_walk, CALLS, workers=1))
    assert sorted(serial) == list(range(len(CALLS)))
    assert len(set(serial.values())) == len(CALLS)  # different seeds, different walks
    assert _results(map_calls(random_walk, CALLS, workers=2)) == serial


def test_dask_gives_the_same_numbers():
    serial = _results(map_calls(random_walk, CALLS, workers=1))
    assert _results(map_calls(random_walk, CALLS, scheduler="local", workers=2)) == serial


def test_use_scheduler_sends_calls_to_dask():
    assert current_scheduler() is None
    with use_scheduler("local"):
        assert current_scheduler() == "local"
        got = _results(map_calls(random_walk, CALLS[:2]))
    assert current_scheduler() is None
    assert got == _results(map_calls(random_walk, CALLS[:2], workers=1))


def test_an_error_in_a_call_is_raised():
    calls = [{"params": {"x": x, "fail_at": 2.0, "crash": False}, "seed": 0} for x in (1.0, 2.0)]
    with pytest.raises(RuntimeError, match=r"fail at x=2\.0"):
        dict(map_calls(fail, calls, workers=2))
    assert np.isfinite(fail(calls[0]["params"], 0)["scalars"]["y"])
