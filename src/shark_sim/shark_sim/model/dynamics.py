"""Six-DOF dynamics of the robotic shark: one source for the node and the batch.

Fossen's notation throughout (Fossen, *Handbook of Marine Craft Hydrodynamics and
Motion Control*, 2nd ed., 2021; equation numbers from that book):

    eta_dot = J(eta) nu                                   (2.53)
    M nu_dot + C(nu) nu + D(nu) nu + g(eta) = tau         (6.1)

State per vehicle ``x = [eta, nu]`` (12,), SI units: eta = [x, y, z, phi, theta,
psi] in NED (m, rad), nu = [u, v, w, p, q, r] in body FRD (m/s, rad/s). The body
origin is the CG with the movable weight centred; moving the weight by ``x_w``
moves the CG to r_g = (m_w x_w / m, 0, 0).

Inputs held over one step: tail kinematics ``kin`` (9,) = joint angles, rates and
accelerations (rad, rad/s, rad/s^2), relative angles about body z; pectoral fin
angles ``fins`` (2,) = (port, starboard) in rad, positive leading edge down (lift
toward +z); weight position ``x_w`` in m (forward positive); DOF mask (6,) with 1
for a free and 0 for a frozen degree of freedom.

Every function is numba-compiled; with ``NUMBA_DISABLE_JIT=1`` the same source
runs as plain Python (the benchmark's naive baseline). The ``*_into`` variants write
into arrays the caller owns and allocate nothing, so the batch's loop over steps
runs without touching the heap; the allocating functions wrap them, and both give
the same floating-point operations in the same order, hence identical results.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shark_sim.jit import cached_njit

FloatArray = NDArray[np.float64]
# What the state derivative's parts index: an array, or the same values as a tuple (shark_sim.model.lanes).
Values = FloatArray | tuple[float, ...]

# Layout of the parameter vector built by shark_sim.model.vehicle.pack().
P_M = 0
P_IX = 1
P_IY = 2
P_IZ = 3
P_XUD = 4
P_YVD = 5
P_ZWD = 6
P_KPD = 7
P_MQD = 8
P_NRD = 9
P_XU = 10
P_YV = 11
P_ZW = 12
P_KP = 13
P_MQ = 14
P_NR = 15
P_XUU = 16
P_YVV = 17
P_ZWW = 18
P_KPP = 19
P_MQQ = 20
P_NRR = 21
P_BG = 22
P_RHO = 23
P_G = 24
P_MW = 25
P_XJ1 = 26
P_L = 27
P_A1 = 28
P_A2 = 29
P_A3 = 30
P_SP = 31
P_XP = 32
P_YP = 33
P_ZP = 34
P_CL1 = 35
P_CL0 = 36
P_CD2 = 37
P_CD1 = 38
P_AMAX = 39
P_SH = 40
P_XH = 41
P_AMAXH = 42
P_HEIGHT = 43
# The formulation's switches and the tail's terms in the oncoming flow (docs/turning.md): pack() fills
# them from the parameter set's formulation; a zero turns a term off.
P_FIN_FLOW = 44  # 1.0: the fins' fit takes the local angle of attack; 0.0: the geometric fin angle (paper)
P_CD0 = 45  # fin drag at zero angle added to the hull's: the paper's C_D(0), or 0 where the hull holds it
P_SURFACE = 46  # 1.0: the free surface (buoyancy of the submerged share); 0.0: always submerged
P_UREF = 47  # m/s: Y_v, Z_w, M_q, N_r scale with speed / P_UREF (Fossen's linear derivatives); 0.0: constant
P_CDX = 48  # cross-flow drag coefficient of the tail links and the caudal fin; 0.0: no resistive tail
P_SX1 = 49  # lateral areas of links 1-3, then the caudal fin, m^2
P_SX2 = 50
P_SX3 = 51
P_SCF = 52
P_XCF = 53  # centre of the caudal fin's area behind the end of link 3, m
P_MTE = 54  # lateral added mass per unit length at the trailing edge, kg/m; 0.0: no trailing-edge flux
N_PARAMS = 55

N_STATE = 12
N_KIN = 9
_TINY_SPEED2 = 1e-12

# Cached to disk; releases the GIL; numpy semantics for division by zero (no exception in the hot loop).
_jit = cached_njit(nogil=True, error_model='numpy')
# The step's functions allocate nothing, so they run without numba's reference counting (_nrt=False: a
# function that allocated would fail to compile). With it, every array argument and every row view
# (work[0]) cost an atomic increment and decrement of the array's count, 22 per x_dot_into call: perf put
# 40 % of Vehicle.advance in those two atomics (docs/benchmarks.md). The stage's parts are inlined into
# the step at numba's IR level, which spares the calls that pass each array as seven scalars.
# numba's stubs do not list _nrt, hence the mapping.
_STEP_OPTIONS: dict[str, Any] = {'nogil': True, 'error_model': 'numpy', '_nrt': False}
_kernel = cached_njit(**_STEP_OPTIONS)
_inline = cached_njit(inline='always', **_STEP_OPTIONS)


@_inline
def cg_offset(prm: Values, x_w: float) -> float:
    """x_g (m): CG position along body x when the weight sits at ``x_w`` (m)."""
    return float(prm[P_MW] * x_w / prm[P_M])


@_jit
def mass_matrix(prm: FloatArray, x_w: float) -> FloatArray:
    """M = M_RB + M_A (6, 6), kg and kg m^2.

    M_RB about the body origin with the CG at r_g = (x_g, 0, 0) (Fossen 3.44),
    inertia about the origin raised by the weight's m_w x_w^2 in pitch and yaw;
    M_A = -diag(X_udot, Y_vdot, Z_wdot, K_pdot, M_qdot, N_rdot) (Fossen 6.45).
    """
    out = np.empty((6, 6))
    mass_matrix_into(prm, x_w, out)
    return out


@_kernel
def mass_matrix_into(prm: FloatArray, x_w: float, out: FloatArray) -> None:
    """:func:`mass_matrix` written into ``out`` (6, 6)."""
    m = prm[P_M]
    mxg = m * cg_offset(prm, x_w)
    shift = prm[P_MW] * x_w * x_w
    out[:] = 0.0
    out[0, 0] = m - prm[P_XUD]
    out[1, 1] = m - prm[P_YVD]
    out[2, 2] = m - prm[P_ZWD]
    out[3, 3] = prm[P_IX] - prm[P_KPD]
    out[4, 4] = prm[P_IY] + shift - prm[P_MQD]
    out[5, 5] = prm[P_IZ] + shift - prm[P_NRD]
    # -m S(r_g) in the upper right block, m S(r_g) in the lower left.
    out[1, 5] = mxg
    out[5, 1] = mxg
    out[2, 4] = -mxg
    out[4, 2] = -mxg


@_jit
def masked_inverse(mat: FloatArray, mask: FloatArray) -> FloatArray:
    """Inverse of ``mat`` restricted to the free DOFs (zero rows/cols for frozen).

    Freezing a DOF removes its row and column from M nu_dot = f: the constraint
    force absorbs that equation. Gauss-Jordan without pivoting; M is SPD.
    """
    n = mat.shape[0]
    out = np.empty((n, n))
    masked_inverse_into(mat, mask, np.empty((n, 2 * n)), out)
    return out


@_kernel
def masked_inverse_into(mat: FloatArray, mask: FloatArray, work: FloatArray, out: FloatArray) -> None:
    """:func:`masked_inverse` written into ``out`` (n, n); ``work`` (n, 2 n) is scratch."""
    n = mat.shape[0]
    work[:] = 0.0
    for i in range(n):
        for j in range(n):
            if mask[i] != 0.0 and mask[j] != 0.0:
                work[i, j] = mat[i, j]
        if mask[i] == 0.0:
            work[i, i] = 1.0
        work[i, n + i] = 1.0
    for col in range(n):
        pivot = work[col, col]
        for j in range(2 * n):
            work[col, j] /= pivot
        for row in range(n):
            if row != col:
                factor = work[row, col]
                if factor != 0.0:
                    for j in range(2 * n):
                        work[row, j] -= factor * work[col, j]
    out[:] = 0.0
    for i in range(n):
        for j in range(n):
            if mask[i] != 0.0 and mask[j] != 0.0:
                out[i, j] = work[i, n + j]


# A wrench or an acceleration as values: the state derivative keeps its terms in registers. LLVM cannot tell a
# scratch array from the step's other arrays, so terms stored in one went through memory, and every parameter
# read after such a store was read again (the bare model 1.07x for R and T alone, docs/benchmarks.md).
Vector6 = tuple[float, float, float, float, float, float]


@_inline
def _store(values: Vector6, out: FloatArray, at: int) -> None:
    """``values`` into ``out[at:at + 6]``."""
    for i in range(6):
        out[at + i] = values[i]


@_inline
def _minus(a: Vector6, b: Vector6) -> Vector6:
    """a - b, entry by entry."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3], a[4] - b[4], a[5] - b[5])


# M's nonzeros (mass_matrix_into): surge and roll alone, sway with yaw and heave with pitch, each pair coupled
# by m x_g (the CG on the body x axis, the added mass diagonal). masked_inverse eliminates only where a factor
# is nonzero, so M^-1 has exactly M's zeros, whatever the mask: 10 entries of 36.
MASS_PATTERN = ((0,), (1, 5), (2, 4), (3,), (2, 4), (1, 5))


MassPattern = tuple[float, float, float, float, float, float, float, float, float, float]


@_inline
def m_inv_pattern(m_inv: FloatArray) -> MassPattern:
    """M^-1's entries on MASS_PATTERN, row by row: (0,0), (1,1), (1,5), (2,2), (2,4), (3,3), (4,2), (4,4), (5,1),
    (5,5)."""
    return (m_inv[0, 0], m_inv[1, 1], m_inv[1, 5], m_inv[2, 2], m_inv[2, 4], m_inv[3, 3], m_inv[4, 2], m_inv[4, 4],
            m_inv[5, 1], m_inv[5, 5])


@_inline
def m_inv_product_values(m: MassPattern, force: Vector6) -> Vector6:
    """M^-1 force: m/s^2 and rad/s^2 from N and N m, given M^-1's :func:`m_inv_pattern`.

    Each row sums its terms in column order from 0.0, as the full product does, so the result has the
    full product's bits for a finite force: a term left out is zero times a finite force, which leaves
    a sum from +0.0 as it is (such a sum is never -0.0). A force that is not finite spoils only the
    rows it couples to, where the full product made all six NaN; the state is not finite either way.
    Writing the 10 products out spares the step 26 multiplications and additions a stage (the bare
    model 1.07x, docs/benchmarks.md).
    """
    f0, f1, f2, f3, f4, f5 = force
    return (0.0 + m[0] * f0, (0.0 + m[1] * f1) + m[2] * f5, (0.0 + m[3] * f2) + m[4] * f4, 0.0 + m[5] * f3,
            (0.0 + m[6] * f2) + m[7] * f4, (0.0 + m[8] * f1) + m[9] * f5)


@_inline
def m_inv_product_into(m_inv: FloatArray, force: Vector6, out: FloatArray, at: int) -> None:
    """:func:`m_inv_product_values` of ``m_inv`` (6, 6) into ``out[at:at + 6]``."""
    _store(m_inv_product_values(m_inv_pattern(m_inv), force), out, at)


@_jit
def R_zyx(phi: float, theta: float, psi: float) -> FloatArray:
    """R_b^n(Theta) (3, 3): body to NED rotation, zyx convention (Fossen 2.18)."""
    out = np.empty((3, 3))
    R_zyx_into(phi, theta, psi, out)
    return out


@_kernel
def R_zyx_into(phi: float, theta: float, psi: float, out: FloatArray) -> None:
    """:func:`R_zyx` written into ``out`` (3, 3)."""
    entries = _rotation(math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi))
    for k in range(9):
        out[k // 3, k % 3] = entries[k]


Matrix3 = tuple[float, float, float, float, float, float, float, float, float]


@_inline
def _rotation(cphi: float, sphi: float, cth: float, sth: float, cpsi: float, spsi: float) -> Matrix3:
    """R_zyx's entries, row by row, from the angles' cosines and sines, which x_dot shares with T and g.

    Values, not an array: the derivative keeps them in registers (LLVM does not know that a scratch
    matrix is not one of the step's other arrays, so stored ones went through memory each stage).
    """
    return (cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth,
            spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi,
            -sth, cth * sphi, cth * cphi)


@_jit
def T_zyx(phi: float, theta: float) -> FloatArray:
    """T(Theta) (3, 3): body rates to Euler-angle rates (Fossen 2.28.

    Singular at theta = +-pi/2.
    """
    out = np.empty((3, 3))
    T_zyx_into(phi, theta, out)
    return out


@_kernel
def T_zyx_into(phi: float, theta: float, out: FloatArray) -> None:
    """:func:`T_zyx` written into ``out`` (3, 3)."""
    cth = math.cos(theta)
    entries = _euler_rates(math.cos(phi), math.sin(phi), cth, math.sin(theta) / cth)
    for k in range(9):
        out[k // 3, k % 3] = entries[k]


@_inline
def _euler_rates(cphi: float, sphi: float, cth: float, tth: float) -> Matrix3:
    """T_zyx's entries, row by row, from the angles' cosines, sines and tan(theta) (values, as :func:`_rotation`)."""
    return (1.0, sphi * tth, cphi * tth,
            0.0, cphi, -sphi,
            0.0, sphi / cth, cphi / cth)


@_jit
def C_nu(prm: FloatArray, nu: FloatArray, x_w: float) -> FloatArray:
    """C(nu) nu = (C_RB(nu) + C_A(nu)) nu (6,), N and N m.

    Rigid body about the origin with the CG at r_g (Fossen 3.55, vector form):
        f = m (nu2 x nu1 + nu2 x (nu2 x r_g)),
        m = nu2 x (I_o nu2) + m r_g x (nu2 x nu1).
    Added mass, diagonal (Fossen 6.46): with a1 = A11 nu1, b = A22 nu2,
        f = nu2 x a1,  m = nu1 x a1 + nu2 x b.
    The pitch entry of nu1 x a1 is the Munk moment (X_udot - Z_wdot) u w.
    Both are skew in nu, so nu . C(nu) nu = 0.
    """
    out = np.empty(6)
    _store(C_nu_values(prm, _vector6(nu, 0), x_w), out, 0)
    return out


@_inline
def _vector6(values: Values, at: int) -> Vector6:
    """``values[at:at + 6]`` as values: no slice, which would be a new array whose reference counting costs two
    atomic operations."""
    return (values[at], values[at + 1], values[at + 2], values[at + 3], values[at + 4], values[at + 5])


@_inline
def C_nu_values(prm: Values, nu: Vector6, x_w: float) -> Vector6:
    """:func:`C_nu` as values, of nu as values.

    The state derivative's parts take nu as values read with constant indices: numba reads a
    tuple's entry at an index it does not know through a switch over every entry, and the
    batch's lanes (shark_sim.model.lanes) pass tuples.
    """
    m = prm[P_M]
    xg = cg_offset(prm, x_w)
    shift = prm[P_MW] * x_w * x_w
    u, v, w, p, q, r = nu
    # nu2 x nu1
    c1 = q * w - r * v
    c2 = r * u - p * w
    c3 = p * v - q * u
    # nu2 x (nu2 x r_g) with r_g = (xg, 0, 0)
    d1 = -(q * q + r * r) * xg
    d2 = p * q * xg
    d3 = p * r * xg
    ix, iy, iz = prm[P_IX], prm[P_IY] + shift, prm[P_IZ] + shift
    au, av, aw = -prm[P_XUD] * u, -prm[P_YVD] * v, -prm[P_ZWD] * w
    bp, bq, br = -prm[P_KPD] * p, -prm[P_MQD] * q, -prm[P_NRD] * r
    # The moment: nu2 x I_o nu2 + m r_g x (nu2 x nu1); r_g x c = (0, -xg c3, xg c2)
    return (m * (c1 + d1) + (q * aw - r * av),
            m * (c2 + d2) + (r * au - p * aw),
            m * (c3 + d3) + (p * av - q * au),
            (q * iz * r - r * iy * q) + (v * aw - w * av) + (q * br - r * bq),
            (r * ix * p - p * iz * r) - m * xg * c3 + (w * au - u * aw) + (r * bp - p * br),
            (p * iy * q - q * ix * p) + m * xg * c2 + (u * av - v * au) + (p * bq - q * bp))


@_jit
def D_nu(prm: FloatArray, nu: FloatArray) -> FloatArray:
    """D(nu) nu (6,): linear plus quadratic damping (Fossen 6.62), N and N m.

    With Fossen's negative derivatives, D(nu) nu = -(D_l + D_q |nu|) nu, which
    dissipates: nu . D(nu) nu >= 0. With P_UREF > 0 the linear sway, heave, pitch
    and yaw derivatives are the table's figures at the speed P_UREF, scaled by the
    speed |nu1| / P_UREF; surge and roll keep theirs.
    """
    out = np.empty(6)
    _store(D_nu_values(prm, _vector6(nu, 0)), out, 0)
    return out


@_inline
def _damping(linear: float, quadratic: float, nu_i: float) -> float:
    """One DOF's entry of D(nu) nu at its velocity ``nu_i``, from its linear and quadratic derivatives."""
    return float(-(linear + quadratic * abs(nu_i)) * nu_i)


@_inline
def D_nu_values(prm: Values, nu: Vector6) -> Vector6:
    """:func:`D_nu` as values, of nu as values (read with constant indices, as :func:`C_nu_values`)."""
    u, v, w, p, q, r = nu
    d_u = _damping(prm[P_XU], prm[P_XUU], u)
    d_v = _damping(prm[P_YV], prm[P_YVV], v)
    d_w = _damping(prm[P_ZW], prm[P_ZWW], w)
    d_p = _damping(prm[P_KP], prm[P_KPP], p)
    d_q = _damping(prm[P_MQ], prm[P_MQQ], q)
    d_r = _damping(prm[P_NR], prm[P_NRR], r)
    if prm[P_UREF] > 0.0:
        # Cross-flow derivatives grow with the speed the body meets the flow at: Fossen writes
        # Y_v = 0.5 rho L^2 U Y_v' and N_r = 0.5 rho L^4 U N_r' (the prime system). The table's
        # figures hold at P_UREF; add (U / P_UREF - 1) times them to sway, heave, pitch and yaw.
        extra = math.sqrt(u * u + v * v + w * w) / prm[P_UREF] - 1.0
        d_v -= extra * prm[P_YV] * v
        d_w -= extra * prm[P_ZW] * w
        d_q -= extra * prm[P_MQ] * q
        d_r -= extra * prm[P_NR] * r
    return (d_u, d_v, d_w, d_p, d_q, d_r)


@_inline
def submerged_fraction(prm: Values, z: float) -> float:
    """Share of the hull under water with the CG at depth ``z`` (m, NED).

    The emulator's free surface, which the paper does not model: the hull counts
    as a vertical prism of its height, fully submerged from z = height / 2 down.
    So a neutrally buoyant shark that rises floats just awash instead of flying.
    Without the free surface (P_SURFACE = 0, the paper's model) it is always 1.
    """
    if prm[P_SURFACE] == 0.0:
        return 1.0
    return float(min(max(0.5 + z / prm[P_HEIGHT], 0.0), 1.0))


@_jit
def g_eta(prm: FloatArray, eta: FloatArray, x_w: float) -> FloatArray:
    """g(eta) (6,): restoring forces (Fossen 4.6), N and N m.

    W = m g; B = W times the submerged fraction (neutrally buoyant when submerged).
    r_g = (x_g, 0, 0) from the weight, r_b = (0, 0, -BG): the buoyancy centre
    sits BG above the nominal CG.
    """
    out = np.empty(6)
    g_eta_into(prm, eta, x_w, out)
    return out


@_kernel
def g_eta_into(prm: FloatArray, eta: FloatArray, x_w: float, out: FloatArray) -> None:
    """:func:`g_eta` written into ``out`` (6,); ``eta`` may be a whole state (eta comes first)."""
    phi, theta = eta[3], eta[4]
    _store(_restoring(prm, eta[2], math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), x_w), out, 0)


@_inline
def _restoring(prm: Values, z: float, cphi: float, sphi: float, cth: float, sth: float, x_w: float) -> Vector6:
    """g(eta) as values, from the depth and the roll and pitch cosines and sines."""
    weight = prm[P_M] * prm[P_G]
    buoyancy = weight * submerged_fraction(prm, z)
    xg = cg_offset(prm, x_w)
    zb = -prm[P_BG]
    net = weight - buoyancy
    return (net * sth, -net * cth * sphi, -net * cth * cphi, -zb * buoyancy * cth * sphi,
            -zb * buoyancy * sth + xg * weight * cth * cphi, -xg * weight * cth * sphi)


@_kernel
def potential_energy(prm: FloatArray, eta: FloatArray, x_w: float) -> float:
    """U(eta) (J) whose gradient g(eta) approximates, gravity at r_g and buoyancy at r_b (submerged hull)."""
    weight = prm[P_M] * prm[P_G]
    xg = cg_offset(prm, x_w)
    phi, theta = eta[3], eta[4]
    return float(weight * xg * math.sin(theta) - weight * prm[P_BG] * math.cos(theta) * math.cos(phi))


@_jit
def tau_tail(prm: FloatArray, kin: FloatArray) -> FloatArray:
    """tau_c (6,): Lighthill reactive force of the three tail links on the hull.

    Link i hangs from joint i at absolute angle theta_ci = alpha_1 + ... + alpha_i
    from the body's aft axis, direction d_i = (-cos, -sin) in the body x-y plane,
    normal n_i = (sin, -cos). The normal acceleration of its midpoint, from the
    whole chain (each earlier link's angular and centripetal acceleration plus its
    own), gives F_ci = -A_ci a_n,i along n_i at the midpoint; N_c is r x F.
    A positive joint angle swings the tail toward port (rotation about body +z).
    """
    out = np.empty(6)
    tau_tail_into(prm, kin, out)
    return out


@_kernel
def tau_tail_into(prm: FloatArray, kin: FloatArray, out: FloatArray) -> None:
    """:func:`tau_tail` written into ``out`` (6,)."""
    cos_links, sin_links = _link_cos_sin(kin)
    _tau_tail_of_links(prm, kin, cos_links, sin_links, out)


@_inline
def _link_cos_sin(kin: FloatArray) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Cosines and sines of the links' absolute angles theta_c1..3, the running sums of the joint angles.

    The reactive force and the flow geometry both need them: taken once where a step needs both.
    """
    theta1 = 0.0 + kin[0]
    theta2 = theta1 + kin[1]
    theta3 = theta2 + kin[2]
    return ((math.cos(theta1), math.cos(theta2), math.cos(theta3)),
            (math.sin(theta1), math.sin(theta2), math.sin(theta3)))


@_inline
def _tau_tail_of_links(prm: FloatArray, kin: FloatArray, cos_links: tuple[float, float, float],
                       sin_links: tuple[float, float, float], out: FloatArray) -> None:
    """:func:`tau_tail_into` given the links' :func:`_link_cos_sin`."""
    length = prm[P_L]
    ax = 0.0
    ay = 0.0
    px = prm[P_XJ1]
    py = 0.0
    theta_dot = 0.0
    theta_ddot = 0.0
    for i in range(6):  # a fixed count: the zeros become stores, not a memset call
        out[i] = 0.0
    for i in range(3):
        theta_dot += kin[3 + i]
        theta_ddot += kin[6 + i]
        ct, st = cos_links[i], sin_links[i]
        dx, dy = -ct, -st
        nx, ny = st, -ct
        # link's own acceleration of a point at distance s: s (theta_ddot n - theta_dot^2 d)
        ox = theta_ddot * nx - theta_dot * theta_dot * dx
        oy = theta_ddot * ny - theta_dot * theta_dot * dy
        mid_ax = ax + 0.5 * length * ox
        mid_ay = ay + 0.5 * length * oy
        force = -prm[P_A1 + i] * (mid_ax * nx + mid_ay * ny)
        fx, fy = force * nx, force * ny
        mx = px + 0.5 * length * dx
        my = py + 0.5 * length * dy
        out[0] += fx
        out[1] += fy
        out[5] += mx * fy - my * fx
        ax += length * ox
        ay += length * oy
        px += length * dx
        py += length * dy


# Layout of the tail's flow geometry (tail_flow_geometry_into): one row per element (links 1-3, the
# caudal fin, the trailing edge) holding its point, normal, aft direction and velocity from the joints.
N_FLOW_ELEMENTS = 5
N_FLOW_GEOMETRY = 8
FLOW_CAUDAL = 3
FLOW_EDGE = 4


@_inline
def flow_terms_on(prm: Values) -> bool:
    """Whether the formulation has any of the tail's terms in the oncoming flow."""
    return bool(prm[P_CDX] != 0.0 or prm[P_MTE] != 0.0)


@_kernel
def tail_flow_geometry_into(prm: FloatArray, kin: FloatArray, geo: FloatArray, row: int = 0) -> None:
    """The tail's flow elements for the step's joint kinematics into ``geo`` (N_FLOW_ELEMENTS, >= N_FLOW_GEOMETRY).

    Row row + k holds geo[row + k, :8] = (x, y, n_x, n_y, d_x, d_y, vk_x, vk_y): the point
    in the body x-y plane (m), the link's normal n = (sin, -cos) and aft direction
    d = (-cos, -sin) of its absolute angle, and the point's velocity relative to the
    hull from the joints' rates (m/s). Elements: the midpoints of links 1-3, the
    centre of the caudal fin's area (P_XCF behind the end of link 3, on it) and the
    trailing edge (the end of link 3, where the reactive model's chain ends).
    """
    cos_links, sin_links = _link_cos_sin(kin)
    _flow_geometry_of_links(prm, kin, cos_links, sin_links, geo, row)


@_inline
def _flow_geometry_of_links(prm: FloatArray, kin: FloatArray, cos_links: tuple[float, float, float],
                            sin_links: tuple[float, float, float], geo: FloatArray, row: int) -> None:
    """:func:`tail_flow_geometry_into` given the links' :func:`_link_cos_sin`."""
    length = prm[P_L]
    px = prm[P_XJ1]
    py = 0.0
    vx = 0.0
    vy = 0.0
    theta_dot = 0.0
    nx = 0.0
    ny = -1.0
    dx = -1.0
    dy = 0.0
    for i in range(3):
        theta_dot += kin[3 + i]
        ct, st = cos_links[i], sin_links[i]
        dx, dy = -ct, -st
        nx, ny = st, -ct
        half = 0.5 * length
        _flow_element(geo, row + i, px + half * dx, py + half * dy, nx, ny, dx, dy,
                      vx + half * theta_dot * nx, vy + half * theta_dot * ny)
        px += length * dx
        py += length * dy
        vx += length * theta_dot * nx
        vy += length * theta_dot * ny
    arm = prm[P_XCF]
    _flow_element(geo, row + FLOW_CAUDAL, px + arm * dx, py + arm * dy, nx, ny, dx, dy,
                  vx + arm * theta_dot * nx, vy + arm * theta_dot * ny)
    _flow_element(geo, row + FLOW_EDGE, px, py, nx, ny, dx, dy, vx, vy)


@_kernel
def _flow_element(geo: FloatArray, k: int, x: float, y: float, nx: float, ny: float, dx: float, dy: float,
                  vx: float, vy: float) -> None:
    geo[k, 0] = x
    geo[k, 1] = y
    geo[k, 2] = nx
    geo[k, 3] = ny
    geo[k, 4] = dx
    geo[k, 5] = dy
    geo[k, 6] = vx
    geo[k, 7] = vy


@_inline
def _cross_flow_y(u: float, v: float, r: float, x: float, y: float, nx: float, ny: float,
                  vkx: float, vky: float, coefficient: float) -> tuple[float, float]:
    """(F_x, F_y) of quadratic cross-flow drag, coefficient * |w_n| w_n against n, at point (x, y)."""
    w_n = (u - r * y + vkx) * nx + (v + r * x + vky) * ny
    force = -coefficient * abs(w_n) * w_n
    return force * nx, force * ny


@_inline
def _edge_flux(u: float, v: float, r: float, x: float, y: float, nx: float, ny: float, dx: float, dy: float,
               vkx: float, vky: float, mass: float) -> tuple[float, float]:
    """(F_x, F_y) of the trailing-edge momentum flux m (w_n u_t n - w_n^2 d / 2) at point (x, y)."""
    rel_x = u - r * y + vkx
    rel_y = v + r * x + vky
    w_n = rel_x * nx + rel_y * ny
    u_t = rel_x * dx + rel_y * dy
    normal = mass * w_n * u_t
    along = -0.5 * mass * w_n * w_n
    return normal * nx + along * dx, normal * ny + along * dy


@_jit
def tau_tail_flow(prm: FloatArray, kin: FloatArray, nu: FloatArray) -> FloatArray:
    """tau (6,): the tail's forces in the oncoming flow, beyond the reactive force and the hull's derivatives.

    Two candidates of the turning study (docs/turning.md), each off when its
    coefficient is zero. The velocity of a tail point relative to the water is the
    hull's nu1 + nu2 x r plus the joints' motion; w_n is its component along the
    link normal n, u_t along the aft direction d.

    - Resistive cross flow (P_CDX, Taylor's resistive theory as quasi-steady fish-robot
      models use it): each link and the caudal fin take 0.5 rho C_D S |w_n| w_n against n
      at their point.
    - Trailing-edge momentum flux (P_MTE = m, Lighthill's 1971 large-amplitude
      elongated-body theory): the wake shed at the trailing edge carries m w_n n
      away at the rate -u_t, so the edge takes m (w_n u_t n - w_n^2 d / 2).

    The flux is the increment over that of a straight, still tail: for one it is
    a pair of linear derivatives (Y_v = -m U, N_r = -m U x_te^2) of the kind and
    size Table 2's hold, so it vanishes for a straight tail at rest on the hull,
    whatever the hull does. The cross flow is added whole: Table 2's quadratic sway
    and yaw derivatives (13.04 kg/m, 0.52 kg m^2) are far below what it gives for
    the tail alone (about 37 kg/m and 9 kg m^2), so they cannot hold it.
    """
    out = np.zeros(6)
    geo = np.empty((N_FLOW_ELEMENTS, N_FLOW_GEOMETRY))
    tail_flow_geometry_into(prm, kin, geo)
    force_x, force_y, moment_z = tail_flow_values(prm, geo, 0, nu, 0)
    out[0] += force_x
    out[1] += force_y
    out[5] += moment_z
    return out


@_inline
def tail_flow_values(prm: FloatArray, geo: FloatArray, row: int, vel: FloatArray,
                     nu_at: int) -> tuple[float, float, float]:
    """:func:`tau_tail_flow`'s X, Y (N) and N (N m), its only nonzero entries, for the flow geometry in ``geo``
    from ``row``, nu at ``nu_at``."""
    u, v, r = vel[nu_at], vel[nu_at + 1], vel[nu_at + 5]
    fx_sum = 0.0
    fy_sum = 0.0
    n_sum = 0.0
    length = prm[P_L]
    if prm[P_CDX] != 0.0:
        half_rho_cd = 0.5 * prm[P_RHO] * prm[P_CDX]
        for k in range(4):
            e = geo[row + k]
            coefficient = half_rho_cd * prm[P_SX1 + k]
            fx, fy = _cross_flow_y(u, v, r, e[0], e[1], e[2], e[3], e[6], e[7], coefficient)
            fx_sum += fx
            fy_sum += fy
            n_sum += e[0] * fy - e[1] * fx
    if prm[P_MTE] != 0.0:
        e = geo[row + FLOW_EDGE]
        fx, fy = _edge_flux(u, v, r, e[0], e[1], e[2], e[3], e[4], e[5], e[6], e[7], prm[P_MTE])
        x0 = prm[P_XJ1] - 3.0 * length
        gx, gy = _edge_flux(u, v, r, x0, 0.0, 0.0, -1.0, -1.0, 0.0, 0.0, 0.0, prm[P_MTE])
        fx_sum += fx - gx
        fy_sum += fy - gy
        n_sum += (e[0] * fy - e[1] * fx) - x0 * gy
    return fx_sum, fy_sum, n_sum


@_inline
def _surface_velocity(nu: Vector6, rx: float, ry: float, rz: float) -> tuple[float, float]:
    """(u, w), m/s: the body x and z components of the velocity nu1 + nu2 x r of the point r = (rx, ry, rz)."""
    ul = nu[0] + nu[4] * rz - nu[5] * ry
    wl = nu[2] + nu[3] * ry - nu[4] * rx
    return ul, wl


@_inline
def flow_angle(ul: float, wl: float) -> float:
    """atan2(w, u), rad: the angle of the flow a surface meets, from its local velocity (u, w) in m/s.

    For flow from ahead (u > 0) as atan(w / u), the same angle within an ulp at a fraction of the cost
    of glibc's atan2, which the step calls twelve times (docs/benchmarks.md). With no cross flow at the
    surface and the flow from ahead (w, p and q frozen at zero: the surge-sway-yaw cases) the angle is
    exactly 0 and the call is spared: the reproduction's batch 1.03x (docs/benchmarks.md).
    """
    return (0.0 if wl == 0.0 else math.atan(wl / ul)) if ul > 0.0 else math.atan2(wl, ul)


@_inline
def _flow_angle_at(nu: Vector6, rx: float, ry: float, rz: float) -> float:
    """:func:`flow_angle` (rad) of the point r = (rx, ry, rz), m."""
    ul, wl = _surface_velocity(nu, rx, ry, rz)
    return flow_angle(ul, wl)


@_inline
def _lifting_surface(nu: Vector6, rx: float, ry: float, rz: float, area_q: float,
                     incidence: float, local_flow: bool, flow: float, cl1: float, cl0: float, cd2: float, cd1: float,
                     cd0: float, alpha_max: float) -> tuple[float, float]:
    """The force (X, Z), N, of one horizontal lifting surface; :func:`_with_surface` adds it and its moment.

    The surface at r = (rx, ry, rz) sees the local velocity nu1 + nu2 x r. With
    ``local_flow`` its effective angle is the incidence minus the local flow angle
    ``flow`` (rad, :func:`flow_angle` of that velocity), so a surface moving down meets
    the flow from below and loses downward lift; lift is normal to the local flow in the
    body x-z plane (+z for positive C_L at zero flow angle), drag along it. Without it
    (the paper's fins) the angle is the incidence itself, lift acts along body +z with
    V^2 and drag along body -x with V u. ``area_q`` is 0.5 rho S (kg/m); the drag
    coefficient is cd2 a^2 + cd1 a + cd0 (cd0 = 0 where the hull's damping already holds
    the surface's drag at zero angle).
    """
    ul, wl = _surface_velocity(nu, rx, ry, rz)
    speed2 = ul * ul + wl * wl
    if speed2 < _TINY_SPEED2:
        return 0.0, 0.0
    speed = math.sqrt(speed2)
    if local_flow:
        alpha = incidence - flow
        lift_x, lift_z, drag_x, drag_z = -wl, ul, ul, wl
    else:
        alpha = incidence
        lift_x, lift_z, drag_x, drag_z = 0.0, speed, ul, 0.0
    alpha = min(max(alpha, -alpha_max), alpha_max)
    c_lift = cl1 * alpha + cl0
    c_drag = (cd2 * alpha + cd1) * alpha + cd0
    scale = area_q * speed
    return scale * (c_lift * lift_x - c_drag * drag_x), scale * (c_lift * lift_z - c_drag * drag_z)


@_inline
def _with_surface(tau: Vector6, force: tuple[float, float], rx: float, ry: float, rz: float) -> Vector6:
    """``tau`` plus a surface's force (X, Z) at r = (rx, ry, rz) and its moment r x F.

    A surface in too slow a flow gives (0, 0), whose terms leave a sum from +0.0 as it is.
    """
    fx, fz = force
    return (tau[0] + fx, tau[1], tau[2] + fz, tau[3] + ry * fz, tau[4] + (rz * fx - rx * fz), tau[5] + -ry * fx)


@_jit
def tau_lift(prm: FloatArray, nu: FloatArray, fins: FloatArray) -> FloatArray:
    """tau (6,) of the two pectoral fins and the aft stabilizer, N and N m.

    Pectoral fins: the paper's CFD fit C_L, C_D, at (x_p, -+y_p, z_p) for
    port/starboard, of the effective angle (fin angle minus local flow angle) or,
    with P_FIN_FLOW = 0 as the paper has it, of the fin angle itself. The drag adds
    C_D(a) - C_D(0) to the hull's (the emulator reads the damping derivatives as
    whole-robot figures with the fins at rest) plus P_CD0 (the paper's C_D(0):
    its Table 2 neglects the fins). Stabilizer (P_SH = 0: none): slender-wing lift
    (Jones: S C_L,alpha = pi b^2 / 2, held in P_SH as m^2/rad), no incidence and no
    drag of its own, at (x_h, 0, 0).
    """
    out = np.empty(6)
    _store(tau_lift_values(prm, _vector6(nu, 0), fins), out, 0)
    return out


@_inline
def tau_lift_values(prm: FloatArray, nu: Vector6, fins: FloatArray) -> Vector6:
    """:func:`tau_lift` as values, of nu as values."""
    return tau_lift_at(prm, nu, fins, surface_flow_angles(prm, nu))


FlowAngles = tuple[float, float, float]


@_inline
def surface_flow_angles(prm: Values, nu: Vector6) -> FlowAngles:
    """The flow angles (rad) of the port fin, the starboard fin and the stabilizer at body velocity ``nu``.

    0.0 for a surface whose force does not take its flow angle: fins without P_FIN_FLOW, no stabilizer.
    The library's atan and atan2 are the step's costliest calls; apart from the rest of the force so
    that a batch of vehicles can take them in a loop of their own (shark_sim.model.lanes).
    """
    x_p, y_p, z_p = prm[P_XP], prm[P_YP], prm[P_ZP]
    port = starboard = stabilizer = 0.0
    if prm[P_FIN_FLOW] != 0.0:
        port = _flow_angle_at(nu, x_p, -y_p, z_p)
        starboard = _flow_angle_at(nu, x_p, y_p, z_p)
    if prm[P_SH] != 0.0:
        stabilizer = _flow_angle_at(nu, prm[P_XH], 0.0, 0.0)
    return port, starboard, stabilizer


@_inline
def tau_lift_at(prm: Values, nu: Vector6, fins: Values, angles: FlowAngles) -> Vector6:
    """:func:`tau_lift_values` given the surfaces' :func:`surface_flow_angles`.

    The two fins are written out rather than looped over: a loop inside the batch's loop over
    vehicles keeps that loop from compiling to vector instructions.
    """
    q_fin = 0.5 * prm[P_RHO] * prm[P_SP]
    x_p, z_p = prm[P_XP], prm[P_ZP]
    fin_flow = prm[P_FIN_FLOW] != 0.0
    y_p = -prm[P_YP]
    force = _lifting_surface(nu, x_p, y_p, z_p, q_fin, fins[0], fin_flow, angles[0], prm[P_CL1], prm[P_CL0],
                             prm[P_CD2], prm[P_CD1], prm[P_CD0], prm[P_AMAX])
    tau = _with_surface((0.0, 0.0, 0.0, 0.0, 0.0, 0.0), force, x_p, y_p, z_p)
    y_p = prm[P_YP]
    force = _lifting_surface(nu, x_p, y_p, z_p, q_fin, fins[1], fin_flow, angles[1], prm[P_CL1], prm[P_CL0],
                             prm[P_CD2], prm[P_CD1], prm[P_CD0], prm[P_AMAX])
    tau = _with_surface(tau, force, x_p, y_p, z_p)
    if prm[P_SH] != 0.0:
        q_stab = 0.5 * prm[P_RHO] * prm[P_SH]
        force = _lifting_surface(nu, prm[P_XH], 0.0, 0.0, q_stab, 0.0, True, angles[2], 1.0, 0.0, 0.0, 0.0,
                                 0.0, prm[P_AMAXH])
        tau = _with_surface(tau, force, prm[P_XH], 0.0, 0.0)
    return tau


@_jit
def x_dot(x: FloatArray, prm: FloatArray, tau_c: FloatArray, geo: FloatArray, fins: FloatArray,
          x_w: float, m_inv: FloatArray) -> FloatArray:
    """[eta_dot, nu_dot] (12,) for one vehicle, given the step's reactive tail force, tail flow geometry and M^-1.

    nu_dot = M^-1 (tau_c + tau_lift + tau_tail_flow - C(nu) nu - D(nu) nu - g(eta)),
    with M^-1 from masked_inverse so frozen DOFs get no acceleration (its product taken on MASS_PATTERN).
    """
    out = np.empty(N_STATE)
    x_dot_into(x, prm, tau_c, geo, 0, fins, x_w, m_inv, out)
    return out


@_inline
def x_dot_into(x: FloatArray, prm: FloatArray, tau_c: FloatArray, geo: FloatArray, geo_row: int, fins: FloatArray,
               x_w: float, m_inv: FloatArray, out: FloatArray) -> None:
    """:func:`x_dot` written into ``out`` (12,).

    The tail's flow geometry is ``geo[geo_row:geo_row + N_FLOW_ELEMENTS]``, read only when the
    formulation has tail flow terms (flow_terms_on); a row offset rather than a slice, which
    would cost the step a new array.
    """
    phi, theta, psi = x[3], x[4], x[5]
    _x_dot_at_attitude_into(x, prm, tau_c, geo, geo_row, fins, x_w, m_inv, math.cos(phi), math.sin(phi),
                            math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi), out)


@_inline
def _x_dot_at_attitude_into(x: FloatArray, prm: FloatArray, tau_c: FloatArray, geo: FloatArray, geo_row: int,
                            fins: FloatArray, x_w: float, m_inv: FloatArray, cphi: float, sphi: float, cth: float,
                            sth: float, cpsi: float, spsi: float, out: FloatArray) -> None:
    """:func:`x_dot_into` given the cosines and sines of the state's roll, pitch and yaw, taken once for R, T and g."""
    flow = (0.0, 0.0, 0.0)
    if flow_terms_on(prm):
        flow = tail_flow_values(prm, geo, geo_row, x, 6)
    rate = x_dot_values(x, prm, tau_c, flow, fins, surface_flow_angles(prm, _vector6(x, 6)), x_w, m_inv_pattern(m_inv),
                        cphi, sphi, cth, sth, cpsi, spsi)
    for i in range(N_STATE):
        out[i] = rate[i]


StateVector = tuple[float, float, float, float, float, float, float, float, float, float, float, float]


@_inline
def x_dot_values(x: Values, prm: Values, tau_c: Values, flow: tuple[float, float, float],
                 fins: Values, angles: FlowAngles, x_w: float, m_inv: MassPattern, cphi: float, sphi: float,
                 cth: float, sth: float, cpsi: float, spsi: float) -> StateVector:
    """[eta_dot, nu_dot] as values, from what the state derivative takes besides the state ``x`` (12,).

    ``flow``: the tail's flow terms (X, Y, N; :func:`tail_flow_values`), added where the formulation
    has them (flow_terms_on); ``angles``: the surfaces' :func:`surface_flow_angles`; ``m_inv``:
    M^-1's :func:`m_inv_pattern`; then the cosines and sines of roll, pitch and yaw, taken once for
    R, T and g. The force sums its terms in x_dot's order, ((tau_c + tau_lift) - C nu) - D nu - g.
    Indexable arguments, arrays or tuples alike: the batch's loop over vehicles passes each
    vehicle's as tuples (shark_sim.model.lanes); no loops inside, for the same reason.
    """
    nu = (x[6], x[7], x[8], x[9], x[10], x[11])
    lift = tau_lift_at(prm, nu, fins, angles)
    force = (tau_c[0] + lift[0], tau_c[1] + lift[1], tau_c[2] + lift[2], tau_c[3] + lift[3], tau_c[4] + lift[4],
             tau_c[5] + lift[5])
    if flow_terms_on(prm):
        force = (force[0] + flow[0], force[1] + flow[1], force[2], force[3], force[4], force[5] + flow[2])
    force = _minus(force, C_nu_values(prm, nu, x_w))
    force = _minus(force, D_nu_values(prm, nu))
    force = _minus(force, _restoring(prm, x[2], cphi, sphi, cth, sth, x_w))
    rot = _rotation(cphi, sphi, cth, sth, cpsi, spsi)
    trans = _euler_rates(cphi, sphi, cth, sth / cth)  # tan(theta) from the sine and cosine at hand
    u, v, w, p, q, r = nu
    nu_dot = m_inv_product_values(m_inv, force)
    return (rot[0] * u + rot[1] * v + rot[2] * w, rot[3] * u + rot[4] * v + rot[5] * w,
            rot[6] * u + rot[7] * v + rot[8] * w, trans[0] * p + trans[1] * q + trans[2] * r,
            trans[3] * p + trans[4] * q + trans[5] * r, trans[6] * p + trans[7] * q + trans[8] * r,
            nu_dot[0], nu_dot[1], nu_dot[2], nu_dot[3], nu_dot[4], nu_dot[5])


# Up to this step (rad) an angle's cosine and sine come from those of the angle it stepped from (cos_sin_on):
# the series' first omitted terms, d^7 / 7! and d^6 / 6!, stay under 6e-18 there, 3 % of the spacing of doubles
# near 1 (2^-52). A stage moves the attitude by c k, half a step or a step of its rates: 4e-3 rad at 4 rad/s.
# Against 120-bit references over 1e5 random angles and steps, the error was at most half that spacing;
# math.sin of the stage's rounded angle was off by up to 31 of them for angles near 100 rad.
SMALL_ANGLE_STEP = 4e-3


@_inline
def cos_sin_on(c0: float, s0: float, d: float, angle: float) -> tuple[float, float]:
    """cos and sin of ``angle`` (rad), which is ``d`` (rad) on from an angle of cosine ``c0`` and sine ``s0``.

    :func:`cos_sin_series_on` for |d| <= SMALL_ANGLE_STEP; math.cos and math.sin of ``angle`` beyond it.
    """
    if not abs(d) <= SMALL_ANGLE_STEP:
        return math.cos(angle), math.sin(angle)
    return cos_sin_series_on(c0, s0, d)


@_inline
def cos_sin_series_on(c0: float, s0: float, d: float) -> tuple[float, float]:
    """cos(a + d) and sin(a + d) for a small step ``d`` (rad, |d| <= SMALL_ANGLE_STEP) from cos a ``c0``, sin a ``s0``.

    cos(a + d) = cos a - (cos a (1 - cos d) + sin a sin d), sin(a + d) = sin a + (cos a sin d - sin a (1 - cos d)),
    with sin d and 1 - cos d from their Taylor series to d^5 and d^4. Written as a correction to cos a and
    sin a, so that it keeps their accuracy.
    """
    d2 = d * d
    sin_d = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0)))
    vers_d = d2 * (0.5 - d2 * (1.0 / 24.0))
    return c0 - (c0 * vers_d + s0 * sin_d), s0 + (c0 * sin_d - s0 * vers_d)


@_jit
def nu_dot(x: FloatArray, prm: FloatArray, kin: FloatArray, fins: FloatArray, x_w: float,
           mask: FloatArray) -> FloatArray:
    """nu_dot (6,) at state ``x``: body accelerations, m/s^2 and rad/s^2 (what an IMU feels)."""
    m_inv = masked_inverse(mass_matrix(prm, x_w), mask)
    geo = np.zeros((N_FLOW_ELEMENTS, N_FLOW_GEOMETRY))
    tail_flow_geometry_into(prm, kin, geo)
    return x_dot(x, prm, tau_tail(prm, kin), geo, fins, x_w, m_inv)[6:]


@_jit
def specific_force(x: FloatArray, nu_dot_: FloatArray, rx: float, ry: float, rz: float, g: float) -> FloatArray:
    """What an accelerometer at body point r (m) reads, FRD (m/s^2): its acceleration minus gravity.

    a = nu1_dot + nu2 x nu1 + nu2_dot x r + nu2 x (nu2 x r), gravity R^T (0, 0, g).
    """
    u, v, w, p, q, r = x[6], x[7], x[8], x[9], x[10], x[11]
    pd, qd, rd = nu_dot_[3], nu_dot_[4], nu_dot_[5]
    # nu2 x r, then nu2 x (nu2 x r)
    cx, cy, cz = q * rz - r * ry, r * rx - p * rz, p * ry - q * rx
    rot = R_zyx(x[3], x[4], x[5])
    out = np.empty(3)
    out[0] = nu_dot_[0] + (q * w - r * v) + (qd * rz - rd * ry) + (q * cz - r * cy) - rot[2, 0] * g
    out[1] = nu_dot_[1] + (r * u - p * w) + (rd * rx - pd * rz) + (r * cx - p * cz) - rot[2, 1] * g
    out[2] = nu_dot_[2] + (p * v - q * u) + (pd * ry - qd * rx) + (p * cy - q * cx) - rot[2, 2] * g
    return out


@_jit
def rk4_step(x: FloatArray, prm: FloatArray, kin: FloatArray, fins: FloatArray,
             x_w: float, mask: FloatArray, dt: float) -> FloatArray:
    """Advance one vehicle by ``dt`` (s) with classical RK4; returns the new state.

    Tail kinematics, fins and weight are held over the step, so the tail force and
    M^-1 are computed once per step rather than per stage.
    """
    m_inv = masked_inverse(mass_matrix(prm, x_w), mask)
    out = np.empty(N_STATE)
    rk4_step_into(x, prm, kin, fins, x_w, m_inv, dt, np.empty((RK4_ROWS, N_STATE)), out)
    return out


@_jit
def rk4_step_timed(x: FloatArray, prm: FloatArray, kins: FloatArray, fins: FloatArray,
                   x_w: float, mask: FloatArray, dt: float) -> FloatArray:
    """:func:`rk4_step` with the tail's kinematics at each stage's own time; returns the new state.

    ``kins`` (3, 9) holds the joint kinematics at t, t + dt/2 and t + dt: the first
    stage takes the first, the two middle stages the second, the last the third, so
    a tail that moves as a known function of time (the gait law's kinematic tail)
    drives RK4 to its full fourth order in dt, where kinematics held over the step
    (:func:`rk4_step`) give first order. Fins and weight are held over the step.
    """
    m_inv = masked_inverse(mass_matrix(prm, x_w), mask)
    work = np.empty((RK4_ROWS, N_STATE))
    tail_inputs_into(prm, kins[0], work)
    out = np.empty(N_STATE)
    rk4_step_timed_into(x, prm, kins[1], kins[2], fins, x_w, m_inv, dt, work, out)
    return out


# rk4_step_into's scratch rows: k1..k4 and the stage state; then the tail force at the step's three times
# (t, t + dt/2, t + dt; a step with its inputs held uses the first), then one block of rows per time holding
# the elements of the tail's flow geometry.
TAU_ROW = 5
GEO_ROW = TAU_ROW + 3
RK4_ROWS = GEO_ROW + 3 * N_FLOW_ELEMENTS


@_inline
def stage_inputs_into(prm: FloatArray, kin: FloatArray, work: FloatArray, slot: int) -> None:
    """The tail's reactive force and flow geometry for the joint kinematics ``kin`` into ``work``'s ``slot``.

    Slots 0, 1, 2 are the inputs at t, t + dt/2 and t + dt of a step (RK4_ROWS rows of scratch).
    """
    cos_links, sin_links = _link_cos_sin(kin)
    _tau_tail_of_links(prm, kin, cos_links, sin_links, work[TAU_ROW + slot])
    # The flow geometry depends on the joint kinematics only, like the reactive force.
    if flow_terms_on(prm):
        _flow_geometry_of_links(prm, kin, cos_links, sin_links, work, GEO_ROW + slot * N_FLOW_ELEMENTS)


@_kernel
def tail_inputs_into(prm: FloatArray, kin: FloatArray, work: FloatArray) -> None:
    """The tail's reactive force and flow geometry for the joint kinematics ``kin`` into ``work``'s slot 0.

    What a state derivative on held inputs reads (work[TAU_ROW], geometry from GEO_ROW), and
    the first timed step's start; later timed steps find theirs there, left by the step before
    (:func:`rk4_step_timed_into`). A kernel of its own: stage_inputs_into inlined into the
    batch's parallel loops fails numba's array analysis.
    """
    stage_inputs_into(prm, kin, work, 0)


@_kernel
def rk4_step_into(x: FloatArray, prm: FloatArray, kin: FloatArray, fins: FloatArray, x_w: float,
                  m_inv: FloatArray, dt: float, work: FloatArray, out: FloatArray) -> None:
    """:func:`rk4_step` written into ``out`` (12,), which may be ``x`` itself.

    ``m_inv`` is masked_inverse(mass_matrix(prm, x_w), mask): it depends on the
    weight and the DOF set only, so a caller holding them fixed computes it once.
    ``work`` (RK4_ROWS, 12) is scratch. Each stage is x + (c dt) k elementwise, the same
    rounding as rk4_step's array expressions.
    """
    stage_inputs_into(prm, kin, work, 0)
    _rk4_stages_into(x, prm, HELD_SLOTS, fins, x_w, m_inv, dt, work, out)


@_kernel
def rk4_step_timed_into(x: FloatArray, prm: FloatArray, kin_half: FloatArray, kin_end: FloatArray,
                        fins: FloatArray, x_w: float, m_inv: FloatArray, dt: float, work: FloatArray,
                        out: FloatArray) -> None:
    """:func:`rk4_step_timed` written into ``out`` (12,), which may be ``x`` itself.

    ``work``'s slot 0 holds the inputs at t (:func:`tail_inputs_into` before the first step);
    ``kin_half`` and ``kin_end`` (9,) are the kinematics at t + dt/2 and t + dt.
    The end's inputs are left in slot 0, the next step's start.
    """
    stage_inputs_into(prm, kin_half, work, 1)
    stage_inputs_into(prm, kin_end, work, 2)
    _rk4_stages_into(x, prm, TIMED_SLOTS, fins, x_w, m_inv, dt, work, out)
    for i in range(6):
        work[TAU_ROW, i] = work[TAU_ROW + 2, i]
    if flow_terms_on(prm):
        end = GEO_ROW + 2 * N_FLOW_ELEMENTS
        for row in range(N_FLOW_ELEMENTS):
            for col in range(N_FLOW_GEOMETRY):
                work[GEO_ROW + row, col] = work[end + row, col]


# The slot of work's tail inputs each RK4 stage takes: held over the step, or at the stage's own time (t,
# t + dt/2, t + dt/2, t + dt). Arrays of one type, so that _rk4_stages_into compiles once for both: numba
# compiles a function once per value of a literal argument (a flag, a tuple of ints), and inlined into each
# stepper the stages doubled the batch's cold compile (19 s to 38 s).
HELD_SLOTS = np.array([0, 0, 0, 0], dtype=np.int64)
TIMED_SLOTS = np.array([0, 1, 1, 2], dtype=np.int64)


@_kernel
def _rk4_stages_into(x: FloatArray, prm: FloatArray, slots: NDArray[np.int64], fins: FloatArray,
                     x_w: float, m_inv: FloatArray, dt: float, work: FloatArray, out: FloatArray) -> None:
    """RK4's four stages from ``x`` and its update into ``out``, stage s on the tail inputs in ``work``'s slot
    ``slots[s]`` (HELD_SLOTS or TIMED_SLOTS)."""
    k1, k2, k3, k4, y = work[0], work[1], work[2], work[3], work[4]
    half = 0.5 * dt
    for i in range(N_STATE):
        y[i] = x[i]
    # A stage's attitude is the step's own moved on by c k (a thousandth of a radian at a few rad/s): its
    # cosines and sines follow from the step's by the angle-sum formula (cos_sin_on), a few multiplications
    # each, where 9 of the step's 16 sincos calls went (the batch 1.09x, docs/benchmarks.md).
    cphi0, sphi0 = math.cos(x[3]), math.sin(x[3])
    cth0, sth0 = math.cos(x[4]), math.sin(x[4])
    cpsi0, spsi0 = math.cos(x[5]), math.sin(x[5])
    cphi, sphi, cth, sth, cpsi, spsi = cphi0, sphi0, cth0, sth0, cpsi0, spsi0
    # The four stages share one call site: numba types an inlined body once per site, and four sites
    # of x_dot_into more than doubled the cold compile of the simulator's kernels (15 s to 34 s).
    for stage in range(4):
        k = work[stage]
        slot = slots[stage]
        _x_dot_at_attitude_into(y, prm, work[TAU_ROW + slot], work, GEO_ROW + slot * N_FLOW_ELEMENTS, fins, x_w,
                                m_inv, cphi, sphi, cth, sth, cpsi, spsi, k)
        if stage < 3:
            c = dt if stage == 2 else half
            for i in range(N_STATE):
                y[i] = x[i] + c * k[i]
            cphi, sphi = cos_sin_on(cphi0, sphi0, c * k[3], y[3])
            cth, sth = cos_sin_on(cth0, sth0, c * k[4], y[4])
            cpsi, spsi = cos_sin_on(cpsi0, spsi0, c * k[5], y[5])
    sixth = dt / 6.0
    for i in range(N_STATE):
        out[i] = x[i] + sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
