"""A sweep: what to run, over which grid, how many replicates, with which seed.

A sweep is written as a TOML file (or the same options on the command line)::

    [sweep]
    kind = "wellmixed.simulate"      # a task kind: see `schelling sweep kinds`
    replicates = 4                   # per parameter point (1 for deterministic kinds)
    seed = 20120412                  # the one sweep seed (omit: one is drawn and recorded)
    record = "final"                 # "final" (scalars only) or "series" (time series too)
    times = {start = 0, stop = 100, num = 101}   # time grid of the series (optional)

    [fixed]                          # parameters shared by every task
    K = 9
    T = 3

    [grid]                           # swept parameters: their product is the grid
    rho = [0.05, 0.08, 0.1]
    N = {start = 100, stop = 1000, num = 3, log = true}   # or {start, stop, step}

Every task's seed is ``schelling.seeds.task_seed(seed, params, replicate)`` with
``params`` the task's explicit parameters (fixed and swept, not the defaults):
it depends on what the task is, never on when or where it runs.
"""

from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import math
import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SchellingError
from ..seeds import task_seed
from .limits import MAX_AXIS_VALUES, MAX_CHECKED_POINTS, MAX_TASKS
from .tasks import REQUIRED, TaskKind, get_kind

SWEEP_KEYS = ("kind", "name", "description", "replicates", "seed", "record", "times")
TABLES = ("sweep", "fixed", "grid")
RECORDS = ("final", "series")


def _unknown(what: str, key: str, allowed: tuple[str, ...] | list[str]) -> SchellingError:
    close = difflib.get_close_matches(key, list(allowed), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return SchellingError(f"unknown {what} {key!r}{hint}; allowed: {', '.join(allowed)}")


def _clean_float(value: float) -> float:
    """Round a computed grid value to 12 significant digits (0.30000000000000004 -> 0.3)."""
    if value == 0 or not math.isfinite(value):
        return float(value)
    return float(f"{value:.12g}")


def _range_values(name: str, spec: Mapping[str, Any]) -> list[Any]:
    """Expand ``{start, stop, num[, log]}`` or ``{start, stop, step}`` into a list."""
    where = f"[grid] {name}"
    allowed = ("start", "stop", "num", "step", "log")
    for key in spec:
        if key not in allowed:
            raise _unknown(f"key in {where} =", key, allowed)
    for key in ("start", "stop"):
        if key not in spec:
            raise SchellingError(f"{where} needs '{key}' (a range is {{start, stop, num}} "
                                 "or {start, stop, step})")
        if isinstance(spec[key], bool) or not isinstance(spec[key], int | float):
            raise SchellingError(f"{where}: {key} must be a number; got {spec[key]!r}")
        if not math.isfinite(spec[key]):
            raise SchellingError(f"{where}: {key} must be finite; got {spec[key]!r}")
    start, stop = spec["start"], spec["stop"]
    if ("num" in spec) == ("step" in spec):
        raise SchellingError(f"{where}: give exactly one of 'num' and 'step'")
    log = spec.get("log", False)
    if not isinstance(log, bool):
        raise SchellingError(f"{where}: log must be true or false; got {log!r}")
    if "num" in spec:
        num = spec["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise SchellingError(f"{where}: num must be a positive integer; got {num!r}")
        _check_axis_size(where, num)
        if log:
            if start <= 0 or stop <= 0:
                raise SchellingError(f"{where}: a log range needs start and stop > 0")
            values = np.geomspace(start, stop, num)
        else:
            values = np.linspace(start, stop, num)
        if isinstance(start, int) and isinstance(stop, int) and all(
            float(v).is_integer() for v in np.round(values, 9)
        ):
            return [round(float(v)) for v in values]
        return [_clean_float(v) for v in values]
    step = spec["step"]
    if log:
        raise SchellingError(f"{where}: log = true goes with num, not step")
    if isinstance(step, bool) or not isinstance(step, int | float) or step == 0 \
            or not math.isfinite(step):
        raise SchellingError(f"{where}: step must be a finite, non-zero number; got {step!r}")
    n = math.floor((stop - start) / step + 1e-9) + 1
    _check_axis_size(where, n)
    if n < 1:
        raise SchellingError(f"{where}: no value from start={start} to stop={stop} "
                             f"in steps of {step}")
    if all(isinstance(v, int) for v in (start, stop, step)):
        return [start + i * step for i in range(n)]
    return [_clean_float(start + i * step) for i in range(n)]


def _check_axis_size(where: str, n: int) -> None:
    if n > MAX_AXIS_VALUES:
        raise SchellingError(f"{where}: the range has {n:.3g} values, more than "
                             f"{MAX_AXIS_VALUES:,} an axis may hold")


def check_task_count(spec: SweepSpec, yes: bool = False, max_tasks: int = MAX_TASKS) -> None:
    """Refuse a sweep of more than ``max_tasks`` tasks unless confirmed (``yes``)."""
    if spec.n_tasks > max_tasks and not yes:
        raise SchellingError(f"this sweep has {spec.n_tasks:,} tasks ({spec.n_points:,} "
                             f"points x {spec.replicates:,} replicates), more than "
                             f"{max_tasks:,}: pass --yes (run(..., yes=True)) to run it")


def _grid_values(name: str, value: Any) -> list[Any]:
    if isinstance(value, list):
        if not value:
            raise SchellingError(f"[grid] {name} is an empty list: give at least one value")
        values = list(value)
    elif isinstance(value, Mapping):
        values = _range_values(name, value)
    else:
        raise SchellingError(f"[grid] {name} = {value!r} is a single value: put it in [fixed], "
                             f"or write a list [{value!r}] or a range {{start, stop, num}}")
    for v in values:
        if isinstance(v, list | Mapping):
            raise SchellingError(f"[grid] {name}: values must be numbers or strings; got {v!r}")
    return values


def _times(value: Any) -> list[float] | None:
    if value is None:
        return None
    if isinstance(value, Mapping):
        values = [float(v) for v in _range_values("times", value)]
    elif isinstance(value, list) and value:
        try:
            values = [float(v) for v in value]
        except (TypeError, ValueError):
            raise SchellingError(f"[sweep] times must be numbers; got {value!r}") from None
    else:
        raise SchellingError(f"[sweep] times must be a list of times or {{start, stop, num}}; "
                             f"got {value!r}")
    if any(b <= a for a, b in itertools.pairwise(values)) or not all(map(math.isfinite, values)):
        raise SchellingError("[sweep] times must be finite and strictly increasing")
    return values


def task_id(kind: str, params: Mapping[str, Any], replicate: int) -> str:
    """A stable name for a task: a hash of its kind, explicit parameters and replicate."""
    text = json.dumps({"kind": kind, "params": dict(params), "replicate": int(replicate)},
                      sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def _check_tables(data: Mapping[str, Any]) -> None:
    """The top-level tables of a sweep: only known ones, each a table."""
    for key in data:
        if key not in TABLES:
            if key in SWEEP_KEYS:
                raise SchellingError(f"{key!r} belongs in the [sweep] table")
            raise _unknown("table", key, TABLES)
    for table in TABLES:
        if table in data and not isinstance(data[table], Mapping):
            raise SchellingError(f"{table!r} must be a table ([{table}])")


def _parameters(kind: TaskKind, data: Mapping[str, Any]
                ) -> tuple[dict[str, Any], dict[str, list[Any]]]:
    """The [fixed] and [grid] parameters of a sweep, coerced and checked against ``kind``."""
    fixed_raw = dict(data.get("fixed", {}))
    grid_raw = dict(data.get("grid", {}))
    both = sorted(set(fixed_raw) & set(grid_raw))
    if both:
        raise SchellingError(f"parameter {both[0]!r} is in both [fixed] and [grid]: "
                             "keep it in one")
    fixed = {k: _coerce(kind, "fixed", k, v) for k, v in fixed_raw.items()}
    grid = {}
    for k, v in grid_raw.items():
        values = [_coerce(kind, "grid", k, x) for x in _grid_values(k, v)]
        seen = set()
        for x in values:
            if x in seen:
                raise SchellingError(f"[grid] {k}: the value {x!r} appears twice")
            seen.add(x)
        grid[k] = values
    declared = kind.params
    if declared is not None:
        missing = [k for k, p in declared.items()
                   if p.default is REQUIRED and k not in fixed and k not in grid]
        if missing:
            raise SchellingError(f"kind {kind.name!r} needs parameter {missing[0]!r}: "
                                 "put it in [fixed] or [grid]")
    return fixed, grid


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: kind, fixed parameters, grid axes, replicates, seed, what to record.

    Build one with :func:`load_spec` (a TOML file) or :meth:`from_dict`. ``seed``
    is ``None`` until a run draws one (:meth:`with_seed`).
    """

    kind: str
    fixed: dict[str, Any]
    grid: dict[str, list[Any]]
    replicates: int = 1
    seed: int | None = None
    record: str = "final"
    times: list[float] | None = None
    name: str = ""
    description: str = ""
    source: str | None = field(default=None, compare=False, repr=False)
    source_path: str | None = field(default=None, compare=False, repr=False)

    # ---- construction -------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, source: str | None = None,
                  source_path: str | None = None) -> SweepSpec:
        """Validate a sweep given as nested dicts (the TOML file's structure).

        >>> spec = SweepSpec.from_dict({"sweep": {"kind": "wellmixed.simulate", "replicates": 4},
        ...                             "fixed": {"N": 1000, "t_max": 100},
        ...                             "grid": {"rho": [0.07, 0.08, 0.09]}})
        >>> spec.n_points, spec.n_tasks
        (3, 12)
        >>> next(spec.with_seed(1).tasks())["params"]
        {'N': 1000, 't_max': 100.0, 'rho': 0.07}
        """
        _check_tables(data)
        sweep = dict(data.get("sweep", {}))
        for key in sweep:
            if key not in SWEEP_KEYS:
                raise _unknown("key in [sweep]:", key, SWEEP_KEYS)
        if "kind" not in sweep:
            raise SchellingError("[sweep] needs 'kind', the task to run (e.g. kind = "
                                 "\"wellmixed.meanfield\"); see `schelling sweep kinds`")
        if not isinstance(sweep["kind"], str):
            raise SchellingError(f"[sweep] kind must be a string; got {sweep['kind']!r}")
        kind = get_kind(sweep["kind"])

        replicates = sweep.get("replicates", 1)
        if isinstance(replicates, bool) or not isinstance(replicates, int) or replicates < 1:
            raise SchellingError(f"[sweep] replicates must be a positive integer; "
                                 f"got {replicates!r}")
        if not kind.stochastic and replicates != 1:
            raise SchellingError(f"kind {kind.name!r} is deterministic (it takes no seed): "
                                 f"replicates must be 1; got {replicates}")
        seed = sweep.get("seed")
        if seed is not None and not kind.stochastic:
            raise SchellingError(f"kind {kind.name!r} is deterministic: it takes no seed "
                                 "(remove seed from [sweep])")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)
                                 or seed < 0):
            raise SchellingError(f"[sweep] seed must be a non-negative integer; got {seed!r}")
        record = sweep.get("record", "final")
        if record not in RECORDS:
            raise SchellingError(f"[sweep] record must be one of {', '.join(RECORDS)}; "
                                 f"got {record!r}")
        times = _times(sweep.get("times"))
        if times is not None and record != "series":
            raise SchellingError("[sweep] times is the grid of recorded series: "
                                 "it needs record = \"series\"")
        for key in ("name", "description"):
            if not isinstance(sweep.get(key, ""), str):
                raise SchellingError(f"[sweep] {key} must be a string")

        fixed, grid = _parameters(kind, data)
        spec = cls(kind=kind.name, fixed=fixed, grid=grid, replicates=replicates, seed=seed,
                   record=record, times=times, name=sweep.get("name", ""),
                   description=sweep.get("description", ""), source=source,
                   source_path=source_path)
        spec.check_points(kind)
        return spec

    def check_points(self, kind: TaskKind | None = None) -> None:
        """Run the kind's parameter check on every grid point (up to a cap)."""
        kind = kind or get_kind(self.kind)
        if kind.check is None and kind.params is None:
            return
        for params in itertools.islice(self.points(), MAX_CHECKED_POINTS):
            try:
                kind.validate(params)
            except SchellingError as err:
                swept = {k: params[k] for k in self.grid}
                where = f" at the grid point {_fmt(swept)}" if swept else ""
                raise SchellingError(f"{err}{where}") from None

    def with_seed(self, seed: int) -> SweepSpec:
        return replace(self, seed=int(seed))

    # ---- the grid and its tasks --------------------------------------------------------
    @property
    def n_points(self) -> int:
        return math.prod(len(v) for v in self.grid.values())

    @property
    def n_tasks(self) -> int:
        return self.n_points * self.replicates

    @property
    def stochastic(self) -> bool:
        return get_kind(self.kind).stochastic

    def points(self) -> Iterator[dict[str, Any]]:
        """The explicit parameters of each grid point, in grid order (last axis fastest)."""
        names = list(self.grid)
        for values in itertools.product(*self.grid.values()):
            yield {**self.fixed, **dict(zip(names, values))}

    def tasks(self) -> Iterator[dict[str, Any]]:
        """Every task of the sweep (a plain, picklable dict), lazily, in grid order."""
        stochastic = self.stochastic
        if stochastic and self.seed is None:
            raise SchellingError("the sweep has no seed yet: call with_seed(...) first")
        index = 0
        module = get_kind(self.kind).module
        for point_index, params in enumerate(self.points()):
            for r in range(self.replicates):
                yield {
                    "task_id": task_id(self.kind, params, r),
                    "index": index,
                    "point": point_index,
                    "kind": self.kind,
                    "params": params,
                    "replicate": r,
                    "seed": task_seed(self.seed, params, r)  # type: ignore[arg-type]
                    if stochastic else None,
                    "record": self.record,
                    "times": self.times,
                    "module": module,
                }
                index += 1

    # ---- serialisation --------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The canonical form (the TOML structure, ranges expanded): stored in the sweep folder."""
        sweep: dict[str, Any] = {"kind": self.kind, "replicates": self.replicates,
                                 "record": self.record}
        if self.seed is not None:
            sweep["seed"] = self.seed
        if self.times is not None:
            sweep["times"] = list(self.times)
        if self.name:
            sweep["name"] = self.name
        if self.description:
            sweep["description"] = self.description
        return {"sweep": sweep, "fixed": dict(self.fixed), "grid": {k: list(v) for k, v in
                                                                    self.grid.items()}}

    def to_toml(self) -> str:
        """The canonical sweep as a TOML file (``schelling sweep run`` reads it back as is)."""
        lines = ["# the canonical form of this sweep (ranges expanded), written by schelling"]
        for table, values in self.to_dict().items():
            lines.append(f"\n[{table}]")
            lines.extend(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in values.items())
        return "\n".join(lines) + "\n"

    def identity(self) -> dict[str, Any]:
        """What must match for a sweep folder to be resumed (name and description may change)."""
        d = self.to_dict()
        d["sweep"].pop("name", None)
        d["sweep"].pop("description", None)
        return d


def _toml_key(key: str) -> str:
    return key if key.replace("_", "").replace("-", "").isalnum() else json.dumps(key)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        text = repr(value)
        return text if any(c in text for c in ".en") else text + ".0"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise SchellingError(f"cannot write {value!r} to a sweep file")


def _fmt(params: Mapping[str, Any]) -> str:
    return ", ".join(f"{k}={v!r}" for k, v in params.items())


def _coerce(kind: TaskKind, table: str, key: str, value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        raise SchellingError(f"[{table}] {key} = {value!r}: a parameter must be finite")
    declared = kind.params
    if declared is None:
        if isinstance(value, list | Mapping) and table == "fixed":
            raise SchellingError(f"[fixed] {key} must be a number or a string; got {value!r}")
        return value
    if key not in declared:
        raise _unknown(f"parameter in [{table}] for kind {kind.name!r}:", key,
                       list(declared.names))
    try:
        return declared[key].coerce(value)
    except SchellingError as err:
        raise SchellingError(f"[{table}] {key} = {value!r}: {err}") from None


def parse_toml(text: str, *, path: str | None = None) -> SweepSpec:
    """Parse and validate the text of a sweep file."""
    where = path or "sweep file"
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SchellingError(f"{where}: not valid TOML: {err}") from None
    try:
        return SweepSpec.from_dict(data, source=text, source_path=path)
    except SchellingError as err:
        raise SchellingError(f"{where}: {err}") from None


def read_sweep_file(path: str | Path) -> str:
    """The text of a sweep file, or a one-line error saying why it cannot be read."""
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SchellingError(f"no such sweep file: {str(path)!r}") from None
    except (OSError, UnicodeDecodeError) as err:
        raise SchellingError(f"cannot read sweep file {str(path)!r}: {err}") from None


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a TOML sweep file."""
    return parse_toml(read_sweep_file(path), path=str(path))


def spec_from_options(data: Mapping[str, Any] | None = None, *, kind: str | None = None,
                      fixed: Mapping[str, Any] | None = None,
                      grid: Mapping[str, Any] | None = None,
                      **sweep: Any) -> dict[str, Any]:
    """Merge command-line options over a sweep's nested dict (options win)."""
    out: dict[str, Any] = {t: dict(v) for t, v in (data or {}).items()}
    out.setdefault("sweep", {})
    out.setdefault("fixed", {})
    out.setdefault("grid", {})
    if kind is not None:
        out["sweep"]["kind"] = kind
    for key, value in sweep.items():
        if value is not None:
            out["sweep"][key] = value
    for key, value in (fixed or {}).items():
        out["grid"].pop(key, None)
        out["fixed"][key] = value
    for key, value in (grid or {}).items():
        out["fixed"].pop(key, None)
        out["grid"][key] = value
    return {k: v for k, v in out.items() if v or k == "sweep"}
