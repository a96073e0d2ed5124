"""The batch's lane step equals the single vehicle's RK4 step, bit for bit, and the batch groups its runs into lanes.

The lanes take the same operations in the same order as dynamics' step for one vehicle,
so every comparison here is of exact equality: a lane that differed by an ulp would fail.
"""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
import pytest

from shark_description.parameters import SharkParameters
from shark_sim import batch
from shark_sim.batch import Actuation, Case, simulate
from shark_sim.model import dynamics as dyn
from shark_sim.model import lanes
from shark_sim.model.vehicle import DofSet, pack

DT = 1e-3
DOF_SETS = list(DofSet)


def random_lanes(rng: np.random.Generator, params: SharkParameters) -> dict[str, np.ndarray]:
    """LANES vehicles in assorted states: swimming, at rest (the surfaces' flow too slow for lift), turning fast
    enough that a stage's attitude moves beyond the angle-sum series' step, frozen DOFs, moved weights."""
    n = lanes.LANES
    x = np.zeros((n, dyn.N_STATE))
    x[:, 2] = rng.uniform(0.5, 8.0, n)
    x[:, 3:6] = rng.uniform(-0.6, 0.6, (n, 3))
    x[:, 6] = rng.uniform(0.0, 0.5, n)
    x[:, 7:9] = rng.uniform(-0.1, 0.1, (n, 2))
    x[:, 9:12] = rng.uniform(-0.8, 0.8, (n, 3))
    x[1, 6:] = 0.0  # at rest
    x[2, 6] = -0.2  # the flow from behind: atan2's branch of the flow angle
    x[3, 9:12] = [12.0, -10.0, 15.0]  # half a step moves roll, pitch and yaw by more than SMALL_ANGLE_STEP
    kins = rng.uniform(-0.5, 0.5, (n, 3, dyn.N_KIN))
    return {'x': x, 'kins': kins, 'fins': rng.uniform(-0.4, 0.4, (n, 2)), 'x_w': rng.uniform(-0.02, 0.02, n),
            'masks': np.stack([DOF_SETS[k % len(DOF_SETS)].mask for k in range(n)]),
            'prm': pack(params)}


def lane_step(v: dict[str, np.ndarray], slots: np.ndarray) -> np.ndarray:
    """Every vehicle of ``v`` after one lane step, the tail forces of its kinematics at the step's three times."""
    rows = np.zeros(lanes.N_ROWS * lanes.LANES)
    prm = v['prm']
    for lane in range(lanes.LANES):
        m_inv = dyn.masked_inverse(dyn.mass_matrix(prm, v['x_w'][lane]), v['masks'][lane])
        lanes.load_vehicle(rows, lane, v['x'][lane], v['fins'][lane], v['x_w'][lane], m_inv)
        for slot in range(3):
            lanes.put_tail_force(rows, lane, slot, dyn.tau_tail(prm, v['kins'][lane, slot]))
    lanes.rk4_lanes_into(rows, lanes.shared_parameters(prm), slots, DT)
    out = np.empty((lanes.LANES, dyn.N_STATE))
    for lane in range(lanes.LANES):
        lanes.state_into(rows, lane, out[lane])
    return out


def test_a_lane_step_is_the_held_rk4_step_of_each_vehicle(params: SharkParameters) -> None:
    v = random_lanes(np.random.default_rng(7), params)
    got = lane_step(v, dyn.HELD_SLOTS)
    for lane in range(lanes.LANES):
        want = dyn.rk4_step(v['x'][lane], v['prm'], v['kins'][lane, 0], v['fins'][lane], v['x_w'][lane],
                            v['masks'][lane], DT)
        np.testing.assert_array_equal(got[lane], want, err_msg=f'lane {lane}')
    assert np.all(got[0] != v['x'][0])  # the step moved every entry of a swimming vehicle
    frozen = v['masks'][5] == 0.0
    assert frozen.any()
    np.testing.assert_array_equal(got[5, 6:][frozen], v['x'][5, 6:][frozen])  # a frozen DOF keeps its speed


def test_a_lane_step_is_the_timed_rk4_step_of_each_vehicle(params: SharkParameters) -> None:
    v = random_lanes(np.random.default_rng(8), params)
    got = lane_step(v, dyn.TIMED_SLOTS)
    for lane in range(lanes.LANES):
        want = dyn.rk4_step_timed(v['x'][lane], v['prm'], v['kins'][lane], v['fins'][lane], v['x_w'][lane],
                                  v['masks'][lane], DT)
        np.testing.assert_array_equal(got[lane], want, err_msg=f'lane {lane}')
    held = lane_step(v, dyn.HELD_SLOTS)
    assert not np.array_equal(got, held)  # the stages took the other slots' tail forces


def mixed_cases(actuation: Actuation, count: int) -> list[Case]:
    """``count`` cases on one parameter row: assorted gaits, fins, weights, DOF sets and depths."""
    return [Case(f'{actuation.value}{k}', 0.4 + 0.07 * k, math.radians(k % 7 - 3), math.radians(12 - 2 * k),
                 DOF_SETS[k % len(DOF_SETS)], weight_position=0.004 * (k % 5 - 2), initial_depth=2.0 + 0.3 * k,
                 actuation=actuation) for k in range(count)]


@pytest.mark.parametrize('actuation', list(Actuation))
def test_a_block_of_runs_steps_as_each_run_alone(params: SharkParameters, actuation: Actuation,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    cases = mixed_cases(actuation, lanes.LANES + 1)
    blocks: list[tuple[int, int]] = []
    advance_lanes = batch._advance_lanes

    def counted(*args: np.ndarray) -> None:
        blocks.append((len(args[0]), numba.get_num_threads()))
        advance_lanes(*args)

    monkeypatch.setattr(batch, '_advance_lanes', counted)
    together = simulate(params, cases, 1.0)
    assert blocks  # LANES of the runs went through one block, on one thread (a second would only wait)
    assert set(blocks) == {(1, 1)}
    half = lanes.LANES // 2  # fewer runs than a block: each steps alone
    alone = np.concatenate([simulate(params, cases[:half], 1.0).x, simulate(params, cases[half:], 1.0).x])
    np.testing.assert_array_equal(together.x, alone)
    assert np.all(together.x[:, -1, 6] > 0.005)  # they swim: the comparison is not of states at rest


def test_runs_are_grouped_by_parameters_and_scheme(params: SharkParameters) -> None:
    emulator = pack(params)
    longer = pack(dataclasses.replace(params, tail=dataclasses.replace(params.tail, link_length=0.16)))
    flow = emulator.copy()
    flow[dyn.P_CDX] = 1.2  # the tail's cross flow: lanes take no flow terms
    n = lanes.LANES
    prm = np.array([emulator] * (2 * n + 3) + [longer] * (n - 1) + [flow] * n)
    timed = np.zeros(len(prm), dtype=np.uint8)
    timed[1:2 * n + 3:2] = 1  # the emulator's rows alternate held and timed: n + 2 held, n + 1 timed
    blocks, singles = batch._lane_blocks(prm, timed)
    assert sorted([*blocks.ravel(), *singles]) == list(range(len(prm)))
    assert blocks.shape == (2, n)
    for block in blocks:
        assert len({prm[i].tobytes() for i in block}) == 1
        assert len({int(timed[i]) for i in block}) == 1
        assert list(block) == sorted(block)
    assert set(singles) >= set(range(3 * n + 2, 4 * n + 2))  # the flow-term rows, and the short group of longer links
    assert set(singles) >= set(range(2 * n + 3, 3 * n + 2))


_PLAIN_PYTHON_CHILD = '''
import sys
import numpy as np
from shark_description.parameters import load_parameters
sys.path.insert(0, sys.argv[1])
from test_lanes import mixed_cases
from shark_sim.batch import Actuation, simulate
np.save(sys.argv[2], simulate(load_parameters(), mixed_cases(Actuation.KINEMATIC, int(sys.argv[3])), 0.02).x)
'''


def test_a_block_steps_in_plain_python_to_the_compiled_states(params: SharkParameters, tmp_path: Path) -> None:
    # With NUMBA_DISABLE_JIT=1 every kernel is the plain Python of its source (the benchmarks' naive baseline):
    # the lanes too, to the same bits, the library's functions and IEEE arithmetic being the same.
    out = tmp_path / 'plain.npy'
    env = {**os.environ, 'NUMBA_DISABLE_JIT': '1'}
    subprocess.run([sys.executable, '-c', _PLAIN_PYTHON_CHILD, str(Path(__file__).parent), str(out),
                    str(lanes.LANES)], env=env, check=True, timeout=300)
    compiled = simulate(params, mixed_cases(Actuation.KINEMATIC, lanes.LANES), 0.02).x
    np.testing.assert_array_equal(np.load(out), compiled)
    assert np.all(compiled[:, -1, 6] != 0.0)  # every run has started to swim: the states compared move
