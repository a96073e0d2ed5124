"""Parameter packing, DOF masks, and the single-vehicle stepping API.

The simulator node advances :class:`Vehicle` and its servo bank many steps per
call (:meth:`Vehicle.advance`); batches (:mod:`shark_sim.batch`) call
:func:`shark_sim.model.dynamics.rk4_step_into` directly. Both run the same
compiled RK4 step.
"""

from __future__ import annotations

import math
from enum import Enum

import numpy as np
from numpy.typing import NDArray

from shark_description.parameters import FormulationName, SharkParameters
from shark_sim import servo
from shark_sim.jit import cached_njit
from shark_sim.model import dynamics as dyn

FloatArray = NDArray[np.float64]


# Beyond these the Euler kinematics (singular at theta = 90 deg) and the hydrodynamic fits stop meaning anything.
MAX_PITCH = math.radians(80.0)
MAX_SPEED = 10.0  # m/s, ten times the cruise speed
MAX_RATE = 20.0  # rad/s


def divergence(x: FloatArray) -> str | None:
    """Why the state (12,) is no longer physical, or None while it is."""
    if not math.isfinite(float(x.sum())):
        return 'the state is not finite'
    if abs(x[4]) > MAX_PITCH:
        return f'pitch {math.degrees(x[4]):.1f} deg beyond +-{math.degrees(MAX_PITCH):g} deg'
    speed = math.sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8])
    if speed > MAX_SPEED:
        return f'speed {speed:.2f} m/s beyond {MAX_SPEED:g} m/s'
    rates = math.sqrt(x[9] * x[9] + x[10] * x[10] + x[11] * x[11])
    if rates > MAX_RATE:
        return f'angular rate {rates:.2f} rad/s beyond {MAX_RATE:g} rad/s'
    return None


@cached_njit(nogil=True, error_model='numpy')
def diverging(x: FloatArray) -> bool:
    """divergence(x) is not None, compiled: the same tests in the same order."""
    if not math.isfinite(x.sum()):
        return True
    if abs(x[4]) > MAX_PITCH:
        return True
    if math.sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8]) > MAX_SPEED:
        return True
    return math.sqrt(x[9] * x[9] + x[10] * x[10] + x[11] * x[11]) > MAX_RATE


@cached_njit(nogil=True, error_model='numpy')
def advance_steps(x: FloatArray, prm: FloatArray, mask: FloatArray, bank: FloatArray, lim: FloatArray,
                  x_w: float, dt: float, steps: int) -> int:
    """``steps`` steps of the servo bank, then the vehicle on the bank's tail and fins, in place.

    Each step is servo_step, then rk4_step with the tail kinematics (angles, rates,
    accelerations of :data:`servo.TAIL`) and fin angles (:data:`servo.FINS`) of the
    stepped bank, the weight at ``x_w``: one node step of the simulator. Stops after
    the first step whose state diverges; returns the number of steps taken.
    """
    # The weight and the DOF set hold over a chunk, so M^-1 is computed once; the rest of each step
    # writes into these buffers, as the batch does: the same operations as servo_step and rk4_step.
    m_inv = dyn.masked_inverse(dyn.mass_matrix(prm, x_w), mask)
    work = np.empty((dyn.RK4_ROWS, dyn.N_STATE))
    kin = np.empty(dyn.N_KIN)
    fins = np.empty(servo.FINS.stop - servo.FINS.start)
    for k in range(steps):
        servo.servo_step_into(bank, lim, dt)
        servo.vehicle_inputs_into(bank, kin, fins)
        dyn.rk4_step_into(x, prm, kin, fins, x_w, m_inv, dt, work, x)
        if diverging(x):
            return k + 1
    return steps


@cached_njit(nogil=True, error_model='numpy')
def bank_nu_dot(x: FloatArray, prm: FloatArray, mask: FloatArray, bank: FloatArray, x_w: float) -> FloatArray:
    """dynamics.nu_dot (6,) on the servo bank's tail kinematics and fin angles, in one compiled call."""
    kin = np.empty(dyn.N_KIN)
    fins = np.empty(servo.FINS.stop - servo.FINS.start)
    servo.vehicle_inputs_into(bank, kin, fins)
    return dyn.nu_dot(x, prm, kin, fins, x_w, mask)


class DofSet(Enum):
    """Which degrees of freedom (u, v, w, p, q, r) are free."""

    FULL = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    # The paper's horizontal analysis: surge, sway and yaw only.
    HORIZONTAL = (1.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    # The paper's vertical analysis: roll and pitch frozen.
    FROZEN_ROLL_PITCH = (1.0, 1.0, 1.0, 0.0, 0.0, 1.0)

    @property
    def mask(self) -> FloatArray:
        """The (6,) mask: 1.0 free, 0.0 frozen."""
        return np.array(self.value, dtype=np.float64)


def pack(params: SharkParameters, link_length: float | None = None,
         formulation: FormulationName = FormulationName.EMULATOR) -> FloatArray:
    """Flatten the parameter set into the kernel's (N_PARAMS,) vector for one formulation.

    Args:
        params: The robot's parameter set.
        link_length: Overrides the formulation's link length (m); the calibration
            sweeps it.
        formulation: Which of the parameter set's formulations sets the switches.

    """
    rb, am, dm = params.rigid_body, params.added_mass, params.damping
    tail, fin, stab, flow = params.tail, params.pectoral_fins, params.stabilizer, params.tail_flow
    form = params.formulations.get(formulation)
    length = params.link_length(formulation) if link_length is None else link_length
    rho = params.environment.rho
    # Lateral areas h L of the links, h the height whose flat-plate added mass pi rho h^2 L / 4 is the
    # paper's A_ci; the caudal fin as a triangle of its chord and height, its area centre 2/3 chord aft.
    link_areas = [math.sqrt(4.0 * added * length / (math.pi * rho)) for added in tail.link_added_mass]
    cross_flow = flow.cross_flow_drag if form.tail_cross_flow else 0.0
    values = {
        dyn.P_M: rb.mass, dyn.P_IX: rb.inertia_x, dyn.P_IY: rb.inertia_y, dyn.P_IZ: rb.inertia_z,
        dyn.P_XUD: am.X_udot, dyn.P_YVD: am.Y_vdot, dyn.P_ZWD: am.Z_wdot,
        dyn.P_KPD: am.K_pdot, dyn.P_MQD: am.M_qdot, dyn.P_NRD: am.N_rdot,
        dyn.P_XU: dm.X_u, dyn.P_YV: dm.Y_v, dyn.P_ZW: dm.Z_w,
        dyn.P_KP: dm.K_p, dyn.P_MQ: dm.M_q, dyn.P_NR: dm.N_r,
        dyn.P_XUU: dm.X_uu, dyn.P_YVV: dm.Y_vv, dyn.P_ZWW: dm.Z_ww,
        dyn.P_KPP: dm.K_pp, dyn.P_MQQ: dm.M_qq, dyn.P_NRR: dm.N_rr,
        dyn.P_BG: params.restoring.BG, dyn.P_RHO: params.environment.rho, dyn.P_G: params.environment.g,
        dyn.P_MW: params.barycenter.weight_mass,
        dyn.P_XJ1: tail.joint1_x,
        dyn.P_L: length,
        dyn.P_A1: tail.link_added_mass[0], dyn.P_A2: tail.link_added_mass[1],
        dyn.P_A3: tail.link_added_mass[2],
        dyn.P_SP: fin.area, dyn.P_XP: fin.x, dyn.P_YP: fin.y, dyn.P_ZP: fin.z,
        dyn.P_CL1: fin.lift_slope, dyn.P_CL0: fin.lift_at_zero,
        dyn.P_CD2: fin.drag_quadratic, dyn.P_CD1: fin.drag_linear,
        dyn.P_AMAX: fin.fit_angle_limit,
        dyn.P_SH: stab.lift_area if form.stabilizer else 0.0, dyn.P_XH: stab.x, dyn.P_AMAXH: stab.fit_angle_limit,
        dyn.P_HEIGHT: rb.height,
        dyn.P_FIN_FLOW: 1.0 if form.fin_local_flow else 0.0,
        dyn.P_CD0: 0.0 if form.fin_rest_drag_in_hull else fin.drag_at_zero,
        dyn.P_SURFACE: 1.0 if form.free_surface else 0.0,
        dyn.P_UREF: flow.reference_speed if form.speed_scaled_derivatives else 0.0,
        dyn.P_CDX: cross_flow,
        dyn.P_SX1: link_areas[0], dyn.P_SX2: link_areas[1], dyn.P_SX3: link_areas[2],
        dyn.P_SCF: 0.5 * tail.caudal_fin_length * tail.caudal_fin_height,
        dyn.P_XCF: 2.0 * tail.caudal_fin_length / 3.0,
        # Lighthill's m at the trailing edge: the last link's added mass per unit length.
        dyn.P_MTE: tail.link_added_mass[2] / length if form.tail_trailing_edge else 0.0,
    }
    if len(values) != dyn.N_PARAMS:
        msg = f'pack() fills {len(values)} of {dyn.N_PARAMS} kernel parameters'
        raise AssertionError(msg)
    out = np.empty(dyn.N_PARAMS)
    for index, value in values.items():
        out[index] = value
    return out


class Vehicle:
    """One shark stepped in real time: the simulator node's view of the model.

    Args:
        params: The robot's parameter set.
        dofs: Free degrees of freedom.
        state: Initial [eta, nu] (12,), SI; at rest at the origin when omitted.
        formulation: The parameter set's formulation; the emulator's by default.

    """

    def __init__(self, params: SharkParameters, dofs: DofSet = DofSet.FULL,
                 state: FloatArray | None = None, formulation: FormulationName = FormulationName.EMULATOR) -> None:
        self._prm = pack(params, formulation=formulation)
        self._mask = dofs.mask
        self._x = np.zeros(dyn.N_STATE) if state is None else np.array(state, dtype=np.float64)
        if self._x.shape != (dyn.N_STATE,):
            msg = f'state must have shape ({dyn.N_STATE},), got {self._x.shape}'
            raise ValueError(msg)

    @property
    def state(self) -> FloatArray:
        """A copy of [eta, nu] (12,): NED position (m), Euler angles (rad), body velocities."""
        return self._x.copy()

    @property
    def packed(self) -> tuple[FloatArray, FloatArray]:
        """The kernels' parameter vector (N_PARAMS,) and DOF mask (6,), for compiled callers of :func:`bank_nu_dot`;
        not to be written."""
        return self._prm, self._mask

    def place(self, state: FloatArray) -> None:
        """Put the vehicle at ``state`` (12,): the simulator's correction after a contact with the seabed."""
        x = np.array(state, dtype=np.float64)
        if x.shape != (dyn.N_STATE,):
            msg = f'state must have shape ({dyn.N_STATE},), got {x.shape}'
            raise ValueError(msg)
        self._x = x

    def nu_dot(self, bank: FloatArray, x_w: float) -> FloatArray:
        """Body accelerations (6,) at the current state, m/s^2 and rad/s^2, on the servo ``bank``'s tail and fins
        (as :meth:`advance` steps them) with the weight at ``x_w`` (m): what the IMU feels."""
        return bank_nu_dot(self._x, self._prm, self._mask, bank, float(x_w))

    def step(self, kin: FloatArray, fins: FloatArray, x_w: float, dt: float) -> FloatArray:
        """Advance by ``dt`` (s) and return the new state (a copy).

        Args:
            kin: Tail joint angles, rates, accelerations (9,), rad, rad/s, rad/s^2.
            fins: Pectoral fin angles (port, starboard), rad.
            x_w: Movable weight position, m, forward positive.
            dt: Step, s.

        """
        self._x = dyn.rk4_step(self._x, self._prm, np.asarray(kin, dtype=np.float64),
                               np.asarray(fins, dtype=np.float64), float(x_w), self._mask, float(dt))
        return self._x.copy()

    def advance(self, bank: FloatArray, lim: FloatArray, x_w: float, dt: float, steps: int) -> int:
        """``steps`` steps of ``dt`` (s) driven by the servo ``bank`` (stepped in place, limits ``lim``).

        The same steps as servo.servo_step then :meth:`step` with the bank's tail and
        fins, in one compiled call. Stops after a step whose state diverges; returns the
        steps taken.
        """
        return int(advance_steps(self._x, self._prm, self._mask, bank, lim, float(x_w), float(dt), int(steps)))
