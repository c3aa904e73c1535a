"""How much one explorer serves: open tabs, the memory of their films, an idle tab's life.

The defaults suit a class of thirty on one laptop: at most 64 open tabs (a tab past that is
told so, and the others go on), 1 GB for all the films together (past it films are thinned,
never closed), and a tab is closed after 30 minutes without a message from its page. L and N
keep the caps the controls declare.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ..errors import SchellingError

MAX_SESSIONS = 64
MEMORY = 2**30
IDLE_SECONDS = 30 * 60.0

_UNITS = {"": 1, "b": 1, "k": 2**10, "kb": 2**10, "kib": 2**10, "m": 2**20, "mb": 2**20,
          "mib": 2**20, "g": 2**30, "gb": 2**30, "gib": 2**30, "t": 2**40, "tb": 2**40,
          "tib": 2**40}


def parse_size(text: str | int) -> int:
    """Bytes from ``512MB``, ``1GB``, ``1.5g`` or a plain number of bytes (a megabyte is
    2**20 bytes here, as the budget is memory)."""
    if isinstance(text, int) and not isinstance(text, bool):
        value, unit = float(text), ""
    else:
        m = re.fullmatch(r"\s*(\d+(?:\.\d*)?|\.\d+)\s*([a-zA-Z]*)\s*", str(text))
        if not m or m.group(2).lower() not in _UNITS:
            raise SchellingError(f"--memory must be a size such as 512MB or 1GB; got {text!r}")
        value, unit = float(m.group(1)), m.group(2).lower()
    size = int(value * _UNITS[unit])
    if size < 2**20:
        raise SchellingError(f"--memory must be at least 1MB; got {text!r}")
    return size


@dataclass(frozen=True)
class Limits:
    """What one server allows: ``max_sessions`` open tabs, ``memory`` bytes of films in all,
    and ``idle`` seconds without a message before a tab is closed."""

    max_sessions: int = MAX_SESSIONS
    memory: int = MEMORY
    idle: float = IDLE_SECONDS

    def __post_init__(self) -> None:
        if isinstance(self.max_sessions, bool) or not isinstance(self.max_sessions, int) \
                or self.max_sessions < 1:
            raise SchellingError(f"--max-sessions must be a whole number, at least 1; "
                                 f"got {self.max_sessions!r}")
        if not self.idle > 0:
            raise SchellingError(f"the idle time must be positive; got {self.idle!r}")
