"""Where seeds run: an executor interface with ``map`` semantics; serial, process-pool and Ray executors.

``Executor.map(fn, items)`` returns an iterator over ``fn(item)`` in the order of ``items``; an executor
may start work ahead of what has been consumed (the process pool and Ray submit everything at once), so a
caller that asks for all the work of a suite up front and then consumes results one by one keeps every
core busy. ``fn`` and the items must pickle for executors that leave the process (module-level functions
and plain dataclasses: see ``worker.SeedJob``).

Beyond the two required methods, the executors here offer ``completed(fn, items)`` (``(index, result)``
pairs as they finish: progress and partial results) and ``terminate()`` (stop at once: Ctrl-C). Each
item's result depends only on the item, so every executor gives the same results in the same order.

``ray`` runs Ray Core tasks, several items per task (``batch``), on a local Ray instance it starts or on a
running cluster (``ray://HOST:PORT``); Ray is the optional extra ``scale`` (docs/testing.md).
"""

from __future__ import annotations

import itertools
import multiprocessing
import os
import signal
import threading
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from multiprocessing.context import BaseContext
from pathlib import Path
from typing import Any, Protocol, TypeVar

T = TypeVar("T")
R = TypeVar("R")

SCALE_HINT = "install the optional extra: pip install -e '.[scale]' (or pip install 'ray[default]')"


class ExecutorUnavailable(Exception):
    """The executor asked for cannot be used here (a missing extra, a cluster that does not answer)."""


class Executor(Protocol):
    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        """``fn`` over ``items``, results in input order (lazily)."""
        ...

    def close(self) -> None:
        """Release workers; the executor is not used afterwards."""
        ...


def completed(ex: Executor, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[tuple[int, R]]:
    """``(index, fn(item))`` as results arrive: the executor's own ``completed`` when it has one."""
    own = getattr(ex, "completed", None)
    if own is not None:
        return own(fn, items)  # type: ignore[no-any-return]
    return enumerate(ex.map(fn, items))


def terminate(ex: Executor) -> None:
    """Stop ``ex`` now (Ctrl-C): running work is abandoned; ``close`` when it cannot terminate."""
    stop = getattr(ex, "terminate", None)
    if stop is not None:
        stop()
    else:
        ex.close()


class SerialExecutor:
    """Runs everything in this process, one item at a time, when its result is asked for."""

    workers = 1
    name = "serial"

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        return map(fn, items)

    def close(self) -> None:
        pass


def _ignore_sigint() -> None:
    """Worker initializer: Ctrl-C goes to the whole process group; the parent handles it and stops the
    workers, so a worker does not die half-way through a result."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class ProcessExecutor:
    """A pool of worker processes on the local cores.

    Workers are forked where the platform can (Linux) and this process runs no other thread: they start
    at once, inherit the registry as it is (skills and predicates a test suite registered in a conftest
    included), and a script without an ``if __name__ == "__main__":`` guard works. Otherwise they come
    from a ``forkserver`` (or ``spawn``), which imports the scene-test worker and the registry plugins
    declared through entry points, not what was registered at run time. Workers ignore SIGINT: the parent
    turns Ctrl-C into ``terminate()``."""

    name = "local"

    def __init__(self, workers: int | None = None, preload: tuple[str, ...] = ("runtime.scenetest.worker",)):
        self.workers = max(1, workers or local_cores())
        methods = multiprocessing.get_all_start_methods()
        ctx: BaseContext
        if "fork" in methods and threading.active_count() == 1:
            ctx = multiprocessing.get_context("fork")
        elif "forkserver" in methods:
            fs = multiprocessing.get_context("forkserver")
            fs.set_forkserver_preload(list(preload))
            ctx = fs
        else:
            ctx = multiprocessing.get_context("spawn")
        self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx, initializer=_ignore_sigint)
        self._futures: list[Future[Any]] = []

    def _submit(self, fn: Callable[[T], R], items: Iterable[T]) -> list[Future[R]]:
        futures: list[Future[R]] = [self._pool.submit(fn, it) for it in items]
        self._futures.extend(futures)
        return futures

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        futures = self._submit(fn, items)

        def results() -> Iterator[R]:
            try:
                for f in futures:
                    yield f.result()
            finally:
                for f in futures:
                    f.cancel()

        return results()

    def completed(self, fn: Callable[[T], R], items: Iterable[T], window: int = 0) -> Iterator[tuple[int, R]]:
        """``(index, result)`` as they finish; at most ``window`` items in flight (default: 32 per worker),
        so a million seeds do not become a million futures up front."""
        work = iter(enumerate(items))
        limit = window or 32 * self.workers

        def results() -> Iterator[tuple[int, R]]:
            pending: dict[Future[R], int] = {}
            try:
                while True:
                    for i, it in itertools.islice(work, max(0, limit - len(pending))):
                        f = self._pool.submit(fn, it)
                        self._futures.append(f)
                        pending[f] = i
                    if not pending:
                        return
                    done, _ = wait(pending, return_when=FIRST_COMPLETED)
                    for f in sorted(done, key=lambda f: pending[f]):
                        yield pending.pop(f), f.result()
                    self._futures = [f for f in self._futures if not f.done()]
            finally:
                for f in pending:
                    f.cancel()

        return results()

    def terminate(self) -> None:
        """Cancel what has not started and kill the workers (their running items are lost)."""
        for f in self._futures:
            f.cancel()
        procs = list((getattr(self._pool, "_processes", None) or {}).values())
        for p in procs:
            if p.is_alive():
                p.kill()
        manager = getattr(self._pool, "_executor_manager_thread", None)
        self._pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            p.join(timeout=1.0)
        if manager is not None:
            # the pool's manager thread sees the dead workers and cleans up; once it has, keep the interpreter's
            # exit hook from waking it through its closed pipe (Python 3.11 prints "Bad file descriptor")
            manager.join(timeout=1.0)
            if not manager.is_alive():
                from concurrent.futures import process

                process._threads_wakeups.pop(manager, None)

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


def _run_batch(fn: Callable[[T], R], batch: list[T]) -> list[R]:
    return [fn(x) for x in batch]


class RayExecutor:
    """Ray Core tasks, ``batch`` items per task (a task costs milliseconds of scheduling; a seed about as
    much, so one task per seed would spend half the time on overhead).

    ``address``: None starts a local Ray instance with ``workers`` CPUs (all local cores by default;
    ``RAY_ADDRESS`` in the environment connects instead, as Ray does); ``ray://HOST:PORT`` connects to a
    running cluster through Ray Client and ships this project's code and the current folder to it
    (``runtime_env``: ``py_modules`` and ``working_dir``), so scene paths must be inside the current folder.
    """

    name = "ray"

    def __init__(self, address: str | None = None, workers: int | None = None, batch: int | None = None):
        try:
            import ray
        except ImportError:
            raise ExecutorUnavailable(f"the Ray executor needs Ray, which is not installed: {SCALE_HINT}") from None
        self._ray = ray
        self.address = address
        self.remote = bool(address and address.startswith("ray://"))
        self._started = False
        if not ray.is_initialized():
            self._started = True
            kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                                      "logging_level": "ERROR", "configure_logging": True}
            if self.remote:
                import runtime
                import tactic_dsl

                kwargs = {"log_to_driver": False, "runtime_env": {
                    "py_modules": [str(Path(tactic_dsl.__file__).parent), str(Path(runtime.__file__).parent)],
                    "working_dir": os.getcwd(),
                    "excludes": [".git", "**/__pycache__", ".tactic-test-reports", "*.svg", "*.png"]}}
            elif address is None and not os.environ.get("RAY_ADDRESS"):
                kwargs["num_cpus"] = workers or local_cores()
            pythonpath = os.environ.get("PYTHONPATH")
            if pythonpath and not self.remote:
                kwargs["runtime_env"] = {"env_vars": {"PYTHONPATH": pythonpath}}
            try:
                ray.init(address=address, **kwargs)
            except Exception as e:  # ConnectionError, ValueError, RuntimeError: Ray's own wording says why
                where = address or os.environ.get("RAY_ADDRESS") or "a local instance"
                raise ExecutorUnavailable(f"cannot start Ray on {where}: {e}") from None
        self.workers = max(1, int(ray.cluster_resources().get("CPU", 1)))
        self.batch = batch
        self._task: Any = ray.remote(_run_batch)
        self._refs: list[Any] = []

    def _batches(self, items: list[T]) -> list[list[T]]:
        # about 4 tasks per CPU keeps every CPU busy to the end while a task carries many seeds
        size = self.batch or max(1, min(64, -(-len(items) // (4 * self.workers))))
        return [items[i:i + size] for i in range(0, len(items), size)]

    def _submit(self, fn: Callable[[T], R], items: Iterable[T]) -> tuple[list[list[T]], list[Any]]:
        batches = self._batches(list(items))
        fn_ref = self._ray.put(fn)
        refs = [self._task.remote(fn_ref, b) for b in batches]
        self._refs.extend(refs)
        return batches, refs

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        _batches, refs = self._submit(fn, items)
        ray = self._ray

        def results() -> Iterator[R]:
            for ref in refs:
                yield from ray.get(ref)

        return results()

    def completed(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[tuple[int, R]]:
        batches, refs = self._submit(fn, items)
        start: dict[Any, int] = {}
        k = 0
        for b, ref in zip(batches, refs, strict=True):
            start[ref] = k
            k += len(b)
        ray = self._ray

        def results() -> Iterator[tuple[int, R]]:
            pending = list(refs)
            while pending:
                done, pending = ray.wait(pending, num_returns=1, timeout=0.5)
                for ref in done:
                    for j, r in enumerate(ray.get(ref)):
                        yield start[ref] + j, r

        return results()

    def terminate(self) -> None:
        """Cancel every task (force: their worker processes are killed)."""
        for ref in self._refs:
            try:
                self._ray.cancel(ref, force=True)
            except Exception:  # already finished, or the cluster is gone: nothing left to stop
                pass
        self._refs.clear()

    def close(self) -> None:
        self._refs.clear()
        if self._started and self._ray.is_initialized():
            self._ray.shutdown()


def local_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


EXECUTOR_KINDS = ("local", "ray", "ray://HOST:PORT")


def check_executor_name(name: str) -> str:
    """``local``, ``ray`` or ``ray://HOST:PORT``; raises ValueError saying what is accepted."""
    if name in ("local", "ray"):
        return name
    if name.startswith("ray://"):
        rest = name[len("ray://"):]
        host, _, port = rest.rpartition(":")
        if host and port.isdigit():
            return name
        raise ValueError(f"`{name}`: write the cluster's address as ray://HOST:PORT (Ray Client, port 10001 by "
                         "default)")
    raise ValueError(f"unknown executor `{name}`: one of local, ray, ray://HOST:PORT")


def make_executor(workers: int | None = None, jobs: int | None = None, kind: str = "local") -> Executor:
    """``kind``: ``local`` (process pool), ``ray`` or ``ray://HOST:PORT``. For ``local``, ``workers``:
    None = one per local core, 0 or 1 = serial; with ``jobs`` known, never more workers than jobs, and
    serial for a single job (a pool's start-up would cost more than it saves)."""
    check_executor_name(kind)
    if kind != "local":
        return RayExecutor(None if kind == "ray" else kind, workers=workers or None)
    n = local_cores() if workers is None else workers
    if jobs is not None:
        n = min(n, jobs)
    if n <= 1:
        return SerialExecutor()
    return ProcessExecutor(n)
