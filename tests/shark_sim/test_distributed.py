"""Batches on Dask distributed: a 10,000-case sweep on a two-worker local cluster equals the in-process batch."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from shark_bag.sweep import batch_metrics
from shark_description.parameters import SharkParameters
from shark_sim import distributed
from shark_sim.batch import Actuation, Case, simulate
from shark_sim.model.vehicle import DofSet

pytestmark = pytest.mark.slow


@pytest.fixture(scope='module')
def dask() -> distributed.Client:
    with distributed.client(workers=2) as local:
        yield local


def test_ten_thousand_cases_give_the_in_process_metrics(dask: distributed.Client, params: SharkParameters) -> None:
    # 25 frequencies x 20 offsets x 20 fin angles; one-second runs (one whole beat) keep it quick.
    cases = list(itertools.product(np.linspace(1.0, 1.2, 25), np.radians(np.linspace(-12.0, 12.0, 20)),
                                   np.radians(np.linspace(-20.0, 20.0, 20))))
    assert len(cases) == 10_000
    duration, settle = 1.0, 0.0
    on_dask = distributed.sweep_metrics_on(dask, params, cases, duration, settle, Actuation.SERVO, chunk=500)
    # In process in chunks too (a case's run never depends on the others in its batch), for the memory.
    in_process = [row for part in distributed.chunks(cases, 1000)
                  for row in batch_metrics(params, part, duration, settle, Actuation.SERVO)]
    assert on_dask == in_process  # bit for bit, in the cases' order
    speeds = np.array([row['mean_speed_m_s'] for row in in_process])
    assert np.all(np.isfinite(speeds))
    assert np.ptp(speeds) > 0.01  # the cases really differ


def test_trajectories_on_the_cluster_equal_one_batch(dask: distributed.Client, params: SharkParameters) -> None:
    cases = [Case(f'c{i}', 0.6 + 0.1 * i, math.radians(2.0 * i), dofs=DofSet.HORIZONTAL) for i in range(7)]
    here = simulate(params, cases, 2.0)
    there = distributed.simulate_on(dask, params, cases, 2.0, chunk=2)
    assert there.cases == here.cases
    np.testing.assert_array_equal(there.x, here.x)
    # Again with the same (scattered) parameter set: the first call's copy must not be released under it.
    np.testing.assert_array_equal(distributed.simulate_on(dask, params, cases[:3], 2.0, chunk=1).x, here.x[:3])
