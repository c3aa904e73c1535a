"""What the rule modules share: the agent types, the defaults, the checks of a rule's
parameters, and the make-up of a city (phi, the agent numbers)."""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np

from ..errors import SchellingError
from ..rule_options import COMPARES, DEFAULT_PHI, DEFAULT_T  # noqa: F401 (declared once)

#: Table index of each agent type.
A, B = 0, 1
TYPE_NAMES = ("A", "B")
#: The threshold of the paper (K = 9, T = 3), used when no threshold is given, equal groups
#: (phi = 1/2), the compare modes and the flat option keys are declared once, with the other
#: flat options, in schelling.rule_options.
#: Slack for comparing a count with a share times a count (1/3 of 3 neighbours is 1): the same as
#: the lattice presets use, so that their tables come out identical.
_EPS = 1e-9

Compare = Literal["tolerance", "origin"]


# ----------------------------------------------------------------------------------------
# checks of the parameters
# ----------------------------------------------------------------------------------------
def _type_index(c: Any) -> int:
    if isinstance(c, str) and c.upper() in TYPE_NAMES:
        return TYPE_NAMES.index(c.upper())
    if not isinstance(c, bool) and isinstance(c, int | np.integer) and int(c) in (A, B):
        return int(c)
    raise SchellingError(f"an agent type is 'A' (0) or 'B' (1); got {c!r}")


def _is_int(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, int | np.integer)


def _count(name: str, value: Any) -> int:
    if not _is_int(value):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise SchellingError(f"{name} is a number of agents, a whole number; got "
                                 f"{name}={value!r}")
    if value < 0:
        raise SchellingError(f"{name} must be at least 0; got {name}={value}")
    return int(value)


def _fraction(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise SchellingError(f"{name} must be a number between 0 and 1; got {name}={value!r}")
    value = float(value)
    if not 0.0 <= value <= 1.0:
        raise SchellingError(f"{name} must lie between 0 and 1; got {name}={value}")
    return value


def _flag(name: str, value: Any) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise SchellingError(f"{name} must be True or False; got {name}={value!r}")
    return bool(value)


def _composition(name: str, value: Any) -> tuple[int, int]:
    try:
        parts = tuple(int(v) for v in value)
    except (TypeError, ValueError):
        raise SchellingError(f"{name} must be (like, unlike) or (like, unlike, vacant); "
                             f"got {value!r}") from None
    if len(parts) not in (2, 3) or min(parts) < 0:
        raise SchellingError(f"{name} must be (like, unlike) or (like, unlike, vacant) of "
                             f"non-negative counts; got {value!r}")
    return parts[0], parts[1]


def _check_limit(name: str, value: int, limit_name: str, limit: int) -> None:
    if value > limit:
        raise SchellingError(f"{name}={value} is outside 0..{limit_name}={limit}: the rule cannot "
                             f"be used with {limit_name}={limit}")


def _expit(x: float) -> float:
    """1 / (1 + exp(-x)) without overflow (x may be +-inf)."""
    if x >= 0:
        return 1.0 / (1.0 + math.exp(-x))
    e = math.exp(x)
    return e / (1.0 + e)


# ----------------------------------------------------------------------------------------
# the city's make-up (not the rule's: but every model needs it the same way)
# ----------------------------------------------------------------------------------------
def check_phi(phi: Any) -> float:
    """Validate ``phi``, the fraction of agents that are A: a number strictly between 0 and 1."""
    if isinstance(phi, bool) or not isinstance(phi, int | float | np.integer | np.floating):
        raise SchellingError(f"phi (the fraction of agents that are A) must be a number between "
                             f"0 and 1; got phi={phi!r}")
    value = float(phi)
    if not 0.0 < value < 1.0:
        raise SchellingError(f"phi (the fraction of agents that are A) must lie strictly between "
                             f"0 and 1; got phi={phi}")
    return value


def agent_numbers(rho: float, phi: float, N: int, K: int = 1) -> tuple[int, int]:
    """(n_A, n_B) of a random city of ``N K`` places with vacancy density ``rho``.

    ``phi = 1/2``: ``round((1 - rho)/2 N K)`` of each type (docs/conventions.md, "Initial city",
    computed in that order, so the numbers are the ones every model has always used); otherwise
    ``round(phi (1 - rho) N K)`` A agents and ``round((1 - phi)(1 - rho) N K)`` B agents (Python's
    round: halves to even).
    """
    if phi == DEFAULT_PHI:
        n = round((1.0 - rho) / 2.0 * N * K)
        return n, n
    return round(phi * (1.0 - rho) * N * K), round((1.0 - phi) * (1.0 - rho) * N * K)


