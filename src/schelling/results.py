"""Results as :mod:`xarray` Datasets that carry their provenance.

Every stored result records the package version, the model, its parameters,
the seed it used (for stochastic results) and the engine or method. The
provenance lives in the Dataset's ``attrs`` as plain strings and numbers so
that it survives a round trip through netCDF; :func:`read_provenance` decodes it.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._json import jsonable as _jsonable
from .errors import SchellingError

if TYPE_CHECKING:  # xarray is imported where a Dataset is made or read, not to import this
    import xarray as xr


def provenance(
    *,
    model: str,
    parameters: dict[str, Any],
    seed: int | None = None,
    engine: str | None = None,
    **extra: Any,
) -> dict[str, Any]:
    """The provenance attributes of a result (flat, netCDF-safe)."""
    from . import __version__

    attrs: dict[str, Any] = {
        "schelling_version": __version__,
        "model": model,
        "parameters": json.dumps(_jsonable(parameters), sort_keys=True),
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    if seed is not None:
        attrs["seed"] = str(int(seed))  # a string: seeds may exceed 64-bit netCDF ints
    if engine is not None:
        attrs["engine"] = engine
    for key, value in extra.items():
        value = _jsonable(value)
        if isinstance(value, bool):
            value = int(value)
        if isinstance(value, dict | list) or value is None:
            value = json.dumps(value)
        attrs[key] = value
    return attrs


def read_provenance(ds: xr.Dataset) -> dict[str, Any]:
    """Decode the provenance written by :func:`provenance` back into Python values.

    >>> import xarray as xr
    >>> attrs = provenance(model="wellmixed.meanfield", parameters={"K": 9, "T": 3}, seed=1)
    >>> prov = read_provenance(xr.Dataset(attrs=attrs))
    >>> prov["model"], prov["parameters"], prov["seed"]
    ('wellmixed.meanfield', {'K': 9, 'T': 3}, 1)
    """
    out: dict[str, Any] = dict(ds.attrs)
    if "parameters" in out:
        out["parameters"] = json.loads(out["parameters"])
    if "seed" in out:
        out["seed"] = int(out["seed"])
    return out


def save(ds: xr.Dataset, path: str | os.PathLike[str]) -> Path:
    """Write ``ds`` to netCDF atomically: a killed write leaves no half-written file."""
    path = Path(path)
    if path.suffix not in {".nc", ".nc4", ".netcdf"}:
        raise SchellingError(f"save to a netCDF file ending in .nc; got {str(path)!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".part", dir=path.parent)
    os.close(fd)
    try:
        ds.to_netcdf(tmp, engine="netcdf4")
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the usual file mode
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def load(path: str | os.PathLike[str]) -> xr.Dataset:
    """Read a result written by :func:`save` (fully into memory)."""
    path = Path(path)
    if not path.exists():
        raise SchellingError(f"no such file: {str(path)!r}")
    import xarray as xr

    with xr.open_dataset(path, engine="netcdf4") as ds:
        return ds.load()


class Ensemble:
    """A batch of stochastic runs: an xarray Dataset with dims (replicate, t, ...).

    Every simulator of the package returns an :class:`Ensemble` (or a subclass
    adding model-specific summaries). The Dataset's attrs hold the provenance
    (:func:`provenance`): parameters, the seed actually used, the engine and the
    package version; coordinate ``replicate`` holds the replicate indices, so
    replicate ``i`` can be rerun alone with the same seed.
    """

    def __init__(self, data: xr.Dataset) -> None:
        self.data = data

    def to_xarray(self) -> xr.Dataset:
        """The underlying Dataset."""
        return self.data

    @property
    def provenance(self) -> dict[str, Any]:
        return read_provenance(self.data)

    @property
    def seed(self) -> int:
        return int(self.data.attrs["seed"])

    @property
    def n_replicates(self) -> int:
        return int(self.data.sizes["replicate"])

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the Dataset to netCDF (atomically)."""
        return save(self.data, path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Ensemble:
        return cls(load(path))

    @property
    def t(self) -> np.ndarray:
        """The recorded times."""
        return self.data["t"].values

    def __repr__(self) -> str:
        return f"{type(self).__name__}(\n{self.data!r}\n)"

    def _repr_html_(self) -> str:  # a notebook shows it so
        from .display import ensemble_html
        return ensemble_html(self)


class InterfaceEnsemble(Ensemble):
    """An :class:`Ensemble` recording the interface density ``x`` (replicate, t)."""

    @property
    def x(self) -> xr.DataArray:
        """Interface density, dims (replicate, t)."""
        return self.data["x"]

    @property
    def x_mean(self) -> xr.DataArray:
        """Ensemble mean of x(t)."""
        return self.x.mean("replicate")

    @property
    def x_sem(self) -> xr.DataArray:
        """Standard error of the ensemble mean of x(t) (NaN for one replicate)."""
        n = self.n_replicates
        if n < 2:
            import xarray as xr

            return xr.full_like(self.x_mean, np.nan)
        return self.x.std("replicate", ddof=1) / math.sqrt(n)
