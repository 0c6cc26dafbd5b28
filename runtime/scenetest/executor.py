"""Where seeds run: an executor interface with ``map`` semantics, a serial and a process-pool executor.

``Executor.map(fn, items)`` returns an iterator over ``fn(item)`` in the order of ``items``; an executor
may start work ahead of what has been consumed (the process pool submits everything at once), so a
caller that asks for all the work of a suite up front and then consumes results one by one keeps every
core busy. ``fn`` and the items must pickle for executors that leave the process (module-level functions
and plain dataclasses: see ``worker.SeedJob``). A distributed engine plugs in by implementing the same
two methods.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from multiprocessing.context import BaseContext
from typing import Protocol, TypeVar

T = TypeVar("T")
R = TypeVar("R")


class Executor(Protocol):
    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        """``fn`` over ``items``, results in input order (lazily)."""
        ...

    def close(self) -> None:
        """Release workers; the executor is not used afterwards."""
        ...


class SerialExecutor:
    """Runs everything in this process, one item at a time, when its result is asked for."""

    workers = 1

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        return map(fn, items)

    def close(self) -> None:
        pass


class ProcessExecutor:
    """A pool of worker processes on the local cores.

    Workers are forked where the platform can (Linux) and this process runs no other thread: they start
    at once, inherit the registry as it is (skills and predicates a test suite registered in a conftest
    included), and a script without an ``if __name__ == "__main__":`` guard works. Otherwise they come
    from a ``forkserver`` (or ``spawn``), which imports the scene-test worker and the registry plugins
    declared through entry points, not what was registered at run time."""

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
        self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx)

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        futures: list[Future[R]] = [self._pool.submit(fn, it) for it in items]

        def results() -> Iterator[R]:
            try:
                for f in futures:
                    yield f.result()
            finally:
                for f in futures:
                    f.cancel()

        return results()

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


def local_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def make_executor(workers: int | None = None, jobs: int | None = None) -> Executor:
    """``workers``: None = one per local core, 0 or 1 = serial. With ``jobs`` known, never more workers than
    jobs, and serial for a single job (a pool's start-up would cost more than it saves)."""
    n = local_cores() if workers is None else workers
    if jobs is not None:
        n = min(n, jobs)
    if n <= 1:
        return SerialExecutor()
    return ProcessExecutor(n)
