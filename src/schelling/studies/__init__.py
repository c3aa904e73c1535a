"""The studies: each a declared grid of sweep tasks, run by the one sweep runner, plus an
analysis that turns the stored results into tables. The figures only draw them.

- :mod:`.finite_size`: at the paper's rho = 0.08, what finite size changes (N = 10^3 ... 2.56e5);
- :mod:`.finite_cities`: finite cities of Model A near the jamming point (with the single-city
  follower :mod:`schelling.wellmixed.unjamming`);
- :mod:`.lattice_phases`: the lattice phase diagrams of Gauvin et al.;
- :mod:`.lattice_jamming`: where the twin lattice jams, and on other neighbourhood graphs;
- :mod:`.phase_diagram`: rho_c(K, T) of Model A's mean field;
- :mod:`.rule_variants`: Model A under other move rules;
- :mod:`.activation`: below rho_c, how the chance to unjam falls with N;
- :mod:`.patch_patterns`: Model B's patterns on tori and on Chicago's map.

Importing this package registers the sweep kinds the studies' tasks run (:mod:`.kinds`).
:data:`STUDIES` names them for a command: each entry has ``name``, ``title``, ``grid(quick)``
(the sweeps it runs: a list of :class:`schelling.sweep.SweepSpec`; a study that refines its
grid from its results declares its first stage) and ``analyse(result)`` (tables: name -> rows).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any


def register_kinds() -> None:
    """Register the studies' sweep kinds (:mod:`schelling.studies.kinds`). Not done on import,
    so that a command line can list the studies without loading numpy."""
    from . import kinds  # noqa: F401

Table = list[dict[str, Any]]


@dataclass(frozen=True)
class Study:
    """One study: its grid of sweeps, how it runs, and the tables of its analysis."""

    name: str
    title: str
    _grid: Callable[[bool], list[Any]]
    _analyse: Callable[[Any], dict[str, Table]]
    _run: Callable[..., Any]

    def grid(self, quick: bool = False) -> list[Any]:
        """The sweep specs the study runs (``quick``: its small preset)."""
        register_kinds()
        return self._grid(quick)

    def analyse(self, result: Any) -> dict[str, Table]:
        """Tables (name -> rows) from the study's result (its Dataset or result object)."""
        return self._analyse(result)

    def run(self, *, quick: bool = False, out: Any = None, workers: int | None = None,
            progress: bool | None = None) -> Any:
        """Run (or resume, from the sweep folders under ``out``) the study; its result."""
        register_kinds()
        return self._run(quick=quick, out=out, workers=workers, progress=progress)


def _clean(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if hasattr(value, "item"):
        return _clean(value.item())
    return value


def _rows(ds: Any, dim: str, names: list[str]) -> Table:
    """One row per index along ``dim`` of the Dataset ``ds``: its coordinate and ``names``."""
    rows = []
    for i in range(ds.sizes[dim]):
        row = {dim: _clean(ds[dim].values[i])} if dim in ds.coords else {}
        row.update({n: _clean(ds[n].values[i]) for n in names if n in ds})
        rows.append(row)
    return rows


# ---- finite cities ----------------------------------------------------------------------------

#: ``--quick`` presets of the studies: small enough for about a minute on two cores (the
#: modules' own QUICK presets, drawn on the documentation pages, take many minutes).


def _fc_settings(quick: bool) -> Any:
    from .finite_cities import FULL, Settings

    return Settings(N=(100, 300), u=(-0.3, 0.0, 0.3), delta=(-3e-3,), replicates=8,
                    t_max=1000.0, bootstrap=20) if quick else FULL


def _fc_grid(quick: bool) -> list[Any]:
    from .finite_cities import RHO_C_K9_T3, _sweep_spec
    from .finite_cities_tables import SEED

    s = _fc_settings(quick)
    return [_sweep_spec(s, N, s.rho_c or RHO_C_K9_T3, 1 if quick else SEED) for N in s.N]


def _fc_analyse(ds: Any) -> dict[str, Table]:
    analysis = json.loads(ds.attrs["analysis"])
    points = _rows(ds, "point", ["N", "rho_eff", "delta", "n", "unjammed", "p_unjam",
                                 "median_unjammed"])
    transition = [{"N": int(N), **{k: _clean(v) for k, v in fit.get("observed", {}).items()}}
                  for N, fit in sorted(analysis.get("transition", {}).items(),
                                       key=lambda kv: int(kv[0]))]
    return {"points": points, "transition": transition}


def _fc_run(*, quick: bool, out: Any, workers: int | None, progress: bool | None) -> Any:
    """The full study draws the shipped cities (docs/data/finite-cities.nc): its seed, and the
    engine pinned; ``--quick`` a small grid with the default engine."""
    from .finite_cities import compute
    from .finite_cities_tables import ENGINE, SEED

    if quick:
        return compute(settings=_fc_settings(quick), out=out, workers=workers,
                       progress=progress)
    return compute(settings=_fc_settings(quick), seed=SEED, engine=ENGINE, out=out,
                   workers=workers, progress=progress)


# ---- finite size at rho = 0.08 ----------------------------------------------------------------


def _fs_grid(quick: bool) -> list[Any]:
    from .finite_size import grid

    return grid(quick)


def _fs_analyse(summary: Any) -> dict[str, Table]:
    from .finite_size import table_rows

    return {"sizes": [{k: _clean(v) for k, v in r.items()} for r in table_rows(summary)]}


def _fs_run(*, quick: bool, out: Any, workers: int | None, progress: bool | None) -> Any:
    from .finite_size import compute

    return compute(quick=quick, out=out, workers=workers, progress=progress)


# ---- the lattice phase diagram ----------------------------------------------------------------


def _lp_settings(quick: bool) -> Any:
    from dataclasses import replace

    from .lattice_phases import GAUVIN, GAUVIN_QUICK

    return replace(GAUVIN_QUICK, L=20, replicates=4, t_max=400.0) if quick else GAUVIN


def _lp_grid(quick: bool) -> list[Any]:
    from .lattice_phases import DEFAULT_SEED, sweep_spec

    return [sweep_spec(_lp_settings(quick), DEFAULT_SEED)]


def _lp_analyse(ds: Any) -> dict[str, Table]:
    from .lattice_phases import compare_with_gauvin

    return {"comparison": [{k: _clean(v) for k, v in row.items()}
                           for row in compare_with_gauvin(ds)]}


def _lp_run(*, quick: bool, out: Any, workers: int | None, progress: bool | None) -> Any:
    from .lattice_phases import phase_diagram

    return phase_diagram(_lp_settings(quick), out=out, workers=workers, progress=progress)


# ---- where the lattice jams -------------------------------------------------------------------


def _lj_settings(quick: bool) -> Any:
    from dataclasses import replace

    from .lattice_jamming import TWIN, TWIN_QUICK

    return replace(TWIN_QUICK, Ls=(20, 30), coarse_replicates=3, fine_points=4, replicates=4,
                   t_max=200.0, geometry_Ls=(21,)) if quick else TWIN


def _lj_grid(quick: bool) -> list[Any]:
    from .lattice_jamming import _lattice_spec

    s = _lj_settings(quick)
    return [_lattice_spec(s, L, b, 2009)(list(s.coarse), s.coarse_replicates)
            for b in s.boundaries for L in s.Ls]


def _lj_analyse(result: Any) -> dict[str, Table]:
    ds = getattr(result, "data", result)
    lattice = [{"boundary": str(b), "L": int(L),
                **{k: _clean(ds[k].values[i, j]) for k in ("rho_c", "rho_c_err", "width")}}
               for i, b in enumerate(ds["boundary"].values) for j, L in enumerate(ds["L"].values)]
    graphs = _rows(ds, "geometry", ["graph", "graph_L", "rewire", "clustering", "graph_rho_c",
                                    "graph_rho_c_err"])
    return {"lattice": lattice, "graphs": graphs}


def _lj_run(*, quick: bool, out: Any, workers: int | None, progress: bool | None) -> Any:
    from .lattice_jamming import twin_jamming

    return twin_jamming(_lj_settings(quick), out=out, workers=workers, progress=progress)


# ---- rule variants ----------------------------------------------------------------------------

#: The rule-variant grids run as sweeps: rho_c against phi, and with push moves against T.
_RV_PHIS = {False: (0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5), True: (0.3, 0.4, 0.5)}
_RV_TS = {False: (1, 2, 3, 4), True: (2, 3)}


def _rv_grid(quick: bool) -> list[Any]:
    from ..sweep import SweepSpec

    tol = 1e-4 if quick else 1e-8
    return [SweepSpec.from_dict({"sweep": {"kind": "wellmixed.jamming_point", "name": "phi"},
                                 "fixed": {"K": 9, "T": 3, "tol": tol},
                                 "grid": {"phi": list(_RV_PHIS[quick])}}),
            SweepSpec.from_dict({"sweep": {"kind": "wellmixed.jamming_point", "name": "push"},
                                 "fixed": {"K": 9, "tol": tol},
                                 "grid": {"T": list(_RV_TS[quick]), "push": [False, True]}})]


def _rv_analyse(result: Any) -> dict[str, Table]:
    """``result``: the :class:`SweepTables` of :func:`_rv_grid`'s sweeps."""
    keep = ("K", "T", "phi", "push", "rho_c", "rho_c_low", "rho_c_high", "has_transition")
    return {name: [{k: _clean(row[k]) for k in keep if k in row}
                   for row in table.to_dict("records")]
            for name, table in result.tables.items()}


def _rv_run(*, quick: bool, out: Any, workers: int | None, progress: bool | None) -> Any:
    return _run_specs("rule-variants", _rv_grid(quick), out, workers, progress)


# ---- the (K, T) phase diagram -----------------------------------------------------------------


def _pd_grid(quick: bool) -> list[Any]:
    from ..sweep import SweepSpec

    K_max, tol = (6, 1e-6) if quick else (30, 1e-9)
    return [SweepSpec.from_dict({"sweep": {"kind": "wellmixed.jamming_point", "name": f"K{K}"},
                                 "fixed": {"K": K, "tol": tol},
                                 "grid": {"T": list(range(1, K // 2 + 1))}})
            for K in range(3, K_max + 1)]


def _pd_analyse(result: Any) -> dict[str, Table]:
    rows = [{k: _clean(v) for k, v in row.items()} for table in result.tables.values()
            for row in table.to_dict("records")]
    keep = ("K", "T", "rho_c", "rho_c_low", "rho_c_high", "has_transition")
    return {"rho_c": sorted(({k: r.get(k) for k in keep} for r in rows),
                            key=lambda r: (r["K"], r["T"]))}


def _pd_run(*, quick: bool, out: Any, workers: int | None, progress: bool | None) -> Any:
    return _run_specs("phase-diagram", _pd_grid(quick), out, workers, progress)


@dataclass(frozen=True)
class SweepTables:
    """A study run as plain sweeps: each sweep's tidy table (its fixed parameters as columns
    too) and folder (None for a temporary one, gone once the study has run)."""

    tables: dict[str, Any]
    folders: dict[str, Any]


def _run_specs(name: str, specs: list[Any], out: Any, workers: int | None,
               progress: bool | None) -> SweepTables:
    """Run each sweep into ``out/<its name>`` (resuming, a temporary folder without ``out``)."""
    import tempfile
    from pathlib import Path

    from ..errors import SchellingError
    from ..sweep import load_table, run

    tables, folders = {}, {}
    with tempfile.TemporaryDirectory(prefix=f"schelling-{name}-") as tmp:
        root = Path(out) if out is not None else Path(tmp)
        for spec in specs:
            folder = root / spec.name
            status = run(spec, folder, workers=workers, progress=progress)
            if status.failed:
                raise SchellingError(f"{status.failed} tasks of the sweep in {folder} failed; "
                                     "see `schelling sweep status` there")
            table = load_table(folder)
            for key, value in spec.fixed.items():  # a fixed parameter is not a column
                if key not in table:
                    table[key] = value
            tables[spec.name] = table
            folders[spec.name] = folder if out is not None else None
    return SweepTables(tables, folders)


# ---- activation below rho_c ------------------------------------------------------------------


def _ac_grid(quick: bool) -> list[Any]:
    from .activation import grid

    return list(grid(quick=quick).values())


def _ac_analyse(summary: Any) -> dict[str, Table]:
    from .activation import analysis

    result = analysis(summary)
    fits = [{k: _clean(v) for k, v in f.items() if not isinstance(v, dict)} | {
             f"{kind}[{name}]": _clean(value) for kind in ("params", "errors")
             for name, value in f[kind].items()} for f in result["fits"]]
    return {"points": [{k: _clean(v) for k, v in r.items()} for r in result["rows"]],
            "fits": fits}


def _ac_run(*, quick: bool, out: Any, workers: int | None, progress: bool | None) -> Any:
    import tempfile

    from .activation import compute

    if out is not None:
        return compute(Path(out) / "sweeps", quick=quick, workers=workers, progress=progress)
    with tempfile.TemporaryDirectory(prefix="schelling-activation-") as tmp:
        return compute(tmp, quick=quick, workers=workers, progress=progress)


# ---- patterns of Model B on graphs of patches -------------------------------------------------


def _pp_grid(quick: bool) -> list[Any]:
    from .patch_patterns import sweep_specs

    return sweep_specs(quick)


def _pp_analyse(summary: Any) -> dict[str, Table]:
    from .patch_patterns import tables

    return {name: [{k: _clean(v) for k, v in r.items()} for r in rows]
            for name, rows in tables(summary).items()}


def _pp_run(*, quick: bool, out: Any, workers: int | None, progress: bool | None) -> Any:
    from .patch_patterns import compute

    return compute(quick=quick, out=out, workers=workers, progress=progress)


#: The studies by name (``schelling study list``): each a :class:`Study`.
STUDIES: dict[str, Study] = {s.name: s for s in (
    Study("finite-cities", "Finite cities of Model A near the jamming point",
          _fc_grid, _fc_analyse, _fc_run),
    Study("finite-size", "Finite size at the paper's rho = 0.08: outcome or timing",
          _fs_grid, _fs_analyse, _fs_run),
    Study("lattice-phases-gauvin", "The lattice phase diagram of Gauvin et al.",
          _lp_grid, _lp_analyse, _lp_run),
    Study("lattice-jamming", "Where the twin lattice jams, and on other graphs",
          _lj_grid, _lj_analyse, _lj_run),
    Study("rule-variants", "Model A's jamming point under other move rules",
          _rv_grid, _rv_analyse, _rv_run),
    Study("phase-diagram", "rho_c(K, T) of Model A's mean field",
          _pd_grid, _pd_analyse, _pd_run),
    Study("activation", "Below rho_c: how P_unjam falls with N (activation or Gaussian tail)",
          _ac_grid, _ac_analyse, _ac_run),
    Study("patch-patterns", "Model B's patterns on tori and on Chicago's map (Fig. 4's parameters)",
          _pp_grid, _pp_analyse, _pp_run),
)}

__all__ = ["STUDIES", "Study", "SweepTables"]
