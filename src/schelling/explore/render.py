"""Pictures of a state: index images the page colours, and RGB images for PNG and video.

A lattice city or Model A's patches become an *index image* (uint8, one code per pixel:
:data:`PALETTE`); the page colours it with the same palette, so what is exported is what is
shown. Model B's ring is drawn as stacked bars (alpha, beta, gamma per patch).
"""

from __future__ import annotations

import math

import numpy as np

from .. import colours as _colours
from .schema import COLOUR_A, COLOUR_B, THEORY, UNHAPPY_A, UNHAPPY_B, VACANT

#: codes of the index images: vacant, A, B, unhappy A, unhappy B, the gap between patches
PALETTE = (VACANT, COLOUR_A, COLOUR_B, UNHAPPY_A, UNHAPPY_B, _colours.GAP)
GAP = 5
RING_VACANT = _colours.RING_VACANT


def _rgb(colour: str) -> tuple[int, int, int]:
    c = colour.lstrip("#")
    return int(c[0:2], 16), int(c[2:4], 16), int(c[4:6], 16)


_LUT = np.array([_rgb(c) for c in PALETTE], dtype=np.uint8)


def marked_city(grid: np.ndarray, unhappy: np.ndarray | None = None) -> np.ndarray:
    """A lattice city as an index image; with ``unhappy`` (bool, same shape) those agents
    get the codes 3 (A) and 4 (B)."""
    img = np.asarray(grid, dtype=np.uint8).copy()
    if unhappy is not None:
        img[unhappy] += 2
    return img


def patch_cell(K: int) -> tuple[int, int]:
    """The (width, height) in residences of one patch drawn as a small block: a square
    for K = 9 (3 x 3), as near one as K allows."""
    w = math.ceil(math.sqrt(K))
    return w, math.ceil(K / w)


def patch_layout(N: int, K: int) -> tuple[int, int]:
    """(columns, rows) of the grid of N patches, chosen to make the picture near square."""
    w, h = patch_cell(K)
    cols = max(1, math.ceil(math.sqrt(N * (h + 1) / (w + 1))))
    return cols, math.ceil(N / cols)


def patches_image(a: np.ndarray, b: np.ndarray, K: int) -> np.ndarray:
    """Model A's N patches as an index image: each patch a block of its K residences (its A
    agents first, then its B agents, then its vacancies), one gap pixel between blocks.

    Only counts matter in Model A (the residences of a patch are interchangeable), so
    ordering them within the block shows the composition at a glance.
    """
    a = np.asarray(a, dtype=np.int64)
    b = np.asarray(b, dtype=np.int64)
    N = a.size
    w, h = patch_cell(K)
    cols, rows = patch_layout(N, K)
    slot = np.arange(w * h)
    cells = np.where(slot[None, :] < a[:, None], 1,
                     np.where(slot[None, :] < (a + b)[:, None], 2, 0)).astype(np.uint8)
    cells[:, K:] = GAP  # slots beyond K in a block that is not full
    pad = np.full((rows * cols, w * h), GAP, dtype=np.uint8)
    pad[:N] = cells
    blocks = pad.reshape(rows, cols, h, w)
    img = np.full((rows, cols, h + 1, w + 1), GAP, dtype=np.uint8)
    img[:, :, :h, :w] = blocks
    img = img.transpose(0, 2, 1, 3).reshape(rows * (h + 1), cols * (w + 1))
    return img[:-1, :-1]


def scale_for(shape: tuple[int, ...], target: int = 600, limit: int = 2048) -> int:
    """An integer zoom that brings the longer side near ``target`` pixels (never below 1,
    never above ``limit`` pixels)."""
    side = max(shape[0], shape[1])
    return max(1, min(math.ceil(target / side), limit // side))


def index_to_rgb(img: np.ndarray, scale: int = 1) -> np.ndarray:
    """Colour an index image with :data:`PALETTE`, each pixel a ``scale`` x ``scale`` block."""
    rgb = _LUT[np.asarray(img, dtype=np.uint8)]
    if scale > 1:
        rgb = np.repeat(np.repeat(rgb, scale, axis=0), scale, axis=1)
    return rgb


def ring_image(alpha: np.ndarray, beta: np.ndarray, mf_alpha: np.ndarray | None = None,
               height: int = 300, width: int = 600) -> np.ndarray:
    """Model B's ring as stacked bars, one per patch: alpha (A, bottom), beta (B), gamma
    (vacant, top), with a black tick where the mean field of eq. (5) puts the A/B boundary."""
    N = len(alpha)
    bar = max(4, width // N)
    gap = 1 if bar < 12 else 2
    img = np.full((height, N * bar, 3), 255, dtype=np.uint8)
    cols = {k: np.array(_rgb(c), dtype=np.uint8) for k, c in
            (("a", COLOUR_A), ("b", COLOUR_B), ("v", RING_VACANT), ("mf", THEORY))}
    for i in range(N):
        ya = round(height * float(alpha[i]))
        yb = round(height * float(alpha[i] + beta[i]))
        x0, x1 = i * bar + gap, (i + 1) * bar - gap
        col = img[:, x0:x1]
        col[:] = cols["v"]
        col[height - ya:] = cols["a"]
        col[height - yb:height - ya] = cols["b"]
        if mf_alpha is not None:
            y = min(height - 1, max(0, height - round(height * float(mf_alpha[i]))))
            col[max(0, y - 1):y + 1] = cols["mf"]
    return img
