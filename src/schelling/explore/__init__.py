"""The interactive explorer: watch, steer and export every model live in the browser.

``schelling explore`` (or :func:`serve`) starts a local web server; each browser tab gets its
own session (:class:`~schelling.explore.session.Session`) that steps one of the library's
engines (:mod:`schelling.explore.runs`) and streams pictures and series to the page over a
websocket (:mod:`schelling.explore.protocol`). The models know nothing of it. Served to a room,
it asks for a token (:mod:`~schelling.explore.access`) and keeps to its
:class:`~schelling.explore.limits.Limits`.

In a notebook, ``sg.explore(model)`` (this package, called) or ``model.explore()`` shows the same
page in the output cell (:mod:`schelling.explore.widget`, the ``notebook`` extra).
"""

from __future__ import annotations

import sys
import types
from typing import Any

from .limits import Limits
from .runs import make_run
from .schema import MODELS, SCHEMAS
from .server import create_app, serve


class _Explore(types.ModuleType):
    """``schelling.explore`` is this package and, called, the notebook explorer: the package
    and :func:`schelling.explore.widget.explore` share the name ``sg.explore``."""

    def __call__(self, obj: Any = None, **params: Any) -> Any:
        from .widget import explore

        return explore(obj, **params)


sys.modules[__name__].__class__ = _Explore

__all__ = ["MODELS", "SCHEMAS", "Limits", "create_app", "make_run", "serve"]
