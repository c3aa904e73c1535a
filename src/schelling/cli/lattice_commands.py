"""``schelling simulate lattice`` and ``schelling animate lattice``: the lattice model."""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from ..errors import SchellingError
from ..validation import check_at_most
from ._common import Parsers, positive_float, positive_int, seed_arg
from ._rules import add_rule_arguments, rule_options


def _times(text: str) -> list[float]:
    """A comma-separated list of times: ``0,10,100``."""
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be comma-separated numbers such as 0,10,100; got {text}") from None
    if not values:
        raise argparse.ArgumentTypeError("give at least one time")
    return values


def _rule_options(args: argparse.Namespace) -> dict[str, Any]:
    """The flat rule options given (the lattice's own ``--T`` aside), for
    :func:`schelling.lattice.lattice_from_options`."""
    return {k: v for k, v in rule_options(args).items() if k != "T"} | {"phi": args.phi}


def _lattice(args: argparse.Namespace) -> Any:
    from ..lattice import lattice_from_options

    geometry: dict[str, Any] = {"boundary": args.boundary, "neighbourhood": args.neighbourhood,
                                "radius": args.radius, "schedule": args.schedule,
                                "destination": args.destination}
    if args.rule == "classic" or args.wanted_share is not None or args.wanted_count is not None:
        geometry.update(wanted_share=args.wanted_share, wanted_count=args.wanted_count)
    return lattice_from_options(args.L, rule=args.rule, T=args.T, **_rule_options(args),
                                **geometry)


def _simulate(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    lat = _lattice(args)
    ens = lat.simulate(args.rho, args.t_max, replicates=args.replicates, seed=args.seed,
                       first_replicate=args.first_replicate, record_every=args.record_every,
                       snapshots=args.snapshots, s_every=args.s_every, progress=args.progress)
    out = str(ens.save(args.out)) if args.out else None
    summary = ens.summary()
    nA, nB = lat.agent_counts(args.rho)
    payload: dict[str, Any] = {
        "model": "Lattice", **lat.parameters, "move_rule": lat.move_rule.describe(),
        "rho": args.rho, "N_A": nA, "N_B": nB,
        **summary,
        "x_final": ens.x_final.tolist(),
        "frozen": ens.data["frozen"].values.tolist(),
        "t_frozen": [None if math.isnan(v) else float(v) for v in ens.data["t_frozen"].values],
        "replicate_ids": ens.data["replicate"].values.tolist(),
        "time_unit": ens.data.attrs["time_unit"],
        "snapshot_times": (ens.data["snapshot_time"].values.tolist()
                           if "snapshot_time" in ens.data.coords else []),
        "out": out,
    }
    n = ens.n_replicates
    sem = summary["x_final_sem"]
    lines = [
        f"Lattice {lat.L}x{lat.L}, {lat.boundary} edges, {lat.neighbourhood} radius "
        f"{lat.radius}, rule {lat.rule_label}, rho={args.rho:g} ({nA} A + {nB} B), "
        f"seed {ens.seed}",
        f"  x(t_max={args.t_max:g}) = {summary['x_final_mean']:.6g}"
        + ("" if math.isnan(sem) else f" +- {sem:.2g} (sem)") + f" over {n} replicate(s)",
        f"  s = {summary['s_final_mean']:.4g}, unhappy = {summary['unhappy_final_mean']:.4g}, "
        f"frozen: {round(summary['frozen_fraction'] * n)} of {n}",
    ]
    if out:
        lines.append(f"  written to {out}")
    return "\n".join(lines), payload


def _animate(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    from ..lattice.plotting import animate

    lat = _lattice(args)
    if not str(args.out).lower().endswith((".gif", ".mp4")):
        raise SchellingError(f"--out must end in .gif or .mp4; got {args.out}")
    if args.frames < 2:
        raise SchellingError(f"--frames must be at least 2; got {args.frames}")
    check_at_most("--fps", args.fps, 100, "a viewer shows no more")
    check_at_most("--frames", args.frames, 10_000)
    times = np.linspace(0.0, args.t_max, args.frames)
    if lat.scheme == "sweep":
        times = np.unique(np.round(times))
    ens = lat.simulate(args.rho, args.t_max, replicates=1, seed=args.seed,
                       first_replicate=args.replicate, snapshots=times.tolist(),
                       progress=args.progress)
    path = animate(ens, args.out, fps=args.fps)
    summary = ens.summary()
    payload = {"model": "Lattice", **lat.parameters, "move_rule": lat.move_rule.describe(),
               "rho": args.rho, "out": str(path),
               "frames": int(times.size), "seed": ens.seed, "replicate": args.replicate,
               "x_final": summary["x_final_mean"], "frozen": bool(summary["frozen_fraction"])}
    text = (f"animation of {times.size} frames (t = 0 .. {args.t_max:g}) of the rule "
            f"{lat.rule_label} on {lat.L}x{lat.L}, rho={args.rho:g}, seed {ens.seed}, written to "
            f"{path}")
    return text, payload


def _add_model_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--L", type=positive_int, required=True, help="lattice side (L x L sites)")
    p.add_argument("--rho", type=float, required=True,
                   help="vacancy density; each type gets round((1-rho)/2 L^2) agents")
    p.add_argument("--rule", choices=["twin", "gauvin", "classic"], default="twin",
                   help="preset: twin (default: Model A's twin, K=9 block), gauvin (Gauvin et "
                   "al. 2009) or classic (NetLogo / Mesa)")
    p.add_argument("--T", type=float, default=None,
                   help="twin: integer threshold (default 3); gauvin: tolerated unlike share "
                   "in [0, 1] (default 0.5)")
    p.add_argument("--wanted-share", dest="wanted_share", type=float, default=None,
                   help="classic: wanted share of like neighbours (default 0.3)")
    p.add_argument("--wanted-count", dest="wanted_count", type=int, default=None,
                   help="classic: wanted number of like neighbours instead of a share")
    p.add_argument("--boundary", choices=["periodic", "free"], default="periodic",
                   help="periodic (default) or free edges")
    p.add_argument("--neighbourhood", choices=["moore", "von_neumann"], default="moore",
                   help="moore (default) or von_neumann")
    p.add_argument("--radius", type=positive_int, default=1, help="neighbourhood radius (1)")
    p.add_argument("--schedule", choices=["pairs", "sweep"], default=None,
                   help="pairs: two random sites a step (default); sweep: every agent once a "
                   "unit of time (the classic preset's default)")
    p.add_argument("--destination", choices=["site", "choose"], default="site",
                   help="gauvin: site (default; an agent and a site a step) or choose (an "
                   "agent a step picks among the vacancies that satisfy it; a unit: N_agents "
                   "steps)")
    p.add_argument("--t-max", dest="t_max", type=positive_float, required=True,
                   help="length of the run: units of L*L attempts (classic: sweeps)")
    p.add_argument("--seed", type=seed_arg, default=None,
                   help="random seed (default: fresh, and reported)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar on stderr (default: only on a terminal)")
    add_rule_arguments(p, own_T=True)


def register(parsers: Parsers) -> None:
    p = parsers.command(
        "lattice",
        "simulate the lattice model (twin of Model A, Gauvin et al., or classic Schelling)",
        _simulate, group="simulate")
    _add_model_arguments(p)
    p.add_argument("--replicates", type=positive_int, default=1,
                   help="number of replicates (default 1)")
    p.add_argument("--first-replicate", dest="first_replicate", type=int, default=0,
                   help="index of the first replicate, to rerun replicate i alone (default 0)")
    p.add_argument("--record-every", dest="record_every", type=positive_float, default=None,
                   help="time between records (default t_max/100, or 1 for t_max < 100)")
    p.add_argument("--snapshots", type=_times, default=None,
                   help="times at which to keep the whole city, e.g. 0,10,100")
    p.add_argument("--s-every", dest="s_every", type=positive_float, default=None,
                   help="time between records of the segregation coefficient s (a multiple of "
                   "--record-every; default: every record, or every k-th on large cities)")
    p.add_argument("--out", default=None, help="write the ensemble to this netCDF file (.nc)")

    a = parsers.command("lattice", "animate one run of the lattice model (GIF or MP4)",
                        _animate, group="animate")
    _add_model_arguments(a)
    a.add_argument("--out", required=True, help="the animation file, .gif (or .mp4: ffmpeg)")
    a.add_argument("--frames", type=positive_int, default=50,
                   help="number of frames, evenly spaced from 0 to t_max (default 50)")
    a.add_argument("--fps", type=positive_int, default=10, help="frames per second (10)")
    a.add_argument("--replicate", type=int, default=0,
                   help="which replicate of the seed to show (default 0)")
