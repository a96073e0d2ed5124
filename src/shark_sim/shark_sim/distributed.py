"""Batch runs on Dask distributed: a local cluster by default, or any cluster by its scheduler's address.

Cases are independent (the batch kernel never couples two vehicles), so a batch
splits into chunks of cases, each chunk runs the same compiled kernel on a worker,
and the results come back in the cases' order: bit for bit what one in-process
batch gives. Dask does the scheduling, transfer and worker management; this module
only chunks, submits and reassembles, and draws a progress bar over the cases.

A local cluster gets one single-threaded worker process per core (``workers``),
and each task runs the kernel on one thread, so workers do not oversubscribe the
cores; on a remote cluster each worker runs as it was started
(``dask worker ADDRESS --nthreads 1``), with this workspace installed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any, TypeVar

import numpy as np
from dask.distributed import Client, LocalCluster, as_completed
from numpy.typing import NDArray

from shark_description.parameters import SharkParameters
from shark_sim.batch import Case, Drive, DrivenRuns, Trajectories, simulate, simulate_driven
from shark_sim.progress import ProgressBar

FloatArray = NDArray[np.float64]
T = TypeVar('T')
R = TypeVar('R')


@contextmanager
def client(scheduler: str | None = None, workers: int = 2) -> Iterator[Client]:
    """A Dask client: of the cluster at ``scheduler`` (``tcp://host:8786``), else of a new local cluster."""
    if scheduler:
        with Client(scheduler) as connected:
            yield connected
        return
    # Processes, not threads: the kernel releases the GIL, but numba's thread pool is per process.
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as local:
        yield local


def _one_thread() -> None:
    """Run the compiled kernels on one thread: the worker is one of several sharing the machine's cores."""
    import numba  # noqa: PLC0415 - imported on the worker

    numba.set_num_threads(1)


def chunks(items: Sequence[T], size: int) -> list[list[T]]:
    """``items`` in consecutive chunks of ``size`` (the last may be shorter)."""
    return [list(items[i:i + size]) for i in range(0, len(items), size)]


def map_in_order(dask: Client, function: Callable[..., R], parts: Sequence[Any], *shared: Any,
                 weights: Sequence[int] | None = None, label: str | None = None) -> list[R]:
    """``function(part, *shared)`` for every part on the cluster, in the parts' order.

    ``shared`` arguments go to the workers once (scattered), not once per part;
    ``weights`` (cases per part) drive the progress bar, drawn when ``label`` is given.
    """
    # Unhashed: a second call with the same value must not share (and race the release of) the first one's key.
    scattered = [dask.scatter(value, broadcast=True, hash=False) for value in shared]
    futures = dask.map(function, parts, *[[s] * len(parts) for s in scattered], pure=False)
    index = {future.key: i for i, future in enumerate(futures)}
    sizes = list(weights) if weights is not None else [1] * len(parts)
    total, done = sum(sizes), 0
    bar = ProgressBar(label) if label else None
    results: list[Any] = [None] * len(parts)
    for future in as_completed(futures):
        i = index[future.key]
        results[i] = future.result()
        done += sizes[i]
        if bar is not None:
            bar(done / total)
    return results


def _simulate_chunk(cases: list[Case], params: SharkParameters, duration: float, dt: float,
                    sample_period: float) -> Trajectories:
    _one_thread()
    return simulate(params, cases, duration, dt, sample_period)


def simulate_on(dask: Client, params: SharkParameters, cases: Sequence[Case], duration: float, dt: float = 1e-3,
                sample_period: float = 0.02, chunk: int | None = None, label: str | None = None) -> Trajectories:
    """:func:`shark_sim.batch.simulate` on the cluster: the same trajectories, cases split over the workers."""
    size = chunk or max(1, math.ceil(len(cases) / (4 * _workers(dask))))
    parts = chunks(cases, size)
    results = map_in_order(dask, _simulate_chunk, parts, params, duration, dt, sample_period,
                           weights=[len(p) for p in parts], label=label)
    return Trajectories(t=results[0].t, x=np.concatenate([r.x for r in results]), cases=tuple(cases))


def _rows_of_chunk(cases: list[T], function: Callable[..., list[R]], *args: Any) -> list[R]:
    _one_thread()
    return function(cases, *args)


def rows_on(dask: Client, function: Callable[..., list[R]], cases: Sequence[T], *args: Any, chunk: int = 100,
            label: str | None = None) -> list[R]:
    """``function(chunk, *args)`` (one row per case of the chunk) for every chunk of ``cases``, computed where
    each chunk ran, the rows in the cases' order: only the rows come back, a chunk's trajectories stay on its
    worker. ``function`` must be importable on the workers (a module's top-level function)."""
    parts = chunks(cases, chunk)
    results = map_in_order(dask, _rows_of_chunk, parts, function, *args, weights=[len(p) for p in parts],
                           label=label)
    return [row for part in results for row in part]


def _driven_chunk(rows: tuple[FloatArray, FloatArray, list[Drive]], dt: float, sample_period: float,
                  point: FloatArray) -> DrivenRuns:
    _one_thread()
    prms, limits, drives = rows
    return simulate_driven(prms, limits, drives, dt, sample_period, point)


def driven_simulator(dask: Client) -> Callable[[FloatArray, FloatArray, Sequence[Drive], float, float, FloatArray],
                                                DrivenRuns]:
    """A drop-in for :func:`shark_sim.batch.simulate_driven` that splits the rows over the cluster's workers."""
    workers = _workers(dask)

    def run(prms: FloatArray, limits: FloatArray, drives: Sequence[Drive], dt: float, sample_period: float,
            point: FloatArray) -> DrivenRuns:
        size = max(1, math.ceil(len(drives) / workers))
        parts = [(prms[i:i + size], limits[i:i + size], list(drives[i:i + size]))
                 for i in range(0, len(drives), size)]
        results = map_in_order(dask, _driven_chunk, parts, dt, sample_period, point)
        # Runs of different lengths pad to the longest with NaN, as one batch would.
        length = max(r.x.shape[1] for r in results)

        def padded(array: FloatArray) -> FloatArray:
            out = np.full((array.shape[0], length, array.shape[2]), np.nan)
            out[:, :array.shape[1]] = array
            return out

        t = np.arange(length, dtype=np.float64) * sample_period
        return DrivenRuns(t=t, x=np.concatenate([padded(r.x) for r in results]),
                          nu_dot=np.concatenate([padded(r.nu_dot) for r in results]),
                          specific_force=np.concatenate([padded(r.specific_force) for r in results]))

    return run


def _workers(dask: Client) -> int:
    return max(1, len(dask.scheduler_info().get('workers', {})))
