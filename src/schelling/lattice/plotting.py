"""Pictures of a lattice city (two colours and white) and animations of a run (GIF or MP4)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import SchellingError

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from .stochastic import LatticeEnsemble

#: vacant, A, B: white and the paper's Fig. 4 colours (A darker red, B lighter blue).
COLOURS = ("#ffffff", "#c0392b", "#5dade2")


def _cmap() -> Any:
    from matplotlib.colors import ListedColormap

    return ListedColormap(COLOURS)


def plot_snapshot(grid: np.ndarray, ax: Axes | None = None, *, title: str | None = None) -> Axes:
    """Draw one city (an L x L array of 0 vacant, 1 A, 2 B): vacancies white. Returns the Axes."""
    import matplotlib.pyplot as plt

    grid = np.asarray(grid)
    if grid.ndim != 2 or grid.shape[0] != grid.shape[1]:
        raise SchellingError(f"a city is a square L x L array; got shape {grid.shape}")
    if ax is None:
        _, ax = plt.subplots(figsize=(4, 4))
    ax.imshow(grid, cmap=_cmap(), vmin=0, vmax=2, interpolation="nearest")
    ax.set_xticks([])
    ax.set_yticks([])
    if title is not None:
        ax.set_title(title)
    return ax


def animate(ensemble: LatticeEnsemble, out: str | os.PathLike[str], *, replicate: int | None = None,
            fps: int = 10, dpi: int = 100) -> Path:
    """Write an animation of the snapshots of one replicate to ``out`` (``.gif`` or ``.mp4``).

    GIF needs only Pillow (a matplotlib dependency); MP4 needs ffmpeg on the PATH.
    """
    import matplotlib.pyplot as plt
    from matplotlib import animation

    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise SchellingError(f"animate to a file ending in .gif or .mp4; got {str(out)!r}")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise SchellingError("writing .mp4 needs ffmpeg on the PATH; write a .gif instead")
    data = ensemble.data
    if "snapshot" not in data or data.sizes.get("snapshot_time", 0) < 1:
        raise SchellingError("this run took no snapshots; simulate with snapshots=[...]")
    rep = int(data["replicate"].values[0]) if replicate is None else int(replicate)
    if rep not in data["replicate"].values:
        raise SchellingError(f"no replicate {rep} in this run")
    frames = data["snapshot"].sel(replicate=rep).values
    times = data["snapshot_time"].values
    fig, ax = plt.subplots(figsize=(4, 4.3))
    image = ax.imshow(frames[0], cmap=_cmap(), vmin=0, vmax=2, interpolation="nearest")
    ax.set_xticks([])
    ax.set_yticks([])
    title = ax.set_title(f"t = {times[0]:g}")
    lattice = ensemble.lattice
    rho = ensemble.provenance["parameters"]["rho"]
    fig.suptitle(f"{lattice.rule} rule, L = {lattice.L}, rho = {rho:g}", fontsize=9)

    def update(k: int) -> Any:
        image.set_data(frames[k])
        title.set_text(f"t = {times[k]:g}")
        return image, title

    anim = animation.FuncAnimation(fig, update, frames=len(frames), blit=False)
    writer = animation.PillowWriter(fps=fps) if suffix == ".gif" else animation.FFMpegWriter(
        fps=fps)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.stem + ".part" + suffix)
    try:
        anim.save(tmp, writer=writer, dpi=dpi)
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
        plt.close(fig)
    return out
