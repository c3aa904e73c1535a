"""The measured example of the lattice-rules page (docs/lattice-rules.md): what unjams the twin
lattice at rho = 0.08. :func:`measure` runs it (a few seconds) and :func:`write` ships it as
``docs/data/lattice-rules-example.json``; :func:`example_region` makes the page's table from
that file when the docs build (``docs/_ext/generated.py``).

Every point: L = 50, periodic Moore neighbourhood, ``replicates`` cities from random starts,
t_max = 200 (:meth:`schelling.lattice.Lattice.simulate`), seed 1000 + 10 k + j for the rule k
and the density j in the order of :data:`RULES` and :data:`RHOS`; the mean over the cities
of x and of the unhappy fraction at t_max with their standard errors, and how many froze.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .. import rules
from ..lattice import Lattice
from ..progress import bar
from ..results import provenance

DATA = Path("docs/data/lattice-rules-example.json")
#: (label on the page, rule, phi), in the order of the seeds.
RULES: tuple[tuple[str, Any, float], ...] = (
    ("`threshold(3)` (twin)", rules.threshold(3), 0.5),
    ("`threshold(3, T_B=4)`", rules.threshold(3, T_B=4), 0.5),
    ("`threshold(3)`, φ = 0.3", rules.threshold(3), 0.3),
    ("`push(threshold(3))`", rules.push(rules.threshold(3)), 0.5),
    ("`logit(0.2, 3)`", rules.logit(0.2, 3), 0.5),
)
RHOS: tuple[float, ...] = (0.08, 0.15)
L, T_MAX, REPLICATES, SEED_BASE = 50, 200.0, 8, 1000


def _mean_sem(v: np.ndarray) -> tuple[float, float]:
    return float(np.mean(v)), float(np.std(v, ddof=1) / math.sqrt(v.size))


def measure(*, replicates: int = REPLICATES, t_max: float = T_MAX, size: int = L,
            progress: bool | None = None) -> dict[str, Any]:
    """Every point of the example (see the module docstring), as a JSON-ready dict with the
    provenance (version, engine, settings; each row its rule, phi and seed)."""
    rows = []
    with bar(total=len(RULES) * len(RHOS), desc="lattice rules example", enabled=progress,
             unit="point") as pb:
        for k, (label, rule, phi) in enumerate(RULES):
            for j, rho in enumerate(RHOS):
                seed = SEED_BASE + 10 * k + j
                ens = Lattice(size, rule=rule, phi=phi).simulate(
                    rho, t_max, replicates=replicates, seed=seed, progress=False)
                final = ens.data.isel(t=-1)
                x, x_err = _mean_sem(final["x"].values)
                u, u_err = _mean_sem(final["unhappy"].values)
                frozen = ens.data["frozen"].values.astype(bool)
                t_frozen = ens.data["t_frozen"].values[frozen]
                rows.append({"label": label, "rule": rule.describe(), "phi": phi, "rho": rho,
                             "seed": seed, "cities": replicates, "x": x, "x_sem": x_err,
                             "unhappy": u, "unhappy_sem": u_err, "frozen": int(frozen.sum()),
                             "t_frozen_mean": float(np.mean(t_frozen)) if frozen.any()
                             else None})
                pb.update(1)
    attrs = provenance(model="lattice.simulate", parameters={
        "L": size, "boundary": "periodic", "neighbourhood": "moore", "t_max": t_max,
        "replicates": replicates, "seeds": f"{SEED_BASE} + 10 k + j"},
        engine="schelling.lattice (numba, pairs schedule)")
    return {"provenance": {**attrs, "parameters": json.loads(attrs["parameters"])},
            "rows": rows}


def write(result: Mapping[str, Any], path: str | os.PathLike[str]) -> Path:
    path = Path(path)
    path.write_text(json.dumps(result, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return path


def example_region(root: str | os.PathLike[str]) -> str:
    """The page's table: one row per rule and density."""
    data = json.loads((Path(root) / DATA).read_text(encoding="utf-8"))
    t_max = data["provenance"]["parameters"]["t_max"]
    lines = [f"| rule | ρ | x({t_max:g}) | unhappy({t_max:g}) | frozen |", "|---|---|---|---|---|"]
    for r in data["rows"]:
        frozen = f"{r['frozen']} of {r['cities']}"
        if r["frozen"]:
            frozen += f", at t = {r['t_frozen_mean']:.1f} on average"
        lines.append(f"| {r['label']} | {r['rho']:g} | {r['x']:.3f} ± {r['x_sem']:.3f} | "
                     f"{r['unhappy']:.3f} ± {r['unhappy_sem']:.3f} | {frozen} |")
    return "\n".join(lines) + "\n\n" + _push_sentence(data["rows"]) + "\n"


def _push_sentence(rows: list[dict[str, Any]]) -> str:
    """Unhappy agents under push moves against the twin rule, at the highest density."""
    rho = max(RHOS)
    twin, push = (next(r for r in rows if r["label"] == RULES[k][0] and r["rho"] == rho)
                  for k in (0, 3))
    gap = (twin["unhappy"] - push["unhappy"]) / math.hypot(twin["unhappy_sem"],
                                                           push["unhappy_sem"])
    how = "fewer" if gap > 2 else "more" if gap < -2 else "about as many"
    return (f"At ρ = {rho:g} push moves leave {how} agents unhappy than the twin rule: "
            f"{push['unhappy']:.3f} ± {push['unhappy_sem']:.3f} against "
            f"{twin['unhappy']:.3f} ± {twin['unhappy_sem']:.3f}.")
