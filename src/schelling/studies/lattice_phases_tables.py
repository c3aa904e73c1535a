"""The tables of the lattice phase-diagram page (docs/lattice-phases.md), made from the
shipped data when the docs build (``docs/_ext/generated.py``).

Each ``*_region(root)`` reads a file under the repository's ``root`` and returns the
Markdown of one generated region:

- :func:`t_f_region`, :func:`rho_f_region`: Gauvin et al.'s T_f beside ours (the comparison
  that :func:`schelling.studies.lattice_phases.compare_with_gauvin` stored in the diagram,
  ``docs/images/lattice-phases-gauvin.nc``, with the check at their 100 runs) and the same
  line along rho (``rho_f``, :func:`~schelling.studies.lattice_phases.density_crossings`);
- :func:`t_s_line_region`, :func:`t_f_nature_region`, :func:`t_s_nature_region`: where T_s
  lies against theirs, and whether each line is abrupt or continuous (the diagram's
  :func:`~schelling.studies.lattice_phases.transitions`);
- :func:`s_long_region`: <s> at T = 5/7 and 3/4, the diagram's runs beside runs 15 times
  longer (``docs/data/lattice-phases-long-s.json``, made by :func:`measure_long_s`);
- :func:`twin_region`, :func:`geometry_region`: rho_c(L) of the twin lattice, its
  extrapolation, and the neighbourhood-graph control
  (:func:`schelling.studies.lattice_jamming.twin_jamming`, ``docs/images/lattice-phases-twin.nc``).
"""

from __future__ import annotations

import itertools
import json
import math
import os
from collections.abc import Mapping, Sequence
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from .lattice_phases import (
    GAUVIN,
    GAUVIN_FIG3_S,
    GAUVIN_T_F,
    GAUVIN_T_S,
    NOT_FROZEN_LEVEL,
    distinct_tolerances,
    phase_diagram,
    tolerance_label,
    wilson_interval,
)

DIAGRAM = Path("docs/images/lattice-phases-gauvin.nc")
TWIN = Path("docs/images/lattice-phases-twin.nc")
LONG_S = Path("docs/data/lattice-phases-long-s.json")
#: Their <s> at T = 3/4 in their Fig. 3, read off the figure (the range over their densities).
GAUVIN_FIG3_S_3_4: tuple[float, float] = (0.03, 0.09)
#: The long runs: the densities of their Fig. 3, either side of their T_s, 5 runs a point,
#: 15 times the diagram's run length.
LONG = GAUVIN.with_(rhos=tuple(GAUVIN_FIG3_S), tolerances=GAUVIN_T_S, replicates=5,
                    t_max=30000.0, record_every=300.0, check_replicates=0)
#: "reaches their value": within this many of our standard errors.
REACH_SE = 2.0


def _open(root: str | os.PathLike[str], path: Path) -> xr.Dataset:
    with xr.open_dataset(Path(root) / path) as ds:
        return ds.load()


def _percent(rhos: Sequence[float]) -> str:
    """``4, 14, 20 and 40%``."""
    words = [f"{100 * r:g}" for r in rhos]
    text = words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]
    return text + "%"


def _row(cells: Sequence[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    return [_row(header), "|" + "---|" * len(header), *(_row(r) for r in rows)]


# ---- T_f, theirs beside ours -------------------------------------------------------------------


def _fraction_cell(T: str, k: int, n: int) -> str:
    lo, hi = wilson_interval(k, n)
    return f"{T}: {k}/{n} [{float(lo):.2f}, {float(hi):.2f}]"


def t_f_rows(ds: xr.Dataset) -> list[dict[str, Any]]:
    """One row per density of their Table 1: theirs, ours (20 runs, and 100 where checked),
    the non-frozen runs at the tolerance just below theirs (100 where checked, else the
    diagram's), the verdict of :func:`~schelling.studies.lattice_phases.compare_with_gauvin`,
    and by how many distinct tolerances ours lies below theirs."""
    Ts = [str(t) for t in distinct_tolerances(8)]
    out = []
    for row in json.loads(ds.attrs["comparison"]):
        if row["line"] != "T_f":
            continue
        theirs = Fraction(row["theirs"])
        below = max((t for t in Ts if Fraction(t) < theirs), key=Fraction, default=None)
        checked = {p["T"]: p for p in row.get("checked", [])}
        if below in checked:
            p = checked[below]
            k, n = round(p["moving"] * p["runs"]), int(p["runs"])
        else:
            i = int(np.flatnonzero(np.isclose(ds["rho"].values, row["rho"]))[0])
            j = int(np.flatnonzero(np.isclose(ds["T"].values, float(Fraction(below))))[0])
            n = int(ds["n_runs"].values[i, j])
            k = n - int(ds["n_frozen"].values[i, j])
        ours = row.get("ours_checked", row["ours"])
        out.append({"rho": row["rho"], "theirs": row["theirs"], "ours_20": row["ours"],
                    "ours_100": row.get("ours_checked"), "below": below, "moving": k,
                    "runs": n, "agree": bool(row["agree"]), "ours": ours,
                    "steps_below": Ts.index(row["theirs"]) - Ts.index(ours)
                    if ours in Ts else None})
    return out


def t_f_table(rows: Sequence[Mapping[str, Any]]) -> str:
    cells = []
    for r in rows:
        agree = ("no" if not r["agree"] else "yes" if r["ours"] == r["theirs"]
                 else "yes, within our errors")
        cells.append([f"{r['rho']:.2f}", r["theirs"], r["ours_20"], r["ours_100"] or "",
                      _fraction_cell(r["below"], r["moving"], r["runs"]), agree])
    header = ["rho", "theirs", "ours, 20 runs", "ours, 100 runs",
              "not frozen at the tolerance below theirs", "agree"]
    return "\n".join(_table(header, cells)).replace("|  |", "| |") + "\n"


def t_f_sentence(rows: Sequence[Mapping[str, Any]]) -> str:
    """Where ours and theirs differ, by how much and how firmly."""
    differ = [r for r in rows if not r["agree"]]
    if not differ:
        return "Our T_f agrees with theirs at every density of their Table 1.\n"
    steps = sorted({r["steps_below"] for r in differ})
    how = ("one step below theirs" if steps == [1] else
           f"below theirs by {', '.join(map(str, steps))} steps" if min(steps) > 0 else
           "different from theirs")
    runs = sorted({r["runs"] for r in differ})
    froze = max(r["runs"] - r["moving"] for r in differ)
    text = (f"Where we differ, at {_percent([r['rho'] for r in differ])}, ours is {how}"
            + (" (our cities freeze less)" if min(steps) > 0 else "") + ". ")
    if froze == 0 and len(runs) == 1:
        p = NOT_FROZEN_LEVEL ** runs[0]
        text += (f"With their number of runs none of our {runs[0]} runs froze at the tolerance "
                 f"below theirs, so their value is excluded for our rule there (if "
                 f"{100 * (1 - NOT_FROZEN_LEVEL):g}% froze, 0 of {runs[0]} would have "
                 f"probability {p:.3f}).")
    else:
        text += (f"At the tolerance below theirs at most {froze} of our runs froze there, "
                 f"and their value is excluded by the 95% intervals.")
    return text + "\n"


def t_f_region(root: str | os.PathLike[str]) -> str:
    """The page's T_f comparison: :func:`t_f_table` and :func:`t_f_sentence`."""
    rows = t_f_rows(_open(root, DIAGRAM))
    return t_f_table(rows) + "\n" + t_f_sentence(rows)


# ---- rho_f, the same line along rho -------------------------------------------------------------


def rho_f_region(root: str | os.PathLike[str]) -> str:
    """rho_f(T), where half the runs freeze, at every tolerance where it crosses on the grid
    (decreasing T), as value(error in the last digit)."""
    ds = _open(root, DIAGRAM)
    Ts = np.asarray(ds["T"].values, dtype=float)
    order = [j for j in np.argsort(-Ts) if math.isfinite(float(ds["rho_f"].values[j]))]
    labels = [tolerance_label(Ts[j]) for j in order]
    rho_f = [float(ds["rho_f"].values[j]) for j in order]
    errs = [float(ds["rho_f_err"].values[j]) for j in order]
    values = [f"{v:.3f}({round(1000 * e)})" for v, e in zip(rho_f, errs, strict=True)]
    table = "\n".join(_table(["T", *labels], [["rho_f", *values]]))
    return table + "\n\n" + rho_f_sentence(labels, rho_f) + "\n"


def their_rho_f(T: str) -> tuple[float, float]:
    """Where their Table 1 puts the half-frozen density at tolerance ``T``: between the last of
    its densities where their T_f is above T (frozen there) and the first where it is not
    (inf when no density of theirs is past it)."""
    rhos = sorted(GAUVIN_T_F)
    frozen = [r for r in rhos if Fraction(GAUVIN_T_F[r]) > Fraction(T)]
    free = [r for r in rhos if Fraction(GAUVIN_T_F[r]) <= Fraction(T)]
    return (max(frozen) if frozen else 0.0), (min(free) if free else math.inf)


def rho_f_sentence(labels: Sequence[str], rho_f: Sequence[float]) -> str:
    """Our rho_f against the interval of their densities that holds theirs."""
    inside, below, above = [], [], []
    for T, v in zip(labels, rho_f, strict=True):
        lo, hi = their_rho_f(T)
        (below if v <= lo else above if v > hi else inside).append(T)
    text = (f"Their Table 1 places the same line only within its grid of densities (between "
            f"the last of them where their T_f is above T and the first where it is not): our "
            f"rho_f lies inside that interval at {len(inside)} of these {len(labels)} "
            f"tolerances")
    for part, name in ((below, "below"), (above, "above")):
        text += (f", {name} it at {len(part)} ({', '.join(part)})" if part
                 else f", {name} it at none")
    if below and not above:
        text += "; where we differ, our cities stop freezing at lower densities than theirs"
    return text + "."


# ---- <s> at 5/7 and 3/4: the diagram's runs and runs 15 times longer -----------------------------


def long_s_summary(ds: xr.Dataset) -> dict[str, Any]:
    """The long runs' diagram ``ds`` (:func:`~schelling.studies.lattice_phases.phase_diagram`
    of :data:`LONG`) as a small JSON-ready dict: per point its runs, regimes and <s> +- its
    standard error, with the provenance the diagram recorded."""
    points = []
    for i, rho in enumerate(ds["rho"].values):
        for j, T in enumerate(ds["T"].values):
            points.append({"rho": float(rho), "T": tolerance_label(float(T)),
                           "runs": int(ds["n_runs"].values[i, j]),
                           **{f"n_{r}": int(ds[f"n_{r}"].values[i, j])
                              for r in ("frozen", "segregated", "mixed")},
                           "s_mean": float(ds["s_mean"].values[i, j]),
                           "s_sem": float(ds["s_sem"].values[i, j])})
    prov = {k: ds.attrs[k] for k in ("schelling_version", "model", "created", "seed", "engine")
            if k in ds.attrs}
    prov["parameters"] = json.loads(ds.attrs["parameters"])
    return {"provenance": prov, "points": points}


def measure_long_s(*, seed: int = 2009, out: str | os.PathLike[str] | None = None,
                   workers: int | None = None, progress: bool | None = None) -> dict[str, Any]:
    """Run :data:`LONG` (50 runs of t = 30 000 on Gauvin et al.'s lattice; resumable through
    the sweep folder ``out``) and return :func:`long_s_summary`."""
    return long_s_summary(phase_diagram(LONG, seed=seed, out=out, workers=workers,
                                        progress=progress))


def write_json(result: Mapping[str, Any], path: str | os.PathLike[str]) -> Path:
    path = Path(path)
    path.write_text(json.dumps(result, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return path


def _pm(mean: float, sem: float, digits: int) -> str:
    return f"{mean:.{digits}f} +- {sem:.{digits}f}"


def s_long_region(root: str | os.PathLike[str]) -> str:
    """<s> at T = 5/7 (theirs, the diagram's runs, the long runs) and 3/4 (the long runs) at
    the densities of their Fig. 3, and where the long runs reach their value."""
    diagram = _open(root, DIAGRAM)
    short = {r["rho"]: r for r in json.loads(diagram.attrs["comparison"]) if r["line"] == "T_s"}
    n_short = int(json.loads(diagram.attrs["parameters"])["replicates"])
    data = json.loads((Path(root) / LONG_S).read_text(encoding="utf-8"))
    params = data["provenance"]["parameters"]
    t_short = float(json.loads(diagram.attrs["parameters"])["t_max"])
    lo_T, hi_T = GAUVIN_T_S
    long = {(p["rho"], p["T"]): p for p in data["points"]}
    header = ["rho", f"their <s> at {lo_T}", f"ours, t_max = {t_short:g} ({n_short} runs)",
              f"ours, t_max = {params['t_max']:g} ({params['replicates']} runs)",
              f"ours at {hi_T}, t_max = {params['t_max']:g} (theirs "
              f"{GAUVIN_FIG3_S_3_4[0]:.2f}-{GAUVIN_FIG3_S_3_4[1]:.2f})"]
    cells, reach, below = [], [], []
    for rho, theirs in GAUVIN_FIG3_S.items():
        a, b = long[(rho, lo_T)], long[(rho, hi_T)]
        cells.append([f"{rho:.2f}", f"{theirs:.2f}", _pm(*short[rho]["s_ours_at_5/7"], 2),
                      _pm(a["s_mean"], a["s_sem"], 2), _pm(b["s_mean"], b["s_sem"], 3)])
        gap = (theirs - a["s_mean"]) / a["s_sem"]
        (reach if abs(gap) <= REACH_SE else below).append((rho, gap))
    lines = _table(header, cells)
    ratio = params["t_max"] / t_short
    text = f"Runs {ratio:g} times longer reach their values (within {REACH_SE:g} standard " \
           f"errors)"
    text += f" at {_percent([r for r, _ in reach])}" if reach else " nowhere"
    if below:
        side = "below" if all(g > 0 for _, g in below) else "away from"
        text += (f"; at {_percent([r for r, _ in below])} ours stay {side} theirs (by "
                 f"{' and '.join(f'{abs(g):.0f}' for _, g in below)} standard errors)")
    return "\n".join(lines) + "\n\n" + _regimes_sentence(data["points"], lo_T, hi_T) + " " \
        + text + ".\n"


def _regimes_sentence(points: Sequence[Mapping[str, Any]], lo_T: str, hi_T: str) -> str:
    """Do the long runs keep the regimes either side of T_s (segregated at 5/7, mixed at
    3/4)?"""
    seg = sum(p["n_segregated"] for p in points if p["T"] == lo_T)
    mixed = sum(p["n_mixed"] for p in points if p["T"] == hi_T)
    n_lo = sum(p["runs"] for p in points if p["T"] == lo_T)
    n_hi = sum(p["runs"] for p in points if p["T"] == hi_T)
    if seg == n_lo and mixed == n_hi:
        return (f"The long runs keep the regimes: all {n_lo} are segregated at {lo_T} and all "
                f"{n_hi} mixed at {hi_T}.")
    return (f"In the long runs {seg} of {n_lo} are segregated at {lo_T} and {mixed} of {n_hi} "
            f"mixed at {hi_T}.")


# ---- the twin lattice: rho_c(L) and the neighbourhood graphs ------------------------------------


def twin_region(root: str | os.PathLike[str]) -> str:
    """rho_c(L) on both edges, and the runs left undecided."""
    ds = _open(root, TWIN)
    cells = []
    for L in ds["L"].values:
        row = [f"{int(L)}"]
        for b in ("periodic", "free"):
            p = ds.sel(L=L, boundary=b)
            row += [_pm(float(p["rho_c"]), float(p["rho_c_err"]), 4), f"{float(p['width']):.4f}"]
        row.append(" / ".join(f"{int(ds['n_runs'].sel(L=L, boundary=b))}"
                              for b in ("periodic", "free")))
        cells.append(row)
    header = ["L", "periodic: rho_c", "width w", "free: rho_c", "width w",
              "runs (periodic / free)"]
    return "\n".join(_table(header, cells)) + "\n\n" + _undecided(ds) + "\n"


def twin_fit_region(root: str | os.PathLike[str]) -> str:
    """The joint fit of rho_c(L) in L (:func:`~schelling.studies.lattice_jamming.extrapolate`,
    stored with the data) against Model A's mean field."""
    ds = _open(root, TWIN)
    ext = json.loads(ds.attrs["extrapolation"])
    model_a = float(ds.attrs["model_a_rho_c"])
    points = int(np.isfinite(ds["rho_c"].values).sum())
    scaled = ", the error scaled by its square root" if ext["chi2_dof"] > 1 else ""
    fit = (f"A joint fit rho_c(L) = rho_inf + a_edge L^-b, one rho_inf and one b for both edges "
           f"(weighted least squares, {points} points, {ext['dof']} degrees of freedom, "
           f"chi2/dof = {ext['chi2_dof']:.2f}{scaled}), gives\n\n"
           f"**rho_c(infinity) = {_pm(ext['rho_inf'], ext['rho_inf_err'], 4)}**, "
           f"b = {_pm(ext['b'], ext['b_err'], 2)},\n\n"
           f"against Model A's mean-field {model_a:.4f}: on the lattice, the same rule jams "
           f"with {100 * (ext['rho_inf'] / model_a - 1):.0f}% more vacancies.")
    return fit + "\n"


def _graph_label(graph: str, L: int) -> str:
    return {"blocks": f"blocks (Model A, N = {L * L // 9})", "moore": "Moore",
            "rewired": "rewired Moore", "random": "random 8-regular"}.get(graph, graph)


def _undecided(ds: xr.Dataset) -> str:
    """How many runs were neither frozen nor segregated at t_max (counted as not frozen)."""
    parts = [f"{int(ds['undecided'].sel(L=L, boundary=b))} of "
             f"{int(ds['n_runs'].sel(L=L, boundary=b))} at L = {int(L)}, {b} edges"
             for b in ds["boundary"].values for L in ds["L"].values
             if int(ds["undecided"].sel(L=L, boundary=b))]
    parts += [f"{int(ds['graph_undecided'].values[g])} on the "
              f"{_graph_label(str(ds['graph'].values[g]), int(ds['graph_L'].values[g]))} graph "
              f"at L = {int(ds['graph_L'].values[g])}" for g in range(ds.sizes["geometry"])
              if int(ds["graph_undecided"].values[g])]
    if not parts:
        return "No run was left undecided (neither frozen nor segregated at t_max)."
    return ("Runs left undecided (neither frozen nor segregated at t_max; counted as not "
            "frozen): " + "; ".join(parts) + ".")


_GRAPH_ORDER = {"blocks": 0, "moore": 1, "rewired": 2, "random": 3}


def geometry_rows(ds: xr.Dataset) -> list[dict[str, Any]]:
    rows = [{"graph": str(ds["graph"].values[g]), "L": int(ds["graph_L"].values[g]),
             "rewire": float(ds["rewire"].values[g]), "C": float(ds["clustering"].values[g]),
             "rho_c": float(ds["graph_rho_c"].values[g]),
             "err": float(ds["graph_rho_c_err"].values[g])} for g in range(ds.sizes["geometry"])]
    return sorted(rows, key=lambda r: (_GRAPH_ORDER.get(r["graph"], 9), r["L"], r["rewire"]))


def geometry_region(root: str | os.PathLike[str]) -> str:
    """The same rule on neighbourhood graphs of decreasing clustering C, and what it shows."""
    ds = _open(root, TWIN)
    rows = geometry_rows(ds)
    cells = [[_graph_label(r["graph"], r["L"]), f"{r['rewire']:g}" if r["graph"] == "rewired"
              else "", f"{r['L']}", f"{r['C']:.3f}", _pm(r["rho_c"], r["err"], 4)]
             for r in rows]
    table = "\n".join(_table(["neighbourhoods", "rewired (swaps per edge)", "L", "C", "rho_c"],
                             cells)).replace("|  |", "| |")
    return table + "\n\n" + _geometry_sentence(ds, rows) + "\n"


def _geometry_sentence(ds: xr.Dataset, rows: Sequence[Mapping[str, Any]]) -> str:
    big = max(r["L"] for r in rows)
    at = sorted((r for r in rows if r["L"] == big), key=lambda r: r["C"])
    falls = all(a["rho_c"] > b["rho_c"] for a, b in itertools.pairwise(at))
    pick = {r["graph"]: r for r in at if r["graph"] != "rewired"}
    blocks = [r for r in rows if r["graph"] == "blocks"]
    model_a = float(ds.attrs["model_a_rho_c"])
    text = (f"rho_c {'falls steadily' if falls else 'falls, though not at every step,'} as the "
            f"neighbourhoods close (L = {big}): {pick['random']['rho_c']:.3f} with none "
            f"shared, {pick['moore']['rho_c']:.3f} on the Moore lattice, "
            f"{pick['blocks']['rho_c']:.3f} for closed patches, ")
    shrinking = all(abs(a["rho_c"] - model_a) > abs(b["rho_c"] - model_a)
                    for a, b in itertools.pairwise(blocks))
    text += (f"which {'tends to' if shrinking else 'does not clearly tend to'} Model A's "
             f"mean-field {model_a:.4f} as the number of patches grows ("
             + ", ".join(f"{r['rho_c']:.4f} at N = {r['L'] ** 2 // 9}" for r in blocks) + ").")
    moore = pick["moore"]
    L_near = int(ds["L"].values[np.argmin(np.abs(ds["L"].values - moore["L"]))])
    lat = ds.sel(L=L_near, boundary="periodic")
    diff = abs(moore["rho_c"] - float(lat["rho_c"]))
    within = diff <= 2 * math.hypot(moore["err"], float(lat["rho_c_err"]))
    text += (f" The Moore graph {'reproduces' if within else 'does not reproduce'} the lattice "
             f"engine's rho_c ({_pm(moore['rho_c'], moore['err'], 4)} at L = {moore['L']} "
             f"against {_pm(float(lat['rho_c']), float(lat['rho_c_err']), 4)} at L = {L_near}, "
             f"periodic).")
    return text


# ---- T_s, the segregated -> mixed line, against theirs -----------------------------------------


def t_s_line_region(root: str | os.PathLike[str]) -> str:
    """Where T_s lies at each density (between two scanned tolerances), the runs that break
    the rule below their 5/7-3/4, the agreement with their Fig. 3, and rho_s at 5/7."""
    ds = _open(root, DIAGRAM)
    lo_T, hi_T = GAUVIN_T_S
    labels = [str(v) for v in ds["T_label"].values]
    j_lo, j_hi = labels.index(lo_T), labels.index(hi_T)
    steps = [(float(rho), tolerance_label(b), tolerance_label(a))
             for rho, b, a in zip(ds["rho"].values, ds["T_s_before"].values,
                                  ds["T_s_step"].values, strict=True) if np.isfinite(a)]
    theirs = [i for i, (_, b, a) in enumerate(steps) if (b, a) == (lo_T, hi_T)]
    k = next((n for n in range(len(steps)) if n not in theirs), len(steps))  # first other
    up_to = steps[k - 1][0] if k else None
    exceptions = []
    for i in range(k):
        n = int(ds["n_runs"].values[i, j_lo])
        odd = [(f"{int(ds[f'n_{what}'].values[i, j])} of {n} {what} at {T}")
               for what, j, T in (("mixed", j_lo, lo_T), ("frozen", j_lo, lo_T),
                                  ("segregated", j_hi, hi_T), ("frozen", j_hi, hi_T))
               if int(ds[f"n_{what}"].values[i, j])]
        exceptions += [f"{o} for rho = {steps[i][0]:g}" for o in odd]
    compared = [r for r in json.loads(ds.attrs["comparison"]) if r["line"] == "T_s"]
    agree = sum(bool(r["agree"]) for r in compared)
    text = (f"**The segregated -> mixed line T_s** lies between {lo_T} and {hi_T} at every "
            f"density up to {up_to:g} (every run segregated at {lo_T}, every run mixed at "
            f"{hi_T}" + (", except " + "; ".join(exceptions) if exceptions else "") + "): "
            f"in agreement with theirs at {agree} of the {len(compared)} densities of their "
            f"Fig. 3." if up_to is not None else
            f"**The segregated -> mixed line T_s** is not between {lo_T} and {hi_T} at the "
            f"lowest density.")
    rest: dict[tuple[str, str], list[float]] = {}
    for rho, b, a in steps[k:]:
        rest.setdefault((b, a), []).append(rho)
    if rest:
        text += " Above, it moves down: " + ", ".join(
            f"between {b} and {a} at rho = {' and '.join(f'{r:.2f}' for r in rhos)}"
            for (b, a), rhos in rest.items())
    j = int(np.flatnonzero(np.isclose(ds["T"].values, float(Fraction(lo_T))))[0])
    rho_s, err = float(ds["rho_s"].values[j]), float(ds["rho_s_err"].values[j])
    if math.isfinite(rho_s):
        text += (f" (the mixed fraction at {lo_T} crosses 1/2 at rho_s = "
                 f"{_pm(rho_s, err, 3)})")
    return text + ".\n"


# ---- abrupt or continuous -------------------------------------------------------------------


def _range(values: Sequence[float], digits: int = 2) -> str:
    lo, hi = min(values), max(values)
    return f"{lo:.{digits}f}" if f"{lo:.{digits}f}" == f"{hi:.{digits}f}" else \
        f"{lo:.{digits}f}-{hi:.{digits}f}"


def t_f_nature_region(root: str | os.PathLike[str]) -> str:
    """T_f's nature at every density (:func:`~schelling.studies.lattice_phases.transitions`):
    <s> either side of the step, and the densities where the runs form two populations."""
    ds = _open(root, DIAGRAM)
    Ts = np.asarray(ds["T"].values, dtype=float)
    rows = []
    for i, rho in enumerate(ds["rho"].values):
        if str(ds["T_f_nature"].values[i]) == "none":
            continue
        k = int(np.flatnonzero(np.isclose(Ts, ds["T_f_step"].values[i]))[0])
        rows.append({"rho": float(rho), "nature": str(ds["T_f_nature"].values[i]),
                     "two": bool(ds["T_f_coexistence"].values[i]),
                     "before": float(ds["s_mean"].values[i, k - 1]),
                     "at": float(ds["s_mean"].values[i, k]),
                     "random": float(ds["s_initial"].values[i, k - 1])})
    natures = {r["nature"] for r in rows}
    top = max(r["rho"] for r in rows)
    clean = [r for r in rows if not r["two"]]
    two = [f"{r['rho']:g}" for r in rows if r["two"]]
    if natures != {"abrupt"}:
        return ("**Abrupt or continuous.** T_f is abrupt at rho = "
                + ", ".join(f"{r['rho']:g}" for r in rows if r["nature"] == "abrupt")
                + " and continuous at rho = "
                + ", ".join(f"{r['rho']:g}" for r in rows if r["nature"] != "abrupt") + ".\n")
    text = (f"**Abrupt or continuous.** T_f is abrupt at every density where there is one "
            f"(rho <= {top:.2f}): <s> jumps in one step "
             f"from near its random value (s of the random city "
             f"{_range([r['random'] for r in rows])}; <s> just below T_f "
             f"{_range([r['before'] for r in clean])} where the runs form one population) to "
             f"{_range([r['at'] for r in rows])} at T_f")
    if two:
        text += (f", and where one tolerance holds both kinds of runs (rho = {', '.join(two)})"
                 f" they form two populations of s: coexistence, a discontinuous transition")
    return text + ".\n"


def t_s_nature_region(root: str | os.PathLike[str]) -> str:
    """Where T_s is abrupt (the share of <s>'s fall in its largest step) and where it is
    continuous, with the fall of <s> at rho = 0.30 as an example."""
    ds = _open(root, DIAGRAM)
    rows = [(float(r), str(n), float(j), bool(c)) for r, n, j, c in
            zip(ds["rho"].values, ds["T_s_nature"].values, ds["T_s_jump"].values,
                ds["T_s_coexistence"].values, strict=True) if str(n) != "none"]
    abrupt = [r for r in rows if r[1] == "abrupt"]
    cont = [r for r in rows if r[1] == "continuous"]
    split = max((r[0] for r in abrupt), default=None)
    ordered = split is not None and all(r[0] > split for r in cont)
    if not ordered:
        return ("T_s is abrupt at rho = " + ", ".join(f"{r[0]:g}" for r in abrupt)
                + " and continuous at rho = " + ", ".join(f"{r[0]:g}" for r in cont) + ".\n")
    labels = [str(v) for v in ds["T_label"].values]
    i = int(np.flatnonzero(np.isclose(ds["rho"].values, 0.30))[0])
    shown = ("5/8", "2/3", "5/7", "3/4")
    s = [f"{float(ds['s_mean'].values[i, labels.index(T)]):.2f}" for T in shown]
    text = (f"T_s is abrupt for rho <= {split:.2f} ({_range([100 * r[2] for r in abrupt], 0)}% "
            f"of the fall in one step) and continuous for rho >= {min(r[0] for r in cont):.2f}"
            f": <s> falls over several tolerances (rho = 0.30: {', '.join(s)} at "
            f"{', '.join(shown)})")
    if not any(r[3] for r in rows):
        text += ", and no density shows two populations of runs at T_s"
    return text + ".\n"
