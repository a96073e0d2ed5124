"""The Li-Po pack and the loads that drain it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from shark_description.parameters import SharkParameters
from shark_sim.battery import N_SERVOS, LipoPack, TailLoad, supply_power, tail_joint_torques


def test_a_full_and_an_empty_pack_rest_at_the_curve_ends(params: SharkParameters) -> None:
    battery = params.battery
    assert LipoPack(battery).open_circuit_voltage() == pytest.approx(4 * 4.20)
    assert LipoPack(battery, initial_fraction=0.0).open_circuit_voltage() == pytest.approx(4 * battery.cell_ocv[0])
    assert battery.capacity == pytest.approx(5.2 * 3600.0)


def test_energy_out_is_the_charge_times_the_curve(params: SharkParameters) -> None:
    # Without internal resistance the energy delivered from full to 20 % is cells x capacity x the integral of
    # the cell's open-circuit voltage over the charge (the curve is piecewise linear: trapezoids are exact).
    battery = dataclasses.replace(params.battery, cell_resistance=0.0)
    pack = LipoPack(battery)
    power, dt = 8.0, 1.0
    steps = 0
    while pack.fraction > 0.2:
        pack.draw(power, dt)
        steps += 1
    levels = np.linspace(0.0, 1.0, len(battery.cell_ocv))
    grid = np.linspace(pack.fraction, 1.0, 2001)
    expected = battery.cells * battery.capacity * np.trapezoid(np.interp(grid, levels, battery.cell_ocv), grid)
    assert pack.energy_used == pytest.approx(steps * power * dt, rel=1e-9)
    assert pack.energy_used == pytest.approx(expected, rel=2e-3)


def test_internal_resistance_sags_the_voltage_and_costs_charge(params: SharkParameters) -> None:
    ideal = LipoPack(dataclasses.replace(params.battery, cell_resistance=0.0))
    real = LipoPack(params.battery)
    for pack in (ideal, real):
        pack.draw(60.0, 60.0)
    resistance = params.battery.cells * params.battery.cell_resistance
    assert real.current > ideal.current
    assert real.terminal_voltage() == pytest.approx(real.open_circuit_voltage() - resistance * real.current)
    assert real.energy_used == pytest.approx(60.0 * 60.0, rel=1e-9)
    assert real.charge < ideal.charge
    # Past what the pack can give (E^2 / 4R) it gives that and no more.
    pack = LipoPack(params.battery)
    emf = pack.open_circuit_voltage()
    pack.draw(1e6, 1e-3)
    assert pack.energy_used / 1e-3 == pytest.approx(emf * emf / (4 * resistance), rel=1e-6)


def test_a_tiny_pack_and_a_partial_start(params: SharkParameters) -> None:
    pack = LipoPack(params.battery, capacity=36.0, initial_fraction=0.5)
    assert pack.fraction == pytest.approx(0.5)
    pack.draw(16.0, 1.0)
    assert pack.charge == pytest.approx(18.0 - pack.current * 1.0)
    with pytest.raises(ValueError, match='initial_fraction'):
        LipoPack(params.battery, initial_fraction=1.5)
    with pytest.raises(ValueError, match='capacity'):
        LipoPack(params.battery, capacity=0.0)


def test_a_rigidly_swung_tail_needs_its_moment_of_inertia(params: SharkParameters) -> None:
    # Joint 1 alone accelerating from straight and at rest: each link's midpoint at (j + 1/2) L takes
    # (m_j + A_j) theta_ddot (j + 1/2) L, so tau_1 = theta_ddot sum (m_j + A_j) ((j + 1/2) L)^2.
    length = params.tail.link_length
    kin = np.zeros(9)
    kin[6] = 2.0
    torques = tail_joint_torques(params, length, kin)
    arms = (np.arange(3) + 0.5) * length
    masses = np.array(params.tail.link_mass) + np.array(params.tail.link_added_mass)
    assert torques[0] == pytest.approx(2.0 * np.sum(masses * arms**2), rel=1e-12)
    # Joint 2 holds links 2 and 3 on that swing: their forces, with the lever about its own hinge.
    assert torques[1] == pytest.approx(2.0 * np.sum(masses[1:] * arms[1:] * (arms[1:] - length)), rel=1e-12)
    np.testing.assert_array_equal(tail_joint_torques(params, length, np.zeros(9)), np.zeros(3))


def test_power_adds_up_its_loads(params: SharkParameters) -> None:
    electrical = params.electrical
    rest = supply_power(electrical, 0.0, stepper_moving=False)
    assert rest == pytest.approx(electrical.base_load + N_SERVOS * electrical.servo_idle + electrical.stepper_holding)
    working = supply_power(electrical, 2.7, stepper_moving=True)
    assert working == pytest.approx(electrical.base_load + N_SERVOS * electrical.servo_idle
                                    + 2.7 / electrical.servo_efficiency + electrical.stepper_moving)


def test_the_frames_tail_load_is_the_torques_times_the_mean_rates(params: SharkParameters) -> None:
    frame = 0.02
    load = TailLoad(params, params.tail.link_length, frame)
    angles_before, rates_before = np.zeros(3), np.zeros(3)
    for k in range(1, 40):  # a beat sampled at the frame's ends, from rest
        angles = 0.4 * np.sin(2 * np.pi * 1.2 * k * frame + np.array([0.0, 0.5, 1.0]))
        rates = (angles - angles_before) / frame
        kin = np.concatenate([angles, rates, (rates - rates_before) / frame])
        shaft = float(np.abs(tail_joint_torques(params, params.tail.link_length, kin) * rates).sum())
        assert load.shaft_power(angles) == shaft, f'frame {k}: the same numbers as numpy gives'
        np.testing.assert_array_equal(load.kinematics, kin)
        angles_before, rates_before = angles, rates
    assert shaft > 0.0, 'the beat does work: the frames above compared more than zeros'
