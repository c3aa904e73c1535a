"""``schelling simulate lattice`` and ``schelling animate lattice``: the lattice model."""

from __future__ import annotations

import argparse
import math
from typing import Any

from ..errors import SchellingError
from ..lattice import params as _declared
from ..validation import check_at_most
from ._common import Parsers, positive_int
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
    options = {"replicates": args.replicates, "seed": args.seed,
               "first_replicate": args.first_replicate, "record_every": args.record_every,
               "snapshots": args.snapshots, "s_every": args.s_every, "progress": args.progress}
    out = None
    if args.out:
        ens = lat.simulate(args.rho, args.t_max, **options)
        out = str(ens.save(args.out))
        end = ens.final()
    else:  # only the end of the runs is printed: no series recorded, no Dataset built
        end = lat.simulate_final(args.rho, args.t_max, **options)
    summary = end.summary()
    nA, nB = lat.agent_counts(args.rho)
    payload: dict[str, Any] = {
        "model": "Lattice", **lat.parameters, "move_rule": lat.move_rule.describe(),
        "rho": args.rho, "N_A": nA, "N_B": nB,
        **summary,
        "x_final": end.x_final.tolist(),
        "frozen": end.frozen.tolist(),
        "t_frozen": [None if math.isnan(v) else float(v) for v in end.t_frozen],
        "replicate_ids": end.replicate_ids.tolist(),
        "time_unit": end.time_unit,
        "snapshot_times": end.snapshot_times.tolist(),
        "out": out,
    }
    n = end.n_replicates
    sem = summary["x_final_sem"]
    lines = [
        f"Lattice {lat.L}x{lat.L}, {lat.boundary} edges, {lat.neighbourhood} radius "
        f"{lat.radius}, rule {lat.rule_label}, rho={args.rho:g} ({nA} A + {nB} B), "
        f"seed {end.seed}",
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
    import numpy as np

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
    _declared.PARAMS.add_arguments(p, "L", "rho", "rule", "T", "wanted_share", "wanted_count",
                                   "boundary", "neighbourhood", "radius", "schedule",
                                   "destination", "t_max", "seed")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar on stderr (default: only on a terminal)")
    add_rule_arguments(p, own_T=True)


def register(parsers: Parsers) -> None:
    p = parsers.command(
        "lattice",
        "simulate the lattice model (twin of Model A, Gauvin et al., or classic Schelling)",
        _simulate, group="simulate")
    _add_model_arguments(p)
    _declared.PARAMS.add_arguments(p, "replicates", "first_replicate", "record_every")
    p.add_argument("--snapshots", type=_times, default=None,
                   help="times at which to keep the whole city, e.g. 0,10,100")
    _declared.PARAMS.add_arguments(p, "s_every")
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
