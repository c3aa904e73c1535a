"""Sharing the server's one event loop fairly among the tabs that play.

Every tab's session runs its engine on the loop in ticks, round robin: a tick takes its
*turn* (one tab's tick at a time, in the order they asked), and between two turns the loop
serves everything else (messages, new connections, frames on their way), so nothing waits for
more than one tick. A tab playing alone ticks for up to :data:`TICK`; when ``n`` tabs play,
each tick is cut to ``ROUND / n`` (never below :data:`MIN_SLICE`), so a round of every tab
stays near :data:`ROUND` however many play, and each keeps getting frames. While a new tab is
being set up (until its first frame is on its way) the playing tabs hold their ticks, up to
:data:`NEWCOMER_WAIT`, so a newcomer is served first.

The engines stay on the loop: the numba kernels are compiled without ``nogil``, so threads
would take turns on the GIL all the same. A set-up that computes a whole run in one engine call
(Model B) would hold the GIL, and so the loop, for seconds: :func:`in_process` runs it in a
worker process instead.
"""

from __future__ import annotations

import asyncio
import atexit
import multiprocessing
import time
from collections.abc import Callable
from typing import Any

#: the longest stretch of simulation of a tab playing alone, seconds
TICK = 1 / 40
#: the loop's time for one round of every playing tab, seconds
ROUND = 1 / 40
#: the shortest tick: below it the per-tick costs (frames, messages) would dominate
MIN_SLICE = 1e-3
#: the longest the playing tabs wait for a newcomer's first frame, seconds
NEWCOMER_WAIT = 0.5


class Scheduler:
    """The tabs that play, their turns, and the newcomers waiting for their first frame."""

    def __init__(self, round_seconds: float = ROUND) -> None:
        self.round = round_seconds
        self.playing: set[object] = set()
        self._newcomers: dict[object, float] = {}  # session -> when it arrived
        self._loop: asyncio.AbstractEventLoop | None = None
        self._turn = asyncio.Lock()
        self._clear = asyncio.Event()

    def _bound(self) -> None:
        """The lock and the event belong to one loop: new ones if the loop is new (a server
        started again in the same process, a test client)."""
        loop = asyncio.get_running_loop()
        if loop is not self._loop:
            self._loop, self._turn, self._clear = loop, asyncio.Lock(), asyncio.Event()
            if not self._newcomers:
                self._clear.set()

    def slice(self) -> float:
        """The compute time of one tick now."""
        return max(MIN_SLICE, min(TICK, self.round / max(1, len(self.playing))))

    def turn(self) -> asyncio.Lock:
        """Held for one tick: ``async with scheduler.turn(): ...``."""
        self._bound()
        return self._turn

    def play(self, session: object, on: bool) -> None:
        (self.playing.add if on else self.playing.discard)(session)

    def arrive(self, session: object) -> None:
        self._bound()
        self._newcomers[session] = time.perf_counter()
        self._clear.clear()

    def served(self, session: object) -> None:
        self._newcomers.pop(session, None)
        if not self._newcomers:
            self._clear.set()

    def leave(self, session: object) -> None:
        self.play(session, False)
        self.served(session)

    @property
    def newcomers(self) -> int:
        return len(self._newcomers)

    async def newcomers_first(self, session: object = None) -> None:
        """Return once no newcomer but ``session`` itself waits (or after
        :data:`NEWCOMER_WAIT`)."""
        self._bound()
        while self._newcomers:
            now = time.perf_counter()
            for s, since in list(self._newcomers.items()):
                if now - since > NEWCOMER_WAIT:  # too slow to take its frame: no more waiting
                    self.served(s)
            if not self._newcomers or set(self._newcomers) == {session}:
                return
            wait = NEWCOMER_WAIT - (now - min(self._newcomers.values()))
            try:
                await asyncio.wait_for(self._clear.wait(), max(wait, 1e-3))
            except TimeoutError:
                pass


_pool: Any = None  # one worker process, started with the first set-up that needs it


def _settle(fut: asyncio.Future[Any], value: Any, err: BaseException | None) -> None:
    if not fut.done():
        (fut.set_result(value) if err is None else fut.set_exception(err))


async def in_process(fn: Callable[..., Any], *args: Any) -> Any:
    """``fn(*args)`` in the worker process (its result and any error come back pickled), so
    that an engine holding the GIL for seconds does not hold up the loop."""
    global _pool
    if _pool is None:
        _pool = multiprocessing.get_context("spawn").Pool(1)
        atexit.register(stop_worker)  # before the interpreter tears the pool's modules down
    loop = asyncio.get_running_loop()
    fut: asyncio.Future[Any] = loop.create_future()

    def back(value: Any, err: BaseException | None) -> None:
        try:
            loop.call_soon_threadsafe(_settle, fut, value, err)
        except RuntimeError:  # the loop has closed meanwhile: nobody waits any more
            pass

    _pool.apply_async(fn, args, callback=lambda v: back(v, None),
                      error_callback=lambda e: back(None, e))
    return await fut


def stop_worker() -> None:
    """End the worker process at once (a server that stops does not wait for a set-up)."""
    global _pool
    if _pool is not None:
        _pool.terminate()
        _pool = None
