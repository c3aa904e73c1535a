"""The explorer's map view of Model B on a 2D graph of patches (lattices and Chicago's map).

:class:`PatchesRun` computes the whole run at set-up with :meth:`Patches.simulate` (as the
ring's run does) and the session plays its records back. Each frame is the densities
``(alpha, beta)`` per patch (float32); a frame of the run's first record also carries the geometry
(patch centres and, for a map, its polygons, scaled into the unit square), which
``static/map.js`` keeps and draws, each patch coloured by its mix of A, B and vacancies.

To plug it in, :func:`register` adds the model's schema and run class to the explorer's tables.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import SchellingError
from ..patches import Patches
from ..patches import params as _patches_params
from .render import RING_VACANT, _rgb
from .runs import Run, fmt
from .schema import (
    COLOUR_A,
    COLOUR_B,
    SERIES,
    THEORY,
    Curve,
    ModelSchema,
    Param,
    Plot,
    _seed,
    control,
)

#: A run is computed whole at set-up: refuse those that would take many seconds.
PATCHES_MAX_HOPS = 5e6
#: Records of a run (its time grid), about.
PATCHES_RECORDS = 300
#: The 2D graphs offered, with their labels.
GRAPHS = (("square:16x16", "square torus 16 x 16 (bipartite)"),
          ("hexagonal:16x16", "honeycomb torus 16 x 16 (bipartite)"),
          ("triangular:18x18", "triangular torus 18 x 18 (frustrated)"),
          ("moore:16x16", "Moore torus 16 x 16 (8 neighbours)"),
          ("square-free:16x16", "square grid 16 x 16, free edges"),
          ("chicago", "Chicago's 77 community areas (queen contiguity)"))

_P = _patches_params.PARAMETERS

PATCHES_SCHEMA = ModelSchema(
    name="patches",
    title="Model B on a map (graph of patches)",
    params=(
        Param("graph", "graph", "choice", "square:16x16", choices=GRAPHS,
              help="the graphs the explorer draws as maps (any graph: schelling patches)"),
        control(_P["K"], default=10_000, minimum=100, maximum=1_000_000, log=True, help=""),
        control(_P["rho"], default=0.1, minimum=0.01, maximum=0.95, step=0.01, help=""),
        control(_P["tau"], label="tau = T/K_j", default=0.45, minimum=0.01, maximum=0.99,
                step=0.01, help=""),
        control(_P["kappa"], default=0.1, minimum=0.001, maximum=1.0, step=0.001, help=""),
        control(_P["init"], label="start", default="random",
                choices={"random": "random city (agents placed uniformly)",
                         "base": "the base state's occupancy, random types"}, help=""),
        control(_P["t_max"], default=10.0, minimum=0.1, maximum=100.0, step=0.1,
                help="the run is computed to t_max at set-up, then played"),
        _seed(),
    ),
    plots=(
        Plot("zeta", "<|zeta|>(t) = mean |alpha - beta|", "<|zeta|>",
             (Curve("zeta", "simulation", SERIES[0]),),
             (Curve("zeta_lin", "linear theory (P3)", THEORY, dash=True),
              Curve("zeta_mf", "mean field (P1)", "#7f8c8d")),
             logy=True, ymin=None, height=320),
    ),
    time_unit="sum K_i steps",
    speeds=(0.1, 0.3, 1, 3, 10, 0),
    default_speed=1,
    legend=((COLOUR_A, "A"), (COLOUR_B, "B"), (RING_VACANT, "vacant (colours mix by density)")),
)


def _unit_square(xy: np.ndarray, lo: np.ndarray, span: float) -> list[list[float]]:
    return np.round((xy - lo) / span, 4).tolist()


class PatchesRun(Run):
    """Model B on a 2D graph, computed whole at set-up and played back."""

    model = "patches"

    def __init__(self, params: dict[str, Any]) -> None:
        super().__init__(params)
        p = self.params
        self.patches = Patches(p["graph"], tau=p["tau"], kappa=p["kappa"])
        self.K = int(p["K"])
        t_max = float(p["t_max"])
        self.steps_per_unit = max(1, math.ceil(PATCHES_RECORDS / t_max))
        self.dt = 1.0 / self.steps_per_unit
        self._check_cost(p["rho"], t_max)
        self.ensemble = self.patches.simulate(self.K, p["rho"], t_max, seed=self.seed,
                                              init=p["init"], dt=self.dt, progress=False)
        ds = self.ensemble.data.isel(replicate=0)
        self._t = ds["t"].values
        self._Ki = self.ensemble.data["K_i"].values
        self._a, self._b = ds["a"].values, ds["b"].values
        self._zeta = ds["zeta_abs_mean"].values
        self._events = ds["events"].values
        self.engine = self.ensemble.data.attrs["engine"]
        self._cursor, self._observed = 0, -1
        self._geometry: dict[str, Any] | None = None
        alpha0, beta0 = self._a[0] / self._Ki, self._b[0] / self._Ki
        self._mf = self.patches.mean_field(alpha0, beta0, float(self._t[-1]), t_eval=self._t)
        self._lin = self.patches.linear_prediction(alpha0, beta0, self._t)
        self._fastest = self.patches.rates(p["rho"], n_modes=2).fastest_rate

    def _check_cost(self, rho: float, t_max: float) -> None:
        """Refuse a run that would hold the server for long: hops ~ 2 s rho Theta sum K_i."""
        s = (1.0 - rho) / 2.0
        theta = 1.0 / (1.0 + math.exp(-4.0 * (self.patches.tau - s) / self.patches.kappa))
        hops = 2.0 * s * rho * theta * self.K * float(self.patches.graph.capacity.sum()) * t_max
        if hops > PATCHES_MAX_HOPS:
            raise SchellingError(
                f"this run would make about {hops:.1e} hops (over {PATCHES_MAX_HOPS:.0e}, a few "
                "seconds): lower K or t_max, or run it with `schelling patches simulate`")

    @property
    def steps(self) -> int:
        return self._cursor

    @property
    def t(self) -> float:
        return float(self._t[self._cursor])

    @property
    def finished(self) -> bool:
        return self._cursor >= len(self._t) - 1

    @property
    def t_end(self) -> float:
        return float(self._t[-1])

    def status(self) -> str:
        return f"the run ends at t_max = {self._t[-1]:g} (set up again to rerun)" \
            if self.finished else ""

    def advance(self, n: int) -> None:
        self._cursor = min(self._cursor + int(n), len(self._t) - 1)

    series_keys = ("t", "zeta", "hops")

    def observe(self) -> list[dict[str, float]]:
        rows = [{"t": float(self._t[k]), "zeta": float(self._zeta[k]),
                 "hops": float(self._events[k])}
                for k in range(self._observed + 1, self._cursor + 1)]
        self._observed = self._cursor
        return rows

    def _densities(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        return self._a[k] / self._Ki, self._b[k] / self._Ki

    def geometry(self) -> dict[str, Any]:
        """Patch centres, edges and (a map) polygons, scaled into the unit square."""
        g = self.patches.graph
        pos = g.positions
        rings = [part for parts in g.polygons for part in parts] if g.polygons else [pos]
        allxy = np.concatenate(rings)
        lo = allxy.min(axis=0)
        span = float((allxy.max(axis=0) - lo).max()) or 1.0
        out: dict[str, Any] = {"n": g.n, "centres": _unit_square(pos, lo, span)}
        if g.polygons:
            step = max(1, sum(len(r) for r in rings) // 12000)  # about 12000 vertices
            out["polygons"] = [[_unit_square(part[::step], lo, span) for part in parts]
                               for parts in g.polygons]
        else:
            e = g.edges()
            length = np.linalg.norm(pos[e[:, 0]] - pos[e[:, 1]], axis=1)
            out["edges"] = e[length <= 1.5 * np.median(length)].tolist()  # no wrap-around
            out["cell"] = round(float(np.median(length)) / span, 4)
        return out

    def frame(self, unhappy: bool = False) -> tuple[dict[str, Any], np.ndarray]:
        alpha, beta = self._densities(self._cursor)
        head: dict[str, Any] = {"kind": "map", "n": self.patches.n}
        if self._cursor == 0:  # the run's first record carries the geometry
            if self._geometry is None:
                self._geometry = self.geometry()
            head["geometry"] = self._geometry
        return head, np.concatenate([alpha, beta]).astype("<f4")

    def film_state(self) -> int:
        return self._cursor

    def film_states(self) -> list[int]:
        return list(range(self._cursor + 1))

    def rgb(self, state: int) -> np.ndarray:
        """The map at one record as an RGB image (matplotlib, off screen)."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        alpha, beta = self._densities(state)
        colours = mix_colours(alpha, beta)
        fig = Figure(figsize=(5, 5), dpi=96)
        FigureCanvasAgg(fig)
        ax = fig.add_axes((0, 0, 1, 1))
        g = self.patches.graph
        if g.polygons:
            from matplotlib.collections import PolyCollection

            rings, cols = [], []
            for i, parts in enumerate(g.polygons):
                rings += list(parts)
                cols += [colours[i]] * len(parts)
            ax.add_collection(PolyCollection(rings, facecolors=cols, edgecolors="k",
                                             linewidths=0.3))
            ax.autoscale_view()
        else:
            ax.scatter(g.positions[:, 0], g.positions[:, 1], c=colours, marker="h",
                       s=max(10.0, 60000.0 / g.n))
        ax.set_aspect("equal")
        ax.set_axis_off()
        fig.canvas.draw()
        return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()

    def theory(self) -> tuple[dict[str, dict[str, list[float]]], list[str]]:
        t = [float(v) for v in self._t]
        notes = [f"dashed: the linear theory (P3) from this run's own start; the fastest mode "
                 f"about the base state grows at rate {self._fastest:.4g}",
                 "grey: the mean field (P1) from the same start"]
        return {"zeta_lin": {"t": t, "y": [float(v) for v in self._lin.zeta_abs_mean]},
                "zeta_mf": {"t": t, "y": [float(v) for v in self._mf.zeta_abs_mean]}}, notes

    def command(self) -> str | None:
        p = self.params
        return (f"schelling patches simulate --graph {p['graph']} --K {self.K} "
                f"--rho {fmt(p['rho'])} --tau {fmt(p['tau'])} --kappa {fmt(p['kappa'])} "
                f"--t-max {fmt(p['t_max'])} --dt {fmt(self.dt)} --init {p['init']} "
                f"--seed {self.seed}")

    def python(self) -> str:
        p = self.params
        return (f"model = sg.Patches({p['graph']!r}, tau={fmt(p['tau'])}, "
                f"kappa={fmt(p['kappa'])})\n"
                f"model.simulate(K={self.K}, rho={fmt(p['rho'])}, t_max={fmt(p['t_max'])}, "
                f"dt={fmt(self.dt)}, init={p['init']!r}, seed={self.seed})")

    def info(self) -> list[tuple[str, str]]:
        p = self.params
        g = self.patches.graph
        return [("graph", f"{g.spec}: {g.n} patches, {g.n_edges} edges, degree "
                          f"{int(g.degree.min())}-{int(g.degree.max())}"
                          f"{', bipartite' if g.bipartite else ''}"),
                ("rule", f"moves to a neighbour (1/deg), accepted with "
                         f"Theta_kappa(tau - other/K_j), tau = {p['tau']:g}, "
                         f"kappa = {p['kappa']:g}"),
                ("K", str(self.K)), ("rho", f"{p['rho']:g}"), ("start", p["init"]),
                ("t_max", f"{p['t_max']:g} (records every {self.dt:g})"),
                ("time unit", "sum K_i steps"), ("seed", str(self.seed))]

    def state_variables(self) -> dict[str, Any]:
        k = self._cursor + 1
        return {"a": (("t_record", "patch"), self._a[:k], {"long_name": "A agents per patch"}),
                "b": (("t_record", "patch"), self._b[:k], {"long_name": "B agents per patch"}),
                "t_record": (("t_record",), self._t[:k])}

    @property
    def provenance_parameters(self) -> dict[str, Any]:
        p = self.params
        return {**self.patches.parameters, "K": self.K, "rho": p["rho"], "t_max": p["t_max"],
                "dt": self.dt, "init": p["init"], "t_shown": self.t}


def mix_colours(alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """Each patch's colour: A's, B's and the vacancies' colours mixed by density (RGB, 0-1).
    The same mix as ``static/map.js``."""
    cols = np.array([_rgb(COLOUR_A), _rgb(COLOUR_B), _rgb(RING_VACANT)], dtype=float) / 255
    w = np.column_stack([alpha, beta, np.clip(1.0 - alpha - beta, 0.0, 1.0)])
    return np.clip(w @ cols, 0.0, 1.0)


def register(runs: dict[str, type[Run]], schemas: dict[str, ModelSchema]) -> None:
    """Add the map view to the explorer's tables (``RUNS`` and ``SCHEMAS``)."""
    runs[PATCHES_SCHEMA.name] = PatchesRun
    schemas[PATCHES_SCHEMA.name] = PATCHES_SCHEMA
