"""Where the study's tasks run, behind one small interface (submit, wait for the first done,
cancel, salvage on interruption, close): in this process, on local processes or on a Dask cluster."""

from __future__ import annotations

import socket
import sys
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait

from ..errors import InputError, TmflutterError
from ..workers import pool_context, worker_init


class SerialRunner:
    """Runs each task in this process when it is waited for, in submission order (so every
    result reaches the cache as soon as it exists)."""

    description = "serial"

    def __init__(self):
        self.queue = {}

    def submit(self, fn, *args) -> Future:
        fut = Future()
        self.queue[fut] = (fn, args)
        return fut

    def wait_first(self, pending):
        fut = next(f for f in self.queue if f in pending)
        fn, args = self.queue.pop(fut)
        try:
            fut.set_result(fn(*args))
        except TmflutterError as exc:
            fut.set_exception(exc)
        return {fut}, set(pending) - {fut}

    def cancel(self, fut) -> bool:
        self.queue.pop(fut, None)
        return True

    def salvage(self, pending: dict):
        return []  # nothing runs in the background

    def close(self):
        self.queue.clear()


class ProcessRunner:
    def __init__(self, jobs: int):
        self.pool = ProcessPoolExecutor(max_workers=jobs, mp_context=pool_context(), initializer=worker_init)
        self.description = f"{jobs} local processes"

    def submit(self, fn, *args):
        return self.pool.submit(fn, *args)

    def wait_first(self, pending):
        done, rest = wait(pending, return_when=FIRST_COMPLETED)
        return done, rest

    def cancel(self, fut) -> bool:
        return fut.cancel()

    def salvage(self, pending: dict):
        """Cancel the tasks not started, wait for the running ones (the workers ignore Ctrl-C; a
        second Ctrl-C abandons them) and return the finished (future, task) pairs."""
        running = [f for f in pending if not f.cancel()]
        if running:
            print(f"tmflutter: stopping — finishing {len(running)} running task(s) to keep their results "
                  "(Ctrl-C again to abandon them)", file=sys.stderr)
            wait(running)
        return [(f, pending[f]) for f in running if f.done() and not f.cancelled()]

    def close(self):
        self.pool.shutdown(cancel_futures=True)


class DaskRunner:
    def __init__(self, address: str):
        try:
            from distributed import Client
        except ImportError:
            raise InputError("--scheduler needs Dask distributed: pip install 'tmflutter[dask]'") from None
        check_scheduler(address)
        try:
            self.client = Client(address, timeout=10)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"cannot connect to the Dask scheduler at {address}: {exc}") from None
        workers = self.client.scheduler_info().get("workers", {})
        self.description = f"Dask cluster at {address}, {len(workers)} workers"
        self.client.run(_single_blas_thread)  # the workers fill the cores already
        if any(w.get("nthreads", 1) > 1 for w in workers.values()):
            print("tmflutter: warning: Dask workers with several threads run these tasks one at a time (the "
                  "simulation kernels hold the GIL): start the workers with --nthreads 1", file=sys.stderr)

    def submit(self, fn, *args):
        return self.client.submit(fn, *args, pure=False)

    def wait_first(self, pending):
        from distributed import wait as dask_wait
        done, rest = dask_wait(list(pending), return_when="FIRST_COMPLETED")
        return set(done), set(rest)

    def cancel(self, fut) -> bool:
        fut.cancel()
        return True

    def salvage(self, pending: dict):
        """Keep the tasks already finished on the cluster; cancel the rest."""
        done = [(f, pending[f]) for f in pending if f.status == "finished"]
        self.client.cancel([f for f in pending if f.status != "finished"])
        return done

    def close(self):
        self.client.close()


def check_scheduler(address: str) -> None:
    """Refuse a Dask scheduler address that is empty or that nothing listens on — before any work
    or directory (a TCP address is tried at once; Dask's client would retry until its timeout)."""
    if not address.strip():
        raise InputError("--scheduler needs the address of a Dask scheduler (e.g. tcp://host:8786), got nothing")
    _check_reachable(address)


def _check_reachable(address: str) -> None:
    """Refuse at once a TCP scheduler address that nothing listens on (Dask's client would retry
    until its timeout)."""
    if not address.startswith("tcp://"):
        return
    host, _, port = address[len("tcp://"):].rpartition(":")
    if not port.isdigit():
        return  # no port given: Dask's own default, and its own error
    try:
        with socket.create_connection((host.strip("[]") or "127.0.0.1", int(port)), timeout=5):
            pass
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot connect to the Dask scheduler at {address}: {exc}") from None


def _single_blas_thread():
    from threadpoolctl import threadpool_limits
    threadpool_limits(1)


def make_runner(jobs: int, scheduler: str | None):
    """A Dask runner for a scheduler address, else local processes for ``jobs`` > 1, else serial."""
    if scheduler is not None:
        return DaskRunner(scheduler)
    if jobs > 1:
        return ProcessRunner(jobs)
    return SerialRunner()
