"""The look of the reproduced figures (close to the paper's: black theory, grey comparison)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .. import colours as _colours

if TYPE_CHECKING:
    from matplotlib.axes import Axes

THEORY = "black"
SIMULATION = "black"
LATTICE = "0.6"
RUNS = "0.6"
A_COLOUR = _colours.A  # dark red, as in the paper's Fig. 4 (schelling.colours)
B_COLOUR = _colours.B  # light blue
SINGLE = (4.2, 3.2)  # inches: one column of the paper


def new_axes(ax: Axes | None, figsize: tuple[float, float] = SINGLE) -> Axes:
    """``ax``, or the Axes of a new figure of size ``figsize``."""
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=figsize, layout="constrained")
    return ax


def finish(ax: Axes) -> Axes:
    ax.tick_params(direction="in", which="both", top=True, right=True)
    return ax
