"""Progress bars for anything that takes more than a few seconds (tqdm, on stderr).

tqdm is imported only for a bar that is shown: a bar hidden (``enabled=False``, or stderr not
a terminal) is a silent stand-in, so that a short command does not pay for the import.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator
from typing import Any, TypeVar

T = TypeVar("T")


def _shown(enabled: bool | None) -> bool:
    """``enabled``, or (None) whether stderr is a terminal: tqdm's own rule for disable=None."""
    if enabled is not None:
        return bool(enabled)
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):  # no stderr, or a closed one
        return False


class _Hidden:
    """What a hidden bar does: count, and nothing else."""

    def __init__(self, total: float | None = None) -> None:
        self.total = total
        self.n: float = 0

    def update(self, n: float = 1) -> None:
        self.n += n

    def close(self) -> None:
        pass

    def _ignore(self, *args: Any, **kwargs: Any) -> None:
        pass

    set_postfix = set_postfix_str = set_description = refresh = _ignore

    def __enter__(self) -> _Hidden:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def progress(
    iterable: Iterable[T],
    *,
    total: int | None = None,
    desc: str | None = None,
    enabled: bool | None = None,
) -> Iterator[T]:
    """Wrap ``iterable`` in a progress bar.

    ``enabled=None`` shows the bar only when stderr is a terminal; ``True``
    always shows it, ``False`` never.
    """
    if not _shown(enabled):
        return iter(iterable)
    from tqdm.auto import tqdm

    return iter(tqdm(iterable, total=total, desc=desc, leave=False))


def bar(*, total: int | float | None, desc: str | None = None, enabled: bool | None = None,
        unit: str = "it") -> Any:
    """A manual progress bar (``with bar(total=...) as b: b.update(n)``)."""
    if not _shown(enabled):
        return _Hidden(total)
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, leave=False, unit=unit)
