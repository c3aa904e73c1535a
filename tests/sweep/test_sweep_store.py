"""The sweep folder: atomic task files, resuming, refusing a changed sweep, the lock."""

from __future__ import annotations

import json

import pytest

from schelling.errors import SchellingError
from schelling.sweep import SweepStore, collect, load_spec, parse_toml, run, status


def test_run_stores_one_whole_file_per_task(write, tmp_path, RANDOM_WALK):
    out = tmp_path / "out"
    result = run(load_spec(write(RANDOM_WALK)), out, workers=1, progress=False)
    assert (result.total, result.done, result.failed, result.left) == (18, 18, 0, 0)
    files = sorted((out / "tasks").glob("*/*.done.json"))
    assert len(files) == 18
    record = json.loads(files[0].read_text())
    for key in ("task_id", "params", "seed", "replicate", "schelling_version", "scalars",
                "series", "elapsed", "started"):
        assert key in record
    assert files[0].name == record["task_id"] + ".done.json"
    meta = json.loads((out / "sweep.json").read_text())
    assert meta["spec"]["sweep"]["seed"] == 2012
    assert meta["source"] == RANDOM_WALK
    assert load_spec(out / "sweep.toml") == load_spec(write(RANDOM_WALK))  # canonical copy


def test_rerun_skips_what_is_done(write, tmp_path, RANDOM_WALK):
    out = tmp_path / "out"
    spec = load_spec(write(RANDOM_WALK))
    first = run(spec, out, workers=1, progress=False, limit=5)
    assert (first.ran, first.done, first.left) == (5, 5, 13)
    stamp = {p.name: p.stat().st_mtime_ns for p in (out / "tasks").glob("*/*.json")}
    second = run(spec, out, workers=1, progress=False)
    assert (second.ran, second.done, second.left) == (13, 18, 0)
    after = {p.name: p.stat().st_mtime_ns for p in (out / "tasks").glob("*/*.json")}
    assert all(after[name] == t for name, t in stamp.items())  # untouched
    assert run(spec, out, workers=1, progress=False).ran == 0


def test_changed_sweep_in_existing_folder_is_refused(write, tmp_path, RANDOM_WALK):
    out = tmp_path / "out"
    run(load_spec(write(RANDOM_WALK)), out, workers=1, progress=False, limit=2)
    changed = parse_toml(RANDOM_WALK.replace("n_steps = 30", "n_steps = 31"))
    with pytest.raises(SchellingError, match=r"fixed.n_steps 30 -> 31") as info:
        run(changed, out, workers=1, progress=False)
    assert "\n" not in str(info.value)
    reseeded = parse_toml(RANDOM_WALK.replace("seed = 2012", "seed = 2013"))
    with pytest.raises(SchellingError, match="different sweep"):
        run(reseeded, out, workers=1, progress=False)
    # the name may change; a sweep without a seed adopts the folder's
    renamed = parse_toml(RANDOM_WALK.replace("[sweep]", "[sweep]\nname = 'walks'")
                         .replace("seed = 2012\n", ""))
    assert renamed.seed is None
    resumed = run(renamed, out, workers=1, progress=False)
    assert (resumed.seed, resumed.ran, resumed.left) == (2012, 16, 0)


def test_unseeded_sweep_draws_and_records_a_seed(tmp_path, RANDOM_WALK):
    spec = parse_toml(RANDOM_WALK.replace("seed = 2012\n", ""))
    result = run(spec, tmp_path / "a", workers=1, progress=False, limit=1)
    assert isinstance(result.seed, int)
    assert SweepStore(tmp_path / "a").read_spec().seed == result.seed


def test_folder_that_is_not_a_sweep_is_refused(write, tmp_path, RANDOM_WALK):
    out = tmp_path / "busy"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    with pytest.raises(SchellingError, match="not a sweep folder"):
        run(load_spec(write(RANDOM_WALK)), out, workers=1, progress=False)
    with pytest.raises(SchellingError, match="not a sweep folder"):
        status(tmp_path / "nothing")


def test_stray_temporary_files_are_ignored_and_removed(write, tmp_path, RANDOM_WALK):
    out = tmp_path / "out"
    spec = load_spec(write(RANDOM_WALK))
    run(spec, out, workers=1, progress=False, limit=3)
    shard = next((out / "tasks").iterdir())
    stray = shard / ".tmp-abc123"
    stray.write_text('{"task_id": "half a rec')  # what a killed write would leave
    assert status(out).done == 3
    run(spec, out, workers=1, progress=False)
    assert not stray.exists()
    assert collect(out).done == 18


def test_second_runner_on_one_folder_is_refused(write, tmp_path, RANDOM_WALK):
    out = tmp_path / "out"
    spec = load_spec(write(RANDOM_WALK))
    store = SweepStore(out)
    store.open(spec)
    store.lock()
    try:
        with pytest.raises(SchellingError, match="another run is using"):
            run(spec, out, workers=1, progress=False)
    finally:
        store.unlock()
    assert run(spec, out, workers=1, progress=False).done == 18


def test_failures_are_recorded_and_retried_on_request(write, tmp_path, FAILING):
    out = tmp_path / "out"
    spec = load_spec(write(FAILING))
    result = run(spec, out, workers=1, progress=False)
    assert (result.done, result.failed, result.left) == (6, 2, 0)
    assert {f.point["x"] for f in result.failures} == {3.0}
    assert {f.replicate for f in result.failures} == {0, 1}
    assert all("told to fail at x=3.0" in f.error for f in result.failures)
    failed = sorted((out / "tasks").glob("*/*.failed.json"))
    assert len(failed) == 2
    record = json.loads(failed[0].read_text())
    assert record["status"] == "failed" and "RuntimeError" in record["error"]
    assert "Traceback" in record["traceback"]
    assert run(spec, out, workers=1, progress=False).ran == 0  # failures are not rerun
    again = run(spec, out, workers=1, progress=False, retry_failed=True)
    assert (again.ran, again.failed) == (2, 2)


def test_interrupted_run_releases_the_folder_and_resumes(write, tmp_path, RANDOM_WALK):
    out = tmp_path / "out"
    spec = load_spec(write(RANDOM_WALK))
    seen = []

    def interrupt_after_three(record):
        seen.append(record["task_id"])
        if len(seen) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run(spec, out, workers=2, progress=False, on_record=interrupt_after_three)
    assert status(out).done == 3  # stored before the callback saw them
    rest = run(spec, out, workers=1, progress=False)  # the lock was released
    assert (rest.ran, rest.done) == (15, 18)
