"""What the sweep tests share: small sweep files on the test kinds (tests/plugins)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

_RANDOM_WALK = """
[sweep]
kind = "test.random_walk"
replicates = 3
seed = 2012
record = "series"
times = {start = 0, stop = 30, num = 7}

[fixed]
n_steps = 30

[grid]
drift = [0.0, 0.25]
sigma = {start = 0.5, stop = 1.5, num = 3}
"""

_FAILING = """
[sweep]
kind = "test.fail"
replicates = 2
seed = 7

[grid]
x = [1, 2, 3, 4]

[fixed]
fail_at = 3
"""


_SLOW = """
[sweep]
kind = "test.random_walk"
replicates = 4
seed = 99
record = "series"

[fixed]
n_steps = 20
sleep = 0.04

[grid]
sigma = [0.5, 1.0, 2.0, 4.0, 8.0]
drift = [-1, 0, 1]
"""  # 60 tasks of ~40 ms: about 1.2 s on 2 workers


@pytest.fixture(scope="session")
def SLOW() -> str:
    """60 random walks of ~40 ms each (they sleep): slow enough to be stopped part-way."""
    return _SLOW


@pytest.fixture(scope="session")
def RANDOM_WALK() -> str:
    """A small sweep of seeded random walks: 2 x 3 points x 3 replicates, with series."""
    return _RANDOM_WALK


@pytest.fixture(scope="session")
def FAILING() -> str:
    """test.fail on x = 1..4 with 2 replicates: the two tasks at x = 3 fail."""
    return _FAILING


@pytest.fixture
def write(tmp_path: Path):
    """write(text, name) -> the path of a sweep file holding ``text``."""

    def _write(text: str, name: str = "sweep.toml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return _write


def _numbers(table: pd.DataFrame) -> pd.DataFrame:
    return table.drop(columns=["elapsed"]).reset_index(drop=True)


@pytest.fixture
def numbers():
    """numbers(table): the table without the columns that may differ between runs (timing)."""
    return _numbers
