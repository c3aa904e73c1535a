"""Services that a lower layer offers and a higher one provides, without an upward import.

A model's ``explore()`` opens the notebook explorer, which is presentation
(:mod:`schelling.explore.widget`). The models may not import it, so they call :func:`explore`
here; the provider sets :data:`explore_hook` when it is imported, and it is imported by name
the first time it is needed (as an entry point would be).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

#: ``explore(obj, **params)``: set by :mod:`schelling.explore.widget` on import
explore_hook: Callable[..., Any] | None = None
#: the module that provides it
EXPLORE_PROVIDER = "schelling.explore.widget"


def explore(obj: Any, **params: Any) -> Any:
    """The live explorer on ``obj`` in a notebook cell (see :func:`schelling.explore`)."""
    if explore_hook is None:
        importlib.import_module(EXPLORE_PROVIDER)
    assert explore_hook is not None, f"{EXPLORE_PROVIDER} did not register the explorer"
    return explore_hook(obj, **params)
