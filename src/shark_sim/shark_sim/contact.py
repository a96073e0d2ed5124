"""Contact of the hull with the seabed: the shark cannot pass through the reef.

The hull is the URDF's cylinder (radius hull_width / 2, from joint 1 to the nose)
sampled at three stations, around its lower half and its sides, plus the nose
and the pectoral fin tips. After each stretch of integration, :func:`resolve`
lifts the vehicle out along the seabed's normal wherever a point went below the
height map and removes the velocity into the seabed (an inelastic, frictionless
contact; the attitude and the angular rates are left as they are). The free
surface needs nothing here: the dynamics' submerged fraction floats the hull awash.

:class:`ContactLog` turns contacts into collisions: a contact after at least
``separation`` s clear of the seabed is a new collision, reported once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shark_description.parameters import SharkParameters
from shark_description.urdf import hull_length
from shark_sim.jit import cached_njit
from shark_sim.model.dynamics import R_zyx
from shark_sim.terrain import HeightMap, bilinear_at

FloatArray = NDArray[np.float64]
_PASSES = 4  # lifts per resolve: each puts the deepest point on the seabed's tangent plane


def hull_points(params: SharkParameters) -> FloatArray:
    """Points (k, 3), body FRD, m, that stand for the hull's outside against the seabed."""
    radius = params.rigid_body.hull_width / 2.0
    aft = params.tail.joint1_x
    nose = aft + hull_length(params)
    points = [np.array([nose, 0.0, 0.0])]
    for x in (aft, (aft + nose) / 2.0, nose - radius):
        for around in np.radians([-90.0, -45.0, 0.0, 45.0, 90.0]):
            points.append(np.array([x, radius * math.sin(around), radius * math.cos(around)]))
    fin = params.pectoral_fins
    for side in (-1.0, 1.0):
        points.append(np.array([fin.x, side * (radius + fin.span), fin.z]))
    return np.array(points)


@dataclass(frozen=True)
class Contact:
    """A resolved contact: how deep the deepest point was (m) and where, NED (m)."""

    penetration: float
    point: FloatArray


def reach(points: FloatArray) -> float:
    """How far (m) the farthest hull point lies from the CG."""
    return float(np.max(np.linalg.norm(points, axis=1)))


def resolve(x: FloatArray, points: FloatArray, seabed: HeightMap,
            points_reach: float | None = None) -> tuple[FloatArray, Contact | None]:
    """The state (12,) with the hull out of the seabed and not moving into it; the contact, None if clear.

    ``points_reach`` is :func:`reach` of the points, when the caller keeps it.
    """
    if x[2] + (reach(points) if points_reach is None else points_reach) < seabed.shallowest:
        return x, None  # clear of the shallowest point of the map: the usual case, decided at once
    if _clearance(x, points, seabed.depth, seabed.north0, seabed.east0, seabed.resolution) > _CLEAR_MARGIN:
        return x, None  # deeper than the reef's top but clear of the seabed under it, decided in one compiled call
    out = np.array(x, dtype=np.float64)
    rot = R_zyx(out[3], out[4], out[5])
    first: Contact | None = None
    for _ in range(_PASSES):
        world = out[:3] + points @ rot.T
        k, below = _deepest(seabed.depth, seabed.north0, seabed.east0, seabed.resolution, world)
        if below <= 0.0:
            break
        normal = seabed.normal_ned(world[k, 0], world[k, 1])
        if first is None:
            first = Contact(below, world[k].copy())
        # Along the normal, the point is ``below`` |n_z| from the tangent plane; a hair more leaves it clear.
        out[:3] += normal * (below * abs(float(normal[2])) + 1e-6)
        # The point's velocity into the seabed goes; the CG's velocity takes the change.
        r = points[k]
        velocity = rot @ (out[6:9] + np.cross(out[9:12], r))
        into = float(velocity @ normal)
        if into < 0.0:
            out[6:9] -= rot.T @ (into * normal)
    return out, first


# m: a point this far above the seabed is clear of it however the full check below rounds its position (about
# 1e-15 m), so the compiled pre-check decides only where the check itself would find no contact.
_CLEAR_MARGIN = 1e-9


@cached_njit(nogil=True)
def _clearance(x: FloatArray, points: FloatArray, grid: FloatArray, north0: float, east0: float,
               resolution: float) -> float:
    """How far (m) the hull's deepest point lies above the seabed at state ``x`` (12,); negative: below it."""
    rot = R_zyx(x[3], x[4], x[5])
    deepest = -math.inf
    for k in range(points.shape[0]):
        px, py, pz = points[k, 0], points[k, 1], points[k, 2]
        north = x[0] + rot[0, 0] * px + rot[0, 1] * py + rot[0, 2] * pz
        east = x[1] + rot[1, 0] * px + rot[1, 1] * py + rot[1, 2] * pz
        depth = x[2] + rot[2, 0] * px + rot[2, 1] * py + rot[2, 2] * pz
        deepest = max(deepest, depth - bilinear_at(grid, north0, east0, resolution, north, east))
    return float(-deepest)


@cached_njit(nogil=True)
def _deepest(grid: FloatArray, north0: float, east0: float, resolution: float, world: FloatArray) -> tuple[int, float]:
    """The point (k, 3 NED) deepest below the seabed, and how far below it is (m; <= 0: none is)."""
    best, deepest = 0, -math.inf
    for k in range(world.shape[0]):
        below = world[k, 2] - bilinear_at(grid, north0, east0, resolution, world[k, 0], world[k, 1])
        if below > deepest:
            best, deepest = k, below
    return best, deepest


class ContactLog:
    """Counts collisions: contacts after at least ``separation`` s (sim time) clear of the seabed."""

    def __init__(self, separation: float = 1.0) -> None:
        self.separation = separation
        self.collisions = 0
        self._last_contact: float | None = None

    def note(self, t: float, touching: bool) -> bool:
        """Record whether the hull touched at sim time ``t`` (s); True when that starts a new collision."""
        if not touching:
            return False
        new = self._last_contact is None or t - self._last_contact >= self.separation
        self._last_contact = t
        if new:
            self.collisions += 1
        return new
