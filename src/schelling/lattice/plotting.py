"""Pictures of a lattice city (two colours and white) and animations of a run (GIF or MP4)."""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import colours as _colours
from ..errors import SchellingError

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from .stochastic import LatticeEnsemble

#: vacant, A, B: white and the paper's Fig. 4 colours (A darker red, B lighter blue), as
#: defined in schelling.colours.
COLOURS = (_colours.VACANT, _colours.A, _colours.B)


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


#: the file types :func:`write_video` writes
VIDEO_SUFFIXES = (".gif", ".mp4")


def _even_block(frame: np.ndarray, block: int = 16) -> np.ndarray:
    """Pad an RGB frame with white to a multiple of ``block`` pixels each way (H.264 with
    yuv420p needs even sides; 16 keeps every player happy)."""
    h, w = frame.shape[:2]
    H, W = -(-h // block) * block, -(-w // block) * block
    if (H, W) == (h, w):
        return frame
    out = np.full((H, W, 3), 255, dtype=np.uint8)
    out[:h, :w] = frame
    return out


def write_video(frames: Iterable[np.ndarray], out: str | os.PathLike[str], *, fps: int = 10
                ) -> Path:
    """Write RGB frames (H x W x 3 uint8, all the same size) to ``out``, ``.gif`` or ``.mp4``.

    GIF through Pillow; MP4 (H.264) through the ffmpeg that the ``imageio-ffmpeg`` package
    ships, so no ffmpeg needs to be installed on the system. The file appears only when it is
    complete (written beside it under a temporary name first).
    """
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise SchellingError(f"write a video to a file ending in .gif or .mp4; got {str(out)!r}")
    if isinstance(fps, bool) or not isinstance(fps, int) or not 1 <= fps <= 120:
        raise SchellingError(f"fps must be an integer between 1 and 120; got {fps!r}")
    frames = [np.ascontiguousarray(f, dtype=np.uint8) for f in frames]
    if not frames:
        raise SchellingError("a video needs at least one frame")
    shape = frames[0].shape
    if len(shape) != 3 or shape[2] != 3 or any(f.shape != shape for f in frames):
        raise SchellingError("video frames must all be H x W x 3 RGB arrays of one size")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.stem + ".part" + suffix)
    try:
        if suffix == ".gif":
            from PIL import Image

            images = [Image.fromarray(f) for f in frames]
            images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                           duration=round(1000 / fps), loop=0, optimize=False)
        else:
            import imageio_ffmpeg

            padded = [_even_block(f) for f in frames]
            h, w = padded[0].shape[:2]
            writer = imageio_ffmpeg.write_frames(
                str(tmp), (w, h), fps=fps, codec="libx264", pix_fmt_in="rgb24",
                pix_fmt_out="yuv420p", macro_block_size=1, quality=None,
                output_params=["-crf", "18", "-preset", "veryfast"], ffmpeg_log_level="error")
            writer.send(None)  # start ffmpeg
            try:
                for f in padded:
                    writer.send(f)
            finally:
                writer.close()
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
    return out


def animate(ensemble: LatticeEnsemble, out: str | os.PathLike[str], *, replicate: int | None = None,
            fps: int = 10, dpi: int = 100) -> Path:
    """Write an animation of the snapshots of one replicate to ``out`` (``.gif`` or ``.mp4``).

    Each frame is the city with its time; see :func:`write_video` (MP4 needs no system ffmpeg).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise SchellingError(f"animate to a file ending in .gif or .mp4; got {str(out)!r}")
    data = ensemble.data
    if "snapshot" not in data or data.sizes.get("snapshot_time", 0) < 1:
        raise SchellingError("this run took no snapshots; simulate with snapshots=[...]")
    rep = int(data["replicate"].values[0]) if replicate is None else int(replicate)
    if rep not in data["replicate"].values:
        raise SchellingError(f"no replicate {rep} in this run")
    frames = data["snapshot"].sel(replicate=rep).values
    times = data["snapshot_time"].values
    fig = Figure(figsize=(4, 4.3), dpi=dpi)
    FigureCanvasAgg(fig)  # off-screen, whatever the pyplot backend
    ax = fig.subplots()
    image = ax.imshow(frames[0], cmap=_cmap(), vmin=0, vmax=2, interpolation="nearest")
    ax.set_xticks([])
    ax.set_yticks([])
    title = ax.set_title(f"t = {times[0]:g}")
    lattice = ensemble.lattice
    rho = ensemble.provenance["parameters"]["rho"]
    fig.suptitle(f"{lattice.rule} rule, L = {lattice.L}, rho = {rho:g}", fontsize=9)

    def render(k: int) -> np.ndarray:
        image.set_data(frames[k])
        title.set_text(f"t = {times[k]:g}")
        fig.canvas.draw()
        return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()

    return write_video((render(k) for k in range(len(frames))), out, fps=fps)
