"""The explorer's room limits: a cap on open tabs, one memory budget for all films, idle tabs
closed; and the fair scheduler's rules, without a server."""

from __future__ import annotations

import asyncio
import time

import numpy as np
import pytest
from starlette.testclient import TestClient

from schelling.explore import create_app
from schelling.explore.fair import MIN_SLICE, NEWCOMER_WAIT, TICK, Scheduler
from schelling.explore.film import Film, FilmBudget
from schelling.explore.limits import Limits
from schelling.explore.runs import make_run
from schelling.explore.session import theory_of

from .conftest import Tab


def test_past_the_cap_a_new_tab_is_told_and_the_others_go_on():
    app = create_app(limits=Limits(max_sessions=2))
    with TestClient(app) as client, client.websocket_connect("/ws") as w1, \
            client.websocket_connect("/ws") as w2:
        a, b = Tab(w1), Tab(w2)
        a.opened()
        b.opened()
        with client.websocket_connect("/ws") as w3:
            full = w3.receive_json()
            assert full["type"] == "full"
            assert "full: 2 tabs are open, the most it serves" in full["message"]
            closing = w3.receive()
            assert closing["type"] == "websocket.close" and closing["code"] == 1013
        assert len(app.state.sessions) == 2
        for tab in (a, b):  # unaffected
            tab.send(type="step")
            assert tab.text("state")["t"] == 1.0
        w2.close()
        deadline = time.time() + 5
        while len(app.state.sessions) > 1 and time.time() < deadline:
            time.sleep(0.02)
        with client.websocket_connect("/ws") as w4:  # a place is free again
            assert Tab(w4).text("schema")["type"] == "schema"


def feed(budget: FilmBudget, films: list[Film], rounds: int) -> list[int]:
    """Offer every film a state per round; the budget's total after every offer."""
    totals = []
    for _ in range(rounds):
        for f in films:
            f.offer(lambda f=f: np.zeros(f.frame_bytes, np.uint8))
            totals.append(budget.total)
            assert budget.total == sum(g.nbytes for g in films)  # the books are right
    return totals


def test_the_budget_holds_and_thins_the_oldest_film_first():
    budget = FilmBudget(limit=40 * 100)  # forty states of 100 bytes among all films
    films = [Film(100, budget) for _ in range(3)]
    totals = feed(budget, films, 14)  # 42 states offered: the budget is passed at the last
    assert max(totals) <= budget.limit
    assert budget.thinned == 1
    assert [len(f.frames) for f in films] == [7, 14, 14]  # the oldest gave way
    totals = feed(budget, films, 200)
    assert max(totals) <= budget.limit and budget.thinned > 3
    assert all(len(f.frames) >= 5 for f in films)  # thinned, never emptied
    # a thinned film is still spread over its whole run: evenly, from the first state
    counts = [f._seen for f in films]
    assert all(f._seen - (len(f.frames) - 1) * f._stride <= f._stride for f in films), counts
    films[0].release()
    assert budget.total == sum(f.nbytes for f in films[1:]) and len(budget) == 2


def test_a_budget_that_thinned_the_newest_would_be_caught():
    """The wrong variant: the same budget, but the newest film thinned first."""

    class NewestFirst(FilmBudget):
        def enforce(self) -> None:
            while self.total > self.limit:
                film = next(f for f in reversed(list(self._films.values())) if len(f.frames) > 1)
                film.thin()
                self.thinned += 1

    budget = NewestFirst(limit=40 * 100)
    films = [Film(100, budget) for _ in range(3)]
    feed(budget, films, 14)
    assert [len(f.frames) for f in films] != [7, 14, 14]


def test_a_budget_smaller_than_one_state_a_film_keeps_one_each():
    budget = FilmBudget(limit=50)
    films = [Film(100, budget) for _ in range(2)]
    feed(budget, films, 5)
    assert [len(f.frames) for f in films] == [1, 1] and budget.total == 200


def test_the_films_of_all_tabs_share_the_budget():
    limits = Limits(memory=25 * 30 * 30)  # 25 states of a 30 x 30 city among all tabs
    app = create_app(limits=limits)
    with TestClient(app) as client, client.websocket_connect("/ws") as w1, \
            client.websocket_connect("/ws") as w2:
        tabs = [Tab(w1), Tab(w2)]
        for tab in tabs:
            tab.opened()
            tab.setup("lattice", L=30, rho=0.2, seed=1)
        for _ in range(20):
            for tab in tabs:
                tab.send(type="step")
                stats = tab.text("state")["stats"]
                tab.frame()
                assert app.state.budget.total <= limits.memory
        assert stats["film_frames"] >= 1 and stats["film_bytes"] == 900 * stats["film_frames"]
        assert app.state.budget.thinned > 0 and len(app.state.sessions) == 2
        assert sum(len(s.film.frames) for s in app.state.sessions) * 900 \
            == app.state.budget.total
        tabs[0].send(type="export", format="gif")  # the thinned film still makes a video
        assert tabs[0].text("notice")["message"].startswith("encoding")
        assert tabs[0].file()[1][:6] == b"GIF89a"


def test_an_idle_tab_is_closed_and_a_talking_one_is_not():
    app = create_app(limits=Limits(idle=0.4))
    with TestClient(app) as client:
        with client.websocket_connect("/ws") as ws:
            tab = Tab(ws)
            tab.opened()
            start = time.perf_counter()
            while time.perf_counter() - start < 1.2:  # a message every 0.1 s: kept
                tab.send(type="view", unhappy=False)
                tab.frame()  # and its acknowledgement, another message
                time.sleep(0.1)
            tab.send(type="step")
            last = time.perf_counter()  # the last message: the server hears it after this
            assert tab.text("state")["t"] == 1.0
            tab.frame(ack=False)
            closing = ws.receive()  # silent from now on
            assert closing["type"] == "websocket.close" and closing["code"] == 1000
            assert closing["reason"] == "closed after 0.4 s without a message"
            assert 0.4 <= time.perf_counter() - last < 5
        deadline = time.time() + 5
        while app.state.sessions and time.time() < deadline:
            time.sleep(0.02)
        assert not app.state.sessions


def test_the_scheduler_cuts_ticks_as_tabs_play():
    s = Scheduler(round_seconds=0.04)
    assert s.slice() == TICK
    for k in range(1, 61):
        s.play(k, True)
        assert s.slice() == pytest.approx(max(MIN_SLICE, min(TICK, 0.04 / k)))
    assert s.slice() == MIN_SLICE
    s.play(1, False)
    assert len(s.playing) == 59


def test_a_newcomer_is_served_before_the_playing_tabs_go_on():
    async def scenario() -> list[str]:
        s, order = Scheduler(), []

        async def player(name: str) -> None:
            await s.newcomers_first()
            order.append(name)

        s.arrive("new")
        players = [asyncio.create_task(player(f"p{i}")) for i in range(3)]
        await asyncio.sleep(0.05)
        order.append("new served")
        s.served("new")
        await asyncio.gather(*players)
        # a newcomer that never takes its frame holds nobody up for long
        s.arrive("stuck")
        t0 = time.perf_counter()
        await s.newcomers_first()
        order.append(f"waited {time.perf_counter() - t0 <= NEWCOMER_WAIT + 0.2}")
        assert s.newcomers == 0
        return order

    assert asyncio.run(scenario()) == ["new served", "p0", "p1", "p2", "waited True"]


@pytest.mark.parametrize("model, size, params", [
    ("lattice", "L", {"rule": "twin", "T": 3, "rho": 0.3, "seed": 4}),
    ("wellmixed", "N", {"K": 9, "T": 3, "rho": 0.2, "seed": 4}),
])
def test_the_theory_kept_for_the_next_tab_is_the_one_it_would_compute(model, size, params):
    """Thirty tabs with the same parameters share one mean field: kept by everything but the
    seed and the size, on which it does not depend (a different rho is a different curve)."""
    small = make_run(model, {**params, size: 40})
    kept = asyncio.run(theory_of(small))
    other = make_run(model, {**params, size: 60, "seed": 9})
    assert asyncio.run(theory_of(other)) is kept  # the same object: not computed again
    assert other.theory() == kept  # and what it would have computed
    changed = make_run(model, {**params, "rho": 0.35, size: 40})
    fresh = changed.theory()
    assert fresh[0] != kept[0]
    assert asyncio.run(theory_of(changed)) == fresh
