"""The command line starts without what it does not run.

Building the parser (``schelling --help``, ``--version`` and the parser of every command)
imports neither numpy nor numba, scipy, xarray, dask, matplotlib or pandas: the options are
generated from the parameters' declarations, which import nothing heavy. ``schelling simulate
wellmixed`` imports the engines it runs and their compiled kernels, but not the mean field
(scipy.integrate), the jamming analysis nor xarray (and so not dask, which xarray's duck-array
check would import): it builds a Dataset only to write one (``--out``). Each check runs the
command in a fresh interpreter and reads ``sys.modules`` after it (what is imported, not how
long it takes: times are for benchmarks/bench_startup.py).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

pytestmark = pytest.mark.integration

HEAVY = ("numpy", "numba", "scipy", "xarray", "dask", "matplotlib", "pandas")
#: What a short simulation of Model A must not load.
NOT_FOR_A_SIMULATION = ("scipy.integrate", "xarray", "dask", "pandas", "matplotlib", "tqdm",
                        "schelling.wellmixed.meanfield", "schelling.wellmixed.jamming",
                        "schelling.wellmixed.steady", "schelling.wellmixed.unjamming",
                        "schelling.wellmixed._meanfield_kernels", "schelling.sweep.tasks")

PROBE = """
import json, sys
{code}
print()
print(json.dumps(sorted(sys.modules)))
"""


def modules_after(code: str) -> set[str]:
    """The modules loaded once ``code`` has run in a fresh interpreter."""
    out = subprocess.run([sys.executable, "-c", PROBE.format(code=code)], capture_output=True,
                         text=True, check=True).stdout.splitlines()
    return set(json.loads(out[-1]))


def loaded(modules: set[str], names: tuple[str, ...]) -> list[str]:
    """Which of ``names`` (packages or modules) are loaded."""
    return [n for n in names if any(m == n or m.startswith(n + ".") for m in modules)]


def command(*argv: str) -> str:
    return (f"from schelling.cli import main\ncode = main({list(argv)!r})\n"
            "assert code == 0, code")


def test_the_parser_imports_no_heavy_library():
    modules = modules_after("import schelling\nfrom schelling.cli import build_parser\n"
                            "build_parser()")
    assert loaded(modules, HEAVY) == []


def test_the_version_imports_no_heavy_library():
    modules = modules_after("from schelling.cli import main\n"
                            "try:\n    main(['--version'])\nexcept SystemExit:\n    pass")
    assert loaded(modules, HEAVY) == []


def test_the_probe_sees_a_heavy_import():
    # the check can fail: the engines of Model A do import numba
    modules = modules_after("import schelling.wellmixed.stochastic")
    assert "numba" in loaded(modules, HEAVY)


SIMULATE = ("simulate", "wellmixed", "--N", "50", "--K", "9", "--T", "3", "--rho", "0.2",
            "--t-max", "1", "--seed", "1")


def test_simulate_wellmixed_imports_only_what_it_runs():
    modules = modules_after(command(*SIMULATE))
    assert loaded(modules, NOT_FOR_A_SIMULATION) == []
    assert "schelling.wellmixed._kernels" in modules  # it did run the engines


def test_simulate_wellmixed_builds_a_dataset_to_write_one(tmp_path):
    out = tmp_path / "runs.nc"
    modules = modules_after(command(*SIMULATE, "--out", str(out)))
    assert out.exists()
    assert "xarray" in loaded(modules, NOT_FOR_A_SIMULATION)  # the check sees xarray
    assert loaded(modules, ("scipy.integrate", "schelling.wellmixed.meanfield",
                            "schelling.wellmixed.jamming")) == []


def test_the_python_api_still_returns_a_dataset():
    import numpy as np

    from schelling import WellMixed

    runs = WellMixed(9, 3).simulate(N=50, rho=0.2, t_max=20, replicates=3, seed=1)
    x_final, unjam, ids = runs.x_final, runs.unjamming_times, runs.replicate_ids
    ds = runs.to_xarray()  # built on first use, from the same arrays
    assert ds["x"].shape == (3, 201) and ds.attrs["engine"] == "auto"
    np.testing.assert_array_equal(x_final, ds["x"].values[:, -1])
    np.testing.assert_array_equal(unjam, ds["unjamming_time"].values)
    assert ids == ds["replicate"].values.tolist() == [0, 1, 2]
    np.testing.assert_array_equal(runs.jammed_fractions, runs.jammed_fraction.values)
