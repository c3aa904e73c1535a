"""The phase diagram of Model A: rho_c over (K, T), beyond the paper.

The paper claims (section II) that K >= 3 and T < K/2 suffice for a jamming
transition. :func:`phase_diagram` computes rho_c for every 3 <= K <= K_max and
1 <= T <= K/2 (the claim's edge T = K/2 included) in parallel worker processes.
Each finished point is appended at once to a JSON-lines store, so an interrupted
run loses nothing and a rerun skips what is done.

The threshold T is the grid's; the rest of the rule may vary: ``rule_options`` are the
options of :func:`schelling.rules.from_options` other than the threshold (``push``,
``temperature``, ``compare``, ``strict``), and ``phi`` the fraction of A agents.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import xarray as xr

from .. import __version__
from .. import rules as _rules
from ..errors import SchellingError
from ..progress import bar
from ..sweep.runners import current_scheduler, map_calls
from ..validation import check_meanfield
from ..wellmixed import WellMixed
from ..wellmixed.jamming import SCAN_GRID, SEARCH_METHOD, jamming_point


def grid(K_max: int, K_min: int = 3) -> list[tuple[int, int]]:
    """All (K, T) with K_min <= K <= K_max and 1 <= T <= K/2."""
    if K_max < K_min:
        raise SchellingError(f"K-max must be at least {K_min}; got {K_max}")
    check_meanfield(K_max)
    return [(K, T) for K in range(K_min, K_max + 1) for T in range(1, K // 2 + 1)]


#: The options of :func:`schelling.rules.from_options` a phase diagram may fix (T is the grid's).
RULE_OPTIONS = ("strict", "temperature", "compare", "push")


def _check_rule_options(rule_options: dict[str, Any] | None) -> dict[str, Any]:
    options = {k: v for k, v in (rule_options or {}).items() if v not in (None, False)}
    bad = sorted(set(options) - set(RULE_OPTIONS))
    if bad:
        raise SchellingError(f"a phase diagram over (K, T) takes the rule options "
                             f"{', '.join(RULE_OPTIONS)}; not {', '.join(bad)} (T is the grid's, "
                             f"and a share or per-type thresholds do not vary with T)")
    return options


def model_at(K: int, T: int, rule_options: dict[str, Any] | None = None,
             phi: float = _rules.DEFAULT_PHI) -> WellMixed:
    """The model of the grid point (K, T): the paper's ``WellMixed(K, T)`` unless rule options
    or phi say otherwise."""
    options = _check_rule_options(rule_options)
    if not options and phi == _rules.DEFAULT_PHI:
        return WellMixed(K, T)
    return WellMixed(K, rule=_rules.from_options(T=T, **options), phi=phi)


def _point(K: int, T: int, tol: float, method: str, dt: float,
           rule_options: dict[str, Any] | None = None, phi: float = _rules.DEFAULT_PHI
           ) -> dict[str, Any]:
    variant = {} if not rule_options and phi == _rules.DEFAULT_PHI else {
        "rule_options": rule_options or {}, "phi": phi}
    try:
        jp = jamming_point(model_at(K, T, rule_options, phi), tol=tol, method=method, dt=dt,
                           eigen=False, progress=False)
    except SchellingError as err:  # kept out of the store: a rerun tries again
        return {"K": K, "T": T, "rho_c": None, "has_transition": None, "error": str(err),
                "tol": tol, "method": method, **variant}
    return {"K": K, "T": T, "rho_c": jp.rho_c, "has_transition": jp.has_transition,
            "bracket": list(jp.bracket) if jp.bracket else None, "note": jp.note,
            "tol": tol, "method": method, "dt": dt if method == "euler" else None,
            "scan_min": float(SCAN_GRID[0]), "strategy": jp.strategy,
            "schelling_version": __version__, **variant}


def _variant_key(rule_options: dict[str, Any] | None, phi: float) -> str:
    return json.dumps({"rule_options": rule_options or {}, "phi": phi}, sort_keys=True)


def _settings_key(p: dict[str, Any]) -> tuple:
    return (p["K"], p["T"], p["tol"], p["method"], p.get("dt"),
            _variant_key(p.get("rule_options"), p.get("phi", _rules.DEFAULT_PHI)))


def read_store(path: Path) -> list[dict[str, Any]]:
    """The points already in a store (a torn last line from a kill is ignored)."""
    if not path.exists():
        return []
    out = []
    for line in path.read_text().splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return out


@dataclass(frozen=True)
class PhaseDiagram:
    points: list[dict[str, Any]]
    store: Path | None

    def to_xarray(self) -> xr.Dataset:
        import numpy as np

        Ks = sorted({p["K"] for p in self.points})
        Ts = sorted({p["T"] for p in self.points})
        rc = np.full((len(Ks), len(Ts)), np.nan)
        for p in self.points:
            if p["rho_c"] is not None:
                rc[Ks.index(p["K"]), Ts.index(p["T"])] = p["rho_c"]
        return xr.Dataset({"rho_c": (("K", "T"), rc)}, coords={"K": Ks, "T": Ts},
                          attrs={"schelling_version": __version__})


def phase_diagram(K_max: int = 30, *, tol: float = 1e-9, method: str = SEARCH_METHOD,
                  dt: float = 0.01, workers: int | None = None, store: str | os.PathLike | None
                  = None, K_min: int = 3, progress: bool | None = None,
                  points: Iterable[tuple[int, int]] | None = None,
                  rule_options: dict[str, Any] | None = None,
                  phi: float = _rules.DEFAULT_PHI, scheduler: str | None = None
                  ) -> PhaseDiagram:
    """rho_c(K, T) over the grid, in ``workers`` processes (default: every core; or on the
    Dask cluster ``scheduler``, through :func:`schelling.sweep.runners.map_calls`).

    ``store``: a JSON-lines file; points already there (same tol, method, rule options and
    phi) are reused, new ones are appended as they finish. ``rule_options``: the rule's
    options besides T (:data:`RULE_OPTIONS`, e.g. ``{"push": True}``); ``phi``: the
    fraction of A agents.
    """
    todo = list(points) if points is not None else grid(K_max, K_min)
    rule_options = _check_rule_options(rule_options)
    phi = _rules.check_phi(phi)
    for K, T in todo:
        model_at(K, T, rule_options, phi)  # validate early
    path = Path(store) if store is not None else None
    done: dict[tuple, dict[str, Any]] = {}
    if path is not None:
        for p in read_store(path):
            if "error" in p:
                continue
            if not p["has_transition"] and p.get("scan_min") != float(SCAN_GRID[0]):
                continue  # "no transition" found with a coarser scan: look again
            done[_settings_key(p)] = p
    dt_key = dt if method == "euler" else None
    variant = _variant_key(rule_options, phi)
    results = {(K, T): done[(K, T, tol, method, dt_key, variant)] for K, T in todo
               if (K, T, tol, method, dt_key, variant) in done}
    pending = [kt for kt in todo if kt not in results]
    # big K first: they take longest
    pending.sort(key=lambda kt: -kt[0])
    if scheduler is None and workers is None:
        scheduler = current_scheduler()
    workers = workers or os.cpu_count() or 1
    with bar(total=len(todo), desc="phase diagram", enabled=progress, unit="point") as pbar:
        pbar.update(len(results))
        if pending:
            calls = [{"K": K, "T": T, "tol": tol, "method": method, "dt": dt,
                      "rule_options": rule_options, "phi": phi} for K, T in pending]
            n = min(workers, len(pending)) if scheduler in (None, "local") else None
            for _, p in map_calls(_point, calls, workers=n, scheduler=scheduler):
                results[(p["K"], p["T"])] = p
                if path is not None and "error" not in p:
                    path.parent.mkdir(parents=True, exist_ok=True)
                    with path.open("a") as fh:
                        fh.write(json.dumps(p) + "\n")
                        fh.flush()
                        os.fsync(fh.fileno())
                pbar.update(1)
    ordered = [results[kt] for kt in todo]
    return PhaseDiagram(points=ordered, store=path)
