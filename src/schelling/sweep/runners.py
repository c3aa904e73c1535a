"""Where a sweep's tasks run: in this process, in local worker processes, or on Dask.

All backends run :func:`schelling.sweep.tasks.execute` on plain-dict tasks and
hand the records back to this process, which stores each one (atomically) the
moment it arrives. Tasks are generated lazily and at most a few batches per
worker are in flight at any time, so a sweep of a million tasks never sits in
memory, and a killed run loses only the tasks that were running. Tiny tasks
travel in batches sized from their measured run time (:class:`Batcher`), so the
round trip to a worker is paid once per ~20 ms (local) or ~100 ms (Dask) of work.

- ``workers=1``: in this process, one task after another.
- ``workers=N``: a :class:`concurrent.futures.ProcessPoolExecutor` with the
  ``forkserver`` start method (``spawn`` where there is none); the workers exit
  by themselves if this process dies.
- ``scheduler="local"``: a :class:`dask.distributed.LocalCluster` on 127.0.0.1
  (``workers`` processes, one thread each); ``scheduler="tcp://HOST:PORT"``: an
  existing dask.distributed cluster, whose workers must have ``schelling``
  installed. A :class:`distributed.Client` may be passed instead (``client=``).

On Dask a worker that dies takes only its tasks in flight with it: the scheduler gives them to
another worker. A scheduler that dies takes the run with it: after
:data:`SCHEDULER_GRACE_SECONDS` without one the run stops with one line saying so
(:class:`SchedulerLost`); every task finished before is stored, none that was in flight is
recorded as failed, and a rerun against a running scheduler does the rest.
"""

from __future__ import annotations

import contextlib
import contextvars
import importlib.util
import math
import multiprocessing
import os
import signal
import threading
import time
import warnings
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from itertools import islice
from pathlib import Path
from typing import Any

from ..errors import SchellingError
from ..validation import check_workers
from .spec import SweepSpec, check_task_count, load_spec
from .store import SweepStore
from .tasks import execute, execute_batch

Task = dict[str, Any]
Record = dict[str, Any]

#: Batches in flight per worker: enough to keep workers busy, few enough to lose little.
IN_FLIGHT_PER_WORKER = 4
#: Tiny tasks are sent in batches that run about this long (local processes, Dask), so the
#: cost of a round trip is spread over several tasks; a task of this length or more goes alone.
PROCESS_BATCH_SECONDS = 0.02
DASK_BATCH_SECONDS = 0.1
MAX_BATCH = 256
#: How long the Dask backend waits for a lost scheduler to come back before it stops the run.
SCHEDULER_GRACE_SECONDS = 5.0
#: How often the Dask backend looks at its connection while no result is ready.
POLL_SECONDS = 0.05
#: How many times a task whose result was lost to the cluster (not to the task) is run.
DASK_ATTEMPTS = 3


#: Loggers of this process that report a lost scheduler in tracebacks of their own; while a
#: Dask run is going on they are quietened (CRITICAL only), and :class:`SchedulerLost` says
#: what happened in one line.
DASK_LOGGERS = ("distributed", "tornado", "asyncio")
#: What --scheduler says when Dask (an extra) is not installed.
DASK_MISSING = "--scheduler needs Dask, an optional extra: pip install 'schelling[dask]'"


class SchedulerLost(SchellingError):
    """The Dask scheduler went away during a run (the tasks finished before are stored)."""


@contextlib.contextmanager
def _quiet(loggers: tuple[str, ...]) -> Iterator[None]:
    import logging

    names = [name for name in (*loggers, *logging.root.manager.loggerDict)
             if name.split(".")[0] in loggers]  # their children carry levels of their own
    saved = {name: logging.getLogger(name).level for name in names}
    for name in names:
        logging.getLogger(name).setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for name, level in saved.items():
            logging.getLogger(name).setLevel(level)


def default_workers() -> int:
    """Every core this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _failure(task: Task, message: str) -> Record:
    from .. import __version__

    return {"task_id": task["task_id"], "kind": task["kind"], "params": task["params"],
            "replicate": task["replicate"], "seed": task["seed"], "status": "failed",
            "error": message, "traceback": "", "elapsed": float("nan"),
            "schelling_version": __version__}


class Batcher:
    """Cut a stream of tasks into batches that each run about ``target`` seconds.

    The batch size starts at 1 and follows the mean measured run time of the
    tasks so far. Tasks handed to :meth:`retry` come back one by one, first.
    """

    def __init__(self, tasks: Iterable[Task], target: float) -> None:
        self._it = iter(tasks)
        self._retry: deque[Task] = deque()
        self.target = target
        self.size = 1
        self._n = 0
        self._seconds = 0.0

    def take(self, n: int) -> Iterator[list[Task]]:
        """Up to ``n`` more batches (none when the stream is exhausted)."""
        for _ in range(n):
            if self._retry:
                yield [self._retry.popleft()]
                continue
            batch = list(islice(self._it, self.size))
            if not batch:
                return
            yield batch

    def retry(self, tasks: list[Task]) -> None:
        self._retry.extend(tasks)

    def observe(self, records: list[Record]) -> None:
        for record in records:
            elapsed = record.get("elapsed")
            if isinstance(elapsed, float) and math.isfinite(elapsed):
                self._n += 1
                self._seconds += elapsed
        if self._n:
            mean = max(self._seconds / self._n, 1e-7)
            self.size = int(min(MAX_BATCH, max(1, self.target // mean)))


# ---------------------------------------------------------------------------------------
# Backends: map_unordered(tasks) -> records as they finish
# ---------------------------------------------------------------------------------------


class SerialBackend:
    """Run the tasks in this process, one after another."""

    name = "serial"
    workers = 1

    def map_unordered(self, tasks: Iterable[Task]) -> Iterator[Record]:
        for task in tasks:
            yield execute(task)

    def close(self) -> None:
        pass


def _process_start(pid: int) -> str | None:
    """The start time of process ``pid`` (None if it is gone or a zombie)."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return None if fields[0] in ("Z", "X") else fields[19]


def _runner_alive(pid: int, start: str | None) -> bool:
    if start is not None or os.path.exists("/proc/self/stat"):
        return start is not None and _process_start(pid) == start
    try:  # pragma: no cover - no /proc
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def _watch_runner(pid: int) -> None:
    start = _process_start(pid)
    while _runner_alive(pid, start):
        time.sleep(0.5)
    os._exit(1)


def _worker_init(runner: int) -> None:
    """In each worker: leave Ctrl-C to the runner, and exit when the runner dies (a
    forkserver child's parent is the server, which outlives the runner while its children
    live, so the runner's pid is watched)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_runner, args=(runner,), daemon=True).start()


def _mp_context(preload: Iterable[str] = ()) -> Any:
    """The start method of the worker processes: ``forkserver`` (``spawn`` where there is
    none). The server imports ``schelling.sweep.tasks`` and ``preload`` (the modules the first
    pool's tasks need) when it starts, once per process; every worker of every later pool is
    forked from it with them imported, so a study of many sweeps pays for numba once."""
    methods = multiprocessing.get_all_start_methods()
    if "forkserver" not in methods:  # pragma: no cover - not POSIX
        return multiprocessing.get_context("spawn")
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["schelling.sweep.tasks", *preload])
    return ctx


class ProcessBackend:
    """Local worker processes (concurrent.futures, forkserver or spawn)."""

    name = "processes"
    max_restarts = 5

    def __init__(self, workers: int, preload: Iterable[str] = ()) -> None:
        self.workers = workers
        self.preload = tuple(preload)
        self._executor: ProcessPoolExecutor | None = None

    def _start(self) -> ProcessPoolExecutor:
        self._executor = ProcessPoolExecutor(max_workers=self.workers,
                                             mp_context=_mp_context(self.preload),
                                             initializer=_worker_init,
                                             initargs=(os.getpid(),))
        return self._executor

    def map_unordered(self, tasks: Iterable[Task]) -> Iterator[Record]:
        batches = Batcher(tasks, target=PROCESS_BATCH_SECONDS)
        window = self.workers * IN_FLIGHT_PER_WORKER
        restarts = 0
        while True:
            ex = self._start()
            pending: dict[Future[list[Record]], list[Task]] = {}
            for batch in batches.take(window):
                pending[ex.submit(execute_batch, batch)] = batch
            broken: list[Task] = []
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    batch = pending.pop(fut)
                    try:
                        records = fut.result()
                    except BrokenProcessPool:
                        broken.extend(batch)
                        continue
                    batches.observe(records)
                    yield from records
                    if not broken:
                        for nxt in batches.take(1):
                            pending[ex.submit(execute_batch, nxt)] = nxt
            ex.shutdown(wait=True, cancel_futures=True)
            self._executor = None
            if not broken:
                return
            # A worker died (crash, out of memory, killed) and took the pool with it. The
            # tasks that were in flight are retried one by one, each in a fresh process, so
            # that only the culprit is recorded as failed; then a new pool goes on.
            restarts += 1
            if restarts > self.max_restarts:
                for task in broken:
                    yield _failure(task, "a worker process died while this task was running")
                raise SchellingError("worker processes keep dying; stopping the sweep "
                                     "(rerun to continue, or use --workers 1 to see why)")
            yield from self._one_by_one(broken)

    def _one_by_one(self, tasks: list[Task]) -> Iterator[Record]:
        for task in tasks:
            with ProcessPoolExecutor(max_workers=1, mp_context=_mp_context(self.preload),
                                     initializer=_worker_init,
                                     initargs=(os.getpid(),)) as ex:
                try:
                    yield ex.submit(execute, task).result()
                except BrokenProcessPool:
                    yield _failure(task, "the worker process running this task died "
                                         "(crash or out of memory)")

    def close(self) -> None:
        if self._executor is not None:
            self._executor.shutdown(wait=False, cancel_futures=True)
            self._executor = None


class DaskBackend:
    """A dask.distributed cluster: a LocalCluster on 127.0.0.1, a scheduler address, or a Client."""

    name = "dask"

    def __init__(self, scheduler: str | None = None, workers: int | None = None,
                 client: Any = None) -> None:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise SchellingError(DASK_MISSING) from None
        self._own_client = client is None
        self._cluster = None
        if client is not None:
            self.client = client
        elif scheduler == "local":
            with warnings.catch_warnings():
                # the scheduler's HTTP server (on 127.0.0.1) takes a free port if 8787 is busy
                warnings.filterwarnings("ignore", message="Port .* is already in use")
                self._cluster = LocalCluster(n_workers=workers or default_workers(),
                                             threads_per_worker=1, processes=True,
                                             host="127.0.0.1", dashboard_address=None)
            self.client = Client(self._cluster)
        else:
            try:
                self.client = Client(scheduler, timeout="20s")
            except (OSError, TimeoutError) as err:
                raise SchellingError(f"cannot reach the dask scheduler at {scheduler}: "
                                     f"{err}") from None
        self._lost_since: float | None = None
        self._attempts: dict[str, int] = {}
        info = self.client.scheduler_info()
        self.workers = max(1, sum(w.get("nthreads", 1) for w in info["workers"].values()))
        self.address = self.client.scheduler.address

    def _check_scheduler(self) -> None:
        """Raise :class:`SchedulerLost` once the client has been cut off from the scheduler
        for :data:`SCHEDULER_GRACE_SECONDS` (or has given up on it)."""
        status = getattr(self.client.status, "value", self.client.status)
        if status == "running":
            self._lost_since = None
            return
        now = time.monotonic()
        if self._lost_since is None:
            self._lost_since = now
        if status in ("closing", "closed") or now - self._lost_since > SCHEDULER_GRACE_SECONDS:
            raise SchedulerLost(f"lost the Dask scheduler at {self.address}")

    def map_unordered(self, tasks: Iterable[Task]) -> Iterator[Record]:
        from distributed import as_completed

        batches = Batcher(tasks, target=DASK_BATCH_SECONDS)
        window = self.workers * IN_FLIGHT_PER_WORKER
        pending: dict[str, list[Task]] = {}

        def submit(batch: list[Task]) -> Any:
            fut = self.client.submit(execute_batch, batch, pure=False)
            pending[fut.key] = batch
            return fut

        futures = [submit(batch) for batch in batches.take(window)]
        if not futures:
            return
        with _quiet(DASK_LOGGERS):
            yield from self._results(as_completed(futures, with_results=True,
                                                  raise_errors=False), batches, pending, submit,
                                     window)

    def _results(self, ac: Any, batches: Batcher, pending: dict[str, list[Task]],
                 submit: Callable[[list[Task]], Any], window: int) -> Iterator[Record]:
        while not ac.is_empty():
            if not ac.has_ready():
                self._check_scheduler()
                time.sleep(POLL_SECONDS)
                continue
            fut, result = next(ac)
            batch = pending.pop(fut.key)
            fut.release()
            if not isinstance(result, BaseException):
                batches.observe(result)
                yield from result
            elif type(result).__name__ == "KilledWorker":
                # the workers that ran it died (a crash, out of memory): find the culprit by
                # rerunning the batch's tasks one by one, and record it
                if len(batch) > 1:
                    batches.retry(batch)
                else:
                    yield _failure(batch[0], f"dask: {type(result).__name__}: {result}")
            else:
                # lost with a connection or the scheduler: not the task's fault (execute()
                # turns what a task raises into a record). Run it again, a few times at most,
                # unless the scheduler is gone
                self._check_scheduler()
                again = []
                for task in batch:
                    tries = self._attempts[task["task_id"]] = self._attempts.get(
                        task["task_id"], 1) + 1
                    if tries <= DASK_ATTEMPTS:
                        again.append(task)
                    else:
                        yield _failure(task, f"dask: {type(result).__name__}: {result} "
                                             f"({DASK_ATTEMPTS} attempts)")
                batches.retry(again)
            for nxt in batches.take(1 if pending else window):
                ac.add(submit(nxt))

    def close(self) -> None:
        if self._own_client:
            with _quiet(DASK_LOGGERS), contextlib.suppress(Exception):
                self.client.close(timeout=2)  # a lost scheduler cannot be told goodbye
            if self._cluster is not None:
                self._cluster.close()


def check_backend(workers: int | None = None, scheduler: str | None = None) -> None:
    """Refuse bad ``--workers`` / ``--scheduler`` values (before anything is started)."""
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise SchellingError(f"workers must be a positive integer; got {workers!r}")
    check_workers(workers)
    if scheduler is not None and scheduler != "local" and not scheduler.startswith(
            ("tcp://", "tls://", "ucx://", "inproc://", "ws://", "wss://")):
        raise SchellingError(f"--scheduler must be 'local' or an address like "
                             f"tcp://HOST:PORT; got {scheduler!r}")
    if workers is not None and scheduler not in (None, "local"):
        raise SchellingError("--workers goes with local runs or --scheduler local; "
                             "a tcp:// cluster has the workers it has")
    if scheduler is not None and importlib.util.find_spec("distributed") is None:
        raise SchellingError(DASK_MISSING)


def make_backend(workers: int | None = None, scheduler: str | None = None,
                 client: Any = None, preload: Iterable[str] = ()
                 ) -> SerialBackend | ProcessBackend | DaskBackend:
    """Choose the backend for ``--workers`` / ``--scheduler`` (or a dask ``client``);
    ``preload``: modules the local worker processes start with (see :func:`_mp_context`)."""
    check_backend(workers, scheduler)
    if client is not None or scheduler is not None:
        return DaskBackend(scheduler, workers, client)
    workers = workers or default_workers()
    return SerialBackend() if workers == 1 else ProcessBackend(workers, preload)


# ---------------------------------------------------------------------------------------
# Plain calls: the same pools for work that is not a stored task (a figure's curves)
# ---------------------------------------------------------------------------------------


_SCHEDULER: contextvars.ContextVar[str | None] = contextvars.ContextVar("scheduler",
                                                                       default=None)


@contextlib.contextmanager
def use_scheduler(scheduler: str | None) -> Iterator[None]:
    """Within the block, :func:`run` and :func:`map_calls` called without ``scheduler``,
    ``client`` or ``workers`` run on the Dask cluster ``scheduler`` (``"local"`` or an
    address; None: local processes). So a study, which runs many sweeps, goes to a cluster
    as a whole: ``with use_scheduler("tcp://..."): study.run(...)``."""
    check_backend(None, scheduler)
    token = _SCHEDULER.set(scheduler)
    try:
        yield
    finally:
        _SCHEDULER.reset(token)


def current_scheduler() -> str | None:
    """The scheduler set by the enclosing :func:`use_scheduler` block (None: local)."""
    return _SCHEDULER.get()


def _default_scheduler(workers: int | None, scheduler: str | None, client: Any) -> str | None:
    if scheduler is None and client is None and workers is None:
        return _SCHEDULER.get()
    return scheduler


def map_calls(func: Callable[..., Any], calls: Sequence[Mapping[str, Any]], *,
              workers: int | None = None, scheduler: str | None = None, client: Any = None,
              preload: Sequence[str] = (), start_method: str | None = None
              ) -> Iterator[tuple[int, Any]]:
    """``func(**calls[i])`` for every ``i``, in parallel: ``(i, result)`` as each finishes.

    The backends of :func:`run` without its store: ``workers`` local processes (1: here, in
    order) or Dask (``scheduler=``/``client=``). ``func`` must be a module-level function; an
    error in a call is raised here. Nothing is seeded here: each call carries its own seed.
    ``start_method``: of the local worker processes; by default the platform's (``fork`` on
    Linux: the workers inherit what this process has loaded, numba's kernels included, which
    for a figure's few large calls costs less than starting from a server); ``"forkserver"``
    as for sweeps, with ``preload`` the modules its server imports.
    """
    scheduler = _default_scheduler(workers, scheduler, client)
    check_backend(workers, scheduler)
    if client is None and scheduler is None:
        workers = workers or default_workers()
        if workers == 1 or len(calls) <= 1:
            for i, kwargs in enumerate(calls):
                yield i, func(**kwargs)
            return
        modules = [m for m in (func.__module__, *preload) if m != "__main__"]
        ctx = (_mp_context(modules) if start_method == "forkserver"
               else multiprocessing.get_context(start_method))
        pool = ProcessPoolExecutor(max_workers=min(workers, len(calls)), mp_context=ctx,
                                   initializer=_worker_init, initargs=(os.getpid(),))
        try:
            pending = {pool.submit(func, **kwargs): i for i, kwargs in enumerate(calls)}
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    yield pending.pop(fut), fut.result()
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        return
    backend = DaskBackend(scheduler, workers, client)
    try:
        from distributed import as_completed

        futures = {backend.client.submit(func, pure=False, **kwargs): i
                   for i, kwargs in enumerate(calls)}
        with _quiet(DASK_LOGGERS):
            for fut in as_completed(list(futures)):
                yield futures[fut], fut.result()
    finally:
        backend.close()


# ---------------------------------------------------------------------------------------
# Running and inspecting a sweep
# ---------------------------------------------------------------------------------------


@dataclass
class Failure:
    task_id: str
    point: dict[str, Any]
    replicate: int
    error: str


@dataclass
class SweepStatus:
    """What a sweep folder holds: tasks done, failed and left, and the failures."""

    directory: str
    kind: str
    seed: int | None
    total: int
    done: int
    failed: int
    failures: list[Failure] = field(default_factory=list)
    ran: int = 0
    elapsed: float = 0.0
    backend: str = ""

    @property
    def left(self) -> int:
        return self.total - self.done - self.failed

    @property
    def complete(self) -> bool:
        return self.done == self.total

    def to_dict(self) -> dict[str, Any]:
        return {
            "directory": self.directory, "kind": self.kind, "seed": self.seed,
            "total": self.total, "done": self.done, "failed": self.failed, "left": self.left,
            "complete": self.complete, "ran": self.ran, "elapsed": self.elapsed,
            "backend": self.backend,
            "failures": [{"task_id": f.task_id, "point": f.point, "replicate": f.replicate,
                          "error": f.error} for f in self.failures],
        }

    def _repr_html_(self) -> str:  # a notebook shows it so
        from ..display import sweep_status_html
        return sweep_status_html(self)

    def summary(self) -> str:
        seed = "deterministic" if self.seed is None else f"seed {self.seed}"
        lines = [f"sweep {self.directory}: {self.kind}, {seed}",
                 f"  {self.done} of {self.total} tasks done, {self.failed} failed, "
                 f"{self.left} left"]
        if self.ran:
            lines.append(f"  this run: {self.ran} tasks in {self.elapsed:.1f} s on {self.backend}")
        for f in self.failures[:10]:
            point = ", ".join(f"{k}={v}" for k, v in f.point.items())
            lines.append(f"  failed: {point} replicate {f.replicate}: {f.error}")
        if len(self.failures) > 10:
            lines.append(f"  ... and {len(self.failures) - 10} more failures (--json lists all)")
        if self.failed:
            lines.append("  rerun with --retry-failed to try the failed tasks again")
        elif self.left:
            lines.append("  rerun the same command to run the rest")
        return "\n".join(lines)


def status(directory: str | os.PathLike[str]) -> SweepStatus:
    """What is done, what is left, and the failures of the sweep in ``directory``."""
    store = SweepStore(directory)
    spec = store.read_spec()
    index = store.index()
    # the folder holds this sweep's tasks only (SweepStore.open refuses another sweep), so
    # the tasks are walked only to name the failed ones, and only until all are found
    failed = index.failed - index.done
    failures = []
    if failed:
        for task in spec.tasks():
            tid = task["task_id"]
            if tid in failed:
                rec = store.read(tid) or {}
                point = {k: task["params"][k] for k in spec.grid}
                failures.append(Failure(tid, point, task["replicate"],
                                        str(rec.get("error", "?")).splitlines()[0]))
                if len(failures) == len(failed):
                    break
    return SweepStatus(directory=str(directory), kind=spec.kind, seed=spec.seed,
                       total=spec.n_tasks, done=len(index.done), failed=len(failures),
                       failures=failures)


def _preload(kind: str) -> list[str]:
    """The modules a kind's tasks need: where it was registered, and what it declares."""
    from .tasks import get_kind

    k = get_kind(kind)
    return [m for m in (k.module, *k.preload) if m and not m.startswith("schelling.sweep.")]


def _progress_bar(total: int, initial: int, enabled: bool | None) -> Any:
    from tqdm.auto import tqdm

    # like schelling.progress.bar, with `initial` so that the ETA counts this run only
    disable = None if enabled is None else not enabled
    return tqdm(total=total, initial=initial, desc="sweep", unit="task", disable=disable,
                leave=False, smoothing=0.1)


def run(
    sweep: SweepSpec | str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    client: Any = None,
    retry_failed: bool = False,
    progress: bool | None = None,
    limit: int | None = None,
    on_record: Callable[[Record], None] | None = None,
    yes: bool = False,
) -> SweepStatus:
    """Run a sweep into the folder ``out``, skipping the tasks already stored there.

    ``sweep`` is a :class:`SweepSpec` or the path of a TOML sweep file. A folder
    that holds a different sweep is refused. ``workers`` local processes (default:
    every core; 1 runs in this process), or ``scheduler="local"`` / ``"tcp://..."``
    / ``client=`` for Dask. Failed tasks stay recorded and are not rerun unless
    ``retry_failed``. ``limit`` runs at most that many tasks (then stops cleanly). A sweep of
    more than :data:`schelling.sweep.spec.MAX_TASKS` tasks runs only with ``yes``.
    """
    spec = sweep if isinstance(sweep, SweepSpec) else load_spec(Path(sweep))
    scheduler = _default_scheduler(workers, scheduler, client)
    check_backend(workers, scheduler)
    check_task_count(spec, yes)
    store = SweepStore(out)
    store.prepare()
    store.lock()
    try:
        spec = store.open(spec)
        index = store.index()
        skip = index.done if retry_failed else index.done | index.failed
        todo = (t for t in spec.tasks() if t["task_id"] not in skip)
        if limit is not None:
            todo = islice(todo, limit)
        n_before = len(skip)  # the folder holds this sweep's tasks only
        ran = 0
        t0 = time.perf_counter()
        backend = make_backend(workers, scheduler, client, preload=_preload(spec.kind))
        bar = _progress_bar(spec.n_tasks, n_before, progress)
        n_failed = 0
        try:
            for record in backend.map_unordered(todo):
                store.write(record)
                ran += 1
                if record["status"] != "done":
                    n_failed += 1
                    bar.set_postfix(failed=n_failed, refresh=False)
                if on_record is not None:
                    on_record(record)
                bar.update(1)
        except SchedulerLost as err:
            stored = n_before + ran
            raise SchedulerLost(f"{err}: {stored} of {spec.n_tasks} tasks are stored in "
                                f"{out}; rerun against a running scheduler to do the "
                                f"other {spec.n_tasks - stored}") from None
        finally:
            bar.close()
            backend.close()
        elapsed = time.perf_counter() - t0
    finally:
        store.unlock()
    result = status(out)
    result.ran = ran
    result.elapsed = elapsed
    result.backend = (f"{backend.name} ({backend.workers} worker"
                      f"{'s' if backend.workers != 1 else ''})")
    return result
