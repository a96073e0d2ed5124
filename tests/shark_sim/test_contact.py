"""The hull against the seabed: it never ends up inside, it stops moving into it, and collisions are counted."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shark_control import gait
from shark_description.parameters import SharkParameters
from shark_sim.contact import ContactLog, _clearance, hull_points, resolve
from shark_sim.model.dynamics import R_zyx
from shark_sim.model.vehicle import Vehicle
from shark_sim.terrain import HeightMap, flat_seabed


def test_hull_points_span_the_hull(params: SharkParameters) -> None:
    points = hull_points(params)
    radius = params.rigid_body.hull_width / 2.0
    assert points[:, 2].max() == pytest.approx(radius)  # the keel
    assert points[:, 0].min() == pytest.approx(params.tail.joint1_x)
    assert np.abs(points[:, 1]).max() == pytest.approx(radius + params.pectoral_fins.span)


def test_resting_on_a_flat_bottom_lifts_the_keel_out_and_stops_the_sink(params: SharkParameters) -> None:
    points = hull_points(params)
    x = np.zeros(12)
    x[2] = 10.0 - 0.1  # keel 0.06 m into a seabed at 10 m
    x[8] = 0.3  # sinking
    x[6] = 0.5  # and swimming ahead
    out, contact = resolve(x, points, flat_seabed(10.0))
    assert contact is not None
    assert contact.penetration == pytest.approx(0.16 - 0.1, abs=1e-9)
    assert out[2] + points[:, 2].max() <= 10.0
    assert out[2] + points[:, 2].max() == pytest.approx(10.0, abs=1e-5)
    assert out[8] == pytest.approx(0.0, abs=1e-12)
    assert out[6] == pytest.approx(0.5), 'frictionless: the shark slides on'
    clear, none = resolve(out, points, flat_seabed(10.0))
    assert none is None
    np.testing.assert_array_equal(clear, out)


def test_swimming_into_a_coral_head_never_passes_through(params: SharkParameters) -> None:
    # A 3 m coral head, 4 m across, 3 m ahead on a 6 m bottom; the shark cruises at 1.2 Hz at 4.5 m depth,
    # its keel 1.5 m below the head's top: it must end up stopped against it or over it, never inside.
    axis = np.arange(-60, 61) * 0.25
    north, east = np.meshgrid(axis, axis, indexing='ij')
    r2 = ((north - 5.0)**2 + east**2) / 2.0**2
    hmap = HeightMap.centred(6.0 - 3.0 * np.clip(1.0 - r2, 0.0, None)**0.6, 0.25)
    points = hull_points(params)
    state = np.zeros(12)
    state[2] = 4.5
    vehicle = Vehicle(params, state=state)
    law = gait.law_vector(params.gait, params.joint_servo)
    g = np.zeros(gait.N_GAIT_STATE)
    command = np.array([1.2, 0.0, 1.0])
    log = ContactLog()
    deepest = 0.0
    x = vehicle.state
    for k in range(20000):
        g, kin = gait.gait_update(g, command, law, 1e-3)
        vehicle.step(kin, np.zeros(2), 0.0, 1e-3)
        if k % 10 == 9:
            x, contact = resolve(vehicle.state, points, hmap)
            vehicle = Vehicle(params, state=x)
            log.note(k * 1e-3, contact is not None)
            world = x[:3] + points @ R_zyx(x[3], x[4], x[5]).T
            deepest = max(deepest, float(np.max(world[:, 2] - hmap.depth_ned(world[:, 0], world[:, 1]))))
    assert deepest <= 1e-5, 'no hull point below the seabed after a resolve'
    assert log.collisions >= 1
    nose_north = x[0] + params.tail.joint1_x
    assert nose_north < 5.0 or x[2] + 0.16 <= 3.0 + 0.05, 'stopped in front of the head or lifted over it'


def test_a_collision_is_counted_once_while_the_contact_lasts() -> None:
    log = ContactLog(separation=1.0)
    news = [log.note(t, True) for t in np.arange(0.0, 3.0, 0.01)]
    assert sum(news) == 1
    assert not log.note(3.2, False)
    assert log.note(4.5, True), 'clear for over a second, then a new contact'
    assert log.collisions == 2
    assert math.isclose(log.separation, 1.0)


def test_the_compiled_clearance_is_the_hulls_height_over_the_seabed(params: SharkParameters,
                                                                    rng: np.random.Generator) -> None:
    # resolve's pre-check over a bumpy seabed: the deepest hull point's height above it, as the
    # height map's own depth gives it at each point, for attitudes all round.
    axis = np.arange(-40, 41) * 0.25
    north, east = np.meshgrid(axis, axis, indexing='ij')
    hmap = HeightMap.centred(6.0 + 0.8 * np.sin(north) * np.cos(0.7 * east), 0.25)
    points = hull_points(params)
    contacts = 0
    for _ in range(200):
        x = np.zeros(12)
        x[:3] = rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0), rng.uniform(4.0, 7.0)
        x[3:6] = rng.uniform(-math.pi, math.pi, 3)
        world = x[:3] + points @ R_zyx(x[3], x[4], x[5]).T
        height = -float(np.max(world[:, 2] - hmap.depth_ned(world[:, 0], world[:, 1])))
        assert _clearance(x, points, hmap.depth, hmap.north0, hmap.east0, hmap.resolution) == pytest.approx(
            height, abs=1e-12)
        _, contact = resolve(x, points, hmap)
        assert (contact is None) == (height > 0.0) or abs(height) < 1e-9
        contacts += contact is not None
    assert 20 < contacts < 180, 'states both clear of the seabed and into it'
