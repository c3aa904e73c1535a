"""What the explorer runs: one adapter per model around an existing engine.

Each adapter builds the library's own run from the validated controls (the lattice and Model A
through their steppers, :mod:`schelling.lattice.stepper` and :mod:`schelling.wellmixed.stepper`;
Model B through :meth:`Ring.simulate` itself), and says what the page shows of it: the series
observed, the picture, the theory beside it, and the equivalent command. No rule is written
here: every move is made by the engines.
"""

from __future__ import annotations

import math
import secrets
from abc import ABC, abstractmethod
from decimal import ROUND_CEILING, ROUND_HALF_EVEN, Context, Decimal
from typing import Any

import numpy as np

from ..errors import SchellingError
from ..lattice import Lattice
from ..lattice.stepper import LatticeStepper
from ..ring import Ring
from ..ring.linear import linear_prediction
from ..wellmixed import WellMixed
from ..wellmixed.meanfield import integrate as integrate_model_a
from ..wellmixed.params import JAM_THRESHOLD
from ..wellmixed.stepper import WellMixedStepper
from . import render
from .schema import SCHEMAS, ModelSchema

#: Model B runs are computed whole at set-up: refuse those that would take many seconds
RING_MAX_HOPS = 2e7
#: records of a Model B run (its time grid), about
RING_RECORDS = 400
#: times at which the mean field is recorded: dense on a linear axis, and log-spaced early
_MF_T = np.unique(np.concatenate([np.logspace(-2, 6, 8 * 60 + 1), np.linspace(0, 2e4, 4001)]))


def fmt(value: float) -> str:
    """A number as Python writes it back exactly (and integers without '.0')."""
    value = float(value)
    return str(int(value)) if value.is_integer() and abs(value) < 1e15 else repr(value)


def shortest_time(steps: int, unit: int, steps_of: Any) -> str:
    """The shortest decimal t with ``steps_of(t, unit) == steps``: the time to give the library
    for exactly these steps (``3.593`` rather than ``3.5930555555555554``)."""
    exact = Decimal(steps) / Decimal(unit)
    for digits in range(1, 18):
        for rounding in (ROUND_HALF_EVEN, ROUND_CEILING):
            text = format(Context(prec=digits, rounding=rounding).create_decimal(exact), "f")
            if steps_of(float(text), unit) == steps:
                return text
    return repr(steps / unit)


def new_seed() -> int:
    """A fresh seed, short enough to read aloud and type back."""
    return secrets.randbelow(10**6)


def _flat_to(t: np.ndarray, y: np.ndarray, until: float) -> tuple[list[float], list[float]]:
    """A settled trajectory, held at its last value up to ``until`` (the equilibrium)."""
    t, y = list(map(float, t)), list(map(float, y))
    if t and t[-1] < until:
        t.append(float(until))
        y.append(y[-1])
    return t, y


def _image_frame(img: np.ndarray) -> tuple[dict[str, Any], np.ndarray]:
    return {"kind": "image", "width": img.shape[1], "height": img.shape[0]}, img


class Run(ABC):
    """One run of a model, as the session steps and shows it.

    ``steps`` are the engine's steps (attempts, sweeps or, for Model B, records of the
    precomputed run), ``steps_per_unit`` of them make one unit of time.
    """

    model: str
    engine: str
    steps_per_unit: int

    def __init__(self, params: dict[str, Any]) -> None:
        self.params = dict(params)
        self.seed = params["seed"] if params.get("seed") is not None else new_seed()
        self.params["seed"] = self.seed

    @property
    def schema(self) -> ModelSchema:
        return SCHEMAS[self.model]

    @property
    @abstractmethod
    def steps(self) -> int: ...

    @property
    def t(self) -> float:
        return self.steps / self.steps_per_unit

    @property
    def finished(self) -> bool:
        """Nothing more to run (Model B at t_max)."""
        return False

    def status(self) -> str:
        """A line on how the run stands (frozen, jammed, ...), or ''."""
        return ""

    @property
    def at_rest(self) -> bool:
        """Nothing can move any more (a frozen lattice, a jammed-for-good Model A city):
        playing on would only let time pass."""
        return False

    @abstractmethod
    def advance(self, n: int) -> None:
        """Run ``n`` more steps."""

    @abstractmethod
    def observe(self) -> list[dict[str, float]]:
        """The series' new rows (usually one: now), each with its ``t``."""

    @property
    @abstractmethod
    def series_keys(self) -> tuple[str, ...]: ...

    @abstractmethod
    def frame(self, unhappy: bool = False) -> tuple[dict[str, Any], np.ndarray]:
        """The picture now: a header for the page and the array it shows (an index image,
        uint8, for ``kind == "image"``; Model B's densities, float32, for ``"ring"``)."""

    @abstractmethod
    def film_state(self) -> Any:
        """A compact copy of the state now, for a video of the run."""

    @abstractmethod
    def rgb(self, state: Any) -> np.ndarray:
        """An RGB picture of a state from :meth:`film_state`."""

    def theory(self) -> tuple[dict[str, dict[str, list[float]]], list[str]]:
        """Theory curves (key -> t, y) on the plots' axes, and notes on what they are."""
        return {}, []

    @abstractmethod
    def command(self) -> str | None:
        """The ``schelling`` command that makes this run up to now (None if there is none)."""

    @abstractmethod
    def python(self) -> str:
        """The Python that makes this run up to now."""

    @abstractmethod
    def info(self) -> list[tuple[str, str]]:
        """Every parameter, as the page lists it."""

    @abstractmethod
    def state_variables(self) -> dict[str, Any]:
        """The state now, as xarray variables for the netCDF export."""

    @property
    def time_unit(self) -> str:
        return self.schema.time_unit

    @property
    def t_end(self) -> float | None:
        """When the run ends, if it is known (Model B's t_max)."""
        return None

    def t_max_now(self) -> str:
        """The t_max of the equivalent command, as short as it can be written and still mean
        the steps run so far (one unit of time before the first step)."""
        if self.steps == 0:
            return "1"
        return shortest_time(self.steps, self.steps_per_unit, self.steps_of)

    @staticmethod
    def steps_of(t: float, unit: int) -> int:
        """The steps the library runs for ``t_max = t``: round(t * unit) (the lattice)."""
        return round(t * unit)

    @property
    def provenance_parameters(self) -> dict[str, Any]:
        return {**self.params, "t": self.t}


# ---------------------------------------------------------------------------------------
class LatticeLiveRun(Run):
    model = "lattice"

    def __init__(self, params: dict[str, Any]) -> None:
        super().__init__(params)
        p = self.params
        rule = p["rule"]
        kwargs: dict[str, Any] = {"rule": rule, "boundary": p["boundary"],
                                  "neighbourhood": p["neighbourhood"], "radius": p["radius"]}
        if rule == "twin":
            kwargs["T"] = p["T"]
        elif rule == "gauvin":
            kwargs["T"] = p["T_share"]
        else:
            kwargs["wanted_share"] = p["wanted_share"]
        self.lattice = Lattice(p["L"], **kwargs)
        self.stepper = LatticeStepper(self.lattice, p["rho"], seed=self.seed)
        self.steps_per_unit = self.stepper.steps_per_unit
        self.engine = f"numba {self.lattice.scheme}"
        self._last = (0, 0)  # (accepted, activations) at the last observation

    @property
    def steps(self) -> int:
        return self.stepper.steps

    def advance(self, n: int) -> None:
        self.stepper.advance(n)

    @property
    def time_unit(self) -> str:
        if self.lattice.scheme == "sweep":
            return "sweeps"
        return "L\u00b2 attempted moves"

    @property
    def series_keys(self) -> tuple[str, ...]:
        keys = ("t", "x", "s", "unhappy", "accepted")
        return (*keys, "w_A", "w_B")

    def observe(self) -> list[dict[str, float]]:
        st = self.stepper
        obs = st.observe()
        d_act = st.activations - self._last[1]
        acc = (st.accepted - self._last[0]) / d_act if d_act else math.nan
        self._last = (st.accepted, st.activations)
        row = {"t": st.t, "x": obs.x, "s": obs.s, "unhappy": obs.unhappy, "accepted": acc}
        w_A, w_B = st.acceptable
        row["w_A"], row["w_B"] = float(w_A), float(w_B)
        return [row]

    @property
    def at_rest(self) -> bool:
        return self.stepper.frozen

    def status(self) -> str:
        st = self.stepper
        if st.frozen:
            what = "nobody is unhappy" if self.lattice.scheme == "sweep" else \
                "no move is possible"
            return f"frozen since t = {st.t_frozen:g}: {what}"
        return ""

    def _image(self, unhappy: bool) -> np.ndarray:
        st = self.stepper
        if not unhappy:  # the codes are the city's (grid is a fresh copy): no copy more
            return st.grid.view(np.uint8)
        return render.marked_city(st.grid, st.unhappy_mask())

    def frame(self, unhappy: bool = False) -> tuple[dict[str, Any], np.ndarray]:
        return _image_frame(self._image(unhappy))

    def film_state(self) -> np.ndarray:
        return self.stepper.grid.copy()

    def rgb(self, state: np.ndarray) -> np.ndarray:
        return render.index_to_rgb(state, render.scale_for(state.shape))

    def theory(self) -> tuple[dict[str, dict[str, list[float]]], list[str]]:
        lat = self.lattice
        if lat.rule != "twin":
            return {}, [f"no mean field for the {lat.rule} rule: the theory beside the "
                        "simulation is for the twin rule"]
        K = lat.n_neighbours + 1
        model = WellMixed(K=K, T=int(lat.T))
        traj = integrate_model_a(model, self.params["rho"], t_eval=_MF_T)
        t, y = _flat_to(traj.t / K, traj.x, 1e7)
        note = (f"dashed: Model A's mean field (eq. 2) with K = {K} (a site and its "
                f"{lat.n_neighbours} neighbours), T = {lat.T}, the same rho, at time "
                f"t_A = {K} t (the same attempts per agent); it ends {traj.outcome}, "
                f"x = {traj.x[-1]:.3g}")
        return {"x_mf": {"t": t, "y": y}}, [note]

    def command(self) -> str:
        p, lat = self.params, self.lattice
        parts = ["schelling simulate lattice", f"--L {lat.L}", f"--rho {fmt(p['rho'])}",
                 f"--rule {lat.rule}"]
        if lat.rule == "classic":
            parts.append(f"--wanted-share {fmt(lat.wanted_share)}")
        else:
            parts.append(f"--T {fmt(lat.T)}")
        if lat.boundary != "periodic":
            parts.append(f"--boundary {lat.boundary}")
        if lat.neighbourhood != "moore":
            parts.append(f"--neighbourhood {lat.neighbourhood}")
        if lat.radius != 1:
            parts.append(f"--radius {lat.radius}")
        parts += [f"--t-max {self.t_max_now()}", f"--seed {self.seed}"]
        return " ".join(parts)

    def python(self) -> str:
        lat = self.lattice
        args = [str(lat.L)]
        if lat.rule == "classic":
            args.append(f"wanted_share={fmt(lat.wanted_share)}")
        else:
            args.append(f"T={fmt(lat.T)}")
        args.append(f'rule="{lat.rule}"')
        for name, default in (("boundary", "periodic"), ("neighbourhood", "moore")):
            if getattr(lat, name) != default:
                args.append(f'{name}="{getattr(lat, name)}"')
        if lat.radius != 1:
            args.append(f"radius={lat.radius}")
        return (f"sg.Lattice({', '.join(args)}).simulate(rho={fmt(self.params['rho'])}, "
                f"t_max={self.t_max_now()}, seed={self.seed})")

    def info(self) -> list[tuple[str, str]]:
        lat, st = self.lattice, self.stepper
        if lat.rule == "twin":
            rule = f"twin: moves into a site with fewer than T = {lat.T} unlike neighbours"
        elif lat.rule == "gauvin":
            rule = f"gauvin: moves where the unlike share of neighbours is at most T = {lat.T:g}"
        else:
            rule = (f"classic: an agent with a like share below {lat.wanted_share:g} moves "
                    "to a random vacancy")
        return [("rule", rule),
                ("city", f"{lat.L} x {lat.L} sites, {lat.boundary} edges"),
                ("neighbours", f"{lat.n_neighbours} ({lat.neighbourhood}, radius {lat.radius})"),
                ("rho", f"{self.params['rho']:g} ({st.n_A} A + {st.n_B} B agents)"),
                ("time unit", "one sweep" if lat.scheme == "sweep" else
                 f"L\u00b2 = {lat.n_sites} attempted moves"),
                ("seed", str(self.seed))]

    def state_variables(self) -> dict[str, Any]:
        return {"city": (("row", "col"), self.stepper.grid.copy(),
                         {"long_name": "the city now: 0 vacant, 1 A, 2 B"})}

    @property
    def provenance_parameters(self) -> dict[str, Any]:
        return {**self.lattice.parameters, "rho": self.params["rho"], "t_max": self.t}


# ---------------------------------------------------------------------------------------
class WellMixedRun(Run):
    model = "wellmixed"
    engine = "micro"

    @staticmethod
    def steps_of(t: float, unit: int) -> int:
        """Model A runs floor(t N) steps (forgiving the rounding of t N)."""
        return math.floor(round(t * unit, 6))

    def __init__(self, params: dict[str, Any]) -> None:
        super().__init__(params)
        p = self.params
        self.wm = WellMixed(K=p["K"], T=p["T"])
        self.stepper = WellMixedStepper(self.wm, p["N"], p["rho"], seed=self.seed)
        self.steps_per_unit = p["N"]
        self._last = (0, 0)

    @property
    def steps(self) -> int:
        return self.stepper.steps

    def advance(self, n: int) -> None:
        self.stepper.advance(n)

    series_keys = ("t", "x", "W", "accepted", "W_A", "W_B")

    def observe(self) -> list[dict[str, float]]:
        st = self.stepper
        d = st.steps - self._last[1]
        acc = (st.accepted - self._last[0]) / d if d else math.nan
        self._last = (st.accepted, st.steps)
        wa, wb = st.acceptable
        return [{"t": st.t, "x": st.x, "W": wa + wb, "accepted": acc, "W_A": wa, "W_B": wb}]

    @property
    def at_rest(self) -> bool:
        return self.stepper.acceptable == (0.0, 0.0)

    def status(self) -> str:
        st = self.stepper
        wa, wb = st.acceptable
        if wa == 0 and wb == 0:
            return "jammed for good: no vacancy is acceptable to anyone"
        if math.isfinite(st.unjamming_time):
            return f"unjammed at t = {st.unjamming_time:.6g} (x fell below {JAM_THRESHOLD:g})"
        return ""

    def _image(self) -> np.ndarray:
        a, b = self.stepper.patch_counts
        return render.patches_image(a, b, self.wm.K)

    def frame(self, unhappy: bool = False) -> tuple[dict[str, Any], np.ndarray]:
        return _image_frame(self._image())

    def film_state(self) -> np.ndarray:
        return self._image()

    def rgb(self, state: np.ndarray) -> np.ndarray:
        return render.index_to_rgb(state, render.scale_for(state.shape))

    def theory(self) -> tuple[dict[str, dict[str, list[float]]], list[str]]:
        traj = integrate_model_a(self.wm, self.params["rho"], t_eval=_MF_T)
        t, x = _flat_to(traj.t, traj.x, 1e8)
        _, w = _flat_to(traj.t, traj.W_A + traj.W_B, 1e8)
        note = (f"dashed: the mean field of eq. (2) at K = {self.wm.K}, T = {self.wm.T}, "
                f"rho = {self.params['rho']:g} from the well-mixed start; it ends "
                f"{traj.outcome} at t = {traj.t_end:.4g} with x = {traj.x[-1]:.4g}")
        return {"x_mf": {"t": t, "y": x}, "W_mf": {"t": t, "y": w}}, [note]

    def command(self) -> str:
        p = self.params
        return (f"schelling simulate wellmixed --N {p['N']} --K {p['K']} --T {p['T']} "
                f"--rho {fmt(p['rho'])} --t-max {self.t_max_now()} --engine micro "
                f"--seed {self.seed}")

    def python(self) -> str:
        p = self.params
        return (f"sg.WellMixed(K={p['K']}, T={p['T']}).simulate(N={p['N']}, "
                f"rho={fmt(p['rho'])}, t_max={self.t_max_now()}, engine=\"micro\", "
                f"seed={self.seed})")

    def info(self) -> list[tuple[str, str]]:
        p, st = self.params, self.stepper
        return [("patches", f"N = {p['N']} patches of K = {p['K']} residences"),
                ("rule", f"an agent moves into a patch holding fewer than T = {p['T']} agents "
                         "of the other type"),
                ("rho", f"{p['rho']:g} ({st.n_A} A + {st.n_B} B agents)"),
                ("time unit", f"N = {p['N']} steps"),
                ("engine", "microscopic (residence by residence)"),
                ("seed", str(self.seed))]

    def state_variables(self) -> dict[str, Any]:
        a, b = self.stepper.patch_counts
        st = self.wm.states
        return {"patch_a": (("patch",), a, {"long_name": "A agents per patch now"}),
                "patch_b": (("patch",), b, {"long_name": "B agents per patch now"}),
                "counts": (("state",), self.stepper.counts,
                           {"long_name": "patches per state (a, b, v) now"}),
                "state_a": (("state",), np.asarray(st.a)),
                "state_b": (("state",), np.asarray(st.b))}

    @property
    def provenance_parameters(self) -> dict[str, Any]:
        p = self.params
        return {"K": p["K"], "T": p["T"], "N": p["N"], "rho": p["rho"], "t_max": self.t,
                "engine": "micro", "initial": "random"}


# ---------------------------------------------------------------------------------------
class RingRun(Run):
    """Model B: :meth:`Ring.simulate` computes the whole run to ``t_max`` at set-up (its
    kernel runs a replicate in one call), and the session plays its records back."""

    model = "ring"

    def __init__(self, params: dict[str, Any]) -> None:
        super().__init__(params)
        p = self.params
        self.ring = Ring(p["N"], p["tau"], p["kappa"])
        K = self.K = self.ring.check_K(p["K"])
        t_max = float(p["t_max"])
        self.steps_per_unit = max(1, math.ceil(RING_RECORDS / t_max))
        self.dt = 1.0 / self.steps_per_unit
        initial = None
        if p["start"] == "alternating":
            alpha, beta = self.ring.alternating_state(p["rho"], p["epsilon"])
            initial = (np.rint(alpha * K).astype(np.int64), np.rint(beta * K).astype(np.int64))
        self._check_cost(p["rho"], t_max)
        self.ensemble = self.ring.simulate(K, None if initial else p["rho"], t_max,
                                           seed=self.seed, dt=self.dt, initial=initial,
                                           progress=False)
        ds = self.ensemble.data.isel(replicate=0)
        self._t = ds["t"].values
        self._a = ds["a"].values
        self._b = ds["b"].values
        self._zeta = ds["zeta_abs_mean"].values
        self._events = ds["events"].values
        self.engine = self.ensemble.data.attrs["engine"]
        self._cursor = 0
        self._observed = -1
        alpha0, beta0 = self._a[0] / K, self._b[0] / K
        self._mf = self.ring.mean_field(alpha0, beta0, float(self._t[-1]), t_eval=self._t)
        self._lin = linear_prediction(self.ring, alpha0, beta0, self._t)

    def _check_cost(self, rho: float, t_max: float) -> None:
        """Refuse a run that would hold the server for long: hops ~ t_max W / (2K)."""
        s = (1.0 - rho) / 2.0
        K, N = self.K, self.ring.N
        rate = 2.0 * N * s * rho * K * float(self.ring.theta(self.ring.tau - s))
        hops = rate * t_max
        if hops > RING_MAX_HOPS:
            raise SchellingError(
                f"this run would make about {hops:.1e} hops (well over {RING_MAX_HOPS:.0e}, "
                "a few seconds): lower K, N or t_max, or run it with `schelling simulate ring`")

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
        if self.finished:
            return f"the run ends at t_max = {self._t[-1]:g} (set up again to rerun)"
        return ""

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
        return self._a[k] / self.K, self._b[k] / self.K

    def frame(self, unhappy: bool = False) -> tuple[dict[str, Any], np.ndarray]:
        k = self._cursor
        alpha, beta = self._densities(k)
        payload = np.concatenate([alpha, beta]).astype("<f4")
        head = {"kind": "ring", "N": self.ring.N,
                "mf_alpha": [float(v) for v in self._mf.alpha[k]],
                "mf_beta": [float(v) for v in self._mf.beta[k]]}
        return head, payload

    def film_state(self) -> int:
        return self._cursor

    def rgb(self, state: int) -> np.ndarray:
        alpha, beta = self._densities(state)
        return render.ring_image(alpha, beta, self._mf.alpha[state])

    def film_states(self) -> list[int]:
        """Every record up to now (the whole run is stored)."""
        return list(range(self._cursor + 1))

    def theory(self) -> tuple[dict[str, dict[str, list[float]]], list[str]]:
        t = [float(v) for v in self._t]
        lin = self.ring.growth_rates(self._lin.rho)
        notes = [f"dashed: the linear theory (eq. 6) from this run's own initial state; its "
                 f"fastest mode grows at rate {lin.max_rate:.4g}",
                 "grey: the mean field, eq. (5), from the same state (on the bars: its A/B "
                 "boundary)"]
        return {"zeta_lin": {"t": t, "y": [float(v) for v in self._lin.zeta_abs_mean]},
                "zeta_mf": {"t": t, "y": [float(v) for v in self._mf.zeta_abs_mean]}}, notes

    def command(self) -> str | None:
        p = self.params
        if p["start"] != "random":
            return None
        return (f"schelling simulate ring --N {p['N']} --K {self.K} --rho {fmt(p['rho'])} "
                f"--tau {fmt(p['tau'])} --kappa {fmt(p['kappa'])} --t-max {fmt(p['t_max'])} "
                f"--dt {fmt(self.dt)} --seed {self.seed}")

    def python(self) -> str:
        p = self.params
        head = f"ring = sg.Ring(N={p['N']}, tau={fmt(p['tau'])}, kappa={fmt(p['kappa'])})"
        tail = f"t_max={fmt(p['t_max'])}, dt={fmt(self.dt)}, seed={self.seed}"
        if p["start"] == "random":
            return f"{head}\nring.simulate(K={self.K}, rho={fmt(p['rho'])}, {tail})"
        return (f"{head}\nalpha, beta = ring.alternating_state({fmt(p['rho'])}, "
                f"{fmt(p['epsilon'])})\n"
                f"a, b = np.rint(alpha * {self.K}).astype(int), np.rint(beta * {self.K})"
                f".astype(int)\nring.simulate(K={self.K}, {tail}, initial=(a, b))")

    def info(self) -> list[tuple[str, str]]:
        p = self.params
        start = "random city" if p["start"] == "random" else \
            f"alternating perturbation, epsilon = {p['epsilon']:g}"
        return [("ring", f"N = {p['N']} patches of K = {self.K} residences"),
                ("rule", f"moves to a neighbouring patch, accepted with "
                         f"Theta_kappa(tau - other/K), tau = {p['tau']:g}, "
                         f"kappa = {p['kappa']:g}"),
                ("rho", f"{p['rho']:g}"), ("start", start),
                ("t_max", f"{p['t_max']:g} (records every {self.dt:g})"),
                ("time unit", "N K steps"), ("seed", str(self.seed))]

    def state_variables(self) -> dict[str, Any]:
        k = self._cursor + 1
        return {"a": (("t_record", "patch"), self._a[:k], {"long_name": "A agents per patch"}),
                "b": (("t_record", "patch"), self._b[:k], {"long_name": "B agents per patch"}),
                "t_record": (("t_record",), self._t[:k])}

    @property
    def provenance_parameters(self) -> dict[str, Any]:
        p = self.params
        return {**self.ring.parameters, "K": self.K, "rho": p["rho"], "t_max": p["t_max"],
                "dt": self.dt, "init": p["start"], "epsilon": p.get("epsilon"),
                "t_shown": self.t}


RUNS: dict[str, type[Run]] = {"lattice": LatticeLiveRun, "wellmixed": WellMixedRun,
                              "ring": RingRun}


def _register_patches() -> None:
    # Model B on a 2D graph, drawn as a map (its module imports this one's Run)
    from .patches_run import register

    register(RUNS, SCHEMAS)


_register_patches()


def make_run(model: str, raw_params: Any) -> Run:
    """Validate the controls of ``model`` and build its run (a SchellingError if they are
    wrong)."""
    if model not in RUNS:
        raise SchellingError(f"model must be one of {', '.join(RUNS)}; got {model!r}")
    params = SCHEMAS[model].validate(raw_params)
    return RUNS[model](params)
