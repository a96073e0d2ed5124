"""Batches on Dask distributed: a 10,000-case sweep on a two-worker local cluster equals the in-process batch."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from shark_bag.sweep import batch_metrics, sweep_metrics_on
from shark_description.parameters import SharkParameters
from shark_sim import distributed
from shark_sim.batch import Actuation, Case, simulate
from shark_sim.model.vehicle import DofSet

pytestmark = pytest.mark.slow
DT = 2e-3


@pytest.fixture(scope='module')
def dask() -> distributed.Client:
    with distributed.client(workers=2) as local:
        yield local


def test_ten_thousand_cases_give_the_in_process_metrics(dask: distributed.Client, params: SharkParameters) -> None:
    # 25 frequencies x 20 offsets x 20 fin angles; one-second runs (one whole beat) at 2 ms steps (ten a
    # servo frame) keep it quick.
    cases = list(itertools.product(np.linspace(1.0, 1.2, 25), np.radians(np.linspace(-12.0, 12.0, 20)),
                                   np.radians(np.linspace(-20.0, 20.0, 20))))
    assert len(cases) == 10_000
    duration, settle = 1.0, 0.0
    on_dask = sweep_metrics_on(dask, params, cases, duration, settle, Actuation.SERVO, chunk=500, dt=DT)
    # In process in chunks too (a case's run never depends on the others in its batch), for the memory.
    in_process = [row for part in distributed.chunks(cases, 1000)
                  for row in batch_metrics(params, part, duration, settle, Actuation.SERVO, DT)]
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


def test_the_identifications_replays_on_the_cluster_equal_one_batch(dask: distributed.Client,
                                                                    params: SharkParameters) -> None:
    from shark_bag import emulate
    from shark_sim import excitation, servo
    from shark_sim.batch import simulate_driven
    from shark_sim.model import dynamics as dyn
    from shark_sim.model.vehicle import pack

    legs = (excitation.Leg('go', 1.0, 1.2), excitation.Leg('turn', 1.0, 1.0, offset_deg=10.0))
    drives = [emulate.drive(params, emulate.schedule(legs, start), 2.5, 1e-3, 10.0) for start in (0.1, 0.3, 0.5)]
    prms = np.stack([pack(params)] * 3)
    prms[1, dyn.P_NR] *= 1.3  # another yaw damping in the middle row
    limits = np.stack([servo.bank_limits(params)] * 3)
    point = np.array([params.imu.x, 0.0, params.imu.z])
    here = simulate_driven(prms, limits, drives, 1e-3, 0.01, point)
    there = distributed.driven_simulator(dask)(prms, limits, drives, 1e-3, 0.01, point)
    np.testing.assert_array_equal(there.x, here.x)
    np.testing.assert_array_equal(there.specific_force, here.specific_force)
    assert not np.array_equal(here.x[0], here.x[1])


def test_shark_sweep_batch_on_a_scheduler_equals_in_process(dask: distributed.Client, tmp_path: Path) -> None:
    import json

    from shark_bag import sweep

    grid = ['--frequencies', '0.8', '1.2', '--offsets', '0', '6', '--fins', '0', '15', '--duration', '3',
            '--settle', '0.5', '--batch']
    assert sweep.main([*grid, '--in-process', '--out', str(tmp_path / 'here')]) == 0
    assert sweep.main([*grid, '--scheduler', dask.scheduler.address, '--chunk', '3',
                       '--out', str(tmp_path / 'there')]) == 0
    here = json.loads((tmp_path / 'here' / 'sweep.json').read_text(encoding='utf-8'))
    there = json.loads((tmp_path / 'there' / 'sweep.json').read_text(encoding='utf-8'))
    assert len(here['cases']) == 8
    assert there['cases'] == here['cases']
    assert there['batch']['where'].startswith('on Dask (tcp://')
    turning = [c for c in here['cases'] if c['offset_deg'] == 6.0]
    assert all(c['batch']['yaw_rate_deg_s'] > 0.5 for c in turning)  # a positive offset turns to port
