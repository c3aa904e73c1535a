"""``simulate_final`` (the command's path when it writes no file) and the gate of ``run_pairs``.

``simulate_final`` runs to t_max in one chunk and builds no Dataset; it must give exactly the
numbers of the recorded runs of ``simulate`` (and of a run stepped record by record here, with
the observables recomputed from the city), and the command must print the same JSON with and
without ``--out``.
"""

import json
import math

import numpy as np
import pytest

from schelling import rules
from schelling.cli import main
from schelling.lattice import Lattice, observables, stochastic

CASES = [
    (Lattice(24), 0.3, 30.0, {}),                                       # twin, keeps moving
    (Lattice(16), 0.08, 200.0, {}),                                     # twin, freezes
    (Lattice(20, rule="gauvin"), 0.2, 15.0, {}),                        # probabilities in (0, 1)
    (Lattice(20, rule="gauvin", destination="choose"), 0.2, 10.0, {}),
    (Lattice(20, rule="classic", wanted_count=3, boundary="free"), 0.25, 12.0, {}),
    (Lattice(20, schedule="sweep"), 0.2, 12.0, {}),
    (Lattice(20, rule=rules.logit(0.5, 3)), 0.2, 7.5, {"record_every": 2.0}),
]


def _same(a, b):
    """Equal, NaN equal to NaN (dicts and arrays element by element)."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.all((a == b) | (np.isnan(a) & np.isnan(b))))


def _stepped(lat, rho, t_max, seed, replicate, record_every=None):
    """One replicate stepped here along the default records; x, s and the unhappy fraction
    recomputed from the final city by :mod:`schelling.lattice.observables`."""
    sched = stochastic._schedule(lat, t_max, record_every, None, None,
                                 sum(lat.agent_counts(rho)) if lat.destination == "choose"
                                 else None)
    run = lat.run().start(rho, seed, replicate)
    for target in sched.record_steps:
        run.advance(int(target) - run.steps)
    grid = run.grid
    return {"x": observables.interface_density(lat, grid),
            "s": observables.segregation_coefficient(lat, grid),
            "unhappy": observables.unhappy_fraction(lat, grid),
            "frozen": run.frozen, "t_frozen": run.t_frozen}


@pytest.mark.parametrize("lat,rho,t_max,kw", CASES)
def test_simulate_final_gives_the_numbers_of_the_recorded_runs(lat, rho, t_max, kw):
    ens = lat.simulate(rho, t_max, replicates=3, seed=11, first_replicate=2, **kw)
    end = lat.simulate_final(rho, t_max, replicates=3, seed=11, first_replicate=2, **kw)
    assert _same(end.summary(), ens.summary())
    assert end.summary()["replicates"] == 3 and end.summary()["t_max"] == t_max
    for name in ("x_final", "s_final", "unhappy_final", "frozen", "t_frozen",
                 "replicate_ids", "snapshot_times"):
        assert _same(getattr(end, name), getattr(ens.final(), name)), name
    assert end.time_unit == ens.data.attrs["time_unit"]
    for k, rep in enumerate((2, 3, 4)):
        slow = _stepped(lat, rho, t_max, 11, rep, kw.get("record_every"))
        assert end.x_final[k] == pytest.approx(slow["x"], abs=1e-12)
        assert end.s_final[k] == pytest.approx(slow["s"], abs=1e-12)
        assert _same(end.unhappy_final[k], slow["unhappy"]) or \
            end.unhappy_final[k] == pytest.approx(slow["unhappy"], abs=1e-12)
        assert bool(end.frozen[k]) == slow["frozen"]
        assert _same(end.t_frozen[k], slow["t_frozen"])


def test_the_cases_include_a_frozen_and_a_moving_city():
    ends = [lat.simulate_final(rho, t, replicates=3, seed=11, first_replicate=2, **kw)
            for lat, rho, t, kw in CASES[:2]]
    assert not ends[0].frozen.any() and ends[1].frozen.all()


def test_the_comparison_catches_the_wrong_replicates():
    """A plausible mistake: numbering the replicates from 0, ignoring first_replicate."""
    lat, rho, t_max, _ = CASES[0]
    ens = lat.simulate(rho, t_max, replicates=3, seed=11, first_replicate=2)
    wrong = lat.simulate_final(rho, t_max, replicates=3, seed=11)  # replicates 0, 1, 2
    assert not _same(wrong.summary(), ens.summary())


def test_simulate_final_checks_its_arguments_as_simulate_does():
    lat = Lattice(20)
    for kw in ({"s_every": 3, "record_every": 2}, {"snapshots": [0, 50]},
               {"record_every": 0}, {"replicates": 0}):
        with pytest.raises(Exception) as want:
            lat.simulate(0.3, 20, seed=1, **kw)
        with pytest.raises(type(want.value), match=str(want.value)[:30]):
            lat.simulate_final(0.3, 20, seed=1, **kw)


def _payload(capsys, argv):
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("extra", [[], ["--rule", "gauvin", "--snapshots", "0,5"],
                                   ["--rho", "0.05", "--t-max", "150", "--L", "12"]])
def test_the_command_prints_the_same_with_and_without_a_file(capsys, tmp_path, extra):
    argv = ["simulate", "lattice", "--L", "20", "--rho", "0.2", "--t-max", "20",
            "--replicates", "3", "--seed", "5", *extra]
    plain = _payload(capsys, argv)
    written = _payload(capsys, [*argv, "--out", str(tmp_path / "r.nc")])
    assert plain.pop("out") is None and written.pop("out").endswith("r.nc")
    assert plain == written
    assert main(argv) == 0 and main([*argv, "--out", str(tmp_path / "s.nc")]) == 0
    lines_plain, lines_file = capsys.readouterr().out.strip().split("\n  written to ")
    assert lines_file.endswith("s.nc") and lines_plain.count("x(t_max=") == 2


def _gate_by_definition(tab):
    """gate[t, c] > 0 iff t is an agent's type, c a vacancy's state and (a factorised rule
    blind to the mover's own like neighbour) the destination factor is positive."""
    n_states = tab.dest.shape[1]
    want = np.zeros((3, n_states), dtype=bool)
    for t in (1, 2):
        for c in range(n_states):
            if c % 3 == 0:
                want[t, c] = tab.dest[t - 1, c] > 0 if tab.factorised and not tab.uses_like \
                    else True
    return want


def _wrong_gate(tab):
    """A plausible mistake: the destination factor alone (dest is 0 off vacancies), with the
    row of a vacant first site left open."""
    gate = np.zeros((3, tab.dest.shape[1]))
    gate[0] = 1.0
    gate[1:] = tab.dest
    return gate


@pytest.mark.parametrize("lat", [c[0] for c in CASES])
def test_the_gate_of_run_pairs(lat):
    tab = lat.tables
    gate = tab.pair_gate
    assert np.array_equal(gate > 0, _gate_by_definition(tab))
    assert not np.array_equal(_wrong_gate(tab) > 0, _gate_by_definition(tab))
    if tab.factorised and not tab.uses_like:  # the gate is the destination factor
        assert np.array_equal(gate[1:], np.where(gate[1:] > 0, tab.dest, 0.0))
    assert math.isfinite(gate.sum())


PROBE = """
import json, sys
from schelling.cli import main
assert main({argv!r}) == 0
print()
print(json.dumps(sorted(sys.modules)))
"""


def _modules_after(argv):
    """The modules loaded once the command has run in a fresh interpreter."""
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", PROBE.format(argv=argv)], capture_output=True,
                         text=True, check=True).stdout.splitlines()
    return {m.split(".")[0] for m in json.loads(out[-1])}


@pytest.mark.integration
def test_the_command_builds_a_dataset_only_to_write_one(tmp_path):
    argv = ["simulate", "lattice", "--L", "20", "--rho", "0.2", "--t-max", "5", "--seed", "1"]
    plain = _modules_after(argv)
    assert "numba" in plain and not {"xarray", "dask"} & plain
    assert "xarray" in _modules_after([*argv, "--out", str(tmp_path / "r.nc")])  # it can see it
