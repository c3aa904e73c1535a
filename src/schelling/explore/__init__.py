"""The interactive explorer: watch, steer and export every model live in the browser.

``schelling explore`` (or :func:`serve`) starts a local web server; each browser tab gets its
own session (:class:`~schelling.explore.session.Session`) that steps one of the library's
engines (:mod:`schelling.explore.runs`) and streams pictures and series to the page over a
websocket (:mod:`schelling.explore.protocol`). The models know nothing of it. Served to a room,
it asks for a token (:mod:`~schelling.explore.access`) and keeps to its
:class:`~schelling.explore.limits.Limits`.
"""

from __future__ import annotations

from .limits import Limits
from .runs import make_run
from .schema import MODELS, SCHEMAS
from .server import create_app, serve

__all__ = ["MODELS", "SCHEMAS", "Limits", "create_app", "make_run", "serve"]
