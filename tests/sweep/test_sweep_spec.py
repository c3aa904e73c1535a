"""The sweep file: parsing, ranges, validation messages, task identities and seeds."""

from __future__ import annotations

import pytest

from schelling.errors import SchellingError
from schelling.seeds import task_seed
from schelling.sweep import SweepSpec, load_spec, parse_toml
from schelling.sweep.spec import spec_from_options


def test_random_walk_spec_expands_grid_and_ranges(write, RANDOM_WALK):
    spec = load_spec(write(RANDOM_WALK))
    assert spec.kind == "test.random_walk"
    assert spec.grid == {"drift": [0.0, 0.25], "sigma": [0.5, 1.0, 1.5]}
    assert spec.fixed == {"n_steps": 30}
    assert spec.times == [0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0]
    assert (spec.n_points, spec.n_tasks) == (6, 18)
    tasks = list(spec.tasks())
    assert len(tasks) == 18
    assert [t["index"] for t in tasks] == list(range(18))
    # last axis fastest, replicates innermost
    assert tasks[0]["params"] == {"n_steps": 30, "drift": 0.0, "sigma": 0.5}
    assert tasks[3]["params"] == {"n_steps": 30, "drift": 0.0, "sigma": 1.0}
    assert tasks[9]["params"]["drift"] == 0.25
    assert len({t["task_id"] for t in tasks}) == 18
    assert len({t["seed"] for t in tasks}) == 18


def test_task_seed_depends_on_identity_not_order():
    base = {"sweep": {"kind": "test.random_walk", "seed": 5, "replicates": 2},
            "grid": {"drift": [0.0, 0.5, 1.0], "sigma": [1.0, 2.0]}}
    flipped = {"sweep": base["sweep"],
               "grid": {"sigma": [2.0, 1.0], "drift": [1.0, 0.0, 0.5]}}
    a = {(t["task_id"], t["seed"]) for t in SweepSpec.from_dict(base).with_seed(5).tasks()}
    b = {(t["task_id"], t["seed"]) for t in SweepSpec.from_dict(flipped).with_seed(5).tasks()}
    assert a == b
    task = next(SweepSpec.from_dict(base).tasks())
    assert task["seed"] == task_seed(5, task["params"], 0)
    # the sweep seed matters
    other = {t["seed"] for t in SweepSpec.from_dict(base).with_seed(6).tasks()}
    assert not other & {s for _, s in a}


def test_int_and_float_spellings_give_one_identity():
    a = SweepSpec.from_dict({"sweep": {"kind": "test.random_walk", "seed": 1},
                             "fixed": {"n_steps": 10.0, "sigma": 1}})
    b = SweepSpec.from_dict({"sweep": {"kind": "test.random_walk", "seed": 1},
                             "fixed": {"n_steps": 10, "sigma": 1.0}})
    assert a.fixed == b.fixed == {"n_steps": 10, "sigma": 1.0}
    assert type(a.fixed["n_steps"]) is int and type(a.fixed["sigma"]) is float
    assert next(a.tasks())["task_id"] == next(b.tasks())["task_id"]


def test_range_forms():
    def grid(value):
        return SweepSpec.from_dict({"sweep": {"kind": "test.random_walk"},
                                    "grid": {"sigma": value}}).grid["sigma"]

    assert grid({"start": 0.1, "stop": 0.3, "step": 0.1}) == [0.1, 0.2, 0.3]
    assert grid({"start": 1, "stop": 100, "num": 3, "log": True}) == [1.0, 10.0, 100.0]
    assert grid({"start": 0, "stop": 1, "num": 4}) == [0.0, 0.333333333333, 0.666666666667, 1.0]
    steps = SweepSpec.from_dict({"sweep": {"kind": "test.random_walk"},
                                 "grid": {"n_steps": {"start": 10, "stop": 30, "step": 10}}})
    assert steps.grid["n_steps"] == [10, 20, 30]
    assert SweepSpec.from_dict({"sweep": {"kind": "test.random_walk"}}).n_tasks == 1


BAD = [
    ("[sweep]\nkind = 'test.random_walk'\nreplicate = 3\n", "'replicate'"),
    ("[sweep]\nkind = 'test.random_walk'\n[grid]\nsigmaa = [1, 2]\n", "'sigmaa'"),
    ("[sweep]\nkind = 'test.random_walk'\n[fixed]\nn_steps = 'ten'\n", "n_steps = 'ten'"),
    ("[sweep]\nkind = 'test.random_walk'\n[grid]\nn_steps = [10, 0]\n", "n_steps=0"),
    ("[sweep]\nkind = 'test.random_walk'\n[grid]\nsigma = 1.0\n", "sigma = 1.0"),
    ("[sweep]\nkind = 'test.random_walk'\n[grid]\nsigma = []\n", "sigma"),
    ("[sweep]\nkind = 'test.random_walk'\n[grid]\nsigma = [1, 1.0]\n", "1.0"),
    ("[sweep]\nkind = 'test.random_walk'\n[grid]\nsigma = {start = 0, stop = 1}\n", "sigma"),
    ("[sweep]\nkind = 'test.random_walk'\n[grid]\nsigma = {start = 0, stop = 1, nun = 3}\n",
     "'nun'"),
    ("[sweep]\nkind = 'test.random_walk'\n[fixed]\nsigma = 1\n[grid]\nsigma = [1, 2]\n",
     "'sigma'"),
    ("[sweep]\nkind = 'nope.simulate'\n", "'nope.simulate'"),
    ("[sweep]\nreplicates = 2\n", "'kind'"),
    ("[sweep]\nkind = 'test.random_walk'\nreplicates = 0\n", "replicates"),
    ("[sweep]\nkind = 'test.random_walk'\nseed = -1\n", "seed"),
    ("[sweep]\nkind = 'test.random_walk'\nrecord = 'everything'\n", "'everything'"),
    ("[sweep]\nkind = 'test.random_walk'\ntimes = [0, 1]\n", "times"),
    ("[sweep]\nkind = 'test.random_walk'\n[grids]\nsigma = [1]\n", "'grids'"),
    ("kind = 'test.random_walk'\n", "'kind' belongs in the [sweep] table"),
    ("[sweep]\nkind = 'test.fail'\n", "'x'"),
    ("[sweep\nkind = 'test.fail'\n", "not valid TOML"),
]


@pytest.mark.parametrize(("text", "named"), BAD)
def test_bad_sweep_files_give_one_line_naming_the_problem(text, named):
    with pytest.raises(SchellingError) as info:
        parse_toml(text, path="bad.toml")
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("bad.toml: ")
    assert named in message


def test_close_key_is_suggested():
    with pytest.raises(SchellingError, match="did you mean 'replicates'"):
        parse_toml("[sweep]\nkind = 'test.random_walk'\nreplicate = 3\n")


def test_missing_file():
    with pytest.raises(SchellingError, match="no such sweep file"):
        load_spec("/nonexistent/sweep.toml")


def test_options_merge_over_a_file():
    data = {"sweep": {"kind": "test.random_walk", "seed": 1},
            "fixed": {"sigma": 1.0}, "grid": {"drift": [0, 1]}}
    merged = spec_from_options(data, grid={"sigma": [1, 2]}, fixed={"drift": 0.5},
                               replicates=4)
    spec = SweepSpec.from_dict(merged)
    assert spec.grid == {"sigma": [1.0, 2.0]}
    assert spec.fixed == {"drift": 0.5}
    assert spec.replicates == 4 and spec.seed == 1
    assert data["grid"] == {"drift": [0, 1]}  # the input is not modified


def test_user_kind_by_import_path():
    spec = SweepSpec.from_dict({"sweep": {"kind": "schelling_test_kinds:fail", "seed": 1},
                                "fixed": {"x": 2, "fail_at": 0}})
    assert spec.stochastic
    from schelling.sweep import execute

    record = execute(next(spec.tasks()))
    assert record["status"] == "done" and record["scalars"]["y"] == 4
    with pytest.raises(SchellingError, match="cannot import"):
        SweepSpec.from_dict({"sweep": {"kind": "schelling.nothing_here:f"}})


def test_canonical_toml_reads_back_to_the_same_sweep(write, RANDOM_WALK):
    spec = load_spec(write(RANDOM_WALK))
    assert parse_toml(spec.to_toml()) == spec
    odd = SweepSpec.from_dict({
        "sweep": {"kind": "wellmixed.meanfield", "name": 'quote " and \\ back'},
        "fixed": {"method": "euler", "dt": 1e-05},
        "grid": {"rho": {"start": 0.02, "stop": 0.5, "num": 3, "log": True}, "T": [2, 3]},
    })
    assert parse_toml(odd.to_toml()) == odd
    assert odd.grid["rho"] == [0.02, 0.1, 0.5]
