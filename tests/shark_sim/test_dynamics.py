"""Invariants of the 6-DOF model (Fossen's equations as implemented)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shark_description.parameters import SharkParameters
from shark_sim.model import dynamics as dyn
from shark_sim.model.vehicle import DofSet, Vehicle, pack

FULL = DofSet.FULL.mask
NO_FINS = np.zeros(2)
STILL_TAIL = np.zeros(9)
DEEP = 5.0  # m: well below the surface, so the hull is fully submerged


def random_nu(rng: np.random.Generator) -> np.ndarray:
    return rng.normal(0.0, [0.6, 0.2, 0.2, 0.5, 0.3, 0.4])


@pytest.mark.parametrize('x_w', [-0.04, 0.0, 0.025, 0.04])
def test_mass_matrix_symmetric_positive_definite(prm: np.ndarray, x_w: float) -> None:
    M = dyn.mass_matrix(prm, x_w)
    np.testing.assert_allclose(M, M.T, atol=0.0)
    assert np.linalg.eigvalsh(M).min() > 0.0


def test_mass_matrix_effective_surge_mass(prm: np.ndarray) -> None:
    # model notes section 3: m + 1.68 = 9.88 kg
    assert dyn.mass_matrix(prm, 0.0)[0, 0] == pytest.approx(9.88)


def test_masked_inverse_solves_the_free_block(prm: np.ndarray) -> None:
    M = dyn.mass_matrix(prm, 0.03)
    mask = DofSet.FROZEN_ROLL_PITCH.mask
    inverse = dyn.masked_inverse(M, mask)
    free = np.nonzero(mask)[0]
    np.testing.assert_allclose(inverse[np.ix_(free, free)], np.linalg.inv(M[np.ix_(free, free)]), rtol=1e-12)
    frozen = np.nonzero(mask == 0.0)[0]
    assert not inverse[frozen].any()
    assert not inverse[:, frozen].any()


def test_full_inverse_matches_numpy(prm: np.ndarray) -> None:
    M = dyn.mass_matrix(prm, -0.02)
    np.testing.assert_allclose(dyn.masked_inverse(M, FULL) @ M, np.eye(6), atol=1e-12)


@pytest.mark.parametrize('dofs', list(DofSet))
def test_inverse_keeps_the_mass_pattern_and_its_product_the_full_one(prm: np.ndarray, rng: np.random.Generator,
                                                                     dofs: DofSet) -> None:
    pattern = np.zeros((6, 6), dtype=bool)
    for row, columns in enumerate(dyn.MASS_PATTERN):
        pattern[row, list(columns)] = True
    for x_w in (-0.04, 0.0, 0.03):
        M = dyn.mass_matrix(prm, x_w)
        assert not M[~pattern].any()
        m_inv = dyn.masked_inverse(M, dofs.mask)
        assert not m_inv[~pattern].any()  # exact zeros, not small ones
        for force in (rng.normal(0.0, 5.0, 6), np.zeros(6), -np.zeros(6)):
            out = np.empty(6)
            dyn.m_inv_product_into(m_inv, tuple(force), out, 0)
            full = np.zeros(6)
            for i in range(6):
                for j in range(6):  # the dense product's order, from 0.0
                    full[i] += m_inv[i, j] * force[j]
            assert out.tobytes() == full.tobytes()


@pytest.mark.parametrize('x_w', [0.0, 0.04])
def test_coriolis_does_no_work(prm: np.ndarray, rng: np.random.Generator, x_w: float) -> None:
    for _ in range(200):
        nu = random_nu(rng)
        power = float(nu @ dyn.C_nu(prm, nu, x_w))
        assert abs(power) < 1e-12 * (1.0 + float(nu @ nu))


def test_munk_moment_matches_the_added_masses(params: SharkParameters, prm: np.ndarray) -> None:
    u, w = 1.0, 0.1
    nu = np.array([u, 0.0, w, 0.0, 0.0, 0.0])
    pitch = -dyn.C_nu(prm, nu, 0.0)[4]  # moved to the right-hand side
    am = params.added_mass
    assert pitch == pytest.approx((am.X_udot - am.Z_wdot) * u * w)
    assert pitch > 0.0, 'the Munk moment turns the nose further into the flow'


def test_damping_dissipates(prm: np.ndarray, rng: np.random.Generator) -> None:
    for _ in range(200):
        nu = random_nu(rng)
        assert float(nu @ dyn.D_nu(prm, nu)) > 0.0


@pytest.mark.parametrize('angles', [(0.0, 0.0, 0.0), (0.3, -0.5, 2.0), (-1.2, 1.1, -3.0)])
def test_rotation_is_orthonormal(angles: tuple[float, float, float]) -> None:
    R = dyn.R_zyx(*angles)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0)


def test_rotation_composes_z_y_x() -> None:
    phi, theta, psi = 0.4, -0.3, 1.9

    def rot(axis: int, a: float) -> np.ndarray:
        c, s = math.cos(a), math.sin(a)
        i, j = (axis + 1) % 3, (axis + 2) % 3  # cyclic, so every axis turns right-handed
        out = np.eye(3)
        out[i, i], out[i, j], out[j, i], out[j, j] = c, -s, s, c
        return out

    np.testing.assert_allclose(dyn.R_zyx(phi, theta, psi), rot(2, psi) @ rot(1, theta) @ rot(0, phi), atol=1e-14)


def test_euler_rates_follow_the_rotation() -> None:
    # d/dt R = R S(omega): check T(Theta) against a finite difference of R.
    phi, theta, psi = 0.3, 0.2, -0.7
    omega = np.array([0.2, -0.1, 0.3])
    rates = dyn.T_zyx(phi, theta) @ omega
    h = 1e-6
    R0 = dyn.R_zyx(phi, theta, psi)
    R1 = dyn.R_zyx(phi + h * rates[0], theta + h * rates[1], psi + h * rates[2])
    skew = R0.T @ (R1 - R0) / h
    np.testing.assert_allclose([skew[2, 1], skew[0, 2], skew[1, 0]], omega, atol=1e-5)



@pytest.mark.skipif(np.finfo(np.longdouble).eps >= 2.0**-52, reason='needs a long double wider than a double')
def test_stage_attitude_cosines_follow_the_angle_sum(rng: np.random.Generator) -> None:
    # RK4's later stages take their attitude's cosines and sines from the step's: against the long-double
    # cosine and sine of the exact angle a + d, within two units of 2^-52 (they hold to half of one).
    a = rng.uniform(-1.0, 1.0, 4000) * 10.0 ** rng.uniform(-3.0, 2.0, 4000)
    d = rng.choice([-1.0, 1.0], 4000) * 10.0 ** rng.uniform(-9.0, math.log10(dyn.SMALL_ANGLE_STEP), 4000)
    exact = np.longdouble(a) + np.longdouble(d)
    got = np.array([dyn.cos_sin_on(math.cos(ai), math.sin(ai), di, ai + di) for ai, di in zip(a, d, strict=True)])
    error = np.abs(got - np.stack([np.cos(exact), np.sin(exact)], axis=1))
    assert float(error.max()) <= 2 * 2.0**-52
    # Beyond the series' range, the library's functions of the stage's angle itself.
    big = 2.0 * dyn.SMALL_ANGLE_STEP
    assert dyn.cos_sin_on(math.cos(0.3), math.sin(0.3), big, 0.3 + big) == (math.cos(0.3 + big), math.sin(0.3 + big))

def kinetic_plus_potential(prm: np.ndarray, x: np.ndarray, x_w: float) -> float:
    nu = x[6:]
    return 0.5 * float(nu @ dyn.mass_matrix(prm, x_w) @ nu) + dyn.potential_energy(prm, x[:6], x_w)


@pytest.mark.parametrize('x_w', [0.0, 0.03])
def test_energy_decays_without_forcing(prm: np.ndarray, rng: np.random.Generator, x_w: float) -> None:
    for _ in range(5):
        x = np.concatenate([[0.0, 0.0, DEEP], rng.normal(0.0, 0.3, 3), random_nu(rng)])
        energy = kinetic_plus_potential(prm, x, x_w)
        start = energy
        for _ in range(3000):
            x = dyn.rk4_step(x, prm, STILL_TAIL, NO_FINS, x_w, FULL, 1e-3)
            now = kinetic_plus_potential(prm, x, x_w)
            assert now <= energy + 1e-10
            energy = now
        assert energy < start - 0.5 * (start - kinetic_plus_potential(prm, np.zeros(12), x_w))


def test_at_rest_stays_at_rest(prm: np.ndarray) -> None:
    start = np.zeros(12)
    start[2] = DEEP
    x = start
    for _ in range(100):
        x = dyn.rk4_step(x, prm, STILL_TAIL, NO_FINS, 0.0, FULL, 1e-3)
    np.testing.assert_array_equal(x, start)


def test_floats_awash_at_the_surface(params: SharkParameters, prm: np.ndarray) -> None:
    # Released with its CG at the waterline, the neutrally buoyant hull sinks until fully submerged.
    x = np.zeros(12)
    for _ in range(30000):
        x = dyn.rk4_step(x, prm, STILL_TAIL, NO_FINS, 0.0, FULL, 1e-3)
    assert x[2] == pytest.approx(params.rigid_body.height / 2, abs=0.01)


def test_rising_shark_stops_at_the_surface(params: SharkParameters, prm: np.ndarray) -> None:
    x = np.zeros(12)
    x[2], x[8] = 0.3, -0.6  # 0.3 m deep, rising at 0.6 m/s
    shallowest = x[2]
    for _ in range(30000):
        x = dyn.rk4_step(x, prm, STILL_TAIL, NO_FINS, 0.0, FULL, 1e-3)
        shallowest = min(shallowest, x[2])
    awash = params.rigid_body.height / 2
    assert 0.0 < shallowest < awash, 'it breaks the surface but the CG never leaves the water'
    assert x[2] == pytest.approx(awash, abs=0.01), 'and settles back awash'


def test_weight_trims_pitch(params: SharkParameters, prm: np.ndarray) -> None:
    # Forward weight: the CG moves to x_g and the hull settles nose-down at tan(theta) = -x_g / BG.
    x_w = params.barycenter.travel
    x = np.zeros(12)
    x[2] = DEEP
    for _ in range(40000):
        x = dyn.rk4_step(x, prm, STILL_TAIL, NO_FINS, x_w, FULL, 1e-3)
    x_g = params.barycenter.weight_mass * x_w / params.rigid_body.mass
    assert x[4] == pytest.approx(-math.atan(x_g / params.restoring.BG), abs=math.radians(0.05))
    assert abs(x[7 + 3]) < 1e-4, 'settled'


def test_roll_is_restored(prm: np.ndarray) -> None:
    x = np.zeros(12)
    x[2], x[3] = DEEP, 0.3
    peak_late = 0.0
    for k in range(20000):
        x = dyn.rk4_step(x, prm, STILL_TAIL, NO_FINS, 0.0, FULL, 1e-3)
        if k > 15000:
            peak_late = max(peak_late, abs(x[3]))
    assert peak_late < 0.3 * 0.1


def tail_mean_force(prm: np.ndarray, phases: np.ndarray, amplitudes: np.ndarray, offset: float,
                    frequency: float = 1.0) -> np.ndarray:
    omega = 2 * math.pi * frequency
    total = np.zeros(6)
    samples = 2000
    for k in range(samples):
        arg = omega * k / (samples * frequency) + phases
        kin = np.concatenate([offset + amplitudes * np.sin(arg), amplitudes * omega * np.cos(arg),
                              -amplitudes * omega**2 * np.sin(arg)])
        total += dyn.tau_tail(prm, kin)
    return total / samples


def test_backward_wave_gives_forward_thrust(params: SharkParameters, prm: np.ndarray) -> None:
    amplitudes = np.array(params.gait.amplitudes)
    mean = tail_mean_force(prm, np.array(params.gait.phases), amplitudes, 0.0)
    assert mean[0] > 0.5, 'newtons of mean thrust at 1 Hz'
    assert abs(mean[1]) < 1e-9
    assert abs(mean[5]) < 1e-9


def test_thrust_grows_with_frequency_squared(params: SharkParameters, prm: np.ndarray) -> None:
    amplitudes, phases = np.array(params.gait.amplitudes), np.array(params.gait.phases)
    low = tail_mean_force(prm, phases, amplitudes, 0.0, 0.5)[0]
    high = tail_mean_force(prm, phases, amplitudes, 0.0, 1.0)[0]
    assert high / low == pytest.approx(4.0, rel=1e-6)


def test_positive_offset_yaws_to_port(params: SharkParameters, prm: np.ndarray) -> None:
    # Tail bent to port (positive joint angles) turns the nose to port: negative N in FRD.
    mean = tail_mean_force(prm, np.array(params.gait.phases), np.array(params.gait.amplitudes), math.radians(8))
    assert mean[5] < 0.0


def test_fin_lift_down_for_positive_angle(prm: np.ndarray) -> None:
    nu = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    down = dyn.tau_lift(prm, nu, np.radians([20.0, 20.0]))
    up = dyn.tau_lift(prm, nu, np.zeros(2))
    assert down[2] > 0.0, 'positive fin angle pushes toward +z (down)'
    assert up[2] < 0.0, 'zero fin angle lifts slightly (C_L(0) < 0)'
    assert abs(down[3]) < 1e-12, 'symmetric fins give no roll moment'


def test_fin_lift_matches_the_paper_fit_at_1_m_s(params: SharkParameters, prm: np.ndarray) -> None:
    fin = params.pectoral_fins
    angle = math.radians(15.0)
    nu = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    tau = dyn.tau_lift(prm, nu, np.array([angle, angle]))
    stab = dyn.tau_lift(pack_without_fins(prm), nu, np.array([angle, angle]))
    lift = 2 * 0.5 * params.environment.rho * fin.area * (fin.lift_slope * angle + fin.lift_at_zero)
    assert tau[2] - stab[2] == pytest.approx(lift)


@pytest.mark.parametrize('u', [1.0, -0.5])
def test_surface_forces_continuous_as_the_cross_flow_vanishes(prm: np.ndarray, u: float) -> None:
    # With no cross flow at a surface its flow angle is exactly 0 from ahead (the step spares the atan there)
    # and pi from behind; a cross flow of 1e-300 m/s changes no force by a bit.
    fins = np.radians([10.0, -5.0])
    still = dyn.tau_lift(prm, np.array([u, 0.2, 0.0, 0.0, 0.0, 0.3]), fins)
    grazing = dyn.tau_lift(prm, np.array([u, 0.2, 1e-300, 0.0, 0.0, 0.3]), fins)
    assert np.any(still != 0.0)
    np.testing.assert_array_equal(still, grazing)


def pack_without_fins(prm: np.ndarray) -> np.ndarray:
    out = prm.copy()
    out[dyn.P_SP] = 0.0
    return out


def test_pitch_is_statically_stable_at_speed(prm: np.ndarray) -> None:
    # dM/dw < 0 at cruise: the stabilizer outweighs the Munk moment (no control reversal).
    u, dw = 1.0, 1e-4
    def pitch(w: float) -> float:
        nu = np.array([u, 0.0, w, 0.0, 0.0, 0.0])
        return float(dyn.tau_lift(prm, nu, np.zeros(2))[4] - dyn.C_nu(prm, nu, 0.0)[4])
    assert (pitch(dw) - pitch(-dw)) / (2 * dw) < 0.0


def test_frozen_dofs_stay_frozen(prm: np.ndarray, params: SharkParameters) -> None:
    kin = np.radians([5, 10, 15, 40, 80, 120, -100, -200, -300])
    x = np.zeros(12)
    for _ in range(500):
        x = dyn.rk4_step(x, prm, kin, np.radians([25.0, 25.0]), 0.04, DofSet.HORIZONTAL.mask, 1e-3)
    assert x[8] == x[9] == x[10] == 0.0
    assert x[2] == x[3] == x[4] == 0.0
    assert abs(x[11]) > 0.0


def test_vehicle_matches_the_batch_kernel(params: SharkParameters) -> None:
    prm = pack(params)
    kin = np.radians([3, -8, 12, 20, 40, -60, -90, 100, 300])
    fins = np.radians([10.0, 12.0])
    vehicle = Vehicle(params)
    state = np.zeros(12)  # at the surface: the same as the vehicle's default state
    m_inv = dyn.masked_inverse(dyn.mass_matrix(prm, 0.01), FULL)  # once, as the batch does
    work = np.empty((dyn.RK4_ROWS, dyn.N_STATE))
    for _ in range(200):
        single = vehicle.step(kin, fins, 0.01, 1e-3)
        dyn.rk4_step_into(state, prm, kin, fins, 0.01, m_inv, 1e-3, work, state)
    np.testing.assert_array_equal(state, single)


def test_timed_step_with_a_still_tail_is_the_held_step(prm: np.ndarray) -> None:
    kin = np.radians([3, -8, 12, 0, 0, 0, 0, 0, 0])
    x = np.array([1.0, -2.0, 3.0, 0.05, -0.1, 0.7, 0.8, 0.1, -0.05, 0.2, -0.1, 0.3])
    held = dyn.rk4_step(x, prm, kin, np.radians([10.0, 12.0]), 0.01, FULL, 4e-3)
    timed = dyn.rk4_step_timed(x, prm, np.stack([kin, kin, kin]), np.radians([10.0, 12.0]), 0.01, FULL, 4e-3)
    np.testing.assert_array_equal(timed, held)


def swimming_tail(t: float) -> np.ndarray:
    """Joint angles, rates and accelerations (9,) of a 1.2 Hz travelling wave with a 6 deg offset, at ``t`` (s)."""
    omega = 2.0 * math.pi * 1.2
    amplitude = np.radians([8.0, 14.0, 20.0])
    phase = omega * t + np.array([0.0, 0.9, 1.8])
    return np.concatenate([math.radians(6.0) + amplitude * np.sin(phase), amplitude * omega * np.cos(phase),
                           -amplitude * omega**2 * np.sin(phase)])


def swim(prm: np.ndarray, dt: float, timed: bool, duration: float = 0.4) -> np.ndarray:
    x = np.array([0.0, 0.0, DEEP, 0.0, 0.0, 0.0, 0.6, 0.0, 0.0, 0.0, 0.0, 0.0])
    fins = np.radians([10.0, 10.0])
    for k in range(round(duration / dt)):
        t = k * dt
        if timed:
            kins = np.stack([swimming_tail(t), swimming_tail(t + dt / 2), swimming_tail(t + dt)])
            x = dyn.rk4_step_timed(x, prm, kins, fins, 0.0, FULL, dt)
        else:  # held over the step at its end's values, as the batch's kinematic tail is
            x = dyn.rk4_step(x, prm, swimming_tail(t + dt), fins, 0.0, FULL, dt)
    return x


def test_kinematics_at_the_stage_times_make_rk4_fourth_order(prm: np.ndarray) -> None:
    reference = swim(prm, 2.5e-4, timed=True)
    def error(dt: float, timed: bool) -> float:
        return float(np.max(np.abs(swim(prm, dt, timed) - reference)))
    timed = [error(dt, True) for dt in (8e-3, 4e-3)]
    held = [error(dt, False) for dt in (8e-3, 4e-3, 1e-3)]
    assert timed[1] < timed[0] / 10.0, f'halving the step should cut the error about 16-fold: {timed}'
    assert held[1] > held[0] / 3.0, f'held kinematics are first order: {held}'
    assert timed[1] < held[2] / 10.0, 'steps of 4 ms on the stage times beat 1 ms held'


def test_vehicle_rejects_a_bad_state(params: SharkParameters) -> None:
    with pytest.raises(ValueError, match=r'state must have shape \(12,\)'):
        Vehicle(params, state=np.zeros(6))


def test_pack_link_length_override(params: SharkParameters) -> None:
    assert pack(params, 0.2)[dyn.P_L] == 0.2
    assert pack(params)[dyn.P_L] == params.tail.link_length
