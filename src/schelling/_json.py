"""Numpy values to JSON-safe Python values: the one converter every layer uses.

:func:`jsonable` turns numpy scalars into Python numbers, arrays and tuples into lists and
mapping keys into strings, recursively; with ``finite=True`` it also turns NaN and the
infinities into ``None`` (JSON has no NaN; JavaScript's ``JSON.parse`` rejects it), as the
command line's ``--json`` output and the explorer's messages need. Provenance attributes keep
the non-finite floats (``json.dumps`` writes them as ``NaN``, which ``json.loads`` reads back).
"""

from __future__ import annotations

import math
from typing import Any


def jsonable(value: Any, *, finite: bool = False) -> Any:
    """``value`` with every numpy scalar, array and tuple replaced by plain Python values.

    >>> import numpy as np
    >>> jsonable({"x": np.float64(0.5), 1: (np.int64(2), np.array([np.nan]))})
    {'x': 0.5, '1': [2, [nan]]}
    >>> jsonable([np.nan, np.inf, 1.5], finite=True)
    [None, None, 1.5]
    """
    if isinstance(value, dict):
        return {str(k): jsonable(v, finite=finite) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v, finite=finite) for v in value]
    if type(value).__module__ == "numpy" and hasattr(value, "tolist"):  # arrays and scalars
        # (numpy is not imported here: building the command line must not load it)
        return jsonable(value.tolist(), finite=finite)
    if finite and isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def numpy_scalar(obj: Any) -> Any:
    """A ``default=`` for :func:`json.dumps`: a numpy scalar as its Python number; anything
    else the encoder does not know raises :class:`TypeError`."""
    if type(obj).__module__ == "numpy" and getattr(obj, "ndim", None) == 0:
        return obj.item()
    raise TypeError(f"a {type(obj).__name__} is not a JSON value: {obj!r}")
