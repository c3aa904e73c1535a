"""The package's colours, defined once: the two types of agent, vacancies, the theory curves.

The lattice's pictures (:mod:`schelling.lattice.plotting`), the reproduced figures
(:mod:`schelling.figures`) and the explorer take them from here: the explorer's server sends
:func:`to_json` to the page with its schema, and the page colours its pictures and sets its
style sheet's custom properties (``--a``, ``--b``, ...) from it. Core: imports nothing.
"""

from __future__ import annotations

#: Type A agents: the darker red of the paper's Fig. 4.
A = "#c0392b"
#: Type B agents: the lighter blue.
B = "#5dade2"
#: A vacant site (white).
VACANT = "#ffffff"
#: Unhappy agents, shown darker.
UNHAPPY_A = "#5b0f0a"
UNHAPPY_B = "#154360"
#: The explorer's gap between patches of an index image.
GAP = "#d5d8dc"
#: The vacant part of a ring patch's bar.
RING_VACANT = "#eeeeee"
#: Theory curves in the explorer.
THEORY = "#222222"


def to_json() -> dict[str, str]:
    """The colours by role, as the explorer's page reads them."""
    return {"A": A, "B": B, "vacant": VACANT, "unhappy_A": UNHAPPY_A, "unhappy_B": UNHAPPY_B,
            "gap": GAP, "ring_vacant": RING_VACANT, "theory": THEORY}
