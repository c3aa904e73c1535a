"""The studies' registry: every study declares its grid as sweeps of registered kinds, the kinds
are registered by the studies layer (not by the sweep registry), and worker processes that
start with the sweep registry alone find them."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import pytest

from schelling.studies import STUDIES
from schelling.sweep import SweepSpec, run
from schelling.sweep.tasks import kinds

NAMES = ("finite-cities", "finite-size", "lattice-phases-gauvin", "lattice-jamming",
         "rule-variants", "phase-diagram", "activation", "patch-patterns")


def test_the_studies_are_named():
    assert tuple(STUDIES) == NAMES
    assert all(s.name == name and s.title for name, s in STUDIES.items())


@pytest.mark.parametrize("name", NAMES)
def test_each_grid_is_sweeps_of_registered_kinds(name):
    quick, full = STUDIES[name].grid(True), STUDIES[name].grid(False)
    assert quick and all(isinstance(s, SweepSpec) for s in quick + full)
    assert {s.kind for s in quick} <= set(kinds())
    # the quick grid is the smaller one
    assert sum(s.n_tasks for s in quick) < sum(s.n_tasks for s in full)


def test_the_sweep_registry_alone_has_no_study_kind():
    code = ("import schelling.sweep.tasks as t; a = 'lattice.regime' in t.kinds(); "
            "import schelling.studies.kinds; print(a, 'lattice.regime' in t.kinds())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env={"PATH": os.environ.get("PATH", "")}).stdout.split()
    assert out == ["False", "True"]


def test_a_study_kind_runs_in_fresh_worker_processes(tmp_path):
    # forkserver workers start with schelling.sweep.tasks only: each task names the module
    # that registered its kind, and the worker imports it
    spec = SweepSpec.from_dict({"sweep": {"kind": "wellmixed.jamming_point", "name": "k3"},
                                "fixed": {"K": 3, "tol": 1e-4}, "grid": {"T": [1, 2]}})
    assert next(spec.tasks())["module"] == "schelling.studies.kinds"
    status = run(spec, tmp_path / "k3", workers=2, progress=False)
    assert status.done == 2 and status.failed == 0
    from schelling.sweep import load_table
    from schelling.wellmixed import WellMixed

    table = load_table(tmp_path / "k3").set_index("T")
    for T in (1, 2):
        jp = WellMixed(3, T).jamming_point(tol=1e-4, eigen=False, progress=False)
        assert table.loc[T, "has_transition"] == int(jp.has_transition)
        got = table.loc[T, "rho_c"]
        assert (math.isnan(got) and not jp.has_transition) or got == jp.rho_c
