"""One browser tab's session: its run, its series, its film, and the loop that plays it.

The loop advances the run in ticks (about 1/40 s of work at most, less when many tabs play: the
:class:`~schelling.explore.fair.Scheduler` shares the server's time among them, so the page's
messages are answered promptly) and sends a picture only when the page has drawn the previous
one: a slow page gets fewer frames, never a backlog, and the simulation does not wait for it.
Series points are recorded when it costs little (an observation takes at most about a tenth of
the time) and travel with the next frame. A closed tab cancels the loop.
"""

from __future__ import annotations

import asyncio
import json
import math
import time
from collections import OrderedDict
from collections.abc import Awaitable, Callable
from typing import Any

import numpy as np

from ..errors import SchellingError
from . import protocol
from .export import export
from .fair import Scheduler, in_process
from .film import FILM_BYTES, FILM_FRAMES, Film, FilmBudget
from .frames import FrameEncoder
from .runs import Run, make_run
from .schema import MODELS, SCHEMAS, schema_json

#: the pace of the ticks when a speed is set
TICK_PERIOD = 1 / 30
#: the pause between ticks at full speed, seconds: enough for the page's messages to be read
YIELD = 2e-4
#: observations cost at most this share of the time
OBSERVE_SHARE = 0.1
#: the models whose set-up computes the whole run in one engine call: built in a process
OFF_LOOP = frozenset({"ring", "patches"})
__all__ = ["FILM_BYTES", "FILM_FRAMES", "Film", "Session"]


def _quiet(task: asyncio.Task[None]) -> None:
    """A frame that could not be sent (the tab closed meanwhile) is no error."""
    if not task.cancelled():
        task.exception()


#: theory curves already computed, by model and parameters (the last :data:`THEORIES`)
_theories: OrderedDict[str, tuple[dict[str, Any], list[str]]] = OrderedDict()
THEORIES = 64
#: the parameters the theory beside a model does not depend on (Model B's is computed from
#: its run's own initial state, so it is not kept)
_THEORY_FREE = {"lattice": ("seed", "L"), "wellmixed": ("seed", "N")}


def _theory(run: Run) -> tuple[dict[str, Any], list[str]]:
    try:
        return run.theory()
    except SchellingError as err:
        return {}, [f"no theory curve: {err}"]


async def theory_of(run: Run) -> tuple[dict[str, Any], list[str]]:
    """The theory curves and notes beside ``run``: computed in a thread, once for a model and
    parameters (a mean field costs a tenth of a second, and thirty tabs ask for the same)."""
    free = _THEORY_FREE.get(run.model)
    if free is None:
        return await asyncio.to_thread(_theory, run)
    key = run.model + json.dumps({k: v for k, v in run.params.items() if k not in free},
                                 sort_keys=True, default=str)
    if key not in _theories:
        _theories[key] = await asyncio.to_thread(_theory, run)
        while len(_theories) > THEORIES:
            _theories.popitem(last=False)
    _theories.move_to_end(key)
    return _theories[key]


class Session:
    """The state of one tab. ``send_text`` and ``send_bytes`` deliver to the page.

    ``scheduler`` shares the loop with the server's other tabs (a session alone has its own)
    and ``budget`` holds the films of all of them (without one, a film is bounded only by its
    own capacity).
    """

    def __init__(self, send_text: Callable[[str], Awaitable[None]],
                 send_bytes: Callable[[bytes], Awaitable[None]],
                 default_model: str = "lattice", *, scheduler: Scheduler | None = None,
                 budget: FilmBudget | None = None) -> None:
        if default_model not in MODELS:
            raise SchellingError(f"model must be one of {', '.join(MODELS)}; "
                                 f"got {default_model!r}")
        self._send_text = send_text
        self._send_bytes = send_bytes
        self._lock = asyncio.Lock()
        self.scheduler = scheduler or Scheduler()
        self.budget = budget
        self._playing = False
        self.default_model = default_model
        self.run: Run | None = None
        self.series: dict[str, list[float]] = {}
        self._pending: dict[str, list[float]] = {}
        self.film = Film(1)
        self.speed = float(SCHEMAS[default_model].default_speed)
        self.unhappy = False
        self.frame_no = 0
        self._encoder = FrameEncoder()  # what the page shows: the next frame's payload
        self.run_id = 0
        self.acked = True
        self._dirty = False
        self._wake = asyncio.Event()
        self._task: asyncio.Task[None] | None = None
        self._exporting = False
        self._target: int | None = None  # the steps a long step runs to
        self._export_task: asyncio.Task[None] | None = None
        self._sending: asyncio.Task[None] | None = None
        # pacing and statistics
        self._rate = 0.0  # steps per second of compute, measured
        self._owed = 0.0  # steps owed at the set speed
        self._last_tick = time.perf_counter()
        self._last_observe = -math.inf
        self._observe_cost = 0.0
        self._window: list[tuple[float, int]] = []  # (wall time, steps done) samples
        self.steps_run = 0  # steps this session has run, all runs together
        self.compute_seconds = 0.0

    @property
    def playing(self) -> bool:
        return self._playing

    @playing.setter
    def playing(self, on: bool) -> None:
        self._playing = on
        self.scheduler.play(self, on)

    # ---- lifecycle ----------------------------------------------------------------------
    async def start(self, params: dict[str, Any] | None = None) -> None:
        """Greet the page with the schema, set the default model up (with ``params``, the
        page's controls otherwise at their defaults), start the loop."""
        from .. import __version__

        self.scheduler.arrive(self)  # served first: the playing tabs wait for its first frame
        await self._text({"type": "schema", "models": schema_json(),
                          "default": self.default_model, "version": __version__,
                          "limits": {"speed_min": protocol.SPEED_MIN,
                                     "speed_max": protocol.SPEED_MAX,
                                     "step_max": protocol.STEP_MAX}})
        await self._setup(self.default_model, params or {})
        self._task = asyncio.create_task(self._loop())

    def redraw(self) -> None:
        """Send the next picture whole, as soon as the loop looks (a page opened again)."""
        self._encoder.reset()
        self.acked = self._dirty = True
        self._wake.set()

    async def close(self) -> None:
        """The tab is gone: stop the loop and let the run go."""
        for task in (self._task, self._export_task, self._sending):
            if task is not None:
                task.cancel()
                try:
                    await task
                except (asyncio.CancelledError, Exception):  # e.g. a send on a closed socket
                    pass
        self._task = self._export_task = self._sending = None
        self.scheduler.leave(self)
        self.run = None
        self.film.release()
        self.film = Film(1)

    # ---- messages -----------------------------------------------------------------------
    async def receive(self, text: Any) -> None:
        """Handle one message from the page; a bad one is answered with an error."""
        try:
            kind, msg = protocol.parse_message(text)
            await getattr(self, f"_on_{kind}")(**msg)
        except SchellingError as err:
            await self._text({"type": "error", "message": str(err)})

    async def _on_setup(self, model: str, params: dict[str, Any]) -> None:
        await self._setup(model, params)

    async def _on_step(self, t: float) -> None:
        run = self._require()
        if run.finished:
            raise SchellingError(run.status())
        n = max(1, round(t * run.steps_per_unit))
        if self._target is None and n <= self._cap():
            self._advance(n)
            self._observe(force=True)
            await self._state()
            return
        # a long step is run by the loop in ticks, so that it does not hold up the other tabs;
        # the page hears of it (state, then frame) once it is done, as of a short one
        self._target = (self._target if self._target is not None else run.steps) + n
        self._wake.set()

    async def _on_play(self) -> None:
        run = self._require()
        if run.finished:
            raise SchellingError(run.status())
        self.playing = True
        self._owed = 0.0
        self._last_tick = time.perf_counter()
        await self._state()

    async def _on_pause(self) -> None:
        self.playing = False
        self._target = None  # a long step stops where it is
        if self.run is not None:
            self._observe(force=True)
        await self._state()

    async def _on_speed(self, value: float) -> None:
        self.speed = value
        self._owed = 0.0
        await self._state()

    async def _on_view(self, unhappy: bool) -> None:
        self.unhappy = unhappy
        self._dirty = True
        self._wake.set()

    async def _on_ack(self, frame: int) -> None:
        if frame == self.frame_no:
            self.acked = True
            self._wake.set()

    async def _on_export(self, format: str) -> None:
        run = self._require()
        if self._exporting:
            raise SchellingError("an export is being prepared already; wait for it")
        self._observe(force=True)
        series = {k: list(v) for k, v in self.series.items()}
        if hasattr(run, "film_states"):  # a run computed whole at set-up (Model B)
            states = run.film_states()
            film = states[::max(1, math.ceil(len(states) / FILM_FRAMES))]
        else:
            film = list(self.film.frames)
        if format in ("gif", "mp4"):
            # encoding takes a while: in a thread, while the tab keeps running
            self._exporting = True
            await self._text({"type": "notice",
                              "message": f"encoding {len(film)} frames as {format.upper()}"})
            self._export_task = asyncio.create_task(self._encode(run, series, film, format))
        else:
            await self._send_file(export(run, series, film, format), format)

    async def _encode(self, run: Run, series: dict[str, list[float]], film: list[Any],
                      format: str) -> None:
        try:
            file = await asyncio.to_thread(export, run, series, film, format)
            await self._send_file(file, format)
        except SchellingError as err:
            await self._text({"type": "error", "message": str(err)})
        finally:
            self._exporting = False

    async def _send_file(self, file: Any, format: str) -> None:
        await self._bytes(protocol.pack(protocol.FILE, {"filename": file.filename,
                                                        "mime": file.mime, "format": format},
                                        file.data))

    # ---- the run ------------------------------------------------------------------------
    def _require(self) -> Run:
        if self.run is None:
            raise SchellingError("no run yet: press set up")
        return self.run

    async def _setup(self, model: str, params: dict[str, Any]) -> None:
        # built in a thread (Model B computes its whole run, a mean field takes a while): the
        # other tabs, and this one's current run, go on meanwhile
        # (Model B's in a process: its engine holds the GIL for the whole run)
        build = in_process if model in OFF_LOOP else asyncio.to_thread
        run = await build(make_run, model, params)  # a SchellingError leaves the current run
        curves, notes = await theory_of(run)  # as it was
        if self.run is None or model != self.run.model:
            self.speed = float(SCHEMAS[model].default_speed)
        self.run = run
        self.run_id += 1
        self.playing = False
        self._target = None
        self.series = {k: [] for k in run.series_keys}
        self._pending = {k: [] for k in run.series_keys}
        _, payload = run.frame()
        self.film.release()
        self.film = Film(payload.nbytes, self.budget)
        self._encoder.reset()  # the next frame goes whole
        self._observe(force=True)
        self._dirty = True
        await self._text({"type": "theory", "curves": curves, "notes": notes})
        await self._state()

    def _advance(self, n: int) -> None:
        t0 = time.perf_counter()
        self.run.advance(n)  # type: ignore[union-attr]
        dt = time.perf_counter() - t0
        self.compute_seconds += dt
        self.steps_run += n
        if dt > 0:
            rate = n / dt
            self._rate = rate if self._rate == 0 else 0.7 * self._rate + 0.3 * rate
        self._dirty = True

    def _observe(self, force: bool = False) -> None:
        """Record the series now, if forced or if it is cheap enough."""
        run = self.run
        now = time.perf_counter()
        # this tab's share of the time: the wall time over the tabs that play
        share = (now - self._last_observe) / max(1, len(self.scheduler.playing))
        if not force and (now - self._last_observe < TICK_PERIOD
                          or share < self._observe_cost / OBSERVE_SHARE):
            return
        rows = run.observe()  # type: ignore[union-attr]
        last = self.series["t"][-1] if self.series["t"] else None
        added = False
        for row in rows:
            if last is not None and row["t"] <= last:
                continue  # nothing ran since the last look
            for k in run.series_keys:  # type: ignore[union-attr]
                v = float(row.get(k, math.nan))
                self.series[k].append(v)
                self._pending[k].append(v)
            last = row["t"]
            added = True
        if added:
            self.film.offer(run.film_state)  # type: ignore[union-attr]
        self._observe_cost = time.perf_counter() - now
        self._last_observe = time.perf_counter()
        self._dirty = True

    def _cap(self) -> int:
        """The steps one tick may run now: this tab's slice of the time."""
        return max(1, int(self._rate * self.scheduler.slice())) if self._rate else 1000

    def _steps_this_tick(self, now: float) -> int:
        run = self.run
        cap = self._cap()
        if self.speed == 0:
            return cap
        self._owed += self.speed * (now - self._last_tick) * run.steps_per_unit  # type: ignore
        n = int(self._owed)
        if n > cap:  # cannot keep up: run flat out, owe nothing
            self._owed = 0.0
            return cap
        self._owed -= n
        return n

    async def _tick(self) -> None:
        await self.scheduler.newcomers_first(self)
        async with self.scheduler.turn():  # one tab's tick at a time; the loop between
            now = await self._tick_work()
        if self.speed == 0:
            # a timer, not sleep(0): the page's messages (its acks) are read before the next
            # tick; with sleep(0) this task would run again ahead of them
            await asyncio.sleep(YIELD)
        else:
            await asyncio.sleep(max(0.0, now + TICK_PERIOD - time.perf_counter()))

    async def _tick_work(self) -> float:
        """A tick's work: a frame if the page drew the last one (it travels while we run),
        the steps, an observation if it is time, a frame; the time it began."""
        run = self.run
        await self._frame()
        now = time.perf_counter()
        n = self._steps_this_tick(now)
        self._last_tick = now
        if n > 0:
            self._advance(n)
        stop = run.finished or run.at_rest  # type: ignore[union-attr]
        self._observe(force=stop)
        self._window.append((time.perf_counter(), self.steps_run))
        while len(self._window) > 2 and self._window[-1][0] - self._window[0][0] > 1.0:
            self._window.pop(0)
        if stop:  # the end of the run, or nothing can move any more: pause
            self.playing = False
            await self._state()
        await self._frame()
        return now

    async def _step_tick(self) -> None:
        """A tick of a long step: on to its target, then the state (and a frame)."""
        run = self.run
        await self.scheduler.newcomers_first(self)
        async with self.scheduler.turn():
            n = min(self._cap(), self._target - run.steps)  # type: ignore[operator, union-attr]
            if n > 0:
                self._advance(n)
            if run.steps >= self._target or run.finished or run.at_rest:  # type: ignore
                self._target = None
                self._observe(force=True)
                await self._state()
        await asyncio.sleep(YIELD)

    async def _loop(self) -> None:
        while True:
            if self._target is not None and self.run is not None:
                try:
                    await self._step_tick()
                except SchellingError as err:
                    self._target = None
                    await self._text({"type": "error", "message": str(err)})
                    await self._state()
                continue
            if self.playing and self.run is not None:
                try:
                    await self._tick()
                except SchellingError as err:
                    self.playing = False
                    await self._text({"type": "error", "message": str(err)})
                    await self._state()
                continue
            await self._frame()
            self._wake.clear()
            if not (self.playing or (self._dirty and self.acked)):
                await self._wake.wait()

    # ---- to the page --------------------------------------------------------------------
    def rate(self) -> float:
        """Steps per second over the last second of play (0 when not playing)."""
        if not self.playing or len(self._window) < 2:
            return 0.0
        (t0, s0), (t1, s1) = self._window[0], self._window[-1]
        return (s1 - s0) / (t1 - t0) if t1 > t0 else 0.0

    def stats(self) -> dict[str, Any]:
        run = self.run
        rate = self.rate()
        return {"steps_per_s": rate, "t_per_s": rate / run.steps_per_unit if run else 0.0,
                "playing": self.playing, "frame": self.frame_no, "steps_run": self.steps_run,
                "compute_seconds": self.compute_seconds, "clock": time.perf_counter(),
                "film_frames": len(self.film.frames), "film_bytes": self.film.nbytes}

    async def _frame(self) -> None:
        """Send the picture now, if the page is ready for one and something changed."""
        run = self.run
        if run is None or self._target is not None or not (self.acked and self._dirty):
            return
        head, picture = run.frame(self.unhappy)
        payload = self._payload(head, picture)
        self.frame_no += 1
        head.update(frame=self.frame_no, run=self.run_id, t=run.t, t_end=run.t_end,
                    steps=run.steps, series=self._pending, stats=self.stats(),
                    status=run.status(), command=run.command(), python=run.python())
        self._pending = {k: [] for k in run.series_keys}
        self.acked = False
        self._dirty = False
        # sent by a task of its own: the loop simulates on while the frame travels
        self._sending = asyncio.create_task(self._bytes(protocol.pack(protocol.FRAME, head,
                                                                      payload)))
        self._sending.add_done_callback(_quiet)
        if self.frame_no == 1:
            self._sending.add_done_callback(lambda _: self.scheduler.served(self))
        await asyncio.sleep(0)  # let it hand the frame to the socket before the next tick

    def _payload(self, head: dict[str, Any], picture: np.ndarray) -> bytes:
        """The payload of a frame: an index image packed, or the pixels that changed since
        the frame before (:class:`~schelling.explore.frames.FrameEncoder`)."""
        if head["kind"] != "image":
            return picture.tobytes()
        fields, payload = self._encoder.encode(picture)
        head.update(fields)
        return payload

    async def _state(self) -> None:
        run = self.run
        if run is None:
            return
        await self._text({
            "type": "state", "run": self.run_id, "model": run.model, "params": run.params,
            "seed": str(run.seed),
            "t": run.t, "playing": self.playing, "speed": self.speed,
            "command": run.command(), "python": run.python(),
            "info": [[k, v] for k, v in run.info()], "status": run.status(),
            "time_unit": run.time_unit, "finished": run.finished, "stats": self.stats(),
        })
        self._wake.set()

    async def _text(self, obj: dict[str, Any]) -> None:
        async with self._lock:
            await self._send_text(protocol.dumps(obj))

    async def _bytes(self, data: bytes) -> None:
        async with self._lock:
            await self._send_bytes(data)
