"""Fairness among the tabs, on one event loop and without a network: sessions that play flat
out, and a newcomer that is set up while they do. Counted in ticks and frames, not seconds."""

from __future__ import annotations

import asyncio
import time

import pytest

from schelling.explore import fair, session
from schelling.explore.film import FilmBudget
from schelling.explore.protocol import FRAME, dumps, unpack
from schelling.explore.session import Session


class Page:
    """A page that acknowledges every frame at once; it counts them."""

    def __init__(self) -> None:
        self.frames = 0
        self.session: Session | None = None

    async def text(self, data: str) -> None:
        pass

    async def binary(self, data: bytes) -> None:
        kind, head, _ = unpack(data)
        if kind == FRAME:
            self.frames += 1
            # acknowledged from the loop, as a page's message would arrive
            asyncio.get_running_loop().call_soon(
                lambda: asyncio.ensure_future(self.session.receive(
                    dumps({"type": "ack", "frame": head["frame"]}))))


async def players(n: int, scheduler: fair.Scheduler, L: int = 200):
    pages, sessions = [], []
    for _ in range(n):
        page = Page()
        s = Session(page.text, page.binary, "lattice", scheduler=scheduler,
                    budget=FilmBudget(2**30))
        page.session = s
        await s.start()
        await s.receive(dumps({"type": "setup", "model": "lattice",
                               "params": {"L": L, "rho": 0.2, "seed": 1}}))
        await s.receive(dumps({"type": "speed", "value": 0}))
        await s.receive(dumps({"type": "play"}))
        pages.append(page)
        sessions.append(s)
    return pages, sessions


async def until(condition, timeout: float = 60, step: float = 0.01) -> None:
    """Wait for ``condition()``; an AssertionError after ``timeout`` seconds, never a hang."""
    end = time.perf_counter() + timeout
    while not condition():
        assert time.perf_counter() < end, "waited in vain"
        await asyncio.sleep(step)


@pytest.fixture()
def slow_setups(monkeypatch):
    """Every set-up takes a fifth of a second more (in its thread), as a big one does."""
    make_run = session.make_run

    def slow(model, params):
        time.sleep(0.2)
        return make_run(model, params)

    monkeypatch.setattr(session, "make_run", slow)


async def newcomer_among_players(scheduler: fair.Scheduler, n: int = 4) -> tuple[int, list[int]]:
    """The most slices a player ran while a newcomer was set up (slowly), and every player's
    frames over the half second after."""
    pages, sessions = await players(n, scheduler)
    await until(lambda: min(p.frames for p in pages) >= 3)
    ticks = [s.steps_run for s in sessions]
    new = Page()
    s_new = Session(new.text, new.binary, "lattice", scheduler=scheduler)
    new.session = s_new
    await s_new.start()
    await until(lambda: new.frames > 0, step=0.001)
    slices = [(s.steps_run - t0) / max(1, s._cap()) for s, t0 in zip(sessions, ticks, strict=True)]
    before = [p.frames for p in pages]
    await asyncio.sleep(0.5)
    got = [p.frames - b for p, b in zip(pages, before, strict=True)]
    for s in (*sessions, s_new):
        await s.close()
    return max(slices), got


def test_a_newcomer_is_set_up_before_the_playing_tabs_run_on(slow_setups):
    most, got = asyncio.run(newcomer_among_players(fair.Scheduler()))
    # each player may finish the tick it was in: a slice or two, never more
    assert most <= 2.5, most
    assert min(got) >= 2, got  # and once it is served, every player has frames again


def test_without_the_newcomers_gate_the_players_would_run_on(slow_setups):
    """The wrong variant: a scheduler that does not hold the players for a newcomer."""

    class NoGate(fair.Scheduler):
        async def newcomers_first(self, session: object = None) -> None:
            return

    most, _ = asyncio.run(newcomer_among_players(NoGate()))
    assert most > 2.5, most


def test_many_tabs_share_the_loop_round_by_round():
    """Twelve tabs at full speed: their ticks are cut so that each gets frames, evenly."""
    async def scenario() -> tuple[list[int], float]:
        scheduler = fair.Scheduler()
        pages, sessions = await players(12, scheduler)
        await asyncio.sleep(0.3)
        before = [p.frames for p in pages]
        slice_now = scheduler.slice()
        await asyncio.sleep(1.0)
        got = [p.frames - b for p, b in zip(pages, before, strict=True)]
        for s in sessions:
            await s.close()
        return got, slice_now

    got, slice_now = asyncio.run(scenario())
    assert slice_now == max(fair.MIN_SLICE, fair.ROUND / 12) < fair.TICK
    assert min(got) >= 2, got  # nobody starves
    assert max(got) <= 3 * min(got) + 2, got  # and nobody runs away with the loop
