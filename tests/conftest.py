"""For every test: the test-only sweep kinds (tests/plugins/schelling_test_kinds.py), seen by
this process and by every process a sweep starts (through ``$PYTHONPATH`` and
``$SCHELLING_SWEEP_PLUGINS``)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

PLUGINS = str(Path(__file__).resolve().parent / "plugins")
if PLUGINS not in sys.path:
    sys.path.insert(0, PLUGINS)
_path = os.environ.get("PYTHONPATH", "")
if PLUGINS not in _path.split(os.pathsep):
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (PLUGINS, _path) if p)
os.environ["SCHELLING_SWEEP_PLUGINS"] = "schelling_test_kinds"

import schelling_test_kinds  # noqa: E402, F401  (registers test.random_walk, test.fail)

#: Files whose every test is of one kind (path under tests/ -> marker).
_MARKED = {
    "statistical/": "statistical",
    "explore/test_browser.py": "browser",
    "cli/test_startup.py": "integration",
    "explore/test_cli.py": "integration",
    "sweep/test_sweep_backends.py": "integration",
    "sweep/test_sweep_dask_faults.py": "integration",
    "sweep/test_sweep_kill.py": "integration",
    "sweep/test_sweep_extra.py": "integration",
    "sweep/test_map_calls.py": "integration",
    "studies/test_study_cli.py": "integration",
}


def pytest_collection_modifyitems(config, items):
    import pytest

    root = Path(__file__).resolve().parent
    for item in items:
        try:
            where = Path(item.path).resolve().relative_to(root).as_posix()
        except ValueError:
            continue
        for prefix, marker in _MARKED.items():
            if where.startswith(prefix):
                item.add_marker(getattr(pytest.mark, marker))
