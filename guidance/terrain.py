"""Terrain: an elevation grid on the local east-north plane, and where it comes from.

Conventions (issue 24)
----------------------
* A :class:`Terrain` is a regular grid of heights on the planning plane (east, north about the
  scenario origin, m): node ``(i, j)`` lies at ``east = east0 + j * d_east``, ``north = north0 +
  i * d_north``. **Rows run south to north** (row 0 is the southern edge), columns west to east,
  whatever the order of the source's rows.
* :meth:`Terrain.elevation` interpolates bilinearly between the four nodes around a point,
  vectorised over any array shape. Beyond the grid the terrain is unknown: NaN, which the line of
  sight (:mod:`rosefly.guidance.line_of_sight`) reads as hiding nothing.
* Heights are metres above sea level, taken as rosefly's sea level (the WGS84 ellipsoid, JSBSim's):
  the geoid separation is ignored (about -30 m over the Jacksboro sample).
* Geographic or projected sources are resampled onto the plane through the planning plane's own
  projection, PROJ's ``+proj=aeqd +lat_0 +lon_0 +ellps=WGS84`` about the origin (exactly
  :class:`rosefly.aircraft.geodesy.MapProjection`; here through pyproj, since guidance does not
  import the aircraft): every node of the plane grid is projected back to the source's coordinates
  and interpolated bilinearly there. The plane grid covers the largest east-north rectangle inside
  the source, at the source's finest cell size unless a ``spacing`` is given.

Sources: :meth:`Terrain.sample` (matplotlib's bundled ``jacksboro_fault_dem.npz``: 344 x 403 cells
of 3 arc-seconds, about 32 x 30 km of Tennessee, 236-1076 m), :meth:`Terrain.from_npz` (a file with
the same keys), :meth:`Terrain.from_geotiff` (through rasterio, the optional extra
``rosefly[terrain]``), :meth:`Terrain.from_geographic` (an array of heights on a latitude-longitude
grid) and :meth:`Terrain.flat`.

The ``.npz`` layout (matplotlib's): ``elevation`` (rows x columns), ``xmin``, ``xmax`` (the west and
east edges, deg of longitude), ``ymin``, ``ymax`` and ``dx``, ``dy`` (cell sizes, deg). ``ymin`` is
the latitude of the edge of **row 0** and ``ymax`` that of the last row: in the Jacksboro sample
``ymin`` = 36.733 deg is the northern edge, so its rows run north to south (read from the file:
(ymin - ymax) / dy = 344 rows, xmax - xmin = 403 dx). Cell centres lie half a cell inside the edges.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["Terrain", "SAMPLES", "TerrainError"]

SAMPLES = {"jacksboro": "jacksboro_fault_dem.npz"}
"""The bundled sample elevation models :meth:`Terrain.sample` knows (matplotlib's sample data)."""

_NPZ_KEYS = ("elevation", "xmin", "xmax", "ymin", "ymax", "dx", "dy")
_EDGE_TOLERANCE = 1e-6  # of a cell: the edges of an .npz agree with its cell count and size to rounding


class TerrainError(ValueError):
    """A terrain source that cannot be read or used: the message names the source and what is wrong."""


def _aeqd(origin: tuple[float, float]) -> str:
    lat, lon = origin
    return f"+proj=aeqd +lat_0={float(lat)!r} +lon_0={float(lon)!r} +ellps=WGS84 +units=m"


@dataclass(frozen=True, eq=False)
class Terrain:
    """Heights on a regular east-north grid (see the module for the conventions).

    Parameters
    ----------
    heights : array_like, shape (n_north, n_east)
        Height of each node above sea level, m; row 0 is the southern edge. NaN where unknown.
    east0, north0 : float
        Position of node (0, 0), the south-west corner, m.
    d_east, d_north : float
        Node spacing, m (positive).
    name : str
        Where it came from, for messages.
    """

    heights: np.ndarray
    east0: float
    north0: float
    d_east: float
    d_north: float
    name: str = "terrain"

    def __post_init__(self) -> None:
        h = np.array(self.heights, dtype=float)
        if h.ndim != 2 or h.shape[0] < 2 or h.shape[1] < 2:
            raise TerrainError(f"{self.name}: heights are a 2-D grid of at least 2 x 2 nodes, got shape {h.shape}")
        for label, value in (("d_east", self.d_east), ("d_north", self.d_north)):
            if not (math.isfinite(value) and value > 0.0):
                raise TerrainError(f"{self.name}: {label} is a positive spacing in m, got {value!r}")
        for label, value in (("east0", self.east0), ("north0", self.north0)):
            if not math.isfinite(value):
                raise TerrainError(f"{self.name}: {label} is a finite position in m, got {value!r}")
        h.setflags(write=False)
        object.__setattr__(self, "heights", h)

    @property
    def shape(self) -> tuple[int, int]:
        """(n_north, n_east) nodes."""
        return self.heights.shape

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """West, east, south and north edges of the grid (its outer nodes), m."""
        n, m = self.shape
        return (self.east0, self.east0 + (m - 1) * self.d_east, self.north0, self.north0 + (n - 1) * self.d_north)

    @property
    def spacing(self) -> float:
        """The finer of the two node spacings, m."""
        return min(self.d_east, self.d_north)

    def elevation(self, east: ArrayLike, north: ArrayLike) -> np.ndarray:
        """Bilinear height of the terrain at points of the plane.

        Parameters
        ----------
        east, north : array_like
            Positions, m (broadcast together).

        Returns
        -------
        ndarray
            Height above sea level, m, of the broadcast shape; NaN beyond the grid.
        """
        e, n = np.broadcast_arrays(np.asarray(east, dtype=float), np.asarray(north, dtype=float))
        return _bilinear_pixels(self.heights, (n - self.north0) / self.d_north, (e - self.east0) / self.d_east)

    def height_at(self, east: float, north: float) -> float:
        """:meth:`elevation` of one point, without NumPy's per-call cost (a flight's tick asks it once).

        Parameters
        ----------
        east, north : float
            Position, m.

        Returns
        -------
        float
            Height above sea level, m (the same bilinear formula and order of operations as
            :meth:`elevation`); NaN beyond the grid.
        """
        rows, cols = self.heights.shape
        row, col = (north - self.north0) / self.d_north, (east - self.east0) / self.d_east
        if not (0.0 <= row <= rows - 1 and 0.0 <= col <= cols - 1):
            return math.nan
        i, j = min(int(row), rows - 2), min(int(col), cols - 2)
        fr, fc = row - i, col - j
        h = self.heights
        return float((h[i, j] * (1.0 - fc) + h[i, j + 1] * fc) * (1.0 - fr)
                     + (h[i + 1, j] * (1.0 - fc) + h[i + 1, j + 1] * fc) * fr)

    def offset(self, east: float, north: float) -> Terrain:
        """The same terrain moved by (east, north) m on the plane (its features then lie that much further
        east and north)."""
        return Terrain(self.heights, self.east0 + east, self.north0 + north, self.d_east, self.d_north, self.name)

    # --- sources ------------------------------------------------------------------------------------

    @classmethod
    def flat(cls, height: float = 0.0, half_width: float = 200e3, spacing: float = 1000.0) -> Terrain:
        """Level terrain: a square grid centred on the origin.

        Parameters
        ----------
        height : float
            Its height above sea level, m.
        half_width : float
            Half the side of the square, m.
        spacing : float
            Node spacing, m.
        """
        n = int(round(2.0 * half_width / spacing)) + 1
        return cls(np.full((n, n), float(height)), -half_width, -half_width, spacing, spacing, "flat")

    @classmethod
    def from_geographic(cls, heights: ArrayLike, lat0: float, lon0: float, d_lat: float, d_lon: float,
                        origin: tuple[float, float] | None = None, spacing: float | None = None,
                        name: str = "terrain") -> Terrain:
        """A terrain from heights on a latitude-longitude grid, resampled onto the plane about ``origin``.

        Parameters
        ----------
        heights : array_like, shape (rows, columns)
            Heights above sea level, m, at cell centres; NaN where unknown.
        lat0, lon0 : float
            Latitude and longitude of the centre of cell (0, 0), deg.
        d_lat, d_lon : float
            Step from one row (column) to the next, deg: ``d_lat`` negative when rows run north to south.
        origin : tuple of float, optional
            Latitude and longitude of the plane's origin (the scenario's), deg; the grid's centre when absent.
        spacing : float, optional
            Node spacing of the plane grid, m; the source's finest cell size when absent.
        name : str
            For messages.
        """
        h = np.asarray(heights, dtype=float)
        rows, cols = h.shape
        if origin is None:
            origin = (lat0 + 0.5 * (rows - 1) * d_lat, lon0 + 0.5 * (cols - 1) * d_lon)
        import pyproj

        to_plane = pyproj.Transformer.from_crs("EPSG:4326", _aeqd(origin), always_xy=True)
        to_geo = pyproj.Transformer.from_crs(_aeqd(origin), "EPSG:4326", always_xy=True)

        def to_pixel(east, north):
            lon, lat = to_geo.transform(east, north)
            return (np.asarray(lat) - lat0) / d_lat, (np.asarray(lon) - lon0) / d_lon

        def outline(rows_at, cols_at):
            lon = lon0 + np.asarray(cols_at) * d_lon
            lat = lat0 + np.asarray(rows_at) * d_lat
            return to_plane.transform(lon, lat)

        if spacing is None:
            mid_lat = math.radians(lat0 + 0.5 * (rows - 1) * d_lat)
            spacing = min(abs(d_lat) * 111_132.0, abs(d_lon) * 111_320.0 * math.cos(mid_lat))
        return _resample(h, to_pixel, outline, spacing, name)

    @classmethod
    def from_npz(cls, path: str | Path, origin: tuple[float, float] | None = None,
                 spacing: float | None = None) -> Terrain:
        """A terrain from an ``.npz`` with matplotlib's keys (see the module), resampled about ``origin``.

        Raises
        ------
        TerrainError
            A missing key, a grid whose edges disagree with its cell count, or an unreadable file.
        """
        path = Path(path)
        try:
            with np.load(path) as data:
                missing = [k for k in _NPZ_KEYS if k not in data]
                if missing:
                    raise TerrainError(f"{path}: missing {', '.join(missing)}; an elevation .npz holds "
                                       f"{', '.join(_NPZ_KEYS)} (matplotlib's jacksboro_fault_dem.npz layout)")
                values = {k: np.asarray(data[k]) for k in _NPZ_KEYS}
        except (OSError, ValueError) as exc:
            if isinstance(exc, TerrainError):
                raise
            raise TerrainError(f"{path}: cannot read an elevation .npz: {exc}") from None
        h = values["elevation"].astype(float)
        if h.ndim != 2:
            raise TerrainError(f"{path}: elevation is a 2-D grid, got shape {h.shape}")
        rows, cols = h.shape
        xmin, xmax, ymin, ymax, dx, dy = (float(values[k]) for k in ("xmin", "xmax", "ymin", "ymax", "dx", "dy"))
        if not (dx > 0.0 and dy > 0.0):
            raise TerrainError(f"{path}: dx and dy are positive cell sizes in deg, got {dx!r}, {dy!r}")
        if abs(abs(ymax - ymin) / dy - rows) > _EDGE_TOLERANCE * rows or abs((xmax - xmin) / dx - cols) > \
                _EDGE_TOLERANCE * cols:
            raise TerrainError(f"{path}: edges disagree with the grid: |ymax - ymin| / dy = {abs(ymax - ymin) / dy:g} "
                               f"for {rows} rows, (xmax - xmin) / dx = {(xmax - xmin) / dx:g} for {cols} columns")
        d_lat = -dy if ymax < ymin else dy  # ymin is row 0's edge: rows run north to south when ymax < ymin
        return cls.from_geographic(h, ymin + 0.5 * d_lat, xmin + 0.5 * dx, d_lat, dx, origin, spacing, str(path))

    @classmethod
    def sample(cls, name: str = "jacksboro", origin: tuple[float, float] | None = None,
               spacing: float | None = None) -> Terrain:
        """A bundled sample elevation model (:data:`SAMPLES`), found through matplotlib's sample data.

        Parameters
        ----------
        name : str
            ``"jacksboro"``: matplotlib's ``jacksboro_fault_dem.npz``.
        origin : tuple of float, optional
            The plane's origin (lat, lon), deg; the grid's centre (36.590 N, 84.246 W) when absent.
        spacing : float, optional
            Node spacing, m; about 74 m (3 arc-seconds of longitude there) when absent.
        """
        if name not in SAMPLES:
            raise TerrainError(f"no sample terrain {name!r}; allowed: {', '.join(map(repr, SAMPLES))}")
        from matplotlib import cbook

        path = cbook.get_sample_data(SAMPLES[name], asfileobj=False)
        return cls.from_npz(path, origin, spacing)

    @classmethod
    def from_geotiff(cls, path: str | Path, origin: tuple[float, float] | None = None,
                     spacing: float | None = None, band: int = 1) -> Terrain:
        """A terrain from a GeoTIFF (any coordinate reference system PROJ knows), through rasterio.

        Needs the optional extra ``rosefly[terrain]`` (``pip install 'rosefly[terrain]'``). The nodata
        value becomes NaN. ``origin`` defaults to the raster's centre; ``spacing`` to its finest cell in m
        (approximate for a geographic raster).
        """
        try:
            import rasterio
        except ImportError:
            raise TerrainError(f"{path}: reading a GeoTIFF needs rasterio, the optional extra 'terrain': "
                               "pip install 'rosefly[terrain]' (or an .npz, see Terrain.from_npz)") from None
        import pyproj

        try:
            with rasterio.open(path) as src:
                h = src.read(band).astype(float)
                if src.nodata is not None:
                    h[h == src.nodata] = np.nan
                transform, crs = src.transform, pyproj.CRS.from_user_input(src.crs.to_wkt())
        except rasterio.errors.RasterioError as exc:
            raise TerrainError(f"{path}: cannot read a GeoTIFF: {exc}") from None
        rows, cols = h.shape
        inverse = ~transform
        if origin is None:
            x, y = transform * (cols / 2.0, rows / 2.0)
            lon, lat = pyproj.Transformer.from_crs(crs, "EPSG:4326", always_xy=True).transform(x, y)
            origin = (lat, lon)
        to_crs = pyproj.Transformer.from_crs(_aeqd(origin), crs, always_xy=True)
        to_plane = pyproj.Transformer.from_crs(crs, _aeqd(origin), always_xy=True)

        def to_pixel(east, north):
            x, y = to_crs.transform(east, north)
            col, row = inverse * (np.asarray(x), np.asarray(y))
            return np.asarray(row) - 0.5, np.asarray(col) - 0.5  # pixel centres at half-integers

        def outline(rows_at, cols_at):
            x, y = transform * (np.asarray(cols_at) + 0.5, np.asarray(rows_at) + 0.5)
            return to_plane.transform(x, y)

        if spacing is None:
            e, n = outline(np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0]))
            spacing = min(math.hypot(e[1] - e[0], n[1] - n[0]), math.hypot(e[2] - e[0], n[2] - n[0]))
        return _resample(h, to_pixel, outline, spacing, str(path))


def _bilinear_pixels(h: np.ndarray, row: np.ndarray, col: np.ndarray) -> np.ndarray:
    """Bilinear value of a grid at fractional (row, column) indices; NaN outside [0, n - 1]."""
    rows, cols = h.shape
    inside = (row >= 0.0) & (row <= rows - 1) & (col >= 0.0) & (col <= cols - 1)
    r = np.clip(np.nan_to_num(row), 0.0, rows - 1)
    c = np.clip(np.nan_to_num(col), 0.0, cols - 1)
    i = np.minimum(r.astype(np.intp), rows - 2)
    j = np.minimum(c.astype(np.intp), cols - 2)
    fr, fc = r - i, c - j
    z = (h[i, j] * (1.0 - fc) + h[i, j + 1] * fc) * (1.0 - fr) + (h[i + 1, j] * (1.0 - fc) + h[i + 1, j + 1] * fc) * fr
    return np.where(inside, z, np.nan)


def _resample(h: np.ndarray, to_pixel, outline, spacing: float, name: str) -> Terrain:
    """The plane grid inside a source's outline, each node interpolated in the source's pixels.

    ``to_pixel(east, north) -> (row, col)`` fractional pixel-centre indices; ``outline(rows, cols) ->
    (east, north)`` of pixel-centre indices (to find the rectangle inside the source's edges).
    """
    if not (math.isfinite(spacing) and spacing > 0.0):
        raise TerrainError(f"{name}: spacing is a positive node spacing in m, got {spacing!r}")
    rows, cols = h.shape
    if rows < 2 or cols < 2:
        raise TerrainError(f"{name}: a terrain grid has at least 2 x 2 cells, got {h.shape}")
    ir, ic = np.arange(rows, dtype=float), np.arange(cols, dtype=float)
    edges = {  # the four outer rows and columns of pixel centres, on the plane
        "first_row": outline(np.zeros(cols), ic), "last_row": outline(np.full(cols, rows - 1.0), ic),
        "first_col": outline(ir, np.zeros(rows)), "last_col": outline(ir, np.full(rows, cols - 1.0))}
    west_col, east_col = sorted((np.asarray(edges[k][0]) for k in ("first_col", "last_col")), key=np.mean)
    south_row, north_row = sorted((np.asarray(edges[k][1]) for k in ("first_row", "last_row")), key=np.mean)
    west, east = float(np.max(west_col)), float(np.min(east_col))  # the largest rectangle inside the outline
    south, north = float(np.max(south_row)), float(np.min(north_row))
    n_east = int(math.floor((east - west) / spacing)) + 1
    n_north = int(math.floor((north - south) / spacing)) + 1
    if n_east < 2 or n_north < 2:
        raise TerrainError(f"{name}: the source is smaller than two nodes of {spacing:g} m")
    e = west + spacing * np.arange(n_east)
    n = south + spacing * np.arange(n_north)
    ee, nn = np.meshgrid(e, n)
    row, col = to_pixel(ee.ravel(), nn.ravel())
    z = _bilinear_pixels(h, np.asarray(row, dtype=float), np.asarray(col, dtype=float)).reshape(ee.shape)
    return Terrain(z, float(west), float(south), spacing, spacing, name)
