"""The states a tab keeps for its video, and the memory budget all the tabs' films share.

A film keeps at most ``capacity`` states; when full it drops every other one, so what it keeps
stays spread over the whole run (its stride, the number of offered states per kept one,
doubles). The :class:`FilmBudget` holds the films of every open tab to a total number of bytes:
past it, films are thinned the same way, oldest first (first those holding more than an equal
share of the budget, then any), and no tab is closed for it. A film is never thinned below one
state.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

#: one film keeps about this many bytes of states, and at most this many states
FILM_BYTES = 32 * 2**20
FILM_FRAMES = 300


class Film:
    """States captured along one run, for its video."""

    def __init__(self, frame_bytes: int, budget: FilmBudget | None = None) -> None:
        self.frame_bytes = max(1, int(frame_bytes))
        self.capacity = max(16, min(FILM_FRAMES, FILM_BYTES // self.frame_bytes))
        self.frames: list[Any] = []
        self._stride = 1
        self._seen = 0
        self.budget = budget
        if budget is not None:
            budget.add(self)

    @property
    def nbytes(self) -> int:
        return len(self.frames) * self.frame_bytes

    def offer(self, state: Callable[[], Any]) -> None:
        """Keep ``state()`` if it falls on the stride (the call is skipped otherwise)."""
        if self._seen % self._stride == 0:
            self.frames.append(state())
            if self.budget is not None:
                self.budget.grew(self.frame_bytes)
            if len(self.frames) > self.capacity:
                self.thin()
            if self.budget is not None:
                self.budget.enforce()
        self._seen += 1

    def thin(self) -> bool:
        """Drop every other state (keeping the first); False if one state is left."""
        if len(self.frames) < 2:
            return False
        before = self.nbytes
        self.frames = self.frames[::2]
        self._stride *= 2
        if self.budget is not None:
            self.budget.grew(self.nbytes - before)
        return True

    def release(self) -> None:
        """The run is over (a new one, or the tab closed): give its bytes back."""
        if self.budget is not None:
            self.budget.remove(self)
            self.budget = None
        self.frames = []


class FilmBudget:
    """The bytes of all open films together, held to ``limit``."""

    def __init__(self, limit: int) -> None:
        if limit < 0:
            raise ValueError("a memory budget is a number of bytes, at least 0")
        self.limit = int(limit)
        self.total = 0
        self.thinned = 0  # films thinned to keep to the budget (for the curious and the tests)
        self._films: dict[int, Film] = {}  # by id, in the order they were made: oldest first

    def __len__(self) -> int:
        return len(self._films)

    def add(self, film: Film) -> None:
        self._films[id(film)] = film
        self.total += film.nbytes

    def remove(self, film: Film) -> None:
        if self._films.pop(id(film), None) is not None:
            self.total -= film.nbytes

    def grew(self, nbytes: int) -> None:
        self.total += nbytes

    def enforce(self) -> None:
        """Thin films, oldest first, until the total is within the limit (or every film is
        down to one state)."""
        while self.total > self.limit:
            share = self.limit / max(1, len(self._films))
            order = list(self._films.values())
            film = next((f for f in order if f.nbytes > share and len(f.frames) > 1), None) \
                or next((f for f in order if len(f.frames) > 1), None)
            if film is None:
                return
            film.thin()
            self.thinned += 1
