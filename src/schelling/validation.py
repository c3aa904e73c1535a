"""Validation shared by every model: parameters checked once, with actionable messages."""

from __future__ import annotations

from typing import Any

from .errors import SchellingError


def check_rho(rho: Any) -> float:
    """Validate a vacancy density: a number strictly between 0 and 1."""
    try:
        value = float(rho)
    except (TypeError, ValueError):
        raise SchellingError(f"rho must be a number between 0 and 1; got {rho!r}") from None
    if not 0.0 < value < 1.0:
        raise SchellingError(
            f"rho (the vacancy density) must lie strictly between 0 and 1; got rho={rho}"
        )
    return value
