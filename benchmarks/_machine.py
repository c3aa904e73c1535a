"""The machine a benchmark ran on, recorded in every result file as ``"machine": ...``.

Call :func:`start` when the benchmark begins (it notes the load average then) and
:func:`describe` when it writes its JSON (platform, processor, CPUs, memory, Python, numpy,
numba and schelling versions, the git commit if there is one, the process's niceness, the
load average at start and end). ``benchmarks/tables.py`` states it under every table of the pages.
"""

from __future__ import annotations

import os
import platform
import subprocess
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent

_START: list[float] | None = None


def _load() -> list[float]:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:  # pragma: no cover - not on every platform
        return []


def start() -> None:
    """Note the load average now, as the benchmark's start."""
    global _START
    _START = _load()


def _memory_gb() -> float | None:
    try:
        pages, size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):  # pragma: no cover
        return None
    return round(pages * size / 2**30, 1)


def _version(module: str) -> str | None:
    try:
        return __import__(module).__version__
    except ImportError:
        return None


def _git(*args: str) -> str | None:
    try:
        proc = subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True,
                              timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return proc.stdout.strip() if proc.returncode == 0 else None


def _git_commit() -> str | None:
    """The checkout's commit, marked ``+changes`` when the measured code (the package, the
    benchmark scripts) differs from it."""
    commit = _git("rev-parse", "--short", "HEAD")
    if commit and _git("status", "--porcelain", "--untracked-files=no", "--", "src",
                       "pyproject.toml", "benchmarks/_machine.py", "benchmarks/bench_*.py"):
        commit += "+changes"
    return commit or None


def describe() -> dict[str, Any]:
    """The machine and software, and the load average at the start and now (the end)."""
    end = _load()
    return {"platform": platform.platform(), "processor": platform.processor()
            or platform.machine(), "cpus": os.cpu_count(), "memory_gb": _memory_gb(),
            "python": platform.python_version(), "numpy": _version("numpy"),
            "numba": _version("numba"), "schelling": _version("schelling"),
            "git_commit": _git_commit(), "niceness": os.nice(0),
            "load_average_at_start": _START if _START is not None else end,
            "load_average_at_end": end}

