"""Reproduce the paper: compute (or reuse) each figure's data, draw it, and write the report
(``report.md``, ``report.json``, ``report.html``) beside them."""

from __future__ import annotations

import inspect
import json
import os
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import xarray as xr

from ..errors import SchellingError
from ..figures import ALL_FIGURES, get
from ..figures._base import matches
from ..results import load, save
from ..seeds import SeedLike, resolve_seed
from .render import Report
from .rows import build_report


# ----------------------------------------------------------------------------------------
# reproduce
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FigureOutput:
    """What :func:`reproduce` or :func:`build_figure` did for one figure."""

    name: str
    status: str  # "computed" or "reused"
    nc: str
    png: str
    pdf: str
    seconds: float


@dataclass(frozen=True)
class Reproduction:
    """The result of :func:`reproduce`: files written and the report."""

    out: str
    figures: list[FigureOutput]
    report: Report
    report_md: str
    report_json: str
    report_html: str
    seconds: float

    def _repr_html_(self) -> str:  # a notebook shows it so
        from ..display import reproduction_html
        return reproduction_html(self)

    def to_dict(self) -> dict[str, Any]:
        return {"out": self.out, "seconds": self.seconds,
                "figures": {f.name: asdict(f) for f in self.figures},
                "report_md": self.report_md, "report_json": self.report_json,
                "report_html": self.report_html, "report": self.report.to_dict()}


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
        return list(ALL_FIGURES)
    names = [n.strip() for n in (only.split(",") if isinstance(only, str) else only)]
    names = [f"fig{n}" if n.isdigit() else n for n in names if n]
    for n in names:
        get(n)  # validates
    if not names:
        raise SchellingError(f"only: name at least one figure ({', '.join(ALL_FIGURES)})")
    return [n for n in ALL_FIGURES if n in names]


def _expected(name: str, quick: bool, seed: int, overrides: Mapping[str, Any]
              ) -> tuple[Any, int | None]:
    from ..figures._base import resolve_settings

    mod = get(name)
    settings = resolve_settings(name, mod.QUICK if quick else mod.FULL, None, overrides)
    return settings, (seed if getattr(mod, "STOCHASTIC", True) else None)


def _out_dir(out: str | os.PathLike[str]) -> Path:
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise SchellingError(f"--out must be a directory; {str(out)!r} is a file")
    out.mkdir(parents=True, exist_ok=True)
    return out


def _saved(out: Path, name: str, settings: Any, seed: int | None) -> xr.Dataset | None:
    """The data saved in ``out`` for this figure, settings and seed (None if there are
    none, or they are for other settings, or unreadable)."""
    nc = out / f"{name}.nc"
    if not nc.exists():
        return None
    try:
        old = load(nc)
    except (OSError, ValueError):
        return None
    return old if matches(old, name, settings, seed) else None


def build_figure(name: str, out: str | os.PathLike[str] = ".", *, quick: bool = False,
                 seed: SeedLike = 1, force: bool = False, workers: int | None = None,
                 progress: bool | None = None, dpi: int = 150,
                 overrides: Mapping[str, Any] | None = None) -> FigureOutput:
    """Compute (or reuse) one figure's data and draw it: ``out/NAME.nc``, ``.png``, ``.pdf``.

    The data saved in ``out`` are reused if they were computed with the same settings
    (``quick`` picks the QUICK preset; ``overrides`` replace single settings) and seed, unless
    ``force``; new data are saved as soon as they are computed.
    """
    import matplotlib.pyplot as plt

    mod = get(name)
    seed = resolve_seed(seed)
    out = _out_dir(out)
    overrides = dict(overrides or {})
    settings, expected_seed = _expected(name, quick, seed, overrides)
    t0 = time.perf_counter()
    ds = None if force else _saved(out, name, settings, expected_seed)
    status = "reused"
    nc = out / f"{name}.nc"
    if ds is None:
        kwargs: dict[str, Any] = {"quick": quick, "seed": seed, "progress": progress,
                                  **overrides}
        if "workers" in inspect.signature(mod.compute).parameters:
            kwargs["workers"] = workers
        ds = mod.compute(**kwargs)
        save(ds, nc)
        status = "computed"
    ax = mod.draw(ds)
    png, pdf = out / f"{name}.png", out / f"{name}.pdf"
    ax.figure.savefig(png, dpi=dpi)
    ax.figure.savefig(pdf)
    plt.close(ax.figure)
    return FigureOutput(name=name, status=status, nc=str(nc), png=str(png), pdf=str(pdf),
                        seconds=round(time.perf_counter() - t0, 3))


def reproduce(out: str | os.PathLike[str] = "paper-figures", *, quick: bool = False,
              seed: SeedLike = 1, force: bool = False, only: Sequence[str] | str | None = None,
              workers: int | None = None, progress: bool | None = None,
              dpi: int = 150) -> Reproduction:
    """Reproduce the paper's figures, and two beyond it, and write the report into ``out``.

    For each figure (``only`` a subset, e.g. ``"fig1,fig3"``) :func:`build_figure`: reuse
    ``out/NAME.nc`` if it was computed with the same settings and seed, unless ``force``;
    else compute it and save it at once, so an interrupted run resumes where it stopped.
    Then draw ``NAME.png`` and ``NAME.pdf``. The report (``report.md``, ``report.json``,
    ``report.html`` with the figures embedded) covers every figure whose data in ``out``
    match the settings, computed now or before. ``workers`` processes share the simulations
    (default: all cores); results do not depend on it.
    """
    t_start = time.perf_counter()
    seed = resolve_seed(seed)
    out = _out_dir(out)
    names = _selected(only)
    datasets: dict[str, xr.Dataset] = {}
    outputs: list[FigureOutput] = []
    for name in ALL_FIGURES:
        if name in names:
            outputs.append(build_figure(name, out, quick=quick, seed=seed, force=force,
                                        workers=workers, progress=progress, dpi=dpi))
        settings, expected_seed = _expected(name, quick, seed, {})
        ds = _saved(out, name, settings, expected_seed)
        if ds is not None:
            datasets[name] = ds
    report = build_report(datasets)
    images = {name: (out / f"{name}.png").read_bytes() for name in datasets
              if (out / f"{name}.png").exists()}
    md, js, page = out / "report.md", out / "report.json", out / "report.html"
    _write_text(md, report.to_markdown())
    _write_text(js, json.dumps(report.to_dict(), indent=1) + "\n")
    _write_text(page, report.to_html(images))
    return Reproduction(out=str(out), figures=outputs, report=report, report_md=str(md),
                        report_json=str(js), report_html=str(page),
                        seconds=round(time.perf_counter() - t_start, 3))

