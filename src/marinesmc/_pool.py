"""Worker processes that end with their parent.

:func:`process_pool` is a :class:`concurrent.futures.ProcessPoolExecutor` whose workers ignore Ctrl-C
(the parent decides; the terminal sends SIGINT to the whole process group) and, on Linux, receive
SIGTERM when the parent dies however it dies (``prctl(PR_SET_PDEATHSIG)``). When the ``with`` body
ends by an exception, an interrupt included, the pending tasks are cancelled and the workers are
terminated and joined before the exception goes on: no orphan is left behind.
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager

_PR_SET_PDEATHSIG = 1


def default_jobs() -> int:
    """The default number of worker processes: the cores this process may run on (its CPU affinity, which a
    container or ``taskset`` narrows, not the host's count), at most 8."""
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # no affinity on this platform
        n = os.cpu_count() or 1
    return max(1, min(n, 8))


def worker_init() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
        except (OSError, AttributeError):  # no prctl: the parent's cleanup below still ends the workers
            pass
    if os.getppid() == 1:  # the parent died before prctl took effect
        os._exit(1)


def end_processes(procs: list) -> None:
    """Terminate and join processes (multiprocessing.Process objects) that are still alive."""
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(5)
        if p.is_alive():
            p.kill()
            p.join(5)


@contextmanager
def process_pool(max_workers: int) -> Iterator[ProcessPoolExecutor]:
    """A process pool whose workers end with the parent (see the module docstring)."""
    pool = ProcessPoolExecutor(max_workers=max_workers, initializer=worker_init)
    try:
        yield pool
    except BaseException:
        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        end_processes(procs)
        raise
    pool.shutdown(wait=True)
