"""How forward Euler moves the jamming point (docs/conventions.md, "Euler step").

The paper integrated eq. (2) with forward Euler and a step it does not give. For K = 9, T = 3,
:func:`measure` brackets rho_c to 1e-9 with the converged default integrator and with forward
Euler at each step of :data:`STEPS` (:func:`schelling.wellmixed.jamming.jamming_point`; each
Euler search starts from a bracket around the converged rho_c that its first two runs certify,
jammed below and segregated above, so a wrong start is an error, not a wrong number). The result
ships as ``docs/data/euler-step.json`` (:data:`DATA`); :func:`page_table` makes the page's
table from it.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .conventions_tables import _times_ten

#: The Euler steps of the table.
STEPS: tuple[float, ...] = (0.1, 0.05, 0.02, 0.01)
TOL = 1e-9
K, T = 9, 3
#: A start bracket rho_c + (lo, hi) * dt for the Euler searches (checked by two runs).
START = (6e-5, 9.5e-5)
DATA = Path("docs") / "data" / "euler-step.json"


def one_step(dt: float | None, rho_c: float | None = None) -> dict[str, Any]:
    """rho_c to :data:`TOL`: the default integrator (``dt=None``) or forward Euler at ``dt``."""
    from ..wellmixed import WellMixed
    from ..wellmixed.jamming import jamming_point

    model = WellMixed(K, T)
    if dt is None:
        jp = jamming_point(model, tol=TOL, eigen=False, progress=False)
    else:
        bracket = (rho_c + START[0] * dt, rho_c + START[1] * dt)
        jp = jamming_point(model, method="euler", dt=dt, tol=TOL, eigen=False, progress=False,
                           bracket=bracket)
    return {"dt": dt, "rho_c": jp.rho_c, "bracket": list(jp.bracket), "method": jp.method,
            "integrations": jp.integrations}


def measure(workers: int | None = None) -> dict[str, Any]:
    """The converged rho_c, then every Euler step of :data:`STEPS` (on the sweep runner)."""
    from .. import __version__
    from ..sweep.runners import map_calls

    converged = one_step(None)
    calls = [{"dt": dt, "rho_c": converged["rho_c"]} for dt in STEPS]
    rows: dict[int, dict[str, Any]] = dict(map_calls(one_step, calls, workers=workers))
    return {"provenance": {"model": "wellmixed.meanfield", "K": K, "T": T, "tol": TOL,
                           "schelling_version": __version__,
                           "call": "jamming_point(WellMixed(9, 3), method='euler', dt=dt, "
                                   "tol=1e-9, eigen=False, bracket=...)"},
            "converged": converged, "euler": [rows[i] for i in range(len(STEPS))]}


def markdown(result: Mapping[str, Any]) -> str:
    rho_c = result["converged"]["rho_c"]
    lines = ["| step dt | ρ_c (bracket width 10⁻⁹) | (ρ_c(dt) − ρ_c)/dt |", "|---|---|---|",
             f"| converged ({result['converged']['method']}) | {rho_c:.10f} | — |"]
    slopes = []
    for row in result["euler"]:
        slope = (row["rho_c"] - rho_c) / row["dt"]
        slopes.append(slope)
        lines.append(f"| {row['dt']:g} | {row['rho_c']:.10f} | {_times_ten(slope, 3)} |")
    lines += ["", f"(ρ_c(dt) − ρ_c)/dt runs from {min(slopes) * 1e5:.3f} to "
                  f"{max(slopes) * 1e5:.3f} × 10⁻⁵ over the steps; dt = 0.01 gives "
                  f"{next(r['rho_c'] for r in result['euler'] if r['dt'] == 0.01):.7f}."]
    return "\n".join(lines) + "\n"


def save(result: Mapping[str, Any], path: str | Path = DATA) -> Path:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    return out


def page_table(root: str | Path = ".") -> str:
    """The page's table, from the shipped result under ``root``."""
    return markdown(json.loads((Path(root) / DATA).read_text(encoding="utf-8")))


def converged_text(root: str | Path = ".") -> str:
    """The converged rho_c two ways, from the shipped report (docs/data/report.json: Fig. 1's
    summary, ``schelling reproduce`` with the full settings)."""
    report = json.loads((Path(root) / "docs" / "data" / "report.json").read_text("utf-8"))
    s = report["figures"]["fig1"]["summary"]
    ev, alt = s["rho_c_eigen"], s["rho_c_eigen_truncated"]
    return (f"- bisection on the outcome of integrations (jammed below, segregated above): "
            f"bracket [{s['rho_c_lo']:.11f}, {s['rho_c_hi']:.11f}];\n"
            f"- extrapolating the slowest eigenvalue λ of jammed end states to zero (the "
            f"transition is a saddle-node, λ² ∝ ρ_c − ρ; see [Jammed state](#jammed-state)): "
            f"{ev:.10f}; the same fit without its λ⁴ term moves it by {abs(ev - alt):.1e}, the "
            f"report's uncertainty of this estimate.\n\n"
            f"They differ by {abs(ev - s['rho_c']):.0e}. From the shipped report (schelling "
            f"{report['schelling_version']}, `schelling reproduce` with the full settings).\n")
