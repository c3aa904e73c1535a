"""The paper's four figures, each computed and drawn in two steps.

``figN.compute(*, quick=False, seed=1, progress=None, **overrides) -> xarray.Dataset`` makes
the data (with its settings and seed in the attrs, so it can be saved beside the picture and
rebuilt); ``figN.draw(ds, ax=None) -> Axes`` draws it. ``schelling reproduce`` (and
:func:`schelling.report.reproduce`) runs all four and writes a report of the paper's numbers
beside ours.

- :mod:`.fig1`: x_inf against rho (Model A theory, simulations, the lattice), rho_c;
- :mod:`.fig2`: x(t) at rho = 0.08, theory and ten simulation runs;
- :mod:`.fig3`: the relaxation time R against rho - rho_c, exponent -1/2;
- :mod:`.fig4`: Model B, snapshots of the ring and <|zeta|>(t) against the linear theory.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Any

import xarray as xr

from ..errors import SchellingError

#: The figures in the paper's order.
FIGURES: tuple[str, ...] = ("fig1", "fig2", "fig3", "fig4")


def get(name: str) -> ModuleType:
    """The module of figure ``name`` ("fig1" ... "fig4")."""
    if name not in FIGURES:
        raise SchellingError(f"no figure {name!r}; the figures are {', '.join(FIGURES)}")
    return importlib.import_module(f"{__name__}.{name}")


def recompute(ds: xr.Dataset, **kwargs: Any) -> xr.Dataset:
    """Compute a figure's data again from the provenance of ``ds`` alone (its figure name,
    settings and seed): the same numbers, for a stochastic figure too. ``kwargs`` go to
    ``compute`` (e.g. ``workers=``, ``progress=``)."""
    from ..results import read_provenance
    from ._base import resolve_settings

    prov = read_provenance(ds)
    name = prov.get("figure")
    if name is None:
        raise SchellingError("this Dataset is not a figure's data (no 'figure' attribute)")
    mod = get(name)
    settings = resolve_settings(name, mod.FULL, None, prov["parameters"])
    return mod.compute(settings=settings, seed=prov.get("seed"), **kwargs)


__all__ = ["FIGURES", "get", "recompute"]
