"""The worker processes of the pools that the identification and the study's local runner share:
how a pool is started, how each worker starts, and the one-BLAS-thread limit that makes a fit in
the main process agree with the same fit in a worker.  Standard library (and threadpoolctl) only,
so any stage may import it."""

from __future__ import annotations

import multiprocessing


def pool_context():
    """The multiprocessing context of the worker pools: fork where the platform has it (the
    workers then share the parent's compiled kernels), spawn elsewhere."""
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    return multiprocessing.get_context(method)


def worker_init():
    """Start of a pool worker: Ctrl-C reaches the whole process group — let the parent stop the
    pool, quietly; one BLAS thread per worker (the workers already fill the cores: two workers with
    two BLAS threads each made the p-k sweeps 2.2 times slower)."""
    import signal
    from threadpoolctl import threadpool_limits
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threadpool_limits(1)


_BLAS = []


def one_blas_thread():
    """A context in which BLAS runs on one thread wherever it runs (the identification's tail fit:
    its SVD and least squares amplify the order of summation — the conditioning of the pencil —, and
    a worker (one thread) and the main process (as many as cores) must fit the same tail: 3.6e-11 of
    H apart otherwise; the study's serial, pool and Dask runs agree to 1e-12)."""
    if not _BLAS:  # one controller per process: building it inspects every loaded library
        from threadpoolctl import ThreadpoolController
        _BLAS.append(ThreadpoolController())
    return _BLAS[0].limit(limits=1, user_api="blas")
