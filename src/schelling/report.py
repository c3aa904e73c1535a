"""Reproduce the paper: its four figures and a table of its numbers beside ours.

:func:`reproduce` computes each figure of :mod:`schelling.figures` (or reuses the data already
saved for the same settings and seed), saves ``figN.nc`` as soon as it is computed, draws
``figN.png``, and writes ``report.md`` and ``report.json``: every number the paper states (and
every qualitative claim its figures make) beside what this package finds, with a verdict.
:func:`build_report` makes the table from the figures' Datasets alone.

The paper's numbers (Rogers & McKane, PRE 85, 041136, 2012):

- rho_c ~ 0.079615 for K = 9, T = 3 (section II; forward Euler, step not given);
- R ~ (rho - rho_c)^(-1/2) (Fig. 3);
- zeta grows like exp((rho(1-rho)/kappa - rho) t): 0.8 for Fig. 4's parameters (eq. 5 and the
  solution below it);
- Fig. 1: x_inf well mixed (~0.45-0.5) below rho_c, segregated (~0) above; the N = 1000
  simulations follow the theory; the lattice's transition "occurs at a different point";
- Fig. 2: at rho = 0.08 the runs unjam at random times or stay jammed, the theory lingers and
  then drops.
"""

from __future__ import annotations

import inspect
import json
import math
import os
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import xarray as xr

from .errors import SchellingError
from .figures import FIGURES, get
from .figures._base import matches
from .results import load, read_provenance, save
from .seeds import SeedLike, resolve_seed

#: The paper's value of rho_c (K = 9, T = 3).
PAPER_RHO_C = 0.079615
#: SPEC's measured Euler shift of rho_c per unit step: rho_c(dt) - rho_c(0) ~ 7.8e-5 dt.
SPEC_EULER_SHIFT_PER_DT = 7.8e-5


@dataclass(frozen=True)
class Row:
    """One line of the report: a quantity, the paper's value, ours, and whether they agree.

    ``agrees`` is True/False, or None where there is nothing to compare (not computed).
    ``paper_value``/``ours_value`` hold the numbers behind the texts where there are numbers.
    """

    key: str
    figure: str
    quantity: str
    paper: str
    ours: str
    agrees: bool | None
    note: str = ""
    paper_value: float | None = None
    ours_value: float | None = None
    ours_uncertainty: float | None = None


@dataclass(frozen=True)
class Report:
    """The table of the paper's numbers beside ours, and what it was computed from."""

    rows: list[Row]
    figures: dict[str, dict[str, Any]]
    created: str = field(default_factory=lambda: datetime.now(UTC).isoformat(timespec="seconds"))

    def row(self, key: str) -> Row:
        for r in self.rows:
            if r.key == key:
                return r
        raise SchellingError(f"no row {key!r} in the report; rows: "
                             f"{', '.join(r.key for r in self.rows)}")

    @property
    def agreed(self) -> int:
        return sum(1 for r in self.rows if r.agrees is True)

    @property
    def disagreed(self) -> int:
        return sum(1 for r in self.rows if r.agrees is False)

    def to_dict(self) -> dict[str, Any]:
        return {"created": self.created, "figures": self.figures,
                "agreed": self.agreed, "disagreed": self.disagreed,
                "rows": [_clean(asdict(r)) for r in self.rows]}

    def to_markdown(self) -> str:
        from . import __version__

        lines = [
            "# Rogers & McKane (2012), reproduced",
            "",
            "*Jamming and pattern formation in models of segregation*, Phys. Rev. E 85, 041136. "
            f"Computed by schelling {__version__} on {self.created}.",
            "",
            "| Fig. | Quantity | Paper | Ours | Agrees | Note |",
            "|---|---|---|---|---|---|",
        ]
        for r in self.rows:
            verdict = {True: "yes", False: "**no**", None: "—"}[r.agrees]
            cells = [r.figure, r.quantity, r.paper, r.ours, verdict, r.note]
            lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        lines += ["", f"{self.agreed} rows agree, {self.disagreed} disagree, "
                      f"{len(self.rows) - self.agreed - self.disagreed} not compared.", "",
                  "## Figures", ""]
        for name, info in self.figures.items():
            if not info.get("computed", False):
                lines.append(f"- **{name}**: not computed.")
                continue
            seed = "none (deterministic)" if info["seed"] is None else info["seed"]
            lines.append(f"- **{name}** (`{name}.png`, data `{name}.nc`): {info['caption']}. "
                         f"Preset `{info['preset']}`, seed {seed}; settings: "
                         f"{_compact(json.loads(info['parameters']))}.")
        return "\n".join(lines) + "\n"


def _compact(params: dict[str, Any]) -> str:
    """Settings in one line, long grids shortened to their ends and length."""
    parts = []
    for key, value in params.items():
        if isinstance(value, list) and len(value) > 4:
            value = f"{value[0]:g}..{value[-1]:g} ({len(value)} values)"
        parts.append(f"{key} = {value}")
    return ", ".join(parts)


def _clean(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_clean(v) for v in value]
    return value


def _finite(*values: float | None) -> bool:
    return all(v is not None and math.isfinite(v) for v in values)


def _g(value: float, digits: int = 4) -> str:
    return f"{value:.{digits}g}" if _finite(value) else "n/a"


# ----------------------------------------------------------------------------------------
# the rows
# ----------------------------------------------------------------------------------------
def _missing(key: str, figure: str, quantity: str, paper: str,
             paper_value: float | None = None) -> Row:
    return Row(key=key, figure=figure, quantity=quantity, paper=paper, ours="not computed",
               agrees=None, paper_value=paper_value)


def _rows_fig1(s: dict[str, Any] | None) -> list[Row]:
    f = "1"
    if s is None:
        return [_missing("rho_c_euler", f, "ρ_c, forward Euler dt = 0.01", "0.079615",
                         PAPER_RHO_C),
                _missing("rho_c", f, "ρ_c, converged integrator", "0.079615", PAPER_RHO_C),
                _missing("rho_c_eigen", f, "ρ_c from the slowest eigenvalue", "—"),
                _missing("euler_shift", f, "Euler shift of ρ_c at dt = 0.01", "not given"),
                _missing("x_inf_below", f, "x_∞ below ρ_c (theory)", "well mixed, ≈ 0.45-0.5"),
                _missing("x_inf_above", f, "x_∞ above ρ_c (theory)", "segregated, ≈ 0"),
                _missing("sim_vs_theory", f, "Model A, N = 1000, against the theory",
                         "agree"),
                _missing("lattice_transition", f, "lattice: where it jams",
                         "at a different point")]
    rows = []
    rc, lo, hi = s["rho_c"], s["rho_c_lo"], s["rho_c_hi"]
    re_ = s["rho_c_euler"]
    if _finite(re_):
        half = 0.5e-6  # the paper quotes 6 decimals
        rows.append(Row("rho_c_euler", f, f"ρ_c, forward Euler dt = {_g(s['euler_dt'])}",
                        "0.079615", f"{re_:.7f}",
                        agrees=abs(re_ - PAPER_RHO_C) <= half, paper_value=PAPER_RHO_C,
                        ours_value=re_, note="the paper's scheme; agrees if it rounds to the "
                                             "paper's 6 decimals"))
    else:
        rows.append(_missing("rho_c_euler", f, "ρ_c, forward Euler dt = 0.01", "0.079615",
                             PAPER_RHO_C))
    rows.append(Row("rho_c", f, "ρ_c, converged integrator", "0.079615",
                    f"{rc:.8f} ± {(hi - lo) / 2:.1g}",
                    agrees=abs(rc - PAPER_RHO_C) <= 1e-6, paper_value=PAPER_RHO_C,
                    ours_value=rc, ours_uncertainty=(hi - lo) / 2,
                    note=f"differs by {rc - PAPER_RHO_C:+.1e}: the paper's value carries "
                         "the Euler error; agrees to 1e-6"))
    if _finite(s["rho_c_eigen"]):
        d = s["rho_c_eigen"] - rc
        rows.append(Row("rho_c_eigen", f, "ρ_c from the slowest eigenvalue (λ² → 0)", "—",
                        f"{s['rho_c_eigen']:.8f}", agrees=abs(d) <= 1e-7,
                        ours_value=s["rho_c_eigen"],
                        note=f"independent of the bisection; differs from it by {d:+.1e}"))
    else:
        rows.append(_missing("rho_c_eigen", f, "ρ_c from the slowest eigenvalue", "—"))
    if _finite(s["euler_shift"]):
        expected = SPEC_EULER_SHIFT_PER_DT * s["euler_dt"]
        rows.append(Row("euler_shift", f, f"Euler shift of ρ_c at dt = {_g(s['euler_dt'])}",
                        "not given (SPEC: ≈ +7.8e-5 dt)", f"{s['euler_shift']:+.2e}",
                        agrees=abs(s["euler_shift"] / expected - 1) <= 0.25,
                        paper_value=expected, ours_value=s["euler_shift"],
                        note="compared with SPEC's measured +7.8e-5 dt (within 25%, the Euler "
                             "bracket's width)"))
    else:
        rows.append(_missing("euler_shift", f, "Euler shift of ρ_c at dt = 0.01", "not given"))
    rows.append(Row("x_inf_below", f, "x_∞ below ρ_c (theory, well-mixed start)",
                    "well mixed, ≈ 0.45-0.5 (Fig. 1)",
                    f"{s['x_inf_below_min']:.3f}-{s['x_inf_below_max']:.3f}",
                    agrees=_finite(s["x_inf_below_min"]) and s["x_inf_below_min"] > 0.4,
                    ours_value=s["x_inf_below_min"],
                    note="range over the grid below ρ_c; jammed on absorbing states"))
    rows.append(Row("x_inf_above", f, "x_∞ above ρ_c (theory)", "segregated, ≈ 0 (Fig. 1)",
                    f"{s['x_inf_above_first']:.1e} at ρ = {s['rho_above_first']:.3f}; "
                    f"≤ {s['x_inf_above_max']:.3f} on the grid",
                    agrees=_finite(s["x_inf_above_first"]) and s["x_inf_above_first"] < 1e-4
                    and s["x_inf_above_max"] < 0.05, ours_value=s["x_inf_above_first"],
                    note="grows slowly with ρ (patches with < 2 agents)"))
    gap = s["sim_vs_mf_max_gap"]
    rows.append(Row("sim_vs_theory", f, "Model A, N = 1000, against the theory",
                    "agree (Fig. 1)",
                    f"max |mean − theory| = {_g(gap, 2)} for |ρ − ρ_c| > 0.02; mean x falls "
                    f"through 1/4 at ρ ≈ {_g(s['sim_transition'], 3)}",
                    agrees=_finite(gap) and gap < 0.02, ours_value=gap,
                    note="near ρ_c finite cities unjam at random (large error bars)"))
    lt = s["lattice_transition"]
    rows.append(Row("lattice_transition", f, "lattice (twin rule): where it jams",
                    "\"occurs at a different point\" (qualitative)",
                    f"ρ ≈ {_g(lt, 3)} (mean x through 1/4)",
                    agrees=_finite(lt) and abs(lt - rc) > 0.01, ours_value=lt,
                    note=f"vs ρ_c = {rc:.4f} of the theory; the paper gives no number"))
    return rows


def _rows_fig2(s: dict[str, Any] | None) -> list[Row]:
    if s is None:
        return [_missing("fig2_unjamming", "2", "ρ = 0.08, N = 1000: runs that unjam",
                         "some, at random times")]
    n, k = s["runs"], s["unjammed_runs"]
    times = (f" at t = {s['unjamming_time_min']:.0f}-{s['unjamming_time_max']:.0f}"
             if k else "")
    return [Row("fig2_unjamming", "2", "ρ = 0.08, N = 1000: runs that unjam",
                "some, at random times; the theory lingers, then drops (Fig. 2)",
                f"{k} of {n} by t = {s['t_max']:g}{times}; theory drops at "
                f"t ≈ {_g(s['mf_drop_time'])}",
                agrees=0 < k < n and _finite(s["mf_drop_time"]), ours_value=float(k),
                note="a run has unjammed when x < 1/4; the others stay jammed (x ≈ "
                     f"{_g(s['x_jammed_runs_end'], 2)})")]


def _rows_fig3(s: dict[str, Any] | None) -> list[Row]:
    if s is None:
        return [_missing("R_exponent", "3", "exponent of R against ρ − ρ_c", "-1/2", -0.5)]
    e, se = s["exponent"], s["exponent_stderr"]
    return [Row("R_exponent", "3", "exponent of R against ρ − ρ_c", "-1/2",
                f"{e:.4f} ± {se:.4f}", agrees=abs(e + 0.5) <= 0.02, paper_value=-0.5,
                ours_value=e, ours_uncertainty=se,
                note=f"free fit over ρ − ρ_c = {s['delta_min']:.0e}-{s['delta_max']:.0e} "
                     f"({s['points']} points); agrees within 0.02")]


def _rows_fig4(s: dict[str, Any] | None) -> list[Row]:
    f = "4"
    if s is None:
        return [_missing("growth_rate_linear", f, "growth rate, linear theory", "0.8", 0.8),
                _missing("D_zeta", f, "ζ diffusion coefficient, eq. (5)", "-0.4", -0.4),
                _missing("growth_rate_sim", f, "growth rate, simulation (alternating mode)",
                         "0.8", 0.8),
                _missing("zeta_rate_sim_vs_linear", f, "<|ζ|> exponential phase: "
                         "simulation vs linear theory", "dashed follows solid")]
    rows = [Row("growth_rate_linear", f, "growth rate ρ(1−ρ)/κ − ρ, linear theory", "0.8",
                f"{s['rate_linear']:.6g}", agrees=abs(s["rate_linear"] - 0.8) < 1e-9,
                paper_value=0.8, ours_value=s["rate_linear"],
                note="largest rate over the ring's modes (q = π)"),
            Row("D_zeta", f, "ζ coefficient (ρ − ρ(1−ρ)/κ)/2, eq. (5)", "-0.4",
                f"{s['D_zeta']:.6g}", agrees=abs(s["D_zeta"] + 0.4) < 1e-9, paper_value=-0.4,
                ours_value=s["D_zeta"], note="negative: anti-diffusion")]
    m, se = s["rate_mode_sim_mean"], s["rate_mode_sim_sem"]
    tol = max(3 * se, 0.03) if _finite(se) else 0.05
    rows.append(Row("growth_rate_sim", f, "growth rate fitted from the simulation "
                    "(alternating mode)", "0.8", f"{m:.3f} ± {_g(se, 1)}",
                    agrees=_finite(m) and abs(m - 0.8) <= tol, paper_value=0.8, ours_value=m,
                    ours_uncertainty=se,
                    note=f"mean ± s.e. over {s['replicates']} runs; agrees within "
                         f"max(3 s.e., 0.03)"))
    zs, zse = s["rate_zeta_sim_mean"], s["rate_zeta_sim_sem"]
    zl, zle = s["rate_zeta_lin_mean"], s["rate_zeta_lin_sem"]
    both = math.hypot(zse, zle) if _finite(zse, zle) else math.nan
    ztol = max(3 * both, 0.03) if _finite(both) else 0.05
    rows.append(Row("zeta_rate_sim_vs_linear", f, "<|ζ|> exponential phase: simulation vs "
                    "linear theory", "dashed line follows the solid one (Fig. 4)",
                    f"{zs:.3f} ± {_g(zse, 1)} vs {zl:.3f} ± {_g(zle, 1)}",
                    agrees=_finite(zs, zl) and abs(zs - zl) <= ztol, paper_value=None,
                    ours_value=zs, ours_uncertainty=zse,
                    note="the same fit on both curves; below 0.8 since all modes mix early"))
    return rows


_ROWS: dict[str, Callable[[dict[str, Any] | None], list[Row]]] = {
    "fig1": _rows_fig1, "fig2": _rows_fig2, "fig3": _rows_fig3, "fig4": _rows_fig4}


def build_report(datasets: Mapping[str, xr.Dataset]) -> Report:
    """The table of the paper's numbers beside ours, from the figures' Datasets.

    ``datasets`` maps "fig1" ... "fig4" to what ``figN.compute`` returned; a figure left out
    gives rows marked "not computed".
    """
    unknown = sorted(set(datasets) - set(FIGURES))
    if unknown:
        raise SchellingError(f"unknown figure(s) {', '.join(unknown)}; the figures are "
                             f"{', '.join(FIGURES)}")
    rows: list[Row] = []
    figures: dict[str, dict[str, Any]] = {}
    for name in FIGURES:
        ds = datasets.get(name)
        summary = get(name).summary(ds) if ds is not None else None
        rows += _ROWS[name](summary)
        if ds is None:
            figures[name] = {"computed": False}
        else:
            prov = read_provenance(ds)
            figures[name] = {"computed": True, "preset": prov.get("preset"),
                             "seed": prov.get("seed"), "caption": prov.get("caption", ""),
                             "parameters": json.dumps(prov.get("parameters")),
                             "summary": _clean(summary)}
    return Report(rows=rows, figures=figures)


# ----------------------------------------------------------------------------------------
# reproduce
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FigureOutput:
    """What :func:`reproduce` did for one figure."""

    name: str
    status: str  # "computed" or "reused"
    nc: str
    png: str
    seconds: float


@dataclass(frozen=True)
class Reproduction:
    """The result of :func:`reproduce`: files written and the report."""

    out: str
    figures: list[FigureOutput]
    report: Report
    report_md: str
    report_json: str
    seconds: float

    def to_dict(self) -> dict[str, Any]:
        return {"out": self.out, "seconds": self.seconds,
                "figures": {f.name: asdict(f) for f in self.figures},
                "report_md": self.report_md, "report_json": self.report_json,
                "report": self.report.to_dict()}


def _write_text(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".part", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes it private; a report is for reading
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _selected(only: Sequence[str] | str | None) -> list[str]:
    if only is None:
        return list(FIGURES)
    names = [n.strip() for n in (only.split(",") if isinstance(only, str) else only)]
    names = [f"fig{n}" if n.isdigit() else n for n in names if n]
    for n in names:
        get(n)  # validates
    if not names:
        raise SchellingError("only: name at least one figure (fig1 ... fig4)")
    return [n for n in FIGURES if n in names]


def _expected(name: str, quick: bool, seed: int) -> tuple[Any, int | None]:
    mod = get(name)
    settings = mod.QUICK if quick else mod.FULL
    return settings, (seed if getattr(mod, "STOCHASTIC", True) else None)


def reproduce(out: str | os.PathLike[str] = "paper-figures", *, quick: bool = False,
              seed: SeedLike = 1, force: bool = False, only: Sequence[str] | str | None = None,
              workers: int | None = None, progress: bool | None = None,
              dpi: int = 150) -> Reproduction:
    """Reproduce the paper's figures and write the report into ``out``.

    For each figure (``only`` a subset, e.g. ``"fig1,fig3"``): reuse ``out/figN.nc`` if it was
    computed with the same settings (``quick`` picks the QUICK presets) and seed, unless
    ``force``; else compute it and save it at once, so an interrupted run resumes where it
    stopped. Then draw ``figN.png``. The report (``report.md``, ``report.json``) covers every
    figure whose data in ``out`` matches the settings, computed now or before.
    ``workers`` processes share the simulations (default: all cores); results do not depend
    on it.
    """
    import matplotlib.pyplot as plt

    t_start = time.perf_counter()
    seed = resolve_seed(seed)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise SchellingError(f"--out must be a directory; {str(out)!r} is a file")
    out.mkdir(parents=True, exist_ok=True)
    names = _selected(only)
    datasets: dict[str, xr.Dataset] = {}
    outputs: list[FigureOutput] = []
    for name in FIGURES:
        mod = get(name)
        settings, expected_seed = _expected(name, quick, seed)
        nc = out / f"{name}.nc"
        ds = None
        if nc.exists() and not (force and name in names):
            try:
                old = load(nc)
            except (OSError, ValueError):
                old = None
            if old is not None and matches(old, name, settings, expected_seed):
                ds = old
        if name not in names:
            if ds is not None:
                datasets[name] = ds
            continue
        t0 = time.perf_counter()
        status = "reused"
        if ds is None:
            kwargs: dict[str, Any] = {"quick": quick, "seed": seed, "progress": progress}
            if "workers" in inspect.signature(mod.compute).parameters:
                kwargs["workers"] = workers
            ds = mod.compute(**kwargs)
            save(ds, nc)
            status = "computed"
        datasets[name] = ds
        ax = mod.draw(ds)
        png = out / f"{name}.png"
        ax.figure.savefig(png, dpi=dpi)
        plt.close(ax.figure)
        outputs.append(FigureOutput(name=name, status=status, nc=str(nc), png=str(png),
                                    seconds=round(time.perf_counter() - t0, 3)))
    report = build_report(datasets)
    md, js = out / "report.md", out / "report.json"
    _write_text(md, report.to_markdown())
    _write_text(js, json.dumps(report.to_dict(), indent=1) + "\n")
    return Reproduction(out=str(out), figures=outputs, report=report, report_md=str(md),
                        report_json=str(js), seconds=round(time.perf_counter() - t_start, 3))
