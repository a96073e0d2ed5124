"""The seabed: a height map of depth over the horizontal plane, procedural or from a file.

A :class:`HeightMap` holds the seabed depth (m, positive down, from the free
surface) on a regular grid in the earth frame, NED: grid row ``i`` lies at north
``north0 + i * resolution``, column ``j`` at east ``east0 + j * resolution``;
between nodes the depth is bilinear, beyond the grid the edge rows and columns
continue. Files and images are read north-up (their first row is the north
edge), as GIS rasters and heightmap images are drawn, and centred on the odom
origin.

:func:`load_terrain` builds one from a :class:`TerrainSpec`: a flat seabed, a
seeded procedural reef (:func:`procedural_reef`), or a grid from a file:

- ``.npy`` / ``.csv``: a 2-D array of seabed elevation, m, up positive (negative
  below the surface: the convention of digital elevation models such as GEBCO's);
- ``.tif`` / ``.tiff``: a single-band GeoTIFF of elevation, m; its cell size from
  the ModelPixelScale tag (33550), which GDAL writes for every north-up raster
  (the CRS is not used: the grid is placed at the odom origin);
- ``.png``: an 8- or 16-bit grey heightmap image, black at ``depth`` and white
  ``height_range`` m above it.

The same spec always builds the same map, so a bag that carries the spec (the
simulator publishes it as JSON, :meth:`TerrainSpec.to_json`) is enough to redraw
the seabed after the run.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from enum import Enum
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from PIL import Image, TiffImagePlugin

from shark_sim.jit import cached_njit

FloatArray = NDArray[np.float64]

# TIFF tag of the GeoTIFF cell size (ScaleX, ScaleY, ScaleZ), GeoTIFF 1.0 specification section 2.6.1.
MODEL_PIXEL_SCALE_TAG = 33550
MIN_DEPTH = 0.3  # m: a reef crest stays this far under the surface (the robot surveys below it)


class TerrainKind(Enum):
    """Where the height map comes from."""

    REEF = 'reef'
    FLAT = 'flat'
    FILE = 'file'


class TerrainError(ValueError):
    """A terrain that cannot be built; the message names the parameter or file and the limit."""


@dataclass(frozen=True)
class TerrainSpec:
    """Everything that determines the seabed.

    Attributes:
        kind: Procedural reef, flat seabed or a file.
        seed: The reef's seed.
        depth: Reef: depth of the mean bottom at the origin, m. Image heightmap: depth of black.
        seabed_depth: Flat seabed: its depth, m.
        file: The grid file (kind FILE).
        resolution: Cell size of .npy, .csv and .png grids, m (a GeoTIFF carries its own).
        height_range: Image heightmap: height of white above black, m.

    """

    kind: TerrainKind = TerrainKind.REEF
    seed: int = 1
    depth: float = 12.0
    seabed_depth: float = 20.0
    file: str = ''
    resolution: float = 0.5
    height_range: float = 3.0

    @classmethod
    def from_parameter(cls, terrain: str, *, seed: int = 1, depth: float = 12.0, seabed_depth: float = 20.0,
                       resolution: float = 0.5, height_range: float = 3.0) -> TerrainSpec:
        """The spec of the simulator's ``terrain`` parameter: ``reef``, ``flat`` or a file path."""
        text = terrain.strip()
        if not text:
            raise TerrainError('terrain: empty; give reef, flat or a grid file (.npy, .csv, .png, .tif)')
        if text in (TerrainKind.REEF.value, TerrainKind.FLAT.value):
            kind = TerrainKind(text)
            file = ''
        else:
            if Path(text).suffix.lower() not in _LOADERS:
                raise TerrainError(f'terrain: {text!r} is neither reef, flat nor a grid file '
                                   f'({", ".join(sorted(_LOADERS))})')
            kind, file = TerrainKind.FILE, text
        spec = cls(kind, int(seed), float(depth), float(seabed_depth), file, float(resolution),
                   float(height_range))
        spec.check()
        return spec

    def check(self) -> None:
        """Raise :class:`TerrainError` naming the first field outside its range."""
        for name, value, low, high in (('depth', self.depth, 0.5, 1000.0),
                                       ('seabed_depth', self.seabed_depth, 0.5, 1000.0),
                                       ('resolution', self.resolution, 0.01, 100.0),
                                       ('height_range', self.height_range, 0.0, 1000.0)):
            if not (math.isfinite(value) and low <= value <= high):
                raise TerrainError(f'terrain {name}: {value} outside [{low:g}, {high:g}]')
        if not 0 <= self.seed < 2**31:
            raise TerrainError(f'terrain seed: {self.seed} outside [0, 2^31)')

    def to_json(self) -> str:
        """The spec as JSON text (what the simulator publishes on ``sim/terrain``)."""
        return json.dumps({**asdict(self), 'kind': self.kind.value}, sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> TerrainSpec:
        """The spec :meth:`to_json` wrote."""
        try:
            data = json.loads(text)
            spec = cls(TerrainKind(data['kind']), int(data['seed']), float(data['depth']),
                       float(data['seabed_depth']), str(data['file']), float(data['resolution']),
                       float(data['height_range']))
        except (ValueError, KeyError, TypeError) as err:
            raise TerrainError(f'terrain spec: cannot read {text!r}: {err}') from err
        spec.check()
        return spec


@dataclass(frozen=True, eq=False)
class HeightMap:
    """Seabed depth (m, down positive) on a regular NED grid; see the module's notes."""

    depth: FloatArray  # (rows along north, columns along east)
    north0: float
    east0: float
    resolution: float
    shallowest: float = field(init=False, default=0.0)  # the least depth anywhere, m (from the grid)
    # The least depth over each TILE x TILE block of cells and the nodes one beyond it, m: a lower bound of
    # the seabed's depth anywhere in the block, which lets a ray's march step over water it cannot hit there.
    tile_shallowest: FloatArray = field(init=False, repr=False, default_factory=lambda: np.zeros((1, 1)))

    def __post_init__(self) -> None:
        grid = np.asarray(self.depth, dtype=np.float64)
        if grid.ndim != 2 or min(grid.shape) < 2:
            raise TerrainError(f'height map: need a 2-D grid of at least 2 x 2, got shape {grid.shape}')
        if not np.all(np.isfinite(grid)):
            raise TerrainError('height map: the grid has non-finite cells (no-data values are not supported)')
        if not self.resolution > 0.0:
            raise TerrainError(f'height map: resolution {self.resolution} m must be positive')
        grid = grid.copy()
        grid.flags.writeable = False
        object.__setattr__(self, 'depth', grid)
        object.__setattr__(self, 'shallowest', float(grid.min()))
        object.__setattr__(self, 'tile_shallowest', _tile_shallowest(grid, TILE))

    @classmethod
    def centred(cls, depth: FloatArray, resolution: float) -> HeightMap:
        """A grid (rows northward) centred on the origin."""
        rows, cols = np.shape(depth)
        return cls(np.asarray(depth, dtype=np.float64), -(rows - 1) * resolution / 2.0,
                   -(cols - 1) * resolution / 2.0, float(resolution))

    def axes(self) -> tuple[FloatArray, FloatArray]:
        """North (rows,) and east (columns,) coordinates of the grid nodes, m."""
        rows, cols = self.depth.shape
        north = self.north0 + np.arange(rows, dtype=np.float64) * self.resolution
        east = self.east0 + np.arange(cols, dtype=np.float64) * self.resolution
        return north, east

    def depth_ned(self, north: FloatArray | float, east: FloatArray | float) -> FloatArray:
        """Seabed depth (m) at NED ``north``, ``east`` (m), bilinear, element-wise."""
        rows, cols = self.depth.shape
        fi = np.clip((np.asarray(north, dtype=np.float64) - self.north0) / self.resolution, 0.0, rows - 1.0)
        fj = np.clip((np.asarray(east, dtype=np.float64) - self.east0) / self.resolution, 0.0, cols - 1.0)
        i = np.minimum(fi.astype(np.int64), rows - 2)
        j = np.minimum(fj.astype(np.int64), cols - 2)
        ti, tj = fi - i, fj - j
        grid = self.depth
        south_west, north_west = grid[i, j], grid[i + 1, j]
        south_east, north_east = grid[i, j + 1], grid[i + 1, j + 1]
        west = south_west + (north_west - south_west) * ti
        east_side = south_east + (north_east - south_east) * ti
        return np.asarray(west + (east_side - west) * tj, dtype=np.float64)

    def depth_enu(self, x_east: FloatArray | float, y_north: FloatArray | float) -> FloatArray:
        """Seabed depth (m, down positive) at odom (ENU) ``x`` east, ``y`` north, m."""
        return self.depth_ned(y_north, x_east)

    def normal_ned(self, north: FloatArray | float, east: FloatArray | float) -> FloatArray:
        """Unit normals (..., 3), NED, of the seabed pointing into the water (up: negative down)."""
        h = self.resolution / 2.0
        d_north = (self.depth_ned(np.add(north, h), east) - self.depth_ned(np.subtract(north, h), east)) / (2 * h)
        d_east = (self.depth_ned(north, np.add(east, h)) - self.depth_ned(north, np.subtract(east, h))) / (2 * h)
        # The seabed is z = depth(n, e); its normal toward smaller z (the water) is (dd/dn, dd/de, -1).
        normal = np.stack([d_north, d_east, -np.ones_like(d_north)], axis=-1)
        return np.asarray(normal / np.linalg.norm(normal, axis=-1, keepdims=True), dtype=np.float64)

    def ray_ranges(self, origin: FloatArray, directions: FloatArray, max_range: float) -> FloatArray:
        """Distance (m) along each unit ray (k, 3), NED, from ``origin`` (3,) to the seabed; inf if none within
        ``max_range``; 0 for an origin in the seabed.

        Marches each ray in steps of a fifth of a cell (at most 5 cm), from where it
        could first reach the shallowest point of the map, to its first sample at or
        below the seabed; then refines that crossing by regula falsi: the error is far
        below a centimetre wherever the seabed is smooth at the cell scale. Compiled:
        the echo sounder casts its beam's rays ten times a second.
        """
        return self._ranges(origin, directions, max_range, nearest=False)

    def nearest_range(self, origin: FloatArray, directions: FloatArray, max_range: float) -> float:
        """The least of :meth:`ray_ranges` (m), the same number; inf if no ray meets the seabed within
        ``max_range``.

        Faster: a ray is marched only as far as the nearest hit of the rays before it,
        since a crossing beyond that cannot be the least.
        """
        return float(np.min(self._ranges(origin, directions, max_range, nearest=True)))

    def _ranges(self, origin: FloatArray, directions: FloatArray, max_range: float, nearest: bool) -> FloatArray:
        origin = np.ascontiguousarray(origin, dtype=np.float64)
        dirs = np.ascontiguousarray(directions, dtype=np.float64)
        out = np.empty(dirs.shape[0])
        _march(self.depth, self.north0, self.east0, self.resolution, self.shallowest, self.tile_shallowest,
               origin, dirs, float(max_range), min(self.resolution / 5.0, 0.05), nearest, out)
        return out


@cached_njit(nogil=True)
def bilinear_at(grid: FloatArray, north0: float, east0: float, resolution: float, north: float, east: float) -> float:
    """HeightMap.depth_ned at one point, compiled: for the simulator's own compiled loops."""
    rows, cols = grid.shape
    fi = min(max((north - north0) / resolution, 0.0), rows - 1.0)
    fj = min(max((east - east0) / resolution, 0.0), cols - 1.0)
    i = min(int(fi), rows - 2)
    j = min(int(fj), cols - 2)
    ti, tj = fi - i, fj - j
    west: float = grid[i, j] + (grid[i + 1, j] - grid[i, j]) * ti
    east_side: float = grid[i, j + 1] + (grid[i + 1, j + 1] - grid[i, j + 1]) * ti
    return float(west + (east_side - west) * tj)


@cached_njit(nogil=True)
def _gap(grid: FloatArray, north0: float, east0: float, resolution: float, origin: FloatArray,
         direction: FloatArray, s: float) -> float:
    """Seabed depth minus the depth of the ray's point at distance ``s``: positive above the seabed."""
    point_depth: float = origin[2] + s * direction[2]
    return bilinear_at(grid, north0, east0, resolution, origin[0] + s * direction[0],
                     origin[1] + s * direction[1]) - point_depth


TILE = 8  # cells on a side of the blocks whose shallowest depth bounds the seabed for the rays' march
# m: far above an interpolated depth's rounding (about 1e-14 m), so a point this far above a block's bound is
# above the seabed under it, whatever the interpolation rounds to.
_TILE_MARGIN = 1e-9


@cached_njit(nogil=True)
def _tile_shallowest(grid: FloatArray, tile: int) -> FloatArray:
    """The least depth (m) of each ``tile`` x ``tile`` block of cells, taking in the nodes one beyond the block
    on every side: a point whose cell index is off by one from the block's (rounding) is still bounded."""
    rows, cols = grid.shape
    out = np.empty(((rows - 2) // tile + 1, (cols - 2) // tile + 1))
    for a in range(out.shape[0]):
        for b in range(out.shape[1]):
            least = math.inf
            for i in range(max(a * tile - 1, 0), min((a + 1) * tile + 2, rows)):
                for j in range(max(b * tile - 1, 0), min((b + 1) * tile + 2, cols)):
                    least = min(least, grid[i, j])
            out[a, b] = least
    return out


@cached_njit(nogil=True)
def _clear_samples(tiles: FloatArray, north0: float, east0: float, inverse_resolution: float, rows: int, cols: int,
                   point: tuple[float, float, float], direction: FloatArray, step: float) -> int:
    """How many samples of a ray's march, from the one at ``point`` (NED, m) on, ``step`` (m) apart along the
    unit ``direction``, are surely above the seabed: above the shallowest depth of the block under them.

    0 when this one is not. Counted short by one of what the block allows, in depth and across it, so the
    rounding of the samples' positions cannot carry one past: a cell index one off the block's is still
    bounded (the block's bound takes in the nodes one beyond it).
    """
    north, east, depth = point
    fi = (north - north0) * inverse_resolution
    fj = (east - east0) * inverse_resolution
    a = min(int(min(max(fi, 0.0), rows - 1.0)), rows - 2) // TILE
    b = min(int(min(max(fj, 0.0), cols - 1.0)), cols - 2) // TILE
    bound = tiles[a, b] - _TILE_MARGIN
    if not depth < bound:
        return 0
    most = 1e9
    if direction[2] > 0.0:
        most = min(most, (bound - depth) / (step * direction[2]))
    for f, block, d in ((fi, a, direction[0]), (fj, b, direction[1])):
        per_sample = step * d * inverse_resolution
        if per_sample > 0.0:
            most = min(most, (block * TILE + TILE + 1 - f) / per_sample)
        elif per_sample < 0.0:
            most = min(most, (f - (block * TILE - 1)) / -per_sample)
    return max(1, int(most) - 1)


@cached_njit(nogil=True)
def _march(grid: FloatArray, north0: float, east0: float, resolution: float, shallowest: float, tiles: FloatArray,
           origin: FloatArray, dirs: FloatArray, max_range: float, step: float, nearest: bool,
           out: FloatArray) -> None:
    """HeightMap.ray_ranges into ``out`` (k,); with ``nearest``, only the least of them is sure to be there.

    Samples that are surely above the seabed (above their block's shallowest depth) are stepped over without
    interpolating the seabed under them: their gaps would have been positive, so the march goes on past them
    as it would have, on the same samples (the same sums of ``step``); the gap of the sample before a crossing
    is taken when the crossing is found. The ranges are those of evaluating every sample.

    With ``nearest``, each ray's march ends at the nearest hit so far instead of ``max_range``: a crossing past
    it is no nearer, so that ray's range is left at inf, and the least range is the same number.
    """
    if _gap(grid, north0, east0, resolution, origin, dirs[0], 0.0) <= 0.0:
        out[:] = 0.0  # the transducer is in the seabed
        return
    rows, cols = grid.shape
    inverse_resolution = 1.0 / resolution
    limit = max_range  # how far a ray is marched
    for k in range(dirs.shape[0]):
        direction = dirs[k]
        out[k] = math.inf
        start = 0.0
        if origin[2] < shallowest:
            # Above the shallowest point a ray that does not descend meets nothing; one that does, nothing
            # before it reaches that depth.
            if direction[2] <= 0.0:
                continue
            start = max(0.0, (shallowest - origin[2]) / direction[2] - step)
        s0 = start
        s1 = s0
        g1 = 1.0  # no crossing yet
        g0_known = False
        g0 = 0.0
        while s0 <= limit:
            s1 = s0 + step
            clear = _clear_samples(tiles, north0, east0, inverse_resolution, rows, cols,
                                   (origin[0] + s1 * direction[0], origin[1] + s1 * direction[1],
                                    origin[2] + s1 * direction[2]), direction, step)
            if clear:
                s0, g0_known = s1, False
                for _ in range(clear - 1):  # the loop's own steps over the others, its range check included
                    if s0 > limit:
                        break
                    s0 += step
                continue
            g1 = _gap(grid, north0, east0, resolution, origin, direction, s1)
            if g1 <= 0.0:
                break
            s0, g0, g0_known = s1, g1, True
        if g1 > 0.0:
            continue
        if not g0_known:
            g0 = _gap(grid, north0, east0, resolution, origin, direction, s0)
        for _ in range(8):
            s = s0 + g0 * (s1 - s0) / (g0 - g1)
            g = _gap(grid, north0, east0, resolution, origin, direction, s)
            if g > 0.0:
                s0, g0 = s, g
            else:
                s1, g1 = s, g
        hit = s0 + g0 * (s1 - s0) / (g0 - g1)
        if hit <= limit:
            out[k] = hit
            if nearest:
                limit = hit


# The procedural reef, a fore-reef terrace with spurs and grooves and coral heads. Scales:
# - Slope: the upper fore reef "slopes downward somewhat gently at first and then ever more steeply"
#   (coral-reef-info.com, Fore Reef Zone); 3 deg chosen for the gentle terrace a survey flies over,
#   deepening to the north (the reef front faces north; the crest is to the south).
# - Spurs and grooves: grooves "a few meters wide and deep" between seaward coral ridges (Hopley (ed.),
#   Encyclopedia of Modern Coral Reefs, 2011, "Spurs and Grooves"); spurs "separated from each other by
#   1 - 5 meters" of sand (NOAA CMECS, Spur and Groove Coral Reef, unit 210); mean groove length 32 to
#   93 m on four southern Great Barrier Reef reefs (Duce et al. 2014, J. Coastal Research SI 70).
#   Chosen: spur crests 6 to 12 m apart, 4 to 9 m wide at the base (grooves 1 to 5 m), 0.6 to 2 m high,
#   in segments 30 to 95 m long down the slope with 5 to 20 m between them, meandering by up to 2 m.
# - Coral heads (bommies): massive Porites "can grow to over 6 m in diameter and several metres high",
#   large ones on the reef-front terrace at 6 to 12 m depth (Lewis et al. 2021, Sci. Rep. 11, 15334,
#   citing Done and Potts 1992); up to 8 m across (Lizard Island Field Guide, Porites spp. massive).
#   Chosen: one head per 150 m^2, diameters log-normal about 2.5 m within 1 to 7 m, height 0.3 to 0.6
#   of the diameter and at most 3 m, a rounded dome.
# - Rubble and small colonies: 5 cm RMS roughness with a 1/f^2 spectrum above 1 m wavelengths (chosen).
REEF_EXTENT = 160.0  # m, square, centred on the origin
REEF_RESOLUTION = 0.25  # m: a few cells across the smallest coral head
REEF_SLOPE = math.radians(3.0)
SPUR_SPACING = (6.0, 12.0)  # m between spur crests
SPUR_WIDTH = (4.0, 9.0)  # m at the base
SPUR_HEIGHT = (0.6, 2.0)  # m
SPUR_LENGTH = (30.0, 95.0)  # m down the slope
SPUR_GAP = (5.0, 20.0)  # m between one segment of a ridge and the next down the slope
SPUR_MEANDER = 2.0  # m
HEAD_DENSITY = 1.0 / 150.0  # per m^2
HEAD_DIAMETER_MEDIAN = 2.5  # m
HEAD_DIAMETER = (1.0, 7.0)  # m
HEAD_ASPECT = (0.3, 0.6)  # height / diameter
HEAD_MAX_HEIGHT = 3.0  # m
ROUGHNESS_RMS = 0.05  # m


def _smoothstep(x: FloatArray) -> FloatArray:
    t = np.clip(x, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def procedural_reef(seed: int, depth: float) -> HeightMap:
    """The seeded reef: ``depth`` (m) is the mean bottom's depth at the origin; see the scales above."""
    rng = np.random.default_rng(seed)
    n_cells = round(REEF_EXTENT / REEF_RESOLUTION) + 1
    axis = (np.arange(n_cells) - (n_cells - 1) / 2.0) * REEF_RESOLUTION
    north, east = np.meshgrid(axis, axis, indexing='ij')
    half = REEF_EXTENT / 2.0
    relief = np.zeros_like(north)

    # Spurs: ridges down the slope (along north), one after another across it (along east).
    crest = -half + rng.uniform(*SPUR_SPACING) / 2.0
    while crest < half:
        width = rng.uniform(*SPUR_WIDTH)
        height = rng.uniform(*SPUR_HEIGHT)
        meander = rng.uniform(0.0, SPUR_MEANDER)
        wavelength = rng.uniform(20.0, 60.0)
        phase = rng.uniform(0.0, 2.0 * math.pi)
        centre = crest + meander * np.sin(2.0 * math.pi * north[:, 0] / wavelength + phase)
        # Only the columns the ridge can reach: it is zero beyond half its width from its centre line.
        reach = width / 2.0 + meander
        cols = slice(max(0, int((crest - reach + half) / REEF_RESOLUTION)),
                     min(n_cells, int((crest + reach + half) / REEF_RESOLUTION) + 2))
        across = (east[:, cols] - centre[:, None]) / (width / 2.0)
        profile = np.clip(1.0 - across * across, 0.0, None)
        # Down the slope the ridge runs in segments, each ending where its groove meets the next.
        taper = np.zeros(n_cells)
        start = -half - rng.uniform(0.0, SPUR_LENGTH[1])
        while start < half:
            length = rng.uniform(*SPUR_LENGTH)
            taper = np.maximum(taper, _smoothstep((north[:, 0] - start) / 5.0)
                               * _smoothstep((start + length - north[:, 0]) / 5.0))
            start += length + rng.uniform(*SPUR_GAP)
        relief[:, cols] = np.maximum(relief[:, cols], height * profile * taper[:, None])
        crest += rng.uniform(*SPUR_SPACING)

    # Coral heads, on whatever is below them.
    count = rng.poisson(HEAD_DENSITY * REEF_EXTENT**2)
    heads = np.zeros_like(north)
    for _ in range(count):
        diameter = float(np.clip(HEAD_DIAMETER_MEDIAN * math.exp(rng.normal(0.0, 0.45)), *HEAD_DIAMETER))
        height = min(diameter * rng.uniform(*HEAD_ASPECT), HEAD_MAX_HEIGHT)
        cn, ce = rng.uniform(-half, half, 2)
        radius = diameter / 2.0
        rows = slice(max(0, int((cn - radius + half) / REEF_RESOLUTION)),
                     min(n_cells, int((cn + radius + half) / REEF_RESOLUTION) + 2))
        cols = slice(max(0, int((ce - radius + half) / REEF_RESOLUTION)),
                     min(n_cells, int((ce + radius + half) / REEF_RESOLUTION) + 2))
        r2 = ((north[rows, cols] - cn)**2 + (east[rows, cols] - ce)**2) / radius**2
        dome = height * np.clip(1.0 - r2, 0.0, None)**0.6
        heads[rows, cols] = np.maximum(heads[rows, cols], dome)

    # Roughness: white noise shaped to a 1/f^2 spectrum, wavelengths from 1 m up, scaled to its RMS.
    f = np.hypot(np.fft.fftfreq(n_cells, REEF_RESOLUTION)[:, None], np.fft.rfftfreq(n_cells, REEF_RESOLUTION)[None, :])
    shaped = np.fft.rfft2(rng.normal(size=(n_cells, n_cells))) * np.where((f > 0) & (f <= 1.0),
                                                                           1.0 / np.maximum(f, 1e-9), 0.0)
    rough = np.fft.irfft2(shaped, s=(n_cells, n_cells))
    rough *= ROUGHNESS_RMS / max(float(rough.std()), 1e-12)

    bottom = depth + math.tan(REEF_SLOPE) * north
    seabed = np.maximum(bottom - relief - heads - rough, MIN_DEPTH)
    return HeightMap.centred(seabed, REEF_RESOLUTION)


def flat_seabed(depth: float) -> HeightMap:
    """A flat seabed at ``depth`` (m): a 2 x 2 grid whose edges run on for ever."""
    return HeightMap.centred(np.full((2, 2), float(depth)), 1.0)


def _north_up(elevation: FloatArray) -> FloatArray:
    """Depth with rows northward from a north-up elevation raster (first row north, up positive)."""
    return np.asarray(-elevation[::-1, :], dtype=np.float64)


def _load_npy(path: Path, spec: TerrainSpec) -> HeightMap:
    return HeightMap.centred(_north_up(np.asarray(np.load(path, allow_pickle=False), dtype=np.float64)),
                             spec.resolution)


def _load_csv(path: Path, spec: TerrainSpec) -> HeightMap:
    return HeightMap.centred(_north_up(np.loadtxt(path, delimiter=',', ndmin=2)), spec.resolution)


def _load_png(path: Path, spec: TerrainSpec) -> HeightMap:
    with Image.open(path) as image:
        if image.mode not in ('L', 'I;16', 'I;16B', 'I'):
            raise TerrainError(f'terrain {path}: a grey heightmap (8 or 16 bit) is needed, the image is '
                               f'{image.mode}')
        full_scale = 255.0 if image.mode == 'L' else 65535.0
        level = np.asarray(image, dtype=np.float64) / full_scale
    return HeightMap.centred((spec.depth - spec.height_range * level)[::-1, :], spec.resolution)


def _load_tiff(path: Path, spec: TerrainSpec) -> HeightMap:
    with Image.open(path) as image:
        if image.mode not in ('F', 'I', 'I;16', 'I;16S'):
            raise TerrainError(f'terrain {path}: a single-band elevation GeoTIFF is needed, the image is '
                               f'{image.mode}')
        scale = image.tag_v2.get(MODEL_PIXEL_SCALE_TAG) if isinstance(
            image, TiffImagePlugin.TiffImageFile) else None
        elevation = np.asarray(image, dtype=np.float64)
    resolution = spec.resolution
    if scale is not None:
        sx, sy = float(scale[0]), float(scale[1])
        if not (sx > 0.0 and abs(sx - sy) <= 1e-6 * sx):
            raise TerrainError(f'terrain {path}: cells of {sx} x {sy} m; only square cells are supported')
        resolution = sx
    return HeightMap.centred(_north_up(elevation), resolution)


_LOADERS = {'.npy': _load_npy, '.csv': _load_csv, '.png': _load_png, '.tif': _load_tiff, '.tiff': _load_tiff}


def load_terrain(spec: TerrainSpec) -> HeightMap:
    """The height map of ``spec``; :class:`TerrainError` for a file that cannot be read or a bad field."""
    spec.check()
    if spec.kind is TerrainKind.FLAT:
        return flat_seabed(spec.seabed_depth)
    if spec.kind is TerrainKind.REEF:
        return procedural_reef(spec.seed, spec.depth)
    path = Path(spec.file)
    loader = _LOADERS.get(path.suffix.lower())
    if loader is None:
        raise TerrainError(f'terrain {path}: unknown format; use one of {", ".join(sorted(_LOADERS))}')
    try:
        hmap = loader(path, spec)
    except TerrainError:
        raise
    except (OSError, ValueError) as err:
        raise TerrainError(f'terrain {path}: cannot read it: {err}') from err
    if hmap.shallowest < 0.0:
        raise TerrainError(f'terrain {path}: the seabed rises {-hmap.shallowest:.2f} m above the surface')
    return hmap
