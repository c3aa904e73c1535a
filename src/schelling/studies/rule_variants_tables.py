"""The tables of the move-rules page (docs/rules.md), made from the shipped data when the docs
build (``docs/_ext/generated.py``).

The data, ``docs/data/rule-variants.json``, is :func:`schelling.studies.rule_variants.page_data`
(every number from eq. (2) from the well-mixed start: the rho_c brackets of
:func:`~schelling.wellmixed.jamming.jamming_point`, x_inf where the page quotes it, and the
thawing times of logit moves). Each ``*_region(root)`` reads it under the repository's
``root`` and returns the Markdown of one region.
"""

from __future__ import annotations

import itertools
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .rule_variants import DATA


def load(root: str | os.PathLike[str]) -> dict[str, Any]:
    return json.loads((Path(root) / DATA).read_text(encoding="utf-8"))


def _row(cells: Sequence[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    return "\n".join([_row(header), "|" + "---|" * len(header), *(_row(r) for r in rows)])


def _bracket(r: Mapping[str, Any]) -> str:
    return f"[{r['low']:.9f}, {r['high']:.9f}]"


def _sci(x: float, digits: int = 0) -> str:
    """``2e-12``, ``3.03e3``: the page's short scientific notation."""
    mant, exp = f"{x:.{digits}e}".split("e")
    return f"{mant}e{int(exp)}"


def _symmetric(data: Mapping[str, Any]) -> dict[int, float]:
    """rho_c of the paper's rule at each T (the push table's left column)."""
    return {r["T"]: r["rho_c"] for r in data["push"] if r["moves"] == "paper"}


def _paper(data: Mapping[str, Any]) -> float:
    return next(r["rho_c"] for r in data["asymmetric"] if r["T_A"] == r["T_B"] == 3)


def _x_inf(data: Mapping[str, Any], rho: float, **labels: Any) -> float:
    return next(r["x_inf"] for r in data["x_inf"]
                if math.isclose(r["rho"], rho) and all(r.get(k) == v for k, v in labels.items()))


# ---- asymmetric tolerances --------------------------------------------------------------------


def asymmetric_region(root: str | os.PathLike[str]) -> str:
    """rho_c of each (T_A, T_B), where it lies against the symmetric rules, and x_inf at
    rho = 0.6."""
    data = load(root)
    rows = data["asymmetric"]
    cells = [[f"({r['T_A']}, {r['T_B']})" + (", the paper" if r["T_A"] == r["T_B"] == 3 else ""),
              f"{r['rho_c']:.8f}", _bracket(r)] for r in rows]
    sym, paper = _symmetric(data), _paper(data)
    between, parts = True, []
    for r in rows:
        a, b = r["T_A"], r["T_B"]
        if a == b or a not in sym or b not in sym:
            continue
        lo, hi = sorted((sym[a], sym[b]))
        between &= lo < r["rho_c"] < hi
        ratio = r["rho_c"] / paper
        how = (f"at {ratio:.2g} times the paper's" if abs(ratio - 1) > 0.25 else
               f"{100 * abs(ratio - 1):.0f} % {'below' if ratio < 1 else 'above'} the paper's")
        parts.append(f"({a}, {b}) {how}, between T = {a} ({sym[a]:.4f}) and T = {b} "
                     f"({sym[b]:.4f})")
    text = ("Every pair has a jamming transition" if all(r["has_transition"] for r in rows)
            else "Not every pair has a jamming transition")
    text += (", and it lies between those of the two symmetric models it mixes: " if between
             else "; where it lies against the symmetric models it mixes: ") + "; ".join(parts)
    xs = [(f"({r['T_A']}, {r['T_B']})", _x_inf(data, 0.6, table="asymmetric", T_A=r["T_A"],
                                                 T_B=r["T_B"])) for r in rows]
    xs.sort(key=lambda p: p[1])
    text += (". x_inf at rho = 0.6: " + ", ".join(f"{x:.2f} for {label}" for label, x in xs)
             + ".")
    return _table(["(T_A, T_B)", "rho_c", "bracket"], cells) + "\n\n" + text + "\n"


# ---- unequal groups ---------------------------------------------------------------------------


def phi_region(root: str | os.PathLike[str]) -> str:
    """rho_c against phi, and its fall away from phi = 1/2."""
    data = load(root)
    rows = sorted(data["phi"], key=lambda r: r["phi"])
    cells = [[f"{r['phi']:.2f}" + (", the paper" if r["phi"] == 0.5 else ""),
              f"{r['rho_c']:.8f}", _bracket(r)] for r in rows]
    by = {r["phi"]: r["rho_c"] for r in rows}
    top = by[0.5]
    rising = all(a["rho_c"] < b["rho_c"] for a, b in itertools.pairwise(rows))
    d1, d2 = top - by[0.45], top - by[0.4]
    text = (f"rho_c {'rises with phi up to' if rising else 'is not monotonic in phi below'} "
            f"phi = 1/2. Near phi = 1/2 it falls as {top:.4f} - {d1 / 0.05 ** 2:.2f} "
            f"(phi - 1/2)^2: the drops at phi = 0.45 and 0.40, {d1:.4f} and {d2:.4f}, are in "
            f"the ratio 1 : {d2 / d1:.1f}. At phi = {rows[0]['phi']:g} it is "
            f"{100 * rows[0]['rho_c'] / top:.0f} % of the paper's value.")
    return _table(["phi", "rho_c", "bracket"], cells) + "\n\n" + text + "\n"


# ---- noisy (logit) moves: the thawing time ----------------------------------------------------


def thaw_region(root: str | os.PathLike[str]) -> str:
    """The time to segregate against tau, the local slopes of log t against 1/tau, the fit,
    and the time the law gives at tau = 0.02."""
    thaw = load(root)["thaw"]
    rows = sorted(thaw["rows"], key=lambda r: -r["tau"])
    table = _table(["tau", *(f"{r['tau']:g}" for r in rows)],
                   [["time to segregate", *(_sci(r["t_segregate"], 2) for r in rows)]])
    a, b = rows[-2], rows[-1]
    slope = ((math.log(b["t_segregate"]) - math.log(a["t_segregate"]))
             / (1 / b["tau"] - 1 / a["tau"]))
    c = 0.5
    far = b["t_segregate"] * math.exp(c * (1 / 0.02 - 1 / b["tau"]))
    text = (f"The local slope of log t against 1/tau is {slope:.3f} between tau = {a['tau']:g} "
            f"and {b['tau']:g} ({thaw['fit_slope']:.3f} in a fit over tau <= "
            f"{thaw['settings']['fit_below']:g}). Carried on from tau = {b['tau']:g} with c = "
            f"1/2, the law gives ~{_sci(far)} time units at tau = 0.02.")
    return table + "\n\n" + text + "\n"


# ---- push moves -------------------------------------------------------------------------------


def push_region(root: str | os.PathLike[str]) -> str:
    """rho_c of the paper's rule and of push moves at each T, how far their brackets differ,
    and x_inf of both at T = 3."""
    data = load(root)
    by = {(r["T"], r["moves"]): r for r in data["push"]}
    Ts = sorted({r["T"] for r in data["push"]})
    cells, shift = [], 0.0
    for T in Ts:
        p, q = by[(T, "paper")], by[(T, "push")]
        same = _bracket(p) == _bracket(q)
        cells.append([f"{T}", f"{p['rho_c']:.8f}", f"{q['rho_c']:.8f}",
                      _bracket(p) if same else f"{_bracket(p)}; {_bracket(q)}"])
        shift = max(shift, abs(p["low"] - q["low"]), abs(p["high"] - q["high"]))
    width = max(r["high"] - r["low"] for r in data["push"])
    agree = all(max(by[(T, "paper")]["low"], by[(T, "push")]["low"])
                < min(by[(T, "paper")]["high"], by[(T, "push")]["high"]) for T in Ts)
    text = (f"For T = {Ts[0]} ... {Ts[-1]} the brackets of the two rules "
            + ("overlap" if agree else "do not all overlap")
            + f": their ends lie within {_sci(shift)} of each other, against a width of "
              f"{_sci(width)} (the search places its runs from each rule's own trajectories, "
              f"so the ends differ slightly).")
    T = next(r["T"] for r in data["x_inf"] if r["table"] == "push")
    rc = by[(T, "paper")]["rho_c"]
    below = [(r["rho"], r["x_inf"]) for r in data["x_inf"]
             if r["table"] == "push" and r["moves"] == "paper" and r["rho"] < rc]
    diff = max(abs(x - _x_inf(data, rho, table="push", moves="push")) for rho, x in below)
    far = [(rho, _x_inf(data, rho, table="push", moves="push"),
            _x_inf(data, rho, table="push", moves="paper")) for rho in (0.35, 0.6)]
    text += (f" Below rho_c the jammed states agree as well (at T = {T}, x_inf equal within "
             f"{_sci(diff)} on the grid rho = {below[0][0]:g} ... {below[-1][0]:g}). Above "
             f"rho_c push moves freeze more segregated: x_inf = "
             + ", ".join(f"{_short(a)} against {_short(b)} at rho = {rho:g}"
                         for rho, a, b in far) + ".")
    header = ["T", "rho_c, paper's rule", "rho_c, push moves", "bracket (both)"]
    return _table(header, cells) + "\n\n" + text + "\n"


def _short(x: float) -> str:
    """Two significant digits: 0.00012, 0.034, 0.15."""
    return f"{float(f'{x:.2g}'):g}" if x >= 1e-4 else _sci(x, 1)
