"""The seabed height map: the procedural reef's scales, the file formats, ray ranges and the echo sounder."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image, TiffImagePlugin, TiffTags

from shark_description.parameters import SharkParameters
from shark_sim import terrain
from shark_sim.model.dynamics import R_zyx
from shark_sim.sensors import SensorSuite, beam_rays
from shark_sim.terrain import HeightMap, TerrainError, TerrainKind, TerrainSpec, load_terrain


@pytest.fixture(scope='module')
def reef() -> HeightMap:
    return load_terrain(TerrainSpec())


def test_the_reef_is_its_seed(reef: HeightMap) -> None:
    again = load_terrain(TerrainSpec(seed=1))
    np.testing.assert_array_equal(again.depth, reef.depth)
    other = load_terrain(TerrainSpec(seed=2))
    assert np.abs(other.depth - reef.depth).max() > 1.0


def test_the_reef_has_the_stated_scales(reef: HeightMap) -> None:
    north, _ = reef.axes()
    assert north[-1] - north[0] == pytest.approx(terrain.REEF_EXTENT)
    # The bare bottom (the deepest tenth of each row, in the grooves) slopes at REEF_SLOPE, deeper northward.
    bottom = np.quantile(reef.depth, 0.9, axis=1)
    slope = np.polyfit(north, bottom, 1)[0]
    assert math.degrees(math.atan(slope)) == pytest.approx(math.degrees(terrain.REEF_SLOPE), abs=0.3)
    assert float(np.polyval(np.polyfit(north, bottom, 1), 0.0)) == pytest.approx(TerrainSpec().depth, abs=0.3)
    relief = np.polyval(np.polyfit(north, bottom, 1), north)[:, None] - reef.depth
    top = terrain.SPUR_HEIGHT[1] + terrain.HEAD_MAX_HEIGHT + 4 * terrain.ROUGHNESS_RMS
    assert relief.max() <= top
    assert relief.max() > terrain.HEAD_MAX_HEIGHT * 0.8, 'tall coral heads exist'
    # Spurs: across the slope the relief at mid-depth alternates with spur spacing, 6 to 12 m.
    row = relief[len(north) // 2]
    spectrum = np.abs(np.fft.rfft(row - row.mean()))
    wavelengths = 1.0 / np.fft.rfftfreq(len(row), reef.resolution)[1:]
    peak = wavelengths[np.argmax(spectrum[1:])]
    assert 4.0 <= peak <= 20.0
    assert reef.shallowest >= terrain.MIN_DEPTH


def test_bilinear_depth_is_exact_on_a_plane() -> None:
    north = np.arange(5)[:, None] * 0.5 - 1.0
    east = np.arange(7)[None, :] * 0.5 - 1.5
    plane = 10.0 + 0.2 * north - 0.1 * east
    hmap = HeightMap.centred(plane, 0.5)
    probe_n, probe_e = np.array([-0.9, 0.13, 0.77]), np.array([1.2, -0.4, 0.01])
    np.testing.assert_allclose(hmap.depth_ned(probe_n, probe_e), 10.0 + 0.2 * probe_n - 0.1 * probe_e, atol=1e-12)
    np.testing.assert_allclose(hmap.depth_enu(probe_e, probe_n), hmap.depth_ned(probe_n, probe_e))
    normal = hmap.normal_ned(0.1, 0.2)
    np.testing.assert_allclose(normal, np.array([0.2, -0.1, -1.0]) / math.sqrt(1.05), atol=1e-12)


def test_ray_ranges_meet_a_sloping_plane_where_geometry_says(rng: np.random.Generator) -> None:
    # Over a plane z = d0 + a n + b e the ray p + s u meets it at
    # s = (d0 + a p_n + b p_e - p_z) / (u_z - a u_n - b u_e).
    a, b, d0 = 0.15, -0.08, 12.0
    axis = np.arange(-200, 201) * 0.25
    hmap = HeightMap.centred(d0 + a * axis[:, None] + b * axis[None, :], 0.25)
    origin = np.array([3.0, -4.0, 2.0])
    dirs = rng.normal(size=(40, 3))
    dirs[:, 2] = np.abs(dirs[:, 2]) + 0.5
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    expected = (d0 + a * origin[0] + b * origin[1] - origin[2]) / (dirs[:, 2] - a * dirs[:, 0] - b * dirs[:, 1])
    ranges = hmap.ray_ranges(origin, dirs, 30.0)
    np.testing.assert_allclose(ranges[expected <= 30.0], expected[expected <= 30.0], atol=1e-5)
    assert np.all(np.isinf(ranges[expected > 30.0]))
    # Rays that do not descend from above the shallowest point meet nothing.
    assert np.all(np.isinf(hmap.ray_ranges(np.array([0.0, 0.0, 0.5]), np.array([[1.0, 0.0, 0.0]]), 30.0)))


def test_ray_ranges_over_the_reef_match_a_fine_march(reef: HeightMap, rng: np.random.Generator) -> None:
    for _ in range(20):
        origin = np.array([*rng.uniform(-60.0, 60.0, 2), rng.uniform(0.5, 3.0)])
        direction = np.array([*rng.normal(0.0, 0.4, 2), 1.0])
        direction /= np.linalg.norm(direction)
        got = float(reef.ray_ranges(origin, direction[None, :], 30.0)[0])
        s = np.arange(0.0, 30.0, 1e-3)
        points = origin + s[:, None] * direction
        inside = np.flatnonzero(reef.depth_ned(points[:, 0], points[:, 1]) <= points[:, 2])
        assert inside.size, 'the fine march meets the seabed'
        assert got == pytest.approx(s[inside[0]], abs=2e-3)


def geometric_range(hmap: HeightMap, transducer: np.ndarray, rot: np.ndarray, beam_width: float) -> float:
    """The nearest seabed point inside the cone, from a dense sampling of it (about 3000 rays)."""
    rays = [np.array([0.0, 0.0, 1.0])]
    for off in np.linspace(0.0, beam_width / 2.0, 25)[1:]:
        for azimuth in np.linspace(0.0, 2.0 * math.pi, 120, endpoint=False):
            rays.append(np.array([math.sin(off) * math.cos(azimuth), math.sin(off) * math.sin(azimuth),
                                  math.cos(off)]))
    return float(np.min(hmap.ray_ranges(transducer, np.array(rays) @ rot.T, 40.0)))


@pytest.mark.parametrize('attitude', [(0.0, 0.0, 0.3), (0.1, -0.15, 1.0), (0.0, 0.35, -2.0)])
def test_the_echo_sounder_reads_the_geometric_range_within_its_datasheet_accuracy(
        params: SharkParameters, reef: HeightMap, attitude: tuple[float, float, float]) -> None:
    # Blue Robotics Ping: resolution 0.5 % of range (the figure the noise model takes as its 1 sigma); the
    # median of many pings must sit within it of the geometric range, and every ping within 4 sigma.
    sonar = params.altimeter
    clean = dataclasses.replace(params, altimeter=dataclasses.replace(sonar, dropout_probability=0.0))
    suite = SensorSuite(clean, seed=3)
    for north, east, depth in ((0.0, 0.0, 2.0), (25.0, -12.0, 4.0), (-30.0, 40.0, 1.5)):
        x = np.zeros(12)
        x[:6] = [north, east, depth, *attitude]
        rot = R_zyx(*attitude)
        transducer = x[:3] + rot @ np.array([sonar.x, 0.0, sonar.z])
        truth = geometric_range(reef, transducer, rot, sonar.beam_width)
        pings = np.array([suite.altitude(x, reef) for _ in range(201)])
        assert np.all(np.isfinite(pings))
        assert np.median(pings) == pytest.approx(truth, abs=sonar.noise_fraction * truth + sonar.resolution)
        assert np.abs(pings - truth).max() <= 4 * sonar.noise_fraction * truth + sonar.resolution


def test_the_echo_sounder_over_a_flat_map_agrees_with_the_flat_seabed(params: SharkParameters) -> None:
    clean = dataclasses.replace(params, altimeter=dataclasses.replace(
        params.altimeter, dropout_probability=0.0, noise_fraction=0.0, resolution=0.0))
    flat = load_terrain(TerrainSpec(kind=TerrainKind.FLAT, seabed_depth=12.0))
    for attitude in ((0.0, 0.0, 0.0), (0.0, 0.2, 0.7), (0.3, -0.1, 2.0)):
        x = np.zeros(12)
        x[2:6] = [3.0, *attitude]
        analytic = SensorSuite(clean, seed=1).altitude(x, 12.0)
        assert SensorSuite(clean, seed=1).altitude(x, flat) == pytest.approx(analytic, rel=2e-3)


def test_the_echo_sounder_is_blind_out_of_range_and_out_of_the_water(params: SharkParameters) -> None:
    clean = dataclasses.replace(params, altimeter=dataclasses.replace(params.altimeter, dropout_probability=0.0))
    suite = SensorSuite(clean, seed=1)
    deep = load_terrain(TerrainSpec(kind=TerrainKind.FLAT, seabed_depth=60.0))
    x = np.zeros(12)
    x[2] = 2.0
    assert suite.altitude(x, deep) == math.inf
    x[2] = -0.5  # breached: the transducer is in the air
    assert suite.altitude(x, load_terrain(TerrainSpec(kind=TerrainKind.FLAT, seabed_depth=5.0))) == math.inf
    x[2] = 4.7
    assert suite.altitude(x, load_terrain(TerrainSpec(kind=TerrainKind.FLAT, seabed_depth=5.0))) == -math.inf


def test_beam_rays_sample_the_cone(params: SharkParameters) -> None:
    rays = beam_rays(params.altimeter.beam_width)
    np.testing.assert_allclose(np.linalg.norm(rays, axis=1), 1.0)
    off_axis = np.arccos(rays[:, 2])
    assert off_axis.max() == pytest.approx(params.altimeter.beam_width / 2.0)


def _elevation() -> np.ndarray:
    """A north-up elevation raster (first row north): a ramp deepening eastward, a mound in the north-west."""
    rows, cols = 9, 12
    elevation = -10.0 - 0.1 * np.arange(cols)[None, :] * np.ones((rows, 1))
    elevation[1, 2] += 2.0
    return elevation


def _check_north_up(hmap: HeightMap, resolution: float) -> None:
    north, east = hmap.axes()
    assert hmap.resolution == pytest.approx(resolution)
    assert north[0] == pytest.approx(-north[-1])
    assert east[0] == pytest.approx(-east[-1])
    # Row 1 of the raster is the second row from the north edge; column 2 the third from the west.
    assert float(hmap.depth_ned(north[-2], east[2])) == pytest.approx(10.0 + 0.2 - 2.0, abs=1e-5)
    assert float(hmap.depth_ned(north[0], east[-1])) == pytest.approx(10.0 + 1.1, abs=1e-5)


def test_npy_and_csv_grids_are_elevation_north_up(tmp_path: Path) -> None:
    np.save(tmp_path / 'bathy.npy', _elevation())
    np.savetxt(tmp_path / 'bathy.csv', _elevation(), delimiter=',')
    for name in ('bathy.npy', 'bathy.csv'):
        spec = TerrainSpec.from_parameter(str(tmp_path / name), resolution=0.5)
        assert spec.kind is TerrainKind.FILE
        _check_north_up(load_terrain(spec), 0.5)


def test_a_geotiff_carries_its_cell_size(tmp_path: Path) -> None:
    info = TiffImagePlugin.ImageFileDirectory_v2()
    info[terrain.MODEL_PIXEL_SCALE_TAG] = (2.0, 2.0, 0.0)
    info.tagtype[terrain.MODEL_PIXEL_SCALE_TAG] = TiffTags.DOUBLE
    Image.fromarray(_elevation().astype(np.float32), mode='F').save(tmp_path / 'bathy.tif', tiffinfo=info)
    _check_north_up(load_terrain(TerrainSpec.from_parameter(str(tmp_path / 'bathy.tif'), resolution=0.5)), 2.0)


@pytest.mark.parametrize('bits', [8, 16])
def test_an_image_heightmap_spans_its_height_range(tmp_path: Path, bits: int) -> None:
    full = 255 if bits == 8 else 65535
    level = np.zeros((6, 8))
    level[0, 0] = 1.0  # white in the north-west corner
    level[5, 7] = 0.5
    pixels = np.round(level * full).astype(np.uint8 if bits == 8 else np.uint16)
    Image.fromarray(pixels).save(tmp_path / 'map.png')
    hmap = load_terrain(TerrainSpec.from_parameter(str(tmp_path / 'map.png'), depth=9.0, height_range=4.0,
                                                   resolution=1.0))
    north, east = hmap.axes()
    assert float(hmap.depth_ned(north[-1], east[0])) == pytest.approx(5.0)
    assert float(hmap.depth_ned(north[0], east[-1])) == pytest.approx(9.0 - 4.0 * pixels[5, 7] / full)
    assert float(hmap.depth_ned(0.0, 0.0)) == pytest.approx(9.0)


def test_bad_terrains_are_refused_by_name(tmp_path: Path) -> None:
    with pytest.raises(TerrainError, match='neither reef, flat nor a grid file'):
        TerrainSpec.from_parameter('sandy')
    with pytest.raises(TerrainError, match='terrain depth'):
        TerrainSpec.from_parameter('reef', depth=0.1)
    np.save(tmp_path / 'nan.npy', np.array([[-5.0, np.nan], [-5.0, -5.0]]))
    with pytest.raises(TerrainError, match='non-finite'):
        load_terrain(TerrainSpec.from_parameter(str(tmp_path / 'nan.npy')))
    np.save(tmp_path / 'island.npy', np.array([[-5.0, 1.0], [-5.0, -5.0]]))
    with pytest.raises(TerrainError, match='above the surface'):
        load_terrain(TerrainSpec.from_parameter(str(tmp_path / 'island.npy')))
    with pytest.raises(TerrainError, match='cannot read'):
        load_terrain(TerrainSpec.from_parameter(str(tmp_path / 'missing.npy')))


def test_the_spec_survives_json() -> None:
    for spec in (TerrainSpec(), TerrainSpec(kind=TerrainKind.FLAT, seabed_depth=30.0),
                 TerrainSpec(kind=TerrainKind.FILE, file='/tmp/x.tif', resolution=2.0, seed=9)):
        assert TerrainSpec.from_json(spec.to_json()) == spec
    with pytest.raises(TerrainError, match='cannot read'):
        TerrainSpec.from_json('{"kind": "moon"}')


def _every_sample(hmap: HeightMap, origin: np.ndarray, dirs: np.ndarray, max_range: float) -> np.ndarray:
    """The march with every block's bound at -inf: nothing stepped over, every sample interpolated."""
    out = np.empty(len(dirs))
    terrain._march(hmap.depth, hmap.north0, hmap.east0, hmap.resolution, hmap.shallowest,
                   np.full_like(hmap.tile_shallowest, -np.inf), origin, dirs, max_range,
                   min(hmap.resolution / 5.0, 0.05), False, out)
    return out


def test_the_march_steps_over_water_above_the_blocks_and_finds_the_same_ranges(
        reef: HeightMap, rng: np.random.Generator) -> None:
    rays = beam_rays(math.radians(30.0))
    hits = 0
    for k in range(40):
        origin = np.array([*rng.uniform(-70.0, 70.0, 2), reef.shallowest + rng.uniform(-3.0, 4.0)])
        tilt = R_zyx(*rng.normal(0.0, 0.4 if k % 2 else 1.2, 3))  # some beams far off vertical, some upward
        dirs = np.ascontiguousarray(rays @ tilt.T)
        skipped = reef.ray_ranges(origin, dirs, 30.0)
        np.testing.assert_array_equal(skipped, _every_sample(reef, origin, dirs, 30.0))
        hits += int(np.isfinite(skipped).sum())
    assert hits > 1000, 'most rays meet the reef'
    # A small rough map whose rays run off its edges, into the border the interpolation clamps to.
    rough = HeightMap.centred(6.0 + rng.normal(0.0, 0.8, (33, 41)), 0.5)
    for _ in range(40):
        origin = np.array([*rng.uniform(-14.0, 14.0, 2), rng.uniform(0.5, 5.0)])
        dirs = rng.normal(size=(61, 3))
        dirs[:, 2] = np.abs(dirs[:, 2]) * rng.uniform(0.05, 1.0)
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        np.testing.assert_array_equal(rough.ray_ranges(origin, dirs, 25.0), _every_sample(rough, origin, dirs, 25.0))
    # The blocks' bounds are below the seabed everywhere in them.
    north, east = rng.uniform(-80.0, 80.0, (2, 5000))
    i = np.minimum(((north - reef.north0) / reef.resolution).astype(int), reef.depth.shape[0] - 2)
    j = np.minimum(((east - reef.east0) / reef.resolution).astype(int), reef.depth.shape[1] - 2)
    assert np.all(reef.tile_shallowest[i // terrain.TILE, j // terrain.TILE] <= reef.depth_ned(north, east))


def test_the_nearest_range_is_the_least_ray_range_to_the_bit(reef: HeightMap, rng: np.random.Generator) -> None:
    rays = beam_rays(math.radians(30.0))
    several = 0
    for k in range(60):
        origin = np.array([*rng.uniform(-70.0, 70.0, 2), reef.shallowest + rng.uniform(-3.0, 4.0)])
        tilt = R_zyx(*rng.normal(0.0, 0.4 if k % 2 else 1.2, 3))
        dirs = np.ascontiguousarray(rays @ tilt.T)
        every = reef.ray_ranges(origin, dirs, 30.0)
        assert reef.nearest_range(origin, dirs, 30.0) == float(np.min(every))
        several += int(np.isfinite(every).sum() > 1)
    assert several > 30, 'most beams have several rays on the reef, so the bound has work to do'
    inside = np.array([0.0, 0.0, float(reef.depth_ned(0.0, 0.0)) + 0.5])  # the transducer in the seabed
    assert reef.nearest_range(inside, rays, 30.0) == 0.0
