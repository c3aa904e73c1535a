"""Model A: well-mixed patches (Rogers & McKane 2012, section II)."""

from .model import StateSpace, WellMixed

__all__ = ["StateSpace", "WellMixed"]
