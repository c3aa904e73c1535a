"""Progress bars for anything that takes more than a few seconds (tqdm, on stderr)."""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import TypeVar

from tqdm.auto import tqdm

T = TypeVar("T")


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
    disable = None if enabled is None else not enabled
    return iter(tqdm(iterable, total=total, desc=desc, disable=disable, leave=False))


def bar(*, total: int | float | None, desc: str | None = None, enabled: bool | None = None,
        unit: str = "it"):
    """A manual progress bar (``with bar(total=...) as b: b.update(n)``)."""
    disable = None if enabled is None else not enabled
    return tqdm(total=total, desc=desc, disable=disable, leave=False, unit=unit)
