"""Model A beyond the paper's rule (docs/rules.md): the studies behind the findings page.

Each study is computed from the mean field, eq. (2), through the package's own functions, and
drawn in a second step: ``compute(study, **settings) -> Dataset`` (settings and version in the
attrs); :func:`schelling.figures.variants.draw` draws it. The studies (K = 9 unless given):

- ``"asymmetric"``: rho_c for the tolerance pairs (T_A, T_B) (bisection to ``tol``) and
  x_inf(rho) for each;
- ``"phi"``: rho_c against the fraction phi of A agents, threshold T;
- ``"push"``: rho_c(T) with push moves (only unhappy agents leave) beside the paper's rule, and
  x_inf(rho) for both at ``T``;
- ``"thaw"``: logit moves at temperature tau from the well-mixed start at ``rho_thaw`` (below
  rho_c): the time until the city segregates (x < 0.05), against 1/tau, and the fit of
  ``log t = a + c / tau`` over ``tau <= fit_below``;
- ``"temperature"``: x_inf(rho) of logit moves at several temperatures, at equilibrium, beside
  the threshold rule (tau = 0).

Not one of the paper's figures (not in :data:`schelling.figures.FIGURES`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import xarray as xr

from .. import rules
from ..errors import SchellingError
from ..progress import bar
from ..results import provenance
from ..wellmixed import WellMixed
from ..wellmixed.jamming import jamming_point, x_inf_curve
from ..wellmixed.meanfield import DECIDED_X, integrate

STUDIES: tuple[str, ...] = ("asymmetric", "phi", "push", "thaw", "temperature")
#: the rho grid of the x_inf(rho) curves
RHO_GRID = tuple(np.round(np.concatenate([np.arange(0.01, 0.2, 0.01),
                                          np.arange(0.2, 0.61, 0.05)]), 4).tolist())


def _rho_c(model: WellMixed, tol: float) -> tuple[float, float, float, str]:
    """(rho_c, bracket low, bracket high, note) by bisection; NaN without a transition."""
    jp = jamming_point(model, tol=tol, eigen=False, progress=False)
    if not jp.has_transition:
        return math.nan, math.nan, math.nan, jp.note
    lo, hi = jp.bracket
    return jp.rho_c, lo, hi, ""


def _attrs(study: str, **settings: Any) -> dict[str, Any]:
    return provenance(model="wellmixed.meanfield", parameters=settings, engine="adaptive",
                      study=study)


def _asymmetric(K: int, pairs: Sequence[Sequence[int]], tol: float, rho: Sequence[float],
                progress: bool | None) -> xr.Dataset:
    labels, rc, lo, hi, curves = [], [], [], [], []
    with bar(total=len(pairs), desc="rho_c(T_A, T_B)", enabled=progress, unit="pair") as pb:
        for T_A, T_B in pairs:
            model = WellMixed(K, rule=rules.threshold(T_A, T_B))
            r, a, b, _ = _rho_c(model, tol)
            labels.append(f"({T_A}, {T_B})")
            rc.append(r)
            lo.append(a)
            hi.append(b)
            curves.append(x_inf_curve(model, rho, progress=False)["x_inf"].values)
            pb.update(1)
    pairs_arr = np.array(pairs, dtype=int)
    return xr.Dataset(
        {"rho_c": ("pair", rc), "rho_c_low": ("pair", lo), "rho_c_high": ("pair", hi),
         "x_inf": (("pair", "rho"), np.array(curves))},
        coords={"pair": labels, "T_A": ("pair", pairs_arr[:, 0]),
                "T_B": ("pair", pairs_arr[:, 1]), "rho": list(rho)},
        attrs=_attrs("asymmetric", K=K, pairs=[list(p) for p in pairs], tol=tol))


def _phi(K: int, T: int, phis: Sequence[float], tol: float, progress: bool | None) -> xr.Dataset:
    rc, lo, hi = [], [], []
    with bar(total=len(phis), desc="rho_c(phi)", enabled=progress, unit="phi") as pb:
        for phi in phis:
            r, a, b, _ = _rho_c(WellMixed(K, T, phi=phi), tol)
            rc.append(r)
            lo.append(a)
            hi.append(b)
            pb.update(1)
    return xr.Dataset({"rho_c": ("phi", rc), "rho_c_low": ("phi", lo),
                       "rho_c_high": ("phi", hi)}, coords={"phi": list(phis)},
                      attrs=_attrs("phi", K=K, T=T, tol=tol))


def _push(K: int, Ts: Sequence[int], T: int, tol: float, rho: Sequence[float],
          progress: bool | None) -> xr.Dataset:
    rules_of = {"paper": rules.threshold, "push": lambda t: rules.push(rules.threshold(t))}
    out: dict[str, list] = {f"{k}_{q}": [] for k in rules_of for q in ("rho_c", "low", "high")}
    with bar(total=2 * len(Ts), desc="rho_c(T), push", enabled=progress, unit="point") as pb:
        for t in Ts:
            for name, make in rules_of.items():
                r, a, b, _ = _rho_c(WellMixed(K, rule=make(t)), tol)
                out[f"{name}_rho_c"].append(r)
                out[f"{name}_low"].append(a)
                out[f"{name}_high"].append(b)
                pb.update(1)
    curves = {name: x_inf_curve(WellMixed(K, rule=make(T)), rho, progress=False)["x_inf"].values
              for name, make in rules_of.items()}
    data = {k: ("T", v) for k, v in out.items()}
    data.update({f"{name}_x_inf": ("rho", v) for name, v in curves.items()})
    return xr.Dataset(data, coords={"T": list(Ts), "rho": list(rho)},
                      attrs=_attrs("push", K=K, T_curves=T, tol=tol))


def _thaw(K: int, T: int, rho: float, temperatures: Sequence[float], t_limit: float,
          fit_below: float, progress: bool | None) -> xr.Dataset:
    t_seg, steps = [], []
    with bar(total=len(temperatures), desc="thawing time", enabled=progress, unit="tau") as pb:
        for tau in temperatures:
            tr = integrate(WellMixed(K, rule=rules.logit(tau, T)), rho, record=False,
                           t_limit=t_limit, stop_when_segregated=True)
            t_seg.append(tr.t_settle if tr.outcome == "segregated" else math.nan)
            steps.append(tr.steps)
            pb.update(1)
    inv = 1.0 / np.asarray(temperatures, dtype=float)
    ok = np.isfinite(t_seg) & (np.asarray(temperatures) <= fit_below)  # the Arrhenius end
    slope, intercept = (np.polyfit(inv[ok], np.log(np.asarray(t_seg)[ok]), 1) if ok.sum() >= 2
                        else (math.nan, math.nan))
    return xr.Dataset({"t_segregate": ("temperature", t_seg), "steps": ("temperature", steps)},
                      coords={"temperature": list(temperatures)},
                      attrs={**_attrs("thaw", K=K, T=T, rho=rho, t_limit=t_limit,
                                      decided_x=DECIDED_X, fit_below=fit_below),
                             "fit_slope": float(slope), "fit_intercept": float(intercept)})


def _temperature(K: int, T: int, temperatures: Sequence[float], rho: Sequence[float],
                 progress: bool | None) -> xr.Dataset:
    x, outcome = [], []
    with bar(total=len(temperatures), desc="x_inf(rho), logit", enabled=progress,
             unit="tau") as pb:
        for tau in temperatures:
            model = WellMixed(K, T) if tau == 0 else WellMixed(K, rule=rules.logit(tau, T))
            ds = x_inf_curve(model, rho, progress=False)
            x.append(ds["x_inf"].values)
            outcome.append(ds["outcome"].values)
            pb.update(1)
    return xr.Dataset({"x_inf": (("temperature", "rho"), np.array(x)),
                       "outcome": (("temperature", "rho"), np.array(outcome, dtype=str))},
                      coords={"temperature": list(temperatures), "rho": list(rho)},
                      attrs=_attrs("temperature", K=K, T=T))


def compute(study: str, *, K: int = 9, T: int = 3, tol: float = 1e-8,
            pairs: Sequence[Sequence[int]] = ((3, 3), (3, 2), (3, 4), (2, 4)),
            phis: Sequence[float] = (0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5),
            Ts: Sequence[int] = (1, 2, 3, 4), rho: Sequence[float] = RHO_GRID,
            rho_thaw: float = 0.05,
            thaw_temperatures: Sequence[float] = (0.2, 0.15, 0.1, 0.08, 0.07, 0.06, 0.05,
                                                  0.045, 0.04),
            temperatures: Sequence[float] = (0.0, 0.1, 0.2, 0.3, 0.5, 1.0),
            t_limit: float = 1e8, fit_below: float = 0.08,
            progress: bool | None = None) -> xr.Dataset:
    """The data of one study (see the module docstring); every number from eq. (2)."""
    if study == "asymmetric":
        return _asymmetric(K, pairs, tol, rho, progress)
    if study == "phi":
        return _phi(K, T, phis, tol, progress)
    if study == "push":
        return _push(K, Ts, T, tol, rho, progress)
    if study == "thaw":
        return _thaw(K, T, rho_thaw, thaw_temperatures, t_limit, fit_below, progress)
    if study == "temperature":
        return _temperature(K, T, temperatures, rho, progress)
    raise SchellingError(f"no study {study!r}; the studies are {', '.join(STUDIES)}")


def json_param(ds: xr.Dataset, key: str) -> Any:
    """A setting of the study, from the provenance."""
    return json.loads(ds.attrs["parameters"])[key]


# ---- the page's tables: rho_c brackets of every variant, shipped as JSON ---------------------
#: The shipped brackets (docs/data/rule-variants.json), under the repository's root.
DATA = "docs/data/rule-variants.json"
#: The cases of the page's tables: (T_A, T_B) pairs, fractions phi, and T for push moves.
PAIRS: tuple[tuple[int, int], ...] = ((3, 3), (3, 2), (3, 4), (2, 4))
PHIS: tuple[float, ...] = (0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5)
PUSH_TS: tuple[int, ...] = (1, 2, 3, 4)
#: Where the page quotes x_inf: each tolerance pair at rho = 0.6; the paper's rule and push
#: moves (T = 3) on the jammed side of the grid and at 0.35 and 0.6.
ASYMMETRIC_X_RHOS: tuple[float, ...] = (0.6,)
PUSH_X_RHOS: tuple[float, ...] = (*(r for r in RHO_GRID if r < 0.079), 0.35, 0.6)


def _bracket_row(model: WellMixed, tol: float, **labels: Any) -> dict[str, Any]:
    """One jamming point of eq. (2) by :func:`jamming_point` (its bracket: the last jammed and
    the first segregated rho actually integrated), with the rule it ran."""
    jp = jamming_point(model, tol=tol, eigen=False, progress=False)
    lo, hi = jp.bracket if jp.has_transition else (math.nan, math.nan)
    return {**labels, "has_transition": bool(jp.has_transition), "rho_c": jp.rho_c,
            "low": lo, "high": hi, "integrations": jp.integrations, "method": jp.method,
            "strategy": jp.strategy, "rule": jp.rule, "phi": jp.phi, "note": jp.note}


def thaw_rows(ds: xr.Dataset) -> dict[str, Any]:
    """The thawing times of :func:`compute` ``("thaw")`` as JSON-ready rows, with the study's
    settings and its fit log t = a + c / tau."""
    return {"settings": json.loads(ds.attrs["parameters"]),
            "fit_slope": float(ds.attrs["fit_slope"]),
            "fit_intercept": float(ds.attrs["fit_intercept"]),
            "rows": [{"tau": float(tau), "t_segregate": float(t), "steps": int(n)}
                     for tau, t, n in zip(ds["temperature"].values, ds["t_segregate"].values,
                                          ds["steps"].values, strict=True)]}


def _x_inf_rows(K: int, T: int, pairs: Sequence[Sequence[int]]) -> list[dict[str, Any]]:
    """x_inf (:func:`x_inf_curve`) where the page quotes it: every pair at
    :data:`ASYMMETRIC_X_RHOS`, the paper's rule and push moves at threshold T at
    :data:`PUSH_X_RHOS`."""
    cases = [({"table": "asymmetric", "T_A": a, "T_B": b},
              WellMixed(K, rule=rules.threshold(a, b)), ASYMMETRIC_X_RHOS) for a, b in pairs]
    cases += [({"table": "push", "T": T, "moves": name}, WellMixed(K, rule=rule), PUSH_X_RHOS)
              for name, rule in (("paper", rules.threshold(T)),
                                 ("push", rules.push(rules.threshold(T))))]
    out = []
    for labels, model, rhos in cases:
        ds = x_inf_curve(model, list(rhos), progress=False)
        out += [{**labels, "rho": float(r), "x_inf": float(x), "outcome": str(o)}
                for r, x, o in zip(ds["rho"].values, ds["x_inf"].values, ds["outcome"].values,
                                   strict=True)]
    return out


def page_data(*, K: int = 9, T: int = 3, tol: float = 1e-8,
              pairs: Sequence[Sequence[int]] = PAIRS, phis: Sequence[float] = PHIS,
              Ts: Sequence[int] = PUSH_TS, x_inf: bool = True, thaw: bool = True,
              progress: bool | None = None) -> dict[str, Any]:
    """The numbers of the page's tables, every one from eq. (2) from the well-mixed start:
    the rho_c brackets (bisection to width ``tol``) of asymmetric tolerances (T_A, T_B), of
    unequal groups phi at threshold T, and of push moves beside the paper's rule for each T
    of ``Ts``; (``x_inf``) x_inf where the page quotes it (:func:`_x_inf_rows`); and
    (``thaw``) the thawing times of logit moves (:func:`compute` ``"thaw"``,
    its defaults). A dict with the provenance (version, method, tol) and one entry per
    table (JSON-ready)."""
    cases: list[tuple[str, WellMixed, dict[str, Any]]] = []
    cases += [("asymmetric", WellMixed(K, rule=rules.threshold(a, b)), {"T_A": a, "T_B": b})
              for a, b in pairs]
    cases += [("phi", WellMixed(K, T, phi=p), {"phi": p}) for p in phis]
    cases += [("push", WellMixed(K, rule=make(t)), {"T": t, "moves": name})
              for t in Ts for name, make in (("paper", rules.threshold),
                                             ("push", lambda t: rules.push(rules.threshold(t))))]
    out: dict[str, Any] = {"asymmetric": [], "phi": [], "push": []}
    with bar(total=len(cases), desc="rho_c of the rule variants", enabled=progress,
             unit="point") as pb:
        for table, model, labels in cases:
            out[table].append(_bracket_row(model, tol, **labels))
            pb.update(1)
    if x_inf:
        out["x_inf"] = _x_inf_rows(K, T, pairs)
    if thaw:
        out["thaw"] = thaw_rows(compute("thaw", K=K, T=T, progress=progress))
    rows = [r for key in ("asymmetric", "phi", "push") for r in out[key]]
    methods = ", ".join(sorted({r["method"] for r in rows}))
    strategies = ", ".join(sorted({r["strategy"] for r in rows}))
    attrs = provenance(model="wellmixed.meanfield", parameters={"K": K, "T": T, "tol": tol},
                       engine=f"jamming_point (method {methods}, strategy {strategies}) and "
                              "meanfield.integrate, eq. (2) from the well-mixed start")
    return {"provenance": {**attrs, "parameters": json.loads(attrs["parameters"])}, **out}


def write(result: dict[str, Any], path: str) -> str:
    """Save :func:`page_data` as JSON (sorted keys, readable)."""
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(result, fh, indent=1, sort_keys=True)
        fh.write("\n")
    return path
