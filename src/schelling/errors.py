"""The package's one exception type.

Every error a user can cause by giving bad input is a :class:`SchellingError`
(a :class:`ValueError`), with a message that says what to change. The command
line prints it on one line to stderr and exits with status 2.
"""

from __future__ import annotations


class SchellingError(ValueError):
    """Bad input or an impossible request, with a message a person can act on."""

