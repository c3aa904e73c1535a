"""The computed tables of the conventions page (docs/conventions.md). :func:`measure` computes
them (deterministic, under a minute) and :func:`write` ships them as
``docs/data/conventions.json``; the ``*_region(root)`` functions make the page's tables from
that file when the docs build (``docs/_ext/generated.py``).

- threshold strictness: rho_c of b' < 3 and b' <= 3 (= b' < 4) for K = 9, by
  :func:`~schelling.wellmixed.jamming.jamming_point` (mean field, eq. (2));
- the interface density of the end state from the well-mixed start, patch average x (the
  paper's formula) beside the pair-weighted x_pairs;
- the stability of the end states: the jammed state's slowest non-zero rate lambda
  (:func:`~schelling.wellmixed.steady.end_state`) and the segregated equilibrium's
  (:func:`~schelling.wellmixed.steady.segregated_equilibrium`), K = 9, T = 3;
- Model B's stability boundary rho*(kappa) (:func:`~schelling.ring.stability_boundary`, the
  root of the exact condition of the linearised eq. (5)) and the alternating mode's rate
  (:meth:`schelling.ring.Ring.growth_rates`) along rho, at tau = 0.45.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from ..results import provenance
from ..ring import Ring, stability_boundary
from ..wellmixed import WellMixed
from ..wellmixed.jamming import jamming_point
from ..wellmixed.steady import end_state, segregated_equilibrium

DATA = Path("docs/data/conventions.json")
K, T = 9, 3
STRICT_TOL = 1e-9
INTERFACE_RHOS: tuple[float, ...] = (0.02, 0.05, 0.079, 0.081, 0.2)
JAMMED_RHOS: tuple[float, ...] = (0.02, 0.04, 0.06, 0.07, 0.075, 0.078, 0.079, 0.0795, 0.08)
#: The jammed state closest to rho_c: this far below the bracket's jammed end.
NEAR_RHO_C = 3e-6
SEGREGATED_RHOS: tuple[float, ...] = (0.02, 0.05, 0.08, 0.12)
TAU = 0.45
BOUNDARY_KAPPAS: tuple[float, ...] = (0.1, 0.03, 0.01, 0.001)
#: kappa -> the density "further down" where the rate is quoted.
RATE_KAPPAS: dict[float, float] = {0.1: 0.01, 0.01: 0.07}
RATE_GRID = tuple(np.round(np.arange(0.001, 1.0, 0.001), 3).tolist())


def _strictness() -> list[dict[str, Any]]:
    out = []
    for label, T_eff in (("b′ < 3 (strict)", 3), ("b′ ≤ 3 (non-strict)", 4)):
        jp = jamming_point(WellMixed(K, T_eff), tol=STRICT_TOL, eigen=False, progress=False)
        out.append({"rule": label, "K": K, "T": T_eff, "rho_c": jp.rho_c,
                    "low": jp.bracket[0], "high": jp.bracket[1], "method": jp.method,
                    "strategy": jp.strategy})
    return out


def _interface(model: WellMixed) -> list[dict[str, Any]]:
    out = []
    for rho in INTERFACE_RHOS:
        tr = model.mean_field(rho=rho)
        out.append({"rho": rho, "outcome": tr.outcome, "x": float(tr.x_inf),
                    "x_pairs": float(tr.x_pairs[-1])})
    return out


def _stability(model: WellMixed, jammed_end: float) -> dict[str, Any]:
    jammed = []
    for rho in (*JAMMED_RHOS, jammed_end - NEAR_RHO_C):
        st = end_state(model.mean_field(rho=rho))
        jammed.append({"rho": float(rho), "outcome": st.kind,
                       "rate": float(st.slowest_rate) if st.kind == "jammed" else None})
    segregated = [{"rho": rho, "rate": float(segregated_equilibrium(model, rho).slowest_rate)}
                  for rho in SEGREGATED_RHOS]
    return {"jammed": jammed, "segregated": segregated}


def _fastest(kappa: float, probe: float) -> dict[str, Any]:
    """The alternating mode's largest rate along rho (located on :data:`RATE_GRID`, then
    refined), the densities where it is half that (roots), and the rate at ``probe``."""
    ring = Ring(N=10, tau=TAU, kappa=kappa)

    def rate(rho: float) -> float:
        return ring.growth_rates(float(rho)).max_rate

    grid = np.asarray(RATE_GRID)
    r = np.array([rate(rho) for rho in grid])
    k = int(np.argmax(r))
    peak = minimize_scalar(lambda x: -rate(x), method="bounded", options={"xatol": 1e-10},
                           bounds=(grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]))
    top = -float(peak.fun)
    above = np.flatnonzero(r > top / 2)
    lo, hi = int(above[0]), int(above[-1])
    half = [brentq(lambda x: rate(x) - top / 2, grid[i], grid[j], xtol=1e-12)
            for i, j in ((lo - 1, lo), (hi, hi + 1))]
    return {"kappa": kappa, "fastest": top, "at": float(peak.x), "half_from": float(half[0]),
            "half_to": float(half[1]), "probe": probe, "probe_rate": rate(probe)}


def _ring() -> dict[str, Any]:
    boundary = [{"kappa": k, "rho_star": stability_boundary(TAU, k)} for k in BOUNDARY_KAPPAS]
    return {"tau": TAU, "boundary": boundary,
            "rates": [_fastest(kappa, probe) for kappa, probe in RATE_KAPPAS.items()],
            "grid": [RATE_GRID[0], RATE_GRID[-1], len(RATE_GRID)]}


def measure() -> dict[str, Any]:
    """Every computed table of the page (see the module docstring), JSON-ready, with the
    provenance (package version, methods)."""
    strict = _strictness()
    model = WellMixed(K, T)
    attrs = provenance(model="wellmixed.meanfield; ring.linear", parameters={
        "K": K, "T": T, "tol": STRICT_TOL, "tau": TAU},
        engine="jamming_point (bisection of eq. (2)), WellMixed.mean_field (adaptive, to "
               "settling), end_state / segregated_equilibrium eigenvalues, "
               "ring.stability_boundary (brentq), Ring.growth_rates (linearised eq. (5))")
    return {"provenance": {**attrs, "parameters": json.loads(attrs["parameters"])},
            "strictness": strict, "interface": _interface(model),
            "stability": _stability(model, strict[0]["low"]), "ring": _ring()}


def write(result: Mapping[str, Any], path: str | os.PathLike[str]) -> Path:
    path = Path(path)
    path.write_text(json.dumps(result, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return path


def load(root: str | os.PathLike[str]) -> dict[str, Any]:
    return json.loads((Path(root) / DATA).read_text(encoding="utf-8"))


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines).replace("|  |", "| |").replace("|  |", "| |")


_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def _times_ten(x: float, digits: int = 1) -> str:
    """``1.5 × 10⁻⁹``, ``−3.2 × 10⁻⁷`` (the page's notation)."""
    mant, exp = f"{x:.{digits}e}".split("e")
    return f"{mant.replace('-', '−')} × 10{str(int(exp)).translate(_SUPERSCRIPT)}"


def _minus(text: str) -> str:
    return text.replace("-", "−")


# ---- regions ----------------------------------------------------------------------------------


def strictness_region(root: str | os.PathLike[str]) -> str:
    rows = load(root)["strictness"]
    width = max(r["high"] - r["low"] for r in rows)
    exponent = str(round(math.log10(width))).translate(_SUPERSCRIPT)
    cells = [[r["rule"], f"`WellMixed({r['K']}, {r['T']}).jamming_point()`",
              f"{r['rho_c']:.10f}"] for r in rows]
    return _table(["rule", "computed as", f"ρ_c (bracket width 10{exponent})"], cells) + "\n"


def interface_region(root: str | os.PathLike[str]) -> str:
    def num(x: float) -> str:
        return f"{x:.4f}" if x >= 0.01 else _times_ten(x, 2 if x >= 1e-3 else 1)

    cells = [[f"{r['rho']:g}", r["outcome"], num(r["x"]), num(r["x_pairs"])]
             for r in load(root)["interface"]]
    return _table(["ρ", "end state", "x (patch average)", "x_pairs"], cells) + "\n"


def stability_region(root: str | os.PathLike[str]) -> str:
    data = load(root)
    rho_c = data["strictness"][0]["rho_c"]
    st = data["stability"]
    jammed = {r["rho"]: r for r in st["jammed"]}
    seg = {r["rho"]: r["rate"] for r in st["segregated"]}
    cells = []
    for rho in sorted(set(JAMMED_RHOS) | set(seg)):
        j = jammed.get(rho)
        lam = ratio = ""
        if j is not None and j["rate"] is not None:
            lam, ratio = _minus(f"{j['rate']:.4f}"), f"{j['rate'] ** 2 / (rho_c - rho):.4f}"
        elif j is not None:
            lam = "(segregates)"
        cells.append([f"{rho:g}", lam, ratio, _times_ten(seg[rho]) if rho in seg else ""])
    table = _table(["ρ", "jammed: λ", "λ² / (ρ_c − ρ)", "segregated: slowest eigenvalue"],
                   cells)
    pts = sorted((r for r in st["jammed"] if r["rate"] is not None), key=lambda r: r["rho"])
    a, b = pts[-2], pts[-1]  # b: the jammed state just below rho_c
    ya, yb = (r["rate"] ** 2 / (rho_c - r["rho"]) for r in (a, b))
    at_zero = yb - (ya - yb) / (abs(a["rate"]) - abs(b["rate"])) * abs(b["rate"])
    text = (f"λ vanishes like √(ρ_c − ρ): λ²/(ρ_c − ρ) falls to {yb:.5f} at ρ_c − ρ = "
            f"{_times_ten(rho_c - b['rho'], 0)} and, extrapolated linearly in |λ| from the two "
            f"points nearest ρ_c, to {at_zero:.4f} at ρ_c.")
    return table + "\n\n" + text + "\n"


def boundary_region(root: str | os.PathLike[str]) -> str:
    ring = load(root)["ring"]
    tau = ring["tau"]
    cells = [[f"{r['kappa']:g}", f"{r['rho_star']:.5f}",
              f"{(r['rho_star'] - (1 - 2 * tau)) / r['kappa']:.2f}",
              f"{math.log(2 / r['kappa']) / 2:.2f}"] for r in ring["boundary"]]
    return _table(["κ", "ρ*", "(ρ* − (1 − 2τ))/κ", "ln(2/κ)/2"], cells) + "\n"


def rates_region(root: str | os.PathLike[str]) -> str:
    ring = load(root)["ring"]

    def rate(x: float) -> str:
        return f"{x:.2g}" if x < 1 else f"{x:.2g}" if x >= 10 else f"{x:.1f}"

    cells = [[f"{r['kappa']:g}", f"{rate(r['fastest'])} at ρ = {r['at']:.3f}",
              f"{r['half_from']:.3f} < ρ < {r['half_to']:.3f}",
              f"{r['probe_rate']:.2g} at ρ = {r['probe']:g}"] for r in ring["rates"]]
    return _table(["κ", "fastest rate", "above half of it for", "further down"], cells) + "\n"
