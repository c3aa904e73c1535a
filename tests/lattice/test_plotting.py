"""Snapshot pictures and animations."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.colors import to_rgb

from schelling.errors import SchellingError
from schelling.lattice import Lattice
from schelling.lattice.plotting import COLOURS, animate, plot_snapshot


def test_plot_snapshot_uses_two_colours_and_white():
    grid = np.array([[0, 1, 2], [2, 1, 0], [1, 1, 2]], dtype=np.int8)
    fig, ax = plt.subplots()
    assert plot_snapshot(grid, ax=ax, title="t = 0") is ax
    fig.canvas.draw()
    rgba = ax.get_images()[0].to_rgba(grid)[..., :3]
    for value, colour in enumerate(COLOURS):
        assert np.allclose(rgba[grid == value], to_rgb(colour))
    assert to_rgb(COLOURS[0]) == (1.0, 1.0, 1.0)
    plt.close(fig)
    with pytest.raises(SchellingError):
        plot_snapshot(np.zeros((2, 3)))


def test_animate_needs_snapshots_and_a_known_format(tmp_path):
    plain = Lattice(8).simulate(0.2, 2, seed=1)
    with pytest.raises(SchellingError, match="no snapshots"):
        animate(plain, tmp_path / "a.gif")
    snaps = Lattice(8).simulate(0.2, 2, seed=1, snapshots=[0, 1, 2])
    with pytest.raises(SchellingError, match=r"\.gif or \.mp4"):
        animate(snaps, tmp_path / "a.png")
    path = animate(snaps, tmp_path / "a.gif", fps=5)
    assert path.read_bytes()[:3] == b"GIF"
