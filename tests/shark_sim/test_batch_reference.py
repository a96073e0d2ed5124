"""The compiled batch equals the per-case reference loop, bit for bit, for every actuation and DOF set.

The reference is what the nodes do, one vehicle at a time through the public
allocating functions: the gait law (every step, or once per servo frame into the
servo model), then Vehicle.step. The batch runs the in-place variants of the same
functions, threaded over cases, with M^-1 computed once per case; the operations
and their order are the same, so the states must be identical, not just close.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from shark_control import gait
from shark_description.parameters import SharkParameters
from shark_sim import servo
from shark_sim.batch import Actuation, Case, simulate
from shark_sim.model import dynamics as dyn
from shark_sim.model.vehicle import DofSet, Vehicle, pack

DT = 1e-3
SAMPLE = 0.02
DURATION = 1.0


def reference(params: SharkParameters, case: Case) -> np.ndarray:
    """The case's sampled states (S, 12), stepped one vehicle at a time."""
    if case.link_length is not None:
        params = dataclasses.replace(params, tail=dataclasses.replace(params.tail, link_length=case.link_length))
    law = gait.law_vector(params.gait, params.joint_servo)
    limits = np.vstack([servo.limits(params.joint_servo, 3), servo.limits(params.fin_servo, 2)])
    command = np.array([case.frequency, case.offset, 1.0])
    fins = np.full(2, case.fin_angle)
    frame = round(1.0 / (params.joint_servo.update_rate * DT))
    vehicle = Vehicle(params, case.dofs, state=np.array([0.0, 0.0, case.initial_depth, *np.zeros(9)]))
    state = np.zeros(gait.N_GAIT_STATE)
    bank = servo.at_rest(5)
    per_sample = round(SAMPLE / DT)
    out = [vehicle.state]
    if case.actuation is Actuation.KINEMATIC_STAGES:
        return np.array(out + timed_reference(params, case, state, command, law, fins, per_sample))
    for k in range(round(DURATION / DT)):
        if case.actuation is Actuation.KINEMATIC:
            state, kin = gait.gait_update(state, command, law, DT)
            surfaces = fins
        else:
            if k % frame == 0:
                state, setpoint = gait.gait_update(state, command, law, frame * DT)
                bank = servo.with_setpoint(bank, slice(0, 3), setpoint[:3], setpoint[3:6])
                bank = servo.with_setpoint(bank, slice(3, 5), fins, np.zeros(2))
            bank = servo.servo_step(bank, limits, DT)
            kin = np.concatenate([bank[:3, servo.S_ANGLE], bank[:3, servo.S_RATE], bank[:3, servo.S_ACCELERATION]])
            surfaces = bank[3:, servo.S_ANGLE]
        vehicle.step(kin, surfaces, case.weight_position, DT)
        if (k + 1) % per_sample == 0:
            out.append(vehicle.state)
    return np.array(out)


def timed_reference(params: SharkParameters, case: Case, state: np.ndarray, command: np.ndarray, law: np.ndarray,
                    fins: np.ndarray, per_sample: int) -> list[np.ndarray]:
    """The samples after the first of a case whose kinematic tail is taken at the RK4 stages' times."""
    prm = pack(params, formulation=case.formulation)
    x = np.array([0.0, 0.0, case.initial_depth, *np.zeros(9)])
    start = np.zeros(dyn.N_KIN)  # from rest
    out = []
    for k in range(round(DURATION / DT)):
        _, middle = gait.gait_update(state, command, law, DT / 2)
        state, end = gait.gait_update(state, command, law, DT)
        x = dyn.rk4_step_timed(x, prm, np.stack([start, middle, end]), fins, case.weight_position, case.dofs.mask, DT)
        start = end
        if (k + 1) % per_sample == 0:
            out.append(x)
    return out


@pytest.mark.parametrize('actuation', list(Actuation))
@pytest.mark.parametrize('dofs', list(DofSet))
def test_batch_equals_the_per_case_loop(params: SharkParameters, actuation: Actuation, dofs: DofSet) -> None:
    cases = [Case('turn', 1.1, math.radians(9), math.radians(25), dofs, actuation=actuation, initial_depth=4.0),
             Case('weight', 0.5, math.radians(-4), math.radians(-10), dofs, weight_position=0.02,
                  actuation=actuation),
             Case('long', 0.8, 0.0, 0.0, dofs, link_length=0.16, actuation=actuation)]
    traj = simulate(params, cases, DURATION, DT, SAMPLE)
    for i, case in enumerate(cases):
        np.testing.assert_array_equal(traj.x[i], reference(params, case), err_msg=case.name)
    assert traj.x[0, -1, 6] > 0.05  # the shark swims: the comparison is not of states at rest


def test_the_gait_law_gives_what_the_tail_force_takes() -> None:
    assert gait.N_KIN == dyn.N_KIN == 9
