"""Invariants of the formulation switches and the tail's terms in the oncoming flow (docs/turning.md)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from shark_description.parameters import FormulationName, SharkParameters
from shark_sim.model import dynamics as dyn
from shark_sim.model.vehicle import pack

FORWARD = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
MIRROR_NU = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])  # reflection in the body x-z plane
MIRROR_TAU = MIRROR_NU  # X, Z, M keep their sign; Y, K, N flip


def with_terms(params: SharkParameters, cross_flow: bool, trailing_edge: bool) -> np.ndarray:
    emulator = dataclasses.replace(params.formulations.emulator, tail_cross_flow=cross_flow,
                                   tail_trailing_edge=trailing_edge)
    return pack(dataclasses.replace(params, formulations=dataclasses.replace(params.formulations, emulator=emulator)))


TERMS = {'cross flow': (True, False), 'trailing edge': (False, True)}


def tail_kinematics(params: SharkParameters, phase: float, offset: float, frequency: float = 1.0) -> np.ndarray:
    amplitudes, phases = np.array(params.gait.amplitudes), np.array(params.gait.phases)
    omega = 2 * math.pi * frequency
    arg = phase + phases
    return np.concatenate([offset + amplitudes * np.sin(arg), amplitudes * omega * np.cos(arg),
                           -amplitudes * omega**2 * np.sin(arg)])


@pytest.mark.parametrize('term', TERMS)
def test_no_force_without_relative_flow(params: SharkParameters, term: str) -> None:
    prm = with_terms(params, *TERMS[term])
    bent_still = np.concatenate([np.radians([10.0, 20.0, -15.0]), np.zeros(6)])
    assert not dyn.tau_tail_flow(prm, bent_still, np.zeros(6)).any(), 'a still tail on a hull at rest'
    straight = np.zeros(9)
    rng = np.random.default_rng(3)
    for _ in range(20):
        nu = rng.normal(0.0, [0.6, 0.2, 0.2, 0.3, 0.3, 0.4])
        tau = dyn.tau_tail_flow(prm, straight, nu)
        if term == 'trailing edge':
            # Table 2's derivatives hold a straight, still tail's share: only the increment is added.
            np.testing.assert_allclose(tau, 0.0, atol=1e-12)
        assert tau[2] == tau[3] == tau[4] == 0.0, 'the tail acts in the horizontal plane only'


def test_cross_flow_opposes_the_relative_motion(params: SharkParameters) -> None:
    # For a still tail the drag takes power from the hull's motion, never gives it.
    prm = with_terms(params, *TERMS['cross flow'])
    rng = np.random.default_rng(4)
    for _ in range(200):
        nu = rng.normal(0.0, [0.6, 0.2, 0.0, 0.0, 0.0, 0.4])
        kin = np.concatenate([rng.normal(0.0, 0.3, 3), np.zeros(6)])
        assert float(nu @ dyn.tau_tail_flow(prm, kin, nu)) <= 1e-12


@pytest.mark.parametrize('term', TERMS)
@pytest.mark.parametrize('offset_deg', [4.0, 12.0])
def test_the_yaw_moment_follows_the_offset(params: SharkParameters, term: str, offset_deg: float) -> None:
    # A tail bent to port (positive offset) in the oncoming flow turns the nose to port: N < 0 in FRD.
    prm = with_terms(params, *TERMS[term])
    offset = math.radians(offset_deg)
    still = np.concatenate([np.full(3, offset), np.zeros(6)])
    assert dyn.tau_tail_flow(prm, still, FORWARD)[5] < 0.0
    mean = np.mean([dyn.tau_tail_flow(prm, tail_kinematics(params, phase, offset), FORWARD)
                    for phase in np.linspace(0.0, 2 * math.pi, 400, endpoint=False)], axis=0)
    assert mean[5] < 0.0
    assert dyn.tau_tail_flow(prm, -still, FORWARD)[5] > 0.0


@pytest.mark.parametrize('term', TERMS)
def test_mirror_symmetry(params: SharkParameters, term: str) -> None:
    prm = with_terms(params, *TERMS[term])
    rng = np.random.default_rng(5)
    for _ in range(50):
        kin = rng.normal(0.0, [0.3, 0.3, 0.3, 2.0, 2.0, 2.0, 10.0, 10.0, 10.0])
        nu = rng.normal(0.0, [0.6, 0.2, 0.0, 0.0, 0.0, 0.4])
        tau = dyn.tau_tail_flow(prm, kin, nu)
        mirrored = dyn.tau_tail_flow(prm, -kin, MIRROR_NU * nu)
        np.testing.assert_allclose(mirrored, MIRROR_TAU * tau, rtol=1e-12, atol=1e-12)


def test_speed_scaled_derivatives_hold_the_table_at_the_reference_speed(params: SharkParameters) -> None:
    emulator = dataclasses.replace(params.formulations.emulator, speed_scaled_derivatives=True)
    scaled = pack(dataclasses.replace(params, formulations=dataclasses.replace(params.formulations,
                                                                              emulator=emulator)))
    plain = pack(params)
    reference = params.tail_flow.reference_speed
    nu = np.array([reference, 0.0, 0.0, 0.0, 0.0, 0.0])
    nu_ref = nu + np.array([0.0, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3])
    np.testing.assert_allclose(dyn.D_nu(scaled, nu_ref), dyn.D_nu(plain, nu_ref), rtol=1e-5)
    slow = np.array([0.5 * reference, 0.02, 0.0, 0.0, 0.0, 0.05])
    linear_yaw = -params.damping.N_r * slow[5]
    quadratic_yaw = -params.damping.N_rr * abs(slow[5]) * slow[5]
    speed = math.hypot(slow[0], slow[1])
    assert dyn.D_nu(scaled, slow)[5] == pytest.approx(linear_yaw * speed / reference + quadratic_yaw)
    assert dyn.D_nu(scaled, slow)[0] == dyn.D_nu(plain, slow)[0], 'surge resistance keeps its fit'


def test_paper_fins_take_the_geometric_angle_and_their_whole_drag(params: SharkParameters) -> None:
    paper = pack(params, formulation=FormulationName.PAPER)
    emulator = pack(params)
    fin = params.pectoral_fins
    angle = math.radians(15.0)
    fins = np.array([angle, angle])
    sinking = np.array([1.0, 0.0, 0.3, 0.0, 0.0, 0.0])
    q = 0.5 * params.environment.rho * fin.area
    tau = dyn.tau_lift(paper, sinking, fins)
    speed2 = 1.0 + 0.3**2
    lift = 2 * q * speed2 * (fin.lift_slope * angle + fin.lift_at_zero)
    drag = 2 * q * math.sqrt(speed2) * 1.0 * ((fin.drag_quadratic * angle + fin.drag_linear) * angle + fin.drag_at_zero)
    assert tau[2] == pytest.approx(lift), 'lift along body +z with V^2, whatever the flow angle'
    assert tau[0] == pytest.approx(-drag), 'the whole C_D, Table 2 holding no fin drag'
    assert dyn.tau_lift(emulator, sinking, fins)[2] < 0.6 * tau[2], 'the local angle of attack loses atan(w/u)'


def test_paper_has_no_free_surface_and_no_stabilizer(params: SharkParameters) -> None:
    paper = pack(params, formulation=FormulationName.PAPER)
    assert dyn.submerged_fraction(paper, -1.0) == 1.0
    assert dyn.submerged_fraction(pack(params), -1.0) == 0.0
    heave = np.array([1.0, 0.0, 0.2, 0.0, 0.0, 0.0])
    no_fins = paper.copy()
    no_fins[dyn.P_SP] = 0.0
    assert not dyn.tau_lift(no_fins, heave, np.zeros(2)).any()
